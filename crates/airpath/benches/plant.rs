//! Speed of DieselAirPath in-process (issue #2 targets), measured, not asserted:
//!
//! * one right-hand-side evaluation (`evaluate_with`) in a tight loop;
//! * `fmi2DoStep` over a 10 ms communication step at the default h_max = 1 ms, through the
//!   plumbing's guarded call path ([`fmi2::Instance::call`], the code the exported symbol runs),
//!   with the heap allocations counted during the stepping;
//! * the FMI + integration overhead: doStep cost / (RHS evaluations per step × cost of one);
//! * `fmi2GetReal` / `fmi2SetReal` of 4 and 20 values;
//! * both solver modes (`solver` = RK4, ADAPTIVE) on three workloads through the guarded FMI
//!   path: held inputs in 10 ms steps, inputs changing at every 10 ms step (a smooth
//!   closed-loop-like excitation, a drive-cycle-like signal with steps and ramps of n_e and u_δ
//!   and commands changing at every step, and random jumps over the operating range), and the
//!   VGT step test's 10 s after the step in one `fmi2DoStep`: RHS evaluations per step, min and
//!   median time per step of runs interleaved between the two solvers, simulated seconds per
//!   wall second, and the time ratio to RK4. On a loaded machine the absolute times are
//!   inflated; the ratios are measured side by side. (The closed-loop commands of the real
//!   controller: `cargo run --release -p ftc-design --example plant_cost`.)
//!
//! Run: `cargo bench -p airpath --bench plant`.

use std::hint::black_box;
use std::time::Instant;

use airpath::fmu::DieselAirPath;
use airpath::{ActiveFaults, Derived, Memory, Modes, Params, Plant};
use fmi2::alloc_counter::{CountingAlloc, allocations};
use fmi2::{Call, Instance, Logger, Slave};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// Runs per solver and workload in the solver comparison.
const REPS: usize = 7;

fn best_of<F: FnMut() -> f64>(reps: usize, mut f: F) -> f64 {
    (0..reps).map(|_| f()).fold(f64::INFINITY, f64::min)
}

fn vr(name: &str) -> u32 {
    DieselAirPath::variables().iter().find(|v| v.name == name).map(|v| v.vr).expect(name)
}

/// The workloads of the solver comparison.
#[derive(Clone, Copy)]
enum Work {
    /// 10 ms steps, inputs held (1500 rpm, 110 mg, EGR 80 %, VGT 30 %).
    Held,
    /// 10 ms steps, inputs set before every step: sinusoids and ramps like a controller's
    /// output.
    Smooth,
    /// 10 ms steps, inputs jumping at random over the operating range at every step.
    Random,
    /// 10 ms steps, a drive-cycle-like signal ([`drive_inputs`]): n_e and u_δ held, stepped
    /// and ramped, u_egr and u_vgt changing at every step as a controller's commands do.
    Drive,
    /// The VGT step 75 -> 65 % and then 10 s in one doStep.
    Long,
}

/// The inputs of [`Work::Drive`] at the communication points k·dt, k < n: after 5 s at 1500 rpm
/// / 110 mg, every 1–3 s a new (n_e, u_δ) target over 1000–2000 rpm × 50–210 mg/cycle, half of
/// them reached by a ramp over 40–100 % of the segment and half by a step (as the seeded fast
/// transient cycle of the closed-loop tools); u_egr and u_vgt follow a static map of the
/// operating point through a 0.3 s lag plus white noise of σ = 0.3 % at every step (what sensor
/// noise does to a feedback controller's commands), saturated to the actuator ranges.
fn drive_inputs(n: usize, dt: f64) -> Vec<[f64; 4]> {
    let mut xs: u64 = 0x9E37_79B9_7F4A_7C15;
    let rnd = move || {
        xs ^= xs << 13;
        xs ^= xs >> 7;
        xs ^= xs << 17;
        (xs >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut gauss = {
        let mut r = rnd;
        move || {
            // Box–Muller.
            let (a, b) = (r().max(1e-300), r());
            (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
        }
    };
    let mut seg_rng: u64 = 0x2545_F491_4F6C_DD1D;
    let mut uni = move || {
        seg_rng ^= seg_rng << 13;
        seg_rng ^= seg_rng >> 7;
        seg_rng ^= seg_rng << 17;
        (seg_rng >> 11) as f64 / (1u64 << 53) as f64
    };
    // Segments (start, from, to, ramp length).
    let mut segs = vec![(0.0, (1500.0, 110.0), (1500.0, 110.0), 0.0)];
    let (mut t, mut cur) = (5.0, (1500.0, 110.0));
    while t < n as f64 * dt {
        let len = 1.0 + 2.0 * uni();
        let to = ((1000.0 + 1000.0 * uni()) / 10.0).round() * 10.0;
        let to = (to, (50.0 + 160.0 * uni()).round());
        let ramp = if uni() < 0.5 { len * (0.4 + 0.6 * uni()) } else { 0.0 };
        segs.push((t, cur, to, ramp));
        cur = to;
        t += len;
    }
    let (mut ue, mut uv) = (70.0, 55.0);
    let lag = dt / 0.3;
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let &(t0, from, to, ramp) = segs.iter().rev().find(|s| s.0 <= t + 1e-9).expect("segment");
            let f = if ramp > 0.0 { ((t - t0) / ramp).clamp(0.0, 1.0) } else { 1.0 };
            let (n_e, u_d) = (from.0 + f * (to.0 - from.0), from.1 + f * (to.1 - from.1));
            let ue_map = 95.0 - 0.45 * (u_d - 50.0) - 0.01 * (n_e - 1000.0);
            let uv_map = 85.0 - 0.03 * (n_e - 1000.0) - 0.12 * (u_d - 50.0);
            ue += lag * (ue_map - ue);
            uv += lag * (uv_map - uv);
            [n_e, u_d, (ue + 0.3 * gauss()).clamp(0.0, 100.0), (uv + 0.3 * gauss()).clamp(20.0, 100.0)]
        })
        .collect()
}

/// (wall time per doStep [s], RHS evaluations per doStep, simulated seconds per wall second).
fn solver_run(solver: i32, work: Work) -> (f64, f64, f64) {
    let guid = fmi2::guid::<DieselAirPath>();
    let mut inst = Instance::<DieselAirPath>::new(Logger::silent(), Some(&guid), None).expect("instance");
    let ins = [vr("n_e"), vr("u_delta"), vr("u_egr"), vr("u_vgt")];
    let u_vgt0 = if matches!(work, Work::Long) { 75.0 } else { 30.0 };
    assert_eq!(inst.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None)), 0);
    assert_eq!(inst.call(Call::SetInteger, |i| i.set_integer(&[vr("solver")], &[solver])), 0);
    assert_eq!(inst.call(Call::SetReal, |i| i.set_real(&ins, &[1500.0, 110.0, 80.0, u_vgt0])), 0);
    assert_eq!(inst.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), 0);
    assert_eq!(inst.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode()), 0);
    let (h, n) = match work {
        Work::Long => (10.0, 1usize),
        _ => (0.01, 5000usize),
    };
    let mut xs: u64 = 0x2545F4914F6CDD1D;
    let mut rnd = move || {
        xs ^= xs << 13;
        xs ^= xs >> 7;
        xs ^= xs << 17;
        (xs >> 11) as f64 / (1u64 << 53) as f64
    };
    let drive = drive_inputs(n, h);
    let values: Vec<[f64; 4]> = (0..n)
        .map(|k| {
            let t = k as f64 * h;
            match work {
                Work::Held => [1500.0, 110.0, 80.0, 30.0],
                Work::Smooth => [
                    1500.0 + 300.0 * (0.2 * t).sin(),
                    110.0 + 40.0 * (0.7 * t).sin(),
                    60.0 + 15.0 * (1.3 * t).sin(),
                    50.0 + 15.0 * (0.9 * t).cos(),
                ],
                Work::Random => {
                    [1000.0 + 1000.0 * rnd(), 50.0 + 160.0 * rnd(), 20.0 + 60.0 * rnd(), 30.0 + 60.0 * rnd()]
                }
                Work::Long => [1500.0, 110.0, 80.0, 65.0],
                Work::Drive => drive[k],
            }
        })
        .collect();
    let mut out = [0.0; 1];
    let w_c = [vr("W_c")];
    let ev = [vr("rhs_evaluations")];
    let mut e = [0.0];
    let _ = inst.call(Call::GetReal, |i| i.get_real(&ev, &mut e));
    let e0 = e[0];
    let t0 = Instant::now();
    for (k, v) in values.iter().enumerate() {
        let t = k as f64 * h;
        if !matches!(work, Work::Held) {
            assert_eq!(inst.call(Call::SetReal, |i| i.set_real(&ins, v)), 0);
        }
        assert_eq!(inst.call(Call::DoStep, |i| i.do_step(t, h)), 0);
        let _ = inst.call(Call::GetReal, |i| i.get_real(&w_c, &mut out));
    }
    let wall = t0.elapsed().as_secs_f64();
    black_box(out);
    let _ = inst.call(Call::GetReal, |i| i.get_real(&ev, &mut e));
    let evals = (e[0] - e0) / n as f64;
    (wall / n as f64, evals, n as f64 * h / wall)
}

fn main() {
    // --- one RHS evaluation, over states of a real transient --------------------------
    // The states of a VGT step test (case 2 of docs/plant-model.md#published-vgt-step-tests, 30 -> 25 % at 1 s), one every 10 ms,
    // evaluated in turn, so that nothing can be hoisted out of the loop.
    let mut plant = Plant::new();
    plant.inputs.u_vgt = 30.0;
    plant.initialize(0.0).expect("initialize");
    let mut points: Vec<(airpath::State, Memory, airpath::Inputs, f64, f64)> = Vec::new();
    for k in 0..800 {
        if k == 100 {
            let mut u = plant.inputs;
            u.u_vgt = 25.0;
            plant.set_inputs(u);
        }
        let u = plant.inputs.saturated();
        let s = plant.outputs();
        points.push((*plant.state(), *plant.memory(), u, s.u_egr, s.u_vgt_act));
        plant.do_step(0.01).expect("step");
    }
    let p = Params::default();
    let d = Derived::new(&p);
    let modes = Modes::default();
    let n_eval = 2_000_000;
    let t_eval = best_of(5, || {
        let t0 = Instant::now();
        let mut acc = 0.0;
        for i in 0..n_eval {
            let (x, m, u, ue, uv) = black_box(&points[i % points.len()]);
            let (dx, _, mn) = airpath::evaluate_with(&d, &modes, &ActiveFaults::NONE, x, m, u, *ue, *uv);
            acc += dx.p_im + mn.t_1;
        }
        black_box(acc);
        t0.elapsed().as_secs_f64() / n_eval as f64
    });
    // The same, but each evaluation needs the whole result of the previous one, as each RK4
    // stage needs the whole previous stage: the latency of one evaluation rather than the
    // throughput of independent ones that the CPU can overlap.
    let t_eval_chain = best_of(5, || {
        let t0 = Instant::now();
        let mut carry = 0.0;
        for i in 0..n_eval {
            let (x, m, u, ue, uv) = black_box(&points[i % points.len()]);
            let mut xi = *x;
            xi.p_im += carry;
            xi.p_em += carry;
            xi.x_oim += carry;
            xi.x_oem += carry;
            xi.omega_t += carry;
            let (dx, _, mn) = airpath::evaluate_with(&d, &modes, &ActiveFaults::NONE, &xi, m, u, *ue, *uv);
            carry = (dx.p_im + dx.p_em + dx.x_oim + dx.x_oem + dx.omega_t + mn.t_1) * 0.0;
        }
        black_box(carry);
        t0.elapsed().as_secs_f64() / n_eval as f64
    });

    // --- doStep through the guarded FMI path ---------------------------------------------
    let guid = fmi2::guid::<DieselAirPath>();
    let mut inst = Instance::<DieselAirPath>::new(Logger::silent(), Some(&guid), None).expect("instance");
    let set_inputs = [vr("n_e"), vr("u_delta"), vr("u_egr"), vr("u_vgt")];
    assert_eq!(inst.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None)), 0);
    assert_eq!(inst.call(Call::SetReal, |i| i.set_real(&set_inputs, &[1500.0, 110.0, 80.0, 30.0])), 0);
    assert_eq!(inst.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), 0);
    assert_eq!(inst.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode()), 0);
    let h = 0.01;
    let n_steps = 20_000; // 200 s simulated
    let a0 = allocations();
    let t0 = Instant::now();
    for k in 0..n_steps {
        let t = k as f64 * h;
        assert_eq!(inst.call(Call::DoStep, |i| i.do_step(t, h)), 0);
    }
    let wall = t0.elapsed().as_secs_f64();
    let allocs = allocations() - a0;
    let t_step = wall / n_steps as f64;
    let evals_per_step = 4.0 * (h / 1e-3); // RK4, 10 sub-steps of 1 ms, no breakpoints

    // --- get/set ------------------------------------------------------------------------
    let outs20: Vec<u32> = [
        "p_im",
        "p_em",
        "X_Oim",
        "X_Oem",
        "omega_t",
        "n_t",
        "u_egr_act",
        "u_vgt_act",
        "W_c",
        "W_egr",
        "W_t",
        "W_ei",
        "W_f",
        "lambda_O",
        "x_egr",
        "M_e",
        "T_em",
        "T_e",
        "W_eo",
        "T_c",
    ]
    .iter()
    .map(|n| vr(n))
    .collect();
    let outs4 = &outs20[..4];
    let mut buf = [0.0; 20];
    let _ = inst.call(Call::GetReal, |i| i.get_real(&outs20, &mut buf)); // compute once
    let n_calls = 1_000_000;
    let per_call = |f: &mut dyn FnMut()| {
        best_of(5, || {
            let t0 = Instant::now();
            for _ in 0..n_calls {
                f();
            }
            t0.elapsed().as_secs_f64() / n_calls as f64
        })
    };
    let t_get4 = per_call(&mut || {
        inst.call(Call::GetReal, |i| i.get_real(black_box(outs4), &mut buf[..4]));
    });
    let t_get20 = per_call(&mut || {
        inst.call(Call::GetReal, |i| i.get_real(black_box(&outs20), &mut buf));
    });
    let vals = [1500.0, 110.0, 80.0, 30.0];
    let t_set4 = per_call(&mut || {
        inst.call(Call::SetReal, |i| i.set_real(black_box(&set_inputs), black_box(&vals)));
    });
    let faults20: Vec<u32> = DieselAirPath::variables()
        .iter()
        .filter(|v| v.name.starts_with("fault_"))
        .map(|v| v.vr)
        .take(18)
        .chain([vr("n_e"), vr("u_delta")])
        .collect();
    let mut cur = [0.0; 20];
    let _ = inst.call(Call::GetReal, |i| i.get_real(&faults20, &mut cur));
    let t_set20 = per_call(&mut || {
        inst.call(Call::SetReal, |i| i.set_real(black_box(&faults20), black_box(&cur)));
    });

    // --- the two solver modes ----------------------------------------------------------------
    let mut solver_rows = Vec::new();
    for (work, name) in [
        (Work::Held, "held inputs, 10 ms steps"),
        (Work::Smooth, "inputs set every 10 ms (smooth)"),
        (Work::Drive, "drive cycle, inputs set every 10 ms"),
        (Work::Random, "inputs set every 10 ms (random jumps)"),
        (Work::Long, "VGT step, 10 s in one doStep"),
    ] {
        // RK4 and ADAPTIVE interleaved, so that the machine's load hits both alike.
        let mut runs: [Vec<(f64, f64, f64)>; 2] = [Vec::new(), Vec::new()];
        for _ in 0..REPS {
            for (i, solver) in [1, 2].into_iter().enumerate() {
                runs[i].push(solver_run(solver, work));
            }
        }
        let mut mins = [0.0; 2];
        for (i, sname) in ["RK4", "ADAPTIVE"].into_iter().enumerate() {
            runs[i].sort_by(|a, b| a.0.total_cmp(&b.0));
            let (best, median) = (runs[i][0], runs[i][REPS / 2].0);
            mins[i] = best.0;
            solver_rows.push((name, sname, best, median, mins[i] / mins[0]));
        }
    }

    println!("DieselAirPath in-process benchmark (release, best of 5)");
    println!("  RHS evaluation, independent (throughput): {:8.1} ns", t_eval * 1e9);
    println!("  RHS evaluation, dependent chain (latency): {:7.1} ns", t_eval_chain * 1e9);
    println!("  doStep, 10 ms at h_max = 1 ms           : {:8.2} us   (target <= 20 us)", t_step * 1e6);
    println!("  RHS evaluations per doStep              : {:8.0}", evals_per_step);
    println!(
        "  overhead doStep / (evals x RHS latency) : {:8.3}      (target <= 1.3)",
        t_step / (evals_per_step * t_eval_chain)
    );
    println!("  overhead doStep / (evals x RHS throughput): {:6.3}", t_step / (evals_per_step * t_eval));
    println!("  heap allocations in {n_steps} doSteps   : {allocs:8}      (target 0)");
    println!("  simulated seconds per wall second       : {:8.0}", n_steps as f64 * h / wall);
    println!("  fmi2GetReal, 4 values                   : {:8.1} ns   (target <= 100 ns)", t_get4 * 1e9);
    println!("  fmi2GetReal, 20 values                  : {:8.1} ns   (target <= 100 ns)", t_get20 * 1e9);
    println!("  fmi2SetReal, 4 inputs                   : {:8.1} ns   (target <= 100 ns)", t_set4 * 1e9);
    println!("  fmi2SetReal, 20 values (faults, inputs) : {:8.1} ns   (target <= 100 ns)", t_set20 * 1e9);
    println!();
    println!(
        "  solver modes through fmi2SetReal + fmi2DoStep + fmi2GetReal ({REPS} runs each, RK4 and ADAPTIVE \
         interleaved; min and median time, x real time of the min, time / RK4's of the min):"
    );
    println!(
        "  {:<38} {:<9} {:>10} {:>14} {:>10} {:>12} {:>8}",
        "workload", "solver", "RHS/doStep", "min/doStep", "median", "x real time", "/ RK4"
    );
    for (name, sname, (t, evals, rt), med, ratio) in solver_rows {
        let (tv, mv, unit) = if t > 1e-3 { (t * 1e3, med * 1e3, "ms") } else { (t * 1e6, med * 1e6, "us") };
        println!("  {name:<38} {sname:<9} {evals:>10.1} {tv:>11.2} {unit} {mv:>10.2} {rt:>12.0} {ratio:>8.3}");
    }
}
