//! Hand retargeting by the AnyTeleop / dex-retargeting **vector** method (paper §IV-A).
//!
//! For each frame the human hand gives N vectors `h_i = P[human_task_i] − P[human_origin_i]`
//! between its 21 keypoints, in the palm ("operator") frame ([`operator_frame_keypoints`]). The
//! retargeter finds the hand DoFs `x` whose robot vectors `r_i(x) = p_task_i(x) − p_origin_i(x)`
//! (in the robot's palm frame) match the scaled human ones:
//!
//! ```text
//! f(x) = (1/N) Σ_i ℓ_β(‖r_i(x) − s·h_i‖) + λ ‖x − x_prev‖²,   lower − 1e-3 ≤ x ≤ upper + 1e-3
//! ℓ_β(d) = ½ d²/β  if d < β,   d − ½ β  otherwise          (PyTorch SmoothL1Loss)
//! ```
//!
//! with `β = huber_delta`, `s = scaling`, `λ = normal_delta` and `x_prev` the previous frame's
//! (unfiltered) solution. The box is the joint limits widened by 1e-3 as in dex-retargeting.
//!
//! **Deliberate difference from dex-retargeting:** the smoothing term `λ‖x − x_prev‖²` is part of
//! both the objective and its gradient. dex-retargeting adds `2λ(x − x_prev)` to the gradient only
//! and reports `f` without it (its `VectorOptimizer`), so its line searches and its `ftol_abs` test
//! see a different function from the one its gradient descends. The stationary points are the
//! same (both zero `∇f_data + 2λ(x − x_prev)`); what differs is which steps are accepted and when
//! a solve stops, so results agree to the solvers' tolerance, not bit for bit.
//!
//! **What the smoothing term costs.** With SignBot's `λ = 4e-3` the term is as stiff as the data
//! term's curvature for the proximal joints and stiffer for the distal ones, so it trades
//! accuracy for smoothness: the first frame of a clip is pulled towards the mid-range start
//! (random reachable Linker poses: fingertip-vector error mean 9.2 mm on the first frame, 1.2 mm
//! after 10 frames and 0.13 mm after 60 frames of a held pose, `tests/hand_retarget.rs`) and fast
//! motion lags. dex-retargeting, with the same stationary points, behaves the same. Set
//! `normal_delta` to 0 for exact tracking (reachable poses are then reproduced to 0.02 mm on
//! average from a cold start).
//!
//! # Pipeline per clip
//! 1. [`HandRetargeter::reset`]: the warm start `x_prev` goes back to the middle of each joint
//!    range (dex-retargeting's first guess) and the low-pass filter forgets its state.
//! 2. Per frame, [`HandRetargeter::retarget`]: solve from `x_prev` clipped to the joint limits
//!    (warm start), store the solution as the next `x_prev`, and return the low-pass filtered
//!    value `y_k = clip(y_{k−1} + α (x_k − y_{k−1}))` (`y_0 = clip(x_0)`), `α = low_pass_alpha`,
//!    `clip` to the joint limits: the optimiser's box is 1e-3 wider than the limits, and a
//!    reference past a limit is one the robot cannot follow (and trips the limit checks
//!    downstream).
//!
//! The output is one value per optimised DoF in `config.dofs` order (the model's canonical
//! order). Mimic joints take no DoF: they follow their source through the model, and the filter
//! on the sources is the filter on the mimic joints too (the coupling is affine).
//!
//! # Frames
//! The vectors are compared in the **palm frame**: the frame of `origin_links[0]` when no
//! optimised DoF moves it (every SignBot configuration: the palm `base_link`), otherwise the frame
//! of the nearest body above `task_links[0]` that no optimised DoF moves. For a standalone hand
//! with its palm as the fixed root this is the world frame, as in dex-retargeting; for a hand on a
//! humanoid (the H1's 55 DoF) it makes the result independent of the body configuration, which is
//! held fixed at the `fixed_q` given to [`HandRetargeter::new`] (or
//! [`HandRetargeter::set_fixed_configuration`]).
//!
//! # Solver
//! See [`HandSolver`]: a projected Gauss–Newton (Bertsekas' projected Newton method on the
//! Gauss–Newton / IRLS model of the Hessian) by default, with analytic gradients from the model's
//! link Jacobians ([`signbot_core::kinematics::link_jacobian`], mimic couplings folded in). It stops as
//! dex-retargeting's SLSQP does, when an accepted step lowers `f` by less than `ftol_abs` (1e-6),
//! except that a step the line search had to shorten does not count as converged (it says more
//! about the bounds than about the optimum), and additionally after `max_iterations` (100;
//! dex-retargeting has no cap). A solve ends in a local minimum of a non-convex problem: from a
//! cold start a few L20 thumb poses (four joints) end in one (`tests/hand_retarget.rs`).
//!
//! # Example
//! ```
//! use signbot_core::embodiment::EmbodimentSpec;
//! use signbot_retarget::hand::HandRetargeter;
//!
//! let spec = EmbodimentSpec::from_manifest_file(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/../../embodiments/linker_hand/linker_hand.toml"
//! ))?;
//! let config = &spec.hand_retarget()[0];
//! let mut hand = HandRetargeter::new(spec.model(), config, &spec.default_configuration())?;
//! // An open hand: every fingertip straight out of the palm along +z, the thumb to the side.
//! let mut keypoints = [[0.0; 3]; 21];
//! keypoints[4] = [0.0, 0.08, 0.07];
//! for (k, y) in [(8, 0.02), (12, 0.0), (16, -0.015), (20, -0.03)] {
//!     keypoints[k] = [0.0, y, 0.17];
//! }
//! let q = hand.retarget(&keypoints)?;
//! assert_eq!(q.len(), 15);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod frame;
mod solver;

pub use error::HandRetargetError;
pub use frame::{
    operator_frame_keypoints, operator_frame_rotation, signbot_palm_frame_keypoints, HAND_KEYPOINTS,
};

use nalgebra::{Matrix3, Vector3};

use signbot_core::embodiment::HandRetargetConfig;
use signbot_core::kinematics::{self, ReferenceFrame};
use signbot_core::model::{ModelData, RobotModel, StateError};
use signbot_core::side::Side;

use solver::{BoxProblem, BoxSolver};

/// dex-retargeting's widening of the joint limits for the optimiser's box \[rad\].
pub const BOUND_MARGIN: f64 = 1e-3;

/// The box-constrained method that minimises the objective.
///
/// Measured with `benches/hand_retarget.rs` (one Linker hand, 15 DoF, SignBot's configuration,
/// `ftol_abs` 1e-6, warm start, a smooth 300-frame sequence whose targets are near but not in
/// the workspace; single thread, release build, 2-core CI-class machine):
///
/// | method | evaluations/frame | µs/frame | fingertip-vector error mean / max |
/// |---|---:|---:|---|
/// | projected Gauss–Newton | 3.8 | 13 (9 unloaded) | 4.14 / 18.2 mm |
/// | projected L-BFGS | 9.1 | 19 | 4.18 / 18.8 mm |
/// | projected gradient | 12.8 | 23 | 4.28 / 18.7 mm |
/// | dex-retargeting 0.5.0 (SLSQP; `scripts/bench/dex_retargeting_timing.py`) | 19.4 | 4470 | 4.22 / 20.8 mm |
///
/// (Timings from one run on a machine shared with other builds; the errors are dominated by the
/// unreachable part of the targets and the smoothing term.) On reachable poses from a cold start
/// without the smoothing term, Gauss–Newton reproduces the vectors to 0.02 mm mean / 0.9 mm max,
/// L-BFGS to 0.85 / 2.8 mm and the gradient method to 1.8 / 6.6 mm: at the same `ftol_abs` the
/// slower methods stop further from the optimum. Hence the default. All three share the box,
/// the objective, the line search and the stopping rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum HandSolver {
    /// Bertsekas' projected Newton method with the Gauss–Newton (IRLS-weighted) Hessian model
    /// `(1/N) Σ w_i A_iᵀ A_i + 2λ I`, `A_i = ∂r_i/∂x`, `w_i = ℓ'_β(d_i)/d_i`, on the ε-free
    /// variables; a projected backtracking line search. The default.
    #[default]
    ProjectedGaussNewton,
    /// Projected L-BFGS (memory 8) on the ε-free variables; a projected backtracking line
    /// search. Like L-BFGS-B without its Cauchy point and subspace minimisation.
    ProjectedLbfgs,
    /// Projected gradient with Barzilai–Borwein step lengths and a projected backtracking line
    /// search.
    ProjectedGradient,
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandSolverOptions {
    /// The method.
    pub solver: HandSolver,
    /// Stop when an accepted step lowers the objective by less than this (dex-retargeting's
    /// NLopt `ftol_abs`, 1e-6 for the vector method).
    pub ftol_abs: f64,
    /// Stop after this many iterations at the latest.
    pub max_iterations: usize,
}

impl Default for HandSolverOptions {
    fn default() -> Self {
        Self {
            solver: HandSolver::default(),
            ftol_abs: 1e-6,
            max_iterations: 100,
        }
    }
}

/// Why a solve stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum HandSolveTermination {
    /// An accepted step lowered the objective by less than `ftol_abs`.
    Converged,
    /// The projected gradient vanished (the start was already optimal).
    Stationary,
    /// No step along the search direction lowered the objective enough (the point is optimal
    /// to rounding); the best point is kept.
    LineSearchFailed,
    /// `max_iterations` were used up.
    MaxIterations,
}

/// Statistics of the last solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandSolveStats {
    /// Accepted steps.
    pub iterations: usize,
    /// Objective + gradient evaluations (each one forward kinematics and Jacobians).
    pub evaluations: usize,
    /// The objective at the solution, the smoothing term included.
    pub objective: f64,
    /// Why it stopped.
    pub termination: HandSolveTermination,
}

/// A link whose position enters the objective.
#[derive(Debug, Clone)]
struct TrackedLink {
    link: usize,
    /// Whether an optimised DoF moves it (otherwise position fixed, Jacobian zero).
    moved: bool,
    /// World position at the last evaluation.
    position: Vector3<f64>,
    /// Linear Jacobian columns of the optimised DoFs, world axes.
    jacobian: Vec<Vector3<f64>>,
}

/// One tracked vector.
#[derive(Debug, Clone, Copy)]
struct VectorPair {
    /// Index into `links`.
    origin: usize,
    /// Index into `links`.
    task: usize,
    human_origin: usize,
    human_task: usize,
}

/// The objective: the model, its workspace and the current frame's targets.
#[derive(Debug, Clone)]
struct Objective {
    model: RobotModel,
    data: ModelData,
    /// The full configuration; the optimised DoFs are overwritten per evaluation.
    q: Vec<f64>,
    /// `q` index of each optimised DoF.
    q_index: Vec<usize>,
    /// Jacobian column of each optimised DoF.
    v_index: Vec<usize>,
    links: Vec<TrackedLink>,
    vectors: Vec<VectorPair>,
    /// `s · R_palm · h_i`: the scaled human vectors in world axes.
    targets: Vec<Vector3<f64>>,
    /// `x_prev` of the smoothing term.
    previous: Vec<f64>,
    lambda: f64,
    beta: f64,
    /// Per vector at the last evaluation: residual `r_i − s h_i`, IRLS weight `ℓ'(d)/d`.
    residual: Vec<Vector3<f64>>,
    weight: Vec<f64>,
    /// Scratch: `A_i` columns.
    columns: Vec<Vector3<f64>>,
    failure: Option<StateError>,
}

impl Objective {
    fn set_dofs(&mut self, x: &[f64]) {
        for (k, &qi) in self.q_index.iter().enumerate() {
            self.q[qi] = x[k];
        }
    }

    /// Positions and Jacobians of the moved links at `x`.
    fn kinematics(&mut self, x: &[f64]) -> Result<(), StateError> {
        self.set_dofs(x);
        for tracked in self.links.iter_mut().filter(|l| l.moved) {
            let jac = kinematics::link_jacobian(
                &self.model,
                &mut self.data,
                &self.q,
                tracked.link,
                ReferenceFrame::LocalWorldAligned,
            )?;
            for (column, &v) in tracked.jacobian.iter_mut().zip(&self.v_index) {
                *column = Vector3::new(jac[(0, v)], jac[(1, v)], jac[(2, v)]);
            }
            tracked.position =
                kinematics::link_pose(&self.model, &self.data, tracked.link).translation;
        }
        Ok(())
    }

    /// `A_i` (∂r_i/∂x) into `self.columns`.
    fn vector_jacobian(&mut self, i: usize) {
        let pair = self.vectors[i];
        let (origin, task) = (&self.links[pair.origin], &self.links[pair.task]);
        for (k, column) in self.columns.iter_mut().enumerate() {
            *column = if origin.moved {
                task.jacobian[k] - origin.jacobian[k]
            } else {
                task.jacobian[k]
            };
        }
    }
}

impl BoxProblem for Objective {
    fn evaluate(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        if let Err(e) = self.kinematics(x) {
            self.failure = Some(e);
            return f64::NAN;
        }
        grad.fill(0.0);
        let inv_n = 1.0 / self.vectors.len() as f64;
        let mut f = 0.0;
        for i in 0..self.vectors.len() {
            let pair = self.vectors[i];
            let e =
                self.links[pair.task].position - self.links[pair.origin].position - self.targets[i];
            let d = e.norm();
            let (loss, weight) = if d < self.beta {
                (0.5 * d * d / self.beta, 1.0 / self.beta)
            } else {
                (d - 0.5 * self.beta, 1.0 / d)
            };
            f += loss;
            self.residual[i] = e;
            self.weight[i] = weight;
            // ∂ℓ/∂e = w e; ∂f/∂x = (1/N) Σ A_iᵀ w e.
            let ge = e * (weight * inv_n);
            self.vector_jacobian(i);
            for (g, column) in grad.iter_mut().zip(&self.columns) {
                *g += column.dot(&ge);
            }
        }
        f *= inv_n;
        for k in 0..x.len() {
            let dx = x[k] - self.previous[k];
            f += self.lambda * dx * dx;
            grad[k] += 2.0 * self.lambda * dx;
        }
        f
    }

    fn gauss_newton_hessian(&mut self, hessian: &mut [f64]) {
        let n = self.q_index.len();
        hessian.fill(0.0);
        let inv_n = 1.0 / self.vectors.len() as f64;
        for i in 0..self.vectors.len() {
            self.vector_jacobian(i);
            let w = self.weight[i] * inv_n;
            for a in 0..n {
                let ca = self.columns[a] * w;
                for b in 0..=a {
                    hessian[a * n + b] += ca.dot(&self.columns[b]);
                }
            }
        }
        for a in 0..n {
            hessian[a * n + a] += 2.0 * self.lambda;
            for b in 0..a {
                hessian[b * n + a] = hessian[a * n + b];
            }
        }
    }
}

/// Retargets a stream of human hand keypoints onto one robot hand (see the module docs).
#[derive(Debug, Clone)]
pub struct HandRetargeter {
    side: Side,
    dofs: Vec<usize>,
    scaling: f64,
    alpha: f64,
    /// Joint limits of the optimised DoFs (the warm start is clipped to them).
    limit_lower: Vec<f64>,
    limit_upper: Vec<f64>,
    /// The optimiser's box (limits ± [`BOUND_MARGIN`]).
    bound_lower: Vec<f64>,
    bound_upper: Vec<f64>,
    /// The first guess: the middle of each joint range.
    initial: Vec<f64>,
    /// The palm frame's link.
    palm_link: usize,
    /// Rotation of the palm frame in the world (constant for a fixed configuration).
    palm_rotation: Matrix3<f64>,
    objective: Objective,
    solver: BoxSolver,
    options: HandSolverOptions,
    /// The unfiltered solution of the last frame (the next warm start).
    solution: Vec<f64>,
    /// The filtered output.
    filtered: Vec<f64>,
    /// The solver's iterate.
    work: Vec<f64>,
    filter_started: bool,
    stats: HandSolveStats,
}

impl HandRetargeter {
    /// A retargeter for one hand of `model` with the default solver options.
    ///
    /// `fixed_q` is the full configuration (`model.nq()` values, base included) that holds every
    /// DoF not in `config.dofs` (the body of a humanoid); its values for the optimised DoFs are
    /// ignored. An empty slice means the model's neutral configuration.
    pub fn new(
        model: &RobotModel,
        config: &HandRetargetConfig,
        fixed_q: &[f64],
    ) -> Result<Self, HandRetargetError> {
        Self::with_options(model, config, fixed_q, HandSolverOptions::default())
    }

    /// [`Self::new`] with explicit solver options.
    pub fn with_options(
        model: &RobotModel,
        config: &HandRetargetConfig,
        fixed_q: &[f64],
        options: HandSolverOptions,
    ) -> Result<Self, HandRetargetError> {
        validate_config(model, config)?;
        if !(options.ftol_abs.is_finite() && options.ftol_abs >= 0.0) {
            return Err(HandRetargetError::InvalidParameter {
                name: "ftol_abs",
                value: options.ftol_abs,
                expected: "finite and non-negative",
            });
        }
        let n = config.dofs.len();
        let joints = model.joints();
        let (mut limit_lower, mut limit_upper) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for &dof in &config.dofs {
            let limits = joints[model.dof_joints()[dof]].limits;
            limit_lower.push(limits.lower);
            limit_upper.push(limits.upper);
        }
        let bound_lower: Vec<f64> = limit_lower.iter().map(|l| l - BOUND_MARGIN).collect();
        let bound_upper: Vec<f64> = limit_upper.iter().map(|u| u + BOUND_MARGIN).collect();
        let initial: Vec<f64> = limit_lower
            .iter()
            .zip(&limit_upper)
            .map(|(&lo, &hi)| {
                if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    0.0_f64.clamp(lo, hi)
                }
            })
            .collect();

        let moved = moved_links(model, &config.dofs);
        let mut links: Vec<TrackedLink> = Vec::new();
        let mut slot = |link: usize| -> usize {
            if let Some(i) = links.iter().position(|l| l.link == link) {
                return i;
            }
            links.push(TrackedLink {
                link,
                moved: moved[link],
                position: Vector3::zeros(),
                jacobian: vec![Vector3::zeros(); n],
            });
            links.len() - 1
        };
        let vectors: Vec<VectorPair> = (0..config.task_links.len())
            .map(|i| VectorPair {
                origin: slot(config.origin_links[i]),
                task: slot(config.task_links[i]),
                human_origin: config.human_origin[i],
                human_task: config.human_task[i],
            })
            .collect();
        for &task in &config.task_links {
            if !moved[task] {
                return Err(HandRetargetError::TaskLinkNotMoved {
                    link: task,
                    name: model.links()[task].name.clone(),
                });
            }
        }
        let palm_link = palm_link(model, config, &moved);
        let q_offset = model.q_offset();
        let v_offset = model.v_offset();
        let nv = vectors.len();
        let objective = Objective {
            model: model.clone(),
            data: model.data(),
            q: model.neutral_configuration().as_slice().to_vec(),
            q_index: config.dofs.iter().map(|d| q_offset + d).collect(),
            v_index: config.dofs.iter().map(|d| v_offset + d).collect(),
            links,
            vectors,
            targets: vec![Vector3::zeros(); nv],
            previous: initial.clone(),
            lambda: config.normal_delta,
            beta: config.huber_delta,
            residual: vec![Vector3::zeros(); nv],
            weight: vec![0.0; nv],
            columns: vec![Vector3::zeros(); n],
            failure: None,
        };
        let mut retargeter = Self {
            side: config.side,
            dofs: config.dofs.clone(),
            scaling: config.scaling,
            alpha: config.low_pass_alpha,
            limit_lower,
            limit_upper,
            bound_lower,
            bound_upper,
            solution: initial.clone(),
            filtered: initial.clone(),
            work: initial.clone(),
            initial,
            palm_link,
            palm_rotation: Matrix3::identity(),
            objective,
            solver: BoxSolver::new(n),
            options,
            filter_started: false,
            stats: HandSolveStats {
                iterations: 0,
                evaluations: 0,
                objective: f64::NAN,
                termination: HandSolveTermination::Stationary,
            },
        };
        retargeter.set_fixed_configuration(fixed_q)?;
        Ok(retargeter)
    }

    /// Replaces the configuration of the DoFs that are not optimised (the body of a humanoid).
    /// `q` is a full configuration (`nq` values) or empty for the neutral one; its values for
    /// the optimised DoFs are ignored. Keeps the warm start and the filter.
    pub fn set_fixed_configuration(&mut self, q: &[f64]) -> Result<(), HandRetargetError> {
        let obj = &mut self.objective;
        let mut full = if q.is_empty() {
            obj.model.neutral_configuration().as_slice().to_vec()
        } else {
            q.to_vec()
        };
        if full.len() == obj.model.nq() {
            for (k, &qi) in obj.q_index.iter().enumerate() {
                full[qi] = self.initial[k];
            }
        }
        // The optimised DoFs move neither the palm nor the unmoved links, so these poses hold
        // for every x.
        kinematics::forward_kinematics(&obj.model, &mut obj.data, &full)
            .map_err(|source| HandRetargetError::FixedConfiguration { source })?;
        self.palm_rotation = kinematics::link_pose(&obj.model, &obj.data, self.palm_link).rotation;
        for tracked in obj.links.iter_mut().filter(|l| !l.moved) {
            tracked.position =
                kinematics::link_pose(&obj.model, &obj.data, tracked.link).translation;
        }
        obj.q = full;
        Ok(())
    }

    /// Retargets one frame: `keypoints_operator` are the 21 human keypoints in the operator
    /// (palm) frame (see [`operator_frame_keypoints`]). Returns the low-pass filtered values of
    /// the optimised DoFs, in `config.dofs` order.
    ///
    /// A NaN or infinite keypoint is an error and leaves the state (warm start, filter)
    /// unchanged.
    pub fn retarget(
        &mut self,
        keypoints_operator: &[[f64; 3]; HAND_KEYPOINTS],
    ) -> Result<&[f64], HandRetargetError> {
        for (index, p) in keypoints_operator.iter().enumerate() {
            if let Some(axis) = p.iter().position(|c| !c.is_finite()) {
                return Err(HandRetargetError::NonFiniteKeypoint {
                    index,
                    axis,
                    value: p[axis],
                });
            }
        }
        let obj = &mut self.objective;
        for (target, pair) in obj.targets.iter_mut().zip(&obj.vectors) {
            let (o, t) = (
                keypoints_operator[pair.human_origin],
                keypoints_operator[pair.human_task],
            );
            let h = Vector3::new(t[0] - o[0], t[1] - o[1], t[2] - o[2]);
            *target = self.palm_rotation * (h * self.scaling);
        }
        obj.previous.copy_from_slice(&self.solution);
        let x = &mut self.work;
        for (k, xk) in x.iter_mut().enumerate() {
            *xk = self.solution[k].clamp(self.limit_lower[k], self.limit_upper[k]);
        }
        obj.failure = None;
        let outcome =
            self.solver
                .minimize(obj, &self.options, x, &self.bound_lower, &self.bound_upper);
        if let Some(source) = obj.failure.take() {
            return Err(HandRetargetError::Kinematics { source });
        }
        if !outcome.objective.is_finite() || x.iter().any(|v| !v.is_finite()) {
            return Err(HandRetargetError::NonFiniteResult {
                objective: outcome.objective,
            });
        }
        self.stats = HandSolveStats {
            iterations: outcome.iterations,
            evaluations: outcome.evaluations,
            objective: outcome.objective,
            termination: outcome.termination,
        };
        self.solution.copy_from_slice(x);
        if self.filter_started {
            for (y, &xk) in self.filtered.iter_mut().zip(x.iter()) {
                *y += self.alpha * (xk - *y);
            }
        } else {
            self.filtered.copy_from_slice(x);
            self.filter_started = true;
        }
        for ((y, &lo), &hi) in self
            .filtered
            .iter_mut()
            .zip(&self.limit_lower)
            .zip(&self.limit_upper)
        {
            *y = y.clamp(lo, hi);
        }
        Ok(&self.filtered)
    }

    /// Starts a new clip: the warm start returns to the middle of each joint range and the
    /// low-pass filter forgets its state.
    pub fn reset(&mut self) {
        self.solution.copy_from_slice(&self.initial);
        self.filtered.copy_from_slice(&self.initial);
        self.filter_started = false;
    }

    /// Which hand.
    pub fn side(&self) -> Side {
        self.side
    }

    /// The optimised DoFs, in output order.
    pub fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    /// The link whose frame the vectors are compared in (see the module docs).
    pub fn palm_link(&self) -> usize {
        self.palm_link
    }

    /// The last filtered output (the middle of each range before the first frame).
    pub fn output(&self) -> &[f64] {
        &self.filtered
    }

    /// The last unfiltered solution, which is the next frame's warm start.
    pub fn solution(&self) -> &[f64] {
        &self.solution
    }

    /// Statistics of the last solve.
    pub fn last_stats(&self) -> HandSolveStats {
        self.stats
    }

    /// Writes the last filtered output into a full configuration `q` (`nq` values).
    pub fn write_configuration(&self, q: &mut [f64]) {
        for (k, &qi) in self.objective.q_index.iter().enumerate() {
            q[qi] = self.filtered[k];
        }
    }

    /// The robot's vectors `p_task − p_origin` in the palm frame \[m\] for the optimised DoF
    /// values `dof_values` (the fixed configuration for the others), one per configured vector.
    /// Divided by the scaling they are the human vectors that this pose reproduces exactly.
    pub fn robot_vectors(
        &mut self,
        dof_values: &[f64],
    ) -> Result<Vec<[f64; 3]>, HandRetargetError> {
        if dof_values.len() != self.dofs.len() {
            return Err(HandRetargetError::Kinematics {
                source: StateError::DimensionMismatch {
                    what: "dof_values",
                    expected: self.dofs.len(),
                    got: dof_values.len(),
                },
            });
        }
        let obj = &mut self.objective;
        obj.kinematics(dof_values)
            .map_err(|source| HandRetargetError::Kinematics { source })?;
        let rt = self.palm_rotation.transpose();
        Ok(obj
            .vectors
            .iter()
            .map(|pair| {
                let r = rt * (obj.links[pair.task].position - obj.links[pair.origin].position);
                [r.x, r.y, r.z]
            })
            .collect())
    }
}

fn validate_config(
    model: &RobotModel,
    config: &HandRetargetConfig,
) -> Result<(), HandRetargetError> {
    let n = config.task_links.len();
    if n == 0 {
        return Err(HandRetargetError::NoVectors);
    }
    if config.origin_links.len() != n
        || config.human_origin.len() != n
        || config.human_task.len() != n
    {
        return Err(HandRetargetError::VectorCountMismatch {
            origin_links: config.origin_links.len(),
            task_links: n,
            human_origin: config.human_origin.len(),
            human_task: config.human_task.len(),
        });
    }
    if config.dofs.is_empty() {
        return Err(HandRetargetError::NoDofs);
    }
    for (k, &dof) in config.dofs.iter().enumerate() {
        if dof >= model.dof() {
            return Err(HandRetargetError::DofOutOfRange {
                dof,
                count: model.dof(),
            });
        }
        if config.dofs[..k].contains(&dof) {
            return Err(HandRetargetError::DuplicateDof {
                dof,
                name: model.joints()[model.dof_joints()[dof]].name.clone(),
            });
        }
    }
    let count = model.links().len();
    if let Some(&link) = config
        .origin_links
        .iter()
        .chain(&config.task_links)
        .find(|&&l| l >= count)
    {
        return Err(HandRetargetError::LinkOutOfRange { link, count });
    }
    if let Some(&index) = config
        .human_origin
        .iter()
        .chain(&config.human_task)
        .find(|&&k| k >= HAND_KEYPOINTS)
    {
        return Err(HandRetargetError::KeypointOutOfRange { index });
    }
    let checks: [(&'static str, f64, bool, &'static str); 4] = [
        (
            "scaling",
            config.scaling,
            config.scaling.is_finite() && config.scaling > 0.0,
            "finite and positive",
        ),
        (
            "low_pass_alpha",
            config.low_pass_alpha,
            (0.0..=1.0).contains(&config.low_pass_alpha),
            "in [0, 1]",
        ),
        (
            "huber_delta",
            config.huber_delta,
            config.huber_delta.is_finite() && config.huber_delta > 0.0,
            "finite and positive",
        ),
        (
            "normal_delta",
            config.normal_delta,
            config.normal_delta.is_finite() && config.normal_delta >= 0.0,
            "finite and non-negative",
        ),
    ];
    for (name, value, ok, expected) in checks {
        if !ok {
            return Err(HandRetargetError::InvalidParameter {
                name,
                value,
                expected,
            });
        }
    }
    Ok(())
}

/// For each link, whether one of `dofs` moves it (a body on its chain is driven by one of them,
/// directly or as a mimic joint).
fn moved_links(model: &RobotModel, dofs: &[usize]) -> Vec<bool> {
    let bodies = model.bodies();
    // Parents come before children, so one pass suffices.
    let mut body_moved = vec![false; bodies.len()];
    for (b, body) in bodies.iter().enumerate().skip(1) {
        let parent = body.parent.expect("non-root body has a parent");
        body_moved[b] = body_moved[parent] || dofs.contains(&body.dof);
    }
    model.links().iter().map(|l| body_moved[l.body]).collect()
}

/// The palm link (see the module docs).
fn palm_link(model: &RobotModel, config: &HandRetargetConfig, moved: &[bool]) -> usize {
    let origin = config.origin_links[0];
    if !moved[origin] {
        return origin;
    }
    let bodies = model.bodies();
    let mut body = model.links()[config.task_links[0]].body;
    while moved[bodies[body].link] {
        body = bodies[body].parent.expect("the root body is never moved");
    }
    bodies[body].link
}

#[cfg(test)]
mod tests {
    use super::*;
    use signbot_core::embodiment::EmbodimentSpec;

    fn spec(name: &str) -> EmbodimentSpec {
        let path = format!("{}/../../embodiments/{name}", env!("CARGO_MANIFEST_DIR"));
        EmbodimentSpec::from_manifest_file(path).unwrap()
    }

    /// The analytic gradient against central differences of the objective, at points spread
    /// over the box, on one target frame, for every hand configuration kind: the L20_8 (SignBot),
    /// the L20 (mimic joints) and the H1's left hand (inside 55 DoF, floating base).
    #[test]
    fn gradient_matches_finite_differences() {
        for (name, index) in [
            ("linker_hand/linker_hand.toml", 0),
            ("linker_hand/linker_hand_l20.toml", 0),
            ("h1/h1.toml", 0),
        ] {
            let spec = spec(name);
            let config = &spec.hand_retarget()[index];
            let q = spec.default_configuration();
            let mut hand = HandRetargeter::new(spec.model(), config, &q).unwrap();
            let mut keypoints = [[0.0; 3]; HAND_KEYPOINTS];
            for (k, p) in keypoints.iter_mut().enumerate() {
                let k = k as f64;
                *p = [0.03 * k.sin(), 0.02 * (1.7 * k).cos(), 0.008 * k];
            }
            hand.retarget(&keypoints).unwrap();
            let n = hand.dofs().len();
            let mut grad = vec![0.0; n];
            let mut scratch = vec![0.0; n];
            for trial in 0..5 {
                let x: Vec<f64> = (0..n)
                    .map(|k| {
                        let s = 0.5 + 0.45 * ((trial * n + k) as f64 * 0.77).sin();
                        hand.limit_lower[k] + s * (hand.limit_upper[k] - hand.limit_lower[k])
                    })
                    .collect();
                hand.objective.evaluate(&x, &mut grad);
                for k in 0..n {
                    let h = 1e-6;
                    let mut xp = x.clone();
                    xp[k] += h;
                    let fp = hand.objective.evaluate(&xp, &mut scratch);
                    xp[k] -= 2.0 * h;
                    let fm = hand.objective.evaluate(&xp, &mut scratch);
                    let fd = (fp - fm) / (2.0 * h);
                    assert!(
                        (fd - grad[k]).abs() < 1e-7 * (1.0 + grad[k].abs()),
                        "{name} dof {k}: analytic {} vs finite differences {fd}",
                        grad[k]
                    );
                }
            }
        }
    }

    /// The Gauss–Newton model is symmetric and, at an exact solution (zero residuals), equals
    /// the Hessian: the gradient's finite differences.
    #[test]
    fn gauss_newton_model_is_the_hessian_at_an_exact_solution() {
        let spec = spec("linker_hand/linker_hand.toml");
        let config = &spec.hand_retarget()[0];
        let mut hand = HandRetargeter::new(spec.model(), config, &[]).unwrap();
        let n = hand.dofs().len();
        let mut x: Vec<f64> = (0..n).map(|k| 0.3 + 0.05 * k as f64).collect();
        // thumb_joint1 ranges over [-1.57, 0].
        let thumb = spec.model().dof_id("thumb_joint1").unwrap();
        let k_thumb = config.dofs.iter().position(|&d| d == thumb).unwrap();
        x[k_thumb] = -0.6;
        let vectors = hand.robot_vectors(&x).unwrap();
        let mut keypoints = [[0.0; 3]; HAND_KEYPOINTS];
        for (i, v) in vectors.iter().enumerate() {
            keypoints[config.human_task[i]] = v.map(|c| c / config.scaling);
        }
        hand.retarget(&keypoints).unwrap();
        let mut grad = vec![0.0; n];
        let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
        let mut h = vec![0.0; n * n];
        hand.objective.evaluate(&x, &mut grad);
        hand.objective.gauss_newton_hessian(&mut h);
        for a in 0..n {
            let step = 1e-6;
            let mut xp = x.clone();
            xp[a] += step;
            hand.objective.evaluate(&xp, &mut gp);
            xp[a] -= 2.0 * step;
            hand.objective.evaluate(&xp, &mut gm);
            for b in 0..n {
                assert_eq!(h[a * n + b], h[b * n + a]);
                let fd = (gp[b] - gm[b]) / (2.0 * step);
                assert!(
                    (fd - h[a * n + b]).abs() < 1e-6,
                    "{a},{b}: {} vs {fd}",
                    h[a * n + b]
                );
            }
        }
    }
}
