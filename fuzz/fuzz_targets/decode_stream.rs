//! Arbitrary bytes into the stream decoder, one byte at a time and in one slice: it must never
//! panic, both ways must agree, and every frame it accepts must re-encode to bytes that decode
//! to the same frame.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ringnet_core::wire::{encode, FrameDecoder, MAX_FRAME};

fuzz_target!(|data: &[u8]| {
    let mut bytewise = FrameDecoder::new();
    let mut a = Vec::new();
    for &b in data {
        if let Some(r) = bytewise.push(b) {
            a.push(r);
        }
    }
    let _ = bytewise.finish();

    let mut slice = FrameDecoder::new();
    let b: Vec<_> = slice.feed(data).collect();
    let _ = slice.finish();
    assert_eq!(a, b);
    assert_eq!(bytewise.stats(), slice.stats());

    for frame in a.into_iter().flatten() {
        let mut buf = [0u8; MAX_FRAME];
        let n = encode(&frame, &mut buf).expect("a decoded frame re-encodes");
        let mut d = FrameDecoder::new();
        let again: Vec<_> = d.feed(&buf[..n]).collect();
        assert_eq!(again, vec![Ok(frame)]);
    }
});
