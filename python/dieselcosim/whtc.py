"""The WHTC drive profile: the World Harmonized Transient Cycle mapped to this engine.

The schedule (`data/whtc.csv`, 1800 s at 1 Hz; source in its header: UN Regulation No. 49,
Annex 4, Appendix 1, the same table as UN GTR No. 4, Annex 1) gives a normalised speed
n_norm [%] and a normalised torque T_norm [%] of the full-load torque at that speed, or "m"
(motoring) every second. This module maps it to the two inputs of DieselAirPath:

* **Speed.** The regulation denormalises n_norm linearly between the engine's idle speed
  (0 %) and its reference speed (100 %, a weighted mean of n_lo, n_pref and n_95h). This
  model is only claimed for n_e 1000-2000 rpm, so the mapping takes 1000 rpm as the idle speed
  and 2000 rpm as the 100 % speed (`N_IDLE`, `N_REF`):
  n_e = N_IDLE + n_norm / 100 (N_REF - N_IDLE). The whole cycle then lies in the claimed range
  (the cycle's 0 % idle phases at 1000 rpm, its single 100 % point at 2000 rpm).
* **Torque to fuel.** The full-load torque at a speed is taken as the plant's torque at the
  largest fuel of the claimed range (210 mg/cycle, `U_DELTA_RANGE`); the demanded torque
  T_norm / 100 M_e(n_e, 210) is turned into the fuel that gives it at that speed by inverting
  the plant's steady-state torque map M_e(n_e, u_delta) (`TorqueMap`) along u_delta, and the
  fuel is clipped to 50-210 mg/cycle. Motoring ("m") counts as 0 % torque, i.e. the smallest
  fuel of the range, 50 mg/cycle (the model has no fuel cut-off, and the controllers are not
  claimed below 50 mg/cycle); so are the low-torque points whose torque needs less fuel than
  that.
* **Time.** The schedule's values hold at t = 1, 2, ..., 1800 s and are interpolated linearly
  between; t = 0 s repeats the first row. No breakpoint counts as a step (the metrics that skip
  2 s after a step skip only the start).

The torque map is the plant FMU's output M_e (docs/plant-model.md, "Engine torque", Q1-Q4) in
its steady state (its `init_steady_state` initialisation, docs/plant-model.md) at a grid of
n_e x u_delta with the actuators at the controller's bumpless start positions
(AirPathFTC's `u_egr_start`, `u_vgt_start`: 40 %, 25 %), which are also the actuator positions
of the closed loop's steady state wherever the set-points are reachable: the torque the engine
gives when the air path is where the controller holds it. It is built once per plant FMU
(about 190 steady states, a few seconds) and cached on disk (`cache_dir()`), keyed by the
FMU's SHA-256, the grid and the actuator positions.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import pathlib
import tempfile
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .profiles import N_E_RANGE, U_DELTA_RANGE, DriveProfile

#: The schedule (see the file's header for its source).
WHTC_FILE = pathlib.Path(__file__).with_name("data") / "whtc.csv"
#: Length of the schedule [s].
WHTC_DURATION = 1800.0
#: Speeds of 0 % and 100 % normalised speed [rpm] (see the module docstring).
N_IDLE, N_REF = N_E_RANGE
#: The torque map's grid: n_e [rpm] and u_delta [mg/cycle].
N_GRID = tuple(float(x) for x in np.arange(1000.0, 2000.0 + 1e-9, 100.0))
U_GRID = tuple(float(x) for x in np.arange(50.0, 210.0 + 1e-9, 10.0))
#: Actuator positions [%] of the map when the controller FMU cannot be read (its defaults).
DEFAULT_ACTUATORS = (40.0, 25.0)
_MAP_VERSION = 1


@dataclass(frozen=True)
class WhtcSchedule:
    """The normalised schedule: time [s], speed [%], torque [%] (NaN where motoring)."""

    t: np.ndarray
    speed: np.ndarray
    torque: np.ndarray

    @property
    def motoring(self) -> np.ndarray:
        return np.isnan(self.torque)


def whtc_schedule(path: str | pathlib.Path = WHTC_FILE) -> WhtcSchedule:
    """Reads the schedule file (comment lines start with '#'); checks that it is 1800 rows at
    1 Hz with values in 0-100 %."""
    path = pathlib.Path(path)
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(line for line in fh if not line.startswith("#"))]
    if not rows or [c.strip() for c in rows[0]] != ["time", "speed_norm", "torque_norm"]:
        raise ValueError(f"{path}: expected the header time,speed_norm,torque_norm")
    t, n, m = [], [], []
    for k, row in enumerate(rows[1:], start=1):
        if len(row) != 3:
            raise ValueError(f"{path}: row {k}: expected 3 fields, got {row!r}")
        t.append(float(row[0]))
        n.append(float(row[1]))
        m.append(math.nan if row[2].strip() == "m" else float(row[2]))
    s = WhtcSchedule(np.array(t), np.array(n), np.array(m))
    if len(s.t) != int(WHTC_DURATION) or np.any(s.t != np.arange(1.0, WHTC_DURATION + 1.0)):
        raise ValueError(f"{path}: expected rows at t = 1, 2, ..., {WHTC_DURATION:g} s")
    tq = s.torque[~s.motoring]
    if np.any((s.speed < 0) | (s.speed > 100)) or np.any((tq < 0) | (tq > 100)):
        raise ValueError(f"{path}: normalised values outside 0-100 %")
    return s


def whtc_speed(speed_norm: np.ndarray | float) -> np.ndarray:
    """n_e [rpm] of a normalised WHTC speed [%] (see the module docstring)."""
    return N_IDLE + np.asarray(speed_norm, dtype=float) / 100.0 * (N_REF - N_IDLE)


# ----------------------------------------------------------------------------- torque map

@dataclass(frozen=True)
class TorqueMap:
    """The plant's steady-state torque M_e [N m] on the grid n_e x u_delta (rows: n_e)."""

    n_e: tuple[float, ...]
    u_delta: tuple[float, ...]
    M_e: tuple[tuple[float, ...], ...]
    actuators: tuple[float, float]
    fmu_sha256: str = ""

    def __post_init__(self) -> None:
        a = np.asarray(self.M_e, dtype=float)
        if a.shape != (len(self.n_e), len(self.u_delta)) or not np.all(np.isfinite(a)):
            raise ValueError("torque map: shape does not match the grid or a value is not finite")
        if np.any(np.diff(a, axis=1) <= 0.0):
            raise ValueError("torque map: M_e does not increase with u_delta at every speed (cannot invert it)")

    def row(self, n_e: float) -> np.ndarray:
        """M_e over the u_delta grid at speed n_e (linear between the grid's speeds, clamped)."""
        ng = np.asarray(self.n_e)
        a = np.asarray(self.M_e, dtype=float)
        x = float(np.clip(n_e, ng[0], ng[-1]))
        i = int(np.clip(np.searchsorted(ng, x, side="right") - 1, 0, len(ng) - 2))
        w = (x - ng[i]) / (ng[i + 1] - ng[i])
        return (1.0 - w) * a[i] + w * a[i + 1]

    def torque(self, n_e: float, u_delta: float) -> float:
        """M_e at (n_e, u_delta), bilinear in the grid."""
        return float(np.interp(u_delta, self.u_delta, self.row(n_e)))

    def full_load(self, n_e: float) -> float:
        """The torque at the largest fuel of the map at speed n_e."""
        return float(self.row(n_e)[-1])

    def fuel(self, n_e: float, torque: float) -> float:
        """The fuel [mg/cycle] that gives `torque` at n_e, clipped to the map's fuel range."""
        return float(np.interp(torque, self.row(n_e), self.u_delta))


def cache_dir() -> pathlib.Path:
    """Where torque maps are cached: $DIESELCOSIM_CACHE_DIR, else $XDG_CACHE_HOME/dieselcosim,
    else ~/.cache/dieselcosim."""
    env = os.environ.get("DIESELCOSIM_CACHE_DIR")
    if env:
        return pathlib.Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(pathlib.Path.home() / ".cache")
    return pathlib.Path(base) / "dieselcosim"


def controller_start_positions(controller_fmu: str | pathlib.Path | None = None) -> tuple[float, float]:
    """(u_egr_start, u_vgt_start) [%]: the start values in AirPathFTC's model description
    (DEFAULT_ACTUATORS when the FMU is not found)."""
    from .fmu import fmu_path

    try:
        path = pathlib.Path(controller_fmu) if controller_fmu else fmu_path("AirPathFTC")
    except FileNotFoundError:
        return DEFAULT_ACTUATORS
    from fmpy import read_model_description

    v = {x.name: x for x in read_model_description(str(path)).modelVariables}
    return float(v["u_egr_start"].start), float(v["u_vgt_start"].start)


def build_torque_map(plant_fmu: str | pathlib.Path, actuators: Sequence[float], n_grid: Sequence[float] = N_GRID,
                     u_grid: Sequence[float] = U_GRID) -> TorqueMap:
    """The plant FMU's steady-state M_e on the grid (one instance, fmi2Reset between points)."""
    from .fmu import Fmu

    plant_fmu = pathlib.Path(plant_fmu)
    e, v = (float(x) for x in actuators)
    rows = []
    with Fmu(plant_fmu, "torque-map") as f:
        first = True
        for n in n_grid:
            row = []
            for u in u_grid:
                if not first:
                    f.slave.reset()
                first = False
                f.initialize(0.0, n_e=float(n), u_delta=float(u), u_egr=e, u_vgt=v)
                m = float(f.get("M_e"))
                if not math.isfinite(m):
                    raise RuntimeError(f"torque map: M_e at {n:g} rpm / {u:g} mg/cycle is not finite")
                row.append(m)
            rows.append(tuple(row))
    return TorqueMap(tuple(map(float, n_grid)), tuple(map(float, u_grid)), tuple(rows), (e, v),
                     hashlib.sha256(plant_fmu.read_bytes()).hexdigest())


_MAPS: dict[str, TorqueMap] = {}


def torque_map(plant_fmu: str | pathlib.Path | None = None, actuators: Sequence[float] | None = None,
               cache: bool = True) -> TorqueMap:
    """The plant's torque map, from the process's memo, the disk cache or built (then cached)."""
    from .fmu import fmu_path

    plant_fmu = pathlib.Path(plant_fmu) if plant_fmu else fmu_path("DieselAirPath")
    acts = tuple(float(x) for x in actuators) if actuators is not None else controller_start_positions()
    sha = hashlib.sha256(plant_fmu.read_bytes()).hexdigest()
    key = hashlib.sha256(json.dumps([_MAP_VERSION, sha, acts, N_GRID, U_GRID]).encode()).hexdigest()[:24]
    if key in _MAPS:
        return _MAPS[key]
    path = cache_dir() / f"torque_map-{key}.json"
    tm = None
    if cache and path.is_file():
        try:
            d = json.loads(path.read_text())
            tm = TorqueMap(tuple(d["n_e"]), tuple(d["u_delta"]), tuple(tuple(r) for r in d["M_e"]),
                           tuple(d["actuators"]), d["fmu_sha256"])
            if tm.fmu_sha256 != sha or tm.actuators != acts or tm.n_e != N_GRID or tm.u_delta != U_GRID:
                tm = None
        except (OSError, ValueError, KeyError, TypeError):
            tm = None  # a damaged cache entry is rebuilt
    if tm is None:
        tm = build_torque_map(plant_fmu, acts)
        if cache:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(prefix=".torque_map-", dir=path.parent)
                with os.fdopen(fd, "w") as fh:
                    json.dump({"n_e": tm.n_e, "u_delta": tm.u_delta, "M_e": tm.M_e, "actuators": tm.actuators,
                               "fmu_sha256": tm.fmu_sha256, "fmu": str(plant_fmu)}, fh)
                os.replace(tmp, path)
            except OSError:
                pass  # a read-only cache only costs the rebuild next time
    _MAPS[key] = tm
    return tm


# ----------------------------------------------------------------------------- profile

def whtc_points(tm: TorqueMap, schedule: WhtcSchedule | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, n_e, u_delta) breakpoints of the WHTC mapped through the torque map `tm`."""
    s = schedule if schedule is not None else whtc_schedule()
    n_e = whtc_speed(s.speed)
    tq = np.where(s.motoring, 0.0, s.torque)
    u = np.array([tm.fuel(n, p / 100.0 * tm.full_load(n)) for n, p in zip(n_e, tq)])
    u = np.clip(u, *U_DELTA_RANGE)
    t = np.concatenate([[0.0], s.t])
    return t, np.concatenate([n_e[:1], n_e]), np.concatenate([u[:1], u])


def whtc_profile(seed: int = 0, duration: float = WHTC_DURATION, plant_fmu: str | pathlib.Path | None = None,
                 controller_fmu: str | pathlib.Path | None = None) -> DriveProfile:
    """The WHTC as a DriveProfile of this engine (the whole 1800 s; `seed` and `duration` are
    unused: a run shorter than the cycle samples its beginning). plant_fmu / controller_fmu:
    the FMUs whose torque map and start positions are used (default: fmu_path())."""
    tm = torque_map(plant_fmu, controller_start_positions(controller_fmu))
    t, n_e, u = whtc_points(tm)
    return DriveProfile(tuple(map(float, t)), tuple(map(float, n_e)), tuple(map(float, u)), "whtc", ())
