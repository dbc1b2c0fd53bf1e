//! Diagnosis benchmark (issue 10 item 4, docs/diagnosis.md#benchmark): every fault class × two
//! magnitudes × two onsets × the 3×3 envelope grid (n_e 1000/1500/2000 rpm, u_δ 50/130/210 mg)
//! × the algorithms, with sensor noise, on the pure-Rust closed loop; plus fault-free runs on
//! the thesis profile and the fast cycle with and without noise; plus a seeded random slice
//! (random points, onsets, magnitudes and algorithms, `diag_bench::random_cases`). Prints, for
//! the grid and the slice, the confusion matrix (injected → diagnosed at the end of the run),
//! detection and isolation times, wrong-class and false-alarm rates, the estimates (worst cases
//! where the actuator is not saturated) and the tracking of the true λ_O and x_egr under an
//! isolated sensor bias against the targets.
//!
//! Every run holds its grid point until 1 s after the onset and then steps u_δ by 30 mg
//! towards the middle of the range: the stuck faults are not detectable before a command
//! moves, and the flow-gain/leak/stuck hypotheses of a path are told apart only by a change of
//! the valve flow (docs/diagnosis.md#isolability).
//!
//! `cargo run --release -p ftc-design --example diagnosis [-- --algs CESTA_L2,STA] [--quick] [--slow] [--set key=json_value]`
//! (`--slow`: also list the runs detected later than 2 s or isolated later than 3 s after the
//! onset, the targets, with their fault/threshold ratio; `--set`: the parameter overrides
//! of `ftc_design::cli::with_overrides`, e.g. `--set 'obs_sigma=[500,1000,0.002]'`).

use ftc::diagnosis::Class;
use ftc::{Algorithm, Params};
use ftc_design::cli::with_overrides;
use ftc_design::diag_bench::{CASES, Res, first_alarm, quantile as pct, random_cases, run_case_with};
use ftc_design::sim::{Drive, FastCycle, Noise, RunConfig, run_cfg};

/// Seed of the random slice.
const RANDOM_SEED: u64 = 2026;

/// Issue 10 targets: steady |x_egr − x^d| and |λ_O − λ^d| under an isolated sensor bias.
const TRACK_TARGET: (f64, f64) = (0.015, 0.08);

/// Prints a `miss` line for a run not diagnosed right (or with a wrong-class flag or an early
/// alarm) and, with `--slow`, a `slow` line for a detection over 2 s or an isolation over 3 s.
fn print_case(tag: &str, r: &Res, slow: bool) {
    let case = format!("{} {:?} {} {:.4} t0 {}", r.alg.name(), r.point, r.injected.name(), r.mag, r.t0);
    if r.diagnosed != r.injected || r.wrong || r.early {
        println!(
            "miss{tag}: {case}: diagnosed {} (det {:.2} s, iso {:.2} s, wrong {}, early {}, fault/threshold {:.1}, 1.5 ν at {:.2} s)",
            r.diagnosed.name(),
            r.t_det,
            r.t_iso,
            r.wrong,
            r.early,
            r.ratio,
            r.t_big
        );
    }
    if slow && (r.t_det > 2.0 || r.t_iso > 3.0) {
        println!(
            "slow{tag}: {case}: det {:.2} s, iso {:.2} s, diagnosed {}, fault/threshold {:.1}",
            r.t_det,
            r.t_iso,
            r.diagnosed.name(),
            r.ratio
        );
    }
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let slow = args.iter().any(|a| a == "--slow");
    // --set key=json_value (repeatable) overrides any parameter of every run.
    let base_p = with_overrides(Params::default(), &args)?;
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
        for &n in grid_n {
            for &d in grid_d {
                for (class, mags) in CASES {
                    for mag in mags {
                        for t0 in onsets {
                            seed += 1;
                            let r = run_case_with(&base_p, *alg, n, d, class, mag, t0, seed)?;
                            print_case("", &r, slow);
                            res.push(r);
                        }
                    }
                }
            }
        }
    }

    // Tracking baseline: the same drive without fault.
    let mut base: Vec<Res> = vec![];
    for alg in &algs {
        for &n in grid_n {
            for &d in grid_d {
                for t0 in onsets {
                    seed += 1;
                    base.push(run_case_with(&base_p, *alg, n, d, Class::NONE, 0.0, t0, seed)?);
                }
            }
        }
    }
    if let Some(r) = base.iter().find(|r| r.diagnosed != Class::NONE || r.early || r.wrong) {
        println!("false alarm in a baseline run: {r:?}");
    }
    // Fault-free runs: thesis profile and fast cycle, with and without noise.
    let mut nf_runs = 0;
    let mut nf_alarms = 0;
    let mut nf_time = 0.0;
    for alg in &algs {
        let p = Params { algorithm: *alg, ..base_p.clone() };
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
                if let Some(s) = first_alarm(&tr) {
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

    // Seeded random slice: points, onsets and magnitudes off the grid.
    let per_class = if quick { 4 } else { 28 };
    let mut rres: Vec<Res> = vec![];
    for c in random_cases(RANDOM_SEED, per_class, &algs) {
        let r = run_case_with(&base_p, c.alg, c.point.0, c.point.1, c.class, c.mag, c.t0, c.seed)?;
        print_case(" (random)", &r, slow);
        rres.push(r);
    }

    println!("\n## Diagnosis benchmark\n");
    println!(
        "### Grid\n\nalgorithms {:?}; grid n_e {grid_n:?} × u_δ {grid_d:?}; onsets {onsets:?}; noise σ = (500 Pa, 1000 Pa, 0.002 kg/s); {} faulty runs\n",
        algs.iter().map(|a| a.name()).collect::<Vec<_>>(),
        res.len()
    );
    report(&res, &base);
    println!(
        "\n### Seeded random slice\n\n{} runs (seed {RANDOM_SEED}): {per_class} per class, each at a random point n_e ∈ [1000, 2000] rpm × u_δ ∈ [50, 210] mg, a random onset in [8, 15] s, a random magnitude (ranges `diag_bench::RANDOM_RANGES`) and a random algorithm\n",
        rres.len()
    );
    report(&rres, &[]);
    let all: Vec<Res> = res.iter().chain(&rres).cloned().collect();
    let n = all.len() as f64;
    println!(
        "\ngrid + random slice: {} faulty runs, correct {:.1} %, wrong-class {:.1} %",
        all.len(),
        100.0 * all.iter().filter(|r| r.diagnosed == r.injected).count() as f64 / n,
        100.0 * all.iter().filter(|r| r.wrong).count() as f64 / n
    );
    println!(
        "fault-free runs (thesis profile, fast cycle; with and without noise): {nf_alarms} of {nf_runs} with an alarm, {nf_time:.0} s"
    );
    Ok(())
}

/// Prints the confusion matrix, the per-class table, the estimate worst cases and the
/// sensor-bias tracking of `res`; `base` (fault-free runs of the same drives, may be empty) is
/// the tracking reference.
fn report(res: &[Res], base: &[Res]) {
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
        "\n| class | runs | correct % | wrong-class % | false alarm before onset % | detection p50/p95/max s | isolation p50/p95/max s | estimate error, isolated and actuator unsaturated: p50/max % (runs) | fault/threshold min | after isolation + 3 s: max abs(x_egr − x^d) p95/max | max abs(λ_O − λ^d) p95/max | steady (last 3 s mean) abs(x_egr − x^d) p95/max | steady abs(λ_O − λ^d) p95/max |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (class, _) in CASES {
        let rs: Vec<&Res> = res.iter().filter(|r| r.injected == class).collect();
        if rs.is_empty() {
            continue;
        }
        let n = rs.len() as f64;
        let det: Vec<f64> = rs.iter().map(|r| r.t_det).collect();
        let iso: Vec<f64> = rs.iter().map(|r| r.t_iso).collect();
        let est: Vec<f64> =
            rs.iter().filter(|r| r.diagnosed == class && !r.saturated).map(|r| 100.0 * r.est_err).collect();
        let n_est = est.iter().filter(|v| !v.is_nan()).count();
        let tr: Vec<Vec<f64>> = (0..4).map(|k| rs.iter().map(|r| r.track[k]).collect()).collect();
        println!(
            "| {} | {} | {:.1} | {:.1} | {:.1} | {:.2}/{:.2}/{:.2} | {:.2}/{:.2}/{:.2} | {:.1}/{:.1} ({n_est}) | {:.1} | {:.4}/{:.4} | {:.3}/{:.3} | {:.4}/{:.4} | {:.3}/{:.3} |",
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
            rs.iter().map(|r| r.ratio).fold(f64::INFINITY, f64::min),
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
    if !base.is_empty() {
        let tb: Vec<Vec<f64>> = (0..4).map(|k| base.iter().map(|r| r.track[k]).collect()).collect();
        println!(
            "| fault-free baseline (same drive, from 3 s after the onset time) | {} | | | | | | | | {:.4}/{:.4} | {:.3}/{:.3} | {:.4}/{:.4} | {:.3}/{:.3} |",
            base.len(),
            pct(&tb[0], 0.95),
            pct(&tb[0], 1.0),
            pct(&tb[1], 0.95),
            pct(&tb[1], 1.0),
            pct(&tb[2], 0.95),
            pct(&tb[2], 1.0),
            pct(&tb[3], 0.95),
            pct(&tb[3], 1.0)
        );
    }
    // Times counted from when the fault reached 1.5 ν (docs/diagnosis.md#benchmark): for the
    // stuck classes the onset is not a meaningful reference (a valve stuck where its command sits
    // is undetectable until the command moves away).
    println!(
        "\n| class | runs reaching 1.5 ν | reached after onset p50/p95 s | detection after reaching 1.5 ν p50/p95/max s | isolation after reaching 1.5 ν p50/p95/max s | correct among them % |"
    );
    println!("|---|---|---|---|---|---|");
    for (class, _) in CASES {
        let rs: Vec<&Res> = res.iter().filter(|r| r.injected == class && !r.t_big.is_nan()).collect();
        if rs.is_empty() {
            continue;
        }
        let big: Vec<f64> = rs.iter().map(|r| r.t_big).collect();
        let det: Vec<f64> = rs.iter().map(|r| r.from_big().0).collect();
        let iso: Vec<f64> = rs.iter().map(|r| r.from_big().1).collect();
        println!(
            "| {} | {} of {} | {:.2}/{:.2} | {:.2}/{:.2}/{:.2} | {:.2}/{:.2}/{:.2} | {:.1} |",
            class.name(),
            rs.len(),
            res.iter().filter(|r| r.injected == class).count(),
            pct(&big, 0.5),
            pct(&big, 0.95),
            pct(&det, 0.5),
            pct(&det, 0.95),
            pct(&det, 1.0),
            pct(&iso, 0.5),
            pct(&iso, 0.95),
            pct(&iso, 1.0),
            100.0 * rs.iter().filter(|r| r.diagnosed == class).count() as f64 / rs.len() as f64
        );
    }
    let total = res.len() as f64;
    let correct = res.iter().filter(|r| r.diagnosed == r.injected).count() as f64;
    let wrong = res.iter().filter(|r| r.wrong).count() as f64;
    println!(
        "\nall faulty runs: correct {:.1} %, wrong-class {:.1} %, false alarm before onset {:.1} %",
        100.0 * correct / total,
        100.0 * wrong / total,
        100.0 * res.iter().filter(|r| r.early).count() as f64 / total
    );
    // The issue counts faults of at least 1.5 times their detection threshold; a stuck fault's
    // size is set by how far the command moves (its main residual over the drift ν).
    let big: Vec<&Res> = res.iter().filter(|r| r.ratio >= 1.5).collect();
    println!(
        "runs whose main residual reaches 1.5 ν ({} of {}): correct {:.1} %",
        big.len(),
        res.len(),
        100.0 * big.iter().filter(|r| r.diagnosed == r.injected).count() as f64 / big.len().max(1) as f64
    );
    let mut by_alg: Vec<(ftc::Algorithm, usize, usize)> = vec![];
    for r in res {
        match by_alg.iter_mut().find(|a| a.0 == r.alg) {
            Some(a) => {
                a.1 += 1;
                a.2 += usize::from(r.diagnosed == r.injected);
            }
            None => by_alg.push((r.alg, 1, usize::from(r.diagnosed == r.injected))),
        }
    }
    println!(
        "by algorithm (correct %): {}",
        by_alg
            .iter()
            .map(|a| format!("{} {:.1}", a.0.name(), 100.0 * a.2 as f64 / a.1 as f64))
            .collect::<Vec<_>>()
            .join(", ")
    );
    // Worst estimates (isolated, actuator unsaturated).
    println!("\nworst estimate per class (isolated, actuator unsaturated; targets: flow 5 %, leak 10 %):");
    for (class, _) in CASES {
        let worst = res
            .iter()
            .filter(|r| r.injected == class && r.diagnosed == class && !r.saturated && !r.est_err.is_nan())
            .max_by(|a, b| a.est_err.total_cmp(&b.est_err));
        if let Some(r) = worst {
            println!(
                "  {}: {:.1} % ({} {:?} magnitude {:.4} onset {} s); over target: {} runs",
                class.name(),
                100.0 * r.est_err,
                r.alg.name(),
                r.point,
                r.mag,
                r.t0,
                res.iter()
                    .filter(|q| q.injected == class && q.diagnosed == class && !q.saturated)
                    .filter(|q| q.est_err > if class == Class::EGR_LEAK { 0.10 } else { 0.05 })
                    .count()
            );
        }
    }
    // Sensor-bias tracking after isolation.
    println!(
        "\nsensor-bias tracking (steady, last 3 s mean; targets abs(x_egr − x^d) ≤ {}, abs(λ_O − λ^d) ≤ {}):",
        TRACK_TARGET.0, TRACK_TARGET.1
    );
    for class in [Class::SENSOR_P_IM, Class::SENSOR_P_EM, Class::SENSOR_W_C] {
        let rs: Vec<&Res> = res.iter().filter(|r| r.injected == class && r.diagnosed == class).collect();
        let miss: Vec<&&Res> =
            rs.iter().filter(|r| !(r.track[2] <= TRACK_TARGET.0 && r.track[3] <= TRACK_TARGET.1)).collect();
        let also_base = miss
            .iter()
            .filter(|r| {
                base.iter().any(|b| {
                    b.alg == r.alg
                        && b.point == r.point
                        && b.t0 == r.t0
                        && !(b.track[2] <= TRACK_TARGET.0 && b.track[3] <= TRACK_TARGET.1)
                })
            })
            .count();
        let points: std::collections::BTreeSet<String> =
            rs.iter().map(|r| format!("{:.0}/{:.0}", r.point.0, r.point.1)).collect();
        let reference = if base.is_empty() {
            "no fault-free reference runs".to_string()
        } else {
            format!("of these, the fault-free run of the same drive is outside too: {also_base}")
        };
        println!(
            "  {}: {} isolated runs at {} points, within both targets {}; outside: {} ({reference})",
            class.name(),
            rs.len(),
            points.len(),
            rs.len() - miss.len(),
            miss.len()
        );
        for r in miss {
            println!(
                "    {} {:?} bias {} onset {}: steady x error {:.4}, λ error {:.3}",
                r.alg.name(),
                r.point,
                r.mag,
                r.t0,
                r.track[2],
                r.track[3]
            );
        }
    }
}
