//! Golden outputs: the cheap shipped scenarios run through the library as `ringnet run` runs
//! them, and every byte they write that does not depend on the wall clock is checked against
//! values written here. A refactor must not move any of them; a change that means to change
//! the results moves them on purpose, and says so in its commit.
//!
//! What each golden protects:
//! * `digest`: the bits of the world's whole state at the end of the run (time, every node's
//!   position, velocity, orientation and spin, every bond's state, every wall, every
//!   contact's history: `World::digest`, `summary.json`'s `digest`), so any change of the
//!   physics or of the order of its arithmetic;
//! * `files`: the CRC-32 (`ringnet_core::wire::crc32`) of every file the run writes, by its
//!   path in the output folder, except the plots (`*.png`, whose bytes belong to the plotting
//!   and font libraries) and the copy of the scenario (`scenario.toml`): the CSV tables, the
//!   instrument stream (`streams/instruments.bin`) and the per-sensor CSVs, the ParaView files,
//!   and `summary.json` with its wall-clock lines left out (the keys of
//!   `ringnet::sweep::WALL_CLOCK_KEYS`: `wall_s`, `compute_s`, `settle_wall_s`,
//!   `impact_wall_s`, `impact_realtime_factor`, …). The list of files is checked too, so a
//!   file that appears or goes missing fails the test.
//!
//! Which scenarios run: `rockfall_quick` (the rockfall run, the instruments and their stream:
//! 3.7 s in the test profile on a busy 2-core machine) and the three mesh rigs
//! `mesh_tensile_k1`, `mesh_tensile_k2` and `mesh_shear` (quasi-static, 2–4 s each) by
//! default, so that the file stays under about 30 s; `ring_tensile` (34 s) has its golden
//! here too but is ignored by default: `cargo test -p ringnet --test golden_outputs --
//! --include-ignored` runs all five (do that before merging a refactor of the tensile code).
//!
//! To refresh them deliberately (after a change that is meant to change results): run
//! `RINGNET_PRINT_GOLDEN=1 cargo test -p ringnet --test golden_outputs -- --nocapture
//! --include-ignored`, which prints each scenario's table in the form used below; check that
//! what moved is what the change meant to move, paste the tables over the old ones, and say
//! why in the commit. The test never rewrites its goldens itself.

use ringnet::run::{run_file, RunOptions};
use ringnet::sweep::WALL_CLOCK_KEYS;
use ringnet_core::wire::crc32;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// The golden values of one scenario: its digest and the CRC-32 of each file it writes.
struct Golden {
    digest: &'static str,
    files: &'static [(&'static str, u32)],
}

/// `summary.json`'s bytes without its wall-clock lines (pretty-printed, one key a line).
fn summary_without_wall_clock(text: &str) -> Vec<u8> {
    let mut kept = Vec::new();
    for line in text.split_inclusive('\n') {
        let key = line
            .trim_start()
            .strip_prefix('"')
            .and_then(|l| l.split_once("\":"));
        if key.is_some_and(|(k, _)| WALL_CLOCK_KEYS.contains(&k)) {
            continue;
        }
        kept.extend_from_slice(line.as_bytes());
    }
    kept
}

/// Every file under `dir` (relative paths with `/`, sorted).
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// Runs the shipped scenario `name` and returns its digest and the CRC-32 of each checked
/// file.
fn run_shipped(name: &str) -> (String, Vec<(String, u32)>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/scenarios")
        .join(format!("{name}.toml"));
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join(name);
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        force: false,
        progress: false,
        threads: 1,
    };
    let report = run_file(&path, &opts, &AtomicBool::new(false)).unwrap();
    assert!(report.complete, "{name}: the run was not complete");
    let digest = report.summary["digest"].as_str().unwrap().to_string();
    let mut files = Vec::new();
    for rel in files_under(&out_dir) {
        let rel_s = rel.to_string_lossy().replace('\\', "/");
        if rel_s.ends_with(".png") || rel_s == "scenario.toml" {
            continue;
        }
        let bytes = std::fs::read(out_dir.join(&rel)).unwrap();
        let crc = if rel_s == "summary.json" {
            crc32(&summary_without_wall_clock(
                std::str::from_utf8(&bytes).unwrap(),
            ))
        } else {
            crc32(&bytes)
        };
        files.push((rel_s, crc));
    }
    (digest, files)
}

/// Runs `name` and compares it with `golden` (or prints its table, see the module doc).
fn check(name: &str, golden: &Golden) {
    let (digest, files) = run_shipped(name);
    if std::env::var_os("RINGNET_PRINT_GOLDEN").is_some() {
        println!("// {name}\nGolden {{\n    digest: {digest:?},\n    files: &[");
        for (f, c) in &files {
            println!("        ({f:?}, {c:#010x}),");
        }
        println!("    ],\n}}");
    }
    assert_eq!(digest, golden.digest, "{name}: the world digest moved");
    let want: Vec<(String, u32)> = golden
        .files
        .iter()
        .map(|(f, c)| (f.to_string(), *c))
        .collect();
    let names = |v: &[(String, u32)]| v.iter().map(|(f, _)| f.clone()).collect::<Vec<_>>();
    assert_eq!(names(&files), names(&want), "{name}: other files written");
    for ((f, got), (_, wanted)) in files.iter().zip(&want) {
        assert_eq!(
            got, wanted,
            "{name}: the bytes of {f} moved (CRC-32 {got:#010x})"
        );
    }
}

#[test]
fn summary_filter_drops_only_wall_clock_lines() {
    let text = "{\n  \"compute_s\": 2.1,\n  \"digest\": \"0x1\",\n  \"wall_s\": 2.0\n}\n";
    assert_eq!(
        summary_without_wall_clock(text),
        b"{\n  \"digest\": \"0x1\",\n}\n".to_vec()
    );
}

#[test]
fn rockfall_quick() {
    check(
        "rockfall_quick",
        &Golden {
            digest: "0x9b4a47f637ee4b6b",
            files: &[
                ("streams/CAM_FRONT.csv", 0x75844659),
                ("streams/CAM_SIDE.csv", 0xd172e857),
                ("streams/TL01.csv", 0xf2388005),
                ("streams/TL02.csv", 0x37d818d4),
                ("streams/TL03.csv", 0xc4c6773a),
                ("streams/TL04.csv", 0x034dd29a),
                ("streams/TL05.csv", 0xa77ed2f2),
                ("streams/TL06.csv", 0x4dacc3bb),
                ("streams/TL07.csv", 0xf987f71d),
                ("streams/TL08.csv", 0x4289c2de),
                ("streams/TL09.csv", 0x17eea07c),
                ("streams/TL10.csv", 0x34ba9f0f),
                ("streams/camera_front.csv", 0xdd303b1e),
                ("streams/camera_side.csv", 0xd69d5b97),
                ("streams/instruments.bin", 0x444f706a),
                ("streams/tracking.csv", 0x97a09ce9),
                ("streams/transducer_1.csv", 0x79a63e3f),
                ("streams/transducer_10.csv", 0xf7745cce),
                ("streams/transducer_2.csv", 0x839cfd8f),
                ("streams/transducer_3.csv", 0x2ad2f848),
                ("streams/transducer_4.csv", 0x103fed80),
                ("streams/transducer_5.csv", 0xe3dbc8ba),
                ("streams/transducer_6.csv", 0x5d01f10c),
                ("streams/transducer_7.csv", 0x8dd42ca2),
                ("streams/transducer_8.csv", 0x5ece297a),
                ("streams/transducer_9.csv", 0xe7cfccb0),
                ("summary.json", 0x63a7e861),
                ("timeseries.csv", 0x17de72bb),
            ],
        },
    );
}

#[test]
#[ignore = "34 s in the test profile on a loaded 2-core machine: run with --include-ignored"]
fn ring_tensile() {
    check(
        "ring_tensile",
        &Golden {
            digest: "0x05e393809eb4b8db",
            files: &[
                ("force_displacement.csv", 0xe120395e),
                ("summary.json", 0x9d73430c),
                ("timeseries.csv", 0x7a73551a),
            ],
        },
    );
}

#[test]
fn mesh_tensile_k1() {
    check(
        "mesh_tensile_k1",
        &Golden {
            digest: "0x00dfc413bae8a2be",
            files: &[
                ("force_displacement.csv", 0x0dbe4407),
                ("summary.json", 0x6eabd795),
            ],
        },
    );
}

#[test]
fn mesh_tensile_k2() {
    check(
        "mesh_tensile_k2",
        &Golden {
            digest: "0x3ced9bb1b49bea5c",
            files: &[
                ("force_displacement.csv", 0xd864c480),
                ("summary.json", 0x405357c4),
            ],
        },
    );
}

#[test]
fn mesh_shear() {
    check(
        "mesh_shear",
        &Golden {
            digest: "0x9459e24f7c2d06f1",
            files: &[
                ("force_displacement.csv", 0x777760c1),
                ("summary.json", 0x5f1e405a),
            ],
        },
    );
}
