"""The variable-step co-simulation master of etsmc_tools.variable_step (error control on the
plant's outputs, u held) over the Co-Simulation FMUs: without a dwell the controller fires
at the ever closer communication points the error control asks for; the dwell tauMin bounds
the count at T / tauMin + 1 (semantics section 10).  Section V-A, estimate sampling, 0.3 s."""

from __future__ import annotations

import numpy as np
import pytest

from etsmc_tools.variable_step import run_variable_step

T = 0.3


@pytest.fixture(scope="module")
def runs(etsmc_fmu, plant_fmu):
    return {tau: run_variable_step("va", "estimateSampling", T=T, overrides={"tauMin": tau},
                                   rtol=1e-6, atol=1e-8, ctrl_path=etsmc_fmu, plant_path=plant_fmu)
            for tau in (0.0, 1e-3)}


def test_error_control_shrinks_the_step(runs):
    for r in runs.values():
        h = np.diff(r["t"])
        assert r["t"][-1] == pytest.approx(T, abs=1e-12)
        assert h.min() < 1e-5 and np.median(h) < 1e-4 and h.max() > 2 * h.min(), (h.min(), h.max())
        assert r["meta"]["rejected"] > 0


def test_tau_min_bounds_the_count(runs):
    bound = int(np.floor(T / 1e-3)) + 1
    r = runs[1e-3]
    et = r["event_times"]
    assert et[0] == 0.0
    assert et.size <= bound
    assert np.diff(et).min() >= 1e-3 * (1 - 1e-9)
    # counts agree with the controller's own eventCount
    assert et.size == r["eventCount"][-1]


def test_without_dwell_the_count_passes_the_bound(runs):
    r0, r1 = runs[0.0], runs[1e-3]
    bound = int(np.floor(T / 1e-3)) + 1
    assert r0["event_times"].size > bound, r0["event_times"].size
    assert r0["event_times"].size > 2 * r1["event_times"].size
    assert np.diff(r0["event_times"]).min() < 1e-4
