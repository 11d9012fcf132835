"""The controller's estimator integration (SPEC 4): error-controlled to estimatorTolerance,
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


STIFF_DEFECT = pytest.mark.xfail(strict=True, reason=(
    "FMU defect (reported): with epsilon = 1e-9 (CB rho/eps = 1.5e9 /s) and h = 0.1 s the "
    "estimator's error control fails: yhat deviates from the converged solution by 1.6e-4 "
    "(estimatorTolerance 1e-10) and 1.5e-2 (1e-8) within 5 steps; remove when fixed"))


@pytest.mark.parametrize("eps, h, tol", [
    (0.5, 1e-3, 1e-10), (0.5, 0.1, 1e-8), (1e-3, 0.1, 1e-8), (1e-3, 0.1, 1e-10),
    (1e-6, 1e-3, 1e-10), (1e-6, 0.1, 1e-8), (1e-6, 0.1, 1e-10),
    (1e-9, 1e-3, 1e-10), (1e-9, 1e-2, 1e-10),
    pytest.param(1e-9, 0.1, 1e-10, marks=STIFF_DEFECT),
    pytest.param(1e-9, 0.1, 1e-8, marks=STIFF_DEFECT),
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
    shrinks (measured: 3.9e-7, 1.6e-9, 1.0e-11, 7.6e-13 for 1e-8 ... 1e-14)."""
    ref = ref_run("va", "estimateSampling", "derivative", T=2.0)
    errs = []
    for tol in (1e-8, 1e-10, 1e-12):
        f = M.run_coupled("va", "estimateSampling", T=2.0, overrides={"estimatorTolerance": tol},
                          ctrl_path=etsmc_fmu, plant_path=plant_fmu)
        assert f["eventCount"][-1] == ref["eventCount"][-1]
        errs.append(np.abs(f["yhat"] - ref["yhat"]).max())
    assert errs[0] > errs[1] > errs[2], errs
    assert errs[1] <= 1000 * 1e-10 and errs[2] <= 1000 * 1e-12, errs
