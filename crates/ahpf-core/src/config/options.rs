//! The law's options: which scheme, which variant of each equation, the named presets.

use nalgebra::RealField;

/// Which law runs (the simulator's and the bindings' "controller").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Scheme {
    /// The adaptive law (eqs. 44–49) with every estimator running.
    #[cfg_attr(feature = "clap", value(help = "The adaptive law"))]
    Ahpf,
    /// The paper's comparison: the same law with every adaptation gain zero, every estimate
    /// frozen at its initial value and the COM model frozen at its initial guess.
    #[cfg_attr(feature = "clap", value(help = "The non-adaptive comparison"))]
    Chpf,
}

impl Scheme {
    /// Both schemes.
    pub const ALL: [Scheme; 2] = [Scheme::Ahpf, Scheme::Chpf];

    /// `"ahpf"` or `"chpf"`, as the command line, the bindings and trace files spell it.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Ahpf => "ahpf",
            Scheme::Chpf => "chpf",
        }
    }

    /// Parses [`Self::name`] in any case.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
    }
}

/// Which object mass the contact-force estimator (eq. 15) uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum ContactMass {
    /// The wrist-wrench RLS identification (default for AHPF), with its identified F/T biases
    /// removed from the wrenches eq. 15 sums.
    Identified,
    /// The adaptive dynamics' `θ̂_Jod[0] = m̂_o` (drifts: not recommended, `docs/system.md`).
    Adaptive,
    /// The initial guess, never updated (what CHPF uses).
    Fixed,
}

/// The sliding variable `s = q̇_r − q̇` (eq. 29) as used in the torque and adaptation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Sliding {
    /// As in the paper.
    Paper,
    /// Orthogonally projected onto the estimated motion space of the closed chain
    /// `range(Ĵ_D† J_o𝓡)`: removes the part of `s` the weld cannot follow, which otherwise
    /// loads the grasp with internal wrenches and feeds parameter drift (`docs/system.md`).
    ChainProjected,
}

/// Which internal (squeeze and moment) directions the law controls (eqs. 13, 24, 26, 44, 48).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum InternalControl<T> {
    /// The paper's: only the squeeze force `λ_I = 𝓕F_e` along the grasp line; the two internal
    /// moments are left to whatever the rest of the law produces.
    Squeeze,
    /// All three internal directions: an orthonormal basis `E` (6×3) of `null(J_oᵀ)`
    /// ([`crate::law::internal::InternalBasis`]) — squeeze, opposed wrist moments and shear —
    /// with a vector integral `Δλ_FI ∈ ℝ³` in eqs. 26 and 44 and `Y_fI` per column in eq. 48.
    Full {
        /// Length that makes N and N·m commensurate in the orthogonality of `E`, m (typical 1:
        /// then the controlled internal wrench is the Moore–Penrose one of eq. 12, the one the
        /// metrics report; any positive value gives an equally valid decomposition).
        length_scale_m: T,
    },
}

/// Which part of the tip position error `x̃_t` eqs. 25, 44 and 49 act on in contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum PositionError {
    /// The whole error, as in the paper. With a compliant surface the tip must sit
    /// `λ_td/K_t` inside it while `x_td` lies on it, so `x̃_t` and `Δλ_t` cannot both vanish
    /// and eq. 49 integrates the penetration into `θ̂_k`.
    Full,
    /// In contact, `P x̃_t` with `P = I − J_tᵀJ_t` (the tangent and heading part): the normal
    /// direction is force-controlled only, so `x̃_t = 0`, `Δλ_t = 0`, `Δλ_Ft = 0`, `s = 0` is an
    /// equilibrium and `R_t = I` satisfies eq. 58 (law README, "The consistent contact law").
    TangentInContact,
}

/// Contact detection with hysteresis on the measured penetration and the estimated force.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ContactHysteresis<T> {
    /// Contact is made when the vision tip is at least this deep in the known surface, m
    /// (typical 5e-5, half the tip vision noise) **and** ...
    pub enter_penetration_m: T,
    /// ... `λ̂_t` is at least this, N (typical 1). Requiring both means an estimator bias alone
    /// (e.g. a wrong mass) cannot declare contact in free air.
    pub enter_force_n: T,
    /// Contact is lost when the tip is more than this far outside the surface (negative
    /// penetration), m (typical −2e-4) **or** ...
    pub exit_penetration_m: T,
    /// ... `λ̂_t` falls below this, N (typical 0.25).
    pub exit_force_n: T,
    /// Guarded approach: out of contact, once the tip is within this distance of the surface,
    /// m (typical 0.003), the normal position target advances into the surface at
    /// `limits.approach_speed_m_s` (at most this far past `x_td`) until contact is made, while
    /// eq. 25's capped integral feeds that speed forward. Without it a position loop with a
    /// steady normal error (CHPF's wrong lengths leave ~1 mm; a soft surface bounces the tip
    /// off before contact is confirmed) holds the tip off the surface for ever once the
    /// free-air force push is gated off.
    pub approach_band_m: T,
}

/// How contact is detected and what it switches.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum ContactDetection<T> {
    /// The paper's reading: contact when `λ̂_t > limits.contact_threshold_n`; the
    /// force terms of eqs. 25 and 44 act whenever a surface is given, also in free air.
    ForceThreshold,
    /// [`ContactHysteresis`], and the contact-force terms of eqs. 44 and 47 (torque, `Y_ft`
    /// feedforward and adaptation) act only in contact; out of contact only the capped
    /// approach velocity of eq. 25 remains.
    Gated(ContactHysteresis<T>),
}

/// The reference point of the object model (`J_o`, `𝓡`, `Y_Jod`, eqs. 3–4, 40).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum ObjectFrame {
    /// The eq. 19 estimate, which converges to the centroid of the contact points (design
    /// note §4): the object regressor then misses the gravity moment `m g × (COM − centroid)`.
    Eq19,
    /// The COM identified by the wrist-wrench RLS (eq. 19 still runs and is logged).
    Identified,
}

impl<T: RealField + Copy> ContactHysteresis<T> {
    /// The thresholds of [`Preset::FullWrench`] (each field's typical value).
    pub fn standard() -> Self {
        let c = |v: f64| T::from_subset(&v);
        Self {
            enter_penetration_m: c(5e-5),
            enter_force_n: c(1.0),
            exit_penetration_m: c(-2e-4),
            exit_force_n: c(0.25),
            approach_band_m: c(0.003),
        }
    }
}

/// Named controller presets (gains and law options together).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Preset {
    /// The paper's law and gains, faithfully ([`Gains::paper`](super::Gains::paper)).
    #[cfg_attr(
        feature = "clap",
        value(help = "The paper's law and gains (§5), faithfully")
    )]
    Paper,
    /// The paper's law with faster force integrals ([`Gains::tuned`](super::Gains::tuned)).
    #[cfg_attr(
        feature = "clap",
        value(help = "The paper's law with faster integral force action")
    )]
    Tuned,
    /// `γ_t = 0`, `β` ×10, `s` projected onto the chain's motion space ([`Gains::consistent`](super::Gains::consistent)).
    #[cfg_attr(
        feature = "clap",
        value(help = "The paper's gains made consistent at the contact equilibrium, s projected")
    )]
    Consistent,
    /// The default: every internal direction controlled, the position error projected on the
    /// surface tangent in contact, force terms gated by a hysteretic contact detector, the
    /// identified COM as the object's reference point, `s` projected onto the chain's motion
    /// space, with [`Gains::full_wrench`](super::Gains::full_wrench) (law README).
    #[default]
    #[cfg_attr(
        feature = "clap",
        value(
            help = "The default: every internal direction controlled, a consistent contact \
                    equilibrium, gated force terms, the identified payload",
            alias = "full_wrench"
        )
    )]
    FullWrench,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 4] = [
        Preset::Paper,
        Preset::Tuned,
        Preset::Consistent,
        Preset::FullWrench,
    ];
    /// The preset's name as the CLI and Python spell it.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Tuned => "tuned",
            Preset::Consistent => "consistent",
            Preset::FullWrench => "full-wrench",
        }
    }

    /// Parses [`Self::name`] in any case, `_` for `-` accepted.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| {
            p.name().len() == s.len()
                && p.name()
                    .bytes()
                    .zip(s.bytes())
                    .all(|(a, b)| a.eq_ignore_ascii_case(&b) || (a == b'-' && b == b'_'))
        })
    }
}
