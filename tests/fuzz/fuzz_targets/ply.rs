//! Fuzzes the PLY reader on bytes in memory: any input gives Ok or Err, never a
//! panic, a hang or an absurd allocation.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(c) = place_cloud::cloud::read_ply_bytes(data, Path::new("fuzz.ply")) {
        assert!(c
            .points
            .iter()
            .all(|p| p.coords.iter().all(|v| v.is_finite())));
        assert_eq!(
            c.len() + c.provenance.invalid_dropped,
            c.provenance.declared
        );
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
