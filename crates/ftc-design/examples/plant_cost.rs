//! Cost of the plant's `do_step(10 ms)` on the inputs a real closed loop feeds it: the commands
//! of `AirPathFTC` (default algorithm) on the seeded fast transient cycle (steps and ramps of n_e
//! and u_δ over 1000–2000 rpm and 50–210 mg/cycle) with the realistic sensor noise and the smoke
//! limit, recorded once (RK4 plant) and then replayed open loop into plants with `solver` = RK4
//! (h_max = 1 ms) and ADAPTIVE (rel_tol 1e-6), interleaved A/B/A/B so that machine load hits
//! both alike; each step is timed as a master runs it: set the inputs, step, read the outputs.
//! Prints, per solver, min and median µs per step, RHS evaluations per doStep,
//! and × real time; and the largest relative difference of W_c, p_im, p_em between the two
//! replays and against RK4 at h_max = 0.1 ms (accuracy, not speed).
//!
//! `cargo run --release -p ftc-design --example plant_cost [-- seconds reps]`; with the environment
//! variable `PLANT_COST_ONLY=RK4` (or `ADAPTIVE`) only that solver's replays run, e.g. to count
//! instructions per step independently of the machine's load:
//! `PLANT_COST_ONLY=ADAPTIVE valgrind --tool=callgrind --toggle-collect='*replay*'
//! target/release/examples/plant_cost 20 1` (Ir / 2000 steps).

use std::time::Instant;

use airpath::solver::SolverKind;
use airpath::{Inputs, Plant};
use ftc_design::sim::{Drive, FastCycle, Noise, RunConfig, run_cfg};

/// A plant initialized at the steady state of the first inputs of `trace`.
fn initialized(solver: SolverKind, h_max: f64, trace: &[Inputs]) -> Plant {
    let mut pl = Plant::new();
    pl.solver = solver;
    pl.h_max = h_max;
    pl.inputs = trace[0];
    pl.initialize(0.0).expect("initialize");
    pl
}

/// Replays `trace` (inputs before each 10 ms step) into a copy of `start`; returns the wall
/// time of the stepping, the RHS evaluations and the (W_c, p_im, p_em) after every step.
fn replay(start: &Plant, trace: &[Inputs]) -> (f64, u64, Vec<[f64; 3]>) {
    let mut pl = start.clone();
    let mut out = Vec::with_capacity(trace.len());
    let e0 = pl.rhs_evaluations();
    let mut wall = 0.0;
    for u in trace {
        let t0 = Instant::now();
        pl.set_inputs(*u);
        pl.do_step(0.01).expect("do_step");
        let s = pl.outputs();
        wall += t0.elapsed().as_secs_f64();
        out.push([s.W_c, s.p_im, s.p_em]);
    }
    (wall, pl.rhs_evaluations() - e0, out)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn worst_rel(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| ((x - y) / y).abs()).fold(0.0, f64::max)
}

fn main() {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let duration = args.first().copied().unwrap_or(60.0);
    let reps = args.get(1).copied().unwrap_or(7.0) as usize;
    let cfg = RunConfig {
        drive: Drive::Fast(FastCycle::new(7, duration, (1500.0, 110.0))),
        duration,
        noise: Some(Noise::realistic(3)),
        smoke_limit: true,
        ..RunConfig::thesis(duration)
    };
    let samples = run_cfg(&ftc::Params::default(), &cfg).expect("closed loop");
    let trace: Vec<Inputs> =
        samples.iter().map(|s| Inputs { n_e: s.n_e, u_delta: s.fuel[1], u_egr: s.u_egr, u_vgt: s.u_vgt }).collect();
    let n = trace.len() as f64;
    let changed = |f: fn(&Inputs) -> f64| trace.windows(2).filter(|w| f(&w[0]) != f(&w[1])).count() as f64 / n;
    println!(
        "closed-loop trace: {n} steps of 10 ms; share of steps whose input changed: n_e {:.2}, u_delta {:.2}, u_egr {:.2}, u_vgt {:.2}",
        changed(|u| u.n_e),
        changed(|u| u.u_delta),
        changed(|u| u.u_egr),
        changed(|u| u.u_vgt)
    );
    if let Ok(only) = std::env::var("PLANT_COST_ONLY") {
        // One solver's replays only (for a profiler or an instruction counter).
        let s = if only == "RK4" { SolverKind::Rk4 } else { SolverKind::Adaptive };
        let start = initialized(s, 1e-3, &trace);
        for _ in 0..reps {
            let (w, e, _) = replay(&start, &trace);
            println!("{only}: {:.2} us/step, {:.2} RHS/step", w / n * 1e6, e as f64 / n);
        }
        return;
    }
    let mut times = [Vec::new(), Vec::new()];
    let mut evals = [0u64; 2];
    let mut outs: [Vec<[f64; 3]>; 2] = [Vec::new(), Vec::new()];
    let starts = [SolverKind::Rk4, SolverKind::Adaptive].map(|s| initialized(s, 1e-3, &trace));
    for _ in 0..reps {
        for (i, start) in starts.iter().enumerate() {
            let (w, e, o) = replay(start, &trace);
            times[i].push(w / n);
            evals[i] = e;
            outs[i] = o;
        }
    }
    let (_, _, fine) = replay(&initialized(SolverKind::Rk4, 1e-4, &trace), &trace);
    println!("(absolute times are inflated when other processes load the machine; the ratio is measured side by side)");
    println!("{:<10} {:>12} {:>12} {:>11} {:>12}", "solver", "min us/step", "median", "RHS/step", "x real time");
    let mut mins = [0.0; 2];
    for (i, name) in ["RK4", "ADAPTIVE"].iter().enumerate() {
        let min = times[i].iter().copied().fold(f64::INFINITY, f64::min);
        mins[i] = min;
        let med = median(&mut times[i]);
        println!(
            "{name:<10} {:>12.2} {:>12.2} {:>11.1} {:>12.0}",
            min * 1e6,
            med * 1e6,
            evals[i] as f64 / n,
            0.01 / min
        );
    }
    println!("ADAPTIVE / RK4 time (min): {:.3}", mins[1] / mins[0]);
    println!(
        "largest relative difference of W_c, p_im, p_em: ADAPTIVE vs RK4 0.1 ms {:.2e}; RK4 1 ms vs RK4 0.1 ms {:.2e}",
        worst_rel(&outs[1], &fine),
        worst_rel(&outs[0], &fine)
    );
}
