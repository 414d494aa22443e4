//! The H1 description (`h1.urdf`, written by `scripts/embodiments/gen_h1.py`) against the reference
//! figures of its upstream sources (tags as in `embodiments/h1/README.md`): the joint table
//! (UR-v1 = SB `h1.urdf`, SB `h1_linker_extrawrist.urdf`), the v1 inertials, the 55-DoF order (SB's
//! Isaac Gym order), left/right mirror symmetry and the geometry derived from them. The figures are
//! copied here; nothing is read from outside the crate.

// The figures are copied digit for digit: -3.14 and 1.57080 are published limits and angles, not
// approximations of π to be replaced by the constants.
#![allow(clippy::approx_constant, clippy::excessive_precision)]

use nalgebra::{Matrix3, Vector3};
use signbot_core::kinematics;
use signbot_core::model::{BaseJoint, Geometry, JointKind, RobotModel};
use signbot_core::spatial::Se3;

const URDF: &str = include_str!("../h1.urdf");

fn model() -> RobotModel {
    RobotModel::from_urdf_str(URDF, BaseJoint::Floating).expect("h1.urdf is a valid model")
}

/// One row of a joint table: `limits` = (lower, upper, effort, velocity), `None` for fixed joints.
struct Row {
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limits: Option<(f64, f64, f64, f64)>,
}

const fn rev(
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limits: (f64, f64, f64, f64),
) -> Row {
    Row {
        name,
        parent,
        child,
        xyz,
        rpy,
        axis,
        limits: Some(limits),
    }
}

const fn fixed(
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
) -> Row {
    Row {
        name,
        parent,
        child,
        xyz,
        rpy,
        axis: [0.0; 3],
        limits: None,
    }
}

const X: [f64; 3] = [1.0, 0.0, 0.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const Z: [f64; 3] = [0.0, 0.0, 1.0];
const R0: [f64; 3] = [0.0; 3];
const FOREARM_ROLL: f64 = 3.0543261909900767;

/// UR-v1 `h1.urdf` (19 body joints and the fixed sensor frames, UR-v1 = SB, hip pitch
/// [-3.14, 2.53]) and SB `h1_linker_extrawrist.urdf` (the SignBot arm extension, both sides, and
/// the Linker palm mounts).
#[rustfmt::skip]
const JOINTS: &[Row] = &[
    rev("left_hip_yaw_joint", "pelvis", "left_hip_yaw_link", [0.0, 0.0875, -0.1742], R0, Z, (-0.43, 0.43, 200.0, 23.0)),
    rev("left_hip_roll_joint", "left_hip_yaw_link", "left_hip_roll_link", [0.039468, 0.0, 0.0], R0, X, (-0.43, 0.43, 200.0, 23.0)),
    rev("left_hip_pitch_joint", "left_hip_roll_link", "left_hip_pitch_link", [0.0, 0.11536, 0.0], R0, Y, (-3.14, 2.53, 200.0, 23.0)),
    rev("left_knee_joint", "left_hip_pitch_link", "left_knee_link", [0.0, 0.0, -0.4], R0, Y, (-0.26, 2.05, 300.0, 14.0)),
    rev("left_ankle_joint", "left_knee_link", "left_ankle_link", [0.0, 0.0, -0.4], R0, Y, (-0.87, 0.52, 40.0, 9.0)),
    rev("right_hip_yaw_joint", "pelvis", "right_hip_yaw_link", [0.0, -0.0875, -0.1742], R0, Z, (-0.43, 0.43, 200.0, 23.0)),
    rev("right_hip_roll_joint", "right_hip_yaw_link", "right_hip_roll_link", [0.039468, 0.0, 0.0], R0, X, (-0.43, 0.43, 200.0, 23.0)),
    rev("right_hip_pitch_joint", "right_hip_roll_link", "right_hip_pitch_link", [0.0, -0.11536, 0.0], R0, Y, (-3.14, 2.53, 200.0, 23.0)),
    rev("right_knee_joint", "right_hip_pitch_link", "right_knee_link", [0.0, 0.0, -0.4], R0, Y, (-0.26, 2.05, 300.0, 14.0)),
    rev("right_ankle_joint", "right_knee_link", "right_ankle_link", [0.0, 0.0, -0.4], R0, Y, (-0.87, 0.52, 40.0, 9.0)),
    rev("torso_joint", "pelvis", "torso_link", [0.0, 0.0, 0.0], R0, Z, (-2.35, 2.35, 200.0, 23.0)),
    rev("left_shoulder_pitch_joint", "torso_link", "left_shoulder_pitch_link", [0.0055, 0.15535, 0.42999], [0.43633, 0.0, 0.0], Y, (-2.87, 2.87, 40.0, 9.0)),
    rev("left_shoulder_roll_joint", "left_shoulder_pitch_link", "left_shoulder_roll_link", [-0.0055, 0.0565, -0.0165], [-0.43633, 0.0, 0.0], X, (-0.34, 3.11, 40.0, 9.0)),
    rev("left_shoulder_yaw_joint", "left_shoulder_roll_link", "left_shoulder_yaw_link", [0.0, 0.0, -0.1343], R0, Z, (-1.3, 4.45, 18.0, 20.0)),
    rev("left_elbow_joint", "left_shoulder_yaw_link", "left_elbow_link", [0.0185, 0.0, -0.198], R0, Y, (-1.25, 2.61, 18.0, 20.0)),
    rev("right_shoulder_pitch_joint", "torso_link", "right_shoulder_pitch_link", [0.0055, -0.15535, 0.42999], [-0.43633, 0.0, 0.0], Y, (-2.87, 2.87, 40.0, 9.0)),
    rev("right_shoulder_roll_joint", "right_shoulder_pitch_link", "right_shoulder_roll_link", [-0.0055, -0.0565, -0.0165], [0.43633, 0.0, 0.0], X, (-3.11, 0.34, 40.0, 9.0)),
    rev("right_shoulder_yaw_joint", "right_shoulder_roll_link", "right_shoulder_yaw_link", [0.0, 0.0, -0.1343], R0, Z, (-4.45, 1.3, 18.0, 20.0)),
    rev("right_elbow_joint", "right_shoulder_yaw_link", "right_elbow_link", [0.0185, 0.0, -0.198], R0, Y, (-1.25, 2.61, 18.0, 20.0)),
    fixed("imu_joint", "torso_link", "imu_link", [-0.04452, -0.01891, 0.27756], R0),
    fixed("logo_joint", "torso_link", "logo_link", [0.0, 0.0, 0.0], R0),
    fixed("d435_left_imager_joint", "torso_link", "d435_left_imager_link", [0.10848474394, 0.0175, 0.69317107367], [-2.45735, 0.0, -1.57080]),
    fixed("d435_rgb_module_joint", "torso_link", "d435_rgb_module_link", [0.10848474394, 0.0325, 0.69317107367], [-2.45735, 0.0, -1.57080]),
    fixed("mid360_joint", "torso_link", "mid360_link", [0.04729990180, 0.0, 0.67492878653], [0.0, 0.243124, 0.0]),
    // SignBot's arm extension (SB `h1_linker_extrawrist.urdf`)
    rev("left_hand_joint", "left_elbow_link", "left_hand_link", [0.2605, 0.0, -0.0185], R0, X, (-FOREARM_ROLL, FOREARM_ROLL, 6.0, 12.0)),
    fixed("L_wrist_base_link_joint", "left_hand_link", "left_wrist_base_link", [0.01, 0.0, 0.0], [0.0, 1.57, 0.0]),
    rev("left_wrist_joint0", "left_wrist_base_link", "left_wrist_link0", [0.0, 0.0, 0.10255], R0, X, (-2.618, 2.618, 100.0, 1.0)),
    rev("left_wrist_joint1", "left_wrist_link0", "left_wrist_link1", [0.0, 0.0, 0.0], [0.0, -6.4444e-05, 0.0], Y, (-2.618, 2.618, 100.0, 1.0)),
    fixed("L_base_link_joint", "left_wrist_link1", "L_base_link", [0.0, 0.0, 0.025], [0.0, 0.0, -1.57]),
    rev("right_hand_joint", "right_elbow_link", "right_hand_link", [0.2605, 0.0, -0.0185], R0, X, (-FOREARM_ROLL, FOREARM_ROLL, 6.0, 12.0)),
    fixed("R_wrist_base_link_joint", "right_hand_link", "right_wrist_base_link", [0.01, 0.0, 0.0], [0.0, 1.57, 0.0]),
    rev("right_wrist_joint0", "right_wrist_base_link", "right_wrist_link0", [0.0, 0.0, 0.10255], R0, X, (-2.618, 2.618, 100.0, 1.0)),
    rev("right_wrist_joint1", "right_wrist_link0", "right_wrist_link1", [0.0, 0.0, 0.0], [0.0, -6.4444e-05, 0.0], Y, (-2.618, 2.618, 100.0, 1.0)),
    fixed("R_base_link_joint", "right_wrist_link1", "R_base_link", [0.0, 0.0, 0.025], [0.0, 0.0, 1.57]),
];

/// SignBot's Isaac Gym DoF order of the 55-DoF model (SB `legged_robot_hand.py`'s DoF names).
#[rustfmt::skip]
const DOF_ORDER: [&str; 55] = [
    "left_hip_yaw_joint", "left_hip_roll_joint", "left_hip_pitch_joint", "left_knee_joint", "left_ankle_joint",
    "right_hip_yaw_joint", "right_hip_roll_joint", "right_hip_pitch_joint", "right_knee_joint", "right_ankle_joint",
    "torso_joint",
    "left_shoulder_pitch_joint", "left_shoulder_roll_joint", "left_shoulder_yaw_joint", "left_elbow_joint",
    "left_hand_joint", "left_wrist_joint0", "left_wrist_joint1",
    "L_index_joint1", "L_index_joint2", "L_index_joint3", "L_little_joint1", "L_little_joint2", "L_little_joint3",
    "L_middle_joint1", "L_middle_joint2", "L_middle_joint3", "L_ring_joint1", "L_ring_joint2", "L_ring_joint3",
    "L_thumb_joint1", "L_thumb_joint3", "L_thumb_joint4",
    "right_shoulder_pitch_joint", "right_shoulder_roll_joint", "right_shoulder_yaw_joint", "right_elbow_joint",
    "right_hand_joint", "right_wrist_joint0", "right_wrist_joint1",
    "index_joint1", "index_joint2", "index_joint3", "little_joint1", "little_joint2", "little_joint3",
    "middle_joint1", "middle_joint2", "middle_joint3", "ring_joint1", "ring_joint2", "ring_joint3",
    "thumb_joint1", "thumb_joint3", "thumb_joint4",
];

/// link, mass, CoM, [ixx, iyy, izz, ixy, ixz, iyz]: UR-v1 `h1.urdf` and SB
/// `h1_linker_extrawrist.urdf`.
type InertialRow = (&'static str, f64, [f64; 3], [f64; 6]);

/// UR-v1 `h1.urdf` (51.601 kg), except the elbows: SignBot keeps the 0.723 kg v1 link but with the
/// UR `h1_with_hand.urdf` tensor (ixx 0.00049639, as SB's `h1_linker_extrawrist.urdf`).
#[rustfmt::skip]
const BODY_INERTIALS: &[InertialRow] = &[
    ("pelvis", 5.39, [-0.0002, 4E-05, -0.04522], [0.044582, 0.0082464, 0.049021, 8.7034E-05, -1.9893E-05, 4.021E-06]),
    ("left_hip_yaw_link", 2.244, [-0.04923, 0.0001, 0.0072], [0.0025731, 0.0030444, 0.0022883, 9.159E-06, -0.00051948, 1.949E-06]),
    ("left_hip_roll_link", 2.232, [-0.0058, -0.00319, -9E-05], [0.0020603, 0.0022482, 0.0024323, 3.2115E-05, 2.878E-06, -7.813E-06]),
    ("left_hip_pitch_link", 4.152, [0.00746, -0.02346, -0.08193], [0.082618, 0.081579, 0.0060081, -0.00066654, 0.0040725, 0.0072024]),
    ("left_knee_link", 1.721, [-0.00136, -0.00512, -0.1384], [0.012205, 0.012509, 0.0020629, -6.8431E-05, 0.0010862, 0.00022549]),
    ("left_ankle_link", 0.474, [0.042575, -0.000001, -0.044672], [0.000159668, 0.002900286, 0.002805438, -0.000000005, 0.000141063, 0.000000014]),
    ("right_hip_yaw_link", 2.244, [-0.04923, -0.0001, 0.0072], [0.0025731, 0.0030444, 0.0022883, -9.159E-06, -0.00051948, -1.949E-06]),
    ("right_hip_roll_link", 2.232, [-0.0058, 0.00319, -9E-05], [0.0020603, 0.0022482, 0.0024323, -3.2115E-05, 2.878E-06, 7.813E-06]),
    ("right_hip_pitch_link", 4.152, [0.00746, 0.02346, -0.08193], [0.082618, 0.081579, 0.0060081, 0.00066654, 0.0040725, -0.0072024]),
    ("right_knee_link", 1.721, [-0.00136, 0.00512, -0.1384], [0.012205, 0.012509, 0.0020629, 6.8431E-05, 0.0010862, -0.00022549]),
    ("right_ankle_link", 0.474, [0.042575, 0.000001, -0.044672], [0.000159668, 0.002900286, 0.002805438, 0.000000005, 0.000141063, -0.000000014]),
    ("torso_link", 17.789, [0.000489, 0.002797, 0.20484], [0.4873, 0.40963, 0.12785, -0.00053763, 0.0020276, -0.00074582]),
    ("left_shoulder_pitch_link", 1.033, [0.005045, 0.053657, -0.015715], [0.0012985, 0.00087279, 0.00097338, -1.7333E-05, 8.683E-06, 3.9656E-05]),
    ("left_shoulder_roll_link", 0.793, [0.000679, 0.00115, -0.094076], [0.0015742, 0.0016973, 0.0010183, 2.298E-06, -7.2265E-05, -6.3691E-05]),
    ("left_shoulder_yaw_link", 0.839, [0.01365, 0.002767, -0.16266], [0.003664, 0.0040789, 0.00066383, -1.0671E-05, 0.00034733, 7.0213E-05]),
    ("left_elbow_link", 0.723, [0.164862, 0.000118, -0.015734], [0.00049639, 0.006456355, 0.006450997, -3.3971e-05, 0.000316026, 4.929e-06]),
    ("right_shoulder_pitch_link", 1.033, [0.005045, -0.053657, -0.015715], [0.0012985, 0.00087279, 0.00097338, 1.7333E-05, 8.683E-06, -3.9656E-05]),
    ("right_shoulder_roll_link", 0.793, [0.000679, -0.00115, -0.094076], [0.0015742, 0.0016973, 0.0010183, -2.298E-06, -7.2265E-05, 6.3691E-05]),
    ("right_shoulder_yaw_link", 0.839, [0.01365, -0.002767, -0.16266], [0.003664, 0.0040789, 0.00066383, 1.0671E-05, 0.00034733, -7.0213E-05]),
    ("right_elbow_link", 0.723, [0.164862, -0.000118, -0.015734], [0.00049639, 0.006456355, 0.006450997, 3.3971e-05, 0.000316026, -4.929e-06]),
];

/// SB `h1_linker_extrawrist.urdf` extension inertials (the wrist links are identical on both
/// sides, not mirrored).
#[rustfmt::skip]
const EXTENSION_INERTIALS: &[InertialRow] = &[
    ("left_hand_link", 0.014, [0.003993, -0.000094, 0.0], [3.449e-06, 1.917e-06, 1.932e-06, 6e-09, 0.0, 0.0]),
    ("right_hand_link", 0.014, [0.003993, 0.000094, 0.0], [3.449e-06, 1.917e-06, 1.932e-06, -6e-09, 0.0, 0.0]),
    ("left_wrist_base_link", 0.115579980262108, [9.99321351290994e-05, -0.00111139342414086, 0.0515259527999158], [5.09331475755109e-05, 4.6501536837116e-05, 6.58719176086666e-05, -8.47130445706597e-08, -1.50585718657446e-09, -9.51890257120986e-08]),
    ("right_wrist_base_link", 0.115579980262108, [9.99321351290994e-05, -0.00111139342414086, 0.0515259527999158], [5.09331475755109e-05, 4.6501536837116e-05, 6.58719176086666e-05, -8.47130445706597e-08, -1.50585718657446e-09, -9.51890257120986e-08]),
    ("left_wrist_link0", 0.0292571976388873, [-4.56166034085159e-07, 8.58345575727587e-05, 0.00135452261032268], [8.81809811457785e-06, 1.1572021985327e-05, 7.7218236215741e-06, -3.55194063566249e-12, -9.46049137638301e-11, -7.35939748752299e-08]),
    ("right_wrist_link0", 0.0292571976388873, [-4.56166034085159e-07, 8.58345575727587e-05, 0.00135452261032268], [8.81809811457785e-06, 1.1572021985327e-05, 7.7218236215741e-06, -3.55194063566249e-12, -9.46049137638301e-11, -7.35939748752299e-08]),
    ("left_wrist_link1", 0.0178127952685289, [4.56723402372794e-06, -0.000201929366767106, 3.02483055547587e-07], [1.50686228212958e-06, 2.56208212493769e-06, 1.50434058101248e-06, 6.53996956609682e-12, 4.40418646313806e-11, 1.5268990594571e-12]),
    ("right_wrist_link1", 0.0178127952685289, [4.56723402372794e-06, -0.000201929366767106, 3.02483055547587e-07], [1.50686228212958e-06, 2.56208212493769e-06, 1.50434058101248e-06, 6.53996956609682e-12, 4.40418646313806e-11, 1.5268990594571e-12]),
    ("L_base_link", 0.116519983042262, [-0.0102819628820777, 0.00352641851193297, 0.0845625151460371], [0.00019944210307509, 0.000117228286374775, 0.000108619139525183, -7.05605431038632e-07, 9.49122643259644e-06, 1.03483331654002e-06]),
    ("R_base_link", 0.123326285498226, [-0.0113061025809223, -0.0038055663763316, 0.0873913681156815], [0.000200721355311298, 0.000118741818559205, 0.000108127471443593, 4.12865830580894e-07, 9.96838692736699e-06, -1.60977236510246e-06]),
];

fn joint<'m>(m: &'m RobotModel, name: &str) -> &'m signbot_core::model::Joint {
    let id = m
        .joint_id(name)
        .unwrap_or_else(|| panic!("no joint {name}"));
    &m.joints()[id]
}

fn link_name(m: &RobotModel, id: usize) -> &str {
    &m.links()[id].name
}

fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (tolerance {tol})"
    );
}

fn assert_vec_close(what: &str, got: &Vector3<f64>, want: [f64; 3], tol: f64) {
    for k in 0..3 {
        assert_close(&format!("{what}[{k}]"), got[k], want[k], tol);
    }
}

#[test]
fn joint_table_matches_h1_md() {
    let m = model();
    for row in JOINTS {
        let j = joint(&m, row.name);
        assert_eq!(
            link_name(&m, j.parent_link),
            row.parent,
            "{} parent",
            row.name
        );
        assert_eq!(link_name(&m, j.child_link), row.child, "{} child", row.name);
        let want = Se3::from_xyz_rpy(row.xyz, row.rpy);
        assert_vec_close(
            &format!("{} xyz", row.name),
            &j.origin.translation,
            row.xyz,
            1e-15,
        );
        assert!(
            (j.origin.rotation - want.rotation).amax() < 1e-15,
            "{} rpy",
            row.name
        );
        match row.limits {
            Some((lower, upper, effort, velocity)) => {
                assert_eq!(j.kind, JointKind::Revolute, "{}", row.name);
                assert_eq!(j.axis, Vector3::from(row.axis), "{} axis", row.name);
                assert_eq!(j.limits.lower, lower, "{} lower", row.name);
                assert_eq!(j.limits.upper, upper, "{} upper", row.name);
                assert_eq!(j.limits.effort, effort, "{} effort", row.name);
                assert_eq!(j.limits.velocity, velocity, "{} velocity", row.name);
                assert!(j.mimic.is_none(), "{} is not a mimic joint", row.name);
            }
            None => assert_eq!(j.kind, JointKind::Fixed, "{}", row.name),
        }
    }
}

#[test]
fn dof_order_is_signbots_isaac_gym_order() {
    let m = model();
    assert!(m.is_floating());
    assert_eq!(m.dof(), 55);
    assert_eq!(m.nq(), 62);
    assert_eq!(m.nv(), 61);
    let names: Vec<&str> = m.dof_names().collect();
    assert_eq!(names, DOF_ORDER);
    assert!(!m.has_mimic());
}

#[test]
fn finger_joints_have_the_linker_l20_8_limits() {
    let m = model();
    for (prefix, thumb_sign) in [("L_", -1.0), ("", 1.0)] {
        for finger in ["index", "middle", "ring", "little"] {
            for k in 1..=3 {
                let j = joint(&m, &format!("{prefix}{finger}_joint{k}"));
                assert_eq!(j.axis, Vector3::y());
                assert_eq!((j.limits.lower, j.limits.upper), (0.0, 1.57));
                assert_eq!((j.limits.effort, j.limits.velocity), (100.0, 1.0));
            }
            assert_eq!(
                joint(&m, &format!("{prefix}{finger}_joint0")).kind,
                JointKind::Fixed
            );
        }
        // Right: thumb_joint1 [-1.57, 0], thumb_joint3/4 [0, 1.57]; left mirrored.
        let range = |lo: f64, hi: f64| {
            if thumb_sign > 0.0 {
                (lo, hi)
            } else {
                (-hi, -lo)
            }
        };
        let t1 = joint(&m, &format!("{prefix}thumb_joint1"));
        assert_eq!(t1.axis, Vector3::z());
        assert_eq!((t1.limits.lower, t1.limits.upper), range(-1.57, 0.0));
        for k in [3, 4] {
            let t = joint(&m, &format!("{prefix}thumb_joint{k}"));
            assert_eq!(t.axis, Vector3::x());
            assert_eq!((t.limits.lower, t.limits.upper), range(0.0, 1.57));
        }
        for k in [0, 2] {
            let name = format!("{prefix}thumb_joint{k}");
            assert_eq!(joint(&m, &name).kind, JointKind::Fixed, "{name}");
        }
    }
}

fn check_inertial(m: &RobotModel, (name, mass, com, i): &InertialRow) {
    let id = m.link_id(name).unwrap_or_else(|| panic!("no link {name}"));
    let inertial = &m.links()[id].inertial;
    assert_eq!(inertial.mass, *mass, "{name} mass");
    assert_eq!(
        inertial.origin.translation,
        Vector3::from(*com),
        "{name} CoM"
    );
    assert_eq!(
        inertial.origin.rotation,
        Matrix3::identity(),
        "{name} inertial rpy"
    );
    let [ixx, iyy, izz, ixy, ixz, iyz] = *i;
    let want = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    assert_eq!(inertial.inertia, want, "{name} inertia");
}

#[test]
fn inertials_match_h1_md() {
    let m = model();
    for row in BODY_INERTIALS.iter().chain(EXTENSION_INERTIALS) {
        check_inertial(&m, row);
    }
}

/// Right twin of a left element: `left_x` → `right_x`; `L_wrist_base_link_joint` and
/// `L_base_link*` → `R_…`; other `L_x` (Linker fingers) → `x`.
fn twin(name: &str) -> Option<String> {
    if let Some(rest) = name.strip_prefix("left_") {
        return Some(format!("right_{rest}"));
    }
    let rest = name.strip_prefix("L_")?;
    if rest.starts_with("wrist_base_link") || rest.starts_with("base_link") {
        Some(format!("R_{rest}"))
    } else if rest == "thumb_joint5" {
        // LinkerBot names the thumb-tip joint `thumb_joint5` on the left, `thumb_joint` on the right.
        Some("thumb_joint".to_owned())
    } else {
        Some(rest.to_owned())
    }
}

/// Whether a left element belongs to the Linker hand (below the palm `L_base_link`).
fn in_left_hand(name: &str) -> bool {
    name.starts_with("L_") && twin(name).is_some_and(|t| !t.starts_with("R_"))
}

/// The sagittal mirror y → −y.
fn mirror() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0))
}

/// +1 when the mirror keeps a joint's sense of rotation (same URDF axis), −1 when it reverses it.
fn mirror_sign(axis: &Vector3<f64>) -> f64 {
    let mirrored = -(mirror() * axis);
    if (mirrored - axis).amax() < 1e-12 {
        1.0
    } else {
        assert!((mirrored + axis).amax() < 1e-12, "axis {axis:?}");
        -1.0
    }
}

/// How far LinkerBot's left hand (its own model, LS `linker_hand_l20_8_left.urdf`) is from the
/// mirror image of the right one [m]: every link within 4 mm at the zero pose (the thumb
/// metacarpal), the four fingers within 3 mm at any configuration. The left `thumb_joint1` axis is
/// the palm z axis while the right one is tilted by 0.15521 rad, so the thumbs diverge (up to
/// ~2.4 cm at the tip) once the thumb yaws; the thumb is therefore compared at the zero pose only.
const HAND_MIRROR_AT_ZERO: f64 = 4.5e-3;
const FINGER_MIRROR: f64 = 3.5e-3;

#[test]
fn left_and_right_are_mirror_images() {
    let m = model();
    let mut pairs = 0;
    for j in m.joints() {
        let Some(tn) = twin(&j.name) else { continue };
        let t = joint(&m, &tn);
        pairs += 1;
        assert_eq!(j.kind, t.kind, "{}", j.name);
        // Origins: exact mirror for the body and the arm extension (the hand's joint origins are
        // LinkerBot's own left model; its link positions are compared in the FK test below).
        if !in_left_hand(&j.name) {
            let mirrored = mirror() * j.origin.translation;
            assert_eq!(mirrored, t.origin.translation, "{} origin vs {tn}", j.name);
            let r = mirror() * j.origin.rotation * mirror();
            assert!((r - t.origin.rotation).amax() < 1e-15, "{} rpy", j.name);
        }
        if j.kind == JointKind::Fixed {
            continue;
        }
        assert_eq!(j.axis, t.axis, "{} axis", j.name);
        let (lo, hi) = (j.limits.lower, j.limits.upper);
        let want = if mirror_sign(&j.axis) > 0.0 {
            (lo, hi)
        } else {
            (-hi, -lo)
        };
        assert_eq!((t.limits.lower, t.limits.upper), want, "{} range", j.name);
        assert_eq!(j.limits.effort, t.limits.effort, "{} effort", j.name);
        assert_eq!(j.limits.velocity, t.limits.velocity, "{} velocity", j.name);
    }
    // 9 body + 5 extension (3 moving, 2 fixed) + 26 hand joints + 7 keypoint frames.
    assert_eq!(pairs, 9 + 5 + 26 + 7, "left/right joint pairs");

    for l in m.links() {
        let Some(tn) = twin(&l.name) else { continue };
        let t = &m.links()[m.link_id(&tn).unwrap_or_else(|| panic!("no link {tn}"))];
        let (a, b) = (&l.inertial, &t.inertial);
        if l.name == "L_base_link" {
            // The two Linker palms differ (0.1165 vs 0.1233 kg, LS = SB inertials).
            continue;
        }
        if in_left_hand(&l.name) {
            // LinkerBot's left and right finger links agree to 0.02 %.
            assert_close(&format!("{} mass", l.name), a.mass, b.mass, 2e-4 * b.mass);
            continue;
        }
        assert_eq!(a.mass, b.mass, "{} mass", l.name);
        if l.name.starts_with("left_wrist_") {
            // SignBot uses the same wrist inertials on both sides (SB `h1_linker_extrawrist.urdf`).
            assert_eq!(a.origin.translation, b.origin.translation, "{}", l.name);
        } else {
            let c = mirror() * a.origin.translation;
            assert_eq!(c, b.origin.translation, "{} CoM", l.name);
            let i = mirror() * a.inertia * mirror();
            assert_eq!(i, b.inertia, "{} inertia", l.name);
        }
    }
}

/// A deterministic pseudo-random number in [0, 1).
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn forward_kinematics_at_mirrored_configurations_is_mirrored() {
    let m = model();
    let mut data = m.data();
    let dofs: Vec<String> = m.dof_names().map(str::to_owned).collect();
    let mut seed = 7u64;
    for trial in 0..40 {
        // Left joints at random angles within their limits, right = mirror, torso yaw 0.
        let mut q = m.neutral_configuration();
        if trial > 0 {
            for (i, name) in dofs.iter().enumerate() {
                let Some(tn) = twin(name) else { continue };
                let j = joint(&m, name);
                let v = j.limits.lower + lcg(&mut seed) * (j.limits.upper - j.limits.lower);
                q[7 + i] = v;
                q[7 + m.dof_id(&tn).expect("twin is a DoF")] = mirror_sign(&j.axis) * v;
            }
        }
        kinematics::forward_kinematics(&m, &mut data, q.as_slice()).expect("fk");
        for l in m.links() {
            let Some(tn) = twin(&l.name) else { continue };
            let a = kinematics::link_pose(&m, &data, m.link_id(&l.name).unwrap());
            let b = kinematics::link_pose(&m, &data, m.link_id(&tn).unwrap());
            let d = (mirror() * a.translation - b.translation).amax();
            if !in_left_hand(&l.name) {
                assert!(d < 1e-12, "{} vs {tn}: {d}", l.name);
                let r = mirror() * a.rotation * mirror();
                assert!((r - b.rotation).amax() < 1e-12, "{} rotation", l.name);
            } else if trial == 0 {
                assert!(d <= HAND_MIRROR_AT_ZERO, "{} vs {tn} at zero: {d}", l.name);
            } else if !l.name.starts_with("L_thumb") {
                assert!(d <= FINGER_MIRROR, "{} vs {tn}: {d}", l.name);
            }
        }
    }
}

#[test]
fn total_mass_is_signbots() {
    let m = model();
    // 51.601 (v1 body) + 2 × 0.17665 (hand_link + wrist) + the two palms + 2 × 0.0822.
    assert_close("total mass", m.total_mass(), 52.359, 0.01);
    let body: f64 = BODY_INERTIALS
        .iter()
        .map(|(name, ..)| m.links()[m.link_id(name).unwrap()].inertial.mass)
        .sum();
    assert_close("v1 body mass", body, 51.601, 1e-9);
    let extension: f64 = EXTENSION_INERTIALS
        .iter()
        .map(|(name, ..)| m.links()[m.link_id(name).unwrap()].inertial.mass)
        .sum();
    let fingers = m.total_mass() - body - extension;
    assert_close("finger links of both hands", fingers, 2.0 * 0.0822, 1e-4);
}

/// World pose of a link at configuration `q`.
fn pose(m: &RobotModel, q: &[f64], link: &str) -> Se3 {
    let mut data = m.data();
    kinematics::forward_kinematics(m, &mut data, q).expect("fk");
    kinematics::link_pose(
        m,
        &data,
        m.link_id(link).unwrap_or_else(|| panic!("{link}")),
    )
}

fn default_pose(m: &RobotModel) -> Vec<f64> {
    let mut q = m.neutral_configuration();
    for (name, v) in [
        ("left_hip_pitch_joint", -0.4),
        ("left_knee_joint", 0.8),
        ("left_ankle_joint", -0.4),
        ("right_hip_pitch_joint", -0.4),
        ("right_knee_joint", 0.8),
        ("right_ankle_joint", -0.4),
    ] {
        q[7 + m.dof_id(name).unwrap()] = v;
    }
    q.as_slice().to_vec()
}

/// World corners of a link's box collision shapes.
fn box_corners(m: &RobotModel, q: &[f64], link: &str) -> Vec<Vector3<f64>> {
    let world = pose(m, q, link);
    let l = &m.links()[m.link_id(link).unwrap()];
    let mut corners = Vec::new();
    for shape in &l.collisions {
        let Geometry::Box { size } = shape.geometry else {
            continue;
        };
        for k in 0..8 {
            let s = |bit: usize| if k & (1 << bit) != 0 { 0.5 } else { -0.5 };
            let local = Vector3::new(s(0) * size.x, s(1) * size.y, s(2) * size.z);
            corners.push(world.transform_point(&shape.origin.transform_point(&local)));
        }
    }
    corners
}

#[test]
fn pelvis_height_at_the_default_pose_is_0_9730() {
    let m = model();
    let q = default_pose(&m);
    let mut lowest = Vec::new();
    for foot in ["left_ankle_link", "right_ankle_link"] {
        let corners = box_corners(&m, &q, foot);
        assert_eq!(corners.len(), 8, "{foot} has one box");
        let min = corners.iter().map(|c| c.z).fold(f64::INFINITY, f64::min);
        // Feet flat: the four sole corners at one height.
        let sole: Vec<_> = corners.iter().filter(|c| c.z < min + 1e-3).collect();
        assert_eq!(sole.len(), 4, "{foot} is flat");
        lowest.push(min);
    }
    assert_close("left vs right sole", lowest[0], lowest[1], 1e-12);
    // The pelvis is at the origin, so the pelvis height above flat feet is -min z
    // (0.9730 m with box soles 0.062 m below the ankle joint).
    assert_close("pelvis height", -lowest[0], 0.9730, 5e-5);
    // Ankle directly below the hip-pitch axis (0.4 m thigh and shank, ±0.4 rad from the vertical).
    let hip = pose(&m, &q, "left_hip_pitch_link").translation;
    let ankle = pose(&m, &q, "left_ankle_link").translation;
    assert_close("ankle below hip pitch (x)", ankle.x, hip.x, 1e-12);
    // Straight legs: 1.0362 (box).
    let straight = m.neutral_configuration();
    let corners = box_corners(&m, straight.as_slice(), "left_ankle_link");
    let min = corners.iter().map(|c| c.z).fold(f64::INFINITY, f64::min);
    assert_close("pelvis height, straight legs", -min, 1.0362, 5e-5);
}

#[test]
fn derived_arm_geometry_matches_h1_md() {
    let m = model();
    let q = m.neutral_configuration();
    let q = q.as_slice();
    // (link, position in the torso = pelvis frame at zero pose, tolerance = half a unit of the
    // last published digit), computed from the joint table above.
    let table: &[(&str, [f64; 3], f64)] = &[
        ("left_hip_yaw_link", [0.0, 0.0875, -0.1742], 5e-7),
        ("left_hip_pitch_link", [0.039468, 0.20286, -0.1742], 5e-7),
        ("left_shoulder_pitch_link", [0.0055, 0.15535, 0.42999], 5e-7),
        ("left_shoulder_roll_link", [0.0, 0.21353, 0.438914], 5e-6),
        ("right_shoulder_roll_link", [0.0, -0.21353, 0.438914], 5e-6),
        ("left_shoulder_yaw_link", [0.0, 0.21353, 0.304614], 5e-6),
        ("left_elbow_link", [0.0185, 0.21353, 0.106614], 5e-6),
        ("right_elbow_link", [0.0185, -0.21353, 0.106614], 5e-6),
        ("left_hand_link", [0.279, 0.21353, 0.088114], 5e-6),
        ("right_hand_link", [0.279, -0.21353, 0.088114], 5e-6),
        ("left_wrist_link0", [0.39155, 0.21353, 0.0882], 5e-5),
        ("right_wrist_link1", [0.39155, -0.21353, 0.0882], 5e-5),
        ("L_base_link", [0.41655, 0.21353, 0.08822], 5e-6),
        ("R_base_link", [0.41655, -0.21353, 0.08822], 5e-6),
        ("middle_Link4", [0.6758, -0.24175, 0.09411], 5e-6),
        ("left_hand_keypoint_link", [0.3185, 0.21353, 0.106614], 5e-6),
        (
            "right_hand_keypoint_link",
            [0.3185, -0.21353, 0.106614],
            5e-6,
        ),
        ("imu_link", [-0.04452, -0.01891, 0.27756], 5e-7),
    ];
    for (link, want, tol) in table {
        assert_vec_close(link, &pose(&m, q, link).translation, *want, *tol);
    }
    let shoulders = pose(&m, q, "left_shoulder_roll_link").translation
        - pose(&m, q, "right_shoulder_roll_link").translation;
    assert_close("shoulder width", shoulders.norm(), 0.42706, 5e-6);
    let upper_arm = pose(&m, q, "left_elbow_link").translation
        - pose(&m, q, "left_shoulder_roll_link").translation;
    // 0.3328146 exactly, checked to five digits (0.33282).
    assert_close("upper arm", upper_arm.norm(), 0.33282, 1e-5);
    let forearm =
        pose(&m, q, "left_hand_link").translation - pose(&m, q, "left_elbow_link").translation;
    assert_close("elbow to hand_joint", forearm.norm(), 0.26116, 5e-6);
    // The shoulder-roll frame is parallel to the torso frame at the zero pose.
    let r = pose(&m, q, "left_shoulder_roll_link").rotation;
    assert!((r - Matrix3::identity()).amax() < 1e-12);
    // The foot keypoint (0.14, 0, -0.04) in the ankle frame.
    let ankle = pose(&m, q, "left_ankle_link");
    let foot = pose(&m, q, "left_foot_keypoint_link").translation;
    assert_vec_close(
        "foot keypoint",
        &(ankle.inverse().transform_point(&foot)),
        [0.14, 0.0, -0.04],
        1e-15,
    );
}

#[test]
fn fingertips_in_the_right_palm_frame_match_linker_hand_md() {
    // Zero pose, right palm frame (Pinocchio forward kinematics of LS
    // `linker_hand_l20_8_right.urdf`).
    let m = model();
    let q = m.neutral_configuration();
    let q = q.as_slice();
    let palm = pose(&m, q, "R_base_link");
    let tips: [(&str, [f64; 3]); 5] = [
        ("thumb_Link5", [0.02313, 0.14328, 0.11301]),
        ("index_Link4", [-0.02349, 0.02725, 0.25476]),
        ("middle_Link4", [-0.02823, 0.00565, 0.25925]),
        ("ring_Link4", [-0.02592, -0.01595, 0.25476]),
        ("little_Link4", [-0.02230, -0.03755, 0.24576]),
    ];
    for (link, want) in tips {
        let p = palm
            .inverse()
            .transform_point(&pose(&m, q, link).translation);
        assert_vec_close(link, &p, want, 5e-6);
    }
}

#[test]
fn keypoint_and_sensor_frames_exist() {
    let m = model();
    for side in ["left", "right"] {
        for kp in ["hip", "knee", "ankle", "foot", "shoulder", "elbow", "hand"] {
            let name = format!("{side}_{kp}_keypoint_link");
            let id = m.link_id(&name).unwrap_or_else(|| panic!("{name}"));
            assert_eq!(m.links()[id].inertial.mass, 0.0, "{name} is a frame");
        }
    }
    for frame in [
        "imu_link",
        "logo_link",
        "d435_left_imager_link",
        "d435_rgb_module_link",
        "mid360_link",
    ] {
        assert!(m.link_id(frame).is_some(), "{frame}");
    }
}

#[test]
fn manifest_t_pose_puts_the_arms_straight_out_sideways() {
    // h1.toml [retarget.body] tpose: shoulder roll ±90° about x, elbows +90° about y (ExBody's
    // `generate_h1_humanoid_tpose.py`).
    let m = model();
    let mut q = m.neutral_configuration();
    for (name, v) in [
        ("left_shoulder_roll_joint", 1.5708),
        ("right_shoulder_roll_joint", -1.5708),
        ("left_elbow_joint", 1.5708),
        ("right_elbow_joint", 1.5708),
    ] {
        let j = joint(&m, name);
        assert!(
            j.limits.lower <= v && v <= j.limits.upper,
            "{name} within limits"
        );
        q[7 + m.dof_id(name).unwrap()] = v;
    }
    for (side, sign) in [("left", 1.0), ("right", -1.0)] {
        let shoulder = pose(&m, q.as_slice(), &format!("{side}_shoulder_roll_link")).translation;
        let hand = pose(&m, q.as_slice(), &format!("{side}_hand_keypoint_link")).translation;
        let arm = (hand - shoulder).normalize();
        // Level and straight out along ±y (1.7° forward: the elbow's 0.0185 m offset).
        assert!(
            arm.y * sign > 0.999 && arm.z.abs() < 1e-4,
            "{side} arm {arm:?}"
        );
    }
}
