"""Model Exchange in both FMUs (semantics section 10), through fmpy: both interfaces run
from one archive for several n, the plant against its closed form, the controller with held
inputs against an independent solution of the section 2 equations (scipy), the level rule's
dwell, the refusals, the state machine, and FMU state round trips."""

from __future__ import annotations

import ctypes
import pathlib

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, fmi2EventInfo
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from etsmc_tools import master as M

ERROR = 3
DIST = pathlib.Path(__file__).resolve().parents[2] / "dist"


def fmu_file(name, n):
    path = DIST / (f"{name}.fmu" if n == 2 else f"n{n}/{name}.fmu")
    assert path.exists(), f"{path} is missing: run scripts/build-fmus 1 3 4 6 2"
    return path


def ptr(a: np.ndarray):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


class Me:
    """An instantiated Model Exchange FMU with name-based access and a captured log."""

    def __init__(self, path, name="me"):
        self.md, unzipdir = M.load(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.key = next(M._COUNTER)
        self.name = f"{name}_{self.key}"
        self.log: list = []
        M._LOGS[self.key] = self.log
        self.callbacks = M.make_callbacks(self.key)
        self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName=self.name)
        self.fmu.instantiate(callbacks=self.callbacks)
        self.nx = self.md.numberOfContinuousStates
        self.nz = self.md.numberOfEventIndicators

    def set(self, values: dict):
        for k, v in values.items():
            if self.types[k] == "Real":
                self.fmu.setReal([self.vr[k]], [float(v)])
            elif self.types[k] == "Boolean":
                self.fmu.setBoolean([self.vr[k]], [bool(v)])
            else:
                self.fmu.setInteger([self.vr[k]], [int(v)])

    def real(self, *names):
        return self.fmu.getReal([self.vr[k] for k in names])

    def integer(self, name):
        return self.fmu.getInteger([self.vr[name]])[0]

    def states(self):
        x = np.zeros(self.nx)
        self.fmu.getContinuousStates(ptr(x), self.nx)
        return x

    def set_states(self, x):
        x = np.ascontiguousarray(x, dtype=float)
        self.fmu.setContinuousStates(ptr(x), self.nx)

    def derivatives(self):
        d = np.zeros(self.nx)
        self.fmu.getDerivatives(ptr(d), self.nx)
        return d

    def indicators(self):
        z = np.zeros(self.nz)
        self.fmu.getEventIndicators(ptr(z), self.nz)
        return z

    def init(self, values=None, t0=0.0):
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        self.set(values or {})
        self.fmu.exitInitializationMode()

    def errors(self, since=0):
        return [r.message for r in self.log[since:] if r.status >= ERROR]

    def free(self):
        self.fmu.freeInstance()
        M._LOGS.pop(self.key, None)


# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 6])
@pytest.mark.parametrize("name", ["etsmc", "lti_plant"])
@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_both_interfaces_run_from_one_archive(name, n, fmi_type):
    """simulate_fmu (CVODE for Model Exchange) runs each FMU standalone in both interfaces."""
    path = fmu_file(name, n)
    start = {"y": 0.1} if name == "etsmc" else {}
    r = simulate_fmu(str(path), fmi_type=fmi_type, stop_time=0.05, output_interval=1e-3,
                     start_values=start, output=["x[1]"] if name == "lti_plant" else ["u", "yhat"])
    assert len(r) >= 51 and np.all(np.isfinite(r[r.dtype.names[1]]))


def test_plant_against_its_closed_form(plant_fmu):
    """x(t) of x' = A x + B (u + a sin(w t)) with u held, from the matrix exponential of the
    augmented system [x, u, sin, cos], to 1e-8 at a tight CVODE tolerance."""
    u, a, w = 0.7, 0.5, 10.0
    A = np.array([[0.0, 0.5], [-15.0, -0.5]])
    B = np.array([0.0, 0.02])
    C = np.array([0.8, 1.5])
    x0 = np.array([1.0, 0.0])
    G = np.zeros((5, 5))
    G[:2, :2] = A
    G[:2, 2] = B            # u
    G[:2, 3] = a * B        # a sin(w t)
    G[3, 4] = w             # sin' = w cos
    G[4, 3] = -w            # cos' = -w sin
    T = 2.0
    r = simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", stop_time=T, output_interval=0.01,
                     relative_tolerance=1e-12, start_values={"u": u}, output=["x[1]", "x[2]", "y"])
    for row in r[::10]:
        t = row["time"]
        z = expm(G * t) @ np.array([*x0, u, 0.0, 1.0])
        np.testing.assert_allclose([row["x[1]"], row["x[2]"]], z[:2], rtol=0, atol=1e-8)
        assert abs(row["y"] - C @ z[:2]) <= 1e-8
    assert r["time"][-1] == pytest.approx(T)


# ------------------------------------------------------------------------------------------
# The controller with held inputs: an independent solution of section 2 (numpy/scipy).
A_VA = np.array([[0.0, 0.5], [-15.0, -0.5]])
B_VA = np.array([0.0, 0.02])
C_VA = np.array([0.8, 1.5])
LAM, K, BETA, RHO, EPS = 20.0, 50.0, 0.1, 50.0, 0.5


def section2_held(x, y, T, period, t0=0.0):
    """yhat, u at the event and output instants of periodic sampling with held x, y:
    yhat' = CA x + CB (u + nu) + beta e, u' = omega_k / CB, omega_k sampled every period."""
    CA, CB = C_VA @ A_VA, C_VA @ B_VA
    kx = C_VA @ A_VA @ A_VA + LAM * C_VA @ A_VA
    ku = C_VA @ A_VA @ B_VA + LAM * CB
    sx = C_VA @ A_VA + LAM * C_VA
    nu = lambda e: RHO * e / (abs(e) + EPS)  # noqa: E731

    def rhs(_t, s, omega):
        e = y - s[0]
        return [CA @ x + CB * (s[1] + nu(e)) + BETA * e, omega / CB]

    s = np.array([y, 0.0])
    t, out = t0, []
    while t < T - 1e-12:
        e = y - s[0]
        dhat = BETA * e / CB + nu(e)
        shat = sx @ x + CB * (s[1] + dhat)
        omega = -kx @ x - ku * s[1] - K * np.sign(shat)
        sol = solve_ivp(rhs, (t, t + period), s, args=(omega,), method="Radau", rtol=1e-12, atol=1e-12)
        t, s = t + period, sol.y[:, -1]
        out.append((t, *s))
    return np.array(out)


def test_controller_with_held_inputs_against_section2(etsmc_fmu):
    x, y, period, T = np.array([0.2, -0.1]), 0.01, 0.05, 0.5
    ref = section2_held(x, y, T, period)
    r = simulate_fmu(str(etsmc_fmu), fmi_type="ModelExchange", stop_time=T, output_interval=period,
                     relative_tolerance=1e-10,
                     start_values={"x[1]": x[0], "x[2]": x[1], "y": y, "trigger": 1, "samplePeriod": period},
                     output=["yhat", "u", "eventCount"])
    got = {round(row["time"], 9): row for row in r}
    for t, yhat, u in ref:
        row = got[round(t, 9)]
        assert row["yhat"] == pytest.approx(yhat, rel=1e-6, abs=1e-8), t
        assert row["u"] == pytest.approx(u, rel=1e-6, abs=1e-8), t
    assert r["eventCount"][-1] == round(T / period) + 1


# ------------------------------------------------------------------------------------------
def test_estimate_sampling_fires_again_after_exactly_tau_min(etsmc_fmu):
    """g |e(t_k)| > gamma right after an event: the rule still holds, the dwell holds it
    off, and the time event at t_k + tauMin fires at once; each event settles in one call."""
    tau = 1e-3
    c = Me(etsmc_fmu)
    try:
        c.init({"x[1]": 0.0, "x[2]": 0.0, "y": 0.0, "tauMin": tau})   # yhat' = 0, u' = 0
        info = c.fmu.newDiscreteStates()
        assert info[0] is False or info[0] == 0                      # settled
        assert info[4] and info[5] == pytest.approx(tau)              # the dwell's end
        assert c.integer("eventCount") == 1
        c.fmu.enterContinuousTimeMode()
        assert c.indicators()[0] > 0                                  # held by the dwell
        t1 = 0.01
        c.fmu.setTime(t1)
        c.set({"y": 0.01})                                            # g |e| = 5.25 > gamma = 1
        g, gamma = c.real("g", "gamma")
        assert c.indicators()[0] == pytest.approx(-(g * 0.01 - gamma))
        c.fmu.enterEventMode()
        info = c.fmu.newDiscreteStates()
        assert c.integer("eventCount") == 2
        assert not info[0] and info[4] and info[5] == t1 + tau
        e_k = c.real("e")[0]
        assert g * abs(e_k) > gamma                                  # f(t_k+) > 0
        c.fmu.enterContinuousTimeMode()
        assert c.indicators()[0] == pytest.approx(gamma)              # dwell: armed at t_k + tauMin
        c.fmu.setTime(info[5])
        c.fmu.enterEventMode()
        info = c.fmu.newDiscreteStates()
        assert not info[0]
        assert c.integer("eventCount") == 3
        assert c.real("interEventTime")[0] == (t1 + tau) - t1
        again = c.fmu.newDiscreteStates()                            # nothing left at this instant
        assert c.integer("eventCount") == 3 and not again[0]
    finally:
        c.free()


@pytest.mark.parametrize("values,parameter,reason", [
    ({"tauMin": 0.0}, "tauMin", "Zeno"),                                       # estimateSampling
    ({"tauMin": 0.0, "trigger": 4}, "tauMin", "Zeno"),                         # intermittent
    ({"samplePeriod": 0.0, "trigger": 1}, "samplePeriod", "every instant"),    # periodic
])
def test_model_exchange_refusals(etsmc_fmu, values, parameter, reason):
    log = []
    with pytest.raises(Exception):
        simulate_fmu(str(etsmc_fmu), fmi_type="ModelExchange", stop_time=0.1, start_values=values,
                     logger=M.python_logger_for(log))
    errors = " | ".join(r.message for r in log if r.status >= ERROR)
    assert "fmi2ExitInitializationMode" in errors and f"{parameter} = 0" in errors and reason in errors, errors


def test_output_sampling_allows_tau_min_zero(etsmc_fmu):
    r = simulate_fmu(str(etsmc_fmu), fmi_type="ModelExchange", stop_time=0.1,
                     start_values={"tauMin": 0.0, "trigger": 2, "y": 0.1}, output=["eventCount"])
    assert r["eventCount"][-1] >= 1


def test_co_simulation_keeps_tau_min_zero(etsmc_fmu):
    r = simulate_fmu(str(etsmc_fmu), fmi_type="CoSimulation", stop_time=0.01, output_interval=1e-3,
                     start_values={"tauMin": 0.0}, output=["eventCount"])
    assert r["eventCount"][-1] >= 1


# ------------------------------------------------------------------------------------------
# The Model Exchange state machine (FMI 2.0.4, section 3.2.3), written here from the
# standard: the states each call is allowed in.
STATES = ["instantiated", "initialization mode", "event mode", "continuous-time mode", "terminated"]
ALLOWED = {
    "fmi2EnterEventMode": {"event mode", "continuous-time mode"},
    "fmi2NewDiscreteStates": {"event mode"},
    "fmi2EnterContinuousTimeMode": {"event mode"},
    "fmi2CompletedIntegratorStep": {"continuous-time mode"},
    "fmi2SetTime": {"event mode", "continuous-time mode"},
    "fmi2SetContinuousStates": {"continuous-time mode"},
    "fmi2GetDerivatives": {"initialization mode", "event mode", "continuous-time mode", "terminated"},
    "fmi2GetEventIndicators": {"initialization mode", "event mode", "continuous-time mode", "terminated"},
    "fmi2GetContinuousStates": {"initialization mode", "event mode", "continuous-time mode", "terminated"},
    "fmi2GetNominalsOfContinuousStates": {"instantiated", "event mode", "continuous-time mode", "terminated"},
    "fmi2ExitInitializationMode": {"initialization mode"},
    "fmi2EnterInitializationMode": {"instantiated"},
    "fmi2Terminate": {"event mode", "continuous-time mode"},
    "fmi2DoStep": set(),
    "fmi2GetReal": {"initialization mode", "event mode", "continuous-time mode", "terminated"},
}


def _reach(c: Me, state: str):
    steps = STATES.index(state)
    if steps >= 1:
        c.fmu.setupExperiment(startTime=0.0)
        c.fmu.enterInitializationMode()
    if steps >= 2:
        c.fmu.exitInitializationMode()
    if state == "continuous-time mode":
        c.fmu.newDiscreteStates()
        c.fmu.enterContinuousTimeMode()
    if state == "terminated":
        c.fmu.terminate()


def _raw_do_step(f):
    """fmi2DoStep of the binary (fmpy's FMU2Model does not wrap it)."""
    do_step = f.dll.fmi2DoStep
    do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    do_step.restype = ctypes.c_int
    return do_step


def _call(c: Me, function: str):
    f, comp = c.fmu, c.fmu.component
    nx, nz = c.nx, max(c.nz, 1)
    x = (ctypes.c_double * max(nx, 1))()
    z = (ctypes.c_double * nz)()
    b1, b2 = ctypes.c_int(0), ctypes.c_int(0)
    calls = {
        "fmi2EnterEventMode": lambda: f.fmi2EnterEventMode(comp),
        "fmi2NewDiscreteStates": lambda: f.fmi2NewDiscreteStates(comp, ctypes.byref(fmi2EventInfo())),
        "fmi2EnterContinuousTimeMode": lambda: f.fmi2EnterContinuousTimeMode(comp),
        "fmi2CompletedIntegratorStep": lambda: f.fmi2CompletedIntegratorStep(comp, 0, ctypes.byref(b1),
                                                                             ctypes.byref(b2)),
        "fmi2SetTime": lambda: f.fmi2SetTime(comp, 0.0),
        "fmi2SetContinuousStates": lambda: f.fmi2SetContinuousStates(comp, x, nx),
        "fmi2GetDerivatives": lambda: f.fmi2GetDerivatives(comp, x, nx),
        "fmi2GetEventIndicators": lambda: f.fmi2GetEventIndicators(comp, z, c.nz),
        "fmi2GetContinuousStates": lambda: f.fmi2GetContinuousStates(comp, x, nx),
        "fmi2GetNominalsOfContinuousStates": lambda: f.fmi2GetNominalsOfContinuousStates(comp, x, nx),
        "fmi2ExitInitializationMode": lambda: f.fmi2ExitInitializationMode(comp),
        "fmi2EnterInitializationMode": lambda: f.fmi2EnterInitializationMode(comp),
        "fmi2Terminate": lambda: f.fmi2Terminate(comp),
        "fmi2DoStep": lambda: _raw_do_step(f)(comp, 0.0, 1e-3, 0),
        "fmi2GetReal": lambda: f.fmi2GetReal(comp, (ctypes.c_uint * 1)(0), 1, x),
    }
    try:
        return calls[function]() or 0
    except FMICallException as e:
        return e.status


@pytest.mark.parametrize("name", ["etsmc", "lti_plant"])
def test_model_exchange_calls_outside_their_states(name):
    path = fmu_file(name, 2)
    checked = 0
    for function, allowed in ALLOWED.items():
        for state in STATES:
            c = Me(path, "sm")
            try:
                _reach(c, state)
                n = len(c.log)
                status = _call(c, function)
                if state in allowed:
                    assert status in (0, 1), (function, state, status, c.errors(n))
                else:
                    checked += 1
                    assert status == ERROR, (function, state, status)
                    text = " | ".join(c.errors(n))
                    assert function in text and f"state {state}" in text, (function, state, text)
            finally:
                c.free()
    assert checked > 40


# ------------------------------------------------------------------------------------------
def _euler_with_events(c: Me, t, h, steps, y_of_t):
    """A small fixed-step master for one FMU: forward Euler, event mode at every sign change
    of the indicator and at every time event. Returns the trajectory (states, count)."""
    out = []
    nxt = None
    for _ in range(steps):
        d = c.derivatives()
        s = c.states() + h * d
        t += h
        c.fmu.setTime(t)
        c.set_states(s)
        c.set({"y": y_of_t(t)})
        c.fmu.completedIntegratorStep()
        if c.indicators()[0] <= 0 or (nxt is not None and t >= nxt):
            c.fmu.enterEventMode()
            info = c.fmu.newDiscreteStates()
            nxt = info[5] if info[4] else None
            c.fmu.enterContinuousTimeMode()
        out.append((*c.states(), c.integer("eventCount"), *c.real("omega", "e", "shat")))
    return t, np.array(out)


def test_model_exchange_state_round_trip_is_bit_identical(etsmc_fmu):
    y_of_t = lambda t: 0.8 * np.cos(7.0 * t)  # noqa: E731
    c = Me(etsmc_fmu)
    try:
        c.init({"x[1]": 1.0, "x[2]": 0.0, "y": 0.8})
        c.fmu.newDiscreteStates()
        c.fmu.enterContinuousTimeMode()
        t, _ = _euler_with_events(c, 0.0, 1e-4, 500, y_of_t)
        state = c.fmu.getFMUstate()
        blob = c.fmu.serializeFMUstate(state)
        _, first = _euler_with_events(c, t, 1e-4, 2000, y_of_t)
        assert first[-1, 2] > first[0, 2]                 # events happened on the way
        c.fmu.setFMUstate(state)
        _, again = _euler_with_events(c, t, 1e-4, 2000, y_of_t)
        restored = c.fmu.deSerializeFMUstate(blob)
        c.fmu.setFMUstate(restored)
        _, third = _euler_with_events(c, t, 1e-4, 2000, y_of_t)
        assert first.tobytes() == again.tobytes() == third.tobytes()
        c.fmu.freeFMUstate(state)
        c.fmu.freeFMUstate(restored)
        # The state remembers its interface: a Co-Simulation instance refuses it.
        cs = M.Slave(etsmc_fmu)
        try:
            n = len(cs.log)
            with pytest.raises(FMICallException):
                cs.fmu.setFMUstate(cs.fmu.deSerializeFMUstate(blob))
            errors = [r.message for r in cs.log[n:] if r.status >= ERROR]
            assert any("Model Exchange" in m and "fmi2SetFMUstate" in m for m in errors), errors
        finally:
            cs.free()
    finally:
        c.free()


def test_getters_are_pure(etsmc_fmu):
    """Derivatives, indicators, outputs and nominals: any order, repeatedly, same values."""
    c = Me(etsmc_fmu)
    try:
        c.init({"x[1]": 1.0, "x[2]": 0.0, "y": 0.8})
        c.fmu.newDiscreteStates()
        c.fmu.enterContinuousTimeMode()
        c.fmu.setTime(0.3)
        c.set_states([0.5, 2.0])
        c.set({"y": 0.9})
        first = (c.derivatives().tobytes(), c.indicators().tobytes(), c.real("e", "shat", "dhat", "u"))
        for _ in range(3):
            c.real("yhat", "shat")
            c.indicators()
            assert (c.derivatives().tobytes(), c.indicators().tobytes(),
                    c.real("e", "shat", "dhat", "u")) == first
        assert c.real("u", "yhat") == [2.0, 0.5]
        e = 0.9 - 0.5
        assert c.real("e")[0] == e
        assert c.real("der(u)")[0] == c.derivatives()[1]
    finally:
        c.free()
