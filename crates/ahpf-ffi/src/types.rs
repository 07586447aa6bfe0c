//! The `#[repr(C)]` plain data crossing the boundary, generic over the scalar (`f64`: the
//! `Ahpf*` aliases; `f32`: the `AhpfF32*` aliases), and their conversions to and from the
//! core's types.
//!
//! Units are SI: m, rad, N, N·m, s. Every 6-array holds arm 1 first (`q[6]`: arm 1 joints
//! 1–3, then arm 2 joints 1–3; `x_e[6]`: arm 1's `(x m, y m, θ rad)`, then arm 2's). Flags
//! the caller writes are `uint8_t` 0 or 1 (anything else is rejected, never reinterpreted);
//! enumerations the caller writes are `uint32_t` holding an `AhpfPreset`, `AhpfScheme` or
//! `AhpfSurfaceKind` value.

use ahpf_core::config::{Preset, Scheme};
use ahpf_core::estimators::ComGains;
use ahpf_core::pinv::Damping;
use ahpf_core::{Diagnostics, Gains, Measurement, Reference, Surface};
use nalgebra::{RealField, Vector2, Vector3, Vector6};

use crate::status::{AhpfArg, AhpfCode, AhpfInput, AhpfStatus};

/// The two scalar types of the ABI.
pub trait Real: RealField + Copy {
    /// Tag of an initialised controller of this scalar type ([`crate::storage`]).
    const CONTROLLER_TAG: u64;
    /// Tag of an initialised state of this scalar type.
    const STATE_TAG: u64;
}

impl Real for f64 {
    const CONTROLLER_TAG: u64 = u64::from_le_bytes(*b"AHPFc64\0");
    const STATE_TAG: u64 = u64::from_le_bytes(*b"AHPFs64\0");
}

impl Real for f32 {
    const CONTROLLER_TAG: u64 = u64::from_le_bytes(*b"AHPFc32\0");
    const STATE_TAG: u64 = u64::from_le_bytes(*b"AHPFs32\0");
}

/// The named controller presets (`ahpf_config_default`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AhpfPreset {
    /// The paper's law and gains, faithfully.
    Paper = 0,
    /// The paper's law with faster force integrals (`gamma`, `beta`, `kappa` ×10).
    Tuned = 1,
    /// `gamma_t = 0`, `beta` ×10, the sliding variable projected on the chain's motion.
    Consistent = 2,
    /// The default law: every internal direction controlled, a consistent contact
    /// equilibrium, gated force terms, the identified payload.
    FullWrench = 3,
}

/// Which law runs.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AhpfScheme {
    /// The adaptive law (AHPF).
    Ahpf = 0,
    /// The non-adaptive comparison (CHPF): every estimate frozen at its initial value.
    Chpf = 1,
}

/// The kind of constraint surface in a reference.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AhpfSurfaceKind {
    /// Free space: no surface, no contact-force loop.
    None = 0,
    /// A half-plane environment bounded by the line through `point` with unit outward
    /// normal `normal` (the environment is where `normal·(p − point) < 0`).
    Flat = 1,
    /// A disc environment of `radius` about `point` (its centre); the tip works outside.
    Disc = 2,
}

/// The preset for a `uint32_t` value, or `None`.
pub fn preset_of(v: u32) -> Option<Preset> {
    match v {
        0 => Some(Preset::Paper),
        1 => Some(Preset::Tuned),
        2 => Some(Preset::Consistent),
        3 => Some(Preset::FullWrench),
        _ => None,
    }
}

/// The scheme for a `uint32_t` value, or `None`.
pub fn scheme_of(v: u32) -> Option<Scheme> {
    match v {
        0 => Some(Scheme::Ahpf),
        1 => Some(Scheme::Chpf),
        _ => None,
    }
}

/// The gains of the law (paper §5 in each field's doc), as `ahpf_config_default` fills them
/// from a preset; edit any before `ahpf_controller_init`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AhpfGainsOf<T> {
    /// `K_p` (scalar × I₆), N·m·s/rad (paper: 20).
    pub k_p: T,
    /// `α`, 1/s (paper: 20).
    pub alpha: T,
    /// `γ`, 1/s: integral weight of the internal-force error (paper: 15).
    pub gamma: T,
    /// `γ` of the contact-force error, 1/s (paper: 15).
    pub gamma_t: T,
    /// `K` (scalar × I₃), N·s/m (paper: 30).
    pub k: T,
    /// `β`, m/(N·s²): contact-force integral into the reference velocity (paper: 0.001).
    pub beta: T,
    /// `κ`, m/(N·s²): internal-force integral into `q̇_r` (paper: 0.0001).
    pub kappa: T,
    /// `L_k`, kinematic adaptation (paper: 0.2).
    pub l_k: T,
    /// `L_d`, arm dynamics adaptation (paper: 3).
    pub l_d: T,
    /// `L_ft`, contact-force regressor adaptation (paper: 0.5).
    pub l_ft: T,
    /// `L_fI`, internal-force regressor adaptation (paper: 1.2).
    pub l_fi: T,
    /// `L_Jod`, object dynamics adaptation (paper: 10).
    pub l_jod: T,
    /// Leakage of every adaptive estimate towards its initial value, 1/s (paper: 0).
    pub sigma: T,
    /// Leakage of `θ̂_Jod` towards the identified payload, 1/s (paper: 0; full-wrench: 1).
    pub sigma_jod: T,
    /// Leakage of `θ̂_d` towards the joint-torque fit, 1/s (paper: 0; full-wrench: 1).
    pub sigma_d: T,
    /// Damped pseudoinverse `λ_max` (paper: 0.1).
    pub damping_lambda_max: T,
    /// Damped pseudoinverse singular region `ε` (paper: 0.05).
    pub damping_epsilon: T,
    /// COM estimator correction gain `φ`, 1/s (paper: 1000).
    pub com_phi: T,
    /// COM estimator leakage `ν`, 1/s (paper: 5).
    pub com_nu: T,
}

impl<T: Real> AhpfGainsOf<T> {
    /// From the core's gains.
    pub fn from_core(g: &Gains<T>) -> Self {
        Self {
            k_p: g.k_p,
            alpha: g.alpha,
            gamma: g.gamma,
            gamma_t: g.gamma_t,
            k: g.k,
            beta: g.beta,
            kappa: g.kappa,
            l_k: g.l_k,
            l_d: g.l_d,
            l_ft: g.l_ft,
            l_fi: g.l_fi,
            l_jod: g.l_jod,
            sigma: g.sigma,
            sigma_jod: g.sigma_jod,
            sigma_d: g.sigma_d,
            damping_lambda_max: g.damping.lambda_max,
            damping_epsilon: g.damping.epsilon,
            com_phi: g.com.phi,
            com_nu: g.com.nu,
        }
    }

    /// To the core's gains.
    pub fn to_core(&self) -> Gains<T> {
        Gains {
            k_p: self.k_p,
            alpha: self.alpha,
            gamma: self.gamma,
            gamma_t: self.gamma_t,
            k: self.k,
            beta: self.beta,
            kappa: self.kappa,
            l_k: self.l_k,
            l_d: self.l_d,
            l_ft: self.l_ft,
            l_fi: self.l_fi,
            l_jod: self.l_jod,
            sigma: self.sigma,
            sigma_jod: self.sigma_jod,
            sigma_d: self.sigma_d,
            damping: Damping {
                lambda_max: self.damping_lambda_max,
                epsilon: self.damping_epsilon,
            },
            com: ComGains {
                phi: self.com_phi,
                nu: self.com_nu,
            },
        }
    }
}

/// A configuration: a preset's law and options for a scheme, with its gains.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AhpfConfigSpecOf<T> {
    /// An `AhpfPreset` value.
    pub preset: u32,
    /// An `AhpfScheme` value.
    pub scheme: u32,
    /// The gains (the preset's, from `ahpf_config_default`, possibly edited).
    pub gains: AhpfGainsOf<T>,
}

/// One sample of every sensor the controller reads.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AhpfMeasurementOf<T> {
    /// Joint angles from the encoders, rad: arm 1 joints 1–3, then arm 2 joints 1–3.
    pub q: [T; 6],
    /// Joint rates, rad/s, ordered as `q`.
    pub qd: [T; 6],
    /// Vision poses of the end-effectors (grasp points), world frame (gravity along −y):
    /// arm 1 `(x m, y m, θ rad)`, then arm 2.
    pub x_e: [T; 6],
    /// Vision twists of the end-effectors: arm 1 `(ẋ m/s, ẏ m/s, θ̇ rad/s)`, then arm 2.
    pub xd_e: [T; 6],
    /// Vision pose of the tool tip `(x m, y m, θ rad)`.
    pub x_t: [T; 3],
    /// Vision twist of the tool tip `(ẋ m/s, ẏ m/s, θ̇ rad/s)`.
    pub xd_t: [T; 3],
    /// Wrist F/T sensors: the wrench each end-effector exerts on the object, world axes at
    /// the grasp point: arm 1 `(f_x N, f_y N, τ_z N·m)`, then arm 2.
    pub f_e: [T; 6],
    /// 1 when the vision values are a new camera frame this period, 0 when the camera
    /// repeated its last one (the vision filter then only predicts).
    pub vision_fresh: u8,
}

/// The constraint surface of a reference.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AhpfSurfaceOf<T> {
    /// An `AhpfSurfaceKind` value.
    pub kind: u32,
    /// Flat: any point of the boundary line, m; disc: its centre, m.
    pub point: [T; 2],
    /// Flat: the unit normal pointing out of the environment (unused for a disc).
    pub normal: [T; 2],
    /// Disc: its radius, m (unused for a flat surface).
    pub radius: T,
}

/// The task for one control period.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AhpfReferenceOf<T> {
    /// Desired tip pose `(x m, y m, θ rad)`.
    pub x_td: [T; 3],
    /// Desired tip twist `(m/s, m/s, rad/s)`.
    pub xd_td: [T; 3],
    /// Desired tip acceleration `(m/s², m/s², rad/s²)`.
    pub xdd_td: [T; 3],
    /// Desired squeeze (internal) force, N (typical 20).
    pub lambda_id: T,
    /// Desired contact force, N (typical 15; ignored in free space).
    pub lambda_td: T,
    /// The constraint surface the tip works on.
    pub surface: AhpfSurfaceOf<T>,
}

/// What one successful step returns to apply.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AhpfCommandOf<T> {
    /// Joint torques after saturation, N·m, ordered as `q`.
    pub tau: [T; 6],
    /// Per joint: whether the torque limit clipped it.
    pub saturated: [bool; 6],
}

/// `AhpfDiagnostics::at_bound` bit: `θ̂_k` at a projection bound.
pub const AHPF_AT_BOUND_THETA_K: u32 = 1 << 0;
/// `AhpfDiagnostics::at_bound` bit: arm 1's `θ̂_d` at a bound.
pub const AHPF_AT_BOUND_THETA_D1: u32 = 1 << 1;
/// `AhpfDiagnostics::at_bound` bit: arm 2's `θ̂_d` at a bound.
pub const AHPF_AT_BOUND_THETA_D2: u32 = 1 << 2;
/// `AhpfDiagnostics::at_bound` bit: `θ̂_Jod` at a bound.
pub const AHPF_AT_BOUND_THETA_JOD: u32 = 1 << 3;
/// `AhpfDiagnostics::at_bound` bit: `θ̂_ft` at a bound.
pub const AHPF_AT_BOUND_THETA_FT: u32 = 1 << 4;
/// `AhpfDiagnostics::at_bound` bit: `θ̂_fI` at a bound.
pub const AHPF_AT_BOUND_THETA_FI: u32 = 1 << 5;
/// `AhpfDiagnostics::at_bound` bit: the identified mass at its bounds.
pub const AHPF_AT_BOUND_MASS: u32 = 1 << 6;
/// `AhpfDiagnostics::at_bound` bit: the identified tip-to-COM distance at its maximum.
pub const AHPF_AT_BOUND_COM: u32 = 1 << 7;

/// The signals of one successful step, for logging.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AhpfDiagnosticsOf<T> {
    /// COM estimate of eq. 19, world `(x, y)`, m.
    pub com_eq19: [T; 2],
    /// COM identified by the wrist-wrench RLS, world, m.
    pub com_rls: [T; 2],
    /// The object model's reference point as used, world, m.
    pub com_used: [T; 2],
    /// Object mass identified by the RLS, kg.
    pub mass_rls_kg: T,
    /// Object inertia about its COM identified by the RLS, kg·m².
    pub inertia_rls_kgm2: T,
    /// Mass used by the contact estimator, kg.
    pub mass_contact_kg: T,
    /// Estimated contact force (signed), N; 0 in free space.
    pub lambda_t_hat: T,
    /// Measured squeeze force, N.
    pub lambda_i: T,
    /// Measured internal-wrench components (squeeze N, moment N, shear N).
    pub lambda_i_vec: [T; 3],
    /// Vision penetration of the tip into the surface, m (negative outside; 0 in free space).
    pub penetration_m: T,
    /// Integral of the contact-force error, N·s.
    pub dl_ft: T,
    /// Integral of the squeeze-force error, N·s.
    pub dl_fi: T,
    /// The internal-force integrals, one per controlled direction, N·s.
    pub dl_fi_vec: [T; 3],
    /// Sliding variable `s` as used, rad/s, ordered as `q`.
    pub s: [T; 6],
    /// Reference joint rates `q̇_r`, rad/s, ordered as `q`.
    pub qd_r: [T; 6],
    /// Tip velocity estimate `(m/s, m/s, rad/s)`.
    pub xd_t_hat: [T; 3],
    /// `R_t J_tᵀ` as used (zero in free space).
    pub rt_jt: [T; 3],
    /// Which estimates the projection held at a bound (`AHPF_AT_BOUND_*` bits).
    pub at_bound: u32,
    /// Whether the contact detector considered the tip in contact.
    pub in_contact: bool,
    /// Whether the contact-force terms acted this step.
    pub force_terms_active: bool,
    /// Whether this step ran the tare maneuver (`ahpf_tare_begin`).
    pub tare_active: bool,
    /// Time left of the tare maneuver after this step, s (0 when it ended or none ran).
    pub tare_remaining_s: T,
}

fn v3<T: Real>(a: &[T; 3]) -> Vector3<T> {
    Vector3::from(*a)
}

fn pose_pair<T: Real>(a: &[T; 6]) -> [Vector3<T>; 2] {
    let [a0, a1, a2, b0, b1, b2] = *a;
    [Vector3::new(a0, a1, a2), Vector3::new(b0, b1, b2)]
}

impl<T: Real> AhpfMeasurementOf<T> {
    /// The core's measurement; `AHPF_CODE_INVALID_FLAG` for a `vision_fresh` other than 0/1.
    pub fn to_core(&self) -> Result<Measurement<T>, AhpfStatus> {
        let vision_fresh = match self.vision_fresh {
            0 => false,
            1 => true,
            _ => {
                return Err(AhpfStatus::new(AhpfCode::InvalidFlag, AhpfArg::Measurement)
                    .at(AhpfInput::VisionFresh, -1));
            }
        };
        Ok(Measurement {
            q: Vector6::from(self.q),
            qd: Vector6::from(self.qd),
            x_e: pose_pair(&self.x_e),
            xd_e: pose_pair(&self.xd_e),
            x_t: v3(&self.x_t),
            xd_t: v3(&self.xd_t),
            f_e: pose_pair(&self.f_e),
            vision_fresh,
        })
    }
}

impl<T: Real> AhpfSurfaceOf<T> {
    /// The core's surface; `AHPF_CODE_INVALID_ENUM` for an unknown kind.
    pub fn to_core(&self) -> Result<Surface<T>, AhpfStatus> {
        let point = Vector2::from(self.point);
        match self.kind {
            0 => Ok(Surface::None),
            1 => Ok(Surface::Flat {
                point,
                normal: Vector2::from(self.normal),
            }),
            2 => Ok(Surface::Disc {
                centre: point,
                radius: self.radius,
            }),
            _ => Err(AhpfStatus::new(AhpfCode::InvalidEnum, AhpfArg::Reference)
                .at(AhpfInput::Surface, -1)
                .field(c"surface.kind")),
        }
    }
}

impl<T: Real> AhpfReferenceOf<T> {
    /// The core's reference.
    pub fn to_core(&self) -> Result<Reference<T>, AhpfStatus> {
        Ok(Reference {
            x_td: v3(&self.x_td),
            xd_td: v3(&self.xd_td),
            xdd_td: v3(&self.xdd_td),
            lambda_id: self.lambda_id,
            lambda_td: self.lambda_td,
            surface: self.surface.to_core()?,
        })
    }
}

impl<T: Real> AhpfCommandOf<T> {
    /// From the core's command.
    pub fn from_core(c: &ahpf_core::Command<T>) -> Self {
        Self {
            tau: c.tau.into(),
            saturated: c.saturated,
        }
    }
}

fn bit(b: bool, mask: u32) -> u32 {
    if b { mask } else { 0 }
}

impl<T: Real> AhpfDiagnosticsOf<T> {
    /// From the core's diagnostics.
    pub fn from_core(d: &Diagnostics<T>) -> Self {
        let a = &d.at_bound;
        let [d1, d2] = a.theta_d;
        let at_bound = bit(a.theta_k, AHPF_AT_BOUND_THETA_K)
            | bit(d1, AHPF_AT_BOUND_THETA_D1)
            | bit(d2, AHPF_AT_BOUND_THETA_D2)
            | bit(a.theta_jod, AHPF_AT_BOUND_THETA_JOD)
            | bit(a.theta_ft, AHPF_AT_BOUND_THETA_FT)
            | bit(a.theta_fi, AHPF_AT_BOUND_THETA_FI)
            | bit(a.mass, AHPF_AT_BOUND_MASS)
            | bit(a.com, AHPF_AT_BOUND_COM);
        Self {
            com_eq19: d.com_eq19.into(),
            com_rls: d.com_rls.into(),
            com_used: d.com_used.into(),
            mass_rls_kg: d.mass_rls_kg,
            inertia_rls_kgm2: d.inertia_rls_kgm2,
            mass_contact_kg: d.mass_contact_kg,
            lambda_t_hat: d.lambda_t_hat,
            lambda_i: d.lambda_i,
            lambda_i_vec: d.lambda_i_vec.into(),
            penetration_m: d.penetration_m,
            dl_ft: d.dl_ft,
            dl_fi: d.dl_fi,
            dl_fi_vec: d.dl_fi_vec.into(),
            s: d.s.into(),
            qd_r: d.qd_r.into(),
            xd_t_hat: d.xd_t_hat.into(),
            rt_jt: d.rt_jt.into(),
            at_bound,
            in_contact: d.in_contact,
            force_terms_active: d.force_terms_active,
            tare_active: d.tare.active,
            tare_remaining_s: d.tare.remaining_s,
        }
    }
}

/// The `f64` gains.
pub type AhpfGains = AhpfGainsOf<f64>;
/// The `f64` configuration.
pub type AhpfConfigSpec = AhpfConfigSpecOf<f64>;
/// The `f64` measurement.
pub type AhpfMeasurement = AhpfMeasurementOf<f64>;
/// The `f64` surface.
pub type AhpfSurface = AhpfSurfaceOf<f64>;
/// The `f64` reference.
pub type AhpfReference = AhpfReferenceOf<f64>;
/// The `f64` command.
pub type AhpfCommand = AhpfCommandOf<f64>;
/// The `f64` diagnostics.
pub type AhpfDiagnostics = AhpfDiagnosticsOf<f64>;
/// The `f32` gains.
pub type AhpfF32Gains = AhpfGainsOf<f32>;
/// The `f32` configuration.
pub type AhpfF32ConfigSpec = AhpfConfigSpecOf<f32>;
/// The `f32` measurement.
pub type AhpfF32Measurement = AhpfMeasurementOf<f32>;
/// The `f32` surface.
pub type AhpfF32Surface = AhpfSurfaceOf<f32>;
/// The `f32` reference.
pub type AhpfF32Reference = AhpfReferenceOf<f32>;
/// The `f32` command.
pub type AhpfF32Command = AhpfCommandOf<f32>;
/// The `f32` diagnostics.
pub type AhpfF32Diagnostics = AhpfDiagnosticsOf<f32>;
