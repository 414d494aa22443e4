//! Damped least-squares inverse kinematics of one SMPL-X arm: the wrist frame to a target
//! position and orientation.
//!
//! The chain is shoulder (3 DoF, a ball joint updated by incremental rotations in the collar
//! frame), elbow (flexion about its local y axis and forearm twist about the forearm's axis,
//! `R_elbow = R_y(σ·flex) R_x(twist)`), wrist (flexion about its local z axis and deviation about
//! the flexed y axis, `R_wrist = R_z(σ·flex) R_y(σ·dev)`), σ = +1 for the right arm and −1 for the
//! left (the mirror). The Jacobian is geometric (exact for these joints); each step solves
//! `(JᵀWJ + λ²I + μI) Δq = JᵀW e − μ (q − q_pref)` with the orientation error weighted by
//! (0.1 m/rad)², and clamps the hinges to anatomical limits. Forward kinematics is the SDK's
//! [`HumanSkeleton::forward_into`].

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use signbot::motion::skeleton::HumanSkeleton;
use signbot::side::Side;
use signbot::spatial::Se3;

use super::math::{exp, log, set_joint};

/// Joint indices of one arm.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArmJoints {
    pub(crate) collar: usize,
    pub(crate) shoulder: usize,
    pub(crate) elbow: usize,
    pub(crate) wrist: usize,
}

impl ArmJoints {
    pub(crate) fn of(side: Side) -> Self {
        match side {
            Side::Left => Self {
                collar: 13,
                shoulder: 16,
                elbow: 18,
                wrist: 20,
            },
            Side::Right => Self {
                collar: 14,
                shoulder: 17,
                elbow: 19,
                wrist: 21,
            },
        }
    }
}

/// One arm's joint values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ArmState {
    /// Shoulder rotation (local, in the collar frame).
    pub(crate) shoulder: Matrix3<f64>,
    /// Elbow flexion \[rad\].
    pub(crate) flex: f64,
    /// Forearm twist \[rad\].
    pub(crate) twist: f64,
    /// Wrist flexion \[rad\] (towards the palm).
    pub(crate) wflex: f64,
    /// Wrist deviation \[rad\] (towards the thumb).
    pub(crate) wdev: f64,
}

/// Limits of the hinge-like DoFs \[rad\].
const FLEX: (f64, f64) = (0.0, 2.6);
const TWIST: (f64, f64) = (-1.9, 1.9);
const WFLEX: (f64, f64) = (-1.3, 1.4);
const WDEV: (f64, f64) = (-0.6, 0.45);

/// Orientation weight: 1 rad of orientation error counts as this many metres.
const ORIENTATION_SCALE: f64 = 0.3;

fn sigma(side: Side) -> f64 {
    match side {
        Side::Left => -1.0,
        Side::Right => 1.0,
    }
}

fn ry(a: f64) -> Matrix3<f64> {
    exp(&Vector3::new(0.0, a, 0.0))
}
fn rx(a: f64) -> Matrix3<f64> {
    exp(&Vector3::new(a, 0.0, 0.0))
}
fn rz(a: f64) -> Matrix3<f64> {
    exp(&Vector3::new(0.0, 0.0, a))
}

impl ArmState {
    /// Writes the state into a 165-value pose.
    pub(crate) fn write(&self, side: Side, pose: &mut [f64]) {
        let j = ArmJoints::of(side);
        let s = sigma(side);
        set_joint(pose, j.shoulder, &log(&self.shoulder));
        set_joint(pose, j.elbow, &log(&(ry(s * self.flex) * rx(self.twist))));
        set_joint(
            pose,
            j.wrist,
            &log(&(rz(s * self.wflex) * ry(s * self.wdev))),
        );
    }

    /// The preferred (comfortable) signing posture of an arm: upper arm down, a little forward
    /// and out; elbow bent 90°; forearm and wrist neutral.
    pub(crate) fn preferred(side: Side) -> Self {
        let s = sigma(side);
        // Upper arm direction (SMPL-X frame; the right arm's rest direction is −x).
        let rest_dir = Vector3::new(-s, 0.0, 0.0);
        let dir = Vector3::new(-s * 0.25, -0.9, 0.3).normalize();
        let axis = rest_dir.cross(&dir);
        let angle = rest_dir.dot(&dir).clamp(-1.0, 1.0).acos();
        Self {
            shoulder: exp(&(axis.normalize() * angle)),
            flex: 1.5,
            twist: 0.0,
            wflex: 0.0,
            wdev: 0.0,
        }
    }

    fn clamp(&mut self) {
        self.flex = self.flex.clamp(FLEX.0, FLEX.1);
        self.twist = self.twist.clamp(TWIST.0, TWIST.1);
        self.wflex = self.wflex.clamp(WFLEX.0, WFLEX.1);
        self.wdev = self.wdev.clamp(WDEV.0, WDEV.1);
    }
}

/// Result of a solve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct IkResult {
    pub(crate) state: ArmState,
    /// Remaining wrist position error \[m\].
    pub(crate) position_error: f64,
    /// Remaining orientation error \[rad\].
    pub(crate) orientation_error: f64,
}

/// The arm's kinematic chain below the collar: the collar's world transform from the SDK's
/// [`HumanSkeleton::forward_into`] for the pose the arm hangs in, then the shoulder, elbow and
/// wrist by the same recursion (`G_j = G_p R_j`, `t_j = t_p + G_p (J_j − J_p)`) on the
/// skeleton's rest offsets, so an IK iteration costs three joints, not 55.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArmChain {
    side: Side,
    collar: Se3,
    offsets: [Vector3<f64>; 3],
}

impl ArmChain {
    pub(crate) fn new(
        skeleton: &HumanSkeleton,
        side: Side,
        pose: &[f64],
        scratch: &mut Vec<Se3>,
    ) -> Self {
        let j = ArmJoints::of(side);
        scratch.resize(signbot::motion::smplx::JOINT_COUNT, Se3::identity());
        skeleton
            .forward_into(pose, [0.0; 3], scratch)
            .expect("a finite pose");
        let r = skeleton.rest_positions();
        Self {
            side,
            collar: scratch[j.collar],
            offsets: [
                r[j.shoulder] - r[j.collar],
                r[j.elbow] - r[j.shoulder],
                r[j.wrist] - r[j.elbow],
            ],
        }
    }

    /// World transforms of shoulder, elbow and wrist.
    pub(crate) fn forward(&self, state: &ArmState) -> [Se3; 3] {
        let s = sigma(self.side);
        let c = &self.collar;
        let g_s = Se3::new(
            c.rotation * state.shoulder,
            c.translation + c.rotation * self.offsets[0],
        );
        let g_e = Se3::new(
            g_s.rotation * ry(s * state.flex) * rx(state.twist),
            g_s.translation + g_s.rotation * self.offsets[1],
        );
        let g_w = Se3::new(
            g_e.rotation * rz(s * state.wflex) * ry(s * state.wdev),
            g_e.translation + g_e.rotation * self.offsets[2],
        );
        [g_s, g_e, g_w]
    }
}

/// Solves one arm for a wrist target (world position and rotation of the wrist joint).
///
/// The posture term pulls towards `reference` with weight `mu`: the comfortable posture for a
/// cold start, the previous frame's solution when tracking (so the arm never jumps to another
/// branch between frames).
pub(crate) fn solve(
    chain: &ArmChain,
    target_p: &Vector3<f64>,
    target_r: &Matrix3<f64>,
    init: ArmState,
    max_iterations: usize,
    reference: &ArmState,
    mu: f64,
) -> IkResult {
    let side = chain.side;
    let s = sigma(side);
    let preferred = *reference;
    let mut state = init;
    let lambda2 = 1e-5;
    let w_o = ORIENTATION_SCALE * ORIENTATION_SCALE;
    let mut last = (f64::INFINITY, f64::INFINITY);
    let g_c = chain.collar.rotation;
    for it in 0..=max_iterations {
        let [g_s, g_e, g_w] = chain.forward(&state);
        let e_p = target_p - g_w.translation;
        let e_o = log(&(target_r * g_w.rotation.transpose()));
        let cost = e_p.norm_squared() + w_o * e_o.norm_squared();
        let previous = last.0 * last.0 + w_o * last.1 * last.1;
        last = (e_p.norm(), e_o.norm());
        if it == max_iterations
            || (last.0 < 2e-4 && last.1 < 2e-3)
            || (it > 5 && previous - cost < 1e-10)
        {
            break;
        }
        // Geometric Jacobian of the wrist frame: rows [linear; angular].
        let mut jac = SMatrix::<f64, 6, 7>::zeros();
        let p = g_w.translation;
        let mut col = |k: usize, axis: Vector3<f64>, origin: Vector3<f64>| {
            let lin = axis.cross(&(p - origin));
            for r in 0..3 {
                jac[(r, k)] = lin[r];
                jac[(r + 3, k)] = axis[r];
            }
        };
        for k in 0..3 {
            col(k, g_c.column(k).into_owned(), g_s.translation);
        }
        col(3, g_s.rotation * Vector3::new(0.0, s, 0.0), g_e.translation);
        col(
            4,
            g_s.rotation * ry(s * state.flex) * Vector3::x(),
            g_e.translation,
        );
        col(5, g_e.rotation * Vector3::new(0.0, 0.0, s), g_w.translation);
        col(
            6,
            g_e.rotation * rz(s * state.wflex) * Vector3::new(0.0, s, 0.0),
            g_w.translation,
        );
        let mut e = SVector::<f64, 6>::zeros();
        for r in 0..3 {
            e[r] = e_p[r];
            e[r + 3] = e_o[r] * w_o;
        }
        let mut jw = jac;
        for r in 3..6 {
            for c in 0..7 {
                jw[(r, c)] *= w_o;
            }
        }
        let mut h = jac.transpose() * jw;
        for i in 0..7 {
            h[(i, i)] += lambda2 + mu;
        }
        let posture = log(&(state.shoulder * preferred.shoulder.transpose()));
        let mut grad = jac.transpose() * e;
        for k in 0..3 {
            grad[k] -= mu * posture[k];
        }
        grad[3] -= mu * (state.flex - preferred.flex);
        grad[4] -= mu * (state.twist - preferred.twist);
        grad[5] -= mu * (state.wflex - preferred.wflex);
        grad[6] -= mu * (state.wdev - preferred.wdev);
        let Some(chol) = h.cholesky() else { break };
        let mut step = chol.solve(&grad);
        let n = step.norm();
        if n > 0.35 {
            step *= 0.35 / n;
        }
        state.shoulder = exp(&Vector3::new(step[0], step[1], step[2])) * state.shoulder;
        state.flex += step[3];
        state.twist += step[4];
        state.wflex += step[5];
        state.wdev += step[6];
        state.clamp();
    }
    IkResult {
        state,
        position_error: last.0,
        orientation_error: last.1,
    }
}

/// Solves from several starting postures (forearm twists and wrist flexions around the
/// preferred posture) and keeps the best: a cold start, where one start can end in a local
/// minimum at a joint limit.
pub(crate) fn solve_cold(
    chain: &ArmChain,
    target_p: &Vector3<f64>,
    target_r: &Matrix3<f64>,
    max_iterations: usize,
) -> IkResult {
    let mut best: Option<IkResult> = None;
    for twist in [-1.5, -0.5, 0.5, 1.5] {
        for wflex in [-0.6, 0.0, 0.8] {
            let mut init = ArmState::preferred(chain.side);
            init.twist = twist;
            init.wflex = wflex;
            let r = solve(
                chain,
                target_p,
                target_r,
                init,
                max_iterations,
                &ArmState::preferred(chain.side),
                COLD_MU,
            );
            let score = r.position_error + ORIENTATION_SCALE * r.orientation_error;
            if best
                .is_none_or(|b| score < b.position_error + ORIENTATION_SCALE * b.orientation_error)
            {
                best = Some(r);
            }
        }
    }
    // Converge the best start fully, so that tracking from it does not move on.
    let b = best.expect("at least one start");
    solve(
        chain,
        target_p,
        target_r,
        b.state,
        4 * max_iterations,
        &ArmState::preferred(chain.side),
        COLD_MU,
    )
}

/// Posture weight of a cold start (towards the comfortable posture).
const COLD_MU: f64 = 1e-6;
/// Posture weight while tracking (towards the previous frame).
pub(crate) const TRACK_MU: f64 = 2e-5;
