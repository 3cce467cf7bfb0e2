//! The recording's tables: each transducer's measured values beside the truth, and the
//! boulder speed and net elongation an experimenter gets from the camera tracks alone.

use super::recorder::*;
use crate::record::Table;
use ringnet_core::wire::{target_flags, Calibration, CameraFrame, CameraInfo, SensorInfo};
use ringnet_core::{Quat, Vec3};
use serde_json::{Map, Value};

pub(super) fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        Value::from(x)
    } else {
        Value::Null
    }
}

/// `transducer_<id>` tables and the per-transducer peaks.
pub(super) fn transducer_tables(
    links: &[Link],
    cals: &[Calibration],
    recorded: &[Item],
    tables: &mut Vec<Table>,
    summary: &mut Map<String, Value>,
    trigger_s: Option<f64>,
) {
    let mut per = Map::new();
    let (mut best, mut best_true) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut best_name = String::new();
    for (l, cal) in links.iter().zip(cals) {
        let mut t = Table::new(
            &format!("transducer_{}", l.id),
            &[
                "timestamp_us",
                "raw_counts",
                "force_n",
                "flags",
                "true_force_n",
            ],
        );
        let (mut peak, mut peak_t, mut true_peak, mut true_at_samples) = (
            f64::NEG_INFINITY,
            f64::NAN,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        let mut flagged = 0u64;
        for it in recorded {
            if let Item::Sample { s, truth, true_max } = it {
                if s.sensor != l.id {
                    continue;
                }
                let x = cal.apply(s.raw);
                t.push(vec![s.t_us as f64, s.raw as f64, x, s.flags as f64, *truth]);
                if x > peak {
                    peak = x;
                    peak_t = s.t_us as f64 * 1e-6;
                }
                true_peak = true_peak.max(*true_max);
                true_at_samples = true_at_samples.max(*truth);
                flagged += (s.flags != 0) as u64;
            }
        }
        let mut m = Map::new();
        m.insert("measured_peak_n".into(), finite_or_null(peak));
        m.insert("measured_peak_time_s".into(), finite_or_null(peak_t));
        if let Some(t0) = trigger_s {
            m.insert(
                "measured_peak_after_trigger_s".into(),
                finite_or_null(peak_t - t0),
            );
        }
        m.insert("true_peak_n".into(), finite_or_null(true_peak));
        m.insert(
            "true_peak_at_samples_n".into(),
            finite_or_null(true_at_samples),
        );
        m.insert("calibration_offset_n".into(), (cal.offset as f64).into());
        m.insert("flagged_samples".into(), flagged.into());
        m.insert("samples".into(), (t.rows.len() as u64).into());
        per.insert(l.name.clone(), Value::Object(m));
        if peak > best {
            best = peak;
            best_name = l.name.clone();
        }
        best_true = best_true.max(true_peak);
        tables.push(t);
    }
    summary.insert(
        "measured_peak_transducer_force_n".into(),
        finite_or_null(best),
    );
    summary.insert("measured_peak_transducer".into(), best_name.into());
    summary.insert(
        "true_peak_transducer_force_n".into(),
        finite_or_null(best_true),
    );
    summary.insert("transducers".into(), Value::Object(per));
}

/// The `camera_<key>` table of camera number `ci`: each recorded frame's targets, measured
/// beside the true projection.
pub(super) fn camera_table(ci: usize, cam: &Cam, recorded: &[Item]) -> Table {
    let mut t = Table::new(
        &format!("camera_{}", cam.key),
        &[
            "timestamp_us",
            "target",
            "u_px",
            "v_px",
            "flags",
            "true_u_px",
            "true_v_px",
        ],
    );
    let sub = cam.cfg.subpixel as f64;
    for it in recorded {
        if let Item::Camera { f, cam: c, truth } = it {
            if *c as usize != ci {
                continue;
            }
            let tr = cam.truths.get(*truth as usize);
            for (j, o) in f.targets.iter().enumerate() {
                let [tu, tv] = tr.map_or([f64::NAN; 2], |x| x.uv[j]);
                t.push(vec![
                    f.t_us as f64,
                    j as f64,
                    o.u as f64 / sub,
                    o.v as f64 / sub,
                    o.flags as f64,
                    tu,
                    tv,
                ]);
            }
        }
    }
    t
}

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
    let mut fields = Map::new();
    let Some(ci) = info.camera else {
        return (table, fields);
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
        .map(|(f, _)| f.t_us as f64 * 1e-6 + half_exp)
        .collect();
    let boulder: Vec<Option<Vec3>> = frames.iter().map(|(f, _)| point(f, 0)).collect();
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
    let mut reference: Option<(Vec3, Vec3)> = None;
    let mut elong_m = vec![f64::NAN; frames.len()];
    let mut elong_true = vec![f64::NAN; frames.len()];
    if let Some(j) = elong {
        for (i, (f, tr)) in frames.iter().enumerate() {
            let Some(p) = point(f, j) else { continue };
            let p_true = tr.map_or(Vec3::splat(f64::NAN), |t| t.pos[j]);
            let (r, r_true) = *reference.get_or_insert((p, p_true));
            elong_m[i] = (p - r).length();
            elong_true[i] = (p_true - r_true).length();
        }
    }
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
    for (key, series) in [("", &elong_m), ("_true", &elong_true)] {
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
        if let Some(i) = (0..frames.len())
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
    (table, fields)
}
