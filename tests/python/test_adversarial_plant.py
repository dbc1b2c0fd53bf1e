"""Regression tests, on the packaged FMUs through their C API (fmpy/ctypes), for the defects an
independent adversarial harness found (issue 7): fmi2Warning without a logger call, foreign FMU
states, huge array lengths, status queries in the error state, large absolute times, parameter
values that made outputs non-finite, and the cost of initialization with the smallest h_max."""

import ctypes
import math
import subprocess
import sys
import textwrap
import time

import pytest

from dieselcosim import Fmu, FmiError
from fmu_tools import fmu_path

CASE1 = dict(n_e=1500.0, u_delta=110.0, u_egr=80.0, u_vgt=75.0)
fmi2Error = 3
fmi2LastSuccessfulTime = 2
fmi2Terminated = 3


def test_every_warning_calls_the_logger_with_logging_off(plant_fmu):
    """FMI 2.0 §2.1.3: fmi2Warning means the logger was called. With loggingOn = false the
    once-only out-of-range input warning used to be returned without a message (used up unseen)."""
    with Fmu(plant_fmu, "warn", logging_on=False) as f:
        f.initialize(0.0, **CASE1)
        f.messages.clear()
        f.set(u_egr=150.0)  # saturated to 100 %, fmi2Warning (not raised by fmpy)
        warnings = [m for m in f.messages if m[0] == "Warning"]
        assert len(warnings) == 1 and "u_egr" in warnings[0][2], f.messages
        f.step(0.01)


def test_fmu_states_of_the_other_fmu_are_refused_in_one_process(plant_fmu, ctrl_fmu):
    """Both FMUs in one process: an FMU state of one passed to the other's fmi2SetFMUstate is
    refused from its header alone (valgrind reported a read 8 bytes past the allocation)."""
    with Fmu(plant_fmu, "p", logging_on=True) as p, Fmu(ctrl_fmu, "c", logging_on=True) as c:
        p.initialize(0.0, **CASE1)
        c.initialize(0.0)
        sp, sc = p.slave.getFMUstate(), c.slave.getFMUstate()
        with pytest.raises(FmiError):
            c.slave.setFMUstate(sp)
        assert any(m[0] == "Error" and "FMU state" in m[2] for m in c.messages), c.messages
        with pytest.raises(FmiError):
            p.slave.setFMUstate(sc)
        # Each still works with its own state after reset.
        p.slave.reset()
        p.slave.setFMUstate(sp)
        p.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        p.slave.freeFMUstate(sp)
        c.slave.reset()
        c.slave.setFMUstate(sc)
        c.slave.freeFMUstate(sc)


HUGE_NVR = r"""
import ctypes, sys
sys.path[:0] = {paths!r}
from dieselcosim import Fmu
from ctypes import c_size_t, c_uint, c_double, c_int, c_char_p
with Fmu({fmu!r}, "huge", logging_on=False) as f:
    f.initialize(0.0)
    dll, c = f.slave.dll, f.slave.component
    n = c_size_t(1 << 40)
    vr, dv, iv = (c_uint * 1)(0), (c_double * 1)(0.0), (c_int * 1)(0)
    out = []
    for fn, val in [("fmi2SetReal", dv), ("fmi2GetBoolean", iv), ("fmi2SetBoolean", iv), ("fmi2SetInteger", iv)]:
        f.slave.reset(); f.initialize(0.0)
        g = getattr(dll, fn)
        g.argtypes = [ctypes.c_void_p, ctypes.c_void_p, c_size_t, ctypes.c_void_p]
        out.append(g(c, vr, n, val))
    f.slave.reset()
    cats = (c_char_p * 1)(b"logAll")
    g = dll.fmi2SetDebugLogging
    g.argtypes = [ctypes.c_void_p, c_int, c_size_t, ctypes.c_void_p]
    out.append(g(c, 1, n, cats))
print(*out)
"""


@pytest.mark.parametrize("name", ["DieselAirPath", "AirPathFTC"])
def test_huge_array_lengths_are_refused_before_allocating(name):
    """nvr = 2^40 with one-element arrays: fmi2Error, before anything is allocated or read
    (the process used to abort in fmi2SetReal, fmi2GetBoolean, fmi2SetBoolean and
    fmi2SetDebugLogging). Run in a subprocess so that an abort is a failure, not a crash."""
    import os
    here = os.path.dirname(os.path.abspath(__file__))
    paths = [os.path.join(here, "..", "..", "python"), here]
    code = HUGE_NVR.format(paths=paths, fmu=str(fmu_path(name)))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["3"] * 5, r.stdout


@pytest.mark.parametrize("name", ["DieselAirPath", "AirPathFTC"])
def test_status_queries_are_refused_in_the_error_state(name):
    """FMI 2.0 §4.2.4 allows fmi2Get*Status in stepComplete, stepInProgress, stepFailed and
    terminated only; after an fmi2Error they returned fmi2OK."""
    with Fmu(fmu_path(name), "st", logging_on=True) as f:
        f.initialize(0.0)
        dll, c = f.slave.dll, f.slave.component
        g = dll.fmi2GetRealStatus
        g.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_double)]
        v = ctypes.c_double(-1.0)
        assert g(c, fmi2LastSuccessfulTime, ctypes.byref(v)) == 0 and v.value == 0.0
        with pytest.raises(FmiError):
            f.slave.doStep(currentCommunicationPoint=5.0, communicationStepSize=0.01)
        assert g(c, fmi2LastSuccessfulTime, ctypes.byref(v)) == fmi2Error
        b = dll.fmi2GetBooleanStatus
        b.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_int)]
        iv = ctypes.c_int(7)
        assert b(c, fmi2Terminated, ctypes.byref(iv)) == fmi2Error
        f.get(f.md.modelVariables[0].name)  # getters are still allowed
        f.slave.reset()


@pytest.mark.parametrize("t0", [1e9, 1e14, 1e15])
def test_large_start_times_are_refused_by_both_fmus(plant_fmu, ctrl_fmu, t0):
    """At t0 >= 1e9 the plant's "never" stuck time fired, and from 1e14 (t + h == t) the plant
    did not integrate and the controller took no samples, all with fmi2OK. Now the plant refuses
    such start times (its h_max is not resolved) and the controller refuses the steps."""
    with Fmu(plant_fmu, "big", logging_on=True) as f:
        with pytest.raises(FmiError):
            f.slave.setupExperiment(startTime=t0)
        assert any("too large" in m[2] for m in f.messages), f.messages
    with Fmu(ctrl_fmu, "big", logging_on=True) as g:
        refused = False
        try:
            g.initialize(t0)
            # At 1e9, 10 ms steps are resolved to 1.2e-5 only (ulp 1.2e-7 s): refused too.
            g.slave.doStep(currentCommunicationPoint=t0, communicationStepSize=0.01)
        except FmiError:
            refused = True
        # Refused by the plumbing's time-axis check, with the resolution the controller declares.
        assert refused and any(m[0] == "Error" and "too large" in m[2] for m in g.messages), g.messages


def test_moderate_start_time_runs_and_nothing_is_stuck(plant_fmu):
    """t0 = 1e6 s (ulp 1.2e-10 s resolves h_max = 1 ms): the VGT follows its command."""
    with Fmu(plant_fmu, "t0", logging_on=True) as f:
        f.initialize(1e6, **CASE1)
        before = f.get("u_vgt_act")
        f.set(u_vgt=40.0)
        for _ in range(100):
            f.step(0.01)
        assert abs(f.get("u_vgt_act") - before) > 10.0


def test_summing_master_is_followed_by_both_fmus(plant_fmu, ctrl_fmu):
    """A master that accumulates t += h (as fmpy's Fmu.step does) from t0 = 4e5 s for 2e4 steps."""
    for path in (plant_fmu, ctrl_fmu):
        with Fmu(path, "sum") as f:
            f.initialize(4e5)
            for _ in range(20000):
                f.step(0.001)
            assert f.time != 4e5 + 20000 * 0.001  # the master's sum drifted from t0 + k h


BAD_PARAMETERS = [("AFs", 0.0), ("X_Oc", 0.0), ("gamma_c", -1e6), ("K_egr", 1e308), ("eta_igch", 1e308),
                  ("eta_igch", -1e308), ("c_fricVec[1]", 1e308), ("c_fricVec[2]", -1e308), ("c_fricVec[3]", 1e308),
                  ("tau_degr", 1e6), ("q_HV", 1e308), ("T_amb", 1.0)]


@pytest.mark.parametrize("name,value", BAD_PARAMETERS)
def test_parameters_outside_their_declared_range_are_refused(plant_fmu, name, value):
    """Cases of the harness whose doStep said OK and whose outputs then were not finite."""
    with Fmu(plant_fmu, "par", logging_on=True) as f:
        v = f.vars[name]
        assert v.min is not None and v.max is not None, f"{name} declares no range"
        assert not (float(v.min) <= value <= float(v.max))
        with pytest.raises(FmiError):
            f.set(**{name: value})
        assert any(m[0] == "Error" and name in m[2] for m in f.messages), f.messages


@pytest.mark.parametrize("bound", ["min", "max"])
def test_parameters_at_their_bounds_run_with_finite_outputs(plant_fmu, bound):
    """Every model parameter at its declared bound: initialization and 200 ms give finite outputs
    (the Rust test crates/airpath/tests/adversarial.rs does the same through the safe layer;
    this is the C path)."""
    with Fmu(plant_fmu, "bounds") as probe:
        params = [v for v in probe.md.modelVariables if 300 <= v.valueReference < 400]
        outs = [v.valueReference for v in probe.md.modelVariables if v.causality == "output"]
    assert len(params) == 84
    for v in params:
        with Fmu(plant_fmu, "b", logging_on=True) as f:
            f.initialize(0.0, **{v.name: float(getattr(v, bound))}, **CASE1)
            for k in range(20):
                if k == 5:
                    f.set(u_egr=40.0, u_vgt=50.0)
                f.step(0.01)
                vals = f.get_reals(outs)
                assert all(math.isfinite(x) for x in vals), (v.name, bound)


def test_initialization_with_the_smallest_h_max_is_bounded(plant_fmu):
    """fmi2ExitInitializationMode with h_max = 1e-6 s (its declared minimum) took about 100 s;
    the steady-state search is now bounded by work (>= 1 ms steps, <= 120 000 steps). The time
    is printed, not asserted (numbers are measured by
    `cargo run --release -p airpath --example init_cost`)."""
    with Fmu(plant_fmu, "hmin", logging_on=True) as f:
        f.slave.setupExperiment(startTime=0.0)
        f.set(h_max=1e-6, **CASE1)
        f.slave.enterInitializationMode()
        t = time.perf_counter()
        f.slave.exitInitializationMode()
        print(f"exitInitializationMode with h_max = 1e-6: {time.perf_counter() - t:.3f} s")
        f.step(0.01)
        assert math.isfinite(f.get("W_c"))
