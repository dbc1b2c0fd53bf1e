"""The independent C importer (tests/c_importer/importer.c) on the packaged FMUs: all 44 FMI 2.0
symbols, the full life cycle with every status checked, reset reproducibility, FMU state round
trips, misuse calls refused with a logged error, and agreement with fmpy to 1e-12; plus 100
instances in 100 threads, bit for bit against one instance (issue #4, parts 1 and 3)."""

import math
import re
import shutil

import pytest

from dieselcosim import plant_run
from fmu_tools import (GENERIC_FMUS, compile_importer, fmu_path, parse_outputs, require_tool,
                       run_importer, scenario_args, summary_counts, unpacked)

# The plant scenario: the second published VGT step test (docs/plant-model.md#published-vgt-step-tests) and its VGT step 30 -> 25 % at t = 1 s.
CASE2 = dict(n_e=1500.0, u_delta=110.0, u_egr=80.0, u_vgt=30.0)
STEP_AT = {100: dict(u_vgt=25.0)}
N_STEPS = 200
COMPARED = ["p_im", "p_em", "W_c", "omega_t", "T_em", "lambda_O", "x_egr", "W_egr", "W_t", "M_e", "X_Oim", "p_em_true"]
MISUSE_CASES = 11  # misuse lines the importer prints for an FMU with a Real input


def test_importer_compiles_without_warnings(tmp_path):
    r = compile_importer(tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "", f"compiler output with -Wall -Wextra -Werror: {r.stderr}"


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_lifecycle_reset_state_and_misuse(name):
    d = unpacked(fmu_path(name))
    r = run_importer(d, "--check", "--steps", 100, timeout=120)
    assert r.returncode == 0, f"importer failed:\n{r.stdout}\n{r.stderr}"
    assert "symbols: 44 of 44 FMI 2.0 functions resolve" in r.stdout
    checks, failed = summary_counts(r.stdout)
    assert failed == 0 and checks > 100
    misuse = re.findall(r"^misuse ok: (.*?) +-> fmi2Error, logged: (.+)$", r.stdout, re.M)
    assert len(misuse) >= MISUSE_CASES, r.stdout
    assert all(msg.strip() for _, msg in misuse)
    outputs = parse_outputs(r.stdout)
    assert outputs and all(math.isfinite(v) for v in outputs.values())


def test_outputs_match_fmpy_to_1e_12(plant_fmu):
    d = unpacked(plant_fmu)
    r = run_importer(d, "--check", "--steps", N_STEPS, "--quiet", *scenario_args(CASE2, STEP_AT), timeout=120)
    assert r.returncode == 0, f"importer failed:\n{r.stdout}\n{r.stderr}"
    c_out = parse_outputs(r.stdout)
    profile = [(0.0, CASE2), (1.0, STEP_AT[100])]
    py = plant_run(profile, N_STEPS * 0.01, list(c_out), dt=0.01, fmu_path=plant_fmu)
    for name in COMPARED:
        assert c_out[name] == pytest.approx(py[name][-1], rel=1e-12, abs=0.0), name
    # the whole output vector, not only the chosen few
    diffs = {n: (v, py[n][-1]) for n, v in c_out.items() if v != pytest.approx(py[n][-1], rel=1e-12, abs=1e-300)}
    assert not diffs, diffs
    # the step at t = 1 s did act (a scenario that is not the start values)
    assert py["W_c"][-1] != py["W_c"][99]


def test_importer_fails_on_a_broken_fmu(plant_fmu, tmp_path):
    """Negative controls: the importer must notice a GUID mismatch and a missing variable."""
    src = unpacked(plant_fmu)
    bad = tmp_path / "guid"
    shutil.copytree(src, bad)
    md = (bad / "modelDescription.xml").read_text()
    guid = re.search(r'guid="([^"]+)"', md).group(1)
    (bad / "modelDescription.xml").write_text(md.replace(guid, "{11111111-2222-3333-4444-555555555555}", 1))
    r = run_importer(bad, "--check", "--steps", 5, timeout=60)
    assert r.returncode == 1 and "fmi2Instantiate returned NULL" in r.stderr, r.stdout + r.stderr
    bad2 = tmp_path / "vr"
    shutil.copytree(src, bad2)
    # the first output's value reference changed to one the binary does not know
    m = re.search(r'<ScalarVariable name="[^"]*" valueReference="(\d+)"[^>]*causality="output"', md)
    broken = md[:m.start(1)] + "99999" + md[m.end(1):]
    (bad2 / "modelDescription.xml").write_text(broken)
    r = run_importer(bad2, "--check", "--steps", 5, timeout=60)
    assert r.returncode == 1 and "fmi2GetReal(outputs) after step 0 returned fmi2Error" in r.stderr, r.stderr


def test_100_instances_in_100_threads_are_bit_identical(plant_fmu):
    d = unpacked(plant_fmu)
    r = run_importer(d, "--threads", 100, "--steps", 300, *scenario_args(CASE2, STEP_AT), timeout=180)
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"
    m = re.search(r"^threads: (\d+) instances in (\d+) threads, (\d+) steps each, (\d+) outputs: "
                  r"(\d+) instances differ or failed, (\d+) values differ", r.stdout, re.M)
    assert m, r.stdout
    assert int(m.group(1)) == 100 and int(m.group(3)) == 300 and int(m.group(4)) > 10
    assert int(m.group(5)) == 0 and int(m.group(6)) == 0


def test_thread_comparison_detects_a_difference(plant_fmu):
    """Negative control: one thread's input changed by 1e-9 relative must be reported."""
    d = unpacked(plant_fmu)
    r = run_importer(d, "--threads", 8, "--steps", 50, "--self-test-perturb", *scenario_args(CASE2), timeout=120)
    assert r.returncode == 1, r.stdout
    assert "1 instances differ or failed" in r.stdout and "thread-7: output" in r.stderr, r.stdout + r.stderr


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_threads_have_no_data_race_under_helgrind(name):
    """4 threads (instantiate, initialize, step, free at once) under valgrind's race detector."""
    valgrind = require_tool("valgrind")
    d = unpacked(fmu_path(name))
    fast = ["--set", "init_steady_state=false"] if name == "DieselAirPath" else []
    r = run_importer(d, "--threads", 4, "--steps", 20, "--quiet", *fast,
                     wrapper=[valgrind, "--tool=helgrind", "--error-exitcode=99", "-q"], timeout=180)
    assert r.returncode == 0, f"helgrind reported errors (exit {r.returncode}):\n{r.stderr[-6000:]}"
    assert "0 instances differ or failed" in r.stdout


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_threads_generic(name):
    """Every packaged FMU: 16 threads at their start values, identical to one instance."""
    d = unpacked(fmu_path(name))
    r = run_importer(d, "--threads", 16, "--steps", 50, "--quiet", timeout=120)
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"
    assert "0 instances differ or failed, 0 values differ" in r.stdout
