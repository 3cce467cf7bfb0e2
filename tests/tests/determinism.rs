//! Determinism: run twice, golden digests per precision, energy balance of the reference
//! model. (The firmware reproduces the host f32 digest: see firmware_qemu.rs.)

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    const GOLDEN: u64 = 0x6e52_2e13_849a_dec8;
    include!("support/common.rs");
    include!("cases/determinism.rs");
}

mod single {
    use ringnet_core_f32 as rc;
    const IS_F32: bool = true;
    const GOLDEN: u64 = 0x4c4d_b126_525a_bd35;
    include!("support/common.rs");
    include!("cases/determinism.rs");
}
