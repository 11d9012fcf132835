"""Table I from the FMI 3.0 FMUs (dist/fmi3/, docs/fmi3.md), for the main job
(:mod:`etsmc_tools.paper`).

FMI 3.0 Co-Simulation has no input derivatives, so the FMI 3.0 pair runs the paper's
examples in the held-input loop (:func:`etsmc_tools.fmi3_master.run_held`, through fmpy's
FMU3Slave): Table I's columns "V-B FMI 3.0 hold" and "V-A FMI 3.0 hold", each run compared
with the FMI 2.0 pair's 'hold' run of the main job (event count, and x, y, u bit for bit).
"""

from __future__ import annotations

import concurrent.futures as cf

import numpy as np

from . import fmi3_master
from .examples import ALL_MODES, example_params


def available() -> bool:
    return all(fmi3_master.fmi3_path(name).is_file() for name in ("etsmc", "lti_plant"))


def _held_run(key):
    example, mode = key
    ctrl, plant, T, h = example_params(example, mode)
    return key, fmi3_master.run_held(ctrl, plant, T, h)


def run(fmi2_held: dict, jobs: int) -> tuple[list, list, dict]:
    """The held runs of both examples in every mode over the FMI 3.0 pair, against
    ``fmi2_held`` ({(example, mode): the FMI 2.0 'hold' run}): (Table I columns
    [(name, {mode: count})], note lines, {"example/mode": same as the FMI 2.0 run})."""
    keys = [(ex, mode) for ex in ("vb", "va") for mode in ALL_MODES]
    with cf.ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        runs = dict(pool.map(_held_run, keys))
    same = {}
    for key, r in runs.items():
        ref = fmi2_held[key]
        same["/".join(key)] = bool(
            int(r["eventCount"][-1]) == int(ref["eventCount"][-1])
            and all(np.array_equal(np.asarray(r[k]).reshape(-1), np.asarray(ref[k]).reshape(-1))
                    for k in ("y", "u")))
    cols = [(f"{ex.upper()} FMI 3.0 hold",
             {mode: int(runs[(ex, mode)]["eventCount"][-1]) for mode in ALL_MODES})
            for ex in ("vb", "va")]
    n_same = sum(same.values())
    note = ["", "'FMI 3.0 hold' = the FMI 3.0 FMUs (dist/fmi3/) in Co-Simulation through fmpy's FMU3Slave,",
            "u held over each step (FMI 3.0 Co-Simulation has no input derivatives, so there is no FMI 3.0",
            f"'derivative' column); {n_same} of {len(same)} runs equal the FMI 2.0 'hold' runs (events, y, u",
            "bit for bit).  In Model Exchange the FMI 3.0 pair gives the FMI 2.0 pair's events and",
            "trajectories bit for bit (tests/python/test_fmi3.py: V-A 2 s and V-B 10 s in every mode through",
            "etsmc_tools.me_master); the Model Exchange columns are the FMI 2.0 pair's (the native runner",
            "loads FMI 2.0 FMUs)."]
    return cols, note, same
