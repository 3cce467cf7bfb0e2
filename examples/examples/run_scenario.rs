//! Running a scenario from Rust with the host library, as `ringnet run` does.
//!
//! Loads a scenario file (validated before anything runs: a bad key or value comes back as an
//! error naming the file, line, key and allowed range), simulates it and prints a few
//! figures of its summary. Nothing is written to disk.
//!
//! ```sh
//! cargo run --release -p ringnet-examples --example run_scenario -- examples/scenarios/rockfall_quick.toml
//! ```

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

fn main() -> anyhow::Result<()> {
    let path: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| "examples/scenarios/rockfall_quick.toml".into());
    let scenario = ringnet::scenario::load(&path)?;
    let cancel = AtomicBool::new(false);
    let (out, wall_s) = ringnet::run::simulate(&scenario, &mut |_, _| {}, &cancel)?;
    println!("{} in {wall_s:.1} s", path.display());
    for key in [
        "digest",
        "first_contact_s",
        "peak_impact_force_n",
        "peak_transducer_force_n",
        "max_elongation_m",
    ] {
        if let Some(v) = out.summary.get(key) {
            println!("  {key} = {v}");
        }
    }
    Ok(())
}
