//! Target construction: human keypoints → points the robot can reach (GMR's "human-to-robot
//! scaling", Ze et al. 2025 §III-B; ExBody's and SignBot's keypoint targets).
//!
//! Only directions are taken from the human, lengths from the robot: from the robot's own
//! shoulder, the elbow target is the robot's upper-arm length along the human's shoulder → elbow
//! direction, the wrist target the robot's forearm length along the human's elbow → wrist
//! direction from the elbow target, and each knuckle target the robot's wrist → knuckle length
//! along the human's wrist → knuckle (MCP) direction from the wrist target. A signer of any size
//! and a robot of any proportions then meet: the targets are always reachable by the segment
//! lengths, and the arm's shape (where the hand is relative to the body, which way the palm
//! faces) is the human's. The fingers themselves are the vector retargeter's (`crate::hand`).

use nalgebra::Vector3;

/// A unit vector along `v`, `None` for a degenerate one (coincident keypoints).
pub(super) fn direction(v: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n > 1e-9 && n.is_finite()).then(|| v / n)
}

/// The robot-scaled elbow and wrist targets of one arm: `shoulder` is the robot's, `upper` and
/// `fore` its segment lengths, `human` the human shoulder, elbow and wrist. A degenerate human
/// segment keeps `previous` (the last frame's targets).
pub(super) fn arm_targets(
    shoulder: Vector3<f64>,
    upper: f64,
    fore: f64,
    human: [Vector3<f64>; 3],
    previous: Option<[Vector3<f64>; 2]>,
) -> Option<[Vector3<f64>; 2]> {
    let (Some(u), Some(f)) = (
        direction(human[1] - human[0]),
        direction(human[2] - human[1]),
    ) else {
        return previous;
    };
    let elbow = shoulder + upper * u;
    Some([elbow, elbow + fore * f])
}

/// The knuckle targets from the wrist target: per knuckle, the robot's wrist → knuckle length
/// along the human's wrist → landmark direction (`landmarks` in MediaPipe order, `bases` the
/// landmark of each knuckle). `None` when a direction is degenerate.
pub(super) fn knuckle_targets(
    wrist: Vector3<f64>,
    landmarks: &[[f64; 3]; 21],
    bases: &[usize],
    lengths: &[f64],
) -> Option<Vec<Vector3<f64>>> {
    let h0 = Vector3::from(landmarks[0]);
    bases
        .iter()
        .zip(lengths)
        .map(|(&b, &l)| direction(Vector3::from(landmarks[b]) - h0).map(|d| wrist + l * d))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_take_human_directions_and_robot_lengths() {
        let human = [
            Vector3::new(0.0, 0.2, 1.4),
            Vector3::new(0.0, 0.2, 1.1),
            Vector3::new(0.3, 0.2, 1.1),
        ];
        let [e, w] = arm_targets(Vector3::new(0.0, 0.1, 0.5), 0.2, 0.25, human, None).unwrap();
        assert!((e - Vector3::new(0.0, 0.1, 0.3)).norm() < 1e-12);
        assert!((w - Vector3::new(0.25, 0.1, 0.3)).norm() < 1e-12);
        // A collapsed human arm keeps the previous targets.
        let collapsed = [human[0], human[0], human[2]];
        let kept = arm_targets(Vector3::zeros(), 0.2, 0.25, collapsed, Some([e, w]));
        assert_eq!(kept, Some([e, w]));
    }
}
