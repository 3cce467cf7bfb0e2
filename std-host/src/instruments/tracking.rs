//! What an experimenter gets from the side camera's tracks alone: the boulder's speed and the
//! net's elongation, back-projected onto the plane of motion, and their errors against the
//! truth.

use super::recorder::CamTruth;
use super::tables::finite_or_null;
use crate::record::Table;
use ringnet_core::wire::{target_flags, CameraFrame, CameraInfo, SensorInfo};
use ringnet_core::{Quat, Vec3};
use serde_json::{Map, Value};

/// Where the ray through pixel `(u, v)` of a camera (as its stream header describes it) meets
/// the plane through `origin` normal to the camera's optical axis.
pub(super) fn back_project(info: &CameraInfo, origin: Vec3, u: f64, v: f64) -> Option<Vec3> {
    let o = info.orientation;
    let q = Quat::from_xyzw(o[0] as f64, o[1] as f64, o[2] as f64, o[3] as f64).normalize();
    let c = Vec3::new(
        info.position[0] as f64,
        info.position[1] as f64,
        info.position[2] as f64,
    );
    let d = q * Vec3::new(
        (u - info.cx as f64) / info.fx as f64,
        (v - info.cy as f64) / info.fy as f64,
        1.0,
    );
    let n = q * Vec3::Z;
    let dn = d.dot(n);
    (dn > 0.0).then(|| c + d * ((origin - c).dot(n) / dn))
}

/// RMS and largest absolute difference of the finite pairs, and their number.
pub(super) fn errors(pairs: impl Iterator<Item = (f64, f64)>) -> (f64, f64, usize) {
    let (mut s2, mut mx, mut n) = (0.0, 0.0f64, 0usize);
    for (a, b) in pairs {
        if a.is_finite() && b.is_finite() {
            let e = a - b;
            s2 += e * e;
            mx = mx.max(e.abs());
            n += 1;
        }
    }
    if n == 0 {
        (f64::NAN, f64::NAN, 0)
    } else {
        ((s2 / n as f64).sqrt(), mx, n)
    }
}

/// The side camera's tracks → boulder speed and net elongation, as an experimenter gets them
/// from the stream alone: each unflagged centroid back-projected onto the plane of motion
/// (through the barrier centre, normal to the optical axis), stamped at mid-exposure; the
/// velocity is the slope of a least-squares straight line through `window` consecutive
/// positions centred on the frame (needs all of them unflagged and consecutive); the
/// elongation is the distance of the tracked net point from its first recorded position.
pub(super) fn tracking(
    info: &SensorInfo,
    plane_origin: Vec3,
    frames: &[(&CameraFrame, Option<&CamTruth>)],
    elong: Option<usize>,
    window: usize,
    trigger_s: Option<f64>,
) -> (Table, Map<String, Value>) {
    let mut table = Table::new(
        "tracking",
        &[
            "time_s",
            "boulder_speed_mps",
            "boulder_speed_true_mps",
            "net_elongation_m",
            "net_elongation_true_m",
        ],
    );
    let Some(ci) = info.camera else {
        return (table, Map::new());
    };
    let sub = ci.subpixel.max(1) as f64;
    let half_exp = ci.exposure_us as f64 * 0.5e-6;
    let point = |f: &CameraFrame, j: usize| -> Option<Vec3> {
        let o = f.targets.get(j)?;
        let bad = target_flags::OUT_OF_FRAME | target_flags::OCCLUDED | target_flags::BEHIND;
        if o.flags & bad != 0 {
            return None;
        }
        back_project(&ci, plane_origin, o.u as f64 / sub, o.v as f64 / sub)
    };
    let times: Vec<f64> = frames
        .iter()
        .map(|(f, _)| f.t_us as f64 / 1e6 + half_exp)
        .collect();
    let boulder: Vec<Option<Vec3>> = frames.iter().map(|(f, _)| point(f, 0)).collect();
    let speed = fitted_speeds(frames, &times, &boulder, window);
    let (elong_m, elong_true) = match elong {
        Some(j) => elongations(frames, j, &point),
        None => (vec![f64::NAN; frames.len()], vec![f64::NAN; frames.len()]),
    };
    let speed_true: Vec<f64> = frames
        .iter()
        .map(|(_, tr)| tr.map_or(f64::NAN, |t| t.vel.length()))
        .collect();
    for i in 0..frames.len() {
        table.push(vec![
            times[i],
            speed[i],
            speed_true[i],
            elong_m[i],
            elong_true[i],
        ]);
    }
    let fields = tracking_fields(
        &times,
        (&speed, &speed_true),
        (&elong_m, &elong_true),
        trigger_s,
    );
    (table, fields)
}

/// The boulder's speed at each frame: the slope of a least-squares straight line through the
/// `window` positions centred on it (NaN unless all of them are there and consecutive).
fn fitted_speeds(
    frames: &[(&CameraFrame, Option<&CamTruth>)],
    times: &[f64],
    boulder: &[Option<Vec3>],
    window: usize,
) -> Vec<f64> {
    let m = window / 2;
    let mut speed = vec![f64::NAN; frames.len()];
    for i in m..frames.len().saturating_sub(m) {
        let idx = i - m..=i + m;
        let consecutive = frames[i + m].0.counter - frames[i - m].0.counter == 2 * m as u32;
        if !consecutive || boulder[idx.clone()].iter().any(Option::is_none) {
            continue;
        }
        let tm = times[idx.clone()].iter().sum::<f64>() / window as f64;
        let (mut num, mut den) = (Vec3::ZERO, 0.0);
        for k in idx {
            let dt = times[k] - tm;
            num += boulder[k].unwrap_or_default() * dt;
            den += dt * dt;
        }
        speed[i] = (num / den).length();
    }
    speed
}

/// The distance of target `j` (a net point) at each frame from its first recorded position,
/// measured (by `point`, NaN where it is not seen) and true.
fn elongations(
    frames: &[(&CameraFrame, Option<&CamTruth>)],
    j: usize,
    point: &dyn Fn(&CameraFrame, usize) -> Option<Vec3>,
) -> (Vec<f64>, Vec<f64>) {
    let mut reference: Option<(Vec3, Vec3)> = None;
    let mut elong_m = vec![f64::NAN; frames.len()];
    let mut elong_true = vec![f64::NAN; frames.len()];
    for (i, (f, tr)) in frames.iter().enumerate() {
        let Some(p) = point(f, j) else { continue };
        let p_true = tr.map_or(Vec3::splat(f64::NAN), |t| t.pos[j]);
        let (r, r_true) = *reference.get_or_insert((p, p_true));
        elong_m[i] = (p - r).length();
        elong_true[i] = (p_true - r_true).length();
    }
    (elong_m, elong_true)
}

/// The tracking's summary: the errors of the measured speed and elongation against the
/// truth, the largest elongations and when, the speed at the trigger.
fn tracking_fields(
    times: &[f64],
    (speed, speed_true): (&[f64], &[f64]),
    (elong_m, elong_true): (&[f64], &[f64]),
    trigger_s: Option<f64>,
) -> Map<String, Value> {
    let mut fields = Map::new();
    let (rms, max, n) = errors(speed.iter().copied().zip(speed_true.iter().copied()));
    fields.insert("boulder_speed_rms_error_mps".into(), finite_or_null(rms));
    fields.insert("boulder_speed_max_error_mps".into(), finite_or_null(max));
    fields.insert("boulder_speed_frames".into(), n.into());
    let (rms, max, n) = errors(elong_m.iter().copied().zip(elong_true.iter().copied()));
    fields.insert("net_elongation_rms_error_m".into(), finite_or_null(rms));
    fields.insert("net_elongation_max_error_m".into(), finite_or_null(max));
    fields.insert("net_elongation_frames".into(), n.into());
    let argmax = |v: &[f64]| {
        v.iter().enumerate().filter(|(_, x)| x.is_finite()).fold(
            None,
            |best: Option<(usize, f64)>, (i, &x)| match best {
                Some((_, b)) if b >= x => best,
                _ => Some((i, x)),
            },
        )
    };
    for (key, series) in [("", elong_m), ("_true", elong_true)] {
        if let Some((i, x)) = argmax(series) {
            fields.insert(format!("max_net_elongation{key}_m"), x.into());
            fields.insert(format!("max_net_elongation{key}_time_s"), times[i].into());
            if let Some(t0) = trigger_s {
                fields.insert(
                    format!("max_net_elongation{key}_after_trigger_s"),
                    (times[i] - t0).into(),
                );
            }
        }
    }
    if let Some(t0) = trigger_s {
        // Impact speed: the last speed estimate before the trigger.
        if let Some(i) = (0..times.len())
            .rev()
            .find(|&i| times[i] <= t0 && speed[i].is_finite())
        {
            fields.insert("boulder_speed_at_trigger_mps".into(), speed[i].into());
            fields.insert(
                "boulder_speed_at_trigger_true_mps".into(),
                finite_or_null(speed_true[i]),
            );
        }
    }
    fields
}
