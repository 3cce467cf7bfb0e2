//! Determinism: run twice, golden digests per precision, energy balance of the reference
//! model. (The firmware reproduces the host f32 digest: see firmware_qemu.rs.)

// The cases are compiled once per precision: their `as f64` casts convert in the f32 module
// and are no-ops in the f64 one.
#![allow(clippy::unnecessary_cast)]

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    const GOLDEN: u64 = 0xb8fe_4445_6417_7cda;
    include!("support/common.rs");
    include!("cases/determinism.rs");
}

mod single {
    use ringnet_core_f32 as rc;
    const IS_F32: bool = true;
    const GOLDEN: u64 = 0xac34_530e_c88b_f7f3;
    include!("support/common.rs");
    include!("cases/determinism.rs");
}
