//! The hands: dex-retargeting's vector method (paper §IV-A, AnyTeleop) on the clip's 21
//! landmarks, size-normalized, with absent frames held.

use nalgebra::Vector3;

use signbot_core::embodiment::HandRetargetConfig;
use signbot_core::model::RobotModel;
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::POSE_VALUES;
use signbot_core::side::Side;

use super::sample::HandLandmarks;
use super::{ErrorStats, HandTrackReport};
use crate::hand::{operator_frame_keypoints, HandRetargetError, HandRetargeter, HAND_KEYPOINTS};

/// How much farther than on the built-in hand a landmark may be from the wrist (relative to
/// wrist → middle MCP) before a frame is refused as implausible: 1.5, so about 3.2 palm lengths
/// where a stretched real hand reaches 2.1 — room for estimator noise, none for a landmark
/// thrown off the hand.
pub(super) const PLAUSIBLE_EXTENT: f64 = 1.5;

/// The built-in skeleton's rest hand: its farthest landmark's distance from the wrist over the
/// wrist → middle MCP distance.
fn reference_extent(side: Side) -> f64 {
    let skeleton = HumanSkeleton::default();
    let joints = skeleton
        .forward(&[0.0; POSE_VALUES], [0.0; 3])
        .expect("the built-in skeleton's rest pose evaluates");
    let hand = skeleton.hand_keypoints_from(&joints, side);
    let p = |k: usize| Vector3::from(hand[k]) - Vector3::from(hand[0]);
    (0..HAND_KEYPOINTS).map(|k| p(k).norm()).fold(0.0, f64::max) / p(9).norm()
}

/// One `[[retarget.hand]]` entry of the manifest fed with the clip's landmarks of its side.
#[derive(Debug, Clone)]
pub(super) struct HandTrack {
    retargeter: HandRetargeter,
    side: Side,
    human_origin: Vec<usize>,
    human_task: Vec<usize>,
    scaling: f64,
    /// Wrist → middle MCP length the landmarks are scaled to \[m\]; `None`: not scaled.
    reference_size: Option<f64>,
    /// The farthest a landmark may be from the wrist, in wrist → middle MCP lengths (see
    /// [`Self::operator_keypoints`]).
    max_extent: f64,
    /// What absent frames write: the last retargeted values (before the first retargeted frame,
    /// those of the first one, see [`Self::prime`]; the embodiment's default pose if the hand is
    /// never seen).
    hold: Vec<f64>,
    report: HandTrackReport,
    error_sum: f64,
}

impl HandTrack {
    /// A track for `config`, the other DoFs of `model` held at `fixed_q` (a full configuration,
    /// whose values for the hand's DoFs are also what a hand that never appears holds);
    /// `reference_size` is the wrist → middle MCP length to scale to (`None`: no scaling).
    pub(super) fn new(
        model: &RobotModel,
        config: &HandRetargetConfig,
        fixed_q: &[f64],
        reference_size: Option<f64>,
    ) -> Result<Self, HandRetargetError> {
        let retargeter = HandRetargeter::new(model, config, fixed_q)?;
        let qo = model.q_offset();
        let hold = config.dofs.iter().map(|&d| fixed_q[qo + d]).collect();
        Ok(Self {
            retargeter,
            side: config.side,
            human_origin: config.human_origin.clone(),
            human_task: config.human_task.clone(),
            scaling: config.scaling,
            reference_size,
            max_extent: PLAUSIBLE_EXTENT * reference_extent(config.side),
            hold,
            report: HandTrackReport {
                side: config.side,
                retargeted_frames: 0,
                held_frames: 0,
                degenerate_frames: 0,
                error_mm: None,
            },
            error_sum: 0.0,
        })
    }

    /// Which hand.
    pub(super) fn side(&self) -> Side {
        self.side
    }

    /// The DoFs written, canonical order.
    pub(super) fn dofs(&self) -> &[usize] {
        self.retargeter.dofs()
    }

    /// The landmarks as the retargeter takes them: in dex-retargeting's operator frame of this
    /// side (which mirrors a left hand onto a right one, see [`operator_frame_keypoints`]) and,
    /// with a reference size, scaled about the wrist so that wrist → middle MCP has that length.
    /// `None` when the palm is degenerate (wrist, index MCP and middle MCP collinear or
    /// coincident: no palm frame exists) or the hand implausible: a landmark farther from the
    /// wrist than [`PLAUSIBLE_EXTENT`] times the built-in hand's farthest landmark, both in
    /// wrist → middle MCP lengths. Real estimates have such frames (of the fingerspelling
    /// lexicon's 600 MediaPipe recordings, 1 % of the hand frames have a fingertip more than
    /// 12 palm lengths from the wrist, metres off); retargeted, one of them dominates a clip's
    /// error.
    pub(super) fn operator_keypoints(
        &self,
        landmarks: &HandLandmarks,
    ) -> Option<[[f64; 3]; HAND_KEYPOINTS]> {
        let mut op = operator_frame_keypoints(landmarks, self.side);
        let length = Vector3::from(op[9]).norm();
        let extent = op
            .iter()
            .map(|p| Vector3::from(*p).norm())
            .fold(0.0, f64::max);
        if !(length > 1e-6 && extent <= self.max_extent * length) {
            return None;
        }
        if let Some(size) = self.reference_size {
            // Wrist and middle MCP are both on the palm's rigid part, so this length does not
            // change with the finger pose: scaling to it removes the estimator's scale error
            // (and a signer's hand size) and leaves the hand's shape.
            let s = size / length;
            for p in op.iter_mut() {
                *p = p.map(|c| c * s);
            }
        }
        op.iter().flatten().all(|c| c.is_finite()).then_some(op)
    }

    /// Before the first frame: retargets the first frame in which the hand is usable (if any),
    /// keeps its values as the pose held until then, and starts the retargeter afresh, so that
    /// the first frame is solved again from the same cold start and gives the same values.
    pub(super) fn prime(&mut self, first: Option<&HandLandmarks>) -> Result<(), HandRetargetError> {
        self.retargeter.reset();
        if let Some(op) = first.and_then(|l| self.operator_keypoints(l)) {
            self.hold = self.retargeter.retarget(&op)?.to_vec();
            self.retargeter.reset();
        }
        Ok(())
    }

    /// One output frame: retargets the landmarks when present and usable, else holds. Returns
    /// the values of [`Self::dofs`].
    pub(super) fn step(
        &mut self,
        landmarks: Option<&HandLandmarks>,
    ) -> Result<&[f64], HandRetargetError> {
        let op = match landmarks {
            None => None,
            Some(l) => {
                let op = self.operator_keypoints(l);
                if op.is_none() {
                    self.report.degenerate_frames += 1;
                }
                op
            }
        };
        let Some(op) = op else {
            self.report.held_frames += 1;
            return Ok(&self.hold);
        };
        let values = self.retargeter.retarget(&op)?.to_vec();
        let error = self.vector_error(&op, &values)?;
        self.error_sum += error;
        let stats = self.report.error_mm.get_or_insert(ErrorStats::default());
        stats.max = stats.max.max(error);
        stats.samples += 1;
        stats.mean = self.error_sum / stats.samples as f64;
        self.report.retargeted_frames += 1;
        self.hold = values;
        Ok(&self.hold)
    }

    /// The vector method's error of a frame \[mm\]: the mean over the configured vectors of
    /// `‖r_i(x) − s·h_i‖`, the robot vector at the retargeted (filtered, as sent to the robot)
    /// values against the scaled human vector, both in the palm frame — the quantity the
    /// retargeter minimises (dex-retargeting's `VectorOptimizer`), without its Huber shaping.
    fn vector_error(
        &mut self,
        op: &[[f64; 3]; HAND_KEYPOINTS],
        values: &[f64],
    ) -> Result<f64, HandRetargetError> {
        let robot = self.retargeter.robot_vectors(values)?;
        let n = robot.len();
        let sum: f64 = robot
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let (o, t) = (op[self.human_origin[i]], op[self.human_task[i]]);
                let h = Vector3::new(t[0] - o[0], t[1] - o[1], t[2] - o[2]);
                (Vector3::from(*r) - h * self.scaling).norm()
            })
            .sum();
        Ok(1e3 * sum / n as f64)
    }

    /// What happened on this track.
    pub(super) fn report(&self) -> HandTrackReport {
        self.report.clone()
    }
}
