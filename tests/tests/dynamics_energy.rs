//! Integrator energy conservation: free flight and a bonded pendulum, f64 and f32.

mod double {
    use ringnet_core as rc;
    const IS_F32: bool = false;
    include!("support/common.rs");
    include!("cases/dynamics.rs");
}

mod single {
    use ringnet_core_f32 as rc;
    const IS_F32: bool = true;
    include!("support/common.rs");
    include!("cases/dynamics.rs");
}
