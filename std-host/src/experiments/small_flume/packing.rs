//! Packing the flume's release behind the closed gate, and keeping the packed state as a
//! checkpoint file that later runs read instead of packing again.
//!
//! Packing: the grains drawn from the seed ([`Grains`]) start at rest on the loose lattice in
//! the reservoir and rain down, without friction or rolling resistance (a dense random
//! packing; the flow's run then has them), under gravity with global damping
//! (`packing.damping_per_s`)
//! until the grains' rms speed is below `packing.rest_speed_mps` (checked every 200 steps, once
//! the lattice's top layer has had the time to fall to the base), or `packing.max_s` is up.
//! (A few grains rattle at a few tenths of a m/s long after the packing has settled, so the
//! largest speed is no criterion.)
//!
//! Checkpoint file (little-endian): the magic `RNPACK01`; the packing digest (u64, of every
//! parameter that decides the packing: flume, reservoir, release, contact, packing; not the
//! barrier, which the grains never reach while packing); the grain count n (u64); n records of
//! x, y, z, diameter (f64, m) and class (u8: 0 sand, 1 gravel); a CRC-32 (IEEE) of everything
//! before it. A file whose magic, digest, length or CRC do not match is not used (and is
//! replaced by a fresh packing); reading never panics on garbage.

use crate::experiments::{core_err, set_time_step, RunSettings};
use crate::output::atomic::write_bytes;
use crate::parallel::Pool;
use anyhow::{bail, Context, Result};
use ringnet_core::model::granular_flume::{
    add_grain, build, capacity, lattice_height, lattice_site, GrainClass, Grains, SmallFlumeParams,
};
use ringnet_core::sensors::Rng;
use ringnet_core::{Params, VecStorage, World};
use std::path::Path;

const MAGIC: &[u8; 8] = b"RNPACK01";
/// The packing procedure, part of the digest: a file packed by another procedure is not used.
const METHOD: &str = "rain, frictionless, damped (2)";
const RECORD: usize = 4 * 8 + 1;

/// One packed grain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackedGrain {
    /// Centre, m.
    pub pos: [f64; 3],
    /// Diameter, m.
    pub diameter: f64,
    /// Its class.
    pub class: GrainClass,
}

/// The packed release and how it was obtained.
#[derive(Clone, Debug)]
pub struct Packed {
    /// The grains, in the order they were drawn.
    pub grains: Vec<PackedGrain>,
    /// Read from the checkpoint file (no packing run).
    pub from_checkpoint: bool,
    /// Simulated packing time, s (0 when read).
    pub simulated_s: f64,
    /// Wall time of the packing, s (0 when read).
    pub wall_s: f64,
    /// The grains' rms speed at the end of the packing, m/s (0 when read).
    pub final_speed_mps: f64,
}

/// The digest of everything that decides the packing.
pub fn packing_digest(p: &SmallFlumeParams) -> u64 {
    let text = serde_json::to_string(&(&p.flume, &p.reservoir, &p.release, &p.contact, &p.packing))
        .unwrap_or_default();
    let mut d = ringnet_core::digest::Digest::new();
    d.bytes(METHOD.as_bytes());
    d.bytes(text.as_bytes());
    d.finish()
}

/// Encodes a checkpoint.
pub fn encode(digest: u64, grains: &[PackedGrain]) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + 16 + RECORD * grains.len() + 4);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&digest.to_le_bytes());
    out.extend_from_slice(&(grains.len() as u64).to_le_bytes());
    for g in grains {
        for v in [g.pos[0], g.pos[1], g.pos[2], g.diameter] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.push(match g.class {
            GrainClass::Sand => 0,
            GrainClass::Gravel => 1,
        });
    }
    let crc = ringnet_core::wire::crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Decodes a checkpoint: its digest and grains, or what is wrong with it.
pub fn decode(bytes: &[u8]) -> Result<(u64, Vec<PackedGrain>)> {
    if bytes.len() < 8 + 16 + 4 || &bytes[..8] != MAGIC {
        bail!("not a ringnet packing file (no RNPACK01 header)");
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if ringnet_core::wire::crc32(body) != crc {
        bail!("the packing file is damaged (CRC mismatch)");
    }
    let u64_at = |i: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&body[i..i + 8]);
        u64::from_le_bytes(b)
    };
    let digest = u64_at(8);
    let n = u64_at(16);
    let expected = (n as u128) * RECORD as u128 + 24;
    if expected != body.len() as u128 {
        bail!("the packing file's length does not match its grain count {n}");
    }
    let mut grains = Vec::with_capacity(n as usize);
    for k in 0..n as usize {
        let at = 24 + k * RECORD;
        let f = |j: usize| f64::from_bits(u64_at(at + 8 * j));
        let class = match body[at + 32] {
            0 => GrainClass::Sand,
            1 => GrainClass::Gravel,
            c => bail!("grain {k}: class {c} is neither 0 (sand) nor 1 (gravel)"),
        };
        let g = PackedGrain {
            pos: [f(0), f(1), f(2)],
            diameter: f(3),
            class,
        };
        if !(g.pos.iter().all(|v| v.is_finite()) && g.diameter > 0.0 && g.diameter.is_finite()) {
            bail!("grain {k}: position or diameter is not a finite positive number");
        }
        grains.push(g);
    }
    Ok((digest, grains))
}

/// The packed release: read from `checkpoint` if it holds this model's packing, else packed
/// (and then written there atomically, if a path is given).
pub fn packed(
    p: &SmallFlumeParams,
    run: &RunSettings,
    checkpoint: Option<&Path>,
    pool: &Pool,
) -> Result<Packed> {
    let digest = packing_digest(p);
    if let Some(path) = checkpoint {
        if let Ok(bytes) = std::fs::read(path) {
            match decode(&bytes) {
                Ok((d, grains)) if d == digest => {
                    return Ok(Packed {
                        grains,
                        from_checkpoint: true,
                        simulated_s: 0.0,
                        wall_s: 0.0,
                        final_speed_mps: 0.0,
                    })
                }
                Ok(_) => eprintln!(
                    "note: {} holds the packing of other parameters; packing again",
                    path.display()
                ),
                Err(e) => eprintln!("note: {} not used: {e:#}; packing again", path.display()),
            }
        }
    }
    let packed = pack(p, run, pool)?;
    if let Some(path) = checkpoint {
        write_bytes(path, &encode(digest, &packed.grains))
            .with_context(|| format!("cannot write the packing file {}", path.display()))?;
    }
    Ok(packed)
}

/// The grains on the loose lattice, in draw order.
pub fn lattice(p: &SmallFlumeParams) -> Vec<PackedGrain> {
    let mut rng = Rng::new(p.release.seed, 0x6c61_7474_6963);
    Grains::new(p)
        .enumerate()
        .map(|(i, (diameter, class))| PackedGrain {
            pos: lattice_site(p, i, &mut rng).to_array(),
            diameter,
            class,
        })
        .collect()
}

/// The loose lattice of `n` grains must stand below the gate.
pub fn check_gate(p: &SmallFlumeParams, n: usize) -> Result<()> {
    let top = lattice_height(p, n);
    if top > p.reservoir.gate_height_m {
        bail!(
            "the loose lattice of {n} grains stands {top:.3} m high, above the gate \
             (model.reservoir.gate_height_m = {}): raise the gate to at least {top:.3} m or \
             lengthen the reservoir (model.reservoir.length_m)",
            p.reservoir.gate_height_m
        );
    }
    Ok(())
}

/// Packs the release (module doc).
fn pack(p: &SmallFlumeParams, run: &RunSettings, pool: &Pool) -> Result<Packed> {
    let started = std::time::Instant::now();
    let grains = lattice(p);
    check_gate(p, grains.len())?;
    let mut storage = VecStorage::new(capacity(&no_net(p), grains.len()));
    let mut world = World::new(storage.buffers(), Params::new(1e-5)).map_err(core_err)?;
    let layout = build(&mut world, &packing_model(p)).map_err(core_err)?;
    for g in &grains {
        add_grain(
            &mut world,
            p,
            &layout,
            ringnet_core::Vec3::from_array(g.pos),
            g.diameter,
            g.class,
        )
        .map_err(core_err)?;
    }
    let mut params = params(p);
    params.global_damping = p.packing.damping_per_s;
    flume_time_step(&mut world, p, params, run)?;
    let g_n = p.gravity().z.abs();
    let fall_s = (2.0 * lattice_height(p, grains.len()) / g_n).sqrt();
    let mut speed = f64::INFINITY;
    let mut reported = 0.0;
    loop {
        world.run_with(200, pool).map_err(core_err)?;
        let t = world.time();
        if t >= reported + 0.05 {
            reported = t;
            let state = if speed.is_finite() {
                format!("rms speed {speed:.3} m/s")
            } else {
                "falling".to_string()
            };
            log::info!(
                "packing {} grains: t = {t:.3} s (of at most {} s), {state}",
                grains.len(),
                p.packing.max_s
            );
        }
        if t >= fall_s {
            let n = world.node_count().max(1) as f64;
            speed = ((0..world.node_count())
                .map(|i| world.velocity(i).length_squared())
                .sum::<f64>()
                / n)
                .sqrt();
            if speed < p.packing.rest_speed_mps {
                break;
            }
        }
        if t >= p.packing.max_s {
            break;
        }
    }
    let packed = (0..world.node_count())
        .zip(&grains)
        .map(|(i, g)| PackedGrain {
            pos: world.position(i).to_array(),
            ..*g
        })
        .collect();
    Ok(Packed {
        grains: packed,
        from_checkpoint: false,
        simulated_s: world.time(),
        wall_s: started.elapsed().as_secs_f64(),
        final_speed_mps: speed,
    })
}

/// Sets the flume's time step: `run.dt_s` if given, else the smaller of the core's
/// single-contact bound (`run.dt_safety` × `2/ω`) and a tenth of the shortest contact
/// ([`SmallFlumeParams::granular_dt_s`]). Returns it.
pub fn flume_time_step(
    world: &mut World<'_>,
    p: &SmallFlumeParams,
    params: Params,
    run: &RunSettings,
) -> Result<f64> {
    let dt = set_time_step(world, params, run)?;
    if run.dt_s.is_some() || dt <= p.granular_dt_s() {
        return Ok(dt);
    }
    let fixed = RunSettings {
        dt_s: Some(p.granular_dt_s()),
        ..run.clone()
    };
    Ok(set_time_step(world, params, &fixed)?)
}

/// The packing's model: a rigid barrier stands for any (the grains never reach it while
/// packing, and the packing digest does not depend on it).
fn no_net(p: &SmallFlumeParams) -> SmallFlumeParams {
    let mut q = p.clone();
    q.barrier.kind = ringnet_core::model::granular_flume::BarrierKind::Rigid;
    q
}

/// The model the grains are packed in: without friction or rolling resistance, so that they
/// settle into a dense random packing. With the flow's friction (0.66) and rolling resistance
/// (0.45) the damped lattice came down as stacked columns of grains and stayed so (a bulk
/// density near 800 kg/m³, against SPEC's 1780–1872).
fn packing_model(p: &SmallFlumeParams) -> SmallFlumeParams {
    let mut q = no_net(p);
    q.contact.friction_grain = 0.0;
    q.contact.friction_wall = 0.0;
    q.contact.rolling = 0.0;
    q
}

/// The packed release's bulk density, kg/m³: its mass over the volume under its surface in
/// the reservoir (the highest grain top of each 2 cm × 2 cm column, averaged over the
/// reservoir's floor).
pub fn bulk_density(p: &SmallFlumeParams, grains: &[PackedGrain]) -> f64 {
    let cell = 0.02;
    let (nx, ny) = (
        (p.reservoir.length_m / cell).ceil() as usize,
        (p.flume.width_m / cell).ceil() as usize,
    );
    let mut top = vec![0.0f64; nx * ny];
    let mut mass = 0.0;
    for g in grains {
        let r = 0.5 * g.diameter;
        mass += p.release.density_kg_m3 * std::f64::consts::PI / 6.0 * g.diameter.powi(3);
        let (i, j) = ((g.pos[0] / cell) as usize, (g.pos[1] / cell) as usize);
        if i < nx && j < ny {
            let t = &mut top[i * ny + j];
            *t = t.max(g.pos[2] + r);
        }
    }
    let mean = top.iter().sum::<f64>() / top.len() as f64;
    mass / (p.reservoir.length_m * p.flume.width_m * mean)
}

/// Run parameters of the flume (gravity tilted, skin a fifth of the smallest grain).
pub fn params(p: &SmallFlumeParams) -> Params {
    let mut q = Params::new(1e-5);
    q.gravity = p.gravity();
    q.skin = 0.2 * p.diameter_range()[0];
    q.max_contact_speed = 2.0 * p.contact.design_speed_mps;
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoint_round_trips_and_refuses_garbage() {
        let grains = vec![
            PackedGrain {
                pos: [0.1, 0.2, 0.3],
                diameter: 0.006,
                class: GrainClass::Sand,
            },
            PackedGrain {
                pos: [0.4, 0.1, 0.05],
                diameter: 0.011,
                class: GrainClass::Gravel,
            },
        ];
        let bytes = encode(42, &grains);
        let (d, back) = decode(&bytes).unwrap();
        assert_eq!((d, back), (42, grains));
        // Every truncation and every single flipped byte is refused, without a panic.
        for n in 0..bytes.len() {
            assert!(decode(&bytes[..n]).is_err(), "truncated to {n} bytes");
        }
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x5a;
            assert!(decode(&b).is_err(), "byte {i} flipped");
        }
        // A forged count with a valid CRC is refused too.
        let mut b = bytes[..bytes.len() - 4].to_vec();
        b[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
        let crc = ringnet_core::wire::crc32(&b);
        b.extend_from_slice(&crc.to_le_bytes());
        assert!(decode(&b).is_err());
    }
}
