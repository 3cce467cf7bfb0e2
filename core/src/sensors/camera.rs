//! Pinhole high-speed camera that tracks targets (the boulder centre, chosen net points).
//!
//! **Model.** Camera axes: x right, y down, z along the optical axis; `orientation` rotates
//! camera axes into the world. A point `p` with camera coordinates `(x, y, z)`, `z > 0`,
//! projects to `u = fx·x/z + cx`, `v = fy·y/z + cy` px; pixel centres are at integer
//! coordinates, so the image spans `[−0.5, width − 0.5) × [−0.5, height − 0.5)`.
//!
//! **Frames.** Frame `k` is exposed over `[k/fps, k/fps + exposure]` and carries the timestamp
//! of the exposure start. A tracker sees a blurred blob, so the reported centroid is the time
//! average of the projected position over the exposure window: integrated by the trapezoidal
//! rule over the solver steps, with the projected positions interpolated linearly in time at
//! the window's ends (a zero exposure samples the position at `k/fps`). Gaussian centroid
//! noise (`noise_px` per axis) is added, and the centroid is quantised to `1/subpixel` px, the
//! unit of [`TargetObs`] on the wire.
//!
//! **Flags.** `OUT_OF_FRAME` if the target left the image at any instant of the exposure or the
//! final centroid lies outside; `BEHIND` (coordinates 0) if it was behind the camera;
//! `OCCLUDED` if an occluder sphere cut the line of sight at any instant. A sphere does not
//! occlude a target inside it (the boulder's centre is tracked through its own surface
//! marker), so the boulder can be passed as an occluder of the net targets.

use crate::error::{Error, Result, Store};
use crate::real::{Quat, Real, Vec3};
use crate::sensors::transducer::bounded;
use crate::sensors::{check_time, mathx, wire_f32, Rng, SampleClock};
use crate::wire::{
    target_flags, Calibration, CameraFrame, CameraInfo, SensorInfo, SensorKind, TargetObs,
    MAX_TARGETS,
};

#[cfg(not(feature = "f32"))]
type Mat3 = glam::DMat3;
#[cfg(feature = "f32")]
type Mat3 = glam::Mat3;

/// A spherical occluder (boulder, post head), given per step by the caller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre, m.
    pub centre: Vec3,
    /// Radius, m.
    pub radius: Real,
}

/// Parameters of a high-speed camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraConfig {
    /// Frame rate, frames/s.
    pub fps: u32,
    /// Image width, px.
    pub width: u16,
    /// Image height, px.
    pub height: u16,
    /// Focal length along u, px.
    pub fx: Real,
    /// Focal length along v, px.
    pub fy: Real,
    /// Principal point u, px.
    pub cx: Real,
    /// Principal point v, px.
    pub cy: Real,
    /// Camera centre, m.
    pub position: Vec3,
    /// Rotation of camera axes (x right, y down, z optical axis) into the world.
    pub orientation: Quat,
    /// Exposure time, s (0 ≤ exposure ≤ 1/fps).
    pub exposure_s: Real,
    /// Sub-pixel divisions of the tracker's output.
    pub subpixel: u16,
    /// Centroid noise per axis, px rms.
    pub noise_px: Real,
    /// Number of targets tracked in every frame (1..=`MAX_TARGETS`).
    pub targets: u8,
}

impl CameraConfig {
    /// A camera at `position` aimed at `target`, image up along `up`, with the defaults of the
    /// barrier test's cameras: 1024 × 768 px at 1000 fps (SPEC §4); focal length 1500 px (a
    /// 38° × 29° field of view: the 2.48 m × 1.48 m net fills about 620 × 370 px from 6 m, with
    /// room for its ~1 m deflection and the approaching boulder); principal point at the image
    /// centre; 0.5 ms exposure (a 180° shutter: blur of a 7 m/s boulder at 6 m ≈ 0.9 px);
    /// 1/16 px sub-pixel output and 0.1 px rms centroid noise (a good blob tracker); one target.
    pub fn looking_at(position: Vec3, target: Vec3, up: Vec3) -> Self {
        let f = (target - position).normalize();
        let r = f.cross(up).normalize();
        let d = f.cross(r);
        CameraConfig {
            fps: 1000,
            width: 1024,
            height: 768,
            fx: 1500.0,
            fy: 1500.0,
            cx: 511.5,
            cy: 383.5,
            position,
            orientation: Quat::from_mat3(&Mat3::from_cols(r, d, f)),
            exposure_s: 5e-4,
            subpixel: 16,
            noise_px: 0.1,
            targets: 1,
        }
    }

    /// The front camera: 6 m downstream of `barrier_centre` along the horizontal part of
    /// `flume_dir` (the boulder's direction of travel), looking back at the centre.
    pub fn default_front(barrier_centre: Vec3, flume_dir: Vec3, up: Vec3) -> Self {
        let u = up.normalize();
        let h = (flume_dir - u * flume_dir.dot(u)).normalize();
        Self::looking_at(barrier_centre + h * 6.0, barrier_centre, u)
    }

    /// The side camera: 6 m to the side of `barrier_centre` (to the left of the flow),
    /// looking horizontally at the centre across the flume.
    pub fn default_side(barrier_centre: Vec3, flume_dir: Vec3, up: Vec3) -> Self {
        let u = up.normalize();
        let left = u.cross(flume_dir).normalize();
        Self::looking_at(barrier_centre + left * 6.0, barrier_centre, u)
    }

    /// The pinhole projection `(u, v)` of `p`, or `None` if `p` is not in front of the camera.
    pub fn project(&self, p: Vec3) -> Option<(Real, Real)> {
        let c = self.orientation.inverse() * (p - self.position);
        (c.z > 0.0).then(|| (self.fx * c.x / c.z + self.cx, self.fy * c.y / c.z + self.cy))
    }

    fn in_frame(&self, u: Real, v: Real) -> bool {
        u >= -0.5 && u < self.width as Real - 0.5 && v >= -0.5 && v < self.height as Real - 0.5
    }
}

/// A projected target at one instant.
#[derive(Clone, Copy, Debug, Default)]
struct Proj {
    u: Real,
    v: Real,
    flags: u8,
}

/// Exposure accumulator of one target.
#[derive(Clone, Copy, Debug, Default)]
struct Acc {
    su: Real,
    sv: Real,
    flags: u8,
}

/// A high-speed camera with its tracker.
#[derive(Clone, Debug)]
pub struct Camera {
    id: u16,
    cfg: CameraConfig,
    /// World directions of the camera axes (right, down, forward).
    axes: [Vec3; 3],
    clock: SampleClock,
    t_prev: Option<Real>,
    prev: [Proj; MAX_TARGETS],
    acc: [Acc; MAX_TARGETS],
    acc_w: Real,
    noise: Rng,
}

impl Camera {
    /// A camera with stream id `id`; its noise is stream `id` of `seed`.
    pub fn new(id: u16, cfg: CameraConfig, seed: u64) -> Result<Self> {
        let bad = |name, value, constraint| {
            Err(Error::InvalidParameter {
                name,
                value,
                constraint,
            })
        };
        if cfg.targets as usize > MAX_TARGETS {
            return Err(Error::CapacityFull {
                store: Store::Buffer,
                capacity: MAX_TARGETS as u32,
            });
        }
        if cfg.targets == 0 {
            return bad("targets", 0.0, "must be at least 1");
        }
        if cfg.fps == 0 || !(cfg.exposure_s >= 0.0 && cfg.exposure_s <= 1.0 / cfg.fps as Real) {
            return bad(
                "exposure_s",
                cfg.exposure_s,
                "must be 0 to one frame (1 / fps, fps ≥ 1)",
            );
        }
        for (name, f) in [("fx", cfg.fx), ("fy", cfg.fy)] {
            if !(f > 0.0 && f.is_finite()) {
                return bad(name, f, "must be finite and > 0");
            }
        }
        if cfg.subpixel == 0 {
            return bad("subpixel", 0.0, "must be at least 1");
        }
        if !(cfg.noise_px >= 0.0 && cfg.noise_px.is_finite()) {
            return bad("noise_px", cfg.noise_px, "must be finite and ≥ 0");
        }
        let q = cfg.orientation.normalize();
        Ok(Camera {
            id,
            cfg: CameraConfig {
                orientation: q,
                ..cfg
            },
            axes: [q * Vec3::X, q * Vec3::Y, q * Vec3::Z],
            clock: SampleClock::new(cfg.fps)?,
            t_prev: None,
            prev: [Proj::default(); MAX_TARGETS],
            acc: [Acc::default(); MAX_TARGETS],
            acc_w: 0.0,
            noise: Rng::new(seed, (id as u64) << 8),
        })
    }

    fn observe(&self, p: Vec3, occluders: &[Sphere]) -> Proj {
        let c = &self.cfg;
        let q = p - c.position;
        let z = self.axes[2].dot(q);
        let mut out = if z > 0.0 {
            let u = c.fx * self.axes[0].dot(q) / z + c.cx;
            let v = c.fy * self.axes[1].dot(q) / z + c.cy;
            let flags = if c.in_frame(u, v) {
                0
            } else {
                target_flags::OUT_OF_FRAME
            };
            Proj { u, v, flags }
        } else {
            Proj {
                u: 0.0,
                v: 0.0,
                flags: target_flags::BEHIND | target_flags::OUT_OF_FRAME,
            }
        };
        let qq = q.dot(q);
        for s in occluders {
            let r2 = s.radius * s.radius;
            if (p - s.centre).length_squared() <= r2 || qq == 0.0 {
                continue;
            }
            let w = (s.centre - c.position).dot(q) / qq;
            let w = w.clamp(0.0, 1.0);
            if (c.position + q * w - s.centre).length_squared() < r2 {
                out.flags |= target_flags::OCCLUDED;
                break;
            }
        }
        out
    }

    /// Advances to solver time `t_s` where the targets are at `targets` (exactly
    /// `config().targets` of them, in a fixed order) and the occluders are `occluders`; calls
    /// `emit` for every frame whose exposure ended in `(t_prev, t_s]`.
    pub fn update(
        &mut self,
        t_s: Real,
        targets: &[Vec3],
        occluders: &[Sphere],
        mut emit: impl FnMut(CameraFrame),
    ) -> Result<()> {
        check_time(t_s, self.t_prev)?;
        let n = self.cfg.targets as usize;
        if targets.len() != n {
            return Err(Error::InvalidParameter {
                name: "targets",
                value: targets.len() as Real,
                constraint: "must be as many as the camera was made for",
            });
        }
        let mut cur = [Proj::default(); MAX_TARGETS];
        for (c, &p) in cur.iter_mut().zip(targets) {
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                return Err(Error::InvalidParameter {
                    name: "targets",
                    value: p.x + p.y + p.z,
                    constraint: "must be finite points",
                });
            }
            *c = self.observe(p, occluders);
        }
        let tp = match self.t_prev {
            None => {
                self.clock.start(t_s);
                self.prev = cur;
                t_s
            }
            Some(tp) => tp,
        };
        let te = self.cfg.exposure_s;
        let at = |prev: &Proj, cur: &Proj, t: Real| -> Proj {
            let w = if t_s > tp { (t - tp) / (t_s - tp) } else { 1.0 };
            Proj {
                u: prev.u + (cur.u - prev.u) * w,
                v: prev.v + (cur.v - prev.v) * w,
                flags: 0,
            }
        };
        loop {
            let a = self.clock.next_t();
            if a > t_s {
                break;
            }
            if te <= 0.0 {
                // Point sample; flags of the nearer solver step.
                let near_cur = t_s <= tp || (a - tp) * 2.0 >= t_s - tp;
                for ((acc, pv), cu) in self.acc.iter_mut().zip(&self.prev).zip(&cur).take(n) {
                    let p = at(pv, cu, a);
                    let flags = if near_cur { cu.flags } else { pv.flags };
                    *acc = Acc {
                        su: p.u,
                        sv: p.v,
                        flags,
                    };
                }
                self.acc_w = 1.0;
            } else {
                let b = a + te;
                let (lo, hi) = (a.max(tp), b.min(t_s));
                if hi > lo {
                    let dt = hi - lo;
                    for ((acc, pv), cu) in self.acc.iter_mut().zip(&self.prev).zip(&cur).take(n) {
                        let (p0, p1) = (at(pv, cu, lo), at(pv, cu, hi));
                        acc.su += 0.5 * (p0.u + p1.u) * dt;
                        acc.sv += 0.5 * (p0.v + p1.v) * dt;
                        acc.flags |= pv.flags | cu.flags;
                    }
                    self.acc_w += dt;
                }
                if b > t_s {
                    break;
                }
            }
            emit(self.finish_frame());
        }
        self.prev = cur;
        self.t_prev = Some(t_s);
        Ok(())
    }

    fn finish_frame(&mut self) -> CameraFrame {
        let c = self.cfg;
        let mut targets = heapless::Vec::new();
        let sub = c.subpixel as Real;
        for i in 0..c.targets as usize {
            let acc = self.acc[i];
            let mut flags = acc.flags;
            let (mut u, mut v) = if self.acc_w > 0.0 {
                (acc.su / self.acc_w, acc.sv / self.acc_w)
            } else {
                (0.0, 0.0)
            };
            if c.noise_px > 0.0 {
                u += c.noise_px * self.noise.gaussian();
                v += c.noise_px * self.noise.gaussian();
            }
            if !c.in_frame(u, v) {
                flags |= target_flags::OUT_OF_FRAME;
            }
            if flags & target_flags::BEHIND != 0 {
                u = 0.0;
                v = 0.0;
            }
            let q = |x: Real| mathx::round(x * sub) as i32;
            // MAX_TARGETS slots, targets <= MAX_TARGETS checked in `new`.
            let _ = targets.push(TargetObs {
                u: q(u),
                v: q(v),
                flags,
            });
            self.acc[i] = Acc::default();
        }
        self.acc_w = 0.0;
        let frame = CameraFrame {
            camera: self.id,
            counter: self.clock.counter(),
            t_us: self.clock.next_us(),
            targets,
        };
        self.clock.advance();
        frame
    }

    /// The stream header entry of this camera.
    pub fn info(&self, name: &str) -> SensorInfo {
        let c = &self.cfg;
        let q = c.orientation;
        SensorInfo {
            id: self.id,
            kind: SensorKind::Camera,
            name: bounded(name),
            unit: bounded("px"),
            rate_hz: c.fps,
            calibration: Calibration {
                gain: 1.0 / c.subpixel as f32,
                offset: 0.0,
            },
            capacity: 0.0,
            camera: Some(CameraInfo {
                width: c.width,
                height: c.height,
                fx: wire_f32(c.fx),
                fy: wire_f32(c.fy),
                cx: wire_f32(c.cx),
                cy: wire_f32(c.cy),
                subpixel: c.subpixel,
                exposure_us: mathx::round(c.exposure_s * 1e6) as u32,
                targets: c.targets,
                position: [
                    wire_f32(c.position.x),
                    wire_f32(c.position.y),
                    wire_f32(c.position.z),
                ],
                orientation: [wire_f32(q.x), wire_f32(q.y), wire_f32(q.z), wire_f32(q.w)],
            }),
        }
    }

    /// Stream id.
    pub fn id(&self) -> u16 {
        self.id
    }
    /// Frames emitted so far.
    pub fn count(&self) -> u32 {
        self.clock.counter()
    }
    /// The configuration.
    pub fn config(&self) -> &CameraConfig {
        &self.cfg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_front_looks_at_centre() {
        let centre = Vec3::new(0.0, 0.0, 1.0);
        let cfg = CameraConfig::default_front(centre, Vec3::new(1.0, 0.0, -0.7), Vec3::Z);
        let (u, v) = cfg.project(centre).unwrap();
        assert!(
            (u - 511.5).abs() < 1e-3 && (v - 383.5).abs() < 1e-3,
            "{u} {v}"
        );
        // A point above the centre is higher in the image (smaller v).
        let (_, v2) = cfg.project(centre + Vec3::Z * 0.5).unwrap();
        assert!(v2 < v);
        let side = CameraConfig::default_side(centre, Vec3::X, Vec3::Z);
        // Downstream (+x) appears on one side; the side camera is at +y looking -y, so +x is left.
        let (u3, _) = side.project(centre + Vec3::X).unwrap();
        assert!(u3 < 511.5, "{u3}");
        assert!(cfg
            .project(cfg.position - (centre - cfg.position))
            .is_none());
    }

    #[test]
    fn occlusion_and_behind() {
        let mut cfg = CameraConfig::looking_at(Vec3::ZERO, Vec3::X, Vec3::Z);
        cfg.noise_px = 0.0;
        cfg.exposure_s = 0.0;
        cfg.targets = 2;
        let mut cam = Camera::new(5, cfg, 0).unwrap();
        let boulder = Sphere {
            centre: Vec3::new(3.0, 0.0, 0.0),
            radius: 0.3,
        };
        let mut frames: heapless::Vec<CameraFrame, 4> = heapless::Vec::new();
        let targets = [Vec3::new(3.0, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0)];
        cam.update(0.0, &targets, &[boulder], |f| frames.push(f).unwrap())
            .unwrap();
        assert_eq!(frames[0].targets[0].flags, 0);
        assert_eq!(frames[0].targets[1].flags, target_flags::OCCLUDED);
        assert_eq!(frames[0].targets[0].u, 511 * 16 + 8);
        let behind = [Vec3::new(3.0, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)];
        cam.update(1e-3, &behind, &[], |f| frames.push(f).unwrap())
            .unwrap();
        assert_eq!(
            frames[1].targets[1].flags,
            target_flags::BEHIND | target_flags::OUT_OF_FRAME
        );
        assert!(cam.update(2e-3, &targets[..1], &[], |_| {}).is_err());
    }
}
