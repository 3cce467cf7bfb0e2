//! Output writers: atomic writes leave no partial or temporary file; CSV, summary.json,
//! ParaView `.vtp`/`.pvd` and PNG files are well-formed.

use ringnet::output::{self, atomic, vtk, OutputSettings, RunMeta};
use ringnet::record::{Curve, Frame, PlotSpec, PolyBody, RunOutput, Table};
use std::path::Path;

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_failed_atomic_write_leaves_no_file_and_keeps_the_old_one() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("data.csv");
    // New file: fails half-way → nothing under any name.
    let r = atomic::write_with(&path, |w| {
        w.write_all(b"half a file")?;
        anyhow::bail!("disk on fire")
    });
    assert!(r.is_err());
    assert!(names(tmp.path()).is_empty(), "{:?}", names(tmp.path()));
    // Existing file: a failed rewrite leaves it as it was.
    atomic::write_bytes(&path, b"old\n").unwrap();
    let r = atomic::write_with(&path, |w| {
        w.write_all(b"new but partial")?;
        anyhow::bail!("stopped")
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), b"old\n");
    assert_eq!(names(tmp.path()), ["data.csv"]);
    // Success replaces it.
    atomic::write_bytes(&path, b"new\n").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"new\n");
    assert_eq!(names(tmp.path()), ["data.csv"]);
}

#[test]
fn temp_paths_are_hidden_siblings_that_keep_the_extension() {
    let p = Path::new("out/plot.png");
    let t = atomic::temp_path_for(p);
    assert_eq!(t.parent(), p.parent());
    let n = t.file_name().unwrap().to_string_lossy().into_owned();
    assert!(n.starts_with(".plot.") && n.ends_with(".png"), "{n}");
    assert_ne!(t, atomic::temp_path_for(p));
}

fn sample_output(interrupted: bool) -> RunOutput {
    let mut t = Table::new("timeseries", &["time_s", "force_n", "disp_m"]);
    for i in 0..50 {
        let x = i as f64 * 1e-3;
        t.push(vec![x, (x * 40.0).sin() * 1e3, 0.1 * x + 1e-9]);
    }
    let mut summary = serde_json::Map::new();
    summary.insert("peak_force_n".into(), 1000.0.into());
    let net = PolyBody {
        name: "net".into(),
        points: vec![[0.0, 0.0, 0.0], [0.25, 0.0, 0.0], [0.5, 0.0, 0.1]],
        lines: vec![[0, 1], [1, 2]],
        point_data: vec![("speed_mps".into(), vec![0.0, 1.0, 2.0])],
        cell_data: vec![("axial_force_n".into(), vec![10.0, f64::NAN])],
    };
    let boulder = PolyBody {
        name: "boulder".into(),
        points: vec![[0.2, 0.3, 1.0]],
        lines: vec![],
        point_data: vec![("radius_m".into(), vec![0.2])],
        cell_data: vec![],
    };
    RunOutput {
        tables: vec![t],
        summary,
        plots: vec![PlotSpec {
            file: "force.png".into(),
            title: "Force".into(),
            x_label: "time, s".into(),
            y_label: "force, N".into(),
            curves: vec![
                Curve {
                    table: "timeseries".into(),
                    x: "time_s".into(),
                    y: "force_n".into(),
                    label: "force".into(),
                    band: None,
                },
                Curve {
                    table: "timeseries".into(),
                    x: "time_s".into(),
                    y: "disp_m".into(),
                    label: "disp".into(),
                    band: None,
                },
            ],
        }],
        frames: vec![
            Frame {
                time_s: 0.0,
                bodies: vec![net.clone(), boulder.clone()],
            },
            Frame {
                time_s: 0.005,
                bodies: vec![net, boulder],
            },
        ],
        interrupted,
        ..Default::default()
    }
}

#[test]
fn csv_has_a_header_row_and_round_trips_the_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sample_output(false);
    let path = tmp.path().join("t.csv");
    output::csv::write_table(&path, &out.tables[0]).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time_s,force_n,disp_m"));
    for (line, row) in lines.zip(&out.tables[0].rows) {
        let back: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        assert_eq!(&back, row, "bits must survive");
    }
    assert_eq!(text.lines().count(), 51);
    // A row of the wrong length is refused, and nothing is written.
    let mut bad = Table::new("bad", &["a", "b"]);
    bad.rows.push(vec![1.0]);
    assert!(output::csv::write_table(&tmp.path().join("bad.csv"), &bad).is_err());
    assert!(!tmp.path().join("bad.csv").exists());
}

fn parse_vtp(text: &str) -> (usize, usize, usize) {
    let doc = roxmltree::Document::parse(text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "VTKFile");
    assert_eq!(root.attribute("type"), Some("PolyData"));
    assert_eq!(root.attribute("version"), Some("0.1"));
    assert_eq!(root.attribute("byte_order"), Some("LittleEndian"));
    let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
    let np: usize = piece.attribute("NumberOfPoints").unwrap().parse().unwrap();
    let nl: usize = piece.attribute("NumberOfLines").unwrap().parse().unwrap();
    let nv: usize = piece.attribute("NumberOfVerts").unwrap().parse().unwrap();
    let count = |n: roxmltree::Node| n.text().unwrap_or("").split_whitespace().count();
    for section in ["PointData", "CellData", "Points", "Lines", "Verts"] {
        let s = piece
            .children()
            .find(|n| n.has_tag_name(section))
            .unwrap_or_else(|| panic!("{section}"));
        for a in s.children().filter(|n| n.has_tag_name("DataArray")) {
            let name = a.attribute("Name").unwrap_or("");
            let expected = match (section, name) {
                ("PointData", _) => np,
                ("CellData", _) => nl,
                ("Points", _) => 3 * np,
                ("Lines", "connectivity") => 2 * nl,
                ("Lines", _) => nl,
                ("Verts", _) => nv,
                _ => unreachable!(),
            };
            assert_eq!(count(a), expected, "{section}/{name}");
            assert_eq!(a.attribute("format"), Some("ascii"));
        }
    }
    (np, nl, nv)
}

#[test]
fn vtp_and_pvd_are_well_formed_and_consistent() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sample_output(false);
    let files = vtk::write_frames(tmp.path(), &out.frames).unwrap();
    assert_eq!(files.len(), 6);
    assert_eq!(
        names(tmp.path()),
        [
            "boulder.pvd",
            "boulder_000000.vtp",
            "boulder_000001.vtp",
            "net.pvd",
            "net_000000.vtp",
            "net_000001.vtp"
        ]
    );
    let net = std::fs::read_to_string(tmp.path().join("net_000001.vtp")).unwrap();
    assert_eq!(parse_vtp(&net), (3, 2, 0));
    assert!(net.contains("Name=\"axial_force_n\""));
    let boulder = std::fs::read_to_string(tmp.path().join("boulder_000000.vtp")).unwrap();
    assert_eq!(parse_vtp(&boulder), (1, 0, 1));

    let pvd = std::fs::read_to_string(tmp.path().join("net.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&pvd).unwrap();
    assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
    let sets: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .collect();
    assert_eq!(sets.len(), 2);
    assert_eq!(sets[1].attribute("timestep"), Some("0.005"));
    for s in sets {
        assert!(tmp.path().join(s.attribute("file").unwrap()).exists());
    }
}

#[test]
fn inconsistent_bodies_are_refused() {
    let mut b = PolyBody {
        name: "x".into(),
        points: vec![[0.0; 3]; 2],
        lines: vec![[0, 2]],
        ..Default::default()
    };
    assert!(vtk::vtp_string(&b).is_err(), "line beyond the points");
    b.lines = vec![[0, 1]];
    b.point_data = vec![("a".into(), vec![1.0])];
    assert!(vtk::vtp_string(&b).is_err(), "short point array");
    b.point_data.clear();
    b.name = "a<b>&\"c\"".into();
    b.cell_data = vec![("f<&>".into(), vec![1.0])];
    roxmltree::Document::parse(&vtk::vtp_string(&b).unwrap()).expect("names are escaped");
}

#[test]
fn write_all_writes_every_kind_and_no_temporary_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let meta = RunMeta {
        scenario: "demo".into(),
        wall_s: 1.5,
    };
    let files = output::write_all(
        &dir,
        &sample_output(true),
        &OutputSettings::default(),
        &meta,
    )
    .unwrap();
    assert_eq!(
        names(&dir),
        ["force.png", "paraview", "summary.json", "timeseries.csv"]
    );
    assert_eq!(files.len(), 3 + 6);
    let png = std::fs::read(dir.join("force.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        png.len() > 5_000,
        "a plot with text and curves, not a blank image"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["complete"], false);
    assert_eq!(s["scenario"], "demo");
    assert_eq!(s["wall_s"], 1.5);
    assert_eq!(s["peak_force_n"], 1000.0);
    for n in names(&dir)
        .iter()
        .chain(names(&dir.join("paraview")).iter())
    {
        assert!(!n.starts_with('.'), "temporary file left: {n}");
    }
    // Switched off: only summary.json.
    let dir2 = tmp.path().join("run2");
    let off = OutputSettings {
        plots: false,
        paraview: false,
        csv: false,
        streams: false,
    };
    output::write_all(&dir2, &sample_output(false), &off, &meta).unwrap();
    assert_eq!(names(&dir2), ["summary.json"]);
}

#[test]
fn a_plot_of_a_missing_column_fails_without_leaving_a_file() {
    let tmp = tempfile::tempdir().unwrap();
    let mut out = sample_output(false);
    out.plots[0].curves[0].y = "nope".into();
    let meta = RunMeta {
        scenario: "demo".into(),
        wall_s: 0.0,
    };
    let r = output::write_all(tmp.path(), &out, &OutputSettings::default(), &meta);
    assert!(r.unwrap_err().to_string().contains("nope"));
    // The other outputs are still written.
    assert_eq!(
        names(tmp.path()),
        ["paraview", "summary.json", "timeseries.csv"]
    );
}
