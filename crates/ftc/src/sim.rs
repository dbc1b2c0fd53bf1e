//! Closed-loop simulator for tuning and tests: [`Controller`] with the full [`airpath::Plant`]
//! at Ts = 10 ms, coupled as the co-simulation does it (controller sample at t_k from the
//! plant outputs at t_k, then the plant steps [t_k, t_k + Ts] with that command), on the drive
//! profile and fault scenarios of spec `controller.md` §4, with the metrics of spec §5.

use airpath::{Faults, Inputs, Plant};
use serde::{Deserialize, Serialize};

use crate::controller::{Controller, Measurements};
use crate::params::Params;
use crate::setpoint::map_lookup;

/// Drive profile of spec §4: 20 s segments (n_e [rpm], u_δ [mg/cycle]).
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

/// A fault scenario of spec §4.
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

/// F0–F4 of spec §4.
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
}

/// Runs a scenario for `duration` seconds with the controller parameters `params`
/// (u_egr_start / u_vgt_start are replaced by the set-point positions of the first operating
/// point, at whose steady state the plant starts).
pub fn run(params: &Params, sc: &Scenario, duration: f64) -> Result<Vec<Sample>, String> {
    let ts = params.sample_period;
    let (n0, d0) = profile_at(0.0);
    let nd = map_lookup(n0, d0);
    let mut cp = params.clone();
    cp.u_egr_start = nd.u_egr.clamp(cp.u_egr_min, cp.u_egr_max);
    cp.u_vgt_start = nd.u_vgt.clamp(cp.u_vgt_min, cp.u_vgt_max);
    let mut plant = Plant::new();
    plant.faults = sc.faults.clone();
    plant.inputs = Inputs { n_e: n0, u_delta: d0, u_egr: cp.u_egr_start, u_vgt: cp.u_vgt_start };
    plant.initialize(0.0)?;
    let mut ctl = Controller::new(cp, plant.active_params().clone())?;
    let n = (duration / ts).round() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * ts;
        let (n_e, u_d) = profile_at(t);
        let s = plant.outputs();
        let y = Measurements {
            n_e,
            u_delta: u_d,
            p_im: s.p_im,
            p_em: s.p_em,
            W_c: s.W_c,
            omega_t: s.omega_t,
            T_em: s.T_em,
            lambda_O_ref_in: 2.0,
            x_egr_ref_in: 0.25,
        };
        let o = *ctl.step(t, &y);
        for (name, v) in [
            ("u_egr", o.u_egr),
            ("u_vgt", o.u_vgt),
            ("S_1", o.S_1),
            ("S_2", o.S_2),
            ("Delta_hat_egr", o.Delta_hat_egr),
            ("Delta_hat_vgt", o.Delta_hat_vgt),
        ] {
            if !v.is_finite() {
                return Err(format!("{name} is {v} at t = {t}"));
            }
        }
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
        });
        plant.set_inputs(Inputs { n_e, u_delta: u_d, u_egr: o.u_egr, u_vgt: o.u_vgt });
        plant.do_step(ts)?;
    }
    Ok(out)
}

/// The metrics of spec §5 for one run.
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
