"""The controller on a plant whose input saturates (docs/actuator-limits.md): the pendulum
FMU (``fmus/pendulum``) driven by etsmc, which is given only the pendulum's linearization at
rest, with and without the actuator limits uMin / uMax.

``PYTHONPATH=python .venv/bin/python -m etsmc_tools.saturation [PENDULUM_FMU]`` prints, per
trigger mode and interface, the output's largest magnitude over the last 2 s of 10 s and
the event count, from a large initial angle, without and with the limits.
"""

from __future__ import annotations

import math
import os
import pathlib
import sys

import numpy as np

from . import master, me_master
from .examples import ALL_MODES, CONTROLLER_DEFAULTS

ROOT = pathlib.Path(__file__).resolve().parents[2]

#: The pendulum's parameters (the FMU's defaults): phi'' = -gravity sin(phi) - damping phi'
#: + gain sat(u), |sat(u)| <= uLimit, y = phi + rateWeight phi'.
PENDULUM = {"gravity": 10.0, "damping": 0.5, "gain": 1.0, "uLimit": 10.0, "rateWeight": 0.2}

#: The initial angle (rad) from which the loop is tried: 2.5 rad, 143 degrees from rest.
LARGE_ANGLE = 2.5

#: The band the output reaches and stays in with the limits (over the last 2 s of 10 s).
BAND = 0.15

#: The controller's gains for the pendulum (its own, not the paper's Section V-A set).
GAINS = {"lambda": 0.75, "K": 250.0, "beta": 0.1, "rho": 50.0, "epsilon": 0.5, "gamma": 1.0,
         "theta": 0.5, "tauMin": 1e-3}

#: samplePeriod of the periodic baseline: 100 Hz, of the order of the event-triggered modes. rates.
PERIOD = 0.01


def pendulum_fmu() -> pathlib.Path:
    """The pendulum FMU: $ETSMC_PENDULUM, else target/test-fmus/pendulum.fmu."""
    return pathlib.Path(os.environ.get("ETSMC_PENDULUM",
                                       str(ROOT / "target" / "test-fmus" / "pendulum.fmu")))


def linearization(p: dict = PENDULUM):
    """(A, B, C) of the pendulum at rest: all the controller is told about the plant."""
    A = [[0.0, 1.0], [-p["gravity"], -p["damping"]]]
    B = [0.0, p["gain"]]
    C = [1.0, p["rateWeight"]]
    return A, B, C


def params(mode: str, theta0: float = LARGE_ANGLE, limits: bool = True, u_limit: float | None = None):
    """(controller parameters, plant parameters) of the loop from the angle theta0; with
    ``limits`` the controller's uMin / uMax are the actuator's (``u_limit``, default its own)."""
    A, B, C = linearization()
    ctrl = dict(CONTROLLER_DEFAULTS, A=A, B=B, C=C, trigger=mode, **GAINS)
    if mode == "periodic":
        ctrl["samplePeriod"] = PERIOD
    if limits:
        lim = PENDULUM["uLimit"] if u_limit is None else u_limit
        ctrl.update(uMin=-lim, uMax=lim)
    plant = dict(PENDULUM, x0=[theta0, 0.0])
    return ctrl, plant


def run_cs(mode: str, theta0: float = LARGE_ANGLE, limits: bool = True, T: float = 10.0,
           h: float = 1e-3, **kw) -> dict:
    """The loop in Co-Simulation (the semantics section 4 master, fmpy)."""
    ctrl, plant = params(mode, theta0, limits)
    return master.run_coupled_params(ctrl, plant, T, h, ctrl_path=kw.pop("ctrl_path", None),
                                     plant_path=kw.pop("plant_path", None) or pendulum_fmu(), **kw)


def run_me(mode: str, theta0: float = LARGE_ANGLE, limits: bool = True, T: float = 10.0,
           **kw) -> dict:
    """The loop in Model Exchange (both FMUs as one ODE, CVODE, root finding on the
    controller's three indicators)."""
    ctrl, plant = params(mode, theta0, limits)
    kw.setdefault("rtol", 1e-8)
    kw.setdefault("max_step", 1e-2)
    return me_master.run_me_params(ctrl, plant, T, ctrl_path=kw.pop("ctrl_path", None),
                                   plant_path=kw.pop("plant_path", None) or pendulum_fmu(), **kw)


def tail(run: dict, last: float = 2.0) -> float:
    """max |y| over the last ``last`` seconds of the run."""
    t, y = run["t"], run["y"]
    return float(np.max(np.abs(y[t >= t[-1] - last])))


def events(run: dict) -> int:
    return int(run["event_times"].size)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv:
        os.environ["ETSMC_PENDULUM"] = argv[0]
    print(f"pendulum {PENDULUM}, phi(0) = {LARGE_ANGLE} rad; max |y| over the last 2 s of 10 s, events")
    for mode in ALL_MODES:
        for name, run in (("CS", run_cs), ("ME", run_me)):
            free, held = run(mode, limits=False), run(mode, limits=True)
            print(f"{mode:17s} {name}: without limits {tail(free):9.3g} ({events(free):5d} events), "
                  f"with limits {tail(held):9.3g} ({events(held):5d} events)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
