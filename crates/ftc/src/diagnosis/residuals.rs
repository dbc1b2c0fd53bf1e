//! Residual generator: the analytical redundancy of the plant model (`docs/plant-model.md`
//! K1–K9, V2–V8, E2–E5, C1–C3, D1, D2, D5) evaluated on the measured signals, as documented
//! in `docs/diagnosis.md#residuals`.
//!
//! Every balance is used in integral form over one sample interval [t_{k−1}, t_k]: the
//! pressure or kinetic-energy difference over the interval against the trapezoidal mean of the
//! flows (powers), so that no measured signal is differentiated; the per-interval equation
//! errors then pass a first-order filter (time constant `tau`).

use airpath::Params;
use serde::{Deserialize, Serialize};

use crate::model::{
    ModelConsts, N_E_RANGE, Operating, P_EM_MIN_REL, P_IM_MIN_REL, compressor_flow, eta_c, eta_tm, w_ei, w_f,
};

/// Number of residuals.
pub const N_RES: usize = 5;

/// Residual names, in the order of [`Residuals::r`].
pub const NAMES: [&str; N_RES] = ["r_comp", "r_turbo", "r_turbo_map", "r_egr", "r_vgt"];

/// Quantities of one sample that enter the interval equations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Measured p_im, p_em [Pa], ω_t² [rad²/s²].
    pub p_im: f64,
    /// Measured p_em [Pa].
    pub p_em: f64,
    /// ω_t² [rad²/s²].
    pub w2: f64,
    /// Measured W_c [kg/s].
    pub w_c: f64,
    /// Compressor map flow f_c(ω_t, p_im) (K1–K5) [kg/s].
    pub w_c_map: f64,
    /// W_ei(p_im, n_e) (C1–C2) [kg/s].
    pub w_ei: f64,
    /// W_f (C3) [kg/s].
    pub w_f: f64,
    /// k2 = R_e T_em / V_em [Pa/kg].
    pub k2: f64,
    /// Compressor power P_c(W_c, p_im) (K6–K9) [W].
    pub p_c: f64,
    /// P_c with the map flow instead of the measured one [W].
    pub p_c_map: f64,
    /// Specific turbine work ψ_t = c_pe η_tm T_em (1 − Π_t^(1−1/γ_e)) (V2–V5, V8) [J/kg].
    pub psi_t: f64,
    /// Nominal EGR valve flow at the acting position (E2–E5) [kg/s].
    pub w_egr_nom: f64,
    /// EGR flow per unit area function: W_egr / f_egr (E3–E5) [kg/s].
    pub g_egr: f64,
    /// Nominal turbine flow at the acting VGT position (V2, V6, V7) [kg/s].
    pub w_t_nom: f64,
    /// Turbine flow per unit f_vgt (V2, V7) [kg/s].
    pub g_vgt: f64,
    /// ∂f_c/∂p_im [kg/(s Pa)] (bias sensitivity).
    pub dwc_dpim: f64,
    /// ∂W_t,nom/∂p_em [kg/(s Pa)] (bias sensitivity).
    pub dwt_dpem: f64,
    /// ∂(W_ei − W_egr,nom)/∂p_im [kg/(s Pa)] (bias sensitivity of r_egr).
    pub degr_dpim: f64,
    /// Engine speed n_e [rpm] of the sample: the plant holds it over the following interval
    /// (see [`Residuals::update`]).
    #[serde(default)]
    pub n_e: f64,
    /// A pressure was at its measurement clamp (`controller/measure.rs`): the sample lies
    /// outside the domain of the model's maps (see [`Residuals::update`]).
    #[serde(default)]
    pub clamped: bool,
}

/// Compressor power P_c = W_c c_pa T_amb (Π_c^(1−1/γ_a) − 1)/η_c(W_c, Π_c) (K1, K6–K9).
pub fn compressor_power(p: &Params, c: &ModelConsts, w_c: f64, p_im: f64) -> f64 {
    let pi_c = (p_im / p.p_amb).max(1.0);
    w_c * p.c_pa * p.T_amb * (pi_c.powf(c.mu_a) - 1.0) / eta_c(p, w_c, p_im)
}

/// Specific turbine work ψ_t = P_tm / W_t = c_pe η_tm T_em (1 − Π_t^(1−1/γ_e)) (V2–V5, V8).
pub fn turbine_work(p: &Params, c: &ModelConsts, omega_t: f64, t_em: f64, p_em: f64) -> f64 {
    let pi_t = (p.p_amb / p_em).min(0.9999);
    p.c_pe * eta_tm(p, omega_t, t_em, p_em) * t_em * (1.0 - pi_t.powf(c.mu_e))
}

/// EGR flow per unit area function, A_egrmax p_em Ψ_egr / √(T_em R_e) (E3–E5).
pub fn egr_flow_per_area(p: &Params, p_im: f64, p_em: f64, t_em: f64) -> f64 {
    let pi_egr = (p_im / p_em).clamp(p.PI_egropt, 1.0);
    let s = (1.0 - pi_egr) / (1.0 - p.PI_egropt) - 1.0;
    p.A_egrmax * p_em * (1.0 - s * s) / (t_em * p.R_e).sqrt()
}

/// EGR area function f_egr(ũ) (E2).
pub fn f_egr(p: &Params, u: f64) -> f64 {
    let u_vertex = -p.c_egr[1] / (2.0 * p.c_egr[0]);
    let u = u.min(u_vertex);
    ((p.c_egr[0] * u + p.c_egr[1]) * u + p.c_egr[2]).max(0.0)
}

/// Turbine flow per unit f_vgt, A_vgtmax p_em √(1 − Π_t^K_t) / √(T_em R_e) (V2, V7).
pub fn vgt_flow_per_area(p: &Params, p_em: f64, t_em: f64) -> f64 {
    let pi_t = (p.p_amb / p_em).min(0.9999);
    p.A_vgtmax * p_em * (1.0 - (p.K_t * pi_t.ln()).exp()).sqrt() / (t_em * p.R_e).sqrt()
}

/// VGT area function f_vgt(ũ) (V6).
pub fn f_vgt(p: &Params, u: f64) -> f64 {
    let e = (u - p.c_vgt2) / p.c_vgt1;
    (p.c_f2 + p.c_f1 * (1.0 - e * e).max(0.0).sqrt()).max(0.0)
}

impl Point {
    /// The quantities at measurements `op` with the acting positions `pos_egr`, `pos_vgt`.
    /// `bias` = the current (p_im, p_em) bias estimates: the sensitivities are the secants
    /// between the measured value m and the true value m − b, (f(m) − f(m − b))/b, so that
    /// b·sensitivity is the exact residual a bias b gives. The maps are not quadratic in the
    /// pressures (the square root of the compressor head, K2–K5; the clamps of Π_c at 1 and of
    /// Π_egr at 1, E3–E5), so a derivative at m − b/2 is not that difference. Below 100 Pa
    /// (or at b = 0) the slope over 100 Pa below m is used.
    ///
    /// The bias sensitivities are evaluated only with `with_sens` (during a diagnosis episode:
    /// they serve the bias estimates only), else 0.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        p: &Params,
        c: &ModelConsts,
        op: &Operating,
        pos_egr: f64,
        pos_vgt: f64,
        bias: [f64; 2],
        with_sens: bool,
    ) -> Self {
        let w_c_map = compressor_flow(p, op.omega_t, op.p_im);
        let psi_t = turbine_work(p, c, op.omega_t, op.T_em, op.p_em);
        let g_egr = egr_flow_per_area(p, op.p_im, op.p_em, op.T_em);
        let g_vgt = vgt_flow_per_area(p, op.p_em, op.T_em);
        let fv = f_vgt(p, pos_vgt);
        let fe = f_egr(p, pos_egr);
        let w_ei0 = w_ei(p, c, op.p_im, op.n_e);
        let (mut dwc_dpim, mut dwt_dpem, mut degr_dpim) = (0.0, 0.0, 0.0);
        if with_sens {
            // The true values m − b (a step of at least 100 Pa, kept above ambient where the
            // maps are defined); dm, de = m − (m − b) are the secants' widths.
            let step = |b: f64| if b.abs() < 100.0 { 100.0 } else { b };
            let pm = (op.p_im - step(bias[0])).max(p.p_amb);
            let pe = (op.p_em - step(bias[1])).max(1.001 * p.p_amb);
            let (dm, de) = (op.p_im - pm, op.p_em - pe);
            if dm.abs() > 1e-6 {
                dwc_dpim = (w_c_map - compressor_flow(p, op.omega_t, pm)) / dm;
                // (W_ei − W_egr,nom)(m) − (…)(m − b): the p_im-bias sensitivity of r_egr (C1–C2, E3–E5).
                let q_t = w_ei(p, c, pm, op.n_e) - fe * egr_flow_per_area(p, pm, op.p_em, op.T_em);
                degr_dpim = (w_ei0 - fe * g_egr - q_t) / dm;
            }
            if de.abs() > 1e-6 {
                dwt_dpem = fv * (g_vgt - vgt_flow_per_area(p, pe, op.T_em)) / de;
            }
        }
        Point {
            p_im: op.p_im,
            p_em: op.p_em,
            w2: op.omega_t * op.omega_t,
            w_c: op.W_c,
            w_c_map,
            w_ei: w_ei0,
            w_f: w_f(c, op.u_delta, op.n_e),
            k2: p.R_e * op.T_em / p.V_em,
            p_c: compressor_power(p, c, op.W_c, op.p_im),
            p_c_map: compressor_power(p, c, w_c_map, op.p_im),
            psi_t,
            w_egr_nom: fe * g_egr,
            g_egr,
            w_t_nom: fv * g_vgt,
            g_vgt,
            dwc_dpim,
            dwt_dpem,
            degr_dpim,
            n_e: op.n_e,
            clamped: op.p_im <= P_IM_MIN_REL * p.p_amb || op.p_em <= P_EM_MIN_REL * p.p_amb,
        }
    }

    /// This sample as the end of an interval over which the plant held the engine speed of
    /// `start`: W_ei (C1–C2, a function of p_im and n_e only) re-evaluated at the start's n_e.
    fn held_from(mut self, p: &Params, c: &ModelConsts, start: &Point) -> Self {
        if self.n_e != start.n_e {
            self.w_ei = w_ei(p, c, self.p_im, start.n_e);
        }
        self
    }
}

/// Equation errors of one interval and the flows they are built from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Equation errors, see [`NAMES`] and `docs/diagnosis.md#residuals`.
    pub e: [f64; N_RES],
    /// EGR flow from the intake balance D1 [kg/s].
    pub w_egr: f64,
    /// Turbine flow from the two manifold balances D1 + D2 [kg/s].
    pub w_t: f64,
    /// Mean nominal EGR flow, per-area function, nominal turbine flow, per-area function.
    pub nom: [f64; 4],
    /// Mean bias sensitivities ∂f_c/∂p_im, ∂W_t,nom/∂p_em, ∂(W_ei − W_egr,nom)/∂p_im.
    pub sens: [f64; 3],
}

/// The interval equations between samples `a` (t_{k−1}) and `b` (t_k), `h` = t_k − t_{k−1}.
pub fn interval(p: &Params, c: &ModelConsts, a: &Point, b: &Point, h: f64) -> Interval {
    let m = |f: fn(&Point) -> f64| 0.5 * (f(a) + f(b));
    let dpim = (b.p_im - a.p_im) / (h * c.k1);
    let dpem = (b.p_em - a.p_em) / (h * m(|q| q.k2));
    // D1: W_egr = Δp_im/(h k1) − W_c + W_ei.
    let w_egr = dpim - m(|q| q.w_c) + m(|q| q.w_ei);
    // D1 + D2 (W_egr and W_ei eliminated; C4 W_eo = W_ei + W_f): W_t = W_c + W_f − ṗ_im/k1 − ṗ_em/k2.
    let w_t = m(|q| q.w_c + q.w_f) - dpim - dpem;
    let w_t_map = m(|q| q.w_c_map + q.w_f) - dpim - dpem;
    // D5: J ω ω̇ = P_tm − P_c with P_tm = W_t ψ_t (V8): W_t = (J Δ(ω²)/(2h) + P_c)/ψ_t.
    let jw = p.J_t * (b.w2 - a.w2) / (2.0 * h);
    let psi = m(|q| q.psi_t);
    let w_t_pow = (jw + m(|q| q.p_c)) / psi;
    let w_t_pow_map = (jw + m(|q| q.p_c_map)) / psi;
    let w_egr_nom = m(|q| q.w_egr_nom);
    let w_t_nom = m(|q| q.w_t_nom);
    Interval {
        e: [m(|q| q.w_c - q.w_c_map), w_t - w_t_pow, w_t_map - w_t_pow_map, w_egr - w_egr_nom, w_t - w_t_nom],
        w_egr,
        w_t,
        nom: [w_egr_nom, m(|q| q.g_egr), w_t_nom, m(|q| q.g_vgt)],
        sens: [m(|q| q.dwc_dpim), m(|q| q.dwt_dpem), m(|q| q.degr_dpim)],
    }
}

/// First-order filter state of the residuals and of the regression signals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Residuals {
    /// Filtered residuals.
    pub r: [f64; N_RES],
    /// Sensitivities of the last interval (∂f_c/∂p_im, ∂W_t,nom/∂p_em, ∂(W_ei − W_egr,nom)/∂p_im).
    pub sens: [f64; 3],
    /// Previous sample.
    pub prev: Point,
    /// Whether `prev` holds a sample.
    pub primed: bool,
}

impl Residuals {
    /// One sample: the interval from the previous sample to `pt`, filtered with time constant
    /// `tau`. The first sample only primes the state (the filters start at the first interval).
    ///
    /// W_ei uses the engine speed of the interval's start at both ends: a co-simulation master
    /// sets the plant's inputs at a communication point and the plant holds them over the step
    /// (FMI 2.0 co-simulation: inputs constant over a step without input derivatives), so over
    /// [t_{k−1}, t_k] the cylinders ran at n_e(t_{k−1}). Evaluated at each sample's own n_e, a
    /// 1000 rpm speed step at full load put half the jump of W_ei, about 0.2 kg/s, into one
    /// interval of r_egr and a false alarm 0.2 s later (`docs/diagnosis.md#thresholds`). W_f
    /// keeps the trapezoidal mean: it enters W_t together with the terms of the measured T_em,
    /// which is one input behind at the interval's start as well (holding it too raised the
    /// fault-free maximum of r_turbo, measured by the `diag_thresholds` example).
    ///
    /// An interval with a pressure at its measurement clamp at either end carries no
    /// information: the true pressure is below the clamp (p_im under ambient while the turbo
    /// lags a speed step up at low load), Δp and the maps at the clamped value are wrong by an
    /// unknown amount (measured: r_egr +0.015 kg/s, r_turbo −0.015 kg/s after a 1000 → 2000
    /// rpm step at 50 mg). The filters hold their values over it.
    ///
    /// Returns the interval's equations (None where the filters held: the first sample or a
    /// clamped interval), for the parametric tests' own filters (`fit::PathTest::filter`).
    pub fn update(&mut self, p: &Params, c: &ModelConsts, pt: Point, h: f64, tau: f64) -> Option<Interval> {
        if !self.primed || pt.clamped || self.prev.clamped {
            self.prev = pt;
            self.primed = true;
            return None;
        }
        let iv = interval(p, c, &self.prev, &pt.held_from(p, c, &self.prev), h);
        self.prev = pt;
        // The residual filters start at 0 (a single interval's equation error is dominated by
        // the differenced noise).
        let al = 1.0 - (-h / tau).exp();
        for i in 0..N_RES {
            self.r[i] += al * (iv.e[i] - self.r[i]);
        }
        // The sensitivities vary slowly and only scale the bias estimates (averaged there).
        self.sens = iv.sens;
        Some(iv)
    }

    /// All values finite.
    pub fn check(&self) -> Result<(), String> {
        let p = &self.prev;
        let pv = [
            p.p_im,
            p.p_em,
            p.w2,
            p.w_c,
            p.w_c_map,
            p.w_ei,
            p.w_f,
            p.k2,
            p.p_c,
            p.p_c_map,
            p.psi_t,
            p.w_egr_nom,
            p.g_egr,
            p.w_t_nom,
            p.g_vgt,
            p.dwc_dpim,
            p.dwt_dpem,
            p.degr_dpim,
            p.n_e,
        ];
        if !self.r.iter().chain(&self.sens).chain(&pv).all(|v| v.is_finite()) {
            return Err("a diagnosis residual is not finite".to_string());
        }
        // n_e as the operating point clamps it (controller/measure.rs).
        if self.primed && !(p.k2 > 0.0 && p.psi_t > 0.0 && (N_E_RANGE.0..=N_E_RANGE.1).contains(&p.n_e)) {
            return Err("the diagnosis residual generator holds a non-physical sample".to_string());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step of n_e between two samples of the same measured state: the plant ran the whole
    /// interval at the old speed, so the interval's equations equal those of a sample held
    /// (the W_ei of the new speed at the interval's end gave r_egr a kick of half its jump).
    #[test]
    fn a_speed_step_is_held_over_its_interval() {
        let p = Params::default();
        let c = ModelConsts::new(&p);
        let op = Operating {
            n_e: 2000.0,
            u_delta: 210.0,
            p_im: 2.6e5,
            p_em: 3.0e5,
            W_c: 0.25,
            omega_t: 8000.0,
            T_em: 900.0,
        };
        let at = |n_e: f64| Point::new(&p, &c, &Operating { n_e, ..op }, 60.0, 40.0, [0.0; 2], false);
        let run = |second: Point| {
            let mut r = Residuals::default();
            r.update(&p, &c, at(2000.0), 0.01, 0.2);
            r.update(&p, &c, second, 0.01, 0.2);
            r
        };
        let (held, step) = (run(at(2000.0)), run(at(1000.0)));
        assert!((at(2000.0).w_ei - at(1000.0).w_ei).abs() > 0.1, "the step changes W_ei");
        assert_eq!(held.r[3].to_bits(), step.r[3].to_bits(), "{} vs {}", held.r[3], step.r[3]);
        assert_eq!(step.prev.n_e, 1000.0);
        assert!(step.check().is_ok());
        let bad = Residuals { prev: Point { n_e: 0.0, ..step.prev }, ..step };
        assert!(bad.check().is_err(), "a restored sample outside the n_e clamp");
    }

    /// An interval with p_im at its clamp holds the filters (and the one after it, which starts
    /// at the clamped sample); the next one updates them again.
    #[test]
    fn an_interval_at_the_pressure_clamp_holds_the_filters() {
        let p = Params::default();
        let c = ModelConsts::new(&p);
        let op =
            Operating { n_e: 2000.0, u_delta: 50.0, p_im: 1.2e5, p_em: 1.4e5, W_c: 0.15, omega_t: 5000.0, T_em: 700.0 };
        let at = |p_im: f64| Point::new(&p, &c, &Operating { p_im, ..op }, 10.0, 60.0, [0.0; 2], false);
        let mut r = Residuals::default();
        r.update(&p, &c, at(1.2e5), 0.01, 0.2);
        r.update(&p, &c, at(1.19e5), 0.01, 0.2);
        let before = r.r;
        let clamp = P_IM_MIN_REL * p.p_amb;
        assert!(at(clamp).clamped && !at(1.19e5).clamped);
        r.update(&p, &c, at(clamp), 0.01, 0.2);
        r.update(&p, &c, at(1.18e5), 0.01, 0.2);
        assert_eq!(r.r, before, "held over both intervals touching the clamped sample");
        r.update(&p, &c, at(1.17e5), 0.01, 0.2);
        assert_ne!(r.r, before);
    }
}
