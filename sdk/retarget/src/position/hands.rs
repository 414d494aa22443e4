//! The fingers of an inferred hand: dex-retargeting's vector method ([`crate::hand`]) with the
//! human keypoints turned into the robot palm's own axes.
//!
//! The vector method reads the human palm → fingertip vectors in dex-retargeting's operator
//! frame (+z wrist → middle finger, +x the palm normal; [`operator_frame_keypoints`]) as if
//! they were in the robot palm link's frame: right for hands whose URDF follows that convention
//! (the Linker palms), wrong by a rotation for any other. An inferred hand has no such promise,
//! so the rotation is measured: the same operator-frame construction applied to the robot's
//! own palm origin and its first two non-thumb knuckles (in the palm link frame, at the default
//! pose) gives the robot's operator axes `A` in palm coordinates, and the human vectors are fed
//! as `Aᵀ h` — operator axes on both sides, whatever the URDF's palm frame is. Landmarks are
//! scaled about the wrist to the built-in skeleton's wrist → middle MCP length first, as the
//! keypoint retargeter does (`crate::keypoints`), so that the inferred scaling (robot over
//! built-in hand) holds for any signer.

use nalgebra::{Matrix3, Vector3};

use signbot_core::embodiment::infer_chains::{infer_hand, Finger};
use signbot_core::embodiment::{EmbodimentSpec, HandRetargetConfig};
use signbot_core::kinematics;
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::side::Side;

use super::sample::HandLandmarks;
use crate::hand::{operator_frame_keypoints, HandRetargetError, HandRetargeter};

/// One hand's retargeter and what it did.
#[derive(Debug)]
pub(super) struct PalmHand {
    retargeter: HandRetargeter,
    /// `Aᵀ`: operator-frame coordinates → robot palm coordinates.
    to_palm: Matrix3<f64>,
    /// The built-in skeleton's wrist → middle MCP length \[m\].
    size: f64,
    scaling: f64,
    /// The human (origin, task) landmarks of each vector.
    pairs: Vec<(usize, usize)>,
    started: bool,
    pub(super) errors_mm: Vec<f64>,
}

impl PalmHand {
    pub(super) fn new(
        spec: &EmbodimentSpec,
        config: &HandRetargetConfig,
        fixed_q: &[f64],
    ) -> Result<Self, HandRetargetError> {
        let retargeter = HandRetargeter::new(spec.model(), config, fixed_q)?;
        let to_palm =
            palm_axes(spec, config, fixed_q).map_or_else(Matrix3::identity, |a| a.transpose());
        let skeleton = HumanSkeleton::default();
        let rest = skeleton.rest_positions();
        let s = config.side.index();
        Ok(Self {
            retargeter,
            to_palm,
            size: (rest[28 + 15 * s] - rest[20 + s]).norm(),
            scaling: config.scaling,
            pairs: config
                .human_origin
                .iter()
                .copied()
                .zip(config.human_task.iter().copied())
                .collect(),
            started: false,
            errors_mm: Vec::new(),
        })
    }

    pub(super) fn side(&self) -> Side {
        self.retargeter.side()
    }

    pub(super) fn dofs(&self) -> &[usize] {
        self.retargeter.dofs()
    }

    /// Retargets one frame's landmarks (signer frame); `None` holds the last output (before the
    /// first frame with the hand, the default pose). Returns the values of [`Self::dofs`] when
    /// there are any to write.
    pub(super) fn step(
        &mut self,
        landmarks: Option<&HandLandmarks>,
    ) -> Result<Option<Vec<f64>>, HandRetargetError> {
        let Some(landmarks) = landmarks else {
            return Ok(self.started.then(|| self.retargeter.output().to_vec()));
        };
        let operator = operator_frame_keypoints(landmarks, self.side());
        let length = Vector3::from(operator[9]).norm();
        if !(length > 1e-6 && length.is_finite()) {
            return Ok(self.started.then(|| self.retargeter.output().to_vec()));
        }
        let k = self.size / length;
        let palm: HandLandmarks =
            std::array::from_fn(|i| (self.to_palm * Vector3::from(operator[i]) * k).into());
        let out = self.retargeter.retarget(&palm)?.to_vec();
        self.started = true;
        let robot = self.retargeter.robot_vectors(&out)?;
        let mut sum = 0.0;
        for (r, (o, t)) in robot.iter().zip(&self.pairs) {
            let h = (Vector3::from(palm[*t]) - Vector3::from(palm[*o])) * self.scaling;
            sum += (Vector3::from(*r) - h).norm();
        }
        if !robot.is_empty() {
            self.errors_mm.push(1e3 * sum / robot.len() as f64);
        }
        Ok(Some(out))
    }
}

/// The robot palm's operator axes `A` (columns: operator x, y, z in palm-link coordinates) from
/// its origin link and first two non-thumb knuckles at `fixed_q` (module docs); `None` when the
/// hand has fewer than two such fingers or the vectors' origins differ.
fn palm_axes(
    spec: &EmbodimentSpec,
    config: &HandRetargetConfig,
    fixed_q: &[f64],
) -> Option<Matrix3<f64>> {
    let model = spec.model();
    let origin = *config.origin_links.first()?;
    if config.origin_links.iter().any(|&l| l != origin) {
        return None;
    }
    let hand = infer_hand(model, config.side, &config.dofs)?;
    let knuckles: Vec<usize> = hand
        .fingers
        .iter()
        .filter(|f| f.finger != Finger::Thumb)
        .map(|f| f.base_link)
        .take(2)
        .collect();
    let [index, middle] = knuckles[..] else {
        return None;
    };
    let mut data = model.data();
    kinematics::forward_kinematics(model, &mut data, fixed_q).ok()?;
    let palm = kinematics::link_pose(model, &data, origin);
    let local = |l: usize| {
        palm.inverse()
            .transform_point(&kinematics::link_pose(model, &data, l).translation)
    };
    let (p5, p9) = (local(index), local(middle));
    // Landmarks 0, 5 and 9 fix the operator frame; 1–3 carry the palm axes through it.
    let mut pseudo = [[0.0; 3]; 21];
    pseudo[5] = p5.into();
    pseudo[9] = p9.into();
    pseudo[1] = [1.0, 0.0, 0.0];
    pseudo[2] = [0.0, 1.0, 0.0];
    pseudo[3] = [0.0, 0.0, 1.0];
    let op = operator_frame_keypoints(&pseudo, config.side);
    let a = Matrix3::from_columns(&[
        Vector3::from(op[1]),
        Vector3::from(op[2]),
        Vector3::from(op[3]),
    ]);
    // A rotation or nothing (collinear knuckles give no frame).
    (a.iter().all(|x| x.is_finite()) && (a.determinant() - 1.0).abs() < 1e-6).then_some(a)
}
