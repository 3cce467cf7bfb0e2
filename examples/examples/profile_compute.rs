//! Micro-profile of Bond::compute and its parts.
use ringnet_core::bond::corotated::{deformation, make_reference, rates};
use ringnet_core::bond::BeamParams;
use ringnet_core::{BondSpec, Node, Quat, Vec3};
use std::hint::black_box;
fn main() {
    let mut a = Node::new(Vec3::ZERO, 0.004, 0.015, 1e-6);
    let mut b = Node::new(Vec3::new(0.04, 0.001, 0.0), 0.004, 0.015, 1e-6);
    let (ra, rb, l0) = make_reference(&a, &b).unwrap();
    a.rot = Quat::from_scaled_axis(Vec3::new(0.01, 0.02, 0.03));
    b.rot = Quat::from_scaled_axis(Vec3::new(-0.01, 0.0, 0.01));
    b.pos.x += 1e-5;
    a.vel = Vec3::new(0.1, 0.2, 0.0);
    let n = 10_000_000;
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..n {
        let d = deformation(black_box(&a), black_box(&b), ra, rb, l0);
        acc += d.theta_a.x + d.stretch;
    }
    println!(
        "deformation: {:.1} ns ({acc})",
        t.elapsed().as_secs_f64() * 1e9 / n as f64
    );
    let d = deformation(&a, &b, ra, rb, l0);
    let t = std::time::Instant::now();
    for _ in 0..n {
        let r = rates(black_box(&a), black_box(&b), black_box(&d));
        acc += r.stretch;
    }
    println!(
        "rates: {:.1} ns",
        t.elapsed().as_secs_f64() * 1e9 / n as f64
    );
    let mut storage = ringnet_core::demo::DemoStorage::new();
    let mut w =
        ringnet_core::World::new(storage.buffers(), ringnet_core::Params::new(1e-6)).unwrap();
    w.add_material(ringnet_core::Material::hertz(2e11, 0.3, 0.2, 0.5))
        .unwrap();
    w.add_node(a).unwrap();
    w.add_node(b).unwrap();
    w.add_bond(
        0,
        1,
        BondSpec::Beam(BeamParams::elastic(1.6e11, 0.3, 0.002)),
        0.0,
        0,
    )
    .unwrap();
    let mut bond = w.bonds()[0];
    let t = std::time::Instant::now();
    for _ in 0..n {
        bond.compute(black_box(&a), black_box(&b));
        acc += bond.loads.axial;
    }
    println!(
        "compute: {:.1} ns {acc}",
        t.elapsed().as_secs_f64() * 1e9 / n as f64
    );
}
