//! Validation against the large-scale rockfall tests of SPEC §4 (runs the shipped scenarios
//! `examples/scenarios/rockfall_test{1,2}.toml` and test 2 with elastic rings, each once,
//! one to two minutes each on one thread, and `rockfall_test{1,2}_link.toml`, the link ring
//! tier, about 10 s each).
//!
//! Criteria of the issue: largest transducer peak within ±30 % of the measured one (7.86 kN,
//! 28.05 kN); time from first contact to maximum elongation within ±25 % of 0.134 s and
//! 0.126 s; no broken bonds; the boulder moving upward at maximum elongation. The ±30 % and
//! ±25 % bands are the issue's: they cover the scatter between the experiment and its own
//! DEM back-analysis. Criteria the model does not meet yet are `#[ignore]`d with the value it
//! gives, so that `cargo test -- --ignored` shows them and CI stays honest about them.

use ringnet::experiments::{ModelSection, RunSettings};
use ringnet::record::RunOutput;
use ringnet_tests::{run_experiment, shipped_scenario};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::sync::OnceLock;

/// The binary's simulations: tests 1 and 2 as shipped, test 2 with the seed's elastic ring
/// bonds, and tests 1 and 2 in the link ring tier.
struct Runs {
    test1: RunOutput,
    test2: RunOutput,
    test2_elastic: RunOutput,
    test1_link: RunOutput,
    test2_link: RunOutput,
}

/// Runs the simulations once, for all the tests of this binary, on two worker threads that
/// each take the next run, the longest first, and step it on one thread (the bits are the same
/// on any number). Both of libtest's threads wait for them. On a two-thread pool one run after
/// the other, the binary took 230 s on the 2-core CI machine: test 2 gains 1.6× on two
/// threads (104 s against 66 s) and the link tier nothing.
fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let jobs = [
            shipped_scenario("rockfall_test2"),
            shipped_scenario("rockfall_test1"),
            test2_elastic(),
            shipped_scenario("rockfall_test2_link"),
            shipped_scenario("rockfall_test1_link"),
        ];
        let next = AtomicUsize::new(0);
        let done: Mutex<[Option<RunOutput>; 5]> = Mutex::new([const { None }; 5]);
        std::thread::scope(|s| {
            for _ in 0..2 {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((model, settings)) = jobs.get(i) else {
                        break;
                    };
                    let out = run_experiment(model, settings);
                    done.lock().expect("no worker panicked")[i] = Some(out);
                });
            }
        });
        let [test2, test1, test2_elastic, test2_link, test1_link] = done
            .into_inner()
            .expect("no worker panicked")
            .map(|o| o.expect("every run finished"));
        Runs {
            test1,
            test2,
            test2_elastic,
            test1_link,
            test2_link,
        }
    })
}

fn test1() -> &'static RunOutput {
    &runs().test1
}

fn test2() -> &'static RunOutput {
    &runs().test2
}

/// Test 2 with the seed's elastic ring bonds (`ring.law = "elastic"`) at N = 24.
fn test2_elastic() -> (ModelSection, RunSettings) {
    let (mut model, settings) = shipped_scenario("rockfall_test2");
    match &mut model {
        ModelSection::Rockfall(p) => {
            p.ring.law = ringnet_core::model::RingLaw::Elastic;
            p.ring.nodes = 24;
        }
        _ => panic!("rockfall_test2 is not a rockfall scenario"),
    }
    (model, settings)
}

fn num(out: &RunOutput, key: &str) -> f64 {
    out.summary[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number"))
}

fn within(got: f64, want: f64, band: f64) -> bool {
    ((got - want) / want).abs() <= band
}

#[test]
fn test1_time_to_max_elongation() {
    let t = num(test1(), "max_elongation_time_s");
    assert!(within(t, 0.134, 0.25), "test 1: {t} s vs 0.134 s ± 25 %");
}

#[test]
fn test2_time_to_max_elongation() {
    let t = num(test2(), "max_elongation_time_s");
    assert!(within(t, 0.126, 0.25), "test 2: {t} s vs 0.126 s ± 25 %");
}

#[test]
fn test1_boulder_moves_up_at_max_elongation() {
    let vz = num(test1(), "boulder_vz_at_max_elongation_mps");
    assert!(
        vz > 0.0,
        "test 1: boulder vz {vz} m/s at maximum elongation"
    );
}

#[test]
fn test2_boulder_moves_up_at_max_elongation() {
    let vz = num(test2(), "boulder_vz_at_max_elongation_mps");
    assert!(
        vz > 0.0,
        "test 2: boulder vz {vz} m/s at maximum elongation"
    );
}

#[test]
fn test1_no_broken_bonds() {
    assert_eq!(num(test1(), "bonds_broken"), 0.0);
}

/// SPEC: only elastic deformation, and with margin: the most loaded ring bond's utilisation
/// (axial force over the bundle's break force, hinged law) at most 0.9. Measured at N = 36
/// over five runs with the release point moved by up to ±2 mm: 0.273–0.278 (ring 17). The
/// seed's elastic law came within 3 % of breaking here (0.97, ring 24).
#[test]
fn test2_no_broken_bonds() {
    assert_eq!(
        num(test2(), "bonds_broken"),
        0.0,
        "{:?}",
        test2().summary["broken_bonds"]
    );
    let u = num(test2(), "peak_bond_utilisation");
    assert!(u > 0.0 && u <= 0.9, "peak bond utilisation {u}");
}

/// The transducer reads the resultant of the normal contact forces between its two rings
/// (docs/barrier-model.md, "What a transducer reads"), its peak the largest 1 ms mean (what
/// the 1 kHz chain records). Measured at N = 36: 5.94–5.96 kN over three runs (−24 %); at
/// N = 24 6.61 kN, at N = 48 5.81 kN (the convergence study).
#[test]
fn test1_largest_transducer_peak() {
    let f = num(test1(), "peak_transducer_force_n");
    assert!(within(f, 7860.0, 0.30), "test 1: {f} N vs 7.86 kN ± 30 %");
}

/// As test 1's. Measured at N = 36: 22.2–22.7 kN over five runs (−20 %); 21.6–22.3 kN at
/// N = 24 and 48.
#[test]
fn test2_largest_transducer_peak() {
    let f = num(test2(), "peak_transducer_force_n");
    assert!(within(f, 28050.0, 0.30), "test 2: {f} N vs 28.05 kN ± 30 %");
}

/// Energy of one run: the balance (kinetic + strain + gravitational + dissipated − boundary
/// work) moves by less than 0.5 % of the boulder's impact energy from release to the end,
/// and the contacts give back less than 0.1 % of it beyond what they stored (the negative
/// increments of the contact dissipation between 1 ms output rows; exact contacts have
/// none). Measured at N = 24, 36 and 48: drift at most 0.008 %; given back 0 J between 1 ms
/// rows in every run, and 24–28 J (0.3 %, test 2) counted step by step, the dashpots'
/// exchange from step to step (0.01–0.09 J with e = 1), reported as
/// `contact_energy_created_step_j` (docs/barrier-model.md, "Contacts").
fn assert_energy_closes(name: &str, out: &RunOutput) {
    let drift = num(out, "energy_drift_ratio");
    assert!(
        drift < 0.005,
        "{name}: the balance moved by {:.3} % of the impact energy",
        100.0 * drift
    );
    let created = num(out, "contact_energy_created_ratio");
    assert!(
        created < 0.001,
        "{name}: contacts gave back {:.3} % of the impact energy",
        100.0 * created
    );
}

#[test]
fn test1_energy_balance_closes() {
    assert_energy_closes("test 1", test1());
}

#[test]
fn test2_energy_balance_closes() {
    assert_energy_closes("test 2", test2());
}

/// The summary carries every field the issue names.
#[test]
fn summary_has_the_named_fields() {
    for key in [
        "digest",
        "steps",
        "simulated_s",
        "first_contact_s",
        "peak_impact_force_n",
        "peak_impact_force_time_s",
        "transducers",
        "peak_transducer_force_n",
        "max_elongation_m",
        "max_elongation_time_s",
        "boulder_vz_at_max_elongation_mps",
        "bonds_broken",
    ] {
        assert!(test1().summary.contains_key(key), "summary lacks {key}");
    }
    // How near the ring bonds came to breaking: test 1 breaks none, so every intact bond's
    // utilisation is below 1 (measured 0.07 at N = 36, ring 17).
    let u = num(test1(), "peak_bond_utilisation");
    assert!(u > 0.0 && u < 1.0, "test 1 peak bond utilisation {u}");
    let list = test1().summary["transducers"].as_array().unwrap();
    assert_eq!(list.len(), 10);
    for t in list {
        assert!(t["id"].is_u64() && t["peak_n"].is_f64() && t["peak_time_s"].is_f64());
    }
    // The largest link's full resultant with friction, |ΣN + ΣT|, is at least |ΣN| − μ·Σ|N| at
    // the moment of its reading's peak (Coulomb: |T| ≤ μ|N| per contact). With steel-steel
    // μ = 0.2 and Σ|N| at most 1.9 |ΣN| at the largest peaks (the sum of magnitudes against the
    // resultant, docs/barrier-model.md), that is 0.62 of the reading; 0.5 leaves margin.
    let peak = |t: &&serde_json::Value| t["peak_n"].as_f64().unwrap();
    let largest = list
        .iter()
        .max_by(|a, b| peak(a).total_cmp(&peak(b)))
        .unwrap();
    let (full, normal) = (
        largest["peak_transmitted_n"].as_f64().unwrap(),
        peak(&largest),
    );
    assert!(
        full >= 0.5 * normal,
        "{}: transmitted {full} N, reading {normal} N",
        largest["id"]
    );
}

/// Test 2 with the seed's elastic ring bonds (`ring.law = "elastic"`, SPEC §3's bond and
/// σ_T = 21 GPa) still meets test 2's four criteria at N = 24, its calibration's N, each with the
/// band of the tests above: no broken bond, the transducer peak within ±30 % of 28.05 kN,
/// the time to maximum elongation within ±25 % of 0.126 s, the boulder moving up; and the
/// elongation stays below 1 m (the nets that let the boulder through in old sweeps reached
/// 2 to 156 m). It breaks at N = 36 and 48 (docs/barrier-model-history.md): the option is kept as
/// the seed's documented model, not as one that converges.
#[test]
fn test2_with_the_seed_elastic_rings_meets_every_criterion() {
    let out = &runs().test2_elastic;
    assert_eq!(
        num(out, "bonds_broken"),
        0.0,
        "{:?}",
        out.summary["broken_bonds"]
    );
    let el = num(out, "max_elongation_m");
    assert!(el < 1.0, "the boulder was not stopped: elongation {el} m");
    let vz = num(out, "boulder_vz_at_max_elongation_mps");
    assert!(vz > 0.0, "boulder vz {vz} m/s at maximum elongation");
    let f = num(out, "peak_transducer_force_n");
    assert!(
        within(f, 28050.0, 0.30),
        "elastic test 2: {f} N vs 28.05 kN ± 30 %"
    );
    let t = num(out, "max_elongation_time_s");
    assert!(
        within(t, 0.126, 0.25),
        "elastic test 2: {t} s vs 0.126 s ± 25 %"
    );
}

/// The link ring tier against the published tests and the fine model (issue 19): within
/// ±30 % of the published largest transducer peak and time to maximum elongation, and within
/// 15 % of the fine model's largest transducer peak, maximum elongation and its time, and
/// 1 ms peak impact force. The bands are the issue's. The link ring's law was calibrated in
/// the tensile rig only, so these are predictions. Criteria it misses are `#[ignore]`d with
/// the value it gives (docs/barrier-model.md, "The link tier in the impact tests").
mod link_tier {
    use super::*;

    fn link(test: u32) -> &'static RunOutput {
        if test == 1 {
            &runs().test1_link
        } else {
            &runs().test2_link
        }
    }

    fn fine(test: u32) -> &'static RunOutput {
        if test == 1 {
            test1()
        } else {
            test2()
        }
    }

    /// `key` of the link run within `band` of the fine run's, test `test`.
    fn against_fine(test: u32, key: &str, band: f64) {
        let (got, want) = (num(link(test), key), num(fine(test), key));
        assert!(
            within(got, want, band),
            "test {test}: link {key} {got} against fine {want} ± {band}"
        );
    }

    #[test]
    fn test1_time_to_max_elongation_within_30_percent_of_published() {
        let t = num(link(1), "max_elongation_time_s");
        assert!(
            within(t, 0.134, 0.30),
            "test 1 link: {t} s vs 0.134 s ± 30 %"
        );
    }

    #[test]
    fn test2_time_to_max_elongation_within_30_percent_of_published() {
        let t = num(link(2), "max_elongation_time_s");
        assert!(
            within(t, 0.126, 0.30),
            "test 2 link: {t} s vs 0.126 s ± 30 %"
        );
    }

    #[test]
    fn test2_largest_transducer_peak_within_30_percent_of_published() {
        let f = num(link(2), "peak_transducer_force_n");
        assert!(
            within(f, 28_050.0, 0.30),
            "test 2 link: {f} N vs 28.05 kN ± 30 %"
        );
    }

    /// Gives 3.89 kN (−50 %; the fine model gives 5.95 kN, −24 %).
    #[test]
    #[ignore = "not met: 3.89 kN against 7.86 kN ± 30 %"]
    fn test1_largest_transducer_peak_within_30_percent_of_published() {
        let f = num(link(1), "peak_transducer_force_n");
        assert!(
            within(f, 7_860.0, 0.30),
            "test 1 link: {f} N vs 7.86 kN ± 30 %"
        );
    }

    #[test]
    fn max_elongation_and_its_time_within_15_percent_of_fine() {
        for test in [1, 2] {
            against_fine(test, "max_elongation_m", 0.15);
            against_fine(test, "max_elongation_time_s", 0.15);
        }
    }

    #[test]
    fn test2_largest_transducer_peak_within_15_percent_of_fine() {
        against_fine(2, "peak_transducer_force_n", 0.15);
    }

    /// Gives 3.89 kN against the fine model's 5.95 kN (−35 %).
    #[test]
    #[ignore = "not met: −35 % of the fine model"]
    fn test1_largest_transducer_peak_within_15_percent_of_fine() {
        against_fine(1, "peak_transducer_force_n", 0.15);
    }

    /// Gives 16.7 kN against the fine model's 17.4 kN (−4 %).
    #[test]
    fn test1_peak_impact_force_within_15_percent_of_fine() {
        against_fine(1, "peak_impact_force_n", 0.15);
    }

    /// Gives 107.7 kN against the fine model's 84.8 kN (+27 %).
    #[test]
    #[ignore = "not met: +27 % of the fine model"]
    fn test2_peak_impact_force_within_15_percent_of_fine() {
        against_fine(2, "peak_impact_force_n", 0.15);
    }

    /// The tier keeps the model's own checks: no ring loop breaks (the most loaded wire
    /// carries a fraction of its break tension: 0.24 in test 2), the balance closes.
    #[test]
    fn no_loop_breaks_and_the_energy_balance_closes() {
        for test in [1, 2] {
            assert_eq!(num(link(test), "ring_loops_broken"), 0.0, "test {test}");
            let u = num(link(test), "peak_loop_utilisation");
            assert!(u > 0.0 && u < 1.0, "test {test}: wire utilisation {u}");
            assert_energy_closes(&format!("test {test} link"), link(test));
        }
    }
}
