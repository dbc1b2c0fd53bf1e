//! The FMI binding of the plant: [`DieselAirPath`], its variable table (declared once: value
//! references, names, units, descriptions, getters and setters) and `impl fmi2::Slave`.
//!
//! Value-reference ranges: 1xx inputs, 2xx outputs, 3xx model parameters (the 69 of
//! `wahlstrom_eriksson_params.json`, vectors expanded element by element), 4xx fault
//! parameters, 5xx options, 6xx internal signals (locals).

#![allow(non_snake_case)]

use std::path::Path;

use fmi2::{CallResult, Causality, Failure, Fmi2Res, Kind, Logger, ModelInfo, SetResult, Slave, Var, Variability};
use serde::{Deserialize, Serialize};

use crate::dynamics::{INPUT_LIMITS, INPUT_NAMES, Signals};
use crate::plant::{Measured, Plant};
use crate::solver::{REL_TOL_RANGE, SolverKind};

/// Items of the `solver` Enumeration (value = position + 1, as [`SolverKind::ALL`]).
pub const SOLVER_ITEMS: &[(&str, &str)] = &[
    (
        "RK4",
        "Classical RK4 at the fixed step h_max with the Simulink memory semantics of the cylinder loop (the authors' model; default)",
    ),
    (
        "ADAPTIVE",
        "Rosenbrock-W method ROS34PW2 with error control (relative tolerance: the experiment's, else rel_tol), cylinder loop converged at every evaluation; long communication steps cost what the dynamics need",
    ),
];

fn solver_index(v: i32, name: &str) -> Result<SolverKind, String> {
    let n = SolverKind::ALL.len();
    if v >= 1 && (v as usize) <= n {
        Ok(SolverKind::ALL[v as usize - 1])
    } else {
        Err(format!("{name} must be in 1..={n}, got {v}"))
    }
}

fn solver_value(m: &DieselAirPath) -> i32 {
    SolverKind::ALL.iter().position(|k| *k == m.plant.solver).unwrap_or(0) as i32 + 1
}

/// Phase of the FMU life cycle, as the binding needs it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Phase {
    /// Instantiated, before `fmi2EnterInitializationMode`.
    Instantiated,
    /// In initialization mode: outputs are those of the initial state for the current inputs.
    Initialization,
    /// Stepping.
    Stepping,
}

/// The DieselAirPath FMU: the [`Plant`] plus the cached outputs of the last evaluation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DieselAirPath {
    plant: Plant,
    /// True signals of the last evaluation.
    out: Signals,
    /// Measured (sensor-biased) and true p_im, p_em, W_c of the last evaluation.
    meas: Measured,
    phase: Phase,
    /// Whether the plant was initialized for the current parameters and inputs.
    initialized: bool,
    start_time: f64,
    /// Inputs outside their saturation range already warned about (once per input).
    warned: [bool; 4],
}

impl DieselAirPath {
    /// Sets one raw input; a finite value outside the saturation range of spec §4 is accepted
    /// and saturated inside the model, with a warning the first time.
    fn set_input(&mut self, i: usize, v: f64) -> SetResult {
        let mut u = self.plant.inputs;
        match i {
            0 => u.n_e = v,
            1 => u.u_delta = v,
            2 => u.u_egr = v,
            _ => u.u_vgt = v,
        }
        if self.phase == Phase::Stepping {
            self.plant.set_inputs(u);
        } else {
            self.plant.inputs = u;
            self.initialized = false;
        }
        let (lo, hi) = INPUT_LIMITS[i];
        if (v < lo || v > hi) && !self.warned[i] {
            self.warned[i] = true;
            return Ok(Some(format!(
                "input {} = {v} is outside [{lo}, {hi}] and is saturated, as in the model (spec §4); warned once",
                INPUT_NAMES[i]
            )));
        }
        Ok(None)
    }

    /// Computes the outputs and refuses the step (fmi2Error) if any Real variable is not
    /// finite: a parameter set that admits no valid operating point is reported by the call
    /// that produced it, never by a later fmi2GetReal after an fmi2OK.
    fn check_outputs(&mut self, call: &str) -> Result<(), Failure> {
        self.out = self.plant.true_outputs();
        self.meas = self.plant.measured();
        for v in VARIABLES {
            if let Kind::Real { get, .. } = &v.kind {
                let x = get(self);
                if !x.is_finite() {
                    return Err(Failure::error(format!(
                        "{call}: {} = {x} is not finite at t = {} s: the parameters and inputs give no valid operating point",
                        v.name,
                        self.plant.time()
                    )));
                }
            }
        }
        Ok(())
    }

    fn initialize(&mut self, log: &Logger) -> CallResult {
        let report = self.plant.initialize(self.start_time).map_err(Failure::error)?;
        self.check_outputs("initialization")?;
        self.initialized = true;
        let mut res = Fmi2Res::Ok;
        if self.plant.solver == SolverKind::Adaptive {
            log.event(&format!(
                "solver ADAPTIVE (ROS34PW2, cylinder loop converged), relative tolerance {} ({})",
                self.plant.effective_rel_tol(),
                if self.plant.experiment_tol.is_some() { "from fmi2SetupExperiment" } else { "parameter rel_tol" }
            ));
        }
        for w in &report.warnings {
            log.warning(w);
            res = Fmi2Res::Warning;
        }
        if self.plant.init_steady_state {
            log.event(&format!(
                "steady state of the initial inputs reached after {:.3} s simulated (scaled residual {:.2e}, converged: {})",
                report.settle_time, report.residual, report.converged
            ));
            if !report.converged {
                log.warning("the steady-state search stopped at its time limit before converging");
                res = Fmi2Res::Warning;
            }
        }
        Ok(res)
    }
}

macro_rules! input {
    ($vr:expr, $name:expr, $i:expr, $field:ident, $unit:expr, $desc:expr) => {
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
                get: |m: &DieselAirPath| m.plant.inputs.$field,
                set: Some(|m: &mut DieselAirPath, v| m.set_input($i, v)),
            },
        }
    };
}

macro_rules! output {
    ($vr:expr, $name:expr, $get:expr, $unit:expr, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Output,
            variability: Variability::Continuous,
            kind: Kind::Real { unit: $unit, min: None, max: None, get: $get, set: None },
        }
    };
}

macro_rules! local {
    ($vr:expr, $name:expr, $get:expr, $unit:expr, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Local,
            variability: Variability::Continuous,
            kind: Kind::Real { unit: $unit, min: None, max: None, get: $get, set: None },
        }
    };
}

/// A fixed model parameter; the whole parameter set is validated after every change and the
/// change is undone if it is invalid.
macro_rules! param {
    ($i:expr, $vr:expr, $name:expr, [$($f:tt)+], $unit:expr, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            kind: Kind::Real {
                unit: $unit,
                min: Some(crate::params::RANGES[$i].min),
                max: Some(crate::params::RANGES[$i].max),
                get: |m: &DieselAirPath| m.plant.params.$($f)+,
                set: Some(|m: &mut DieselAirPath, v| {
                    let old = m.plant.params.$($f)+;
                    m.plant.params.$($f)+ = v;
                    if let Err(e) = m.plant.params.validate() {
                        m.plant.params.$($f)+ = old;
                        return Err(e);
                    }
                    m.initialized = false;
                    Ok(None)
                }),
            },
        }
    };
}

/// A tunable fault parameter; its lower bound (flow factor 1 + Δ >= 0, leak >= 0) is declared
/// in the table, so the plumbing checks it and modelDescription.xml shows it.
macro_rules! fault {
    ($vr:expr, $name:expr, $f:ident, $unit:expr, $min:expr, $desc:expr) => {
        fault!($vr, $name, $f, $unit, $min, None, $desc)
    };
    ($vr:expr, $name:expr, $f:ident, $unit:expr, $min:expr, $max:expr, $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Parameter,
            variability: Variability::Tunable,
            kind: Kind::Real {
                unit: $unit,
                min: $min,
                max: $max,
                get: |m: &DieselAirPath| m.plant.faults.$f,
                set: Some(|m: &mut DieselAirPath, v| {
                    m.plant.faults.$f = v;
                    Ok(None)
                }),
            },
        }
    };
}

/// A fixed Boolean option of the plant.
macro_rules! flag {
    ($vr:expr, $name:expr, [$($f:tt)+], $desc:expr) => {
        Var {
            vr: $vr,
            name: $name,
            description: $desc,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            kind: Kind::Boolean {
                get: |m: &DieselAirPath| m.plant.$($f)+,
                set: Some(|m: &mut DieselAirPath, v| {
                    m.plant.$($f)+ = v;
                    m.initialized = false;
                    Ok(None)
                }),
            },
        }
    };
}

/// The variable table of DieselAirPath.fmu.
pub static VARIABLES: &[Var<DieselAirPath>] = &[
    input!(
        100,
        "n_e",
        0,
        n_e,
        Some("rpm"),
        "Engine speed; saturated to [500, 2000] rpm inside the model (spec §1.1, §4 row 1)"
    ),
    input!(
        101,
        "u_delta",
        1,
        u_delta,
        Some("mg/cycle"),
        "Injected fuel per cycle and cylinder; saturated to [1, 250] (spec §1.1, §4 row 2)"
    ),
    input!(
        102,
        "u_egr",
        2,
        u_egr,
        Some("%"),
        "EGR valve command (0 closed, 100 open), before the dead time tau_degr; saturated to [0, 100] (spec §1.1, §2.6)"
    ),
    input!(
        103,
        "u_vgt",
        3,
        u_vgt,
        Some("%"),
        "VGT command (0 closed, 100 open), before the dead time tau_dvgt; saturated to [20, 100] (spec §1.1, §2.7)"
    ),
    output!(
        200,
        "p_im",
        |m| m.meas.p_im,
        Some("Pa"),
        "Intake manifold pressure as measured (true value + sensor bias fault_p_im_bias), state 1 (spec §2.9 D1; thesis eq. 4.1)"
    ),
    output!(
        201,
        "p_em",
        |m| m.meas.p_em,
        Some("Pa"),
        "Exhaust manifold pressure as measured (true value + fault_p_em_bias), state 2 (spec D2)"
    ),
    output!(
        202,
        "W_c",
        |m| m.meas.W_c,
        Some("kg/s"),
        "Compressor mass flow as measured (true value + fault_W_c_bias) (spec K5)"
    ),
    output!(203, "p_im_true", |m| m.out.p_im, Some("Pa"), "True intake manifold pressure, state 1 (spec D1)"),
    output!(204, "p_em_true", |m| m.out.p_em, Some("Pa"), "True exhaust manifold pressure, state 2 (spec D2)"),
    output!(205, "W_c_true", |m| m.out.W_c, Some("kg/s"), "True compressor mass flow (spec K5, W_c >= 1e-4)"),
    output!(206, "X_Oim", |m| m.out.X_Oim, None, "O2 mass fraction in the intake manifold, state 3 (spec D3)"),
    output!(207, "X_Oem", |m| m.out.X_Oem, None, "O2 mass fraction in the exhaust manifold, state 4 (spec D4)"),
    output!(208, "omega_t", |m| m.out.omega_t, Some("rad/s"), "Turbocharger speed, state 5 (spec D5)"),
    output!(209, "n_t", |m| m.out.n_t, Some("rpm"), "Turbocharger speed n_t = 30 omega_t / pi (spec §2.10)"),
    output!(
        210,
        "u_egr_act",
        |m| m.out.u_egr_act,
        Some("%"),
        "Effective EGR valve position (spec E1, incl. offset/stuck faults)"
    ),
    output!(
        211,
        "u_vgt_act",
        |m| m.out.u_vgt_act,
        Some("%"),
        "Effective VGT position, state 8 (spec V1, incl. offset/stuck faults)"
    ),
    output!(212, "W_egr", |m| m.out.W_egr, Some("kg/s"), "EGR mass flow incl. flow fault and leak (spec E5)"),
    output!(213, "W_t", |m| m.out.W_t, Some("kg/s"), "Turbine mass flow incl. flow fault (spec V7)"),
    output!(214, "W_ei", |m| m.out.W_ei, Some("kg/s"), "Cylinder gas in-flow (spec C2)"),
    output!(215, "W_eo", |m| m.out.W_eo, Some("kg/s"), "Cylinder gas out-flow W_ei + W_f (spec C4)"),
    output!(216, "W_f", |m| m.out.W_f, Some("kg/s"), "Fuel mass flow (spec C3)"),
    output!(217, "lambda_O", |m| m.out.lambda_O, None, "Oxygen/fuel ratio (spec C5)"),
    output!(218, "x_egr", |m| m.out.x_egr, None, "EGR fraction W_egr/(W_c + W_egr), <= 0.9 (spec §2.10)"),
    output!(219, "M_e", |m| m.out.M_e, Some("N.m"), "Engine torque (spec Q4)"),
    output!(220, "T_em", |m| m.out.T_em, Some("K"), "Exhaust manifold temperature (spec X1)"),
    output!(221, "T_e", |m| m.out.T_e, Some("K"), "Cylinder-out temperature, <= 1500 K (spec T4)"),
    output!(222, "T_c", |m| m.out.T_c, Some("K"), "Compressor-out temperature (spec K8)"),
    output!(
        223,
        "T_1",
        |m| m.out.T_1,
        Some("K"),
        "Cylinder temperature at intake valve closing, memory output (spec T7, §3.1)"
    ),
    output!(224, "x_r", |m| m.out.x_r, None, "Residual gas fraction, memory output (spec T6, §3.1)"),
    output!(225, "P_c", |m| m.out.P_c, Some("W"), "Compressor power (spec K9)"),
    output!(226, "P_tm", |m| m.out.P_tm, Some("W"), "Turbine power times mechanical efficiency (spec V8)"),
    output!(227, "eta_c", |m| m.out.eta_c, None, "Compressor efficiency, >= 0.2 (spec K7)"),
    output!(228, "eta_tm", |m| m.out.eta_tm, None, "Turbine mechanical efficiency in [0.2, 1] (spec V5)"),
    output!(229, "eta_vol", |m| m.out.eta_vol, None, "Volumetric efficiency (spec C1)"),
    output!(230, "BSR", |m| m.out.BSR, None, "Blade speed ratio in [0, 2 BSR_opt] (spec V3)"),
    output!(231, "Pi_c", |m| m.out.Pi_c, None, "Compressor pressure ratio, >= 1 (spec K1)"),
    output!(232, "Pi_t", |m| m.out.Pi_t, None, "Turbine pressure ratio, <= 0.9999 (spec V2)"),
    output!(
        233,
        "n_e_sat",
        |m| m.out.n_e,
        Some("rpm"),
        "Engine speed after the input saturation [500, 2000] (spec §4 row 1)"
    ),
    output!(
        234,
        "u_delta_sat",
        |m| m.out.u_delta,
        Some("mg/cycle"),
        "Injected fuel after the input saturation [1, 250] (spec §4 row 2)"
    ),
    output!(
        235,
        "u_egr_sat",
        |m| m.out.u_egr,
        Some("%"),
        "EGR command after the input saturation [0, 100] (spec §4 row 3)"
    ),
    output!(
        236,
        "u_vgt_sat",
        |m| m.out.u_vgt,
        Some("%"),
        "VGT command after the input saturation [20, 100] (spec §4 row 4)"
    ),
    param!(0, 300, "c_pa", [c_pa], Some("J/(kg.K)"), "Specific heat of air at constant pressure, c_pa [J/(kg K)]"),
    param!(
        1,
        301,
        "c_pe",
        [c_pe],
        Some("J/(kg.K)"),
        "Specific heat of exhaust gas at constant pressure, c_pe [J/(kg K)]"
    ),
    param!(2, 302, "R_a", [R_a], Some("J/(kg.K)"), "Gas constant of air, R_a [J/(kg K)]"),
    param!(3, 303, "R_e", [R_e], Some("J/(kg.K)"), "Gas constant of exhaust gas, R_e [J/(kg K)]"),
    param!(4, 304, "c_va", [c_va], Some("J/(kg.K)"), "Specific heat of air at constant volume, c_va [J/(kg K)]"),
    param!(
        5,
        305,
        "c_ve",
        [c_ve],
        Some("J/(kg.K)"),
        "Specific heat of exhaust gas at constant volume (not used by any equation, spec §1.5), c_ve [J/(kg K)]"
    ),
    param!(6, 306, "gamma_a", [gamma_a], None, "Specific heat ratio of air, γ_a [-]"),
    param!(7, 307, "gamma_e", [gamma_e], None, "Specific heat ratio of exhaust gas, γ_e [-]"),
    param!(
        8,
        308,
        "gamma_c",
        [gamma_c],
        None,
        "Specific heat ratio in the cylinder (ideal Otto efficiency term of W_ig), γ_cyl [-]"
    ),
    param!(9, 309, "T_amb", [T_amb], Some("K"), "Ambient temperature (compressor inlet), T_amb [K]"),
    param!(10, 310, "p_amb", [p_amb], Some("Pa"), "Ambient pressure (compressor inlet, turbine outlet), p_amb [Pa]"),
    param!(11, 311, "V_im", [V_im], Some("m3"), "Intake manifold volume, V_im [m^3]"),
    param!(12, 312, "p_im_Init", [p_im_Init], Some("Pa"), "Initial intake manifold pressure (IC only), p_im(0) [Pa]"),
    param!(13, 313, "T_im", [T_im], Some("K"), "Intake manifold temperature (constant), T_im [K]"),
    param!(14, 314, "V_em", [V_em], Some("m3"), "Exhaust manifold volume, V_em [m^3]"),
    param!(15, 315, "p_em_Init", [p_em_Init], Some("Pa"), "Initial exhaust manifold pressure (IC only), p_em(0) [Pa]"),
    param!(16, 316, "r_c", [r_c], None, "Compression ratio, r_c [-]"),
    param!(17, 317, "V_d", [V_d], Some("m3"), "Displaced volume, V_d [m^3]"),
    param!(18, 318, "q_HV", [q_HV], Some("J/kg"), "Fuel heating value, q_HV [J/kg]"),
    param!(19, 319, "AFs", [AFs], None, "Stoichiometric air/fuel ratio, AFs [-]"),
    param!(20, 320, "n_cyl", [n_cyl], None, "Number of cylinders, n_cyl [-]"),
    param!(21, 321, "T_w", [T_w], Some("K"), "Exhaust pipe wall temperature (spec §2.3, §8), T_w [K]"),
    param!(22, 322, "d_pipe", [d_pipe], Some("m"), "Exhaust pipe diameter, d_pipe [m]"),
    param!(23, 323, "l_pipe", [l_pipe], Some("m"), "Exhaust pipe length, l_pipe [m]"),
    param!(24, 324, "n_pipe", [n_pipe], None, "Number of exhaust pipes, n_pipe [-]"),
    param!(25, 325, "R_c", [R_c], Some("m"), "Compressor blade radius, R_c [m]"),
    param!(26, 326, "c_psi2", [c_psi2], None, "Compressor head parameter offset, c_Ψ2 [-]"),
    param!(27, 327, "c_phi2", [c_phi2], None, "Compressor flow parameter offset, c_Φ2 [-]"),
    param!(
        28,
        328,
        "c_wpsiVec[1]",
        [c_wpsiVec[0]],
        None,
        "Polynomial in ω_t for c_Ψ1 (highest power first), [c_wΨ1, c_wΨ2, c_wΨ3] [-] — element 1"
    ),
    param!(
        29,
        329,
        "c_wpsiVec[2]",
        [c_wpsiVec[1]],
        None,
        "Polynomial in ω_t for c_Ψ1 (highest power first), [c_wΨ1, c_wΨ2, c_wΨ3] [-] — element 2"
    ),
    param!(
        30,
        330,
        "c_wpsiVec[3]",
        [c_wpsiVec[2]],
        None,
        "Polynomial in ω_t for c_Ψ1 (highest power first), [c_wΨ1, c_wΨ2, c_wΨ3] [-] — element 3"
    ),
    param!(
        31,
        331,
        "c_wphiVec[1]",
        [c_wphiVec[0]],
        None,
        "Polynomial in ω_t for c_Φ1 (highest power first), [c_wΦ1, c_wΦ2, c_wΦ3] [-] — element 1"
    ),
    param!(
        32,
        332,
        "c_wphiVec[2]",
        [c_wphiVec[1]],
        None,
        "Polynomial in ω_t for c_Φ1 (highest power first), [c_wΦ1, c_wΦ2, c_wΦ3] [-] — element 2"
    ),
    param!(
        33,
        333,
        "c_wphiVec[3]",
        [c_wphiVec[2]],
        None,
        "Polynomial in ω_t for c_Φ1 (highest power first), [c_wΦ1, c_wΦ2, c_wΦ3] [-] — element 3"
    ),
    param!(
        34,
        334,
        "Q_c[1,1]",
        [Q_c[0][0]],
        None,
        "Compressor efficiency ellipse matrix, Q_c = [[a1, a3], [a3, a2]] [-] — element (1,1)"
    ),
    param!(
        35,
        335,
        "Q_c[1,2]",
        [Q_c[0][1]],
        None,
        "Compressor efficiency ellipse matrix, Q_c = [[a1, a3], [a3, a2]] [-] — element (1,2)"
    ),
    param!(
        36,
        336,
        "Q_c[2,1]",
        [Q_c[1][0]],
        None,
        "Compressor efficiency ellipse matrix, Q_c = [[a1, a3], [a3, a2]] [-] — element (2,1)"
    ),
    param!(
        37,
        337,
        "Q_c[2,2]",
        [Q_c[1][1]],
        None,
        "Compressor efficiency ellipse matrix, Q_c = [[a1, a3], [a3, a2]] [-] — element (2,2)"
    ),
    param!(38, 338, "eta_cmax", [eta_cmax], None, "Maximum compressor efficiency, η_cmax [-]"),
    param!(39, 339, "w_copt", [w_copt], Some("kg/s"), "Compressor flow at optimum efficiency, W_copt [kg/s]"),
    param!(
        40,
        340,
        "pi_copt",
        [pi_copt],
        None,
        "Transformed pressure ratio at optimum compressor efficiency, π_copt [-]"
    ),
    param!(
        41,
        341,
        "c_volVec[1]",
        [c_volVec[0]],
        None,
        "Volumetric efficiency coefficients (of √p_im, √n_e, 1), [c_vol1, c_vol2, c_vol3] [-] — element 1"
    ),
    param!(
        42,
        342,
        "c_volVec[2]",
        [c_volVec[1]],
        None,
        "Volumetric efficiency coefficients (of √p_im, √n_e, 1), [c_vol1, c_vol2, c_vol3] [-] — element 2"
    ),
    param!(
        43,
        343,
        "c_volVec[3]",
        [c_volVec[2]],
        None,
        "Volumetric efficiency coefficients (of √p_im, √n_e, 1), [c_vol1, c_vol2, c_vol3] [-] — element 3"
    ),
    param!(44, 344, "T_1_Init", [T_1_Init], Some("K"), "Initial value of the T_1 memory, T_1(0) [K]"),
    param!(45, 345, "x_r_Init", [x_r_Init], None, "Initial value of the x_r memory, x_r(0) [-]"),
    param!(46, 346, "eta_sc", [eta_sc], None, "Seliger cycle compensation factor, η_sc [-]"),
    param!(47, 347, "x_cv", [x_cv], None, "Fraction of fuel burnt at constant volume, x_cv [-]"),
    param!(
        48,
        348,
        "h_tot",
        [h_tot],
        Some("W/(m2.K)"),
        "Total heat transfer coefficient of the exhaust pipes, h_tot [W/(m^2 K)]"
    ),
    param!(49, 349, "eta_igch", [eta_igch], None, "Combustion chamber efficiency, η_igch [-]"),
    param!(50, 350, "A_egrmax", [A_egrmax], Some("m2"), "Maximum EGR valve effective area, A_egrmax [m^2]"),
    param!(51, 351, "tau_degr", [tau_degr], Some("s"), "EGR actuator dead time, τ_degr [s]"),
    param!(52, 352, "uInit_egr", [uInit_egr], Some("%"), "Initial EGR actuator position / delay output, uInit_egr [%]"),
    param!(
        53,
        353,
        "PI_egropt",
        [PI_egropt],
        None,
        "EGR pressure ratio at optimum flow (tuned parameter, spec §8), Π_egropt [-]"
    ),
    param!(54, 354, "A_vgtmax", [A_vgtmax], Some("m2"), "Maximum VGT effective area, A_vgtmax [m^2]"),
    param!(55, 355, "R_t", [R_t], Some("m"), "Turbine blade radius, R_t [m]"),
    param!(56, 356, "BSR_opt", [BSR_opt], None, "Blade speed ratio at maximum turbine efficiency, BSR_opt [-]"),
    param!(
        57,
        357,
        "c_mVec[1]",
        [c_mVec[0]],
        None,
        "Turbine efficiency curvature law c_m = c_m1 (ω_t - c_m2)^c_m3, [c_m1, c_m2, c_m3] [-, rad/s, -] — element 1"
    ),
    param!(
        58,
        358,
        "c_mVec[2]",
        [c_mVec[1]],
        Some("rad/s"),
        "Turbine efficiency curvature law c_m = c_m1 (ω_t - c_m2)^c_m3, [c_m1, c_m2, c_m3] [-, rad/s, -] — element 2"
    ),
    param!(
        59,
        359,
        "c_mVec[3]",
        [c_mVec[2]],
        None,
        "Turbine efficiency curvature law c_m = c_m1 (ω_t - c_m2)^c_m3, [c_m1, c_m2, c_m3] [-, rad/s, -] — element 3"
    ),
    param!(
        60,
        360,
        "w_tlin",
        [w_tlin],
        Some("rad/s"),
        "Turbo speed below which c_m is linear (spec §2.7 V4), w_tlin [rad/s]"
    ),
    param!(61, 361, "c_mlin", [c_mlin], None, "c_m at w_tlin (linear branch), c_mlin [-]"),
    param!(62, 362, "tau_vgt", [tau_vgt], Some("s"), "VGT actuator time constant, τ_vgt [s]"),
    param!(63, 363, "uInit_vgt", [uInit_vgt], Some("%"), "Initial VGT actuator position / delay output, uInit_vgt [%]"),
    param!(64, 364, "K_t", [K_t], None, "Turbine flow exponent, K_t [-]"),
    param!(65, 365, "c_f1", [c_f1], None, "VGT area ellipse amplitude, c_f1 [-]"),
    param!(66, 366, "c_f2", [c_f2], None, "VGT area ellipse offset, c_f2 [-]"),
    param!(67, 367, "c_vgt1", [c_vgt1], Some("%"), "VGT area ellipse half width, c_vgt1 [%]"),
    param!(68, 368, "c_vgt2", [c_vgt2], Some("%"), "VGT area ellipse centre, c_vgt2 [%]"),
    param!(69, 369, "J_t", [J_t], Some("kg.m2"), "Turbocharger inertia, J_t [kg m^2]"),
    param!(70, 370, "omega_t_Init", [omega_t_Init], Some("rad/s"), "Initial turbo speed, ω_t(0) [rad/s]"),
    param!(
        71,
        371,
        "c_egr[1]",
        [c_egr[0]],
        None,
        "EGR effective area polynomial in ũ_egr [%] (highest power first), [c_egr1, c_egr2, c_egr3] [-] — element 1"
    ),
    param!(
        72,
        372,
        "c_egr[2]",
        [c_egr[1]],
        None,
        "EGR effective area polynomial in ũ_egr [%] (highest power first), [c_egr1, c_egr2, c_egr3] [-] — element 2"
    ),
    param!(
        73,
        373,
        "c_egr[3]",
        [c_egr[2]],
        None,
        "EGR effective area polynomial in ũ_egr [%] (highest power first), [c_egr1, c_egr2, c_egr3] [-] — element 3"
    ),
    param!(74, 374, "eta_tmmax", [eta_tmmax], None, "Maximum turbine mechanical efficiency, η_tm,max [-]"),
    param!(75, 375, "tau_egr1", [tau_egr1], Some("s"), "EGR actuator time constant 1, τ_egr1 [s]"),
    param!(76, 376, "tau_egr2", [tau_egr2], Some("s"), "EGR actuator time constant 2, τ_egr2 [s]"),
    param!(77, 377, "K_egr", [K_egr], None, "EGR actuator overshoot gain, K_egr [-]"),
    param!(78, 378, "tau_dvgt", [tau_dvgt], Some("s"), "VGT actuator dead time, τ_dvgt [s]"),
    param!(79, 379, "X_Oc", [X_Oc], None, "Oxygen mass fraction of fresh air, X_Oc [-]"),
    param!(80, 380, "c_pi", [c_pi], None, "Exponent of the transformed compressor pressure ratio, c_π [-]"),
    param!(
        81,
        381,
        "c_fricVec[1]",
        [c_fricVec[0]],
        Some("bar"),
        "Friction mean effective pressure polynomial in n_e/1000 (highest power first), [c_fric1, c_fric2, c_fric3] [bar] — element 1"
    ),
    param!(
        82,
        382,
        "c_fricVec[2]",
        [c_fricVec[1]],
        Some("bar"),
        "Friction mean effective pressure polynomial in n_e/1000 (highest power first), [c_fric1, c_fric2, c_fric3] [bar] — element 2"
    ),
    param!(
        83,
        383,
        "c_fricVec[3]",
        [c_fricVec[2]],
        Some("bar"),
        "Friction mean effective pressure polynomial in n_e/1000 (highest power first), [c_fric1, c_fric2, c_fric3] [bar] — element 3"
    ),
    fault!(
        400,
        "fault_egr_flow",
        egr_flow,
        None,
        Some(-1.0),
        Some(10.0),
        "EGR flow fault: from fault_egr_flow_time the EGR valve flow is (1 + value) times nominal (+0.1 = 10 % over-flow; thesis §6.4 fault class)"
    ),
    fault!(401, "fault_egr_flow_time", egr_flow_time, Some("s"), None, "Onset time of fault_egr_flow"),
    fault!(
        402,
        "fault_vgt_flow",
        vgt_flow,
        None,
        Some(-1.0),
        Some(10.0),
        "VGT flow fault: from fault_vgt_flow_time the turbine flow W_t is (1 + value) times nominal"
    ),
    fault!(403, "fault_vgt_flow_time", vgt_flow_time, Some("s"), None, "Onset time of fault_vgt_flow"),
    fault!(
        404,
        "fault_egr_leak",
        egr_leak,
        Some("kg/s"),
        Some(0.0),
        Some(1.0),
        "Additive EGR leakage flow, flows even with the valve closed (thesis: 0.065 and 0.07 kg/s)"
    ),
    fault!(405, "fault_egr_leak_time", egr_leak_time, Some("s"), None, "Onset time of fault_egr_leak"),
    fault!(
        406,
        "fault_egr_stuck_time",
        egr_stuck_time,
        Some("s"),
        None,
        "EGR valve jams from this time: its position stays where it was (default: the largest double, never reached, since the time axis is bounded by the resolution check)"
    ),
    fault!(
        407,
        "fault_vgt_stuck_time",
        vgt_stuck_time,
        Some("s"),
        None,
        "VGT jams from this time: its position stays where it was (default: the largest double, never reached)"
    ),
    fault!(
        408,
        "fault_egr_offset",
        egr_offset,
        Some("%"),
        Some(-100.0),
        Some(100.0),
        "Additive offset on the effective EGR position"
    ),
    fault!(409, "fault_egr_offset_time", egr_offset_time, Some("s"), None, "Onset time of fault_egr_offset"),
    fault!(
        410,
        "fault_vgt_offset",
        vgt_offset,
        Some("%"),
        Some(-100.0),
        Some(100.0),
        "Additive offset on the effective VGT position"
    ),
    fault!(411, "fault_vgt_offset_time", vgt_offset_time, Some("s"), None, "Onset time of fault_vgt_offset"),
    fault!(
        412,
        "fault_p_im_bias",
        p_im_bias,
        Some("Pa"),
        Some(-1.0e6),
        Some(1.0e6),
        "Additive bias of the p_im sensor (output p_im; p_im_true is unaffected)"
    ),
    fault!(413, "fault_p_im_bias_time", p_im_bias_time, Some("s"), None, "Onset time of fault_p_im_bias"),
    fault!(
        414,
        "fault_p_em_bias",
        p_em_bias,
        Some("Pa"),
        Some(-1.0e6),
        Some(1.0e6),
        "Additive bias of the p_em sensor"
    ),
    fault!(415, "fault_p_em_bias_time", p_em_bias_time, Some("s"), None, "Onset time of fault_p_em_bias"),
    fault!(416, "fault_W_c_bias", W_c_bias, Some("kg/s"), Some(-1.0), Some(1.0), "Additive bias of the W_c sensor"),
    fault!(417, "fault_W_c_bias_time", W_c_bias_time, Some("s"), None, "Onset time of fault_W_c_bias"),
    Var {
        vr: 500,
        name: "h_max",
        description: "Internal fixed RK4 step (spec §5.4); sub-steps are also cut at dead-time switching instants and fault onsets. Allowed (0, 5 ms]; above 2 ms a warning",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Real {
            unit: Some("s"),
            min: Some(1e-6),
            max: Some(5e-3),
            get: |m: &DieselAirPath| m.plant.h_max,
            set: Some(|m: &mut DieselAirPath, v| {
                m.plant.h_max = v;
                m.initialized = false;
                Ok(None)
            }),
        },
    },
    flag!(
        501,
        "egr_actuator_dynamics",
        [modes.egr_actuator_dynamics],
        "EGR actuator dead time and lags on (Simulink control.u_egract, spec §2.5 E1); off: the saturated command acts directly"
    ),
    flag!(
        502,
        "vgt_actuator_dynamics",
        [modes.vgt_actuator_dynamics],
        "VGT actuator dead time and lag on (Simulink control.u_vgtact, spec §2.7 V1); off: the saturated command acts directly"
    ),
    flag!(
        503,
        "init_steady_state",
        [init_steady_state],
        "Start at the steady state of the initial inputs (spec §3.4 steady_state); false: the Simulink initial conditions (spec §1.2)"
    ),
    flag!(
        504,
        "converged_loop",
        [modes.converged_loop],
        "Solve the cylinder-temperature loop at every evaluation (spec §3.1 option; not Simulink-exact); default false = one iteration with memory"
    ),
    Var {
        vr: 505,
        name: "solver",
        description: "Time integration: RK4 (fixed step h_max, Simulink memory semantics, default) or ADAPTIVE (error-controlled Rosenbrock-W ROS34PW2, cylinder loop converged, relative tolerance of fmi2SetupExperiment else rel_tol)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Enumeration {
            type_name: "Solver",
            items: SOLVER_ITEMS,
            get: solver_value,
            set: Some(|m: &mut DieselAirPath, v| {
                m.plant.solver = solver_index(v, "solver")?;
                m.initialized = false;
                Ok(None)
            }),
        },
    },
    Var {
        vr: 506,
        name: "rel_tol",
        description: "Relative tolerance of the ADAPTIVE solver when fmi2SetupExperiment defines none (absolute tolerances rel_tol times the typical size of each state: 1e5 Pa, 0.2, 1e4 rad/s, 100 %)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Real {
            unit: None,
            min: Some(REL_TOL_RANGE.0),
            max: Some(REL_TOL_RANGE.1),
            get: |m: &DieselAirPath| m.plant.rel_tol,
            set: Some(|m: &mut DieselAirPath, v| {
                m.plant.rel_tol = v;
                m.initialized = false;
                Ok(None)
            }),
        },
    },
    // Integer mirror of the Enumeration, for importers that ignore Enumeration variables (the
    // FMI Library inside libcosim/OSP), as in AirPathFTC.
    Var {
        vr: 507,
        name: "solver_code",
        description: "Integer mirror of solver (1 RK4, 2 ADAPTIVE) for importers without Enumeration support",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            min: Some(1),
            max: Some(2),
            get: solver_value,
            set: Some(|m: &mut DieselAirPath, v| {
                m.plant.solver = solver_index(v, "solver_code")?;
                m.initialized = false;
                Ok(None)
            }),
        },
    },
    local!(600, "u_egr1", |m| m.plant.state().u_egr1, Some("%"), "EGR actuator lag state 1, state 6 (spec §2.6)"),
    local!(601, "u_egr2", |m| m.plant.state().u_egr2, Some("%"), "EGR actuator lag state 2, state 7 (spec §2.6)"),
    local!(602, "f_egr", |m| m.out.f_egr, None, "EGR effective area ratio (spec E2)"),
    local!(603, "Psi_egr", |m| m.out.Psi_egr, None, "EGR pressure-ratio function (spec E4)"),
    local!(604, "f_vgt", |m| m.out.f_vgt, None, "VGT effective area ratio (spec V6)"),
    local!(605, "Phi_c", |m| m.out.Phi_c, None, "Compressor flow coefficient (spec K4)"),
    local!(606, "c_m", |m| m.out.c_m, None, "Turbine efficiency curvature (spec V4)"),
    local!(607, "X_Oe", |m| m.out.X_Oe, None, "Cylinder-out O2 mass fraction (spec C6)"),
    Var {
        vr: 608,
        name: "rhs_evaluations",
        description: "Right-hand-side evaluations made by fmi2DoStep since initialization (solver work: 4 per internal RK4 step; the ADAPTIVE stages and Jacobians)",
        causality: Causality::Local,
        variability: Variability::Discrete,
        kind: Kind::Real {
            unit: None,
            min: None,
            max: None,
            get: |m: &DieselAirPath| m.plant.rhs_evaluations() as f64,
            set: None,
        },
    },
    Var {
        vr: 609,
        name: "solver_steps",
        description: "Internal solver steps accepted since initialization",
        causality: Causality::Local,
        variability: Variability::Discrete,
        kind: Kind::Real {
            unit: None,
            min: None,
            max: None,
            get: |m: &DieselAirPath| m.plant.step_count() as f64,
            set: None,
        },
    },
];

impl Slave for DieselAirPath {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "DieselAirPath",
        model_name: "DieselAirPath",
        description: "Wahlstrom & Eriksson (2011) mean value model of a 6-cylinder Scania diesel engine air path with EGR and VGT, with actuator and sensor fault injection",
        author: "diesel-airpath-ftc contributors",
        version: env!("CARGO_PKG_VERSION"),
        license: "LGPL-3.0-or-later",
        default_experiment: (0.0, 10.0, 0.01),
    };

    fn variables() -> &'static [Var<Self>] {
        VARIABLES
    }

    fn instantiate(_resource_dir: Option<&Path>, _log: &Logger) -> Result<Self, String> {
        let plant = Plant::new();
        let out = plant.true_outputs();
        let meas = plant.measured();
        Ok(DieselAirPath {
            plant,
            out,
            meas,
            phase: Phase::Instantiated,
            initialized: false,
            start_time: 0.0,
            warned: [false; 4],
        })
    }

    fn setup_experiment(&mut self, start: f64, _stop: Option<f64>, tol: Option<f64>, log: &Logger) -> CallResult {
        self.start_time = start;
        self.initialized = false;
        // FMI 2.0 makes the tolerance a hint: the ADAPTIVE solver uses it (within its range);
        // RK4 does not.
        self.plant.experiment_tol = None;
        if let Some(t) = tol {
            let (lo, hi) = REL_TOL_RANGE;
            let used = t.clamp(lo, hi);
            self.plant.experiment_tol = Some(used);
            if used != t {
                log.warning(&format!("tolerance {t} is outside [{lo}, {hi}]; the ADAPTIVE solver uses {used}"));
                return Ok(Fmi2Res::Warning);
            }
            if self.plant.solver == SolverKind::Rk4 {
                log.event(&format!(
                    "tolerance {t} noted but not used: fixed-step RK4 with h_max = {} s (set h_max instead, or solver = ADAPTIVE)",
                    self.plant.h_max
                ));
            }
        }
        Ok(Fmi2Res::Ok)
    }

    fn enter_initialization_mode(&mut self, start: f64, _log: &Logger) -> CallResult {
        self.start_time = start;
        self.phase = Phase::Initialization;
        Ok(Fmi2Res::Ok)
    }

    fn exit_initialization_mode(&mut self, _start: f64, log: &Logger) -> CallResult {
        let r = if self.initialized { Fmi2Res::Ok } else { self.initialize(log)? };
        self.phase = Phase::Stepping;
        Ok(r)
    }

    fn calculate_values(&mut self, log: &Logger) -> CallResult {
        let mut r = Fmi2Res::Ok;
        if self.phase == Phase::Initialization && !self.initialized {
            r = self.initialize(log)?;
        }
        self.out = self.plant.true_outputs();
        self.meas = self.plant.measured();
        Ok(r)
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &Logger) -> CallResult {
        self.plant
            .step_checked(h)
            .map_err(|e| if e.discard { Failure::discard(e.message) } else { Failure::error(e.message) })?;
        self.check_outputs("fmi2DoStep")?;
        Ok(Fmi2Res::Ok)
    }

    fn time_resolution(&self) -> Option<f64> {
        Some(self.plant.h_max)
    }

    /// `do_step` ends with [`DieselAirPath::check_outputs`], which computes every output.
    fn values_current_after_step(&self) -> bool {
        true
    }

    fn after_deserialize(&mut self) -> Result<(), String> {
        self.plant.revalidate()?;
        if !self.start_time.is_finite() {
            return Err(format!("start time {} is not finite", self.start_time));
        }
        if self.phase == Phase::Stepping && !self.plant.is_initialized() {
            return Err("the plant of a stepping FMU is not initialized".to_string());
        }
        // The cached outputs are recomputed from the (validated) state, not trusted.
        self.out = self.plant.true_outputs();
        self.meas = self.plant.measured();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent_and_complete() {
        fmi2::variables::check_table(VARIABLES).unwrap();
        let params = VARIABLES.iter().filter(|v| (300..400).contains(&v.vr)).count();
        assert_eq!(params, 84, "69 parameters, vectors expanded");
        let json: serde_json::Value =
            serde_json::from_str(include_str!("../data/wahlstrom_eriksson_params.json")).unwrap();
        for key in json["parameters"].as_object().unwrap().keys() {
            assert!(
                VARIABLES.iter().any(|v| v.name == key || v.name.starts_with(&format!("{key}["))),
                "parameter {key} is not an FMU variable"
            );
        }
        for name in [
            "n_e",
            "u_delta",
            "u_egr",
            "u_vgt",
            "p_im",
            "p_em",
            "X_Oim",
            "X_Oem",
            "omega_t",
            "n_t",
            "u_egr_act",
            "u_vgt_act",
            "W_c",
            "W_egr",
            "W_t",
            "W_ei",
            "W_f",
            "lambda_O",
            "x_egr",
            "M_e",
            "T_em",
            "T_e",
            "p_im_true",
            "egr_actuator_dynamics",
            "vgt_actuator_dynamics",
            "init_steady_state",
            "h_max",
        ] {
            assert!(VARIABLES.iter().any(|v| v.name == name), "{name} missing");
        }
    }

    #[test]
    fn golden_model_description_is_up_to_date() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription");
        fmi2::model_description::check_golden::<DieselAirPath>(&dir).unwrap();
    }
}
