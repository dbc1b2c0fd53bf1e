//! One convergence run of the envelope benchmark (issue 9) as a trace: which criterion
//! (x_egr within 0.01, λ_O within 0.05 of the set-point) is met last, and what the air priority
//! (docs/controller.md#air-priority: hold, landing, hand-back) did.
//!
//! `cargo run --release -p ftc-design --example conv_trace -- --alg ISM_ADAPTIVE
//! --case 2000,210,0,100 [--default-start] [--noise SEED] [--every 0.1] [--dur 20] [--set k=v]`
//!
//! Prints the air-priority events, the last time each criterion was violated, and every
//! `--every` seconds up to the convergence time plus 0.5 s: t, u_egr, u_vgt, S1, S2, x_egr,
//! x_egr^d, λ_O, λ_O^d, the saturation flags, the air-priority state (H hold, L landing) and the
//! law's integrators z.

use ftc::params::{Algorithm, Params};
use ftc_design::cli::{option, with_overrides};
use ftc_design::sim::{Drive, Noise, RunConfig, convergence_time, run_observed};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |k: &str| option(&args, k);
    let alg = get("--alg").unwrap_or("CESTA_L2".into());
    let alg = *Algorithm::ALL.iter().find(|a| a.name() == alg).unwrap_or_else(|| panic!("unknown algorithm {alg}"));
    let p = with_overrides(Params { algorithm: alg, ..Params::default() }, &args).unwrap_or_else(|e| panic!("{e}"));
    let v: Vec<f64> = get("--case").unwrap_or("1000,90,0,100".into()).split(',').map(|x| x.parse().unwrap()).collect();
    let every: f64 = get("--every").map_or(0.1, |s| s.parse().unwrap());
    let cfg = RunConfig {
        drive: Drive::Constant(v[0], v[1]),
        plant_start: if v.len() >= 4 { Some((v[2], v[3])) } else { None },
        bumpless: !args.iter().any(|a| a == "--default-start"),
        noise: get("--noise").map(|s| Noise::realistic(s.parse().unwrap())),
        ..RunConfig::thesis(get("--dur").map_or(20.0, |d| d.parse().unwrap()))
    };
    // The air-priority state of every sample, read from the serialised controller state.
    let mut air: Vec<(bool, bool, bool)> = vec![];
    let mut z: Vec<[f64; 2]> = vec![];
    let mut sats: Vec<i64> = vec![];
    let tr = run_observed(&p, &cfg, |_, c| {
        let j = serde_json::to_value(c).unwrap();
        let a = &j["air"];
        let b = |k: &str| a[k].as_bool().unwrap_or(false);
        air.push((b("armed"), b("active"), b("landing")));
        let zi = |i: usize| j["z"][i].as_f64().unwrap_or(f64::NAN);
        z.push([zi(0), zi(1)]);
        sats.push(j["prev_sat"][0].as_i64().unwrap_or(9));
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let conv = convergence_time(&tr, 0.01, 0.05);
    let last = |bad: &dyn Fn(&ftc_design::sim::Sample) -> bool| {
        tr.iter().rposition(bad).map_or(0.0, |i| tr.get(i + 1).map_or(f64::INFINITY, |s| s.t))
    };
    let tx = last(&|s| (s.x_egr - s.x_ref).abs() > 0.01);
    let tl = last(&|s| (s.lambda - s.lambda_ref).abs() > 0.05);
    println!("{} {:?}: conv {conv:.2} s (x_egr from {tx:.2} s, λ_O from {tl:.2} s)", alg.name(), v);
    println!("armed at start: {}", air.first().is_some_and(|a| a.0));
    for k in 1..air.len() {
        let (a, b) = (air[k - 1], air[k]);
        if a.1 && !b.1 {
            println!("hold released at {:.2} s", tr[k].t);
        }
        if a.2 && !b.2 {
            println!("landing ended (hand-back) at {:.2} s", tr[k].t);
        }
    }
    println!("t,u_egr,u_vgt,S1,S2,x_egr,x_ref,lambda,lambda_ref,sat_egr,sat_vgt,air,z1,z2,egr_side");
    let stride = ((every / p.sample_period).round() as usize).max(1);
    let t_end = if conv.is_finite() { conv + 0.5 } else { cfg.duration };
    for (k, s) in tr.iter().enumerate().filter(|(k, s)| k % stride == 0 && s.t <= t_end) {
        let st = if air[k].1 {
            "H"
        } else if air[k].2 {
            "L"
        } else {
            "-"
        };
        println!(
            "{:.2},{:.2},{:.2},{:+.4},{:+.4},{:.4},{:.4},{:.3},{:.3},{},{},{st},{:+.4},{:+.4},{}",
            s.t,
            s.u_egr,
            s.u_vgt,
            s.S1,
            s.S2,
            s.x_egr,
            s.x_ref,
            s.lambda,
            s.lambda_ref,
            s.flags[3] as u8,
            s.flags[4] as u8,
            z[k][0],
            z[k][1],
            sats[k]
        );
    }
}
