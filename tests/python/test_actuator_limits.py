"""Actuator limits with conditional integration (semantics section 11, docs/actuator-limits.md):
the FMU's limit variables and bad input, and the pendulum (fmus/pendulum: sin, damping, an
actuator saturating at |u| = uLimit) driven by etsmc, which knows only its linearization at rest.
Without limits the loop does not settle from a large angle; with the actuator's limits it does,
in every trigger mode in Co-Simulation at h = 1 ms and in Model Exchange. Under output and
estimate sampling reaching a limit is a triggering instant: the FMUs' events are those of the
independent reference (pendulum_limits_reference.py, no FMU), which comes back too, and
Co-Simulation converges to Model Exchange as h shrinks while the limits act."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from etsmc_tools import master as M
from etsmc_tools import saturation as S
from etsmc_tools.examples import ALL_MODES

import pendulum_limits_reference as R

WARNING = 1


@pytest.fixture(scope="session")
def pendulum():
    path = S.pendulum_fmu()
    if not path.is_file():
        pytest.fail(f"{path} is missing: the test command builds it with "
                    f"`cargo run --release -p packaging -- --test-fmus target/test-fmus`", pytrace=False)
    return path


def _ctrl(path, **params):
    s = M.Slave(path, logging_on=True)
    s.setup(0.0)
    s.enter_init()
    s.set(dict({"x[1]": 1.0, "x[2]": 0.0, "y": 0.8, "samplePeriod": 1.0, "trigger": 1}, **params))
    s.exit_init()
    return s


# --- the FMU's variables and bad input --------------------------------------------------------

def test_limits_are_new_variables_after_the_others(etsmc_fmu):
    md = M.load(etsmc_fmu)[0]
    names = [v.name for v in md.modelVariables]
    assert names[-3:] == ["uMin", "uMax", "saturated"]
    v = {x.name: x for x in md.modelVariables}
    assert (v["uMin"].variability, v["uMax"].variability) == ("tunable", "tunable")
    assert float(v["uMin"].start) == -math.inf and float(v["uMax"].start) == math.inf
    assert md.numberOfEventIndicators == 3


def test_u_stops_at_the_limit_and_saturated_says_so(etsmc_fmu):
    # At t0 omega = 494.75 (Section V-A, x = [1, 0], y = 0.8): u' = 494.75 / 0.03, so u
    # reaches uMax = 5 after 0.3 ms, inside the first 1 ms step, and stays there.
    s = _ctrl(etsmc_fmu, uMax=5.0)
    try:
        assert s.get("saturated") is False or s.get("saturated") == 0
        for k in range(5):
            s.do_step(k * 1e-3, 1e-3)
            assert s.get("u") == 5.0
            assert s.get("saturated")
            assert s.fmu.getRealOutputDerivatives([s.vr["u"]], [1]) == [0.0]
    finally:
        s.free()


def test_limits_set_below_u_move_it_to_the_nearest_with_a_warning(etsmc_fmu):
    s = _ctrl(etsmc_fmu)
    try:
        s.do_step(0.0, 1e-3)
        u = s.get("u")
        assert u > 10.0
        since = len(s.log)
        s.set({"uMin": -2.0, "uMax": 2.0})
        assert s.get("u") == u, "u moves at the next step, not when the limits are set"
        s.do_step(1e-3, 1e-3)
        assert s.get("u") == 2.0 and s.get("saturated")
        warnings = [r.message for r in s.log[since:] if r.status == WARNING]
        assert any("outside the limits" in m and "nearest limit" in m for m in warnings), s.log[since:]
    finally:
        s.free()


@pytest.mark.parametrize("limits", [{"uMin": 1.0, "uMax": 1.0}, {"uMin": 3.0, "uMax": -3.0},
                                    {"uMax": math.nan}, {"uMin": math.nan}])
def test_bad_limits_are_refused(etsmc_fmu, limits):
    # at initialization
    s = M.Slave(etsmc_fmu, logging_on=True)
    try:
        s.setup(0.0)
        s.enter_init()
        s.set(limits)
        with pytest.raises(FMICallException):
            s.exit_init()
        text = " | ".join(r.message for r in s.log if r.status >= 3)
        assert "uMin" in text or "uMax" in text, text
    finally:
        s.free()
    # as a change of tunables: refused, nothing changes
    s = _ctrl(etsmc_fmu, uMin=-5.0, uMax=5.0)
    try:
        s.do_step(0.0, 1e-3)
        with pytest.raises(FMICallException):
            s.set(limits)
        assert s.get(["uMin", "uMax"]) == [-5.0, 5.0]
    finally:
        s.free()


def test_a_start_outside_the_limits_starts_at_the_nearest(etsmc_fmu):
    s = _ctrl(etsmc_fmu, uStart=-7.0, uMin=-2.0, uMax=2.0)
    try:
        assert s.get("u") == -2.0
        assert any("outside [uMin, uMax]" in r.message for r in s.log if r.status == WARNING), s.log
    finally:
        s.free()


# --- the pendulum -----------------------------------------------------------------------------

def test_pendulum_fmu_is_valid(pendulum):
    assert validate_fmu(str(pendulum)) == []


def test_pendulum_follows_its_equations(pendulum):
    """Released from 2.5 rad with a constant input beyond the actuator's limit: the FMU's angle
    against scipy's integration of phi'' = -g sin(phi) - c phi' + b sat(u)."""
    p = S.PENDULUM
    s = M.Slave(pendulum)
    try:
        s.setup(0.0)
        s.enter_init()
        s.set({"x0[1]": 2.5, "u": 25.0})
        s.exit_init()
        h, n = 1e-3, 2000
        for k in range(n):
            s.do_step(k * h, h)
        phi, w, y = s.get(["x[1]", "x[2]", "y"])
    finally:
        s.free()
    sat = max(-p["uLimit"], min(p["uLimit"], 25.0))
    ref = solve_ivp(lambda t, x: [x[1], -p["gravity"] * math.sin(x[0]) - p["damping"] * x[1]
                                  + p["gain"] * sat], (0.0, n * h), [2.5, 0.0],
                    rtol=1e-12, atol=1e-12).y[:, -1]
    assert abs(phi - ref[0]) < 1e-9 and abs(w - ref[1]) < 1e-8
    assert y == phi + p["rateWeight"] * w


CASES = [(mode, interface) for mode in ALL_MODES for interface in ("CS", "ME")]


def _diverges_without_limits(free, what):
    lim = S.PENDULUM["uLimit"]
    assert np.max(np.abs(free["u"])) > 2 * lim
    assert S.tail(free) > 3 * S.BAND, f"{what}: {S.tail(free)}"


def _u_stays_inside_and_reaches_the_limit(held):
    lim = S.PENDULUM["uLimit"]
    assert np.max(np.abs(held["u"])) <= lim
    assert np.max(np.abs(held["u"])) == lim


@pytest.mark.parametrize("mode, interface", CASES)
def test_limits_bring_the_pendulum_back(etsmc_fmu, pendulum, mode, interface):
    run = S.run_cs if interface == "CS" else S.run_me
    free = run(mode, limits=False, ctrl_path=etsmc_fmu, plant_path=pendulum)
    held = run(mode, limits=True, ctrl_path=etsmc_fmu, plant_path=pendulum)
    # without limits u winds up beyond what the actuator delivers and the loop does not settle
    _diverges_without_limits(free, f"{mode} {interface}")
    # with them u stays inside, reaches the limit, and y ends in the band
    _u_stays_inside_and_reaches_the_limit(held)
    assert S.tail(held) < S.BAND, f"{mode} {interface}: {S.tail(held)}"
    # event counts: of the order of a hundred per second over 10 s
    assert 100 <= S.events(held) <= 20_000, S.events(held)


# --- reaching a limit is a triggering instant (output and estimate sampling) -----------------

def _state(run, i):
    """[phi, w, yhat, u] of the run's row i."""
    return np.array([run["x"][i][0], run["x"][i][1], run["yhat"][i], run["u"][i]])


@pytest.mark.parametrize("mode", ["outputSampling", "estimateSampling"])
def test_the_fmus_events_are_those_of_the_reference(etsmc_fmu, pendulum, mode):
    """The FMUs' state at an event of the Model Exchange loop, handed to the independent
    reference (the same equations in scipy, no FMU): the reference's next four samples, among
    them samples where u reaches a limit, land at the FMUs' next four events."""
    ctrl, plant = S.params(mode)
    held = S.run_me(mode, T=1.5, ctrl_path=etsmc_fmu, plant_path=pendulum)
    ev = held["event_index"]
    lim = S.PENDULUM["uLimit"]
    # three events two before one at which u sits at a limit
    at_limit = [j for j in range(2, ev.size - 5) if abs(held["u"][ev[j]]) == lim]
    assert len(at_limit) >= 3
    hits = 0
    for j in (at_limit[0] - 2, at_limit[len(at_limit) // 2] - 2, at_limit[-1] - 2):
        k = ev[j]
        ref = R.run(ctrl, plant, held["t"][-1], start=(held["t"][k], _state(held, k)), samples_to_take=4)
        assert ref["samples"].size == 5
        assert np.max(np.abs(ref["samples"] - held["t"][ev[j:j + 5]])) < 1e-6, (j, ref["samples"])
        hits += ref["limit_hits"].size
    assert hits > 0, "no limit was reached: the comparison does not cover the rule"


@pytest.mark.parametrize("mode", ["outputSampling", "estimateSampling"])
def test_the_reference_comes_back(mode):
    """The independent reference from 2.5 rad with a sample wherever u reaches a limit: it
    comes back into the band, and u reaches the limits many times on the way."""
    ctrl, plant = S.params(mode)
    ref = R.run(ctrl, plant, 10.0)
    assert S.tail(ref) < S.BAND, S.tail(ref)
    assert ref["limit_hits"].size >= 10
    assert set(ref["limit_hits"]) <= set(ref["samples"])


def test_without_the_sample_at_limits_output_sampling_is_caught():
    """Why the sample: the same reference with conditional integration alone (u held at a limit
    until the next event of the rule) is caught under output sampling on an orbit near 2.44 rad
    (docs/actuator-limits.md): over the last 2 s of 10 s y stays within 0.03 of a level above
    2.3, and the states where u reaches the limit repeat."""
    ctrl, plant = S.params("outputSampling")
    ref = R.run(ctrl, plant, 10.0, sample_at_limits=False)
    y = ref["y"][ref["t"] >= 8.0]
    assert y.min() > 2.3 and y.max() - y.min() < 0.03, (y.min(), y.max())
    hits = ref["hit_states"][-4:]
    assert np.max(np.abs(np.diff(hits, axis=0))) < 1e-9


@pytest.mark.parametrize("mode", ["outputSampling", "estimateSampling"])
def test_cs_events_converge_to_me_while_the_limits_act(etsmc_fmu, pendulum, mode):
    """The first events of the Co-Simulation loop at h = 0.1, 0.01 ms against Model Exchange
    at a tight tolerance (the first is where u reaches uMax: a sample there): the largest
    difference in event time shrinks with h."""
    T, n = 0.15, 12
    me = S.run_me(mode, T=T, ctrl_path=etsmc_fmu, plant_path=pendulum, rtol=1e-10, max_step=1e-3)
    lim = S.PENDULUM["uLimit"]
    assert me["u"][me["event_index"][1]] == lim
    errors = []
    for h in (1e-4, 1e-5):
        cs = S.run_cs(mode, T=T, h=h, ctrl_path=etsmc_fmu, plant_path=pendulum)
        errors.append(np.max(np.abs(cs["event_times"][:n] - me["event_times"][:n])))
    assert errors[1] < errors[0] / 3, errors
    assert errors[1] < 1e-4, errors


@pytest.mark.parametrize("mode", ["periodic", "intermittent"])
def test_cs_converges_to_me_while_the_limits_act(etsmc_fmu, pendulum, mode):
    """Over the first second (u reaches the limit within it, and leaves it), the Co-Simulation
    loop's y and u at h = 1, 0.1 ms against Model Exchange at a tight tolerance."""
    T = 1.0
    me = S.run_me(mode, T=T, ctrl_path=etsmc_fmu, plant_path=pendulum, rtol=1e-10, max_step=1e-3)
    lim = S.PENDULUM["uLimit"]
    assert np.max(np.abs(me["u"])) == lim
    errors = []
    for h in (1e-3, 1e-4):
        cs = S.run_cs(mode, T=T, h=h, ctrl_path=etsmc_fmu, plant_path=pendulum)
        grid = me["t"][(me["t"] > 0) & (me["t"] <= T)]
        err = max(np.max(np.abs(np.interp(grid, cs["t"], cs["y"]) - np.interp(grid, me["t"], me["y"]))),
                  np.max(np.abs(np.interp(grid, cs["t"], cs["u"]) - np.interp(grid, me["t"], me["u"]))) / lim)
        errors.append(err)
    assert errors[1] < errors[0] / 3, errors
