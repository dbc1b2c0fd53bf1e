"""Regression tests of issue 7: the AirPathFTC defects found by an adversarial importer
(sample periods, step sizes, absolute times, parameter extremes and corrupted FMU states that
hung, aborted or returned fmi2Fatal / non-finite internals with fmi2OK).

Each case runs in a child process (`ftc_adversary.py`) with a timeout, so that a hang or an
abort of the importer is a test failure and not a stuck test session. Every case must end in
one of: refused with fmi2Error and a message, or fmi2OK with every Real output and local
finite; never fmi2Fatal, a hang or a dead process.
"""

import json
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
PY = os.path.join(os.path.dirname(os.path.dirname(HERE)), "python")
TIMEOUT = 30.0


def run_case(ctrl_fmu, case):
    env = dict(os.environ, PYTHONPATH=PY + os.pathsep + os.environ.get("PYTHONPATH", ""))
    try:
        r = subprocess.run([sys.executable, os.path.join(HERE, "ftc_adversary.py"), str(ctrl_fmu), json.dumps(case)],
                           capture_output=True, text=True, timeout=TIMEOUT, env=env)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{case}: no answer within {TIMEOUT} s (hang)")
    assert r.returncode == 0, f"{case}: importer process died ({r.returncode}): {r.stderr[-2000:]}"
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert not out["fatal"], f"{case}: fmi2Fatal: {out}"
    if out["refused"] is None:
        assert out["finite"], f"{case}: fmi2OK with non-finite values {out}"
    return out


# ---- 1. sample period and the work of one doStep ----------------------------------------------

@pytest.mark.parametrize("ts", [1e-300, 1e-11, 1e-9, 1e-6, 9.9e-5, 0.10000001, 5e-324])
def test_sample_period_outside_its_declared_range_is_refused(ctrl_fmu, ts):
    out = run_case(ctrl_fmu, {"kind": "params", "params": {"sample_period": ts}, "n": 2, "h": 0.01})
    assert out["refused"] and "sample_period" in out["refused"], out


@pytest.mark.parametrize("ts", [1e-4, 0.1])
def test_sample_period_at_its_bounds_samples(ctrl_fmu, ts):
    out = run_case(ctrl_fmu, {"kind": "params", "params": {"sample_period": ts}, "n": 3, "h": 0.1})
    assert out["refused"] is None, out
    assert out["samples"] == round(0.3 / ts), out


@pytest.mark.parametrize("h", [1e3, 1e6, 1e12])
def test_a_communication_step_of_too_many_samples_is_refused(ctrl_fmu, h):
    out = run_case(ctrl_fmu, {"kind": "params", "params": {"sample_period": 1e-4}, "n": 1, "h": h})
    assert out["refused"] and ("samples" in out["refused"] or "too large" in out["refused"]), out


# ---- absolute time of the sample clock -------------------------------------------------------

@pytest.mark.parametrize("t0", [1e8, 1e14, 1e15, -1e12])
def test_times_that_lose_the_sample_resolution_are_refused(ctrl_fmu, t0):
    out = run_case(ctrl_fmu, {"kind": "params", "t0": t0, "n": 5, "h": 0.01})
    # The plumbing's time-axis rule, with the sample clock's resolution the controller declares.
    assert out["refused"] and "too large" in out["refused"], out


@pytest.mark.parametrize("t0", [-1e5, 1e5, 1e6])
def test_large_but_resolved_start_times_sample_every_period(ctrl_fmu, t0):
    out = run_case(ctrl_fmu, {"kind": "params", "t0": t0, "n": 10, "h": 0.01})
    assert out["refused"] is None and out["samples"] == 10, out


# ---- 4. parameter extremes -------------------------------------------------------------------

@pytest.mark.parametrize("name", ["p_scale", "tau", "w_scale", "tau_f", "eps_bl", "phi0"])
@pytest.mark.parametrize("value", [5e-324, 1e-308, 1e308, -1e308])
def test_denormal_and_absurd_scales_are_refused(ctrl_fmu, name, value):
    out = run_case(ctrl_fmu, {"kind": "params", "params": {name: value}, "n": 50, "h": 0.01})
    assert out["refused"] and name in out["refused"], out


# ---- 2./3. corrupted FMU states --------------------------------------------------------------

M = ["snapshot", "model"]
C = M + ["ctl"]
STATE_CASES = {
    "empty replica history": [[C + ["replica", "hist"], []]],
    "replica head out of range": [[C + ["replica", "head"], 10**6]],
    "replica history NaN": [[C + ["replica", "hist", 0], None]],
    "negative BSR_opt": [[C + ["plant", "BSR_opt"], -1.0]],
    "huge tau_degr": [[C + ["plant", "tau_degr"], 1e9]],
    "sample clock far ahead": [[M + ["k"], 10**18]],
    "sample clock start far behind": [[M + ["t0"], -1e12]],
    "instance clock far away": [[["snapshot", "clock", "t"], 1e12]],
    "instance clock last step huge": [[["snapshot", "clock", "h_last"], 1e308]],
    "integrator NaN": [[C + ["z", 1], None]],
    "estimate outside projection": [[C + ["delta", 0], 1e300]],
    "output NaN": [[C + ["out", "S_2"], None]],
    "prefilter NaN": [[C + ["filt", "y", 0], None]],
    "leak estimator NaN": [[C + ["leak", "a", 0], None]],
    "warm start NaN": [[C + ["warm", "omega_t"], None]],
    "previous targets zero": [[C + ["prev_raw", "W_c"], 0.0]],
    "smoke observer NaN": [[C + ["o2", "x_oim"], None]],
    "smoke observer fraction above ambient": [[C + ["o2", "x_oem"], 0.9]],
    "smoke observer not primed after samples": [[C + ["o2", "primed"], False]],
    "smoke limit huge": [[C + ["out", "u_delta_max"], 1e300]],
    "counter at its maximum": [[C + ["out", "samples"], 2**64 - 1], [C + ["leak", "resets"], 2**64 - 1],
                               [C + ["leak", "n_err"], 2**32 - 1]],
    "p_scale denormal in both copies": [[M + ["params", "p_scale"], 5e-324], [C + ["p", "p_scale"], 5e-324]],
    "sample period 1e-11 in both copies": [[M + ["params", "sample_period"], 1e-11],
                                           [C + ["p", "sample_period"], 1e-11]],
}


@pytest.mark.parametrize("name", list(STATE_CASES))
def test_corrupted_state_is_refused_or_harmless(ctrl_fmu, name):
    out = run_case(ctrl_fmu, {"kind": "state", "mutations": STATE_CASES[name], "n": 30, "h": 0.01})
    if out["refused"] is None:
        assert out["samples"] >= 20 + 29, f"{name}: accepted but the controller stopped sampling: {out}"
