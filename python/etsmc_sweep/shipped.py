"""Worker side of :mod:`etsmc_sweep.shipping`: the FMUs a sweep shipped, and its task body.

A task names its FMUs by SHA-256 (``settings['ctrl_sha']``, ``settings['plant_sha']``), never
by a path of the client's machine; :func:`run_point` finds the files the plugin wrote on this
worker and hands them to :func:`etsmc_sweep.runner.run_point`.
"""

from __future__ import annotations

import math
import os
import socket

from . import runner

# sha256 -> path of the FMU file on this worker
FILES: dict[str, str] = {}


def register(files: dict[str, str]) -> None:
    FILES.update(files)


def run_points(points: list[dict], settings: dict) -> list[dict]:
    """Task body: :func:`run_point` for each point (a batch, see etsmc_sweep.dispatch)."""
    return [run_point(p, settings) for p in points]


def run_point(point: dict, settings: dict) -> dict:
    """:func:`etsmc_sweep.runner.run_point` on the shipped FMUs; never raises."""
    missing = [settings[k] for k in ("ctrl_sha", "plant_sha") if settings[k] not in FILES]
    if missing:   # the plugin did not run on this worker: a row that says so
        row = {m: math.nan for m in runner.METRICS}
        row.update(id=point["id"], status="error", wall=math.nan, cpu=math.nan,
                   worker=f"{socket.gethostname()}:{os.getpid()}",
                   error=f"FMU {', '.join(s[:16] for s in missing)} was not shipped to this "
                         f"worker (its etsmc-ship plugin did not run)")
        return row
    return runner.run_point(point, dict(settings, ctrl_path=FILES[settings["ctrl_sha"]],
                                        plant_path=FILES[settings["plant_sha"]]))

