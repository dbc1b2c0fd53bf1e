//! `fault_egr` under true EGR flow faults (docs/diagnosis.md#outputs-and-flags): for five
//! algorithms, the 3×3 envelope grid × EGR flow +15 %, +20 %, −20 % (onset 10 s, the issue's
//! sensor noise, 10 s after the onset), how many runs raise `fault_egr`, how many end with it
//! raised and with EGR_FLOW isolated, and the flag delay (p50/p95/max over the flagged runs).
//! Without a set-point step (default) or with the benchmark's u_δ step 1 s after the onset
//! (`-- step`).
//!
//! `cargo run --release -p ftc-design --example flag_delays [-- step] [--set name=value]`
use ftc::diagnosis::Class;
use ftc::{Algorithm, Params};
use ftc_design::cli::with_overrides;
use ftc_design::diag_bench::faults;
use ftc_design::sim::{Drive, FastCycle, Noise, RunConfig, Segment, run_cfg};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let step = args.iter().any(|a| a == "step");
    let base = with_overrides(Params::default(), &args).unwrap_or_else(|e| panic!("{e}"));
    let mut seed = 9000u64;
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE, Algorithm::CESTA, Algorithm::VGSTA, Algorithm::STA] {
        let (mut n_any, mut n_end, mut n_runs, mut delays, mut iso) = (0, 0, 0, vec![], 0);
        for n in [1000.0, 1500.0, 2000.0] {
            for d in [50.0, 130.0, 210.0] {
                for mag in [0.15, 0.20, -0.20] {
                    seed += 1;
                    let t0 = 10.0;
                    let mut segs = vec![Segment { t0: 0.0, from: (n, d), to: (n, d), ramp: 0.0 }];
                    if step {
                        segs.push(Segment {
                            t0: t0 + 1.0,
                            from: (n, d),
                            to: (n, if d < 130.0 { d + 30.0 } else { d - 30.0 }),
                            ramp: 0.0,
                        });
                    }
                    let cfg = RunConfig {
                        drive: Drive::Fast(FastCycle { segments: segs }),
                        noise: Some(Noise::realistic(seed)),
                        faults: faults(Class::EGR_FLOW, mag, t0),
                        ..RunConfig::thesis(t0 + 10.0)
                    };
                    let tr = run_cfg(&Params { algorithm: alg, ..base.clone() }, &cfg).unwrap();
                    n_runs += 1;
                    if let Some(s) = tr.iter().find(|s| s.t >= t0 && s.flags[0]) {
                        n_any += 1;
                        delays.push(s.t - t0);
                    }
                    if tr.last().unwrap().flags[0] {
                        n_end += 1;
                    }
                    if tr.last().unwrap().diagnosis == Class::EGR_FLOW {
                        iso += 1;
                    }
                }
            }
        }
        delays.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let p = |q: f64| {
            if delays.is_empty() { f64::NAN } else { delays[((delays.len() - 1) as f64 * q).round() as usize] }
        };
        println!(
            "{:13} runs {n_runs} flagged {n_any} at end {n_end} isolated {iso} delay p50 {:.2} p95 {:.2} max {:.2}",
            alg.name(),
            p(0.5),
            p(0.95),
            p(1.0)
        );
    }
}
