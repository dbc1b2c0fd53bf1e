"""Issue 9 through fmpy with the packaged FMUs: the seeded fast cycle (steps and ramps every
1-3 s over the envelope) with the smoke limit applied by the co-simulation module, a few plant
starts away from the set-point, and the smoke-limit output documented in the FMU."""

import numpy as np
import pytest
from fmpy import read_model_description

from dieselcosim.cosim import FastCycle, closed_loop, metrics


def test_fast_cycle_is_seeded_and_covers_steps_and_ramps():
    a, b = FastCycle(7, 120.0), FastCycle(7, 120.0)
    assert a.segments == b.segments
    assert FastCycle(8, 120.0).segments != a.segments
    seg = a.segments[1:]
    lengths = np.diff([s[0] for s in seg])
    assert np.all((lengths >= 1.0) & (lengths < 3.0))
    ramps = sum(s[3] > 0 for s in seg)
    assert 0.3 < ramps / len(seg) < 0.7
    for t in np.linspace(0, 120, 500):
        n, d = a.at(t)
        assert 1000.0 <= n <= 2000.0 and 50.0 <= d <= 210.0 or t < 5.0


def test_smoke_limit_documented(ctrl_fmu):
    v = {x.name: x for x in read_model_description(str(ctrl_fmu)).modelVariables}
    assert v["u_delta_max"].causality == "output" and v["u_delta_max"].unit == "mg/cycle"
    assert v["lambda_min"].causality == "parameter" and float(v["lambda_min"].start) == 1.2


@pytest.mark.parametrize("alg", ["CESTA_L2", "ISM_ADAPTIVE", "VGSTA"])
def test_fast_cycle_with_smoke_limit(alg, plant_fmu, ctrl_fmu):
    cyc = FastCycle(2024, 120.0)
    r = closed_loop(alg, "F0", drive=cyc, plant_fmu=plant_fmu, controller_fmu=ctrl_fmu)
    m = metrics(r)
    assert m["finite"]
    assert m["lambda_min"] >= 1.2 - 1e-3, m["lambda_min"]
    assert m["false_alarm_s"] == 0.0
    assert m["fuel_limited_s"] > 0.0  # the cycle does reach the limit
    # Without the limit the same cycle smokes (λ_O well below 1.2): the test can fail.
    r0 = closed_loop(alg, "F0", drive=cyc, plant_fmu=plant_fmu, controller_fmu=ctrl_fmu, smoke_limit=False)
    assert metrics(r0)["lambda_min"] < 1.1


@pytest.mark.parametrize("start", [(0.0, 100.0), (80.0, 20.0)])
def test_convergence_from_a_far_plant_start(start, plant_fmu, ctrl_fmu):
    """Plant started at the steady state of `start`, controller at its default start positions
    (not bumpless): x_egr within 0.01 and λ_O within 0.05 of the set-point within 5 s."""
    profile = [(12.0, 1500.0, 130.0)]
    r = closed_loop("CESTA_L2", "F0", profile=profile, plant_fmu=plant_fmu, controller_fmu=ctrl_fmu,
                    plant_start=start)
    t = r["t"]
    bad = (np.abs(r["x_egr"] - r["x_egr_ref"]) > 0.01) | (np.abs(r["lambda_O"] - r["lambda_O_ref"]) > 0.05)
    last_bad = t[np.nonzero(bad)[0][-1]] if bad.any() else 0.0
    assert last_bad <= 5.0, last_bad


def test_fast_cycle_is_the_rust_cycle():
    """The golden values of crates/ftc-design/tests/fast_cycle_golden.rs (ftc_design::sim::FastCycle), bit for
    bit, through the class and through the registry's `fast` profile."""
    from dieselcosim import get_profile

    c = FastCycle(2024, 300.0)
    assert len(c.segments) == 146
    assert c.segments[1] == (5.0, (1500.0, 120.0), (1070.0, 145.0), 1.9166675642649322)
    assert c.segments[145] == (298.66226249217823, (1080.0, 109.0), (1440.0, 171.0), 0.0)
    assert c.at(6.0) == (1275.6522789778046, 133.04347215245323)
    assert c.at(123.456) == (1088.21648278983, 92.26711100981962)
    ne, ud = get_profile("fast", 2024, 300.0).sample(0.01, 30000)
    assert (ne[600], ud[600]) == c.at(6.0)
    assert list(get_profile("fast", 2024, 300.0).steps) == list(c.starts()[1:])
