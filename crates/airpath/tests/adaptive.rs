//! Accuracy and robustness of the ADAPTIVE solver (ROS34PW2, cylinder loop converged) at its
//! default tolerance rel_tol = 1e-6, against RK4 with h_max = 0.1 ms (whose Simulink memory
//! lag is O(h), about 1e-6 here): steady states within 1e-6 relative, the VGT step tests of
//! docs/plant-model.md#published-vgt-step-tests within 1e-4 on W_c at every communication point, fault runs within 1e-4; bounded
//! work; bit-exact continuation after a save/restore.

use airpath::solver::SolverKind;
use airpath::{Faults, Inputs, Plant};

const DT: f64 = 0.01;

fn u(n_e: f64, u_delta: f64, u_egr: f64, u_vgt: f64) -> Inputs {
    Inputs { n_e, u_delta, u_egr, u_vgt }
}

/// RK4 runs at h_max = 0.1 ms; `converged` runs RK4 with the converged cylinder loop (the
/// continuous-time limit of the model, without the O(h) memory lag of the Simulink semantics).
fn plant_with(solver: SolverKind, inputs: Inputs, faults: Faults, converged: bool) -> Plant {
    let mut pl = Plant::new();
    pl.inputs = inputs;
    pl.faults = faults;
    pl.solver = solver;
    if solver == SolverKind::Rk4 {
        pl.h_max = 1e-4;
        pl.modes.converged_loop = converged;
    }
    pl.initialize(0.0).unwrap();
    pl
}

fn plant(solver: SolverKind, inputs: Inputs, faults: Faults) -> Plant {
    plant_with(solver, inputs, faults, false)
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// The signals compared (name, value).
fn signals(pl: &Plant) -> [(&'static str, f64); 9] {
    let s = pl.outputs();
    [
        ("W_c", s.W_c),
        ("p_im", s.p_im),
        ("p_em", s.p_em),
        ("n_t", s.n_t),
        ("X_Oim", s.X_Oim),
        ("W_egr", s.W_egr + 1e-3),
        ("lambda_O", s.lambda_O),
        ("T_em", s.T_em),
        ("u_vgt_act", s.u_vgt_act),
    ]
}

/// Runs both solvers side by side with 10 ms communication steps; `inputs(k)` before step k.
/// Returns the worst relative difference of W_c and of all signals.
fn side_by_side(u0: Inputs, faults: Faults, n: usize, inputs: impl Fn(usize) -> Option<Inputs>) -> (f64, f64, f64) {
    side_by_side_ref(u0, faults, n, inputs, false)
}

fn side_by_side_ref(
    u0: Inputs,
    faults: Faults,
    n: usize,
    inputs: impl Fn(usize) -> Option<Inputs>,
    converged: bool,
) -> (f64, f64, f64) {
    let mut a = plant(SolverKind::Adaptive, u0, faults.clone());
    let mut r = plant_with(SolverKind::Rk4, u0, faults, converged);
    let (mut wc, mut all): (f64, f64) = (0.0, 0.0);
    for k in 0..n {
        if let Some(v) = inputs(k) {
            a.set_inputs(v);
            r.set_inputs(v);
        }
        a.do_step(DT).unwrap();
        r.do_step(DT).unwrap();
        for ((name, x), (_, y)) in signals(&a).iter().zip(signals(&r)) {
            let e = rel(*x, y);
            if *name == "W_c" {
                wc = wc.max(e);
            }
            all = all.max(e);
        }
    }
    let evals_per_step = a.rhs_evaluations() as f64 / n as f64;
    eprintln!(
        "  {} steps, {} rejected, {} evaluations in {n} communication steps",
        a.step_count(),
        a.rejected_steps(),
        a.rhs_evaluations()
    );
    (wc, all, evals_per_step)
}

#[test]
fn vgt_step_tests_match_rk4_at_0_1_ms() {
    for (u0, u1) in [(75.0, 65.0), (30.0, 25.0)] {
        let (wc, all, eps) = side_by_side(u(1500.0, 110.0, 80.0, u0), Faults::default(), 800, |k| {
            (k == 100).then(|| u(1500.0, 110.0, 80.0, u1))
        });
        eprintln!("VGT {u0} -> {u1}: W_c {wc:.2e}, all signals {all:.2e}, {eps:.1} evaluations per 10 ms step");
        assert!(wc < 1e-4, "W_c differs by {wc:.2e}");
        assert!(all < 1e-4, "a signal differs by {all:.2e}");
    }
}

#[test]
fn fault_runs_match_rk4_at_0_1_ms() {
    let runs = [
        Faults { egr_flow: 0.1, egr_flow_time: 1.005, ..Faults::default() },
        Faults { egr_flow: -0.2, egr_flow_time: 1.0, vgt_flow: 0.1, vgt_flow_time: 2.5, ..Faults::default() },
        Faults { egr_leak: 0.065, egr_leak_time: 1.5, ..Faults::default() },
        Faults { egr_stuck_time: 1.2345, vgt_offset: -7.0, vgt_offset_time: 2.0, ..Faults::default() },
        Faults { vgt_stuck_time: 1.0, egr_offset: 5.0, egr_offset_time: 0.5, ..Faults::default() },
    ];
    for f in runs {
        let (wc, all, eps) = side_by_side(u(1500.0, 110.0, 80.0, 75.0), f.clone(), 400, |k| {
            (k == 150).then(|| u(1400.0, 130.0, 60.0, 55.0))
        });
        eprintln!("{f:?}: W_c {wc:.2e}, all {all:.2e}, {eps:.1} evaluations per step");
        assert!(wc < 1e-4 && all < 1e-4, "{f:?}: W_c {wc:.2e}, all {all:.2e}");
    }
}

/// Inputs jumping at every communication point over the operating range (random steps on
/// ramps): W_c within 1e-4 of RK4 (Simulink semantics), every signal within 1e-4 of RK4 with
/// the converged loop. (Against the Simulink semantics, W_egr differs by up to 2.4e-4 here:
/// the memory lag of the cylinder loop after every jump of u_delta, not integration error.)
#[test]
fn inputs_changing_every_step_match_rk4() {
    let mut xs: u64 = 0x2545F4914F6CDD1D;
    let mut rnd = move || {
        xs ^= xs << 13;
        xs ^= xs >> 7;
        xs ^= xs << 17;
        (xs >> 11) as f64 / (1u64 << 53) as f64
    };
    let seq: Vec<Inputs> = (0..500)
        .map(|k| {
            let ramp = k as f64 / 500.0;
            u(1000.0 + 1000.0 * ramp, 50.0 + 160.0 * rnd(), 20.0 + 60.0 * rnd(), 30.0 + 60.0 * ramp)
        })
        .collect();
    let (wc, all, eps) = side_by_side(seq[0], Faults::default(), 500, |k| Some(seq[k]));
    eprintln!("inputs every step: W_c {wc:.2e}, all {all:.2e}, {eps:.1} evaluations per step");
    assert!(wc < 1e-4, "W_c {wc:.2e}");
    let (wc, all, _) = side_by_side_ref(seq[0], Faults::default(), 500, |k| Some(seq[k]), true);
    eprintln!("  against the converged-loop RK4: W_c {wc:.2e}, all {all:.2e}");
    assert!(wc < 1e-4 && all < 1e-4, "W_c {wc:.2e}, all {all:.2e}");
}

/// Steady states over the operating range: one 100 s step on held inputs from a perturbed
/// start ends within 1e-6 of RK4's steady state.
#[test]
fn steady_states_match() {
    for (n_e, ud, ue, uv) in [(1500.0, 110.0, 80.0, 75.0), (1000.0, 50.0, 0.0, 20.0), (2000.0, 210.0, 40.0, 60.0)] {
        let mut a = plant(SolverKind::Adaptive, u(n_e, ud, ue, uv), Faults::default());
        let mut r = plant(SolverKind::Rk4, u(n_e, ud, ue, uv), Faults::default());
        // Start both from the same perturbed point: 5 s at other inputs, then back.
        for pl in [&mut a, &mut r] {
            pl.set_inputs(u(n_e * 0.9, ud * 0.8, ue * 0.5 + 10.0, uv * 0.9 + 5.0));
        }
        a.do_step(5.0).unwrap();
        r.do_step(5.0).unwrap();
        for pl in [&mut a, &mut r] {
            pl.set_inputs(u(n_e, ud, ue, uv));
        }
        let e0 = a.rhs_evaluations();
        a.do_step(100.0).unwrap();
        eprintln!("{n_e} rpm: 100 s held in {} evaluations", a.rhs_evaluations() - e0);
        r.do_step(100.0).unwrap();
        for ((name, x), (_, y)) in signals(&a).iter().zip(signals(&r)) {
            assert!(rel(*x, y) < 1e-6, "{n_e} rpm {name}: {x} vs {y}");
        }
        assert!(a.derivatives().scaled_max_abs() < 1e-6);
    }
}

/// One 10 s communication step on held inputs (the VGT step test after its change) costs what
/// the dynamics need and agrees with 1000 steps of 10 ms.
#[test]
fn long_communication_step() {
    let mut one = plant(SolverKind::Adaptive, u(1500.0, 110.0, 80.0, 75.0), Faults::default());
    let mut many = plant(SolverKind::Adaptive, u(1500.0, 110.0, 80.0, 75.0), Faults::default());
    let mut r = plant(SolverKind::Rk4, u(1500.0, 110.0, 80.0, 75.0), Faults::default());
    for pl in [&mut one, &mut many, &mut r] {
        pl.set_inputs(u(1500.0, 110.0, 80.0, 65.0));
    }
    one.do_step(10.0).unwrap();
    for _ in 0..1000 {
        many.do_step(DT).unwrap();
    }
    r.do_step(10.0).unwrap();
    eprintln!("10 s in one step: {} evaluations, {} steps", one.rhs_evaluations(), one.step_count());
    assert!(one.rhs_evaluations() < 2000, "{}", one.rhs_evaluations());
    for ((name, x), ((_, y), (_, z))) in signals(&one).iter().zip(signals(&many).iter().zip(signals(&r))) {
        assert!(rel(*x, *y) < 1e-5 && rel(*x, z) < 1e-5, "{name}: {x} {y} {z}");
    }
}

#[test]
fn save_restore_continues_bit_identically() {
    let mut pl = plant(SolverKind::Adaptive, u(1500.0, 110.0, 80.0, 75.0), Faults::default());
    for k in 0..120 {
        if k == 100 {
            pl.set_inputs(u(1400.0, 120.0, 60.0, 55.0));
        }
        pl.do_step(DT).unwrap();
    }
    assert!(pl.adaptive_step_size() > 0.0);
    let json = serde_json::to_string(&pl).unwrap();
    let mut back: Plant = serde_json::from_str(&json).unwrap();
    back.revalidate().unwrap();
    for k in 0..200 {
        if k % 13 == 0 {
            let v = u(1400.0 + k as f64, 120.0, 60.0 - 0.1 * k as f64, 55.0);
            pl.set_inputs(v);
            back.set_inputs(v);
        }
        pl.do_step(DT).unwrap();
        back.do_step(DT).unwrap();
        assert_eq!(pl.state(), back.state());
    }
    assert_eq!(pl.memory(), back.memory());
    assert_eq!(pl.outputs(), back.outputs());
    assert_eq!(pl.rhs_evaluations(), back.rhs_evaluations());
    // A corrupted solver state is refused.
    let bad = json.replacen("\"h\":", "\"h\":1e300,\"_h\":", 1);
    if let Ok(mut p) = serde_json::from_str::<Plant>(&bad) {
        assert!(p.revalidate().is_err());
    }
}

/// Work is bounded: a communication step that would need more than the allowed number of
/// steps fails as a discard, and the plant is back where it was.
#[test]
fn bounded_work_discards_and_restores() {
    let mut pl = plant(SolverKind::Adaptive, u(1500.0, 110.0, 80.0, 75.0), Faults::default());
    pl.do_step(DT).unwrap();
    let (t, x, m) = (pl.time(), *pl.state(), *pl.memory());
    let e = pl.step_checked(1e7).unwrap_err();
    assert!(e.discard && e.message.contains("ADAPTIVE"), "{e:?}");
    assert_eq!((pl.time(), *pl.state(), *pl.memory()), (t, x, m));
    pl.do_step(DT).unwrap();
    // Usage errors are not discards.
    assert!(!pl.step_checked(f64::NAN).unwrap_err().discard);
    // Tolerance out of range.
    pl.rel_tol = 0.5;
    assert!(pl.do_step(DT).unwrap_err().contains("rel_tol"));
}

/// Steady-state initialization in ADAPTIVE uses the adaptive solver: over the operating range
/// (and a saturating corner) it meets the same residual criterion and lands within 1e-6 of
/// RK4's steady state on every compared signal, in less simulated time than the fixed-step
/// search needs.
#[test]
fn adaptive_steady_state_init_matches_rk4() {
    let points = [
        u(1500.0, 110.0, 80.0, 75.0),
        u(1000.0, 50.0, 0.0, 20.0),
        u(2000.0, 210.0, 40.0, 60.0),
        u(1200.0, 150.0, 100.0, 100.0),
        u(1800.0, 70.0, 20.0, 35.0),
        u(2000.0, 250.0, 100.0, 20.0),
    ];
    for v in points {
        let mut a = Plant::new();
        a.solver = SolverKind::Adaptive;
        a.inputs = v;
        let ra = a.initialize(0.0).unwrap();
        let mut r = Plant::new();
        r.inputs = v;
        let rr = r.initialize(0.0).unwrap();
        assert!(ra.converged && rr.converged, "{v:?}: {ra:?} {rr:?}");
        assert!(ra.warnings.iter().all(|w| !w.contains("ADAPTIVE")), "{ra:?}");
        assert!(ra.residual < 1e-9, "{ra:?}");
        eprintln!("{v:?}: settled in {:.2} s simulated (ADAPTIVE) vs {:.2} s (RK4)", ra.settle_time, rr.settle_time);
        for ((name, x), (_, y)) in signals(&a).iter().zip(signals(&r)) {
            assert!(rel(*x, y) < 1e-6, "{v:?} {name}: {x} vs {y}");
        }
    }
}
