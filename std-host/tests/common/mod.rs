//! Helpers shared by the `ringnet hil` tests.

use ringnet_core::monitor::{Config, Monitor};
use ringnet_core::wire::{self, Frame, FrameDecoder, RxCounts, MAX_FRAME};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Command, Output};

/// Runs the `ringnet` command with `args` (no `RUST_LOG` from the caller's environment).
pub fn ringnet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ringnet"))
        .args(args)
        .env_remove("RUST_LOG")
        .output()
        .unwrap()
}

/// A fake monitoring unit on the other end of a TCP link: decodes until the End frame, runs
/// the core monitor, answers with its Event report.
pub fn fake_unit(mut s: TcpStream) -> Vec<u8> {
    let mut dec = FrameDecoder::new();
    let mut mon = Monitor::new(Config::DEFAULT);
    let mut all = Vec::new();
    let mut buf = [0u8; 1024];
    'read: loop {
        let n = s.read(&mut buf).unwrap();
        assert!(n > 0, "link closed before the End frame");
        all.extend_from_slice(&buf[..n]);
        for f in dec.feed(&buf[..n]).flatten() {
            mon.push(&f);
            if matches!(f, Frame::End(_)) {
                break 'read;
            }
        }
    }
    let st = dec.stats();
    let report = mon.report(RxCounts {
        frames: st.frames,
        cobs: st.cobs,
        crc: st.crc,
        postcard: st.postcard,
        overlong: st.overlong,
        queue_overflow: 0,
    });
    let mut out = [0u8; MAX_FRAME];
    let n = wire::encode(&Frame::Event(report), &mut out).unwrap();
    s.write_all(&out[..n]).unwrap();
    all
}
