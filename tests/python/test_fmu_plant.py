"""lti_plant through fmpy against scipy's expm (reference.ReferencePlant).

Tolerance: 1e-10 relative to the state's scale.  Both sides compute the exact transition of
the augmented system; what is left is rounding (measured ~1e-15 per step) accumulated over
at most 1000 steps, so 1e-10 has a margin of >1000 and still catches any modelling error
(a hold instead of a ramp, a disturbance phase off by one step, ... are 1e-4 or worse).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from etsmc_tools import master as M
from etsmc_tools.examples import example_params
from etsmc_tools.reference import ReferencePlant

RTOL = 1e-10


def _params(example):
    _, p, _, _ = example_params(example)
    return dict(p, dPhase=0.4, dOffset=0.05)


def _close(a, b, scale):
    return np.all(np.abs(np.asarray(a) - np.asarray(b)) <= RTOL * scale)


def _u_profile(t):
    return 2.0 * math.sin(7.0 * t) + 0.5 * t


def _plant_loop(path, params, steps, ramp, dIn_of_t=None):
    """FMU2Slave loop; returns (fmu states, reference states, fmu y, ref y, derivative checks)."""
    n = 2
    ref = ReferencePlant(params)
    ref.initialize(0.0)
    with M.Slave(path) as s:
        s.setup(0.0)
        s.set_params(params)
        s.enter_init()
        s.exit_init()
        out = s.vec("x", n) + ["y", "d"]
        X0 = s.get(out)
        assert np.allclose(X0[:n], params["x0"], rtol=0, atol=0)
        t = 0.0
        xs_f, xs_r, worst = [], [], 0.0
        for h in steps:
            u0 = _u_profile(t)
            du = (_u_profile(t + h) - u0) / h if ramp else 0.0
            dIn = dIn_of_t(t) if dIn_of_t else 0.0
            s.set({"u": u0, "dIn": dIn})
            if ramp:
                s.fmu.setRealInputDerivatives([s.vr["u"]], [1], [du])
            s.do_step(t, h)
            ref.do_step(t, h, u0, du, dIn)
            t += h
            v = s.get(out)
            xs_f.append(v[:n])
            xs_r.append(ref.x.copy())
            assert math.isclose(v[n], ref.y, rel_tol=0, abs_tol=RTOL * max(1.0, abs(ref.y) + np.abs(ref.x).max()))
            d_want = ref.disturbance(t, dIn)
            assert math.isclose(v[n + 1], d_want, rel_tol=0, abs_tol=1e-13), (t, v[n + 1], d_want)
            # output derivatives: x' and y' at t+h, with u(t+h) = u0 + du h
            der = s.fmu.getRealOutputDerivatives([s.vr[k] for k in s.vec("x", n) + ["y"]], [1] * (n + 1))
            xd, yd = ref.derivatives(t, u0 + du * h, dIn)
            scale = max(1.0, np.abs(xd).max())
            worst = max(worst, np.abs(np.array(der[:n]) - xd).max() / scale)
            assert np.allclose(der[:n], xd, rtol=0, atol=1e-9 * scale), (t, der, xd)
            assert math.isclose(der[n], yd, rel_tol=0, abs_tol=1e-9 * scale)
        xs_f, xs_r = np.array(xs_f), np.array(xs_r)
        return xs_f, xs_r


@pytest.mark.parametrize("example", ["va", "vb"])
@pytest.mark.parametrize("ramp", [False, True], ids=["held", "ramp"])
@pytest.mark.parametrize("h", [1e-3, 0.1])
def test_plant_slave_vs_expm(plant_fmu, example, ramp, h):
    steps = [h] * (1000 if h < 0.01 else 100)
    xf, xr = _plant_loop(plant_fmu, _params(example), steps, ramp, dIn_of_t=lambda t: 0.1 * math.cos(t))
    scale = max(1e-300, np.abs(xr).max())
    err = np.abs(xf - xr).max() / scale
    assert err <= RTOL, f"max relative deviation {err:.3g}"


@pytest.mark.parametrize("ramp", [False, True], ids=["held", "ramp"])
def test_plant_variable_steps(plant_fmu, ramp):
    rng = np.random.default_rng(7)
    steps = list(rng.choice([1e-4, 1e-3, 3.3e-3, 0.05, 0.1], size=300))
    xf, xr = _plant_loop(plant_fmu, _params("va"), steps, ramp)
    err = np.abs(xf - xr).max() / np.abs(xr).max()
    assert err <= RTOL, f"max relative deviation {err:.3g}"


@pytest.mark.parametrize("h", [1e-3, 0.1])
def test_plant_simulate_fmu_structured_input(plant_fmu, h):
    """fmpy.simulate_fmu with a structured-array input: the input is sampled at each
    communication point and held over the step (no input derivatives)."""
    params = _params("va")
    T = 2.0
    N = int(round(T / h))
    tg = h * np.arange(N + 1)
    sig = np.zeros(N + 1, dtype=[("time", np.float64), ("u", np.float64), ("dIn", np.float64)])
    sig["time"] = tg
    sig["u"] = [_u_profile(t) for t in tg]
    sig["dIn"] = 0.02 * np.sin(tg)
    start = M.expand_params(params, M.load(plant_fmu)[0])
    log = []
    res = simulate_fmu(str(plant_fmu), start_time=0.0, stop_time=T, output_interval=h, input=sig,
                       start_values=start, output=["x[1]", "x[2]", "y", "d"],
                       logger=M.python_logger_for(log))
    assert len(res) == N + 1
    ref = ReferencePlant(params)
    ref.initialize(0.0)
    xr = [ref.x.copy()]
    for i in range(N):
        ref.do_step(res["time"][i], res["time"][i + 1] - res["time"][i], sig["u"][i], 0.0, sig["dIn"][i])
        xr.append(ref.x.copy())
    xr = np.array(xr)
    xf = np.column_stack([res["x[1]"], res["x[2]"]])
    err = np.abs(xf - xr).max() / np.abs(xr).max()
    assert err <= RTOL, f"max relative deviation {err:.3g}"
    assert not [r for r in log if r.status >= 2], log
