//! Readers of the human-motion datasets: AMASS-style `.npz`, SignAvatars `.pkl`, SOKE per-frame
//! pickle folders. Each returns a validated [`SmplxClip`] in the SMPL-X `full_pose` order.

use std::cmp::Ordering;
use std::path::{Path, PathBuf};

use super::array::RawArray;
use super::pickle::{self, Obj, Pickle};
use super::zip::ZipArchive;
use super::{check_finite, check_fps, npy, read_bytes, MotionError};
use signbot_core::limits::{max_input_bytes, MAX_FRAMES, MAX_INPUT_ENV};
use signbot_core::motion::{SmplxClip, POSE_VALUES};

// Blocks of the 165-value full pose.
const ROOT: usize = 0;
const BODY: usize = 3;
const JAW: usize = 66;
const LHAND: usize = 75;
const RHAND: usize = 120;

/// Frame rate of SignAvatars (all subsets).
pub const SIGNAVATARS_FPS: f64 = 24.0;

/// Reads an AMASS-style `.npz` (see [`amass_npz_from_bytes`]).
pub fn read_amass_npz(path: impl AsRef<Path>) -> Result<SmplxClip, MotionError> {
    let path = path.as_ref();
    amass_npz_from_bytes(&read_bytes(path)?, path)
}

/// Parses an AMASS-style `.npz` held in memory (`file` names it in errors).
///
/// * Poses: `poses` (T, 165) SMPL-X (already the `full_pose` order), or `poses` (T, 156) SMPL+H
///   (root, body, hands: mapped to the 165 layout with jaw and eyes zero), or, without `poses`,
///   the split keys `root_orient` (T, 3), `pose_body` (T, 63), `pose_hand` (T, 90: left then
///   right) and the optional `pose_jaw` (T, 3) and `pose_eye` (T, 6) (zero when absent).
/// * `trans` (T, 3), `betas` (B,) (all B kept: AMASS stores 16), and the frame rate
///   `mocap_frame_rate` (SMPL-X files) or `mocap_framerate` (SMPL+H files), any numeric dtype.
/// * Arrays are float32 or float64, either byte order, C or Fortran order (Fortran is
///   reordered); members stored or deflated (`np.savez` and `np.savez_compressed`). Other members
///   (`gender`, `dmpls`, …) are not read, so pickled object arrays among them do no harm.
/// * `flat_hand_mean = true`: AMASS is consumed with human_body_prior's BodyModel, which adds no
///   mean hand pose.
pub fn amass_npz_from_bytes(bytes: &[u8], file: &Path) -> Result<SmplxClip, MotionError> {
    let zip = ZipArchive::open(bytes, file)?;
    let array = |key: &str| -> Result<Option<RawArray>, MotionError> {
        match zip.read(&format!("{key}.npy"))? {
            Some(b) => npy::parse(&b, file, key).map(Some),
            None => Ok(None),
        }
    };

    let fps_key = ["mocap_frame_rate", "mocap_framerate"]
        .into_iter()
        .find(|k| zip.names().any(|n| n == format!("{k}.npy")))
        .ok_or_else(|| MotionError::missing(file, "mocap_frame_rate (or mocap_framerate)"))?;
    let fps_array = array(fps_key)?.ok_or_else(|| MotionError::missing(file, fps_key))?;
    let fps = match fps_array.to_f64().as_deref() {
        Some(&[v]) => v,
        Some(_) => {
            return Err(MotionError::shape(
                file,
                fps_key,
                "one value",
                &fps_array.shape,
            ))
        }
        None => {
            return Err(MotionError::dtype(
                file,
                fps_key,
                "a number",
                fps_array.dtype.name(),
            ))
        }
    };
    let fps = check_fps(file, fps)?;

    let (frames, poses) = match array("poses")? {
        Some(p) => {
            let width = match p.shape[..] {
                [_, 165] => 165,
                [_, 156] => 156,
                _ => {
                    return Err(MotionError::shape(
                        file,
                        "poses",
                        "(T, 165) SMPL-X or (T, 156) SMPL+H",
                        &p.shape,
                    ))
                }
            };
            let (t, v) = rows(&p, file, "poses", width, None)?;
            if t == 0 {
                return Err(MotionError::NoFrames {
                    file: file.to_path_buf(),
                });
            }
            let poses = if width == 165 {
                v
            } else {
                let mut out = vec![0.0; t * POSE_VALUES];
                for (dst, src) in out.chunks_exact_mut(POSE_VALUES).zip(v.chunks_exact(156)) {
                    dst[..66].copy_from_slice(&src[..66]);
                    dst[LHAND..].copy_from_slice(&src[66..]);
                }
                out
            };
            (t, poses)
        }
        None => {
            let root = array("root_orient")?.ok_or_else(|| {
                MotionError::missing(file, "poses (or root_orient + pose_body + pose_hand)")
            })?;
            let (t, root) = rows(&root, file, "root_orient", 3, None)?;
            if t == 0 {
                return Err(MotionError::NoFrames {
                    file: file.to_path_buf(),
                });
            }
            let mut out = vec![0.0; t * POSE_VALUES];
            let blocks: [(&str, usize, usize, bool); 4] = [
                ("pose_body", 63, BODY, true),
                ("pose_hand", 90, LHAND, true),
                ("pose_jaw", 3, JAW, false),
                ("pose_eye", 6, JAW + 3, false),
            ];
            for (dst, src) in out.chunks_exact_mut(POSE_VALUES).zip(root.chunks_exact(3)) {
                dst[ROOT..ROOT + 3].copy_from_slice(src);
            }
            for (key, width, at, required) in blocks {
                let a = match array(key)? {
                    Some(a) => a,
                    None if required => return Err(MotionError::missing(file, key)),
                    None => continue,
                };
                let (_, v) = rows(&a, file, key, width, Some(t))?;
                for (dst, src) in out.chunks_exact_mut(POSE_VALUES).zip(v.chunks_exact(width)) {
                    dst[at..at + width].copy_from_slice(src);
                }
            }
            (t, out)
        }
    };

    let trans = array("trans")?.ok_or_else(|| MotionError::missing(file, "trans"))?;
    let (_, trans) = rows(&trans, file, "trans", 3, Some(frames))?;
    let betas = array("betas")?.ok_or_else(|| MotionError::missing(file, "betas"))?;
    if betas.shape.len() != 1 {
        return Err(MotionError::shape(file, "betas", "(B,)", &betas.shape));
    }
    let (_, betas) = rows(&betas, file, "betas", 0, None)?;
    finish(
        file,
        SmplxClip {
            fps,
            poses,
            trans,
            betas,
            flat_hand_mean: true,
            text: None,
        },
    )
}

/// A float array of shape (T, width) (or (B,) when `width` is 0), T equal to `frames` if given,
/// finite; returns T and the values in C order.
fn rows(
    a: &RawArray,
    file: &Path,
    key: &str,
    width: usize,
    frames: Option<usize>,
) -> Result<(usize, Vec<f64>), MotionError> {
    if !a.dtype.is_float() {
        return Err(MotionError::dtype(
            file,
            key,
            "float32 or float64",
            a.dtype.name(),
        ));
    }
    let t = if width == 0 {
        1
    } else {
        let ok = match (&a.shape[..], frames) {
            ([_, w], None) => *w == width,
            ([t, w], Some(f)) => *w == width && *t == f,
            _ => false,
        };
        if !ok {
            let t = frames.map_or("T".to_string(), |f| f.to_string());
            return Err(MotionError::shape(
                file,
                key,
                format!("({t}, {width})"),
                &a.shape,
            ));
        }
        a.shape[0]
    };
    let v = a.to_f64().unwrap_or_default();
    check_finite(file, key, &v, if width == 0 { v.len() } else { width })?;
    Ok((t, v))
}

/// Final check (the readers build only valid clips; this keeps them honest), and the frame
/// bound [`MAX_FRAMES`].
fn finish(file: &Path, clip: SmplxClip) -> Result<SmplxClip, MotionError> {
    if clip.frames() > MAX_FRAMES {
        return Err(MotionError::over_limit(
            file,
            "clip",
            format!(
                "has {} frames, over the limit of {MAX_FRAMES}",
                clip.frames()
            ),
        ));
    }
    clip.validate()
        .map_err(|e| MotionError::malformed(file, "clip", e.to_string()))?;
    Ok(clip)
}

/// Reads a SignAvatars annotation `.pkl` (see [`signavatars_from_bytes`]).
pub fn read_signavatars_pkl(path: impl AsRef<Path>) -> Result<SmplxClip, MotionError> {
    let path = path.as_ref();
    signavatars_from_bytes(&read_bytes(path)?, path)
}

/// Parses a SignAvatars annotation pickle held in memory (a joblib dump, plain or zlib/gzip
/// compressed, or a plain pickle of protocol 0–5) holding a dict whose `smplx` is (T, 182):
/// root 3 `[0:3]`, body 63 `[3:66]`, left hand 45 `[66:111]`, right hand 45 `[111:156]`, jaw 3
/// `[156:159]`, betas 10 `[159:169]`, expression 10 `[169:179]`, cam_trans 3 `[179:182]`.
///
/// * Poses are mapped to the 165 `full_pose` order (jaw before the hands, eyes zero).
/// * `trans` is `cam_trans` (SignAvatars' `transl` is 0): the body in the camera frame, like
///   the root orientation, which is left as fitted (no π rotation about x).
/// * `betas` is the mean of the per-frame betas; the expression is dropped.
/// * Frame rate [`SIGNAVATARS_FPS`] (24); `flat_hand_mean = false` (SignAvatars fits and renders
///   with the smplx default: hand poses are offsets from the SMPL-X mean hand).
pub fn signavatars_from_bytes(bytes: &[u8], file: &Path) -> Result<SmplxClip, MotionError> {
    let p = pickle::load(bytes, file)?;
    if !matches!(p.obj(p.root()), Obj::Dict(_)) {
        return Err(MotionError::dtype(
            file,
            "the pickled object",
            "a dict",
            p.describe(p.root()),
        ));
    }
    let id = p
        .get(p.root(), "smplx")
        .ok_or_else(|| MotionError::missing(file, "smplx"))?;
    let (shape, v) = float_values(&p, id, file, "smplx")?;
    let t = match shape[..] {
        [t, 182] => t,
        _ => return Err(MotionError::shape(file, "smplx", "(T, 182)", &shape)),
    };
    if t == 0 {
        return Err(MotionError::NoFrames {
            file: file.to_path_buf(),
        });
    }
    check_finite(file, "smplx", &v, 182)?;
    let mut poses = vec![0.0; t * POSE_VALUES];
    let mut trans = Vec::with_capacity(t * 3);
    let mut betas = vec![0.0; 10];
    for (dst, row) in poses.chunks_exact_mut(POSE_VALUES).zip(v.chunks_exact(182)) {
        dst[ROOT..ROOT + 66].copy_from_slice(&row[0..66]);
        dst[LHAND..LHAND + 45].copy_from_slice(&row[66..111]);
        dst[RHAND..RHAND + 45].copy_from_slice(&row[111..156]);
        dst[JAW..JAW + 3].copy_from_slice(&row[156..159]);
        for (b, x) in betas.iter_mut().zip(&row[159..169]) {
            *b += x;
        }
        trans.extend_from_slice(&row[179..182]);
    }
    for b in &mut betas {
        *b /= t as f64;
    }
    finish(
        file,
        SmplxClip {
            fps: SIGNAVATARS_FPS,
            poses,
            trans,
            betas,
            flat_hand_mean: false,
            text: None,
        },
    )
}

/// Numeric values of a pickled object that must be floating point.
fn float_values(
    p: &Pickle,
    id: pickle::Id,
    file: &Path,
    key: &str,
) -> Result<(Vec<usize>, Vec<f64>), MotionError> {
    const EXPECTED: &str = "float32 or float64 (an array, or a list of numbers)";
    match p.numbers(id, file, key)? {
        Some((shape, v, true)) => Ok((shape, v)),
        _ => Err(MotionError::dtype(file, key, EXPECTED, p.describe(id))),
    }
}

/// The per-frame keys of SOKE pickles, with their value counts.
const SOKE_KEYS: [(&str, usize, usize); 6] = [
    ("smplx_root_pose", 3, ROOT),
    ("smplx_body_pose", 63, BODY),
    ("smplx_lhand_pose", 45, LHAND),
    ("smplx_rhand_pose", 45, RHAND),
    ("smplx_jaw_pose", 3, JAW),
    ("smplx_shape", 10, usize::MAX),
];

/// Reads a SOKE clip: the `*.pkl` files of `dir` (one per frame; other files and folders are
/// ignored) in file-name order, digit runs compared as numbers — plain string order for
/// zero-padded names (CSL-Daily, Phoenix `images0001.pkl`), and index order for How2Sign's
/// unpadded `{NAME}_{i}_3D.pkl`. `fps` is the caller's: SOKE files do not hold it (How2Sign 24
/// after SOKE's resampling, Phoenix-2014T 25). See [`soke_from_frame_bytes`] for the content.
pub fn read_soke_dir(dir: impl AsRef<Path>, fps: f64) -> Result<SmplxClip, MotionError> {
    let dir = dir.as_ref();
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| MotionError::io(dir, e))? {
        let path = entry.map_err(|e| MotionError::io(dir, e))?.path();
        if path.extension().is_some_and(|e| e == "pkl") && path.is_file() {
            paths.push(path);
        }
    }
    paths.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
    read_soke_frames_in(dir, &paths, fps)
}

/// Reads SOKE frame pickles in the order given.
pub fn read_soke_frames(paths: &[impl AsRef<Path>], fps: f64) -> Result<SmplxClip, MotionError> {
    let first = paths.first().map_or(Path::new(""), |p| p.as_ref());
    read_soke_frames_in(first, paths, fps)
}

fn read_soke_frames_in(
    clip: &Path,
    paths: &[impl AsRef<Path>],
    fps: f64,
) -> Result<SmplxClip, MotionError> {
    // The rate first: nothing is read for a clip that would be refused anyway.
    check_fps(clip, fps)?;
    if paths.len() > MAX_FRAMES {
        return Err(MotionError::over_limit(
            clip,
            "SOKE clip",
            format!(
                "has {} frame files, over the limit of {MAX_FRAMES} frames",
                paths.len()
            ),
        ));
    }
    let limit = max_input_bytes();
    let mut total = 0u64;
    let mut frames = Vec::with_capacity(paths.len());
    for p in paths {
        let p = p.as_ref();
        let bytes = read_bytes(p)?;
        total = total.saturating_add(bytes.len() as u64);
        if total > limit {
            return Err(MotionError::over_limit(
                clip,
                "SOKE clip",
                format!(
                    "frame files add up to more than the limit of {limit} bytes (set \
                     {MAX_INPUT_ENV} to a larger size in MiB to accept it)"
                ),
            ));
        }
        frames.push((p.to_path_buf(), bytes));
    }
    soke_from_frame_bytes(clip, &frames, fps)
}

/// Parses SOKE frame pickles held in memory, in order; `clip` names the clip (its folder) in
/// clip-level errors.
///
/// Each frame is a pickled dict with `smplx_root_pose` 3, `smplx_body_pose` 63,
/// `smplx_lhand_pose` 45, `smplx_rhand_pose` 45, `smplx_jaw_pose` 3, `smplx_shape` 10 values
/// (float arrays of any shape with that many values, e.g. (63,), (1, 63) or (21, 3), or lists
/// of numbers), `smplx_expr` (dropped) and optionally `cam_trans` 3 (SignBot reads it) — when
/// one frame has it, all must.
///
/// * Poses go to the 165 `full_pose` order (jaw before the hands, eyes zero); `trans` is
///   `cam_trans` (zero without it); `betas` the mean of the per-frame shapes.
/// * `flat_hand_mean = false` (SOKE and SignBot use the smplx default: offsets from the mean hand).
pub fn soke_from_frame_bytes(
    clip: &Path,
    frames: &[(PathBuf, Vec<u8>)],
    fps: f64,
) -> Result<SmplxClip, MotionError> {
    let fps = check_fps(clip, fps)?;
    if frames.is_empty() {
        return Err(MotionError::NoFrames {
            file: clip.to_path_buf(),
        });
    }
    let t = frames.len();
    let mut poses = vec![0.0; t * POSE_VALUES];
    let mut betas = vec![0.0; 10];
    let mut cams: Vec<Option<Vec<f64>>> = Vec::with_capacity(t);
    for (i, ((file, bytes), dst)) in frames
        .iter()
        .zip(poses.chunks_exact_mut(POSE_VALUES))
        .enumerate()
    {
        let p = pickle::load(bytes, file)?;
        if !matches!(p.obj(p.root()), Obj::Dict(_)) {
            return Err(MotionError::dtype(
                file,
                "the pickled object",
                "a dict",
                p.describe(p.root()),
            ));
        }
        let value = |key: &str, n: usize| -> Result<Option<Vec<f64>>, MotionError> {
            let Some(id) = p.get(p.root(), key) else {
                return Ok(None);
            };
            let (shape, v) = float_values(&p, id, file, key)?;
            if v.len() != n {
                let expected = format!("{n} values, e.g. ({n},) or (1, {n})");
                return Err(MotionError::shape(file, key, expected, &shape));
            }
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(MotionError::NonFinite {
                    file: file.clone(),
                    key: key.into(),
                    frame: i,
                    index: j,
                    value: v[j],
                });
            }
            Ok(Some(v))
        };
        for (key, n, at) in SOKE_KEYS {
            let v = value(key, n)?.ok_or_else(|| MotionError::missing(file, key))?;
            if at == usize::MAX {
                betas.iter_mut().zip(&v).for_each(|(b, x)| *b += x);
            } else {
                dst[at..at + n].copy_from_slice(&v);
            }
        }
        cams.push(value("cam_trans", 3)?);
    }
    let with_cam = cams.iter().any(Option::is_some);
    let mut trans = Vec::with_capacity(t * 3);
    for (cam, (file, _)) in cams.into_iter().zip(frames) {
        match cam {
            Some(c) => trans.extend(c),
            None if with_cam => return Err(MotionError::missing(file, "cam_trans")),
            None => trans.extend([0.0; 3]),
        }
    }
    for b in &mut betas {
        *b /= t as f64;
    }
    finish(
        clip,
        SmplxClip {
            fps,
            poses,
            trans,
            betas,
            flat_hand_mean: false,
            text: None,
        },
    )
}

/// File-name order with digit runs compared as numbers (`a_2` < `a_10`); equal to plain string
/// order when numbers are zero-padded to the same width.
pub(crate) fn natural_cmp(a: &str, b: &str) -> Ordering {
    fn runs(s: &str) -> impl Iterator<Item = (bool, &str)> {
        let mut rest = s;
        std::iter::from_fn(move || {
            let first = rest.chars().next()?;
            let digit = first.is_ascii_digit();
            let end = rest
                .find(|c: char| c.is_ascii_digit() != digit)
                .unwrap_or(rest.len());
            let (run, tail) = rest.split_at(end);
            rest = tail;
            Some((digit, run))
        })
    }
    let mut x = runs(a);
    let mut y = runs(b);
    loop {
        match (x.next(), y.next()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some((true, p)), Some((true, q))) => {
                let (p, q) = (p.trim_start_matches('0'), q.trim_start_matches('0'));
                let o = p.len().cmp(&q.len()).then_with(|| p.cmp(q));
                if o != Ordering::Equal {
                    return o;
                }
            }
            (Some((_, p)), Some((_, q))) => {
                let o = p.cmp(q);
                if o != Ordering::Equal {
                    return o;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec![
            "x_10_3D.pkl",
            "x_2_3D.pkl",
            "x_1_3D.pkl",
            "images0010.pkl",
            "images0002.pkl",
            "x_02_3D.pkl",
        ];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            v,
            [
                "images0002.pkl",
                "images0010.pkl",
                "x_1_3D.pkl",
                "x_02_3D.pkl",
                "x_2_3D.pkl",
                "x_10_3D.pkl"
            ]
        );
    }
}
