//! The wheeled MPC on W1 in both physics backends, under the decoupled controller with a
//! test-only arm tracker: step responses (0.3 m forward, a 90° turn), pushes, holding still
//! while the arms sign, facing a person, and a safe stop when the state goes bad mid-drive.
//! Every test checks the hard limits at every tick: commanded wheel speed ≤ 16 rad/s (URDF) and
//! commanded change ≤ α_max·T = 6 rad/s² · 0.02 s (to 1e-9); measured wheel speed ≤ 16 rad/s at
//! every physics step; measured wheel acceleration over 0.1 s windows ≤ 15 α_max. That last
//! tolerance is wide on purpose, and the figure is printed: while the base accelerates it pitches
//! onto a caster (the pitch moment M a h has nowhere else to go on two wheels), and W1's casters
//! are *sliding* spheres with the ground's μ = 1 (no caster DoF in the URDF, no per-link friction
//! in a `WorldSpec`), so the loaded caster drags and releases: stick-slip that jerks the measured
//! wheel rate by up to ~1–2 rad/s within a tick (measured 28–82 rad/s² over 0.1 s while driving
//! or turning; about α_max or less while holding or after a push). A rolling caster would not.
//!
//! MuJoCo tests need `--features signbot-backend-mujoco/mujoco` (and the MUJOCO_* environment);
//! without it they print why and pass, unless SIGNBOT_REQUIRE_MUJOCO is set.

mod common;

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use common::*;

const SPEED_LIMIT: f64 = 16.0;
const ACCEL_LIMIT: f64 = 6.0;

/// Every limit check of the module header; prints the figures.
fn limits(rig: &Rig, what: &str) {
    let (cmd, cmd_acc, meas, _) = rig.check_limits(SPEED_LIMIT, ACCEL_LIMIT);
    let meas_acc = rig.measured_accel(5);
    let (med, max) = rig.solve_times();
    println!(
        "{} {what}: max |ω_cmd| {cmd:.2} rad/s, max |Δω_cmd|/T {cmd_acc:.3} rad/s², max measured \
         |ω| {meas:.2} rad/s, max measured accel (0.1 s) {meas_acc:.1} rad/s², solve median \
         {:.0} µs max {:.0} µs, fallbacks {}",
        rig.backend.name(),
        med * 1e6,
        max * 1e6,
        rig.fallbacks()
    );
    assert!(meas <= SPEED_LIMIT, "measured {meas} rad/s");
    assert!(
        meas_acc <= 15.0 * ACCEL_LIMIT,
        "measured acceleration {meas_acc} rad/s²"
    );
}

macro_rules! on_both_backends {
    ($($name:ident),* $(,)?) => {$(
        mod $name {
            use super::*;
            #[test]
            fn rapier() {
                super::$name(Backend::Rapier);
            }
            #[test]
            fn mujoco() {
                super::$name(Backend::Mujoco);
            }
        }
    )*};
}

on_both_backends!(
    step_forward_0p3_m,
    step_turn_90_deg,
    push_forward_0p3_m_per_s,
    push_sideways_0p3_m_per_s,
    holds_10_s_while_the_arms_sign,
    faces_the_person_it_talks_to,
    safe_stop_when_the_state_goes_bad_mid_drive,
);

fn step_forward_0p3_m(b: Backend) {
    let e = w1();
    let Some(mut rig) = Rig::mpc(b, "step_forward_0p3_m", still(&e, 10.0), |_| {}) else {
        return;
    };
    rig.run(0.5);
    rig.handle().set_goal_pose(0.3, 0.0, 0.0);
    rig.run(5.0);
    let p = rig.pose();
    let peak = rig.log.iter().map(|t| t.pose[0]).fold(f64::MIN, f64::max);
    let settle = rig
        .log
        .iter()
        .rposition(|t| (t.pose[0] - 0.3).hypot(t.pose[1]) > 0.01)
        .map_or(0.0, |i| rig.log[i + 1].time - 0.5);
    println!(
        "{} 0.3 m step: final ({:.4}, {:.4}) m, yaw {:.2}°, overshoot {:.1} mm, within 1 cm after \
         {settle:.2} s",
        b.name(),
        p[0],
        p[1],
        p[2].to_degrees(),
        (peak - 0.3) * 1e3
    );
    limits(&rig, "0.3 m step");
    assert!((p[0] - 0.3).hypot(p[1]) < 0.01, "{p:?}");
    assert!(p[2].abs() < 1f64.to_radians(), "{p:?}");
    assert!(peak - 0.3 < 0.02, "overshoot {peak}");
    assert!(settle < 3.0, "settled after {settle} s");
    assert_eq!(rig.fallbacks(), 0);
}

fn step_turn_90_deg(b: Backend) {
    let e = w1();
    let Some(mut rig) = Rig::mpc(b, "step_turn_90_deg", still(&e, 10.0), |_| {}) else {
        return;
    };
    rig.run(0.5);
    rig.handle().face_heading(FRAC_PI_2);
    rig.run(5.0);
    let p = rig.pose();
    let drift = rig
        .log
        .iter()
        .map(|t| t.pose[0].hypot(t.pose[1]))
        .fold(0.0, f64::max);
    let settle = rig
        .log
        .iter()
        .rposition(|t| (t.pose[2] - FRAC_PI_2).abs() > 2f64.to_radians())
        .map_or(0.0, |i| rig.log[i + 1].time - 0.5);
    let overshoot = rig.log.iter().map(|t| t.pose[2]).fold(f64::MIN, f64::max) - FRAC_PI_2;
    println!(
        "{} 90° turn: final yaw {:.2}°, overshoot {:.2}°, within 2° after {settle:.2} s, max drift \
         {:.1} mm",
        b.name(),
        p[2].to_degrees(),
        overshoot.to_degrees(),
        drift * 1e3
    );
    limits(&rig, "90° turn");
    assert!((p[2] - FRAC_PI_2).abs() < 1f64.to_radians(), "{p:?}");
    assert!(drift < 0.02, "drift {drift} m");
    assert!(settle < 3.0, "settled after {settle} s");
    assert_eq!(rig.fallbacks(), 0);
}

fn push(b: Backend, test: &str, delta: [f64; 3]) {
    let e = w1();
    let Some(mut rig) = Rig::mpc(b, test, still(&e, 10.0), |_| {}) else {
        return;
    };
    rig.run(1.0);
    rig.world.push(delta).expect("push");
    let n0 = rig.log.len();
    rig.run(4.0);
    let after = &rig.log[n0..];
    let excursion = after
        .iter()
        .map(|t| t.pose[0].hypot(t.pose[1]))
        .fold(0.0, f64::max);
    let yaw = after.iter().map(|t| t.pose[2].abs()).fold(0.0, f64::max);
    let p = rig.pose();
    let back = rig
        .log
        .iter()
        .rposition(|t| t.pose[0].hypot(t.pose[1]) > 0.005)
        .map_or(0.0, |i| rig.log[i + 1].time - 1.0);
    println!(
        "{} push {delta:?} m/s: max excursion {:.1} mm, max yaw {:.2}°, within 5 mm after {back:.2} \
         s, final ({:.2}, {:.2}) mm",
        b.name(),
        excursion * 1e3,
        yaw.to_degrees(),
        p[0] * 1e3,
        p[1] * 1e3
    );
    limits(&rig, "push");
    assert!(excursion < 0.03, "excursion {excursion} m");
    assert!(p[0].hypot(p[1]) < 0.005, "returns within 5 mm: {p:?}");
    assert!(yaw < 1f64.to_radians(), "yaw {yaw} rad");
    assert_eq!(rig.fallbacks(), 0);
}

fn push_forward_0p3_m_per_s(b: Backend) {
    push(b, "push_forward_0p3_m_per_s", [0.3, 0.0, 0.0]);
}

fn push_sideways_0p3_m_per_s(b: Backend) {
    push(b, "push_sideways_0p3_m_per_s", [0.0, 0.3, 0.0]);
}

fn holds_10_s_while_the_arms_sign(b: Backend) {
    let e = w1();
    let Some(mut rig) = Rig::mpc(
        b,
        "holds_10_s_while_the_arms_sign",
        signing(&e, 10.0),
        |_| {},
    ) else {
        return;
    };
    rig.run(10.0);
    let drift = rig
        .log
        .iter()
        .map(|t| t.pose[0].hypot(t.pose[1]))
        .fold(0.0, f64::max);
    let yaw = rig.log.iter().map(|t| t.pose[2].abs()).fold(0.0, f64::max);
    println!(
        "{} 10 s signing: max drift {:.1} mm, max |yaw| {:.2}°",
        b.name(),
        drift * 1e3,
        yaw.to_degrees()
    );
    limits(&rig, "signing");
    assert!(drift < 0.02, "drift {drift} m");
    assert!(yaw < 3f64.to_radians(), "yaw {yaw} rad");
    assert_eq!(rig.fallbacks(), 0);
}

fn faces_the_person_it_talks_to(b: Backend) {
    let e = w1();
    let Some(mut rig) = Rig::mpc(b, "faces_the_person_it_talks_to", signing(&e, 10.0), |_| {})
    else {
        return;
    };
    rig.run(0.5);
    rig.handle().face_point([1.0, 1.0]);
    rig.run(3.5);
    let first = rig.pose();
    // The person walks round to the robot's other side.
    rig.handle().face_point([-1.0, 1.0]);
    rig.run(4.0);
    let second = rig.pose();
    let drift = rig
        .log
        .iter()
        .map(|t| t.pose[0].hypot(t.pose[1]))
        .fold(0.0, f64::max);
    println!(
        "{} facing: {:.2}° (person at 45°), then {:.2}° (person at 135°), max drift {:.1} mm",
        b.name(),
        first[2].to_degrees(),
        second[2].to_degrees(),
        drift * 1e3
    );
    limits(&rig, "facing");
    assert!(
        (first[2] - FRAC_PI_4).abs() < 1.5f64.to_radians(),
        "{first:?}"
    );
    assert!(
        (second[2] - 3.0 * PI / 4.0).abs() < 1.5f64.to_radians(),
        "{second:?}"
    );
    assert!(drift < 0.03, "drift {drift} m");
    assert_eq!(rig.fallbacks(), 0);
}

fn safe_stop_when_the_state_goes_bad_mid_drive(b: Backend) {
    let e = w1();
    let test = "safe_stop_when_the_state_goes_bad_mid_drive";
    let Some(mut rig) = Rig::mpc(b, test, still(&e, 12.0), |_| {}) else {
        return;
    };
    rig.handle().set_goal_pose(1.0, 0.0, 0.0);
    rig.run(1.0);
    let moving = rig.handle().last_tick().wheel_speed;
    assert!(moving[0] > 3.0, "driving: {moving:?}");
    // The base position reads NaN for 1.5 s.
    rig.blind_until = rig.time + 1.5;
    let n0 = rig.log.len();
    rig.run(1.5);
    let blind = &rig.log[n0..];
    assert!(
        blind.iter().all(|t| t.fallback),
        "every blind tick falls back"
    );
    let stop_ticks = blind
        .iter()
        .position(|t| t.command == [0.0, 0.0])
        .expect("stopped");
    let expected = (moving[0].abs().max(moving[1].abs()) / (ACCEL_LIMIT * rig.period())).ceil();
    assert!(
        stop_ticks as f64 <= expected,
        "{stop_ticks} ticks to stop, {expected} expected"
    );
    for w in blind.windows(2) {
        for j in 0..2 {
            assert!(
                w[1].command[j].abs() <= w[0].command[j].abs() + 1e-12,
                "decelerating"
            );
        }
    }
    let stopped_at = rig.pose();
    let why = rig.controller.fallback().expect("reported").to_owned();
    println!(
        "{} blind for 1.5 s at {moving:.2?} rad/s: stopped in {stop_ticks} ticks ({:.2} s), came \
         to rest at x = {:.3} m; fallback: {why}",
        b.name(),
        stop_ticks as f64 * rig.period(),
        stopped_at[0]
    );
    assert!(why.contains("base position"), "{why}");
    // Sight back: it resumes and reaches the goal: along the way to within 1 cm, facing it to
    // within 1°; a sideways offset picked up on the 1 m drive stays (a differential drive
    // corrects it only by another approach, beyond `approach_radius` = 8 cm), bounded at 3 cm.
    rig.run(6.0);
    let p = rig.pose();
    println!(
        "{} after the stop: goal error along {:.1} mm, sideways {:.1} mm, yaw {:.2}°",
        b.name(),
        (p[0] - 1.0) * 1e3,
        p[1] * 1e3,
        p[2].to_degrees()
    );
    assert!(rig.controller.fallback().is_none());
    assert!((p[0] - 1.0).abs() < 0.01 && p[1].abs() < 0.03, "{p:?}");
    assert!(p[2].abs() < 1f64.to_radians(), "{p:?}");
    limits(&rig, "blind stop");
}
