//! Measures fmi2ExitInitializationMode (the steady-state search of docs/plant-model.md#initialisation) through the safe
//! FMI layer: for every h_max of interest, RK4 against ADAPTIVE at operating points of the
//! envelope, and the worst case over every model parameter at its declared bounds
//! (`params::RANGES`) for both solvers.
//!
//! `cargo run --release -p airpath --example init_cost`

use std::time::Instant;

use airpath::fmu::DieselAirPath;
use airpath::params::RANGES;
use fmi2::{Call, Instance, Logger, Slave, guid};

fn vr(name: &str) -> u32 {
    DieselAirPath::variables().iter().find(|v| v.name == name).map(|v| v.vr).expect(name)
}

/// Seconds spent in fmi2ExitInitializationMode after setting `sets` (solver RK4), and its status.
fn exit_init(sets: &[(u32, f64)]) -> (f64, i32) {
    exit_init_with(1, sets)
}

/// As [`exit_init`] with the `solver` Enumeration value `solver` (1 RK4, 2 ADAPTIVE).
fn exit_init_with(solver: i32, sets: &[(u32, f64)]) -> (f64, i32) {
    let mut i = Instance::<DieselAirPath>::new(Logger::silent(), Some(&guid::<DieselAirPath>()), None).unwrap();
    i.call(Call::SetInteger, |i| i.set_integer(&[vr("solver")], &[solver]));
    let vrs: Vec<u32> = sets.iter().map(|s| s.0).collect();
    let vals: Vec<f64> = sets.iter().map(|s| s.1).collect();
    i.call(Call::SetReal, |i| i.set_real(&vrs, &vals));
    i.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None));
    i.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode());
    let t = Instant::now();
    let st = i.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode());
    (t.elapsed().as_secs_f64(), st)
}

fn main() {
    for h_max in [1e-6, 1e-5, 1e-4, 1e-3, 2e-3, 5e-3] {
        let (s, st) = exit_init(&[(500, h_max)]);
        println!("h_max = {h_max:7.0e} s: fmi2ExitInitializationMode {:8.2} ms (status {st})", s * 1e3);
    }
    // Both solvers at the default h_max, over operating points of the envelope, interleaved
    // (min of 5 each).
    for (n_e, u_d, u_e, u_v) in [(1500.0, 110.0, 80.0, 75.0), (1000.0, 50.0, 0.0, 20.0), (2000.0, 210.0, 40.0, 60.0)] {
        let sets = [(vr("n_e"), n_e), (vr("u_delta"), u_d), (vr("u_egr"), u_e), (vr("u_vgt"), u_v)];
        let mut best = [f64::INFINITY; 2];
        for _ in 0..5 {
            for (k, s) in [1, 2].into_iter().enumerate() {
                best[k] = best[k].min(exit_init_with(s, &sets).0);
            }
        }
        println!(
            "n_e {n_e}, u_delta {u_d}, u_egr {u_e}, u_vgt {u_v}: steady-state init RK4 {:.2} ms, ADAPTIVE {:.2} ms",
            best[0] * 1e3,
            best[1] * 1e3
        );
    }
    for (solver, name) in [(1, "RK4"), (2, "ADAPTIVE")] {
        let mut worst = (0.0, String::new());
        let mut failed = 0;
        for (k, r) in RANGES.iter().enumerate() {
            for v in [r.min, r.max] {
                for h_max in [1e-6, 5e-3] {
                    let (s, st) = exit_init_with(solver, &[(300 + k as u32, v), (500, h_max)]);
                    failed += (st > 1) as usize;
                    if s > worst.0 {
                        worst = (s, format!("{} = {v}, h_max = {h_max}", r.name));
                    }
                }
            }
        }
        println!(
            "{name}: worst case over every parameter at its bounds: {:.2} ms ({}); {failed} refused",
            worst.0 * 1e3,
            worst.1
        );
    }
}
