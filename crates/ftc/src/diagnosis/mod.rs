//! Fault diagnosis that isolates (issue 10): residuals with a known fault structure, a CUSUM
//! change detector per residual, signature matching and parametric tests of the fault models,
//! and the estimates (flow gains, leak, stuck positions, sensor biases). The analysis, the
//! signature matrix and the proofs of what cannot be isolated are in `docs/diagnosis.md`.
//!
//! Allocation-free per sample (the VGT replica's history is allocated once, like the EGR
//! replica's); the whole state is serialisable and checked by [`Diagnoser::check`].

pub mod class;
pub mod cusum;
pub mod fit;
pub mod probe;
pub mod replica;
pub mod residuals;

use airpath::Params as PlantParams;
use serde::{Deserialize, Serialize};

use crate::model::{ModelConsts, Operating};
pub use class::Class;
use class::{ALL_FAULTS, EGR_PATH, SENSORS, VGT_PATH};
use cusum::Cusum;
use fit::PathTest;
use residuals::{N_RES, Point, Residuals};

/// Tuning of the diagnosis (controller parameters `diag_*`, ranges in
/// [`crate::params::range`]; values measured by `scripts/diag_thresholds.sh`, see
/// `docs/diagnosis.md#thresholds`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tuning {
    /// Residual filter time constant [s].
    pub tau: f64,
    /// CUSUM drift ν per residual (units of the residual: kg/s).
    pub drift: [f64; N_RES],
    /// CUSUM threshold H per residual [kg/s · s].
    pub alarm: [f64; N_RES],
    /// Noise level of the filtered EGR and VGT path residuals for the parametric tests [kg/s].
    pub fit_sigma: [f64; 2],
    /// A fault model is accepted if its mean squared fit error is ≤ this × (σ² + (`fit_rel` ×
    /// rms of the path residual)²).
    pub fit_accept: f64,
    /// Relative model error of the path residuals (replica dead-time rounding, valve-map and
    /// transient errors grow with the fault's flow) in the acceptance test [-].
    pub fit_rel: f64,
    /// … and every other model is worse by at least this likelihood ratio (see `decide`): the
    /// statistic is 2 ln Λ of the two Gaussian models, so a threshold 2 ln(1/α) decides at a
    /// wrong-decision rate of about α per decision (Wald's sequential test with β ≪ 1); 9.2 is
    /// α = 1 % (docs/diagnosis.md#isolation-logic).
    pub fit_lr: f64,
    /// The likelihood ratio's noise level is the best model's rms fit error where it is below
    /// σ, but at least this fraction of σ (1: always σ; `fit::lr_noise`).
    pub fit_lr_floor: f64,
    /// While a path is UNKNOWN its flow-gain flag is raised only if the data favour the
    /// flow-gain model over every other consistent model by this likelihood ratio
    /// (`fit::PathTest::flow_favoured`; −∞: whenever it is consistent).
    pub flag_lr: f64,
    /// Least amount of data for a parametric decision [s].
    pub fit_min: f64,
    /// Noise level of the twice-filtered EGR and VGT path residuals, the second test of the
    /// decision (`fit::PathTest::decide2`; 0: off) [kg/s].
    pub fit2_sigma: [f64; 2],
    /// The second test's floor of the likelihood ratio's noise level, relative to `fit2_sigma`.
    pub fit2_lr_floor: f64,
    /// A structural signature must be stable this long before it is reported [s].
    pub confirm: f64,
    /// An episode ends when every CUSUM statistic has been zero this long [s].
    pub clear: f64,
    /// The active test (docs/diagnosis.md#active-test).
    pub probe: probe::ProbeTuning,
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning::DEFAULT
    }
}

impl Tuning {
    /// The defaults (see `docs/diagnosis.md#thresholds`).
    pub const DEFAULT: Tuning = Tuning {
        tau: 0.2,
        drift: [0.002, 0.004, 0.004, 0.002, 0.003],
        alarm: [0.001, 0.002, 0.002, 0.001, 0.0025],
        fit_sigma: [0.0008, 0.0015],
        fit_accept: 3.0,
        fit_rel: 0.02,
        fit_lr: 9.2,
        fit_lr_floor: 0.3,
        flag_lr: 2.0,
        fit_min: 0.5,
        fit2_sigma: [0.0003, 0.0],
        fit2_lr_floor: 0.8,
        confirm: 0.6,
        clear: 5.0,
        probe: probe::ProbeTuning::DEFAULT,
    };
}

/// Diagnosis outputs of one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagOut {
    /// The isolated class.
    pub class: Class,
    /// Estimated bias of the isolated sensor (Pa for p_im/p_em, kg/s for W_c), 0 otherwise.
    pub sensor_bias_hat: f64,
    /// Estimated EGR flow gain fault Δ (0 unless EGR_FLOW).
    pub delta_egr: f64,
    /// Estimated VGT flow gain fault Δ (0 unless VGT_FLOW).
    pub delta_vgt: f64,
    /// Estimated leak [kg/s] (0 unless EGR_LEAK).
    pub leak: f64,
    /// Estimated stuck position of the EGR valve [%] (NaN-free; 0 unless EGR_STUCK).
    pub egr_stuck_pos: f64,
    /// Estimated stuck VGT position [%] (0 unless VGT_STUCK).
    pub vgt_stuck_pos: f64,
    /// Candidate classes still consistent with the residuals (bit i = code i; all faults while
    /// nothing is detected).
    pub candidates: u16,
    /// Latched sensor class (NONE if none).
    pub sensor: Class,
    /// EGR and VGT path states (NONE, UNKNOWN or the isolated class).
    pub path: [Class; 2],
    /// Filtered residuals.
    pub r: [f64; N_RES],
    /// Alarm per residual.
    pub alarm: [bool; N_RES],
    /// Normalised mean squared fit errors of the parametric tests (EGR flow gain, leak, stuck;
    /// VGT flow gain, stuck); a large value where a model is excluded or has no data.
    pub scores: [f64; 5],
    /// Whether each of these models is still consistent with the data of the episode
    /// (`fit::PathTest::consistent`; all true while a path has no data).
    pub consistent: [bool; 5],
    /// Whether the data favour the EGR and the VGT flow-gain model over the path's other
    /// consistent models (`fit::PathTest::flow_favoured` with `flag_lr`).
    #[serde(default)]
    pub flow_favoured: [bool; 2],
}

/// The diagnosis state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnoser {
    res: Residuals,
    cusum: [Cusum; N_RES],
    /// Residuals that alarmed during the current episode.
    seen: [bool; N_RES],
    /// Episode running (a residual alarmed and the statistics have not been idle for `clear`).
    active: bool,
    idle_time: f64,
    /// Structural candidate and how long it has been stable [s].
    cand: u16,
    cand_time: f64,
    paths: [PathTest; 2],
    /// Latched sensor fault (NONE until isolated).
    sensor: Class,
    /// State of the EGR and VGT paths: NONE, UNKNOWN or the latched class.
    path: [Class; 2],
    /// The most recently isolated class.
    last: Class,
    /// Sensor bias estimate (running mean since isolation) and its sample count.
    bias_mean: f64,
    bias_n: u32,
    vgt: replica::VgtReplica,
    probe: probe::Probe,
    out: DiagOut,
}

/// The measurements with the bias of an isolated sensor removed (the virtual sensor of
/// `docs/diagnosis.md#fault-tolerant-control`).
pub fn virtual_sensor(o: &DiagOut, y: &crate::controller::Measurements) -> crate::controller::Measurements {
    let mut v = *y;
    match o.sensor {
        Class::SENSOR_P_IM => v.p_im -= o.sensor_bias_hat,
        Class::SENSOR_P_EM => v.p_em -= o.sensor_bias_hat,
        Class::SENSOR_W_C => v.W_c -= o.sensor_bias_hat,
        _ => {}
    }
    v
}

/// Positions at which a stuck EGR valve / VGT is held (estimated stuck position), if isolated.
pub fn holds(o: &DiagOut) -> (Option<f64>, Option<f64>) {
    ((o.class == Class::EGR_STUCK).then_some(o.egr_stuck_pos), (o.class == Class::VGT_STUCK).then_some(o.vgt_stuck_pos))
}

/// Inverse of an increasing area function on [lo, hi] by bisection (60 halvings).
fn invert(f: impl Fn(f64) -> f64, target: f64, lo: f64, hi: f64) -> f64 {
    let (mut a, mut b) = (lo, hi);
    if f(a) >= target {
        return a;
    }
    if f(b) <= target {
        return b;
    }
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if f(m) < target {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

impl Diagnoser {
    /// A diagnoser whose VGT replica starts at rest at `u_vgt0` for sample period `h`.
    pub fn new(plant: &PlantParams, u_vgt0: f64, h: f64) -> Result<Self, String> {
        Ok(Diagnoser {
            res: Residuals::default(),
            cusum: [Cusum::default(); N_RES],
            seen: [false; N_RES],
            active: false,
            idle_time: 0.0,
            cand: 0,
            cand_time: 0.0,
            paths: [PathTest { chosen: -1, ..PathTest::default() }; 2],
            sensor: Class::NONE,
            path: [Class::NONE; 2],
            last: Class::NONE,
            bias_mean: 0.0,
            bias_n: 0,
            vgt: replica::VgtReplica::new(plant, u_vgt0, h)?,
            probe: probe::Probe::new([0.0, u_vgt0]),
            out: DiagOut { candidates: ALL_FAULTS, ..DiagOut::default() },
        })
    }

    /// The latest outputs.
    pub fn output(&self) -> &DiagOut {
        &self.out
    }

    /// The active-test offsets to add to the next EGR and VGT commands [%]
    /// (docs/diagnosis.md#active-test).
    pub fn probe_offset(&self) -> [f64; 2] {
        self.probe.offset()
    }

    /// The active-test offsets the controller applied to its last commands [%].
    pub fn probe_applied(&self) -> [f64; 2] {
        self.probe.applied()
    }

    /// Records the active-test offsets applied to this sample's commands [%].
    pub fn set_probe_applied(&mut self, a: [f64; 2]) {
        self.probe.set_applied(a);
    }

    /// Checks a deserialized state.
    pub fn check(&self, plant: &PlantParams, h: f64, t: &Tuning) -> Result<(), String> {
        self.res.check()?;
        self.vgt.check(plant, h)?;
        self.probe.check(&t.probe)?;
        for (c, a) in self.cusum.iter().zip(t.alarm) {
            c.check(a)?;
        }
        let o = &self.out;
        let fl =
            [o.sensor_bias_hat, o.delta_egr, o.delta_vgt, o.leak, o.egr_stuck_pos, o.vgt_stuck_pos, self.idle_time];
        let fits = self.paths.iter().flat_map(|p| {
            p.fits
                .iter()
                .flat_map(|f| [f.yy, f.yp, f.pp])
                .chain(p.filt)
                .chain(p.filt2)
                .chain(p.var2)
                .chain(p.fits2.iter().flat_map(|f| [f.yy, f.yp, f.pp]))
                .chain([p.nvar2])
        });
        if !fl.iter().copied().chain(fits).chain(o.r).all(f64::is_finite) {
            return Err("a diagnosis value is not finite".to_string());
        }
        if self.idle_time < 0.0 || self.cand_time < 0.0 || !self.cand_time.is_finite() {
            return Err("a diagnosis timer is negative".to_string());
        }
        if self.paths.iter().any(|p| {
            !(-1..=2).contains(&p.chosen)
                || p.fits.iter().chain(&p.fits2).any(|f| f.yy < 0.0 || f.pp < 0.0)
                || !(0.0..=f64::from(p.n)).contains(&p.nvar2)
                || !p.var2.iter().all(|v| (0.0..=1.0).contains(v))
        }) {
            return Err("a diagnosis path test is inconsistent".to_string());
        }
        // The fits' filtered flows [kg/s] and the filtered 1 of the leak model: physical values are
        // far below 1e3 (a larger restored value would overflow the sums of squares).
        if self.paths.iter().any(|p| p.filt.iter().chain(&p.filt2).any(|v| v.abs() > 1e3)) {
            return Err("a diagnosis path filter is out of range".to_string());
        }
        if self.cand & !ALL_FAULTS != 0 || o.candidates & !ALL_FAULTS != 0 {
            return Err("diagnosis candidate set has unknown classes".to_string());
        }
        // Each latched class in its own slot: a restored state must not latch, for ever, a
        // class its slot can never hold (e.g. a VGT class on the EGR path, which would hold
        // the VGT at a position never estimated).
        let in_slot = |c: Class, set: u16| matches!(c, Class::NONE | Class::UNKNOWN) || c.bit() & set != 0;
        if !(self.sensor == Class::NONE || self.sensor.is_sensor())
            || !in_slot(self.path[0], EGR_PATH)
            || !in_slot(self.path[1], VGT_PATH)
            || o.path != self.path
            || (o.class.is_sensor() && o.class != self.sensor)
        {
            return Err(format!(
                "diagnosis classes inconsistent: sensor {:?}, paths {:?}, output {:?}",
                self.sensor, self.path, o.class
            ));
        }
        Ok(())
    }

    /// One sample: `op` the (clamped, raw) measurements, `pos_egr` the EGR position acting now
    /// (replica), `u_vgt_cmd` the VGT command of this sample (recorded in the VGT replica after
    /// use). Returns the outputs.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        plant: &PlantParams,
        consts: &ModelConsts,
        op: &Operating,
        pos_egr: f64,
        u_vgt_cmd: f64,
        t: &Tuning,
        h: f64,
    ) -> &DiagOut {
        let pos_vgt = self.vgt.position();
        let b = self.bias_mean;
        let bias = match self.sensor {
            Class::SENSOR_P_IM => [b, 0.0],
            Class::SENSOR_P_EM => [0.0, b],
            _ => [0.0; 2],
        };
        let pt = Point::new(plant, consts, op, pos_egr, pos_vgt, bias, self.active);
        let iv = self.res.update(plant, consts, pt, h, t.tau);
        self.vgt.step(u_vgt_cmd, h);
        let r = self.res.r;
        let mut alarm = [false; N_RES];
        for i in 0..N_RES {
            alarm[i] = self.cusum[i].update(r[i], t.drift[i], t.alarm[i], h);
        }
        let idle = self.cusum.iter().all(Cusum::idle);
        if alarm.iter().any(|a| *a) {
            self.active = true;
        }
        let latched = self.sensor.is_specific() || self.path.iter().any(|c| c.is_specific());
        if self.active {
            for (seen, a) in self.seen.iter_mut().zip(alarm) {
                *seen |= a;
            }
            self.idle_time = if idle { self.idle_time + h } else { 0.0 };
            if self.idle_time >= t.clear && !latched {
                self.end_episode();
            }
        }

        // Parametric tests: data since the path residual's CUSUM left zero, through filters
        // started then (`fit::PathTest::filter`); a latched path's filters keep running while
        // its CUSUM is idle (no data are added then).
        let al = 1.0 - (-h / t.tau).exp();
        for (k, ri) in [(0usize, 3usize), (1, 4)] {
            let pt = &mut self.paths[k];
            let idle = self.cusum[ri].idle();
            if idle && pt.chosen < 0 {
                pt.reset();
                continue;
            }
            // A held interval (clamped pressure) carries no information: no data.
            let Some(iv) = iv else { continue };
            let raw = if k == 0 {
                [iv.e[3], iv.nom[0], 1.0, iv.w_egr, iv.nom[1]]
            } else {
                [iv.e[4], iv.nom[2], iv.w_t, iv.nom[3], 0.0]
            };
            pt.filter(raw, al);
            if idle {
                continue;
            }
            // Model i fits the signals (y, φ) = pairs[i] (the order of `raw`).
            let pairs: &[(usize, usize)] = if k == 0 { &[(0, 1), (0, 2), (3, 4)] } else { &[(0, 1), (2, 3)] };
            pt.record(pairs, al);
        }

        // Structural stage on the residuals seen in this episode (single fault, except that a
        // second actuator path may fail after the first one is isolated). r_comp and
        // r_turbo_map are insensitive to every actuator fault; r_turbo is nearly insensitive to
        // a W_c bias (P_c/ψ_t ≈ W_t ≈ W_c + W_f, the bias nearly cancels) and only makes an
        // episode a sensor one (docs/diagnosis.md#signature-matrix).
        let s = self.seen;
        let path_latched = self.path.iter().any(|c| c.is_specific());
        let sensor_cand: Option<u16> = if self.sensor.is_specific() {
            Some(self.sensor.bit())
        } else {
            // With r_comp alarmed, the VGT residual tells the two sensors of the compressor map
            // apart by its size: a W_c bias b gives r_comp = b and r_vgt = b (W_t from the
            // manifold balances contains W_c), a p_im bias gives r_vgt = 0 (W_t from the
            // balances uses only pressure differences, W_t,nom no p_im).
            let wc_like = r[4] * r[0] > 0.0 && r[4].abs() >= 0.5 * r[0].abs();
            match (s[0], s[2]) {
                (true, _) if wc_like => Some(Class::SENSOR_W_C.bit()),
                (true, _) => Some(Class::SENSOR_P_IM.bit()),
                (false, true) => Some(Class::SENSOR_P_EM.bit()),
                (false, false) if s[1] => Some(SENSORS),
                // Both flow residuals at once and no turbo residual: of the single faults only a
                // p_em bias does this (its turbo residuals are the weakest).
                (false, false) if s[3] && s[4] && !path_latched => Some(Class::SENSOR_P_EM.bit()),
                _ => None,
            }
        };
        let cand: u16 = match sensor_cand {
            _ if !self.active => ALL_FAULTS,
            Some(c) => c,
            None => {
                let part = |k: usize, set: u16| {
                    if self.path[k].is_specific() {
                        self.path[k].bit()
                    } else if s[3 + k] {
                        set
                    } else {
                        0
                    }
                };
                let c = part(0, EGR_PATH) | part(1, VGT_PATH);
                if c == 0 { ALL_FAULTS } else { c }
            }
        };
        if cand == self.cand {
            self.cand_time += h;
        } else {
            self.cand = cand;
            self.cand_time = 0.0;
        }
        let stable = self.cand_time >= t.confirm - 1e-9;
        let mut o = DiagOut { r, alarm, candidates: self.out.candidates, ..DiagOut::default() };
        if stable && self.active && !self.sensor.is_specific() {
            o.candidates = cand;
            if sensor_cand.is_some() {
                if cand.count_ones() == 1 {
                    self.sensor = Class::ALL[cand.trailing_zeros() as usize];
                    self.last = self.sensor;
                }
            } else {
                for k in 0..2 {
                    if self.path[k].is_specific() || !s[3 + k] {
                        continue;
                    }
                    // The other path must be quiet or already explained, and the residuals a
                    // sensor fault would also raise show no evidence building up (a p_em bias
                    // raises r_vgt and r_egr, not always at the same time; its r_vgt alone
                    // looks like a VGT flow fault).
                    let o = 3 + (1 - k);
                    let g = |i: usize| self.cusum[i].up.max(self.cusum[i].down) / t.alarm[i];
                    let building = (!self.path[1 - k].is_specific() && g(o) > 0.25) || g(0) > 0.5 || g(2) > 0.5;
                    // The other path's residual above its drift without alarm yet (a p_em bias
                    // raises r_egr and r_vgt, the faster CUSUM alarms first): no path state
                    // until its CUSUM alarms or returns (docs/diagnosis.md#thresholds).
                    let other_rising = !self.path[1 - k].is_specific() && !s[o] && r[o].abs() > t.drift[o];
                    if other_rising && self.path[k] == Class::NONE {
                        continue;
                    }
                    if (s[o] && !self.path[1 - k].is_specific()) || building {
                        self.path[k] = Class::UNKNOWN;
                        continue;
                    }
                    let c = if k == 0 { self.egr_path(t, h) } else { self.vgt_path(t, h) };
                    self.path[k] = c;
                    if c.is_specific() {
                        self.last = c;
                    }
                }
            }
        }
        if self.sensor.is_specific() {
            o.candidates = self.sensor.bit();
        }
        // Estimates of the isolated classes.
        let ex0 = [false, self.paths[0].fits[1].theta() <= 0.0, false];
        let sc0 = self.paths[0].scores(t.fit_sigma[0], 3, ex0);
        let sc1 = self.paths[1].scores(t.fit_sigma[1], 2, [false; 3]);
        o.scores = [sc0[0], sc0[1], sc0[2], sc1[0], sc1[1]].map(|v| v.min(1e9));
        let c0 = self.paths[0].consistent(t, t.fit_sigma[0], &sc0, 3, ex0, h);
        let c1 = self.paths[1].consistent(t, t.fit_sigma[1], &sc1, 2, [false; 3], h);
        o.consistent = [c0[0], c0[1], c0[2], c1[0], c1[1]];
        o.flow_favoured =
            [self.paths[0].flow_favoured(t, &sc0, &c0, 3, h), self.paths[1].flow_favoured(t, &sc1, &c1, 2, h)];
        match self.path[0] {
            Class::EGR_FLOW => o.delta_egr = self.paths[0].fits[0].theta(),
            Class::EGR_LEAK => o.leak = self.paths[0].fits[1].theta(),
            Class::EGR_STUCK => {
                let vertex = -plant.c_egr[1] / (2.0 * plant.c_egr[0]);
                let area = self.paths[0].fits[2].theta();
                o.egr_stuck_pos = invert(|u| residuals::f_egr(plant, u), area, 0.0, vertex);
            }
            _ => {}
        }
        match self.path[1] {
            Class::VGT_FLOW => o.delta_vgt = self.paths[1].fits[0].theta(),
            Class::VGT_STUCK => {
                let area = self.paths[1].fits[1].theta();
                o.vgt_stuck_pos = invert(|u| residuals::f_vgt(plant, u), area, 0.0, 100.0);
            }
            _ => {}
        }
        let sens = self.res.sens;
        let b_now = match self.sensor {
            // r_comp ≈ −b ∂f_c/∂p_im and r_egr ≈ b ∂(W_ei − W_egr,nom)/∂p_im: least squares
            // over both (the compressor map can be flat in p_im, the cylinder flow is not).
            Class::SENSOR_P_IM if sens[0] * sens[0] + sens[2] * sens[2] > 1e-24 => {
                (r[3] * sens[2] - r[0] * sens[0]) / (sens[0] * sens[0] + sens[2] * sens[2])
            }
            // r_vgt = W_t − W_t,nom(p_em + b) ≈ −b ∂W_t,nom/∂p_em.
            Class::SENSOR_P_EM if sens[1].abs() > 1e-12 => -r[4] / sens[1],
            // r_vgt = b: W_t,bal contains W_c, W_t,nom does not (docs/diagnosis.md#estimates).
            // Not r_comp = b: near ambient p_im the map's slope makes r_comp carry the p_im noise.
            Class::SENSOR_W_C => r[4],
            _ => 0.0,
        };
        // The estimate is the running mean of b_now since isolation (then a 5 s window).
        if self.sensor.is_specific() {
            self.bias_n = self.bias_n.saturating_add(1);
            let w = 1.0 / f64::from(self.bias_n.min((5.0 / h).ceil().clamp(1.0, 1e6) as u32));
            self.bias_mean += w * (b_now - self.bias_mean);
        }
        o.sensor_bias_hat = self.bias_mean;
        o.sensor = self.sensor;
        o.path = self.path;
        // Active test for the next sample: a path that is detected but not isolated, or whose
        // actuator has not moved for a while (a stuck one cannot be excluded then).
        let sensor = self.sensor.is_specific();
        let unknown = [0, 1].map(|k| self.active && self.seen[3 + k] && !self.path[k].is_specific());
        let allowed = [0, 1].map(|k| !sensor && !self.path[k].is_specific());
        // Sizing by the information still missing: the likelihood ratio the path's decision
        // lacks (docs/diagnosis.md#active-test); evaluated only when a doublet starts.
        let paths = &self.paths;
        let want = |k: usize| {
            let (pos, r_k) = if k == 0 { (pos_egr, r[3]) } else { (pos_vgt, r[4]) };
            let lead = if k == 0 { paths[0].lr_lead(t, &sc0, 3, h) } else { paths[1].lr_lead(t, &sc1, 2, h) };
            let target = probe::information_target(&t.probe, k, t.fit_lr - lead, t.fit_sigma[k], t.tau);
            probe::sized_amplitude(plant, &t.probe, k, pos, r_k, target)
        };
        self.probe.update(&t.probe, [pos_egr, pos_vgt], unknown, allowed, want, h);
        o.class = if self.sensor.is_specific() {
            self.sensor
        } else if !self.active {
            Class::NONE
        } else if self.last.is_specific() && !self.path.contains(&Class::UNKNOWN) {
            self.last
        } else {
            // A residual has alarmed (the fault is detected) and a path is not isolated yet, or
            // nothing is (the structural candidates still have to be stable for `confirm`).
            Class::UNKNOWN
        };
        self.out = o;
        &self.out
    }

    fn egr_path(&mut self, t: &Tuning, h: f64) -> Class {
        let pt = &mut self.paths[0];
        // A leak is additive and positive.
        let excluded = [false, pt.fits[1].theta() <= 0.0, false];
        if pt.chosen < 0
            && let Some(j) = pt.decision(t, 0, 3, excluded, h)
        {
            pt.chosen = j as i8;
        }
        match pt.chosen {
            0 => Class::EGR_FLOW,
            1 => Class::EGR_LEAK,
            2 => Class::EGR_STUCK,
            _ => Class::UNKNOWN,
        }
    }

    fn vgt_path(&mut self, t: &Tuning, h: f64) -> Class {
        let pt = &mut self.paths[1];
        if pt.chosen < 0
            && let Some(j) = pt.decision(t, 1, 2, [false; 3], h)
        {
            pt.chosen = j as i8;
        }
        match pt.chosen {
            0 => Class::VGT_FLOW,
            1 => Class::VGT_STUCK,
            _ => Class::UNKNOWN,
        }
    }

    /// Start-up: discards the change-detection evidence (CUSUM statistics and the episode) while
    /// the residual filters and the VGT replica keep running. The controller calls it after every sample of the
    /// first `fdi_gate` after its first sample, while the actuators travel from wherever the
    /// plant started to the first commands and the replicas do not yet describe them (a default
    /// start away from the plant's positions otherwise latched a fault at once).
    pub fn settle(&mut self) {
        if self.sensor.is_specific() || self.path.iter().any(|c| c.is_specific()) {
            return;
        }
        self.cusum = [Cusum::default(); N_RES];
        self.end_episode();
        self.probe.idle([0.0, self.vgt.position()]);
        self.out.class = Class::NONE;
        self.out.candidates = ALL_FAULTS;
        self.out.path = self.path;
    }

    fn end_episode(&mut self) {
        self.active = false;
        self.probe.new_episode();
        self.path = [Class::NONE; 2];
        self.last = Class::NONE;
        self.seen = [false; N_RES];
        self.idle_time = 0.0;
        for p in &mut self.paths {
            *p = PathTest { chosen: -1, ..PathTest::default() };
        }
    }
}

#[cfg(test)]
mod tests;
