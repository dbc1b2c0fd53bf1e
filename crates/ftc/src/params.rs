//! Controller parameters: every gain, threshold and option, with the working values of
//! docs/controller.md#default-gains (normalised units: s1 = ΔW_c / 0.1 kg/s, s2 = Δp_em / 1 bar) as defaults.

use serde::{Deserialize, Serialize};

fmi2::enumeration! {
    /// Control algorithm.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
    pub enum Algorithm: "Algorithm" {
        STA = "STA", "Super-twisting algorithm (thesis 5.1-5.2, docs/controller.md#sta)";
        VGSTA = "VGSTA", "Variable-gain STA (thesis 5.15-5.24)";
        CESTA = "CESTA", "Certainty-equivalence STA with the sign-integral adaptation law (thesis 6.13, MIMO normalised form)";
        CESTA_L2 = "CESTA_L2", "CESTA with the Lyapunov-2 adaptation law (thesis 6.3.1.2, docs/controller.md#cesta_l2)";
        ISM = "ISM", "Integral sliding mode (docs/controller.md#ism-formulation: the thesis (6.40) is degenerate)";
        ISM_ADAPTIVE = "ISM_ADAPTIVE", "ISM with the adaptive part (thesis 6.44-6.47, docs/controller.md#ism_adaptive)";
        PI = "PI", "Decoupled PI baseline on the same W_c / p_em outputs";
    }
}

impl Algorithm {
    /// Whether the algorithm has an adaptive fault estimate Δ̂.
    pub fn adaptive(self) -> bool {
        matches!(self, Algorithm::CESTA | Algorithm::CESTA_L2 | Algorithm::ISM_ADAPTIVE)
    }
}

fmi2::enumeration! {
    /// Discretisation of the discontinuous terms at the sample period.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    #[allow(clippy::upper_case_acronyms)]
    pub enum Discretisation: "Discretisation" {
        Euler = "EULER", "Explicit Euler with sign(s)";
        BoundaryLayer = "BOUNDARY_LAYER", "sign(s) replaced by sat(s/eps_bl)";
        Implicit = "IMPLICIT", "Implicit (Brogliato-Polyakov-Efimov) discretisation of the STA";
    }
}

fmi2::enumeration! {
    /// Source of the λ_O / x_egr set-points.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub enum SetpointSource: "SetpointSource" {
        Map = "MAP", "lambda_O / x_egr set-points from the generated map (docs/controller.md#set-point-map)";
        Inputs = "INPUTS", "lambda_O / x_egr set-points from the inputs lambda_O_ref_in, x_egr_ref_in";
    }
}

fmi2::parameters! {
    /// Every gain, threshold and option of the controller, each declared once here (field,
    /// default, description, range, FMU variable rows; `docs/fmi-design.md#declaring-variables`).
    /// The defaults are the working values of docs/controller.md#default-gains.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    pub struct Params {
        algorithm: Algorithm = Algorithm::CESTA_L2, "Control algorithm" =>
            enumeration 300 "algorithm" [algorithm] (362 "algorithm_code") "";
        discretisation: Discretisation = Discretisation::BoundaryLayer, "Discretisation of the sliding-mode terms (docs/controller.md#discretisation)" =>
            enumeration 302 "discretisation" [discretisation] (363 "discretisation_code") "";
        setpoint_source: SetpointSource = SetpointSource::Map, "Source of the lambda_O / x_egr set-points" =>
            enumeration 303 "setpoint_source" [setpoint_source] (364 "setpoint_source_code") "";
        sample_period: f64 = 0.01, "Controller sample period Ts (own sample clock t_k = t0 + k Ts), in [1e-4, 0.1] s" =>
            real 301 "sample_period" [sample_period] (Some("s"), range::SAMPLE_PERIOD) "";
        eps_bl: f64 = 0.05, "Boundary-layer width eps in normalised units (sign(s) -> sat(s/eps))" =>
            real 304 "eps_bl" [eps_bl] (None, range::EPS_BL) "";
        tau: f64 = 0.08, "Reduced-model turbo time constant tau (constant 0.08 s, docs/controller.md#reduced-model)" =>
            real 305 "tau" [tau] (Some("s"), range::TAU) "";
        tau_f: f64 = 0.3, "Set-point prefilter time constant (derivative fed forward)" =>
            real 306 "tau_f" [tau_f] (Some("s"), range::TAU_F) "";
        w_scale: f64 = 0.1, "Normalisation of s1 = (W_c - W_c_ref)/w_scale" =>
            real 307 "w_scale" [w_scale] (Some("kg/s"), range::W_SCALE) "";
        p_scale: f64 = 1e5, "Normalisation of s2 = (p_em - p_em_ref)/p_scale" =>
            real 308 "p_scale" [p_scale] (Some("Pa"), range::P_SCALE) "";
        sta_k1: [f64; 2] = [3.0, 3.0], "STA/CESTA gain k1 of the" =>
            real 309 "sta_k1[1]" [sta_k1[0]] (None, range::GAIN) " W_c channel (normalised)",
            real 310 "sta_k1[2]" [sta_k1[1]] (None, range::GAIN) " p_em channel";
        sta_k2: [f64; 2] = [3.0, 3.0], "STA/CESTA gain k2 of the" =>
            real 311 "sta_k2[1]" [sta_k2[0]] (None, range::GAIN) " W_c channel",
            real 312 "sta_k2[2]" [sta_k2[1]] (None, range::GAIN) " p_em channel";
        /// STA gains k1 of CESTA / CESTA_L2. Inside the boundary layer k1/√ε is the proportional gain
        /// of the (linear) law: 3.6, above the STA's 3, damps the loop so that the EGR command moves
        /// less than the STA's (total variation) on the thesis scenarios (`examples/closed_loop.rs`).
        cesta_k1: [f64; 2] = [3.6, 3.6], "STA gain k1 of CESTA / CESTA_L2" =>
            real 355 "cesta_k1[1]" [cesta_k1[0]] (None, range::GAIN) ", W_c channel",
            real 356 "cesta_k1[2]" [cesta_k1[1]] (None, range::GAIN) ", p_em channel";
        cesta_k2: [f64; 2] = [2.8, 2.8], "STA gain k2 of CESTA / CESTA_L2" =>
            real 357 "cesta_k2[1]" [cesta_k2[0]] (None, range::GAIN) " (and K2 of the 6.13 law), W_c channel",
            real 358 "cesta_k2[2]" [cesta_k2[1]] (None, range::GAIN) ", p_em channel";
        vg_eps: f64 = 0.3, "VGSTA epsilon (thesis 5.23)" =>
            real 313 "vg_eps" [vg_eps] (None, range::VG_EPS_BETA) "";
        vg_beta: f64 = 0.5, "VGSTA beta (thesis 5.23)" =>
            real 314 "vg_beta" [vg_beta] (None, range::VG_EPS_BETA) "";
        vg_delta: f64 = 1.4, "VGSTA delta (thesis 5.23)" =>
            real 315 "vg_delta" [vg_delta] (None, range::GAIN) "";
        vg_k3: f64 = 2.0, "VGSTA linear gain k3 (thesis 5.16)" =>
            real 316 "vg_k3" [vg_k3] (None, range::GAIN0) "";
        vg_delta_bar: [f64; 2] = [0.2, 0.1], "VGSTA" =>
            real 317 "vg_delta_bar[1]" [vg_delta_bar[0]] (None, range::VG_DELTA_BAR) " EGR fault bound in rho2",
            real 318 "vg_delta_bar[2]" [vg_delta_bar[1]] (None, range::VG_DELTA_BAR) " VGT fault bound in rho2";
        vg_k1_max: f64 = 10.0, "Cap of the VGSTA gain k1" =>
            real 319 "vg_k1_max" [vg_k1_max] (None, range::VG_K1_MAX) "";
        ism_lambda: f64 = 3.0, "ISM Lambda" =>
            real 320 "ism_lambda" [ism_lambda] (Some("1/s"), range::GAIN) "";
        ism_m: f64 = 3.0, "ISM M" =>
            real 321 "ism_m" [ism_m] (None, range::GAIN) "";
        isma_m: f64 = 2.75, "M of ISM_ADAPTIVE" =>
            real 359 "isma_m" [isma_m] (None, range::GAIN) "";
        ism_sigma: f64 = 0.05, "ISM sigma (leakage of the integral)" =>
            real 322 "ism_sigma" [ism_sigma] (Some("1/s"), range::ISM_SIGMA) "";
        pi_kp: [f64; 2] = [3.0, 3.0], "PI proportional gain" =>
            real 323 "pi_kp[1]" [pi_kp[0]] (Some("1/s"), range::GAIN0) ", W_c channel",
            real 324 "pi_kp[2]" [pi_kp[1]] (Some("1/s"), range::GAIN0) ", p_em channel";
        pi_ki: [f64; 2] = [3.0, 3.0], "PI integral gain" =>
            real 325 "pi_ki[1]" [pi_ki[0]] (None, range::GAIN0) ", W_c channel [1/s2]",
            real 326 "pi_ki[2]" [pi_ki[1]] (None, range::GAIN0) ", p_em channel [1/s2]";
        gamma: [f64; 2] = [0.7, 0.7], "Adaptation gain of" =>
            real 327 "gamma[1]" [gamma[0]] (Some("1/s"), range::GAIN0) " Delta_hat_egr (normalised law)",
            real 328 "gamma[2]" [gamma[1]] (Some("1/s"), range::GAIN0) " Delta_hat_vgt";
        phi0: f64 = 4.0, "Regressor normalisation phi0" =>
            real 329 "phi0" [phi0] (None, range::PHI0) "";
        delta_min: f64 = -0.8, "Projection lower bound of Delta_hat" =>
            real 330 "delta_min" [delta_min] (None, range::DELTA_MIN) "";
        delta_max: f64 = 3.0, "Projection upper bound of Delta_hat" =>
            real 331 "delta_max" [delta_max] (None, range::DELTA_MAX) "";
        fdi_threshold: [f64; 2] = [0.05, 0.08], "Detection threshold on" =>
            real 332 "fdi_threshold[1]" [fdi_threshold[0]] (None, range::FDI_THRESHOLD) " |Delta_hat_egr|",
            real 333 "fdi_threshold[2]" [fdi_threshold[1]] (None, range::FDI_THRESHOLD) " |Delta_hat_vgt|";
        fdi_hold: f64 = 0.5, "Detection hold time" =>
            real 334 "fdi_hold" [fdi_hold] (Some("s"), range::HOLD) "";
        fdi_gate: f64 = 2.0, "Detection gated for this long after a set-point step" =>
            real 335 "fdi_gate" [fdi_gate] (Some("s"), range::HOLD) "";
        leak_threshold: f64 = 0.01, "Leak detection threshold on leak_hat_egr" =>
            real 336 "leak_threshold" [leak_threshold] (Some("kg/s"), range::LEAK_THRESHOLD) "";
        leak_window: f64 = 10.0, "Forgetting window of the leak regression (excess EGR flow from the intake balance on nominal valve flow and a constant)" =>
            real 337 "leak_window" [leak_window] (Some("s"), range::LEAK_WINDOW) "";
        /// Ridge weight of the additive leak in the regression (larger: data must show more clearly
        /// that the excess flow does not scale with the valve flow before it is called a leak).
        leak_ridge: f64 = 100.0, "Ridge weight of the additive leak in the regression (prefers the multiplicative explanation when the data cannot tell them apart)" =>
            real 338 "leak_ridge" [leak_ridge] (None, range::LEAK_RIDGE) "";
        leak_delta_max: f64 = 0.5, "The leak hypothesis needs the regression's multiplicative part |Delta_ls| <= this" =>
            real 360 "leak_delta_max" [leak_delta_max] (None, range::LEAK_DELTA_MAX) "";
        leak_reset: f64 = 0.008, "Prediction error of the leak regression that restarts it (fault onset)" =>
            real 361 "leak_reset" [leak_reset] (Some("kg/s"), range::LEAK_RESET) "";
        u_egr_min: f64 = 0.0, "Lower EGR command limit" =>
            real 340 "u_egr_min" [u_egr_min] (Some("%"), range::U_EGR) "";
        u_egr_max: f64 = 80.0, "Upper EGR command limit (f_egr is flat above 80.06 %)" =>
            real 341 "u_egr_max" [u_egr_max] (Some("%"), range::U_EGR) "";
        u_vgt_min: f64 = 20.0, "Lower VGT command limit" =>
            real 342 "u_vgt_min" [u_vgt_min] (Some("%"), range::U_VGT) "";
        u_vgt_max: f64 = 100.0, "Upper VGT command limit" =>
            real 343 "u_vgt_max" [u_vgt_max] (Some("%"), range::U_VGT) "";
        u_egr_start: f64 = 40.0, "Bumpless start EGR position (output before the first sample; the integrators start so that the first command equals it)" =>
            real 344 "u_egr_start" [u_egr_start] (Some("%"), range::U_EGR) "";
        u_vgt_start: f64 = 25.0, "Bumpless start VGT position" =>
            real 345 "u_vgt_start" [u_vgt_start] (Some("%"), range::U_VGT) "";
        pem_bracket_min: f64 = 0.05, "Lower clamp of the bracket in the p_em^d formula (docs/controller.md#exhaust-pressure-set-point)" =>
            real 346 "pem_bracket_min" [pem_bracket_min] (None, range::PEM_BRACKET_MIN) "";
        step_n_e: f64 = 5.0, "A change of n_e above this in one sample counts as a set-point step (FDI gating)" =>
            real 347 "step_n_e" [step_n_e] (Some("rpm"), range::STEP_N_E) "";
        step_u_delta: f64 = 2.0, "A change of u_delta above this in one sample counts as a set-point step" =>
            real 348 "step_u_delta" [step_u_delta] (Some("mg/cycle"), range::STEP_U_DELTA) "";
        step_rel: f64 = 0.01, "A relative change of the raw W_c^d or p_em^d above this in one sample counts as a set-point step" =>
            real 349 "step_rel" [step_rel] (None, range::STEP_REL) "";
        /// Time constant of the first-order filter of n_e and u_δ in the reduced-model drift N
        /// (0 = unfiltered) [s]. Smooths the one-sample command spikes at operating-point steps.
        tau_op: f64 = 0.1, "Time constant of the n_e / u_delta filter of the reduced-model drift (0 = off)" =>
            real 350 "tau_op" [tau_op] (Some("s"), range::TAU_OP) "";
        /// Saturation hysteresis: a saturated actuator leaves the saturated (reallocated) mode only
        /// when its unconstrained demand is this far inside the range [%].
        sat_hyst: f64 = 0.0, "Saturation hysteresis: a saturated actuator leaves the reallocated mode when its demand is this far inside its range" =>
            real 351 "sat_hyst" [sat_hyst] (Some("%"), range::SAT_HYST) "";
        /// Slew-rate limit of the EGR command (0 = off) [%/s]. A rate-limited sample counts as
        /// saturated in the limited direction for the anti-windup.
        rate_egr: f64 = 200.0, "Slew-rate limit of the EGR command [%/s] (0 = off)" =>
            real 352 "rate_egr" [rate_egr] (None, range::RATE) "";
        rate_vgt: f64 = 100.0, "Slew-rate limit of the VGT command [%/s] (0 = off)" =>
            real 353 "rate_vgt" [rate_vgt] (None, range::RATE) "";
        /// Freeze both estimates while either actuator is saturated (the MIMO regressor is then
        /// not valid for the unsaturated channel either).
        freeze_all: bool = true, "Under saturation adapt only from the served row, and freeze both fault estimates during set-point transients" =>
            flag 354 "freeze_all" [freeze_all] () "";
        lambda_min: f64 = 1.2, "Smoke limit: lowest oxygen/fuel ratio lambda_O that the fuel limit u_delta_max allows" =>
            real 365 "lambda_min" [lambda_min] (None, range::LAMBDA_MIN) "";
        /// Detection is also gated (for `fdi_gate` after) while the prefiltered W_c^d or p_em^d
        /// differs from its raw target by more than this relative amount (ramps, start-up) [-].
        fdi_gate_rel: f64 = 0.02, "Detection also gated while the prefiltered W_c_ref or p_em_ref lags its raw target by more than this (relative; ramps, start-up)" =>
            real 366 "fdi_gate_rel" [fdi_gate_rel] (None, range::FDI_GATE_REL) "";
        /// Bound of the start-up ṡ that the bumpless integrator initialisation reproduces
        /// (normalised units/s): the model's ṡ of the start positions is kept up to this (a plant
        /// at rest at those positions shows only the model error), beyond it the start positions
        /// are taken as not the plant's and the law starts nearer the model's own command.
        bumpless_v_max: f64 = 0.5, "Bound of the start-up sdot that the bumpless integrator initialisation reproduces (normalised units/s); beyond it the start positions are taken as not the plant's" =>
            real 367 "bumpless_v_max" [bumpless_v_max] (None, range::BUMPLESS_V_MAX) "";
        /// Boost floor of the reduced model's W_c row, relative to the set-point p_im^d
        /// (docs/controller.md#boost-floor): below it the row (drift and gains) is scaled by
        /// ((p_im/p_amb)^μa − 1)/((floor/p_amb)^μa − 1); 0 = off [-].
        boost_floor: f64 = 1.0, "Boost floor of the reduced model's W_c row relative to p_im_ref: below it the row is scaled down by the ratio of the pressure-ratio terms (0 = off)" =>
            real 392 "boost_floor" [boost_floor] (None, range::BOOST_FLOOR) "";
        /// Gain of the turbo-speed correction of the exhaust-pressure reference
        /// (docs/controller.md#turbo-speed-correction): p_em^d is raised by
        /// `turbo_k`·p_em^d·(ω_t^d − ω_t)/ω_t^d while the turbocharger is slower than at the
        /// set-point (lowered while faster), bounded by `turbo_max`; 0 = off [-].
        turbo_k: f64 = 0.25, "Gain of the turbo-speed correction of the p_em reference: p_em_ref is raised by turbo_k*p_em_ref*(omega_t_ref - omega_t)/omega_t_ref (0 = off)" =>
            real 390 "turbo_k" [turbo_k] (None, range::TURBO_K) "";
        /// Bound of that correction, relative to p_em^d [-].
        turbo_max: f64 = 0.15, "Bound of the turbo-speed correction of the p_em reference, relative to p_em_ref" =>
            real 391 "turbo_max" [turbo_max] (None, range::TURBO_MAX) "";
        /// In a set-point transient the fault estimates hold while the turbo-speed correction
        /// exceeds this (relative to p_em^d) [-].
        turbo_hold: f64 = 0.01, "In a set-point transient the fault estimates hold while the turbo-speed correction exceeds this (relative to p_em_ref)" =>
            real 393 "turbo_hold" [turbo_hold] (None, range::TURBO_MAX) "";
        /// Air priority (docs/controller.md#air-priority): at the first sample, with the turbo
        /// speed more than `air_on` below ω_t^d (relative) and the set-point EGR flow less than
        /// `air_share` of the exhaust flow, the EGR is held closed until the lag is below
        /// `air_off`, the fresh air suffices (`air_lam`), the lag stalls (`air_stall`,
        /// `air_rate`) or `air_max` has passed; 0 = off [-].
        air_on: f64 = 0.1, "Air priority at start-up: with the turbo speed more than this below omega_t_ref (relative) the EGR is held closed (0 = off)" =>
            real 394 "air_on" [air_on] (None, range::AIR_LAG) "";
        /// Release of the air priority, and end of the landing after it, once the turbo-speed
        /// lag is below this [-].
        air_off: f64 = 0.02, "Air priority: release (and end of the landing) once the turbo-speed lag is below this (relative to omega_t_ref)" =>
            real 395 "air_off" [air_off] (None, range::AIR_LAG) "";
        /// Release of the air priority once the lag has not reached a new minimum (falling by
        /// at least `air_rate` per second) for this long [s].
        air_stall: f64 = 0.5, "Air priority: release once the turbo-speed lag has not fallen for this long" =>
            real 396 "air_stall" [air_stall] (Some("s"), range::AIR_TIME) "";
        /// The fall of the turbo-speed lag per second that counts as a new minimum [1/s].
        air_rate: f64 = 0.02, "Air priority: the fall of the turbo-speed lag per second that counts as progress" =>
            real 399 "air_rate" [air_rate] (Some("1/s"), range::AIR_RATE) "";
        /// Longest hold of the air priority, and longest landing after it [s].
        air_max: f64 = 3.0, "Air priority: longest hold of the EGR, and longest landing after it" =>
            real 397 "air_max" [air_max] (Some("s"), range::AIR_TIME) "";
        /// Release of the air priority once the fresh air per fuel W_c/(AFs·W_f) is this times
        /// λ_O^d; 0 = never [-].
        air_lam: f64 = 1.04, "Air priority: release once the fresh air per fuel is this times lambda_O_ref (0 = never)" =>
            real 387 "air_lam" [air_lam] (None, range::AIR_LAM) "";
        /// The air priority is armed only if the set-point EGR flow is less than this share of
        /// the exhaust flow W_ei + W_f; 0 = always [-].
        air_share: f64 = 0.33, "Air priority: armed only if the set-point EGR flow is less than this share of the exhaust flow (0 = always)" =>
            real 388 "air_share" [air_share] (None, range::AIR_SHARE) "";
        /// After an air-priority hold, W_c^d is lowered by the factor 1 − `air_wc`·ℓ (ℓ the
        /// turbo-speed correction's lag) until the next set-point step [-].
        air_wc: f64 = 1.0, "Air priority: after the hold the W_c reference is lowered by this times the relative turbo-speed lag" =>
            real 389 "air_wc" [air_wc] (None, range::AIR_WC) "";
        /// Air priority: the W_c reference follows the measured W_c during the hold [-].
        air_handover: bool = true, "Air priority: the W_c reference follows the measured W_c during the hold (bumpless release)" =>
            flag 398 "air_handover" [air_handover] () "";
        /// Law-path observer (docs/controller.md#law-path-observer): the largest measurement
        /// noise σ of p_im [Pa], p_em [Pa], W_c [kg/s] (white, per sample) it filters; the
        /// gains follow the noise it measures, up to this σ (none measured: the measurement
        /// itself); 0 = that signal unfiltered. Default: the sensor noise.
        obs_sigma: [f64; 3] = [500.0, 1000.0, 0.002], "Law-path observer: largest measurement noise sigma (the gains follow the measured noise up to it) of" =>
            real 339 "obs_sigma[1]" [obs_sigma[0]] (Some("Pa"), range::OBS_SIGMA) " p_im (0 = unfiltered)",
            real 368 "obs_sigma[2]" [obs_sigma[1]] (Some("Pa"), range::OBS_SIGMA) " p_em (0 = unfiltered)",
            real 369 "obs_sigma[3]" [obs_sigma[2]] (Some("kg/s"), range::OBS_SIGMA) " W_c (0 = unfiltered)";
        /// Law-path observer: the rate of change of the model error of p_im [Pa/s²], p_em
        /// [Pa/s²], W_c [kg/s³] (the process noise of the bias-rate state).
        obs_accel: [f64; 3] = [3e3, 1e5, 0.1], "Law-path observer: rate of change of the model error of" =>
            real 384 "obs_accel[1]" [obs_accel[0]] (Some("Pa/s2"), range::OBS_ACCEL) " p_im",
            real 385 "obs_accel[2]" [obs_accel[1]] (Some("Pa/s2"), range::OBS_ACCEL) " p_em",
            real 386 "obs_accel[3]" [obs_accel[2]] (Some("kg/s3"), range::OBS_ACCEL) " W_c";
        diag_tau: f64 = crate::diagnosis::Tuning::DEFAULT.tau, "Diagnosis residual filter time constant (docs/diagnosis.md)" =>
            real 370 "diag_tau" [diag_tau] (Some("s"), range::DIAG_TAU) "";
        diag_drift: [f64; 5] = crate::diagnosis::Tuning::DEFAULT.drift, "Diagnosis CUSUM drift of" =>
            real 371 "diag_drift[1]" [diag_drift[0]] (Some("kg/s"), range::DIAG_DRIFT) " r_comp (largest fault-free residual level)",
            real 372 "diag_drift[2]" [diag_drift[1]] (Some("kg/s"), range::DIAG_DRIFT) " r_turbo (largest fault-free residual level)",
            real 373 "diag_drift[3]" [diag_drift[2]] (Some("kg/s"), range::DIAG_DRIFT) " r_turbo_map (largest fault-free residual level)",
            real 374 "diag_drift[4]" [diag_drift[3]] (Some("kg/s"), range::DIAG_DRIFT) " r_egr (largest fault-free residual level)",
            real 375 "diag_drift[5]" [diag_drift[4]] (Some("kg/s"), range::DIAG_DRIFT) " r_vgt (below the largest fault-free residual, docs/diagnosis.md#thresholds)";
        diag_alarm: [f64; 5] = crate::diagnosis::Tuning::DEFAULT.alarm, "Diagnosis CUSUM threshold of" =>
            real 376 "diag_alarm[1]" [diag_alarm[0]] (None, range::DIAG_DRIFT) " r_comp [kg/s s]",
            real 377 "diag_alarm[2]" [diag_alarm[1]] (None, range::DIAG_DRIFT) " r_turbo [kg/s s]",
            real 378 "diag_alarm[3]" [diag_alarm[2]] (None, range::DIAG_DRIFT) " r_turbo_map [kg/s s]",
            real 379 "diag_alarm[4]" [diag_alarm[3]] (None, range::DIAG_DRIFT) " r_egr [kg/s s]",
            real 380 "diag_alarm[5]" [diag_alarm[4]] (None, range::DIAG_DRIFT) " r_vgt [kg/s s]";
        diag_fit_sigma: [f64; 2] = crate::diagnosis::Tuning::DEFAULT.fit_sigma, "Noise level in the fault-model tests of the filtered" =>
            real 381 "diag_fit_sigma[1]" [diag_fit_sigma[0]] (Some("kg/s"), range::DIAG_FIT_SIGMA) " EGR path residual",
            real 382 "diag_fit_sigma[2]" [diag_fit_sigma[1]] (Some("kg/s"), range::DIAG_FIT_SIGMA) " VGT path residual";
        diag_ftc: bool = true, "Diagnosis fault tolerance: an isolated sensor bias is removed from that measurement (virtual sensor), a stuck valve is held" =>
            flag 383 "diag_ftc" [diag_ftc] () "";

    }
}

/// Declared physical range `[min, max]` of a Real parameter (both inclusive, as FMI's
/// `min`/`max`): the variable table of `fmu.rs` puts them into modelDescription.xml and
/// [`Params::validate`] enforces them for every path (fmi2SetReal, FMU states, Rust callers).
pub type Range = (f64, f64);

/// The declared ranges of the Real parameters. Gains and scales span about 10⁻³…10³ times
/// their working value (docs/controller.md#default-gains); physical limits where the quantity has one.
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
    /// `boost_floor`.
    pub const BOOST_FLOOR: Range = (0.0, 1.0);
    /// Air-priority turbo-speed lags (relative to ω_t^d).
    pub const AIR_LAG: Range = (0.0, 0.9);
    /// Air-priority times [s].
    pub const AIR_TIME: Range = (0.0, 30.0);
    /// `air_rate` [1/s].
    pub const AIR_RATE: Range = (0.0, 1.0);
    /// `air_lam` (0 = never).
    pub const AIR_LAM: Range = (0.0, 2.0);
    /// `air_share` (0 = always).
    pub const AIR_SHARE: Range = (0.0, 1.0);
    /// `air_wc`.
    pub const AIR_WC: Range = (0.0, 3.0);
    /// `turbo_k`.
    pub const TURBO_K: Range = (0.0, 5.0);
    /// `turbo_max`.
    pub const TURBO_MAX: Range = (0.0, 0.5);
    /// Law-path observer: largest noise σ filtered (p_im, p_em [Pa], W_c [kg/s]; 0 = off;
    /// default the 500, 1000, 0.002).
    pub const OBS_SIGMA: Range = (0.0, 1e6);
    /// Law-path observer model-error rate (3e3, 1e5 Pa/s², 0.1 kg/s³).
    pub const OBS_ACCEL: Range = (1e-9, 1e12);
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
        let d = crate::diagnosis::Tuning::DEFAULT;
        crate::diagnosis::Tuning {
            tau: self.diag_tau,
            drift: self.diag_drift,
            alarm: self.diag_alarm,
            fit_sigma: self.diag_fit_sigma,
            probe: crate::diagnosis::probe::ProbeTuning {
                range: [[self.u_egr_min, self.u_egr_max], [self.u_vgt_min, self.u_vgt_max]],
                ..d.probe
            },
            // The active test is shifted into the command ranges (docs/diagnosis.md#active-test).
            ..d
        }
    }

    /// Checks every value against its declared range ([`Params::RANGES`], from [`range`]) and
    /// the relations between them; `Err` names the first invalid parameter.
    pub fn validate(&self) -> Result<(), String> {
        for r in Self::RANGES.iter() {
            in_range(r.name, (r.get)(self), (r.min, r.max))?;
        }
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
