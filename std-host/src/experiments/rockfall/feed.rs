//! The instruments of a rockfall run: placed against the settled net (centre, tracked nodes)
//! and fed the ground truth of every step from the boulder's release on.

use crate::instruments::{InstrumentSettings, Recorder};
use crate::record::{Control, GroundTruth, Recording, RigGeometry};
use anyhow::Result;
use ringnet_core::model::flume::{RockfallLayout, RockfallParams};
use ringnet_core::{Vec3, World};

/// The recorder (when instruments are on) and what it is fed from the model.
pub(super) struct InstrumentFeed {
    recorder: Option<Recorder>,
    /// Nodes the cameras track.
    tracked: Vec<usize>,
    boulder_radius: f64,
}

impl InstrumentFeed {
    /// Places the instruments of `settings` against the settled net of `world`; a live tap of
    /// `ctl` goes to the recorder.
    pub(super) fn new(
        settings: &InstrumentSettings,
        world: &World<'_>,
        layout: &RockfallLayout,
        p: &RockfallParams,
        ctl: &mut Control<'_>,
    ) -> Result<Self> {
        let tracked = tracked_nodes(layout, p);
        let centre = net_centre(world, layout);
        let recorder = if settings.enabled {
            let rig = RigGeometry {
                barrier_centre: centre.to_array(),
                downslope: layout.frame.downslope.to_array(),
                up: layout.frame.net.y.to_array(),
                digest: world.digest(),
            };
            let ids: Vec<u32> = layout.transducers.iter().map(|t| t.0).collect();
            let mut rec = Recorder::new(settings, &rig, &ids)?;
            if let Some(tap) = ctl.live.take() {
                rec.set_live(tap);
            }
            Some(rec)
        } else {
            None
        };
        Ok(InstrumentFeed {
            recorder,
            tracked,
            boulder_radius: world.node(layout.boulder as usize).radius,
        })
    }

    /// Whether there is a recorder to feed.
    pub(super) fn is_on(&self) -> bool {
        self.recorder.is_some()
    }

    /// The tracked nodes' present positions.
    pub(super) fn net_points(&self, world: &World<'_>) -> Vec<[f64; 3]> {
        self.tracked
            .iter()
            .map(|&i| world.position(i).to_array())
            .collect()
    }

    /// Feeds one step at `time_s` since the release: transducer forces as (id, N), the
    /// boulder's centre, the tracked points, the barrier's force on the boulder.
    pub(super) fn push(
        &mut self,
        time_s: f64,
        transducers: &[(u32, f64)],
        boulder: Vec3,
        net_points: &[[f64; 3]],
        impact_force_n: f64,
    ) -> Result<()> {
        if let Some(rec) = self.recorder.as_mut() {
            rec.step(&GroundTruth {
                time_s,
                transducers,
                boulder: boulder.to_array(),
                boulder_radius: self.boulder_radius,
                net_points,
                impact_force_n,
            })?;
        }
        Ok(())
    }

    /// Closes the recording, stamped with the final state's digest.
    pub(super) fn finish(self, state_digest: u64) -> Result<Option<Recording>> {
        match self.recorder {
            Some(mut rec) => {
                rec.set_state_digest(state_digest);
                Ok(Some(rec.finish()?))
            }
            None => Ok(None),
        }
    }
}

/// Nodes the cameras track: first the node of the centre ring (row 1) nearest the impact
/// line (the elongation target), then the centres-most nodes of three more rings.
fn tracked_nodes(l: &RockfallLayout, p: &RockfallParams) -> Vec<usize> {
    let mid = p.net.columns / 2;
    let mut out = Vec::new();
    for (row, col) in [
        (1, mid),
        (2, mid),
        (1, mid.saturating_sub(1)),
        (1, (mid + 1).min(p.net.columns - 1)),
    ] {
        let ring = l.net.ring_id(row.min(p.net.rows - 1), col);
        // The ring's S node (its lowest point, where the boulder arrives first).
        out.push(l.net.side_node(ring, 3) as usize);
    }
    out
}

/// Mean position of the net's nodes.
fn net_centre(w: &World<'_>, l: &RockfallLayout) -> Vec3 {
    let r = l.net.nodes();
    let sum = (r.start as usize..r.end as usize).fold(Vec3::ZERO, |a, i| a + w.position(i));
    sum / (r.end - r.start) as f64
}
