//! Known-answer tests of body retargeting (`signbot_retarget::body`) and of the human FK
//! (`signbot_core::motion::skeleton`) on the shipped embodiments H1 and W1.
//!
//! * (a) H1: random smooth robot motions (legs, torso, arms, wrists, root) are turned into SMPL-X
//!   motion on a skeleton with H1's proportions ([`matched_skeleton`]) and retargeted back: every
//!   joint within 1e-3 rad (observed ~2e-15).
//! * (b) H1: a hand-to-chin sign keeps the robot's palm within 3 cm of the robot's chin.
//! * (c) W1: the same known-answer test on W1's 7-DoF arms, neck and waist, with the IK on: the
//!   IK leaves an exact solution alone.
//! * (d) keypoint errors of a synthetic signing clip on H1 and W1 (printed: `--nocapture`).
//!
//! Manifests are loaded by path (the embodiment crates depend on this one).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::kinematics;
use signbot_core::motion::skeleton::{HumanSkeleton, SkeletonError};
use signbot_core::motion::smplx::{JOINT_COUNT, PARENTS};
use signbot_core::motion::{SmplxClip, POSE_VALUES};
use signbot_core::side::Side;
use signbot_core::spatial::axis_angle_rotation;
use signbot_retarget::body::{
    matched_skeleton, retarget_clip, retarget_clip_with_report, BodyRetargetError,
    BodyRetargetOptions, BodyRetargeter, FaceAnchor, FaceLandmark, FacePoint, RootMode,
    SMPLX_TO_ROBOT,
};

fn load(name: &str) -> EmbodimentSpec {
    let path = format!(
        "{}/../../embodiments/{name}/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    EmbodimentSpec::from_manifest_file(path).expect("manifest loads")
}

/// H1 has no head link. Its "chin" for these tests: a point of `torso_link` on the midline,
/// 0.12 m in front of the torso axis and 0.55 m above the pelvis origin, i.e. 0.11 m above the
/// shoulder-roll joints (z 0.439) and 0.14 m below the d435 cameras (z 0.693) — where the human
/// chin is relative to the shoulders (0.052 H above them, Drillis & Contini, and about 0.06 H in
/// front of the head joint) scaled by H1's arm-length ratio (≈ 1.26 for the 1.70 m skeleton).
fn h1_chin(spec: &EmbodimentSpec) -> FacePoint {
    FacePoint {
        link: spec.model().link_id("torso_link").unwrap(),
        offset: Vector3::new(0.12, 0.0, 0.55),
        landmark: FaceLandmark::Chin,
    }
}

/// W1's chin for these tests: W1's head is a sphere of radius 0.11 m centred 5 cm above the NECK2
/// axis (its `head` keypoint, `neck2` + (0, −0.05, 0); `neck2` is x forward, y down, z left). The
/// chin: the point of that sphere 7.5 cm in front of and 8 cm below its centre (the human chin is
/// 0.065 H below and 0.05 H in front of the head centre, scaled by W1's arm ratio ≈ 0.93).
fn w1_chin(spec: &EmbodimentSpec) -> FacePoint {
    FacePoint {
        link: spec.model().link_id("neck2").unwrap(),
        offset: Vector3::new(0.075, 0.03, 0.0),
        landmark: FaceLandmark::Chin,
    }
}

/// A small deterministic generator (no `rand` dependency).
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A smooth signal in [−1, 1]: three sines of 0.15–0.7 Hz with random phases.
    fn signal(&mut self) -> impl Fn(f64) -> f64 {
        let parts: Vec<(f64, f64, f64)> = (0..3)
            .map(|_| {
                (
                    self.range(0.3, 1.0),
                    self.range(0.15, 0.7),
                    self.range(0.0, std::f64::consts::TAU),
                )
            })
            .collect();
        let total: f64 = parts.iter().map(|p| p.0).sum();
        move |t| {
            parts
                .iter()
                .map(|(a, f, phase)| a * (std::f64::consts::TAU * f * t + phase).sin())
                .sum::<f64>()
                / total
        }
    }
}

/// A rotation vector from a matrix (precise near zero), via the quaternion.
fn log(m: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_matrix(m);
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s < 1e-15 {
        return v * 2.0;
    }
    v * (2.0 * s.atan2(w) / s)
}

fn exp(v: &Vector3<f64>) -> Matrix3<f64> {
    let a = v.norm();
    if a < 1e-15 {
        Matrix3::identity()
    } else {
        axis_angle_rotation(&(v / a), a)
    }
}

/// Robot motion: `frames` full configurations; the listed DoFs follow `centre + amplitude ·
/// signal(t)`, the others stay at the default pose. `root`: random smooth root motion.
fn robot_motion(
    spec: &EmbodimentSpec,
    frames: usize,
    fps: f64,
    seed: u64,
    dofs: &[(&str, f64, f64)],
    root: bool,
) -> Vec<Vec<f64>> {
    let model = spec.model();
    let qo = model.q_offset();
    let mut rng = Lcg(seed);
    let signals: Vec<(usize, f64, f64, _)> = dofs
        .iter()
        .map(|&(name, c, a)| {
            let d = model
                .dof_id(name)
                .unwrap_or_else(|| panic!("no DoF {name}"));
            let lim = model.joints()[model.dof_joints()[d]].limits;
            assert!(
                c - a > lim.lower && c + a < lim.upper,
                "{name}: {c} ± {a} outside [{}, {}]",
                lim.lower,
                lim.upper
            );
            (d, c, a, rng.signal())
        })
        .collect();
    let root_signals: Vec<_> = (0..6).map(|_| rng.signal()).collect();
    let base = spec.default_configuration();
    (0..frames)
        .map(|k| {
            let t = k as f64 / fps;
            let mut q = base.clone();
            for (d, c, a, s) in &signals {
                q[qo + d] = c + a * s(t);
            }
            if root && model.is_floating() {
                let v = |i: usize| root_signals[i](t) - root_signals[i](0.0);
                let rot = exp(&Vector3::new(0.15 * v(0), 0.15 * v(1), 0.6 * v(2)));
                let quat = UnitQuaternion::from_matrix(&rot);
                q[0] += 0.2 * v(3);
                q[1] += 0.2 * v(4);
                q[2] += 0.05 * v(5);
                q[3] = quat.i;
                q[4] = quat.j;
                q[5] = quat.k;
                q[6] = quat.w;
            }
            q
        })
        .collect()
}

/// The SMPL-X motion that the body retargeter maps back to `motion` (the inverse of the dual
/// T-pose transfer): for each mapped joint the human world rotation is `Pᵀ R_L(t) R_L,Tᵀ P`
/// (`R_L` the world rotation of the link the entry drives), the pelvis's is the robot root's, and
/// an unmapped joint turns with its parent. The root translation is the root displacement.
fn human_from_robot(spec: &EmbodimentSpec, motion: &[Vec<f64>], fps: f64) -> SmplxClip {
    let model = spec.model();
    let map = spec.body_retarget().unwrap();
    let qo = model.q_offset();
    let p = SMPLX_TO_ROBOT;
    let mut data = model.data();
    let mut tq = model.neutral_configuration().as_slice().to_vec();
    tq[qo..].copy_from_slice(&map.tpose);
    kinematics::forward_kinematics(model, &mut data, &tq).unwrap();
    let driven: Vec<(usize, usize, Matrix3<f64>)> = map
        .entries
        .iter()
        .filter(|e| !e.dofs.is_empty())
        .map(|e| {
            let last = *e.dofs.last().unwrap();
            let link = model.joints()[model.dof_joints()[last]].child_link;
            (
                e.smplx_joint,
                link,
                kinematics::link_pose(model, &data, link).rotation,
            )
        })
        .collect();
    let mut poses = Vec::with_capacity(motion.len() * POSE_VALUES);
    let mut trans = Vec::with_capacity(motion.len() * 3);
    for q in motion {
        kinematics::forward_kinematics(model, &mut data, q).unwrap();
        let mut global: [Option<Matrix3<f64>>; JOINT_COUNT] = [None; JOINT_COUNT];
        let root = kinematics::link_pose(model, &data, 0);
        global[0] = Some(p.transpose() * root.rotation * p);
        for (j, link, tpose) in &driven {
            let r = kinematics::link_pose(model, &data, *link).rotation;
            global[*j] = Some(p.transpose() * r * tpose.transpose() * p);
        }
        let mut g = [Matrix3::identity(); JOINT_COUNT];
        for j in 0..JOINT_COUNT {
            g[j] = match (global[j], PARENTS[j]) {
                (Some(m), _) => m,
                (None, Some(parent)) => g[parent],
                (None, None) => Matrix3::identity(),
            };
        }
        for j in 0..JOINT_COUNT {
            let local = match PARENTS[j] {
                Some(parent) => g[parent].transpose() * g[j],
                None => g[j],
            };
            poses.extend_from_slice(log(&local).as_slice());
        }
        let d = p.transpose()
            * (root.translation - Vector3::new(motion[0][0], motion[0][1], motion[0][2]));
        trans.extend_from_slice(d.as_slice());
    }
    SmplxClip {
        fps,
        poses,
        trans,
        betas: vec![0.0; 10],
        flat_hand_mean: true,
        text: None,
    }
}

/// Largest |q̂ − q| over the DoFs of the body map, with the DoF's name.
fn max_mapped_error(spec: &EmbodimentSpec, motion: &[Vec<f64>], q: &[f64]) -> (f64, String) {
    let model = spec.model();
    let (qo, n) = (model.q_offset(), model.dof());
    let mut worst = (0.0, String::new());
    for e in &spec.body_retarget().unwrap().entries {
        for &d in &e.dofs {
            for (k, truth) in motion.iter().enumerate() {
                let err = (q[k * n + d] - truth[qo + d]).abs();
                if err > worst.0 {
                    let name = model.joints()[model.dof_joints()[d]].name.clone();
                    worst = (err, format!("{name} at frame {k}"));
                }
            }
        }
    }
    worst
}

const H1_MOTION: &[(&str, f64, f64)] = &[
    ("left_hip_yaw_joint", 0.0, 0.3),
    ("left_hip_roll_joint", 0.0, 0.3),
    ("left_hip_pitch_joint", -0.4, 0.6),
    ("left_knee_joint", 0.8, 0.6),
    ("left_ankle_joint", -0.4, 0.35),
    ("right_hip_yaw_joint", 0.0, 0.3),
    ("right_hip_roll_joint", 0.0, 0.3),
    ("right_hip_pitch_joint", -0.4, 0.6),
    ("right_knee_joint", 0.8, 0.6),
    ("right_ankle_joint", -0.4, 0.35),
    ("torso_joint", 0.0, 0.8),
    ("left_shoulder_pitch_joint", -0.3, 0.8),
    ("left_shoulder_roll_joint", 0.4, 0.35),
    ("left_shoulder_yaw_joint", 0.3, 0.8),
    ("left_elbow_joint", 0.6, 0.6),
    ("left_hand_joint", 0.0, 1.2),
    ("left_wrist_joint0", 0.0, 0.8),
    ("left_wrist_joint1", 0.0, 0.8),
    ("right_shoulder_pitch_joint", -0.3, 0.8),
    ("right_shoulder_roll_joint", -0.4, 0.35),
    ("right_shoulder_yaw_joint", -0.3, 0.8),
    ("right_elbow_joint", 0.6, 0.6),
    ("right_hand_joint", 0.0, 1.2),
    ("right_wrist_joint0", 0.0, 0.8),
    ("right_wrist_joint1", 0.0, 0.8),
];

/// (a) H1: robot motion → SMPL-X on the matched skeleton → retargeted back within 1e-3 rad.
#[test]
fn h1_known_motion_is_recovered() {
    let spec = load("h1");
    let skeleton = matched_skeleton(&spec).unwrap();
    let fps = spec.rates().control_hz;
    let mut options = BodyRetargetOptions::default();
    options.root = RootMode::Follow;
    options.ik = None;
    for seed in [1, 2, 3] {
        let motion = robot_motion(&spec, 250, fps, seed, H1_MOTION, true);
        let clip = human_from_robot(&spec, &motion, fps);
        let (reference, report) =
            retarget_clip_with_report(&spec, &skeleton, &clip, &options).unwrap();
        assert_eq!(reference.frames(), motion.len());
        reference.validate().unwrap();
        let (err, at) = max_mapped_error(&spec, &motion, &reference.q);
        let mut root_rot: f64 = 0.0;
        let mut root_pos: f64 = 0.0;
        for (k, truth) in motion.iter().enumerate() {
            let o = &reference.root_orientation_xyzw[4 * k..4 * k + 4];
            let a =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o[3], o[0], o[1], o[2]));
            let b = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                truth[6], truth[3], truth[4], truth[5],
            ));
            root_rot = root_rot.max(a.angle_to(&b));
            let pos = Vector3::from_column_slice(&reference.root_position[3 * k..3 * k + 3]);
            root_pos = root_pos.max((pos - Vector3::new(truth[0], truth[1], truth[2])).norm());
        }
        let worst_residual = report.residuals.iter().map(|r| r.max).fold(0.0, f64::max);
        println!(
            "(a) H1 seed {seed}: {} frames, max joint error {err:.3e} rad ({at}), root \
             orientation {root_rot:.3e} rad, root position {root_pos:.3e} m, decomposition \
             residual ≤ {worst_residual:.3e} rad, clamps {}",
            motion.len(),
            report.clamps.len()
        );
        assert!(err < 1e-3, "joint error {err} at {at}");
        assert!(root_rot < 1e-6 && root_pos < 1e-6);
        assert!(report.clamps.is_empty(), "{:?}", report.clamps);
    }
}

/// (a, continued) The IK on the same H1 motion: H1's shoulder is not a ball joint (the pitch axis
/// passes 2 cm from the roll/yaw intersection), so the ball-jointed human's hands are not exactly
/// where the exact joint angles put H1's; the IK moves the arms by that much. Printed, bounded.
#[test]
fn h1_ik_moves_an_exact_solution_only_by_the_shoulder_offset() {
    let spec = load("h1");
    let skeleton = matched_skeleton(&spec).unwrap();
    let fps = spec.rates().control_hz;
    let motion = robot_motion(&spec, 250, fps, 7, H1_MOTION, true);
    let clip = human_from_robot(&spec, &motion, fps);
    let mut options = BodyRetargetOptions::default();
    options.root = RootMode::Follow;
    let (reference, report) = retarget_clip_with_report(&spec, &skeleton, &clip, &options).unwrap();
    let (err, at) = max_mapped_error(&spec, &motion, &reference.q);
    for arm in &report.ik {
        println!(
            "(a) H1 with IK, {:?} arm: hand-point error before {:.2} mm mean / {:.2} max, after \
             {:.3} mm / {:.3} mm",
            arm.side,
            1e3 * arm.mean_before,
            1e3 * arm.max_before,
            1e3 * arm.mean_after,
            1e3 * arm.max_after
        );
    }
    println!("(a) H1 with IK: largest joint change from the exact motion {err:.4} rad ({at})");
    assert!(err < 0.25, "{err} at {at}");
}

/// (b) A hand-to-chin sign: the human's right palm centre is brought to the chin and held; on H1
/// the robot's palm centre must stay within 3 cm of the robot's chin.
#[test]
fn h1_hand_to_chin_stays_at_the_chin() {
    let spec = load("h1");
    let skeleton = HumanSkeleton::default_adult();
    let rest = signing_rest_pose();
    let chin_pose = reach(&skeleton, &chin_start(), &[Reach::PalmToChin(Side::Right)]);
    let check = skeleton.forward(&chin_pose, [0.0; 3]).unwrap();
    let miss = (skeleton.palm_centre(&check, Side::Right) - skeleton.chin(&check)).norm();
    assert!(miss < 1e-4, "human palm {miss} m from the chin");
    let fps = spec.rates().control_hz;
    let keys = [
        (0.0, rest.clone()),
        (0.8, chin_pose.clone()),
        (2.0, chin_pose),
    ];
    let clip = keyframe_clip(&keys, fps);
    let hold: Vec<usize> = (((0.8 * fps) as usize)..clip.frames()).collect();
    for ik in [false, true] {
        let mut options = BodyRetargetOptions::default();
        options.face = FaceAnchor::Point(h1_chin(&spec));
        if !ik {
            options.ik = None;
        }
        let (reference, report) =
            retarget_clip_with_report(&spec, &skeleton, &clip, &options).unwrap();
        let clamps: Vec<String> = report
            .clamps
            .iter()
            .map(|c| format!("{} {} frames (≤ {:.3} rad)", c.name, c.frames, c.max_excess))
            .collect();
        println!("(b) IK {ik}: clamped: {}", clamps.join(", "));
        let retargeter = BodyRetargeter::new(&spec, &skeleton, &options).unwrap();
        let model = spec.model();
        let mut worst: f64 = 0.0;
        for &k in &hold {
            let mut q = spec.default_configuration();
            q[model.q_offset()..].copy_from_slice(reference.q(k));
            let hand = retargeter.robot_hand_point(&q, Side::Right).unwrap();
            let chin = retargeter.robot_face_point(&q).unwrap();
            worst = worst.max((hand - chin).norm());
        }
        println!(
            "(b) H1 hand-to-chin, IK {}: palm centre to chin ≤ {:.1} mm over the {} held frames",
            if ik { "on " } else { "off" },
            1e3 * worst,
            hold.len()
        );
        if ik {
            assert!(worst < 0.03, "palm {worst} m from the chin");
        }
    }
}

const W1_MOTION: &[(&str, f64, f64)] = &[
    ("WAIST", 0.0, 0.6),
    ("NECK1", 0.0, 0.6),
    ("NECK2", 0.1, 0.35),
    ("LEFT_J1", 0.0, 0.6),
    ("LEFT_J2", -1.2, 0.5),
    ("LEFT_J3", 0.0, 0.8),
    ("LEFT_J4", -0.9, 0.6),
    ("LEFT_J5", 0.0, 1.0),
    ("LEFT_J6", 0.0, 0.5),
    ("LEFT_J7", -0.3, 0.6),
    ("RIGHT_J1", 0.0, 0.6),
    ("RIGHT_J2", 1.2, 0.5),
    ("RIGHT_J3", 0.0, 0.8),
    ("RIGHT_J4", 0.9, 0.6),
    ("RIGHT_J5", 0.0, 1.0),
    ("RIGHT_J6", 0.0, 0.5),
    ("RIGHT_J7", 0.3, 0.6),
];

/// (c) W1: arms (J1–J7), waist and neck; root fixed; IK on with all anchors (shoulders, the
/// head, the other hand): exact, and the IK does not move it.
#[test]
fn w1_known_arm_motion_is_recovered_and_the_ik_leaves_it() {
    let spec = load("w1");
    let skeleton = matched_skeleton(&spec).unwrap();
    let fps = spec.rates().control_hz;
    for ik in [false, true] {
        let mut options = BodyRetargetOptions::default();
        if !ik {
            options.ik = None;
        }
        for seed in [11, 12] {
            let motion = robot_motion(&spec, 250, fps, seed, W1_MOTION, false);
            let clip = human_from_robot(&spec, &motion, fps);
            let (reference, report) =
                retarget_clip_with_report(&spec, &skeleton, &clip, &options).unwrap();
            let (err, at) = max_mapped_error(&spec, &motion, &reference.q);
            let ik_before = report.ik.iter().map(|a| a.max_before).fold(0.0, f64::max);
            println!(
                "(c) W1 seed {seed}, IK {}: max joint error {err:.3e} rad ({at}); hand-point \
                 target error before the IK ≤ {ik_before:.3e} m",
                if ik { "on " } else { "off" }
            );
            assert!(err < 1e-3, "{err} at {at}");
            if ik {
                assert_eq!(report.ik.len(), 2);
                assert!(ik_before < 1e-6, "targets inconsistent: {ik_before}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// A synthetic signing clip on the default skeleton.

/// Arms relaxed in front of the body (the neutral signing posture): upper arms 75° down from the
/// T-pose and 35° forward, elbows bent 1.5 rad.
fn signing_rest_pose() -> Vec<f64> {
    let mut pose = vec![0.0; POSE_VALUES];
    let set = |pose: &mut Vec<f64>, j: usize, m: Matrix3<f64>| {
        pose[3 * j..3 * j + 3].copy_from_slice(log(&m).as_slice());
    };
    let x = Vector3::x();
    let y = Vector3::y();
    let z = Vector3::z();
    set(&mut pose, 16, exp(&(x * -0.6)) * exp(&(z * -1.3)));
    set(&mut pose, 17, exp(&(x * -0.6)) * exp(&(z * 1.3)));
    set(&mut pose, 18, exp(&(y * -1.5)));
    set(&mut pose, 19, exp(&(y * 1.5)));
    pose
}

/// The start of the chin reach: the right upper arm 50° forward of hanging, the elbow bent 2.3 rad
/// (the left arm as in [`signing_rest_pose`]).
fn chin_start() -> Vec<f64> {
    let mut pose = signing_rest_pose();
    let m = exp(&(Vector3::x() * -0.9)) * exp(&(Vector3::z() * 1.4));
    pose[3 * 17..3 * 17 + 3].copy_from_slice(log(&m).as_slice());
    pose[3 * 19..3 * 19 + 3].copy_from_slice(&[0.0, 2.3, 0.0]);
    pose
}

enum Reach {
    /// This side's palm centre at the chin.
    PalmToChin(Side),
    /// Both palm centres together at a point 0.3 m in front of spine3.
    PalmsTogether,
}

/// Solves the human arms for the reach goals: per arm the shoulder rotation (3 values) and the
/// elbow as a hinge (flexion about its rest y axis, the anatomical flexion axis in the T-pose),
/// by Gauss–Newton with numerical derivatives, regularised towards `start` (so the redundant
/// elbow swivel stays where `start` puts it), the regularisation relaxed to zero at the end.
fn reach(skeleton: &HumanSkeleton, start: &[f64], goals: &[Reach]) -> Vec<f64> {
    let sides: Vec<Side> = match goals {
        [Reach::PalmToChin(s)] => vec![*s],
        _ => vec![Side::Left, Side::Right],
    };
    // Variables: shoulder rotation-vector components, and the elbow's y component.
    let vars: Vec<usize> = sides
        .iter()
        .flat_map(|s| {
            let (sh, el) = match s {
                Side::Left => (16usize, 18usize),
                Side::Right => (17, 19),
            };
            [3 * sh, 3 * sh + 1, 3 * sh + 2, 3 * el + 1]
        })
        .collect();
    let residual = |pose: &[f64]| -> Vec<f64> {
        let joints = skeleton.forward(pose, [0.0; 3]).unwrap();
        let mut r = Vec::new();
        for goal in goals {
            match goal {
                Reach::PalmToChin(s) => {
                    let d = skeleton.palm_centre(&joints, *s) - skeleton.chin(&joints);
                    r.extend_from_slice(d.as_slice());
                }
                Reach::PalmsTogether => {
                    let l = skeleton.palm_centre(&joints, Side::Left);
                    let rr = skeleton.palm_centre(&joints, Side::Right);
                    let front = joints[9].translation + Vector3::new(0.0, -0.05, 0.3);
                    r.extend_from_slice((l - rr).as_slice());
                    r.extend_from_slice(((l + rr) * 0.5 - front).as_slice());
                }
            }
        }
        r
    };
    let mut pose = start.to_vec();
    for it in 0..200 {
        let alpha = if it < 60 { 1e-2 } else { 1e-10 };
        let r0 = residual(&pose);
        let (m, n) = (r0.len(), vars.len());
        let mut j = nalgebra::DMatrix::zeros(m, n);
        for (c, &v) in vars.iter().enumerate() {
            let mut p = pose.clone();
            p[v] += 1e-7;
            let r1 = residual(&p);
            for i in 0..m {
                j[(i, c)] = (r1[i] - r0[i]) / 1e-7;
            }
        }
        let e = nalgebra::DVector::from_vec(r0);
        let x = nalgebra::DVector::from_iterator(n, vars.iter().map(|&v| pose[v] - start[v]));
        let h = j.transpose() * &j + nalgebra::DMatrix::identity(n, n) * alpha;
        let g = j.transpose() * e + x * alpha;
        let step = h.cholesky().unwrap().solve(&g);
        for (c, &v) in vars.iter().enumerate() {
            pose[v] -= step[c];
        }
    }
    pose
}

fn slerp(a: &[f64], b: &[f64], u: f64) -> [f64; 3] {
    let qa = UnitQuaternion::from_scaled_axis(Vector3::from_column_slice(a));
    let qb = UnitQuaternion::from_scaled_axis(Vector3::from_column_slice(b));
    let q = qa.slerp(&qb, u);
    let v = log(q.to_rotation_matrix().matrix());
    [v.x, v.y, v.z]
}

/// A clip through the keyframes `(time, pose)` with smoothstep timing and per-joint slerp.
fn keyframe_clip(keys: &[(f64, Vec<f64>)], fps: f64) -> SmplxClip {
    let end = keys.last().unwrap().0;
    let frames = (end * fps).round() as usize + 1;
    let mut poses = Vec::with_capacity(frames * POSE_VALUES);
    for k in 0..frames {
        let t = k as f64 / fps;
        let i = keys
            .iter()
            .rposition(|(kt, _)| *kt <= t)
            .unwrap()
            .min(keys.len() - 2);
        let (t0, a) = (&keys[i].0, &keys[i].1);
        let (t1, b) = (&keys[i + 1].0, &keys[i + 1].1);
        let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let u = u * u * (3.0 - 2.0 * u);
        for j in 0..JOINT_COUNT {
            poses.extend_from_slice(&slerp(&a[3 * j..3 * j + 3], &b[3 * j..3 * j + 3], u));
        }
    }
    SmplxClip {
        fps,
        poses,
        trans: vec![0.0; frames * 3],
        betas: vec![0.0; 10],
        flat_hand_mean: true,
        text: Some("synthetic signing".into()),
    }
}

/// The test clip of (d): rest → right hand at the chin → both palms together in front of the
/// chest → rest with the wrists twisted and the torso turned; 5 s.
fn signing_clip(skeleton: &HumanSkeleton, fps: f64) -> (SmplxClip, [f64; 2]) {
    let rest = signing_rest_pose();
    let chin = reach(skeleton, &chin_start(), &[Reach::PalmToChin(Side::Right)]);
    let together = reach(skeleton, &rest, &[Reach::PalmsTogether]);
    let mut twisted = rest.clone();
    twisted[3 * 20] = 0.6;
    twisted[3 * 21] = -0.6;
    twisted[3 * 9 + 1] = 0.3;
    twisted[3 * 12 + 1] = -0.2;
    let keys = [
        (0.0, rest.clone()),
        (1.0, chin.clone()),
        (1.6, chin),
        (2.6, together.clone()),
        (3.2, together),
        (4.2, twisted),
        (5.0, rest),
    ];
    (keyframe_clip(&keys, fps), [1.3, 2.9])
}

/// Per-keypoint position errors (mean, max) [m] of a retargeted clip: each robot keypoint against
/// the human body point that corresponds to it at the T-pose (same position relative to an
/// anchor, the human scaled to the robot, carried by the SMPL-X joint whose map entry carries the
/// robot link), both taken relative to the anchor: the same-side shoulder for arm keypoints
/// (scale: arm-length ratio), the root/pelvis otherwise (scale: root-to-shoulders ratio).
fn keypoint_errors(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    clip: &SmplxClip,
    options: &BodyRetargetOptions,
) -> Vec<(String, f64, f64)> {
    let model = spec.model();
    let qo = model.q_offset();
    let map = spec.body_retarget().unwrap();
    let reference = retarget_clip(spec, skeleton, clip, options).unwrap();
    assert_eq!(
        reference.frames(),
        clip.frames(),
        "the clip is at the control rate"
    );
    let retargeter = BodyRetargeter::new(spec, skeleton, options).unwrap();
    let p = SMPLX_TO_ROBOT;
    let pt = p.transpose();
    let mut data = model.data();
    let mut tq = model.neutral_configuration().as_slice().to_vec();
    tq[qo..].copy_from_slice(&map.tpose);
    kinematics::forward_kinematics(model, &mut data, &tq).unwrap();
    let tpose_data = data.clone();
    let centres = retargeter.joint_centres_tpose();
    let centre_of = |j: usize| centres.iter().find(|(s, _)| *s == j).map(|(_, c)| *c);
    // Driven link body of each entry → SMPL-X joint.
    let carriers: Vec<(usize, usize)> = map
        .entries
        .iter()
        .filter(|e| !e.dofs.is_empty())
        .map(|e| {
            let last = *e.dofs.last().unwrap();
            let link = model.joints()[model.dof_joints()[last]].child_link;
            (model.links()[link].body, e.smplx_joint)
        })
        .collect();
    let carrier_of = |link: usize| -> usize {
        let mut b = Some(model.links()[link].body);
        while let Some(body) = b {
            if let Some((_, j)) = carriers.iter().find(|(cb, _)| *cb == body) {
                return *j;
            }
            b = model.bodies()[body].parent;
        }
        0
    };
    // Shoulder anchors: the shoulder entry centre, fixed in its parent link.
    let shoulder_anchor = |j: usize| -> Option<(usize, Vector3<f64>)> {
        let e = map.entries.iter().find(|e| e.smplx_joint == j)?;
        let link = model.joints()[model.dof_joints()[e.dofs[0]]].parent_link;
        let c = centre_of(j)?;
        Some((
            link,
            kinematics::link_pose(model, &tpose_data, link)
                .inverse()
                .transform_point(&c),
        ))
    };
    let rest = skeleton.rest_positions();
    let shoulders_robot = (centre_of(16).unwrap() + centre_of(17).unwrap()) * 0.5;
    let shoulders_human = p * (rest[16] + rest[17]) * 0.5 - p * rest[0];
    let body_scale = shoulders_robot.norm() / shoulders_human.norm();
    struct Kp {
        name: String,
        link: usize,
        offset: Vector3<f64>,
        carrier: usize,
        anchor: Option<(usize, usize, Vector3<f64>)>, // human joint, robot link, offset
        scale: f64,
        human_offset: Vector3<f64>,
    }
    let kps: Vec<Kp> = spec
        .keypoints()
        .iter()
        .map(|k| {
            let carrier = carrier_of(k.link);
            let side = match carrier {
                16 | 18 | 20 => Some((16, Side::Left)),
                17 | 19 | 21 => Some((17, Side::Right)),
                _ => None,
            };
            let r_t = kinematics::link_pose(model, &tpose_data, k.link).transform_point(&k.offset);
            let (anchor, scale, r_a, h_a) = match side {
                Some((j, s)) => {
                    let (link, off) = shoulder_anchor(j).unwrap();
                    let r_a = kinematics::link_pose(model, &tpose_data, link).transform_point(&off);
                    (
                        Some((j, link, off)),
                        retargeter.arm_length_ratio(s).unwrap(),
                        r_a,
                        rest[j],
                    )
                }
                None => (None, body_scale, Vector3::zeros(), rest[0]),
            };
            let h_t = h_a + pt * (r_t - r_a) / scale;
            Kp {
                name: k.name.clone(),
                link: k.link,
                offset: k.offset,
                carrier,
                anchor,
                scale,
                human_offset: h_t - rest[carrier],
            }
        })
        .collect();
    let mut sums = vec![(0.0, 0.0); kps.len()];
    for f in 0..clip.frames() {
        let mut q = spec.default_configuration();
        q[qo..].copy_from_slice(reference.q(f));
        q[..qo].copy_from_slice(
            &[
                reference.root_position[3 * f],
                reference.root_position[3 * f + 1],
                reference.root_position[3 * f + 2],
                reference.root_orientation_xyzw[4 * f],
                reference.root_orientation_xyzw[4 * f + 1],
                reference.root_orientation_xyzw[4 * f + 2],
                reference.root_orientation_xyzw[4 * f + 3],
            ][..qo],
        );
        kinematics::forward_kinematics(model, &mut data, &q).unwrap();
        let joints = skeleton.forward(clip.pose(f), [0.0; 3]).unwrap();
        let root = kinematics::link_pose(model, &data, 0).translation;
        for (i, kp) in kps.iter().enumerate() {
            let r = kinematics::link_pose(model, &data, kp.link).transform_point(&kp.offset);
            let h = joints[kp.carrier].transform_point(&kp.human_offset);
            let (r_a, h_a) = match kp.anchor {
                Some((j, link, off)) => (
                    kinematics::link_pose(model, &data, link).transform_point(&off),
                    joints[j].translation,
                ),
                None => (root, joints[0].translation),
            };
            let e = ((r - r_a) - p * (h - h_a) * kp.scale).norm();
            sums[i].0 += e;
            sums[i].1 = f64::max(sums[i].1, e);
        }
    }
    kps.iter()
        .zip(sums)
        .map(|(kp, (sum, max))| (kp.name.clone(), sum / clip.frames() as f64, max))
        .collect()
}

/// (d) Keypoint errors of the synthetic signing clip on H1 and W1, IK off and on (printed), and
/// the hand–chin / hand–hand relations at the contact keyframes.
#[test]
fn keypoint_errors_on_h1_and_w1() {
    let skeleton = HumanSkeleton::default_adult();
    for robot in ["h1", "w1"] {
        let spec = load(robot);
        let fps = spec.rates().control_hz;
        let (clip, contacts) = signing_clip(&skeleton, fps);
        for ik in [false, true] {
            let mut options = BodyRetargetOptions::default();
            options.face = FaceAnchor::Point(if robot == "h1" {
                h1_chin(&spec)
            } else {
                w1_chin(&spec)
            });
            if !ik {
                options.ik = None;
            }
            let errors = keypoint_errors(&spec, &skeleton, &clip, &options);
            let line: Vec<String> = errors
                .iter()
                .map(|(n, mean, max)| format!("{n} {:.1}/{:.1}", 1e3 * mean, 1e3 * max))
                .collect();
            println!(
                "(d) {robot} IK {}: keypoint error mean/max [mm]: {}",
                if ik { "on " } else { "off" },
                line.join(", ")
            );
            let all_mean = errors.iter().map(|e| e.1).sum::<f64>() / errors.len() as f64;
            assert!(
                all_mean.is_finite() && all_mean < 0.15,
                "{robot}: {all_mean}"
            );
            // Contacts.
            let reference = retarget_clip(&spec, &skeleton, &clip, &options).unwrap();
            let retargeter = BodyRetargeter::new(&spec, &skeleton, &options).unwrap();
            let model = spec.model();
            let at = |t: f64| (t * fps).round() as usize;
            let config = |k: usize| {
                let mut q = spec.default_configuration();
                q[model.q_offset()..].copy_from_slice(reference.q(k));
                q
            };
            let q_chin = config(at(contacts[0]));
            let chin = retargeter
                .robot_face_point(&q_chin)
                .map(|c| (retargeter.robot_hand_point(&q_chin, Side::Right).unwrap() - c).norm());
            let q_hh = config(at(contacts[1]));
            let hh = (retargeter.robot_hand_point(&q_hh, Side::Left).unwrap()
                - retargeter.robot_hand_point(&q_hh, Side::Right).unwrap())
            .norm();
            println!(
                "(d) {robot} IK {}: right palm–chin {} mm at t = {} s, palm–palm {:.1} mm at t = {} s",
                if ik { "on " } else { "off" },
                chin.map_or("n/a".into(), |d| format!("{:.1}", 1e3 * d)),
                contacts[0],
                1e3 * hh,
                contacts[1]
            );
            if ik {
                assert!(hh < 0.03, "{robot}: palms {hh} m apart");
                assert!(
                    chin.unwrap() < 0.03,
                    "{robot}: palm {chin:?} m from the chin"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Human FK, hand keypoints, the hand mean, model joints.

#[test]
fn hand_keypoints_refuse_mean_relative_poses_without_a_mean() {
    let skeleton = HumanSkeleton::default_adult();
    let pose = vec![0.0; POSE_VALUES];
    assert_eq!(
        skeleton.hand_keypoints(&pose, [0.0; 3], Side::Left, false),
        Err(SkeletonError::MissingHandMean { side: Side::Left })
    );
    let message = SkeletonError::MissingHandMean { side: Side::Right }.to_string();
    assert!(
        message.contains("hands_meanr") && message.contains("flat_hand_mean"),
        "{message}"
    );
    // With a mean: mean-relative poses are the flat poses plus the mean.
    let mean_l: Vec<f64> = (0..45).map(|i| 0.02 * (i as f64 * 0.7).sin()).collect();
    let mean_r: Vec<f64> = (0..45).map(|i| 0.03 * (i as f64 * 0.3).cos()).collect();
    let with_mean = skeleton.clone().with_hands_mean(&mean_l, &mean_r).unwrap();
    let mut relative = vec![0.0; POSE_VALUES];
    relative[3 * 21 + 2] = 0.4;
    relative[3 * 41] = 0.2;
    let mut absolute = relative.clone();
    for k in 0..45 {
        absolute[75 + k] += mean_l[k];
        absolute[120 + k] += mean_r[k];
    }
    for side in [Side::Left, Side::Right] {
        let a = with_mean
            .hand_keypoints(&relative, [0.1, 0.2, 0.3], side, false)
            .unwrap();
        let b = skeleton
            .hand_keypoints(&absolute, [0.1, 0.2, 0.3], side, true)
            .unwrap();
        for (x, y) in a.iter().zip(&b) {
            for c in 0..3 {
                assert!((x[c] - y[c]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn rest_hand_keypoints_follow_the_mediapipe_order() {
    let skeleton = HumanSkeleton::default_adult();
    let pose = vec![0.0; POSE_VALUES];
    let k = skeleton
        .hand_keypoints(&pose, [0.0; 3], Side::Left, true)
        .unwrap();
    let v = |i: usize| Vector3::from(k[i]);
    // Fingers straight along +x (the left arm), thumb forward (+z), little finger back.
    for finger in 0..4 {
        let base = 5 + 4 * finger;
        for i in base..base + 3 {
            assert!(v(i + 1).x > v(i).x, "keypoint {i}");
        }
    }
    assert!(v(4).z > v(0).z + 0.05, "thumb tip forward");
    assert!(v(17).z < v(5).z, "little finger behind the index");
    assert!((v(12) - v(0)).norm() > 0.17, "hand length");
    // A fist: every finger flexed 90° at each joint curls its tip below and behind the MCP.
    let mut fist = pose.clone();
    for j in [25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36] {
        fist[3 * j + 2] = -std::f64::consts::FRAC_PI_2; // about z: +x towards −y (palmar)
    }
    let k = skeleton
        .hand_keypoints(&fist, [0.0; 3], Side::Left, true)
        .unwrap();
    for tip in [8, 12, 16, 20] {
        let (t, mcp) = (Vector3::from(k[tip]), Vector3::from(k[tip - 3]));
        assert!(
            t.y < mcp.y - 0.02 && t.x < mcp.x + 0.01,
            "tip {tip}: {t:?} vs {mcp:?}"
        );
    }
}

#[test]
fn forward_kinematics_composes_local_rotations() {
    let skeleton = HumanSkeleton::default_adult();
    let mut pose = vec![0.0; POSE_VALUES];
    pose[1] = std::f64::consts::FRAC_PI_2; // root: 90° about y
    pose[3 * 16 + 2] = -std::f64::consts::FRAC_PI_2; // left shoulder down
    let joints = skeleton.forward(&pose, [1.0, 2.0, 3.0]).unwrap();
    let rest = skeleton.rest_positions();
    assert!((joints[0].translation - (rest[0] + Vector3::new(1.0, 2.0, 3.0))).norm() < 1e-12);
    // The left elbow hangs below the shoulder, after the root's turn the arm's x offset became z.
    let d = joints[18].translation - joints[16].translation;
    assert!(
        (d - Vector3::new(0.0, -(rest[18] - rest[16]).norm(), 0.0)).norm() < 1e-12,
        "{d:?}"
    );
    let s = joints[16].translation - joints[0].translation;
    let r = rest[16] - rest[0];
    assert!((s - Vector3::new(r.z, r.y, -r.x)).norm() < 1e-12, "{s:?}");
    assert!(skeleton.forward(&pose[..10], [0.0; 3]).is_err());
}

#[test]
fn joints_come_from_the_smplx_regressor() {
    // A toy "model": 60 vertices, 4 shape directions, each joint the mean of two vertices.
    let v = 60;
    let template: Vec<f64> = (0..3 * v).map(|i| (i as f64 * 0.37).sin()).collect();
    let components = 4;
    let shapedirs: Vec<f64> = (0..3 * v * components)
        .map(|i| 0.01 * (i as f64 * 0.11).cos())
        .collect();
    let mut regressor = vec![0.0; JOINT_COUNT * v];
    for j in 0..JOINT_COUNT {
        regressor[j * v + j] = 0.5;
        regressor[j * v + (j + 1) % v] = 0.5;
    }
    let betas = [0.5, -1.0, 2.0];
    let skeleton =
        HumanSkeleton::from_smplx_model(&template, &shapedirs, &regressor, &betas).unwrap();
    let vertex = |i: usize| -> Vector3<f64> {
        Vector3::from_fn(|c, _| {
            let k = 3 * i + c;
            template[k]
                + (0..betas.len())
                    .map(|b| shapedirs[k * components + b] * betas[b])
                    .sum::<f64>()
        })
    };
    for j in 0..JOINT_COUNT {
        let expected = (vertex(j) + vertex((j + 1) % v)) * 0.5;
        assert!(
            (skeleton.rest_positions()[j] - expected).norm() < 1e-12,
            "joint {j}"
        );
    }
    assert!(matches!(
        HumanSkeleton::from_smplx_model(&template, &shapedirs, &regressor, &[0.0; 5]),
        Err(SkeletonError::TooManyBetas {
            got: 5,
            available: 4
        })
    ));
    assert!(matches!(
        HumanSkeleton::from_smplx_model(&template, &shapedirs, &regressor[1..], &betas),
        Err(SkeletonError::Shape { .. })
    ));
}

// ---------------------------------------------------------------------------------------------
// Clip handling, limits, errors.

#[test]
fn clips_are_resampled_to_the_control_rate() {
    let spec = load("h1");
    let skeleton = HumanSkeleton::default_adult();
    let (fast, _) = signing_clip(&skeleton, 50.0);
    // The same motion at 25 fps: every other frame.
    let frames = fast.frames().div_ceil(2);
    let slow = SmplxClip {
        fps: 25.0,
        poses: (0..frames)
            .flat_map(|k| fast.pose(2 * k).to_vec())
            .collect(),
        trans: vec![0.0; 3 * frames],
        ..fast.clone()
    };
    let mut options = BodyRetargetOptions::default();
    options.face = FaceAnchor::Point(h1_chin(&spec));
    let a = retarget_clip(&spec, &skeleton, &slow, &options).unwrap();
    assert_eq!(a.fps, 50.0);
    assert_eq!(a.frames(), 2 * (frames - 1) + 1);
    a.validate().unwrap();
    // At the clip's own frames the pose is the clip's: the robot matches the 50 fps retarget up
    // to the continuity reference (the previous frame), which differs; allow IK-level slack.
    let b = retarget_clip(&spec, &skeleton, &fast, &options).unwrap();
    let n = a.dof();
    let mut worst: f64 = 0.0;
    for k in 0..frames {
        for d in 0..n {
            worst = worst.max((a.q(2 * k)[d] - b.q(2 * k)[d]).abs());
        }
    }
    assert!(worst < 1e-3, "{worst}");
    // Velocities are the central differences of the positions.
    for k in 1..a.frames() - 1 {
        for d in 0..n {
            let fd = (a.q(k + 1)[d] - a.q(k - 1)[d]) * 0.5 * a.fps;
            assert!((a.qd(k)[d] - fd).abs() < 1e-9);
        }
    }
    assert_eq!(a.keypoint_names.len(), spec.keypoints().len());
    assert_eq!(a.text.as_deref(), Some("synthetic signing"));
}

#[test]
fn joint_limits_are_respected_and_reported() {
    let spec = load("h1");
    let skeleton = HumanSkeleton::default_adult();
    // A hyperextended elbow (bent backwards 1.5 rad) is beyond H1's elbow limit (−1.25).
    let mut pose = signing_rest_pose();
    pose[3 * 18..3 * 18 + 3].copy_from_slice(&[0.0, 1.5, 0.0]);
    let clip = SmplxClip {
        fps: 50.0,
        poses: [pose.clone(), pose].concat(),
        trans: vec![0.0; 6],
        betas: vec![],
        flat_hand_mean: true,
        text: None,
    };
    let mut options = BodyRetargetOptions::default();
    options.ik = None;
    let (reference, report) = retarget_clip_with_report(&spec, &skeleton, &clip, &options).unwrap();
    let model = spec.model();
    for k in 0..reference.frames() {
        for (d, &v) in reference.q(k).iter().enumerate() {
            let lim = model.joints()[model.dof_joints()[d]].limits;
            assert!(
                v >= lim.lower - 1e-12 && v <= lim.upper + 1e-12,
                "dof {d} = {v}"
            );
        }
    }
    let elbow = model.dof_id("left_elbow_joint").unwrap();
    let clamp = report
        .clamps
        .iter()
        .find(|c| c.dof == elbow)
        .expect("elbow clamp reported");
    assert_eq!(clamp.frames, 2);
    assert!(clamp.max_excess > 0.1, "{clamp:?}");
}

#[test]
fn errors_name_what_is_wrong() {
    let skeleton = HumanSkeleton::default_adult();
    let hand = load("linker_hand");
    let clip = SmplxClip {
        fps: 30.0,
        poses: vec![0.0; POSE_VALUES],
        trans: vec![0.0; 3],
        betas: vec![],
        flat_hand_mean: true,
        text: None,
    };
    let options = BodyRetargetOptions::default();
    match retarget_clip(&hand, &skeleton, &clip, &options) {
        Err(BodyRetargetError::NoBodyMap { embodiment }) => assert_eq!(embodiment, hand.name()),
        other => panic!("{other:?}"),
    }
    let h1 = load("h1");
    let mut bad = clip.clone();
    bad.poses[7] = f64::NAN;
    let err = retarget_clip(&h1, &skeleton, &bad, &options).unwrap_err();
    assert!(
        matches!(err, BodyRetargetError::InvalidClip { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("not finite"), "{err}");
    let mut options = BodyRetargetOptions::default();
    options.face = FaceAnchor::Point(FacePoint {
        link: 100_000,
        offset: Vector3::zeros(),
        landmark: FaceLandmark::Chin,
    });
    assert!(matches!(
        BodyRetargeter::new(&h1, &skeleton, &options),
        Err(BodyRetargetError::InvalidOption { option: "face", .. })
    ));
}

#[test]
fn follow_mode_moves_the_root_with_the_pelvis() {
    let spec = load("h1");
    let skeleton = HumanSkeleton::default_adult();
    let frames = 20;
    let mut poses = vec![0.0; frames * POSE_VALUES];
    let mut trans = vec![0.0; frames * 3];
    for k in 0..frames {
        poses[k * POSE_VALUES + 1] = 0.02 * k as f64; // turning left about SMPL-X y (up)
        trans[3 * k + 2] = 0.01 * k as f64; // walking forward (SMPL-X +z)
    }
    let clip = SmplxClip {
        fps: 50.0,
        poses,
        trans,
        betas: vec![],
        flat_hand_mean: true,
        text: None,
    };
    let mut options = BodyRetargetOptions::default();
    options.root = RootMode::Follow;
    let r = retarget_clip(&spec, &skeleton, &clip, &options).unwrap();
    let last = frames - 1;
    // Forward is robot +x, scaled by the leg-length ratio; the height starts at the spawn height.
    assert!((r.root_position[2] - spec.spawn_height()).abs() < 1e-12);
    let x = r.root_position[3 * last];
    assert!(x > 0.1 && x < 0.3, "{x}");
    let o = &r.root_orientation_xyzw[4 * last..4 * last + 4];
    let yaw = 2.0 * o[2].atan2(o[3]);
    assert!((yaw - 0.02 * last as f64).abs() < 1e-9, "{yaw}");
    let wz = r.root_angular_velocity[3 * 5 + 2];
    assert!((wz - 0.02 * 50.0).abs() < 1e-9, "{wz}");
    // Fixed mode ignores all of it.
    let f = retarget_clip(&spec, &skeleton, &clip, &BodyRetargetOptions::default()).unwrap();
    assert_eq!(
        &f.root_position[3 * last..3 * last + 3],
        &[0.0, 0.0, spec.spawn_height()]
    );
    assert!(f.root_linear_velocity.iter().all(|v| *v == 0.0));
}

#[test]
fn matched_skeleton_puts_joints_at_the_robot_joint_centres() {
    let spec = load("w1");
    let skeleton = matched_skeleton(&spec).unwrap();
    let retargeter =
        BodyRetargeter::new(&spec, &skeleton, &BodyRetargetOptions::default()).unwrap();
    for (j, c) in retargeter.joint_centres_tpose() {
        let h = SMPLX_TO_ROBOT * skeleton.rest_positions()[j];
        assert!((h - c).norm() < 1e-12, "joint {j}");
    }
    assert!((retargeter.arm_length_ratio(Side::Left).unwrap() - 1.0).abs() < 1e-12);
}
