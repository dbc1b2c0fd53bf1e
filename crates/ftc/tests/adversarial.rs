//! Regression tests of issue 7 through the FMI layer ([`fmi2::Instance`], the same guard —
//! state machine, `catch_unwind`, range checks — as the exported C functions): sample periods,
//! step sizes and absolute times that hung the FMU, parameters that made its state non-finite
//! with fmi2OK, and corrupted FMU states that aborted, panicked (fmi2Fatal) or hung.
//!
//! Every case runs on a worker thread with a deadline, so that a hang is a failure and not a
//! stuck test. The contract: every call returns fmi2OK (then every Real output and local is
//! finite and the controller keeps sampling) or fmi2Error; never fmi2Fatal, a hang or an abort.

use std::sync::mpsc;
use std::time::Duration;

use fmi2::ffi::{fmi2Error, fmi2Fatal, fmi2OK, fmi2Status};
use fmi2::{Call, Causality, Fmi2Res, Instance, Kind, Logger};
use ftc::fmu::{AirPathFTC, MAX_SAMPLES_PER_STEP, VARIABLES, time_resolution};
use serde_json::Value;

type Inst = Instance<AirPathFTC>;

const INPUTS: [(&str, f64); 7] = [
    ("n_e", 1500.0),
    ("u_delta", 120.0),
    ("p_im", 1.9e5),
    ("p_em", 2.3e5),
    ("W_c", 0.23),
    ("omega_t", 8000.0),
    ("T_em", 750.0),
];

fn vr(name: &str) -> u32 {
    VARIABLES.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")).vr
}

/// Runs `f` on a worker thread; fails the test if it does not finish within `secs`.
fn within<R: Send + 'static>(secs: u64, what: String, f: impl FnOnce() -> R + Send + 'static) -> R {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(r) => r,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("{what}: no answer within {secs} s (hang)"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("{what}: the worker panicked"),
    }
}

fn new_inst() -> Inst {
    Instance::new(Logger::recording(true), Some(&fmi2::guid::<AirPathFTC>()), None).unwrap()
}

fn set_real(i: &mut Inst, name: &str, v: f64) -> fmi2Status {
    let r = vr(name);
    i.call(Call::SetReal, |i| i.set_real(&[r], &[v]))
}

/// setupExperiment(t0), parameters, initialisation, nominal inputs; the first status that is
/// not fmi2OK, if any.
fn start(i: &mut Inst, t0: f64, params: &[(&str, f64)]) -> fmi2Status {
    let mut s = i.call(Call::SetupExperiment, |i| i.setup_experiment(None, t0, None));
    for (n, v) in params {
        if s == fmi2OK {
            s = set_real(i, n, *v);
        }
    }
    if s == fmi2OK {
        s = i.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode());
    }
    for (n, v) in INPUTS {
        if s == fmi2OK {
            s = set_real(i, n, v);
        }
    }
    if s == fmi2OK {
        s = i.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode());
    }
    s
}

fn step(i: &mut Inst, h: f64) -> fmi2Status {
    let t = i.time();
    i.call(Call::DoStep, |i| i.do_step(t, h))
}

fn samples(i: &mut Inst) -> i32 {
    let mut out = [0];
    let r = vr("samples");
    let _ = i.get_integer(&[r], &mut out);
    out[0]
}

/// Every Real output and local, `Err` naming the first non-finite one.
fn all_finite(i: &mut Inst) -> Result<(), String> {
    for v in VARIABLES.iter().filter(|v| matches!(v.causality, Causality::Output | Causality::Local)) {
        if let Kind::Real { .. } = v.kind {
            let mut out = [0.0];
            i.get_real(&[v.vr], &mut out).map_err(|e| format!("{}: {}", v.name, e.message))?;
            if !out[0].is_finite() {
                return Err(format!("{} = {}", v.name, out[0]));
            }
        }
    }
    Ok(())
}

fn last_error(i: &Inst) -> String {
    i.logger
        .records()
        .iter()
        .rev()
        .find(|(l, _)| matches!(l, fmi2::Level::Error))
        .map(|(_, m)| m.clone())
        .unwrap_or_default()
}

// ---- 1. sample period, work of one doStep ----------------------------------------------------

#[test]
fn sample_period_outside_its_declared_range_is_refused() {
    for ts in [1e-300, 1e-11, 1e-9, 9.99e-5, 0.1000001, 5e-324, 0.0, -0.01] {
        let (s, msg) = within(10, format!("sample_period = {ts:e}"), move || {
            let mut i = new_inst();
            let s = start(&mut i, 0.0, &[("sample_period", ts)]);
            let s = if s == fmi2OK { step(&mut i, 0.01) } else { s };
            (s, last_error(&i))
        });
        assert_eq!(s, fmi2Error, "sample_period = {ts} accepted");
        assert!(msg.contains("sample_period"), "{msg}");
    }
}

#[test]
fn sample_period_at_its_bounds_samples_every_period() {
    for ts in [1e-4, 0.1] {
        let n = within(20, format!("sample_period = {ts:e}"), move || {
            let mut i = new_inst();
            assert_eq!(start(&mut i, 0.0, &[("sample_period", ts)]), fmi2OK);
            for _ in 0..3 {
                assert_eq!(step(&mut i, 0.1), fmi2OK, "{}", last_error(&i));
            }
            all_finite(&mut i).unwrap();
            samples(&mut i)
        });
        assert_eq!(n as f64, (0.3 / ts).round(), "Ts = {ts}");
    }
}

#[test]
fn a_step_of_more_samples_than_the_maximum_is_refused_at_once() {
    let ts = 1e-4;
    for h in [MAX_SAMPLES_PER_STEP as f64 * ts * 1.01, 1e3, 1e12, 1e300] {
        let (s, msg, n) = within(10, format!("h = {h}"), move || {
            let mut i = new_inst();
            assert_eq!(start(&mut i, 0.0, &[("sample_period", ts)]), fmi2OK);
            let s = step(&mut i, h);
            (s, last_error(&i), samples(&mut i))
        });
        assert_eq!(s, fmi2Error, "h = {h}");
        // Refused by the controller's sample bound or, for steps the time axis cannot resolve,
        // by the plumbing's time-axis rule.
        assert!(msg.contains("samples") || msg.contains("too large"), "{msg}");
        assert_eq!(n, 0, "refused before any sample");
    }
    // Just below the maximum: taken, bounded.
    let n = within(120, "h at the maximum".into(), move || {
        let mut i = new_inst();
        assert_eq!(start(&mut i, 0.0, &[("sample_period", 0.1)]), fmi2OK);
        assert_eq!(step(&mut i, 0.1 * 1000.0), fmi2OK, "{}", last_error(&i));
        samples(&mut i)
    });
    assert_eq!(n, 1000);
}

// ---- the sample clock at large absolute times --------------------------------------------

/// The controller declares its sample clock's resolution (Ts/8) through `Slave::time_resolution`;
/// the plumbing's rule (ulp(t) ≤ TIME_RESOLUTION · resolution, i.e. 8 ulp(t) ≤ 10⁻⁶·Ts) refuses
/// the times beyond it, with the plumbing's message.
#[test]
fn times_beyond_the_sample_resolution_are_refused() {
    let res = time_resolution(0.01);
    assert_eq!(res, 0.01 / 8.0);
    let limit = |t: f64| fmi2::instance::ulp(t) > fmi2::instance::TIME_RESOLUTION * res;
    let lim = (0..64).map(|e| 2f64.powi(e)).find(|&t| limit(t)).unwrap();
    assert_eq!(lim, 2f64.powi(23));
    for t0 in [lim, 1e8, 1e14, 1e15, -1e12] {
        let (s, msg) = within(10, format!("t0 = {t0}"), move || {
            let mut i = new_inst();
            let mut s = start(&mut i, t0, &[]);
            for _ in 0..5 {
                if s == fmi2OK {
                    s = step(&mut i, 0.01);
                }
            }
            (s, last_error(&i))
        });
        assert_eq!(s, fmi2Error, "t0 = {t0}");
        assert!(msg.contains("too large") && msg.contains("internal step"), "{msg}");
    }
    // Within the limit: one sample per period, also across the limit's neighbourhood.
    for t0 in [-1e5, 1e5, lim - 1.0] {
        let n = within(10, format!("t0 = {t0}"), move || {
            let mut i = new_inst();
            assert_eq!(start(&mut i, t0, &[]), fmi2OK);
            for _ in 0..10 {
                assert_eq!(step(&mut i, 0.01), fmi2OK, "{}", last_error(&i));
            }
            samples(&mut i)
        });
        assert_eq!(n, 10, "t0 = {t0}");
    }
}

// ---- 4. every parameter at its extremes ----------------------------------------------------

/// The algorithms whose sample uses the parameter (every algorithm uses the rest).
fn algorithms_for(name: &str) -> &'static [i32] {
    // 1 STA, 2 VGSTA, 3 CESTA, 4 CESTA_L2, 5 ISM, 6 ISM_ADAPTIVE, 7 PI
    if name.starts_with("vg_") {
        &[2]
    } else if name.starts_with("ism_") {
        &[5, 6]
    } else if name.starts_with("isma") {
        &[6]
    } else if name.starts_with("pi_") {
        &[7]
    } else if name.starts_with("sta_") {
        &[1]
    } else if name.starts_with("cesta_") {
        &[3, 4]
    } else {
        &[4, 6, 1]
    }
}

/// One case: parameter `name` = `v` with `algorithm`, nominal start, a few hundred samples
/// with an operating-point step and a fault-like flow change. `Ok(accepted)` or a violation.
fn run_param_case(name: &'static str, v: f64, algorithm: i32) -> Result<bool, String> {
    let mut i = new_inst();
    let alg = vr("algorithm");
    let mut s = i.call(Call::SetInteger, |i| i.set_integer(&[alg], &[algorithm]));
    assert_eq!(s, fmi2OK);
    s = start(&mut i, 0.0, &[(name, v)]);
    if s == fmi2OK {
        let mut got = [0.0];
        i.get_real(&[vr("sample_period")], &mut got).unwrap();
        let ts = got[0];
        for k in 0..300 {
            if k == 100 {
                set_real(&mut i, "n_e", 1200.0);
                set_real(&mut i, "u_delta", 180.0);
            }
            if k == 200 {
                set_real(&mut i, "W_c", 0.3);
                set_real(&mut i, "p_em", 2.8e5);
            }
            s = step(&mut i, ts);
            if s != fmi2OK {
                break;
            }
            all_finite(&mut i).map_err(|e| format!("fmi2OK with a non-finite value after {k} samples: {e}"))?;
        }
        if s == fmi2OK {
            return Ok(true);
        }
    }
    if s == fmi2Fatal {
        return Err(format!("fmi2Fatal: {}", last_error(&i)));
    }
    if s != fmi2Error {
        return Err(format!("status {s}"));
    }
    Ok(false)
}

#[test]
fn every_real_parameter_has_a_declared_range_and_is_safe_at_its_extremes() {
    let mut checked = 0;
    for v in VARIABLES.iter().filter(|v| v.causality == Causality::Parameter) {
        let Kind::Real { min, max, .. } = v.kind else { continue };
        let (lo, hi) = (
            min.unwrap_or_else(|| panic!("{} has no min", v.name)),
            max.unwrap_or_else(|| panic!("{} has no max", v.name)),
        );
        assert!(lo < hi && lo.is_finite() && hi.is_finite(), "{}: [{lo}, {hi}]", v.name);
        let eps = 1e-9 * (hi - lo);
        let values = [lo, hi, lo - eps, hi + eps, 0.5 * (lo + hi), 1e-308, 5e-324, 1e308, -1e308, -1.0];
        for x in values {
            let inside = x >= lo && x <= hi && (x == 0.0 || x.is_normal());
            for &alg in algorithms_for(v.name) {
                let name = v.name;
                let r = within(60, format!("{name} = {x}"), move || run_param_case(name, x, alg));
                match r {
                    Err(e) => panic!("{name} = {x}, algorithm {alg}: {e}"),
                    Ok(true) => assert!(inside, "{name} = {x} outside [{lo}, {hi}] (or subnormal) accepted"),
                    Ok(false) => {
                        // An in-range value may only be refused for a relation with another
                        // parameter at its default (limits, start positions).
                        assert!(
                            !inside
                                || matches!(
                                    name,
                                    "u_egr_min"
                                        | "u_egr_max"
                                        | "u_vgt_min"
                                        | "u_vgt_max"
                                        | "u_egr_start"
                                        | "u_vgt_start"
                                ),
                            "{name} = {x} inside [{lo}, {hi}] refused (algorithm {alg})"
                        );
                    }
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 57 * 10, "{checked}");
}

// ---- 2./3. corrupted FMU states ---------------------------------------------------------------

/// A serialized state after 20 samples (`algorithm`), as JSON.
fn state_json(algorithm: i32) -> Value {
    let mut i = new_inst();
    let alg = vr("algorithm");
    assert_eq!(i.call(Call::SetInteger, |i| i.set_integer(&[alg], &[algorithm])), fmi2OK);
    assert_eq!(start(&mut i, 0.0, &[]), fmi2OK);
    for _ in 0..20 {
        assert_eq!(step(&mut i, 0.01), fmi2OK);
    }
    let bytes = i.serialize_snapshot(&i.snapshot()).unwrap();
    serde_json::from_slice(&bytes).unwrap()
}

/// Deserializes and sets `doc`, then 10 doSteps of 10 ms: `Ok(true)` if accepted and all OK
/// (outputs finite, sampling continued), `Ok(false)` if refused with fmi2Error, `Err` else.
fn run_state_case(doc: &Value) -> Result<bool, String> {
    let bytes = serde_json::to_vec(doc).unwrap();
    let mut i = new_inst();
    assert_eq!(start(&mut i, 0.0, &[]), fmi2OK);
    let mut snap = None;
    let s = i.call(Call::DeSerializeFMUstate, |i| {
        snap = Some(i.deserialize_snapshot(&bytes)?);
        Ok(Fmi2Res::Ok)
    });
    let check = |s: fmi2Status, i: &Inst| -> Result<(), String> {
        if s == fmi2OK || s == fmi2Error { Ok(()) } else { Err(format!("status {s}: {}", last_error(i))) }
    };
    check(s, &i)?;
    if s != fmi2OK {
        return Ok(false);
    }
    let snap = snap.unwrap();
    let s = i.call(Call::SetFMUstate, |i| i.restore(&snap));
    check(s, &i)?;
    if s != fmi2OK {
        return Ok(false);
    }
    let before = samples(&mut i);
    for _ in 0..10 {
        if i.state() != fmi2::ModelState::StepComplete {
            return Ok(false); // restored a terminated / initialisation-mode state: no stepping
        }
        let s = step(&mut i, 0.01);
        check(s, &i)?;
        if s != fmi2OK {
            return Ok(false);
        }
        all_finite(&mut i).map_err(|e| format!("fmi2OK with a non-finite value: {e}"))?;
    }
    let after = samples(&mut i);
    if after < before.saturating_add(9) {
        return Err(format!("accepted, but the controller stopped sampling: {before} -> {after} samples in 10 steps"));
    }
    Ok(true)
}

/// Every leaf of `v` (paths as JSON pointers).
fn leaves(v: &Value, path: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => m.iter().for_each(|(k, x)| leaves(x, format!("{path}/{k}"), out)),
        Value::Array(a) => {
            out.push(path.clone()); // the array itself (length mutations)
            a.iter().enumerate().for_each(|(k, x)| leaves(x, format!("{path}/{k}"), out))
        }
        _ => out.push(path),
    }
}

fn mutations(v: &Value) -> Vec<Value> {
    let num = |x: f64| serde_json::Number::from_f64(x).map(Value::Number).unwrap();
    match v {
        Value::Number(_) => vec![
            num(-1.0),
            num(0.0),
            num(1e308),
            num(-1e308),
            num(1e-308),
            num(5e-324),
            Value::Null, // NaN / Inf as serde_json writes them
            Value::from(u64::MAX),
            Value::from(1u64 << 53),
        ],
        Value::Bool(b) => vec![Value::Bool(!b)],
        Value::Array(a) => {
            let mut m = vec![Value::Array(vec![])];
            if !a.is_empty() {
                m.push(Value::Array(a[..a.len() - 1].to_vec()));
                let mut longer = a.clone();
                longer.push(a[0].clone());
                m.push(Value::Array(longer));
            }
            m
        }
        Value::Null => vec![num(0.0)],
        Value::String(_) => vec![Value::String("X".into())],
        Value::Object(_) => vec![],
    }
}

#[test]
fn every_field_of_a_serialized_state_mutated_is_refused_or_harmless() {
    for algorithm in [4, 2] {
        let doc = state_json(algorithm);
        // The snapshot of the instance (clock, times) and the whole model.
        let mut paths = vec![];
        leaves(&doc["snapshot"], "/snapshot".into(), &mut paths);
        assert!(paths.len() > 300, "{}", paths.len());
        // One worker runs every mutation and reports each; a case without a report in time is a hang.
        let (tx, rx) = mpsc::channel::<(String, Result<bool, String>)>();
        let d2 = doc.clone();
        std::thread::spawn(move || {
            // The untouched state is accepted.
            let _ = tx.send(("(unchanged)".into(), run_state_case(&d2)));
            for p in &paths {
                for m in mutations(d2.pointer(p).unwrap()) {
                    let mut d = d2.clone();
                    *d.pointer_mut(p).unwrap() = m.clone();
                    let r = run_state_case(&d);
                    let what =
                        format!("{p} = {}", serde_json::to_string(&m).unwrap().chars().take(60).collect::<String>());
                    if tx.send((what, r)).is_err() {
                        return;
                    }
                }
            }
        });
        let (mut n, mut accepted, mut last) = (0, 0, String::from("(start)"));
        loop {
            match rx.recv_timeout(Duration::from_secs(30)) {
                Ok((what, r)) => {
                    match r {
                        Ok(true) => accepted += 1,
                        Ok(false) => assert!(what != "(unchanged)", "the untouched state was refused"),
                        Err(e) => panic!("algorithm {algorithm}, {what}: {e}"),
                    }
                    n += 1;
                    last = what;
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => panic!("algorithm {algorithm}: hang after {last}"),
            }
        }
        eprintln!("algorithm {algorithm}: {n} mutated states, {accepted} accepted and harmless, the rest refused");
        assert!(n > 2000, "{n}");
    }
}

/// The three states of the issue, by name (also covered by the sweep above).
#[test]
fn the_reported_corrupted_states_are_refused() {
    let doc = state_json(4);
    let cases: Vec<(&str, Vec<(&str, Value)>)> = vec![
        ("empty replica history", vec![("/snapshot/model/ctl/replica/hist", Value::Array(vec![]))]),
        ("negative BSR_opt", vec![("/snapshot/model/ctl/plant/BSR_opt", Value::from(-1.0))]),
        ("huge tau_degr", vec![("/snapshot/model/ctl/plant/tau_degr", Value::from(1e9))]),
        (
            "sample clock far from the instance clock",
            vec![("/snapshot/clock/t", Value::from(1e12)), ("/snapshot/model/t0", Value::from(-1e12))],
        ),
        ("sample index far ahead", vec![("/snapshot/model/k", Value::from(1u64 << 40))]),
        (
            "sample period 1e-11 in both copies",
            vec![
                ("/snapshot/model/params/sample_period", Value::from(1e-11)),
                ("/snapshot/model/ctl/p/sample_period", Value::from(1e-11)),
            ],
        ),
    ];
    for (name, muts) in cases {
        let mut d = doc.clone();
        for (p, v) in muts {
            *d.pointer_mut(p).unwrap_or_else(|| panic!("{p}")) = v;
        }
        let r = within(20, name.to_string(), move || run_state_case(&d));
        assert_eq!(r, Ok(false), "{name}");
    }
    // The plumbing's clock keeps only the last step size (the tolerance of the next point): a
    // huge one widens the tolerance but must stay harmless (bounded steps, finite values, the
    // controller keeps sampling).
    let mut d = doc.clone();
    *d.pointer_mut("/snapshot/clock/h_last").expect("/snapshot/clock/h_last") = Value::from(1e308);
    let r = within(20, "instance clock h_last 1e308".to_string(), move || run_state_case(&d));
    assert!(r.is_ok(), "instance clock h_last 1e308: {r:?}");
}
