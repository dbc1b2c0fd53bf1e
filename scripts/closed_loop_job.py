"""Closed-loop part of the main job: every algorithm of AirPathFTC.fmu on the thesis scenarios
F0-F4 (docs/controller.md#evaluation-scenarios) with DieselAirPath.fmu, under fmpy co-simulation at 10 ms.

Writes <out>/closed_loop_metrics.md and .csv (the metrics of docs/controller.md#evaluation-metrics, algorithm x scenario),
<out>/closed_loop_<scenario>.png (thesis-style figures: W_c and p_em against their set-points,
u_egr and u_vgt, fault estimates against the injected faults) and
<out>/closed_loop_<scenario>_<algorithm>.csv for the figure's algorithms, and
<out>/ClosedLoop_F1.ssp, an SSP package of the closed loop, <out>/fast_cycle_metrics.md:
every algorithm on 300 s of the seeded fast transient cycle (dieselcosim.cosim.FastCycle) with
the smoke limit applied (lambda_O min, false-alarm seconds, seconds with the fuel limited, TV),
and lambda_O min without the limit, and <out>/whtc_metrics.md: the same table over the whole
1800 s WHTC (dieselcosim.whtc: the regulation's schedule mapped to this engine through the
plant's torque) for CESTA_L2 and ISM_ADAPTIVE (one 1800 s run costs about ten 180 s runs, so
the WHTC's part is kept to two algorithms with the limit on: measured 20 s at a load average of
4.5 and 29 s at 8.5 on the shared 2-CPU machine, ~8 s expected idle at 0.4 s per 180 s run;
--whtc-algorithms changes them, an empty list skips it).
"""

import argparse
import csv
import pathlib
import time

import matplotlib.pyplot as plt
import numpy as np

from dieselcosim.cosim import ALGORITHMS, SCENARIOS, FastCycle, closed_loop, format_table, metrics
from dieselcosim.profiles import get_profile
from dieselcosim.ssp import write_ssp

FIG_ALGS = ["STA", "CESTA_L2", "ISM_ADAPTIVE"]
#: Run over the WHTC by default: the thesis's main scheme and the adaptive one (two of issue 9's
#: target algorithms; one 1800 s run costs 4-10 s, so that the WHTC's part stays within ~20 s).
WHTC_ALGS = ["CESTA_L2", "ISM_ADAPTIVE"]


def figure(runs, scen, path):
    fig, axes = plt.subplots(4, 2, figsize=(13, 12), sharex=True)
    for alg in FIG_ALGS:
        r = runs[alg]
        t = r["t"]
        axes[0, 0].plot(t, r["W_c"], lw=0.8, label=alg)
        axes[0, 1].plot(t, r["p_em"] * 1e-5, lw=0.8, label=alg)
        axes[1, 0].plot(t, r["lambda_O"], lw=0.8, label=alg)
        axes[1, 1].plot(t, r["x_egr"], lw=0.8, label=alg)
        axes[2, 0].plot(t, r["u_egr"], lw=0.8, label=alg)
        axes[2, 1].plot(t, r["u_vgt"], lw=0.8, label=alg)
        axes[3, 0].plot(t, r["Delta_hat_egr"], lw=0.8, label=alg)
        axes[3, 1].plot(t, r["Delta_hat_vgt"], lw=0.8, label=alg)
        if alg == FIG_ALGS[-1]:
            axes[3, 0].plot(t, r["leak_hat_egr"] / 0.065, lw=0.8, ls=":", label=f"{alg} leak_hat/0.065")
    r = runs[FIG_ALGS[0]]
    axes[0, 0].plot(r["t"], r["W_c_ref"], "k--", lw=0.8, label="W_c_ref")
    axes[0, 1].plot(r["t"], r["p_em_ref"] * 1e-5, "k--", lw=0.8, label="p_em_ref")
    axes[1, 0].plot(r["t"], r["lambda_O_ref"], "k--", lw=0.8, label="lambda_O_ref")
    axes[1, 1].plot(r["t"], r["x_egr_ref"], "k--", lw=0.8, label="x_egr_ref")
    inj = {"egr": np.zeros_like(r["t"]), "vgt": np.zeros_like(r["t"])}
    for act, onset, value in SCENARIOS[scen][1]:
        if act in inj:
            inj[act][r["t"] >= onset] = value
        else:
            axes[3, 0].plot(r["t"], np.where(r["t"] >= onset, 1.0, 0.0), "r:", lw=0.8, label="leak (scaled)")
    axes[3, 0].plot(r["t"], inj["egr"], "k--", lw=0.8, label="injected")
    axes[3, 1].plot(r["t"], inj["vgt"], "k--", lw=0.8, label="injected")
    labels = ["W_c [kg/s]", "p_em [bar]", "lambda_O [-]", "x_egr [-]", "u_egr [%]", "u_vgt [%]",
              "Delta_hat_egr [-]", "Delta_hat_vgt [-]"]
    for ax, lab in zip(axes.flat, labels):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"Closed loop AirPathFTC + DieselAirPath, scenario {scen}, Ts = 10 ms")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_run_csv(path, r):
    names = ["W_c", "W_c_ref", "p_em", "p_em_ref", "lambda_O", "lambda_O_ref", "x_egr", "x_egr_ref", "u_egr", "u_vgt",
             "Delta_hat_egr", "Delta_hat_vgt", "leak_hat_egr", "fault_egr", "fault_vgt", "fault_leak", "sat_egr",
             "sat_vgt", "n_e", "u_delta"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t"] + names)
        for k in range(0, len(r["t"]), 5):
            w.writerow([f"{r['t'][k]:.2f}"] + [f"{float(r[n][k]):.8g}" for n in names])


def fast_cycle_table(algorithms):
    cyc = FastCycle(2024, 300.0)
    lines = ["| alg | λ_O min (limit on) | λ_O min (limit off) | false alarm s | fuel limited s | TV egr/vgt %/s |",
             "|---|---|---|---|---|---|"]
    for alg in algorithms:
        m = metrics(closed_loop(alg, "F0", drive=cyc))
        m0 = metrics(closed_loop(alg, "F0", drive=cyc, smoke_limit=False))
        lines.append(f"| {alg} | {m['lambda_min']:.3f} | {m0['lambda_min']:.3f} | {m['false_alarm_s']:.2f} | "
                     f"{m['fuel_limited_s']:.1f} | {m['TV_u_egr']:.1f}/{m['TV_u_vgt']:.1f} |")
    return "\n".join(lines)


def whtc_table(algorithms):
    """The WHTC (1800 s) with the smoke limit on, for `algorithms`; (table, wall time [s])."""
    t0 = time.perf_counter()
    prof = get_profile("whtc")  # builds (or reads the cached) torque map of the plant FMU
    lines = ["| alg | λ_O min | x_egr rms %-pt | λ_O rms | false alarm s | fuel limited s | TV egr/vgt %/s |",
             "|---|---|---|---|---|---|---|"]
    for alg in algorithms:
        m = metrics(closed_loop(alg, "F0", profile=prof))
        lines.append(f"| {alg} | {m['lambda_min']:.3f} | {m['x_egr_rms']:.2f} | {m['lambda_rms']:.3f} | "
                     f"{m['false_alarm_s']:.2f} | {m['fuel_limited_s']:.1f} | "
                     f"{m['TV_u_egr']:.1f}/{m['TV_u_vgt']:.1f} |")
    return "\n".join(lines), time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="out")
    ap.add_argument("--algorithms", nargs="*", default=ALGORITHMS)
    ap.add_argument("--whtc-algorithms", nargs="*", default=WHTC_ALGS,
                    help=f"algorithms run over the WHTC (default {' '.join(WHTC_ALGS)}; none: skip it)")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    t0 = time.perf_counter()
    for scen in SCENARIOS:
        runs = {}
        for alg in args.algorithms:
            r = closed_loop(alg, scen)
            runs[alg] = r
            rows.append((alg, scen, metrics(r)))
        if all(a in runs for a in FIG_ALGS):
            figure(runs, scen, out / f"closed_loop_{scen}.png")
            for alg in FIG_ALGS:
                write_run_csv(out / f"closed_loop_{scen}_{alg}.csv", runs[alg])
    wall = time.perf_counter() - t0
    rows.sort(key=lambda x: (args.algorithms.index(x[0]), x[1]))
    table = format_table(rows)
    (out / "closed_loop_metrics.md").write_text(
        f"# Closed-loop metrics (fmpy co-simulation, Ts = 10 ms, 180 s profile)\n\n{table}\n")
    with open(out / "closed_loop_metrics.csv", "w", newline="") as fh:
        keys = sorted({k for _, _, m in rows for k in m})
        w = csv.writer(fh)
        w.writerow(["algorithm", "scenario"] + keys)
        for alg, scen, m in rows:
            w.writerow([alg, scen] + [m.get(k, "") for k in keys])
    ssp = write_ssp(out / "ClosedLoop_F1.ssp", "F1", stop_time=180.0)
    print(table)
    fast = fast_cycle_table(args.algorithms)
    (out / "fast_cycle_metrics.md").write_text(
        "# Fast transient cycle (seed 2024, 300 s, fmpy, Ts = 10 ms, smoke limit lambda_min = 1.2)\n\n" + fast + "\n")
    print(fast)
    if args.whtc_algorithms:
        table, wall_whtc = whtc_table(args.whtc_algorithms)
        (out / "whtc_metrics.md").write_text(
            "# WHTC (UN R49 / GTR 4 schedule mapped to 1000-2000 rpm and to fuel through the plant's torque; "
            f"1800 s, fmpy, Ts = 10 ms, smoke limit on)\n\n{table}\n\n{len(args.whtc_algorithms)} runs of 1800 s "
            f"in {wall_whtc:.1f} s wall\n")
        print(table)
        print(f"WHTC: {len(args.whtc_algorithms)} runs of 1800 s in {wall_whtc:.1f} s wall")
    print(f"wrote {ssp} (SSP 1.0 of the closed loop, scenario F1 at 1500 rpm / 120 mg: run it with fmpy.ssp or libcosim)")
    print(f"{len(rows)} closed-loop runs of 180 s in {wall:.1f} s wall "
          f"({wall / len(rows):.2f} s per run); wrote {out}/closed_loop_*")


if __name__ == "__main__":
    main()
