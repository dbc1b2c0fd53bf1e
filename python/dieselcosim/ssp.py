"""An SSP 1.0 (System Structure and Parameterization) package of the closed loop: both FMUs,
their connections, the operating point and the fault parameters of a scenario.

    from dieselcosim.ssp import write_ssp
    write_ssp("out/ClosedLoop_F1.ssp", "F1", algorithm="CESTA_L2", n_e=1500, u_delta=120)

The `.ssp` holds `SystemStructure.ssd` (components with inline `ParameterBindings`, names
relative to the component, as libcosim reads them), `resources/DieselAirPath.fmu`,
`resources/AirPathFTC.fmu`, and `resources/ClosedLoop.ssv` (the same values with
`component.variable` names, for `fmpy.ssp.simulation.simulate_ssp(parameter_set=...)`).
"""

from __future__ import annotations

import pathlib
import zipfile
from xml.sax.saxutils import quoteattr

from .cosim import ALGORITHMS, PLANT_TO_CTRL, SCENARIOS
from .fmu import FMU_DIR

NS = ('xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')

# Connected inputs only (fmpy.ssp requires every input connector to be connected); the drive
# inputs n_e, u_delta are start values in the ParameterBindings (a constant operating point).
PLANT_IN = ["u_egr", "u_vgt"]
PLANT_OUT = PLANT_TO_CTRL
CTRL_IN = list(PLANT_TO_CTRL)
# SSP connectors of kind "output" are FMU outputs: the controller's Real outputs (the set-point
# and demand signals it logs are locals of the FMU, readable by name but not connectors).
CTRL_OUTS = ["u_egr", "u_vgt", "Delta_hat_egr", "Delta_hat_vgt", "leak_hat_egr", "u_delta_max"]


def _value(v):
    if isinstance(v, bool):
        return f'<ssv:Boolean value="{"true" if v else "false"}"/>'
    if isinstance(v, int):
        return f'<ssv:Integer value="{v}"/>'
    return f'<ssv:Real value="{float(v)!r}"/>'


def _parameters(values, prefix=""):
    return "".join(f'<ssv:Parameter name={quoteattr(prefix + k)}>{_value(v)}</ssv:Parameter>' for k, v in values.items())


def _connectors(inputs, outputs):
    c = [f'<ssd:Connector name="{n}" kind="input"><ssc:Real/></ssd:Connector>' for n in inputs]
    c += [f'<ssd:Connector name="{n}" kind="output"><ssc:Real/></ssd:Connector>' for n in outputs]
    return "<ssd:Connectors>" + "".join(c) + "</ssd:Connectors>"


def system_values(scenario="F0", algorithm="CESTA_L2", n_e=1500.0, u_delta=120.0):
    """The start values of the two components for a constant operating point."""
    plant = {"n_e": float(n_e), "u_delta": float(u_delta), "u_egr": 40.0, "u_vgt": 25.0}
    plant.update({k: float(v) for k, v in SCENARIOS[scenario][0].items()})
    ctrl = {"n_e": float(n_e), "u_delta": float(u_delta), "algorithm_code": ALGORITHMS.index(algorithm) + 1}
    return plant, ctrl


def ssd_text(scenario="F0", algorithm="CESTA_L2", n_e=1500.0, u_delta=120.0, stop_time=60.0):
    plant, ctrl = system_values(scenario, algorithm, n_e, u_delta)
    conns = [("plant", x, "controller", x) for x in PLANT_OUT] + [("controller", x, "plant", x) for x in ("u_egr", "u_vgt")]
    comp = lambda name, src, ins, outs, vals: (  # noqa: E731
        f'<ssd:Component name="{name}" source="resources/{src}" type="application/x-fmu-sharedlibrary">'
        f'{_connectors(ins, outs)}<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
        f'<ssv:ParameterSet version="1.0" name="{name}"><ssv:Parameters>{_parameters(vals)}</ssv:Parameters>'
        f'</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component>')
    return (
        f'<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<ssd:SystemStructureDescription {NS} version="1.0" name="AirPathClosedLoop">'
        f'<ssd:System name="ClosedLoop" description="AirPathFTC ({algorithm}) controlling DieselAirPath, scenario {scenario}, '
        f'n_e = {n_e} rpm, u_delta = {u_delta} mg/cycle"><ssd:Elements>'
        + comp("plant", "DieselAirPath.fmu", PLANT_IN, PLANT_OUT, plant)
        + comp("controller", "AirPathFTC.fmu", CTRL_IN, CTRL_OUTS, ctrl)
        + "</ssd:Elements><ssd:Connections>"
        + "".join(f'<ssd:Connection startElement="{a}" startConnector="{b}" endElement="{c}" endConnector="{d}"/>'
                  for a, b, c, d in conns)
        + f'</ssd:Connections></ssd:System><ssd:DefaultExperiment startTime="0.0" stopTime="{stop_time!r}"/>'
        + "</ssd:SystemStructureDescription>\n")


def ssv_text(scenario="F0", algorithm="CESTA_L2", n_e=1500.0, u_delta=120.0):
    plant, ctrl = system_values(scenario, algorithm, n_e, u_delta)
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet {NS} version="1.0" name="ClosedLoop">'
            f'<ssv:Parameters>{_parameters(plant, "plant.")}{_parameters(ctrl, "controller.")}</ssv:Parameters>'
            '</ssv:ParameterSet>\n')


def write_ssp(path, scenario="F0", algorithm="CESTA_L2", n_e=1500.0, u_delta=120.0, stop_time=60.0, fmu_dir=FMU_DIR):
    """Writes the .ssp (a zip with fixed timestamps) and returns its path."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    entries = [("SystemStructure.ssd", ssd_text(scenario, algorithm, n_e, u_delta, stop_time).encode()),
               ("resources/ClosedLoop.ssv", ssv_text(scenario, algorithm, n_e, u_delta).encode()),
               ("resources/DieselAirPath.fmu", (pathlib.Path(fmu_dir) / "DieselAirPath.fmu").read_bytes()),
               ("resources/AirPathFTC.fmu", (pathlib.Path(fmu_dir) / "AirPathFTC.fmu").read_bytes())]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries:
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
    return path
