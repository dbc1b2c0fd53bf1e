//! Issue 9 on the pure-Rust closed loop (controller + full airpath plant, Ts = 10 ms): large
//! signals from plant starts away from the set-point, no limit cycle at constant operating
//! points, no false alarm on the seeded fast cycle (with sensor noise), and the smoke limit.
//! The full table is `cargo run --release -p ftc-design --example envelope`.

use airpath::Faults;
use ftc::{Algorithm, Params};
use ftc_design::sim::{
    Drive, FastCycle, Noise, RunConfig, Sample, Segment, convergence_time, flagged_time, run_cfg, settled_p2p,
};

const ALGS: [Algorithm; 3] = [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE, Algorithm::VGSTA];
const OPS: [(f64, f64); 5] = [(1000.0, 50.0), (1000.0, 210.0), (1500.0, 130.0), (2000.0, 50.0), (2000.0, 210.0)];
const STARTS: [(f64, f64); 3] = [(0.0, 100.0), (20.0, 50.0), (80.0, 20.0)];

fn constant(alg: Algorithm, op: (f64, f64), start: Option<(f64, f64)>, bumpless: bool, faults: Faults) -> Vec<Sample> {
    constant_for(alg, op, start, bumpless, faults, 20.0)
}

fn constant_for(
    alg: Algorithm,
    op: (f64, f64),
    start: Option<(f64, f64)>,
    bumpless: bool,
    faults: Faults,
    duration: f64,
) -> Vec<Sample> {
    let p = Params { algorithm: alg, ..Params::default() };
    let cfg = RunConfig {
        drive: Drive::Constant(op.0, op.1),
        plant_start: start,
        bumpless,
        faults,
        ..RunConfig::thesis(duration)
    };
    run_cfg(&p, &cfg).unwrap()
}

/// At constant operating points, started at the set-point positions, the settled EGR command
/// has no limit cycle (peak-to-peak after removing a straight line over the last 8 s ≤ 2 %;
/// the boundary layer with |s|^{3/2}/ε gave 2–5 %).
#[test]
fn no_limit_cycle_at_constant_operating_points() {
    for alg in ALGS {
        for op in OPS {
            for start in [None, Some(STARTS[2])] {
                let tr = constant(alg, op, start, true, Faults::default());
                let pp = settled_p2p(&tr, 12.0, |s| s.u_egr);
                assert!(pp <= 2.0, "{alg:?} at {op:?} from {start:?}: u_egr p2p {pp:.2} %");
                assert_eq!(flagged_time(&tr, 0.01), [0.0; 3], "{alg:?} at {op:?} from {start:?}: false alarm");
            }
        }
    }
}

/// Under ±20 % EGR and ±12 % VGT flow faults the settled command stays smooth (≤ 3 %), for
/// the three recommended designs. ISM_ADAPTIVE at 2000 rpm / 210 mg under a +12 % VGT
/// over-flow swung by ≈ 11 % peak-to-peak before the reallocation took the VGT at its limit
/// first and the estimates adapted from the served row under saturation.
#[test]
fn no_limit_cycle_under_flow_faults() {
    for alg in ALGS {
        for op in [(1000.0, 50.0), (1500.0, 130.0), (2000.0, 210.0)] {
            for (fe, fv) in [(0.2, 0.0), (-0.2, 0.0), (0.0, 0.12), (0.0, -0.12)] {
                let f =
                    Faults { egr_flow: fe, egr_flow_time: 2.0, vgt_flow: fv, vgt_flow_time: 2.0, ..Faults::default() };
                let tr = constant(alg, op, None, true, f);
                let pp = settled_p2p(&tr, 12.0, |s| s.u_egr);
                assert!(pp <= 3.0, "{alg:?} at {op:?}, fault ({fe}, {fv}): u_egr p2p {pp:.2} %");
            }
        }
    }
}

/// The fault estimates of the adaptive designs under ±20 % EGR and ±12 % VGT flow faults: the
/// mean of the faulty actuator's Δ̂ over the last 4 s of a 20 s run (fault from 2 s; the
/// envelope example's criterion) is within 5 % of the injected value. The slowest case is
/// 1000 rpm / 210 mg under +20 % EGR, where the EGR flow, and with it ‖Φ‖, is small and the
/// diagnosis's active test (docs/diagnosis.md#active-test) perturbs the estimate for 6 s:
/// 0.1875 with the regressor normalisation φ0 = 5 (fails), 0.1937 (CESTA_L2) / 0.1932
/// (ISM_ADAPTIVE) with φ0 = 4 (docs/controller.md#adaptation-normalisation). At 1500 rpm /
/// 130 mg a +20 % EGR over-flow was estimated as +0.055 while the leak estimator merely
/// suspected a leak (the estimate was frozen then).
#[test]
fn fault_estimates_within_5_percent() {
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        for op in [(1000.0, 50.0), (1000.0, 130.0), (1000.0, 210.0), (1500.0, 130.0), (2000.0, 50.0), (2000.0, 210.0)] {
            for (fe, fv) in [(0.2, 0.0), (-0.2, 0.0), (0.0, 0.12), (0.0, -0.12)] {
                let f =
                    Faults { egr_flow: fe, egr_flow_time: 2.0, vgt_flow: fv, vgt_flow_time: 2.0, ..Faults::default() };
                let tr = constant(alg, op, None, true, f);
                let (k, inj) = if fe != 0.0 { (0, fe) } else { (1, fv) };
                let last: Vec<f64> = tr.iter().filter(|s| s.t >= 16.0).map(|s| s.delta[k]).collect();
                let mean = last.iter().sum::<f64>() / last.len() as f64;
                assert!((mean - inj).abs() <= 0.05 * inj.abs(), "{alg:?} at {op:?}, fault ({fe}, {fv}): Δ̂ {mean:.4}");
            }
        }
    }
}

/// From plant starts far from the set-point: converged (x_egr within 0.01, λ_O within 0.05,
/// staying) within `limit` s, with a bumpless start and with the default start positions.
#[test]
fn converges_from_far_plant_starts() {
    for alg in ALGS {
        for op in OPS {
            for st in STARTS {
                for (bumpless, limit) in [(true, BUMPLESS_LIMIT), (false, DEFAULT_LIMIT)] {
                    let tr = constant(alg, op, Some(st), bumpless, Faults::default());
                    let c = convergence_time(&tr, 0.01, 0.05);
                    assert!(c <= limit, "{alg:?} at {op:?} from {st:?} (bumpless {bumpless}): {c:.2} s");
                }
            }
        }
    }
}

/// Off the grid, a low-load start with the VGT open and the EGR part open (1009 rpm / 54 mg from
/// (27.7, 67.5) %, the envelope example's `--random 200 --seed 31`): the air-priority hold must
/// last while the VGT closes, then the loop converges like the open-loop bound (1.96 s,
/// `examples/min_time.rs`). With the hold ended by its stall clock at 0.5 s, before the VGT had
/// closed, the EGR was open during the spin-up: 3.72 s (CESTA_L2), 4.21 s (VGSTA).
#[test]
fn converges_at_low_load_from_an_open_vgt() {
    for alg in ALGS {
        let tr = constant(alg, (1009.0, 54.1), Some((27.7, 67.5)), true, Faults::default());
        let c = convergence_time(&tr, 0.01, 0.05);
        assert!(c <= 2.5, "{alg:?}: {c:.2} s");
    }
}

/// The ISM laws from starts where the reaching error is large: at 2000 rpm / 210 mg from
/// (0, 100) % (the air priority not armed) and at 1082 rpm / 63 mg from (2.9, 24.9) % (VGT nearly
/// closed, too much air; the envelope example's `--random 200 --seed 31`). Without the start-up
/// conditional integration (docs/controller.md#anti-windup) the integral z_I = ∫Λ·s_o took the
/// whole reaching error and gave it back as an x_egr overshoot: ISM_ADAPTIVE 3.05 s and 5.03 s,
/// ISM 2.90 s and 4.72 s.
#[test]
fn ism_start_up_integral_does_not_overshoot() {
    for alg in [Algorithm::ISM, Algorithm::ISM_ADAPTIVE] {
        for (op, start) in [((2000.0, 210.0), (0.0, 100.0)), ((1081.6, 63.0), (2.908, 24.882))] {
            let tr = constant(alg, op, Some(start), true, Faults::default());
            let c = convergence_time(&tr, 0.01, 0.05);
            assert!(c <= 3.0, "{alg:?} at {op:?} from {start:?}: {c:.2} s");
        }
    }
}

/// A flow fault during the start-up transient (+11.9 % VGT over-flow at 2 s, ISM_ADAPTIVE at
/// 1111 rpm / 77 mg from (51.7, 55.0) %, `scripts/outside_eval.py --seed 3737` case 357): the
/// start-up transient ends within `air_max` even while the fault keeps the detection gate
/// closed. Ended by the gate alone, the ISM's conditional integral never carried the fault and the
/// loop locked with S_1 = +0.11, x_egr 0.135 (x^d 0.212), Δ̂_vgt = 0.
#[test]
fn start_up_fault_does_not_lock_the_ism_integral() {
    let faults = Faults { vgt_flow: 0.119, vgt_flow_time: 2.0, ..Faults::default() };
    let tr = constant(Algorithm::ISM_ADAPTIVE, (1110.8, 77.2), Some((51.7, 55.0)), true, faults);
    let c = convergence_time(&tr, 0.01, 0.05);
    assert!(c <= 12.0, "{c:.2} s");
    let d = tr.last().unwrap().delta[1];
    assert!((d - 0.119).abs() <= 0.05 * 0.119, "Δ̂_vgt {d:.4}");
}

/// Limits of [`converges_from_far_plant_starts`] [s]. Before the boost floor and the turbo-speed
/// correction (docs/controller.md#boost-floor) the worst cases on the envelope example's grid
/// were 4.87 s bumpless and 4.66 s from the default start (CESTA_L2 at 1000 rpm / 50 mg from
/// (0, 100) %); with the start-up air priority of session 6 3.96 s and 3.91 s (ISM_ADAPTIVE at
/// 1000 rpm / 90 mg), and on this test's points VGSTA at 1000 rpm / 50 mg from (0, 100) % took
/// 3.66 s bumpless; with its bumpless release (docs/controller.md#air-priority) the worst here is
/// 3.48 s (VGSTA at 1000 rpm / 210 mg); with the landing at the x_egr^d flow and the bumpless
/// hand-back (session 8) 3.05 s (ISM_ADAPTIVE at 2000 rpm / 210 mg, where the hold is not armed;
/// the armed cases ≤ 3.00 s), with the ISM's start-up conditional integration (session 10)
/// 3.00 s. The open-loop bound of `examples/min_time.rs` is 1.2–2.74 s
/// (docs/controller.md#convergence-bound).
const BUMPLESS_LIMIT: f64 = 3.1;
const DEFAULT_LIMIT: f64 = 3.1;

/// 300 s of the seeded fast cycle with the smoke limit: λ_O ≥ 1.2 at all times, no false alarm
/// with and without sensor noise. Without the limit the same cycle goes below 1.0 (the test can
/// fail).
#[test]
fn fast_cycle_smoke_limit_and_no_false_alarm() {
    let cyc = FastCycle::new(2024, 300.0, (1500.0, 120.0));
    for alg in ALGS {
        let p = Params { algorithm: alg, ..Params::default() };
        for noise in [None, Some(Noise::realistic(7))] {
            let cfg =
                RunConfig { drive: Drive::Fast(cyc.clone()), noise, smoke_limit: true, ..RunConfig::thesis(300.0) };
            let tr = run_cfg(&p, &cfg).unwrap();
            let lmin = tr.iter().fold(f64::INFINITY, |a, s| a.min(s.lambda));
            assert!(lmin >= 1.2, "{alg:?} noise {}: λ_O min {lmin}", noise.is_some());
            let fa = flagged_time(&tr, p.sample_period);
            assert_eq!(fa, [0.0; 3], "{alg:?} noise {}: flagged {fa:?} s", noise.is_some());
        }
        let cfg = RunConfig { drive: Drive::Fast(cyc.clone()), ..RunConfig::thesis(300.0) };
        let tr = run_cfg(&p, &cfg).unwrap();
        assert!(tr.iter().any(|s| s.lambda < 1.0), "{alg:?}: the cycle does not need the limit");
    }
}

/// The smoke limit at the hardest steps the envelope allows: from each corner of the envelope
/// (1000/2000 rpm × 50/210 mg) to each other corner and back, with sensor noise, and on seeded
/// cycles of steps between random corners every 1–3 s, λ_O ≥ 1.2 at every sample. Before the
/// limit predicted the coming sample (`ftc::smoke`), λ_O fell to 1.193 one sample after the step
/// from 1000 rpm / 50 mg to 2000 rpm / 210 mg; before it used p_im without the ambient clamp, to
/// 1.1965 (PI, cycle seed 0) after a step to 2000 rpm / 210 mg from a fully open VGT, where
/// p_im falls below ambient.
#[test]
fn smoke_limit_holds_at_corner_steps() {
    let corners = [(1000.0, 50.0), (1000.0, 210.0), (2000.0, 50.0), (2000.0, 210.0)];
    for alg in [Algorithm::PI, Algorithm::ISM_ADAPTIVE] {
        let p = Params { algorithm: alg, ..Params::default() };
        for seed in 0..3u64 {
            let mut r = ftc_design::sim::Rng::new(seed);
            let mut segments = vec![Segment { t0: 0.0, from: corners[0], to: corners[0], ramp: 0.0 }];
            let (mut t, mut cur) = (5.0, corners[0]);
            while t < 60.0 {
                let mut to = cur;
                while to == cur {
                    to = corners[(r.uniform() * 4.0) as usize % 4];
                }
                segments.push(Segment { t0: t, from: cur, to, ramp: 0.0 });
                cur = to;
                t += r.range(1.0, 3.0);
            }
            let cfg =
                RunConfig { drive: Drive::Fast(FastCycle { segments }), smoke_limit: true, ..RunConfig::thesis(60.0) };
            let tr = run_cfg(&p, &cfg).unwrap();
            let worst = tr.iter().min_by(|x, y| x.lambda.total_cmp(&y.lambda)).unwrap();
            assert!(worst.lambda >= 1.2, "{alg:?} corner cycle {seed}: λ_O {} at {} s", worst.lambda, worst.t);
        }
    }
    let corners = [(1000.0, 50.0), (1000.0, 210.0), (2000.0, 50.0), (2000.0, 210.0)];
    for alg in [Algorithm::STA, Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE, Algorithm::PI] {
        let p = Params { algorithm: alg, ..Params::default() };
        for (i, &a) in corners.iter().enumerate() {
            for &b in &corners[i + 1..] {
                let segments = vec![
                    Segment { t0: 0.0, from: a, to: a, ramp: 0.0 },
                    Segment { t0: 6.0, from: a, to: b, ramp: 0.0 },
                    Segment { t0: 9.0, from: b, to: a, ramp: 0.0 },
                ];
                let cfg = RunConfig {
                    drive: Drive::Fast(FastCycle { segments }),
                    noise: Some(Noise::realistic(3)),
                    smoke_limit: true,
                    ..RunConfig::thesis(12.0)
                };
                let tr = run_cfg(&p, &cfg).unwrap();
                let worst = tr.iter().min_by(|x, y| x.lambda.total_cmp(&y.lambda)).unwrap();
                assert!(worst.lambda >= 1.2, "{alg:?} {a:?} <-> {b:?}: λ_O {} at {} s", worst.lambda, worst.t);
            }
        }
    }
}

/// Means of Δ̂ (EGR, VGT) and of the leak estimate over `[a, b)` [s].
fn window_means(tr: &[Sample], a: f64, b: f64) -> [f64; 3] {
    let w: Vec<&Sample> = tr.iter().filter(|s| s.t >= a && s.t < b).collect();
    let n = w.len().max(1) as f64;
    [
        w.iter().map(|s| s.delta[0]).sum::<f64>() / n,
        w.iter().map(|s| s.delta[1]).sum::<f64>() / n,
        w.iter().map(|s| s.leak).sum::<f64>() / n,
    ]
}

/// Drift of the estimates over 300 s without fault: the change of the window means of Δ̂ and
/// L̂ between [60, 120) s and [240, 300) s, and the largest |Δ̂| and L̂ after 60 s.
fn drift(tr: &[Sample]) -> ([f64; 3], [f64; 3]) {
    let (m1, m2) = (window_means(tr, 60.0, 120.0), window_means(tr, 240.0, 300.0));
    let mut peak = [0.0f64; 3];
    for s in tr.iter().filter(|s| s.t >= 60.0) {
        peak[0] = peak[0].max(s.delta[0].abs());
        peak[1] = peak[1].max(s.delta[1].abs());
        peak[2] = peak[2].max(s.leak);
    }
    ([(m2[0] - m1[0]).abs(), (m2[1] - m1[1]).abs(), (m2[2] - m1[2]).abs()], peak)
}

/// Issue 9 item 3 (drift part): without a fault, over 300 s at constant operating points and on
/// the seeded fast cycle, both with the sensor noise, the estimates Δ̂ and L̂ are
/// stationary: their window means change by at most `DRIFT_MAX` between the second and the last
/// minute; Δ̂ stays below half the detection thresholds at the constant points, L̂ below half
/// the leak threshold on every drive. A +5 % EGR flow fault switched on at 150 s fails the test (checked in the last case).
#[test]
fn estimates_do_not_drift_over_300_s_without_fault() {
    let cyc = FastCycle::new(2024, 300.0, (1500.0, 120.0));
    let drives = [
        Drive::Constant(1000.0, 50.0),
        Drive::Constant(1500.0, 130.0),
        Drive::Constant(2000.0, 210.0),
        Drive::Fast(cyc),
    ];
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        let p = Params { algorithm: alg, ..Params::default() };
        for (k, drive) in drives.iter().enumerate() {
            let cfg = RunConfig {
                drive: drive.clone(),
                noise: Some(Noise::realistic(11 + k as u64)),
                smoke_limit: true,
                ..RunConfig::thesis(300.0)
            };
            let (d, peak) = drift(&run_cfg(&p, &cfg).unwrap());
            eprintln!("{alg:?} drive {k}: drift {d:.4?}, peak {peak:.4?}");
            assert!(d[0] <= DRIFT_MAX && d[1] <= DRIFT_MAX, "{alg:?} drive {k}: Δ̂ drift {d:?}");
            assert!(d[2] <= LEAK_DRIFT_MAX, "{alg:?} drive {k}: leak estimate drift {} kg/s", d[2]);
            // Constant points: the estimates stay small. On the fast cycle Δ̂ spikes in the
            // set-point transients (|Δ̂_egr| up to ≈ 0.1, inside the detection gate); only its
            // drift is checked there.
            if matches!(drive, Drive::Constant(..)) {
                assert!(
                    peak[0] < 0.5 * p.fdi_threshold[0] && peak[1] < 0.5 * p.fdi_threshold[1],
                    "{alg:?} {k}: {peak:?}"
                );
            }
            assert!(peak[2] < 0.5 * p.leak_threshold, "{alg:?} drive {k}: leak estimate {}", peak[2]);
        }
        // The same check sees a small fault that appears in the middle of the run.
        let faults = Faults { egr_flow: 0.05, egr_flow_time: 150.0, ..Faults::default() };
        let cfg = RunConfig {
            drive: drives[1].clone(),
            noise: Some(Noise::realistic(3)),
            faults,
            ..RunConfig::thesis(300.0)
        };
        let (d, _) = drift(&run_cfg(&p, &cfg).unwrap());
        assert!(d[0] > DRIFT_MAX, "{alg:?}: a +5 % fault at 150 s moves Δ̂ by only {}", d[0]);
    }
}

/// Largest change of the window mean of Δ̂ over 300 s without fault [-].
const DRIFT_MAX: f64 = 0.01;
/// Largest change of the window mean of the leak estimate [kg/s].
const LEAK_DRIFT_MAX: f64 = 0.002;

/// With the default start positions and the plant started elsewhere (no bumpless start), no
/// fault flag is raised: the actuators travel from the plant's positions to the first commands
/// while the controller's replicas assume the commands (the diagnosis latched an EGR fault at
/// 0.9 s at 28 of 112 envelope points for CESTA_L2 before its start-up settle).
#[test]
fn no_false_alarm_from_a_default_start_away_from_the_plant() {
    for alg in [Algorithm::CESTA_L2, Algorithm::PI] {
        for op in [(1250.0, 130.0), (1500.0, 90.0), (1750.0, 130.0), (2000.0, 50.0)] {
            for start in [STARTS[0], STARTS[1], STARTS[2]] {
                let tr = constant(alg, op, Some(start), false, Faults::default());
                assert_eq!(flagged_time(&tr, 0.01), [0.0; 3], "{alg:?} at {op:?} from {start:?}: false alarm");
            }
        }
    }
}

/// The worst settled response of `alg` at constant operating points with the sensor
/// noise: (u_egr p2p after removing a straight line over the last 8 s [%], true
/// |x_egr − x_egr^d| and |λ_O − λ_O^d| over that window, convergence time [s]), with the
/// law-path observer (`obs_sigma` at the noise's σ) or without (`obs_sigma` = 0).
fn noisy_worst(alg: Algorithm, op: (f64, f64), start: Option<(f64, f64)>, observer: bool, seed: u64) -> [f64; 4] {
    let obs_sigma = if observer { Noise::realistic(0).sigma } else { [0.0; 3] };
    let p = Params { algorithm: alg, obs_sigma, ..Params::default() };
    let cfg = RunConfig {
        drive: Drive::Constant(op.0, op.1),
        plant_start: start,
        noise: Some(Noise::realistic(seed)),
        ..RunConfig::thesis(20.0)
    };
    let tr = run_cfg(&p, &cfg).unwrap();
    let late = tr.iter().filter(|s| s.t >= 12.0 - 1e-9);
    let (x, l) = late
        .fold((0.0f64, 0.0f64), |(x, l), s| (x.max((s.x_egr - s.x_ref).abs()), l.max((s.lambda - s.lambda_ref).abs())));
    [settled_p2p(&tr, 12.0, |s| s.u_egr), x, l, convergence_time(&tr, 0.01, 0.05)]
}

/// Issue 9 with the sensor noise and the law-path observer
/// (docs/controller.md#law-path-observer): at the envelope's corners and centre, from the
/// set-point positions and from a far start, the settled u_egr moves by at most 6 %
/// peak-to-peak, the true x_egr stays within 0.01 and λ_O within 0.05 of their set-points over
/// the last 8 s, and the run converges within 5 s. Without the observer (the noise straight in
/// the law) the same runs at 1000 rpm / 50 mg move u_egr by 15–18 % and x_egr by 0.02–0.026 and
/// converge only after 19 s (checked in the last part, so the test can fail).
#[test]
fn noise_is_kept_out_of_the_commands_by_the_law_path_observer() {
    let mut seed = 900;
    for alg in ALGS {
        for op in OPS {
            for start in [None, Some(STARTS[2])] {
                seed += 1;
                let [pp, x, l, c] = noisy_worst(alg, op, start, true, seed);
                let what = format!("{alg:?} at {op:?} from {start:?}");
                assert!(pp <= 6.0, "{what}: u_egr p2p {pp:.2} %");
                assert!(x <= 0.01 && l <= 0.05, "{what}: x_egr deviation {x:.4}, λ_O {l:.3}");
                assert!(c <= 5.0, "{what}: converged after {c:.2} s");
            }
        }
    }
    for alg in ALGS {
        let [pp, x, _, _] = noisy_worst(alg, (1000.0, 50.0), None, false, 7);
        assert!(pp > 6.0 && x > 0.01, "{alg:?} without the observer: p2p {pp:.2} %, x_egr deviation {x:.4}");
    }
}
