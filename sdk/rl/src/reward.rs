//! SignBot's lower-body RL reward (paper §IV-B, Table B.1), term by term.
//!
//! Each term is a small pure function of the step's quantities; [`RewardState`] evaluates the
//! weighted sum the way the training code does: every weight is multiplied by the policy step
//! dt once, zero weights are skipped, `r = Σ (w_i·dt)·f_i` and then `r ← max(r, −0.5)`. The
//! state carries what crosses steps: the feet air time and the previous raw contacts behind the
//! filtered contact c̃ = (‖F‖ > 2 N) ∨ c(previous step).
//!
//! Both weight sets ([`RewardWeights::signbot`], [`RewardWeights::exbody`]) are evaluated with
//! SignBot's contact rule; ExBody's feet_air_time uses its own (F_z > 1 N, overwriting the stored
//! contact), which is not reproduced here.

use std::fmt;

use serde::{Deserialize, Serialize};

use signbot_control::ControlError;

/// Policy step dt \[s\] of SignBot and ExBody (4 physics sub-steps of 5 ms).
pub const POLICY_DT: f64 = 0.02;
/// Lower bound of the per-step total reward (`clip_rewards`).
pub const REWARD_CLIP_MIN: f64 = -0.5;
/// A foot is in contact when its contact force norm exceeds this \[N\].
pub const CONTACT_FORCE_THRESHOLD: f64 = 2.0;
/// A collision body touches something when its contact force norm exceeds this \[N\].
pub const COLLISION_FORCE_THRESHOLD: f64 = 0.1;
/// Fraction of the joint range inside which dof_pos_limits does not penalise.
pub const SOFT_DOF_POS_LIMIT: f64 = 0.95;
/// The simulator's torque limit as a fraction of the URDF effort (τ_lim = 0.8·effort).
pub const TORQUE_LIMIT_FRACTION: f64 = 0.8;
/// Fraction of τ_lim above which torque_limits penalises.
pub const SOFT_TORQUE_LIMIT: f64 = 0.4;
/// Combined vertical foot force \[N\] above which feet_force penalises.
pub const FEET_FORCE_LIMIT: f64 = 500.0;
/// Air time \[s\] a swing must exceed for feet_air_time to reward the touchdown.
pub const FEET_AIR_TIME_TARGET: f64 = 0.5;
/// Feet whose horizontal force exceeds this multiple of the vertical force stumble.
pub const STUMBLE_RATIO: f64 = 4.0;
/// Norm of the two foot heights \[m\] below which feet_height penalises.
pub const FEET_HEIGHT_TARGET: f64 = 0.2;

// One list drives the enum, the stable names and the weight struct, so they cannot drift apart.
macro_rules! reward_terms {
    ($( $variant:ident, $field:ident, $doc:literal; )+) => {
        /// One term of the reward table (paper Table B.1), in the table's order.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum RewardTerm {
            $( #[doc = $doc] $variant, )+
        }

        impl RewardTerm {
            /// Every term, in the table's order (also the order of evaluation and summation).
            pub const ALL: [RewardTerm; RewardTerm::COUNT] = [$( RewardTerm::$variant, )+];

            /// The term's stable snake_case name (the training code's name; metrics key).
            pub fn name(self) -> &'static str {
                match self {
                    $( RewardTerm::$variant => stringify!($field), )+
                }
            }
        }

        /// One weight per term, before the ×dt scaling. Serialised with the terms' names.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct RewardWeights {
            $( #[doc = $doc] pub $field: f64, )+
        }

        impl RewardWeights {
            /// The weight of `term`.
            pub fn get(&self, term: RewardTerm) -> f64 {
                match term {
                    $( RewardTerm::$variant => self.$field, )+
                }
            }

            /// Sets the weight of `term`.
            pub fn set(&mut self, term: RewardTerm, weight: f64) {
                match term {
                    $( RewardTerm::$variant => self.$field = weight, )+
                }
            }
        }
    };
}

reward_terms! {
    Alive, alive, "1 every step.";
    TrackingDemoDofPos, tracking_demo_dof_pos, "exp(−0.7·‖q_S − q̂_S‖₂) over the tracked DoFs S.";
    TrackingDemoKeyBody, tracking_demo_key_body, "exp(−‖P − P̂‖₂) over the key-body coordinates.";
    TrackingLinVel, tracking_lin_vel, "exp(−4·‖v_b − v̂_local‖₂).";
    TrackingDemoRollPitch, tracking_demo_roll_pitch, "exp(−‖(φ, θ) − (φ̂, θ̂)‖₂).";
    TrackingDemoYaw, tracking_demo_yaw, "exp(−|ψ̂ − ψ|), not wrapped.";
    FeetAirTime, feet_air_time, "Σ_f (t_f − 0.5) at each touchdown.";
    FeetDrag, feet_drag, "Σ_f c̃_f·‖v_f‖₁ (feet sliding while in contact).";
    FeetForce, feet_force, "‖F_z‖₂ − 500 N above 500 N.";
    FeetStumble, feet_stumble, "1 if a foot's ‖F_xy‖ > 4·|F_z|.";
    DofAcc, dof_acc, "Σ_j ((q̇_prev − q̇)/dt)².";
    ActionRate, action_rate, "‖a_prev − a‖₂ (not squared).";
    Energy, energy, "‖(τ_j·q̇_j)_j‖₂.";
    DofPosLimits, dof_pos_limits, "Σ_j distance outside the 0.95 soft joint range.";
    DofError, dof_error, "Σ_j (q_j − q0_j)² over legs and torso.";
    LinVelZ, lin_vel_z, "v_b,z².";
    AngVelXy, ang_vel_xy, "ω_b,x² + ω_b,y².";
    Orientation, orientation, "g_b,x² + g_b,y².";
    Torques, torques, "Σ_j τ_j².";
    TorqueLimits, torque_limits, "Σ_j max(|τ_j| − 0.4·τ_lim,j, 0).";
    Collision, collision, "Number of collision bodies touching something (ExBody).";
    FeetHeight, feet_height, "min(‖(z_L, z_R)‖₂ − 0.2, 0) (ExBody).";
}

impl RewardTerm {
    /// Number of terms.
    pub const COUNT: usize = 22;

    /// The term named `name` (see [`name`](Self::name)).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Position in [`ALL`](Self::ALL).
    pub fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for RewardTerm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl RewardWeights {
    /// SignBot's weights (its `h1_mimic_linker_config.py`; collision commented out, feet_height 0).
    pub fn signbot() -> Self {
        Self {
            alive: 1.0,
            tracking_demo_dof_pos: 5.0,
            tracking_demo_key_body: 6.0,
            tracking_lin_vel: 6.0,
            tracking_demo_roll_pitch: 1.0,
            tracking_demo_yaw: 1.0,
            feet_air_time: 10.0,
            feet_drag: -0.1,
            feet_force: -3e-3,
            feet_stumble: -2.0,
            dof_acc: -3e-7,
            action_rate: -0.1,
            energy: -1e-3,
            dof_pos_limits: -10.0,
            dof_error: -0.1,
            lin_vel_z: -1.0,
            ang_vel_xy: -0.4,
            orientation: -5.0,
            torques: -1e-5,
            torque_limits: -0.2,
            collision: 0.0,
            feet_height: 0.0,
        }
    }

    /// ExBody's weights (its `h1_mimic_config.py`; no torques / torque_limits terms).
    pub fn exbody() -> Self {
        Self {
            alive: 1.0,
            tracking_demo_dof_pos: 3.0,
            tracking_demo_key_body: 2.0,
            tracking_lin_vel: 6.0,
            tracking_demo_roll_pitch: 1.0,
            tracking_demo_yaw: 1.0,
            feet_air_time: 10.0,
            feet_drag: -0.1,
            feet_force: -3e-3,
            feet_stumble: -2.0,
            dof_acc: -3e-7,
            action_rate: -0.1,
            energy: -1e-3,
            dof_pos_limits: -10.0,
            dof_error: -0.1,
            lin_vel_z: -1.0,
            ang_vel_xy: -0.4,
            orientation: -2.0,
            torques: 0.0,
            torque_limits: 0.0,
            collision: -10.0,
            feet_height: 2.0,
        }
    }

    /// Terms with a non-zero weight, in table order.
    pub fn active(&self) -> impl Iterator<Item = RewardTerm> + '_ {
        RewardTerm::ALL
            .into_iter()
            .filter(move |&t| self.get(t) != 0.0)
    }
}

// ---------------------------------------------------------------------------------------------
// The terms (f_i, unweighted).

/// alive: 1 every step (no termination penalty is configured).
pub fn alive() -> f64 {
    1.0
}

/// tracking_demo_dof_pos: exp(−0.7·‖q_S − q̂_S‖₂); `q_ref[i]` is the reference of DoF
/// `tracked[i]`.
///
/// # Panics
/// If `tracked` and `q_ref` differ in length or an index is out of `q`.
pub fn tracking_demo_dof_pos(q: &[f64], tracked: &[usize], q_ref: &[f64]) -> f64 {
    assert_eq!(tracked.len(), q_ref.len(), "tracked DoFs vs references");
    let sq: f64 = tracked
        .iter()
        .zip(q_ref)
        .map(|(&j, &r)| (q[j] - r).powi(2))
        .sum();
    (-0.7 * sq.sqrt()).exp()
}

/// tracking_demo_key_body: exp(−‖P − P̂‖₂) over all concatenated key-body coordinates \[m\]
/// (see [`key_body_targets`] for P̂).
///
/// # Panics
/// If the lengths differ.
pub fn tracking_demo_key_body(p: &[f64], p_ref: &[f64]) -> f64 {
    (-l2_diff(p, p_ref)).exp()
}

/// P̂ of tracking_demo_key_body: the reference key bodies moved horizontally onto the robot,
/// P̂_k = R(q̂_root)·p̂_k,local + (x_root, y_root, ẑ_root). With world-frame reference key bodies
/// p̂_k that is p̂_k + (x_root − x̂_root, y_root − ŷ_root, 0), since R(q̂_root)·p̂_k,local =
/// p̂_k − p̂_root. The robot's own height does not enter: a sagging robot is penalised.
///
/// # Panics
/// If `out` and `ref_keypoints` differ in length or it is not a multiple of 3.
pub fn key_body_targets(
    ref_keypoints: &[f64],
    ref_root_position: &[f64; 3],
    robot_root_position: &[f64; 3],
    out: &mut [f64],
) {
    assert_eq!(
        ref_keypoints.len(),
        out.len(),
        "reference vs output key bodies"
    );
    assert!(
        ref_keypoints.len().is_multiple_of(3),
        "key bodies are 3 coordinates each"
    );
    let shift = [
        robot_root_position[0] - ref_root_position[0],
        robot_root_position[1] - ref_root_position[1],
        0.0,
    ];
    for (o, p) in out.chunks_exact_mut(3).zip(ref_keypoints.chunks_exact(3)) {
        for i in 0..3 {
            o[i] = p[i] + shift[i];
        }
    }
}

/// tracking_lin_vel: exp(−4·‖v_b − v̂_local‖₂), base-frame velocity against the reference root
/// velocity in the reference root frame \[m/s\].
pub fn tracking_lin_vel(v_b: &[f64; 3], v_ref_local: &[f64; 3]) -> f64 {
    (-4.0 * l2_diff(v_b, v_ref_local)).exp()
}

/// tracking_demo_roll_pitch: exp(−‖(φ, θ) − (φ̂, θ̂)‖₂) \[rad\].
pub fn tracking_demo_roll_pitch(roll_pitch: &[f64; 2], roll_pitch_ref: &[f64; 2]) -> f64 {
    (-l2_diff(roll_pitch, roll_pitch_ref)).exp()
}

/// tracking_demo_yaw: exp(−|ψ̂ − ψ|) \[rad\]. The difference is deliberately **not** wrapped to
/// \[−π, π\] (the training code's quirk): across ±π the term saturates near 0.
pub fn tracking_demo_yaw(yaw: f64, yaw_ref: f64) -> f64 {
    (-(yaw_ref - yaw).abs()).exp()
}

/// Filtered foot contact c̃ = c ∨ c_prev with c = ‖F‖ > 2 N (a strict inequality).
pub fn foot_contact(force: &[f64; 3]) -> bool {
    norm(force) > CONTACT_FORCE_THRESHOLD
}

/// feet_air_time, updating `air_time` \[s\] in place: a touchdown is a filtered contact with a
/// positive air time *before* this step's increment; then every t_f grows by dt; the reward is
/// Σ (t_f − 0.5) over touchdowns with the *incremented* t_f; finally t_f ← 0 where in contact.
///
/// # Panics
/// If the lengths differ.
pub fn feet_air_time(air_time: &mut [f64], contact_filt: &[bool], dt: f64) -> f64 {
    assert_eq!(air_time.len(), contact_filt.len(), "air times vs contacts");
    let mut reward = 0.0;
    for (t, &c) in air_time.iter_mut().zip(contact_filt) {
        let first_contact = *t > 0.0 && c;
        *t += dt;
        if first_contact {
            reward += *t - FEET_AIR_TIME_TARGET;
        }
        if c {
            *t = 0.0;
        }
    }
    reward
}

/// feet_drag: Σ_f c̃_f·(|v_x| + |v_y| + |v_z|), world foot velocities \[m/s\].
///
/// # Panics
/// If the lengths differ.
pub fn feet_drag(contact_filt: &[bool], foot_vel: &[[f64; 3]]) -> f64 {
    assert_eq!(
        contact_filt.len(),
        foot_vel.len(),
        "contacts vs foot velocities"
    );
    contact_filt
        .iter()
        .zip(foot_vel)
        .filter(|(&c, _)| c)
        .map(|(_, v)| v.iter().map(|x| x.abs()).sum::<f64>())
        .sum()
}

/// feet_force: n = ‖(F_z,f)_f‖₂ \[N\]; 0 below 500 N, n − 500 above, and exactly 500 N stays 500
/// (the training code zeroes `< 500` and subtracts on `> 500`).
pub fn feet_force(foot_forces: &[[f64; 3]]) -> f64 {
    let n = foot_forces.iter().map(|f| f[2] * f[2]).sum::<f64>().sqrt();
    if n < FEET_FORCE_LIMIT {
        0.0
    } else if n > FEET_FORCE_LIMIT {
        n - FEET_FORCE_LIMIT
    } else {
        n
    }
}

/// feet_stumble: 1 if any foot pushes sideways harder than 4× its vertical force, else 0.
pub fn feet_stumble(foot_forces: &[[f64; 3]]) -> f64 {
    let stumbles = foot_forces
        .iter()
        .any(|f| f[0].hypot(f[1]) > STUMBLE_RATIO * f[2].abs());
    f64::from(u8::from(stumbles))
}

/// dof_acc: Σ_j ((q̇_prev,j − q̇_j)/dt)² over all DoFs \[(rad/s²)²\].
///
/// # Panics
/// If the lengths differ.
pub fn dof_acc(qd_prev: &[f64], qd: &[f64], dt: f64) -> f64 {
    assert_eq!(
        qd_prev.len(),
        qd.len(),
        "previous vs current joint velocities"
    );
    qd_prev
        .iter()
        .zip(qd)
        .map(|(p, v)| ((p - v) / dt).powi(2))
        .sum()
}

/// action_rate: ‖a_prev − a‖₂ of the clipped actions (the L2 norm, not its square).
///
/// # Panics
/// If the lengths differ.
pub fn action_rate(action_prev: &[f64], action: &[f64]) -> f64 {
    l2_diff(action_prev, action)
}

/// energy: ‖(τ_j·q̇_j)_j‖₂, the L2 norm of the per-joint mechanical power \[W\].
///
/// # Panics
/// If the lengths differ.
pub fn energy(torques: &[f64], qd: &[f64]) -> f64 {
    assert_eq!(torques.len(), qd.len(), "torques vs joint velocities");
    torques
        .iter()
        .zip(qd)
        .map(|(t, v)| (t * v).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// dof_pos_limits: Σ_j distance of q_j outside its soft range m ± 0.5·0.95·(hi − lo),
/// m = (lo + hi)/2. A joint without a finite range on both sides is not penalised.
///
/// # Panics
/// If the lengths differ.
pub fn dof_pos_limits(q: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    assert_eq!(q.len(), lo.len(), "positions vs lower limits");
    assert_eq!(q.len(), hi.len(), "positions vs upper limits");
    q.iter()
        .zip(lo.iter().zip(hi))
        .filter(|(_, (l, h))| l.is_finite() && h.is_finite())
        .map(|(&q, (&l, &h))| {
            let m = 0.5 * (l + h);
            let half = 0.5 * SOFT_DOF_POS_LIMIT * (h - l);
            (m - half - q).max(0.0) + (q - (m + half)).max(0.0)
        })
        .sum()
}

/// dof_error: Σ_{j ∈ dofs} (q_j − q0_j)² over the legs and torso (SignBot: DoFs 0–10).
///
/// # Panics
/// If `q` and `q_default` differ in length or an index is out of range.
pub fn dof_error(q: &[f64], q_default: &[f64], dofs: &[usize]) -> f64 {
    assert_eq!(q.len(), q_default.len(), "positions vs default pose");
    dofs.iter().map(|&j| (q[j] - q_default[j]).powi(2)).sum()
}

/// lin_vel_z: v_b,z² \[(m/s)²\].
pub fn lin_vel_z(v_b: &[f64; 3]) -> f64 {
    v_b[2] * v_b[2]
}

/// ang_vel_xy: ω_b,x² + ω_b,y² \[(rad/s)²\].
pub fn ang_vel_xy(omega_b: &[f64; 3]) -> f64 {
    omega_b[0] * omega_b[0] + omega_b[1] * omega_b[1]
}

/// orientation: g_b,x² + g_b,y², g_b the unit gravity direction in the base frame.
pub fn orientation(gravity_b: &[f64; 3]) -> f64 {
    gravity_b[0] * gravity_b[0] + gravity_b[1] * gravity_b[1]
}

/// torques: Σ_j τ_j² \[(N·m)²\].
pub fn torques(torques: &[f64]) -> f64 {
    torques.iter().map(|t| t * t).sum()
}

/// torque_limits: Σ_j max(|τ_j| − 0.4·τ_lim,j, 0) with τ_lim = 0.8·effort \[N·m\]. An infinite
/// effort never penalises.
///
/// # Panics
/// If the lengths differ.
pub fn torque_limits(torques: &[f64], effort: &[f64]) -> f64 {
    assert_eq!(torques.len(), effort.len(), "torques vs effort limits");
    torques
        .iter()
        .zip(effort)
        .map(|(t, e)| (t.abs() - SOFT_TORQUE_LIMIT * (TORQUE_LIMIT_FRACTION * e)).max(0.0))
        .sum()
}

/// collision: how many of the given bodies (those [`is_collision_body`] selects) have a contact
/// force norm above 0.1 N.
pub fn collision(body_forces: &[[f64; 3]]) -> f64 {
    body_forces
        .iter()
        .filter(|f| norm(f) > COLLISION_FORCE_THRESHOLD)
        .count() as f64
}

/// Whether ExBody's collision term watches the body `name` (shoulders, elbows, hips).
pub fn is_collision_body(name: &str) -> bool {
    ["shoulder", "elbow", "hip"]
        .iter()
        .any(|part| name.contains(part))
}

/// feet_height: min(‖(z_f)_f‖₂ − 0.2, 0), z_f the world height of the foot bodies \[m\].
pub fn feet_height(foot_heights: &[f64]) -> f64 {
    let n = foot_heights.iter().map(|z| z * z).sum::<f64>().sqrt();
    (n - FEET_HEIGHT_TARGET).min(0.0)
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn l2_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "vectors of different lengths");
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

// ---------------------------------------------------------------------------------------------
// The evaluator.

/// Everything one policy step's reward reads, after the physics sub-steps. Joint slices are in
/// canonical DoF order and all of one length; feet slices are one entry per foot, in the same
/// foot order every step.
#[derive(Debug, Clone, Copy)]
pub struct RewardInput<'a> {
    /// Joint positions q \[rad or m\].
    pub q: &'a [f64],
    /// Joint velocities q̇ \[rad/s or m/s\].
    pub qd: &'a [f64],
    /// Joint velocities at the previous policy step.
    pub qd_prev: &'a [f64],
    /// Default pose q0.
    pub q_default: &'a [f64],
    /// Applied joint torques τ \[N·m or N\] (last sub-step).
    pub torques: &'a [f64],
    /// Effort limits (URDF `effort`, +∞ where none) \[N·m or N\].
    pub effort: &'a [f64],
    /// Lower position limits (−∞ where none).
    pub q_lo: &'a [f64],
    /// Upper position limits (+∞ where none).
    pub q_hi: &'a [f64],
    /// The tracked DoF subset S (SignBot: 19 DoFs, legs without ankles, torso, arms).
    pub tracked_dofs: &'a [usize],
    /// Reference positions q̂ of `tracked_dofs`, same order (current reference).
    pub q_ref_tracked: &'a [f64],
    /// DoFs dof_error penalises (legs and torso; SignBot: 0–10).
    pub lower_dofs: &'a [usize],
    /// Key-body world positions P, `3·K` \[m\].
    pub key_body_pos: &'a [f64],
    /// Reference key-body positions P̂, `3·K` (see [`key_body_targets`]) \[m\].
    pub key_body_pos_ref: &'a [f64],
    /// Base linear velocity in the base frame v_b \[m/s\].
    pub base_lin_vel: [f64; 3],
    /// Reference root linear velocity in the reference root frame v̂_local \[m/s\].
    pub lin_vel_ref_local: [f64; 3],
    /// Base angular velocity in the base frame ω_b \[rad/s\].
    pub base_ang_vel: [f64; 3],
    /// Unit gravity direction in the base frame g_b.
    pub projected_gravity: [f64; 3],
    /// Robot base roll, pitch, yaw \[rad\].
    pub rpy: [f64; 3],
    /// Reference root roll, pitch, yaw \[rad\].
    pub rpy_ref: [f64; 3],
    /// Contact force on each foot, world frame \[N\].
    pub foot_forces: &'a [[f64; 3]],
    /// Linear velocity of each foot, world frame \[m/s\].
    pub foot_vel: &'a [[f64; 3]],
    /// World height of each foot body \[m\].
    pub foot_heights: &'a [f64],
    /// Contact forces of the collision bodies ([`is_collision_body`]), world frame \[N\].
    pub collision_forces: &'a [[f64; 3]],
    /// The clipped action of this step.
    pub action: &'a [f64],
    /// The clipped action of the previous step.
    pub action_prev: &'a [f64],
}

/// One step's reward, term by term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardStep {
    /// f_i per term ([`RewardTerm::index`]); `None` for skipped (zero-weight) terms.
    pub values: [Option<f64>; RewardTerm::COUNT],
    /// (w_i·dt)·f_i per term; 0 for skipped terms.
    pub contributions: [f64; RewardTerm::COUNT],
    /// Σ contributions, before the clip.
    pub unclipped: f64,
    /// max(unclipped, −0.5): the step's reward.
    pub total: f64,
}

impl RewardStep {
    /// f_i of `term`, `None` if it was skipped.
    pub fn value(&self, term: RewardTerm) -> Option<f64> {
        self.values[term.index()]
    }

    /// (w_i·dt)·f_i of `term` (0 if skipped).
    pub fn contribution(&self, term: RewardTerm) -> f64 {
        self.contributions[term.index()]
    }

    /// Whether the −0.5 floor replaced the sum.
    pub fn clipped(&self) -> bool {
        self.total != self.unclipped
    }

    /// (term, f_i, (w_i·dt)·f_i) for the evaluated terms, in table order.
    pub fn iter(&self) -> impl Iterator<Item = (RewardTerm, f64, f64)> + '_ {
        RewardTerm::ALL
            .into_iter()
            .filter_map(move |t| self.value(t).map(|v| (t, v, self.contributions[t.index()])))
    }
}

/// The reward evaluator of one environment: weights, dt, and the state that crosses steps
/// (feet air time, previous raw contacts).
#[derive(Debug, Clone, PartialEq)]
pub struct RewardState {
    weights: RewardWeights,
    dt: f64,
    air_time: Vec<f64>,
    last_contacts: Vec<bool>,
    contact_filt: Vec<bool>,
}

impl RewardState {
    /// An evaluator for `feet` feet with policy step `dt` \[s\] (SignBot: [`POLICY_DT`]).
    pub fn new(weights: RewardWeights, dt: f64, feet: usize) -> Result<Self, ControlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::InvalidConfig {
                what: "reward dt".into(),
                detail: format!("{dt} s; it must be positive and finite"),
            });
        }
        if let Some(t) = RewardTerm::ALL
            .into_iter()
            .find(|&t| !weights.get(t).is_finite())
        {
            return Err(ControlError::InvalidConfig {
                what: "reward weights".into(),
                detail: format!("{t} = {}", weights.get(t)),
            });
        }
        Ok(Self {
            weights,
            dt,
            air_time: vec![0.0; feet],
            last_contacts: vec![false; feet],
            contact_filt: vec![false; feet],
        })
    }

    /// The weights (unscaled).
    pub fn weights(&self) -> &RewardWeights {
        &self.weights
    }

    /// The policy step \[s\].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Feet air times t_f \[s\].
    pub fn air_time(&self) -> &[f64] {
        &self.air_time
    }

    /// The filtered contacts c̃ of the last evaluated step.
    pub fn contacts(&self) -> &[bool] {
        &self.contact_filt
    }

    /// Starts an episode: no air time, no remembered contact.
    pub fn reset(&mut self) {
        self.air_time.fill(0.0);
        self.last_contacts.fill(false);
        self.contact_filt.fill(false);
    }

    /// Evaluates one policy step. On error (inconsistent sizes, a non-finite input or term) the
    /// state is left as it was.
    pub fn step(&mut self, input: &RewardInput<'_>) -> Result<RewardStep, ControlError> {
        self.check_sizes(input)?;
        check_finite(input)?;

        let contacts: Vec<bool> = input.foot_forces.iter().map(foot_contact).collect();
        let contact_filt: Vec<bool> = contacts
            .iter()
            .zip(&self.last_contacts)
            .map(|(&c, &prev)| c || prev)
            .collect();
        let mut air_time = self.air_time.clone();

        let mut values = [None; RewardTerm::COUNT];
        let mut contributions = [0.0; RewardTerm::COUNT];
        let mut unclipped = 0.0;
        for term in self.weights.active() {
            let f = self.term(term, input, &contact_filt, &mut air_time);
            if !f.is_finite() {
                return Err(ControlError::NonFinite {
                    what: format!("reward term {term}"),
                    detail: format!("{f} from finite inputs (overflow)"),
                });
            }
            let c = self.weights.get(term) * self.dt * f;
            values[term.index()] = Some(f);
            contributions[term.index()] = c;
            unclipped += c;
        }
        if !unclipped.is_finite() {
            return Err(ControlError::NonFinite {
                what: "reward total".into(),
                detail: format!("{unclipped} (overflow)"),
            });
        }

        self.air_time = air_time;
        self.last_contacts = contacts;
        self.contact_filt = contact_filt;
        Ok(RewardStep {
            values,
            contributions,
            unclipped,
            total: unclipped.max(REWARD_CLIP_MIN),
        })
    }

    fn term(
        &self,
        term: RewardTerm,
        x: &RewardInput<'_>,
        contact_filt: &[bool],
        air_time: &mut [f64],
    ) -> f64 {
        match term {
            RewardTerm::Alive => alive(),
            RewardTerm::TrackingDemoDofPos => {
                tracking_demo_dof_pos(x.q, x.tracked_dofs, x.q_ref_tracked)
            }
            RewardTerm::TrackingDemoKeyBody => {
                tracking_demo_key_body(x.key_body_pos, x.key_body_pos_ref)
            }
            RewardTerm::TrackingLinVel => tracking_lin_vel(&x.base_lin_vel, &x.lin_vel_ref_local),
            RewardTerm::TrackingDemoRollPitch => {
                tracking_demo_roll_pitch(&[x.rpy[0], x.rpy[1]], &[x.rpy_ref[0], x.rpy_ref[1]])
            }
            RewardTerm::TrackingDemoYaw => tracking_demo_yaw(x.rpy[2], x.rpy_ref[2]),
            RewardTerm::FeetAirTime => feet_air_time(air_time, contact_filt, self.dt),
            RewardTerm::FeetDrag => feet_drag(contact_filt, x.foot_vel),
            RewardTerm::FeetForce => feet_force(x.foot_forces),
            RewardTerm::FeetStumble => feet_stumble(x.foot_forces),
            RewardTerm::DofAcc => dof_acc(x.qd_prev, x.qd, self.dt),
            RewardTerm::ActionRate => action_rate(x.action_prev, x.action),
            RewardTerm::Energy => energy(x.torques, x.qd),
            RewardTerm::DofPosLimits => dof_pos_limits(x.q, x.q_lo, x.q_hi),
            RewardTerm::DofError => dof_error(x.q, x.q_default, x.lower_dofs),
            RewardTerm::LinVelZ => lin_vel_z(&x.base_lin_vel),
            RewardTerm::AngVelXy => ang_vel_xy(&x.base_ang_vel),
            RewardTerm::Orientation => orientation(&x.projected_gravity),
            RewardTerm::Torques => torques(x.torques),
            RewardTerm::TorqueLimits => torque_limits(x.torques, x.effort),
            RewardTerm::Collision => collision(x.collision_forces),
            RewardTerm::FeetHeight => feet_height(x.foot_heights),
        }
    }

    fn check_sizes(&self, x: &RewardInput<'_>) -> Result<(), ControlError> {
        let bad = |detail: String| ControlError::InvalidConfig {
            what: "reward input".into(),
            detail,
        };
        let n = x.q.len();
        for (name, len) in [
            ("qd", x.qd.len()),
            ("qd_prev", x.qd_prev.len()),
            ("q_default", x.q_default.len()),
            ("torques", x.torques.len()),
            ("effort", x.effort.len()),
            ("q_lo", x.q_lo.len()),
            ("q_hi", x.q_hi.len()),
        ] {
            if len != n {
                return Err(bad(format!("{name} has {len} values, q has {n}")));
            }
        }
        for (name, dofs) in [
            ("tracked_dofs", x.tracked_dofs),
            ("lower_dofs", x.lower_dofs),
        ] {
            if let Some(&j) = dofs.iter().find(|&&j| j >= n) {
                return Err(bad(format!("{name} names DoF {j}, the robot has {n}")));
            }
        }
        if x.q_ref_tracked.len() != x.tracked_dofs.len() {
            return Err(bad(format!(
                "q_ref_tracked has {} values for {} tracked DoFs",
                x.q_ref_tracked.len(),
                x.tracked_dofs.len()
            )));
        }
        if x.key_body_pos.len() != x.key_body_pos_ref.len()
            || !x.key_body_pos.len().is_multiple_of(3)
        {
            return Err(bad(format!(
                "key_body_pos has {} values, key_body_pos_ref {} (3 per key body)",
                x.key_body_pos.len(),
                x.key_body_pos_ref.len()
            )));
        }
        let feet = self.air_time.len();
        for (name, len) in [
            ("foot_forces", x.foot_forces.len()),
            ("foot_vel", x.foot_vel.len()),
            ("foot_heights", x.foot_heights.len()),
        ] {
            if len != feet {
                return Err(bad(format!("{name} has {len} feet, the evaluator {feet}")));
            }
        }
        if x.action.len() != x.action_prev.len() {
            return Err(bad(format!(
                "action has {} values, action_prev {}",
                x.action.len(),
                x.action_prev.len()
            )));
        }
        if let Some(j) = (0..n).find(|&j| x.q_lo[j] > x.q_hi[j]) {
            return Err(bad(format!(
                "DoF {j}: lower limit {} above upper limit {}",
                x.q_lo[j], x.q_hi[j]
            )));
        }
        if let Some(j) = (0..n).find(|&j| x.effort[j] <= 0.0) {
            return Err(bad(format!("DoF {j}: effort limit {} ≤ 0", x.effort[j])));
        }
        Ok(())
    }
}

/// What [`check_finite`] asks of one input field.
enum Field<'a> {
    /// Every element finite.
    Finite(&'a [f64]),
    /// No NaN; ±∞ means "no limit".
    NotNan(&'a [f64]),
    /// Every component of every vector finite.
    Vectors(&'a [[f64; 3]]),
}

/// The first non-finite input, in [`RewardInput`]'s field order.
fn check_finite(x: &RewardInput<'_>) -> Result<(), ControlError> {
    use Field::{Finite, NotNan, Vectors};
    let fields = [
        ("q", Finite(x.q)),
        ("qd", Finite(x.qd)),
        ("qd_prev", Finite(x.qd_prev)),
        ("q_default", Finite(x.q_default)),
        ("torques", Finite(x.torques)),
        ("effort", NotNan(x.effort)),
        ("q_lo", NotNan(x.q_lo)),
        ("q_hi", NotNan(x.q_hi)),
        ("q_ref_tracked", Finite(x.q_ref_tracked)),
        ("key_body_pos", Finite(x.key_body_pos)),
        ("key_body_pos_ref", Finite(x.key_body_pos_ref)),
        ("base_lin_vel", Finite(&x.base_lin_vel)),
        ("lin_vel_ref_local", Finite(&x.lin_vel_ref_local)),
        ("base_ang_vel", Finite(&x.base_ang_vel)),
        ("projected_gravity", Finite(&x.projected_gravity)),
        ("rpy", Finite(&x.rpy)),
        ("rpy_ref", Finite(&x.rpy_ref)),
        ("foot_forces", Vectors(x.foot_forces)),
        ("foot_vel", Vectors(x.foot_vel)),
        ("foot_heights", Finite(x.foot_heights)),
        ("collision_forces", Vectors(x.collision_forces)),
        ("action", Finite(x.action)),
        ("action_prev", Finite(x.action_prev)),
    ];
    for (what, field) in fields {
        let detail = match field {
            Finite(v) => v
                .iter()
                .position(|v| !v.is_finite())
                .map(|i| format!("element {i} is {}", v[i])),
            NotNan(v) => v
                .iter()
                .position(|v| v.is_nan())
                .map(|i| format!("element {i} is NaN")),
            Vectors(v) => v
                .iter()
                .position(|f| f.iter().any(|c| !c.is_finite()))
                .map(|i| format!("entry {i} is {:?}", v[i])),
        };
        if let Some(detail) = detail {
            return Err(ControlError::NonFinite {
                what: what.into(),
                detail,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) {
        assert!(
            (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
            "{a} vs expected {b}"
        );
    }

    // ---- names and weights ----

    #[test]
    fn term_names_are_stable_unique_snake_case() {
        assert_eq!(RewardTerm::ALL.len(), RewardTerm::COUNT);
        for (i, t) in RewardTerm::ALL.into_iter().enumerate() {
            assert_eq!(t.index(), i);
            let name = t.name();
            assert!(name.chars().all(|c| c.is_ascii_lowercase() || c == '_'));
            assert_eq!(RewardTerm::from_name(name), Some(t));
            assert_eq!(t.to_string(), name);
        }
        let mut names: Vec<_> = RewardTerm::ALL.iter().map(|t| t.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), RewardTerm::COUNT);
        assert_eq!(RewardTerm::Alive.name(), "alive");
        assert_eq!(
            RewardTerm::TrackingDemoDofPos.name(),
            "tracking_demo_dof_pos"
        );
        assert_eq!(RewardTerm::FeetAirTime.name(), "feet_air_time");
        assert_eq!(RewardTerm::TorqueLimits.name(), "torque_limits");
        assert_eq!(RewardTerm::from_name("nope"), None);
    }

    #[test]
    fn weights_serialise_under_the_term_names() {
        let w = RewardWeights::signbot();
        let json = serde_json::to_value(w).unwrap();
        let obj = json.as_object().unwrap();
        assert_eq!(obj.len(), RewardTerm::COUNT);
        for t in RewardTerm::ALL {
            assert_eq!(obj[t.name()].as_f64(), Some(w.get(t)), "{t}");
        }
        let back: RewardWeights = serde_json::from_value(json).unwrap();
        assert_eq!(back, w);
        let mut extra = serde_json::to_value(RewardWeights::exbody()).unwrap();
        extra["termination"] = serde_json::json!(-200.0);
        assert!(serde_json::from_value::<RewardWeights>(extra).is_err());
    }

    #[test]
    fn weight_tables_match_the_paper() {
        let sb = RewardWeights::signbot();
        let ex = RewardWeights::exbody();
        let sb_expected = [
            1.0, 5.0, 6.0, 6.0, 1.0, 1.0, 10.0, -0.1, -3e-3, -2.0, -3e-7, -0.1, -1e-3, -10.0, -0.1,
            -1.0, -0.4, -5.0, -1e-5, -0.2, 0.0, 0.0,
        ];
        let ex_expected = [
            1.0, 3.0, 2.0, 6.0, 1.0, 1.0, 10.0, -0.1, -3e-3, -2.0, -3e-7, -0.1, -1e-3, -10.0, -0.1,
            -1.0, -0.4, -2.0, 0.0, 0.0, -10.0, 2.0,
        ];
        for (i, t) in RewardTerm::ALL.into_iter().enumerate() {
            assert_eq!(sb.get(t), sb_expected[i], "SignBot {t}");
            assert_eq!(ex.get(t), ex_expected[i], "ExBody {t}");
        }
        assert_eq!(sb.active().count(), 20);
        assert!(!sb.active().any(|t| t == RewardTerm::Collision));
        let mut w = sb;
        w.set(RewardTerm::FeetHeight, 2.0);
        assert_eq!(w.feet_height, 2.0);
    }

    // ---- the terms, worked by hand ----

    #[test]
    fn alive_is_one() {
        assert_eq!(alive(), 1.0);
    }

    #[test]
    fn tracking_demo_dof_pos_uses_the_subset_and_coefficient_0_7() {
        // Untracked DoFs 0 and 2 are far off and must not count; errors 0.3 and 0.4 → norm 0.5.
        let q = [5.0, 0.5, -5.0, 0.9];
        close(
            tracking_demo_dof_pos(&q, &[1, 3], &[0.2, 0.5]),
            (-0.35f64).exp(),
        );
        close(tracking_demo_dof_pos(&q, &[1, 3], &[0.5, 0.9]), 1.0);
    }

    #[test]
    fn tracking_demo_key_body_is_exp_of_l2_norm() {
        let p = [0.3, 0.0, 1.0, 0.0, 0.4, 1.0];
        let p_ref = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
        close(tracking_demo_key_body(&p, &p_ref), (-0.5f64).exp());
    }

    #[test]
    fn key_body_targets_take_robot_xy_and_reference_height() {
        let mut out = [0.0; 6];
        key_body_targets(
            &[1.2, 2.0, 1.5, 0.8, 2.3, 0.1],
            &[1.0, 2.0, 1.0],
            &[0.5, 2.5, 0.9],
            &mut out,
        );
        let expected = [0.7, 2.5, 1.5, 0.3, 2.8, 0.1];
        for (o, e) in out.iter().zip(expected) {
            close(*o, e);
        }
    }

    #[test]
    fn tracking_lin_vel_has_coefficient_4() {
        // Difference (0.3, 0, 0.4): norm 0.5 → exp(−2).
        close(
            tracking_lin_vel(&[0.3, 0.1, 0.0], &[0.0, 0.1, -0.4]),
            (-2.0f64).exp(),
        );
    }

    #[test]
    fn tracking_demo_roll_pitch_is_exp_of_l2_norm() {
        close(
            tracking_demo_roll_pitch(&[0.1, -0.2], &[0.4, 0.2]),
            (-0.5f64).exp(),
        );
    }

    #[test]
    fn tracking_demo_yaw_is_not_wrapped() {
        close(tracking_demo_yaw(0.2, -0.1), (-0.3f64).exp());
        // 3.1 vs −3.1 is 0.083 rad apart on the circle, but the term sees 6.2 rad.
        close(tracking_demo_yaw(3.1, -3.1), (-6.2f64).exp());
        assert!(tracking_demo_yaw(3.1, -3.1) < 0.003);
    }

    #[test]
    fn foot_contact_needs_more_than_2_newtons() {
        assert!(!foot_contact(&[0.0, 0.0, 2.0]));
        assert!(foot_contact(&[0.0, 0.0, 2.001]));
        // The norm counts, not F_z: a sideways 3 N push is contact.
        assert!(foot_contact(&[3.0, 0.0, 0.0]));
    }

    #[test]
    fn feet_air_time_first_contact_uses_old_time_reward_uses_updated_time() {
        // Foot 0: in contact with no air time → no touchdown (the updated 0.02 would count).
        // Foot 1: lands after 0.6 s → reward uses 0.6 + dt = 0.62: 0.62 − 0.5 = 0.12.
        let mut t = [0.0, 0.6];
        close(feet_air_time(&mut t, &[true, true], 0.02), 0.62 - 0.5);
        assert_eq!(t, [0.0, 0.0]);
        // Foot 0 swinging keeps accumulating, foot 1 lands after a short swing (penalised).
        let mut t = [0.3, 0.1];
        close(feet_air_time(&mut t, &[false, true], 0.02), 0.12 - 0.5);
        close(t[0], 0.32);
        assert_eq!(t[1], 0.0);
    }

    #[test]
    fn feet_drag_counts_l1_velocity_of_feet_in_contact() {
        let v = [[0.1, -0.2, 0.3], [5.0, 5.0, 5.0]];
        close(feet_drag(&[true, false], &v), 0.6);
        close(feet_drag(&[true, true], &v), 15.6);
        assert_eq!(feet_drag(&[false, false], &v), 0.0);
    }

    #[test]
    fn feet_force_threshold_500_and_its_boundary() {
        // ‖(250, 250)‖ = 353.6 N < 500 → 0.
        assert_eq!(feet_force(&[[0.0, 0.0, 250.0], [0.0, 0.0, 250.0]]), 0.0);
        // ‖(300, 400)‖ = 500 exactly: neither zeroed nor reduced.
        assert_eq!(feet_force(&[[9.0, 9.0, 300.0], [0.0, 0.0, 400.0]]), 500.0);
        // ‖(600, 800)‖ = 1000 → 500; horizontal components do not count.
        close(
            feet_force(&[[100.0, 0.0, 600.0], [0.0, -50.0, 800.0]]),
            500.0,
        );
        close(feet_force(&[[0.0, 0.0, 0.0], [0.0, 0.0, -501.0]]), 1.0);
    }

    #[test]
    fn feet_stumble_compares_horizontal_with_four_times_vertical() {
        // ‖F_xy‖ = 5: above 4·1.2 = 4.8, not above 4·1.25 = 5.
        assert_eq!(feet_stumble(&[[0.0, 0.0, 300.0], [3.0, 4.0, 1.2]]), 1.0);
        assert_eq!(feet_stumble(&[[3.0, 4.0, -1.2]]), 1.0);
        assert_eq!(feet_stumble(&[[0.0, 0.0, 300.0], [3.0, 4.0, 1.25]]), 0.0);
        // Both feet stumbling still counts once.
        assert_eq!(feet_stumble(&[[3.0, 4.0, 0.0], [3.0, 4.0, 0.0]]), 1.0);
    }

    #[test]
    fn dof_acc_is_squared_finite_difference() {
        // (1.0 − 1.2)/0.02 = −10 → 100; second joint unchanged.
        let f = dof_acc(&[1.0, -0.5], &[1.2, -0.5], 0.02);
        assert!((f - 100.0).abs() < 1e-9, "{f}");
    }

    #[test]
    fn action_rate_is_l2_not_squared() {
        assert_eq!(action_rate(&[0.0, 0.0], &[0.3, 0.4]), 0.5);
        close(action_rate(&[1.0, -1.0, 0.0], &[1.0, -1.0, 0.0]), 0.0);
    }

    #[test]
    fn energy_is_l2_of_power() {
        // Powers (3, −4): L2 5 (L1 would be 7, the squared sum 25).
        close(energy(&[10.0, -2.0], &[0.3, 2.0]), 5.0);
    }

    #[test]
    fn dof_pos_limits_soft_range_is_95_percent() {
        // [−1, 1] → soft [−0.95, 0.95]; [0, 2] → soft [0.05, 1.95].
        let lo = [-1.0, -1.0, -1.0, 0.0];
        let hi = [1.0, 1.0, 1.0, 2.0];
        close(
            dof_pos_limits(&[0.97, 0.9, 0.0, 0.0], &lo, &hi),
            0.02 + 0.05,
        );
        close(dof_pos_limits(&[-1.2, 0.0, 0.0, 1.0], &lo, &hi), 0.25);
        assert_eq!(dof_pos_limits(&[0.95, -0.95, 0.0, 1.95], &lo, &hi), 0.0);
        // A continuous joint has no range to leave.
        let inf = f64::INFINITY;
        assert_eq!(dof_pos_limits(&[100.0], &[-inf], &[inf]), 0.0);
    }

    #[test]
    fn dof_error_covers_only_the_given_dofs() {
        let q = [0.1, -0.4, 0.8, 0.5];
        let q0 = [0.0, -0.4, 0.6, 0.0];
        close(dof_error(&q, &q0, &[0, 1, 2]), 0.01 + 0.04);
    }

    #[test]
    fn base_motion_terms() {
        close(lin_vel_z(&[1.0, 2.0, 0.3]), 0.09);
        close(ang_vel_xy(&[0.3, 0.4, 9.0]), 0.25);
        close(orientation(&[0.1, -0.2, -0.97]), 0.05);
        assert_eq!(orientation(&[0.0, 0.0, -1.0]), 0.0);
    }

    #[test]
    fn torques_is_sum_of_squares() {
        assert_eq!(torques(&[3.0, -4.0, 0.0]), 25.0);
    }

    #[test]
    fn torque_limits_soft_limit_is_0_4_of_0_8_effort() {
        // effort 100 → τ_lim 80 → penalised above 32 N·m.
        let effort = [100.0, 100.0, 100.0, f64::INFINITY];
        close(
            torque_limits(&[40.0, -30.0, -50.0, 1e6], &effort),
            8.0 + 18.0,
        );
        assert_eq!(torque_limits(&[32.0, -32.0, 0.0, 0.0], &effort), 0.0);
    }

    #[test]
    fn collision_counts_bodies_over_0_1_newton() {
        let f = [[0.0, 0.0, 0.05], [0.1, 0.0, 0.01], [0.0, 0.0, -3.0]];
        assert_eq!(collision(&f), 2.0);
        assert_eq!(collision(&[[0.1, 0.0, 0.0]]), 0.0);
        assert!(is_collision_body("left_shoulder_roll_link"));
        assert!(is_collision_body("right_elbow_link"));
        assert!(is_collision_body("left_hip_yaw_link"));
        assert!(!is_collision_body("left_knee_link"));
        assert!(!is_collision_body("torso_link"));
    }

    #[test]
    fn feet_height_penalises_below_0_2() {
        close(feet_height(&[0.06, 0.08]), -0.1);
        assert_eq!(feet_height(&[0.3, 0.0]), 0.0);
    }

    // ---- the evaluator ----

    const DOF: usize = 55;
    const TRACKED: [usize; 19] = [
        0, 1, 2, 3, 5, 6, 7, 8, 10, 11, 12, 13, 14, 15, 33, 34, 35, 36, 37,
    ];

    /// An H1 + Linker-hand sized input: 55 DoFs, 19 tracked, 11 actions, 12 key bodies, 2 feet.
    struct Fixture {
        q: Vec<f64>,
        qd: Vec<f64>,
        qd_prev: Vec<f64>,
        q_default: Vec<f64>,
        torques: Vec<f64>,
        effort: Vec<f64>,
        q_lo: Vec<f64>,
        q_hi: Vec<f64>,
        q_ref: Vec<f64>,
        lower: Vec<usize>,
        kb: Vec<f64>,
        kb_ref: Vec<f64>,
        v_b: [f64; 3],
        v_ref: [f64; 3],
        w_b: [f64; 3],
        g_b: [f64; 3],
        rpy: [f64; 3],
        rpy_ref: [f64; 3],
        foot_forces: Vec<[f64; 3]>,
        foot_vel: Vec<[f64; 3]>,
        foot_heights: Vec<f64>,
        collision: Vec<[f64; 3]>,
        action: Vec<f64>,
        action_prev: Vec<f64>,
    }

    impl Fixture {
        /// Standing still on the default pose exactly as the reference wants, 250 N per foot.
        fn standing() -> Self {
            let mut q_default = vec![0.0; DOF];
            q_default[..10]
                .copy_from_slice(&[0.0, 0.0, -0.4, 0.8, -0.4, 0.0, 0.0, -0.4, 0.8, -0.4]);
            let q_ref = TRACKED.iter().map(|&j| q_default[j]).collect();
            let mut effort = vec![20.0; DOF];
            effort[..11].copy_from_slice(&[
                200.0, 200.0, 200.0, 300.0, 40.0, 200.0, 200.0, 200.0, 300.0, 40.0, 200.0,
            ]);
            let kb: Vec<f64> = (0..36).map(|i| 0.1 * i as f64).collect();
            Self {
                q: q_default.clone(),
                qd: vec![0.0; DOF],
                qd_prev: vec![0.0; DOF],
                torques: vec![0.0; DOF],
                effort,
                q_lo: vec![-2.5; DOF],
                q_hi: vec![2.5; DOF],
                q_default,
                q_ref,
                lower: (0..11).collect(),
                kb_ref: kb.clone(),
                kb,
                v_b: [0.0; 3],
                v_ref: [0.0; 3],
                w_b: [0.0; 3],
                g_b: [0.0, 0.0, -1.0],
                rpy: [0.0, 0.0, 0.3],
                rpy_ref: [0.0, 0.0, 0.3],
                foot_forces: vec![[0.0, 0.0, 250.0]; 2],
                foot_vel: vec![[0.0; 3]; 2],
                foot_heights: vec![0.08, 0.08],
                collision: vec![[0.0; 3]; 10],
                action: vec![0.0; 11],
                action_prev: vec![0.0; 11],
            }
        }

        fn input(&self) -> RewardInput<'_> {
            RewardInput {
                q: &self.q,
                qd: &self.qd,
                qd_prev: &self.qd_prev,
                q_default: &self.q_default,
                torques: &self.torques,
                effort: &self.effort,
                q_lo: &self.q_lo,
                q_hi: &self.q_hi,
                tracked_dofs: &TRACKED,
                q_ref_tracked: &self.q_ref,
                lower_dofs: &self.lower,
                key_body_pos: &self.kb,
                key_body_pos_ref: &self.kb_ref,
                base_lin_vel: self.v_b,
                lin_vel_ref_local: self.v_ref,
                base_ang_vel: self.w_b,
                projected_gravity: self.g_b,
                rpy: self.rpy,
                rpy_ref: self.rpy_ref,
                foot_forces: &self.foot_forces,
                foot_vel: &self.foot_vel,
                foot_heights: &self.foot_heights,
                collision_forces: &self.collision,
                action: &self.action,
                action_prev: &self.action_prev,
            }
        }
    }

    fn signbot() -> RewardState {
        RewardState::new(RewardWeights::signbot(), POLICY_DT, 2).unwrap()
    }

    #[test]
    fn perfect_standing_earns_the_positive_weights_times_dt() {
        let mut r = signbot();
        let step = r.step(&Fixture::standing().input()).unwrap();
        // alive 1 + dof_pos 5 + key_body 6 + lin_vel 6 + roll_pitch 1 + yaw 1 = 20, × 0.02.
        close(step.total, 20.0 * 0.02);
        assert_eq!(step.total, step.unclipped);
        assert!(!step.clipped());
        for t in [
            RewardTerm::Alive,
            RewardTerm::TrackingDemoDofPos,
            RewardTerm::TrackingDemoKeyBody,
            RewardTerm::TrackingLinVel,
            RewardTerm::TrackingDemoRollPitch,
            RewardTerm::TrackingDemoYaw,
        ] {
            assert_eq!(step.value(t), Some(1.0), "{t}");
            close(step.contribution(t), RewardWeights::signbot().get(t) * 0.02);
        }
        // Every penalty is evaluated and exactly zero; ExBody-only terms are skipped.
        for t in [
            RewardTerm::FeetForce,
            RewardTerm::DofPosLimits,
            RewardTerm::Torques,
        ] {
            assert_eq!(step.value(t), Some(0.0), "{t}");
        }
        assert_eq!(step.value(RewardTerm::Collision), None);
        assert_eq!(step.value(RewardTerm::FeetHeight), None);
        assert_eq!(step.contribution(RewardTerm::FeetHeight), 0.0);
        assert_eq!(step.iter().count(), 20);
        assert_eq!(r.contacts(), &[true, true]);
    }

    #[test]
    fn perfect_standing_under_exbody_weights() {
        let mut r = RewardState::new(RewardWeights::exbody(), POLICY_DT, 2).unwrap();
        let step = r.step(&Fixture::standing().input()).unwrap();
        // Positives 1 + 3 + 2 + 6 + 1 + 1 = 14; feet at 8 cm: ‖(0.08, 0.08)‖ − 0.2 < 0, × 2.
        let feet = (0.08f64.hypot(0.08) - 0.2) * 2.0;
        close(step.total, (14.0 + feet) * 0.02);
        assert_eq!(step.value(RewardTerm::Collision), Some(0.0));
        assert_eq!(step.value(RewardTerm::Torques), None);
    }

    #[test]
    fn total_is_clipped_at_minus_half() {
        let mut x = Fixture::standing();
        // A 50 rad/s jump on the 11 policy joints: dof_acc = 11·(50/0.02)² = 6.875e7,
        // contributing −3e−7·0.02·6.875e7 = −0.4125: the total is −0.0125, not clipped.
        x.qd[..11].fill(50.0);
        let step = signbot().step(&x.input()).unwrap();
        close(step.value(RewardTerm::DofAcc).unwrap(), 6.875e7);
        close(step.total, 0.4 - 0.4125);
        assert!(!step.clipped());
        // 80 rad/s: 11·(80/0.02)² = 1.76e8 → −1.056; the sum −0.656 is clipped to −0.5.
        x.qd[..11].fill(80.0);
        let step = signbot().step(&x.input()).unwrap();
        close(step.unclipped, 0.4 - 1.056);
        assert_eq!(step.total, -0.5);
        assert!(step.clipped());
    }

    #[test]
    fn contact_filter_remembers_one_step_and_air_time_pays_on_touchdown() {
        let mut r = signbot();
        let mut x = Fixture::standing();
        // Step 1: both feet down.
        r.step(&x.input()).unwrap();
        // Step 2: left foot lifts and slides at 0.5 m/s in x; the filter still calls it in
        // contact, so feet_drag sees it and its air time is reset again.
        x.foot_forces[0] = [0.0; 3];
        x.foot_vel[0] = [0.5, 0.0, 0.0];
        let step = r.step(&x.input()).unwrap();
        assert_eq!(r.contacts(), &[true, true]);
        close(step.value(RewardTerm::FeetDrag).unwrap(), 0.5);
        assert_eq!(r.air_time(), &[0.0, 0.0]);
        // Steps 3..=31: in the air, 29 increments of dt.
        for _ in 3..=31 {
            let step = r.step(&x.input()).unwrap();
            assert_eq!(step.value(RewardTerm::FeetDrag), Some(0.0));
            assert_eq!(step.value(RewardTerm::FeetAirTime), Some(0.0));
        }
        assert_eq!(r.contacts(), &[false, true]);
        assert!((r.air_time()[0] - 29.0 * 0.02).abs() < 1e-12);
        // Step 32: touchdown after 30·dt = 0.6 s (updated time) → 0.6 − 0.5 = 0.1.
        x.foot_forces[0] = [0.0, 0.0, 250.0];
        x.foot_vel[0] = [0.0; 3];
        let step = r.step(&x.input()).unwrap();
        let f = step.value(RewardTerm::FeetAirTime).unwrap();
        assert!((f - 0.1).abs() < 1e-12, "{f}");
        close(step.contribution(RewardTerm::FeetAirTime), 10.0 * 0.02 * f);
        assert_eq!(r.air_time(), &[0.0, 0.0]);
    }

    #[test]
    fn reset_forgets_contacts_and_air_time() {
        let mut r = signbot();
        let mut x = Fixture::standing();
        r.step(&x.input()).unwrap();
        x.foot_forces[0] = [0.0; 3];
        r.step(&x.input()).unwrap();
        r.step(&x.input()).unwrap();
        assert!(r.air_time()[0] > 0.0);
        r.reset();
        assert_eq!(r.air_time(), &[0.0, 0.0]);
        // Without memory the lifted foot is out of contact at once.
        r.step(&x.input()).unwrap();
        assert_eq!(r.contacts(), &[false, true]);
    }

    #[test]
    fn zero_weight_terms_are_not_evaluated() {
        let mut w = RewardWeights::signbot();
        w.feet_air_time = 0.0;
        let mut r = RewardState::new(w, POLICY_DT, 2).unwrap();
        let mut x = Fixture::standing();
        x.foot_forces = vec![[0.0; 3]; 2];
        r.step(&x.input()).unwrap();
        let step = r.step(&x.input()).unwrap();
        assert_eq!(step.value(RewardTerm::FeetAirTime), None);
        // The training code never calls a dropped term, so its air time never advances.
        assert_eq!(r.air_time(), &[0.0, 0.0]);
    }

    #[test]
    fn non_finite_input_is_an_error_naming_it_and_leaves_the_state() {
        let mut r = signbot();
        let mut x = Fixture::standing();
        x.foot_forces[0] = [0.0; 3];
        r.step(&x.input()).unwrap();
        let before = r.clone();
        x.qd[3] = f64::NAN;
        x.action[0] = f64::INFINITY;
        match r.step(&x.input()) {
            Err(ControlError::NonFinite { what, detail }) => {
                assert_eq!(what, "qd");
                assert!(detail.contains('3'), "{detail}");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(r, before);
        x.qd[3] = 0.0;
        match r.step(&x.input()) {
            Err(ControlError::NonFinite { what, .. }) => assert_eq!(what, "action"),
            other => panic!("{other:?}"),
        }
        x.action[0] = 0.0;
        x.foot_vel[1][2] = f64::NEG_INFINITY;
        match r.step(&x.input()) {
            Err(ControlError::NonFinite { what, .. }) => assert_eq!(what, "foot_vel"),
            other => panic!("{other:?}"),
        }
        assert_eq!(r, before);
    }

    #[test]
    fn infinite_limits_mean_none_but_nan_limits_are_errors() {
        let mut x = Fixture::standing();
        // A continuous joint far from 0 with no effort limit.
        x.q_lo[20] = f64::NEG_INFINITY;
        x.q_hi[20] = f64::INFINITY;
        x.q[20] = 40.0;
        x.effort[20] = f64::INFINITY;
        let step = signbot().step(&x.input()).unwrap();
        assert_eq!(step.value(RewardTerm::DofPosLimits), Some(0.0));
        assert_eq!(step.value(RewardTerm::TorqueLimits), Some(0.0));
        x.q_hi[20] = f64::NAN;
        match signbot().step(&x.input()) {
            Err(ControlError::NonFinite { what, .. }) => assert_eq!(what, "q_hi"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn overflowing_term_is_an_error_not_an_infinite_reward() {
        let mut x = Fixture::standing();
        x.torques[0] = 1e200;
        match signbot().step(&x.input()) {
            Err(ControlError::NonFinite { what, .. }) => assert_eq!(what, "reward term torques"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn inconsistent_sizes_are_config_errors() {
        let mut r = signbot();
        let mut x = Fixture::standing();
        x.qd.pop();
        assert!(matches!(
            r.step(&x.input()),
            Err(ControlError::InvalidConfig { detail, .. }) if detail.contains("qd")
        ));
        let mut x = Fixture::standing();
        x.lower.push(DOF);
        assert!(matches!(
            r.step(&x.input()),
            Err(ControlError::InvalidConfig { detail, .. }) if detail.contains("lower_dofs")
        ));
        let mut x = Fixture::standing();
        x.foot_heights.push(0.1);
        assert!(r.step(&x.input()).is_err());
        let mut x = Fixture::standing();
        x.kb.pop();
        x.kb_ref.pop();
        assert!(r.step(&x.input()).is_err());
        let mut x = Fixture::standing();
        x.q_lo[4] = 3.0;
        assert!(r.step(&x.input()).is_err());
        assert!(r.step(&Fixture::standing().input()).is_ok());
    }

    #[test]
    fn evaluator_rejects_bad_dt_and_weights() {
        assert!(RewardState::new(RewardWeights::signbot(), 0.0, 2).is_err());
        assert!(RewardState::new(RewardWeights::signbot(), f64::NAN, 2).is_err());
        let mut w = RewardWeights::signbot();
        w.energy = f64::NAN;
        assert!(matches!(
            RewardState::new(w, POLICY_DT, 2),
            Err(ControlError::InvalidConfig { detail, .. }) if detail.contains("energy")
        ));
    }
}
