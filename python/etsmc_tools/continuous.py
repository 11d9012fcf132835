"""Independent continuous-monitoring reference: the closed loop of semantics section 10 in scipy.

Nothing here calls the FMUs.  The plant and the controller are one ODE in z = [x, yhat, u]

    x'    = A x + B (u + d(t)),            y = C x,   e = y - yhat
    yhat' = CA x + CB (u + nu(e)) + beta e,  nu(e) = rho e / (|e| + epsilon)        (7)
    u'    = omega_k / CB                                                          (13)

integrated by ``scipy.integrate.solve_ivp`` (Radau, analytic Jacobian, rtol/atol given)
from event to event.  The trigger rules are those of semantics section 10, written here from
the equations and not from the FMU code:

* outputSampling / estimateSampling: t_{k+1} = min{ t >= t_k + tauMin : f(t) > 0 } with
  f = g |y - y_k| - gamma or g |y - yhat_k| - gamma.  The segment [t_k, t_k + tauMin] is
  integrated without looking at f; at t_k + tauMin the rule fires at once when f > 0 there;
  otherwise the upward crossings of the two smooth branches +-g (y - ref) - gamma are located
  by solve_ivp's event location (a root of the solver's dense output inside the step, not a
  step end).
* intermittent: a time event at t_k + max(theta |yhat_k| / c_k, tauMin)   ([I-4]);
* periodic: time events every max(samplePeriod, tauMin) (> 0 required).

Every event samples and holds as in section 2 ([I-3]): omega_k = -kx x - ku u - K sgn(shat),
y_k, yhat_k; no state jumps.  Event 1 is at t0 with yhat(t0) = y(t0) and u(t0) = uStart or
-sx x0 / CB (startOnSurface).

The result has the arrays of the co-simulation masters (:mod:`etsmc_tools.reference`): one
row per output-grid point and one row per event (the values right after the event), sorted
by time; ``event_index`` are the event rows.
"""

from __future__ import annotations

import math
import time as _time

import numpy as np
from scipy.integrate import solve_ivp

from .example_runs import run_example
from .reference import ControllerConstants, PlantParameters, sgn


class ZenoRefused(ValueError):
    """The rule would fire again at once after every event (semantics section 10)."""


class ContinuousLoop:
    """Plant + controller as one ODE with the held samples of the last event."""

    def __init__(self, ctrl_params: dict, plant_params: dict):
        self.c = c = ControllerConstants(ctrl_params)
        self.plant = p = PlantParameters(plant_params)
        self.n = n = p.n
        if c.mode in ("estimateSampling", "intermittent") and not c.tauMin > 0.0:
            raise ZenoRefused(f"tauMin must be > 0 for {c.mode} under continuous monitoring")
        if c.mode == "periodic" and not max(c.samplePeriod, c.tauMin) > 0.0:
            raise ZenoRefused("samplePeriod must be > 0 for periodic under continuous monitoring")
        # Jacobian pieces that do not depend on e
        J = np.zeros((n + 2, n + 2))
        J[:n, :n] = p.A
        J[:n, n + 1] = p.B
        J[n, n + 1] = c.CB
        self._J = J
        self.omega = 0.0

    def d(self, t):
        p = self.plant
        return p.a * np.sin(p.w * t + p.phi) + p.off

    def nu(self, e):
        return self.c.rho * e / (np.abs(e) + self.c.eps)

    def rhs(self, t, z):
        c, n = self.c, self.n
        x = z[:n]
        yhat, u = z[n], z[n + 1]
        e = float(self.plant.C @ x) - yhat
        dz = np.empty(n + 2)
        dz[:n] = self.plant.A @ x + self.plant.B * (u + self.d(t))
        dz[n] = float(c.CA @ x) + c.CB * (u + c.rho * e / (abs(e) + c.eps)) + c.beta * e
        dz[n + 1] = self.omega / c.CB
        return dz

    def jac(self, t, z):
        c, n = self.c, self.n
        e = float(self.plant.C @ z[:n]) - z[n]
        a = abs(e) + c.eps
        de = c.CB * c.rho * c.eps / (a * a) + c.beta       # d yhat' / d e
        J = self._J.copy()
        J[n, :n] = c.CA + de * self.plant.C
        J[n, n] = -de
        return J

    def sample(self, t, z):
        """The event at t: sample and hold (section 2, [I-3]); returns the next time event."""
        c, n = self.c, self.n
        x, yhat, u = z[:n], float(z[n]), float(z[n + 1])
        y = float(self.plant.C @ x)
        e = y - yhat
        dhat = c.beta * e / c.CB + c.rho * e / (abs(e) + c.eps)
        shat = float(c.sx @ x) + c.CB * (u + dhat)
        self.omega = float(-(c.kx @ x) - c.ku * u - c.K * sgn(shat))
        self.yk, self.yhatk = y, yhat
        self.zeno = c.zeno_bound(float(np.linalg.norm(x)))
        if c.mode == "intermittent":
            return t + max(c.theta * abs(yhat) / c.c_k(y), c.tauMin)
        if c.mode == "periodic":
            return t + max(c.samplePeriod, c.tauMin)
        return t + c.tauMin

    def reference_level(self):
        return self.yk if self.c.mode == "outputSampling" else self.yhatk

    def f(self, z):
        """the trigger function of section 10 at state z."""
        return self.c.g * abs(float(self.plant.C @ z[:self.n]) - self.reference_level()) - self.c.gamma


def run_continuous_params(ctrl_params: dict, plant_params: dict, T: float, t0: float = 0.0,
                          rtol: float = 1e-10, atol: float = 1e-12, output_interval: float = 1e-3,
                          max_events: int = 10_000_000) -> dict:
    """The continuous-monitoring closed loop over [t0, t0+T] (see the module docstring).
    ``rtol``, ``atol``: solve_ivp's tolerances (atol for every state); ``output_interval``:
    spacing of the recorded grid rows (event rows come on top)."""
    wall0 = _time.perf_counter()
    loop = ContinuousLoop(ctrl_params, plant_params)
    c, n = loop.c, loop.n
    t_end = t0 + T
    grid = t0 + output_interval * np.arange(int(math.floor(T / output_interval + 1e-9)) + 1)
    x0 = loop.plant.x0.copy()
    y0 = float(loop.plant.C @ x0)
    u0 = -float(c.sx @ x0) / c.CB if c.startOnSurface else c.uStart
    z = np.concatenate([x0, [y0, u0]])
    rec = _Recorder()

    def fire(t, z):
        nxt = loop.sample(t, z)
        rec.event(t, z, loop, nxt)
        return nxt

    def integrate(ta, tb, z, events=None):
        """solve_ivp over [ta, tb] (stops at the first event); records the grid points
        passed; returns (t, z, hit)."""
        sol = solve_ivp(loop.rhs, (ta, tb), z, method="Radau", jac=loop.jac, rtol=rtol,
                        atol=atol, dense_output=True, events=events)
        if sol.status < 0:
            raise RuntimeError(f"integration failed at t = {ta}: {sol.message}")
        t1, z1, hit = float(sol.t[-1]), sol.y[:, -1].copy(), False
        if sol.status == 1:
            te = [(float(a[0]), np.asarray(b[0], float)) for a, b in zip(sol.t_events, sol.y_events) if a.size]
            t1, z1 = min(te, key=lambda p: p[0])
            hit = True
        gi = grid[(grid > ta) & (grid <= t1)]
        if hit:
            gi = gi[gi < t1]
        for tg in gi:
            rec.row(float(tg), sol.sol(tg), loop, False)
        return t1, z1, hit

    level_rule = c.mode in ("outputSampling", "estimateSampling")
    t = t0
    t_next = fire(t, z)
    # the end time is not a monitoring instant (as in the co-simulation masters); an event
    # due within a few ulps of it (accumulated periodic times) counts as due at it
    t_last = t_end - 1e-12 * max(1.0, abs(t_end))
    while t < t_end and rec.count < max_events:
        tb = min(t_next, t_end)
        if not level_rule:
            t, z, _ = integrate(t, tb, z)
            if t >= t_next:
                t_next = fire(t, z) if t < t_last else math.inf
            continue
        if tb > t:                      # the dwell: f is not looked at before t_k + tauMin
            t, z, _ = integrate(t, tb, z)
        if t >= t_last:
            break
        if loop.f(z) > 0.0:             # the time event at t_k + tauMin fires at once
            t_next = fire(t, z)
            continue
        ref, g, gam, Cp = loop.reference_level(), c.g, c.gamma, loop.plant.C

        def up(tt, zz):
            return g * (float(Cp @ zz[:n]) - ref) - gam

        def down(tt, zz):
            return -g * (float(Cp @ zz[:n]) - ref) - gam

        for ev in (up, down):
            ev.terminal, ev.direction = True, 1.0
        t, z, hit = integrate(t, t_end, z, [up, down])
        if hit and t < t_last:
            t_next = fire(t, z)
    return rec.result(loop, ctrl_params, plant_params, T, rtol, atol, output_interval, wall0)


class _Recorder:
    """Rows (grid points and events) in time order, and one entry per event."""

    def __init__(self):
        self.t, self.z, self.omega, self.trig, self.ec = [], [], [], [], []
        self.zeno_rows, self.iet_rows, self.next_rows = [], [], []
        self.ev_t, self.ev_zeno, self.ev_row = [], [], []
        self.count = 0
        self.iet, self.next = 0.0, 0.0

    def row(self, t, z, loop, triggered):
        self.t.append(t)
        self.z.append(np.array(z, float))
        self.omega.append(loop.omega)
        self.trig.append(triggered)
        self.ec.append(self.count)
        self.zeno_rows.append(loop.zeno)
        self.iet_rows.append(self.iet)
        self.next_rows.append(self.next)

    def event(self, t, z, loop, nxt):
        self.iet = t - self.ev_t[-1] if self.ev_t else 0.0
        self.next = nxt
        self.count += 1
        self.ev_t.append(t)
        self.ev_zeno.append(loop.zeno)
        self.ev_row.append(len(self.t))
        self.row(t, z, loop, True)

    def result(self, loop, ctrl_params, plant_params, T, rtol, atol, output_interval, wall0):
        c, n = loop.c, loop.n
        t = np.asarray(self.t)
        Z = np.asarray(self.z)
        X, YH, U = Z[:, :n], Z[:, n], Z[:, n + 1]
        Y = X @ loop.plant.C
        D = loop.d(t)
        E = Y - YH
        DH = c.beta * E / c.CB + c.rho * E / (np.abs(E) + c.eps)
        SH = X @ c.sx + c.CB * (U + DH)
        ev = np.asarray(self.ev_row, np.int64)
        return {
            "t": t, "x": X, "y": Y, "u": U, "d": D, "s": X @ c.sx + c.CB * (U + D),
            "shat": SH, "dhat": DH, "yhat": YH, "e": E,
            "e_out": E, "dhat_out": DH, "shat_out": SH,
            "omega": np.asarray(self.omega), "triggered": np.asarray(self.trig, bool),
            "eventCount": np.asarray(self.ec, np.int64), "interEventTime": np.asarray(self.iet_rows),
            "nextEventTime": np.asarray(self.next_rows), "zenoBound": np.asarray(self.zeno_rows),
            "event_times": np.asarray(self.ev_t), "event_zeno": np.asarray(self.ev_zeno),
            "event_index": ev,
            "meta": {"source": "continuous-reference", "interface": "ModelExchange-reference",
                     "T": T, "h": output_interval, "rtol": rtol, "atol": atol,
                     "mode": c.mode, "wall": _time.perf_counter() - wall0,
                     "ctrl_params": dict(ctrl_params), "plant_params": dict(plant_params),
                     "constants": {"CB": c.CB, "g": c.g, "sBand": c.sBand, "normA": c.normA}},
        }


def run_continuous(example: str = "va", mode: str = "estimateSampling", T: float | None = None,
                   overrides: dict | None = None, **kw) -> dict:
    """Continuous-monitoring reference run of an example (tauMin etc. through overrides)."""
    return run_example(run_continuous_params, example, mode, overrides, T, **kw)
