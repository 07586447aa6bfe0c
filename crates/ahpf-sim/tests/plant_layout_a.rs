//! Layout A (`PlantLayout::ImpulseJoints`): the grasp wrenches recovered by redoing rapier's
//! Gram–Schmidt step are the impulses the solver put on the object. With one substep per
//! control period the object's momentum change over a step must equal the recovered wrenches
//! plus gravity and the contact force, to rounding. The raw multipliers (what the impulses would be without undoing the
//! orthogonalisation) miss this by newtons.

use ahpf_core::surface::Surface;
use ahpf_sim::plant::{Plant, PlantConfig, PlantLayout, PlantState};

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Object COM velocity from the tip twist: `v_c = v_t − ω × (p_t − c)`.
fn com_velocity(s: &PlantState) -> [f64; 2] {
    let r = [s.x_t[0] - s.com[0], s.x_t[1] - s.com[1]];
    let w = s.xd_t[2];
    [s.xd_t[0] + w * r[1], s.xd_t[1] - w * r[0]]
}

/// Residuals of the object's linear (N) and angular (N·m) momentum balance over the step
/// from `a` to `b`, with the forces of `b` acting at the object points of `a` (grasp `i` at
/// `grasp[i]` in the object frame).
fn balance(
    cfg: &PlantConfig,
    grasp: &[[f64; 2]; 2],
    a: &PlantState,
    b: &PlantState,
) -> ([f64; 2], f64) {
    let p = &cfg.params;
    let h = cfg.dt_s;
    let (va, vb) = (com_velocity(a), com_velocity(b));
    let mut lin = [0.0; 2];
    for k in 0..2 {
        let g = if k == 1 { -p.gravity_mps2 } else { 0.0 };
        let applied = b.f_e[0][k] + b.f_e[1][k] + b.contact_force[k] + p.object_mass_kg * g;
        lin[k] = p.object_mass_kg * (vb[k] - va[k]) / h - applied;
    }
    let c = a.com;
    let lever = |x: &[f64]| [x[0] - c[0], x[1] - c[1]];
    let mut moment = cross(lever(&a.x_t), b.contact_force);
    let (sn, cs) = a.object_angle.sin_cos();
    for (g, fe) in grasp.iter().zip(&b.f_e) {
        let r = [cs * g[0] - sn * g[1], sn * g[0] + cs * g[1]];
        moment += fe[2] + cross(r, [fe[0], fe[1]]);
    }
    let ang = p.object_inertia_kgm2 * (b.xd_t[2] - a.xd_t[2]) / h - moment;
    (lin, ang)
}

#[test]
fn recovered_grasp_wrenches_balance_the_object() {
    // A ceiling 1 mm into the tip at t = 0 and torques that move the chain.
    let tip = Plant::new(PlantConfig::default())
        .expect("plant")
        .state()
        .x_t;
    let env = Surface::Flat {
        point: nalgebra::Vector2::new(tip[0], tip[1] - 1e-3),
        normal: nalgebra::Vector2::new(0.0, -1.0),
    };
    for iterations in [2, 8] {
        let cfg = PlantConfig {
            environment: env,
            substeps: 1,
            solver_iterations: iterations,
            layout: PlantLayout::ImpulseJoints,
            ..PlantConfig::default()
        };
        let mut plant = Plant::new(cfg.clone()).expect("plant");
        let (mut lin_max, mut ang_max, mut contact_max, mut f_max) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut prev = plant.state();
        // At t = 0 the object angle is 0 and every joint is exact.
        let grasp: [[f64; 2]; 2] =
            std::array::from_fn(|i| [prev.x_e[i][0] - prev.com[0], prev.x_e[i][1] - prev.com[1]]);
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            let tau = [
                9.0 + 3.0 * (5.0 * t).sin(),
                2.0,
                0.3,
                -9.0,
                -2.0 + (3.0 * t).cos(),
                -0.3,
            ];
            plant.step(&tau).expect("step");
            let s = plant.state();
            let (lin, ang) = balance(&cfg, &grasp, &prev, &s);
            lin_max = lin_max.max(lin[0].abs()).max(lin[1].abs());
            ang_max = ang_max.max(ang.abs());
            contact_max = contact_max.max(s.contact_force[1].abs());
            f_max = s.f_e.iter().flatten().fold(f_max, |m, v| m.max(v.abs()));
            prev = s;
        }
        println!(
            "{iterations} iterations: object balance residual max {lin_max:.2e} N, \
             {ang_max:.2e} N·m (wrenches up to {f_max:.1}, contact up to {contact_max:.1} N)"
        );
        assert!(contact_max > 10.0 && f_max > 5.0, "too little load");
        assert!(lin_max < 1e-8, "linear residual {lin_max} N");
        assert!(ang_max < 1e-9, "angular residual {ang_max} N·m");
    }
}
