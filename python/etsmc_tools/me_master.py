"""Closed-loop Model Exchange master: controller and plant FMUs integrated together as one ODE.

``python -m etsmc_tools.me_master --example va --mode estimateSampling --tau-min 1e-3``

Both FMUs are instantiated in Model Exchange, FMI 2.0 (``fmpy.fmi2.FMU2Model``) or FMI 3.0
(``fmpy.fmi3.FMU3Model``, by the version the archive declares; the fmi2 function names below
stand for their fmi3 counterparts, ``fmi3UpdateDiscreteStates`` for ``fmi2NewDiscreteStates``),
and integrated as ONE ODE in the state vector [x (plant), yhat, u (controller)] with root finding on the
controller's event indicators (semantics section 10), by SUNDIALS CVODE (BDF, dense Newton,
through fmpy's bindings ``fmpy.sundials``; the default) or scipy's Radau IIA (``solver=
"radau"``, for the smallest global error), see :mod:`etsmc_tools.me_solvers`:

* every right-hand-side and root evaluation sets the time and the states of both FMUs, hands
  the controller's ``u`` to the plant and the plant's ``x``, ``y`` to the controller (no
  algebraic loop: u is a state and y = C x), then reads the derivatives / event indicators;
* the solver takes one accepted step at a time, its stop time at the next time event (the
  FMUs' ``nextEventTime``) or the end time: after EVERY accepted step both FMUs get
  ``fmi2CompletedIntegratorStep``;
* at a time event, a state event (a sign change of an event indicator, located by the solver
  inside the step) or a step event both FMUs enter event mode and ``fmi2NewDiscreteStates``
  is called until neither needs more, then continuous-time mode and the solver restarts;
* the end time is not a monitoring instant: an event due exactly at it is not taken (as in
  the co-simulation masters, which run no trigger check at the last point).

:func:`run_me` / :func:`run_me_params` return the arrays of the co-simulation masters
(:func:`etsmc_tools.master.run_coupled`): one row per output-grid point (states interpolated
by the solver's dense output at the point, outputs read from the FMUs there) and one row per event
(the values right after the event iteration), sorted by time; ``event_index`` are the event
rows; ``clock_ticks`` the times of the event modes in which the controller's output clock
``event`` ticked (read with ``fmi3GetClock`` after the event iteration; FMI 3.0 only, empty
for FMI 2.0).  ``meta`` adds the solver statistics (accepted steps, right-hand sides, root returns,
time / state / step events, the largest number of fmi2NewDiscreteStates calls an event took).
"""

from __future__ import annotations

import argparse
import ctypes
import functools
import json
import math
import pathlib
import sys
import time as _time
from ctypes import POINTER, byref

import numpy as np
from fmpy.fmi2 import FMU2Model, fmi2EventInfo, fmi2Real
from fmpy.fmi3 import FMU3Model, fmi3Boolean, fmi3Float64

from .coupling import _vrs
from .example_runs import run_example
from .examples import TRIGGER_MODES
from .master import (_COUNTER, _LOGS, _NAMES, InstantiateError, LogRecord, _sx, expand_params, fmu_path,
                     load, make_callbacks, terminate_and_free)
from .me_solvers import SOLVERS, Cvode, RadauStepper


class MEModel:
    """An instantiated Model Exchange FMU, FMI 2.0 (``fmpy.fmi2.FMU2Model``) or FMI 3.0
    (``fmpy.fmi3.FMU3Model``, the structural parameter ``n`` set in configuration mode):
    values by name, a captured log (``.log``), and the raw functions of its version bound to
    preallocated arrays for the hot loop (:meth:`bind`)."""

    def __init__(self, path, instance_name: str, logging_on: bool = False, n: int | None = None):
        self.path = pathlib.Path(path)
        self.md, self.unzipdir = load(self.path)
        if self.md.modelExchange is None:
            raise ValueError(f"{self.path} has no <ModelExchange> element")
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.key = next(_COUNTER)
        self.name = instance_name
        self.log: list[LogRecord] = []
        _LOGS[self.key] = self.log
        _NAMES[self.name] = self.log
        Model = FMU3Model if self.fmi3 else FMU2Model
        self.fmu = Model(guid=self.md.guid, unzipDirectory=self.unzipdir,
                         modelIdentifier=self.md.modelExchange.modelIdentifier,
                         instanceName=self.name)
        self._freed = False
        try:
            if self.fmi3:
                self.fmu.instantiate(loggingOn=logging_on, logMessage=self._log3)
            else:
                self.callbacks = make_callbacks(self.key)
                self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)
        except Exception as exc:
            self._forget()
            self.fmu.freeLibrary()
            self._freed = True
            raise InstantiateError(f"{self._fn('Instantiate')}({self.name!r}, ModelExchange) failed: "
                                   f"{exc}. Log: {'; '.join(r.message for r in self.log)}",
                                   self.log) from exc
        self.c = self.fmu.component
        if self.fmi3:
            structural = self.vars.get("n")
            if n is not None and structural is not None and structural.causality == "structuralParameter":
                self.fmu.enterConfigurationMode()
                self.fmu.setUInt64([self.vr["n"]], [n])
                self.fmu.exitConfigurationMode()
            self.nx = self.fmu.getNumberOfContinuousStates()
            self.nz = self.fmu.getNumberOfEventIndicators()
            self._update = (fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Boolean(),
                            fmi3Boolean(), fmi3Float64())
        else:
            self.nx = len(self.md.derivatives)
            self.nz = int(self.md.numberOfEventIndicators or 0)
            self.event_info = fmi2EventInfo()
        self.new_states_needed = self.terminate = False
        self.next_event_time = math.inf
        # FMI 3.0: the output clocks (the controller's "event", docs/fmi3.md)
        self.clocks = [v.valueReference for v in self.md.modelVariables
                       if v.type == "Clock" and v.causality == "output"] if self.fmi3 else []

    def clock_ticked(self) -> bool:
        """In event mode: whether an output clock of the FMU is active (fmi3GetClock, which
        deactivates it); False for an FMU without clocks."""
        return bool(self.clocks) and any(self.fmu.getClock(self.clocks))

    def _log3(self, env, status, category, message):
        self.log.append(LogRecord(int(status), category.decode(), message.decode(), self.name))

    def _fn(self, name: str) -> str:
        """The name of an FMI function in this FMU's version ("fmi2" or "fmi3" + name)."""
        return ("fmi3" if self.fmi3 else "fmi2") + name

    def _forget(self):
        _LOGS.pop(self.key, None)
        _NAMES.pop(self.name, None)

    def value_refs(self, names):
        """The value references of scalar ``names``: in FMI 3.0 ``x[1]`` ... ``x[n]`` are the
        elements of the array ``x``, one value reference."""
        return _vrs(self.vr, names, self.fmi3)

    def bind(self, function: str, vrs, values, count: int, integer: bool = False):
        """The raw Get/Set function ``function`` ("Get" or "Set") of the Real (FMI 3.0:
        Float64) or, with ``integer``, Integer (Int32) values on ``vrs`` and the array
        ``values`` of ``count`` values, as a function of no arguments returning the status."""
        ty = ("Int32" if self.fmi3 else "Integer") if integer else ("Float64" if self.fmi3 else "Real")
        f = self.fmu._functions[self._fn(function + ty)]
        if self.fmi3:
            return functools.partial(f, self.c, vrs, len(vrs), values, count)
        return functools.partial(f, self.c, vrs, len(vrs), values)

    def raw(self, name: str):
        """The raw function ``name`` of this FMU's version (``SetTime`` -> fmi2SetTime /
        fmi3SetTime; ``GetDerivatives`` is fmi3GetContinuousStateDerivatives in FMI 3.0)."""
        if self.fmi3 and name == "GetDerivatives":
            name = "GetContinuousStateDerivatives"
        return self.fmu._functions[self._fn(name)]

    def _typ(self, name):
        t = self.vars[name].type
        return {"Enumeration": "Integer", "Float64": "Real", "Int32": "Integer"}.get(t, t)

    def set(self, values: dict):
        for name, val in values.items():
            typ, vr = self._typ(name), [self.vr[name]]
            if typ == "Real" and self.fmi3:
                self.fmu.setFloat64(vr, [float(v) for v in np.asarray(val, float).reshape(-1)])
            elif typ == "Real":
                self.fmu.setReal(vr, [float(val)])
            elif typ == "Integer":
                (self.fmu.setInt32 if self.fmi3 else self.fmu.setInteger)(vr, [int(val)])
            elif typ == "Boolean":
                self.fmu.setBoolean(vr, [bool(val)])
            else:
                self.fmu.setString(vr, [str(val)])

    def set_params(self, params: dict):
        if self.fmi3:
            self.set({k: TRIGGER_MODES[v] if k == "trigger" and isinstance(v, str) else v
                      for k, v in params.items()})
        else:
            self.set(expand_params(params, self.md))

    def get(self, name):
        typ, vr = self._typ(name), [self.vr[name]]
        if self.fmi3:
            return {"Real": self.fmu.getFloat64, "Integer": self.fmu.getInt32,
                    "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[typ](vr)[0]
        return {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[typ](vr)[0]

    def enter_initialization(self, tolerance: float, start: float, stop: float):
        if self.fmi3:
            self.fmu.enterInitializationMode(tolerance=tolerance, startTime=start, stopTime=stop)
        else:
            self.fmu.setupExperiment(tolerance=tolerance, startTime=start, stopTime=stop)
            self.fmu.enterInitializationMode()

    def new_discrete_states(self) -> bool:
        """fmi2NewDiscreteStates / fmi3UpdateDiscreteStates: whether more are needed (the
        next time event and terminateSimulation in :attr:`next_event_time`, :attr:`terminate`)."""
        if self.fmi3:
            need, term, _, _, defined, when = self._update
            self.fmu.fmi3UpdateDiscreteStates(self.c, *(byref(v) for v in self._update))
            self.new_states_needed, self.terminate = bool(need.value), bool(term.value)
            self.next_event_time = float(when.value) if defined.value else math.inf
        else:
            ei = self.event_info
            self.fmu.fmi2NewDiscreteStates(self.c, byref(ei))
            self.new_states_needed, self.terminate = bool(ei.newDiscreteStatesNeeded), bool(ei.terminateSimulation)
            self.next_event_time = float(ei.nextEventTime) if ei.nextEventTimeDefined else math.inf
        return self.new_states_needed

    def next_time_event(self) -> float:
        return self.next_event_time

    def free(self):
        if not self._freed:
            self._freed = True
            terminate_and_free(self.fmu)
            self._forget()


class _Loop:
    """The coupled evaluation of both FMUs at (t, z) and the recorded rows."""

    def __init__(self, ctrl: MEModel, plant: MEModel, n: int):
        self.ctrl, self.plant, self.n = ctrl, plant, n
        self.C, self.P = ctrl.fmu, plant.fmu
        self.cc, self.pc = ctrl.c, plant.c
        p_out = [f"x[{i + 1}]" for i in range(n)] + ["y"]
        self.xy = (fmi2Real * (n + 1))()
        self.u = (fmi2Real * 1)()
        self.nxp, self.nxc = plant.nx, ctrl.nx
        self.nz = ctrl.nz + plant.nz
        self.rec_c = ["u", "yhat", "e", "dhat", "shat", "omega", "interEventTime", "nextEventTime", "zenoBound"]
        self.rec_cv = (fmi2Real * len(self.rec_c))()
        self.rec_pv = (fmi2Real * (n + 2))()
        self.rows: dict[str, list] = {k: [] for k in ("t", "x", "y", "d", "trig", "ec", *self.rec_c)}
        # the hot loop calls the C functions directly, bound to their arrays (fmpy's wrappers
        # add a Python frame and a status check per call; _ok checks the status here)
        self.get_u = ctrl.bind("Get", ctrl.value_refs(["u"]), self.u, 1)
        self.set_u = plant.bind("Set", plant.value_refs(["u"]), self.u, 1)
        self.get_xy = plant.bind("Get", plant.value_refs(p_out), self.xy, n + 1)
        self.set_xy = ctrl.bind("Set", ctrl.value_refs(p_out), self.xy, n + 1)
        self.get_rec_c = ctrl.bind("Get", ctrl.value_refs(self.rec_c), self.rec_cv, len(self.rec_c))
        self.ec = (ctypes.c_int32 * 1)()
        self.get_ec = ctrl.bind("Get", ctrl.value_refs(["eventCount"]), self.ec, 1, integer=True)
        self.get_rec_p = plant.bind("Get", plant.value_refs(p_out + ["d"]), self.rec_pv, n + 2)
        self.raw = {f"{side}_{key}": m.raw(name) for side, m in (("c", ctrl), ("p", plant))
                    for key, name in (("time", "SetTime"), ("states", "SetContinuousStates"),
                                      ("der", "GetDerivatives"), ("ind", "GetEventIndicators"))}
        self.event_rows: list[int] = []

    def exchange(self, t: float, zp) -> None:
        """time, states (zp: pointer to [x, yhat, u]) and the coupling u -> plant, x, y -> ctrl."""
        f, cc, pc = self.raw, self.cc, self.pc
        if t is not None:
            _ok(f["c_time"](cc, t), self.ctrl, "SetTime")
            _ok(f["p_time"](pc, t), self.plant, "SetTime")
        if zp is not None:
            _ok(f["p_states"](pc, zp, self.nxp), self.plant, "SetContinuousStates")
            _ok(f["c_states"](cc, _offset(zp, self.nxp), self.nxc), self.ctrl, "SetContinuousStates")
        _ok(self.get_u(), self.ctrl, "Get u")
        _ok(self.set_u(), self.plant, "Set u")
        _ok(self.get_xy(), self.plant, "Get x, y")
        _ok(self.set_xy(), self.ctrl, "Set x, y")

    def derivatives(self, dp) -> None:
        f = self.raw
        _ok(f["p_der"](self.pc, dp, self.nxp), self.plant, "GetDerivatives")
        _ok(f["c_der"](self.cc, _offset(dp, self.nxp), self.nxc), self.ctrl, "GetDerivatives")

    def indicators(self, gp) -> None:
        if self.ctrl.nz:
            _ok(self.raw["c_ind"](self.cc, gp, self.ctrl.nz), self.ctrl, "GetEventIndicators")
        if self.plant.nz:
            _ok(self.raw["p_ind"](self.pc, _offset(gp, self.ctrl.nz), self.plant.nz), self.plant,
                "GetEventIndicators")

    def get_states(self, zp) -> None:
        self.plant.raw("GetContinuousStates")(self.pc, zp, self.nxp)
        self.ctrl.raw("GetContinuousStates")(self.cc, _offset(zp, self.nxp), self.nxc)

    def nominals(self, zp) -> None:
        self.plant.raw("GetNominalsOfContinuousStates")(self.pc, zp, self.nxp)
        self.ctrl.raw("GetNominalsOfContinuousStates")(self.cc, _offset(zp, self.nxp), self.nxc)

    def record(self, t: float, event: bool) -> None:
        """one row from the FMUs' current outputs (the exchange at t must have been done)."""
        self.get_rec_p()
        self.get_rec_c()
        r = self.rows
        if event:
            self.event_rows.append(len(r["t"]))
        r["t"].append(t)
        pv = list(self.rec_pv)
        r["x"].append(pv[: self.n])
        r["y"].append(pv[self.n])
        r["d"].append(pv[self.n + 1])
        for k, v in zip(self.rec_c, self.rec_cv):
            r[k].append(v)
        self.get_ec()
        r["ec"].append(int(self.ec[0]))
        r["trig"].append(event)


class FMUCallError(RuntimeError):
    """An fmi2 function returned fmi2Error or worse; the message has the FMU's last log line."""


def _ok(status: int, model: MEModel, call: str) -> None:
    """Raises :class:`FMUCallError` when ``call`` (a function name without its version
    prefix, or what a bound Get/Set moves) returned Error or worse."""
    if status > 1:
        last = model.log[-1].message if model.log else "(nothing logged)"
        raise FMUCallError(f"{model.name}: {model._fn(call) if ' ' not in call else call} "
                           f"returned status {status}: {last}")


def _offset(p, k: int):
    """p + k for a POINTER(c_double)."""
    if k == 0:
        return p
    return ctypes.cast(ctypes.addressof(p.contents) + 8 * k, POINTER(fmi2Real))


def run_me_params(ctrl_params: dict, plant_params: dict, T: float, rtol: float = 1e-8,
                  atol: float | None = None, output_interval: float = 1e-3, t0: float = 0.0,
                  max_step: float = math.inf, ctrl_path=None, plant_path=None,
                  logging_on: bool = False, max_events: int = 50_000_000,
                  solver: str = "cvode") -> dict:
    """Simulate the closed loop in Model Exchange over [t0, t0 + T] (see the module docstring).

    ``solver``: ``"cvode"`` (SUNDIALS CVODE, BDF; the default and the faster) or ``"radau"``
    (scipy's Radau IIA; the smaller global error at tight tolerances), see
    :mod:`etsmc_tools.me_solvers`; ``rtol``: its relative tolerance; ``atol``: absolute
    tolerance of every state (default rtol times the FMUs' state nominals, as fmpy does);
    ``output_interval``: spacing of the grid rows; ``max_step``: the solver's largest step
    (default: no limit). The solver sees an event indicator only at its step ends and inside
    steps whose ends differ in sign: a threshold crossing that goes back within one step is
    missed. In Section V-A output sampling, f exceeds 0 by 6e-4 for half a millisecond at
    t = 1.764 s; CVODE at rtol 1e-14 and atol 1e-18 stepped over it with no limit, and found
    it with max_step = 1e-3. Limit the step where every event instant matters (a step limit
    costs time at loose tolerances, where the steps are long)."""
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, not {solver!r}")
    wall0 = _time.perf_counter()
    n = len(np.asarray(plant_params["x0"]).reshape(-1))
    t_end = t0 + T
    ctrl = MEModel(ctrl_path or fmu_path("etsmc"), "controller", logging_on, n)
    plant = MEModel(plant_path or fmu_path("lti_plant"), "plant", logging_on, n)
    stats = {"steps": 0, "roots": 0, "time_events": 0, "state_events": 0,
             "step_events": 0, "spurious_roots": 0, "max_iterations": 0}
    integrator = None
    clock_ticks: list[float] = []
    try:
        for m, p in ((plant, plant_params), (ctrl, ctrl_params)):
            m.set_params(p)
            m.enter_initialization(rtol, t0, t_end)
        loop = _Loop(ctrl, plant, n)
        nz = loop.nz
        nx = plant.nx + ctrl.nx
        # plant first: its x(t0), y(t0) are the controller's inputs when it leaves initialization
        plant.fmu.exitInitializationMode()
        loop.exchange(None, None)
        ctrl.fmu.exitInitializationMode()

        def event_iteration(t):
            """both FMUs are in event mode at t: fmi2NewDiscreteStates until settled."""
            it = 0
            while True:
                loop.exchange(t, None)
                it += 1
                need = ctrl.new_discrete_states() | plant.new_discrete_states()
                if ctrl.terminate or plant.terminate:
                    raise RuntimeError(f"an FMU asked to terminate at t = {t}")
                if not need:
                    break
                if it > 100:
                    raise RuntimeError(f"event iteration at t = {t} did not settle in 100 calls")
            stats["max_iterations"] = max(stats["max_iterations"], it)
            loop.exchange(t, None)
            if ctrl.clock_ticked():
                clock_ticks.append(t)

        event_iteration(t0)
        for m in (ctrl, plant):
            m.fmu.enterContinuousTimeMode()
        loop.exchange(t0, None)
        loop.record(t0, True)          # event 1 at t0

        z = np.empty(nx)
        zp = z.ctypes.data_as(POINTER(fmi2Real))
        loop.get_states(zp)
        abstol = np.empty(nx)
        if atol is None:
            loop.nominals(abstol.ctypes.data_as(POINTER(fmi2Real)))
            abstol *= rtol
        else:
            abstol[:] = atol

        def rhs(t, yp, dp):
            loop.exchange(t, yp)
            loop.derivatives(dp)

        def roots(t, yp, gp):
            loop.exchange(t, yp)
            loop.indicators(gp)

        Stepper = Cvode if solver == "cvode" else RadauStepper
        integrator = Stepper(rhs, roots, t0, z, nz, rtol, abstol, max_step)
        grid = t0 + output_interval * np.arange(1, int(math.floor(T / output_interval + 1e-9)) + 1)
        gi = 0
        t = t0
        t_event = min(ctrl.next_time_event(), plant.next_time_event())
        eps_t = 1e-12 * max(1.0, abs(t_end))
        while t < t_end - eps_t and stats["time_events"] + stats["state_events"] < max_events:
            tstop = min(t_event, t_end)
            t_prev = t
            t, kind = integrator.step(tstop)
            stats["steps"] += 1
            # grid rows passed by this step: the solver's interpolant, outputs from the FMUs there
            while gi < grid.size and grid[gi] <= t + (0.0 if kind != "tstop" else eps_t):
                tg = min(float(grid[gi]), t)
                if tg > t_prev or (tg == t_prev and gi == 0 and tg > t0):
                    zg = integrator.interpolate(tg)
                    loop.exchange(tg, zg.ctypes.data_as(POINTER(fmi2Real)))
                    loop.record(tg, False)
                gi += 1
            z[:] = integrator.z
            loop.exchange(t, zp)
            step_event = False
            for m in (ctrl, plant):
                enter, terminate = m.fmu.completedIntegratorStep()
                step_event |= bool(enter)
                if terminate:
                    raise RuntimeError(f"{m.name} asked to terminate at t = {t}")
            state_event = kind == "root"
            time_event = kind == "tstop" and t >= t_event - eps_t and t < t_end - eps_t
            if state_event:
                stats["roots"] += 1
            if not (state_event or time_event or step_event):
                continue
            count_before = ctrl.get("eventCount")
            for m in (ctrl, plant):
                m.fmu.enterEventMode()
            event_iteration(t)
            for m in (ctrl, plant):
                m.fmu.enterContinuousTimeMode()
            fired = ctrl.get("eventCount") > count_before
            stats["time_events"] += int(time_event)
            stats["state_events"] += int(state_event and not time_event)
            stats["step_events"] += int(step_event)
            stats["spurious_roots"] += int(state_event and not fired)
            loop.get_states(zp)
            loop.exchange(t, zp)
            if fired:
                loop.record(t, True)
            t_event = min(ctrl.next_time_event(), plant.next_time_event())
            integrator.reinit(t, z)
        stats["rhs"] = integrator.rhs_count
        consts = {k: ctrl.get(k) for k in ("CB", "g", "sBand")}
        consts["normA"] = float(np.linalg.norm(np.asarray(ctrl_params["A"], float), 2))
    finally:
        if integrator is not None:
            integrator.close()
        ctrl_log, plant_log = list(ctrl.log), list(plant.log)
        ctrl.free()
        plant.free()
    r = loop.rows
    tt = np.asarray(r["t"])
    ev = np.asarray(loop.event_rows, np.int64)
    sx = _sx(ctrl_params)
    X = np.asarray(r["x"]).reshape(-1, n)
    U, D = np.asarray(r["u"]), np.asarray(r["d"])
    ZB = np.asarray(r["zenoBound"])
    out = {"t": tt, "x": X, "y": np.asarray(r["y"]), "u": U, "d": D,
           "s": X @ sx + consts["CB"] * (U + D),
           "triggered": np.asarray(r["trig"], bool), "eventCount": np.asarray(r["ec"], np.int64),
           "event_times": tt[ev], "event_zeno": ZB[ev], "event_index": ev,
           "clock_ticks": np.asarray(clock_ticks)}
    for k in ("yhat", "e", "dhat", "shat", "omega", "interEventTime", "nextEventTime", "zenoBound"):
        out[k] = np.asarray(r[k])
    for k in ("e", "dhat", "shat"):
        out[k + "_out"] = out[k]
    out["meta"] = {"source": "fmu", "interface": "ModelExchange", "master": "me", "T": T,
                   "h": output_interval, "rtol": rtol, "atol": atol, "mode": ctrl_params.get("trigger"),
                   "wall": _time.perf_counter() - wall0, "solver": solver, **stats,
                   "ctrl_params": dict(ctrl_params), "plant_params": dict(plant_params),
                   "constants": consts, "ctrl_log": ctrl_log, "plant_log": plant_log}
    return out


ME_DEFAULTS = {"tauMin": 1e-3, "samplePeriod": 1e-3}


def run_me_example(run_params, example: str, mode: str, T: float | None, overrides: dict | None,
                   **kw) -> dict:
    """A Model Exchange run of an example through ``run_params`` (:func:`run_me_params` or the
    native loop's), parameters as :func:`etsmc_tools.examples.example_params`, changed through
    ``overrides``.  Unless overridden, tauMin is the FMU's default 1e-3 s (the examples'
    co-simulation parameter sets keep tauMin = 0, which Model Exchange refuses for
    estimateSampling and intermittent) and periodic runs every samplePeriod = 1e-3 s."""
    return run_example(run_params, example, mode, {**ME_DEFAULTS, **(overrides or {})}, T, **kw)


def run_me(example: str = "va", mode: str = "estimateSampling", T: float | None = None,
           overrides: dict | None = None, **kw) -> dict:
    """Model Exchange run of an example through fmpy (see :func:`run_me_example`)."""
    return run_me_example(run_me_params, example, mode, T, overrides, **kw)


def command_line(prog: str, description: str, run, argv=None, solvers=None) -> int:
    """The command of a Model Exchange loop: one example's run, printed as a JSON summary
    (``solvers``: the choices of ``--solver``, when the loop has more than one)."""
    ap = argparse.ArgumentParser(prog=f"python -m {prog}", description=description.split("\n\n")[0])
    ap.add_argument("--example", choices=["va", "vb"], default="va")
    ap.add_argument("--mode", default="estimateSampling",
                    choices=["periodic", "outputSampling", "estimateSampling", "intermittent"])
    ap.add_argument("--tau-min", type=float, default=None, help="tauMin [s] (default: the FMU's, 1e-3)")
    ap.add_argument("--sample-period", type=float, default=None, help="samplePeriod [s] (periodic; > 0)")
    ap.add_argument("--T", type=float, default=None, help="horizon [s] (default: the example's)")
    if solvers:
        ap.add_argument("--solver", choices=solvers, default=solvers[0],
                        help="cvode (BDF, the faster) or radau (scipy Radau IIA, the smaller global error)")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=None)
    ap.add_argument("--output-interval", type=float, default=1e-3)
    ap.add_argument("--max-step", type=float, default=math.inf, help="largest solver step (default: no limit)")
    ap.add_argument("--ctrl", default=None, help="controller FMU (default: dist/etsmc.fmu)")
    ap.add_argument("--plant", default=None, help="plant FMU (default: dist/lti_plant.fmu)")
    ap.add_argument("--out", default=None, help="write the result arrays to this .npz file")
    a = ap.parse_args(argv)
    over = {}
    if a.tau_min is not None:
        over["tauMin"] = a.tau_min
    if a.sample_period is not None:
        over["samplePeriod"] = a.sample_period
    kw = {"solver": a.solver} if solvers else {}
    r = run(a.example, a.mode, T=a.T, overrides=over, rtol=a.rtol, atol=a.atol,
            output_interval=a.output_interval, ctrl_path=a.ctrl, plant_path=a.plant,
            max_step=a.max_step, **kw)
    m = r["meta"]
    summary = {"example": a.example, "mode": a.mode, "T": m["T"], "tauMin": m["ctrl_params"]["tauMin"], "rtol": a.rtol,
               "events": int(r["event_times"].size), "solver": m["solver"], "steps": m["steps"], "rhs": m["rhs"],
               "state_events": m["state_events"], "time_events": m["time_events"],
               "max_iterations": m["max_iterations"], "wall_s": round(m["wall"], 4)}
    print(json.dumps(summary))
    if a.out:
        np.savez_compressed(a.out, **{k: v for k, v in r.items() if k != "meta"})
    return 0


def main(argv=None) -> int:
    return command_line("etsmc_tools.me_master", __doc__, run_me, argv, solvers=SOLVERS)


if __name__ == "__main__":
    sys.exit(main())
