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
