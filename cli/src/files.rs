//! Writing output files, and checking output paths before a command does its work.
//!
//! Every command checks its outputs first ([`check_output_file`], [`check_output_dir`]): a
//! `--out` that is a device, a FIFO, a file where a folder is needed or one of the command's
//! inputs fails in a second with a clear error, not after minutes of simulation.

use std::path::Path;

use signbot::fs::OutputError;

/// Writes `text` atomically ([`signbot::fs::write_atomically`]), with the file in the error.
pub(crate) fn write_atomically(target: &Path, text: &str) -> Result<(), String> {
    signbot::fs::write_atomically(target, text.as_bytes()).map_err(|e| {
        match signbot::fs::output_error(&e) {
            // Its message names the path already.
            Some(refused) => refused.to_string(),
            None => format!("cannot write {}: {e}", target.display()),
        }
    })
}

/// The error of an output path refused, after the option that named it.
fn refused(flag: &str, e: &OutputError) -> String {
    format!("{flag}: {e}")
}

/// Checks the output file given with `flag` before the work starts: a regular file, a symlink
/// to one, or a new path in an existing folder, and none of `inputs`.
pub(crate) fn check_output_file(flag: &str, path: &Path, inputs: &[&Path]) -> Result<(), String> {
    signbot::fs::check_output_file(path, inputs).map_err(|e| refused(flag, &e))
}

/// Checks the output folder given with `flag` before the work starts: a folder or creatable, and
/// each of the `files` the command writes into it a regular file (or new) and none of `inputs`.
pub(crate) fn check_output_dir(
    flag: &str,
    dir: &Path,
    files: &[&str],
    inputs: &[&Path],
) -> Result<(), String> {
    signbot::fs::check_output_dir(dir, files, inputs).map_err(|e| refused(flag, &e))
}

/// The files `run` and `chat` write for an episode's pictures.
pub(crate) const PICTURES: [&str; 2] = [signbot_viz::EPISODE_GIF, signbot_viz::TRACKING_ERROR_PNG];
