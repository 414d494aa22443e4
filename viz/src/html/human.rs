//! The human signer's keypoints beside the robot, for an episode performed from a keypoint or
//! SMPL-X clip: body points and both hands' 21 landmarks, joined as a skeleton.

use serde_json::{json, Value};
use signbot::control::episode::Trajectory;
use signbot::motion::keypoints::{BodyPoint, KeypointClip, BODY_POINT_COUNT};

/// Landmarks per hand (MediaPipe).
const HAND: usize = 21;

/// Points per frame: the body points, then the left and the right hand.
pub(super) const POINTS: usize = BODY_POINT_COUNT + 2 * HAND;

/// How far beside the robot the human stands \[m\], to the robot's left (+y).
const BESIDE: f64 = 0.9;

/// The segments drawn: the body's, then each hand's (MediaPipe's hand connections).
pub(super) fn bones() -> Vec<[usize; 2]> {
    use BodyPoint as B;
    let b = |p: BodyPoint| p.index();
    let mut out = vec![
        [b(B::LeftShoulder), b(B::RightShoulder)],
        [b(B::LeftShoulder), b(B::LeftElbow)],
        [b(B::LeftElbow), b(B::LeftWrist)],
        [b(B::RightShoulder), b(B::RightElbow)],
        [b(B::RightElbow), b(B::RightWrist)],
        [b(B::LeftShoulder), b(B::LeftHip)],
        [b(B::RightShoulder), b(B::RightHip)],
        [b(B::LeftHip), b(B::RightHip)],
    ];
    const HAND_BONES: [[usize; 2]; 21] = [
        [0, 1],
        [1, 2],
        [2, 3],
        [3, 4],
        [0, 5],
        [5, 6],
        [6, 7],
        [7, 8],
        [5, 9],
        [9, 10],
        [10, 11],
        [11, 12],
        [9, 13],
        [13, 14],
        [14, 15],
        [15, 16],
        [13, 17],
        [0, 17],
        [17, 18],
        [18, 19],
        [19, 20],
    ];
    for hand in 0..2 {
        let base = BODY_POINT_COUNT + hand * HAND;
        out.extend(HAND_BONES.iter().map(|[a, c]| [base + a, base + c]));
    }
    out
}

/// The human's points at the stored `ticks` of `trajectory`, shoulders level with the robot's
/// (its keypoints at the stored ticks, `keypoints`) at the first tick.
pub(super) fn beside_robot(
    clip: &KeypointClip,
    trajectory: &Trajectory,
    keypoints: &[f64],
    ticks: &[usize],
) -> Vec<f64> {
    let times: Vec<f64> = ticks.iter().map(|&t| trajectory.time[t]).collect();
    let shoulders = ["left_shoulder", "right_shoulder"].map(|name| {
        trajectory
            .keypoint_names
            .iter()
            .position(|n| n == name)
            .and_then(|k| keypoints.get(3 * k..3 * k + 3))
    });
    let anchor = match shoulders {
        [Some(l), Some(r)] => Some([0, 1, 2].map(|i| (l[i] + r[i]) / 2.0)),
        _ => None,
    };
    points_at(clip, &times, anchor)
}

/// The human's points at the page's stored tick times (`frames × POINTS × 3`, NaN for an
/// absent hand), placed beside the robot: shoulder centre on the robot's at the first tick
/// (`robot_shoulders`), [`BESIDE`] to its left.
fn points_at(clip: &KeypointClip, times: &[f64], robot_shoulders: Option<[f64; 3]>) -> Vec<f64> {
    let frames = clip.frames();
    if frames == 0 {
        return Vec::new();
    }
    let frame_at = |t: f64| ((t * clip.fps).round().max(0.0) as usize).min(frames - 1);
    let centre = |f: usize| {
        (clip.body_point(f, BodyPoint::LeftShoulder) + clip.body_point(f, BodyPoint::RightShoulder))
            / 2.0
    };
    let anchor = robot_shoulders.unwrap_or([0.0, 0.0, 1.3]);
    let c0 = centre(frame_at(times.first().copied().unwrap_or(0.0)));
    let offset = [
        anchor[0] - c0.x,
        anchor[1] + BESIDE - c0.y,
        anchor[2] - c0.z,
    ];
    let mut out = Vec::with_capacity(times.len() * POINTS * 3);
    for &t in times {
        let f = frame_at(t);
        for p in BodyPoint::ALL {
            let v = clip.body_point(f, p);
            out.extend([v.x + offset[0], v.y + offset[1], v.z + offset[2]]);
        }
        for side in [signbot::side::Side::Left, signbot::side::Side::Right] {
            match clip.hand(f, side) {
                Some(points) => {
                    for v in points {
                        out.extend([v[0] + offset[0], v[1] + offset[1], v[2] + offset[2]]);
                    }
                }
                None => out.extend(std::iter::repeat_n(f64::NAN, HAND * 3)),
            }
        }
    }
    out
}

/// The page's description of the human track: its bones; the points are encoded with the
/// robot's (`points` field, int16, absent as `i16::MIN`).
pub(super) fn json_of(points: String) -> Value {
    json!({ "count": POINTS, "bones": bones(), "points": points })
}
