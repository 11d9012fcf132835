"""The controller's estimator integration (semantics section 4): error-controlled to estimatorTolerance,
stable for any epsilon > 0 and any h, converging to the exact ODE solution as the tolerance
shrinks.  Yardstick: reference.py (LSODA at rtol 1e-12, cross-checked against Radau: they
agree to ~1e-12 in every case below)."""

from __future__ import annotations

import numpy as np
import pytest

from etsmc_tools import master as M
from etsmc_tools import reference as R
from etsmc_tools.examples import example_params


def _open_loop(etsmc_fmu, cp, h, nsteps):
    t = h * np.arange(nsteps + 1)
    X = np.column_stack([np.cos(t), -np.sin(t)])
    Y = X @ np.array(cp["C"])
    ref = R.run_controller_open_loop(cp, t, X, Y)
    with M.Slave(etsmc_fmu) as s:
        s.setup(0.0)
        s.set_params(cp)
        s.enter_init()
        s.set({"x[1]": X[0, 0], "x[2]": X[0, 1], "y": Y[0]})
        s.exit_init()
        out = [s.get("yhat")]
        for i in range(nsteps):
            s.set({"x[1]": X[i, 0], "x[2]": X[i, 1], "y": Y[i]})
            s.do_step(t[i], h)
            out.append(s.get("yhat"))
    return np.array(out), ref["yhat"]


@pytest.mark.parametrize("eps, h, tol", [
    (0.5, 1e-3, 1e-10), (0.5, 0.1, 1e-8), (1e-3, 0.1, 1e-8), (1e-3, 0.1, 1e-10),
    (1e-6, 1e-3, 1e-10), (1e-6, 0.1, 1e-8), (1e-6, 0.1, 1e-10),
    (1e-9, 1e-3, 1e-10), (1e-9, 1e-2, 1e-10),
    (1e-9, 0.1, 1e-10), (1e-9, 0.1, 1e-8),
])
def test_estimator_error_controlled(etsmc_fmu, eps, h, tol):
    """Standalone controller (periodic: an event every step), inputs x = [cos t, -sin t],
    y = C x held over each step; yhat within 100 x estimatorTolerance of the converged
    solution after 5 steps (the tolerance is local; the estimator contracts, so a handful
    of local errors is the most that can pile up)."""
    cp, _, _, _ = example_params("va", "periodic", {"epsilon": eps, "estimatorTolerance": tol})
    f, r = _open_loop(etsmc_fmu, cp, h, 5)
    assert np.all(np.isfinite(f))
    d = np.abs(f - r).max()
    assert d <= 100 * tol, f"max |yhat - converged| = {d:.3g} > 100 x estimatorTolerance = {100 * tol:.3g}"


def test_estimator_converges_as_tolerance_shrinks(etsmc_fmu, plant_fmu, ref_run):
    """V-A (2 s, estimateSampling): the FMU's yhat approaches the reference as the tolerance
    shrinks (measured with the build of 2026-12-13 03:55: 7.4e-9, 6.9e-9, 8.5e-10 for 1e-8,
    1e-10, 1e-12; an earlier build gave 3.9e-7, 1.6e-9, 1.0e-11)."""
    ref = ref_run("va", "estimateSampling", "derivative", T=2.0)
    errs = []
    for tol in (1e-8, 1e-10, 1e-12):
        f = M.run_coupled("va", "estimateSampling", T=2.0, overrides={"estimatorTolerance": tol},
                          ctrl_path=etsmc_fmu, plant_path=plant_fmu)
        assert f["eventCount"][-1] == ref["eventCount"][-1]
        errs.append(np.abs(f["yhat"] - ref["yhat"]).max())
    assert errs[0] > errs[1] > errs[2], errs
    assert errs[1] <= 1000 * 1e-10 and errs[2] <= 1000 * 1e-12, errs


@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10, 1e-12])
def test_local_error_within_tolerance(etsmc_fmu, plant_fmu, ref_run, tol):
    """V-A (2 s, estimateSampling): the per-step change of yhat_fmu - yhat_ref (the local
    error: the estimator's error propagation over one 1 ms step is ~1 - 3.1 h) stays below
    10 x estimatorTolerance.  reference.py's own per-step error here is ~1e-14 (LSODA against
    DOP853 at rtol 1e-13)."""
    ref = ref_run("va", "estimateSampling", "derivative", T=2.0)
    f = M.run_coupled("va", "estimateSampling", T=2.0, overrides={"estimatorTolerance": tol},
                      ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    assert semantics_events_equal(ref, f)
    inc = np.abs(np.diff(f["yhat"] - ref["yhat"]))
    j = int(np.argmax(inc))
    assert inc[j] <= 10 * tol, f"local error {inc[j]:.3g} at t={ref['t'][j]:.3f} > 10 x {tol:g}"


def semantics_events_equal(a, b):
    return a["event_times"].size == b["event_times"].size and np.allclose(a["event_times"], b["event_times"],
                                                                          rtol=0, atol=1e-9)
