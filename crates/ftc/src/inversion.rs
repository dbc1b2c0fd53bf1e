//! Flow → position inversions (thesis §4.6, eqs. 4.28–4.33; `docs/controller.md#flow-to-position-inversion`
//! "Inversions"), with the actuator limits.
//!
//! Clamps as in docs/controller.md#inversion-constants: max(Ψ_egr, 0.1) and max(f_Πt, 0.1) in the denominators,
//! Π_egr ∈ [Π_egropt, 1] (the tuned Π_egropt = 0.650 of the parameter set, not the 0.551 of
//! thesis 4.15), Π_t ≤ 0.9999, max(·, 0) inside both square roots, then the position clamps.

use airpath::Params;
use serde::{Deserialize, Serialize};

/// Result of one inversion: the unclamped position from the formula, the clamped position and
/// the saturation side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Position {
    /// Position before the actuator limits [%] (already limited by the formula's own clamps).
    pub raw: f64,
    /// Commanded position within [min, max] [%].
    pub pos: f64,
    /// −1 below the lower limit, +1 above the upper one, 0 inside.
    pub sat: i8,
}

#[inline]
fn clamp_pos(raw: f64, lo: f64, hi: f64) -> Position {
    let tol = 1e-9;
    if raw <= lo + tol {
        Position { raw, pos: lo, sat: if raw < lo - tol { -1 } else { 0 } }
    } else if raw >= hi - tol {
        Position { raw, pos: hi, sat: if raw > hi + tol { 1 } else { 0 } }
    } else {
        Position { raw, pos: raw, sat: 0 }
    }
}

/// EGR position for the nominal valve flow `w_egr` [kg/s] (thesis 4.28–4.30).
///
/// A demand above the flat top of f_egr (f_max at −c2/(2c1) = 80.06 %) gives the vertex
/// position, which lies above any `hi` ≤ 80.06 and is reported as saturated high.
pub fn egr_position(p: &Params, w_egr: f64, p_im: f64, p_em: f64, t_em: f64, lo: f64, hi: f64) -> Position {
    let pi_egr = (p_im / p_em).clamp(p.PI_egropt, 1.0);
    let s = (1.0 - pi_egr) / (1.0 - p.PI_egropt) - 1.0;
    let psi = (1.0 - s * s).max(0.1);
    // (4.28)
    let f_egr = w_egr * (t_em * p.R_e).sqrt() / (p.A_egrmax * p_em * psi);
    let (c1, c2, c3) = (p.c_egr[0], p.c_egr[1], p.c_egr[2]);
    let h = c2 / (2.0 * c1);
    let disc = h * h - c3 / c1 + f_egr / c1;
    // (4.29): lower root of c1 u² + c2 u + c3 = f_egr; disc < 0 means f_egr > f_max.
    let raw = if disc < 0.0 {
        // Above the maximum: the vertex, nudged above it so that it counts as saturation.
        -h + (f_egr - f_egr_max(p)).max(0.0) * 1e3 + 1e-6
    } else {
        -h - disc.sqrt()
    };
    clamp_pos(raw, lo, hi)
}

/// Maximum of the EGR area polynomial f_egr (at −c2/(2c1)).
pub fn f_egr_max(p: &Params) -> f64 {
    let (c1, c2, c3) = (p.c_egr[0], p.c_egr[1], p.c_egr[2]);
    c3 - c2 * c2 / (4.0 * c1)
}

/// VGT position for the nominal turbine flow `w_t` [kg/s] (thesis 4.31–4.33).
pub fn vgt_position(p: &Params, w_t: f64, p_em: f64, t_em: f64, lo: f64, hi: f64) -> Position {
    let pi_t = (p.p_amb / p_em).min(0.9999);
    let f_pi_t = (1.0 - pi_t.powf(p.K_t)).max(0.0).sqrt().max(0.1);
    // (4.31)
    let f_vgt = w_t * (t_em * p.R_e).sqrt() / (p.A_vgtmax * p_em * f_pi_t);
    // (4.32): the rising branch of the ellipse; f_vgt above c_f1 + c_f2 gives the centre
    // c_vgt2 (> 100 %, saturated), f_vgt below the 20 % value gives < 20 %.
    let r = (f_vgt - p.c_f2).max(0.0) / p.c_f1;
    let raw = if r >= 1.0 { p.c_vgt2 + (r - 1.0) * 1e3 } else { p.c_vgt2 - p.c_vgt1 * (1.0 - r * r).max(0.0).sqrt() };
    clamp_pos(raw, lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{egr_flow, vgt_flow};

    /// Round trip position → flow → position on [0, 80.06] and [20, 100] (spec: < 1e-6 %).
    #[test]
    fn round_trip() {
        let p = Params::default();
        let (p_im, p_em, t_em) = (1.8e5, 2.3e5, 760.0);
        let mut worst: f64 = 0.0;
        for i in 0..=800 {
            let u = 80.0 * i as f64 / 800.0;
            let w = egr_flow(&p, u, p_im, p_em, t_em);
            let back = egr_position(&p, w, p_im, p_em, t_em, 0.0, 100.0);
            worst = worst.max((back.pos - u).abs());
        }
        assert!(worst < 1e-6, "EGR round trip error {worst} %");
        let mut worst: f64 = 0.0;
        for i in 0..=800 {
            let u = 20.0 + 80.0 * i as f64 / 800.0;
            let w = vgt_flow(&p, u, p_em, t_em);
            let back = vgt_position(&p, w, p_em, t_em, 20.0, 100.0);
            worst = worst.max((back.pos - u).abs());
        }
        assert!(worst < 1e-6, "VGT round trip error {worst} %");
        // Spec values: f_egr flat above 80.06 %, f_max = 0.7118.
        let vertex = -p.c_egr[1] / (2.0 * p.c_egr[0]);
        assert!((vertex - 80.06).abs() < 0.01, "{vertex}");
        assert!((f_egr_max(&p) - 0.7118).abs() < 1e-3);
    }

    #[test]
    fn saturation_sides() {
        let p = Params::default();
        let (p_im, p_em, t_em) = (1.8e5, 2.3e5, 760.0);
        let e = egr_position(&p, -0.01, p_im, p_em, t_em, 0.0, 80.0);
        assert_eq!((e.pos, e.sat), (0.0, -1));
        let e = egr_position(&p, 10.0, p_im, p_em, t_em, 0.0, 80.0);
        assert_eq!((e.pos, e.sat), (80.0, 1));
        let v = vgt_position(&p, 0.0, p_em, t_em, 20.0, 100.0);
        assert_eq!((v.pos, v.sat), (20.0, -1));
        let v = vgt_position(&p, 10.0, p_em, t_em, 20.0, 100.0);
        assert_eq!((v.pos, v.sat), (100.0, 1));
    }
}
