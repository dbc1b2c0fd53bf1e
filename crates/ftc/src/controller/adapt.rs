//! Stage 5, anti-windup and fault estimation: the integrators with directional conditional
//! integration (`crate::antiwindup`, docs/controller.md#anti-windup) and the adaptation of Δ̂
//! with the regressor Φ = Gn diag(U_cmd) (`crate::adaptation`,
//! docs/controller.md#adaptive-fault-estimation), frozen while saturated and before the start-up
//! transient is over.

use super::Controller;
use super::allocate::Allocation;
use super::law::Linearised;
use crate::adaptation::{adapt, regressor};
use crate::antiwindup::directional;
use crate::params::Algorithm;
use crate::sta::LawOut;

/// One step h of the integrators z with directional conditional integration: a row whose
/// actuator is saturated (`sat` side) integrates only back towards its range. `dv_dz` is the
/// sign of ∂v/∂z of the law (−1 for ISM).
pub(super) fn integrate(z: &mut [f64; 2], law: &[LawOut; 2], sat: [i8; 2], dv_dz: f64, h: f64) {
    for i in 0..2 {
        let zd = directional(law[i].zdot, sat[i], dv_dz);
        z[i] += h * zd;
    }
}

/// Conditional integration of the ISM integral during the start-up transient
/// (docs/controller.md#anti-windup, "ISM start-up"): outside the sliding layer |s| ≤ `eps`
/// (s = s_o + z_I) the integral may only move towards the layer; inside it integrates freely.
/// Far from the set-point the nominal part cannot hold s at zero, and z_I = ∫Λ·s_o then
/// accumulated the whole reaching error, which the loop had to give back as an overshoot.
pub(super) fn conditional_zdot(zdot: f64, s: f64, eps: f64) -> f64 {
    if s.abs() > eps && zdot * s > 0.0 { 0.0 } else { zdot }
}

/// Which estimates adapt, and with which regressor weights, while an actuator is saturated
/// (docs/controller.md#anti-windup, "Estimates under saturation"). The row of a saturated
/// actuator is not served (the reallocation gives it up), so its sliding variable carries no
/// fault information: with `freeze_all` that row is dropped from the weights and only the
/// saturated actuator's estimate freezes, except during a set-point transient (`transient`),
/// where both freeze because the large-signal model error would be learnt as a fault. Without
/// `freeze_all`, each estimate freezes with its own actuator and both rows are used.
pub(crate) fn saturated_adaptation(
    sat: [i8; 2],
    w: [f64; 2],
    freeze_all: bool,
    transient: bool,
) -> ([bool; 2], [f64; 2]) {
    let own = [sat[0] != 0, sat[1] != 0];
    if !freeze_all {
        return (own, w);
    }
    if own[0] || own[1] {
        if transient {
            return ([true, true], w);
        }
        let w = [if own[0] { 0.0 } else { w[0] }, if own[1] { 0.0 } else { w[1] }];
        return (own, w);
    }
    ([false, false], w)
}

impl Controller {
    /// Integrates the law's integrators and, for the adaptive laws, adapts Δ̂ at time `t`.
    pub(super) fn integrate_and_adapt(&mut self, t: f64, lin: &Linearised, law: &[LawOut; 2], a: &Allocation) {
        let p = &self.p;
        let h = p.sample_period;
        let is_ism = matches!(p.algorithm, Algorithm::ISM | Algorithm::ISM_ADAPTIVE);
        let dv_dz = if is_ism { -1.0 } else { 1.0 };
        let mut law_i = *law;
        if is_ism && self.air.startup {
            for i in 0..2 {
                law_i[i].zdot = conditional_zdot(law[i].zdot, lin.s[i] + self.z[i], p.eps_bl);
            }
        }
        integrate(&mut self.z, &law_i, a.sat, dv_dz, h);
        if p.algorithm.adaptive() {
            let phi = regressor(&lin.red.g, a.w_nom);
            let w = match p.algorithm {
                Algorithm::CESTA => [lin.k2[0] * law[0].sign, lin.k2[1] * law[1].sign],
                // CESTA_L2: K1|s|^½ sgn s − z; ISM_ADAPTIVE: M|s|^½ sgn s, the term that carries
                // the compensation (docs/controller.md#adaptive-fault-estimation).
                _ => [law[0].w_l2, law[1].w_l2],
            };
            let transient = t - self.last_step < p.fdi_gate - 1e-9;
            // While the turbo-speed correction is at work in a set-point transient, the
            // large-signal model error would be learnt as a fault: both estimates hold
            // (docs/controller.md#turbo-speed-correction).
            let turbo_busy = transient && lin.turbo.abs() > p.turbo_hold;
            // No freeze while a leak is only suspected: a +20 % EGR over-flow at 1500–2000 rpm
            // left L̂ just above half the leak threshold for good, and Δ̂_egr stayed frozen at
            // about a quarter of the fault. A confirmed leak resets Δ̂_egr (in `monitor`).
            let (mut frozen, w) = saturated_adaptation(a.sat, w, p.freeze_all, transient);
            self.adapting |= self.started && t - self.last_step >= p.fdi_gate - 1e-9;
            if !self.adapting || turbo_busy {
                frozen = [true, true];
            }
            // While a leak is confirmed, the EGR path's flow mismatch is the leak's: the leak
            // estimate L̂ carries it (its confirmation reset Δ̂_egr, and the EGR detection is
            // cleared meanwhile, in `monitor`), so Δ̂_egr holds. Adapting both on the one path
            // let Δ̂_egr absorb L̂'s error again (F4: |Δ̂_egr| up to 0.15–0.25, and CESTA's EGR
            // command in a 1.5 Hz limit cycle; docs/controller.md#adaptive-fault-estimation).
            // Δ̂_vgt holds as well: the p_em row then sees the leak compensation's transient,
            // which Δ̂_vgt learnt as a VGT fault (F4, ISM_ADAPTIVE: Δ̂_vgt 0.018 and a 3 % VGT
            // swing, docs/controller.md#law-path-observer-and-the-diagnosis).
            if self.leak.flag {
                frozen = [true, true];
            }
            adapt(&mut self.delta, &phi, w, p.gamma, p.phi0, h, frozen, p.delta_min, p.delta_max);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Anti-windup: the integrator of a saturated row moves only in the direction that brings
    /// its actuator out of saturation (for STA-type laws, up at the upper limit and down at the
    /// lower one; the other way round for ISM, whose v decreases with z) and is frozen in the
    /// other; an unsaturated row integrates h·ż.
    #[test]
    fn integrator_freezes_at_a_limit() {
        let up = LawOut { zdot: 2.0, ..LawOut::default() };
        let down = LawOut { zdot: -2.0, ..LawOut::default() };
        let h = 0.25;
        let run = |law: [LawOut; 2], sat: [i8; 2], dv_dz: f64| {
            let mut z = [1.0, 1.0];
            integrate(&mut z, &law, sat, dv_dz, h);
            z
        };
        assert_eq!(run([up, down], [0, 0], 1.0), [1.5, 0.5]);
        assert_eq!(run([up, down], [1, 1], 1.0), [1.5, 1.0]);
        assert_eq!(run([up, down], [-1, -1], 1.0), [1.0, 0.5]);
        assert_eq!(run([up, down], [1, -1], 1.0), [1.5, 0.5]);
        assert_eq!(run([up, down], [-1, 1], 1.0), [1.0, 1.0]);
        assert_eq!(run([up, down], [1, 1], -1.0), [1.0, 0.5]);
        assert_eq!(run([up, down], [-1, -1], -1.0), [1.5, 1.0]);
    }

    /// The ISM's start-up integral moves freely inside the sliding layer and only towards it
    /// outside.
    #[test]
    fn conditional_integration_only_towards_the_layer() {
        let eps = 0.05;
        assert_eq!(conditional_zdot(0.3, 0.04, eps), 0.3);
        assert_eq!(conditional_zdot(-0.3, 0.04, eps), -0.3);
        assert_eq!(conditional_zdot(0.3, 0.2, eps), 0.0);
        assert_eq!(conditional_zdot(-0.3, 0.2, eps), -0.3);
        assert_eq!(conditional_zdot(-0.3, -0.2, eps), 0.0);
        assert_eq!(conditional_zdot(0.3, -0.2, eps), 0.3);
    }

    /// Under saturation only the served row drives the estimates, and only outside set-point
    /// transients; without saturation nothing freezes.
    #[test]
    fn saturated_adaptation_drops_the_unserved_row() {
        let w = [0.3, -0.2];
        assert_eq!(saturated_adaptation([0, 0], w, true, true), ([false, false], w));
        assert_eq!(saturated_adaptation([-1, 0], w, true, false), ([true, false], [0.0, -0.2]));
        assert_eq!(saturated_adaptation([0, 1], w, true, false), ([false, true], [0.3, 0.0]));
        assert_eq!(saturated_adaptation([0, 1], w, true, true), ([true, true], w));
        assert_eq!(saturated_adaptation([0, 1], w, false, true), ([false, true], w));
    }
}
