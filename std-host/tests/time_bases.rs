//! The files of one rockfall run share one clock: `timeseries.csv`'s `time_s`, the ParaView
//! collections' `timestep`s and the stream CSVs' `timestamp_us` all count from the boulder's
//! release, on the same grid (1 ms for the shipped scenarios), so they join on time.
//!
//! The run is `examples/scenarios/rockfall_quick.toml` with ParaView frames every 10 ms, read
//! back from the files it wrote, as a user's script would (a few seconds in the test
//! profile).

use ringnet::run::{run_file, RunOptions};
use std::collections::BTreeSet;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// A CSV file as its header and its rows of fields.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// The column `name` of a CSV file, as numbers.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let (header, rows) = read_csv(path);
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("{}: no column {name} in {header:?}", path.display()));
    rows.iter().map(|r| r[i].parse().unwrap()).collect()
}

/// The `timestep`s of a `.pvd` collection.
fn pvd_times(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .map(|n| n.attribute("timestep").unwrap().parse().unwrap())
        .collect()
}

/// The time of the largest value of `values` (sampled at `times`).
fn time_of_peak(times: &[f64], values: &[f64]) -> f64 {
    let i = (0..values.len())
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap();
    times[i]
}

#[test]
fn pvd_timeseries_and_stream_csvs_share_the_release_clock() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let shipped =
        std::fs::read_to_string(root.join("examples/scenarios/rockfall_quick.toml")).unwrap();
    let scenario = shipped
        .replace("[run]\n", "[run]\nframe_interval_s = 0.01\n")
        .replace("paraview = false", "paraview = true");
    assert_ne!(scenario, shipped);
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("rockfall_quick.toml");
    std::fs::write(&file, scenario).unwrap();
    let out = tmp.path().join("out");
    let opts = RunOptions {
        out_dir: out.clone(),
        force: false,
        progress: false,
        threads: 1,
    };
    let report = run_file(&file, &opts, &AtomicBool::new(false)).unwrap();
    assert!(report.complete);

    // The time series: every row on the 1 ms grid, written as the decimal of its instant.
    let series = out.join("timeseries.csv");
    let times = column(&series, "time_s");
    assert!(times.len() > 50, "{} rows", times.len());
    let ms: Vec<u64> = times.iter().map(|t| (t * 1e3).round() as u64).collect();
    for (t, m) in times.iter().zip(&ms) {
        assert_eq!(*t, *m as f64 / 1e3, "row at {t} s is off the 1 ms grid");
    }
    assert!(
        ms.windows(2).all(|w| w[1] == w[0] + 1),
        "rows skip an instant"
    );
    let rows: BTreeSet<u64> = ms.iter().copied().collect();

    // The ParaView frames: every body's collection on the same rows, 10 ms apart.
    let mut frame_times = None;
    for body in ["net", "rope", "hardware", "boulder"] {
        let t = pvd_times(&out.join(format!("paraview/{body}.pvd")));
        assert!(t.len() >= 3, "{body}: {} frames", t.len());
        for x in &t {
            assert!(
                times.contains(x),
                "{body}: frame at {x} s is not a time-series row ({} … {} s)",
                times[0],
                times[times.len() - 1]
            );
            assert_eq!((x * 1e3).round() as u64 % 10, 0, "{body}: frame at {x} s");
        }
        assert_eq!(frame_times.get_or_insert(t.clone()), &t, "{body}'s frames");
    }

    // The stream's CSVs: samples and camera frames on the same grid, in µs since the release;
    // every instant of the series has its sample.
    let streams = out.join("streams");
    for (file, col) in [
        ("TL01.csv", "timestamp_us"),
        ("transducer_1.csv", "timestamp_us"),
        ("camera_side.csv", "timestamp_us"),
        ("CAM_FRONT.csv", "timestamp_us"),
    ] {
        let stamps: BTreeSet<u64> = column(&streams.join(file), col)
            .iter()
            .map(|&us| {
                assert_eq!(us % 1000.0, 0.0, "{file}: a sample at {us} µs");
                us as u64 / 1000
            })
            .collect();
        let missing: Vec<_> = rows.difference(&stamps).take(5).collect();
        assert!(
            missing.is_empty(),
            "{file}: no sample at rows {missing:?} ms"
        );
    }

    // The same instant is the same event: the true link force of the stream and the
    // series' reading of that link peak together (the series reads 1 ms means), and the
    // impact starts in both within the first contact's millisecond.
    let stream = streams.join("transducer_1.csv");
    let stream_t: Vec<f64> = column(&stream, "timestamp_us")
        .iter()
        .map(|us| us * 1e-6)
        .collect();
    let true_force = column(&stream, "true_force_n");
    let reading = column(&series, "transducer_1_n");
    let (peak_stream, peak_series) = (
        time_of_peak(&stream_t, &true_force),
        time_of_peak(&times, &reading),
    );
    assert!(
        (peak_stream - peak_series).abs() <= 2e-3,
        "TL01 peaks at {peak_stream} s in the stream, at {peak_series} s in the series"
    );
    let contact = report.summary["first_contact_s"].as_f64().unwrap();
    let impact = column(&series, "impact_force_n");
    let first_row = times[impact.iter().position(|&f| f > 0.0).unwrap()];
    assert!(
        first_row >= contact && first_row - contact <= 1e-3,
        "first contact at {contact} s, first row with a force at {first_row} s"
    );
}
