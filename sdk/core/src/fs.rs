//! File output shared by every part of signbot that writes results: nothing half-written is ever
//! left where a reader looks, and nothing but a regular file (or a new path) is ever written.
//!
//! # The output policy
//!
//! - An output is a **regular file or a path that does not exist yet**, in a folder that exists.
//!   A character or block device (`/dev/null`), a FIFO, a socket or a folder named as an output
//!   is refused before anything is written: renaming over it would silently turn it into a
//!   regular file (as root, `/dev/null` itself).
//! - A path ending in `/` names a folder and is refused as a file output.
//! - **Symbolic links are followed**: a link to an existing regular file has that *target file*
//!   replaced atomically (the link stays a link and keeps pointing at it); a dangling link is
//!   refused, since whatever it would point at is not known to be a place for a file.
//! - An output is never one of the command's inputs: [`check_output_file`] and
//!   [`check_output_dir`] compare it with the inputs by device and inode (hard links and
//!   symlinks included) before the work starts, so a mistyped `--out` cannot destroy an input.
//!
//! # Example
//! ```
//! use signbot_core::fs::{check_output_file, OutputError};
//!
//! let dir = std::env::temp_dir().join(format!("signbot-fs-mod-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let input = dir.join("clip.json");
//! std::fs::write(&input, b"{}").unwrap();
//! // A new file beside the input is fine; the input itself is not an output.
//! check_output_file(&dir.join("reference.json"), &[&input]).unwrap();
//! let err = check_output_file(&input, &[&input]).unwrap_err();
//! assert!(matches!(err, OutputError::IsAnInput { .. }), "{err}");
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::limits::non_regular_kind;

/// Why an output path was refused (see the [module docs](self) for the policy).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The path names a folder (it ends in `/`, or is `.` or `..`) where a file is written.
    #[error("{} names a folder (it ends in '/' or is '.' or '..'), but a file is written here; give a file path", path.display())]
    NamesAFolder {
        /// The path given.
        path: PathBuf,
    },
    /// The output file exists and is not a regular file.
    #[error("{} is {what}, not a regular file; signbot writes regular files only, so give a file path", path.display())]
    NotAFile {
        /// The path given.
        path: PathBuf,
        /// What it is (`a character device`, `a FIFO (named pipe)`, `a folder`…).
        what: &'static str,
    },
    /// The output folder exists and is not a folder.
    #[error("{} is {what}, not a folder; give a folder to write into", path.display())]
    NotAFolder {
        /// The path given.
        path: PathBuf,
        /// What it is (`a regular file`, `a character device`…).
        what: &'static str,
    },
    /// The output is a symbolic link to nothing.
    #[error("{} is a symbolic link to {}, which does not exist; signbot replaces the file a link points to, so create that file or give another path", path.display(), target.display())]
    DanglingSymlink {
        /// The path given.
        path: PathBuf,
        /// Where the link points.
        target: PathBuf,
    },
    /// The folder the output file goes in does not exist.
    #[error("cannot write {}: the folder {} does not exist; create it first", path.display(), folder.display())]
    NoFolder {
        /// The path given.
        path: PathBuf,
        /// The missing folder.
        folder: PathBuf,
    },
    /// A component of the output's folder is not a folder.
    #[error("cannot write {}: {} is {what}, not a folder", path.display(), folder.display())]
    FolderIsNotAFolder {
        /// The path given.
        path: PathBuf,
        /// The component that is no folder.
        folder: PathBuf,
        /// What it is.
        what: &'static str,
    },
    /// The output is one of the command's inputs.
    #[error("{} is the input {}; writing it would destroy the input, so give another output path", path.display(), input.display())]
    IsAnInput {
        /// The output path given.
        path: PathBuf,
        /// The input it is.
        input: PathBuf,
    },
    /// Two outputs of one command are the same file.
    #[error("{} and {} are the same file; give each output its own path", first.display(), second.display())]
    SameOutput {
        /// One output.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// Looking at the path failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path given.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl OutputError {
    /// The [`std::io::ErrorKind`] the error travels as inside a [`std::io::Error`].
    fn io_kind(&self) -> std::io::ErrorKind {
        use std::io::ErrorKind;
        match self {
            Self::NoFolder { .. } => ErrorKind::NotFound,
            Self::Io { source, .. } => source.kind(),
            Self::NotAFile {
                what: "a folder", ..
            } => ErrorKind::IsADirectory,
            Self::FolderIsNotAFolder { .. } | Self::NotAFolder { .. } => ErrorKind::NotADirectory,
            _ => ErrorKind::InvalidInput,
        }
    }
}

impl From<OutputError> for std::io::Error {
    fn from(e: OutputError) -> Self {
        std::io::Error::new(e.io_kind(), e)
    }
}

/// The [`OutputError`] inside an I/O error returned by [`write_atomically`], if that is why it
/// failed (its message already names the path).
pub fn output_error(e: &std::io::Error) -> Option<&OutputError> {
    e.get_ref().and_then(|inner| inner.downcast_ref())
}

/// Whether the last component of `path` is written as a folder: a trailing `/`, `.` or `..`
/// (`Path::file_name` drops a trailing `/` and `.`, so `out/` would otherwise mean `out`).
fn names_a_folder(path: &Path) -> bool {
    let raw = path.as_os_str().as_encoded_bytes();
    raw.is_empty()
        || raw.ends_with(b"/")
        || raw == b"."
        || raw.ends_with(b"/.")
        || path.file_name().is_none()
}

/// The folder a file path lives in (`.` for a bare name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `what` for a path that is not a folder.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    non_regular_kind(meta).unwrap_or("a regular file")
}

/// Checks that `folder`, the folder of the output `path`, exists and is a folder.
fn check_folder(path: &Path, folder: &Path) -> Result<(), OutputError> {
    match std::fs::metadata(folder) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(m) => Err(OutputError::FolderIsNotAFolder {
            path: path.to_path_buf(),
            folder: folder.to_path_buf(),
            what: kind_of(&m),
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(OutputError::NoFolder {
            path: path.to_path_buf(),
            folder: folder.to_path_buf(),
        }),
        Err(e) => {
            // `a.txt/b/c.json`: name the component that is a file, not just "Not a directory".
            for ancestor in folder.ancestors().skip(1) {
                if let Ok(m) = std::fs::metadata(ancestor) {
                    if !m.is_dir() {
                        return Err(OutputError::FolderIsNotAFolder {
                            path: path.to_path_buf(),
                            folder: ancestor.to_path_buf(),
                            what: kind_of(&m),
                        });
                    }
                    break;
                }
            }
            Err(OutputError::Io {
                path: folder.to_path_buf(),
                source: e,
            })
        }
    }
}

/// The file an output path writes (the target of a symlink), after the checks of the policy;
/// `None` as the metadata when the file does not exist yet.
fn resolve_output_file(path: &Path) -> Result<(PathBuf, Option<std::fs::Metadata>), OutputError> {
    if names_a_folder(path) {
        return Err(OutputError::NamesAFolder {
            path: path.to_path_buf(),
        });
    }
    check_folder(path, &folder_of(path))?;
    let io = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let link = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok((path.to_path_buf(), None))
        }
        Err(e) => return Err(io(e)),
    };
    let (target, meta) = if link.file_type().is_symlink() {
        match std::fs::canonicalize(path) {
            Ok(real) => {
                let meta = std::fs::metadata(&real).map_err(io)?;
                (real, meta)
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(OutputError::DanglingSymlink {
                    path: path.to_path_buf(),
                    target: std::fs::read_link(path).unwrap_or_default(),
                })
            }
            Err(e) => return Err(io(e)),
        }
    } else {
        (path.to_path_buf(), link)
    };
    if let Some(what) = non_regular_kind(&meta) {
        return Err(OutputError::NotAFile {
            path: path.to_path_buf(),
            what,
        });
    }
    Ok((target, Some(meta)))
}

/// Whether two metadata describe the same file.
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        a.dev() == b.dev() && a.ino() == b.ino()
    }
    #[cfg(not(unix))]
    {
        // No inode numbers: the callers compare canonical paths as well.
        let _ = (a, b);
        false
    }
}

/// Whether the existing output `path` (with its metadata) is the input `input`.
fn is_input(path: &Path, meta: &std::fs::Metadata, input: &Path) -> bool {
    match std::fs::metadata(input) {
        Ok(m) if same_file(meta, &m) => true,
        // Off unix, and as a second opinion: the same canonical path.
        _ => matches!(
            (std::fs::canonicalize(path), std::fs::canonicalize(input)),
            (Ok(a), Ok(b)) if a == b
        ),
    }
}

/// Checks an output file against the [output policy](self) before any work is done: its folder
/// exists, the path is a regular file, a symlink to one, or new, and it is none of `inputs`
/// (compared by device and inode, so a hard link or a symlink to an input is caught too).
///
/// [`write_atomically`] checks the same again (but for the inputs) when it writes; this is the
/// early check a command makes so that a bad `--out` fails in a second, not after the work.
pub fn check_output_file(path: &Path, inputs: &[&Path]) -> Result<(), OutputError> {
    let (_, meta) = resolve_output_file(path)?;
    // A file that does not exist yet is no input (an input is read, so it exists).
    if let Some(meta) = meta {
        if let Some(input) = inputs.iter().find(|i| is_input(path, &meta, i)) {
            return Err(OutputError::IsAnInput {
                path: path.to_path_buf(),
                input: input.to_path_buf(),
            });
        }
    }
    Ok(())
}

/// Checks an output folder before any work is done: it is a folder (or a symlink to one), or it
/// does not exist and can be created (`create_dir_all`: its nearest existing ancestor is a
/// folder); and each of `files` inside it passes [`check_output_file`] against `inputs`.
pub fn check_output_dir(dir: &Path, files: &[&str], inputs: &[&Path]) -> Result<(), OutputError> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(m) => {
            return Err(OutputError::NotAFolder {
                path: dir.to_path_buf(),
                what: kind_of(&m),
            })
        }
        Err(e) => {
            if std::fs::symlink_metadata(dir).is_ok_and(|m| m.file_type().is_symlink()) {
                return Err(OutputError::DanglingSymlink {
                    path: dir.to_path_buf(),
                    target: std::fs::read_link(dir).unwrap_or_default(),
                });
            }
            if e.kind() != std::io::ErrorKind::NotFound
                && e.kind() != std::io::ErrorKind::NotADirectory
            {
                return Err(OutputError::Io {
                    path: dir.to_path_buf(),
                    source: e,
                });
            }
            // It will be created: what exists of its ancestors must be folders.
            let nearest = dir
                .ancestors()
                .skip(1)
                .filter(|a| !a.as_os_str().is_empty())
                .find_map(|a| std::fs::metadata(a).ok().map(|m| (a, m)));
            if let Some((ancestor, m)) = nearest {
                if !m.is_dir() {
                    return Err(OutputError::FolderIsNotAFolder {
                        path: dir.to_path_buf(),
                        folder: ancestor.to_path_buf(),
                        what: kind_of(&m),
                    });
                }
            }
            // Nothing inside a folder that does not exist yet.
            return Ok(());
        }
    }
    for name in files {
        check_output_file(&dir.join(name), inputs)?;
    }
    Ok(())
}

/// Checks that no two of `outputs` are the same file (`--json r.json --markdown r.json`): by
/// device and inode for existing files, else by their canonical folder and file name.
pub fn check_distinct_outputs(outputs: &[&Path]) -> Result<(), OutputError> {
    let identity = |p: &Path| -> Option<PathBuf> {
        let folder = std::fs::canonicalize(folder_of(p)).ok()?;
        let file = folder.join(p.file_name()?);
        Some(std::fs::canonicalize(&file).unwrap_or(file))
    };
    for (i, a) in outputs.iter().enumerate() {
        for b in &outputs[i + 1..] {
            let by_inode = matches!(
                (std::fs::metadata(a), std::fs::metadata(b)),
                (Ok(x), Ok(y)) if same_file(&x, &y)
            );
            let by_path = matches!((identity(a), identity(b)), (Some(x), Some(y)) if x == y);
            if by_inode || by_path || a == b {
                return Err(OutputError::SameOutput {
                    first: a.to_path_buf(),
                    second: b.to_path_buf(),
                });
            }
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` through a temporary file in the same folder, flushed to disk and
/// renamed over the target, so that readers see the old file or the new one, never a part; on
/// failure the temporary file is removed.
///
/// Only regular files are written (the [output policy](self)): a device, a FIFO, a socket, a
/// folder, a path ending in `/` or a dangling symlink is refused with an [`OutputError`] inside
/// the returned I/O error (see [`output_error`]) and left as it was. A symlink to a regular file
/// has its target replaced (the link is kept); a replaced file keeps its permissions.
///
/// # Example
/// ```
/// let dir = std::env::temp_dir().join(format!("signbot-fs-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// signbot_core::fs::write_atomically(&dir.join("report.json"), b"{}").unwrap();
/// assert_eq!(std::fs::read(dir.join("report.json")).unwrap(), b"{}");
/// // A folder is no output file.
/// assert!(signbot_core::fs::write_atomically(&dir, b"{}").is_err());
/// # std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let (target, existing) = resolve_output_file(path)?;
    let name = target
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file path"))?;
    let dir = folder_of(&target);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}-{n}", std::process::id()));
    let tmp = dir.join(tmp_name);

    /// Removes the temporary file unless it was renamed.
    struct Cleanup<'a>(&'a Path, bool);
    impl Drop for Cleanup<'_> {
        fn drop(&mut self) {
            if !self.1 {
                let _ = std::fs::remove_file(self.0);
            }
        }
    }

    let mut f = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
    let mut guard = Cleanup(&tmp, false);
    // A replaced file keeps its mode (a private 0600 report must not become world-readable).
    if let Some(meta) = &existing {
        f.set_permissions(meta.permissions())?;
    }
    f.write_all(bytes).and_then(|()| f.sync_all())?;
    drop(f);
    std::fs::rename(&tmp, &target)?;
    guard.1 = true;
    // Make the rename itself durable (best effort: not every platform can open a folder).
    if let Ok(d) = File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("signbot-fs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn names(dir: &Path) -> Vec<std::ffi::OsString> {
        let mut names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary_file() {
        let dir = temp_dir("replace");
        let path = dir.join("a.bin");
        write_atomically(&path, b"one").unwrap();
        write_atomically(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert_eq!(names(&dir), vec![std::ffi::OsString::from("a.bin")]);
        // A folder that does not exist: an error naming it, nothing created.
        let missing = dir.join("no/such/dir/a.bin");
        let err = write_atomically(&missing, b"x").unwrap_err();
        assert!(
            matches!(output_error(&err), Some(OutputError::NoFolder { .. })),
            "{err}"
        );
        assert!(err.to_string().contains("does not exist"), "{err}");
        assert!(!dir.join("no").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn dev_null_as_output_is_refused_and_stays_a_character_device() {
        use std::os::unix::fs::FileTypeExt;
        let dev_null = Path::new("/dev/null");
        let err = write_atomically(dev_null, b"x").unwrap_err();
        assert!(
            matches!(
                output_error(&err),
                Some(OutputError::NotAFile {
                    what: "a character device",
                    ..
                })
            ),
            "{err}"
        );
        assert!(err.to_string().contains("/dev/null is a character device"));
        assert!(check_output_file(dev_null, &[]).is_err());
        let meta = std::fs::symlink_metadata(dev_null).unwrap();
        assert!(meta.file_type().is_char_device(), "/dev/null was replaced");
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_as_output_is_refused_and_stays_a_fifo() {
        use std::os::unix::fs::FileTypeExt;
        let dir = temp_dir("fifo");
        let fifo = dir.join("pipe");
        assert!(std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        let err = write_atomically(&fifo, b"x").unwrap_err();
        assert!(err.to_string().contains("FIFO"), "{err}");
        let err = check_output_file(&fifo, &[]).unwrap_err();
        assert!(matches!(err, OutputError::NotAFile { .. }), "{err}");
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
        // The FIFO named as a file inside an output folder is refused too.
        let err = check_output_dir(&dir, &["pipe"], &[]).unwrap_err();
        assert!(err.to_string().contains("FIFO"), "{err}");
        assert_eq!(names(&dir), vec![std::ffi::OsString::from("pipe")]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_output_replaces_its_target_and_a_dangling_one_is_refused() {
        let dir = temp_dir("symlink");
        let real = dir.join("real.json");
        std::fs::write(&real, b"old").unwrap();
        let link = dir.join("link.json");
        std::os::unix::fs::symlink("real.json", &link).unwrap();
        write_atomically(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        // A link to nothing: refused, and nothing is created where it points.
        let dangling = dir.join("dangling.json");
        std::os::unix::fs::symlink("nowhere.json", &dangling).unwrap();
        let err = write_atomically(&dangling, b"x").unwrap_err();
        assert!(
            matches!(
                output_error(&err),
                Some(OutputError::DanglingSymlink { .. })
            ),
            "{err}"
        );
        assert!(!dir.join("nowhere.json").exists());
        // A link to an input is that input.
        let err = check_output_file(&link, &[&real]).unwrap_err();
        assert!(matches!(err, OutputError::IsAnInput { .. }), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = temp_dir("mode");
        let path = dir.join("private.json");
        std::fs::write(&path, b"old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_atomically(&path, b"new").unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_that_is_an_input_is_refused_hard_links_included() {
        let dir = temp_dir("input");
        let input = dir.join("clip.json");
        std::fs::write(&input, b"{}").unwrap();
        let err = check_output_file(&input, &[&input]).unwrap_err();
        assert!(matches!(err, OutputError::IsAnInput { .. }), "{err}");
        assert!(err.to_string().contains("destroy the input"), "{err}");
        // The same file by another spelling, and by a hard link.
        let other = dir.join(".").join("clip.json");
        assert!(check_output_file(&other, &[&input]).is_err());
        let hard = dir.join("hard.json");
        std::fs::hard_link(&input, &hard).unwrap();
        assert!(check_output_file(&hard, &[&input]).is_err());
        // A different file, or one that does not exist yet, is fine.
        check_output_file(&dir.join("new.json"), &[&input]).unwrap();
        assert_eq!(std::fs::read(&input).unwrap(), b"{}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_folder_as_output_file_says_it_is_a_folder() {
        let dir = temp_dir("folder");
        // `--out dir/` and `--out dir`: a folder, not "Not a directory".
        let slash = PathBuf::from(format!("{}/", dir.display()));
        let err = write_atomically(&slash, b"x").unwrap_err();
        assert!(
            matches!(output_error(&err), Some(OutputError::NamesAFolder { .. })),
            "{err}"
        );
        let err = write_atomically(&dir, b"x").unwrap_err();
        assert!(err.to_string().contains("is a folder"), "{err}");
        // `--out new/` (a folder that does not exist) is no file either.
        let err = check_output_file(&dir.join("new/"), &[]).unwrap_err();
        assert!(matches!(err, OutputError::NamesAFolder { .. }), "{err}");
        // A file where a folder is needed names the file.
        std::fs::write(dir.join("plain"), b"").unwrap();
        let err = check_output_file(&dir.join("plain/x.json"), &[]).unwrap_err();
        assert!(
            matches!(err, OutputError::FolderIsNotAFolder { .. }),
            "{err}"
        );
        let err = check_output_dir(&dir.join("plain/sub"), &[], &[]).unwrap_err();
        assert!(err.to_string().contains("is a regular file"), "{err}");
        let err = check_output_dir(&dir.join("plain"), &[], &[]).unwrap_err();
        assert!(matches!(err, OutputError::NotAFolder { .. }), "{err}");
        // A folder to be created, or an existing one, is a fine output folder.
        check_output_dir(&dir.join("a/b/c"), &["metrics.json"], &[]).unwrap();
        check_output_dir(&dir, &["metrics.json"], &[]).unwrap();
        assert_eq!(names(&dir), vec![std::ffi::OsString::from("plain")]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn two_outputs_naming_one_file_are_refused() {
        let dir = temp_dir("distinct");
        let a = dir.join("r.json");
        let b = dir.join(".").join("r.json");
        let err = check_distinct_outputs(&[&a, &b]).unwrap_err();
        assert!(matches!(err, OutputError::SameOutput { .. }), "{err}");
        check_distinct_outputs(&[&a, &dir.join("r.md")]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
