"""fmu-manipulation-toolbox's `fmutool -check` (XSD validation of modelDescription.xml and the
semantic rules of FMI 2.0 §2.2.7/§2.2.8 that the schema cannot express) on every packaged FMU
(issue #4, part 7). Needs tests/requirements-tools.txt."""

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from fmu_tools import GENERIC_FMUS, fmu_path


def fmutool():
    exe = Path(sys.executable).with_name("fmutool")
    if not exe.exists():
        found = shutil.which("fmutool")
        if not found:
            pytest.fail("fmutool is missing: pip install -r tests/requirements-tools.txt "
                        "(fmu-manipulation-toolbox==2.0)")
        exe = Path(found)
    return str(exe)


def check(path):
    r = subprocess.run([fmutool(), "-input", str(path), "-check"], capture_output=True, text=True, timeout=120)
    return r, r.stdout + r.stderr


def test_fmutool_is_the_pinned_version():
    r = subprocess.run([fmutool(), "-h"], capture_output=True, text=True, timeout=60)
    assert "FMU Manipulation Toolbox version 2.0" in r.stdout + r.stderr


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_fmutool_check_passes(name):
    r, out = check(fmu_path(name))
    assert r.returncode == 0, out
    assert "This FMU seems to be compliant with FMI-2.0." in out, out
    assert "No semantic error against the FMI-2 standard." in out, out
    assert not re.search(r"^(ERROR|WARNING)\b", out, re.M), out


def test_fmutool_check_fails_on_a_broken_fmu(plant_fmu, tmp_path):
    """Negative control: an output declared fixed (not allowed for causality output) and an
    unknown attribute value must make `-check` fail."""
    bad = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(plant_fmu) as zin, zipfile.ZipFile(bad, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                md = data.decode()
                md = md.replace('causality="output" variability="continuous"',
                                'causality="output" variability="fixed"', 1)
                md = md.replace('canHandleVariableCommunicationStepSize="true"',
                                'canHandleVariableCommunicationStepSize="maybe"', 1)
                data = md.encode()
            zout.writestr(item, data)
    r, out = check(bad)
    assert r.returncode != 0, out
    assert "does not validate" in out and "variability" in out, out
