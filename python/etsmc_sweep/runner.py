"""Worker side of a sweep: one coupled run of the two FMUs per point, FMUs cached per process.

Two engines run a point, with the same results (``tests/python/test_native.py``):

* ``"native"`` (the default where it imports): the compiled runner of ``cosim/`` through
  :mod:`etsmc_tools.native` (module ``etsmc_cosim``), about 15x faster per point; it folds
  the point's figures while it runs and records nothing;
* ``"fmpy"``: the loop below, over fmpy, the reference.

Continuous-monitoring points (``coupling="continuous"``: both FMUs in Model Exchange) run
through :mod:`etsmc_sweep.me_points` on the same two engines.

``settings["engine"]`` picks one; :func:`default_engine` is "native" when ``etsmc_cosim``
imports, else "fmpy" (and :data:`ENGINE_NOTE` says why).  A point asked to run natively
where the module does not import (a worker it was not shipped to) runs on fmpy, counted in
``STATS["fallbacks"]`` and logged once per process.

The fmpy engine steps through :class:`etsmc_tools.coupling.Coupling`, the semantics section 4
master that :func:`etsmc_tools.master.run_coupled_params` uses too, on FMU instances kept
across points, and folds the same figures from the same samples as the native runner
(:mod:`etsmc_sweep.folds`).  ``tests/python/test_sweep.py`` checks the figures against
:func:`etsmc_tools.master.run_coupled_params`' recorded signals.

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

from . import folds, me_points

METRICS = ("events", "iet_mean", "iet_min", "iy2", "ymax_tail", "shat_max")

# What a point computes, part of every point's id (etsmc_sweep.study.point_id): the coupling
# loop (semantics section 4, both engines alike) and the definitions of METRICS.  A change
# to either gives every point a new id, so no table mixes results of both.
POINT_SEMANTICS = "semantics-4-master/controller-first; metrics/2 (etsmc_sweep.folds)"

CS_COUPLINGS = ("derivative", "hold")
COUPLINGS = CS_COUPLINGS + (me_points.CONTINUOUS,)


def semantics(coupling: str) -> str:
    """What a point of this coupling computes (part of its id)."""
    return me_points.ME_POINT_SEMANTICS if coupling == me_points.CONTINUOUS else POINT_SEMANTICS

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
    me_points.forget_runners()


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
             engine: str | None = None, solver: dict | None = None) -> dict:
    """Run one point; returns the metrics (raises on an FMU error).  ``solver``: the settings
    of a continuous point (:data:`etsmc_sweep.me_points.DEFAULT_SOLVER`)."""
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling must be one of {COUPLINGS}, not {coupling!r}")
    if not (h > 0 and T > 0 and math.isfinite(T) and math.isfinite(h)):
        raise ValueError(f"need T > 0 and h > 0 (T={T}, h={h})")
    engine = engine or default_engine()
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, not {engine!r}")
    continuous = coupling == me_points.CONTINUOUS
    if engine == "native" and not (me_points.available() if continuous else native.available()):
        # e.g. a worker the compiled module was not shipped to: the fmpy loop gives the same
        # results, only slower; say so once per process
        if not STATS["fallbacks"]:
            logging.getLogger("etsmc_sweep").warning(
                "%s", me_points.ENGINE_NOTE if continuous else ENGINE_NOTE)
        STATS["fallbacks"] += 1
        engine = "fmpy"
    if continuous:
        return me_points.simulate(ctrl_params, plant_params, T, h, t0,
                                  solver or me_points.DEFAULT_SOLVER, ctrl_path, plant_path,
                                  engine)
    N = int(round(T / h))
    if engine == "native":
        return _native_point(ctrl_params, plant_params, t0, h, N, coupling, ctrl_path,
                             plant_path, reuse)
    tgrid = t0 + h * np.arange(N + 1)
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
    """The point on fmpy through :class:`etsmc_tools.coupling.Coupling`, folding the figures
    of :func:`etsmc_sweep.folds.point_summaries` from the samples the native runner folds:
    the controller's shat and eventCount after it got the inputs of t_i, the plant's y at
    t_i."""
    n = len(np.asarray(plant_params["x0"]).reshape(-1))
    t0, stop = float(tgrid[0]), float(tgrid[-1])
    loop = coupling_loop.start(ctrl, plant, ctrl_params, plant_params, t0, stop,
                               coupling=coupling, after_real=["u", "shat"],
                               after_int=["eventCount"])
    specs = folds.point_summaries(t0, N * h)
    fold = {s["name"]: folds.Fold(s) for s in specs}
    on_ec = [fold[s["name"]] for s in specs if s["signal"] == "controller.eventCount"]
    on_shat = [fold[s["name"]] for s in specs if s["signal"] == "controller.shat"]
    on_y = [fold[s["name"]] for s in specs if s["signal"] == "plant.y"]
    for i in range(N + 1):
        t = float(tgrid[i])
        loop.feed()               # the inputs of t_i
        loop.read_ctrl()          # u(t_i), shat(t_i), eventCount(t_i)
        for f in on_ec:
            f.add(t, float(loop.ints[0]))
        for f in on_shat:
            f.add(t, loop.reals[1])
        for f in on_y:
            f.add(t, loop.xy[n])
        if i == N:
            break
        loop.advance(t, h)
    return _figures(f.finish() for f in fold.values())


def _figures(values) -> dict:
    """METRICS from the folded values (in the order of point_summaries)."""
    out = dict(zip(METRICS, values))
    events = out["events"]
    out["events"] = int(events) if math.isfinite(events) else events
    return out


def _native_point(ctrl_params, plant_params, t0, h, N, coupling, ctrl_path, plant_path,
                  reuse):
    """The point through the native runner, which folds the figures while it runs
    (:func:`etsmc_sweep.folds.point_summaries`) and records nothing."""
    if reuse == "instantiate":
        native.forget_runners()
    r = native.runner(ctrl_path, plant_path)
    before = r.stats()
    specs = folds.point_summaries(t0, N * h)
    try:
        got = native.run_summaries(ctrl_params, plant_params, N * h, h, specs, coupling, t0,
                                   ctrl_path, plant_path)
    except native.NativeRunError as exc:
        exc.sweep_message = " ".join(str(exc).split())
        raise
    finally:
        after = r.stats()
        STATS["instantiations"] += after["instantiations"] - before["instantiations"]
        STATS["resets"] += after["resets"] - before["resets"]
    return _figures(got[s["name"]] for s in specs)


def run_point(point: dict, settings: dict) -> dict:
    """Task body: never raises; returns a row (metrics, status, error, wall, cpu, worker)."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    row = {"id": point["id"], "status": "ok", "error": "", "worker": f"{socket.gethostname()}:{os.getpid()}"}
    row.update({m: math.nan for m in METRICS})
    try:
        ctrl, plant, T, h = example_params(settings["example"], None, point["overrides"])
        res = simulate(ctrl, plant, T, h, point.get("coupling", settings.get("coupling")),
                       settings["ctrl_path"], settings["plant_path"],
                       reuse=settings.get("reuse", "reset"), engine=settings.get("engine"),
                       solver=settings.get("solver"))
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

