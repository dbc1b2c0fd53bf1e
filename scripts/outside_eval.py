#!/usr/bin/env python3
"""Outside evaluation of the packaged FMUs (fmus/DieselAirPath.fmu, fmus/AirPathFTC.fmu) against
the targets of issues #9 and #10, on seeded random cases that are not the grids of the in-repo
benchmarks (crates/ftc-design/examples/envelope.rs, diagnosis.rs).

The master is an own plain fmpy loop (Gauss-Seidel, controller first, 10 ms; the plant
initialised at the steady state of its initial inputs), independent of `dieselcosim`; with
`--check-rig K` the first K fault-free cases are also run through `dieselcosim.ClosedLoopRig`
and the two command traces compared (they must agree).

Case families (all drawn from `--seed`):

* conv  (#9): constant point n_e ~ U[1000, 2000] rpm, u_delta ~ U[50, 210] mg, plant start
  (u_egr, u_vgt) ~ U[0, 80] x U[20, 100] %, run twice: bumpless (u_egr_start/u_vgt_start = plant
  start) and default start positions; half of the cases with the issue's sensor noise. 20 s.
  Convergence time (x_egr within 0.01 and lambda_O within 0.05 of the controller's set-points,
  staying to the end), settled u_egr peak-to-peak over the last 8 s after removing the
  least-squares line (the envelope example's limit-cycle metric), false alarms.
* flow  (#9): constant point, bumpless from a random start, an EGR flow fault |d| ~ U[0.10, 0.20]
  or a VGT flow fault |d| ~ U[0.06, 0.12] (random sign) from 2 s, 20 s: settled u_egr p2p and the
  adaptive estimate's error (mean Delta_hat over the last 4 s).
* cycle (#9): a random drive, a new (n_e, u_delta) target every U[1, 3] s, half of them reached
  by a ramp over the segment, half by a step; the smoke limit applied (min(driver fuel,
  u_delta_max)); with and without sensor noise. False alarms, lambda_O min. Plus 60 s
  "corner-step" cycles (`--corner-cycles`): steps every U[1, 3] s between random corners of the
  envelope (1000/2000 rpm x 50/210 mg), the hardest steps the envelope allows.
* seq   (#9, `--seq K`): 2000 rpm / 50 mg for 10 s, a load step to 210 mg held U[2, 3.2] s, then
  a speed step to 1000 rpm (the corner-step cycles' false-alarm pattern, alone); smoke limit on.
* diag  (#10): every class (EGR/VGT flow, leak, EGR/VGT stuck, p_im/p_em/W_c bias), random
  magnitude (docs/diagnosis.md#benchmark ranges, random sign), random onset U[8, 15] s, random
  point, with noise; half with a u_delta step of 30 mg 1 s after the onset (as the benchmark),
  half without. Diagnosed class at the end vs injected, wrong-class flags after the onset,
  detection (diagnosis leaves NONE) and isolation (diagnosis = injected) times, estimate error,
  true x_egr / lambda_O tracking (last 3 s) under a sensor bias, fault/threshold ratio (largest
  |main residual| after the onset / its drift nu, docs/diagnosis.md#thresholds).

A false alarm is any of fault_egr, fault_vgt, fault_leak, fault_egr_stuck, fault_vgt_stuck,
fault_sensor_* raised or diagnosis != NONE in a run without fault.

    python scripts/outside_eval.py --seed 2027 --n 40 --alg all            # the full run (~4 min)
    python scripts/outside_eval.py --seed 7 --n 4 --alg CESTA_L2,ISM_ADAPTIVE,VGSTA [--quick]
    python scripts/outside_eval.py --only diag --case 12 --seed 7 --n 4 --alg CESTA_L2   # one case
"""

from __future__ import annotations

import argparse
import atexit
import json
import math
import pathlib
import shutil
import sys
import tempfile
import time
from ctypes import c_double, c_int, c_uint

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

ROOT = pathlib.Path(__file__).resolve().parents[1]
ALL_ALGS = ["CESTA_L2", "ISM_ADAPTIVE", "VGSTA", "STA", "CESTA", "ISM", "PI"]
DT = 0.01
SIGMA = np.array([500.0, 1000.0, 0.002])  # p_im [Pa], p_em [Pa], W_c [kg/s] (issue #9)
CLASSES = ["NONE", "EGR_FLOW", "VGT_FLOW", "EGR_LEAK", "EGR_STUCK", "VGT_STUCK", "SENSOR_P_IM", "SENSOR_P_EM",
           "SENSOR_W_C", "UNKNOWN"]
FAULT_CLASSES = CLASSES[1:9]
#: |magnitude| ranges of the diag cases (docs/diagnosis.md#benchmark, random slice).
DIAG_RANGES = {"EGR_FLOW": (0.15, 0.22), "VGT_FLOW": (0.10, 0.15), "EGR_LEAK": (0.012, 0.035),
               "EGR_STUCK": (1.0, 1.0), "VGT_STUCK": (1.0, 1.0), "SENSOR_P_IM": (4000.0, 7000.0),
               "SENSOR_P_EM": (7000.0, 10000.0), "SENSOR_W_C": (0.008, 0.013)}
PLANT_PARAM = {"EGR_FLOW": "fault_egr_flow", "VGT_FLOW": "fault_vgt_flow", "EGR_LEAK": "fault_egr_leak",
               "SENSOR_P_IM": "fault_p_im_bias", "SENSOR_P_EM": "fault_p_em_bias", "SENSOR_W_C": "fault_W_c_bias"}
#: main residual of a class (docs/diagnosis.md#thresholds) and its drift parameter.
MAIN_RES = {"EGR_FLOW": "egr", "EGR_LEAK": "egr", "EGR_STUCK": "egr", "VGT_FLOW": "vgt", "VGT_STUCK": "vgt",
            "SENSOR_P_EM": "vgt", "SENSOR_P_IM": "comp", "SENSOR_W_C": "comp"}
RES_IDX = {"comp": 1, "turbo": 2, "turbo_map": 3, "egr": 4, "vgt": 5}
ADAPTIVE = {"CESTA", "CESTA_L2", "ISM_ADAPTIVE"}

PLANT_TO_CTRL = ["p_im", "p_em", "W_c", "omega_t", "T_em"]
PLANT_LOG = PLANT_TO_CTRL + ["x_egr", "lambda_O"]
CTRL_REAL = ["u_egr", "u_vgt", "lambda_O_ref", "x_egr_ref", "Delta_hat_egr", "Delta_hat_vgt", "leak_hat_egr",
             "u_delta_max", "sensor_bias_hat", "diag_delta_egr", "diag_delta_vgt", "diag_leak", "diag_r_egr",
             "diag_r_vgt", "diag_r_comp"]
CTRL_BOOL = ["fault_egr", "fault_vgt", "fault_leak", "fault_egr_stuck", "fault_vgt_stuck", "fault_sensor_p_im",
             "fault_sensor_p_em", "fault_sensor_W_c", "sat_egr", "sat_vgt"]
ALARM_BOOLS = CTRL_BOOL[:8]


class Fmu:
    """One fmpy instance, variables by name, log messages collected."""

    def __init__(self, path: pathlib.Path, name: str, tmp: str) -> None:
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[str] = []
        self._cb = fmi2CallbackFunctions()
        self._cb.logger = fmi2CallbackLoggerTYPE(self._log)
        self._cb.allocateMemory = type(self._cb.allocateMemory)(0)
        self._cb.freeMemory = type(self._cb.freeMemory)(0)
        self._cb.stepFinished = type(self._cb.stepFinished)(0)
        self._cb.componentEnvironment = None
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(str(path), unzipdir=tempfile.mkdtemp(dir=tmp)),
                           modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.s.instantiate(callbacks=self._cb)

    def _log(self, env, name, status, category, message) -> None:  # noqa: ANN001
        if status >= 1:
            self.messages.append(message.decode(errors="replace"))

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def enum(self, var: str, item: str) -> int:
        for i, it in enumerate(self.vars[var].declaredType.items):
            if it.name == item:
                return int(it.value) if it.value is not None else i + 1
        raise KeyError(item)

    def set(self, **kv: float) -> None:
        for k, v in kv.items():
            t = self.vars[k].type
            if t == "Real":
                self.s.setReal([self.vr(k)], [float(v)])
            elif t == "Boolean":
                self.s.setBoolean([self.vr(k)], [bool(v)])
            else:
                self.s.setInteger([self.vr(k)], [int(v)])

    def get(self, *names: str) -> list[float]:
        return list(self.s.getReal([self.vr(n) for n in names]))


def arr(ct, names, f):  # noqa: ANN001, ANN201
    return (c_uint * len(names))(*[f.vr(n) for n in names]), (ct * len(names))()


class Master:
    """Both FMUs instantiated once, reset (fmi2Reset) between runs."""

    def __init__(self, fmu_dir: pathlib.Path) -> None:
        self.tmp = tempfile.mkdtemp(prefix="outside-eval-")
        atexit.register(shutil.rmtree, self.tmp, True)
        self.c = Fmu(fmu_dir / "AirPathFTC.fmu", "ctrl", self.tmp)
        self.p = Fmu(fmu_dir / "DieselAirPath.fmu", "plant", self.tmp)
        atexit.register(self.close)
        self.used = False
        self.diag_code = {it.name: (int(it.value) if it.value is not None else i + 1)
                          for i, it in enumerate(self.c.vars["diagnosis"].declaredType.items)}
        self.code_name = {v: k for k, v in self.diag_code.items()}
        # the drifts nu of the residuals: the parameters' start values (getReal is not allowed before
        # the initialization mode)
        self.nu = {r: float(self.c.vars[f"diag_drift[{i}]"].start) for r, i in RES_IDX.items()}

    def close(self) -> None:
        """Frees both instances and removes the extracted FMUs."""
        for f in (self.c, self.p):
            try:
                f.s.freeInstance()
            except Exception:  # noqa: BLE001 (already freed or never instantiated)
                pass
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run(self, alg: str, n_e: np.ndarray, ud: np.ndarray, plant_start: tuple[float, float] | None,
            bumpless: bool, noise_seed: int | None, smoke: bool, faults: dict[str, float]) -> dict:
        c, p = self.c, self.p
        if self.used:
            c.s.reset()
            p.s.reset()
        self.used = True
        n = len(n_e)
        noise = (np.random.default_rng(noise_seed).standard_normal((n + 1, 3)) * SIGMA
                 if noise_seed is not None else None)
        c.s.setupExperiment(startTime=0.0)
        cp = {"algorithm": c.enum("algorithm", alg), "n_e": n_e[0], "u_delta": ud[0]}
        if bumpless and plant_start is not None:
            cp.update(u_egr_start=plant_start[0], u_vgt_start=plant_start[1])
        c.set(**cp)
        c.s.enterInitializationMode()
        u0 = c.get("u_egr", "u_vgt")
        ps = plant_start if plant_start is not None else u0
        p.s.setupExperiment(startTime=0.0)
        p.set(n_e=n_e[0], u_delta=ud[0], u_egr=ps[0], u_vgt=ps[1], **faults)
        p.s.enterInitializationMode()
        p.s.exitInitializationMode()
        y0 = p.get(*PLANT_TO_CTRL)
        if noise is not None:
            y0 = [y + (noise[0, i] if i < 3 else 0.0) for i, y in enumerate(y0)]
        c.set(**dict(zip(PLANT_TO_CTRL, y0)))
        c.s.exitInitializationMode()

        p_vr, p_out = arr(c_double, PLANT_LOG, p)
        ci_vr, ci = arr(c_double, ["n_e", "u_delta"] + PLANT_TO_CTRL, c)
        cr_vr, cr = arr(c_double, CTRL_REAL, c)
        cb_vr, cb = arr(c_int, CTRL_BOOL, c)
        cd_vr, cd = arr(c_int, ["diagnosis_code"], c)
        pi_vr, pi = arr(c_double, ["n_e", "u_delta", "u_egr", "u_vgt"], p)
        gp, sp, dp = p.s.fmi2GetReal, p.s.fmi2SetReal, p.s.fmi2DoStep
        gc, sc, dc, gbc, gic = c.s.fmi2GetReal, c.s.fmi2SetReal, c.s.fmi2DoStep, c.s.fmi2GetBoolean, c.s.fmi2GetInteger
        pc, cc = p.s.component, c.s.component
        P = np.empty((n, len(PLANT_LOG)))  # plant outputs at t_k (the values the controller sampled)
        R = np.empty((n, len(CTRL_REAL)))
        B = np.empty((n, len(CTRL_BOOL)), dtype=bool)
        D = np.empty(n, dtype=int)
        U = np.empty(n)  # fuel applied to the plant
        dmax_idx = CTRL_REAL.index("u_delta_max")
        gp(pc, p_vr, len(PLANT_LOG), p_out)
        gc(cc, cr_vr, len(CTRL_REAL), cr)
        dmax_prev = cr[dmax_idx]
        for k in range(n):
            t = k * DT
            P[k] = p_out
            ci[0] = n_e[k]
            ci[1] = min(ud[k], dmax_prev) if smoke else ud[k]
            for j in range(5):
                ci[2 + j] = p_out[j]
            if noise is not None:
                ci[2] += noise[k + 1, 0]
                ci[3] += noise[k + 1, 1]
                ci[4] += noise[k + 1, 2]
            if sc(cc, ci_vr, 7, ci) or dc(cc, t, DT, 1):
                raise RuntimeError(f"controller failed at t = {t}: {c.messages[-3:]}")
            gc(cc, cr_vr, len(CTRL_REAL), cr)
            gbc(cc, cb_vr, len(CTRL_BOOL), cb)
            gic(cc, cd_vr, 1, cd)
            R[k] = cr
            B[k] = cb
            D[k] = cd[0]
            dmax_prev = cr[dmax_idx]
            pi[0] = n_e[k]
            pi[1] = min(ud[k], dmax_prev) if smoke else ud[k]
            pi[2] = cr[0]
            pi[3] = cr[1]
            U[k] = pi[1]
            if sp(pc, pi_vr, 4, pi) or dp(pc, t, DT, 1):
                raise RuntimeError(f"plant failed at t = {t}: {p.messages[-3:]}")
            gp(pc, p_vr, len(PLANT_LOG), p_out)
        c.s.terminate()
        p.s.terminate()
        r = {"t": np.arange(n) * DT, "diag": D, "u_delta": U}
        r.update({x: P[:, i] for i, x in enumerate(PLANT_LOG)})
        r.update({x: R[:, i] for i, x in enumerate(CTRL_REAL)})
        r.update({x: B[:, i] for i, x in enumerate(CTRL_BOOL)})
        return r


# ---------------------------------------------------------------------------------------------
# Metrics


def conv_time(r: dict) -> float:
    bad = (np.abs(r["x_egr"] - r["x_egr_ref"]) > 0.01) | (np.abs(r["lambda_O"] - r["lambda_O_ref"]) > 0.05)
    idx = np.nonzero(bad)[0]
    if len(idx) == 0:
        return 0.0
    if idx[-1] == len(bad) - 1:
        return math.inf
    return float(r["t"][idx[-1] + 1])


def settled_p2p(r: dict, window: float = 8.0) -> tuple[float, float]:
    """(peak-to-peak, RMS) of u_egr over the last `window` s after removing the least-squares
    line [%]."""
    t, u = r["t"], r["u_egr"]
    m = t >= t[-1] - window + 1e-9
    tt, uu = t[m], u[m]
    a, b = np.polyfit(tt, uu, 1)
    res = uu - (a * tt + b)
    return float(res.max() - res.min()), float(np.sqrt(np.mean(res ** 2)))


def alarms(r: dict, since: float = 0.0) -> tuple[float, float]:
    """(alarm seconds, first alarm time) over t >= since (first = nan without alarm)."""
    m = r["t"] >= since
    a = (r["diag"] != 1)
    for x in ALARM_BOOLS:
        a = a | r[x]
    a = a & m
    idx = np.nonzero(a)[0]
    return float(a.sum() * DT), (float(r["t"][idx[0]]) if len(idx) else math.nan)


# ---------------------------------------------------------------------------------------------
# Cases


def draw_cycle(rng: np.random.Generator, duration: float, corners: bool = False) -> tuple[np.ndarray, np.ndarray, list]:
    """A random drive sampled every DT: a new target every U[1, 3] s, reached by a ramp over the
    segment or by a step (50/50). corners: the targets are random corners of the envelope
    ({1000, 2000} rpm x {50, 210} mg, never the same twice in a row), all reached by steps."""
    n = int(round(duration / DT))
    t = np.arange(n) * DT
    corner_list = [(1000.0, 50.0), (1000.0, 210.0), (2000.0, 50.0), (2000.0, 210.0)]

    def target(prev: tuple[float, float] | None) -> tuple[float, float]:
        if not corners:
            return (rng.uniform(1000, 2000), rng.uniform(50, 210))
        while True:
            c = corner_list[int(rng.integers(4))]
            if c != prev:
                return c

    cur = target(None)
    segs = [(0.0, cur, cur, 0.0)]
    s = 0.0
    while True:
        s += rng.uniform(1.0, 3.0)
        if s >= duration:
            break
        nxt = target(cur)
        segs.append((s, cur, nxt, 0.0))
        cur = nxt
    # ramp durations: the segment's length for half of them
    out = []
    for i, (s0, a, b, _) in enumerate(segs):
        s1 = segs[i + 1][0] if i + 1 < len(segs) else duration
        ramp = (s1 - s0) if (i > 0 and rng.uniform() < 0.5 and not corners) else 0.0
        out.append((s0, a, b, ramp))
    ne, ud = np.empty(n), np.empty(n)
    for s0, a, b, ramp in out:
        m = t >= s0 - 1e-9
        f = np.clip((t[m] - s0) / ramp, 0.0, 1.0) if ramp > 0 else np.ones(m.sum())
        ne[m] = a[0] + f * (b[0] - a[0])
        ud[m] = a[1] + f * (b[1] - a[1])
    return ne, ud, out


def make_cases(seed: int, n: int, algs: list[str], quick: bool, cycle_s: float, cycles: int,
               corner_cycles: int = 0, seq_cases: int = 0) -> list[dict]:
    rng = np.random.default_rng(seed)
    cases = []

    def point() -> tuple[float, float]:
        return round(float(rng.uniform(1000, 2000)), 1), round(float(rng.uniform(50, 210)), 1)

    def start() -> tuple[float, float]:
        return round(float(rng.uniform(0, 80)), 1), round(float(rng.uniform(20, 100)), 1)

    for alg in algs:
        for i in range(n):
            pt, st = point(), start()
            ns = int(rng.integers(1 << 30)) if i % 2 else None
            for bumpless in (True, False):
                cases.append(dict(kind="conv", alg=alg, point=pt, start=st, bumpless=bumpless, noise=ns, dur=20.0))
        for i in range(max(1, n // 2)):
            pt, st = point(), start()
            if i % 2 == 0:
                f = {"fault_egr_flow": round(float(rng.choice([-1, 1]) * rng.uniform(0.10, 0.20)), 3),
                     "fault_egr_flow_time": 2.0}
            else:
                f = {"fault_vgt_flow": round(float(rng.choice([-1, 1]) * rng.uniform(0.06, 0.12)), 3),
                     "fault_vgt_flow_time": 2.0}
            cases.append(dict(kind="flow", alg=alg, point=pt, start=st, bumpless=True, noise=None, dur=20.0,
                              faults=f))
        for i in range(cycles):
            cases.append(dict(kind="cycle", alg=alg, cycle_seed=int(rng.integers(1 << 30)), dur=cycle_s,
                              noise=int(rng.integers(1 << 30)) if i % 2 == 0 else None))
        for i in range(corner_cycles):
            cases.append(dict(kind="cycle", alg=alg, cycle_seed=int(rng.integers(1 << 30)), dur=60.0,
                              noise=int(rng.integers(1 << 30)) if i % 2 == 0 else None, corners=True))
        for i in range(seq_cases):
            cases.append(dict(kind="seq", alg=alg, hold=round(float(rng.uniform(2.0, 3.2)), 2), dur=25.0,
                              noise=int(rng.integers(1 << 30)) if i % 2 == 1 else None))
        for cls in FAULT_CLASSES:
            for j in range(max(2, n // 4) if quick else max(2, n // 2)):
                lo, hi = DIAG_RANGES[cls]
                sign = 1.0 if (cls == "EGR_LEAK" or rng.uniform() < 0.5) else -1.0
                mag = round(sign * float(rng.uniform(lo, hi)), 5)
                t0 = round(float(rng.uniform(8.0, 15.0)), 2)
                pt = point()
                step = bool(j % 2 == 0)
                cases.append(dict(kind="diag", alg=alg, cls=cls, mag=mag, t0=t0, point=pt, step=step,
                                  noise=int(rng.integers(1 << 30)), dur=t0 + 10.0))
    for i, cs in enumerate(cases):
        cs["id"] = i
    return cases


def diag_faults(cs: dict) -> dict[str, float]:
    cls, mag, t0 = cs["cls"], cs["mag"], cs["t0"]
    if cls == "EGR_STUCK":
        return {"fault_egr_stuck_time": t0}
    if cls == "VGT_STUCK":
        return {"fault_vgt_stuck_time": t0}
    return {PLANT_PARAM[cls]: mag, PLANT_PARAM[cls] + "_time": t0}


def diag_drive(cs: dict) -> tuple[np.ndarray, np.ndarray]:
    n = int(round(cs["dur"] / DT))
    t = np.arange(n) * DT
    ne, d = cs["point"]
    ud = np.full(n, d)
    if cs["step"]:
        if cs["cls"] in ("EGR_STUCK", "VGT_STUCK"):
            up = cs["mag"] > 0
        else:
            up = d < 130.0
        d2 = min(d + 30.0, 210.0) if up else max(d - 30.0, 50.0)
        ud[t >= cs["t0"] + 1.0 - 1e-9] = d2
    return np.full(n, ne), ud


def run_case(m: Master, cs: dict) -> dict:
    k = cs["kind"]
    if k in ("conv", "flow"):
        n = int(round(cs["dur"] / DT))
        r = m.run(cs["alg"], np.full(n, cs["point"][0]), np.full(n, cs["point"][1]), tuple(cs["start"]),
                  cs["bumpless"], cs["noise"], False, cs.get("faults", {}))
        pp, prms = settled_p2p(r)
        late = r["t"] >= r["t"][-1] - 8.0 + 1e-9
        out = dict(conv=conv_time(r), p2p=pp, p2p_rms=prms,
                   x_dev_late=float(np.max(np.abs(r["x_egr"] - r["x_egr_ref"])[late])),
                   lam_dev_late=float(np.max(np.abs(r["lambda_O"] - r["lambda_O_ref"])[late])))
        if k == "conv":
            out["alarm_s"], out["first_alarm"] = alarms(r)
        else:
            f = cs["faults"]
            key, inj = (("Delta_hat_egr", f["fault_egr_flow"]) if "fault_egr_flow" in f
                        else ("Delta_hat_vgt", f["fault_vgt_flow"]))
            last = r["t"] >= r["t"][-1] - 4.0
            out["est_err"] = float(abs(np.mean(r[key][last]) - inj) / abs(inj))
            ok_cls = "EGR_FLOW" if "fault_egr_flow" in f else "VGT_FLOW"
            out["diagnosed"] = m.code_name.get(int(r["diag"][-1]), "?")
            out["diag_ok"] = out["diagnosed"] == ok_cls
            sat = r["sat_egr"] if ok_cls == "EGR_FLOW" else r["sat_vgt"]
            out["saturated"] = bool(2 * sat[last].sum() > last.sum())
        return out
    if k == "seq":
        n = int(round(cs["dur"] / DT))
        t = np.arange(n) * DT
        ne = np.where(t < 10.0 + cs["hold"] - 1e-9, 2000.0, 1000.0)
        ud = np.where(t < 10.0 - 1e-9, 50.0, 210.0)
        r = m.run(cs["alg"], ne, ud, None, True, cs["noise"], True, {})
        a, first = alarms(r)
        names = sorted(set(m.code_name.get(int(x), "?") for x in r["diag"]) - {"NONE"})
        return dict(alarm_s=a, first_alarm=first - 10.0 - cs["hold"] if a else math.nan, diagnoses=names,
                    lambda_min=float(r["lambda_O"].min()))
    if k == "cycle":
        ne, ud, _ = draw_cycle(np.random.default_rng(cs["cycle_seed"]), cs["dur"], cs.get("corners", False))
        r = m.run(cs["alg"], ne, ud, None, True, cs["noise"], True, {})
        a, first = alarms(r)
        a5, first5 = alarms(r, 5.0)
        lam = r["lambda_O"]
        return dict(alarm_s=a, first_alarm=first, alarm_s_after5=a5, lambda_min=float(lam.min()),
                    lambda_min_t1=float(lam[r["t"] > 1.0].min()),
                    lambda_below_s=float(np.sum(lam < 1.2) * DT),
                    fuel_cut_s=float(np.sum(r["u_delta"] < ud - 1e-9) * DT))
    # diag
    ne, ud = diag_drive(cs)
    r = m.run(cs["alg"], ne, ud, None, True, cs["noise"], False, diag_faults(cs))
    t, t0, cls = r["t"], cs["t0"], cs["cls"]
    code = m.diag_code
    after = t >= t0 - 1e-9
    names = np.array([m.code_name.get(int(x), "?") for x in r["diag"]])
    early = bool(np.any(names[~after] != "NONE")) or any(bool(np.any(r[x][~after])) for x in ALARM_BOOLS)
    det = np.nonzero(after & (r["diag"] != code["NONE"]))[0]
    iso = np.nonzero(after & (r["diag"] == code[cls]))[0]
    specific = after & (r["diag"] != code["NONE"]) & (r["diag"] != code["UNKNOWN"]) & (r["diag"] != code[cls])
    wrong = bool(np.any(specific)
                 | np.any(after & r["fault_egr"] & (cls != "EGR_FLOW"))
                 | np.any(after & r["fault_vgt"] & (cls != "VGT_FLOW"))
                 | np.any(after & r["fault_leak"] & (cls != "EGR_LEAK"))
                 | np.any(after & r["fault_egr_stuck"] & (cls != "EGR_STUCK"))
                 | np.any(after & r["fault_vgt_stuck"] & (cls != "VGT_STUCK"))
                 | np.any(after & r["fault_sensor_p_im"] & (cls != "SENSOR_P_IM"))
                 | np.any(after & r["fault_sensor_p_em"] & (cls != "SENSOR_P_EM"))
                 | np.any(after & r["fault_sensor_W_c"] & (cls != "SENSOR_W_C")))
    wrong_what = sorted(set(names[specific])) + [x for x in ALARM_BOOLS[:3] if np.any(after & r[x]) and
                                                 x != {"EGR_FLOW": "fault_egr", "VGT_FLOW": "fault_vgt",
                                                       "EGR_LEAK": "fault_leak"}.get(cls)]
    est = {"EGR_FLOW": "diag_delta_egr", "VGT_FLOW": "diag_delta_vgt", "EGR_LEAK": "diag_leak"}.get(
        cls, "sensor_bias_hat" if cls.startswith("SENSOR") else None)
    last = t >= t[-1] - 3.0
    est_err = float(abs(r[est][-1] - cs["mag"]) / abs(cs["mag"])) if est else math.nan
    res_name = MAIN_RES[cls]
    rr = np.abs(r[f"diag_r_{res_name}"][after])
    nu = m.nu[res_name]
    big = np.nonzero(rr >= 1.5 * nu)[0]
    sat = r["sat_vgt"] if cls.startswith("VGT") else r["sat_egr"]
    out = dict(diagnosed=names[-1], early=early, wrong=wrong, wrong_what=wrong_what,
               t_det=float(t[det[0]] - t0) if len(det) else math.nan,
               t_iso=float(t[iso[0]] - t0) if len(iso) else math.nan,
               est_err=est_err, ratio=float(rr.max() / nu), t_big=float(big[0] * DT) if len(big) else math.nan,
               saturated=bool(2 * sat[last].sum() > last.sum()),
               x_err=float(abs(np.mean((r["x_egr"] - r["x_egr_ref"])[last]))),
               lam_err=float(abs(np.mean((r["lambda_O"] - r["lambda_O_ref"])[last]))))
    if len(iso):
        w = t >= t0 + out["t_iso"] + 3.0
        if np.any(w):
            out["x_err_max"] = float(np.max(np.abs(r["x_egr"] - r["x_egr_ref"])[w]))
            out["lam_err_max"] = float(np.max(np.abs(r["lambda_O"] - r["lambda_O_ref"])[w]))
    return out


# ---------------------------------------------------------------------------------------------
# Cross-check against dieselcosim.ClosedLoopRig


class _Drive:
    def __init__(self, ne: np.ndarray, ud: np.ndarray, segs: list) -> None:
        self.ne, self.ud, self.duration, self.segs = ne, ud, len(ne) * DT, segs

    def at(self, t: float) -> tuple[float, float]:
        k = min(int(round(t / DT)), len(self.ne) - 1)
        return float(self.ne[k]), float(self.ud[k])

    def starts(self) -> list[float]:
        return [s[0] for s in self.segs]


def check_rig(m: Master, cases: list[dict], k: int) -> list[str]:
    sys.path.insert(0, str(ROOT / "python"))
    from dieselcosim.cosim import ClosedLoopRig

    lines = []
    picked = ([c for c in cases if c["kind"] == "conv"][:k] + [c for c in cases if c["kind"] == "cycle"][:k])
    with ClosedLoopRig(ROOT / "fmus/DieselAirPath.fmu", ROOT / "fmus/AirPathFTC.fmu") as rig:
        for cs in picked:
            if cs["kind"] == "conv":
                n = int(round(cs["dur"] / DT))
                ne, ud = np.full(n, cs["point"][0]), np.full(n, cs["point"][1])
                segs = [(0.0,)]
                cp = dict(u_egr_start=cs["start"][0], u_vgt_start=cs["start"][1]) if cs["bumpless"] else {}
                ps, smoke = cs["start"], False
                mine = m.run(cs["alg"], ne, ud, tuple(cs["start"]), cs["bumpless"], cs["noise"], False, {})
            else:
                ne, ud, segs = draw_cycle(np.random.default_rng(cs["cycle_seed"]), cs["dur"], cs.get("corners", False))
                cp, ps, smoke = {}, None, True
                mine = m.run(cs["alg"], ne, ud, None, True, cs["noise"], True, {})
            r = rig.run(cs["alg"], "F0", drive=_Drive(ne, ud, segs), controller_params=cp, noise_seed=cs["noise"],
                        smoke_limit=smoke, plant_start=ps)
            n = len(ne)
            du = float(np.max(np.abs(r["u_egr"][:n] - mine["u_egr"])))
            dl = float(np.max(np.abs(r["lambda_O"][:n] - mine["lambda_O"])))
            lines.append(f"case {cs['id']} ({cs['kind']}, {cs['alg']}): max |u_egr rig - own| = {du:.3g} %, "
                         f"max |lambda_O rig - own| = {dl:.3g}"
                         + (f"; convergence {conv_time(mine):.2f} s (own) / {conv_time(r):.2f} s (rig)"
                            if cs["kind"] == "conv" else ""))
    return lines


# ---------------------------------------------------------------------------------------------
# Report


def q(v: list[float], p: float) -> float:
    v = [x for x in v if not (isinstance(x, float) and math.isnan(x))]
    if not v:
        return math.nan
    return float(np.quantile(v, p, method="nearest")) if all(math.isfinite(x) for x in v) else (
        float(sorted(v)[int(round((len(v) - 1) * p))]))


def fmt(x: float, d: int = 2) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return "∞" if x == math.inf else f"{x:.{d}f}"


def summary(cases: list[dict], res: dict[int, dict], algs: list[str]) -> list[str]:
    """One row per algorithm: the worst value of every target."""
    L = ["| alg | conv bumpless max s (≤ 3), clean / noise | conv default max s (≤ 5), clean / noise | "
         "p2p max % clean (≤ 2) / noise / fault (≤ 3) | FA runs (const / cycles) | λ_O min (≥ 1.2) | "
         "#10 correct % all / with step (≥ 95) | wrong-class % (≤ 2) | det p95 s (≤ 2) | iso p95 s (≤ 3) |",
         "|" + "---|" * 10]

    def of(alg: str, kind: str, **kw: object) -> list[dict]:
        return [res[c["id"]] for c in cases if c["alg"] == alg and c["kind"] == kind and c["id"] in res
                and all((c.get(k) is not None) == v if k == "noise" else c.get(k) == v for k, v in kw.items())]

    def mx(v: list[float]) -> str:
        return fmt(max(v)) if v else "–"

    for alg in algs:
        cb = [[r["conv"] for r in of(alg, "conv", bumpless=True, noise=nz)] for nz in (False, True)]
        cd = [[r["conv"] for r in of(alg, "conv", bumpless=False, noise=nz)] for nz in (False, True)]
        pc = [r["p2p"] for r in of(alg, "conv", noise=False) if r["conv"] <= 12.0]
        pn = [r["p2p"] for r in of(alg, "conv", noise=True)]
        pf = [r["p2p"] for r in of(alg, "flow")]
        fa_c = sum(r["alarm_s"] > 0 for r in of(alg, "conv"))
        cy = of(alg, "cycle")
        fa_y = sum(r["alarm_s"] > 0 for r in cy)
        lm = min((r["lambda_min"] for r in cy), default=math.nan)
        dg = [(c, res[c["id"]]) for c in cases if c["alg"] == alg and c["kind"] == "diag" and c["id"] in res]
        ok = [r["diagnosed"] == c["cls"] for c, r in dg]
        oks = [r["diagnosed"] == c["cls"] for c, r in dg if c["step"]]
        wr = [r["wrong"] for _, r in dg]
        det = [r["t_det"] for c, r in dg if not c["cls"].endswith("STUCK")]
        iso = [r["t_iso"] for c, r in dg if not c["cls"].endswith("STUCK")]
        pct = (lambda v: f"{100 * sum(v) / len(v):.1f}" if v else "–")  # noqa: E731
        L.append(f"| {alg} | {mx(cb[0])} / {mx(cb[1])} | {mx(cd[0])} / {mx(cd[1])} | {mx(pc)} / {mx(pn)} / {mx(pf)} | "
                 f"{fa_c}/{len(of(alg, 'conv'))} / {fa_y}/{len(cy)} | {fmt(lm, 3)} | {pct(ok)} / {pct(oks)} | "
                 f"{pct(wr)} | {fmt(q(det, .95))} | {fmt(q(iso, .95))} |")
    L.append("\n(det/iso p95 over the non-stuck classes; a run never detected/isolated is left out of the "
             "quantile and counted in the per-class tables.)")
    return L


def report(cases: list[dict], res: dict[int, dict], algs: list[str], argv: str) -> str:
    L = ["\n## Summary (worst case per target)\n"] + summary(cases, res, algs)
    fails: list[tuple[str, dict, str]] = []
    for alg in algs:
        L.append(f"\n## {alg}\n")
        cv = [c for c in cases if c["alg"] == alg and c["kind"] == "conv" and c["id"] in res]
        fl = [c for c in cases if c["alg"] == alg and c["kind"] == "flow" and c["id"] in res]
        cy = [c for c in cases if c["alg"] == alg and c["kind"] == "cycle" and c["id"] in res]
        dg = [c for c in cases if c["alg"] == alg and c["kind"] == "diag" and c["id"] in res]
        sq = [c for c in cases if c["alg"] == alg and c["kind"] == "seq" and c["id"] in res]
        L.append("| #9 target | measured | pass |")
        L.append("|---|---|---|")
        for noisy in (False, True):
            for bl, lim in ((True, 3.0), (False, 5.0)):
                sub = [c for c in cv if c["bumpless"] == bl and (c["noise"] is not None) == noisy]
                v = [res[c["id"]]["conv"] for c in sub]
                if not v:
                    continue
                nf = sum(x > lim for x in v)
                L.append(f"| convergence {'bumpless' if bl else 'default start'} ≤ {lim:g} s, "
                         f"{'with' if noisy else 'without'} noise | p50 {fmt(q(v, .5))}, max {fmt(max(v))} s; "
                         f"{nf}/{len(v)} over | {'yes' if nf == 0 else 'NO'} |")
                for c in sub:
                    if res[c["id"]]["conv"] > lim:
                        fails.append((f"conv_{'bumpless' if bl else 'default'}_{'noise' if noisy else 'clean'}", c,
                                      f"conv {fmt(res[c['id']]['conv'])} s"))
        v = [res[c["id"]]["p2p"] for c in cv if c["noise"] is None and res[c["id"]]["conv"] <= 12.0]
        if v:
            nf = sum(x > 2.0 for x in v)
            L.append(f"| settled u_egr p2p ≤ 2 % (no fault, no noise, converged by 12 s) | p50 {fmt(q(v, .5))}, "
                     f"max {fmt(max(v))} %; {nf}/{len(v)} over | {'yes' if nf == 0 else 'NO'} |")
            for c in cv:
                if c["noise"] is None and res[c["id"]]["conv"] <= 12.0 and res[c["id"]]["p2p"] > 2.0:
                    fails.append(("p2p_nofault", c, f"p2p {fmt(res[c['id']]['p2p'])} %"))
        sub = [c for c in cv if c["noise"] is not None]
        if sub:
            v = [res[c["id"]]["p2p"] for c in sub]
            w = [res[c["id"]]["p2p_rms"] for c in sub]
            nf = sum(x > 2.0 for x in v)
            L.append(f"| settled u_egr p2p ≤ 2 % with the sensor noise (no fault) | p50 {fmt(q(v, .5))}, max "
                     f"{fmt(max(v))} % (RMS p50 {fmt(q(w, .5))}, max {fmt(max(w))} %); {nf}/{len(v)} over | "
                     f"{'yes' if nf == 0 else 'NO'} |")
            xd = [res[c["id"]]["x_dev_late"] for c in sub]
            ld = [res[c["id"]]["lam_dev_late"] for c in sub]
            L.append(f"| (info) with noise, true max abs(x_egr − x^d) / abs(λ_O − λ^d) over the last 8 s | "
                     f"p50 {q(xd, .5):.4f}, max {max(xd):.4f} ({sum(x > 0.01 for x in xd)}/{len(xd)} > 0.01) / "
                     f"p50 {q(ld, .5):.3f}, max {max(ld):.3f} ({sum(x > 0.05 for x in ld)}/{len(ld)} > 0.05) | |")
        v = [res[c["id"]]["p2p"] for c in fl]
        if v:
            nf = sum(x > 3.0 for x in v)
            L.append(f"| settled u_egr p2p ≤ 3 % under flow fault | p50 {fmt(q(v, .5))}, max {fmt(max(v))} %; "
                     f"{nf}/{len(v)} over | {'yes' if nf == 0 else 'NO'} |")
            ok = [res[c["id"]]["diag_ok"] for c in fl]
            pos_egr = [res[c["id"]]["diag_ok"] for c in fl if c["faults"].get("fault_egr_flow", 0.0) > 0]
            L.append(f"| (info) flow fault at a constant point isolated (diagnosis at 20 s) | {sum(ok)}/{len(ok)} "
                     f"(EGR over-flow: {sum(pos_egr)}/{len(pos_egr)}) | |")
            for c in fl:
                if res[c["id"]]["p2p"] > 3.0:
                    fails.append(("p2p_fault", c, f"p2p {fmt(res[c['id']]['p2p'])} %"))
            if alg in ADAPTIVE:
                v = [res[c["id"]]["est_err"] * 100 for c in fl if not res[c["id"]]["saturated"]]
                if v:
                    nf = sum(x > 5.0 for x in v)
                    L.append(f"| Δ̂ within 5 % (flow faults, actuator not saturated) | p50 {fmt(q(v, .5))}, "
                             f"max {fmt(max(v))} %; {nf}/{len(v)} over | {'yes' if nf == 0 else 'NO'} |")
                    for c in fl:
                        if not res[c["id"]]["saturated"] and res[c["id"]]["est_err"] > 0.05:
                            fails.append(("flow_estimate", c, f"Δ̂ err {100 * res[c['id']]['est_err']:.1f} %"))
        nfa = [c for c in cv if res[c["id"]]["alarm_s"] > 0]
        L.append(f"| zero false alarms, constant points (with/without noise) | {len(nfa)}/{len(cv)} runs with alarm, "
                 f"{sum(res[c['id']]['alarm_s'] for c in cv):.2f} s | {'yes' if not nfa else 'NO'} |")
        for c in nfa:
            r = res[c["id"]]
            fails.append(("FA_constant", c, f"alarm {r['alarm_s']:.2f} s from {r['first_alarm']:.2f} s"))
        for noisy, corner in ((False, False), (True, False), (False, True), (True, True)):
            sub = [c for c in cy if (c["noise"] is not None) == noisy and c.get("corners", False) == corner]
            if not sub:
                continue
            nfa = [c for c in sub if res[c["id"]]["alarm_s"] > 0]
            L.append(f"| zero false alarms, {'corner-step' if corner else 'random'} cycle "
                     f"{'with' if noisy else 'without'} noise ({len(sub)}×"
                     f"{sub[0]['dur']:g} s) | {len(nfa)}/{len(sub)} runs, "
                     f"{sum(res[c['id']]['alarm_s'] for c in sub):.2f} s "
                     f"({sum(res[c['id']]['alarm_s_after5'] for c in sub):.2f} s after 5 s) | "
                     f"{'yes' if not nfa else 'NO'} |")
            for c in nfa:
                fails.append(("FA_cycle", c, f"alarm {res[c['id']]['alarm_s']:.2f} s, first at "
                              f"{res[c['id']]['first_alarm']:.2f} s"))
        if sq:
            nfa = [c for c in sq if res[c["id"]]["alarm_s"] > 0]
            L.append(f"| zero false alarms, step sequence 2000/50 → 2000/210 (2–3.2 s) → 1000/210 | "
                     f"{len(nfa)}/{len(sq)} runs, {sum(res[c['id']]['alarm_s'] for c in sq):.2f} s | "
                     f"{'yes' if not nfa else 'NO'} |")
            for c in nfa:
                r = res[c["id"]]
                fails.append(("FA_seq", c, f"alarm {r['alarm_s']:.2f} s from {r['first_alarm']:+.2f} s after the speed "
                              f"step, {','.join(r['diagnoses'])}"))
        for corner in (False, True):
            sub = [c for c in cy if c.get("corners", False) == corner]
            if not sub:
                continue
            lm = min(res[c["id"]]["lambda_min"] for c in sub)
            below = sum(res[c["id"]]["lambda_below_s"] for c in sub)
            L.append(f"| λ_O ≥ 1.2 with the smoke limit ({'corner-step' if corner else 'random'} cycles) | min "
                     f"{lm:.3f} (t > 1 s: {min(res[c['id']]['lambda_min_t1'] for c in sub):.3f}), {below:.2f} s "
                     f"below | {'yes' if lm >= 1.2 else 'NO'} |")
        if cy:
            for c in cy:
                if res[c["id"]]["lambda_min"] < 1.2:
                    fails.append(("lambda_min", c, f"λ_O min {res[c['id']]['lambda_min']:.3f}, "
                                  f"{res[c['id']]['lambda_below_s']:.2f} s below 1.2"))
        if dg:
            L.append("")
            L.append("| #10 class | runs | correct | wrong-class | det p50/p95/max s | iso p50/p95/max s | "
                     "est err max % | ratio min | correct with step / without |")
            L.append("|---|---|---|---|---|---|---|---|---|")
            for cls in FAULT_CLASSES:
                s = [c for c in dg if c["cls"] == cls]
                if not s:
                    continue
                rs = [res[c["id"]] for c in s]
                ok = sum(r["diagnosed"] == cls for r in rs)
                wr = sum(r["wrong"] for r in rs)
                det = [r["t_det"] for r in rs]
                iso = [r["t_iso"] for r in rs]
                est = [100 * r["est_err"] for r in rs if r["diagnosed"] == cls and not r["saturated"]]
                ws = [r["diagnosed"] == cls for c, r in zip(s, rs) if c["step"]]
                wo = [r["diagnosed"] == cls for c, r in zip(s, rs) if not c["step"]]
                nd = sum(math.isnan(x) for x in det)
                ni = sum(math.isnan(x) for x in iso)
                L.append(f"| {cls} | {len(s)} | {ok} | {wr} | {fmt(q(det, .5))}/{fmt(q(det, .95))}/"
                         f"{fmt(max([x for x in det if not math.isnan(x)], default=math.nan))}"
                         f"{f' ({nd} never)' if nd else ''} | {fmt(q(iso, .5))}/{fmt(q(iso, .95))}/"
                         f"{fmt(max([x for x in iso if not math.isnan(x)], default=math.nan))}"
                         f"{f' ({ni} never)' if ni else ''} | {fmt(max(est, default=math.nan), 1)} | "
                         f"{fmt(min(r['ratio'] for r in rs), 1)} | {sum(ws)}/{len(ws)} / {sum(wo)}/{len(wo)} |")
            rs = [res[c["id"]] for c in dg]
            tot_ok = sum(res[c["id"]]["diagnosed"] == c["cls"] for c in dg)
            qual = [c for c in dg if res[c["id"]]["ratio"] >= 1.5]
            q_ok = sum(res[c["id"]]["diagnosed"] == c["cls"] for c in qual)
            st = [c for c in dg if c["step"]]
            st_ok = sum(res[c["id"]]["diagnosed"] == c["cls"] for c in st)
            ns = [c for c in dg if not c["step"]]
            ns_ok = sum(res[c["id"]]["diagnosed"] == c["cls"] for c in ns)
            L.append(f"\n#10 totals: correct {tot_ok}/{len(dg)} = {100 * tot_ok / len(dg):.1f} % (target ≥ 95 %; "
                     f"with the u_delta step {st_ok}/{len(st)} = {100 * st_ok / max(1, len(st)):.1f} %, without "
                     f"{ns_ok}/{len(ns)} = {100 * ns_ok / max(1, len(ns)):.1f} %), "
                     f"ratio ≥ 1.5: {q_ok}/{len(qual)} = {100 * q_ok / max(1, len(qual)):.1f} %; wrong-class "
                     f"{sum(r['wrong'] for r in rs)}/{len(dg)} = {100 * sum(r['wrong'] for r in rs) / len(dg):.1f} % "
                     f"(≤ 2 %); alarm before onset in {sum(r['early'] for r in rs)} runs")
            sb = [c for c in dg if c["cls"].startswith("SENSOR") and res[c["id"]]["diagnosed"] == c["cls"]]
            if sb:
                bad = [c for c in sb if res[c["id"]]["x_err"] > 0.015 or res[c["id"]]["lam_err"] > 0.08]
                L.append(f"#10 tracking under an isolated sensor bias (last 3 s mean): "
                         f"{len(sb) - len(bad)}/{len(sb)} within x 0.015 / λ 0.08; worst x "
                         f"{max(res[c['id']]['x_err'] for c in sb):.4f}, "
                         f"λ {max(res[c['id']]['lam_err'] for c in sb):.3f}")
                for c in bad:
                    fails.append(("sensor_tracking", c, f"x err {res[c['id']]['x_err']:.4f}, λ err "
                                  f"{res[c['id']]['lam_err']:.3f}"))
            for c in dg:
                r = res[c["id"]]
                why = []
                if r["diagnosed"] != c["cls"]:
                    why.append(f"diagnosed {r['diagnosed']}")
                if r["wrong"]:
                    why.append(f"wrong-class {','.join(r['wrong_what'])}")
                if r["early"]:
                    why.append("alarm before onset")
                if not math.isnan(r["t_det"]) and r["t_det"] > 2.0:
                    why.append(f"detection {r['t_det']:.2f} s")
                if not math.isnan(r["t_iso"]) and r["t_iso"] > 3.0:
                    why.append(f"isolation {r['t_iso']:.2f} s")
                est_lim = 0.10 if c["cls"] == "EGR_LEAK" else 0.05
                if (r["diagnosed"] == c["cls"] and not r["saturated"] and not math.isnan(r["est_err"])
                        and r["est_err"] > est_lim):
                    why.append(f"estimate err {100 * r['est_err']:.1f} %")
                if why:
                    fails.append((f"diag_{c['cls']}", c, "; ".join(why) + f" (ratio {r['ratio']:.1f}, t_big "
                                  f"{fmt(r['t_big'])})"))
    L.append("\n## Failing cases\n")
    L.append(f"(reproduce one: `{argv} --case ID`)\n")
    for kind in sorted(set(f[0] for f in fails)):
        L.append(f"\n### {kind}\n")
        for _, c, why in fails:
            if _ != kind:
                continue
            desc = {k: v for k, v in c.items() if k not in ("id",)}
            L.append(f"- case {c['id']}: {why} — {json.dumps(desc)}")
    return "\n".join(L)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--n", type=int, default=4, help="cases per family and algorithm (see the docstring)")
    ap.add_argument("--alg", default="CESTA_L2,ISM_ADAPTIVE,VGSTA", help="comma list or 'all'")
    ap.add_argument("--quick", action="store_true", help="fewer diag and cycle cases, 60 s cycles")
    ap.add_argument("--cycle-s", type=float, default=None, help="cycle duration [s] (default 300, quick 60)")
    ap.add_argument("--cycles", type=int, default=4, help="random cycles per algorithm (half with noise)")
    ap.add_argument("--corner-cycles", type=int, default=6,
                    help="60 s cycles of steps between the envelope's corners per algorithm (half with noise)")
    ap.add_argument("--seq", type=int, default=0,
                    help="step-sequence cases per algorithm: 2000/50 for 10 s, 2000/210 for U[2, 3.2] s, then "
                    "1000/210 (half with noise)")
    ap.add_argument("--only", default=None, help="comma list of families: conv,flow,cycle,diag")
    ap.add_argument("--case", type=int, default=None, help="run only this case id (prints its result)")
    ap.add_argument("--check-rig", type=int, default=0, help="cross-check K conv and K cycle cases with the rig")
    ap.add_argument("--fmu-dir", default=str(ROOT / "fmus"))
    ap.add_argument("--json", default=None, help="write all results to this file")
    a = ap.parse_args()
    algs = ALL_ALGS if a.alg == "all" else a.alg.split(",")
    cycle_s = a.cycle_s or (60.0 if a.quick else 300.0)
    cases = make_cases(a.seed, a.n, algs, a.quick, cycle_s, a.cycles, a.corner_cycles, a.seq)
    if a.only:
        fam = set(a.only.split(","))
        cases_run = [c for c in cases if c["kind"] in fam]
    else:
        cases_run = cases
    if a.case is not None:
        cases_run = [c for c in cases if c["id"] == a.case]
    argv = "python scripts/outside_eval.py " + " ".join(
        x for x in [f"--seed {a.seed}", f"--n {a.n}", f"--alg {a.alg}", "--quick" if a.quick else "",
                    f"--cycle-s {a.cycle_s:g}" if a.cycle_s else "", f"--cycles {a.cycles}",
                    f"--corner-cycles {a.corner_cycles}",
                    f"--seq {a.seq}" if a.seq else ""] if x)
    m = Master(pathlib.Path(a.fmu_dir))
    res: dict[int, dict] = {}
    t_all = time.perf_counter()
    for i, cs in enumerate(cases_run):
        t1 = time.perf_counter()
        res[cs["id"]] = run_case(m, cs)
        print(f"[{i + 1}/{len(cases_run)}] case {cs['id']} {cs['kind']} {cs['alg']} "
              f"{cs.get('cls', '')} {time.perf_counter() - t1:.1f} s: "
              + json.dumps({k: (round(v, 4) if isinstance(v, float) else v) for k, v in res[cs["id"]].items()}),
              file=sys.stderr, flush=True)
    print(f"# Outside evaluation: {argv}\n\n{len(res)} runs, {time.perf_counter() - t_all:.0f} s wall")
    if a.check_rig:
        print("\n## Cross-check with dieselcosim.ClosedLoopRig\n")
        for line in check_rig(m, cases, a.check_rig):
            print("- " + line)
    print(report(cases, res, algs, argv))
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps({"cases": cases, "results": res}, default=str, indent=1))


if __name__ == "__main__":
    main()
