//! signbot's own files for [`SmplxClip`] and [`RobotReference`]: JSON (readable, diffable) and a
//! compact binary layout. Both carry a `format` tag and a version; readers check every shape and
//! value, writers refuse invalid data and write atomically.
//!
//! # JSON, version 1
//!
//! One object; arrays are nested per frame (one frame per line as written):
//!
//! ```text
//! {
//!   "format": "signbot.smplx_clip",    "signbot.robot_reference"
//!   "version": 1,                      1
//!   "fps": 30.0,                       "fps": 50.0,
//!   "frames": T,                       "frames": T,
//!   "flat_hand_mean": false,           "embodiment": "h1",
//!   "text": "HELLO" | null,            "text": … | null,
//!   "betas": [B numbers],              "dof_names": [N strings], "keypoint_names": [K strings],
//!   "poses": [T × [165]],              "q": [T × [N]], "qd": [T × [N]], "keypoints": [T × [K × [3]]],
//!   "trans": [T × [3]]                 "root_position": [T × [3]], "root_orientation_xyzw": [T × [4]],
//! }                                    "root_linear_velocity": [T × [3]], "root_angular_velocity": [T × [3]]
//! ```
//!
//! Numbers are written in the shortest form that reads back to the same `f64`. JSON has no NaN
//! or infinity: a `null` where a number belongs is reported as not finite, with its frame and
//! index. Unknown fields are ignored.
//!
//! # Binary, version 1
//!
//! ```text
//! offset  size  content
//! 0       8     magic 89 53 42 4D 0D 0A 1A 0A ("\x89SBM\r\n\x1a\n")
//! 8       4     u32 layout version = 1
//! 12      4     u32 H = header length in bytes
//! 16      H     header: UTF-8 JSON object, padded with spaces so that 16 + H is a multiple of 8
//! 16+H    8·n   the arrays listed in the header's "arrays", in that order, as f64 little-endian
//! end−4   4     u32 CRC-32 (IEEE, as zlib.crc32) of every byte before it
//! ```
//!
//! The header holds `format`, `frames` and the non-numeric fields of the JSON form (clip:
//! `flat_hand_mean`, `text`; reference: `embodiment`, `dof_names`, `keypoint_names`, `text`)
//! and `"arrays": [{"name": …, "shape": [dims]}, …]` naming every array with its shape (C
//! order; `[]` is one value). The numbers, `fps` included (shape `[]`), are all in the arrays,
//! so they round-trip bit for bit. The file length must be exactly 16 + H + 8·Σ + 4. Arrays with
//! names a reader does not know are skipped.

use std::path::Path;

use serde_json::{json, Map, Value};

use super::bytes::{crc32, Cursor};
use super::{check_fps, read_bytes, write_atomic, MotionError};
use signbot_core::motion::{ClipError, RobotReference, SmplxClip, POSE_VALUES};

/// The `format` tag of clip files.
pub const CLIP_FORMAT: &str = "signbot.smplx_clip";
/// The `format` tag of robot-reference files.
pub const REFERENCE_FORMAT: &str = "signbot.robot_reference";
/// The version these readers and writers implement (JSON schema and binary layout).
pub const NATIVE_VERSION: u32 = 1;
/// The first 8 bytes of a binary file.
pub const BINARY_MAGIC: [u8; 8] = *b"\x89SBM\r\n\x1a\n";

/// Which of signbot's two encodings to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NativeFormat {
    /// Human-readable JSON.
    Json,
    /// The compact binary layout.
    Binary,
}

// ---------------------------------------------------------------------------------------------
// Clips

/// Encodes a clip as JSON (after checking it).
pub fn clip_to_json(clip: &SmplxClip) -> Result<String, MotionError> {
    check_clip(clip, Path::new("<clip>"))?;
    let t = clip.frames();
    let mut out = Obj::new();
    out.field("format", &json!(CLIP_FORMAT));
    out.field("version", &json!(NATIVE_VERSION));
    out.field("fps", &json!(clip.fps));
    out.field("frames", &json!(t));
    out.field("flat_hand_mean", &json!(clip.flat_hand_mean));
    out.field("text", &json!(clip.text));
    out.field("betas", &json!(clip.betas));
    out.rows("poses", &clip.poses, POSE_VALUES, 1);
    out.rows("trans", &clip.trans, 3, 1);
    Ok(out.finish())
}

/// Encodes a clip in the binary layout (after checking it).
pub fn clip_to_binary(clip: &SmplxClip) -> Result<Vec<u8>, MotionError> {
    check_clip(clip, Path::new("<clip>"))?;
    let t = clip.frames();
    let header = json!({
        "format": CLIP_FORMAT,
        "frames": t,
        "flat_hand_mean": clip.flat_hand_mean,
        "text": clip.text,
    });
    Ok(binary(
        header,
        &[
            ("fps", vec![], std::slice::from_ref(&clip.fps)),
            ("poses", vec![t, POSE_VALUES], &clip.poses),
            ("trans", vec![t, 3], &clip.trans),
            ("betas", vec![clip.betas.len()], &clip.betas),
        ],
    ))
}

/// Writes a clip atomically (a temporary file in the same folder, then a rename): nothing is
/// written if the clip is invalid, and no half-written file is left if writing fails.
pub fn write_clip(
    path: impl AsRef<Path>,
    clip: &SmplxClip,
    format: NativeFormat,
) -> Result<(), MotionError> {
    let path = path.as_ref();
    let bytes = match format {
        NativeFormat::Json => clip_to_json(clip).map(String::into_bytes),
        NativeFormat::Binary => clip_to_binary(clip),
    }
    .map_err(|e| relabel(e, path))?;
    write_atomic(path, &bytes)
}

/// Parses a clip file of either encoding held in memory (`file` names it in errors).
pub fn clip_from_bytes(bytes: &[u8], file: &Path) -> Result<SmplxClip, MotionError> {
    if bytes.starts_with(&BINARY_MAGIC[..4]) {
        let (header, arrays) = parse_binary(bytes, file, CLIP_FORMAT)?;
        let t = frames(&header, file)?;
        let get = |name: &str, shape: &[usize]| array(&arrays, file, name, shape);
        let fps = check_fps(file, get("fps", &[])?[0])?;
        let poses = get("poses", &[t, POSE_VALUES])?;
        let trans = get("trans", &[t, 3])?;
        let b = arrays
            .iter()
            .find(|a| a.0 == "betas")
            .and_then(|a| a.1.first().copied())
            .unwrap_or(0);
        let betas = get("betas", &[b])?;
        let clip = SmplxClip {
            fps,
            poses,
            trans,
            betas,
            flat_hand_mean: boolean(&header, "flat_hand_mean", file)?,
            text: text(&header, file)?,
        };
        check_clip(&clip, file)?;
        Ok(clip)
    } else {
        let root = parse_json(bytes, file, CLIP_FORMAT)?;
        let t = frames(&root, file)?;
        let fps = check_fps(file, number(&root, "fps", file)?)?;
        let betas_len = root
            .get("betas")
            .and_then(Value::as_array)
            .map_or(0, Vec::len);
        let clip = SmplxClip {
            fps,
            poses: tensor(&root, "poses", &[t, POSE_VALUES], file)?,
            trans: tensor(&root, "trans", &[t, 3], file)?,
            betas: tensor(&root, "betas", &[betas_len], file)?,
            flat_hand_mean: boolean(&root, "flat_hand_mean", file)?,
            text: text(&root, file)?,
        };
        check_clip(&clip, file)?;
        Ok(clip)
    }
}

fn check_clip(clip: &SmplxClip, file: &Path) -> Result<(), MotionError> {
    clip.validate().map_err(|e| {
        let file = file.to_path_buf();
        match e {
            ClipError::BadFps { fps } => MotionError::BadFps { file, fps },
            ClipError::Empty => MotionError::NoFrames { file },
            ClipError::Shape {
                what,
                got,
                expected,
                frames,
            } => MotionError::Shape {
                file,
                key: what.into(),
                expected: format!("{expected} values ({frames} frames)"),
                found: vec![got],
            },
            ClipError::NonFinite {
                what,
                frame,
                index,
                value,
            } => MotionError::NonFinite {
                file,
                key: what.into(),
                frame,
                index,
                value,
            },
            // `ClipError` is non-exhaustive: a check added later is reported as it words it.
            other => MotionError::Malformed {
                file,
                what: "clip".into(),
                detail: other.to_string(),
            },
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Robot references

/// The arrays of a reference: name, values, values per frame (given dof and keypoint counts).
fn reference_arrays(r: &RobotReference) -> [(&'static str, &[f64], Vec<usize>); 7] {
    let (n, k) = (r.dof(), r.keypoint_names.len());
    [
        ("q", &r.q, vec![n]),
        ("qd", &r.qd, vec![n]),
        ("keypoints", &r.keypoints, vec![k, 3]),
        ("root_position", &r.root_position, vec![3]),
        ("root_orientation_xyzw", &r.root_orientation_xyzw, vec![4]),
        ("root_linear_velocity", &r.root_linear_velocity, vec![3]),
        ("root_angular_velocity", &r.root_angular_velocity, vec![3]),
    ]
}

/// Encodes a robot reference as JSON (after checking it).
pub fn reference_to_json(r: &RobotReference) -> Result<String, MotionError> {
    check_reference(r, Path::new("<reference>"))?;
    let mut out = Obj::new();
    out.field("format", &json!(REFERENCE_FORMAT));
    out.field("version", &json!(NATIVE_VERSION));
    out.field("embodiment", &json!(r.embodiment));
    out.field("fps", &json!(r.fps));
    out.field("frames", &json!(r.frames()));
    out.field("text", &json!(r.text));
    out.field("dof_names", &json!(r.dof_names));
    out.field("keypoint_names", &json!(r.keypoint_names));
    for (name, values, per_frame) in reference_arrays(r) {
        let width = per_frame.iter().product::<usize>();
        out.rows(name, values, width, per_frame.last().copied().unwrap_or(1));
    }
    Ok(out.finish())
}

/// Encodes a robot reference in the binary layout (after checking it).
pub fn reference_to_binary(r: &RobotReference) -> Result<Vec<u8>, MotionError> {
    check_reference(r, Path::new("<reference>"))?;
    let t = r.frames();
    let header = json!({
        "format": REFERENCE_FORMAT,
        "frames": t,
        "embodiment": r.embodiment,
        "dof_names": r.dof_names,
        "keypoint_names": r.keypoint_names,
        "text": r.text,
    });
    let mut arrays = vec![("fps", vec![], std::slice::from_ref(&r.fps))];
    for (name, values, per_frame) in reference_arrays(r) {
        arrays.push((name, [vec![t], per_frame].concat(), values));
    }
    Ok(binary(header, &arrays))
}

/// Writes a robot reference atomically (see [`write_clip`]).
pub fn write_reference(
    path: impl AsRef<Path>,
    r: &RobotReference,
    format: NativeFormat,
) -> Result<(), MotionError> {
    let path = path.as_ref();
    let bytes = match format {
        NativeFormat::Json => reference_to_json(r).map(String::into_bytes),
        NativeFormat::Binary => reference_to_binary(r),
    }
    .map_err(|e| relabel(e, path))?;
    write_atomic(path, &bytes)
}

/// Reads a robot-reference file (JSON or binary).
pub fn read_reference(path: impl AsRef<Path>) -> Result<RobotReference, MotionError> {
    let path = path.as_ref();
    reference_from_bytes(&read_bytes(path)?, path)
}

/// Parses a robot-reference file of either encoding held in memory.
pub fn reference_from_bytes(bytes: &[u8], file: &Path) -> Result<RobotReference, MotionError> {
    let binary_file = bytes.starts_with(&BINARY_MAGIC[..4]);
    let (root, arrays) = if binary_file {
        parse_binary(bytes, file, REFERENCE_FORMAT)?
    } else {
        (parse_json(bytes, file, REFERENCE_FORMAT)?, Vec::new())
    };
    let t = frames(&root, file)?;
    let dof_names = strings(&root, "dof_names", file)?;
    let keypoint_names = strings(&root, "keypoint_names", file)?;
    let embodiment = match root.get("embodiment") {
        Some(Value::String(s)) => s.clone(),
        Some(v) => return Err(MotionError::dtype(file, "embodiment", "a string", kind(v))),
        None => return Err(MotionError::missing(file, "embodiment")),
    };
    let (n, k) = (dof_names.len(), keypoint_names.len());
    let get = |name: &str, shape: &[usize]| {
        if binary_file {
            array(&arrays, file, name, shape)
        } else {
            tensor(&root, name, shape, file)
        }
    };
    let fps = if binary_file {
        get("fps", &[])?[0]
    } else {
        number(&root, "fps", file)?
    };
    let r = RobotReference {
        embodiment,
        fps: check_fps(file, fps)?,
        q: get("q", &[t, n])?,
        qd: get("qd", &[t, n])?,
        keypoints: get("keypoints", &[t, k, 3])?,
        root_position: get("root_position", &[t, 3])?,
        root_orientation_xyzw: get("root_orientation_xyzw", &[t, 4])?,
        root_linear_velocity: get("root_linear_velocity", &[t, 3])?,
        root_angular_velocity: get("root_angular_velocity", &[t, 3])?,
        dof_names,
        keypoint_names,
        text: text(&root, file)?,
    };
    check_reference(&r, file)?;
    Ok(r)
}

fn check_reference(r: &RobotReference, file: &Path) -> Result<(), MotionError> {
    check_fps(file, r.fps)?;
    let t = r.frames();
    if t == 0 {
        return Err(MotionError::NoFrames {
            file: file.to_path_buf(),
        });
    }
    for (name, values, per_frame) in reference_arrays(r) {
        let width = per_frame.iter().product::<usize>();
        if values.len() != t * width {
            return Err(MotionError::shape(
                file,
                name,
                format!("{} values ({t} frames × {width})", t * width),
                &[values.len()],
            ));
        }
        super::check_finite(file, name, values, width)?;
    }
    // The crate's own check, in case it grows.
    r.validate()
        .map_err(|e| MotionError::malformed(file, "robot reference", e))
}

// ---------------------------------------------------------------------------------------------
// Encoding helpers

/// Sets the file of an error raised before a path was known.
fn relabel(e: MotionError, path: &Path) -> MotionError {
    use MotionError as E;
    let file = path.to_path_buf();
    match e {
        E::BadFps { fps, .. } => E::BadFps { file, fps },
        E::NoFrames { .. } => E::NoFrames { file },
        E::Shape {
            key,
            expected,
            found,
            ..
        } => E::Shape {
            file,
            key,
            expected,
            found,
        },
        E::NonFinite {
            key,
            frame,
            index,
            value,
            ..
        } => E::NonFinite {
            file,
            key,
            frame,
            index,
            value,
        },
        E::Malformed { what, detail, .. } => E::Malformed { file, what, detail },
        other => other,
    }
}

/// A JSON object written field by field, arrays one frame per line.
struct Obj(String);

impl Obj {
    fn new() -> Self {
        Self("{".into())
    }

    fn key(&mut self, key: &str) {
        if self.0.len() > 1 {
            self.0.push(',');
        }
        self.0.push_str("\n  ");
        self.0.push_str(&Value::from(key).to_string());
        self.0.push_str(": ");
    }

    fn field(&mut self, key: &str, value: &Value) {
        self.key(key);
        self.0.push_str(&value.to_string());
    }

    /// `values` as frames of `width` numbers, each frame split into groups of `group`.
    fn rows(&mut self, key: &str, values: &[f64], width: usize, group: usize) {
        self.key(key);
        self.0.push('[');
        for (i, frame) in values.chunks(width.max(1)).enumerate() {
            self.0.push_str(if i == 0 { "\n    " } else { ",\n    " });
            let frame: Value = if group > 1 && group < width {
                frame.chunks(group).map(|g| json!(g)).collect()
            } else {
                json!(frame)
            };
            self.0.push_str(&frame.to_string());
        }
        self.0.push_str("\n  ]");
    }

    fn finish(mut self) -> String {
        self.0.push_str("\n}\n");
        self.0
    }
}

/// The binary layout from a header and (name, shape, values) arrays.
fn binary(mut header: Value, arrays: &[(&str, Vec<usize>, &[f64])]) -> Vec<u8> {
    let list: Vec<Value> = arrays
        .iter()
        .map(|(name, shape, _)| json!({"name": name, "shape": shape}))
        .collect();
    header["arrays"] = Value::Array(list);
    let mut text = header.to_string().into_bytes();
    while !(16 + text.len()).is_multiple_of(8) {
        text.push(b' ');
    }
    let n: usize = arrays.iter().map(|a| a.2.len()).sum();
    let mut out = Vec::with_capacity(16 + text.len() + 8 * n + 4);
    out.extend_from_slice(&BINARY_MAGIC);
    out.extend_from_slice(&NATIVE_VERSION.to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(&text);
    for (_, _, values) in arrays {
        values
            .iter()
            .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    }
    let crc = crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

// ---------------------------------------------------------------------------------------------
// Decoding helpers

type Arrays = Vec<(String, Vec<usize>, Vec<f64>)>;

/// Checks the magic and the layout version of a binary file and parses its header; returns the
/// header and the cursor after it.
pub(super) fn binary_header<'a>(
    bytes: &'a [u8],
    file: &'a Path,
) -> Result<(Map<String, Value>, Cursor<'a>), MotionError> {
    let mut c = Cursor::new(bytes, file);
    if c.take(8, "magic")? != BINARY_MAGIC {
        return Err(MotionError::malformed(
            file,
            "magic",
            "not a signbot binary motion file",
        ));
    }
    let version = c.u32("layout version")?;
    if version != NATIVE_VERSION {
        return Err(MotionError::UnsupportedVersion {
            file: file.to_path_buf(),
            format: "signbot binary".into(),
            version: version.to_string(),
        });
    }
    let h = c.u32("header length")?;
    let text = c.take_u64(h as u64, "header JSON")?;
    let header = std::str::from_utf8(text)
        .map_err(|e| e.to_string())
        .and_then(|t| {
            super::json::parse(t).map_err(|e| format!("column {}: {}", e.column, e.message))
        })
        .map_err(|e| MotionError::malformed(file, "binary header JSON", e))?;
    let Value::Object(header) = header else {
        return Err(MotionError::malformed(
            file,
            "binary header",
            "not a JSON object",
        ));
    };
    Ok((header, c))
}

/// Checks magic, version, lengths and CRC; returns the header and the arrays.
fn parse_binary(
    bytes: &[u8],
    file: &Path,
    format: &str,
) -> Result<(Map<String, Value>, Arrays), MotionError> {
    let (header, mut c) = binary_header(bytes, file)?;
    check_tag(&header, file, format)?;
    let list = match header.get("arrays") {
        Some(Value::Array(a)) => a,
        _ => return Err(MotionError::missing(file, "arrays")),
    };
    let mut specs = Vec::new();
    let mut total = 0usize;
    for (i, a) in list.iter().enumerate() {
        let name = a.get("name").and_then(Value::as_str);
        let shape: Option<Vec<usize>> = a.get("shape").and_then(Value::as_array).and_then(|s| {
            s.iter()
                .map(|d| d.as_u64().and_then(|d| usize::try_from(d).ok()))
                .collect()
        });
        let (Some(name), Some(shape)) = (name, shape) else {
            return Err(MotionError::malformed(
                file,
                format!("arrays[{i}]"),
                "expected {\"name\": string, \"shape\": [non-negative ints]}",
            ));
        };
        let n = super::array::numel(&shape);
        total = n
            .and_then(|n| total.checked_add(n))
            .filter(|t| t.checked_mul(8).is_some())
            .ok_or_else(|| MotionError::malformed(file, format!("`{name}`"), "shape overflows"))?;
        specs.push((name.to_string(), shape, n.unwrap_or(0)));
    }
    let need = total as u64 * 8 + 4;
    if (c.remaining() as u64) < need {
        return Err(c.truncated(format!("{} arrays and the CRC-32", specs.len()), need));
    }
    if c.remaining() as u64 > need {
        return Err(MotionError::malformed(
            file,
            "binary file",
            format!("{} bytes after the CRC-32", c.remaining() as u64 - need),
        ));
    }
    let body_end = bytes.len() - 4;
    let stored = u32::from_le_bytes([
        bytes[body_end],
        bytes[body_end + 1],
        bytes[body_end + 2],
        bytes[body_end + 3],
    ]);
    let crc = crc32(&bytes[..body_end]);
    if crc != stored {
        return Err(MotionError::malformed(
            file,
            "binary file",
            format!("CRC-32 is {crc:08x}, the file says {stored:08x} (corrupted)"),
        ));
    }
    let mut arrays = Vec::with_capacity(specs.len());
    for (name, shape, n) in specs {
        let raw = c.take(n * 8, &name)?;
        let values = raw
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
            .collect();
        arrays.push((name, shape, values));
    }
    Ok((header, arrays))
}

/// One array of the binary file, with the expected shape, finite.
fn array(
    arrays: &Arrays,
    file: &Path,
    name: &str,
    shape: &[usize],
) -> Result<Vec<f64>, MotionError> {
    let (_, found, values) = arrays
        .iter()
        .find(|a| a.0 == name)
        .ok_or_else(|| MotionError::missing(file, format!("arrays: {name}")))?;
    if found != shape {
        return Err(MotionError::shape(
            file,
            name,
            super::error::tuple(shape),
            found,
        ));
    }
    let width = if shape.len() > 1 {
        shape[1..].iter().product()
    } else {
        values.len()
    };
    super::check_finite(file, name, values, width)?;
    Ok(values.clone())
}

/// The text of a JSON file: UTF-8, without its byte-order mark.
pub(super) fn json_text<'a>(bytes: &'a [u8], file: &Path) -> Result<&'a str, MotionError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| MotionError::malformed(file, "JSON", format!("not UTF-8: {e}")))?;
    Ok(text.strip_prefix('\u{feff}').unwrap_or(text))
}

/// The error of a JSON file (`bytes`) that does not parse.
pub(super) fn json_error(e: super::json::JsonError, bytes: &[u8], file: &Path) -> MotionError {
    let what = format!(
        "JSON, which ends early (line {}, column {}: {})",
        e.line, e.column, e.message
    );
    if e.eof {
        MotionError::Truncated {
            file: file.to_path_buf(),
            what,
            offset: bytes.len() as u64,
            expected: 1,
            found: 0,
        }
    } else {
        MotionError::malformed(
            file,
            "JSON",
            format!("line {}, column {}: {}", e.line, e.column, e.message),
        )
    }
}

/// Parses JSON text and checks the format tag and version.
fn parse_json(bytes: &[u8], file: &Path, format: &str) -> Result<Map<String, Value>, MotionError> {
    let value =
        super::json::parse(json_text(bytes, file)?).map_err(|e| json_error(e, bytes, file))?;
    let Value::Object(root) = value else {
        return Err(MotionError::malformed(file, "JSON", "not an object"));
    };
    check_tag(&root, file, format)?;
    match root.get("version") {
        Some(v) if v.as_u64() == Some(NATIVE_VERSION as u64) => Ok(root),
        Some(v) => Err(MotionError::UnsupportedVersion {
            file: file.to_path_buf(),
            format: format.into(),
            version: v.to_string(),
        }),
        None => Err(MotionError::missing(file, "version")),
    }
}

fn check_tag(root: &Map<String, Value>, file: &Path, format: &str) -> Result<(), MotionError> {
    match root.get("format").and_then(Value::as_str) {
        Some(f) if f == format => Ok(()),
        Some(f) => Err(MotionError::malformed(
            file,
            "format tag",
            format!("`{f}`, expected `{format}`"),
        )),
        None => Err(MotionError::missing(file, "format")),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "bool",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

fn frames(root: &Map<String, Value>, file: &Path) -> Result<usize, MotionError> {
    let v = root
        .get("frames")
        .ok_or_else(|| MotionError::missing(file, "frames"))?;
    let t = v
        .as_u64()
        .and_then(|t| usize::try_from(t).ok())
        .ok_or_else(|| MotionError::dtype(file, "frames", "a non-negative integer", kind(v)))?;
    if t == 0 {
        return Err(MotionError::NoFrames {
            file: file.to_path_buf(),
        });
    }
    Ok(t)
}

fn number(root: &Map<String, Value>, key: &str, file: &Path) -> Result<f64, MotionError> {
    match root.get(key) {
        Some(Value::Number(n)) => Ok(n.as_f64().unwrap_or(f64::NAN)),
        Some(Value::Null) => Ok(f64::NAN),
        Some(v) => Err(MotionError::dtype(file, key, "a number", kind(v))),
        None => Err(MotionError::missing(file, key)),
    }
}

fn boolean(root: &Map<String, Value>, key: &str, file: &Path) -> Result<bool, MotionError> {
    match root.get(key) {
        Some(Value::Bool(b)) => Ok(*b),
        Some(v) => Err(MotionError::dtype(file, key, "true or false", kind(v))),
        None => Err(MotionError::missing(file, key)),
    }
}

fn text(root: &Map<String, Value>, file: &Path) -> Result<Option<String>, MotionError> {
    match root.get("text") {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) => Ok(Some(s.clone())),
        Some(v) => Err(MotionError::dtype(
            file,
            "text",
            "a string or null",
            kind(v),
        )),
    }
}

fn strings(root: &Map<String, Value>, key: &str, file: &Path) -> Result<Vec<String>, MotionError> {
    let items = match root.get(key) {
        Some(Value::Array(a)) => a,
        Some(v) => return Err(MotionError::dtype(file, key, "a list of strings", kind(v))),
        None => return Err(MotionError::missing(file, key)),
    };
    items
        .iter()
        .map(|v| match v {
            Value::String(s) => Ok(s.clone()),
            v => Err(MotionError::dtype(
                file,
                key,
                "a list of strings",
                format!("a list holding a {}", kind(v)),
            )),
        })
        .collect()
}

/// A nested JSON array of the given shape, flattened; `null` is a non-finite value.
fn tensor(
    root: &Map<String, Value>,
    key: &str,
    shape: &[usize],
    file: &Path,
) -> Result<Vec<f64>, MotionError> {
    let v = root
        .get(key)
        .ok_or_else(|| MotionError::missing(file, key))?;
    let per_frame: usize = if shape.len() > 1 {
        shape[1..].iter().product()
    } else {
        shape.iter().product::<usize>().max(1)
    };
    let mut out = Vec::new();
    let mut path = Vec::new();
    let at = Where {
        file,
        key,
        full: shape,
        per_frame,
        framed: shape.len() > 1,
    };
    at.fill(v, shape, &mut path, &mut out)?;
    Ok(out)
}

/// What [`tensor`] is reading, for its errors.
struct Where<'a> {
    file: &'a Path,
    key: &'a str,
    full: &'a [usize],
    per_frame: usize,
    framed: bool,
}

impl Where<'_> {
    fn fill(
        &self,
        v: &Value,
        shape: &[usize],
        path: &mut Vec<usize>,
        out: &mut Vec<f64>,
    ) -> Result<(), MotionError> {
        let (file, key) = (self.file, self.key);
        let Some((&n, rest)) = shape.split_first() else {
            let i = out.len();
            let (frame, index) = if self.framed {
                (i / self.per_frame, i % self.per_frame)
            } else {
                (0, i)
            };
            return match v {
                Value::Number(x) => match x.as_f64() {
                    Some(x) if x.is_finite() => {
                        out.push(x);
                        Ok(())
                    }
                    _ => Err(non_finite(file, key, frame, index, f64::INFINITY)),
                },
                Value::Null => Err(non_finite(file, key, frame, index, f64::NAN)),
                v => Err(MotionError::dtype(
                    file,
                    key,
                    "a number",
                    format!("{} at {path:?}", kind(v)),
                )),
            };
        };
        let Value::Array(items) = v else {
            return Err(MotionError::dtype(
                file,
                key,
                format!("a nested array of shape {}", super::error::tuple(self.full)),
                format!("{} at {path:?}", kind(v)),
            ));
        };
        if items.len() != n {
            // Every array before this one matched, so the shape found so far is the expected
            // one up to this depth.
            let depth = path.len();
            let mut found = self.full[..depth].to_vec();
            found.push(items.len());
            let expected = if depth == 0 {
                super::error::tuple(self.full)
            } else {
                format!(
                    "{} (the array at {path:?} has the wrong length)",
                    super::error::tuple(self.full)
                )
            };
            return Err(MotionError::shape(file, key, expected, &found));
        }
        for (i, item) in items.iter().enumerate() {
            path.push(i);
            self.fill(item, rest, path, out)?;
            path.pop();
        }
        Ok(())
    }
}

fn non_finite(file: &Path, key: &str, frame: usize, index: usize, value: f64) -> MotionError {
    MotionError::NonFinite {
        file: file.to_path_buf(),
        key: key.into(),
        frame,
        index,
        value,
    }
}
