//! The examples of ringnet: scenario files (`scenarios/`), sweep files (`sweeps/`), the Python
//! example (`python/`) and two Rust programs in `examples/`: `embed_core` (the core in
//! caller-owned memory, as firmware uses it) and `run_scenario` (a scenario file through the
//! host library). `cargo run --release -p ringnet-examples --example <name>`.
