//! The paper's three scenarios closed-loop (the baseline acceptance bars), against the
//! simulator's ground truth. Each 10 s run takes well under a second in release.

use std::collections::HashMap;
use std::sync::OnceLock;

use ahpf::sim::bars::Bars;
use ahpf::sim::runner::{Preset, RunOptions, RunResult, Scheme, Simulation};
use ahpf::sim::scenario::ScenarioId;

fn run(id: ScenarioId, c: Scheme, gains: Preset) -> RunResult {
    let mut opts = RunOptions::new(id, c)
        .and_then(|o| o.with_gains(gains))
        .expect("options");
    if gains == Preset::FullWrench {
        // The sound-law bars are judged against the accurate plant (2 substeps of layout A:
        // joints within 2.7e-4 rad of the reference DAE, `docs/performance.md`; S1's tip
        // within 16 % of its converged reading). The default plant's S1 has its own test below.
        opts.plant.substeps = ACCURATE_SUBSTEPS;
    }
    Simulation::new(opts)
        .expect("simulation")
        .run(None)
        .expect("run")
}

type Key = (ScenarioId, Scheme, Preset);

fn all_runs() -> &'static HashMap<Key, RunResult> {
    static RUNS: OnceLock<HashMap<Key, RunResult>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let mut keys = Vec::new();
        for g in Preset::ALL {
            for id in ScenarioId::ALL {
                for c in [Scheme::Ahpf, Scheme::Chpf] {
                    keys.push((id, c, g));
                }
            }
        }
        std::thread::scope(|s| {
            let handles: Vec<_> = keys
                .iter()
                .map(|&(id, c, g)| s.spawn(move || ((id, c, g), run(id, c, g))))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("run thread"))
                .collect()
        })
    })
}

fn get(id: ScenarioId, c: Scheme, g: Preset) -> &'static RunResult {
    &all_runs()[&(id, c, g)]
}

fn m(v: Option<f64>, what: &str) -> f64 {
    v.unwrap_or_else(|| panic!("metric {what} missing"))
}

const GAINS: [Preset; 4] = Preset::ALL;
/// Substeps of the accurate plant setting (layout A, the default's 24 iterations; cheaper than
/// layout C at 4 × 8 and closer to the converged closed-loop figures).
const ACCURATE_SUBSTEPS: usize = 2;

/// The baseline bars ([`Bars::baseline`], the one definition the Monte-Carlo sweep judges with
/// too): every preset's AHPF in every scenario.
#[test]
fn every_preset_meets_issue_3s_bars_in_every_scenario() {
    let bars = Bars::baseline();
    for g in GAINS {
        for id in ScenarioId::ALL {
            let r = get(id, Scheme::Ahpf, g);
            let f = bars.judge_run(r);
            assert!(f.is_empty(), "{id:?} {g:?}: {f:#?}");
        }
    }
}

#[test]
fn s1_chpf_tracks_the_tip_5x_worse_than_ahpf() {
    for g in GAINS {
        let a = &get(ScenarioId::S1, Scheme::Ahpf, g).metrics;
        let c = &get(ScenarioId::S1, Scheme::Chpf, g).metrics;
        let tip = m(a.tip_rms_mm, "tip");
        assert!(
            m(c.tip_rms_mm, "tip") >= 5.0 * tip,
            "{g:?}: CHPF {:?} vs AHPF {tip}",
            c.tip_rms_mm
        );
    }
}

#[test]
fn chpf_is_at_least_3x_worse_in_contact_or_internal_force_in_contact_scenarios() {
    for g in GAINS {
        for id in [ScenarioId::S2, ScenarioId::S3] {
            let a = &get(id, Scheme::Ahpf, g).metrics;
            let c = &get(id, Scheme::Chpf, g).metrics;
            let contact = m(c.contact_force_rms_n, "c") >= 3.0 * m(a.contact_force_rms_n, "a");
            let internal = m(c.internal_force_rms_n, "c") >= 3.0 * m(a.internal_force_rms_n, "a");
            assert!(contact || internal, "{id:?} {g:?}: AHPF {a:?} CHPF {c:?}");
        }
    }
}

#[test]
fn s1_rls_finds_the_true_com_and_mass_and_eq19_sits_on_the_contact_centroid() {
    for g in GAINS {
        // The RLS COM within 2 mm and mass within 2 % are the baseline bars (judged above).
        let r = get(ScenarioId::S1, Scheme::Ahpf, g);
        assert!(r.extra.com_to_centroid_mm <= 1.0, "{g:?}: {:?}", r.extra);
        // eq. 19 cannot find the mass centre: it stays on the centroid, 35 mm from the COM.
        assert!(
            m(r.metrics.com_error_mm, "com") > 30.0,
            "{g:?}: {:?}",
            r.metrics
        );
    }
}

#[test]
fn every_run_is_finite_fault_free_and_keeps_the_chain_closed_within_0_1_mm() {
    for (k, r) in all_runs() {
        assert!(r.fault.is_none(), "{k:?}: {:?}", r.fault);
        assert!(r.extra.all_finite, "{k:?}");
        assert_eq!(r.trace.len(), 10_000, "{k:?}");
        let bar = Bars::baseline()
            .limit(k.0, "chain_violation_mm")
            .expect("the baseline chain bar");
        assert!(
            m(r.metrics.chain_violation_mm, "chain") <= bar,
            "{k:?}: {:?}",
            r.metrics
        );
    }
}

#[test]
fn a_rerun_reproduces_the_trace_bit_for_bit() {
    let again = run(ScenarioId::S2, Scheme::Ahpf, Preset::Paper);
    let first = get(ScenarioId::S2, Scheme::Ahpf, Preset::Paper);
    assert_eq!(again.trace, first.trace);
    let mut a = again.metrics.clone();
    a.wall_s = None;
    let mut b = first.metrics.clone();
    b.wall_s = None;
    assert_eq!(a, b);
}

/// Regression: with the paper's gains the two contact integrals disagree at steady contact,
/// `s` never vanishes and the adaptation drifts in directions the closed chain cannot observe
/// (11 N/N·m RMS of uncontrolled internal wrench in S2/S3). The consistent preset keeps it
/// near `docs/system.md`'s expected 1.
#[test]
fn consistent_gains_keep_the_uncontrolled_internal_wrench_below_2_5() {
    for id in ScenarioId::ALL {
        for c in [Scheme::Ahpf, Scheme::Chpf] {
            let r = get(id, c, Preset::Consistent);
            let other = m(r.metrics.internal_other_rms, "other");
            assert!(other <= 2.5, "{id:?} {c:?}: internal other {other}");
        }
    }
}

/// The `full-wrench` preset (issue "The law, made sound"), window [5, 10] s: every internal
/// component within 0.1 (squeeze error in N; the other two as `internal_other_rms`, N and N·m
/// at a unit length of 1 m), S1 tip within 0.05 mm, S2/S3 tangential tip within 0.2 mm and
/// contact force within 0.1 N without losing contact, and no estimate at a projection bound
/// after 1 s ([`Bars::full_wrench`]).
#[test]
fn full_wrench_controls_every_internal_direction_and_meets_the_sound_law_bars() {
    for id in ScenarioId::ALL {
        let r = get(id, Scheme::Ahpf, Preset::FullWrench);
        let f = Bars::full_wrench().judge_run(r);
        assert!(
            f.is_empty(),
            "{id:?}: {f:#?}; at bound {:?}",
            r.at_bound_after_1s
        );
    }
}

/// The fair CHPF (the same law structure, detection with hysteresis and guarded approach, but
/// every estimate frozen at its guess and no payload identification, as the paper's CHPF) is
/// at least 10× worse in tip tracking in S1, and in S2/S3 at least 10× worse in contact
/// force (its guessed 0.8 m_o biases the contact estimate by ≈ 1.7 N) and in tangential
/// tracking. With the AHPF's identified payload it would match AHPF's force errors (the
/// ablation's "CHPF + RLS" row): the force advantage is the identification's.
#[test]
fn full_wrench_fair_chpf_is_10x_worse_in_tip_and_contact_force() {
    let a = &get(ScenarioId::S1, Scheme::Ahpf, Preset::FullWrench).metrics;
    let c = &get(ScenarioId::S1, Scheme::Chpf, Preset::FullWrench).metrics;
    assert!(
        m(c.tip_rms_mm, "c") >= 10.0 * m(a.tip_rms_mm, "a"),
        "{a:?} {c:?}"
    );
    for id in [ScenarioId::S2, ScenarioId::S3] {
        let a = &get(id, Scheme::Ahpf, Preset::FullWrench).metrics;
        let c = &get(id, Scheme::Chpf, Preset::FullWrench).metrics;
        assert!(
            m(c.tip_tan_rms_mm, "c") >= 10.0 * m(a.tip_tan_rms_mm, "a"),
            "{id:?}: {a:?} {c:?}"
        );
        assert!(
            m(c.contact_force_rms_n, "c") >= 10.0 * m(a.contact_force_rms_n, "a"),
            "{id:?}: {a:?} {c:?}"
        );
        // Fair: the detection keeps it out of "contact" until it touches, so it never loses
        // contact and does not slam into the surface.
        assert_eq!(m(c.time_out_of_contact_s, "c"), 0.0, "{id:?}: {c:?}");
    }
}

/// At the default plant resolution (layout A, 1 substep × 24, the one `ahpf-sim run` uses) the
/// default law meets S1's 0.05 mm tip bar (it reads 0.022 mm there, 0.0145 at 2 substeps and
/// about 0.0125 converged; layout C at 1 substep reads 0.053, which is why C's default is 2).
#[test]
fn full_wrench_s1_tip_within_0_05_mm_at_the_default_plant_resolution() {
    let opts = RunOptions::new(ScenarioId::S1, Scheme::Ahpf)
        .and_then(|o| o.with_gains(Preset::FullWrench))
        .expect("options");
    assert_eq!(
        opts.plant.substeps,
        ahpf::sim::plant::DEFAULT_SUBSTEPS,
        "the default plant"
    );
    let r = Simulation::new(opts)
        .expect("simulation")
        .run(None)
        .expect("run");
    assert!(r.fault.is_none(), "{:?}", r.fault);
    let bar = Bars::full_wrench()
        .limit(ScenarioId::S1, "tip_rms_mm")
        .expect("the full-wrench S1 tip bar");
    assert!(m(r.metrics.tip_rms_mm, "tip") <= bar, "{:?}", r.metrics);
}

/// Regression: under the paper's law the two internal moments are uncontrolled and the
/// adaptation parks estimates at their bounds (10–12 N/N·m RMS, `θ̂_d`, `θ̂_Jod` at a bound
/// for most of the run). Pinned so the `paper` preset stays the paper's.
#[test]
fn paper_law_leaves_the_internal_moments_uncontrolled_as_the_paper_does() {
    for id in ScenarioId::ALL {
        let a = &get(id, Scheme::Ahpf, Preset::Paper).metrics;
        assert!(m(a.internal_other_rms, "other") > 5.0, "{id:?}: {a:?}");
        assert!(m(a.estimates_at_bound_s, "at bound") > 1.0, "{id:?}: {a:?}");
    }
}
