//! The SDK's actuation law in MuJoCo: implicit servos against the explicit law, saturation,
//! feed-forward, gain scales and raw torques. Skipped (with a printed message) when MuJoCo is not
//! available.

mod common;

use common::*;
use signbot_backend_mujoco::MujocoBackend;
use signbot_core::sim::{
    reference::ReferenceBackend, Command, DynamicsParams, PhysicsBackend, World, WorldSpec,
};

/// A 1 kg pendulum 0.5 m long, PD gains `kp`, `kd`, torque limit `limit`, step `dt`.
fn pendulum(kp: f64, kd: f64, limit: f64, dt: f64, pd: &str) -> WorldSpec {
    let mut spec = WorldSpec::from_urdf(&pendulum_urdf(0.5), false)
        .unwrap()
        .with_dt(dt);
    spec.actuators[0].kp = kp;
    spec.actuators[0].kd = kd;
    spec.actuators[0].torque_limit = limit;
    spec.with_option("pd", serde_json::json!(pd))
}

/// The joint trajectory over `t` seconds of a PD step to `target`.
fn step_response(world: &mut dyn World, target: f64, t: f64, dt: f64) -> (Vec<f64>, Vec<f64>) {
    world
        .command(Command::Pd {
            targets: &[target],
            feedforward: None,
        })
        .unwrap();
    let n = (t / dt).round() as usize;
    let (mut q, mut tau) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        world.step().unwrap();
        q.push(world.state().q[0]);
        tau.push(world.state().tau[0]);
    }
    (q, tau)
}

#[test]
fn implicit_servos_give_the_explicit_law_where_it_is_stable() {
    require_mujoco!("implicit_servos_give_the_explicit_law_where_it_is_stable");
    // Kp 100, Kd 5 on a 0.25 kg·m² pendulum (ω ≈ 20 rad/s): the explicit law is stable and
    // accurate at these steps. Unclipped and clipped at 3 N·m (saturating for most of the rise).
    for limit in [f64::INFINITY, 3.0] {
        let mut diffs = Vec::new();
        for dt in [1e-3, 1e-4] {
            let mut implicit = MujocoBackend
                .create_world(&pendulum(100.0, 5.0, limit, dt, "implicit"))
                .unwrap();
            let mut explicit = MujocoBackend
                .create_world(&pendulum(100.0, 5.0, limit, dt, "explicit"))
                .unwrap();
            let mut reference = ReferenceBackend
                .create_world(&pendulum(100.0, 5.0, limit, dt, "explicit"))
                .unwrap();
            let (qi, ti) = step_response(implicit.as_mut(), 1.0, 1.0, dt);
            let (qe, te) = step_response(explicit.as_mut(), 1.0, 1.0, dt);
            let (qr, _) = step_response(reference.as_mut(), 1.0, 1.0, dt);
            // MuJoCo's explicit mode is the SDK's law, integrated as the reference does.
            assert!(
                max_diff(&qe, &qr) < 1e-9,
                "explicit vs reference: {}",
                max_diff(&qe, &qr)
            );
            let d = max_diff(&qi, &qe);
            let dtau = max_diff(&ti, &te);
            println!(
                "limit {limit} N·m, dt {dt} s: max |q_implicit − q_explicit| = {d:.2e} rad, \
                 max |τ_implicit − τ_explicit| = {dtau:.2e} N·m, final q {:.5} / {:.5}",
                qi.last().unwrap(),
                qe.last().unwrap()
            );
            assert!((qi.last().unwrap() - qe.last().unwrap()).abs() < 6.0 * dt);
            if limit.is_finite() {
                let peak = ti.iter().fold(0.0f64, |m, t| m.max(t.abs()));
                assert!(peak <= limit + 1e-12, "clipped: {peak}");
            }
            diffs.push(d);
        }
        // Both are first order in dt: the difference shrinks with the step.
        assert!(diffs[0] < 2e-2, "{diffs:?}");
        assert!(diffs[1] < diffs[0] / 5.0, "converges: {diffs:?}");
    }
}

#[test]
fn stiff_light_servos_are_stable_only_implicitly() {
    require_mujoco!("stiff_light_servos_are_stable_only_implicitly");
    // SignBot's finger gains on a 10 g finger at 5 ms: ω dt ≈ 280.
    let spec = stiff_finger();
    let mut w = MujocoBackend.create_world(&spec).unwrap();
    let (q, _) = step_response(w.as_mut(), 0.5, 0.5, spec.dt);
    println!(
        "stiff finger, implicit: q after 5 ms {:.6}, after 0.5 s {:.6}",
        q[0],
        q[q.len() - 1]
    );
    assert!((q[q.len() - 1] - 0.5).abs() < 1e-3, "{}", q[q.len() - 1]);
    assert!(q.iter().all(|x| x.is_finite() && x.abs() < 1.0));
    // MuJoCo's implicitfast integrator makes only the damping implicit: the same servo diverges.
    let spec = spec.with_option("integrator", serde_json::json!("implicitfast"));
    let mut w = MujocoBackend.create_world(&spec).unwrap();
    w.command(Command::Pd {
        targets: &[0.5],
        feedforward: None,
    })
    .unwrap();
    let err = (0..100).find_map(|_| w.step().err());
    println!("stiff finger, implicitfast: {err:?}");
    assert!(err.is_some());
}

#[test]
fn feedforward_and_gain_scales() {
    require_mujoco!("feedforward_and_gain_scales");
    for pd in ["implicit", "explicit"] {
        let mut spec = pendulum(50.0, 5.0, f64::INFINITY, 1e-3, pd);
        spec.gravity = [0.0; 3];
        let mut w = MujocoBackend.create_world(&spec).unwrap();
        let hold = |w: &mut Box<dyn World>| {
            w.command(Command::Pd {
                targets: &[0.0],
                feedforward: Some(&[1.0]),
            })
            .unwrap();
            for _ in 0..3000 {
                w.step().unwrap();
            }
            (w.state().q[0], w.state().tau[0])
        };
        // Steady state of kp (0 − q) + 1 = 0.
        let (q, tau) = hold(&mut w);
        assert!((q - 1.0 / 50.0).abs() < 1e-6, "{pd}: {q}");
        assert!(tau.abs() < 1e-5, "{pd}: at rest the law gives 0: {tau}");
        let mut params = DynamicsParams::nominal(1, 1.0, [0.0; 3]);
        params.gain_scale = vec![[2.0, 1.0]];
        w.set_dynamics(&params).unwrap();
        let (q, _) = hold(&mut w);
        assert!(
            (q - 1.0 / 100.0).abs() < 1e-6,
            "{pd}: doubled stiffness: {q}"
        );
        // kp scaled to 0: only the feed-forward and the damper remain.
        params.gain_scale = vec![[0.0, 1.0]];
        w.set_dynamics(&params).unwrap();
        w.reset(&[0.0], &[0.0]).unwrap();
        w.command(Command::Pd {
            targets: &[0.0],
            feedforward: Some(&[1.0]),
        })
        .unwrap();
        w.step().unwrap();
        // Explicit: the law at the start of the step (at rest); implicit: at its end.
        let expected_tau = if pd == "explicit" {
            1.0
        } else {
            1.0 - 5.0 * w.state().v[0]
        };
        assert!(
            (w.state().tau[0] - expected_tau).abs() < 1e-12,
            "{pd}: {}",
            w.state().tau[0]
        );
    }
}

#[test]
fn raw_torques_are_clipped_and_reported() {
    require_mujoco!("raw_torques_are_clipped_and_reported");
    for pd in ["implicit", "explicit"] {
        let mut spec = pendulum(100.0, 5.0, 3.0, 1e-3, pd);
        spec.gravity = [0.0; 3];
        let mut w = MujocoBackend.create_world(&spec).unwrap();
        w.command(Command::Torque(&[10.0])).unwrap();
        w.step().unwrap();
        assert_eq!(w.state().tau, vec![3.0], "{pd}");
        // I = 1·0.5² + 1e-4 about the hinge: v = τ dt / I after one step.
        let v = w.state().v[0];
        let expected = 3.0 * 1e-3 / (0.25 + 1e-4);
        assert!((v - expected).abs() < 1e-12, "{pd}: {v} vs {expected}");
        w.command(Command::Torque(&[-1.0])).unwrap();
        w.step().unwrap();
        assert_eq!(w.state().tau, vec![-1.0], "{pd}");
    }
}
