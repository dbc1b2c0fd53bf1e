import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

FMU_DIR = ROOT / "fmus"


def _fmu(name):
    p = FMU_DIR / f"{name}.fmu"
    if not p.exists():
        pytest.fail(f"{p} is missing: build it with `cargo xtask fmu` (tests do not skip)")
    return p


@pytest.fixture(scope="session")
def plant_fmu():
    return _fmu("DieselAirPath")


@pytest.fixture(scope="session")
def ctrl_fmu():
    return _fmu("AirPathFTC")


@pytest.fixture(scope="session")
def closed_loop_runs(plant_fmu, ctrl_fmu):
    """Every algorithm on every thesis scenario F0-F4 (docs/controller.md#evaluation-scenarios), under fmpy co-simulation of the
    two packaged FMUs at a 10 ms communication step; computed once per test session."""
    from dieselcosim.cosim import ALGORITHMS, SCENARIOS, closed_loop, metrics
    runs = {}
    for alg in ALGORITHMS:
        for scen in SCENARIOS:
            r = closed_loop(alg, scen)
            runs[alg, scen] = (r, metrics(r))
    return runs
