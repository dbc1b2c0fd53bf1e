//! Stage 6, fault detection and isolation: the additive EGR-leak estimate on the intake balance
//! (`crate::fdi`), the diagnosis on the raw measurements (docs/diagnosis.md), the EGR replica
//! (the valve position that acts now), the oxygen observer of the smoke limit (`crate::smoke`)
//! and the Δ̂ detector, with the resets when a fault is explained by another estimate.

use super::Controller;
use super::allocate::Allocation;
use crate::diagnosis::{Class, DiagOut};
use crate::fdi::LeakTuning;
use crate::model::{Operating, egr_flow, w_ei};
use crate::smoke::Flows;

/// What the outputs need from the FDI stage.
pub(super) struct Monitor {
    /// Detection gated (set-point transient within fdi_gate).
    pub gated: bool,
    /// The smoke limit's cylinder flows (`crate::smoke`) now and predicted at the end of the
    /// coming sample, from p_im without the ambient clamp [kg/s].
    pub wei_air: [f64; 2],
    /// Nominal valve flow at the replica (acting) position [kg/s].
    pub w_nom_act: f64,
    /// The diagnosis output of this sample.
    pub dg: DiagOut,
}

impl Controller {
    /// The FDI stage at time `t`: `op` the operating point of the control law, `op_raw` the
    /// clamped raw measurements the diagnosis sees, `p_im_air` the law's p_im without the ambient
    /// clamp (smoke limit), `n_e_held` the speed the plant held over the past interval (the
    /// previous sample's; this sample's at the first), `a` this sample's commands.
    pub(super) fn monitor(
        &mut self,
        t: f64,
        op: &Operating,
        op_raw: &Operating,
        p_im_air: f64,
        n_e_held: f64,
        a: &Allocation,
    ) -> Monitor {
        let p = &self.p;
        let pp = &self.plant;
        let h = p.sample_period;
        // Leak estimate: intake-balance EGR flow against the nominal flow at the replica
        // position (the valve position that acts now). The balance covers the past interval,
        // over which the plant held the previous speed: W_ei at its end is evaluated with that
        // speed (after a step of n_e the new speed would put a flow that did not happen into
        // the measured EGR flow, e.g. 0.157 instead of 0.032 kg/s at 1000 → 2000 rpm).
        let gated = t - self.last_step < p.fdi_gate - 1e-9;
        let wei = w_ei(pp, &self.consts, op.p_im, n_e_held);
        let w_nom_act = egr_flow(pp, self.replica.position(), op.p_im, op.p_em, op.T_em);
        let tune = LeakTuning {
            window: p.leak_window,
            ridge: p.leak_ridge,
            threshold: p.leak_threshold,
            hold: p.fdi_hold,
            delta_max: p.leak_delta_max,
            reset: p.leak_reset,
        };
        let rising = self.leak.update(op.p_im, op.W_c, wei, self.consts.k1, w_nom_act, gated, &tune, h);
        // Diagnosis: residuals on the raw measurements with the acting EGR position and this
        // sample's VGT command.
        let class_before = self.diag.output().class;
        let mut dg =
            *self.diag.update(pp, &self.consts, op_raw, self.replica.position(), a.pv.pos, &p.diag_tuning(), h);
        if (self.out.samples as f64) * h < p.fdi_gate - 1e-9 {
            // Start-up: the evidence of this sample is discarded (and nothing is reported).
            self.diag.settle();
            dg = *self.diag.output();
        }
        if dg.class != class_before && (dg.class.is_sensor() || dg.class == Class::EGR_STUCK) {
            // The estimates had absorbed the isolated fault: it is explained now.
            self.delta[0] = 0.0;
            if dg.class.is_sensor() {
                self.delta[1] = 0.0;
            }
            self.det.clear(0);
            self.det.clear(1);
        }
        self.replica.step(a.pe.pos, h);
        // The coming sample (smoke limit, `crate::smoke`): p_im at its end from the intake
        // balance (plant D1) with the valve model's EGR flow at the position acting then (the
        // measured balance lags it, and right after a step of n_e it is evaluated with the new
        // cylinder flow for the past interval), and for the oxygen the larger of the two.
        let w_model = egr_flow(pp, self.replica.position(), op.p_im, op.p_em, op.T_em);
        let w_egr_next = self.leak.w_egr_meas.max(w_model);
        // The cylinder flow from p_im without the ambient clamp, which would overstate it below
        // ambient (after a speed step at low boost).
        let wei_now = w_ei(pp, &self.consts, p_im_air, op.n_e);
        let p_im_next = (p_im_air + h * self.consts.k1 * (op.W_c + w_model - wei_now)).clamp(0.5 * p_im_air, p_im_air);
        let wei_air = [wei_now, w_ei(pp, &self.consts, p_im_next, op.n_e)];
        // The past interval's EGR flow for the oxygen balance: the larger of the measured
        // (intake balance; with the p_im noise its ṗ_im term alone is ±0.02 kg/s) and
        // the valve model's at the position that acted, so that neither the noise nor a lag
        // of the balance at a speed step shows more oxygen than the cylinders get.
        let flows = Flows {
            w_c: op.W_c,
            w_ei: wei,
            w_egr: self.leak.w_egr_meas.max(w_nom_act),
            w_egr_next,
            w_f: crate::model::w_f(&self.consts, op.u_delta, op.n_e),
            p_im: op.p_im,
            p_em: op.p_em,
            t_em: op.T_em,
        };
        self.o2.update(pp, &self.consts, &flows, h);
        if rising {
            // The multiplicative estimate had absorbed the leak: it is explained now.
            self.delta[0] = 0.0;
            self.det.clear(0);
        }
        self.prev_egr_pos = a.pe.pos;
        // Detection.
        if p.algorithm.adaptive() {
            self.det.update(self.delta, p.fdi_threshold, p.fdi_hold, gated, h);
            if self.leak.flag {
                self.det.clear(0);
            }
        }
        Monitor { gated, wei_air, w_nom_act, dg }
    }
}
