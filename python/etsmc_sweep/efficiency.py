"""``python -m etsmc_sweep.efficiency [--study FILE] [--workers 1,2] [--raw-every K]``

How much of the native runner's speed a sweep keeps.  The raw throughput is the runner
stepping the study's points in this process with nothing recorded and nothing else done
(the stepping work of a point and no more), over every K-th point, measured before and
after the sweeps (the machine may be shared: its load drifts).  Then the study runs as a
whole with ``scripts/sweep --workers W`` for each W on a ``LocalCluster``, into a
temporary folder.  Printed: the raw time per point, each sweep's time for its points
(without the cluster's start) and whole, its throughput per worker, its efficiency (that
throughput over the raw one) and the speedup from the first to the last worker count.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import pathlib
import tempfile
import time

from etsmc_tools import master, native
from etsmc_tools.examples import example_params

from . import cli
from .identity import file_sha256
from .store import read_table
from .study import Study


def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def raw_seconds(study: Study, points: list[dict], ctrl_path, plant_path) -> tuple[float, float]:
    """Mean (wall, CPU) seconds per point of the runner alone (nothing recorded)."""
    wall = cpu = 0.0
    for p in points:
        ctrl, plant, T, h = example_params(study.example, None, p["overrides"])
        t, c = time.perf_counter(), time.process_time()
        native.run(ctrl, plant, T, h, [], study.coupling, 0.0, ctrl_path, plant_path)
        wall += time.perf_counter() - t
        cpu += time.process_time() - c
    n = max(len(points), 1)
    return wall / n, cpu / n


def point_cpu_seconds(table: pathlib.Path) -> float:
    """Sum of the rows' own CPU time (run_point: set-up, run, recording, metrics)."""
    _, rows, _ = read_table(table)
    return sum(float(r["cpu"]) for r in rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m etsmc_sweep.efficiency")
    ap.add_argument("--study", default="studies/va_gamma_theta_mode.toml")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    ap.add_argument("--raw-every", type=int, default=5,
                    help="time every K-th point for the raw throughput")
    a = ap.parse_args(argv)
    if not native.available():
        print(f"the native runner is not available: {native.IMPORT_ERROR}")
        return 2
    cp, pp = master.fmu_path("etsmc").resolve(), master.fmu_path("lti_plant").resolve()
    study = Study.load(a.study)
    points = study.points({"controller": file_sha256(cp), "plant": file_sha256(pp)})
    sample = points[:: max(a.raw_every, 1)]
    workers = [int(w) for w in a.workers.split(",")]
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores; load average "
          f"{os.getloadavg()[0]:.1f} at the start")
    raw_before = raw_seconds(study, sample, cp, pp)
    runs = {}
    for w in workers:
        timings: dict = {}
        with tempfile.TemporaryDirectory(prefix="sweep-efficiency-") as tmp, \
                contextlib.redirect_stdout(io.StringIO()):
            out = pathlib.Path(tmp) / "out"
            rc = cli.main([a.study, "--out", str(out), "--workers", str(w),
                           "--no-progress", "--dist", str(cp.parent)], timings)
            timings["point_cpu_s"] = point_cpu_seconds(out / "results.csv") if rc == 0 else 0
        if rc != cli.EXIT_OK:
            print(f"the sweep with {w} workers exited with {rc}")
            return rc
        runs[w] = timings
    raw_after = raw_seconds(study, sample, cp, pp)
    raw = 0.5 * (raw_before[0] + raw_after[0])
    raw_cpu = 0.5 * (raw_before[1] + raw_after[1])
    n = len(points)
    print(f"study {study.name}: {n} points, T = {study.T:g} s, h = {study.h:g} s, "
          f"{study.coupling} coupling")
    print(f"raw runner (nothing recorded, every {a.raw_every}th point): wall "
          f"{1e3 * raw_before[0]:.2f} ms/point before the sweeps, {1e3 * raw_after[0]:.2f} "
          f"after; mean {1e3 * raw:.2f} ms = {1 / raw:.1f} points/s per worker; CPU "
          f"{1e3 * raw_cpu:.2f} ms/point")
    for w, t in runs.items():
        per_worker = t["points"] / (t["points_s"] * t["workers"])
        k = 1e3 / t["points"]
        print(f"{t['workers']} worker(s): points {t['points_s']:.2f} s (cluster start "
              f"{t['cluster_s']:.2f} s, whole {t['wall_s']:.2f} s); {per_worker:.1f} points/s "
              f"per worker = efficiency {per_worker * raw:.2f}")
        print(f"    CPU per point: workers {k * t['worker_cpu_s']:.2f} ms (in the point "
              f"itself {k * t['point_cpu_s']:.2f} ms), client and scheduler "
              f"{k * t['client_cpu_s']:.2f} ms; CPU efficiency of the workers "
              f"{raw_cpu * t['points'] / t['worker_cpu_s']:.2f}")
    if len(runs) > 1:
        first, last = runs[workers[0]], runs[workers[-1]]
        print(f"speedup {workers[0]} -> {workers[-1]} workers: points "
              f"{first['points_s'] / last['points_s']:.2f}x, whole "
              f"{first['wall_s'] / last['wall_s']:.2f}x")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
