"""Continuous-monitoring points: both FMUs in Model Exchange, integrated together as one ODE.

A study asks for them with ``coupling = "continuous"`` (or ``"continuous"`` among the values
of ``[grid] coupling``).  Two engines run a point, with the same events (``tests/python/
test_native_me.py`` checks the loops against each other):

* ``"native"``: the native runner's Model Exchange loop (``etsmc_cosim.MeRunner`` through
  :func:`etsmc_tools.native_me.run_me_params`, SUNDIALS CVODE with root finding; its
  instances are kept across points and reset with ``fmi2Reset``);
* ``"fmpy"``: the fmpy reference :func:`etsmc_tools.me_master.run_me_params` (CVODE too).

The solver settings are the study's ``rtol`` (default :data:`DEFAULT_SOLVER`: 1e-10, the
tolerance of Table I's Model Exchange columns), ``atol`` (default: rtol times each state's
nominal) and ``max_step`` (default: no limit; 1 ms or less where every event instant matters,
see docs/me-runner.md).  Rows are taken on the output grid t0 + k h (h: the study's ``h``)
and at every event instant, as both loops return them.

The figures (:data:`etsmc_sweep.runner.METRICS`), from those rows:

events      eventCount at the end (the event at t0 counts, semantics section 5)
iet_mean, iet_min   mean and minimum interval between successive event instants (t0
            included; NaN with fewer than 2 events)
iy2         integral of y^2 over [t0, t0 + T]: trapezoids over the rows (y is continuous)
ymax_tail   max |y| over the rows of the last 10 % of the horizon
shat_max    max |shat| over the rows at t >= t0 + 1 s
"""

from __future__ import annotations

import math

import numpy as np

from etsmc_tools import me_master, native, native_me

CONTINUOUS = "continuous"

# What a continuous point computes, part of its id (etsmc_sweep.study.point_id): the loop of
# me_master / native_me and the figures' definitions above.
ME_POINT_SEMANTICS = "fmi2-model-exchange-closed-loop/cvode (etsmc_tools.me_master); " \
                     "metrics/me-1 (etsmc_sweep.me_points)"

# the solver settings of a continuous point, and the study keys that set them
DEFAULT_SOLVER = {"rtol": 1e-10, "atol": None, "max_step": None}

# start values Model Exchange needs where the examples' Co-Simulation sets do not give them:
# tauMin > 0 (Model Exchange refuses 0 for estimateSampling and intermittent) and, for
# periodic, samplePeriod > 0 (me_master.ME_DEFAULTS: 1 ms each)
ME_START_DEFAULTS = {f"ctrl.{k}": v for k, v in me_master.ME_DEFAULTS.items()}


def solver_settings(study_keys: dict) -> dict:
    """The solver settings from a [study] table's rtol, atol, max_step (ValueError when one is
    not a finite number > 0)."""
    out = dict(DEFAULT_SOLVER)
    for key in DEFAULT_SOLVER:
        if key not in study_keys:
            continue
        v = study_keys[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or v <= 0:
            raise ValueError(f"[study] {key} must be a finite number > 0, not {v!r}")
        out[key] = float(v)
    return out


ENGINE_NOTE = "" if native_me.available() else (
    "native Model Exchange runner unavailable, using fmpy: "
    + (native.IMPORT_ERROR or "etsmc_cosim has no MeRunner (rebuild it: scripts/build-cosim)"))


def available() -> bool:
    return native_me.available()


def forget_runners() -> None:
    """Drop this process's MeRunners (their instances are freed)."""
    native_me._RUNNERS.clear()


def simulate(ctrl_params: dict, plant_params: dict, T: float, h: float, t0: float,
             solver: dict, ctrl_path, plant_path, engine: str) -> dict:
    """One continuous point on ``engine`` ('native' or 'fmpy'); returns the figures (raises
    on an FMU or solver error, with ``sweep_message`` set)."""
    kw = dict(rtol=solver["rtol"], atol=solver["atol"], output_interval=h, t0=t0,
              max_step=math.inf if solver["max_step"] is None else solver["max_step"],
              ctrl_path=ctrl_path, plant_path=plant_path)
    try:
        if engine == "native":
            r = native_me.run_me_params(ctrl_params, plant_params, T, **kw)
        else:
            r = me_master.run_me_params(ctrl_params, plant_params, T, **kw)
    except native.NativeRunError as exc:
        exc.sweep_message = " ".join(str(exc).split())
        raise
    return figures(r, t0, T)


def figures(r: dict, t0: float, T: float) -> dict:
    """The figures of a run's rows (``t``, ``y``, ``shat``, ``eventCount``, ``event_times`` of
    :func:`etsmc_tools.me_master.run_me_params`)."""
    t, y, shat = (np.asarray(r[k], dtype=float) for k in ("t", "y", "shat"))
    et = np.asarray(r["event_times"], dtype=float)
    gaps = np.diff(et)
    tail = t0 + 0.9 * T - 1e-9 * max(T, 1.0)
    y_tail, shat_late = np.abs(y[t >= tail]), np.abs(shat[t >= t0 + 1.0])
    return {"events": int(np.asarray(r["eventCount"])[-1]),
            "iet_mean": float(gaps.mean()) if gaps.size else math.nan,
            "iet_min": float(gaps.min()) if gaps.size else math.nan,
            "iy2": float(np.sum(0.5 * (y[1:] ** 2 + y[:-1] ** 2) * np.diff(t))),
            "ymax_tail": float(y_tail.max()) if y_tail.size else math.nan,
            "shat_max": float(shat_late.max()) if shat_late.size else math.nan}
