//! The SMPL-X skeleton: its 55 articulated joints, in the model's own order.
//!
//! Names are those of the `smplx` package (`joint_names.py`); the parent array is the one shared by
//! SMPL-X and the sign-language datasets built on it (SignAvatars, SOKE). Inside each hand the finger
//! order is index, middle, pinky, ring, thumb (pinky before ring), as SMPL-X has it.

/// Number of articulated SMPL-X joints (body 22, jaw and eyes 3, hands 2 × 15).
pub const JOINT_COUNT: usize = 55;

/// The joint names, indexed by SMPL-X joint index.
pub const JOINT_NAMES: [&str; JOINT_COUNT] = [
    "pelvis",
    "left_hip",
    "right_hip",
    "spine1",
    "left_knee",
    "right_knee",
    "spine2",
    "left_ankle",
    "right_ankle",
    "spine3",
    "left_foot",
    "right_foot",
    "neck",
    "left_collar",
    "right_collar",
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "jaw",
    "left_eye_smplhf",
    "right_eye_smplhf",
    "left_index1",
    "left_index2",
    "left_index3",
    "left_middle1",
    "left_middle2",
    "left_middle3",
    "left_pinky1",
    "left_pinky2",
    "left_pinky3",
    "left_ring1",
    "left_ring2",
    "left_ring3",
    "left_thumb1",
    "left_thumb2",
    "left_thumb3",
    "right_index1",
    "right_index2",
    "right_index3",
    "right_middle1",
    "right_middle2",
    "right_middle3",
    "right_pinky1",
    "right_pinky2",
    "right_pinky3",
    "right_ring1",
    "right_ring2",
    "right_ring3",
    "right_thumb1",
    "right_thumb2",
    "right_thumb3",
];

/// The parent of each joint (`None` for the pelvis, the root).
pub const PARENTS: [Option<usize>; JOINT_COUNT] = {
    const P: [i8; JOINT_COUNT] = [
        -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15, 20,
        25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 20, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47,
        21, 49, 50, 21, 52, 53,
    ];
    let mut out = [None; JOINT_COUNT];
    let mut i = 0;
    while i < JOINT_COUNT {
        if P[i] >= 0 {
            out[i] = Some(P[i] as usize);
        }
        i += 1;
    }
    out
};

/// The index of a joint by its SMPL-X name.
///
/// # Example
/// ```
/// use signbot_core::motion::smplx;
/// assert_eq!(smplx::joint_index("left_shoulder"), Some(16));
/// assert_eq!(smplx::joint_index("left_shoulders"), None);
/// ```
pub fn joint_index(name: &str) -> Option<usize> {
    JOINT_NAMES.iter().position(|&n| n == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_precede_their_children() {
        for (i, p) in PARENTS.iter().enumerate() {
            match p {
                None => assert_eq!(i, 0),
                Some(p) => assert!(*p < i, "joint {i} has parent {p}"),
            }
        }
    }

    #[test]
    fn hand_joints_hang_from_their_wrist() {
        let left_wrist = joint_index("left_wrist").unwrap();
        for name in [
            "left_index1",
            "left_middle1",
            "left_pinky1",
            "left_ring1",
            "left_thumb1",
        ] {
            assert_eq!(
                PARENTS[joint_index(name).unwrap()],
                Some(left_wrist),
                "{name}"
            );
        }
    }
}
