//! Telling motion files apart by their content: [`detect`], and [`read_clip`], which reads a
//! human clip of whichever format it is.

use std::path::Path;

use serde_json::Value;

use super::native::{
    self, clip_from_bytes, NativeFormat, BINARY_MAGIC, CLIP_FORMAT, REFERENCE_FORMAT,
};
use super::{json, pose, read_bytes, MotionError};
use signbot_core::motion::{HumanMotion, SmplxClip};

/// What a motion file holds, as [`detect`] tells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MotionFileKind {
    /// A signbot SMPL-X clip ([`super::read_clip`]): format tag [`super::CLIP_FORMAT`].
    Clip(NativeFormat),
    /// A signbot robot reference ([`super::read_reference`]): format tag
    /// [`super::REFERENCE_FORMAT`].
    Reference(NativeFormat),
    /// A zip archive, as an AMASS-style `.npz` is ([`super::read_amass_npz`]).
    Npz,
    /// A pickle, plain or compressed by joblib (zlib, gzip), as a SignAvatars `.pkl`
    /// ([`super::read_signavatars_pkl`]) or a SOKE frame ([`super::read_soke_dir`]) is.
    Pickle,
    /// A pose-format `.pose` keypoint file ([`super::PoseKeypoints::read`]).
    Pose,
}

impl MotionFileKind {
    /// Whether [`super::read_clip`] reads it as a human clip: a signbot clip, an `.npz` or a
    /// SignAvatars pickle.
    pub fn is_clip(self) -> bool {
        matches!(self, Self::Clip(_) | Self::Npz | Self::Pickle)
    }

    /// Whether it is a robot reference ([`super::read_reference`]).
    pub fn is_reference(self) -> bool {
        matches!(self, Self::Reference(_))
    }
}

/// What the motion file at `path` holds (see [`detect_from_bytes`]).
///
/// ```no_run
/// use signbot_motion_io::{detect, read_clip, read_reference};
///
/// let path = "motion.sbm";
/// if detect(path)?.is_reference() {
///     let reference = read_reference(path)?;
/// } else {
///     let clip = read_clip(path)?;
/// }
/// # Ok::<(), signbot_motion_io::MotionError>(())
/// ```
pub fn detect(path: impl AsRef<Path>) -> Result<MotionFileKind, MotionError> {
    let path = path.as_ref();
    detect_from_bytes(&read_bytes(path)?, path)
}

/// What a motion file held in memory holds (`file` names it in errors), from its content alone:
///
/// * signbot's files by their `format` tag — the header's in the binary layout (after its
///   magic number and layout version), the top-level member in JSON — so a clip whose text
///   mentions a reference is still a clip;
/// * the datasets by their containers: a zip archive (`.npz`), a pickle (its protocol-2+ opcode,
///   joblib's zlib or gzip stream, or for protocols 0 and 1 an opening opcode and the final
///   `STOP`), a pose-format file (a leading version 0.1 or 0.2).
///
/// The file is not read further than that, so a kind does not promise that its reader accepts
/// the file.
///
/// # Errors
/// A signbot file whose tag is missing or unknown, whose binary header is broken or whose JSON
/// does not parse up to the tag; [`MotionError::Empty`] for an empty file and
/// [`MotionError::UnknownFormat`] (naming its first bytes) for content of none of these kinds.
pub fn detect_from_bytes(bytes: &[u8], file: &Path) -> Result<MotionFileKind, MotionError> {
    if let Some(kind) = dataset_container(bytes) {
        return Ok(kind);
    }
    if is_native(bytes) {
        return native_kind(bytes, file);
    }
    if is_pose(bytes) {
        return Ok(MotionFileKind::Pose);
    }
    Err(unknown_format(bytes, file))
}

/// Whether the bytes start like one of signbot's own files: the binary magic, or (after a
/// byte-order mark and white space) a JSON object.
fn is_native(bytes: &[u8]) -> bool {
    let text = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes);
    let first = text
        .iter()
        .find(|b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r'));
    bytes.starts_with(&BINARY_MAGIC[..4]) || first == Some(&b'{')
}

/// Whether the bytes start with a pose-format version this crate reads.
fn is_pose(bytes: &[u8]) -> bool {
    match *bytes {
        [a, b, c, d, ..] => pose::known_version(f32::from_le_bytes([a, b, c, d])).is_some(),
        _ => false,
    }
}

/// The error for content of no known kind: an empty file, or what it starts with.
fn unknown_format(bytes: &[u8], file: &Path) -> MotionError {
    if bytes.is_empty() {
        return MotionError::Empty {
            file: file.to_path_buf(),
        };
    }
    let head = &bytes[..bytes.len().min(8)];
    let more = if bytes.len() > head.len() { " …" } else { "" };
    let start = if head.iter().all(|b| b.is_ascii_graphic() || *b == b' ') {
        format!("starts with `{}`{more}", String::from_utf8_lossy(head))
    } else {
        let hex: Vec<String> = head.iter().map(|b| format!("{b:02x}")).collect();
        format!("starts with bytes {}{more}", hex.join(" "))
    };
    MotionError::UnknownFormat {
        file: file.to_path_buf(),
        detail: format!(
            "{start}; expected an .npz (zip) archive, a .pkl pickle, a signbot clip or \
             reference (.json, or binary .sbm) or a pose-format .pose file"
        ),
    }
}

/// Reads a clip in any format signbot reads: its JSON or binary files ([`clip_from_bytes`]),
/// an AMASS-style `.npz` ([`super::amass_npz_from_bytes`]) or a SignAvatars `.pkl`
/// ([`super::signavatars_from_bytes`]), told apart by their first bytes. SOKE folders need a
/// frame rate: [`super::read_soke_dir`].
pub fn read_clip(path: impl AsRef<Path>) -> Result<SmplxClip, MotionError> {
    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    match dataset_container(&bytes) {
        Some(MotionFileKind::Npz) => super::amass_npz_from_bytes(&bytes, path),
        Some(MotionFileKind::Pickle) => super::signavatars_from_bytes(&bytes, path),
        _ if is_native(&bytes) => clip_from_bytes(&bytes, path),
        _ if is_pose(&bytes) => Err(MotionError::unsupported(
            path,
            "clip",
            "this is a pose-format keypoint file, not an SMPL-X clip (read it as motion: \
             read_motion or read_keypoint_clip)",
        )),
        _ => Err(unknown_format(&bytes, path)),
    }
}

/// Reads human motion of any kind signbot reads: a `.pose` keypoint file as keypoints
/// ([`super::read_keypoint_clip`]), every other clip as SMPL-X ([`read_clip`]). A robot
/// reference is refused with a message that says so.
pub fn read_motion(path: impl AsRef<Path>) -> Result<HumanMotion, MotionError> {
    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    if let [a, b, c, d, ..] = *bytes {
        if pose::known_version(f32::from_le_bytes([a, b, c, d])).is_some()
            && dataset_container(&bytes).is_none()
        {
            let keypoints = super::PoseKeypoints::from_bytes(&bytes, path)?;
            let (clip, _repairs) =
                keypoints.to_keypoint_clip(&super::KeypointOptions::default(), path)?;
            return Ok(HumanMotion::Keypoints(clip));
        }
    }
    match dataset_container(&bytes) {
        Some(MotionFileKind::Npz) => {
            super::amass_npz_from_bytes(&bytes, path).map(HumanMotion::Smplx)
        }
        Some(MotionFileKind::Pickle) => {
            super::signavatars_from_bytes(&bytes, path).map(HumanMotion::Smplx)
        }
        _ if !is_native(&bytes) => Err(unknown_format(&bytes, path)),
        _ => {
            if let Ok(MotionFileKind::Reference(_)) = detect_from_bytes(&bytes, path) {
                return Err(MotionError::unsupported(
                    path,
                    "motion",
                    "this is a robot reference (retargeted motion), not human motion",
                ));
            }
            clip_from_bytes(&bytes, path).map(HumanMotion::Smplx)
        }
    }
}

/// What a signbot file (`bytes`: the binary layout, or JSON) holds, by its `format` tag: the
/// binary header's, or the JSON object's (read without parsing the members after it).
fn native_kind(bytes: &[u8], file: &Path) -> Result<MotionFileKind, MotionError> {
    let (tag, encoding) = if bytes.starts_with(&BINARY_MAGIC[..4]) {
        let (mut header, _) = native::binary_header(bytes, file)?;
        (header.remove("format"), NativeFormat::Binary)
    } else {
        let tag = json::top_level_member(native::json_text(bytes, file)?, "format")
            .map_err(|e| native::json_error(e, bytes, file))?;
        (tag, NativeFormat::Json)
    };
    match tag.as_ref().and_then(Value::as_str) {
        Some(CLIP_FORMAT) => Ok(MotionFileKind::Clip(encoding)),
        Some(REFERENCE_FORMAT) => Ok(MotionFileKind::Reference(encoding)),
        Some(f) => Err(MotionError::malformed(
            file,
            "format tag",
            format!("`{f}`, expected `{CLIP_FORMAT}` or `{REFERENCE_FORMAT}`"),
        )),
        None => Err(MotionError::missing(file, "format")),
    }
}

/// The dataset container the first bytes are: a zip archive ([`MotionFileKind::Npz`]) or a
/// pickle ([`MotionFileKind::Pickle`]: protocol 2 and later start with opcode `PROTO` 0x80;
/// joblib's compressed pickles with a zlib or gzip header; protocols 0 and 1 with the opcode
/// that opens a dict, a list, a tuple or a global (`(`, `}`, `]`, `)`, `c`) and end with `STOP`).
fn dataset_container(bytes: &[u8]) -> Option<MotionFileKind> {
    match bytes {
        [b'P', b'K', 3, 4, ..] | [b'P', b'K', 5, 6, ..] => Some(MotionFileKind::Npz),
        [0x80, ..] | [0x1f, 0x8b, ..] | [0x78, ..] => Some(MotionFileKind::Pickle),
        [b'(' | b'}' | b']' | b')' | b'c', .., b'.'] => Some(MotionFileKind::Pickle),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{clip_to_binary, clip_to_json, reference_to_binary, reference_to_json};
    use signbot_core::motion::{RobotReference, SmplxClip, POSE_VALUES};

    fn clip() -> SmplxClip {
        SmplxClip {
            fps: 30.0,
            poses: vec![0.0; 2 * POSE_VALUES],
            trans: vec![0.0; 6],
            betas: vec![],
            flat_hand_mean: false,
            // A clip that names the reference format is still a clip.
            text: Some("not a signbot.robot_reference".into()),
        }
    }

    fn reference() -> RobotReference {
        RobotReference {
            embodiment: "h1".into(),
            fps: 50.0,
            dof_names: vec!["a".into()],
            q: vec![0.0; 2],
            qd: vec![0.0; 2],
            keypoint_names: vec![],
            keypoints: vec![],
            root_position: vec![0.0; 6],
            root_orientation_xyzw: [0.0, 0.0, 0.0, 1.0].repeat(2),
            root_linear_velocity: vec![0.0; 6],
            root_angular_velocity: vec![0.0; 6],
            text: None,
        }
    }

    fn kind(bytes: &[u8]) -> Result<MotionFileKind, MotionError> {
        detect_from_bytes(bytes, Path::new("m"))
    }

    fn fixture(name: &str) -> Vec<u8> {
        let path = format!(
            "{}/tests/fixtures/motion/{name}",
            env!("CARGO_MANIFEST_DIR")
        );
        std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    #[test]
    fn signbot_files_by_their_format_tag() {
        use MotionFileKind::{Clip, Reference};
        use NativeFormat::{Binary, Json};
        let json = clip_to_json(&clip()).unwrap();
        assert_eq!(kind(json.as_bytes()).unwrap(), Clip(Json));
        assert_eq!(
            kind(&clip_to_binary(&clip()).unwrap()).unwrap(),
            Clip(Binary)
        );
        let json = reference_to_json(&reference()).unwrap();
        assert_eq!(kind(json.as_bytes()).unwrap(), Reference(Json));
        assert_eq!(
            kind(&reference_to_binary(&reference()).unwrap()).unwrap(),
            Reference(Binary)
        );
        // The tag wherever it stands among the members, after a byte-order mark.
        let late = format!(
            "\u{feff} {{\"text\": \"{REF}\", \"format\": \"{CLIP}\"}}",
            REF = crate::REFERENCE_FORMAT,
            CLIP = crate::CLIP_FORMAT
        );
        assert_eq!(kind(late.as_bytes()).unwrap(), Clip(Json));
        assert!(kind(&fixture("reference_v1.sbm")).unwrap().is_reference());
        assert!(kind(&fixture("clip_v1.json")).unwrap().is_clip());
    }

    #[test]
    fn datasets_by_their_containers() {
        assert_eq!(
            kind(&fixture("amass_smplx.npz")).unwrap(),
            MotionFileKind::Npz
        );
        for pkl in [
            "signavatars.pkl",
            "signavatars_zlib.pkl",
            "signavatars_gzip.pkl",
        ] {
            assert_eq!(
                kind(&fixture(pkl)).unwrap(),
                MotionFileKind::Pickle,
                "{pkl}"
            );
        }
        for pose in ["tiny_v0_1.pose", "tiny_v0_2.pose"] {
            assert_eq!(
                kind(&fixture(pose)).unwrap(),
                MotionFileKind::Pose,
                "{pose}"
            );
        }
        let dir = format!("{}/tests/fixtures/motion", env!("CARGO_MANIFEST_DIR"));
        assert_eq!(
            detect(format!("{dir}/amass_split.npz")).unwrap(),
            MotionFileKind::Npz
        );
        assert!(matches!(
            detect(format!("{dir}/no_such_file.npz")),
            Err(MotionError::Io { .. })
        ));
    }

    #[test]
    fn garbage_and_unknown_tags_are_errors() {
        let e = kind(b"").unwrap_err();
        assert!(matches!(e, MotionError::Empty { .. }), "{e}");
        assert!(e.to_string().contains("empty file"), "{e}");
        for garbage in [&b"hello"[..], b"[1, 2]", &[0u8, 1, 2, 3, 4]] {
            let e = kind(garbage).unwrap_err();
            assert!(matches!(e, MotionError::UnknownFormat { .. }), "{e}");
            assert!(e.to_string().contains("not a motion file"), "{e}");
        }
        let e = kind(&[0x13, 0x37, 0xde, 0xad, 0xbe, 0xef, 1, 2, 3]).unwrap_err();
        assert!(
            e.to_string()
                .contains("starts with bytes 13 37 de ad be ef 01 02 …"),
            "{e}"
        );
        let e = kind(br#"{"format": "other", "version": 1}"#).unwrap_err();
        assert!(e.to_string().contains("`other`"), "{e}");
        let e = kind(br#"{"version": 1}"#).unwrap_err();
        assert!(matches!(e, MotionError::MissingKey { .. }), "{e}");
        let e = kind(br#"{"fps": NaN, "format": "signbot.smplx_clip"}"#).unwrap_err();
        assert!(e.to_string().contains("NaN"), "{e}");
        let mut truncated = clip_to_binary(&clip()).unwrap();
        truncated.truncate(20);
        assert!(matches!(
            kind(&truncated),
            Err(MotionError::Truncated { .. })
        ));
    }
}
