//! Smoke test of the wire-mesh panel punch test (issue 20): the shipped scenario
//! `mesh_punch_A1_D1-6` with the platter's travel cut to 5 cm (the full 0.5 m push is the
//! sweep's, not CI's). It checks the plumbing and the invariants a short push must already
//! hold, not the physics of the full curve (docs/wire-mesh.md has those results).

use ringnet::experiments::ModelSection;
use ringnet_tests::{run_experiment, shipped_scenario};

#[test]
fn short_punch_runs_and_reports_its_figures() {
    let (mut model, mut run) = shipped_scenario("mesh_punch_A1_D1-6");
    let ModelSection::MeshPunch(p) = &mut model else {
        panic!("mesh_punch_A1_D1-6 is not a mesh_punch scenario");
    };
    p.push_m = 0.05;
    let push_time = (p.push_m + p.ramp_m) / p.push_speed_mps;
    run.duration_s = 1.05 * push_time;
    run.frame_interval_s = None;
    let plateau = p.mesh.wire_plateau_n;
    let out = run_experiment(&model, &run);
    let num = |key: &str| {
        out.summary
            .get(key)
            .and_then(|v| v.as_f64())
            .unwrap_or_else(|| panic!("{key} missing or not a number in {:?}", out.summary))
    };
    // The platter travelled its 5 cm (to within one output interval of travel).
    let travel = num("travel_m");
    assert!((travel - 0.05).abs() < 0.002, "travel {travel} m");
    // The panel resists the push: a positive reaction at the end, and a positive work.
    assert!(num("final_force_n") > 0.0, "no reaction: {:?}", out.summary);
    assert!(num("external_work_j") > 0.0);
    // No wire carries more than its element's plateau (a double twist: two wires) + 5 %.
    let tension = num("max_wire_tension_n");
    assert!(
        tension > 0.0 && tension <= 1.05 * 2.0 * plateau,
        "max wire tension {tension} N"
    );
    // The posts take load: their heads move, by far less than the push.
    let head = num("max_post_head_deflection_m");
    assert!(head > 0.0 && head < 0.05, "post head deflection {head} m");
    // The quasi-static ratio is recorded (its limit is the full push's check).
    assert!(num("kinetic_over_work_max").is_finite());
    let curve = out
        .tables
        .iter()
        .find(|t| t.name == "force_displacement")
        .unwrap();
    assert_eq!(curve.columns, ["displacement_m", "force_n"]);
    assert!(curve.rows.len() > 10);
    assert!(out.summary["digest"].as_str().unwrap().starts_with("0x"));
    // The picture of the final wire tensions: every element of the panel, its largest
    // tension within the plateau, drawn into a PNG.
    let pic = out
        .pictures
        .iter()
        .find(|p| p.file == "wire_tensions.png")
        .expect("no wire_tensions.png picture");
    assert_eq!(pic.segments.len() as f64, num("bonds"));
    let top = pic.segments.iter().map(|s| s.value).fold(0.0, f64::max);
    assert!(
        top > 0.0 && top <= 1.05 * 2.0 * plateau,
        "largest tension {top} N"
    );
    assert_eq!(pic.circles.len(), 1);
    assert!((pic.circles[0].2 - 0.5 * num("platter_diameter_m")).abs() < 1e-12);
    let dir = std::env::temp_dir().join(format!("mesh_punch_smoke_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("wire_tensions.png");
    ringnet::output::picture::write_picture(&png, pic).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"), "not a PNG");
    std::fs::remove_dir_all(&dir).unwrap();
}
