//! The examples of ringnet: scenario files (`scenarios/`), sweep files (`sweeps/`), the Python
//! example (`python/`) and Rust programs in `examples/`: `embed_core` (the core in
//! caller-owned memory, as firmware uses it), `run_scenario` (a scenario file through the
//! host library) and two studies of a coarse ring (`link_node_net`, `link_ring`).
//! `cargo run --release -p ringnet-examples --example <name>`.
//!
//! What the studies share lives here: the peer net's sphere over a flat link-node net.

use ringnet_core::demo::CornerHeldNet;
use ringnet_core::{Node, Real, Vec3, World};

/// Adds the peer's sphere over the middle of a flat `rows` × `columns` net at `pitch` (m) in
/// the z = 0 plane (between the two middle rings of its diagonal), `clearance` (m) above
/// the plane, moving into the net; returns its index.
pub fn add_peer_sphere(
    w: &mut World<'_>,
    peer: &CornerHeldNet,
    (rows, columns, pitch): (i32, i32, Real),
    clearance: Real,
    material: u8,
) -> ringnet_core::Result<u32> {
    let centre = Vec3::new(
        0.5 * ((columns - 1) / 2 + columns / 2) as Real * pitch,
        0.5 * ((rows - 1) / 2 + rows / 2) as Real * pitch,
        0.0,
    );
    let radius = peer.ball_radius_m;
    let mut ball = Node::sphere(
        centre + Vec3::new(0.0, 0.0, radius + clearance),
        radius,
        peer.ball_density,
    )
    .with_material(material);
    ball.vel = Vec3::new(0.0, 0.0, -peer.ball_speed_mps);
    w.add_node(ball)
}
