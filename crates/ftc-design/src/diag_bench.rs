//! The diagnosis benchmark cases and their evaluation (docs/diagnosis.md#benchmark), shared by
//! the example `diagnosis` and the test `tests/diagnosis.rs`.
//!
//! A faulty run holds its grid point (n_e, u_δ) until 1 s after the onset and then steps u_δ
//! by 30 mg (up below 130 mg, down above, at 130 mg depending on the onset; for the stuck
//! faults the direction is the "magnitude" ±1): the stuck faults are not detectable before a
//! command moves, and the models of one path are told apart only by a change of the valve flow
//! (docs/diagnosis.md#isolability). Sensor noise of the issue on every faulty run.

use airpath::Faults;

use crate::sim::{Drive, FastCycle, Noise, Rng, RunConfig, Sample, Segment, run_cfg};
use ftc::diagnosis::Class;
use ftc::params::{Algorithm, Params};

/// The benchmark's classes and magnitudes (stuck faults: the direction of the u_δ step, ±1).
pub const CASES: [(Class, [f64; 2]); 8] = [
    (Class::EGR_FLOW, [0.15, -0.20]),
    (Class::VGT_FLOW, [0.12, -0.12]),
    (Class::EGR_LEAK, [0.015, 0.03]),
    (Class::EGR_STUCK, [1.0, -1.0]),
    (Class::VGT_STUCK, [1.0, -1.0]),
    (Class::SENSOR_P_IM, [5000.0, -5000.0]),
    (Class::SENSOR_P_EM, [8000.0, -8000.0]),
    (Class::SENSOR_W_C, [0.01, -0.01]),
];

/// Magnitude ranges |m| ∈ [lo, hi] of the seeded random slice (a random sign; the stuck
/// classes: the direction of the u_δ step). Each range starts at or above the grid's smallest
/// magnitude relative to its detection threshold (the grid's column "fault/threshold"); the
/// leak is positive.
pub const RANDOM_RANGES: [(Class, f64, f64); 8] = [
    (Class::EGR_FLOW, 0.15, 0.22),
    (Class::VGT_FLOW, 0.10, 0.15),
    (Class::EGR_LEAK, 0.012, 0.035),
    (Class::EGR_STUCK, 1.0, 1.0),
    (Class::VGT_STUCK, 1.0, 1.0),
    (Class::SENSOR_P_IM, 4000.0, 7000.0),
    (Class::SENSOR_P_EM, 7000.0, 10000.0),
    (Class::SENSOR_W_C, 0.008, 0.013),
];

/// One case of the random slice.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    /// Algorithm.
    pub alg: Algorithm,
    /// Operating point n_e [rpm], u_δ [mg/cycle].
    pub point: (f64, f64),
    /// Class and magnitude.
    pub class: Class,
    /// Magnitude (signed).
    pub mag: f64,
    /// Onset [s].
    pub t0: f64,
    /// Noise seed.
    pub seed: u64,
}

/// The seeded random slice: `per_class` cases of every class, each at a random point of the
/// envelope (n_e ∈ [1000, 2000] rpm, u_δ ∈ [50, 210] mg), a random onset in [8, 15] s, a random
/// magnitude of [`RANDOM_RANGES`] with a random sign and a random algorithm of `algs`.
pub fn random_cases(seed: u64, per_class: usize, algs: &[Algorithm]) -> Vec<Case> {
    let mut r = Rng::new(seed);
    let mut out = vec![];
    for (class, lo, hi) in RANDOM_RANGES {
        for _ in 0..per_class {
            let alg = algs[(r.next_u64() % algs.len().max(1) as u64) as usize];
            let point = (r.range(1000.0, 2000.0).round(), r.range(50.0, 210.0).round());
            let t0 = (r.range(8.0, 15.0) * 100.0).round() / 100.0;
            // A leak is an additional flow: positive.
            let sign = if r.uniform() < 0.5 && class != Class::EGR_LEAK { -1.0 } else { 1.0 };
            let mag = sign * r.range(lo, hi);
            out.push(Case { alg, point, class, mag, t0, seed: r.next_u64() });
        }
    }
    out
}

/// Time from the onset to the u_δ step [s].
pub const STEP_DELAY: f64 = 1.0;

/// The plant faults of class `class` with magnitude `mag` from `t0`.
pub fn faults(class: Class, mag: f64, t0: f64) -> Faults {
    let f = Faults::default();
    match class {
        Class::EGR_FLOW => Faults { egr_flow: mag, egr_flow_time: t0, ..f },
        Class::VGT_FLOW => Faults { vgt_flow: mag, vgt_flow_time: t0, ..f },
        Class::EGR_LEAK => Faults { egr_leak: mag, egr_leak_time: t0, ..f },
        Class::EGR_STUCK => Faults { egr_stuck_time: t0, ..f },
        Class::VGT_STUCK => Faults { vgt_stuck_time: t0, ..f },
        Class::SENSOR_P_IM => Faults { p_im_bias: mag, p_im_bias_time: t0, ..f },
        Class::SENSOR_P_EM => Faults { p_em_bias: mag, p_em_bias_time: t0, ..f },
        Class::SENSOR_W_C => Faults { W_c_bias: mag, W_c_bias_time: t0, ..f },
        _ => f,
    }
}

/// The residual that carries class `class` most directly, as an index of
/// [`ftc::diagnosis::residuals::NAMES`].
pub fn main_residual(class: Class) -> usize {
    match class {
        Class::EGR_FLOW | Class::EGR_LEAK | Class::EGR_STUCK => 3,
        Class::VGT_FLOW | Class::VGT_STUCK | Class::SENSOR_P_EM => 4,
        _ => 0,
    }
}

/// Result of one faulty run.
#[derive(Clone, Debug)]
pub struct Res {
    /// Injected class.
    pub injected: Class,
    /// Magnitude.
    pub mag: f64,
    /// Algorithm, operating point (n_e, u_δ) and onset of the run.
    pub alg: Algorithm,
    /// Operating point.
    pub point: (f64, f64),
    /// Onset [s].
    pub t0: f64,
    /// Diagnosed class at the end of the run.
    pub diagnosed: Class,
    /// A wrong-class flag after the onset: another specific class reported, or fault_egr /
    /// fault_vgt / fault_leak raised for another class.
    pub wrong: bool,
    /// Any diagnosis before the onset.
    pub early: bool,
    /// Detection time (diagnosis leaves NONE) after the onset [s] (NaN: never).
    pub t_det: f64,
    /// Isolation time (diagnosis = injected) after the onset [s] (NaN: never).
    pub t_iso: f64,
    /// Relative error of the class's estimate at the end (NaN for the stuck classes).
    pub est_err: f64,
    /// The actuator of the class's path (EGR for the EGR classes, VGT for the VGT classes) was
    /// saturated (at a range or slew-rate limit, the controller's flag) in more than half of the
    /// last 3 s (where the flow-fault estimate target does not apply).
    pub saturated: bool,
    /// Tracking: max |x_egr − x^d|, max |λ_O − λ^d| from 3 s after the isolation; steady
    /// |mean(x_egr − x^d)|, |mean(λ_O − λ^d)| over the last 3 s.
    pub track: [f64; 4],
    /// Fault size relative to the detection threshold: the largest |main residual| over the run
    /// after the onset divided by its drift ν.
    pub ratio: f64,
    /// When the fault first reached 1.5 times its detection threshold: the first time after
    /// the onset at which |main residual| ≥ 1.5 ν [s after the onset] (NaN: never). For the
    /// stuck classes this is when the command has moved far enough from the stuck position to
    /// be detectable (docs/diagnosis.md#benchmark); noise can make it earlier, never later.
    pub t_big: f64,
}

impl Res {
    /// Detection and isolation time counted from [`Res::t_big`] instead of the onset (0 when the
    /// diagnosis was earlier; NaN when never detected/isolated or the fault never reached 1.5 ν).
    pub fn from_big(&self) -> (f64, f64) {
        let rel = |t: f64| if t.is_nan() || self.t_big.is_nan() { f64::NAN } else { (t - self.t_big).max(0.0) };
        (rel(self.t_det), rel(self.t_iso))
    }
}

/// One faulty run: algorithm, grid point, class, magnitude, onset, noise seed.
pub fn run_case(alg: Algorithm, n: f64, d: f64, class: Class, mag: f64, t0: f64, seed: u64) -> Result<Res, String> {
    run_case_with(&Params::default(), alg, n, d, class, mag, t0, seed)
}

/// The benchmark's drive of one run: its grid point held until `STEP_DELAY` after the onset
/// `t0`, then a u_δ step of 30 mg (up below 130 mg, down above, at 130 mg by the onset; for
/// the stuck classes in the direction of the sign of `mag`) — the excitation of
/// docs/diagnosis.md#isolability.
pub fn drive(class: Class, mag: f64, n: f64, d: f64, t0: f64) -> Vec<Segment> {
    let up = if matches!(class, Class::EGR_STUCK | Class::VGT_STUCK) {
        mag > 0.0
    } else {
        d < 130.0 || (d == 130.0 && t0 < 12.0)
    };
    let d2 = if up { (d + 30.0).min(210.0) } else { (d - 30.0).max(50.0) };
    vec![
        Segment { t0: 0.0, from: (n, d), to: (n, d), ramp: 0.0 },
        Segment { t0: t0 + STEP_DELAY, from: (n, d), to: (n, d2), ramp: 0.0 },
    ]
}

/// [`run_case`] with the parameters `base` (its algorithm replaced by `alg`).
#[allow(clippy::too_many_arguments)]
pub fn run_case_with(
    base: &Params,
    alg: Algorithm,
    n: f64,
    d: f64,
    class: Class,
    mag: f64,
    t0: f64,
    seed: u64,
) -> Result<Res, String> {
    let p = Params { algorithm: alg, ..base.clone() };
    let segs = drive(class, mag, n, d, t0);
    let cfg = RunConfig {
        drive: Drive::Fast(FastCycle { segments: segs }),
        noise: Some(Noise::realistic(seed)),
        faults: faults(class, mag, t0),
        ..RunConfig::thesis(t0 + 10.0)
    };
    let tr = run_cfg(&p, &cfg)?;
    Ok(evaluate(&tr, (alg, (n, d)), class, mag, t0, p.diag_drift[main_residual(class)]))
}

/// Evaluates a faulty run of algorithm and operating point `run`.
pub fn evaluate(tr: &[Sample], run: (Algorithm, (f64, f64)), class: Class, mag: f64, t0: f64, nu: f64) -> Res {
    let after: Vec<&Sample> = tr.iter().filter(|s| s.t >= t0 - 1e-9).collect();
    let early = tr.iter().any(|s| s.t < t0 - 1e-9 && s.diagnosis != Class::NONE);
    let t_det = after.iter().find(|s| s.diagnosis != Class::NONE).map_or(f64::NAN, |s| s.t - t0);
    // A fault-free run (class NONE, the tracking baseline of the same drive) counts as isolated
    // at the onset.
    let t_iso = if class == Class::NONE {
        0.0
    } else {
        after.iter().find(|s| s.diagnosis == class).map_or(f64::NAN, |s| s.t - t0)
    };
    let wrong = after.iter().any(|s| {
        (s.diagnosis.is_specific() && s.diagnosis != class)
            || (s.flags[0] && class != Class::EGR_FLOW)
            || (s.flags[1] && class != Class::VGT_FLOW)
            || (s.flags[2] && class != Class::EGR_LEAK)
    });
    let last = tr.last().expect("a run has samples");
    let est_err = match class {
        Class::EGR_FLOW => (last.diag_est[0] - mag).abs() / mag.abs(),
        Class::VGT_FLOW => (last.diag_est[1] - mag).abs() / mag.abs(),
        Class::EGR_LEAK => (last.diag_est[2] - mag).abs() / mag.abs(),
        c if c.is_sensor() => (last.sensor_bias_hat - mag).abs() / mag.abs(),
        _ => f64::NAN,
    };
    let mut track = [f64::NAN; 4];
    if !t_iso.is_nan() {
        let w: Vec<&&Sample> = after.iter().filter(|s| s.t >= t0 + t_iso + 3.0).collect();
        if !w.is_empty() {
            track[0] = w.iter().fold(0.0f64, |m, s| m.max((s.x_egr - s.x_ref).abs()));
            track[1] = w.iter().fold(0.0f64, |m, s| m.max((s.lambda - s.lambda_ref).abs()));
        }
        let w: Vec<&&Sample> = after.iter().filter(|s| s.t >= last.t - 3.0).collect();
        let n = w.len() as f64;
        track[2] = (w.iter().map(|s| s.x_egr - s.x_ref).sum::<f64>() / n).abs();
        track[3] = (w.iter().map(|s| s.lambda - s.lambda_ref).sum::<f64>() / n).abs();
    }
    let k = main_residual(class);
    let ratio = after.iter().fold(0.0f64, |m, s| m.max(s.diag_r[k].abs())) / nu;
    let t_big = after.iter().find(|s| s.diag_r[k].abs() >= 1.5 * nu).map_or(f64::NAN, |s| s.t - t0);
    let flag = if matches!(class, Class::VGT_FLOW | Class::VGT_STUCK) { 4 } else { 3 };
    let end: Vec<&Sample> = tr.iter().filter(|s| s.t >= last.t - 3.0).collect();
    let saturated = 2 * end.iter().filter(|s| s.flags[flag]).count() > end.len();
    Res {
        injected: class,
        mag,
        alg: run.0,
        point: run.1,
        t0,
        diagnosed: last.diagnosis,
        wrong,
        early,
        t_det,
        t_iso,
        est_err,
        saturated,
        track,
        ratio,
        t_big,
    }
}

/// Whether a fault-free run raised anything (diagnosis or any fault flag); the first such sample.
pub fn first_alarm(tr: &[Sample]) -> Option<&Sample> {
    tr.iter().find(|s| s.diagnosis != Class::NONE || s.flags[..3].iter().any(|f| *f) || s.diag_flags.iter().any(|f| *f))
}

/// The `q` quantile of the non-NaN values (NaN if none).
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}
