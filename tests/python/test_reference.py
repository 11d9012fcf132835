"""reference.py on its own (no FMU): the yardstick has to be right before it measures anything."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from etsmc_tools import reference as R
from etsmc_tools.examples import ALL_MODES, example_params

import semantics


# ---------------------------------------------------------------------------------------------
# constants (semantics section 1) for Section V-A, computed by hand
def test_constants_va():
    ctrl, _, _, _ = example_params("va")
    c = R.ControllerConstants(ctrl)
    assert c.CB == pytest.approx(1.5 * 0.02, rel=1e-15)
    A = np.array([[0, 0.5], [-15, -0.5]])
    nA = np.linalg.svd(A, compute_uv=False)[0]
    assert c.normA == pytest.approx(nA, rel=1e-14)
    assert c.g == pytest.approx(nA**2 + 20 * nA, rel=1e-14)
    assert c.sBand == pytest.approx(1 / nA, rel=1e-14)
    assert c.rho1_gain == pytest.approx(nA + 20 * math.hypot(0.8, 1.5), rel=1e-14)
    C = np.array([0.8, 1.5]); B = np.array([0, 0.02])
    assert np.allclose(c.kx, C @ A @ A + 20 * C @ A, rtol=1e-14)
    assert c.ku == pytest.approx(C @ A @ B + 20 * C @ B, rel=1e-14)


@pytest.mark.parametrize("bad, msg", [({"B": [0.0, 0.0]}, "C B = 0"), ({"epsilon": 0.0}, "epsilon"),
                                      ({"rho": float("nan")}, "not finite")])
def test_constants_errors(bad, msg):
    ctrl, _, _, _ = example_params("va")
    ctrl.update(bad)
    with pytest.raises(ValueError, match=msg):
        R.ControllerConstants(ctrl)


# ---------------------------------------------------------------------------------------------
# plant: expm step vs a fine RK4 of x' = A x + B (u0 + du tau + a sin(w t + phi) + off + dIn)
def _rk4_plant(p, x, t, h, u, du, dIn, nsub):
    A = np.array(p["A"], float); B = np.array(p["B"], float)
    a, w, ph, off = p["dAmplitude"], p["dFrequency"], p["dPhase"], p["dOffset"]

    def f(tau, x):
        return A @ x + B * (u + du * tau + a * math.sin(w * (t + tau) + ph) + off + dIn)

    dt = h / nsub
    for k in range(nsub):
        tau = k * dt
        k1 = f(tau, x); k2 = f(tau + dt / 2, x + dt / 2 * k1)
        k3 = f(tau + dt / 2, x + dt / 2 * k2); k4 = f(tau + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.mark.parametrize("example", ["va", "vb"])
@pytest.mark.parametrize("h", [1e-3, 0.1])
@pytest.mark.parametrize("du", [0.0, 3.7])
def test_plant_step_vs_rk4(example, h, du):
    _, p, _, _ = example_params(example)
    p = dict(p, dPhase=0.3, dOffset=0.05)
    plant = R.ReferencePlant(p)
    x, t = plant.x.copy(), 0.0
    for j in range(5):
        u, dIn = 0.4 - 0.1 * j, 0.02 * j
        want = _rk4_plant(p, x, t, h, u, du, dIn, nsub=2000 if h > 0.01 else 50)
        plant.do_step(t, h, u, du, dIn)
        assert np.allclose(plant.x, want, rtol=1e-11, atol=1e-14 * np.abs(want).max()), (j, plant.x, want)
        x, t = plant.x.copy(), t + h


# ---------------------------------------------------------------------------------------------
# estimator ODE: LSODA (the reference's default) against Radau and DOP853 at tight tolerances
@pytest.mark.parametrize("example", ["va", "vb"])
def test_estimator_solver_converged(example):
    ctrl, _, _, h = example_params(example)
    c = R.ControllerConstants(ctrl)
    k = c.CB * c.rho
    ls = R.EstimatorSolver(c.beta, k, c.eps, "LSODA")
    dop = R.EstimatorSolver(c.beta, k, c.eps, "DOP853", rtol=1e-13, atol=1e-22)
    rad = R.EstimatorSolver(c.beta, k, c.eps, "Radau", rtol=1e-12, atol=1e-20)
    scale = c.eps  # size of the boundary layer
    rng = np.random.default_rng(1)
    cases = [(0.0, 0.0, 0.0), (0.0, 1e-3, 0.0), (-3 * scale, k * 2, 0.0), (2 * scale, -k * 3, 5 * k),
             (scale * 1e-3, -k * 0.5, k)]
    cases += [(rng.normal() * scale, rng.normal() * k, rng.normal() * k) for _ in range(4)]
    for hh in (h, 0.1):
        for e0, p, q in cases:
            a = ls.solve(e0, hh, p, q)
            b = dop.solve(e0, hh, p, q)
            # LSODA at rtol 1e-12: global error over one step ~1e-11 relative at h = 0.1 s,
            # far below the FMU's estimatorTolerance (1e-10 absolute)
            assert abs(a - b) <= 3e-11 * max(abs(b), scale * 1e-3) + 1e-17, (hh, e0, p, q, a, b)
        e0, p, q = cases[3]
        b = rad.solve(e0, hh, p, q)
        assert abs(ls.solve(e0, hh, p, q) - b) <= 3e-11 * max(abs(b), scale)


# ---------------------------------------------------------------------------------------------
# closed loop, Section V-A: output regulated in every trigger mode (both couplings)
@pytest.mark.parametrize("coupling", ["derivative", "hold"])
@pytest.mark.parametrize("mode", ALL_MODES)
def test_reference_va_converges(ref_run, mode, coupling):
    r = ref_run("va", mode, coupling)
    tail = r["t"] >= 27.0
    assert np.abs(r["y"][tail]).max() < 0.05
    assert np.abs(r["x"][tail]).max() < 0.2
    assert r["eventCount"][-1] >= 100


@pytest.mark.parametrize("mode", ALL_MODES)
def test_reference_semantics_va(ref_run, mode):
    semantics.check_all(ref_run("va", mode, "derivative"))


def test_reference_semantics_vb_short():
    for mode in ALL_MODES:
        r = R.run_coupled("vb", mode, T=1.0)
        semantics.check_all(r)


def test_periodic_sample_period_and_tau_min():
    r = R.run_coupled("va", "periodic", T=2.0, overrides={"samplePeriod": 0.01})
    assert r["eventCount"][-1] == 200
    assert np.allclose(np.diff(r["event_times"]), 0.01, atol=1e-12)
    semantics.check_all(r)
    r = R.run_coupled("va", "periodic", T=2.0)
    assert r["eventCount"][-1] == 2000          # t0 and every later check (t0 not twice)
    for mode in ("outputSampling", "estimateSampling", "intermittent"):
        r = R.run_coupled("va", mode, T=5.0, overrides={"tauMin": 0.0125})
        dt = np.diff(r["event_times"])
        assert dt.min() >= 0.013 - 1e-9, (mode, dt.min())  # first grid point at or after 12.5 ms
        semantics.check_all(r)


def test_variable_step_master_consistent():
    """The controller accepts variable steps; triggers land on the communication points."""
    ctrl_p, plant_p, _, _ = example_params("va", "intermittent")
    ctrl = R.ReferenceController(ctrl_p)
    plant = R.ReferencePlant(plant_p)
    ctrl.initialize(0.0, plant.x, plant.y)
    t, rng = 0.0, np.random.default_rng(3)
    while t < 1.0:
        h = float(rng.choice([0.5e-3, 1e-3, 2.5e-3]))
        u0 = ctrl.u
        ctrl.do_step(t, h, plant.x, plant.y)
        plant.do_step(t, h, u0, (ctrl.u - u0) / h)
        t += h
    assert ctrl.eventCount > 10


def test_hold_coupling_raises_intermittent_count(ref_run):
    """semantics section 4: holding u raises the event counts in V-A (intermittent roughly doubles)."""
    d = ref_run("va", "intermittent", "derivative")["eventCount"][-1]
    hld = ref_run("va", "intermittent", "hold")["eventCount"][-1]
    assert 1.6 < hld / d < 2.8, (d, hld)
