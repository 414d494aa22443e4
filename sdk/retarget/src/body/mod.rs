//! Body retargeting (paper §IV-A): SMPL-X body motion onto a robot by the **dual T-pose** method
//! of poselib/ExBody/SignBot, with an exact decomposition onto the robot's joint axes and an IK
//! refinement of the hand positions.
//!
//! # Frames
//! SMPL-X is **y up, x = the subject's left, z = forward**; robots are **z up, x forward, y
//! left**. A vector changes frame by the cyclic axis permutation
//!
//! ```text
//!           ⎡0 0 1⎤
//! v_robot = ⎢1 0 0⎥ v_smplx        (robot x = SMPL-X z, robot y = SMPL-X x, robot z = SMPL-X y)
//!           ⎣0 1 0⎦
//! ```
//!
//! ([`SMPLX_TO_ROBOT`] = `P`), a rotation of 120° about (1, 1, 1)/√3 — poselib's alignment
//! quaternion (0.5, 0.5, 0.5, 0.5) xyzw of `retarget_smpl_to_h1.json`. A rotation changes frame
//! by conjugation, `R_robot = P R_smplx Pᵀ`.
//!
//! # Method, per frame
//! 1. **Human FK** ([`HumanSkeleton`]): the world rotation `G_j` of every SMPL-X joint. In
//!    [`RootMode::Fixed`] the root is replaced by the identity, so every `G_j` is relative to the
//!    pelvis; in [`RootMode::Follow`] the clip's world is first rotated into SMPL-X's canonical
//!    frame by [`BodyRetargetOptions::clip_to_smplx`].
//! 2. **Rotation transfer** (poselib `retarget_to`, its global-rotation step): the SMPL-X rest
//!    pose is the human T-pose with `G_j,T = I`, so the change of joint `j` from its T-pose is
//!    `ΔG_j = P G_j Pᵀ` in robot axes, and the target world rotation of the robot link that the
//!    entry's joints drive (the child link of its last joint) is `R*_L = ΔG_j R_L,T`, with
//!    `R_L,T` that link's world rotation at the manifest's T-pose (`[retarget.body] tpose`, root
//!    at the identity). Both T-poses are the same posture (arms out sideways, palms down,
//!    thumbs forward), so equal rotation changes mean equal postures.
//! 3. **Decomposition**: entries are processed from the root outward, so the parent link of an
//!    entry's first joint already has its final world rotation `R_parent`; the entry's joints must
//!    produce the local rotation `R_rel* = R_parentᵀ R*_L`. Written as a product of exponentials
//!    in the parent frame, `R_rel(θ) = R(w₁,θ₁) ⋯ R(w_n,θ_n) M` with `w_k` the joint axes and `M`
//!    the chain's rotation at θ = 0, the entry solves `R(w₁,θ₁) ⋯ R(w_n,θ_n) = T := R_rel* Mᵀ`:
//!    * **3 joints**: exactly, for general (non-orthogonal) axes — e.g. the H1 shoulder, whose
//!      pitch axis is tilted 25° — by the Paden–Kahan subproblems: `R₁R₂ w₃ = T w₃` is
//!      subproblem 2 (two rotations about intersecting axes taking `w₃` to `T w₃`: up to two
//!      solutions `(θ₁, θ₂)`), then `θ₃` from `R(w₃,θ₃) = R₂ᵀR₁ᵀT` (subproblem 1). At gimbal
//!      lock (`R₂w₃ ∥ w₁`) `θ₁` keeps its previous value. When `T w₃` is out of reach (axes that
//!      do not cover SO(3)) the closed form seeds a least-squares solve.
//!    * **1 joint**: the least-squares projection `θ = atan2(w·vee(T − Tᵀ), tr T − wᵀTw)`
//!      (the angle maximising `tr(R(w,θ)ᵀT)`, i.e. closest in Frobenius norm).
//!    * **2 joints** (and more than 3): least squares, Gauss–Newton from a closed-form seed
//!      (align the second axis, project the rest) and from the previous frame, best kept.
//!
//!    Every solution is polished by a projected Gauss–Newton / Levenberg–Marquardt iteration on
//!    the rotation error `e = log(T R(θ)ᵀ)` with the analytic Jacobian
//!    `[w₁, R₁w₂, R₁R₂w₃, …]`, within the joint limits. **Continuity**: each angle is unwrapped
//!    to the 2π-branch nearest the previous frame (the default pose before the first frame) and
//!    the solution branch nearest the previous frame is taken, preferring branches within the
//!    limits. **Limits** are respected: a solution outside is clamped (to the nearer limit on the
//!    circle), the other joints of the entry re-solved around it, and the clamp is counted in the
//!    [`BodyRetargetReport`].
//! 4. **IK refinement** ([`IkOptions`], on by default): rotation transfer preserves angles, not
//!    positions, so with different bone lengths hand-to-face and hand-to-hand contacts drift. Per
//!    arm the robot's **hand point** `p` ([`HandPoint`]: the palm centre by default) gets a target
//!    blended from three *anchors* (human quantities in robot axes; `W`, `P` the human wrist and
//!    hand point, `k` the arm-length ratio robot/human, measured shoulder centre → wrist centre
//!    at the T-pose):
//!    * **shoulder** (torso-relative, weight 1): `r_sh + C k (W − h_sh) + R_hand o` — the human
//!      wrist scaled about the shoulder, plus the robot's own hand offset `o` turned by the
//!      transferred hand rotation; `C` is a fixed rotation (in the shoulder's parent link) taking
//!      the human T-pose arm direction onto the robot's, so that the T-pose is its own target;
//!    * **face** ([`FaceAnchor`]): `r_face + k (P − h_face)`;
//!    * **other hand**: the relative target `p_L − p_R = k (P_L − P_R)` (it couples the arms).
//!
//!    The face and hand anchors are contact anchors: their weight `(ρ²/(d² + (ρ/10)²))²`
//!    ([`IkOptions::contact_radius`] ρ, `d` the human hand point's distance to the anchor) is
//!    10⁴ in contact, 1 at `d = ρ` and negligible beyond a few ρ, so a human hand at the chin
//!    gives a robot hand at the robot's chin while signs away from the body keep the
//!    torso-relative target. Damped least squares (Levenberg–Marquardt) on the arm joints
//!    (those of the collar, shoulder and elbow entries), with [`kinematics::link_jacobian`], a
//!    few iterations, clamped to the limits, with a posture prior towards the rotation-transfer
//!    solution that fades out in contact ([`IkOptions::posture_weight`]). The hand's world
//!    orientation from step 2 is kept (the wrist entries are decomposed again afterwards), so the
//!    hand point moves with the wrist centre. A pose whose hand points already meet their
//!    targets (a human with the robot's proportions) is not moved.
//! 5. **Root** ([`RootMode`]): `Fixed` (default; SignBot keeps the lower body in a fixed stance,
//!    its `data_process_body.py`): the root stays at the spawn height, upright, facing +x, and leg entries
//!    (all DoFs in [`JointGroup::Legs`]) stay at the default pose. `Follow`: the root rotation is
//!    the human pelvis's (`R_root = P G_0 Pᵀ`) and its position the spawn position plus the
//!    pelvis displacement since the first frame scaled by the leg-length ratio (the arm ratio for
//!    a robot without leg entries); a wheeled base keeps only the heading and the planar motion.
//!
//! DoFs not in the map (and legs in `Fixed` mode) stay at the embodiment's default pose; hand DoFs
//! are filled by a [`HandStage`] when one is given (e.g. a closure around
//! [`crate::hand::HandRetargeter`]), else they stay at the default pose.
//!
//! # Whole clips
//! [`retarget_clip`] resamples the clip to the embodiment's control rate (per joint slerp of the
//! local rotations, linear root translation), retargets every frame, then computes q̂̇ and the
//! root velocities by central finite differences (one-sided at the ends; the angular velocity
//! from `log(R_{k+1} R_{k−1}ᵀ)`), and the keypoints by the robot's forward kinematics.
//!
//! # Example
//! ```
//! use signbot_core::embodiment::EmbodimentSpec;
//! use signbot_core::motion::{skeleton::HumanSkeleton, SmplxClip, POSE_VALUES};
//! use signbot_retarget::body::{retarget_clip, BodyRetargetOptions};
//!
//! let spec = EmbodimentSpec::from_manifest_file(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/../../embodiments/h1/h1.toml"
//! ))?;
//! let clip = SmplxClip {
//!     fps: 25.0,
//!     poses: vec![0.0; 10 * POSE_VALUES],
//!     trans: vec![0.0; 10 * 3],
//!     betas: vec![0.0; 10],
//!     flat_hand_mean: true,
//!     text: None,
//! };
//! let skeleton = HumanSkeleton::default_adult();
//! let reference = retarget_clip(&spec, &skeleton, &clip, &BodyRetargetOptions::default())?;
//! assert_eq!(reference.fps, 50.0);
//! assert_eq!(reference.frames(), 19); // 0.36 s at 50 Hz
//! // The SMPL-X rest pose is the T-pose: the shoulders roll out to ±90°.
//! let roll = spec.model().dof_id("left_shoulder_roll_joint").unwrap();
//! assert!((reference.q(0)[roll] - std::f64::consts::FRAC_PI_2).abs() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod analytic;
mod config;
mod ik;
mod matched;
mod resample;

use std::error::Error;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use signbot_core::embodiment::{EmbodimentSpec, JointGroup, LowerBodyKind};
use signbot_core::kinematics;
use signbot_core::model::{BodyMotion, ModelData, RobotModel, StateError};
use signbot_core::motion::skeleton::{
    rotation_from_vector, HumanSkeleton, SkeletonError, HAND_KEYPOINT_COUNT,
};
use signbot_core::motion::smplx::JOINT_COUNT;
use signbot_core::motion::{ClipError, POSE_VALUES};
use signbot_core::side::Side;
use signbot_core::spatial::{axis_angle_rotation, rotate_about_axis, Se3};

use analytic::decompose;
use config::{auto_face, path_axes, resolve_arm, resolve_entry};
pub use config::{
    BodyRetargetOptions, FaceAnchor, FaceLandmark, FacePoint, HandPoint, IkOptions, RootMode,
};
pub use matched::matched_skeleton;
pub(crate) use resample::sample_clip;
pub use resample::{retarget_clip, retarget_clip_with_hands, retarget_clip_with_report};

/// The SMPL-X → robot change of axes `P` (see the module docs): `v_robot = P v_smplx`.
pub const SMPLX_TO_ROBOT: Matrix3<f64> = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);

/// The palm centre as a fraction of the wrist → middle-fingertip distance: half the middle
/// metacarpal over the whole middle ray, 0.5 · 0.446 / 0.990 (Buchholz et al. 1992). The robot's
/// palm centre is placed at this fraction of its wrist centre → middle fingertip.
pub const PALM_CENTRE_FRACTION: f64 = 0.5 * 0.446 / 0.990;

/// Most robot joints one SMPL-X joint may drive.
pub const MAX_ENTRY_DOFS: usize = 6;

/// Joint axes of one entry (the first `dofs.len()` are used).
type Axes = [Vector3<f64>; MAX_ENTRY_DOFS];

/// Why body retargeting failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BodyRetargetError {
    /// The clip is malformed.
    #[error("invalid clip: {source}")]
    InvalidClip {
        /// What is wrong with it.
        source: ClipError,
    },
    /// The embodiment's manifest has no `[retarget.body]` table.
    #[error("embodiment '{embodiment}' has no body retargeting map ([retarget.body])")]
    NoBodyMap {
        /// The embodiment's name.
        embodiment: String,
    },
    /// The map names an SMPL-X joint index that does not exist.
    #[error("the body map names SMPL-X joint {index}; SMPL-X has {JOINT_COUNT} joints")]
    UnknownSmplxJoint {
        /// The index.
        index: usize,
    },
    /// A map entry the retargeter cannot handle (joint type, chain shape, size).
    #[error("body map entry '{joint}': {reason}")]
    UnsupportedEntry {
        /// The SMPL-X joint of the entry.
        joint: &'static str,
        /// Why.
        reason: String,
    },
    /// An option that does not fit the embodiment.
    #[error("option {option}: {reason}")]
    InvalidOption {
        /// Which option.
        option: &'static str,
        /// Why.
        reason: String,
    },
    /// The rotation of an SMPL-X joint could not be decomposed onto its robot joints.
    #[error(
        "the rotation of SMPL-X joint '{joint}' could not be decomposed onto its robot joints at \
         frame {frame}: residual {residual:.3e} rad after {iterations} iterations"
    )]
    DecompositionFailed {
        /// The SMPL-X joint.
        joint: &'static str,
        /// The (output) frame.
        frame: usize,
        /// The rotation error left \[rad\].
        residual: f64,
        /// Gauss–Newton iterations spent.
        iterations: usize,
    },
    /// The clip at the control rate would have more frames than
    /// [`signbot_core::limits::MAX_FRAMES`] (a long clip at an absurdly low frame rate):
    /// refused before anything is allocated for them.
    #[error("{detail}")]
    TooManyFrames {
        /// The duration, the rate and the frames they make.
        detail: String,
    },
    /// The human pose could not be evaluated.
    #[error("human skeleton: {source}")]
    Skeleton {
        /// The skeleton's error.
        source: SkeletonError,
    },
    /// The robot's kinematics rejected a configuration.
    #[error("robot kinematics: {source}")]
    Kinematics {
        /// The kinematics error.
        source: StateError,
    },
    /// The hand stage reported an error.
    #[error("hand stage at frame {frame}: {source}")]
    Hands {
        /// The (output) frame.
        frame: usize,
        /// Its error.
        source: Box<dyn Error + Send + Sync>,
    },
    /// An embodiment without a body map, retargeted by its keypoints ([`crate::position`]),
    /// failed.
    #[error("keypoint retargeting: {source}")]
    Position {
        /// Its error.
        #[source]
        source: Box<crate::position::PositionRetargetError>,
    },
}

impl From<SkeletonError> for BodyRetargetError {
    fn from(source: SkeletonError) -> Self {
        Self::Skeleton { source }
    }
}

impl From<StateError> for BodyRetargetError {
    fn from(source: StateError) -> Self {
        Self::Kinematics { source }
    }
}

/// A DoF whose solution had to be clamped to its limits.
#[derive(Debug, Clone, PartialEq)]
pub struct DofClamp {
    /// The DoF (canonical index).
    pub dof: usize,
    /// Its joint name.
    pub name: String,
    /// Frames in which it was clamped.
    pub frames: usize,
    /// The largest excess over the limit \[rad\].
    pub max_excess: f64,
}

/// How well an entry's rotation was reproduced (rotation error of the decomposition).
#[derive(Debug, Clone, PartialEq)]
pub struct EntryResidual {
    /// The SMPL-X joint.
    pub smplx_joint: usize,
    /// Its name.
    pub name: &'static str,
    /// Largest residual over the frames \[rad\].
    pub max: f64,
    /// Mean residual \[rad\].
    pub mean: f64,
}

/// IK statistics of one arm: distance of the hand point from its blended target \[m\].
#[derive(Debug, Clone, PartialEq)]
pub struct IkArmReport {
    /// Which arm.
    pub side: Side,
    /// The arm-length ratio robot/human `k`.
    pub arm_length_ratio: f64,
    /// Mean distance after the rotation transfer, before the IK.
    pub mean_before: f64,
    /// Largest distance before the IK.
    pub max_before: f64,
    /// Mean distance after the IK.
    pub mean_after: f64,
    /// Largest distance after the IK.
    pub max_after: f64,
}

/// What happened while retargeting (clamps, decomposition residuals, IK errors).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BodyRetargetReport {
    /// Frames retargeted.
    pub frames: usize,
    /// DoFs clamped to their limits at least once.
    pub clamps: Vec<DofClamp>,
    /// Per retargeted entry, the rotation error left after the decomposition.
    pub residuals: Vec<EntryResidual>,
    /// Per arm with IK, the hand-point errors (empty without IK).
    pub ik: Vec<IkArmReport>,
}

/// What a [`HandStage`] gets per frame.
#[derive(Debug)]
pub struct HandInput<'a> {
    /// Output frame index.
    pub frame: usize,
    /// Time of the frame \[s\].
    pub time: f64,
    /// The (resampled) SMPL-X full pose, 165 values, in the clip's hand convention.
    pub pose: &'a [f64],
    /// The root translation.
    pub trans: [f64; 3],
    /// The clip's hand convention ([`SmplxClip::flat_hand_mean`]).
    ///
    /// [`SmplxClip::flat_hand_mean`]: signbot_core::motion::SmplxClip::flat_hand_mean
    pub flat_hand_mean: bool,
    /// The human skeleton.
    pub skeleton: &'a HumanSkeleton,
}

impl HandInput<'_> {
    /// The 21 keypoints of one hand (clip world frame, MediaPipe order), with the hand mean
    /// applied as the clip's convention requires ([`HumanSkeleton::hand_keypoints`]).
    pub fn keypoints(&self, side: Side) -> Result<[[f64; 3]; HAND_KEYPOINT_COUNT], SkeletonError> {
        self.skeleton
            .hand_keypoints(self.pose, self.trans, side, self.flat_hand_mean)
    }
}

/// The hook that fills the hand DoFs after the body: given the frame's human input, write the
/// hand joint values into `q` (one value per DoF, canonical order; the body DoFs already hold the
/// body solution). Implemented for closures
/// `FnMut(&HandInput<'_>, &mut [f64]) -> Result<(), Box<dyn Error + Send + Sync>>`.
pub trait HandStage {
    /// Fills the hand DoFs of one frame.
    fn fill(
        &mut self,
        input: &HandInput<'_>,
        q: &mut [f64],
    ) -> Result<(), Box<dyn Error + Send + Sync>>;
}

impl<F> HandStage for F
where
    F: FnMut(&HandInput<'_>, &mut [f64]) -> Result<(), Box<dyn Error + Send + Sync>>,
{
    fn fill(
        &mut self,
        input: &HandInput<'_>,
        q: &mut [f64],
    ) -> Result<(), Box<dyn Error + Send + Sync>> {
        self(input, q)
    }
}

/// One map entry, resolved against the model.
#[derive(Debug, Clone)]
struct Entry {
    smplx: usize,
    name: &'static str,
    dofs: Vec<usize>,
    /// The body each DoF moves.
    bodies: Vec<usize>,
    /// Bodies from the parent link's body (exclusive) to the last DoF's body (inclusive), with
    /// the entry DoF index (position in `dofs`) of the bodies the entry drives.
    path: Vec<(usize, Option<usize>)>,
    parent_link: usize,
    driven_link: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// All DoFs in the legs group.
    legs: bool,
    /// World rotation of the driven link at the T-pose (root at the identity).
    tpose_rotation: Matrix3<f64>,
    /// Axes and `M` when no other moving body lies on the path (else computed per frame).
    constant_axes: Option<(Axes, Matrix3<f64>)>,
    /// The joint centre (least-squares meeting point of the axes; the joint origin for one DoF)
    /// in the world at the T-pose, and in the parent link frame.
    centre_tpose: Vector3<f64>,
    centre_in_parent: Vector3<f64>,
    /// Whether three axes cover SO(3) so that an exact solution always exists.
    covers_so3: bool,
}

/// One arm for the IK refinement.
#[derive(Debug, Clone)]
struct Arm {
    side: Side,
    dofs: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    shoulder_link: usize,
    shoulder_offset: Vector3<f64>,
    forearm_link: usize,
    wrist_offset: Vector3<f64>,
    wrist_entry: usize,
    /// Robot hand point from the wrist centre, in the wrist entry's driven link frame.
    hand_offset: Vector3<f64>,
    /// Human hand point from the wrist joint, wrist frame (SMPL-X axes).
    human_hand_offset: Vector3<f64>,
    human_shoulder: usize,
    human_wrist: usize,
    /// Arm-length ratio robot/human.
    k: f64,
    /// In the shoulder link frame, the rotation taking the human T-pose arm direction
    /// (shoulder → wrist) onto the robot's.
    reach_correction: Matrix3<f64>,
    /// Entries decomposed again after the IK (below the arm joints).
    downstream: Vec<usize>,
}

#[derive(Debug, Clone, Default)]
struct ArmStats {
    sum_before: f64,
    max_before: f64,
    sum_after: f64,
    max_after: f64,
    frames: usize,
}

#[derive(Debug, Clone, Default)]
struct Stats {
    frames: usize,
    clamp_frames: Vec<usize>,
    clamp_excess: Vec<f64>,
    residual_sum: Vec<f64>,
    residual_max: Vec<f64>,
    residual_count: Vec<usize>,
    arms: [ArmStats; 2],
}

/// The body retargeter of one embodiment and one human skeleton: frame by frame, with state
/// (the previous frame, for continuity). [`retarget_clip`] drives it over a clip.
#[derive(Debug, Clone)]
pub struct BodyRetargeter<'a> {
    spec: &'a EmbodimentSpec,
    skeleton: &'a HumanSkeleton,
    options: BodyRetargetOptions,
    entries: Vec<Entry>,
    arms: Vec<Arm>,
    face: Option<FacePoint>,
    /// Root displacement scale (leg ratio, else arm ratio, else 1).
    root_scale: f64,
    data: ModelData,
    default_q: Vec<f64>,
    /// The full configuration (nq) of the current frame.
    q: Vec<f64>,
    /// The joint values of the previous frame (continuity).
    previous: Vec<f64>,
    /// Target world rotation of each entry's driven link in the current frame.
    targets: Vec<Matrix3<f64>>,
    /// Human joints in the SMPL-X frame (scratch) and in robot axes.
    human_smplx: Vec<Se3>,
    human: Vec<Se3>,
    /// Robot-axes pelvis position of the first frame (`Follow`).
    first_pelvis: Option<Vector3<f64>>,
    frame: usize,
    stats: Stats,
    chain: Vec<usize>,
}

impl<'a> BodyRetargeter<'a> {
    /// Resolves the embodiment's body map for `skeleton`.
    pub fn new(
        spec: &'a EmbodimentSpec,
        skeleton: &'a HumanSkeleton,
        options: &BodyRetargetOptions,
    ) -> Result<Self, BodyRetargetError> {
        let map = spec
            .body_retarget()
            .ok_or_else(|| BodyRetargetError::NoBodyMap {
                embodiment: spec.name().to_owned(),
            })?;
        let model = spec.model();
        let nq = model.nq();
        let qo = model.q_offset();
        // The T-pose configuration, root at the identity.
        let mut tpose_q = model.neutral_configuration().as_slice().to_vec();
        tpose_q[qo..].copy_from_slice(&map.tpose);
        let mut data = model.data();
        kinematics::forward_kinematics(model, &mut data, &tpose_q)?;

        let mut entries = Vec::new();
        for e in &map.entries {
            if e.smplx_joint >= JOINT_COUNT {
                return Err(BodyRetargetError::UnknownSmplxJoint {
                    index: e.smplx_joint,
                });
            }
            if e.dofs.is_empty() {
                continue;
            }
            entries.push(resolve_entry(spec, &data, e.smplx_joint, &e.dofs)?);
        }
        // Parents before children: a body's index is larger than its parent's.
        entries.sort_by_key(|e| e.bodies[0]);

        let face = match &options.face {
            FaceAnchor::None => None,
            FaceAnchor::Point(p) => {
                if p.link >= model.links().len() {
                    return Err(BodyRetargetError::InvalidOption {
                        option: "face",
                        reason: format!(
                            "link {} does not exist ({} links)",
                            p.link,
                            model.links().len()
                        ),
                    });
                }
                Some(p.clone())
            }
            FaceAnchor::Auto => auto_face(spec),
        };

        let mut arms = Vec::new();
        for side in [Side::Left, Side::Right] {
            if let Some(arm) = resolve_arm(spec, skeleton, &data, &entries, side, options)? {
                arms.push(arm);
            }
        }

        let rest = skeleton.rest_positions();
        let find = |j: usize| entries.iter().find(|e| e.smplx == j);
        let leg_ratio = (|| {
            // Hip centre → ankle centre at the T-pose (legs straight), when the map has the
            // whole leg (hip, knee, ankle).
            let (hip, _knee, ankle) = (find(1)?, find(4)?, find(7)?);
            let robot = (hip.centre_tpose - ankle.centre_tpose).norm();
            let human = (rest[1] - rest[7]).norm();
            (human > 0.0).then_some(robot / human)
        })();
        let root_scale = leg_ratio
            .or_else(|| {
                (!arms.is_empty())
                    .then(|| arms.iter().map(|a| a.k).sum::<f64>() / arms.len() as f64)
            })
            .unwrap_or(1.0);

        let default_q = spec.default_configuration();
        debug_assert_eq!(default_q.len(), nq);
        let n = entries.len();
        let dof = model.dof();
        let mut this = Self {
            spec,
            skeleton,
            options: options.clone(),
            entries,
            arms,
            face,
            root_scale,
            data,
            q: default_q.clone(),
            previous: default_q[qo..].to_vec(),
            default_q,
            targets: vec![Matrix3::identity(); n],
            human_smplx: vec![Se3::identity(); JOINT_COUNT],
            human: vec![Se3::identity(); JOINT_COUNT],
            first_pelvis: None,
            frame: 0,
            stats: Stats {
                clamp_frames: vec![0; dof],
                clamp_excess: vec![0.0; dof],
                residual_sum: vec![0.0; n],
                residual_max: vec![0.0; n],
                residual_count: vec![0; n],
                ..Stats::default()
            },
            chain: Vec::with_capacity(model.bodies().len()),
        };
        this.reset();
        Ok(this)
    }

    /// Starts a new clip: the previous frame becomes the default pose, the root reference and the
    /// statistics are forgotten.
    pub fn reset(&mut self) {
        let qo = self.spec.model().q_offset();
        self.q.copy_from_slice(&self.default_q);
        self.previous.copy_from_slice(&self.default_q[qo..]);
        self.first_pelvis = None;
        self.frame = 0;
        let s = &mut self.stats;
        s.frames = 0;
        s.clamp_frames.iter_mut().for_each(|v| *v = 0);
        s.clamp_excess.iter_mut().for_each(|v| *v = 0.0);
        s.residual_sum.iter_mut().for_each(|v| *v = 0.0);
        s.residual_max.iter_mut().for_each(|v| *v = 0.0);
        s.residual_count.iter_mut().for_each(|v| *v = 0);
        s.arms = Default::default();
    }

    /// The embodiment.
    pub fn spec(&self) -> &'a EmbodimentSpec {
        self.spec
    }

    /// The human skeleton.
    pub fn skeleton(&self) -> &'a HumanSkeleton {
        self.skeleton
    }

    /// The options in use.
    pub fn options(&self) -> &BodyRetargetOptions {
        &self.options
    }

    /// The full configuration (`nq` values, base first) of the last frame.
    pub fn configuration(&self) -> &[f64] {
        &self.q
    }

    /// Mutable access to the configuration (e.g. to write hand DoFs before the next frame; the
    /// DoF values become the next frame's continuity reference when [`Self::commit`] is called).
    pub fn configuration_mut(&mut self) -> &mut [f64] {
        &mut self.q
    }

    /// Makes the current configuration the continuity reference of the next frame
    /// ([`Self::retarget_frame`] does this itself; call it after editing the configuration).
    pub fn commit(&mut self) {
        let qo = self.spec.model().q_offset();
        self.previous.copy_from_slice(&self.q[qo..]);
    }

    /// The arm-length ratio robot/human of one arm, when that arm has IK.
    pub fn arm_length_ratio(&self, side: Side) -> Option<f64> {
        self.arms.iter().find(|a| a.side == side).map(|a| a.k)
    }

    /// The robot face point in use (from [`BodyRetargetOptions::face`]), if any.
    pub fn face_point(&self) -> Option<&FacePoint> {
        self.face.as_ref()
    }

    /// Robot joint centres at the T-pose (root at the identity, world frame), per SMPL-X joint of
    /// the map: the least-squares meeting point of the joint axes of the entry (the joint origin
    /// for a single joint).
    pub fn joint_centres_tpose(&self) -> Vec<(usize, Vector3<f64>)> {
        self.entries
            .iter()
            .map(|e| (e.smplx, e.centre_tpose))
            .collect()
    }

    /// The robot's hand point ([`HandPoint`]) of one arm for a full configuration `q`, world
    /// frame. `None` when the arm has no IK (no shoulder, elbow and wrist entries).
    pub fn robot_hand_point(&self, q: &[f64], side: Side) -> Option<Vector3<f64>> {
        let arm = self.arms.iter().find(|a| a.side == side)?;
        let model = self.spec.model();
        let forearm = link_world(model, q, arm.forearm_link);
        let driven = link_world(model, q, self.entries[arm.wrist_entry].driven_link);
        Some(forearm.transform_point(&arm.wrist_offset) + driven.rotation * arm.hand_offset)
    }

    /// The robot's face point for a full configuration `q`, world frame.
    pub fn robot_face_point(&self, q: &[f64]) -> Option<Vector3<f64>> {
        let face = self.face.as_ref()?;
        Some(link_world(self.spec.model(), q, face.link).transform_point(&face.offset))
    }

    /// The human hand point ([`HandPoint`]) for joint transforms of [`HumanSkeleton::forward`]
    /// (SMPL-X frame).
    pub fn human_hand_point(&self, joints: &[Se3], side: Side) -> Vector3<f64> {
        let wrist = match side {
            Side::Left => 20,
            Side::Right => 21,
        };
        match self.options.hand_point {
            HandPoint::Wrist => joints[wrist].translation,
            HandPoint::PalmCentre => self.skeleton.palm_centre(joints, side),
        }
    }

    /// Retargets one frame (165 pose values, root translation) and returns the full robot
    /// configuration (`nq` values). Hand DoFs keep their values from the previous call (the
    /// default pose after [`Self::reset`]).
    pub fn retarget_frame(
        &mut self,
        pose: &[f64],
        trans: [f64; 3],
    ) -> Result<&[f64], BodyRetargetError> {
        let model = self.spec.model();
        let qo = model.q_offset();
        self.human_frame(pose, trans)?;
        // Body DoFs back to the default pose; hands keep their last values.
        for (i, &d) in self.default_q[qo..].iter().enumerate() {
            if !matches!(
                self.spec.group_of_dof()[i],
                JointGroup::LeftHand | JointGroup::RightHand
            ) {
                self.q[qo + i] = d;
            }
        }
        self.place_root();
        for e in 0..self.entries.len() {
            if self.options.root == RootMode::Fixed && self.entries[e].legs {
                continue;
            }
            let delta = self.human[self.entries[e].smplx].rotation;
            self.targets[e] = delta * self.entries[e].tpose_rotation;
            self.solve_entry(e, true)?;
        }
        if let Some(ik) = self.options.ik {
            self.refine_arms(&ik)?;
        }
        self.commit();
        self.stats.frames += 1;
        self.frame += 1;
        Ok(&self.q)
    }

    /// The statistics since the last [`Self::reset`].
    pub fn report(&self) -> BodyRetargetReport {
        let model = self.spec.model();
        let s = &self.stats;
        let clamps = (0..model.dof())
            .filter(|&d| s.clamp_frames[d] > 0)
            .map(|d| DofClamp {
                dof: d,
                name: model.joints()[model.dof_joints()[d]].name.clone(),
                frames: s.clamp_frames[d],
                max_excess: s.clamp_excess[d],
            })
            .collect();
        let residuals = self
            .entries
            .iter()
            .enumerate()
            .filter(|(i, _)| s.residual_count[*i] > 0)
            .map(|(i, e)| EntryResidual {
                smplx_joint: e.smplx,
                name: e.name,
                max: s.residual_max[i],
                mean: s.residual_sum[i] / s.residual_count[i] as f64,
            })
            .collect();
        let ik = if self.options.ik.is_some() {
            self.arms
                .iter()
                .map(|a| {
                    let st = &s.arms[a.side.index()];
                    let n = st.frames.max(1) as f64;
                    IkArmReport {
                        side: a.side,
                        arm_length_ratio: a.k,
                        mean_before: st.sum_before / n,
                        max_before: st.max_before,
                        mean_after: st.sum_after / n,
                        max_after: st.max_after,
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        BodyRetargetReport {
            frames: s.frames,
            clamps,
            residuals,
            ik,
        }
    }

    /// World positions of the embodiment's keypoints at the current configuration, appended to
    /// `out` (3 values per keypoint, manifest order).
    pub fn keypoints_into(&mut self, out: &mut Vec<f64>) -> Result<(), BodyRetargetError> {
        let model = self.spec.model();
        kinematics::forward_kinematics(model, &mut self.data, &self.q)?;
        for k in self.spec.keypoints() {
            out.extend_from_slice(k.position(model, &self.data).as_slice());
        }
        Ok(())
    }

    /// Human FK into `self.human` (robot axes).
    fn human_frame(&mut self, pose: &[f64], trans: [f64; 3]) -> Result<(), BodyRetargetError> {
        let rest0 = self.skeleton.rest_positions()[0];
        match self.options.root {
            RootMode::Fixed => {
                if let Some(index) = trans.iter().position(|x| !x.is_finite()) {
                    return Err(SkeletonError::NonFinite {
                        what: "trans",
                        index,
                        value: trans[index],
                    }
                    .into());
                }
                self.skeleton.forward_with_root_into(
                    pose,
                    &Matrix3::identity(),
                    &rest0,
                    &mut self.human_smplx,
                )?
            }
            RootMode::Follow => {
                if pose.len() != POSE_VALUES {
                    return Err(SkeletonError::Shape {
                        what: "pose",
                        got: pose.len(),
                        expected: POSE_VALUES,
                    }
                    .into());
                }
                let c = &self.options.clip_to_smplx;
                let root = rotation_from_vector(&Vector3::new(pose[0], pose[1], pose[2]));
                let t = Vector3::new(trans[0], trans[1], trans[2]);
                self.skeleton.forward_with_root_into(
                    pose,
                    &(c * root),
                    &(c * (rest0 + t)),
                    &mut self.human_smplx,
                )?
            }
        }
        let p = SMPLX_TO_ROBOT;
        let pt = p.transpose();
        for (out, h) in self.human.iter_mut().zip(&self.human_smplx) {
            *out = Se3::new(p * h.rotation * pt, p * h.translation);
        }
        Ok(())
    }

    /// Sets the root coordinates of `self.q` for the current frame.
    fn place_root(&mut self) {
        let model = self.spec.model();
        if !model.is_floating() {
            return;
        }
        let spawn = Vector3::new(0.0, 0.0, self.spec.spawn_height());
        let (rotation, position) = match self.options.root {
            RootMode::Fixed => (Matrix3::identity(), spawn),
            RootMode::Follow => {
                let pelvis = self.human[0].translation;
                let first = *self.first_pelvis.get_or_insert(pelvis);
                let mut displacement = (pelvis - first) * self.root_scale;
                let mut rotation = self.human[0].rotation;
                if self.spec.lower_body() == LowerBodyKind::Wheeled {
                    let forward = rotation.column(0);
                    let yaw = forward.y.atan2(forward.x);
                    rotation = axis_angle_rotation(&Vector3::z(), yaw);
                    displacement.z = 0.0;
                }
                (rotation, spawn + displacement)
            }
        };
        let quat =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rotation));
        self.q[0] = position.x;
        self.q[1] = position.y;
        self.q[2] = position.z;
        self.q[3] = quat.i;
        self.q[4] = quat.j;
        self.q[5] = quat.k;
        self.q[6] = quat.w;
    }

    /// Decomposes entry `e`'s target rotation onto its joints and writes them into `self.q`.
    fn solve_entry(&mut self, e: usize, record: bool) -> Result<(), BodyRetargetError> {
        let model = self.spec.model();
        let qo = model.q_offset();
        let entry = &self.entries[e];
        let parent = link_world_with(model, &self.q, entry.parent_link, &mut self.chain);
        let relative = parent.rotation.transpose() * self.targets[e];
        let (axes, m) = match &entry.constant_axes {
            Some((axes, m)) => (*axes, *m),
            None => path_axes(model, &self.q, entry),
        };
        let target = relative * m.transpose();
        let n = entry.dofs.len();
        let axes = &axes[..n];
        let mut prev = [0.0; MAX_ENTRY_DOFS];
        for (k, &d) in entry.dofs.iter().enumerate() {
            prev[k] = self.previous[d];
        }
        let solution = decompose(axes, &target, &prev[..n], &entry.lower, &entry.upper);
        // Failure: a non-finite result, or an inexact one where an exact one exists (three axes
        // that cover SO(3), nothing clamped). Clamped or unreachable targets are least-squares
        // solutions, reported in the statistics, not errors.
        let clamped = solution.excess[..n].iter().any(|&e| e > 0.0);
        let bad = solution.angles[..n].iter().any(|a| !a.is_finite())
            || !solution.residual.is_finite()
            || (entry.covers_so3 && !clamped && solution.residual > 1e-6);
        if bad {
            return Err(BodyRetargetError::DecompositionFailed {
                joint: entry.name,
                frame: self.frame,
                residual: solution.residual,
                iterations: solution.iterations,
            });
        }
        for (k, &d) in entry.dofs.iter().enumerate() {
            self.q[qo + d] = solution.angles[k];
        }
        if record {
            let s = &mut self.stats;
            s.residual_sum[e] += solution.residual;
            s.residual_max[e] = s.residual_max[e].max(solution.residual);
            s.residual_count[e] += 1;
            for (k, &d) in entry.dofs.iter().enumerate() {
                if solution.excess[k] > 0.0 {
                    s.clamp_frames[d] += 1;
                    s.clamp_excess[d] = s.clamp_excess[d].max(solution.excess[k]);
                }
            }
        }
        Ok(())
    }
}

/// World pose of a link for a full configuration (walks the chain from the root).
fn link_world(model: &RobotModel, q: &[f64], link: usize) -> Se3 {
    let mut chain = Vec::new();
    link_world_with(model, q, link, &mut chain)
}

fn link_world_with(model: &RobotModel, q: &[f64], link: usize, chain: &mut Vec<usize>) -> Se3 {
    let l = &model.links()[link];
    chain.clear();
    let mut b = l.body;
    while let Some(p) = model.bodies()[b].parent {
        chain.push(b);
        b = p;
    }
    let qo = model.q_offset();
    let mut pose = if model.is_floating() {
        let quat =
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
        Se3::from_translation_quaternion(Vector3::new(q[0], q[1], q[2]), &quat)
    } else {
        Se3::identity()
    };
    for &b in chain.iter().rev() {
        let body = &model.bodies()[b];
        let p = &body.placement;
        let angle = body.multiplier * q[qo + body.dof] + body.offset;
        let local = match body.motion {
            BodyMotion::Revolute(axis) => {
                Se3::new(rotate_about_axis(&p.rotation, &axis, angle), p.translation)
            }
            BodyMotion::Prismatic(axis) => {
                Se3::new(p.rotation, p.translation + p.rotation * (axis * angle))
            }
            BodyMotion::Root(_) => Se3::identity(),
        };
        pose = pose.compose(&local);
    }
    pose.compose(&l.placement)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_change_is_poselibs_alignment_quaternion() {
        // (0.5, 0.5, 0.5, 0.5) xyzw: 120° about (1, 1, 1)/√3.
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.5, 0.5, 0.5, 0.5));
        assert!((q.to_rotation_matrix().into_inner() - SMPLX_TO_ROBOT).norm() < 1e-15);
        // SMPL-X up (y) is robot up (z); SMPL-X forward (z) is robot forward (x).
        assert_eq!(SMPLX_TO_ROBOT * Vector3::y(), Vector3::z());
        assert_eq!(SMPLX_TO_ROBOT * Vector3::z(), Vector3::x());
        assert_eq!(SMPLX_TO_ROBOT * Vector3::x(), Vector3::y());
    }
}
