//! Embedding the core as firmware does: memory supplied by the caller, errors as values.
//!
//! Builds the coarse 2 × 2 twin (a net of four octagon rings held at its corners, struck by
//! a steel ball) in fixed-size storage, steps it through the impact and prints how the ball
//! moved, the energy balance and the digest (the same bits the Cortex-M4F computes in f32
//! when built with `ringnet-core-f32`).
//!
//! ```sh
//! cargo run --release -p ringnet-examples --example embed_core
//! ```

use ringnet_core::demo::{build_coarse, CoarseStorage, COARSE_DT, COARSE_STEPS};
use ringnet_core::{Params, World};

fn main() -> Result<(), ringnet_core::Error> {
    // All memory of the world lives in this value: no allocation, here or while stepping.
    let mut storage = CoarseStorage::new();
    let mut world = World::new(storage.buffers(), Params::new(COARSE_DT))?;
    build_coarse(&mut world)?;
    let ball = world.node_count() - 1;
    let start = world.energy().balance();
    println!("{} nodes, dt {} µs", world.node_count(), COARSE_DT * 1e6);
    for _ in 0..10 {
        world.run(COARSE_STEPS / 10)?;
        let b = world.node(ball);
        println!(
            "t = {:.3} s  ball z = {:+.3} m  vz = {:+.2} m/s",
            world.time(),
            b.pos.z,
            b.vel.z
        );
    }
    println!(
        "energy balance moved by {:.3} J; digest {:#018x}",
        world.energy().balance() - start,
        world.digest()
    );
    Ok(())
}
