//! Micro-profile: a set of unconnected rings (no contacts), ns per bond-step.
use ringnet::storage::VecStorage;
use ringnet_core::model::{ring::add_ring, Axes, RingParams};
use ringnet_core::{Capacity, Material, Params, Vec3, World};
fn main() {
    for &damp in &[0.0, 0.02] {
        let rp = RingParams {
            bond_damping_ratio: damp,
            ..RingParams::default()
        };
        let rings = 40;
        let n = rings * rp.nodes as usize;
        let mut st = VecStorage::new(Capacity {
            nodes: n,
            bonds: n,
            walls: 0,
            shapes: n,
            pairs: 4 * n,
        });
        let mut prm = Params::new(1.0);
        prm.gravity = Vec3::ZERO;
        let mut w = World::new(st.buffers(), prm).unwrap();
        w.add_material(Material::hertz(2e11, 0.3, 0.2, 0.6))
            .unwrap();
        let mut rp2 = rp;
        rp2.capsule_radius_m = 0.0;
        for k in 0..rings {
            let idx = add_ring(
                &mut w,
                Vec3::new(k as f64, 0.0, 0.0),
                &Axes::WORLD,
                &rp,
                0,
                k as u32,
            )
            .unwrap();
            let _ = idx;
        }
        prm.dt = w.critical_dt();
        w.set_params(prm);
        w.prepare().unwrap();
        for node in w.nodes_mut() {
            node.vel = Vec3::new(0.0, 0.1, 0.0) * node.pos.x.sin();
            node.angvel = Vec3::new(1.0, 0.5, 0.2);
        }
        let steps = 20000;
        let t = std::time::Instant::now();
        w.run(steps).unwrap();
        let ns = t.elapsed().as_secs_f64() * 1e9 / (steps as f64 * n as f64);
        println!(
            "damping {damp}: {ns:.1} ns per bond-step (incl. node integration), shapes {} pairs {}",
            w.shapes().len(),
            w.pairs().len()
        );
    }
}
