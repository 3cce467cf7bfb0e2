//! Calibration tests of SPEC §4 as scenarios that run: a single ring, a chain of three rings
//! and a 2 × 2 group pulled between bars, and the rope tensile test.

use ringnet::experiments::ModelSection;
use ringnet::record::RunOutput;
use ringnet_core::model::tensile::{RingGroup, RingTensileParams, RopeTensileParams};
use ringnet_tests::{rig_settings, run_experiment, shipped_scenario};

fn run_model(model: ModelSection, duration_s: f64) -> RunOutput {
    run_experiment(&model, &rig_settings(duration_s))
}

fn num(out: &RunOutput, key: &str) -> f64 {
    out.summary
        .get(key)
        .and_then(|v| v.as_f64())
        .unwrap_or_else(|| panic!("{key} missing or null in {:?}", out.summary))
}

/// The ring's target break load, N: a ring pulled straight between two pins breaks when each
/// of its two legs carries the bundle's tensile capacity, `2·n_w·π d²/4·σ_u` = 175.2 kN for
/// 7 × 3 mm wire of EN 10264-2 grade 1770 (σ_u = 1770 MPa). The ideal full-bundle strength:
/// it assumes the seven turns share the load equally, which the lumped bundle does by
/// construction.
fn target_break_load(p: &RingTensileParams) -> f64 {
    2.0 * p.ring.break_force()
}

/// The shipped single-ring scenario (hinged law): a soft bending domain, then a tensile
/// domain at least 20 times stiffer (tangents fitted over 5–30 % and 90–99.5 % of the
/// displacement at break), and a break load within 2 % of [`target_break_load`]: with plastic
/// hinges the bending stress is capped, so the ring must straighten and break in tension,
/// with both legs loaded; a ring that broke early at a bend or carried the load in one leg
/// would fail this by 50 %. Quasi-static: kinetic energy below 1 % of strain energy once the
/// ring carries load.
#[test]
fn single_ring_bends_then_stretches_then_breaks_at_the_bundle_strength() {
    let (model, settings) = shipped_scenario("ring_tensile");
    let out = run_experiment(&model, &settings);
    assert!(num(&out, "bonds_broken") > 0.0, "the ring did not break");
    assert_eq!(out.summary["ring_law"], "hinged");
    let ratio = num(&out, "stiffness_ratio");
    assert!(
        ratio > 20.0,
        "tensile/bending tangent stiffness ratio {ratio}"
    );
    let ModelSection::RingTensile(p) = &model else {
        panic!("ring_tensile is not a ring tensile scenario")
    };
    let target = target_break_load(p);
    let peak = num(&out, "peak_force_n");
    assert!(
        ((peak - target) / target).abs() < 0.02,
        "broke at {peak:.0} N, target {target:.0} N"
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

/// Relative change from `a` to `b`.
fn change(a: f64, b: f64) -> f64 {
    ((b - a) / a).abs()
}

/// A single hinged ring at `nodes[0]`, `nodes[1]`, …: the bending-domain stiffness, the
/// tensile-domain stiffness and the break load each change by less than 5 % from one N to the
/// next (the convergence criterion).
fn assert_single_ring_converges(nodes: &[u32]) {
    let figures: Vec<[f64; 3]> = nodes
        .iter()
        .map(|&nodes| {
            let mut p = RingTensileParams {
                pull_speed_mps: SINGLE_PULL_MPS,
                ..RingTensileParams::default()
            };
            p.ring.nodes = nodes;
            let out = run_model(ModelSection::RingTensile(p), 0.25 / SINGLE_PULL_MPS);
            assert!(num(&out, "bonds_broken") > 0.0, "N = {nodes}: no break");
            [
                num(&out, "bending_stiffness_n_per_m"),
                num(&out, "tensile_stiffness_n_per_m"),
                num(&out, "peak_force_n"),
            ]
        })
        .collect();
    for w in figures.windows(2) {
        for (k, name) in ["bending stiffness", "tensile stiffness", "break load"]
            .iter()
            .enumerate()
        {
            let c = change(w[0][k], w[1][k]);
            assert!(
                c < 0.05,
                "{name}: {} -> {} ({:.1} %)",
                w[0][k],
                w[1][k],
                100.0 * c
            );
        }
    }
}

/// The single ring converges from N = 24 to 48 (`assert_single_ring_converges`).
#[test]
fn single_ring_converges_in_nodes() {
    assert_single_ring_converges(&[24, 48]);
}

/// The next step, N = 48 to 96, measured: bending stiffness +0.8 %, tensile stiffness −2.8 %,
/// break load +1.1 %
/// (docs/barrier-model.md, "Calibration tests"). Not in `cargo test`: the 96-node ring's
/// small time step makes it the costliest run of the suite (about 2.5 minutes); run it with
/// `cargo test --test barrier_calibration -- --ignored`.
#[test]
#[ignore = "about 2.5 minutes: the N = 96 ring; run with --ignored"]
fn single_ring_converges_from_48_to_96_nodes() {
    assert_single_ring_converges(&[48, 96]);
}

/// Pull speed of the convergence runs, m/s (the shipped scenario pulls at 0.01 m/s; see
/// `single_ring_converges_in_nodes`).
const SINGLE_PULL_MPS: f64 = 0.02;

/// Ring groups pulled between bars at 24 and 48 nodes: each carries load through its links,
/// reaches a tensile domain at least 20 times stiffer than its bending domain, breaks, and
/// its break load changes by less than 10 % from N = 24 to 48. One test per group, so that
/// the two (the costliest of the suite, about 2 minutes each) run side by side.
fn assert_group_break_load_converges(group: RingGroup) {
    let loads: Vec<f64> = [24, 48]
        .iter()
        .map(|&nodes| {
            let mut p = RingTensileParams {
                group,
                pull_speed_mps: 0.1,
                ..RingTensileParams::default()
            };
            p.ring.nodes = nodes;
            let out = run_model(ModelSection::RingTensile(p), 10.0);
            assert!(
                num(&out, "bonds_broken") > 0.0,
                "{group:?} N = {nodes}: no break"
            );
            let ratio = num(&out, "stiffness_ratio");
            assert!(ratio > 20.0, "{group:?}: stiffness ratio {ratio}");
            num(&out, "peak_force_n")
        })
        .collect();
    let c = change(loads[0], loads[1]);
    assert!(
        c < 0.10,
        "{group:?}: break loads {loads:?} ({:.1} %)",
        100.0 * c
    );
}

#[test]
fn chain_of_three_breaks_at_a_load_that_converges_in_nodes() {
    assert_group_break_load_converges(RingGroup::Chain3);
}

#[test]
fn square_group_breaks_at_a_load_that_converges_in_nodes() {
    assert_group_break_load_converges(RingGroup::Square2x2);
}

/// The coarse tier (`ring.model = "coarse"`, an octagon with the uncalibrated defaults) keeps
/// the bundle's strength: its single ring breaks within 2 % of 2·F_b, as the fine ring does,
/// with both legs at F_b. (Its force–displacement curve is not the fine ring's yet:
/// docs/barrier-model.md, "The coarse tier".)
#[test]
fn coarse_single_ring_breaks_at_the_bundle_strength() {
    let mut p = RingTensileParams {
        pull_speed_mps: 0.01,
        ..RingTensileParams::default()
    };
    p.ring.model = ringnet_core::model::RingModel::Coarse;
    let out = run_model(ModelSection::RingTensile(p), 0.25 / 0.01);
    assert!(
        num(&out, "bonds_broken") > 0.0,
        "the coarse ring did not break"
    );
    let target = target_break_load(&p);
    let peak = num(&out, "peak_force_n");
    assert!(
        ((peak - target) / target).abs() < 0.02,
        "coarse ring breaks at {peak} N, target {target} N"
    );
}

/// What a transducer reads, checked on ring groups pulled quasi-statically (0.01 m/s, kinetic
/// energy below 1 % of strain energy; 12 s for the chain, 7 s for the 2 × 2 group, each long
/// enough for the bars to carry well over 50 N: about 88 N and 160 N): in equilibrium the
/// whole contact force between two linked rings is what the link transmits, so in the chain
/// of three each link's resultant equals the bar force (tolerance 1 %: the rings' inertia at
/// this pull; measured 0.05 %), and in the 2 × 2 group the two vertical links share it (2 %).
/// The transducer reading, the resultant of the normal forces alone, differs from that only
/// by the friction, so by at most μ = 0.2 (steel–steel) times the sum of the normal forces
/// (Coulomb).
/// Measured over 20 s at 0.01 m/s: the reading is 6 % (chain) and 5 % (2 × 2) above the
/// transmitted force; the sum of magnitudes, the reading used before, 11 % and 40 % above it,
/// which fails the friction bound in the 2 × 2 group (988 N against 706 N transmitted, more
/// than 0.2 × 988 N apart).
fn assert_link_reading_is_the_force_the_link_transmits(group: RingGroup, duration_s: f64) {
    let p = RingTensileParams {
        group,
        pull_speed_mps: 0.01,
        ..RingTensileParams::default()
    };
    let out = run_model(ModelSection::RingTensile(p), duration_s);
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

/// [`assert_link_reading_is_the_force_the_link_transmits`] on the chain of three.
#[test]
fn a_chain_link_reading_is_the_force_the_link_transmits() {
    assert_link_reading_is_the_force_the_link_transmits(RingGroup::Chain3, 12.0);
}

/// [`assert_link_reading_is_the_force_the_link_transmits`] on the 2 × 2 group.
#[test]
fn a_square_group_link_reading_is_the_force_the_link_transmits() {
    assert_link_reading_is_the_force_the_link_transmits(RingGroup::Square2x2, 7.0);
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
