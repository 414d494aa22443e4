//! The reference upper-body tracker: the retargeted reference, made jerk-limited and kept a
//! margin inside the joint limits, as PD targets (for sim-to-real: a target never jumps and
//! never sits at a limit).
//!
//! Each control tick, for every DoF it drives, [`ReferenceTracker`] asks Ruckig for the
//! time-optimal jerk-limited trajectory from its own state (position, velocity, acceleration) to
//! the target — the reference position q̂(τ) clamped into `[lo + margin, hi − margin]` and the
//! reference velocity q̂̇(τ) clamped to the velocity limit — samples it one control period ahead,
//! writes that position as the PD target and keeps the sampled state for the next tick. A PD
//! target therefore never jumps, whatever the reference does (steps, noise, a far start).
//!
//! # The target velocity
//!
//! Ruckig must *arrive* in the target state. Where that state cannot be reached head-on — the
//! robot lags a fast reference, or is ahead of it — a time-optimal path to "q̂ at speed q̂̇"
//! first backs away to get a run-up, then overshoots: in a trial (1 DoF, arm limits, 50 Hz) a
//! 0.7 Hz sine that crosses a ±0.6 rad clamp drove the target to ±0.83 rad, and from rest a
//! moving reference made the arm first move the wrong way. So the clamped q̂̇ is further capped:
//! - to 0 when the robot is at or past q̂ in the direction of q̂̇ (no loop back for a run-up);
//! - to the speed reachable over the distance to q̂ (from the current speed, with 70% of the
//!   jerk-limited rest-to-speed run-up, since the current acceleration may work against it);
//! - to the speed from which the joint can still stop before the margin bound beyond q̂;
//! - to 0 where q̂ itself is clamped (the brief: the joint is parked at the bound).
//!
//! On a reachable reference the caps are inactive and the target velocity is q̂̇ (tracking
//! error 0.007 rad RMS on a 0.5 rad, 0.5 Hz sine, against 0.025 rad for the uncapped rule and
//! 0.060 rad for position-only targets); on the clamped sine the target stays inside the bounds.
//! As a last guard the new position is never allowed further outside the bounds than the old one.
//!
//! Continuous joints are not clamped; their target is the reference angle nearest the current
//! one (q̂ unwrapped by ±2π), so a reference crossing ±π does not spin the joint around.
//!
//! # Why `rsruckig`, and one 1-DoF trajectory per joint
//!
//! Measured in a scratch project on this project's 2-core machine (release builds; tracking:
//! a new target each 20 ms tick, one step per tick, H1's upper-body limits with this module's
//! default acceleration and jerk; full recalculation: a random far target every call):
//!
//! | | 7 DoF recalc / tick \[µs\] | 45 DoF recalc / tick \[µs\] | tracking RMS (45 DoF) |
//! |---|---|---|---|
//! | `rsruckig` 1 × N-DoF, time-synchronized | 9.0 / 9.7 | 63 / 59 | 0.159 rad |
//! | `rsruckig` 1 × N-DoF, no synchronization | 4.5 / 5.2 | 28 / 32 | 0.061 rad |
//! | `rsruckig` N × 1-DoF, `calculate` + sample (this module) | 4.1 / 4.8 | 26 / 31 | 0.061 rad |
//! | `ruckig` (C++) 1 × N-DoF, time-synchronized | 9.2 / 9.6 | 63 / 58 | 0.159 rad |
//! | `ruckig` (C++) N × 1-DoF | 8.6 / 9.3 | 55 / 61 | 0.061 rad |
//!
//! The two crates compute the same trajectories at the same speed. `ruckig` 0.17 (the C++
//! library behind `cxx`) does not build with this machine's GCC 12 (it needs C++20 `<format>`);
//! with clang 16 + libc++ and extra flags it builds in 41 s against 1.4 s for `rsruckig`, and it
//! always compiles in its HTTP client for the cloud waypoint service (`-DWITH_CLOUD_CLIENT`; no
//! feature turns it off). `rsruckig` is pure Rust, reports errors as messages and exposes the
//! whole input. Time synchronization makes every joint wait for the slowest (2.6× the tracking
//! error) at twice the cost, and is meaningless between unrelated joints; independent 1-DoF
//! trajectories cost the least, name the failing DoF in an error, and let the tracker own the
//! state, so a failed tick changes nothing and the period may vary.

use std::fmt;

use rsruckig::prelude::{InputParameter, Ruckig, RuckigResult, ThrowErrorHandler, Trajectory};
use serde::{Deserialize, Serialize};

use super::{ControlError, ControlInput, JointTargets, UpperTracker};
use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
use signbot_core::model::JointKind;
use signbot_core::rotation::subtract_turns;

/// The controller name in errors.
const NAME: &str = "reference_tracker";

/// Share of the jerk-limited rest-to-speed run-up counted on when capping the target velocity:
/// the full run-up assumes zero acceleration now; the state may be decelerating.
const RUN_UP_SHARE: f64 = 0.7;

/// Overshoot of a bound [rad or m] below which the last guard only clamps (Ruckig's numerical
/// error when it lands on a target at the bound), above which it also stops the joint.
const GUARD_TOLERANCE: f64 = 1e-6;

/// Acceleration and jerk limits for a class of joints, and optionally their velocity limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupLimits {
    /// Maximum |q̈| \[rad/s² or m/s²\].
    pub acceleration: f64,
    /// Maximum |q⃛| \[rad/s³ or m/s³\].
    pub jerk: f64,
    /// Velocity limit replacing the URDF's for these joints \[rad/s or m/s\] (still scaled by
    /// [`TrackerConfig::velocity_scale`]); `None` uses the URDF limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<f64>,
}

impl GroupLimits {
    const fn new(acceleration: f64, jerk: f64) -> Self {
        Self {
            acceleration,
            jerk,
            velocity: None,
        }
    }

    const fn with_velocity(mut self, velocity: f64) -> Self {
        self.velocity = Some(velocity);
        self
    }
}

/// How far inside its position limits a joint's target stays.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum LimitMargin {
    /// A fraction of the joint's range at each end, in [0, 0.5).
    Fraction(f64),
    /// A fixed distance at each end \[rad or m\].
    Fixed(f64),
}

/// What the [`ReferenceTracker`] drives and how hard. Every field has a default, so a partial
/// TOML/JSON table is a valid configuration.
///
/// Default acceleration and jerk, fast enough for signing (sign strokes reach 5–10 rad/s at the
/// elbow within about 0.1 s) with the acceleration ramping over one to two control ticks
/// (t = a/j):
/// - torso: 20 rad/s², 400 rad/s³ (ramp 0.05 s) — it swings the whole upper body;
/// - arms: 120 rad/s², 6000 rad/s³ (0.02 s) — a 1 rad sign stroke in about 0.18 s; on the H1
///   arm (≈ 0.3 kg·m² about the shoulder) 120 rad/s² costs ≈ 36 N·m, about its shoulder's
///   limit (the elbow's forearm needs far less). Measured on H1 signing two lexicon sentences
///   on rapier (PPO lower body): body DoF error 0.074 / 0.096 rad² at 60 rad/s², 0.051 / 0.052
///   at 120, 0.039 / 0.039 at 200 (beyond what the shoulder can deliver). 20 rad/s² lagged by
///   1–2 rad.
/// - wrists: 80 rad/s², 4000 rad/s³ (0.02 s) — light links, quick orientation changes;
/// - hands: 100 rad/s², 5000 rad/s³ (0.02 s) — fingers are the lightest and fastest;
/// - head: 40 rad/s², 1000 rad/s³ (0.04 s) — like an arm, it may carry a camera.
///
/// Velocity limits come from the URDF (H1: 9–23 rad/s for torso and arms), or `default_velocity`
/// where the URDF gives none — except wrists and fingers, whose default is 8 rad/s: the
/// URDFs of SignBot's extra wrists and of the Linker fingers say 1 rad/s, a placeholder (SignBot
/// sets the fingers kinematically and never meets it), and at 1 rad/s a handshape change of
/// 1.5 rad takes 1.5 s where signs change handshape in about 0.2 s (fingers lagged the
/// reference by 0.6 rad RMS). Set `velocity` of `wrists`/`hands` to your hand's real speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerConfig {
    /// The joint groups driven, by manifest key (`torso`, `left_arm`, ..., `head`); only
    /// upper-body groups. Groups the embodiment lacks drive nothing. Default: all upper-body
    /// groups.
    pub groups: Vec<String>,
    /// Factor on every velocity limit (> 0).
    pub velocity_scale: f64,
    /// Velocity limit where the URDF gives none (0 or absent) \[rad/s or m/s\]: 3 rad/s, a
    /// cautious speed for an unknown servo.
    pub default_velocity: f64,
    /// Margin kept from the position limits. Default: 5% of the range.
    pub margin: LimitMargin,
    /// Torso limits.
    pub torso: GroupLimits,
    /// Arm limits (shoulder, elbow, forearm roll).
    pub arms: GroupLimits,
    /// Wrist limits.
    pub wrists: GroupLimits,
    /// Finger limits.
    pub hands: GroupLimits,
    /// Neck and head limits.
    pub head: GroupLimits,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            groups: JointGroup::ALL
                .iter()
                .filter(|g| g.is_upper_body())
                .map(|g| g.key().to_owned())
                .collect(),
            velocity_scale: 1.0,
            default_velocity: 3.0,
            margin: LimitMargin::Fraction(0.05),
            torso: GroupLimits::new(20.0, 400.0),
            arms: GroupLimits::new(120.0, 6000.0),
            wrists: GroupLimits::new(80.0, 4000.0).with_velocity(8.0),
            hands: GroupLimits::new(100.0, 5000.0).with_velocity(8.0),
            head: GroupLimits::new(40.0, 1000.0),
        }
    }
}

impl TrackerConfig {
    /// The limits of a group (`None` for the lower-body groups).
    pub fn limits(&self, group: JointGroup) -> Option<&GroupLimits> {
        match group {
            JointGroup::Torso => Some(&self.torso),
            JointGroup::LeftArm | JointGroup::RightArm => Some(&self.arms),
            JointGroup::LeftWrist | JointGroup::RightWrist => Some(&self.wrists),
            JointGroup::LeftHand | JointGroup::RightHand => Some(&self.hands),
            JointGroup::Head => Some(&self.head),
            JointGroup::Legs | JointGroup::Wheels => None,
        }
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), ControlError> {
        let bad = |what: &str, detail: String| {
            Err(ControlError::InvalidConfig {
                what: format!("tracker {what}"),
                detail,
            })
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.velocity_scale) {
            return bad(
                "velocity_scale",
                format!("{} (must be finite and > 0)", self.velocity_scale),
            );
        }
        if !positive(self.default_velocity) {
            return bad(
                "default_velocity",
                format!("{} rad/s (must be finite and > 0)", self.default_velocity),
            );
        }
        match self.margin {
            LimitMargin::Fraction(f) if !(f.is_finite() && (0.0..0.5).contains(&f)) => {
                return bad("margin", format!("fraction {f} (must be in [0, 0.5))"));
            }
            LimitMargin::Fixed(m) if !(m.is_finite() && m >= 0.0) => {
                return bad("margin", format!("fixed {m} (must be finite and >= 0)"));
            }
            _ => {}
        }
        for (name, l) in [
            ("torso", &self.torso),
            ("arms", &self.arms),
            ("wrists", &self.wrists),
            ("hands", &self.hands),
            ("head", &self.head),
        ] {
            if !positive(l.acceleration) {
                return bad(
                    &format!("{name}.acceleration"),
                    format!("{} (must be finite and > 0)", l.acceleration),
                );
            }
            if !positive(l.jerk) {
                return bad(
                    &format!("{name}.jerk"),
                    format!("{} (must be finite and > 0)", l.jerk),
                );
            }
            if let Some(v) = l.velocity.filter(|&v| !positive(v)) {
                return bad(
                    &format!("{name}.velocity"),
                    format!("{v} (must be finite and > 0)"),
                );
            }
        }
        for key in &self.groups {
            match JointGroup::ALL.iter().find(|g| g.key() == key) {
                None => {
                    let keys: Vec<&str> = JointGroup::ALL.iter().map(|g| g.key()).collect();
                    return bad("groups", format!("unknown group '{key}' (known: {keys:?})"));
                }
                Some(g) if !g.is_upper_body() => {
                    return bad(
                        "groups",
                        format!("'{key}' belongs to the lower-body controller"),
                    );
                }
                Some(_) => {}
            }
        }
        Ok(())
    }
}

/// One DoF the tracker drives, with the limits it applies.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedDof {
    /// Canonical DoF index.
    pub dof: usize,
    /// Joint name.
    pub name: String,
    /// Its group.
    pub group: JointGroup,
    /// Lowest target (lower limit + margin; −∞ for a continuous joint) \[rad or m\].
    pub lower: f64,
    /// Highest target (upper limit − margin; +∞ for a continuous joint) \[rad or m\].
    pub upper: f64,
    /// Whether the joint is continuous (no position limits, angles unwrapped).
    pub continuous: bool,
    /// Velocity limit \[rad/s or m/s\].
    pub velocity: f64,
    /// Acceleration limit \[rad/s² or m/s²\].
    pub acceleration: f64,
    /// Jerk limit \[rad/s³ or m/s³\].
    pub jerk: f64,
}

/// Position, velocity and acceleration of one DoF's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Kinematic {
    p: f64,
    v: f64,
    a: f64,
}

/// The reference upper-body tracker: jerk-limited trajectories (Ruckig, one per DoF) towards the
/// reference, targets kept a margin inside the joint limits. See the [module doc](self).
///
/// [`reset`](UpperTracker::reset) starts every trajectory at the robot's measured joint
/// positions at rest, so the first ticks ramp from there; an `update` before any `reset` starts
/// the same way. An error (non-finite reference, Ruckig failure) leaves the tracker's state and
/// `out` untouched, so the next good tick continues smoothly.
///
/// # Example
/// ```
/// use signbot_control::{ControlInput, JointTargets, ReferenceSample, ReferenceTracker,
///     TrackerConfig, UpperTracker};
/// use signbot_core::embodiment::EmbodimentSpec;
/// use signbot_core::sim::RobotState;
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");
/// let spec = EmbodimentSpec::from_manifest_file(path)?;
/// let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default())?;
/// assert_eq!(tracker.dofs().len(), 45); // torso, arms, wrists, fingers
///
/// let model = spec.model();
/// let state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
/// let mut reference = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
/// let elbow = model.dof_id("left_elbow_joint").unwrap();
/// reference.q[elbow] = 1.0; // a step of 1 rad
/// let input = ControlInput {
///     time: 0.0,
///     period: 0.02,
///     state: &state,
///     reference: &reference,
///     preview: &reference,
/// };
/// let mut out = JointTargets::new(spec.default_pose());
/// tracker.reset(&input)?;
/// tracker.update(&input, &mut out)?;
/// // Jerk-limited: after one 20 ms tick the target has moved only (6000 rad/s³)(0.02 s)³/6 = 8 mrad.
/// assert!(out.q[elbow] > 0.0 && out.q[elbow] < 8.1e-3);
/// for _ in 0..100 {
///     tracker.update(&input, &mut out)?;
/// }
/// assert!((out.q[elbow] - 1.0).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct ReferenceTracker {
    tracked: Vec<TrackedDof>,
    dofs: Vec<usize>,
    robot_dof: usize,
    state: Vec<Kinematic>,
    next: Vec<Kinematic>,
    /// The previous tick's reference velocity per tracked DoF (NaN before the first): its
    /// difference is the target acceleration, without which Ruckig lags a moving reference.
    previous_reference_velocity: Vec<f64>,
    started: bool,
    ruckig: Ruckig<1, ThrowErrorHandler>,
    input: InputParameter<1>,
    trajectory: Trajectory<1>,
    /// Ticks where the last guard held a DoF at its bound (for tests; should stay 0).
    guard_hits: usize,
}

impl fmt::Debug for ReferenceTracker {
    // Ruckig's scratch buffers say nothing useful.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ReferenceTracker")
            .field("tracked", &self.tracked)
            .field("state", &self.state)
            .field("started", &self.started)
            .finish_non_exhaustive()
    }
}

impl ReferenceTracker {
    /// A tracker for the configured groups of `embodiment`.
    pub fn new(embodiment: &EmbodimentSpec, config: &TrackerConfig) -> Result<Self, ControlError> {
        config.validate()?;
        let model = embodiment.model();
        let groups: Vec<JointGroup> = JointGroup::ALL
            .iter()
            .copied()
            .filter(|g| config.groups.iter().any(|k| k == g.key()))
            .collect();
        let mut tracked = Vec::new();
        for (dof, &group) in embodiment.group_of_dof().iter().enumerate() {
            if !groups.contains(&group) {
                continue;
            }
            let Some(limits) = config.limits(group) else {
                continue;
            };
            let joint = &model.joints()[model.dof_joints()[dof]];
            let l = joint.limits;
            let continuous = joint.kind == JointKind::Continuous
                || !(l.lower.is_finite() && l.upper.is_finite());
            let (lower, upper) = if continuous {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                let margin = match config.margin {
                    LimitMargin::Fraction(f) => f * (l.upper - l.lower),
                    LimitMargin::Fixed(m) => m,
                };
                if l.upper - l.lower <= 2.0 * margin && margin > 0.0 {
                    return Err(ControlError::InvalidConfig {
                        what: "tracker margin".into(),
                        detail: format!(
                            "{margin} at each end leaves nothing of joint '{}' (range [{}, {}])",
                            joint.name, l.lower, l.upper
                        ),
                    });
                }
                (l.lower + margin, l.upper - margin)
            };
            let urdf_velocity = (l.velocity.is_finite() && l.velocity > 0.0).then_some(l.velocity);
            let velocity = config.velocity_scale
                * limits
                    .velocity
                    .or(urdf_velocity)
                    .unwrap_or(config.default_velocity);
            tracked.push(TrackedDof {
                dof,
                name: joint.name.clone(),
                group,
                lower,
                upper,
                continuous,
                velocity,
                acceleration: limits.acceleration,
                jerk: limits.jerk,
            });
        }
        let n = tracked.len();
        Ok(Self {
            dofs: tracked.iter().map(|t| t.dof).collect(),
            tracked,
            robot_dof: model.dof(),
            state: vec![Kinematic::default(); n],
            next: vec![Kinematic::default(); n],
            started: false,
            // Δt only matters for discrete durations, which are not used: each tick samples at
            // its own period.
            ruckig: Ruckig::new(None, 0.02),
            input: InputParameter::new(None),
            trajectory: Trajectory::new(None),
            previous_reference_velocity: vec![f64::NAN; n],
            guard_hits: 0,
        })
    }

    /// The DoFs driven, with their limits, in canonical order.
    pub fn tracked(&self) -> &[TrackedDof] {
        &self.tracked
    }

    fn check_sizes(&self, input: &ControlInput<'_>) -> Result<(), ControlError> {
        let n = self.robot_dof;
        let r = input.reference;
        if r.q.len() != n || r.qd.len() != n {
            return Err(ControlError::Reference {
                detail: format!(
                    "the sample has {} positions and {} velocities, the robot {n} DoFs",
                    r.q.len(),
                    r.qd.len()
                ),
            });
        }
        let measured = input.state.tau.len();
        if measured != n || input.state.q.len() < n {
            return Err(ControlError::Controller {
                controller: NAME.into(),
                detail: format!("the robot state has {measured} DoFs, the embodiment {n}"),
            });
        }
        Ok(())
    }

    fn start(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError> {
        self.check_sizes(input)?;
        let q = input.state.joint_positions();
        if let Some(t) = self.tracked.iter().find(|t| !q[t.dof].is_finite()) {
            return Err(ControlError::NonFinite {
                what: "robot state".into(),
                detail: format!("DoF {} '{}': position {}", t.dof, t.name, q[t.dof]),
            });
        }
        for (s, t) in self.state.iter_mut().zip(&self.tracked) {
            *s = Kinematic {
                p: q[t.dof],
                v: 0.0,
                a: 0.0,
            };
        }
        self.previous_reference_velocity.fill(f64::NAN);
        self.started = true;
        Ok(())
    }
}

/// The target acceleration for one DoF: the reference's (its velocity's change over the last
/// tick), where the target velocity is the reference's own and Ruckig can meet it — inside 90 %
/// of the acceleration limit and with room below the velocity limits on both sides; else 0.
fn target_acceleration(
    t: &TrackedDof,
    v_target: f64,
    qd_ref: f64,
    previous: f64,
    dt: f64,
    up: f64,
    down: f64,
) -> f64 {
    if !previous.is_finite() || v_target != qd_ref || v_target == 0.0 {
        return 0.0;
    }
    let a = ((qd_ref - previous) / dt).clamp(-0.9 * t.acceleration, 0.9 * t.acceleration);
    // Ruckig checks the velocity on both sides of the target: it moves by a²/2j while the
    // acceleration ramps to (or from) zero.
    let swing = a * a / (2.0 * t.jerk);
    if v_target + swing > 0.99 * up || v_target - swing < -0.99 * down {
        0.0
    } else {
        a
    }
}

/// The smallest velocity limit toward a bound, as a share of the joint's limit (Ruckig needs a
/// positive limit; this one is reached at the bound itself).
const MIN_CAPPED_VELOCITY: f64 = 1e-3;

/// The highest speed from which a jerk-limited stop (zero acceleration now) takes at most `d`.
/// Braking from v takes v·√(v/j) while v ≤ a²/j, else v(v/a + a/j)/2; this inverts both.
fn stopping_speed(d: f64, a: f64, j: f64) -> f64 {
    let d = d.max(0.0);
    if d <= a * a * a / (j * j) {
        (j * d * d).cbrt()
    } else {
        let r = a * a / (2.0 * j);
        -r + (r * r + 2.0 * a * d).sqrt()
    }
}

/// The target (position, velocity) for one DoF from the reference, the limits and the state
/// (see the module doc).
fn target(t: &TrackedDof, s: &Kinematic, q_ref: f64, qd_ref: f64) -> (f64, f64) {
    let (q, clamped) = if t.continuous {
        (s.p + subtract_turns(q_ref - s.p), false)
    } else {
        let q = q_ref.clamp(t.lower, t.upper);
        (q, q != q_ref)
    };
    let v = qd_ref.clamp(-t.velocity, t.velocity);
    if clamped || v == 0.0 {
        return (q, 0.0);
    }
    let dir = v.signum();
    let ahead = (q - s.p) * dir;
    if ahead <= 0.0 {
        return (q, 0.0);
    }
    let v_now = (s.v * dir).max(0.0);
    let run_up = RUN_UP_SHARE * stopping_speed(ahead, t.acceleration, t.jerk);
    let reach = (v_now * v_now + run_up * run_up).sqrt();
    let room = if dir > 0.0 { t.upper - q } else { q - t.lower };
    let stop = stopping_speed(room, t.acceleration, t.jerk);
    (q, dir * v.abs().min(reach).min(stop))
}

impl UpperTracker for ReferenceTracker {
    fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    fn reset(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError> {
        self.start(input)
    }

    fn update(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError> {
        self.check_sizes(input)?;
        if out.q.len() != self.robot_dof || out.feedforward.len() != self.robot_dof {
            return Err(ControlError::Controller {
                controller: NAME.into(),
                detail: format!(
                    "the targets hold {} positions and {} torques, the robot {} DoFs",
                    out.q.len(),
                    out.feedforward.len(),
                    self.robot_dof
                ),
            });
        }
        let dt = input.period;
        if !dt.is_finite() || dt <= 0.0 {
            return Err(ControlError::InvalidConfig {
                what: "control period".into(),
                detail: format!("{dt} s (must be finite and > 0)"),
            });
        }
        let r = input.reference;
        // Check everything before touching any state: a bad tick must change nothing.
        if let Some(t) = self
            .tracked
            .iter()
            .find(|t| !(r.q[t.dof].is_finite() && r.qd[t.dof].is_finite()))
        {
            return Err(ControlError::NonFinite {
                what: "reference".into(),
                detail: format!(
                    "DoF {} '{}': q̂ = {}, q̂̇ = {} at τ = {} s",
                    t.dof, t.name, r.q[t.dof], r.qd[t.dof], r.time
                ),
            });
        }
        if !self.started {
            self.start(input)?;
        }
        let mut guard_hits = 0;
        for (((t, s), next), previous) in self
            .tracked
            .iter()
            .zip(&self.state)
            .zip(&mut self.next)
            .zip(&self.previous_reference_velocity)
        {
            let (q, v) = target(t, s, r.q[t.dof], r.qd[t.dof]);
            // Toward a bound, no faster than a jerk-limited stop in the room left: fast joints
            // (fingers at 8 rad/s brake over ~0.3 rad) would otherwise overshoot the margin.
            let (up, down) = if t.continuous {
                (t.velocity, t.velocity)
            } else {
                let cap = |room: f64| {
                    t.velocity
                        .min(stopping_speed(room, t.acceleration, t.jerk))
                        .max(MIN_CAPPED_VELOCITY * t.velocity)
                };
                // The room left after this tick's motion: the cap acts a tick late.
                let travel = s.v.abs() * dt;
                (cap(t.upper - s.p - travel), cap(s.p - t.lower - travel))
            };
            let inp = &mut self.input;
            inp.current_position[0] = s.p;
            inp.current_velocity[0] = s.v;
            inp.current_acceleration[0] = s.a;
            inp.target_position[0] = q;
            let v_target = v.clamp(-down, up);
            inp.target_velocity[0] = v_target;
            inp.target_acceleration[0] =
                target_acceleration(t, v_target, r.qd[t.dof], *previous, dt, up, down);
            inp.max_velocity[0] = up;
            inp.min_velocity = Some(rsruckig::daov_stack![-down; 1]);
            inp.max_acceleration[0] = t.acceleration;
            inp.max_jerk[0] = t.jerk;
            // Arrive at the reference's state at the tick's end, not before: a trajectory that
            // arrived early would run on past the reference for the rest of the tick (the lag
            // then grew with the limits).
            inp.minimum_duration = Some(dt);
            let failed = |detail: String| ControlError::Controller {
                controller: NAME.into(),
                detail: format!("Ruckig, DoF {} '{}': {detail}", t.dof, t.name),
            };
            match self.ruckig.calculate(inp, &mut self.trajectory) {
                Ok(RuckigResult::Working | RuckigResult::Finished) => {}
                Ok(other) => return Err(failed(format!("{other:?}"))),
                Err(e) => return Err(failed(e.to_string().trim().to_owned())),
            }
            let (mut p, mut v, mut a) = (
                rsruckig::daov_stack![0.0; 1],
                rsruckig::daov_stack![0.0; 1],
                rsruckig::daov_stack![0.0; 1],
            );
            self.trajectory.at_time(
                dt,
                &mut Some(&mut p),
                &mut Some(&mut v),
                &mut Some(&mut a),
                &mut None,
                &mut None,
            );
            let mut k = Kinematic {
                p: p[0],
                v: v[0],
                a: a[0],
            };
            if !(k.p.is_finite() && k.v.is_finite() && k.a.is_finite()) {
                return Err(failed(format!("non-finite state {k:?}")));
            }
            // Last guard: never further outside the bounds than before (a start outside them
            // must still ramp in, not jump). Ruckig lands on a target at the bound to ~1e-8;
            // only a real excess also stops the joint.
            let (lo, hi) = (t.lower.min(s.p), t.upper.max(s.p));
            if k.p < lo || k.p > hi {
                if (k.p - k.p.clamp(lo, hi)).abs() > GUARD_TOLERANCE {
                    k.v = 0.0;
                    k.a = 0.0;
                    guard_hits += 1;
                }
                k.p = k.p.clamp(lo, hi);
            }
            *next = k;
        }
        std::mem::swap(&mut self.state, &mut self.next);
        for (p, t) in self
            .previous_reference_velocity
            .iter_mut()
            .zip(&self.tracked)
        {
            *p = r.qd[t.dof];
        }
        self.guard_hits += guard_hits;
        for (t, s) in self.tracked.iter().zip(&self.state) {
            out.q[t.dof] = s.p;
            out.feedforward[t.dof] = 0.0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::ReferenceSample;
    use signbot_core::sim::RobotState;

    const DT: f64 = 0.02;

    fn h1() -> EmbodimentSpec {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");
        EmbodimentSpec::from_manifest_file(path).unwrap()
    }

    /// A fixed-base robot: a revolute arm joint (±1.5 rad, URDF velocity 2 rad/s), a continuous
    /// head joint (no velocity limit) and a leg joint, grouped as left_arm, head and legs.
    fn small() -> EmbodimentSpec {
        let urdf = r#"<robot name="small">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="head"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="leg"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="arm_joint" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2"/></joint>
  <joint name="head_joint" type="continuous"><parent link="base"/><child link="head"/><axis xyz="0 0 1"/></joint>
  <joint name="leg_joint" type="revolute"><parent link="base"/><child link="leg"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
</robot>"#;
        let manifest = r#"
[robot]
name = "small"
urdf = "small.urdf"
base = "fixed"
[control]
lower_body = "fixed_base"
physics_hz = 200
control_hz = 50
[groups]
left_arm = ["arm_joint"]
head = ["head_joint"]
legs = ["leg_joint"]
[[pd]]
joints = ["*"]
kp = 10.0
kd = 1.0
"#;
        EmbodimentSpec::from_sources(manifest, "/virtual/small.toml", urdf).unwrap()
    }

    fn state_at(spec: &EmbodimentSpec, q: &[f64]) -> RobotState {
        let m = spec.model();
        let mut s = RobotState::zeros(m.nq(), m.nv(), m.dof(), 0);
        let off = s.q.len() - m.dof();
        s.q[off..].copy_from_slice(q);
        s
    }

    fn input<'a>(state: &'a RobotState, r: &'a ReferenceSample) -> ControlInput<'a> {
        ControlInput {
            time: r.time,
            period: DT,
            state,
            reference: r,
            preview: r,
        }
    }

    /// Runs `ticks` ticks of `reference(t, sample)` from `start`; the targets of every tick.
    fn run(
        spec: &EmbodimentSpec,
        tracker: &mut ReferenceTracker,
        start: &[f64],
        ticks: usize,
        mut reference: impl FnMut(f64, &mut ReferenceSample),
    ) -> Vec<Vec<f64>> {
        let state = state_at(spec, start);
        let mut r = ReferenceSample::zeros(spec.model().dof(), spec.keypoints().len());
        reference(0.0, &mut r);
        tracker.reset(&input(&state, &r)).unwrap();
        let mut out = JointTargets::new(start);
        let mut all = vec![out.q.clone()];
        for k in 1..=ticks {
            r.time = k as f64 * DT;
            reference(r.time, &mut r);
            tracker.update(&input(&state, &r), &mut out).unwrap();
            all.push(out.q.clone());
        }
        all
    }

    /// A demanding sign-like reference on every DoF: two sines reaching past the joint limits.
    fn wild(spec: &EmbodimentSpec) -> impl FnMut(f64, &mut ReferenceSample) + '_ {
        move |t, r| {
            for (j, joint) in spec.model().dof_joints().iter().enumerate() {
                let l = spec.model().joints()[*joint].limits;
                let (mid, half) = if l.lower.is_finite() {
                    (0.5 * (l.lower + l.upper), 0.5 * (l.upper - l.lower))
                } else {
                    (0.0, 2.0)
                };
                let (w1, w2) = (2.0 * PI * (0.2 + 0.005 * j as f64), 2.0 * PI * 1.7);
                let ph = j as f64;
                r.q[j] = mid + 1.2 * half * (0.8 * (w1 * t + ph).sin() + 0.2 * (w2 * t).sin());
                r.qd[j] = 1.2 * half * (0.8 * w1 * (w1 * t + ph).cos() + 0.2 * w2 * (w2 * t).cos());
            }
        }
    }

    #[test]
    fn h1_default_drives_the_45_upper_dofs_with_urdf_velocities_but_fast_hands() {
        let spec = h1();
        let tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        assert_eq!(tracker.dofs().len(), 45);
        let legs = spec.group(JointGroup::Legs);
        assert!(tracker.dofs().iter().all(|d| !legs.contains(d)));
        let by_name = |n: &str| tracker.tracked().iter().find(|t| t.name == n).unwrap();
        let elbow = by_name("left_elbow_joint");
        assert_eq!(
            (elbow.velocity, elbow.acceleration, elbow.jerk),
            (20.0, 120.0, 6000.0)
        );
        // Elbow range [-1.25, 2.61]: 5% margin = 0.193 at each end.
        assert!((elbow.lower - (-1.25 + 0.193)).abs() < 1e-12);
        assert!((elbow.upper - (2.61 - 0.193)).abs() < 1e-12);
        // The URDF's 1 rad/s for fingers is a placeholder: the hands' default replaces it.
        let finger = by_name("L_index_joint1");
        assert_eq!((finger.velocity, finger.acceleration), (8.0, 100.0));
        assert_eq!(by_name("torso_joint").jerk, 400.0);
    }

    #[test]
    fn config_defaults_parse_and_bad_values_are_refused() {
        let c: TrackerConfig = toml::from_str(
            "velocity_scale = 2.0\nmargin = { fixed = 0.05 }\nhands = { acceleration = 30.0, jerk = 600.0, velocity = 4.0 }\n",
        )
        .unwrap();
        assert_eq!(c.margin, LimitMargin::Fixed(0.05));
        assert_eq!(c.hands.velocity, Some(4.0));
        assert_eq!(c.arms, TrackerConfig::default().arms);
        let spec = h1();
        let t = ReferenceTracker::new(&spec, &c).unwrap();
        let finger = t
            .tracked()
            .iter()
            .find(|t| t.name == "index_joint2")
            .unwrap();
        assert_eq!(finger.velocity, 8.0);
        assert!((finger.lower - 0.05).abs() < 1e-12);

        let err = |c: TrackerConfig| ReferenceTracker::new(&spec, &c).unwrap_err().to_string();
        let with = |f: fn(&mut TrackerConfig)| {
            let mut c = TrackerConfig::default();
            f(&mut c);
            err(c)
        };
        assert!(with(|c| c.arms.jerk = f64::NAN).contains("arms.jerk"));
        assert!(with(|c| c.groups = vec!["legs".into()]).contains("lower-body"));
        assert!(with(|c| c.groups = vec!["tail".into()]).contains("unknown group 'tail'"));
        // The fingers span 1.57 rad.
        assert!(with(|c| c.margin = LimitMargin::Fixed(0.8)).contains("leaves nothing"));
        assert!(with(|c| c.margin = LimitMargin::Fraction(0.5)).contains("margin"));
        assert!(with(|c| c.velocity_scale = 0.0).contains("velocity_scale"));
        assert!(with(|c| c.hands.velocity = Some(-1.0)).contains("hands.velocity"));
        assert!(toml::from_str::<TrackerConfig>("velocity_scal = 1.0").is_err());
    }

    #[test]
    fn targets_stay_inside_the_margins_on_h1() {
        let spec = h1();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        let start = spec.default_pose().to_vec();
        let limits = tracker.tracked().to_vec();
        // Start inside the bounds (the fingers' 0 is below their margin), then 20 s of a
        // reference that swings 20% past both limits.
        let mut start_in = start.clone();
        for t in &limits {
            start_in[t.dof] = start[t.dof].clamp(t.lower, t.upper);
        }
        let all = run(&spec, &mut tracker, &start_in, 1000, wild(&spec));
        for q in &all {
            for t in &limits {
                assert!(
                    q[t.dof] >= t.lower - 1e-9 && q[t.dof] <= t.upper + 1e-9,
                    "{} at {} outside [{}, {}]",
                    t.name,
                    q[t.dof],
                    t.lower,
                    t.upper
                );
            }
        }
        // The bounds were reached (the reference asked for more), and held by the velocity
        // caps, not by the last guard.
        let reached = limits
            .iter()
            .filter(|t| all.iter().any(|q| q[t.dof] > t.upper - 1e-3))
            .count();
        assert!(
            reached > 10,
            "only {reached} DoFs reached their upper bound"
        );
        assert_eq!(tracker.guard_hits, 0);
    }

    #[test]
    fn finite_differences_respect_velocity_and_acceleration_limits() {
        let spec = h1();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        let limits = tracker.tracked().to_vec();
        let mut start = spec.default_pose().to_vec();
        for t in &limits {
            start[t.dof] = start[t.dof].clamp(t.lower, t.upper);
        }
        let all = run(&spec, &mut tracker, &start, 1000, wild(&spec));
        let (mut v_peak, mut a_peak) = (0.0f64, 0.0f64);
        for t in &limits {
            let q: Vec<f64> = all.iter().map(|q| q[t.dof]).collect();
            for k in 1..q.len() {
                let v = (q[k] - q[k - 1]) / DT;
                assert!(v.abs() <= t.velocity * (1.0 + 1e-9), "{} v {v}", t.name);
                v_peak = v_peak.max(v.abs() / t.velocity);
                if k >= 2 {
                    // The second difference is a weighted mean of q̈ over two ticks.
                    let a = (q[k] - 2.0 * q[k - 1] + q[k - 2]) / (DT * DT);
                    assert!(a.abs() <= t.acceleration * (1.0 + 1e-9), "{} a {a}", t.name);
                    a_peak = a_peak.max(a.abs() / t.acceleration);
                }
            }
        }
        // The limits were exercised, not merely respected by a lazy trajectory.
        assert!(
            v_peak > 0.95 && a_peak > 0.8,
            "peaks v {v_peak}, a {a_peak}"
        );
    }

    #[test]
    fn converges_to_a_constant_reachable_reference() {
        let spec = h1();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        let limits = tracker.tracked().to_vec();
        let goal = |t: &TrackedDof| t.lower + 0.3 * (t.upper - t.lower);
        let mut start = spec.default_pose().to_vec();
        for t in &limits {
            start[t.dof] = t.lower + 0.6 * (t.upper - t.lower);
        }
        let lims = limits.clone();
        // 3 s: the slowest joints (fingers at 1 rad/s) need about 0.5 s for their 0.3 of range.
        let all = run(&spec, &mut tracker, &start, 150, |_, r| {
            for t in &lims {
                r.q[t.dof] = goal(t);
                r.qd[t.dof] = 0.0;
            }
        });
        let last = all.last().unwrap();
        for t in &limits {
            assert!(
                (last[t.dof] - goal(t)).abs() < 1e-9,
                "{} at {}",
                t.name,
                last[t.dof]
            );
        }
        // Legs are not the tracker's: left at the start pose.
        for d in spec.group(JointGroup::Legs) {
            assert_eq!(last[d], start[d]);
        }
    }

    #[test]
    fn a_step_is_jerk_limited() {
        let spec = small();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        let arm = tracker.tracked()[0].clone();
        assert_eq!(arm.name, "arm_joint");
        let j = arm.jerk;
        let all = run(&spec, &mut tracker, &[0.0; 3], 100, |t, r| {
            r.q[0] = if t > 0.1 { 1.0 } else { 0.0 };
            r.qd[0] = 0.0;
        });
        let q: Vec<f64> = all.iter().map(|q| q[0]).collect();
        // Before the step nothing moves; the first tick after moves by at most j·dt³/6.
        assert!(q[..=5].iter().all(|&x| x == 0.0));
        assert!(
            q[6] > 0.0 && q[6] <= j * DT.powi(3) / 6.0 * (1.0 + 1e-9),
            "{}",
            q[6]
        );
        // Third differences bound the jerk: |Δ³q| ≤ j·dt³.
        for k in 3..q.len() {
            let d3 = q[k] - 3.0 * q[k - 1] + 3.0 * q[k - 2] - q[k - 3];
            assert!(d3.abs() <= j * DT.powi(3) * (1.0 + 1e-9), "tick {k}: {d3}");
        }
        // It gets there without overshoot (Ruckig lands on the target to ~1e-10).
        let peak = q.iter().cloned().fold(f64::MIN, f64::max);
        assert!(peak <= 1.0 + 1e-9, "overshoot {}", peak - 1.0);
        assert!((q[100] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn reset_far_from_the_reference_ramps() {
        let spec = h1();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        let limits = tracker.tracked().to_vec();
        // The robot starts at one end of every range, the reference sits at the other.
        let mut start = spec.default_pose().to_vec();
        for t in &limits {
            start[t.dof] = t.lower;
        }
        let lims = limits.clone();
        let all = run(&spec, &mut tracker, &start, 300, |_, r| {
            for t in &lims {
                r.q[t.dof] = t.upper;
            }
        });
        for t in &limits {
            let first = all[1][t.dof] - start[t.dof];
            assert!(
                first > 0.0 && first <= t.jerk * DT.powi(3) / 6.0 * (1.0 + 1e-9),
                "{}: first step {first}",
                t.name
            );
            // The wrists cross 4.7 rad at 1 rad/s: 6 s is enough for all.
            assert!((all[300][t.dof] - t.upper).abs() < 1e-9, "{}", t.name);
        }
    }

    #[test]
    fn a_start_outside_the_margin_ramps_in_without_a_jump() {
        let spec = small();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        let arm = tracker.tracked()[0].clone();
        // At the joint limit, 0.15 rad outside the margin bound; the reference pushes further.
        let all = run(&spec, &mut tracker, &[1.5, 0.0, 0.0], 60, |_, r| {
            r.q[0] = 3.0
        });
        let q: Vec<f64> = all.iter().map(|q| q[0]).collect();
        assert!(q[1] < 1.5 && 1.5 - q[1] <= arm.jerk * DT.powi(3) / 6.0 * (1.0 + 1e-9));
        assert!(q.windows(2).all(|w| w[1] <= w[0]));
        assert!((q[60] - arm.upper).abs() < 1e-9);
    }

    #[test]
    fn non_finite_reference_is_an_error_and_the_next_tick_continues() {
        let spec = h1();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        let elbow = spec.model().dof_id("right_elbow_joint").unwrap();
        let state = state_at(&spec, spec.default_pose());
        let mut r = ReferenceSample::zeros(spec.model().dof(), spec.keypoints().len());
        r.q[elbow] = 1.0;
        tracker.reset(&input(&state, &r)).unwrap();
        let mut out = JointTargets::new(spec.default_pose());
        let mut twin = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        twin.reset(&input(&state, &r)).unwrap();
        let mut twin_out = out.clone();
        for _ in 0..5 {
            tracker.update(&input(&state, &r), &mut out).unwrap();
            twin.update(&input(&state, &r), &mut twin_out).unwrap();
        }
        let before = out.clone();
        let mut bad = r.clone();
        bad.q[elbow] = f64::NAN;
        let e = tracker.update(&input(&state, &bad), &mut out).unwrap_err();
        assert!(matches!(e, ControlError::NonFinite { .. }), "{e}");
        assert!(e.to_string().contains("right_elbow_joint"), "{e}");
        bad.q[elbow] = 1.0;
        bad.qd[3 + elbow] = f64::INFINITY; // another DoF, the velocity this time
        assert!(tracker.update(&input(&state, &bad), &mut out).is_err());
        assert_eq!(out, before, "a failed tick wrote targets");
        // The next good tick continues exactly as if the bad ones never happened.
        tracker.update(&input(&state, &r), &mut out).unwrap();
        twin.update(&input(&state, &r), &mut twin_out).unwrap();
        assert_eq!(out, twin_out);
    }

    #[test]
    fn dofs_not_driven_are_untouched() {
        let spec = h1();
        let config = TrackerConfig {
            groups: vec!["left_arm".into(), "right_hand".into()],
            ..TrackerConfig::default()
        };
        let mut tracker = ReferenceTracker::new(&spec, &config).unwrap();
        let mut driven = spec.group(JointGroup::LeftArm);
        driven.extend(spec.group(JointGroup::RightHand));
        driven.sort_unstable();
        assert_eq!(tracker.dofs(), driven.as_slice());
        let state = state_at(&spec, spec.default_pose());
        let mut r = ReferenceSample::zeros(spec.model().dof(), spec.keypoints().len());
        r.q.iter_mut().for_each(|q| *q = 0.7);
        tracker.reset(&input(&state, &r)).unwrap();
        let sentinel = JointTargets {
            q: vec![-9.0; spec.model().dof()],
            feedforward: vec![5.0; spec.model().dof()],
        };
        let mut out = sentinel.clone();
        for _ in 0..10 {
            tracker.update(&input(&state, &r), &mut out).unwrap();
        }
        for j in 0..spec.model().dof() {
            if driven.contains(&j) {
                assert!(out.q[j] != 0.0 && out.feedforward[j] == 0.0, "DoF {j}");
            } else {
                assert_eq!((out.q[j], out.feedforward[j]), (-9.0, 5.0), "DoF {j}");
            }
        }
    }

    #[test]
    fn continuous_joint_takes_the_short_way_and_is_not_clamped() {
        let spec = small();
        let config = TrackerConfig::default();
        let mut tracker = ReferenceTracker::new(&spec, &config).unwrap();
        let head = tracker.tracked()[1].clone();
        assert!(head.continuous && head.lower == f64::NEG_INFINITY);
        assert_eq!(head.velocity, config.default_velocity); // no URDF limit
        assert_eq!(tracker.dofs(), &[0, 1]); // the leg is the lower body's
                                             // From 3.0 rad to a reference of −3.0 rad: 0.28 rad forward across π, not 6 back.
        let all = run(&spec, &mut tracker, &[0.0, 3.0, 0.0], 100, |_, r| {
            r.q[1] = -3.0
        });
        let q: Vec<f64> = all.iter().map(|q| q[1]).collect();
        assert!(q.windows(2).all(|w| w[1] >= w[0]));
        assert!((q[100] - (2.0 * PI - 3.0)).abs() < 1e-9, "{}", q[100]);
    }

    #[test]
    fn tracks_a_reachable_moving_reference_closely() {
        let spec = small();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        // 0.5 rad at 0.5 Hz: peak 1.6 rad/s (limit 2), 4.9 rad/s² (limit 120). Reachable, so
        // the targets are the reference's own: with the reference's acceleration and arrival at
        // the tick's end (minimum duration) the error is round-off (it was 0.027 rad without).
        let w = PI;
        let all = run(&spec, &mut tracker, &[0.0; 3], 500, |t, r| {
            r.q[0] = 0.5 * (w * t).sin();
            r.qd[0] = 0.5 * w * (w * t).cos();
        });
        let err = (100..=500)
            .map(|k| (all[k][0] - 0.5 * (w * k as f64 * DT).sin()).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "max error {err} rad");
    }

    #[test]
    fn wrong_sizes_and_periods_are_errors() {
        let spec = small();
        let mut tracker = ReferenceTracker::new(&spec, &TrackerConfig::default()).unwrap();
        let state = state_at(&spec, &[0.0; 3]);
        let r = ReferenceSample::zeros(3, 0);
        let mut out = JointTargets::new(&[0.0; 3]);
        let short = ReferenceSample::zeros(2, 0);
        let e = tracker
            .update(&input(&state, &short), &mut out)
            .unwrap_err();
        assert!(matches!(e, ControlError::Reference { .. }), "{e}");
        let mut small_out = JointTargets::new(&[0.0; 2]);
        assert!(tracker.update(&input(&state, &r), &mut small_out).is_err());
        let mut i = input(&state, &r);
        i.period = 0.0;
        assert!(tracker.update(&i, &mut out).is_err());
        // Without reset, the first update starts from the measured state.
        tracker.update(&input(&state, &r), &mut out).unwrap();
        assert_eq!(out.q, vec![0.0; 3]);
    }
}
