//! The SDK's actuation law in the rapier backend: the implicit PD gives the explicit law's
//! response where that is stable (reference backend, analytic solution), stays stable where it is
//! not, saturates at the torque limit, and reports the torque it applied.

mod common;

use common::*;
use serde_json::json;
use signbot_backend_rapier::RapierBackend;
use signbot_core::sim::{
    reference::ReferenceBackend, Command, DynamicsParams, PhysicsBackend, World, WorldSpec,
};

/// A 1 kg bob `l` m from a hinge about y, no gravity: a rotor of inertia `l² + 1e-4`.
fn rotor(l: f64, kp: f64, kd: f64, limit: f64, dt: f64) -> WorldSpec {
    let mut spec = WorldSpec::from_urdf(&pendulum_urdf(l), false)
        .unwrap()
        .with_dt(dt);
    spec.gravity = [0.0; 3];
    spec.actuators[0].kp = kp;
    spec.actuators[0].kd = kd;
    spec.actuators[0].torque_limit = limit;
    spec
}

/// The continuous PD step response `I θ̈ = kp (θ* − θ) − kd θ̇` from rest at 0 (underdamped).
fn analytic_step(inertia: f64, kp: f64, kd: f64, target: f64, t: f64) -> f64 {
    let w = (kp / inertia).sqrt();
    let zeta = kd / (2.0 * (kp * inertia).sqrt());
    assert!(zeta < 1.0);
    let wd = w * (1.0 - zeta * zeta).sqrt();
    target * (1.0 - (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin()))
}

fn pd(world: &mut dyn World, targets: &[f64], ff: Option<&[f64]>) {
    world
        .command(Command::Pd {
            targets,
            feedforward: ff,
        })
        .unwrap();
}

/// Largest deviation of `q[0]` from `expected(t)` over `n` steps.
fn max_error(world: &mut dyn World, n: usize, expected: impl Fn(f64) -> f64) -> f64 {
    let mut worst: f64 = 0.0;
    for _ in 0..n {
        world.step().unwrap();
        let s = world.state();
        worst = worst.max((s.q[0] - expected(s.time)).abs());
    }
    worst
}

#[test]
fn implicit_pd_step_response_matches_the_analytic_one() {
    let (l, kp, kd, target) = (0.5, 50.0, 2.0, 0.5);
    let inertia = l * l + 1e-4;
    let spec = rotor(l, kp, kd, 1e3, 1e-3);
    let mut world = RapierBackend.create_world(&spec).unwrap();
    pd(&mut *world, &[target], None);
    let err = max_error(&mut *world, 1500, |t| {
        analytic_step(inertia, kp, kd, target, t)
    });
    // dt = 1 ms, ω = 14 rad/s: within 0.5 % of the step over 1.5 s (7 oscillations decayed).
    assert!(
        err < 2.5e-3,
        "max deviation {err} rad from the analytic response"
    );
}

#[test]
fn implicit_pd_matches_the_reference_backends_explicit_law_where_that_is_stable() {
    // At the physics rate of the embodiments (5 ms) and moderate gains (ω dt = 0.07).
    let (l, kp, kd, target) = (0.5, 50.0, 2.0, 0.5);
    let inertia = l * l + 1e-4;
    // At rapier's 4 substeps: the default 2 halve the substeps of the implicit discretization
    // and its deviation from the reference reaches 0.0202 rad (README.md, Actuation).
    let spec = rotor(l, kp, kd, 1e3, 0.005).with_option("solver_iterations", json!(4));
    let mut implicit = RapierBackend.create_world(&spec).unwrap();
    let mut explicit = RapierBackend
        .create_world(&spec.clone().with_option("pd", json!("explicit")))
        .unwrap();
    let mut reference = ReferenceBackend.create_world(&spec).unwrap();
    for w in [&mut implicit, &mut explicit, &mut reference] {
        pd(&mut **w, &[target], None);
    }
    let (mut d_impl, mut d_expl, mut d_ana, mut d_tau): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..300 {
        implicit.step().unwrap();
        explicit.step().unwrap();
        reference.step().unwrap();
        let (a, b, r) = (implicit.state(), explicit.state(), reference.state());
        d_impl = d_impl.max((a.q[0] - r.q[0]).abs());
        d_expl = d_expl.max((b.q[0] - r.q[0]).abs());
        d_ana = d_ana.max((a.q[0] - analytic_step(inertia, kp, kd, target, a.time)).abs());
        // The implicit law's torque is the explicit one evaluated at the end of the step.
        let law = kp * (target - a.q[0]) - kd * a.v[0];
        d_tau = d_tau.max((a.tau[0] - law).abs());
    }
    println!("implicit−reference {d_impl}, explicit−reference {d_expl}, implicit−analytic {d_ana}");
    // Both discretizations are within 4 % of the 0.5 rad step of each other and of the
    // continuous response.
    assert!(d_impl < 0.02, "implicit vs reference: {d_impl} rad");
    assert!(
        d_expl < 0.02,
        "explicit (rapier) vs reference: {d_expl} rad"
    );
    assert!(d_ana < 0.02, "implicit vs analytic: {d_ana} rad");
    assert!(
        d_tau < 1e-4,
        "reported tau is the law at the end of the step: {d_tau}"
    );
}

#[test]
fn stiff_pd_on_a_light_link_is_stable_only_implicitly() {
    // A 10 g finger 2 cm long, Kp 10000, Kd 0 at 5 ms (H1's finger gains): ω dt ≈ 250.
    let urdf = r#"<robot name="finger"><link name="palm"/>
      <joint name="j" type="revolute"><parent link="palm"/><child link="f"/><axis xyz="0 1 0"/>
        <limit lower="-2" upper="2" effort="100" velocity="10"/></joint>
      <link name="f"><inertial><origin xyz="0 0 -0.02"/><mass value="0.01"/>
        <inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;
    let mut spec = WorldSpec::from_urdf(urdf, false).unwrap();
    spec.actuators[0].kp = 10000.0;
    spec.actuators[0].kd = 0.0;
    spec.actuators[0].torque_limit = 100.0;
    let target = 0.8;
    let mut implicit = RapierBackend.create_world(&spec).unwrap();
    pd(&mut *implicit, &[target], None);
    run(&mut *implicit, 40);
    let s = implicit.state();
    assert!(
        (s.q[0] - target).abs() < 1e-3,
        "implicit PD settles: q = {}",
        s.q[0]
    );
    assert!(s.v[0].abs() < 1e-2, "and rests: v = {}", s.v[0]);
    // The explicit law (the reference backend) blows up.
    let mut explicit = ReferenceBackend.create_world(&spec).unwrap();
    pd(&mut *explicit, &[target], None);
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        match explicit.step() {
            Ok(()) => worst = worst.max((explicit.state().q[0] - target).abs()),
            Err(_) => {
                worst = f64::INFINITY;
                break;
            }
        }
    }
    assert!(worst > 1.0, "the explicit law is unstable here ({worst})");
}

#[test]
fn saturated_pd_applies_the_torque_limit_like_the_explicit_law() {
    // Kp 1000 on a 0.25 kg·m² rotor with a 5 N·m limit: a 1 rad step saturates for ~0.4 s.
    // At rapier's 4 substeps: with the default 2 the spring's end-of-step law exceeds the limit
    // in some step, by what the law changes within it (README.md, Actuation).
    let spec = rotor(0.5, 1000.0, 60.0, 5.0, 0.005).with_option("solver_iterations", json!(4));
    let mut implicit = RapierBackend.create_world(&spec).unwrap();
    let mut reference = ReferenceBackend.create_world(&spec).unwrap();
    pd(&mut *implicit, &[1.0], None);
    pd(&mut *reference, &[1.0], None);
    let mut d: f64 = 0.0;
    for i in 0..200 {
        implicit.step().unwrap();
        reference.step().unwrap();
        d = d.max((implicit.state().q[0] - reference.state().q[0]).abs());
        if i < 40 {
            assert_eq!(implicit.state().tau[0], 5.0, "saturated at step {i}");
        }
        assert!(implicit.state().tau[0].abs() <= 5.0);
    }
    assert!(d < 0.03, "implicit vs reference {d} rad");
    assert!((implicit.state().q[0] - 1.0).abs() < 0.01);
}

#[test]
fn feedforward_raw_torques_and_gain_scales() {
    // Feed-forward shifts the PD equilibrium by ff / (s_p kp).
    let spec = rotor(0.5, 50.0, 5.0, 1e3, 0.005);
    let mut world = RapierBackend.create_world(&spec).unwrap();
    pd(&mut *world, &[0.3], Some(&[2.0]));
    run(&mut *world, 600);
    let q = world.state().q[0];
    assert!((q - (0.3 + 2.0 / 50.0)).abs() < 1e-4, "equilibrium {q}");
    assert!((world.state().tau[0] - 0.0).abs() < 1e-3);
    let mut params = DynamicsParams::nominal(1, 1.0, [0.0; 3]);
    params.gain_scale = vec![[2.0, 1.0]];
    world.set_dynamics(&params).unwrap();
    run(&mut *world, 600);
    let q = world.state().q[0];
    assert!(
        (q - (0.3 + 2.0 / 100.0)).abs() < 1e-4,
        "with kp doubled {q}"
    );

    // A pure feed-forward (no gains) is an explicit torque; raw torques are clipped. At rapier's
    // 4 substeps, whose semi-implicit Euler overshoots θ by 1 / (4 · 300) < 1e-3 (the default 2:
    // 1.7e-3).
    let spec = rotor(0.5, 0.0, 0.0, 3.0, 0.001).with_option("solver_iterations", json!(4));
    let mut world = RapierBackend.create_world(&spec).unwrap();
    let mut reference = ReferenceBackend.create_world(&spec).unwrap();
    world.command(Command::Torque(&[10.0])).unwrap();
    reference.command(Command::Torque(&[10.0])).unwrap();
    run(&mut *world, 300);
    run(&mut *reference, 300);
    assert_eq!(world.state().tau, vec![3.0]);
    // θ = τ t² / 2I = 3 · 0.09 / (2 · 0.2501); semi-implicit Euler (the reference) overshoots it
    // by (n + 1) / n.
    let (a, r) = (world.state().q[0], reference.state().q[0]);
    let exact = 3.0 * 0.09 / (2.0 * 0.2501);
    assert!((a - exact).abs() < 1e-3 * exact, "rapier {a} vs {exact}");
    assert!((a - r).abs() < 5e-3 * r, "rapier {a} vs reference {r}");
}

#[test]
fn prismatic_joints_are_driven_like_revolute_ones() {
    let urdf = r#"<robot name="slider"><link name="rail"/>
      <joint name="s" type="prismatic"><origin rpy="0 0.3 0"/><parent link="rail"/><child link="cart"/>
        <axis xyz="1 0 0"/><limit lower="-5" upper="5" effort="1000" velocity="10"/></joint>
      <link name="cart"><inertial><origin xyz="0 0.1 0"/><mass value="2"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="h" type="continuous"><origin xyz="0.1 0 0"/><parent link="cart"/><child link="pole"/>
        <axis xyz="0 1 0"/></joint>
      <link name="pole"><inertial><origin xyz="0 0 0.3"/><mass value="0.5"/>
        <inertia ixx="0.004" iyy="0.004" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;
    let mut spec = WorldSpec::from_urdf(urdf, false).unwrap().with_dt(1e-3);
    spec.initial_q = vec![0.2, 0.3];
    let mut rapier = RapierBackend.create_world(&spec).unwrap();
    let mut reference = ReferenceBackend.create_world(&spec).unwrap();
    for w in [&mut rapier, &mut reference] {
        w.command(Command::Torque(&[5.0, -0.2])).unwrap();
        run(&mut **w, 300);
    }
    let (a, r) = (rapier.state(), reference.state());
    for i in 0..2 {
        assert!(
            (a.q[i] - r.q[i]).abs() < 2e-3,
            "q[{i}]: rapier {} vs reference {}",
            a.q[i],
            r.q[i]
        );
    }
}

#[test]
fn urdf_joint_damping_and_friction_act() {
    let urdf = |dynamics: &str| {
        format!(
            r#"<robot name="p"><link name="base"/>
          <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/>{dynamics}</joint>
          <link name="bob"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
            <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#
        )
    };
    let swing = |dynamics: &str| {
        let mut spec = WorldSpec::from_urdf(&urdf(dynamics), false).unwrap();
        spec.initial_q[0] = 0.5;
        let mut world = RapierBackend.create_world(&spec).unwrap();
        run(&mut *world, 400);
        world.state().q[0].abs() + world.state().v[0].abs()
    };
    let free = swing("");
    let damped = swing(r#"<dynamics damping="0.5"/>"#);
    // Dry friction above gravity's 4.9 · sin(0.5) ≈ 2.3 N·m holds the bob where it starts.
    let stuck = swing(r#"<dynamics friction="3"/>"#);
    assert!(damped < 0.5 * free, "damping: {damped} vs {free}");
    assert!((stuck - 0.5).abs() < 1e-3, "dry friction holds it: {stuck}");
}
