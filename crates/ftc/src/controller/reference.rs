//! Stage 2, the set-points: λ_O^d, x_egr^d from the map or the inputs, the corrected transform
//! to W_c^d, W_egr^d, W_t^d, p_im^d, p_em^d (docs/controller.md#set-point-transform), the
//! set-point step detection, the τ_f prefilter with derivative feed-forward and the detection gate
//! of set-point transients (docs/controller.md#structure-of-one-sample).

use super::{Controller, Measurements};
use crate::model::{Operating, egr_flow, vgt_flow};
use crate::params::{Params, SetpointSource};
use crate::setpoint::{Prefilter, Targets, map_lookup};

/// The set-points of one sample.
pub(super) struct Reference {
    /// λ_O^d [-].
    pub lam: f64,
    /// x_egr^d [-].
    pub x: f64,
    /// The unfiltered targets of the transform.
    pub raw: Targets,
    /// The prefilter after this sample's update (y: W_c^d, p_em^d, p_im^d, W_egr^d, W_t^d).
    pub filt: Prefilter,
    /// Nominal flows (EGR, turbine) of the start positions [kg/s] (bumpless start).
    pub w0: [f64; 2],
}

/// λ_O^d, x_egr^d: the map at (n_e, u_δ), or the inputs clamped to [1, 20] and [0, 0.6]
/// (2 and 0 when an input is not finite).
pub(super) fn demand(source: SetpointSource, n_e: f64, u_delta: f64, y: &Measurements) -> (f64, f64) {
    match source {
        SetpointSource::Map => {
            let nd = map_lookup(n_e, u_delta);
            (nd.lambda_O, nd.x_egr)
        }
        SetpointSource::Inputs => {
            let l = if y.lambda_O_ref_in.is_finite() { y.lambda_O_ref_in.clamp(1.0, 20.0) } else { 2.0 };
            let xr = if y.x_egr_ref_in.is_finite() { y.x_egr_ref_in.clamp(0.0, 0.6) } else { 0.0 };
            (l, xr)
        }
    }
}

/// Whether the operating point or the targets jumped since the previous sample by more than the
/// step thresholds (step_n_e, step_u_delta, step_rel on W_c^d and p_em^d).
pub(super) fn is_step(
    p: &Params,
    op: &Operating,
    prev_n_e: f64,
    prev_u_delta: f64,
    prev: &Targets,
    raw: &Targets,
) -> bool {
    (op.n_e - prev_n_e).abs() > p.step_n_e
        || (op.u_delta - prev_u_delta).abs() > p.step_u_delta
        || ((raw.W_c - prev.W_c) / prev.W_c).abs() > p.step_rel
        || ((raw.p_em - prev.p_em) / prev.p_em).abs() > p.step_rel
}

/// Whether the prefiltered W_c^d or p_em^d lags its raw target by more than fdi_gate_rel: set-point
/// transients of any shape (ramps, start-up) gate the detection like steps do.
pub(super) fn lags(p: &Params, raw: &Targets, f: &Prefilter) -> bool {
    ((raw.W_c - f.y[0]) / raw.W_c).abs() > p.fdi_gate_rel || ((raw.p_em - f.y[1]) / raw.p_em).abs() > p.fdi_gate_rel
}

/// Air priority state (docs/controller.md#air-priority): whether the EGR is held closed,
/// whether a hold took place since the last set-point step, the lowest turbo-speed lag of the
/// hold and when it was reached, and when the hold began; whether the landing after the hold is
/// on, when it began, and its EGR flow (the flow that gives x_egr^d at the measured W_c) [kg/s].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct AirHold {
    pub active: bool,
    pub armed: bool,
    pub d_min: f64,
    pub t_min: f64,
    pub t_arm: f64,
    pub landing: bool,
    pub t_rel: f64,
    pub w_land: f64,
    /// The start-up transient: from the first sample until the first set-point step, until the
    /// detection gate first opens or until `air_max` after the start (the ISM's conditional
    /// integration, docs/controller.md#anti-windup).
    #[serde(default)]
    pub startup: bool,
}

/// The time the VGT command needs from its start position to its closed limit at its slew
/// limit, (u_vgt_start − u_vgt_min)/rate_vgt [s] (0 without a slew limit).
pub(super) fn vgt_travel(p: &Params) -> f64 {
    if p.rate_vgt > 0.0 { (p.u_vgt_start - p.u_vgt_min).max(0.0) / p.rate_vgt } else { 0.0 }
}

/// The lowest factor of the W_c^d lowering after an air-priority hold.
pub(super) const AIR_K_MIN: f64 = 0.5;

impl AirHold {
    /// One sample at `t` with the relative turbo-speed lag `d` = 1 − ω_t/ω_t^d (against the
    /// unfiltered set-point). The first sample (`first`) arms the hold if `arm` and `d` >
    /// `air_on` (> 0); a set-point step (`step`) ends it. A hold ends once `air_ok` (enough
    /// fresh air), once `d` < `air_off`, once `d` has not fallen by `air_rate`·(time since its
    /// last minimum) for `air_stall` (counted from [`vgt_travel`] after the start at the
    /// earliest), or after `air_max`, and stays ended until the next step,
    /// so that it cannot lock (every equilibrium stalls the lag) nor alternate with the law.
    /// The release starts the landing, which ends (latched as well) once `d` < `air_off`, after
    /// `air_max` or at a step.
    #[allow(clippy::too_many_arguments)]
    pub fn update(&mut self, p: &Params, t: f64, d: f64, air_ok: bool, first: bool, arm: bool, step: bool) {
        if first {
            let on = arm && p.air_on > 0.0 && d > p.air_on;
            *self = AirHold {
                active: on,
                armed: on,
                d_min: d,
                t_min: t,
                t_arm: t,
                t_rel: t,
                startup: true,
                ..AirHold::default()
            };
        } else if step {
            *self = AirHold { active: false, armed: false, landing: false, startup: false, ..*self };
        } else if self.active {
            if d <= self.d_min - p.air_rate * (t - self.t_min) {
                self.d_min = d;
                self.t_min = t;
            }
            // The stall clock runs from the lag's last minimum, but not before the VGT command
            // could have travelled from its start to its closed limit at its slew rate: while
            // the VGT still closes, the turbine power is still rising, and a lag that has not
            // fallen yet is no stall (a hold ended then left the EGR open during the spin-up).
            let stall_from = self.t_min.max(self.t_arm + vgt_travel(p));
            if air_ok || d < p.air_off || t - stall_from >= p.air_stall || t - self.t_arm >= p.air_max {
                self.active = false;
                self.landing = true;
                self.t_rel = t;
            }
        } else if self.landing && (d < p.air_off || t - self.t_rel >= p.air_max) {
            self.landing = false;
        }
    }
}

impl Controller {
    /// The set-points at `t` for the operating point `op`; updates the warm start, the step
    /// detection (`last_step`, the previous values) and the prefilter.
    pub(super) fn reference(&mut self, t: f64, y: &Measurements, op: &Operating) -> Reference {
        let p = &self.p;
        let pp = &self.plant;
        let h = p.sample_period;
        let (lam, x) = demand(p.setpoint_source, op.n_e, op.u_delta, y);
        let raw = self.transform.targets(op.n_e, op.u_delta, lam, x, p.pem_bracket_min, &mut self.warm);
        let step = !self.started || is_step(p, op, self.prev_n_e, self.prev_u_delta, &self.prev_raw, &raw);
        if step {
            self.last_step = t;
        }
        // Air priority (docs/controller.md#air-priority). The turbo-speed lag against the
        // unfiltered set-point ω_t^d.
        let lag = if raw.omega_t > 0.0 { 1.0 - op.omega_t / raw.omega_t } else { 0.0 };
        let c = &self.consts;
        let w_f = crate::model::w_f(c, op.u_delta, op.n_e);
        // Release: the fresh air per fuel with the EGR closed, λ_O = W_c/(AFs·W_f)
        // (docs/controller.md#stoichiometric-ratio), is `air_lam` times the oxygen set-point.
        let air_ok = p.air_lam > 0.0 && op.W_c >= lam * p.air_lam * pp.AFs * w_f;
        // Arming (decided at the first sample only): the set-point EGR flow's share of the
        // exhaust flow W_ei + W_f (plant C2, C3) is below `air_share`.
        let first = !self.started;
        let arm = first && {
            let w_x = crate::model::w_ei(pp, c, op.p_im, op.n_e) + w_f;
            p.air_share <= 0.0 || (w_x > 0.0 && raw.W_egr < p.air_share * w_x)
        };
        self.air.update(p, t, lag, air_ok, first, arm, step);
        // The landing's EGR flow: x_egr = W_egr/(W_c + W_egr) (docs/plant-model.md#auxiliary-outputs)
        // is x_egr^d at the measured W_c for W_egr = x^d/(1 − x^d)·W_c (x^d ≤ 0.6, `demand`).
        self.air.w_land = if self.air.landing { x / (1.0 - x) * op.W_c.max(0.0) } else { 0.0 };
        self.prev_n_e = op.n_e;
        self.prev_u_delta = op.u_delta;
        self.prev_raw = raw;

        // Bumpless start: references start at the measured outputs, the nominal flows of the
        // start positions.
        let w0 =
            [egr_flow(pp, p.u_egr_start, op.p_im, op.p_em, op.T_em), vgt_flow(pp, p.u_vgt_start, op.p_em, op.T_em)];
        if !self.started {
            self.filt = Prefilter::new([op.W_c, op.p_em, op.p_im, w0[0], w0[1]]);
        }
        self.filt.update([raw.W_c, raw.p_em, raw.p_im, raw.W_egr, raw.W_t], h, p.tau_f);
        // After a hold (until the next step) W_c^d is lowered by the factor k = 1 − air_wc·ℓ, ℓ the
        // turbo-speed correction's lag against the prefiltered ω_t^d (zero at every steady state),
        // so that the EGR does not take the turbine's flow while it still spins up; k is bounded
        // below by `AIR_K_MIN` (a W_c^d lowered without bound would be negative).
        let k = if self.air.armed && (!self.air.active || p.air_handover) && self.omega_f > 0.0 {
            (1.0 - p.air_wc * ((self.omega_f - op.omega_t) / self.omega_f).max(0.0)).max(AIR_K_MIN)
        } else {
            1.0
        };
        // While the air priority holds the EGR (closed, or at the landing's flow), the W_c
        // reference follows the measured W_c (the W_c row is given up): the prefilter state is
        // W_c/k, so that the lowered reference is the measured W_c during the hold and at the
        // hand-back to the law, which is therefore bumpless (with the state at W_c the lowering
        // made the reference jump by ℓ·W_c, and the law's re-opening of the EGR undershot W_c^d:
        // λ_O fell below its tolerance); from there it reaches W_c^d with the prefilter's τ_f
        // (docs/controller.md#air-priority).
        if (self.air.active || self.air.landing) && p.air_handover {
            self.filt.y[0] = op.W_c / k;
            self.filt.dy[0] = (raw.W_c - self.filt.y[0]) / p.tau_f;
        }
        let mut filt = self.filt;
        filt.y[0] *= k;
        if lags(p, &raw, &filt) {
            self.last_step = t;
        }
        // The start-up transient ends, latched, once the detection gate opens, and at the latest
        // `air_max` after the start (a set-point step ends it as well, in `AirHold::update`).
        // Without the time bound a fault in the start-up kept the gate closed, and the ISM's
        // conditional integral never carried the fault: the loop locked away from the set-point.
        if t - self.last_step >= p.fdi_gate - 1e-9 || t - self.air.t_arm >= p.air_max - 1e-9 {
            self.air.startup = false;
        }
        Reference { lam, x, raw, filt, w0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn targets(w_c: f64, p_em: f64) -> Targets {
        Targets { W_c: w_c, p_em, ..Targets::default() }
    }

    /// The set-point inputs are clamped, and a non-finite input falls back to the defaults.
    #[test]
    fn demand_clamps_the_inputs() {
        let y = Measurements { lambda_O_ref_in: 0.5, x_egr_ref_in: 0.9, ..Measurements::default() };
        assert_eq!(demand(SetpointSource::Inputs, 1500.0, 120.0, &y), (1.0, 0.6));
        let y = Measurements { lambda_O_ref_in: f64::NAN, x_egr_ref_in: f64::INFINITY, ..y };
        assert_eq!(demand(SetpointSource::Inputs, 1500.0, 120.0, &y), (2.0, 0.0));
        let nd = map_lookup(1500.0, 120.0);
        assert_eq!(demand(SetpointSource::Map, 1500.0, 120.0, &y), (nd.lambda_O, nd.x_egr));
    }

    /// A step is a jump of n_e, u_δ, W_c^d or p_em^d beyond its threshold, and only that.
    #[test]
    fn is_step_fires_on_each_threshold() {
        let p = Params::default();
        let op = Operating { n_e: 1500.0, u_delta: 120.0, ..Operating::default() };
        let prev = targets(0.2, 2e5);
        assert!(!is_step(&p, &op, 1500.0, 120.0, &prev, &prev));
        assert!(is_step(&p, &op, 1500.0 - 1.01 * p.step_n_e, 120.0, &prev, &prev));
        assert!(is_step(&p, &op, 1500.0, 120.0 + 1.01 * p.step_u_delta, &prev, &prev));
        assert!(is_step(&p, &op, 1500.0, 120.0, &prev, &targets(0.2 * (1.0 + 1.01 * p.step_rel), 2e5)));
        assert!(is_step(&p, &op, 1500.0, 120.0, &prev, &targets(0.2, 2e5 * (1.0 - 1.01 * p.step_rel))));
        assert!(!is_step(&p, &op, 1500.0, 120.0, &prev, &targets(0.2 * (1.0 + 0.99 * p.step_rel), 2e5)));
    }

    /// The prefilter gates the detection while it lags its target by more than fdi_gate_rel, and
    /// opens once it has converged.
    #[test]
    fn prefilter_gating_opens_once_converged() {
        let p = Params::default();
        let raw = Targets { W_c: 0.3, p_em: 2.5e5, p_im: 2e5, W_egr: 0.05, W_t: 0.3, ..Targets::default() };
        let mut f = Prefilter::new([0.2, 2e5, 1.8e5, 0.04, 0.25]);
        assert!(lags(&p, &raw, &f));
        let mut k = 0;
        while lags(&p, &raw, &f) {
            f.update([raw.W_c, raw.p_em, raw.p_im, raw.W_egr, raw.W_t], p.sample_period, p.tau_f);
            k += 1;
            assert!(k < 100_000, "the prefilter never converged");
        }
        assert!(k > 1, "a 50 % step passed the gate after {k} samples");
        f.update([raw.W_c, raw.p_em, raw.p_im, raw.W_egr, raw.W_t], p.sample_period, p.tau_f);
        assert!(!lags(&p, &raw, &f));
    }

    /// The release of an air-priority hold is bumpless: at the sample the hold ends, the lowered
    /// W_c reference is the measured W_c up to one sample's change, not the measured W_c lowered
    /// by the factor 1 − air_wc·ℓ (ℓ here above 0.1).
    #[test]
    fn air_hold_release_is_bumpless() {
        use airpath::Params as PlantParams;
        let p = Params::default();
        let mut c = Controller::new(p.clone(), PlantParams::default()).unwrap();
        // A slow turbocharger: the lag against ω_t^d arms the hold; constant measurements stall
        // the lag, so the hold ends after air_stall.
        // (About the plant at 1000 rpm / 90 mg, EGR closed, VGT open.)
        let y = Measurements {
            n_e: 1000.0,
            u_delta: 90.0,
            p_im: 1.09e5,
            p_em: 1.14e5,
            W_c: 0.13,
            omega_t: 3300.0,
            ..Measurements::default()
        };
        let mut released = false;
        for k in 0..1000 {
            let t = k as f64 * p.sample_period;
            let mut probe = c.clone();
            let (_, op, _) = probe.condition(&y);
            let r = probe.reference(t, &y, &op);
            if k == 0 {
                assert!(probe.air.active, "the hold did not arm");
            }
            if c.air.active && !probe.air.active {
                let l = (probe.omega_f - op.omega_t) / probe.omega_f;
                assert!(l > 0.1, "lag {l}");
                // Lowering the measured W_c by ℓ would jump by ℓ·W_c; one sample of the prefilter
                // and of ℓ (the prefiltered ω_t^d rises) moves it by a few per cent of that.
                let jump = (r.filt.y[0] - op.W_c).abs();
                assert!(jump <= 0.1 * p.air_wc * l * op.W_c, "W_c reference jumped by {jump} at the release (ℓ = {l})");
                released = true;
                break;
            }
            c.step(t, &y);
        }
        assert!(released, "the hold did not end");
    }

    /// The stall release waits for the VGT's travel: from a start with the VGT open (100 %, 0.8 s
    /// to its closed limit at 100 %/s) a lag that has not fallen yet is not a stall before
    /// 0.8 s + air_stall; with the VGT starting at its closed limit it is one after air_stall.
    /// (Released at air_stall from the open VGT, the hold at 1009 rpm / 54 mg from (27.7, 67.5) %
    /// left the EGR open during the spin-up: 3.72 s instead of 1.95 s, CESTA_L2.)
    #[test]
    fn air_hold_stall_waits_for_the_vgt_travel() {
        let h = Params::default().sample_period;
        for (u_vgt_start, wait) in [(100.0, 0.8), (20.0, 0.0)] {
            let p = Params { u_vgt_start, ..Params::default() };
            assert!((vgt_travel(&p) - wait).abs() < 1e-12, "travel {}", vgt_travel(&p));
            let mut a = AirHold::default();
            a.update(&p, 0.0, 0.3, false, true, true, true);
            let mut k = 0;
            while a.active && k < 1000 {
                k += 1;
                a.update(&p, k as f64 * h, 0.3, false, false, true, false);
            }
            let t = k as f64 * h;
            assert!((t - wait - p.air_stall).abs() < 1.5 * h, "start {u_vgt_start} %: released at {t} s");
        }
        // Without a slew limit there is no travel time.
        assert_eq!(vgt_travel(&Params { u_vgt_start: 100.0, rate_vgt: 0.0, ..Params::default() }), 0.0);
    }

    /// The air-priority hold: armed only at the first sample with a large lag and `arm`; it ends
    /// on a stalled lag, on enough fresh air, on a small lag or after `air_max`, stays ended
    /// when the lag grows again (latched), and a set-point step ends it.
    #[test]
    fn air_hold_arms_once_and_releases_latched() {
        let p = Params::default();
        let h = p.sample_period;
        let mut a = AirHold::default();
        a.update(&p, 0.0, 0.3, false, true, false, true);
        assert!(!a.active && !a.armed, "armed although `arm` is false");
        a.update(&p, 0.0, 0.05, false, true, true, true);
        assert!(!a.active, "armed with a lag below air_on");
        // A lag falling fast enough keeps the hold; a constant one releases it after air_stall.
        a.update(&p, 0.0, 0.3, false, true, true, true);
        assert!(a.active && a.armed);
        let mut t = 0.0;
        let mut d = 0.3;
        for _ in 0..100 {
            t += h;
            d -= 0.1 * h;
            a.update(&p, t, d, false, false, true, false);
            assert!(a.active, "released at t = {t} with the lag still falling");
        }
        let t_stall = t;
        while a.active && t < t_stall + 2.0 * p.air_stall {
            t += h;
            a.update(&p, t, d, false, false, true, false);
        }
        assert!(
            !a.active && (t - t_stall - p.air_stall).abs() < 2.0 * h,
            "stall release at {t}, not {t_stall} + air_stall"
        );
        // Latched: a growing lag does not re-arm it; the W_c lowering stays armed until a step.
        a.update(&p, t + h, 0.5, false, false, true, false);
        assert!(!a.active && a.armed);
        a.update(&p, t + 2.0 * h, 0.5, false, false, true, true);
        assert!(!a.active && !a.armed);
        // Enough fresh air and a small lag release it at once.
        for (ok, d) in [(true, 0.3), (false, 0.01)] {
            let mut a = AirHold::default();
            a.update(&p, 0.0, 0.3, false, true, true, true);
            a.update(&p, h, d, ok, false, true, false);
            assert!(!a.active, "not released by ok = {ok}, d = {d}");
        }
        // A lag that keeps falling is released after air_max.
        let mut a = AirHold::default();
        a.update(&p, 0.0, 0.5, false, true, true, true);
        let mut k = 0;
        while a.active && k < 1000 {
            k += 1;
            a.update(&p, k as f64 * h, 0.5 - 0.05 * k as f64 * h, false, false, true, false);
        }
        assert!(((k as f64 * h) - p.air_max).abs() < 1.5 * h, "released after {} s", k as f64 * h);
        // The release starts the landing; it ends after air_max, on a small lag or at a step.
        assert!(a.landing && !a.active);
        let t_rel = k as f64 * h;
        let mut j = 0;
        while a.landing && j < 1000 {
            j += 1;
            a.update(&p, t_rel + j as f64 * h, 0.05, false, false, true, false);
        }
        assert!(((j as f64 * h) - p.air_max).abs() < 1.5 * h, "landing ended after {} s", j as f64 * h);
        for (d, step) in [(0.5 * p.air_off, false), (0.05, true)] {
            let mut a = AirHold::default();
            a.update(&p, 0.0, 0.3, false, true, true, true);
            a.update(&p, h, 0.3, true, false, true, false);
            assert!(a.landing, "the release did not start the landing");
            a.update(&p, 2.0 * h, d, false, false, true, step);
            assert!(!a.landing, "the landing did not end (lag {d}, step {step})");
        }
    }
}
