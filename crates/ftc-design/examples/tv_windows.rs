//! Where the total variation of the commands arises: TV [%] of u_egr and u_vgt per set-point
//! segment of the thesis profile (docs/controller.md#evaluation-scenarios), split into the
//! first `--split` seconds after the step (transient, default 3 s) and the rest of the segment,
//! for each algorithm and scenario, with the difference to STA.
//!
//! `cargo run --release -p ftc-design --example tv_windows [-- --alg STA,CESTA_L2 --scen F0 --split 3 --set k=v]`

use ftc::params::{Algorithm, Params};
use ftc_design::cli::{option, with_overrides};
use ftc_design::sim::{PROFILE, SEGMENT, run, scenarios};

/// TV [%] of (u_egr, u_vgt) per segment, [segment][transient/rest][channel].
fn windows(tr: &[ftc_design::sim::Sample], split: f64) -> Vec<[[f64; 2]; 2]> {
    let mut out = vec![[[0.0; 2]; 2]; PROFILE.len()];
    for w in tr.windows(2) {
        let k = ((w[1].t / SEGMENT + 1e-9).floor() as usize).min(PROFILE.len() - 1);
        let part = usize::from(w[1].t - k as f64 * SEGMENT >= split - 1e-9);
        out[k][part][0] += (w[1].u_egr - w[0].u_egr).abs();
        out[k][part][1] += (w[1].u_vgt - w[0].u_vgt).abs();
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |k: &str| option(&args, k);
    let algs: Vec<Algorithm> = match get("--alg") {
        Some(a) => Algorithm::ALL.iter().copied().filter(|x| a.split(',').any(|n| n == x.name())).collect(),
        None => vec![Algorithm::CESTA, Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE],
    };
    let split: f64 = get("--split").map_or(3.0, |s| s.parse().unwrap());
    let scen = get("--scen");
    let dur = SEGMENT * PROFILE.len() as f64;
    for sc in scenarios() {
        if let Some(s) = &scen
            && !s.split(',').any(|n| n == sc.name)
        {
            continue;
        }
        let go = |alg: Algorithm| {
            let p =
                with_overrides(Params { algorithm: alg, ..Params::default() }, &args).unwrap_or_else(|e| panic!("{e}"));
            windows(&run(&p, &sc, dur).unwrap_or_else(|e| panic!("{e}")), split)
        };
        let sta = go(Algorithm::STA);
        println!("\n{}: TV [%] per segment, first {split} s / rest, u_egr | u_vgt (difference to STA)", sc.name);
        print!("| seg | STA egr | STA vgt |");
        for a in &algs {
            print!(" {n} egr | {n} vgt |", n = a.name());
        }
        println!();
        let tabs: Vec<_> = algs.iter().map(|&a| go(a)).collect();
        // [algorithm][transient/rest][channel], STA first.
        let mut tot = vec![[[0.0; 2]; 2]; algs.len() + 1];
        for k in 0..PROFILE.len() {
            let f = |w: &[[f64; 2]; 2], c: usize| format!("{:.1}/{:.1}", w[0][c], w[1][c]);
            print!("| {k} {}/{} | {} | {} |", PROFILE[k].0, PROFILE[k].1, f(&sta[k], 0), f(&sta[k], 1));
            for (part, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                tot[0][part][c] += sta[k][part][c];
            }
            for (j, t) in tabs.iter().enumerate() {
                let d = |c: usize| format!("{:+.1}/{:+.1}", t[k][0][c] - sta[k][0][c], t[k][1][c] - sta[k][1][c]);
                print!(" {} | {} |", d(0), d(1));
                for (part, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                    tot[j + 1][part][c] += t[k][part][c];
                }
            }
            println!();
        }
        // The run's TV per second (as sim::metrics) and its share from the transient and the
        // settled windows (each summed TV divided by the whole duration).
        for (label, parts) in [("TV %/s", &[0usize, 1][..]), ("of it transient", &[0][..]), ("of it settled", &[1][..])]
        {
            print!("| {label} |");
            for t in &tot {
                let part = |c: usize| parts.iter().map(|&q| t[q][c]).sum::<f64>() / dur;
                print!(" {:.3} | {:.3} |", part(0), part(1));
            }
            println!();
        }
    }
}
