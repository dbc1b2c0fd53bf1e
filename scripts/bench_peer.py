"""Peer benchmark: DieselAirPath.fmu (through fmpy) against the same model in Python/numpy
(scripts/airpath_numpy.py) driven by scipy's solve_ivp (RK45, LSODA, BDF), side by side in one
run. Measured, not asserted; run by hand after `cargo xtask fmu`:

    .venv/bin/python scripts/bench_peer.py [--reps N]

Workloads (the first published VGT step test of docs/plant-model.md#published-vgt-step-tests: operating point, steady state at VGT 75 %):
  (a) held inputs: the VGT step 75 -> 65 % at t = 0, then 10 s in one call (one fmi2DoStep;
      one solve_ivp per dead-time segment);
  (b) co-simulation: 500 steps of 10 ms with all four inputs changing at every step (smooth
      controller-like signals); fmpy: setReal + doStep + getReal per step; scipy: solve_ivp per
      step (split at the dead-time breakpoints inside the step).
Accuracy: W_c against a tight reference (the FMU with RK4 at h_max = 0.1 ms and the converged
cylinder loop, the model's continuous-time limit), as the largest relative error (a) at the
checkpoints 0.05 ... 10 s after the step, (b) at the 500 communication points. The scipy
methods and ADAPTIVE use rtol = 1e-6 with the same per-state atol = 1e-6 x (1e5, 1e5, 0.2, 0.2,
1e4, 100, 100, 100); "ADAPTIVE tol 1e-7" passes 1e-7 through fmi2SetupExperiment. RK4 is the
FMU default (h_max = 1 ms, Simulink memory semantics). The ratios compare each row with FMU
ADAPTIVE at its default rel_tol = 1e-6.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))
sys.path.insert(0, str(HERE))
from dieselcosim import Fmu, FMU_DIR  # noqa: E402
from airpath_numpy import AirPathModel, Delay, segments  # noqa: E402

STATES = ["p_im", "p_em", "X_Oim", "X_Oem", "omega_t", "u_egr1", "u_egr2", "u_vgt_act"]
SCALE = np.array([1e5, 1e5, 0.2, 0.2, 1e4, 100.0, 100.0, 100.0])
RTOL = 1e-6
U0 = (1500.0, 110.0, 80.0, 75.0)
CHECK = [0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0]
N_COSIM = 500
DT = 0.01
INPUT_NAMES = ("n_e", "u_delta", "u_egr", "u_vgt")


def cosim_inputs(k):
    """Inputs before step k of workload (b): sinusoids like a controller's outputs."""
    t = k * DT
    return (1500.0 + 300.0 * np.sin(0.2 * t + 0.3), 110.0 + 40.0 * np.sin(0.7 * t),
            70.0 + 15.0 * np.sin(1.3 * t), 65.0 + 15.0 * np.cos(0.9 * t) - 15.0)


def fmu(solver="RK4", h_max=None, converged=False, tolerance=None):
    """An initialized instance; `tolerance` goes to fmi2SetupExperiment (ADAPTIVE uses it)."""
    f = Fmu(FMU_DIR / "DieselAirPath.fmu", f"peer-{solver}")
    values = dict(zip(INPUT_NAMES, U0))
    values["solver_code"] = 1 if solver == "RK4" else 2
    if h_max is not None:
        values["h_max"] = h_max
    if converged:
        values["converged_loop"] = True
    f.slave.setupExperiment(tolerance=tolerance, startTime=0.0)
    f.set(**values)
    f.slave.enterInitializationMode()
    f.slave.exitInitializationMode()
    f.time = 0.0
    return f


def best_time(fn, reps):
    best, out = float("inf"), None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


# ---------------------------------------------------------------- (a) held inputs, 10 s
def fmu_held(f, state0, reps):
    """Times one doStep(10 s) after the step; returns (time, W_c at the checkpoints)."""
    s = f.slave

    def one_call():
        s.setFMUstate(state0)
        f.time = 0.0
        f.set(u_vgt=65.0)
        f.step(10.0)
        return f.get("W_c")

    t, _ = best_time(one_call, reps)
    s.setFMUstate(state0)
    f.time = 0.0
    f.set(u_vgt=65.0)
    wc = []
    for tc in CHECK:
        f.step(tc - f.time)
        wc.append(f.get("W_c"))
    evals = f.get("rhs_evaluations")
    return t, np.array(wc), evals


def scipy_held(method, x0, reps, rtol=RTOL):
    m = AirPathModel()
    vgt = Delay(m.p["tau_dvgt"], U0[3])
    vgt.record(0.0, 65.0)

    def run():
        m.nfev = 0
        x = np.array(x0)
        out = []
        for a, b in zip(*(lambda s: (s[:-1], s[1:]))(segments(0.0, 10.0, [vgt]))):
            m.set_inputs(U0[0], U0[1], U0[2], 65.0, U0[2], vgt.value(a))
            te = [c for c in CHECK if a < c <= b]
            r = solve_ivp(m.rhs, (a, b), x, method=method, rtol=rtol, atol=rtol * SCALE, t_eval=te or None)
            if not r.success:
                raise RuntimeError(f"{method}: {r.message}")
            x = r.y[:, -1]
            for j in range(len(te)):
                out.append(np.array(r.y[:, j]))
        return out

    t, ys = best_time(run, reps)
    nfev = m.nfev
    m.set_inputs(U0[0], U0[1], U0[2], 65.0, U0[2], 65.0)
    return t, np.array([m.W_c_of(y) for y in ys]), nfev


# ---------------------------------------------------------------- (b) co-simulation
def fmu_cosim(f, state0, reps):
    s = f.slave
    ins = [f.vr(n) for n in INPUT_NAMES]
    outs = [f.vr(n) for n in ("W_c", "p_im", "p_em", "omega_t")]

    def run():
        s.setFMUstate(state0)
        t = 0.0
        wc = np.empty(N_COSIM)
        for k in range(N_COSIM):
            s.setReal(ins, list(cosim_inputs(k)))
            s.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
            t += DT
            wc[k] = s.getReal(outs)[0]
        return wc

    e0 = None
    s.setFMUstate(state0)
    e0 = f.get("rhs_evaluations")
    t, wc = best_time(run, reps)
    evals = (f.get("rhs_evaluations") - e0) / N_COSIM
    return t / N_COSIM, wc, evals


def scipy_cosim(method, x0, reps):
    m = AirPathModel()

    def run():
        m.nfev = 0
        egr, vgt = Delay(m.p["tau_degr"], U0[2]), Delay(m.p["tau_dvgt"], U0[3])
        x = np.array(x0)
        wc = np.empty(N_COSIM)
        for k in range(N_COSIM):
            u = cosim_inputs(k)
            t0 = k * DT
            egr.record(t0, u[2])
            vgt.record(t0, u[3])
            pts = segments(t0, t0 + DT, [egr, vgt])
            for a, b in zip(pts[:-1], pts[1:]):
                m.set_inputs(*u, egr.value(a), vgt.value(a))
                r = solve_ivp(m.rhs, (a, b), x, method=method, rtol=RTOL, atol=RTOL * SCALE)
                if not r.success:
                    raise RuntimeError(f"{method}: {r.message}")
                x = r.y[:, -1]
            wc[k] = m.W_c_of(x)
        return wc

    t, wc = best_time(run, reps)
    return t / N_COSIM, wc, m.nfev / N_COSIM


def rel_err(a, ref):
    return float(np.max(np.abs(np.asarray(a) - ref) / np.abs(ref)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=3, help="repetitions per timing (best is kept)")
    args = ap.parse_args()
    reps = args.reps

    fmus = {"RK4": fmu("RK4"), "ADAPTIVE": fmu("ADAPTIVE"), "ADAPTIVE tol 1e-7": fmu("ADAPTIVE", tolerance=1e-7)}
    ref = fmu("RK4", h_max=1e-4, converged=True)
    x0 = np.array(fmus["ADAPTIVE"].get(*STATES))
    states = {name: f.slave.getFMUstate() for name, f in {**fmus, "REF": ref}.items()}

    # (a) reference trajectory and the runs
    ref.set(u_vgt=65.0)
    wc_ref = []
    for tc in CHECK:
        ref.step(tc - ref.time)
        wc_ref.append(ref.get("W_c"))
    wc_ref = np.array(wc_ref)
    rows_a = []
    for name in fmus:
        t, wc, ev = fmu_held(fmus[name], states[name], reps)
        rows_a.append((f"FMU {name} (fmpy)", t, rel_err(wc, wc_ref), ev))
    for method in ("RK45", "LSODA", "BDF"):
        t, wc, nf = scipy_held(method, x0, reps)
        rows_a.append((f"scipy {method} (numpy model)", t, rel_err(wc, wc_ref), nf))
    _, wc_tight, _ = scipy_held("LSODA", x0, 1, rtol=1e-10)
    peer_check = rel_err(wc_tight, wc_ref)

    # (b)
    ref.slave.setFMUstate(states["REF"])
    _, wc_ref_b, _ = fmu_cosim(ref, states["REF"], 1)
    rows_b = []
    for name in fmus:
        t, wc, ev = fmu_cosim(fmus[name], states[name], reps)
        rows_b.append((f"FMU {name} (fmpy)", t, rel_err(wc, wc_ref_b), ev))
    for method in ("RK45", "LSODA", "BDF"):
        t, wc, nf = scipy_cosim(method, x0, max(1, reps // 3))
        rows_b.append((f"scipy {method} (numpy model)", t, rel_err(wc, wc_ref_b), nf))

    def table(title, rows, unit, scale, key):
        ad = next(r for r in rows if r[0] == "FMU ADAPTIVE (fmpy)")[1]
        print(title)
        print(f"  {'':32} {'time':>12} {'ADAPTIVE faster by':>19} {'max rel err W_c':>16} {'RHS evals':>10}")
        for name, t, e, ev in rows:
            print(f"  {name:32} {t * scale:9.3f} {unit} {t / ad:18.1f}x {e:16.2e} {ev:10.0f}")
        print(f"  (RHS evals {key})")

    print("DieselAirPath.fmu vs the Python/numpy model with scipy solve_ivp (rtol 1e-6), one run, best of", reps)
    table("(a) held inputs: VGT step 75 -> 65 %, then 10 s in one call", rows_a, "ms", 1e3, "for the whole 10 s")
    table(f"(b) co-simulation: {N_COSIM} steps of 10 ms, inputs changing every step", rows_b, "us", 1e6,
          "per 10 ms step; time per step")
    print(f"peer-model check: scipy LSODA at rtol 1e-10 vs the FMU reference, W_c max rel err {peer_check:.2e}")
    for f in (*fmus.values(), ref):
        f.free()


if __name__ == "__main__":
    main()
