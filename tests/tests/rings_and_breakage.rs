//! Interlocked rings pulled through each other stay linked (segment contacts hold) for 12 and
//! 36 nodes per ring; bonds break at their strength criteria. f64 and f32.

// The cases are compiled once per precision: their `as f64` casts convert in the f32 module
// and are no-ops in the f64 one.
#![allow(clippy::unnecessary_cast)]

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    include!("support/common.rs");
    include!("cases/rings.rs");
}

mod single {
    use ringnet_core_f32 as rc;
    const IS_F32: bool = true;
    include!("support/common.rs");
    include!("cases/rings.rs");
}
