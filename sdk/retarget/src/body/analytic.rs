//! Decomposition of a rotation onto joint axes (the [module docs](super), step 3): the
//! Paden–Kahan subproblems, the least-squares projections and the Gauss–Newton polish.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use signbot_core::motion::skeleton::rotation_to_vector;
use signbot_core::spatial::axis_angle_rotation;

use super::MAX_ENTRY_DOFS;

/// Iteration cap of the decomposition's Gauss–Newton polish.
const POLISH_ITERATIONS: usize = 50;

/// Residual \[rad\] below which a decomposition counts as exact.
const EXACT: f64 = 1e-9;

#[derive(Debug, Clone, Copy)]
pub(super) struct Solution {
    pub(super) angles: [f64; MAX_ENTRY_DOFS],
    /// Amount by which each angle was beyond its limit before clamping (0 if not).
    pub(super) excess: [f64; MAX_ENTRY_DOFS],
    pub(super) residual: f64,
    pub(super) iterations: usize,
}

/// `R(w₁,θ₁) ⋯ R(w_n,θ_n) = target` for unit axes `w` (module docs, step 3), continuous with
/// `prev` and within `[lower, upper]`.
pub(super) fn decompose(
    w: &[Vector3<f64>],
    target: &Matrix3<f64>,
    prev: &[f64],
    lower: &[f64],
    upper: &[f64],
) -> Solution {
    let n = w.len();
    let mut candidates = [[0.0; MAX_ENTRY_DOFS]; 3];
    let mut count = 0;
    match n {
        1 => {
            candidates[0][0] = project_one(&w[0], target);
            count = 1;
        }
        2 => {
            // Align the second axis, then project what is left onto it.
            let t1 = subproblem1(&w[0], &w[1], &(target * w[1])).unwrap_or(prev[0]);
            let rest = axis_angle_rotation(&w[0], t1).transpose() * target;
            candidates[0][0] = t1;
            candidates[0][1] = project_one(&w[1], &rest);
            candidates[1][..2].copy_from_slice(&prev[..2]);
            count = 2;
        }
        3 => {
            let (solutions, found) = paden_kahan(w, target, prev);
            for c in &solutions[..found] {
                candidates[count][..3].copy_from_slice(c);
                count += 1;
            }
            if count == 0 {
                candidates[0][..3].copy_from_slice(&prev[..3]);
                count = 1;
            }
        }
        _ => {
            candidates[0][..n].copy_from_slice(&prev[..n]);
            count = 1;
        }
    }
    // Unwrap to the branch nearest the previous frame, prefer candidates within the limits.
    let mut best: Option<(f64, Solution)> = None;
    for c in candidates.iter().take(count) {
        let mut angles = [0.0; MAX_ENTRY_DOFS];
        let mut excess = [0.0; MAX_ENTRY_DOFS];
        let mut violation = 0.0;
        let mut distance = 0.0;
        for k in 0..n {
            let (a, e) = place_in_limits(c[k], prev[k], lower[k], upper[k]);
            angles[k] = a;
            excess[k] = e;
            violation += e;
            distance += (a - prev[k]) * (a - prev[k]);
        }
        let mut sol = Solution {
            angles,
            excess,
            residual: f64::INFINITY,
            iterations: 0,
        };
        let exact = residual(w, target, &sol.angles[..n]);
        if n == 1 || (exact < EXACT && violation == 0.0) {
            sol.residual = exact;
        } else {
            polish(w, target, &mut sol, lower, upper);
        }
        // Two-joint (least-squares) candidates compete on their residual first.
        let cost = if n == 3 || n == 1 {
            1e3 * violation + distance
        } else {
            1e6 * sol.residual + 1e3 * violation + distance
        };
        if best.as_ref().is_none_or(|(b, _)| cost < *b) {
            best = Some((cost, sol));
        }
    }
    best.map(|(_, s)| s).expect("at least one candidate")
}

/// The angle of `R(w, θ)` closest to `t` (Frobenius): `atan2(w·vee(t − tᵀ), tr t − wᵀ t w)`.
fn project_one(w: &Vector3<f64>, t: &Matrix3<f64>) -> f64 {
    let v = Vector3::new(
        t[(2, 1)] - t[(1, 2)],
        t[(0, 2)] - t[(2, 0)],
        t[(1, 0)] - t[(0, 1)],
    );
    w.dot(&v).atan2(t.trace() - w.dot(&(t * w)))
}

/// Paden–Kahan subproblem 1: θ with `R(w, θ) p = q` (projections onto the plane ⟂ w); `None`
/// when `p` or `q` is (nearly) along `w`.
fn subproblem1(w: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> Option<f64> {
    let pp = p - w * w.dot(p);
    let qq = q - w * w.dot(q);
    if pp.norm() < 1e-9 || qq.norm() < 1e-9 {
        return None;
    }
    Some(w.dot(&pp.cross(&qq)).atan2(pp.dot(&qq)))
}

/// The (up to two) exact solutions of `R(w₁,θ₁)R(w₂,θ₂)R(w₃,θ₃) = t` by subproblems 2 and 1;
/// the nearest point when `t w₃` is out of reach.
fn paden_kahan(w: &[Vector3<f64>], t: &Matrix3<f64>, prev: &[f64]) -> ([[f64; 3]; 2], usize) {
    let (w1, w2, w3) = (w[0], w[1], w[2]);
    let p = w3;
    let q = t * w3;
    let rho = w1.dot(&w2);
    let den = 1.0 - rho * rho;
    let mut out = [[0.0; 3]; 2];
    if den < 1e-12 {
        return (out, 0);
    }
    let a = w1.dot(&q);
    let b = w2.dot(&p);
    let alpha = (a - rho * b) / den;
    let beta = (b - rho * a) / den;
    let n = w1.cross(&w2);
    let gamma2 = (p.norm_squared() - alpha * alpha - beta * beta - 2.0 * alpha * beta * rho) / den;
    let gamma = gamma2.max(0.0).sqrt();
    let signs: &[f64] = if gamma > 1e-12 { &[1.0, -1.0] } else { &[1.0] };
    for (slot, &s) in signs.iter().enumerate() {
        let c = w1 * alpha + w2 * beta + n * (s * gamma);
        let t2 = subproblem1(&w2, &p, &c).unwrap_or(prev[1]);
        let t1 = subproblem1(&w1, &c, &q).unwrap_or(prev[0]);
        let r12 = axis_angle_rotation(&w1, t1) * axis_angle_rotation(&w2, t2);
        let t3 = project_one(&w3, &(r12.transpose() * t));
        out[slot] = [t1, t2, t3];
    }
    (out, signs.len())
}

/// Rotation error `|log(t R(θ)ᵀ)|`.
fn residual(w: &[Vector3<f64>], t: &Matrix3<f64>, angles: &[f64]) -> f64 {
    let mut r = Matrix3::identity();
    for (wk, &a) in w.iter().zip(angles) {
        r *= axis_angle_rotation(wk, a);
    }
    rotation_to_vector(&(t * r.transpose())).norm()
}

/// `angle` moved by 2π to the branch nearest `prev`, then, if outside `[lo, hi]`, to a branch
/// inside when there is one, else clamped to the limit nearer on the circle. Returns the angle
/// and how far beyond the limit it was (0 when inside).
fn place_in_limits(angle: f64, prev: f64, lo: f64, hi: f64) -> (f64, f64) {
    use std::f64::consts::TAU;
    let mut a = angle + TAU * ((prev - angle) / TAU).round();
    if a >= lo && a <= hi {
        return (a, 0.0);
    }
    // Another branch inside the limits?
    let up = a + TAU * ((lo - a) / TAU).ceil();
    let down = a - TAU * ((a - hi) / TAU).ceil();
    let inside: Vec<f64> = [up, down]
        .into_iter()
        .filter(|x| *x >= lo && *x <= hi)
        .collect();
    if let Some(&b) = inside
        .iter()
        .min_by(|x, y| (*x - prev).abs().total_cmp(&(*y - prev).abs()))
    {
        return (b, 0.0);
    }
    // Clamp to the limit nearer on the circle.
    let circ = |x: f64| {
        let d = (a - x).rem_euclid(TAU);
        d.min(TAU - d)
    };
    let (d_lo, d_hi) = (circ(lo), circ(hi));
    if d_lo <= d_hi {
        a = lo;
        (a, d_lo)
    } else {
        a = hi;
        (a, d_hi)
    }
}

/// Projected Gauss–Newton / Levenberg–Marquardt on `e = log(t R(θ)ᵀ)` within the limits.
fn polish(w: &[Vector3<f64>], t: &Matrix3<f64>, sol: &mut Solution, lower: &[f64], upper: &[f64]) {
    let n = w.len();
    let mut jac = [Vector3::zeros(); MAX_ENTRY_DOFS];
    let mut converged = false;
    let mut res = f64::INFINITY;
    let mut iterations = 0;
    for it in 0..POLISH_ITERATIONS {
        iterations = it;
        let mut acc = Matrix3::identity();
        for k in 0..n {
            jac[k] = acc * w[k];
            acc *= axis_angle_rotation(&w[k], sol.angles[k]);
        }
        let e = rotation_to_vector(&(t * acc.transpose()));
        res = e.norm();
        if res < 1e-13 {
            converged = true;
            break;
        }
        let mut g = [0.0; MAX_ENTRY_DOFS];
        for k in 0..n {
            g[k] = jac[k].dot(&e);
        }
        // Active set: at a limit with the step pointing out.
        let mut free = [true; MAX_ENTRY_DOFS];
        let mut pg: f64 = 0.0;
        for k in 0..n {
            let at_lo = sol.angles[k] <= lower[k] && g[k] < 0.0;
            let at_hi = sol.angles[k] >= upper[k] && g[k] > 0.0;
            free[k] = !(at_lo || at_hi);
            if free[k] {
                pg = pg.max(g[k].abs());
            }
        }
        if pg < 1e-12 {
            converged = true;
            break;
        }
        let mut idx = [0usize; MAX_ENTRY_DOFS];
        let mut m = 0;
        for k in (0..n).filter(|&k| free[k]) {
            idx[m] = k;
            m += 1;
        }
        let idx = &idx[..m];
        // The damped normal equations `(JᵀJ + λI) step = Jᵀe` on the free joints.
        let mut h = DMatrix::from_fn(m, m, |i, j| jac[idx[i]].dot(&jac[idx[j]]));
        for i in 0..m {
            h[(i, i)] += 1e-12 + 1e-9 * res;
        }
        let Some(cholesky) = h.cholesky() else {
            break;
        };
        let step = cholesky.solve(&DVector::from_fn(m, |i, _| g[idx[i]]));
        let mut largest: f64 = 0.0;
        for (i, &k) in idx.iter().enumerate() {
            let new = (sol.angles[k] + step[i]).clamp(lower[k], upper[k]);
            largest = largest.max((new - sol.angles[k]).abs());
            sol.angles[k] = new;
        }
        if largest < 1e-14 {
            converged = true;
            break;
        }
    }
    sol.residual = if converged {
        res
    } else {
        residual(w, t, &sol.angles[..n])
    };
    sol.iterations = iterations + 1;
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rot(w: &[Vector3<f64>], angles: &[f64]) -> Matrix3<f64> {
        w.iter()
            .zip(angles)
            .fold(Matrix3::identity(), |r, (w, &a)| {
                r * axis_angle_rotation(w, a)
            })
    }

    /// A deterministic sequence in [0, 1).
    fn noise(k: usize) -> f64 {
        ((k as f64 * 12.9898).sin() * 43758.5453).rem_euclid(1.0)
    }

    const FREE: [f64; 3] = [-10.0, -10.0, -10.0];
    const FREE_HI: [f64; 3] = [10.0, 10.0, 10.0];

    #[test]
    fn three_axes_with_a_tilted_first_axis_decompose_exactly() {
        // H1's shoulder: pitch about y tilted 25° about x, then roll x, then yaw z.
        let tilt = 25f64.to_radians();
        let w = [
            Vector3::new(0.0, tilt.cos(), tilt.sin()),
            Vector3::x(),
            Vector3::z(),
        ];
        for k in 0..200 {
            let truth = [
                2.0 * noise(3 * k) - 1.0,
                1.2 * noise(3 * k + 1) - 0.6,
                2.0 * noise(3 * k + 2) - 1.0,
            ];
            let prev = [truth[0] + 0.05, truth[1] - 0.05, truth[2] + 0.05];
            let s = decompose(&w, &rot(&w, &truth), &prev, &FREE, &FREE_HI);
            for (angle, expected) in s.angles.iter().zip(truth) {
                assert!((angle - expected).abs() < 1e-10, "{k}: {:?}", s.angles);
            }
            assert!(s.residual < 1e-12);
        }
    }

    #[test]
    fn general_axes_find_the_branch_nearest_the_previous_frame() {
        // Non-orthogonal everywhere: reachable targets (made from angles) are solved exactly, and
        // of the two solutions the one near the previous frame is taken.
        let w = [
            Vector3::new(0.1, 0.9, 0.3).normalize(),
            Vector3::new(1.0, -0.2, 0.4).normalize(),
            Vector3::new(-0.3, 0.2, 1.0).normalize(),
        ];
        for k in 0..200 {
            let truth = [
                2.0 * noise(7 * k) - 1.0,
                2.0 * noise(7 * k + 1) - 1.0,
                2.0 * noise(7 * k + 2) - 1.0,
            ];
            let t = rot(&w, &truth);
            let s = decompose(&w, &t, &truth, &FREE, &FREE_HI);
            assert!(s.residual < 1e-9, "{k}: {}", s.residual);
            for i in 0..3 {
                assert!(
                    (s.angles[i] - truth[i]).abs() < 1e-8,
                    "{k}: {:?} vs {truth:?}",
                    s.angles
                );
            }
        }
    }

    #[test]
    fn angles_unwrap_towards_the_previous_frame_and_respect_limits() {
        let w = [Vector3::x(), Vector3::y(), Vector3::z()];
        let truth = [PI - 0.01, 0.2, -0.3];
        let t = rot(&w, &truth);
        // Coming from just past +π: stays on that side (+π + 0.05 ≡ −π + 0.05).
        let s = decompose(
            &w,
            &rot(&w, &[PI + 0.05, 0.2, -0.3]),
            &truth,
            &FREE,
            &FREE_HI,
        );
        assert!((s.angles[0] - (PI + 0.05)).abs() < 1e-9, "{:?}", s.angles);
        // Limits [−4, 4] allow the unwrapped value; limits [−π, π] do not: a solution inside them
        // (exact, unclamped) is taken instead.
        let s = decompose(
            &w,
            &rot(&w, &[PI + 0.05, 0.2, -0.3]),
            &truth,
            &[-4.0; 3],
            &[4.0; 3],
        );
        assert!((s.angles[0] - (PI + 0.05)).abs() < 1e-9, "{:?}", s.angles);
        let lo = [-PI, -10.0, -10.0];
        let hi = [PI, 10.0, 10.0];
        let s = decompose(&w, &rot(&w, &[PI + 0.05, 0.2, -0.3]), &truth, &lo, &hi);
        assert!(s.angles[0].abs() <= PI && s.residual < 1e-9 && s.excess[0] == 0.0);
        // Limits that exclude both solutions (θ₁ = π − 0.01, or θ₂ = π − 0.2 on the other
        // branch): clamped, the excess reported, the others re-solved.
        let lo = [-1.0, -1.0, -10.0];
        let hi = [1.0, 1.0, 10.0];
        let s = decompose(&w, &t, &[0.9, 0.2, -0.3], &lo, &hi);
        assert!((0..3).all(|i| s.angles[i] >= lo[i] && s.angles[i] <= hi[i]));
        let clamped: Vec<usize> = (0..3).filter(|&i| s.excess[i] > 0.0).collect();
        assert!(!clamped.is_empty(), "{:?}", s.angles);
        for i in clamped {
            assert!(s.angles[i] == lo[i] || s.angles[i] == hi[i]);
        }
        // The smaller violation wins: the second branch needs θ₂ = π − 0.2 (0.94 over), the first
        // θ₁ = π − 0.01 (2.13 over).
        assert!((s.excess[1] - (PI - 1.2)).abs() < 1e-9, "{:?}", s.excess);
        assert!(s.residual > 0.1 && s.residual < PI - 1.2 + 1e-9);
    }

    #[test]
    fn gimbal_lock_keeps_the_previous_first_angle() {
        // x, y, x with θ₂ = 0: only θ₁ + θ₃ is determined.
        let w = [Vector3::x(), Vector3::y(), Vector3::x()];
        let t = rot(&w, &[0.7, 0.0, 0.2]);
        let s = decompose(&w, &t, &[0.4, 0.0, 0.0], &FREE, &FREE_HI);
        assert!(s.residual < 1e-12);
        assert!((s.angles[0] - 0.4).abs() < 1e-12 && (s.angles[2] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn one_and_two_joints_are_least_squares_projections() {
        // One joint: the twist about the axis of a rotation with some swing.
        let w = [Vector3::z()];
        let t = axis_angle_rotation(&Vector3::z(), 0.8) * axis_angle_rotation(&Vector3::x(), 0.1);
        let s = decompose(&w, &t, &[0.0], &[-3.0], &[3.0]);
        assert!((s.angles[0] - 0.8).abs() < 1e-12);
        assert!((s.residual - 0.1).abs() < 1e-12);
        // Two joints, exactly reachable.
        let w = [Vector3::y(), Vector3::x()];
        let t = rot(&w, &[0.5, -0.7]);
        let s = decompose(&w, &t, &[0.0, 0.0], &[-3.0, -3.0], &[3.0, 3.0]);
        assert!((s.angles[0] - 0.5).abs() < 1e-9 && (s.angles[1] + 0.7).abs() < 1e-9);
    }
}
