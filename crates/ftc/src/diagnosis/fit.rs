//! Parametric tests of the fault models of one actuator path (docs/diagnosis.md#isolation-logic,
//! step 3): one-parameter least-squares fits, their scores and the likelihood-ratio decision.

use serde::{Deserialize, Serialize};

use super::Tuning;

/// Least-squares sums of one one-parameter fault model y = θ φ.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    /// Σ y².
    pub yy: f64,
    /// Σ y φ.
    pub yp: f64,
    /// Σ φ².
    pub pp: f64,
}

impl Fit {
    pub(crate) fn add(&mut self, y: f64, phi: f64) {
        self.yy += y * y;
        self.yp += y * phi;
        self.pp += phi * phi;
    }

    /// The parameter θ = Σyφ / Σφ².
    pub fn theta(&self) -> f64 {
        if self.pp > 0.0 { self.yp / self.pp } else { 0.0 }
    }

    /// Sum of squared fit errors, ≥ 0.
    pub fn ssr(&self) -> f64 {
        if self.pp > 0.0 { (self.yy - self.yp * self.yp / self.pp).max(0.0) } else { self.yy }
    }
}

/// The noise variance of the likelihood ratio relative to σ² for the best model's score `sb`
/// (its mean squared fit error over σ²): `sb` itself where the data are cleaner than σ (no
/// sensor noise: the best model's fit error is then the better estimate of what the other models
/// must exceed, the F-test of an unknown variance), at least `fit_lr_floor`², at most 1.
fn lr_noise(t: &Tuning, sb: f64) -> f64 {
    floored_noise(t.fit_lr_floor, sb)
}

/// [`lr_noise`] with the floor `floor` (relative to σ): `sb` within [floor², 1], 1 if not finite.
fn floored_noise(floor: f64, sb: f64) -> f64 {
    let lo = (floor * floor).clamp(1e-6, 1.0);
    if sb.is_finite() { sb.clamp(lo, 1.0) } else { 1.0 }
}

/// The largest accepted score: `fit_accept` × (σ² + (`fit_rel` × rms of the path residual)²)
/// / σ², with `yy` the path residual's sum of squares over `n` samples.
fn accept_limit(t: &Tuning, yy: f64, n: u32, sigma: f64) -> f64 {
    let rms2 = yy / f64::from(n.max(1));
    t.fit_accept * (1.0 + t.fit_rel * t.fit_rel * rms2 / (sigma * sigma))
}

/// The lowest of the first `m` scores and its model (NaN scores skipped; (0, ∞) without any).
fn best(s: &[f64; 3], m: usize) -> (usize, f64) {
    s[..m].iter().enumerate().fold((0, f64::INFINITY), |a, (i, v)| if *v < a.1 { (i, *v) } else { a })
}

/// Parametric tests of one actuator path: the fault models of the path fitted to the data since
/// the path's CUSUM left zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PathTest {
    /// Fits of the path's models: EGR (flow gain, leak, stuck), VGT (flow gain, stuck, unused).
    pub fits: [Fit; 3],
    /// Samples in the fits.
    pub n: u32,
    /// Index of the latched model, or −1.
    pub chosen: i8,
    /// The fitted signals, each the per-interval equation term through the residual filter
    /// started at 0 when the path's CUSUM left zero (`PathTest::filter`): EGR (r_egr,
    /// W_egr,nom, 1, W_egr,D1, g_egr), VGT (r_vgt, W_t,nom, W_t,bal, g_vgt, unused).
    #[serde(default)]
    pub filt: [f64; 5],
    /// The second test: the fits of the same models on the fitted signals through a second stage
    /// of the filter (`PathTest::filter`, docs/diagnosis.md#isolation-logic).
    #[serde(default)]
    pub fits2: [Fit; 3],
    /// The signals of `filt` through the second stage.
    #[serde(default)]
    pub filt2: [f64; 5],
    /// Variances (x1², x1·x2, x2²) of the two stages' outputs for a unit white input started
    /// with the data.
    #[serde(default)]
    pub var2: [f64; 3],
    /// Σ over the data of the second stage's noise variance relative to its stationary value
    /// (`PathTest::record`), between 0 and `n`.
    #[serde(default)]
    pub nvar2: f64,
}

impl PathTest {
    /// The path's decision: the first test's ([`PathTest::decide`]) or, on the EGR path, the
    /// second test's between the flow-gain and the leak model ([`PathTest::decide2`]) once the
    /// first test rejects the stuck model (its score worse than both by the likelihood ratio
    /// `fit_lr`), whichever decides first; none while they disagree. The second test separates
    /// the pair that only a change of the nominal flow tells apart (docs/diagnosis.md#isolability);
    /// a stuck valve at a flat part of f_egr (the command at its 80 % limit) and a flow gain
    /// differ there by less than the model error, and the second test once chose the flow gain
    /// for a stuck valve (random slice, CESTA at 1095 rpm / 126 mg).
    pub(crate) fn decision(&self, t: &Tuning, k: usize, m: usize, excluded: [bool; 3], h: f64) -> Option<usize> {
        let sigma = t.fit_sigma[k.min(1)];
        let first = self.decide(t, sigma, m, excluded, h);
        let second = if k == 0 && m == 3 && f64::from(self.n) * h >= t.fit_min {
            let s = self.scores(sigma, m, excluded);
            let sb = s[0].min(s[1]);
            let stuck_out = excluded[2] || (s[2] - sb) * self.lr_scale(t, h, lr_noise(t, sb)) >= t.fit_lr;
            let ex2 = [excluded[0], excluded[1] || self.fits2[1].theta() <= 0.0, true];
            if stuck_out { self.decide2(t, k, 2, ex2, h) } else { None }
        } else {
            None
        };
        match (first, second) {
            (Some(a), Some(b)) if a != b => None,
            (a, b) => a.or(b),
        }
    }

    pub(crate) fn reset(&mut self) {
        *self = PathTest { chosen: self.chosen, ..PathTest::default() };
    }

    /// One interval's terms `raw` through the first-order filter of the residuals (gain `al` =
    /// 1 − e^(−h/τ)), started at 0 with the path's data. A fault model y = θ·φ of the
    /// per-interval terms then holds exactly for the filtered signals from the first sample on
    /// (the filter is linear and both start together), also while the residual still rises
    /// after the onset and while the controller's compensating move changes φ there
    /// (docs/diagnosis.md#isolation-logic). The residual's own filter runs since the start of
    /// the run: its output after an onset is the filtered step of θ·φ, not θ times the
    /// filtered φ, until about 3τ later.
    ///
    /// The second stage filters these once more. Most of the noise of the first stage's output
    /// is the differenced p_im (and p_em) noise of the balance terms Δp/(h·k), which has no power
    /// at low frequencies; the second stage removes most of it and leaves the white part (W_c,
    /// W_ei and the valve-flow noise), whose samples a first-order pair correlates over 4τ/h
    /// instead of 2τ/h. A change of the nominal flow over the doublet's halves (1 s) passes both
    /// stages, so the same data give a larger likelihood ratio (docs/diagnosis.md#isolation-logic).
    pub(crate) fn filter(&mut self, raw: [f64; 5], al: f64) {
        for (y, x) in self.filt.iter_mut().zip(raw) {
            *y += al * (x - *y);
        }
        for (y, x) in self.filt2.iter_mut().zip(self.filt) {
            *y += al * (x - *y);
        }
        // The variances of both stages' outputs for a unit white input started with them.
        let (a, b) = (1.0 - al, al);
        let [p11, p12, p22] = self.var2;
        self.var2 = [
            a * a * p11 + b * b,
            a * a * p12 + b * a * a * p11 + b * b * b,
            a * a * p22 + 2.0 * b * a * a * p12 + b * b * a * a * p11 + b.powi(4),
        ];
    }

    /// Adds this sample's filtered signals to the fits of the path's `m` models (`pairs`: the
    /// indices of y and φ in the signals per model) and counts it: `nvar2` gets the second
    /// stage's noise variance now relative to its stationary value α⁴(1 + a²)/(1 − a²)³ (a = 1 −
    /// α, the sum of the squared impulse response α²(j + 1)a^j). Early in the data the started
    /// filter carries less noise than in steady state; dividing the fit errors by the sum of
    /// these instead of by the count makes the true model score about 1 from the first sample on
    /// (with the count the scores start near 0 and the likelihood ratio, whose noise level is the
    /// best score, counted the early data several times over).
    pub(crate) fn record(&mut self, pairs: &[(usize, usize)], al: f64) {
        let (y1, y2) = (self.filt, self.filt2);
        for (i, (iy, ip)) in pairs.iter().enumerate().take(3) {
            self.fits[i].add(y1[*iy], y1[*ip]);
            self.fits2[i].add(y2[*iy], y2[*ip]);
        }
        let a2 = (1.0 - al) * (1.0 - al);
        let stationary = al.powi(4) * (1.0 + a2) / (1.0 - a2).powi(3);
        let rel = self.var2[2] / stationary;
        self.n = self.n.saturating_add(1);
        self.nvar2 += if rel.is_finite() { rel.clamp(0.0, 1.0) } else { 1.0 };
    }

    /// The decision of the second test ([`PathTest::decide`] on `fits2`, σ = `fit2_sigma`, the
    /// noise level of the twice-filtered path residual; scores over `nvar2`; one independent
    /// sample per 4τ/h; the noise floor `fit2_lr_floor`). None while it is off (σ ≤ 0).
    pub(crate) fn decide2(&self, t: &Tuning, k: usize, m: usize, excluded: [bool; 3], h: f64) -> Option<usize> {
        let sigma = t.fit2_sigma[k.min(1)];
        if sigma.is_nan()
            || sigma <= 0.0
            || f64::from(self.n) * h < t.fit_min
            || self.nvar2.is_nan()
            || self.nvar2 <= 0.0
        {
            return None;
        }
        let mut s = [f64::INFINITY; 3];
        for i in 0..m {
            if !excluded[i] {
                s[i] = self.fits2[i].ssr() / (self.nvar2 * sigma * sigma);
            }
        }
        let (b, sb) = best(&s, m);
        if sb.is_nan() || sb > accept_limit(t, self.fits2[0].yy, self.n, sigma) {
            return None;
        }
        let n_ind = self.nvar2 * h / (4.0 * t.tau) / floored_noise(t.fit2_lr_floor, sb);
        (0..m).filter(|i| *i != b).all(|i| (s[i] - sb) * n_ind >= t.fit_lr).then_some(b)
    }

    /// Normalised mean squared errors SSR/(n σ²) of the models (∞ where a model is excluded).
    pub(crate) fn scores(&self, sigma: f64, m: usize, excluded: [bool; 3]) -> [f64; 3] {
        let n = f64::from(self.n.max(1));
        let mut s = [f64::INFINITY; 3];
        for i in 0..m {
            if !excluded[i] {
                s[i] = self.fits[i].ssr() / (n * sigma * sigma);
            }
        }
        s
    }

    /// The largest accepted score of the first test ([`accept_limit`]; the path residual is the
    /// fitted signal of model 0).
    fn accept_limit(&self, t: &Tuning, sigma: f64) -> f64 {
        accept_limit(t, self.fits[0].yy, self.n, sigma)
    }

    /// Which models are still consistent with the data: not excluded and, once `fit_min` of data
    /// are in, accepted (score ≤ [`PathTest::accept_limit`]) and not worse than the best model
    /// by the likelihood ratio `fit_lr` of [`PathTest::decide`] (with less data every model that
    /// is not excluded is consistent). `s` = [`PathTest::scores`] with the same `sigma`, `m` and
    /// `excluded` (computed once per sample by the caller). The flags of the controller follow it
    /// while the path is UNKNOWN (docs/diagnosis.md#outputs-and-flags).
    pub(crate) fn consistent(
        &self,
        t: &Tuning,
        sigma: f64,
        s: &[f64; 3],
        m: usize,
        excluded: [bool; 3],
        h: f64,
    ) -> [bool; 3] {
        let mut c = [false; 3];
        for i in 0..m {
            c[i] = !excluded[i];
        }
        if f64::from(self.n) * h < t.fit_min {
            return c;
        }
        let sb = best(s, m).1;
        let n_ind = self.lr_scale(t, h, lr_noise(t, sb));
        let limit = self.accept_limit(t, sigma);
        for i in 0..m {
            c[i] = c[i] && s[i] <= limit && (s[i] - sb) * n_ind < t.fit_lr;
        }
        c
    }

    /// Whether the flow-gain model (model 0) fits the data better than every other consistent
    /// model (`c`, from [`PathTest::consistent`]) by at least the likelihood ratio `flag_lr`;
    /// true once the others are rejected, false with less than `fit_min` of data. The
    /// controller raises a flow-gain flag while the path is UNKNOWN only then
    /// (docs/diagnosis.md#outputs-and-flags). The ratio is that of [`PathTest::decide`] with
    /// the noise variance estimated by the best model's fit error alone (at most σ², no floor:
    /// the F-test of an unknown variance). A flag latches nothing, so the floor that guards the
    /// latching decision against model errors in noise-free data is not needed; without it a
    /// clean flow-gain fault is favoured by its fit errors (fit error ratio 3 in the thesis F3),
    /// while noise alone, with both fit errors near σ², rarely gives a ratio of `flag_lr`.
    pub(crate) fn flow_favoured(&self, t: &Tuning, s: &[f64; 3], c: &[bool; 3], m: usize, h: f64) -> bool {
        let i = 0;
        if f64::from(self.n) * h < t.fit_min || !c[i] {
            return false;
        }
        let sb = best(s, m).1;
        let n_ind = self.lr_scale(t, h, if sb.is_finite() { sb.clamp(1e-9, 1.0) } else { 1.0 });
        (0..m).filter(|j| *j != i && c[*j]).all(|j| (s[j] - s[i]) * n_ind >= t.flag_lr)
    }

    /// The likelihood ratio by which the best model leads the next one, the statistic of
    /// [`PathTest::decide`] (0 without data or with a single model): what the active test still
    /// has to supply is `fit_lr` minus it (docs/diagnosis.md#active-test).
    pub(crate) fn lr_lead(&self, t: &Tuning, s: &[f64; 3], m: usize, h: f64) -> f64 {
        let (b, sb) = best(s, m);
        let second = (0..m).filter(|i| *i != b).map(|i| s[i]).fold(f64::INFINITY, f64::min);
        let lead = (second - sb) * self.lr_scale(t, h, lr_noise(t, sb));
        if lead.is_finite() { lead.max(0.0) } else { 0.0 }
    }

    /// The model that is accepted (score ≤ [`PathTest::accept_limit`]) and better than every
    /// other one by a likelihood ratio of at least `fit_lr`: (SSR_other − SSR_best)/σ² divided
    /// by the 2τ/h samples that the residual filter correlates (one independent sample each).
    pub(crate) fn decide(&self, t: &Tuning, sigma: f64, m: usize, excluded: [bool; 3], h: f64) -> Option<usize> {
        if f64::from(self.n) * h < t.fit_min {
            return None;
        }
        let s = self.scores(sigma, m, excluded);
        let (best, sb) = best(&s, m);
        if sb.is_nan() || sb > self.accept_limit(t, sigma) {
            return None;
        }
        let n_ind = self.lr_scale(t, h, lr_noise(t, sb));
        let separated = (0..m).filter(|i| *i != best).all(|i| (s[i] - sb) * n_ind >= t.fit_lr);
        separated.then_some(best)
    }

    /// The scale of the likelihood ratios: the samples in the fits, one independent per 2τ/h
    /// that the residual filter correlates, over the noise variance `noise` (relative to σ²).
    fn lr_scale(&self, t: &Tuning, h: f64, noise: f64) -> f64 {
        f64::from(self.n) * h / (2.0 * t.tau) / noise
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Data of y = 0.1·φ with φ moving (a flow-gain fault with excitation): the leak model
    /// (φ = 1) is rejected once enough data are in, the flow model stays consistent; with too
    /// little data, or with φ constant (no excitation), both stay consistent.
    #[test]
    fn consistency_follows_the_evidence() {
        let t = Tuning::default();
        let (h, sigma) = (0.01, 0.0008);
        let run = |secs: f64, moving: bool| {
            let mut p = PathTest { chosen: -1, ..PathTest::default() };
            for k in 0..(secs / h).round() as usize {
                let phi = if moving && (k / 50) % 2 == 1 { 0.15 } else { 0.10 };
                p.n += 1;
                p.fits[0].add(0.1 * phi, phi);
                p.fits[1].add(0.1 * phi, 1.0);
                p.fits[2].add(0.1 * phi + 0.004, 1.0);
            }
            p.consistent(&t, sigma, &p.scores(sigma, 3, [false; 3]), 3, [false; 3], h)
        };
        assert_eq!(run(0.3, true), [true, true, true], "too little data: nothing is rejected");
        assert_eq!(run(3.0, true), [true, false, false], "with excitation the leak model is rejected");
        let c = run(3.0, false);
        assert!(c[0] && c[1], "without excitation flow gain and leak stay consistent: {c:?}");
        let p = PathTest::default();
        let ex = [false, true, false];
        assert_eq!(p.consistent(&t, sigma, &p.scores(sigma, 2, ex), 2, ex, h), [true, false, false], "excluded");
    }

    /// The flow-gain model is favoured under a flow-gain fault with excitation and not under a
    /// leak (the leak model fits better), nor with too little data; the decision's likelihood
    /// ratio (`decide`, not this flag) takes the best model's score as its noise level, between
    /// `fit_lr_floor`² and 1.
    #[test]
    fn flow_favoured_follows_the_better_fit() {
        let t = Tuning::default();
        let (h, sigma) = (0.01, 0.0008);
        let run = |secs: f64, leak: bool| {
            let mut p = PathTest { chosen: -1, ..PathTest::default() };
            for k in 0..(secs / h).round() as usize {
                let phi = if (k / 50) % 2 == 1 { 0.12 } else { 0.10 };
                let y = if leak { 0.011 } else { 0.1 * phi } + if k % 2 == 0 { 3e-4 } else { -3e-4 };
                p.n += 1;
                p.fits[0].add(y, phi);
                p.fits[1].add(y, 1.0);
                p.fits[2].add(y + 0.004, 1.0);
            }
            let s = p.scores(sigma, 3, [false; 3]);
            let c = p.consistent(&t, sigma, &s, 3, [false; 3], h);
            p.flow_favoured(&t, &s, &c, 3, h)
        };
        assert!(!run(0.3, false), "too little data");
        assert!(run(2.0, false), "flow-gain data");
        assert!(!run(2.0, true), "leak data");
        assert_eq!(lr_noise(&t, 0.5), 0.5);
        assert!((lr_noise(&t, 0.001) - 0.09).abs() < 1e-12, "floor 0.3²");
        assert_eq!(lr_noise(&t, 3.0), 1.0);
        assert_eq!(lr_noise(&t, f64::INFINITY), 1.0);
        assert_eq!(lr_noise(&Tuning { fit_lr_floor: 1.0, ..t }, 0.1), 1.0, "off");
    }

    /// The lead of the best model is the decision's statistic: the decision is taken exactly once
    /// the lead reaches `fit_lr` (the active test sizes its doublet for the rest), it grows with
    /// the excitation and is 0 without data.
    #[test]
    fn lead_is_the_statistic_of_the_decision() {
        let t = Tuning::default();
        let (h, sigma) = (0.01, 0.0008);
        let mut p = PathTest { chosen: -1, ..PathTest::default() };
        let ex = [false; 3];
        assert_eq!(p.lr_lead(&t, &p.scores(sigma, 3, ex), 3, h), 0.0);
        let mut last = 0.0;
        let mut decided_at_lead = None;
        for k in 0..400 {
            let phi = if (k / 50) % 2 == 1 { 0.11 } else { 0.10 };
            let y = 0.1 * phi + if k % 2 == 0 { 2e-4 } else { -2e-4 };
            p.n += 1;
            p.fits[0].add(y, phi);
            p.fits[1].add(y, 1.0);
            p.fits[2].add(y + 0.004, 1.0);
            let lead = p.lr_lead(&t, &p.scores(sigma, 3, ex), 3, h);
            let d = p.decide(&t, sigma, 3, ex, h);
            if f64::from(p.n) * h >= t.fit_min {
                assert_eq!(d.is_some(), lead >= t.fit_lr, "k {k}: lead {lead}, decision {d:?}");
            }
            if d.is_some() && decided_at_lead.is_none() {
                decided_at_lead = Some(lead);
            }
            last = lead;
        }
        assert!(decided_at_lead.is_some() && last >= t.fit_lr, "{last}");
    }

    /// A large flow-gain fault whose residual carries a 3.5 % relative model error (transients,
    /// replica rounding): the flow model is far better than the leak model and is chosen; with
    /// the acceptance on the noise level σ alone (score ≈ 5 > 3) it was not, and the path stayed
    /// UNKNOWN for seconds (docs/diagnosis.md#isolation-logic).
    #[test]
    fn acceptance_allows_a_relative_model_error() {
        let t = Tuning::default();
        let (h, sigma) = (0.01, 0.0008);
        let mut p = PathTest { chosen: -1, ..PathTest::default() };
        for k in 0..200 {
            let phi = if (k / 50) % 2 == 1 { 0.3 } else { 0.2 };
            let y = -0.2 * phi * (1.0 + 0.035 * if k % 2 == 0 { 1.0 } else { -1.0 });
            p.n += 1;
            p.fits[0].add(y, phi);
            p.fits[1].add(y, 1.0);
            p.fits[2].add(y + 0.3, 1.0);
        }
        let s = p.scores(sigma, 3, [false; 3]);
        assert!(s[0] > t.fit_accept && s[1] > 20.0 * s[0], "{s:?}");
        assert_eq!(p.decide(&t, sigma, 3, [false, true, false], h), Some(0), "{s:?}");
        let strict = Tuning { fit_rel: 0.0, ..t };
        assert_eq!(p.decide(&strict, sigma, 3, [false, true, false], h), None);
    }

    /// The second test's scores divide by the summed relative noise variance of the started
    /// filters (`record`): for white noise through both stages the noise-only model scores about
    /// 1 after 0.5 s as after 5 s (by the count it scored well below 1 early, which the
    /// likelihood ratio took as data cleaner than σ), and `nvar2` stays within [0, n].
    #[test]
    fn second_test_scores_are_unbiased_from_the_start() {
        let (h, tau): (f64, f64) = (0.01, 0.2);
        let al: f64 = 1.0 - (-h / tau).exp();
        let mut rng = crate::test_rng::Rng::seeded(12345);
        let mut white = || rng.gauss();
        let a2 = (1.0 - al) * (1.0 - al);
        let sigma2 = (al.powi(4) * (1.0 + a2) / (1.0 - a2).powi(3)).sqrt();
        let mut mean_score = |secs: f64, runs: usize| {
            let mut sum = [0.0; 2];
            for _ in 0..runs {
                let mut p = PathTest { chosen: -1, ..PathTest::default() };
                for _ in 0..(secs / h).round() as usize {
                    p.filter([white(), 1.0, 1.0, 0.0, 0.0], al);
                    p.record(&[(0, 1), (0, 2), (3, 4)], al);
                }
                assert!(p.nvar2 > 0.0 && p.nvar2 <= f64::from(p.n), "{} {}", p.nvar2, p.n);
                // The true model: y = 0·φ (pure noise); φ = 1 with θ free absorbs a little.
                sum[0] += p.fits2[0].yy / (p.nvar2 * sigma2 * sigma2);
                sum[1] += p.fits2[0].yy / (f64::from(p.n) * sigma2 * sigma2);
            }
            sum.map(|v| v / runs as f64)
        };
        let early = mean_score(0.5, 400);
        let late = mean_score(5.0, 100);
        assert!((early[0] - 1.0).abs() < 0.15 && (late[0] - 1.0).abs() < 0.1, "{early:?} {late:?}");
        assert!(early[1] < 0.6, "by the count: {early:?}");
    }
}
