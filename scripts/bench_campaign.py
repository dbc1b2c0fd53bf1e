"""Throughput of `dieselcosim campaign` on a local dask cluster, for issue 12's speed report.
Measured, not asserted.

For a campaign of RUNS closed-loop runs (thesis profile, DURATION s each: 4 algorithms x 5 EGR
flow fault magnitudes x noise seeds), prints
* the single-run rate: the campaign's first runs one after the other in this process, on one
  reused rig (the same code a worker runs);
* for every worker count: the campaign's rate (runs / time from the first submission to the
  last result), its efficiency = rate / (workers x single-run rate), the share of the workers'
  time spent in runs (sum of the runs' own wall_s / (workers x campaign time): the efficiency
  that does not depend on the machine's load staying the same between the measurements), and
  the scheduler overhead per run = (worker threads x campaign time - sum of the runs' own
  wall_s) / runs, i.e. the time a worker is not running a run (dask, pickling, idle);
* the client process's CPU time per run (its share of the CPUs the workers need: the local
  scheduler, the submission loop, the Parquet writes);
* the cost of one empty dask task through the same submission loop (pure scheduler overhead).

    .venv/bin/python scripts/bench_campaign.py --runs 200 --workers 1 2
    .venv/bin/python scripts/bench_campaign.py --memory 200 2000 --workers 2
    .venv/bin/python scripts/bench_campaign.py --ab     # a run in a worker vs in this process
"""

from __future__ import annotations

import argparse
import os
import pathlib
import shutil
import tempfile
import time

from dieselcosim.campaign import load_config, read_results, run_campaign, run_one
from dieselcosim.cosim import ClosedLoopRig

CONFIG = """
duration = {duration}
step = 0.01
[drive]
profile = "thesis"
[axes]
"controller.algorithm" = ["STA", "CESTA_L2", "ISM_ADAPTIVE", "PI"]
"plant.fault_egr_flow" = [-0.2, -0.1, 0.0, 0.1, 0.2]
"plant.fault_egr_flow_time" = [65.0]
"noise.seed" = {seeds}
"""


def _noop(x: int) -> int:
    return x


def empty_task_cost(workers: int, n: int = 500) -> float:
    from distributed import Client, LocalCluster, as_completed

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=40) as cluster, Client(cluster) as client:
        client.submit(_noop, -1).result()
        t0 = time.perf_counter()
        it = iter(range(n))
        ac = as_completed([client.submit(_noop, next(it), pure=False) for _ in range(2 * workers + 2)])
        for f in ac:
            f.result()
            i = next(it, None)
            if i is not None:
                ac.add(client.submit(_noop, i, pure=False))
        return (time.perf_counter() - t0) / n


def memory(counts: list[int], workers: int) -> None:
    """Peak memory of one 180 s run (tracemalloc, in this process) and the resident memory of
    the campaign's client process and of its worker processes over campaigns of `counts` tiny
    runs (2 steps each, so that the count, not the run, dominates): the peak, the growth from
    the first 10 % of the runs to the end (per run), and the peak per run in flight (the client
    submits 2 per worker + 2 at a time)."""
    import tracemalloc

    import psutil

    cfg = load_config(text=CONFIG.format(duration=180.0, seeds=[0]))
    spec = next(cfg.runs())
    with ClosedLoopRig(cfg.plant_fmu, cfg.controller_fmu) as rig:
        run_one(cfg.settings(), spec.values, rig)
        tracemalloc.start()
        run_one(cfg.settings(), spec.values, rig)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    print(f"memory of one 180 s run (Python allocations, peak): {peak / 2**20:.1f} MiB")
    me = psutil.Process()
    for n in counts:
        text = CONFIG.format(duration=0.02, seeds=list(range(-(-n // 20))))
        c = load_config(text=text)
        peaks = {"client": 0, "workers": 0}
        early: dict[str, int] = {}
        last: dict[str, int] = {}
        k10 = max(25, n // 10 // 25 * 25)

        def sample(row: dict, k: list = [0]) -> None:  # noqa: B006 - a counter
            k[0] += 1
            if k[0] % 25 == 0:
                cl = me.memory_info().rss
                kids = 0
                for p in me.children(recursive=True):
                    try:
                        kids += p.memory_info().rss
                    except psutil.Error:  # a process that just ended
                        pass
                peaks["client"] = max(peaks["client"], cl)
                peaks["workers"] = max(peaks["workers"], kids)
                if k[0] == k10:
                    early.update(client=cl, workers=kids, k=k[0])
                last.update(client=cl, workers=kids, k=k[0])

        base = pathlib.Path(tempfile.mkdtemp(prefix="bench-memory-"))
        try:
            s = run_campaign(c, base, workers=workers, progress=False, on_row=sample)
        finally:
            shutil.rmtree(base, ignore_errors=True)
        runs = max(1, last["k"] - early["k"])
        in_flight = 2 * workers + 2
        print(f"campaign of {s.ran} tiny runs on {workers} workers: client process peak RSS "
              f"{peaks['client'] / 2**20:.1f} MiB (growth after the first {early['k']} runs "
              f"{(last['client'] - early['client']) / runs / 1024:.2f} KiB per run), worker processes (all, with "
              f"nannies) peak RSS {peaks['workers'] / 2**20:.1f} MiB (growth "
              f"{(last['workers'] - early['workers']) / runs / 1024:.2f} KiB per run); "
              f"{(peaks['client'] + peaks['workers']) / 2**20 / in_flight:.1f} MiB per run in flight "
              f"({in_flight} in flight)")


def _batch(settings: dict, specs: list, rig: ClosedLoopRig | None = None) -> float:
    """Wall time of `specs` run one after the other on `rig`, or (on a dask worker) on a rig
    kept by the worker."""
    if rig is None:
        from distributed import get_worker

        w = get_worker()
        if not hasattr(w, "_bench_rig"):
            w._bench_rig = ClosedLoopRig(workdir=w.local_directory)
        rig = w._bench_rig
    t0 = time.perf_counter()
    for v in specs:
        run_one(settings, v, rig)
    return time.perf_counter() - t0


def in_worker_vs_in_process(reps: int = 3, n: int = 10) -> None:
    """The same runs in this process and in one dask worker process, alternated (so that both
    see the same machine load): whether a run costs more inside a worker."""
    from distributed import Client, LocalCluster

    cfg = load_config(text=CONFIG.format(duration=20.0, seeds=[0]))
    specs = [r.values for r in cfg.runs()][:n]
    st = cfg.settings()
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
                      silence_logs=40) as c, Client(c) as cl, ClosedLoopRig() as rig:
        cl.submit(_batch, st, specs[:1], pure=False).result()
        _batch(st, specs[:1], rig)
        a = b = 0.0
        for _ in range(reps):
            a += _batch(st, specs, rig)
            b += cl.submit(_batch, st, specs, pure=False).result()
    print(f"{reps} x {len(specs)} runs of 20 s, alternated: in this process {a / reps / len(specs):.3f} s per run, "
          f"in a dask worker {b / reps / len(specs):.3f} s per run (ratio {b / a:.2f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--duration", type=float, default=180.0)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--single", type=int, default=12, help="runs for the single-run rate")
    ap.add_argument("--memory", type=int, nargs="*", metavar="N",
                    help="only the memory check: campaigns of N tiny runs each (e.g. 1000 8000)")
    ap.add_argument("--ab", action="store_true", help="only: the same runs in this process and in a worker")
    args = ap.parse_args()
    if args.memory:
        memory(args.memory, args.workers[-1])
        return
    if args.ab:
        in_worker_vs_in_process()
        return
    seeds = list(range(max(1, -(-args.runs // 20))))
    text = CONFIG.format(duration=args.duration, seeds=seeds)
    cfg = load_config(text=text)
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at the start")

    specs = list(cfg.runs())[: args.single]
    settings = cfg.settings()
    with ClosedLoopRig(cfg.plant_fmu, cfg.controller_fmu) as rig:
        run_one(settings, specs[0].values, rig)  # warm-up
        t0 = time.perf_counter()
        walls = [run_one(settings, s.values, rig)["wall_s"] for s in specs]
        single = len(specs) / (time.perf_counter() - t0)
    print(f"single run ({args.duration:g} s simulated, one reused rig, in-process): {single:.3f} runs/s "
          f"({1 / single:.3f} s per run; runs' own wall_s {sum(walls) / len(walls):.3f} s)")

    base = pathlib.Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    try:
        import psutil

        me = psutil.Process()
        for w in args.workers:
            out = base / f"w{w}"
            c0 = sum(me.cpu_times()[:2])
            s = run_campaign(cfg, out, workers=w, progress=False, limit=args.runs)
            client_cpu = sum(me.cpu_times()[:2]) - c0
            t = read_results(out)
            own = sum(t.column("wall_s").to_pylist())
            overhead = (s.workers * s.run_wall_s - own) / s.ran
            print(f"workers {w}: {s.ran} runs ({s.failed} failed) in {s.run_wall_s:.1f} s = {s.rate:.3f} runs/s, "
                  f"efficiency {s.rate / (w * single):.2f} of {w} x single-run rate; "
                  f"worker time in runs {own / (s.workers * s.run_wall_s):.3f} (runs' own wall_s "
                  f"{own / s.ran:.3f} s), non-run time per run and worker {overhead * 1e3:.0f} ms; "
                  f"{s.wall_s:.1f} s with the cluster's start and stop; client process CPU (scheduler, "
                  f"results, with the cluster's start) {client_cpu / s.ran * 1e3:.1f} ms per run; "
                  f"load average {os.getloadavg()[0]:.2f}")
        for w in args.workers:
            print(f"empty dask task through the same loop, {w} workers: {empty_task_cost(w) * 1e3:.2f} ms per task")
    finally:
        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    main()
