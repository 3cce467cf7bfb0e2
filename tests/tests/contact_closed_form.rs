//! Contact laws against closed forms: Hertz impact, restitution, incline friction, rolling
//! resistance; f64 and f32.

// The cases are compiled once per precision: their `as f64` casts convert in the f32 module
// and are no-ops in the f64 one.
#![allow(clippy::unnecessary_cast)]

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    include!("support/common.rs");
    include!("cases/contact.rs");
}

mod single {
    use ringnet_core_f32 as rc;
    const IS_F32: bool = true;
    include!("support/common.rs");
    include!("cases/contact.rs");
}
