//! rapier against the SDK's model: the reference backend (the model's ABA, no contacts) and its
//! kinematics. Same conventions, same dynamics.

mod common;

use common::*;
use nalgebra::{UnitQuaternion, Vector3};
use signbot_backend_rapier::RapierBackend;
use signbot_core::kinematics::{forward_kinematics, link_pose};
use signbot_core::model::{BaseJoint, RobotModel};
use signbot_core::sim::{
    reference::ReferenceBackend, Command, PhysicsBackend, Pose, World, WorldSpec,
};

/// A configuration inside the joint limits, varied per DoF.
fn varied_q(model: &RobotModel) -> Vec<f64> {
    let mut q = model.neutral_configuration().as_slice().to_vec();
    let qo = model.q_offset();
    for (i, &j) in model.dof_joints().iter().enumerate() {
        let l = model.joints()[j].limits;
        let u = 0.5 + 0.3 * (i as f64 * 1.7).sin();
        q[qo + i] = if l.lower.is_finite() && l.upper.is_finite() {
            l.lower + (l.upper - l.lower) * u
        } else {
            u
        };
    }
    if model.is_floating() {
        let r = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7);
        q[..3].copy_from_slice(&[0.1, -0.2, 1.5]);
        q[3..7].copy_from_slice(r.coords.as_slice());
    }
    q
}

fn h1_urdf() -> String {
    repository_embodiment("h1", "h1.toml").urdf().to_owned()
}

fn poses(world: &dyn World) -> Vec<Pose> {
    let mut out = vec![
        Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
        };
        world.dims().links
    ];
    world.link_poses(&mut out).unwrap();
    out
}

#[test]
fn link_poses_and_state_round_trip_the_models_conventions() {
    let urdf = h1_urdf();
    for base in [BaseJoint::Fixed, BaseJoint::Floating] {
        let floating = base == BaseJoint::Floating;
        let model = RobotModel::from_urdf_str(&urdf, base).unwrap();
        let mut spec = WorldSpec::from_urdf(&urdf, floating).unwrap();
        spec.initial_q = varied_q(&model);
        for (i, v) in spec.initial_v.iter_mut().enumerate() {
            *v = 0.2 * (i as f64 * 0.9).cos();
        }
        let rapier = RapierBackend.create_world(&spec).unwrap();
        let reference = ReferenceBackend.create_world(&spec).unwrap();
        let (a, r) = (poses(&*rapier), poses(&*reference));
        for (l, (pa, pr)) in a.iter().zip(&r).enumerate() {
            let dp = (0..3).map(|k| (pa.position[k] - pr.position[k]).abs());
            let qa = UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(
                nalgebra::Vector4::from(pa.orientation_xyzw),
            ));
            let qr = UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(
                nalgebra::Vector4::from(pr.orientation_xyzw),
            ));
            assert!(
                dp.fold(0.0, f64::max) < 2e-6 && qa.angle_to(&qr) < 2e-6,
                "{base:?} link {}: {pa:?} vs {pr:?}",
                model.links()[l].name
            );
        }
        // q and v (base frame velocities, xyzw) read back as given.
        let s = rapier.state();
        for (i, (x, y)) in s.q.iter().zip(&spec.initial_q).enumerate() {
            assert!((x - y).abs() < 1e-6, "{base:?} q[{i}]: {x} vs {y}");
        }
        for (i, (x, y)) in s.v.iter().zip(&spec.initial_v).enumerate() {
            assert!((x - y).abs() < 1e-5, "{base:?} v[{i}]: {x} vs {y}");
        }
        let r = reference.state();
        for k in 0..3 {
            assert!((s.base_linear_velocity[k] - r.base_linear_velocity[k]).abs() < 1e-5);
            assert!((s.base_angular_velocity[k] - r.base_angular_velocity[k]).abs() < 1e-5);
            assert!((s.imu.angular_velocity[k] - r.imu.angular_velocity[k]).abs() < 1e-5);
            assert!((s.imu.projected_gravity[k] - r.imu.projected_gravity[k]).abs() < 1e-6);
        }
    }
}

#[test]
fn joint_space_dynamics_match_the_model() {
    // One short step from rest: Δv / dt is the model's forward dynamics M⁻¹ (τ − g), per DoF,
    // under gravity alone and under a small torque on a finger, the wrist, the elbow, a knee.
    let urdf = h1_urdf();
    let model = RobotModel::from_urdf_str(&urdf, BaseJoint::Fixed).unwrap();
    let dt = 1e-5;
    let mut spec = WorldSpec::from_urdf(&urdf, false).unwrap().with_dt(dt);
    spec.initial_q = varied_q(&model);
    let mut cases = vec![("gravity", vec![0.0; model.dof()], spec.gravity)];
    for joint in [
        "thumb_joint4",
        "right_wrist_joint1",
        "right_elbow_joint",
        "left_knee_joint",
    ] {
        let mut tau = vec![0.0; model.dof()];
        tau[model.dof_id(joint).unwrap()] = 1e-3;
        cases.push((joint, tau, [0.0; 3]));
    }
    for (what, tau, gravity) in cases {
        let mut s = spec.clone();
        s.gravity = gravity;
        let mut rapier = RapierBackend.create_world(&s).unwrap();
        let mut reference = ReferenceBackend.create_world(&s).unwrap();
        for w in [&mut rapier, &mut reference] {
            w.command(Command::Torque(&tau)).unwrap();
            w.step().unwrap();
        }
        let (a, r) = (&rapier.state().v, &reference.state().v);
        let scale = r.iter().fold(0.0f64, |m, x| m.max(x.abs())) / dt;
        for (i, name) in model.dof_names().enumerate() {
            let (x, y) = (a[i] / dt, r[i] / dt);
            assert!(
                (x - y).abs() < 1e-4 * scale + 1e-3 * y.abs(),
                "{what}: acceleration of {name}: rapier {x} vs model {y} (scale {scale})"
            );
        }
    }
}

#[test]
fn a_free_body_with_an_offset_centre_of_mass_tumbles_like_the_model() {
    // rapier integrates a free root about its centre of mass: the backend puts the root's
    // rapier frame there. A tumbling body in zero gravity keeps its centre of mass still.
    let urdf = r#"<robot name="lopsided"><link name="base">
      <inertial><origin xyz="0.3 -0.1 0.2" rpy="0.4 0.2 0"/><mass value="3"/>
        <inertia ixx="0.05" iyy="0.09" izz="0.12" ixy="0.01" ixz="0" iyz="0"/></inertial></link></robot>"#;
    let mut spec = WorldSpec::from_urdf(urdf, true).unwrap().with_dt(1e-3);
    spec.gravity = [0.0; 3];
    spec.initial_q[2] = 1.0;
    spec.initial_v = vec![0.2, 0.0, -0.1, 1.0, -2.0, 3.0];
    let mut rapier = RapierBackend.create_world(&spec).unwrap();
    let mut reference = ReferenceBackend.create_world(&spec).unwrap();
    let com = |w: &dyn World| {
        let s = w.state();
        let r = s.base_orientation();
        Vector3::from(s.base_position) + r * Vector3::new(0.3, -0.1, 0.2)
    };
    let c0 = com(&*rapier);
    let mut d: f64 = 0.0;
    for _ in 0..1000 {
        rapier.step().unwrap();
        reference.step().unwrap();
        let (a, r) = (rapier.state(), reference.state());
        for k in 0..7 {
            d = d.max((a.q[k] - r.q[k]).abs());
        }
    }
    // The centre of mass drifts with its initial velocity only.
    let v_com = {
        let s = rapier.state();
        let _ = s;
        let r = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.0);
        let w = Vector3::new(1.0, -2.0, 3.0);
        r * (Vector3::new(0.2, 0.0, -0.1) + w.cross(&Vector3::new(0.3, -0.1, 0.2)))
    };
    let drift = com(&*rapier) - (c0 + v_com * 1.0);
    assert!(
        drift.norm() < 1e-4,
        "centre of mass off its line by {}",
        drift.norm()
    );
    assert!(d < 5e-3, "pose vs reference after 1 s of tumbling: {d}");
}

#[test]
fn a_floating_humanoid_moves_like_the_model_in_free_space() {
    let urdf = h1_urdf();
    let model = RobotModel::from_urdf_str(&urdf, BaseJoint::Floating).unwrap();
    let mut spec = WorldSpec::from_urdf(&urdf, true).unwrap().with_dt(1e-3);
    spec.initial_q = varied_q(&model);
    // Slow joint motion (no limit is reached in 20 ms), a spinning, drifting base.
    for (i, v) in spec.initial_v.iter_mut().enumerate() {
        *v = if i < 6 { 0.5 } else { 0.05 } * (i as f64 * 0.9).cos();
    }
    let mut rapier = RapierBackend.create_world(&spec).unwrap();
    let mut reference = ReferenceBackend.create_world(&spec).unwrap();
    run(&mut *rapier, 20);
    run(&mut *reference, 20);
    let (a, r) = (rapier.state(), reference.state());
    for i in 0..a.q.len() {
        assert!(
            (a.q[i] - r.q[i]).abs() < 2e-4,
            "q[{i}]: {} vs {}",
            a.q[i],
            r.q[i]
        );
    }
    for i in 0..6 {
        assert!(
            (a.v[i] - r.v[i]).abs() < 2e-3,
            "v[{i}]: {} vs {}",
            a.v[i],
            r.v[i]
        );
    }
}

#[test]
fn free_pendulum_swings_like_the_reference() {
    let mut spec = WorldSpec::from_urdf(&pendulum_urdf(1.0), false)
        .unwrap()
        .with_dt(1e-3);
    spec.initial_q[0] = 0.5;
    let mut rapier = RapierBackend.create_world(&spec).unwrap();
    let mut reference = ReferenceBackend.create_world(&spec).unwrap();
    let mut d: f64 = 0.0;
    for _ in 0..2000 {
        rapier.step().unwrap();
        reference.step().unwrap();
        d = d.max((rapier.state().q[0] - reference.state().q[0]).abs());
    }
    assert!(d < 2e-3, "{d} rad apart over two periods");
}

#[test]
fn mimic_joints_follow_their_source() {
    // The Linker L20 hand couples 5 joints to others (rapier DoF couplings).
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/linker_hand");
    let urdf = std::fs::read_to_string(format!("{dir}/linker_hand_l20_right.urdf")).unwrap();
    let model = RobotModel::from_urdf_str(&urdf, BaseJoint::Fixed).unwrap();
    assert!(model.has_mimic());
    let mut spec = WorldSpec::from_urdf(&urdf, false).unwrap();
    for a in &mut spec.actuators {
        a.kp = 5.0;
        a.kd = 0.05;
    }
    let targets = varied_q(&model);
    let mut world = RapierBackend.create_world(&spec).unwrap();
    world
        .command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .unwrap();
    run(&mut *world, 200);
    // Every link where the model's kinematics put it for the state's q (mimics included).
    let mut data = model.data();
    forward_kinematics(&model, &mut data, &world.state().q).unwrap();
    let a = poses(&*world);
    for (l, p) in a.iter().enumerate() {
        let expected = link_pose(&model, &data, l).translation;
        let d = (Vector3::from(p.position) - expected).norm();
        assert!(d < 1e-4, "link {} is {d} m off", model.links()[l].name);
    }
}
