//! Normalised MIMO adaptation laws of the fault estimates Δ̂ (docs/controller.md#adaptive-fault-estimation
//! "Fault model and adaptation").
//!
//! Fault model: W_act,i = (1 + Δ_i) W_nom,i(pos_i). The command U_cmd = U/(1 + Δ̂) gives
//! ṡ = v − Φ (Δ̂ − Δ) with Φ = Gn diag(U_cmd), which is not diagonal (an EGR fault enters both
//! s1 and s2). The thesis's diagonal laws (6.13), (6.47) with Ψ in S-space would estimate −aΔ1
//! and −k2Δ2 instead of Δ, with a sign inconsistent with the "−Θ" of (5.28). Per parameter i:
//!
//! Δ̂̇_i = γ_i [Φᵀ w]_i / (φ0² + ‖Φ_:,i‖²), projected on [Δ_min, Δ_max], frozen while actuator i
//! is saturated, with
//! * CESTA (6.13), MIMO: w = K2 sgn(s);
//! * CESTA_L2 (Lyapunov-2, thesis §6.3.1.2, spec CESTA_ALT): w = K1 |s|^½ sgn s − z;
//! * ISMA (6.47), scaled: w = M |s|^½ sgn s (docs/controller.md#ism-adaptation-weight).

/// One sample of the normalised gradient law (Euler, step `h`).
#[allow(clippy::too_many_arguments)]
pub fn adapt(
    delta: &mut [f64; 2],
    phi: &[[f64; 2]; 2],
    w: [f64; 2],
    gamma: [f64; 2],
    phi0: f64,
    h: f64,
    frozen: [bool; 2],
    lo: f64,
    hi: f64,
) {
    for i in 0..2 {
        if frozen[i] {
            continue;
        }
        let num = phi[0][i] * w[0] + phi[1][i] * w[1];
        let den = phi0 * phi0 + phi[0][i] * phi[0][i] + phi[1][i] * phi[1][i];
        delta[i] = (delta[i] + h * gamma[i] * num / den).clamp(lo, hi);
    }
}

/// Φ = Gn diag(U_cmd).
pub fn regressor(g: &[[f64; 2]; 2], u_cmd: [f64; 2]) -> [[f64; 2]; 2] {
    [[g[0][0] * u_cmd[0], g[0][1] * u_cmd[1]], [g[1][0] * u_cmd[0], g[1][1] * u_cmd[1]]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Discretisation;
    use crate::sta::{sig_half, sta};

    /// Toy plant ṡ = N + G (1 + Δ) U_cmd with the controller's decoupling, STA and the
    /// Lyapunov-2 law: Δ̂ converges to an injected constant fault (both channels).
    #[test]
    fn estimate_converges_to_injected_fault() {
        let g = [[-170.0, 190.0], [-107.0, -107.0]];
        let n = [-39.0, 32.1]; // steady flows U ≈ (0.05, 0.25) kg/s
        let truth = [0.15, -0.1];
        let (mut s, mut z, mut d) = ([0.0f64; 2], [0.0f64; 2], [0.0f64; 2]);
        let h = 1e-3;
        for _ in 0..60_000 {
            let mut v = [0.0; 2];
            let mut w = [0.0; 2];
            for i in 0..2 {
                let o = sta(s[i], z[i], 3.0, 3.0, h, Discretisation::Euler, 0.0);
                v[i] = o.v;
                w[i] = 3.0 * sig_half(s[i]) - z[i];
                z[i] += h * o.zdot;
            }
            // U = G⁻¹ (v − N)
            let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
            let r = [v[0] - n[0], v[1] - n[1]];
            let u = [(g[1][1] * r[0] - g[0][1] * r[1]) / det, (-g[1][0] * r[0] + g[0][0] * r[1]) / det];
            // Plant flows chosen so that U_cmd stays O(0.1) kg/s.
            let ucmd = [u[0] / (1.0 + d[0]), u[1] / (1.0 + d[1])];
            let act = [(1.0 + truth[0]) * ucmd[0], (1.0 + truth[1]) * ucmd[1]];
            for i in 0..2 {
                s[i] += h * (n[i] + g[i][0] * act[0] + g[i][1] * act[1]);
            }
            let phi = regressor(&g, ucmd);
            adapt(&mut d, &phi, w, [1.0, 1.0], 10.0, h, [false, false], -0.8, 3.0);
        }
        assert!((d[0] - truth[0]).abs() < 0.01 * 0.15 + 1e-3, "{d:?}");
        assert!((d[1] - truth[1]).abs() < 0.01 * 0.1 + 1e-3, "{d:?}");
    }

    #[test]
    fn projection_and_freeze() {
        let phi = [[1.0, 1.0], [1.0, 1.0]];
        let mut d = [2.9, 0.0];
        adapt(&mut d, &phi, [1e6, 1e6], [1.0, 1.0], 1.0, 1.0, [false, true], -0.8, 3.0);
        assert_eq!(d, [3.0, 0.0]);
    }
}
