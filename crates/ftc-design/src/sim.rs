//! Closed-loop simulator for tuning and tests: [`Controller`] with the full [`airpath::Plant`]
//! at Ts = 10 ms, coupled as the co-simulation does it (controller sample at t_k from the
//! plant outputs at t_k, then the plant steps [t_k, t_k + Ts] with that command), on the drive
//! profile and fault scenarios of docs/controller.md#evaluation-scenarios, with the metrics of docs/controller.md#evaluation-metrics.

use airpath::{Faults, Inputs, Plant};
use serde::{Deserialize, Serialize};

use ftc::controller::{Controller, Measurements};
use ftc::params::Params;
use ftc::setpoint::map_lookup;

/// Drive profile of docs/controller.md#evaluation-scenarios: 20 s segments (n_e [rpm], u_δ [mg/cycle]).
pub const PROFILE: [(f64, f64); 9] = [
    (1500.0, 120.0),
    (1500.0, 160.0),
    (1200.0, 100.0),
    (1800.0, 140.0),
    (1800.0, 180.0),
    (1200.0, 80.0),
    (1500.0, 100.0),
    (1800.0, 120.0),
    (1200.0, 150.0),
];
/// Segment length [s].
pub const SEGMENT: f64 = 20.0;

/// Operating point of the profile at time `t`.
pub fn profile_at(t: f64) -> (f64, f64) {
    let k = ((t / SEGMENT + 1e-9).floor() as usize).min(PROFILE.len() - 1);
    PROFILE[k]
}

/// A fault scenario of docs/controller.md#evaluation-scenarios.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name (F0–F4).
    pub name: &'static str,
    /// The plant faults.
    pub faults: Faults,
    /// Injected (Δ_egr, onset) if any.
    pub egr: Option<(f64, f64)>,
    /// Injected (Δ_vgt, onset) if any.
    pub vgt: Option<(f64, f64)>,
    /// Injected (leak [kg/s], onset) if any.
    pub leak: Option<(f64, f64)>,
}

/// F0–F4 of docs/controller.md#evaluation-scenarios.
pub fn scenarios() -> Vec<Scenario> {
    let f = Faults::default;
    vec![
        Scenario { name: "F0", faults: f(), egr: None, vgt: None, leak: None },
        Scenario {
            name: "F1",
            faults: Faults { egr_flow: 0.10, egr_flow_time: 65.0, ..f() },
            egr: Some((0.10, 65.0)),
            vgt: None,
            leak: None,
        },
        Scenario {
            name: "F2",
            faults: Faults { egr_flow: -0.20, egr_flow_time: 65.0, vgt_flow: 0.10, vgt_flow_time: 120.0, ..f() },
            egr: Some((-0.20, 65.0)),
            vgt: Some((0.10, 120.0)),
            leak: None,
        },
        Scenario {
            name: "F3",
            faults: Faults { egr_flow: 0.15, egr_flow_time: 45.0, ..f() },
            egr: Some((0.15, 45.0)),
            vgt: None,
            leak: None,
        },
        Scenario {
            name: "F4",
            faults: Faults { egr_leak: 0.065, egr_leak_time: 25.0, ..f() },
            egr: None,
            vgt: None,
            leak: Some((0.065, 25.0)),
        },
    ]
}

/// One recorded sample.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Sample {
    /// Time t_k [s].
    pub t: f64,
    /// Commands [%].
    pub u_egr: f64,
    /// VGT command [%].
    pub u_vgt: f64,
    /// Relative errors S1, S2 [-].
    pub S1: f64,
    /// S2.
    pub S2: f64,
    /// Plant λ_O and the reference.
    pub lambda: f64,
    /// λ_O^d.
    pub lambda_ref: f64,
    /// Plant x_egr.
    pub x_egr: f64,
    /// x_egr^d.
    pub x_ref: f64,
    /// Δ̂ (EGR, VGT).
    pub delta: [f64; 2],
    /// Leak estimate [kg/s].
    pub leak: f64,
    /// Flags: fault_egr, fault_vgt, fault_leak, sat_egr, sat_vgt.
    pub flags: [bool; 5],
    /// Diagnostics: balance EGR flow, nominal flow at the replica position, true plant EGR
    /// flow, leak-regression Δ.
    pub diag: [f64; 4],
    /// Fuel [mg/cycle]: the driver's demand, the fuel applied to the plant, the controller's
    /// smoke limit u_delta_max.
    pub fuel: [f64; 3],
    /// Engine speed [rpm].
    pub n_e: f64,
    /// Diagnosis output of the sample (docs/diagnosis.md).
    pub diagnosis: ftc::diagnosis::Class,
    /// Estimated bias of the isolated sensor.
    pub sensor_bias_hat: f64,
    /// Diagnosis estimates: EGR flow gain, VGT flow gain, leak [kg/s].
    pub diag_est: [f64; 3],
    /// Diagnosis residuals [kg/s].
    pub diag_r: [f64; 5],
    /// Scores of the parametric tests (EGR flow, leak, stuck; VGT flow, stuck).
    pub diag_scores: [f64; 5],
    /// Flags: fault_egr_stuck, fault_vgt_stuck, fault_sensor_p_im, fault_sensor_p_em, fault_sensor_W_c.
    pub diag_flags: [bool; 5],
    /// fault_egr_type, fault_vgt_type (+1 over-flow, −1 under-flow, 0 none).
    pub fault_types: [i32; 2],
}

/// Runs a scenario for `duration` seconds on the thesis profile with the controller parameters
/// `params` (u_egr_start / u_vgt_start are replaced by the set-point positions of the first
/// operating point, at whose steady state the plant starts).
pub fn run(params: &Params, sc: &Scenario, duration: f64) -> Result<Vec<Sample>, String> {
    run_cfg(params, &RunConfig { faults: sc.faults.clone(), ..RunConfig::thesis(duration) })
}

/// The drive (speed and driver fuel demand over time).
#[derive(Clone, Debug)]
pub enum Drive {
    /// The thesis profile [`PROFILE`].
    Thesis,
    /// A constant operating point (n_e [rpm], u_δ [mg/cycle]).
    Constant(f64, f64),
    /// A seeded fast transient cycle.
    Fast(FastCycle),
}

impl Drive {
    /// (n_e, driver u_δ) at time `t`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        match self {
            Drive::Thesis => profile_at(t),
            Drive::Constant(n, d) => (*n, *d),
            Drive::Fast(c) => c.at(t),
        }
    }
}

/// SplitMix64 pseudo-random generator (Steele, Lea, Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014): seeded, reproducible, no dependency.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x5DEE_CE66_D1CE_4E5B)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// One segment of the fast cycle: from its start on, the operating point moves from `from` to
/// `to`, as a step (at the start) or as a linear ramp over `ramp` seconds.
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    /// Start time [s].
    pub t0: f64,
    /// Operating point before the segment (n_e, u_δ).
    pub from: (f64, f64),
    /// Target operating point.
    pub to: (f64, f64),
    /// Ramp duration [s] (0 = step).
    pub ramp: f64,
}

/// A seeded fast transient cycle over the envelope (n_e 1000–2000 rpm, u_δ 50–210 mg/cycle):
/// a new target every 1–3 s, half of them reached by a ramp over 40–100 % of the segment.
///
/// This stands in for the WHTC's normalised speed/torque trace (UN ECE Regulation No. 49,
/// Annex 4), whose table is not in the repository.
#[derive(Clone, Debug)]
pub struct FastCycle {
    /// The segments, in time order.
    pub segments: Vec<Segment>,
}

impl FastCycle {
    /// The cycle of `seed` over `duration` seconds, starting at `start` (n_e, u_δ).
    pub fn new(seed: u64, duration: f64, start: (f64, f64)) -> Self {
        let mut r = Rng::new(seed);
        let mut segments = Vec::new();
        let (mut t, mut cur) = (0.0, start);
        // The first 5 s at the start point (start-up).
        segments.push(Segment { t0: 0.0, from: cur, to: cur, ramp: 0.0 });
        t += 5.0;
        while t < duration {
            let len = r.range(1.0, 3.0);
            let to = ((r.range(1000.0, 2000.0) / 10.0).round() * 10.0, r.range(50.0, 210.0).round());
            let ramp = if r.uniform() < 0.5 { len * r.range(0.4, 1.0) } else { 0.0 };
            segments.push(Segment { t0: t, from: cur, to, ramp });
            cur = to;
            t += len;
        }
        FastCycle { segments }
    }

    /// (n_e, u_δ) at time `t`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let k = self.segments.partition_point(|s| s.t0 <= t + 1e-9).saturating_sub(1);
        let s = &self.segments[k];
        if s.ramp <= 0.0 {
            return s.to;
        }
        let f = ((t - s.t0) / s.ramp).clamp(0.0, 1.0);
        (s.from.0 + f * (s.to.0 - s.from.0), s.from.1 + f * (s.to.1 - s.from.1))
    }
}

/// Sensor noise: seeded white Gaussian noise on the measured p_im, p_em, W_c.
#[derive(Clone, Copy, Debug)]
pub struct Noise {
    /// Seed.
    pub seed: u64,
    /// Standard deviations (p_im [Pa], p_em [Pa], W_c [kg/s]).
    pub sigma: [f64; 3],
}

impl Noise {
    /// The noise level of the issue: σ 500 Pa on p_im, 1000 Pa on p_em, 0.002 kg/s on W_c.
    pub fn realistic(seed: u64) -> Self {
        Noise { seed, sigma: [500.0, 1000.0, 0.002] }
    }
}

/// A closed-loop run: drive, plant start, controller start, noise, smoke limit, faults.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// The drive.
    pub drive: Drive,
    /// Duration [s].
    pub duration: f64,
    /// Plant actuator positions (u_egr, u_vgt) [%] at whose steady state (for the first
    /// operating point) the plant starts; `None`: the set-point positions of the map.
    pub plant_start: Option<(f64, f64)>,
    /// Bumpless start: the controller's u_egr_start / u_vgt_start are the plant's start
    /// positions; otherwise the parameters' values are kept.
    pub bumpless: bool,
    /// Sensor noise.
    pub noise: Option<Noise>,
    /// Apply min(driver fuel, u_delta_max) to the plant (the controller sees the fuel applied
    /// over the previous sample).
    pub smoke_limit: bool,
    /// Plant faults.
    pub faults: Faults,
}

impl RunConfig {
    /// The thesis run: thesis profile, plant and controller at the set-point positions of the
    /// first operating point, no noise, no smoke limit, no fault.
    pub fn thesis(duration: f64) -> Self {
        RunConfig {
            drive: Drive::Thesis,
            duration,
            plant_start: None,
            bumpless: true,
            noise: None,
            smoke_limit: false,
            faults: Faults::default(),
        }
    }
}

/// Runs the closed loop of `cfg` with the controller parameters `params`.
pub fn run_cfg(params: &Params, cfg: &RunConfig) -> Result<Vec<Sample>, String> {
    run_observed(params, cfg, |_, _| {})
}

/// [`run_cfg`], calling `observe` with the controller after every sample (its full outputs and
/// state, e.g. for the output hashes of the `output_hashes` example).
pub fn run_observed(
    params: &Params,
    cfg: &RunConfig,
    mut observe: impl FnMut(f64, &Controller),
) -> Result<Vec<Sample>, String> {
    let ts = params.sample_period;
    let (n0, d0) = cfg.drive.at(0.0);
    let nd = map_lookup(n0, d0);
    let mut cp = params.clone();
    let (pe0, pv0) = cfg.plant_start.unwrap_or((nd.u_egr, nd.u_vgt));
    let (pe0, pv0) = (pe0.clamp(cp.u_egr_min, cp.u_egr_max), pv0.clamp(cp.u_vgt_min, cp.u_vgt_max));
    if cfg.bumpless {
        cp.u_egr_start = pe0;
        cp.u_vgt_start = pv0;
    }
    let mut plant = Plant::new();
    plant.faults = cfg.faults.clone();
    plant.inputs = Inputs { n_e: n0, u_delta: d0, u_egr: pe0, u_vgt: pv0 };
    plant.initialize(0.0)?;
    let mut ctl = Controller::new(cp, plant.active_params().clone())?;
    let mut rng = cfg.noise.map(|nz| Rng::new(nz.seed));
    let n = (cfg.duration / ts).round() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * ts;
        let (n_e, u_drv) = cfg.drive.at(t);
        let s = plant.outputs();
        let mut meas = [s.p_im, s.p_em, s.W_c];
        if let (Some(r), Some(nz)) = (rng.as_mut(), cfg.noise) {
            for (m, sg) in meas.iter_mut().zip(nz.sigma) {
                *m += sg * r.normal();
            }
        }
        let y = Measurements {
            n_e,
            u_delta: if cfg.smoke_limit { u_drv.min(ctl.output().u_delta_max).max(1.0) } else { u_drv },
            p_im: meas[0],
            p_em: meas[1],
            W_c: meas[2],
            omega_t: s.omega_t,
            T_em: s.T_em,
            lambda_O_ref_in: 2.0,
            x_egr_ref_in: 0.25,
        };
        let o = *ctl.step(t, &y);
        observe(t, &ctl);
        for (name, v) in [
            ("u_egr", o.u_egr),
            ("u_vgt", o.u_vgt),
            ("S_1", o.S_1),
            ("S_2", o.S_2),
            ("Delta_hat_egr", o.Delta_hat_egr),
            ("Delta_hat_vgt", o.Delta_hat_vgt),
            ("u_delta_max", o.u_delta_max),
        ] {
            if !v.is_finite() {
                return Err(format!("{name} is {v} at t = {t}"));
            }
        }
        let fuel_applied = if cfg.smoke_limit { u_drv.min(o.u_delta_max).max(1.0) } else { u_drv };
        out.push(Sample {
            t,
            u_egr: o.u_egr,
            u_vgt: o.u_vgt,
            S1: o.S_1,
            S2: o.S_2,
            lambda: s.lambda_O,
            lambda_ref: o.lambda_O_ref,
            x_egr: s.x_egr,
            x_ref: o.x_egr_ref,
            delta: [o.Delta_hat_egr, o.Delta_hat_vgt],
            leak: o.leak_hat_egr,
            flags: [o.fault_egr, o.fault_vgt, o.fault_leak, o.sat_egr, o.sat_vgt],
            diag: [o.W_egr_meas, o.W_egr_nom_act, s.W_egr, o.leak_delta_ls],
            fuel: [u_drv, fuel_applied, o.u_delta_max],
            n_e,
            diagnosis: o.diagnosis,
            sensor_bias_hat: o.sensor_bias_hat,
            diag_est: [o.diag_delta_egr, o.diag_delta_vgt, o.diag_leak],
            diag_r: o.diag_r,
            diag_scores: o.diag_scores,
            diag_flags: [
                o.fault_egr_stuck,
                o.fault_vgt_stuck,
                o.fault_sensor_p_im,
                o.fault_sensor_p_em,
                o.fault_sensor_W_c,
            ],
            fault_types: [o.fault_egr_type, o.fault_vgt_type],
        });
        plant.set_inputs(Inputs { n_e, u_delta: fuel_applied, u_egr: o.u_egr, u_vgt: o.u_vgt });
        plant.do_step(ts)?;
    }
    Ok(out)
}

/// Convergence time [s]: the first time from which x_egr stays within `tol_x` and λ_O within
/// `tol_l` of their set-points until the end of the run (∞ if the last sample is outside).
pub fn convergence_time(tr: &[Sample], tol_x: f64, tol_l: f64) -> f64 {
    let bad = |s: &Sample| (s.x_egr - s.x_ref).abs() > tol_x || (s.lambda - s.lambda_ref).abs() > tol_l;
    match tr.iter().rposition(bad) {
        None => 0.0,
        Some(i) if i + 1 == tr.len() => f64::INFINITY,
        Some(i) => tr[i + 1].t,
    }
}

/// Limit-cycle metric of a command over the window `[t_from, end]` at a constant set-point:
/// the peak-to-peak of the command after removing its least-squares straight line (a slow
/// tracking move is a straight line over a few seconds; an oscillation is not) [%].
pub fn settled_p2p(tr: &[Sample], t_from: f64, get: fn(&Sample) -> f64) -> f64 {
    let w: Vec<(f64, f64)> = tr.iter().filter(|s| s.t >= t_from - 1e-9).map(|s| (s.t, get(s))).collect();
    if w.len() < 3 {
        return f64::NAN;
    }
    let n = w.len() as f64;
    let (mt, mu) = (w.iter().map(|p| p.0).sum::<f64>() / n, w.iter().map(|p| p.1).sum::<f64>() / n);
    let stt = w.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    let slope = w.iter().map(|p| (p.0 - mt) * (p.1 - mu)).sum::<f64>() / stt.max(1e-300);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (t, u) in w {
        let r = u - mu - slope * (t - mt);
        lo = lo.min(r);
        hi = hi.max(r);
    }
    hi - lo
}

/// Flagged time [s] of fault_egr, fault_vgt, fault_leak over a run without fault.
pub fn flagged_time(tr: &[Sample], ts: f64) -> [f64; 3] {
    let mut f = [0.0; 3];
    for s in tr {
        for (c, fc) in f.iter_mut().enumerate() {
            if s.flags[c] {
                *fc += ts;
            }
        }
    }
    f
}

/// The metrics of docs/controller.md#evaluation-metrics for one run.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Metrics {
    /// S1 RMS / max [%] (2 s exclusion after set-point steps).
    pub s1_rms: f64,
    /// S1 max [%].
    pub s1_max: f64,
    /// S2 RMS [%].
    pub s2_rms: f64,
    /// S2 max [%].
    pub s2_max: f64,
    /// Steady-state S1 RMS [%] (5 s exclusion).
    pub s1_ss: f64,
    /// Steady-state S2 RMS [%].
    pub s2_ss: f64,
    /// λ_O RMS against λ_O^d (2 s exclusion).
    pub lambda_rms: f64,
    /// Minimum plant λ_O over the run.
    pub lambda_min: f64,
    /// x_egr RMS against x_egr^d [%-points] (2 s exclusion).
    pub x_rms: f64,
    /// Total variation per second of u_egr, u_vgt [%/s].
    pub tv: [f64; 2],
    /// HF: RMS of the command minus its 0.2 s moving average [%].
    pub hf: [f64; 2],
    /// Mean Δ̂ over steady windows from 5 s after onset (EGR, VGT); NaN if no such fault.
    pub delta_mean: [f64; 2],
    /// Max |Δ̂| over the run (no-fault check), per channel.
    pub delta_absmax: [f64; 2],
    /// Detection delay after onset [s] (EGR, VGT, leak); NaN if none or not detected.
    pub delay: [f64; 3],
    /// False alarms: flagged time [s] of a channel without fault (before onset or never
    /// injected) (EGR, VGT, leak).
    pub false_alarm: [f64; 3],
    /// Saturated time fraction [%] (EGR, VGT).
    pub sat: [f64; 2],
}

/// Computes the metrics of a run.
pub fn metrics(tr: &[Sample], sc: &Scenario, ts: f64) -> Metrics {
    let since_step = |t: f64| t - (t / SEGMENT + 1e-9).floor() * SEGMENT;
    let rms = |v: &[f64]| {
        if v.is_empty() { f64::NAN } else { (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt() }
    };
    let maxabs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (mut s1, mut s2, mut s1s, mut s2s, mut le, mut xe) = (vec![], vec![], vec![], vec![], vec![], vec![]);
    for s in tr {
        let ds = since_step(s.t);
        if ds >= 2.0 - 1e-9 {
            s1.push(100.0 * s.S1);
            s2.push(100.0 * s.S2);
            le.push(s.lambda - s.lambda_ref);
            xe.push(100.0 * (s.x_egr - s.x_ref));
        }
        if ds >= 5.0 - 1e-9 {
            s1s.push(100.0 * s.S1);
            s2s.push(100.0 * s.S2);
        }
    }
    let dur = tr.len() as f64 * ts;
    let mut m = Metrics {
        s1_rms: rms(&s1),
        s1_max: maxabs(&s1),
        s2_rms: rms(&s2),
        s2_max: maxabs(&s2),
        s1_ss: rms(&s1s),
        s2_ss: rms(&s2s),
        lambda_rms: rms(&le),
        lambda_min: tr.iter().fold(f64::INFINITY, |a, s| a.min(s.lambda)),
        x_rms: rms(&xe),
        ..Metrics::default()
    };
    // TV and HF.
    let nav = (0.2 / ts).round() as usize;
    for (c, get) in [(0usize, (|s: &Sample| s.u_egr) as fn(&Sample) -> f64), (1, |s: &Sample| s.u_vgt)] {
        let u: Vec<f64> = tr.iter().map(get).collect();
        m.tv[c] = u.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / dur;
        let half = nav / 2;
        let mut hf = vec![];
        for k in half..u.len().saturating_sub(half) {
            let avg = u[k - half..=k + half].iter().sum::<f64>() / (2 * half + 1) as f64;
            hf.push(u[k] - avg);
        }
        m.hf[c] = rms(&hf);
        m.sat[c] = 100.0 * tr.iter().filter(|s| s.flags[3 + c]).count() as f64 / tr.len() as f64;
        m.delta_absmax[c] = tr.iter().fold(0.0f64, |a, s| a.max(s.delta[c].abs()));
    }
    // Fault estimates, delays, false alarms.
    let faults = [sc.egr, sc.vgt, sc.leak];
    #[allow(clippy::needless_range_loop)]
    for c in 0..3 {
        let onset = faults[c].map(|f| f.1);
        let mut fa = 0.0;
        let mut delay = f64::NAN;
        for s in tr {
            let flagged = s.flags[c];
            match onset {
                Some(t0) if s.t >= t0 - 1e-9 => {
                    if flagged && delay.is_nan() {
                        delay = s.t - t0;
                    }
                }
                _ => {
                    if flagged {
                        fa += ts;
                    }
                }
            }
        }
        m.delay[c] = delay;
        m.false_alarm[c] = fa;
        if c < 2 {
            m.delta_mean[c] = match onset {
                Some(t0) => {
                    // Until the next fault onset on the same channel (none here) or the end;
                    // for F2's EGR channel the VGT onset does not end the window.
                    let v: Vec<f64> = tr
                        .iter()
                        .filter(|s| s.t >= t0 + 5.0 - 1e-9 && since_step(s.t) >= 5.0 - 1e-9 && !s.flags[3 + c])
                        .map(|s| s.delta[c])
                        .collect();
                    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
                }
                None => f64::NAN,
            };
        }
    }
    m
}

/// Header of the metrics table.
pub const TABLE_HEADER: &str = "| ctrl | scen | S1 rms/max % | S2 rms/max % | ss S1/S2 % | λ rms | λ min | x rms %pt | TV egr/vgt %/s | HF egr/vgt % | Δ̂ mean egr/vgt (inj) | |Δ̂|max | delay egr/vgt/leak s | false alarm s | sat egr/vgt % |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|";

/// One markdown table row.
pub fn table_row(alg: &str, sc: &Scenario, m: &Metrics) -> String {
    let inj = |f: Option<(f64, f64)>| f.map_or("–".to_string(), |(d, _)| format!("{d:+.2}"));
    let f3 = |x: f64| if x.is_nan() { "–".to_string() } else { format!("{x:.2}") };
    let fd = |x: f64| if x.is_nan() { "–".to_string() } else { format!("{x:+.3}") };
    format!(
        "| {alg} | {} | {:.2}/{:.1} | {:.2}/{:.1} | {:.2}/{:.2} | {:.3} | {:.2} | {:.2} | {:.1}/{:.1} | {:.2}/{:.2} | {} ({}) / {} ({}) | {:.3}/{:.3} | {}/{}/{} | {:.1}/{:.1}/{:.1} | {:.1}/{:.1} |",
        sc.name,
        m.s1_rms,
        m.s1_max,
        m.s2_rms,
        m.s2_max,
        m.s1_ss,
        m.s2_ss,
        m.lambda_rms,
        m.lambda_min,
        m.x_rms,
        m.tv[0],
        m.tv[1],
        m.hf[0],
        m.hf[1],
        fd(m.delta_mean[0]),
        inj(sc.egr),
        fd(m.delta_mean[1]),
        inj(sc.vgt),
        m.delta_absmax[0],
        m.delta_absmax[1],
        f3(m.delay[0]),
        f3(m.delay[1]),
        f3(m.delay[2]),
        m.false_alarm[0],
        m.false_alarm[1],
        m.false_alarm[2],
        m.sat[0],
        m.sat[1],
    )
}
