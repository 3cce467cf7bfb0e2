//! The calibrated DT mesh reproduces the paper's in-plane stiffnesses (SPEC §6, issue 20):
//! K1 = 3.88 MN/m along the pattern, K2 = 4.45 MN/m across it and K_shear = 51.08 kN/m
//! (SPEC's "MPa" and "kPa" read as N/m per metre of width per unit strain).
//!
//! Each rig runs its shipped scenario on a 1 m and a 2 m square specimen. The rigs prescribe
//! every boundary node (kinematic boundary conditions), which stiffens or softens a
//! specimen by a boundary layer of a few openings, so the stiffness depends on the size as
//! K(L) = K∞ + c/L (docs/wire-mesh.md shows a third size on that line). The mesh's own
//! stiffness is K∞ = 2·K(2 m) − K(1 m), and that is what was calibrated. The tolerance is
//! the issue's ±10 %; the calibration itself closed to 1 %, the rest is the margin for
//! the extrapolation's arithmetic at other platforms' rounding (none expected: the runs are
//! deterministic). Every run must stay elastic (no wire past its yield force), or the
//! fitted slope would not be the elastic stiffness.

use ringnet::experiments::ModelSection;
use ringnet_tests::{run_experiment, shipped_scenario};

/// The fitted stiffness per unit width of the shipped rig `name` on a square specimen of
/// side `size` m, pulled to the same strain as the shipped 1 m specimen.
fn stiffness(name: &str, size: f64) -> f64 {
    let (mut model, mut run) = shipped_scenario(name);
    let scale = match &mut model {
        ModelSection::MeshTensile(p) => {
            (p.mesh.length_m, p.mesh.width_m) = (size, size);
            p.pull_m *= size;
            p.pull_m / p.pull_speed_mps
        }
        ModelSection::MeshShear(p) => {
            (p.mesh.length_m, p.mesh.width_m) = (size, size);
            p.shear_m *= size;
            p.shear_m / p.shear_speed_mps
        }
        _ => panic!("{name} is not a mesh rig"),
    };
    run.duration_s = scale;
    let out = run_experiment(&model, &run);
    assert_eq!(
        out.summary["elastic"], true,
        "{name} at {size} m left the elastic range: {:?}",
        out.summary
    );
    out.summary["stiffness_per_width_n_per_m"].as_f64().unwrap()
}

fn check(name: &str, target: f64) {
    let (k1, k2) = (stiffness(name, 1.0), stiffness(name, 2.0));
    let bulk = 2.0 * k2 - k1;
    let error = bulk / target - 1.0;
    assert!(
        error.abs() <= 0.10,
        "{name}: K(1 m) = {k1:.4e}, K(2 m) = {k2:.4e}, K∞ = {bulk:.4e} N/m, target \
         {target:.4e} ({:+.1} %)",
        100.0 * error
    );
}

#[test]
fn k1_along_the_pattern() {
    check("mesh_tensile_k1", 3.88e6);
}

#[test]
fn k2_across_the_pattern() {
    check("mesh_tensile_k2", 4.45e6);
}

#[test]
fn k_shear() {
    check("mesh_shear", 51.08e3);
}
