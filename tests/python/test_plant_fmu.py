"""DieselAirPath.fmu through fmpy (and libcosimpy): standard conformance, the published step
tests of docs/plant-model.md#published-vgt-step-tests, fault injection, FMU state, independence of instances."""

import pathlib
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from dieselcosim import Fmu, FmiError, plant_run

CASE1 = dict(n_e=1500.0, u_delta=110.0, u_egr=80.0, u_vgt=75.0)
CASE2 = dict(CASE1, u_vgt=30.0)
SIGS = ["W_c", "p_im", "p_em", "X_Oim", "X_Oem", "n_t", "W_egr", "W_t", "lambda_O", "x_egr", "M_e", "T_em", "T_e"]


def test_validate_fmu_reports_no_problem(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def test_archive_layout_and_exported_symbols(plant_fmu, tmp_path):
    with zipfile.ZipFile(plant_fmu) as z:
        names = sorted(z.namelist())
        ls_ref = "extra/org.fmi-standard.fmi-ls-ref/"
        assert names == ["binaries/darwin64/DieselAirPath.dylib", "binaries/linux64/DieselAirPath.so",
                         "binaries/win64/DieselAirPath.dll", "documentation/index.html",
                         ls_ref + "DieselAirPath_in.csv", ls_ref + "DieselAirPath_ref.csv", ls_ref + "experiments.xml",
                         ls_ref + "fmi-ls-manifest.xml", "modelDescription.xml"]
        assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in z.infolist()), "fixed timestamps (reproducible)"
        committed = (pathlib.Path(__file__).resolve().parents[2] / "modelDescription" / "DieselAirPath.xml").read_bytes()
        assert z.read("modelDescription.xml") == committed
        doc = z.read("documentation/index.html").decode()
        assert "fault_egr_leak" in doc and "(4.12)–(4.14)" in doc
        z.extractall(tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / "binaries/linux64/DieselAirPath.so")],
                         capture_output=True, text=True, check=True).stdout
    syms = sorted(line.split()[-1] for line in out.splitlines() if line.split()[1] in ("T", "t", "W"))
    assert all(s.startswith("fmi2") for s in syms), [s for s in syms if not s.startswith("fmi2")]
    assert len(syms) == 44
    md = read_model_description(str(plant_fmu))
    assert md.coSimulation.modelIdentifier == "DieselAirPath"
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


def test_interface_contract(plant_fmu):
    md = read_model_description(str(plant_fmu))
    v = {x.name: x for x in md.modelVariables}
    for n, unit in [("n_e", "rpm"), ("u_delta", "mg/cycle"), ("u_egr", "%"), ("u_vgt", "%")]:
        assert v[n].causality == "input" and v[n].unit == unit
    outputs = [("p_im", "Pa"), ("p_em", "Pa"), ("W_c", "kg/s"), ("p_im_true", "Pa"), ("p_em_true", "Pa"),
               ("W_c_true", "kg/s"), ("X_Oim", None), ("X_Oem", None), ("omega_t", "rad/s"), ("u_egr_act", "%"),
               ("u_vgt_act", "%"), ("W_egr", "kg/s"), ("W_t", "kg/s"), ("lambda_O", None), ("x_egr", None),
               ("M_e", "N.m"), ("T_em", "K")]
    for n, unit in outputs:
        assert v[n].causality == "output", n
        assert v[n].unit == unit, n
    # at most 17 outputs (fmpy --show-plot); the other algebraic signals are locals
    assert [x.name for x in md.modelVariables if x.causality == "output"] == [n for n, _ in outputs]
    for n, unit in [("n_t", "rpm"), ("W_ei", "kg/s"), ("W_f", "kg/s"), ("T_e", "K"), ("n_e_sat", "rpm")]:
        assert v[n].causality == "local" and v[n].unit == unit, n
    for n in ["egr_actuator_dynamics", "vgt_actuator_dynamics", "init_steady_state"]:
        assert v[n].type == "Boolean" and v[n].start == "true"
    assert v["h_max"].start == "0.001"
    faults = [n for n in v if n.startswith("fault_")]
    assert len(faults) == 18
    params = [x for x in md.modelVariables if 300 <= x.valueReference < 400]
    assert len(params) == 84  # the 69 parameters, vectors expanded


def _step_run(before, after):
    prof = [(0.0, dict(CASE1, u_vgt=before)), (1.0, dict(u_vgt=after))]
    return plant_run(prof, 8.0, SIGS)


# Spec §6.1 tables.
CHECK_T = [1.04, 1.05, 1.10, 1.20, 1.30, 1.50, 2.0, 3.0, 4.0, 6.0]
WC_CASE1 = [0.2444666, 0.2443300, 0.2417792, 0.2396571, 0.2399634, 0.2410381, 0.2432338, 0.2459295, 0.2472891, 0.2483047]
WC_CASE2 = [0.2345438, 0.2340820, 0.2263323, 0.2184235, 0.2175660, 0.2178131, 0.2185233, 0.2193895, 0.2198260, 0.2201552]
BEFORE_AFTER = {
    # signal: (case1 before, case1 after t=8, case2 before, case2 after)
    "p_im": (149592.1, 155086.4, 184986.3, 188759.5),
    "p_em": (153647.5, 160630.1, 212412.3, 225157.5),
    "X_Oim": (0.2250739, 0.2232243, 0.1997237, 0.1901324),
    "X_Oem": (0.1137824, 0.1156480, 0.1089755, 0.1013061),
    "n_t": (59779.02, 61617.29, 68292.28, 68445.88),
    "W_c": (0.2444666, 0.2485542, 0.2345438, 0.2202379),
    "W_egr": (0.01389619, 0.01888541, 0.08186925, 0.1023165),
    "W_t": (0.2527166, 0.2567951, 0.2427938, 0.2284822),
    "lambda_O": (2.090635, 2.146244, 2.271993, 2.204838),
    "x_egr": (0.05378558, 0.07061561, 0.2587417, 0.3172068),
    "M_e": (793.3131, 791.8043, 769.6197, 760.5237),
    "T_em": (729.9316, 720.7945, 690.8051, 692.7278),
    "T_e": (810.0574, 796.4250, 749.7100, 750.7461),
}


@pytest.fixture(scope="module")
def step_runs(plant_fmu):
    return _step_run(75.0, 65.0), _step_run(30.0, 25.0)


@pytest.mark.parametrize("case", [0, 1])
def test_published_step_tests_reproduce_the_published_checkpoints(step_runs, case):
    r = step_runs[case]
    ref = WC_CASE1 if case == 0 else WC_CASE2
    for t, w in zip(CHECK_T, ref):
        k = int(round(t / 0.01))
        assert r["W_c"][k] == pytest.approx(w, rel=1e-4), f"W_c at t = {t}"
    for sig, vals in BEFORE_AFTER.items():
        before, after = vals[2 * case], vals[2 * case + 1]
        assert r[sig][0] == pytest.approx(before, rel=1e-4), f"{sig} before the step"
        assert r[sig][-1] == pytest.approx(after, rel=1e-4), f"{sig} at t = 8 s"


def test_step_features_non_minimum_phase_and_overshoot(step_runs):
    c1, c2 = step_runs
    t = c1["t"]
    after = t > 1.04
    # Case 1: W_c first falls (non-minimum phase), then ends above its start (negative DC gain
    # of W_c w.r.t. u_vgt for a decrease of u_vgt).
    assert c1["W_c"][after].min() < c1["W_c"][0] - 4e-3
    assert c1["W_c"][-1] > c1["W_c"][0] + 3e-3
    assert t[after][np.argmin(c1["W_c"][after])] == pytest.approx(1.21, abs=0.03)
    # Case 2: undershoot below the final value (overshoot), positive DC gain.
    assert c2["W_c"][-1] < c2["W_c"][0] - 1e-2
    assert c2["W_c"][after].min() < c2["W_c"][-1] - 2e-3
    assert t[after][np.argmin(c2["W_c"][after])] == pytest.approx(1.31, abs=0.03)


def test_results_do_not_depend_on_a_communication_step_multiple_of_h(plant_fmu):
    prof = [(0.0, CASE2)]
    a = plant_run(prof, 2.0, ["W_c", "p_em"], dt=0.01)
    b = plant_run(prof, 2.0, ["W_c", "p_em"], dt=0.05)
    assert a["W_c"][::5] == pytest.approx(b["W_c"], rel=1e-12)


FAULT_CASES = [
    # parameters, signal, check(nominal, faulty) at the onset sample
    (dict(fault_egr_flow=0.10, fault_egr_flow_time=2.0), "W_egr", lambda n, f: f == pytest.approx(1.10 * n, rel=1e-12)),
    (dict(fault_egr_flow=-0.20, fault_egr_flow_time=2.0), "W_egr", lambda n, f: f == pytest.approx(0.80 * n, rel=1e-12)),
    (dict(fault_vgt_flow=0.10, fault_vgt_flow_time=2.0), "W_t", lambda n, f: f == pytest.approx(1.10 * n, rel=1e-12)),
    (dict(fault_vgt_flow=-0.20, fault_vgt_flow_time=2.0), "W_t", lambda n, f: f == pytest.approx(0.80 * n, rel=1e-12)),
    (dict(fault_egr_leak=0.065, fault_egr_leak_time=2.0), "W_egr", lambda n, f: f - n == pytest.approx(0.065, rel=1e-9)),
    (dict(fault_egr_offset=5.0, fault_egr_offset_time=2.0), "u_egr_act", lambda n, f: f - n == pytest.approx(5.0, rel=1e-9)),
    (dict(fault_vgt_offset=-5.0, fault_vgt_offset_time=2.0), "u_vgt_act", lambda n, f: f - n == pytest.approx(-5.0, rel=1e-9)),
    (dict(fault_p_im_bias=2000.0, fault_p_im_bias_time=2.0), "p_im", lambda n, f: f - n == pytest.approx(2000.0, rel=1e-9)),
    (dict(fault_p_em_bias=-3000.0, fault_p_em_bias_time=2.0), "p_em", lambda n, f: f - n == pytest.approx(-3000.0, rel=1e-9)),
    (dict(fault_W_c_bias=0.01, fault_W_c_bias_time=2.0), "W_c", lambda n, f: f - n == pytest.approx(0.01, rel=1e-9)),
]


@pytest.mark.parametrize("params,signal,check", FAULT_CASES, ids=[next(iter(c[0])) + f"={next(iter(c[0].values()))}" for c in FAULT_CASES])
def test_fault_acts_exactly_from_its_onset(plant_fmu, params, signal, check):
    prof = [(0.0, CASE2)]
    nominal = plant_run(prof, 2.5, [signal, "p_im_true"])
    faulty = plant_run(prof, 2.5, [signal, "p_im_true"], params=params)
    k = int(round(2.0 / 0.01))
    assert faulty[signal][:k] == pytest.approx(nominal[signal][:k], rel=1e-14), "no effect before the onset"
    assert check(nominal[signal][k], faulty[signal][k])
    if "bias" in next(iter(params)):
        assert faulty["p_im_true"] == pytest.approx(nominal["p_im_true"], rel=1e-14), "a sensor fault leaves the plant alone"
    else:
        assert faulty["p_im_true"][-1] != nominal["p_im_true"][-1], "an actuator fault changes the plant"


def test_leak_flows_with_the_valve_closed(plant_fmu):
    prof = [(0.0, dict(CASE2, u_egr=0.0))]
    r = plant_run(prof, 1.0, ["W_egr"], params=dict(fault_egr_leak=0.07, fault_egr_leak_time=0.5))
    assert r["W_egr"][10] == 0.0
    assert r["W_egr"][50] == pytest.approx(0.07, rel=1e-12)


def test_stuck_actuators_hold_their_position(plant_fmu):
    # The commands change at 1.9 s, so both actuators are moving when they jam at 2 s.
    prof = [(0.0, CASE2), (1.9, dict(u_egr=20.0, u_vgt=60.0))]
    r = plant_run(prof, 4.0, ["u_egr_act", "u_vgt_act"], params=dict(fault_egr_stuck_time=2.0, fault_vgt_stuck_time=2.0))
    free = plant_run(prof, 4.0, ["u_egr_act", "u_vgt_act"])
    k = int(round(2.0 / 0.01))
    assert r["u_egr_act"][k - 1] != r["u_egr_act"][k - 5], "moving before the onset"
    assert np.all(r["u_egr_act"][k:] == r["u_egr_act"][k])
    assert np.all(r["u_vgt_act"][k:] == r["u_vgt_act"][k])
    assert r["u_egr_act"][k] == pytest.approx(free["u_egr_act"][k], rel=1e-12)
    assert free["u_egr_act"][-1] == pytest.approx(20.0, abs=0.5)
    assert free["u_vgt_act"][-1] == pytest.approx(60.0, abs=0.5)


@pytest.mark.parametrize("name,value", [("fault_egr_flow", -1.5), ("fault_vgt_flow", -2.0), ("fault_egr_leak", -0.01),
                                        ("fault_egr_flow", float("nan")), ("fault_egr_leak_time", float("inf"))])
def test_invalid_fault_values_are_rejected_with_a_log_line(plant_fmu, name, value):
    with Fmu(plant_fmu, "bad", logging_on=True) as f:
        f.slave.setupExperiment(startTime=0.0)
        with pytest.raises(FmiError):
            f.set(**{name: value})
        errors = [m for m in f.messages if m[0] == "Error"]
        assert errors and name in errors[-1][2], f.messages


def test_bad_inputs_are_handled_as_documented(plant_fmu):
    with Fmu(plant_fmu, "inputs", logging_on=True) as f:
        f.initialize(0.0, **CASE2)
        f.set(n_e=5000.0)  # finite, out of range: saturated with a warning
        assert any(m[0] == "Warning" and "n_e" in m[2] for m in f.messages)
        assert f.get("n_e_sat") == 2000.0
        f.step(0.01)
        with pytest.raises(FmiError):
            f.set(u_delta=float("nan"))
        assert any(m[0] == "Error" and "u_delta" in m[2] for m in f.messages)


def test_fixed_parameters_cannot_change_after_initialization(plant_fmu):
    with Fmu(plant_fmu, "fixed", logging_on=True) as f:
        f.initialize(0.0, **CASE2)
        with pytest.raises(FmiError):
            f.set(V_im=0.03)
        assert "fixed parameter" in f.messages[-1][2]


def test_invalid_model_parameter_is_rejected(plant_fmu):
    with Fmu(plant_fmu, "params", logging_on=True) as f:
        f.slave.setupExperiment(startTime=0.0)
        with pytest.raises(FmiError):
            f.set(V_im=-1.0)
        assert "V_im" in f.messages[-1][2]


def test_outputs_follow_inputs_set_since_the_last_step(plant_fmu):
    with Fmu(plant_fmu, "direct") as f:
        f.initialize(0.0, **CASE2)
        f.step(0.01)
        wf0 = f.get("W_f")
        f.set(u_delta=150.0)
        assert f.get("W_f") == pytest.approx(wf0 * 150.0 / 110.0, rel=1e-12)


def _trajectory(f, n, vrs):
    out = []
    for _ in range(n):
        f.step(0.01)
        out.append(f.get_reals(vrs))
    return np.array(out)


def test_fmu_state_save_restore_and_serialize(plant_fmu):
    with Fmu(plant_fmu, "a") as f:
        f.initialize(0.0, **CASE2)
        vrs = [f.vr(n) for n in SIGS]
        _trajectory(f, 50, vrs)
        f.set(u_vgt=25.0, fault_egr_flow=0.1, fault_egr_flow_time=0.6)
        state = f.slave.getFMUstate()
        t0 = f.time
        first = _trajectory(f, 100, vrs)
        f.slave.setFMUstate(state)
        f.time = t0
        again = _trajectory(f, 100, vrs)
        assert np.array_equal(first, again)
        blob = f.slave.serializeFMUstate(state)
        f.slave.freeFMUstate(state)
        with Fmu(plant_fmu, "b") as g:
            g.initialize(0.0, **CASE1)
            s2 = g.slave.deSerializeFMUstate(blob)
            g.slave.setFMUstate(s2)
            g.time = t0
            other = _trajectory(g, 100, vrs)
            g.slave.freeFMUstate(s2)
        assert np.array_equal(first, other)


def test_corrupted_serialized_state_is_rejected(plant_fmu):
    with Fmu(plant_fmu, "c", logging_on=True) as f:
        f.initialize(0.0, **CASE2)
        with pytest.raises(FmiError):
            f.slave.deSerializeFMUstate(b"{not a state}")
        assert any(m[0] == "Error" and "FMU state" in m[2] for m in f.messages)


def test_two_instances_do_not_interfere(plant_fmu):
    prof1 = dict(CASE1)
    with Fmu(plant_fmu, "one") as a:
        a.initialize(0.0, **prof1)
        vrs = [a.vr(n) for n in SIGS]
        alone = _trajectory(a, 200, vrs)
    with Fmu(plant_fmu, "x") as x, Fmu(plant_fmu, "y", unzipdir=x.unzipdir) as y:
        x.initialize(0.0, **prof1)
        y.initialize(0.0, **CASE2, fault_vgt_flow=-0.2)
        xs = []
        for _ in range(200):
            x.step(0.01)
            y.step(0.01)
            xs.append(x.get_reals(vrs))
        assert np.array_equal(np.array(xs), alone)


def test_reset_restores_the_fresh_instance(plant_fmu):
    with Fmu(plant_fmu, "r") as f:
        f.initialize(0.0, **CASE2)
        vrs = [f.vr(n) for n in SIGS]
        first = _trajectory(f, 30, vrs)
        f.slave.reset()
        f.initialize(0.0, **CASE2)
        assert np.array_equal(_trajectory(f, 30, vrs), first)


def test_wrong_guid_is_refused(plant_fmu, tmp_path):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    d = extract(str(plant_fmu), unzipdir=str(tmp_path))
    s = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=d,
                  modelIdentifier="DieselAirPath", instanceName="g")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate()


def test_illegal_call_sequence_is_refused(plant_fmu):
    with Fmu(plant_fmu, "seq", logging_on=True) as f:
        with pytest.raises(FmiError):
            f.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        assert "illegal call sequence" in f.messages[-1][2]


def test_simulate_fmu_runs(plant_fmu):
    from fmpy import simulate_fmu
    r = simulate_fmu(str(plant_fmu), stop_time=1.0, output_interval=0.01, start_values=dict(CASE1))
    assert r["W_c"][-1] == pytest.approx(0.2444666, rel=1e-4)


def test_libcosimpy_loads_and_steps_the_fmu(plant_fmu):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimSlave import CosimLocalSlave
    ex = CosimExecution.from_step_size(step_size=int(1e7))  # 10 ms in ns
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(plant_fmu), instance_name="plant"))
    assert idx >= 0
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    manip = CosimManipulator.create_override()
    assert ex.add_manipulator(manip)
    refs = {v.name.decode() if isinstance(v.name, bytes) else v.name: v.reference for v in ex.slave_variables(idx)}
    for name, value in CASE1.items():
        assert manip.slave_real_values(idx, [refs[name]], [value])
    assert ex.simulate_until(int(1e9))
    wc = obs.last_real_values(idx, [refs["W_c"]])[0]
    assert wc == pytest.approx(0.2444666, rel=1e-3)
