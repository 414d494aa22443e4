use super::*;
use signbot_core::embodiment::infer_manifest::infer_manifest;
use signbot_core::model::{BaseJoint, LoadOptions, RobotModel};
use signbot_core::motion::POSE_VALUES;

/// An embodiment inferred from the three-finger humanoid's URDF alone.
fn inferred() -> EmbodimentSpec {
    let urdf = signbot_testing::humanoids::three_finger_humanoid(0.01);
    let model = RobotModel::from_urdf_str_with(&urdf, BaseJoint::Floating, LoadOptions::lenient())
        .unwrap()
        .0;
    let text = infer_manifest(&model, "three_finger", "robot.urdf");
    EmbodimentSpec::from_sources(&text, "/nowhere/three_finger.toml", &urdf).unwrap()
}

/// 1.5 s of SMPL-X: arms lowered from the T-pose, waving at the shoulders and elbows, the
/// right hand curling its fingers.
fn waving() -> SmplxClip {
    let fps = 30.0;
    let frames = 46;
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for f in 0..frames {
        let t = f as f64 / fps;
        let p = &mut poses[f * POSE_VALUES..(f + 1) * POSE_VALUES];
        let wave = (2.0 * std::f64::consts::PI * 0.7 * t).sin();
        p[16 * 3 + 2] = -1.1 + 0.3 * wave;
        p[17 * 3 + 2] = 1.1 - 0.3 * wave;
        p[18 * 3 + 1] = -0.8 - 0.4 * wave;
        p[19 * 3 + 1] = 0.8 + 0.4 * wave;
        // Right-hand finger curls (SMPL-X joints 40–54, flexion about z).
        for j in 40..55 {
            p[j * 3 + 2] = 0.5 * (1.0 + wave);
        }
    }
    SmplxClip {
        fps,
        poses,
        trans: vec![0.0; frames * 3],
        betas: vec![],
        flat_hand_mean: true,
        text: None,
    }
}

fn retargeted() -> (EmbodimentSpec, RobotReference, PositionRetargetReport) {
    let spec = inferred();
    let (reference, report) = retarget_clip_positions(
        &spec,
        &HumanSkeleton::default(),
        &waving(),
        &PositionRetargetOptions::default(),
    )
    .unwrap();
    (spec, reference, report)
}

#[test]
fn arm_keypoints_of_an_inferred_humanoid_land_on_their_targets() {
    let (_, reference, report) = retargeted();
    assert_eq!(reference.frames(), report.frames);
    assert_eq!(report.arms, vec![Side::Left, Side::Right]);
    let arm = report.arm_error_mm.unwrap();
    // The targets are within reach by construction (the robot's own segment lengths): what is
    // left is the smoothness lag and the few steps per frame.
    assert!(arm.mean < 5.0 && arm.max < 30.0, "{arm:?}");
    assert!(report.palm_error_mm.unwrap().mean < 20.0);
    assert!(report.hand_error_mm.unwrap().mean < 40.0);
}

#[test]
fn joint_limits_hold_in_every_frame() {
    let (spec, reference, _) = retargeted();
    let model = spec.model();
    let dof = model.dof();
    for (i, &v) in reference.q.iter().enumerate() {
        let limits = &model.joints()[model.dof_joints()[i % dof]].limits;
        assert!(
            v >= limits.lower - 1e-9 && v <= limits.upper + 1e-9,
            "frame {} DoF {}: {v}",
            i / dof,
            i % dof
        );
    }
}

#[test]
fn frames_follow_each_other_smoothly() {
    let (spec, reference, _) = retargeted();
    let dof = spec.model().dof();
    let mut largest: f64 = 0.0;
    for k in 1..reference.frames() {
        for d in spec.group(JointGroup::LeftArm) {
            largest =
                largest.max((reference.q[k * dof + d] - reference.q[(k - 1) * dof + d]).abs());
        }
    }
    // The wave moves the human shoulder by at most 0.3 · 2π · 0.7 rad/s = 1.3 rad/s: 0.026 rad
    // per 50 Hz frame; a jump of several times that would be a flip between IK branches.
    assert!(largest < 0.15, "{largest} rad in one frame");
}

#[test]
fn legs_and_root_stay_at_the_default_stance() {
    let (spec, reference, _) = retargeted();
    let dof = spec.model().dof();
    for d in spec.group(JointGroup::Legs) {
        assert_eq!(
            reference.q[(reference.frames() - 1) * dof + d],
            spec.default_pose()[d]
        );
    }
}

#[test]
fn a_hand_alone_has_no_arm_to_retarget() {
    let spec = signbot_testing::repository_embodiment("linker_hand", "linker_hand.toml");
    assert!(!can_retarget(&spec));
    let err = retarget_clip_positions(
        &spec,
        &HumanSkeleton::default(),
        &waving(),
        &PositionRetargetOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, PositionRetargetError::NoArms { .. }), "{err}");
}

/// `retarget_motion`, every front end's entry point, sends a map-less embodiment's keypoint
/// clips here too (they went to the mapped robots' keypoint path, which moved only the hands).
#[test]
fn retarget_motion_places_the_arms_of_a_mapless_embodiment_from_keypoints() {
    let spec = inferred();
    let keypoints = KeypointClip::from_smplx(&waving(), &HumanSkeleton::default()).unwrap();
    let (direct, _) =
        retarget_keypoint_positions(&spec, &keypoints, &PositionRetargetOptions::default())
            .unwrap();
    let motion = signbot_core::motion::HumanMotion::Keypoints(keypoints);
    let reference = crate::retarget_motion(&spec, &HumanSkeleton::default(), &motion).unwrap();
    assert_eq!(reference.q, direct.q);
}
