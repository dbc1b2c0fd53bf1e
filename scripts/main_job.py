"""Main job: the two published VGT step tests (Wahlström & Eriksson 2011; docs/plant-model.md#published-vgt-step-tests) and an
open-loop fault-injection run of DieselAirPath.fmu, through fmpy.

Writes <out>/plant_step_tests.png, <out>/plant_step_tests.csv, <out>/plant_fault_run.png and
<out>/plant_fault_run.csv, and prints the published checkpoints (docs/plant-model.md#published-vgt-step-tests) next to the FMU's values.
"""

import argparse
import csv
import pathlib

import matplotlib.pyplot as plt
import numpy as np

from dieselcosim import plant_run

SIGNALS = ["W_c", "p_im", "p_em", "n_t", "W_egr", "W_t", "lambda_O", "x_egr", "u_vgt_act", "T_em", "M_e"]

# Spec §6.1: W_c checkpoints of the step runs [kg/s].
CHECK_T = [1.04, 1.05, 1.10, 1.20, 1.30, 1.50, 2.0, 3.0, 4.0, 6.0]
CHECK_WC = {
    "case 1 (VGT 75 -> 65 %)": [0.2444666, 0.2443300, 0.2417792, 0.2396571, 0.2399634, 0.2410381, 0.2432338, 0.2459295, 0.2472891, 0.2483047],
    "case 2 (VGT 30 -> 25 %)": [0.2345438, 0.2340820, 0.2263323, 0.2184235, 0.2175660, 0.2178131, 0.2185233, 0.2193895, 0.2198260, 0.2201552],
}
CASES = {
    "case 1 (VGT 75 -> 65 %)": (75.0, 65.0),
    "case 2 (VGT 30 -> 25 %)": (30.0, 25.0),
}


def write_csv(path, runs):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        names = [n for n in next(iter(runs.values())) if n != "t"]
        w.writerow(["run", "t"] + names)
        for run, r in runs.items():
            for k in range(len(r["t"])):
                w.writerow([run, f"{r['t'][k]:.4f}"] + [f"{r[n][k]:.10g}" for n in names])


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="out")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    runs = {}
    for name, (before, after) in CASES.items():
        prof = [(0.0, dict(n_e=1500.0, u_delta=110.0, u_egr=80.0, u_vgt=before)), (1.0, dict(u_vgt=after))]
        runs[name] = plant_run(prof, 8.0, SIGNALS)

    print("W_c checkpoints, published vs DieselAirPath.fmu (10 ms communication step, h_max = 1 ms):")
    worst = 0.0
    for name, ref in CHECK_WC.items():
        r = runs[name]
        print(f"  {name}")
        for t, wref in zip(CHECK_T, ref):
            k = int(round(t / 0.01))
            rel = abs(r["W_c"][k] - wref) / abs(wref)
            worst = max(worst, rel)
            print(f"    t = {t:4.2f} s  published {wref:.7f}  FMU {r['W_c'][k]:.7f}  rel. diff {rel:.1e}")
    print(f"  worst relative difference: {worst:.2e}")

    fig, axes = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    for col, (name, r) in enumerate(runs.items()):
        for row, (sig, scale, label) in enumerate([("W_c", 1, "W_c [kg/s]"), ("p_im", 1e-3, "p_im, p_em [kPa]"),
                                                  ("n_t", 1e-3, "n_t [krpm]"), ("u_vgt_act", 1, "u_vgt_act [%]")]):
            ax = axes[row, col]
            ax.plot(r["t"], r[sig] * scale, label=sig)
            if sig == "p_im":
                ax.plot(r["t"], r["p_em"] * scale, label="p_em")
                ax.legend()
            if sig == "W_c":
                ax.plot(CHECK_T, CHECK_WC[name], "o", mfc="none", label="published checkpoints")
                ax.legend()
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
        axes[0, col].set_title(name)
        axes[-1, col].set_xlabel("t [s]")
    fig.suptitle("DieselAirPath.fmu: VGT step tests at n_e = 1500 rpm, u_delta = 110 mg/cycle, u_egr = 80 %\n"
                 "case 1 non-minimum phase W_c (negative DC gain), case 2 overshoot (positive DC gain)")
    fig.tight_layout()
    fig.savefig(out / "plant_step_tests.png", dpi=110)
    write_csv(out / "plant_step_tests.csv", runs)

    # Fault injection, open loop at case-2 inputs: +10 % EGR flow at 2 s, 0.065 kg/s EGR leak
    # at 5 s, -20 % VGT flow at 8 s.
    base = [(0.0, dict(n_e=1500.0, u_delta=110.0, u_egr=80.0, u_vgt=30.0))]
    faults = dict(fault_egr_flow=0.10, fault_egr_flow_time=2.0, fault_egr_leak=0.065, fault_egr_leak_time=5.0,
                  fault_vgt_flow=-0.20, fault_vgt_flow_time=8.0)
    nominal = plant_run(base, 12.0, SIGNALS)
    faulty = plant_run(base, 12.0, SIGNALS, params=faults)
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for ax, (sig, label) in zip(axes.flat, [("W_egr", "W_egr [kg/s]"), ("W_t", "W_t [kg/s]"), ("p_im", "p_im [Pa]"),
                                           ("p_em", "p_em [Pa]"), ("lambda_O", "lambda_O [-]"), ("x_egr", "x_egr [-]")]):
        ax.plot(nominal["t"], nominal[sig], label="no fault")
        ax.plot(faulty["t"], faulty[sig], label="faults")
        for tf in (2.0, 5.0, 8.0):
            ax.axvline(tf, color="gray", lw=0.6, ls="--")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend()
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("Open-loop fault injection (u_egr 80 %, u_vgt 30 %): EGR +10 % flow at 2 s,\n"
                 "EGR leak 0.065 kg/s at 5 s, VGT -20 % flow at 8 s")
    fig.tight_layout()
    fig.savefig(out / "plant_fault_run.png", dpi=110)
    write_csv(out / "plant_fault_run.csv", {"no fault": nominal, "faults": faulty})
    k2 = int(round(2.0 / 0.01))
    print(f"fault run: W_egr ratio at the EGR fault onset {faulty['W_egr'][k2] / nominal['W_egr'][k2]:.6f} (expected 1.1)")
    print(f"wrote {out / 'plant_step_tests.png'}, {out / 'plant_step_tests.csv'}, "
          f"{out / 'plant_fault_run.png'}, {out / 'plant_fault_run.csv'}")


if __name__ == "__main__":
    main()
