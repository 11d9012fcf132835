"""The held-input Co-Simulation loop over the FMI 3.0 FMUs (dist/fmi3/, docs/fmi3.md).

``Slave3`` is an ``fmpy.fmi3.FMU3Slave`` instance with parameters by the semantics names
(arrays row-major) and the structural parameter ``n`` set in configuration mode;
:func:`run_held` steps the pair through :class:`etsmc_tools.coupling.Coupling` with u held
over each step, the only coupling FMI 3.0 Co-Simulation offers (it has no input
derivatives): the loop of ``master.run_coupled_params(coupling='hold')``, recording x, y, u
at each communication point and the event count after each step. With ``event_mode=True``
the controller runs in Co-Simulation with event mode (eventModeUsed): after each step that
returns eventHandlingNeeded, and after initialization, the loop enters its event mode, reads
the output clock ``event`` (fmi3GetClock), updates the discrete states until settled and
returns to step mode (docs/fmi3.md, "The clock").
"""

from __future__ import annotations

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave

from . import coupling, master
from .examples import TRIGGER_MODES


def fmi3_path(name: str):
    """dist/fmi3/<name>.fmu (name: 'etsmc' or 'lti_plant')."""
    return master.dist_dir() / "fmi3" / f"{name}.fmu"


class Slave3:
    """An FMI 3.0 Co-Simulation instance with parameters by the semantics names and a
    captured log (``.log``: (status, category, message) tuples)."""

    def __init__(self, path, instance_name: str, n: int | None = None, event_mode: bool = False):
        self.md, unzipdir = master.load(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.vr = {name: v.valueReference for name, v in self.vars.items()}
        self.log = []
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate(eventModeUsed=event_mode, logMessage=self._log)
        self.clocks = [v.valueReference for v in self.md.modelVariables
                       if v.type == "Clock" and v.causality == "output"]
        if n is not None:
            self.fmu.enterConfigurationMode()
            self.fmu.setUInt64([self.vr["n"]], [n])
            self.fmu.exitConfigurationMode()

    def _log(self, env, status, category, message):
        self.log.append((status, category.decode(), message.decode()))

    def set_params(self, params: dict):
        for key, value in params.items():
            v = self.vars[key]
            if key == "trigger" and isinstance(value, str):
                value = TRIGGER_MODES[value]
            if v.type == "Float64":
                flat = np.asarray(value, dtype=float).reshape(-1)
                self.fmu.setFloat64([v.valueReference], [float(x) for x in flat])
            elif v.type == "Int32":
                self.fmu.setInt32([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                raise TypeError(f"{key}: {v.type}")

    def handle_event_mode(self) -> bool:
        """In event mode: whether an output clock ticked (fmi3GetClock), then
        fmi3UpdateDiscreteStates until settled and fmi3EnterStepMode."""
        ticked = any(self.fmu.getClock(self.clocks))
        while self.fmu.updateDiscreteStates()[0]:
            pass
        self.fmu.enterStepMode()
        return ticked

    def free(self):
        try:
            self.fmu.terminate()
        except FMICallException:  # an instance left in the error state
            pass
        self.fmu.freeInstance()
        self.fmu.freeLibrary()


def run_held(ctrl_params: dict, plant_params: dict, T: float, h: float, n: int | None = None,
             ctrl_path=None, plant_path=None, event_mode: bool = False) -> dict:
    """The held-input loop over [0, T] with step h: {"x", "y", "u", "eventCount"}, one row
    per communication point (the count after the step that ends there); with ``event_mode``
    also "clock_ticks", the communication points whose event mode saw the clock tick."""
    N = int(round(T / h))
    tgrid = h * np.arange(N + 1)
    ctrl = Slave3(ctrl_path or fmi3_path("etsmc"), "controller", n, event_mode)
    ticks = []

    def on_event(t):
        ctrl.fmu.enterEventMode()
        if ctrl.handle_event_mode():
            ticks.append(t)

    plant = Slave3(plant_path or fmi3_path("lti_plant"), "plant", n)
    try:
        nx = len(np.asarray(plant_params["x0"]).reshape(-1))
        plant.set_params(plant_params)
        plant.fmu.enterInitializationMode(startTime=0.0, stopTime=tgrid[-1])
        plant.fmu.exitInitializationMode()
        ctrl.set_params(ctrl_params)
        ctrl.fmu.enterInitializationMode(startTime=0.0, stopTime=tgrid[-1])
        loop = coupling.Coupling(ctrl.fmu, ctrl.vr, plant.fmu, plant.vr, nx, coupling="hold",
                                 after_int=["eventCount"], on_event=on_event if event_mode else None)
        loop.read_plant()
        loop.feed()
        ctrl.fmu.exitInitializationMode()
        if event_mode and ctrl.handle_event_mode():  # initialization ends in event mode
            ticks.append(tgrid[0])
        X, Y, U = np.empty((N + 1, nx)), np.empty(N + 1), np.empty(N + 1)
        EC = np.zeros(N + 1, np.int64)
        vr_u = [ctrl.vr["u"]]
        for i in range(N + 1):
            X[i], Y[i] = list(loop.xy)[:nx], loop.xy[nx]
            loop.feed()
            U[i] = ctrl.fmu.getFloat64(vr_u)[0]
            if i == N:
                break
            loop.advance(tgrid[i], h)
            EC[i] = loop.ints[0]
        EC[N] = EC[N - 1]
    finally:
        ctrl.free()
        plant.free()
    run = {"x": X, "y": Y, "u": U, "eventCount": EC}
    if event_mode:
        run["clock_ticks"] = np.asarray(ticks)
    return run
