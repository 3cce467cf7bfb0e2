//! The small-scale granular flume (SPEC §6) in small, the smoke run of `cargo test`: about
//! 2,000 coarse-grained grains packed behind the gate, then 0.3 s of flow after it opens.
//! Checks: mass conserved to the grain, no grain through a wall, the same digest on 1 and 2
//! threads and from the packing's checkpoint file, the instruments' stream decodes, and a
//! golden digest. The full runs and their validation against SPEC §6 are in docs/flume.md.

use ringnet::experiments::{run, ModelSection, RunSettings};
use ringnet::parallel::Pool;
use ringnet::record::{Control, RunOutput};
use ringnet_core::model::granular_flume::{Grains, SmallFlumeParams};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// 4 kg of the default mixture (sand × 16, gravel × 2) behind a 0.2 m reservoir's gate,
/// the rigid barrier 0.25 m past the gate (the front reaches it at about 0.4 s: the logger's
/// trigger is tested on synthetic truth in `std-host`, `small_flume::instruments`).
fn smoke() -> SmallFlumeParams {
    let mut p = SmallFlumeParams::default();
    p.release.mass_kg = 4.0;
    p.flume.length_m = 0.45;
    p.reservoir.length_m = 0.2;
    p.packing.max_s = 0.25;
    p
}

fn flow(p: &SmallFlumeParams, checkpoint: &Path, threads: usize) -> RunOutput {
    let settings = RunSettings {
        dt_s: None,
        dt_safety: 0.8,
        duration_s: 0.3,
        output_interval_s: 0.001,
        frame_interval_s: None,
        checkpoint: Some(checkpoint.to_string_lossy().into_owned()),
    };
    let cancel = AtomicBool::new(false);
    let mut progress = |_: f64, _: f64| {};
    let pool = Pool::new(threads).unwrap();
    let mut ctl = Control {
        progress: &mut progress,
        cancel: &cancel,
        executor: &pool,
        live: None,
    };
    run(
        &ModelSection::SmallFlume(Box::new(p.clone())),
        &settings,
        None,
        &mut ctl,
    )
    .expect("flume run")
}

fn get<'a>(out: &'a RunOutput, key: &str) -> &'a serde_json::Value {
    out.summary
        .get(key)
        .unwrap_or_else(|| panic!("summary has no {key}"))
}

/// Golden digest of the smoke run (f64, x86-64 and any IEEE-754 host: the core's arithmetic
/// is deterministic, docs/determinism.md).
const SMOKE_DIGEST: &str = "0x34ae01ac9f61cc00";

#[test]
fn smoke_run_conserves_mass_is_thread_independent_and_reuses_its_packing() {
    let p = smoke();
    let dir = std::env::temp_dir().join(format!("ringnet-flume-smoke-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let checkpoint = dir.join("packing.bin");
    let _ = std::fs::remove_file(&checkpoint);

    let one = flow(&p, &checkpoint, 1);
    assert_eq!(get(&one, "packed_from_checkpoint"), false);
    assert!(checkpoint.exists(), "the packing was not kept");
    let two = flow(&p, &checkpoint, 2);
    assert_eq!(get(&two, "packed_from_checkpoint"), true);
    std::fs::remove_dir_all(&dir).ok();

    // The same bits on 1 and 2 threads, and from the checkpoint as from the packing itself.
    assert_eq!(get(&one, "digest"), get(&two, "digest"));

    // Mass to the grain: every grain drawn is in the model, none left through a wall, and
    // the model's mass is the drawn grains' mass.
    let drawn: Vec<(f64, _)> = Grains::new(&p).collect();
    let rho = p.release.density_kg_m3;
    let mass: f64 = drawn
        .iter()
        .map(|(d, _)| rho * std::f64::consts::PI / 6.0 * d * d * d)
        .sum();
    assert_eq!(get(&one, "grains").as_u64().unwrap() as usize, drawn.len());
    assert!(
        drawn.len() > 1500 && drawn.len() < 2500,
        "{} grains",
        drawn.len()
    );
    assert_eq!(get(&one, "grains_escaped"), 0);
    let total = get(&one, "total_mass_kg").as_f64().unwrap();
    assert!(
        (total - mass).abs() < 1e-12 * mass,
        "{total} kg vs {mass} kg drawn"
    );
    // The drawn mass is the release's to within one grain per class (the largest is 5.7 g).
    assert!(
        (mass - p.release.mass_kg).abs() < 2.0 * 5.7e-3,
        "{mass} kg drawn"
    );

    // The gate opened and the flow left the reservoir.
    let released = get(&one, "released_mass_kg").as_f64().unwrap();
    assert!(
        released > 0.1 * total,
        "only {released} kg past the gate after 0.3 s"
    );

    // The stream decodes completely.
    let rec = one.recording.as_ref().expect("a recording");
    let (_, bytes) = &rec.streams[0];
    let mut dec = ringnet_core::wire::FrameDecoder::new();
    let mut frames = 0;
    for f in dec.feed(bytes) {
        f.expect("a good frame");
        frames += 1;
    }
    assert!(dec.finish().is_none());
    // Untriggered in 0.3 s (the barrier is not reached): the stream holds its header, the five
    // sensors (load cell, two lasers, two cameras) and its end, nothing recorded.
    assert!(rec.summary["trigger_s"].is_null());
    assert_eq!(frames, 1 + 5 + 1);
    assert_eq!(get(&one, "digest"), SMOKE_DIGEST);
}
