"""The `dieselcosim` command: `run` (one closed-loop run), `campaign` (a fault campaign on
dask.distributed) and `report` (figures and a Markdown report of a campaign's results)."""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys
import tomllib
from typing import Any, Sequence

from . import __version__
from .cosim import ALGORITHMS, SCENARIOS

EXAMPLE = """example config (TOML):

  duration = 60.0
  step = 0.01
  [drive]
  n_e = 1500.0
  u_delta = 120.0
  # profile = "whtc"     # instead of n_e, u_delta: thesis, fast (seed = N), whtc or a CSV file
  # smoke_limit = false  # the driver's fuel unchanged (default true: limited to u_delta_max)
  [axes]
  "controller.algorithm" = ["CESTA_L2", "PI"]
  "plant.fault_egr_flow" = [-0.2, 0.1]
  "plant.fault_egr_flow_time" = [20.0]
  "drive.n_e" = [1200.0, 1800.0]
  "noise.seed" = [1, 2]
"""


def _parse_set(items: Sequence[str]) -> dict[str, Any]:
    out = {}
    for it in items:
        key, sep, val = it.partition("=")
        if not sep:
            raise SystemExit(f"error: --set {it!r}: expected KEY=VALUE, e.g. plant.fault_egr_flow=0.1")
        try:
            out[key.strip()] = tomllib.loads(f"v = {val.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            out[key.strip()] = val.strip()  # a bare word, e.g. an Enumeration item
    return out


def _print_metrics(m: dict[str, Any]) -> None:
    w = max(map(len, m))
    for k, v in m.items():
        print(f"  {k:<{w}}  {v:.6g}" if isinstance(v, float) else f"  {k:<{w}}  {v}")


def cmd_run(a: argparse.Namespace) -> int:
    from .campaign import ConfigError, load_config, run_arguments
    from .cosim import ClosedLoopRig, run_metrics
    from .plots import plot_run, write_run_csv
    from .profiles import get_profile
    from .progress import Progress

    if (a.n_e is None) != (a.u_delta is None):
        raise SystemExit("error: give both --n-e and --u-delta for a constant operating point")
    values: dict[str, Any] = {k: v for k, v in SCENARIOS[a.scenario][0].items()}
    values = {f"plant.{k}": v for k, v in values.items()}
    values.update(_parse_set(a.set))
    values["controller.algorithm"] = a.algorithm
    if a.noise_seed is not None:
        values["noise.seed"] = a.noise_seed
    if a.n_e is not None:
        drive: dict[str, Any] = {"n_e": a.n_e, "u_delta": a.u_delta}
        duration = a.duration if a.duration is not None else 60.0
    else:
        drive = {"profile": a.profile, "seed": a.seed}
        try:
            duration = a.duration if a.duration is not None else get_profile(a.profile, a.seed).duration
        except (ValueError, RuntimeError) as e:
            raise ConfigError(f"--profile: {e}") from None
    drive["smoke_limit"] = a.smoke_limit
    cfg = load_config(data={"duration": duration, "step": a.step, "drive": drive,
                            "axes": {k: [v] for k, v in values.items()}})
    spec = next(cfg.runs())
    alg, kw = run_arguments(cfg.settings(), spec.values)
    kw["scenario"] = a.scenario
    n = int(round(duration / a.step))
    bar = Progress(n, f"run {alg} {a.scenario}", unit="steps", enabled=not a.no_progress)
    done = [0]

    def tick(k: int, total: int) -> None:
        bar.update(k - done[0])
        done[0] = k

    with ClosedLoopRig(cfg.plant_fmu, cfg.controller_fmu) as rig:
        r = rig.run(alg, progress=tick, **kw)
    bar.close()
    m: dict[str, Any] = {**run_metrics(r), "wall_s": r["wall_s"]}
    out = pathlib.Path(a.out or f"out/run_{alg}_{a.scenario}")
    out.mkdir(parents=True, exist_ok=True)
    write_run_csv(out / "run.csv", r)
    plot_run(r, out / "run.png")
    meta: dict[str, Any] = {"run_id": spec.run_id, "values": spec.values, "settings": dict(cfg.settings()),
            "metrics": {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in m.items()}}
    meta["settings"]["drive"] = {k: v for k, v in meta["settings"]["drive"].items() if k != "points"}
    (out / "metrics.json").write_text(json.dumps(meta, indent=1))
    print(f"{alg}, scenario {a.scenario}, profile {r['profile']}, {duration:g} s at {a.step * 1e3:g} ms, smoke limit "
          f"{'on' if r['smoke_limit'] else 'off'} ({r['wall_s']:.2f} s wall), run_id {spec.run_id}:")
    _print_metrics(m)
    print(f"wrote {out / 'run.csv'}, {out / 'run.png'}, {out / 'metrics.json'}")
    return 0


def cmd_campaign(a: argparse.Namespace) -> int:
    from .campaign import load_config, run_campaign, results_dir

    cfg = load_config(a.config)
    print(f"campaign {a.config}: {cfg.n_runs} runs ({' x '.join(f'{len(v)} {k}' for k, v in cfg.axes.items())}), "
          f"{cfg.duration:g} s each at {cfg.step * 1e3:g} ms", flush=True)
    s = run_campaign(cfg, a.out, workers=a.workers, scheduler=a.scheduler, progress=not a.no_progress,
                     retry_failed=a.retry_failed)
    print(f"{s.ran} runs done ({s.failed} failed), {s.skipped} already in {results_dir(a.out)}; "
          f"{s.rate:.2f} runs/s on {s.workers} worker threads ({s.run_wall_s:.1f} s running, "
          f"{s.wall_s:.1f} s with the cluster's start and stop)")
    return 1 if s.failed and a.strict else 0


def cmd_report(a: argparse.Namespace) -> int:
    from .report import write_report

    p = write_report(a.dir, progress=not a.no_progress)
    print(f"wrote {p} and {p.parent / 'report'}/*.png")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="dieselcosim", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    ap.add_argument("--fmu-dir", help="directory of DieselAirPath.fmu and AirPathFTC.fmu "
                                      "(default: $DIESELCOSIM_FMU_DIR, the source tree's fmus/, ./fmus)")
    sub = ap.add_subparsers(dest="cmd", required=True)

    r = sub.add_parser("run", help="one closed-loop run: CSV, figure, metrics")
    r.add_argument("--algorithm", default="CESTA_L2", choices=ALGORITHMS)
    r.add_argument("--scenario", default="F0", choices=list(SCENARIOS), help="thesis fault scenario (default F0)")
    r.add_argument("--profile", default="thesis", help="drive profile: thesis, fast, whtc, a registered name, or a "
                                                      "CSV file time,n_e,u_delta (default thesis)")
    r.add_argument("--seed", type=int, default=0, help="seed of a seeded profile (fast)")
    r.add_argument("--n-e", type=float, help="constant engine speed [rpm] instead of a profile (with --u-delta)")
    r.add_argument("--u-delta", type=float, help="constant fuel [mg/cycle] instead of a profile (with --n-e)")
    r.add_argument("--duration", type=float, help="simulated time [s] (default: the profile's, 60 s if constant)")
    r.add_argument("--step", type=float, default=0.01, help="communication step [s] (default 0.01)")
    r.add_argument("--noise-seed", type=int, help="add seeded sensor noise on p_im, p_em, W_c")
    r.add_argument("--smoke-limit", action=argparse.BooleanOptionalAction, default=True,
                   help="apply min(driver fuel, the controller's u_delta_max) to the plant (default; "
                        "--no-smoke-limit: the driver's fuel unchanged)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="an FMU parameter, e.g. plant.fault_egr_leak=0.05 or controller.eps_bl=0.03 (repeatable; "
                        "overrides the scenario's)")
    r.add_argument("--out", help="output directory (default out/run_<algorithm>_<scenario>)")
    r.add_argument("--no-progress", action="store_true")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("campaign", help="a fault campaign (the product of a TOML config's axes) on dask",
                       epilog=EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("config", help="campaign config (TOML)")
    c.add_argument("--out", required=True, help="output directory (results.parquet/, campaign.json); rerun to resume")
    g = c.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="local cluster of N worker processes (default: CPU count)")
    g.add_argument("--scheduler", help="address of a running dask scheduler, e.g. tcp://10.0.0.5:8786")
    c.add_argument("--retry-failed", action="store_true", help="rerun the runs recorded with an error")
    c.add_argument("--strict", action="store_true", help="exit with status 1 when a run failed")
    c.add_argument("--no-progress", action="store_true")
    c.set_defaults(func=cmd_campaign)

    p = sub.add_parser("report", help="heat maps and a Markdown report of a campaign's results")
    p.add_argument("dir", help="the campaign's output directory")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_report)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    from .campaign import CampaignError, ConfigError

    a = parser().parse_args(argv)
    if a.fmu_dir:
        os.environ["DIESELCOSIM_FMU_DIR"] = str(pathlib.Path(a.fmu_dir).resolve())
    os.environ.setdefault("MPLBACKEND", "Agg")
    if getattr(a, "workers", None) is not None and a.workers < 1:
        print("error: --workers must be >= 1", file=sys.stderr)
        return 2
    try:
        return a.func(a)
    except ConfigError as e:
        print(f"error: bad config: {e}", file=sys.stderr)
        return 2
    except (CampaignError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; the finished runs are kept (rerun the same command to resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
