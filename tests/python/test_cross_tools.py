"""Both FMUs in an independent importer: the closed loop run by libcosim (Open Simulation
Platform) agrees with the fmpy run of the same scenario with the same (Jacobi) ordering."""

import numpy as np
import pytest

from dieselcosim.cosim import closed_loop
from dieselcosim.libcosim import closed_loop_libcosim


@pytest.mark.parametrize("alg,scen", [("CESTA_L2", "F1"), ("ISM_ADAPTIVE", "F2")])
def test_libcosim_closed_loop_matches_fmpy(plant_fmu, ctrl_fmu, alg, scen):
    lc = closed_loop_libcosim(alg, scen)
    n = len(lc["W_c"])

    def error(run, shift):
        return max(np.max(np.abs(lc[s] - run[s][shift:shift + n]) / np.abs(run[s][shift:shift + n]))
                   for s in ("W_c", "p_em"))

    fm = closed_loop(alg, scen, ordering="jacobi")
    # libcosim's last-value observer is read after each step(); which fmpy sample that is (k or
    # k + 1) is the observer's convention, so both alignments are tried — the trajectories must
    # then agree to 1e-6 over the whole 180 s.
    shift = min((0, 1), key=lambda s: error(fm, s))
    assert error(fm, shift) < 1e-6
    assert np.max(np.abs(lc["u_egr"] - fm["u_egr"][shift:shift + n])) < 1e-4
    assert np.max(np.abs(lc["Delta_hat_egr"] - fm["Delta_hat_egr"][shift:shift + n])) < 1e-5
    # The algorithm was really selected through algorithm_code: the other one differs.
    other = closed_loop("ISM_ADAPTIVE" if alg == "CESTA_L2" else "CESTA_L2", scen, ordering="jacobi")
    assert min(error(other, 0), error(other, 1)) > 1e-3


def test_jacobi_and_gauss_seidel_orderings_both_track(plant_fmu, ctrl_fmu):
    from dieselcosim.cosim import metrics
    for ordering in ("gauss-seidel", "jacobi"):
        m = metrics(closed_loop("CESTA_L2", "F1", ordering=ordering))
        assert m["S1_rms"] < 2.0 and m["S2_rms"] < 1.5, (ordering, m)
        assert abs(m["egr_estimate"] - 0.10) < 0.02, (ordering, m)
