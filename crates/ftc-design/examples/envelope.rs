//! Envelope benchmark of the closed loop (issue 9): operating points × plant starts ×
//! algorithms on the pure-Rust loop (controller + full airpath plant at Ts = 10 ms).
//!
//! Per algorithm it prints
//! * convergence time (x_egr within 0.01, λ_O within 0.05 of the set-point, staying), worst over
//!   the grid, with a bumpless start and with the default start positions (∞: not settled
//!   within the run);
//! * settled u_egr peak-to-peak after removing a straight line over the last 8 s of a 20 s run
//!   at a constant set-point (the limit-cycle metric), without fault and under ±20 % EGR /
//!   ±12 % VGT flow faults;
//! * flagged seconds without fault over the grid and on 300 s of the seeded fast cycle (with
//!   and without sensor noise);
//! * for the adaptive algorithms, the largest relative error of the faulty actuator's estimate
//!   (mean of Δ̂ over the last 4 s against the injected value) under those faults, and the
//!   number of cases above 5 %;
//! * λ_O min on the fast cycle without and with the smoke limit.
//!
//! With `--noise-table` it prints instead the law's response to the sensor noise
//! ([`Noise::realistic`], two seeds per case) over the grid, from the set-point positions and
//! from the far starts, bumpless and with the default start: the settled u_egr peak-to-peak
//! and RMS after removing a straight line over the last 8 s of a 20 s run, the largest true
//! |x_egr − x_egr^d| and |λ_O − λ_O^d| over that window, and the convergence time.
//!
//! `cargo run --release -p ftc-design --example envelope [-- --alg CESTA_L2,PI --quick --detail]`
//! (`--conv-only`: the convergence and fault-free p2p columns only, without the fault runs and
//! the fast cycle; `--list`: every case's convergence time on stderr; `--random N --seed S`:
//! instead of the grid, N seeded random off-grid cases, a point in 1000–2000 rpm × 50–210 mg
//! and a start in 0–80 % EGR × 20–100 % VGT each; `--noise`: the sensor noise on the
//! convergence runs, a seed per case).

use airpath::Faults;
use ftc::params::{Algorithm, Params};
use ftc_design::cli::{option, with_overrides};
use ftc_design::sim::{
    Drive, FastCycle, Noise, RunConfig, Sample, convergence_time, flagged_time, run_cfg, settled_p2p,
};

const N_E: [f64; 5] = [1000.0, 1250.0, 1500.0, 1750.0, 2000.0];
const U_D: [f64; 5] = [50.0, 90.0, 130.0, 170.0, 210.0];
/// (n_e, u_δ, plant start).
type Case = (f64, f64, Option<(f64, f64)>);
const STARTS: [Option<(f64, f64)>; 4] = [Some((0.0, 100.0)), Some((20.0, 50.0)), Some((80.0, 20.0)), None];

/// Default parameters for `alg` with the `--set key=json` overrides of the command line.
fn params(args: &[String], alg: Algorithm) -> Params {
    with_overrides(Params { algorithm: alg, ..Params::default() }, args).unwrap_or_else(|e| panic!("{e}"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |k: &str| option(&args, k);
    let quick = args.iter().any(|a| a == "--quick");
    let detail = args.iter().any(|a| a == "--detail");
    // --conv-only: the convergence columns only (no fault runs, no fast cycle).
    let conv_only = args.iter().any(|a| a == "--conv-only");
    // --list: every case's convergence time on stderr (for before/after comparisons).
    let list = args.iter().any(|a| a == "--list");
    let algs: Vec<Algorithm> = match get("--alg") {
        Some(a) => Algorithm::ALL.iter().copied().filter(|x| a.split(',').any(|n| n == x.name())).collect(),
        None => Algorithm::ALL.to_vec(),
    };
    let (ne, ud): (Vec<f64>, Vec<f64>) =
        if quick { (vec![1000.0, 1500.0, 2000.0], vec![50.0, 130.0, 210.0]) } else { (N_E.to_vec(), U_D.to_vec()) };
    // Random seeded extra points with their plant starts.
    let extra = random_cases(if quick { 4 } else { 12 }, 9);
    let fast = FastCycle::new(2024, 300.0, (1500.0, 120.0));
    // --random N --seed S: N seeded random off-grid cases instead of the grid; --noise: sensor
    // noise on the convergence runs.
    let random: Option<usize> = get("--random").map(|s| s.parse().expect("--random needs a case count"));
    let seed: u64 = get("--seed").map_or(1, |s| s.parse().expect("--seed needs an unsigned integer"));
    let noisy = args.iter().any(|a| a == "--noise") && get("--csv").is_none();
    // One case to a CSV: --case n_e,u_delta[,u_egr0,u_vgt0] [--default-start] [--fault egr,vgt]
    // [--fast] [--noise] [--smoke] [--dur s] --csv path
    if let Some(path) = get("--csv") {
        let v: Vec<f64> = get("--case").unwrap_or("1500,120".into()).split(',').map(|x| x.parse().unwrap()).collect();
        let fl: Vec<f64> = get("--fault").unwrap_or("0,0".into()).split(',').map(|x| x.parse().unwrap()).collect();
        let faults =
            Faults { egr_flow: fl[0], egr_flow_time: 2.0, vgt_flow: fl[1], vgt_flow_time: 2.0, ..Faults::default() };
        let cfg = RunConfig {
            drive: if args.iter().any(|a| a == "--fast") {
                Drive::Fast(fast.clone())
            } else {
                Drive::Constant(v[0], v[1])
            },
            plant_start: if v.len() >= 4 { Some((v[2], v[3])) } else { None },
            bumpless: !args.iter().any(|a| a == "--default-start"),
            noise: if args.iter().any(|a| a == "--noise") { Some(Noise::realistic(7)) } else { None },
            smoke_limit: args.iter().any(|a| a == "--smoke"),
            faults,
            ..RunConfig::thesis(get("--dur").map_or(20.0, |d| d.parse().unwrap()))
        };
        let p = params(&args, algs[0]);
        let tr = run_cfg(&p, &cfg).unwrap();
        let mut s = String::from(
            "t,n_e,u_drv,u_delta,u_dmax,u_egr,u_vgt,S1,S2,lambda,lambda_ref,x_egr,x_ref,d_egr,d_vgt,f_egr,f_vgt,f_leak,sat_egr,sat_vgt\n",
        );
        for r in &tr {
            s += &format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                r.t,
                r.n_e,
                r.fuel[0],
                r.fuel[1],
                r.fuel[2],
                r.u_egr,
                r.u_vgt,
                r.S1,
                r.S2,
                r.lambda,
                r.lambda_ref,
                r.x_egr,
                r.x_ref,
                r.delta[0],
                r.delta[1],
                r.flags[0] as u8,
                r.flags[1] as u8,
                r.flags[2] as u8,
                r.flags[3] as u8,
                r.flags[4] as u8
            );
        }
        std::fs::write(&path, s).unwrap();
        println!(
            "conv {:.2} s, p2p {:.2} %, FA {:?} s, λ min {:.3}",
            convergence_time(&tr, 0.01, 0.05),
            settled_p2p(&tr, 12.0, |s: &Sample| s.u_egr),
            flagged_time(&tr, p.sample_period),
            tr.iter().fold(f64::INFINITY, |a, s| a.min(s.lambda))
        );
        return;
    }
    if args.iter().any(|a| a == "--noise-table") {
        noise_table(&args, &algs, &ne, &ud);
        return;
    }
    if conv_only {
        println!("| alg | conv bumpless max s (n>3 s) | conv default max s (n>5 s) | p2p u_egr no fault max % (n>2) |");
        println!("|---|---|---|---|");
    } else {
        println!(
            "| alg | conv bumpless max s (n>3 s) | conv default max s (n>5 s) | p2p u_egr no fault max % (n>2) | p2p fault max % (n>3) | Δ̂ error fault max % (n>5) | FA grid s | FA fast s | FA fast+noise s | λ min fast | λ min fast+smoke |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
    }
    for alg in algs {
        let t0 = std::time::Instant::now();
        let p = params(&args, alg);
        let ts = p.sample_period;
        let (mut cb, mut cd) = (Worst::default(), Worst::default());
        let (mut p2p, mut np2p, mut fa_grid) = (0.0f64, 0, 0.0);
        let mut cases: Vec<Case> = vec![];
        for &n in &ne {
            for &d in &ud {
                for st in STARTS {
                    cases.push((n, d, st));
                }
            }
        }
        cases.extend_from_slice(&extra);
        if let Some(k) = random {
            cases = random_cases(k, seed);
        }
        for (i, &(n, d, st)) in cases.iter().enumerate() {
            for bumpless in [true, false] {
                let noise = if noisy { Some(Noise::realistic(seed.wrapping_mul(1000) + i as u64)) } else { None };
                let cfg = RunConfig {
                    drive: Drive::Constant(n, d),
                    plant_start: st,
                    bumpless,
                    noise,
                    ..RunConfig::thesis(20.0)
                };
                let tr = match run_cfg(&p, &cfg) {
                    Ok(tr) => tr,
                    Err(e) => {
                        println!("| {} | FAILED at {n}/{d} {st:?}: {e} |", alg.name());
                        continue;
                    }
                };
                let c = convergence_time(&tr, 0.01, 0.05);
                let pp = settled_p2p(&tr, 12.0, |s: &Sample| s.u_egr);
                let fa: f64 = flagged_time(&tr, ts).iter().sum();
                fa_grid += fa;
                tally(c, bumpless, &mut cb, &mut cd);
                p2p = p2p.max(pp);
                np2p += (pp > 2.0) as usize;
                if list {
                    eprintln!("case {} {n:.1} {d:.1} {st:?} {bumpless} {c:.2}", alg.name());
                }
                if detail && (c > if bumpless { 3.0 } else { 5.0 } || pp > 2.0 || fa > 0.0) {
                    eprintln!(
                        "  {} n={n:.0} d={d:.0} start={st:?} bumpless={bumpless}: conv {c:.2} s, p2p {pp:.2} %, FA {fa:.2} s",
                        alg.name()
                    );
                }
            }
        }
        if conv_only {
            println!(
                "| {} | {:.2} ({}) | {:.2} ({}) | {p2p:.2} ({np2p}) |",
                alg.name(),
                cb.max,
                cb.over,
                cd.max,
                cd.over
            );
            continue;
        }
        // Faults: ±20 % EGR, ±12 % VGT from 2 s, bumpless start at the set-point positions.
        let (mut p2pf, mut np2pf, mut derr, mut nderr) = (0.0f64, 0, 0.0f64, 0);
        for &n in &[1000.0, 1500.0, 2000.0] {
            for &d in &[50.0, 130.0, 210.0] {
                for (fe, fv) in [(0.2, 0.0), (-0.2, 0.0), (0.0, 0.12), (0.0, -0.12)] {
                    let faults = Faults {
                        egr_flow: fe,
                        egr_flow_time: 2.0,
                        vgt_flow: fv,
                        vgt_flow_time: 2.0,
                        ..Faults::default()
                    };
                    let cfg = RunConfig { drive: Drive::Constant(n, d), faults, ..RunConfig::thesis(20.0) };
                    if let Ok(tr) = run_cfg(&p, &cfg) {
                        let pp = settled_p2p(&tr, 12.0, |s: &Sample| s.u_egr);
                        p2pf = p2pf.max(pp);
                        np2pf += (pp > 3.0) as usize;
                        // Relative error of the faulty actuator's estimate over the last 4 s.
                        let (k, inj) = if fe != 0.0 { (0, fe) } else { (1, fv) };
                        let last: Vec<f64> = tr.iter().filter(|s| s.t >= 16.0).map(|s| s.delta[k]).collect();
                        let e = (last.iter().sum::<f64>() / last.len() as f64 - inj).abs() / inj.abs();
                        if alg.adaptive() {
                            derr = derr.max(e);
                            nderr += (e > 0.05) as usize;
                            if detail && e > 0.05 {
                                eprintln!(
                                    "  {} n={n:.0} d={d:.0} fault egr {fe:+} vgt {fv:+}: estimate error {:.0} %",
                                    alg.name(),
                                    100.0 * e
                                );
                            }
                        }
                        if detail && pp > 3.0 {
                            eprintln!("  {} n={n:.0} d={d:.0} fault egr {fe:+} vgt {fv:+}: p2p {pp:.2} %", alg.name());
                        }
                    }
                }
            }
        }
        // Fast cycle.
        let fast_run = |noise: Option<Noise>, smoke: bool| -> Option<Vec<Sample>> {
            let cfg =
                RunConfig { drive: Drive::Fast(fast.clone()), noise, smoke_limit: smoke, ..RunConfig::thesis(300.0) };
            run_cfg(&p, &cfg).ok()
        };
        let lmin = |tr: &Option<Vec<Sample>>| {
            tr.as_ref().map_or(f64::NAN, |tr| tr.iter().fold(f64::INFINITY, |a, s| a.min(s.lambda)))
        };
        let fa = |tr: &Option<Vec<Sample>>| tr.as_ref().map_or(f64::NAN, |tr| flagged_time(tr, ts).iter().sum::<f64>());
        let f_plain = fast_run(None, false);
        let f_noise = fast_run(Some(Noise::realistic(7)), true);
        let f_smoke = fast_run(None, true);
        println!(
            "| {} | {:.2} ({}) | {:.2} ({}) | {:.2} ({np2p}) | {:.2} ({np2pf}) | {} | {:.1} | {:.1} | {:.1} | {:.3} | {:.3} |",
            alg.name(),
            cb.max,
            cb.over,
            cd.max,
            cd.over,
            p2p,
            p2pf,
            if alg.adaptive() { format!("{:.1} ({nderr})", 100.0 * derr) } else { "–".into() },
            fa_grid,
            fa(&f_smoke),
            fa(&f_noise),
            lmin(&f_plain),
            lmin(&f_smoke),
        );
        eprintln!("  ({} in {:.1} s, {} grid cases × 2 starts)", alg.name(), t0.elapsed().as_secs_f64(), cases.len());
    }
}

/// The detrended RMS of a command over `[t_from, end]` (as [`settled_p2p`], RMS instead of
/// peak-to-peak) [%].
fn settled_rms(tr: &[Sample], t_from: f64, get: fn(&Sample) -> f64) -> f64 {
    let w: Vec<(f64, f64)> = tr.iter().filter(|s| s.t >= t_from - 1e-9).map(|s| (s.t, get(s))).collect();
    let n = w.len() as f64;
    let (mt, mu) = (w.iter().map(|p| p.0).sum::<f64>() / n, w.iter().map(|p| p.1).sum::<f64>() / n);
    let stt = w.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    let slope = w.iter().map(|p| (p.0 - mt) * (p.1 - mu)).sum::<f64>() / stt.max(1e-300);
    (w.iter().map(|&(t, u)| (u - mu - slope * (t - mt)).powi(2)).sum::<f64>() / n).sqrt()
}

/// `--noise-table`: the settled response to the sensor noise per algorithm over the
/// grid (see the module documentation).
fn noise_table(args: &[String], algs: &[Algorithm], ne: &[f64], ud: &[f64]) {
    let seeds: u64 = option(args, "--seeds").map_or(2, |s| s.parse().unwrap());
    // --sigma p_im,p_em,W_c: other noise levels (the by default).
    let sigma: [f64; 3] = option(args, "--sigma").map_or(Noise::realistic(0).sigma, |s| {
        let v: Vec<f64> = s.split(',').map(|x| x.parse().unwrap()).collect();
        [v[0], v[1], v[2]]
    });
    println!(
        "| alg | p2p u_egr max / mean % | RMS u_egr max / mean % | x_egr dev max (n>0.01) | λ_O dev max (n>0.05) | conv bumpless max s (n>3 s) | conv default max s (n>5 s) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for &alg in algs {
        let t0 = std::time::Instant::now();
        let p = params(args, alg);
        let (mut pp, mut rms, mut xd, mut ld) = (vec![], vec![], 0.0f64, 0.0f64);
        let (mut cb, mut cd) = (Worst::default(), Worst::default());
        let (mut nx, mut nl) = (0, 0);
        let mut k = 0u64;
        for &n in ne {
            for &d in ud {
                for st in [None, STARTS[0], STARTS[1], STARTS[2], STARTS[3]] {
                    for bumpless in [true, false] {
                        if st.is_none() && !bumpless {
                            continue;
                        }
                        for _ in 0..seeds {
                            k += 1;
                            let cfg = RunConfig {
                                drive: Drive::Constant(n, d),
                                plant_start: st,
                                bumpless,
                                noise: Some(Noise { seed: 1000 + k, sigma }),
                                ..RunConfig::thesis(20.0)
                            };
                            let Ok(tr) = run_cfg(&p, &cfg) else {
                                println!("| {} | FAILED at {n}/{d} {st:?} |", alg.name());
                                continue;
                            };
                            let c = convergence_time(&tr, 0.01, 0.05);
                            let late = tr.iter().filter(|s| s.t >= 12.0 - 1e-9);
                            let (x, l) = late.fold((0.0f64, 0.0f64), |(x, l), s| {
                                (x.max((s.x_egr - s.x_ref).abs()), l.max((s.lambda - s.lambda_ref).abs()))
                            });
                            let q = settled_p2p(&tr, 12.0, |s: &Sample| s.u_egr);
                            pp.push(q);
                            rms.push(settled_rms(&tr, 12.0, |s: &Sample| s.u_egr));
                            xd = xd.max(x);
                            ld = ld.max(l);
                            nx += (x > 0.01) as usize;
                            nl += (l > 0.05) as usize;
                            tally(c, bumpless, &mut cb, &mut cd);
                            if args.iter().any(|a| a == "--detail") && (x > 0.01 || l > 0.05 || c > 5.0) {
                                eprintln!(
                                    "  {} n={n:.0} d={d:.0} start={st:?} bumpless={bumpless}: conv {c:.2} s, p2p {q:.2} %, x dev {x:.4}, λ dev {l:.3}",
                                    alg.name()
                                );
                            }
                        }
                    }
                }
            }
        }
        let mx = |v: &[f64]| v.iter().fold(0.0f64, |a, &b| a.max(b));
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        println!(
            "| {} | {:.2} / {:.2} | {:.2} / {:.2} | {:.4} ({nx}) | {:.3} ({nl}) | {:.2} ({}) | {:.2} ({}) |",
            alg.name(),
            mx(&pp),
            mean(&pp),
            mx(&rms),
            mean(&rms),
            xd,
            ld,
            cb.max,
            cb.over,
            cd.max,
            cd.over
        );
        eprintln!("  ({} in {:.1} s, {} runs)", alg.name(), t0.elapsed().as_secs_f64(), pp.len());
    }
}

/// `k` seeded random cases: a point uniform in 1000–2000 rpm × 50–210 mg/cycle and a plant start
/// uniform in 0–80 % EGR × 20–100 % VGT.
fn random_cases(k: usize, seed: u64) -> Vec<Case> {
    let mut rng = ftc_design::sim::Rng::new(seed);
    (0..k)
        .map(|_| {
            let (n, d) = (rng.range(1000.0, 2000.0), rng.range(50.0, 210.0));
            (n, d, Some((rng.range(0.0, 80.0), rng.range(20.0, 100.0))))
        })
        .collect()
}

/// The worst convergence time of a set of runs and how many exceed the target.
#[derive(Default)]
struct Worst {
    max: f64,
    over: usize,
}

/// Counts a convergence time `c` against the targets of issue #9: ≤ 3 s with a bumpless start
/// (`b`), ≤ 5 s from the default start positions (`d`).
fn tally(c: f64, bumpless: bool, b: &mut Worst, d: &mut Worst) {
    let (w, target) = if bumpless { (b, 3.0) } else { (d, 5.0) };
    w.max = w.max.max(c);
    w.over += (c > target) as usize;
}
