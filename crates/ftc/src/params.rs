//! Controller parameters: every gain, threshold and option, with the working values of spec
//! `controller.md` §4 (normalised units: s1 = ΔW_c / 0.1 kg/s, s2 = Δp_em / 1 bar) as defaults.

use serde::{Deserialize, Serialize};

/// Control algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[allow(non_camel_case_types, clippy::upper_case_acronyms)]
pub enum Algorithm {
    /// Super-twisting (thesis 5.1–5.2, §5.4).
    STA,
    /// Variable-gain STA (thesis 5.15–5.24, §5.5).
    VGSTA,
    /// Certainty-equivalence STA with the sign-integral law (thesis 6.9–6.13, MIMO form of spec §1).
    CESTA,
    /// CESTA with the Lyapunov-2 law (thesis §6.3.1.2, the spec's CESTA_ALT).
    CESTA_L2,
    /// Integral sliding mode (spec §1 "ISM": the thesis's (6.40) is degenerate).
    ISM,
    /// ISM with adaptive part (thesis 6.44–6.47, spec ISMA).
    ISM_ADAPTIVE,
    /// Decoupled PI baseline on the same outputs (through the same model decoupling).
    PI,
}

impl Algorithm {
    /// All algorithms in FMI enumeration order (value = index + 1).
    pub const ALL: [Algorithm; 7] = [
        Algorithm::STA,
        Algorithm::VGSTA,
        Algorithm::CESTA,
        Algorithm::CESTA_L2,
        Algorithm::ISM,
        Algorithm::ISM_ADAPTIVE,
        Algorithm::PI,
    ];

    /// The name (as in the FMI enumeration).
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::STA => "STA",
            Algorithm::VGSTA => "VGSTA",
            Algorithm::CESTA => "CESTA",
            Algorithm::CESTA_L2 => "CESTA_L2",
            Algorithm::ISM => "ISM",
            Algorithm::ISM_ADAPTIVE => "ISM_ADAPTIVE",
            Algorithm::PI => "PI",
        }
    }

    /// Whether the algorithm has an adaptive fault estimate Δ̂.
    pub fn adaptive(self) -> bool {
        matches!(self, Algorithm::CESTA | Algorithm::CESTA_L2 | Algorithm::ISM_ADAPTIVE)
    }
}

/// Discretisation of the discontinuous terms at the sample period.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[allow(clippy::upper_case_acronyms)]
pub enum Discretisation {
    /// Explicit Euler with sign(s).
    Euler,
    /// sign(s) replaced by sat(s/ε) (spec §6).
    BoundaryLayer,
    /// Implicit (Brogliato–Polyakov–Efimov) discretisation of the STA (spec §6).
    Implicit,
}

impl Discretisation {
    /// All variants in FMI enumeration order.
    pub const ALL: [Discretisation; 3] =
        [Discretisation::Euler, Discretisation::BoundaryLayer, Discretisation::Implicit];
}

/// Source of the λ_O / x_egr set-points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SetpointSource {
    /// The generated map (spec §3).
    Map,
    /// The inputs `lambda_O_ref_in`, `x_egr_ref_in`.
    Inputs,
}

/// Every gain, threshold and option of the controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Control algorithm.
    pub algorithm: Algorithm,
    /// Discretisation of the sliding-mode terms.
    pub discretisation: Discretisation,
    /// Set-point source.
    pub setpoint_source: SetpointSource,
    /// Sample period Ts [s].
    pub sample_period: f64,
    /// Boundary-layer width ε (normalised units).
    pub eps_bl: f64,
    /// Reduced-model turbo time constant τ [s] (spec §2: constant 0.08 s).
    pub tau: f64,
    /// Set-point prefilter time constant τ_f [s].
    pub tau_f: f64,
    /// Normalisation of s1 [kg/s].
    pub w_scale: f64,
    /// Normalisation of s2 [Pa].
    pub p_scale: f64,
    /// STA gains k1 per channel (s1, s2) [normalised^½/s].
    pub sta_k1: [f64; 2],
    /// STA gains k2 per channel [normalised/s²].
    pub sta_k2: [f64; 2],
    /// STA gains k1 of CESTA / CESTA_L2. Inside the boundary layer k1/√ε is the proportional gain
    /// of the (linear) law: 3.6, above the STA's 3, damps the loop so that the EGR command moves
    /// less than the STA's (total variation) on the thesis scenarios (`examples/closed_loop.rs`).
    pub cesta_k1: [f64; 2],
    /// STA gains k2 of CESTA / CESTA_L2 (also the K2 of the (6.13) law).
    pub cesta_k2: [f64; 2],
    /// VGSTA ε.
    pub vg_eps: f64,
    /// VGSTA β.
    pub vg_beta: f64,
    /// VGSTA δ.
    pub vg_delta: f64,
    /// VGSTA k3 (linear term).
    pub vg_k3: f64,
    /// VGSTA fault bounds Δ̄ (EGR, VGT) used in ρ2.
    pub vg_delta_bar: [f64; 2],
    /// Cap of the VGSTA k1.
    pub vg_k1_max: f64,
    /// ISM Λ [1/s].
    pub ism_lambda: f64,
    /// ISM M.
    pub ism_m: f64,
    /// M of ISM_ADAPTIVE.
    pub isma_m: f64,
    /// ISM σ (Ioannou leakage of the integral) [1/s].
    pub ism_sigma: f64,
    /// PI proportional gain [1/s].
    pub pi_kp: [f64; 2],
    /// PI integral gain [1/s²].
    pub pi_ki: [f64; 2],
    /// Adaptation gains γ (EGR, VGT) [1/s].
    pub gamma: [f64; 2],
    /// Regressor normalisation φ0.
    pub phi0: f64,
    /// Projection: lower bound of Δ̂.
    pub delta_min: f64,
    /// Projection: upper bound of Δ̂.
    pub delta_max: f64,
    /// Detection thresholds |Δ̂| (EGR, VGT).
    pub fdi_threshold: [f64; 2],
    /// Hold time of the detection [s].
    pub fdi_hold: f64,
    /// Detection gated for this long after a set-point step [s].
    pub fdi_gate: f64,
    /// Leak detection threshold on leak_hat_egr [kg/s].
    pub leak_threshold: f64,
    /// Forgetting window of the leak regression [s].
    pub leak_window: f64,
    /// Ridge weight of the additive leak in the regression (larger: data must show more clearly
    /// that the excess flow does not scale with the valve flow before it is called a leak).
    pub leak_ridge: f64,
    /// The leak hypothesis needs the regression's multiplicative part |Δ_ls| ≤ this.
    pub leak_delta_max: f64,
    /// Prediction error of the leak regression that restarts it (fault onset) [kg/s].
    pub leak_reset: f64,
    /// Lower EGR limit [%].
    pub u_egr_min: f64,
    /// Upper EGR limit [%] (f_egr is flat above 80.06 %, spec §1).
    pub u_egr_max: f64,
    /// Lower VGT limit [%].
    pub u_vgt_min: f64,
    /// Upper VGT limit [%].
    pub u_vgt_max: f64,
    /// Bumpless start EGR position [%].
    pub u_egr_start: f64,
    /// Bumpless start VGT position [%].
    pub u_vgt_start: f64,
    /// Lower clamp of the p_em^d bracket (spec §1: 0.05).
    pub pem_bracket_min: f64,
    /// A change of n_e larger than this in one sample is a set-point step [rpm].
    pub step_n_e: f64,
    /// A change of u_δ larger than this in one sample is a set-point step [mg/cycle].
    pub step_u_delta: f64,
    /// A relative change of the raw W_c^d or p_em^d larger than this in one sample is a step.
    pub step_rel: f64,
    /// Time constant of the first-order filter of n_e and u_δ in the reduced-model drift N
    /// (0 = unfiltered) [s]. Smooths the one-sample command spikes at operating-point steps.
    pub tau_op: f64,
    /// Saturation hysteresis: a saturated actuator leaves the saturated (reallocated) mode only
    /// when its unconstrained demand is this far inside the range [%].
    pub sat_hyst: f64,
    /// Slew-rate limit of the EGR command (0 = off) [%/s]. A rate-limited sample counts as
    /// saturated in the limited direction for the anti-windup.
    pub rate_egr: f64,
    /// Slew-rate limit of the VGT command (0 = off) [%/s].
    pub rate_vgt: f64,
    /// While an actuator is saturated: freeze its estimate and drop its (unserved) row from the
    /// adaptation, and freeze both estimates during set-point transients
    /// (`controller::saturated_adaptation`); false: each estimate freezes with its actuator.
    pub freeze_all: bool,
    /// Smoke limit: the lowest oxygen/fuel ratio λ_O the fuel limit `u_delta_max` allows [-].
    pub lambda_min: f64,
    /// Detection is also gated (for `fdi_gate` after) while the prefiltered W_c^d or p_em^d
    /// differs from its raw target by more than this relative amount (ramps, start-up) [-].
    pub fdi_gate_rel: f64,
    /// Bound of the start-up ṡ that the bumpless integrator initialisation reproduces
    /// (normalised units/s): the model's ṡ of the start positions is kept up to this (a plant
    /// at rest at those positions shows only the model error), beyond it the start positions
    /// are taken as not the plant's and the law starts nearer the model's own command.
    pub bumpless_v_max: f64,
    /// Diagnosis (docs/diagnosis.md): residual filter time constant [s].
    pub diag_tau: f64,
    /// Diagnosis: CUSUM drift ν per residual (r_comp, r_turbo, r_turbo_map, r_egr, r_vgt) [kg/s].
    pub diag_drift: [f64; 5],
    /// Diagnosis: CUSUM threshold H per residual [kg/s·s].
    pub diag_alarm: [f64; 5],
    /// Diagnosis: noise level of the EGR and VGT path residuals in the parametric tests [kg/s].
    pub diag_fit_sigma: [f64; 2],
    /// Diagnosis: fault tolerance on (an isolated sensor bias is removed from the measurement,
    /// the virtual sensor; a stuck valve is no longer commanded).
    pub diag_ftc: bool,
}

impl Default for Params {
    /// The working gains of spec §4 with the recommended design of spec §6.
    fn default() -> Self {
        Params {
            algorithm: Algorithm::CESTA_L2,
            discretisation: Discretisation::BoundaryLayer,
            setpoint_source: SetpointSource::Map,
            sample_period: 0.01,
            eps_bl: 0.05,
            tau: 0.08,
            tau_f: 0.3,
            w_scale: 0.1,
            p_scale: 1e5,
            sta_k1: [3.0, 3.0],
            sta_k2: [3.0, 3.0],
            cesta_k1: [3.6, 3.6],
            cesta_k2: [2.8, 2.8],
            vg_eps: 0.3,
            vg_beta: 0.5,
            vg_delta: 1.4,
            vg_k3: 2.0,
            vg_delta_bar: [0.2, 0.1],
            vg_k1_max: 10.0,
            ism_lambda: 3.0,
            ism_m: 3.0,
            isma_m: 2.75,
            ism_sigma: 0.05,
            pi_kp: [3.0, 3.0],
            pi_ki: [3.0, 3.0],
            gamma: [0.7, 0.7],
            phi0: 10.0,
            delta_min: -0.8,
            delta_max: 3.0,
            fdi_threshold: [0.05, 0.08],
            fdi_hold: 0.5,
            fdi_gate: 2.0,
            leak_threshold: 0.01,
            leak_window: 10.0,
            leak_ridge: 100.0,
            leak_delta_max: 0.5,
            leak_reset: 0.008,
            u_egr_min: 0.0,
            u_egr_max: 80.0,
            u_vgt_min: 20.0,
            u_vgt_max: 100.0,
            u_egr_start: 40.0,
            u_vgt_start: 25.0,
            pem_bracket_min: 0.05,
            step_n_e: 5.0,
            step_u_delta: 2.0,
            step_rel: 0.01,
            tau_op: 0.1,
            sat_hyst: 0.0,
            rate_egr: 200.0,
            rate_vgt: 100.0,
            freeze_all: true,
            lambda_min: 1.2,
            fdi_gate_rel: 0.02,
            bumpless_v_max: 0.5,
            diag_tau: crate::diagnosis::Tuning::DEFAULT.tau,
            diag_drift: crate::diagnosis::Tuning::DEFAULT.drift,
            diag_alarm: crate::diagnosis::Tuning::DEFAULT.alarm,
            diag_fit_sigma: crate::diagnosis::Tuning::DEFAULT.fit_sigma,
            diag_ftc: true,
        }
    }
}

/// Declared physical range `[min, max]` of a Real parameter (both inclusive, as FMI's
/// `min`/`max`): the variable table of `fmu.rs` puts them into modelDescription.xml and
/// [`Params::validate`] enforces them for every path (fmi2SetReal, FMU states, Rust callers).
pub type Range = (f64, f64);

/// The declared ranges of the Real parameters. Gains and scales span about 10⁻³…10³ times
/// their working value (spec `controller.md` §4); physical limits where the quantity has one.
pub mod range {
    use super::Range;
    /// Ts: 0.1 ms (10 kHz, beyond any engine ECU; keeps the EGR replica history below
    /// [`crate::fdi::HIST_MAX`] and one doStep bounded) … 100 ms.
    pub const SAMPLE_PERIOD: Range = (1e-4, 0.1);
    /// Boundary-layer width ε (normalised units; working value 0.05).
    pub const EPS_BL: Range = (1e-5, 10.0);
    /// Reduced-model turbo time constant τ [s] (0.08).
    pub const TAU: Range = (1e-3, 10.0);
    /// Prefilter time constant τ_f [s] (0.3).
    pub const TAU_F: Range = (1e-3, 100.0);
    /// W_c normalisation [kg/s] (0.1).
    pub const W_SCALE: Range = (1e-4, 100.0);
    /// p_em normalisation [Pa] (1e5).
    pub const P_SCALE: Range = (100.0, 1e8);
    /// Sliding-mode gains k1, k2, ISM Λ and M, VGSTA δ (≈ 3).
    pub const GAIN: Range = (1e-3, 1e3);
    /// Gains that may be switched off: VGSTA k3, PI, adaptation γ.
    pub const GAIN0: Range = (0.0, 1e3);
    /// VGSTA ε, β (0.3, 0.5).
    pub const VG_EPS_BETA: Range = (1e-3, 100.0);
    /// VGSTA fault bounds Δ̄ (0.2, 0.1).
    pub const VG_DELTA_BAR: Range = (0.0, 10.0);
    /// Cap of the VGSTA k1 (10).
    pub const VG_K1_MAX: Range = (1e-3, 1e4);
    /// ISM σ [1/s] (0.05).
    pub const ISM_SIGMA: Range = (0.0, 100.0);
    /// Regressor normalisation φ0 (10).
    pub const PHI0: Range = (1e-3, 1e4);
    /// Projection lower bound of Δ̂: 1 + Δ̂ ≥ 0.01 (−0.8).
    pub const DELTA_MIN: Range = (-0.99, 0.0);
    /// Projection upper bound of Δ̂ (3).
    pub const DELTA_MAX: Range = (0.0, 10.0);
    /// Detection thresholds on |Δ̂| (0.05, 0.08).
    pub const FDI_THRESHOLD: Range = (1e-4, 10.0);
    /// Hold and gate times [s] (0.5, 2).
    pub const HOLD: Range = (0.0, 3600.0);
    /// Leak detection threshold [kg/s] (0.01).
    pub const LEAK_THRESHOLD: Range = (1e-5, 1.0);
    /// Forgetting window of the leak regression [s] (10).
    pub const LEAK_WINDOW: Range = (1e-2, 1e4);
    /// Ridge weight of the leak (100).
    pub const LEAK_RIDGE: Range = (0.0, 1e8);
    /// |Δ_ls| bound of the leak hypothesis (0.5).
    pub const LEAK_DELTA_MAX: Range = (1e-3, 100.0);
    /// Restart threshold of the leak regression [kg/s] (0.008).
    pub const LEAK_RESET: Range = (1e-5, 10.0);
    /// EGR command limits and start position [%].
    pub const U_EGR: Range = (0.0, 100.0);
    /// VGT command limits and start position [%] (the plant's f_vgt is defined from 20 %).
    pub const U_VGT: Range = (20.0, 100.0);
    /// Lower clamp of the p_em^d bracket (0.05).
    pub const PEM_BRACKET_MIN: Range = (1e-3, 0.99);
    /// n_e step detection [rpm] (5).
    pub const STEP_N_E: Range = (1e-3, 1e4);
    /// u_δ step detection [mg/cycle] (2).
    pub const STEP_U_DELTA: Range = (1e-3, 1e3);
    /// Relative set-point step detection (0.01).
    pub const STEP_REL: Range = (1e-6, 10.0);
    /// n_e / u_δ filter time constant [s] (0.1; 0 = off).
    pub const TAU_OP: Range = (0.0, 100.0);
    /// Saturation hysteresis [%] (0).
    pub const SAT_HYST: Range = (0.0, 100.0);
    /// Slew-rate limits [%/s] (200, 100; 0 = off).
    pub const RATE: Range = (0.0, 1e6);
    /// Smoke limit λ_O,min [-] (1.2): at least stoichiometric (1), at most 5 (a fuel limit
    /// above that would cut the fuel of every ordinary operating point).
    pub const LAMBDA_MIN: Range = (1.0, 5.0);
    /// Relative prefilter lag that gates the detection [-] (0.02).
    pub const FDI_GATE_REL: Range = (1e-4, 10.0);
    /// Bound of the reproduced start-up ṡ [normalised/s] (0.5).
    pub const BUMPLESS_V_MAX: Range = (1e-3, 1e3);
    /// Diagnosis residual filter time constant [s] (0.2): at least two samples of 10 ms,
    /// at most what still meets a 2 s detection.
    pub const DIAG_TAU: Range = (0.02, 2.0);
    /// Diagnosis CUSUM drift and threshold [kg/s, kg/s·s] (≈ 10⁻³).
    pub const DIAG_DRIFT: Range = (1e-6, 1.0);
    /// Diagnosis fit noise level [kg/s] (≈ 10⁻³).
    pub const DIAG_FIT_SIGMA: Range = (1e-6, 1.0);
}

/// `v` within `r`, finite and not subnormal (a subnormal value is 0 in all but name and
/// overflows every division by it).
fn in_range(name: &str, v: f64, r: Range) -> Result<(), String> {
    if v.is_finite() && (v == 0.0 || v.is_normal()) && v >= r.0 && v <= r.1 {
        Ok(())
    } else {
        Err(format!("{name} must be in [{}, {}] (finite, not subnormal), got {v}", r.0, r.1))
    }
}

impl Params {
    /// The diagnosis tuning of these parameters.
    pub fn diag_tuning(&self) -> crate::diagnosis::Tuning {
        crate::diagnosis::Tuning {
            tau: self.diag_tau,
            drift: self.diag_drift,
            alarm: self.diag_alarm,
            fit_sigma: self.diag_fit_sigma,
            ..crate::diagnosis::Tuning::DEFAULT
        }
    }

    /// Checks every value against its declared range ([`range`]) and the relations between
    /// them; `Err` names the first invalid parameter.
    pub fn validate(&self) -> Result<(), String> {
        use range::*;
        let ch = in_range;
        ch("sample_period", self.sample_period, SAMPLE_PERIOD)?;
        ch("eps_bl", self.eps_bl, EPS_BL)?;
        ch("tau", self.tau, TAU)?;
        ch("tau_f", self.tau_f, TAU_F)?;
        ch("w_scale", self.w_scale, W_SCALE)?;
        ch("p_scale", self.p_scale, P_SCALE)?;
        for i in 0..2 {
            ch("sta_k1", self.sta_k1[i], GAIN)?;
            ch("sta_k2", self.sta_k2[i], GAIN)?;
            ch("cesta_k1", self.cesta_k1[i], GAIN)?;
            ch("cesta_k2", self.cesta_k2[i], GAIN)?;
            ch("vg_delta_bar", self.vg_delta_bar[i], VG_DELTA_BAR)?;
            ch("pi_kp", self.pi_kp[i], GAIN0)?;
            ch("pi_ki", self.pi_ki[i], GAIN0)?;
            ch("gamma", self.gamma[i], GAIN0)?;
            ch("fdi_threshold", self.fdi_threshold[i], FDI_THRESHOLD)?;
        }
        ch("vg_eps", self.vg_eps, VG_EPS_BETA)?;
        ch("vg_beta", self.vg_beta, VG_EPS_BETA)?;
        ch("vg_delta", self.vg_delta, GAIN)?;
        ch("vg_k3", self.vg_k3, GAIN0)?;
        ch("vg_k1_max", self.vg_k1_max, VG_K1_MAX)?;
        ch("ism_lambda", self.ism_lambda, GAIN)?;
        ch("ism_m", self.ism_m, GAIN)?;
        ch("isma_m", self.isma_m, GAIN)?;
        ch("ism_sigma", self.ism_sigma, ISM_SIGMA)?;
        ch("phi0", self.phi0, PHI0)?;
        ch("delta_min", self.delta_min, DELTA_MIN)?;
        ch("delta_max", self.delta_max, DELTA_MAX)?;
        ch("fdi_hold", self.fdi_hold, HOLD)?;
        ch("fdi_gate", self.fdi_gate, HOLD)?;
        ch("leak_threshold", self.leak_threshold, LEAK_THRESHOLD)?;
        ch("leak_window", self.leak_window, LEAK_WINDOW)?;
        ch("leak_ridge", self.leak_ridge, LEAK_RIDGE)?;
        ch("leak_delta_max", self.leak_delta_max, LEAK_DELTA_MAX)?;
        ch("leak_reset", self.leak_reset, LEAK_RESET)?;
        ch("u_egr_min", self.u_egr_min, U_EGR)?;
        ch("u_egr_max", self.u_egr_max, U_EGR)?;
        ch("u_vgt_min", self.u_vgt_min, U_VGT)?;
        ch("u_vgt_max", self.u_vgt_max, U_VGT)?;
        ch("u_egr_start", self.u_egr_start, U_EGR)?;
        ch("u_vgt_start", self.u_vgt_start, U_VGT)?;
        if self.u_egr_min >= self.u_egr_max {
            return Err(format!(
                "EGR limits must satisfy 0 <= u_egr_min < u_egr_max <= 100, got [{}, {}]",
                self.u_egr_min, self.u_egr_max
            ));
        }
        if self.u_vgt_min >= self.u_vgt_max {
            return Err(format!(
                "VGT limits must satisfy 20 <= u_vgt_min < u_vgt_max <= 100, got [{}, {}]",
                self.u_vgt_min, self.u_vgt_max
            ));
        }
        if !(self.u_egr_min..=self.u_egr_max).contains(&self.u_egr_start) {
            return Err(format!(
                "u_egr_start must be in [{}, {}], got {}",
                self.u_egr_min, self.u_egr_max, self.u_egr_start
            ));
        }
        if !(self.u_vgt_min..=self.u_vgt_max).contains(&self.u_vgt_start) {
            return Err(format!(
                "u_vgt_start must be in [{}, {}], got {}",
                self.u_vgt_min, self.u_vgt_max, self.u_vgt_start
            ));
        }
        ch("pem_bracket_min", self.pem_bracket_min, PEM_BRACKET_MIN)?;
        ch("step_n_e", self.step_n_e, STEP_N_E)?;
        ch("step_u_delta", self.step_u_delta, STEP_U_DELTA)?;
        ch("step_rel", self.step_rel, STEP_REL)?;
        ch("tau_op", self.tau_op, TAU_OP)?;
        ch("sat_hyst", self.sat_hyst, SAT_HYST)?;
        ch("rate_egr", self.rate_egr, RATE)?;
        ch("rate_vgt", self.rate_vgt, RATE)?;
        ch("lambda_min", self.lambda_min, LAMBDA_MIN)?;
        ch("fdi_gate_rel", self.fdi_gate_rel, FDI_GATE_REL)?;
        ch("bumpless_v_max", self.bumpless_v_max, BUMPLESS_V_MAX)?;
        ch("diag_tau", self.diag_tau, DIAG_TAU)?;
        for i in 0..5 {
            ch("diag_drift", self.diag_drift[i], DIAG_DRIFT)?;
            ch("diag_alarm", self.diag_alarm[i], DIAG_DRIFT)?;
        }
        for i in 0..2 {
            ch("diag_fit_sigma", self.diag_fit_sigma[i], DIAG_FIT_SIGMA)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_serde_round_trips() {
        let p = Params::default();
        p.validate().unwrap();
        let back: Params = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
        let mut bad = p.clone();
        bad.sta_k1[0] = -1.0;
        assert!(bad.validate().unwrap_err().contains("sta_k1"));
        let mut bad = p;
        bad.u_egr_start = 90.0;
        assert!(bad.validate().unwrap_err().contains("u_egr_start"));
    }
}
