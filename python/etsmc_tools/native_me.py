"""The native Model Exchange loop (Rust ``cosim::me_runner``, Python class
``etsmc_cosim.MeRunner``) behind the interface of :mod:`etsmc_tools.me_master`.

Both FMUs in Model Exchange, integrated together as one ODE by SUNDIALS CVODE (BDF, dense
Newton, root finding on the event indicators) with the semantics of the fmpy reference
:mod:`etsmc_tools.me_master`: the same state vector, tolerances, step limit, stop times at
the FMUs' time events, event iteration, ``fmi2CompletedIntegratorStep`` after every accepted
step, restarts after every event, and the same rows.  ``tests/python/test_native_me.py``
checks that both give the same event counts and event times within 1e-6 s.

``python -m etsmc_tools.native_me --example va --mode estimateSampling`` runs one example
(the options of ``python -m etsmc_tools.me_master``).
"""

from __future__ import annotations

import json
import math
import sys
import time as _time

import numpy as np

from . import master, native
from . import me_master
from .master import _sx

ROW_INITIAL, ROW_TIME_EVENT, ROW_STATE_EVENT, ROW_STEP_EVENT = 1, 2, 4, 8

# (controller file version, plant file version) -> etsmc_cosim.MeRunner (instances reused)
_RUNNERS: dict[tuple, object] = {}


def available() -> bool:
    """Whether the native module imports here and has the Model Exchange runner."""
    return native.available() and hasattr(native.etsmc_cosim, "MeRunner")


def me_runner(ctrl_path, plant_path):
    """This process's MeRunner for the two FMU files (a rebuilt file gets a new one)."""
    if not available():
        raise ImportError(f"the native Model Exchange runner is not available: {native.IMPORT_ERROR}")
    key = (native._version(ctrl_path), native._version(plant_path))
    r = _RUNNERS.get(key)
    if r is None:
        for old in [k for k in _RUNNERS if k[0][0] == key[0][0] or k[1][0] == key[1][0]]:
            del _RUNNERS[old]
        r = _RUNNERS[key] = native.etsmc_cosim.MeRunner(key[0][0], key[1][0])
    return r


CTRL_SIGNALS = ["u", "yhat", "e", "dhat", "shat", "omega", "interEventTime", "nextEventTime",
                "zenoBound", "eventCount", "CB", "g", "sBand"]


def run(config: dict, ctrl_path=None, plant_path=None) -> dict:
    """One native Model Exchange run of a configuration (``cosim::me_config::MeExperiment``);
    returns {"time", "kind", "signals": {name: array}, "stats"}.  Raises
    :class:`etsmc_tools.native.NativeRunError` when an FMU or CVODE call fails, ValueError when
    the configuration is refused."""
    r = me_runner(ctrl_path or master.fmu_path("etsmc"), plant_path or master.fmu_path("lti_plant"))
    out = r.run(json.dumps(config, allow_nan=False))
    res = {"time": np.frombuffer(out["time"], dtype=np.float64),
           "kind": np.frombuffer(out["kind"], dtype=np.uint8),
           "signals": {k: np.frombuffer(v, dtype=np.float64) for k, v in out["signals"].items()},
           "stats": dict(out["stats"]), "terminated": out["terminated"]}
    if out["status"] != "ok":
        raise native.NativeRunError(out["error"], res)
    return res


def run_me_params(ctrl_params: dict, plant_params: dict, T: float, rtol: float = 1e-8,
                  atol: float | None = None, output_interval: float = 1e-3, t0: float = 0.0,
                  max_step: float = math.inf, ctrl_path=None, plant_path=None,
                  max_events: int = 50_000_000) -> dict:
    """:func:`etsmc_tools.me_master.run_me_params`, natively: the same arguments (CVODE
    only) and the same returned arrays (``meta["engine"]`` is "native")."""
    wall0 = _time.perf_counter()
    n = len(np.asarray(plant_params["x0"]).reshape(-1))
    p_names = [f"plant.x[{i + 1}]" for i in range(n)] + ["plant.y", "plant.d"]
    c_names = [f"controller.{k}" for k in CTRL_SIGNALS]
    cfg = {"t0": float(t0), "stop_time": float(t0 + T), "rtol": float(rtol),
           "output_interval": float(output_interval), "max_events": int(max_events),
           "connections": native.loop_connections(n),
           "start": native._starts("plant", plant_params) + native._starts("controller", ctrl_params),
           "record": p_names + c_names}
    if atol is not None:
        cfg["atol"] = float(atol)
    if math.isfinite(max_step):
        cfg["max_step"] = float(max_step)
    res = run(cfg, ctrl_path, plant_path)
    sig, kind = res["signals"], res["kind"]
    ec = sig["controller.eventCount"].astype(np.int64)
    # rows: every grid row, and the event rows at which the controller's count went up
    # (me_master records an event row only when an event fired)
    fired = np.zeros(kind.size, bool)
    fired[0] = True                                    # event 1 at t0
    fired[1:] = (kind[1:] != 0) & (ec[1:] > ec[:-1])
    keep = (kind == 0) | fired
    tt = res["time"][keep]
    c = {k: sig[f"controller.{k}"][keep] for k in CTRL_SIGNALS}
    X = np.column_stack([sig[k][keep] for k in p_names[:n]])
    U, D = c["u"], sig["plant.d"][keep]
    ev = np.flatnonzero(fired[keep])
    consts = {k: float(c[k][0]) for k in ("CB", "g", "sBand")}
    consts["normA"] = float(np.linalg.norm(np.asarray(ctrl_params["A"], float), 2))
    st = res["stats"]
    state_rows = (kind & ROW_STATE_EVENT) != 0
    stats = {**st, "spurious_roots": int((state_rows & ~fired).sum())}
    out = {"t": tt, "x": X, "y": sig["plant.y"][keep], "u": U, "d": D,
           "s": X @ _sx(ctrl_params) + consts["CB"] * (U + D),
           "triggered": fired[keep], "eventCount": ec[keep],
           "event_times": tt[ev], "event_zeno": c["zenoBound"][ev], "event_index": ev}
    for k in ("yhat", "e", "dhat", "shat", "omega", "interEventTime", "nextEventTime", "zenoBound"):
        out[k] = c[k]
    for k in ("e", "dhat", "shat"):
        out[k + "_out"] = out[k]
    out["meta"] = {"source": "fmu", "interface": "ModelExchange", "master": "me", "engine": "native",
                   "T": T, "h": output_interval, "rtol": rtol, "atol": atol,
                   "mode": ctrl_params.get("trigger"), "wall": _time.perf_counter() - wall0,
                   "solver": "cvode", **stats, "ctrl_params": dict(ctrl_params),
                   "plant_params": dict(plant_params), "constants": consts,
                   "ctrl_log": [], "plant_log": []}
    return out


def run_me(example: str = "va", mode: str = "estimateSampling", T: float | None = None,
           overrides: dict | None = None, **kw) -> dict:
    """:func:`etsmc_tools.me_master.run_me`, natively (see :func:`etsmc_tools.me_master.run_me_example`)."""
    return me_master.run_me_example(run_me_params, example, mode, T, overrides, **kw)


def main(argv=None) -> int:
    return me_master.command_line("etsmc_tools.native_me", __doc__, run_me, argv)


if __name__ == "__main__":
    sys.exit(main())
