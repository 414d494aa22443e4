//! Sentence stitching, as spoken-to-signed (sign.mt, `spoken-to-signed` 0.4.0,
//! `gloss_to_pose/concatenate.py` and `smoothing.py`) concatenates dictionary signs, carried over
//! from MediaPipe keypoints to SMPL-X joint rotations.
//!
//! | step | spoken-to-signed | here |
//! |---|---|---|
//! | reduce holistic, normalise | 178 points, shoulder-midpoint / shoulder-width normalisation | the seam search uses 50 points from forward kinematics (shoulders, elbows, wrists, hips, both 21-point hands), normalised the same way per sign; root translations are re-centred on the first sign's mean |
//! | trim | the lexicon's segmentation span, else the elbow heuristic: per hand the frames where the wrist is above the elbow, ±5 frames, union of the hands, the whole clip when nothing is active; the first sign keeps its onset and the last its offset | the same ([`active_span`], [`process_sign`]); synthesized signs carry their span |
//! | cap duration | a sign longer than 0.8 s is resampled to round(0.8·fps) frames (linspace steps, linear interpolation), fps unchanged | the same ([`cap_duration`]), joint rotations interpolated by slerp |
//! | best connection point | windows ⌈min(0.3·fps, 0.3·len)⌉; d(i, j) = √(Σ w‖x − y‖² / Σ w), w = confidence product, face excluded; first minimum; sign 1 is cut before i*, sign 2 starts at j* | the same ([`best_connection_point`]); every point has confidence 1 |
//! | gap | int(0.07·fps) zero-confidence frames, then linear interpolation of masked frames | the same number of frames, slerped between the two kept frames |
//! | smoothing | Butterworth order 4, 6 Hz, w_n = clamp(6/(fps/2), 1e-3, 0.99), zero-phase `filtfilt` (odd padding of 3·max(len(a), len(b)) frames) on every non-face point; Savitzky–Golay (3, 1) when the sequence has ≤ 15 frames | the same filters ([`butter_lowpass`], [`filtfilt`], [`savgol_3_1`], checked against scipy) on the unit quaternions of every joint but the jaw and eyes (the face) and on the root translation |
//! | correct wrists, normalise size, hide idle hands | keypoint bookkeeping | not applicable to joint rotations |
//!
//! One deliberate deviation, after sign.mt's issue tracker (fingerspelling too fast, #39, #42):
//! a sign marked `cap = false` (a fingerspelled word, already stitched from capped letters) is
//! not capped again as a whole.

use nalgebra::{Complex, UnitQuaternion, Vector3};
use signbot::motion::skeleton::HumanSkeleton;
use signbot::motion::{SmplxClip, POSE_VALUES};

use super::math::{joint, set_joint, slerp_vec};
use crate::error::Error;

/// Options of the stitcher (spoken-to-signed's defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct StitchOptions {
    /// Trim signs to their active span (and keep the first onset and last offset).
    pub trim: bool,
    /// Speed up signs longer than this \[s\] (`None`: never).
    pub max_sign_seconds: Option<f64>,
    /// The interpolated gap between signs \[s\] (int(gap·fps) frames).
    pub gap_seconds: f64,
    /// The seam search window \[s, and fraction of a sign\].
    pub window: f64,
    /// Low-pass cut-off \[Hz\] (`None`: no smoothing).
    pub cutoff_hz: Option<f64>,
    /// Butterworth order.
    pub order: usize,
}

impl Default for StitchOptions {
    fn default() -> Self {
        Self {
            trim: true,
            max_sign_seconds: Some(0.8),
            gap_seconds: 0.07,
            window: 0.3,
            cutoff_hz: Some(6.0),
            order: 4,
        }
    }
}

/// One sign to stitch.
#[derive(Debug, Clone, PartialEq)]
pub struct StitchSign {
    /// Its motion.
    pub clip: SmplxClip,
    /// Its active span `[start, end)` when known (else the elbow heuristic finds one).
    pub span: Option<(usize, usize)>,
    /// Whether the duration cap applies (false for a spelled word).
    pub cap: bool,
}

/// The stitched sentence and where each sign ended up.
#[derive(Debug, Clone, PartialEq)]
pub struct Stitched {
    /// The motion.
    pub clip: SmplxClip,
    /// Frames `[start, end)` of each sign in `clip` (the gaps lie between).
    pub segments: Vec<(usize, usize)>,
}

/// Frames `[a, b)` of a clip.
pub fn slice(clip: &SmplxClip, a: usize, b: usize) -> SmplxClip {
    let b = b.min(clip.frames());
    let a = a.min(b);
    SmplxClip {
        fps: clip.fps,
        poses: clip.poses[a * POSE_VALUES..b * POSE_VALUES].to_vec(),
        trans: clip.trans[a * 3..b * 3].to_vec(),
        betas: clip.betas.clone(),
        flat_hand_mean: clip.flat_hand_mean,
        text: clip.text.clone(),
    }
}

fn join(parts: &[SmplxClip]) -> SmplxClip {
    let mut out = parts[0].clone();
    for p in &parts[1..] {
        out.poses.extend_from_slice(&p.poses);
        out.trans.extend_from_slice(&p.trans);
    }
    out
}

/// Resamples a clip to `frames` frames at the same fps, as pose-format's `interpolate` does:
/// old steps `linspace(0, 1, n)`, new steps `linspace(0, 1, frames)`, each new frame between its
/// two neighbours (rotations by slerp, translation linearly).
pub fn resample(clip: &SmplxClip, frames: usize) -> SmplxClip {
    let n = clip.frames();
    let frames = frames.max(1);
    let mut out = clip.clone();
    out.poses = Vec::with_capacity(frames * POSE_VALUES);
    out.trans = Vec::with_capacity(frames * 3);
    for k in 0..frames {
        let s = if frames > 1 {
            k as f64 / (frames - 1) as f64
        } else {
            0.0
        };
        let x = s * (n.max(1) - 1) as f64;
        let i = (x.floor() as usize).min(n.saturating_sub(2));
        let t = if n > 1 { x - i as f64 } else { 0.0 };
        let (pa, pb) = (clip.pose(i), clip.pose((i + 1).min(n - 1)));
        for j in 0..POSE_VALUES / 3 {
            let v = slerp_vec(&joint(pa, j), &joint(pb, j), t);
            out.poses.extend_from_slice(v.as_slice());
        }
        for c in 0..3 {
            let a = clip.trans[3 * i + c];
            let b = clip.trans[3 * (i + 1).min(n - 1) + c];
            out.trans.push(a + (b - a) * t);
        }
    }
    out
}

/// Speeds a clip up to at most `max_seconds` (resampled to round(max·fps) frames, fps kept);
/// shorter clips, and clips of fewer than 2 frames, are returned unchanged.
pub fn cap_duration(clip: &SmplxClip, max_seconds: f64) -> SmplxClip {
    let max_frames = (max_seconds * clip.fps).round() as usize;
    if clip.frames() <= max_frames || clip.frames() < 2 {
        return clip.clone();
    }
    resample(clip, max_frames)
}

/// The elbow heuristic of spoken-to-signed in SMPL-X's y-up frame: per hand, the frames where
/// the wrist is above the elbow, widened by 5 frames each way; the union over both hands; the
/// whole clip when neither hand is ever raised.
pub fn active_span(clip: &SmplxClip, skeleton: &HumanSkeleton) -> Result<(usize, usize), Error> {
    let n = clip.frames();
    let mut starts = Vec::new();
    let mut ends = Vec::new();
    let mut joints = vec![signbot::spatial::Se3::identity(); 55];
    let mut active = [vec![false; n], vec![false; n]];
    for f in 0..n {
        let t = &clip.trans[3 * f..3 * f + 3];
        skeleton.forward_into(clip.pose(f), [t[0], t[1], t[2]], &mut joints)?;
        for (a, (wrist, elbow)) in active.iter_mut().zip([(20, 18), (21, 19)]) {
            a[f] = joints[wrist].translation.y > joints[elbow].translation.y;
        }
    }
    for a in &active {
        if let (Some(first), Some(last)) = (a.iter().position(|&x| x), a.iter().rposition(|&x| x)) {
            starts.push(first.saturating_sub(5));
            ends.push((last + 1 + 5).min(n));
        }
    }
    match (starts.iter().min(), ends.iter().max()) {
        (Some(&a), Some(&b)) => Ok((a, b)),
        _ => Ok((0, n)),
    }
}

/// Trims a sign to its span and caps its duration, keeping the onset (frames before the span)
/// and the offset (frames after it) at normal speed when asked.
pub fn process_sign(
    clip: &SmplxClip,
    keep_onset: bool,
    keep_offset: bool,
    max_seconds: Option<f64>,
    span: (usize, usize),
) -> SmplxClip {
    let n = clip.frames();
    let (mut first, mut last) = (span.0.min(n), span.1.min(n));
    if first >= last {
        (first, last) = (0, n);
    }
    let mut parts = Vec::new();
    if keep_onset && first > 0 {
        parts.push(slice(clip, 0, first));
    }
    let sign = slice(clip, first, last);
    parts.push(match max_seconds {
        Some(m) => cap_duration(&sign, m),
        None => sign,
    });
    if keep_offset && last < n {
        parts.push(slice(clip, last, n));
    }
    join(&parts)
}

/// The seam windows of two signs: ⌈min(window·fps, window·len)⌉ frames at the end of the first
/// and at the start of the second.
pub fn connection_windows(len1: usize, len2: usize, fps: f64, window: f64) -> (usize, usize) {
    let w = |len: usize| {
        ((window * fps).min(window * len as f64).ceil() as usize).clamp(1.min(len), len)
    };
    (w(len1), w(len2))
}

/// The best connection point of two keypoint sequences (frames × points): the pair (i in the
/// last window of `a`, j in the first window of `b`) with the smallest root-mean-square point
/// distance, the first in row-major order on ties (numpy's `argmin`). Returns `(i, j)` as
/// frame indices of `a` and `b`.
pub fn best_connection_point(
    a: &[Vec<Vector3<f64>>],
    b: &[Vec<Vector3<f64>>],
    fps: f64,
    window: f64,
) -> (usize, usize) {
    let (w1, w2) = connection_windows(a.len(), b.len(), fps, window);
    let start = a.len() - w1;
    let mut best = (start, 0, f64::INFINITY);
    for (i, ai) in a.iter().enumerate().skip(start) {
        for (j, bj) in b.iter().enumerate().take(w2) {
            let p = ai.len().min(bj.len());
            if p == 0 {
                continue;
            }
            let sq: f64 = ai.iter().zip(bj).map(|(x, y)| (x - y).norm_squared()).sum();
            let d = (sq / p as f64).sqrt();
            if d < best.2 {
                best = (i, j, d);
            }
        }
    }
    (best.0, best.1)
}

/// Seam keypoints of every frame: shoulders, elbows, wrists, hips and both hands' 21 keypoints
/// (the body points alone for mean-relative hands on a skeleton without the SMPL-X hand mean),
/// normalised as spoken-to-signed normalises poses (minus the mean shoulder midpoint, divided by
/// the mean shoulder width, both over the clip).
fn seam_points(
    clip: &SmplxClip,
    skeleton: &HumanSkeleton,
) -> Result<Vec<Vec<Vector3<f64>>>, Error> {
    use signbot::side::Side;
    let n = clip.frames();
    let mut joints = vec![signbot::spatial::Se3::identity(); 55];
    let mut raw = Vec::with_capacity(n);
    let (mut mid, mut width) = (Vector3::zeros(), 0.0);
    for f in 0..n {
        let t = &clip.trans[3 * f..3 * f + 3];
        let t = [t[0], t[1], t[2]];
        skeleton.forward_into(clip.pose(f), t, &mut joints)?;
        let mut pts: Vec<Vector3<f64>> = [16, 17, 18, 19, 20, 21, 1, 2]
            .iter()
            .map(|&j| joints[j].translation)
            .collect();
        for side in [Side::Left, Side::Right] {
            let hand = if clip.flat_hand_mean {
                Some(skeleton.hand_keypoints_from(&joints, side))
            } else if skeleton.hands_mean().is_some() {
                Some(skeleton.hand_keypoints(clip.pose(f), t, side, false)?)
            } else {
                // Mean-relative hands without the model's mean: the seam uses the body points.
                None
            };
            for k in hand.into_iter().flatten() {
                pts.push(Vector3::from(k));
            }
        }
        mid += 0.5 * (pts[0] + pts[1]);
        width += (pts[0] - pts[1]).norm();
        raw.push(pts);
    }
    let mid = mid / n as f64;
    let width = (width / n as f64).max(1e-9);
    for pts in &mut raw {
        for p in pts.iter_mut() {
            *p = (*p - mid) / width;
        }
    }
    Ok(raw)
}

/// Stitches signs into one clip (see the module docs). All clips must share the hand-mean
/// convention; clips at another frame rate are resampled to the first clip's.
// The steps of the module docs' table (trim, cap, connection points, gaps) over shared clip state.
#[allow(clippy::too_many_lines)]
pub fn stitch(
    signs: &[StitchSign],
    skeleton: &HumanSkeleton,
    options: &StitchOptions,
) -> Result<Stitched, Error> {
    let Some(first) = signs.first() else {
        return Err(Error::InvalidClip {
            detail: "nothing to stitch".into(),
        });
    };
    for (what, v, ok) in [
        (
            "gap_seconds",
            options.gap_seconds,
            options.gap_seconds >= 0.0 && options.gap_seconds < 2.0,
        ),
        (
            "window",
            options.window,
            options.window > 0.0 && options.window <= 1.0,
        ),
    ] {
        if !(v.is_finite() && ok) {
            return Err(Error::InvalidOption {
                option: what,
                detail: format!("{v} is out of range"),
            });
        }
    }
    let fps = first.clip.fps;
    let mut clips = Vec::with_capacity(signs.len());
    for (k, s) in signs.iter().enumerate() {
        s.clip.validate().map_err(|e| Error::InvalidClip {
            detail: format!("sign {k}: {e}"),
        })?;
        if s.clip.flat_hand_mean != first.clip.flat_hand_mean {
            return Err(Error::InvalidClip {
                detail: format!(
                    "sign {k}: flat_hand_mean = {} but the first sign has {}; hand poses of \
                     both conventions cannot be stitched",
                    s.clip.flat_hand_mean, first.clip.flat_hand_mean
                ),
            });
        }
        let mut clip = s.clip.clone();
        let mut span = s.span;
        if (clip.fps - fps).abs() > 1e-9 {
            let frames = ((clip.frames() as f64) * fps / clip.fps).round().max(1.0) as usize;
            let scale = frames as f64 / clip.frames() as f64;
            span = span.map(|(a, b)| {
                (
                    (a as f64 * scale).round() as usize,
                    (b as f64 * scale).round() as usize,
                )
            });
            clip = resample(&clip, frames);
            clip.fps = fps;
        }
        // Re-centre the root translation on the first sign's.
        clips.push((clip, span, s.cap));
    }
    let mean_trans = |c: &SmplxClip| {
        let n = c.frames() as f64;
        let mut m = [0.0; 3];
        for f in 0..c.frames() {
            for (i, mi) in m.iter_mut().enumerate() {
                *mi += c.trans[3 * f + i] / n;
            }
        }
        m
    };
    let reference = mean_trans(&clips[0].0);
    let last = clips.len() - 1;
    let mut processed = Vec::with_capacity(clips.len());
    for (k, (clip, span, cap)) in clips.iter().enumerate() {
        let m = mean_trans(clip);
        let mut clip = clip.clone();
        for f in 0..clip.frames() {
            for i in 0..3 {
                clip.trans[3 * f + i] += reference[i] - m[i];
            }
        }
        let max = if *cap { options.max_sign_seconds } else { None };
        let clip = if options.trim {
            let span = match span {
                Some(s) => *s,
                None => active_span(&clip, skeleton)?,
            };
            process_sign(&clip, k == 0, k == last, max, span)
        } else {
            match max {
                Some(m) => cap_duration(&clip, m),
                None => clip,
            }
        };
        processed.push(clip);
    }
    // Seams.
    let points: Vec<_> = processed
        .iter()
        .map(|c| seam_points(c, skeleton))
        .collect::<Result<_, _>>()?;
    let mut ranges = Vec::with_capacity(processed.len());
    let mut start = 0;
    for k in 0..processed.len() {
        let len = processed[k].frames();
        let (end, next) = if k < last {
            let (i, j) = best_connection_point(&points[k], &points[k + 1], fps, options.window);
            (i, j)
        } else {
            (len, 0)
        };
        // spoken-to-signed slices [start, end); keep at least one frame of a tiny sign.
        let end = end.max(start + 1).min(len);
        let start_k = start.min(end - 1);
        ranges.push((start_k, end));
        start = next;
    }
    let gap = (options.gap_seconds * fps) as usize;
    let mut out = processed[0].clone();
    out.poses.clear();
    out.trans.clear();
    out.text = None;
    let mut segments = Vec::with_capacity(processed.len());
    for (k, (a, b)) in ranges.iter().enumerate() {
        let c = &processed[k];
        if k > 0 && gap > 0 {
            let prev_pose = out.poses[out.poses.len() - POSE_VALUES..].to_vec();
            let prev_trans = out.trans[out.trans.len() - 3..].to_vec();
            let next_pose = c.pose(*a);
            let next_trans = &c.trans[3 * a..3 * a + 3];
            let mut buf = vec![0.0; POSE_VALUES];
            for g in 0..gap {
                let t = (g + 1) as f64 / (gap + 1) as f64;
                for j in 0..POSE_VALUES / 3 {
                    set_joint(
                        &mut buf,
                        j,
                        &slerp_vec(&joint(&prev_pose, j), &joint(next_pose, j), t),
                    );
                }
                out.poses.extend_from_slice(&buf);
                for i in 0..3 {
                    out.trans
                        .push(prev_trans[i] + (next_trans[i] - prev_trans[i]) * t);
                }
            }
        }
        let s0 = out.frames();
        out.poses
            .extend_from_slice(&c.poses[a * POSE_VALUES..b * POSE_VALUES]);
        out.trans.extend_from_slice(&c.trans[a * 3..b * 3]);
        segments.push((s0, out.frames()));
    }
    if let Some(cutoff) = options.cutoff_hz {
        smooth(&mut out, cutoff, options.order)?;
    }
    Ok(Stitched {
        clip: out,
        segments,
    })
}

/// The joints not smoothed: jaw and eyes (the face, as spoken-to-signed leaves the face alone).
const FACE_JOINTS: [usize; 3] = [22, 23, 24];

/// Low-pass filters a clip in place: unit quaternions of every joint but the face (sign-aligned
/// over time, renormalised) and the root translation.
pub fn smooth(clip: &mut SmplxClip, cutoff_hz: f64, order: usize) -> Result<(), Error> {
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && (1..=8).contains(&order)) {
        return Err(Error::InvalidOption {
            option: "cutoff_hz",
            detail: format!("cut-off {cutoff_hz} Hz, order {order}"),
        });
    }
    let n = clip.frames();
    let wn = (cutoff_hz / (clip.fps / 2.0)).clamp(1e-3, 0.99);
    let (b, a) = butter_lowpass(order, wn);
    let filter = |x: &[f64]| -> Vec<f64> {
        if n <= 3 * a.len().max(b.len()) {
            savgol_3_1(x)
        } else {
            filtfilt(&b, &a, x)
        }
    };
    if n < 3 {
        return Ok(());
    }
    for j in 0..POSE_VALUES / 3 {
        if FACE_JOINTS.contains(&j) {
            continue;
        }
        let mut q: Vec<[f64; 4]> = Vec::with_capacity(n);
        for f in 0..n {
            let u = UnitQuaternion::from_scaled_axis(joint(clip.pose(f), j));
            let mut c = [u.w, u.i, u.j, u.k];
            if let Some(p) = q.last() {
                if c.iter().zip(p).map(|(x, y)| x * y).sum::<f64>() < 0.0 {
                    c = c.map(|x| -x);
                }
            }
            q.push(c);
        }
        let cols: Vec<Vec<f64>> = (0..4)
            .map(|c| filter(&q.iter().map(|v| v[c]).collect::<Vec<_>>()))
            .collect();
        for (f, (((w, x), y), z)) in cols[0]
            .iter()
            .zip(&cols[1])
            .zip(&cols[2])
            .zip(&cols[3])
            .enumerate()
        {
            let quat = nalgebra::Quaternion::new(*w, *x, *y, *z);
            let v = UnitQuaternion::from_quaternion(quat).scaled_axis();
            let start = f * POSE_VALUES + 3 * j;
            clip.poses[start..start + 3].copy_from_slice(v.as_slice());
        }
    }
    for c in 0..3 {
        let col: Vec<f64> = (0..n).map(|f| clip.trans[3 * f + c]).collect();
        for (f, v) in filter(&col).into_iter().enumerate() {
            clip.trans[3 * f + c] = v;
        }
    }
    let _ = Vector3::<f64>::zeros();
    Ok(())
}

fn poly(roots: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c
}

/// A digital Butterworth low-pass filter as `scipy.signal.butter(order, wn)` designs it: the
/// analog prototype's poles, pre-warped (fs = 2), the bilinear transform, then `(b, a)` with
/// `a[0] = 1`. `wn` is the cut-off over the Nyquist frequency, in (0, 1).
pub fn butter_lowpass(order: usize, wn: f64) -> (Vec<f64>, Vec<f64>) {
    let n = order as f64;
    let poles: Vec<Complex<f64>> = (0..order)
        .map(|k| {
            let m = -(order as f64) + 1.0 + 2.0 * k as f64;
            -Complex::new(0.0, std::f64::consts::PI * m / (2.0 * n)).exp()
        })
        .collect();
    let fs = 2.0;
    let warped = 2.0 * fs * (std::f64::consts::PI * wn / fs).tan();
    let p: Vec<Complex<f64>> = poles.iter().map(|p| p * warped).collect();
    let k = warped.powi(order as i32);
    let fs2 = Complex::new(2.0 * fs, 0.0);
    let pz: Vec<Complex<f64>> = p.iter().map(|p| (fs2 + p) / (fs2 - p)).collect();
    let zz = vec![Complex::new(-1.0, 0.0); order];
    let denom: Complex<f64> = p.iter().map(|p| fs2 - p).product();
    let kz = k * (Complex::new(1.0, 0.0) / denom).re;
    let b: Vec<f64> = poly(&zz).iter().map(|c| c.re * kz).collect();
    let a: Vec<f64> = poly(&pz).iter().map(|c| c.re).collect();
    (b, a)
}

/// `scipy.signal.lfilter` (direct form II transposed) with initial state `zi`.
fn lfilter(b: &[f64], a: &[f64], x: &[f64], zi: &[f64]) -> Vec<f64> {
    let m = a.len().max(b.len());
    let mut z = zi.to_vec();
    z.resize(m - 1, 0.0);
    let bb = |i: usize| b.get(i).copied().unwrap_or(0.0) / a[0];
    let aa = |i: usize| a.get(i).copied().unwrap_or(0.0) / a[0];
    let mut y = Vec::with_capacity(x.len());
    for &xn in x {
        let yn = bb(0) * xn + z.first().copied().unwrap_or(0.0);
        for i in 0..m - 1 {
            let next = if i + 1 < m - 1 { z[i + 1] } else { 0.0 };
            z[i] = bb(i + 1) * xn + next - aa(i + 1) * yn;
        }
        y.push(yn);
    }
    y
}

/// `scipy.signal.lfilter_zi`: the steady-state initial conditions for a unit step.
fn lfilter_zi(b: &[f64], a: &[f64]) -> Vec<f64> {
    let m = a.len().max(b.len());
    let mut aa = a.to_vec();
    aa.resize(m, 0.0);
    let mut bb = b.to_vec();
    bb.resize(m, 0.0);
    let a0 = aa[0];
    for v in aa.iter_mut() {
        *v /= a0;
    }
    for v in bb.iter_mut() {
        *v /= a0;
    }
    let k = m - 1;
    // I − companion(a)ᵀ; companion's first row is −a[1:], ones on the subdiagonal.
    let mut mat = nalgebra::DMatrix::<f64>::identity(k, k);
    for i in 0..k {
        mat[(i, 0)] += aa[i + 1];
        if i + 1 < k {
            mat[(i, i + 1)] -= 1.0;
        }
    }
    let rhs = nalgebra::DVector::from_iterator(k, (0..k).map(|i| bb[i + 1] - aa[i + 1] * bb[0]));
    mat.lu()
        .solve(&rhs)
        .map(|v| v.iter().copied().collect())
        .unwrap_or_else(|| vec![0.0; k])
}

/// `scipy.signal.filtfilt(b, a, x)` with its defaults: odd extension by 3·max(len(a), len(b))
/// samples, forward then backward `lfilter` started from `lfilter_zi` scaled by the first
/// sample. `x` must be longer than the padding.
pub fn filtfilt(b: &[f64], a: &[f64], x: &[f64]) -> Vec<f64> {
    let pad = 3 * a.len().max(b.len());
    let n = x.len();
    assert!(n > pad, "filtfilt needs more than {pad} samples, got {n}");
    let mut ext = Vec::with_capacity(n + 2 * pad);
    for i in (1..=pad).rev() {
        ext.push(2.0 * x[0] - x[i]);
    }
    ext.extend_from_slice(x);
    for i in 1..=pad {
        ext.push(2.0 * x[n - 1] - x[n - 1 - i]);
    }
    let zi = lfilter_zi(b, a);
    let z0: Vec<f64> = zi.iter().map(|z| z * ext[0]).collect();
    let mut y = lfilter(b, a, &ext, &z0);
    y.reverse();
    let z1: Vec<f64> = zi.iter().map(|z| z * y[0]).collect();
    let mut y = lfilter(b, a, &y, &z1);
    y.reverse();
    y[pad..pad + n].to_vec()
}

/// `scipy.signal.savgol_filter(x, 3, 1)` (mode `interp`): a 3-point moving average inside, the
/// line through the first (last) three samples at the ends. Fewer than 3 samples are returned
/// as they are.
pub fn savgol_3_1(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 3 {
        return x.to_vec();
    }
    let mut y = vec![0.0; n];
    for i in 1..n - 1 {
        y[i] = (x[i - 1] + x[i] + x[i + 1]) / 3.0;
    }
    y[0] = (5.0 * x[0] + 2.0 * x[1] - x[2]) / 6.0;
    y[n - 1] = (5.0 * x[n - 1] + 2.0 * x[n - 2] - x[n - 3]) / 6.0;
    y
}
