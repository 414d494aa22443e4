//! The world's contract on small bodies: drop, free fall, conventions, pushes, dynamics changes,
//! divergence and bad inputs. Skipped (with a printed message) when MuJoCo is not available.

mod common;

use common::*;
use nalgebra::{UnitQuaternion, Vector3};
use signbot_backend_mujoco::{MujocoBackend, MujocoWorld};
use signbot_core::kinematics::{forward_kinematics, link_pose};
use signbot_core::model::{BaseJoint, RobotModel};
use signbot_core::sim::{
    reference::ReferenceBackend, Command, DynamicsParams, Ground, PhysicsBackend, Pose, SimError,
    World, WorldSpec,
};

fn on_ground(urdf: &str, z: f64, friction: f64) -> WorldSpec {
    let mut spec = WorldSpec::from_urdf(urdf, true).unwrap().with_dt(0.002);
    spec.ground = Some(Ground {
        friction,
        restitution: 0.0,
    });
    spec.initial_q[2] = z;
    spec
}

#[test]
fn dropped_box_falls_lands_and_rests() {
    require_mujoco!("dropped_box_falls_lands_and_rests");
    let (m, h) = (2.0, 0.1);
    let mut spec = on_ground(&box_urdf(m, [0.2, 0.3, h]), 0.5, 1.0);
    spec.contact_links = vec!["box".into()];
    let mut w = MujocoBackend.create_world(&spec).unwrap();
    // Free fall until the box is close to the ground: z = z0 − g dt² n(n+1)/2 (semi-implicit).
    let dt = spec.dt;
    for n in 1..=100 {
        w.step().unwrap();
        let expected = 0.5 - 9.81 * dt * dt * (n * (n + 1)) as f64 / 2.0;
        let z = w.state().base_position[2];
        assert!(
            (z - expected).abs() < 1e-12,
            "step {n}: z {z} vs {expected}"
        );
        assert_eq!(
            w.state().contact_forces[0],
            [0.0; 3],
            "no contact in the air"
        );
        let acc = w.state().imu.linear_acceleration;
        assert!(acc.iter().all(|a| a.abs() < 1e-9), "free fall: {acc:?}");
    }
    for _ in 0..1400 {
        w.step().unwrap();
    }
    let s = w.state();
    println!(
        "box at rest: z = {:.5} m, contact force {:?} N, imu {:?}",
        s.base_position[2], s.contact_forces[0], s.imu.linear_acceleration
    );
    assert!(
        (s.base_position[2] - h / 2.0).abs() < 2e-3,
        "{}",
        s.base_position[2]
    );
    assert!(s.base_linear_velocity.iter().all(|v| v.abs() < 1e-3));
    let f = s.contact_forces[0];
    assert!(
        (f[2] - m * 9.81).abs() < 1e-3 * m * 9.81,
        "weight carried: {f:?}"
    );
    assert!(f[0].abs() < 1e-6 && f[1].abs() < 1e-6, "{f:?}");
    let acc = s.imu.linear_acceleration;
    assert!(
        (acc[2] - 9.81).abs() < 1e-3 && acc[0].abs() < 1e-6,
        "at rest: {acc:?}"
    );
    assert!((s.imu.projected_gravity[2] + 1.0).abs() < 1e-9);
}

#[test]
fn pendulum_matches_the_reference_backend() {
    require_mujoco!("pendulum_matches_the_reference_backend");
    // The explicit law (raw zero torque) and MuJoCo's semi-implicit integration are the
    // reference backend's: same trajectory to rounding.
    let mut spec = WorldSpec::from_urdf(&pendulum_urdf(1.0), false)
        .unwrap()
        .with_dt(1e-3);
    spec.initial_q[0] = 0.5;
    for pd in ["explicit", "implicit"] {
        let spec = spec.clone().with_option("pd", serde_json::json!(pd));
        let spec = spec.with_option("integrator", serde_json::json!("euler"));
        let mut a = MujocoBackend.create_world(&spec).unwrap();
        let mut b = ReferenceBackend.create_world(&spec.clone()).unwrap();
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            a.step().unwrap();
            b.step().unwrap();
            worst = worst.max(max_diff(&a.state().q, &b.state().q));
        }
        println!("pendulum ({pd}): max |q_mujoco − q_reference| over 2 s = {worst:.2e} rad");
        assert!(worst < 1e-9, "{pd}: {worst}");
    }
}

#[test]
fn floating_base_conventions_match_the_reference() {
    require_mujoco!("floating_base_conventions_match_the_reference");
    // Rotated base, velocities in the base frame, no gravity: MuJoCo's [x y z w x y z] free
    // joint and [v_world, ω_local] velocity must come back in the SDK's conventions.
    let mut spec = WorldSpec::from_urdf(LOPSIDED, true).unwrap().with_dt(1e-4);
    spec.gravity = [0.0; 3];
    let r = UnitQuaternion::from_euler_angles(0.4, -0.3, 1.2);
    let c = r.coords;
    spec.initial_q = vec![0.1, -0.2, 0.3, c[0], c[1], c[2], c[3]];
    spec.initial_v = vec![0.5, -0.3, 0.2, 0.7, -1.1, 0.4];
    let mut a = MujocoWorld::new(&spec).unwrap();
    assert!(max_diff(&a.state().q, &spec.initial_q) < 1e-15);
    assert!(max_diff(&a.state().v, &spec.initial_v) < 1e-15);
    let v_world = r * Vector3::new(0.5, -0.3, 0.2);
    assert!(max_diff(&a.state().base_linear_velocity, v_world.as_slice()) < 1e-15);
    let w_world = r * Vector3::new(0.7, -1.1, 0.4);
    assert!(max_diff(&a.state().base_angular_velocity, w_world.as_slice()) < 1e-15);
    assert!(max_diff(&a.state().imu.angular_velocity, &[0.7, -1.1, 0.4]) < 1e-15);
    let mut b = ReferenceBackend.create_world(&spec).unwrap();
    for _ in 0..1000 {
        a.step().unwrap();
        b.step().unwrap();
    }
    let (sa, sb) = (a.state(), b.state());
    println!(
        "tumbling body after 0.1 s: |Δq| = {:.1e}, |Δv| = {:.1e}",
        max_diff(&sa.q, &sb.q),
        max_diff(&sa.v, &sb.v)
    );
    // Two integrators of the same rigid-body motion (rotation integrated differently): agree to
    // O(dt) of a 0.1 s tumble.
    assert!(max_diff(&sa.q, &sb.q) < 1e-4, "{:?} vs {:?}", sa.q, sb.q);
    assert!(max_diff(&sa.v, &sb.v) < 1e-3, "{:?} vs {:?}", sa.v, sb.v);
    // Link poses: MuJoCo's bodies and the merged link's site against the SDK's kinematics.
    let model = RobotModel::from_urdf_str(LOPSIDED, BaseJoint::Floating).unwrap();
    let mut data = model.data();
    forward_kinematics(&model, &mut data, &sa.q).unwrap();
    let mut poses = vec![
        Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
        };
        2
    ];
    a.link_poses(&mut poses).unwrap();
    for (l, pose) in poses.iter().enumerate() {
        let p = link_pose(&model, &data, l);
        assert!(max_diff(&pose.position, p.translation.as_slice()) < 1e-12);
        let q = UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
            pose.orientation_xyzw[3],
            pose.orientation_xyzw[0],
            pose.orientation_xyzw[1],
            pose.orientation_xyzw[2],
        ));
        assert!(q.angle_to(&p.quaternion()) < 1e-12);
    }
    assert!(a.link_poses(&mut poses[..1]).is_err());
}

#[test]
fn push_sliding_and_dynamics_changes() {
    require_mujoco!("push_sliding_and_dynamics_changes");
    let m = 2.0;
    let spec = on_ground(&box_urdf(m, [0.2, 0.2, 0.1]), 0.05, 0.5);
    let mut w = MujocoBackend.create_world(&spec).unwrap();
    for _ in 0..200 {
        w.step().unwrap();
    }
    // A push: the base's world velocity jumps by the push; the box then slides to a stop under
    // Coulomb friction, decelerating at μ g.
    w.push([1.0, 0.0, 0.0]).unwrap();
    let v0 = w.state().base_linear_velocity;
    assert!((v0[0] - 1.0).abs() < 1e-3, "{v0:?}");
    let x0 = w.state().base_position[0];
    for _ in 0..50 {
        w.step().unwrap();
    }
    let v = w.state().base_linear_velocity[0];
    let decel = (v0[0] - v) / (50.0 * spec.dt);
    println!(
        "sliding box: deceleration {decel:.3} m/s² (μ g = {:.3})",
        0.5 * 9.81
    );
    assert!((decel - 0.5 * 9.81).abs() < 0.05 * 0.5 * 9.81, "{decel}");
    for _ in 0..500 {
        w.step().unwrap();
    }
    let stop = w.state().base_position[0] - x0;
    let expected = 1.0 / (2.0 * 0.5 * 9.81);
    assert!(
        (stop - expected).abs() < 0.05 * expected,
        "{stop} vs {expected}"
    );
    // No friction: a push keeps going.
    let mut params = DynamicsParams::nominal(0, 0.0, spec.gravity);
    w.set_dynamics(&params).unwrap();
    w.push([1.0, 0.0, 0.0]).unwrap();
    for _ in 0..100 {
        w.step().unwrap();
    }
    assert!((w.state().base_linear_velocity[0] - 1.0).abs() < 1e-3);
    // Gravity: lifted off the ground (z + 1 m) it falls with the new value; the projected
    // gravity follows it.
    params.gravity = [0.0, 0.0, -3.0];
    w.set_dynamics(&params).unwrap();
    let mut q = w.state().q.clone();
    q[2] += 1.0;
    w.reset(&q, &[0.0; 6]).unwrap();
    for _ in 0..10 {
        w.step().unwrap();
    }
    let vz = w.state().base_linear_velocity[2];
    assert!((vz + 3.0 * 10.0 * spec.dt).abs() < 1e-12, "{vz}");
    params.gravity = [3.0, 0.0, 0.0];
    w.set_dynamics(&params).unwrap();
    assert!(max_diff(&w.state().imu.projected_gravity, &[1.0, 0.0, 0.0]) < 1e-12);
}

#[test]
fn mass_changes_reach_mujoco() {
    require_mujoco!("mass_changes_reach_mujoco");
    let spec = WorldSpec::from_urdf(LOPSIDED, true).unwrap();
    let mut w = MujocoWorld::new(&spec).unwrap();
    assert!((w.mujoco_total_mass() - 2.0).abs() < 1e-12);
    let mut params = DynamicsParams::nominal(0, 1.0, spec.gravity);
    params.link_mass_scale = vec![("base".into(), 1.5)];
    params.added_mass = vec![("imu".into(), 1.0, [0.0, 0.0, 0.2])];
    w.set_dynamics(&params).unwrap();
    assert!(
        (w.mujoco_total_mass() - 4.0).abs() < 1e-12,
        "{}",
        w.mujoco_total_mass()
    );
    // The new centre of mass: 3 kg at the (rotated) base CoM, 1 kg 0.2 m above the imu frame.
    let model = w.model();
    let com_base = Vector3::new(0.1, -0.05, 0.02);
    let imu = model.links()[model.link_id("imu").unwrap()].placement;
    let point = imu.transform_point(&Vector3::new(0.0, 0.0, 0.2));
    let expected = (com_base * 3.0 + point) / 4.0;
    let com = w.mujoco_center_of_mass();
    assert!((com - expected).norm() < 1e-12, "{com} vs {expected}");
    // Bad values are refused and change nothing.
    let mut bad = params.clone();
    bad.link_mass_scale = vec![("nowhere".into(), 2.0)];
    assert!(w.set_dynamics(&bad).is_err());
    bad.link_mass_scale = vec![("base".into(), -1.0)];
    assert!(w.set_dynamics(&bad).is_err());
    assert!((w.mujoco_total_mass() - 4.0).abs() < 1e-12);
    // Back to nominal.
    w.set_dynamics(&DynamicsParams::nominal(0, 1.0, spec.gravity))
        .unwrap();
    assert!((w.mujoco_total_mass() - 2.0).abs() < 1e-12);
}

#[test]
fn restitution_is_refused_not_faked() {
    // Needs no MuJoCo: the spec is refused before MuJoCo sees it.
    let mut spec = on_ground(&ball_urdf(0.5, 0.05), 0.55, 1.0);
    spec.ground = Some(Ground {
        friction: 1.0,
        restitution: 0.6,
    });
    let err = signbot_backend_mujoco::mjcf_from_spec(&spec).unwrap_err();
    assert!(matches!(err, SimError::Unsupported { .. }), "{err}");
    assert!(err.to_string().contains("restitution"), "{err}");
}

#[test]
fn divergence_is_reported_and_sticks_until_reset() {
    require_mujoco!("divergence_is_reported_and_sticks_until_reset");
    // Explicit PD, Kp 10000 on a 1 g·(3 cm)² finger at 5 ms: the explicit law blows up.
    let mut spec = stiff_finger();
    spec.actuators[0].torque_limit = f64::INFINITY;
    let spec = spec.with_option("pd", serde_json::json!("explicit"));
    let mut w = MujocoBackend.create_world(&spec).unwrap();
    w.command(Command::Pd {
        targets: &[0.5],
        feedforward: None,
    })
    .unwrap();
    let err = (0..100).find_map(|_| w.step().err()).expect("diverges");
    println!("explicit stiff finger: {err}");
    assert!(matches!(err, SimError::Diverged { .. }), "{err}");
    let again = w.step().unwrap_err();
    assert!(again.to_string().contains("reset"), "{again}");
    w.reset(&[0.0], &[0.0]).unwrap();
    w.command(Command::Torque(&[0.0])).unwrap();
    w.step().unwrap();
    assert!(w.state().is_finite());
}

#[test]
fn bad_inputs_are_refused_and_change_nothing() {
    require_mujoco!("bad_inputs_are_refused_and_change_nothing");
    let spec = WorldSpec::from_urdf(&pendulum_urdf(1.0), false).unwrap();
    let mut w = MujocoBackend.create_world(&spec).unwrap();
    w.command(Command::Torque(&[1.0])).unwrap();
    assert!(w.command(Command::Torque(&[f64::NAN])).is_err());
    assert!(w.command(Command::Torque(&[1.0, 2.0])).is_err());
    w.step().unwrap();
    assert_eq!(w.state().tau, vec![1.0], "the previous command stays");
    assert!(w.reset(&[f64::INFINITY], &[0.0]).is_err());
    assert!(w.push([1.0, 0.0, 0.0]).is_err(), "fixed base");
    let spec = WorldSpec::from_urdf(LOPSIDED, true).unwrap();
    let mut w = MujocoBackend.create_world(&spec).unwrap();
    let bad_quat = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0];
    let err = w.reset(&bad_quat, &[0.0; 6]).unwrap_err();
    assert!(err.to_string().contains("norm"), "{err}");
    assert!(w.push([f64::NAN, 0.0, 0.0]).is_err());
    let err = MujocoBackend
        .create_world(
            &spec
                .clone()
                .with_option("no_such_option", serde_json::json!(1)),
        )
        .unwrap_err();
    assert!(
        err.to_string().contains("unknown option 'no_such_option'"),
        "{err}"
    );
    // Another backend's options are not ours.
    MujocoBackend
        .create_world(&spec.with_option("rapier.solver_iterations", serde_json::json!(8)))
        .unwrap();
}
