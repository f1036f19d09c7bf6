//! Fuzzes the PCD reader (ascii, binary, binary_compressed/LZF) on bytes in memory:
//! any input gives Ok or Err, never a panic, a hang or an absurd allocation.
#![no_main]

use libfuzzer_sys::fuzz_target;
use place_cloud::cloud::Layout;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(c) = place_cloud::cloud::read_pcd_bytes(data, Path::new("fuzz.pcd")) {
        assert!(c
            .points
            .iter()
            .all(|p| p.coords.iter().all(|v| v.is_finite())));
        assert_eq!(
            c.len() + c.provenance.invalid_dropped,
            c.provenance.declared
        );
        if let Layout::Organised {
            width,
            height,
            pixels,
        } = &c.layout
        {
            assert_eq!(pixels.len(), c.len());
            assert!(pixels
                .iter()
                .all(|&p| (p as u64) < *width as u64 * *height as u64));
            assert!(pixels.windows(2).all(|w| w[0] < w[1]));
        }
        for n in [
            c.colors.as_ref().map(Vec::len),
            c.normals.as_ref().map(Vec::len),
            c.labels.as_ref().map(Vec::len),
        ]
        .into_iter()
        .flatten()
        {
            assert_eq!(n, c.len());
        }
    }
});
