//! The control period in stages, in the paper's order (eqs. 15, 19–49). Each stage is one
//! function named after its equations that returns a small struct; [`super::step`] calls them
//! in sequence and [`super::commit`] ends the step.
//!
//! | stage | module | equations |
//! |---|---|---|
//! | the poses the law reads, the surface under the tip | [`sensing`] | vision filter, eq. 1 |
//! | the identified payload, the object's reference point | [`payload`] | RLS, eq. 19 |
//! | the grasp and its measured internal wrench | [`grasp`] | eqs. 3–4, 12–13 |
//! | the contact estimate, detection and the force errors | [`forces`] | eqs. 15, 21–24 |
//! | the estimated kinematics and their pseudoinverses | [`kinematics`] | eqs. 16–17, 27 |
//! | the tip errors and the tip reference velocity | [`tip_error`] | eqs. 20, 25 |
//! | the reference joint motion and the sliding variable | [`rates`] | eqs. 26, 28, 29 |
//! | the regressors | [`regressors`] | eqs. 35–40 |
//! | the joint torque and its saturation | [`command`] | eq. 44 |
//! | the adaptation | [`adapt`] | eqs. 45–49 |
//!
//! Every stage reads the pre-step state and writes nothing but the spares that the commit
//! makes current, so a rejected step leaves the state untouched.

// The unit tests may panic (the library build is still linted without them).
#![cfg_attr(
    test,
    allow(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

pub(super) mod adapt;
pub(super) mod command;
pub(super) mod forces;
pub(super) mod grasp;
pub(super) mod kinematics;
pub(super) mod payload;
pub(super) mod rates;
pub(super) mod regressors;
pub(super) mod sensing;
pub(super) mod tip_error;

#[cfg(test)]
pub(in crate::law) mod fixture;
