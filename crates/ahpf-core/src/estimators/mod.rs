//! Online estimators that run beside the law: the tip contact force (eq. 15), the paper's
//! COM estimator (eq. 19) and a wrist-wrench least-squares identification of the object's
//! mass, COM and inertia (beyond the paper; see `docs/law.md#estimators`).

pub mod com;
pub mod contact;
pub mod grasp_bias;
pub mod latency;
pub mod rls;
pub(crate) mod sensing;
pub mod vision;
pub mod wrench;

pub use com::{ComEstimator, ComGains};
pub use contact::contact_force_estimate;
pub use grasp_bias::{GraspBiasConfig, GraspBiasEstimator};
pub use rls::{InertialEstimate, RlsConfig, RlsEstimator};
pub use vision::VisionFilter;
pub use wrench::WrenchFusion;
