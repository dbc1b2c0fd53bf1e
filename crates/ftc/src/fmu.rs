//! The FMI binding of the controller: [`AirPathFTC`], its variable table (declared once: value
//! references, names, units, descriptions, getters and setters) and `impl fmi2::Slave`.
//!
//! Value-reference ranges: 1xx inputs, 2xx outputs (at most 17, so that `fmpy simulate
//! --show-plot` can plot them; the set-point, demand and saturation signals that were outputs
//! are locals with their old value references), 3xx parameters, 6xx locals.
//!
//! **Sampling.** The FMU samples on its own clock t_k = t0 + k·Ts (k counted as an integer, so
//! there is no drift): `fmi2DoStep(t, h)` processes every t_k with t ≤ t_k < t + h (tolerance
//! 1e-6·Ts) with the inputs currently set; the outputs hold the latest sample's values, and
//! before the first sample they are the bumpless start values (u_egr_start, u_vgt_start). A
//! master that sets y(t), calls the controller's doStep(t, h) and reads u therefore gets
//! u(t_k) computed from y(t_k). `do_step` does not allocate.

#![allow(non_snake_case)]

use std::path::Path;

use fmi2::{CallResult, Failure, Fmi2Res, Logger, ModelInfo, Parameterised, SetResult, Slave, Var};
use serde::{Deserialize, Serialize};

use crate::controller::{Controller, Measurements, Output};
use crate::params::Params;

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

/// The start values of the inputs: DieselAirPath's steady state at n_e = 1500 rpm, u_delta =
/// 120 mg/cycle under the default controller's own commands (u_egr = 40 %, u_vgt = 25 %: the
/// state the reference run of `xtask::reference::controller_closed_loop` holds before its fault),
/// so that the FMU run alone with its start values (the DefaultExperiment) shows the controller
/// holding that operating point without a false alarm.
pub const START_INPUTS: Measurements = Measurements {
    n_e: 1500.0,
    u_delta: 120.0,
    p_im: 209268.89,
    p_em: 259239.75,
    W_c: 0.25716058,
    omega_t: 7818.8898,
    T_em: 701.56974,
    lambda_O_ref_in: 2.0,
    x_egr_ref_in: 0.25,
};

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
        Ok(AirPathFTC { params, ctl, y: START_INPUTS, t0: 0.0, k: 0, built: true, warned: 0 })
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
    fn set_input(&mut self, idx: usize, v: f64, f: impl FnOnce(&mut Measurements, f64)) -> SetResult {
        let (lo, hi) = INPUT_RANGES[idx];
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
        let name = SIGNALS[idx].name;
        Ok(Some(format!(
            "input {name} = {v} is outside its admissible range [{lo}, {hi}] and is clamped to it; warned once"
        )))
    }
}

/// The admissible range of each input, in value-reference order: the inputs are the first rows
/// of [`SIGNALS`] (declared as min/max; a finite value outside is clamped to it, with a warning
/// the first time).
const INPUT_RANGES: [(f64, f64); 9] = [
    (0.0, 10000.0), // n_e
    (0.0, 1000.0),  // u_delta
    (1.0, 5.0e6),   // p_im
    (1.0, 5.0e6),   // p_em
    (0.0, 10.0),    // W_c
    (0.0, 50000.0), // omega_t
    (1.0, 3000.0),  // T_em
    (0.0, 100.0),   // lambda_O_ref_in
    (0.0, 0.99),    // x_egr_ref_in
];

/// Items of the `Diagnosis` enumeration (value = position + 1 = `diagnosis_code`), in the
/// order of [`crate::diagnosis::Class::ALL`].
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

/// Inputs, outputs and the 2xx locals. The outputs are computed at the samples inside
/// `fmi2DoStep` only: none depends directly on an input (tested:
/// `outputs_have_no_direct_feedthrough`).
const SIGNALS: &[Var<AirPathFTC>] = &[
    Var::input(
        100,
        "n_e",
        Some("rpm"),
        Some(INPUT_RANGES[0]),
        |m| m.y.n_e,
        |m, v| m.set_input(0, v, |y, v| y.n_e = v),
        "Engine speed (exogenous); clamped to [500, 2000] rpm inside",
    ),
    Var::input(
        101,
        "u_delta",
        Some("mg/cycle"),
        Some(INPUT_RANGES[1]),
        |m| m.y.u_delta,
        |m, v| m.set_input(1, v, |y, v| y.u_delta = v),
        "Injected fuel per cycle and cylinder (exogenous); clamped to [1, 250] inside",
    ),
    Var::input(
        102,
        "p_im",
        Some("Pa"),
        Some(INPUT_RANGES[2]),
        |m| m.y.p_im,
        |m, v| m.set_input(2, v, |y, v| y.p_im = v),
        "Measured intake manifold pressure (clamped >= 1.005 p_amb inside, docs/controller.md#measurement-clamps)",
    ),
    Var::input(
        103,
        "p_em",
        Some("Pa"),
        Some(INPUT_RANGES[3]),
        |m| m.y.p_em,
        |m, v| m.set_input(3, v, |y, v| y.p_em = v),
        "Measured exhaust manifold pressure (clamped >= 1.001 p_amb inside)",
    ),
    Var::input(
        104,
        "W_c",
        Some("kg/s"),
        Some(INPUT_RANGES[4]),
        |m| m.y.W_c,
        |m, v| m.set_input(4, v, |y, v| y.W_c = v),
        "Measured compressor mass flow",
    ),
    Var::input(
        105,
        "omega_t",
        Some("rad/s"),
        Some(INPUT_RANGES[5]),
        |m| m.y.omega_t,
        |m, v| m.set_input(5, v, |y, v| y.omega_t = v),
        "Turbocharger speed (for the eta_tm gain scheduling)",
    ),
    Var::input(
        106,
        "T_em",
        Some("K"),
        Some(INPUT_RANGES[6]),
        |m| m.y.T_em,
        |m, v| m.set_input(6, v, |y, v| y.T_em = v),
        "Exhaust manifold temperature (for k2, b and the inversions)",
    ),
    Var::input(
        107,
        "lambda_O_ref_in",
        None,
        Some(INPUT_RANGES[7]),
        |m| m.y.lambda_O_ref_in,
        |m, v| m.set_input(7, v, |y, v| y.lambda_O_ref_in = v),
        "Oxygen/fuel ratio set-point, used when setpoint_source = INPUTS (clamped to [1, 20])",
    ),
    Var::input(
        108,
        "x_egr_ref_in",
        None,
        Some(INPUT_RANGES[8]),
        |m| m.y.x_egr_ref_in,
        |m, v| m.set_input(8, v, |y, v| y.x_egr_ref_in = v),
        "EGR fraction set-point, used when setpoint_source = INPUTS (clamped to [0, 0.6])",
    ),
    Var::output(
        200,
        "u_egr",
        Some("%"),
        |m: &AirPathFTC| m.out().u_egr,
        "EGR valve command (0 closed), within [u_egr_min, u_egr_max]",
    )
    .depends_on(&[]),
    Var::output(201, "u_vgt", Some("%"), |m: &AirPathFTC| m.out().u_vgt, "VGT command (0 closed), within [u_vgt_min, u_vgt_max]")
    .depends_on(&[]),
    Var::local(202, "lambda_O_ref", None, |m| m.out().lambda_O_ref, "lambda_O set-point in use"),
    Var::local(203, "x_egr_ref", None, |m| m.out().x_egr_ref, "x_egr set-point in use"),
    Var::local(
        204,
        "W_c_ref",
        Some("kg/s"),
        |m| m.out().W_c_ref,
        "Prefiltered compressor flow set-point W_c^d (docs/controller.md#set-point-transform)",
    ),
    Var::local(
        205,
        "p_im_ref",
        Some("Pa"),
        |m| m.out().p_im_ref,
        "Prefiltered intake pressure set-point p_im^d (Newton on eta_vol)",
    ),
    Var::local(
        206,
        "p_em_ref",
        Some("Pa"),
        |m| m.out().p_em_ref,
        "Prefiltered exhaust pressure set-point p_em^d (eta_cmt and T_em at the set-point)",
    ),
    Var::local(207, "S_1", None, |m| m.out().S_1, "Relative W_c tracking error (W_c - W_c_ref)/W_c_ref"),
    Var::local(208, "S_2", None, |m| m.out().S_2, "Relative p_em tracking error (p_em - p_em_ref)/p_em_ref"),
    Var::local(209, "W_egr_dem", Some("kg/s"), |m| m.out().W_egr_dem, "Demanded (actual) EGR flow after reallocation"),
    Var::local(210, "W_t_dem", Some("kg/s"), |m| m.out().W_t_dem, "Demanded (actual) turbine flow after reallocation"),
    Var::output(
        211,
        "Delta_hat_egr",
        None,
        |m: &AirPathFTC| m.out().Delta_hat_egr,
        "EGR flow fault estimate (W_act = (1 + Delta) W_nom); 0 for non-adaptive algorithms",
    )
    .depends_on(&[]),
    Var::output(
        212,
        "Delta_hat_vgt",
        None,
        |m: &AirPathFTC| m.out().Delta_hat_vgt,
        "VGT flow fault estimate; 0 for non-adaptive algorithms",
    )
    .depends_on(&[]),
    Var::output(
        213,
        "leak_hat_egr",
        Some("kg/s"),
        |m: &AirPathFTC| m.out().leak_hat_egr,
        "Additive EGR leak estimate (regression of the intake-balance EGR flow excess on the nominal valve flow and a constant)",
    )
    .depends_on(&[]),
    Var::bool_output(
        214,
        "fault_egr",
        |m: &AirPathFTC| m.out().fault_egr,
        "EGR flow fault detected (|Delta_hat_egr| > threshold for the hold time, not gated)",
    )
    .depends_on(&[]),
    Var::bool_output(215, "fault_vgt", |m: &AirPathFTC| m.out().fault_vgt, "VGT flow fault detected")
    .depends_on(&[]),
    Var::bool_output(
        216,
        "fault_leak",
        |m: &AirPathFTC| m.out().fault_leak,
        "Additive EGR leak detected (leak_hat_egr > leak_threshold for the hold time)",
    )
    .depends_on(&[]),
    Var::bool_local(
        217,
        "sat_egr",
        |m| m.out().sat_egr,
        "EGR command saturated (demand outside [u_egr_min, u_egr_max])",
    ),
    Var::bool_local(218, "sat_vgt", |m| m.out().sat_vgt, "VGT command saturated"),
    Var::output(
        219,
        "u_delta_max",
        Some("mg/cycle"),
        |m: &AirPathFTC| m.out().u_delta_max,
        "Smoke limit: the largest fuel that keeps lambda_O >= lambda_min for the oxygen the cylinders receive now (observer of the intake/exhaust oxygen fractions on the measured flows); a master applies min(driver fuel, u_delta_max) to the engine",
    )
    .depends_on(&[]),
    // Diagnosis outputs (docs/diagnosis.md).
    Var::bool_output(
        220,
        "fault_egr_stuck",
        |m: &AirPathFTC| m.out().fault_egr_stuck,
        "EGR valve stuck isolated (detectable only once the command moves away from the stuck position); the valve is then held",
    )
    .depends_on(&[]),
    Var::bool_output(
        221,
        "fault_vgt_stuck",
        |m: &AirPathFTC| m.out().fault_vgt_stuck,
        "VGT stuck isolated (detectable only once the command moves away from the stuck position); the VGT is then held",
    )
    .depends_on(&[]),
    Var::bool_output(
        222,
        "fault_sensor_p_im",
        |m: &AirPathFTC| m.out().fault_sensor_p_im,
        "Bias of the p_im sensor isolated; the controller then uses p_im - sensor_bias_hat",
    )
    .depends_on(&[]),
    Var::bool_output(
        223,
        "fault_sensor_p_em",
        |m: &AirPathFTC| m.out().fault_sensor_p_em,
        "Bias of the p_em sensor isolated; the controller then uses p_em - sensor_bias_hat",
    )
    .depends_on(&[]),
    Var::bool_output(
        224,
        "fault_sensor_W_c",
        |m: &AirPathFTC| m.out().fault_sensor_W_c,
        "Bias of the W_c sensor isolated; the controller then uses W_c - sensor_bias_hat",
    )
    .depends_on(&[]),
    Var {
        vr: 225,
        name: "diagnosis",
        description: "Isolated fault class (UNKNOWN: detected, not yet isolable; see docs/diagnosis.md)",
        causality: fmi2::Causality::Output,
        variability: fmi2::Variability::Discrete,
        depends_on: Some(&[]),
        kind: fmi2::Kind::Enumeration {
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
        causality: fmi2::Causality::Output,
        variability: fmi2::Variability::Discrete,
        depends_on: Some(&[]),
        kind: fmi2::Kind::Integer { min: Some(1), max: Some(10), get: |m: &AirPathFTC| m.out().diagnosis_code, set: None },
    },
    Var::output(
        227,
        "sensor_bias_hat",
        None,
        |m: &AirPathFTC| m.out().sensor_bias_hat,
        "Estimated bias of the isolated sensor in that sensor's unit (Pa for p_im and p_em, kg/s for W_c); 0 when no sensor fault is isolated",
    )
    .depends_on(&[]),
];

/// Locals (value references 6xx).
const LOCALS: &[Var<AirPathFTC>] = &[
    Var::local(600, "s1", None, |m| m.out().s1, "Normalised sliding variable s1"),
    Var::local(601, "s2", None, |m| m.out().s2, "Normalised sliding variable s2"),
    Var::local(602, "z1", None, |m| m.out().z1, "Integrator state of row 1 (STA z, ISM z_I or PI)"),
    Var::local(603, "z2", None, |m| m.out().z2, "Integrator state of row 2"),
    Var::local(604, "v1", None, |m| m.out().v1, "Desired ds1/dt (normalised)"),
    Var::local(605, "v2", None, |m| m.out().v2, "Desired ds2/dt (normalised)"),
    Var::local(606, "eta_cmt", None, |m| m.out().eta_cmt, "Scheduled eta_c eta_tm on the measured signals"),
    Var::local(607, "eta_cmt_ref", None, |m| m.out().eta_cmt_ref, "eta_c eta_tm at the set-point"),
    Var::local(608, "a", Some("1/s"), |m| m.out().a, "Reduced-model a (thesis 5.11)"),
    Var::local(
        609,
        "b",
        Some("1/s"),
        |m| m.out().b,
        "Reduced-model b (corrected bracket, docs/controller.md#output-dynamics-bracket)",
    ),
    Var::local(610, "k1_1", None, |m| m.out().k1_1, "k1 gain of row 1 in use (VGSTA variable gain)"),
    Var::local(611, "k1_2", None, |m| m.out().k1_2, "k1 gain of row 2 in use"),
    Var::local(612, "W_c_ref_raw", Some("kg/s"), |m| m.out().W_c_ref_raw, "Unfiltered W_c^d"),
    Var::local(613, "p_em_ref_raw", Some("Pa"), |m| m.out().p_em_ref_raw, "Unfiltered p_em^d"),
    Var::local(614, "W_egr_cmd", Some("kg/s"), |m| m.out().W_egr_cmd, "Nominal EGR valve flow of the command"),
    Var::local(615, "W_t_cmd", Some("kg/s"), |m| m.out().W_t_cmd, "Nominal turbine flow of the command"),
    Var::local(
        616,
        "W_egr_meas",
        Some("kg/s"),
        |m| m.out().W_egr_meas,
        "EGR flow from the intake-manifold balance (filtered)",
    ),
    Var::integer_local(
        617,
        "fault_egr_type",
        |m| m.out().fault_egr_type,
        "EGR fault type: +1 over-flow, -1 under-flow, 0 none",
    ),
    Var::integer_local(
        618,
        "fault_vgt_type",
        |m| m.out().fault_vgt_type,
        "VGT fault type: +1 over-flow, -1 under-flow, 0 none",
    ),
    Var::bool_local(
        619,
        "fdi_gated",
        |m| m.out().fdi_gated,
        "Detection gated (within fdi_gate after a set-point step)",
    ),
    Var::integer_local(
        620,
        "samples",
        |m| m.out().samples.min(i32::MAX as u64) as i32,
        "Number of controller samples taken",
    ),
    Var::local(
        630,
        "diag_r_comp",
        Some("kg/s"),
        |m| m.out().diag_r[0],
        "Diagnosis residual r_comp (filtered, docs/diagnosis.md)",
    ),
    Var::local(
        631,
        "diag_r_turbo",
        Some("kg/s"),
        |m| m.out().diag_r[1],
        "Diagnosis residual r_turbo (filtered, docs/diagnosis.md)",
    ),
    Var::local(
        632,
        "diag_r_turbo_map",
        Some("kg/s"),
        |m| m.out().diag_r[2],
        "Diagnosis residual r_turbo_map (filtered, docs/diagnosis.md)",
    ),
    Var::local(
        633,
        "diag_r_egr",
        Some("kg/s"),
        |m| m.out().diag_r[3],
        "Diagnosis residual r_egr (filtered, docs/diagnosis.md)",
    ),
    Var::local(
        634,
        "diag_r_vgt",
        Some("kg/s"),
        |m| m.out().diag_r[4],
        "Diagnosis residual r_vgt (filtered, docs/diagnosis.md)",
    ),
    Var::local(
        635,
        "diag_delta_egr",
        None,
        |m| m.out().diag_delta_egr,
        "Diagnosis estimate of the EGR flow gain fault (0 unless EGR_FLOW is isolated)",
    ),
    Var::local(
        636,
        "diag_delta_vgt",
        None,
        |m| m.out().diag_delta_vgt,
        "Diagnosis estimate of the VGT flow gain fault (0 unless VGT_FLOW is isolated)",
    ),
    Var::local(
        637,
        "diag_leak",
        Some("kg/s"),
        |m| m.out().diag_leak,
        "Diagnosis estimate of the EGR leak (0 unless EGR_LEAK is isolated)",
    ),
];

/// The variable table of AirPathFTC.fmu: inputs and outputs, the parameters (declared in
/// [`crate::params`]), the locals; assembled at compile time.
pub static VARIABLES: [Var<AirPathFTC>; fmi2::declare::table_len(PARTS)] = fmi2::declare::concat_table(PARTS);

const PARAMETERS: [Var<AirPathFTC>; Params::ROWS] = Params::variables::<AirPathFTC>();
const PARTS: &[&[Var<AirPathFTC>]] = &[SIGNALS, &PARAMETERS, LOCALS];

impl Parameterised<Params> for AirPathFTC {
    fn parameters(&self) -> &Params {
        &self.params
    }

    fn update_parameters(&mut self, f: &mut dyn FnMut(&mut Params)) -> SetResult {
        self.set_param(f)
    }
}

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
    /// The controller integrates nothing and ignores the tolerance; it declares the plant's
    /// (`airpath` ADAPTIVE default), so a master coupling both FMUs finds one tolerance.
    const DEFAULT_TOLERANCE: Option<f64> = Some(1e-6);

    fn variables() -> &'static [Var<Self>] {
        &VARIABLES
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
    use fmi2::{Causality, Kind};

    #[test]
    fn table_is_consistent_and_complete() {
        fmi2::variables::check_table(&VARIABLES).unwrap();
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
        for v in VARIABLES.iter() {
            let ok = match v.causality {
                Causality::Input => (100..200).contains(&v.vr),
                Causality::Output => (200..300).contains(&v.vr),
                Causality::Parameter => (300..400).contains(&v.vr),
                // the signals that were outputs before issue 13 kept their value references
                _ => (200..300).contains(&v.vr) || (600..700).contains(&v.vr),
            };
            assert!(ok, "{} has VR {}", v.name, v.vr);
        }
        for (i, range) in INPUT_RANGES.iter().enumerate() {
            let v = &SIGNALS[i];
            assert_eq!(v.causality, Causality::Input, "{}", v.name);
            assert!(matches!(v.kind, Kind::Real { min, max, .. } if (min, max) == (Some(range.0), Some(range.1))));
        }
        // fmpy plots every output in its own row and plotly refuses more than 17 rows: the 9
        // command/estimate/flag outputs and the 8 diagnosis outputs
        let outputs = VARIABLES.iter().filter(|v| v.causality == Causality::Output).count();
        assert_eq!(outputs, 17);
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

    /// The outputs change only at the samples inside doStep: setting an input and reading the
    /// outputs without a step gives the old values (ModelStructure `dependencies=""`).
    #[test]
    fn outputs_have_no_direct_feedthrough() {
        let log = Logger::silent();
        let outputs: Vec<_> = VARIABLES.iter().filter(|v| v.causality == Causality::Output).collect();
        assert!(outputs.iter().all(|v| v.depends_on == Some(&[])), "every output declares no dependency");
        let mut m = AirPathFTC::instantiate(None, &log).unwrap();
        m.y = Measurements { n_e: 1500.0, u_delta: 120.0, p_im: 1.6e5, p_em: 1.9e5, W_c: 0.2, ..m.y };
        m.exit_initialization_mode(0.0, &log).unwrap();
        for k in 0..20 {
            m.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
        }
        assert_eq!(fmi2::declare::check_feedthrough(&m).unwrap(), vec![]);
        // negative control: a step after the input change does change the commands
        let mut n = m.clone();
        n.y.p_em *= 1.1;
        n.do_step(0.2, 0.01, &log).unwrap();
        assert_ne!(n.out().u_vgt, m.out().u_vgt);
    }

    #[test]
    fn golden_model_description_is_up_to_date() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription");
        fmi2::model_description::check_golden::<AirPathFTC>(&dir).unwrap();
    }
}
