"""Fault campaigns: the full product of a TOML config's axes, run on dask.distributed.

A config (see `load_config`)::

    duration = 60.0          # simulated time per run [s]
    step = 0.01              # communication step [s]
    [drive]                  # a constant operating point ...
    n_e = 1500.0
    u_delta = 120.0
    # profile = "thesis"     # ... or a named profile (thesis, fast, whtc) / CSV file
    #                        #     (with seed = N for "fast")
    # smoke_limit = true     # apply min(driver fuel, u_delta_max) to the plant (default)
    [axes]
    "plant.fault_egr_flow" = [-0.2, 0.1]
    "plant.fault_egr_flow_time" = [20.0]
    "controller.algorithm" = ["CESTA_L2", "PI"]
    "drive.n_e" = [1200.0, 1800.0]
    "noise.seed" = [1, 2]

Axis keys are FMU parameter names prefixed by `plant.` (DieselAirPath) or `controller.`
(AirPathFTC), checked against the model descriptions (existence, causality, type, declared
min/max) before any run starts; plus `drive.n_e`, `drive.u_delta` (constant drive only),
`drive.seed` (seeded profiles) and `noise.seed` (sensor noise, see cosim.NOISE_SIGMA).
`[drive] smoke_limit = false` gives the plant the driver's fuel unchanged (see cosim's smoke
limit); it is part of the settings a resume compares (recorded only when false, so that the
settings of a campaign with the default are those of a campaign written before the switch).

Results: `DIR/results.parquet/` is a Parquet dataset directory, one row per run (run_id, one
column per axis named as in the config, status "ok" or the error, the metrics
`cosim.RUN_METRICS` and wall_s). Rows are written in part files as runs finish (a part at most
every `flush_s` seconds or `flush_rows` rows, written to a hidden temporary file and renamed, so
a reader or a crash never sees half a part); rerunning the same campaign skips the run_ids
already present (a stable hash of the axis values); the parts are compacted into one at the
end of a complete campaign. `DIR/campaign.json` records the settings, the axes and the FMUs'
SHA-256 so that a resume with other settings or other FMUs is refused.

Workers: the FMUs travel to every worker in a dask WorkerPlugin (no shared file system needed;
a restarted worker gets them again), each worker thread instantiates them once and resets them
(fmi2Reset) between runs. A run that raises is recorded with its error; a run whose worker dies
is retried by dask and recorded with the KilledWorker error if it keeps killing workers.
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import json
import math
import os
import pathlib
import sys
import time
import tomllib
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Mapping

from .cosim import RUN_METRICS, ClosedLoopRig, run_metrics
from .fmu import fmu_path
from .profiles import PROFILES, DriveProfile, get_profile, load_profile_plugins

#: Columns of the results after the axis columns.
STATUS = "status"
WALL = "wall_s"
FLOAT_METRICS = [m for m in RUN_METRICS if m != "false_alarm"]
#: Entries kept in dask's developer logs while a campaign runs (see run_campaign).
DASK_LOG_LENGTH = 16
SPECIAL_AXES = {"drive.n_e": "Real", "drive.u_delta": "Real", "drive.seed": "Seed", "noise.seed": "Seed"}


class ConfigError(ValueError):
    """A campaign config that cannot run; the message names the offending key."""


class CampaignError(RuntimeError):
    """A campaign that cannot (re)start in its output directory."""


@dataclass(frozen=True)
class Variable:
    """What the config checks of an FMU variable."""

    name: str
    type: str  # Real, Integer, Boolean, Enumeration
    causality: str
    variability: str
    min: float | None = None
    max: float | None = None
    items: tuple[str, ...] = ()


def model_variables(path: str | pathlib.Path) -> dict[str, Variable]:
    """The variables of an FMU's model description."""
    from fmpy import read_model_description

    md = read_model_description(str(path))
    out = {}
    for v in md.modelVariables:
        items: tuple[str, ...] = ()
        lo, hi = v.min, v.max
        if v.type == "Enumeration" and v.declaredType is not None:
            items = tuple(it.name for it in v.declaredType.items)
        if v.declaredType is not None:
            lo = lo if lo is not None else getattr(v.declaredType, "min", None)
            hi = hi if hi is not None else getattr(v.declaredType, "max", None)
        out[v.name] = Variable(v.name, v.type, v.causality, v.variability,
                               float(lo) if lo not in (None, "") else None, float(hi) if hi not in (None, "") else None,
                               items)
    return out


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: the axis values and their hash."""

    run_id: str
    values: dict[str, Any]


def run_id(values: Mapping[str, Any]) -> str:
    """Stable id of a run: SHA-256 (first 16 hex digits) of the canonical JSON of the axis
    values (keys sorted; Real values as floats, so 1500 and 1500.0 are the same run)."""
    return hashlib.sha256(json.dumps(sorted(values.items()), separators=(",", ":")).encode()).hexdigest()[:16]


@dataclass
class CampaignConfig:
    """A validated campaign config."""

    duration: float
    step: float
    drive: dict[str, Any]
    axes: dict[str, list[Any]]
    kinds: dict[str, str]
    source: str = ""
    plant_fmu: pathlib.Path = field(default_factory=lambda: fmu_path("DieselAirPath"))
    controller_fmu: pathlib.Path = field(default_factory=lambda: fmu_path("AirPathFTC"))

    @property
    def n_runs(self) -> int:
        return math.prod(len(v) for v in self.axes.values())

    def runs(self) -> Iterator[RunSpec]:
        """Every run, lazily (the product of the axes, last axis fastest)."""
        keys = list(self.axes)
        for combo in itertools.product(*self.axes.values()):
            values = dict(zip(keys, combo))
            yield RunSpec(run_id(values), values)

    def settings(self) -> dict[str, Any]:
        """What, beside the axes, decides a run's result (compared on resume)."""
        return {"duration": self.duration, "step": self.step, "drive": self.drive}


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_value(key: str, kind: str, v: Any, var: Variable | None) -> Any:
    if kind == "Real":
        if not _is_number(v) or not math.isfinite(v):
            raise ConfigError(f"axes.{key!s}: {v!r} is not a finite number (a Real variable)")
        v = float(v)
    elif kind == "Integer":
        if not isinstance(v, int) or isinstance(v, bool):
            raise ConfigError(f"axes.{key}: {v!r} is not an integer (an Integer variable)")
    elif kind == "Seed":
        if not isinstance(v, int) or isinstance(v, bool) or v < 0:
            raise ConfigError(f"axes.{key}: {v!r} is not a non-negative integer seed")
    elif kind == "Boolean":
        if not isinstance(v, bool):
            raise ConfigError(f"axes.{key}: {v!r} is not true or false (a Boolean variable)")
    elif kind == "Enumeration":
        assert var is not None
        if not isinstance(v, str) or v not in var.items:
            raise ConfigError(f"axes.{key}: {v!r} is not one of {list(var.items)}")
        return v
    if var is not None and kind in ("Real", "Integer"):
        if var.min is not None and v < var.min or var.max is not None and v > var.max:
            raise ConfigError(f"axes.{key}: {v!r} is outside the declared range [{var.min}, {var.max}] of {var.name}")
    if key in ("drive.n_e", "drive.u_delta") and v <= 0:
        raise ConfigError(f"axes.{key}: {v!r} must be > 0")
    return v


def load_config(path: str | pathlib.Path | None = None, text: str | None = None,
                plant_fmu: str | pathlib.Path | None = None,
                controller_fmu: str | pathlib.Path | None = None,
                data: Mapping[str, Any] | None = None) -> CampaignConfig:
    """Reads and validates a campaign config (a TOML file, TOML `text` or the parsed `data`);
    raises ConfigError naming the offending key. The FMUs (default: fmu_path()) provide the
    variables to check against."""
    src = str(path) if path is not None else "<text>"
    if data is not None:
        raw = dict(data)
    else:
        try:
            if text is None:
                assert path is not None, "load_config needs a path, text or data"
                text = pathlib.Path(path).read_text()
            raw = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"{src}: not valid TOML: {e}") from None
        except OSError as e:
            raise ConfigError(f"{src}: cannot read the config: {e}") from None
    pf = pathlib.Path(plant_fmu) if plant_fmu else fmu_path("DieselAirPath")
    cf = pathlib.Path(controller_fmu) if controller_fmu else fmu_path("AirPathFTC")
    for k in raw:
        if k not in ("duration", "step", "drive", "axes"):
            raise ConfigError(f"{k}: unknown top-level key (expected duration, step, [drive], [axes])")
    vals: dict[str, float] = {}
    for k, default in (("duration", None), ("step", 0.01)):
        v = raw.get(k, default)
        if v is None:
            raise ConfigError(f"{k}: missing (simulated time per run, s)")
        if not _is_number(v) or not math.isfinite(v) or v <= 0:
            raise ConfigError(f"{k}: {v!r} is not a positive number of seconds")
        vals[k] = float(v)
    if vals["step"] > vals["duration"]:
        raise ConfigError(f"step: {vals['step']} s is longer than the duration {vals['duration']} s")
    if vals["duration"] / vals["step"] > 1e7:
        raise ConfigError(f"duration: {vals['duration']} s at step {vals['step']} s is more than 1e7 steps per run")

    axes_raw = raw.get("axes", {})
    if not isinstance(axes_raw, dict):
        raise ConfigError("axes: must be a table of \"prefix.name\" = [values]")
    drive = raw.get("drive", {})
    if not isinstance(drive, dict):
        raise ConfigError("drive: must be a table (n_e, u_delta) or (profile[, seed])")
    for k in drive:
        if k not in ("n_e", "u_delta", "profile", "seed", "smoke_limit"):
            raise ConfigError(f"drive.{k}: unknown key (expected n_e, u_delta, profile, seed, smoke_limit)")
    d: dict[str, Any] = {}
    smoke = drive.get("smoke_limit", True)
    if not isinstance(smoke, bool):
        raise ConfigError(f"drive.smoke_limit: {smoke!r} is not true or false")
    if "profile" in drive:
        if "n_e" in drive or "u_delta" in drive:
            raise ConfigError("drive.profile: give either a profile or a constant n_e, u_delta, not both")
        prof = drive["profile"]
        if not isinstance(prof, str):
            raise ConfigError(f"drive.profile: {prof!r} is not a profile name or a file name")
        for k in ("drive.n_e", "drive.u_delta"):
            if k in axes_raw:
                raise ConfigError(f"axes.{k}: an operating-point axis needs a constant drive (n_e, u_delta), "
                                  f"not the profile {prof!r}")
        if prof not in PROFILES:
            load_profile_plugins()
        if prof not in PROFILES:
            p = pathlib.Path(prof)
            if not p.is_absolute() and path is not None:
                p = pathlib.Path(path).resolve().parent / p
            try:
                d["points"] = _profile_points(DriveProfile.from_csv(p))
            except (OSError, ValueError) as e:
                raise ConfigError(f"drive.profile: {prof!r} is neither one of {sorted(PROFILES)} nor a readable "
                                  f"CSV file (time,n_e,u_delta): {e}") from None
        d["profile"] = prof
        seed = drive.get("seed", 0)
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise ConfigError(f"drive.seed: {seed!r} is not a non-negative integer")
        d["seed"] = seed
        try:
            needs_fmu = prof in PROFILES and "plant_fmu" in inspect.signature(PROFILES[prof]).parameters
        except (TypeError, ValueError):  # a factory without a signature
            needs_fmu = False
        if needs_fmu and "drive.seed" in axes_raw:
            raise ConfigError(f"axes.drive.seed: the profile {prof!r} has no seed")
        if "points" not in d and "drive.seed" not in axes_raw:
            # Resolved here, so that a profile registered only in this process (or built from
            # the plant FMU, as whtc) reaches the workers.
            try:
                p = get_profile(prof, seed, vals["duration"], plant_fmu=pf, controller_fmu=cf)
            except (OSError, ValueError, RuntimeError) as e:
                raise ConfigError(f"drive.profile: {prof!r}: {e}") from None
            d["points"] = _profile_points(p)
    else:
        if "seed" in drive:
            raise ConfigError("drive.seed: only used with a drive profile")
        for k in ("n_e", "u_delta"):
            if k in drive:
                v = drive[k]
                if not _is_number(v) or not math.isfinite(v) or v <= 0:
                    raise ConfigError(f"drive.{k}: {v!r} is not a positive number")
                d[k] = float(v)
            elif f"drive.{k}" not in axes_raw:
                raise ConfigError(f"drive.{k}: missing (give drive.{k}, an axis \"drive.{k}\" or a drive.profile)")
    if "drive.seed" in axes_raw and "profile" not in d:
        raise ConfigError("axes.drive.seed: only used with a drive profile")
    if not smoke:
        d["smoke_limit"] = False

    variables = {"plant": model_variables(pf), "controller": model_variables(cf)}
    axes: dict[str, list[Any]] = {}
    kinds: dict[str, str] = {}
    for key, values in axes_raw.items():
        var = None
        if key in SPECIAL_AXES:
            kind = SPECIAL_AXES[key]
        else:
            prefix, _, name = key.partition(".")
            if prefix not in variables or not name:
                raise ConfigError(f"axes.{key}: unknown axis (keys are plant.<variable>, controller.<variable>, "
                                  f"{', '.join(SPECIAL_AXES)})")
            var = variables[prefix].get(name)
            model = "DieselAirPath" if prefix == "plant" else "AirPathFTC"
            if var is None:
                raise ConfigError(f"axes.{key}: {model} has no variable {name!r}")
            if var.causality != "parameter" or var.variability not in ("fixed", "tunable"):
                if var.causality == "input":
                    raise ConfigError(f"axes.{key}: {model}.{name} is an input driven by the closed loop, not a "
                                      "parameter (drive.n_e, drive.u_delta set the operating point)")
                raise ConfigError(f"axes.{key}: {model}.{name} is not a parameter (causality {var.causality}, "
                                  f"variability {var.variability})")
            if key in ("controller.algorithm_code",):
                raise ConfigError(f"axes.{key}: use \"controller.algorithm\" (the Enumeration)")
            kind = var.type
        if not isinstance(values, list):
            values = [values]
        if not values:
            raise ConfigError(f"axes.{key}: empty list of values")
        checked = [_check_value(key, kind, v, var) for v in values]
        if len(set(map(repr, checked))) != len(checked):
            raise ConfigError(f"axes.{key}: repeated value")
        axes[key] = checked
        kinds[key] = kind
    if "controller.algorithm" not in axes:
        axes["controller.algorithm"] = ["CESTA_L2"]
        kinds["controller.algorithm"] = "Enumeration"
    return CampaignConfig(vals["duration"], vals["step"], d, axes, kinds, src, pf, cf)


def _profile_points(p: DriveProfile) -> list[list[float]]:
    pts: list[list[float]] = [list(p.t), list(p.n_e), list(p.u_delta), list(p.steps)]
    if p.fast is not None:  # a FastCycle: the workers evaluate the cycle itself
        pts.append(list(p.fast))
    return pts


# ----------------------------------------------------------------------------- one run

def drive_profile(settings: Mapping[str, Any], values: Mapping[str, Any]) -> DriveProfile:
    """The drive profile of one run of a campaign."""
    d = settings["drive"]
    if "profile" in d:
        if "points" in d:
            t, ne, ud, steps = d["points"][:4]
            fast = d["points"][4] if len(d["points"]) > 4 else None
            return DriveProfile(tuple(t), tuple(ne), tuple(ud), d["profile"], tuple(steps),
                                (int(fast[0]), float(fast[1]), float(fast[2]), float(fast[3])) if fast else None)
        return get_profile(d["profile"], int(values.get("drive.seed", d.get("seed", 0))), settings["duration"])
    ne = values.get("drive.n_e", d.get("n_e"))
    ud = values.get("drive.u_delta", d.get("u_delta"))
    return DriveProfile.constant(ne, ud, settings["duration"])


def run_arguments(settings: Mapping[str, Any], values: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    """(algorithm, keyword arguments of ClosedLoopRig.run) of one campaign run."""
    plant = {k[6:]: v for k, v in values.items() if k.startswith("plant.")}
    ctrl = {k[11:]: v for k, v in values.items() if k.startswith("controller.")}
    alg = ctrl.pop("algorithm", "CESTA_L2")
    return alg, dict(scenario="F0", profile=drive_profile(settings, values), dt=settings["step"],
                     controller_params=ctrl, plant_params=plant, duration=settings["duration"],
                     noise_seed=values.get("noise.seed"), smoke_limit=settings["drive"].get("smoke_limit", True))


def failed_row(error: BaseException | str, wall_s: float = math.nan) -> dict[str, Any]:
    """The results row (without run_id and axes) of a run that failed."""
    msg = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    return {STATUS: f"error: {msg}", **{m: math.nan for m in FLOAT_METRICS}, "false_alarm": None, WALL: wall_s}


def run_one(settings: Mapping[str, Any], values: Mapping[str, Any], rig: ClosedLoopRig | None = None,
            plant_fmu: str | pathlib.Path | None = None,
            controller_fmu: str | pathlib.Path | None = None) -> dict[str, Any]:
    """One campaign run as a results row (without run_id and axes): status, metrics, wall_s.
    Never raises for a failing run: the error goes into status and the metrics are NaN."""
    t0 = time.perf_counter()
    try:
        alg, kw = run_arguments(settings, values)
        if rig is None:
            with ClosedLoopRig(plant_fmu, controller_fmu) as own:
                r = own.run(alg, **kw)
        else:
            r = rig.run(alg, **kw)
        row: dict[str, Any] = {STATUS: "ok", **run_metrics(r)}
    except Exception as e:  # noqa: BLE001 - a failing run is a result, not a crash
        return failed_row(e, time.perf_counter() - t0)
    row[WALL] = time.perf_counter() - t0
    return row


# ----------------------------------------------------------------------------- results store

def _arrow_type(kind: str) -> Any:
    import pyarrow as pa

    return {"Real": pa.float64(), "Integer": pa.int64(), "Seed": pa.int64(), "Boolean": pa.bool_(),
            "Enumeration": pa.string()}[kind]


def results_schema(kinds: Mapping[str, str]) -> Any:
    """Arrow schema of a campaign's results."""
    import pyarrow as pa

    fields = [pa.field("run_id", pa.string())]
    fields += [pa.field(k, _arrow_type(v)) for k, v in kinds.items()]
    fields += [pa.field(STATUS, pa.string())]
    fields += [pa.field(m, pa.bool_() if m == "false_alarm" else pa.float64()) for m in RUN_METRICS]
    fields += [pa.field(WALL, pa.float64())]
    return pa.schema(fields)


def results_dir(out: str | pathlib.Path) -> pathlib.Path:
    return pathlib.Path(out) / "results.parquet"


def read_results(out: str | pathlib.Path) -> Any:
    """The results of a campaign directory as a pyarrow Table, one row per run_id (the last
    written row of a run wins); an empty table when there are none yet."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    d = results_dir(out)
    parts = sorted(p for p in d.glob("part-*.parquet")) if d.is_dir() else []
    if not parts:
        return pa.table({})
    tables = [pq.read_table(p) for p in parts]
    t = pa.concat_tables(tables, promote_options="default")
    ids = t.column("run_id").to_pylist()
    last = {rid: i for i, rid in enumerate(ids)}
    if len(last) == len(ids):
        return t
    keep = sorted(last.values())
    return t.take(pa.array(keep))


class ResultsWriter:
    """Appends rows to DIR/results.parquet/ as part files (see the module docstring)."""

    def __init__(self, out: str | pathlib.Path, schema: Any, flush_rows: int = 64, flush_s: float = 2.0) -> None:
        self.dir = results_dir(out)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.schema = schema
        self.flush_rows = flush_rows
        self.flush_s = flush_s
        self.rows: list[dict[str, Any]] = []
        self._last = time.monotonic()
        self.parts = 0
        self.written = 0

    def add(self, row: Mapping[str, Any]) -> None:
        self.rows.append(dict(row))
        if len(self.rows) >= self.flush_rows or time.monotonic() - self._last >= self.flush_s:
            self.flush()

    def _write(self, table: Any, tag: str) -> pathlib.Path:
        import pyarrow.parquet as pq

        name = f"part-{time.time_ns():020d}-{os.getpid()}-{tag}.parquet"
        tmp = self.dir / f".{name}.tmp"
        pq.write_table(table, tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, self.dir / name)
        return self.dir / name

    def flush(self) -> None:
        import pyarrow as pa

        self._last = time.monotonic()
        if not self.rows:
            return
        cols = {f.name: [r.get(f.name) for r in self.rows] for f in self.schema}
        self._write(pa.table(cols, schema=self.schema), f"{self.parts:06d}")
        self.parts += 1
        self.written += len(self.rows)
        self.rows = []

    def compact(self) -> None:
        """Rewrites the dataset as one part (duplicates of a run_id removed)."""
        old = sorted(self.dir.glob("part-*.parquet"))
        if len(old) <= 1:
            return
        t = read_results(self.dir.parent)
        self._write(t.cast(self.schema) if t.schema.names == self.schema.names else t, "compact")
        for p in old:
            p.unlink()


# ----------------------------------------------------------------------------- campaign

def _sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _check_meta(out: pathlib.Path, cfg: CampaignConfig) -> None:
    meta = {"version": 1, "settings": cfg.settings(), "axes": cfg.kinds,
            "fmus": {"DieselAirPath": _sha256(cfg.plant_fmu), "AirPathFTC": _sha256(cfg.controller_fmu)}}
    p = out / "campaign.json"
    if p.exists():
        old = json.loads(p.read_text())
        for k, what in (("settings", "duration, step or [drive]"), ("axes", "axis keys or their types"),
                        ("fmus", "FMU files")):
            if old.get(k) != json.loads(json.dumps(meta[k])):
                raise CampaignError(f"{out} holds a campaign with other {what} ({old.get(k)} there, "
                                    f"{meta[k]} now); use another --out or remove {out}")
        if list(old["axes"]) != list(cfg.kinds):
            raise CampaignError(f"{out} holds a campaign with the axes in another order; use the same order")
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / ".campaign.json.tmp"
    tmp.write_text(json.dumps(meta, indent=1))
    os.replace(tmp, p)


@dataclass
class CampaignSummary:
    """What `run_campaign` did."""

    total: int
    skipped: int
    ran: int
    failed: int
    wall_s: float
    workers: int
    #: From the first submitted run to the last result (without the cluster's start and stop).
    run_wall_s: float = math.nan

    @property
    def rate(self) -> float:
        """Runs per second between the first submission and the last result."""
        return self.ran / self.run_wall_s if self.run_wall_s > 0 else 0.0


def run_campaign(cfg: CampaignConfig, out: str | pathlib.Path, workers: int | None = None,
                 scheduler: str | None = None, progress: bool = True, retry_failed: bool = False,
                 flush_rows: int = 64, flush_s: float = 2.0, in_flight: int | None = None,
                 limit: int | None = None, on_row: Callable[[dict[str, Any]], None] | None = None) -> CampaignSummary:
    """Runs the campaign `cfg` into the directory `out`, skipping the runs already there
    (failed ones too, unless retry_failed).

    workers: size of the local cluster (processes, one thread each; default: CPU count);
    scheduler: address of an existing dask scheduler (tcp://host:port) instead.
    in_flight: submitted, unfinished runs at a time (default 2 per worker thread + 2): the
    memory of a campaign does not grow with its size. limit: stop after this many runs
    (for tests and benchmarks)."""
    from .progress import Progress

    out = pathlib.Path(out)
    _check_meta(out, cfg)
    have = read_results(out)
    done: set[str] = set()
    if have.num_rows:
        ids = have.column("run_id").to_pylist()
        st = have.column(STATUS).to_pylist()
        done = {i for i, s in zip(ids, st) if s == "ok" or not retry_failed}
    del have
    total = cfg.n_runs
    skipped = sum(1 for r in cfg.runs() if r.run_id in done) if done else 0
    pending: Iterator[RunSpec] = (r for r in cfg.runs() if r.run_id not in done)
    if limit is not None:
        pending = itertools.islice(pending, limit)
    settings = cfg.settings()
    writer = ResultsWriter(out, results_schema(cfg.kinds), flush_rows, flush_s)
    t0 = time.perf_counter()
    if skipped == total:  # nothing to do: no cluster
        writer.compact()
        return CampaignSummary(total, skipped, 0, 0, time.perf_counter() - t0, 0, 0.0)

    import dask
    from distributed import Client, LocalCluster, as_completed

    from ._worker import CampaignPlugin, _task

    plugin = CampaignPlugin(cfg.plant_fmu.read_bytes(), cfg.controller_fmu.read_bytes(), settings)

    cluster = None
    t_first = t_last = t0
    ran = failed = 0
    nthreads = 0
    # dask's developer logs (the messages a connection sent, the scheduler's transitions, the
    # workers' stimuli) keep the last `low-level-log-length` entries, 1000 by default: with each
    # message holding a run's task, the client process held the last ~1000 runs' tasks (about
    # 5-10 KiB per run until the logs were full). Bounded here to DASK_LOG_LENGTH for the
    # client, the local cluster's scheduler and its workers (the nannies pass the config on,
    # also to restarted workers); an external scheduler keeps its own setting.
    log_length = dask.config.get("distributed.admin.low-level-log-length", DASK_LOG_LENGTH)
    log_cfg = dask.config.set({"distributed.admin.low-level-log-length": min(
        DASK_LOG_LENGTH, DASK_LOG_LENGTH if log_length is None else int(log_length))})
    log_cfg.__enter__()
    try:
        if scheduler:
            client = Client(scheduler, timeout="20s")
        else:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None, silence_logs=40)
            client = Client(cluster)
    except BaseException:
        log_cfg.__exit__(None, None, None)
        raise
    bar = None
    try:
        client.register_plugin(plugin, name=CampaignPlugin.name)
        bar = Progress(total - skipped if limit is None else min(limit, total - skipped), "campaign",
                       enabled=progress)
        nthreads = sum(client.nthreads().values())
        if nthreads == 0 and progress:
            print(f"campaign: waiting for workers to join {scheduler}", file=sys.stderr, flush=True)
        window = in_flight or 2 * max(1, nthreads) + 2
        t_window = time.monotonic()
        ac = as_completed()
        specs: dict[str, RunSpec] = {}

        def submit_next() -> bool:
            spec = next(pending, None)
            if spec is None:
                return False
            fut = client.submit(_task, plugin.key, spec.values, key=f"run-{spec.run_id}", pure=False, retries=0)
            specs[str(fut.key)] = spec
            ac.add(fut)
            return True

        t_first = time.perf_counter()
        for _ in range(window):
            if not submit_next():
                break
        for fut in ac:
            spec = specs.pop(str(fut.key))
            try:
                res = fut.result()
            except Exception as e:  # noqa: BLE001 - e.g. KilledWorker: recorded, the campaign goes on
                res = failed_row(e)
            fut.release()
            row = {"run_id": spec.run_id, **spec.values, **res}
            writer.add(row)
            if on_row is not None:
                on_row(row)
            ran += 1
            bad = row[STATUS] != "ok"
            failed += bad
            bar.update(1, int(bad))
            if in_flight is None and time.monotonic() - t_window > 5.0:  # workers may have joined or left
                t_window = time.monotonic()
                nthreads = max(nthreads, sum(client.nthreads().values()))
                window = 2 * max(1, sum(client.nthreads().values())) + 2
            while len(specs) < window and submit_next():
                pass
        t_last = time.perf_counter()
        writer.flush()
        if limit is None:
            writer.compact()
    finally:
        writer.flush()
        if bar is not None:
            bar.close()
        try:
            if cluster is None:
                try:
                    client.unregister_worker_plugin(CampaignPlugin.name)
                except Exception:  # noqa: BLE001 - best effort on a shared scheduler
                    pass
            client.close()
        finally:
            try:
                if cluster is not None:
                    cluster.close()
            finally:
                log_cfg.__exit__(None, None, None)
    return CampaignSummary(total, skipped, ran, failed, time.perf_counter() - t0, nthreads, t_last - t_first)
