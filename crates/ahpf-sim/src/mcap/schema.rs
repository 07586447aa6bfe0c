//! The one sample schema: `sample_schema!` turns the field list of [`crate::trace`] into
//! [`Sample`], [`Trace`](crate::Trace), [`FIELDS`](crate::trace::FIELDS), one message type per
//! data channel (serde + schemars, in [`crate::trace::topics`]) and [`DATA_CHANNELS`]: topic,
//! JSON schema (schemars, draft-07, sub-schemas inlined as Foxglove needs), encoder
//! (serde_json) and decoder (serde) of each channel.

use schemars::JsonSchema;
use schemars::generate::SchemaSettings;

use crate::trace::Sample;

pub use crate::trace::DATA_CHANNELS;

use super::json::NON_FINITE_NOTE;

/// One data channel: what `sample_schema!` makes of a group of [`Sample`] fields.
#[derive(Clone, Copy, Debug)]
pub struct DataChannel {
    /// MCAP topic, e.g. `/joints`.
    pub topic: &'static str,
    /// Schema name, e.g. `ahpf.Joints`.
    pub schema_name: &'static str,
    /// The JSON schema of its messages.
    pub schema: fn() -> Vec<u8>,
    /// Appends the message of a sample (JSON) to the buffer.
    pub encode: fn(&Sample, &mut Vec<u8>) -> serde_json::Result<()>,
    /// Copies the fields of a message into a sample (the fields of other channels untouched).
    pub decode: fn(&[u8], &mut Sample) -> serde_json::Result<()>,
}

/// The JSON schema of message type `T`: draft-07, sub-schemas inlined (Foxglove does not
/// follow `$ref`), the non-finite convention appended to the description.
pub fn schema_of<T: JsonSchema>() -> Vec<u8> {
    let generator = SchemaSettings::draft07()
        .with(|o| o.inline_subschemas = true)
        .into_generator();
    let mut schema = generator.into_root_schema_for::<T>();
    let description = match schema.get("description").and_then(|d| d.as_str()) {
        Some(d) => format!("{d} {NON_FINITE_NOTE}"),
        None => NON_FINITE_NOTE.to_string(),
    };
    schema.insert("description".into(), description.into());
    serde_json::to_vec(&schema).unwrap_or_default()
}

/// Defines [`Sample`] and everything made from its field list (see the [module docs](self)).
/// Every data channel carries `t_s` (s) first, then its fields; `derived` fields are computed
/// from the sample for plotting and not read back.
macro_rules! sample_schema {
    (
        $(
            $(#[doc = $tdoc:tt])*
            $topic:ident = $topic_name:tt, $schema_name:tt {
                $( $(#[doc = $fdoc:tt])* $field:ident : $ty:ty, )*
            } $( + derived {
                $( $(#[doc = $ddoc:tt])* $dfield:ident : $dty:ty = $dexpr:expr, )*
            } )?
        )*
    ) => {
        /// Every signal of one control period at time `t_s` (before the torque is applied).
        /// `Default` is the all-zero sample.
        #[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct Sample {
            /// Time, s.
            pub t_s: f64,
            $( $( $(#[doc = $fdoc])* pub $field: $ty, )* )*
        }

        /// A whole run, column-wise: `trace.<field>[k]` is the field of sample `k`.
        #[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct Trace {
            /// Column `t_s` (see [`Sample`]).
            pub t_s: Vec<f64>,
            $( $(
                #[doc = concat!("Column `", stringify!($field), "` (see [`Sample`]).")]
                pub $field: Vec<$ty>,
            )* )*
        }

        impl Trace {
            /// Appends one sample.
            pub fn push(&mut self, s: &Sample) {
                self.t_s.push(s.t_s);
                $( $( self.$field.push(s.$field); )* )*
            }

            /// Reserves room for `additional` more samples in every column, so that a run of
            /// known length appends without reallocating (and copying) its columns.
            pub fn reserve(&mut self, additional: usize) {
                self.t_s.reserve(additional);
                $( $( self.$field.reserve(additional); )* )*
            }

            /// Sample `k`, if present.
            pub fn sample(&self, k: usize) -> Option<Sample> {
                Some(Sample {
                    t_s: *self.t_s.get(k)?,
                    $( $( $field: *self.$field.get(k)?, )* )*
                })
            }

            /// Every column with its [`Field`] (name, meaning, shape), in [`FIELDS`] order:
            /// what the Python bindings turn into numpy arrays.
            pub fn columns(&self) -> impl Iterator<Item = (&'static Field, Column<'_>)> {
                FIELDS.iter().zip([
                    AsColumn::column(&self.t_s),
                    $( $( AsColumn::column(&self.$field), )* )*
                ])
            }
        }

        /// Every field of [`Sample`], in order.
        pub const FIELDS: &[Field] = &[
            Field { name: "t_s", doc: " Time, s.", topic: "*", shape: &[] },
            $( $( Field {
                name: stringify!($field),
                doc: concat!($($fdoc),*),
                topic: $topic_name,
                shape: <$ty as Shape>::SHAPE,
            }, )* )*
        ];

        /// The message of each data channel: the channel's fields of [`Sample`] (plus its
        /// derived ones), each a [`Num`](crate::mcap::json::Num) so that non-finite numbers
        /// survive JSON.
        pub mod topics {
            use super::Sample;
            use $crate::mcap::json::Num;
            $(
                $(#[doc = $tdoc])*
                #[derive(Clone, Debug, Default, PartialEq, serde::Serialize,
                    serde::Deserialize, schemars::JsonSchema)]
                #[serde(default)]
                #[schemars(rename = $schema_name)]
                pub struct $topic {
                    /// Sample time, s.
                    pub t_s: Num<f64>,
                    $(
                        $(#[doc = $fdoc])*
                            pub $field: Num<$ty>,
                    )*
                    $( $(
                        $(#[doc = $ddoc])*
                            pub $dfield: Num<$dty>,
                    )* )?
                }

                impl $topic {
                    /// The message of sample `s`.
                    pub fn from_sample(s: &Sample) -> Self {
                        Self {
                            t_s: Num(s.t_s),
                            $( $field: Num(s.$field), )*
                            $( $( $dfield: Num(($dexpr)(s)), )* )?
                        }
                    }

                    /// Copies the message's fields of [`Sample`] into `s`.
                    pub fn fill(&self, s: &mut Sample) {
                        s.t_s = self.t_s.0;
                        $( s.$field = self.$field.0; )*
                    }
                }
            )*
        }

        /// The data channels, in the order they are written per sample.
        pub const DATA_CHANNELS: &[$crate::mcap::schema::DataChannel] = &[
            $( $crate::mcap::schema::DataChannel {
                topic: $topic_name,
                schema_name: $schema_name,
                schema: $crate::mcap::schema::schema_of::<topics::$topic>,
                encode: |s, buf| serde_json::to_writer(buf, &topics::$topic::from_sample(s)),
                decode: |data, s| {
                    let m: topics::$topic = serde_json::from_slice(data)?;
                    m.fill(s);
                    Ok(())
                },
            }, )*
        ];
    };
}

pub(crate) use sample_schema;

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    #[test]
    fn schemas_carry_the_field_docs_and_the_non_finite_note() {
        for c in DATA_CHANNELS {
            let v: Value = serde_json::from_slice(&(c.schema)()).unwrap();
            assert_eq!(v["title"], c.schema_name, "{}", c.topic);
            assert_eq!(v["type"], "object");
            assert!(
                v.to_string().find("$ref").is_none(),
                "{}: not inlined",
                c.topic
            );
            let desc = v["description"].as_str().unwrap();
            assert!(desc.ends_with(NON_FINITE_NOTE), "{desc}");
            assert_eq!(v["properties"]["t_s"]["type"], "number");
        }
        let joints: Value = serde_json::from_slice(&(DATA_CHANNELS[0].schema)()).unwrap();
        let q = &joints["properties"]["q"];
        assert_eq!(q["description"], "True joint angles, rad.");
        assert_eq!(
            (q["minItems"].as_u64(), q["maxItems"].as_u64()),
            (Some(6), Some(6))
        );
        let chain: Value = serde_json::from_slice(&(DATA_CHANNELS[4].schema)()).unwrap();
        assert_eq!(chain["properties"]["joints_xy"]["items"]["maxItems"], 2);
    }

    #[test]
    fn every_sample_field_is_in_its_channel_schema_with_its_doc() {
        use crate::trace::FIELDS;
        let schemas: Vec<(&str, Value)> = DATA_CHANNELS
            .iter()
            .map(|c| (c.topic, serde_json::from_slice(&(c.schema)()).unwrap()))
            .collect();
        for f in FIELDS {
            for (topic, schema) in &schemas {
                let prop = &schema["properties"][f.name];
                if f.name == "t_s" || f.topic == *topic {
                    let doc = prop["description"].as_str().unwrap_or_default();
                    let doc: Vec<&str> = doc.split_whitespace().collect();
                    let want: Vec<&str> = f.description().split_whitespace().collect();
                    assert!(
                        f.name == "t_s" || doc == want,
                        "{topic}.{}: {doc:?}",
                        f.name
                    );
                    let ty = if f.shape.is_empty() {
                        "number"
                    } else {
                        "array"
                    };
                    let ty = if f.name == "in_contact" {
                        "boolean"
                    } else {
                        ty
                    };
                    assert_eq!(prop["type"], ty, "{topic}.{}", f.name);
                } else {
                    assert!(prop.is_null(), "{} is also on {topic}", f.name);
                }
            }
        }
    }

    #[test]
    fn a_message_round_trips_and_fills_only_its_fields() {
        let mut q = [0.0; 6];
        q[3] = 0.1 + 0.2;
        let s = Sample {
            t_s: 0.25,
            lambda_t_hat: f64::NAN,
            normal: [f64::INFINITY, -1.0],
            in_contact: true,
            q,
            ..Sample::default()
        };
        let mut back = Sample {
            q: [7.0; 6],
            ..Sample::default()
        };
        let mut buf = Vec::new();
        (DATA_CHANNELS[2].encode)(&s, &mut buf).unwrap();
        (DATA_CHANNELS[2].decode)(&buf, &mut back).unwrap();
        assert!(back.lambda_t_hat.is_nan() && back.in_contact);
        assert_eq!((back.t_s, back.normal), (0.25, [f64::INFINITY, -1.0]));
        assert_eq!(back.q, [7.0; 6], "the forces message must not touch q");
        buf.clear();
        (DATA_CHANNELS[0].encode)(&s, &mut buf).unwrap();
        (DATA_CHANNELS[0].decode)(&buf, &mut back).unwrap();
        assert_eq!(back.q[3].to_bits(), (0.1f64 + 0.2).to_bits());
    }

    #[test]
    fn a_field_missing_from_an_old_message_reads_as_nan() {
        let mut s = Sample::default();
        (DATA_CHANNELS[4].decode)(br#"{"t_s":1.0,"chain_violation_m":2.0}"#, &mut s).unwrap();
        assert_eq!((s.t_s, s.chain_violation_m), (1.0, 2.0));
        assert!(s.joints_xy[7][1].is_nan());
        assert!((DATA_CHANNELS[4].decode)(br#"{"t_s":"soon"}"#, &mut s).is_err());
    }
}
