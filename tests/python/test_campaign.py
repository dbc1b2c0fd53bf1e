"""The dieselcosim package's campaign machinery (issue 12): the CLI end to end on a local dask
cluster of 2 workers, an external dask scheduler + worker on 127.0.0.1 (with a killed worker),
resume after a SIGKILLed campaign, bad configs, and the same run through `run`, `campaign` and
the library. Every process a test starts binds to 127.0.0.1, has a time bound and is stopped."""

from __future__ import annotations

import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from dieselcosim import ClosedLoopRig, DriveProfile, FastCycle, closed_loop, fast_profile, get_profile, run_metrics
from dieselcosim.campaign import ConfigError, load_config, read_results, run_campaign, run_id

ROOT = pathlib.Path(__file__).resolve().parents[2]
COLUMNS_AFTER_AXES = ["status", "lambda_O_rms", "x_egr_rms", "lambda_O_min", "tv_u_egr", "tv_u_vgt",
                      "Delta_hat_egr_final", "Delta_hat_vgt_final", "leak_hat_egr_final", "detect_time_egr",
                      "detect_time_vgt", "detect_time_leak", "false_alarm", "false_alarm_s", "fuel_limited_s",
                      "wall_s"]

SMALL = """
duration = 4.0
step = 0.01
[drive]
u_delta = 120.0
[axes]
"controller.algorithm" = ["CESTA_L2", "PI"]
"plant.fault_egr_flow" = [0.0, 0.1]
"plant.fault_egr_flow_time" = [1.0]
"drive.n_e" = [1200.0, 1800]
"controller.u_egr_start" = [40.0, 90.0]
"""


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "python") + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["MPLBACKEND"] = "Agg"
    return env


def _cli(*args, timeout=150, check=True):
    p = subprocess.run([sys.executable, "-m", "dieselcosim", *map(str, args)], capture_output=True, text=True,
                       timeout=timeout, env=_env(), cwd=ROOT)
    if check:
        assert p.returncode == 0, p.stdout + p.stderr
    return p


def _stop(p: subprocess.Popen) -> None:
    """Stops a process started with start_new_session=True and everything in its group."""
    if p.poll() is None:
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(15)
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        p.wait(5)
    except subprocess.TimeoutExpired:
        pass


def _rows(out):
    return {r["run_id"]: r for r in read_results(out).to_pylist()}


def _same(a, b):
    """Rows equal, NaN equal to NaN."""
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and isinstance(b[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


@pytest.fixture(scope="module")
def small_campaign(tmp_path_factory, plant_fmu, ctrl_fmu):
    d = tmp_path_factory.mktemp("campaign")
    (d / "small.toml").write_text(SMALL)
    p = _cli("campaign", d / "small.toml", "--out", d / "out", "--workers", 2)
    return d, p


def test_cli_campaign_on_local_cluster_and_report(small_campaign):
    d, p = small_campaign
    out = d / "out"
    assert "16 runs done (8 failed), 0 already" in p.stdout and "on 2 worker threads" in p.stdout, p.stdout
    assert "campaign: 16/16 runs, 8 failed" in p.stderr and "runs/s" in p.stderr and "ETA" in p.stderr, p.stderr
    t = read_results(out)
    axes = ["controller.algorithm", "plant.fault_egr_flow", "plant.fault_egr_flow_time", "drive.n_e",
            "controller.u_egr_start"]
    assert t.column_names == ["run_id"] + axes + COLUMNS_AFTER_AXES
    rows = _rows(out)
    expected = {r.run_id: r.values for r in load_config(d / "small.toml").runs()}
    assert set(rows) == set(expected) and len(rows) == t.num_rows == 16
    for rid, r in rows.items():
        assert {k: r[k] for k in axes} == expected[rid]
        # Within the declared range [0, 100] of u_egr_start (so the config accepts it) but above
        # u_egr_max = 80: refused by the FMU, recorded with its error, nothing else lost.
        if r["controller.u_egr_start"] > 80.0:
            assert r["status"].startswith("error:") and "u_egr_start must be in" in r["status"], r
            assert math.isnan(r["lambda_O_rms"]) and r["false_alarm"] is None
        else:
            assert r["status"] == "ok", r
            assert all(math.isfinite(r[m]) for m in ("lambda_O_rms", "x_egr_rms", "lambda_O_min", "tv_u_egr",
                                                     "Delta_hat_egr_final", "wall_s")), r
            assert r["false_alarm"] in (True, False)
            if r["plant.fault_egr_flow"] == 0.0:
                assert math.isnan(r["detect_time_egr"])
    # Compacted into one part at the end.
    assert len(list((out / "results.parquet").glob("part-*.parquet"))) == 1

    rep = _cli("report", out)
    md = (out / "report.md").read_text()
    assert "| CESTA_L2 | 8 | 4 |" in md and "| PI | 8 | 4 |" in md, md
    for name in ("estimate_error_fault_egr_flow.png", "detection_time_fault_egr_flow.png"):
        assert (out / "report" / name).stat().st_size > 10_000
        assert f"(report/{name})" in md
    assert "report: 2/2 figures" in rep.stderr


def test_same_run_through_run_campaign_and_library(small_campaign, tmp_path):
    d, _ = small_campaign
    values = {"controller.algorithm": "CESTA_L2", "plant.fault_egr_flow": 0.1, "plant.fault_egr_flow_time": 1.0,
              "drive.n_e": 1800.0, "controller.u_egr_start": 40.0}
    row = _rows(d / "out")[run_id(values)]
    p = _cli("run", "--algorithm", "CESTA_L2", "--n-e", 1800, "--u-delta", 120, "--duration", 4,
             "--set", "plant.fault_egr_flow=0.1", "--set", "plant.fault_egr_flow_time=1.0",
             "--set", "controller.u_egr_start=40.0", "--out", tmp_path / "run", "--no-progress")
    cli = json.loads((tmp_path / "run" / "metrics.json").read_text())["metrics"]
    lib = run_metrics(closed_loop("CESTA_L2", "F0", profile=DriveProfile.constant(1800.0, 120.0, 4.0),
                                  controller_params=dict(u_egr_start=40.0),
                                  plant_params=dict(fault_egr_flow=0.1, fault_egr_flow_time=1.0)))
    for m, v in lib.items():
        if isinstance(v, float) and math.isnan(v):
            assert cli[m] is None and math.isnan(row[m]), m
        else:
            assert cli[m] == v == row[m], (m, cli[m], v, row[m])
    assert f"detect_time_egr      {lib['detect_time_egr']:.6g}" in p.stdout
    assert (tmp_path / "run" / "run.png").stat().st_size > 10_000
    lines = (tmp_path / "run" / "run.csv").read_text().splitlines()
    assert lines[0].startswith("t,n_e,u_delta,W_c") and len(lines) == 402


def test_external_scheduler_and_a_killed_worker(tmp_path, plant_fmu, ctrl_fmu):
    from distributed import Client

    sched_file = tmp_path / "scheduler.json"
    env = _env()
    env["DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES"] = "0"  # a run whose worker dies is recorded at once
    common = dict(env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=open(tmp_path / "dask.log", "w"),
                  start_new_session=True)
    procs = []
    client = None
    try:
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                       "--port", "0", "--no-dashboard", "--scheduler-file", sched_file], **common))
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", "--host", "127.0.0.1",
                                       "--nthreads", "1", "--nworkers", "1", "--no-dashboard", "--death-timeout",
                                       "60", "--scheduler-file", sched_file], **common))
        t0 = time.monotonic()
        while not sched_file.exists() and time.monotonic() - t0 < 60:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        client = Client(address, timeout="30s")
        client.wait_for_workers(1, timeout=60)
        (pid,) = client.run(os.getpid).values()
        cfg = load_config(text=SMALL.replace("duration = 4.0", "duration = 8.0").replace(
            '"controller.u_egr_start" = [40.0, 90.0]', ""))
        rows = []

        def kill_once(row):
            rows.append(row)
            if len(rows) == 1:
                time.sleep(0.1)  # the worker is into its next run
                os.kill(pid, signal.SIGKILL)

        s = run_campaign(cfg, tmp_path / "out", scheduler=address, progress=False, on_row=kill_once)
        assert s.ran == 8 and s.skipped == 0
        res = _rows(tmp_path / "out")
        assert len(res) == 8
        bad = [r["status"] for r in res.values() if r["status"] != "ok"]
        assert 1 <= len(bad) <= 2 and all("KilledWorker" in b for b in bad), bad
        assert s.failed == len(bad)
        # The nanny restarted the worker, which got the FMUs again and ran the rest.
        (pid2,) = client.run(os.getpid).values()
        assert pid2 != pid
    finally:
        if client is not None:
            client.close()
        for p in reversed(procs):
            _stop(p)
    assert all(p.poll() is not None for p in procs)


def test_resume_after_a_killed_campaign(tmp_path, plant_fmu, ctrl_fmu):
    cfg = tmp_path / "c.toml"
    cfg.write_text(SMALL.replace('"controller.u_egr_start" = [40.0, 90.0]', '"noise.seed" = [1, 2, 3]')
                   .replace("duration = 4.0", "duration = 30.0"))
    # 24 runs of 30 s: long enough (several seconds in all) that the campaign cannot finish before
    # its first part file (written every 2 s or 64 rows) appears and the kill comes; with 6 s runs
    # an idle machine finished all 24 first.
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "dieselcosim", "campaign", cfg, "--out", out, "--workers", "1"],
                         env=_env(), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 90 and p.poll() is None and not list(out.glob("results.parquet/part-*")):
            time.sleep(0.1)
    finally:
        os.killpg(p.pid, signal.SIGKILL)  # the client and its cluster, no chance to clean up
        p.wait(10)
    first = _rows(out)
    assert 1 <= len(first) < 24, len(first)
    again = _cli("campaign", cfg, "--out", out, "--workers", 1, "--no-progress")
    assert f"{24 - len(first)} runs done (0 failed), {len(first)} already in" in again.stdout, again.stdout
    rows = _rows(out)
    assert len(rows) == 24 and all(r["status"] == "ok" for r in rows.values())
    for rid, r in first.items():  # kept as they were, not run again
        assert _same(rows[rid], r), (rows[rid], r)
    # A third time: nothing left to do.
    assert "0 runs done (0 failed), 24 already in" in _cli("campaign", cfg, "--out", out, "--workers", 1,
                                                          "--no-progress").stdout
    # Other settings in the same directory are refused before any run.
    cfg.write_text(cfg.read_text().replace("duration = 30.0", "duration = 31.0"))
    bad = _cli("campaign", cfg, "--out", out, "--workers", 1, check=False)
    assert bad.returncode == 2 and "other duration, step or [drive]" in bad.stderr


BAD = [
    ('"plant.fault_egr_flw" = [0.1]', "axes.plant.fault_egr_flw: DieselAirPath has no variable 'fault_egr_flw'"),
    ('"plant.fault_egr_flow" = ["big"]', "axes.plant.fault_egr_flow: 'big' is not a finite number"),
    ('"plant.fault_egr_flow" = [0.1, 20.0]',
     "axes.plant.fault_egr_flow: 20.0 is outside the declared range [-1.0, 10.0]"),
    ('"plant.fault_egr_leak" = [-0.01]', "axes.plant.fault_egr_leak: -0.01 is outside the declared range"),
    ('"controller.algorithm" = ["CESTA_L2", "LQR"]', "axes.controller.algorithm: 'LQR' is not one of"),
    ('"controller.freeze_all" = [1]', "axes.controller.freeze_all: 1 is not true or false"),
    ('"plant.W_c" = [0.2]', "axes.plant.W_c: DieselAirPath.W_c is not a parameter (causality output"),
    ('"plant.u_egr" = [50.0]', "axes.plant.u_egr: DieselAirPath.u_egr is an input driven by the closed loop"),
    ('"noise.seed" = [1.5]', "axes.noise.seed: 1.5 is not a non-negative integer seed"),
    ('"noise.seed" = []', "axes.noise.seed: empty list of values"),
    ('"engine.n_e" = [1500.0]', "axes.engine.n_e: unknown axis"),
    ('"drive.n_e" = [1500.0, 1500]', "axes.drive.n_e: repeated value"),
]


@pytest.mark.parametrize("line,message", BAD, ids=[b[0].split("=")[0].strip(' "') for b in BAD])
def test_bad_config_names_the_key(line, message, plant_fmu, ctrl_fmu):
    text = f"duration = 5.0\n[drive]\nn_e = 1500.0\nu_delta = 120.0\n[axes]\n{line}\n"
    with pytest.raises(ConfigError) as e:
        load_config(text=text)
    assert message in str(e.value)


@pytest.mark.parametrize("text,message", [
    ("[drive]\nn_e = 1500.0\nu_delta = 1.0\n", "duration: missing"),
    ("duration = 5.0\nstep = 10.0\n[drive]\nn_e = 1500.0\nu_delta = 1.0\n", "step: 10.0 s is longer"),
    ("duration = 5.0\n[drive]\nn_e = 1500.0\n", "drive.u_delta: missing"),
    ("duration = 5.0\n[drive]\nprofile = \"thesis\"\n[axes]\n\"drive.n_e\" = [1500.0]\n",
     "axes.drive.n_e: an operating-point axis needs a constant drive"),
    ("duration = 5.0\n[drive]\nprofile = \"nope\"\n", "drive.profile: 'nope' is neither one of"),
    ("duration = 5.0\nworkers = 3\n[drive]\nn_e = 1500.0\nu_delta = 1.0\n", "workers: unknown top-level key"),
])
def test_bad_config_settings(text, message, plant_fmu, ctrl_fmu):
    with pytest.raises(ConfigError) as e:
        load_config(text=text)
    assert message in str(e.value)


def test_bad_config_on_the_cli_fails_before_any_run(tmp_path, plant_fmu, ctrl_fmu):
    (tmp_path / "bad.toml").write_text(SMALL.replace('"plant.fault_egr_flow" = [0.0, 0.1]',
                                                     '"plant.fault_egr_flow" = [0.0, 11.0]'))
    p = _cli("campaign", tmp_path / "bad.toml", "--out", tmp_path / "out", "--workers", 2, check=False)
    assert p.returncode == 2 and "bad config: axes.plant.fault_egr_flow: 11.0 is outside" in p.stderr, p.stderr
    assert not (tmp_path / "out").exists()


def test_rig_reuse_with_reset_equals_fresh_instances(plant_fmu, ctrl_fmu):
    prof = DriveProfile.from_segments([(1.0, 1500.0, 120.0), (1.0, 1700.0, 90.0)])
    fresh = closed_loop("STA", "F0", profile=prof, plant_params=dict(fault_egr_flow=0.1, fault_egr_flow_time=0.5))
    with ClosedLoopRig() as rig:
        a = rig.run("STA", "F0", profile=prof, plant_params=dict(fault_egr_flow=0.1, fault_egr_flow_time=0.5))
        rig.run("PI", "F0", profile=prof)
        with pytest.raises(RuntimeError, match="cannot set 'eps_bl'.*below its minimum"):
            rig.run("STA", "F0", profile=prof, controller_params=dict(eps_bl=-1.0))
        b = rig.run("STA", "F0", profile=prof, plant_params=dict(fault_egr_flow=0.1, fault_egr_flow_time=0.5))
        assert rig.instantiations == 1 and rig.runs == 4
    for k in ("W_c", "p_em", "u_egr", "u_vgt", "Delta_hat_egr"):
        assert np.array_equal(fresh[k], a[k]) and np.array_equal(fresh[k], b[k]), k


def test_sensor_noise_is_seeded(plant_fmu, ctrl_fmu):
    prof = DriveProfile.constant(1500.0, 120.0, 2.0)
    with ClosedLoopRig() as rig:
        runs = [rig.run("CESTA_L2", profile=prof, noise_seed=s) for s in (None, 7, 7, 8)]
    clean, a, b, c = (r["u_egr"] for r in runs)
    assert np.array_equal(a, b) and not np.array_equal(a, c) and not np.array_equal(a, clean)
    # The logged plant outputs are the true (noise-free) values: a smooth W_c, not one with 2 g/s noise.
    assert np.std(np.diff(runs[1]["W_c"][50:])) < 2e-4


def test_profiles():
    th = get_profile("thesis")
    ne, ud = th.sample(0.01, 18000)
    assert th.duration == 180.0 and list(th.steps) == [20.0 * k for k in range(1, 9)]
    assert ne[1999] == 1500.0 and ud[1999] == 120.0 and ud[2000] == 160.0 and ne[17999] == 1200.0
    f1, f2, f3 = fast_profile(3, 60.0), fast_profile(3, 60.0), fast_profile(4, 60.0)
    assert f1 == f2 and f1 != f3 and f1.duration == 60.0
    # The fast profile is the FastCycle (the Rust crate's ftc_design::sim::FastCycle): every target
    # change a step time, 5 s at the start, then 1-3 s per target, steps and ramps.
    cyc = FastCycle(3, 60.0)
    starts = cyc.starts()
    assert list(f1.steps) == list(starts[1:]) and starts[1] == 5.0
    gaps = np.diff(starts[1:])
    assert np.all(gaps >= 1.0) and np.all(gaps < 3.0)
    ramps = sum(s[3] > 0 for s in cyc.segments[1:])
    assert 5 <= ramps <= len(cyc.segments) - 6
    ne, ud = f1.sample(0.01, 6000)
    assert ne.min() >= 1000.0 and ne.max() <= 2000.0 and ud.min() >= 50.0 and ud.max() <= 210.0
    # Sampling is the cycle itself, bit for bit; the breakpoints interpolated give the same cycle.
    exact = np.array([cyc.at(k * 0.01) for k in range(6000)])
    assert np.array_equal(ne, exact[:, 0]) and np.array_equal(ud, exact[:, 1])
    bp = DriveProfile(f1.t, f1.n_e, f1.u_delta, "bp", f1.steps).sample(0.01, 6000)
    assert np.allclose(bp[0], ne, rtol=0, atol=1e-6) and np.allclose(bp[1], ud, rtol=0, atol=1e-6)
    # A campaign's workers rebuild the same exact profile from the resolved points.
    from dieselcosim.campaign import _profile_points, drive_profile
    d = {"drive": {"profile": "fast", "points": _profile_points(f1)}, "duration": 60.0}
    w = drive_profile(d, {}).sample(0.01, 6000)
    assert np.array_equal(w[0], ne) and np.array_equal(w[1], ud)


def test_csv_profile(tmp_path):
    p = tmp_path / "cycle.csv"
    p.write_text("time,n_e,u_delta\n0,1000,50\n1,2000,150\n1,1500,100\n3,1500,100\n")
    prof = get_profile(str(p))
    ne, ud = prof.sample(0.5, 8)
    assert list(ne) == [1000.0, 1500.0, 1500.0, 1500.0, 1500.0, 1500.0, 1500.0, 1500.0]
    assert list(ud) == [50.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0]
    assert prof.steps == (1.0,)
    ne, _ = prof.sample(0.25, 4)
    assert list(ne) == [1000.0, 1250.0, 1500.0, 1750.0]
    p.write_text("t,n,u\n0,1,2\n")
    with pytest.raises(ValueError, match="header"):
        get_profile(str(p))


def test_run_id_is_stable_and_normalised(plant_fmu, ctrl_fmu):
    a = load_config(text='duration = 1.0\n[drive]\nu_delta = 100.0\n[axes]\n"drive.n_e" = [1500]\n')
    b = load_config(text='duration = 1.0\n[drive]\nu_delta = 100.0\n[axes]\n"drive.n_e" = [1500.0]\n')
    (ra,), (rb,) = list(a.runs()), list(b.runs())
    assert ra.run_id == rb.run_id == run_id({"controller.algorithm": "CESTA_L2", "drive.n_e": 1500.0})
    assert run_id({"x": 1.0, "y": 2.0}) == run_id({"y": 2.0, "x": 1.0}) != run_id({"x": 2.0, "y": 1.0})


def test_a_registered_profile_reaches_the_workers_through_the_settings(plant_fmu, ctrl_fmu):
    from dieselcosim import register_profile
    from dieselcosim.campaign import drive_profile
    from dieselcosim.profiles import PROFILES

    ramp = DriveProfile((0.0, 10.0), (1000.0, 2000.0), (60.0, 200.0), "ramp")
    register_profile("test_ramp", lambda seed, duration: ramp)
    try:
        cfg = load_config(text='duration = 5.0\n[drive]\nprofile = "test_ramp"\n')
        # Resolved in this process: a worker that never saw register_profile gets the points.
        assert drive_profile(cfg.settings(), {}).t == ramp.t and drive_profile(cfg.settings(), {}).n_e == ramp.n_e
        with pytest.raises(ConfigError, match="drive.profile: 'no_such_cycle' is neither one of"):
            load_config(text='duration = 5.0\n[drive]\nprofile = "no_such_cycle"\n')
    finally:
        PROFILES.pop("test_ramp")


STEP_CSV = "time,n_e,u_delta\n0,1100,60\n1,1100,60\n1,1100,210\n3,1100,210\n"


def test_smoke_limit_switch_in_config_run_and_library(tmp_path, plant_fmu, ctrl_fmu):
    """`[drive] smoke_limit = false` and `run --no-smoke-limit` give the run of the library's
    smoke_limit=False; the default (true, and `--smoke-limit`) limits the fuel of a fuel step."""
    (tmp_path / "step.csv").write_text(STEP_CSV)
    prof = get_profile(str(tmp_path / "step.csv"))
    lib = {on: run_metrics(closed_loop("CESTA_L2", "F0", profile=prof, duration=3.0, smoke_limit=on))
           for on in (True, False)}
    assert lib[True]["fuel_limited_s"] > 0.1 and lib[False]["fuel_limited_s"] == 0.0
    assert lib[False]["lambda_O_min"] < lib[True]["lambda_O_min"]
    base = f'duration = 3.0\n[drive]\nprofile = "{tmp_path / "step.csv"}"\n'
    for text, on in ((base, True), (base + "smoke_limit = true\n", True), (base + "smoke_limit = false\n", False)):
        cfg = load_config(text=text)
        assert cfg.settings()["drive"].get("smoke_limit", True) is on
        # Default settings are those written before the switch existed (a resume still matches).
        assert ("smoke_limit" in cfg.settings()["drive"]) is (not on)
        out = tmp_path / f"c{len(text)}"
        run_campaign(cfg, out, workers=1, progress=False)
        (row,) = _rows(out).values()
        assert row["status"] == "ok"
        for m, v in lib[on].items():
            assert row[m] == v or (math.isnan(v) and math.isnan(row[m])), (on, m, row[m], v)
    for flag, on in (("--smoke-limit", True), ("--no-smoke-limit", False)):
        p = _cli("run", "--profile", tmp_path / "step.csv", "--duration", 3, "--out", tmp_path / flag, flag,
                 "--no-progress")
        assert f"smoke limit {'on' if on else 'off'}" in p.stdout, p.stdout
        cli = json.loads((tmp_path / flag / "metrics.json").read_text())
        assert cli["settings"]["drive"].get("smoke_limit", True) is on
        for m, v in lib[on].items():
            assert cli["metrics"][m] == (None if isinstance(v, float) and math.isnan(v) else v), (flag, m)
    # Changing the switch is a change of the settings: a resume in the same directory is refused.
    from dieselcosim.campaign import CampaignError

    with pytest.raises(CampaignError, match="other duration, step or \\[drive\\]"):
        run_campaign(load_config(text=base + "smoke_limit = false\n"), tmp_path / f"c{len(base)}", workers=1,
                     progress=False)


def test_smoke_limit_must_be_a_boolean(plant_fmu, ctrl_fmu):
    with pytest.raises(ConfigError, match="drive.smoke_limit: 'no' is not true or false"):
        load_config(text='duration = 3.0\n[drive]\nn_e = 1500.0\nu_delta = 100.0\nsmoke_limit = "no"\n')


def test_the_client_keeps_no_per_run_state(tmp_path, plant_fmu, ctrl_fmu):
    """Issue 12, memory: a campaign's client held every recent run's task (dask's developer logs
    of the messages sent, 1000 entries by default, each message holding a run's task spec): ~5 KiB
    per run up to the first ~2000 runs. Now the tasks alive in the client process (which also
    hosts the local cluster's scheduler) stay at a few per run in flight, whatever the count."""
    import gc

    text = ('duration = 0.02\n[drive]\nn_e = 1500.0\nu_delta = 120.0\n[axes]\n'
            '"controller.algorithm" = ["STA", "CESTA_L2", "ISM_ADAPTIVE", "PI"]\n'
            '"plant.fault_egr_flow" = [-0.2, -0.1, 0.0, 0.1, 0.2]\n"noise.seed" = %s\n' % list(range(20)))
    cfg = load_config(text=text)
    assert cfg.n_runs == 400
    alive = []

    def probe(row, k=[0]):  # noqa: B006 - a counter
        k[0] += 1
        if k[0] in (100, 390):
            gc.collect()
            alive.append(sum(1 for o in gc.get_objects() if type(o).__name__ == "Task"
                             and type(o).__module__.startswith("dask")))

    s = run_campaign(cfg, tmp_path / "out", workers=2, progress=False, on_row=probe)
    assert s.ran == 400 and s.failed == 0
    # 6 runs in flight (2 per worker + 2); the logs of 16 entries on 3 connections.
    assert alive[1] <= 80 and alive[1] <= alive[0] + 20, alive
