//! Shared helpers of the workspace integration tests (the tests live in `tests/tests/`).

use ringnet::experiments::{run, ModelSection, RunSettings};
use ringnet::record::{Control, RunOutput};
use std::sync::atomic::AtomicBool;

/// Runs an experiment to the end without progress display or instruments, on the calling
/// thread.
pub fn run_experiment(model: &ModelSection, settings: &RunSettings) -> RunOutput {
    run_experiment_on(model, settings, &ringnet::parallel::Pool::Serial)
}

/// [`run_experiment`] on `pool`'s threads (the bits are the same on any number:
/// `tests/tests/threads.rs`). For a long run that the other tests of its binary wait for.
pub fn run_experiment_on(
    model: &ModelSection,
    settings: &RunSettings,
    pool: &ringnet::parallel::Pool,
) -> RunOutput {
    let cancel = AtomicBool::new(false);
    let mut progress = |_: f64, _: f64| {};
    let mut ctl = Control {
        progress: &mut progress,
        cancel: &cancel,
        executor: pool,
        live: None,
    };
    run(model, settings, None, &mut ctl).expect("run")
}

/// The run settings of a rig run for `duration_s`: the automatic step at 0.8 of the
/// estimate, a row every 2 ms.
pub fn rig_settings(duration_s: f64) -> RunSettings {
    RunSettings {
        dt_s: None,
        dt_safety: 0.8,
        duration_s,
        output_interval_s: 0.002,
        frame_interval_s: None,
        checkpoint: None,
    }
}

/// The `[model]` and `[run]` sections of a shipped scenario `examples/scenarios/<name>.toml`.
pub fn shipped_scenario(name: &str) -> (ModelSection, RunSettings) {
    let path = format!(
        "{}/../examples/scenarios/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let doc: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    (
        doc["model"].clone().try_into().unwrap(),
        doc["run"].clone().try_into().unwrap(),
    )
}
