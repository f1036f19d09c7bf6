//! Reading the files a user names (scans, object lists, sizes, models, intrinsics,
//! `--existing`): regular files only, refused by their metadata *before* they are
//! opened (a FIFO with no writer would block, `/dev/zero` never ends), and never
//! more bytes than a cap.

use crate::{Error, Result};
use std::io::Read;
use std::path::Path;

/// Cap on a text input (object list, JSON, XML, list of scans): 64 MiB.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// What a path that is not a regular file is, for messages.
fn special_kind(ft: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_dir() {
        "a directory"
    } else {
        "an unknown kind of file"
    }
}

/// The size in bytes of `path`, which must be a regular file (symbolic links are
/// followed). Directories, FIFOs, devices and sockets are refused, naming the file,
/// without opening it.
pub fn regular_file_len(path: &Path) -> Result<u64> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let ft = meta.file_type();
    if !ft.is_file() {
        return Err(Error::format(
            path,
            format!(
                "is {}, not a regular file (pipes, devices and folders are not read)",
                special_kind(&ft)
            ),
        ));
    }
    Ok(meta.len())
}

/// Reads a regular file whole, at most `max_bytes` bytes (a larger file is refused,
/// naming its size and the cap; so is one that grows past the cap while read).
pub fn read_regular_file(path: &Path, max_bytes: u64) -> Result<Vec<u8>> {
    let len = regular_file_len(path)?;
    let too_big = |n: u64| {
        Error::format(
            path,
            format!(
                "is {n} bytes, more than the {} this input may have ({max_bytes} bytes)",
                human_bytes(max_bytes)
            ),
        )
    };
    if len > max_bytes {
        return Err(too_big(len));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// Reads a UTF-8 text file of at most `max_bytes` (see [`read_regular_file`]).
pub fn read_text_file(path: &Path, max_bytes: u64) -> Result<String> {
    let bytes = read_regular_file(path, max_bytes)?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        Error::format(
            path,
            format!("is not UTF-8 text (invalid byte at offset {at})"),
        )
    })
}

/// `n` bytes in KiB, MiB or GiB for messages.
pub fn human_bytes(n: u64) -> String {
    const K: f64 = 1024.0;
    let x = n as f64;
    if x >= K * K * K {
        format!("{:.1} GiB", x / (K * K * K))
    } else if x >= K * K {
        format!("{:.1} MiB", x / (K * K))
    } else if x >= K {
        format!("{:.1} KiB", x / K)
    } else {
        format!("{n} B")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_a_directory_and_a_device_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_regular_file(dir.path(), 10).unwrap_err().to_string();
        assert!(e.contains("is a directory, not a regular file"), "{e}");
        #[cfg(unix)]
        {
            let e = read_regular_file(Path::new("/dev/zero"), 10)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("/dev/zero: is a character device, not a regular file"),
                "{e}"
            );
        }
    }

    #[test]
    fn caps_the_size() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.txt");
        std::fs::write(&p, "0123456789").unwrap();
        assert_eq!(read_text_file(&p, 10).unwrap(), "0123456789");
        let e = read_text_file(&p, 9).unwrap_err().to_string();
        assert!(e.contains("t.txt: is 10 bytes, more than the 9 B"), "{e}");
        std::fs::write(&p, b"ab\xffc").unwrap();
        let e = read_text_file(&p, 9).unwrap_err().to_string();
        assert!(
            e.contains("not UTF-8 text (invalid byte at offset 2)"),
            "{e}"
        );
    }

    #[test]
    fn human_bytes_units() {
        assert_eq!(human_bytes(64 << 20), "64.0 MiB");
        assert_eq!(human_bytes(512), "512 B");
    }
}
