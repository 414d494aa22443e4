//! Replays every input the fuzz targets ever found (`fuzz/regressions/<target>/`, see its
//! README) through the same readers the targets call: each must return (an error or a clip),
//! never panic, abort or run out of memory.

use std::path::{Path, PathBuf};

/// The files kept for one fuzz target.
fn kept(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

fn replay(target: &str, read: impl Fn(&[u8], &Path)) {
    for file in kept(target) {
        let bytes = std::fs::read(&file).unwrap();
        read(&bytes, &file);
    }
}

#[test]
fn kept_pickle_findings_are_refused_cleanly() {
    replay("pickle", |bytes, file| {
        let _ = signbot_motion_io::signavatars_from_bytes(bytes, file);
    });
}

#[test]
fn kept_npz_findings_are_refused_cleanly() {
    replay("npz", |bytes, file| {
        let _ = signbot_motion_io::amass_npz_from_bytes(bytes, file);
        let _ = signbot_motion_io::smplx_model_from_bytes(bytes, file);
    });
}

#[test]
fn kept_pose_findings_are_refused_cleanly() {
    replay("pose", |bytes, file| {
        let _ = signbot_motion_io::PoseKeypoints::from_bytes(bytes, file);
    });
}

#[test]
fn kept_native_findings_are_refused_cleanly() {
    replay("native", |bytes, file| {
        let _ = signbot_motion_io::detect_from_bytes(bytes, file);
        let _ = signbot_motion_io::clip_from_bytes(bytes, file);
        let _ = signbot_motion_io::reference_from_bytes(bytes, file);
    });
}
