//! The controller: one sample per [`Controller::step`] call (allocation-free).
//!
//! Per sample (`docs/controller.md#structure-of-one-sample`):
//! 1. λ_O^d, x_egr^d from the map (or the inputs) → W_c^d, W_egr^d, p_im^d, p_em^d (corrected
//!    transform, η_cmt and T_em at the set-point) → τ_f prefilter with derivative feed-forward;
//! 2. the reduced model scheduled on the measured signals (η_cmt = η_c η_tm from the maps);
//! 3. the sliding-mode law → desired ṡ = v → flows U = Gn⁻¹(v − N) (thesis 5.30–5.31);
//! 4. fault compensation U_cmd = (U − [L̂, 0]) / (1 + Δ̂) → positions (thesis 4.28–4.33);
//!    priority reallocation when an actuator saturates;
//! 5. directional conditional integration; adaptation Φ = Gn diag(U_cmd), frozen while
//!    saturated; detection; leak estimate.

use airpath::Params as PlantParams;
use serde::{Deserialize, Serialize};

use crate::adaptation::{adapt, regressor};
use crate::antiwindup::directional;
use crate::diagnosis::{Class, Diagnoser};
use crate::fdi::{Detector, EgrReplica, LeakEstimator, LeakTuning};
use crate::inversion::{Position, egr_position, vgt_position};
use crate::model::{ModelConsts, Operating, Reduced, egr_flow, reduced, vgt_flow, w_ei};
use crate::params::{Algorithm, Discretisation, Params, SetpointSource};
use crate::setpoint::{Prefilter, Targets, Transform, Warm, map_lookup};
use crate::smoke::{Flows, OxygenObserver};
use crate::sta::{LawOut, ism, ism_bumpless_z, pi, sta, sta_bumpless_z, vgsta, vgsta_bumpless_z, vgsta_gains};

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

/// The controller state (everything serialisable for FMU snapshots; no heap).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Controller {
    p: Params,
    plant: PlantParams,
    consts: ModelConsts,
    transform: Transform,
    warm: Warm,
    started: bool,
    filt: Prefilter,
    z: [f64; 2],
    delta: [f64; 2],
    leak: LeakEstimator,
    replica: EgrReplica,
    det: Detector,
    /// Fault diagnosis (docs/diagnosis.md).
    diag: Diagnoser,
    prev_n_e: f64,
    prev_u_delta: f64,
    prev_raw: Targets,
    last_step: f64,
    prev_egr_pos: f64,
    op_f: [f64; 2],
    /// Prefiltered turbo speed at the set-point ω_t^d [rad/s] (turbo-speed correction).
    omega_f: f64,
    prev_sat: [i8; 2],
    /// The fault estimates adapt only once the start-up transient is over (the detection gate
    /// has opened once): far from the set-point the reduced model's error would be learnt as a
    /// fault and then decay slowly.
    adapting: bool,
    /// Intake/exhaust oxygen observer of the smoke limit.
    o2: OxygenObserver,
    out: Output,
}

/// Which estimates adapt, and with which regressor weights, while an actuator is saturated
/// (docs/controller.md#anti-windup, "Estimates under saturation"). The row of a saturated
/// actuator is not served (the reallocation gives it up), so its sliding variable carries no
/// fault information: with `freeze_all` that row is dropped from the weights and only the
/// saturated actuator's estimate freezes, except during a set-point transient (`transient`),
/// where both freeze because the large-signal model error would be learnt as a fault. Without
/// `freeze_all`, each estimate freezes with its own actuator and both rows are used.
pub(crate) fn saturated_adaptation(
    sat: [i8; 2],
    w: [f64; 2],
    freeze_all: bool,
    transient: bool,
) -> ([bool; 2], [f64; 2]) {
    let own = [sat[0] != 0, sat[1] != 0];
    if !freeze_all {
        return (own, w);
    }
    if own[0] || own[1] {
        if transient {
            return ([true, true], w);
        }
        let w = [if own[0] { 0.0 } else { w[0] }, if own[1] { 0.0 } else { w[1] }];
        return (own, w);
    }
    ([false, false], w)
}

/// Checks the plant parameters the controller is built on: [`PlantParams::validate`] and
/// what the controller's own formulas need beyond it (BSR_opt > 0 for the η_tm clamp of
/// plant V3, an EGR dead time of at most [`crate::fdi::TAU_DEGR_MAX`] for the bounded replica).
pub fn check_plant(plant: &PlantParams) -> Result<(), String> {
    plant.validate()?;
    if plant.BSR_opt.is_nan() || plant.BSR_opt <= 0.0 {
        return Err(format!("plant parameter BSR_opt must be > 0, got {}", plant.BSR_opt));
    }
    crate::fdi::EgrReplica::hist_len(plant.tau_degr, crate::params::range::SAMPLE_PERIOD.1)?;
    crate::diagnosis::replica::VgtReplica::hist_len(plant.tau_dvgt, crate::params::range::SAMPLE_PERIOD.1).map(|_| ())
}

/// Measured signals after the safety clamps of docs/controller.md#measurement-clamps.
fn sanitise(pp: &PlantParams, y: &Measurements) -> Operating {
    Operating {
        n_e: y.n_e.clamp(500.0, 2000.0),
        u_delta: y.u_delta.clamp(1.0, 250.0),
        p_im: y.p_im.max(1.005 * pp.p_amb),
        p_em: y.p_em.max(1.001 * pp.p_amb),
        W_c: y.W_c.max(1e-3),
        omega_t: y.omega_t.max(500.0),
        T_em: y.T_em.clamp(300.0, 1500.0),
    }
}

impl Controller {
    /// A controller with parameters `p` (validated) for the plant parameters `plant`.
    pub fn new(p: Params, plant: PlantParams) -> Result<Self, String> {
        p.validate()?;
        check_plant(&plant)?;
        // Before the first sample the smoke limit does not restrict (the largest admissible fuel).
        let out = Output {
            u_egr: p.u_egr_start,
            u_vgt: p.u_vgt_start,
            u_delta_max: 250.0,
            // The FMU Enumeration value of NONE (Enumerations start at 1).
            diagnosis_code: Class::NONE.code() + 1,
            ..Output::default()
        };
        let replica = EgrReplica::new(&plant, p.u_egr_start, p.sample_period)?;
        let diag = Diagnoser::new(&plant, p.u_vgt_start, p.sample_period)?;
        Ok(Controller {
            consts: ModelConsts::new(&plant),
            transform: Transform::new(&plant),
            plant,
            warm: Warm::default(),
            started: false,
            filt: Prefilter::default(),
            z: [0.0; 2],
            delta: [0.0; 2],
            leak: LeakEstimator::default(),
            replica,
            det: Detector::default(),
            diag,
            prev_n_e: 0.0,
            prev_u_delta: 0.0,
            prev_raw: Targets::default(),
            last_step: 0.0,
            prev_egr_pos: p.u_egr_start,
            op_f: [0.0; 2],
            omega_f: 0.0,
            prev_sat: [0; 2],
            adapting: false,
            o2: OxygenObserver::default(),
            out,
            p,
        })
    }

    /// Re-checks a controller deserialized from outside bytes (an FMU state) as completely as
    /// parameters are checked: the parameters by [`Params::validate`], the plant parameters by
    /// [`check_plant`], the constants derived from them recomputed instead of trusted, and every
    /// invariant the sample relies on: the replica history length and head, every float
    /// finite, Δ̂ inside its projection, timers ≥ 0, saturation sides in {−1, 0, 1}, positive
    /// warm-start values and previous targets (divisors).
    pub fn revalidate(&mut self) -> Result<(), String> {
        self.p.validate()?;
        check_plant(&self.plant)?;
        self.consts = ModelConsts::new(&self.plant);
        self.transform = Transform::new(&self.plant);
        self.replica.check(&self.plant, self.p.sample_period)?;
        self.leak.check()?;
        self.det.check()?;
        self.diag.check(&self.plant, self.p.sample_period, &self.p.diag_tuning())?;
        self.check_finite()?;
        if self.out.diagnosis_code != self.out.diagnosis.code() + 1 {
            return Err(format!(
                "diagnosis_code {} does not match diagnosis {:?}",
                self.out.diagnosis_code, self.out.diagnosis
            ));
        }
        for d in self.delta {
            if !(self.p.delta_min..=self.p.delta_max).contains(&d) {
                return Err(format!(
                    "fault estimate {d} is outside its projection [{}, {}]",
                    self.p.delta_min, self.p.delta_max
                ));
            }
        }
        if !self.prev_sat.iter().all(|s| (-1..=1).contains(s)) {
            return Err(format!("saturation sides {:?} are not in {{-1, 0, 1}}", self.prev_sat));
        }
        let w = &self.warm;
        if !(w.p_im > 0.0 && w.p_em > 0.0 && w.omega_t > 0.0 && (0.0..=1.0).contains(&w.x_r) && w.t_1 > 0.0) {
            return Err(format!("the set-point warm start {w:?} is not physical"));
        }
        if self.started
            && !(self.prev_raw.W_c > 0.0
                && self.prev_raw.p_em > 0.0
                && self.filt.y[0] > 0.0
                && self.filt.y[1] > 0.0
                && self.omega_f > 0.0)
        {
            return Err("the previous set-points are not positive".to_string());
        }
        if self.started != (self.out.samples > 0) {
            return Err(format!("started = {} does not match {} samples taken", self.started, self.out.samples));
        }
        if self.adapting && !self.started {
            return Err("the estimates adapt before the first sample".to_string());
        }
        self.o2.check(&self.plant, self.started)?;
        if !(0.0..=crate::smoke::U_DELTA_MAX_CAP).contains(&self.out.u_delta_max) {
            return Err(format!(
                "smoke limit u_delta_max = {} is outside [0, {}]",
                self.out.u_delta_max,
                crate::smoke::U_DELTA_MAX_CAP
            ));
        }
        Ok(())
    }

    /// `Err` naming the first internal value (state or output) that is not finite; checked by
    /// the FMU after every sample, so that a non-finite state never hides behind finite
    /// (clamped) commands.
    pub fn check_finite(&self) -> Result<(), String> {
        let o = &self.out;
        let f = &self.filt;
        let r = &self.prev_raw;
        let named: [(&str, f64); 49] = [
            ("u_egr", o.u_egr),
            ("u_vgt", o.u_vgt),
            ("lambda_O_ref", o.lambda_O_ref),
            ("x_egr_ref", o.x_egr_ref),
            ("W_c_ref", o.W_c_ref),
            ("p_im_ref", o.p_im_ref),
            ("p_em_ref", o.p_em_ref),
            ("W_c_ref_raw", o.W_c_ref_raw),
            ("p_em_ref_raw", o.p_em_ref_raw),
            ("S_1", o.S_1),
            ("S_2", o.S_2),
            ("s1", o.s1),
            ("s2", o.s2),
            ("W_egr_dem", o.W_egr_dem),
            ("W_t_dem", o.W_t_dem),
            ("W_egr_cmd", o.W_egr_cmd),
            ("W_t_cmd", o.W_t_cmd),
            ("Delta_hat_egr", o.Delta_hat_egr),
            ("Delta_hat_vgt", o.Delta_hat_vgt),
            ("leak_hat_egr", o.leak_hat_egr),
            ("W_egr_meas", o.W_egr_meas),
            ("W_egr_nom_act", o.W_egr_nom_act),
            ("leak_delta_ls", o.leak_delta_ls),
            ("z1", o.z1),
            ("z2", o.z2),
            ("v1", o.v1),
            ("v2", o.v2),
            ("eta_cmt", o.eta_cmt),
            ("eta_cmt_ref", o.eta_cmt_ref),
            ("a", o.a),
            ("b", o.b),
            ("k1_1", o.k1_1),
            ("k1_2", o.k1_2),
            ("integrator z[0]", self.z[0]),
            ("integrator z[1]", self.z[1]),
            ("estimate Delta[0]", self.delta[0]),
            ("estimate Delta[1]", self.delta[1]),
            ("operating-point filter n_e", self.op_f[0]),
            ("operating-point filter u_delta", self.op_f[1]),
            ("prefiltered turbo speed", self.omega_f),
            ("last set-point step time", self.last_step),
            ("previous EGR position", self.prev_egr_pos),
            ("previous n_e", self.prev_n_e),
            ("previous u_delta", self.prev_u_delta),
            ("EGR replica position", self.replica.position()),
            ("u_delta_max", o.u_delta_max),
            ("oxygen observer X_Oim", self.o2.x_oim),
            ("oxygen observer X_Oem", self.o2.x_oem),
            ("oxygen observer X_Oim one sample ahead", self.o2.x_oim_next),
        ];
        if let Some((n, v)) = named.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("{n} = {v} is not finite"));
        }
        let w = &self.warm;
        let rest = f.y.iter().chain(f.dy.iter()).chain([
            &r.lambda_O,
            &r.x_egr,
            &r.W_c,
            &r.W_egr,
            &r.W_t,
            &r.p_im,
            &r.p_em,
            &r.eta_cmt,
            &r.T_em,
            &r.omega_t,
        ]);
        if !rest.chain([&w.p_im, &w.p_em, &w.omega_t, &w.x_r, &w.t_1]).all(|v| v.is_finite()) {
            return Err("a set-point prefilter, target or warm-start value is not finite".to_string());
        }
        if !(o.sensor_bias_hat.is_finite() && o.diag_r.iter().all(|v| v.is_finite())) {
            return Err("a diagnosis output is not finite".to_string());
        }
        self.diag.check(&self.plant, self.p.sample_period, &self.p.diag_tuning())?;
        self.leak.check()
    }

    /// Test hook: makes the row-2 integrator non-finite (as denormal scales did, issue 7).
    #[cfg(test)]
    pub(crate) fn poison_integrator(&mut self) {
        self.z[1] = f64::NAN;
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.p
    }

    /// The plant parameters the controller is built on.
    pub fn plant_params(&self) -> &PlantParams {
        &self.plant
    }

    /// The latest outputs (before the first sample: the bumpless start positions).
    pub fn output(&self) -> &Output {
        &self.out
    }

    /// Whether the first sample has been taken.
    pub fn started(&self) -> bool {
        self.started
    }

    /// Back to the state before the first sample (parameters kept).
    pub fn reset(&mut self) {
        let p = self.p.clone();
        let plant = self.plant.clone();
        *self = Controller::new(p, plant).expect("validated before");
    }

    /// One sample at time `t` [s] from the measurements `y`; returns the new outputs.
    pub fn step(&mut self, t: f64, y: &Measurements) -> &Output {
        let p = &self.p;
        let pp = &self.plant;
        let h = p.sample_period;
        // Diagnosis stage, fault tolerance: an isolated sensor bias is removed from that
        // measurement (virtual sensor, docs/diagnosis.md#fault-tolerant-control); the
        // diagnosis itself always sees the raw measurements.
        let op_raw = sanitise(pp, y);
        let op =
            if p.diag_ftc { sanitise(pp, &crate::diagnosis::virtual_sensor(self.diag.output(), y)) } else { op_raw };

        // 1. Set-points.
        let (lam, x) = match p.setpoint_source {
            SetpointSource::Map => {
                let nd = map_lookup(op.n_e, op.u_delta);
                (nd.lambda_O, nd.x_egr)
            }
            SetpointSource::Inputs => {
                let l = if y.lambda_O_ref_in.is_finite() { y.lambda_O_ref_in.clamp(1.0, 20.0) } else { 2.0 };
                let xr = if y.x_egr_ref_in.is_finite() { y.x_egr_ref_in.clamp(0.0, 0.6) } else { 0.0 };
                (l, xr)
            }
        };
        let raw = self.transform.targets(op.n_e, op.u_delta, lam, x, p.pem_bracket_min, &mut self.warm);
        if self.started {
            let jump = (op.n_e - self.prev_n_e).abs() > p.step_n_e
                || (op.u_delta - self.prev_u_delta).abs() > p.step_u_delta
                || ((raw.W_c - self.prev_raw.W_c) / self.prev_raw.W_c).abs() > p.step_rel
                || ((raw.p_em - self.prev_raw.p_em) / self.prev_raw.p_em).abs() > p.step_rel;
            if jump {
                self.last_step = t;
            }
        } else {
            self.last_step = t;
        }
        self.prev_n_e = op.n_e;
        self.prev_u_delta = op.u_delta;
        self.prev_raw = raw;

        // Bumpless start: references start at the measured outputs, the nominal flows of the
        // start positions.
        let w0 =
            [egr_flow(pp, p.u_egr_start, op.p_im, op.p_em, op.T_em), vgt_flow(pp, p.u_vgt_start, op.p_em, op.T_em)];
        if !self.started {
            self.filt = Prefilter::new([op.W_c, op.p_em, op.p_im, w0[0], w0[1]]);
        }
        self.filt.update([raw.W_c, raw.p_em, raw.p_im, raw.W_egr, raw.W_t], h, p.tau_f);
        let f = self.filt;
        // Set-point transients of any shape (ramps, start-up) gate the detection like steps do:
        // while the prefiltered W_c^d or p_em^d lags its raw target by more than fdi_gate_rel.
        if ((raw.W_c - f.y[0]) / raw.W_c).abs() > p.fdi_gate_rel
            || ((raw.p_em - f.y[1]) / raw.p_em).abs() > p.fdi_gate_rel
        {
            self.last_step = t;
        }

        // 2. Reduced model with the set-point derivatives fed forward (n_e, u_δ of the drift
        // optionally filtered).
        if !self.started || p.tau_op <= 0.0 {
            self.op_f = [op.n_e, op.u_delta];
        } else {
            let al = 1.0 - (-h / p.tau_op).exp();
            self.op_f[0] += al * (op.n_e - self.op_f[0]);
            self.op_f[1] += al * (op.u_delta - self.op_f[1]);
        }
        let op_m = Operating { n_e: self.op_f[0], u_delta: self.op_f[1], ..op };
        let red: Reduced =
            reduced(pp, &self.consts, &op_m, p.tau, p.w_scale, p.p_scale, f.dy[0], f.dy[1], p.boost_floor * raw.p_im);
        // Turbo-speed correction of the exhaust-pressure reference
        // (docs/controller.md#turbo-speed-correction): while the turbocharger is slower than the
        // prefiltered set-point speed ω_t^d, p_em^d is raised, so that the turbine delivers the
        // surplus power that accelerates it; zero at every steady state (ω_t = ω_t^d).
        if !self.started {
            self.omega_f = op.omega_t;
        }
        self.omega_f += (1.0 - (-h / p.tau_f).exp()) * (raw.omega_t - self.omega_f);
        let turbo = (p.turbo_k * (self.omega_f - op.omega_t) / self.omega_f).clamp(-p.turbo_max, p.turbo_max);
        let p_em_ref = f.y[1] * (1.0 + turbo);
        let s = [(op.W_c - f.y[0]) / p.w_scale, (op.p_em - p_em_ref) / p.p_scale];

        // VGSTA gains: ρ1 = 0, ρ2 = 2 Σ_k |Gn_ik| Δ̄_k |Ẇ_k^d| on the prefiltered set-point flows
        // (docs/controller.md#vgsta-gain-bound; the measured Ẇ of the thesis feeds chattering back into the gains).
        let (mut k1v, mut k2v) = match p.algorithm {
            Algorithm::CESTA | Algorithm::CESTA_L2 => (p.cesta_k1, p.cesta_k2),
            _ => (p.sta_k1, p.sta_k2),
        };
        let ism_m = if p.algorithm == Algorithm::ISM_ADAPTIVE { p.isma_m } else { p.ism_m };
        if p.algorithm == Algorithm::VGSTA {
            for i in 0..2 {
                let rho2 = 2.0
                    * (red.g[i][0].abs() * p.vg_delta_bar[0] * f.dy[3].abs()
                        + red.g[i][1].abs() * p.vg_delta_bar[1] * f.dy[4].abs());
                let (a, b) = vgsta_gains(p.vg_eps, p.vg_beta, p.vg_delta, 0.0, rho2, p.vg_k1_max);
                k1v[i] = a;
                k2v[i] = b;
            }
        }

        // Bumpless integrator initialisation: v0 = ṡ of the start command (Δ̂ = 0).
        if !self.started {
            // ṡ of the start command on the model; beyond the model error a plant at rest can
            // show (bumpless_v_max), the start positions are not the plant's, and a larger v0
            // would be a fictitious disturbance the integrators need seconds to unwind.
            let v = red.sdot(w0);
            let vm = p.bumpless_v_max;
            let v0 = [v[0].clamp(-vm, vm), v[1].clamp(-vm, vm)];
            for i in 0..2 {
                self.z[i] = match p.algorithm {
                    Algorithm::STA | Algorithm::CESTA | Algorithm::CESTA_L2 => {
                        sta_bumpless_z(s[i], v0[i], k1v[i], k2v[i], h, p.discretisation, p.eps_bl)
                    }
                    Algorithm::VGSTA => vgsta_bumpless_z(s[i], v0[i], k1v[i], p.vg_k3, p.discretisation, p.eps_bl),
                    Algorithm::ISM | Algorithm::ISM_ADAPTIVE => {
                        ism_bumpless_z(s[i], v0[i], p.ism_lambda, ism_m, p.discretisation, p.eps_bl)
                    }
                    Algorithm::PI => v0[i] + p.pi_kp[i] * s[i],
                };
            }
        }

        // 3. The law.
        let mut law = [LawOut::default(); 2];
        for i in 0..2 {
            law[i] = match p.algorithm {
                Algorithm::STA | Algorithm::CESTA | Algorithm::CESTA_L2 => {
                    sta(s[i], self.z[i], k1v[i], k2v[i], h, p.discretisation, p.eps_bl)
                }
                Algorithm::VGSTA => vgsta(s[i], self.z[i], k1v[i], k2v[i], p.vg_k3, h, p.discretisation, p.eps_bl),
                Algorithm::ISM | Algorithm::ISM_ADAPTIVE => {
                    ism(s[i], self.z[i], p.ism_lambda, ism_m, p.ism_sigma, h, p.discretisation, p.eps_bl)
                }
                Algorithm::PI => pi(s[i], self.z[i], p.pi_kp[i], p.pi_ki[i]),
            };
        }
        let v = [law[0].v, law[1].v];
        let dv_dz = if matches!(p.algorithm, Algorithm::ISM | Algorithm::ISM_ADAPTIVE) { -1.0 } else { 1.0 };

        // 4. Flows, compensation, inversion, reallocation.
        let adaptive = p.algorithm.adaptive();
        let d = if adaptive { self.delta } else { [0.0; 2] };
        let leak_c = if self.leak.flag { self.leak.leak_comp } else { 0.0 };
        let mut u = red.flows_for(v);
        // Effective position limits: the actuator range intersected with the slew-rate limit
        // around the last command, so that a rate-limited actuator is handled exactly like a
        // saturated one (reallocation, directional integration, frozen estimate).
        let rate_box = |lo: f64, hi: f64, prev: f64, rate: f64| -> (f64, f64) {
            if self.started && rate > 0.0 {
                let d = rate * h;
                ((prev - d).max(lo).min(hi), (prev + d).min(hi).max(lo))
            } else {
                (lo, hi)
            }
        };
        let (elo, ehi) = rate_box(p.u_egr_min, p.u_egr_max, self.out.u_egr, p.rate_egr);
        let (vlo, vhi) = rate_box(p.u_vgt_min, p.u_vgt_max, self.out.u_vgt, p.rate_vgt);
        let inv_e = |w: f64| egr_position(pp, w, op.p_im, op.p_em, op.T_em, elo, ehi);
        let inv_v = |w: f64| vgt_position(pp, w, op.p_em, op.T_em, vlo, vhi);
        let mut pe: Position = inv_e((u[0] - leak_c) / (1.0 + d[0]));
        let mut pv: Position = inv_v(u[1] / (1.0 + d[1]));
        // Saturation hysteresis: a saturated actuator stays in the saturated mode until the
        // unconstrained demand is `sat_hyst` inside its range (avoids switching between the
        // decoupled and the reallocated law at every sample).
        let stick = |q: Position, prev: i8, lo: f64, hi: f64| -> Position {
            if prev > 0 && q.sat == 0 && q.raw > hi - p.sat_hyst {
                Position { raw: q.raw, pos: hi, sat: 1 }
            } else if prev < 0 && q.sat == 0 && q.raw < lo + p.sat_hyst {
                Position { raw: q.raw, pos: lo, sat: -1 }
            } else {
                q
            }
        };
        pe = stick(pe, self.prev_sat[0], p.u_egr_min, p.u_egr_max);
        pv = stick(pv, self.prev_sat[1], p.u_vgt_min, p.u_vgt_max);
        // Diagnosis stage, fault tolerance: a stuck valve is no longer commanded; it is held at
        // its estimated position and counts as saturated, so that the other actuator serves
        // its row (the reallocation below) and the integrators and estimates do not wind up.
        let (hold_e, hold_v) = if p.diag_ftc { crate::diagnosis::holds(self.diag.output()) } else { (None, None) };
        let held = |q: Position, u: f64, lo: f64, hi: f64| -> Position {
            let pos = u.clamp(lo, hi);
            Position { raw: q.raw, pos, sat: if q.raw >= pos { 1 } else { -1 } }
        };
        if let Some(u) = hold_e {
            pe = held(pe, u, elo, ehi);
        }
        if let Some(u) = hold_v {
            pv = held(pv, u, vlo, vhi);
        }
        // With fault compensation, a VGT at a range limit takes precedence over an EGR that is
        // only slew-rate limited: the decoupled EGR position is then not realisable, and
        // choosing the reallocation by the rate-limited EGR made the mode, and the EGR command,
        // alternate from sample to sample (±rate·Ts) while the estimates could not adapt. The
        // EGR serves the W_c row with the VGT's flow (1 + Δ̂2)·W_nom, which is only right with
        // the estimate; the non-adaptive laws keep the EGR-first order (measured:
        // docs/controller.md#anti-windup).
        let at_limit = |q: Position, lo: f64, hi: f64| q.sat != 0 && (q.raw <= lo || q.raw >= hi);
        let vgt_first = adaptive
            && pe.sat != 0
            && at_limit(pv, p.u_vgt_min, p.u_vgt_max)
            && !at_limit(pe, p.u_egr_min, p.u_egr_max)
            && hold_e.is_none(); // a held (stuck) EGR is never re-commanded
        if pe.sat != 0 && !vgt_first {
            // EGR saturated: the VGT serves the p_em row with the EGR flow really obtained.
            let u1 = (1.0 + d[0]) * egr_flow(pp, pe.pos, op.p_im, op.p_em, op.T_em) + leak_c;
            u[0] = u1;
            u[1] = (v[1] - red.n[1] - red.g[1][0] * u1) / red.g[1][1];
            pv = stick(inv_v(u[1] / (1.0 + d[1])), self.prev_sat[1], p.u_vgt_min, p.u_vgt_max);
        } else if pv.sat != 0 {
            // Only the VGT saturated: the EGR serves the W_c row.
            let u2 = (1.0 + d[1]) * vgt_flow(pp, pv.pos, op.p_em, op.T_em);
            u[1] = u2;
            u[0] = (v[0] - red.n[0] - red.g[0][1] * u2) / red.g[0][0];
            pe = stick(inv_e((u[0] - leak_c) / (1.0 + d[0])), self.prev_sat[0], p.u_egr_min, p.u_egr_max);
        }
        if let Some(u) = hold_v {
            pv = held(pv, u, vlo, vhi);
        }
        self.prev_sat = [pe.sat, pv.sat];
        let sat = [pe.sat, pv.sat];
        let w_nom = [egr_flow(pp, pe.pos, op.p_im, op.p_em, op.T_em), vgt_flow(pp, pv.pos, op.p_em, op.T_em)];

        // 5. Integrators with directional conditional integration.
        for i in 0..2 {
            let zd = directional(law[i].zdot, sat[i], dv_dz);
            self.z[i] += h * zd;
        }
        // Adaptation.
        if adaptive {
            let phi = regressor(&red.g, w_nom);
            let w = match p.algorithm {
                Algorithm::CESTA => [k2v[0] * law[0].sign, k2v[1] * law[1].sign],
                // CESTA_L2: K1|s|^½ sgn s − z; ISM_ADAPTIVE: M|s|^½ sgn s, the term that carries
                // the compensation (docs/controller.md#adaptive-fault-estimation).
                _ => [law[0].w_l2, law[1].w_l2],
            };
            let transient = t - self.last_step < p.fdi_gate - 1e-9;
            // While the turbo-speed correction is at work in a set-point transient, the
            // large-signal model error would be learnt as a fault: both estimates hold.
            let turbo_busy = transient && turbo.abs() > p.turbo_hold;
            // No freeze while a leak is only suspected: a +20 % EGR over-flow at 1500–2000 rpm
            // left L̂ just above half the leak threshold for good, and Δ̂_egr stayed frozen at
            // about a quarter of the fault. A confirmed leak resets Δ̂_egr (below).
            let (mut frozen, w) = saturated_adaptation(sat, w, p.freeze_all, transient);
            self.adapting |= self.started && t - self.last_step >= p.fdi_gate - 1e-9;
            if !self.adapting || turbo_busy {
                frozen = [true, true];
            }
            adapt(&mut self.delta, &phi, w, p.gamma, p.phi0, h, frozen, p.delta_min, p.delta_max);
        }
        // Leak estimate: intake-balance EGR flow against the nominal flow at the replica
        // position (the valve position that acts now).
        let gated = t - self.last_step < p.fdi_gate - 1e-9;
        let wei = w_ei(pp, &self.consts, op.p_im, op.n_e);
        let w_nom_act = egr_flow(pp, self.replica.position(), op.p_im, op.p_em, op.T_em);
        let tune = LeakTuning {
            window: p.leak_window,
            ridge: p.leak_ridge,
            threshold: p.leak_threshold,
            hold: p.fdi_hold,
            delta_max: p.leak_delta_max,
            reset: p.leak_reset,
        };
        let rising = self.leak.update(op.p_im, op.W_c, wei, self.consts.k1, w_nom_act, gated, &tune, h);
        // Diagnosis stage: residuals on the raw measurements with the acting EGR position and
        // this sample's VGT command.
        let class_before = self.diag.output().class;
        if (self.out.samples as f64) * h < p.fdi_gate - 1e-9 {
            self.diag.settle();
        }
        let dg = *self.diag.update(pp, &self.consts, &op_raw, self.replica.position(), pv.pos, &p.diag_tuning(), h);
        if dg.class != class_before && (dg.class.is_sensor() || dg.class == Class::EGR_STUCK) {
            // The estimates had absorbed the isolated fault: it is explained now.
            self.delta[0] = 0.0;
            if dg.class.is_sensor() {
                self.delta[1] = 0.0;
            }
            self.det.clear(0);
            self.det.clear(1);
        }
        self.replica.step(pe.pos, h);
        let flows = Flows {
            w_c: op.W_c,
            w_ei: wei,
            w_egr: self.leak.w_egr_meas,
            w_f: crate::model::w_f(&self.consts, op.u_delta, op.n_e),
            p_im: op.p_im,
            p_em: op.p_em,
            t_em: op.T_em,
        };
        self.o2.update(pp, &self.consts, &flows, h);
        if rising {
            // The multiplicative estimate had absorbed the leak: it is explained now.
            self.delta[0] = 0.0;
            self.det.clear(0);
        }
        self.prev_egr_pos = pe.pos;
        // Detection.
        if adaptive {
            self.det.update(self.delta, p.fdi_threshold, p.fdi_hold, gated, h);
            if self.leak.flag {
                self.det.clear(0);
            }
        }
        self.started = true;

        // Outputs.
        let o = &mut self.out;
        o.u_egr = pe.pos;
        o.u_vgt = pv.pos;
        o.lambda_O_ref = lam;
        o.x_egr_ref = x;
        o.W_c_ref = f.y[0];
        o.p_em_ref = f.y[1];
        o.p_im_ref = f.y[2];
        o.W_c_ref_raw = raw.W_c;
        o.p_em_ref_raw = raw.p_em;
        o.S_1 = (op.W_c - f.y[0]) / f.y[0];
        o.S_2 = (op.p_em - f.y[1]) / f.y[1];
        o.s1 = s[0];
        o.s2 = s[1];
        o.W_egr_dem = u[0];
        o.W_t_dem = u[1];
        o.W_egr_cmd = w_nom[0];
        o.W_t_cmd = w_nom[1];
        o.Delta_hat_egr = if adaptive { self.delta[0] } else { 0.0 };
        o.Delta_hat_vgt = if adaptive { self.delta[1] } else { 0.0 };
        o.leak_hat_egr = self.leak.leak_hat;
        o.W_egr_meas = self.leak.w_egr_meas;
        o.W_egr_nom_act = w_nom_act;
        o.leak_delta_ls = self.leak.delta_ls;
        // The flags keep their meaning (Δ̂ detector, leak estimator) but are raised only while
        // their own class is still possible: when the diagnosis has isolated it, or while the
        // path is detected but not yet isolable (UNKNOWN, docs/diagnosis.md#isolability) and no
        // sensor fault explains the residuals. An isolated class raises its flag also for the
        // non-adaptive algorithms.
        let open = |k: usize| dg.path[k] == Class::UNKNOWN && !dg.sensor.is_specific();
        o.fault_egr = dg.path[0] == Class::EGR_FLOW || (self.det.flag[0] && open(0));
        o.fault_vgt = dg.path[1] == Class::VGT_FLOW || (self.det.flag[1] && open(1));
        o.fault_egr_type = self.det.kind[0] as i32;
        o.fault_vgt_type = self.det.kind[1] as i32;
        o.fault_leak = dg.path[0] == Class::EGR_LEAK || (self.leak.flag && open(0));
        o.diagnosis = dg.class;
        o.diagnosis_code = dg.class.code() + 1;
        o.fault_egr_stuck = dg.path[0] == Class::EGR_STUCK;
        o.fault_vgt_stuck = dg.path[1] == Class::VGT_STUCK;
        o.fault_sensor_p_im = dg.sensor == Class::SENSOR_P_IM;
        o.fault_sensor_p_em = dg.sensor == Class::SENSOR_P_EM;
        o.fault_sensor_W_c = dg.sensor == Class::SENSOR_W_C;
        o.sensor_bias_hat = dg.sensor_bias_hat;
        o.diag_delta_egr = dg.delta_egr;
        o.diag_delta_vgt = dg.delta_vgt;
        o.diag_leak = dg.leak;
        o.diag_r = dg.r;
        o.diag_scores = dg.scores;
        o.sat_egr = sat[0] != 0;
        o.sat_vgt = sat[1] != 0;
        o.fdi_gated = gated;
        o.z1 = self.z[0];
        o.z2 = self.z[1];
        o.v1 = v[0];
        o.v2 = v[1];
        o.eta_cmt = red.eta_cmt;
        o.eta_cmt_ref = raw.eta_cmt;
        o.a = red.a;
        o.b = red.b;
        o.k1_1 = k1v[0];
        o.k1_2 = k1v[1];
        o.u_delta_max = self.o2.u_delta_max(&self.consts, wei, op.n_e, p.lambda_min);
        o.samples = o.samples.saturating_add(1);
        let _ = Discretisation::Euler;
        &self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A controller after 50 samples on the default measurements.
    fn sampled() -> Controller {
        let mut c = Controller::new(Params::default(), PlantParams::default()).unwrap();
        let y = Measurements::default();
        for k in 0..50 {
            c.step(k as f64 * 0.01, &y);
        }
        c.revalidate().unwrap();
        c
    }

    /// The fields of the smoke limit and start-up adaptation (issue 9) are checked like the
    /// others when a state is restored.
    #[test]
    fn revalidate_checks_the_smoke_observer_and_adaptation_fields() {
        type Corrupt = fn(&mut Controller);
        let cases: [(&str, Corrupt); 7] = [
            ("X_Oim", |c| c.o2.x_oim = f64::NAN),
            ("X_Oem", |c| c.o2.x_oem = 0.9),
            ("one sample ahead", |c| c.o2.x_oim_next = -0.1),
            ("primed", |c| c.o2.primed = false),
            ("u_delta_max", |c| c.out.u_delta_max = 1e300),
            ("u_delta_max", |c| c.out.u_delta_max = f64::NAN),
            ("adapt", |c| {
                c.started = false;
                c.out.samples = 0;
                c.o2.primed = false;
                c.adapting = true;
            }),
        ];
        for (want, corrupt) in cases {
            let mut c = sampled();
            corrupt(&mut c);
            let e = c.revalidate().unwrap_err();
            assert!(e.contains(want), "{want}: {e}");
        }
        // A fresh controller (nothing sampled, observer not primed) is valid.
        Controller::new(Params::default(), PlantParams::default()).unwrap().revalidate().unwrap();
    }

    /// The diagnosis Enumeration is an item (1 = NONE) already before the first sample, and a
    /// restored state with an inconsistent code is refused.
    #[test]
    fn diagnosis_code_is_an_item_before_the_first_sample() {
        let c = Controller::new(Params::default(), PlantParams::default()).unwrap();
        assert_eq!(c.output().diagnosis_code, 1);
        let mut c = sampled();
        assert_eq!(c.output().diagnosis, Class::NONE);
        c.out.diagnosis_code = 0;
        assert!(c.revalidate().unwrap_err().contains("diagnosis_code"));
    }

    /// Under saturation only the served row drives the estimates, and only outside set-point
    /// transients; without saturation nothing freezes.
    #[test]
    fn saturated_adaptation_drops_the_unserved_row() {
        let w = [0.3, -0.2];
        assert_eq!(saturated_adaptation([0, 0], w, true, true), ([false, false], w));
        assert_eq!(saturated_adaptation([-1, 0], w, true, false), ([true, false], [0.0, -0.2]));
        assert_eq!(saturated_adaptation([0, 1], w, true, false), ([false, true], [0.3, 0.0]));
        assert_eq!(saturated_adaptation([0, 1], w, true, true), ([true, true], w));
        assert_eq!(saturated_adaptation([0, 1], w, false, true), ([false, true], w));
    }

    /// A non-finite observer state after a sample is reported by the post-sample check.
    #[test]
    fn check_finite_covers_the_smoke_observer() {
        let mut c = sampled();
        c.o2.x_oem = f64::INFINITY;
        assert!(c.check_finite().unwrap_err().contains("X_Oem"));
    }
}
