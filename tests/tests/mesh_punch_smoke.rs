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
    // At the shipped top speed, not paced (the shipped paced push takes minutes of wall
    // time: docs/wire-mesh.md); the shipped local damping kept. The ramp is 2 cm (the
    // shipped paced push ramps over 2 mm to its slowest speed): the load cell tares on its
    // first 50 ms, which must see the slack panel barely loaded, not struck at full speed.
    p.pace_kinetic_ratio = 0.0;
    p.ramp_m = 0.02;
    let alpha = p.local_damping;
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
    // The quasi-static ratio is recorded (its limit is the full push's check), and so are
    // the local damping and its work (a share of the platter's work, the rest in the panel).
    assert!(num("kinetic_over_work_max").is_finite());
    assert_eq!(num("local_damping"), alpha);
    let damped = num("damping_over_work");
    assert!(
        (alpha == 0.0 || damped > 0.0) && damped < 1.0,
        "damping's share {damped}"
    );
    // The plateau check: the largest tension over its element's plateau, within 5 %.
    let over = num("max_wire_tension_over_plateau");
    assert!(over > 0.0 && over <= 1.05, "{over}");
    assert_eq!(out.summary["plateau_ok"], true);
    assert_eq!(out.summary["push_complete"], true);
    let failed = num("checks_failed");
    assert_eq!(
        out.summary["checks_ok"] == true,
        failed == 0.0,
        "{:?}",
        out.summary
    );
    assert_instruments(&out);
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

/// The instruments' stream decodes to its end, with the load cell and both post-head lasers;
/// the tared load cell reads the platter's force within 5 times its 10 N rms noise, and the
/// lasers the heads' deflections within 0.3 mm.
fn assert_instruments(out: &ringnet::record::RunOutput) {
    let rec = out.recording.as_ref().expect("no instruments");
    let (name, bytes) = &rec.streams[0];
    assert_eq!(name, "punch.bin");
    let mut dec = ringnet_core::wire::FrameDecoder::new();
    let frames: Vec<_> = dec.feed(bytes).map(|f| f.unwrap()).collect();
    assert!(dec.finish().is_none());
    use ringnet_core::wire::Frame;
    let sensors = frames
        .iter()
        .filter(|f| matches!(f, Frame::Sensor(_)))
        .count();
    assert_eq!(sensors, 3, "load cell and two lasers");
    assert!(matches!(frames.last(), Some(Frame::End(_))));
    let load = rec.tables.iter().find(|t| t.name == "load_cell").unwrap();
    assert!(load.rows.len() > 100);
    for r in &load.rows {
        assert!(
            (r[1] - r[2]).abs() < 50.0,
            "load cell {} N, true {} N",
            r[1],
            r[2]
        );
    }
    let lasers = rec
        .tables
        .iter()
        .find(|t| t.name == "post_head_lasers")
        .unwrap();
    for r in &lasers.rows {
        assert!(
            (r[1] - r[2]).abs() < 3e-4 && (r[3] - r[4]).abs() < 3e-4,
            "{r:?}"
        );
    }
}

/// A paced push (1 cm, between 2 cm/s and the shipped top speed, its target far above the
/// kinetic energy's share so that it speeds up): the platter's speed, written in
/// `timeseries.csv`, stays within its bounds and is steered (it changes after the ramp).
#[test]
fn a_short_paced_punch_steers_its_speed_within_bounds() {
    let (mut model, mut run) = shipped_scenario("mesh_punch_A1_D1-6");
    let ModelSection::MeshPunch(p) = &mut model else {
        panic!("mesh_punch_A1_D1-6 is not a mesh_punch scenario");
    };
    p.push_m = 0.01;
    p.ramp_m = 0.002;
    p.pace_kinetic_ratio = 0.9;
    p.min_push_speed_mps = 0.02;
    // No approach (the shipped one holds 6 mm/s for 2 cm): the pacer steers from the ramp.
    p.approach_speed_mps = 0.0;
    let (lo, hi) = (p.min_push_speed_mps, p.push_speed_mps);
    run.duration_s = 2.0 * (p.push_m + p.ramp_m) / lo;
    run.frame_interval_s = None;
    let out = run_experiment(&model, &run);
    assert_eq!(out.summary["push_complete"], true, "{:?}", out.summary);
    let series = out.tables.iter().find(|t| t.name == "timeseries").unwrap();
    let col = series
        .columns
        .iter()
        .position(|c| c == "platter_speed_mps")
        .unwrap();
    let speeds: Vec<f64> = series.rows.iter().map(|r| r[col]).collect();
    assert!(speeds.iter().all(|&v| v > 0.0 && v <= hi), "{speeds:?}");
    let after_ramp: Vec<f64> = speeds.iter().copied().filter(|&v| v >= lo).collect();
    assert!(after_ramp.len() > 5);
    assert!(
        after_ramp.iter().any(|&v| (v - lo).abs() > 1e-9),
        "never steered off the slowest speed: {after_ramp:?}"
    );
}
