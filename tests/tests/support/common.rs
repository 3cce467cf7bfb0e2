// Shared helpers of the physics tests. This file is `include!`d into one module per precision,
// where `rc` names the core crate of that precision (ringnet_core or ringnet_core_f32) and
// `IS_F32` says which one it is.

#[allow(unused_imports)]
use rc::{Material, Node, Params, Quat, Real, Vec3, World};

/// The core's heap storage for a world of the given capacities.
#[allow(dead_code)]
pub fn storage(nodes: usize, bonds: usize, walls: usize, shapes: usize, pairs: usize) -> rc::VecStorage {
    rc::VecStorage::new(rc::Capacity { nodes, bonds, walls, shapes, pairs })
}

/// Tolerance by precision: `f64` value or `f32` value.
#[allow(dead_code)]
pub fn tol(f64_tol: f64, f32_tol: f64) -> f64 {
    if IS_F32 {
        f32_tol
    } else {
        f64_tol
    }
}

/// Relative error of `got` against `want`.
#[allow(dead_code)]
pub fn rel(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// Parameters without gravity.
#[allow(dead_code)]
pub fn params_no_gravity(dt: f64) -> Params {
    let mut p = Params::new(dt as Real);
    p.gravity = Vec3::ZERO;
    p
}

/// Steel contact material (E 200 GPa, ν 0.3), friction and restitution as given.
#[allow(dead_code)]
pub fn steel(friction: f64, restitution: f64) -> Material {
    Material::hertz(2.0e11, 0.3, friction as Real, restitution as Real)
}

/// Rotation vector of a quaternion, in f64.
#[allow(dead_code)]
pub fn rotvec(q: Quat) -> [f64; 3] {
    let v = rc::rotation::rotation_vector(q);
    [v.x as f64, v.y as f64, v.z as f64]
}

/// Gauss linking number of two closed polylines (sum of signed solid angles of segment
/// pairs, Klenin & Langowski 2000); exact up to rounding for polygons.
#[allow(dead_code)]
pub fn linking_number(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    fn sub(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
        [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
    }
    fn cross(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
        [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]
    }
    fn dot(p: [f64; 3], q: [f64; 3]) -> f64 {
        p[0] * q[0] + p[1] * q[1] + p[2] * q[2]
    }
    fn unit(p: [f64; 3]) -> [f64; 3] {
        let l = dot(p, p).sqrt();
        [p[0] / l, p[1] / l, p[2] / l]
    }
    let mut total = 0.0;
    for i in 0..a.len() {
        let (a0, a1) = (a[i], a[(i + 1) % a.len()]);
        for j in 0..b.len() {
            let (b0, b1) = (b[j], b[(j + 1) % b.len()]);
            let r13 = sub(b0, a0);
            let r14 = sub(b1, a0);
            let r23 = sub(b0, a1);
            let r24 = sub(b1, a1);
            let n1 = unit(cross(r13, r14));
            let n2 = unit(cross(r14, r24));
            let n3 = unit(cross(r24, r23));
            let n4 = unit(cross(r23, r13));
            let omega = dot(n1, n2).clamp(-1.0, 1.0).asin()
                + dot(n2, n3).clamp(-1.0, 1.0).asin()
                + dot(n3, n4).clamp(-1.0, 1.0).asin()
                + dot(n4, n1).clamp(-1.0, 1.0).asin();
            let s = dot(cross(sub(b1, b0), sub(a1, a0)), r13);
            total += omega * s.signum();
        }
    }
    total / (4.0 * std::f64::consts::PI)
}

/// Positions of nodes `range` as f64 arrays.
#[allow(dead_code)]
pub fn positions(world: &World<'_>, range: std::ops::Range<usize>) -> Vec<[f64; 3]> {
    range
        .map(|i| {
            let p = world.position(i);
            [p.x as f64, p.y as f64, p.z as f64]
        })
        .collect()
}
