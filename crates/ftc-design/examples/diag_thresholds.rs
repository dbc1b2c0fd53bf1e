//! Measures the fault-free statistics of the diagnosis residuals (docs/diagnosis.md#thresholds)
//! under the sensor noise (σ 500 Pa p_im, 1000 Pa p_em, 0.002 kg/s W_c) on the envelope
//! grid (with operating-point steps), the fast cycle and the thesis profile, for every
//! algorithm, and prints the false alarms the current defaults give.
//!
//! With `--sweep` it also prints, per residual, the largest fault-free CUSUM statistic for drifts
//! ν below the default (the scales of `SCALES`), for choosing ν and H by the rule of the docs.
//!
//! `cargo run --release -p ftc-design --example diag_thresholds [-- --quick] [--sweep] [--set key=json]`
//! (`--set`: the parameter overrides of `ftc_design::cli::with_overrides`).

use ftc::diagnosis::Class;
use ftc::diagnosis::cusum::Cusum;
use ftc::diagnosis::residuals::{N_RES, NAMES};
use ftc::{Algorithm, Params};
use ftc_design::sim::{Drive, FastCycle, Noise, RunConfig, Segment, run_cfg};

/// Multiples of the default drift ν evaluated by `--sweep`.
const SCALES: [f64; 6] = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

fn main() -> Result<(), String> {
    let sweep = std::env::args().any(|a| a == "--sweep");
    let quick = std::env::args().any(|a| a == "--quick");
    let algs: Vec<Algorithm> = if quick { vec![Algorithm::CESTA_L2] } else { Algorithm::ALL.to_vec() };
    let mut cases: Vec<(String, RunConfig)> = vec![];
    for n in [1000.0, 1500.0, 2000.0] {
        for d in [50.0, 130.0, 210.0] {
            let d2 = if d > 130.0 { d - 40.0 } else { d + 40.0 };
            let segs = vec![
                Segment { t0: 0.0, from: (n, d), to: (n, d), ramp: 0.0 },
                Segment { t0: 12.0, from: (n, d), to: (n, d2), ramp: 0.0 },
                Segment { t0: 18.0, from: (n, d2), to: (n, d), ramp: 3.0 },
            ];
            let drive = Drive::Fast(FastCycle { segments: segs });
            cases.push((format!("grid {n}/{d}"), RunConfig { drive, ..RunConfig::thesis(25.0) }));
        }
    }
    let seeds: &[u64] = if quick { &[1] } else { &[1, 2, 3] };
    for &seed in seeds {
        let drive = Drive::Fast(FastCycle::new(seed, 60.0, (1500.0, 120.0)));
        cases.push((format!("fast {seed}"), RunConfig { drive, ..RunConfig::thesis(60.0) }));
    }
    cases.push(("thesis".to_string(), RunConfig::thesis(180.0)));
    let args: Vec<String> = std::env::args().collect();
    let p0 = ftc_design::cli::with_overrides(Params::default(), &args)?;
    let tune = p0.diag_tuning();
    let mut max_r = [0.0f64; N_RES];
    let mut max_g = [0.0f64; N_RES];
    let mut max_g_sweep = [[0.0f64; SCALES.len()]; N_RES];
    let (mut runs, mut alarmed, mut time) = (0usize, 0usize, 0.0);
    for alg in &algs {
        for (i, (name, cfg)) in cases.iter().enumerate() {
            let p = Params { algorithm: *alg, ..p0.clone() };
            let cfg = RunConfig { noise: Some(Noise::realistic(100 + i as u64)), ..cfg.clone() };
            let tr = run_cfg(&p, &cfg)?;
            runs += 1;
            time += cfg.duration;
            let mut cs = [Cusum::default(); N_RES];
            let mut g_run = [0.0f64; N_RES];
            let mut cs_sweep = [[Cusum::default(); SCALES.len()]; N_RES];
            for s in tr.iter().filter(|s| s.t >= 1.0) {
                for k in 0..N_RES {
                    max_r[k] = max_r[k].max(s.diag_r[k].abs());
                    cs[k].update(s.diag_r[k], tune.drift[k], 1e9, p.sample_period);
                    g_run[k] = g_run[k].max(cs[k].up.max(cs[k].down));
                    for (j, c) in cs_sweep[k].iter_mut().enumerate() {
                        c.update(s.diag_r[k], SCALES[j] * tune.drift[k], 1e9, p.sample_period);
                        max_g_sweep[k][j] = max_g_sweep[k][j].max(c.up.max(c.down));
                    }
                }
            }
            for k in 0..N_RES {
                max_g[k] = max_g[k].max(g_run[k]);
            }
            let bad: Vec<&ftc_design::sim::Sample> = tr.iter().filter(|s| s.diagnosis != Class::NONE).collect();
            if !bad.is_empty() {
                alarmed += 1;
                println!(
                    "false alarm: {} {name}: {} from t = {:.2} s ({:.2} s in total); max CUSUM {:?}",
                    alg.name(),
                    bad[0].diagnosis.name(),
                    bad[0].t,
                    bad.len() as f64 * p.sample_period,
                    g_run
                );
            }
        }
    }
    println!(
        "\n{runs} fault-free runs with noise, {time:.0} s in total, algorithms {:?}",
        algs.iter().map(|a| a.name()).collect::<Vec<_>>()
    );
    println!("| residual | max |r| [kg/s] | drift ν | max CUSUM g with ν [kg/s·s] | threshold H |");
    println!("|---|---|---|---|---|");
    for k in 0..N_RES {
        println!("| {} | {:.5} | {:.5} | {:.6} | {:.6} |", NAMES[k], max_r[k], tune.drift[k], max_g[k], tune.alarm[k]);
    }
    if sweep {
        println!("\nlargest fault-free CUSUM g [kg/s·s] for ν = scale × default ν:");
        println!("| residual | {} |", SCALES.map(|x| format!("{x}")).join(" | "));
        println!("|---|{}", "---|".repeat(SCALES.len()));
        for k in 0..N_RES {
            let row: Vec<String> = (0..SCALES.len())
                .map(|j| format!("ν {:.4}: {:.6}", SCALES[j] * tune.drift[k], max_g_sweep[k][j]))
                .collect();
            println!("| {} | {} |", NAMES[k], row.join(" | "));
        }
    }
    println!(
        "\nruns with a false alarm (diagnosis != NONE) at the defaults: {alarmed} of {runs} ({:.1} %), {:.3} per hour",
        100.0 * alarmed as f64 / runs as f64,
        alarmed as f64 / (time / 3600.0)
    );
    Ok(())
}
