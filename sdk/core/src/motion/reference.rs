//! The robot reference: what the controllers track (the paper's imitation goal o^y).

use nalgebra::Matrix3;

use super::skeleton::rotation_to_vector;
use crate::rotation::quat_from_xyzw;

/// How [`RobotReference::with_finite_difference_velocities`] differentiates the positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FiniteDifference {
    /// Central differences `(x[f+1] − x[f−1]) / 2h`, one-sided at the first and the last frame:
    /// centred on the frame (no lag) and second-order accurate. What the retargeter uses.
    Central,
    /// Forward differences `(x[f+1] − x[f]) / h`, the last frame at rest (0): the velocity of
    /// the straight segment the control crate's `ReferenceSampler` follows from frame `f` to `f+1`
    /// (it interpolates positions linearly and holds frame `f`'s velocity).
    Forward,
}

/// A retargeted motion for one embodiment, sampled at a fixed rate: per frame the reference joint
/// positions and velocities of every DoF (canonical order), the keypoint positions, and the root's
/// pose and velocity. Arrays are row-major by frame.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotReference {
    /// The embodiment's name.
    pub embodiment: String,
    /// Frames per second (the control rate).
    pub fps: f64,
    /// DoF names in canonical order (checked against the embodiment when used).
    pub dof_names: Vec<String>,
    /// `frames × dof` joint positions q̂ [rad or m].
    pub q: Vec<f64>,
    /// `frames × dof` joint velocities q̂̇ [rad/s or m/s].
    pub qd: Vec<f64>,
    /// Keypoint names, in the embodiment's keypoint order.
    pub keypoint_names: Vec<String>,
    /// `frames × keypoints × 3` keypoint positions in the world frame \[m\].
    pub keypoints: Vec<f64>,
    /// `frames × 3` root position in the world \[m\] (z is the root height).
    pub root_position: Vec<f64>,
    /// `frames × 4` root orientation, quaternion **xyzw**.
    pub root_orientation_xyzw: Vec<f64>,
    /// `frames × 3` root linear velocity, world frame [m/s].
    pub root_linear_velocity: Vec<f64>,
    /// `frames × 3` root angular velocity, world frame [rad/s].
    pub root_angular_velocity: Vec<f64>,
    /// The text the motion signs, when known.
    pub text: Option<String>,
}

impl RobotReference {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.root_position.len() / 3
    }

    /// Number of DoFs.
    pub fn dof(&self) -> usize {
        self.dof_names.len()
    }

    /// Joint positions of one frame.
    pub fn q(&self, frame: usize) -> &[f64] {
        let n = self.dof();
        &self.q[frame * n..(frame + 1) * n]
    }

    /// Joint velocities of one frame.
    pub fn qd(&self, frame: usize) -> &[f64] {
        let n = self.dof();
        &self.qd[frame * n..(frame + 1) * n]
    }

    /// The reference with every velocity computed from the positions by finite differences
    /// over the frame period `h = 1 / fps`: the joint velocities `qd` from `q`, the root's
    /// linear velocity from `root_position` and its angular velocity (world frame) from
    /// `root_orientation_xyzw`, as the rotation vector of the relative rotation
    /// `R[b] R[a]ᵀ` over the frames' time apart. A single frame is at rest.
    ///
    /// The velocity arrays are replaced (whatever they held, even nothing).
    ///
    /// # Panics
    /// If `q` or `root_orientation_xyzw` hold fewer values than [`Self::frames`] implies.
    ///
    /// ```
    /// use signbot_core::motion::{FiniteDifference, RobotReference};
    ///
    /// let reference = RobotReference {
    ///     embodiment: "arm".into(),
    ///     fps: 10.0,
    ///     dof_names: vec!["elbow".into()],
    ///     q: vec![0.0, 0.1, 0.4],
    ///     qd: Vec::new(),
    ///     keypoint_names: vec![],
    ///     keypoints: vec![],
    ///     root_position: vec![0.0; 9],
    ///     root_orientation_xyzw: [0.0, 0.0, 0.0, 1.0].repeat(3),
    ///     root_linear_velocity: Vec::new(),
    ///     root_angular_velocity: Vec::new(),
    ///     text: None,
    /// }
    /// .with_finite_difference_velocities(FiniteDifference::Central);
    /// // One-sided, central, one-sided.
    /// assert!((reference.qd[0] - 1.0).abs() < 1e-12);
    /// assert!((reference.qd[1] - 2.0).abs() < 1e-12);
    /// assert!((reference.qd[2] - 3.0).abs() < 1e-12);
    /// assert_eq!(reference.root_angular_velocity, vec![0.0; 9]);
    /// ```
    pub fn with_finite_difference_velocities(mut self, scheme: FiniteDifference) -> Self {
        let (frames, dof, fps) = (self.frames(), self.dof(), self.fps);
        let dt = 1.0 / fps;
        let mut qd = vec![0.0; frames * dof];
        let mut linear = vec![0.0; frames * 3];
        let mut angular = vec![0.0; frames * 3];
        let orientation = |f: usize| &self.root_orientation_xyzw[4 * f..4 * f + 4];
        let rotation = |f: usize| -> Matrix3<f64> {
            let o = orientation(f);
            quat_from_xyzw(&[o[0], o[1], o[2], o[3]])
                .to_rotation_matrix()
                .into_inner()
        };
        for f in 0..frames {
            let last = frames - 1;
            let (a, b) = match scheme {
                FiniteDifference::Central => (f.saturating_sub(1), (f + 1).min(last)),
                FiniteDifference::Forward => (f, (f + 1).min(last)),
            };
            if a == b {
                continue;
            }
            let rate = |difference: f64| match scheme {
                FiniteDifference::Central => difference / ((b - a) as f64 * dt),
                FiniteDifference::Forward => difference * fps,
            };
            for i in 0..dof {
                qd[f * dof + i] = rate(self.q[b * dof + i] - self.q[a * dof + i]);
            }
            for c in 0..3 {
                linear[3 * f + c] =
                    rate(self.root_position[3 * b + c] - self.root_position[3 * a + c]);
            }
            // A root that does not turn has no angular velocity (exactly, not up to round-off).
            if orientation(a) != orientation(b) {
                let w = rotation_to_vector(&(rotation(b) * rotation(a).transpose()));
                for c in 0..3 {
                    angular[3 * f + c] = rate(w[c]);
                }
            }
        }
        self.qd = qd;
        self.root_linear_velocity = linear;
        self.root_angular_velocity = angular;
        self
    }

    /// Checks that every array has the shape its frame count implies and that all values are
    /// finite; the error says which array and where.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(format!("fps is {}; expected a positive rate", self.fps));
        }
        let frames = self.frames();
        if frames == 0 {
            return Err("the reference has no frames".into());
        }
        let (n, k) = (self.dof(), self.keypoint_names.len());
        let arrays: [(&str, &[f64], usize); 7] = [
            ("q", &self.q, n),
            ("qd", &self.qd, n),
            ("keypoints", &self.keypoints, 3 * k),
            ("root_position", &self.root_position, 3),
            ("root_orientation_xyzw", &self.root_orientation_xyzw, 4),
            ("root_linear_velocity", &self.root_linear_velocity, 3),
            ("root_angular_velocity", &self.root_angular_velocity, 3),
        ];
        for (what, values, width) in arrays {
            if values.len() != frames * width {
                return Err(format!(
                    "{what} has {} values, expected {} ({frames} frames × {width})",
                    values.len(),
                    frames * width
                ));
            }
            if let Some(i) = values.iter().position(|x| !x.is_finite()) {
                return Err(format!(
                    "{what} is not finite at frame {}, value {} ({})",
                    i / width.max(1),
                    i % width.max(1),
                    values[i]
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three frames at 10 fps: a joint at t², the root moving along x at 1 m/s and turning
    /// about z at 0.5 rad/s.
    fn moving() -> RobotReference {
        let yaw = |f: f64| nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 0.05 * f).coords;
        RobotReference {
            embodiment: "test".into(),
            fps: 10.0,
            dof_names: vec!["j".into()],
            q: vec![0.0, 0.01, 0.04],
            qd: vec![7.0; 3],
            keypoint_names: vec![],
            keypoints: vec![],
            root_position: vec![0.0, 0.0, 1.0, 0.1, 0.0, 1.0, 0.2, 0.0, 1.0],
            root_orientation_xyzw: (0..3).flat_map(|f| yaw(f as f64).data.0[0]).collect(),
            root_linear_velocity: vec![],
            root_angular_velocity: vec![],
            text: None,
        }
    }

    fn close(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-12, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn central_differences_are_one_sided_at_the_ends() {
        let r = moving().with_finite_difference_velocities(FiniteDifference::Central);
        close(&r.qd, &[0.1, 0.2, 0.3]);
        close(&r.root_linear_velocity, &[1.0, 0.0, 0.0].repeat(3));
        close(&r.root_angular_velocity, &[0.0, 0.0, 0.5].repeat(3));
        assert!(r.validate().is_ok());
    }

    #[test]
    fn forward_differences_end_at_rest() {
        let r = moving().with_finite_difference_velocities(FiniteDifference::Forward);
        close(&r.qd, &[0.1, 0.3, 0.0]);
        close(
            &r.root_linear_velocity,
            &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        close(
            &r.root_angular_velocity,
            &[0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
        );
    }

    #[test]
    fn one_frame_is_at_rest() {
        let mut r = moving();
        r.q.truncate(1);
        r.root_position.truncate(3);
        r.root_orientation_xyzw.truncate(4);
        for scheme in [FiniteDifference::Central, FiniteDifference::Forward] {
            let r = r.clone().with_finite_difference_velocities(scheme);
            assert_eq!((r.qd, r.root_angular_velocity), (vec![0.0], vec![0.0; 3]));
        }
    }
}
