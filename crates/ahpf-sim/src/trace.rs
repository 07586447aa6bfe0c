//! What a closed-loop run records: one [`Sample`] per control period, collected column-wise
//! in a [`Trace`]. Ground truth (from the plant) and what the controller saw or estimated are
//! kept in separate, clearly named fields.

use serde::{Deserialize, Serialize};

/// Every signal of one control period at time `t_s` (before the torque is applied).
/// `Default` is the all-zero sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// True joint angles, rad.
    pub q: [f64; 6],
    /// True joint rates, rad/s.
    pub qd: [f64; 6],
    /// Commanded (saturated) joint torques, N·m.
    pub tau: [f64; 6],
    /// True tip pose `(x m, y m, θ rad)`.
    pub x_t: [f64; 3],
    /// Desired tip pose.
    pub x_td: [f64; 3],
    /// True tip twist.
    pub xd_t: [f64; 3],
    /// Desired tip twist.
    pub xd_td: [f64; 3],
    /// Desired squeeze force `λ_Id`, N.
    pub lambda_id: f64,
    /// Desired contact force `λ_td`, N (0 in free space).
    pub lambda_td: f64,
    /// True internal (squeeze) force `𝓕F_e` from the plant's wrist wrenches, N.
    pub lambda_i_true: f64,
    /// Internal force the controller measured (from its F/T readings), N.
    pub lambda_i_meas: f64,
    /// Norm of the true internal wrench outside the squeeze direction (mixed N, N·m).
    pub internal_other: f64,
    /// True contact force `K_t·max(d, 0)` along the normal, N.
    pub lambda_t_true: f64,
    /// Contact force estimated by the controller (eq. 15, signed), N.
    pub lambda_t_hat: f64,
    /// True tip penetration, m (≤ 0 outside; 0 in free space).
    pub penetration_m: f64,
    /// True unit normal at the true tip (zero in free space).
    pub normal: [f64; 2],
    /// Whether the controller's contact loop considered the tip in contact.
    pub in_contact: bool,
    /// True object COM, m.
    pub com_true: [f64; 2],
    /// Centroid of the true grasp points and tip, m (eq. 19's fixed point).
    pub centroid_true: [f64; 2],
    /// COM estimate of eq. 19, m.
    pub com_eq19: [f64; 2],
    /// COM identified by the wrist-wrench RLS, m.
    pub com_rls: [f64; 2],
    /// Object mass identified by the RLS, kg.
    pub mass_rls_kg: f64,
    /// `θ̂_k`, m.
    pub theta_k: [f64; 6],
    /// `θ̂_d`, arm 1 then arm 2.
    pub theta_d: [f64; 18],
    /// `θ̂_Jod`.
    pub theta_jod: [f64; 14],
    /// `θ̂_ft`.
    pub theta_ft: [f64; 7],
    /// `θ̂_fI`.
    pub theta_fi: [f64; 7],
    /// Contact-force error integral `Δλ_Ft`, N·s.
    pub dl_ft: f64,
    /// Internal-force error integral `Δλ_FI`, N·s.
    pub dl_fi: f64,
    /// Closed-chain constraint violation, m.
    pub chain_violation_m: f64,
    /// Link frames for visualisation: for each arm the 3 joint positions and the end-effector,
    /// `(x, y)` m; then the object COM, grasps and tip are above.
    pub joints_xy: [[f64; 2]; 8],
}

macro_rules! trace_columns {
    ($($field:ident : $ty:ty),* $(,)?) => {
        /// A whole run, column-wise: `trace.<field>[k]` is the field of sample `k`.
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        pub struct Trace {
            $(
                #[doc = concat!("Column `", stringify!($field), "` (see [`Sample`]).")]
                pub $field: Vec<$ty>,
            )*
        }

        impl Trace {
            /// Appends one sample.
            pub fn push(&mut self, s: &Sample) {
                $( self.$field.push(s.$field); )*
            }

            /// Sample `k`, if present.
            pub fn sample(&self, k: usize) -> Option<Sample> {
                Some(Sample { $( $field: *self.$field.get(k)?, )* })
            }
        }
    };
}

trace_columns! {
    t_s: f64, q: [f64; 6], qd: [f64; 6], tau: [f64; 6], x_t: [f64; 3], x_td: [f64; 3],
    xd_t: [f64; 3], xd_td: [f64; 3], lambda_id: f64, lambda_td: f64, lambda_i_true: f64, lambda_i_meas: f64, internal_other: f64,
    lambda_t_true: f64, lambda_t_hat: f64, penetration_m: f64, normal: [f64; 2], in_contact: bool,
    com_true: [f64; 2], centroid_true: [f64; 2], com_eq19: [f64; 2], com_rls: [f64; 2],
    mass_rls_kg: f64, theta_k: [f64; 6], theta_d: [f64; 18], theta_jod: [f64; 14],
    theta_ft: [f64; 7], theta_fi: [f64; 7], dl_ft: f64, dl_fi: f64, chain_violation_m: f64,
    joints_xy: [[f64; 2]; 8],
}

impl Trace {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether the trace is empty.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// All samples, in order.
    pub fn samples(&self) -> impl Iterator<Item = Sample> + '_ {
        (0..self.len()).filter_map(|k| self.sample(k))
    }
}
