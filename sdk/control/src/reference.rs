//! Sampling a [`RobotReference`] at control time (SignBot's motion-library rule, from ASE's
//! `motion_lib.py`).

use nalgebra::{UnitQuaternion, Vector3};

use super::ControlError;
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::RobotReference;
use signbot_core::rotation::{quat_from_xyzw, quat_to_xyzw, roll_pitch_yaw};

/// The reference at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSample {
    /// Reference time τ \[s\].
    pub time: f64,
    /// Joint positions q̂ (canonical order) [rad or m].
    pub q: Vec<f64>,
    /// Joint velocities q̂̇ [rad/s or m/s].
    pub qd: Vec<f64>,
    /// Keypoint positions in the world, `keypoints × 3` \[m\].
    pub keypoints: Vec<f64>,
    /// Root position in the world \[m\].
    pub root_position: [f64; 3],
    /// Root orientation, quaternion **xyzw**.
    pub root_orientation_xyzw: [f64; 4],
    /// Root linear velocity, world frame [m/s].
    pub root_linear_velocity: [f64; 3],
    /// Root angular velocity, world frame [rad/s].
    pub root_angular_velocity: [f64; 3],
}

impl ReferenceSample {
    /// A zero sample of the given sizes.
    pub fn zeros(dof: usize, keypoints: usize) -> Self {
        Self {
            time: 0.0,
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            keypoints: vec![0.0; 3 * keypoints],
            root_position: [0.0; 3],
            root_orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            root_linear_velocity: [0.0; 3],
            root_angular_velocity: [0.0; 3],
        }
    }

    /// The root orientation as a unit quaternion.
    pub fn root_orientation(&self) -> UnitQuaternion<f64> {
        quat_from_xyzw(&self.root_orientation_xyzw)
    }

    /// Root roll, pitch, yaw \[rad\] (ZYX).
    pub fn root_roll_pitch_yaw(&self) -> [f64; 3] {
        roll_pitch_yaw(&self.root_orientation_xyzw)
    }

    /// Keypoint `k`'s world position \[m\].
    pub fn keypoint(&self, k: usize) -> Vector3<f64> {
        Vector3::new(
            self.keypoints[3 * k],
            self.keypoints[3 * k + 1],
            self.keypoints[3 * k + 2],
        )
    }
}

/// Samples a reference at any time: root position and keypoints blended linearly, root rotation
/// slerped, joint positions blended linearly; velocities from the earlier frame (no blend), as
/// SignBot's motion library does. Times outside [0, T] clamp to the ends.
///
/// # Example
/// ```
/// use signbot_control::{ReferenceSample, ReferenceSampler};
/// use signbot_core::motion::RobotReference;
///
/// let reference = RobotReference {
///     embodiment: "bar".into(),
///     fps: 10.0,
///     dof_names: vec!["j".into()],
///     q: vec![0.0, 1.0],
///     qd: vec![10.0, 10.0],
///     keypoint_names: vec![],
///     keypoints: vec![],
///     root_position: vec![0.0; 6],
///     root_orientation_xyzw: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
///     root_linear_velocity: vec![0.0; 6],
///     root_angular_velocity: vec![0.0; 6],
///     text: None,
/// };
/// let sampler = ReferenceSampler::new(reference)?;
/// let mut sample = ReferenceSample::zeros(1, 0);
/// sampler.sample(0.05, &mut sample);
/// assert!((sample.q[0] - 0.5).abs() < 1e-12);
/// # Ok::<(), signbot_control::ControlError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ReferenceSampler {
    reference: RobotReference,
}

impl ReferenceSampler {
    /// Checks the reference (shapes, finite values) and wraps it.
    pub fn new(reference: RobotReference) -> Result<Self, ControlError> {
        reference
            .validate()
            .map_err(|detail| ControlError::Reference { detail })?;
        Ok(Self { reference })
    }

    /// Checks the reference against an embodiment (its name, DoF names in canonical order and
    /// keypoint names) and wraps it.
    pub fn for_embodiment(
        reference: RobotReference,
        embodiment: &EmbodimentSpec,
    ) -> Result<Self, ControlError> {
        let bad = |detail: String| Err(ControlError::Reference { detail });
        if reference.embodiment != embodiment.name() {
            return bad(format!(
                "it was made for the embodiment '{}', not '{}' (retarget the motion for '{}')",
                reference.embodiment,
                embodiment.name(),
                embodiment.name()
            ));
        }
        let names: Vec<&str> = embodiment.model().dof_names().collect();
        if reference.dof_names.len() != names.len() {
            return bad(format!(
                "it has {} DoFs, the embodiment '{}' has {}",
                reference.dof_names.len(),
                embodiment.name(),
                names.len()
            ));
        }
        for (i, (a, &b)) in reference.dof_names.iter().zip(&names).enumerate() {
            if a != b {
                return bad(format!(
                    "DoF {i} is '{a}', the embodiment's is '{b}' (joint order differs)"
                ));
            }
        }
        let keypoints: Vec<&str> = embodiment
            .keypoints()
            .iter()
            .map(|k| k.name.as_str())
            .collect();
        if reference
            .keypoint_names
            .iter()
            .map(String::as_str)
            .ne(keypoints.iter().copied())
        {
            return bad(format!(
                "keypoints {:?} differ from the embodiment's {:?}",
                reference.keypoint_names, keypoints
            ));
        }
        Self::new(reference)
    }

    /// The wrapped reference.
    pub fn reference(&self) -> &RobotReference {
        &self.reference
    }

    /// The motion length T = (N − 1) / fps \[s\].
    pub fn duration(&self) -> f64 {
        (self.reference.frames() - 1) as f64 / self.reference.fps
    }

    /// A zero sample of this reference's sizes.
    pub fn empty_sample(&self) -> ReferenceSample {
        ReferenceSample::zeros(self.reference.dof(), self.reference.keypoint_names.len())
    }

    /// Samples the reference at `t` \[s\] into `out` (sized by [`empty_sample`](Self::empty_sample)).
    pub fn sample(&self, t: f64, out: &mut ReferenceSample) {
        let r = &self.reference;
        let n = r.frames();
        let fps = r.fps;
        let span = self.duration();
        let p = if span > 0.0 {
            (t / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let i0 = ((p * (n - 1) as f64).floor() as usize).min(n - 1);
        let i1 = (i0 + 1).min(n - 1);
        let blend = if i1 == i0 {
            0.0
        } else {
            ((t.clamp(0.0, span) - i0 as f64 / fps) * fps).clamp(0.0, 1.0)
        };
        let lerp = |a: f64, b: f64| a + (b - a) * blend;
        out.time = t;
        let dof = r.dof();
        for j in 0..dof {
            out.q[j] = lerp(r.q[i0 * dof + j], r.q[i1 * dof + j]);
            out.qd[j] = r.qd[i0 * dof + j];
        }
        let k3 = r.keypoint_names.len() * 3;
        for c in 0..k3 {
            out.keypoints[c] = lerp(r.keypoints[i0 * k3 + c], r.keypoints[i1 * k3 + c]);
        }
        for c in 0..3 {
            out.root_position[c] = lerp(r.root_position[3 * i0 + c], r.root_position[3 * i1 + c]);
            out.root_linear_velocity[c] = r.root_linear_velocity[3 * i0 + c];
            out.root_angular_velocity[c] = r.root_angular_velocity[3 * i0 + c];
        }
        let quat = |i: usize| {
            let s = &r.root_orientation_xyzw[4 * i..4 * i + 4];
            quat_from_xyzw(&[s[0], s[1], s[2], s[3]])
        };
        let (qa, qb) = (quat(i0), quat(i1));
        let q = qa.try_slerp(&qb, blend, 1e-9).unwrap_or(qa);
        out.root_orientation_xyzw = quat_to_xyzw(&q);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roll_pitch_yaw_of_a_pure_yaw() {
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.7);
        let rpy = roll_pitch_yaw(&quat_to_xyzw(&q));
        assert!((rpy[2] - 0.7).abs() < 1e-12 && rpy[0].abs() < 1e-12 && rpy[1].abs() < 1e-12);
        let q = UnitQuaternion::from_euler_angles(0.2, -0.3, 1.1);
        let rpy = roll_pitch_yaw(&quat_to_xyzw(&q));
        for (a, b) in rpy.iter().zip([0.2, -0.3, 1.1]) {
            assert!((a - b).abs() < 1e-12, "{rpy:?}");
        }
    }
}
