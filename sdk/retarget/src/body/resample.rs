//! Whole clips: resampled to the embodiment's control rate, retargeted frame by frame, with the
//! velocities and keypoints of the reference.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::smplx::JOINT_COUNT;
use signbot_core::motion::{RobotReference, SmplxClip, POSE_VALUES};

use super::{
    BodyRetargetError, BodyRetargetOptions, BodyRetargetReport, BodyRetargeter, HandInput,
    HandStage,
};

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
    // Bounded before anything is allocated for them (one control tick more than the span).
    signbot_core::limits::frames_for("the clip at the control rate", last_time + dt, hz)
        .map_err(|detail| BodyRetargetError::TooManyFrames { detail })?;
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
    let reference = crate::assemble_reference(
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

#[cfg(test)]
mod tests {
    use super::*;

    fn h1() -> EmbodimentSpec {
        EmbodimentSpec::from_manifest_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../embodiments/h1/h1.toml"
        ))
        .unwrap()
    }

    fn clip(frames: usize, fps: f64) -> SmplxClip {
        SmplxClip {
            fps,
            poses: vec![0.0; frames * POSE_VALUES],
            trans: vec![0.0; frames * 3],
            betas: vec![],
            flat_hand_mean: true,
            text: None,
        }
    }

    #[test]
    fn a_clip_at_an_absurd_frame_rate_is_refused_before_resampling() {
        // 1e-6 fps: two frames 11.6 days apart, 50 million control ticks (it aborted).
        let e = retarget_clip(
            &h1(),
            &HumanSkeleton::default_adult(),
            &clip(2, 1e-6),
            &BodyRetargetOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, BodyRetargetError::InvalidClip { .. }), "{e}");
    }

    #[test]
    fn a_clip_longer_than_the_frame_limit_at_the_control_rate_is_refused() {
        // 4001 frames at 0.1 fps: 40 000 s, 2 million and one ticks at 50 Hz.
        let e = retarget_clip(
            &h1(),
            &HumanSkeleton::default_adult(),
            &clip(4001, 0.1),
            &BodyRetargetOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, BodyRetargetError::TooManyFrames { .. }), "{e}");
        assert!(e.to_string().contains("over the limit of 2000000"), "{e}");
    }
}
