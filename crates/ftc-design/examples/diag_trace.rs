//! One diagnosis benchmark run as a trace (docs/diagnosis.md#benchmark): every `--every`-th
//! sample's commands, path residuals, scores and diagnosis.
//!
//! `cargo run --release -p ftc-design --example diag_trace -- ALG N_E U_DELTA CLASS MAG T0 SEED [--every 10] [--set key=json]`

use ftc::diagnosis::Class;
use ftc::{Algorithm, Params};
use ftc_design::cli::{option, with_overrides};
use ftc_design::diag_bench::{STEP_DELAY, evaluate, faults, main_residual};
use ftc_design::sim::{Drive, FastCycle, Noise, RunConfig, Segment, run_cfg};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let pos: Vec<&String> = args.iter().skip(1).take(7).collect();
    if pos.len() < 7 {
        return Err("usage: ALG N_E U_DELTA CLASS MAG T0 SEED [--every k] [--set key=json]".into());
    }
    let alg = Algorithm::ALL.into_iter().find(|a| a.name() == pos[0]).ok_or("unknown algorithm")?;
    let num = |s: &String| s.parse::<f64>().map_err(|e| format!("{s}: {e}"));
    let (n, d) = (num(pos[1])?, num(pos[2])?);
    let class = Class::ALL.into_iter().find(|c| c.name() == pos[3]).ok_or("unknown class")?;
    let (mag, t0) = (num(pos[4])?, num(pos[5])?);
    let seed: u64 = pos[6].parse().map_err(|e| format!("{e}"))?;
    let every: usize = option(&args, "--every").map_or(Ok(10), |s| s.parse().map_err(|e| format!("{e}")))?;
    let p = Params { algorithm: alg, ..with_overrides(Params::default(), &args)? };
    let up = if matches!(class, Class::EGR_STUCK | Class::VGT_STUCK) {
        mag > 0.0
    } else {
        d < 130.0 || (d == 130.0 && t0 < 12.0)
    };
    let d2 = if up { (d + 30.0).min(210.0) } else { (d - 30.0).max(50.0) };
    let segs = vec![
        Segment { t0: 0.0, from: (n, d), to: (n, d), ramp: 0.0 },
        Segment { t0: t0 + STEP_DELAY, from: (n, d), to: (n, d2), ramp: 0.0 },
    ];
    let cfg = RunConfig {
        drive: Drive::Fast(FastCycle { segments: segs }),
        noise: Some(Noise::realistic(seed)),
        faults: faults(class, mag, t0),
        ..RunConfig::thesis(t0 + 10.0)
    };
    let tr = run_cfg(&p, &cfg)?;
    println!("t u_egr u_vgt r_egr r_vgt sc_fe sc_l sc_se sc_fv sc_sv diag flags");
    for s in tr.iter().step_by(every.max(1)) {
        println!(
            "{:.2} {:.2} {:.2} {:.5} {:.5} {:.2} {:.2} {:.2} {:.2} {:.2} {} {:?}",
            s.t,
            s.u_egr,
            s.u_vgt,
            s.diag_r[3],
            s.diag_r[4],
            s.diag_scores[0].min(999.0),
            s.diag_scores[1].min(999.0),
            s.diag_scores[2].min(999.0),
            s.diag_scores[3].min(999.0),
            s.diag_scores[4].min(999.0),
            s.diagnosis.name(),
            s.flags
        );
    }
    let r = evaluate(&tr, (alg, (n, d)), class, mag, t0, p.diag_drift[main_residual(class)]);
    println!("{r:?}");
    Ok(())
}
