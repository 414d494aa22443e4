//! H1 under the SDK's model-based standing balance ([`AnkleBalance`], the base of the shipped
//! PPO policy) in MuJoCo: it recovers SignBot's pushes in every direction, where the PD stand
//! falls, and holds the reference heading. Skipped (with a printed message) when MuJoCo is not
//! available.

mod common;

use signbot_backend_mujoco::MujocoWorld;
use signbot_control::{
    roll_pitch_yaw, AnkleBalance, ControlInput, JointTargets, LowerBodyController, PdStand,
    ReferenceSample,
};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::sim::{Command, World, WorldSpec};

fn h1() -> EmbodimentSpec {
    common::repository_embodiment("h1", "h1.toml")
}

/// What happened to the robot in one run.
#[derive(Debug)]
struct Outcome {
    /// The largest tilt of the base from upright [rad].
    max_tilt: f64,
    /// The largest |yaw − reference yaw| [rad].
    max_yaw_error: f64,
}

/// Stands 1 s under `lower` at 50 Hz (physics 200 Hz), sets the base's horizontal velocity to
/// `push` [m/s] (SignBot's push), then runs 3 s more. Stops early on a tilt over 0.8 rad.
fn push_run(spec: &EmbodimentSpec, lower: &mut dyn LowerBodyController, push: [f64; 2]) -> Outcome {
    let mut world = MujocoWorld::new(&WorldSpec::for_embodiment(spec)).unwrap();
    let model = spec.model();
    world
        .reset(&spec.default_configuration(), &vec![0.0; model.nv()])
        .unwrap();
    let mut reference = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
    reference.q.copy_from_slice(spec.default_pose());
    let decimation = spec.rates().decimation();
    let period = decimation as f64 * spec.rates().physics_dt();
    let mut targets = JointTargets::new(spec.default_pose());
    let (mut max_tilt, mut max_yaw_error) = (0.0f64, 0.0f64);
    let ticks = (4.0 / period).round() as usize;
    for tick in 0..ticks {
        if tick == (1.0 / period).round() as usize {
            let v = world.state().base_linear_velocity;
            world.push([push[0] - v[0], push[1] - v[1], 0.0]).unwrap();
        }
        let input = ControlInput {
            time: world.state().time,
            period,
            state: world.state(),
            reference: &reference,
            preview: &reference,
        };
        if tick == 0 {
            lower.reset(&input).unwrap();
        }
        lower.update(&input, &mut targets).unwrap();
        world
            .command(Command::Pd {
                targets: &targets.q,
                feedforward: Some(&targets.feedforward),
            })
            .unwrap();
        for _ in 0..decimation {
            world.step().unwrap();
        }
        let s = world.state();
        max_tilt = max_tilt.max((-s.imu.projected_gravity[2]).clamp(-1.0, 1.0).acos());
        max_yaw_error = max_yaw_error.max(roll_pitch_yaw(&s.base_orientation_xyzw)[2].abs());
        if max_tilt > 0.8 {
            break;
        }
    }
    Outcome {
        max_tilt,
        max_yaw_error,
    }
}

/// The eight extreme pushes SignBot draws (each axis ±0.3 m/s, and one axis alone).
const PUSHES: [[f64; 2]; 8] = [
    [0.3, 0.0],
    [-0.3, 0.0],
    [0.0, 0.3],
    [0.0, -0.3],
    [0.3, 0.3],
    [0.3, -0.3],
    [-0.3, 0.3],
    [-0.3, -0.3],
];

#[test]
fn ankle_balance_recovers_h1_from_signbots_pushes_in_every_direction() {
    require_mujoco!("ankle_balance_recovers_h1_from_signbots_pushes_in_every_direction");
    let spec = h1();
    for push in PUSHES {
        let mut balance = AnkleBalance::new(&spec).unwrap();
        let outcome = push_run(&spec, &mut balance, push);
        println!("push {push:?}: {outcome:?}");
        assert!(
            outcome.max_tilt < 0.2,
            "push {push:?} m/s: tilted {:.3} rad",
            outcome.max_tilt
        );
        // The hip yaws hold the heading through the push.
        assert!(
            outcome.max_yaw_error < 0.02,
            "push {push:?} m/s: yaw off by {:.3} rad",
            outcome.max_yaw_error
        );
    }
}

#[test]
fn the_pd_stand_falls_without_a_push_so_the_push_test_measures_the_balance() {
    require_mujoco!("the_pd_stand_falls_without_a_push_so_the_push_test_measures_the_balance");
    let spec = h1();
    let outcome = push_run(&spec, &mut PdStand::new(&spec), [0.0, 0.0]);
    assert!(outcome.max_tilt > 0.8, "{outcome:?}");
}
