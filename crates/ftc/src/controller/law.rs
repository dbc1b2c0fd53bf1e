//! Stage 3, transform and law: the reduced model scheduled on the measured signals with the
//! set-point derivatives fed forward (thesis 4.25–4.27, docs/controller.md#reduced-model), the
//! normalised sliding variables, the VGSTA gains (docs/controller.md#vgsta-gain-bound), the
//! bumpless integrator start and the sliding-mode or PI law of the algorithm (`crate::sta`).

use super::Controller;
use crate::model::{Operating, Reduced, reduced};
use crate::params::{Algorithm, Params};
use crate::setpoint::{Prefilter, Targets};
use crate::sta::{LawOut, ism, ism_bumpless_z, pi, sta, sta_bumpless_z, vgsta, vgsta_bumpless_z, vgsta_gains};

/// The reduced model and the law's inputs of one sample.
pub(super) struct Linearised {
    /// The scheduled reduced model.
    pub red: Reduced,
    /// Normalised sliding variables (ΔW_c / w_scale, Δp_em / p_scale).
    pub s: [f64; 2],
    /// Gains k1 per row (STA/CESTA constants, VGSTA scheduled).
    pub k1: [f64; 2],
    /// Gains k2 per row.
    pub k2: [f64; 2],
    /// M of the ISM law of the algorithm.
    pub ism_m: f64,
    /// Turbo-speed correction of the p_em reference, relative to p_em^d [-].
    pub turbo: f64,
}

/// The gains (k1, k2) per row and the ISM M of the algorithm. VGSTA: ρ1 = 0,
/// ρ2 = 2 Σ_k |Gn_ik| Δ̄_k |Ẇ_k^d| on the prefiltered set-point flows `dw_ref` (EGR, turbine)
/// (docs/controller.md#vgsta-gain-bound; the measured Ẇ of the thesis feeds chattering back
/// into the gains).
pub(super) fn gains(p: &Params, g: &[[f64; 2]; 2], dw_ref: [f64; 2]) -> ([f64; 2], [f64; 2], f64) {
    let (mut k1v, mut k2v) = match p.algorithm {
        Algorithm::CESTA | Algorithm::CESTA_L2 => (p.cesta_k1, p.cesta_k2),
        _ => (p.sta_k1, p.sta_k2),
    };
    let ism_m = if p.algorithm == Algorithm::ISM_ADAPTIVE { p.isma_m } else { p.ism_m };
    if p.algorithm == Algorithm::VGSTA {
        for i in 0..2 {
            let rho2 = 2.0
                * (g[i][0].abs() * p.vg_delta_bar[0] * dw_ref[0].abs()
                    + g[i][1].abs() * p.vg_delta_bar[1] * dw_ref[1].abs());
            let (a, b) = vgsta_gains(p.vg_eps, p.vg_beta, p.vg_delta, 0.0, rho2, p.vg_k1_max);
            k1v[i] = a;
            k2v[i] = b;
        }
    }
    (k1v, k2v, ism_m)
}

/// Bumpless integrator initialisation: the integrator states z for which the law gives
/// v = `v0` at the sliding variables `lin.s`.
pub(super) fn bumpless_z(p: &Params, lin: &Linearised, v0: [f64; 2]) -> [f64; 2] {
    let (s, h) = (lin.s, p.sample_period);
    let mut z = [0.0; 2];
    for i in 0..2 {
        z[i] = match p.algorithm {
            Algorithm::STA | Algorithm::CESTA | Algorithm::CESTA_L2 => {
                sta_bumpless_z(s[i], v0[i], lin.k1[i], lin.k2[i], h, p.discretisation, p.eps_bl)
            }
            Algorithm::VGSTA => vgsta_bumpless_z(s[i], v0[i], lin.k1[i], p.vg_k3, p.discretisation, p.eps_bl),
            Algorithm::ISM | Algorithm::ISM_ADAPTIVE => {
                ism_bumpless_z(s[i], v0[i], p.ism_lambda, lin.ism_m, p.discretisation, p.eps_bl)
            }
            Algorithm::PI => v0[i] + p.pi_kp[i] * s[i],
        };
    }
    z
}

/// The law of the algorithm per row at the integrator states `z`.
pub(super) fn evaluate(p: &Params, lin: &Linearised, z: [f64; 2]) -> [LawOut; 2] {
    let (s, h) = (lin.s, p.sample_period);
    let mut law = [LawOut::default(); 2];
    for i in 0..2 {
        law[i] = match p.algorithm {
            Algorithm::STA | Algorithm::CESTA | Algorithm::CESTA_L2 => {
                sta(s[i], z[i], lin.k1[i], lin.k2[i], h, p.discretisation, p.eps_bl)
            }
            Algorithm::VGSTA => vgsta(s[i], z[i], lin.k1[i], lin.k2[i], p.vg_k3, h, p.discretisation, p.eps_bl),
            Algorithm::ISM | Algorithm::ISM_ADAPTIVE => {
                ism(s[i], z[i], p.ism_lambda, lin.ism_m, p.ism_sigma, h, p.discretisation, p.eps_bl)
            }
            Algorithm::PI => pi(s[i], z[i], p.pi_kp[i], p.pi_ki[i]),
        };
    }
    law
}

impl Controller {
    /// The reduced model with the set-point derivatives fed forward (n_e, u_δ of the drift
    /// optionally filtered, `tau_op`), the sliding variables and the gains.
    pub(super) fn linearise(&mut self, op: &Operating, f: &Prefilter, raw: &Targets) -> Linearised {
        let p = &self.p;
        let h = p.sample_period;
        if !self.started || p.tau_op <= 0.0 {
            self.op_f = [op.n_e, op.u_delta];
        } else {
            let al = 1.0 - (-h / p.tau_op).exp();
            self.op_f[0] += al * (op.n_e - self.op_f[0]);
            self.op_f[1] += al * (op.u_delta - self.op_f[1]);
        }
        let op_m = Operating { n_e: self.op_f[0], u_delta: self.op_f[1], ..*op };
        let p_im_floor = p.boost_floor * raw.p_im;
        let red = reduced(&self.plant, &self.consts, &op_m, p.tau, p.w_scale, p.p_scale, f.dy[0], f.dy[1], p_im_floor);
        // Turbo-speed correction of the exhaust-pressure reference
        // (docs/controller.md#turbo-speed-correction): while the turbocharger is slower than the
        // prefiltered set-point speed ω_t^d, p_em^d is raised, so that the turbine delivers the
        // surplus power that accelerates it; zero at every steady state (ω_t = ω_t^d).
        if !self.started {
            self.omega_f = op.omega_t;
        }
        self.omega_f += (1.0 - (-h / p.tau_f).exp()) * (raw.omega_t - self.omega_f);
        let turbo = (p.turbo_k * (self.omega_f - op.omega_t) / self.omega_f).clamp(-p.turbo_max, p.turbo_max);
        let s = [(op.W_c - f.y[0]) / p.w_scale, (op.p_em - f.y[1] * (1.0 + turbo)) / p.p_scale];
        let (k1, k2, ism_m) = gains(p, &red.g, [f.dy[3], f.dy[4]]);
        Linearised { red, s, k1, k2, ism_m, turbo }
    }

    /// The law's output per row; at the first sample the integrators start bumpless at the ṡ of
    /// the start command `w0` on the model (Δ̂ = 0).
    pub(super) fn sliding_law(&mut self, lin: &Linearised, w0: [f64; 2]) -> [LawOut; 2] {
        let p = &self.p;
        if !self.started {
            // ṡ of the start command on the model; beyond the model error a plant at rest can
            // show (bumpless_v_max), the start positions are not the plant's, and a larger v0
            // would be a fictitious disturbance the integrators need seconds to unwind.
            let v = lin.red.sdot(w0);
            let vm = p.bumpless_v_max;
            let v0 = [v[0].clamp(-vm, vm), v[1].clamp(-vm, vm)];
            self.z = bumpless_z(p, lin, v0);
        }
        evaluate(p, lin, self.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lin(s: [f64; 2], p: &Params) -> Linearised {
        let red = Reduced { g: [[1.0, 0.5], [-2.0, -3.0]], ..Reduced::default() };
        let (k1, k2, ism_m) = gains(p, &red.g, [0.01, -0.02]);
        Linearised { red, s, k1, k2, ism_m, turbo: 0.0 }
    }

    /// For every algorithm the bumpless integrator start makes the law give the requested v0.
    #[test]
    fn bumpless_start_gives_the_requested_v0() {
        for alg in Algorithm::ALL {
            let p = Params { algorithm: alg, ..Params::default() };
            for s in [[0.0, 0.0], [0.3, -0.2], [-2.0, 1.5]] {
                let l = lin(s, &p);
                let v0 = [0.7, -0.4];
                let law = evaluate(&p, &l, bumpless_z(&p, &l, v0));
                for i in 0..2 {
                    assert!((law[i].v - v0[i]).abs() < 1e-9 * (1.0 + v0[i].abs()), "{alg:?} s = {s:?}: {:?}", law[i]);
                }
            }
        }
    }

    /// The VGSTA gains grow with the set-point flow derivatives and stay at their floor without;
    /// the other algorithms keep their constant gains.
    #[test]
    fn vgsta_gains_follow_the_set_point_rate() {
        let p = Params { algorithm: Algorithm::VGSTA, ..Params::default() };
        let g = [[1.0, 0.5], [-2.0, -3.0]];
        let (k1_0, k2_0, _) = gains(&p, &g, [0.0, 0.0]);
        let (k1_1, k2_1, _) = gains(&p, &g, [0.05, 0.05]);
        assert!(k1_1[1] > k1_0[1] && k2_1[1] > k2_0[1], "{k1_0:?} {k1_1:?}");
        let p = Params { algorithm: Algorithm::CESTA_L2, ..Params::default() };
        assert_eq!(gains(&p, &g, [0.05, 0.05]), (p.cesta_k1, p.cesta_k2, p.ism_m));
        let p = Params { algorithm: Algorithm::ISM_ADAPTIVE, ..Params::default() };
        assert_eq!(gains(&p, &g, [0.05, 0.05]).2, p.isma_m);
    }
}
