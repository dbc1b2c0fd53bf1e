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
