"""A sweep point's figures of merit as folds over the communication points.

:func:`point_summaries` names each figure as a summary of one signal; the native runner
folds them while it runs (``cosim/src/summary.rs``: nothing is recorded), and :class:`Fold`
is the same fold in Python for the fmpy engine: the same samples, in the same order, with
the same IEEE operations, so both engines give the same bits
(``tests/python/test_native.py``).

events      eventCount at the end (the sample at t0 counts, semantics section 5)
iet_mean, iet_min   mean and minimum interval between events: t0 and every communication
            point t_i whose trigger check raised eventCount (NaN with fewer than 2 events)
iy2         integral of y^2 over [t0, t0 + T] (trapezoids on the communication grid)
ymax_tail   max |y| over the last 10 % of the horizon
shat_max    max |shat| for t >= t0 + 1 s: the controller's output shat, the paper's (9) as
            its trigger check sees it at the communication point
"""

from __future__ import annotations

import math


def point_summaries(t0: float, T: float) -> list[dict]:
    """The figures of a point of horizon T from t0, as the runner's summaries."""
    tail = t0 + 0.9 * T - 1e-9 * max(T, 1.0)
    return [
        {"name": "events", "signal": "controller.eventCount", "op": "last"},
        {"name": "iet_mean", "signal": "controller.eventCount", "op": "change_interval_mean"},
        {"name": "iet_min", "signal": "controller.eventCount", "op": "change_interval_min"},
        {"name": "iy2", "signal": "plant.y", "op": "integral_of_square"},
        {"name": "ymax_tail", "signal": "plant.y", "op": "max_abs", "from": tail},
        {"name": "shat_max", "signal": "controller.shat", "op": "max_abs", "from": t0 + 1.0},
    ]


class Fold:
    """One summary folded sample by sample (cosim/src/summary.rs, in Python)."""

    def __init__(self, spec: dict):
        self.op = spec["op"]
        self.start = float(spec.get("from", -math.inf))
        self.prev = None
        self.value = 0.0 if self.op in ("integral_of_square", "change_interval_mean") \
            else math.nan
        self.last_instant = math.nan
        self.count = 0

    def add(self, t: float, v: float) -> None:
        op = self.op
        if op == "last":
            self.value = v
        elif op == "max_abs":
            if t >= self.start:
                a = abs(v)
                if self.count == 0 or math.isnan(a) or a > self.value:
                    self.value = a
                self.count += 1
        elif op == "integral_of_square":
            if self.prev is not None:
                tp, vp = self.prev
                self.value += 0.5 * (vp * vp + v * v) * (t - tp)
        elif self.prev is None:      # change_interval_*
            self.last_instant = t
        elif v != self.prev[1]:
            tp = self.prev[0]
            interval = tp - self.last_instant
            self.last_instant = tp
            self.count += 1
            if op == "change_interval_mean":
                self.value += interval
            elif self.count == 1 or interval < self.value:
                self.value = interval
        self.prev = (t, v)

    def finish(self) -> float:
        if self.op.startswith("change_interval") and self.count == 0:
            return math.nan
        if self.op == "change_interval_mean":
            return self.value / self.count
        return self.value
