"""Drive profiles: the engine speed n_e [rpm] and injected fuel u_delta [mg/cycle] over time.

A `DriveProfile` is a list of breakpoints (t, n_e, u_delta), linearly interpolated between
breakpoints; two breakpoints at the same time make a step (the later one holds from that time
on). After the last breakpoint the last values hold.

Named profiles come from a registry: `thesis` (the thesis's nine 20 s segments), `fast` (the
seeded fast transient cycle `FastCycle`: 5 s at the start point, then a new target every 1-3 s,
half of them reached by a ramp; bit for bit the cycle of `ftc_design::sim::FastCycle` in the Rust crate),
`whtc` (the World Harmonized Transient Cycle mapped to this engine through the plant's torque,
see `dieselcosim.whtc`) and whatever is added with `register_profile` or by an installed
package's entry point in the group `dieselcosim.profiles`. `get_profile` also accepts a CSV file
with a header `time,n_e,u_delta`.
"""

from __future__ import annotations

import csv
import inspect
import math
import pathlib
from dataclasses import dataclass, field
from typing import Callable, Iterable, Sequence

import numpy as np

#: The thesis drive profile: (duration [s], n_e [rpm], u_delta [mg/cycle]) segments.
THESIS_SEGMENTS: list[tuple[float, float, float]] = [
    (20.0, 1500.0, 120.0), (20.0, 1500.0, 160.0), (20.0, 1200.0, 100.0), (20.0, 1800.0, 140.0),
    (20.0, 1800.0, 180.0), (20.0, 1200.0, 80.0), (20.0, 1500.0, 100.0), (20.0, 1800.0, 120.0),
    (20.0, 1200.0, 150.0)]

#: Operating range of the generated cycles (the range the controllers are claimed for).
N_E_RANGE = (1000.0, 2000.0)
U_DELTA_RANGE = (50.0, 210.0)


@dataclass(frozen=True)
class DriveProfile:
    """Breakpoints of a drive profile (see the module docstring)."""

    t: tuple[float, ...]
    n_e: tuple[float, ...]
    u_delta: tuple[float, ...]
    name: str = "custom"
    #: Times at which the profile steps (for the metrics that skip the transient after a step).
    steps: tuple[float, ...] = field(default=())
    #: (seed, duration, n_e start, u_delta start) when the profile is a `FastCycle`: `sample`
    #: then evaluates the cycle itself (the breakpoints are the same cycle, but interpolating
    #: them can differ from the Rust cycle in the last bit).
    fast: tuple[int, float, float, float] | None = None

    def __post_init__(self) -> None:
        if not (len(self.t) == len(self.n_e) == len(self.u_delta)) or not self.t:
            raise ValueError("a drive profile needs the same, non-zero number of t, n_e and u_delta values")
        vals = np.array([self.t, self.n_e, self.u_delta], dtype=float)
        if not np.all(np.isfinite(vals)):
            raise ValueError(f"drive profile {self.name!r}: non-finite value")
        if np.any(np.diff(vals[0]) < 0) or vals[0][0] < 0:
            raise ValueError(f"drive profile {self.name!r}: times must start at >= 0 and not decrease")
        if np.any(vals[1:] <= 0):
            raise ValueError(f"drive profile {self.name!r}: n_e and u_delta must be > 0")

    @property
    def duration(self) -> float:
        """Time of the last breakpoint [s]."""
        return float(self.t[-1])

    def sample(self, dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
        """n_e and u_delta at t = k * dt for k = 0 .. n-1 (right-continuous at steps)."""
        if self.fast is not None:
            seed, duration, n0, u0 = self.fast
            return FastCycle(int(seed), float(duration), (float(n0), float(u0))).sample(dt, n)
        tb = np.asarray(self.t, dtype=float)
        tk = np.arange(n) * dt
        # Index of the last breakpoint at or before t (a small tolerance so that k * dt lands on
        # a breakpoint it is meant to hit despite rounding).
        i = np.searchsorted(tb, tk + 1e-9 * dt, side="right") - 1
        i = np.clip(i, 0, len(tb) - 1)
        j = np.minimum(i + 1, len(tb) - 1)
        out = []
        for v in (np.asarray(self.n_e, dtype=float), np.asarray(self.u_delta, dtype=float)):
            span = tb[j] - tb[i]
            w = np.where(span > 0, (tk - tb[i]) / np.where(span > 0, span, 1.0), 0.0)
            w = np.clip(w, 0.0, 1.0)
            out.append(v[i] + w * (v[j] - v[i]))
        return out[0], out[1]

    @classmethod
    def from_segments(cls, segments: Iterable[Sequence[float]], name: str = "segments") -> "DriveProfile":
        """Piecewise-constant profile from (duration, n_e, u_delta) segments; every segment
        boundary counts as a step."""
        t, ne, ud, steps = [], [], [], []
        t0 = 0.0
        for k, (d, n, u) in enumerate(segments):
            if k:
                steps.append(t0)
            t += [t0, t0 + float(d)]
            ne += [float(n), float(n)]
            ud += [float(u), float(u)]
            t0 += float(d)
        return cls(tuple(t), tuple(ne), tuple(ud), name, tuple(steps))

    @classmethod
    def constant(cls, n_e: float, u_delta: float, duration: float) -> "DriveProfile":
        """A constant operating point."""
        return cls((0.0, float(duration)), (float(n_e),) * 2, (float(u_delta),) * 2, f"constant {n_e:g}/{u_delta:g}")

    @classmethod
    def from_csv(cls, path: str | pathlib.Path) -> "DriveProfile":
        """Profile from a CSV file with the header `time,n_e,u_delta` (linear interpolation;
        repeat a time to make a step)."""
        path = pathlib.Path(path)
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        if not rows or [c.strip() for c in rows[0]] != ["time", "n_e", "u_delta"]:
            raise ValueError(f"{path}: the first line must be the header 'time,n_e,u_delta'")
        t, ne, ud = [], [], []
        for lineno, row in enumerate(rows[1:], start=2):
            if not row or all(not c.strip() for c in row):
                continue
            try:
                a, b, c = (float(x) for x in row)
            except ValueError:
                raise ValueError(f"{path}:{lineno}: expected three numbers, got {row!r}") from None
            t.append(a)
            ne.append(b)
            ud.append(c)
        steps = tuple(t[k] for k in range(1, len(t)) if t[k] == t[k - 1])
        return cls(tuple(t), tuple(ne), tuple(ud), path.name, steps)


_M64 = (1 << 64) - 1


class Rng:
    """SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number generators",
    OOPSLA 2014), identical to `ftc_design::sim::Rng`."""

    def __init__(self, seed: int) -> None:
        self.s = (seed ^ 0x5DEECE66D1CE4E5B) & _M64

    def next_u64(self) -> int:
        self.s = (self.s + 0x9E3779B97F4A7C15) & _M64
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
        return z ^ (z >> 31)

    def uniform(self) -> float:
        return (self.next_u64() >> 11) / float(1 << 53)

    def range(self, a: float, b: float) -> float:
        return a + (b - a) * self.uniform()


def _rust_round(x: float) -> float:
    """f64::round (half away from zero)."""
    return float(math.floor(x + 0.5)) if x >= 0 else -float(math.floor(-x + 0.5))


class FastCycle:
    """Seeded fast transient cycle over n_e 1000-2000 rpm, u_delta 50-210 mg/cycle: 5 s at
    `start`, then a new target every 1-3 s, half of them reached by a linear ramp over 40-100 %
    of the segment (same construction, generator and arithmetic as `ftc_design::sim::FastCycle`).
    It stands in for the WHTC (UN ECE Regulation No. 49, Annex 4), whose normalised table is
    not in the repository. `segments` are (t0, from, to, ramp)."""

    def __init__(self, seed: int = 2024, duration: float = 300.0, start: tuple[float, float] = (1500.0, 120.0)):
        r = Rng(seed)
        self.seed, self.duration, self.start = int(seed), float(duration), (float(start[0]), float(start[1]))
        self.segments: list[tuple[float, tuple[float, float], tuple[float, float], float]] = [
            (0.0, self.start, self.start, 0.0)]
        t, cur = 5.0, self.start
        while t < duration:
            length = r.range(1.0, 3.0)
            to = (_rust_round(r.range(1000.0, 2000.0) / 10.0) * 10.0, _rust_round(r.range(50.0, 210.0)))
            ramp = length * r.range(0.4, 1.0) if r.uniform() < 0.5 else 0.0
            self.segments.append((t, cur, to, ramp))
            cur = to
            t += length

    def at(self, t: float) -> tuple[float, float]:
        """(n_e, u_delta) at time t."""
        k = max(0, int(np.searchsorted(self.starts(), t + 1e-9, side="right")) - 1)
        t0, fr, to, ramp = self.segments[k]
        if ramp <= 0.0:
            return to
        f = min(max((t - t0) / ramp, 0.0), 1.0)
        return (fr[0] + f * (to[0] - fr[0]), fr[1] + f * (to[1] - fr[1]))

    def sample(self, dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
        """`at(k * dt)` for k = 0 .. n-1 (vectorised, the same IEEE operations)."""
        tk = np.arange(n) * dt
        k = np.maximum(np.searchsorted(self.starts(), tk + 1e-9, side="right") - 1, 0)
        t0 = np.array([s[0] for s in self.segments])[k]
        ramp = np.array([s[3] for s in self.segments])[k]
        out = []
        for c in (0, 1):
            fr = np.array([s[1][c] for s in self.segments])[k]
            to = np.array([s[2][c] for s in self.segments])[k]
            f = np.clip((tk - t0) / np.where(ramp > 0.0, ramp, 1.0), 0.0, 1.0)
            out.append(np.where(ramp > 0.0, fr + f * (to - fr), to))
        return out[0], out[1]

    def starts(self) -> np.ndarray:
        """Segment start times [s] (0 and every target change)."""
        return np.array([s[0] for s in self.segments])

    def profile(self) -> "DriveProfile":
        """The cycle as a DriveProfile: its breakpoints (a step or the ramp's start and end per
        segment), every target change as a step, and `fast` set so that `sample` is exact."""
        t: list[float] = [0.0]
        ne: list[float] = [self.start[0]]
        ud: list[float] = [self.start[1]]
        for t0, fr, to, ramp in self.segments[1:]:
            t1 = min(t0 + ramp, self.duration)
            e = self.at(t1) if ramp > 0.0 else to
            t += [t0, t1]
            ne += [fr[0], e[0]]
            ud += [fr[1], e[1]]
        t.append(max(self.duration, t[-1]))
        ne.append(ne[-1])
        ud.append(ud[-1])
        steps = tuple(float(s) for s in self.starts()[1:])
        return DriveProfile(tuple(t), tuple(ne), tuple(ud), f"fast(seed={self.seed})", steps,
                            (self.seed, self.duration, self.start[0], self.start[1]))


def fast_profile(seed: int = 0, duration: float = 180.0) -> DriveProfile:
    """The seeded fast transient cycle `FastCycle(seed, duration)` as a DriveProfile."""
    return FastCycle(seed, duration).profile()


def _whtc_profile(seed: int = 0, duration: float = math.nan, plant_fmu: str | pathlib.Path | None = None,
                  controller_fmu: str | pathlib.Path | None = None) -> DriveProfile:
    """The WHTC mapped to this engine (`dieselcosim.whtc.whtc_profile`; seed and duration unused)."""
    from .whtc import whtc_profile

    return whtc_profile(seed, duration, plant_fmu, controller_fmu)


#: Named profiles: name -> factory(seed, duration). Register more with `register_profile`.
PROFILES: dict[str, Callable[[int, float], DriveProfile]] = {
    "thesis": lambda seed, duration: DriveProfile.from_segments(THESIS_SEGMENTS, "thesis"),
    "fast": fast_profile,
    "whtc": _whtc_profile,
}


def register_profile(name: str, factory: Callable[[int, float], DriveProfile]) -> None:
    """Makes `name` usable wherever a profile is named (`--profile`, a campaign's [drive]
    profile); `factory(seed, duration)` returns the DriveProfile."""
    if not name or "/" in name or name.endswith(".csv"):
        raise ValueError(f"invalid profile name {name!r}")
    PROFILES[name] = factory


_ENTRY_POINTS_LOADED = False


def load_profile_plugins() -> None:
    """Profiles of installed packages: entry points of the group `dieselcosim.profiles`, each a
    factory(seed, duration) registered under the entry point's name."""
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return
    _ENTRY_POINTS_LOADED = True
    from importlib.metadata import entry_points

    for ep in entry_points(group="dieselcosim.profiles"):
        if ep.name not in PROFILES:
            PROFILES[ep.name] = ep.load()


def get_profile(spec: str, seed: int = 0, duration: float = math.nan, plant_fmu: str | pathlib.Path | None = None,
                controller_fmu: str | pathlib.Path | None = None) -> DriveProfile:
    """A named profile (see PROFILES, and `register_profile`) or a CSV file path. plant_fmu,
    controller_fmu: the FMUs a profile built from the plant (whtc) uses, passed to factories
    that take these keywords (default: fmu_path())."""
    if spec not in PROFILES:
        load_profile_plugins()
    if spec in PROFILES:
        factory = PROFILES[spec]
        kw = {}
        try:
            params = inspect.signature(factory).parameters
        except (TypeError, ValueError):
            params = {}
        for k, v in (("plant_fmu", plant_fmu), ("controller_fmu", controller_fmu)):
            if v is not None and k in params:
                kw[k] = v
        return factory(seed, 180.0 if math.isnan(duration) else duration, **kw)
    p = pathlib.Path(spec)
    if p.suffix.lower() == ".csv" or p.exists():
        if not p.is_file():
            raise ValueError(f"drive profile file {spec!r} does not exist")
        return DriveProfile.from_csv(p)
    raise ValueError(f"unknown drive profile {spec!r}: known {sorted(PROFILES)} or a CSV file (time,n_e,u_delta)")
