//! Set-points: the λ_O^d / x_egr^d map lookup (docs/controller.md#set-point-map), the corrected
//! set-point transform to W_c^d, W_egr^d, p_im^d, p_em^d (docs/controller.md#set-point-transform; thesis
//! §5.4.3, whose OCR has "β ½" for β², drops the exponent −1/μe of p_em^d, and writes p_im^d as
//! an explicit "/k_e" although η_vol depends on p_im), and the τ_f prefilter with derivative
//! feed-forward (docs/controller.md#prefilter).

use airpath::{ActiveFaults, Derived, Inputs, Memory, Modes, Params, State};
use serde::{Deserialize, Serialize};

use crate::model::{ModelConsts, compressor_speed, eta_vol};
#[allow(missing_docs, non_snake_case, clippy::excessive_precision, clippy::approx_constant)]
#[rustfmt::skip]
pub mod table;

/// One node of the generated set-point map: the optimum of docs/controller.md#set-point-map (variant with the
/// reserve u_egr ≤ 40 %, u_vgt ≥ 25 %) and the full-model steady state there.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetpointNode {
    /// λ_O^d [-].
    pub lambda_O: f64,
    /// x_egr^d [-].
    pub x_egr: f64,
    /// Optimal EGR position [%].
    pub u_egr: f64,
    /// Optimal VGT position [%].
    pub u_vgt: f64,
    /// Steady compressor flow [kg/s].
    pub W_c: f64,
    /// Steady p_im [Pa].
    pub p_im: f64,
    /// Steady p_em [Pa].
    pub p_em: f64,
}

/// Bilinear interpolation in the generated table at (n_e, u_δ), clamped to the grid.
///
/// λ_O^d is interpolated as the product λ_O^d·u_δ (∝ the oxygen flow into the cylinders, which
/// is smooth in u_δ), then divided by u_δ: λ^d itself varies like 1/u_δ and a bilinear
/// interpolation of it is poor (docs/controller.md#set-point-map). x_egr^d and the positions are interpolated directly.
pub fn map_lookup(n_e: f64, u_delta: f64) -> SetpointNode {
    let ne = n_e.clamp(table::N_E[0], table::N_E[table::N_E.len() - 1]);
    let ud = u_delta.clamp(table::U_DELTA[0], table::U_DELTA[table::U_DELTA.len() - 1]);
    let (i, fi) = locate(&table::N_E, ne);
    let (j, fj) = locate(&table::U_DELTA, ud);
    let t = &table::TABLE;
    let w = [
        (i, j, (1.0 - fi) * (1.0 - fj)),
        (i + 1, j, fi * (1.0 - fj)),
        (i, j + 1, (1.0 - fi) * fj),
        (i + 1, j + 1, fi * fj),
    ];
    let mut q = 0.0;
    let mut out = SetpointNode { lambda_O: 0.0, x_egr: 0.0, u_egr: 0.0, u_vgt: 0.0, W_c: 0.0, p_im: 0.0, p_em: 0.0 };
    for (a, b, wt) in w {
        let nd = &t[a][b];
        q += wt * nd.lambda_O * table::U_DELTA[b];
        out.x_egr += wt * nd.x_egr;
        out.u_egr += wt * nd.u_egr;
        out.u_vgt += wt * nd.u_vgt;
        out.W_c += wt * nd.W_c;
        out.p_im += wt * nd.p_im;
        out.p_em += wt * nd.p_em;
    }
    out.lambda_O = q / ud;
    out
}

/// Plain bilinear interpolation of λ_O^d (for the generator's comparison of schemes).
pub fn map_lookup_plain_lambda(n_e: f64, u_delta: f64) -> f64 {
    let ne = n_e.clamp(table::N_E[0], table::N_E[table::N_E.len() - 1]);
    let ud = u_delta.clamp(table::U_DELTA[0], table::U_DELTA[table::U_DELTA.len() - 1]);
    let (i, fi) = locate(&table::N_E, ne);
    let (j, fj) = locate(&table::U_DELTA, ud);
    let t = &table::TABLE;
    (1.0 - fi) * (1.0 - fj) * t[i][j].lambda_O
        + fi * (1.0 - fj) * t[i + 1][j].lambda_O
        + (1.0 - fi) * fj * t[i][j + 1].lambda_O
        + fi * fj * t[i + 1][j + 1].lambda_O
}

/// Cell index and fraction of `v` in the ascending grid `g` (v within the grid).
fn locate(g: &[f64], v: f64) -> (usize, f64) {
    let n = g.len();
    let mut i = 0;
    while i + 2 < n && v > g[i + 1] {
        i += 1;
    }
    let f = ((v - g[i]) / (g[i + 1] - g[i])).clamp(0.0, 1.0);
    (i, f)
}

/// Warm start of the iterative parts of the transform (p_im^d Newton, ω_t^d, the p_em^d fixed
/// point and the cylinder-loop memory).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Warm {
    /// Last p_im^d [Pa].
    pub p_im: f64,
    /// Last p_em^d [Pa].
    pub p_em: f64,
    /// Last ω_t^d [rad/s].
    pub omega_t: f64,
    /// Last converged cylinder-loop memory (x_r, T_1).
    pub x_r: f64,
    /// Last T_1 [K].
    pub t_1: f64,
}

impl Default for Warm {
    fn default() -> Self {
        Warm { p_im: 1.6e5, p_em: 1.9e5, omega_t: 8000.0, x_r: 0.03, t_1: 320.0 }
    }
}

/// The controller's targets at one operating point.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Targets {
    /// λ_O^d [-].
    pub lambda_O: f64,
    /// x_egr^d [-].
    pub x_egr: f64,
    /// W_c^d [kg/s].
    pub W_c: f64,
    /// W_egr^d [kg/s].
    pub W_egr: f64,
    /// W_t^d = W_c^d + W_f [kg/s] (steady state).
    pub W_t: f64,
    /// p_im^d [Pa].
    pub p_im: f64,
    /// p_em^d [Pa].
    pub p_em: f64,
    /// η_cmt = η_c η_tm at the set-point [-].
    pub eta_cmt: f64,
    /// T_em at the set-point [K].
    pub T_em: f64,
    /// ω_t at the set-point [rad/s].
    pub omega_t: f64,
}

/// Static evaluator of the set-point transform (holds the plant constants).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    d: Derived,
    c: ModelConsts,
}

impl Transform {
    /// The transform for the plant parameters `p`.
    pub fn new(p: &Params) -> Self {
        Transform { d: Derived::new(p), c: ModelConsts::new(p) }
    }

    /// The plant parameters.
    pub fn params(&self) -> &Params {
        &self.d.params
    }

    /// W_c^d and W_egr^d from (λ^d, x^d) (docs/controller.md#compressor-flow-set-point: β and the root with β²).
    pub fn flows(&self, w_f: f64, lambda: f64, x: f64) -> (f64, f64) {
        let p = &self.d.params;
        let ofs = self.c.of_s;
        let xoc = p.X_Oc;
        let beta = (lambda * ofs - xoc) * (1.0 - x) + ofs * x;
        let w_c = w_f / (2.0 * xoc) * (beta + (beta * beta + 4.0 * lambda * ofs * (1.0 - x) * xoc).sqrt());
        (w_c, x / (1.0 - x) * w_c)
    }

    /// p_im^d solving η_vol(p) p n_e V_d/(120 R_a T_im) = W_c^d + W_egr^d by Newton (docs/controller.md#intake-pressure-set-point).
    pub fn p_im(&self, n_e: f64, w_ei: f64, guess: f64) -> f64 {
        let p = &self.d.params;
        let k = n_e * self.c.ke_k;
        let mut x = if guess > 0.0 { guess } else { w_ei / (k * 0.9) };
        for _ in 0..30 {
            let sq = x.sqrt();
            let g = (p.c_volVec[0] * sq + p.c_volVec[1] * n_e.sqrt() + p.c_volVec[2]) * x * k - w_ei;
            let dg = (1.5 * p.c_volVec[0] * sq + p.c_volVec[1] * n_e.sqrt() + p.c_volVec[2]) * k;
            let dx = g / dg;
            x -= dx;
            x = x.max(0.5 * p.p_amb);
            if dx.abs() < 1e-10 * x {
                break;
            }
        }
        let _ = eta_vol;
        x
    }

    /// p_em^d from the corrected formula (docs/controller.md#exhaust-pressure-set-point) for given η_cmt and T_em.
    pub fn p_em_formula(&self, w_c: f64, w_f: f64, p_im: f64, eta_cmt: f64, t_em: f64, bracket_min: f64) -> f64 {
        let p = &self.d.params;
        let x = p.c_pa * p.T_amb * ((p_im / p.p_amb).powf(self.c.mu_a) - 1.0) * w_c
            / (p.c_pe * eta_cmt * t_em * (w_c + w_f));
        p.p_amb * (1.0 - x).max(bracket_min).powf(-1.0 / self.c.mu_e)
    }

    /// The full transform at (n_e, u_δ) for (λ^d, x^d): η_cmt and T_em are taken at the
    /// set-point (docs/controller.md#set-point-transform): ω_t^d from the compressor map at (W_c^d, p_im^d), T_em^d, η_c, η_tm
    /// from the plant's static evaluation there, and a fixed point on p_em^d. Warm-started;
    /// allocation-free.
    pub fn targets(&self, n_e: f64, u_delta: f64, lambda: f64, x: f64, bracket_min: f64, warm: &mut Warm) -> Targets {
        let p = &self.d.params;
        let w_f = self.c.wf_k * u_delta * n_e;
        let (w_c, w_egr) = self.flows(w_f, lambda, x);
        let p_im = self.p_im(n_e, w_c + w_egr, warm.p_im);
        let omega_t = compressor_speed(p, w_c, p_im, warm.omega_t);
        let modes = Modes { converged_loop: true, ..Modes::default() };
        let u = Inputs { n_e, u_delta, u_egr: 0.0, u_vgt: 50.0 }.saturated();
        let mut m = Memory { x_r: warm.x_r, t_1: warm.t_1 };
        let mut p_em = warm.p_em.max(p_im * 1.01);
        let (mut eta, mut t_em) = (0.4, 750.0);
        for _ in 0..40 {
            let st = State {
                p_im,
                p_em,
                x_oim: p.X_Oc * 0.9,
                x_oem: 0.1,
                omega_t,
                u_egr1: 0.0,
                u_egr2: 0.0,
                u_vgt_act: 50.0,
            };
            let (_, s, mn) = airpath::evaluate_with(&self.d, &modes, &ActiveFaults::NONE, &st, &m, &u, 0.0, 50.0);
            m = mn;
            eta = s.eta_c * s.eta_tm;
            t_em = s.T_em;
            let pn = self.p_em_formula(w_c, w_f, p_im, eta, t_em, bracket_min);
            let done = ((pn - p_em) / p_em).abs() < 1e-11;
            p_em = pn;
            if done {
                break;
            }
        }
        *warm = Warm { p_im, p_em, omega_t, x_r: m.x_r, t_1: m.t_1 };
        Targets {
            lambda_O: lambda,
            x_egr: x,
            W_c: w_c,
            W_egr: w_egr,
            W_t: w_c + w_f,
            p_im,
            p_em,
            eta_cmt: eta,
            T_em: t_em,
            omega_t,
        }
    }
}

/// First-order prefilter (time constant τ_f) of the targets that enter the sliding variables
/// and the VGSTA gains, with the derivative fed forward in N (docs/controller.md#prefilter).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Prefilter {
    /// Filtered W_c^d, p_em^d, p_im^d, W_egr^d, W_t^d.
    pub y: [f64; 5],
    /// Their derivatives (raw − y)/τ_f.
    pub dy: [f64; 5],
}

impl Prefilter {
    /// Starts at `y0` (bumpless: the measured values).
    pub fn new(y0: [f64; 5]) -> Self {
        Prefilter { y: y0, dy: [0.0; 5] }
    }

    /// One sample: exact discretisation of ẏ = (raw − y)/τ_f with raw held over `ts`.
    pub fn update(&mut self, raw: [f64; 5], ts: f64, tau_f: f64) {
        let alpha = 1.0 - (-ts / tau_f).exp();
        for ((y, dy), r) in self.y.iter_mut().zip(self.dy.iter_mut()).zip(raw) {
            *y += alpha * (r - *y);
            *dy = (r - *y) / tau_f;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The corrected W_c^d solves the steady O2 balance quadratic (docs/controller.md#compressor-flow-set-point).
    #[test]
    fn quadratic_root() {
        let tr = Transform::new(&Params::default());
        let (wf, lam, x) = (0.012, 1.8, 0.25);
        let (wc, we) = tr.flows(wf, lam, x);
        let p = Params::default();
        let ofs = p.AFs * p.X_Oc;
        let beta = (lam * ofs - p.X_Oc) * (1.0 - x) + ofs * x;
        let wei = wc + we;
        let q = (1.0 - x) * p.X_Oc * wei * wei - wf * beta * wei - lam * ofs * wf * wf;
        assert!(q.abs() < 1e-14, "{q}");
    }

    #[test]
    fn prefilter_step() {
        let mut f = Prefilter::new([0.0; 5]);
        for _ in 0..30 {
            f.update([1.0; 5], 0.01, 0.3);
        }
        assert!((f.y[0] - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
        assert!((f.dy[0] - (1.0 - f.y[0]) / 0.3).abs() < 1e-12);
    }
}
