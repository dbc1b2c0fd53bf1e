//! How fast can any controller converge from a far plant start? (issue 9, docs/controller.md#convergence-bound)
//!
//! For a start (n_e, u_δ, plant steady at (u_egr0, u_vgt0)) this searches open-loop command
//! sequences on the full plant (its actuator lags and dead times included), slew-limited as the
//! controller's defaults limit them (200 %/s EGR, 100 %/s VGT):
//! * two phases: (e1, v1) for [0, τ1), then the set-point map's positions, with (e1, v1) on the
//!   grid EGR 0…100 %, VGT 20…100 % (step 10 %) and τ1 = 0.1…4 s (step 0.1 s);
//! * three phases: (e1, v1) on the edges of that grid until τ1 (step 0.2 s), (e2, v2) from every
//!   fifth grid point for 0.3 or 0.8 s, then the set-point positions.
//!
//! It prints the earliest time from which x_egr stays within 0.01 and λ_O within 0.05 of the
//! set-point map (the envelope benchmark's convergence criterion) over a 12 s run. The best time
//! found is an upper bound on the true minimum time over all commands (a faster sequence may lie
//! outside the searched class), and no closed loop beats that minimum: a value above 3 s is
//! evidence, not proof, that the target cannot be met from that start.
//!
//! Then a local search (compass search on the full plant) refines the best grid sequences, as
//! they are, with every phase split in two and with a landing phase appended, then once more from
//! the best with its phases split again: continuous
//! positions and switching times on the 10 ms sample grid (see `refine`).
//!
//! `cargo run --release -p ftc-design --example min_time [-- --case 1000,90,0,100]
//! [--seed "0,30,1.9;0,20,2.7"] [--budget 3000] [--trace]` (`--seed` refines that sequence
//! instead of searching the grids; `--trace` prints the refined sequence's response).

use airpath::{Inputs, Plant};
use ftc::setpoint::map_lookup;
use ftc_design::cli::option;

const TS: f64 = 0.01;
const DUR: f64 = 12.0;

/// Convergence time of one open-loop command sequence `cmd(t)` from `plant` (initialized), and
/// a tie-breaker for the local search: the time-weighted excess Σ t·max(0, e(t) − 1)·Ts of the
/// error e = max(|Δx_egr|/0.01, |Δλ_O|/0.05) over the tolerances. Infinite once the time
/// exceeds `best` (a bad sample after it).
fn run_scored(plant: &Plant, n: f64, d: f64, cmd: &dyn Fn(f64) -> (f64, f64), best: f64) -> (f64, f64) {
    let sp = map_lookup(n, d);
    let mut p = plant.clone();
    let (mut e, mut v) = (p.inputs.u_egr, p.inputs.u_vgt);
    let steps = (DUR / TS).round() as usize;
    let mut last_bad = 0.0;
    let mut excess = 0.0;
    for k in 0..steps {
        let t = k as f64 * TS;
        let s = p.outputs();
        let err = ((s.x_egr - sp.x_egr).abs() / 0.01).max((s.lambda_O - sp.lambda_O).abs() / 0.05);
        if err > 1.0 {
            last_bad = t + TS;
            excess += t * (err - 1.0) * TS;
        }
        // Once past the best time found so far with the set-point positions applied, a bad
        // sample cannot improve on it.
        if last_bad > best {
            return (f64::INFINITY, f64::INFINITY);
        }
        let (ce, cv) = cmd(t);
        e += (ce - e).clamp(-200.0 * TS, 200.0 * TS);
        v += (cv - v).clamp(-100.0 * TS, 100.0 * TS);
        p.set_inputs(Inputs { n_e: n, u_delta: d, u_egr: e, u_vgt: v });
        if p.do_step(TS).is_err() {
            return (f64::INFINITY, f64::INFINITY);
        }
    }
    (last_bad, excess)
}

/// The convergence time alone (see [`run_scored`]).
fn run(plant: &Plant, n: f64, d: f64, cmd: &dyn Fn(f64) -> (f64, f64), best: f64) -> f64 {
    run_scored(plant, n, d, cmd, best).0
}

/// A command sequence: phases (EGR %, VGT %, end time s) in order, then the set-point positions.
type Seq = Vec<[f64; 3]>;

/// The command of `seq` at `t`, the set-point positions `fin` after its last phase.
fn command(seq: &[[f64; 3]], fin: (f64, f64), t: f64) -> (f64, f64) {
    seq.iter().find(|ph| t < ph[2]).map_or(fin, |ph| (ph[0], ph[1]))
}

/// Local refinement of `seq` by a compass (coordinate pattern) search over every phase's
/// positions (continuous within the actuator ranges) and end times (on the 10 ms sample grid,
/// kept in order): a move is kept if it lowers the convergence time, or keeps it and lowers the
/// tie-breaker of [`run_scored`]; the steps halve when no move helps, from 5 % and 0.1 s down
/// to 0.625 % and 0.01 s, within `budget` runs. Returns the time, the tie-breaker, the
/// sequence and the number of runs.
fn refine(plant: &Plant, n: f64, d: f64, mut seq: Seq, budget: usize) -> (f64, f64, Seq, usize) {
    let sp = map_lookup(n, d);
    let fin = (sp.u_egr, sp.u_vgt);
    let mut best = run_scored(plant, n, d, &|t| command(&seq, fin, t), f64::INFINITY);
    let (mut hp, mut ht) = (5.0, 0.1);
    let mut evals = 0;
    while evals < budget && (hp >= 0.6 || ht >= 0.01) {
        let mut improved = false;
        for i in 0..seq.len() {
            for j in 0..3 {
                for sign in [1.0, -1.0] {
                    let mut c = seq.clone();
                    if j == 2 {
                        let lo = if i == 0 { TS } else { c[i - 1][2] + TS };
                        let hi = if i + 1 == c.len() { DUR - 1.0 } else { c[i + 1][2] - TS };
                        c[i][2] = ((c[i][2] + sign * ht) / TS).round() * TS;
                        if c[i][2] < lo - 1e-9 || c[i][2] > hi + 1e-9 || c[i][2] == seq[i][2] {
                            continue;
                        }
                    } else {
                        let (lo, hi) = if j == 0 { (0.0, 100.0) } else { (20.0, 100.0) };
                        c[i][j] = (c[i][j] + sign * hp).clamp(lo, hi);
                        if c[i][j] == seq[i][j] {
                            continue;
                        }
                    }
                    evals += 1;
                    let r = run_scored(plant, n, d, &|t| command(&c, fin, t), best.0);
                    if r.0 < best.0 || (r.0 == best.0 && r.1 < best.1) {
                        best = r;
                        seq = c;
                        improved = true;
                    }
                }
            }
        }
        if !improved {
            hp /= 2.0;
            ht = if ht > 0.015 { ht / 2.0 } else { 0.0 };
        }
    }
    (best.0, best.1, seq, evals)
}

/// `seq` with every phase split into two halves of its duration (more degrees of freedom for
/// [`refine`]).
fn split(seq: &[[f64; 3]]) -> Seq {
    let mut out = Vec::new();
    let mut t0 = 0.0;
    for ph in seq {
        let mid = ((t0 + ph[2]) / 2.0 / TS).round() * TS;
        if mid > t0 + TS && mid < ph[2] - TS {
            out.push([ph[0], ph[1], mid]);
        }
        out.push(*ph);
        t0 = ph[2];
    }
    out
}

/// The trace of `seq` every 0.1 s to stderr: positions, p_im against the set-point map's, turbo
/// speed, x_egr and λ_O.
fn trace(plant: &Plant, n: f64, d: f64, seq: &[[f64; 3]]) {
    let sp = map_lookup(n, d);
    let mut p = plant.clone();
    let (mut e, mut v) = (p.inputs.u_egr, p.inputs.u_vgt);
    eprintln!("t,u_egr,u_vgt,p_im/p_im_d,omega_t,x_egr,x_d,lambda_O,lambda_d");
    for k in 0..(5.0 / TS) as usize {
        let t = k as f64 * TS;
        let s = p.outputs();
        if k % 10 == 0 {
            eprintln!(
                "{t:.1},{e:.1},{v:.1},{:.3},{:.0},{:.4},{:.4},{:.3},{:.3}",
                s.p_im / sp.p_im,
                s.omega_t,
                s.x_egr,
                sp.x_egr,
                s.lambda_O,
                sp.lambda_O
            );
        }
        let (ce, cv) = command(seq, (sp.u_egr, sp.u_vgt), t);
        e += (ce - e).clamp(-200.0 * TS, 200.0 * TS);
        v += (cv - v).clamp(-100.0 * TS, 100.0 * TS);
        p.set_inputs(Inputs { n_e: n, u_delta: d, u_egr: e, u_vgt: v });
        if p.do_step(TS).is_err() {
            return;
        }
    }
}

/// A sequence for the table: "(e, v) to t s, …".
fn show(seq: &[[f64; 3]]) -> String {
    seq.iter().map(|p| format!("({:.1}, {:.1}) to {:.2} s", p[0], p[1], p[2])).collect::<Vec<_>>().join(", ")
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let cases: Vec<[f64; 4]> = match option(&args, "--case") {
        Some(c) => {
            let v: Vec<f64> =
                c.split(',').map(|x| x.parse::<f64>().map_err(|e| e.to_string())).collect::<Result<_, _>>()?;
            if v.len() != 4 {
                return Err(format!("--case {c}: expected n_e,u_delta,u_egr0,u_vgt0"));
            }
            vec![[v[0], v[1], v[2], v[3]]]
        }
        None => vec![
            [1000.0, 50.0, 0.0, 100.0],
            [1000.0, 90.0, 0.0, 100.0],
            [1000.0, 130.0, 0.0, 100.0],
            [1000.0, 210.0, 0.0, 100.0],
            [1250.0, 50.0, 0.0, 100.0],
            [1000.0, 90.0, 20.0, 50.0],
            [1500.0, 130.0, 0.0, 100.0],
        ],
    };
    let budget: usize =
        option(&args, "--budget").map_or(Ok(3000), |b| b.parse().map_err(|e| format!("--budget: {e}")))?;
    // --seed "e,v,t;e,v,t": phases (EGR %, VGT %, end time s) to refine instead of the grids.
    let seed: Option<Seq> = match option(&args, "--seed") {
        Some(s) => Some(
            s.split(';')
                .map(|ph| {
                    let v: Vec<f64> = ph.split(',').filter_map(|x| x.trim().parse().ok()).collect();
                    if v.len() == 3 { Ok([v[0], v[1], v[2]]) } else { Err(format!("--seed: bad phase {ph}")) }
                })
                .collect::<Result<_, _>>()?,
        ),
        None => None,
    };
    println!(
        "| n_e | u_δ | start (egr, vgt) | set-point positions | best two-phase s | best three-phase s | refined s | commands |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for [n, d, e0, v0] in cases {
        let mut plant = Plant::new();
        plant.inputs = Inputs { n_e: n, u_delta: d, u_egr: e0, u_vgt: v0 };
        plant.initialize(0.0)?;
        let sp = map_lookup(n, d);
        let pos: Vec<(f64, f64)> =
            (0..=10).flat_map(|i| (2..=10).map(move |j| (10.0 * i as f64, 10.0 * j as f64))).collect();
        let taus: Vec<f64> = (1..=40).map(|k| 0.1 * k as f64).collect();
        // Two phases: (e1, v1) until τ1, then the set-point positions.
        let mut best2 = run(&plant, n, d, &|_| (sp.u_egr, sp.u_vgt), f64::INFINITY);
        let mut seq2: Seq = Vec::new();
        // --seed skips the grids: refine only from the given sequence.
        let grid = seed.is_none();
        for &(e1, v1) in pos.iter().filter(|_| grid) {
            for &t1 in &taus {
                let c = run(&plant, n, d, &|t| if t < t1 { (e1, v1) } else { (sp.u_egr, sp.u_vgt) }, best2);
                if c < best2 {
                    best2 = c;
                    seq2 = vec![[e1, v1, t1]];
                }
            }
        }
        // Three phases around the best two-phase sequence: the first phase at the bound, then
        // (e2, v2) until τ2.
        let mut best3 = best2;
        let mut seq3 = seq2.clone();
        if let Some(s) = &seed {
            seq3 = s.clone();
            seq2 = s.clone();
        }
        for &(e1, v1) in pos.iter().filter(|p| grid && (p.0 == 0.0 || p.0 == 100.0 || p.1 == 20.0 || p.1 == 100.0)) {
            for &t1 in taus.iter().step_by(2) {
                for &(e2, v2) in pos.iter().step_by(5) {
                    for dt in [0.3, 0.8] {
                        let t2 = t1 + dt;
                        let c = run(
                            &plant,
                            n,
                            d,
                            &|t| {
                                if t < t1 {
                                    (e1, v1)
                                } else if t < t2 {
                                    (e2, v2)
                                } else {
                                    (sp.u_egr, sp.u_vgt)
                                }
                            },
                            best3,
                        );
                        if c < best3 {
                            best3 = c;
                            seq3 = vec![[e1, v1, t1], [e2, v2, t2]];
                        }
                    }
                }
            }
        }
        // Local refinement from the best grid sequences, as they are and with every phase split
        // in two (up to four phases).
        // A "landing" phase at the set-point positions for 0.5 s appended lets the search shape
        // the hand-over (an overshoot of either actuator) as well.
        let land = |s: &Seq| {
            let mut s = s.clone();
            let t = s.last().map_or(0.0, |p| p[2]);
            s.push([sp.u_egr, sp.u_vgt, t + 0.5]);
            s
        };
        let mut bestr = (f64::INFINITY, f64::INFINITY, Seq::new());
        for seed in [seq3.clone(), split(&seq3), land(&split(&seq3)), seq2.clone(), split(&seq2), land(&split(&seq2))] {
            if seed.is_empty() {
                continue;
            }
            let r = refine(&plant, n, d, seed, budget);
            eprintln!("  refined {:.2} s from {} runs: {}", r.0, r.3, show(&r.2));
            if r.0 < bestr.0 || (r.0 == bestr.0 && r.1 < bestr.1) {
                bestr = (r.0, r.1, r.2);
            }
        }
        // One more round from the best, every phase split again.
        let r = refine(&plant, n, d, split(&bestr.2), budget);
        eprintln!("  refined {:.2} s from {} runs: {}", r.0, r.3, show(&r.2));
        if r.0 < bestr.0 || (r.0 == bestr.0 && r.1 < bestr.1) {
            bestr = (r.0, r.1, r.2);
        }
        if args.iter().any(|a| a == "--trace") {
            trace(&plant, n, d, &bestr.2);
        }
        // The grid columns are not searched with --seed.
        let (g2, g3) = if grid { (format!("{best2:.2}"), format!("{best3:.2}")) } else { ("–".into(), "–".into()) };
        println!(
            "| {n} | {d} | ({e0}, {v0}) | ({:.1}, {:.1}) | {g2} | {g3} | {:.2} | two: {}; three: {}; refined: {} |",
            sp.u_egr,
            sp.u_vgt,
            bestr.0,
            show(&seq2),
            show(&seq3),
            show(&bestr.2)
        );
    }
    Ok(())
}
