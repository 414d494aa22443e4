//! Human forward kinematics on the SMPL-X joint tree: the 55 joint transforms of a pose, and the
//! 21 hand keypoints per hand in MediaPipe order.
//!
//! # Frame convention
//! Everything here is in **SMPL-X's own frame**: **x = the subject's left, y = up, z = forward**
//! (the body faces +z; right-handed). The rest pose (all 165 pose values zero) is SMPL-X's
//! T-pose: legs straight, arms straight out sideways along ±x (the left arm along +x), palms
//! down (−y), thumbs forward (+z), fingers straight and together. A joint's rest frame is
//! parallel to the world frame, so a joint's world rotation is the product of the local
//! (axis-angle) rotations from the root down, exactly as `smplx` computes its `A` matrices.
//!
//! # Forward kinematics
//! For joint `j` with parent `p`, rest position `J_j` and local rotation `R_j = exp(pose[3j..3j+3])`:
//!
//! ```text
//! G_0 = R_0,                 t_0 = J_0 + trans
//! G_j = G_p R_j,             t_j = t_p + G_p (J_j − J_p)
//! ```
//!
//! `(G_j, t_j)` is joint `j`'s world transform ([`HumanSkeleton::forward`]), the same as the
//! rotation part and the posed joint location of smplx's `batch_rigid_transform` (linear blend
//! skinning of the mesh is not done: joints only).
//!
//! # Skeletons
//! * [`HumanSkeleton::default_adult`] (also `Default`): a built-in skeleton from anthropometric
//!   proportions, 1.70 m tall ([`HumanSkeleton::with_stature`] for another height). The table of
//!   every proportion and its source is in the docs of [`HumanSkeleton::with_stature`].
//! * [`HumanSkeleton::from_smplx_model`]: the joints of a licensed SMPL-X model file for a body
//!   shape, `J = J_regressor · (v_template + shapedirs · β)`, from plain arrays (the `.npz` reader
//!   is elsewhere).
//! * [`HumanSkeleton::from_joint_positions`]: any 55 rest joint positions (e.g. a skeleton with a
//!   robot's proportions).
//!
//! # Fingertips and the hand mean
//! SMPL-X's fingertips are mesh vertices; with joints only, each fingertip is the last joint
//! (DIP, thumb IP) moved along the rest direction of the last phalanx by a **tip length** (the
//! distal phalanx). The built-in skeleton uses Buchholz et al.'s distal phalanx lengths; for the
//! other constructors the tip length is the length of the middle phalanx (thumb: proximal
//! phalanx) times Buchholz's distal-to-middle (thumb: distal-to-proximal) ratio.
//!
//! Hand poses fitted with `flat_hand_mean = false` (the smplx default, SignAvatars, SOKE,
//! SignBot) are **offsets from the mean hand** of the model file (`hands_meanl`, `hands_meanr`).
//! [`HumanSkeleton::hand_keypoints`] adds the mean when the pose is mean-relative and refuses
//! ([`SkeletonError::MissingHandMean`]) when the skeleton carries none (the built-in skeleton
//! never does; give it one with [`HumanSkeleton::with_hands_mean`]). It never guesses.
//! [`HumanSkeleton::forward`] applies the pose values as given (flat convention).

use nalgebra::{Matrix3, Vector3};

use super::smplx::{JOINT_COUNT, PARENTS};
use crate::side::Side;
use crate::spatial::{axis_angle_rotation, Se3};

/// Number of keypoints per hand (MediaPipe / OpenPose / manopth order).
pub const HAND_KEYPOINT_COUNT: usize = 21;

/// Pose values per hand (15 joints × axis-angle).
pub const HAND_POSE_VALUES: usize = 45;

/// The default stature of [`HumanSkeleton::default_adult`] \[m\].
pub const DEFAULT_STATURE: f64 = 1.70;

/// First pose value of the left hand block in the 165-value full pose (joint 25).
const LEFT_HAND_POSE_START: usize = 25 * 3;
/// First pose value of the right hand block (joint 40).
const RIGHT_HAND_POSE_START: usize = 40 * 3;

/// Per hand, the SMPL-X joint of the 20 non-wrist keypoints in MediaPipe order (finger by
/// finger: thumb, index, middle, ring, little; proximal to distal), with `None` for a fingertip.
/// Left hand; the right hand's joints are 15 higher.
const MEDIAPIPE_LEFT: [Option<usize>; 20] = [
    Some(37), // thumb1 (CMC)
    Some(38), // thumb2 (MCP)
    Some(39), // thumb3 (IP)
    None,     // thumb tip
    Some(25), // index1 (MCP)
    Some(26), // index2 (PIP)
    Some(27), // index3 (DIP)
    None,     // index tip
    Some(28), // middle1
    Some(29), // middle2
    Some(30), // middle3
    None,     // middle tip
    Some(34), // ring1
    Some(35), // ring2
    Some(36), // ring3
    None,     // ring tip
    Some(31), // pinky1
    Some(32), // pinky2
    Some(33), // pinky3
    None,     // little tip
];

/// The last joint of each finger, in MediaPipe finger order (thumb, index, middle, ring,
/// little), left hand; the fingertip hangs from it.
const TIP_PARENT_LEFT: [usize; 5] = [39, 27, 30, 36, 33];
/// The joint before it (the tip extends the segment `TIP_GRANDPARENT → TIP_PARENT`).
const TIP_GRANDPARENT_LEFT: [usize; 5] = [38, 26, 29, 35, 32];

/// Buchholz, Armstrong & Goldstein (1992), "Anthropometric data for describing the kinematics of
/// the human hand", Ergonomics 35(3):261–273, segment lengths as fractions of hand length, in
/// MediaPipe finger order (thumb, index, middle, ring, little): `[metacarpal, proximal, middle,
/// distal]`; the thumb has no middle phalanx (0).
const BUCHHOLZ: [[f64; 4]; 5] = [
    [0.251, 0.196, 0.0, 0.158],
    [0.463, 0.245, 0.143, 0.097],
    [0.446, 0.266, 0.170, 0.108],
    [0.421, 0.244, 0.165, 0.107],
    [0.414, 0.204, 0.117, 0.093],
];

/// Why a skeleton cannot be built or a pose not evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SkeletonError {
    /// An array of the wrong length.
    #[error("{what} has {got} values, expected {expected}")]
    Shape {
        /// Which array.
        what: &'static str,
        /// Values found.
        got: usize,
        /// Values expected.
        expected: usize,
    },
    /// A NaN or infinite value.
    #[error("{what} is not finite at index {index} ({value})")]
    NonFinite {
        /// Which array.
        what: &'static str,
        /// Index of the value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// More shape parameters than the model's shape space has.
    #[error("betas has {got} values but shapedirs has only {available} shape components")]
    TooManyBetas {
        /// Betas given.
        got: usize,
        /// Components in `shapedirs`.
        available: usize,
    },
    /// The hand pose is relative to the SMPL-X mean hand but the skeleton has no mean to add.
    #[error(
        "the {} hand pose is an offset from the SMPL-X mean hand (flat_hand_mean = false) but \
         this skeleton carries no hand mean; load hands_meanl/hands_meanr from the SMPL-X model \
         file (HumanSkeleton::with_hands_mean) or use flat-hand (absolute) poses",
        side_name(*side)
    )]
    MissingHandMean {
        /// Which hand.
        side: Side,
    },
}

fn side_name(side: Side) -> &'static str {
    match side {
        Side::Left => "left",
        Side::Right => "right",
    }
}

/// A human skeleton on the SMPL-X joint tree: rest joint positions, fingertip positions, two
/// face landmarks and optionally the SMPL-X mean hand poses. See the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
pub struct HumanSkeleton {
    /// Rest (T-pose) position of every joint, SMPL-X frame \[m\].
    rest: [Vector3<f64>; JOINT_COUNT],
    /// Rest offset of every joint from its parent (the pelvis: its rest position).
    offsets: [Vector3<f64>; JOINT_COUNT],
    /// Rest fingertip positions per hand (`[left, right]`), MediaPipe finger order.
    tips: [[Vector3<f64>; 5]; 2],
    /// Rest position of the chin (gnathion), carried by the head joint.
    chin: Vector3<f64>,
    /// Rest position of the centre of the head, carried by the head joint.
    head_centre: Vector3<f64>,
    /// `hands_meanl`, `hands_meanr` of the SMPL-X model file, when known.
    hands_mean: Option<Box<[[f64; HAND_POSE_VALUES]; 2]>>,
    /// The stature of a built-in skeleton.
    stature: Option<f64>,
}

impl Default for HumanSkeleton {
    fn default() -> Self {
        Self::default_adult()
    }
}

impl HumanSkeleton {
    /// The built-in 1.70 m adult ([`DEFAULT_STATURE`]); see [`Self::with_stature`].
    pub fn default_adult() -> Self {
        Self::with_stature(DEFAULT_STATURE)
    }

    /// The built-in skeleton scaled to stature `h` \[m\] (every length is a fraction of `h`).
    ///
    /// SMPL-X frame (x left, y up, z forward), rest T-pose, soles at y = 0, the midline at
    /// x = 0, the hip and ankle joint centres at z = 0. The right side mirrors the left (x → −x).
    /// Sources: **D&C** = Drillis & Contini (1966), *Body segment parameters*, as reproduced in
    /// Winter, *Biomechanics and Motor Control of Human Movement* (4th ed., 2009), Fig. 4.1
    /// (segment lengths and landmark heights as fractions of stature H); **B92** = Buchholz,
    /// Armstrong & Goldstein (1992), Ergonomics 35(3) (hand segment lengths as fractions of hand
    /// length HL); **ANSUR** = Gordon et al. (1989), 1988 Anthropometric Survey of U.S. Army
    /// Personnel (hand breadth ≈ 0.46 HL, mean of the male and female means); **IPD** = Dodgson
    /// (2004), "Variation and extrema of human interpupillary distance" (mean adult IPD ≈ 63 mm).
    /// **est.** marks a modelling estimate with no published source (joint-centre placements that
    /// the tables do not give); they only shape positions, never the rotations retargeting
    /// transfers.
    ///
    /// | quantity | value | source |
    /// |---|---|---|
    /// | ankle joint height | 0.039 H | D&C |
    /// | knee joint height (shank 0.246 H) | 0.285 H | D&C |
    /// | hip joint height (thigh 0.245 H) | 0.530 H | D&C |
    /// | hip joint centres apart | 0.0955 H (half the hip breadth 0.191 H) | D&C, est. |
    /// | pelvis (root) joint | 0.040 H above the hip joints, midline | est. |
    /// | spine1, spine2 | 0.615 H, 0.665 H, midline | est. |
    /// | spine3 | chest height 0.720 H | D&C |
    /// | shoulder joint height (upper arm 0.186 H) | 0.818 H | D&C |
    /// | shoulder joints apart | 0.219 H (biacromial 0.259 H less 0.02 H a side) | D&C, est. |
    /// | collar joints | ±0.045 H, 0.830 H | est. |
    /// | neck joint | 0.845 H | est. |
    /// | head joint | 0.903 H (midway between chin 0.870 H and eye 0.936 H) | D&C, est. |
    /// | jaw joint | 0.880 H, 0.02 H forward | est. |
    /// | eye joints | 0.936 H, ±31.5 mm, 0.05 H forward | D&C, IPD, est. |
    /// | chin landmark (gnathion) | 0.870 H, 0.06 H forward | D&C, est. |
    /// | head-centre landmark | 0.935 H (midway between chin and vertex), 0.01 H forward | D&C, est. |
    /// | elbow, wrist (arms along ±x) | shoulder + 0.186 H, + 0.146 H | D&C |
    /// | foot joints (ball of the foot) | 0.073 H forward of the ankle, 0.015 H high | D&C foot 0.152 H, est. |
    /// | hand length HL | 0.108 H | D&C |
    /// | finger MCPs | metacarpal length from the wrist along the hand | B92 |
    /// | MCP spacing | 0.11 HL (index +1, middle 0, ring −1, little −2 towards the thumb side) | ANSUR breadth, est. |
    /// | phalanges, fingertips | proximal, middle, distal lengths | B92 |
    /// | thumb CMC | 0.10 HL along the hand, 0.08 HL towards the thumb, 0.03 HL palmar | est. |
    /// | thumb ray | 40° from the hand axis towards the thumb side, 0.15 palmar tilt | est. |
    /// | thumb MCP, IP, tip | metacarpal 0.251, proximal 0.196, distal 0.158 HL | B92 |
    ///
    /// At 1.70 m: hips 0.901 m, shoulders 1.391 m (0.372 m apart), arm (shoulder → wrist)
    /// 0.564 m, hand 0.184 m.
    pub fn with_stature(h: f64) -> Self {
        let mut rest = [Vector3::zeros(); JOINT_COUNT];
        let hip_x = 0.5 * 0.0955 * h;
        let shoulder_x = 0.5 * 0.259 * h - 0.02 * h;
        let shoulder_y = 0.818 * h;
        for (sign, first) in [(1.0, 1), (-1.0, 2)] {
            // Legs: hip, knee, ankle, foot (left joints 1, 4, 7, 10; right 2, 5, 8, 11).
            rest[first] = Vector3::new(sign * hip_x, 0.530 * h, 0.0);
            rest[first + 3] = Vector3::new(sign * hip_x, 0.285 * h, 0.0);
            rest[first + 6] = Vector3::new(sign * hip_x, 0.039 * h, 0.0);
            rest[first + 9] = Vector3::new(sign * hip_x, 0.015 * h, 0.073 * h);
        }
        rest[0] = Vector3::new(0.0, 0.570 * h, 0.0);
        rest[3] = Vector3::new(0.0, 0.615 * h, 0.0);
        rest[6] = Vector3::new(0.0, 0.665 * h, 0.0);
        rest[9] = Vector3::new(0.0, 0.720 * h, 0.0);
        rest[12] = Vector3::new(0.0, 0.845 * h, 0.0);
        rest[15] = Vector3::new(0.0, 0.903 * h, 0.0);
        rest[22] = Vector3::new(0.0, 0.880 * h, 0.02 * h);
        rest[23] = Vector3::new(0.0315, 0.936 * h, 0.05 * h);
        rest[24] = Vector3::new(-0.0315, 0.936 * h, 0.05 * h);
        for (sign, collar, shoulder, elbow, wrist) in
            [(1.0, 13, 16, 18, 20), (-1.0, 14, 17, 19, 21)]
        {
            rest[collar] = Vector3::new(sign * 0.045 * h, 0.830 * h, 0.0);
            rest[shoulder] = Vector3::new(sign * shoulder_x, shoulder_y, 0.0);
            rest[elbow] = Vector3::new(sign * (shoulder_x + 0.186 * h), shoulder_y, 0.0);
            rest[wrist] = Vector3::new(sign * (shoulder_x + 0.332 * h), shoulder_y, 0.0);
        }
        // Hands. Left hand frame: along the hand +x, towards the thumb +z, palmar −y.
        let hl = 0.108 * h;
        let mut tips = [[Vector3::zeros(); 5]; 2];
        for (side, sign) in [(0usize, 1.0), (1, -1.0)] {
            let wrist = rest[20 + side];
            let shift = side * 15;
            let mirror = |v: Vector3<f64>| Vector3::new(sign * v.x, v.y, v.z);
            // Thumb.
            let tilt = (40.0_f64).to_radians();
            let ray = Vector3::new(tilt.cos(), -0.15, tilt.sin()).normalize();
            let cmc = Vector3::new(0.10, -0.03, 0.08) * hl;
            let b = BUCHHOLZ[0];
            let mcp = cmc + ray * (b[0] * hl);
            let ip = mcp + ray * (b[1] * hl);
            let tip = ip + ray * (b[3] * hl);
            rest[37 + shift] = wrist + mirror(cmc);
            rest[38 + shift] = wrist + mirror(mcp);
            rest[39 + shift] = wrist + mirror(ip);
            tips[side][0] = wrist + mirror(tip);
            // Index, middle, ring, little (MediaPipe fingers 1..5) → SMPL-X first joints.
            for (finger, first, lateral) in
                [(1, 25, 1.0), (2, 28, 0.0), (3, 34, -1.0), (4, 31, -2.0)]
            {
                let b = BUCHHOLZ[finger];
                let z = lateral * 0.11 * hl;
                let mut x = b[0] * hl;
                rest[first + shift] = wrist + mirror(Vector3::new(x, 0.0, z));
                x += b[1] * hl;
                rest[first + 1 + shift] = wrist + mirror(Vector3::new(x, 0.0, z));
                x += b[2] * hl;
                rest[first + 2 + shift] = wrist + mirror(Vector3::new(x, 0.0, z));
                x += b[3] * hl;
                tips[side][finger] = wrist + mirror(Vector3::new(x, 0.0, z));
            }
        }
        let chin = Vector3::new(0.0, 0.870 * h, 0.06 * h);
        let head_centre = Vector3::new(0.0, 0.935 * h, 0.01 * h);
        let mut skeleton = Self::assemble(rest, tips, chin, head_centre);
        skeleton.stature = Some(h);
        skeleton
    }

    /// A skeleton from the 55 rest joint positions (SMPL-X frame, T-pose, `[x, y, z]` per joint in
    /// SMPL-X order). Fingertips extend the last phalanx by Buchholz's distal-to-middle ratio (see
    /// the module docs); the chin and head-centre landmarks are the built-in skeleton's, relative
    /// to the head joint, scaled by the ratio of the pelvis–head distances (set them with
    /// [`Self::set_chin`], [`Self::set_head_centre`]).
    pub fn from_joint_positions(
        positions: &[[f64; 3]; JOINT_COUNT],
    ) -> Result<Self, SkeletonError> {
        let flat: Vec<f64> = positions.iter().flatten().copied().collect();
        check_finite("positions", &flat)?;
        let rest: [Vector3<f64>; JOINT_COUNT] = std::array::from_fn(|j| {
            Vector3::new(positions[j][0], positions[j][1], positions[j][2])
        });
        Ok(Self::from_rest(rest))
    }

    /// The joints of an SMPL-X model for a body shape: `J = J_regressor · (v_template +
    /// shapedirs · β)`, arrays as stored in the model file (row-major):
    ///
    /// * `v_template`: `V × 3` template vertices (SMPL-X: V = 10475);
    /// * `shapedirs`: `V × 3 × B` shape blend shapes (B = 300 + 100 expression components in
    ///   SMPL-X 2020 files, 10 or 400 in others); the first `betas.len()` components are used
    ///   (expression coefficients, which smplx concatenates after 300 shape components, are taken
    ///   as zero);
    /// * `j_regressor`: `55 × V` joint regressor (dense);
    /// * `betas`: the shape coefficients (usually 10).
    ///
    /// Fingertips and face landmarks as in [`Self::from_joint_positions`]. Carries no hand mean;
    /// add `hands_meanl`/`hands_meanr` with [`Self::with_hands_mean`].
    pub fn from_smplx_model(
        v_template: &[f64],
        shapedirs: &[f64],
        j_regressor: &[f64],
        betas: &[f64],
    ) -> Result<Self, SkeletonError> {
        if v_template.is_empty() || !v_template.len().is_multiple_of(3) {
            return Err(SkeletonError::Shape {
                what: "v_template (V × 3)",
                got: v_template.len(),
                expected: 3 * (v_template.len() / 3).max(1),
            });
        }
        let v = v_template.len() / 3;
        if !shapedirs.len().is_multiple_of(3 * v) {
            return Err(SkeletonError::Shape {
                what: "shapedirs (V × 3 × B)",
                got: shapedirs.len(),
                expected: 3 * v * (shapedirs.len() / (3 * v)),
            });
        }
        let components = shapedirs.len() / (3 * v);
        if betas.len() > components {
            return Err(SkeletonError::TooManyBetas {
                got: betas.len(),
                available: components,
            });
        }
        if j_regressor.len() != JOINT_COUNT * v {
            return Err(SkeletonError::Shape {
                what: "j_regressor (55 × V)",
                got: j_regressor.len(),
                expected: JOINT_COUNT * v,
            });
        }
        check_finite("v_template", v_template)?;
        check_finite("shapedirs", shapedirs)?;
        check_finite("j_regressor", j_regressor)?;
        check_finite("betas", betas)?;
        let mut shaped = v_template.to_vec();
        if !betas.is_empty() {
            for (k, value) in shaped.iter_mut().enumerate() {
                let dirs = &shapedirs[k * components..k * components + betas.len()];
                *value += dirs.iter().zip(betas).map(|(d, b)| d * b).sum::<f64>();
            }
        }
        let mut rest = [Vector3::zeros(); JOINT_COUNT];
        for (j, joint) in rest.iter_mut().enumerate() {
            let row = &j_regressor[j * v..(j + 1) * v];
            for (i, &w) in row.iter().enumerate() {
                if w != 0.0 {
                    *joint += Vector3::new(shaped[3 * i], shaped[3 * i + 1], shaped[3 * i + 2]) * w;
                }
            }
        }
        Ok(Self::from_rest(rest))
    }

    /// Adds the SMPL-X mean hand poses (`hands_meanl`, `hands_meanr`: 45 values each, joints
    /// 25–39 and 40–54 in SMPL-X order) from the model file, so that mean-relative hand poses
    /// (`flat_hand_mean = false`) can be evaluated.
    pub fn with_hands_mean(mut self, left: &[f64], right: &[f64]) -> Result<Self, SkeletonError> {
        for (what, values) in [("hands_meanl", left), ("hands_meanr", right)] {
            if values.len() != HAND_POSE_VALUES {
                return Err(SkeletonError::Shape {
                    what,
                    got: values.len(),
                    expected: HAND_POSE_VALUES,
                });
            }
            check_finite(what, values)?;
        }
        let mut mean = Box::new([[0.0; HAND_POSE_VALUES]; 2]);
        mean[0].copy_from_slice(left);
        mean[1].copy_from_slice(right);
        self.hands_mean = Some(mean);
        Ok(self)
    }

    /// The mean hand poses, when the skeleton carries them (`[left, right]`).
    pub fn hands_mean(&self) -> Option<&[[f64; HAND_POSE_VALUES]; 2]> {
        self.hands_mean.as_deref()
    }

    /// The stature of a built-in skeleton \[m\] (`None` for the other constructors).
    pub fn stature(&self) -> Option<f64> {
        self.stature
    }

    /// Rest (T-pose) joint positions, SMPL-X frame.
    pub fn rest_positions(&self) -> &[Vector3<f64>; JOINT_COUNT] {
        &self.rest
    }

    /// Rest fingertip positions of one hand, MediaPipe finger order (thumb, index, middle, ring,
    /// little).
    pub fn rest_fingertips(&self, side: Side) -> &[Vector3<f64>; 5] {
        &self.tips[side.index()]
    }

    /// Rest position of the chin landmark (carried by the head joint).
    pub fn rest_chin(&self) -> Vector3<f64> {
        self.chin
    }

    /// Rest position of the head-centre landmark (carried by the head joint).
    pub fn rest_head_centre(&self) -> Vector3<f64> {
        self.head_centre
    }

    /// Sets the chin landmark's rest position (carried by the head joint).
    pub fn set_chin(&mut self, rest_position: Vector3<f64>) {
        self.chin = rest_position;
    }

    /// Sets the head-centre landmark's rest position (carried by the head joint).
    pub fn set_head_centre(&mut self, rest_position: Vector3<f64>) {
        self.head_centre = rest_position;
    }

    /// Sets a fingertip's rest position (`finger` in MediaPipe order: 0 thumb … 4 little).
    ///
    /// # Panics
    /// If `finger > 4`.
    pub fn set_fingertip(&mut self, side: Side, finger: usize, rest_position: Vector3<f64>) {
        self.tips[side.index()][finger] = rest_position;
    }

    /// World transforms of the 55 joints for a full pose (165 axis-angle values, SMPL-X order,
    /// applied as given) and a root translation. See the module docs for the formula.
    pub fn forward(&self, pose: &[f64], trans: [f64; 3]) -> Result<Vec<Se3>, SkeletonError> {
        let mut out = vec![Se3::identity(); JOINT_COUNT];
        self.forward_into(pose, trans, &mut out)?;
        Ok(out)
    }

    /// [`Self::forward`] into a caller's buffer of 55 transforms (no allocation).
    pub fn forward_into(
        &self,
        pose: &[f64],
        trans: [f64; 3],
        out: &mut [Se3],
    ) -> Result<(), SkeletonError> {
        check_pose(pose)?;
        check_finite("trans", &trans)?;
        let root_rotation = rotation_from_vector(&Vector3::new(pose[0], pose[1], pose[2]));
        let root_position = self.rest[0] + Vector3::new(trans[0], trans[1], trans[2]);
        self.forward_with_root_into(pose, &root_rotation, &root_position, out)
    }

    /// Forward kinematics with the root's world pose given directly (the pose's first three
    /// values, the global orientation, are ignored): `G_0 = root_rotation`,
    /// `t_0 = root_position`. With the identity and the rest pelvis position this gives every
    /// joint relative to the pelvis.
    pub fn forward_with_root_into(
        &self,
        pose: &[f64],
        root_rotation: &Matrix3<f64>,
        root_position: &Vector3<f64>,
        out: &mut [Se3],
    ) -> Result<(), SkeletonError> {
        check_pose(pose)?;
        if out.len() != JOINT_COUNT {
            return Err(SkeletonError::Shape {
                what: "output transforms",
                got: out.len(),
                expected: JOINT_COUNT,
            });
        }
        out[0] = Se3::new(*root_rotation, *root_position);
        for j in 1..JOINT_COUNT {
            let parent = PARENTS[j].expect("only the pelvis has no parent");
            let local =
                rotation_from_vector(&Vector3::new(pose[3 * j], pose[3 * j + 1], pose[3 * j + 2]));
            let p = out[parent];
            out[j] = Se3::new(
                p.rotation * local,
                p.translation + p.rotation * self.offsets[j],
            );
        }
        Ok(())
    }

    /// The 21 keypoints of one hand in the world (SMPL-X frame), MediaPipe order: 0 wrist;
    /// 1–4 thumb CMC, MCP, IP, tip; 5–8 index MCP, PIP, DIP, tip; 9–12 middle; 13–16 ring;
    /// 17–20 little.
    ///
    /// `flat_hand_mean` is the clip's convention ([`crate::motion::SmplxClip::flat_hand_mean`]):
    /// `false` means the hand poses are offsets from the SMPL-X mean hand, which is then added;
    /// without a mean on this skeleton that is [`SkeletonError::MissingHandMean`].
    pub fn hand_keypoints(
        &self,
        pose: &[f64],
        trans: [f64; 3],
        side: Side,
        flat_hand_mean: bool,
    ) -> Result<[[f64; 3]; HAND_KEYPOINT_COUNT], SkeletonError> {
        check_pose(pose)?;
        let mut joints = [Se3::identity(); JOINT_COUNT];
        if flat_hand_mean {
            self.forward_into(pose, trans, &mut joints)?;
        } else {
            let Some(mean) = self.hands_mean.as_deref() else {
                return Err(SkeletonError::MissingHandMean { side });
            };
            let mut absolute = [0.0; JOINT_COUNT * 3];
            absolute.copy_from_slice(pose);
            let start = match side {
                Side::Left => LEFT_HAND_POSE_START,
                Side::Right => RIGHT_HAND_POSE_START,
            };
            for (k, m) in mean[side.index()].iter().enumerate() {
                absolute[start + k] += m;
            }
            self.forward_into(&absolute, trans, &mut joints)?;
        }
        Ok(self.hand_keypoints_from(&joints, side))
    }

    /// The 21 hand keypoints from joint transforms already computed (by [`Self::forward`] with
    /// absolute hand poses; the caller answers for the hand-mean convention).
    ///
    /// # Panics
    /// If `joints` has fewer than 55 transforms.
    pub fn hand_keypoints_from(
        &self,
        joints: &[Se3],
        side: Side,
    ) -> [[f64; 3]; HAND_KEYPOINT_COUNT] {
        let s = side.index();
        let shift = 15 * s;
        let wrist = &joints[20 + s];
        let mut out = [[0.0; 3]; HAND_KEYPOINT_COUNT];
        out[0] = wrist.translation.into();
        let mut finger = 0;
        for (k, joint) in MEDIAPIPE_LEFT.iter().enumerate() {
            let p = match joint {
                Some(j) => joints[j + shift].translation,
                None => {
                    let parent = TIP_PARENT_LEFT[finger] + shift;
                    finger += 1;
                    joints[parent].transform_point(&(self.tips[s][finger - 1] - self.rest[parent]))
                }
            };
            out[k + 1] = p.into();
        }
        out
    }

    /// The chin landmark in the world for joint transforms from [`Self::forward`].
    pub fn chin(&self, joints: &[Se3]) -> Vector3<f64> {
        joints[15].transform_point(&(self.chin - self.rest[15]))
    }

    /// The head-centre landmark in the world for joint transforms from [`Self::forward`].
    pub fn head_centre(&self, joints: &[Se3]) -> Vector3<f64> {
        joints[15].transform_point(&(self.head_centre - self.rest[15]))
    }

    /// The rest offset of the palm centre from the wrist joint: half way from the wrist to the
    /// middle-finger MCP (joint `middle1`). In the wrist's rest frame (= world axes).
    pub fn palm_centre_offset(&self, side: Side) -> Vector3<f64> {
        let s = side.index();
        0.5 * (self.rest[28 + 15 * s] - self.rest[20 + s])
    }

    /// The palm centre in the world for joint transforms from [`Self::forward`].
    pub fn palm_centre(&self, joints: &[Se3], side: Side) -> Vector3<f64> {
        let s = side.index();
        joints[20 + s].transform_point(&self.palm_centre_offset(side))
    }

    /// Internal constructor from rest positions: Buchholz fingertips, scaled landmarks.
    fn from_rest(rest: [Vector3<f64>; JOINT_COUNT]) -> Self {
        let mut tips = [[Vector3::zeros(); 5]; 2];
        for (s, side_tips) in tips.iter_mut().enumerate() {
            for (finger, tip) in side_tips.iter_mut().enumerate() {
                let last = TIP_PARENT_LEFT[finger] + 15 * s;
                let before = TIP_GRANDPARENT_LEFT[finger] + 15 * s;
                let b = BUCHHOLZ[finger];
                // Thumb: distal / proximal phalanx; fingers: distal / middle phalanx.
                let ratio = if finger == 0 {
                    b[3] / b[1]
                } else {
                    b[3] / b[2]
                };
                *tip = rest[last] + (rest[last] - rest[before]) * ratio;
            }
        }
        let reference = Self::default_adult();
        let ref_span = (reference.rest[15] - reference.rest[0]).norm();
        let span = (rest[15] - rest[0]).norm();
        let scale = if ref_span > 0.0 && span > 0.0 {
            span / ref_span
        } else {
            1.0
        };
        let chin = rest[15] + (reference.chin - reference.rest[15]) * scale;
        let head_centre = rest[15] + (reference.head_centre - reference.rest[15]) * scale;
        Self::assemble(rest, tips, chin, head_centre)
    }

    fn assemble(
        rest: [Vector3<f64>; JOINT_COUNT],
        tips: [[Vector3<f64>; 5]; 2],
        chin: Vector3<f64>,
        head_centre: Vector3<f64>,
    ) -> Self {
        let offsets = std::array::from_fn(|j| match PARENTS[j] {
            Some(p) => rest[j] - rest[p],
            None => rest[j],
        });
        Self {
            rest,
            offsets,
            tips,
            chin,
            head_centre,
            hands_mean: None,
            stature: None,
        }
    }
}

fn check_pose(pose: &[f64]) -> Result<(), SkeletonError> {
    if pose.len() != JOINT_COUNT * 3 {
        return Err(SkeletonError::Shape {
            what: "pose",
            got: pose.len(),
            expected: JOINT_COUNT * 3,
        });
    }
    check_finite("pose", pose)
}

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), SkeletonError> {
    match values.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SkeletonError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// The rotation matrix of a rotation vector (axis × angle).
pub fn rotation_from_vector(v: &Vector3<f64>) -> Matrix3<f64> {
    let angle = v.norm();
    if angle < 1e-12 {
        // First order; exact to rounding at this size.
        Matrix3::new(1.0, -v.z, v.y, v.z, 1.0, -v.x, -v.y, v.x, 1.0)
    } else {
        axis_angle_rotation(&(v / angle), angle)
    }
}

/// The rotation vector (axis × angle, angle in \[0, π\]) of a rotation matrix; accurate near 0
/// and near π.
pub fn rotation_to_vector(m: &Matrix3<f64>) -> Vector3<f64> {
    // v = sin θ · axis.
    let v = 0.5
        * Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        );
    let c = 0.5 * (m.trace() - 1.0);
    let s = v.norm();
    let angle = s.atan2(c);
    if c > -0.9 {
        if s < 1e-300 {
            return Vector3::zeros();
        }
        return v * (angle / s);
    }
    // Near π the antisymmetric part vanishes: the axis from the symmetric part,
    // (R + Rᵀ)/2 − c I = (1 − c) a aᵀ.
    let b = 0.5 * (m + m.transpose()) - Matrix3::identity() * c;
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let mut axis = b.column(k) / b[(k, k)].max(1e-300).sqrt();
    axis.normalize_mut();
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis * angle
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::smplx::JOINT_NAMES;

    #[test]
    fn mediapipe_table_names_the_right_joints() {
        let names: Vec<&str> = MEDIAPIPE_LEFT
            .iter()
            .flatten()
            .map(|&j| JOINT_NAMES[j])
            .collect();
        assert_eq!(
            names,
            [
                "left_thumb1",
                "left_thumb2",
                "left_thumb3",
                "left_index1",
                "left_index2",
                "left_index3",
                "left_middle1",
                "left_middle2",
                "left_middle3",
                "left_ring1",
                "left_ring2",
                "left_ring3",
                "left_pinky1",
                "left_pinky2",
                "left_pinky3"
            ]
        );
        for (f, (&a, &b)) in TIP_PARENT_LEFT
            .iter()
            .zip(&TIP_GRANDPARENT_LEFT)
            .enumerate()
        {
            assert_eq!(PARENTS[a], Some(b), "finger {f}");
            assert_eq!(
                JOINT_NAMES[a + 15].replace("right", "left"),
                JOINT_NAMES[a],
                "finger {f}"
            );
        }
    }

    #[test]
    fn default_skeleton_has_the_documented_proportions() {
        let s = HumanSkeleton::default_adult();
        let r = s.rest_positions();
        let h = DEFAULT_STATURE;
        assert!((r[16].y - 0.818 * h).abs() < 1e-12);
        assert!(((r[18] - r[16]).norm() - 0.186 * h).abs() < 1e-12);
        assert!(((r[20] - r[18]).norm() - 0.146 * h).abs() < 1e-12);
        assert!(((r[4] - r[1]).norm() - 0.245 * h).abs() < 1e-12);
        assert!(((r[7] - r[4]).norm() - 0.246 * h).abs() < 1e-12);
        // Hand length: wrist to middle fingertip = 0.99 HL (Buchholz's segments sum to 0.990).
        let tip = s.rest_fingertips(Side::Left)[2];
        assert!(((tip - r[20]).norm() - 0.990 * 0.108 * h).abs() < 1e-12);
        // Mirror symmetry.
        for j in 0..JOINT_COUNT {
            let name = JOINT_NAMES[j];
            let Some(other) = (if name.starts_with("left") {
                crate::motion::smplx::joint_index(&name.replacen("left", "right", 1))
            } else {
                None
            }) else {
                continue;
            };
            let (a, b) = (r[j], r[other]);
            assert!(
                (a.x + b.x).abs() < 1e-12 && a.y == b.y && a.z == b.z,
                "{name}"
            );
        }
        // The left arm points along +x, the thumb forward.
        assert!(r[20].x > r[16].x);
        assert!(r[38].z > r[20].z);
    }

    #[test]
    fn rotation_vector_round_trips_near_zero_and_pi() {
        for v in [
            Vector3::new(1e-9, -2e-9, 3e-10),
            Vector3::new(0.3, -0.2, 0.9),
            Vector3::new(0.0, std::f64::consts::PI - 1e-9, 0.0),
            Vector3::new(1.0, 1.0, 1.0).normalize() * (std::f64::consts::PI - 1e-6),
        ] {
            let back = rotation_to_vector(&rotation_from_vector(&v));
            assert!((back - v).norm() < 1e-9, "{v:?} → {back:?}");
        }
    }
}
