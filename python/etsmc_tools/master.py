"""Co-simulation masters over the ETSMC FMUs, through fmpy.

* :class:`Slave` -- a thin wrapper around ``fmpy.fmi2.FMU2Slave``: parameters by their semantics names
  (matrices expanded to ``A[1,1]`` ...), values by variable name, and a log of every message
  the FMU sends to the logger callback (``Slave.log``: list of (status, category, message)).
* :func:`run_coupled` -- the semantics section 4 master (``coupling='derivative'``: Gauss-Seidel,
  controller first, u ramp from u0 to u1 for the plant through
  ``fmi2SetRealInputDerivatives``) and the master that holds u0 over the step
  (``coupling='hold'``), stepping through :class:`etsmc_tools.coupling.Coupling`.  Same
  signature and same recorded arrays as :func:`etsmc_tools.reference.run_coupled`.

The FMUs are looked up in ``$ETSMC_DIST`` (default: ``dist/`` of this repository).

Logging: fmpy's native logger proxy (``fmpy.logging.addLoggerProxy``, which formats the
printf-style message) keeps ONE global Python target, the last one registered.  This module
registers a single dispatcher and routes messages to instances by ``componentEnvironment``
(falling back to the instance name); messages that belong to no live :class:`Slave` go to
:data:`ORPHAN_LOG`.
"""

from __future__ import annotations

import atexit
import collections
import ctypes
import itertools
import math
import os
import pathlib
import shutil
import tempfile
import time as _time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real, fmi2ValueReference)
from fmpy import calloc, free

from . import coupling as coupling_loop
from .example_runs import run_example
from .examples import TRIGGER_MODES

# The repository root is two levels above this package (python/etsmc_tools).
DEFAULT_DIST = str(pathlib.Path(__file__).resolve().parents[2] / "dist")
STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


def dist_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("ETSMC_DIST", DEFAULT_DIST))


def fmu_path(name: str) -> pathlib.Path:
    """Path of dist/<name>.fmu (name: 'etsmc' or 'lti_plant')."""
    return dist_dir() / f"{name}.fmu"


# ------------------------------------------------------------------------------------------
# extraction cache: one unzip directory per (path, mtime, size), so that a rebuilt FMU is
# loaded from a new directory (dlopen caches by path).
_EXTRACTED: dict[tuple, tuple] = {}


def load(path) -> tuple:
    """(model_description, unzipdir) of an FMU, extracted once per process and file version."""
    path = pathlib.Path(path)
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    if key not in _EXTRACTED:
        md = read_model_description(str(path))
        unzipdir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix=f"{path.stem}_"))
        _EXTRACTED[key] = (md, unzipdir)
    return _EXTRACTED[key]


@atexit.register
def remove_extracted() -> None:
    """Removes this process's unzip directories (at its exit; a process that leaves with
    ``os._exit`` calls it first).  A library loaded from one stays mapped until the process
    ends, so this is safe with instances still alive."""
    while _EXTRACTED:
        shutil.rmtree(_EXTRACTED.popitem()[1][1], ignore_errors=True)


# ------------------------------------------------------------------------------------------
# logger dispatch
LogRecord = collections.namedtuple("LogRecord", "status category message instance")
ORPHAN_LOG: list[LogRecord] = []
_LOGS: dict[int, list] = {}
_NAMES: dict[str, list] = {}


def _dispatch(env, instanceName, status, category, message):
    try:
        msg = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        name = instanceName.decode("utf-8", "replace") if instanceName else ""
        target = _LOGS.get(env) if env else None
        if target is None:
            target = _NAMES.get(name)
        rec = LogRecord(int(status), cat, msg, name)
        (ORPHAN_LOG if target is None else target).append(rec)
        if os.environ.get("ETSMC_PRINT_LOG"):
            print(f"[{name}] {STATUS[status] if 0 <= status < 6 else status} {cat}: {msg}")
    except Exception:   # never raise into C
        pass


_DISPATCH_C = fmi2CallbackLoggerTYPE(_dispatch)
_ALLOC_C = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE_C = fmi2CallbackFreeMemoryTYPE(free)
_COUNTER = itertools.count(1)


def make_callbacks(env_key: int) -> fmi2CallbackFunctions:
    """fmi2CallbackFunctions whose logger reaches :func:`_dispatch` with env = env_key."""
    cb = fmi2CallbackFunctions()
    cb.logger = _DISPATCH_C
    cb.allocateMemory = _ALLOC_C
    cb.freeMemory = _FREE_C
    cb.componentEnvironment = env_key      # stepFinished stays NULL
    from fmpy.logging import addLoggerProxy
    addLoggerProxy(ctypes.byref(cb))   # (re-)points fmpy's global proxy target at _dispatch
    return cb


def python_logger_for(target: list):
    """A logger for fmpy.simulate_fmu(logger=...) that appends LogRecords to target."""
    def logger(env, instanceName, status, category, message):
        def dec(b):
            return b.decode("utf-8", "replace") if b else ""
        target.append(LogRecord(int(status), dec(category), dec(message), dec(instanceName)))
    return logger


def terminate_and_free(fmu) -> None:
    """fmi2Terminate (which an FMU may refuse, e.g. after an error), then fmi2FreeInstance."""
    try:
        fmu.terminate()
    except Exception:
        pass
    fmu.freeInstance()


class InstantiateError(RuntimeError):
    """fmi2Instantiate returned NULL; .log holds what the FMU logged."""

    def __init__(self, msg, log):
        super().__init__(msg)
        self.log = log


# ------------------------------------------------------------------------------------------
def scalar_params(params: dict) -> dict:
    """Semantics names (docs/semantics.md) -> FMU scalar variable names: A -> A[i,j], B/C/x0 -> B[i] ..., enums to int."""
    out = {}
    for key, val in params.items():
        if isinstance(val, (list, tuple, np.ndarray)):
            arr = np.asarray(val, dtype=float)
            if arr.ndim == 2:
                for i in range(arr.shape[0]):
                    for j in range(arr.shape[1]):
                        out[f"{key}[{i + 1},{j + 1}]"] = float(arr[i, j])
            else:
                for i in range(arr.size):
                    out[f"{key}[{i + 1}]"] = float(arr.reshape(-1)[i])
        elif key == "trigger" and isinstance(val, str):
            out[key] = TRIGGER_MODES[val]
        else:
            out[key] = val
    return out


def expand_params(params: dict, md) -> dict:
    """:func:`scalar_params`, checked against the FMU's variables."""
    names = {v.name for v in md.modelVariables}
    out = scalar_params(params)
    unknown = [k for k in out if k not in names]
    if unknown:
        raise KeyError(f"{md.modelName}: no variables {unknown}")
    return out


class Slave:
    """An instantiated Co-Simulation FMU with name-based access and a captured log."""

    def __init__(self, path, instance_name: str | None = None, guid: str | None = None,
                 logging_on: bool = False, fmi_call_logger=None):
        self.path = pathlib.Path(path)
        self.md, self.unzipdir = load(self.path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.key = next(_COUNTER)
        self.name = instance_name or f"{self.md.coSimulation.modelIdentifier}_{self.key}"
        self.log: list[LogRecord] = []
        _LOGS[self.key] = self.log
        _NAMES[self.name] = self.log
        self.callbacks = make_callbacks(self.key)
        self.fmu = FMU2Slave(guid=self.md.guid if guid is None else guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=self.name, fmiCallLogger=fmi_call_logger)
        self._freed = False
        try:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)
        except Exception as exc:
            _LOGS.pop(self.key, None)
            _NAMES.pop(self.name, None)
            self.fmu.freeLibrary()
            self._freed = True
            text = "; ".join(r.message for r in self.log)
            raise InstantiateError(f"fmi2Instantiate({self.name!r}) failed: {exc}. Log: {text}", self.log) from exc
        self.c = self.fmu.component

    # --- values by name ---------------------------------------------------------------------
    def _typ(self, name):
        t = self.vars[name].type
        return "Integer" if t == "Enumeration" else t

    def set(self, values: dict):
        """Set variables by scalar name (grouped per type, one call per type)."""
        groups: dict[str, tuple[list, list]] = {}
        for name, val in values.items():
            g = groups.setdefault(self._typ(name), ([], []))
            g[0].append(self.vr[name])
            g[1].append(val)
        for typ, (vrs, vals) in groups.items():
            if typ == "Real":
                self.fmu.setReal(vrs, [float(v) for v in vals])
            elif typ == "Integer":
                self.fmu.setInteger(vrs, [int(v) for v in vals])
            elif typ == "Boolean":
                self.fmu.setBoolean(vrs, [bool(v) for v in vals])
            else:
                self.fmu.setString(vrs, [str(v) for v in vals])

    def set_params(self, params: dict):
        self.set(expand_params(params, self.md))

    def get(self, names):
        single = isinstance(names, str)
        names = [names] if single else list(names)
        out = {}
        for typ in ("Real", "Integer", "Boolean", "String"):
            sel = [n for n in names if self._typ(n) == typ]
            if not sel:
                continue
            vrs = [self.vr[n] for n in sel]
            vals = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                    "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[typ](vrs)
            out.update(zip(sel, vals))
        return out[names[0]] if single else [out[n] for n in names]

    def vec(self, base: str, n: int):
        return [f"{base}[{i + 1}]" for i in range(n)]

    # --- life cycle -------------------------------------------------------------------------
    def setup(self, t0=0.0, stop=None, tolerance=None):
        self.fmu.setupExperiment(tolerance=tolerance, startTime=t0, stopTime=stop)

    def enter_init(self):
        self.fmu.enterInitializationMode()

    def exit_init(self):
        self.fmu.exitInitializationMode()

    def do_step(self, t, h, no_prior=False):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h,
                        noSetFMUStatePriorToCurrentPoint=no_prior)

    def messages(self, min_status=0):
        return [r.message for r in self.log if r.status >= min_status]

    def free(self):
        if not self._freed:
            self._freed = True
            terminate_and_free(self.fmu)
            _LOGS.pop(self.key, None)
            _NAMES.pop(self.name, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.free()


# ------------------------------------------------------------------------------------------
def _carr(ctype, n):
    return (ctype * n)()


def run_coupled_params(ctrl_params: dict, plant_params: dict, T: float, h: float,
                       coupling: str = "derivative", t0: float = 0.0, ctrl_path=None,
                       plant_path=None, progress=None, set_stop_time: bool = True,
                       ctrl_derivatives: bool = False, logging_on: bool = False) -> dict:
    """The semantics section 4 master over the FMUs; records the same arrays as the reference.
    ``logging_on``: instantiate with loggingOn (the log is returned in meta['ctrl_log']).
    ``ctrl_derivatives``: also pass the plant's output derivatives x'(t), y'(t) (read after
    u(t) was set on the plant) to the controller with fmi2SetRealInputDerivatives."""
    if coupling not in coupling_loop.COUPLINGS:
        raise ValueError("coupling must be 'derivative' or 'hold'")
    wall0 = _time.perf_counter()
    N = int(round(T / h))
    tgrid = t0 + h * np.arange(N + 1)
    ctrl = Slave(ctrl_path or fmu_path("etsmc"), "controller", logging_on=logging_on)
    plant = Slave(plant_path or fmu_path("lti_plant"), "plant", logging_on=logging_on)
    try:
        n = len(np.asarray(plant_params["x0"]).reshape(-1))
        stop = tgrid[-1] if set_stop_time else None
        post_names = ["u", "omega", "interEventTime", "nextEventTime", "zenoBound"]
        loop = coupling_loop.start(ctrl, plant, ctrl_params, plant_params, t0, stop,
                                   coupling=coupling, ctrl_derivatives=ctrl_derivatives,
                                   after_real=post_names, after_int=["eventCount"],
                                   after_bool=["triggered"])
        P, Cc = plant.fmu, ctrl.fmu
        pc, cc = plant.c, ctrl.c
        VR = fmi2ValueReference
        vr_p_d = (VR * 1)(plant.vr["d"])
        p_d = _carr(fmi2Real, 1)
        pre_names = ["u", "yhat", "e", "dhat", "shat"]
        vr_pre = (VR * 5)(*[ctrl.vr[s] for s in pre_names])
        pre = _carr(fmi2Real, 5)
        post, ec, tr = loop.reals, loop.ints, loop.bools

        X = np.empty((N + 1, n))
        Y, U, D = np.empty(N + 1), np.empty(N + 1), np.empty(N + 1)
        SH, DH, YH, E, OM, IET, NET, ZB = (np.empty(N + 1) for _ in range(8))
        TRIG = np.zeros(N + 1, bool)
        EC = np.zeros(N + 1, np.int64)

        for i in range(N + 1):
            vals = list(loop.xy)
            P.fmi2GetReal(pc, vr_p_d, 1, p_d)
            X[i] = vals[:n]
            Y[i] = vals[n]
            D[i] = p_d[0]
            loop.feed()
            Cc.fmi2GetReal(cc, vr_pre, 5, pre)
            U[i], YH[i], E[i], DH[i], SH[i] = pre
            if i == N:
                break
            loop.advance(tgrid[i], h)
            OM[i], IET[i], NET[i], ZB[i] = post[1], post[2], post[3], post[4]
            EC[i] = ec[0]
            TRIG[i] = bool(tr[0])
            if progress is not None and i % 5000 == 0:
                progress(i, N)
        TRIG[N] = False
        EC[N] = EC[N - 1] if N > 0 else ctrl.get("eventCount")
        OM[N], IET[N], NET[N], ZB[N] = OM[N - 1], IET[N - 1], NET[N - 1], ZB[N - 1]
        consts = dict(zip(["CB", "g", "sBand"], ctrl.get(["CB", "g", "sBand"])))
        consts.update(normA=float(np.linalg.norm(np.asarray(ctrl_params["A"], float), 2)))
    finally:
        ctrl_log, plant_log = list(ctrl.log), list(plant.log)
        ctrl.free()
        plant.free()
    return assemble_run(tgrid, X, Y, U, D, SH, DH, YH, E, OM, IET, NET, ZB, TRIG, EC, consts,
                        ctrl_params, plant_params,
                        {"source": "fmu", "engine": "fmpy", "coupling": coupling, "T": T, "h": h,
                         "N": N, "ctrl_derivatives": ctrl_derivatives,
                         "mode": ctrl_params.get("trigger"), "wall": _time.perf_counter() - wall0,
                         "ctrl_log": ctrl_log, "plant_log": plant_log})


def assemble_run(tgrid, X, Y, U, D, SH, DH, YH, E, OM, IET, NET, ZB, TRIG, EC, consts,
                 ctrl_params, plant_params, meta) -> dict:
    """The recorded arrays of a coupled run as the dict :func:`run_coupled_params` returns:
    the event indices and times, and e, dhat, shat as the trigger check sees them."""
    N = len(tgrid) - 1
    # events: index 0 (the initial sample at t0) + every step whose check raised eventCount
    ev_idx = np.concatenate([[0], 1 + np.flatnonzero(np.diff(EC[:N]) > 0)]).astype(np.int64) if N > 0 \
        else np.array([0], np.int64)
    zeno_ev = ZB[ev_idx]
    # e, dhat, shat as the trigger check sees them: the paper's (6), (8), (9) from the FMU's yhat, u
    # and the inputs at t_i.  The FMU's own outputs (read after the inputs at t_i were set)
    # are kept as *_out: they have no direct feedthrough (ModelStructure dependencies="").
    sx = np.asarray(_sx(ctrl_params))
    CB = consts["CB"]
    rho, eps, beta = (float(ctrl_params[k]) for k in ("rho", "epsilon", "beta"))
    Ef = Y - YH
    DHf = beta * Ef / CB + rho * Ef / (np.abs(Ef) + eps)
    SHf = X @ sx + CB * (U + DHf)
    return {
        "t": tgrid, "x": X, "y": Y, "u": U, "d": D,
        "s": X @ sx + CB * (U + D),
        "shat": SHf, "dhat": DHf, "yhat": YH, "e": Ef,
        "e_out": E, "dhat_out": DH, "shat_out": SH, "omega": OM, "triggered": TRIG,
        "eventCount": EC, "interEventTime": IET, "nextEventTime": NET, "zenoBound": ZB,
        "event_times": tgrid[ev_idx], "event_zeno": zeno_ev, "event_index": ev_idx,
        "meta": dict(meta, ctrl_params=dict(ctrl_params), plant_params=dict(plant_params),
                     constants=consts),
    }


def _sx(p):
    A = np.asarray(p["A"], float)
    C = np.asarray(p["C"], float).reshape(-1)
    return C @ A + float(p["lambda"]) * C


def run_coupled(example: str = "va", mode: str = "estimateSampling", coupling: str = "derivative",
                T: float | None = None, h: float | None = None, overrides: dict | None = None,
                progress=None, **kw) -> dict:
    """FMU run of an example; same signature as :func:`etsmc_tools.reference.run_coupled`."""
    return run_example(run_coupled_params, example, mode, overrides, T, h, stepped=True, coupling=coupling,
                       progress=progress, **kw)


def first_divergence(a: np.ndarray, b: np.ndarray, atol: float, rtol: float = 0.0):
    """Index of the first sample where |a-b| > atol + rtol |b| (None if never)."""
    bad = np.abs(np.asarray(a) - np.asarray(b)) > atol + rtol * np.abs(np.asarray(b))
    if bad.ndim > 1:
        bad = bad.any(axis=tuple(range(1, bad.ndim)))
    idx = np.flatnonzero(bad)
    return int(idx[0]) if idx.size else None


def compare_runs(ref: dict, fmu: dict, names=("x", "y", "u", "yhat", "e", "dhat", "shat", "e_out", "dhat_out", "shat_out", "omega")) -> dict:
    """Max abs difference per variable, first divergent event, for reporting."""
    rep = {}
    for k in names:
        a, b = np.asarray(fmu[k]), np.asarray(ref[k])
        dif = np.abs(a - b)
        if dif.ndim > 1:
            dif = dif.max(axis=1)
        i = int(np.argmax(dif))
        rep[k] = {"max_abs": float(dif[i]), "at_t": float(ref["t"][i]),
                  "scale": float(np.max(np.abs(b))) if b.size else 0.0}
    er, ef = ref["event_times"], fmu["event_times"]
    m = min(er.size, ef.size)
    tol = 1e-6 * ref["meta"]["h"]
    diff = np.flatnonzero(np.abs(er[:m] - ef[:m]) > tol)
    rep["events"] = {"ref": int(er.size), "fmu": int(ef.size),
                     "first_differing_event": int(diff[0]) if diff.size else (m if er.size != ef.size else None),
                     "t_ref": float(er[diff[0]]) if diff.size else None,
                     "t_fmu": float(ef[diff[0]]) if diff.size else None}
    return rep
