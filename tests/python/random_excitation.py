#!/usr/bin/env python3
"""Randomised excitation of DieselAirPath over its whole input envelope, with random fault
parameters in their valid ranges (issue #4, part 5).

    python random_excitation.py FMU.fmu [--seconds 10000] [--episode 100] [--seed 1] [--dt 0.05]

The run is cut into episodes (a fresh instance each: steady-state initialization at random
inputs, random fault magnitudes, onset times and stuck times inside the episode). Inside an
episode the inputs jump or ramp to random values of the envelope (n_e 500-2000 rpm, u_delta
1-250 mg/cycle, u_egr 0-100 %, u_vgt 20-100 %) after random holds, and tunable fault parameters
are changed at random instants. After every communication step every Real output must be
finite, and the states within the physical limits (p_im in [0.5, 10] p_amb, p_em in [0.5, 20]
p_amb, X_Oim and X_Oem in [0, 1], omega_t in [100, 200000] rpm, the integrator limits of
docs/plant-model.md#states); every call must return fmi2OK. Prints a JSON summary.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import random
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))

from dieselcosim import Fmu, FmiError  # noqa: E402

ENVELOPE = dict(n_e=(500.0, 2000.0), u_delta=(1.0, 250.0), u_egr=(0.0, 100.0), u_vgt=(20.0, 100.0))
RPM = math.pi / 30.0
LIMITS = dict(p_im_true=(0.5, 10.0), p_em_true=(0.5, 20.0))  # in p_amb
UNIT_RANGE = ["X_Oim", "X_Oem", "x_egr"]
POSITIVE = ["W_c_true", "W_t", "W_ei", "W_eo", "W_f", "lambda_O", "T_em", "T_e", "T_c", "T_1", "omega_t", "n_t"]


def random_faults(rng: random.Random, t0: float, T: float) -> dict[str, float]:
    """Fault parameters in their valid ranges (modelDescription min values and physical
    magnitudes), onsets inside the episode; each fault present with probability 1/2."""
    f: dict[str, float] = {}

    def onset():
        return t0 + rng.uniform(0.0, T)

    if rng.random() < 0.5:
        f["fault_egr_flow"], f["fault_egr_flow_time"] = rng.choice([rng.uniform(-1.0, 1.0), -1.0]), onset()
    if rng.random() < 0.5:
        f["fault_vgt_flow"], f["fault_vgt_flow_time"] = rng.uniform(-0.6, 1.0), onset()
    if rng.random() < 0.5:
        f["fault_egr_leak"], f["fault_egr_leak_time"] = rng.uniform(0.0, 0.1), onset()
    if rng.random() < 0.3:
        f["fault_egr_stuck_time"] = onset()
    if rng.random() < 0.3:
        f["fault_vgt_stuck_time"] = onset()
    if rng.random() < 0.5:
        f["fault_egr_offset"], f["fault_egr_offset_time"] = rng.uniform(-20.0, 20.0), onset()
    if rng.random() < 0.5:
        f["fault_vgt_offset"], f["fault_vgt_offset_time"] = rng.uniform(-20.0, 20.0), onset()
    if rng.random() < 0.5:
        f["fault_p_im_bias"], f["fault_p_im_bias_time"] = rng.uniform(-2e4, 2e4), onset()
    if rng.random() < 0.5:
        f["fault_p_em_bias"], f["fault_p_em_bias_time"] = rng.uniform(-2e4, 2e4), onset()
    if rng.random() < 0.5:
        f["fault_W_c_bias"], f["fault_W_c_bias_time"] = rng.uniform(-0.05, 0.05), onset()
    return f


def random_inputs(rng: random.Random) -> dict[str, float]:
    out = {}
    for k, (lo, hi) in ENVELOPE.items():
        r = rng.random()
        out[k] = lo if r < 0.1 else hi if r < 0.2 else rng.uniform(lo, hi)
    return out


def run(fmu_path, seconds=10000.0, episode=100.0, seed=1, dt=0.05, max_reports=20, faults=True):
    """The randomised run; faults=False: the nominal plant only. Returns the summary dict."""
    rng = random.Random(seed)
    with_faults = faults
    problems: list[str] = []
    stats = dict(steps=0, episodes=0, input_changes=0, fault_changes=0, faults_set=0, at_limit_samples=0,
                 min_p_im=math.inf, max_p_im=0.0, min_p_em=math.inf, max_p_em=0.0, min_omega_t=math.inf,
                 max_omega_t=0.0, min_lambda_O=math.inf)
    t_total = 0.0
    wall0 = time.perf_counter()
    shared_dir = None
    while t_total < seconds - 1e-9:
        T = min(episode, seconds - t_total)
        stats["episodes"] += 1
        with Fmu(fmu_path, f"episode{stats['episodes']}", logging_on=False, unzipdir=shared_dir) as f:
            if shared_dir is None:
                shared_dir = f.unzipdir
                f._own_dir = False
            p_amb = float(f.vars["p_amb"].start)
            outs = [v.name for v in f.md.modelVariables if v.causality == "output" and v.type == "Real"]
            vrs = [f.vr(n) for n in outs]
            idx = {n: i for i, n in enumerate(outs)}
            u = random_inputs(rng)
            faults = random_faults(rng, 0.0, T) if with_faults else {}
            stats["faults_set"] += len([k for k in faults if not k.endswith("_time")])
            try:
                f.initialize(0.0, **u, **faults)
            except FmiError as e:
                problems.append(f"episode {stats['episodes']}: initialization at {u} with {faults} failed: {e}; "
                                f"log: {f.messages[-3:]}")
                t_total += T
                continue
            n = int(round(T / dt))
            next_change = rng.uniform(0.0, 5.0)
            ramp = None
            t = 0.0
            for k in range(n):
                t = k * dt
                if t >= next_change:
                    target = random_inputs(rng)
                    keys = rng.sample(list(ENVELOPE), rng.randint(1, 4))
                    if rng.random() < 0.3:
                        dur = rng.uniform(0.5, 5.0)
                        ramp = (t, t + dur, {kk: u[kk] for kk in keys}, {kk: target[kk] for kk in keys})
                    else:
                        ramp = None
                        for kk in keys:
                            u[kk] = target[kk]
                        f.set(**{kk: u[kk] for kk in keys})
                    stats["input_changes"] += 1
                    next_change = t + rng.choice([rng.uniform(0.05, 1.0), rng.uniform(1.0, 10.0), rng.uniform(10.0, 30.0)])
                    if with_faults and rng.random() < 0.15:
                        new = random_faults(rng, t, T - t)
                        if new:
                            f.set(**new)
                            stats["fault_changes"] += 1
                if ramp is not None:
                    t0, t1, a, b = ramp
                    s = min(1.0, (t - t0) / (t1 - t0))
                    vals = {kk: a[kk] + s * (b[kk] - a[kk]) for kk in a}
                    u.update(vals)
                    f.set(**vals)
                    if s >= 1.0:
                        ramp = None
                try:
                    f.slave.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
                except FmiError as e:
                    problems.append(f"episode {stats['episodes']} t = {t:.3f}: doStep failed: {e}; inputs {u}; "
                                    f"faults {faults}; log: {f.messages[-3:]}")
                    break
                y = f.slave.getReal(vrs)
                stats["steps"] += 1
                bad = [(outs[i], y[i]) for i in range(len(y)) if not math.isfinite(y[i])]
                if bad:
                    problems.append(f"episode {stats['episodes']} t = {t + dt:.3f}: non-finite outputs {bad[:5]}")
                    break
                p_im, p_em = y[idx["p_im_true"]] / p_amb, y[idx["p_em_true"]] / p_amb
                w = y[idx["omega_t"]]
                checks = [
                    (LIMITS["p_im_true"][0] <= p_im <= LIMITS["p_im_true"][1], f"p_im = {p_im:.4g} p_amb"),
                    (LIMITS["p_em_true"][0] <= p_em <= LIMITS["p_em_true"][1], f"p_em = {p_em:.4g} p_amb"),
                    (100 * RPM * (1 - 1e-12) <= w <= 200000 * RPM * (1 + 1e-12), f"omega_t = {w:.6g} rad/s"),
                ] + [(0.0 <= y[idx[nm]] <= 1.0, f"{nm} = {y[idx[nm]]:.6g}") for nm in UNIT_RANGE if nm in idx] \
                  + [(y[idx[nm]] > 0.0, f"{nm} = {y[idx[nm]]:.6g}") for nm in POSITIVE if nm in idx]
                for ok, what in checks:
                    if not ok:
                        problems.append(f"episode {stats['episodes']} t = {t + dt:.3f}: {what} outside its limits; "
                                        f"inputs {u}")
                if any(abs(x / lim - 1.0) < 1e-9 for x, lims in ((p_im, LIMITS["p_im_true"]),
                                                               (p_em, LIMITS["p_em_true"]),
                                                               (w, (100 * RPM, 200000 * RPM))) for lim in lims):
                    stats["at_limit_samples"] += 1
                stats["min_p_im"] = min(stats["min_p_im"], p_im)
                stats["max_p_im"] = max(stats["max_p_im"], p_im)
                stats["min_p_em"] = min(stats["min_p_em"], p_em)
                stats["max_p_em"] = max(stats["max_p_em"], p_em)
                stats["min_omega_t"] = min(stats["min_omega_t"], w / RPM)
                stats["max_omega_t"] = max(stats["max_omega_t"], w / RPM)
                if "lambda_O" in idx:
                    stats["min_lambda_O"] = min(stats["min_lambda_O"], y[idx["lambda_O"]])
                if len(problems) >= max_reports:
                    break
            errors = [m for m in f.messages if m[0] in ("Error", "Fatal")]
            if errors:
                problems.append(f"episode {stats['episodes']}: errors logged: {errors[:3]}")
        t_total += T
        if len(problems) >= max_reports:
            break
    if shared_dir:
        import shutil
        shutil.rmtree(shared_dir, ignore_errors=True)
    stats.update(simulated_seconds=round(stats["steps"] * dt, 6), wall_seconds=round(time.perf_counter() - wall0, 2),
                 seed=seed, dt=dt, problems=problems[:max_reports], n_problems=len(problems))
    return stats


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("fmu")
    ap.add_argument("--seconds", type=float, default=10000.0)
    ap.add_argument("--episode", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dt", type=float, default=0.05)
    ap.add_argument("--no-faults", action="store_true")
    a = ap.parse_args(argv)
    s = run(a.fmu, a.seconds, a.episode, a.seed, a.dt, faults=not a.no_faults)
    print(json.dumps(s, indent=1))
    return 0 if s["n_problems"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
