//! Reduced control-oriented model (thesis §4.5, eqs. 4.25–4.27; `docs/controller.md#reduced-model`) and
//! the static full-model maps the controller schedules on.
//!
//! The static maps (compressor flow and efficiency, turbine efficiency, valve flows) are the
//! equations K1–K7, V2–V7 and E2–E5 of the plant spec (`plant-model.md`) evaluated on measured
//! signals; they use the plant crate's [`airpath::Params`], and `tests` checks them against
//! [`airpath::evaluate`] so that they cannot drift from the plant.

use airpath::Params;
use serde::{Deserialize, Serialize};

/// Physical constants of the reduced model derived once from the plant parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelConsts {
    /// μ_a = 1 − 1/γ_a.
    pub mu_a: f64,
    /// μ_e = 1 − 1/γ_e.
    pub mu_e: f64,
    /// k1 = R_a T_im / V_im [Pa/kg] (thesis 4.25).
    pub k1: f64,
    /// V_d / (120 R_a T_im): k_e = η_vol n_e · this (thesis 4.25).
    pub ke_k: f64,
    /// n_cyl 1e-6 / 120: W_f = this · u_δ n_e (plant C3).
    pub wf_k: f64,
    /// (O/F)_s = AFs X_Oc (docs/controller.md#stoichiometric-ratio).
    pub of_s: f64,
}

impl ModelConsts {
    /// The constants of `p`.
    pub fn new(p: &Params) -> Self {
        ModelConsts {
            mu_a: 1.0 - 1.0 / p.gamma_a,
            mu_e: 1.0 - 1.0 / p.gamma_e,
            k1: p.R_a * p.T_im / p.V_im,
            ke_k: p.V_d / (120.0 * p.R_a * p.T_im),
            wf_k: p.n_cyl * 1e-6 / 120.0,
            of_s: p.AFs * p.X_Oc,
        }
    }
}

/// Volumetric efficiency η_vol(p_im, n_e) (plant C1).
#[inline]
pub fn eta_vol(p: &Params, p_im: f64, n_e: f64) -> f64 {
    p.c_volVec[0] * p_im.sqrt() + p.c_volVec[1] * n_e.sqrt() + p.c_volVec[2]
}

/// Cylinder in-flow W_ei = η_vol p_im n_e V_d / (120 R_a T_im) (plant C2, thesis 4.8) [kg/s].
#[inline]
pub fn w_ei(p: &Params, c: &ModelConsts, p_im: f64, n_e: f64) -> f64 {
    eta_vol(p, p_im, n_e) * p_im * n_e * c.ke_k
}

/// Fuel flow W_f [kg/s] (plant C3).
#[inline]
pub fn w_f(c: &ModelConsts, u_delta: f64, n_e: f64) -> f64 {
    c.wf_k * u_delta * n_e
}

/// Compressor efficiency η_c(W_c, Π_c) (plant K6–K7, thesis §4.4.6.3).
pub fn eta_c(p: &Params, w_c: f64, p_im: f64) -> f64 {
    let pi_c = (p_im / p.p_amb).max(1.0);
    let pi_tilde = (pi_c - 1.0).powf(p.c_pi);
    let (c1, c2) = (w_c - p.w_copt, pi_tilde - p.pi_copt);
    let q = &p.Q_c;
    let quad = q[0][0] * c1 * c1 + (q[0][1] + q[1][0]) * c1 * c2 + q[1][1] * c2 * c2;
    (p.eta_cmax - quad).max(0.2)
}

/// Turbine mechanical efficiency η_tm(ω_t, T_em, p_em) (plant V2–V5, thesis 4.22).
pub fn eta_tm(p: &Params, omega_t: f64, t_em: f64, p_em: f64) -> f64 {
    let mu_e = 1.0 - 1.0 / p.gamma_e;
    let pi_t = (p.p_amb / p_em).min(0.9999);
    let one_m_pt = 1.0 - (mu_e * pi_t.ln()).exp();
    let bsr_raw = p.R_t * omega_t / (2.0 * p.c_pe * t_em * one_m_pt).sqrt();
    let bsr = bsr_raw.clamp(0.0, 2.0 * p.BSR_opt);
    let c_m2 = p.c_mVec[1];
    let w_prime = omega_t.max(c_m2);
    let c_m = if w_prime >= p.w_tlin {
        p.c_mVec[0] * (w_prime - c_m2).powf(p.c_mVec[2])
    } else {
        p.c_mlin / (p.w_tlin - c_m2) * (w_prime - c_m2)
    };
    let db = bsr - p.BSR_opt;
    (p.eta_tmmax - c_m * db * db).clamp(0.2, 1.0)
}

/// Compressor mass flow W_c(ω_t, p_im) from the compressor map (plant K1–K5) [kg/s].
pub fn compressor_flow(p: &Params, omega_t: f64, p_im: f64) -> f64 {
    let mu_a = 1.0 - 1.0 / p.gamma_a;
    let pi_c = (p_im / p.p_amb).max(1.0);
    let pc_g = pi_c.powf(mu_a) - 1.0;
    let psi_c = 2.0 * p.c_pa * p.T_amb / (p.R_c * p.R_c) * pc_g / (omega_t * omega_t);
    let c_psi1 = ((p.c_wpsiVec[0] * omega_t + p.c_wpsiVec[1]) * omega_t + p.c_wpsiVec[2]).max(0.0);
    let c_phi1 = ((p.c_wphiVec[0] * omega_t + p.c_wphiVec[1]) * omega_t + p.c_wphiVec[2]).max(0.1);
    let dpsi = psi_c - p.c_psi2;
    let head = 1.0 - c_psi1 * dpsi * dpsi;
    let phi = (p.c_phi2 + (head.max(0.0) / c_phi1).sqrt()).max(0.0);
    let wc_k = p.p_amb * std::f64::consts::PI * p.R_c * p.R_c * p.R_c / (p.R_a * p.T_amb);
    (wc_k * omega_t * phi).max(1e-4)
}

/// Turbo speed ω_t at which the compressor map gives `w_c` at intake pressure `p_im`
/// (inverse of [`compressor_flow`] in ω_t), by a safeguarded secant/bisection search started
/// at `guess`. Allocation-free; at most 40 map evaluations.
pub fn compressor_speed(p: &Params, w_c: f64, p_im: f64, guess: f64) -> f64 {
    let f = |w: f64| compressor_flow(p, w, p_im) - w_c;
    // Bracket: W_c grows with ω_t on the operating branch.
    let (mut lo, mut hi) = (500.0_f64, 25000.0_f64);
    let mut x = guess.clamp(lo, hi);
    let mut fx = f(x);
    if fx.abs() <= 1e-12 {
        return x;
    }
    if fx < 0.0 {
        lo = x;
    } else {
        hi = x;
    }
    // Secant step from a small perturbation, with bisection fallback.
    let mut x_prev = x * (1.0 + 1e-3);
    let mut f_prev = f(x_prev);
    for _ in 0..40 {
        let denom = fx - f_prev;
        let mut xn = if denom.abs() > 1e-15 { x - fx * (x - x_prev) / denom } else { 0.5 * (lo + hi) };
        if xn <= lo || xn >= hi || !xn.is_finite() {
            xn = 0.5 * (lo + hi);
        }
        let fn_ = f(xn);
        if fn_ < 0.0 {
            lo = xn;
        } else {
            hi = xn;
        }
        x_prev = x;
        f_prev = fx;
        x = xn;
        fx = fn_;
        if fx.abs() <= 1e-11 * w_c.max(1e-3) || (hi - lo) < 1e-9 * x {
            break;
        }
    }
    x
}

/// EGR valve flow of the plant at position `u_egr` [%] (plant E2–E5, thesis 4.12–4.16) [kg/s],
/// no fault.
pub fn egr_flow(p: &Params, u_egr: f64, p_im: f64, p_em: f64, t_em: f64) -> f64 {
    let u_vertex = -p.c_egr[1] / (2.0 * p.c_egr[0]);
    let u = u_egr.min(u_vertex);
    let f_egr = ((p.c_egr[0] * u + p.c_egr[1]) * u + p.c_egr[2]).max(0.0);
    let pi_egr = (p_im / p_em).clamp(p.PI_egropt, 1.0);
    let s = (1.0 - pi_egr) / (1.0 - p.PI_egropt) - 1.0;
    let psi = 1.0 - s * s;
    p.A_egrmax * f_egr * p_em * psi / (t_em * p.R_e).sqrt()
}

/// Turbine flow of the plant at VGT position `u_vgt` [%] (plant V2, V6, V7, thesis 4.21–4.23)
/// [kg/s], no fault.
pub fn vgt_flow(p: &Params, u_vgt: f64, p_em: f64, t_em: f64) -> f64 {
    let e = (u_vgt - p.c_vgt2) / p.c_vgt1;
    let f_vgt = (p.c_f2 + p.c_f1 * (1.0 - e * e).max(0.0).sqrt()).max(0.0);
    let pi_t = (p.p_amb / p_em).min(0.9999);
    let f_pi_t = (1.0 - (p.K_t * pi_t.ln()).exp()).sqrt();
    p.A_vgtmax * p_em * f_vgt * f_pi_t / (t_em * p.R_e).sqrt()
}

/// The scheduled reduced model at one operating point (docs/controller.md#output-dynamics, docs/controller.md#reduced-model):
/// ṡ = N + Gn·U with U = (W_egr, W_t), in normalised units.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Reduced {
    /// a of thesis (5.11) [1/s].
    pub a: f64,
    /// b of (5.11) with the corrected bracket (docs/controller.md#output-dynamics-bracket) [1/s].
    pub b: f64,
    /// k2 = R_e T_em / V_em [Pa/kg] (thesis 4.26).
    pub k2: f64,
    /// k_e = η_vol n_e V_d/(120 R_a T_im) [kg/(s Pa)].
    pub k_e: f64,
    /// Fuel flow W_f [kg/s].
    pub w_f: f64,
    /// Scheduled η_cmt = η_c η_tm (docs/controller.md#scheduled-efficiency).
    pub eta_cmt: f64,
    /// Drift N (normalised, 1/s), including the fed-forward set-point derivatives.
    pub n: [f64; 2],
    /// Input matrix Gn (normalised; rows s1, s2; columns W_egr, W_t) [1/(s·kg/s)].
    pub g: [[f64; 2]; 2],
}

impl Reduced {
    /// Inverse of Gn; det Gn = k2 (a+b) / (ws ps) > 0 (docs/controller.md#decoupling, thesis 5.30–5.31).
    pub fn g_inv(&self) -> [[f64; 2]; 2] {
        let g = &self.g;
        let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
        [[g[1][1] / det, -g[0][1] / det], [-g[1][0] / det, g[0][0] / det]]
    }

    /// U = Gn⁻¹ (v − N): the flows that make ṡ = v on the nominal reduced model (this is
    /// thesis (5.30)–(5.31) / (6.31)–(6.32) with the set-point derivatives of docs/controller.md#set-point-derivatives).
    pub fn flows_for(&self, v: [f64; 2]) -> [f64; 2] {
        let gi = self.g_inv();
        let r = [v[0] - self.n[0], v[1] - self.n[1]];
        [gi[0][0] * r[0] + gi[0][1] * r[1], gi[1][0] * r[0] + gi[1][1] * r[1]]
    }

    /// ṡ = N + Gn U on the nominal model.
    pub fn sdot(&self, u: [f64; 2]) -> [f64; 2] {
        [self.n[0] + self.g[0][0] * u[0] + self.g[0][1] * u[1], self.n[1] + self.g[1][0] * u[0] + self.g[1][1] * u[1]]
    }
}

/// Range of the engine speed the controller's model accepts [rpm]
/// (docs/controller.md#measurement-clamps).
pub const N_E_RANGE: (f64, f64) = (500.0, 2000.0);

/// Lower clamps of the measured p_im and p_em relative to p_amb
/// (docs/controller.md#measurement-clamps).
pub const P_IM_MIN_REL: f64 = 1.005;
/// See [`P_IM_MIN_REL`].
pub const P_EM_MIN_REL: f64 = 1.001;

/// Measured signals the reduced model is scheduled on.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Operating {
    /// Engine speed [rpm].
    pub n_e: f64,
    /// Injected fuel [mg/cycle].
    pub u_delta: f64,
    /// Intake manifold pressure [Pa] (clamped ≥ 1.005 p_amb, docs/controller.md#measurement-clamps).
    pub p_im: f64,
    /// Exhaust manifold pressure [Pa] (clamped ≥ 1.001 p_amb).
    pub p_em: f64,
    /// Compressor flow [kg/s].
    pub W_c: f64,
    /// Turbo speed [rad/s].
    pub omega_t: f64,
    /// Exhaust manifold temperature [K].
    pub T_em: f64,
}

/// Builds the scheduled reduced model: a, b, k2, k_e, η_cmt from the full-model maps on the
/// measured signals (docs/controller.md#reduced-model), and N with the set-point derivatives `dwc_ref` [kg/s²] and
/// `dpem_ref` [Pa/s] (docs/controller.md#output-dynamics: ẏ1 = −W_c/τ − a(W_c − k_e p_im) − a u1 + b u2 − Ẇ_c^d,
/// ẏ2 = k2(k_e p_im + W_f) − k2 u1 − k2 u2 − ṗ_em^d; thesis 5.11–5.12 drops the derivatives).
#[allow(clippy::too_many_arguments)]
pub fn reduced(
    p: &Params,
    c: &ModelConsts,
    op: &Operating,
    tau: f64,
    ws: f64,
    ps: f64,
    dwc_ref: f64,
    dpem_ref: f64,
    p_im_floor: f64,
) -> Reduced {
    let pr = op.p_im / p.p_amb;
    let pra = pr.powf(c.mu_a);
    let pra_1 = pra - 1.0;
    // a (5.11), correct as printed.
    let a = c.k1 * c.mu_a * op.W_c * (pra / pr) / (p.p_amb * pra_1);
    let eta = eta_c(p, op.W_c, op.p_im) * eta_tm(p, op.omega_t, op.T_em, op.p_em);
    // b (5.11) with [1 − (p_amb/p_em)^μe] (docs/controller.md#output-dynamics-bracket; the OCR's (1 − p_amb/p_em)^μe is wrong).
    let x_t = 1.0 - (p.p_amb / op.p_em).powf(c.mu_e);
    let b = x_t / pra_1 * op.T_em / (tau * p.T_amb) * p.c_pe * eta / p.c_pa;
    let k2 = p.R_e * op.T_em / p.V_em;
    let k_e = eta_vol(p, op.p_im, op.n_e) * op.n_e * c.ke_k;
    let wf = w_f(c, op.u_delta, op.n_e);
    // Below the boost `p_im_floor` the W_c row is scaled by the ratio of the pressure-ratio
    // terms (docs/controller.md#boost-floor): its equilibrium flows are unchanged, its gain
    // 1/((p_im/p_amb)^μa − 1) no longer grows without bound as p_im → p_amb.
    let c_row =
        if p_im_floor > op.p_im { (pra_1 / ((p_im_floor / p.p_amb).powf(c.mu_a) - 1.0)).clamp(0.0, 1.0) } else { 1.0 };
    let n0 = (c_row * (-op.W_c / tau - a * (op.W_c - k_e * op.p_im)) - dwc_ref) / ws;
    let n1 = (k2 * (k_e * op.p_im + wf) - dpem_ref) / ps;
    Reduced {
        a,
        b,
        k2,
        k_e,
        w_f: wf,
        eta_cmt: eta,
        n: [n0, n1],
        g: [[-c_row * a / ws, c_row * b / ws], [-k2 / ps, -k2 / ps]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use airpath::{ActiveFaults, Inputs, Memory, Modes, State, evaluate};

    fn point() -> (Params, State, Inputs) {
        let p = Params::default();
        let x = State {
            p_im: 1.75e5,
            p_em: 2.1e5,
            x_oim: 0.2,
            x_oem: 0.1,
            omega_t: 8500.0,
            u_egr1: 35.0,
            u_egr2: 35.0,
            u_vgt_act: 45.0,
        };
        let u = Inputs { n_e: 1500.0, u_delta: 140.0, u_egr: 35.0, u_vgt: 45.0 };
        (p, x, u)
    }

    /// The static maps equal the plant's own evaluation (same equations, same parameters).
    #[test]
    fn maps_match_the_plant() {
        let (p, x, u) = point();
        let modes = Modes { converged_loop: true, ..Modes::default() };
        let m = Memory { x_r: 0.03, t_1: 320.0 };
        let (_, s, _) = evaluate(&p, &modes, &ActiveFaults::NONE, &x, &m, &u, 35.0, 45.0);
        let c = ModelConsts::new(&p);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(compressor_flow(&p, x.omega_t, x.p_im), s.W_c) < 1e-12);
        assert!(rel(eta_c(&p, s.W_c, x.p_im), s.eta_c) < 1e-12);
        assert!(rel(eta_tm(&p, x.omega_t, s.T_em, x.p_em), s.eta_tm) < 1e-12);
        assert!(rel(egr_flow(&p, 35.0, x.p_im, x.p_em, s.T_em), s.W_egr) < 1e-12);
        assert!(rel(vgt_flow(&p, 45.0, x.p_em, s.T_em), s.W_t) < 1e-12);
        assert!(rel(w_ei(&p, &c, x.p_im, u.n_e), s.W_ei) < 1e-12);
        assert!(rel(w_f(&c, u.u_delta, u.n_e), s.W_f) < 1e-12);
        let w = compressor_speed(&p, s.W_c, x.p_im, 6000.0);
        assert!(rel(w, x.omega_t) < 1e-8, "{w}");
    }

    /// Against the plant's own sub-models (`airpath::dynamics::submodels`) over the envelope:
    /// the compressor flow, η_tm, the turbine flow, η_vol, W_ei and W_f are the same arithmetic,
    /// bit for bit; the EGR flow divides by (1 − Π_egropt) where the plant multiplies by its
    /// precomputed reciprocal, so it agrees to rounding only (why `egr_flow` stays here:
    /// switching it would move the controller's output bits). η_c is scheduled on the measured
    /// W_c, the plant's K7 on the map's, so there is no sub-model with the same input.
    #[test]
    fn maps_are_the_plant_sub_models() {
        use airpath::dynamics::submodels;
        let p = Params::default();
        let d = airpath::Derived::new(&p);
        let c = ModelConsts::new(&p);
        let mut egr_differs = 0;
        for p_im in [1.02e5, 1.3e5, 1.9e5, 2.6e5, 3.4e5] {
            for p_em in [1.05e5, 1.6e5, 2.4e5, 3.3e5, 4.5e5] {
                for (omega_t, t_em) in [(1500.0, 500.0), (4000.0, 650.0), (9000.0, 800.0), (14000.0, 1000.0)] {
                    let comp = submodels::compressor(&d, p_im, omega_t);
                    assert_eq!(compressor_flow(&p, omega_t, p_im).to_bits(), comp.W_c.to_bits());
                    for u in [0.0f64, 15.0, 40.0, 70.0, 85.0, 100.0] {
                        let tb = submodels::turbine(&d, u.max(20.0), p_em, t_em, omega_t);
                        assert_eq!(vgt_flow(&p, u.max(20.0), p_em, t_em).to_bits(), tb.W_t.to_bits());
                        assert_eq!(eta_tm(&p, omega_t, t_em, p_em).to_bits(), tb.eta_tm.to_bits());
                        let e = submodels::egr_valve(&d, u, p_im, p_em, t_em).W_valve;
                        let w = egr_flow(&p, u, p_im, p_em, t_em);
                        assert!((w - e).abs() <= 1e-12 * e.abs(), "{w} {e}");
                        egr_differs += usize::from(w.to_bits() != e.to_bits());
                    }
                }
                for (n_e, u_delta) in [(1000.0, 50.0), (1500.0, 120.0), (2000.0, 210.0)] {
                    let f = submodels::cylinder_flows(&d, p_im, n_e, u_delta, 0.2);
                    assert_eq!(eta_vol(&p, p_im, n_e).to_bits(), f.eta_vol.to_bits());
                    assert_eq!(w_ei(&p, &c, p_im, n_e).to_bits(), f.W_ei.to_bits());
                    assert_eq!(w_f(&c, u_delta, n_e).to_bits(), f.W_f.to_bits());
                }
            }
        }
        // Pressure ratios inside (Π_egropt, 1), where the two forms of Ψ_egr differ.
        for k in 1..20_000 {
            let p_em = 2.0e5;
            let p_im = p_em * (p.PI_egropt + (1.0 - p.PI_egropt) * k as f64 / 20_000.0);
            let e = submodels::egr_valve(&d, 30.0, p_im, p_em, 700.0).W_valve;
            let w = egr_flow(&p, 30.0, p_im, p_em, 700.0);
            assert!((w - e).abs() <= 1e-12 * e.abs(), "{w} {e}");
            egr_differs += usize::from(w.to_bits() != e.to_bits());
        }
        assert!(egr_differs > 0, "the EGR flow is now bit-identical: use submodels::egr_valve");
    }

    /// Gn·Gn⁻¹ = I and flows_for inverts sdot.
    #[test]
    fn decoupling_inverts() {
        let (p, x, u) = point();
        let c = ModelConsts::new(&p);
        let op = Operating {
            n_e: u.n_e,
            u_delta: u.u_delta,
            p_im: x.p_im,
            p_em: x.p_em,
            W_c: 0.25,
            omega_t: x.omega_t,
            T_em: 750.0,
        };
        let r = reduced(&p, &c, &op, 0.08, 0.1, 1e5, 0.01, 1000.0, 0.0);
        assert!(r.a > 0.0 && r.b > 0.0 && r.k2 > 0.0);
        let v = [0.3, -0.7];
        let uu = r.flows_for(v);
        let back = r.sdot(uu);
        assert!((back[0] - v[0]).abs() < 1e-9 && (back[1] - v[1]).abs() < 1e-9);
        // Spec §1 closed form of u1, u2 (thesis 5.30–5.31) in SI units.
        let (a, b, k2, tau) = (r.a, r.b, r.k2, 0.08);
        let (v1, v2) = (v[0] * 0.1 + 0.01, v[1] * 1e5 + 1000.0);
        let u1 = (-op.W_c * (a + 1.0 / tau) + (a + b) * r.k_e * op.p_im + b * r.w_f - v1 - b / k2 * v2) / (a + b);
        let u2 = (op.W_c * (a + 1.0 / tau) + a * r.w_f + v1 - a / k2 * v2) / (a + b);
        assert!((u1 - uu[0]).abs() < 1e-9 * u1.abs().max(1.0), "{u1} {}", uu[0]);
        assert!((u2 - uu[1]).abs() < 1e-9 * u2.abs().max(1.0), "{u2} {}", uu[1]);
    }
}
