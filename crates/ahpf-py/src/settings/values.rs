//! Value types of the keyword options: real numbers that are not bools, counts, fixed-shape
//! float arrays (nested lists), case-insensitive names. Each rejects what the old hand
//! parser rejected, with serde's `invalid type` (→ `TypeError`) or `invalid value`/`length`
//! (→ `ValueError`) errors.

use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Unexpected, Visitor};
use serde::{Deserialize, Serialize};

/// A real number: a Python int or float, not a bool. NaN and ±∞ are accepted (the constructors that
/// use the value validate it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Real(pub f64);

struct RealVisitor;

impl Visitor<'_> for RealVisitor {
    type Value = f64;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a real number")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }
}

impl<'de> Deserialize<'de> for Real {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(RealVisitor).map(Real)
    }
}

/// A finite real number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Finite(pub f64);

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = d.deserialize_any(RealVisitor)?;
        if v.is_finite() {
            Ok(Finite(v))
        } else {
            Err(de::Error::invalid_value(
                Unexpected::Float(v),
                &"a finite number",
            ))
        }
    }
}

/// A non-negative integer (a Python int, not a bool or float).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Count(pub u64);

struct CountVisitor {
    /// Whether a negative integer is the wrong type (`TypeError`) rather than a bad value.
    negative_is_type: bool,
}

impl Visitor<'_> for CountVisitor {
    type Value = u64;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a non-negative int")
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<u64, E> {
        Ok(v)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<u64, E> {
        u64::try_from(v).map_err(|_| {
            if self.negative_is_type {
                E::invalid_type(Unexpected::Signed(v), &"an int in [0, 2⁶⁴)")
            } else {
                E::invalid_value(Unexpected::Signed(v), &self)
            }
        })
    }
}

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(CountVisitor {
            negative_is_type: false,
        })
        .map(Count)
    }
}

/// A random seed: an int in [0, 2⁶⁴) (anything else is the wrong type).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seed(pub u64);

impl<'de> Deserialize<'de> for Seed {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(CountVisitor {
            negative_is_type: true,
        })
        .map(Seed)
    }
}

/// A nested list of real numbers, before its shape is checked.
enum Nested {
    Num(f64),
    List(Vec<Nested>),
}

struct NestedVisitor;

impl<'de> Visitor<'de> for NestedVisitor {
    type Value = Nested;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a real number or a (nested) sequence of real numbers")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Nested, E> {
        Ok(Nested::Num(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Nested, E> {
        Ok(Nested::Num(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Nested, E> {
        Ok(Nested::Num(v as f64))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Nested, A::Error> {
        let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0));
        while let Some(x) = seq.next_element::<Nested>()? {
            out.push(x);
        }
        Ok(Nested::List(out))
    }
}

impl<'de> Deserialize<'de> for Nested {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NestedVisitor)
    }
}

impl Nested {
    fn shape(&self) -> Vec<usize> {
        match self {
            Nested::Num(_) => Vec::new(),
            Nested::List(v) => {
                let mut s = vec![v.len()];
                if let Some(first) = v.first() {
                    s.extend(first.shape());
                }
                s
            }
        }
    }

    fn flatten_into(&self, out: &mut Vec<f64>) {
        match self {
            Nested::Num(x) => out.push(*x),
            Nested::List(v) => v.iter().for_each(|x| x.flatten_into(out)),
        }
    }

    /// Exactly `shape` (row-major), or an `invalid length` error saying what came.
    fn fixed<const N: usize, E: de::Error>(&self, shape: &[usize]) -> Result<[f64; N], E> {
        let mut flat = Vec::with_capacity(N);
        self.flatten_into(&mut flat);
        let got = self.shape();
        if got != shape || flat.len() != N {
            return Err(E::custom(format_args!(
                "must have shape {}, got {}",
                shape_str(shape),
                shape_str(&got)
            )));
        }
        let mut out = [0.0; N];
        out.copy_from_slice(&flat);
        Ok(out)
    }
}

/// `(6,)`, `(2, 3)`, `()`: numpy's way of writing a shape.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// A float vector of exactly `N` entries (a list, tuple or 1-D array).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vector<const N: usize>(pub [f64; N]);

impl<'de, const N: usize> Deserialize<'de> for Vector<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Nested::deserialize(d)? {
            Nested::Num(x) => Err(de::Error::invalid_type(
                Unexpected::Float(x),
                &"a sequence of real numbers",
            )),
            n => n.fixed::<N, D::Error>(&[N]).map(Vector),
        }
    }
}

/// A 6-vector, or one real number for all six entries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SixOrScalar(pub [f64; 6]);

impl<'de> Deserialize<'de> for SixOrScalar {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Nested::deserialize(d)? {
            Nested::Num(x) => Ok(SixOrScalar([x; 6])),
            n => n.fixed::<6, D::Error>(&[6]).map(SixOrScalar),
        }
    }
}

/// A (2, 3) float matrix (one row per arm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerArm3(pub [[f64; 3]; 2]);

impl<'de> Deserialize<'de> for PerArm3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let f = Nested::deserialize(d)?.fixed::<6, D::Error>(&[2, 3])?;
        Ok(PerArm3([[f[0], f[1], f[2]], [f[3], f[4], f[5]]]))
    }
}

/// `Some(None)` for an explicit `None`, `None` when the key is absent (with
/// `#[serde(default)]`).
pub fn explicit_none<'de, D, T>(d: D) -> Result<Option<Option<T>>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<T>::deserialize(d).map(Some)
}

/// A name matched case-insensitively against a fixed set (`"AHPF"` is `"ahpf"`).
macro_rules! choice {
    ($(#[$meta:meta])* $name:ident { $($(#[$vmeta:meta])* $var:ident = $s:literal),+ $(,)? }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $name { $($(#[$vmeta])* $var),+ }

        impl $name {
            /// The accepted names.
            pub const NAMES: &'static [&'static str] = &[$($s),+];
        }

        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = String::deserialize(d)?;
                match s.to_ascii_lowercase().as_str() {
                    $($s => Ok(Self::$var),)+
                    _ => Err(serde::de::Error::unknown_variant(&s, Self::NAMES)),
                }
            }
        }
    };
}
pub(crate) use choice;

/// A name or a dict: `visit_str` gives `Str`, a map is deserialized as `T` (keeping serde's
/// unknown-field errors and paths).
pub enum NameOr<N, T> {
    /// The value was a string.
    Name(N),
    /// The value was a dict.
    Dict(T),
}

impl<'de, N, T> Deserialize<'de> for NameOr<N, T>
where
    N: Deserialize<'de>,
    T: Deserialize<'de>,
{
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<N, T>(std::marker::PhantomData<(N, T)>);
        impl<'de, N: Deserialize<'de>, T: Deserialize<'de>> Visitor<'de> for V<N, T> {
            type Value = NameOr<N, T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a name (str) or a dict")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                use serde::de::IntoDeserializer;
                N::deserialize(s.into_deserializer()).map(NameOr::Name)
            }
            fn visit_map<A: de::MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                T::deserialize(de::value::MapAccessDeserializer::new(map)).map(NameOr::Dict)
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}

/// A time constant in seconds, or `False` for none (`True` is an error).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondsOrFalse(pub Option<f64>);

impl<'de> Deserialize<'de> for SecondsOrFalse {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = SecondsOrFalse;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a time constant in s, or False for none")
            }
            fn visit_bool<E: de::Error>(self, b: bool) -> Result<SecondsOrFalse, E> {
                if b {
                    Err(E::invalid_value(Unexpected::Bool(true), &self))
                } else {
                    Ok(SecondsOrFalse(None))
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<SecondsOrFalse, E> {
                Ok(SecondsOrFalse(Some(v)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<SecondsOrFalse, E> {
                Ok(SecondsOrFalse(Some(v as f64)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<SecondsOrFalse, E> {
                Ok(SecondsOrFalse(Some(v as f64)))
            }
        }
        d.deserialize_any(V)
    }
}

/// The start-offset blend: a length in s (> 0), `True` for the default 1 s, `False` for
/// the raw step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Blend {
    /// The default blend (`True`).
    Default,
    /// A blend of this many seconds.
    Seconds(f64),
    /// The raw step (`False`).
    Step,
}

impl<'de> Deserialize<'de> for Blend {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Blend;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a blend length in s, or a bool")
            }
            fn visit_bool<E: de::Error>(self, b: bool) -> Result<Blend, E> {
                Ok(if b { Blend::Default } else { Blend::Step })
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Blend, E> {
                Ok(Blend::Seconds(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Blend, E> {
                Ok(Blend::Seconds(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Blend, E> {
                Ok(Blend::Seconds(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}
