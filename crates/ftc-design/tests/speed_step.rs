//! Regression (issues 9/10): no false alarm after a speed step at full load. The drive of
//! `scripts/outside_eval.py --seq`: 2000 rpm / 50 mg for 10 s, a load step to 210 mg held
//! 2–3.2 s, then a speed step to 1000 rpm at 210 mg; smoke limit on, with and without sensor
//! noise. Before the residual bound of docs/diagnosis.md#thresholds accounted for the model's
//! timing uncertainty, r_egr crossed its drift 0.2–0.3 s after the speed step (EGR valve at its
//! range limit) and the diagnosis went UNKNOWN for about 5 s.

use ftc::{Algorithm, Params};
use ftc_design::diag_bench::first_alarm;
use ftc_design::sim::{Drive, FastCycle, Noise, Rng, RunConfig, Segment, run_cfg};

/// The step sequence with the load step held `hold` seconds.
pub fn step_sequence(hold: f64) -> Drive {
    let s = |t0: f64, from: (f64, f64), to: (f64, f64)| Segment { t0, from, to, ramp: 0.0 };
    Drive::Fast(FastCycle {
        segments: vec![
            s(0.0, (2000.0, 50.0), (2000.0, 50.0)),
            s(10.0, (2000.0, 50.0), (2000.0, 210.0)),
            s(10.0 + hold, (2000.0, 210.0), (1000.0, 210.0)),
        ],
    })
}

#[test]
fn no_false_alarm_after_a_full_load_speed_step() {
    let mut fails = vec![];
    for alg in Algorithm::ALL {
        let p = Params { algorithm: alg, ..Params::default() };
        for (i, hold) in [2.0, 2.3, 2.6, 2.9, 3.2].into_iter().enumerate() {
            for noise in [None, Some(Noise::realistic(900 + i as u64))] {
                let cfg = RunConfig { drive: step_sequence(hold), noise, smoke_limit: true, ..RunConfig::thesis(22.0) };
                let tr = run_cfg(&p, &cfg).unwrap();
                if let Some(s) = first_alarm(&tr) {
                    fails.push(format!(
                        "{alg:?} hold {hold} noise {}: {:?} at {:.2} s ({:+.2} s after the speed step), r {:?}",
                        noise.is_some(),
                        s.diagnosis,
                        s.t,
                        s.t - 10.0 - hold,
                        s.diag_r
                    ));
                }
            }
        }
    }
    assert!(fails.is_empty(), "{} false alarms:\n{}", fails.len(), fails.join("\n"));
}

/// Regression: steps between random corners of the envelope every 1–3 s (the corner-step cycles
/// of `scripts/outside_eval.py --corner-cycles`), smoke limit on, all seven algorithms, with and
/// without noise. A step 1000 → 2000 rpm at 50 mg pulls p_im below its measurement clamp while
/// the turbo lags; the residuals of the clamped samples alarmed (PI, seed 10) before intervals
/// with a clamped pressure were held (docs/diagnosis.md#thresholds).
#[test]
fn no_false_alarm_on_corner_step_cycles() {
    let corners = [(1000.0, 50.0), (1000.0, 210.0), (2000.0, 50.0), (2000.0, 210.0)];
    let mut fails = vec![];
    for seed in 0..12u64 {
        let mut r = Rng::new(seed);
        let mut cur = corners[(r.next_u64() % 4) as usize];
        let mut segs = vec![Segment { t0: 0.0, from: cur, to: cur, ramp: 0.0 }];
        let mut t = 5.0;
        while t < 60.0 {
            let to = corners[(r.next_u64() % 4) as usize];
            segs.push(Segment { t0: t, from: cur, to, ramp: 0.0 });
            cur = to;
            t += r.range(1.0, 3.0);
        }
        for alg in Algorithm::ALL {
            for noise in [None, Some(Noise::realistic(seed + 77))] {
                let p = Params { algorithm: alg, ..Params::default() };
                let drive = Drive::Fast(FastCycle { segments: segs.clone() });
                let cfg = RunConfig { drive, smoke_limit: true, noise, ..RunConfig::thesis(60.0) };
                let tr = run_cfg(&p, &cfg).unwrap();
                if let Some(x) = first_alarm(&tr) {
                    let seg = segs.iter().rev().find(|s| s.t0 <= x.t).unwrap();
                    fails.push(format!(
                        "seed {seed} {alg:?} noise {}: {:?} at {:.2} s ({:+.2} s after {:?} -> {:?}), r {:?}",
                        noise.is_some(),
                        x.diagnosis,
                        x.t,
                        x.t - seg.t0,
                        seg.from,
                        seg.to,
                        x.diag_r
                    ));
                }
            }
        }
    }
    assert!(fails.is_empty(), "{} false alarms:\n{}", fails.len(), fails.join("\n"));
}

/// Regression: the intake-balance EGR flow (`W_egr_meas`, which the leak estimate and the smoke
/// limit's oxygen observer use) follows the plant's EGR flow through speed steps. The plant holds
/// its inputs over a sample, so the cylinder flow of the balance must be evaluated with the speed
/// of the past interval. With the new speed the sample of each 1000 ↔ 2000 rpm step was off by
/// the change of W_ei (STA at 130 mg: 0.208 instead of 0.034 kg/s up, −0.110 instead of 0.209
/// down; largest error 0.318 kg/s); now 0.039 kg/s, the one sample that the balance's backward
/// difference lags the valve flow when p_em moves with the speed.
#[test]
fn measured_egr_flow_follows_speed_steps() {
    let s = |t0: f64, from: (f64, f64), to: (f64, f64)| Segment { t0, from, to, ramp: 0.0 };
    let (lo, hi) = ((1000.0, 130.0), (2000.0, 130.0));
    let drive = Drive::Fast(FastCycle {
        segments: vec![s(0.0, lo, lo), s(6.0, lo, hi), s(12.0, hi, lo), s(18.0, lo, (2000.0, 60.0))],
    });
    let mut worst = (0.0f64, 0.0);
    for alg in [Algorithm::STA, Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        let p = Params { algorithm: alg, ..Params::default() };
        let cfg = RunConfig { drive: drive.clone(), ..RunConfig::thesis(24.0) };
        let tr = run_cfg(&p, &cfg).unwrap();
        for x in tr.iter().filter(|x| x.t > 2.0) {
            let e = (x.diag[0] - x.diag[2]).abs();
            if e > worst.0 {
                worst = (e, x.t);
            }
        }
    }
    eprintln!("largest |W_egr_meas - W_egr| {:.4} kg/s at {:.2} s", worst.0, worst.1);
    assert!(worst.0 < 0.06, "intake-balance EGR flow off by {:.4} kg/s at {:.2} s", worst.0, worst.1);
}
