//! Fault detection and isolation on the estimates (`docs/controller.md#fault-detection`, "Detection
//! threshold") and the additive EGR-leak estimate.
//!
//! * Multiplicative faults: |Δ̂_1| > 0.05 (EGR), |Δ̂_2| > 0.08 (VGT), held for 0.5 s, evaluated
//!   only ≥ 2 s after a set-point step; the type (over-/under-flow) is the sign of Δ̂. A flag
//!   is cleared when |Δ̂| stays below half its threshold for the hold time.
//! * Additive EGR leak (scenario F4; outside the multiplicative fault model, docs/controller.md#additive-leak):
//!   the EGR flow is *measured* through the intake-manifold balance
//!   W_egr = W_ei(p_im, n_e) − W_c + ṗ_im/k1 (n_e the speed the plant held over the sample, W_ei
//!   from the same η_vol model as the plant, W_c and p_im measured). While the valve is commanded closed (≤ `leak_test_pos`) for longer than
//!   `leak_settle` (dead time and lags), W_nom ≈ 0 and the balance flow minus the (small)
//!   nominal valve flow is the leak: leak_hat follows it with time constant `leak_tau`. With the
//!   valve open the estimate is held. `fault_leak` is raised when leak_hat > `leak_threshold`
//!   for the hold time. An additive leak is unobservable through Δ·W_egr once the valve is
//!   closed (docs/controller.md#additive-leak), which is exactly when this test observes it.

use serde::{Deserialize, Serialize};

/// Multiplicative-fault detector state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Detector {
    /// Time above threshold (while evaluated) [s].
    pub above: [f64; 2],
    /// Time below half the threshold while flagged [s].
    pub below: [f64; 2],
    /// Detection flags (EGR, VGT).
    pub flag: [bool; 2],
    /// Fault type: +1 over-flow, −1 under-flow, 0 none.
    pub kind: [i8; 2],
}

impl Detector {
    /// One sample. `gated`: within `gate` after a set-point step (no evaluation, flags held).
    pub fn update(&mut self, delta: [f64; 2], threshold: [f64; 2], hold: f64, gated: bool, h: f64) {
        for i in 0..2 {
            if gated {
                self.above[i] = 0.0;
                self.below[i] = 0.0;
                continue;
            }
            let a = delta[i].abs();
            if a > threshold[i] {
                self.above[i] += h;
                self.below[i] = 0.0;
            } else {
                self.above[i] = 0.0;
                if a < 0.5 * threshold[i] {
                    self.below[i] += h;
                } else {
                    self.below[i] = 0.0;
                }
            }
            if self.above[i] >= hold - 1e-9 {
                self.flag[i] = true;
                self.kind[i] = if delta[i] > 0.0 { 1 } else { -1 };
            } else if self.flag[i] && self.below[i] >= hold - 1e-9 {
                self.flag[i] = false;
                self.kind[i] = 0;
            }
        }
    }

    /// Checks a deserialized detector: timers finite and ≥ 0, types in {−1, 0, 1} and
    /// consistent with the flags.
    pub fn check(&self) -> Result<(), String> {
        for i in 0..2 {
            if !(self.above[i].is_finite() && self.above[i] >= 0.0 && self.below[i].is_finite() && self.below[i] >= 0.0)
            {
                return Err("a detection timer is not finite and >= 0".to_string());
            }
            if !(-1..=1).contains(&self.kind[i]) || (self.kind[i] != 0) != self.flag[i] {
                return Err(format!("detection type {} does not match its flag {}", self.kind[i], self.flag[i]));
            }
        }
        Ok(())
    }

    /// Clears channel `i` (used when a leak explains the EGR estimate).
    pub fn clear(&mut self, i: usize) {
        self.above[i] = 0.0;
        self.below[i] = 0.0;
        self.flag[i] = false;
        self.kind[i] = 0;
    }
}

/// The EGR valve replica (the valve position that acts now, for the nominal valve flow of the
/// leak regression) is the generic actuator replica of [`crate::diagnosis::replica`].
pub use crate::diagnosis::replica::{EgrReplica, HIST_MAX, TAU_D_MAX as TAU_DEGR_MAX};

/// Additive EGR leak estimator: regularised, exponentially weighted least squares of the
/// balance-measured excess EGR flow E = W_egr,meas − W_nom(ũ_egr) on (W_nom, 0.1 kg/s), i.e.
/// E = Δ W_nom + L. The ridge penalises L much more than Δ, so data that cannot tell the two
/// apart (one operating point, a valve that does not move) are explained as a multiplicative
/// fault; a flow excess that stays put while the valve moves (or with the valve closed, where
/// W_nom = 0 and only L is observable) is a leak.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeakEstimator {
    /// Balance-measured EGR flow [kg/s].
    pub w_egr_meas: f64,
    /// Leak estimate L̂ ≥ 0 [kg/s].
    pub leak_hat: f64,
    /// The regression's multiplicative part Δ (diagnostic).
    pub delta_ls: f64,
    /// Time leak_hat has been above the threshold while evaluated [s].
    pub above: f64,
    /// Leak flag.
    pub flag: bool,
    /// Leak compensation used by the controller once the leak is confirmed: starts at the
    /// estimate at confirmation and follows it with a 2 s time constant [kg/s].
    pub leak_comp: f64,
    /// Weighted information matrix Σ λ^(k−i) φ φᵀ (upper: a11, a12, a22).
    a: [f64; 3],
    /// Weighted Σ λ^(k−i) φ E.
    b: [f64; 2],
    p_im_prev: f64,
    primed: bool,
    ell: f64,
    theta_d: [f64; 2],
    mean: [f64; 2],
    n_err: u32,
    since_reset: f64,
    /// Number of restarts of the regression (diagnostic).
    pub resets: u64,
}

impl Default for LeakEstimator {
    fn default() -> Self {
        LeakEstimator {
            w_egr_meas: 0.0,
            leak_hat: 0.0,
            delta_ls: 0.0,
            above: 0.0,
            flag: false,
            leak_comp: 0.0,
            a: [0.0; 3],
            b: [0.0; 2],
            p_im_prev: 0.0,
            primed: false,
            ell: 0.0,
            theta_d: [0.0; 2],
            mean: [0.0; 2],
            n_err: 0,
            since_reset: 1e9,
            resets: 0,
        }
    }
}

/// Tuning of the leak estimator.
#[derive(Clone, Copy, Debug)]
pub struct LeakTuning {
    /// Forgetting window [s].
    pub window: f64,
    /// Ridge weight of L relative to one sample's information (0.1 kg/s regressor).
    pub ridge: f64,
    /// Detection threshold [kg/s].
    pub threshold: f64,
    /// Hold time [s].
    pub hold: f64,
    /// The leak hypothesis needs |Δ_ls| ≤ this (a fit that also needs a large multiplicative
    /// part is not a leak).
    pub delta_max: f64,
    /// A prediction error |E − φᵀθ| above this for 3 samples is a change (fault onset): the
    /// regression restarts from its prior so that pre-onset data do not bias the fit [kg/s].
    pub reset: f64,
}

impl LeakEstimator {
    /// Checks a deserialized estimator: every float finite, the information matrix and the
    /// weights non-negative (they are sums of squares and of forgetting weights), timers ≥ 0.
    pub fn check(&self) -> Result<(), String> {
        let all = [
            self.w_egr_meas,
            self.leak_hat,
            self.delta_ls,
            self.above,
            self.leak_comp,
            self.a[0],
            self.a[1],
            self.a[2],
            self.b[0],
            self.b[1],
            self.p_im_prev,
            self.ell,
            self.theta_d[0],
            self.theta_d[1],
            self.mean[0],
            self.mean[1],
            self.since_reset,
        ];
        if !all.iter().all(|v| v.is_finite()) {
            return Err("a leak estimator value is not finite".to_string());
        }
        if self.a[0] < 0.0 || self.a[2] < 0.0 || self.mean[0] < 0.0 || self.above < 0.0 || self.leak_hat < 0.0 {
            return Err("a leak estimator sum or timer is negative".to_string());
        }
        Ok(())
    }

    /// One sample. `w_ei` = W_ei(p_im, n_e), `k1` = R_a T_im/V_im, `w_nom` the nominal valve
    /// flow at the replica position, `gated` suspends the decision (not the regression).
    /// Returns true at the rising edge of the flag.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        p_im: f64,
        w_c: f64,
        w_ei: f64,
        k1: f64,
        w_nom: f64,
        gated: bool,
        t: &LeakTuning,
        h: f64,
    ) -> bool {
        let dp = if self.primed { (p_im - self.p_im_prev) / h } else { 0.0 };
        self.p_im_prev = p_im;
        self.primed = true;
        // Intake-manifold balance: W_egr = W_ei − W_c + ṗ_im / k1 (plant D1).
        self.w_egr_meas = w_ei - w_c + dp / k1;
        let e = self.w_egr_meas - w_nom;
        let phi = [w_nom, 0.1];
        // Prediction with the data-only fit (no ridge): a change of the excess flow that the
        // recent data cannot explain (a fault onset) restarts the regression.
        let err = e - (self.theta_d[0] * phi[0] + self.theta_d[1] * phi[1]);
        self.n_err = if err.abs() > t.reset { self.n_err.saturating_add(1) } else { 0 };
        self.since_reset += h;
        // Restart at a change, then give the fit one second before the next restart.
        if self.n_err >= 3 && self.since_reset >= 1.0 && !self.flag {
            self.a = [0.0; 3];
            self.b = [0.0; 2];
            self.mean = [0.0; 2];
            self.n_err = 0;
            self.resets = self.resets.saturating_add(1);
            self.since_reset = 0.0;
        }
        let lam = (-h / t.window).exp();
        self.a[0] = lam * self.a[0] + phi[0] * phi[0];
        self.a[1] = lam * self.a[1] + phi[0] * phi[1];
        self.a[2] = lam * self.a[2] + phi[1] * phi[1];
        self.b[0] = lam * self.b[0] + phi[0] * e;
        self.b[1] = lam * self.b[1] + phi[1] * e;
        self.mean = [lam * self.mean[0] + 1.0, lam * self.mean[1] + e];
        // (A + R) θ = b with R = ridge·0.01·diag(0.7, 1): with uninformative data a small excess
        // at a large valve flow is multiplicative, a large excess at a small valve flow (a
        // "fault" of +100 % or more) is additive.
        let (a11, a12, a22) = (self.a[0] + t.ridge * 0.01 * 0.7, self.a[1], self.a[2] + t.ridge * 0.01);
        let det = a11 * a22 - a12 * a12;
        if det > 0.0 {
            self.delta_ls = (a22 * self.b[0] - a12 * self.b[1]) / det;
            self.ell = (a11 * self.b[1] - a12 * self.b[0]) / det;
            self.leak_hat = (0.1 * self.ell).max(0.0);
        }
        {
            let (d11, d12, d22) = (self.a[0] + 1e-9, self.a[1], self.a[2] + 1e-9);
            let dd = d11 * d22 - d12 * d12;
            if dd > 0.0 {
                self.theta_d = [(d22 * self.b[0] - d12 * self.b[1]) / dd, (d11 * self.b[1] - d12 * self.b[0]) / dd];
            }
        }
        if self.flag {
            // Leak confirmed: the hypothesis is accepted and L is the mean excess flow since the
            // change (unbiased by the ridge); the multiplicative part is the controller's Δ̂.
            self.leak_hat = (self.mean[1] / self.mean[0]).max(0.0);
        }
        let was = self.flag;
        if !gated {
            if self.leak_hat > t.threshold && self.delta_ls.abs() <= t.delta_max {
                self.above += h;
                if self.above >= t.hold - 1e-9 {
                    self.flag = true;
                }
            } else {
                self.above = 0.0;
                if self.leak_hat < 0.5 * t.threshold {
                    self.flag = false;
                }
            }
        } else {
            self.above = 0.0;
        }
        if self.flag && !was {
            self.leak_comp = self.leak_hat;
        } else if self.flag {
            self.leak_comp += (1.0 - (-h / 2.0f64).exp()) * (self.leak_hat - self.leak_comp);
        } else {
            self.leak_comp = 0.0;
        }
        self.flag && !was
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hold time, gating after set-point steps, sign = type, release.
    #[test]
    fn hold_and_gating() {
        let mut d = Detector::default();
        let h = 0.01;
        // 0.4 s above threshold: no flag.
        for _ in 0..40 {
            d.update([0.06, 0.0], [0.05, 0.08], 0.5, false, h);
        }
        assert!(!d.flag[0]);
        // A gated sample resets the hold timer.
        d.update([0.06, 0.0], [0.05, 0.08], 0.5, true, h);
        for _ in 0..49 {
            d.update([0.06, 0.0], [0.05, 0.08], 0.5, false, h);
        }
        assert!(!d.flag[0]);
        d.update([0.06, 0.0], [0.05, 0.08], 0.5, false, h);
        assert!(d.flag[0] && d.kind[0] == 1 && !d.flag[1]);
        // Flags are held while gated, even if the estimate drops.
        for _ in 0..100 {
            d.update([0.0, 0.0], [0.05, 0.08], 0.5, true, h);
        }
        assert!(d.flag[0]);
        // Released after 0.5 s below half the threshold.
        for _ in 0..50 {
            d.update([0.0, 0.0], [0.05, 0.08], 0.5, false, h);
        }
        assert!(!d.flag[0]);
        // Under-flow on the VGT.
        for _ in 0..50 {
            d.update([0.0, -0.09], [0.05, 0.08], 0.5, false, h);
        }
        assert!(d.flag[1] && d.kind[1] == -1);
    }

    /// A constant excess flow while the valve flow changes is a leak; an excess proportional
    /// to the valve flow is a multiplicative fault (no leak).
    #[test]
    fn leak_regression_separates_additive_from_multiplicative() {
        let tune = LeakTuning { window: 10.0, ridge: 100.0, threshold: 0.01, hold: 0.5, delta_max: 0.5, reset: 0.008 };
        let h = 0.01;
        let w_c = 0.2;
        for (leak, delta) in [(0.05, 0.0), (0.0, 0.15)] {
            let mut l = LeakEstimator::default();
            let mut edge = false;
            for k in 0..1000 {
                let t = k as f64 * h;
                let on = t >= 1.0;
                // After the onset the valve flow moves from 0.15 to 0.09 kg/s over 2 s.
                let w_nom = 0.15 - 0.06 * ((t - 1.0).max(0.0) / 2.0).min(1.0);
                let w_ei = w_c + if on { (1.0 + delta) * w_nom + leak } else { w_nom };
                edge |= l.update(1.5e5, w_c, w_ei, 3.9e6, w_nom, false, &tune, h);
            }
            if leak > 0.0 {
                assert!(edge && l.flag, "leak not flagged: {}", l.leak_hat);
                assert!((l.leak_hat - leak).abs() < 0.002, "{}", l.leak_hat);
            } else {
                assert!(!l.flag && l.leak_hat < 0.01, "{}", l.leak_hat);
                // Δ_ls is shrunk by the ridge (diagnostic only; the estimate is the controller's Δ̂).
                assert!(l.delta_ls > 0.5 * delta && l.delta_ls <= delta + 0.01, "{}", l.delta_ls);
            }
            assert!(l.resets >= 1, "the onset restarts the regression");
        }
        // Valve closed: only L is observable.
        let mut l = LeakEstimator::default();
        for _ in 0..300 {
            l.update(1.5e5, w_c, w_c + 0.03, 3.9e6, 0.0, false, &tune, h);
        }
        assert!(l.flag && (l.leak_hat - 0.03).abs() < 0.002, "{}", l.leak_hat);
        // Gated: no decision.
        let mut l = LeakEstimator::default();
        for _ in 0..300 {
            l.update(1.5e5, w_c, w_c + 0.03, 3.9e6, 0.0, true, &tune, h);
        }
        assert!(!l.flag);
    }
}
