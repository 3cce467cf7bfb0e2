//! The recording's tables: each transducer's and each camera's measured values beside the
//! truth.

use super::recorder::*;
use crate::record::Table;
use ringnet_core::wire::Calibration;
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
                    peak_t = s.t_us as f64 / 1e6;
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
