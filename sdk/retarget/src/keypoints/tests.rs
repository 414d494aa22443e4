//! Unit tests of keypoint retargeting on the repository's Linker hands and H1, with clips made
//! from SMPL-X poses by [`KeypointClip::from_smplx`].

use nalgebra::Vector3;

use signbot_core::embodiment::{EmbodimentSpec, HandRetargetConfig};
use signbot_core::motion::keypoints::{BodyPoint, KeypointClip};
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::{RobotReference, SmplxClip, POSE_VALUES};
use signbot_core::side::Side;

use super::hands::HandTrack;
use super::*;

fn spec(name: &str) -> EmbodimentSpec {
    let path = format!("{}/../../embodiments/{name}", env!("CARGO_MANIFEST_DIR"));
    EmbodimentSpec::from_manifest_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// SMPL-X pose index of joint `j`'s axis-angle component `c`.
fn at(frame: usize, j: usize, c: usize) -> usize {
    frame * POSE_VALUES + 3 * j + c
}

/// Both hands' finger joints (SMPL-X 25–54) flexed by `amount` rad: about the joints' z axis,
/// which curls a T-pose finger towards the palm (down), with the sign of each side.
fn flex_fingers(poses: &mut [f64], frame: usize, amount: f64) {
    for j in 25..55 {
        let sign = if j < 40 { -1.0 } else { 1.0 };
        // The thumb (left 37–39, right 52–54) curls about another axis; leave it straighter.
        let thumb = (37..40).contains(&j) || (52..55).contains(&j);
        poses[at(frame, j, 2)] = sign * amount * if thumb { 0.3 } else { 1.0 };
    }
}

fn smplx(frames: usize, fps: f64, poses: Vec<f64>) -> SmplxClip {
    assert_eq!(poses.len(), frames * POSE_VALUES);
    SmplxClip {
        fps,
        poses,
        trans: vec![0.0; frames * 3],
        betas: vec![],
        flat_hand_mean: true,
        text: None,
    }
}

/// A signing-like clip: both arms lowered in front of the body and moving, elbows bending, the
/// wrists turning and the fingers opening and closing.
fn signing(frames: usize, fps: f64) -> SmplxClip {
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for f in 0..frames {
        let t = f as f64 / fps;
        let (s, c) = ((2.0 * t).sin(), (1.3 * t).cos());
        // Shoulders: arms down (about the forward axis z) and forward (about y).
        poses[at(f, 16, 2)] = -0.9 + 0.2 * s;
        poses[at(f, 16, 1)] = -0.5 + 0.2 * c;
        poses[at(f, 17, 2)] = 0.9 - 0.2 * c;
        poses[at(f, 17, 1)] = 0.5 - 0.2 * s;
        // Elbows flexing (about y).
        poses[at(f, 18, 1)] = -1.0 - 0.4 * s;
        poses[at(f, 19, 1)] = 1.0 + 0.4 * c;
        // Wrists.
        poses[at(f, 20, 0)] = 0.3 * c;
        poses[at(f, 21, 0)] = -0.3 * s;
        flex_fingers(&mut poses, f, 0.5 + 0.4 * s);
    }
    smplx(frames, fps, poses)
}

fn keypoints(clip: &SmplxClip) -> KeypointClip {
    KeypointClip::from_smplx(clip, &HumanSkeleton::default()).unwrap()
}

fn dof_values(spec: &EmbodimentSpec, reference: &RobotReference, dofs: &[usize]) -> Vec<Vec<f64>> {
    assert_eq!(reference.dof_names.len(), spec.model().dof());
    (0..reference.frames())
        .map(|k| dofs.iter().map(|&d| reference.q(k)[d]).collect())
        .collect()
}

fn keypoint(reference: &RobotReference, frame: usize, name: &str) -> Vector3<f64> {
    let i = reference
        .keypoint_names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no keypoint {name}"));
    let v = &reference.keypoints[(frame * reference.keypoint_names.len() + i) * 3..][..3];
    Vector3::new(v[0], v[1], v[2])
}

/// The same hand configuration for the left Linker hand as for the right one (the manifests'
/// scalings differ, 1.2 and 1.45, as in SignBot), so that the two retargeters solve the same
/// problem up to the mirror.
fn left_like_right(left: &EmbodimentSpec, right: &EmbodimentSpec) -> HandRetargetConfig {
    HandRetargetConfig {
        scaling: right.hand_retarget()[0].scaling,
        ..left.hand_retarget()[0].clone()
    }
}

#[test]
fn a_left_hand_and_its_mirror_image_give_the_same_finger_joints() {
    let (right, left) = (
        spec("linker_hand/linker_hand.toml"),
        spec("linker_hand/linker_hand_left.toml"),
    );
    let clip = keypoints(&signing(40, 25.0));
    let left_config = left_like_right(&left, &right);
    let size = Some(reference_hand_size(Side::Left));
    let mut left_track = HandTrack::new(
        left.model(),
        &left_config,
        &left.default_configuration(),
        size,
    )
    .unwrap();
    let mut right_track = HandTrack::new(
        right.model(),
        &right.hand_retarget()[0],
        &right.default_configuration(),
        size,
    )
    .unwrap();
    // Joint names match between the two hands (both unprefixed).
    let names = |s: &EmbodimentSpec, dofs: &[usize]| -> Vec<String> {
        dofs.iter()
            .map(|&d| s.model().joints()[s.model().dof_joints()[d]].name.clone())
            .collect()
    };
    assert_eq!(
        names(&left, left_track.dofs()),
        names(&right, right_track.dofs())
    );
    // LinkerBot's left thumb joints turn the other way (their ranges are the right ones negated):
    // compare each joint in the direction its range says.
    let signs: Vec<f64> = left_track
        .dofs()
        .iter()
        .zip(right_track.dofs())
        .map(|(&l, &r)| {
            let limits =
                |s: &EmbodimentSpec, d: usize| s.model().joints()[s.model().dof_joints()[d]].limits;
            let (a, b) = (limits(&left, l), limits(&right, r));
            if a.lower == -b.upper && a.upper == -b.lower && a.lower != b.lower {
                -1.0
            } else {
                1.0
            }
        })
        .collect();
    assert!(signs.contains(&-1.0) && signs.contains(&1.0));
    // LinkerBot's left thumb is its own model, not the mirrored right one: past its first
    // (rotation) joint its segments differ, and the two solutions differ by up to 0.33 rad there
    // (measured). Those two joints are left out; every other joint must agree.
    let compared: Vec<bool> = names(&left, left_track.dofs())
        .iter()
        .map(|n| n != "thumb_joint3" && n != "thumb_joint4")
        .collect();
    let mut largest: f64 = 0.0;
    let mut range: f64 = 0.0;
    let mut first: Option<Vec<f64>> = None;
    for f in 0..clip.frames() {
        let hand = clip.hand(f, Side::Left).unwrap();
        // The mirror image in the signer's sagittal plane (y → −y) is a right hand.
        let mirrored = hand.map(|p| [p[0], -p[1], p[2]]);
        let l = left_track.step(Some(&hand)).unwrap().to_vec();
        let r = right_track.step(Some(&mirrored)).unwrap().to_vec();
        for (((a, b), sign), _) in l.iter().zip(&r).zip(&signs).zip(&compared).filter(|x| *x.1) {
            largest = largest.max((a - sign * b).abs());
        }
        let first = first.get_or_insert_with(|| l.clone());
        for (a, b) in l.iter().zip(first.iter()) {
            range = range.max((a - b).abs());
        }
    }
    // The fingers do move (so equal joints are not trivially equal)...
    assert!(range > 0.2, "finger joints moved by {range} rad only");
    // ...and the two hands follow alike (measured 0.013 rad: the two models' small differences).
    assert!(largest < 0.03, "left vs mirrored right: {largest} rad");
    // Read with the wrong side, the mirror image gives a different hand pose.
    let wrong = HandTrack::new(
        left.model(),
        &left_config,
        &left.default_configuration(),
        size,
    )
    .unwrap();
    let hand = clip.hand(20, Side::Left).unwrap();
    let mirrored = hand.map(|p| [p[0], -p[1], p[2]]);
    let good = left_track.operator_keypoints(&hand).unwrap();
    let bad = wrong.operator_keypoints(&mirrored).unwrap();
    let differs = good
        .iter()
        .zip(&bad)
        .map(|(a, b)| (Vector3::from(*a) - Vector3::from(*b)).norm())
        .fold(0.0, f64::max);
    assert!(
        differs > 0.02,
        "a mirrored hand read as a left hand: {differs} m"
    );
}

#[test]
fn a_fist_closes_the_robot_hand_and_a_flat_hand_opens_it() {
    let spec = spec("linker_hand/linker_hand.toml");
    let run = |amount: f64| {
        let mut poses = vec![0.0; 10 * POSE_VALUES];
        for f in 0..10 {
            flex_fingers(&mut poses, f, amount);
        }
        let clip = keypoints(&smplx(10, 25.0, poses));
        let (reference, report) =
            retarget_keypoints(&spec, &clip, &KeypointRetargetOptions::default()).unwrap();
        let last = reference.frames() - 1;
        let palm = keypoint(&reference, last, "palm");
        let tips: f64 = ["index_tip", "middle_tip", "ring_tip", "little_tip"]
            .iter()
            .map(|n| (keypoint(&reference, last, n) - palm).norm())
            .sum::<f64>()
            / 4.0;
        (tips, report)
    };
    let (open, open_report) = run(0.0);
    let (fist, fist_report) = run(1.4);
    assert!(
        fist < 0.75 * open,
        "fingertips from the palm: fist {fist} m vs flat {open} m"
    );
    for r in [&open_report, &fist_report] {
        assert_eq!(r.held_frames(Side::Right), 0);
        assert_eq!(r.hands.len(), 1);
        assert!(r.arm_error_mm.is_none());
    }
}

#[test]
fn absent_frames_hold_the_last_pose_and_the_first_seen_one_before_it() {
    let spec = spec("linker_hand/linker_hand.toml");
    // At the control rate (50 fps), so output frames are the source frames.
    let frames = 12;
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for f in 0..frames {
        flex_fingers(&mut poses, f, 0.1 * f as f64);
    }
    let mut clip = keypoints(&smplx(frames, 50.0, poses));
    for f in [0, 1, 2, 7, 8] {
        clip.hand_present[1][f] = false;
    }
    let (reference, report) =
        retarget_keypoints(&spec, &clip, &KeypointRetargetOptions::default()).unwrap();
    assert_eq!(reference.frames(), frames);
    let dofs = &spec.hand_retarget()[0].dofs;
    let q = dof_values(&spec, &reference, dofs);
    for f in 0..3 {
        assert_eq!(q[f], q[3], "frame {f} holds the first seen frame's pose");
    }
    for f in [7, 8] {
        assert_eq!(q[f], q[6], "frame {f} holds the last pose");
    }
    assert_ne!(q[9], q[6], "the hand moves again when it is back");
    assert_ne!(q[4], q[3]);
    assert_eq!(report.held_frames(Side::Right), 5);
    assert_eq!(report.hands[0].retargeted_frames, 7);
    assert_eq!(report.hand_error_mm.unwrap().samples, 7);
    // A hand never seen stays at the default pose, every frame held.
    let mut none = clip.clone();
    none.hand_present[1] = vec![false; frames];
    none.hand_present[0][0] = true; // a clip needs some hand
    let (reference, report) =
        retarget_keypoints(&spec, &none, &KeypointRetargetOptions::default()).unwrap();
    let default = spec.default_configuration();
    let qo = spec.model().q_offset();
    for row in dof_values(&spec, &reference, dofs) {
        let expected: Vec<f64> = dofs.iter().map(|&d| default[qo + d]).collect();
        assert_eq!(row, expected);
    }
    assert_eq!(report.held_frames(Side::Right), frames);
    assert!(report.hand_error_mm.is_none());
}

/// On a clip made from SMPL-X on the built-in skeleton, the size normalization changes nothing:
/// at the control rate (no resampling difference) the hands are those of the SMPL-X path.
#[test]
fn smplx_keypoints_retarget_the_hands_as_the_smplx_path_does() {
    let spec = spec("linker_hand/linker_hand.toml");
    let clip = signing(30, 50.0);
    let (expected, _) = crate::retarget_clip_full(
        &spec,
        &HumanSkeleton::default(),
        &clip,
        &BodyRetargetOptions::default(),
        true,
    )
    .unwrap();
    let (got, _) = retarget_keypoints(
        &spec,
        &keypoints(&clip),
        &KeypointRetargetOptions::default(),
    )
    .unwrap();
    assert_eq!(got.frames(), expected.frames());
    let largest = got
        .q
        .iter()
        .zip(&expected.q)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(largest < 1e-6, "keypoint vs SMPL-X path: {largest} rad");
}

/// A reachable hand (landmarks whose vectors are a robot pose's divided by the scaling, built in
/// the operator frame at the reference size) held still: the vector error falls to the
/// smoothing term's lag, as in `tests/hand_retarget.rs` (≈ 1 mm after 10 frames).
#[test]
fn a_reachable_hand_is_reproduced() {
    let spec = spec("linker_hand/linker_hand.toml");
    let config = &spec.hand_retarget()[0];
    let size = reference_hand_size(Side::Right);
    let mut track = HandTrack::new(
        spec.model(),
        config,
        &spec.default_configuration(),
        Some(size),
    )
    .unwrap();
    let mut probe = crate::hand::HandRetargeter::new(spec.model(), config, &[]).unwrap();
    let pose: Vec<f64> = config
        .dofs
        .iter()
        .map(|&d| {
            let l = spec.model().joints()[spec.model().dof_joints()[d]].limits;
            l.lower + 0.4 * (l.upper - l.lower)
        })
        .collect();
    let vectors = probe.robot_vectors(&pose).unwrap();
    // Operator frame of a right hand: +z wrist → middle MCP, +y towards the thumb, +x out of
    // the palm; the index MCP is on the thumb side.
    let mut landmarks = [[0.0; 3]; 21];
    landmarks[9] = [0.0, 0.0, size];
    landmarks[5] = [0.0, 0.02, 0.95 * size];
    for (i, &task) in config.human_task.iter().enumerate() {
        landmarks[task] = vectors[i].map(|c| c / config.scaling);
    }
    let op = track.operator_keypoints(&landmarks).unwrap();
    for (a, b) in op.iter().zip(&landmarks) {
        assert!((Vector3::from(*a) - Vector3::from(*b)).norm() < 1e-12);
    }
    for _ in 0..60 {
        track.step(Some(&landmarks)).unwrap();
    }
    let error = track.report().error_mm.unwrap();
    assert_eq!(error.samples, 60);
    assert!(error.mean < 2.0, "{error:?}");
}

#[test]
fn errors_are_small_for_keypoints_made_from_smplx() {
    for name in ["linker_hand/linker_hand.toml", "h1/h1.toml"] {
        let spec = spec(name);
        let clip = keypoints(&signing(75, 25.0));
        let (reference, report) =
            retarget_keypoints(&spec, &clip, &KeypointRetargetOptions::default()).unwrap();
        assert_eq!(reference.fps, spec.rates().control_hz);
        assert_eq!(report.frames, reference.frames());
        assert_eq!(report.source_frames, 75);
        let hand = report.hand_error_mm.unwrap();
        println!("{name}: hand {hand:?}, arm {:?}", report.arm_error_mm);
        assert_eq!(hand.samples, report.frames * spec.hand_retarget().len());
        // The vector method's own residual on these human hands (the SMPL-X path solves the same
        // problem, see above): 8–36 mm mean for flat to fist hands on the Linker hands, 15 mm on
        // this clip. A wrongly mirrored or unnormalized hand leaves several centimetres.
        assert!(hand.mean < 25.0 && hand.max < 40.0, "{name}: hand {hand:?}");
        if spec.body_retarget().is_some() {
            let arm = report.arm_error_mm.unwrap();
            assert_eq!(arm.samples, report.frames * 4);
            // Measured 3.1 / 5.4 mm.
            assert!(arm.mean < 6.0 && arm.max < 12.0, "{name}: arm {arm:?}");
        } else {
            assert!(report.arm_error_mm.is_none());
        }
    }
}

#[test]
fn an_arm_pointing_forward_points_the_robots_arm_forward() {
    let spec = spec("h1/h1.toml");
    let frames = 5;
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for f in 0..frames {
        // SMPL-X: the left arm (rest along +x) turned about y by −90° points along +z, forward;
        // the right one lowered along the body (about z).
        poses[at(f, 16, 1)] = -std::f64::consts::FRAC_PI_2;
        poses[at(f, 17, 2)] = 1.4;
    }
    let clip = keypoints(&smplx(frames, 25.0, poses));
    let s = clip.body_point(0, BodyPoint::LeftShoulder);
    let w = clip.body_point(0, BodyPoint::LeftWrist);
    assert!((w - s).normalize().x > 0.99, "the human arm points forward");
    let (reference, report) =
        retarget_keypoints(&spec, &clip, &KeypointRetargetOptions::default()).unwrap();
    let last = reference.frames() - 1;
    let (shoulder, elbow, hand) = (
        keypoint(&reference, last, "left_shoulder"),
        keypoint(&reference, last, "left_elbow"),
        keypoint(&reference, last, "left_hand"),
    );
    for (what, v) in [("upper arm", elbow - shoulder), ("forearm", hand - elbow)] {
        let d = v.normalize();
        assert!(d.x > 0.95, "robot {what} direction {d}");
    }
    let down = (keypoint(&reference, last, "right_hand")
        - keypoint(&reference, last, "right_shoulder"))
    .normalize();
    assert!(down.z < -0.9, "robot right arm direction {down}");
    // A straight arm is the hard case: H1's shoulder axes do not meet, so its shoulder → elbow
    // centre distance is not the T-pose's (0.337 m) once the arm turns (0.352 m pointing
    // forward), and the robot's kinked arm cannot put both segments on one line. Measured 8 / 15 mm.
    let arm = report.arm_error_mm.unwrap();
    assert!(arm.mean < 12.0 && arm.max < 25.0, "{arm:?}");
}

#[test]
fn nothing_to_retarget_is_an_error() {
    let spec = spec("linker_hand/linker_hand.toml");
    let clip = keypoints(&signing(5, 25.0));
    let options = KeypointRetargetOptions {
        hands: false,
        ..KeypointRetargetOptions::default()
    };
    let err = retarget_keypoints(&spec, &clip, &options).unwrap_err();
    assert!(matches!(
        err,
        KeypointRetargetError::NothingToRetarget { .. }
    ));
    assert!(err.to_string().contains("linker_hand"), "{err}");
    let mut short = clip.clone();
    short.fps = 0.0;
    let err = retarget_keypoints(&spec, &short, &KeypointRetargetOptions::default()).unwrap_err();
    assert!(
        matches!(err, KeypointRetargetError::InvalidClip { .. }),
        "{err}"
    );
}
