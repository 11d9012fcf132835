"""Worker side of a sweep: one coupled run of the two FMUs per point, FMUs cached per process.

Two engines run a point, with the same results (``tests/python/test_native.py``):

* ``"native"`` (the default where it imports): the compiled runner of ``cosim/`` through
  :mod:`etsmc_tools.native` (module ``etsmc_cosim``), about 15x faster per point;
* ``"fmpy"``: the loop below, over fmpy, the reference.

``settings["engine"]`` picks one; :func:`default_engine` is "native" when ``etsmc_cosim``
imports, else "fmpy" (and :data:`ENGINE_NOTE` says why).  A point asked to run natively
where the module does not import (a worker it was not shipped to) runs on fmpy, counted in
``STATS["fallbacks"]`` and logged once per process.

The fmpy engine steps through :class:`etsmc_tools.coupling.Coupling`, the semantics section 4
master that :func:`etsmc_tools.master.run_coupled_params` uses too, on FMU instances kept
across points, and records only what the metrics need.  ``tests/python/test_sweep.py``
checks that both give the same metrics.

Per worker process the FMUs are extracted and loaded once (``etsmc_tools.master.load``
caches the unzip directory per file version, :data:`_CACHE` keeps the two ``Slave``
instances).  Between points the instances are returned to the *instantiated* state with
``fmi2Reset`` (semantics section 9 allows it in every state but a step in progress, also after
an fmi2Error); an instance whose reset fails is freed and made anew.
``reuse='instantiate'`` makes new instances for every point instead (for measurement: see
``python -m etsmc_sweep.bench``).
"""

from __future__ import annotations

import logging
import math
import os
import pathlib
import socket
import time

import numpy as np

from etsmc_tools import coupling as coupling_loop
from etsmc_tools import master, native
from etsmc_tools.examples import example_params

METRICS = ("events", "iet_mean", "iet_min", "iy2", "ymax_tail", "shat_max")

# What a point computes, part of every point's id (etsmc_sweep.study.point_id): the coupling
# loop (semantics section 4, both engines alike) and the definitions of METRICS.  A change
# to either gives every point a new id, so no table mixes results of both.
POINT_SEMANTICS = "semantics-4-master/controller-first; metrics/1"

# (ctrl path, plant path, file versions) -> {"ctrl": Slave, "plant": Slave}
_CACHE: dict[tuple, dict] = {}
STATS = {"instantiations": 0, "resets": 0, "points": 0, "fallbacks": 0}

ENGINES = ("native", "fmpy")
ENGINE_NOTE = "" if native.available() else f"native runner unavailable, using fmpy: {native.IMPORT_ERROR}"


def default_engine() -> str:
    return "native" if native.available() else "fmpy"


def _key(path: pathlib.Path) -> tuple:
    st = path.stat()
    return (str(path.resolve()), st.st_mtime_ns, st.st_size)


def _new_slave(path, name):
    STATS["instantiations"] += 1
    return master.Slave(path, name)


def get_slaves(ctrl_path, plant_path, reuse: str = "reset"):
    """The cached (controller, plant) Slaves of this process, in the instantiated state."""
    ctrl_path, plant_path = pathlib.Path(ctrl_path), pathlib.Path(plant_path)
    key = (_key(ctrl_path), _key(plant_path))
    if reuse == "instantiate":
        return _new_slave(ctrl_path, "controller"), _new_slave(plant_path, "plant")
    entry = _CACHE.get(key)
    if entry is None:
        # a rebuilt FMU (new mtime/size) gets new instances; old ones are freed
        for old in list(_CACHE):
            if old[0][0] == key[0][0] or old[1][0] == key[1][0]:
                free_entry(_CACHE.pop(old))
        entry = _CACHE[key] = {"ctrl": _new_slave(ctrl_path, "controller"),
                               "plant": _new_slave(plant_path, "plant"), "fresh": True}
    if not entry["fresh"]:
        for role, path, name in (("ctrl", ctrl_path, "controller"), ("plant", plant_path, "plant")):
            s = entry[role]
            try:
                s.fmu.reset()
                STATS["resets"] += 1
            except Exception:   # e.g. after fmi2Fatal: only fmi2FreeInstance is allowed
                _free(s)
                entry[role] = _new_slave(path, name)
    entry["fresh"] = False
    for role in ("ctrl", "plant"):
        del entry[role].log[:]
    return entry["ctrl"], entry["plant"]


def warm(ctrl_path, plant_path, engine: str | None = None):
    """Load the FMUs of this process now (a worker's start-up): the native runner imports
    them (its instances come with the first point), the fmpy engine extracts and
    instantiates them."""
    if (engine or default_engine()) == "native":
        native.runner(ctrl_path, plant_path)
        return
    get_slaves(ctrl_path, plant_path)
    for entry in _CACHE.values():
        entry["fresh"] = True   # instantiated and untouched: the next point needs no reset


def _free(s):
    try:
        s.free()
    except Exception:
        pass


def free_entry(entry):
    _free(entry["ctrl"])
    _free(entry["plant"])


def free_all():
    while _CACHE:
        free_entry(_CACHE.popitem()[1])
    native.forget_runners()


def _err_text(exc, slaves) -> str:
    msg = f"{type(exc).__name__}: {exc}"
    logs = []
    for s in slaves:
        if s is None:
            continue
        for rec in s.log:   # (status, category, message[, instance]) tuples / records
            status, m = rec[0], getattr(rec, "message", None) or rec[2]
            if status >= 3:   # fmi2Error / fmi2Fatal: the FMU's sentence naming the cause
                logs.append(f"[{s.name}] {m}")
    if logs:
        msg += " | " + " | ".join(logs[-3:])
    return " ".join(msg.split())   # one physical line


def simulate(ctrl_params: dict, plant_params: dict, T: float, h: float, coupling: str,
             ctrl_path, plant_path, t0: float = 0.0, reuse: str = "reset",
             engine: str | None = None) -> dict:
    """Run one point; returns the metrics (raises on an FMU error)."""
    if coupling not in ("derivative", "hold"):
        raise ValueError("coupling must be 'derivative' or 'hold'")
    if not (h > 0 and T > 0 and math.isfinite(T) and math.isfinite(h)):
        raise ValueError(f"need T > 0 and h > 0 (T={T}, h={h})")
    engine = engine or default_engine()
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, not {engine!r}")
    if engine == "native" and not native.available():
        # e.g. a worker the compiled module was not shipped to: the fmpy loop gives the same
        # results, only slower; say so once per process
        if not STATS["fallbacks"]:
            logging.getLogger("etsmc_sweep").warning("%s", ENGINE_NOTE)
        STATS["fallbacks"] += 1
        engine = "fmpy"
    N = int(round(T / h))
    tgrid = t0 + h * np.arange(N + 1)
    if engine == "native":
        return _native_point(ctrl_params, plant_params, tgrid, h, N, coupling, ctrl_path,
                             plant_path, reuse)
    ctrl, plant = get_slaves(ctrl_path, plant_path, reuse)
    try:
        return _loop(ctrl, plant, ctrl_params, plant_params, tgrid, h, N, coupling)
    except Exception as exc:
        exc.sweep_message = _err_text(exc, (ctrl, plant))
        raise
    finally:
        if reuse == "instantiate":
            _free(ctrl)
            _free(plant)


def _loop(ctrl, plant, ctrl_params, plant_params, tgrid, h, N, coupling):
    n = len(np.asarray(plant_params["x0"]).reshape(-1))
    loop = coupling_loop.start(ctrl, plant, ctrl_params, plant_params, float(tgrid[0]),
                               float(tgrid[-1]), coupling=coupling, after_real=["u", "yhat"],
                               after_int=["eventCount"])
    # signals needed by the metrics: x, y, u, yhat at every communication point
    XY = np.empty((N + 1, n + 1))
    UY = np.empty((N + 1, 2))
    ev_steps = []
    loop.read_ctrl()
    c_out, ec = loop.reals, loop.ints
    count = ec[0]
    for i in range(N + 1):
        XY[i] = loop.xy
        UY[i] = c_out          # u, yhat at t_i (no direct feedthrough: the values after the step)
        if i == N:
            break
        loop.step(tgrid[i], h)
        if ec[0] != count:
            count = ec[0]
            ev_steps.append(i)

    CB = float(ctrl.get("CB"))
    with np.errstate(over="ignore", invalid="ignore"):
        return metrics(tgrid, XY[:, :n], XY[:, n], UY[:, 0], UY[:, 1], ev_steps, int(count),
                       ctrl_params, CB)


def _native_point(ctrl_params, plant_params, tgrid, h, N, coupling, ctrl_path, plant_path,
                  reuse):
    """The point through the native runner: it records x, y, u, yhat and eventCount at every
    communication point (what the fmpy loop above keeps), and the same :func:`metrics`
    reduce them."""
    if reuse == "instantiate":
        native.forget_runners()
    r = native.runner(ctrl_path, plant_path)
    before = r.stats()
    n = len(np.asarray(plant_params["x0"]).reshape(-1))
    record = [f"plant.x[{i + 1}]" for i in range(n)] + ["plant.y", "controller.u",
                                                        "controller.yhat", "controller.eventCount",
                                                        "controller.CB"]
    try:
        sig = native.run(ctrl_params, plant_params, N * h, h, record, coupling, float(tgrid[0]),
                         ctrl_path, plant_path)
    except native.NativeRunError as exc:
        exc.sweep_message = " ".join(str(exc).split())
        raise
    finally:
        after = r.stats()
        STATS["instantiations"] += after["instantiations"] - before["instantiations"]
        STATS["resets"] += after["resets"] - before["resets"]
    ec = sig["controller.eventCount"]
    # eventCount recorded at t_{i+1} is the count after the step from t_i
    ev_steps = np.flatnonzero(ec[1:] != ec[:-1])
    x = np.column_stack([sig[k] for k in record[:n]])
    with np.errstate(over="ignore", invalid="ignore"):
        return metrics(tgrid, x, sig["plant.y"], sig["controller.u"], sig["controller.yhat"],
                       ev_steps, int(ec[-1]), ctrl_params, float(sig["controller.CB"][-1]))


def metrics(t, x, y, u, yhat, ev_steps, count, ctrl_params, CB) -> dict:
    """The per-point figures of merit.

    events     eventCount at the end (the sample at t0 counts, semantics section 5)
    iet_mean, iet_min   mean and minimum inter-event time (events at t0 and at every
               communication point whose trigger check raised eventCount); NaN with < 2 events
    iy2        integral of y^2 over [t0, t0+T] (trapezoid on the communication grid)
    ymax_tail  max |y| over the last 10 % of the horizon
    shat_max   max |shat| for t >= t0 + 1 s, shat as the trigger check sees it: the paper's (6)-(9)
               from the FMU's yhat and u and the inputs x, y at the communication point
    """
    T = t[-1] - t[0]
    ev_t = np.concatenate([[t[0]], t[np.asarray(ev_steps, dtype=np.int64)]])
    iet = np.diff(ev_t)
    A, C = _matrix(ctrl_params, "A"), _matrix(ctrl_params, "C").reshape(-1)
    sx = C @ A + float(ctrl_params["lambda"]) * C
    rho, eps, beta = (float(ctrl_params[k]) for k in ("rho", "epsilon", "beta"))
    e = y - yhat
    shat = x @ sx + CB * (u + beta * e / CB + rho * e / (np.abs(e) + eps))
    tail = t >= t[0] + 0.9 * T - 1e-9 * max(T, 1.0)
    late = t >= t[0] + 1.0
    y2 = y * y
    return {
        "events": count,
        "iet_mean": float(iet.mean()) if iet.size else math.nan,
        "iet_min": float(iet.min()) if iet.size else math.nan,
        "iy2": float(np.sum(0.5 * (y2[1:] + y2[:-1]) * np.diff(t))),
        "ymax_tail": float(np.max(np.abs(y[tail]))),
        "shat_max": float(np.max(np.abs(shat[late]))) if late.any() else math.nan,
    }


def _matrix(params: dict, base: str) -> np.ndarray:
    """params[base] with element overrides such as 'A[1,2]' applied (1-based indices)."""
    M = np.array(params[base], dtype=float)
    for k, v in params.items():
        if k.startswith(base + "[") and k.endswith("]"):
            idx = tuple(int(i) - 1 for i in k[len(base) + 1:-1].split(","))
            M[idx if M.ndim == len(idx) else idx[-1]] = float(v)
    return M


def run_point(point: dict, settings: dict) -> dict:
    """Task body: never raises; returns a row (metrics, status, error, wall, cpu, worker)."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    row = {"id": point["id"], "status": "ok", "error": "", "worker": f"{socket.gethostname()}:{os.getpid()}"}
    row.update({m: math.nan for m in METRICS})
    try:
        ctrl, plant, T, h = example_params(settings["example"], None, point["overrides"])
        res = simulate(ctrl, plant, T, h, settings["coupling"], settings["ctrl_path"],
                       settings["plant_path"], reuse=settings.get("reuse", "reset"),
                       engine=settings.get("engine"))
        row.update(res)
        bad = [k for k in METRICS if isinstance(res[k], float) and not math.isfinite(res[k])
               and k not in ("iet_mean", "iet_min")]
        if bad:
            row["status"] = "error"
            row["error"] = f"non-finite metrics {bad}"
    except BaseException as exc:   # noqa: BLE001 -- a failing point is a row, never fatal
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        row["status"] = "error"
        row["error"] = getattr(exc, "sweep_message", None) or " ".join(f"{type(exc).__name__}: {exc}".split())
    STATS["points"] += 1
    row["wall"] = time.perf_counter() - wall0
    row["cpu"] = time.process_time() - cpu0   # < wall when the cores are shared
    return row

