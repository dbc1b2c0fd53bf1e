//! Stage 1b, the law's estimate of the noisy measurements p_im, p_em, W_c
//! (docs/controller.md#law-path-observer): per signal a predictor–corrector with a bias-rate
//! state (an α–β filter). The prediction is the reduced model's rate (thesis 4.25 for p_im,
//! 4.26 for p_em, the W_c row of docs/controller.md#output-dynamics) at the flows of the last
//! command; the correction uses the steady-state gains of docs/controller.md#law-path-observer,
//! chosen from the measurement noise σ and the model-error rate of each signal. Only the control
//! law and the allocation see the estimate; the diagnosis, the leak estimator, the smoke limit
//! and the outputs keep the conditioned measurements.

use serde::{Deserialize, Serialize};

use super::Controller;
use super::allocate::Allocation;
use crate::model::{Operating, P_EM_MIN_REL, P_IM_MIN_REL, Reduced};
use crate::params::Params;
use crate::setpoint::Prefilter;

/// State of the law-path observer; index 0 = p_im [Pa], 1 = p_em [Pa], 2 = W_c [kg/s].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LawEstimate {
    /// Whether the first measurement has initialised the state.
    pub primed: bool,
    /// The estimates x̂.
    pub x: [f64; 3],
    /// The estimated model-error rates b̂ [unit/s].
    pub b: [f64; 3],
    /// The model's rates at the last command (the prediction over the next sample) [unit/s].
    pub rate: [f64; 3],
}

/// The steady-state gains (α, β) of the α–β filter for the tracking index λ = σ_a h² / σ_v
/// (docs/controller.md#law-path-observer): α = −(λ² + 8λ − (λ + 4)√(λ² + 8λ))/8,
/// β = (λ² + 4λ − λ√(λ² + 8λ))/4. λ → ∞ (σ_v = 0): α = 1, β = 0 is the measurement itself.
pub fn alpha_beta(sigma_v: f64, sigma_a: f64, h: f64) -> (f64, f64) {
    if sigma_v <= 0.0 {
        return (1.0, 0.0);
    }
    let l = sigma_a * h * h / sigma_v;
    let r = (l * l + 8.0 * l).sqrt();
    let alpha = (-(l * l + 8.0 * l - (l + 4.0) * r) / 8.0).clamp(0.0, 1.0);
    let beta = ((l * l + 4.0 * l - l * r) / 4.0).clamp(0.0, 2.0);
    (alpha, beta)
}

impl LawEstimate {
    /// One sample on the conditioned measurements `op`; returns the law's operating point (the
    /// estimates inside the measurement clamps `lo`).
    pub fn update(&mut self, p: &Params, op: &Operating, lo: [f64; 3]) -> Operating {
        let h = p.sample_period;
        let y = [op.p_im, op.p_em, op.W_c];
        if !self.primed {
            *self = LawEstimate { primed: true, x: y, b: [0.0; 3], rate: [0.0; 3] };
        } else {
            for i in 0..3 {
                let (al, be) = alpha_beta(p.obs_sigma[i], p.obs_accel[i], h);
                if al >= 1.0 {
                    self.x[i] = y[i];
                    self.b[i] = 0.0;
                    continue;
                }
                let pred = self.x[i] + h * (self.rate[i] + self.b[i]);
                let e = y[i] - pred;
                // The estimate stays inside the measurement clamp and within a factor of two of
                // the measurement; the bias rate is bounded by the estimate per 0.1 s (a state
                // restored from outside bytes is re-checked against the same bounds).
                let ym = y[i].max(lo[i]);
                self.x[i] = (pred + al * e).clamp(lo[i].max(0.5 * ym), 2.0 * ym);
                let bmax = bias_max(self.x[i]);
                self.b[i] = (self.b[i] + be / h * e).clamp(-bmax, bmax);
            }
        }
        Operating { p_im: self.x[0], p_em: self.x[1], W_c: self.x[2], ..*op }
    }

    /// Records the model's rates for the prediction over the next sample.
    pub fn set_rate(&mut self, rate: [f64; 3]) {
        if rate.iter().all(|r| r.is_finite()) {
            self.rate = rate;
        }
    }

    /// `Err` if a value of the state is not finite.
    pub fn check_finite(&self) -> Result<(), String> {
        if !self.x.iter().chain(&self.b).chain(&self.rate).all(|v| v.is_finite()) {
            return Err(format!("law-path observer state {self:?} is not finite"));
        }
        Ok(())
    }

    /// `Err` if a restored state is not usable.
    pub fn check(&self, started: bool) -> Result<(), String> {
        self.check_finite()?;
        if started != self.primed {
            return Err(format!("law-path observer primed = {} after {started} start", self.primed));
        }
        if self.primed && !self.x.iter().all(|&v| v > 0.0) {
            return Err(format!("law-path observer estimates {:?} are not positive", self.x));
        }
        if !self.x.iter().zip(&self.b).all(|(&x, b)| b.abs() <= bias_max(x.max(0.0))) {
            return Err(format!("law-path observer bias rates {:?} exceed their bound", self.b));
        }
        Ok(())
    }
}

impl Controller {
    /// The law's operating point from the conditioned measurements `op`.
    pub(super) fn law_estimate(&mut self, op: &Operating) -> Operating {
        let pa = self.plant.p_amb;
        self.est.update(&self.p, op, [P_IM_MIN_REL * pa, P_EM_MIN_REL * pa, 1e-3])
    }

    /// The reduced model's rates at the flows of the sample's command, with the fault
    /// estimates and the leak compensation as the allocation applies them (thesis 4.25, 4.26;
    /// the W_c row of docs/controller.md#output-dynamics with the set-point derivative `f.dy`
    /// added back): the prediction of the law-path observer over the next sample.
    pub(super) fn predict(&mut self, op: &Operating, f: &Prefilter, red: &Reduced, a: &Allocation) {
        if self.p.obs_sigma.iter().all(|s| *s <= 0.0) {
            // Observer off: the estimate is the measurement, no prediction is used.
            return;
        }
        let (d, leak_c) = self.compensation();
        let u = [(1.0 + d[0]) * a.w_nom[0] + leak_c, (1.0 + d[1]) * a.w_nom[1]];
        let sd = red.sdot(u);
        let p_im = self.consts.k1 * (op.W_c + u[0] - red.k_e * op.p_im);
        self.est.set_rate([p_im, self.p.p_scale * sd[1] + f.dy[1], self.p.w_scale * sd[0] + f.dy[0]]);
    }
}

/// Bound of a bias rate: the estimate's magnitude per 0.1 s [unit/s].
fn bias_max(x: f64) -> f64 {
    10.0 * x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gains are those of the measurement without noise, grow with the model-error rate and
    /// satisfy the steady-state Kalman relation λ² = β²/(1 − α) of the α–β filter.
    #[test]
    fn alpha_beta_gains() {
        assert_eq!(alpha_beta(0.0, 1.0, 0.01), (1.0, 0.0));
        let (a1, b1) = alpha_beta(0.002, 1.0, 0.01);
        let (a2, b2) = alpha_beta(0.002, 10.0, 0.01);
        assert!(0.0 < a1 && a1 < a2 && a2 < 1.0 && b1 < b2, "{a1} {a2} {b1} {b2}");
        for (a, b, l) in [(a1, b1, 1.0 * 1e-4 / 0.002), (a2, b2, 10.0 * 1e-4 / 0.002)] {
            assert!((b * b / (1.0 - a) - l * l).abs() < 1e-9 * l * l, "{a} {b}");
        }
    }
}
