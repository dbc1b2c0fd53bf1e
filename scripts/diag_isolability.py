"""Structural isolability analysis of the diagnosis (docs/diagnosis.md#isolability) with the
Fault Diagnosis Toolbox (Frisk, Krysander, Jung, IFAC 2017; PyPI `faultdiagnosistoolbox`).

Offline only, not part of the test command. Run in a venv of its own:
    python3 -m venv .venv-fdt && .venv-fdt/bin/pip install faultdiagnosistoolbox
    .venv-fdt/bin/python scripts/diag_isolability.py

The model is the structure of the plant equations of docs/plant-model.md that the residuals
use (K1-K9, C1-C3, D1, D2, D5, E2-E5, V2-V8) with the sensors p_im, p_em, W_c, omega_t, T_em
and the known n_e, u_delta and commanded positions. Fe, L, Se act on the EGR valve equation
(E5), Fv, Sv on the turbine flow (V7), Bi, Be, Bc on the sensor equations.
"""

import faultdiagnosistoolbox as fdt
import numpy as np

x = ["p_im", "p_em", "W_c", "w_t", "T_em", "W_egr", "W_t", "W_ei", "P_c", "P_tm", "dp_im", "dp_em", "dw_t"]
f = ["Fe", "L", "Se", "Fv", "Sv", "Bi", "Be", "Bc"]
z = ["y_pim", "y_pem", "y_Wc", "y_wt", "y_Tem", "n_e", "u_delta", "u_egr", "u_vgt"]
rels = [
    ["W_c", "w_t", "p_im"],  # K1-K5 compressor map
    ["dp_im", "W_c", "W_egr", "W_ei"],  # D1 intake balance
    ["W_ei", "p_im", "n_e"],  # C1-C2
    ["dp_em", "T_em", "W_ei", "u_delta", "n_e", "W_t", "W_egr"],  # D2 exhaust balance (C3, C4)
    ["dw_t", "w_t", "P_tm", "P_c"],  # D5 turbo power balance
    ["P_c", "W_c", "p_im"],  # K6-K9
    ["P_tm", "W_t", "w_t", "T_em", "p_em"],  # V2-V5, V8
    ["W_egr", "u_egr", "p_im", "p_em", "T_em", "Fe", "L", "Se"],  # E2-E5 with its faults
    ["W_t", "u_vgt", "p_em", "T_em", "Fv", "Sv"],  # V6-V7 with its faults
    ["y_pim", "p_im", "Bi"],
    ["y_pem", "p_em", "Be"],
    ["y_Wc", "W_c", "Bc"],
    ["y_wt", "w_t"],
    ["y_Tem", "T_em"],
    fdt.DiffConstraint("dp_im", "p_im"),
    fdt.DiffConstraint("dp_em", "p_em"),
    fdt.DiffConstraint("dw_t", "w_t"),
]
model = fdt.DiagnosisModel({"type": "VarStruc", "x": x, "f": f, "z": z, "rels": rels}, name="air path")
model.Lint()
im = model.IsolabilityAnalysis()
print("\nStructural single-fault isolability (row fault: 1 where the column fault cannot be told apart):")
print("      " + " ".join(f"{c:>3}" for c in f))
for i, r in enumerate(f):
    print(f"{r:>5} " + " ".join(f"{int(v):>3}" for v in im[i]))
msos = model.MSO()
fsm = model.FSM(msos)
sigs = sorted({"".join("x" if v else "." for v in row) for row in fsm})
print(f"\n{len(msos)} minimal structurally overdetermined sets, {len(sigs)} distinct fault signatures:")
for sg in sigs:
    print("  " + sg)
print("faults: " + " ".join(f))
classes = {}
for i, r in enumerate(f):
    key = tuple(np.nonzero(im[i])[0])
    classes.setdefault(key, []).append(r)
print("\nisolability classes:", [v for v in classes.values()])
