//! Damped least squares on point targets with joint limits and a smoothness term (the position
//! mode of dex-retargeting, `PositionOptimizer`, and GMR's differential IK, solved here by
//! Levenberg–Marquardt steps instead of their NLopt / QP solvers).
//!
//! Each frame minimizes, over the arm's DoFs q,
//! `Σ_i w_i ‖p_i(q) − t_i‖² + μ² ‖q − q_prev‖²`
//! (points p_i on links, targets t_i, the previous frame's solution q_prev) by steps
//! `(JᵀWJ + (μ² + λ²) I) Δ = JᵀW r − μ² (q − q_prev)` (Nakamura & Hanafusa's damped least
//! squares; λ keeps the step bounded near singularities — a straight arm), each step projected
//! onto the joint limits (clamped), warm-started at the previous frame's solution. The smoothness
//! weight μ makes a target that moves by δ per frame lag by about μ²/(μ² + L²) of δ on a segment
//! of length L (≈3 % for μ = 0.05 m/rad on a 0.3 m arm), and picks, among equally good
//! solutions (a redundant shoulder), the one nearest the last frame's.

use nalgebra::{DMatrix, DVector, Vector3};

use signbot_core::kinematics::{self, ReferenceFrame};
use signbot_core::model::{ModelData, RobotModel, StateError};
use signbot_core::spatial::skew;

/// Options of the IK.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PositionIkOptions {
    /// Steps per frame after the first (warm-started; default 8).
    pub iterations: usize,
    /// Steps of the first frame, from the default pose (default 100).
    pub first_iterations: usize,
    /// Damping λ of the steps \[m/rad\] (default 0.01).
    pub damping: f64,
    /// Smoothness weight μ towards the previous frame \[m/rad\] (default 0.05).
    pub smoothness: f64,
    /// Weight of the knuckle targets against the elbow and wrist ones (default 0.5: the palm's
    /// orientation matters less than where the hand is).
    pub palm_weight: f64,
    /// A step smaller than this in every DoF ends the frame \[rad\] (default 1e-6).
    pub tolerance: f64,
}

impl Default for PositionIkOptions {
    fn default() -> Self {
        Self {
            iterations: 8,
            first_iterations: 100,
            damping: 0.01,
            smoothness: 0.05,
            palm_weight: 0.5,
            tolerance: 1e-6,
        }
    }
}

/// A point on a link and where it should be.
#[derive(Debug, Clone, Copy)]
pub(super) struct PointTarget {
    pub(super) link: usize,
    pub(super) offset: Vector3<f64>,
    pub(super) target: Vector3<f64>,
    pub(super) weight: f64,
}

/// The world position of a point on a link after a forward kinematics of `data`.
pub(super) fn point(
    model: &RobotModel,
    data: &ModelData,
    link: usize,
    offset: &Vector3<f64>,
) -> Vector3<f64> {
    kinematics::link_pose(model, data, link).transform_point(offset)
}

/// The DoFs one solve moves and their values of the previous frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct Chain<'a> {
    /// Model DoF indices.
    pub(super) dofs: &'a [usize],
    /// Their previous frame's values.
    pub(super) previous: &'a [f64],
}

/// Solves one frame for the chain's DoFs of the full configuration `q` (nq) in place, at most
/// `iterations` steps. Returns the steps taken.
pub(super) fn solve(
    model: &RobotModel,
    data: &mut ModelData,
    q: &mut [f64],
    chain: Chain<'_>,
    points: &[PointTarget],
    options: &PositionIkOptions,
    iterations: usize,
) -> Result<usize, StateError> {
    let Chain { dofs, previous } = chain;
    let (qo, vo) = (model.q_offset(), model.v_offset());
    let n = dofs.len();
    let rows = 3 * points.len();
    let mut jac = DMatrix::<f64>::zeros(rows, n);
    let mut residual = DVector::<f64>::zeros(rows);
    let mu2 = options.smoothness * options.smoothness;
    let lambda2 = options.damping * options.damping;
    for step in 0..iterations {
        for (i, p) in points.iter().enumerate() {
            let j = kinematics::link_jacobian(
                model,
                data,
                q,
                p.link,
                ReferenceFrame::LocalWorldAligned,
            )?
            .clone();
            let pose = kinematics::link_pose(model, data, p.link);
            let arm = pose.rotation * p.offset;
            let world = pose.translation + arm;
            // v_p = v_o + ω × (R offset) = J_lin q̇ − [R offset]× J_ang q̇.
            let cross = skew(&arm);
            let w = p.weight.sqrt();
            for (c, &d) in dofs.iter().enumerate() {
                let col = vo + d;
                let lin = Vector3::new(j[(0, col)], j[(1, col)], j[(2, col)]);
                let ang = Vector3::new(j[(3, col)], j[(4, col)], j[(5, col)]);
                let v = lin - cross * ang;
                for r in 0..3 {
                    jac[(3 * i + r, c)] = w * v[r];
                }
            }
            let r = p.target - world;
            for k in 0..3 {
                residual[3 * i + k] = w * r[k];
            }
        }
        let mut a = jac.transpose() * &jac;
        let mut b = jac.transpose() * &residual;
        for (c, &d) in dofs.iter().enumerate() {
            a[(c, c)] += mu2 + lambda2;
            b[c] -= mu2 * (q[qo + d] - previous[c]);
        }
        let Some(delta) = a.cholesky().map(|c| c.solve(&b)) else {
            return Ok(step);
        };
        let mut largest: f64 = 0.0;
        for (c, &d) in dofs.iter().enumerate() {
            let limits = &model.joints()[model.dof_joints()[d]].limits;
            let before = q[qo + d];
            // Projected onto the limits (an unlimited joint has infinite ones).
            let after = (before + delta[c]).clamp(limits.lower, limits.upper);
            q[qo + d] = after;
            largest = largest.max((after - before).abs());
        }
        if largest < options.tolerance {
            return Ok(step + 1);
        }
    }
    Ok(iterations)
}
