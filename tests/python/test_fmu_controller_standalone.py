"""etsmc alone through fmpy.simulate_fmu with a structured-array input, against
reference.run_controller_open_loop (same inputs, sampled at the communication points and
held over each step, which is what simulate_fmu does without input derivatives).

Tolerances: u is the integral of a held rate that only changes at events, so with the same
events it agrees to rounding (1e-11 of its scale); yhat is integrated to the FMU's
estimatorTolerance (1e-10 local) and may drift by a few hundred local errors over the
estimator's time constant, so 1e-7 (1000 x the tolerance)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from etsmc_tools import master as M
from etsmc_tools.examples import ALL_MODES, example_params
from etsmc_tools.reference import ReferenceController, run_controller_open_loop


def _inputs(T, h, C):
    tg = h * np.arange(int(round(T / h)) + 1)
    x1 = np.exp(-0.7 * tg) * np.cos(3.0 * tg)
    x2 = -np.exp(-0.7 * tg) * np.sin(3.0 * tg) + 0.05 * np.sin(11 * tg)
    y = C[0] * x1 + C[1] * x2
    return tg, np.column_stack([x1, x2]), y


@pytest.mark.parametrize("mode", ALL_MODES)
def test_controller_simulate_fmu(etsmc_fmu, mode):
    ctrl, _, _, _ = example_params("va", mode)
    T, h = 1.0, 1e-3
    tg, X, Y = _inputs(T, h, ctrl["C"])
    sig = np.zeros(len(tg), dtype=[("time", np.float64), ("x[1]", np.float64), ("x[2]", np.float64),
                                   ("y", np.float64)])
    sig["time"], sig["x[1]"], sig["x[2]"], sig["y"] = tg, X[:, 0], X[:, 1], Y
    start = M.expand_params(ctrl, M.load(etsmc_fmu)[0])
    log = []
    res = simulate_fmu(str(etsmc_fmu), start_time=0.0, stop_time=T, output_interval=h, input=sig,
                       start_values=start, output=["u", "yhat", "omega", "eventCount", "triggered"],
                       logger=M.python_logger_for(log))
    assert len(res) == len(tg)
    ref = run_controller_open_loop(ctrl, res["time"], X, Y)
    assert res["eventCount"][-1] == ref["eventCount"][-1], (res["eventCount"][-1], ref["eventCount"][-1])
    assert np.array_equal(res["eventCount"], ref["eventCount"])
    su = np.abs(ref["u"]).max()
    assert np.abs(res["u"] - ref["u"]).max() <= 1e-11 * su
    assert np.abs(res["yhat"] - ref["yhat"]).max() <= 1e-7
    assert np.abs(res["omega"] - ref["omega"]).max() <= 1e-11 * np.abs(ref["omega"]).max()
    assert not [r for r in log if r.status >= 2], log


def test_output_derivative_of_u(etsmc_fmu):
    """fmi2GetRealOutputDerivatives(u, order 1) = omega / CB (semantics section 4); order 2 is refused."""
    ctrl, _, _, _ = example_params("va", "estimateSampling")
    tg, X, Y = _inputs(0.2, 1e-3, ctrl["C"])
    with M.Slave(etsmc_fmu) as s:
        s.setup(0.0)
        s.enter_init()
        s.set({"x[1]": X[0, 0], "x[2]": X[0, 1], "y": Y[0]})
        s.exit_init()
        CB = s.get("CB")
        assert CB == pytest.approx(0.03, rel=1e-15)
        for i in range(len(tg) - 1):
            s.set({"x[1]": X[i, 0], "x[2]": X[i, 1], "y": Y[i]})
            u0 = s.get("u")
            s.do_step(tg[i], tg[i + 1] - tg[i])
            u1, om = s.get(["u", "omega"])
            (du,) = s.fmu.getRealOutputDerivatives([s.vr["u"]], [1])
            assert du == pytest.approx(om / CB, rel=1e-15)
            assert (u1 - u0) / (tg[i + 1] - tg[i]) == pytest.approx(du, rel=1e-9)
        with pytest.raises(Exception):
            s.fmu.getRealOutputDerivatives([s.vr["u"]], [2])
        assert any("order" in r.message for r in s.log if r.status >= 3), s.log


def test_controller_input_derivatives(etsmc_fmu):
    """canInterpolateInputs: with first-order input derivatives the estimator sees
    x + xdot tau, y + ydot tau over the step (reference: same extrapolation)."""
    ctrl, _, _, _ = example_params("va", "estimateSampling")
    T, h = 0.5, 1e-3
    tg, X, Y = _inputs(T, h, ctrl["C"])
    ref = ReferenceController(ctrl)
    ref.initialize(0.0, X[0], Y[0])
    with M.Slave(etsmc_fmu) as s:
        s.setup(0.0)
        s.enter_init()
        s.set({"x[1]": X[0, 0], "x[2]": X[0, 1], "y": Y[0]})
        s.exit_init()
        vr_in = [s.vr[k] for k in ("x[1]", "x[2]", "y")]
        worst = 0.0
        for i in range(len(tg) - 1):
            hh = tg[i + 1] - tg[i]
            xd = (X[i + 1] - X[i]) / hh
            yd = (Y[i + 1] - Y[i]) / hh
            s.set({"x[1]": X[i, 0], "x[2]": X[i, 1], "y": Y[i]})
            s.fmu.setRealInputDerivatives(vr_in, [1, 1, 1], [xd[0], xd[1], yd])
            s.do_step(tg[i], hh)
            ref.do_step(tg[i], hh, X[i], Y[i], xd, yd)
            yhat, ec = s.get(["yhat", "eventCount"])
            assert ec == ref.eventCount, (tg[i], ec, ref.eventCount)
            worst = max(worst, abs(yhat - ref.yhat))
        assert worst <= 1e-7, worst
        # and it matters: the held-input estimate differs by far more than that
        held = run_controller_open_loop(ctrl, tg, X, Y)
        assert abs(held["yhat"][-1] - ref.yhat) > 1e-5
