//! The wrist-wrench RLS in closed loop on the rapier plant (S1, AHPF, 10 s), with the
//! simulator's sensor noise (the README's levels) and constant F/T biases, measured against
//! the plant's ground truth: mass, COM, the force-bias sums and the reported uncertainty.
//!
//! What is asserted is what the estimator promises (its errors inside the reported 2σ, the
//! bias sums found); the targets (COM ≤ 0.5 mm, mass ≤ 0.5 % at 10 s) are printed
//! beside the measured values, not asserted: with world-fixed biases S1's motion does not
//! carry that much information (`estimators::rls` module doc, `RLS.md`).

use ahpf_core::config::Gains;
use ahpf_core::estimators::RlsConfig;
use ahpf_core::{ConfigBuilder, Scheme};
use ahpf_sim::runner::{RunOptions, Simulation};
use ahpf_sim::scenario::ScenarioId;
use ahpf_sim::sensors::SensorConfig;
use nalgebra::{Matrix2, Vector2};

/// The README's noise levels and the given biases.
fn sensors(bias: [[f64; 3]; 2], seed: u64) -> SensorConfig {
    SensorConfig {
        ft_bias: bias,
        ..SensorConfig::readme_noise(seed)
    }
}

struct Measured {
    mass_err_pct: f64,
    sd_mass_pct: f64,
    com_err_mm: f64,
    /// COM error in the object frame, and its 1σ, mm.
    com_err_obj: Vector2<f64>,
    sd_com_obj: Vector2<f64>,
    /// Force-bias sum: estimated minus true, N.
    bias_sum_err: Vector2<f64>,
    sd_bias_sum: Vector2<f64>,
}

fn rot(a: f64) -> Matrix2<f64> {
    let (s, c) = a.sin_cos();
    Matrix2::new(c, -s, s, c)
}

fn run_s1(bias: [[f64; 3]; 2], seed: u64, rls: RlsConfig<f64>) -> Measured {
    let mut opts = RunOptions::new(ScenarioId::S1, Scheme::Ahpf).expect("options");
    opts.sensors = sensors(bias, seed);
    // The paper gains (the default) with the given RLS settings.
    opts.config = ConfigBuilder::paper(Scheme::Ahpf)
        .gains(Gains::paper())
        .rls(rls)
        .build()
        .expect("config");
    let m_true = opts.plant.params.object_mass_kg;
    let mut sim = Simulation::new(opts).expect("simulation");
    for _ in 0..sim.total_steps() {
        sim.step().expect("plant").expect("controller step");
    }
    let truth = sim.plant_state();
    let rls = sim.controller_state().rls();
    let x_t = nalgebra::Vector3::from(truth.x_t);
    let est = rls.estimate();
    let sd = rls.std_devs();
    let com_true = Vector2::from(truth.com);
    let com_est = rls.com_world(&x_t);
    let com_err_obj = rot(x_t.z).transpose() * (com_est - com_true) * 1e3;
    let [b1, b2] = rls.bias_wrenches();
    let b_true = Vector2::new(bias[0][0] + bias[1][0], bias[0][1] + bias[1][1]);
    let cov = rls.covariance();
    let var_sum = |i: usize, j: usize| cov[(i, i)] + cov[(j, j)] + 2.0 * cov[(i, j)];
    Measured {
        mass_err_pct: (est.mass_kg - m_true) / m_true * 100.0,
        sd_mass_pct: sd.mass_kg / m_true * 100.0,
        com_err_mm: (com_est - com_true).norm() * 1e3,
        com_err_obj,
        sd_com_obj: sd.tip_to_com_obj_m * 1e3,
        bias_sum_err: Vector2::new(b1.x + b2.x, b1.y + b2.y) - b_true,
        sd_bias_sum: Vector2::new(var_sum(4, 7).sqrt(), var_sum(5, 8).sqrt()),
    }
}

/// S1 with the README's noise and 2 N / 0.2 N·m biases on each wrist, three bias patterns:
/// the mass and COM errors stay inside the reported 2σ, and the horizontal force-bias sum
/// (which S1's motion separates from the weight) is found to within its reported 2σ.
#[test]
fn s1_rls_with_noise_and_ft_bias_stays_inside_its_reported_uncertainty() {
    let cases: [(&str, [[f64; 3]; 2]); 3] = [
        ("x-bias", [[2.0, 0.0, 0.2], [2.0, 0.0, 0.2]]),
        ("xy-bias", [[2.0, 2.0, 0.2], [2.0, 2.0, 0.2]]),
        ("opposed", [[2.0, -2.0, 0.2], [-2.0, 2.0, -0.2]]),
    ];
    eprintln!(
        "S1, AHPF, 10 s, README noise | mass err % (1σ) | COM err mm | COM obj err x, y mm (1σ) \
         | bias-sum err x, y N (1σ)   [issue target: COM ≤ 0.5 mm, mass ≤ 0.5 %]"
    );
    for (name, bias) in cases {
        let m = run_s1(bias, 11, RlsConfig::untared());
        // For comparison: the default (tared) prior, which cannot see the bias.
        let t = run_s1(bias, 11, RlsConfig::standard());
        eprintln!(
            "{name:8} tared prior: mass err {:+.2} %, COM err {:.2} mm",
            t.mass_err_pct, t.com_err_mm
        );
        eprintln!(
            "{name:8} | {:+.2} ({:.2}) | {:.2} | {:+.2}, {:+.2} ({:.2}, {:.2}) | {:+.3}, {:+.3} ({:.3}, {:.3})",
            m.mass_err_pct,
            m.sd_mass_pct,
            m.com_err_mm,
            m.com_err_obj.x,
            m.com_err_obj.y,
            m.sd_com_obj.x,
            m.sd_com_obj.y,
            m.bias_sum_err.x,
            m.bias_sum_err.y,
            m.sd_bias_sum.x,
            m.sd_bias_sum.y
        );
        assert!(m.mass_err_pct.abs() <= 2.0 * m.sd_mass_pct, "{name}: mass");
        assert!(
            m.com_err_obj.x.abs() <= 2.0 * m.sd_com_obj.x
                && m.com_err_obj.y.abs() <= 2.0 * m.sd_com_obj.y,
            "{name}: COM"
        );
        assert!(
            m.bias_sum_err.x.abs() <= 2.0 * m.sd_bias_sum.x && m.sd_bias_sum.x < 0.2,
            "{name}: horizontal bias sum"
        );
    }
}

/// S2 with the README's noise and a 2 N / 0.2 N·m bias on each wrist, `untared()` RLS. The
/// law's contact-force estimate (identified mass) subtracts the identified biases,
/// `λ̂ = −n·(f₁ + f₂ − b̂₁ − b̂₂ + m̂ g⃗)`; in contact after 2 s its RMS error against the
/// plant's true force stays within 2× the reported `contact_force_std` (the wrench noise
/// on top is filtered by the law). S2 reaches the surface within about a second, too soon
/// to separate the biases from the weight (and in contact their normal component is not
/// observable), so the 0.2 N needs a free-space tare before contact; the test
/// prints how far off it is.
#[test]
fn s2_bias_corrected_contact_estimate_stays_within_its_reported_bound() {
    let cases: [(&str, [[f64; 3]; 2]); 2] = [
        ("x-bias", [[2.0, 0.0, 0.2], [2.0, 0.0, 0.2]]),
        ("xy-bias", [[2.0, 2.0, 0.2], [2.0, 2.0, 0.2]]),
    ];
    for (name, bias) in cases {
        let mut opts = RunOptions::new(ScenarioId::S2, Scheme::Ahpf).expect("options");
        opts.sensors = sensors(bias, 5);
        opts.config = ConfigBuilder::paper(Scheme::Ahpf)
            .gains(Gains::paper())
            .rls(RlsConfig::untared())
            .build()
            .expect("config");
        let mut sim = Simulation::new(opts).expect("simulation");
        let (mut est2, mut force2, mut sd2, mut n) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..sim.total_steps() {
            let s = sim.step().expect("plant").expect("controller step");
            if s.t_s < 2.0 || !s.in_contact {
                continue;
            }
            let rls = sim.controller_state().rls();
            let nrm = Vector2::from(s.normal);
            est2 += (s.lambda_t_hat - s.lambda_t_true).powi(2);
            force2 += (s.lambda_t_true - s.lambda_td).powi(2);
            sd2 += rls.contact_force_std(&nrm, 9.81).powi(2);
            n += 1.0;
        }
        let (est, force, sd) = ((est2 / n).sqrt(), (force2 / n).sqrt(), (sd2 / n).sqrt());
        eprintln!(
            "S2 {name}: contact-estimate RMS error {est:.3} N, reported 1σ (mass and biases) \
             {sd:.3} N, true-force RMS error vs λ_td {force:.3} N (issue target 0.2 N), \
             over {n} samples in contact after 2 s"
        );
        assert!(n > 1000.0, "{name}: too little contact");
        assert!(
            est <= 2.0 * sd,
            "{name}: estimate error {est} outside the reported 2σ"
        );
    }
}
