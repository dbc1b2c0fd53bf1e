//! Stage 7, the outputs of one sample ([`super::Output`]).

use super::allocate::Allocation;
use super::law::Linearised;
use super::monitor::Monitor;
use super::reference::Reference;
use super::{Controller, Output};
use crate::diagnosis::Class;
use crate::model::Operating;
use crate::sta::LawOut;

impl Controller {
    /// Writes the outputs of the sample from the stages' results and returns them.
    pub(super) fn write_outputs(
        &mut self,
        op: &Operating,
        r: &Reference,
        lin: &Linearised,
        law: &[LawOut; 2],
        a: &Allocation,
        m: &Monitor,
    ) -> &Output {
        let p = &self.p;
        let adaptive = p.algorithm.adaptive();
        let (f, raw, red, dg) = (&r.filt, &r.raw, &lin.red, &m.dg);
        let o = &mut self.out;
        o.u_egr = a.pe.pos;
        o.u_vgt = a.pv.pos;
        o.lambda_O_ref = r.lam;
        o.x_egr_ref = r.x;
        o.W_c_ref = f.y[0];
        o.p_em_ref = f.y[1];
        o.p_im_ref = f.y[2];
        o.W_c_ref_raw = raw.W_c;
        o.p_em_ref_raw = raw.p_em;
        o.S_1 = (op.W_c - f.y[0]) / f.y[0];
        o.S_2 = (op.p_em - f.y[1]) / f.y[1];
        o.s1 = lin.s[0];
        o.s2 = lin.s[1];
        o.W_egr_dem = a.u[0];
        o.W_t_dem = a.u[1];
        o.W_egr_cmd = a.w_nom[0];
        o.W_t_cmd = a.w_nom[1];
        o.Delta_hat_egr = if adaptive { self.delta[0] } else { 0.0 };
        o.Delta_hat_vgt = if adaptive { self.delta[1] } else { 0.0 };
        o.leak_hat_egr = self.leak.leak_hat;
        o.W_egr_meas = self.leak.w_egr_meas;
        o.W_egr_nom_act = m.w_nom_act;
        o.leak_delta_ls = self.leak.delta_ls;
        // The flags keep their meaning (Δ̂ detector, leak estimator) but are raised only while
        // their own class is still possible: when the diagnosis has isolated it, or while the
        // path is detected but not yet isolable (UNKNOWN, docs/diagnosis.md#isolability), no
        // sensor fault explains the residuals and the class's fault model is still consistent
        // with the path's data (docs/diagnosis.md#outputs-and-flags). An isolated class raises
        // its flag also for the non-adaptive algorithms.
        let open =
            |k: usize, model: usize| dg.path[k] == Class::UNKNOWN && !dg.sensor.is_specific() && dg.consistent[model];
        o.fault_egr = dg.path[0] == Class::EGR_FLOW || (self.det.flag[0] && open(0, 0) && dg.flow_favoured[0]);
        o.fault_vgt = dg.path[1] == Class::VGT_FLOW || (self.det.flag[1] && open(1, 3) && dg.flow_favoured[1]);
        // The fault types follow their flags: the sign of the isolated flow gain once the
        // diagnosis has isolated it (also for the non-adaptive algorithms), else the Δ̂
        // detector's; 0 while the flag is down.
        let kind = |flag: bool, isolated: bool, est: f64, det: i8| match (flag, isolated) {
            (false, _) => 0,
            (true, true) => {
                if est < 0.0 {
                    -1
                } else {
                    1
                }
            }
            (true, false) => i32::from(det),
        };
        o.fault_egr_type = kind(o.fault_egr, dg.path[0] == Class::EGR_FLOW, dg.delta_egr, self.det.kind[0]);
        o.fault_vgt_type = kind(o.fault_vgt, dg.path[1] == Class::VGT_FLOW, dg.delta_vgt, self.det.kind[1]);
        o.fault_leak = dg.path[0] == Class::EGR_LEAK || (self.leak.flag && open(0, 1));
        o.diagnosis = dg.class;
        o.diagnosis_code = fmi2::FmiEnum::code(dg.class);
        o.fault_egr_stuck = dg.path[0] == Class::EGR_STUCK;
        o.fault_vgt_stuck = dg.path[1] == Class::VGT_STUCK;
        o.fault_sensor_p_im = dg.sensor == Class::SENSOR_P_IM;
        o.fault_sensor_p_em = dg.sensor == Class::SENSOR_P_EM;
        o.fault_sensor_W_c = dg.sensor == Class::SENSOR_W_C;
        o.sensor_bias_hat = dg.sensor_bias_hat;
        o.diag_delta_egr = dg.delta_egr;
        o.diag_delta_vgt = dg.delta_vgt;
        o.diag_leak = dg.leak;
        o.diag_r = dg.r;
        o.diag_scores = dg.scores;
        o.sat_egr = a.sat[0] != 0;
        o.sat_vgt = a.sat[1] != 0;
        o.fdi_gated = m.gated;
        o.z1 = self.z[0];
        o.z2 = self.z[1];
        o.v1 = law[0].v;
        o.v2 = law[1].v;
        o.eta_cmt = red.eta_cmt;
        o.eta_cmt_ref = raw.eta_cmt;
        o.a = red.a;
        o.b = red.b;
        o.k1_1 = lin.k1[0];
        o.k1_2 = lin.k1[1];
        o.u_delta_max = self.o2.u_delta_max(&self.consts, m.wei_air[0], m.wei_air[1], op.n_e, p.lambda_min);
        o.samples = o.samples.saturating_add(1);
        &self.out
    }
}
