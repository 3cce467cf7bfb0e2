//! Beam bond against closed-form mechanics: cantilever (Timoshenko), axial and torsion bars,
//! rigid large rotation, end-load balance. Each case runs in f64 and in f32.

// The cases are compiled once per precision: their `as f64` casts convert in the f32 module
// and are no-ops in the f64 one.
#![allow(clippy::unnecessary_cast)]

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    include!("support/common.rs");
    include!("cases/beam.rs");
}

mod single {
    use ringnet_core_f32 as rc;
    const IS_F32: bool = true;
    include!("support/common.rs");
    include!("cases/beam.rs");
}
