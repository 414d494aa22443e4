//! Unitree H1 (55 DoF): standing under PD, gravity compensation, mass properties.

mod common;

use common::*;
use signbot_backend_rapier::RapierWorld;
use signbot_core::dynamics::gravity_torques;
use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
use signbot_core::kinematics::center_of_mass;
use signbot_core::model::{BaseJoint, RobotModel};
use signbot_core::sim::{Command, World, WorldSpec};

fn h1() -> EmbodimentSpec {
    repository_embodiment("h1", "h1.toml")
}

/// H1's world with the legs' and torso's PD gains scaled by `k` (kd by √k).
///
/// The manifest's gains are an RL policy's (legged_gym): under plain PD at the default pose the
/// knees sag 0.2 rad (Kp 300 against ~60 N·m) and the ankle-pitch mode is statically unstable:
/// the centre of mass is 0.88 m above the ankles, so holding it takes 2 Kp_ankle > m g h =
/// 52.4 kg · 9.81 · 0.88 m ≈ 450 N·m/rad, and the manifest has 2 · 40. Any correct simulator
/// lets that H1 fall over its heels (rapier does in ~1.5 s); the standing test stiffens them.
fn stiff_h1(spec: &EmbodimentSpec, k: f64) -> WorldSpec {
    let mut world = WorldSpec::for_embodiment(spec);
    for d in spec
        .group(JointGroup::Legs)
        .into_iter()
        .chain(spec.group(JointGroup::Torso))
    {
        world.actuators[d].kp *= k;
        world.actuators[d].kd *= k.sqrt();
    }
    world
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "H1 runs at ~20 steps/s unoptimized; run with --release"
)]
fn h1_stands_for_ten_seconds_at_its_default_pose_under_pd() {
    let e = h1();
    let spec = stiff_h1(&e, 10.0);
    let mut world = RapierWorld::new(&spec).unwrap();
    let targets = e.default_pose().to_vec();
    world
        .command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .unwrap();
    let z0 = world.state().base_position[2];
    let (mut z_min, mut z_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut max_tilt: f64 = 0.0;
    let mut tilt_at_2s = 0.0;
    for _ in 0..2000 {
        world.step().unwrap();
        let s = world.state();
        let z = s.base_position[2];
        if s.time > 0.5 {
            z_min = z_min.min(z);
            z_max = z_max.max(z);
        }
        // Tilt: the angle between the base's z axis and the vertical.
        let tilt = (-s.imu.projected_gravity[2]).clamp(-1.0, 1.0).acos();
        max_tilt = max_tilt.max(tilt);
        if (s.time - 2.0).abs() < 1e-9 {
            tilt_at_2s = tilt;
        }
    }
    let tilt_end = (-world.state().imu.projected_gravity[2])
        .clamp(-1.0, 1.0)
        .acos();
    let s = world.state();
    let weight = e.model().total_mass() * 9.81;
    let support: f64 = s.contact_forces.iter().map(|f| f[2]).sum();
    println!(
        "H1 10 s: spawn z {z0:.4}, z in [{z_min:.4}, {z_max:.4}] after 0.5 s, max tilt \
         {max_tilt:.4} rad (at 2 s {tilt_at_2s:.4}, at 10 s {tilt_end:.4}), feet carry {support:.1} N of {weight:.1} N"
    );
    assert!(z0 - z_min < 0.03, "sagged to {z_min} from {z0}");
    assert!(
        z_max - z_min < 0.01,
        "base height wandered in [{z_min}, {z_max}]"
    );
    // It settles leaning back a little (the centre of mass is 5 mm behind the ankles) and stays.
    assert!(max_tilt < 0.1, "tilted {max_tilt} rad");
    assert!(
        (tilt_end - tilt_at_2s).abs() < 0.01,
        "tilt {tilt_at_2s} → {tilt_end} rad"
    );
    assert!(
        (support - weight).abs() < 0.02 * weight,
        "{support} N vs {weight} N"
    );
    assert!(
        s.v.iter().all(|v| v.abs() < 0.05),
        "still moving: {:?}",
        s.v
    );
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "H1 runs at ~20 steps/s unoptimized; run with --release"
)]
fn h1_held_by_gravity_compensation_stays_put() {
    // The whole fixed-base H1 (55 DoF, fingers included) held by the SDK's RNEA gravity torques
    // alone: it drifts only as much as rapier's dynamics differ from the model's.
    let e = h1();
    let model = RobotModel::from_urdf_str(e.urdf(), BaseJoint::Fixed).unwrap();
    let mut spec = WorldSpec::from_urdf(e.urdf(), false).unwrap();
    let mut q0 = e.default_pose().to_vec();
    for (joint, value) in [
        ("left_shoulder_roll_joint", 0.8),
        ("right_shoulder_roll_joint", -0.8),
        ("left_shoulder_pitch_joint", -0.5),
        ("left_elbow_joint", 1.0),
        ("right_elbow_joint", 1.2),
        ("left_wrist_joint0", 0.3),
        ("L_index_joint1", 0.5),
        ("middle_joint2", 0.7),
    ] {
        q0[model.dof_id(joint).unwrap()] = value;
    }
    spec.initial_q = q0.clone();
    let mut world = RapierWorld::new(&spec).unwrap();
    let mut data = model.data();
    let mut worst: f64 = 0.0;
    for _ in 0..400 {
        let g = gravity_torques(&model, &mut data, &world.state().q)
            .unwrap()
            .clone();
        world.command(Command::Torque(g.as_slice())).unwrap();
        world.step().unwrap();
        let drift = world
            .state()
            .q
            .iter()
            .zip(&q0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        worst = worst.max(drift);
    }
    let names: Vec<&str> = model.dof_names().collect();
    let mut d: Vec<(f64, &str)> = world
        .state()
        .q
        .iter()
        .zip(&q0)
        .zip(&names)
        .map(|((a, b), n)| ((a - b).abs(), *n))
        .collect();
    d.sort_by(|x, y| y.0.total_cmp(&x.0));
    println!(
        "gravity compensation: worst joint drift in 2 s {worst:e} rad; {:?}",
        &d[..6]
    );
    assert!(worst < 1e-3, "drifted {worst} rad in 2 s");
    // Without it the arms fall.
    let mut limp = RapierWorld::new(&spec).unwrap();
    run(&mut limp, 100);
    let fall = limp
        .state()
        .q
        .iter()
        .zip(&q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(fall > 0.1, "limp it moves ({fall} rad)");
}

#[test]
fn h1_mass_and_centre_of_mass_in_rapier_are_the_models() {
    let e = h1();
    for base in [BaseJoint::Floating, BaseJoint::Fixed] {
        let model = RobotModel::from_urdf_str(e.urdf(), base).unwrap();
        let mut spec = WorldSpec::from_urdf(e.urdf(), base == BaseJoint::Floating).unwrap();
        let qo = model.q_offset();
        spec.initial_q[qo..].copy_from_slice(e.default_pose());
        let world = RapierWorld::new(&spec).unwrap();
        let mut data = model.data();
        let com = center_of_mass(&model, &mut data, &spec.initial_q).unwrap();
        let (m, c) = (world.rapier_total_mass(), world.rapier_center_of_mass());
        println!(
            "{base:?}: mass {m} vs {} kg, CoM {:?} vs {:?}",
            model.total_mass(),
            c.as_slice(),
            com.as_slice()
        );
        assert!((m - model.total_mass()).abs() < 1e-5 * model.total_mass());
        assert!((c - com).norm() < 1e-5, "CoM {c:?} vs {com:?}");
        for b in 0..model.bodies().len() {
            if base == BaseJoint::Fixed && b == 0 {
                continue;
            }
            let (mass, _, inertia) = world.rapier_body_inertia(b).unwrap();
            let i_model = model.bodies()[b].inertia;
            assert!((mass - i_model.mass).abs() < 1e-6 * i_model.mass.max(1.0));
            // Rotational inertia about the centre of mass: same tensor (world axes).
            let r = world_rotation(&world, &model, b);
            let expected = r * i_model.rotational * r.transpose();
            let err = (inertia - expected).abs().max();
            assert!(
                err < 1e-4 * expected.abs().max() + 2e-9,
                "body {} inertia {inertia} vs {expected}",
                model.links()[model.bodies()[b].link].name
            );
        }
    }
}

/// The world rotation of body `b` from the world's link poses.
fn world_rotation(world: &RapierWorld, model: &RobotModel, b: usize) -> nalgebra::Matrix3<f64> {
    let mut poses = vec![
        signbot_core::sim::Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
        };
        model.links().len()
    ];
    world.link_poses(&mut poses).unwrap();
    let p = poses[model.bodies()[b].link].orientation_xyzw;
    nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(p[3], p[0], p[1], p[2]))
        .to_rotation_matrix()
        .into_inner()
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "H1 runs at ~20 steps/s unoptimized; run with --release"
)]
fn h1_with_its_hands_split_off_keeps_its_mass_and_stands() {
    // The speed option: each hand (from its base link) a multibody of its own, fixed to the
    // wrist by an impulse joint. Same mass properties, near-kinematic hands while standing.
    let e = h1();
    let mut spec = stiff_h1(&e, 10.0);
    spec.options.insert(
        "split_links".into(),
        serde_json::json!(["L_base_link", "R_base_link"]),
    );
    spec.options.insert("solver_iterations".into(), 1.into());
    let mut world = RapierWorld::new(&spec).unwrap();
    let model = e.model();
    let mut data = model.data();
    let com = center_of_mass(model, &mut data, &spec.initial_q).unwrap();
    assert!((world.rapier_total_mass() - model.total_mass()).abs() < 1e-9);
    assert!((world.rapier_center_of_mass() - com).norm() < 1e-9);
    let targets = e.default_pose().to_vec();
    world
        .command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .unwrap();
    let mut poses = vec![
        signbot_core::sim::Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
        };
        model.links().len()
    ];
    let mut worst: f64 = 0.0;
    for i in 0..1000 {
        world.step().unwrap();
        if i % 20 == 19 {
            world.link_poses(&mut poses).unwrap();
            signbot_core::kinematics::forward_kinematics(model, &mut data, &world.state().q)
                .unwrap();
            for (l, p) in poses.iter().enumerate() {
                let expected = signbot_core::kinematics::link_pose(model, &data, l).translation;
                worst = worst.max((nalgebra::Vector3::from(p.position) - expected).norm());
            }
        }
    }
    println!("split hands: worst link offset from its kinematic pose {worst:.2e} m");
    // Standing, incl. the landing from the spawn height (one substep): ~2 mm at the hands.
    assert!(worst < 3e-3, "hands {worst} m off");
    assert!((world.state().base_position[2] - 0.967).abs() < 0.01);
}
