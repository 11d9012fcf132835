"""The independent continuous-monitoring reference (etsmc_tools.continuous) against the rules
of semantics section 10 themselves: events where the trigger function crosses its level
(located inside solver steps), the dwell tauMin, the intermittent schedule [I-4], periodic
time events, the refusals, and convergence of the event times as the tolerance shrinks."""

from __future__ import annotations

import numpy as np
import pytest

from etsmc_tools.continuous import ContinuousLoop, ZenoRefused, run_continuous
from etsmc_tools.examples import example_params
from etsmc_tools.reference import ControllerConstants


def _at_events(r, name):
    return np.asarray(r[name])[r["event_index"]]


@pytest.fixture(scope="module")
def vb_runs():
    return {mode: run_continuous("vb", mode, T=3.0, overrides={"tauMin": 1e-3})
            for mode in ("outputSampling", "estimateSampling", "intermittent")}


@pytest.mark.parametrize("mode", ["outputSampling", "estimateSampling"])
def test_level_rule_fires_on_the_crossing_or_at_the_dwell_end(vb_runs, mode):
    r = vb_runs[mode]
    c = ControllerConstants(r["meta"]["ctrl_params"])
    y = _at_events(r, "y")
    ref = y if mode == "outputSampling" else _at_events(r, "yhat")
    f = c.g * np.abs(y[1:] - ref[:-1]) - c.gamma          # f at t_{k+1} with the samples of t_k
    T = np.diff(r["event_times"])
    dwell = np.abs(T - c.tauMin) < 1e-12
    crossing = ~dwell
    assert crossing.sum() > 50
    assert np.all(T >= c.tauMin - 1e-12)
    assert np.abs(f[crossing]).max() < 1e-9 * c.gamma * 1e3      # on the level, not a step end
    assert np.all(f[dwell] > 0)                                  # fired at once after the dwell
    # between events the rule did not hold (the grid rows after the dwell)
    t, yy, k = r["t"], r["y"], np.searchsorted(r["event_times"], r["t"], side="right") - 1
    lev = (y if mode == "outputSampling" else ref)[k]
    armed = (t - r["event_times"][k] > c.tauMin + 1e-9) & ~r["triggered"]
    assert np.all(c.g * np.abs(yy[armed] - lev[armed]) - c.gamma <= 1e-9)


def test_intermittent_schedule(vb_runs):
    r = vb_runs["intermittent"]
    c = ControllerConstants(r["meta"]["ctrl_params"])
    yk, yhk = _at_events(r, "y"), _at_events(r, "yhat")
    want = np.maximum(c.theta * np.abs(yhk[:-1]) / np.array([c.c_k(v) for v in yk[:-1]]), c.tauMin)
    assert np.allclose(np.diff(r["event_times"]), want, rtol=0, atol=1e-12)


def test_periodic_time_events():
    r = run_continuous("va", "periodic", T=0.5, overrides={"samplePeriod": 0.01})
    # the end time is not a monitoring instant (as in the co-simulation masters)
    assert np.allclose(r["event_times"], 0.01 * np.arange(50), atol=1e-12)


def test_u_is_continuous_and_integrates_the_held_rate(vb_runs):
    r = vb_runs["estimateSampling"]
    cb = ControllerConstants(r["meta"]["ctrl_params"]).CB
    t, u, om = r["t"], r["u"], r["omega"]
    du = np.diff(u) / np.diff(t)
    ok = np.diff(t) > 1e-6
    # over each row interval u' = omega_k / CB with the omega in force at its start
    assert np.allclose(du[ok], om[:-1][ok] / cb, rtol=1e-6, atol=1e-9 * np.abs(om).max() / abs(cb))


@pytest.mark.parametrize("mode,over", [("estimateSampling", {"tauMin": 0.0}),
                                       ("intermittent", {"tauMin": 0.0}),
                                       ("periodic", {"samplePeriod": 0.0, "tauMin": 0.0})])
def test_refusals(mode, over):
    ctrl, plant, _, _ = example_params("va", mode, over)
    with pytest.raises(ZenoRefused):
        ContinuousLoop(ctrl, plant)


def test_event_times_converge_with_the_tolerance(vb_runs):
    r = vb_runs["outputSampling"]
    kw = dict(T=3.0, overrides={"tauMin": 1e-3})
    tight = run_continuous("vb", "outputSampling", rtol=1e-12, atol=1e-14, **kw)
    loose = run_continuous("vb", "outputSampling", rtol=1e-8, atol=1e-10, **kw)
    assert tight["event_times"].size == r["event_times"].size == loose["event_times"].size
    err = np.abs(r["event_times"] - tight["event_times"]).max()
    err_loose = np.abs(loose["event_times"] - tight["event_times"]).max()
    assert err < 1e-7 and err < err_loose / 10, (err, err_loose)
