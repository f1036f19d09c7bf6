//! LZF decompression (PCD `binary_compressed`), bounds-checked: corrupt input is an
//! error, never a panic or an over-long allocation.

/// Largest expansion LZF can produce (264 bytes from a 3-byte back reference).
const MAX_RATIO: usize = 88;

/// Decompresses `input`, which must expand to exactly `out_len` bytes.
pub fn decompress(input: &[u8], out_len: usize) -> Result<Vec<u8>, String> {
    // The best LZF can do is 3 input bytes for a 264-byte back reference, so a claim
    // beyond that ratio is corrupt; checking it first bounds the allocation.
    if out_len > input.len().saturating_mul(MAX_RATIO) {
        return Err(format!(
            "{} compressed bytes cannot expand to the declared {out_len} bytes",
            input.len()
        ));
    }
    let mut out = Vec::with_capacity(out_len);
    let mut i = 0;
    while i < input.len() {
        let ctrl = input[i] as usize;
        i += 1;
        if ctrl < 32 {
            // A literal run of ctrl + 1 bytes.
            let len = ctrl + 1;
            if i + len > input.len() {
                return Err(format!(
                    "literal run of {len} bytes at byte {i} overruns the data"
                ));
            }
            if out.len() + len > out_len {
                return Err(format!("data expands past the declared {out_len} bytes"));
            }
            out.extend_from_slice(&input[i..i + len]);
            i += len;
        } else {
            // A back reference: length in the top 3 bits (7 = extended), offset in 13 bits.
            let mut len = ctrl >> 5;
            if len == 7 {
                let Some(&ext) = input.get(i) else {
                    return Err("back reference cut short".into());
                };
                len += ext as usize;
                i += 1;
            }
            len += 2;
            let Some(&lo) = input.get(i) else {
                return Err("back reference cut short".into());
            };
            i += 1;
            let back = ((ctrl & 0x1f) << 8) + lo as usize + 1;
            if back > out.len() {
                return Err(format!(
                    "back reference {back} bytes before the start of the output"
                ));
            }
            if out.len() + len > out_len {
                return Err(format!("data expands past the declared {out_len} bytes"));
            }
            let start = out.len() - back;
            if back >= len {
                out.extend_from_within(start..start + len);
            } else {
                // Overlapping copy: repeats the last `back` bytes.
                for k in 0..len {
                    let b = out[start + k];
                    out.push(b);
                }
            }
        }
    }
    if out.len() != out_len {
        return Err(format!(
            "data expands to {} bytes, the header says {out_len}",
            out.len()
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literal_and_back_reference() {
        // "abcabcabc": literal "abc", then a back reference of 6 at distance 3.
        let data = [2u8, b'a', b'b', b'c', (4 << 5) as u8, 2];
        assert_eq!(decompress(&data, 9).unwrap(), b"abcabcabc");
    }

    #[test]
    fn extended_length() {
        // literal "x", then back ref len 7+3+2 = 12 at distance 1.
        let data = [0u8, b'x', 7 << 5, 3, 0];
        assert_eq!(decompress(&data, 13).unwrap(), vec![b'x'; 13]);
    }

    #[test]
    fn corrupt_input_is_an_error() {
        assert!(decompress(&[5, 1, 2], 6).is_err());
        assert!(decompress(&[(1 << 5) as u8, 9], 3).is_err());
        assert!(decompress(&[0, 1], 5).is_err());
        assert!(decompress(&[7 << 5], 20).is_err());
        // A lying size is refused before any allocation.
        assert!(decompress(&[0, 1], usize::MAX)
            .unwrap_err()
            .contains("cannot expand"));
    }

    #[test]
    fn max_ratio_is_reachable_and_accepted() {
        // literal "x", then back references of the maximum length 264 at distance 1.
        let mut data = vec![0u8, b'x'];
        for _ in 0..10 {
            data.extend_from_slice(&[7 << 5, 255, 0]);
        }
        let out = decompress(&data, 1 + 10 * 264).unwrap();
        assert!(out.iter().all(|&b| b == b'x'));
        assert!(out.len() <= data.len() * MAX_RATIO);
    }
}
