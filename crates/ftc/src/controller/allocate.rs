//! Stage 4, from the desired ṡ to the actuator positions: the flows U = Gn⁻¹(v − N) (thesis
//! 5.30–5.31), the fault compensation U_cmd = (U − [L̂, 0]) / (1 + Δ̂) (thesis 4.28–4.33), the
//! flow → position inversion (`crate::inversion`) inside the range and slew-rate limits, the
//! saturation hysteresis, held stuck valves (docs/diagnosis.md#fault-tolerant-control) and the
//! priority reallocation when an actuator saturates (docs/controller.md#anti-windup).

use super::Controller;
use crate::inversion::{Position, egr_position, vgt_position};
use crate::model::{Operating, Reduced, egr_flow, vgt_flow};

/// The actuator commands of one sample.
pub(super) struct Allocation {
    /// Demanded flows (EGR, turbine) after the reallocation [kg/s].
    pub u: [f64; 2],
    /// EGR position.
    pub pe: Position,
    /// VGT position.
    pub pv: Position,
    /// Saturation sides (EGR, VGT) ∈ {−1, 0, 1}.
    pub sat: [i8; 2],
    /// Nominal flows of the commanded positions [kg/s].
    pub w_nom: [f64; 2],
}

/// Effective position limits: the actuator range [lo, hi] intersected with the slew-rate limit
/// `rate` [%/s] over `h` around the last command `prev` (after the first sample, `rate` > 0), so
/// that a rate-limited actuator is handled exactly like a saturated one (reallocation,
/// directional integration, frozen estimate).
pub(super) fn rate_box(lo: f64, hi: f64, prev: f64, rate: f64, started: bool, h: f64) -> (f64, f64) {
    if started && rate > 0.0 {
        let d = rate * h;
        ((prev - d).max(lo).min(hi), (prev + d).min(hi).max(lo))
    } else {
        (lo, hi)
    }
}

/// Saturation hysteresis: a saturated actuator (`prev` side) stays in the saturated mode until
/// the unconstrained demand is `hyst` inside its range [lo, hi] (avoids switching between the
/// decoupled and the reallocated law at every sample).
pub(super) fn stick(q: Position, prev: i8, lo: f64, hi: f64, hyst: f64) -> Position {
    if prev > 0 && q.sat == 0 && q.raw > hi - hyst {
        Position { raw: q.raw, pos: hi, sat: 1 }
    } else if prev < 0 && q.sat == 0 && q.raw < lo + hyst {
        Position { raw: q.raw, pos: lo, sat: -1 }
    } else {
        q
    }
}

/// A valve held at `u` (clamped to [lo, hi]): it counts as saturated towards the demand.
pub(super) fn held(q: Position, u: f64, lo: f64, hi: f64) -> Position {
    let pos = u.clamp(lo, hi);
    Position { raw: q.raw, pos, sat: if q.raw >= pos { 1 } else { -1 } }
}

impl Controller {
    /// The positions for the desired ṡ = `v` on the reduced model `red` at `op`; records the
    /// saturation sides for the next sample's hysteresis.
    pub(super) fn allocate(&mut self, op: &Operating, red: &Reduced, v: [f64; 2]) -> Allocation {
        let p = &self.p;
        let pp = &self.plant;
        let h = p.sample_period;
        let adaptive = p.algorithm.adaptive();
        let (d, leak_c) = self.compensation();
        let mut u = red.flows_for(v);
        // The law's slew-rate box is around its own last command, without the diagnosis'
        // active-test offset (docs/diagnosis.md#active-test).
        let off = self.diag.probe_applied();
        let (elo, mut ehi) = rate_box(p.u_egr_min, p.u_egr_max, self.out.u_egr - off[0], p.rate_egr, self.started, h);
        // Air priority (docs/controller.md#air-priority): the EGR closes as fast as its slew
        // limit allows and counts as saturated, so that the VGT alone serves the p_em row.
        if self.air.active {
            ehi = ehi.min(p.u_egr_min).max(elo);
        }
        let (vlo, vhi) = rate_box(p.u_vgt_min, p.u_vgt_max, self.out.u_vgt - off[1], p.rate_vgt, self.started, h);
        let inv_e = |w: f64| egr_position(pp, w, op.p_im, op.p_em, op.T_em, elo, ehi);
        let inv_v = |w: f64| vgt_position(pp, w, op.p_em, op.T_em, vlo, vhi);
        let stick_e = |q: Position| stick(q, self.prev_sat[0], p.u_egr_min, p.u_egr_max, p.sat_hyst);
        let stick_v = |q: Position| stick(q, self.prev_sat[1], p.u_vgt_min, p.u_vgt_max, p.sat_hyst);
        let mut pe = stick_e(inv_e((u[0] - leak_c) / (1.0 + d[0])));
        let mut pv = stick_v(inv_v(u[1] / (1.0 + d[1])));
        // Air priority, landing (docs/controller.md#air-priority): after the hold the EGR is held
        // at the flow that gives x_egr^d at the measured W_c (compensated like the law's flow),
        // within its slew limit, and counts as saturated: the VGT serves the p_em row.
        let landing = self.air.landing && !self.air.active;
        if landing {
            let w = (self.air.w_land - leak_c) / (1.0 + d[0]);
            pe = held(pe, egr_position(pp, w, op.p_im, op.p_em, op.T_em, elo, ehi).pos, elo, ehi);
        }
        // Diagnosis stage, fault tolerance: a stuck valve is no longer commanded; it is held at
        // its estimated position and counts as saturated, so that the other actuator serves
        // its row (the reallocation below) and the integrators and estimates do not wind up.
        let (hold_e, hold_v) = if p.diag_ftc { crate::diagnosis::holds(self.diag.output()) } else { (None, None) };
        if let Some(u) = hold_e {
            pe = held(pe, u, elo, ehi);
        }
        if let Some(u) = hold_v {
            pv = held(pv, u, vlo, vhi);
        }
        // With fault compensation, a VGT at a range limit takes precedence over an EGR that is
        // only slew-rate limited: the decoupled EGR position is then not realisable, and
        // choosing the reallocation by the rate-limited EGR made the mode, and the EGR command,
        // alternate from sample to sample (±rate·Ts) while the estimates could not adapt. The
        // EGR serves the W_c row with the VGT's flow (1 + Δ̂2)·W_nom, which is only right with
        // the estimate; the non-adaptive laws keep the EGR-first order (measured:
        // docs/controller.md#anti-windup). An EGR held closed by the air priority is not merely
        // slew-rate limited either: with the VGT first it stayed at its closed limit while p_em
        // rose above its reference (S2 up to 0.19 at 1000 rpm / 210 mg from (0, 100) %), nor is
        // one held at the landing's flow.
        let at_limit = |q: Position, lo: f64, hi: f64| q.sat != 0 && (q.raw <= lo || q.raw >= hi);
        let vgt_first = adaptive
            && pe.sat != 0
            && at_limit(pv, p.u_vgt_min, p.u_vgt_max)
            && !at_limit(pe, p.u_egr_min, p.u_egr_max)
            && hold_e.is_none() // a held (stuck) EGR is never re-commanded
            && !self.air.active
            && !landing;
        if pe.sat != 0 && !vgt_first {
            // EGR saturated: the VGT serves the p_em row with the EGR flow really obtained.
            let u1 = (1.0 + d[0]) * egr_flow(pp, pe.pos, op.p_im, op.p_em, op.T_em) + leak_c;
            u[0] = u1;
            u[1] = (v[1] - red.n[1] - red.g[1][0] * u1) / red.g[1][1];
            pv = stick_v(inv_v(u[1] / (1.0 + d[1])));
        } else if pv.sat != 0 {
            // Only the VGT saturated: the EGR serves the W_c row.
            let u2 = (1.0 + d[1]) * vgt_flow(pp, pv.pos, op.p_em, op.T_em);
            u[1] = u2;
            u[0] = (v[0] - red.n[0] - red.g[0][1] * u2) / red.g[0][0];
            pe = stick_e(inv_e((u[0] - leak_c) / (1.0 + d[0])));
        }
        if let Some(u) = hold_v {
            pv = held(pv, u, vlo, vhi);
        }
        self.active_test(&mut pe, &mut pv, [hold_e.is_none(), hold_v.is_none()]);
        let sat = [pe.sat, pv.sat];
        self.prev_sat = sat;
        let pp = &self.plant;
        let w_nom = [egr_flow(pp, pe.pos, op.p_im, op.p_em, op.T_em), vgt_flow(pp, pv.pos, op.p_em, op.T_em)];
        Allocation { u, pe, pv, sat, w_nom }
    }
}

impl Controller {
    /// The fault estimates Δ̂ the allocation compensates (only the adaptive laws') and the leak
    /// compensation L̂ (while the leak is flagged): the plant gets U = (1 + Δ̂)·W_nom + [L̂, 0]
    /// at the nominal valve flows W_nom (docs/controller.md#structure-of-one-sample, step 5).
    pub(super) fn compensation(&self) -> ([f64; 2], f64) {
        let d = if self.p.algorithm.adaptive() { self.delta } else { [0.0; 2] };
        (d, if self.leak.flag { self.leak.leak_comp } else { 0.0 })
    }

    /// Air priority, the hand-back after the landing (docs/controller.md#air-priority): the EGR
    /// row's integrator starts bumpless at the ṡ of the last commands on the model (compensated
    /// flows), bounded by `bumpless_v_max` like the start (the integrator held since the start
    /// would otherwise re-open the EGR by its stale value).
    pub(super) fn land_handback(&mut self, op: &Operating, lin: &super::law::Linearised) {
        let p = &self.p;
        let pp = &self.plant;
        let (d, leak_c) = self.compensation();
        let off = self.diag.probe_applied();
        let w = [
            (1.0 + d[0]) * egr_flow(pp, self.out.u_egr - off[0], op.p_im, op.p_em, op.T_em) + leak_c,
            (1.0 + d[1]) * vgt_flow(pp, self.out.u_vgt - off[1], op.p_em, op.T_em),
        ];
        let v = lin.red.sdot(w);
        let vm = p.bumpless_v_max;
        let z = super::law::bumpless_z(p, lin, [v[0].clamp(-vm, vm), v[1].clamp(-vm, vm)]);
        self.z[0] = z[0];
    }

    /// Diagnosis stage, active test (docs/diagnosis.md#active-test): the diagnosis' bounded
    /// command doublet added to the free (not held) actuators' positions, within the range and
    /// the slew-rate limit around the last command; the offset really applied is recorded for
    /// the next sample's law rate box. Nothing without `diag_ftc`.
    fn active_test(&mut self, pe: &mut Position, pv: &mut Position, free: [bool; 2]) {
        let p = &self.p;
        let h = p.sample_period;
        let mut applied = [0.0; 2];
        if p.diag_ftc {
            let off = self.diag.probe_offset();
            let (law_e, law_v) = (pe.pos, pv.pos);
            if free[0] {
                let (lo, hi) = rate_box(p.u_egr_min, p.u_egr_max, self.out.u_egr, p.rate_egr, self.started, h);
                pe.pos = (pe.pos + off[0]).clamp(lo, hi);
            }
            if free[1] {
                let (lo, hi) = rate_box(p.u_vgt_min, p.u_vgt_max, self.out.u_vgt, p.rate_vgt, self.started, h);
                pv.pos = (pv.pos + off[1]).clamp(lo, hi);
            }
            applied = [pe.pos - law_e, pv.pos - law_v];
        }
        self.diag.set_probe_applied(applied);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::setpoint::map_lookup;
    use airpath::Params as PlantParams;

    /// A controller after one sample at the default measurements, and the operating point.
    fn at_default() -> (Controller, Operating) {
        let mut c = Controller::new(Params::default(), PlantParams::default()).unwrap();
        c.step(0.0, &super::super::Measurements::default());
        let (_, op, _) = c.condition(&super::super::Measurements::default());
        (c, op)
    }

    /// The rate box is the range before the first sample and with the limit off, and at most
    /// rate·h around the last command inside the range otherwise.
    #[test]
    fn rate_box_limits_the_step_inside_the_range() {
        assert_eq!(rate_box(0.0, 100.0, 50.0, 200.0, false, 0.01), (0.0, 100.0));
        assert_eq!(rate_box(0.0, 100.0, 50.0, 0.0, true, 0.01), (0.0, 100.0));
        assert_eq!(rate_box(0.0, 100.0, 50.0, 200.0, true, 0.01), (48.0, 52.0));
        assert_eq!(rate_box(0.0, 100.0, 99.0, 200.0, true, 0.01), (97.0, 100.0));
        assert_eq!(rate_box(0.0, 100.0, 0.5, 200.0, true, 0.01), (0.0, 2.5));
    }

    /// The hysteresis keeps a saturated actuator saturated while its demand is within `hyst` of
    /// the limit, and releases it beyond; an unsaturated one is not touched.
    #[test]
    fn stick_holds_saturation_within_the_hysteresis() {
        let q = |raw: f64| Position { raw, pos: raw, sat: 0 };
        assert_eq!(stick(q(99.0), 1, 0.0, 100.0, 2.0), Position { raw: 99.0, pos: 100.0, sat: 1 });
        assert_eq!(stick(q(97.0), 1, 0.0, 100.0, 2.0), q(97.0));
        assert_eq!(stick(q(1.0), -1, 0.0, 100.0, 2.0), Position { raw: 1.0, pos: 0.0, sat: -1 });
        assert_eq!(stick(q(99.0), 0, 0.0, 100.0, 2.0), q(99.0));
        assert_eq!(held(q(40.0), 30.0, 0.0, 100.0), Position { raw: 40.0, pos: 30.0, sat: 1 });
        assert_eq!(held(q(20.0), 130.0, 0.0, 100.0), Position { raw: 20.0, pos: 100.0, sat: -1 });
    }

    /// Transform/inversion round trip: away from the limits the nominal flows of the commanded
    /// positions are the demanded flows U = Gn⁻¹(v − N), so ṡ = v on the model.
    #[test]
    fn unsaturated_allocation_realises_the_demanded_flows() {
        let (mut c, op) = at_default();
        let nd = map_lookup(op.n_e, op.u_delta);
        let red = c.linearise(&op, &c.filt.clone(), &c.prev_raw.clone()).red;
        // The ṡ of flows near the map's positions: realisable inside every limit.
        let w =
            [egr_flow(&c.plant, nd.u_egr, op.p_im, op.p_em, op.T_em), vgt_flow(&c.plant, nd.u_vgt, op.p_em, op.T_em)];
        c.out.u_egr = nd.u_egr;
        c.out.u_vgt = nd.u_vgt;
        let a = c.allocate(&op, &red, red.sdot(w));
        assert_eq!(a.sat, [0, 0]);
        for ((wn, u), w) in a.w_nom.iter().zip(a.u).zip(w) {
            assert!((wn - w).abs() < 1e-9 * w && (u - w).abs() < 1e-9 * w, "{wn} {u} vs {w}");
        }
        assert!((a.pe.pos - nd.u_egr).abs() < 1e-6 && (a.pv.pos - nd.u_vgt).abs() < 1e-6);
    }

    /// An EGR held closed by the air priority is not re-commanded for the W_c row when the VGT is
    /// at a range limit (the adaptive laws' VGT-first order): the VGT serves the p_em row with the
    /// EGR flow really obtained, as with any saturated EGR.
    #[test]
    fn air_priority_hold_keeps_the_egr_first_order() {
        let (mut c, op) = at_default();
        c.p.algorithm = crate::params::Algorithm::ISM_ADAPTIVE;
        c.p.rate_egr = 0.0;
        c.p.rate_vgt = 0.0;
        c.air.active = true;
        let red = c.linearise(&op, &c.filt.clone(), &c.prev_raw.clone()).red;
        let nd = map_lookup(op.n_e, op.u_delta);
        // The map's EGR flow (inside the EGR range) and 1.5 times the turbine flow of a fully
        // open VGT (beyond the VGT range).
        let w = [
            egr_flow(&c.plant, nd.u_egr, op.p_im, op.p_em, op.T_em),
            1.5 * vgt_flow(&c.plant, c.p.u_vgt_max, op.p_em, op.T_em),
        ];
        let a = c.allocate(&op, &red, red.sdot(w));
        assert_eq!(a.pe.pos, c.p.u_egr_min, "{:?}", a.pe);
        // The EGR row's flow is the one the closed EGR passes, and row 2 uses it.
        assert!((a.u[0] - a.w_nom[0]).abs() <= 1e-12, "{:?} vs {:?}", a.u, a.w_nom);
        assert_eq!(a.sat[0], 1, "{:?}", a.pe);
        let u1 = (red.sdot(w)[1] - red.n[1] - red.g[1][0] * a.u[0]) / red.g[1][1];
        assert!((a.u[1] - u1).abs() <= 1e-9 * u1.abs(), "{:?} vs {u1}", a.u);
    }

    /// During the air-priority landing the EGR is held at the position of the landing's flow
    /// (the flow that gives x_egr^d at the measured W_c), counts as saturated whatever the law
    /// demands, and the VGT serves the p_em row with the EGR flow really obtained.
    #[test]
    fn air_priority_landing_holds_the_egr_at_the_x_target_flow() {
        let (mut c, op) = at_default();
        c.p.rate_egr = 0.0;
        c.p.rate_vgt = 0.0;
        let red = c.linearise(&op, &c.filt.clone(), &c.prev_raw.clone()).red;
        let nd = map_lookup(op.n_e, op.u_delta);
        let w_land = 0.8 * egr_flow(&c.plant, nd.u_egr, op.p_im, op.p_em, op.T_em);
        c.air.landing = true;
        c.air.w_land = w_land;
        // The law asks for the map's flows or for twice the map's EGR flow: the EGR stays put.
        for f in [1.0, 2.0] {
            let w = [
                f * egr_flow(&c.plant, nd.u_egr, op.p_im, op.p_em, op.T_em),
                vgt_flow(&c.plant, nd.u_vgt, op.p_em, op.T_em),
            ];
            let v = red.sdot(w);
            let a = c.allocate(&op, &red, v);
            assert!((a.w_nom[0] - w_land).abs() <= 1e-9 * w_land, "{:?} vs {w_land}", a.w_nom);
            assert_ne!(a.sat[0], 0, "{:?}", a.pe);
            let u1 = (v[1] - red.n[1] - red.g[1][0] * a.u[0]) / red.g[1][1];
            assert!((a.u[1] - u1).abs() <= 1e-9 * u1.abs(), "{:?} vs {u1}", a.u);
        }
    }

    /// Reallocation: when the EGR saturates, the VGT serves the p_em row with the EGR flow
    /// really obtained, so row 2 of ṡ = v still holds on the model.
    #[test]
    fn saturated_egr_is_reallocated_to_the_vgt() {
        let (mut c, op) = at_default();
        let red = c.linearise(&op, &c.filt.clone(), &c.prev_raw.clone()).red;
        c.p.rate_egr = 0.0;
        c.p.rate_vgt = 0.0;
        let nd = map_lookup(op.n_e, op.u_delta);
        let w =
            [egr_flow(&c.plant, nd.u_egr, op.p_im, op.p_em, op.T_em), vgt_flow(&c.plant, nd.u_vgt, op.p_em, op.T_em)];
        // 1.5 times the EGR flow of the map's position, more than the valve passes fully open
        // (80 %): the EGR saturates open.
        let v = red.sdot([1.5 * w[0], w[1]]);
        let a = c.allocate(&op, &red, v);
        assert_eq!(a.sat[0], 1, "{:?}", a.pe);
        assert_eq!(a.pe.pos, c.p.u_egr_max);
        assert_eq!(a.u[0], a.w_nom[0]);
        assert_eq!(a.sat[1], 0, "{:?}", a.pv);
        let sd = red.sdot(a.u);
        assert!((sd[1] - v[1]).abs() < 1e-9 * (1.0 + v[1].abs()), "{sd:?} vs {v:?}");
        assert!((a.w_nom[1] - a.u[1]).abs() < 1e-9 * a.u[1]);
        assert_eq!(c.prev_sat, a.sat);
    }
}
