//! Debug: initial state of the rockfall model.
use ringnet::storage::VecStorage;
use ringnet_core::model::flume::{self, capacity, RockfallParams};
use ringnet_core::{Params, World};
fn main() {
    let p = RockfallParams::default();
    let mut storage = VecStorage::new(capacity(&p));
    let mut prm = Params::new(1.0);
    prm.max_contact_speed = 12.0;
    let mut w = World::new(storage.buffers(), prm).unwrap();
    let l = flume::build(&mut w, &p).unwrap();
    println!(
        "rope {:?} hoops {:?} shackles {}",
        l.rope,
        l.hoops,
        l.shackles.len()
    );
    prm.dt = w.critical_dt();
    w.set_params(prm);
    w.prepare().unwrap();
    let mut bs: Vec<(f64, usize)> = w
        .bonds()
        .iter()
        .enumerate()
        .map(|(i, b)| (b.loads.strain_energy, i))
        .collect();
    bs.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    for (e, i) in &bs[..5] {
        let b = &w.bonds()[*i];
        println!(
            "bond {i} e={e:.3} a={} b={} tags {} {} L0={:.4} len={:.4}",
            b.a,
            b.b,
            w.nodes()[b.a as usize].tag,
            w.nodes()[b.b as usize].tag,
            b.rest_length,
            (w.nodes()[b.a as usize].pos - w.nodes()[b.b as usize].pos).length()
        );
    }
    let mut ps: Vec<_> = w.pairs().iter().filter(|p| p.touching).collect();
    ps.sort_by(|a, b| b.loads.energy.partial_cmp(&a.loads.energy).unwrap());
    for p in ps.iter().take(8) {
        let (si, sj) = (
            w.shapes()[p.i as usize],
            if p.kind == ringnet_core::contact::PairKind::Shapes {
                w.shapes()[p.j as usize]
            } else {
                w.shapes()[0]
            },
        );
        println!(
            "pair {:?} {} {} fn={:.1} e={:.3} tags {} {}",
            p.kind,
            p.i,
            p.j,
            p.loads.normal_force,
            p.loads.energy,
            w.nodes()[si.a as usize].tag,
            w.nodes()[sj.a as usize].tag
        );
    }
}
