//! The decoder and the property shared by the libFuzzer target (`fuzz_targets/step.rs`) and
//! the stable replay binary (`src/bin/replay.rs`).
//!
//! Bytes decode (with `arbitrary`) into a [`Program`]: a scheme, free space or contact, and up
//! to [`MAX_CALLS`] calls. Each call starts from a consistent sample of the paper's initial
//! configuration (joints `q₀`, grasp poses by forward kinematics, the tip at `(0, y₀)`, wrist
//! wrenches holding the 1 kg object with a 20 N squeeze) and edits it: every one of the 48
//! scalars of `(Measurement, Reference, dt)` can be kept, moved by a small step or replaced by
//! any `f64` (all bit patterns, so NaN, ±∞, subnormals and huge values) or by a special value;
//! the surface can be kept, dropped or replaced by an arbitrary (possibly invalid) one.
//! Without edits the calls hold the configuration, and short inputs decode to "keep", so the
//! fuzzer starts deep in the law and works outwards.
//!
//! The same program runs on an f64 and an f32 controller. Asserted (a panic is a finding):
//! no panic inside `step`; every `Ok` torque finite and within the configured limit; every
//! `Err` leaves the controller state bit-identical (its `Debug` text unchanged). With the
//! environment variable `AHPF_FUZZ_STRICT=1`, also: no NaN or ±∞ in the state an `Ok` step
//! commits (a known failure, see `crates/ahpf-core/tests/adversarial.rs`).

use ahpf_core::kinematics::DualArm;
use ahpf_core::{ConfigBuilder, Controller, Measurement, Reference, Scheme, Surface};
use arbitrary::{Arbitrary, Unstructured};
use nalgebra::{RealField, Vector2, Vector3, Vector6};

/// Largest number of calls one input runs.
pub const MAX_CALLS: usize = 64;
/// Scalars of one call: 36 in the measurement, 11 in the reference, `dt`.
pub const SLOTS: usize = 48;

/// One scalar edit.
#[derive(Arbitrary, Clone, Copy, Debug)]
pub enum Val {
    /// Keep the base value.
    Keep,
    /// Base value plus `k/1000 ×` the slot's typical size.
    Step(i16),
    /// Base value times `k/16`.
    Scale(i8),
    /// Any `f64` bit pattern.
    Raw(f64),
    /// One of [`SPECIALS`].
    Special(u8),
}

/// Values that break naive code (f32's edges included).
pub const SPECIALS: [f64; 16] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    f64::MIN_POSITIVE,
    5e-324,
    f64::EPSILON,
    f64::MAX,
    f64::MIN,
    1e154,
    f32::MAX as f64,
    f32::MIN_POSITIVE as f64,
    3.5e38,
    1e-45,
    -1.0,
];

/// The surface of a call.
#[derive(Arbitrary, Clone, Copy, Debug)]
pub enum SurfaceEdit {
    /// The program's surface (the S2-sloped line through the tip in contact, else none).
    Keep,
    /// Free space.
    Free,
    /// `Surface::Flat { point, normal }` from raw values.
    Flat([f64; 2], [f64; 2]),
    /// `Surface::Disc { centre, radius }` from raw values.
    Disc([f64; 2], f64),
    /// A disc centred exactly on the base tip (normal undefined there).
    DiscAtTip(f64),
    /// `Surface::flat_from_line(a, b, c)`, if it accepts them.
    Line(f64, f64, f64),
}

/// One call of `step`.
#[derive(Arbitrary, Clone, Debug)]
pub struct Call {
    /// Sparse edits: `(slot mod 48, value)`.
    pub edits: Vec<(u8, Val)>,
    /// The surface.
    pub surface: SurfaceEdit,
    /// Repeat this call this many extra times (mod 8), e.g. to let an integral build up.
    pub repeat: u8,
}

/// A whole input.
#[derive(Arbitrary, Clone, Debug)]
pub struct Program {
    /// CHPF instead of AHPF.
    pub chpf: bool,
    /// Start on the contact surface.
    pub contact: bool,
    /// The calls (at most [`MAX_CALLS`] run, repeats included).
    pub calls: Vec<Call>,
}

/// What one input did.
#[derive(Clone, Copy, Debug, Default)]
pub struct Outcome {
    /// Calls of `step` (both scalar types).
    pub calls: u64,
    /// Of which returned `Ok`.
    pub ok: u64,
}

const Y0: f64 = 0.897_961;

fn c<T: RealField + Copy>(x: f64) -> T {
    T::from_subset(&x)
}

/// The paper's initial configuration at rest, consistent (see the module doc).
fn base<T: RealField + Copy>(contact: bool) -> (Measurement<T>, Reference<T>) {
    use core::f64::consts::PI;
    let q = Vector6::new(PI / 3.0, PI / 2.0, 0.0, -PI / 3.0, -PI / 2.0, 0.0);
    let lengths = Vector6::new(0.400, 0.285, 0.220, 0.400, 0.285, 0.220);
    let x_e = DualArm::<f64>::paper().forward_kinematics(&lengths, &q);
    // Wrist wrenches on the object: half the weight each, a 20 N squeeze along the grasp line
    // (λ_I/√2 per gripper), the moments balancing about the COM (0.030, 0.680).
    let (p1, p2) = (x_e[0].xy(), x_e[1].xy());
    let com = Vector2::new(0.030, 0.680);
    let u = (p1 - p2).normalize();
    let half = Vector2::new(0.0, 9.81 * 0.5);
    let s = 20.0 / 2f64.sqrt();
    let (f1, f2) = (half - u * s, half + u * s);
    let cross = |a: Vector2<f64>, b: Vector2<f64>| a.x * b.y - a.y * b.x;
    let tau = -(cross(p1 - com, f1) + cross(p2 - com, f2)) * 0.5;
    let v3 = |v: Vector3<f64>| v.map(c::<T>);
    let m = Measurement {
        q: q.map(c::<T>),
        qd: Vector6::zeros(),
        x_e: [v3(x_e[0]), v3(x_e[1])],
        xd_e: [Vector3::zeros(); 2],
        x_t: Vector3::new(T::zero(), c(Y0), T::zero()),
        xd_t: Vector3::zeros(),
        f_e: [
            v3(Vector3::new(f1.x, f1.y, tau)),
            v3(Vector3::new(f2.x, f2.y, tau)),
        ],
        vision_fresh: true,
    };
    let surface = if contact {
        Surface::flat_from_line(c(0.5), c(1.0), c(Y0)).unwrap_or(Surface::None)
    } else {
        Surface::None
    };
    let r = Reference {
        x_td: m.x_t,
        xd_td: Vector3::zeros(),
        xdd_td: Vector3::zeros(),
        lambda_id: c(20.0),
        lambda_td: c(15.0),
        surface,
    };
    (m, r)
}

/// Typical size of each slot, for [`Val::Step`].
fn scale(i: usize) -> f64 {
    match i {
        0..=5 => 0.1,
        6..=11 => 2.0,
        12..=17 | 24..=26 => 0.01,
        18..=23 | 27..=29 => 0.5,
        30..=35 => 30.0,
        36..=38 => 0.05,
        39..=41 => 1.0,
        42..=44 => 20.0,
        45..=46 => 30.0,
        _ => 1e-3,
    }
}

fn slot<'a, T: RealField + Copy>(
    m: &'a mut Measurement<T>,
    r: &'a mut Reference<T>,
    dt: &'a mut T,
    i: usize,
) -> &'a mut T {
    match i {
        0..=5 => &mut m.q[i],
        6..=11 => &mut m.qd[i - 6],
        12..=14 => &mut m.x_e[0][i - 12],
        15..=17 => &mut m.x_e[1][i - 15],
        18..=20 => &mut m.xd_e[0][i - 18],
        21..=23 => &mut m.xd_e[1][i - 21],
        24..=26 => &mut m.x_t[i - 24],
        27..=29 => &mut m.xd_t[i - 27],
        30..=32 => &mut m.f_e[0][i - 30],
        33..=35 => &mut m.f_e[1][i - 33],
        36..=38 => &mut r.x_td[i - 36],
        39..=41 => &mut r.xd_td[i - 39],
        42..=44 => &mut r.xdd_td[i - 42],
        45 => &mut r.lambda_id,
        46 => &mut r.lambda_td,
        _ => dt,
    }
}

/// The inputs of one call.
fn inputs<T: RealField + Copy>(
    call: &Call,
    base: &(Measurement<T>, Reference<T>),
) -> (Measurement<T>, Reference<T>, T) {
    let (mut m, mut r) = *base;
    let mut dt: T = c(1e-3);
    for &(i, v) in &call.edits {
        let i = usize::from(i) % SLOTS;
        let x = slot(&mut m, &mut r, &mut dt, i);
        *x = match v {
            Val::Keep => *x,
            Val::Step(k) => *x + c::<T>(f64::from(k) * 1e-3 * scale(i)),
            Val::Scale(k) => *x * c::<T>(f64::from(k) / 16.0),
            Val::Raw(f) => c(f),
            Val::Special(k) => c(SPECIALS[usize::from(k) % SPECIALS.len()]),
        };
    }
    let v2 = |a: [f64; 2]| Vector2::new(c::<T>(a[0]), c::<T>(a[1]));
    r.surface = match call.surface {
        SurfaceEdit::Keep => base.1.surface,
        SurfaceEdit::Free => Surface::None,
        SurfaceEdit::Flat(point, normal) => Surface::Flat {
            point: v2(point),
            normal: v2(normal),
        },
        SurfaceEdit::Disc(centre, radius) => Surface::Disc {
            centre: v2(centre),
            radius: c(radius),
        },
        SurfaceEdit::DiscAtTip(radius) => Surface::Disc {
            centre: base.0.x_t.xy(),
            radius: c(radius),
        },
        SurfaceEdit::Line(a, b, k) => {
            Surface::flat_from_line(c(a), c(b), c(k)).unwrap_or(Surface::None)
        }
    };
    (m, r, dt)
}

fn strict() -> bool {
    static STRICT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *STRICT.get_or_init(|| std::env::var("AHPF_FUZZ_STRICT").is_ok_and(|v| v == "1"))
}

fn run_typed<T: RealField + Copy>(p: &Program, out: &mut Outcome) {
    let scheme = if p.chpf { Scheme::Chpf } else { Scheme::Ahpf };
    let Ok(cfg) = ConfigBuilder::<T>::paper(scheme).build() else {
        panic!("the paper configuration must build");
    };
    let ctl = Controller::new(cfg);
    let tau_max = cfg.limits().tau_max;
    let b = base::<T>(p.contact);
    let mut st = ctl.initial_state();
    let mut budget = MAX_CALLS;
    for call in &p.calls {
        let (m, r, dt) = inputs(call, &b);
        for _ in 0..=(call.repeat % 8) {
            if budget == 0 {
                return;
            }
            budget -= 1;
            out.calls += 1;
            let before = st;
            match ctl.step(&mut st, &m, &r, dt) {
                Ok(cmd) => {
                    out.ok += 1;
                    for (x, l) in cmd.tau.iter().zip(tau_max.iter()) {
                        assert!(
                            x.is_finite() && x.abs() <= *l,
                            "torque {x:?} (limit {l:?}) for {m:?} {r:?} dt {dt:?}"
                        );
                    }
                    if strict() {
                        let text = format!("{st:?}");
                        assert!(
                            !(text.contains("NaN") || text.contains("inf")),
                            "non-finite state committed for {m:?} {r:?} dt {dt:?}: {text}"
                        );
                    }
                }
                Err(e) => {
                    assert!(
                        format!("{before:?}") == format!("{st:?}"),
                        "{e:?} changed the state for {m:?} {r:?} dt {dt:?}"
                    );
                }
            }
        }
    }
}

/// Decodes `data` and runs it on f64 and f32 controllers; panics on a broken promise.
pub fn run(data: &[u8]) -> Outcome {
    let mut out = Outcome::default();
    let Ok(p) = Program::arbitrary_take_rest(Unstructured::new(data)) else {
        return out;
    };
    run_typed::<f64>(&p, &mut out);
    run_typed::<f32>(&p, &mut out);
    out
}
