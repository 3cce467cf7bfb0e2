//! Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999), in-crate and allocation-free.
//!
//! The encoding has no zero byte, so `0x00` can delimit frames. The input is cut after every
//! zero byte and after every run of 254 non-zero bytes; each group is sent as a code byte
//! `n + 1` (`n` = its non-zero bytes, 0..=254) followed by those bytes; the group's trailing zero
//! is implied unless the code is `0xFF` or the group is the last one. No empty group is added
//! after a final run of 254 bytes (as in the reference code). Encoded length is at most
//! `len + len / 254 + 1`.

/// Worst-case encoded length of `n` bytes (without the delimiter).
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// COBS-encodes `input` into `out`; returns the encoded length (no delimiter), or `None` if
/// `out` is too small.
pub(crate) fn encode(input: &[u8], out: &mut [u8]) -> Option<usize> {
    let n = input.len();
    let mut code_at = 0usize;
    let mut o = 1usize;
    let mut code: u8 = 1;
    for (i, &b) in input.iter().enumerate() {
        if b == 0 {
            *out.get_mut(code_at)? = code;
            code_at = o;
            o += 1;
            code = 1;
        } else {
            *out.get_mut(o)? = b;
            o += 1;
            code += 1;
            if code == 0xFF {
                *out.get_mut(code_at)? = code;
                code = 1;
                if i + 1 == n {
                    return Some(o);
                }
                code_at = o;
                o += 1;
            }
        }
    }
    *out.get_mut(code_at)? = code;
    Some(o)
}

/// Decodes the COBS bytes `buf` in place (a decoded byte is never written ahead of the input
/// still to read); returns the decoded length, or `None` if `buf` is not valid COBS (a zero
/// code byte, or a group running past the end).
pub(crate) fn decode_in_place(buf: &mut [u8]) -> Option<usize> {
    let n = buf.len();
    let mut i = 0usize;
    let mut o = 0usize;
    while i < n {
        let code = buf[i] as usize;
        if code == 0 {
            return None;
        }
        i += 1;
        let end = i + code - 1;
        if end > n {
            return None;
        }
        while i < end {
            buf[o] = buf[i];
            o += 1;
            i += 1;
        }
        if code != 0xFF && i < n {
            // o < i <= n: each group's code byte leaves room for its implied zero.
            buf[o] = 0;
            o += 1;
        }
    }
    Some(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roundtrip(input: &[u8]) -> heapless::Vec<u8, 1024> {
        let mut enc = [0u8; 1024];
        let n = encode(input, &mut enc).unwrap();
        assert!(n <= max_encoded_len(input.len()));
        assert!(!enc[..n].contains(&0));
        let mut v: heapless::Vec<u8, 1024> = heapless::Vec::from_slice(&enc[..n]).unwrap();
        let d = decode_in_place(&mut v).unwrap();
        assert_eq!(&v[..d], input);
        heapless::Vec::from_slice(&enc[..n]).unwrap()
    }

    #[test]
    fn wikipedia_examples() {
        assert_eq!(&roundtrip(&[0x00])[..], &[0x01, 0x01]);
        assert_eq!(&roundtrip(&[0x00, 0x00])[..], &[0x01, 0x01, 0x01]);
        assert_eq!(
            &roundtrip(&[0x11, 0x22, 0x00, 0x33])[..],
            &[0x03, 0x11, 0x22, 0x02, 0x33]
        );
        assert_eq!(
            &roundtrip(&[0x11, 0x00, 0x00, 0x00])[..],
            &[0x02, 0x11, 0x01, 0x01, 0x01]
        );
        assert_eq!(&roundtrip(b"Hi!")[..], &[0x04, b'H', b'i', b'!']);
        assert_eq!(&roundtrip(&[])[..], &[0x01]);
    }

    #[test]
    fn long_runs() {
        let mut data = [0u8; 600];
        for (i, b) in data.iter_mut().enumerate() {
            *b = (i % 255) as u8 + 1;
        }
        for len in [253, 254, 255, 508, 509, 600] {
            let e = roundtrip(&data[..len]);
            if len == 254 {
                assert_eq!(e.len(), 255); // 0xFF + 254 bytes, no trailing empty group
                assert_eq!(e[0], 0xFF);
            }
        }
        data[254] = 0;
        roundtrip(&data);
    }

    #[test]
    fn malformed() {
        let mut b = [0x05, 1, 2];
        assert_eq!(decode_in_place(&mut b), None);
        let mut b = [0x02, 1, 0x00];
        assert_eq!(decode_in_place(&mut b), None);
    }
}
