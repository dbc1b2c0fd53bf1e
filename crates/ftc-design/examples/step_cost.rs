//! Cost of one `Controller::step` (ns), per algorithm, on recorded closed-loop measurements.
//!
//! `cargo run --release -p ftc-design --example step_cost [-- --set key=json_value]` (the
//! overrides of `ftc_design::cli::with_overrides`, e.g. `--set 'obs_sigma=[500,1000,0.002]'`)

use std::hint::black_box;
use std::time::Instant;

use airpath::{Inputs, Plant};
use ftc::{Algorithm, Controller, Measurements, Params};
use ftc_design::sim::profile_at;

fn main() {
    // Record measurements of a closed-loop run (CESTA_L2) first.
    let p0 = Params::default();
    let mut plant = Plant::new();
    plant.inputs = Inputs { n_e: 1500.0, u_delta: 120.0, u_egr: p0.u_egr_start, u_vgt: p0.u_vgt_start };
    plant.initialize(0.0).unwrap();
    let mut ctl = Controller::new(p0.clone(), airpath::Params::default()).unwrap();
    let mut ys = Vec::new();
    for k in 0..6000 {
        let t = k as f64 * 0.01;
        let (n_e, u_d) = profile_at(t);
        let s = plant.outputs();
        let y = Measurements {
            n_e,
            u_delta: u_d,
            p_im: s.p_im,
            p_em: s.p_em,
            W_c: s.W_c,
            omega_t: s.omega_t,
            T_em: s.T_em,
            ..Measurements::default()
        };
        let o = *ctl.step(t, &y);
        ys.push(y);
        plant.set_inputs(Inputs { n_e, u_delta: u_d, u_egr: o.u_egr, u_vgt: o.u_vgt });
        plant.do_step(0.01).unwrap();
    }
    let args: Vec<String> = std::env::args().collect();
    let base = ftc_design::cli::with_overrides(Params::default(), &args).unwrap_or_else(|e| panic!("{e}"));
    for alg in Algorithm::ALL {
        let mut c = Controller::new(Params { algorithm: alg, ..base.clone() }, airpath::Params::default()).unwrap();
        let t0 = Instant::now();
        let mut acc = 0.0;
        for (k, y) in ys.iter().enumerate() {
            acc += c.step(k as f64 * 0.01, black_box(y)).u_egr;
        }
        let ns = t0.elapsed().as_nanos() as f64 / ys.len() as f64;
        println!("{:>12}: {ns:8.0} ns per Controller::step ({acc:.1})", alg.name());
    }
}
