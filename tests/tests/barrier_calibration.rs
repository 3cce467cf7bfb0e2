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

/// Rope tensile test: the back-calculated modulus (force–elongation slope × L/A) within 1 % of
/// 138 GPa. The rope's axial law is exact (EA/L per segment in series), so the error is the
/// quasi-static residual of the pull.
#[test]
fn rope_modulus_is_138_gpa() {
    let out = run_model(ModelSection::RopeTensile(RopeTensileParams::default()), 0.1);
    let e = num(&out, "modulus_pa");
    assert!(((e - 1.38e11) / 1.38e11).abs() < 0.01, "modulus {e:e}");
}
