//! The wire format: golden bytes of every frame type (the worked examples of
//! `docs/wire-format.md`, byte for byte), the same bytes from the f64 and the f32 build, and a
//! seeded fault injector (random bytes, bit flips, byte drops and insertions, lost delimiters,
//! truncation) against the incremental decoder: it never panics, resynchronises at the next
//! delimiter, and every frame not touched by a fault is decoded exactly.
//!
//! A golden mismatch means the bytes on the wire changed: a decoder in the field (firmware,
//! analysis scripts) would misread the stream. Do not update the bytes; bump `FORMAT_VERSION`
//! and document the new layout instead.

/// Parses "01 0a ff" into bytes.
fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

// The worked examples of docs/wire-format.md: (name, encoded frame with its delimiter).
const HEADER: &str = "01 11 01 ef 9b af cd f8 ac d1 91 01 2a 03 ef b3 6f bc 00";
const SENSOR_TL: &str =
    "03 01 01 0a 04 54 4c 30 31 01 4e e8 07 04 40 9c 3b 01 03 a0 c1 04 40 9c 46 05 de eb 78 7b 00";
const SENSOR_CAM: &str = "13 01 0b 03 09 43 41 4d 5f 46 52 4f 4e 54 02 70 78 e8 07 01 03 80 3d 01 01 01 01 01 01 01 06 01 \
     80 08 80 06 04 80 bb 44 04 80 bb 44 04 c0 ff 43 08 c0 bf 43 10 f4 03 02 01 03 c0 40 01 01 01 01 \
     01 03 80 3f 01 01 02 3f 01 01 02 bf 01 01 02 3f 01 01 06 bf f0 ba f1 63 00";
const SAMPLE: &str = "0a 02 01 02 d0 0f 80 80 80 01 05 8d 36 25 4c 00";
const SAMPLE_CLIPPED: &str = "0f 02 01 03 b8 17 ff ff ff 07 01 ce cb 7d e1 00";
const CAMERA: &str = "0b 03 0b 07 d8 36 02 f0 7f f0 5f 09 1f c8 01 01 e0 07 85 e9 00";
const TRIGGER: &str = "0a 04 01 f8 c0 07 3d 56 57 65 00";
const END: &str = "12 05 02 01 e8 07 0b e8 07 ef fd b6 f5 0d 8f 25 bb 07 00";

macro_rules! golden_frames {
    ($rc:ident) => {{
        use $rc::wire::*;
        let name = |s: &str| -> Name { s.try_into().unwrap() };
        let unit = |s: &str| -> Unit { s.try_into().unwrap() };
        vec![
            (
                "header",
                HEADER,
                Frame::Header(StreamHeader {
                    version: 1,
                    scenario_digest: 0x0123_4567_89AB_CDEF,
                    seed: 42,
                    sensor_count: 3,
                }),
            ),
            (
                "sensor_tl",
                SENSOR_TL,
                Frame::Sensor(SensorInfo {
                    id: 1,
                    kind: SensorKind::TensionLink,
                    name: name("TL01"),
                    unit: unit("N"),
                    rate_hz: 1000,
                    calibration: Calibration {
                        gain: 40_000.0 / 8_388_608.0,
                        offset: -20.0,
                    },
                    capacity: 20_000.0,
                    camera: None,
                }),
            ),
            (
                "sensor_cam",
                SENSOR_CAM,
                Frame::Sensor(SensorInfo {
                    id: 11,
                    kind: SensorKind::Camera,
                    name: name("CAM_FRONT"),
                    unit: unit("px"),
                    rate_hz: 1000,
                    calibration: Calibration {
                        gain: 0.0625,
                        offset: 0.0,
                    },
                    capacity: 0.0,
                    camera: Some(CameraInfo {
                        width: 1024,
                        height: 768,
                        fx: 1500.0,
                        fy: 1500.0,
                        cx: 511.5,
                        cy: 383.5,
                        subpixel: 16,
                        exposure_us: 500,
                        targets: 2,
                        position: [6.0, 0.0, 1.0],
                        orientation: [0.5, -0.5, 0.5, -0.5],
                    }),
                }),
            ),
            (
                "sample",
                SAMPLE,
                Frame::Sample(Sample {
                    sensor: 1,
                    counter: 2,
                    t_us: 2000,
                    raw: 1 << 20,
                    flags: 0,
                }),
            ),
            (
                "sample_clipped",
                SAMPLE_CLIPPED,
                Frame::Sample(Sample {
                    sensor: 1,
                    counter: 3,
                    t_us: 3000,
                    raw: -(1 << 23),
                    flags: sample_flags::CLIPPED,
                }),
            ),
            (
                "camera",
                CAMERA,
                Frame::Camera(CameraFrame {
                    camera: 11,
                    counter: 7,
                    t_us: 7000,
                    targets: Targets::from_slice(&[
                        TargetObs {
                            u: 8184,
                            v: 6136,
                            flags: 0,
                        },
                        TargetObs {
                            u: -16,
                            v: 100,
                            flags: target_flags::OUT_OF_FRAME,
                        },
                    ])
                    .unwrap(),
                }),
            ),
            (
                "trigger",
                TRIGGER,
                Frame::Trigger(TriggerEvent {
                    sensor: 1,
                    t_us: 123_000,
                }),
            ),
            (
                "end",
                END,
                Frame::End(EndOfStream {
                    counts: Counts::from_slice(&[
                        SensorCount {
                            sensor: 1,
                            count: 1000,
                        },
                        SensorCount {
                            sensor: 11,
                            count: 1000,
                        },
                    ])
                    .unwrap(),
                    state_digest: 0xDEAD_BEEF,
                }),
            ),
        ]
    }};
}

macro_rules! golden_test {
    ($test:ident, $rc:ident) => {
        #[test]
        fn $test() {
            use $rc::wire::*;
            for (what, bytes, frame) in golden_frames!($rc) {
                let want = hex(bytes);
                let mut out = [0u8; MAX_FRAME];
                let n = encode(&frame, &mut out).unwrap();
                assert_eq!(&out[..n], &want[..], "{what}: encoded bytes changed");
                let mut d = FrameDecoder::new();
                let got: Vec<_> = d.feed(&want).collect();
                assert_eq!(got, vec![Ok(frame)], "{what}: decode");
            }
        }
    };
}

golden_test!(golden_bytes_f64_build, ringnet_core);
golden_test!(golden_bytes_f32_build, ringnet_core_f32);

/// The default tension link announces the calibration of the TL01 example (gain exactly
/// 40000 / 2^23 N per count; offset −20 N up to the rounding of 5 mV / 0.25 mV/N in each
/// precision) in both builds.
#[test]
fn default_tension_link_announces_the_documented_calibration() {
    use ringnet_core::sensors::{AnalogConfig, AnalogSensor};
    let c64 = AnalogSensor::new(1, AnalogConfig::tension_link_20kn(), 0)
        .unwrap()
        .info("TL01")
        .calibration;
    let c32 = ringnet_core_f32::sensors::AnalogSensor::new(
        1,
        ringnet_core_f32::sensors::AnalogConfig::tension_link_20kn(),
        0,
    )
    .unwrap()
    .info("TL01")
    .calibration;
    for (gain, offset) in [(c64.gain, c64.offset), (c32.gain, c32.offset)] {
        assert!(
            (gain as f64 / (40_000.0 / 8_388_608.0) - 1.0).abs() < 1e-6,
            "{gain}"
        );
        assert!((offset as f64 + 20.0).abs() < 1e-4, "{offset}");
    }
}

mod faults {
    use ringnet_core::sensors::Rng;
    use ringnet_core::wire::*;

    fn random_frame(r: &mut Rng) -> Frame {
        let pick = r.next_u64() % 100;
        let x = r.next_u64();
        match pick {
            0..=69 => Frame::Sample(Sample {
                sensor: (x % 16) as u16,
                counter: (x >> 8) as u32 % 100_000,
                t_us: x >> 20,
                raw: (x >> 4) as i32,
                flags: (x >> 60) as u8 & 7,
            }),
            70..=89 => {
                let mut targets = Targets::new();
                for i in 0..(x % (MAX_TARGETS as u64 + 1)) {
                    let y = r.next_u64();
                    targets
                        .push(TargetObs {
                            u: y as i32 >> 8,
                            v: (y >> 32) as i32 >> 8,
                            flags: i as u8 & 7,
                        })
                        .unwrap();
                }
                Frame::Camera(CameraFrame {
                    camera: 11,
                    counter: x as u32,
                    t_us: x >> 24,
                    targets,
                })
            }
            90..=94 => Frame::Trigger(TriggerEvent {
                sensor: x as u16,
                t_us: x >> 1,
            }),
            _ => {
                let mut counts = Counts::new();
                for i in 0..(x % (MAX_SENSORS as u64 + 1)) {
                    counts
                        .push(SensorCount {
                            sensor: i as u16,
                            count: (x >> i) as u32,
                        })
                        .unwrap();
                }
                Frame::End(EndOfStream {
                    counts,
                    state_digest: r.next_u64(),
                })
            }
        }
    }

    fn encoded(f: &Frame) -> Vec<u8> {
        let mut out = [0u8; MAX_FRAME];
        let n = encode(f, &mut out).unwrap();
        out[..n].to_vec()
    }

    #[test]
    fn random_bytes_never_panic_and_never_decode() {
        let mut r = Rng::new(0xF00D, 0);
        let mut d = FrameDecoder::new();
        let mut good = 0;
        for i in 0..1_000_000u32 {
            // Zero bytes at a realistic rate (~1 in 40) so that chunks reach COBS/CRC/postcard.
            let x = r.next_u64();
            let b = if x.is_multiple_of(40) {
                0
            } else {
                (x >> 8) as u8
            };
            if let Some(Ok(_)) = d.push(b) {
                good += 1;
            }
            if i % 100_000 == 0 {
                let _ = d.finish();
            }
        }
        // A CRC-32 lets a random chunk through with probability 2^-32 (and postcard must then
        // accept it too): ~25,000 chunks here.
        assert_eq!(good, 0);
        let s = d.stats();
        // Most random chunks are not even valid COBS; some reach the CRC check.
        assert!(s.cobs > 10_000 && s.crc > 50, "{s:?}");
        // And it recovers: a delimiter and a valid frame decode.
        let f = Frame::Trigger(TriggerEvent {
            sensor: 3,
            t_us: 99,
        });
        d.push(0);
        let got: Vec<_> = d.feed(&encoded(&f)).collect();
        assert_eq!(got, vec![Ok(f)]);
    }

    /// One fault confined to one frame (or, for a lost delimiter, merging two frames).
    #[derive(Debug, Clone, Copy)]
    enum Fault {
        FlipBit,
        RandomByte,
        DropByte,
        InsertBytes,
        InsertZero,
        LoseDelimiter,
        Truncate,
    }

    #[test]
    fn corrupted_streams_resynchronise_and_lose_only_the_corrupted_frames() {
        let faults = [
            Fault::FlipBit,
            Fault::RandomByte,
            Fault::DropByte,
            Fault::InsertBytes,
            Fault::InsertZero,
            Fault::LoseDelimiter,
            Fault::Truncate,
        ];
        let mut r = Rng::new(0xC0B5, 1);
        for round in 0..200 {
            let frames: Vec<Frame> = (0..200).map(|_| random_frame(&mut r)).collect();
            // Choose frames to corrupt (never two adjacent ones, so faults do not interact).
            let mut hit = vec![None; frames.len()];
            let mut i = (r.next_u64() % 5) as usize;
            while i < frames.len() - 1 {
                hit[i] = Some(faults[(r.next_u64() % faults.len() as u64) as usize]);
                i += 2 + (r.next_u64() % 8) as usize;
            }
            let mut stream = vec![0u8]; // writers start with a delimiter
            let mut expect = Vec::new();
            for (k, f) in frames.iter().enumerate() {
                let mut e = encoded(f);
                let body = e.len() - 1; // index of the delimiter
                match hit[k] {
                    None => {
                        // Lost with its predecessor if that one lost its delimiter.
                        if !matches!(
                            k.checked_sub(1).and_then(|j| hit[j]),
                            Some(Fault::LoseDelimiter)
                        ) {
                            expect.push(f.clone());
                        }
                    }
                    Some(Fault::FlipBit) => {
                        let at = (r.next_u64() % body as u64) as usize;
                        e[at] ^= 1 << (r.next_u64() % 8);
                    }
                    Some(Fault::RandomByte) => {
                        let at = (r.next_u64() % body as u64) as usize;
                        let old = e[at];
                        e[at] = loop {
                            let b = r.next_u64() as u8;
                            if b != old {
                                break b;
                            }
                        };
                    }
                    Some(Fault::DropByte) => {
                        let at = (r.next_u64() % body as u64) as usize;
                        e.remove(at);
                    }
                    Some(Fault::InsertBytes) => {
                        let at = (r.next_u64() % body as u64) as usize;
                        for _ in 0..1 + r.next_u64() % 4 {
                            e.insert(at, (r.next_u64() as u8).max(1));
                        }
                    }
                    Some(Fault::InsertZero) => {
                        let at = 1 + (r.next_u64() % (body as u64 - 1)) as usize;
                        e.insert(at, 0);
                    }
                    Some(Fault::LoseDelimiter) => {
                        e.pop();
                    }
                    Some(Fault::Truncate) => {
                        // Keep at least one byte (an empty frame is skipped, not counted).
                        let keep = 1 + (r.next_u64() % (body as u64 - 1)) as usize;
                        e.drain(keep..body);
                    }
                }
                stream.extend_from_slice(&e);
            }
            // Feed in random-sized chunks, as a UART driver would.
            let mut d = FrameDecoder::new();
            let mut got = Vec::new();
            let mut rest = &stream[..];
            while !rest.is_empty() {
                let n = (1 + r.next_u64() % 64).min(rest.len() as u64) as usize;
                got.extend(d.feed(&rest[..n]).filter_map(|x| x.ok()));
                rest = &rest[n..];
            }
            assert_eq!(d.finish(), None, "round {round}");
            assert_eq!(got.len(), expect.len(), "round {round}: {:?}", d.stats());
            assert_eq!(got, expect, "round {round}");
            let hits = hit.iter().filter(|h| h.is_some()).count() as u32;
            assert_eq!(d.stats().frames as usize, expect.len());
            assert!(d.stats().bad() >= hits, "round {round}: {:?}", d.stats());
        }
    }
}
