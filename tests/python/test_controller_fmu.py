"""AirPathFTC.fmu: conformance and, in closed loop with DieselAirPath.fmu under fmpy
co-simulation (10 ms), the acceptance criteria of issue #3 (docs/controller.md#acceptance-criteria)."""

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from dieselcosim import Fmu, FmiError
from dieselcosim.cosim import ALGORITHMS, SCENARIOS, algorithm_value

RECOMMENDED = ["CESTA_L2", "ISM_ADAPTIVE"]


def test_validate_fmu_reports_no_problem(ctrl_fmu):
    assert validate_fmu(str(ctrl_fmu)) == []


def test_interface_contract(ctrl_fmu):
    md = read_model_description(str(ctrl_fmu))
    v = {x.name: x for x in md.modelVariables}
    for n in ["n_e", "u_delta", "p_im", "p_em", "W_c", "omega_t", "T_em", "lambda_O_ref_in", "x_egr_ref_in"]:
        assert v[n].causality == "input", n
    outputs = ["u_egr", "u_vgt", "u_delta_max", "Delta_hat_egr", "Delta_hat_vgt", "leak_hat_egr"]
    for n in outputs:
        assert v[n].causality == "output" and v[n].type == "Real", n
    for n in ["fault_egr", "fault_vgt", "fault_leak"]:
        assert v[n].causality == "output" and v[n].type == "Boolean", n
    diagnosis = ["fault_egr_stuck", "fault_vgt_stuck", "fault_sensor_p_im", "fault_sensor_p_em", "fault_sensor_W_c"]
    for n in diagnosis:
        assert v[n].causality == "output" and v[n].type == "Boolean", n
    assert v["diagnosis"].causality == "output" and v["diagnosis"].type == "Enumeration"
    assert [i.name for i in v["diagnosis"].declaredType.items] == [
        "NONE", "EGR_FLOW", "VGT_FLOW", "EGR_LEAK", "EGR_STUCK", "VGT_STUCK", "SENSOR_P_IM", "SENSOR_P_EM",
        "SENSOR_W_C", "UNKNOWN"]
    assert v["diagnosis_code"].causality == "output" and v["diagnosis_code"].type == "Integer"
    assert v["sensor_bias_hat"].causality == "output" and v["sensor_bias_hat"].type == "Real"
    # exactly 17 outputs (fmpy --show-plot); the set-point, demand and saturation signals are locals
    assert sorted(x.name for x in md.modelVariables if x.causality == "output") == sorted(
        outputs + ["fault_egr", "fault_vgt", "fault_leak", "diagnosis", "diagnosis_code", "sensor_bias_hat"]
        + diagnosis)
    for n in ["lambda_O_ref", "x_egr_ref", "W_c_ref", "p_im_ref", "p_em_ref", "S_1", "S_2", "W_egr_dem", "W_t_dem"]:
        assert v[n].causality == "local" and v[n].type == "Real", n
    for n in ["sat_egr", "sat_vgt"]:
        assert v[n].causality == "local" and v[n].type == "Boolean", n
    assert v["algorithm"].type == "Enumeration"
    assert [i.name for i in v["algorithm"].declaredType.items] == ALGORITHMS
    assert v["sample_period"].start == "0.01"


def _ctrl(ctrl_fmu, **params):
    f = Fmu(ctrl_fmu, "ctrl", logging_on=True)
    f.slave.setupExperiment(startTime=0.0)
    f.set(n_e=1500.0, u_delta=120.0, **params)
    f.slave.enterInitializationMode()
    f.set(p_im=1.9e5, p_em=2.3e5, W_c=0.23, omega_t=8000.0, T_em=750.0)
    f.slave.exitInitializationMode()
    return f


def test_outputs_are_held_between_samples(ctrl_fmu):
    with _ctrl(ctrl_fmu) as f:
        seen = []
        for k in range(8):  # master step 2.5 ms, sample period 10 ms
            f.set(p_em=2.3e5 + 1e3 * k)
            f.step(0.0025)
            seen.append(f.get("u_vgt"))
        # Samples at t = 0 and t = 0.01 only: values change at most at steps 0 and 4.
        assert seen[1] == seen[0] and seen[2] == seen[0] and seen[3] == seen[0]
        assert seen[5] == seen[4] and seen[6] == seen[4] and seen[7] == seen[4]


@pytest.mark.parametrize("name,value", [("sample_period", -0.01), ("sample_period", float("nan")), ("algorithm", 99),
                                        ("algorithm", 0)])
def test_bad_parameters_are_rejected(ctrl_fmu, name, value):
    with Fmu(ctrl_fmu, "bad", logging_on=True) as f:
        f.slave.setupExperiment(startTime=0.0)
        with pytest.raises(FmiError):
            f.set(**{name: value})
        assert any(m[0] == "Error" and name in m[2] for m in f.messages), f.messages
        f.slave.reset()  # the instance is usable again after fmi2Reset
        f.initialize(0.0)


def test_fmu_state_round_trip(ctrl_fmu):
    with _ctrl(ctrl_fmu, algorithm=algorithm_value_for(ctrl_fmu, "CESTA_L2")) as f:
        for _ in range(20):
            f.step(0.01)
        st = f.slave.getFMUstate()
        t0 = f.time
        a = []
        for k in range(50):
            f.set(W_c=0.22 + 1e-4 * k)
            f.step(0.01)
            a.append(f.get("u_egr", "u_vgt", "Delta_hat_egr"))
        blob = f.slave.serializeFMUstate(st)
        f.slave.freeFMUstate(st)
        st2 = f.slave.deSerializeFMUstate(blob)
        f.slave.setFMUstate(st2)
        f.time = t0
        b = []
        for k in range(50):
            f.set(W_c=0.22 + 1e-4 * k)
            f.step(0.01)
            b.append(f.get("u_egr", "u_vgt", "Delta_hat_egr"))
        f.slave.freeFMUstate(st2)
        assert a == b


def algorithm_value_for(ctrl_fmu, name):
    with Fmu(ctrl_fmu, "probe") as f:
        return algorithm_value(f, name)


# ---- closed loop (fmpy co-simulation of both FMUs) ------------------------------------------

@pytest.mark.parametrize("alg", ALGORITHMS)
@pytest.mark.parametrize("scen", list(SCENARIOS))
def test_every_algorithm_runs_every_scenario_without_nan_deadlock_or_windup(closed_loop_runs, alg, scen):
    r, m = closed_loop_runs[alg, scen]
    assert m["finite"], "NaN/Inf in a signal"
    assert np.all((r["u_egr"] >= 0.0) & (r["u_egr"] <= 100.0))
    assert np.all((r["u_vgt"] >= 20.0) & (r["u_vgt"] <= 100.0))
    # Dead-lock (docs/controller.md#acceptance-criteria, F2): both actuators saturated together must end by the next set-point
    # step (+5 s to settle), or, in the last segment, before the end of the run.
    both = np.append(r["sat_egr"] & r["sat_vgt"], False)
    t = np.append(r["t"], r["t"][-1] + r["dt"])
    edges = np.diff(both.astype(int))
    starts, ends = t[1:][edges == 1], t[1:][edges == -1]
    if both[0]:
        starts = np.insert(starts, 0, t[0])
    for s0, e0 in zip(starts, ends):
        later = r["segments"][r["segments"] > s0]
        limit = later[0] + 5.0 if len(later) else r["t"][-1]
        assert e0 <= limit, f"both actuators saturated from {s0:.2f} s to {e0:.2f} s (dead-lock)"
    # Wind-up: at the end of the last segment the loop is back near its set-points (W_c looser:
    # under the F4 leak at 1200 rpm the EGR is closed and W_c cannot be fully tracked, docs/controller.md#leak-estimator).
    last = r["t"] >= r["segments"][-1] + 15.0
    assert np.median(np.abs(r["p_em"][last] - r["p_em_ref"][last]) / r["p_em_ref"][last]) < 0.05
    assert np.median(np.abs(r["W_c"][last] - r["W_c_ref"][last]) / r["W_c_ref"][last]) < 0.12


@pytest.mark.parametrize("alg", RECOMMENDED)
def test_f0_spec_section_7(closed_loop_runs, alg):
    _, m = closed_loop_runs[alg, "F0"]
    assert m["S1_rms"] <= 1.5 and m["S1_max"] <= 15.0, m
    assert m["S2_rms"] <= 1.0 and m["S2_max"] <= 6.0, m
    assert m["S1_ss"] <= 0.6 and m["S2_ss"] <= 0.6, m
    assert m["lambda_rms"] <= 0.03 and m["x_egr_rms"] <= 1.0, m
    assert m["TV_u_egr"] <= 25.0 and m["TV_u_vgt"] <= 5.0, m
    assert m["HF_u_egr"] <= 0.7 and m["HF_u_vgt"] <= 0.15, m
    assert not m["false_alarm"]
    assert m["Dhat_egr_max_nofault"] <= 0.04 and m["Dhat_vgt_max_nofault"] <= 0.04, m


@pytest.mark.parametrize("alg", RECOMMENDED)
@pytest.mark.parametrize("scen", ["F1", "F3"])
def test_f1_f3_tracking_estimate_and_detection(closed_loop_runs, alg, scen):
    _, m = closed_loop_runs[alg, scen]
    assert m["S1_rms"] <= 2.0 and m["S2_rms"] <= 1.5, m
    assert abs(m["egr_estimate"] - m["egr_injected"]) <= 0.2 * abs(m["egr_injected"]), m
    assert m["egr_delay"] <= 3.0, m
    assert not m["false_alarm"]


@pytest.mark.parametrize("alg", RECOMMENDED)
def test_f2_within_authority_limits(closed_loop_runs, alg):
    r, m = closed_loop_runs[alg, "F2"]
    assert m["S1_rms"] <= 2.5 and m["S2_rms"] <= 2.5, m
    assert abs(m["vgt_estimate"] - 0.10) <= 0.02, m
    assert m["vgt_delay"] <= 5.0, m
    ok_egr = abs(m["egr_estimate"] + 0.20) <= 0.04
    frozen = np.any(r["sat_egr"][r["t"] > 70.0])
    assert ok_egr or frozen, m


@pytest.mark.parametrize("alg", RECOMMENDED)
def test_f4_leak_is_flagged_as_a_leak(closed_loop_runs, alg):
    r, m = closed_loop_runs[alg, "F4"]
    assert m["S2_rms"] <= 5.0, m
    assert m["lambda_min"] >= 1.2, m
    assert m["leak_delay"] <= 5.0, m
    assert abs(m["leak_estimate"] - 0.065) <= 0.2 * 0.065, m
    after = r["t"] > 25.0
    assert np.mean(r["fault_leak"][after]) > 0.5
    # The leak is not mistaken for a large multiplicative EGR fault.
    assert np.max(np.abs(r["Delta_hat_egr"][after])) < 0.5, m


@pytest.mark.parametrize("alg", RECOMMENDED)
def test_chattering_no_higher_than_sta(closed_loop_runs, alg):
    assert closed_loop_runs[alg, "F1"][1]["TV_u_egr"] <= closed_loop_runs["STA", "F1"][1]["TV_u_egr"]


def test_out_of_range_inputs_are_clamped_with_a_warning_and_nan_rejected(ctrl_fmu):
    with _ctrl(ctrl_fmu) as f:
        f.set(p_im=0.0, T_em=0.0)  # what a Jacobi master feeds before its first exchange
        assert sum(1 for m in f.messages if m[0] == "Warning" and "p_im" in m[2]) == 1
        f.step(0.01)
        assert np.isfinite(f.get("u_egr")) and 0.0 <= f.get("u_egr") <= 100.0
        f.set(p_im=0.0)
        assert sum(1 for m in f.messages if m[0] == "Warning" and "p_im" in m[2]) == 1, "warned once"
        with pytest.raises(FmiError):
            f.set(W_c=float("nan"))
        assert any(m[0] == "Error" and "W_c" in m[2] for m in f.messages)


def test_default_experiment_alone_holds_the_operating_point_without_alarm(ctrl_fmu):
    """Run alone with its start values (as `fmpy simulate` does): the inputs are the plant's
    steady state under the controller's own commands, so the commands stay at their bumpless
    start and no fault is flagged (before issue 13 item 3 the run saturated both actuators and
    raised fault_leak)."""
    from fmpy import simulate_fmu
    r = simulate_fmu(str(ctrl_fmu))
    assert r["time"][-1] == pytest.approx(10.0)
    for flag in ("fault_egr", "fault_vgt", "fault_leak"):
        assert not r[flag].any(), flag
    assert np.ptp(r["u_egr"]) < 0.1 and np.ptp(r["u_vgt"]) < 0.1
