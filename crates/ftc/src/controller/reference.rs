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

impl Controller {
    /// The set-points at `t` for the operating point `op`; updates the warm start, the step
    /// detection (`last_step`, the previous values) and the prefilter.
    pub(super) fn reference(&mut self, t: f64, y: &Measurements, op: &Operating) -> Reference {
        let p = &self.p;
        let pp = &self.plant;
        let h = p.sample_period;
        let (lam, x) = demand(p.setpoint_source, op.n_e, op.u_delta, y);
        let raw = self.transform.targets(op.n_e, op.u_delta, lam, x, p.pem_bracket_min, &mut self.warm);
        if !self.started || is_step(p, op, self.prev_n_e, self.prev_u_delta, &self.prev_raw, &raw) {
            self.last_step = t;
        }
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
        let filt = self.filt;
        if lags(p, &raw, &filt) {
            self.last_step = t;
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
}
