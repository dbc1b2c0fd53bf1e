//! Diagnosis benchmark (issue 10 item 4, docs/diagnosis.md#benchmark): every fault class × two
//! magnitudes × two onsets × the 3×3 envelope grid (n_e 1000/1500/2000 rpm, u_δ 50/130/210 mg)
//! × the algorithms, with sensor noise, on the pure-Rust closed loop; plus fault-free runs on
//! the thesis profile and the fast cycle with and without noise. Prints the confusion matrix
//! (injected → diagnosed at the end of the run), detection and isolation times, wrong-class
//! and false-alarm rates, the estimates and the tracking of the true λ_O and x_egr.
//!
//! Every run holds its grid point until 1 s after the onset and then steps u_δ by 30 mg
//! towards the middle of the range: the stuck faults are not detectable before a command
//! moves, and the flow-gain/leak/stuck hypotheses of a path are told apart only by a change of
//! the valve flow (docs/diagnosis.md#isolability).
//!
//! `cargo run --release -p ftc --example diagnosis [-- --algs CESTA_L2,STA] [--quick]`

use airpath::Faults;
use ftc::diagnosis::Class;
use ftc::sim::{Drive, FastCycle, Noise, RunConfig, Sample, Segment, run_cfg};
use ftc::{Algorithm, Params};

/// One faulty case: class, magnitude, the plant faults for onset `t0`.
fn faults(class: Class, mag: f64, t0: f64) -> Faults {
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

/// Result of one faulty run.
#[derive(Clone, Debug)]
struct Res {
    injected: Class,
    mag: f64,
    diagnosed: Class,
    wrong: bool,
    early: bool,
    t_det: f64,
    t_iso: f64,
    est_err: f64,
    track: [f64; 4],
}

fn evaluate(tr: &[Sample], class: Class, mag: f64, t0: f64) -> Res {
    let after: Vec<&Sample> = tr.iter().filter(|s| s.t >= t0 - 1e-9).collect();
    let early = tr.iter().any(|s| s.t < t0 - 1e-9 && s.diagnosis != Class::NONE);
    let t_det = after.iter().find(|s| s.diagnosis != Class::NONE).map_or(f64::NAN, |s| s.t - t0);
    let t_iso = after.iter().find(|s| s.diagnosis == class).map_or(f64::NAN, |s| s.t - t0);
    let specific = |c: Class| c != Class::NONE && c != Class::UNKNOWN;
    // A wrong-class flag: another specific class reported, or an estimate-based flag of
    // another class raised, after the onset.
    let wrong_at = after.iter().find(|s| {
        (specific(s.diagnosis) && s.diagnosis != class)
            || (s.flags[0] && class != Class::EGR_FLOW)
            || (s.flags[1] && class != Class::VGT_FLOW)
            || (s.flags[2] && class != Class::EGR_LEAK)
    });
    if let Some(s) = wrong_at
        && std::env::var_os("DIAG_DEBUG").is_some()
    {
        println!("  wrong at {:.2}: {} flags {:?} r {:?}", s.t - t0, s.diagnosis.name(), &s.flags[..3], s.diag_r);
    }
    if std::env::var_os("DIAG_DEBUG").is_some() {
        println!(
            "  {} {mag}: end {} scores {:?}",
            class.name(),
            tr.last().unwrap().diagnosis.name(),
            tr.last().unwrap().diag_scores
        );
    }
    let wrong = wrong_at.is_some();
    let last = tr.last().unwrap();
    let est_err = match class {
        Class::EGR_FLOW => (last.diag_est[0] - mag).abs() / mag.abs(),
        Class::VGT_FLOW => (last.diag_est[1] - mag).abs() / mag.abs(),
        Class::EGR_LEAK => (last.diag_est[2] - mag).abs() / mag.abs(),
        c if c.is_sensor() => (last.sensor_bias_hat - mag).abs() / mag.abs(),
        _ => f64::NAN,
    };
    // Tracking of the true x_egr and λ_O once isolated: the largest deviation from 3 s after
    // the isolation on, and the steady deviation (mean over the last 3 s).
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
    if std::env::var_os("DIAG_DEBUG").is_some() {
        let w: Vec<&&Sample> = after.iter().filter(|s| s.t >= last.t - 3.0).collect();
        let m = |f: fn(&Sample) -> f64| w.iter().map(|s| f(s)).sum::<f64>() / w.len() as f64;
        println!(
            "  {} {mag}: last 3 s mean x−x^d {:+.4}, λ−λ^d {:+.3}, bias_hat {:.4}, est {:?}",
            class.name(),
            m(|s| s.x_egr - s.x_ref),
            m(|s| s.lambda - s.lambda_ref),
            last.sensor_bias_hat,
            last.diag_est
        );
    }
    Res { injected: class, mag, diagnosed: last.diagnosis, wrong, early, t_det, t_iso, est_err, track }
}

fn pct(v: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let algs: Vec<Algorithm> = match args.iter().position(|a| a == "--algs") {
        Some(i) => args[i + 1]
            .split(',')
            .map(|n| Algorithm::ALL.into_iter().find(|a| a.name() == n).ok_or(format!("unknown algorithm {n}")))
            .collect::<Result<_, _>>()?,
        None => Algorithm::ALL.to_vec(),
    };
    let grid_n: &[f64] = if quick { &[1500.0] } else { &[1000.0, 1500.0, 2000.0] };
    let grid_d: &[f64] = if quick { &[130.0] } else { &[50.0, 130.0, 210.0] };
    let onsets = [10.0, 13.3];
    let mut res: Vec<Res> = vec![];
    let mut seed = 1000u64;
    for alg in &algs {
        let p = Params { algorithm: *alg, ..Params::default() };
        for &n in grid_n {
            for &d in grid_d {
                for (class, mags) in CASES {
                    for mag in mags {
                        for t0 in onsets {
                            // u_δ step of 30 mg 1 s after the onset, towards the middle (stuck
                            // faults: the direction is the "magnitude").
                            let up = if matches!(class, Class::EGR_STUCK | Class::VGT_STUCK) {
                                mag > 0.0
                            } else {
                                d < 130.0 || (d == 130.0 && t0 < 12.0)
                            };
                            let d2 = if up { (d + 30.0).min(210.0) } else { (d - 30.0).max(50.0) };
                            let segs = vec![
                                Segment { t0: 0.0, from: (n, d), to: (n, d), ramp: 0.0 },
                                Segment { t0: t0 + 1.0, from: (n, d), to: (n, d2), ramp: 0.0 },
                            ];
                            seed += 1;
                            let cfg = RunConfig {
                                drive: Drive::Fast(FastCycle { segments: segs }),
                                noise: Some(Noise::realistic(seed)),
                                faults: faults(class, mag, t0),
                                ..RunConfig::thesis(t0 + 10.0)
                            };
                            let tr = run_cfg(&p, &cfg)?;
                            let r = evaluate(&tr, class, mag, t0);
                            if r.diagnosed != class || r.wrong || r.early {
                                println!(
                                    "miss: {} {n}/{d} {} {mag} t0 {t0}: diagnosed {} (det {:.2} s, iso {:.2} s, wrong {}, early {})",
                                    alg.name(),
                                    class.name(),
                                    r.diagnosed.name(),
                                    r.t_det,
                                    r.t_iso,
                                    r.wrong,
                                    r.early
                                );
                            }
                            res.push(r);
                        }
                    }
                }
            }
        }
    }

    // Fault-free runs: thesis profile and fast cycle, with and without noise.
    let mut nf_runs = 0;
    let mut nf_alarms = 0;
    let mut nf_time = 0.0;
    for alg in &algs {
        let p = Params { algorithm: *alg, ..Params::default() };
        for noise in [false, true] {
            let fast: &[u64] = if quick { &[7] } else { &[7, 8] };
            let mut cfgs = vec![("thesis".to_string(), RunConfig::thesis(180.0))];
            for &s in fast {
                cfgs.push((
                    format!("fast {s}"),
                    RunConfig {
                        drive: Drive::Fast(FastCycle::new(s, 90.0, (1500.0, 120.0))),
                        ..RunConfig::thesis(90.0)
                    },
                ));
            }
            for (name, cfg) in cfgs {
                seed += 1;
                let cfg = RunConfig { noise: noise.then(|| Noise::realistic(seed)), ..cfg };
                let tr = run_cfg(&p, &cfg)?;
                nf_runs += 1;
                nf_time += cfg.duration;
                let bad = tr.iter().find(|s| {
                    s.diagnosis != Class::NONE || s.flags[..3].iter().any(|f| *f) || s.diag_flags.iter().any(|f| *f)
                });
                if let Some(s) = bad {
                    nf_alarms += 1;
                    println!(
                        "false alarm: {} {name} noise {noise}: {} at {:.2} s (flags {:?})",
                        alg.name(),
                        s.diagnosis.name(),
                        s.t,
                        s.flags
                    );
                }
            }
        }
    }

    println!("\n## Diagnosis benchmark\n");
    println!(
        "algorithms {:?}; grid n_e {grid_n:?} × u_δ {grid_d:?}; onsets {onsets:?}; noise σ = (500 Pa, 1000 Pa, 0.002 kg/s); {} faulty runs\n",
        algs.iter().map(|a| a.name()).collect::<Vec<_>>(),
        res.len()
    );
    print!("| injected \\ diagnosed |");
    for c in Class::ALL {
        print!(" {} |", c.name());
    }
    println!();
    println!("|---|{}", "---|".repeat(Class::ALL.len()));
    for (class, _) in CASES {
        print!("| {} |", class.name());
        for c in Class::ALL {
            let k = res.iter().filter(|r| r.injected == class && r.diagnosed == c).count();
            print!(" {k} |");
        }
        println!();
    }
    println!(
        "\n| class | runs | correct % | wrong-class % | false alarm before onset % | detection p50/p95/max s | isolation p50/p95/max s | estimate error p50/max % | max |x_egr − x^d| p95 | max |λ_O − λ^d| p95 |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let total = res.len() as f64;
    for (class, _) in CASES {
        let rs: Vec<&Res> = res.iter().filter(|r| r.injected == class).collect();
        let n = rs.len() as f64;
        let det: Vec<f64> = rs.iter().map(|r| r.t_det).collect();
        let iso: Vec<f64> = rs.iter().map(|r| r.t_iso).collect();
        let est: Vec<f64> = rs.iter().map(|r| 100.0 * r.est_err).collect();
        let tr: Vec<Vec<f64>> = (0..4).map(|k| rs.iter().map(|r| r.track[k]).collect()).collect();
        println!(
            "| {} | {} | {:.1} | {:.1} | {:.1} | {:.2}/{:.2}/{:.2} | {:.2}/{:.2}/{:.2} | {:.1}/{:.1} | {:.4}/{:.4} | {:.3}/{:.3} | {:.4}/{:.4} | {:.3}/{:.3} |",
            class.name(),
            rs.len(),
            100.0 * rs.iter().filter(|r| r.diagnosed == class).count() as f64 / n,
            100.0 * rs.iter().filter(|r| r.wrong).count() as f64 / n,
            100.0 * rs.iter().filter(|r| r.early).count() as f64 / n,
            pct(&det, 0.5),
            pct(&det, 0.95),
            pct(&det, 1.0),
            pct(&iso, 0.5),
            pct(&iso, 0.95),
            pct(&iso, 1.0),
            pct(&est, 0.5),
            pct(&est, 1.0),
            pct(&tr[0], 0.95),
            pct(&tr[0], 1.0),
            pct(&tr[1], 0.95),
            pct(&tr[1], 1.0),
            pct(&tr[2], 0.95),
            pct(&tr[2], 1.0),
            pct(&tr[3], 0.95),
            pct(&tr[3], 1.0),
        );
    }
    let correct = res.iter().filter(|r| r.diagnosed == r.injected).count() as f64;
    let wrong = res.iter().filter(|r| r.wrong).count() as f64;
    println!(
        "\nall faulty runs: correct {:.1} %, wrong-class {:.1} %, false alarm before onset {:.1} %",
        100.0 * correct / total,
        100.0 * wrong / total,
        100.0 * res.iter().filter(|r| r.early).count() as f64 / total
    );
    let _ = res.iter().map(|r| r.mag).sum::<f64>();
    println!(
        "fault-free runs (thesis profile, fast cycle; with and without noise): {nf_alarms} of {nf_runs} with an alarm, {nf_time:.0} s"
    );
    Ok(())
}
