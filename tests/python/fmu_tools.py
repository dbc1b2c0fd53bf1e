"""Helpers of the robustness tests (issue #4): the C importer (compiled once per process), FMU
unpacking, and the list of packaged FMUs the generic tests run on.

Everything takes the FMU path as a parameter and works for any FMI 2.0 co-simulation FMU;
value references are looked up by name in the FMU's modelDescription.xml.
"""

from __future__ import annotations

import functools
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "fmus"
TESTS = ROOT / "tests"
IMPORTER_SRC = TESTS / "c_importer" / "importer.c"
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-pthread"]

# The FMUs the generic tests run on: the plant always (a missing file is a failure, not a skip),
# and every other packaged FMU (AirPathFTC.fmu once it is built).
GENERIC_FMUS = sorted({"DieselAirPath"} | {p.stem for p in FMU_DIR.glob("*.fmu")})


def fmu_path(name: str) -> pathlib.Path:
    p = FMU_DIR / f"{name}.fmu"
    if not p.exists():
        import pytest
        pytest.fail(f"{p} is missing: build it with `cargo xtask fmu` (tests do not skip)")
    return p


def require_tool(name: str) -> str:
    exe = shutil.which(name)
    if exe is None:
        import pytest
        pytest.fail(f"{name} is not installed (apt-get install {name}); these tests need it")
    return exe


_TMP = None


def _tmp() -> pathlib.Path:
    global _TMP
    if _TMP is None:
        _TMP = pathlib.Path(tempfile.mkdtemp(prefix="fmu-robustness-"))
        import atexit
        atexit.register(shutil.rmtree, _TMP, True)
    return _TMP


def compile_importer(out_dir: pathlib.Path) -> subprocess.CompletedProcess:
    """gcc -Wall -Wextra -Werror -O1 on tests/c_importer/importer.c into out_dir/importer."""
    gcc = require_tool("gcc")
    return subprocess.run([gcc, *CFLAGS, "-o", str(out_dir / "importer"), str(IMPORTER_SRC), "-ldl", "-lm"],
                          capture_output=True, text=True)


@functools.lru_cache(maxsize=None)
def importer() -> pathlib.Path:
    """The compiled C importer (compiled once per process)."""
    d = _tmp() / "bin"
    d.mkdir(exist_ok=True)
    r = compile_importer(d)
    if r.returncode != 0:
        raise RuntimeError(f"compiling {IMPORTER_SRC} failed:\n{r.stdout}{r.stderr}")
    return d / "importer"


@functools.lru_cache(maxsize=None)
def unpacked(path: str | os.PathLike) -> pathlib.Path:
    """The FMU unpacked into a temporary folder (once per process and FMU)."""
    p = pathlib.Path(path)
    d = _tmp() / f"unpacked-{p.stem}-{abs(hash(str(p.resolve())))}"
    with zipfile.ZipFile(p) as z:
        z.extractall(d)
    return d


def run_importer(fmu_dir, *args, wrapper=(), timeout=300, env=None) -> subprocess.CompletedProcess:
    cmd = [*wrapper, str(importer()), *map(str, args), str(fmu_dir)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)


def scenario_args(start: dict | None = None, at: dict[int, dict] | None = None) -> list[str]:
    """--set / --at options of the importer."""
    out = []
    for k, v in (start or {}).items():
        out += ["--set", f"{k}={_fmt(v)}"]
    for step, values in (at or {}).items():
        for k, v in values.items():
            out += ["--at", f"{step}:{k}={_fmt(v)}"]
    return out


def _fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(float(v)) if isinstance(v, float) else str(v)


def parse_outputs(stdout: str) -> dict[str, float]:
    return {m.group(1): float(m.group(2)) for m in re.finditer(r"^OUTPUT (\S+) (\S+)$", stdout, re.M)}


def summary_counts(stdout: str) -> tuple[int, int]:
    m = re.search(r"^importer: (\d+) checks, (\d+) failed$", stdout, re.M)
    assert m, f"no summary line in the importer's output:\n{stdout[-2000:]}"
    return int(m.group(1)), int(m.group(2))


def python() -> str:
    return sys.executable
