//! Closed-loop metrics table, algorithm × scenario (docs/controller.md#evaluation-metrics), on the
//! full airpath plant at Ts = 10 ms.
//!
//! `cargo run --release -p ftc-design --example closed_loop [-- --alg CESTA_L2 --scen F1 --disc EULER --dur 180 --csv out.csv]`

use ftc::params::{Algorithm, Discretisation, Params};
use ftc_design::cli::{option, with_overrides};
use ftc_design::sim::{TABLE_HEADER, metrics, run, scenarios, table_row};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |k: &str| option(&args, k);
    let algs: Vec<Algorithm> = match get("--alg") {
        Some(a) => Algorithm::ALL.iter().copied().filter(|x| a.split(',').any(|n| n == x.name())).collect(),
        None => Algorithm::ALL.to_vec(),
    };
    let disc = match get("--disc").as_deref() {
        Some("EULER") => Some(Discretisation::Euler),
        Some("BOUNDARY_LAYER") => Some(Discretisation::BoundaryLayer),
        Some("IMPLICIT") => Some(Discretisation::Implicit),
        _ => None,
    };
    let dur: f64 = get("--dur").map_or(180.0, |d| d.parse().unwrap());
    let scen = get("--scen");
    println!("{TABLE_HEADER}");
    for alg in algs {
        for sc in scenarios() {
            if let Some(s) = &scen
                && !s.split(',').any(|n| n == sc.name)
            {
                continue;
            }
            // --set key=json_value (repeatable) overrides any parameter.
            let mut p =
                with_overrides(Params { algorithm: alg, ..Params::default() }, &args).unwrap_or_else(|e| panic!("{e}"));
            if let Some(d) = disc {
                p.discretisation = d;
            }
            let t0 = std::time::Instant::now();
            match run(&p, &sc, dur) {
                Ok(tr) => {
                    let m = metrics(&tr, &sc, p.sample_period);
                    println!("{}", table_row(alg.name(), &sc, &m));
                    if let Some(path) = get("--csv") {
                        let mut s = String::from(
                            "t,u_egr,u_vgt,S1,S2,lambda,lambda_ref,x_egr,x_ref,d_egr,d_vgt,leak,f_egr,f_vgt,f_leak,sat_egr,sat_vgt,w_meas,w_nom_act,w_egr_true,d_ls\n",
                        );
                        for r in &tr {
                            s += &format!(
                                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                                r.t,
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
                                r.leak,
                                r.flags[0] as u8,
                                r.flags[1] as u8,
                                r.flags[2] as u8,
                                r.flags[3] as u8,
                                r.flags[4] as u8,
                                r.diag[0],
                                r.diag[1],
                                r.diag[2],
                                r.diag[3]
                            );
                        }
                        std::fs::write(format!("{path}.{}.{}.csv", alg.name(), sc.name), s).unwrap();
                    }
                }
                Err(e) => println!("| {} | {} | FAILED: {e} |", alg.name(), sc.name),
            }
            eprintln!("  ({} {} in {:.2} s)", alg.name(), sc.name, t0.elapsed().as_secs_f64());
        }
    }
}
