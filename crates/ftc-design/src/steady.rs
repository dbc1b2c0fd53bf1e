//! Fast full-model steady states for the set-point optimisation (docs/controller.md#set-point-map).
//!
//! The five plant states (p_im, p_em, X_Oim, X_Oem, ω_t) are solved by a damped Newton method on
//! the plant's own right-hand side ([`airpath::evaluate_with`] with the cylinder loop converged,
//! `Modes::converged_loop`, which at a steady state equals the Simulink memory semantics), with
//! the actuator states fixed at the commanded positions (u_egr1 = u_egr2 = u_egr,
//! ũ_vgt = u_vgt). If Newton fails the solver falls back to the plant's time integration
//! ([`airpath::Plant::initialize`], ≈ 20 ms).

use airpath::{ActiveFaults, Derived, Inputs, Memory, Modes, Params, Plant, Signals, State};
use nalgebra::{SMatrix, SVector};

/// Scaling of the five states (as the plant's steady-state criterion).
const SCALE: [f64; 5] = [1e5, 1e5, 0.2, 0.2, 1e4];

/// A converged steady state.
#[derive(Clone, Copy, Debug)]
pub struct Steady {
    /// The state (actuator states at the commanded positions).
    pub x: State,
    /// The converged cylinder-loop memory.
    pub m: Memory,
    /// All signals at the steady state.
    pub s: Signals,
    /// Scaled residual max_i |ẋ_i| / s_i [1/s].
    pub residual: f64,
    /// True if Newton converged (false: the time-integration fallback was used).
    pub newton: bool,
}

/// Steady-state solver with a warm start (the last solution).
#[derive(Clone, Debug)]
pub struct SteadySolver {
    d: Derived,
    modes: Modes,
    last: Option<(State, Memory)>,
    /// Number of fallbacks to time integration (diagnostics).
    pub fallbacks: u64,
}

impl Default for SteadySolver {
    fn default() -> Self {
        SteadySolver::new(&Params::default())
    }
}

impl SteadySolver {
    /// A solver for the plant parameters `p`.
    pub fn new(p: &Params) -> Self {
        SteadySolver {
            d: Derived::new(p),
            modes: Modes { converged_loop: true, ..Modes::default() },
            last: None,
            fallbacks: 0,
        }
    }

    /// Forgets the warm start.
    pub fn reset(&mut self) {
        self.last = None;
    }

    fn residual(&self, x5: &SVector<f64, 5>, u: &Inputs, m: &Memory) -> (SVector<f64, 5>, Signals, Memory) {
        let x = State {
            p_im: x5[0],
            p_em: x5[1],
            x_oim: x5[2],
            x_oem: x5[3],
            omega_t: x5[4],
            u_egr1: u.u_egr,
            u_egr2: u.u_egr,
            u_vgt_act: u.u_vgt,
        };
        let (dx, s, mn) = airpath::evaluate_with(&self.d, &self.modes, &ActiveFaults::NONE, &x, m, u, u.u_egr, u.u_vgt);
        let r = SVector::<f64, 5>::from([
            dx.p_im / SCALE[0],
            dx.p_em / SCALE[1],
            dx.x_oim / SCALE[2],
            dx.x_oem / SCALE[3],
            dx.omega_t / SCALE[4],
        ]);
        (r, s, mn)
    }

    fn newton(&self, u: &Inputs, x0: &State, m0: &Memory) -> Option<Steady> {
        let lim = &self.d.limits;
        let mut x5 = SVector::<f64, 5>::from([x0.p_im, x0.p_em, x0.x_oim, x0.x_oem, x0.omega_t]);
        let mut m = *m0;
        let (mut r, _, mn) = self.residual(&x5, u, &m);
        m = mn;
        let mut rn = r.amax();
        for _ in 0..60 {
            if rn < 1e-10 {
                break;
            }
            // Forward-difference Jacobian in scaled coordinates.
            let mut j = SMatrix::<f64, 5, 5>::zeros();
            for k in 0..5 {
                let h = 1e-7 * SCALE[k].max(x5[k].abs());
                let mut xp = x5;
                xp[k] += h;
                let (rp, _, _) = self.residual(&xp, u, &m);
                for i in 0..5 {
                    j[(i, k)] = (rp[i] - r[i]) / (h / SCALE[k]);
                }
            }
            let dz = j.lu().solve(&(-r))?;
            let mut step: SVector<f64, 5> = SVector::from_fn(|k, _| dz[k] * SCALE[k]);
            // Limit the step to 30 % of each state's scale-or-value.
            let mut shrink: f64 = 1.0;
            for k in 0..5 {
                let cap = 0.3 * SCALE[k].max(x5[k].abs());
                if step[k].abs() > cap {
                    shrink = shrink.min(cap / step[k].abs());
                }
            }
            step *= shrink;
            // Backtracking on the max-norm of the residual.
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..12 {
                let mut xn = x5 + step * alpha;
                for k in 0..5 {
                    xn[k] = xn[k].clamp(lim.lo[k] * 1.0001 + 1e-9, lim.hi[k] * 0.9999);
                }
                let (rnv, _, mnn) = self.residual(&xn, u, &m);
                let nn = rnv.amax();
                if nn.is_finite() && nn < rn * (1.0 - 1e-4 * alpha) {
                    x5 = xn;
                    r = rnv;
                    rn = nn;
                    m = mnn;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        // Final memory consistency: re-evaluate with the converged memory.
        let (r2, s, m2) = self.residual(&x5, u, &m);
        let res = r2.amax();
        if res < 1e-9 && x5.iter().all(|v| v.is_finite()) {
            let x = State {
                p_im: x5[0],
                p_em: x5[1],
                x_oim: x5[2],
                x_oem: x5[3],
                omega_t: x5[4],
                u_egr1: u.u_egr,
                u_egr2: u.u_egr,
                u_vgt_act: u.u_vgt,
            };
            Some(Steady { x, m: m2, s, residual: res, newton: true })
        } else {
            None
        }
    }

    /// The steady state at the saturated inputs `u` (Newton from the last solution, then from
    /// a generic guess, then time integration).
    pub fn solve(&mut self, u: &Inputs) -> Steady {
        let u = u.saturated();
        if let Some((x, m)) = self.last
            && let Some(st) = self.newton(&u, &x, &m)
        {
            self.last = Some((st.x, st.m));
            return st;
        }
        let st = self.integrate(&u);
        self.last = Some((st.x, st.m));
        st
    }

    /// Time integration with the plant (the reference method), then a Newton polish.
    pub fn integrate(&mut self, u: &Inputs) -> Steady {
        self.fallbacks += 1;
        let mut pl = Plant::new();
        pl.params = self.d.params.clone();
        pl.inputs = *u;
        let rep = pl.initialize(0.0);
        let x = *pl.state();
        let m = *pl.memory();
        if let Some(st) = self.newton(u, &x, &m) {
            return Steady { newton: false, ..st };
        }
        let s = pl.true_outputs();
        let residual = rep.map(|r| r.residual).unwrap_or(f64::INFINITY);
        Steady { x, m, s, residual, newton: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Newton and the plant's own time integration agree.
    #[test]
    fn newton_matches_time_integration() {
        let mut sv = SteadySolver::default();
        let u = Inputs { n_e: 1500.0, u_delta: 120.0, u_egr: 30.0, u_vgt: 40.0 };
        let a = sv.integrate(&u);
        let u2 = Inputs { u_egr: 35.0, u_vgt: 45.0, ..u };
        let _ = sv.solve(&u2);
        let b = sv.solve(&u);
        assert!(b.newton);
        for (x, y) in [
            (a.s.p_im, b.s.p_im),
            (a.s.p_em, b.s.p_em),
            (a.s.W_c, b.s.W_c),
            (a.s.lambda_O, b.s.lambda_O),
            (a.s.x_egr, b.s.x_egr),
        ] {
            assert!(((x - y) / y).abs() < 1e-6, "{x} vs {y}");
        }
    }
}
