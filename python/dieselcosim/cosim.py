"""Closed-loop co-simulation of DieselAirPath.fmu and AirPathFTC.fmu with fmpy, the thesis's
drive profile and fault scenarios (docs/controller.md#evaluation-scenarios), and the metrics of
docs/controller.md#evaluation-metrics.

    from dieselcosim import closed_loop, metrics, run_metrics
    r = closed_loop("CESTA_L2", "F1")
    m = metrics(r)          # the thesis-style metrics (tracking, chattering, estimates, delays)
    c = run_metrics(r)      # the campaign metrics (one row of a campaign's results)

`ClosedLoopRig` loads both FMUs once and reuses the instances (fmi2Reset) for many runs, as the
campaign workers do; `closed_loop` is a one-run rig.

Each communication step of length `dt` (default 10 ms) runs in this order (Gauss-Seidel,
controller first): the plant's outputs y(t) and the drive inputs go to the controller, the
controller samples at t and outputs u(t), u(t) goes to the plant, the plant steps [t, t + dt].
With a noise seed, seeded Gaussian noise (NOISE_SIGMA) is added to the measured p_im, p_em and
W_c on their way from the plant to the controller (the logged plant outputs stay noise-free).

Smoke limit (default on, `smoke_limit=False` turns it off): the plant gets the fuel
min(driver fuel, u_delta_max(t)), the controller's smoke-limit output of the same sample, as an
ECU's smoke limiter applies it; the controller's `u_delta` input is the driver's fuel limited by
the previous sample's u_delta_max (the fuel being injected when it samples).

Drives: a DriveProfile (the registry of `profiles`: `thesis`, `fast`, ...), (duration, n_e,
u_delta) segments, or any object with `at(t)`, `duration` and `starts()` such as
`FastCycle(seed)`, the seeded fast transient cycle that is, bit for bit, `ftc_design::sim::FastCycle`
of the Rust crate (the `fast` profile).
"""

from __future__ import annotations

import math
import pathlib
import time
from ctypes import c_double, c_int, c_uint
from typing import Any, Callable, Mapping, Sequence, Union

import numpy as np

from .fmu import Fmu, fmu_path
from .profiles import THESIS_SEGMENTS, DriveProfile, FastCycle

#: Drive profile of docs/controller.md#evaluation-scenarios: (duration [s], n_e [rpm], u_delta [mg/cycle]) segments.
DRIVE_PROFILE = list(THESIS_SEGMENTS)

#: Fault scenarios of docs/controller.md#evaluation-scenarios as plant parameters, with (actuator, onset, injected value) for
#: the estimate checks; the leak is ("leak", onset, kg/s).
SCENARIOS = {
    "F0": ({}, []),
    "F1": (dict(fault_egr_flow=0.10, fault_egr_flow_time=65.0), [("egr", 65.0, 0.10)]),
    "F2": (dict(fault_egr_flow=-0.20, fault_egr_flow_time=65.0, fault_vgt_flow=0.10, fault_vgt_flow_time=120.0),
           [("egr", 65.0, -0.20), ("vgt", 120.0, 0.10)]),
    "F3": (dict(fault_egr_flow=0.15, fault_egr_flow_time=45.0), [("egr", 45.0, 0.15)]),
    "F4": (dict(fault_egr_leak=0.065, fault_egr_leak_time=25.0), [("leak", 25.0, 0.065)]),
}

ALGORITHMS = ["STA", "VGSTA", "CESTA", "CESTA_L2", "ISM", "ISM_ADAPTIVE", "PI"]

PLANT_TO_CTRL = ["p_im", "p_em", "W_c", "omega_t", "T_em"]
# the controller signals logged (outputs and, read by name, the set-point and demand locals)
CTRL_OUT = ["u_egr", "u_vgt", "lambda_O_ref", "x_egr_ref", "W_c_ref", "p_em_ref", "S_1", "S_2", "W_egr_dem",
            "W_t_dem", "Delta_hat_egr", "Delta_hat_vgt", "leak_hat_egr"]
CTRL_FLAGS = ["fault_egr", "fault_vgt", "fault_leak", "sat_egr", "sat_vgt"]
PLANT_LOG = ["p_im", "p_em", "W_c", "omega_t", "T_em", "lambda_O", "x_egr", "W_egr", "W_t", "u_egr_act",
             "u_vgt_act", "p_im_true", "p_em_true", "W_c_true"]


#: Standard deviation of the sensor noise added with a noise seed: p_im [Pa], p_em [Pa], W_c [kg/s].
NOISE_SIGMA = {"p_im": 500.0, "p_em": 1000.0, "W_c": 0.002}

Scenario = Union[str, tuple[Mapping[str, float], Sequence[tuple[str, float, float]]]]
Profile = Union[DriveProfile, FastCycle, Sequence[Sequence[float]]]


def _reals(n: int) -> Any:
    return (c_double * n)()


def _vrs(f: Fmu, names: Sequence[str]) -> Any:
    return (c_uint * len(names))(*[f.vr(x) for x in names])


def enum_value(f: Fmu, variable: str, item: str) -> int:
    """The value of the item `item` of the Enumeration variable `variable`, from the model
    description."""
    t = f.vars[variable].declaredType
    for i, it in enumerate(t.items):
        if it.name == item:
            return int(it.value) if it.value is not None else i + 1
    raise KeyError(f"unknown {variable} {item!r}; known: {[it.name for it in t.items]}")


def algorithm_value(ctrl: Fmu, name: str) -> int:
    """The Enumeration value of an algorithm name, from the model description."""
    return enum_value(ctrl, "algorithm", name)


def as_profile(profile: Any) -> DriveProfile:
    """A DriveProfile from a DriveProfile, a FastCycle (or anything with a `profile()` method
    returning one), an object with `at(t)`, `duration` and `starts()`, or a list of
    (duration, n_e, u_delta) segments."""
    if isinstance(profile, DriveProfile):
        return profile
    if callable(getattr(profile, "profile", None)):
        p = profile.profile()
        if isinstance(p, DriveProfile):
            return p
    if callable(getattr(profile, "at", None)) and hasattr(profile, "duration") and callable(
            getattr(profile, "starts", None)):
        return _sampled_profile(profile)
    return DriveProfile.from_segments(profile)


def _sampled_profile(drive: Any) -> DriveProfile:
    """A DriveProfile through a generic drive object: its values at the segment starts and at
    the end as breakpoints, and the object itself sampled by `sample`."""
    starts = [float(x) for x in drive.starts()]
    T = float(drive.duration)
    t = sorted(set([0.0] + [x for x in starts if 0.0 <= x <= T] + [T]))
    pts = [drive.at(x) for x in t]

    class _Sampled(DriveProfile):
        def sample(self, dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
            v = np.array([drive.at(k * dt) for k in range(n)], dtype=float).reshape(n, 2)
            return v[:, 0].copy(), v[:, 1].copy()

    return _Sampled(tuple(t), tuple(float(p[0]) for p in pts), tuple(float(p[1]) for p in pts),
                    type(drive).__name__, tuple(x for x in starts if x > 0.0))


def injected_faults(plant_params: Mapping[str, float]) -> list[tuple[str, float, float]]:
    """(channel, onset [s], value) of the faults a set of plant parameters injects, for the
    estimate and detection metrics; channel "egr" (flow fault), "vgt" (flow fault), "leak"
    [kg/s], or "egr_actuator"/"vgt_actuator"/"sensor" (stuck, offset, bias: no estimate)."""
    p = dict(plant_params)
    out = []
    for key, ch in (("fault_egr_flow", "egr"), ("fault_vgt_flow", "vgt"), ("fault_egr_leak", "leak"),
                    ("fault_egr_offset", "egr_actuator"), ("fault_vgt_offset", "vgt_actuator"),
                    ("fault_p_im_bias", "sensor"), ("fault_p_em_bias", "sensor"), ("fault_W_c_bias", "sensor")):
        if float(p.get(key, 0.0)) != 0.0:
            out.append((ch, float(p.get(key + "_time", 0.0)), float(p[key])))
    for key, ch in (("fault_egr_stuck_time", "egr_actuator"), ("fault_vgt_stuck_time", "vgt_actuator")):
        if key in p and float(p[key]) < 1e9:
            out.append((ch, float(p[key]), 1.0))
    return sorted(out, key=lambda x: x[1])


class ClosedLoopRig:
    """Both FMUs instantiated once; every `run` after the first resets them with fmi2Reset (an
    instance left in an error state is freed and instantiated again)."""

    def __init__(self, plant_fmu: str | pathlib.Path | None = None,
                 controller_fmu: str | pathlib.Path | None = None, workdir: str | pathlib.Path | None = None) -> None:
        """workdir: where the FMUs are extracted (default: a new temporary directory)."""
        self.plant_fmu = pathlib.Path(plant_fmu) if plant_fmu else fmu_path("DieselAirPath")
        self.controller_fmu = pathlib.Path(controller_fmu) if controller_fmu else fmu_path("AirPathFTC")
        self.workdir = workdir
        self.ctrl: Fmu | None = None
        self.plant: Fmu | None = None
        self._dirty = False
        self.runs = 0
        self.instantiations = 0
        self._open()

    def _open(self) -> None:
        self.ctrl = Fmu(self.controller_fmu, "controller", tmpdir=self.workdir)
        try:
            self.plant = Fmu(self.plant_fmu, "plant", tmpdir=self.workdir)
        except BaseException:
            self.ctrl.__exit__(None, None, None)
            raise
        self._dirty = False
        self.instantiations += 1

    def close(self) -> None:
        """Frees both instances."""
        for f in (self.plant, self.ctrl):
            if f is not None:
                f.__exit__(None, None, None)
        self.plant = self.ctrl = None

    def __enter__(self) -> "ClosedLoopRig":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _fresh(self) -> None:
        if self.ctrl is None:
            self._open()
        elif self._dirty:
            assert self.plant is not None
            try:
                self.ctrl.slave.reset()
                self.plant.slave.reset()
                self._dirty = False
            except Exception:
                self.close()
                self._open()

    def run(self, algorithm: str = "CESTA_L2", scenario: Scenario = "F0", profile: Profile = DRIVE_PROFILE,
            dt: float = 0.01, controller_params: Mapping[str, Any] | None = None,
            plant_params: Mapping[str, Any] | None = None, ordering: str = "gauss-seidel",
            duration: float | None = None, noise_seed: int | None = None,
            progress: Callable[[int, int], None] | None = None, drive: Any = None, smoke_limit: bool = True,
            plant_start: Sequence[float] | None = None) -> dict[str, Any]:
        """One closed-loop run; see `closed_loop` for the arguments and the result."""
        if ordering not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"ordering must be 'gauss-seidel' or 'jacobi', not {ordering!r}")
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive number, not {dt!r}")
        jacobi = ordering == "jacobi"
        faults, injected = SCENARIOS[scenario] if isinstance(scenario, str) else scenario
        prof = as_profile(profile if drive is None else drive)
        if duration is None and drive is not None and hasattr(drive, "duration"):
            duration = float(drive.duration)
        t_end = prof.duration if duration is None else float(duration)
        n = int(round(t_end / dt))
        if n < 1:
            raise ValueError(f"duration {t_end!r} s is shorter than one step of {dt} s")
        n_e_k, ud_k = prof.sample(dt, n)
        pp = {**faults, **(plant_params or {})}
        if not isinstance(scenario, str) or plant_params:
            injected = injected_faults(pp)
        if noise_seed is not None:
            sig = np.array([NOISE_SIGMA[x] for x in ("p_im", "p_em", "W_c")])
            noise = np.random.default_rng(int(noise_seed)).standard_normal((n + 1, 3)) * sig
        else:
            noise = None
        if plant_start is not None:
            ps = [float(x) for x in plant_start]
            if len(ps) != 2 or not all(math.isfinite(x) for x in ps):
                raise ValueError(f"plant_start must be (u_egr, u_vgt) [%], not {plant_start!r}")
            plant_start = ps

        t_wall = time.perf_counter()
        self._fresh()
        self._dirty = True
        self.runs += 1
        for f in (self.ctrl, self.plant):
            assert f is not None
            f.messages.clear()
        try:
            return self._run(algorithm, scenario, prof, dt, controller_params, pp, injected, jacobi, n, n_e_k, ud_k,
                             noise, progress, t_end, t_wall, ordering, noise_seed, bool(smoke_limit), plant_start)
        except Exception as e:
            log = [f"{f.instance_name}: {m[2]}" for f in (self.ctrl, self.plant) if f is not None
                   for m in f.messages if m[0] in ("Warning", "Error", "Fatal")]
            if log:
                raise RuntimeError(f"{e} (FMU log: {' | '.join(log[-4:])})") from e
            raise

    def _run(self, algorithm: str, scenario: Scenario, prof: DriveProfile, dt: float,
             controller_params: Mapping[str, Any] | None, pp: dict[str, Any], injected: Any, jacobi: bool, n: int,
             n_e_k: np.ndarray, ud_k: np.ndarray, noise: np.ndarray | None,
             progress: Callable[[int, int], None] | None, t_end: float, t_wall: float, ordering: str,
             noise_seed: int | None, smoke_limit: bool, plant_start: Sequence[float] | None) -> dict[str, Any]:
        ctrl, plant = self.ctrl, self.plant
        assert ctrl is not None and plant is not None
        cp = dict(controller_params or {})
        for name, v in list(cp.items()):
            if isinstance(v, str) and ctrl.vars[name].type == "Enumeration":
                cp[name] = enum_value(ctrl, name, v)
        cp["algorithm"] = algorithm_value(ctrl, algorithm)
        ctrl.slave.setupExperiment(startTime=0.0)
        ctrl.set(n_e=n_e_k[0], u_delta=ud_k[0], **cp)
        ctrl.slave.enterInitializationMode()
        u0 = ctrl.get("u_egr", "u_vgt")
        plant.slave.setupExperiment(startTime=0.0)
        ps = plant_start if plant_start is not None else u0
        plant.set(n_e=n_e_k[0], u_delta=ud_k[0], u_egr=ps[0], u_vgt=ps[1], **pp)
        plant.slave.enterInitializationMode()
        plant.slave.exitInitializationMode()
        y0 = plant.get(*PLANT_TO_CTRL)
        if noise is not None:
            y0 = [y + (noise[0, i] if i < 3 else 0.0) for i, y in enumerate(y0)]
        ctrl.set(**dict(zip(PLANT_TO_CTRL, y0)))
        ctrl.slave.exitInitializationMode()

        # Pre-built ctypes buffers: the hot loop makes 7 FMI calls per step and no allocation.
        s_p, s_c = plant.slave, ctrl.slave
        n_po, n_co, n_cf = len(PLANT_LOG), len(CTRL_OUT), len(CTRL_FLAGS)
        p_out_vr, p_out = _vrs(plant, PLANT_LOG), _reals(n_po)
        idx_to_ctrl = [PLANT_LOG.index(x) for x in PLANT_TO_CTRL]
        c_in_vr = _vrs(ctrl, ["n_e", "u_delta"] + PLANT_TO_CTRL)
        c_in = _reals(2 + len(PLANT_TO_CTRL))
        c_out_vr, c_out = _vrs(ctrl, CTRL_OUT), _reals(n_co)
        c_flag_vr = _vrs(ctrl, CTRL_FLAGS)
        c_flag = (c_int * n_cf)()
        c_dmax_vr, c_dmax = _vrs(ctrl, ["u_delta_max"]), _reals(1)
        p_in_vr, p_in = _vrs(plant, ["n_e", "u_delta", "u_egr", "u_vgt"]), _reals(4)
        get_p, set_p, step_p = s_p.fmi2GetReal, s_p.fmi2SetReal, s_p.fmi2DoStep
        get_c, set_c, step_c, getb_c = s_c.fmi2GetReal, s_c.fmi2SetReal, s_c.fmi2DoStep, s_c.fmi2GetBoolean
        cp_, cc_ = s_p.component, s_c.component
        n_ci = len(c_in)

        P = np.empty((n + 1, n_po))
        C = np.empty((n + 1, n_co))
        F = np.zeros((n + 1, n_cf), dtype=bool)
        get_p(cp_, p_out_vr, n_po, p_out)
        P[0] = p_out
        get_c(cc_, c_out_vr, n_co, c_out)
        C[0] = c_out
        get_c(cc_, c_dmax_vr, 1, c_dmax)
        dmax_prev = c_dmax[0]
        ud_applied = ud_k.copy()
        ud_max = np.empty(n + 1)
        tick = max(1, n // 20) if progress else n + 1
        for k in range(n):
            t = k * dt
            c_in[0] = n_e_k[k]
            c_in[1] = min(ud_k[k], dmax_prev) if smoke_limit else ud_k[k]
            for j, i in enumerate(idx_to_ctrl):
                c_in[2 + j] = p_out[i]
            if noise is not None:
                c_in[2] += noise[k + 1, 0]
                c_in[3] += noise[k + 1, 1]
                c_in[4] += noise[k + 1, 2]
            set_c(cc_, c_in_vr, n_ci, c_in)
            if jacobi:
                p_in[0] = n_e_k[k]
                p_in[1] = min(ud_k[k], dmax_prev) if smoke_limit else ud_k[k]
                p_in[2] = c_out[0]
                p_in[3] = c_out[1]
            step_c(cc_, t, dt, 1)
            get_c(cc_, c_out_vr, n_co, c_out)
            get_c(cc_, c_dmax_vr, 1, c_dmax)
            if not jacobi:
                p_in[0] = n_e_k[k]
                p_in[1] = min(ud_k[k], c_dmax[0]) if smoke_limit else ud_k[k]
                p_in[2] = c_out[0]
                p_in[3] = c_out[1]
            ud_applied[k] = p_in[1]
            ud_max[k] = c_dmax[0]
            dmax_prev = c_dmax[0]
            set_p(cp_, p_in_vr, 4, p_in)
            step_p(cp_, t, dt, 1)
            get_p(cp_, p_out_vr, n_po, p_out)
            getb_c(cc_, c_flag_vr, n_cf, c_flag)
            P[k + 1] = p_out
            C[k] = c_out
            F[k] = c_flag
            if progress is not None and (k + 1) % tick == 0:
                progress(k + 1, n)
        C[n] = C[n - 1]
        F[n] = F[n - 1]
        ud_max[n] = ud_max[n - 1]
        s_c.terminate()
        s_p.terminate()
        wall = time.perf_counter() - t_wall

        r: dict[str, Any] = {"t": np.arange(n + 1) * dt}
        for i, x in enumerate(PLANT_LOG):
            r[x] = P[:, i]
        for i, x in enumerate(CTRL_OUT):
            r[x] = C[:, i]
        for i, x in enumerate(CTRL_FLAGS):
            r[x] = F[:, i]
        r["n_e"] = np.append(n_e_k, n_e_k[-1])
        r["u_delta"] = np.append(ud_applied, ud_applied[-1])
        r["u_delta_driver"] = np.append(ud_k, ud_k[-1])
        r["u_delta_max"] = ud_max
        r["smoke_limit"] = smoke_limit
        r["plant_start"] = None if plant_start is None else tuple(plant_start)
        r["segments"] = np.array([0.0] + [s for s in prof.steps if s < t_end])
        r["injected"] = injected
        r["algorithm"] = algorithm
        r["scenario"] = scenario if isinstance(scenario, str) else "custom"
        r["plant_params"] = pp
        r["controller_params"] = dict(controller_params or {})
        r["profile"] = prof.name
        r["noise_seed"] = noise_seed
        r["dt"] = dt
        r["ordering"] = ordering
        r["wall_s"] = wall
        return r


def closed_loop(algorithm: str = "CESTA_L2", scenario: Scenario = "F0", profile: Profile = DRIVE_PROFILE,
                dt: float = 0.01, controller_params: Mapping[str, Any] | None = None,
                plant_params: Mapping[str, Any] | None = None, plant_fmu: str | pathlib.Path | None = None,
                controller_fmu: str | pathlib.Path | None = None, ordering: str = "gauss-seidel",
                duration: float | None = None, noise_seed: int | None = None,
                progress: Callable[[int, int], None] | None = None, drive: Any = None, smoke_limit: bool = True,
                plant_start: Sequence[float] | None = None) -> dict[str, Any]:
    """Runs one closed-loop scenario; returns a dict of numpy arrays sampled every `dt`
    ('t', the plant signals PLANT_LOG, the controller outputs CTRL_OUT + CTRL_FLAGS, 'n_e',
    'u_delta' (the fuel applied to the plant), 'u_delta_driver' (the drive's fuel),
    'u_delta_max' (the controller's smoke limit)) plus 'segments' (start and step times of the
    profile), 'injected' (the faults, see `injected_faults`), the settings and 'wall_s'.

    scenario: a name of SCENARIOS or (plant parameters, injected faults); plant_params are
    applied on top (and the injected faults are then derived from the merged parameters).
    profile: a DriveProfile or (duration, n_e, u_delta) segments; duration: simulated time
    (default: the profile's), the last values held after the profile ends.
    ordering: "gauss-seidel" (default: controller first, its u(t) acts on the plant over
    [t, t + dt]) or "jacobi" (both FMUs step in parallel on the values exchanged at t, so the
    plant gets the command of the previous sample, as libcosim's fixed-step algorithm and
    fmpy.ssp do). noise_seed: adds the sensor noise NOISE_SIGMA (seeded) when not None.
    progress: called as progress(steps done, steps) twenty times during the run.
    drive: instead of `profile`, a `FastCycle` or any object with `at(t)`, `duration` and
    `starts()` (its duration is the default duration). smoke_limit: apply min(driver fuel,
    u_delta_max) to the plant (default) or the driver's fuel unchanged. plant_start: (u_egr,
    u_vgt) [%] at whose steady state the plant starts (default: the controller's start
    positions, a bumpless start)."""
    with ClosedLoopRig(plant_fmu, controller_fmu) as rig:
        return rig.run(algorithm, scenario, profile, dt, controller_params, plant_params, ordering, duration,
                       noise_seed, progress, drive=drive, smoke_limit=smoke_limit, plant_start=plant_start)


def _mask_after_steps(t: np.ndarray, seg_t: Sequence[float], excl: float) -> np.ndarray:
    m = np.ones_like(t, dtype=bool)
    for s in seg_t:
        m &= ~((t >= s) & (t < s + excl))
    return m


def _fuel_limited_s(r: Mapping[str, Any]) -> float:
    """Time the smoke limit cut the driver's fuel [s] (0 without the driver's fuel logged)."""
    if "u_delta_driver" not in r:
        return 0.0
    return float(np.sum(r["u_delta"] < r["u_delta_driver"] - 1e-9) * r["dt"])


def metrics(r: Mapping[str, Any]) -> dict[str, Any]:
    """Spec §5 metrics of one closed-loop run (percentages in %)."""
    t, dt = r["t"], r["dt"]
    seg = r["segments"]
    m2 = _mask_after_steps(t, seg, 2.0)
    m5 = _mask_after_steps(t, seg, 5.0)
    # Relative tracking errors against the controller's own set-points; the plant's measured
    # outputs at t are compared with the set-points the controller produced from them.
    s1 = 100.0 * (r["W_c"] - r["W_c_ref"]) / r["W_c_ref"]
    s2 = 100.0 * (r["p_em"] - r["p_em_ref"]) / r["p_em_ref"]
    # A fast drive cycle may leave no sample 5 s after a target change: NaN, not a warning.
    rms = lambda x, m: float(np.sqrt(np.mean(x[m] ** 2))) if np.any(m) else float("nan")  # noqa: E731
    amax = lambda x, m: float(np.max(np.abs(x[m]))) if np.any(m) else float("nan")  # noqa: E731
    out = {
        "S1_rms": rms(s1, m2), "S1_max": amax(s1, m2),
        "S2_rms": rms(s2, m2), "S2_max": amax(s2, m2),
        "S1_ss": rms(s1, m5), "S2_ss": rms(s2, m5),
        "lambda_rms": rms(r["lambda_O"] - r["lambda_O_ref"], m2),
        "x_egr_rms": 100.0 * rms(r["x_egr"] - r["x_egr_ref"], m2),
        "lambda_min": float(np.min(r["lambda_O"][t > 1.0])),
    }
    T = t[-1] - t[0]
    for u in ("u_egr", "u_vgt"):
        x = r[u]
        out[f"TV_{u}"] = float(np.sum(np.abs(np.diff(x))) / T)
        w = max(1, int(round(0.2 / dt)))
        ma = np.convolve(x, np.ones(w) / w, mode="same")
        out[f"HF_{u}"] = float(np.sqrt(np.mean((x - ma)[w:-w] ** 2)))
        out[f"sat_{u}_s"] = float(np.sum(r[f"sat_{u[2:]}"]) * dt)
    out["finite"] = bool(all(np.all(np.isfinite(r[x])) for x in PLANT_LOG + CTRL_OUT))
    # Fault estimates and detection.
    onsets = [inj[1] for inj in r["injected"]]
    first_onset = min(onsets) if onsets else np.inf
    flags = r["fault_egr"] | r["fault_vgt"] | r["fault_leak"]
    out["false_alarm"] = bool(np.any(flags[t < first_onset]))
    out["false_alarm_s"] = float(np.sum(flags[t < first_onset]) * dt)
    out["fuel_limited_s"] = _fuel_limited_s(r)
    out["Dhat_egr_max_nofault"] = float(np.max(np.abs(r["Delta_hat_egr"][t < first_onset])))
    out["Dhat_vgt_max_nofault"] = float(np.max(np.abs(r["Delta_hat_vgt"][t < first_onset])))
    for i, (act, onset, value) in enumerate(r["injected"]):
        if act not in ("egr", "vgt", "leak"):
            continue
        nxt = onsets[i + 1] if i + 1 < len(onsets) else t[-1] + dt
        win = (t >= onset + 5.0) & (t < nxt) & m2
        key = {"egr": "Delta_hat_egr", "vgt": "Delta_hat_vgt", "leak": "leak_hat_egr"}[act]
        flag = {"egr": "fault_egr", "vgt": "fault_vgt", "leak": "fault_leak"}[act]
        out[f"{act}_estimate"] = float(np.mean(r[key][win])) if np.any(win) else float("nan")
        out[f"{act}_injected"] = value
        hit = np.nonzero(r[flag] & (t >= onset))[0]
        out[f"{act}_delay"] = float(t[hit[0]] - onset) if len(hit) else float("inf")
    return out


#: The metrics of one campaign run, in the order of the results' columns (wall_s is added by
#: the campaign).
RUN_METRICS = ["lambda_O_rms", "x_egr_rms", "lambda_O_min", "tv_u_egr", "tv_u_vgt", "Delta_hat_egr_final",
               "Delta_hat_vgt_final", "leak_hat_egr_final", "detect_time_egr", "detect_time_vgt", "detect_time_leak",
               "false_alarm", "false_alarm_s", "fuel_limited_s"]


def run_metrics(r: Mapping[str, Any]) -> dict[str, float | bool]:
    """The campaign metrics of one closed-loop run:

    * lambda_O_rms, x_egr_rms: RMS of lambda_O - lambda_O_ref [-] and of x_egr - x_egr_ref
      [%-points], skipping the first 2 s after the start and after every step of the drive
      profile (NaN when nothing is left);
    * lambda_O_min: the smallest lambda_O after t = 1 s;
    * tv_u_egr, tv_u_vgt: total variation of the command per second [%/s];
    * Delta_hat_egr_final, Delta_hat_vgt_final, leak_hat_egr_final: the estimates averaged over
      the last second of the run;
    * detect_time_egr/vgt/leak: time from the onset of the fault of that channel (EGR flow or
      actuator fault, VGT flow or actuator fault, EGR leak) to the first raised flag of the
      channel at or after it [s]; NaN when the channel has no fault or the flag never rises;
    * false_alarm: any of the three flags raised before the earliest fault onset (over the
      whole run when no fault is injected); false_alarm_s: how long they were raised then [s];
    * fuel_limited_s: time the smoke limit cut the driver's fuel [s].
    """
    t, dt = r["t"], r["dt"]
    m2 = _mask_after_steps(t, r["segments"], 2.0)

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(x[m2] ** 2))) if np.any(m2) else math.nan

    T = t[-1] - t[0]
    last = t >= t[-1] - 1.0
    out: dict[str, float | bool] = {
        "lambda_O_rms": rms(r["lambda_O"] - r["lambda_O_ref"]),
        "x_egr_rms": 100.0 * rms(r["x_egr"] - r["x_egr_ref"]),
        "lambda_O_min": float(np.min(r["lambda_O"][t > 1.0])) if t[-1] > 1.0 else float(np.min(r["lambda_O"])),
        "tv_u_egr": float(np.sum(np.abs(np.diff(r["u_egr"]))) / T),
        "tv_u_vgt": float(np.sum(np.abs(np.diff(r["u_vgt"]))) / T),
        "Delta_hat_egr_final": float(np.mean(r["Delta_hat_egr"][last])),
        "Delta_hat_vgt_final": float(np.mean(r["Delta_hat_vgt"][last])),
        "leak_hat_egr_final": float(np.mean(r["leak_hat_egr"][last])),
    }
    injected = list(r["injected"])
    channel = {"egr": "egr", "egr_actuator": "egr", "vgt": "vgt", "vgt_actuator": "vgt", "leak": "leak"}
    for ch in ("egr", "vgt", "leak"):
        onsets = [on for c, on, _ in injected if channel.get(c) == ch]
        d = math.nan
        if onsets:
            onset = min(onsets)
            hit = np.nonzero(r[f"fault_{ch}"] & (t >= onset - 1e-9 * dt))[0]
            if len(hit):
                d = float(t[hit[0]] - onset)
        out[f"detect_time_{ch}"] = d
    first = min((on for _, on, _ in injected), default=math.inf)
    flags = r["fault_egr"] | r["fault_vgt"] | r["fault_leak"]
    out["false_alarm"] = bool(np.any(flags[t < first]))
    out["false_alarm_s"] = float(np.sum(flags[t < first]) * dt)
    out["fuel_limited_s"] = _fuel_limited_s(r)
    return out


def format_table(rows):
    """Markdown table of metrics rows: list of (algorithm, scenario, metrics dict)."""
    head = ("| alg | scen | S1 rms/max % | S2 rms/max % | ss S1/S2 % | λ_O rms | λ_O min | x_egr rms %-pt | "
            "TV egr/vgt %/s | HF egr/vgt % | sat egr/vgt s | Δ̂ (injected) | delay s | false alarm |")
    lines = [head, "|" + "---|" * 14]
    for alg, scen, m in rows:
        est, dly = [], []
        for act in ("egr", "vgt", "leak"):
            if f"{act}_estimate" in m:
                unit = " kg/s" if act == "leak" else ""
                est.append(f"{act} {m[f'{act}_estimate']:+.3f} ({m[f'{act}_injected']:+.3f}{unit})")
                dly.append(f"{m[f'{act}_delay']:.2f}")
        lines.append(
            f"| {alg} | {scen} | {m['S1_rms']:.2f}/{m['S1_max']:.1f} | {m['S2_rms']:.2f}/{m['S2_max']:.1f} | "
            f"{m['S1_ss']:.2f}/{m['S2_ss']:.2f} | {m['lambda_rms']:.3f} | {m['lambda_min']:.2f} | {m['x_egr_rms']:.2f} | "
            f"{m['TV_u_egr']:.1f}/{m['TV_u_vgt']:.1f} | {m['HF_u_egr']:.2f}/{m['HF_u_vgt']:.2f} | "
            f"{m['sat_u_egr_s']:.1f}/{m['sat_u_vgt_s']:.1f} | {'; '.join(est) or '–'} | {'/'.join(dly) or '–'} | "
            f"{'yes' if m['false_alarm'] else 'no'} |")
    return "\n".join(lines)
