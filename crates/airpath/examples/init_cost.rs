//! Measures fmi2ExitInitializationMode (the steady-state search of docs/plant-model.md#initialisation) through the safe
//! FMI layer: for every h_max of interest, and the worst case over every model parameter at its
//! declared bounds (`params::RANGES`).
//!
//! `cargo run --release -p airpath --example init_cost`

use std::time::Instant;

use airpath::fmu::DieselAirPath;
use airpath::params::RANGES;
use fmi2::{Call, Instance, Logger, guid};

/// Seconds spent in fmi2ExitInitializationMode after setting `sets`, and its status.
fn exit_init(sets: &[(u32, f64)]) -> (f64, i32) {
    let mut i = Instance::<DieselAirPath>::new(Logger::silent(), Some(&guid::<DieselAirPath>()), None).unwrap();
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
    let mut worst = (0.0, String::new());
    for (k, r) in RANGES.iter().enumerate() {
        for v in [r.min, r.max] {
            for h_max in [1e-6, 5e-3] {
                let (s, _) = exit_init(&[(300 + k as u32, v), (500, h_max)]);
                if s > worst.0 {
                    worst = (s, format!("{} = {v}, h_max = {h_max}", r.name));
                }
            }
        }
    }
    println!("worst case over every parameter at its bounds: {:.2} ms ({})", worst.0 * 1e3, worst.1);
}
