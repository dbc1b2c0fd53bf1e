//! The controller's inputs ([`Measurements`]) and outputs ([`Output`]) of one sample.

use serde::{Deserialize, Serialize};

use crate::diagnosis::Class;

/// The controller's inputs at one sample.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    /// Engine speed [rpm].
    pub n_e: f64,
    /// Injected fuel [mg/cycle].
    pub u_delta: f64,
    /// Intake manifold pressure [Pa].
    pub p_im: f64,
    /// Exhaust manifold pressure [Pa].
    pub p_em: f64,
    /// Compressor mass flow [kg/s].
    pub W_c: f64,
    /// Turbo speed [rad/s].
    pub omega_t: f64,
    /// Exhaust manifold temperature [K].
    pub T_em: f64,
    /// λ_O set-point input (setpoint_source = Inputs).
    pub lambda_O_ref_in: f64,
    /// x_egr set-point input (setpoint_source = Inputs).
    pub x_egr_ref_in: f64,
}

impl Default for Measurements {
    fn default() -> Self {
        Measurements {
            n_e: 1500.0,
            u_delta: 120.0,
            p_im: 1.6e5,
            p_em: 1.9e5,
            W_c: 0.25,
            omega_t: 8000.0,
            T_em: 750.0,
            lambda_O_ref_in: 2.0,
            x_egr_ref_in: 0.25,
        }
    }
}

/// The controller's outputs (held between samples).
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Output {
    /// EGR command [%].
    pub u_egr: f64,
    /// VGT command [%].
    pub u_vgt: f64,
    /// λ_O^d [-].
    pub lambda_O_ref: f64,
    /// x_egr^d [-].
    pub x_egr_ref: f64,
    /// Prefiltered W_c^d [kg/s].
    pub W_c_ref: f64,
    /// Prefiltered p_im^d [Pa].
    pub p_im_ref: f64,
    /// Prefiltered p_em^d [Pa].
    pub p_em_ref: f64,
    /// Unfiltered W_c^d [kg/s].
    pub W_c_ref_raw: f64,
    /// Unfiltered p_em^d [Pa].
    pub p_em_ref_raw: f64,
    /// S1 = (W_c − W_c^d)/W_c^d, relative tracking error [-].
    pub S_1: f64,
    /// S2 = (p_em − p_em^d)/p_em^d [-].
    pub S_2: f64,
    /// Normalised sliding variable s1 (ΔW_c / w_scale).
    pub s1: f64,
    /// Normalised sliding variable s2 (Δp_em / p_scale).
    pub s2: f64,
    /// Demanded EGR flow (actual, after reallocation) [kg/s].
    pub W_egr_dem: f64,
    /// Demanded turbine flow [kg/s].
    pub W_t_dem: f64,
    /// Nominal EGR valve flow of the command [kg/s].
    pub W_egr_cmd: f64,
    /// Nominal turbine flow of the command [kg/s].
    pub W_t_cmd: f64,
    /// Δ̂ EGR.
    pub Delta_hat_egr: f64,
    /// Δ̂ VGT.
    pub Delta_hat_vgt: f64,
    /// Additive EGR leak estimate [kg/s].
    pub leak_hat_egr: f64,
    /// Balance-measured EGR flow [kg/s].
    pub W_egr_meas: f64,
    /// Nominal valve flow at the replica (acting) valve position [kg/s].
    pub W_egr_nom_act: f64,
    /// Multiplicative part of the leak regression [-].
    pub leak_delta_ls: f64,
    /// EGR fault detected.
    pub fault_egr: bool,
    /// VGT fault detected.
    pub fault_vgt: bool,
    /// EGR leak detected.
    pub fault_leak: bool,
    /// EGR fault type (+1 over-flow, −1 under-flow, 0 none).
    pub fault_egr_type: i32,
    /// VGT fault type.
    pub fault_vgt_type: i32,
    /// EGR command saturated.
    pub sat_egr: bool,
    /// VGT command saturated.
    pub sat_vgt: bool,
    /// Detection gated (set-point step within fdi_gate).
    pub fdi_gated: bool,
    /// Integrator states z (row 1, row 2).
    pub z1: f64,
    /// Integrator row 2.
    pub z2: f64,
    /// Desired ṡ row 1.
    pub v1: f64,
    /// Desired ṡ row 2.
    pub v2: f64,
    /// Scheduled η_cmt on the measured signals.
    pub eta_cmt: f64,
    /// η_cmt at the set-point.
    pub eta_cmt_ref: f64,
    /// Reduced-model a [1/s].
    pub a: f64,
    /// Reduced-model b [1/s].
    pub b: f64,
    /// VGSTA gain k1 of row 1 (or the STA k1).
    pub k1_1: f64,
    /// VGSTA gain k1 of row 2.
    pub k1_2: f64,
    /// Smoke limit: the largest fuel that keeps λ_O ≥ `lambda_min` for the oxygen the cylinders
    /// receive now ([`crate::smoke`]) [mg/cycle].
    pub u_delta_max: f64,
    /// Samples taken.
    pub samples: u64,
    /// Isolated fault class (docs/diagnosis.md).
    pub diagnosis: Class,
    /// Integer code of `diagnosis`, the FMU Enumeration value (1 NONE … 10 UNKNOWN).
    pub diagnosis_code: i32,
    /// EGR valve stuck isolated.
    pub fault_egr_stuck: bool,
    /// VGT stuck isolated.
    pub fault_vgt_stuck: bool,
    /// p_im sensor bias isolated.
    pub fault_sensor_p_im: bool,
    /// p_em sensor bias isolated.
    pub fault_sensor_p_em: bool,
    /// W_c sensor bias isolated.
    pub fault_sensor_W_c: bool,
    /// Estimated bias of the isolated sensor (Pa for p_im, p_em; kg/s for W_c), 0 otherwise.
    pub sensor_bias_hat: f64,
    /// Diagnosis estimate of the EGR flow gain fault (0 unless EGR_FLOW).
    pub diag_delta_egr: f64,
    /// Diagnosis estimate of the VGT flow gain fault (0 unless VGT_FLOW).
    pub diag_delta_vgt: f64,
    /// Diagnosis estimate of the EGR leak [kg/s] (0 unless EGR_LEAK).
    pub diag_leak: f64,
    /// Filtered residuals (r_comp, r_turbo, r_turbo_map, r_egr, r_vgt) [kg/s].
    pub diag_r: [f64; 5],
    /// Normalised fit errors of the parametric tests (EGR flow, leak, stuck; VGT flow, stuck).
    pub diag_scores: [f64; 5],
}
