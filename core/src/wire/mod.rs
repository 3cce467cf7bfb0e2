//! The wire format of instrument streams: postcard frames with a CRC-32, COBS framing.
//!
//! A stream is a sequence of frames, each sent as
//!
//! ```text
//! COBS( postcard(Frame) ‖ CRC-32(postcard(Frame)) as 4 bytes little endian ) ‖ 0x00
//! ```
//!
//! (`docs/wire-format.md` specifies every byte). [`encode`] writes one frame into a caller's
//! buffer; [`FrameDecoder`] is fed bytes one at a time (a UART) or in slices (a file), keeps at
//! most [`MAX_ENCODED`] bytes, never allocates and never panics: a corrupted frame is counted
//! by what was wrong with it ([`DecodeError`]) and decoding resynchronises at the next `0x00`.
//! Empty frames (`0x00 0x00`) are skipped silently, so a writer may send a `0x00` first to
//! flush whatever partial frame a receiver holds.

mod cobs;
mod crc;
mod frames;

pub use cobs::max_encoded_len;
pub use crc::crc32;
pub use frames::*;

use crate::error::{Error, Result, Store};

/// Largest decoded frame: postcard bytes plus the 4 CRC bytes.
pub const MAX_PAYLOAD: usize = 320;
/// Largest encoded frame, without its `0x00` delimiter.
pub const MAX_ENCODED: usize = max_encoded_len(MAX_PAYLOAD);
/// Buffer size that holds any encoded frame with its delimiter.
pub const MAX_FRAME: usize = MAX_ENCODED + 1;
/// Frame delimiter.
pub const DELIMITER: u8 = 0x00;

/// Encodes `frame` (postcard, CRC-32, COBS, delimiter) into `out`; returns the bytes written.
/// A frame too large for [`MAX_PAYLOAD`] or for `out` is a `CapacityFull` error.
pub fn encode(frame: &Frame, out: &mut [u8]) -> Result<usize> {
    let mut body = [0u8; MAX_PAYLOAD];
    let n = match postcard::to_slice(frame, &mut body[..MAX_PAYLOAD - 4]) {
        Ok(s) => s.len(),
        Err(_) => {
            return Err(Error::CapacityFull {
                store: Store::Buffer,
                capacity: MAX_PAYLOAD as u32,
            })
        }
    };
    let c = crc32(&body[..n]).to_le_bytes();
    body[n..n + 4].copy_from_slice(&c);
    let full = Error::CapacityFull {
        store: Store::Buffer,
        capacity: out.len() as u32,
    };
    let len = cobs::encode(&body[..n + 4], out).ok_or(full)?;
    *out.get_mut(len).ok_or(full)? = DELIMITER;
    Ok(len + 1)
}

/// What was wrong with a frame that did not decode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum DecodeError {
    /// Not valid COBS.
    Cobs,
    /// Shorter than its CRC, or the CRC does not match.
    Crc,
    /// The CRC matched but the bytes are not a [`Frame`] (unknown type, bad length, trailing
    /// bytes): a newer format, or a writer bug.
    Postcard,
    /// More than [`MAX_ENCODED`] bytes before a delimiter.
    Overlong,
    /// The input ended inside a frame ([`FrameDecoder::finish`]).
    Truncated,
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            DecodeError::Cobs => "invalid COBS framing",
            DecodeError::Crc => "CRC mismatch",
            DecodeError::Postcard => "CRC valid but not a known frame (newer format?)",
            DecodeError::Overlong => "frame longer than the maximum",
            DecodeError::Truncated => "stream ended inside a frame",
        })
    }
}

impl core::error::Error for DecodeError {}

/// Counts of a decoder: good frames and bad frames by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DecodeStats {
    /// Frames decoded.
    pub frames: u32,
    /// Frames with invalid COBS.
    pub cobs: u32,
    /// Frames with a bad CRC.
    pub crc: u32,
    /// Frames with a good CRC that did not deserialise.
    pub postcard: u32,
    /// Overlong frames.
    pub overlong: u32,
    /// A partial frame at the end of the input.
    pub truncated: u32,
}

impl DecodeStats {
    /// All bad frames.
    pub fn bad(&self) -> u32 {
        self.cobs + self.crc + self.postcard + self.overlong + self.truncated
    }
}

/// Decodes one frame from its COBS bytes (without the delimiter), in place.
pub fn decode_frame(encoded: &mut [u8]) -> core::result::Result<Frame, DecodeError> {
    let n = cobs::decode_in_place(encoded).ok_or(DecodeError::Cobs)?;
    if n < 4 {
        return Err(DecodeError::Crc);
    }
    let (body, c) = encoded[..n].split_at(n - 4);
    if crc32(body).to_le_bytes() != c {
        return Err(DecodeError::Crc);
    }
    match postcard::take_from_bytes::<Frame>(body) {
        Ok((f, [])) => Ok(f),
        _ => Err(DecodeError::Postcard),
    }
}

/// Incremental, allocation-free stream decoder with a fixed [`MAX_ENCODED`]-byte buffer.
#[derive(Clone, Debug, Default)]
pub struct FrameDecoder {
    buf: heapless::Vec<u8, MAX_ENCODED>,
    /// Discarding the rest of an overlong frame until the next delimiter.
    skipping: bool,
    stats: DecodeStats,
}

impl FrameDecoder {
    /// A decoder waiting for the first frame.
    pub const fn new() -> Self {
        FrameDecoder {
            buf: heapless::Vec::new(),
            skipping: false,
            stats: DecodeStats {
                frames: 0,
                cobs: 0,
                crc: 0,
                postcard: 0,
                overlong: 0,
                truncated: 0,
            },
        }
    }

    /// Feeds one byte; returns a frame (or why it was bad) when `byte` ends one.
    pub fn push(&mut self, byte: u8) -> Option<core::result::Result<Frame, DecodeError>> {
        if byte != DELIMITER {
            if !self.skipping && self.buf.push(byte).is_err() {
                self.skipping = true;
                self.buf.clear();
                self.stats.overlong += 1;
                return Some(Err(DecodeError::Overlong));
            }
            return None;
        }
        if self.skipping {
            self.skipping = false;
            return None;
        }
        if self.buf.is_empty() {
            return None;
        }
        let r = decode_frame(&mut self.buf);
        self.buf.clear();
        match r {
            Ok(_) => self.stats.frames += 1,
            Err(DecodeError::Cobs) => self.stats.cobs += 1,
            Err(DecodeError::Crc) => self.stats.crc += 1,
            Err(_) => self.stats.postcard += 1,
        }
        Some(r)
    }

    /// Feeds a slice; the iterator yields each frame (or error) as its delimiter is reached.
    /// Bytes after the last delimiter stay buffered for the next call.
    pub fn feed<'d, 'b>(&'d mut self, bytes: &'b [u8]) -> Feed<'d, 'b> {
        Feed { dec: self, bytes }
    }

    /// Ends the input: a partial frame still buffered is counted and reported as truncated.
    pub fn finish(&mut self) -> Option<DecodeError> {
        let partial = !self.buf.is_empty();
        self.buf.clear();
        self.skipping = false;
        if partial {
            self.stats.truncated += 1;
            Some(DecodeError::Truncated)
        } else {
            None
        }
    }

    /// The counts so far.
    pub fn stats(&self) -> DecodeStats {
        self.stats
    }
}

/// Iterator returned by [`FrameDecoder::feed`].
#[derive(Debug)]
pub struct Feed<'d, 'b> {
    dec: &'d mut FrameDecoder,
    bytes: &'b [u8],
}

impl Iterator for Feed<'_, '_> {
    type Item = core::result::Result<Frame, DecodeError>;
    fn next(&mut self) -> Option<Self::Item> {
        while let Some((&b, rest)) = self.bytes.split_first() {
            self.bytes = rest;
            if let Some(r) = self.dec.push(b) {
                return Some(r);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Frame {
        Frame::Sample(Sample {
            sensor: 1,
            counter: 2,
            t_us: 3000,
            raw: -5,
            flags: 0,
        })
    }

    #[test]
    fn roundtrip_one_byte_at_a_time() {
        let mut out = [0u8; MAX_FRAME];
        let n = encode(&sample(), &mut out).unwrap();
        let mut d = FrameDecoder::new();
        let mut got = None;
        for &b in &out[..n] {
            if let Some(r) = d.push(b) {
                got = Some(r);
            }
        }
        assert_eq!(got, Some(Ok(sample())));
        assert_eq!(d.stats().frames, 1);
    }

    #[test]
    fn largest_frames_fit() {
        let mut counts = heapless::Vec::new();
        for i in 0..MAX_SENSORS {
            counts
                .push(SensorCount {
                    sensor: u16::MAX - i as u16,
                    count: u32::MAX,
                })
                .unwrap();
        }
        let end = Frame::End(EndOfStream {
            counts,
            state_digest: u64::MAX,
        });
        let mut targets = heapless::Vec::new();
        for _ in 0..MAX_TARGETS {
            targets
                .push(TargetObs {
                    u: i32::MIN,
                    v: i32::MIN,
                    flags: 0xFF,
                })
                .unwrap();
        }
        let cam = Frame::Camera(CameraFrame {
            camera: u16::MAX,
            counter: u32::MAX,
            t_us: u64::MAX,
            targets,
        });
        let mut name = Name::new();
        for _ in 0..NAME_LEN {
            name.push('x').unwrap();
        }
        let mut unit = Unit::new();
        for _ in 0..UNIT_LEN {
            unit.push('y').unwrap();
        }
        let info = Frame::Sensor(SensorInfo {
            id: u16::MAX,
            kind: SensorKind::Camera,
            name,
            unit,
            rate_hz: u32::MAX,
            calibration: Calibration {
                gain: 1.0,
                offset: 1.0,
            },
            capacity: 1.0,
            camera: Some(CameraInfo {
                width: u16::MAX,
                height: u16::MAX,
                fx: 1.0,
                fy: 1.0,
                cx: 1.0,
                cy: 1.0,
                subpixel: u16::MAX,
                exposure_us: u32::MAX,
                targets: u8::MAX,
                position: [1.0; 3],
                orientation: [1.0; 4],
            }),
        });
        let mut channels = ChannelReports::new();
        for i in 0..MAX_REPORT_CHANNELS {
            channels
                .push(ChannelReport {
                    sensor: u16::MAX - i as u16,
                    baseline: f32::MAX,
                    drift_per_s: f32::MIN,
                    peak: f32::MAX,
                    peak_t_us: u32::MAX,
                    saturated: u32::MAX,
                })
                .unwrap();
        }
        let report = Frame::Event(EventReport {
            triggered: true,
            onset_us: u64::MAX,
            onset_sensor: u16::MAX,
            ended: true,
            end_us: u64::MAX,
            duration_us: u32::MAX,
            channels,
            rx: RxCounts {
                frames: u32::MAX,
                cobs: u32::MAX,
                crc: u32::MAX,
                postcard: u32::MAX,
                overlong: u32::MAX,
                queue_overflow: u32::MAX,
            },
        });
        let mut body = [0u8; MAX_PAYLOAD];
        let n = postcard::to_slice(&report, &mut body).unwrap().len();
        assert_eq!(n, 312, "largest event report body");
        for f in [end, cam, info, report] {
            let mut out = [0u8; MAX_FRAME];
            let n = encode(&f, &mut out).unwrap();
            let mut d = FrameDecoder::new();
            let got: heapless::Vec<_, 2> = d.feed(&out[..n]).collect();
            assert_eq!(&got[..], &[Ok(f)]);
        }
    }

    /// The worked example of `docs/wire-format.md` (event report), byte for byte.
    #[test]
    fn event_report_example_bytes() {
        let mut channels = ChannelReports::new();
        channels
            .push(ChannelReport {
                sensor: 6,
                baseline: 0.25,
                drift_per_s: -0.5,
                peak: 40000.0,
                peak_t_us: 1_904_000,
                saturated: 15,
            })
            .unwrap();
        let f = Frame::Event(EventReport {
            triggered: true,
            onset_us: 1_810_000,
            onset_sensor: 6,
            ended: true,
            end_us: 1_976_000,
            duration_us: 166_000,
            channels,
            rx: RxCounts {
                frames: 9937,
                cobs: 1,
                crc: 2,
                ..RxCounts::default()
            },
        });
        let mut out = [0u8; MAX_FRAME];
        let n = encode(&f, &mut out).unwrap();
        let wire = [
            0x10, 0x06, 0x01, 0xd0, 0xbc, 0x6e, 0x06, 0x01, 0xc0, 0xcd, 0x78, 0xf0, 0x90, 0x0a,
            0x01, 0x06, 0x01, 0x03, 0x80, 0x3e, 0x01, 0x01, 0x02, 0xbf, 0x0c, 0x40, 0x1c, 0x47,
            0x80, 0x9b, 0x74, 0x0f, 0xd1, 0x4d, 0x01, 0x02, 0x01, 0x01, 0x05, 0xae, 0xe3, 0x1c,
            0x88, 0x00,
        ];
        assert_eq!(&out[..n], &wire[..]);
        let mut d = FrameDecoder::new();
        assert_eq!(d.feed(&wire).next(), Some(Ok(f)));
    }

    #[test]
    fn corrupt_and_overlong() {
        let mut out = [0u8; MAX_FRAME];
        let n = encode(&sample(), &mut out).unwrap();
        let mut d = FrameDecoder::new();
        out[3] ^= 0x10;
        if out[3] == 0 {
            out[3] = 1;
        }
        assert!(matches!(d.feed(&out[..n]).next(), Some(Err(_))));
        for _ in 0..MAX_ENCODED + 10 {
            assert!(d.push(0x55).is_none_or(|r| r == Err(DecodeError::Overlong)));
        }
        assert_eq!(d.push(0), None);
        let mut good = [0u8; MAX_FRAME];
        let n = encode(&sample(), &mut good).unwrap();
        assert_eq!(d.feed(&good[..n]).next(), Some(Ok(sample())));
        assert_eq!(d.stats().overlong, 1);
        assert_eq!(d.stats().bad(), 2);
        assert_eq!(d.stats().frames, 1);
        d.push(7);
        assert_eq!(d.finish(), Some(DecodeError::Truncated));
    }
}
