"""``python -m etsmc_sweep.memstudy [--points 100000] [--T 1.01] [--engine native]``

Resident memory of one worker process over a long sweep: runs --points points of the
Section V-A example (T seconds each, a different gamma and trigger mode per point, every
tenth point failing mid-run with an unstable plant) through :func:`etsmc_sweep.runner.run_point`,
as a Dask worker would, and prints VmRSS at the start, middle and end.  Flat figures mean
that neither the runner, nor the FMUs, nor the Python side keep anything per point.
"""

from __future__ import annotations

import argparse
import time

from etsmc_tools import master

from . import runner


def vm_rss_kb() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m etsmc_sweep.memstudy")
    ap.add_argument("--points", type=int, default=100_000)
    # just over 1 s: the metric shat_max looks at t >= 1 s (a shorter point has no value)
    ap.add_argument("--T", type=float, default=1.01)
    ap.add_argument("--engine", choices=runner.ENGINES, default="native")
    a = ap.parse_args(argv)
    settings = {"example": "va", "coupling": "derivative", "engine": a.engine,
                "ctrl_path": str(master.fmu_path("etsmc")),
                "plant_path": str(master.fmu_path("lti_plant"))}
    modes = ["periodic", "outputSampling", "estimateSampling", "intermittent"]
    marks = {0: "start", a.points // 2: "middle", a.points - 1: "end"}
    rss, failed, failed_midrun = {}, 0, 0
    t0 = time.perf_counter()
    for k in range(a.points):
        over = {"ctrl.gamma": 0.1 + (k % 997) * 0.01, "ctrl.trigger": modes[k % 4], "T": a.T}
        if k % 10 == 9:
            over["plant.A"] = [[2e4, 0.0], [0.0, 2e4]]   # x overflows within 50 steps
        row = runner.run_point({"id": str(k), "overrides": over}, settings)
        failed += row["status"] != "ok"
        failed_midrun += "returned Error" in row["error"]
        if k in marks:
            rss[marks[k]] = vm_rss_kb()
    wall = time.perf_counter() - t0
    print(f"{a.points} points of {a.T:g} s ({a.engine} engine; {failed} failed, {failed_midrun} "
          f"of them with an FMU error mid-run as planned) in "
          f"{wall:.1f} s ({a.points / wall:.0f} points/s): VmRSS start {rss['start']} kB, "
          f"middle {rss['middle']} kB, end {rss['end']} kB; runner stats {runner.STATS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
