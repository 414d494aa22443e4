//! pose-format `.pose` keypoint files (versions 0.1 and 0.2), as written by the `pose-format`
//! package (sign-language-processing/pose).
//!
//! Layout (little-endian):
//!
//! * header: version `f32`; width, height, depth `u16`; component count `u16`; per component:
//!   name and point format as strings (`u16` length + UTF-8), point, limb and colour counts
//!   `u16`, the point names (strings), the limbs (`u16` pairs of point indices within the
//!   component), the colours (`u16` RGB triples);
//! * body v0.1: fps `u16`, frame count `u16` (ignored: frames are what the remaining bytes
//!   hold, as pose-format reads them), people `u16`;
//!   body v0.2: fps `f32`, frames `u32`, people `u16`;
//! * then `f32` data (frames × people × points × dims) and `f32` confidence
//!   (frames × people × points), where points is the sum over components and dims the longest
//!   point format minus one (the `C` of e.g. `XYZC`).
//!
//! A point whose confidence is 0 is masked (pose-format's masked array).

use std::path::Path;

use super::bytes::Cursor;
use super::{check_fps, read_bytes, write_atomic, MotionError};

/// A file's leading `f32` as one of the versions these readers know (0.1 or 0.2) in thousandths
/// (100, 200); pose-format files have no other magic number.
pub(super) fn known_version(version: f32) -> Option<u32> {
    let v = (version as f64 * 1000.0).round();
    if v == 100.0 {
        Some(100)
    } else if v == 200.0 {
        Some(200)
    } else {
        None
    }
}

/// One component of a pose header (e.g. `POSE_LANDMARKS`, `LEFT_HAND_LANDMARKS`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PoseComponent {
    /// Component name.
    pub name: String,
    /// Point format, e.g. `XYZC` (coordinates then confidence).
    pub format: String,
    /// Point names.
    pub points: Vec<String>,
    /// Limbs as pairs of point indices within the component.
    pub limbs: Vec<(u16, u16)>,
    /// RGB colours (one per limb, by pose-format's convention, not checked).
    pub colors: Vec<[u16; 3]>,
}

/// The header of a `.pose` file.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseHeader {
    /// File version (0.1 or 0.2).
    pub version: f32,
    /// Frame width in pixels.
    pub width: u16,
    /// Frame height in pixels.
    pub height: u16,
    /// Depth (0 for 2-D video).
    pub depth: u16,
    /// The components, in point order.
    pub components: Vec<PoseComponent>,
}

impl PoseHeader {
    /// Total points (the sum over components).
    pub fn total_points(&self) -> usize {
        self.components.iter().map(|c| c.points.len()).sum()
    }

    /// Coordinates per point: the longest point format minus its confidence letter.
    pub fn dims(&self) -> usize {
        self.components
            .iter()
            .map(|c| c.format.chars().count())
            .max()
            .unwrap_or(0)
            .saturating_sub(1)
    }

    /// The header's encoded size in bytes (where the body starts).
    pub fn encoded_len(&self) -> usize {
        let s = |t: &str| 2 + t.len();
        12 + self
            .components
            .iter()
            .map(|c| {
                s(&c.name)
                    + s(&c.format)
                    + 6
                    + c.points.iter().map(|p| s(p)).sum::<usize>()
                    + 4 * c.limbs.len()
                    + 6 * c.colors.len()
            })
            .sum::<usize>()
    }

    /// The global point index of `point` in `component`.
    pub fn point_index(&self, component: &str, point: &str) -> Option<usize> {
        let mut base = 0;
        for c in &self.components {
            if c.name == component {
                return c.points.iter().position(|p| p == point).map(|i| base + i);
            }
            base += c.points.len();
        }
        None
    }
}

/// A `.pose` file: header, frame rate and keypoints with confidences.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseKeypoints {
    /// The header.
    pub header: PoseHeader,
    /// Frames per second (`u16` in v0.1, `f32` in v0.2).
    pub fps: f32,
    /// Frames.
    pub frames: usize,
    /// People per frame.
    pub people: usize,
    /// Points per person ([`PoseHeader::total_points`]).
    pub points: usize,
    /// Coordinates per point ([`PoseHeader::dims`]).
    pub dims: usize,
    /// `frames × people × points × dims` coordinates, C order.
    pub data: Vec<f32>,
    /// `frames × people × points` confidences; 0 marks a masked (missing) point.
    pub confidence: Vec<f32>,
}

impl PoseKeypoints {
    /// Reads a `.pose` file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, MotionError> {
        let path = path.as_ref();
        Self::from_bytes(&read_bytes(path)?, path)
    }

    /// Parses a `.pose` file held in memory (`file` names it in errors).
    ///
    /// Checked: the version (0.1 or 0.2), every length (truncation errors say what was being
    /// read), at least one frame, a positive frame rate, finite confidences, finite coordinates
    /// wherever the confidence is not 0 (masked points may hold anything), and, for v0.2, that
    /// the body ends where the file does.
    pub fn from_bytes(bytes: &[u8], file: &Path) -> Result<Self, MotionError> {
        let mut c = Cursor::new(bytes, file);
        let version = c.f32("version")?;
        let Some(v) = known_version(version) else {
            return Err(MotionError::UnsupportedVersion {
                file: file.to_path_buf(),
                format: "pose".into(),
                version: version.to_string(),
            });
        };
        let width = c.u16("width")?;
        let height = c.u16("height")?;
        let depth = c.u16("depth")?;
        let n = c.u16("component count")?;
        let mut components = Vec::new();
        for i in 0..n {
            let w = |s: &str| format!("component {i} {s}");
            let name = string(&mut c, &w("name"))?;
            let format = string(&mut c, &format!("component {i} (`{name}`) point format"))?;
            let w = |s: &str| format!("component {i} (`{name}`) {s}");
            let n_points = c.u16(&w("point count"))?;
            let n_limbs = c.u16(&w("limb count"))?;
            let n_colors = c.u16(&w("colour count"))?;
            let points = (0..n_points)
                .map(|p| string(&mut c, &w(&format!("point {p} name"))))
                .collect::<Result<_, _>>()?;
            // One label per table, not per value: a MediaPipe header has thousands of values.
            let (limbs_label, colours_label) = (w("limbs"), w("colours"));
            let limbs = (0..n_limbs)
                .map(|_| Ok((c.u16(&limbs_label)?, c.u16(&limbs_label)?)))
                .collect::<Result<_, MotionError>>()?;
            let colors = (0..n_colors)
                .map(|_| {
                    Ok([
                        c.u16(&colours_label)?,
                        c.u16(&colours_label)?,
                        c.u16(&colours_label)?,
                    ])
                })
                .collect::<Result<_, MotionError>>()?;
            components.push(PoseComponent {
                name,
                format,
                points,
                limbs,
                colors,
            });
        }
        let header = PoseHeader {
            version,
            width,
            height,
            depth,
            components,
        };
        let points = header.total_points();
        let dims = header.dims();
        if points == 0 || dims == 0 {
            return Err(MotionError::malformed(
                file,
                "pose header",
                format!("{points} points of {dims} coordinates"),
            ));
        }
        let (fps, frames, people) = if v == 100 {
            let fps = c.u16("fps")? as f32;
            let _frames = c.u16("frame count")?;
            let people = c.u16("people count")? as usize;
            // v0.1's frame count is a u16 that overflows: pose-format uses what the file holds.
            let per_frame = people
                .saturating_mul(points)
                .saturating_mul(dims + 1)
                .saturating_mul(4);
            let frames = c.remaining().checked_div(per_frame).unwrap_or(0);
            (fps, frames, people)
        } else {
            let fps = c.f32("fps")?;
            let frames = c.u32("frame count")? as usize;
            (fps, frames, c.u16("people count")? as usize)
        };
        check_fps(file, fps as f64)?;
        let n_data = frames
            .checked_mul(people)
            .and_then(|n| n.checked_mul(points));
        let (Some(n_conf), Some(n_data)) = (n_data, n_data.and_then(|n| n.checked_mul(dims)))
        else {
            return Err(c.truncated("data", u64::MAX));
        };
        if people == 0 && frames > 0 {
            return Err(MotionError::malformed(
                file,
                "pose body",
                format!("{frames} frames of 0 people"),
            ));
        }
        if n_conf == 0 {
            return Err(MotionError::NoFrames {
                file: file.to_path_buf(),
            });
        }
        let what = format!("data ({frames} frames × {people} people × {points} points × {dims})");
        let data = floats(&mut c, n_data, &what)?;
        let what = format!("confidence ({frames} × {people} × {points})");
        let confidence = floats(&mut c, n_conf, &what)?;
        if v == 200 && c.remaining() != 0 {
            return Err(MotionError::malformed(
                file,
                "pose body",
                format!("{} bytes after the confidences", c.remaining()),
            ));
        }
        let per_frame = people * points;
        if let Some(i) = confidence.iter().position(|x| !x.is_finite()) {
            return Err(non_finite(file, "confidence", i, per_frame, confidence[i]));
        }
        for (i, x) in data.iter().enumerate() {
            if !x.is_finite() && confidence[i / dims] != 0.0 {
                return Err(non_finite(file, "data", i, per_frame * dims, *x));
            }
        }
        Ok(Self {
            header,
            fps,
            frames,
            people,
            points,
            dims,
            data,
            confidence,
        })
    }

    /// The coordinates of one point, `None` when masked (confidence 0).
    pub fn point(&self, frame: usize, person: usize, point: usize) -> Option<&[f32]> {
        let i = (frame * self.people + person) * self.points + point;
        if self.confidence.get(i).is_none_or(|&c| c == 0.0) {
            return None;
        }
        self.data.get(i * self.dims..(i + 1) * self.dims)
    }

    /// Whether a point is masked (its confidence is 0).
    pub fn is_masked(&self, frame: usize, person: usize, point: usize) -> bool {
        self.point(frame, person, point).is_none()
    }

    /// The file in the v0.2 layout (what pose-format writes, whatever version was read).
    pub fn to_bytes(&self) -> Vec<u8> {
        let h = &self.header;
        let mut out = Vec::with_capacity(
            h.encoded_len() + 10 + 4 * (self.data.len() + self.confidence.len()),
        );
        let s = |out: &mut Vec<u8>, t: &str| {
            out.extend_from_slice(&(t.len() as u16).to_le_bytes());
            out.extend_from_slice(t.as_bytes());
        };
        out.extend_from_slice(&0.2f32.to_le_bytes());
        for v in [h.width, h.height, h.depth, h.components.len() as u16] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for c in &h.components {
            s(&mut out, &c.name);
            s(&mut out, &c.format);
            for n in [c.points.len(), c.limbs.len(), c.colors.len()] {
                out.extend_from_slice(&(n as u16).to_le_bytes());
            }
            c.points.iter().for_each(|p| s(&mut out, p));
            for &(a, b) in &c.limbs {
                out.extend_from_slice(&a.to_le_bytes());
                out.extend_from_slice(&b.to_le_bytes());
            }
            for rgb in &c.colors {
                rgb.iter()
                    .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
            }
        }
        out.extend_from_slice(&self.fps.to_le_bytes());
        out.extend_from_slice(&(self.frames as u32).to_le_bytes());
        out.extend_from_slice(&(self.people as u16).to_le_bytes());
        for v in self.data.iter().chain(&self.confidence) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Writes the file (v0.2) atomically: a temporary file in the same folder, then a rename.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), MotionError> {
        write_atomic(path.as_ref(), &self.to_bytes())
    }
}

fn string(c: &mut Cursor<'_>, what: &str) -> Result<String, MotionError> {
    let n = c.u16(what)? as usize;
    Ok(String::from_utf8_lossy(c.take(n, what)?).into_owned())
}

fn floats(c: &mut Cursor<'_>, n: usize, what: &str) -> Result<Vec<f32>, MotionError> {
    let bytes = n
        .checked_mul(4)
        .ok_or_else(|| c.truncated(what, u64::MAX))?;
    let raw = c.take(bytes, what)?;
    Ok(raw
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

fn non_finite(file: &Path, key: &str, i: usize, per_frame: usize, value: f32) -> MotionError {
    MotionError::NonFinite {
        file: file.to_path_buf(),
        key: key.into(),
        frame: i / per_frame.max(1),
        index: i % per_frame.max(1),
        value: value as f64,
    }
}
