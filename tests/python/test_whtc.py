"""The WHTC drive profile (issue 9 item 5, issue 12 `--profile whtc`): the schedule file's
shape and a few of the regulation's points, the speed and torque-to-fuel mapping (checked against
the plant FMU's own steady states, not against the map it was built from), the torque map's
cache, and the profile through the CLI and a campaign config."""

from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from dieselcosim import get_profile
from dieselcosim import whtc
from dieselcosim.campaign import ConfigError, drive_profile, load_config
from dieselcosim.fmu import Fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A torque-map cache of this module's own (no test reads or writes ~/.cache)."""
    d = tmp_path_factory.mktemp("cache")
    old = os.environ.get("DIESELCOSIM_CACHE_DIR")
    os.environ["DIESELCOSIM_CACHE_DIR"] = str(d)
    whtc._MAPS.clear()
    yield d
    whtc._MAPS.clear()
    if old is None:
        os.environ.pop("DIESELCOSIM_CACHE_DIR", None)
    else:
        os.environ["DIESELCOSIM_CACHE_DIR"] = old


@pytest.fixture(scope="module")
def profile(cache, plant_fmu, ctrl_fmu):
    return get_profile("whtc", plant_fmu=plant_fmu, controller_fmu=ctrl_fmu)


def test_schedule_shape_and_published_points():
    s = whtc.whtc_schedule()
    assert len(s.t) == 1800 and s.t[0] == 1.0 and s.t[-1] == 1800.0 and np.all(np.diff(s.t) == 1.0)
    assert s.speed.min() == 0.0 and s.speed.max() == 100.0
    tq = s.torque[~s.motoring]
    assert tq.min() == 0.0 and tq.max() == 100.0
    # A few rows of the regulation's table (time: speed %, torque % or None for motoring).
    rows = {1: (0.0, 0.0), 7: (1.5, 8.9), 8: (15.8, 30.9), 9: (27.4, 1.3), 28: (57.9, None), 476: (68.8, 100.0),
            1234: (100.0, None), 1314: (51.0, 100.0), 1800: (0.0, 0.0)}
    for t, (n, m) in rows.items():
        k = t - 1
        assert s.speed[k] == n, t
        assert (s.motoring[k] if m is None else s.torque[k] == m), t
    # The only 100 % speed point is at 1234 s; the cycle starts and ends at idle.
    assert list(s.t[s.speed == 100.0]) == [1234.0]
    assert np.all(s.speed[:6] == 0.0) and np.all(s.speed[-9:] == 0.0)
    assert 300 < int(s.motoring.sum()) < 500


def test_schedule_file_is_checked(tmp_path):
    lines = whtc.WHTC_FILE.read_text().splitlines()
    bad = tmp_path / "short.csv"
    bad.write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(ValueError, match="expected rows at t = 1, 2"):
        whtc.whtc_schedule(bad)
    bad.write_text("\n".join(lines).replace("\n8,15.8,30.9\n", "\n8,15.8,130.9\n") + "\n")
    with pytest.raises(ValueError, match="outside 0-100"):
        whtc.whtc_schedule(bad)


def test_profile_shape(profile):
    s = whtc.whtc_schedule()
    assert profile.name == "whtc" and profile.duration == 1800.0 and len(profile.t) == 1801
    assert profile.steps == ()
    t, ne, ud = (np.array(x) for x in (profile.t, profile.n_e, profile.u_delta))
    assert np.array_equal(t, np.arange(1801.0))
    # Speed: 0 % -> 1000 rpm, 100 % -> 2000 rpm, linear.
    assert np.allclose(ne[1:], 1000.0 + 10.0 * s.speed, rtol=0, atol=1e-9)
    assert ne.min() == 1000.0 and ne.max() == 2000.0 and ne[1234] == 2000.0
    # Fuel in the claimed range; motoring and 0 % torque at the smallest fuel, 100 % at the largest.
    assert ud.min() == 50.0 and ud.max() == 210.0
    assert np.all(ud[1:][s.motoring] == 50.0) and np.all(ud[1:][s.torque == 0.0] == 50.0)
    assert np.all(ud[1:][s.torque == 100.0] == 210.0)
    # More torque at the same speed needs more fuel (e.g. the rows at idle speed).
    idle = (s.speed == 0.0) & ~s.motoring
    order = np.argsort(s.torque[idle])
    assert np.all(np.diff(ud[1:][idle][order]) >= 0.0) and ud[1:][idle].max() > 50.0
    # Sampled at 10 ms, the profile interpolates linearly between the seconds.
    n, u = profile.sample(0.01, 180001)
    assert n[700] == ne[7] and abs(n[750] - 0.5 * (ne[7] + ne[8])) < 1e-9
    assert abs(u[850] - 0.5 * (ud[8] + ud[9])) < 1e-9


def _steady_torque(f: Fmu, n: float, u: float, acts: tuple[float, float]) -> float:
    f.slave.reset()
    f.initialize(0.0, n_e=n, u_delta=u, u_egr=acts[0], u_vgt=acts[1])
    return float(f.get("M_e"))


def test_fuel_gives_the_demanded_torque_in_the_plant(profile, plant_fmu, ctrl_fmu):
    """At rows where the fuel is not clipped, the plant's own steady state at (n_e, u_delta) gives
    T_norm x its steady-state torque at 210 mg/cycle, within the map's interpolation error."""
    s = whtc.whtc_schedule()
    acts = whtc.controller_start_positions(ctrl_fmu)
    assert acts == (40.0, 25.0)
    ne, ud = np.array(profile.n_e[1:]), np.array(profile.u_delta[1:])
    rows = np.nonzero(~s.motoring & (ud > 50.0) & (ud < 210.0))[0]
    assert len(rows) > 500
    pick = rows[np.linspace(0, len(rows) - 1, 25).astype(int)]
    worst = 0.0
    with Fmu(plant_fmu, "whtc-check") as f:
        f.initialize(0.0, n_e=1500.0, u_delta=100.0, u_egr=acts[0], u_vgt=acts[1])
        for k in pick:
            full = _steady_torque(f, ne[k], 210.0, acts)
            got = _steady_torque(f, ne[k], ud[k], acts)
            want = s.torque[k] / 100.0 * full
            worst = max(worst, abs(got - want) / full)
    assert worst < 0.002, worst


def test_torque_map_cache(cache, plant_fmu, ctrl_fmu, tmp_path):
    acts = whtc.controller_start_positions(ctrl_fmu)
    whtc._MAPS.clear()
    a = whtc.torque_map(plant_fmu, acts)
    files = list(cache.glob("torque_map-*.json"))
    assert len(files) == 1
    d = json.loads(files[0].read_text())
    assert d["fmu_sha256"] == a.fmu_sha256 and tuple(d["actuators"]) == acts
    # Read back from the file (not rebuilt): an edited value comes back.
    d["M_e"][0][0] += 1.0
    files[0].write_text(json.dumps(d))
    whtc._MAPS.clear()
    b = whtc.torque_map(plant_fmu, acts)
    assert b.M_e[0][0] == a.M_e[0][0] + 1.0 and b.M_e[1:] == a.M_e[1:]
    # A damaged file is rebuilt, and rewritten.
    files[0].write_text("{not json")
    whtc._MAPS.clear()
    c = whtc.torque_map(plant_fmu, acts)
    assert c == a and json.loads(files[0].read_text())["M_e"] == [list(r) for r in a.M_e]
    # Another plant FMU (other bytes) or other actuator positions: another entry.
    other = tmp_path / "DieselAirPath.fmu"
    other.write_bytes(plant_fmu.read_bytes() + b"\0")  # still a valid zip (a trailing byte)
    whtc.torque_map(other, acts)
    whtc.torque_map(plant_fmu, (30.0, 40.0))
    assert len(list(cache.glob("torque_map-*.json"))) == 3
    whtc._MAPS.clear()


def test_torque_map_rejects_a_map_it_cannot_invert():
    with pytest.raises(ValueError, match="does not increase"):
        whtc.TorqueMap((1000.0, 2000.0), (50.0, 100.0), ((1.0, 2.0), (3.0, 3.0)), (40.0, 25.0))
    with pytest.raises(ValueError, match="not finite"):
        whtc.TorqueMap((1000.0, 2000.0), (50.0, 100.0), ((1.0, 2.0), (3.0, math.nan)), (40.0, 25.0))


def test_whtc_in_a_campaign_config(cache, profile, plant_fmu, ctrl_fmu):
    cfg = load_config(text='duration = 3.0\n[drive]\nprofile = "whtc"\n')
    p = drive_profile(cfg.settings(), {})
    assert p.t == profile.t and p.n_e == profile.n_e and p.u_delta == profile.u_delta
    with pytest.raises(ConfigError, match="axes.drive.seed: the profile 'whtc' has no seed"):
        load_config(text='duration = 3.0\n[drive]\nprofile = "whtc"\n[axes]\n"drive.seed" = [1, 2]\n')


def test_cli_run_whtc(cache, plant_fmu, ctrl_fmu, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"), MPLBACKEND="Agg", DIESELCOSIM_CACHE_DIR=str(cache))
    p = subprocess.run([sys.executable, "-m", "dieselcosim", "run", "--profile", "whtc", "--duration", "12",
                        "--out", str(tmp_path / "run"), "--no-progress"], capture_output=True, text=True,
                       timeout=120, env=env, cwd=ROOT)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "profile whtc, 12 s at 10 ms, smoke limit on" in p.stdout, p.stdout
    meta = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert meta["settings"]["drive"]["profile"] == "whtc" and meta["metrics"]["lambda_O_min"] > 1.0
