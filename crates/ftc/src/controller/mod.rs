//! The controller: one sample per [`Controller::step`] call (allocation-free), in named stages
//! that follow the order of the control law (`docs/controller.md#structure-of-one-sample`):
//!
//! 1. `measure`: measurement conditioning — the safety clamps and, with `diag_ftc`, the
//!    virtual sensor of an isolated sensor bias; `estimate`: the law-path observer of p_im,
//!    p_em, W_c (docs/controller.md#law-path-observer), which the law and the allocation use;
//! 2. `reference`: λ_O^d, x_egr^d from the map (or the inputs) → W_c^d, W_egr^d, p_im^d,
//!    p_em^d (corrected transform, η_cmt and T_em at the set-point), set-point step detection,
//!    the τ_f prefilter with derivative feed-forward and its detection gate;
//! 3. `law`: the reduced model scheduled on the measured signals (η_cmt = η_c η_tm from the
//!    maps), the sliding variables, the VGSTA gains, the bumpless start and the sliding-mode (or
//!    PI) law → desired ṡ = v;
//! 4. `allocate`: flows U = Gn⁻¹(v − N) (thesis 5.30–5.31), fault compensation
//!    U_cmd = (U − [L̂, 0]) / (1 + Δ̂) → positions (thesis 4.28–4.33) inside the range and slew-rate
//!    limits, saturation hysteresis, held stuck valves, priority reallocation;
//! 5. `adapt`: directional conditional integration (anti-windup) and the adaptation
//!    Φ = Gn diag(U_cmd), frozen while saturated;
//! 6. `monitor`: leak estimate, diagnosis, EGR replica, oxygen observer, detection;
//! 7. `outputs`: the outputs of the sample.
//!
//! `checks` holds the plant-parameter check and the re-validation of a restored state; `io`
//! the input and output records.

use airpath::Params as PlantParams;
use serde::{Deserialize, Serialize};

use crate::diagnosis::{Class, Diagnoser};
use crate::fdi::{Detector, EgrReplica, LeakEstimator};
use crate::model::ModelConsts;
use crate::params::Params;
use crate::setpoint::{Prefilter, Targets, Transform, Warm};
use crate::smoke::OxygenObserver;

mod adapt;
mod allocate;
mod checks;
mod estimate;
mod io;
mod law;
mod measure;
mod monitor;
mod outputs;
mod reference;

pub use checks::check_plant;
pub use io::{Measurements, Output};
use reference::AirHold;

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
    /// Air priority (docs/controller.md#air-priority).
    air: AirHold,
    /// The fault estimates adapt only once the start-up transient is over (the detection gate
    /// has opened once): far from the set-point the reduced model's error would be learnt as a
    /// fault and then decay slowly.
    adapting: bool,
    /// Intake/exhaust oxygen observer of the smoke limit.
    o2: OxygenObserver,
    /// The law's estimate of the noisy measurements (docs/controller.md#law-path-observer).
    est: estimate::LawEstimate,
    out: Output,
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
            diagnosis_code: fmi2::FmiEnum::code(Class::NONE),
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
            air: AirHold::default(),
            adapting: false,
            o2: OxygenObserver::default(),
            est: estimate::LawEstimate::default(),
            out,
            p,
        })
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
        // 1. Measurement conditioning: the diagnosis sees the raw (clamped) measurements, the
        //    control law the virtual-sensor corrected ones.
        let (op_raw, op, p_im_air) = self.condition(y);
        // The speed the plant held over the past interval (its inputs are not interpolated):
        // the intake balance over that interval uses it (`monitor`).
        let n_e_held = if self.started { self.prev_n_e } else { op.n_e };
        // 2. Set-points, step detection, prefilter.
        let landing = self.air.landing;
        let r = self.reference(t, y, &op);
        // 3. Reduced model, sliding variables, gains, bumpless start, the law, on the law's
        //    estimate of the noisy measurements.
        let op_law = self.law_estimate(t, &op);
        let lin = self.linearise(&op_law, &r.filt, &r.raw);
        if landing && !self.air.landing {
            self.land_handback(&op_law, &lin);
        }
        let law = self.sliding_law(&lin, r.w0);
        // 4. Compensation, inversion, rate limits, reallocation.
        let a = self.allocate(&op_law, &lin.red, [law[0].v, law[1].v]);
        self.predict(&op_law, &r.filt, &lin.red, &a);
        // 5. Anti-windup integration and fault estimation.
        self.integrate_and_adapt(t, &lin, &law, &a);
        // 6. Leak estimate, diagnosis, replica, oxygen observer, detection.
        let m = self.monitor(t, &op, &op_raw, p_im_air, n_e_held, &a);
        self.started = true;
        // 7. Outputs.
        self.write_outputs(&op, &r, &lin, &law, &a, &m)
    }
}
