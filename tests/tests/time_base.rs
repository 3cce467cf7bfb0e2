//! Every output of a rockfall run counts time from the boulder's release: the time series,
//! the ParaView frames and `first_contact_s` share one clock (`docs/scenario.md`).

use ringnet_tests::{run_experiment, shipped_scenario};

/// The shortened shipped scenario with a ParaView frame every 10 ms: each frame's time is the
/// time of a time-series row (both are instants of the output grid since the release, 10 ms
/// a multiple of 1 ms), and the first contact lies inside the series. Frames stamped on
/// another clock (the barrier world's, which leaves out the approach and counts the settle)
/// would be off by seconds. `std-host/tests/time_bases.rs` checks the same in the written
/// files, with the instrument stream.
#[test]
fn frames_rows_and_first_contact_share_the_release_clock() {
    let (model, mut settings) = shipped_scenario("rockfall_quick");
    settings.frame_interval_s = Some(0.01);
    let out = run_experiment(&model, &settings);
    let series = out
        .tables
        .iter()
        .find(|t| t.name == "timeseries")
        .expect("a time series");
    let times: Vec<f64> = series.rows.iter().map(|r| r[0]).collect();
    assert!(out.frames.len() >= 3, "{} frames", out.frames.len());
    for f in &out.frames {
        let nearest = times
            .iter()
            .map(|t| (t - f.time_s).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest == 0.0,
            "frame at {} s is {nearest} s from every row ({} … {} s)",
            f.time_s,
            times[0],
            times[times.len() - 1]
        );
    }
    let contact = out.summary["first_contact_s"].as_f64().unwrap();
    assert!(
        times[0] <= contact && contact <= times[times.len() - 1],
        "first contact at {contact} s outside the series"
    );
}
