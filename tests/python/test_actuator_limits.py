"""Actuator limits with conditional integration (semantics section 11, docs/actuator-limits.md):
the FMU's limit variables and bad input, and the pendulum (fmus/pendulum: sin, damping, an
actuator saturating at |u| = uLimit) driven by etsmc, which knows only its linearization at rest.
Without limits the loop does not settle from a large angle; with the actuator's limits it does,
in every trigger mode in Co-Simulation at h = 1 ms and in Model Exchange but for output sampling,
which is caught on a periodic orbit near 2.44 rad, as the independent reference
(pendulum_limits_reference.py, no FMU) is; and Co-Simulation converges to Model Exchange as h
shrinks while the limits act."""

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


# Every case but one comes back. Model Exchange with outputSampling is caught on a periodic
# orbit near y = 2.44 (semantics section 11, "Caught at a limit"): the tests after this one
# show it with the independent reference, and that Co-Simulation is caught too once h is small.
CASES = [(mode, interface) for mode in ALL_MODES for interface in ("CS", "ME")
         if (mode, interface) != ("outputSampling", "ME")]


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


# --- caught at a limit: output sampling under continuous monitoring ---------------------------

#: Where the output-sampling loop is caught from 2.5 rad: y over the last 2 s of 10 s stays
#: within CAUGHT_SPREAD of a level above CAUGHT_ABOVE (the FMU: 2.426 to 2.446).
CAUGHT_ABOVE, CAUGHT_SPREAD = 2.3, 0.03


def _caught(run, last=2.0):
    t, y = run["t"], run["y"]
    y = y[t >= t[-1] - last]
    return y.min() > CAUGHT_ABOVE and y.max() - y.min() < CAUGHT_SPREAD, (y.min(), y.max())


def _state(run, i):
    """[phi, w, yhat, u] of the run's row i."""
    return np.array([run["x"][i][0], run["x"][i][1], run["yhat"][i], run["u"][i]])


@pytest.fixture(scope="module")
def me_output_sampling(etsmc_fmu, pendulum):
    return S.run_me("outputSampling", limits=True, ctrl_path=etsmc_fmu, plant_path=pendulum)


def test_me_output_sampling_is_caught_near_2_44_with_limits(etsmc_fmu, pendulum, me_output_sampling):
    free = S.run_me("outputSampling", limits=False, ctrl_path=etsmc_fmu, plant_path=pendulum)
    _diverges_without_limits(free, "outputSampling ME")
    held = me_output_sampling
    _u_stays_inside_and_reaches_the_limit(held)
    caught, y_range = _caught(held)
    assert caught, y_range
    # the last events repeat with period two: the state after event k is the state after
    # k + 2, and the held rate turns at every event
    ev = held["event_index"][-8:]
    for a, b in zip(ev[:-2], ev[2:]):
        assert np.max(np.abs(_state(held, a) - _state(held, b))) < 1e-6
    assert np.all(np.sign(held["omega"][ev][1:]) == -np.sign(held["omega"][ev][:-1]))


def test_the_orbit_the_fmus_end_on_is_one_of_the_law(me_output_sampling):
    """The FMUs' state at their sixth-last event, handed to the independent reference (the same
    equations in scipy, no FMU): the reference's next two samples land at the FMUs' next two
    events, and its state after them is the FMUs' (and the one it started from: an orbit)."""
    ctrl, plant = S.params("outputSampling")
    held = me_output_sampling
    ev = held["event_index"]
    k = ev[-6]
    ref = R.run(ctrl, plant, held["t"][-1], start=(held["t"][k], _state(held, k)), samples_to_take=2)
    assert np.max(np.abs(ref["samples"] - held["t"][ev[-6:-3]])) < 1e-6
    end = ref["sample_states"][-1]
    for row in (ev[-4], k):
        assert np.max(np.abs(end[:3] - _state(held, row)[:3])) < 1e-6
        assert abs(end[3] - held["u"][row]) < 1e-3 * S.PENDULUM["uLimit"]
    # once a period u reaches the upper limit and is held there until the next sample
    assert ref["limit_hits"].size == 1
    assert abs(ref["hit_states"][0][3] - S.PENDULUM["uLimit"]) < 1e-9


@pytest.mark.parametrize("mode, caught", [("outputSampling", True), ("estimateSampling", False)])
def test_the_reference_is_caught_in_output_sampling_only(mode, caught):
    """The independent reference from 2.5 rad: with outputSampling it is caught as the FMUs are
    (on an orbit: its states at the limit hits repeat), with estimateSampling it comes back."""
    ctrl, plant = S.params(mode)
    ref = R.run(ctrl, plant, 10.0)
    assert _caught(ref)[0] == caught, _caught(ref)[1]
    if caught:
        hits = ref["hit_states"][-4:]
        assert np.max(np.abs(np.diff(hits, axis=0))) < 1e-9
    else:
        assert S.tail(ref) < S.BAND


def test_cs_is_caught_too_once_h_is_small(etsmc_fmu, pendulum):
    """Co-Simulation converges to Model Exchange: at h = 0.1 ms its output-sampling loop is
    caught as well (at h = 1 ms the late samples move y_k off the orbit and it comes back)."""
    cs = S.run_cs("outputSampling", T=3.0, h=1e-4, ctrl_path=etsmc_fmu, plant_path=pendulum)
    caught, y_range = _caught(cs, last=1.0)
    assert caught, y_range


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
