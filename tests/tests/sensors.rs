//! Instrument models against ground truth, in both precisions: the tension-link chain (DC gain,
//! −3 dB and −90° at the cut-off, quantisation step, clipping and its flag, noise and drift),
//! the pinhole camera against a hand-computed projection and its motion-blur centroid, the
//! laser's distance and dropout, PRNG reproducibility and independence, and the trigger's
//! pre-trigger buffer. Every tolerance says where it comes from.

macro_rules! sensor_tests {
    ($modname:ident, $rc:ident) => {
        mod $modname {
            use $rc::real::{m, Real, Vec3, PI};
            use $rc::sensors::{
                AnalogConfig, AnalogSensor, Camera, CameraConfig, Laser, LaserConfig, Rng, Sphere,
                Trigger, TriggerConfig, TriggerState,
            };
            use $rc::wire::{sample_flags, target_flags, CameraFrame, Sample};

            /// Runs `sensor` from 0 to `t_end` at solver step `dt` on the true value `f(t)`.
            fn run(
                mut s: AnalogSensor,
                dt: Real,
                t_end: Real,
                f: impl Fn(Real) -> Real,
            ) -> Vec<Sample> {
                let mut out = Vec::new();
                // One step past t_end, so that a sample due at t_end is not lost to the rounding
                // of i·dt just below it.
                let n = (t_end / dt + 0.5) as u64 + 1;
                for i in 0..=n {
                    let t = i as Real * dt;
                    s.update(t, f(t), |x| out.push(x)).unwrap();
                }
                out
            }

            /// Amplitude and phase (rad) of the component at `f` Hz of samples at instants t_us.
            fn fit(samples: &[(f64, f64)], f: f64) -> (f64, f64) {
                let (mut a, mut b) = (0.0, 0.0);
                for &(t, y) in samples {
                    a += y * (2.0 * core::f64::consts::PI * f * t).sin();
                    b += y * (2.0 * core::f64::consts::PI * f * t).cos();
                }
                let n = samples.len() as f64;
                let (a, b) = (2.0 * a / n, 2.0 * b / n);
                ((a * a + b * b).sqrt(), b.atan2(a))
            }

            #[test]
            fn transducer_dc_gain_with_default_noise() {
                // Default chain: 2 N rms noise, 20 N offset (tared), 0.1 N/s drift.
                let cfg = AnalogConfig::tension_link_20kn();
                let cal = cfg.calibration();
                let out = run(AnalogSensor::new(1, cfg, 7).unwrap(), 4e-6, 0.2, |_| 7860.0);
                assert_eq!(out.len(), 201);
                let mean = out.iter().map(|s| cal.apply(s.raw)).sum::<f64>() / out.len() as f64;
                // Standard error 2 N / sqrt(201) = 0.14 N; drift adds 0.1 N/s * 0.1 s mean = 0.01 N.
                assert!((mean - 7860.0).abs() < 0.6, "mean {mean}");
                let var = out
                    .iter()
                    .map(|s| (cal.apply(s.raw) - mean).powi(2))
                    .sum::<f64>()
                    / 200.0;
                // 2 N rms; the sample std of 201 values is within ±15 % with > 99.9 % probability.
                assert!((var.sqrt() - 2.0).abs() < 0.3, "rms {}", var.sqrt());
                assert!(out.iter().all(|s| s.flags == 0));
            }

            #[test]
            fn transducer_minus_3db_and_minus_90deg_at_cutoff() {
                // Ideal chain, 250 Hz sine of 10 kN through the 2nd-order 250 Hz Butterworth,
                // solver dt = 3 µs (does not divide the 1 ms sample period: interpolation).
                let cfg = AnalogConfig::tension_link_20kn().ideal();
                let cal = cfg.calibration();
                let f = 250.0;
                let out = run(AnalogSensor::new(1, cfg, 0).unwrap(), 3e-6, 0.4, |t| {
                    1e4 * m::sin(2.0 * PI * f * t)
                });
                // Skip the first 0.2 s (start transient), keep a whole number of periods.
                let tail: Vec<(f64, f64)> = out
                    .iter()
                    .filter(|s| s.t_us >= 200_000 && s.t_us < 400_000)
                    .map(|s| (s.t_us as f64 * 1e-6, cal.apply(s.raw)))
                    .collect();
                assert_eq!(tail.len(), 200);
                let (amp, phase) = fit(&tail, f as f64);
                // Bilinear transform with pre-warping: exactly 1/sqrt(2) at fc; f32 rounding in
                // the filter over 1.3e5 steps and interpolation stay well within 0.5 %.
                assert!(
                    (amp / 1e4 - core::f64::consts::FRAC_1_SQRT_2).abs() < 0.005,
                    "gain {}",
                    amp / 1e4
                );
                // The phase of a 2nd-order Butterworth at fc is −90°; ±1° allows the same errors.
                let deg = phase.to_degrees();
                assert!((deg + 90.0).abs() < 1.0, "phase {deg}");
                // At fc/10 the gain is 1 within 0.01 % (|H| = 1/sqrt(1 + 1e-4)).
                let out = run(AnalogSensor::new(1, cfg, 0).unwrap(), 3e-6, 0.4, |t| {
                    1e4 * m::sin(2.0 * PI * 25.0 * t)
                });
                let tail: Vec<(f64, f64)> = out
                    .iter()
                    .filter(|s| s.t_us >= 200_000 && s.t_us < 400_000)
                    .map(|s| (s.t_us as f64 * 1e-6, cal.apply(s.raw)))
                    .collect();
                let (amp, _) = fit(&tail, 25.0);
                assert!(
                    (amp / 1e4 - 1.0).abs() < 5e-4,
                    "gain at fc/10 {}",
                    amp / 1e4
                );
            }

            #[test]
            fn transducer_quantisation_step() {
                // A 12-bit ADC makes the step visible: lsb = 10 V / 2048 = 4.88 mV = 19.53 N.
                let cfg = AnalogConfig {
                    adc_bits: 12,
                    filter_order: 0,
                    ..AnalogConfig::tension_link_20kn().ideal()
                };
                let cal = cfg.calibration();
                assert!((cal.gain as f64 - 10.0 / 2048.0 / 2.5e-4).abs() < 1e-5);
                let out = run(AnalogSensor::new(1, cfg, 0).unwrap(), 1e-5, 0.1, |t| {
                    1000.0 * t
                });
                for w in out.windows(2) {
                    // The ramp rises 1 N per sample: codes never skip and never fall.
                    assert!(w[1].raw - w[0].raw == 0 || w[1].raw - w[0].raw == 1);
                }
                for s in &out {
                    let truth = 1000.0 * s.t_us as f64 * 1e-6;
                    // Round to nearest: within half a step of the truth.
                    assert!(
                        (cal.apply(s.raw) - truth).abs() <= 0.5 * cal.gain as f64 + 1e-3,
                        "{} vs {truth}",
                        cal.apply(s.raw)
                    );
                }
                assert_eq!(out.last().unwrap().raw, 5); // 100 N / 19.53 N = 5.12
            }

            #[test]
            fn transducer_clips_at_range_with_flag() {
                let cfg = AnalogConfig::tension_link_20kn().ideal();
                let out = run(AnalogSensor::new(1, cfg, 0).unwrap(), 1e-5, 0.05, |t| {
                    if t < 0.01 {
                        19_000.0
                    } else if t < 0.02 {
                        39_000.0
                    } else if t < 0.03 {
                        45_000.0
                    } else {
                        -45_000.0
                    }
                });
                let at = |ms: u64| out.iter().find(|s| s.t_us == ms * 1000).unwrap();
                assert_eq!(at(5).flags, 0);
                assert_eq!(at(15).flags, sample_flags::OVER_CAPACITY); // 39 kN: within the ±40 kN range
                assert_eq!(
                    at(25).flags,
                    sample_flags::OVER_CAPACITY | sample_flags::CLIPPED
                );
                assert_eq!(at(25).raw, (1 << 23) - 1);
                assert_eq!(at(45).raw, -(1 << 23));
                assert_eq!(
                    at(45).flags,
                    sample_flags::OVER_CAPACITY | sample_flags::CLIPPED
                );
            }

            #[test]
            fn transducer_linear_drift() {
                let cfg = AnalogConfig {
                    drift_v_per_s: 25e-6,
                    ..AnalogConfig::tension_link_20kn().ideal()
                };
                let cal = cfg.calibration();
                let out = run(AnalogSensor::new(1, cfg, 0).unwrap(), 1e-4, 2.0, |_| 0.0);
                // 25 µV/s / 0.25 mV/N = 0.1 N/s: 0.2 N after 2 s, within one LSB (4.8 mN).
                assert!((cal.apply(out.last().unwrap().raw) - 0.2).abs() < 0.005);
            }

            #[test]
            fn same_seed_same_samples_other_seed_independent() {
                let cfg = AnalogConfig::tension_link_20kn();
                let a = run(AnalogSensor::new(1, cfg, 11).unwrap(), 5e-6, 0.5, |_| 100.0);
                let b = run(AnalogSensor::new(1, cfg, 11).unwrap(), 5e-6, 0.5, |_| 100.0);
                let c = run(AnalogSensor::new(1, cfg, 12).unwrap(), 5e-6, 0.5, |_| 100.0);
                let d = run(AnalogSensor::new(2, cfg, 11).unwrap(), 5e-6, 0.5, |_| 100.0);
                assert_eq!(a, b);
                let noise = |v: &[Sample]| -> Vec<f64> {
                    let mean = v.iter().map(|s| s.raw as f64).sum::<f64>() / v.len() as f64;
                    v.iter().map(|s| s.raw as f64 - mean).collect()
                };
                let corr = |x: &[f64], y: &[f64]| {
                    let sxy: f64 = x.iter().zip(y).map(|(a, b)| a * b).sum();
                    let sxx: f64 = x.iter().map(|a| a * a).sum();
                    let syy: f64 = y.iter().map(|a| a * a).sum();
                    sxy / (sxx * syy).sqrt()
                };
                let (na, nc, nd) = (noise(&a), noise(&c), noise(&d));
                // 501 samples: independent noise has |r| < 4/sqrt(501) = 0.18 with p > 0.9999.
                assert!(corr(&na, &nc).abs() < 0.18, "seeds {}", corr(&na, &nc));
                assert!(corr(&na, &nd).abs() < 0.18, "ids {}", corr(&na, &nd));
            }

            #[test]
            fn prng_uniform_is_uniform_and_seeds_differ() {
                let mut r = Rng::new(2024, 0);
                let mut bins = [0u32; 10];
                for _ in 0..100_000 {
                    let u = r.uniform();
                    assert!((0.0..1.0).contains(&u));
                    bins[(u * 10.0) as usize] += 1;
                }
                // Each bin: 10000 ± 95 (binomial sd); 6 sd.
                assert!(
                    bins.iter().all(|&b| (b as i64 - 10_000).abs() < 570),
                    "{bins:?}"
                );
                let mut a = Rng::new(1, 0);
                let mut b = Rng::new(2, 0);
                let same = (0..10_000).filter(|_| a.next_u64() == b.next_u64()).count();
                assert_eq!(same, 0);
                // Integer draws do not depend on the precision.
                assert_eq!(
                    Rng::new(5, 9).next_u64(),
                    ringnet_core::sensors::Rng::new(5, 9).next_u64()
                );
            }

            fn point_camera() -> CameraConfig {
                let mut cfg = CameraConfig::looking_at(Vec3::ZERO, Vec3::X, Vec3::Z);
                cfg.noise_px = 0.0;
                cfg.exposure_s = 0.0;
                cfg
            }

            #[test]
            fn camera_matches_hand_computed_pinhole() {
                // Camera at the origin looking along +x, z up: right = -y, down = -z.
                // p = (5, -1, 0.5): x_c = 1, y_c = -0.5, z_c = 5 →
                // u = 1500·1/5 + 511.5 = 811.5, v = 1500·(−0.5)/5 + 383.5 = 233.5.
                let cfg = point_camera();
                let (u, v) = cfg.project(Vec3::new(5.0, -1.0, 0.5)).unwrap();
                assert!(
                    (u - 811.5).abs() < 1e-3 && (v - 233.5).abs() < 1e-3,
                    "{u} {v}"
                );
                let mut cam = Camera::new(11, cfg, 0).unwrap();
                let mut frames: Vec<CameraFrame> = Vec::new();
                cam.update(0.0, &[Vec3::new(5.0, -1.0, 0.5)], &[], |f| frames.push(f))
                    .unwrap();
                assert_eq!(frames.len(), 1);
                let t = frames[0].targets[0];
                assert_eq!((t.u, t.v, t.flags), (811 * 16 + 8, 233 * 16 + 8, 0));
                // Out of frame: 2 m to the right at 5 m → u = 1111.5 > 1023.5.
                cam.update(1e-3, &[Vec3::new(5.0, -2.0, 0.0)], &[], |f| frames.push(f))
                    .unwrap();
                assert_eq!(frames[1].targets[0].flags, target_flags::OUT_OF_FRAME);
                assert_eq!(frames[1].t_us, 1000);
                assert_eq!(frames[1].counter, 1);
            }

            #[test]
            fn camera_motion_blur_centroid_is_the_exposure_average() {
                // Target at depth 5 m moving right at 10 m/s (parallel to the image plane, so the
                // projection is linear in time: 3000 px/s). Exposure 0.5 ms: the centroid is the
                // position at mid-exposure, 0.75 px right of the position at exposure start.
                let mut cfg = point_camera();
                cfg.exposure_s = 5e-4;
                let mut cam = Camera::new(11, cfg, 0).unwrap();
                let mut frames = Vec::new();
                let dt = 7e-6;
                let pos = |t: Real| Vec3::new(5.0, -10.0 * t, 0.0);
                for i in 0..=1000u32 {
                    let t = i as Real * dt;
                    cam.update(t, &[pos(t)], &[], |f| frames.push(f)).unwrap();
                }
                assert_eq!(frames.len(), 7); // exposures ending at 0.5, 1.5, ..., 6.5 ms
                for f in &frames {
                    let t0 = f.t_us as f64 * 1e-6;
                    let start = 511.5 + 3000.0 * t0;
                    let u = f.targets[0].u as f64 / 16.0;
                    // Quantisation 1/16 px: within 1/32 px of the mid-exposure position
                    // (+ f32 rounding of the trapezoidal sums).
                    assert!(
                        (u - (start + 0.75)).abs() <= 1.0 / 32.0 + 2e-3,
                        "{u} vs {}",
                        start + 0.75
                    );
                    assert_eq!(f.targets[0].v, 383 * 16 + 8);
                }
            }

            #[test]
            fn camera_occlusion_by_boulder() {
                let mut cfg = point_camera();
                cfg.targets = 2;
                let mut cam = Camera::new(11, cfg, 0).unwrap();
                let boulder = Sphere {
                    centre: Vec3::new(3.0, 0.0, 0.0),
                    radius: 0.2,
                };
                let mut frames = Vec::new();
                cam.update(
                    0.0,
                    &[boulder.centre, Vec3::new(6.0, 0.1, 0.0)],
                    &[boulder],
                    |f| frames.push(f),
                )
                .unwrap();
                assert_eq!(frames[0].targets[0].flags, 0); // the boulder's own centre
                assert_eq!(frames[0].targets[1].flags, target_flags::OCCLUDED); // net point behind it
            }

            #[test]
            fn laser_distance_noise_and_dropout() {
                let cfg = LaserConfig::over_flume(Vec3::ZERO, Vec3::Z, 0.25);
                let mut l = Laser::new(30, cfg, 3).unwrap();
                let mut out = Vec::new();
                let dt = 1e-5;
                for i in 0..=20_001u32 {
                    let t = i as Real * dt;
                    // 11.7 mm flow for 0.1 s, then a 230 mm surge (20 mm from the sensor: dropout).
                    let h = if t < 0.1 { 0.0117 } else { 0.23 };
                    l.update(t, h, |s| out.push(s)).unwrap();
                }
                assert_eq!(out.len(), 501); // 2500 Hz for 0.2 s
                let first: Vec<f64> = out
                    .iter()
                    .filter(|s| s.t_us < 100_000)
                    .map(|s| s.raw as f64 * 1e-5)
                    .collect();
                let mean = first.iter().sum::<f64>() / first.len() as f64;
                // 0.25 − 0.0117 = 0.2383 m; 0.05 mm noise / sqrt(250) + resolution.
                assert!((mean - 0.2383).abs() < 2e-5, "{mean}");
                assert!(out
                    .iter()
                    .filter(|s| s.t_us > 100_000)
                    .all(|s| s.flags == sample_flags::DROPOUT && s.raw == 0));
            }

            #[test]
            fn trigger_pre_buffer_holds_the_half_second_before() {
                // 1 kHz transducer, force ramp crossing 5 N at 0.8 s; trigger 5 N, 0.5 s pre,
                // 0.2 s post. Ring buffer of 0.5 s × 1000 Hz + 1 samples.
                let cfg = AnalogConfig::tension_link_20kn().ideal();
                let cal = cfg.calibration();
                let all = run(AnalogSensor::new(1, cfg, 0).unwrap(), 1e-5, 1.5, |t| {
                    if t < 0.8 {
                        0.0
                    } else {
                        1000.0 * (t - 0.8) + 5.5
                    }
                });
                let tcfg = TriggerConfig {
                    pre_us: 500_000,
                    post_us: 200_000,
                    ..TriggerConfig::above(1, cal, 5.0)
                };
                let mut store = vec![Sample::default(); 501];
                let mut tr = Trigger::new(tcfg, &mut store).unwrap();
                let mut rec = Vec::new();
                let mut event = None;
                for s in &all {
                    if let Some(e) = tr.push(*s, tcfg.sample_level(s), |x| rec.push(x)) {
                        event = Some(e);
                    }
                }
                let at = event.unwrap().t_us;
                // The first sample above 5 N (the 250 Hz filter delays the step by ~1-2 ms).
                let first = all.iter().find(|s| cal.apply(s.raw) > 5.0).unwrap().t_us;
                assert_eq!(at, first);
                assert!((800_000..805_000).contains(&at), "{at}");
                assert_eq!(tr.state(), TriggerState::Done { at_us: at });
                assert_eq!(tr.overwritten(), 0);
                assert!(tr.pre_trigger_complete());
                // [t0 − 0.5 s, t0 + 0.2 s): 500 + 200 samples, exactly those of the full record.
                let want: Vec<Sample> = all
                    .iter()
                    .copied()
                    .filter(|s| s.t_us + 500_000 >= at && s.t_us < at + 200_000)
                    .collect();
                assert_eq!(rec.len(), 700);
                assert_eq!(rec, want);
                // A too-small buffer loses the oldest and says so.
                let mut small = vec![Sample::default(); 100];
                let mut tr = Trigger::new(tcfg, &mut small).unwrap();
                let mut n = 0;
                for s in &all {
                    tr.push(*s, tcfg.sample_level(s), |_| n += 1);
                }
                assert_eq!(n, 100 + 200);
                assert!(tr.overwritten() > 0);
                assert!(!tr.pre_trigger_complete());
            }
        }
    };
}

sensor_tests!(f64_build, ringnet_core);
sensor_tests!(f32_build, ringnet_core_f32);

/// The doc example of `ringnet_core::sensors`.
#[test]
fn module_doc_example() {
    use ringnet_core::sensors::{AnalogConfig, AnalogSensor};
    let mut tl = AnalogSensor::new(1, AnalogConfig::tension_link_20kn(), 42).unwrap();
    let mut n = 0;
    for i in 0..=2000u32 {
        let t = i as ringnet_core::Real * 5e-6; // solver dt = 5 µs
        tl.update(t, 1000.0, |_sample| n += 1).unwrap();
    }
    assert_eq!(n, 11); // 1 kHz: samples at 0, 1, ..., 10 ms
}
