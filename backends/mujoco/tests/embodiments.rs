//! The repository's robots in MuJoCo: H1 standing, H1 bolted down and held by gravity
//! compensation, W1 on its wheels, the Linker hand closing, mass properties, determinism.
//! Skipped (with a printed message) when MuJoCo is not available.

mod common;

use std::time::Instant;

use common::*;
use signbot_backend_mujoco::MujocoWorld;
use signbot_core::dynamics::gravity_torques;
use signbot_core::kinematics::center_of_mass;
use signbot_core::sim::{Command, DynamicsParams, Pose, RobotState, World, WorldSpec};

fn h1_manifest() -> signbot_core::embodiment::EmbodimentSpec {
    signbot_core::embodiment::EmbodimentSpec::from_manifest_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../embodiments/h1/h1.toml"
    ))
    .unwrap()
}

/// Holds the default pose under PD for `seconds` (physics step `dt`); returns the lowest base height, the smallest
/// uprightness (−projected gravity z) and the mean vertical contact force of the last second.
fn stand(world: &mut MujocoWorld, targets: &[f64], seconds: f64, dt: f64) -> (f64, f64, f64) {
    world
        .command(Command::Pd {
            targets,
            feedforward: None,
        })
        .unwrap();
    let n = (seconds / dt).round() as usize;
    let last = (1.0 / dt).round() as usize;
    let (mut min_z, mut min_up, mut fz) = (f64::INFINITY, f64::INFINITY, 0.0);
    let start = Instant::now();
    for i in 0..n {
        world
            .step()
            .unwrap_or_else(|e| panic!("step {i} (t = {:.3} s): {e}", i as f64 * dt));
        let s = world.state();
        min_z = min_z.min(s.base_position[2]);
        min_up = min_up.min(-s.imu.projected_gravity[2]);
        if i >= n - last {
            fz += s.contact_forces.iter().map(|f| f[2]).sum::<f64>() / last as f64;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{}: {seconds} s simulated in {wall:.2} s wall ({:.0} µs/step)",
        world.model().name(),
        1e6 * wall / n as f64
    );
    (min_z, min_up, fz)
}

#[test]
fn h1_stands_10_s_at_its_default_pose() {
    require_mujoco!("h1_stands_10_s_at_its_default_pose");
    // PD at physics rate on the default pose, targets streamed at the 50 Hz control rate. On
    // constant targets H1 cannot stand: with the feet flat it is an inverted pendulum on its
    // ankle servos, 2 × Kp 40 = 80 N·m/rad against m g h ≈ 52 kg · 9.81 · 0.9 m ≈ 460 N·m/rad,
    // and it topples after about 1 s (as it would in any simulator). So, as a controller would,
    // the ankle targets keep the centre of mass over the feet: q*_ankle = q_default + 12 rad/m ·
    // e + 2 rad·s/m · ė, with e the CoM's x ahead of the feet's centres. Every other joint is
    // held at its default pose.
    let e = h1_manifest();
    let spec = WorldSpec::for_embodiment(&e);
    let mut w = MujocoWorld::new(&spec).unwrap();
    let model = e.model().clone();
    let ankles = ["left_ankle_joint", "right_ankle_joint"].map(|j| model.dof_id(j).unwrap());
    let feet = ["left_ankle_link", "right_ankle_link"].map(|l| model.link_id(l).unwrap());
    let mut poses = vec![
        Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
        };
        model.links().len()
    ];
    let decimation = e.rates().decimation();
    let z0 = w.state().base_position[2];
    let weight = model.total_mass() * 9.81;
    let (mut targets, mut prev) = (e.default_pose().to_vec(), None);
    let (mut min_z, mut min_up, mut fz) = (f64::INFINITY, f64::INFINITY, 0.0);
    let n = (10.0 / spec.dt).round() as usize;
    let start = Instant::now();
    for i in 0..n {
        if i % decimation == 0 {
            // MuJoCo's CoM (equal to the SDK's: `mass_and_center_of_mass_are_the_sdks`).
            let com = w.mujoco_center_of_mass();
            w.link_poses(&mut poses).unwrap();
            let support = feet
                .iter()
                .map(|&f| {
                    let [x, y, z, qw] = poses[f].orientation_xyzw;
                    let r = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                        qw, x, y, z,
                    ));
                    // The sole's centre, 5 cm ahead of the ankle axis.
                    (nalgebra::Vector3::from(poses[f].position)
                        + r * nalgebra::Vector3::new(0.05, 0.0, 0.0))
                    .x
                })
                .sum::<f64>()
                / 2.0;
            let err = com.x - support;
            let rate = prev.map_or(0.0, |p: f64| (err - p) / (decimation as f64 * spec.dt));
            prev = Some(err);
            for &a in &ankles {
                targets[a] = e.default_pose()[a] + 12.0 * err + 2.0 * rate;
            }
            w.command(Command::Pd {
                targets: &targets,
                feedforward: None,
            })
            .unwrap();
        }
        w.step()
            .unwrap_or_else(|err| panic!("step {i} (t = {:.3} s): {err}", i as f64 * spec.dt));
        let s = w.state();
        min_z = min_z.min(s.base_position[2]);
        min_up = min_up.min(-s.imu.projected_gravity[2]);
        if i >= n - 200 {
            fz += s.contact_forces.iter().map(|f| f[2]).sum::<f64>() / 200.0;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let s = w.state();
    let names: Vec<&str> = model.dof_names().collect();
    // (worst deviation from the default pose, its joint) among the stiff (Kp ≥ 1000: wrists,
    // fingers) or the other servos, ankles aside.
    let deviation = |stiff: bool| {
        (0..model.dof())
            .filter(|&d| !ankles.contains(&d) && (spec.actuators[d].kp >= 1000.0) == stiff)
            .map(|d| {
                (
                    (s.joint_positions()[d] - e.default_pose()[d]).abs(),
                    names[d],
                )
            })
            .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a })
    };
    let (stiff, soft) = (deviation(true), deviation(false));
    println!(
        "H1 after 10 s ({wall:.2} s wall, {:.0} µs/step): base z {:.4} m (spawn {z0}), lowest \
         {min_z:.4} m, uprightness ≥ {min_up:.5}, feet carry {fz:.1} N of {weight:.1} N, \
         PD sag ≤ {:.3} rad ({}), Kp-10000 servos |q − q*| ≤ {:.1e} rad, ankles {:.3} / {:.3} rad",
        1e6 * wall / n as f64,
        s.base_position[2],
        soft.0,
        soft.1,
        stiff.0,
        s.joint_positions()[ankles[0]],
        s.joint_positions()[ankles[1]],
    );
    // It settles from the spawn pose (legs sagging, the CoM caught over the feet), then stands.
    assert!(min_z > z0 - 0.1, "did not fall: {min_z}");
    assert!(min_up > 0.97, "stayed upright: {min_up}");
    assert!(
        (s.base_position[2] - z0).abs() < 0.05,
        "stands: {}",
        s.base_position[2]
    );
    assert!(
        -s.imu.projected_gravity[2] > 0.995,
        "upright: {:?}",
        s.imu.projected_gravity
    );
    assert!(
        (fz - weight).abs() < 0.02 * weight,
        "feet carry the weight: {fz} vs {weight}"
    );
    assert!(
        s.base_linear_velocity.iter().all(|v| v.abs() < 0.01),
        "at rest"
    );
    // Soft servos sag under the weight (legs, elbows); the stiff ones hold their targets.
    assert!(soft.0 < 0.15, "{soft:?}");
    assert!(stiff.0 < 1e-3, "{stiff:?}");
}

#[test]
fn fixed_h1_held_by_gravity_compensation_stays_put() {
    require_mujoco!("fixed_h1_held_by_gravity_compensation_stays_put");
    let e = h1_manifest();
    let mut spec = WorldSpec::for_embodiment(&e).without_ground();
    spec.floating_base = false;
    spec.initial_q = e.default_pose().to_vec();
    spec.initial_v = vec![0.0; e.model().dof()];
    let mut w = MujocoWorld::new(&spec).unwrap();
    // The SDK's RNEA gravity torques of the bolted-down model, as raw torques.
    let model = w.model().clone();
    let mut data = model.data();
    let q0 = spec.initial_q.clone();
    let g = gravity_torques(&model, &mut data, &q0).unwrap().clone();
    w.command(Command::Torque(g.as_slice())).unwrap();
    let mut worst = 0.0f64;
    for _ in 0..400 {
        w.step().unwrap();
        worst = worst.max(max_diff(&w.state().q, &q0));
    }
    let name = model.dof_names().nth(
        (0..model.dof())
            .max_by(|&a, &b| {
                let da = (w.state().q[a] - q0[a]).abs();
                let db = (w.state().q[b] - q0[b]).abs();
                da.total_cmp(&db)
            })
            .unwrap(),
    );
    println!("fixed H1, 2 s on RNEA gravity compensation: max drift {worst:.2e} rad ({name:?})");
    assert!(worst < 1e-3, "{worst}");
    // Without it the arms fall.
    w.reset(&q0, &spec.initial_v).unwrap();
    w.command(Command::Torque(&vec![0.0; model.dof()])).unwrap();
    for _ in 0..100 {
        w.step().unwrap();
    }
    assert!(max_diff(&w.state().q, &q0) > 1e-2);
}

#[test]
fn w1_stands_on_its_wheels() {
    require_mujoco!("w1_stands_on_its_wheels");
    let e = repository_embodiment("w1", "w1.toml");
    let spec = WorldSpec::for_embodiment(&e);
    let mut w = MujocoWorld::new(&spec).unwrap();
    let z0 = w.state().base_position[2];
    let (min_z, min_up, fz) = stand(&mut w, e.default_pose(), 5.0, spec.dt);
    let s = w.state();
    let weight = e.model().total_mass() * 9.81;
    println!(
        "W1 after 5 s: base z {:.4} m (spawn {z0}), lowest {min_z:.4}, uprightness ≥ {min_up:.5}, \
         wheels + casters carry {fz:.1} N of {weight:.1} N ({:?})",
        s.base_position[2], s.contact_forces
    );
    assert!(
        (s.base_position[2] - z0).abs() < 0.02,
        "on its wheels: {}",
        s.base_position[2]
    );
    assert!(min_up > 0.98, "{min_up}");
    assert!((fz - weight).abs() < 0.02 * weight, "{fz} vs {weight}");
    // Both wheels carry load.
    assert!(s.contact_forces[0][2] > 0.1 * weight && s.contact_forces[1][2] > 0.1 * weight);
}

#[test]
fn linker_hand_closes_a_fist() {
    require_mujoco!("linker_hand_closes_a_fist");
    let e = repository_embodiment("linker_hand", "linker_hand.toml");
    let spec = WorldSpec::for_embodiment(&e);
    assert_eq!(spec.actuators[0].kp, 10000.0, "SignBot's finger gains");
    assert_eq!(spec.actuators[0].kd, 0.0);
    let mut w = MujocoWorld::new(&spec).unwrap();
    let model = w.model().clone();
    // Every joint to 80 % of its range away from the open hand (flexion: the upper limit; the
    // thumb's rotation: the lower).
    let fist: Vec<f64> = model
        .dof_joints()
        .iter()
        .map(|&j| {
            let l = model.joints()[j].limits;
            0.8 * if l.upper.abs() >= l.lower.abs() {
                l.upper
            } else {
                l.lower
            }
        })
        .collect();
    let tip = model.link_id("index_Link4").unwrap();
    let palm = model.link_id("base_link").unwrap();
    let mut poses = vec![
        Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
        };
        model.links().len()
    ];
    let distance = |w: &MujocoWorld, poses: &mut Vec<Pose>| {
        w.link_poses(poses).unwrap();
        let (a, b) = (poses[tip].position, poses[palm].position);
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let open = distance(&w, &mut poses);
    w.command(Command::Pd {
        targets: &fist,
        feedforward: None,
    })
    .unwrap();
    for _ in 0..200 {
        w.step().unwrap();
    }
    let closed = distance(&w, &mut poses);
    let err = max_diff(&w.state().q, &fist);
    println!(
        "Linker hand, Kp 10000 / Kd 0 at 5 ms, 1 s: |q − q_fist| ≤ {err:.2e} rad, index tip to \
         palm {open:.4} m → {closed:.4} m, max |τ| {:.3} N·m",
        w.state().tau.iter().fold(0.0f64, |m, t| m.max(t.abs()))
    );
    assert!(err < 1e-3, "{err}");
    assert!(closed < 0.7 * open, "{open} → {closed}");
}

#[test]
fn mass_and_center_of_mass_are_the_sdks() {
    require_mujoco!("mass_and_center_of_mass_are_the_sdks");
    for (dir, manifest) in [
        ("h1", "h1.toml"),
        ("w1", "w1.toml"),
        ("linker_hand", "linker_hand.toml"),
    ] {
        let e = repository_embodiment(dir, manifest);
        let spec = WorldSpec::for_embodiment(&e);
        let w = MujocoWorld::new(&spec).unwrap();
        let model = e.model();
        let mut data = model.data();
        let com = center_of_mass(model, &mut data, &spec.initial_q).unwrap();
        let (m_mj, c_mj) = (w.mujoco_total_mass(), w.mujoco_center_of_mass());
        println!(
            "{dir}: mass MuJoCo {m_mj:.9} kg / SDK {:.9} kg, |Δcom| = {:.1e} m",
            model.total_mass(),
            (c_mj - com).norm()
        );
        assert!((m_mj - model.total_mass()).abs() < 1e-9 * model.total_mass());
        assert!((c_mj - com).norm() < 1e-9, "{c_mj} vs {com}");
    }
}

#[test]
fn same_spec_and_commands_give_bitwise_identical_states() {
    require_mujoco!("same_spec_and_commands_give_bitwise_identical_states");
    let e = h1_manifest();
    let spec = WorldSpec::for_embodiment(&e);
    let run = |w: &mut MujocoWorld| -> Vec<RobotState> {
        let mut states = Vec::new();
        let mut params = DynamicsParams::nominal(e.model().dof(), 0.8, spec.gravity);
        params.link_mass_scale = vec![("torso_link".into(), 1.1)];
        w.set_dynamics(&params).unwrap();
        for i in 0..300 {
            let mut targets = e.default_pose().to_vec();
            targets[11] += 0.5 * (i as f64 * 0.02).sin(); // left shoulder pitch
            w.command(Command::Pd {
                targets: &targets,
                feedforward: None,
            })
            .unwrap();
            if i == 150 {
                w.push([0.3, -0.2, 0.0]).unwrap();
            }
            w.step().unwrap();
            states.push(w.state().clone());
        }
        states
    };
    let mut a = MujocoWorld::new(&spec).unwrap();
    let mut b = MujocoWorld::new(&spec).unwrap();
    let (sa, sb) = (run(&mut a), run(&mut b));
    assert!(sa == sb, "two worlds of the same spec differ");
    // And the same world after a reset.
    a.reset(&spec.initial_q, &spec.initial_v).unwrap();
    a.set_dynamics(&DynamicsParams::nominal(e.model().dof(), 1.0, spec.gravity))
        .unwrap();
    let sc = run(&mut a);
    let bits = |s: &[RobotState]| -> Vec<u64> {
        s.iter()
            .flat_map(|s| s.q.iter().chain(&s.v).chain(&s.tau).map(|x| x.to_bits()))
            .collect()
    };
    assert_eq!(bits(&sa), bits(&sc), "reset reproduces the run bit for bit");
    println!(
        "determinism: 300 H1 steps with commands, a push and a mass change: bitwise identical \
         (final base x {:.6} m)",
        sa.last().unwrap().base_position[0]
    );
}
