//! The Monte-Carlo sweep: every draw replays bit for bit from its seed alone, on
//! any thread count and any split of the sweep, and bad options are typed errors. Short runs
//! (6 s: metric window [5, 6] s) keep this test fast.

use ahpf_sim::bars::Bars;
use ahpf_sim::montecarlo::{
    Draw, McError, Range, Ranges, SweepOptions, draw_seed, run_seeds, sweep, sweep_range,
};
use ahpf_sim::presets::Scheme;
use ahpf_sim::scenario::ScenarioId;

fn short() -> SweepOptions {
    SweepOptions {
        scenarios: vec![ScenarioId::S1, ScenarioId::S2],
        duration_s: 6.0,
        ..SweepOptions::default()
    }
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("pool")
}

#[test]
fn every_draw_replays_bit_for_bit_from_its_seed_on_any_thread_count_and_split() {
    let (r, o) = (Ranges::default(), short());
    let all = pool(2).install(|| sweep(&r, 11, 3, &o)).expect("sweep");
    assert_eq!(all.len(), 3);
    for (i, d) in all.iter().enumerate() {
        assert_eq!(d.index, Some(i as u64));
        assert_eq!(d.draw.seed, draw_seed(11, i as u64));
        assert_eq!(d.runs.len(), 4, "S1, S2 × AHPF, CHPF");
        for run in &d.runs {
            let m = run.metrics.as_ref().expect("metrics");
            assert!(m.internal_force_rms_n.is_some_and(f64::is_finite), "{m:?}");
            assert_eq!(run.passed(), run.failures.is_empty());
            // Every AHPF run identifies its payload, so its coverage is reported; the
            // non-adaptive CHPF identifies nothing and is not failed for it.
            assert_eq!(
                run.coverage.is_some(),
                run.controller == Scheme::Ahpf,
                "{run:?}"
            );
            if run.controller == Scheme::Chpf {
                assert!(
                    run.failures.iter().all(|f| !f.metric.contains("rls")),
                    "{run:?}"
                );
            }
        }
    }
    // The last draw alone, from its seed, on one thread.
    let seed = all[2].draw.seed;
    let again = pool(1)
        .install(|| run_seeds(&r, &[(None, seed)], &o, &|| true))
        .expect("replay");
    assert_eq!(again[0].draw, all[2].draw);
    let strip = |runs: &[ahpf_sim::montecarlo::RunRecord]| {
        runs.iter()
            .map(|x| {
                let mut x = x.clone();
                x.wall_s = 0.0;
                x
            })
            .collect::<Vec<_>>()
    };
    // Bit-identical metrics, failures and coverage (only the wall time differs).
    assert_eq!(strip(&again[0].runs), strip(&all[2].runs));
    // The same draws as a second chunk of the sweep.
    let chunk = pool(2)
        .install(|| sweep_range(&r, 11, 1, 2, &o, &|| true))
        .expect("chunk");
    assert_eq!(chunk[0].index, Some(1));
    assert_eq!(strip(&chunk[1].runs), strip(&all[2].runs));
}

#[test]
fn a_draw_that_misses_a_bar_says_which_and_by_how_much() {
    // A bar no run can meet (S1 tip RMS below 1 nm): every S1 run fails it, naming it.
    let mut o = short();
    o.scenarios = vec![ScenarioId::S1];
    o.controllers = vec![Scheme::Ahpf];
    o.bars = Bars {
        name: "impossible".into(),
        bars: vec![ahpf_sim::bars::Bar {
            metric: "tip_rms_mm".into(),
            max: 1e-6,
            applies: ahpf_sim::bars::Applies::All,
        }],
    };
    let d = sweep(&Ranges::default(), 3, 1, &o).expect("sweep");
    let f = &d[0].runs[0].failures;
    assert_eq!(f.len(), 1, "{f:?}");
    assert_eq!(f[0].metric, "tip_rms_mm");
    assert!(f[0].value.is_some_and(|v| v > 1e-6), "{f:?}");
}

#[test]
fn bad_options_and_ranges_are_typed_errors_and_nothing_runs() {
    let r = Ranges::default();
    let o = SweepOptions {
        duration_s: 4.0,
        ..SweepOptions::default()
    };
    assert!(matches!(sweep(&r, 1, 1, &o), Err(McError::Options(s)) if s.contains("duration_s")));
    let o = SweepOptions {
        controllers: vec![],
        ..SweepOptions::default()
    };
    assert!(matches!(sweep(&r, 1, 1, &o), Err(McError::Options(_))));
    let bad = Ranges {
        object_mass_kg: Range { min: 2.0, max: 1.0 },
        ..Ranges::default()
    };
    match sweep(&bad, 1, 1, &SweepOptions::default()) {
        Err(McError::Range(e)) => assert_eq!(e.field, "object_mass_kg"),
        other => panic!("{other:?}"),
    }
    let mut o = SweepOptions::default();
    o.bars.bars[0].metric = "nope".into();
    assert!(matches!(sweep(&r, 1, 1, &o), Err(McError::Bars(_))));
    // A progress callback that says stop cancels the sweep.
    let o = SweepOptions {
        duration_s: 5.5,
        scenarios: vec![ScenarioId::S1],
        ..SweepOptions::default()
    };
    assert_eq!(
        pool(1).install(|| sweep_range(&r, 1, 0, 3, &o, &|| false)),
        Err(McError::Cancelled)
    );
    // Draws themselves need no run.
    assert_eq!(Draw::of_sweep(&r, 1, 0).seed, draw_seed(1, 0));
}

/// Vision latency told to the controller is predicted over (`ConfigBuilder::vision_latency`):
/// on the design plant with a camera 2 periods late, S1's tip lags 0.25 mm per period
/// without it (the first 200-draw sweep: 0.26 / 0.51 / 0.76 mm at 1 / 2 / 3 periods, against
/// the 0.2 mm bar) and meets the bar with it. The default law without its tare maneuver: with
/// 2 periods of latency the tare itself faults out (`WrenchTooLarge`, told or not; open).
#[test]
fn known_vision_latency_is_predicted_over_so_a_delayed_camera_does_not_lag() {
    let run = |knows: bool| {
        let mut o = ahpf_sim::RunOptions::new(ScenarioId::S1, Scheme::Ahpf).expect("options");
        o.sensors.vision_latency_steps = 2;
        let no_tare = ahpf_core::estimators::RlsConfig {
            tare: None,
            ..*o.config.rls()
        };
        let latency_s = if knows { 2.0 * o.plant.dt_s } else { 0.0 };
        o.config = ahpf_core::ConfigBuilder { config: o.config }
            .rls(no_tare)
            .vision_latency(latency_s)
            .build()
            .expect("config");
        let r = ahpf_sim::Simulation::new(o)
            .expect("sim")
            .run(None)
            .expect("run");
        assert!(r.fault.is_none(), "{:?}", r.fault);
        r.metrics.tip_rms_mm.expect("tip")
    };
    let told = run(true);
    let blind = run(false);
    eprintln!("S1 tip RMS with a 2-period camera: blind {blind} mm, told {told} mm");
    assert!(blind > 0.2, "{blind}");
    assert!(told <= 0.2 && told < 0.5 * blind, "{told} vs {blind}");
}

/// Regression: the default law's tare maneuver at 12 mm (5.3/6.1 Hz) drove
/// the wrist wrenches past their 500 N limit with 2 or 3 periods of vision latency, on the
/// design plant (`WrenchTooLarge` 1–4 s into the tare, told the latency or not). The 9 mm
/// maneuver runs through, and with the latency told the S1 tip stays within its 0.2 mm bar.
#[test]
fn the_tare_maneuver_survives_a_camera_up_to_three_periods_late() {
    for steps in 1..=3usize {
        let mut o = ahpf_sim::RunOptions::new(ScenarioId::S1, Scheme::Ahpf).expect("options");
        o.sensors.vision_latency_steps = steps;
        o.config = ahpf_core::ConfigBuilder { config: o.config }
            .vision_latency(steps as f64 * o.plant.dt_s)
            .build()
            .expect("config");
        assert!(o.config.rls().tare.is_some(), "the default law tares");
        let r = ahpf_sim::Simulation::new(o)
            .expect("sim")
            .run(None)
            .expect("run");
        assert!(r.fault.is_none(), "latency {steps}: {:?}", r.fault);
        let tip = r.metrics.tip_rms_mm.expect("tip");
        assert!(tip <= 0.2, "latency {steps}: tip {tip} mm");
        // The identification pairs each delayed frame with the wrenches of its instant
        // (`WrenchDelay`): unpaired, the mass was off by 0.1 / 0.4 / 1.2 % at 1 / 2 / 3 periods.
        let mass = r.metrics.mass_rls_error_pct.expect("mass");
        let com = r.metrics.com_rls_error_mm.expect("com");
        eprintln!("latency {steps}: tip {tip:.4} mm, mass {mass:.4} %, COM {com:.4} mm");
        assert!(
            mass <= 0.05 && com <= 0.1,
            "latency {steps}: mass {mass} %, COM {com} mm"
        );
    }
}
