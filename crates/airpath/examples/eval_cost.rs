//! Cost of one right-hand-side evaluation and of one 10 ms communication step (h = 1 ms).
//!
//! Run with `cargo run -p airpath --release --example eval_cost`.

use std::hint::black_box;
use std::time::Instant;

use airpath::{ActiveFaults, Derived, Inputs, Memory, Modes, Params, Plant, State, evaluate_with};

fn main() {
    let p = Params::default();
    let d = Derived::new(&p);
    let modes = Modes::default();
    let x = State {
        p_im: 149592.1,
        p_em: 153647.5,
        x_oim: 0.2250739,
        x_oem: 0.1137824,
        omega_t: 6260.0,
        u_egr1: 80.0,
        u_egr2: 80.0,
        u_vgt_act: 75.0,
    };
    let m = Memory { x_r: 0.0258, t_1: 313.75 };
    let u = Inputs { n_e: 1500.0, u_delta: 110.0, u_egr: 80.0, u_vgt: 75.0 };

    let n = 2_000_000;
    let mut acc = 0.0;
    let t0 = Instant::now();
    for i in 0..n {
        let xi = State { p_im: x.p_im + (i & 7) as f64, ..x };
        let (dx, s, mn) = evaluate_with(
            black_box(&d),
            black_box(&modes),
            black_box(&ActiveFaults::NONE),
            black_box(&xi),
            black_box(&m),
            black_box(&u),
            80.0,
            75.0,
        );
        acc += dx.p_im + s.W_c + mn.t_1;
    }
    let per_eval = t0.elapsed().as_secs_f64() / n as f64;
    black_box(acc);
    println!("evaluate_with: {:.1} ns per evaluation", per_eval * 1e9);

    let mut pl = Plant::new();
    pl.initialize(0.0).expect("initialize");
    let steps = 20_000;
    let t0 = Instant::now();
    for k in 0..steps {
        if k % 100 == 0 {
            let v = if (k / 100) % 2 == 0 { 65.0 } else { 75.0 };
            pl.set_inputs(Inputs { u_vgt: v, ..u });
        }
        pl.do_step(0.01).expect("do_step");
    }
    let per_step = t0.elapsed().as_secs_f64() / steps as f64;
    black_box(pl.outputs());
    println!(
        "do_step(10 ms) at h = 1 ms: {:.2} us per communication step ({:.1} ns per RHS evaluation incl. overhead)",
        per_step * 1e6,
        per_step * 1e9 / 40.0
    );
    let t0 = Instant::now();
    let mut q = Plant::new();
    let rep = q.initialize(0.0).expect("initialize");
    println!(
        "steady-state initialize: {:.1} ms ({} s simulated, residual {:.1e})",
        t0.elapsed().as_secs_f64() * 1e3,
        rep.settle_time,
        rep.residual
    );
}
