//! The robot-independent physical cases.

use std::f64::consts::PI;

use signbot::sim::reference::ReferenceBackend;
use signbot::sim::{Command, PhysicsBackend, SimError, World, WorldSpec};

use crate::models::*;
use crate::{Case, Check, Measured};

const G: f64 = 9.81;

type B = dyn PhysicsBackend;

pub(crate) static PHYSICS_CASES: &[Case<B>] = &[
    Case { name: "free_fall", unit: "m", run: free_fall,
        description: "A box falls 0.5 s from rest in free space: height against z0 − g t²/2 (tolerance g·dt·t, any first-order integrator)." },
    Case { name: "pendulum_period_small", unit: "s", run: pendulum_small_analytic,
        description: "Period of a 1 m pendulum released at 0.05 rad against 2π√(I/mgL)(1 + θ0²/16)." },
    Case { name: "pendulum_period_small_vs_aba", unit: "s", run: pendulum_small_aba,
        description: "The same period against the SDK's ABA integrated at dt = 0.1 ms." },
    Case { name: "pendulum_period_large", unit: "s", run: pendulum_large_analytic,
        description: "Period at a 90° release against the exact elliptic-integral period 4√(I/mgL)·K(sin 45°)." },
    Case { name: "pendulum_period_large_vs_aba", unit: "s", run: pendulum_large_aba,
        description: "The same large-amplitude period against the SDK's ABA integrated at dt = 0.1 ms." },
    Case { name: "double_pendulum_vs_aba", unit: "rad", run: double_pendulum,
        description: "A double pendulum released at (0.6, −0.4) rad: largest joint-angle difference over 0.5 s from the SDK's ABA at dt = 0.1 ms." },
    Case { name: "pd_step_response", unit: "rad", run: pd_step,
        description: "PD step of 0.2 rad without gravity (ωn 10 rad/s, ζ 0.5): largest error over 1 s against the analytic second-order response." },
    Case { name: "joint_limit_holds", unit: "rad", run: joint_limit,
        description: "A 5 N·m torque drives a pendulum into its 0.5 rad limit for 2 s: the largest angle reached." },
    Case { name: "effort_clip_holds", unit: "N·m", run: effort_clip,
        description: "A PD command asking for 1000 N·m on a joint limited to 2 N·m: the largest applied torque." },
    Case { name: "slope_below_friction_stays", unit: "m", run: slope_stays,
        description: "A box on a 16.7° slope (tan θ = 0.3) with μ = 0.5 for 1 s: how far it slides (gravity tilted, ground flat)." },
    Case { name: "slope_above_friction_slides", unit: "m", run: slope_slides,
        description: "A box on a 35° slope (tan θ = 0.7) with μ = 0.5 for 1 s: distance against g(sin θ − μ cos θ)t²/2." },
    Case { name: "resting_contact_penetration", unit: "m", run: resting_penetration,
        description: "A box rests on the ground for 2 s: how deep it sinks." },
    Case { name: "resting_contact_drift", unit: "m", run: resting_drift,
        description: "A box rests on the ground for 2 s: how far it drifts sideways." },
    Case { name: "no_bounce", unit: "m", run: no_bounce,
        description: "A box dropped from 0.4 m with restitution 0: the largest rebound above its resting height after the first contact." },
    Case { name: "imu_at_rest", unit: "m/s²", run: imu_at_rest,
        description: "A box at rest on the ground: the IMU's vertical specific force against +g (base frame, z up)." },
    Case { name: "projected_gravity_tilted", unit: "-", run: projected_gravity_tilted,
        description: "A box rolled 30° in free space: largest error of the projected gravity against Rᵀ(0, 0, −1)." },
    Case { name: "imu_free_fall", unit: "m/s²", run: imu_free_fall,
        description: "A tilted box in free fall: the magnitude of the IMU's specific force (zero in free fall)." },
    Case { name: "push_direction", unit: "m", run: push_direction,
        description: "A box on frictionless ground pushed by +1 m/s along x: x displacement after 0.2 s against 0.2 m (y must stay 0)." },
    Case { name: "reset_restores_state", unit: "-", run: reset_restores,
        description: "After 100 steps and a reset to the initial state, the largest difference from the state right after creation (must be 0)." },
    Case { name: "determinism_bitwise", unit: "-", run: determinism,
        description: "Two worlds, the same spec and 500 identical commands: the largest state difference (must be exactly 0)." },
    Case { name: "nan_command_is_an_error", unit: "-", run: nan_command,
        description: "A NaN torque is refused with an error and the state stays finite (1 = refused and finite)." },
    Case { name: "kinematic_joints_follow_targets", unit: "rad", run: kinematic_follow,
        description: "An arm with a two-finger hand, the fingers driven kinematically (WorldSpec::kinematic_joints): finger targets sweeping past the joint limits for 1 s, the largest difference of the reported finger positions from their targets clamped to the limits, after the sizes and order of q, v, tau are checked to be the full model's (must be 0)." },
    Case { name: "kinematic_joints_link_poses", unit: "m", run: kinematic_link_poses,
        description: "The same run: the largest distance of any link's reported pose (the fingers' and the mimicked tip's) from the full model's forward kinematics at the reported q." },
    Case { name: "kinematic_joints_gravity_compensation", unit: "rad", run: kinematic_gravity,
        description: "The arm with kinematic fingers, bolted, held 2 s by the full model's RNEA gravity torques: the largest drift of the simulated joints (the fingers' mass lumped into the hand at their rest pose weighs on both shoulder axes as in the full model)." },
    Case { name: "kinematic_joints_ground_carries_mass", unit: "kg", run: kinematic_ground_mass,
        description: "A box carrying a 0.5 kg flap on a kinematic hinge, resting 1 s on the ground: the vertical contact force divided by g against the full model's mass (±1 %)." },
];

fn steps(world: &mut dyn World, n: usize) -> Result<(), SimError> {
    for _ in 0..n {
        world.step()?;
    }
    Ok(())
}

fn free_fall(b: &B) -> (Check, Measured) {
    let dt = 0.005;
    let t = 0.5;
    let check = Check::Within {
        reference: 10.0 - 0.5 * G * t * t,
        tolerance: G * dt * t,
    };
    let run = || {
        let mut s = spec(&box_urdf(), true, dt, None);
        s.initial_q[2] = 10.0;
        let mut w = b.create_world(&s)?;
        steps(w.as_mut(), (t / dt).round() as usize)?;
        Ok(w.state().base_position[2])
    };
    (check, run())
}

/// Time between the first two upward zero crossings of the hinge angle (linear interpolation).
fn period(b: &B, theta0: f64, dt: f64) -> Measured {
    let mut s = spec(&pendulum_urdf(None), false, dt, None);
    s.initial_q[0] = theta0;
    let mut w = b.create_world(&s)?;
    let mut crossings = Vec::new();
    let (mut last_q, mut last_t) = (w.state().q[0], w.state().time);
    while crossings.len() < 2 {
        w.step()?;
        let (q, t) = (w.state().q[0], w.state().time);
        if last_q < 0.0 && q >= 0.0 {
            crossings.push(last_t + (t - last_t) * (-last_q) / (q - last_q));
        }
        (last_q, last_t) = (q, t);
        if t > 20.0 {
            return Err(SimError::Backend {
                backend: "suite".into(),
                message: "the pendulum does not swing".into(),
            });
        }
    }
    Ok(crossings[1] - crossings[0])
}

fn small_period_analytic() -> f64 {
    let theta0: f64 = 0.05;
    2.0 * PI
        * (pendulum_inertia() / (PENDULUM_MASS * G * PENDULUM_LENGTH)).sqrt()
        * (1.0 + theta0 * theta0 / 16.0)
}

/// Complete elliptic integral of the first kind K(k) by the arithmetic-geometric mean.
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut g) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..30 {
        (a, g) = ((a + g) / 2.0, (a * g).sqrt());
    }
    PI / (2.0 * a)
}

fn large_period_analytic() -> f64 {
    4.0 * (pendulum_inertia() / (PENDULUM_MASS * G * PENDULUM_LENGTH)).sqrt()
        * elliptic_k((PI / 4.0).sin())
}

fn pendulum_small_analytic(b: &B) -> (Check, Measured) {
    let reference = small_period_analytic();
    (
        Check::Within {
            reference,
            tolerance: 0.01 * reference,
        },
        period(b, 0.05, 0.001),
    )
}

fn pendulum_small_aba(b: &B) -> (Check, Measured) {
    match period(&ReferenceBackend, 0.05, 1e-4) {
        Ok(reference) => (
            Check::Within {
                reference,
                tolerance: 0.01 * reference,
            },
            period(b, 0.05, 0.001),
        ),
        Err(e) => (Check::AtMost { limit: 0.0 }, Err(e)),
    }
}

fn pendulum_large_analytic(b: &B) -> (Check, Measured) {
    let reference = large_period_analytic();
    (
        Check::Within {
            reference,
            tolerance: 0.01 * reference,
        },
        period(b, PI / 2.0, 0.001),
    )
}

fn pendulum_large_aba(b: &B) -> (Check, Measured) {
    match period(&ReferenceBackend, PI / 2.0, 1e-4) {
        Ok(reference) => (
            Check::Within {
                reference,
                tolerance: 0.01 * reference,
            },
            period(b, PI / 2.0, 0.001),
        ),
        Err(e) => (Check::AtMost { limit: 0.0 }, Err(e)),
    }
}

/// Joint angles every 10 ms over 0.5 s.
fn double_pendulum_trace(b: &B, dt: f64) -> Result<Vec<[f64; 2]>, SimError> {
    let mut s = spec(&double_pendulum_urdf(), false, dt, None);
    s.initial_q = vec![0.6, -0.4];
    let mut w = b.create_world(&s)?;
    let every = (0.01 / dt).round() as usize;
    let mut out = Vec::new();
    for _ in 0..50 {
        steps(w.as_mut(), every)?;
        out.push([w.state().q[0], w.state().q[1]]);
    }
    Ok(out)
}

fn double_pendulum(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 0.02 };
    let run = || {
        let reference = double_pendulum_trace(&ReferenceBackend, 1e-4)?;
        let measured = double_pendulum_trace(b, 0.001)?;
        Ok(reference
            .iter()
            .zip(&measured)
            .flat_map(|(r, m)| [(r[0] - m[0]).abs(), (r[1] - m[1]).abs()])
            .fold(0.0, f64::max))
    };
    (check, run())
}

fn pd_step(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 0.01 };
    let run = || {
        let inertia = pendulum_inertia();
        let (wn, zeta, target) = (10.0f64, 0.5f64, 0.2f64);
        let mut s = spec(&pendulum_urdf(None), false, 0.001, None);
        s.gravity = [0.0; 3];
        s.actuators[0].kp = wn * wn * inertia;
        s.actuators[0].kd = 2.0 * zeta * wn * inertia;
        s.actuators[0].torque_limit = f64::INFINITY;
        let mut w = b.create_world(&s)?;
        w.command(Command::Pd {
            targets: &[target],
            feedforward: None,
        })?;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let mut worst = 0.0f64;
        for _ in 0..1000 {
            w.step()?;
            let t = w.state().time;
            let analytic = target
                * (1.0
                    - (-zeta * wn * t).exp()
                        * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
            worst = worst.max((w.state().q[0] - analytic).abs());
        }
        Ok(worst)
    };
    (check, run())
}

fn joint_limit(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 0.5 + 0.02 };
    let run = || {
        let mut s = spec(&pendulum_urdf(Some(0.5)), false, 0.005, None);
        s.gravity = [0.0; 3];
        s.initial_q[0] = 0.3;
        let mut w = b.create_world(&s)?;
        w.command(Command::Torque(&[5.0]))?;
        let mut worst = f64::NEG_INFINITY;
        for _ in 0..400 {
            w.step()?;
            worst = worst.max(w.state().q[0]);
        }
        Ok(worst)
    };
    (check, run())
}

fn effort_clip(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 2.0 + 1e-9 };
    let run = || {
        let mut s = spec(&pendulum_urdf(None), false, 0.005, None);
        s.actuators[0] = signbot::sim::Actuator {
            kp: 1000.0,
            kd: 0.0,
            torque_limit: 2.0,
        };
        let mut w = b.create_world(&s)?;
        w.command(Command::Pd {
            targets: &[1.0],
            feedforward: None,
        })?;
        let mut worst = 0.0f64;
        for _ in 0..50 {
            w.step()?;
            worst = worst.max(w.state().tau[0].abs());
        }
        // The clip must bind: an applied torque below the limit means the PD law was not applied.
        if worst < 2.0 - 1e-6 {
            return Err(SimError::Backend {
                backend: "suite".into(),
                message: format!("the applied torque never reached the 2 N·m limit (max {worst})"),
            });
        }
        Ok(worst)
    };
    (check, run())
}

/// Box on the ground with gravity tilted by θ about y (as on a slope): distance moved in 1 s.
fn slide(b: &B, tan_theta: f64, mu: f64) -> Measured {
    let theta = tan_theta.atan();
    let mut s = box_on_ground(mu);
    s.gravity = [G * theta.sin(), 0.0, -G * theta.cos()];
    let mut w = b.create_world(&s)?;
    let x0 = w.state().base_position;
    steps(w.as_mut(), 200)?;
    let x1 = w.state().base_position;
    Ok(((x1[0] - x0[0]).powi(2) + (x1[1] - x0[1]).powi(2)).sqrt())
}

fn slope_stays(b: &B) -> (Check, Measured) {
    (Check::AtMost { limit: 0.01 }, slide(b, 0.3, 0.5))
}

fn slope_slides(b: &B) -> (Check, Measured) {
    let theta = 0.7f64.atan();
    let reference = 0.5 * G * (theta.sin() - 0.5 * theta.cos());
    (
        Check::Within {
            reference,
            tolerance: 0.25 * reference,
        },
        slide(b, 0.7, 0.5),
    )
}

fn rest(b: &B) -> Result<(f64, f64), SimError> {
    let s = box_on_ground(1.0);
    let mut w = b.create_world(&s)?;
    let p0 = w.state().base_position;
    steps(w.as_mut(), 400)?;
    let p = w.state().base_position;
    Ok((
        BOX_SIDE / 2.0 - p[2],
        ((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2)).sqrt(),
    ))
}

fn resting_penetration(b: &B) -> (Check, Measured) {
    (Check::AtMost { limit: 0.005 }, rest(b).map(|r| r.0))
}

fn resting_drift(b: &B) -> (Check, Measured) {
    (Check::AtMost { limit: 0.002 }, rest(b).map(|r| r.1))
}

fn no_bounce(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 0.01 };
    let run = || {
        let mut s = box_on_ground(1.0);
        s.initial_q[2] = BOX_SIDE / 2.0 + 0.4;
        let mut w = b.create_world(&s)?;
        let mut touched = false;
        let mut highest = f64::NEG_INFINITY;
        for _ in 0..600 {
            w.step()?;
            let z = w.state().base_position[2];
            if !touched && z <= BOX_SIDE / 2.0 + 0.005 {
                touched = true;
            }
            if touched {
                highest = highest.max(z - BOX_SIDE / 2.0);
            }
        }
        if !touched {
            return Err(SimError::Backend {
                backend: "suite".into(),
                message: "the box never reached the ground".into(),
            });
        }
        Ok(highest)
    };
    (check, run())
}

fn imu_at_rest(b: &B) -> (Check, Measured) {
    let check = Check::Within {
        reference: G,
        tolerance: 0.3,
    };
    let run = || {
        let mut w = b.create_world(&box_on_ground(1.0))?;
        steps(w.as_mut(), 200)?;
        Ok(w.state().imu.linear_acceleration[2])
    };
    (check, run())
}

fn tilted_box(b: &B) -> Result<Box<dyn World>, SimError> {
    let mut s = spec(&box_urdf(), true, 0.005, None);
    let half = (PI / 6.0) / 2.0; // roll 30° about x
    s.initial_q[2] = 5.0;
    s.initial_q[3..7].copy_from_slice(&[half.sin(), 0.0, 0.0, half.cos()]);
    b.create_world(&s)
}

fn projected_gravity_tilted(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 1e-6 };
    let run = || {
        let mut w = tilted_box(b)?;
        w.step()?;
        let g = w.state().imu.projected_gravity;
        // Rᵀ (0, 0, −1) for R = Rx(30°): (0, −sin 30°, −cos 30°).
        let expected = [0.0, -(PI / 6.0).sin(), -(PI / 6.0).cos()];
        Ok((0..3)
            .map(|k| (g[k] - expected[k]).abs())
            .fold(0.0, f64::max))
    };
    (check, run())
}

fn imu_free_fall(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 0.05 };
    let run = || {
        let mut w = tilted_box(b)?;
        steps(w.as_mut(), 20)?;
        let a = w.state().imu.linear_acceleration;
        Ok((a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
    };
    (check, run())
}

fn push_direction(b: &B) -> (Check, Measured) {
    let check = Check::Within {
        reference: 0.2,
        tolerance: 0.02,
    };
    let run = || {
        let mut w = b.create_world(&box_on_ground(0.0))?;
        steps(w.as_mut(), 20)?;
        let p0 = w.state().base_position;
        w.push([1.0, 0.0, 0.0])?;
        steps(w.as_mut(), 40)?;
        let p = w.state().base_position;
        if (p[1] - p0[1]).abs() > 1e-3 {
            return Err(SimError::Backend {
                backend: "suite".into(),
                message: format!("pushed along x, moved {} m along y", p[1] - p0[1]),
            });
        }
        Ok(p[0] - p0[0])
    };
    (check, run())
}

fn state_difference(a: &signbot::sim::RobotState, b: &signbot::sim::RobotState) -> f64 {
    let d = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    [
        d(&a.q, &b.q),
        d(&a.v, &b.v),
        d(&a.tau, &b.tau),
        d(&a.base_position, &b.base_position),
        d(&a.base_orientation_xyzw, &b.base_orientation_xyzw),
        d(&a.base_linear_velocity, &b.base_linear_velocity),
        (a.time - b.time).abs(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

fn arm_spec() -> WorldSpec {
    let mut s = spec(&double_pendulum_urdf(), false, 0.005, None);
    s.initial_q = vec![0.3, -0.2];
    for a in &mut s.actuators {
        a.kp = 20.0;
        a.kd = 1.0;
    }
    s
}

fn reset_restores(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 0.0 };
    let run = || {
        let s = arm_spec();
        let mut w = b.create_world(&s)?;
        let initial = w.state().clone();
        w.command(Command::Pd {
            targets: &[1.0, 0.5],
            feedforward: None,
        })?;
        steps(w.as_mut(), 100)?;
        w.reset(&s.initial_q, &s.initial_v)?;
        Ok(state_difference(&initial, w.state()))
    };
    (check, run())
}

fn determinism(b: &B) -> (Check, Measured) {
    let check = Check::AtMost { limit: 0.0 };
    let run = || {
        let s = arm_spec();
        let mut worlds = [b.create_world(&s)?, b.create_world(&s)?];
        let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut worst = 0.0f64;
        for _ in 0..500 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            let targets = [u - 0.5, 0.5 - u];
            for w in &mut worlds {
                w.command(Command::Pd {
                    targets: &targets,
                    feedforward: None,
                })?;
                w.step()?;
            }
            worst = worst.max(state_difference(worlds[0].state(), worlds[1].state()));
        }
        Ok(worst)
    };
    (check, run())
}

fn nan_command(b: &B) -> (Check, Measured) {
    let check = Check::Within {
        reference: 1.0,
        tolerance: 0.0,
    };
    let run = || {
        let mut w = b.create_world(&arm_spec())?;
        let refused = w.command(Command::Torque(&[f64::NAN, 0.0])).is_err();
        w.step()?;
        let finite = w
            .state()
            .q
            .iter()
            .chain(&w.state().v)
            .all(|x| x.is_finite());
        Ok(if refused && finite { 1.0 } else { 0.0 })
    };
    (check, run())
}

/// The kinematic finger targets at step `i` of the sweep: past both limits of `finger_a`
/// (−0.2, 1.5) and `finger_b`.
fn finger_targets(i: usize) -> [f64; 2] {
    let t = i as f64 * 0.005;
    [
        0.65 + 1.2 * (2.0 * PI * t).sin(),
        0.65 - 1.2 * (3.0 * PI * t).cos(),
    ]
}

/// The fingers' run: (largest finger error, largest link-pose error), the sizes checked.
fn kinematic_run(b: &B) -> Result<(f64, f64), SimError> {
    use signbot::kinematics::{forward_kinematics, link_pose};
    use signbot::model::{BaseJoint, RobotModel};
    use signbot::sim::Pose;
    let s = kinematic_hand();
    let model = RobotModel::from_urdf_str(&s.urdf, BaseJoint::Fixed).map_err(|e| {
        SimError::InvalidSpec {
            detail: e.to_string(),
        }
    })?;
    let mut w = b.create_world(&s)?;
    let dims = w.dims();
    let sizes = |st: &signbot::sim::RobotState| (st.q.len(), st.v.len(), st.tau.len());
    if (dims.nq, dims.nv, dims.dof, dims.links) != (4, 4, 4, model.links().len())
        || sizes(w.state()) != (4, 4, 4)
        || w.state().q != s.initial_q
    {
        return Err(SimError::Backend {
            backend: "suite".into(),
            message: format!(
                "the world shows {dims:?} and q {:?}, not the full model's sizes and initial q",
                w.state().q
            ),
        });
    }
    let mut data = model.data();
    let mut poses = vec![
        Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        };
        model.links().len()
    ];
    let (mut q_error, mut pose_error) = (0.0f64, 0.0f64);
    let limits = [(-0.2, 1.5), (-0.2, 1.5)];
    for i in 0..200 {
        let f = finger_targets(i);
        let targets = [0.6 + 0.3 * (i as f64 * 0.01).sin(), -0.4, f[0], f[1]];
        w.command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })?;
        w.step()?;
        let st = w.state();
        for k in 0..2 {
            let expected = f[k].clamp(limits[k].0, limits[k].1);
            q_error = q_error.max((st.q[2 + k] - expected).abs());
        }
        w.link_poses(&mut poses)?;
        forward_kinematics(&model, &mut data, &st.q).map_err(|e| SimError::Backend {
            backend: "suite".into(),
            message: e.to_string(),
        })?;
        for (l, p) in poses.iter().enumerate() {
            let x = link_pose(&model, &data, l).translation;
            let d = (0..3).map(|c| (p.position[c] - x[c]).powi(2)).sum::<f64>();
            pose_error = pose_error.max(d.sqrt());
        }
    }
    Ok((q_error, pose_error))
}

fn kinematic_follow(b: &B) -> (Check, Measured) {
    (Check::AtMost { limit: 0.0 }, kinematic_run(b).map(|r| r.0))
}

fn kinematic_link_poses(b: &B) -> (Check, Measured) {
    // The simulated arm's own poses are the backend's (its integration error is in the other
    // cases); what is checked is that the fingers ride on the hand where the model puts them.
    (Check::AtMost { limit: 1e-9 }, kinematic_run(b).map(|r| r.1))
}

fn kinematic_gravity(b: &B) -> (Check, Measured) {
    use signbot::dynamics::gravity_torques;
    use signbot::model::{BaseJoint, RobotModel};
    let check = Check::AtMost { limit: 1e-3 };
    let run = || {
        let mut s = kinematic_hand();
        for a in &mut s.actuators {
            a.torque_limit = f64::INFINITY;
        }
        let model = RobotModel::from_urdf_str(&s.urdf, BaseJoint::Fixed).map_err(|e| {
            SimError::InvalidSpec {
                detail: e.to_string(),
            }
        })?;
        let mut data = model.data();
        let mut w = b.create_world(&s)?;
        let q0 = s.initial_q.clone();
        let mut worst = 0.0f64;
        for _ in 0..400 {
            let q = w.state().q.clone();
            let tau = gravity_torques(&model, &mut data, &q)
                .map_err(|e| SimError::Backend {
                    backend: "suite".into(),
                    message: e.to_string(),
                })?
                .clone();
            w.command(Command::Torque(tau.as_slice()))?;
            w.step()?;
            worst = worst.max(
                w.state().q[..2]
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

fn kinematic_ground_mass(b: &B) -> (Check, Measured) {
    let mass = BOX_MASS + 0.5;
    let check = Check::Within {
        reference: mass,
        tolerance: 0.01 * mass,
    };
    let run = || {
        let mut s = box_with_kinematic_flap();
        s.contact_links = vec!["box".into()];
        let mut w = b.create_world(&s)?;
        steps(w.as_mut(), 200)?;
        Ok(w.state().contact_forces.iter().map(|f| f[2]).sum::<f64>() / G)
    };
    (check, run())
}
