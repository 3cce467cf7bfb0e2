//! Every shipped scenario and sweep file is valid: scenarios load and pass every check
//! `ringnet check` makes (which builds the model), sweeps plan every combination (each one
//! checked in full) with the run counts of SPEC §4's studies.

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn shipped_scenarios_are_valid() {
    for name in [
        "rockfall_test1",
        "rockfall_test2",
        "rockfall_test1_straight_rope",
        "rockfall_test2_straight_rope",
        "rockfall_test1_link",
        "rockfall_test2_link",
        "ring_tensile",
        "flume_rigid",
        "flume_embankment",
    ] {
        let path = root().join(format!("examples/scenarios/{name}.toml"));
        ringnet::scenario::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn shipped_sweeps_plan_every_run() {
    // Each point with 5 copies, the release point moved by up to ±2 mm.
    for (name, points) in [
        ("boulder_size", 4),
        ("impact_offset", 5),
        ("barrier_angle", 3),
        ("slack", 4),
    ] {
        let path = root().join(format!("examples/sweeps/{name}.toml"));
        let plan = ringnet::sweep::plan(&path).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        assert_eq!(plan.runs.len(), 5 * points, "{name}");
        let reps = plan.replicates.as_ref().expect("replicates");
        assert_eq!((reps.count, reps.spread), (5, 0.002), "{name}");
        assert!(plan.runs.iter().all(|r| r.offset.abs() <= 0.002), "{name}");
    }
}

/// The flume studies (issue 21): one run per barrier kind, per net modulus, per scaling.
#[test]
fn shipped_flume_sweeps_plan_every_run() {
    for (name, runs) in [
        ("flume_barriers", 3),
        ("flume_net_modulus", 6),
        ("flume_coarse_graining", 2),
    ] {
        let path = root().join(format!("examples/sweeps/{name}.toml"));
        let plan = ringnet::sweep::plan(&path).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        assert_eq!(plan.runs.len(), runs, "{name}");
    }
}
