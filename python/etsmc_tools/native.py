"""The native co-simulation runner (Rust crate ``cosim/``, Python module ``etsmc_cosim``)
behind the interface of :mod:`etsmc_tools.master`.

The same coupling loops as the fmpy masters (the semantics section 4 reference master, the hold-u
master, optionally the plant's x', y' handed to the controller), compiled: one run of
Section V-A (30,000 steps) takes about 20 ms instead of about 0.3 s.  The fmpy masters stay
the reference; ``tests/python/test_native.py`` checks that both give the same event times
and bit-identical signals.

``etsmc_cosim`` is one file, ``python/etsmc_cosim.abi3.so`` (CPython stable ABI, >= 3.11),
built by ``scripts/build-cosim``; :data:`MODULE_PATH` is where it was loaded from (to ship
it to other machines).  :func:`available` says whether it imports here.
"""

from __future__ import annotations

import json
import math
import os
import time as _time

import numpy as np

from . import master
from .example_runs import run_example

try:
    import etsmc_cosim
    IMPORT_ERROR: str | None = None
    MODULE_PATH: str | None = etsmc_cosim.__file__
except ImportError as exc:   # not built: callers fall back to the fmpy masters
    etsmc_cosim = None
    IMPORT_ERROR = f"{exc} (build it with scripts/build-cosim)"
    MODULE_PATH = None


class NativeRunError(RuntimeError):
    """An FMU call failed during a native run; the message names the call, its status and
    what the FMU logged.  ``.result`` holds the signals recorded up to the failure."""

    def __init__(self, msg, result):
        super().__init__(msg)
        self.result = result


def available() -> bool:
    return etsmc_cosim is not None


# (controller file version, plant file version) -> etsmc_cosim.Runner (instances reused)
_RUNNERS: dict[tuple, object] = {}


def _version(path) -> tuple:
    """The file's absolute path and what a rebuild changes, from one ``stat`` (a sweep asks
    for every point)."""
    st = os.stat(path)
    return (os.path.abspath(path), st.st_dev, st.st_ino, st.st_mtime_ns, st.st_size)


def runner(ctrl_path, plant_path):
    """This process's Runner for the two FMU files (a rebuilt file gets a new one)."""
    if etsmc_cosim is None:
        raise ImportError(f"the native runner is not available: {IMPORT_ERROR}")
    key = (_version(ctrl_path), _version(plant_path))
    r = _RUNNERS.get(key)
    if r is None:
        for old in [k for k in _RUNNERS if k[0][0] == key[0][0] or k[1][0] == key[1][0]]:
            del _RUNNERS[old]
        r = _RUNNERS[key] = etsmc_cosim.Runner(key[0][0], key[1][0])
    return r


def forget_runners():
    """Drop the cached Runners (their instances are freed)."""
    _RUNNERS.clear()


def loop_connections(n: int) -> list:
    """plant x[i], y -> controller x[i], y and controller u -> plant u."""
    xs = [f"x[{i + 1}]" for i in range(n)]
    return [[f"plant.{v}", f"controller.{v}"] for v in xs + ["y"]] + [["controller.u", "plant.u"]]


def _starts(role: str, params: dict) -> list:
    out = []
    for name, val in master.scalar_params(params).items():
        if isinstance(val, (bool, np.bool_)):
            val = bool(val)
        elif isinstance(val, (int, np.integer)):
            val = int(val)
        else:
            val = float(val)
            if not math.isfinite(val):
                val = repr(val)   # 'nan', 'inf', '-inf': JSON has no such numbers
        out.append([f"{role}.{name}", val])
    return out


def _config(ctrl_params, plant_params, T, h, coupling, t0, set_stop_time, ctrl_derivatives,
            changes=(), record=(), summaries=()) -> str:
    if coupling not in ("derivative", "hold"):
        raise ValueError("coupling must be 'derivative' or 'hold'")
    n = len(np.asarray(plant_params["x0"]).reshape(-1))
    N = int(round(T / h))
    cfg = {"t0": float(t0), "h": float(h), "steps": N, "set_stop_time": bool(set_stop_time),
           "coupling": coupling, "ctrl_derivatives": bool(ctrl_derivatives),
           "connections": loop_connections(n),
           "start": _starts("plant", plant_params) + _starts("controller", ctrl_params),
           "changes": [[float(t), name, v] for t, name, v in changes],
           "record": list(record), "summaries": list(summaries)}
    return json.dumps(cfg, allow_nan=False)


def run(ctrl_params: dict, plant_params: dict, T: float, h: float, record: list,
        coupling: str = "derivative", t0: float = 0.0, ctrl_path=None, plant_path=None,
        set_stop_time: bool = True, ctrl_derivatives: bool = False, changes=(),
        engine=None) -> dict:
    """One native run of the loop; returns {name: float64 array} of the recorded signals
    (``controller.NAME`` / ``plant.NAME``, one value per communication point).  Raises
    :class:`NativeRunError` when an FMU call fails, ValueError when the configuration is
    refused (unknown name, a value of the wrong type).  ``engine`` runs the configuration
    instead of this process's Runner: an object whose ``run(cfg_json, ctrl_path, plant_path)``
    returns what ``etsmc_cosim.Runner.run`` does (the C master on another platform,
    :mod:`etsmc_tools.cross_master`)."""
    cfg = _config(ctrl_params, plant_params, T, h, coupling, t0, set_stop_time,
                  ctrl_derivatives, changes, record=record)
    ctrl_path = ctrl_path or master.fmu_path("etsmc")
    plant_path = plant_path or master.fmu_path("lti_plant")
    if engine is None:
        out = runner(ctrl_path, plant_path).run(cfg)
    else:
        out = engine.run(cfg, ctrl_path, plant_path)
    sig = {k: np.frombuffer(v, dtype=np.float64) for k, v in out["signals"].items()}
    if out["status"] != "ok":
        raise NativeRunError(out["error"], sig)
    return sig


def run_summaries(ctrl_params: dict, plant_params: dict, T: float, h: float, summaries: list,
                  coupling: str = "derivative", t0: float = 0.0, ctrl_path=None,
                  plant_path=None) -> dict:
    """One native run that records nothing and returns {name: float} of ``summaries``:
    ``{"name", "signal", "op", "from"}`` dicts, folded by the runner while it runs (ops
    ``last``, ``max_abs``, ``integral_of_square``, ``change_interval_mean``,
    ``change_interval_min``: see cosim/src/summary.rs).  Raises as :func:`run` does."""
    cfg = _config(ctrl_params, plant_params, T, h, coupling, t0, True, False,
                  summaries=summaries)
    r = runner(ctrl_path or master.fmu_path("etsmc"), plant_path or master.fmu_path("lti_plant"))
    out = r.run(cfg)
    if out["status"] != "ok":
        raise NativeRunError(out["error"], {})
    return dict(out["summaries"])


CTRL_SIGNALS = ["u", "yhat", "e", "dhat", "shat", "omega", "interEventTime", "nextEventTime",
                "zenoBound", "eventCount", "triggered", "CB", "g", "sBand"]


def run_coupled_params(ctrl_params: dict, plant_params: dict, T: float, h: float,
                       coupling: str = "derivative", t0: float = 0.0, ctrl_path=None,
                       plant_path=None, progress=None, set_stop_time: bool = True,
                       ctrl_derivatives: bool = False, logging_on: bool = False,
                       engine=None) -> dict:
    """:func:`etsmc_tools.master.run_coupled_params`, natively: the same arguments and the
    same returned arrays.  ``logging_on`` (the FMUs' event log) goes to the fmpy master,
    since the native runner returns no log; ``progress`` is ignored (a run takes ms);
    ``engine`` as for :func:`run`."""
    if logging_on:
        return master.run_coupled_params(ctrl_params, plant_params, T, h, coupling, t0, ctrl_path,
                                         plant_path, progress, set_stop_time, ctrl_derivatives,
                                         logging_on)
    wall0 = _time.perf_counter()
    n = len(np.asarray(plant_params["x0"]).reshape(-1))
    N = int(round(T / h))
    tgrid = t0 + h * np.arange(N + 1)
    p_names = [f"plant.x[{i + 1}]" for i in range(n)] + ["plant.y", "plant.d"]
    c_names = [f"controller.{k}" for k in CTRL_SIGNALS]
    sig = run(ctrl_params, plant_params, T, h, p_names + c_names, coupling, t0, ctrl_path,
              plant_path, set_stop_time, ctrl_derivatives, engine=engine)
    c = {k: sig[f"controller.{k}"] for k in CTRL_SIGNALS}
    X = np.column_stack([sig[k] for k in p_names[:n]])

    def after_step(v):
        # the fmpy master reads these after the controller's step from t_i, i.e. the values
        # the native runner records at t_{i+1}; at t_N it repeats the value of t_{N-1}
        return np.concatenate([v[1:], v[-1:]])

    EC = after_step(c["eventCount"]).astype(np.int64)
    TRIG = after_step(c["triggered"]).astype(bool)
    TRIG[N] = False
    consts = {k: float(c[k][-1]) for k in ("CB", "g", "sBand")}
    consts.update(normA=float(np.linalg.norm(np.asarray(ctrl_params["A"], float), 2)))
    return master.assemble_run(
        tgrid, X, sig["plant.y"].copy(), c["u"].copy(), sig["plant.d"].copy(), c["shat"].copy(),
        c["dhat"].copy(), c["yhat"].copy(), c["e"].copy(), after_step(c["omega"]),
        after_step(c["interEventTime"]), after_step(c["nextEventTime"]),
        after_step(c["zenoBound"]), TRIG, EC, consts, ctrl_params, plant_params,
        {"source": "fmu", "engine": "native", "coupling": coupling, "T": T, "h": h, "N": N,
         "ctrl_derivatives": ctrl_derivatives, "mode": ctrl_params.get("trigger"),
         "wall": _time.perf_counter() - wall0, "ctrl_log": [], "plant_log": []})


def run_coupled(example: str = "va", mode: str = "estimateSampling", coupling: str = "derivative",
                T: float | None = None, h: float | None = None, overrides: dict | None = None,
                progress=None, **kw) -> dict:
    """Native run of an example; same signature as :func:`etsmc_tools.master.run_coupled`."""
    return run_example(run_coupled_params, example, mode, overrides, T, h, stepped=True, coupling=coupling,
                       progress=progress, **kw)
