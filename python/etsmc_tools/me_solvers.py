"""The integrators of the closed-loop Model Exchange master (:mod:`etsmc_tools.me_master`).

Both advance the coupled state vector one accepted step at a time towards a stop time (the
next time event or the end), locate sign changes of the event indicators inside the step, and
restart after every event.  The master does the rest (FMI calls, event iteration, rows):

* ``step(tstop)`` takes one accepted step, at most to ``tstop``, and returns ``(t, kind)``:
  ``"step"`` (an ordinary step end), ``"tstop"`` (reached the stop time exactly) or ``"root"``
  (an event indicator changed sign in the step; ``t`` is the first instant at which it has,
  located inside the step); ``self.z`` then holds the state at ``t``;
* ``interpolate(t)`` is the solver's dense output at ``t`` within the last step;
* ``reinit(t, z)`` restarts at ``(t, z)`` after an event;
* ``rhs_count`` counts right-hand-side evaluations.

``Cvode`` is SUNDIALS CVODE (BDF, dense Newton, its own root finding) through fmpy's
bindings; ``RadauStepper`` is scipy's Radau IIA (order 5, finite-difference Jacobian) with
root location on its dense output.  CVODE is the faster; Radau's global error is the smaller
at tight tolerances (docs/model-exchange.md, "What continuous monitoring shows").
"""

from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, byref, c_int, c_long, c_void_p

import numpy as np
from fmpy.sundials import (CV_BDF, CV_ROOT_RETURN, CVode, CVodeCreate, CVodeFree, CVodeInit,
                           CVodeReInit, CVodeRootInit, CVodeSetLinearSolver, CVodeSetMaxNumSteps,
                           CVodeSetMaxStep, CVodeSetNoInactiveRootWarn, CVodeSVtolerances, CVRhsFn,
                           CVRootFn, N_VDestroy_Serial, N_VNew_Serial, NV_DATA_S, SUN_COMM_NULL,
                           SUNContext, SUNContext_Create, SUNDenseMatrix, SUNLinSol_Dense, realtype)
from fmpy.sundials.libraries import sundials_core, sundials_cvode
from fmpy.sundials.sundials_nvector import N_Vector
from scipy.integrate import Radau

# CVODE functions fmpy does not bind
CV_ONE_STEP = 2
CV_TSTOP_RETURN = 1
_CVodeSetStopTime = sundials_cvode.CVodeSetStopTime
_CVodeSetStopTime.argtypes = [c_void_p, realtype]
_CVodeSetStopTime.restype = c_int
_CVodeGetDky = sundials_cvode.CVodeGetDky
_CVodeGetDky.argtypes = [c_void_p, realtype, c_int, N_Vector]
_CVodeGetDky.restype = c_int
_CVodeGetNumRhsEvals = sundials_cvode.CVodeGetNumRhsEvals
_CVodeGetNumRhsEvals.argtypes = [c_void_p, POINTER(c_long)]
_CVodeGetNumRhsEvals.restype = c_int
# ... and the destructors (fmpy's own CVodeSolver leaves these objects to the process)
_SUNMatDestroy = sundials_core.SUNMatDestroy
_SUNMatDestroy.argtypes = [c_void_p]
_SUNMatDestroy.restype = None
_SUNLinSolFree = sundials_core.SUNLinSolFree
_SUNLinSolFree.argtypes = [c_void_p]
_SUNLinSolFree.restype = c_int
_SUNContext_Free = sundials_core.SUNContext_Free
_SUNContext_Free.argtypes = [c_void_p]
_SUNContext_Free.restype = c_int

SOLVERS = ("cvode", "radau")


def _check(flag, what):
    if flag < 0:
        raise RuntimeError(f"CVODE: {what} failed with flag {flag}")


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(POINTER(ctypes.c_double))


class Cvode:
    """CVODE in CV_ONE_STEP mode with its stop time and root finding.

    ``rhs(t, zp, dp)`` and ``roots(t, zp, gp)`` take ctypes pointers and may raise: an
    exception inside a callback is kept and raised after CVode returns (never into C)."""

    def __init__(self, rhs, roots, t0: float, z0: np.ndarray, nz: int, rtol: float,
                 atol: np.ndarray, max_step: float):
        self.nx = nx = z0.size
        self.z = z0.copy()
        self.failure: list[BaseException] = []
        self.sunctx = SUNContext()
        self.mem = self.A = self.LS = None
        self.vectors = []
        _check(SUNContext_Create(SUN_COMM_NULL, byref(self.sunctx)), "SUNContext_Create")
        self.vectors = [N_VNew_Serial(nx, self.sunctx) for _ in range(3)]
        self.zv, self.zdense, abstol = self.vectors
        self.zp = NV_DATA_S(self.zv)
        tolp = NV_DATA_S(abstol)
        for i in range(nx):
            self.zp[i] = z0[i]
            tolp[i] = atol[i]

        def rhs_c(t, y, ydot, _):
            try:
                rhs(t, NV_DATA_S(y), NV_DATA_S(ydot))
                return 0
            except Exception as exc:
                self.failure.append(exc)
                return -1

        def roots_c(t, y, gout, _):
            try:
                roots(t, NV_DATA_S(y), gout)
                return 0
            except Exception as exc:
                self.failure.append(exc)
                return -1

        self._callbacks = (CVRhsFn(rhs_c), CVRootFn(roots_c))     # kept alive with the solver
        self.mem = CVodeCreate(CV_BDF, self.sunctx)
        _check(CVodeInit(self.mem, self._callbacks[0], t0, self.zv), "CVodeInit")
        _check(CVodeSVtolerances(self.mem, rtol, abstol), "CVodeSVtolerances")
        _check(CVodeRootInit(self.mem, nz, self._callbacks[1]), "CVodeRootInit")
        self.A = SUNDenseMatrix(nx, nx, self.sunctx)
        self.LS = SUNLinSol_Dense(self.zv, self.A, self.sunctx)
        _check(CVodeSetLinearSolver(self.mem, self.LS, self.A), "CVodeSetLinearSolver")
        _check(CVodeSetMaxStep(self.mem, max_step), "CVodeSetMaxStep")
        _check(CVodeSetMaxNumSteps(self.mem, 100000), "CVodeSetMaxNumSteps")
        _check(CVodeSetNoInactiveRootWarn(self.mem), "CVodeSetNoInactiveRootWarn")
        self.tret = realtype(t0)
        self.t = t0
        self._rhs_before_reinit = 0         # CVodeReInit resets CVODE's counters

    def step(self, tstop: float) -> tuple[float, str]:
        _check(_CVodeSetStopTime(self.mem, tstop), "CVodeSetStopTime")
        flag = CVode(self.mem, tstop, self.zv, byref(self.tret), CV_ONE_STEP)
        if self.failure:
            raise self.failure[0]
        _check(flag, f"CVode at t = {self.t}")
        self.t = self.tret.value
        for i in range(self.nx):
            self.z[i] = self.zp[i]
        return self.t, {CV_ROOT_RETURN: "root", CV_TSTOP_RETURN: "tstop"}.get(flag, "step")

    def interpolate(self, t: float) -> np.ndarray:
        _check(_CVodeGetDky(self.mem, t, 0, self.zdense), "CVodeGetDky")
        p = NV_DATA_S(self.zdense)
        return np.array([p[i] for i in range(self.nx)])

    def reinit(self, t: float, z: np.ndarray) -> None:
        self.z[:] = z
        for i in range(self.nx):
            self.zp[i] = z[i]
        self.t = t
        self._rhs_before_reinit = self.rhs_count
        _check(CVodeReInit(self.mem, t, self.zv), "CVodeReInit")

    @property
    def rhs_count(self) -> int:
        n = c_long()
        _CVodeGetNumRhsEvals(self.mem, byref(n))
        return self._rhs_before_reinit + int(n.value)

    def close(self) -> None:
        if self.mem is not None:
            CVodeFree(byref(c_void_p(self.mem)))
            self.mem = None
        if self.LS is not None:
            _SUNLinSolFree(self.LS)
            self.LS = None
        if self.A is not None:
            _SUNMatDestroy(self.A)
            self.A = None
        for v in self.vectors:
            N_VDestroy_Serial(v)
        self.vectors = []
        if self.sunctx:
            _SUNContext_Free(byref(self.sunctx))
            self.sunctx = None


class RadauStepper:
    """scipy's Radau IIA, one accepted step at a time, with event location.

    After every step the event indicators are evaluated at the step's end; where one has
    changed sign, the crossing is located on the step's dense output by bisection to a time
    tolerance of a few ulps of t, and the step is cut there (the returned instant is the first
    at which the sign has changed, as CVODE returns it). rtol below 1e-13 is taken as 1e-13
    (scipy's floor is 100 machine epsilons, about 2.2e-14)."""

    def __init__(self, rhs, roots, t0: float, z0: np.ndarray, nz: int, rtol: float,
                 atol: np.ndarray, max_step: float):
        self.nx, self.nz = z0.size, nz
        self.rtol, self.atol, self.max_step = max(rtol, 1e-13), np.asarray(atol, float), max_step
        self._dz = np.empty(self.nx)
        self._g = np.empty(max(nz, 1))
        self.rhs_count = 0

        def fun(t, z):
            zc = np.ascontiguousarray(z, float)
            self.rhs_count += 1
            rhs(t, _ptr(zc), _ptr(self._dz))
            return self._dz.copy()

        def indicators(t, z):
            zc = np.ascontiguousarray(z, float)
            roots(t, _ptr(zc), _ptr(self._g))
            return self._g[: self.nz].copy()

        self.fun, self.indicators = fun, indicators
        self.solver = None
        self.tstop = math.nan
        self.reinit(t0, z0)

    def reinit(self, t: float, z: np.ndarray) -> None:
        self.t, self.z = t, np.array(z, float)
        self.solver = None                      # made at the next step, up to its stop time
        self.g = self.indicators(t, self.z) if self.nz else None

    def step(self, tstop: float) -> tuple[float, str]:
        if self.solver is None or tstop != self.tstop:
            self.tstop = tstop
            self.solver = Radau(self.fun, self.t, self.z, tstop, max_step=self.max_step,
                                rtol=self.rtol, atol=self.atol)
        s = self.solver
        msg = s.step()
        if s.status == "failed":
            raise RuntimeError(f"Radau at t = {self.t}: {msg}")
        t_old, t_new = s.t_old, s.t
        self.dense = s.dense_output()
        z_new = s.y.copy()
        if self.nz:
            g_new = self.indicators(t_new, z_new)
            changed = np.flatnonzero(np.sign(g_new) != np.sign(self.g))
            if changed.size:
                t_root = min(self._locate(t_old, t_new, i) for i in changed)
                if t_root < t_new:
                    self.t, self.z = t_root, self.dense(t_root)
                    self.solver = None          # the master restarts at the event
                else:
                    self.t, self.z = t_new, z_new
                self.g = self.indicators(self.t, self.z)
                return self.t, "root"
            self.g = g_new
        self.t, self.z = t_new, z_new
        return t_new, ("tstop" if s.status == "finished" and t_new == tstop else "step")

    def _locate(self, ta: float, tb: float, i: int) -> float:
        """the first instant in (ta, tb] at which indicator i has left its sign at ta."""
        sa = np.sign(self.g[i])
        tol = 4.0 * np.spacing(max(abs(ta), abs(tb), 1.0))
        while tb - ta > tol:
            tm = 0.5 * (ta + tb)
            if np.sign(self.indicators(tm, self.dense(tm))[i]) == sa:
                ta = tm
            else:
                tb = tm
        return tb

    def interpolate(self, t: float) -> np.ndarray:
        return self.dense(t)

    def close(self) -> None:
        self.solver = None
