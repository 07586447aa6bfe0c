//! The paper's system (`docs/system.md`) and the configuration built from it: the plant values,
//! the 0.8× uncertainty set and the paper's gains and options (§5).

use nalgebra::{RealField, Vector2, Vector3, Vector6};

use super::{
    Bounds, Config, ConfigBuilder, ContactDetection, ContactMass, Gains, InitialEstimates,
    InternalControl, Limits, ObjectFrame, ParamBounds, PositionError, Scheme, Sliding,
};
use crate::estimators::{InertialEstimate, RlsConfig};
use crate::kinematics::DualArm;
use crate::regressors::{arm_dynamics_parameters, lumped_lengths, object_parameters};

/// The plant values of the paper system (`docs/system.md`), from which the paper's
/// uncertainty set (0.8×) is formed.
pub mod paper_system {
    /// Link lengths of each arm, m.
    pub const LINK_LENGTHS_M: [f64; 3] = [0.400, 0.285, 0.220];
    /// Link masses of each arm, kg.
    pub const LINK_MASSES_KG: [f64; 3] = [2.0, 1.5, 1.0];
    /// Object mass, kg.
    pub const OBJECT_MASS_KG: f64 = 1.0;
    /// Object inertia about its COM, kg·m².
    pub const OBJECT_INERTIA_KGM2: f64 = 0.02;
    /// The paper's uncertainty: every estimate starts at this fraction of the true value.
    pub const INITIAL_FRACTION: f64 = 0.8;
    /// Tip→centroid of the three contact points at t = 0 (object frame), m: where eq. 19
    /// places the COM, and the RLS starting guess.
    pub const TIP_TO_CENTROID_M: [f64; 2] = [0.0, -0.199367];
    /// Distance between the grasp points, m.
    pub const GRASP_DISTANCE_M: f64 = 0.300;
    /// Distance from the grasp midpoint to the tip, m (|(−0.03, 0.21796) − (−0.03, −0.08109)|).
    pub const TIP_DISTANCE_M: f64 = 0.29905;
}

impl<T: RealField + Copy> ConfigBuilder<T> {
    /// The paper's system and gains (`Gains::paper()`), uncertainty set 0.8×, for `scheme`.
    pub fn paper(scheme: Scheme) -> Self {
        use paper_system as ps;
        let c = |v: f64| T::from_subset(&v);
        let frac = c(ps::INITIAL_FRACTION);
        let l = Vector3::new(
            c(ps::LINK_LENGTHS_M[0]),
            c(ps::LINK_LENGTHS_M[1]),
            c(ps::LINK_LENGTHS_M[2]),
        );
        let masses = Vector3::new(
            c(ps::LINK_MASSES_KG[0]),
            c(ps::LINK_MASSES_KG[1]),
            c(ps::LINK_MASSES_KG[2]),
        );
        let theta_k_true = Vector6::new(l.x, l.y, l.z, l.x, l.y, l.z);
        let theta_k = theta_k_true * frac;
        let theta_d_arm = arm_dynamics_parameters(&l, &masses) * frac;
        let theta_jod = object_parameters(
            &theta_k_true,
            c(ps::OBJECT_MASS_KG),
            c(ps::OBJECT_INERTIA_KGM2),
        ) * frac;
        let vartheta = lumped_lengths(&theta_k);
        let initial = InitialEstimates {
            theta_k,
            theta_d: [theta_d_arm, theta_d_arm],
            theta_jod,
            theta_ft: vartheta,
            theta_fi: vartheta,
            com_f_hat: [Vector2::zeros(); 3],
            inertial: InertialEstimate {
                mass_kg: c(ps::OBJECT_MASS_KG) * frac,
                tip_to_com_obj: Vector2::new(
                    c(ps::TIP_TO_CENTROID_M[0]),
                    c(ps::TIP_TO_CENTROID_M[1]),
                ),
                inertia_kgm2: c(ps::OBJECT_INERTIA_KGM2) * frac,
            },
        };
        let mut theta_ft_b = Bounds::around(&vartheta, c(0.5), c(2.0));
        let mut theta_fi_b = theta_ft_b;
        for b in [&mut theta_ft_b, &mut theta_fi_b] {
            if let (Some(lo), Some(hi)) = (b.lo.get_mut(0), b.hi.get_mut(0)) {
                *lo = T::one();
                *hi = T::one();
            }
        }
        let bounds = ParamBounds {
            theta_k: Bounds::around(&theta_k, c(0.5), c(2.0)),
            theta_d: [Bounds::around(&theta_d_arm, c(0.25), c(4.0)); 2],
            theta_jod: Bounds::around(&theta_jod, c(0.25), c(4.0)),
            theta_ft: theta_ft_b,
            theta_fi: theta_fi_b,
            mass_kg: (
                initial.inertial.mass_kg * c(0.25),
                initial.inertial.mass_kg * c(4.0),
            ),
            max_tip_to_com_m: c(1.0),
        };
        let two_pi = c(2.0 * core::f64::consts::PI);
        let limits = Limits {
            dt_max_s: c(0.01),
            joint_lo: Vector6::repeat(-two_pi),
            joint_hi: Vector6::repeat(two_pi),
            tau_max: Vector6::repeat(c(100.0)),
            max_joint_rate_rad_s: c(20.0),
            max_vision_speed_m_s: c(5.0),
            max_vision_rate_rad_s: c(20.0),
            max_wrist_force_n: c(500.0),
            max_wrist_torque_nm: c(100.0),
            min_grasp_distance_m: c(0.01),
            grasp_distance_m: Some((c(ps::GRASP_DISTANCE_M), c(0.02))),
            tip_distance_m: Some((c(ps::TIP_DISTANCE_M), c(0.02))),
            contact_threshold_n: c(1.0),
            approach_speed_m_s: c(0.005),
            contact_integral_leak_per_s: c(10.0),
            max_force_integral_ns: c(20.0),
        };
        let contact_mass = match scheme {
            Scheme::Ahpf => ContactMass::Identified,
            Scheme::Chpf => ContactMass::Fixed,
        };
        Self {
            config: Config {
                scheme,
                gains: Gains::paper(),
                arm: DualArm::paper(),
                gravity: c(crate::GRAVITY_M_PER_S2),
                initial,
                bounds,
                limits,
                contact_mass,
                sliding: Sliding::Paper,
                rls: RlsConfig::standard(),
                vision_filter_tau_s: Some(c(0.02)),
                vision_heading_tau_s: None,
                wrench_fusion_tau_s: None,
                grasp_bias: None,
                vision_latency_s: T::zero(),
                internal: InternalControl::Squeeze,
                position_error: PositionError::Full,
                detection: ContactDetection::ForceThreshold,
                object_frame: ObjectFrame::Eq19,
            },
        }
    }
}
