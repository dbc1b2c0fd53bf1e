//! The adaptive, error-controlled solver of the `ADAPTIVE` mode: the Rosenbrock-W method
//! ROS34PW2 (4 stages, order 3 with an embedded order-2 error estimate, L-stable, stiffly
//! accurate; J. Rang and L. Angermann, *New Rosenbrock W-methods of order 3 for partial
//! differential algebraic equations of index 1*, BIT Numer. Math. 45, 2005, pp. 761–787,
//! table "ROS34PW2"), written in the form of E. Hairer and G. Wanner, *Solving Ordinary
//! Differential Equations II*, 2nd ed., §IV.7, eq. (7.4) with the matrix W ≈ ∂f/∂x:
//!
//! (I − γ h W) k_i = h f(x + Σ_{j<i} α_ij k_j) + h W Σ_{j<i} γ_ij k_j,  x₊ = x + Σ b_i k_i,
//! error estimate Σ (b_i − b̂_i) k_i.
//!
//! Being a W-method, its order does not depend on W being the exact Jacobian (Hairer & Wanner
//! II, §IV.7, "W-methods"), so one finite-difference Jacobian ([`fd_jacobian`]) is reused over
//! many steps and refreshed only when a step is rejected with an old one or after
//! [`JAC_MAX_AGE`] accepted steps. For the same reason the LU factors of I − γ h₀ W are reused
//! for a step of size h within [`LU_REUSE`] of h₀: that step is the W-method with the matrix
//! (h₀/h)·W, i.e. (I − γ h₀ W) k_i = h f(·) + h₀ W Σ γ_ij k_j, so a step whose size differs
//! from the last one only in its last bits, or by a few per cent (as the steps that end at a
//! delay breakpoint do), costs no new factorization. Step sizes follow the standard controller of Hairer &
//! Wanner II, §IV.8, eq. (8.21) without the predictive part: h₊ = h · min(6, max(0.2,
//! 0.9 · err^(−1/3))), err the weighted RMS norm of II §IV.8 (8.20-like, with
//! sc_i = atol_i + rtol · max(|x_i|, |x₊_i|)).
//!
//! The stages are computed in the transformed variables u_i = Σ_{j≤i} γ_ij k_j of Hairer &
//! Wanner II, §IV.7, eq. (7.4'), which need no product with W: with Γ = (γ_ij) (diagonal γ),
//! (a_ij) = (α_ij) Γ⁻¹, (c_ij) = diag(1/γ) − Γ⁻¹ and m = b Γ⁻¹,
//!
//! (I − γ h W) u_i = γ h f(x + Σ_{j<i} a_ij u_j) + γ Σ_{j<i} c_ij u_j,  x₊ = x + Σ m_j u_j.
//!
//! Everything here is allocation-free (fixed-size arrays and nalgebra vectors on the stack).

// The tableau is written with the digits published by Rang & Angermann.
#![allow(clippy::excessive_precision)]

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::state::{N_STATES, STEADY_STATE_SCALE};

/// A state-sized vector.
pub type Vec8 = SVector<f64, N_STATES>;
/// A state-sized square matrix.
pub type Mat8 = SMatrix<f64, N_STATES, N_STATES>;

fmi2::enumeration! {
    /// The time-integration method of the plant (FMU parameter `solver`).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
    pub enum SolverKind: "Solver" {
        #[default]
        Rk4 = "RK4", "Classical RK4 at the fixed step h_max with the Simulink memory semantics of the cylinder loop (the authors' model; default)";
        Adaptive = "ADAPTIVE", "Rosenbrock-W method ROS34PW2 with error control (relative tolerance: the experiment's, else rel_tol), cylinder loop converged at every evaluation; long communication steps cost what the dynamics need";
    }
}

/// γ of ROS34PW2.
pub const GAMMA: f64 = 4.358_665_215_084_59e-1;
/// α_ij of ROS34PW2 (strictly lower triangular; row i, column j).
const ALPHA: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [8.717_330_430_169_180_1e-1, 0.0, 0.0],
    [8.445_706_001_536_942_3e-1, -1.129_906_423_648_418_5e-1, 0.0],
    [0.0, 0.0, 1.0],
];
/// γ_ij of ROS34PW2 (strictly lower part; the diagonal is [`GAMMA`]).
const GAMMA_IJ: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [-8.717_330_430_169_180_1e-1, 0.0, 0.0],
    [-9.033_805_701_304_408_2e-1, 5.418_067_238_809_532_6e-2, 0.0],
    [2.421_238_070_609_534_6e-1, -1.223_250_583_904_514_7, 5.452_602_553_351_021_4e-1],
];
/// Weights b_i (order 3).
const B: [f64; 4] = [2.421_238_070_609_534_6e-1, -1.223_250_583_904_514_7, 1.545_260_255_335_102, GAMMA];
/// Embedded weights b̂_i (order 2).
const B_HAT: [f64; 4] = [3.781_090_314_581_936_9e-1, -9.604_229_221_242_317_8e-2, 5.0e-1, 2.179_332_607_542_295e-1];

/// Γ⁻¹ of the lower triangular Γ = (γ_ij) with diagonal γ (forward substitution).
const fn gamma_inverse() -> [[f64; 4]; 4] {
    let mut g = [[0.0; 4]; 4];
    let mut i = 0;
    while i < 4 {
        g[i][i] = 1.0 / GAMMA;
        let mut j = 0;
        while j < i {
            // (Γ Γ⁻¹)_ij = 0: γ (Γ⁻¹)_ij = −Σ_{j≤l<i} γ_il (Γ⁻¹)_lj
            let mut acc = 0.0;
            let mut l = j;
            while l < i {
                acc += GAMMA_IJ[i][l] * g[l][j];
                l += 1;
            }
            g[i][j] = -acc / GAMMA;
            j += 1;
        }
        i += 1;
    }
    g
}

/// The coefficients of the transformed stages (module documentation): (a_ij, c_ij, m_j, m_j −
/// m̂_j).
struct Transformed {
    a: [[f64; 4]; 4],
    c: [[f64; 4]; 4],
    m: [f64; 4],
    e: [f64; 4],
}

const fn transformed() -> Transformed {
    let gi = gamma_inverse();
    let mut t = Transformed { a: [[0.0; 4]; 4], c: [[0.0; 4]; 4], m: [0.0; 4], e: [0.0; 4] };
    let mut i = 0;
    while i < 4 {
        let mut j = 0;
        while j < 4 {
            let mut acc = 0.0;
            let mut l = 0;
            while l < 3 {
                acc += ALPHA[i][l] * gi[l][j];
                l += 1;
            }
            t.a[i][j] = acc;
            t.c[i][j] = if i == j { 1.0 / GAMMA - gi[i][j] } else { -gi[i][j] };
            j += 1;
        }
        let mut acc = 0.0;
        let mut acc_hat = 0.0;
        let mut l = 0;
        while l < 4 {
            acc += B[l] * gi[l][i];
            acc_hat += B_HAT[l] * gi[l][i];
            l += 1;
        }
        t.m[i] = acc;
        t.e[i] = acc - acc_hat;
        i += 1;
    }
    t
}

/// The coefficients of the transformed stages, computed once at compile time.
const TR: Transformed = transformed();

/// LU factors with partial pivoting of an 8×8 matrix (G. H. Golub and C. F. Van Loan, *Matrix
/// Computations*, 4th ed., 2013, Algorithm 3.4.1, "Gaussian elimination with partial
/// pivoting"), for the stage solves.
#[derive(Clone, Copy, Debug)]
struct Lu8 {
    /// L (unit lower, below the diagonal) and U (on and above it), row-major, rows swapped.
    a: [[f64; N_STATES]; N_STATES],
    /// 1 / U_ii.
    inv_diag: [f64; N_STATES],
    /// Row k was swapped with row piv[k] at elimination step k.
    piv: [usize; N_STATES],
}

impl Lu8 {
    /// Factors `a`; `None` if a pivot is zero or a factor is not finite.
    #[allow(clippy::needless_range_loop)]
    fn new(mut a: [[f64; N_STATES]; N_STATES]) -> Option<Self> {
        let mut piv = [0; N_STATES];
        let mut inv_diag = [0.0; N_STATES];
        for k in 0..N_STATES {
            let mut p = k;
            for i in k + 1..N_STATES {
                if a[i][k].abs() > a[p][k].abs() {
                    p = i;
                }
            }
            let pivot = a[p][k];
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            a.swap(k, p);
            piv[k] = p;
            let inv = 1.0 / pivot;
            inv_diag[k] = inv;
            for i in k + 1..N_STATES {
                let l = a[i][k] * inv;
                a[i][k] = l;
                for j in k + 1..N_STATES {
                    a[i][j] -= l * a[k][j];
                }
            }
        }
        a.iter().flatten().chain(&inv_diag).all(|v| v.is_finite()).then_some(Lu8 { a, inv_diag, piv })
    }

    /// Solves A y = b in place.
    fn solve(&self, b: &mut Vec8) {
        for k in 0..N_STATES {
            b.swap_rows(k, self.piv[k]);
        }
        for i in 1..N_STATES {
            let mut s = b[i];
            for j in 0..i {
                s -= self.a[i][j] * b[j];
            }
            b[i] = s;
        }
        for i in (0..N_STATES).rev() {
            let mut s = b[i];
            for j in i + 1..N_STATES {
                s -= self.a[i][j] * b[j];
            }
            b[i] = s * self.inv_diag[i];
        }
    }
}

/// Largest relative difference |h/h₀ − 1| of a step size h from the size h₀ the LU factors were
/// computed for at which they are reused (the matrix then is (h₀/h)·W; the method stays
/// A-stable for factors in [0.7, 2], and at 1 ± 0.05 the damping of infinitely stiff modes is
/// |R(∞)| < 0.1, computed from the tableau).
pub const LU_REUSE: f64 = 0.05;
/// Accepted steps after which the Jacobian is recomputed even without a rejection.
pub const JAC_MAX_AGE: u32 = 100;
/// Largest step of the adaptive solver [s].
pub const H_CAP: f64 = 10.0;
/// Smallest step of the adaptive solver [s] before the step is given up (plus 16 ulp of t).
pub const H_MIN: f64 = 1e-10;
/// Most step attempts (accepted or rejected) in one communication step.
pub const MAX_ATTEMPTS: u32 = 200_000;
/// Smallest and largest allowed relative tolerance.
pub const REL_TOL_RANGE: (f64, f64) = (1e-12, 1e-2);
/// Default relative tolerance (when fmi2SetupExperiment gives none).
pub const DEFAULT_REL_TOL: f64 = 1e-6;

/// Per-state error scales: atol_i = rtol · [`STEADY_STATE_SCALE`]_i (the typical magnitudes
/// of docs/plant-model.md#initialisation: 10⁵ Pa, 0.2, 10⁴ rad/s, 100 %), so that the absolute tolerance of every
/// state is the relative tolerance of its typical size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerances, per state.
    pub atol: [f64; N_STATES],
}

impl Tolerances {
    /// rtol with the per-state absolute tolerances rtol · s_i.
    pub fn new(rtol: f64) -> Self {
        let mut atol = [0.0; N_STATES];
        for (a, s) in atol.iter_mut().zip(STEADY_STATE_SCALE) {
            *a = rtol * s;
        }
        Tolerances { rtol, atol }
    }

    /// Weighted RMS norm of the error estimate `e` of the step x → xn.
    pub fn error_norm(&self, e: &Vec8, x: &Vec8, xn: &Vec8) -> f64 {
        let mut acc = 0.0;
        for i in 0..N_STATES {
            let sc = self.atol[i] + self.rtol * x[i].abs().max(xn[i].abs());
            let r = e[i] / sc;
            acc += r * r;
        }
        (acc / N_STATES as f64).sqrt()
    }
}

/// The state of the adaptive solver carried from step to step (part of the FMU state, so
/// that a restored FMU continues bit for bit).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WState {
    /// Proposed size of the next step [s]; 0 = choose one ([`initial_step`]).
    pub h: f64,
    /// The Jacobian approximation W (row-major), valid if `jac_valid`.
    jac: [[f64; N_STATES]; N_STATES],
    jac_valid: bool,
    /// Accepted steps since W was computed.
    jac_age: u32,
    /// The step size h₀ of the LU factors in use (0: none). Part of the state, since it
    /// enters the steps that reuse the factors.
    #[serde(default)]
    lu_h: f64,
    /// LU of (I − γ h₀ W) (a cache, rebuilt from `jac` and `lu_h` after a restore: the same
    /// bits).
    #[serde(skip)]
    lu: Option<Lu8>,
}

impl Default for WState {
    fn default() -> Self {
        WState { h: 0.0, jac: [[0.0; N_STATES]; N_STATES], jac_valid: false, jac_age: 0, lu_h: 0.0, lu: None }
    }
}

impl WState {
    /// Forgets everything (after initialize or a discontinuity of the configuration).
    pub fn reset(&mut self) {
        *self = WState::default();
    }

    /// Checks a deserialized solver state: finite step and Jacobian, step within bounds.
    pub fn check(&self) -> Result<(), String> {
        if !(self.h.is_finite() && (0.0..=H_CAP).contains(&self.h)) {
            return Err(format!("adaptive solver step {} is not in [0, {H_CAP}] s", self.h));
        }
        if self.jac.iter().flatten().any(|v| !v.is_finite()) {
            return Err("adaptive solver Jacobian is not finite".to_string());
        }
        if !(self.lu_h.is_finite() && (0.0..=H_CAP).contains(&self.lu_h)) {
            return Err(format!("adaptive solver LU step {} is not in [0, {H_CAP}] s", self.lu_h));
        }
        if self.jac_age > JAC_MAX_AGE {
            return Err(format!("adaptive solver Jacobian age {} is above {JAC_MAX_AGE}", self.jac_age));
        }
        Ok(())
    }

    /// True if W must be (re)computed before the next step.
    pub fn needs_jacobian(&self) -> bool {
        !self.jac_valid || self.jac_age >= JAC_MAX_AGE
    }

    /// True if W was computed at an earlier accepted step (a rejection may then be W's fault).
    pub fn jacobian_is_old(&self) -> bool {
        self.jac_age > 0
    }

    /// Stores a new W; a W with a non-finite entry is replaced by 0 (with W = 0 the method is
    /// an explicit Runge–Kutta method, still of order 3).
    pub fn set_jacobian(&mut self, w: &Mat8) {
        let finite = w.iter().all(|v| v.is_finite());
        for i in 0..N_STATES {
            for j in 0..N_STATES {
                self.jac[i][j] = if finite { w[(i, j)] } else { 0.0 };
            }
        }
        self.jac_valid = true;
        self.jac_age = 0;
        self.lu_h = 0.0;
        self.lu = None;
    }

    /// Marks W as out of date.
    pub fn invalidate_jacobian(&mut self) {
        self.jac_valid = false;
        self.lu_h = 0.0;
        self.lu = None;
    }

    /// Counts an accepted step for the age of W.
    pub fn accepted(&mut self) {
        self.jac_age = self.jac_age.saturating_add(1);
    }

    #[cfg(test)]
    fn w(&self) -> Mat8 {
        Mat8::from_fn(|i, j| self.jac[i][j])
    }

    /// One ROS34PW2 step of size `h` from `x` with f(x) = `fx` already known. Returns the new
    /// state and the error estimate, or `None` if I − γhW is singular. `f` is called 3 times.
    /// The LU factors of the last step are reused if its size is within [`LU_REUSE`] of `h`.
    #[allow(clippy::needless_range_loop)]
    pub fn step(&mut self, f: &mut impl FnMut(&Vec8) -> Vec8, x: &Vec8, fx: &Vec8, h: f64) -> Option<(Vec8, Vec8)> {
        let reuse = self.lu_h > 0.0 && (h / self.lu_h - 1.0).abs() <= LU_REUSE;
        if !reuse {
            self.lu_h = h;
            self.lu = None;
        }
        if self.lu.is_none() {
            // New factors, or the factors of `lu_h` rebuilt after a restore (the same bits).
            let gh = GAMMA * self.lu_h;
            let mut m = [[0.0; N_STATES]; N_STATES];
            for (i, row) in m.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = if i == j { 1.0 } else { 0.0 } - gh * self.jac[i][j];
                }
            }
            match Lu8::new(m) {
                Some(lu) => self.lu = Some(lu),
                None => {
                    self.lu_h = 0.0;
                    return None;
                }
            }
        }
        let lu = self.lu.as_ref()?;
        // Transformed stages (module documentation); with reused factors of h₀ this is the
        // W-method with the matrix (h₀/h)·W.
        let gh = GAMMA * h;
        let mut u = [Vec8::zeros(); 4];
        for i in 0..4 {
            let mut xs = *x;
            let mut cs = Vec8::zeros();
            for j in 0..i {
                xs += u[j] * TR.a[i][j];
                cs += u[j] * TR.c[i][j];
            }
            let fi = if i == 0 { *fx } else { f(&xs) };
            let mut rhs = fi * gh + cs * GAMMA;
            lu.solve(&mut rhs);
            u[i] = rhs;
        }
        let mut xn = *x;
        let mut err = Vec8::zeros();
        for i in 0..4 {
            xn += u[i] * TR.m[i];
            err += u[i] * TR.e[i];
        }
        Some((xn, err))
    }
}

/// Solves A y = b by the LU factors with partial pivoting of A; `None` if A is singular or a
/// factor is not finite.
pub fn solve(a: &Mat8, b: &Vec8) -> Option<Vec8> {
    let lu = Lu8::new(std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)])))?;
    let mut y = *b;
    lu.solve(&mut y);
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// Forward-difference Jacobian of `f` at `x` (f(x) = `fx` known): 8 evaluations. Column j uses
/// δ_j = √ε · max(|x_j|, 10⁻³ s_j) (s the typical magnitudes of [`STEADY_STATE_SCALE`]),
/// pointing inwards when `x_j + δ_j` would pass `upper[j]` (the limited integrators).
pub fn fd_jacobian(f: &mut impl FnMut(&Vec8) -> Vec8, x: &Vec8, fx: &Vec8, upper: &[f64; N_STATES]) -> Mat8 {
    let mut w = Mat8::zeros();
    let sq = f64::EPSILON.sqrt();
    for j in 0..N_STATES {
        let mut d = sq * x[j].abs().max(1e-3 * STEADY_STATE_SCALE[j]);
        if x[j] + d > upper[j] {
            d = -d;
        }
        let mut xp = *x;
        xp[j] += d;
        let d = xp[j] - x[j]; // the increment actually represented
        let fp = f(&xp);
        for i in 0..N_STATES {
            w[(i, j)] = (fp[i] - fx[i]) / d;
        }
    }
    w
}

/// Starting step (Hairer, Nørsett & Wanner I, §II.4, the first part of the "starting step
/// size" algorithm): 0.01 ‖x‖/‖f(x)‖ in the weighted norm, within [10⁻⁶, 10⁻²] s.
pub fn initial_step(tol: &Tolerances, x: &Vec8, fx: &Vec8) -> f64 {
    let d0 = tol.error_norm(x, x, x);
    let d1 = tol.error_norm(fx, x, x);
    let h = if d1 > 1e-300 { 0.01 * d0 / d1 } else { 1e-2 };
    h.clamp(1e-6, 1e-2)
}

/// Next step size after a step of size `h` with error norm `err` (Hairer & Wanner II,
/// §IV.8 (8.21) with q = 3): growth at most ×6, and ×1 after a rejection in the same step.
pub fn next_step(h: f64, err: f64, after_reject: bool) -> f64 {
    let fac = if err > 0.0 { 0.9 * err.powf(-1.0 / 3.0) } else { 6.0 };
    let hi = if after_reject { 1.0 } else { 6.0 };
    (h * fac.clamp(0.2, hi)).min(H_CAP)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates a scalar problem (embedded in 8 states, the others at rest) with fixed steps.
    fn run(f: impl Fn(f64) -> f64, df: impl Fn(f64) -> f64, w_scale: f64, y0: f64, t1: f64, n: usize) -> f64 {
        let mut g = |v: &Vec8| {
            let mut r = Vec8::zeros();
            r[0] = f(v[0]);
            r
        };
        let mut ws = WState::default();
        let mut y = Vec8::zeros();
        y[0] = y0;
        let h = t1 / n as f64;
        for _ in 0..n {
            let mut w = Mat8::zeros();
            w[(0, 0)] = w_scale * df(y[0]);
            ws.set_jacobian(&w);
            let fy = g(&y);
            y = ws.step(&mut g, &y, &fy, h).unwrap().0;
        }
        y[0]
    }

    /// Order 3 on the logistic equation, with the exact Jacobian and, as a W-method, with a
    /// wrong one (half of it, and none at all): the error falls by ~2³ when h is halved.
    #[test]
    fn third_order_with_exact_and_inexact_jacobians() {
        let exact = 1.0 / (1.0 + 9.0 * (-2.0f64).exp());
        for w_scale in [1.0, 0.5, 0.0] {
            let e = |n| (run(|y| y * (1.0 - y), |y| 1.0 - 2.0 * y, w_scale, 0.1, 2.0, n) - exact).abs();
            let (e1, e2, e3) = (e(10), e(20), e(40));
            let (r1, r2) = (e1 / e2, e2 / e3);
            assert!((6.5..10.0).contains(&r1) && (7.0..9.0).contains(&r2), "W = {w_scale} J: ratios {r1} {r2}");
        }
    }

    /// The embedded estimate is of order 2: its size falls by ~2³ per halving of h (local
    /// error O(h³)), and it is not zero.
    #[test]
    fn error_estimate_is_second_order() {
        let mut g = |v: &Vec8| {
            let mut r = Vec8::zeros();
            r[0] = -v[0] * v[0];
            r[1] = v[0] - v[1];
            r
        };
        let mut y = Vec8::zeros();
        y[0] = 1.0;
        let fy = g(&y);
        let mut w = Mat8::zeros();
        w[(0, 0)] = -2.0;
        w[(1, 0)] = 1.0;
        w[(1, 1)] = -1.0;
        let mut est = |h: f64| {
            let mut ws = WState::default();
            ws.set_jacobian(&w);
            ws.step(&mut g, &y, &fy, h).unwrap().1.norm()
        };
        let (a, b) = (est(0.02), est(0.01));
        assert!(a > 0.0 && (6.0..10.0).contains(&(a / b)), "{a} {b}");
    }

    /// L-stability: one huge step on a very stiff linear mode lands on its equilibrium.
    #[test]
    fn stiff_mode_is_damped() {
        let lam = -1e6;
        let mut g = |v: &Vec8| *v * lam;
        let mut ws = WState::default();
        ws.set_jacobian(&(Mat8::identity() * lam));
        let y = Vec8::repeat(1.0);
        let gy = g(&y);
        let (yn, _) = ws.step(&mut g, &y, &gy, 1.0).unwrap();
        assert!(yn.amax() < 1e-5, "{yn}");
    }

    /// A step within [`LU_REUSE`] of the factorized size reuses the factors and is the
    /// W-method step with the matrix (h₀/h)·W; a step further away factorizes anew. A
    /// restored state (factors not serialized) rebuilds the same factors: the same bits.
    #[test]
    fn lu_reuse_is_the_w_method_with_a_scaled_matrix() {
        let a = Mat8::from_fn(|i, j| if i == j { -50.0 * (i as f64 + 1.0) } else { 0.3 * (i as f64 - j as f64) });
        let mut g = |v: &Vec8| a * *v + Vec8::from_fn(|i, _| (v[i] * 0.1).sin());
        let x = Vec8::from_fn(|i, _| 1.0 + 0.1 * i as f64);
        let gx = g(&x);
        let (h0, h) = (1e-2, 1.03e-2);
        let mut ws = WState::default();
        ws.set_jacobian(&a);
        ws.step(&mut g, &x, &gx, h0).unwrap();
        assert_eq!(ws.lu_h, h0);
        let restored: WState = serde_json::from_str(&serde_json::to_string(&ws).unwrap()).unwrap();
        assert!(restored.lu.is_none() && restored.lu_h == h0);
        let (xa, ea) = ws.step(&mut g, &x, &gx, h).unwrap();
        assert_eq!(ws.lu_h, h0, "factors of h0 reused");
        let mut restored = restored;
        assert_eq!(restored.step(&mut g, &x, &gx, h).unwrap(), (xa, ea));
        let mut scaled = WState::default();
        scaled.set_jacobian(&(a * (h0 / h)));
        let (xb, eb) = scaled.step(&mut g, &x, &gx, h).unwrap();
        assert!((xa - xb).amax() < 1e-13 && (ea - eb).amax() < 1e-13, "{} {}", (xa - xb).amax(), (ea - eb).amax());
        ws.step(&mut g, &x, &gx, 1.2e-2).unwrap();
        assert_eq!(ws.lu_h, 1.2e-2, "a 20 % larger step factorizes anew");
    }

    /// The transformed stages give the step of the k-form (7.4) of Hairer & Wanner, written
    /// out here with nalgebra's LU, to rounding; Γ⁻¹ is the inverse of Γ; the own LU solves.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn transformed_stages_match_the_k_form() {
        let a = Mat8::from_fn(|i, j| if i == j { -30.0 * (i as f64 + 1.0) } else { 0.7 * (i as f64 - 2.0 * j as f64) });
        let mut g = |v: &Vec8| a * *v + Vec8::from_fn(|i, _| (v[i] * 0.3).cos());
        let x = Vec8::from_fn(|i, _| 0.5 + 0.2 * i as f64);
        let gx = g(&x);
        let w = a * 0.9;
        let h = 0.02;
        let lu = nalgebra::linalg::LU::new(Mat8::identity() - w * (GAMMA * h));
        let mut k = [Vec8::zeros(); 4];
        for i in 0..4 {
            let (mut xs, mut gs) = (x, Vec8::zeros());
            for j in 0..i {
                xs += k[j] * ALPHA[i][j];
                gs += k[j] * GAMMA_IJ[i][j];
            }
            let fi = if i == 0 { gx } else { g(&xs) };
            k[i] = lu.solve(&((fi + w * gs) * h)).unwrap();
        }
        let xr: Vec8 = x + (0..4).map(|i| k[i] * B[i]).sum::<Vec8>();
        let er: Vec8 = (0..4).map(|i| k[i] * (B[i] - B_HAT[i])).sum();
        let mut ws = WState::default();
        ws.set_jacobian(&w);
        let (xn, en) = ws.step(&mut g, &x, &gx, h).unwrap();
        assert!(
            (xn - xr).amax() < 1e-14 * x.amax() && (en - er).amax() < 1e-14 * x.amax(),
            "{} {}",
            (xn - xr).amax(),
            (en - er).amax()
        );
        let gi = gamma_inverse();
        for i in 0..4 {
            for j in 0..4 {
                let mut acc = 0.0;
                for l in 0..4 {
                    let gil = if i == l {
                        GAMMA
                    } else if l < i {
                        GAMMA_IJ[i][l]
                    } else {
                        0.0
                    };
                    acc += gil * gi[l][j];
                }
                assert!((acc - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14, "(Γ Γ⁻¹)[{i}][{j}] = {acc}");
            }
        }
        let m = Mat8::from_fn(|i, j| if i == j { 1e-3 } else { (i * 8 + j) as f64 % 5.0 - 2.0 });
        let b = Vec8::from_fn(|i, _| i as f64 - 3.0);
        let mut y = b;
        Lu8::new(std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))).unwrap().solve(&mut y);
        assert!((m * y - b).amax() < 1e-12, "{}", (m * y - b).amax());
        assert!(Lu8::new([[0.0; N_STATES]; N_STATES]).is_none());
    }

    #[test]
    fn coefficients_are_consistent() {
        // Stiffly accurate: b_j = α_4j + γ_4j, b_4 = γ; both weight sets sum to 1.
        for j in 0..3 {
            assert!((B[j] - ALPHA[3][j] - GAMMA_IJ[3][j]).abs() < 1e-15);
        }
        assert!((B.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        assert!((B_HAT.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn fd_jacobian_of_a_linear_map_and_inward_differences() {
        let a = Mat8::from_fn(|i, j| (i as f64 + 1.0) * if i == j { -3.0 } else { 0.1 * j as f64 });
        let mut f = |v: &Vec8| a * *v;
        let x = Vec8::from_fn(|i, _| 1e3 * (i as f64 + 1.0));
        let upper = [x[0], f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY, 1e9, 1e9, 1e9];
        let fx = f(&x);
        let w = fd_jacobian(&mut f, &x, &fx, &upper);
        assert!((w - a).amax() < 1e-5 * a.amax(), "{}", (w - a).amax());
    }

    #[test]
    fn controller_and_state_checks() {
        assert!((next_step(1e-3, 0.0, false) - 6e-3).abs() < 1e-15);
        assert!((next_step(1e-3, 1e9, false) - 2e-4).abs() < 1e-15);
        assert!(next_step(1e-3, 0.5, true) <= 1e-3);
        assert_eq!(next_step(9.0, 1e-9, false), H_CAP);
        let mut ws = WState { h: f64::NAN, ..WState::default() };
        assert!(ws.check().is_err());
        ws.h = 1e-3;
        ws.check().unwrap();
        ws.jac[3][4] = f64::INFINITY;
        assert!(ws.check().is_err());
        // A non-finite W is replaced by 0 (explicit RK), never kept.
        let mut ws = WState::default();
        let mut w = Mat8::identity();
        w[(2, 3)] = f64::NAN;
        ws.set_jacobian(&w);
        assert!(ws.w().iter().all(|v| *v == 0.0));
        ws.check().unwrap();
        let t = Tolerances::new(1e-6);
        assert_eq!(t.atol[0], 1e-6 * 1e5);
        assert!((initial_step(&t, &Vec8::repeat(1.0), &Vec8::zeros()) - 1e-2).abs() < 1e-15);
    }
}
