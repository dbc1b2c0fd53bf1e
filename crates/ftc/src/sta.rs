//! The sliding-mode laws per channel, in normalised units, with their discretisations
//! (docs/controller.md#laws, docs/controller.md#discretisation).
//!
//! Each law gives the desired ṡ (`v`, the thesis's ū), the proposed integrator rate (`zdot`,
//! subject to the anti-windup of [`crate::antiwindup`]) and the discretised sign used by the
//! adaptation laws.

use serde::{Deserialize, Serialize};

use crate::params::Discretisation;

/// |s|^½ sgn s.
#[inline]
pub fn sig_half(s: f64) -> f64 {
    s.abs().sqrt() * sgn(s)
}

/// sign with sgn(0) = 0.
#[inline]
pub fn sgn(s: f64) -> f64 {
    if s > 0.0 {
        1.0
    } else if s < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// |s|^½ sgn s outside the boundary layer |s| < ε and its chord s/√ε inside: continuous at
/// |s| = ε, with the finite slope 1/√ε at s = 0. With sat(s/ε) for the sign of the integral
/// term the STA is the linear PI v = −(k1/√ε) s + z, ż = −(k2/ε) s inside the layer, a damped
/// loop; replacing the sign in |s|^½ sgn s by sat(s/ε) instead gives |s|^{3/2}/ε, whose zero
/// slope leaves an undamped integrator ż = −(k2/ε) s around s = 0 that the plant's lags turn
/// into a limit cycle.
#[inline]
pub fn sig_half_bl(s: f64, eps: f64) -> f64 {
    if s.abs() >= eps { sig_half(s) } else { s / eps.sqrt() }
}

/// sat(s/ε) (boundary layer, docs/controller.md#discretisation).
#[inline]
pub fn sat_eps(s: f64, eps: f64) -> f64 {
    (s / eps).clamp(-1.0, 1.0)
}

/// One channel's result.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LawOut {
    /// Desired ṡ (ū of the thesis) [normalised/s].
    pub v: f64,
    /// Proposed integrator rate.
    pub zdot: f64,
    /// The discretised sign of s used by this discretisation (∈ [−1, 1]).
    pub sign: f64,
    /// The STA part k1|s|^½ sgn s − z (the Lyapunov-2 regressor weight, thesis §6.3.1.2).
    pub w_l2: f64,
}

/// Super-twisting, thesis (5.1)–(5.2) / (6.9)–(6.10) without the adaptive term:
/// v = −k1 |s|^½ sgn s + z, ż = −k2 sgn s.
///
/// * Euler: sgn(s_k).
/// * Boundary layer: sgn → sat(s/ε) in ż (docs/controller.md#discretisation) and
///   |s|^½ sgn s → [`sig_half_bl`], so that the law is a damped linear PI inside the layer.
/// * Implicit (Brogliato–Polyakov–Efimov): s⁺ and the set-valued sign solve
///   s⁺ + h k1 |s⁺|^½ σ + h² k2 σ = s + h z, σ ∈ Sgn(s⁺); v = (s⁺ − s)/h.
pub fn sta(s: f64, z: f64, k1: f64, k2: f64, h: f64, disc: Discretisation, eps: f64) -> LawOut {
    match disc {
        Discretisation::Euler | Discretisation::BoundaryLayer => {
            let (sign, sh) = if disc == Discretisation::Euler {
                (sgn(s), sig_half(s))
            } else {
                (sat_eps(s, eps), sig_half_bl(s, eps))
            };
            let v = -k1 * sh + z;
            LawOut { v, zdot: -k2 * sign, sign, w_l2: k1 * sh - z }
        }
        Discretisation::Implicit => {
            let (s_next, sigma) = implicit_sta(s, z, k1, k2, h);
            let z_next = z - h * k2 * sigma;
            let v = -k1 * s_next.abs().sqrt() * sigma + z_next;
            LawOut { v, zdot: -k2 * sigma, sign: sigma, w_l2: k1 * s_next.abs().sqrt() * sigma - z_next }
        }
    }
}

/// The implicit STA step: (s⁺, σ).
pub fn implicit_sta(s: f64, z: f64, k1: f64, k2: f64, h: f64) -> (f64, f64) {
    let w = s + h * z;
    let lim = h * h * k2;
    if w.abs() <= lim {
        (0.0, if lim > 0.0 { w / lim } else { 0.0 })
    } else {
        let c = w.abs() - lim;
        let r = 0.5 * (-h * k1 + (h * h * k1 * k1 + 4.0 * c).sqrt());
        let sigma = sgn(w);
        (sigma * r * r, sigma)
    }
}

/// Integrator value that makes [`sta`] return exactly `v0` at `s` (bumpless start).
pub fn sta_bumpless_z(s: f64, v0: f64, k1: f64, k2: f64, h: f64, disc: Discretisation, eps: f64) -> f64 {
    match disc {
        Discretisation::Euler => v0 + k1 * sig_half(s),
        Discretisation::BoundaryLayer => v0 + k1 * sig_half_bl(s, eps),
        Discretisation::Implicit => {
            let s_next = s + h * v0;
            let sigma = sgn(s_next);
            v0 + k1 * s_next.abs().sqrt() * sigma + h * k2 * sigma
        }
    }
}

/// VGSTA gains of thesis (5.23)–(5.24) (González, Moreno, Fridman), k1 capped at `k1_max`.
pub fn vgsta_gains(eps: f64, beta: f64, delta: f64, rho1: f64, rho2: f64, k1_max: f64) -> (f64, f64) {
    let k1 = delta
        + (1.0 / beta)
            * ((2.0 * eps * rho1 + rho2).powi(2) / (4.0 * eps)
                + eps
                + 2.0 * eps * rho2
                + (2.0 * eps + rho1) * (beta + 4.0 * eps * eps));
    let k1 = k1.min(k1_max);
    let k2 = beta + 4.0 * eps * eps + 2.0 * eps * k1;
    (k1, k2)
}

/// VGSTA, thesis (5.15)–(5.17): v = −k1 Φ1(s) + z, ż = −k2 Φ2(s),
/// Φ1 = |s|^½ sgn s + k3 s, Φ2 = ½ sgn s + (3/2) k3 |s|^½ sgn s + k3² s.
/// The sign in Φ2 is discretised as for the STA (implicit: the set-valued sign of the implicit
/// STA step with gains k1, k2/2, the linear terms explicit).
#[allow(clippy::too_many_arguments)]
pub fn vgsta(s: f64, z: f64, k1: f64, k2: f64, k3: f64, h: f64, disc: Discretisation, eps: f64) -> LawOut {
    let (sign, s_eff) = match disc {
        Discretisation::Euler => (sgn(s), s),
        Discretisation::BoundaryLayer => (sat_eps(s, eps), s),
        Discretisation::Implicit => {
            let (sn, sigma) = implicit_sta(s, z - k1 * k3 * s, k1, 0.5 * k2, h);
            (sigma, sn)
        }
    };
    let (phi1, sh) = match disc {
        Discretisation::Euler => (sig_half(s) + k3 * s, sig_half(s)),
        Discretisation::BoundaryLayer => (sig_half_bl(s, eps) + k3 * s, sig_half_bl(s, eps)),
        Discretisation::Implicit => (s_eff.abs().sqrt() * sign + k3 * s, sig_half(s)),
    };
    let phi2 = 0.5 * sign + 1.5 * k3 * sh + k3 * k3 * s;
    LawOut { v: -k1 * phi1 + z, zdot: -k2 * phi2, sign, w_l2: k1 * phi1 - z }
}

/// Integrator value that makes [`vgsta`] (Euler / boundary layer form) return `v0` at `s`.
pub fn vgsta_bumpless_z(s: f64, v0: f64, k1: f64, k3: f64, disc: Discretisation, eps: f64) -> f64 {
    let sh = if disc == Discretisation::BoundaryLayer { sig_half_bl(s, eps) } else { sig_half(s) };
    v0 + k1 * (sh + k3 * s)
}

/// ISM (docs/controller.md#ism-formulation; the thesis's (6.40) is degenerate): s = s_o + z_I,
/// v = −Λ s_o − M |s|^½ sgn s, ż_I = Λ s_o − σ z_I (Ioannou σ-term). Returns the law with
/// `zdot` = ż_I and `sign` the discretised sgn(s) of the adaptive part (6.47).
#[allow(clippy::too_many_arguments)]
pub fn ism(s_o: f64, z_i: f64, lambda: f64, m: f64, sigma: f64, h: f64, disc: Discretisation, eps: f64) -> LawOut {
    let s = s_o + z_i;
    let sign = match disc {
        Discretisation::Euler => sgn(s),
        Discretisation::BoundaryLayer => sat_eps(s, eps),
        // The implicit sign of ṡ = −M|s|^½ sgn s + (…) over one step: s⁺ = 0 when
        // |s| ≤ h M |s|^½, i.e. |s| ≤ (hM)²; a linear selection inside.
        Discretisation::Implicit => {
            let lim = (h * m).powi(2);
            if s.abs() <= lim { s / lim.max(1e-300) } else { sgn(s) }
        }
    };
    // Boundary layer: |s|^½ sgn s → its chord inside the layer (finite slope, see sig_half_bl).
    let sh = if disc == Discretisation::BoundaryLayer { sig_half_bl(s, eps) } else { sig_half(s) };
    let v = -lambda * s_o - m * sh;
    LawOut { v, zdot: lambda * s_o - sigma * z_i, sign, w_l2: m * sh }
}

/// z_I that makes [`ism`] return `v0` at `s_o` (bumpless start).
pub fn ism_bumpless_z(s_o: f64, v0: f64, lambda: f64, m: f64, disc: Discretisation, eps: f64) -> f64 {
    let r = (v0 + lambda * s_o) / m; // = −|s|^½ sgn s (boundary layer: −sig_half_bl(s))
    let s =
        if disc == Discretisation::BoundaryLayer && r.abs() < eps.sqrt() { -r * eps.sqrt() } else { -sgn(r) * r * r };
    s - s_o
}

/// Decoupled PI baseline: v = −Kp s + z, ż = −Ki s.
pub fn pi(s: f64, z: f64, kp: f64, ki: f64) -> LawOut {
    LawOut { v: -kp * s + z, zdot: -ki * s, sign: sgn(s), w_l2: kp * s - z }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// VGSTA gains at ρ = 0 with the values of docs/controller.md#default-gains: k1 = 3.0, k2 ≈ 2.66–2.68.
    #[test]
    fn vgsta_gain_formula() {
        let (k1, k2) = vgsta_gains(0.3, 0.5, 1.4, 0.0, 0.0, 10.0);
        assert!((k1 - 3.032).abs() < 1e-9, "{k1}");
        assert!((k2 - (0.5 + 0.36 + 0.6 * 3.032)).abs() < 1e-9, "{k2}");
        assert!((k2 - 2.66).abs() < 0.03);
        // Growing with ρ2, capped.
        let (k1b, _) = vgsta_gains(0.3, 0.5, 1.4, 0.0, 1.0, 10.0);
        assert!(k1b > k1);
        let (k1c, k2c) = vgsta_gains(0.3, 0.5, 1.4, 0.0, 100.0, 10.0);
        assert_eq!(k1c, 10.0);
        assert!((k2c - (0.86 + 6.0)).abs() < 1e-12);
    }

    /// ṡ = v + d(t) with |ḋ| ≤ L < k2: the STA reaches s = 0 in finite time and stays in an
    /// O(h²) band (continuous-time finite-time convergence, checked with a fine Euler step).
    #[test]
    fn sta_converges_in_finite_time_under_bounded_perturbation() {
        for disc in [Discretisation::Euler, Discretisation::Implicit] {
            let h = 1e-4;
            let (k1, k2) = (3.0, 3.0);
            let (mut s, mut z) = (1.0, 0.0);
            let mut t_reach = None;
            let mut t: f64 = 0.0;
            while t < 8.0 {
                let d = 0.5 * (2.0 * t).sin() + 0.3; // |ḋ| ≤ 1 < k2
                let o = sta(s, z, k1, k2, h, disc, 0.0);
                s += h * (o.v + d);
                z += h * o.zdot;
                t += h;
                if t_reach.is_none() && s.abs() < 1e-4 {
                    t_reach = Some(t);
                }
                if t > 5.0 {
                    assert!(s.abs() < 1e-4, "{disc:?}: |s| = {} at t = {t}", s.abs());
                }
            }
            let tr = t_reach.expect("reached");
            assert!(tr < 4.0, "{disc:?}: reaching time {tr}");
        }
    }

    #[test]
    fn bumpless_initialisation_reproduces_v0() {
        for disc in Discretisation::ALL {
            for &(s, v0) in &[(0.0, 0.7), (0.01, -0.4), (-0.02, 1.3)] {
                let z = sta_bumpless_z(s, v0, 3.0, 3.0, 0.01, disc, 0.02);
                let o = sta(s, z, 3.0, 3.0, 0.01, disc, 0.02);
                assert!((o.v - v0).abs() < 1e-12, "{disc:?} {s} {v0}: {}", o.v);
            }
        }
        for disc in Discretisation::ALL {
            for &(s, v0) in &[(0.01, 0.5), (0.0, 0.05), (-0.3, -2.0)] {
                let z = ism_bumpless_z(s, v0, 3.0, 3.0, disc, 0.02);
                let o = ism(s, z, 3.0, 3.0, 0.05, 0.01, disc, 0.02);
                assert!((o.v - v0).abs() < 1e-12, "{disc:?} {s} {v0}: {}", o.v);
            }
        }
        let z = vgsta_bumpless_z(0.01, 0.5, 3.0, 2.0, Discretisation::BoundaryLayer, 0.02);
        let o = vgsta(0.01, z, 3.0, 2.7, 2.0, 0.01, Discretisation::BoundaryLayer, 0.02);
        assert!((o.v - 0.5).abs() < 1e-12);
    }
}
