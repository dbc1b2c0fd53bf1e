#!/usr/bin/env python3
"""One side of the FMU-state-across-processes test (issue #4, part 6), for any FMI 2.0 CS FMU
that can serialize its state.

    python fmu_state_proc.py save FMU --state OUT.bin --traj OUT.npy [--set NAME=V]...
                                      [--steps N] [--then NAME=V]... [--continue M] [--dt H]
        instantiate, setup, start values (--set), initialize, N steps, then the --then values,
        fmi2GetFMUstate + fmi2SerializeFMUstate into OUT.bin; then M more steps, writing every
        Real output after every step into OUT.npy.

    python fmu_state_proc.py load FMU --state IN.bin --traj OUT.npy [--continue M] [--dt H]
                                      [--init | --no-init] [--set NAME=V]...
        instantiate (and, with --init, initialize with other --set values), then
        fmi2DeSerializeFMUstate + fmi2SetFMUstate from IN.bin, read the time with
        fmi2GetRealStatus(fmi2LastSuccessfulTime), M steps, Real outputs into OUT.npy.

The FMU is unpacked into a fresh folder of its own in each process.
"""

from __future__ import annotations

import argparse
import ctypes
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))

from dieselcosim import Fmu  # noqa: E402

fmi2LastSuccessfulTime = 2


def parse_sets(items):
    out = {}
    for it in items or []:
        k, v = it.split("=", 1)
        out[k] = {"true": True, "false": False}.get(v, None)
        if out[k] is None:
            out[k] = float(v)
    return out


def real_outputs(f):
    return [v.valueReference for v in f.md.modelVariables if v.causality == "output" and v.type == "Real"]


def trajectory(f, t0, n, dt):
    vrs = real_outputs(f)
    rows = np.empty((n, len(vrs)))
    t = t0
    for k in range(n):
        f.slave.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        t = t0 + (k + 1) * dt
        rows[k] = f.get_reals(vrs)
    return rows


def last_time(f):
    v = ctypes.c_double(float("nan"))
    f.slave.fmi2GetRealStatus(f.slave.component, fmi2LastSuccessfulTime, ctypes.byref(v))
    return v.value


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["save", "load"])
    ap.add_argument("fmu")
    ap.add_argument("--state", required=True)
    ap.add_argument("--traj", required=True)
    ap.add_argument("--set", action="append")
    ap.add_argument("--then", action="append")
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--continue", dest="cont", type=int, default=100)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--init", dest="init", action="store_true", default=True)
    ap.add_argument("--no-init", dest="init", action="store_false")
    a = ap.parse_args(argv)
    with Fmu(a.fmu, f"proc-{a.mode}") as f:
        if a.mode == "save":
            f.initialize(0.0, **parse_sets(a.set))
            trajectory(f, 0.0, a.steps, a.dt)
            if a.then:
                f.set(**parse_sets(a.then))
            st = f.slave.getFMUstate()
            blob = bytes(f.slave.serializeFMUstate(st))
            f.slave.freeFMUstate(st)
            pathlib.Path(a.state).write_bytes(blob)
            t0 = last_time(f)
            rows = trajectory(f, t0, a.cont, a.dt)
        else:
            if a.init:
                f.initialize(0.0, **parse_sets(a.set))
                trajectory(f, 0.0, 7, a.dt)  # somewhere else entirely
            blob = pathlib.Path(a.state).read_bytes()
            st = f.slave.deSerializeFMUstate(blob)
            f.slave.setFMUstate(st)
            f.slave.freeFMUstate(st)
            t0 = last_time(f)
            rows = trajectory(f, t0, a.cont, a.dt)
        np.save(a.traj, rows)
    print(f"{a.mode}: state of {len(blob)} bytes, t0 = {t0!r}, {rows.shape[0]} steps x {rows.shape[1]} outputs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
