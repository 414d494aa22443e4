//! DTW-JPE and DTW-PA-JPE, as SOKE's evaluation code (`mGPT/metrics/dtw.py`, `t2m.py`) defines
//! them.
//!
//! # Per-frame cost
//! Between a predicted frame X (J × 3) and a reference frame Y (J × 3), on a joint subset W:
//!
//! * **PA** (DTW-PA-JPE, [`Alignment::Procrustes`]): X' = c·R·X + t, the Umeyama similarity
//!   transform ([`umeyama`]) fitted on **all** joints of the frame;
//! * **translation** (DTW-JPE, [`Alignment::Translation`]): X' = X − X\[a\] + Y\[a\] with a = 0
//!   (the pelvis for the body, the wrist for a hand);
//! * cost = mean over j ∈ W of ‖X'_j − Y_j‖₂ (the subset is taken after the alignment).
//!
//! # DTW
//! Classic DTW over the two sequences (lengths n, m): D\[0,0\] = 0, D\[i,0\] = D\[0,j\] = ∞,
//! D\[i,j\] = cost(i, j) + min(D\[i−1,j−1\], D\[i−1,j\], D\[i,j−1\]); the metric is **D\[n,m\]**,
//! the cost accumulated along the optimal path (no length normalisation, no window, unit
//! weights; metres summed along the path). A dataset's value is the mean over its sequences.
//! [`Dtw`] also gives the path and the normalised variants (per path step, per frame) for
//! comparison with other definitions.
//!
//! SOKE's released evaluation calls the translation alignment for body and hands but stores the
//! result under `*_DTW_MPJPE_PA_*`; its own comment says `align_idx = 0` is DTW-JPE and
//! `align_idx = None` (Procrustes) is DTW-PA-JPE. Here each is named for what it computes.
//!
//! # SMPL-X clips
//! [`smplx_keypoints`] evaluates a clip with the SDK's forward kinematics
//! ([`HumanSkeleton`], joints only, the same skeleton for both clips):
//!
//! * [`SmplxPart::Body`]: the 55 SMPL-X joints; the error is taken on SOKE's skeletal body joints
//!   [`SOKE_BODY_JOINTS`] (neck, shoulders, elbows, wrists), the alignment joint is the pelvis.
//!   SOKE's body set also has 5 face landmarks (smplx joints 55–59: nose, eyes, ears), which are
//!   mesh vertices; joints-only kinematics has no mesh, so they are left out.
//! * [`SmplxPart::LeftHand`], [`SmplxPart::RightHand`]: the 21 hand keypoints (MediaPipe order,
//!   wrist first; fingertips from the skeleton's tip model, not mesh vertices), all 21 evaluated,
//!   aligned at the wrist.
//!
//! With [`SmplxKeypointOptions::soke_decoding`] (the default) the root orientation, root
//! translation and body joints 1–11 (hips, spine, legs) are set to zero in both clips first, as
//! SOKE's decoder does (its motion features leave them out), so only the upper body enters.

use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

use super::MetricsError;
use signbot_core::motion::skeleton::{HumanSkeleton, HAND_KEYPOINT_COUNT};
use signbot_core::motion::smplx::{JOINT_COUNT, JOINT_NAMES};
use signbot_core::motion::{RobotReference, SmplxClip, POSE_VALUES};
use signbot_core::side::Side;

/// SOKE's skeletal body joints (SMPL-X indices): neck, left/right shoulder, elbow, wrist.
pub const SOKE_BODY_JOINTS: [usize; 7] = [12, 16, 17, 18, 19, 20, 21];

/// Names of the 21 hand keypoints (MediaPipe order).
pub const HAND_KEYPOINT_NAMES: [&str; HAND_KEYPOINT_COUNT] = [
    "wrist",
    "thumb_cmc",
    "thumb_mcp",
    "thumb_ip",
    "thumb_tip",
    "index_mcp",
    "index_pip",
    "index_dip",
    "index_tip",
    "middle_mcp",
    "middle_pip",
    "middle_dip",
    "middle_tip",
    "ring_mcp",
    "ring_pip",
    "ring_dip",
    "ring_tip",
    "pinky_mcp",
    "pinky_pip",
    "pinky_dip",
    "pinky_tip",
];

/// A sequence of 3-D keypoint frames, every frame with the same number of joints, all finite.
#[derive(Debug, Clone, PartialEq)]
pub struct KeypointSeq {
    joints: usize,
    points: Vec<Vector3<f64>>,
}

impl KeypointSeq {
    /// A sequence from `frames × joints` points, frame by frame.
    ///
    /// # Example
    /// ```
    /// use nalgebra::Vector3;
    /// use signbot_metrics::motion::KeypointSeq;
    /// let s = KeypointSeq::new(2, vec![Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()])
    ///     .unwrap();
    /// assert_eq!((s.frames(), s.joints()), (2, 2));
    /// assert!(KeypointSeq::new(3, vec![Vector3::zeros(); 4]).is_err());
    /// ```
    pub fn new(joints: usize, points: Vec<Vector3<f64>>) -> Result<Self, MetricsError> {
        if joints == 0 || !points.len().is_multiple_of(joints) {
            return Err(MetricsError::Shape {
                points: points.len(),
                joints,
            });
        }
        if points.is_empty() {
            return Err(MetricsError::NoFrames {
                what: "keypoint sequence".into(),
            });
        }
        if let Some(i) = points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(MetricsError::NonFinite {
                what: "keypoint sequence".into(),
                frame: i / joints,
                joint: i % joints,
            });
        }
        Ok(Self { joints, points })
    }

    /// A sequence from per-frame lists of `[x, y, z]`; every frame must have as many joints as
    /// the first.
    pub fn from_frames(frames: &[Vec<[f64; 3]>]) -> Result<Self, MetricsError> {
        let joints = frames.first().map_or(0, Vec::len);
        for (i, f) in frames.iter().enumerate() {
            if f.len() != joints {
                return Err(MetricsError::JointCount {
                    what: format!("frame {i}"),
                    got: f.len(),
                    expected: joints,
                });
            }
        }
        if frames.is_empty() {
            return Err(MetricsError::NoFrames {
                what: "keypoint sequence".into(),
            });
        }
        let points = frames
            .iter()
            .flatten()
            .map(|p| Vector3::new(p[0], p[1], p[2]))
            .collect();
        Self::new(joints, points)
    }

    /// A sequence from `frames × joints × 3` values, row-major.
    pub fn from_flat(joints: usize, values: &[f64]) -> Result<Self, MetricsError> {
        if !values.len().is_multiple_of(3) {
            return Err(MetricsError::Shape {
                points: values.len() / 3,
                joints,
            });
        }
        let points = values
            .chunks_exact(3)
            .map(|c| Vector3::new(c[0], c[1], c[2]))
            .collect();
        Self::new(joints, points)
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.points.len() / self.joints
    }

    /// Joints per frame.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// The joints of one frame.
    ///
    /// # Panics
    /// If `frame >= self.frames()`.
    pub fn frame(&self, frame: usize) -> &[Vector3<f64>] {
        &self.points[frame * self.joints..(frame + 1) * self.joints]
    }
}

/// A similarity transform x ↦ c·R·x + t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    /// Scale c.
    pub scale: f64,
    /// Rotation R (proper: det = +1).
    pub rotation: Matrix3<f64>,
    /// Translation t.
    pub translation: Vector3<f64>,
}

impl Similarity {
    /// Applies the transform to a point.
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.scale * (self.rotation * p) + self.translation
    }
}

/// The similarity transform that best maps the points `x` onto `y` in the least-squares sense
/// (Umeyama 1991, as SOKE computes it): μ_X, μ_Y centroids; H = (X − μ_X)ᵀ(Y − μ_Y)/n;
/// SVD H = U S Vᵀ; R = V Uᵀ, and if det R < 0 the smallest singular value and its row of Vᵀ are
/// negated and R recomputed; c = Σ S / Σ_axes var(X); t = μ_Y − c R μ_X.
///
/// # Example
/// ```
/// use nalgebra::{Rotation3, Vector3};
/// use signbot_metrics::motion::umeyama;
/// let x = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 2.0, 0.0),
///          Vector3::new(0.0, 0.0, 3.0)];
/// let r = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
/// let y: Vec<_> = x.iter().map(|p| 2.5 * (r * p) + Vector3::new(1.0, -2.0, 0.5)).collect();
/// let s = umeyama(&x, &y).unwrap();
/// assert!((s.scale - 2.5).abs() < 1e-12);
/// assert!((s.rotation - r.matrix()).norm() < 1e-12);
/// ```
pub fn umeyama(x: &[Vector3<f64>], y: &[Vector3<f64>]) -> Result<Similarity, MetricsError> {
    if x.len() != y.len() {
        return Err(MetricsError::JointCount {
            what: "target points".into(),
            got: y.len(),
            expected: x.len(),
        });
    }
    let n = x.len() as f64;
    if x.is_empty() {
        return Err(MetricsError::Degenerate {
            what: "an empty point set".into(),
        });
    }
    let mu_x = x.iter().sum::<Vector3<f64>>() / n;
    let mu_y = y.iter().sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    let mut var_x = 0.0;
    for (p, q) in x.iter().zip(y) {
        let (dp, dq) = (p - mu_x, q - mu_y);
        h += dp * dq.transpose();
        var_x += dp.norm_squared();
    }
    h /= n;
    var_x /= n;
    if var_x <= 0.0 || !var_x.is_finite() {
        return Err(MetricsError::Degenerate {
            what: "the source points (all coincide)".into(),
        });
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(mut v_t)) = (svd.u, svd.v_t) else {
        unreachable!("both factors were requested");
    };
    let mut s = svd.singular_values;
    let mut r = v_t.transpose() * u.transpose();
    if r.determinant() < 0.0 {
        // nalgebra does not promise an order: flip the smallest singular value (numpy's last).
        let k = s.imin();
        s[k] = -s[k];
        for c in 0..3 {
            v_t[(k, c)] = -v_t[(k, c)];
        }
        r = v_t.transpose() * u.transpose();
    }
    let scale = s.sum() / var_x;
    Ok(Similarity {
        scale,
        rotation: r,
        translation: mu_y - scale * (r * mu_x),
    })
}

/// How a predicted frame is aligned to the reference frame before the joint errors are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Alignment {
    /// None (raw positions).
    None,
    /// Translate the prediction so that `joint` coincides (DTW-JPE: joint 0).
    Translation {
        /// The alignment joint.
        joint: usize,
    },
    /// Umeyama similarity fitted on all joints (DTW-PA-JPE).
    Procrustes,
}

/// Mean joint position error of one frame pair after `alignment`, over `subset` (all joints when
/// `None`).
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use signbot_metrics::motion::{frame_error, Alignment};
/// let y = [Vector3::zeros(), Vector3::x(), Vector3::y()];
/// let x: Vec<_> = y.iter().map(|p| p + Vector3::new(0.5, 0.0, 0.0)).collect();
/// assert!((frame_error(&x, &y, Alignment::None, None).unwrap() - 0.5).abs() < 1e-15);
/// assert!(frame_error(&x, &y, Alignment::Translation { joint: 0 }, None).unwrap() < 1e-15);
/// ```
pub fn frame_error(
    x: &[Vector3<f64>],
    y: &[Vector3<f64>],
    alignment: Alignment,
    subset: Option<&[usize]>,
) -> Result<f64, MetricsError> {
    if x.len() != y.len() {
        return Err(MetricsError::JointCount {
            what: "reference frame".into(),
            got: y.len(),
            expected: x.len(),
        });
    }
    check_subset(subset, x.len())?;
    check_alignment(alignment, x.len())?;
    frame_error_unchecked(x, y, alignment, subset)
}

fn frame_error_unchecked(
    x: &[Vector3<f64>],
    y: &[Vector3<f64>],
    alignment: Alignment,
    subset: Option<&[usize]>,
) -> Result<f64, MetricsError> {
    let similarity = match alignment {
        Alignment::Procrustes => Some(umeyama(x, y)?),
        _ => None,
    };
    let aligned = |j: usize| -> Vector3<f64> {
        match alignment {
            Alignment::None => x[j],
            Alignment::Translation { joint } => x[j] - x[joint] + y[joint],
            Alignment::Procrustes => similarity.as_ref().map_or(x[j], |s| s.apply(&x[j])),
        }
    };
    let error = |j: usize| (aligned(j) - y[j]).norm();
    Ok(match subset {
        None => (0..x.len()).map(error).sum::<f64>() / x.len() as f64,
        Some(w) => w.iter().map(|&j| error(j)).sum::<f64>() / w.len() as f64,
    })
}

fn check_subset(subset: Option<&[usize]>, joints: usize) -> Result<(), MetricsError> {
    if let Some(w) = subset {
        if w.is_empty() {
            return Err(MetricsError::EmptySubset);
        }
        if let Some(&j) = w.iter().find(|&&j| j >= joints) {
            return Err(MetricsError::JointOutOfRange { joint: j, joints });
        }
    }
    Ok(())
}

fn check_alignment(alignment: Alignment, joints: usize) -> Result<(), MetricsError> {
    match alignment {
        Alignment::Translation { joint } if joint >= joints => {
            Err(MetricsError::JointOutOfRange { joint, joints })
        }
        _ => Ok(()),
    }
}

/// Bound on the frame pairs one DTW compares (n × m): 4 million, about 2,000 × 2,000 frames
/// (67 s at 30 fps). Time and memory grow as n × m (a per-frame alignment and error per pair, one
/// f64 per pair: the accumulated cost the path is traced back through); past it [`dtw`] and [`dtw_error`] refuse with [`MetricsError::TooLong`]
/// before computing anything.
pub const MAX_DTW_CELLS: usize = 4_000_000;

/// The side of the largest square DTW within [`MAX_DTW_CELLS`], for messages.
pub const MAX_DTW_SIDE: usize = 2_000;

fn check_dtw_size(n: usize, m: usize) -> Result<(), MetricsError> {
    if n.checked_mul(m).is_none_or(|cells| cells > MAX_DTW_CELLS) {
        return Err(MetricsError::TooLong {
            pred_frames: n,
            ref_frames: m,
        });
    }
    Ok(())
}

/// The result of DTW: the accumulated cost D\[n,m\] and the optimal path.
#[derive(Debug, Clone, PartialEq)]
pub struct Dtw {
    /// D\[n,m\]: the cost summed along the optimal path (SOKE's value).
    pub accumulated_cost: f64,
    /// The optimal path, (prediction frame, reference frame) from (0, 0) to (n−1, m−1). Where
    /// several paths are optimal, the backtrack prefers the diagonal step, then a step back in
    /// the prediction.
    pub path: Vec<(usize, usize)>,
    /// n.
    pub pred_frames: usize,
    /// m.
    pub ref_frames: usize,
}

impl Dtw {
    /// Steps on the optimal path (both ends included).
    pub fn path_len(&self) -> usize {
        self.path.len()
    }

    /// The accumulated cost divided by the path length.
    pub fn mean_over_path(&self) -> f64 {
        self.accumulated_cost / self.path.len() as f64
    }

    /// The accumulated cost divided by the reference length m.
    pub fn per_ref_frame(&self) -> f64 {
        self.accumulated_cost / self.ref_frames as f64
    }

    /// The accumulated cost divided by the prediction length n.
    pub fn per_pred_frame(&self) -> f64 {
        self.accumulated_cost / self.pred_frames as f64
    }
}

/// Classic DTW on an n × m cost (`cost(i, j)` for prediction frame i and reference frame j; must
/// be finite). Refused past [`MAX_DTW_CELLS`] frame pairs.
///
/// # Example
/// ```
/// use signbot_metrics::motion::dtw;
/// // A sequence against a copy with its middle frame held twice: zero cost, 4 path steps.
/// let a = [0.0_f64, 1.0, 2.0];
/// let b = [0.0, 1.0, 1.0, 2.0];
/// let d = dtw(a.len(), b.len(), |i, j| (a[i] - b[j]).abs()).unwrap();
/// assert_eq!(d.accumulated_cost, 0.0);
/// assert_eq!(d.path, vec![(0, 0), (1, 1), (1, 2), (2, 3)]);
/// ```
pub fn dtw(
    n: usize,
    m: usize,
    mut cost: impl FnMut(usize, usize) -> f64,
) -> Result<Dtw, MetricsError> {
    if n == 0 || m == 0 {
        return Err(MetricsError::NoFrames {
            what: if n == 0 { "prediction" } else { "reference" }.into(),
        });
    }
    check_dtw_size(n, m)?;
    let w = m + 1;
    let mut d = vec![f64::INFINITY; (n + 1) * w];
    d[0] = 0.0;
    for i in 1..=n {
        for j in 1..=m {
            let c = cost(i - 1, j - 1);
            if !c.is_finite() {
                return Err(MetricsError::NonFiniteCost {
                    pred_frame: i - 1,
                    ref_frame: j - 1,
                });
            }
            let best = d[(i - 1) * w + j - 1]
                .min(d[(i - 1) * w + j])
                .min(d[i * w + j - 1]);
            d[i * w + j] = c + best;
        }
    }
    let mut path = vec![(n - 1, m - 1)];
    let (mut i, mut j) = (n, m);
    while (i, j) != (1, 1) {
        let diag = d[(i - 1) * w + j - 1];
        let up = d[(i - 1) * w + j];
        let left = d[i * w + j - 1];
        if diag <= up && diag <= left {
            i -= 1;
            j -= 1;
        } else if up <= left {
            i -= 1;
        } else {
            j -= 1;
        }
        path.push((i - 1, j - 1));
    }
    path.reverse();
    Ok(Dtw {
        accumulated_cost: d[n * w + m],
        path,
        pred_frames: n,
        ref_frames: m,
    })
}

/// DTW of the per-frame aligned joint error between two keypoint sequences (see the
/// [module docs](self)).
pub fn dtw_error(
    pred: &KeypointSeq,
    reference: &KeypointSeq,
    alignment: Alignment,
    subset: Option<&[usize]>,
) -> Result<Dtw, MetricsError> {
    if pred.joints() != reference.joints() {
        return Err(MetricsError::JointCount {
            what: "the reference".into(),
            got: reference.joints(),
            expected: pred.joints(),
        });
    }
    check_subset(subset, pred.joints())?;
    check_alignment(alignment, pred.joints())?;
    let (n, m) = (pred.frames(), reference.frames());
    check_dtw_size(n, m)?;
    match alignment {
        Alignment::Procrustes => {
            let x = Centered::of(pred, true)?;
            let y = Centered::of(reference, false)?;
            let joints: Vec<usize> =
                subset.map_or_else(|| (0..pred.joints()).collect(), <[_]>::to_vec);
            dtw(n, m, |i, j| procrustes_error(&x, i, &y, j, &joints))
        }
        _ => {
            let root = match alignment {
                Alignment::Translation { joint } => Some(joint),
                _ => None,
            };
            let x = Relative::of(pred, root, subset);
            let y = Relative::of(reference, root, subset);
            dtw(n, m, |i, j| {
                let (a, b) = (x.frame(i), y.frame(j));
                a.iter().zip(b).map(|(p, q)| (p - q).norm()).sum::<f64>() / a.len() as f64
            })
        }
    }
}

/// The evaluated joints of every frame relative to the alignment joint (or as they are), for the
/// translation-aligned and unaligned costs: computed once per frame, not once per frame pair.
struct Relative {
    points: Vec<Vector3<f64>>,
    width: usize,
}

impl Relative {
    fn of(seq: &KeypointSeq, root: Option<usize>, subset: Option<&[usize]>) -> Self {
        let all: Vec<usize>;
        let joints = match subset {
            Some(w) => w,
            None => {
                all = (0..seq.joints()).collect();
                &all
            }
        };
        let mut points = Vec::with_capacity(seq.frames() * joints.len());
        for f in 0..seq.frames() {
            let x = seq.frame(f);
            let origin = root.map_or_else(Vector3::zeros, |r| x[r]);
            points.extend(joints.iter().map(|&j| x[j] - origin));
        }
        Self {
            points,
            width: joints.len(),
        }
    }

    fn frame(&self, f: usize) -> &[Vector3<f64>] {
        &self.points[f * self.width..(f + 1) * self.width]
    }
}

/// Every frame's joints about their centroid, and their variance: what the Umeyama fit of a
/// frame pair needs of each frame, computed once per frame.
struct Centered {
    points: Vec<Vector3<f64>>,
    variance: Vec<f64>,
    joints: usize,
}

impl Centered {
    /// `source`: the prediction, whose frames must be spread out (the fit's scale divides by
    /// their variance).
    fn of(seq: &KeypointSeq, source: bool) -> Result<Self, MetricsError> {
        let joints = seq.joints();
        let n = joints as f64;
        let mut points = Vec::with_capacity(seq.frames() * joints);
        let mut variance = Vec::with_capacity(seq.frames());
        for f in 0..seq.frames() {
            let x = seq.frame(f);
            let mu = x.iter().sum::<Vector3<f64>>() / n;
            let start = points.len();
            points.extend(x.iter().map(|p| p - mu));
            let var = points[start..]
                .iter()
                .map(|d| d.norm_squared())
                .sum::<f64>()
                / n;
            if source && (var <= 0.0 || !var.is_finite()) {
                // The scale needs spread-out source points; say which frame has none.
                return Err(MetricsError::Degenerate {
                    what: format!("prediction frame {f} (all joints coincide)"),
                });
            }
            variance.push(var);
        }
        Ok(Self {
            points,
            variance,
            joints,
        })
    }

    fn frame(&self, f: usize) -> &[Vector3<f64>] {
        &self.points[f * self.joints..(f + 1) * self.joints]
    }
}

/// [`frame_error`] with [`Alignment::Procrustes`] of prediction frame `i` and reference frame `j`
/// over `joints`, from their centered points: the same fit as [`umeyama`], its translation
/// folded into the centering.
fn procrustes_error(x: &Centered, i: usize, y: &Centered, j: usize, joints: &[usize]) -> f64 {
    let (dx, dy) = (x.frame(i), y.frame(j));
    let mut h = [[0.0; 3]; 3];
    for (p, q) in dx.iter().zip(dy) {
        for (r, row) in h.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v += p[r] * q[c];
            }
        }
    }
    let n = x.joints as f64;
    let h = Matrix3::from_fn(|r, c| h[r][c] / n);
    let bound = (x.variance[i] * y.variance[j]).sqrt();
    let (rotation, trace) = quaternion_fit(&h, bound).unwrap_or_else(|| svd_fit(&h));
    let scaled = rotation * (trace / x.variance[i]);
    joints
        .iter()
        .map(|&k| (scaled * dx[k] - dy[k]).norm())
        .sum::<f64>()
        / joints.len() as f64
}

/// [`umeyama`]'s rotation for the cross-covariance `h` = mean of dx dyᵀ, by its SVD, and the
/// largest trace of `rotation · h` over rotations (the singular values' sum, the smallest negated
/// for a reflection).
fn svd_fit(h: &Matrix3<f64>) -> (Matrix3<f64>, f64) {
    let svd = h.svd(true, true);
    let (Some(u), Some(mut v_t)) = (svd.u, svd.v_t) else {
        unreachable!("both factors were requested");
    };
    let mut s = svd.singular_values;
    let mut rotation = v_t.transpose() * u.transpose();
    if rotation.determinant() < 0.0 {
        let k = s.imin();
        s[k] = -s[k];
        for c in 0..3 {
            v_t[(k, c)] = -v_t[(k, c)];
        }
        rotation = v_t.transpose() * u.transpose();
    }
    (rotation, s.sum())
}

/// The same fit as [`svd_fit`] by Horn's quaternion method, several times faster: the largest
/// eigenvalue of Horn's 4 × 4 matrix (the largest trace of `rotation · h`) by Newton's method on
/// its characteristic polynomial from `bound` (≥ it: √(var x · var y)), its eigenvector (the
/// rotation's quaternion) from the adjugate of `K − λI`. `None` where the eigenvalue is not
/// well separated (the eigenvector is then ill-conditioned) or the fit degenerate: the SVD
/// decides those.
fn quaternion_fit(h: &Matrix3<f64>, bound: f64) -> Option<(Matrix3<f64>, f64)> {
    if !(bound.is_finite() && bound > 1e-150) {
        return None;
    }
    let k = horn_matrix(h);
    let k2 = k * k;
    // λ⁴ + c2 λ² + c1 λ + c0 (K is traceless): Newton's identities.
    let c2 = -0.5 * k2.trace();
    // tr K³ = Σ (K²)ᵢⱼ Kⱼᵢ, K symmetric.
    let c1 = -k2.dot(&k) / 3.0;
    let c0 = adjugate(&k).1;
    let mut lambda = bound * (1.0 + 1e-12);
    let mut converged = false;
    for _ in 0..100 {
        let l2 = lambda * lambda;
        let p = (l2 + c2) * l2 + c1 * lambda + c0;
        let dp = (4.0 * l2 + 2.0 * c2) * lambda + c1;
        if dp <= 0.0 {
            break;
        }
        let next = lambda - p / dp;
        if (lambda - next).abs() <= 1e-14 * bound {
            lambda = next;
            converged = true;
            break;
        }
        lambda = next;
    }
    if !converged {
        return None;
    }
    // The adjugate's columns are each the eigenvector times a factor: take the largest.
    let (adj, _) = adjugate(&(k - Matrix4::identity() * lambda));
    let best = adj
        .column_iter()
        .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))
        .map(|c| c.into_owned())
        .unwrap_or_else(Vector4::zeros);
    // Its size is the product of the gaps to the other eigenvalues (bound³ at most): a small one
    // is a near-repeated eigenvalue.
    let separated = best.norm() > 1e-3 * bound * bound * bound;
    if !separated {
        return None;
    }
    let q = best.normalize();
    Some((quaternion_rotation(&q), lambda))
}

/// Horn's symmetric matrix of the cross-covariance `h` (h\[a\]\[b\] = mean of dx_a dy_b): its
/// largest eigenvalue is the largest `trace(R h)` over rotations R, its eigenvector R's
/// quaternion (w, x, y, z).
fn horn_matrix(h: &Matrix3<f64>) -> Matrix4<f64> {
    let s = |a: usize, b: usize| h[(a, b)];
    let (xx, xy, xz) = (s(0, 0), s(0, 1), s(0, 2));
    let (yx, yy, yz) = (s(1, 0), s(1, 1), s(1, 2));
    let (zx, zy, zz) = (s(2, 0), s(2, 1), s(2, 2));
    Matrix4::new(
        xx + yy + zz,
        yz - zy,
        zx - xz,
        xy - yx,
        yz - zy,
        xx - yy - zz,
        xy + yx,
        zx + xz,
        zx - xz,
        xy + yx,
        -xx + yy - zz,
        yz + zy,
        xy - yx,
        zx + xz,
        yz + zy,
        -xx - yy + zz,
    )
}

/// The adjugate and the determinant of a 4 × 4 matrix, from its 2 × 2 minors (Laplace
/// expansion along the first two rows).
fn adjugate(m: &Matrix4<f64>) -> (Matrix4<f64>, f64) {
    let a = |r: usize, c: usize| m[(r, c)];
    let s0 = a(0, 0) * a(1, 1) - a(1, 0) * a(0, 1);
    let s1 = a(0, 0) * a(1, 2) - a(1, 0) * a(0, 2);
    let s2 = a(0, 0) * a(1, 3) - a(1, 0) * a(0, 3);
    let s3 = a(0, 1) * a(1, 2) - a(1, 1) * a(0, 2);
    let s4 = a(0, 1) * a(1, 3) - a(1, 1) * a(0, 3);
    let s5 = a(0, 2) * a(1, 3) - a(1, 2) * a(0, 3);
    let c5 = a(2, 2) * a(3, 3) - a(3, 2) * a(2, 3);
    let c4 = a(2, 1) * a(3, 3) - a(3, 1) * a(2, 3);
    let c3 = a(2, 1) * a(3, 2) - a(3, 1) * a(2, 2);
    let c2 = a(2, 0) * a(3, 3) - a(3, 0) * a(2, 3);
    let c1 = a(2, 0) * a(3, 2) - a(3, 0) * a(2, 2);
    let c0 = a(2, 0) * a(3, 1) - a(3, 0) * a(2, 1);
    let det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0;
    let adj = Matrix4::new(
        a(1, 1) * c5 - a(1, 2) * c4 + a(1, 3) * c3,
        -a(0, 1) * c5 + a(0, 2) * c4 - a(0, 3) * c3,
        a(3, 1) * s5 - a(3, 2) * s4 + a(3, 3) * s3,
        -a(2, 1) * s5 + a(2, 2) * s4 - a(2, 3) * s3,
        -a(1, 0) * c5 + a(1, 2) * c2 - a(1, 3) * c1,
        a(0, 0) * c5 - a(0, 2) * c2 + a(0, 3) * c1,
        -a(3, 0) * s5 + a(3, 2) * s2 - a(3, 3) * s1,
        a(2, 0) * s5 - a(2, 2) * s2 + a(2, 3) * s1,
        a(1, 0) * c4 - a(1, 1) * c2 + a(1, 3) * c0,
        -a(0, 0) * c4 + a(0, 1) * c2 - a(0, 3) * c0,
        a(3, 0) * s4 - a(3, 1) * s2 + a(3, 3) * s0,
        -a(2, 0) * s4 + a(2, 1) * s2 - a(2, 3) * s0,
        -a(1, 0) * c3 + a(1, 1) * c1 - a(1, 2) * c0,
        a(0, 0) * c3 - a(0, 1) * c1 + a(0, 2) * c0,
        -a(3, 0) * s3 + a(3, 1) * s1 - a(3, 2) * s0,
        a(2, 0) * s3 - a(2, 1) * s1 + a(2, 2) * s0,
    );
    (adj, det)
}

/// The rotation of a unit quaternion (w, x, y, z).
fn quaternion_rotation(q: &Vector4<f64>) -> Matrix3<f64> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Matrix3::new(
        w * w + x * x - y * y - z * z,
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        w * w - x * x + y * y - z * z,
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        w * w - x * x - y * y + z * z,
    )
}

/// DTW-JPE: [`dtw_error`] with the prediction translated onto the reference at joint `root`.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use signbot_metrics::motion::{dtw_jpe, KeypointSeq};
/// let frame = |t: f64| vec![[0.0, 0.0, 0.0], [t, 1.0, 0.0], [0.0, t, 1.0]];
/// let reference = KeypointSeq::from_frames(&[frame(0.0), frame(0.5), frame(1.0)]).unwrap();
/// // The same motion, twice as slow: DTW absorbs the time stretch.
/// let slow = KeypointSeq::from_frames(&[frame(0.0), frame(0.0), frame(0.5), frame(0.5),
///     frame(1.0), frame(1.0)]).unwrap();
/// assert_eq!(dtw_jpe(&slow, &reference, 0, None).unwrap().accumulated_cost, 0.0);
/// ```
pub fn dtw_jpe(
    pred: &KeypointSeq,
    reference: &KeypointSeq,
    root: usize,
    subset: Option<&[usize]>,
) -> Result<Dtw, MetricsError> {
    dtw_error(
        pred,
        reference,
        Alignment::Translation { joint: root },
        subset,
    )
}

/// DTW-PA-JPE: [`dtw_error`] with per-frame Procrustes (Umeyama) alignment on all joints.
///
/// # Example
/// ```
/// use signbot_metrics::motion::{dtw_pa_jpe, KeypointSeq};
/// let f = |s: f64| vec![[0.0, 0.0, 0.0], [s, 0.0, 0.0], [0.0, 2.0 * s, 0.0], [0.0, 0.0, s]];
/// let reference = KeypointSeq::from_frames(&[f(1.0), f(1.0)]).unwrap();
/// let bigger = KeypointSeq::from_frames(&[f(3.0), f(3.0)]).unwrap();
/// assert!(dtw_pa_jpe(&bigger, &reference, None).unwrap().accumulated_cost < 1e-12);
/// ```
pub fn dtw_pa_jpe(
    pred: &KeypointSeq,
    reference: &KeypointSeq,
    subset: Option<&[usize]>,
) -> Result<Dtw, MetricsError> {
    dtw_error(pred, reference, Alignment::Procrustes, subset)
}

/// DTW-JPE and DTW-PA-JPE of one pair of sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct JpeMetrics {
    /// DTW-JPE (translation alignment).
    pub dtw_jpe: Dtw,
    /// DTW-PA-JPE (Procrustes alignment).
    pub dtw_pa_jpe: Dtw,
}

/// Both metrics: translation alignment at `root`, Procrustes on all joints, errors over
/// `subset`.
pub fn jpe_metrics(
    pred: &KeypointSeq,
    reference: &KeypointSeq,
    root: usize,
    subset: Option<&[usize]>,
) -> Result<JpeMetrics, MetricsError> {
    Ok(JpeMetrics {
        dtw_jpe: dtw_jpe(pred, reference, root, subset)?,
        dtw_pa_jpe: dtw_pa_jpe(pred, reference, subset)?,
    })
}

// ---------------------------------------------------------------------------------------------
// SMPL-X clips and robot references

/// The part of an SMPL-X body a metric is taken on (stable names `body`, `left_hand`,
/// `right_hand`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SmplxPart {
    /// The 55 joints, error on [`SOKE_BODY_JOINTS`], aligned at the pelvis.
    Body,
    /// The 21 left-hand keypoints, aligned at the wrist.
    LeftHand,
    /// The 21 right-hand keypoints, aligned at the wrist.
    RightHand,
}

impl SmplxPart {
    /// Every part.
    pub const ALL: [SmplxPart; 3] = [Self::Body, Self::LeftHand, Self::RightHand];

    /// The stable name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Body => "body",
            Self::LeftHand => "left_hand",
            Self::RightHand => "right_hand",
        }
    }

    /// The keypoints the errors are averaged over (indices into [`smplx_keypoints`]' frames).
    pub fn evaluated(self) -> &'static [usize] {
        const HAND: [usize; HAND_KEYPOINT_COUNT] = {
            let mut a = [0; HAND_KEYPOINT_COUNT];
            let mut i = 0;
            while i < HAND_KEYPOINT_COUNT {
                a[i] = i;
                i += 1;
            }
            a
        };
        match self {
            Self::Body => &SOKE_BODY_JOINTS,
            Self::LeftHand | Self::RightHand => &HAND,
        }
    }

    /// The names of the evaluated keypoints.
    pub fn evaluated_names(self) -> Vec<&'static str> {
        match self {
            Self::Body => SOKE_BODY_JOINTS.iter().map(|&j| JOINT_NAMES[j]).collect(),
            Self::LeftHand | Self::RightHand => HAND_KEYPOINT_NAMES.to_vec(),
        }
    }

    /// The translation-alignment keypoint (0: the pelvis, or the wrist).
    pub fn root(self) -> usize {
        0
    }

    /// Name of the translation-alignment keypoint.
    pub fn root_name(self) -> &'static str {
        match self {
            Self::Body => JOINT_NAMES[0],
            Self::LeftHand | Self::RightHand => HAND_KEYPOINT_NAMES[0],
        }
    }
}

/// How clips are turned into keypoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct SmplxKeypointOptions {
    /// Zero the root orientation, root translation and body joints 1–11 first, as SOKE's decoder
    /// does (default `true`).
    pub soke_decoding: bool,
}

impl Default for SmplxKeypointOptions {
    fn default() -> Self {
        Self {
            soke_decoding: true,
        }
    }
}

/// The keypoints of one part of a clip, frame by frame (see the [module docs](self#smpl-x-clips)).
/// Hands need absolute hand poses: a clip with `flat_hand_mean = false` is evaluated with the
/// skeleton's SMPL-X mean hand, and is an error ([`MetricsError::Kinematics`]) when it has none.
///
/// # Example
/// ```
/// use signbot_metrics::motion::{smplx_keypoints, SmplxKeypointOptions, SmplxPart};
/// use signbot_core::motion::{skeleton::HumanSkeleton, SmplxClip, POSE_VALUES};
/// let clip = SmplxClip { fps: 30.0, poses: vec![0.0; 2 * POSE_VALUES], trans: vec![0.0; 6],
///     betas: vec![], flat_hand_mean: true, text: None };
/// let skeleton = HumanSkeleton::default();
/// let body = smplx_keypoints(&skeleton, &clip, SmplxPart::Body, SmplxKeypointOptions::default())
///     .unwrap();
/// assert_eq!((body.frames(), body.joints()), (2, 55));
/// let hand = smplx_keypoints(&skeleton, &clip, SmplxPart::LeftHand, SmplxKeypointOptions::default())
///     .unwrap();
/// assert_eq!(hand.joints(), 21);
/// ```
pub fn smplx_keypoints(
    skeleton: &HumanSkeleton,
    clip: &SmplxClip,
    part: SmplxPart,
    options: SmplxKeypointOptions,
) -> Result<KeypointSeq, MetricsError> {
    clip.validate()
        .map_err(|source| MetricsError::InvalidClip { source })?;
    let mut points = Vec::with_capacity(clip.frames() * JOINT_COUNT);
    let mut pose = [0.0; POSE_VALUES];
    for frame in 0..clip.frames() {
        pose.copy_from_slice(clip.pose(frame));
        let mut trans = [
            clip.trans[3 * frame],
            clip.trans[3 * frame + 1],
            clip.trans[3 * frame + 2],
        ];
        if options.soke_decoding {
            pose[..12 * 3].fill(0.0);
            trans = [0.0; 3];
        }
        let kinematics = |source| MetricsError::Kinematics {
            part: part.name(),
            frame,
            source,
        };
        match part {
            SmplxPart::Body => {
                let joints = skeleton.forward(&pose, trans).map_err(kinematics)?;
                points.extend(joints.iter().map(|j| j.translation));
            }
            SmplxPart::LeftHand | SmplxPart::RightHand => {
                let side = if part == SmplxPart::LeftHand {
                    Side::Left
                } else {
                    Side::Right
                };
                let keypoints = skeleton
                    .hand_keypoints(&pose, trans, side, clip.flat_hand_mean)
                    .map_err(kinematics)?;
                points.extend(keypoints.iter().map(|p| Vector3::new(p[0], p[1], p[2])));
            }
        }
    }
    let joints = match part {
        SmplxPart::Body => JOINT_COUNT,
        _ => HAND_KEYPOINT_COUNT,
    };
    KeypointSeq::new(joints, points)
}

/// DTW-JPE and DTW-PA-JPE of one part of two SMPL-X clips, on the same skeleton.
///
/// # Example
/// ```
/// use signbot_metrics::motion::{smplx_part_metrics, SmplxKeypointOptions, SmplxPart};
/// use signbot_core::motion::{skeleton::HumanSkeleton, SmplxClip, POSE_VALUES};
/// let mut poses = vec![0.0; 3 * POSE_VALUES];
/// for f in 0..3 {
///     poses[f * POSE_VALUES + 18 * 3 + 1] = 0.4 * f as f64; // bend the left elbow over time
/// }
/// let clip = SmplxClip { fps: 30.0, poses, trans: vec![0.0; 9], betas: vec![],
///     flat_hand_mean: true, text: None };
/// let m = smplx_part_metrics(&clip, &clip, &HumanSkeleton::default(), SmplxPart::Body,
///     SmplxKeypointOptions::default()).unwrap();
/// assert!(m.dtw_jpe.accumulated_cost.abs() < 1e-12);
/// assert_eq!(m.dtw_pa_jpe.path_len(), 3);
/// ```
pub fn smplx_part_metrics(
    pred: &SmplxClip,
    reference: &SmplxClip,
    skeleton: &HumanSkeleton,
    part: SmplxPart,
    options: SmplxKeypointOptions,
) -> Result<JpeMetrics, MetricsError> {
    // Refused before the forward kinematics of every frame.
    check_dtw_size(pred.frames(), reference.frames())?;
    let p = smplx_keypoints(skeleton, pred, part, options)?;
    let r = smplx_keypoints(skeleton, reference, part, options)?;
    jpe_metrics(&p, &r, part.root(), Some(part.evaluated()))
}

/// The keypoint positions of a robot reference, frame by frame.
pub fn reference_keypoints(reference: &RobotReference) -> Result<KeypointSeq, MetricsError> {
    let k = reference.keypoint_names.len();
    if k == 0 {
        return Err(MetricsError::JointCount {
            what: format!("robot reference of `{}`", reference.embodiment),
            got: 0,
            expected: 1,
        });
    }
    KeypointSeq::from_flat(k, &reference.keypoints)
}

/// DTW-JPE and DTW-PA-JPE between the keypoints of two robot references of the same keypoint
/// set (same names in the same order): all keypoints evaluated, translation alignment at the
/// first keypoint.
pub fn reference_metrics(
    pred: &RobotReference,
    reference: &RobotReference,
) -> Result<JpeMetrics, MetricsError> {
    let (pn, rn) = (&pred.keypoint_names, &reference.keypoint_names);
    if pn.len() != rn.len() {
        return Err(MetricsError::JointCount {
            what: format!(
                "the reference motion (`{}`, keypoints {})",
                reference.embodiment,
                rn.join(", ")
            ),
            got: rn.len(),
            expected: pn.len(),
        });
    }
    if let Some(i) = pn.iter().zip(rn).position(|(a, b)| a != b) {
        return Err(MetricsError::KeypointName {
            index: i,
            pred: pn[i].clone(),
            reference: rn[i].clone(),
        });
    }
    jpe_metrics(
        &reference_keypoints(pred)?,
        &reference_keypoints(reference)?,
        0,
        None,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn toy_frame(t: f64) -> Vec<Vector3<f64>> {
        (0..6)
            .map(|j| {
                let a = 0.7 * j as f64 + t;
                Vector3::new(
                    a.cos() * (1.0 + 0.1 * j as f64),
                    a.sin(),
                    0.3 * j as f64 * t,
                )
            })
            .collect()
    }

    fn seq(ts: &[f64]) -> KeypointSeq {
        KeypointSeq::new(6, ts.iter().flat_map(|&t| toy_frame(t)).collect()).unwrap()
    }

    #[test]
    fn identical_sequences_have_zero_distance() {
        let s = seq(&[0.0, 0.2, 0.5, 0.9]);
        let m = jpe_metrics(&s, &s, 0, None).unwrap();
        // x − x[0] + y[0] = y up to rounding.
        assert!(m.dtw_jpe.accumulated_cost < 1e-14);
        assert!(m.dtw_pa_jpe.accumulated_cost < 1e-12);
        assert_eq!(m.dtw_jpe.path, vec![(0, 0), (1, 1), (2, 2), (3, 3)]);
    }

    #[test]
    fn time_stretched_copy_has_zero_distance() {
        let reference = seq(&[0.0, 0.3, 0.6, 1.0]);
        let stretched = seq(&[0.0, 0.0, 0.0, 0.3, 0.6, 0.6, 1.0, 1.0]);
        let m = jpe_metrics(&stretched, &reference, 0, None).unwrap();
        assert!(m.dtw_jpe.accumulated_cost < 1e-14);
        assert!(m.dtw_pa_jpe.accumulated_cost < 1e-12);
        assert_eq!(m.dtw_jpe.path_len(), 8);
        // Not symmetric in general, but for a pure stretch both directions are 0.
        let back = dtw_jpe(&reference, &stretched, 0, None).unwrap();
        assert!(back.accumulated_cost < 1e-14);
        // A copy that is not a stretch (a frame of another pose inserted) costs more than 0.
        let detour = seq(&[0.0, 0.3, 2.0, 0.6, 1.0]);
        assert!(
            dtw_jpe(&detour, &reference, 0, None)
                .unwrap()
                .accumulated_cost
                > 0.1
        );
    }

    #[test]
    fn procrustes_is_invariant_to_rotation_scale_translation() {
        let reference = seq(&[0.0, 0.4, 0.8]);
        let other = seq(&[0.1, 0.5, 0.7, 0.8]);
        let base = dtw_pa_jpe(&other, &reference, None)
            .unwrap()
            .accumulated_cost;
        assert!(base > 1e-3, "the sequences differ: {base}");
        let r = Rotation3::from_euler_angles(0.9, -0.4, 2.2);
        let t = Vector3::new(0.3, -1.2, 4.0);
        let moved = KeypointSeq::new(
            6,
            (0..other.frames())
                .flat_map(|f| other.frame(f).iter().map(|p| 1.7 * (r * p) + t))
                .collect::<Vec<_>>(),
        )
        .unwrap();
        let pa = dtw_pa_jpe(&moved, &reference, None)
            .unwrap()
            .accumulated_cost;
        assert!((pa - base).abs() < 1e-12, "{pa} vs {base}");
        // The translation alignment is not: the rotation and scale remain.
        let jpe = dtw_jpe(&moved, &reference, 0, None)
            .unwrap()
            .accumulated_cost;
        let jpe0 = dtw_jpe(&other, &reference, 0, None)
            .unwrap()
            .accumulated_cost;
        assert!((jpe - jpe0).abs() > 1e-3);
        // And is invariant to translation alone.
        let shifted = KeypointSeq::new(
            6,
            (0..other.frames())
                .flat_map(|f| other.frame(f).iter().map(|p| p + t))
                .collect::<Vec<_>>(),
        )
        .unwrap();
        let js = dtw_jpe(&shifted, &reference, 0, None)
            .unwrap()
            .accumulated_cost;
        assert!((js - jpe0).abs() < 1e-12);
    }

    #[test]
    fn umeyama_recovers_a_reflection_free_rotation_for_planar_points() {
        // Planar points: H has rank 2, so the SVD's third vector is arbitrary in sign; the
        // determinant fix must still give the proper rotation.
        let x: Vec<Vector3<f64>> = [(0.0, 0.0), (1.0, 0.0), (0.3, 0.8), (-0.5, 0.4)]
            .iter()
            .map(|&(a, b)| Vector3::new(a, b, 0.0))
            .collect();
        for angles in [(0.0, 0.0, 0.5), (3.0, 0.1, -2.0), (0.2, 1.4, 0.0)] {
            let r = Rotation3::from_euler_angles(angles.0, angles.1, angles.2);
            let y: Vec<_> = x.iter().map(|p| 0.8 * (r * p)).collect();
            let s = umeyama(&x, &y).unwrap();
            assert!((s.rotation.determinant() - 1.0).abs() < 1e-12);
            for (p, q) in x.iter().zip(&y) {
                assert!((s.apply(p) - q).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn errors_are_reported_not_panicked() {
        let a = seq(&[0.0, 0.1]);
        let b = KeypointSeq::new(3, vec![Vector3::zeros(); 6]).unwrap();
        assert!(matches!(
            dtw_jpe(&a, &b, 0, None),
            Err(MetricsError::JointCount {
                got: 3,
                expected: 6,
                ..
            })
        ));
        assert_eq!(
            dtw_jpe(&a, &a, 6, None),
            Err(MetricsError::JointOutOfRange {
                joint: 6,
                joints: 6
            })
        );
        assert_eq!(
            dtw_pa_jpe(&a, &a, Some(&[])),
            Err(MetricsError::EmptySubset)
        );
        // All joints at one point: the Procrustes scale is undefined.
        let collapsed = KeypointSeq::new(6, vec![Vector3::new(1.0, 2.0, 3.0); 6]).unwrap();
        assert!(matches!(
            dtw_pa_jpe(&collapsed, &a, None),
            Err(MetricsError::Degenerate { .. })
        ));
        assert!(matches!(
            KeypointSeq::new(2, vec![Vector3::new(f64::NAN, 0.0, 0.0); 2]),
            Err(MetricsError::NonFinite {
                frame: 0,
                joint: 0,
                ..
            })
        ));
        assert!(matches!(
            KeypointSeq::from_frames(&[vec![[0.0; 3]; 2], vec![[0.0; 3]; 3]]),
            Err(MetricsError::JointCount {
                got: 3,
                expected: 2,
                ..
            })
        ));
        assert!(KeypointSeq::from_frames(&[]).is_err());
        assert!(dtw(0, 3, |_, _| 0.0).is_err());
        assert!(matches!(
            dtw(2, 2, |i, _| if i == 1 { f64::NAN } else { 0.0 }),
            Err(MetricsError::NonFiniteCost { pred_frame: 1, .. })
        ));
    }

    #[test]
    fn soke_decoding_ignores_root_and_lower_body() {
        let skeleton = HumanSkeleton::default();
        let mut a = SmplxClip {
            fps: 30.0,
            poses: vec![0.0; 2 * POSE_VALUES],
            trans: vec![0.0; 6],
            betas: vec![],
            flat_hand_mean: true,
            text: None,
        };
        a.poses[POSE_VALUES + 16 * 3 + 2] = 0.5; // left shoulder, frame 1
        let mut b = a.clone();
        b.poses[1] = 1.0; // root yaw, frame 0
        b.poses[POSE_VALUES + 4 * 3] = 0.7; // left knee
        b.poses[POSE_VALUES + 3 * 3] = 0.3; // spine1
        b.trans = vec![0.5, 0.0, 0.2, 0.5, 0.1, 0.2];
        let soke = SmplxKeypointOptions::default();
        let m = smplx_part_metrics(&a, &b, &skeleton, SmplxPart::Body, soke).unwrap();
        assert_eq!(m.dtw_jpe.accumulated_cost, 0.0);
        let full = SmplxKeypointOptions {
            soke_decoding: false,
        };
        let m = smplx_part_metrics(&a, &b, &skeleton, SmplxPart::Body, full).unwrap();
        assert!(m.dtw_jpe.accumulated_cost > 1e-3);
    }

    #[test]
    fn mean_relative_hands_need_a_hand_mean() {
        let clip = SmplxClip {
            fps: 30.0,
            poses: vec![0.0; POSE_VALUES],
            trans: vec![0.0; 3],
            betas: vec![],
            flat_hand_mean: false,
            text: None,
        };
        let skeleton = HumanSkeleton::default();
        let e = smplx_keypoints(
            &skeleton,
            &clip,
            SmplxPart::RightHand,
            SmplxKeypointOptions::default(),
        )
        .unwrap_err();
        assert!(
            matches!(e, MetricsError::Kinematics { frame: 0, .. }),
            "{e}"
        );
        // The body does not depend on the hand convention.
        assert!(smplx_keypoints(
            &skeleton,
            &clip,
            SmplxPart::Body,
            SmplxKeypointOptions::default()
        )
        .is_ok());
        let mean = skeleton.with_hands_mean(&[0.1; 45], &[0.1; 45]).unwrap();
        assert!(smplx_keypoints(
            &mean,
            &clip,
            SmplxPart::RightHand,
            SmplxKeypointOptions::default()
        )
        .is_ok());
    }
}
