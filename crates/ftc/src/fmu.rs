//! The FMI binding of the controller: [`AirPathFTC`], its variable table (declared once: value
//! references, names, units, descriptions, getters and setters) and `impl fmi2::Slave`.
//!
//! Value-reference ranges: 1xx inputs, 2xx outputs, 3xx parameters, 6xx locals.
//!
//! **Sampling.** The FMU samples on its own clock t_k = t0 + k·Ts (k counted as an integer, so
//! there is no drift): `fmi2DoStep(t, h)` processes every t_k with t ≤ t_k < t + h (tolerance
//! 1e-6·Ts) with the inputs currently set; the outputs hold the latest sample's values, and
//! before the first sample they are the bumpless start values (u_egr_start, u_vgt_start). A
//! master that sets y(t), calls the controller's doStep(t, h) and reads u therefore gets
//! u(t_k) computed from y(t_k). `do_step` does not allocate.

#![allow(non_snake_case)]

use std::path::Path;

use fmi2::{CallResult, Causality, Failure, Fmi2Res, Kind, Logger, ModelInfo, SetResult, Slave, Var, Variability};
use serde::{Deserialize, Serialize};

use crate::controller::{Controller, Measurements, Output};
use crate::params::{Algorithm, Discretisation, Params, SetpointSource, range};

/// Relative tolerance of a sample instant at a step boundary: doStep(t, h) processes the
/// t_k with t − tol ≤ t_k < t + h − tol, tol = SAMPLE_TOL·Ts.
pub const SAMPLE_TOL: f64 = 1e-6;

/// Most samples one doStep may take (1000 s of controller time at the default Ts = 10 ms,
/// 10 s at the minimum 0.1 ms); a longer communication step is refused with fmi2Error
/// instead of keeping the importer waiting.
pub const MAX_SAMPLES_PER_STEP: u64 = 100_000;

/// Largest |t| [s] at which the sample clock of period `ts` is resolved:
/// 8 ulp(t) ≤ SAMPLE_TOL·ts, i.e. |t| ≤ SAMPLE_TOL·ts/(8ε) (5.6e6 s at Ts = 10 ms).
pub fn time_limit(ts: f64) -> f64 {
    SAMPLE_TOL * ts / (8.0 * f64::EPSILON)
}

/// The AirPathFTC FMU: the controller, its parameters, the current inputs and the sample clock.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AirPathFTC {
    params: Params,
    ctl: Controller,
    y: Measurements,
    /// Start time t0 of the sample clock [s].
    t0: f64,
    /// Index of the next sample instant.
    k: u64,
    /// Whether the controller was rebuilt for the current parameters.
    built: bool,
    /// Inputs already warned about for an out-of-range value (bit i = input vr 100 + i).
    warned: u16,
}

impl AirPathFTC {
    fn new() -> Result<Self, String> {
        let params = Params::default();
        let ctl = Controller::new(params.clone(), airpath::Params::default())?;
        Ok(AirPathFTC { params, ctl, y: Measurements::default(), t0: 0.0, k: 0, built: true, warned: 0 })
    }

    fn out(&self) -> &Output {
        self.ctl.output()
    }

    /// The sample instant t_k = t0 + k Ts.
    fn sample_time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.params.sample_period
    }

    /// The first k with t_k ≥ `x` (the same comparison as the sampling loop; `x` within the
    /// resolved time range, so k < 2⁵³).
    fn first_sample_from(&self, x: f64) -> u64 {
        if x <= self.t0 {
            return 0;
        }
        let mut k = ((x - self.t0) / self.params.sample_period).ceil() as u64;
        for _ in 0..4 {
            if k > 0 && self.sample_time(k - 1) >= x {
                k -= 1;
            }
        }
        for _ in 0..4 {
            if self.sample_time(k) < x {
                k += 1;
            }
        }
        k
    }

    /// `Err` when |t| is so large that doubles near t are coarser than 1/8 of the sample
    /// tolerance SAMPLE_TOL·Ts: sample instants could then be lost or moved between steps.
    fn check_resolution(&self, t: f64) -> Result<(), String> {
        let ts = self.params.sample_period;
        let lim = time_limit(ts);
        if t.is_finite() && t.abs() <= lim {
            Ok(())
        } else {
            Err(format!(
                "time {t} s is beyond the resolution of the controller's sample clock: with sample_period = {ts} s, |t| must be <= {lim:.4e} s (a double near t is then finer than 1/8 of the sample tolerance {SAMPLE_TOL}·Ts)"
            ))
        }
    }

    /// Applies a parameter change: validate, undo on error, rebuild the (not yet started)
    /// controller so that the start outputs reflect the new values.
    fn set_param(&mut self, f: impl FnOnce(&mut Params)) -> SetResult {
        let old = self.params.clone();
        f(&mut self.params);
        if let Err(e) = self.params.validate() {
            self.params = old;
            return Err(e);
        }
        self.built = false;
        self.rebuild()?;
        Ok(None)
    }

    fn rebuild(&mut self) -> Result<(), String> {
        self.ctl = Controller::new(self.params.clone(), airpath::Params::default())?;
        self.k = 0;
        self.built = true;
        Ok(())
    }

    /// Sets one input (finiteness is checked by the plumbing). A finite value outside the
    /// admissible range — e.g. the 0.0 a Jacobi master feeds before its first exchange — is
    /// clamped to the range with a warning, the first time for each input.
    fn set_input(
        &mut self,
        idx: u32,
        name: &str,
        v: f64,
        lo: f64,
        hi: f64,
        f: impl FnOnce(&mut Measurements, f64),
    ) -> SetResult {
        if v >= lo && v <= hi {
            f(&mut self.y, v);
            return Ok(None);
        }
        f(&mut self.y, v.clamp(lo, hi));
        let bit = 1u16 << idx;
        if self.warned & bit != 0 {
            return Ok(None);
        }
        self.warned |= bit;
        Ok(Some(format!(
            "input {name} = {v} is outside its admissible range [{lo}, {hi}] and is clamped to it; warned once"
        )))
    }
}

macro_rules! input {
    ($vr:expr, $name:expr, $field:ident, $lo:expr, $hi:expr, $unit:expr, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Input,
            variability: Variability::Continuous,
            kind: Kind::Real {
                unit: $unit,
                min: None,
                max: None,
                get: |m: &AirPathFTC| m.y.$field,
                set: Some(|m: &mut AirPathFTC, v| m.set_input($vr - 100, $name, v, $lo, $hi, |y, v| y.$field = v)),
            },
        }
    };
}

macro_rules! output {
    ($vr:expr, $name:expr, $field:ident, $unit:expr, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Output,
            variability: Variability::Continuous,
            kind: Kind::Real { unit: $unit, min: None, max: None, get: |m: &AirPathFTC| m.out().$field, set: None },
        }
    };
}

macro_rules! bool_output {
    ($vr:expr, $name:expr, $field:ident, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Output,
            variability: Variability::Discrete,
            kind: Kind::Boolean { get: |m: &AirPathFTC| m.out().$field, set: None },
        }
    };
}

macro_rules! local {
    ($vr:expr, $name:expr, $field:ident, $unit:expr, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Local,
            variability: Variability::Continuous,
            kind: Kind::Real { unit: $unit, min: None, max: None, get: |m: &AirPathFTC| m.out().$field, set: None },
        }
    };
}

/// A fixed Real parameter (validated with the whole parameter set; undone if invalid).
macro_rules! param {
    ($vr:expr, $name:expr, [$($f:tt)+], $range:expr, $unit:expr, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            kind: Kind::Real {
                unit: $unit,
                min: Some($range.0),
                max: Some($range.1),
                get: |m: &AirPathFTC| m.params.$($f)+,
                set: Some(|m: &mut AirPathFTC, v| m.set_param(|p| p.$($f)+ = v)),
            },
        }
    };
}

/// Items of the `Algorithm` enumeration (value = position + 1).
pub const ALGORITHM_ITEMS: &[(&str, &str)] = &[
    ("STA", "Super-twisting algorithm (thesis 5.1-5.2, spec controller.md section 4)"),
    ("VGSTA", "Variable-gain STA (thesis 5.15-5.24)"),
    ("CESTA", "Certainty-equivalence STA with the sign-integral adaptation law (thesis 6.13, MIMO normalised form)"),
    ("CESTA_L2", "CESTA with the Lyapunov-2 adaptation law (thesis 6.3.1.2, spec CESTA_ALT)"),
    ("ISM", "Integral sliding mode (spec section 1 ISM formulation)"),
    ("ISM_ADAPTIVE", "ISM with the adaptive part (thesis 6.44-6.47, spec ISMA)"),
    ("PI", "Decoupled PI baseline on the same W_c / p_em outputs"),
];

/// Items of the `Discretisation` enumeration.
pub const DISCRETISATION_ITEMS: &[(&str, &str)] = &[
    ("EULER", "Explicit Euler with sign(s)"),
    ("BOUNDARY_LAYER", "sign(s) replaced by sat(s/eps_bl)"),
    ("IMPLICIT", "Implicit (Brogliato-Polyakov-Efimov) discretisation of the STA"),
];

/// Items of the `SetpointSource` enumeration.
pub const SETPOINT_SOURCE_ITEMS: &[(&str, &str)] = &[
    ("MAP", "lambda_O / x_egr set-points from the generated map (spec section 3)"),
    ("INPUTS", "lambda_O / x_egr set-points from the inputs lambda_O_ref_in, x_egr_ref_in"),
];

/// Items of the `Diagnosis` enumeration (value = position + 1 = `diagnosis_code`).
pub const DIAGNOSIS_ITEMS: &[(&str, &str)] = &[
    ("NONE", "No fault detected"),
    ("EGR_FLOW", "Multiplicative EGR flow fault"),
    ("VGT_FLOW", "Multiplicative VGT flow fault"),
    ("EGR_LEAK", "Additive EGR leak"),
    ("EGR_STUCK", "EGR valve stuck"),
    ("VGT_STUCK", "VGT stuck"),
    ("SENSOR_P_IM", "Bias of the p_im sensor"),
    ("SENSOR_P_EM", "Bias of the p_em sensor"),
    ("SENSOR_W_C", "Bias of the W_c sensor"),
    ("UNKNOWN", "A fault is detected but not (yet) isolated"),
];

fn enum_index(v: i32, n: usize, name: &str) -> Result<usize, String> {
    if v >= 1 && (v as usize) <= n { Ok(v as usize - 1) } else { Err(format!("{name} must be in 1..={n}, got {v}")) }
}

/// The variable table of AirPathFTC.fmu.
pub static VARIABLES: &[Var<AirPathFTC>] = &[
    input!(100, "n_e", n_e, 0.0, 10000.0, Some("rpm"), "Engine speed (exogenous); clamped to [500, 2000] rpm inside"),
    input!(
        101,
        "u_delta",
        u_delta,
        0.0,
        1000.0,
        Some("mg/cycle"),
        "Injected fuel per cycle and cylinder (exogenous); clamped to [1, 250] inside"
    ),
    input!(
        102,
        "p_im",
        p_im,
        1.0,
        5.0e6,
        Some("Pa"),
        "Measured intake manifold pressure (clamped >= 1.005 p_amb inside, spec section 8.10)"
    ),
    input!(
        103,
        "p_em",
        p_em,
        1.0,
        5.0e6,
        Some("Pa"),
        "Measured exhaust manifold pressure (clamped >= 1.001 p_amb inside)"
    ),
    input!(104, "W_c", W_c, 0.0, 10.0, Some("kg/s"), "Measured compressor mass flow"),
    input!(105, "omega_t", omega_t, 0.0, 50000.0, Some("rad/s"), "Turbocharger speed (for the eta_tm gain scheduling)"),
    input!(106, "T_em", T_em, 1.0, 3000.0, Some("K"), "Exhaust manifold temperature (for k2, b and the inversions)"),
    input!(
        107,
        "lambda_O_ref_in",
        lambda_O_ref_in,
        0.0,
        100.0,
        None,
        "Oxygen/fuel ratio set-point, used when setpoint_source = INPUTS (clamped to [1, 20])"
    ),
    input!(
        108,
        "x_egr_ref_in",
        x_egr_ref_in,
        0.0,
        0.99,
        None,
        "EGR fraction set-point, used when setpoint_source = INPUTS (clamped to [0, 0.6])"
    ),
    output!(200, "u_egr", u_egr, Some("%"), "EGR valve command (0 closed), within [u_egr_min, u_egr_max]"),
    output!(201, "u_vgt", u_vgt, Some("%"), "VGT command (0 closed), within [u_vgt_min, u_vgt_max]"),
    output!(202, "lambda_O_ref", lambda_O_ref, None, "lambda_O set-point in use"),
    output!(203, "x_egr_ref", x_egr_ref, None, "x_egr set-point in use"),
    output!(
        204,
        "W_c_ref",
        W_c_ref,
        Some("kg/s"),
        "Prefiltered compressor flow set-point W_c^d (spec section 1 set-point transform)"
    ),
    output!(205, "p_im_ref", p_im_ref, Some("Pa"), "Prefiltered intake pressure set-point p_im^d (Newton on eta_vol)"),
    output!(
        206,
        "p_em_ref",
        p_em_ref,
        Some("Pa"),
        "Prefiltered exhaust pressure set-point p_em^d (eta_cmt and T_em at the set-point)"
    ),
    output!(207, "S_1", S_1, None, "Relative W_c tracking error (W_c - W_c_ref)/W_c_ref"),
    output!(208, "S_2", S_2, None, "Relative p_em tracking error (p_em - p_em_ref)/p_em_ref"),
    output!(209, "W_egr_dem", W_egr_dem, Some("kg/s"), "Demanded (actual) EGR flow after reallocation"),
    output!(210, "W_t_dem", W_t_dem, Some("kg/s"), "Demanded (actual) turbine flow after reallocation"),
    output!(
        211,
        "Delta_hat_egr",
        Delta_hat_egr,
        None,
        "EGR flow fault estimate (W_act = (1 + Delta) W_nom); 0 for non-adaptive algorithms"
    ),
    output!(212, "Delta_hat_vgt", Delta_hat_vgt, None, "VGT flow fault estimate; 0 for non-adaptive algorithms"),
    output!(
        213,
        "leak_hat_egr",
        leak_hat_egr,
        Some("kg/s"),
        "Additive EGR leak estimate (regression of the intake-balance EGR flow excess on the nominal valve flow and a constant)"
    ),
    bool_output!(
        214,
        "fault_egr",
        fault_egr,
        "EGR flow fault detected (|Delta_hat_egr| > threshold for the hold time, not gated)"
    ),
    bool_output!(215, "fault_vgt", fault_vgt, "VGT flow fault detected"),
    bool_output!(
        216,
        "fault_leak",
        fault_leak,
        "Additive EGR leak detected (leak_hat_egr > leak_threshold for the hold time)"
    ),
    bool_output!(217, "sat_egr", sat_egr, "EGR command saturated (demand outside [u_egr_min, u_egr_max])"),
    bool_output!(218, "sat_vgt", sat_vgt, "VGT command saturated"),
    output!(
        219,
        "u_delta_max",
        u_delta_max,
        Some("mg/cycle"),
        "Smoke limit: the largest fuel that keeps lambda_O >= lambda_min for the oxygen the cylinders receive now (observer of the intake/exhaust oxygen fractions on the measured flows); a master applies min(driver fuel, u_delta_max) to the engine"
    ),
    // Diagnosis outputs (issue 10; docs/diagnosis.md).
    bool_output!(
        220,
        "fault_egr_stuck",
        fault_egr_stuck,
        "EGR valve stuck isolated (detectable only once the command moves away from the stuck position); the valve is then held"
    ),
    bool_output!(
        221,
        "fault_vgt_stuck",
        fault_vgt_stuck,
        "VGT stuck isolated (detectable only once the command moves away from the stuck position); the VGT is then held"
    ),
    bool_output!(
        222,
        "fault_sensor_p_im",
        fault_sensor_p_im,
        "Bias of the p_im sensor isolated; the controller then uses p_im - sensor_bias_hat"
    ),
    bool_output!(
        223,
        "fault_sensor_p_em",
        fault_sensor_p_em,
        "Bias of the p_em sensor isolated; the controller then uses p_em - sensor_bias_hat"
    ),
    bool_output!(
        224,
        "fault_sensor_W_c",
        fault_sensor_W_c,
        "Bias of the W_c sensor isolated; the controller then uses W_c - sensor_bias_hat"
    ),
    Var {
        vr: 225,
        name: "diagnosis",
        description: "Isolated fault class (UNKNOWN: detected, not yet isolable; see docs/diagnosis.md)",
        causality: Causality::Output,
        variability: Variability::Discrete,
        kind: Kind::Enumeration {
            type_name: "Diagnosis",
            items: DIAGNOSIS_ITEMS,
            get: |m: &AirPathFTC| m.out().diagnosis_code,
            set: None,
        },
    },
    Var {
        vr: 226,
        name: "diagnosis_code",
        description: "Integer mirror of diagnosis (1 NONE, 2 EGR_FLOW, 3 VGT_FLOW, 4 EGR_LEAK, 5 EGR_STUCK, 6 VGT_STUCK, 7 SENSOR_P_IM, 8 SENSOR_P_EM, 9 SENSOR_W_C, 10 UNKNOWN) for importers without Enumeration support",
        causality: Causality::Output,
        variability: Variability::Discrete,
        kind: Kind::Integer { min: Some(1), max: Some(10), get: |m: &AirPathFTC| m.out().diagnosis_code, set: None },
    },
    output!(
        227,
        "sensor_bias_hat",
        sensor_bias_hat,
        None,
        "Estimated bias of the isolated sensor in that sensor's unit (Pa for p_im and p_em, kg/s for W_c); 0 when no sensor fault is isolated"
    ),
    Var {
        vr: 300,
        name: "algorithm",
        description: "Control algorithm",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Enumeration {
            type_name: "Algorithm",
            items: ALGORITHM_ITEMS,
            get: |m: &AirPathFTC| Algorithm::ALL.iter().position(|a| *a == m.params.algorithm).unwrap_or(0) as i32 + 1,
            set: Some(|m: &mut AirPathFTC, v| {
                let i = enum_index(v, Algorithm::ALL.len(), "algorithm")?;
                m.set_param(|p| p.algorithm = Algorithm::ALL[i])
            }),
        },
    },
    param!(
        301,
        "sample_period",
        [sample_period],
        range::SAMPLE_PERIOD,
        Some("s"),
        "Controller sample period Ts (own sample clock t_k = t0 + k Ts), in [1e-4, 0.1] s"
    ),
    Var {
        vr: 302,
        name: "discretisation",
        description: "Discretisation of the sliding-mode terms (spec section 6)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Enumeration {
            type_name: "Discretisation",
            items: DISCRETISATION_ITEMS,
            get: |m: &AirPathFTC| {
                Discretisation::ALL.iter().position(|a| *a == m.params.discretisation).unwrap_or(0) as i32 + 1
            },
            set: Some(|m: &mut AirPathFTC, v| {
                let i = enum_index(v, Discretisation::ALL.len(), "discretisation")?;
                m.set_param(|p| p.discretisation = Discretisation::ALL[i])
            }),
        },
    },
    Var {
        vr: 303,
        name: "setpoint_source",
        description: "Source of the lambda_O / x_egr set-points",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Enumeration {
            type_name: "SetpointSource",
            items: SETPOINT_SOURCE_ITEMS,
            get: |m: &AirPathFTC| if m.params.setpoint_source == SetpointSource::Map { 1 } else { 2 },
            set: Some(|m: &mut AirPathFTC, v| {
                let i = enum_index(v, 2, "setpoint_source")?;
                m.set_param(|p| p.setpoint_source = if i == 0 { SetpointSource::Map } else { SetpointSource::Inputs })
            }),
        },
    },
    // Integer mirrors of the three Enumerations, for importers that ignore Enumeration
    // variables (the FMI Library used by libcosim/OSP: "FMI 2.0 Enumeration variable type not
    // supported, variable ... will be ignored"). Same values, same field.
    Var {
        vr: 362,
        name: "algorithm_code",
        description: "Integer mirror of algorithm (1 STA, 2 VGSTA, 3 CESTA, 4 CESTA_L2, 5 ISM, 6 ISM_ADAPTIVE, 7 PI) for importers without Enumeration support",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            min: Some(1),
            max: Some(7),
            get: |m: &AirPathFTC| Algorithm::ALL.iter().position(|a| *a == m.params.algorithm).unwrap_or(0) as i32 + 1,
            set: Some(|m: &mut AirPathFTC, v| {
                let i = enum_index(v, Algorithm::ALL.len(), "algorithm_code")?;
                m.set_param(|p| p.algorithm = Algorithm::ALL[i])
            }),
        },
    },
    Var {
        vr: 363,
        name: "discretisation_code",
        description: "Integer mirror of discretisation (1 EULER, 2 BOUNDARY_LAYER, 3 IMPLICIT) for importers without Enumeration support",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            min: Some(1),
            max: Some(3),
            get: |m: &AirPathFTC| {
                Discretisation::ALL.iter().position(|a| *a == m.params.discretisation).unwrap_or(0) as i32 + 1
            },
            set: Some(|m: &mut AirPathFTC, v| {
                let i = enum_index(v, Discretisation::ALL.len(), "discretisation_code")?;
                m.set_param(|p| p.discretisation = Discretisation::ALL[i])
            }),
        },
    },
    Var {
        vr: 364,
        name: "setpoint_source_code",
        description: "Integer mirror of setpoint_source (1 MAP, 2 INPUTS) for importers without Enumeration support",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            min: Some(1),
            max: Some(2),
            get: |m: &AirPathFTC| if m.params.setpoint_source == SetpointSource::Map { 1 } else { 2 },
            set: Some(|m: &mut AirPathFTC, v| {
                let i = enum_index(v, 2, "setpoint_source_code")?;
                m.set_param(|p| p.setpoint_source = if i == 0 { SetpointSource::Map } else { SetpointSource::Inputs })
            }),
        },
    },
    param!(
        304,
        "eps_bl",
        [eps_bl],
        range::EPS_BL,
        None,
        "Boundary-layer width eps in normalised units (sign(s) -> sat(s/eps))"
    ),
    param!(
        305,
        "tau",
        [tau],
        range::TAU,
        Some("s"),
        "Reduced-model turbo time constant tau (spec section 2: constant 0.08 s)"
    ),
    param!(
        306,
        "tau_f",
        [tau_f],
        range::TAU_F,
        Some("s"),
        "Set-point prefilter time constant (derivative fed forward)"
    ),
    param!(307, "w_scale", [w_scale], range::W_SCALE, Some("kg/s"), "Normalisation of s1 = (W_c - W_c_ref)/w_scale"),
    param!(308, "p_scale", [p_scale], range::P_SCALE, Some("Pa"), "Normalisation of s2 = (p_em - p_em_ref)/p_scale"),
    param!(309, "sta_k1[1]", [sta_k1[0]], range::GAIN, None, "STA/CESTA gain k1 of the W_c channel (normalised)"),
    param!(310, "sta_k1[2]", [sta_k1[1]], range::GAIN, None, "STA/CESTA gain k1 of the p_em channel"),
    param!(311, "sta_k2[1]", [sta_k2[0]], range::GAIN, None, "STA/CESTA gain k2 of the W_c channel"),
    param!(312, "sta_k2[2]", [sta_k2[1]], range::GAIN, None, "STA/CESTA gain k2 of the p_em channel"),
    param!(313, "vg_eps", [vg_eps], range::VG_EPS_BETA, None, "VGSTA epsilon (thesis 5.23)"),
    param!(314, "vg_beta", [vg_beta], range::VG_EPS_BETA, None, "VGSTA beta (thesis 5.23)"),
    param!(315, "vg_delta", [vg_delta], range::GAIN, None, "VGSTA delta (thesis 5.23)"),
    param!(316, "vg_k3", [vg_k3], range::GAIN0, None, "VGSTA linear gain k3 (thesis 5.16)"),
    param!(317, "vg_delta_bar[1]", [vg_delta_bar[0]], range::VG_DELTA_BAR, None, "VGSTA EGR fault bound in rho2"),
    param!(318, "vg_delta_bar[2]", [vg_delta_bar[1]], range::VG_DELTA_BAR, None, "VGSTA VGT fault bound in rho2"),
    param!(319, "vg_k1_max", [vg_k1_max], range::VG_K1_MAX, None, "Cap of the VGSTA gain k1"),
    param!(320, "ism_lambda", [ism_lambda], range::GAIN, Some("1/s"), "ISM Lambda"),
    param!(321, "ism_m", [ism_m], range::GAIN, None, "ISM M"),
    param!(322, "ism_sigma", [ism_sigma], range::ISM_SIGMA, Some("1/s"), "ISM sigma (leakage of the integral)"),
    param!(323, "pi_kp[1]", [pi_kp[0]], range::GAIN0, Some("1/s"), "PI proportional gain, W_c channel"),
    param!(324, "pi_kp[2]", [pi_kp[1]], range::GAIN0, Some("1/s"), "PI proportional gain, p_em channel"),
    param!(325, "pi_ki[1]", [pi_ki[0]], range::GAIN0, None, "PI integral gain, W_c channel [1/s2]"),
    param!(326, "pi_ki[2]", [pi_ki[1]], range::GAIN0, None, "PI integral gain, p_em channel [1/s2]"),
    param!(327, "gamma[1]", [gamma[0]], range::GAIN0, Some("1/s"), "Adaptation gain of Delta_hat_egr (normalised law)"),
    param!(328, "gamma[2]", [gamma[1]], range::GAIN0, Some("1/s"), "Adaptation gain of Delta_hat_vgt"),
    param!(329, "phi0", [phi0], range::PHI0, None, "Regressor normalisation phi0"),
    param!(330, "delta_min", [delta_min], range::DELTA_MIN, None, "Projection lower bound of Delta_hat"),
    param!(331, "delta_max", [delta_max], range::DELTA_MAX, None, "Projection upper bound of Delta_hat"),
    param!(
        332,
        "fdi_threshold[1]",
        [fdi_threshold[0]],
        range::FDI_THRESHOLD,
        None,
        "Detection threshold on |Delta_hat_egr|"
    ),
    param!(
        333,
        "fdi_threshold[2]",
        [fdi_threshold[1]],
        range::FDI_THRESHOLD,
        None,
        "Detection threshold on |Delta_hat_vgt|"
    ),
    param!(334, "fdi_hold", [fdi_hold], range::HOLD, Some("s"), "Detection hold time"),
    param!(335, "fdi_gate", [fdi_gate], range::HOLD, Some("s"), "Detection gated for this long after a set-point step"),
    param!(
        336,
        "leak_threshold",
        [leak_threshold],
        range::LEAK_THRESHOLD,
        Some("kg/s"),
        "Leak detection threshold on leak_hat_egr"
    ),
    param!(
        337,
        "leak_window",
        [leak_window],
        range::LEAK_WINDOW,
        Some("s"),
        "Forgetting window of the leak regression (excess EGR flow from the intake balance on nominal valve flow and a constant)"
    ),
    param!(
        338,
        "leak_ridge",
        [leak_ridge],
        range::LEAK_RIDGE,
        None,
        "Ridge weight of the additive leak in the regression (prefers the multiplicative explanation when the data cannot tell them apart)"
    ),
    param!(340, "u_egr_min", [u_egr_min], range::U_EGR, Some("%"), "Lower EGR command limit"),
    param!(
        341,
        "u_egr_max",
        [u_egr_max],
        range::U_EGR,
        Some("%"),
        "Upper EGR command limit (f_egr is flat above 80.06 %)"
    ),
    param!(342, "u_vgt_min", [u_vgt_min], range::U_VGT, Some("%"), "Lower VGT command limit"),
    param!(343, "u_vgt_max", [u_vgt_max], range::U_VGT, Some("%"), "Upper VGT command limit"),
    param!(
        344,
        "u_egr_start",
        [u_egr_start],
        range::U_EGR,
        Some("%"),
        "Bumpless start EGR position (output before the first sample; the integrators start so that the first command equals it)"
    ),
    param!(345, "u_vgt_start", [u_vgt_start], range::U_VGT, Some("%"), "Bumpless start VGT position"),
    param!(
        346,
        "pem_bracket_min",
        [pem_bracket_min],
        range::PEM_BRACKET_MIN,
        None,
        "Lower clamp of the bracket in the p_em^d formula (spec section 1)"
    ),
    param!(
        347,
        "step_n_e",
        [step_n_e],
        range::STEP_N_E,
        Some("rpm"),
        "A change of n_e above this in one sample counts as a set-point step (FDI gating)"
    ),
    param!(
        348,
        "step_u_delta",
        [step_u_delta],
        range::STEP_U_DELTA,
        Some("mg/cycle"),
        "A change of u_delta above this in one sample counts as a set-point step"
    ),
    param!(
        349,
        "step_rel",
        [step_rel],
        range::STEP_REL,
        None,
        "A relative change of the raw W_c^d or p_em^d above this in one sample counts as a set-point step"
    ),
    param!(
        350,
        "tau_op",
        [tau_op],
        range::TAU_OP,
        Some("s"),
        "Time constant of the n_e / u_delta filter of the reduced-model drift (0 = off)"
    ),
    param!(
        351,
        "sat_hyst",
        [sat_hyst],
        range::SAT_HYST,
        Some("%"),
        "Saturation hysteresis: a saturated actuator leaves the reallocated mode when its demand is this far inside its range"
    ),
    param!(352, "rate_egr", [rate_egr], range::RATE, None, "Slew-rate limit of the EGR command [%/s] (0 = off)"),
    param!(353, "rate_vgt", [rate_vgt], range::RATE, None, "Slew-rate limit of the VGT command [%/s] (0 = off)"),
    Var {
        vr: 354,
        name: "freeze_all",
        description: "Under saturation adapt only from the served row, and freeze both fault estimates during set-point transients",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Boolean {
            get: |m: &AirPathFTC| m.params.freeze_all,
            set: Some(|m: &mut AirPathFTC, v| m.set_param(|p| p.freeze_all = v)),
        },
    },
    param!(355, "cesta_k1[1]", [cesta_k1[0]], range::GAIN, None, "STA gain k1 of CESTA / CESTA_L2, W_c channel"),
    param!(356, "cesta_k1[2]", [cesta_k1[1]], range::GAIN, None, "STA gain k1 of CESTA / CESTA_L2, p_em channel"),
    param!(
        357,
        "cesta_k2[1]",
        [cesta_k2[0]],
        range::GAIN,
        None,
        "STA gain k2 of CESTA / CESTA_L2 (and K2 of the 6.13 law), W_c channel"
    ),
    param!(358, "cesta_k2[2]", [cesta_k2[1]], range::GAIN, None, "STA gain k2 of CESTA / CESTA_L2, p_em channel"),
    param!(359, "isma_m", [isma_m], range::GAIN, None, "M of ISM_ADAPTIVE"),
    param!(
        360,
        "leak_delta_max",
        [leak_delta_max],
        range::LEAK_DELTA_MAX,
        None,
        "The leak hypothesis needs the regression's multiplicative part |Delta_ls| <= this"
    ),
    param!(
        361,
        "leak_reset",
        [leak_reset],
        range::LEAK_RESET,
        Some("kg/s"),
        "Prediction error of the leak regression that restarts it (fault onset)"
    ),
    param!(
        365,
        "lambda_min",
        [lambda_min],
        range::LAMBDA_MIN,
        None,
        "Smoke limit: lowest oxygen/fuel ratio lambda_O that the fuel limit u_delta_max allows"
    ),
    param!(
        366,
        "fdi_gate_rel",
        [fdi_gate_rel],
        range::FDI_GATE_REL,
        None,
        "Detection also gated while the prefiltered W_c_ref or p_em_ref lags its raw target by more than this (relative; ramps, start-up)"
    ),
    param!(
        367,
        "bumpless_v_max",
        [bumpless_v_max],
        range::BUMPLESS_V_MAX,
        None,
        "Bound of the start-up sdot that the bumpless integrator initialisation reproduces (normalised units/s); beyond it the start positions are taken as not the plant's"
    ),
    param!(370, "diag_tau", [diag_tau], range::DIAG_TAU, Some("s"), "Diagnosis residual filter time constant"),
    param!(
        371,
        "diag_drift[1]",
        [diag_drift[0]],
        range::DIAG_DRIFT,
        Some("kg/s"),
        "Diagnosis CUSUM drift of r_comp (largest fault-free residual level)"
    ),
    param!(
        372,
        "diag_drift[2]",
        [diag_drift[1]],
        range::DIAG_DRIFT,
        Some("kg/s"),
        "Diagnosis CUSUM drift of r_turbo (largest fault-free residual level)"
    ),
    param!(
        373,
        "diag_drift[3]",
        [diag_drift[2]],
        range::DIAG_DRIFT,
        Some("kg/s"),
        "Diagnosis CUSUM drift of r_turbo_map (largest fault-free residual level)"
    ),
    param!(
        374,
        "diag_drift[4]",
        [diag_drift[3]],
        range::DIAG_DRIFT,
        Some("kg/s"),
        "Diagnosis CUSUM drift of r_egr (largest fault-free residual level)"
    ),
    param!(
        375,
        "diag_drift[5]",
        [diag_drift[4]],
        range::DIAG_DRIFT,
        Some("kg/s"),
        "Diagnosis CUSUM drift of r_vgt (largest fault-free residual level)"
    ),
    param!(
        376,
        "diag_alarm[1]",
        [diag_alarm[0]],
        range::DIAG_DRIFT,
        None,
        "Diagnosis CUSUM threshold of r_comp [kg/s s]"
    ),
    param!(
        377,
        "diag_alarm[2]",
        [diag_alarm[1]],
        range::DIAG_DRIFT,
        None,
        "Diagnosis CUSUM threshold of r_turbo [kg/s s]"
    ),
    param!(
        378,
        "diag_alarm[3]",
        [diag_alarm[2]],
        range::DIAG_DRIFT,
        None,
        "Diagnosis CUSUM threshold of r_turbo_map [kg/s s]"
    ),
    param!(
        379,
        "diag_alarm[4]",
        [diag_alarm[3]],
        range::DIAG_DRIFT,
        None,
        "Diagnosis CUSUM threshold of r_egr [kg/s s]"
    ),
    param!(
        380,
        "diag_alarm[5]",
        [diag_alarm[4]],
        range::DIAG_DRIFT,
        None,
        "Diagnosis CUSUM threshold of r_vgt [kg/s s]"
    ),
    param!(
        381,
        "diag_fit_sigma[1]",
        [diag_fit_sigma[0]],
        range::DIAG_FIT_SIGMA,
        Some("kg/s"),
        "Noise level of the filtered EGR path residual in the fault-model tests"
    ),
    param!(
        382,
        "diag_fit_sigma[2]",
        [diag_fit_sigma[1]],
        range::DIAG_FIT_SIGMA,
        Some("kg/s"),
        "Noise level of the filtered VGT path residual in the fault-model tests"
    ),
    Var {
        vr: 383,
        name: "diag_ftc",
        description: "Diagnosis fault tolerance: an isolated sensor bias is removed from that measurement (virtual sensor), a stuck valve is held",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Boolean {
            get: |m: &AirPathFTC| m.params.diag_ftc,
            set: Some(|m: &mut AirPathFTC, v| m.set_param(|p| p.diag_ftc = v)),
        },
    },
    Var {
        vr: 630,
        name: "diag_r_comp",
        description: "Diagnosis residual r_comp (filtered, docs/diagnosis.md)",
        causality: Causality::Local,
        variability: Variability::Continuous,
        kind: Kind::Real {
            unit: Some("kg/s"),
            min: None,
            max: None,
            get: |m: &AirPathFTC| m.out().diag_r[0],
            set: None,
        },
    },
    Var {
        vr: 631,
        name: "diag_r_turbo",
        description: "Diagnosis residual r_turbo (filtered, docs/diagnosis.md)",
        causality: Causality::Local,
        variability: Variability::Continuous,
        kind: Kind::Real {
            unit: Some("kg/s"),
            min: None,
            max: None,
            get: |m: &AirPathFTC| m.out().diag_r[1],
            set: None,
        },
    },
    Var {
        vr: 632,
        name: "diag_r_turbo_map",
        description: "Diagnosis residual r_turbo_map (filtered, docs/diagnosis.md)",
        causality: Causality::Local,
        variability: Variability::Continuous,
        kind: Kind::Real {
            unit: Some("kg/s"),
            min: None,
            max: None,
            get: |m: &AirPathFTC| m.out().diag_r[2],
            set: None,
        },
    },
    Var {
        vr: 633,
        name: "diag_r_egr",
        description: "Diagnosis residual r_egr (filtered, docs/diagnosis.md)",
        causality: Causality::Local,
        variability: Variability::Continuous,
        kind: Kind::Real {
            unit: Some("kg/s"),
            min: None,
            max: None,
            get: |m: &AirPathFTC| m.out().diag_r[3],
            set: None,
        },
    },
    Var {
        vr: 634,
        name: "diag_r_vgt",
        description: "Diagnosis residual r_vgt (filtered, docs/diagnosis.md)",
        causality: Causality::Local,
        variability: Variability::Continuous,
        kind: Kind::Real {
            unit: Some("kg/s"),
            min: None,
            max: None,
            get: |m: &AirPathFTC| m.out().diag_r[4],
            set: None,
        },
    },
    local!(
        635,
        "diag_delta_egr",
        diag_delta_egr,
        None,
        "Diagnosis estimate of the EGR flow gain fault (0 unless EGR_FLOW is isolated)"
    ),
    local!(
        636,
        "diag_delta_vgt",
        diag_delta_vgt,
        None,
        "Diagnosis estimate of the VGT flow gain fault (0 unless VGT_FLOW is isolated)"
    ),
    local!(
        637,
        "diag_leak",
        diag_leak,
        Some("kg/s"),
        "Diagnosis estimate of the EGR leak (0 unless EGR_LEAK is isolated)"
    ),
    local!(600, "s1", s1, None, "Normalised sliding variable s1"),
    local!(601, "s2", s2, None, "Normalised sliding variable s2"),
    local!(602, "z1", z1, None, "Integrator state of row 1 (STA z, ISM z_I or PI)"),
    local!(603, "z2", z2, None, "Integrator state of row 2"),
    local!(604, "v1", v1, None, "Desired ds1/dt (normalised)"),
    local!(605, "v2", v2, None, "Desired ds2/dt (normalised)"),
    local!(606, "eta_cmt", eta_cmt, None, "Scheduled eta_c eta_tm on the measured signals"),
    local!(607, "eta_cmt_ref", eta_cmt_ref, None, "eta_c eta_tm at the set-point"),
    local!(608, "a", a, Some("1/s"), "Reduced-model a (thesis 5.11)"),
    local!(609, "b", b, Some("1/s"), "Reduced-model b (corrected, spec section 1)"),
    local!(610, "k1_1", k1_1, None, "k1 gain of row 1 in use (VGSTA variable gain)"),
    local!(611, "k1_2", k1_2, None, "k1 gain of row 2 in use"),
    local!(612, "W_c_ref_raw", W_c_ref_raw, Some("kg/s"), "Unfiltered W_c^d"),
    local!(613, "p_em_ref_raw", p_em_ref_raw, Some("Pa"), "Unfiltered p_em^d"),
    local!(614, "W_egr_cmd", W_egr_cmd, Some("kg/s"), "Nominal EGR valve flow of the command"),
    local!(615, "W_t_cmd", W_t_cmd, Some("kg/s"), "Nominal turbine flow of the command"),
    local!(616, "W_egr_meas", W_egr_meas, Some("kg/s"), "EGR flow from the intake-manifold balance (filtered)"),
    Var {
        vr: 617,
        name: "fault_egr_type",
        description: "EGR fault type: +1 over-flow, -1 under-flow, 0 none",
        causality: Causality::Local,
        variability: Variability::Discrete,
        kind: Kind::Integer { min: None, max: None, get: |m: &AirPathFTC| m.out().fault_egr_type, set: None },
    },
    Var {
        vr: 618,
        name: "fault_vgt_type",
        description: "VGT fault type: +1 over-flow, -1 under-flow, 0 none",
        causality: Causality::Local,
        variability: Variability::Discrete,
        kind: Kind::Integer { min: None, max: None, get: |m: &AirPathFTC| m.out().fault_vgt_type, set: None },
    },
    Var {
        vr: 619,
        name: "fdi_gated",
        description: "Detection gated (within fdi_gate after a set-point step)",
        causality: Causality::Local,
        variability: Variability::Discrete,
        kind: Kind::Boolean { get: |m: &AirPathFTC| m.out().fdi_gated, set: None },
    },
    Var {
        vr: 620,
        name: "samples",
        description: "Number of controller samples taken",
        causality: Causality::Local,
        variability: Variability::Discrete,
        kind: Kind::Integer {
            min: None,
            max: None,
            get: |m: &AirPathFTC| m.out().samples.min(i32::MAX as u64) as i32,
            set: None,
        },
    },
];

impl Slave for AirPathFTC {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "AirPathFTC",
        model_name: "AirPathFTC",
        description: "Sliding-mode FDI/FTC controller of the EGR/VGT diesel air path (STA, VGSTA, CESTA, ISM with adaptive fault estimation, leak detection, directional anti-windup), sampled at sample_period",
        author: "diesel-airpath-ftc contributors",
        version: env!("CARGO_PKG_VERSION"),
        license: "LGPL-3.0-or-later",
        default_experiment: (0.0, 10.0, 0.01),
    };

    fn variables() -> &'static [Var<Self>] {
        VARIABLES
    }

    fn instantiate(_resource_dir: Option<&Path>, _log: &Logger) -> Result<Self, String> {
        AirPathFTC::new()
    }

    fn setup_experiment(&mut self, start: f64, _stop: Option<f64>, _tol: Option<f64>, _log: &Logger) -> CallResult {
        self.t0 = start;
        Ok(Fmi2Res::Ok)
    }

    fn enter_initialization_mode(&mut self, start: f64, _log: &Logger) -> CallResult {
        self.t0 = start;
        Ok(Fmi2Res::Ok)
    }

    fn exit_initialization_mode(&mut self, start: f64, log: &Logger) -> CallResult {
        self.check_resolution(start).map_err(Failure::error)?;
        self.t0 = start;
        if !self.built || self.ctl.started() {
            self.rebuild().map_err(Failure::error)?;
        }
        self.k = 0;
        log.event(&format!(
            "AirPathFTC: algorithm {}, Ts = {} s, discretisation {:?}, set-points from {:?}",
            self.params.algorithm.name(),
            self.params.sample_period,
            self.params.discretisation,
            self.params.setpoint_source
        ));
        Ok(Fmi2Res::Ok)
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &Logger) -> CallResult {
        let ts = self.params.sample_period;
        let tol = SAMPLE_TOL * ts;
        let end = t + h;
        self.check_resolution(t).and_then(|_| self.check_resolution(end)).map_err(Failure::error)?;
        // A sample clock ahead of the communication time would silently take no samples.
        if self.k > 0 && self.sample_time(self.k - 1) >= t + tol {
            return Err(Failure::error(format!(
                "the controller's sample clock (sample {} at t = {}) is ahead of the communication point t = {t}",
                self.k - 1,
                self.sample_time(self.k - 1)
            )));
        }
        // Sample instants before t (a master that skipped time) are not processed: jump to the
        // first one at or after t in O(1) instead of counting up to it.
        self.k = self.k.max(self.first_sample_from(t - tol));
        let first = self.sample_time(self.k);
        let n = if first >= end - tol { 0.0 } else { ((end - tol - first) / ts).ceil() };
        if n > MAX_SAMPLES_PER_STEP as f64 {
            return Err(Failure::error(format!(
                "a communication step of {h} s holds {n} samples of sample_period = {ts} s, more than the {MAX_SAMPLES_PER_STEP} one doStep may take; use smaller steps"
            )));
        }
        // n + 2 bounds the loop whatever the rounding of t_k (it breaks after about n samples).
        for _ in 0..(n as u64 + 2) {
            let tk = self.sample_time(self.k);
            if tk >= end - tol {
                break;
            }
            self.ctl.step(tk, &self.y);
            self.k += 1;
            self.ctl.check_finite().map_err(|e| {
                Failure::error(format!(
                    "controller sample at t = {tk}: {e} (the parameters or inputs drive the controller out of its numeric range)"
                ))
            })?;
        }
        Ok(Fmi2Res::Ok)
    }

    fn after_deserialize(&mut self) -> Result<(), String> {
        self.params.validate()?;
        if self.ctl.params() != &self.params {
            return Err("the controller's parameters differ from the FMU parameters".to_string());
        }
        // The FMU builds its controller on the plant's published parameter set and exposes no
        // way to change it: any other copy in a state is corrupt.
        if self.ctl.plant_params() != &airpath::Params::default() {
            return Err("the controller's copy of the plant parameters is not the published set".to_string());
        }
        self.check_resolution(self.t0)?;
        let next = self.sample_time(self.k);
        self.check_resolution(next).map_err(|e| format!("sample clock at sample {}: {e}", self.k))?;
        self.ctl.revalidate()?;
        if self.out().samples > self.k {
            return Err(format!(
                "the sample clock (next sample {}) does not match the controller ({} samples taken)",
                self.k,
                self.out().samples
            ));
        }
        let y = &self.y;
        let inputs = [y.n_e, y.u_delta, y.p_im, y.p_em, y.W_c, y.omega_t, y.T_em, y.lambda_O_ref_in, y.x_egr_ref_in];
        if !inputs.iter().all(|v| v.is_finite()) {
            return Err(format!("an input value is not finite: {y:?}"));
        }
        if self.warned >= 1 << 9 {
            return Err(format!("input warning mask {:#x} has bits of no input", self.warned));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent_and_complete() {
        fmi2::variables::check_table(VARIABLES).unwrap();
        for name in [
            "n_e",
            "u_delta",
            "p_im",
            "p_em",
            "W_c",
            "omega_t",
            "T_em",
            "lambda_O_ref_in",
            "x_egr_ref_in",
            "u_egr",
            "u_vgt",
            "lambda_O_ref",
            "x_egr_ref",
            "W_c_ref",
            "p_im_ref",
            "p_em_ref",
            "S_1",
            "S_2",
            "W_egr_dem",
            "W_t_dem",
            "Delta_hat_egr",
            "Delta_hat_vgt",
            "leak_hat_egr",
            "fault_egr",
            "fault_vgt",
            "fault_leak",
            "sat_egr",
            "sat_vgt",
            "algorithm",
            "sample_period",
            "discretisation",
            "setpoint_source",
            "u_egr_start",
            "u_vgt_start",
            "fdi_hold",
            "u_delta_max",
            "lambda_min",
        ] {
            assert!(VARIABLES.iter().any(|v| v.name == name), "{name} missing");
        }
        for v in VARIABLES {
            let range = match v.causality {
                Causality::Input => 100..200,
                Causality::Output => 200..300,
                Causality::Parameter => 300..400,
                _ => 600..700,
            };
            assert!(range.contains(&v.vr), "{} has VR {}", v.name, v.vr);
        }
        assert_eq!(ALGORITHM_ITEMS.len(), Algorithm::ALL.len());
        for (a, (n, _)) in Algorithm::ALL.iter().zip(ALGORITHM_ITEMS) {
            assert_eq!(a.name(), *n);
        }
    }

    /// Sampling on the FMU's own clock: doStep(t, h) processes t ≤ t_k < t + h.
    #[test]
    fn samples_on_its_own_clock() {
        let log = Logger::silent();
        let mut m = AirPathFTC::instantiate(None, &log).unwrap();
        m.set_param(|p| p.sample_period = 0.02).unwrap();
        m.exit_initialization_mode(0.0, &log).unwrap();
        assert_eq!(m.out().samples, 0);
        assert_eq!(m.out().u_egr, m.params.u_egr_start);
        // 10 ms communication steps: a sample at 0, 0.02, 0.04, ...
        let mut counts = vec![];
        for i in 0..10 {
            m.do_step(i as f64 * 0.01, 0.01, &log).unwrap();
            counts.push(m.out().samples);
        }
        assert_eq!(counts, vec![1, 1, 2, 2, 3, 3, 4, 4, 5, 5]);
        // One big step covering several samples: t = 0.1 .. 0.2 holds t_k = 0.10 .. 0.18.
        m.do_step(0.1, 0.1, &log).unwrap();
        assert_eq!(m.out().samples, 10);
        // Out-of-range inputs are clamped to their admissible range, with a warning once.
        let set_p_im = VARIABLES
            .iter()
            .find(|v| v.name == "p_im")
            .and_then(|v| match v.kind {
                Kind::Real { set: Some(s), .. } => Some(s),
                _ => None,
            })
            .unwrap();
        assert!(set_p_im(&mut m, -5.0).unwrap().unwrap().contains("p_im"));
        assert_eq!(m.y.p_im, 1.0);
        assert_eq!(set_p_im(&mut m, -6.0).unwrap(), None, "warned once");
        assert!(m.set_param(|p| p.sta_k1[0] = -1.0).unwrap_err().contains("sta_k1"));
    }

    /// A sample that leaves a non-finite value in the controller is fmi2Error naming it, even
    /// when the commands themselves are finite (clamped positions), never fmi2OK.
    #[test]
    fn a_non_finite_internal_value_after_a_sample_is_an_error() {
        let log = Logger::silent();
        let mut m = AirPathFTC::instantiate(None, &log).unwrap();
        m.exit_initialization_mode(0.0, &log).unwrap();
        m.do_step(0.0, 0.01, &log).unwrap();
        m.ctl.poison_integrator();
        let e = m.do_step(0.01, 0.01, &log).unwrap_err();
        assert!(e.message.contains("not finite") && e.message.contains("t = 0.01"), "{}", e.message);
        assert!(m.out().u_egr.is_finite() && m.out().u_vgt.is_finite(), "the commands alone look fine");
    }

    /// Samples before the communication point are skipped in O(1), with the same result as
    /// counting through them; a sample clock ahead of the communication point is an error.
    #[test]
    fn skipped_and_inconsistent_sample_clocks() {
        let log = Logger::silent();
        let mut m = AirPathFTC::instantiate(None, &log).unwrap();
        m.exit_initialization_mode(0.0, &log).unwrap();
        m.do_step(0.0, 0.01, &log).unwrap();
        // A master that resumes at t = 1000 s (as after fmi2SetFMUstate of a later state of the
        // instance clock): samples 1 .. 99 999 are skipped, 100 000 is taken.
        m.do_step(1000.0, 0.01, &log).unwrap();
        assert_eq!((m.k, m.out().samples), (100_001, 2));
        assert!(m.do_step(5.0, 0.01, &log).unwrap_err().message.contains("ahead"));
        assert_eq!(m.first_sample_from(0.0), 0);
        for x in [0.005, 0.01, 0.0100000001, 123.456, 5e6] {
            let k = m.first_sample_from(x);
            assert!(m.sample_time(k) >= x && (k == 0 || m.sample_time(k - 1) < x), "{x}: {k}");
        }
    }

    #[test]
    fn golden_model_description_is_up_to_date() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription");
        fmi2::model_description::check_golden::<AirPathFTC>(&dir).unwrap();
    }
}
