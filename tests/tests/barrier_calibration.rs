//! Calibration tests of SPEC §4 as scenarios that run: a single ring, a chain of three rings
//! and a 2 × 2 group pulled between bars, and the rope tensile test.

use ringnet::experiments::{ModelSection, RunSettings};
use ringnet::record::RunOutput;
use ringnet_core::model::tensile::{RingGroup, RingTensileParams, RopeTensileParams};
use ringnet_tests::{run_experiment, shipped_scenario};

fn run_model(model: ModelSection, duration_s: f64) -> RunOutput {
    let settings = RunSettings {
        dt_s: None,
        dt_safety: 0.8,
        duration_s,
        output_interval_s: 0.002,
        frame_interval_s: None,
    };
    run_experiment(&model, &settings)
}

fn num(out: &RunOutput, key: &str) -> f64 {
    out.summary
        .get(key)
        .and_then(|v| v.as_f64())
        .unwrap_or_else(|| panic!("{key} missing or null in {:?}", out.summary))
}

/// The shipped single-ring scenario: a soft bending domain, then a tensile domain at least 20
/// times stiffer (tangents fitted over 5–30 % and 90–99.5 % of the displacement at break),
/// breaking by the bond criterion (the breaking bond's combined stress reaches σ_T: the
/// criterion is evaluated on the step's loads, so it lands within one step's increment,
/// 0.5 %), and quasi-static: kinetic energy below 1 % of strain energy once the ring carries
/// load.
#[test]
fn single_ring_bends_then_stretches_then_breaks_at_the_criterion() {
    let (model, settings) = shipped_scenario("ring_tensile");
    let out = run_experiment(&model, &settings);
    assert!(num(&out, "bonds_broken") > 0.0, "the ring did not break");
    let ratio = num(&out, "stiffness_ratio");
    assert!(
        ratio > 20.0,
        "tensile/bending tangent stiffness ratio {ratio}"
    );
    let stress = num(&out, "breaking_stress_pa");
    let strength = num(&out, "tensile_strength_pa");
    assert!(
        ((stress - strength) / strength).abs() < 0.005,
        "broke at {stress:e} Pa, σ_T = {strength:e}"
    );
    let ke = num(&out, "max_kinetic_to_strain");
    assert!(ke < 0.01, "not quasi-static: kinetic/strain up to {ke}");
    // The curve is written with the columns the issue names.
    let t = out
        .tables
        .iter()
        .find(|t| t.name == "force_displacement")
        .unwrap();
    assert_eq!(t.columns, vec!["displacement_m", "force_n"]);
}

/// Ring groups pulled the same way: both carry load through their links (more than 10 kN
/// at the bar: the rings are engaged, not slipping past each other) and reach a tensile
/// domain at least 20 times stiffer than their bending domain.
///
/// Known gap, not asserted: a chain of three breaks at a link at ~18 kN and the 2 × 2 group
/// at ~50 kN, against ~130 kN for the single ring; the beam bonds kinked over the other ring's
/// wire reach the calibrated σ_T much earlier than over the 10 mm bar (see the barrier model
/// notes in docs/barrier-model.md).
#[test]
fn ring_groups_carry_load_through_their_links() {
    for group in [RingGroup::Chain3, RingGroup::Square2x2] {
        let p = RingTensileParams {
            group,
            pull_speed_mps: 0.2,
            ..RingTensileParams::default()
        };
        let out = run_model(ModelSection::RingTensile(p), 3.0);
        let peak = num(&out, "peak_force_n");
        assert!(peak > 1e4, "{group:?}: peak force only {peak} N");
        let ratio = num(&out, "stiffness_ratio");
        assert!(ratio > 20.0, "{group:?}: stiffness ratio {ratio}");
    }
}

/// What a transducer reads, checked on ring groups pulled quasi-statically (0.01 m/s for
/// 12 s, kinetic energy below 1 % of strain energy): in equilibrium the whole contact force
/// between two linked rings is what the link transmits, so in the chain of three each link's
/// resultant equals the bar force (tolerance 1 %: the rings' inertia at this pull; measured
/// 0.05 %), and in the 2 × 2 group the two vertical links share it (2 %). The transducer
/// reading, the resultant of the normal forces alone, differs from that only by the
/// friction, so by at most μ = 0.2 (steel–steel) times the sum of the normal forces (Coulomb).
/// Measured over 20 s at 0.01 m/s: the reading is 6 % (chain) and 5 % (2 × 2) above the
/// transmitted force; the sum of magnitudes, the reading used before, 11 % and 40 % above it,
/// which fails the friction bound in the 2 × 2 group (988 N against 706 N transmitted, more
/// than 0.2 × 988 N apart).
#[test]
fn a_link_reading_is_the_force_the_link_transmits() {
    for group in [RingGroup::Chain3, RingGroup::Square2x2] {
        let p = RingTensileParams {
            group,
            pull_speed_mps: 0.01,
            ..RingTensileParams::default()
        };
        let out = run_model(ModelSection::RingTensile(p), 12.0);
        assert!(
            num(&out, "max_kinetic_to_strain") < 0.01,
            "{group:?}: not quasi-static"
        );
        let bar = num(&out, "links_at_peak_force_n");
        assert!(bar > 50.0, "{group:?}: the rings carry only {bar} N");
        let links = out.summary["links_at_peak"].as_array().unwrap();
        let field = |l: &serde_json::Value, k: &str| l[k].as_f64().unwrap();
        let mut vertical = 0.0;
        for l in links {
            let (reading, total, sum) = (
                field(l, "normal_resultant_n"),
                field(l, "total_resultant_n"),
                field(l, "normal_sum_n"),
            );
            assert!(
                (reading - total).abs() <= 0.2 * sum,
                "{group:?} {l}: the reading differs from the link force by more than friction"
            );
            let rings = (
                l["rings"][0].as_u64().unwrap(),
                l["rings"][1].as_u64().unwrap(),
            );
            match group {
                RingGroup::Chain3 => assert!(
                    (total - bar).abs() < 0.01 * bar,
                    "chain link {rings:?}: {total} N against {bar} N at the bar"
                ),
                // Rings 0, 1 are the bottom row, 2, 3 the top: (0, 2) and (1, 3) are vertical.
                _ if rings.1 == rings.0 + 2 => vertical += total,
                _ => {}
            }
        }
        match group {
            RingGroup::Chain3 => assert_eq!(links.len(), 2, "{links:?}"),
            _ => assert!(
                (vertical - bar).abs() < 0.02 * bar,
                "2 x 2: vertical links {vertical} N against {bar} N at the bars"
            ),
        }
    }
}

/// Rope tensile test: the back-calculated modulus (force–elongation slope × L/A) within 1 % of
/// 138 GPa. The rope's axial law is exact (EA/L per segment in series), so the error is the
/// quasi-static residual of the pull.
#[test]
fn rope_modulus_is_138_gpa() {
    let out = run_model(ModelSection::RopeTensile(RopeTensileParams::default()), 0.1);
    let e = num(&out, "modulus_pa");
    assert!(((e - 1.38e11) / 1.38e11).abs() < 0.01, "modulus {e:e}");
}
