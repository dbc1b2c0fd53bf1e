//! Smoke limit: the largest fuel that keeps λ_O ≥ λ_min for the oxygen the cylinders receive.
//!
//! λ_O = W_ei X_Oim / (W_f (O/F)_s) (thesis 4.10, plant C5) is set by the intake oxygen
//! fraction X_Oim, a state of the intake manifold that lags the flows: right after the EGR valve
//! closes, the manifold still holds exhaust-rich gas. The limiter therefore runs an observer of
//! the two oxygen states with the plant's own balances on the measured signals,
//!
//! * Ẋ_Oim = R_a T_im / (p_im V_im) [W_egr (X_Oem − X_Oim) + W_c (X_Oc − X_Oim)] (plant D3),
//! * Ẋ_Oem = R_e T_em / (p_em V_em) W_eo (X_Oe − X_Oem), X_Oe = (W_ei X_Oim − W_f (O/F)_s)/W_eo
//!   (plant D4, C6),
//!
//! with W_c measured, W_ei from η_vol (plant C2), W_f from the fuel injected (plant C3) and W_egr
//! the larger of the intake balance's (W_ei − W_c + ṗ_im/k1 at the speed the plant held over the
//! sample, the leak estimator's `w_egr_meas`) and the valve model's at the position that acted
//! (plant E5): with the p_im noise the ṗ_im term alone is ±0.02 kg/s, and the balance
//! lags the valve flow by a sample when p_em moves with a speed step; an EGR flow that is too
//! small shows more oxygen than the cylinders get (λ_O 1.1996 after 1000 → 2000 rpm at 210 mg,
//! ISM with noise, before; ≥ 1.206 on the outside evaluation's corner-step cycles after). Each state
//! is advanced by the exact solution of its linear equation over one sample (stable at any
//! sample period). The limit is u_δ,max = W_ei X̂_Oim / (λ_min (O/F)_s) / (n_cyl 1e-6/120 · n_e)
//! with the smaller of W_ei X̂_Oim now and at the end of the coming sample, over which the fuel
//! acts: there, p_im is predicted by the intake balance (plant D1) with the cylinder flow at the
//! new speed and the larger of the measured and the valve model's EGR flow (plant E5 at the
//! acting position), and X̂_Oim with that EGR flow. After a step of n_e the cylinders draw more
//! than the compressor delivers and the EGR flow surges before the measured signals show it: a
//! limit from the present values alone let λ_O fall to 1.19 one sample after a step from
//! 1000 rpm / 50 mg to 2000 rpm / 210 mg (test `smoke_limit_holds_at_corner_steps`). W_ei comes
//! from the measured p_im without the controller's ambient clamp (docs/controller.md#measurement-clamps):
//! after such a step from a fully open VGT p_im falls below ambient, and the clamped value let
//! λ_O fall to 1.196.

use airpath::Params as PlantParams;
use serde::{Deserialize, Serialize};

use crate::model::ModelConsts;

/// Relative margin on λ_min for the observer's error (the measured signals are one sample old
/// when the fuel acts; on the seeded fast cycle the plant's λ_O stayed within 0.5 % of the
/// target without it, `examples/envelope.rs`).
pub const MARGIN: f64 = 0.01;

/// Upper clamp of the smoke limit [mg/cycle] (far above any fuel the plant accepts).
pub const U_DELTA_MAX_CAP: f64 = 1000.0;

/// Observer of the intake and exhaust oxygen mass fractions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OxygenObserver {
    /// Estimated X_Oim [-].
    pub x_oim: f64,
    /// Estimated X_Oem [-].
    pub x_oem: f64,
    /// X_Oim predicted one sample ahead [-].
    pub x_oim_next: f64,
    /// Whether the states were initialised.
    pub primed: bool,
}

/// Measured flows and states the observer runs on (SI units).
#[derive(Clone, Copy, Debug)]
pub struct Flows {
    /// Compressor flow [kg/s].
    pub w_c: f64,
    /// Cylinder in-flow [kg/s].
    pub w_ei: f64,
    /// EGR flow [kg/s] (≥ 0).
    pub w_egr: f64,
    /// EGR flow over the coming sample [kg/s] (≥ 0), for the one-sample-ahead prediction.
    pub w_egr_next: f64,
    /// Fuel flow [kg/s].
    pub w_f: f64,
    /// Intake pressure [Pa].
    pub p_im: f64,
    /// Exhaust pressure [Pa].
    pub p_em: f64,
    /// Exhaust temperature [K].
    pub t_em: f64,
}

impl OxygenObserver {
    /// One sample of length `h`; the first call starts at the steady state of the flows.
    pub fn update(&mut self, pp: &PlantParams, c: &ModelConsts, f: &Flows, h: f64) {
        let (w_c, w_egr, w_f) = (f.w_c.max(1e-4), f.w_egr.max(0.0), f.w_f.max(0.0));
        let w_egr_next = if f.w_egr_next.is_finite() { f.w_egr_next.max(0.0) } else { w_egr };
        let w_ei = f.w_ei.max(1e-4);
        let w_eo = w_ei + w_f;
        if !(self.primed && self.x_oim.is_finite() && self.x_oem.is_finite()) {
            // Steady state of D3–D4 with W_ei = W_c + W_egr: X_Oim W_ei = W_c X_Oc + W_egr X_Oem,
            // X_Oem = (W_ei X_Oim − W_f (O/F)_s)/W_eo.
            let a = (w_c * pp.X_Oc * w_eo - w_egr * w_f * c.of_s) / (w_eo - w_egr).max(1e-4);
            self.x_oim = (a / w_ei).clamp(0.0, pp.X_Oc);
            self.x_oem = ((a - w_f * c.of_s) / w_eo).clamp(0.0, pp.X_Oc);
            self.x_oim_next = self.x_oim;
            self.primed = true;
            return;
        }
        // D3: rate r_i = k1/p_im (W_egr + W_c), target (W_egr X_Oem + W_c X_Oc)/(W_egr + W_c).
        let r_i = c.k1 / f.p_im.max(1.0) * (w_egr + w_c);
        let x_inf_i = (w_egr * self.x_oem + w_c * pp.X_Oc) / (w_egr + w_c);
        self.x_oim += (1.0 - (-r_i * h).exp()) * (x_inf_i - self.x_oim);
        // D4: rate R_e T_em/(p_em V_em) W_eo, target X_Oe.
        let r_e = pp.R_e * f.t_em / (f.p_em.max(1.0) * pp.V_em) * w_eo;
        let x_oe = ((w_ei * self.x_oim - w_f * c.of_s) / w_eo).max(0.0);
        self.x_oem += (1.0 - (-r_e * h).exp()) * (x_oe - self.x_oem);
        self.x_oim = self.x_oim.clamp(0.0, pp.X_Oc);
        self.x_oem = self.x_oem.clamp(0.0, pp.X_Oc);
        // One sample ahead with the coming sample's EGR flow: the limit holds over it too.
        let r_n = c.k1 / f.p_im.max(1.0) * (w_egr_next + w_c);
        let x_inf_n = (w_egr_next * self.x_oem + w_c * pp.X_Oc) / (w_egr_next + w_c);
        self.x_oim_next = (self.x_oim + (1.0 - (-r_n * h).exp()) * (x_inf_n - self.x_oim)).clamp(0.0, pp.X_Oc);
    }

    /// The smoke limit [mg/cycle] for the cylinder flow `w_ei` now and `w_ei_next` at the end of
    /// the coming sample, at speed `n_e`. The limit aims at λ_min (1 + [`MARGIN`]).
    pub fn u_delta_max(&self, c: &ModelConsts, w_ei: f64, w_ei_next: f64, n_e: f64, lambda_min: f64) -> f64 {
        let air = (w_ei.max(0.0) * self.x_oim).min(w_ei_next.max(0.0) * self.x_oim_next);
        let w_f_max = air / (lambda_min * (1.0 + MARGIN) * c.of_s);
        (w_f_max / (c.wf_k * n_e.max(1.0))).clamp(0.0, U_DELTA_MAX_CAP)
    }

    /// Checks a deserialized observer: the fractions finite and in [0, X_Oc] of the plant
    /// `pp`, and primed exactly when the controller has `started` (the first sample primes it).
    pub fn check(&self, pp: &PlantParams, started: bool) -> Result<(), String> {
        if self.primed != started {
            return Err(format!("oxygen observer primed = {} but controller started = {started}", self.primed));
        }
        for (n, v) in [("X_Oim", self.x_oim), ("X_Oem", self.x_oem), ("X_Oim one sample ahead", self.x_oim_next)] {
            if !(v.is_finite() && (0.0..=pp.X_Oc).contains(&v)) {
                return Err(format!("oxygen observer {n} = {v} is outside [0, {}]", pp.X_Oc));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At a steady operating point of the plant, the observer starts at and stays on the plant's
    /// X_Oim, and the limit at the plant's λ_O is the fuel injected.
    #[test]
    fn steady_state_matches_the_plant() {
        let mut plant = airpath::Plant::new();
        plant.inputs = airpath::Inputs { n_e: 1500.0, u_delta: 120.0, u_egr: 35.0, u_vgt: 40.0 };
        plant.initialize(0.0).unwrap();
        let s = plant.outputs();
        let pp = plant.active_params().clone();
        let c = ModelConsts::new(&pp);
        let w_ei = crate::model::w_ei(&pp, &c, s.p_im, 1500.0);
        let f = Flows {
            w_c: s.W_c,
            w_ei,
            w_egr: w_ei - s.W_c,
            w_egr_next: w_ei - s.W_c,
            w_f: crate::model::w_f(&c, 120.0, 1500.0),
            p_im: s.p_im,
            p_em: s.p_em,
            t_em: s.T_em,
        };
        let mut o = OxygenObserver::default();
        for _ in 0..200 {
            o.update(&pp, &c, &f, 0.01);
        }
        let lam = w_ei * o.x_oim / (f.w_f * c.of_s);
        assert!((lam - s.lambda_O).abs() < 0.01 * s.lambda_O, "observer λ {lam}, plant {}", s.lambda_O);
        let lim = o.u_delta_max(&c, w_ei, w_ei, 1500.0, s.lambda_O);
        assert!((lim * (1.0 + MARGIN) - 120.0).abs() < 1.5, "{lim}");
    }
}
