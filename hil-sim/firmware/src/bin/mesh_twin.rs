//! The mesh-panel twin's digest on the Cortex-M4F (QEMU `mps2-an386`).
//!
//! Runs `ringnet_core_f32::demo::mesh_twin_digest(MESH_TWIN_STEPS)` (a 1 m × 1 m DT wire-mesh
//! panel in the constant-width tensile rig across the pattern, stretched past the wires'
//! yield: `docs/hil.md`, "The mesh-panel twin") and logs, over defmt:
//!
//! ```text
//! digest=0x0123456789abcdef steps=3000 precision=f32
//! stack twin=… free_left=… storage=… bytes
//! ```
//!
//! The model's storage (`MeshTwinStorage`, 1.3 MB) lives on the stack, as the other twins'
//! does; the second line is the stack's high-water mark over the whole free RAM (painted at
//! boot), what of it was never touched, and the storage's size. `tests/tests/firmware_qemu.rs`
//! parses the first line and compares the digest with the host's
//! `ringnet_core_f32::demo::mesh_twin_digest(steps)`; keep its format.
#![no_std]
#![no_main]

#[path = "../runtime.rs"]
mod runtime;
#[path = "../stack.rs"]
#[allow(dead_code)]
mod stack;

use cortex_m_rt::entry;
use cortex_m_semihosting::debug::{self, EXIT_SUCCESS};
use defmt_semihosting as _;
use ringnet_core_f32::demo::{mesh_twin_digest, MeshTwinStorage, MESH_TWIN_STEPS};
use runtime::{fail, halt};

#[entry]
fn main() -> ! {
    let sp0 = stack::paint_free();
    match mesh_twin_digest(MESH_TWIN_STEPS) {
        Ok(digest) => defmt::println!(
            "digest={=u64:#018x} steps={=u32} precision={=str}",
            digest,
            MESH_TWIN_STEPS,
            ringnet_core_f32::real::PRECISION
        ),
        Err(e) => {
            defmt::println!("error: mesh twin failed: {}", e);
            fail("mesh twin failed")
        }
    }
    let (used, left) = stack::used_free(sp0);
    defmt::println!(
        "stack twin={=usize} free_left={=usize} storage={=usize} bytes",
        used,
        left,
        core::mem::size_of::<MeshTwinStorage>()
    );
    debug::exit(EXIT_SUCCESS);
    halt()
}
