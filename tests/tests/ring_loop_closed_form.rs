//! Ring loops (`ringnet_core::ring_loop`) against closed forms: the two-strand oscillator, the
//! frictionless pulley on a clothesline, a free loop's energy and momentum, a break, bad
//! input; f64 and f32.

// The cases are compiled once per precision: their `as f64` casts convert in the f32 module
// and are no-ops in the f64 one.
#![allow(clippy::unnecessary_cast)]

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    include!("support/common.rs");
    include!("cases/ring_loop.rs");
}

mod single {
    use ringnet_core_f32 as rc;
    const IS_F32: bool = true;
    include!("support/common.rs");
    include!("cases/ring_loop.rs");
}
