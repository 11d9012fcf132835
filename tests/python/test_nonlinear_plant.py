"""The ETSMC controller on a plant it does not know (docs/nonlinear-plant.md): a pendulum
FMU that pythonfmu builds here, with sin, Coulomb friction and a saturating actuator, while
the controller gets the linearization (A, B, C) only.

The pendulum FMU embeds a Python interpreter, which can abort its host at exit; every run
that loads it is made in a child process and judged by the JSON it prints
(etsmc_tools.pendulum.run_in_child). This process only reads the FMU's XML.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from etsmc_tools import pendulum
from etsmc_tools.examples import ALL_MODES

T, H = 10.0, 1e-3


@pytest.fixture(scope="module")
def pendulum_fmu(tmp_path_factory):
    return pendulum.build_fmu(tmp_path_factory.mktemp("pendulum"))


def closed_loop(mode, fmu, ctrl_fmu, plant=None, x0=(1.0, 0.0)):
    res = pendulum.run_in_child({"mode": mode, "x0": list(x0), "T": T, "h": H,
                                 "plant": plant or {}, "plant_fmu": str(fmu),
                                 "ctrl_fmu": str(ctrl_fmu), "every": 100})
    assert res["ok"], res.get("error")
    return res


def test_pendulum_fmu_validates(pendulum_fmu):
    assert validate_fmu(str(pendulum_fmu)) == []


def test_pendulum_follows_its_equation_open_loop(pendulum_fmu):
    """With u = 2 N m held, the FMU's angle follows J th'' = m g l sin th - b th'
    - Fc sgn(th') + sat(u) (the friction smoothed over |th'| < vFriction), and its output d
    is the torque that x' = A x + B (u + d) misses."""
    p = dict(pendulum.PLANT, uMax=1.5)          # the request of 2 N m saturates
    u, x0 = 2.0, [0.3, -1.0]
    res = pendulum.run_in_child({"u": u, "x0": x0, "T": 1.0, "h": 1e-2, "plant": {"uMax": 1.5},
                                 "plant_fmu": str(pendulum_fmu)})
    assert res["ok"], res.get("error")
    m, l, g, b, fc, vf = (p[k] for k in ("m", "l", "g", "b", "Fc", "vFriction"))
    torque = max(-p["uMax"], min(p["uMax"], u))

    def rhs(t, x):
        return [x[1], (m * g * l * math.sin(x[0]) - b * x[1] - fc * math.tanh(x[1] / vf) + torque)
                / (m * l * l)]

    t = np.array(res["t"])
    sol = solve_ivp(rhs, (0.0, 1.0), x0, t_eval=t, rtol=1e-11, atol=1e-12, method="DOP853")
    np.testing.assert_allclose(res["x[1]"], sol.y[0], atol=1e-6)
    np.testing.assert_allclose(res["x[2]"], sol.y[1], atol=1e-5)
    np.testing.assert_allclose(res["y"], sol.y[0] + p["yRateWeight"] * sol.y[1], atol=1e-5)
    lin = pendulum.linearization(pendulum.PLANT)
    A, B = np.array(lin["A"]), np.array(lin["B"])
    for k in range(0, t.size, 10):
        x = sol.y[:, k]
        xdot = np.array(rhs(t[k], x))
        # x' = A x + B (u + d): the second row gives d, the first holds by itself
        d = (xdot[1] - A[1] @ x) / B[1] - u
        assert abs(res["d"][k] - d) < 1e-4


@pytest.mark.parametrize("mode", ALL_MODES)
def test_output_enters_the_band_and_stays(mode, pendulum_fmu, etsmc_fmu):
    """From angle 1 rad, y reaches |y| <= Y_BAND within SETTLE_BY seconds and stays there to
    T; periodic (samplePeriod 0) takes one event per step, the event-triggered rules hundreds
    to a few thousand (docs/nonlinear-plant.md)."""
    res = closed_loop(mode, pendulum_fmu, etsmc_fmu)
    assert res["finite"]
    assert res["settle_time"] is not None and res["settle_time"] <= pendulum.SETTLE_BY, res["settle_time"]
    steps = int(round(T / H))
    if mode == "periodic":
        assert res["events"] == steps
    else:
        assert 100 <= res["events"] < 10_000 and res["events"] <= steps // 2, res["events"]


def test_controller_stops_coping_where_friction_exceeds_the_switching_gain(pendulum_fmu, etsmc_fmu):
    """The switching gain K must dominate the unmodelled torque's effect ku d on s'
    (ku = C A B + lambda C B, semantics section 1): with a Coulomb friction Fc well below
    K / ku the loop settles, well above it y stays far outside the band."""
    ctrl, _ = pendulum.params("periodic", [1.0, 0.0])
    A, B, C = (np.array(ctrl[k]) for k in ("A", "B", "C"))
    ku = float(C @ A @ B + ctrl["lambda"] * C @ B)
    limit = ctrl["K"] / ku
    assert limit == pytest.approx(pendulum.friction_limit())
    below = closed_loop("estimateSampling", pendulum_fmu, etsmc_fmu, {"Fc": 0.5 * limit})
    above = closed_loop("estimateSampling", pendulum_fmu, etsmc_fmu, {"Fc": 1.5 * limit})
    assert below["settle_time"] is not None and below["max_abs_y_last_second"] <= pendulum.Y_BAND
    assert above["settle_time"] is None and above["max_abs_y_last_second"] > 4 * pendulum.Y_BAND
