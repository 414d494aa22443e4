//! Reading and writing human motion and robot references.
//!
//! | source | reader | result |
//! |---|---|---|
//! | AMASS-style `.npz` (SMPL-X `poses` (T, 165), SMPL+H (T, 156), or the split keys) | [`read_amass_npz`] | [`SmplxClip`], `flat_hand_mean = true` |
//! | SignAvatars `.pkl` (joblib/pickle, `smplx` (T, 182)), 24 fps | [`read_signavatars_pkl`] | [`SmplxClip`], `flat_hand_mean = false` |
//! | SOKE per-frame pickle folder (fps from the caller) | [`read_soke_dir`], [`read_soke_frames`] | [`SmplxClip`], `flat_hand_mean = false` |
//! | pose-format `.pose` v0.1 / v0.2 | [`PoseKeypoints::read`], [`read_keypoint_clip`] | [`PoseKeypoints`], [`KeypointClip`] (MediaPipe holistic or OpenPose layout, in the signer frame) |
//! | SMPL-X model `SMPLX_*.npz` (joints, shape blend shapes, mean hands) | [`read_smplx_model`] | [`SmplxModel`] → a shaped `HumanSkeleton` with the mean hands |
//! | signbot JSON / binary | [`read_clip`], [`read_reference`] | [`SmplxClip`], [`RobotReference`] |
//!
//! [`read_motion`] reads any of them as a [`HumanMotion`] (SMPL-X or keypoints).
//! [`detect`] tells which of these a file is, from its content (signbot's files by their
//! `format` tag, the datasets by their containers).
//!
//! `flat_hand_mean` follows each dataset's convention: AMASS is consumed with human_body_prior,
//! which adds no mean hand (flat); SignAvatars and SOKE fit with the smplx default (hand poses
//! are offsets from the SMPL-X mean hand). Readers never guess it otherwise, and never guess a
//! frame rate: where a file does not hold one, it is an argument.
//!
//! Every reader checks what it returns — shapes, NaN/infinity (with frame and index), a frame
//! rate in [`signbot_core::limits::FPS_RANGE`], at least one frame — and reports problems as a
//! [`MotionError`] naming the file and the array or key. No input makes a reader panic.
//!
//! Every input goes through the SDK's input policy ([`signbot_core::limits`]): files are read
//! with [`signbot_core::limits::read_bounded`] (regular files only, so `/dev/zero` or a FIFO is
//! refused before a byte is read, and at most
//! [`max_input_bytes`](signbot_core::limits::max_input_bytes)); archive members and compressed
//! pickles stop inflating at that limit; pickles are bounded in objects
//! ([`MAX_PICKLE_OBJECTS`](signbot_core::limits::MAX_PICKLE_OBJECTS)), memory and nesting; an
//! empty file or one of no known format is named as such ([`MotionError::Empty`],
//! [`MotionError::UnknownFormat`]). Writers check the value first
//! and write atomically (a temporary file in the target's folder, then a rename), so a failed
//! or refused write leaves no half-written file behind.
//!
//! Every reader has an in-memory twin (`*_from_bytes`) taking the bytes and a path used only to
//! name the source in errors.
//!
//! [`SmplxClip`]: signbot_core::motion::SmplxClip
//! [`KeypointClip`]: signbot_core::motion::KeypointClip
//! [`HumanMotion`]: signbot_core::motion::HumanMotion
//! [`RobotReference`]: signbot_core::motion::RobotReference

#![warn(missing_docs)]

mod array;
mod bytes;
mod datasets;
mod detect;
mod error;
mod json;
mod keypoints;
mod native;
mod npy;
mod pickle;
mod pose;
mod smplx_model;
mod zip;

use std::path::Path;

use signbot_core::limits;

pub use datasets::{
    amass_npz_from_bytes, read_amass_npz, read_signavatars_pkl, read_soke_dir, read_soke_frames,
    signavatars_from_bytes, soke_from_frame_bytes, SIGNAVATARS_FPS,
};
pub use detect::{detect, detect_from_bytes, read_clip, read_motion, MotionFileKind};
pub use error::MotionError;
pub use keypoints::{read_keypoint_clip, KeypointOptions, KeypointRepairs};
pub use native::{
    clip_from_bytes, clip_to_binary, clip_to_json, read_reference, reference_from_bytes,
    reference_to_binary, reference_to_json, write_clip, write_reference, NativeFormat,
    BINARY_MAGIC, CLIP_FORMAT, NATIVE_VERSION, REFERENCE_FORMAT,
};
pub use pose::{PoseComponent, PoseHeader, PoseKeypoints};
pub use smplx_model::{read_smplx_model, smplx_model_from_bytes, SmplxModel, MAX_MODEL_FILE_BYTES};

/// Reads a whole file through the SDK's input policy ([`limits::read_bounded`] with
/// [`limits::max_input_bytes`]): regular files only (a device, a FIFO or a folder is refused
/// before a byte is read), at most the byte limit.
fn read_bytes(path: &Path) -> Result<Vec<u8>, MotionError> {
    limits::read_bounded(path, limits::max_input_bytes()).map_err(|e| match e {
        // A file that cannot be opened or read is an I/O error, as it always was.
        limits::InputError::Io { source, .. } => MotionError::io(path, source),
        e => MotionError::input(path, e),
    })
}

/// A frame rate in [`limits::FPS_RANGE`].
fn check_fps(file: &Path, fps: f64) -> Result<f64, MotionError> {
    if limits::check_fps("fps", fps).is_ok() {
        Ok(fps)
    } else {
        Err(MotionError::BadFps {
            file: file.to_path_buf(),
            fps,
        })
    }
}

/// All values finite; the error names the frame (`width` values per frame) and the index.
fn check_finite(file: &Path, key: &str, values: &[f64], width: usize) -> Result<(), MotionError> {
    match values.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(MotionError::NonFinite {
            file: file.to_path_buf(),
            key: key.into(),
            frame: i / width.max(1),
            index: i % width.max(1),
            value: values[i],
        }),
    }
}

/// Writes `bytes` to `path` atomically ([`signbot_core::fs::write_atomically`]).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), MotionError> {
    signbot_core::fs::write_atomically(path, bytes).map_err(|e| MotionError::io(path, e))
}
