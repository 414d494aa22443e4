//! The translator's features of a [`KeypointClip`]: what a reader sees of a signer — real ones
//! seen by a pose estimator, the lexicon's synthesized signs (through
//! [`KeypointClip::from_smplx`]) and a robot ([`signbot::embodiment::signer`]) alike — in the
//! same [`FEATURES`] layout as the SMPL-X features, built so that they do not depend on the
//! camera, the signer's size, speed or handedness:
//!
//! - **Location**: each wrist relative to the shoulders' midpoint, in the clip's median shoulder
//!   widths, in a body frame turned about z so that the shoulders are square (a signer at an
//!   angle to the camera reads the same).
//! - **Orientation**: the palm normal (out of the palm) and the pointing direction (wrist →
//!   middle knuckle), unit vectors, from the wrist, index and little knuckles: a palm plane a
//!   hand's landmarks define whatever the hand's size.
//! - **Handshape**: the five fingertips in that palm frame, in palm lengths (wrist → middle
//!   knuckle).
//! - **Handedness**: a clip whose left hand signs (it is seen in more frames, or moves more) is
//!   mirrored, so the dominant hand always reads as a right hand; the other hand is mirrored
//!   onto a right hand for its own orientation and handshape, so both share one definition.
//! - **Missing hands**: a hand the estimator did not see has no orientation or handshape in that
//!   frame; its values are NaN, which [`distance`] skips for the other hand and charges
//!   [`DOMINANT_MISSING`] for the dominant one.

use nalgebra::{Rotation3, Vector3};
use signbot::motion::keypoints::{BodyPoint, KeypointClip};
use signbot::side::Side;

use super::FEATURES;

/// Feature weights of keypoint clips: dominant location, other location, dominant orientation,
/// other orientation, dominant fingertips, other fingertips. Handshape and orientation carry a
/// fingerspelled letter (ASL's G/H and P/Q differ from D/U and K by orientation alone), so they
/// weigh as much; a real signer's hands stand a few tenths of a shoulder width from where the
/// notation puts them, so location weighs less than in the SMPL-X features.
const WEIGHTS: [f64; 6] = [0.4, 0.2, 1.0, 0.3, 1.0, 0.3];

/// The per-frame cost of a frame in which the dominant hand is not seen, against a sign: more
/// than a transition frame costs (so such frames are transitions or rest, never a sign).
pub const DOMINANT_MISSING: f64 = 4.0;

/// Where each group starts in a frame's features (the [`super::FEATURES`] layout).
const DOMINANT_ORIENTATION: usize = 6;
const OTHER_ORIENTATION: usize = 12;
const DOMINANT_TIPS: usize = 18;
const OTHER_TIPS: usize = 33;

/// The signing hand: the one seen in more frames, more so the more it moves (the wrist's path in
/// shoulder widths); the right on a tie.
pub fn dominant_side(clip: &KeypointClip) -> Side {
    let width = median_shoulder_width(clip);
    let score = |side: Side| {
        let seen = clip.hand_frames(side) as f64 / clip.frames().max(1) as f64;
        let wrist = BodyPoint::wrist(side);
        let path: f64 = (1..clip.frames())
            .filter(|&f| clip.hand(f, side).is_some() && clip.hand(f - 1, side).is_some())
            .map(|f| (clip.body_point(f, wrist) - clip.body_point(f - 1, wrist)).norm())
            .sum::<f64>()
            / width;
        seen + path
    };
    if score(Side::Left) > score(Side::Right) {
        Side::Left
    } else {
        Side::Right
    }
}

/// The clip's median shoulder width \[m\] (positive).
pub fn median_shoulder_width(clip: &KeypointClip) -> f64 {
    let mut w: Vec<f64> = (0..clip.frames()).map(|f| clip.shoulder_width(f)).collect();
    w.sort_by(f64::total_cmp);
    w.get(w.len() / 2).copied().unwrap_or(1.0).max(1e-6)
}

/// The mirror image of a clip (y → −y, left and right swapped): a left-handed signer as a
/// right-handed one.
pub fn mirrored(clip: &KeypointClip) -> KeypointClip {
    let mut out = clip.clone();
    let frames = clip.frames();
    for f in 0..frames {
        for p in BodyPoint::ALL {
            let twin = match p {
                BodyPoint::LeftShoulder => BodyPoint::RightShoulder,
                BodyPoint::RightShoulder => BodyPoint::LeftShoulder,
                BodyPoint::LeftElbow => BodyPoint::RightElbow,
                BodyPoint::RightElbow => BodyPoint::LeftElbow,
                BodyPoint::LeftWrist => BodyPoint::RightWrist,
                BodyPoint::RightWrist => BodyPoint::LeftWrist,
                BodyPoint::LeftHip => BodyPoint::RightHip,
                BodyPoint::RightHip => BodyPoint::LeftHip,
                BodyPoint::Chin => BodyPoint::Chin,
            };
            let v = clip.body_point(f, twin);
            let i = (f * signbot::motion::keypoints::BODY_POINT_COUNT + p.index()) * 3;
            out.body[i..i + 3].copy_from_slice(&[v.x, -v.y, v.z]);
        }
    }
    out.hands = [clip.hands[1].clone(), clip.hands[0].clone()];
    out.hand_present = [clip.hand_present[1].clone(), clip.hand_present[0].clone()];
    for hand in &mut out.hands {
        for p in hand.chunks_exact_mut(3) {
            p[1] = -p[1];
        }
    }
    out
}

/// A right hand's palm frame from its landmarks: columns x (palm normal, out of the palm), y
/// (little → index knuckle side), z (wrist → middle knuckle); and the palm length. `None` when
/// the palm is degenerate.
fn palm_frame(h: &[[f64; 3]; 21]) -> Option<(Rotation3<f64>, f64)> {
    let p = |k: usize| Vector3::from(h[k]);
    let (wrist, index, middle, little) = (p(0), p(5), p(9), p(17));
    let length = (middle - wrist).norm();
    let z = (middle - wrist).try_normalize(1e-9)?;
    let normal = (index - wrist).cross(&(little - wrist));
    let x = (normal - z * normal.dot(&z)).try_normalize(1e-9)?;
    let y = z.cross(&x);
    Some((
        Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z])),
        length,
    ))
}

/// Per-frame features of a keypoint clip, the dominant hand first (see the [module docs](self)).
pub fn keypoint_features(clip: &KeypointClip) -> (Vec<[f64; FEATURES]>, Side) {
    let dominant = dominant_side(clip);
    let clip = if dominant == Side::Left {
        mirrored(clip)
    } else {
        clip.clone()
    };
    let width = median_shoulder_width(&clip);
    // Square the shoulders: turn about z so that the median shoulder line is along +y.
    let mut yaws: Vec<f64> = (0..clip.frames())
        .map(|f| {
            let d = clip.body_point(f, BodyPoint::LeftShoulder)
                - clip.body_point(f, BodyPoint::RightShoulder);
            (-d.x).atan2(d.y)
        })
        .collect();
    yaws.sort_by(f64::total_cmp);
    let yaw = yaws.get(yaws.len() / 2).copied().unwrap_or(0.0);
    let square = Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw);
    let mirror = |v: Vector3<f64>| Vector3::new(v.x, -v.y, v.z);
    let mut out = Vec::with_capacity(clip.frames());
    for f in 0..clip.frames() {
        let mut v = [f64::NAN; FEATURES];
        let centre = 0.5
            * (clip.body_point(f, BodyPoint::LeftShoulder)
                + clip.body_point(f, BodyPoint::RightShoulder));
        for (k, side) in [Side::Right, Side::Left].into_iter().enumerate() {
            let wrist = square * (clip.body_point(f, BodyPoint::wrist(side)) - centre) / width;
            for i in 0..3 {
                v[3 * k + i] = wrist[i] * WEIGHTS[k];
            }
            let Some(hand) = clip.hand(f, side) else {
                continue;
            };
            // The other (left) hand mirrored onto a right hand: one definition for both.
            let hand: [[f64; 3]; 21] = std::array::from_fn(|i| {
                let p = square * Vector3::from(hand[i]);
                let p = if side == Side::Left { mirror(p) } else { p };
                p.into()
            });
            let Some((frame, length)) = palm_frame(&hand) else {
                continue;
            };
            let (orientation, tips, w_o, w_t) = if k == 0 {
                (DOMINANT_ORIENTATION, DOMINANT_TIPS, WEIGHTS[2], WEIGHTS[4])
            } else {
                (OTHER_ORIENTATION, OTHER_TIPS, WEIGHTS[3], WEIGHTS[5])
            };
            let m = frame.matrix();
            for i in 0..3 {
                v[orientation + i] = m[(i, 0)] * w_o;
                v[orientation + 3 + i] = m[(i, 2)] * w_o;
            }
            let wrist_point = Vector3::from(hand[0]);
            for (t, tip) in [4, 8, 12, 16, 20].into_iter().enumerate() {
                let local = frame.inverse() * (Vector3::from(hand[tip]) - wrist_point) / length;
                for i in 0..3 {
                    v[tips + 3 * t + i] = local[i] * w_t;
                }
            }
        }
        out.push(v);
    }
    (out, dominant)
}

/// A static letter's template as a reader sees it: its held handshape. The synthesized span
/// moves into and out of the hold, which a real speller's recording shows as the hand rising
/// into the frame and dropping out (frames the estimator mostly misses); a static letter is its
/// hold, so its frames become the mean of their middle third, for the same duration. Call it for
/// letters without a movement in the lexicon (ASL's J and Z move: they, and lexical signs, keep
/// every frame).
pub fn held_template(frames: Vec<[f64; FEATURES]>) -> Vec<[f64; FEATURES]> {
    let n = frames.len();
    if n < 3 {
        return frames;
    }
    let middle = &frames[n / 3..(2 * n / 3).max(n / 3 + 1)];
    let mut mean = [0.0; FEATURES];
    for f in middle {
        for (m, v) in mean.iter_mut().zip(f) {
            *m += v / middle.len() as f64;
        }
    }
    vec![mean; n]
}

/// Rest frames of a keypoint clip: the dominant hand not seen, or both wrists low (below the
/// hips plus a third of the way to the shoulders, as for SMPL-X clips).
pub fn rest_frames(clip: &KeypointClip, dominant: Side) -> Vec<bool> {
    (0..clip.frames())
        .map(|f| {
            if clip.hand(f, dominant).is_none() {
                return true;
            }
            let shoulders = 0.5
                * (clip.body_point(f, BodyPoint::LeftShoulder).z
                    + clip.body_point(f, BodyPoint::RightShoulder).z);
            let hips = 0.5
                * (clip.body_point(f, BodyPoint::LeftHip).z
                    + clip.body_point(f, BodyPoint::RightHip).z);
            let limit = hips + 0.35 * (shoulders - hips);
            [Side::Left, Side::Right]
                .iter()
                .all(|&s| clip.body_point(f, BodyPoint::wrist(s)).z < limit)
        })
        .collect()
}

/// The distance between two frames' features: Euclidean over the values both have; a missing
/// dominant hand (NaN orientation) in either costs [`DOMINANT_MISSING`], a missing other hand
/// nothing.
pub fn distance(a: &[f64; FEATURES], b: &[f64; FEATURES]) -> f64 {
    if a[DOMINANT_ORIENTATION].is_nan() || b[DOMINANT_ORIENTATION].is_nan() {
        return DOMINANT_MISSING;
    }
    a.iter()
        .zip(b)
        .filter(|(x, y)| !x.is_nan() && !y.is_nan())
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use signbot::motion::skeleton::HumanSkeleton;
    use signbot::motion::SmplxClip;

    fn tpose() -> KeypointClip {
        let clip = SmplxClip {
            fps: 25.0,
            poses: vec![0.0; 3 * 165],
            trans: vec![0.0; 9],
            betas: vec![],
            flat_hand_mean: true,
            text: None,
        };
        KeypointClip::from_smplx(&clip, &HumanSkeleton::default()).unwrap()
    }

    #[test]
    fn a_mirrored_signer_reads_the_same() {
        let mut clip = tpose();
        // Only the right hand is seen: it is the dominant one.
        clip.hand_present[0] = vec![false; 3];
        let (a, side_a) = keypoint_features(&clip);
        let (b, side_b) = keypoint_features(&mirrored(&clip));
        assert_eq!((side_a, side_b), (Side::Right, Side::Left));
        for (x, y) in a[0].iter().zip(&b[0]) {
            assert!(
                (x - y).abs() < 1e-9 || (x.is_nan() && y.is_nan()),
                "{x} vs {y}"
            );
        }
    }

    #[test]
    fn a_larger_signer_reads_the_same() {
        let clip = tpose();
        let mut big = clip.clone();
        big.body.iter_mut().for_each(|v| *v *= 1.3);
        big.hands.iter_mut().flatten().for_each(|v| *v *= 1.3);
        let (a, _) = keypoint_features(&clip);
        let (b, _) = keypoint_features(&big);
        assert!(distance(&a[1], &b[1]) < 1e-9);
    }

    #[test]
    fn a_missing_dominant_hand_costs_the_fixed_amount() {
        let mut clip = tpose();
        clip.hand_present[1][1] = false;
        clip.hand_present[0] = vec![false; 3];
        let (f, _) = keypoint_features(&clip);
        assert_eq!(distance(&f[0], &f[1]), DOMINANT_MISSING);
        assert!(distance(&f[0], &f[2]) < 1e-9);
    }
}
