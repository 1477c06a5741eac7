//! Reading a small text file (parameter file, calibration YAML, rosbag2 metadata) with a size
//! cap. These are read before any parameter is known, so the cap is a constant rather than a
//! parameter; real ones are a few KiB, and the cap keeps a wrong path (a log, a device) from
//! being read into memory.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// The largest text file read: 1 MiB.
pub const MAX_TEXT_FILE_BYTES: u64 = 1 << 20;

/// The file's text, or an error when it is larger than [`MAX_TEXT_FILE_BYTES`] or not UTF-8.
pub fn read_text_file(path: &Path) -> std::io::Result<String> {
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_TEXT_FILE_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_TEXT_FILE_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidData,
            format!("larger than {MAX_TEXT_FILE_BYTES} bytes, the limit for a text file"),
        ));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_the_size() {
        let dir = std::env::temp_dir().join(format!("kpe_text_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let small = dir.join("small.yaml");
        std::fs::write(&small, "a: 1\n").unwrap();
        assert_eq!(read_text_file(&small).unwrap(), "a: 1\n");
        let exact = dir.join("exact.yaml");
        std::fs::write(&exact, vec![b'#'; MAX_TEXT_FILE_BYTES as usize]).unwrap();
        assert_eq!(
            read_text_file(&exact).unwrap().len() as u64,
            MAX_TEXT_FILE_BYTES
        );
        let big = dir.join("big.yaml");
        std::fs::write(&big, vec![b'#'; MAX_TEXT_FILE_BYTES as usize + 1]).unwrap();
        let e = read_text_file(&big).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::InvalidData);
        assert!(e.to_string().contains("larger than 1048576 bytes"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
