//! Box-constrained minimisation of the hand retargeting objective.
//!
//! Three methods share one projected backtracking line search (the Armijo rule along the
//! projection arc `x(α) = P(x + α d)`, `f(x(α)) ≤ f(x) + σ ∇fᵀ(x(α) − x)`), one active-set rule
//! (Bertsekas' ε-active set: a variable within ε of a bound whose gradient pushes it outward is
//! held there) and one stopping rule (NLopt's `ftol_abs`: stop when an accepted step lowers `f` by
//! less than `ftol_abs`):
//!
//! - **projected Gauss–Newton** (Bertsekas' projected Newton method with the Gauss–Newton /
//!   IRLS model of the Hessian, which the objective's structure gives for free): the Newton
//!   system on the free variables, solved by Cholesky;
//! - **projected L-BFGS** (an L-BFGS-B-like quasi-Newton: the two-loop recursion restricted to
//!   the free variables, no Cauchy point);
//! - **projected gradient** (spectral / Barzilai–Borwein step lengths).
//!
//! The default is projected Gauss–Newton: see [`super::HandSolver`] for the measurements.

// Index loops over several parallel arrays read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::{HandSolveTermination, HandSolver, HandSolverOptions};

/// Armijo sufficient-decrease constant.
const ARMIJO: f64 = 1e-4;
/// Step halvings tried before a direction is given up.
const MAX_HALVINGS: usize = 40;
/// Upper bound of the ε of the ε-active set.
const ACTIVE_EPSILON: f64 = 1e-6;
/// Projected-gradient norm (∞) at which `x` is taken as stationary.
const STATIONARY: f64 = 1e-12;
/// Whether a step shortened by the line search is exempt from the `ftol_abs` test.
const TRUNCATED_STEPS_CONTINUE: bool = true;
/// L-BFGS memory.
const LBFGS_MEMORY: usize = 8;
/// Largest joint motion of the first (unscaled) gradient step \[rad\].
const FIRST_STEP: f64 = 0.1;

/// What the solver needs from the objective.
pub(super) trait BoxProblem {
    /// The objective at `x`, with its gradient written to `grad`. NaN if it cannot be evaluated.
    fn evaluate(&mut self, x: &[f64], grad: &mut [f64]) -> f64;

    /// The Gauss–Newton model of the Hessian at the point of the last [`Self::evaluate`], `n × n`
    /// row-major, positive semi-definite.
    fn gauss_newton_hessian(&mut self, hessian: &mut [f64]);
}

/// The result of one minimisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Outcome {
    pub(super) iterations: usize,
    pub(super) evaluations: usize,
    pub(super) objective: f64,
    pub(super) termination: HandSolveTermination,
}

/// The solver's workspace (allocated once per retargeter).
#[derive(Debug, Clone)]
pub(super) struct BoxSolver {
    n: usize,
    grad: Vec<f64>,
    grad_new: Vec<f64>,
    x_new: Vec<f64>,
    direction: Vec<f64>,
    hessian: Vec<f64>,
    factor: Vec<f64>,
    rhs: Vec<f64>,
    free: Vec<usize>,
    is_free: Vec<bool>,
    // L-BFGS memory, a ring of (s, y) pairs.
    s_mem: Vec<Vec<f64>>,
    y_mem: Vec<Vec<f64>>,
    mem_len: usize,
    mem_head: usize,
    alpha: Vec<f64>,
    // Last accepted step, for the spectral step length and the L-BFGS scaling.
    step_s: Vec<f64>,
    step_y: Vec<f64>,
    have_step: bool,
}

impl BoxSolver {
    pub(super) fn new(n: usize) -> Self {
        Self {
            n,
            grad: vec![0.0; n],
            grad_new: vec![0.0; n],
            x_new: vec![0.0; n],
            direction: vec![0.0; n],
            hessian: vec![0.0; n * n],
            factor: vec![0.0; n * n],
            rhs: vec![0.0; n],
            free: Vec::with_capacity(n),
            is_free: vec![true; n],
            s_mem: vec![vec![0.0; n]; LBFGS_MEMORY],
            y_mem: vec![vec![0.0; n]; LBFGS_MEMORY],
            mem_len: 0,
            mem_head: 0,
            alpha: vec![0.0; LBFGS_MEMORY],
            step_s: vec![0.0; n],
            step_y: vec![0.0; n],
            have_step: false,
        }
    }

    /// Minimises `problem` over the box `[lower, upper]` from `x` (projected onto the box first);
    /// leaves the best point found in `x`.
    pub(super) fn minimize(
        &mut self,
        problem: &mut impl BoxProblem,
        options: &HandSolverOptions,
        x: &mut [f64],
        lower: &[f64],
        upper: &[f64],
    ) -> Outcome {
        debug_assert_eq!(x.len(), self.n);
        for i in 0..self.n {
            x[i] = x[i].clamp(lower[i], upper[i]);
        }
        self.mem_len = 0;
        self.mem_head = 0;
        self.have_step = false;
        let mut f = problem.evaluate(x, &mut self.grad);
        let mut outcome = Outcome {
            iterations: 0,
            evaluations: 1,
            objective: f,
            termination: HandSolveTermination::MaxIterations,
        };
        if !f.is_finite() {
            outcome.termination = HandSolveTermination::LineSearchFailed;
            return outcome;
        }
        while outcome.iterations < options.max_iterations {
            let pg = self.projected_gradient_norm(x, lower, upper);
            if pg <= STATIONARY {
                outcome.termination = HandSolveTermination::Stationary;
                break;
            }
            self.active_set(x, lower, upper, ACTIVE_EPSILON.min(pg));
            let mut accepted = match options.solver {
                HandSolver::ProjectedGaussNewton => {
                    problem.gauss_newton_hessian(&mut self.hessian);
                    self.newton_direction();
                    self.line_search(problem, x, f, lower, upper, &mut outcome)
                }
                HandSolver::ProjectedLbfgs => {
                    self.lbfgs_direction();
                    self.line_search(problem, x, f, lower, upper, &mut outcome)
                }
                HandSolver::ProjectedGradient => None,
            };
            if accepted.is_none() {
                // The (quasi-)Newton direction failed, or this is the gradient method.
                self.mem_len = 0;
                self.gradient_direction();
                accepted = self.line_search(problem, x, f, lower, upper, &mut outcome);
            }
            let Some((f_new, full_step)) = accepted else {
                outcome.termination = HandSolveTermination::LineSearchFailed;
                break;
            };
            outcome.iterations += 1;
            for i in 0..self.n {
                self.step_s[i] = self.x_new[i] - x[i];
                self.step_y[i] = self.grad_new[i] - self.grad[i];
            }
            self.have_step = true;
            if options.solver == HandSolver::ProjectedLbfgs {
                self.remember_step();
            }
            x.copy_from_slice(&self.x_new);
            std::mem::swap(&mut self.grad, &mut self.grad_new);
            let decrease = f - f_new;
            f = f_new;
            outcome.objective = f;
            if decrease < options.ftol_abs && (full_step || !TRUNCATED_STEPS_CONTINUE) {
                outcome.termination = HandSolveTermination::Converged;
                break;
            }
        }
        outcome
    }

    /// `‖x − P(x − ∇f)‖∞`.
    fn projected_gradient_norm(&self, x: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
        (0..self.n)
            .map(|i| (x[i] - (x[i] - self.grad[i]).clamp(lower[i], upper[i])).abs())
            .fold(0.0, f64::max)
    }

    /// The ε-active set: variables within `eps` of a bound that the gradient pushes outward.
    fn active_set(&mut self, x: &[f64], lower: &[f64], upper: &[f64], eps: f64) {
        self.free.clear();
        for i in 0..self.n {
            let g = self.grad[i];
            let active = (x[i] <= lower[i] + eps && g > 0.0) || (x[i] >= upper[i] - eps && g < 0.0);
            self.is_free[i] = !active;
            if !active {
                self.free.push(i);
            }
        }
    }

    /// Newton step on the free variables (`H_FF d_F = −g_F`), diagonally scaled gradient on the
    /// active ones (they end on their bound after the projection).
    fn newton_direction(&mut self) {
        let n = self.n;
        let nf = self.free.len();
        let max_diag = (0..n).map(|i| self.hessian[i * n + i]).fold(0.0, f64::max);
        let mut ridge = 1e-12 * (1.0 + max_diag);
        for i in 0..n {
            if !self.is_free[i] {
                let h = self.hessian[i * n + i].max(ridge);
                self.direction[i] = -self.grad[i] / h;
            }
        }
        loop {
            for (a, &i) in self.free.iter().enumerate() {
                for (b, &j) in self.free.iter().enumerate().take(a + 1) {
                    self.factor[a * nf + b] = self.hessian[i * n + j];
                }
                self.factor[a * nf + a] += ridge;
                self.rhs[a] = -self.grad[i];
            }
            if cholesky_in_place(&mut self.factor[..nf * nf], nf) {
                break;
            }
            ridge = (ridge * 100.0).max(1e-9 * (1.0 + max_diag));
        }
        cholesky_solve(&self.factor[..nf * nf], nf, &mut self.rhs[..nf]);
        for (a, &i) in self.free.iter().enumerate() {
            self.direction[i] = self.rhs[a];
        }
    }

    /// The L-BFGS two-loop recursion on the free variables; scaled gradient on the active ones.
    fn lbfgs_direction(&mut self) {
        if self.mem_len == 0 {
            self.gradient_direction();
            return;
        }
        let newest = (self.mem_head + LBFGS_MEMORY - 1) % LBFGS_MEMORY;
        let (s, y) = (&self.s_mem[newest], &self.y_mem[newest]);
        let gamma = dot(s, y) / dot(y, y);
        let free = &self.free;
        let restricted = |a: &[f64], b: &[f64]| free.iter().map(|&i| a[i] * b[i]).sum::<f64>();
        let d = &mut self.direction;
        d.copy_from_slice(&self.grad);
        for k in 0..self.mem_len {
            let m = (self.mem_head + LBFGS_MEMORY - 1 - k) % LBFGS_MEMORY;
            let sy = restricted(&self.s_mem[m], &self.y_mem[m]);
            if sy <= 1e-16 {
                self.alpha[m] = 0.0;
                continue;
            }
            let a = restricted(&self.s_mem[m], d) / sy;
            self.alpha[m] = a;
            for &i in free {
                d[i] -= a * self.y_mem[m][i];
            }
        }
        for v in d.iter_mut() {
            *v *= gamma;
        }
        for k in (0..self.mem_len).rev() {
            let m = (self.mem_head + LBFGS_MEMORY - 1 - k) % LBFGS_MEMORY;
            let sy = restricted(&self.s_mem[m], &self.y_mem[m]);
            if sy <= 1e-16 {
                continue;
            }
            let b = restricted(&self.y_mem[m], d) / sy;
            for &i in free {
                d[i] += self.s_mem[m][i] * (self.alpha[m] - b);
            }
        }
        for v in d.iter_mut() {
            *v = -*v;
        }
    }

    /// Stores the last step in the L-BFGS memory if it has positive curvature.
    fn remember_step(&mut self) {
        if dot(&self.step_s, &self.step_y) <= 1e-16 * dot(&self.step_y, &self.step_y).max(1e-300) {
            return;
        }
        self.s_mem[self.mem_head].copy_from_slice(&self.step_s);
        self.y_mem[self.mem_head].copy_from_slice(&self.step_y);
        self.mem_head = (self.mem_head + 1) % LBFGS_MEMORY;
        self.mem_len = (self.mem_len + 1).min(LBFGS_MEMORY);
    }

    /// `−λ ∇f` with the spectral (Barzilai–Borwein) step length, or a first step that moves no
    /// variable by more than [`FIRST_STEP`].
    fn gradient_direction(&mut self) {
        let sy = dot(&self.step_s, &self.step_y);
        let length = if self.have_step && sy > 1e-16 {
            (dot(&self.step_s, &self.step_s) / sy).clamp(1e-8, 1e8)
        } else {
            let g_max = self.grad.iter().fold(0.0_f64, |m, g| m.max(g.abs()));
            FIRST_STEP / g_max.max(1e-12)
        };
        for i in 0..self.n {
            self.direction[i] = -length * self.grad[i];
        }
    }

    /// Backtracking along the projection arc; on success `x_new`, `grad_new` hold the accepted
    /// point and the new objective is returned.
    fn line_search(
        &mut self,
        problem: &mut impl BoxProblem,
        x: &[f64],
        f: f64,
        lower: &[f64],
        upper: &[f64],
        outcome: &mut Outcome,
    ) -> Option<(f64, bool)> {
        let mut step = 1.0;
        for _ in 0..MAX_HALVINGS {
            let mut slope = 0.0;
            let mut moved = false;
            for i in 0..self.n {
                let xi = (x[i] + step * self.direction[i]).clamp(lower[i], upper[i]);
                self.x_new[i] = xi;
                slope += self.grad[i] * (xi - x[i]);
                moved |= xi != x[i];
            }
            if !moved || slope >= 0.0 {
                // Not a descent direction (or a vanishing step) along the projection arc.
                return None;
            }
            let f_new = problem.evaluate(&self.x_new, &mut self.grad_new);
            outcome.evaluations += 1;
            if f_new <= f + ARMIJO * slope {
                return Some((f_new, step == 1.0));
            }
            step *= 0.5;
        }
        None
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Cholesky factorisation `A = L Lᵀ` of the lower triangle of the row-major `n × n` matrix `a`,
/// in place (L in the lower triangle). False if `a` is not positive-definite.
fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place, with `L` from [`cholesky_in_place`].
fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A convex quadratic with a known box-constrained minimum.
    struct Quadratic {
        centre: Vec<f64>,
        weights: Vec<f64>,
    }

    impl BoxProblem for Quadratic {
        fn evaluate(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
            let mut f = 0.0;
            for i in 0..x.len() {
                let d = x[i] - self.centre[i];
                f += 0.5 * self.weights[i] * d * d;
                grad[i] = self.weights[i] * d;
            }
            f
        }

        fn gauss_newton_hessian(&mut self, hessian: &mut [f64]) {
            let n = self.centre.len();
            hessian.fill(0.0);
            for i in 0..n {
                hessian[i * n + i] = self.weights[i];
            }
        }
    }

    #[test]
    fn every_method_finds_the_box_constrained_minimum_of_a_quadratic() {
        for solver in [
            HandSolver::ProjectedGaussNewton,
            HandSolver::ProjectedLbfgs,
            HandSolver::ProjectedGradient,
        ] {
            let mut problem = Quadratic {
                centre: vec![2.0, -0.5, 0.3, -3.0],
                weights: vec![1.0, 10.0, 0.5, 3.0],
            };
            let options = HandSolverOptions {
                solver,
                ftol_abs: 1e-14,
                max_iterations: 500,
            };
            let mut x = vec![0.0; 4];
            let lower = [-1.0; 4];
            let upper = [1.0; 4];
            let out = BoxSolver::new(4).minimize(&mut problem, &options, &mut x, &lower, &upper);
            let expected = [1.0, -0.5, 0.3, -1.0];
            for i in 0..4 {
                assert!(
                    (x[i] - expected[i]).abs() < 1e-5,
                    "{solver:?}: x = {x:?}, {out:?}"
                );
            }
        }
    }

    #[test]
    fn cholesky_solves_a_spd_system() {
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let mut l = a;
        assert!(cholesky_in_place(&mut l, 3));
        let mut b = [1.0, 2.0, 3.0];
        cholesky_solve(&l, 3, &mut b);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[i * 3 + j] * b[j]).sum();
            assert!((r - [1.0, 2.0, 3.0][i]).abs() < 1e-12);
        }
        let mut not_pd = [1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut not_pd, 2));
    }
}
