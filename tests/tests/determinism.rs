//! Determinism: run twice, golden digests per precision (the reference model, the coarse
//! twin, the link tier's barrier), energy balance of the reference model and of the coarse
//! twin. (The firmware reproduces the host f32 digest: see firmware_qemu.rs.)

// The cases are compiled once per precision: their `as f64` casts convert in the f32 module
// and are no-ops in the f64 one.
#![allow(clippy::unnecessary_cast)]

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    const GOLDEN: u64 = 0xe95a_4c66_df5d_6afc;
    const COARSE_GOLDEN: u64 = 0x30e5_e4f5_adf3_51ab;
    const LINK_GOLDEN: u64 = 0x9e48_2e87_de68_5264;
    include!("support/common.rs");
    include!("cases/determinism.rs");
}

mod single {
    use ringnet_core_f32 as rc;
    const IS_F32: bool = true;
    const GOLDEN: u64 = 0xbc48_468f_d57b_8a3e;
    const COARSE_GOLDEN: u64 = 0x7255_ecee_e4b3_b001;
    const LINK_GOLDEN: u64 = 0xd09e_88c5_3a2e_c9a7;
    include!("support/common.rs");
    include!("cases/determinism.rs");
}
