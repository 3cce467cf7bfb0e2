//! The experiments a scenario can describe, one module each: each turns its model section
//! into a core world, runs it under the run settings and returns a [`RunOutput`].

pub mod mesh_punch;
pub mod mesh_rigs;
pub mod peaks;
pub mod rockfall;
pub mod small_flume;
pub mod tensile;

use crate::instruments::InstrumentSettings;
use crate::record::{Control, RunOutput};
use ringnet_core::contact::{ContactPair, Shape};
use ringnet_core::model::flume::RockfallParams;
use ringnet_core::model::granular_flume::SmallFlumeParams;
use ringnet_core::model::mesh_rigs::{MeshRig, MeshRigParams, MeshShearParams};
use ringnet_core::model::punch::PunchParams;
use ringnet_core::model::tensile::{RingTensileParams, RopeTensileParams};
use ringnet_core::ring_loop::LoopBuffers;
use ringnet_core::{Params, Vec3, VecStorage, World};
use serde::{Deserialize, Serialize};

/// Run settings common to every experiment (`[run]` in a scenario file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// Time step in s, or absent for automatic (`dt_safety` × the critical step).
    #[serde(default)]
    pub dt_s: Option<f64>,
    /// Fraction of the stability limit used for the automatic step (and the largest allowed
    /// fraction for a given `dt_s`).
    #[serde(default = "default_dt_safety")]
    pub dt_safety: f64,
    /// Longest simulated time, s (experiments may stop earlier on their own stop condition).
    pub duration_s: f64,
    /// Interval between rows of the time series, s.
    #[serde(default = "default_output_interval")]
    pub output_interval_s: f64,
    /// Interval between ParaView frames, s (absent: no frames).
    #[serde(default)]
    pub frame_interval_s: Option<f64>,
    /// A state file to start from and keep (`small_flume`: the packed release). Read if it
    /// holds this model's packing, else written after packing; relative to the working
    /// directory. Absent: the release is packed at every run.
    #[serde(default)]
    pub checkpoint: Option<String>,
}

fn default_dt_safety() -> f64 {
    0.8
}
fn default_output_interval() -> f64 {
    1e-3
}

/// The model section of a scenario, selected by `kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ModelSection {
    /// A ring, a chain of three or a 2 × 2 group pulled between two bars (calibration).
    RingTensile(RingTensileParams),
    /// A straight rope pulled at one end (calibration of its modulus).
    RopeTensile(RopeTensileParams),
    /// The rockfall impact test of SPEC §4.
    Rockfall(Box<RockfallParams>),
    /// The wire-mesh panel punch test of SPEC §6.
    MeshPunch(Box<PunchParams>),
    /// The mesh's constant-width tensile test, along or across the pattern (calibration).
    MeshTensile(Box<MeshRigParams>),
    /// The mesh's rail shear test (calibration).
    MeshShear(Box<MeshShearParams>),
    /// The small-scale granular flume of SPEC §6.
    SmallFlume(Box<SmallFlumeParams>),
}

impl ModelSection {
    /// The default section of the kind named `kind` (its `kind = "…"` value), if known.
    pub fn default_for(kind: &str) -> Option<Self> {
        Some(match kind {
            "ring_tensile" => Self::RingTensile(RingTensileParams::default()),
            "rope_tensile" => Self::RopeTensile(RopeTensileParams::default()),
            "rockfall" => Self::Rockfall(Box::default()),
            "mesh_punch" => Self::MeshPunch(Box::default()),
            "mesh_tensile" => Self::MeshTensile(Box::default()),
            "mesh_shear" => Self::MeshShear(Box::default()),
            "small_flume" => Self::SmallFlume(Box::default()),
            _ => return None,
        })
    }

    /// The scenario key (from the document root) of a parameter the core names by something
    /// other than its key path in this model section: a parameter the world checks itself
    /// (`dt`, `dt_safety`, `global_damping`, set from the key given here), or one of the
    /// rig's that `mesh_shear` names by its own key (`pull_speed_mps` is `shear_speed_mps`).
    /// `None` when `name` is the section's own key path (or no key of the file, such as
    /// `dt` when `run` has no `dt_s`: the automatic step is the model's).
    pub fn core_key(&self, name: &str, run: &RunSettings) -> Option<&'static str> {
        Some(match (name, self) {
            ("dt", _) if run.dt_s.is_some() => "run.dt_s",
            ("dt_safety", _) => "run.dt_safety",
            // The rockfall check prepares its world with the settling damping.
            ("global_damping", Self::Rockfall(_)) => "model.procedure.settle_damping_per_s",
            // The small flume's world dampings are its packing's (checked by the core as
            // `packing.damping_per_s`) and fixed ones.
            ("global_damping", Self::SmallFlume(_)) => return None,
            ("global_damping", _) => "model.global_damping_per_s",
            ("pull_speed_mps", Self::MeshShear(_)) => "model.shear_speed_mps",
            ("pull_m", Self::MeshShear(_)) => "model.shear_m",
            _ => return None,
        })
    }
}

/// Checks a model section before a run (values the types cannot express): returns each
/// [`Problem`]. It builds the model in scratch storage, so every
/// check the core makes (sizes, ranges, geometry, capacity) is made here before a run.
pub fn validate(
    model: &ModelSection,
    run: &RunSettings,
    instruments: Option<&InstrumentSettings>,
) -> Vec<Problem> {
    let problem = |path: String, message: String| Problem {
        path,
        message,
        core: None,
    };
    if matches!(model, ModelSection::SmallFlume(_)) && instruments.is_some() {
        return vec![problem(
            "instruments".to_string(),
            "the small flume's instruments are placed by the model (docs/flume.md, \
             \"Instruments and stream\") and take no settings: remove [instruments]"
                .to_string(),
        )];
    }
    let problems = instruments
        .map(InstrumentSettings::validate)
        .unwrap_or_default();
    if !problems.is_empty() {
        return problems
            .into_iter()
            .map(|(path, message)| problem(path, message))
            .collect();
    }
    let result = match model {
        ModelSection::RingTensile(p) => tensile::prepare_ring(p, run).map(|_| ()),
        ModelSection::RopeTensile(p) => tensile::prepare_rope(p, run).map(|_| ()),
        ModelSection::Rockfall(p) => rockfall::check(p, run),
        ModelSection::MeshPunch(p) => mesh_punch::prepare(p, run).map(|_| ()),
        ModelSection::MeshTensile(p) if p.direction == MeshRig::Shear => Err(anyhow::anyhow!(
            "direction = \"shear\" is the rail shear test: use kind = \"mesh_shear\" (or \
             direction = \"along\" / \"across\")"
        )),
        ModelSection::MeshTensile(p) => mesh_rigs::prepare(p, run).map(|_| ()),
        ModelSection::MeshShear(p) => mesh_rigs::prepare(&p.rig(), run).map(|_| ()),
        ModelSection::SmallFlume(p) => small_flume::prepare(p, run).map(|_| ()),
    };
    match result {
        Ok(()) => Vec::new(),
        Err(e) => vec![Problem {
            path: "model".to_string(),
            message: format!("{e:#}"),
            core: core_error(&e),
        }],
    }
}

/// Runs the experiment; `instruments` is the scenario's `[instruments]` section (the
/// rockfall test records its instruments; the calibration tests have none).
pub fn run(
    model: &ModelSection,
    run: &RunSettings,
    instruments: Option<&InstrumentSettings>,
    ctl: &mut Control<'_>,
) -> anyhow::Result<RunOutput> {
    match model {
        ModelSection::RingTensile(p) => tensile::run_ring(p, run, ctl),
        ModelSection::RopeTensile(p) => tensile::run_rope(p, run, ctl),
        ModelSection::Rockfall(p) => {
            let settings = instruments.cloned().unwrap_or_default();
            rockfall::run(p, run, &settings, ctl)
        }
        ModelSection::MeshPunch(p) => mesh_punch::run(p, run, ctl),
        ModelSection::MeshTensile(p) => mesh_rigs::run(p, run, ctl),
        ModelSection::MeshShear(p) => mesh_rigs::run(&p.rig(), run, ctl),
        ModelSection::SmallFlume(p) => {
            let checkpoint = run.checkpoint.as_deref().map(std::path::Path::new);
            small_flume::run(p, run, checkpoint, ctl)
        }
    }
}

/// The preamble of every run: a world of `params` on `storage`, the model built into it by
/// `build`, its time step set by [`set_time_step`]. Returns the world, what `build` returned
/// and the time step.
pub fn build_world<'a, L>(
    storage: &'a mut VecStorage,
    params: Params,
    run: &RunSettings,
    build: impl FnOnce(&mut World<'_>) -> ringnet_core::Result<L>,
) -> crate::Result<(World<'a>, L, f64)> {
    build_world_with_loops(storage, LoopBuffers::empty(), params, run, build)
}

/// [`build_world`] for a model with ring loops (a link net): `loops` is their memory.
pub fn build_world_with_loops<'a, L>(
    storage: &'a mut VecStorage,
    loops: LoopBuffers<'a>,
    params: Params,
    run: &RunSettings,
    build: impl FnOnce(&mut World<'_>) -> ringnet_core::Result<L>,
) -> crate::Result<(World<'a>, L, f64)> {
    let mut world = World::new(storage.buffers(), params)?;
    world.attach_ring_loops(loops)?;
    let built = build(&mut world)?;
    let dt = set_time_step(&mut world, params, run)?;
    Ok((world, built, dt))
}

/// Sets the time step of a built world: `run.dt_s`, or `run.dt_safety` × the stability
/// limit. The world's own check (dt above the critical step) runs at `prepare`.
pub fn set_time_step(
    world: &mut World<'_>,
    mut params: Params,
    run: &RunSettings,
) -> crate::Result<f64> {
    params.dt_safety = run.dt_safety;
    params.dt = 1.0;
    world.set_params(params);
    let critical = world.critical_dt();
    params.dt = run.dt_s.unwrap_or(critical);
    world.set_params(params);
    world.prepare()?;
    Ok(params.dt)
}

/// A core error as the host's [`crate::Error::Model`]: its message is the core's, its
/// parameter name is data, and [`core_error`] gets it back from an `anyhow` error (the
/// scenario checker maps the name to the scenario key, not the text).
pub fn core_err(e: ringnet_core::Error) -> crate::Error {
    e.into()
}

/// The core error inside `e`, if it came from the core (as [`crate::Error::Model`], with
/// any context added since).
pub fn core_error(e: &anyhow::Error) -> Option<ringnet_core::Error> {
    crate::Error::find(e)
        .and_then(crate::Error::core)
        .or_else(|| e.downcast_ref::<ringnet_core::Error>().copied())
}

/// A problem found by [`validate`]: the key path it is about, the message, and the core's
/// error when the core found it (the path is then `model` and the error names the parameter).
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Key path (`model`, `instruments.transducers.noise_n`, …).
    pub path: String,
    /// What is wrong, and what to give instead.
    pub message: String,
    /// The core's own error, if the core found it.
    pub core: Option<ringnet_core::Error>,
}

/// Calls `ctl.progress` at most every `every` steps.
pub(crate) struct Ticker {
    every: u64,
    count: u64,
}

impl Ticker {
    pub(crate) fn new(every: u64) -> Self {
        Ticker { every, count: 0 }
    }
    pub(crate) fn tick(&mut self, ctl: &mut Control<'_>, t: f64, end: f64) -> bool {
        self.count += 1;
        if self.count.is_multiple_of(self.every) {
            (ctl.progress)(t, end);
            return ctl.cancelled();
        }
        false
    }
}

/// Unit normal of a touching shape pair, from its second shape's contact point to its first's
/// (the direction of the normal force on the first shape).
pub fn contact_normal(w: &World<'_>, shapes: &[Shape], p: &ContactPair) -> Vec3 {
    let at = |shape: &Shape, u: f64| {
        let (a, b) = (w.position(shape.a as usize), w.position(shape.b as usize));
        a + (b - a) * u
    };
    let d = at(&shapes[p.i as usize], p.s) - at(&shapes[p.j as usize], p.t);
    d.normalize_or_zero()
}
