"""Independent numpy/scipy implementation of the ETSMC the semantics (sections 1-4 and 6).

Nothing here calls the FMUs: this module is the yardstick the FMUs are measured with.

* :class:`ReferenceController` -- semantics sections 1-4: constants, the four trigger modes with
  ``tauMin``/``samplePeriod`` and the intermittent self-trigger [I-4], the held law (13)
  [I-3], the algebraic ``dhat`` [I-2] and the estimator ODE solved per communication step
  with LSODA (``scipy.integrate.odeint``, rtol 1e-12, atol 1e-18 in units of y, analytic
  Jacobian; it is stiff-capable and error-controlled).  ``method='Radau'`` or
  ``'DOP853'`` switch to ``solve_ivp`` for cross-checks (much slower).
* :class:`ReferencePlant` -- semantics section 6: exact step of x' = A x + B (u + d) for a
  control that is constant or a ramp over the step, through ``scipy.linalg.expm`` of the
  system augmented with [u, du/dt, sin, cos, 1], cached per step size.
* :func:`run_coupled` / :func:`run_coupled_params` -- the Gauss-Seidel master of semantics
  section 4 (controller first; the plant gets u0 and the ramp slope (u1-u0)/h,
  ``coupling='derivative'``) and the master that holds u0 over the step
  (``coupling='hold'``, what a master without input derivatives does).

Time comparisons of the trigger rules use a tolerance of 1e-6*h (h = current step).

Recorded arrays (index i <-> communication point t_i = t0 + i h, i = 0..N):

=================  =============================================================
t, x, y, d         plant time, state, output, applied disturbance at t_i
u, yhat            controller state at t_i (before the step from t_i)
e, dhat, shat      the paper's (6), (8), (9) from the inputs at t_i and the state at t_i (what
                   the trigger check at t_i sees)
e_out, dhat_out,   the same quantities with the inputs of the step that ended at t_i
shat_out           (y(t_i-1), x(t_i-1) held): what an FMU whose outputs have no direct
                   feedthrough reports at t_i
s                  true sliding variable sx x + CB (u + d) (not available to an FMU)
omega              held rate in force over [t_i, t_i+1] (after the trigger check at t_i)
triggered          the trigger check at t_i fired (index 0: the initial sample, True;
                   index N: no check at the end time, False)
eventCount         events so far, t0 included, after the check at t_i
interEventTime, nextEventTime, zenoBound   controller outputs after the check at t_i
event_times, event_zeno, event_index       one entry per event
=================  =============================================================
"""

from __future__ import annotations

import math
import time as _time

import numpy as np
from scipy.integrate import odeint, solve_ivp
from scipy.linalg import expm

from .examples import TRIGGER_MODES, example_params

MODE_NAMES = {v: k for k, v in TRIGGER_MODES.items()}


def sgn(v: float) -> float:
    """sign with sgn(0) = 0 (semantics section 1)."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


def _mode_name(trigger) -> str:
    if isinstance(trigger, str):
        if trigger not in TRIGGER_MODES:
            raise ValueError(f"unknown trigger mode {trigger!r}")
        return trigger
    return MODE_NAMES[int(trigger)]


class ControllerConstants:
    """Constants of semantics section 1, computed once at initialization."""

    def __init__(self, p: dict):
        A = np.array(p["A"], dtype=float)
        B = np.array(p["B"], dtype=float).reshape(-1)
        C = np.array(p["C"], dtype=float).reshape(-1)
        n = B.size
        if A.shape != (n, n) or C.size != n:
            raise ValueError(f"inconsistent shapes A{A.shape} B{B.shape} C{C.shape}")
        scalars = ["lambda", "K", "beta", "rho", "epsilon", "gamma", "theta",
                   "samplePeriod", "tauMin", "uStart", "estimatorTolerance"]
        for name in scalars:
            if not math.isfinite(float(p[name])):
                raise ValueError(f"parameter {name} is not finite")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(C))):
            raise ValueError("A, B or C has a non-finite entry")
        lam = float(p["lambda"])
        self.n = n
        self.A, self.B, self.C = A, B, C
        self.lam = lam
        self.K = float(p["K"])
        self.beta = float(p["beta"])
        self.rho = float(p["rho"])
        self.eps = float(p["epsilon"])
        self.gamma = float(p["gamma"])
        self.theta = float(p["theta"])
        self.samplePeriod = float(p["samplePeriod"])
        self.tauMin = float(p["tauMin"])
        self.uStart = float(p["uStart"])
        self.startOnSurface = bool(p["startOnSurface"])
        self.mode = _mode_name(p["trigger"])
        if self.eps <= 0.0:
            raise ValueError("epsilon must be > 0")
        self.CB = float(C @ B)
        if self.CB == 0.0:
            raise ValueError("C B = 0: relative degree is not one")
        self.CA = C @ A
        self.kx = C @ A @ A + lam * (C @ A)
        self.ku = float(C @ A @ B + lam * (C @ B))
        self.sx = C @ A + lam * C
        self.normA = float(np.linalg.norm(A, 2))
        self.normC = float(np.linalg.norm(C))
        if self.normA == 0.0:
            raise ValueError("||A|| = 0: the bounds of semantics section 1 are undefined")
        self.g = self.normA ** 2 + abs(lam) * self.normA
        self.rho1_gain = self.normA + abs(lam) * self.normC   # [I-1]
        self.beta1 = self.gamma / self.normA
        self.sBand = self.gamma / self.normA

    def rho1(self, r: float) -> float:
        return self.rho1_gain * r

    def zeno_bound(self, norm_xk: float) -> float:
        """Tzeno_k of Theorem 3, eq. (16) with [I-1]."""
        return math.log1p(self.gamma / ((self.normA + abs(self.lam)) * (self.rho1(norm_xk) + self.beta1))) / self.normA

    def c_k(self, yk: float) -> float:
        """slope of ebar in the intermittent rule [I-4]."""
        return self.gamma * self.normC / (self.normA + abs(self.lam)) + self.rho1(abs(yk)) + self.beta1


class EstimatorSolver:
    """Solves e' = p + q tau - beta e - k e/(|e| + eps), k = CB rho, over [0, h].

    This is the estimator ODE of semantics section 4 written for e = y - yhat with the step's
    inputs: y(t+tau) = y + ydot tau, x(t+tau) = x + xdot tau, u(t+tau) = u + (omega/CB) tau,
    p = ydot - CA x - CB u, q = -CA xdot - omega.
    """

    def __init__(self, beta: float, k: float, eps: float, method: str = "LSODA",
                 rtol: float = 1e-12, atol: float = 1e-18):
        self.beta, self.k, self.eps = beta, k, eps
        self.method, self.rtol, self.atol = method, rtol, atol
        beta_, k_, eps_ = beta, k, eps

        def f(t, e, p, q):
            ee = e[0]
            return [p + q * t - beta_ * ee - k_ * ee / (abs(ee) + eps_)]

        def jac(t, e, p, q):
            a = abs(e[0]) + eps_
            return [[-beta_ - k_ * eps_ / (a * a)]]

        self._f, self._jac = f, jac

    def rhs(self, t, e, p, q):
        return self._f(t, [e], p, q)[0]

    def solve(self, e0: float, h: float, p: float, q: float) -> float:
        if self.method == "LSODA":
            sol, info = odeint(self._f, [e0], [0.0, h], args=(p, q), Dfun=self._jac, tfirst=True,
                               rtol=self.rtol, atol=self.atol, mxstep=200000, full_output=True)
            if info["message"] != "Integration successful.":
                raise RuntimeError(f"estimator integration failed: {info['message']}")
            return float(sol[-1, 0])
        kw = {"jac": self._jac} if self.method in ("Radau", "BDF") else {}
        sol = solve_ivp(self._f, (0.0, h), [e0], method=self.method, args=(p, q),
                        rtol=self.rtol, atol=self.atol, **kw)
        if not sol.success:
            raise RuntimeError(f"estimator integration failed: {sol.message}")
        return float(sol.y[0, -1])


class ReferenceController:
    """The controller of semantics sections 2-4, stepped like the FMU (inputs at t, then [t, t+h])."""

    def __init__(self, params: dict, method: str = "LSODA", rtol: float = 1e-12, atol: float = 1e-18):
        self.params = dict(params)
        self.c = ControllerConstants(params)
        c = self.c
        self.solver = EstimatorSolver(c.beta, c.CB * c.rho, c.eps, method, rtol, atol)
        self.initialized = False

    # --- helpers -------------------------------------------------------------------------
    def nu(self, e: float) -> float:
        return self.c.rho * e / (abs(e) + self.c.eps)

    def outputs(self, x, y: float) -> dict:
        """e, nu, dhat, shat from inputs (x, y) and the current state (semantics section 2)."""
        c = self.c
        e = y - self.yhat
        nu = self.nu(e)
        dhat = c.beta * e / c.CB + nu                                    # (8) [I-2]
        shat = float(c.sx @ np.asarray(x, float)) + c.CB * (self.u + dhat)   # (9)
        return {"e": e, "nu": nu, "dhat": dhat, "shat": shat}

    def _sample(self, t: float, x, y: float):
        """Sample and hold at a triggering instant (semantics section 2, [I-3])."""
        c = self.c
        x = np.asarray(x, float)
        out = self.outputs(x, y)
        self.omega = float(-(c.kx @ x) - c.ku * self.u - c.K * sgn(out["shat"]))   # (13), (26)
        if self.eventCount > 0:
            self.interEventTime = t - self.tk
        self.tk, self.yk, self.yhatk, self.xk = t, y, self.yhat, x.copy()
        self.zenoBound = c.zeno_bound(float(np.linalg.norm(x)))
        if c.mode == "intermittent":
            self.nextEventTime = t + max(c.theta * abs(self.yhatk) / c.c_k(self.yk), c.tauMin)   # [I-4]
        elif c.mode == "periodic":
            self.nextEventTime = t + max(c.samplePeriod, c.tauMin)
        else:
            self.nextEventTime = t + c.tauMin
        self.eventCount += 1
        self.event_times.append(t)
        self.event_zeno.append(self.zenoBound)

    def _fires(self, t: float, h: float, y: float) -> bool:
        c = self.c
        tol = 1e-6 * h
        elapsed = t - self.tk
        if c.mode == "intermittent":
            return t >= self.nextEventTime - tol
        if elapsed < c.tauMin - tol:
            return False
        if c.mode == "periodic":
            return elapsed >= c.samplePeriod - tol
        if c.mode == "outputSampling":
            return c.g * abs(y - self.yk) > c.gamma
        return c.g * abs(y - self.yhatk) > c.gamma   # estimateSampling, (12) and (14)

    # --- FMU-like interface ----------------------------------------------------------------
    def initialize(self, t0: float, x0, y0: float):
        """Exit of initialization mode (semantics section 4)."""
        c = self.c
        x0 = np.asarray(x0, float)
        if not (np.all(np.isfinite(x0)) and math.isfinite(y0)):
            raise ValueError("non-finite input")
        self.t = t0
        self.yhat = float(y0)
        self.u = -float(c.sx @ x0) / c.CB if c.startOnSurface else c.uStart
        self.omega = 0.0
        self.eventCount = 0
        self.interEventTime = 0.0
        self.event_times, self.event_zeno = [], []
        self.triggered = True
        self._sample(t0, x0, y0)
        self.t_eval = t0
        self.initialized = True

    def do_step(self, t: float, h: float, x, y: float, xdot=None, ydot: float | None = None) -> bool:
        """fmi2DoStep(t, h) with inputs (x, y) at t; optional first-order input derivatives."""
        if not self.initialized:
            raise RuntimeError("not initialized")
        if not h > 0.0:
            raise ValueError("step size must be > 0")
        if abs(t - self.t) > 8 * np.finfo(float).eps * max(abs(t), abs(self.t), h):
            raise ValueError(f"step starts at {t!r}, last step ended at {self.t!r}")
        x = np.asarray(x, float)
        if not (np.all(np.isfinite(x)) and math.isfinite(y)):
            raise ValueError("non-finite input")
        c = self.c
        tol = 1e-6 * h
        if abs(t - self.t_eval) > tol:          # never twice at the same instant
            self.t_eval = t
            self.triggered = self._fires(t, h, y)
            if self.triggered:
                self._sample(t, x, y)
        # integrate over [t, t+h]
        xd = np.zeros_like(x) if xdot is None else np.asarray(xdot, float)
        yd = 0.0 if ydot is None else float(ydot)
        e0 = y - self.yhat
        p = yd - float(c.CA @ x) - c.CB * self.u
        q = -float(c.CA @ xd) - self.omega
        e1 = self.solver.solve(e0, h, p, q)
        self.yhat = (y + yd * h) - e1
        self.u = self.u + self.omega / c.CB * h
        self.t = t + h
        return self.triggered

    @property
    def du(self) -> float:
        """first output derivative of u (semantics section 4): omega / CB."""
        return self.omega / self.c.CB


class PlantParameters:
    """The plant's parameters (semantics section 6) as arrays: the model A, B, C of
    x' = A x + B (u + d), y = C x, the start state x0 and the disturbance
    d(t) = a sin(w t + phi) + off."""

    def __init__(self, params: dict):
        self.A = np.array(params["A"], float)
        self.B = np.array(params["B"], float).reshape(-1)
        self.C = np.array(params["C"], float).reshape(-1)
        self.x0 = np.array(params["x0"], float).reshape(-1)
        self.a = float(params["dAmplitude"])
        self.w = float(params["dFrequency"])
        self.phi = float(params["dPhase"])
        self.off = float(params["dOffset"])
        self.n = self.B.size


class ReferencePlant(PlantParameters):
    """Exact plant step (semantics section 6) through the augmented matrix exponential.

    Augmented state z = [x, u, du/dt, sin(w t + phi), cos(w t + phi), 1] with
    x' = A x + B u + a B sin + offset B,  u' = du/dt,  (du/dt)' = 0,  sin' = w cos,
    cos' = -w sin, 1' = 0.  dIn (held over a step) is added to u.
    """

    def __init__(self, params: dict, transition_scale: float = 1.0):
        """transition_scale != 1 multiplies the step's transition matrix (sensitivity
        studies: 1 + 2**-52 is a persistent one-ulp perturbation of every step)."""
        super().__init__(params)
        self.transition_scale = transition_scale
        self._cache: dict[float, np.ndarray] = {}
        self.initialize(0.0)

    def initialize(self, t0: float):
        self.t = t0
        self.x = self.x0.copy()
        self.u = 0.0
        self.dIn = 0.0

    def augmented_matrix(self) -> np.ndarray:
        n = self.n
        M = np.zeros((n + 5, n + 5))
        M[:n, :n] = self.A
        M[:n, n] = self.B
        M[:n, n + 2] = self.a * self.B
        M[:n, n + 4] = self.off * self.B
        M[n, n + 1] = 1.0
        M[n + 2, n + 3] = self.w
        M[n + 3, n + 2] = -self.w
        return M

    def transition(self, h: float) -> np.ndarray:
        P = self._cache.get(h)
        if P is None:
            P = expm(self.augmented_matrix() * h)[: self.n, :] * self.transition_scale
            self._cache[h] = P
        return P

    def disturbance(self, t: float, dIn: float = 0.0) -> float:
        return self.a * math.sin(self.w * t + self.phi) + self.off + dIn

    @property
    def y(self) -> float:
        return float(self.C @ self.x)

    def derivatives(self, t: float | None = None, u: float | None = None, dIn: float | None = None):
        """(x', y') at the current state."""
        t = self.t if t is None else t
        u = self.u if u is None else u
        dIn = self.dIn if dIn is None else dIn
        xd = self.A @ self.x + self.B * (u + self.disturbance(t, dIn))
        return xd, float(self.C @ xd)

    def do_step(self, t: float, h: float, u: float, du: float = 0.0, dIn: float = 0.0):
        if not h > 0.0:
            raise ValueError("step size must be > 0")
        arg = self.w * t + self.phi
        z = np.concatenate([self.x, [u + dIn, du, math.sin(arg), math.cos(arg), 1.0]])
        self.x = self.transition(h) @ z
        self.t = t + h
        self.u = u + du * h
        self.dIn = dIn
        return self.x


def run_coupled_params(ctrl_params: dict, plant_params: dict, T: float, h: float,
                       coupling: str = "derivative", t0: float = 0.0, method: str = "LSODA",
                       progress=None, transition_scale: float = 1.0,
                       ctrl_derivatives: bool = False) -> dict:
    """Run the semantics section 4 master over [t0, t0+T] with N = round(T/h) steps of size h.
    ``transition_scale``: see :class:`ReferencePlant` (1.0: the exact plant).
    ``ctrl_derivatives``: beyond semantics section 4, the master also hands the controller the plant's
    output derivatives x'(t), y'(t) (with u(t) applied) as first-order input derivatives, so
    that the estimator sees x and y extrapolated over the step instead of held."""
    if coupling not in ("derivative", "hold"):
        raise ValueError("coupling must be 'derivative' or 'hold'")
    wall0 = _time.perf_counter()
    N = int(round(T / h))
    ctrl = ReferenceController(ctrl_params, method=method)
    plant = ReferencePlant(plant_params, transition_scale)
    plant.initialize(t0)
    c = ctrl.c
    n = plant.n
    t = t0 + h * np.arange(N + 1)
    X = np.empty((N + 1, n))
    Y, U, D, S = (np.empty(N + 1) for _ in range(4))
    SH, DH, YH, E, OM, IET, NET, ZB = (np.empty(N + 1) for _ in range(8))
    EO, DHO, SHO = (np.empty(N + 1) for _ in range(3))
    TRIG = np.zeros(N + 1, bool)
    EC = np.zeros(N + 1, np.int64)

    x = plant.x.copy()
    y = plant.y
    ctrl.initialize(t0, x, y)
    out0 = ctrl.outputs(x, y)
    EO[0], DHO[0], SHO[0] = out0["e"], out0["dhat"], out0["shat"]
    derivative = coupling == "derivative"
    sx, CB = c.sx, c.CB
    for i in range(N + 1):
        ti = t[i]
        out = ctrl.outputs(x, y)
        X[i] = x
        Y[i] = y
        U[i] = ctrl.u
        YH[i] = ctrl.yhat
        E[i], DH[i], SH[i] = out["e"], out["dhat"], out["shat"]
        D[i] = plant.disturbance(ti)
        S[i] = float(sx @ x) + CB * (ctrl.u + D[i])
        if i == N:
            break
        u0 = ctrl.u
        if ctrl_derivatives:
            xd, yd = plant.derivatives(ti, u0, 0.0)
            ctrl.do_step(ti, h, x, y, xd, yd)
        else:
            ctrl.do_step(ti, h, x, y)
        u1 = ctrl.u
        TRIG[i] = ctrl.triggered
        EC[i] = ctrl.eventCount
        oo = ctrl.outputs(x, y)
        EO[i + 1], DHO[i + 1], SHO[i + 1] = oo["e"], oo["dhat"], oo["shat"]
        OM[i], IET[i], NET[i], ZB[i] = ctrl.omega, ctrl.interEventTime, ctrl.nextEventTime, ctrl.zenoBound
        plant.do_step(ti, h, u0, (u1 - u0) / h if derivative else 0.0)
        x = plant.x
        y = plant.y
        if progress is not None and i % 5000 == 0:
            progress(i, N)
    TRIG[N] = False
    EC[N] = EC[N - 1] if N > 0 else ctrl.eventCount
    OM[N], IET[N], NET[N], ZB[N] = ctrl.omega, ctrl.interEventTime, ctrl.nextEventTime, ctrl.zenoBound
    ev_t = np.array(ctrl.event_times)
    return {
        "t": t, "x": X, "y": Y, "u": U, "d": D, "s": S, "shat": SH, "dhat": DH, "yhat": YH, "e": E,
        "e_out": EO, "dhat_out": DHO, "shat_out": SHO, "omega": OM, "triggered": TRIG, "eventCount": EC, "interEventTime": IET,
        "nextEventTime": NET, "zenoBound": ZB,
        "event_times": ev_t, "event_zeno": np.array(ctrl.event_zeno),
        "event_index": np.rint((ev_t - t0) / h).astype(np.int64),
        "meta": {"source": "reference", "coupling": coupling, "T": T, "h": h, "N": N,
                 "ctrl_derivatives": ctrl_derivatives,
                 "mode": c.mode, "wall": _time.perf_counter() - wall0,
                 "ctrl_params": dict(ctrl_params), "plant_params": dict(plant_params),
                 "constants": {"CB": c.CB, "g": c.g, "sBand": c.sBand, "normA": c.normA,
                               "normC": c.normC, "beta1": c.beta1, "rho1_gain": c.rho1_gain}},
    }


def run_coupled(example: str = "va", mode: str = "estimateSampling", coupling: str = "derivative",
                T: float | None = None, h: float | None = None, overrides: dict | None = None,
                method: str = "LSODA", progress=None, transition_scale: float = 1.0,
                ctrl_derivatives: bool = False) -> dict:
    """Reference run of an example (see :mod:`etsmc_tools.examples`); same signature as
    :func:`etsmc_tools.master.run_coupled`."""
    ctrl, plant, T0, h0 = example_params(example, mode, overrides)
    res = run_coupled_params(ctrl, plant, T0 if T is None else T, h0 if h is None else h,
                             coupling, method=method, progress=progress,
                             transition_scale=transition_scale, ctrl_derivatives=ctrl_derivatives)
    res["meta"]["example"] = example
    return res


def run_controller_open_loop(ctrl_params: dict, t: np.ndarray, x: np.ndarray, y: np.ndarray,
                             method: str = "LSODA") -> dict:
    """Standalone controller with inputs sampled at the grid t and held over each step
    (what fmpy.simulate_fmu does with a continuous input signal).  Returns the outputs
    after each step (the values at t[i+1]) as simulate_fmu records them, plus t[0]."""
    ctrl = ReferenceController(ctrl_params, method=method)
    N = len(t) - 1
    U, YH, OM, EC, TRIG = np.empty(N + 1), np.empty(N + 1), np.empty(N + 1), np.empty(N + 1, np.int64), np.zeros(N + 1, bool)
    ctrl.initialize(t[0], x[0], y[0])
    U[0], YH[0], OM[0], EC[0], TRIG[0] = ctrl.u, ctrl.yhat, ctrl.omega, ctrl.eventCount, ctrl.triggered
    for i in range(N):
        ctrl.do_step(t[i], t[i + 1] - t[i], x[i], y[i])
        U[i + 1], YH[i + 1], OM[i + 1], EC[i + 1], TRIG[i + 1] = ctrl.u, ctrl.yhat, ctrl.omega, ctrl.eventCount, ctrl.triggered
    return {"t": np.asarray(t), "u": U, "yhat": YH, "omega": OM, "eventCount": EC, "triggered": TRIG,
            "event_times": np.array(ctrl.event_times)}
