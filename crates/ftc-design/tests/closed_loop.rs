//! Closed-loop acceptance on the full airpath plant (docs/controller.md#acceptance-criteria, Ts = 10 ms, the
//! drive profile and scenarios of §4), with the default (recommended) design: CESTA_L2 with a
//! boundary layer, and ISM_ADAPTIVE. Each 180 s run takes ≈ 0.2 s in release.

use ftc::{Algorithm, Params};
use ftc_design::sim::{Metrics, metrics, run, scenarios};

fn go(alg: Algorithm, scen: &str) -> Metrics {
    let sc = scenarios().into_iter().find(|s| s.name == scen).unwrap();
    let p = Params { algorithm: alg, ..Params::default() };
    let tr = run(&p, &sc, 180.0).unwrap();
    metrics(&tr, &sc, p.sample_period)
}

#[test]
fn f0_no_fault() {
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        let m = go(alg, "F0");
        eprintln!("{alg:?} F0 {m:?}");
        assert!(m.s1_rms <= 1.5 && m.s1_max <= 15.0, "{alg:?} S1 {} / {}", m.s1_rms, m.s1_max);
        assert!(m.s2_rms <= 1.0 && m.s2_max <= 6.0, "{alg:?} S2 {} / {}", m.s2_rms, m.s2_max);
        assert!(m.s1_ss <= 0.6 && m.s2_ss <= 0.6, "{alg:?} ss {} / {}", m.s1_ss, m.s2_ss);
        assert!(m.lambda_rms <= 0.03 && m.x_rms <= 1.0);
        assert!(m.tv[0] <= 25.0 && m.tv[1] <= 5.0, "{alg:?} TV {:?}", m.tv);
        assert!(m.hf[0] <= 0.7 && m.hf[1] <= 0.15, "{alg:?} HF {:?}", m.hf);
        assert_eq!(m.false_alarm, [0.0, 0.0, 0.0], "{alg:?} false alarms");
        assert!(m.delta_absmax[0] <= 0.04 && m.delta_absmax[1] <= 0.04, "{alg:?} |Δ̂| {:?}", m.delta_absmax);
    }
}

#[test]
fn f1_f3_estimated_within_20_percent_and_detected() {
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        for (scen, d) in [("F1", 0.10), ("F3", 0.15)] {
            let m = go(alg, scen);
            assert!(m.s1_rms <= 2.0 && m.s2_rms <= 1.5, "{alg:?} {scen}: {m:?}");
            assert!((m.delta_mean[0] - d).abs() <= 0.2 * d, "{alg:?} {scen}: Δ̂ {}", m.delta_mean[0]);
            assert!(m.delay[0] <= 3.0, "{alg:?} {scen}: delay {}", m.delay[0]);
            assert_eq!(m.false_alarm, [0.0, 0.0, 0.0], "{alg:?} {scen}");
        }
    }
}

#[test]
fn f2_vgt_estimated_and_no_deadlock() {
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        let m = go(alg, "F2");
        assert!(m.s1_rms <= 2.5 && m.s2_rms <= 2.5, "{alg:?} F2: {m:?}");
        assert!((m.delta_mean[1] - 0.10).abs() <= 0.02, "{alg:?} F2 Δ̂_vgt {}", m.delta_mean[1]);
        assert!((m.delta_mean[0] + 0.20).abs() <= 0.04, "{alg:?} F2 Δ̂_egr {}", m.delta_mean[0]);
        assert!(m.delay[1] <= 5.0);
        assert!(m.sat[0] < 30.0 && m.sat[1] < 10.0, "{alg:?} saturation {:?}", m.sat);
    }
}

/// F2's VGT flow fault (+10 % at 120 s, together with a set-point step) is flagged within 3 s by
/// every algorithm, also the non-adaptive ones, which rely on the diagnosis's isolation of the
/// VGT path. VGSTA moves its VGT so little after the onset that the flow-gain and stuck models of
/// the VGT path were not told apart until the next set-point step: 20.47 s without the VGT active
/// test (docs/diagnosis.md#active-test), 1.61 s with it (STA, CESTA, CESTA_L2, ISM,
/// ISM_ADAPTIVE 1.04 s, PI 1.02 s).
#[test]
fn f2_vgt_fault_flagged_within_3_s_by_every_algorithm() {
    for alg in Algorithm::ALL {
        let m = go(alg, "F2");
        assert!(m.delay[1] <= 3.0, "{alg:?} F2: VGT detection delay {} s", m.delay[1]);
    }
}

#[test]
fn f4_leak_is_flagged_as_a_leak() {
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE, Algorithm::STA] {
        let m = go(alg, "F4");
        assert!(m.s2_rms <= 5.0, "{alg:?} F4 S2 {}", m.s2_rms);
        assert!(m.lambda_min >= 1.2, "{alg:?} F4 λ min {}", m.lambda_min);
        assert!(m.delay[2] <= 5.0, "{alg:?}: leak delay {}", m.delay[2]);
        assert_eq!(m.false_alarm, [0.0, 0.0, 0.0], "{alg:?}: EGR/VGT flags under the leak");
    }
    // The estimate, the flag and the multiplicative estimate after the onset.
    let sc = scenarios().into_iter().find(|s| s.name == "F4").unwrap();
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        let tr = run(&Params { algorithm: alg, ..Params::default() }, &sc, 180.0).unwrap();
        let after: Vec<_> = tr.iter().filter(|s| s.t > 25.0).collect();
        let flagged = after.iter().filter(|s| s.flags[2]).count() as f64 / after.len() as f64;
        assert!(flagged > 0.9, "{alg:?}: flagged {flagged}");
        let l: Vec<f64> = tr.iter().filter(|s| s.t > 30.0).map(|s| s.leak).collect();
        let mean = l.iter().sum::<f64>() / l.len() as f64;
        assert!((mean - 0.065).abs() <= 0.2 * 0.065, "{alg:?}: leak estimate {mean}");
        let dmax = after.iter().fold(0.0f64, |a, s| a.max(s.delta[0].abs()));
        assert!(dmax < 0.5, "{alg:?}: |Δ̂_egr| {dmax} under the leak");
    }
}

#[test]
fn adaptive_designs_chatter_no_more_than_sta() {
    let tv = |alg| go(alg, "F1").tv[0];
    let sta = tv(Algorithm::STA);
    for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        assert!(tv(alg) <= sta, "{alg:?}: TV {} > STA {sta}", tv(alg));
    }
}

#[test]
fn every_algorithm_runs_every_scenario() {
    for alg in Algorithm::ALL {
        for sc in scenarios() {
            let p = Params { algorithm: alg, ..Params::default() };
            let tr = run(&p, &sc, 180.0).unwrap_or_else(|e| panic!("{alg:?} {}: {e}", sc.name));
            let m = metrics(&tr, &sc, p.sample_period);
            // No wind-up / dead-lock: the actuators are not saturated most of the time and the
            // last segment is tracked again.
            assert!(m.sat[0] < 45.0 && m.sat[1] < 20.0, "{alg:?} {}: saturation {:?}", sc.name, m.sat);
            let tail: Vec<f64> = tr.iter().filter(|s| s.t >= 170.0).map(|s| s.S2.abs()).collect();
            let worst = tail.iter().cloned().fold(0.0, f64::max);
            assert!(worst < 0.05, "{alg:?} {}: |S2| {worst} at the end", sc.name);
        }
    }
}

/// Under the leak alone (F4) the EGR flow estimate of every adaptive design stays near zero once
/// the leak is confirmed: Δ̂_egr holds while the leak is flagged
/// (docs/controller.md#adaptive-fault-estimation). Before, Δ̂_egr re-absorbed the leak
/// estimate's error after the confirmation reset (max |Δ̂_egr| after 30 s: CESTA 0.14,
/// CESTA_L2 0.22, ISM_ADAPTIVE 0.25).
#[test]
fn f4_egr_estimate_holds_under_a_confirmed_leak() {
    let sc = scenarios().into_iter().find(|s| s.name == "F4").unwrap();
    for alg in [Algorithm::CESTA, Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        let tr = run(&Params { algorithm: alg, ..Params::default() }, &sc, 180.0).unwrap();
        let dmax = tr.iter().filter(|s| s.t >= 30.0).fold(0.0f64, |a, s| a.max(s.delta[0].abs()));
        assert!(dmax <= 0.05, "{alg:?}: |Δ̂_egr| {dmax} under the leak");
    }
}

/// The active schemes' commands vary no more than the plain STA's (total variation per second,
/// both actuators) in the scenarios where this holds: F2 and F4. In F0, F1 and F3 u_vgt is
/// still above STA's (docs/controller.md#total-variation-against-sta); before the EGR estimate
/// held under a confirmed leak, CESTA's u_egr in F4 was 4.33 %/s against STA's 3.72 %/s.
#[test]
fn active_schemes_vary_no_more_than_sta_in_f2_and_f4() {
    for scen in ["F2", "F4"] {
        let sta = go(Algorithm::STA, scen).tv;
        for alg in [Algorithm::CESTA, Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
            let tv = go(alg, scen).tv;
            assert!(tv[0] <= sta[0] && tv[1] <= sta[1], "{alg:?} {scen}: TV {tv:?} > STA {sta:?}");
        }
    }
}

/// F4 with the law-path observer's settings of the noise (docs/controller.md#law-path-observer).
/// The run has no sensor noise, so the observer measures none and passes the measurements
/// through. With the fixed gains of session 8 it filtered noise-free data too, and before Δ̂_vgt
/// held under a confirmed leak ISM_ADAPTIVE's u_vgt varied 0.678 %/s against STA's 0.667 %/s
/// (docs/controller.md#law-path-observer-and-the-diagnosis).
#[test]
fn active_schemes_vary_no_more_than_sta_in_f4_with_the_observer() {
    let sc = scenarios().into_iter().find(|s| s.name == "F4").unwrap();
    let tv = |alg: Algorithm| {
        let p = Params {
            algorithm: alg,
            obs_sigma: [500.0, 1000.0, 0.002],
            obs_accel: [3e3, 1e5, 0.1],
            ..Params::default()
        };
        metrics(&run(&p, &sc, 180.0).unwrap(), &sc, p.sample_period).tv
    };
    let sta = tv(Algorithm::STA);
    for alg in [Algorithm::CESTA, Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
        let t = tv(alg);
        assert!(t[0] <= sta[0] && t[1] <= sta[1], "{alg:?} F4: TV {t:?} > STA {sta:?}");
    }
}

/// Without sensor noise the law-path observer measures none and passes the measurements through:
/// the thesis runs with the observer on by default move the commands as those without it
/// (`obs_sigma` = 0). The noise estimate holds after the onset of a set-point gate and leaves
/// out increments beyond its gate, so that the one-sample model-error jumps at the steps are
/// not read as noise (commands within 0.01 % of those without the observer) (docs/controller.md#law-path-observer). Before, it read them as noise and
/// filtered for seconds after the steps: CESTA_L2's F0 u_vgt TV was 1.424 against 1.359 %/s
/// without the observer, ISM_ADAPTIVE's 1.462 against 1.336 (STA 1.346).
#[test]
fn the_observer_passes_noise_free_thesis_runs_through() {
    for scen in ["F0", "F1", "F3"] {
        let sc = scenarios().into_iter().find(|s| s.name == scen).unwrap();
        for alg in [Algorithm::CESTA_L2, Algorithm::ISM_ADAPTIVE] {
            let on = run(&Params { algorithm: alg, ..Params::default() }, &sc, 180.0).unwrap();
            let off = Params { algorithm: alg, obs_sigma: [0.0; 3], ..Params::default() };
            let off = run(&off, &sc, 180.0).unwrap();
            let dev = on
                .iter()
                .zip(&off)
                .fold(0.0f64, |m, (a, b)| m.max((a.u_egr - b.u_egr).abs()).max((a.u_vgt - b.u_vgt).abs()));
            let (m_on, m_off) = (metrics(&on, &sc, 0.01).tv, metrics(&off, &sc, 0.01).tv);
            assert!(dev <= 0.01, "{alg:?} {scen}: commands differ by up to {dev} % from those without the observer");
            for c in 0..2 {
                assert!((m_on[c] - m_off[c]).abs() <= 0.005, "{alg:?} {scen}: TV {m_on:?} against {m_off:?} off");
            }
        }
    }
}
