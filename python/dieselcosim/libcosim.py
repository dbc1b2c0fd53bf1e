"""The same closed loop as `cosim.closed_loop(..., ordering="jacobi")`, run by libcosim (the
Open Simulation Platform's co-simulation library, through libcosimpy): both FMUs loaded by
libcosim, connected variable to variable, stepped by its fixed-step algorithm; the drive
profile applied with an override manipulator at the segment starts.

The algorithm is selected through the Integer parameter `algorithm_code`: libcosim's FMI
Library ignores Enumeration variables.
"""

from __future__ import annotations

import numpy as np

from .cosim import ALGORITHMS, DRIVE_PROFILE, PLANT_TO_CTRL, SCENARIOS
from .fmu import FMU_DIR


def closed_loop_libcosim(algorithm="CESTA_L2", scenario="F0", profile=DRIVE_PROFILE, dt=0.01,
                         plant_fmu=None, controller_fmu=None, signals=("W_c", "p_em", "u_egr", "u_vgt",
                                                                       "Delta_hat_egr", "Delta_hat_vgt")):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    plant_fmu = plant_fmu or FMU_DIR / "DieselAirPath.fmu"
    controller_fmu = controller_fmu or FMU_DIR / "AirPathFTC.fmu"
    faults = SCENARIOS[scenario][0]
    ex = CosimExecution.from_step_size(step_size=int(round(dt * 1e9)))
    ci = ex.add_local_slave(CosimLocalSlave(fmu_path=str(controller_fmu), instance_name="controller"))
    pi = ex.add_local_slave(CosimLocalSlave(fmu_path=str(plant_fmu), instance_name="plant"))

    def refs(i):
        return {(v.name.decode() if isinstance(v.name, bytes) else v.name): v.reference for v in ex.slave_variables(i)}

    pr, cr = refs(pi), refs(ci)
    for x in PLANT_TO_CTRL:
        if ex.connect_real_variables(pi, pr[x], ci, cr[x]) != 0:
            raise RuntimeError(f"libcosim refused to connect plant.{x} -> controller.{x}")
    for x in ("u_egr", "u_vgt"):
        if ex.connect_real_variables(ci, cr[x], pi, pr[x]) != 0:
            raise RuntimeError(f"libcosim refused to connect controller.{x} -> plant.{x}")
    _, ne0, ud0 = profile[0]
    ok = True
    for i, r in ((pi, pr), (ci, cr)):
        ok &= ex.real_initial_value(i, r["n_e"], ne0) and ex.real_initial_value(i, r["u_delta"], ud0)
    ok &= ex.integer_initial_value(ci, cr["algorithm_code"], ALGORITHMS.index(algorithm) + 1)
    for name, value in faults.items():
        ok &= ex.real_initial_value(pi, pr[name], value)
    if not ok:
        raise RuntimeError("libcosim refused an initial value")
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)

    where = {s: ((pi, pr[s]) if s in pr and s not in cr else (ci, cr[s])) for s in signals}
    seg_t = np.cumsum([0.0] + [s[0] for s in profile])[:-1]
    n = int(round(sum(s[0] for s in profile) / dt))
    out = {s: np.empty(n) for s in signals}
    times = np.empty(n)
    seg = 1
    for k in range(n):
        t = k * dt
        while seg < len(profile) and seg_t[seg] <= t + 1e-9:
            _, ne, ud = profile[seg]
            for i, r in ((pi, pr), (ci, cr)):
                man.slave_real_values(i, [r["n_e"], r["u_delta"]], [ne, ud])
            seg += 1
        if not ex.step(1):
            raise RuntimeError(f"libcosim step failed at t = {t}")
        times[k] = ex.status().current_time * 1e-9
        for s, (i, ref) in where.items():
            out[s][k] = obs.last_real_values(i, [ref])[0]
    out["t"] = times  # libcosim's time after each step() call
    return out
