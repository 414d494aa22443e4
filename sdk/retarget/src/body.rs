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
//! 2. **Rotation transfer** (poselib `retarget_to`, retargeting.md §3.1 step 4): the SMPL-X rest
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
//!    retargeting.md §3.3): the root stays at the spawn height, upright, facing +x, and leg entries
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

use std::error::Error;

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, UnitQuaternion, Vector3};

use signbot_core::embodiment::{EmbodimentSpec, JointGroup, LowerBodyKind};
use signbot_core::kinematics::{self, ReferenceFrame};
use signbot_core::model::{BodyMotion, JointKind, ModelData, RobotModel, StateError};
use signbot_core::motion::skeleton::{
    rotation_from_vector, rotation_to_vector, HumanSkeleton, SkeletonError, HAND_KEYPOINT_COUNT,
};
use signbot_core::motion::smplx::{JOINT_COUNT, JOINT_NAMES, PARENTS};
use signbot_core::motion::{ClipError, RobotReference, SmplxClip, POSE_VALUES};
use signbot_core::side::Side;
use signbot_core::spatial::{axis_angle_rotation, rotate_about_axis, skew, Se3};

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

/// Iteration cap of the decomposition's Gauss–Newton polish.
const POLISH_ITERATIONS: usize = 50;

/// Residual \[rad\] below which a decomposition counts as exact.
const EXACT: f64 = 1e-9;

/// How the robot's root moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RootMode {
    /// The root stays at the spawn height, upright, facing +x; the human motion is taken relative
    /// to the pelvis; leg DoFs stay at the default pose (SignBot's fixed lower-body stance). The
    /// default, for sign language.
    #[default]
    Fixed,
    /// The root follows the human pelvis: its rotation, and its displacement since the first
    /// frame scaled by the leg-length ratio, from the spawn position. Legs are retargeted. A
    /// wheeled base keeps only the heading and the planar displacement.
    Follow,
}

/// The IK refinement of the hand positions (see the module docs, step 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Gauss–Newton iterations per frame (≥ 1).
    pub iterations: usize,
    /// Levenberg–Marquardt damping λ of each step \[m\].
    pub damping: f64,
    /// Posture prior: away from contacts a joint change of 1 rad from the rotation-transfer
    /// solution costs as much as this hand-position error \[m/rad\]; it is weighted by the
    /// shoulder anchor's share, so it fades out as a contact anchor takes over. Keeps the IK from
    /// swinging the arm through large angles for millimetres near a stretched-arm singularity.
    pub posture_weight: f64,
    /// Radius of the contact zone of the face and hand–hand anchors \[m\]: their weight
    /// `(ρ²/(d² + (ρ/10)²))²` relative to the shoulder anchor's 1 is 1 at `d = ρ`, 10⁴ in contact
    /// and negligible far away (d = 6ρ: 8·10⁻⁴).
    pub contact_radius: f64,
    /// Stop when the largest joint step is below this \[rad\].
    pub step_tolerance: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            iterations: 8,
            damping: 0.01,
            posture_weight: 0.01,
            contact_radius: 0.10,
            step_tolerance: 1e-7,
        }
    }
}

/// Which human landmark a robot face point stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaceLandmark {
    /// The chin ([`HumanSkeleton::chin`]).
    Chin,
    /// The centre of the head ([`HumanSkeleton::head_centre`]).
    HeadCentre,
}

/// A point on the robot's head (or upper torso) that corresponds to a human face landmark.
#[derive(Debug, Clone, PartialEq)]
pub struct FacePoint {
    /// The robot link (frame) index.
    pub link: usize,
    /// The point in the link frame \[m\].
    pub offset: Vector3<f64>,
    /// The human landmark it corresponds to.
    pub landmark: FaceLandmark,
}

/// The face anchor of the IK refinement.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum FaceAnchor {
    /// The embodiment's keypoint named `chin` (as [`FaceLandmark::Chin`]), else its keypoint named
    /// `head` (as [`FaceLandmark::HeadCentre`]), else none. H1's manifest has neither (H1 has no
    /// head link); W1's `head` keypoint is used.
    #[default]
    Auto,
    /// No face anchor.
    None,
    /// An explicit point.
    Point(FacePoint),
}

/// The point of each hand whose position the IK refinement controls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HandPoint {
    /// The palm centre: human, half way from the wrist to the middle MCP; robot,
    /// [`PALM_CENTRE_FRACTION`] of the way from its wrist centre to the middle fingertip of the
    /// hand retargeting configuration of that side (task link of human keypoint 12; the wrist
    /// centre itself when the robot has no such configuration).
    #[default]
    PalmCentre,
    /// The wrist: the SMPL-X wrist joint and the robot's wrist centre.
    Wrist,
}

/// Options of the body retargeting.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BodyRetargetOptions {
    /// How the root moves (default [`RootMode::Fixed`]).
    pub root: RootMode,
    /// The IK refinement; `None` turns it off (pure rotation transfer).
    pub ik: Option<IkOptions>,
    /// The face anchor of the IK refinement.
    pub face: FaceAnchor,
    /// The hand point of the IK refinement.
    pub hand_point: HandPoint,
    /// Rotation from the clip's world frame to SMPL-X's canonical frame (y up, facing +z),
    /// applied to the root in [`RootMode::Follow`] (e.g. `Rx(−90°)` for z-up AMASS worlds,
    /// `Rx(180°)` for camera-frame fits as SignBot does). Identity by default; unused in
    /// [`RootMode::Fixed`].
    pub clip_to_smplx: Matrix3<f64>,
}

impl Default for BodyRetargetOptions {
    fn default() -> Self {
        Self {
            root: RootMode::Fixed,
            ik: Some(IkOptions::default()),
            face: FaceAnchor::Auto,
            hand_point: HandPoint::PalmCentre,
            clip_to_smplx: Matrix3::identity(),
        }
    }
}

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
                    let st = &s.arms[side_index(a.side)];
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

    /// The IK refinement of the hand points (module docs, step 4).
    fn refine_arms(&mut self, ik: &IkOptions) -> Result<(), BodyRetargetError> {
        if self.arms.is_empty() {
            return Ok(());
        }
        let model = self.spec.model();
        let qo = model.q_offset();
        let vo = model.v_offset();
        let p = SMPLX_TO_ROBOT;
        let rho2 = ik.contact_radius * ik.contact_radius;
        let contact = |d: f64| (rho2 / (d * d + 0.01 * rho2)).powi(2);
        let face_robot = self
            .face
            .as_ref()
            .map(|f| link_world(model, &self.q, f.link).transform_point(&f.offset));
        let face_human = self.face.as_ref().map(|f| {
            let rest = self.skeleton.rest_positions();
            let landmark = match f.landmark {
                FaceLandmark::Chin => self.skeleton.rest_chin(),
                FaceLandmark::HeadCentre => self.skeleton.rest_head_centre(),
            };
            self.human[15].transform_point(&(p * (landmark - rest[15])))
        });
        let arms = self.arms.len();
        // Per arm: human hand point, hand offset in the world, absolute target, weights.
        let mut human_hand = [Vector3::zeros(); 2];
        let mut human_wrist = [Vector3::zeros(); 2];
        let mut hand_world = [Vector3::zeros(); 2];
        let mut anchors: [Vec<(Vector3<f64>, f64)>; 2] = [Vec::new(), Vec::new()];
        let mut hh_weight = [0.0; 2];
        for (a, arm) in self.arms.iter().enumerate() {
            let wrist = &self.human[arm.human_wrist];
            human_hand[a] = wrist.transform_point(&(p * arm.human_hand_offset));
            human_wrist[a] = wrist.translation;
            hand_world[a] = self.targets[arm.wrist_entry] * arm.hand_offset;
        }
        for (a, arm) in self.arms.iter().enumerate() {
            let h = human_hand[a];
            let h_sh = self.human[arm.human_shoulder].translation;
            let shoulder_frame = link_world(model, &self.q, arm.shoulder_link);
            let r_sh = shoulder_frame.transform_point(&arm.shoulder_offset);
            let correction = shoulder_frame.rotation
                * arm.reach_correction
                * shoulder_frame.rotation.transpose();
            // Arm-proportional: the wrist scaled about the shoulder, plus the robot's own hand.
            let t_sh = r_sh + correction * (human_wrist[a] - h_sh) * arm.k + hand_world[a];
            anchors[a].push((t_sh, 1.0));
            if let (Some(rf), Some(hf)) = (face_robot, face_human) {
                anchors[a].push((rf + (h - hf) * arm.k, contact((h - hf).norm())));
            }
            if arms == 2 {
                hh_weight[a] = contact((h - human_hand[1 - a]).norm());
            }
        }
        // Normalised weights: absolute part (weight, target) and hand–hand weight.
        let mut absolute = [(0.0, Vector3::zeros()); 2];
        // The posture prior acts with the shoulder anchor's share: fully away from contacts,
        // fading out as a contact anchor takes over.
        let mut prior = [0.0; 2];
        for a in 0..arms {
            let total: f64 = anchors[a].iter().map(|(_, w)| w).sum::<f64>() + hh_weight[a];
            prior[a] = anchors[a][0].1 / total;
            let wsum: f64 = anchors[a].iter().map(|(_, w)| w).sum();
            let target: Vector3<f64> =
                anchors[a].iter().map(|(t, w)| t * *w).sum::<Vector3<f64>>() / wsum;
            absolute[a] = (wsum / total, target);
            hh_weight[a] /= total;
        }
        let w_hh = hh_weight[0] + hh_weight[1];
        let k_hh = if arms == 2 {
            0.5 * (self.arms[0].k + self.arms[1].k)
        } else {
            1.0
        };
        let rel_target = if arms == 2 {
            (human_hand[0] - human_hand[1]) * k_hh
        } else {
            Vector3::zeros()
        };
        let sizes: Vec<usize> = self.arms.iter().map(|a| a.dofs.len()).collect();
        // The rotation-transfer solution, which the posture prior pulls towards.
        let start: Vec<f64> = self
            .arms
            .iter()
            .flat_map(|a| a.dofs.iter().map(|&d| self.q[qo + d]))
            .collect();
        let mu = ik.posture_weight * ik.posture_weight;
        let n: usize = sizes.iter().sum();
        let mut jac = [DMatrix::<f64>::zeros(3, 0), DMatrix::<f64>::zeros(3, 0)];
        let mut points = [Vector3::zeros(); 2];
        // Distances to the blended targets, for the report.
        let blended_error = |points: &[Vector3<f64>; 2], a: usize| -> f64 {
            let (wa, ta) = absolute[a];
            let mut t = ta * wa;
            if arms == 2 {
                let other = points[1 - a];
                let rel = if a == 0 { rel_target } else { -rel_target };
                t += (other + rel) * hh_weight[a];
            }
            (points[a] - t / (wa + hh_weight[a])).norm()
        };
        let mut before = [0.0; 2];
        for iteration in 0..=ik.iterations {
            for (a, arm) in self.arms.iter().enumerate() {
                kinematics::link_jacobian(
                    model,
                    &mut self.data,
                    &self.q,
                    arm.forearm_link,
                    ReferenceFrame::LocalWorldAligned,
                )?;
                let forearm = kinematics::link_pose(model, &self.data, arm.forearm_link);
                let lever = forearm.rotation * arm.wrist_offset;
                points[a] = forearm.translation + lever + hand_world[a];
                let lever_x = skew(&lever);
                let j = self.data.jacobian();
                let mut block = DMatrix::zeros(3, arm.dofs.len());
                for (c, &d) in arm.dofs.iter().enumerate() {
                    let col = j.column(vo + d);
                    let lin = Vector3::new(col[0], col[1], col[2]);
                    let ang = Vector3::new(col[3], col[4], col[5]);
                    // Velocity of the point `lever` away from the frame origin: v − lever × ω.
                    let v = lin - lever_x * ang;
                    block[(0, c)] = v.x;
                    block[(1, c)] = v.y;
                    block[(2, c)] = v.z;
                }
                jac[a] = block;
            }
            if iteration == 0 {
                for (a, b) in before.iter_mut().enumerate().take(arms) {
                    *b = blended_error(&points, a);
                }
            }
            if iteration == ik.iterations {
                break;
            }
            // Stacked, weighted residuals: each arm's absolute target, then the hand–hand
            // relation; (JᵀWJ + λ²I) Δ = JᵀW e.
            let rows = 3 * arms + if arms == 2 { 3 } else { 0 };
            let mut jw = DMatrix::<f64>::zeros(rows, n);
            let mut ew = DVector::<f64>::zeros(rows);
            let mut col = 0;
            for a in 0..arms {
                let (wa, ta) = absolute[a];
                let sw = wa.sqrt();
                let r = (ta - points[a]) * sw;
                for i in 0..3 {
                    ew[3 * a + i] = r[i];
                    for c in 0..sizes[a] {
                        jw[(3 * a + i, col + c)] = sw * jac[a][(i, c)];
                    }
                }
                col += sizes[a];
            }
            if arms == 2 {
                let sw = w_hh.sqrt();
                let r = (rel_target - (points[0] - points[1])) * sw;
                for i in 0..3 {
                    ew[6 + i] = r[i];
                    for c in 0..sizes[0] {
                        jw[(6 + i, c)] = sw * jac[0][(i, c)];
                    }
                    for c in 0..sizes[1] {
                        jw[(6 + i, sizes[0] + c)] = -sw * jac[1][(i, c)];
                    }
                }
            }
            let jt = jw.transpose();
            let h = &jt * &jw + DMatrix::<f64>::identity(n, n) * (ik.damping * ik.damping);
            let mut h = h;
            let mut g = &jt * &ew;
            let mut c = 0;
            for (a, arm) in self.arms.iter().enumerate() {
                for &d in &arm.dofs {
                    h[(c, c)] += mu * prior[a];
                    g[c] -= mu * prior[a] * (self.q[qo + d] - start[c]);
                    c += 1;
                }
            }
            let Some(chol) = h.cholesky() else {
                break;
            };
            let step = chol.solve(&g);
            let mut largest: f64 = 0.0;
            let mut offset = 0;
            for arm in &self.arms {
                for (c, &d) in arm.dofs.iter().enumerate() {
                    let old = self.q[qo + d];
                    let new = (old + step[offset + c]).clamp(arm.lower[c], arm.upper[c]);
                    largest = largest.max((new - old).abs());
                    self.q[qo + d] = new;
                }
                offset += arm.dofs.len();
            }
            if largest < ik.step_tolerance {
                break;
            }
        }
        // Keep the hands' world orientation: decompose the wrists again under the new forearms.
        let downstream: Vec<usize> = self
            .arms
            .iter()
            .flat_map(|a| a.downstream.iter().copied())
            .collect();
        for e in downstream {
            self.solve_entry(e, false)?;
        }
        // Final hand points for the report.
        for (a, arm) in self.arms.iter().enumerate() {
            let forearm = link_world(model, &self.q, arm.forearm_link);
            let driven = link_world(model, &self.q, self.entries[arm.wrist_entry].driven_link);
            points[a] =
                forearm.transform_point(&arm.wrist_offset) + driven.rotation * arm.hand_offset;
        }
        for (a, arm) in self.arms.iter().enumerate() {
            let after = blended_error(&points, a);
            let st = &mut self.stats.arms[side_index(arm.side)];
            st.sum_before += before[a];
            st.max_before = st.max_before.max(before[a]);
            st.sum_after += after;
            st.max_after = st.max_after.max(after);
            st.frames += 1;
        }
        Ok(())
    }
}

/// Resolves one map entry.
fn resolve_entry(
    spec: &EmbodimentSpec,
    tpose: &ModelData,
    smplx: usize,
    dofs: &[usize],
) -> Result<Entry, BodyRetargetError> {
    let model = spec.model();
    let name = JOINT_NAMES[smplx];
    let unsupported = |reason: String| BodyRetargetError::UnsupportedEntry {
        joint: name,
        reason,
    };
    if dofs.len() > MAX_ENTRY_DOFS {
        return Err(unsupported(format!(
            "{} joints; at most {MAX_ENTRY_DOFS} are supported",
            dofs.len()
        )));
    }
    let mut bodies = Vec::with_capacity(dofs.len());
    let mut lower = Vec::new();
    let mut upper = Vec::new();
    for &d in dofs {
        let joint = &model.joints()[model.dof_joints()[d]];
        if !matches!(joint.kind, JointKind::Revolute | JointKind::Continuous) {
            return Err(unsupported(format!(
                "joint '{}' is {:?}; only revolute and continuous joints can carry a rotation",
                joint.name, joint.kind
            )));
        }
        let body = joint.body.expect("a 1-DoF joint moves a body");
        bodies.push(body);
        lower.push(joint.limits.lower);
        upper.push(joint.limits.upper);
    }
    let first_joint = &model.joints()[model.dof_joints()[dofs[0]]];
    let last_joint = &model.joints()[model.dof_joints()[dofs[dofs.len() - 1]]];
    let parent_link = first_joint.parent_link;
    let parent_body = model.links()[parent_link].body;
    let driven_link = last_joint.child_link;
    // The path from the parent body down to the last body must pass through every entry body, in
    // order.
    let mut path = Vec::new();
    let mut b = bodies[bodies.len() - 1];
    while b != parent_body {
        path.push(b);
        b = match model.bodies()[b].parent {
            Some(p) => p,
            None => {
                return Err(unsupported(format!(
                    "its joints do not form a chain below link '{}'",
                    model.links()[parent_link].name
                )))
            }
        };
    }
    path.reverse();
    let mut steps = Vec::with_capacity(path.len());
    let mut next = 0;
    for &b in &path {
        if next < bodies.len() && bodies[next] == b {
            steps.push((b, Some(next)));
            next += 1;
        } else {
            let body = &model.bodies()[b];
            if dofs.contains(&body.dof) {
                return Err(unsupported(format!(
                    "body of link '{}' mimics one of its joints",
                    model.links()[body.link].name
                )));
            }
            steps.push((b, None));
        }
    }
    if next != bodies.len() {
        return Err(unsupported(
            "its joints are not listed from the root outward along one chain".into(),
        ));
    }
    let legs = dofs
        .iter()
        .all(|&d| spec.group_of_dof()[d] == JointGroup::Legs);
    let tpose_rotation = kinematics::link_pose(model, tpose, driven_link).rotation;
    let constant = steps.iter().all(|(_, k)| k.is_some());
    let mut entry = Entry {
        smplx,
        name,
        dofs: dofs.to_vec(),
        bodies,
        path: steps,
        parent_link,
        driven_link,
        lower,
        upper,
        legs,
        tpose_rotation,
        constant_axes: None,
        centre_tpose: Vector3::zeros(),
        centre_in_parent: Vector3::zeros(),
        covers_so3: false,
    };
    // Axes at zero (the decomposition's PoE form); constant when only entry bodies lie on the
    // path.
    let zero = model.neutral_configuration();
    let (all_axes, m) = path_axes(model, zero.as_slice(), &entry);
    let axes = &all_axes[..dofs.len()];
    // Consecutive parallel axes can never be told apart (subproblem 2 needs w₁ ∦ w₂); others
    // only meet at a gimbal configuration (W1's J1 ∥ J3 at J2 = 0, its zero pose).
    for pair in axes.windows(2) {
        if pair[0].cross(&pair[1]).norm() < 1e-9 {
            return Err(unsupported(
                "two consecutive joint axes are parallel; the rotation cannot be decomposed".into(),
            ));
        }
    }
    if constant {
        entry.constant_axes = Some((all_axes, m));
    }
    // `R(w1,·) R(w2,·) w3` sweeps the directions whose angle to w1 lies in
    // [|α12 − α23|, α12 + α23] (α the angles between the axes): all of them, so that every
    // rotation has an exact decomposition, iff α12 = α23 = 90°.
    entry.covers_so3 = axes.len() == 3 && {
        let a12 = axes[0].dot(&axes[1]).clamp(-1.0, 1.0).acos();
        let a23 = axes[1].dot(&axes[2]).clamp(-1.0, 1.0).acos();
        let right = std::f64::consts::FRAC_PI_2;
        (a12 - right).abs() < 1e-6 && (a23 - right).abs() < 1e-6
    };
    // Joint centre at the T-pose.
    let mut a = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    let mut origin_sum = Vector3::zeros();
    for &b in &entry.bodies {
        let pose = tpose.body_pose(b);
        let BodyMotion::Revolute(axis) = model.bodies()[b].motion else {
            unreachable!("revolute joints were checked");
        };
        let w = pose.rotation * axis;
        let proj = Matrix3::identity() - w * w.transpose();
        a += proj;
        rhs += proj * pose.translation;
        origin_sum += pose.translation;
    }
    let centre = if dofs.len() >= 2 {
        a.try_inverse()
            .map(|inv| inv * rhs)
            .unwrap_or(origin_sum / dofs.len() as f64)
    } else {
        origin_sum
    };
    let parent_pose = kinematics::link_pose(model, tpose, parent_link);
    entry.centre_tpose = centre;
    entry.centre_in_parent = parent_pose.inverse().transform_point(&centre);
    Ok(entry)
}

/// The entry's joint axes in the parent link frame with its joints at zero (other moving bodies
/// on the path at their values in `q`), and the chain rotation `M` at zero.
fn path_axes(model: &RobotModel, q: &[f64], entry: &Entry) -> (Axes, Matrix3<f64>) {
    let qo = model.q_offset();
    let mut acc = model.links()[entry.parent_link]
        .placement
        .rotation
        .transpose();
    let mut axes = [Vector3::zeros(); MAX_ENTRY_DOFS];
    for &(b, k) in &entry.path {
        let body = &model.bodies()[b];
        acc *= body.placement.rotation;
        match (body.motion, k) {
            (BodyMotion::Revolute(axis), Some(k)) => axes[k] = acc * axis,
            (BodyMotion::Revolute(axis), None) => {
                let angle = body.multiplier * q[qo + body.dof] + body.offset;
                acc = rotate_about_axis(&acc, &axis, angle);
            }
            (BodyMotion::Prismatic(_), _) | (BodyMotion::Root(_), _) => {}
        }
    }
    (axes, acc)
}

/// The face point of [`FaceAnchor::Auto`].
fn auto_face(spec: &EmbodimentSpec) -> Option<FacePoint> {
    for (name, landmark) in [
        ("chin", FaceLandmark::Chin),
        ("head", FaceLandmark::HeadCentre),
    ] {
        if let Some(k) = spec.keypoints().iter().find(|k| k.name == name) {
            return Some(FacePoint {
                link: k.link,
                offset: k.offset,
                landmark,
            });
        }
    }
    None
}

/// The arm of one side for the IK, if its shoulder, elbow and wrist are mapped.
fn resolve_arm(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    tpose: &ModelData,
    entries: &[Entry],
    side: Side,
    options: &BodyRetargetOptions,
) -> Result<Option<Arm>, BodyRetargetError> {
    let model = spec.model();
    let (collar, shoulder, elbow, wrist) = match side {
        Side::Left => (13, 16, 18, 20),
        Side::Right => (14, 17, 19, 21),
    };
    let find = |j: usize| entries.iter().position(|e| e.smplx == j);
    let (Some(s), Some(el), Some(w)) = (find(shoulder), find(elbow), find(wrist)) else {
        return Ok(None);
    };
    let mut dofs = Vec::new();
    for e in [find(collar), Some(s), Some(el)].into_iter().flatten() {
        dofs.extend_from_slice(&entries[e].dofs);
    }
    let limits = |d: usize| model.joints()[model.dof_joints()[d]].limits;
    let lower = dofs.iter().map(|&d| limits(d).lower).collect();
    let upper = dofs.iter().map(|&d| limits(d).upper).collect();
    let rest = skeleton.rest_positions();
    // Reach at the T-pose (shoulder centre → wrist centre), which is where both arms are
    // straight; the robot's segments need not be collinear there, so their sum would overstate it.
    let robot_arm = (entries[s].centre_tpose - entries[w].centre_tpose).norm();
    let human_arm = (rest[shoulder] - rest[wrist]).norm();
    if !(human_arm > 0.0 && robot_arm > 0.0) {
        return Err(BodyRetargetError::InvalidOption {
            option: "ik",
            reason: format!("the {side:?} arm has zero length"),
        });
    }
    let k = robot_arm / human_arm;
    let wrist_entry = &entries[w];
    let shoulder_frame = kinematics::link_pose(model, tpose, entries[s].parent_link).rotation;
    let human_dir =
        shoulder_frame.transpose() * (SMPLX_TO_ROBOT * (rest[wrist] - rest[shoulder])).normalize();
    let robot_dir = shoulder_frame.transpose()
        * (entries[w].centre_tpose - entries[s].centre_tpose).normalize();
    let reach_correction = minimal_rotation(&human_dir, &robot_dir);
    let (hand_offset, human_hand_offset) = match options.hand_point {
        HandPoint::Wrist => (Vector3::zeros(), Vector3::zeros()),
        HandPoint::PalmCentre => {
            let tip = spec
                .hand_retarget()
                .iter()
                .find(|h| h.side == side)
                .and_then(|h| {
                    h.human_task
                        .iter()
                        .position(|&t| t == 12)
                        .map(|i| h.task_links[i])
                });
            let robot = match tip {
                Some(link) => {
                    let tip = kinematics::link_pose(model, tpose, link).translation;
                    let driven = kinematics::link_pose(model, tpose, wrist_entry.driven_link);
                    driven.rotation.transpose()
                        * ((tip - wrist_entry.centre_tpose) * PALM_CENTRE_FRACTION)
                }
                None => Vector3::zeros(),
            };
            (robot, skeleton.palm_centre_offset(side))
        }
    };
    // Entries below the arm joints (re-solved after the IK).
    let last_arm_body = entries[el].bodies[entries[el].bodies.len() - 1];
    let downstream = entries
        .iter()
        .enumerate()
        .filter(|(i, e)| *i != s && *i != el && is_ancestor(model, last_arm_body, e.bodies[0]))
        .map(|(i, _)| i)
        .collect();
    Ok(Some(Arm {
        side,
        dofs,
        lower,
        upper,
        shoulder_link: entries[s].parent_link,
        shoulder_offset: entries[s].centre_in_parent,
        forearm_link: wrist_entry.parent_link,
        wrist_offset: wrist_entry.centre_in_parent,
        wrist_entry: w,
        hand_offset,
        human_hand_offset,
        human_shoulder: shoulder,
        human_wrist: wrist,
        k,
        reach_correction,
        downstream,
    }))
}

/// The smallest rotation taking unit vector `a` onto unit vector `b`.
fn minimal_rotation(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let axis = a.cross(b);
    let s = axis.norm();
    if s < 1e-12 {
        // Parallel (antiparallel does not occur for two T-pose arm directions).
        return Matrix3::identity();
    }
    axis_angle_rotation(&(axis / s), s.atan2(a.dot(b)))
}

/// Whether body `a` is a strict ancestor of body `b`.
fn is_ancestor(model: &RobotModel, a: usize, b: usize) -> bool {
    let mut x = b;
    while let Some(p) = model.bodies()[x].parent {
        if p == a {
            return true;
        }
        x = p;
    }
    false
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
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

// ---------------------------------------------------------------------------------------------
// Decomposition of a rotation onto joint axes.

#[derive(Debug, Clone, Copy)]
struct Solution {
    angles: [f64; MAX_ENTRY_DOFS],
    /// Amount by which each angle was beyond its limit before clamping (0 if not).
    excess: [f64; MAX_ENTRY_DOFS],
    residual: f64,
    iterations: usize,
}

/// `R(w₁,θ₁) ⋯ R(w_n,θ_n) = target` for unit axes `w` (module docs, step 3), continuous with
/// `prev` and within `[lower, upper]`.
fn decompose(
    w: &[Vector3<f64>],
    target: &Matrix3<f64>,
    prev: &[f64],
    lower: &[f64],
    upper: &[f64],
) -> Solution {
    let n = w.len();
    let mut candidates = [[0.0; MAX_ENTRY_DOFS]; 3];
    let mut count = 0;
    match n {
        1 => {
            candidates[0][0] = project_one(&w[0], target);
            count = 1;
        }
        2 => {
            // Align the second axis, then project what is left onto it.
            let t1 = subproblem1(&w[0], &w[1], &(target * w[1])).unwrap_or(prev[0]);
            let rest = axis_angle_rotation(&w[0], t1).transpose() * target;
            candidates[0][0] = t1;
            candidates[0][1] = project_one(&w[1], &rest);
            candidates[1][..2].copy_from_slice(&prev[..2]);
            count = 2;
        }
        3 => {
            let (solutions, found) = paden_kahan(w, target, prev);
            for c in &solutions[..found] {
                candidates[count][..3].copy_from_slice(c);
                count += 1;
            }
            if count == 0 {
                candidates[0][..3].copy_from_slice(&prev[..3]);
                count = 1;
            }
        }
        _ => {
            candidates[0][..n].copy_from_slice(&prev[..n]);
            count = 1;
        }
    }
    // Unwrap to the branch nearest the previous frame, prefer candidates within the limits.
    let mut best: Option<(f64, Solution)> = None;
    for c in candidates.iter().take(count) {
        let mut angles = [0.0; MAX_ENTRY_DOFS];
        let mut excess = [0.0; MAX_ENTRY_DOFS];
        let mut violation = 0.0;
        let mut distance = 0.0;
        for k in 0..n {
            let (a, e) = place_in_limits(c[k], prev[k], lower[k], upper[k]);
            angles[k] = a;
            excess[k] = e;
            violation += e;
            distance += (a - prev[k]) * (a - prev[k]);
        }
        let mut sol = Solution {
            angles,
            excess,
            residual: f64::INFINITY,
            iterations: 0,
        };
        let exact = residual(w, target, &sol.angles[..n]);
        if n == 1 || (exact < EXACT && violation == 0.0) {
            sol.residual = exact;
        } else {
            polish(w, target, &mut sol, lower, upper);
        }
        // Two-joint (least-squares) candidates compete on their residual first.
        let cost = if n == 3 || n == 1 {
            1e3 * violation + distance
        } else {
            1e6 * sol.residual + 1e3 * violation + distance
        };
        if best.as_ref().is_none_or(|(b, _)| cost < *b) {
            best = Some((cost, sol));
        }
    }
    best.map(|(_, s)| s).expect("at least one candidate")
}

/// The angle of `R(w, θ)` closest to `t` (Frobenius): `atan2(w·vee(t − tᵀ), tr t − wᵀ t w)`.
fn project_one(w: &Vector3<f64>, t: &Matrix3<f64>) -> f64 {
    let v = Vector3::new(
        t[(2, 1)] - t[(1, 2)],
        t[(0, 2)] - t[(2, 0)],
        t[(1, 0)] - t[(0, 1)],
    );
    w.dot(&v).atan2(t.trace() - w.dot(&(t * w)))
}

/// Paden–Kahan subproblem 1: θ with `R(w, θ) p = q` (projections onto the plane ⟂ w); `None`
/// when `p` or `q` is (nearly) along `w`.
fn subproblem1(w: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> Option<f64> {
    let pp = p - w * w.dot(p);
    let qq = q - w * w.dot(q);
    if pp.norm() < 1e-9 || qq.norm() < 1e-9 {
        return None;
    }
    Some(w.dot(&pp.cross(&qq)).atan2(pp.dot(&qq)))
}

/// The (up to two) exact solutions of `R(w₁,θ₁)R(w₂,θ₂)R(w₃,θ₃) = t` by subproblems 2 and 1;
/// the nearest point when `t w₃` is out of reach.
fn paden_kahan(w: &[Vector3<f64>], t: &Matrix3<f64>, prev: &[f64]) -> ([[f64; 3]; 2], usize) {
    let (w1, w2, w3) = (w[0], w[1], w[2]);
    let p = w3;
    let q = t * w3;
    let rho = w1.dot(&w2);
    let den = 1.0 - rho * rho;
    let mut out = [[0.0; 3]; 2];
    if den < 1e-12 {
        return (out, 0);
    }
    let a = w1.dot(&q);
    let b = w2.dot(&p);
    let alpha = (a - rho * b) / den;
    let beta = (b - rho * a) / den;
    let n = w1.cross(&w2);
    let gamma2 = (p.norm_squared() - alpha * alpha - beta * beta - 2.0 * alpha * beta * rho) / den;
    let gamma = gamma2.max(0.0).sqrt();
    let signs: &[f64] = if gamma > 1e-12 { &[1.0, -1.0] } else { &[1.0] };
    for (slot, &s) in signs.iter().enumerate() {
        let c = w1 * alpha + w2 * beta + n * (s * gamma);
        let t2 = subproblem1(&w2, &p, &c).unwrap_or(prev[1]);
        let t1 = subproblem1(&w1, &c, &q).unwrap_or(prev[0]);
        let r12 = axis_angle_rotation(&w1, t1) * axis_angle_rotation(&w2, t2);
        let t3 = project_one(&w3, &(r12.transpose() * t));
        out[slot] = [t1, t2, t3];
    }
    (out, signs.len())
}

/// Rotation error `|log(t R(θ)ᵀ)|`.
fn residual(w: &[Vector3<f64>], t: &Matrix3<f64>, angles: &[f64]) -> f64 {
    let mut r = Matrix3::identity();
    for (wk, &a) in w.iter().zip(angles) {
        r *= axis_angle_rotation(wk, a);
    }
    rotation_to_vector(&(t * r.transpose())).norm()
}

/// `angle` moved by 2π to the branch nearest `prev`, then, if outside `[lo, hi]`, to a branch
/// inside when there is one, else clamped to the limit nearer on the circle. Returns the angle
/// and how far beyond the limit it was (0 when inside).
fn place_in_limits(angle: f64, prev: f64, lo: f64, hi: f64) -> (f64, f64) {
    use std::f64::consts::TAU;
    let mut a = angle + TAU * ((prev - angle) / TAU).round();
    if a >= lo && a <= hi {
        return (a, 0.0);
    }
    // Another branch inside the limits?
    let up = a + TAU * ((lo - a) / TAU).ceil();
    let down = a - TAU * ((a - hi) / TAU).ceil();
    let inside: Vec<f64> = [up, down]
        .into_iter()
        .filter(|x| *x >= lo && *x <= hi)
        .collect();
    if let Some(&b) = inside
        .iter()
        .min_by(|x, y| (*x - prev).abs().total_cmp(&(*y - prev).abs()))
    {
        return (b, 0.0);
    }
    // Clamp to the limit nearer on the circle.
    let circ = |x: f64| {
        let d = (a - x).rem_euclid(TAU);
        d.min(TAU - d)
    };
    let (d_lo, d_hi) = (circ(lo), circ(hi));
    if d_lo <= d_hi {
        a = lo;
        (a, d_lo)
    } else {
        a = hi;
        (a, d_hi)
    }
}

/// Projected Gauss–Newton / Levenberg–Marquardt on `e = log(t R(θ)ᵀ)` within the limits.
fn polish(w: &[Vector3<f64>], t: &Matrix3<f64>, sol: &mut Solution, lower: &[f64], upper: &[f64]) {
    let n = w.len();
    let mut jac = [Vector3::zeros(); MAX_ENTRY_DOFS];
    let mut converged = false;
    let mut res = f64::INFINITY;
    let mut iterations = 0;
    for it in 0..POLISH_ITERATIONS {
        iterations = it;
        let mut acc = Matrix3::identity();
        for k in 0..n {
            jac[k] = acc * w[k];
            acc *= axis_angle_rotation(&w[k], sol.angles[k]);
        }
        let e = rotation_to_vector(&(t * acc.transpose()));
        res = e.norm();
        if res < 1e-13 {
            converged = true;
            break;
        }
        let mut g = [0.0; MAX_ENTRY_DOFS];
        for k in 0..n {
            g[k] = jac[k].dot(&e);
        }
        // Active set: at a limit with the step pointing out.
        let mut free = [true; MAX_ENTRY_DOFS];
        let mut pg: f64 = 0.0;
        for k in 0..n {
            let at_lo = sol.angles[k] <= lower[k] && g[k] < 0.0;
            let at_hi = sol.angles[k] >= upper[k] && g[k] > 0.0;
            free[k] = !(at_lo || at_hi);
            if free[k] {
                pg = pg.max(g[k].abs());
            }
        }
        if pg < 1e-12 {
            converged = true;
            break;
        }
        let mut idx = [0usize; MAX_ENTRY_DOFS];
        let mut m = 0;
        for k in (0..n).filter(|&k| free[k]) {
            idx[m] = k;
            m += 1;
        }
        let idx = &idx[..m];
        let mut h = [[0.0; MAX_ENTRY_DOFS]; MAX_ENTRY_DOFS];
        let mut step = [0.0; MAX_ENTRY_DOFS];
        for (i, &ki) in idx.iter().enumerate() {
            step[i] = g[ki];
            for (j, &kj) in idx.iter().enumerate() {
                h[i][j] = jac[ki].dot(&jac[kj]);
            }
            h[i][i] += 1e-12 + 1e-9 * res;
        }
        if !cholesky_solve(&mut h, &mut step, m) {
            break;
        }
        let mut largest: f64 = 0.0;
        for (i, &k) in idx.iter().enumerate() {
            let new = (sol.angles[k] + step[i]).clamp(lower[k], upper[k]);
            largest = largest.max((new - sol.angles[k]).abs());
            sol.angles[k] = new;
        }
        if largest < 1e-14 {
            converged = true;
            break;
        }
    }
    sol.residual = if converged {
        res
    } else {
        residual(w, t, &sol.angles[..n])
    };
    sol.iterations = iterations + 1;
}

/// Solves `h x = b` in place (`b` becomes `x`) for a symmetric positive-definite `m × m` `h`;
/// `false` if `h` is not positive-definite.
fn cholesky_solve(
    h: &mut [[f64; MAX_ENTRY_DOFS]; MAX_ENTRY_DOFS],
    b: &mut [f64; MAX_ENTRY_DOFS],
    m: usize,
) -> bool {
    for j in 0..m {
        let row_j = h[j];
        let d = row_j[j] - row_j[..j].iter().map(|x| x * x).sum::<f64>();
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        h[j][j] = d;
        for row_i in h.iter_mut().take(m).skip(j + 1) {
            let dot: f64 = row_i[..j].iter().zip(&row_j[..j]).map(|(a, b)| a * b).sum();
            row_i[j] = (row_i[j] - dot) / d;
        }
    }
    for i in 0..m {
        let mut v = b[i];
        for k in 0..i {
            v -= h[i][k] * b[k];
        }
        b[i] = v / h[i][i];
    }
    for i in (0..m).rev() {
        let mut v = b[i];
        for k in i + 1..m {
            v -= h[k][i] * b[k];
        }
        b[i] = v / h[i][i];
    }
    true
}

// ---------------------------------------------------------------------------------------------
// Whole clips.

/// Retargets a whole clip's body to the embodiment: see the module docs. Hand DoFs stay at the
/// default pose ([`retarget_clip_with_hands`] fills them).
pub fn retarget_clip(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    clip: &SmplxClip,
    options: &BodyRetargetOptions,
) -> Result<RobotReference, BodyRetargetError> {
    retarget_clip_with_hands(spec, skeleton, clip, options, None).map(|(r, _)| r)
}

/// [`retarget_clip`] with its [`BodyRetargetReport`].
pub fn retarget_clip_with_report(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    clip: &SmplxClip,
    options: &BodyRetargetOptions,
) -> Result<(RobotReference, BodyRetargetReport), BodyRetargetError> {
    retarget_clip_with_hands(spec, skeleton, clip, options, None)
}

/// [`retarget_clip`] with a [`HandStage`] that fills the hand DoFs of every frame after the body
/// (`None`: hands at the default pose), and the report.
///
/// # Example
/// A stage that closes both hands' first DoF a little (a real one wraps
/// [`crate::hand::HandRetargeter`] around [`HandInput::keypoints`]):
/// ```
/// use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
/// use signbot_core::motion::{skeleton::HumanSkeleton, SmplxClip, POSE_VALUES};
/// use signbot_retarget::body::{retarget_clip_with_hands, BodyRetargetOptions, HandInput};
///
/// let spec = EmbodimentSpec::from_manifest_file(concat!(
///     env!("CARGO_MANIFEST_DIR"),
///     "/../../embodiments/h1/h1.toml"
/// ))?;
/// let clip = SmplxClip {
///     fps: 50.0,
///     poses: vec![0.0; 3 * POSE_VALUES],
///     trans: vec![0.0; 9],
///     betas: vec![],
///     flat_hand_mean: true,
///     text: None,
/// };
/// let skeleton = HumanSkeleton::default_adult();
/// let index = spec.model().dof_id("L_index_joint1").unwrap();
/// let mut hands = |input: &HandInput<'_>, q: &mut [f64]| {
///     let keypoints = input.keypoints(signbot_core::side::Side::Left)?;
///     assert_eq!(keypoints.len(), 21);
///     q[index] = 0.3;
///     Ok(())
/// };
/// let (reference, _report) = retarget_clip_with_hands(
///     &spec, &skeleton, &clip, &BodyRetargetOptions::default(), Some(&mut hands))?;
/// assert_eq!(reference.q(2)[index], 0.3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn retarget_clip_with_hands(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    clip: &SmplxClip,
    options: &BodyRetargetOptions,
    mut hands: Option<&mut dyn HandStage>,
) -> Result<(RobotReference, BodyRetargetReport), BodyRetargetError> {
    clip.validate()
        .map_err(|source| BodyRetargetError::InvalidClip { source })?;
    let mut retargeter = BodyRetargeter::new(spec, skeleton, options)?;
    let model = spec.model();
    let (qo, dof) = (model.q_offset(), model.dof());
    let hz = spec.rates().control_hz;
    let dt = 1.0 / hz;
    let frames_in = clip.frames();
    let last_time = (frames_in - 1) as f64 / clip.fps;
    let frames = (last_time * hz + 1e-9).floor() as usize + 1;
    let keypoint_count = spec.keypoints().len();
    let mut q = Vec::with_capacity(frames * dof);
    let mut keypoints = Vec::with_capacity(frames * keypoint_count * 3);
    let mut root_position = Vec::with_capacity(frames * 3);
    let mut root_rotation: Vec<Matrix3<f64>> = Vec::with_capacity(frames);
    let mut pose = vec![0.0; POSE_VALUES];
    for k in 0..frames {
        let time = k as f64 * dt;
        let trans = sample_clip(clip, time, &mut pose);
        retargeter.retarget_frame(&pose, trans)?;
        if let Some(stage) = hands.as_deref_mut() {
            let input = HandInput {
                frame: k,
                time,
                pose: &pose,
                trans,
                flat_hand_mean: clip.flat_hand_mean,
                skeleton,
            };
            stage
                .fill(&input, &mut retargeter.configuration_mut()[qo..])
                .map_err(|source| BodyRetargetError::Hands { frame: k, source })?;
            retargeter.commit();
        }
        let full = retargeter.configuration();
        q.extend_from_slice(&full[qo..]);
        if model.is_floating() {
            root_position.extend_from_slice(&full[0..3]);
            let quat = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                full[6], full[3], full[4], full[5],
            ));
            root_rotation.push(quat.to_rotation_matrix().into_inner());
        } else {
            root_position.extend_from_slice(&[0.0; 3]);
            root_rotation.push(Matrix3::identity());
        }
        retargeter.keypoints_into(&mut keypoints)?;
    }
    let root_orientation_xyzw = root_rotation
        .iter()
        .flat_map(|r| {
            let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
            [q.i, q.j, q.k, q.w]
        })
        .collect();
    let reference = super::assemble_reference(
        spec,
        hz,
        q,
        keypoints,
        root_position,
        root_orientation_xyzw,
        clip.text.clone(),
    );
    Ok((reference, retargeter.report()))
}

/// The clip's pose at `time` (per joint slerp of the local rotations between the two nearest
/// frames) into `pose`; returns the (linearly interpolated) root translation.
pub(crate) fn sample_clip(clip: &SmplxClip, time: f64, pose: &mut [f64]) -> [f64; 3] {
    let frames = clip.frames();
    let s = time * clip.fps;
    let i = (s.floor() as usize).min(frames - 1);
    let u = s - i as f64;
    let a = clip.pose(i);
    let ta = &clip.trans[3 * i..3 * i + 3];
    if i + 1 >= frames || u < 1e-9 {
        pose.copy_from_slice(a);
        return [ta[0], ta[1], ta[2]];
    }
    let b = clip.pose(i + 1);
    let tb = &clip.trans[3 * (i + 1)..3 * (i + 1) + 3];
    for j in 0..JOINT_COUNT {
        let r = slerp_rotation_vectors(&a[3 * j..3 * j + 3], &b[3 * j..3 * j + 3], u);
        pose[3 * j..3 * j + 3].copy_from_slice(&r);
    }
    [
        ta[0] + u * (tb[0] - ta[0]),
        ta[1] + u * (tb[1] - ta[1]),
        ta[2] + u * (tb[2] - ta[2]),
    ]
}

/// Slerp between two rotation vectors (shortest path), as a rotation vector.
fn slerp_rotation_vectors(a: &[f64], b: &[f64], u: f64) -> [f64; 3] {
    let qa = quat_from_vector(a);
    let mut qb = quat_from_vector(b);
    let mut dot: f64 = qa.iter().zip(&qb).map(|(x, y)| x * y).sum();
    if dot < 0.0 {
        qb.iter_mut().for_each(|x| *x = -*x);
        dot = -dot;
    }
    let q: [f64; 4] = if dot > 0.9995 {
        let mut q = [0.0; 4];
        for k in 0..4 {
            q[k] = qa[k] + u * (qb[k] - qa[k]);
        }
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        q.map(|x| x / n)
    } else {
        let theta = dot.min(1.0).acos();
        let s = theta.sin();
        let (wa, wb) = (((1.0 - u) * theta).sin() / s, (u * theta).sin() / s);
        [0, 1, 2, 3].map(|k| wa * qa[k] + wb * qb[k])
    };
    // Back to a rotation vector (w ≥ 0 for the short representation).
    let (w, v) = if q[0] < 0.0 {
        (-q[0], Vector3::new(-q[1], -q[2], -q[3]))
    } else {
        (q[0], Vector3::new(q[1], q[2], q[3]))
    };
    let s = v.norm();
    if s < 1e-12 {
        let r = v * (2.0 / w.max(1e-300));
        return [r.x, r.y, r.z];
    }
    let r = v * (2.0 * s.atan2(w) / s);
    [r.x, r.y, r.z]
}

/// `[w, x, y, z]` of a rotation vector.
fn quat_from_vector(v: &[f64]) -> [f64; 4] {
    let v = Vector3::new(v[0], v[1], v[2]);
    let angle = v.norm();
    let half = 0.5 * angle;
    let k = if angle < 1e-12 {
        0.5
    } else {
        half.sin() / angle
    };
    [half.cos(), v.x * k, v.y * k, v.z * k]
}

// ---------------------------------------------------------------------------------------------
// A skeleton with the robot's proportions.

/// A human skeleton whose rest pose reproduces the robot's T-pose geometry: each mapped SMPL-X
/// joint sits at the robot's joint centre of its entry ([`BodyRetargeter::joint_centres_tpose`]),
/// the pelvis at the root origin, in SMPL-X axes (`Pᵀ`). Unmapped joints between two mapped ones
/// (spine1, spine2, collars, neck) are spaced evenly between them; other unmapped joints (feet,
/// jaw, eyes, fingers, …) keep the built-in skeleton's offsets from their parent scaled by the
/// mean arm-length ratio. The palm centre (middle MCP) and the face landmarks are placed where
/// the robot's hand points and face point ([`FaceAnchor::Auto`]) are at the T-pose, so that the
/// retargeting's IK anchors correspond exactly.
///
/// Human motion made from robot motion on this skeleton retargets back to the same robot motion;
/// it is the known-answer fixture of the retargeter's tests.
pub fn matched_skeleton(spec: &EmbodimentSpec) -> Result<HumanSkeleton, BodyRetargetError> {
    let reference = HumanSkeleton::default_adult();
    let options = BodyRetargetOptions::default();
    let retargeter = BodyRetargeter::new(spec, &reference, &options)?;
    let pt = SMPLX_TO_ROBOT.transpose();
    let mut mapped: [Option<Vector3<f64>>; JOINT_COUNT] = [None; JOINT_COUNT];
    mapped[0] = Some(Vector3::zeros());
    for (j, c) in retargeter.joint_centres_tpose() {
        mapped[j] = Some(pt * c);
    }
    // Palm centres: the middle MCP twice as far from the wrist as the robot's palm centre.
    let mut tpose_q = spec.model().neutral_configuration().as_slice().to_vec();
    let qo = spec.model().q_offset();
    if let Some(map) = spec.body_retarget() {
        tpose_q[qo..].copy_from_slice(&map.tpose);
    }
    let mut middle_mcp: [Option<Vector3<f64>>; 2] = [None, None];
    for side in [Side::Left, Side::Right] {
        let s = side_index(side);
        if let (Some(hand), Some(wrist)) =
            (retargeter.robot_hand_point(&tpose_q, side), mapped[20 + s])
        {
            let hand = pt * hand;
            if (hand - wrist).norm() > 1e-9 {
                middle_mcp[s] = Some(wrist + (hand - wrist) * 2.0);
            }
        }
    }
    let ratios: Vec<f64> = [Side::Left, Side::Right]
        .iter()
        .filter_map(|&s| retargeter.arm_length_ratio(s))
        .collect();
    let scale = if ratios.is_empty() {
        1.0
    } else {
        ratios.iter().sum::<f64>() / ratios.len() as f64
    };
    let default_rest = reference.rest_positions();
    let mut rest = [Vector3::zeros(); JOINT_COUNT];
    let mut placed = [false; JOINT_COUNT];
    // Mapped joints first; then, joint by joint in tree order, interpolate or offset.
    for j in 0..JOINT_COUNT {
        if let Some(p) = mapped[j] {
            rest[j] = p;
            placed[j] = true;
        }
    }
    for s in 0..2 {
        if let Some(p) = middle_mcp[s] {
            rest[28 + 15 * s] = p;
            placed[28 + 15 * s] = true;
        }
    }
    for j in 1..JOINT_COUNT {
        if placed[j] {
            continue;
        }
        // The nearest placed ancestor, and a placed descendant along a single chain, if any.
        let mut up = vec![j];
        let mut a = PARENTS[j].expect("non-root");
        while !placed[a] {
            up.push(a);
            a = PARENTS[a].expect("the pelvis is placed");
        }
        let descendant = mapped_descendant(j, &placed);
        match descendant {
            Some((d, depth)) => {
                // j is `up.len()` below `a`; d is `depth` below j.
                let steps = up.len() + depth;
                let frac = up.len() as f64 / steps as f64;
                let base = rest[a];
                rest[j] = base + (rest[d] - base) * frac;
            }
            None => {
                let parent = PARENTS[j].expect("non-root");
                rest[j] = rest[parent] + (default_rest[j] - default_rest[parent]) * scale;
            }
        }
        placed[j] = true;
    }
    let mut skeleton = HumanSkeleton::from_joint_positions(&std::array::from_fn(|j| {
        [rest[j].x, rest[j].y, rest[j].z]
    }))?;
    // Fingertips: the built-in offsets from the last joint, scaled.
    for side in [Side::Left, Side::Right] {
        let s = side_index(side);
        let tips = *reference.rest_fingertips(side);
        for (finger, tip) in tips.iter().enumerate() {
            let last = [39, 27, 30, 36, 33][finger] + 15 * s;
            skeleton.set_fingertip(
                side,
                finger,
                rest[last] + (tip - default_rest[last]) * scale,
            );
        }
    }
    let head = rest[15];
    skeleton.set_chin(head + (reference.rest_chin() - default_rest[15]) * scale);
    skeleton.set_head_centre(head + (reference.rest_head_centre() - default_rest[15]) * scale);
    if let Some(face) = retargeter.face_point() {
        let p = pt * link_world(spec.model(), &tpose_q, face.link).transform_point(&face.offset);
        match face.landmark {
            FaceLandmark::Chin => skeleton.set_chin(p),
            FaceLandmark::HeadCentre => skeleton.set_head_centre(p),
        }
    }
    Ok(skeleton)
}

/// A placed joint below `j` reached through single-child links only (depth from `j`).
fn mapped_descendant(j: usize, placed: &[bool; JOINT_COUNT]) -> Option<(usize, usize)> {
    // Breadth-first over the subtree; the first placed joint found on a path without branching
    // into another placed joint. Spine1 → spine2 → spine3 (placed), collar → shoulder (placed).
    let mut frontier = vec![(j, 0usize)];
    while let Some((x, depth)) = frontier.pop() {
        for c in 0..JOINT_COUNT {
            if PARENTS[c] == Some(x) {
                if placed[c] {
                    return Some((c, depth + 1));
                }
                frontier.insert(0, (c, depth + 1));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rot(w: &[Vector3<f64>], angles: &[f64]) -> Matrix3<f64> {
        w.iter()
            .zip(angles)
            .fold(Matrix3::identity(), |r, (w, &a)| {
                r * axis_angle_rotation(w, a)
            })
    }

    /// A deterministic sequence in [0, 1).
    fn noise(k: usize) -> f64 {
        ((k as f64 * 12.9898).sin() * 43758.5453).rem_euclid(1.0)
    }

    const FREE: [f64; 3] = [-10.0, -10.0, -10.0];
    const FREE_HI: [f64; 3] = [10.0, 10.0, 10.0];

    #[test]
    fn three_axes_with_a_tilted_first_axis_decompose_exactly() {
        // H1's shoulder: pitch about y tilted 25° about x, then roll x, then yaw z.
        let tilt = 25f64.to_radians();
        let w = [
            Vector3::new(0.0, tilt.cos(), tilt.sin()),
            Vector3::x(),
            Vector3::z(),
        ];
        for k in 0..200 {
            let truth = [
                2.0 * noise(3 * k) - 1.0,
                1.2 * noise(3 * k + 1) - 0.6,
                2.0 * noise(3 * k + 2) - 1.0,
            ];
            let prev = [truth[0] + 0.05, truth[1] - 0.05, truth[2] + 0.05];
            let s = decompose(&w, &rot(&w, &truth), &prev, &FREE, &FREE_HI);
            for (angle, expected) in s.angles.iter().zip(truth) {
                assert!((angle - expected).abs() < 1e-10, "{k}: {:?}", s.angles);
            }
            assert!(s.residual < 1e-12);
        }
    }

    #[test]
    fn general_axes_find_the_branch_nearest_the_previous_frame() {
        // Non-orthogonal everywhere: reachable targets (made from angles) are solved exactly, and
        // of the two solutions the one near the previous frame is taken.
        let w = [
            Vector3::new(0.1, 0.9, 0.3).normalize(),
            Vector3::new(1.0, -0.2, 0.4).normalize(),
            Vector3::new(-0.3, 0.2, 1.0).normalize(),
        ];
        for k in 0..200 {
            let truth = [
                2.0 * noise(7 * k) - 1.0,
                2.0 * noise(7 * k + 1) - 1.0,
                2.0 * noise(7 * k + 2) - 1.0,
            ];
            let t = rot(&w, &truth);
            let s = decompose(&w, &t, &truth, &FREE, &FREE_HI);
            assert!(s.residual < 1e-9, "{k}: {}", s.residual);
            for i in 0..3 {
                assert!(
                    (s.angles[i] - truth[i]).abs() < 1e-8,
                    "{k}: {:?} vs {truth:?}",
                    s.angles
                );
            }
        }
    }

    #[test]
    fn angles_unwrap_towards_the_previous_frame_and_respect_limits() {
        let w = [Vector3::x(), Vector3::y(), Vector3::z()];
        let truth = [PI - 0.01, 0.2, -0.3];
        let t = rot(&w, &truth);
        // Coming from just past +π: stays on that side (+π + 0.05 ≡ −π + 0.05).
        let s = decompose(
            &w,
            &rot(&w, &[PI + 0.05, 0.2, -0.3]),
            &truth,
            &FREE,
            &FREE_HI,
        );
        assert!((s.angles[0] - (PI + 0.05)).abs() < 1e-9, "{:?}", s.angles);
        // Limits [−4, 4] allow the unwrapped value; limits [−π, π] do not: a solution inside them
        // (exact, unclamped) is taken instead.
        let s = decompose(
            &w,
            &rot(&w, &[PI + 0.05, 0.2, -0.3]),
            &truth,
            &[-4.0; 3],
            &[4.0; 3],
        );
        assert!((s.angles[0] - (PI + 0.05)).abs() < 1e-9, "{:?}", s.angles);
        let lo = [-PI, -10.0, -10.0];
        let hi = [PI, 10.0, 10.0];
        let s = decompose(&w, &rot(&w, &[PI + 0.05, 0.2, -0.3]), &truth, &lo, &hi);
        assert!(s.angles[0].abs() <= PI && s.residual < 1e-9 && s.excess[0] == 0.0);
        // Limits that exclude both solutions (θ₁ = π − 0.01, or θ₂ = π − 0.2 on the other
        // branch): clamped, the excess reported, the others re-solved.
        let lo = [-1.0, -1.0, -10.0];
        let hi = [1.0, 1.0, 10.0];
        let s = decompose(&w, &t, &[0.9, 0.2, -0.3], &lo, &hi);
        assert!((0..3).all(|i| s.angles[i] >= lo[i] && s.angles[i] <= hi[i]));
        let clamped: Vec<usize> = (0..3).filter(|&i| s.excess[i] > 0.0).collect();
        assert!(!clamped.is_empty(), "{:?}", s.angles);
        for i in clamped {
            assert!(s.angles[i] == lo[i] || s.angles[i] == hi[i]);
        }
        // The smaller violation wins: the second branch needs θ₂ = π − 0.2 (0.94 over), the first
        // θ₁ = π − 0.01 (2.13 over).
        assert!((s.excess[1] - (PI - 1.2)).abs() < 1e-9, "{:?}", s.excess);
        assert!(s.residual > 0.1 && s.residual < PI - 1.2 + 1e-9);
    }

    #[test]
    fn gimbal_lock_keeps_the_previous_first_angle() {
        // x, y, x with θ₂ = 0: only θ₁ + θ₃ is determined.
        let w = [Vector3::x(), Vector3::y(), Vector3::x()];
        let t = rot(&w, &[0.7, 0.0, 0.2]);
        let s = decompose(&w, &t, &[0.4, 0.0, 0.0], &FREE, &FREE_HI);
        assert!(s.residual < 1e-12);
        assert!((s.angles[0] - 0.4).abs() < 1e-12 && (s.angles[2] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn one_and_two_joints_are_least_squares_projections() {
        // One joint: the twist about the axis of a rotation with some swing.
        let w = [Vector3::z()];
        let t = axis_angle_rotation(&Vector3::z(), 0.8) * axis_angle_rotation(&Vector3::x(), 0.1);
        let s = decompose(&w, &t, &[0.0], &[-3.0], &[3.0]);
        assert!((s.angles[0] - 0.8).abs() < 1e-12);
        assert!((s.residual - 0.1).abs() < 1e-12);
        // Two joints, exactly reachable.
        let w = [Vector3::y(), Vector3::x()];
        let t = rot(&w, &[0.5, -0.7]);
        let s = decompose(&w, &t, &[0.0, 0.0], &[-3.0, -3.0], &[3.0, 3.0]);
        assert!((s.angles[0] - 0.5).abs() < 1e-9 && (s.angles[1] + 0.7).abs() < 1e-9);
    }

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
