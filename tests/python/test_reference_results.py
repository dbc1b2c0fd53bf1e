"""Reference results inside the FMUs (issue 13 item 4): FMI-LS-REF in extra/org.fmi-standard.fmi-ls-ref/
(manifest, MA-HS-Experiments file, stimuli and reference CSV), replayed with fmpy from the FMU's own
files; the first run as in fmpy's README (`fmpy simulate --show-plot`, headless); the documentation
rendered from Markdown (item 5)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from fmu_tools import GENERIC_FMUS, fmu_path, unpacked

LS = "extra/org.fmi-standard.fmi-ls-ref"
NS_LS = "{http://fmi-standard.org/fmi-ls-manifest}"
NS_EXP = "{http://modelica.org/HSExperiments1/HSExperiments}"


def experiment(name):
    d = unpacked(fmu_path(name)) / LS
    root = ET.parse(d / "fmi-ls-manifest.xml").getroot()
    assert root.tag == "fmiReferences"
    assert root.get(f"{NS_LS}fmi-ls-name") == "org.fmi-standard.fmi-ls-ref"
    assert root.get(f"{NS_LS}fmi-ls-version") and root.get(f"{NS_LS}fmi-ls-description")
    related = {r.get("source"): r for r in root.findall("Related")}
    assert related["experiments.xml"].get("type") == "application/x-ma-hs-experiments"
    assert related["experiments.xml"].get("role") == "experiment/validation"
    for src in related:
        assert (d / src).is_file(), f"{src} is listed in the manifest but not in the FMU"
    exps = ET.parse(d / "experiments.xml").getroot()
    assert exps.tag == f"{NS_EXP}Experiments"
    (e,) = exps.findall(f"{NS_EXP}TransientExperiment")
    stim = d / e.find(f"{NS_EXP}Stimuli").get("source")
    ref = d / e.find(f"{NS_EXP}References").get("source")
    return dict(start=float(e.get("startTime")), stop=float(e.get("stopTime")), step=float(e.get("stepSize")),
                stimuli=read_csv(stim), reference=read_csv(ref))


def replay(name, exp, fmu=None):
    return simulate_fmu(str(fmu or fmu_path(name)), start_time=exp["start"], stop_time=exp["stop"],
                        step_size=exp["step"], output_interval=exp["step"], input=exp["stimuli"],
                        output=list(exp["reference"].dtype.names[1:]))


def compare(sim, ref, rtol):
    """Largest relative deviation per column (outputs interpolated at the reference instants)."""
    assert len(sim) == len(ref) and np.allclose(sim["time"], ref["time"], rtol=0, atol=1e-9)
    bad = {}
    for n in ref.dtype.names[1:]:
        s, r = sim[n].astype(float), ref[n]
        scale = np.maximum(np.abs(r), np.max(np.abs(r)) * 1e-6 + 1e-300)
        err = float(np.max(np.abs(s - r) / scale))
        if not err <= rtol:
            bad[n] = err
    return bad


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_reference_results_replay_with_fmpy(name):
    exp = experiment(name)
    ref = exp["reference"]
    assert len(ref) == round((exp["stop"] - exp["start"]) / exp["step"]) + 1
    sim = replay(name, exp)
    # same code, same call sequence: only fmpy's input interpolation at the sample instants can
    # differ, by rounding
    bad = compare(sim, ref, rtol=1e-9)
    assert not bad, bad
    # the reference run is not flat: every input column of the stimuli and the main outputs move
    moving = [n for n in ref.dtype.names[1:] if np.ptp(ref[n]) > 1e-6 * max(1.0, np.max(np.abs(ref[n])))]
    assert len(moving) >= 5, moving


def test_replay_detects_a_changed_model(tmp_path):
    """Negative control: the plant with fault_vgt_flow = +1 % from t = 0 must not match its reference."""
    exp = experiment("DieselAirPath")
    sim = simulate_fmu(str(fmu_path("DieselAirPath")), stop_time=exp["stop"], step_size=exp["step"],
                       output_interval=exp["step"], input=exp["stimuli"], output=list(exp["reference"].dtype.names[1:]),
                       start_values={"fault_vgt_flow": 0.01, "fault_vgt_flow_time": 0.0})
    assert compare(sim, exp["reference"], rtol=1e-9)


def test_plant_reference_is_the_published_vgt_step():
    """The plant's reference run: W_c at the published checkpoints of the first VGT step test
    (75 -> 65 % at t = 1 s; the same values as tests/python/test_plant_fmu.py)."""
    from test_plant_fmu import CHECK_T, WC_CASE1
    exp = experiment("DieselAirPath")
    stim, ref = exp["stimuli"], exp["reference"]
    assert set(stim.dtype.names) == {"time", "n_e", "u_delta", "u_egr", "u_vgt"}
    assert stim["u_vgt"][0] == 75.0 and stim["u_vgt"][-1] == 65.0
    for t, w in zip(CHECK_T, WC_CASE1):
        k = int(np.argmin(np.abs(ref["time"] - t)))
        assert ref["W_c"][k] == pytest.approx(w, rel=1e-4), t


def test_default_run_is_the_published_vgt_step_at_t0():
    """`fmpy simulate DieselAirPath.fmu` without options (docs/fmi-design.md#default-run): not flat,
    the plant's published VGT step 75 -> 65 % at t = 0 from the steady state at 75 % (init_u_vgt;
    the start value of u_vgt is 65 %) — the shipped reference run, whose step is at t = 1 s,
    shifted by 1 s, every output; W_c at the published checkpoints."""
    from fmpy import read_model_description
    from test_plant_fmu import CHECK_T, WC_CASE1
    md = read_model_description(str(fmu_path("DieselAirPath")))
    de = md.defaultExperiment
    sim = simulate_fmu(str(fmu_path("DieselAirPath")))
    t = sim["time"]
    assert t[0] == float(de.startTime) and t[-1] == pytest.approx(float(de.stopTime))
    assert np.allclose(np.diff(t), float(de.stepSize))
    ref = experiment("DieselAirPath")["reference"]
    k0 = int(np.argmin(np.abs(ref["time"] - 1.0)))
    n = len(ref) - k0
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert set(outputs) == set(ref.dtype.names[1:])
    moving = [o for o in outputs if np.ptp(sim[o]) > 1e-3 * np.max(np.abs(sim[o]))]
    assert {"W_c", "p_em", "p_im", "omega_t", "u_vgt_act", "W_t", "lambda_O"} <= set(moving), moving
    # the same model and inputs 1 s later: only the rounding of the times (delay breakpoints,
    # sub-step cuts) differs
    errs = {o: float(np.max(np.abs(sim[o][:n] - ref[o][k0:])) / np.max(np.abs(ref[o][k0:]))) for o in outputs}
    assert max(errs.values()) < 1e-7, errs
    for tc, w in zip(CHECK_T, WC_CASE1):
        k = int(np.argmin(np.abs(t - (tc - 1.0))))
        assert sim["W_c"][k] == pytest.approx(w, rel=1e-4), tc


def test_controller_reference_is_a_closed_loop_with_a_detected_fault():
    exp = experiment("AirPathFTC")
    ref = exp["reference"]
    t = ref["time"]
    assert set(exp["stimuli"].dtype.names) == {"time", "n_e", "u_delta", "p_im", "p_em", "W_c", "omega_t", "T_em"}
    # EGR flow fault +10 % injected in the plant at t = 4 s: flagged after it, not before
    assert not ref["fault_egr"][t < 4.0].any()
    assert ref["fault_egr"][t > 15.0].all()
    assert not ref["fault_vgt"].any() and not ref["fault_leak"].any()
    assert ref["Delta_hat_egr"][-1] == pytest.approx(0.10, abs=0.05)


def fmpy_show_plot(name, tmp_path, *extra):
    """`fmpy simulate X.fmu --show-plot ...` as in fmpy's README, headless. fmpy plots with plotly,
    whose browser renderer serves the figure once on the loopback interface and opens it with
    $BROWSER: here a script that fetches it with curl into a file. Returns (process, html)."""
    out = tmp_path / f"{name}.html"
    browser = tmp_path / "browser.sh"
    browser.write_text(f'#!/bin/sh\ncurl -s -o "{out}" "$1" &\n')  # in the background: fmpy waits for it
    browser.chmod(0o755)
    env = dict(os.environ, PLOTLY_RENDERER="browser", BROWSER=str(browser))
    r = subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(fmu_path(name)), "--show-plot", *extra],
                       capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path)
    html = ""
    for _ in range(100):  # curl finishes writing after fmpy has served the page
        if out.exists() and out.read_text().rstrip().endswith("</html>"):
            html = out.read_text()
            break
        time.sleep(0.1)
    return r, html


PLOTTED = {"DieselAirPath": ["p_im", "p_em", "W_c", "omega_t", "u_vgt_act", "lambda_O", "x_egr"],
           "AirPathFTC": ["u_egr", "u_vgt", "W_c_ref", "p_em_ref", "Delta_hat_egr", "fault_egr"]}


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_fmpy_simulate_show_plot_writes_the_figure(name, tmp_path):
    r, html = fmpy_show_plot(name, tmp_path, "--output-variables", *PLOTTED[name])
    assert r.returncode == 0, r.stdout + r.stderr
    assert "plotly" in html.lower() and len(html) > 10_000
    for v in PLOTTED[name]:
        assert f'"{v}' in html, v


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_fmpy_simulate_show_plot_without_options(name, tmp_path):
    """fmpy plots every output in its own row (at most 19) and plotly refuses more than 17 rows:
    each FMU has at most 17 outputs, all of them in the figure of the default run."""
    from fmpy import read_model_description
    outputs = [v.name for v in read_model_description(str(fmu_path(name))).modelVariables if v.causality == "output"]
    assert 0 < len(outputs) <= 17, outputs
    r, html = fmpy_show_plot(name, tmp_path)
    assert r.returncode == 0 and html, r.stderr[-800:]
    for v in outputs:
        assert f'"{v}' in html, v


@pytest.mark.parametrize("name", GENERIC_FMUS)
def test_documentation_is_html_with_sources_interface_figure_and_platforms(name):
    with zipfile.ZipFile(fmu_path(name)) as z:
        html = z.read("documentation/index.html").decode()
    assert html.startswith("<!DOCTYPE html>")
    assert "<pre>" not in html.split("<h2>Reference run")[0].split("<h2>")[1], "raw Markdown in <pre>"
    assert "<table>" in html and "<h2>Interface</h2>" in html and "<h2>Platforms</h2>" in html
    assert "<svg" in html and "<polyline" in html
    assert re.search(r"\(4\.\d+\)|\(5\.\d+\)|\(6\.\d+\)", html), "no thesis equation numbers"
    assert "Wahlstr" in html
    assert not re.search(r"\bspec\b", html), re.findall(r".{60}\bspec\b.{60}", html)[:5]
    assert "has not been run" in html  # darwin64: said, not faked
    for unit in ("Pa", "kg/s", "rpm") if name == "DieselAirPath" else ("%", "kg/s"):
        assert f"<td>{unit}</td>" in html
