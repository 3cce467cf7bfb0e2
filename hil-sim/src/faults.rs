//! A seeded link fault injector, and what a receiver will count because of it.
//!
//! Faults, per byte in this order: a byte inside a **burst** is dropped; else a burst starts
//! with probability `burst` (that byte and the next `burst_len − 1` are dropped); else the byte
//! is **dropped** with probability `drop`; else it is **corrupted** with probability `corrupt`
//! (XOR with a random non-zero value, so it always changes); then each of its bits is
//! **flipped** with probability `flip`. Per slot (one write of the pacer), a **delay** of
//! `delay_ms` is inserted before the write with probability `delay`. Every draw comes from the
//! core's counter PRNG (`ringnet_core::sensors::Rng`) under `seed`, so a configuration and a
//! byte sequence give the same faults on every run.
//!
//! **Accounting.** [`account`] compares what the injector emitted with the original frames:
//! the emitted bytes split at each `0x00` into chunks; an empty chunk is skipped by a receiver;
//! a chunk byte-identical to the next not-yet-matched original frames (in order) is that frame
//! delivered intact; every other chunk is exactly one bad frame for a
//! `ringnet_core::wire::FrameDecoder` (COBS, CRC, postcard or overlong: it counts one error
//! per delimited chunk, and an overlong chunk once). A corrupted chunk that still passes the
//! CRC-32 would be missed, with probability 2⁻³² per chunk.

use crate::schedule::Slot;
use ringnet_core::sensors::Rng;
use ringnet_core::wire::{DELIMITER, MAX_ENCODED};
use serde::Serialize;
use std::fmt;
use std::str::FromStr;
use std::time::Duration;

/// The fault model's parameters (all zero: a clean link).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FaultConfig {
    /// Probability that a byte is dropped.
    pub drop: f64,
    /// Probability that a byte is replaced by a different random value.
    pub corrupt: f64,
    /// Probability that a bit is flipped.
    pub flip: f64,
    /// Probability, per byte, that a burst of dropped bytes starts there.
    pub burst: f64,
    /// Bytes dropped by one burst.
    pub burst_len: u32,
    /// Probability, per slot, of an extra pause before it is written.
    pub delay: f64,
    /// That pause, ms.
    pub delay_ms: f64,
    /// Seed of every draw.
    pub seed: u64,
}

impl FaultConfig {
    /// True if the configuration changes nothing.
    pub fn is_clean(&self) -> bool {
        self.drop == 0.0
            && self.corrupt == 0.0
            && self.flip == 0.0
            && self.burst == 0.0
            && (self.delay == 0.0 || self.delay_ms == 0.0)
    }

    /// Checks every parameter's range; the error names the parameter, its value and the range.
    pub fn validate(&self) -> Result<(), String> {
        for (name, p) in [
            ("drop", self.drop),
            ("corrupt", self.corrupt),
            ("flip", self.flip),
            ("burst", self.burst),
            ("delay", self.delay),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!(
                    "fault `{name}={p}` is not a probability: give a value from 0 to 1"
                ));
            }
        }
        if self.burst > 0.0 && self.burst_len == 0 {
            return Err("fault `burst_len=0` with `burst` > 0: give burst_len ≥ 1 bytes".into());
        }
        if !(self.delay_ms >= 0.0 && self.delay_ms <= 60_000.0) {
            return Err(format!(
                "fault `delay_ms={}` is out of range: give 0 to 60000 ms",
                self.delay_ms
            ));
        }
        Ok(())
    }
}

impl FromStr for FaultConfig {
    type Err = String;
    /// `none`, or `key=value` pairs separated by commas: `drop`, `corrupt`, `flip`, `burst`,
    /// `delay` (probabilities), `burst_len` (bytes), `delay_ms`, `seed`. Defaults: 0, except
    /// `burst_len` 16, `delay_ms` 5, `seed` 1.
    fn from_str(s: &str) -> Result<Self, String> {
        let mut c = FaultConfig {
            burst_len: 16,
            delay_ms: 5.0,
            seed: 1,
            ..FaultConfig::default()
        };
        if s.trim() == "none" || s.trim().is_empty() {
            return Ok(c);
        }
        for pair in s.split(',') {
            let (k, v) = pair.split_once('=').ok_or_else(|| {
                format!("fault {pair:?} is not key=value (e.g. `drop=0.01,seed=3`)")
            })?;
            let (k, v) = (k.trim(), v.trim());
            let float = || {
                v.parse::<f64>()
                    .map_err(|_| format!("fault `{k}={v}`: {v:?} is not a number"))
            };
            let int = || {
                v.parse::<u64>()
                    .map_err(|_| format!("fault `{k}={v}`: {v:?} is not a whole number"))
            };
            match k {
                "drop" => c.drop = float()?,
                "corrupt" => c.corrupt = float()?,
                "flip" => c.flip = float()?,
                "burst" => c.burst = float()?,
                "delay" => c.delay = float()?,
                "delay_ms" => c.delay_ms = float()?,
                "burst_len" => {
                    c.burst_len = u32::try_from(int()?)
                        .map_err(|_| format!("fault `burst_len={v}` is too large"))?
                }
                "seed" => c.seed = int()?,
                _ => {
                    return Err(format!(
                        "unknown fault {k:?}: use drop, corrupt, flip, burst, burst_len, delay, \
                         delay_ms, seed"
                    ))
                }
            }
        }
        c.validate()?;
        Ok(c)
    }
}

/// What the injector did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FaultStats {
    /// Bytes offered.
    pub bytes_in: u64,
    /// Bytes emitted.
    pub bytes_out: u64,
    /// Single bytes dropped (outside bursts).
    pub dropped: u64,
    /// Bursts started.
    pub bursts: u64,
    /// Bytes dropped by bursts.
    pub burst_bytes: u64,
    /// Bytes replaced by a different value.
    pub corrupted: u64,
    /// Bits flipped.
    pub flipped_bits: u64,
    /// Slots delayed.
    pub delays: u64,
    /// Their total extra pause, ms.
    pub delay_total_ms: f64,
}

impl fmt::Display for FaultStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} bytes in, {} out: {} dropped, {} bursts ({} bytes), {} corrupted, {} bits \
             flipped, {} delays ({:.1} ms)",
            self.bytes_in,
            self.bytes_out,
            self.dropped,
            self.bursts,
            self.burst_bytes,
            self.corrupted,
            self.flipped_bits,
            self.delays,
            self.delay_total_ms
        )
    }
}

/// The seeded injector.
#[derive(Clone, Debug)]
pub struct Injector {
    cfg: FaultConfig,
    bytes: Rng,
    slots: Rng,
    burst_left: u32,
    stats: FaultStats,
}

impl Injector {
    /// An injector for `cfg`.
    pub fn new(cfg: FaultConfig) -> Self {
        Injector {
            cfg,
            bytes: Rng::new(cfg.seed, 0x4849_4c5f_4259_5445), // "HIL_BYTE"
            slots: Rng::new(cfg.seed, 0x4849_4c5f_534c_4f54), // "HIL_SLOT"
            burst_left: 0,
            stats: FaultStats::default(),
        }
    }

    /// Its configuration.
    pub fn config(&self) -> &FaultConfig {
        &self.cfg
    }

    /// The statistics so far.
    pub fn stats(&self) -> FaultStats {
        self.stats
    }

    fn hit(rng: &mut Rng, p: f64) -> bool {
        p > 0.0 && rng.uniform() < p
    }

    /// Passes `input` through the faults, appending what survives to `out`.
    pub fn apply(&mut self, input: &[u8], out: &mut Vec<u8>) {
        let c = self.cfg;
        for &b in input {
            self.stats.bytes_in += 1;
            if self.burst_left > 0 {
                self.burst_left -= 1;
                self.stats.burst_bytes += 1;
                continue;
            }
            if Self::hit(&mut self.bytes, c.burst) {
                self.stats.bursts += 1;
                self.stats.burst_bytes += 1;
                self.burst_left = c.burst_len.saturating_sub(1);
                continue;
            }
            if Self::hit(&mut self.bytes, c.drop) {
                self.stats.dropped += 1;
                continue;
            }
            let mut b = b;
            if Self::hit(&mut self.bytes, c.corrupt) {
                b ^= (self.bytes.next_u64() % 255) as u8 + 1;
                self.stats.corrupted += 1;
            }
            if c.flip > 0.0 {
                for bit in 0..8 {
                    if Self::hit(&mut self.bytes, c.flip) {
                        b ^= 1 << bit;
                        self.stats.flipped_bits += 1;
                    }
                }
            }
            out.push(b);
            self.stats.bytes_out += 1;
        }
    }

    /// The extra pause before the next slot (zero for most).
    pub fn slot_delay(&mut self) -> Duration {
        if self.cfg.delay_ms > 0.0 && Self::hit(&mut self.slots, self.cfg.delay) {
            self.stats.delays += 1;
            self.stats.delay_total_ms += self.cfg.delay_ms;
            Duration::from_secs_f64(self.cfg.delay_ms * 1e-3)
        } else {
            Duration::ZERO
        }
    }
}

/// What a receiver of the emitted bytes will count ([`account`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Accounting {
    /// Frames in the original bytes.
    pub sent_frames: u64,
    /// Of them, delivered byte for byte (a receiver decodes exactly these).
    pub intact: u64,
    /// Of them, not delivered intact.
    pub destroyed: u64,
    /// Bad frames a receiver counts (one per non-empty chunk that is not an original frame,
    /// plus an overlong chunk still open at the end).
    pub bad_frames: u64,
    /// Bytes after the last delimiter (a receiver holds them until the next `0x00`; they are
    /// counted as bad only when it comes, or as truncated by `FrameDecoder::finish`).
    pub pending_bytes: u64,
}

impl fmt::Display for Accounting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} frames sent, {} intact, {} destroyed; a receiver counts {} bad frames{}",
            self.sent_frames,
            self.intact,
            self.destroyed,
            self.bad_frames,
            if self.pending_bytes > 0 {
                format!(
                    " ({} bytes pending without a delimiter)",
                    self.pending_bytes
                )
            } else {
                String::new()
            }
        )
    }
}

/// The frames (non-empty `0x00`-delimited chunks) of `bytes`, and the bytes after the last
/// delimiter.
pub fn chunks(bytes: &[u8]) -> (Vec<&[u8]>, &[u8]) {
    let mut out = Vec::new();
    let mut rest = bytes;
    while let Some(i) = rest.iter().position(|&b| b == DELIMITER) {
        if i > 0 {
            out.push(&rest[..i]);
        }
        rest = &rest[i + 1..];
    }
    (out, rest)
}

/// What a `FrameDecoder` fed `emitted` counts, given the `original` bytes they were made from
/// (both whole streams of delimited frames).
pub fn account(original: &[u8], emitted: &[u8]) -> Accounting {
    let (orig, _) = chunks(original);
    let (got, pending) = chunks(emitted);
    let mut next = 0;
    let mut a = Accounting {
        sent_frames: orig.len() as u64,
        ..Accounting::default()
    };
    for c in got {
        match orig[next..].iter().position(|o| *o == c) {
            Some(j) => {
                next += j + 1;
                a.intact += 1;
            }
            None => a.bad_frames += 1,
        }
    }
    if pending.len() > MAX_ENCODED {
        a.bad_frames += 1; // the decoder counts an overlong frame before its delimiter
    } else {
        a.pending_bytes = pending.len() as u64;
    }
    a.destroyed = a.sent_frames - a.intact;
    a
}

/// Passes every slot through `inj` (no delays), as the pacer would; returns the emitted bytes.
pub fn apply_to_slots(inj: &mut Injector, slots: &[Slot]) -> Vec<u8> {
    let mut out = Vec::new();
    for s in slots {
        inj.apply(&s.bytes, &mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::{tests::stream, Schedule, SensorFilter};
    use ringnet_core::wire::FrameDecoder;

    fn decode(bytes: &[u8]) -> ringnet_core::wire::DecodeStats {
        let mut d = FrameDecoder::new();
        for _ in d.feed(bytes) {}
        d.stats()
    }

    #[test]
    fn parses_and_validates() {
        let c: FaultConfig = "drop=0.01, burst=0.001,burst_len=20,seed=7"
            .parse()
            .unwrap();
        assert_eq!((c.drop, c.burst, c.burst_len, c.seed), (0.01, 0.001, 20, 7));
        assert_eq!(c.delay_ms, 5.0);
        assert!("none".parse::<FaultConfig>().unwrap().is_clean());
        for (bad, needle) in [
            ("drop=2", "drop=2"),
            ("drop", "key=value"),
            ("wobble=1", "wobble"),
            ("seed=-1", "whole number"),
            ("burst=0.1,burst_len=0", "burst_len"),
            ("flip=x", "not a number"),
        ] {
            let e = bad.parse::<FaultConfig>().unwrap_err();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn same_seed_same_faults() {
        let cfg: FaultConfig = "corrupt=0.05,drop=0.02,burst=0.01,flip=0.001,seed=3"
            .parse()
            .unwrap();
        let input: Vec<u8> = (0..10_000u32).map(|i| (i * 31 % 251) as u8).collect();
        let run = || {
            let mut inj = Injector::new(cfg);
            let mut out = Vec::new();
            inj.apply(&input, &mut out);
            (out, inj.stats())
        };
        let (a, sa) = run();
        assert_eq!((a.clone(), sa), run());
        assert_eq!(sa.bytes_in, 10_000);
        assert_eq!(
            sa.bytes_out,
            sa.bytes_in - sa.dropped - sa.burst_bytes,
            "{sa}"
        );
        // Rates near their probabilities (binomial, 10 000 draws: 5 sigma bands).
        assert!((300..=700).contains(&sa.corrupted), "{sa}");
        assert!((120..=290).contains(&sa.dropped), "{sa}");
        assert!(sa.bursts > 40 && sa.bursts < 160, "{sa}");
        let clean = Injector::new(FaultConfig::default());
        let mut c = clean.clone();
        let mut out = Vec::new();
        c.apply(&input, &mut out);
        assert_eq!(out, input);
    }

    /// The accounting predicts the decoder's counts exactly, over many seeds and fault mixes.
    #[test]
    fn accounting_matches_the_decoder() {
        let sched = Schedule::from_frames(&stream(300), &SensorFilter::All).unwrap();
        let original = sched.concatenated();
        let mixes = [
            "corrupt=0.01,burst=0.002,burst_len=16",
            "drop=0.01",
            "flip=0.002",
            "corrupt=0.2",
            "burst=0.01,burst_len=400",
            "drop=0.3,flip=0.05",
        ];
        let mut total_bad = 0;
        for mix in mixes {
            for seed in 0..40 {
                let cfg: FaultConfig = format!("{mix},seed={seed}").parse().unwrap();
                let mut inj = Injector::new(cfg);
                let emitted = apply_to_slots(&mut inj, &sched.slots);
                let a = account(&original, &emitted);
                let d = decode(&emitted);
                assert_eq!(
                    d.bad(),
                    a.bad_frames as u32,
                    "{mix} seed {seed}: {d:?} vs {a}"
                );
                assert_eq!(d.frames, a.intact as u32, "{mix} seed {seed}: {d:?} vs {a}");
                assert_eq!(a.intact + a.destroyed, a.sent_frames);
                total_bad += a.bad_frames;
            }
        }
        assert!(total_bad > 1000, "the faults did something ({total_bad})");
        let clean = account(&original, &original);
        assert_eq!(
            (clean.intact, clean.bad_frames),
            (sched.frame_count() as u64, 0)
        );
    }

    #[test]
    fn overlong_and_pending_tails() {
        let mut e = vec![0u8];
        e.extend(std::iter::repeat_n(7u8, MAX_ENCODED + 5));
        let a = account(&[], &e);
        assert_eq!(a.bad_frames, 1);
        assert_eq!(decode(&e).bad(), 1);
        let a = account(&[], &[0, 5, 6]);
        assert_eq!((a.bad_frames, a.pending_bytes), (0, 2));
        assert_eq!(decode(&[0, 5, 6]).bad(), 0);
    }

    #[test]
    fn delays_are_counted() {
        let mut inj = Injector::new("delay=0.5,delay_ms=2,seed=4".parse().unwrap());
        let n: u32 = (0..1000)
            .map(|_| (inj.slot_delay() > Duration::ZERO) as u32)
            .sum();
        assert_eq!(inj.stats().delays, n as u64);
        assert!((400..600).contains(&n));
        assert!((inj.stats().delay_total_ms - 2.0 * n as f64).abs() < 1e-9);
    }
}
