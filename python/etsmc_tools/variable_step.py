"""A variable-step co-simulation master with error control on the plant's outputs (u held).

What a user's error-controlled co-simulation master does with the two Co-Simulation FMUs:
Gauss-Seidel, controller first, u held over each communication step (no input derivatives:
the step of :class:`etsmc_tools.coupling.Coupling` with ``coupling='hold'``), the step size
chosen by step doubling.  From a communication point t with step h:

1. save both FMUs (fmi2GetFMUstate), take one step of h, note the plant's outputs x, y;
2. restore both, take two steps of h/2 (the controller is monitored at t + h/2 as well);
3. err = max |x_half - x_full|, |y_half - y_full| over atol + rtol |value|: accept the two
   half steps (t, t + h/2, t + h become communication points) when err <= 1, else restore
   and retry with a smaller h.  The next h is h * clip(0.9 err^(-1/2), 0.2, 2) (holding u
   makes the local error O(h^2)), bounded by [h_min, h_max], and a step never passes the
   controller's ``nextEventTime`` when that lies ahead (semantics section 4).

The controller's events interrupt u's ramp, so the coupling error is large right after each
event and the step shrinks there.  With tauMin = 0 nothing stops the rule from firing at every
one of these ever closer points; the dwell tauMin bounds the count at T / tauMin + 1.

:func:`run_variable_step` returns the arrays of :func:`etsmc_tools.master.run_coupled` at the
accepted communication points (``t`` is not uniform), plus ``meta['steps']``,
``meta['rejected']`` and ``meta['h_min_used']``.
"""

from __future__ import annotations

import time as _time
from ctypes import byref

import numpy as np
from fmpy.fmi2 import fmi2FMUstate

from . import coupling
from .example_runs import run_example
from .master import Slave, _sx, fmu_path


def run_variable_step_params(ctrl_params: dict, plant_params: dict, T: float, rtol: float = 1e-6,
                             atol: float = 1e-8, h0: float = 1e-3, h_min: float = 1e-12,
                             h_max: float = 1e-2, t0: float = 0.0, max_steps: int = 5_000_000,
                             ctrl_path=None, plant_path=None) -> dict:
    """The master of the module docstring over [t0, t0 + T]."""
    wall0 = _time.perf_counter()
    ctrl = Slave(ctrl_path or fmu_path("etsmc"), "controller")
    plant = Slave(plant_path or fmu_path("lti_plant"), "plant")
    n = len(np.asarray(plant_params["x0"]).reshape(-1))
    t_end = t0 + T
    rows = {k: [] for k in ("t", "x", "y", "d", "u", "yhat", "omega", "eventCount", "triggered",
                            "interEventTime", "nextEventTime", "zenoBound")}
    steps = rejected = 0
    h_used_min = np.inf
    try:
        loop = coupling.start(ctrl, plant, ctrl_params, plant_params, t0, t_end, coupling="hold")
        p_out = plant.vec("x", n) + ["y"]
        vr_po = [plant.vr[s] for s in p_out]
        vr_d = [plant.vr["d"]]
        vr_c = [ctrl.vr[s] for s in ("u", "yhat", "omega", "interEventTime", "nextEventTime", "zenoBound")]
        vr_ec, vr_tr = [ctrl.vr["eventCount"]], [ctrl.vr["triggered"]]
        P, C = plant.fmu, ctrl.fmu

        def record(t, first=False):
            xy = P.getReal(vr_po)
            u, yhat, om, iet, net, zb = C.getReal(vr_c)
            rows["t"].append(t)
            rows["x"].append(xy[:n])
            rows["y"].append(xy[n])
            rows["d"].append(P.getReal(vr_d)[0])
            rows["u"].append(u)
            rows["yhat"].append(yhat)
            for k, v in (("omega", om), ("interEventTime", iet), ("nextEventTime", net), ("zenoBound", zb)):
                rows[k].append(v)
            rows["eventCount"].append(C.getInteger(vr_ec)[0])
            rows["triggered"].append(True if first else bool(C.getBoolean(vr_tr)[0]))

        def step(t, h):
            """one step of the coupling loop with u held; returns the plant's outputs after it."""
            loop.read_plant()
            loop.step(t, h)
            return np.array(loop.xy)   # a copy: loop.xy is overwritten by the next step

        sp, sc = fmi2FMUstate(), fmi2FMUstate()      # reused: fmi2GetFMUstate overwrites them

        def save():
            P.fmi2GetFMUstate(P.component, byref(sp))
            C.fmi2GetFMUstate(C.component, byref(sc))

        def restore():
            P.fmi2SetFMUstate(P.component, sp)
            C.fmi2SetFMUstate(C.component, sc)

        record(t0, first=True)
        t, h = t0, h0
        while t_end - t > 1e-12 * max(1.0, abs(t_end)) and steps < max_steps:
            # the controller's next scheduled event (or end of its dwell), when ahead
            net = rows["nextEventTime"][-1]
            h = min(h, h_max, t_end - t)
            if net > t + 1e-12:
                h = min(h, net - t)
            save()
            full = step(t, h)
            restore()
            half1 = step(t, h / 2)
            # the midpoint's values, recorded only if the step is accepted
            mid = (P.getReal(vr_po), C.getReal(vr_c), C.getInteger(vr_ec)[0], C.getBoolean(vr_tr)[0],
                   P.getReal(vr_d)[0])
            half = step(t + h / 2, h / 2)
            scale = atol + rtol * np.maximum(np.abs(full), np.abs(half))
            err = float(np.max(np.abs(half - full) / scale))
            if err <= 1.0 or h <= h_min:
                steps += 1
                h_used_min = min(h_used_min, h)
                xy, cv, ec, tr, d = mid
                rows["t"].append(t + h / 2)
                rows["x"].append(xy[:n])
                rows["y"].append(xy[n])
                rows["d"].append(d)
                for k, v in zip(("u", "yhat", "omega", "interEventTime", "nextEventTime", "zenoBound"), cv):
                    rows[k].append(v)
                rows["eventCount"].append(ec)
                rows["triggered"].append(bool(tr))
                t = t + h
                record(t)
                h = max(h_min, h * min(2.0, max(0.2, 0.9 / max(err, 1e-16) ** 0.5)))
            else:
                rejected += 1
                restore()
                h = max(h_min, h * max(0.2, 0.9 / err ** 0.5))
        P.fmi2FreeFMUstate(P.component, byref(sp))
        C.fmi2FreeFMUstate(C.component, byref(sc))
    finally:
        ctrl.free()
        plant.free()
    t = np.asarray(rows["t"])
    X = np.asarray(rows["x"]).reshape(-1, n)
    Y, U, YH, D = (np.asarray(rows[k]) for k in ("y", "u", "yhat", "d"))
    EC = np.asarray(rows["eventCount"], np.int64)
    # the trigger check at a point runs inside the doStep from it; the row's eventCount is
    # read after the step that starts there, i.e. on the next row: event rows are the rows
    # whose following row raised the count (row 0 is the event at t0)
    ev = np.concatenate([[0], np.flatnonzero(np.diff(EC) > 0)]).astype(np.int64)
    sx = np.asarray(_sx(ctrl_params))
    A = np.asarray(ctrl_params["A"], float)
    B = np.asarray(ctrl_params["B"], float).reshape(-1)
    Cm = np.asarray(ctrl_params["C"], float).reshape(-1)
    CB = float(Cm @ B)
    rho, eps, beta = (float(ctrl_params[k]) for k in ("rho", "epsilon", "beta"))
    E = Y - YH
    DH = beta * E / CB + rho * E / (np.abs(E) + eps)
    ZB = np.asarray(rows["zenoBound"])
    return {
        "t": t, "x": X, "y": Y, "u": U, "d": D, "s": X @ sx + CB * (U + D),
        "shat": X @ sx + CB * (U + DH), "dhat": DH, "yhat": YH, "e": E,
        "omega": np.asarray(rows["omega"]), "triggered": np.asarray(rows["triggered"], bool),
        "eventCount": EC, "interEventTime": np.asarray(rows["interEventTime"]),
        "nextEventTime": np.asarray(rows["nextEventTime"]), "zenoBound": ZB,
        "event_times": t[ev], "event_zeno": ZB[np.minimum(ev + 1, ZB.size - 1)], "event_index": ev,
        "meta": {"source": "fmu", "interface": "CoSimulation", "master": "variable-step",
                 "coupling": "hold", "T": T, "rtol": rtol, "atol": atol, "h": float(np.min(np.diff(t))) if t.size > 1 else 0.0,
                 "steps": steps, "rejected": rejected, "h_min_used": float(h_used_min),
                 "mode": ctrl_params.get("trigger"), "wall": _time.perf_counter() - wall0,
                 "ctrl_params": dict(ctrl_params), "plant_params": dict(plant_params),
                 "constants": {"CB": CB, "normA": float(np.linalg.norm(A, 2))}},
    }


def run_variable_step(example: str = "va", mode: str = "estimateSampling", T: float | None = None,
                      overrides: dict | None = None, **kw) -> dict:
    """Variable-step run of an example (see :func:`run_variable_step_params`)."""
    return run_example(run_variable_step_params, example, mode, overrides, T, **kw)
