"""Independent reference of the pendulum loop with actuator limits under continuous monitoring
(docs/actuator-limits.md; semantics sections 10, 11), in scipy. Nothing here calls the FMUs.

The pendulum and the controller are one ODE in z = [phi, w, yhat, u]:

    phi'  = w,   w' = -gravity sin(phi) - damping w + gain sat(u),   y = phi + rateWeight w
    yhat' = CA x + CB (u + nu(e)) + beta e,   e = y - yhat                      (7)
    u'    = omega_k / CB, or 0 while u is held at a limit                      (13), section 11

with the controller's CA, CB, kx, ku, sx of the linearization at rest. Events, written from
the semantics and not from the FMU code:

* the level rule (14) of section 3: after the dwell tauMin, the first instant at which
  f = g |y - y_k| - gamma (outputSampling) or g |y - yhat_k| - gamma (estimateSampling)
  reaches 0 (solve_ivp's event location on the two smooth branches);
* u reaching uMax or uMin while free (section 11): under the level rule reaching a limit is
  a triggering instant, whatever the dwell: a sample there, with u at the limit.

A sample takes omega_k = -kx x - ku u - K sgn(shat), shat = sx x + CB (u + dhat),
dhat = beta e / CB + nu(e) (8), (9), (13), (26) and y_k, yhat_k; then u is held at a limit it
sits at while omega_k / CB points outward and is free otherwise (conditional integration).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from etsmc_tools.reference import ControllerConstants, sgn

#: Where u counts as sitting at a limit at a sample (the limit events land it there).
AT_LIMIT = 1e-9


class LimitedPendulumLoop:
    """The closed loop with the samples held since the last event and the saturation."""

    def __init__(self, ctrl: dict, plant: dict):
        self.c = ControllerConstants(ctrl)
        if self.c.mode not in ("outputSampling", "estimateSampling"):
            raise ValueError("the reference covers the level rule (outputSampling, estimateSampling)")
        self.u_min, self.u_max = float(ctrl["uMin"]), float(ctrl["uMax"])
        self.p = plant
        self.omega = 0.0
        self.held = 0          # +1 at uMax, -1 at uMin, 0 free
        self.t_k = self.y_k = self.yhat_k = 0.0

    def output(self, z) -> float:
        return z[0] + self.p["rateWeight"] * z[1]

    def rhs(self, t, z):
        c, p = self.c, self.p
        phi, w, yhat, u = z
        e = self.output(z) - yhat
        applied = min(max(u, -p["uLimit"]), p["uLimit"])
        return [w,
                -p["gravity"] * math.sin(phi) - p["damping"] * w + p["gain"] * applied,
                float(c.CA @ z[:2]) + c.CB * (u + c.rho * e / (abs(e) + c.eps)) + c.beta * e,
                0.0 if self.held else self.omega / c.CB]

    def sample(self, t, z) -> None:
        c = self.c
        y, yhat, u = self.output(z), z[2], z[3]
        e = y - yhat
        dhat = c.beta * e / c.CB + c.rho * e / (abs(e) + c.eps)
        shat = float(c.sx @ z[:2]) + c.CB * (u + dhat)
        self.omega = float(-(c.kx @ z[:2]) - c.ku * u - c.K * sgn(shat))
        self.t_k, self.y_k, self.yhat_k = t, y, yhat
        self.settle(z)

    def settle(self, z) -> None:
        rate = self.omega / self.c.CB
        if rate > 0.0 and z[3] >= self.u_max - AT_LIMIT:
            self.held, z[3] = 1, self.u_max
        elif rate < 0.0 and z[3] <= self.u_min + AT_LIMIT:
            self.held, z[3] = -1, self.u_min
        else:
            self.held = 0

    def level_branches(self):
        """the two smooth branches +-g (y - ref) - gamma of f, each reaching 0 upward."""
        c = self.c
        ref = self.y_k if c.mode == "outputSampling" else self.yhat_k
        return [lambda t, z, s=s: s * c.g * (self.output(z) - ref) - c.gamma for s in (1.0, -1.0)]

    def limit_events(self):
        """u reaching uMax, u reaching uMin (while free)."""
        if self.held:
            return []
        return [lambda t, z: z[3] - self.u_max, lambda t, z: self.u_min - z[3]]


def run(ctrl: dict, plant: dict, T: float, start=None, samples_to_take: int | None = None,
        rtol: float = 1e-10, atol: float = 1e-12, output_interval: float = 1e-3,
        sample_at_limits: bool = True) -> dict:
    """The loop over [t0, T] from a sample at t0: without ``start`` t0 = 0, phi, w from
    plant["x0"], yhat = y, u = uStart (event 1); with ``start = (t0, z0)`` the state z0 =
    [phi, w, yhat, u] there. Stops at T or after ``samples_to_take`` samples past the first.
    Without ``sample_at_limits`` a limit hit only holds u (conditional integration alone).
    Returns the grid ``t``, ``y``, ``u``, the samples (``samples``: times, ``sample_states``:
    z right after each; a limit hit is one) and the limit hits (``limit_hits``,
    ``hit_states``: z as u reaches the limit)."""
    loop = LimitedPendulumLoop(ctrl, plant)
    c = loop.c
    if start is None:
        x0 = [float(v) for v in plant["x0"]]
        t, z = 0.0, np.array([x0[0], x0[1], 0.0, float(ctrl["uStart"])])
        z[2] = loop.output(z)
    else:
        t, z = float(start[0]), np.array(start[1], float)
    grid = t + output_interval * np.arange(int(round((T - t) / output_interval)) + 1)
    rows = {"t": [], "y": [], "u": []}
    out = {"samples": [], "sample_states": [], "limit_hits": [], "hit_states": []}

    def take_sample():
        loop.sample(t, z)
        out["samples"].append(t)
        out["sample_states"].append(z.copy())

    def limit_hit():
        out["limit_hits"].append(t)
        out["hit_states"].append(z.copy())
        z[3] = loop.u_max if loop.omega / c.CB > 0.0 else loop.u_min   # the limit it reached
        if sample_at_limits:
            take_sample()
        else:
            loop.settle(z)

    def advance(tb, events):
        for ev in events:
            ev.terminal, ev.direction = True, 1.0
        sol = solve_ivp(loop.rhs, (t, tb), z, method="DOP853", rtol=rtol, atol=atol,
                        events=events or None, dense_output=True)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        t1, z1, which = float(sol.t[-1]), sol.y[:, -1].copy(), None
        if sol.status == 1:
            which = min((float(te[0]), i) for i, te in enumerate(sol.t_events) if te.size)[1]
            t1, z1 = float(sol.t_events[which][0]), sol.y_events[which][0].copy()
        for tg in grid[(grid > t) & (grid <= t1)]:
            zg = sol.sol(tg)
            rows["t"].append(float(tg))
            rows["y"].append(loop.output(zg))
            rows["u"].append(float(zg[3]))
        return t1, z1, which

    rows["t"].append(t)
    rows["y"].append(loop.output(z))
    rows["u"].append(float(z[3]))
    take_sample()
    while t < T and (samples_to_take is None or len(out["samples"]) <= samples_to_take):
        limits = loop.limit_events()
        if t < loop.t_k + c.tauMin:              # the dwell: only the limits are watched
            t, z, which = advance(min(loop.t_k + c.tauMin, T), limits)
            if which is not None:
                limit_hit()
            elif t < T and max(f(t, z) for f in loop.level_branches()) >= 0.0:
                take_sample()                    # f >= 0 at the end of the dwell: fires at once
            continue
        t, z, which = advance(T, limits + loop.level_branches())
        if which is None:
            break
        if which < len(limits):
            limit_hit()
        else:
            take_sample()
    result = {k: np.asarray(v) for k, v in rows.items()}
    result.update({k: np.asarray(v) for k, v in out.items()})
    for k in ("sample_states", "hit_states"):
        result[k] = result[k].reshape(-1, 4)
    return result
