//! Bit-exactness check for refactorings of the controller: one hash per closed-loop run of every
//! output of every sample (all fields of [`ftc::Output`]) and of the controller's serialized
//! state every 100 samples, on the thesis scenarios F0–F4 and the seeded fast cycle (noise, smoke
//! limit, start away from the plant) for all seven algorithms, plus runs that exercise the other
//! discretisations, the set-point inputs, the diagnosis' fault tolerance and the switches of the
//! anti-windup and rate limits. A refactoring that must not change behaviour leaves every line of
//! the output unchanged: `diff` the output before and after.
//!
//! `cargo run --release -p ftc-design --example output_hashes [-- --dur 180]`

use airpath::Faults;
use ftc::params::{Algorithm, Discretisation, Params, SetpointSource};
use ftc_design::cli::option;
use ftc_design::sim::{Drive, FastCycle, Noise, RunConfig, run_observed, scenarios};

/// FNV-1a, 64 bit (stable across Rust versions, unlike `DefaultHasher`).
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// The hashes (outputs, state) of one run; serde_json writes every f64 so that it reads back
/// to the same bits (shortest round-trip form), so equal text is equal bits.
fn hashes(p: &Params, cfg: &RunConfig) -> String {
    let (mut ho, mut hs, mut k) = (Fnv::new(), Fnv::new(), 0u64);
    let r = run_observed(p, cfg, |_, c| {
        ho.write(serde_json::to_string(c.output()).unwrap().as_bytes());
        if k % 100 == 0 {
            hs.write(serde_json::to_string(c).unwrap().as_bytes());
        }
        k += 1;
    });
    match r {
        Ok(_) => format!("outputs {:016x} state {:016x} samples {k}", ho.0, hs.0),
        Err(e) => format!("error after {k} samples: {e}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dur: f64 = option(&args, "--dur").map_or(180.0, |d| d.parse().unwrap());
    let thesis = |faults: Faults| RunConfig { faults, ..RunConfig::thesis(dur) };
    for alg in Algorithm::ALL {
        let p = Params { algorithm: alg, ..Params::default() };
        for sc in scenarios() {
            println!("{:<13} {:<6} {}", alg.name(), sc.name, hashes(&p, &thesis(sc.faults.clone())));
        }
        let fast = RunConfig {
            drive: Drive::Fast(FastCycle::new(2024, dur, (1500.0, 120.0))),
            plant_start: Some((30.0, 60.0)),
            bumpless: false,
            noise: Some(Noise::realistic(7)),
            smoke_limit: true,
            ..RunConfig::thesis(dur)
        };
        println!("{:<13} {:<6} {}", alg.name(), "fast", hashes(&p, &fast));
    }
    let f2 = scenarios()[2].faults.clone();
    for disc in [Discretisation::Euler, Discretisation::Implicit] {
        for alg in [Algorithm::STA, Algorithm::VGSTA, Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
            let p = Params { algorithm: alg, discretisation: disc, ..Params::default() };
            println!("{:<13} {:<6} {:?} {}", alg.name(), "F2", disc, hashes(&p, &thesis(f2.clone())));
        }
    }
    let base = Params::default();
    let variants: [(&str, Params); 3] = [
        ("inputs", Params { setpoint_source: SetpointSource::Inputs, ..base.clone() }),
        (
            "no_freeze_all,tau_op=0,rate=0",
            Params { freeze_all: false, tau_op: 0.0, rate_egr: 0.0, rate_vgt: 0.0, ..base.clone() },
        ),
        ("no_diag_ftc", Params { diag_ftc: false, ..base.clone() }),
    ];
    let faulted: [(&str, Faults); 4] = [
        ("p_im_bias", Faults { p_im_bias: 5000.0, p_im_bias_time: 40.0, ..Faults::default() }),
        ("p_em_bias", Faults { p_em_bias: -8000.0, p_em_bias_time: 40.0, ..Faults::default() }),
        ("egr_stuck", Faults { egr_stuck_time: 50.0, ..Faults::default() }),
        ("vgt_stuck", Faults { vgt_stuck_time: 50.0, ..Faults::default() }),
    ];
    for (name, p) in &variants {
        println!("{:<13} {:<6} {name} {}", p.algorithm.name(), "F2", hashes(p, &thesis(f2.clone())));
    }
    for (name, p) in [("default", &base), (variants[2].0, &variants[2].1)] {
        for (fname, f) in &faulted {
            println!("{:<13} {:<9} {name} {}", p.algorithm.name(), fname, hashes(p, &thesis(f.clone())));
        }
    }
}
