//! Open-loop tests of the diagnosis on the full plant ([`airpath::Plant`]): the commands are
//! given (steps after the onset supply the excitation the parametric tests need), the
//! diagnoser sees the plant's outputs and the commands, as in the controller.

use super::*;
use crate::fdi::EgrReplica;
use airpath::{Faults, Inputs, Plant};

struct Run {
    classes: Vec<(f64, Class)>,
    last: DiagOut,
    max_r: [f64; N_RES],
    /// Time of the first residual alarm (∞: none).
    first_alarm: f64,
}

/// Runs the plant at 1500 rpm / 120 mg with EGR/VGT commands `cmd(t)` for `dur` s with `faults`.
fn run(faults: Faults, dur: f64, cmd: impl Fn(f64) -> (f64, f64)) -> Run {
    run_at((1500.0, 120.0), 0.0, 0, faults, dur, cmd)
}

/// [`run`] at the point `(n_e, u_δ)`, with white noise of standard deviation `sigma_pim` [Pa]
/// (uniform, from `test_rng::Rng::seeded(seed)`) on the p_im the diagnoser sees.
fn run_at(
    (n_e, u_delta): (f64, f64),
    sigma_pim: f64,
    seed: u64,
    faults: Faults,
    dur: f64,
    cmd: impl Fn(f64) -> (f64, f64),
) -> Run {
    let h = 0.01;
    let mut rng = crate::test_rng::Rng::seeded(seed);
    // Uniform on [-√3 σ, √3 σ]: standard deviation σ.
    let mut noise = move || (rng.uniform() * 2.0 - 1.0) * 3f64.sqrt() * sigma_pim;
    let mut plant = Plant::new();
    plant.faults = faults;
    let (e0, v0) = cmd(0.0);
    plant.inputs = Inputs { n_e, u_delta, u_egr: e0, u_vgt: v0 };
    plant.initialize(0.0).unwrap();
    let pp = plant.active_params().clone();
    let consts = ModelConsts::new(&pp);
    let mut d = Diagnoser::new(&pp, v0, h).unwrap();
    let mut egr = EgrReplica::new(&pp, e0, h).unwrap();
    let tune = Tuning::default();
    let mut classes = vec![];
    let mut max_r = [0.0f64; N_RES];
    let mut first_alarm = f64::INFINITY;
    let n = (dur / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        let s = plant.outputs();
        let (ue, uv) = cmd(t);
        let op = Operating {
            n_e,
            u_delta,
            p_im: s.p_im + noise(),
            p_em: s.p_em,
            W_c: s.W_c,
            omega_t: s.omega_t,
            T_em: s.T_em,
        };
        let o = *d.update(&pp, &consts, &op, egr.position(), uv, &tune, h);
        egr.step(ue, h);
        if o.alarm.iter().any(|a| *a) {
            first_alarm = first_alarm.min(t);
        }
        if t > 1.0 {
            for (m, r) in max_r.iter_mut().zip(o.r) {
                *m = m.max(r.abs());
            }
        }
        if classes.last().is_none_or(|c: &(f64, Class)| c.1 != o.class) {
            classes.push((t, o.class));
        }
        plant.set_inputs(Inputs { n_e, u_delta, u_egr: ue, u_vgt: uv });
        plant.do_step(h).unwrap();
    }
    d.check(&pp, h, &tune).unwrap();
    Run { classes, last: d.out, max_r, first_alarm }
}

/// Command steps at 8 s and 10 s (after the onsets at 5 s).
fn moving(t: f64) -> (f64, f64) {
    let e = if t < 8.0 {
        30.0
    } else if t < 10.0 {
        20.0
    } else {
        38.0
    };
    let v = if t < 8.0 {
        40.0
    } else if t < 10.0 {
        50.0
    } else {
        35.0
    };
    (e, v)
}

#[test]
fn no_fault_no_alarm_and_small_residuals() {
    let r = run(Faults::default(), 14.0, moving);
    assert_eq!(r.classes, vec![(0.0, Class::NONE)], "{:?}", r.classes);
    for i in 0..N_RES {
        assert!(r.max_r[i] < 0.5 * Tuning::default().drift[i], "{}: {:?}", residuals::NAMES[i], r.max_r);
    }
}

#[test]
fn sensor_biases_are_isolated_and_estimated() {
    for (f, class, b) in [
        (Faults { p_im_bias: 6000.0, p_im_bias_time: 5.0, ..Faults::default() }, Class::SENSOR_P_IM, 6000.0),
        (Faults { p_im_bias: -6000.0, p_im_bias_time: 5.0, ..Faults::default() }, Class::SENSOR_P_IM, -6000.0),
        (Faults { p_em_bias: 8000.0, p_em_bias_time: 5.0, ..Faults::default() }, Class::SENSOR_P_EM, 8000.0),
        (Faults { W_c_bias: 0.01, W_c_bias_time: 5.0, ..Faults::default() }, Class::SENSOR_W_C, 0.01),
        (Faults { W_c_bias: -0.01, W_c_bias_time: 5.0, ..Faults::default() }, Class::SENSOR_W_C, -0.01),
    ] {
        let r = run(f, 12.0, moving);
        // Only UNKNOWN on the way; isolated within 3 s of the onset and kept.
        assert!(r.classes.iter().all(|c| [Class::NONE, Class::UNKNOWN, class].contains(&c.1)), "{:?}", r.classes);
        let first = r.classes.iter().find(|c| c.1 == class).copied();
        assert!(matches!(first, Some((t, _)) if t < 8.0), "{class:?}: {:?}", r.classes);
        assert_eq!(r.last.class, class);
        assert!((r.last.sensor_bias_hat - b).abs() < 0.1 * b.abs(), "{class:?}: {} vs {b}", r.last.sensor_bias_hat);
    }
}

/// At 1000 rpm / 50 mg p_im is near ambient, where the compressor map is steep in p_im: its
/// noise (500 Pa, the noise level of the benchmark) makes r_comp noisy, r_vgt (W_t from the
/// manifold balances, whose pressure differences telescope in the mean) not. The W_c bias
/// estimate must not inherit the p_im noise.
#[test]
fn w_c_bias_estimate_is_not_hurt_by_p_im_noise() {
    let mut worst = 0.0f64;
    for seed in 1..=4 {
        for b in [0.01, -0.01] {
            let f = Faults { W_c_bias: b, W_c_bias_time: 5.0, ..Faults::default() };
            let r = run_at((1000.0, 50.0), 500.0, seed, f, 16.0, moving);
            assert_eq!(r.last.class, Class::SENSOR_W_C, "seed {seed}, {b}: {:?}", r.classes);
            worst = worst.max((r.last.sensor_bias_hat / b - 1.0).abs());
        }
    }
    assert!(worst < 0.01, "worst relative error {worst}");
}

#[test]
fn egr_path_faults_are_told_apart_once_the_valve_moves() {
    for (f, class) in [
        (Faults { egr_flow: 0.2, egr_flow_time: 5.0, ..Faults::default() }, Class::EGR_FLOW),
        (Faults { egr_flow: -0.2, egr_flow_time: 5.0, ..Faults::default() }, Class::EGR_FLOW),
        (Faults { egr_leak: 0.02, egr_leak_time: 5.0, ..Faults::default() }, Class::EGR_LEAK),
        (Faults { egr_stuck_time: 5.0, ..Faults::default() }, Class::EGR_STUCK),
    ] {
        let r = run(f.clone(), 13.0, moving);
        assert_eq!(r.last.class, class, "{:?}", r.classes);
        // Nothing else than UNKNOWN on the way.
        assert!(r.classes.iter().all(|c| [Class::NONE, Class::UNKNOWN, class].contains(&c.1)), "{:?}", r.classes);
        match class {
            Class::EGR_FLOW => {
                assert!((r.last.delta_egr - f.egr_flow).abs() < 0.05 * f.egr_flow.abs(), "{}", r.last.delta_egr)
            }
            Class::EGR_LEAK => assert!((r.last.leak - f.egr_leak).abs() < 0.1 * f.egr_leak, "{}", r.last.leak),
            _ => assert!((r.last.egr_stuck_pos - 30.0).abs() < 2.0, "{}", r.last.egr_stuck_pos),
        }
    }
}

#[test]
fn vgt_path_faults_are_told_apart_once_the_vgt_moves() {
    for (f, class) in [
        (Faults { vgt_flow: 0.12, vgt_flow_time: 5.0, ..Faults::default() }, Class::VGT_FLOW),
        (Faults { vgt_flow: -0.12, vgt_flow_time: 5.0, ..Faults::default() }, Class::VGT_FLOW),
        (Faults { vgt_stuck_time: 5.0, ..Faults::default() }, Class::VGT_STUCK),
    ] {
        let r = run(f.clone(), 13.0, moving);
        assert_eq!(r.last.class, class, "{:?}", r.classes);
        assert!(r.classes.iter().all(|c| [Class::NONE, Class::UNKNOWN, class].contains(&c.1)), "{:?}", r.classes);
        if class == Class::VGT_FLOW {
            assert!((r.last.delta_vgt - f.vgt_flow).abs() < 0.05 * f.vgt_flow.abs(), "{}", r.last.delta_vgt);
        } else {
            assert!((r.last.vgt_stuck_pos - 40.0).abs() < 2.0, "{}", r.last.vgt_stuck_pos);
        }
    }
}

/// What the analysis says cannot be isolated is not guessed: an EGR flow fault or a leak at a
/// constant valve position is UNKNOWN; a valve stuck where it is commanded is not detectable.
#[test]
fn non_isolable_cases_are_reported_honestly() {
    let hold = |_t: f64| (30.0, 40.0);
    for f in [
        Faults { egr_flow: 0.2, egr_flow_time: 5.0, ..Faults::default() },
        Faults { egr_leak: 0.02, egr_leak_time: 5.0, ..Faults::default() },
        Faults { vgt_flow: 0.12, vgt_flow_time: 5.0, ..Faults::default() },
    ] {
        let r = run(f, 10.0, hold);
        assert_eq!(r.last.class, Class::UNKNOWN, "{:?}", r.classes);
    }
    let r = run(Faults { egr_stuck_time: 5.0, vgt_stuck_time: 5.0, ..Faults::default() }, 10.0, hold);
    assert_eq!(r.classes, vec![(0.0, Class::NONE)]);
}

/// A restored state whose latched classes do not fit their slots is refused (a VGT class on the
/// EGR path, an EGR class as the sensor fault); the states the runs above end in pass.
#[test]
fn restored_classes_must_fit_their_slots() {
    let pp = airpath::Params::default();
    let h = 0.01;
    let tune = Tuning::default();
    let d = Diagnoser::new(&pp, 40.0, h).unwrap();
    d.check(&pp, h, &tune).unwrap();
    let mut bad = d.clone();
    bad.path[0] = Class::VGT_STUCK;
    bad.out.path = bad.path;
    assert!(bad.check(&pp, h, &tune).is_err());
    let mut bad = d.clone();
    bad.sensor = Class::EGR_FLOW;
    assert!(bad.check(&pp, h, &tune).is_err());
    let mut bad = d.clone();
    bad.out.class = Class::SENSOR_W_C;
    assert!(bad.check(&pp, h, &tune).is_err());
    let mut bad = d.clone();
    bad.paths[0].filt[1] = 1e200;
    assert!(bad.check(&pp, h, &tune).is_err(), "a restored fit filter far outside the physical range");
    let mut ok = d.clone();
    ok.path[1] = Class::VGT_STUCK;
    ok.out.path = ok.path;
    ok.check(&pp, h, &tune).unwrap();
}

/// Detection is the first residual alarm: the diagnosis leaves NONE (as UNKNOWN) at that sample,
/// not only once the structural candidates have been stable for `confirm` (which delayed every
/// detection by 0.6 s).
#[test]
fn detection_is_reported_at_the_first_alarm() {
    for f in [
        Faults { egr_flow: 0.2, egr_flow_time: 5.0, ..Faults::default() },
        Faults { vgt_flow: 0.12, vgt_flow_time: 5.0, ..Faults::default() },
        Faults { W_c_bias: 0.01, W_c_bias_time: 5.0, ..Faults::default() },
    ] {
        let r = run(f, 8.0, moving);
        assert!(r.first_alarm.is_finite() && r.first_alarm > 5.0, "{}", r.first_alarm);
        let det = r.classes.iter().find(|c| c.1 != Class::NONE).map(|c| c.0);
        assert_eq!(det, Some(r.first_alarm), "{:?}", r.classes);
        assert_eq!(r.classes[1].1, Class::UNKNOWN, "{:?}", r.classes);
    }
}
