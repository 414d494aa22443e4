//! The input policy of the whole SDK: how much of a file, an archive, an object graph or a rate
//! signbot accepts before it refuses with a clear error, instead of reading until memory runs
//! out, allocating for an absurd number or looping forever.
//!
//! Every limit is a named constant; the error that refuses an input names the limit and how to
//! raise it. The byte limits a real user could need more of (a long recording, a big dataset
//! archive) are raised with the `SIGNBOT_MAX_INPUT_MB` environment variable ([`max_input_bytes`]);
//! the structural ones (nesting depth, rates) bound what no real file needs.
//!
//! Inputs are read through [`read_bounded`] / [`read_to_string_bounded`], which accept regular
//! files only (a device such as `/dev/zero`, a FIFO or a folder is refused before a byte is
//! read) and never hold more than the limit.
//!
//! # Example
//! ```
//! use signbot_core::limits::{read_bounded, InputError};
//!
//! let dir = std::env::temp_dir().join(format!("signbot-limits-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! std::fs::write(dir.join("clip.json"), b"{}").unwrap();
//! assert_eq!(read_bounded(&dir.join("clip.json"), 1024).unwrap(), b"{}");
//! // A folder is not an input file.
//! assert!(matches!(read_bounded(&dir, 1024), Err(InputError::NotAFile { .. })));
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::io::Read;
use std::path::{Path, PathBuf};

/// Default bound on the bytes of one input file and on what one archive member or compressed
/// stream decompresses to \[bytes\]: 512 MiB (a 4-hour 60 fps SMPL-X clip is about 400 MB as
/// float64 `.npz`). Raised with `SIGNBOT_MAX_INPUT_MB`.
pub const DEFAULT_MAX_INPUT_BYTES: u64 = 512 << 20;

/// The environment variable that raises (or lowers) the byte limits, in MiB.
pub const MAX_INPUT_ENV: &str = "SIGNBOT_MAX_INPUT_MB";

/// Bound on a text input (a sentence list, a lexicon, a manifest, a prompt file) \[bytes\]: 64 MiB.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// Bound on the objects a pickle may create (each costs tens of bytes of memory whatever its
/// size in the file, so a decompressed-size cap alone does not bound the object graph).
pub const MAX_PICKLE_OBJECTS: usize = 4_000_000;

/// Bound on nesting (XML elements, pickle and JSON containers, a URDF's kinematic tree depth):
/// a humanoid's deepest chain is about 20 links; recursion over 15,000 levels overflows the stack.
pub const MAX_NESTING_DEPTH: usize = 512;

/// Bound on a motion clip's frames after any resampling: 2 million (9 hours at 60 fps).
pub const MAX_FRAMES: usize = 2_000_000;

/// Accepted frame rates of a motion clip \[Hz\]: motion capture, pose estimators and SMPL-X
/// datasets record between a few and a few hundred frames per second.
pub const FPS_RANGE: (f64, f64) = (0.1, 10_000.0);

/// Accepted simulation and control rates \[Hz\]: a physics step between 1 s and 10 µs.
pub const RATE_RANGE: (f64, f64) = (1.0, 100_000.0);

/// Bound on a simulated or synthesized duration \[s\]: 24 hours.
pub const MAX_DURATION_SECONDS: f64 = 86_400.0;

/// Bound on a reply from a remote language model \[bytes\]: 1 MiB (a long chat reply is a few KB).
pub const MAX_REPLY_BYTES: u64 = 1 << 20;

/// The byte limit for input files and decompressed streams: `SIGNBOT_MAX_INPUT_MB` MiB when it is
/// set to a positive integer, else [`DEFAULT_MAX_INPUT_BYTES`].
pub fn max_input_bytes() -> u64 {
    std::env::var(MAX_INPUT_ENV)
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .filter(|&mb| mb > 0)
        .map_or(DEFAULT_MAX_INPUT_BYTES, |mb| mb.saturating_mul(1 << 20))
}

/// Why an input was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// The path is not a regular file (a folder, a device, a FIFO, a socket).
    #[error("{}: {what}, not a regular file", path.display())]
    NotAFile {
        /// The path given.
        path: PathBuf,
        /// What it is (`a folder`, `a character device`…).
        what: &'static str,
    },
    /// The input is larger than its limit.
    #[error("{}: {what} is over the limit of {limit} bytes{hint}", path.display(), hint = raise_hint(*raisable))]
    TooLarge {
        /// The path given.
        path: PathBuf,
        /// What is too large (`the file (123 bytes)`, `member clip.npy`…).
        what: String,
        /// The limit \[bytes\].
        limit: u64,
        /// Whether `SIGNBOT_MAX_INPUT_MB` raises it.
        raisable: bool,
    },
    /// Reading failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path given.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

fn raise_hint(raisable: bool) -> String {
    if raisable {
        format!(" (set {MAX_INPUT_ENV} to a larger size in MiB to accept it)")
    } else {
        String::new()
    }
}

/// What a path's file type is, in words, when it is not a regular file.
pub fn non_regular_kind(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// Reads a regular file of at most `limit` bytes (symlinks are followed to their target, which
/// must be a regular file). Devices, FIFOs and folders are refused before anything is read; a
/// file over the limit is refused by its size, and one that grows past it while being read stops
/// at `limit + 1` bytes.
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>, InputError> {
    let io = |source| InputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if let Some(what) = non_regular_kind(&meta) {
        return Err(InputError::NotAFile {
            path: path.to_path_buf(),
            what,
        });
    }
    // Only the general input limit is raised by SIGNBOT_MAX_INPUT_MB (not MAX_TEXT_BYTES).
    let raisable = limit == max_input_bytes();
    let too_large = |size: String| InputError::TooLarge {
        path: path.to_path_buf(),
        what: format!("the file ({size} bytes)"),
        limit,
        raisable,
    };
    if meta.len() > limit {
        return Err(too_large(meta.len().to_string()));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    // The metadata of the opened file: the path may have been swapped since.
    let opened = file.metadata().map_err(io)?;
    if let Some(what) = non_regular_kind(&opened) {
        return Err(InputError::NotAFile {
            path: path.to_path_buf(),
            what,
        });
    }
    let mut bytes = Vec::with_capacity(opened.len().min(limit) as usize);
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(format!("more than {limit}")));
    }
    Ok(bytes)
}

/// [`read_bounded`] for UTF-8 text.
pub fn read_to_string_bounded(path: &Path, limit: u64) -> Result<String, InputError> {
    let bytes = read_bounded(path, limit)?;
    String::from_utf8(bytes).map_err(|e| InputError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        ),
    })
}

/// Checks a frame rate against [`FPS_RANGE`]; the error says what was given and what is
/// accepted. `what` names the rate (`"the clip's fps"`, `"--soke-fps"`).
pub fn check_fps(what: &str, fps: f64) -> Result<(), String> {
    check_range(what, fps, FPS_RANGE, "Hz")
}

/// Checks a simulation or control rate against [`RATE_RANGE`].
pub fn check_rate(what: &str, hz: f64) -> Result<(), String> {
    check_range(what, hz, RATE_RANGE, "Hz")
}

fn check_range(what: &str, v: f64, (lo, hi): (f64, f64), unit: &str) -> Result<(), String> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(format!(
            "{what} is {} {unit}: accepted are {lo} to {hi} {unit}",
            readable(v)
        ))
    }
}

/// A number as a person writes it: `1e300`, not three hundred digits.
pub fn readable(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The frame count of `seconds` at `fps`, refused past [`MAX_FRAMES`] (before anything is
/// allocated for them).
pub fn frames_for(what: &str, seconds: f64, fps: f64) -> Result<usize, String> {
    let frames = (seconds * fps).ceil();
    if !frames.is_finite() || frames < 0.0 {
        return Err(format!(
            "{what}: {seconds} s at {fps} Hz is not a frame count"
        ));
    }
    if frames > MAX_FRAMES as f64 {
        return Err(format!(
            "{what}: {seconds} s at {fps} Hz is {frames} frames, over the limit of {MAX_FRAMES}"
        ));
    }
    Ok(frames as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("signbot-limits-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn dev_zero_is_refused_before_reading() {
        let err = read_bounded(Path::new("/dev/zero"), 1 << 30).unwrap_err();
        assert!(
            matches!(
                err,
                InputError::NotAFile {
                    what: "a character device",
                    ..
                }
            ),
            "{err}"
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = temp_dir("fifo");
        let fifo = dir.join("pipe");
        let status = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(status.success());
        let err = read_bounded(&fifo, 1024).unwrap_err();
        assert!(err.to_string().contains("FIFO"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_over_the_limit_names_the_limit_and_how_to_raise_it() {
        let dir = temp_dir("large");
        let path = dir.join("big.bin");
        std::fs::write(&path, vec![0u8; 2048]).unwrap();
        // A fixed limit says what it is and does not promise a variable that does not raise it.
        let err = read_bounded(&path, 1024).unwrap_err().to_string();
        assert!(
            err.contains("1024") && !err.contains(MAX_INPUT_ENV),
            "{err}"
        );
        // The input limit says how to raise it (the only test here that sets the variable).
        std::fs::write(&path, vec![0u8; (1 << 20) + 1]).unwrap();
        std::env::set_var(MAX_INPUT_ENV, "1");
        let err = read_bounded(&path, max_input_bytes())
            .unwrap_err()
            .to_string();
        std::env::remove_var(MAX_INPUT_ENV);
        assert!(err.contains(MAX_INPUT_ENV), "{err}");
        assert_eq!(read_bounded(&path, 1 << 21).unwrap().len(), (1 << 20) + 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn absurd_rates_and_frame_counts_are_refused() {
        assert!(check_fps("fps", 1e-6).is_err());
        assert!(check_fps("fps", 1e300).unwrap_err().contains("1e300"));
        assert!(check_fps("fps", f64::NAN).is_err());
        assert!(check_fps("fps", 30.0).is_ok());
        assert!(check_rate("physics", 1e12).is_err());
        assert!(check_rate("physics", 500.0).is_ok());
        assert!(frames_for("clip", 10.0, 1e9).is_err());
        assert_eq!(frames_for("clip", 2.0, 30.0).unwrap(), 60);
    }
}
