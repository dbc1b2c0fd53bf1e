//! The set-point optimisation of docs/controller.md#set-point-map, on full-model steady states:
//! maximise x_egr over (u_egr, u_vgt) subject to λ_O ≥ λ_min, u_egr ≤ 40 % and u_vgt ≥ 25 %
//! (actuator reserve so that the −20 % EGR fault of F2 stays compensable, docs/controller.md#set-point-map).
//!
//! Method: x_egr grows with u_egr on [0, 80] % (f_egr is increasing below its vertex), so for a
//! fixed u_vgt the best u_egr is min(u_egr,max, the u_egr where λ_O = λ_min). The outer
//! problem in u_vgt is one-dimensional: a coarse scan, then golden-section refinement. Used by
//! the `gen_setpoints` tool and by the table spot test.

use airpath::{Inputs, Params};

use crate::steady::SteadySolver;
use ftc::setpoint::SetpointNode;

/// Bounds of the optimisation.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    /// Smallest allowed λ_O.
    pub lambda_min: f64,
    /// Largest EGR position [%].
    pub u_egr_max: f64,
    /// Smallest VGT position [%].
    pub u_vgt_min: f64,
    /// Largest VGT position [%].
    pub u_vgt_max: f64,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds { lambda_min: 1.5, u_egr_max: 40.0, u_vgt_min: 25.0, u_vgt_max: 100.0 }
    }
}

/// Optimiser with its steady-state solver.
pub struct Optimizer {
    /// The steady-state solver (warm-started across calls).
    pub solver: SteadySolver,
    /// Bounds.
    pub bounds: Bounds,
    /// Steady-state solves so far (diagnostics).
    pub solves: u64,
}

impl Optimizer {
    /// For plant parameters `p`.
    pub fn new(p: &Params, bounds: Bounds) -> Self {
        Optimizer { solver: SteadySolver::new(p), bounds, solves: 0 }
    }

    fn eval(&mut self, n_e: f64, u_delta: f64, u_egr: f64, u_vgt: f64) -> (f64, f64, SetpointNode) {
        self.solves += 1;
        let st = self.solver.solve(&Inputs { n_e, u_delta, u_egr, u_vgt });
        let s = st.s;
        (
            s.lambda_O,
            s.x_egr,
            SetpointNode { lambda_O: s.lambda_O, x_egr: s.x_egr, u_egr, u_vgt, W_c: s.W_c, p_im: s.p_im, p_em: s.p_em },
        )
    }

    /// Best point for a fixed u_vgt: (x_egr, node); None if λ_min is unreachable even with the
    /// EGR closed.
    fn inner(&mut self, n_e: f64, u_delta: f64, u_vgt: f64) -> Option<(f64, SetpointNode)> {
        let b = self.bounds;
        let (lam_hi, x_hi, nd_hi) = self.eval(n_e, u_delta, b.u_egr_max, u_vgt);
        if lam_hi >= b.lambda_min {
            return Some((x_hi, nd_hi));
        }
        let (lam_lo, _, _) = self.eval(n_e, u_delta, 0.0, u_vgt);
        if lam_lo < b.lambda_min {
            return None;
        }
        // λ decreases with u_egr: bracketed root of λ(u_egr) = λ_min (regula falsi, Illinois).
        let (mut a, mut fa) = (0.0, lam_lo - b.lambda_min);
        let (mut c, mut fc) = (b.u_egr_max, lam_hi - b.lambda_min);
        let mut best = None;
        let mut side = 0;
        for _ in 0..60 {
            let m = if (fa - fc).abs() > 0.0 { c - fc * (c - a) / (fc - fa) } else { 0.5 * (a + c) };
            let m = if m > a && m < c { m } else { 0.5 * (a + c) };
            let (lam, x, nd) = self.eval(n_e, u_delta, m, u_vgt);
            let f = lam - b.lambda_min;
            if f >= 0.0 {
                best = Some((x, nd));
            }
            if f.abs() < 1e-10 || (c - a) < 1e-9 {
                if f < 0.0 {
                    best = Some((x, nd));
                }
                break;
            }
            if f > 0.0 {
                a = m;
                fa = f;
                if side == 1 {
                    fc *= 0.5;
                }
                side = 1;
            } else {
                c = m;
                fc = f;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            }
        }
        best
    }

    /// The optimum at (n_e, u_δ).
    pub fn optimum(&mut self, n_e: f64, u_delta: f64) -> SetpointNode {
        let b = self.bounds;
        // Corner first (the usual solution).
        if let Some((_, nd)) = self.inner(n_e, u_delta, b.u_vgt_min)
            && nd.u_egr >= b.u_egr_max - 1e-9
        {
            return nd;
        }
        // Coarse scan in u_vgt.
        const N: usize = 16;
        let mut best: Option<(f64, f64, SetpointNode)> = None;
        let mut best_k = 0;
        for k in 0..N {
            let uv = b.u_vgt_min + (b.u_vgt_max - b.u_vgt_min) * k as f64 / (N - 1) as f64;
            if let Some((x, nd)) = self.inner(n_e, u_delta, uv)
                && best.as_ref().is_none_or(|bb| x > bb.0)
            {
                best = Some((x, uv, nd));
                best_k = k;
            }
        }
        let Some(mut bst) = best else {
            // λ_min unreachable at this operating point: largest λ (EGR closed, VGT open).
            let (_, _, nd) = self.eval(n_e, u_delta, 0.0, b.u_vgt_max);
            return nd;
        };
        // Golden section on the bracket around the best scan point.
        let step = (b.u_vgt_max - b.u_vgt_min) / (N - 1) as f64;
        let mut lo = (b.u_vgt_min + step * best_k as f64 - step).max(b.u_vgt_min);
        let mut hi = (b.u_vgt_min + step * best_k as f64 + step).min(b.u_vgt_max);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = hi - g * (hi - lo);
        let mut x2 = lo + g * (hi - lo);
        let f = |s: &mut Self, uv: f64| {
            s.inner(n_e, u_delta, uv).map_or((f64::NEG_INFINITY, None), |(x, nd)| (x, Some(nd)))
        };
        let (mut f1, mut n1) = f(self, x1);
        let (mut f2, mut n2) = f(self, x2);
        for _ in 0..40 {
            if hi - lo < 1e-6 {
                break;
            }
            if f1 > f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                n2 = n1;
                x1 = hi - g * (hi - lo);
                (f1, n1) = f(self, x1);
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                n1 = n2;
                x2 = lo + g * (hi - lo);
                (f2, n2) = f(self, x2);
            }
        }
        for (fx, nd) in [(f1, n1), (f2, n2)] {
            if let Some(nd) = nd
                && fx > bst.0
            {
                bst = (fx, nd.u_vgt, nd);
            }
        }
        bst.2
    }
}
