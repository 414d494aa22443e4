//! Per-robot cases: standing, gravity compensation, the weight on the ground.

use signbot::control::{
    AnkleBalance, ControlInput, JointTargets, LowerBodyController, ReferenceSample,
};
use signbot::dynamics::gravity_torques;
use signbot::embodiment::{EmbodimentSpec, LowerBodyKind};
use signbot::model::{BaseJoint, RobotModel};
use signbot::sim::{Command, PhysicsBackend, SimError, WorldSpec};

use crate::{evaluate, Case, CaseResult, Check, Measured};

struct Target<'a> {
    backend: &'a dyn PhysicsBackend,
    spec: &'a EmbodimentSpec,
    /// The 10 s standing run, shared by the cases that read it.
    stand: std::sync::OnceLock<Result<StandRun, SimError>>,
}

pub(crate) fn run(backend: &dyn PhysicsBackend, spec: &EmbodimentSpec) -> Vec<CaseResult> {
    let target = Target {
        backend,
        spec,
        stand: std::sync::OnceLock::new(),
    };
    let prefix = format!("{}/", spec.name());
    let cases: &[Case<Target<'_>>] = &[
        Case {
            name: "stands_10s_height",
            unit: "m",
            run: stand_height,
            description: "The robot under PD at its default pose for 10 s (legged: the SDK's ankle balance keeps the CoM's capture point over the feet): the largest change of the root height after it settles (0.5 s).",
        },
        Case {
            name: "stands_10s_tilt",
            unit: "rad",
            run: stand_tilt,
            description: "The same run: the largest tilt of the base from upright (a fall is ~1.5 rad).",
        },
        Case {
            name: "ground_carries_the_model_mass",
            unit: "kg",
            run: ground_mass,
            description: "Standing still, the vertical contact force on the contact links divided by g, against the model's total mass (±3 %).",
        },
        Case {
            name: "gravity_compensation_holds",
            unit: "rad",
            run: gravity_compensation,
            description: "Bolted to the world, torques from the SDK's RNEA gravity vector for 2 s: the largest joint drift (shows the backend's dynamics match the model's).",
        },
    ];
    // Standing and the weight on the ground mean nothing for a robot bolted to the world.
    let floating = spec.lower_body() != LowerBodyKind::FixedBase;
    cases
        .iter()
        .filter(|c| floating || c.name == "gravity_compensation_holds")
        .map(|c| evaluate(c, &target, &prefix))
        .collect()
}

#[derive(Debug, Clone, Copy)]
struct StandRun {
    height_change: f64,
    tilt: f64,
    ground_mass: f64,
}

/// Runs the robot 10 s at its default pose. A legged robot on flat feet is an inverted pendulum
/// on its ankle servos (H1: 2 × 40 N·m/rad against m g h ≈ 460 N·m/rad), which no simulator can
/// keep up on constant targets; so, as any standing controller does, the SDK's
/// [`AnkleBalance`] sets its ankle torques at the control rate to keep the centre of mass's
/// capture point (the SDK's, from the backend's q and v) over the feet, and its hip yaws to hold
/// the heading. Every other joint keeps its default target. Wheeled robots get constant targets.
fn stand(t: &Target<'_>) -> Result<StandRun, SimError> {
    t.stand.get_or_init(|| run_stand(t)).clone()
}

fn run_stand(t: &Target<'_>) -> Result<StandRun, SimError> {
    let spec = WorldSpec::for_embodiment(t.spec);
    let model = t.spec.model();
    let mut world = t.backend.create_world(&spec)?;
    let defaults = t.spec.default_pose().to_vec();
    let mut targets = JointTargets::new(&defaults);
    world.command(Command::Pd {
        targets: &targets.q,
        feedforward: None,
    })?;
    let legged = t.spec.lower_body() == LowerBodyKind::Legged;
    let mut balance = if legged {
        Some(AnkleBalance::new(t.spec).map_err(|e| SimError::Diverged {
            time: 0.0,
            detail: e.to_string(),
        })?)
    } else {
        None
    };
    let still = ReferenceSample::zeros(model.dof(), t.spec.keypoints().len());
    let decimation = t.spec.rates().decimation();
    let dt = spec.dt;
    let settle = (0.5 / dt).round() as usize;
    let total = (10.0 / dt).round() as usize;
    let mut settled_height = None;
    let (mut height_change, mut tilt) = (0.0f64, 0.0f64);
    let mut ground = 0.0;
    for i in 0..total {
        if let Some(balance) = balance.as_mut().filter(|_| i % decimation == 0) {
            let input = ControlInput {
                time: world.state().time,
                period: decimation as f64 * dt,
                state: world.state(),
                reference: &still,
                preview: &still,
            };
            balance
                .update(&input, &mut targets)
                .map_err(|e| SimError::Diverged {
                    time: input.time,
                    detail: e.to_string(),
                })?;
            world.command(Command::Pd {
                targets: &targets.q,
                feedforward: Some(&targets.feedforward),
            })?;
        }
        world.step()?;
        let s = world.state();
        if i + 1 == settle {
            settled_height = Some(s.base_position[2]);
        }
        if let Some(h) = settled_height {
            height_change = height_change.max((s.base_position[2] - h).abs());
        }
        // Tilt: the angle between the base z axis and the world z axis (projected gravity).
        let g = s.imu.projected_gravity;
        tilt = tilt.max((-g[2]).clamp(-1.0, 1.0).acos());
        if i + 1 == total {
            ground = s.contact_forces.iter().map(|f| f[2]).sum::<f64>() / 9.81;
        }
    }
    Ok(StandRun {
        height_change,
        tilt,
        ground_mass: ground,
    })
}

fn stand_height(t: &Target<'_>) -> (Check, Measured) {
    (
        Check::AtMost { limit: 0.03 },
        stand(t).map(|r| r.height_change),
    )
}

fn stand_tilt(t: &Target<'_>) -> (Check, Measured) {
    // 20°: the robot is up (a fall is ~90°), well inside OmniH2O's tilt termination (|g_xy| > 0.7).
    (Check::AtMost { limit: 0.35 }, stand(t).map(|r| r.tilt))
}

fn ground_mass(t: &Target<'_>) -> (Check, Measured) {
    let mass = t.spec.model().total_mass();
    (
        Check::Within {
            reference: mass,
            tolerance: 0.03 * mass,
        },
        stand(t).map(|r| r.ground_mass),
    )
}

fn gravity_compensation(t: &Target<'_>) -> (Check, Measured) {
    let check = Check::AtMost { limit: 1e-3 };
    let run = || {
        let mut spec = WorldSpec::for_embodiment(t.spec).without_ground();
        spec.contact_links.clear();
        spec.floating_base = false;
        for a in &mut spec.actuators {
            a.kp = 0.0;
            a.kd = 0.0;
            a.torque_limit = f64::INFINITY;
        }
        let model = RobotModel::from_urdf_str(t.spec.urdf(), BaseJoint::Fixed).map_err(|e| {
            SimError::InvalidSpec {
                detail: e.to_string(),
            }
        })?;
        spec.initial_q = t.spec.default_pose().to_vec();
        spec.initial_v = vec![0.0; model.nv()];
        let mut world = t.backend.create_world(&spec)?;
        let mut data = model.data();
        let q0 = spec.initial_q.clone();
        let mut worst = 0.0f64;
        let steps = (2.0 / spec.dt).round() as usize;
        for _ in 0..steps {
            let q = world.state().q.clone();
            let tau = gravity_torques(&model, &mut data, &q)
                .map_err(|e| SimError::Diverged {
                    time: world.state().time,
                    detail: e.to_string(),
                })?
                .clone();
            world.command(Command::Torque(tau.as_slice()))?;
            world.step()?;
            worst = worst.max(
                world
                    .state()
                    .q
                    .iter()
                    .zip(&q0)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max),
            );
        }
        Ok(worst)
    };
    (check, run())
}
