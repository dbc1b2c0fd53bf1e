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
    /// The last conditioned measurements (for the noise estimate).
    #[serde(default)]
    pub y: [f64; 3],
    /// The last unpredicted increments y_k − y_{k−1} − h·(f + b̂) [unit].
    #[serde(default)]
    pub d: [f64; 3],
    /// Mean product of consecutive unpredicted increments, −σ² of white measurement noise
    /// (docs/controller.md#law-path-observer) [unit²].
    #[serde(default)]
    pub cov: [f64; 3],
    /// Samples in `cov` (a running mean up to `NOISE_TAU`, then an exponential one).
    #[serde(default)]
    pub n: u32,
    /// Whether the last sample was inside a set-point gate (docs/controller.md#law-path-observer).
    #[serde(default)]
    pub gated: bool,
    /// Samples left during which the noise estimate holds (after the onset of a set-point gate).
    #[serde(default)]
    pub hold: u32,
}

/// Averaging length of the noise estimate [s].
pub const NOISE_TAU: f64 = 1.0;

/// Gate of the noise estimate on an unpredicted increment, in units of `obs_sigma`: 4 standard
/// deviations of the increment v_k − v_{k−1} of white noise at the largest σ (√2·σ).
pub const NOISE_GATE: f64 = 4.0 * std::f64::consts::SQRT_2;

/// The noise σ measured by the mean product `cov` of consecutive unpredicted increments
/// (docs/controller.md#law-path-observer): for white noise v, E[(v_k − v_{k−1})(v_{k−1} − v_{k−2})]
/// = −σ², while a smooth model error gives a positive product; σ = √max(0, −cov).
pub fn noise_sigma(cov: f64) -> f64 {
    (-cov).max(0.0).sqrt()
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
    /// `learn` = false holds the noise estimate `cov` (the filter still runs on it).
    pub fn update(&mut self, p: &Params, op: &Operating, lo: [f64; 3], learn: bool) -> Operating {
        let h = p.sample_period;
        let y = [op.p_im, op.p_em, op.W_c];
        if !self.primed {
            *self = LawEstimate { primed: true, x: y, y, ..LawEstimate::default() };
        } else {
            // Running mean of the first samples, then exponential over `NOISE_TAU`.
            let n_max = (NOISE_TAU / h).round().clamp(1.0, 1e6) as u32 + 1;
            self.n = self.n.saturating_add(1).min(n_max);
            let w = 1.0 / f64::from(self.n.saturating_sub(1).max(1));
            for i in 0..3 {
                let pred = self.x[i] + h * (self.rate[i] + self.b[i]);
                // The unpredicted increment: the noise's increment plus h times the model error;
                // bounded by the measurement (as is `cov` by its square, re-checked on a restore).
                let d = (y[i] - self.y[i] - h * (self.rate[i] + self.b[i])).clamp(-y[i], y[i]);
                // An increment beyond the gate is a model-error jump, not noise: the products it
                // enters are left out of the mean.
                let gate = NOISE_GATE * p.obs_sigma[i];
                if learn && d.is_finite() && self.n > 1 && d.abs() <= gate && self.d[i].abs() <= gate {
                    let c = d * self.d[i];
                    self.cov[i] = (self.cov[i] + w * (c - self.cov[i])).clamp(-y[i] * y[i], y[i] * y[i]);
                }
                self.d[i] = if d.is_finite() { d } else { 0.0 };
                self.y[i] = y[i];
                // The filter is set for the noise measured, up to `obs_sigma`.
                let sigma = noise_sigma(self.cov[i]).min(p.obs_sigma[i]);
                let (al, be) = alpha_beta(sigma, p.obs_accel[i], h);
                if al >= 1.0 {
                    self.x[i] = y[i];
                    self.b[i] = 0.0;
                    continue;
                }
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
        if !self
            .x
            .iter()
            .chain(&self.b)
            .chain(&self.rate)
            .chain(&self.y)
            .chain(&self.d)
            .chain(&self.cov)
            .all(|v| v.is_finite())
        {
            return Err(format!("law-path observer state {self:?} is not finite"));
        }
        Ok(())
    }

    /// `Err` if a restored state is not usable (`hold_max`: the longest hold of the noise
    /// estimate, [`hold_samples`]).
    pub fn check(&self, started: bool, hold_max: u32) -> Result<(), String> {
        self.check_finite()?;
        if self.hold > hold_max {
            return Err(format!("law-path observer noise hold {} exceeds {hold_max} samples", self.hold));
        }
        if started != self.primed {
            return Err(format!("law-path observer primed = {} after {started} start", self.primed));
        }
        if self.primed && !self.x.iter().all(|&v| v > 0.0) {
            return Err(format!("law-path observer estimates {:?} are not positive", self.x));
        }
        let inside = |(i, &y): (usize, &f64)| y > 0.0 && self.d[i].abs() <= y && self.cov[i].abs() <= y * y;
        if self.primed && !self.y.iter().enumerate().all(inside) {
            return Err(format!(
                "law-path observer noise state {:?} / {:?} at {:?} out of range",
                self.d, self.cov, self.y
            ));
        }
        if !self.x.iter().zip(&self.b).all(|(&x, b)| b.abs() <= bias_max(x.max(0.0))) {
            return Err(format!("law-path observer bias rates {:?} exceed their bound", self.b));
        }
        Ok(())
    }
}

impl Controller {
    /// The law's operating point from the conditioned measurements `op` at time `t`. The noise
    /// estimate holds for `fdi_gate` from the onset of a set-point gate after the start window
    /// (a step's model-error jump is not noise, docs/controller.md#law-path-observer).
    pub(super) fn law_estimate(&mut self, t: f64, op: &Operating) -> Operating {
        let pa = self.plant.p_amb;
        let gated = t - self.last_step < self.p.fdi_gate - 1e-9;
        let n_hold = hold_samples(&self.p);
        let after_start = self.out.samples >= u64::from(n_hold);
        if gated && !self.est.gated && after_start {
            self.est.hold = n_hold;
        }
        self.est.gated = gated;
        let learn = self.est.hold == 0;
        self.est.hold = self.est.hold.saturating_sub(1);
        self.est.update(&self.p, op, [P_IM_MIN_REL * pa, P_EM_MIN_REL * pa, 1e-3], learn)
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

/// Samples of the noise estimate's hold after the onset of a set-point gate: `fdi_gate`.
pub fn hold_samples(p: &Params) -> u32 {
    (p.fdi_gate / p.sample_period).round().clamp(0.0, 1e6) as u32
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

    /// The observer of `steps` samples of the signals `y(k)` (the model's rate 0) with the
    /// issue's noise as `obs_sigma`; returns the last state.
    fn run(steps: usize, y: impl Fn(usize) -> [f64; 3]) -> LawEstimate {
        let p = Params { obs_sigma: [500.0, 1000.0, 0.002], ..Params::default() };
        let mut e = LawEstimate::default();
        for k in 0..steps {
            let [p_im, p_em, w_c] = y(k);
            e.update(&p, &Operating { p_im, p_em, W_c: w_c, ..Operating::default() }, [1.0e5, 1.0e5, 1e-3], true);
        }
        e
    }

    /// The noise estimate (mean product of consecutive unpredicted increments) measures the σ of
    /// white noise within 20 % after 5 s, and is 0 for a noise-free signal that moves smoothly
    /// (a ramp and a sine away from the model's rate), so that the observer then passes the
    /// measurement through (x̂ = y, b̂ = 0); noise larger than `obs_sigma` is filtered as
    /// `obs_sigma`.
    #[test]
    fn noise_is_measured_and_a_smooth_signal_is_not_filtered() {
        let mut rng = crate::test_rng::Rng(0x2545_f491_4f6c_dd1d);
        let sig = [300.0, 1000.0, 0.002];
        let noise: Vec<[f64; 3]> = (0..500).map(|_| [0; 3].map(|_| rng.gauss())).collect();
        let e = run(500, |k| [1.5e5 + sig[0] * noise[k][0], 2.0e5 + sig[1] * noise[k][1], 0.1 + sig[2] * noise[k][2]]);
        for (c, sg) in e.cov.iter().zip(sig) {
            let s = noise_sigma(*c);
            assert!((s - sg).abs() <= 0.2 * sg, "σ {s} vs {sg}");
        }
        let smooth = |k: usize| {
            let t = k as f64 * 0.01;
            [1.5e5 + 2e4 * t, 2.0e5 + 3e4 * (2.0 * t).sin(), 0.1 + 0.05 * (3.0 * t).sin()]
        };
        let e = run(500, smooth);
        assert!(e.cov.iter().all(|c| noise_sigma(*c) == 0.0), "{:?}", e.cov);
        assert_eq!(e.x, smooth(499));
        assert_eq!(e.b, [0.0; 3]);
        assert!(e.check(true, 0).is_ok());
    }

    /// A one-sample jump of a noise-free signal (here a glitch of 10 `obs_sigma` on each signal)
    /// is not read as noise: its increments are beyond the gate and their products are left out.
    /// Without the gate its product −a² made σ̂ = a/10 and the observer filtered for seconds.
    #[test]
    fn a_one_sample_jump_is_not_read_as_noise() {
        let y = |k: usize| {
            let a = if k == 200 { 10.0 } else { 0.0 };
            [1.5e5 + a * 500.0, 2.0e5 + a * 1000.0, 0.1 + a * 0.002]
        };
        let e = run(300, y);
        assert!(e.cov.iter().all(|c| noise_sigma(*c) == 0.0), "{:?}", e.cov);
        assert_eq!(e.x, y(299));
    }

    /// A restored state whose noise hold is longer than `fdi_gate` is rejected.
    #[test]
    fn a_restored_noise_hold_beyond_the_gate_is_rejected() {
        let p = Params::default();
        let mut e = run(50, |_| [1.5e5, 2.0e5, 0.1]);
        e.hold = hold_samples(&p);
        assert!(e.check(true, hold_samples(&p)).is_ok());
        e.hold += 1;
        assert!(e.check(true, hold_samples(&p)).is_err());
    }

    /// A restored state whose noise estimate is out of its bounds (more than the squared
    /// measurement, an increment larger than the measurement, not finite) is rejected.
    #[test]
    fn a_restored_noise_state_out_of_range_is_rejected() {
        let e = run(50, |_| [1.5e5, 2.0e5, 0.1]);
        assert!(e.check(true, 0).is_ok());
        let bad = |f: &dyn Fn(&mut LawEstimate)| {
            let mut x = e;
            f(&mut x);
            x.check(true, 0).is_err()
        };
        assert!(bad(&|x| x.cov[2] = -0.02));
        assert!(bad(&|x| x.d[0] = 2.0e5));
        assert!(bad(&|x| x.cov[1] = f64::NAN));
        assert!(bad(&|x| x.y[1] = 0.0));
    }
}
