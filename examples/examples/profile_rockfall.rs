//! Profiles the rockfall model's step: pairs, rebuilds, time per step.
use ringnet::storage::VecStorage;
use ringnet_core::model::flume::{self, capacity, RockfallParams};
use ringnet_core::{Params, World};
fn main() {
    let p = RockfallParams::default();
    let mut storage = VecStorage::new(capacity(&p));
    let mut prm = Params::new(1.0);
    prm.global_damping = 20.0;
    prm.max_contact_speed = 12.0;
    let mut w = World::new(storage.buffers(), prm).unwrap();
    flume::build(&mut w, &p).unwrap();
    prm.dt = w.critical_dt();
    w.set_params(prm);
    w.prepare().unwrap();
    println!(
        "dt {:e} nodes {} bonds {} shapes {} pairs {}",
        prm.dt,
        w.nodes().len(),
        w.bonds().len(),
        w.shapes().len(),
        w.pairs().len()
    );
    let mut rebuilds = 0;
    let t = std::time::Instant::now();
    for k in 0..4000 {
        let s = w.step().unwrap();
        if s.rebuilt {
            rebuilds += 1;
        }
        if k % 2000 == 0 {
            println!(
                "t {:.4} ke {:.4} pairs {} active {} rebuilds {} contact_strain {:.4} bond {:.4}",
                w.time(),
                w.energy().kinetic,
                w.pairs().len(),
                s.active_contacts,
                rebuilds,
                w.energy().contact_strain,
                w.energy().bond_strain
            );
        }
    }
    println!(
        "{:.1} us/step, rebuilds {}",
        t.elapsed().as_secs_f64() / 4000.0 * 1e6,
        rebuilds
    );
}
