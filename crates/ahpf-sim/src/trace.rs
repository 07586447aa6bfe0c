//! What a closed-loop run records: one [`Sample`] per control period, collected column-wise
//! in a [`Trace`]. Ground truth (from the plant) and what the controller saw or estimated are
//! kept in separate, clearly named fields.
//!
//! The fields are listed once, below, grouped by the MCAP channel that carries them: the one
//! list makes [`Sample`], the [`Trace`] columns, [`FIELDS`] (names, units, channel) and the
//! per-channel message types of [`topics`] with their JSON schemas, encoders and decoder
//! ([`crate::mcap`]). Adding a field here is the whole change (and the runner filling it).

use crate::mcap::schema::sample_schema;

sample_schema! {
    /// Joint signals of both arms (arm 1 joints 1-3, then arm 2).
    Joints = "/joints", "ahpf.Joints" {
        /// True joint angles, rad.
        q: [f64; 6],
        /// True joint rates, rad/s.
        qd: [f64; 6],
        /// Commanded (saturated) joint torques, N·m.
        tau: [f64; 6],
    }

    /// Tool tip pose and twist, true and desired.
    Tip = "/tip", "ahpf.Tip" {
        /// True tip pose `(x m, y m, θ rad)`.
        x_t: [f64; 3],
        /// Desired tip pose `(x m, y m, θ rad)`.
        x_td: [f64; 3],
        /// True tip twist `(ẋ m/s, ẏ m/s, θ̇ rad/s)`.
        xd_t: [f64; 3],
        /// Desired tip twist `(ẋ m/s, ẏ m/s, θ̇ rad/s)`.
        xd_td: [f64; 3],
    } + derived {
        /// Tip position error `x_td − x_t`, mm (for plotting; not read back).
        err_xy_mm: [f64; 2] = |s: &Sample| {
            [(s.x_td[0] - s.x_t[0]) * 1e3, (s.x_td[1] - s.x_t[1]) * 1e3]
        },
        /// Tip heading error `θ_td − θ_t`, mrad (for plotting; not read back).
        err_heading_mrad: f64 = |s: &Sample| (s.x_td[2] - s.x_t[2]) * 1e3,
    }

    /// Internal and contact forces, true and as the controller saw them.
    Forces = "/forces", "ahpf.Forces" {
        /// Desired squeeze force `λ_Id`, N.
        lambda_id: f64,
        /// Desired contact force `λ_td`, N (0 in free space).
        lambda_td: f64,
        /// True internal (squeeze) force `𝓕F_e` from the plant's wrist wrenches, N.
        lambda_i_true: f64,
        /// Internal force the controller measured (from its F/T readings), N.
        lambda_i_meas: f64,
        /// Norm of the true internal wrench outside the squeeze direction (mixed N, N·m).
        internal_other: f64,
        /// True contact force `K_t·max(d, 0)` along the normal, N.
        lambda_t_true: f64,
        /// Contact force estimated by the controller (eq. 15, signed), N.
        lambda_t_hat: f64,
        /// True tip penetration, m (≤ 0 outside; 0 in free space).
        penetration_m: f64,
        /// True unit normal at the true tip (zero in free space).
        normal: [f64; 2],
        /// Whether the controller's contact loop considered the tip in contact.
        in_contact: bool,
        /// Contact-force error integral `Δλ_Ft`, N·s.
        dl_ft: f64,
        /// Internal-force error integral `Δλ_FI`, N·s.
        dl_fi: f64,
    }

    /// Object COM and mass, true and estimated, and the adaptive parameters.
    Estimates = "/estimates", "ahpf.Estimates" {
        /// True object COM, m.
        com_true: [f64; 2],
        /// Centroid of the true grasp points and tip, m (eq. 19's fixed point).
        centroid_true: [f64; 2],
        /// COM estimate of eq. 19, m.
        com_eq19: [f64; 2],
        /// COM identified by the wrist-wrench RLS, m.
        com_rls: [f64; 2],
        /// Object mass identified by the RLS, kg.
        mass_rls_kg: f64,
        /// `θ̂_k`, m.
        theta_k: [f64; 6],
        /// `θ̂_d`, arm 1 then arm 2.
        theta_d: [f64; 18],
        /// `θ̂_Jod`.
        theta_jod: [f64; 14],
        /// `θ̂_ft`.
        theta_ft: [f64; 7],
        /// `θ̂_fI`.
        theta_fi: [f64; 7],
    }

    /// Closed-chain constraint violation and link positions.
    Chain = "/chain", "ahpf.Chain" {
        /// Closed-chain constraint violation, m.
        chain_violation_m: f64,
        /// Link frames for visualisation: for each arm the base, joints 2-3 and the
        /// end-effector, `(x, y)` m (the object COM, grasps and tip are above).
        joints_xy: [[f64; 2]; 8],
    }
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

/// One field of [`Sample`]: its name, meaning with units, and the MCAP topic carrying it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Field {
    /// The field's (and the trace column's) name.
    pub name: &'static str,
    /// Its doc comment: meaning and units.
    pub doc: &'static str,
    /// The topic whose message holds it.
    pub topic: &'static str,
    /// Per-sample shape: `[]` for a scalar, `[n]` for an array, `[n, m]` for pairs.
    pub shape: &'static [usize],
}

impl Field {
    /// The description, trimmed.
    pub fn description(&self) -> &'static str {
        self.doc.trim()
    }
}

/// The per-sample shape of a field type (see [`Field::shape`]).
pub trait Shape {
    /// `[]`, `[n]` or `[n, m]`.
    const SHAPE: &'static [usize];
}
impl Shape for f64 {
    const SHAPE: &'static [usize] = &[];
}
impl Shape for bool {
    const SHAPE: &'static [usize] = &[];
}
impl<const N: usize> Shape for [f64; N] {
    const SHAPE: &'static [usize] = &[N];
}
impl<const N: usize, const M: usize> Shape for [[f64; M]; N] {
    const SHAPE: &'static [usize] = &[N, M];
}

/// One [`Trace`] column's values, flattened sample after sample (a sample of a field of
/// shape `[n]` is `n` consecutive values, of `[n, m]` `n·m`, row-major).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Column<'a> {
    /// Numbers.
    F64(&'a [f64]),
    /// Flags.
    Bool(&'a [bool]),
}

/// A column's element type as a [`Column`].
pub trait AsColumn: Sized {
    /// The values of `v`, flattened.
    fn column(v: &[Self]) -> Column<'_>;
}
impl AsColumn for f64 {
    fn column(v: &[f64]) -> Column<'_> {
        Column::F64(v)
    }
}
impl AsColumn for bool {
    fn column(v: &[bool]) -> Column<'_> {
        Column::Bool(v)
    }
}
impl<const N: usize> AsColumn for [f64; N] {
    fn column(v: &[[f64; N]]) -> Column<'_> {
        Column::F64(v.as_flattened())
    }
}
impl<const N: usize, const M: usize> AsColumn for [[f64; M]; N] {
    fn column(v: &[[[f64; M]; N]]) -> Column<'_> {
        Column::F64(v.as_flattened().as_flattened())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_list_every_sample_field_once_in_order() {
        let v = serde_json::to_value(Sample::default()).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut names: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        assert_eq!(names[0], "t_s");
        names.sort_unstable();
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        assert_eq!(names, sorted);
        let theta_d = FIELDS.iter().find(|f| f.name == "theta_d").unwrap();
        assert_eq!((theta_d.topic, theta_d.shape), ("/estimates", &[18][..]));
        let j = FIELDS.iter().find(|f| f.name == "joints_xy").unwrap();
        assert_eq!(j.shape, &[8, 2]);
        assert!(FIELDS.iter().all(|f| !f.description().is_empty()));
    }

    #[test]
    fn trace_push_and_sample_agree() {
        let mut s = Sample::default();
        let mut t = Trace::default();
        for k in 0..3 {
            s.t_s = k as f64 * 1e-3;
            s.theta_fi[6] = k as f64;
            s.in_contact = k == 1;
            t.push(&s);
        }
        assert_eq!(t.len(), 3);
        assert_eq!(
            t.sample(1).map(|s| (s.theta_fi[6], s.in_contact)),
            Some((1.0, true))
        );
        assert_eq!(t.samples().count(), 3);
        assert!(t.sample(3).is_none());
        let cols: Vec<_> = t.columns().collect();
        assert_eq!(cols.len(), FIELDS.len());
        for (f, c) in &cols {
            let per: usize = f.shape.iter().product();
            let n = match c {
                Column::F64(v) => v.len(),
                Column::Bool(v) => v.len(),
            };
            assert_eq!(n, 3 * per, "{}", f.name);
        }
        let theta_fi = cols.iter().find(|(f, _)| f.name == "theta_fi").unwrap();
        assert_eq!(theta_fi.1, Column::F64(t.theta_fi.as_flattened()));
        let contact = cols.iter().find(|(f, _)| f.name == "in_contact").unwrap();
        assert_eq!(contact.1, Column::Bool(&[false, true, false]));
    }
}
