//! The repository's other embodiments: W1 on its wheels, the Linker hand closing a fist, and the
//! mass properties of every manifest as rapier holds them.

mod common;

use common::*;
use serde_json::json;
use signbot_backend_rapier::{RapierBackend, RapierWorld};
use signbot_core::kinematics::center_of_mass;
use signbot_core::sim::{Command, PhysicsBackend, World, WorldSpec};

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "W1 (52 DoF) runs at ~20 steps/s unoptimized; run with --release"
)]
fn w1_stands_on_its_wheels() {
    let e = repository_embodiment("w1", "w1.toml");
    let spec = WorldSpec::for_embodiment(&e);
    let mut world = RapierBackend.create_world(&spec).unwrap();
    let targets = e.default_pose().to_vec();
    world
        .command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .unwrap();
    let z0 = world.state().base_position[2];
    let mut max_tilt: f64 = 0.0;
    let mut max_dz: f64 = 0.0;
    for _ in 0..1000 {
        world.step().unwrap();
        let s = world.state();
        max_tilt = max_tilt.max((-s.imu.projected_gravity[2]).clamp(-1.0, 1.0).acos());
        max_dz = max_dz.max((s.base_position[2] - z0).abs());
    }
    let s = world.state();
    let weight = e.model().total_mass() * 9.81;
    let support: f64 = s.contact_forces.iter().map(|f| f[2]).sum();
    let wheels = s.contact_forces[0][2] + s.contact_forces[1][2];
    let drift = (s.base_position[0].powi(2) + s.base_position[1].powi(2)).sqrt();
    println!(
        "W1 5 s: height change {max_dz:.4} m, max tilt {max_tilt:.4} rad, drift {drift:.4} m, \
         support {support:.1} N of {weight:.1} N (wheels {wheels:.1} N)"
    );
    assert!(max_dz < 0.01, "base height moved {max_dz} m");
    assert!(max_tilt < 0.05, "tilted {max_tilt} rad");
    assert!(drift < 0.05, "rolled away {drift} m");
    assert!(
        (support - weight).abs() < 0.02 * weight,
        "{support} N vs {weight} N"
    );
    assert!(wheels > 0.5 * weight, "the wheels carry it: {wheels} N");
}

/// Joint targets of a fist: fingers curled, thumb folded over.
fn fist(e: &signbot_core::embodiment::EmbodimentSpec) -> Vec<f64> {
    e.model()
        .dof_names()
        .map(|n| match n {
            "thumb_joint1" => -1.2,
            "thumb_joint3" | "thumb_joint4" => 0.6,
            _ => 1.3,
        })
        .collect()
}

#[test]
fn the_linker_hand_closes_a_fist_under_stiff_pd() {
    // Kp 10000, Kd 0 on finger links of 2-22 g at 5 ms: stable only implicitly.
    let e = repository_embodiment("linker_hand", "linker_hand.toml");
    let spec = WorldSpec::for_embodiment(&e);
    let targets = fist(&e);
    let mut world = RapierWorld::new(&spec).unwrap();
    world
        .command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .unwrap();
    let tip = e.model().link_id("index_Link4").unwrap();
    let palm = e.model().link_id("base_link").unwrap();
    let distance = |w: &RapierWorld| {
        let mut p = vec![
            signbot_core::sim::Pose {
                position: [0.0; 3],
                orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
            };
            w.dims().links
        ];
        w.link_poses(&mut p).unwrap();
        (0..3)
            .map(|k| (p[tip].position[k] - p[palm].position[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let open = distance(&world);
    run(&mut world, 100);
    let s = world.state();
    for (i, name) in e.model().dof_names().enumerate() {
        assert!(
            (s.q[i] - targets[i]).abs() < 0.01,
            "{name}: {} vs target {}",
            s.q[i],
            targets[i]
        );
        assert!(
            s.v[i].abs() < 0.05,
            "{name} still moves at {} rad/s",
            s.v[i]
        );
        assert!(s.tau[i].abs() <= spec.actuators[i].torque_limit);
    }
    let closed = distance(&world);
    assert!(
        closed < 0.75 * open,
        "index tip to palm: {open} m open, {closed} m closed"
    );
    // The SDK's explicit law cannot do it at this rate: it blows up or chatters.
    let explicit = spec.clone().with_option("pd", json!("explicit"));
    let mut world = RapierBackend.create_world(&explicit).unwrap();
    world
        .command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .unwrap();
    let mut settled = true;
    for _ in 0..100 {
        if world.step().is_err() {
            settled = false;
            break;
        }
    }
    if settled {
        let s = world.state();
        settled =
            (0..targets.len()).all(|i| (s.q[i] - targets[i]).abs() < 0.01 && s.v[i].abs() < 0.05);
    }
    assert!(!settled, "the explicit law settled too?");
}

#[test]
fn mass_and_centre_of_mass_in_rapier_are_the_models_for_every_manifest() {
    for (dir, manifest) in [
        ("h1", "h1.toml"),
        ("w1", "w1.toml"),
        ("linker_hand", "linker_hand.toml"),
        ("linker_hand", "linker_hand_left.toml"),
        ("linker_hand", "linker_hand_l20.toml"),
    ] {
        let e = repository_embodiment(dir, manifest);
        let spec = WorldSpec::for_embodiment(&e);
        let world = RapierWorld::new(&spec).unwrap();
        let model = e.model();
        let mut data = model.data();
        let com = center_of_mass(model, &mut data, &spec.initial_q).unwrap();
        let (m, c) = (world.rapier_total_mass(), world.rapier_center_of_mass());
        let rel = (m - model.total_mass()).abs() / model.total_mass();
        println!(
            "{manifest}: mass {m:.9} kg (model {:.9}, rel. diff {rel:.1e}), CoM off by {:.1e} m",
            model.total_mass(),
            (c - com).norm()
        );
        assert!(rel < 1e-9, "{manifest}: mass {m} vs {}", model.total_mass());
        assert!((c - com).norm() < 1e-9, "{manifest}: CoM {c:?} vs {com:?}");
    }
}
