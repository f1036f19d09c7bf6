//! LZF decompression (PCD `binary_compressed`).
