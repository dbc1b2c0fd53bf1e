//! One benchmark run of the diagnosis (docs/diagnosis.md#benchmark) printed as a trace, for
//! finding where the detection and isolation time goes:
//! `cargo run --release -p ftc-design --example diag_trace -- ALG N_E U_DELTA CLASS MAG T0 SEED [DT] [--set k=v]`
//! (columns: time after the onset, diagnosis, r_egr, the nominal EGR flow at the acting
//! position, the EGR command, the EGR-path scores flow/leak/stuck, the VGT-path scores, the
//! flags fault_egr/fault_vgt/fault_leak, the applied fuel, the estimates Δ̂_egr/L̂ and the sensor
//! bias estimate).

use ftc::diagnosis::Class;
use ftc::{Algorithm, Params};
use ftc_design::cli::with_overrides;
use ftc_design::diag_bench::{drive, faults};
use ftc_design::sim::{Drive, FastCycle, Noise, RunConfig, run_cfg, scenarios};

fn main() -> Result<(), String> {
    let a: Vec<String> = std::env::args().collect();
    let usage = "ALG N_E U_DELTA CLASS MAG T0 SEED [DT]";
    let arg = |i: usize| a.get(i).cloned().ok_or(usage.to_string());
    let num = |i: usize| arg(i)?.parse::<f64>().map_err(|e| format!("{usage}: {e}"));
    let alg = Algorithm::ALL.into_iter().find(|x| x.name() == arg(1).unwrap_or_default()).ok_or(usage)?;
    let (n, d) = (num(2)?, num(3)?);
    let class = Class::ALL.into_iter().find(|c| c.name() == arg(4).unwrap_or_default()).ok_or(usage)?;
    let (mag, t0, seed) = (num(5)?, num(6)?, num(7)? as u64);
    let dt =
        a.get(8).filter(|s| !s.starts_with("--")).map_or(Ok(0.05), |s| s.parse::<f64>()).map_err(|e| e.to_string())?;
    let p = Params { algorithm: alg, ..with_overrides(Params::default(), &a)? };
    let segs = drive(class, mag, n, d, t0);
    // `--thesis F3`: the thesis profile with the faults of that scenario instead (noise-free
    // as in `closed_loop`; times after T0).
    let cfg = match a.iter().position(|x| x == "--thesis") {
        Some(i) => {
            let name = a.get(i + 1).ok_or("--thesis needs a scenario name")?;
            let sc = scenarios().into_iter().find(|s| s.name == name.as_str()).ok_or("unknown scenario")?;
            RunConfig { faults: sc.faults, ..RunConfig::thesis(180.0) }
        }
        None => RunConfig {
            drive: Drive::Fast(FastCycle { segments: segs }),
            noise: Some(Noise::realistic(seed)),
            faults: faults(class, mag, t0),
            ..RunConfig::thesis(t0 + 10.0)
        },
    };
    let tr = run_cfg(&p, &cfg)?;
    println!("t-t0 diag r_egr w_nom u_egr sc_flow sc_leak sc_stuck sc_vflow sc_vstuck fe fv fl fuel est bias");
    let mut next = t0 - 0.5;
    let t_end = a.iter().position(|x| x == "--until").and_then(|i| a.get(i + 1)?.parse::<f64>().ok());
    for s in &tr {
        if t_end.is_some_and(|te| s.t - t0 > te) {
            break;
        }
        if s.t + 1e-9 < next {
            continue;
        }
        next += dt;
        println!(
            "{:6.2} {:8} {:+.5} {:.5} {:6.2} {:9.2} {:9.2} {:9.2} {:9.2} {:9.2} {} {} {} {:5.1} {:+.4}/{:.4} {:+.5e}",
            s.t - t0,
            s.diagnosis.name(),
            s.diag_r[3],
            s.diag[1],
            s.u_egr,
            s.diag_scores[0],
            s.diag_scores[1],
            s.diag_scores[2],
            s.diag_scores[3],
            s.diag_scores[4],
            u8::from(s.flags[0]),
            u8::from(s.flags[1]),
            u8::from(s.flags[2]),
            s.fuel[1],
            s.diag_est[0],
            s.diag_est[2],
            s.sensor_bias_hat,
        );
    }
    Ok(())
}
