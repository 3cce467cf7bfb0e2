//! Puts the board's memory layout into `OUT_DIR` as `memory.x`, where cortex-m-rt's `link.x`
//! finds it. In a workspace the linker runs from the workspace root, so a `memory.x` next to this
//! file would not be found; per-board files have distinct names so that none is picked up by
//! accident.

use std::{env, fs, path::PathBuf};

/// The only board so far: QEMU's `mps2-an386` (Cortex-M4F, 4 MiB flash, 4 MiB RAM).
const MEMORY_FILE: &str = "memory-mps2-an386.x";

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR is set by cargo"));
    fs::copy(MEMORY_FILE, out.join("memory.x")).expect("copy the board's memory file");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed={MEMORY_FILE}");
    println!("cargo:rerun-if-changed=build.rs");
}
