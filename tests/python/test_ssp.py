"""The SSP package of the closed loop: schema-valid, connectors on FMU inputs and outputs, runnable with fmpy.ssp and with libcosim's
SSP loader, both giving the fault estimate of scenario F1 and agreeing with each other."""

import pathlib
import tempfile
import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

from dieselcosim.ssp import write_ssp

T_END = 80.0


@pytest.fixture(scope="module")
def ssp(plant_fmu, ctrl_fmu, tmp_path_factory):
    p = write_ssp(tmp_path_factory.mktemp("ssp") / "ClosedLoop_F1.ssp", "F1", stop_time=T_END)
    d = tempfile.mkdtemp(prefix="ssp-")
    zipfile.ZipFile(p).extractall(d)
    return p, pathlib.Path(d)


def test_ssp_is_schema_valid(ssp):
    p, d = ssp
    ssd = read_ssd(str(p), validate=True)  # validates against the SSP 1.0 XSDs shipped with fmpy
    assert [e.name for e in ssd.system.elements] == ["plant", "controller"]
    assert len(ssd.system.connections) == 7
    ps = read_ssv(str(d / "resources/ClosedLoop.ssv"), validate=True)
    names = {x.name for x in ps.parameters}
    assert {"plant.fault_egr_flow", "plant.fault_egr_flow_time", "controller.algorithm_code"} <= names


def test_ssp_connectors_have_the_causality_of_their_fmu_variables(ssp, plant_fmu, ctrl_fmu):
    """An SSP connector of kind input/output names an FMU input/output (not a local)."""
    from fmpy import read_model_description
    p, _ = ssp
    ssd = read_ssd(str(p))
    fmus = {"plant": plant_fmu, "controller": ctrl_fmu}
    for e in ssd.system.elements:
        md = {v.name: v for v in read_model_description(str(fmus[e.name])).modelVariables}
        for c in e.connectors:
            assert md[c.name].causality == c.kind, (e.name, c.name, md[c.name].causality, c.kind)


@pytest.fixture(scope="module")
def fmpy_result(ssp):
    p, d = ssp
    ps = read_ssv(str(d / "resources/ClosedLoop.ssv"))
    return simulate_ssp(str(p), stop_time=T_END, step_size=0.01, parameter_set=ps)


def test_fmpy_runs_the_ssp(fmpy_result):
    r = fmpy_result
    end = r["time"] > T_END - 5.0
    assert np.mean(r["controller.Delta_hat_egr"][end]) == pytest.approx(0.10, abs=0.02)
    assert np.all(np.isfinite(r["plant.W_c"]))
    # settled: p_em (whose set-point is a local of the controller, not a connector) varies by less
    # than 2 % over the last 5 s
    p_em = r["plant.p_em"][end]
    assert np.ptp(p_em) / np.mean(p_em) < 0.02


def test_libcosim_runs_the_ssp_and_agrees_with_fmpy(ssp, fmpy_result):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    _, d = ssp
    ex = CosimExecution.from_ssp_file(str(d), step_size=int(1e7))
    assert ex.num_slaves() == 2
    idx = {(s.name.decode() if isinstance(s.name, bytes) else s.name): s.index for s in ex.slave_infos()}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)

    def ref(slave, name):
        for v in ex.slave_variables(idx[slave]):
            if (v.name.decode() if isinstance(v.name, bytes) else v.name) == name:
                return v.reference
        raise KeyError(name)

    assert ex.simulate_until(int(T_END * 1e9))
    dh = obs.last_real_values(idx["controller"], [ref("controller", "Delta_hat_egr")])[0]
    wc = obs.last_real_values(idx["plant"], [ref("plant", "W_c")])[0]
    r = fmpy_result
    assert dh == pytest.approx(r["controller.Delta_hat_egr"][-1], abs=5e-3)
    assert wc == pytest.approx(r["plant.W_c"][-1], rel=5e-3)
