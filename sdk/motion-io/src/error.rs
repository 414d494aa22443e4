//! The one error type of every motion reader and writer.

use std::path::{Path, PathBuf};

/// Why a motion file could not be read or written. Every variant names the file, and where it
/// applies the array or key, the frame and the index within the frame, so that the message alone
/// says what to fix.
///
/// Readers never panic: any byte sequence gives either a value or one of these.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MotionError {
    /// The operating system refused to read or write the file.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a zip archive (an `.npz` is one), or its zip structure is broken.
    #[error("{}: not a zip/npz archive: {detail}", file.display())]
    NotZip {
        /// The file.
        file: PathBuf,
        /// What is wrong with it.
        detail: String,
    },
    /// A required array or key is absent.
    #[error("{}: missing key `{key}`", file.display())]
    MissingKey {
        /// The file.
        file: PathBuf,
        /// The key (an npz member, a pickle dict key or a JSON field).
        key: String,
    },
    /// An array or value has the wrong type.
    #[error("{}: `{key}` has dtype {found}, expected {expected}", file.display())]
    Dtype {
        /// The file.
        file: PathBuf,
        /// The array or key.
        key: String,
        /// The accepted types.
        expected: String,
        /// The type found (a numpy dtype such as `<i4`, or a Python type).
        found: String,
    },
    /// An array has the wrong shape.
    #[error("{}: `{key}` has shape {}, expected {expected}", file.display(), tuple(found))]
    Shape {
        /// The file.
        file: PathBuf,
        /// The array or key.
        key: String,
        /// The accepted shape, e.g. `(T, 165) or (T, 156)` or `(4, 3)`.
        expected: String,
        /// The shape found.
        found: Vec<usize>,
    },
    /// A NaN or infinite value (JSON: a `null` where a number belongs).
    #[error("{}: `{key}` is not finite at frame {frame}, index {index} ({value})", file.display())]
    NonFinite {
        /// The file.
        file: PathBuf,
        /// The array or key.
        key: String,
        /// The frame (0 for arrays that are not per frame).
        frame: usize,
        /// The index within the frame, in the file's own layout.
        index: usize,
        /// The value (NaN for a JSON `null`).
        value: f64,
    },
    /// A frame rate outside [`signbot_core::limits::FPS_RANGE`] (not finite, not positive, or
    /// absurdly low or high).
    #[error(
        "{}: fps is {}; accepted are {} to {} frames per second",
        file.display(),
        number(*fps),
        signbot_core::limits::FPS_RANGE.0,
        signbot_core::limits::FPS_RANGE.1
    )]
    BadFps {
        /// The file.
        file: PathBuf,
        /// The value.
        fps: f64,
    },
    /// The motion has no frames at all.
    #[error("{}: no frames", file.display())]
    NoFrames {
        /// The file (or folder, for per-frame datasets).
        file: PathBuf,
    },
    /// The file ends before what it declares.
    #[error(
        "{}: truncated: {what} at byte {offset} needs {expected} bytes, {found} left",
        file.display()
    )]
    Truncated {
        /// The file.
        file: PathBuf,
        /// What was being read.
        what: String,
        /// Where it starts (bytes from the start of the file, or of the decompressed stream).
        offset: u64,
        /// Bytes needed.
        expected: u64,
        /// Bytes there.
        found: u64,
    },
    /// A format version this reader does not know.
    #[error("{}: unsupported {format} version {version}", file.display())]
    UnsupportedVersion {
        /// The file.
        file: PathBuf,
        /// The format (`npy`, `pose`, `signbot.smplx_clip`, …).
        format: String,
        /// The version found.
        version: String,
    },
    /// A valid file that uses a feature these readers do not implement (a compression method,
    /// a pickle opcode, an object array …).
    #[error("{}: unsupported {what}: {detail}", file.display())]
    Unsupported {
        /// The file.
        file: PathBuf,
        /// The feature.
        what: String,
        /// Details.
        detail: String,
    },
    /// The input was refused by the SDK's input policy ([`signbot_core::limits`]) before it
    /// was read: not a regular file (a device such as `/dev/zero`, a FIFO, a folder), or larger
    /// than [`signbot_core::limits::max_input_bytes`].
    #[error("{source}")]
    Input {
        /// The file.
        file: PathBuf,
        /// The refusal, which names the file and the limit.
        #[source]
        source: signbot_core::limits::InputError,
    },
    /// The content would take more than a limit of [`signbot_core::limits`] allows: an archive
    /// member or a stream that decompresses past [`signbot_core::limits::max_input_bytes`], a
    /// pickle creating more than [`signbot_core::limits::MAX_PICKLE_OBJECTS`] objects, nesting
    /// deeper than [`signbot_core::limits::MAX_NESTING_DEPTH`], more frames than
    /// [`signbot_core::limits::MAX_FRAMES`].
    #[error("{}: {what} {detail}", file.display())]
    OverLimit {
        /// The file.
        file: PathBuf,
        /// What is too large (`zip member `poses.npy``, `pickle`, …).
        what: String,
        /// By how much, and which limit (and how to raise it when it can be raised).
        detail: String,
    },
    /// The file is empty.
    #[error("{}: empty file (0 bytes)", file.display())]
    Empty {
        /// The file.
        file: PathBuf,
    },
    /// The content is none of the formats signbot reads.
    #[error("{}: not a motion file (unrecognised format: {detail})", file.display())]
    UnknownFormat {
        /// The file.
        file: PathBuf,
        /// What it starts with, and what was expected.
        detail: String,
    },
    /// A structure that is broken: a bad magic number, a checksum mismatch, a JSON syntax error,
    /// an impossible pickle, trailing bytes …
    #[error("{}: malformed {what}: {detail}", file.display())]
    Malformed {
        /// The file.
        file: PathBuf,
        /// The part that is broken.
        what: String,
        /// What is wrong.
        detail: String,
    },
}

/// A number as a person reads it: `24`, `0.5`, and `1e-9` or `1e300` rather than hundreds of
/// digits.
pub(crate) fn number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// A shape as Python writes it: `(2, 160)`, `(16,)`, `()`.
pub(crate) fn tuple(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
            format!("({})", dims.join(", "))
        }
    }
}

impl MotionError {
    /// The file the error is about.
    pub fn file(&self) -> &Path {
        match self {
            Self::Io { file, .. }
            | Self::NotZip { file, .. }
            | Self::MissingKey { file, .. }
            | Self::Dtype { file, .. }
            | Self::Shape { file, .. }
            | Self::NonFinite { file, .. }
            | Self::BadFps { file, .. }
            | Self::NoFrames { file }
            | Self::Truncated { file, .. }
            | Self::UnsupportedVersion { file, .. }
            | Self::Unsupported { file, .. }
            | Self::Malformed { file, .. }
            | Self::Input { file, .. }
            | Self::OverLimit { file, .. }
            | Self::Empty { file }
            | Self::UnknownFormat { file, .. } => file,
        }
    }

    pub(crate) fn io(file: &Path, source: std::io::Error) -> Self {
        Self::Io {
            file: file.to_path_buf(),
            source,
        }
    }

    pub(crate) fn input(file: &Path, source: signbot_core::limits::InputError) -> Self {
        Self::Input {
            file: file.to_path_buf(),
            source,
        }
    }

    pub(crate) fn over_limit(
        file: &Path,
        what: impl Into<String>,
        detail: impl Into<String>,
    ) -> Self {
        Self::OverLimit {
            file: file.to_path_buf(),
            what: what.into(),
            detail: detail.into(),
        }
    }

    pub(crate) fn malformed(
        file: &Path,
        what: impl Into<String>,
        detail: impl Into<String>,
    ) -> Self {
        Self::Malformed {
            file: file.to_path_buf(),
            what: what.into(),
            detail: detail.into(),
        }
    }

    pub(crate) fn unsupported(
        file: &Path,
        what: impl Into<String>,
        detail: impl Into<String>,
    ) -> Self {
        Self::Unsupported {
            file: file.to_path_buf(),
            what: what.into(),
            detail: detail.into(),
        }
    }

    pub(crate) fn missing(file: &Path, key: impl Into<String>) -> Self {
        Self::MissingKey {
            file: file.to_path_buf(),
            key: key.into(),
        }
    }

    pub(crate) fn shape(
        file: &Path,
        key: impl Into<String>,
        expected: impl Into<String>,
        found: &[usize],
    ) -> Self {
        Self::Shape {
            file: file.to_path_buf(),
            key: key.into(),
            expected: expected.into(),
            found: found.to_vec(),
        }
    }

    pub(crate) fn dtype(
        file: &Path,
        key: impl Into<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        Self::Dtype {
            file: file.to_path_buf(),
            key: key.into(),
            expected: expected.into(),
            found: found.into(),
        }
    }
}
