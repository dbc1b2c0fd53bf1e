"""Envelope benchmark (issue 9): the full grid on the pure-Rust closed loop
(`cargo run --release -p ftc-design --example envelope`: operating points x plant starts x algorithms,
convergence time, settled u_egr peak-to-peak, false alarms, lambda_O min on the fast cycle) and a
subset through fmpy with the packaged FMUs (fmus/*.fmu).

    python scripts/bench_envelope.py [--skip-rust] [--algorithms CESTA_L2 VGSTA]
"""

import argparse
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from dieselcosim.cosim import FastCycle, closed_loop, metrics  # noqa: E402

OPS = [(1000.0, 50.0), (1500.0, 130.0), (2000.0, 210.0)]
STARTS = [(0.0, 100.0), (20.0, 50.0), (80.0, 20.0)]


def convergence(r, tol_x=0.01, tol_l=0.05):
    bad = (np.abs(r["x_egr"] - r["x_egr_ref"]) > tol_x) | (np.abs(r["lambda_O"] - r["lambda_O_ref"]) > tol_l)
    idx = np.nonzero(bad)[0]
    if len(idx) == 0:
        return 0.0
    return float("inf") if idx[-1] == len(bad) - 1 else float(r["t"][idx[-1] + 1])


def settled_p2p(r, t_from=12.0):
    m = r["t"] >= t_from
    t, u = r["t"][m], r["u_egr"][m]
    res = u - np.polyval(np.polyfit(t, u, 1), t)
    return float(res.max() - res.min())


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--skip-rust", action="store_true")
    ap.add_argument("--algorithms", nargs="*", default=["CESTA_L2", "ISM_ADAPTIVE", "VGSTA"])
    args = ap.parse_args()
    if not args.skip_rust:
        print("## Pure-Rust closed loop, full grid\n")
        subprocess.run(["cargo", "run", "--release", "-q", "-p", "ftc", "--example", "envelope"], cwd=ROOT,
                       check=True)
    print("\n## fmpy with the packaged FMUs (subset: 3 operating points x 3 plant starts, default start "
          "positions; 300 s fast cycle with the smoke limit)\n")
    print("| alg | conv max s | p2p u_egr max % | false alarm s (grid) | fast cycle: λ_O min | fast cycle: false alarm s |")
    print("|---|---|---|---|---|---|")
    cyc = FastCycle(2024, 300.0)
    for alg in args.algorithms:
        conv, p2p, fa = 0.0, 0.0, 0.0
        for n_e, u_d in OPS:
            for st in STARTS:
                r = closed_loop(alg, "F0", profile=[(20.0, n_e, u_d)], plant_start=st)
                conv = max(conv, convergence(r))
                p2p = max(p2p, settled_p2p(r))
                fa += metrics(r)["false_alarm_s"]
        m = metrics(closed_loop(alg, "F0", drive=cyc))
        print(f"| {alg} | {conv:.2f} | {p2p:.2f} | {fa:.2f} | {m['lambda_min']:.3f} | {m['false_alarm_s']:.2f} |")


if __name__ == "__main__":
    main()
