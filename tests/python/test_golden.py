"""Golden regression: the V-A runs over the FMUs against tests/python/golden/va_<mode>.csv.

Regenerate on purpose with ``PYTHONPATH=python python -m etsmc_tools.golden`` (then review
the diff).  Tolerances: semantics.tolerances -- the same bounds the FMUs must meet against
the independent reference, so the golden files flag exactly the changes that matter and not
rounding (the same build reproduces them bit for bit; a new compiler or libm may move the
last digits).  eventCount must match exactly: one moved event changes the trajectory."""

from __future__ import annotations

import numpy as np
import pytest

from etsmc_tools import golden
from etsmc_tools.examples import ALL_MODES

import semantics

COLS = {"x1": "x", "x2": "x", "y": "y", "u": "u", "yhat": "yhat", "shat": "shat", "omega": "omega"}


@pytest.mark.parametrize("mode", ALL_MODES)
def test_golden(fmu_run, mode):
    path = golden.DEFAULT_OUT / f"va_{mode}.csv"
    assert path.is_file(), f"{path} missing: run `PYTHONPATH=python python -m etsmc_tools.golden`"
    meta, g = golden.read(path)
    run = fmu_run("va", mode, "derivative")
    every = int(round((g["t"][1] - g["t"][0]) / run["meta"]["h"]))
    now = golden.columns_of(run, every)
    names = [c.replace("[", "").replace("]", "") for c in golden.COLUMNS]
    now = {n: now[:, i] for i, n in enumerate(names)}
    assert len(now["t"]) == len(g["t"]) and np.allclose(now["t"], g["t"], rtol=0, atol=1e-12)
    assert np.array_equal(now["eventCount"], g["eventCount"]), (
        f"eventCount differs first at t={g['t'][np.flatnonzero(now['eventCount'] != g['eventCount'])[0]]}: "
        f"golden {int(g['eventCount'][-1])} events in total, now {int(now['eventCount'][-1])}")
    tol = semantics.tolerances(run)
    bad = []
    for col, key in COLS.items():
        d = np.abs(now[col] - g[col])
        if (d > tol[key]).any():
            i = int(np.flatnonzero(d > tol[key])[0])
            bad.append(f"{col}: |now - golden| > {tol[key]:.3g} first at t={g['t'][i]:.1f} (max {d.max():.3g})")
    assert not bad, "\n".join(bad) + f"\n(golden generated: {meta.get('date')}, {meta.get('etsmc')})"
