//! One test per equation of the law's submodules (`law/`), each against a direct evaluation:
//! the internal-wrench basis against the grasp matrix and eq. 12's projector, the integrals
//! (eqs. 23–24), the reference (eqs. 25–29), the torque against eq. 44 written with full 6×6
//! matrices, the adaptation's projection report, and contact detection's hysteresis.

#[macro_use]
mod common;

use ahpf_core::config::{
    Bounds, ConfigBuilder, ContactDetection, ContactHysteresis, ContactMass, Limits, ObjectFrame,
    Preset, Sliding,
};
use ahpf_core::grasp::{GraspGeometry, grasp_matrix, null_space_projector};
use ahpf_core::law::adaptation::project;
use ahpf_core::law::contact_state::{force_terms_active, in_contact};
use ahpf_core::law::integrals::{contact_integral, internal_integral};
use ahpf_core::law::internal::InternalBasis;
use ahpf_core::law::reference::{
    reference_joint_rates, sliding, tangent_projector, tip_reference_velocity,
};
use ahpf_core::law::torque::{TorqueTerms, internal_feedback, tip_feedback, torque};
use ahpf_core::pinv::damped_pinv3;
use ahpf_core::surface::SurfacePoint;
use ahpf_core::{Controller, Scheme};
use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3, Vector6};
use proptest::prelude::*;

fn blockdiag(a: &Matrix3<f64>, b: &Matrix3<f64>) -> SMatrix<f64, 6, 6> {
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(a);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(b);
    m
}

fn pt() -> impl Strategy<Value = Vector2<f64>> {
    (-0.5..0.5f64, -0.5..0.5f64).prop_map(|(x, y)| Vector2::new(x, y))
}

fn mat3() -> impl Strategy<Value = Matrix3<f64>> {
    proptest::array::uniform9(-1.0..1.0f64).prop_map(|a| Matrix3::from_row_slice(&a))
}

fn vec6() -> impl Strategy<Value = Vector6<f64>> {
    proptest::array::uniform6(-2.0..2.0f64).prop_map(|a| Vector6::from_row_slice(&a))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    /// `J_oᵀE_w = 0` about any reference point, `E_mᵀE_w = I`, and `E_mᵀ` annihilates the
    /// motion wrenches `range(D⁻²J_o)` of its metric; at `L = 1 m`, `E_m = E_w` and
    /// `E_mE_mᵀ = N` (eq. 12).
    #[test]
    fn internal_basis_spans_the_null_space_of_the_grasp_map(
        p1 in pt(), dp in pt(), x_o in pt(), l in 0.05..5.0f64
    ) {
        prop_assume!(dp.norm() > 0.05);
        let p2 = p1 + dp;
        let e = InternalBasis::new(&p1, &p2, l).expect("basis");
        let j_o = grasp_matrix(&(p1 - x_o), &(p2 - x_o));
        prop_assert!((j_o.transpose() * e.apply).norm() < 1e-12);
        prop_assert!((e.measure.transpose() * e.apply - Matrix3::identity()).norm() < 1e-12);
        let d_inv2 = SMatrix::<f64, 6, 6>::from_diagonal(&Vector6::new(
            1.0, 1.0, l * l, 1.0, 1.0, l * l,
        ));
        prop_assert!((e.measure.transpose() * d_inv2 * j_o).norm() < 1e-12);
        let unit = InternalBasis::new(&p1, &p2, 1.0).expect("basis");
        prop_assert!((unit.measure - unit.apply).norm() < 1e-15);
        let n = null_space_projector(&(p1 - x_o), &(p2 - x_o));
        prop_assert!((unit.measure * unit.measure.transpose() - n).norm() < 1e-12);
    }

    /// The basis' squeeze column is eq. 13's `𝓕ᵀ`.
    #[test]
    fn first_internal_direction_is_the_squeeze(p1 in pt(), dp in pt(), x_o in pt()) {
        prop_assume!(dp.norm() > 0.05);
        let p2 = p1 + dp;
        let e = InternalBasis::new(&p1, &p2, 0.3).expect("basis");
        let g = GraspGeometry::new(&p1, &p2, &(p1 + Vector2::new(0.0, 0.3)), &x_o).expect("geom");
        let col: Vector6<f64> = e.apply.column(0).into_owned();
        prop_assert!((col - g.squeeze).norm() < 1e-15);
    }

    /// `Ė_w` against a central difference of the basis of a grasp turning about its midpoint.
    #[test]
    fn internal_basis_rate_matches_a_finite_difference(
        p1 in pt(), dp in pt(), omega in -2.0..2.0f64, l in 0.1..2.0f64
    ) {
        prop_assume!(dp.norm() > 0.05);
        let p2 = p1 + dp;
        let mid = (p1 + p2) / 2.0;
        let turned = |a: f64| {
            let r = nalgebra::Rotation2::new(a);
            let e = InternalBasis::new(&(mid + r * (p1 - mid)), &(mid + r * (p2 - mid)), l)
                .expect("basis");
            e.apply
        };
        let h = 1e-6;
        let fd = (turned(omega * h) - turned(-omega * h)) / (2.0 * h);
        let e = InternalBasis::new(&p1, &p2, l).expect("basis");
        prop_assert!((e.apply_dot(omega) - fd).norm() < 1e-8);
    }

    /// Eq. 44 written with full matrices: `Ĵ_Dᵀ E(Δλ_I + γΔλ_FI)` and
    /// `(W Ĵ_D)ᵀ[e_p − c(Δλ_t + γ_tΔλ_Ft)]`, and the terms summed in the equation's order.
    #[test]
    fn torque_matches_eq_44_with_full_matrices(
        j1 in mat3(), j2 in mat3(), s in vec6(), ff in vec6(), e_cols in proptest::array::uniform3(vec6()),
        dl_i in proptest::array::uniform3(-5.0..5.0f64), dl_fi in proptest::array::uniform3(-5.0..5.0f64),
        e_p in proptest::array::uniform3(-5.0..5.0f64), c in proptest::array::uniform3(-1.0..1.0f64),
        w in proptest::array::uniform18(-1.0..1.0f64), scalars in proptest::array::uniform5(-3.0..3.0f64),
    ) {
        let [gamma, gamma_t, dl_t, dl_ft, k_p] = scalars;
        let jhat = [j1, j2];
        let jd = blockdiag(&j1, &j2);
        let e = SMatrix::<f64, 6, 3>::from_columns(&e_cols);
        let w = SMatrix::<f64, 3, 6>::from_row_slice(&w);
        let (dl_i, dl_fi) = (Vector3::from(dl_i), Vector3::from(dl_fi));
        let (e_p, c) = (Vector3::from(e_p), Vector3::from(c));
        let int_fb = internal_feedback(&jhat, &e, 3, &dl_i, &dl_fi, gamma);
        let direct_int = jd.transpose() * e * (dl_i + dl_fi * gamma);
        prop_assert!((int_fb - direct_int).norm() < 1e-10);
        // One column: the paper's squeeze term.
        let int1 = internal_feedback(&jhat, &e, 1, &dl_i, &dl_fi, gamma);
        let col: Vector6<f64> = e.column(0).into_owned();
        prop_assert!((int1 - jd.transpose() * col * (dl_i.x + gamma * dl_fi.x)).norm() < 1e-10);
        let tip_fb = tip_feedback(&jhat, &w, &e_p, &c, dl_t, gamma_t, dl_ft);
        let direct_tip = (w * jd).transpose() * (e_p - c * (dl_t + gamma_t * dl_ft));
        prop_assert!((tip_fb - direct_tip).norm() < 1e-10);
        let terms = TorqueTerms {
            k_p_s: s * k_p,
            arm_dynamics: ff,
            object_dynamics: ff * 0.5,
            internal_ff: ff * 0.25,
            contact_ff: Some(ff * 0.125),
            internal_fb: int_fb,
            tip_fb,
        };
        let tau = torque(&terms);
        let direct = s * k_p + ff + ff * 0.5 + ff * 0.25 - ff * 0.125 + direct_int + direct_tip;
        prop_assert!((tau - direct).norm() < 1e-10);
        let gated = torque(&TorqueTerms { contact_ff: None, ..terms });
        prop_assert!((gated - tau - ff * 0.125).norm() < 1e-10);
    }

    /// Eq. 26 per arm equals the 6×6 block-diagonal pseudoinverse applied to the stacked twist,
    /// and the projected `s` (eq. 29) lies in `range(Ĵ_D†G)`, is idempotent, and what it
    /// removes is orthogonal to that range.
    #[test]
    fn reference_rates_and_projected_sliding(
        q in proptest::array::uniform6(-1.5..1.5f64), xd in proptest::array::uniform3(-0.2..0.2f64),
        v_int in vec6(), qd in vec6(),
    ) {
        let cfg = ConfigBuilder::<f64>::paper(Scheme::Ahpf).build().expect("config");
        let q = Vector6::from(q);
        let jhat = cfg.arm().jacobian(&cfg.initial().theta_k, &q);
        let damping = cfg.gains().damping;
        let jp = [
            damped_pinv3(&jhat[0], &damping).expect("pinv"),
            damped_pinv3(&jhat[1], &damping).expect("pinv"),
        ];
        let p1 = Vector2::new(0.15, 0.6);
        let p2 = Vector2::new(-0.15, 0.6);
        let geom = GraspGeometry::new(&p1, &p2, &Vector2::new(0.0, 0.9), &Vector2::new(0.0, 0.7))
            .expect("geom");
        let xd = Vector3::from(xd);
        let (qd_r, v) = reference_joint_rates(&jp, &geom.g, &xd, &v_int);
        let pinv6 = blockdiag(&jp[0], &jp[1]);
        prop_assert!((qd_r - pinv6 * (geom.g * xd + v_int)).norm() < 1e-12);
        prop_assert!((v - (geom.g * xd + v_int)).norm() < 1e-15);
        let s = sliding(&qd_r, &qd, Sliding::ChainProjected, &jp, &geom.g);
        let b = pinv6 * geom.g;
        let removed = (qd_r - qd) - s;
        prop_assert!((b.transpose() * removed).norm() < 1e-8 * (1.0 + (qd_r - qd).norm()));
        let s2 = sliding(&(s + qd), &qd, Sliding::ChainProjected, &jp, &geom.g);
        prop_assert!((s2 - s).norm() < 1e-9 * (1.0 + s.norm()));
        let paper = sliding(&qd_r, &qd, Sliding::Paper, &jp, &geom.g);
        prop_assert_eq!(paper, qd_r - qd);
    }
}

#[test]
fn tangent_projector_removes_the_normal_and_keeps_the_rest() {
    let n: Vector2<f64> = Vector2::new(-0.5, -1.0).normalize();
    let n3 = Vector3::new(n.x, n.y, 0.0);
    let p = tangent_projector(&n3);
    assert!((p * n3).norm() < 1e-15);
    let t = Vector3::new(-n.y, n.x, 0.0);
    assert!((p * t - t).norm() < 1e-15);
    let heading = Vector3::new(0.0, 0.0, 1.0);
    assert!((p * heading - heading).norm() < 1e-15);
    // Eq. 25 with the projected error: the normal error no longer drives the reference.
    let x_tilde = n3 * 5e-4 + t * 1e-4;
    let xd_tr = tip_reference_velocity(&Vector3::zeros(), &(p * x_tilde), 20.0, &n3, 0.03, 0.0);
    assert!(xd_tr.dot(&n3).abs() < 1e-15);
    assert!((xd_tr - t * 2e-3).norm() < 1e-15);
}

/// The paper preset's limits.
fn paper_limits() -> Limits<f64> {
    *ConfigBuilder::<f64>::paper(Scheme::Ahpf)
        .build()
        .expect("config")
        .limits()
}

#[test]
fn contact_integral_integrates_in_contact_and_is_capped_outside() {
    let lim = paper_limits();
    let beta = 0.03;
    // In contact: Euler, bounded by ±max.
    assert_eq!(contact_integral(1.0, 2.0, 0.001, true, beta, &lim), 1.002);
    assert_eq!(
        contact_integral(19.999, 15.0, 0.1, true, beta, &lim),
        lim.max_force_integral_ns
    );
    // Out of contact: up to the approach cap v/β, then decays above it.
    let cap = lim.approach_speed_m_s / beta;
    assert!((contact_integral(cap - 1e-6, 15.0, 0.01, false, beta, &lim) - cap).abs() < 1e-12);
    let above = 2.0 * cap;
    let decayed = contact_integral(above, 15.0, 0.01, false, beta, &lim);
    assert!((decayed - above / (1.0 + lim.contact_integral_leak_per_s * 0.01)).abs() < 1e-15);
    // Internal integrals per component.
    let v = internal_integral(
        &Vector3::new(19.99, 0.0, -19.99),
        &Vector3::new(100.0, 1.0, -100.0),
        0.001,
        20.0,
    );
    assert_eq!(v, Vector3::new(20.0, 0.001, -20.0));
}

/// A NaN force error stays NaN in the integrals (so the torque is not finite and the step
/// fails, committing nothing) instead of being clamped to `−max` as `max`/`min` did.
#[test]
fn force_integrals_keep_a_nan_instead_of_clamping_it_to_a_bound() {
    let lim = paper_limits();
    let beta = 0.03;
    assert!(contact_integral(1.0, f64::NAN, 0.001, true, beta, &lim).is_nan());
    assert!(contact_integral(0.0, f64::NAN, 0.001, false, beta, &lim).is_nan());
    let v = internal_integral(
        &Vector3::new(0.5, 0.0, 0.0),
        &Vector3::new(f64::NAN, 1.0, -1e9),
        0.001,
        20.0,
    );
    assert!(v.x.is_nan());
    assert_eq!((v.y, v.z), (0.001, -20.0));
}

#[test]
fn gated_detection_needs_penetration_and_force_to_enter_and_either_to_leave() {
    let h = ContactHysteresis::<f64>::standard();
    let mode = ContactDetection::Gated(h);
    let sp = |d: f64| SurfacePoint {
        penetration_m: d,
        normal: Vector2::new(0.0, -1.0),
    };
    let deep = sp(5e-4);
    let out = sp(-1e-3);
    // A biased force estimate alone in free air: no contact.
    assert!(!in_contact(&mode, false, Some(&out), 5.0, 1.0));
    // Penetration without force (e.g. a wrong surface model): no contact.
    assert!(!in_contact(&mode, false, Some(&deep), 0.5, 1.0));
    assert!(in_contact(&mode, false, Some(&deep), 5.0, 1.0));
    // Between the thresholds the previous state is kept (no chatter).
    let between = sp(0.0);
    assert!(in_contact(&mode, true, Some(&between), 0.5, 1.0));
    assert!(!in_contact(&mode, false, Some(&between), 0.5, 1.0));
    // Either exit condition leaves.
    assert!(!in_contact(&mode, true, Some(&out), 5.0, 1.0));
    assert!(!in_contact(&mode, true, Some(&deep), 0.1, 1.0));
    assert!(!in_contact(&mode, true, None, 5.0, 1.0));
    // Gating.
    assert!(!force_terms_active(&mode, true, false));
    assert!(force_terms_active(&mode, true, true));
    let paper = ContactDetection::<f64>::ForceThreshold;
    assert!(force_terms_active(&paper, true, false));
    assert!(in_contact(&paper, false, Some(&out), 1.5, 1.0));
    assert!(!force_terms_active(&paper, false, false));
}

#[test]
fn projection_reports_a_bound_but_not_a_frozen_entry() {
    let b = Bounds::<f64, 3> {
        lo: SVector::from([0.0, 1.0, -1.0]),
        hi: SVector::from([1.0, 1.0, 1.0]),
    };
    let (p, at) = project(&b, &SVector::from([0.5, 1.0, 0.0]));
    assert_eq!(p, SVector::from([0.5, 1.0, 0.0]));
    assert!(!at, "the frozen middle entry (lo = hi) is not a bound hit");
    let (p, at) = project(&b, &SVector::from([2.0, 1.0, 0.0]));
    assert_eq!(p, SVector::from([1.0, 1.0, 0.0]));
    assert!(at);
}

#[test]
fn full_wrench_preset_validates_and_its_chpf_identifies_nothing_unless_asked() {
    let a = ConfigBuilder::<f64>::preset(Preset::FullWrench, Scheme::Ahpf)
        .build()
        .expect("config");
    let c = ConfigBuilder::<f64>::preset(Preset::FullWrench, Scheme::Chpf)
        .build()
        .expect("config");
    assert!(a.runs_rls(), "the default AHPF identifies the payload");
    assert!(
        !c.runs_rls() && c.contact_mass() == ContactMass::Fixed,
        "its CHPF is non-adaptive: guessed mass, no identification"
    );
    let c_rls = ConfigBuilder::<f64>::preset(Preset::FullWrench, Scheme::Chpf)
        .identified_payload()
        .build()
        .expect("config");
    assert!(c_rls.runs_rls() && c_rls.contact_mass() == ContactMass::Identified);
    assert_eq!(c_rls.object_frame(), ObjectFrame::Identified);
    let paper = ConfigBuilder::<f64>::paper(Scheme::Chpf)
        .build()
        .expect("config");
    assert!(!paper.runs_rls(), "the paper's CHPF does not");
    let _ = Controller::new(a);
    // Exit thresholds above the entry thresholds are rejected.
    let mut bad = ContactHysteresis::<f64>::standard();
    bad.exit_force_n = 2.0;
    let err = ConfigBuilder::<f64>::preset(Preset::FullWrench, Scheme::Ahpf)
        .detection(ContactDetection::Gated(bad))
        .build();
    assert_eq!(err, Err(ahpf_core::ConfigError::OutOfRange("detection")));
    let err = ConfigBuilder::<f64>::preset(Preset::FullWrench, Scheme::Ahpf)
        .internal(ahpf_core::config::InternalControl::Full {
            length_scale_m: 0.0,
        })
        .build();
    assert_eq!(
        err,
        Err(ahpf_core::ConfigError::NotPositive(
            "internal.length_scale_m"
        ))
    );
}
