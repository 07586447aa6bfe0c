//! What every function returns: an [`AhpfStatus`], its [`AhpfCode`] and where the bad input
//! was ([`AhpfArg`], [`AhpfInput`], an index, a measured value, a configuration field name).

use core::ffi::{CStr, c_char};

use ahpf_core::error::{ConfigError, Input, StepError};

/// Why a call failed (`AHPF_CODE_OK`: it did not). On any failure nothing was written: no
/// storage, no output, no state.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AhpfCode {
    /// Success.
    Ok = 0,
    /// A required pointer is NULL (`arg` says which).
    NullPointer = 1,
    /// A pointer is not aligned for what it points to (`arg`; the alignments are the
    /// `AHPF_*_ALIGN` constants and the C types' own).
    Misaligned = 2,
    /// A storage buffer is smaller than its `AHPF_*_SIZE` constant (`arg`).
    StorageTooSmall = 3,
    /// The pointer does not point at a controller or state initialised for this scalar type
    /// (`arg`): never initialised, or an `f32` object passed to an `f64` function.
    NotInitialised = 4,
    /// An enumeration value is unknown (`arg`, and `field` names it: `"preset"`, `"scheme"`,
    /// `"surface.kind"`).
    InvalidEnum = 5,
    /// A `uint8_t` flag is neither 0 nor 1 (`arg`, `input`).
    InvalidFlag = 6,
    /// A configuration parameter is NaN or ±∞ (`field`).
    ConfigNonFinite = 10,
    /// A configuration parameter that must be > 0 is not (`field`).
    ConfigNotPositive = 11,
    /// A configuration parameter that must be ≥ 0 is negative (`field`).
    ConfigNegative = 12,
    /// Inverted bounds or an initial estimate outside them (`field`).
    ConfigBounds = 13,
    /// A configuration parameter outside its admissible range (`field`).
    ConfigOutOfRange = 14,
    /// An input holds NaN or ±∞ (`arg`, `input`, `index`: the arm for per-arm inputs).
    NonFinite = 20,
    /// `dt` is not in `(0, dt_max_s]` (`arg` = `AHPF_ARG_DT`).
    InvalidTimeStep = 21,
    /// A joint angle outside its configured range (`index`: joint 0–5, arm 1 first).
    JointOutOfRange = 22,
    /// The grasp points' distance is inconsistent with the grasp (`value`: the measured
    /// distance, m).
    GraspInconsistent = 23,
    /// The tip is inconsistent with the grasp (`value`: tip-to-grasp-midpoint distance, m).
    TipInconsistent = 24,
    /// A wrist wrench beyond its limit (`index`: arm 0 or 1).
    WrenchTooLarge = 25,
    /// A joint rate or vision twist beyond its limit (`input`, `index`).
    RateTooLarge = 26,
    /// The constraint surface is ill-defined at the tip or invalid.
    SurfaceUndefined = 27,
    /// The SVD of an arm Jacobian did not converge (`index`: arm 0 or 1).
    PseudoinverseFailed = 28,
    /// The law produced a non-finite value; nothing was committed.
    NonFiniteOutput = 29,
    /// `ahpf_tare_begin`: the configuration has no tare plan or does not identify the
    /// payload (`arg` = `AHPF_ARG_CONTROLLER`).
    TareNotConfigured = 30,
}

/// Which argument of the call was bad.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AhpfArg {
    /// No argument (success, or a failure inside the law).
    None = 0,
    /// The storage buffer (`storage`, `storage_size`).
    Storage = 1,
    /// The configuration (`spec`, or `preset`/`scheme` of `ahpf_config_default`).
    Spec = 2,
    /// The controller.
    Controller = 3,
    /// The state.
    State = 4,
    /// The measurement.
    Measurement = 5,
    /// The reference.
    Reference = 6,
    /// The time step `dt`.
    Dt = 7,
    /// The command output.
    Command = 8,
    /// The diagnostics output.
    Diagnostics = 9,
    /// The pointer-to-handle output (`out`).
    Out = 10,
    /// The tare maneuver's start pose (`ahpf_tare_begin`).
    Start = 11,
}

/// Which field of a measurement or reference was bad.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AhpfInput {
    /// No field.
    None = 0,
    /// `q`.
    JointAngles = 1,
    /// `qd`.
    JointRates = 2,
    /// `x_e` (`index`: arm).
    EndEffectorPose = 3,
    /// `xd_e` (`index`: arm).
    EndEffectorTwist = 4,
    /// `x_t`.
    TipPose = 5,
    /// `xd_t`.
    TipTwist = 6,
    /// `f_e` (`index`: arm).
    WristWrench = 7,
    /// The reference's poses, twists, accelerations or forces.
    Reference = 8,
    /// The reference's surface.
    Surface = 9,
    /// `dt`.
    TimeStep = 10,
    /// `vision_fresh`.
    VisionFresh = 11,
}

/// The result of every call: `code` and, on failure, where the bad input was.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AhpfStatus {
    /// What happened (`AHPF_CODE_OK` on success).
    pub code: AhpfCode,
    /// Which argument was bad (`AHPF_ARG_NONE` if none).
    pub arg: AhpfArg,
    /// Which field of a measurement or reference (`AHPF_INPUT_NONE` if none).
    pub input: AhpfInput,
    /// Joint (0–5) or arm (0–1) index, arm 1 first; −1 when none applies.
    pub index: i32,
    /// A measured value that was rejected (a distance, m), NaN when none applies.
    pub value: f64,
    /// The configuration field (a static NUL-terminated string, e.g. `"k_p"`), or NULL.
    pub field: *const c_char,
}

impl AhpfStatus {
    /// Success.
    pub const OK: Self = Self::new(AhpfCode::Ok, AhpfArg::None);

    /// `code` for argument `arg`, nothing else known.
    pub const fn new(code: AhpfCode, arg: AhpfArg) -> Self {
        Self {
            code,
            arg,
            input: AhpfInput::None,
            index: -1,
            value: f64::NAN,
            field: core::ptr::null(),
        }
    }

    /// With the input field and index.
    pub const fn at(self, input: AhpfInput, index: i32) -> Self {
        Self {
            input,
            index,
            ..self
        }
    }

    /// With a configuration field name.
    pub const fn field(self, name: &'static CStr) -> Self {
        Self {
            field: name.as_ptr(),
            ..self
        }
    }

    /// `true` for success.
    pub fn is_ok(&self) -> bool {
        self.code == AhpfCode::Ok
    }

    /// The field name as Rust text (`None` when NULL).
    pub fn field_name(&self) -> Option<&'static str> {
        if self.field.is_null() {
            return None;
        }
        // SAFETY: `field` is only ever set from a `&'static CStr` (`Self::field`).
        let c = unsafe { CStr::from_ptr(self.field) };
        c.to_str().ok()
    }
}

/// `Ok(())` as [`AhpfStatus::OK`], an error as itself.
pub fn status_of(r: Result<(), AhpfStatus>) -> AhpfStatus {
    match r {
        Ok(()) => AhpfStatus::OK,
        Err(s) => s,
    }
}

fn arm(i: u8) -> i32 {
    i32::from(i)
}

/// The field and index of a core [`Input`], and whether it belongs to the reference.
fn input_of(i: Input) -> (AhpfArg, AhpfInput, i32) {
    use AhpfArg::{Dt, Measurement as M, Reference as R};
    match i {
        Input::JointAngles => (M, AhpfInput::JointAngles, -1),
        Input::JointRates => (M, AhpfInput::JointRates, -1),
        Input::EndEffectorPose(a) => (M, AhpfInput::EndEffectorPose, arm(a)),
        Input::EndEffectorTwist(a) => (M, AhpfInput::EndEffectorTwist, arm(a)),
        Input::TipPose => (M, AhpfInput::TipPose, -1),
        Input::TipTwist => (M, AhpfInput::TipTwist, -1),
        Input::WristWrench(a) => (M, AhpfInput::WristWrench, arm(a)),
        Input::Reference => (R, AhpfInput::Reference, -1),
        Input::Surface => (R, AhpfInput::Surface, -1),
        Input::TimeStep => (Dt, AhpfInput::TimeStep, -1),
    }
}

impl From<StepError> for AhpfStatus {
    fn from(e: StepError) -> Self {
        use AhpfArg as A;
        use AhpfCode as C;
        let with_input = |code, i| {
            let (a, f, idx) = input_of(i);
            AhpfStatus::new(code, a).at(f, idx)
        };
        let measured = |code, f, idx| AhpfStatus::new(code, A::Measurement).at(f, idx);
        match e {
            StepError::NonFinite(i) => with_input(C::NonFinite, i),
            StepError::RateTooLarge(i) => with_input(C::RateTooLarge, i),
            StepError::InvalidTimeStep => {
                AhpfStatus::new(C::InvalidTimeStep, A::Dt).at(AhpfInput::TimeStep, -1)
            }
            StepError::JointOutOfRange(j) => {
                measured(C::JointOutOfRange, AhpfInput::JointAngles, i32::from(j))
            }
            StepError::GraspInconsistent { distance_m } => AhpfStatus {
                value: distance_m,
                ..measured(C::GraspInconsistent, AhpfInput::EndEffectorPose, -1)
            },
            StepError::TipInconsistent { distance_m } => AhpfStatus {
                value: distance_m,
                ..measured(C::TipInconsistent, AhpfInput::TipPose, -1)
            },
            StepError::WrenchTooLarge(a) => {
                measured(C::WrenchTooLarge, AhpfInput::WristWrench, arm(a))
            }
            StepError::SurfaceUndefined => {
                AhpfStatus::new(C::SurfaceUndefined, A::Reference).at(AhpfInput::Surface, -1)
            }
            StepError::PseudoinverseFailed(a) => {
                AhpfStatus::new(C::PseudoinverseFailed, A::None).at(AhpfInput::None, arm(a))
            }
            StepError::NonFiniteOutput => AhpfStatus::new(C::NonFiniteOutput, A::None),
        }
    }
}

impl From<ConfigError> for AhpfStatus {
    fn from(e: ConfigError) -> Self {
        let (code, name) = match e {
            ConfigError::NonFinite(n) => (AhpfCode::ConfigNonFinite, n),
            ConfigError::NotPositive(n) => (AhpfCode::ConfigNotPositive, n),
            ConfigError::Negative(n) => (AhpfCode::ConfigNegative, n),
            ConfigError::Bounds(n) => (AhpfCode::ConfigBounds, n),
            ConfigError::OutOfRange(n) => (AhpfCode::ConfigOutOfRange, n),
        };
        AhpfStatus::new(code, AhpfArg::Spec).field(config_field(name))
    }
}

/// The configuration fields the ABI can set (the gains) and every other name the core's
/// validation reports, as C strings.
const CONFIG_FIELDS: [(&str, &CStr); 22] = [
    ("k_p", c"k_p"),
    ("alpha", c"alpha"),
    ("gamma", c"gamma"),
    ("gamma_t", c"gamma_t"),
    ("k", c"k"),
    ("beta", c"beta"),
    ("kappa", c"kappa"),
    ("l_k", c"l_k"),
    ("l_d", c"l_d"),
    ("l_ft", c"l_ft"),
    ("l_fi", c"l_fi"),
    ("l_jod", c"l_jod"),
    ("sigma", c"sigma"),
    ("sigma_jod", c"sigma_jod"),
    ("sigma_d", c"sigma_d"),
    ("damping.lambda_max", c"damping_lambda_max"),
    ("damping.epsilon", c"damping_epsilon"),
    ("com.phi", c"com_phi"),
    ("com.nu", c"com_nu"),
    ("preset", c"preset"),
    ("scheme", c"scheme"),
    ("gravity", c"gravity"),
];

/// The C name of a configuration field (the gains as `AhpfGains` spells them); names the ABI
/// cannot set come back as `"preset configuration"`.
pub fn config_field(name: &str) -> &'static CStr {
    CONFIG_FIELDS
        .iter()
        .find(|(n, _)| *n == name)
        .map_or(c"preset configuration", |(_, c)| *c)
}

/// Every code with its C name, in declaration order.
const CODE_NAMES: [(AhpfCode, &CStr); 23] = [
    (AhpfCode::Ok, c"AHPF_CODE_OK"),
    (AhpfCode::NullPointer, c"AHPF_CODE_NULL_POINTER"),
    (AhpfCode::Misaligned, c"AHPF_CODE_MISALIGNED"),
    (AhpfCode::StorageTooSmall, c"AHPF_CODE_STORAGE_TOO_SMALL"),
    (AhpfCode::NotInitialised, c"AHPF_CODE_NOT_INITIALISED"),
    (AhpfCode::InvalidEnum, c"AHPF_CODE_INVALID_ENUM"),
    (AhpfCode::InvalidFlag, c"AHPF_CODE_INVALID_FLAG"),
    (AhpfCode::ConfigNonFinite, c"AHPF_CODE_CONFIG_NON_FINITE"),
    (
        AhpfCode::ConfigNotPositive,
        c"AHPF_CODE_CONFIG_NOT_POSITIVE",
    ),
    (AhpfCode::ConfigNegative, c"AHPF_CODE_CONFIG_NEGATIVE"),
    (AhpfCode::ConfigBounds, c"AHPF_CODE_CONFIG_BOUNDS"),
    (AhpfCode::ConfigOutOfRange, c"AHPF_CODE_CONFIG_OUT_OF_RANGE"),
    (AhpfCode::NonFinite, c"AHPF_CODE_NON_FINITE"),
    (AhpfCode::InvalidTimeStep, c"AHPF_CODE_INVALID_TIME_STEP"),
    (AhpfCode::JointOutOfRange, c"AHPF_CODE_JOINT_OUT_OF_RANGE"),
    (AhpfCode::GraspInconsistent, c"AHPF_CODE_GRASP_INCONSISTENT"),
    (AhpfCode::TipInconsistent, c"AHPF_CODE_TIP_INCONSISTENT"),
    (AhpfCode::WrenchTooLarge, c"AHPF_CODE_WRENCH_TOO_LARGE"),
    (AhpfCode::RateTooLarge, c"AHPF_CODE_RATE_TOO_LARGE"),
    (AhpfCode::SurfaceUndefined, c"AHPF_CODE_SURFACE_UNDEFINED"),
    (
        AhpfCode::PseudoinverseFailed,
        c"AHPF_CODE_PSEUDOINVERSE_FAILED",
    ),
    (AhpfCode::NonFiniteOutput, c"AHPF_CODE_NON_FINITE_OUTPUT"),
    (
        AhpfCode::TareNotConfigured,
        c"AHPF_CODE_TARE_NOT_CONFIGURED",
    ),
];

const ARG_NAMES: [&CStr; 12] = [
    c"AHPF_ARG_NONE",
    c"AHPF_ARG_STORAGE",
    c"AHPF_ARG_SPEC",
    c"AHPF_ARG_CONTROLLER",
    c"AHPF_ARG_STATE",
    c"AHPF_ARG_MEASUREMENT",
    c"AHPF_ARG_REFERENCE",
    c"AHPF_ARG_DT",
    c"AHPF_ARG_COMMAND",
    c"AHPF_ARG_DIAGNOSTICS",
    c"AHPF_ARG_OUT",
    c"AHPF_ARG_START",
];

const INPUT_NAMES: [&CStr; 12] = [
    c"AHPF_INPUT_NONE",
    c"AHPF_INPUT_JOINT_ANGLES",
    c"AHPF_INPUT_JOINT_RATES",
    c"AHPF_INPUT_END_EFFECTOR_POSE",
    c"AHPF_INPUT_END_EFFECTOR_TWIST",
    c"AHPF_INPUT_TIP_POSE",
    c"AHPF_INPUT_TIP_TWIST",
    c"AHPF_INPUT_WRIST_WRENCH",
    c"AHPF_INPUT_REFERENCE",
    c"AHPF_INPUT_SURFACE",
    c"AHPF_INPUT_TIME_STEP",
    c"AHPF_INPUT_VISION_FRESH",
];

/// The C name of a code value (`"AHPF_CODE_UNKNOWN"` for a value that is none).
pub fn code_name(code: u32) -> &'static CStr {
    CODE_NAMES
        .iter()
        .find(|(c, _)| *c as u32 == code)
        .map_or(c"AHPF_CODE_UNKNOWN", |(_, n)| *n)
}

/// The C name of an argument value (`"AHPF_ARG_UNKNOWN"` for a value that is none).
pub fn arg_name(arg: u32) -> &'static CStr {
    usize::try_from(arg)
        .ok()
        .and_then(|i| ARG_NAMES.get(i))
        .map_or(c"AHPF_ARG_UNKNOWN", |n| *n)
}

/// The C name of an input value (`"AHPF_INPUT_UNKNOWN"` for a value that is none).
pub fn input_name(input: u32) -> &'static CStr {
    usize::try_from(input)
        .ok()
        .and_then(|i| INPUT_NAMES.get(i))
        .map_or(c"AHPF_INPUT_UNKNOWN", |n| *n)
}
