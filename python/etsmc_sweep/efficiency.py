"""``scripts/sweep benchmark`` (``python -m etsmc_sweep.efficiency [--study FILE]
[--continuous FILE] [--workers 1,2] [--raw-every K] [--large FILE] [--write FILE]``)

How much of the native runner's speed a sweep keeps, and what a large study costs.

* The raw throughput is the runner stepping the study's points in this process with nothing
  recorded and nothing else done (the stepping work of a point and no more), over every K-th
  point, measured before the sweeps and after each (the machine may be shared: its speed
  drifts); each sweep is compared with the mean of the raw runs just before and after it.
  A continuous point's raw time is the native Model Exchange runner's run with its rows
  (:func:`etsmc_sweep.me_points.simulate`: the figures' numpy reductions, a few
  milliseconds against a second of integration, included).
* The path of one point without Dask: the task body (:func:`etsmc_sweep.runner.run_point`:
  the point's parameters, the runner's configuration, the folded figures, the row) over the
  same points, in this process, against the raw time.
* What the machine itself gives: the raw runner over the same points in as many processes as
  the last worker count, started together, against one process (no Dask): the speedup no
  sweep can beat on this machine (on a virtual machine the host may share its cores).
* The study as a whole with ``scripts/sweep --workers W`` for each W on a ``LocalCluster``,
  into a temporary folder: its time for its points (without the cluster's start) and whole,
  its throughput per worker, its efficiency (that throughput over the raw one), the CPU per
  point of the workers and of the client with the scheduler, and the speedup from the first
  to the last worker count.
* ``--continuous FILE`` (default ``studies/va_continuous.toml``; ``''`` leaves it out): the
  same figures for a study with continuous-monitoring points (both FMUs in Model Exchange).
* ``--large FILE`` (default ``studies/va_random_10k.toml``; ``--large ''`` leaves it out): a
  10,000-point study with the last worker count, run first, while this process holds nothing
  else: its wall time, and the peak resident memory of the client (with the scheduler) and of
  each worker.

Every figure is printed with the machine's load average when it was taken.  ``--write FILE``
also writes the report as Markdown, with the command and the machine.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import multiprocessing
import os
import pathlib
import sys
import tempfile
import time

from etsmc_tools import master, native
from etsmc_tools.examples import example_params

from . import cli, me_points, runner
from .identity import file_sha256
from .store import read_table
from .study import Study

DEFAULT_LARGE = "studies/va_random_10k.toml"
DEFAULT_CONTINUOUS = "studies/va_continuous.toml"


def cpu_model() -> str:
    """The first CPU's model name from /proc/cpuinfo, with its family and model numbers."""
    fields = {}
    try:
        for line in open("/proc/cpuinfo"):
            key, _, value = line.partition(":")
            if not key.strip():
                break                                  # the end of the first CPU
            fields.setdefault(key.strip(), value.strip())
    except OSError:
        return "unknown CPU"
    return (f"{fields.get('model name', 'unknown CPU')} (CPU family "
            f"{fields.get('cpu family', '?')}, model {fields.get('model', '?')})")


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.1f}, {five:.1f}, {fifteen:.1f}"


def raw_seconds(study: Study, points: list[dict], ctrl_path, plant_path) -> tuple[float, float]:
    """Mean (wall, CPU) seconds per point of the runners alone: a Co-Simulation point with
    nothing recorded, a continuous one through the native Model Exchange runner."""
    wall = cpu = 0.0
    for p in points:
        ctrl, plant, T, h = example_params(study.example, None, p["overrides"])
        t, c = time.perf_counter(), time.process_time()
        if p["coupling"] == me_points.CONTINUOUS:
            me_points.simulate(ctrl, plant, T, h, 0.0, study.solver, ctrl_path, plant_path,
                               "native")
        else:
            native.run(ctrl, plant, T, h, [], p["coupling"], 0.0, ctrl_path, plant_path)
        wall += time.perf_counter() - t
        cpu += time.process_time() - c
    n = max(len(points), 1)
    return wall / n, cpu / n


def _raw_process(study_file: str, points: list[dict], ctrl_path, plant_path, barrier,
                 walls) -> None:
    study = Study.load(study_file)
    raw_seconds(study, points[:1], ctrl_path, plant_path)      # load the FMUs first
    barrier.wait()
    walls.put(raw_seconds(study, points, ctrl_path, plant_path)[0] * len(points))


def machine_speedup(study_file: str, points: list[dict], ctrl_path, plant_path,
                    processes: int) -> float:
    """What the machine itself gives ``processes`` runners at once: the raw runner over
    ``points`` in that many processes stepping together (no Dask), their throughput against
    one process's.  A virtual machine's cores may be shared with its host's other work, which
    no sweep can get back."""
    ctx = multiprocessing.get_context("spawn")

    def slowest(n: int) -> float:
        barrier, walls = ctx.Barrier(n), ctx.Queue()
        procs = [ctx.Process(target=_raw_process, args=(study_file, points, ctrl_path,
                                                        plant_path, barrier, walls))
                 for _ in range(n)]
        for pr in procs:
            pr.start()
        got = [walls.get() for _ in procs]
        for pr in procs:
            pr.join()
        return max(got)

    return processes * slowest(1) / slowest(processes)


def task_body_seconds(study: Study, points: list[dict], ctrl_path, plant_path) -> float:
    """Mean wall seconds per point of the task body, in this process (no Dask)."""
    settings = dict(study.settings, ctrl_path=str(ctrl_path), plant_path=str(plant_path),
                    engine="native")
    t = time.perf_counter()
    for p in points:
        row = runner.run_point({"id": p["id"], "coupling": p["coupling"],
                                "overrides": p["overrides"]}, settings)
        if row["status"] != "ok":
            raise RuntimeError(f"point {p['id']} failed: {row['error']}")
    return (time.perf_counter() - t) / max(len(points), 1)


def point_cpu_seconds(table: pathlib.Path) -> float:
    """Sum of the rows' own CPU time (run_point: set-up, run, figures)."""
    _, rows, _ = read_table(table)
    return sum(float(r["cpu"]) for r in rows)


def sweep(study_file: str, workers: int, dist: pathlib.Path) -> tuple[int, dict]:
    """One whole sweep into a temporary folder; (exit status, timings of cli.main)."""
    timings: dict = {"load_start": load()}
    with tempfile.TemporaryDirectory(prefix="sweep-efficiency-") as tmp, \
            contextlib.redirect_stdout(io.StringIO()):
        out = pathlib.Path(tmp) / "out"
        rc = cli.main([study_file, "--out", str(out), "--workers", str(workers),
                       "--no-progress", "--dist", str(dist)], timings)
        timings["point_cpu_s"] = point_cpu_seconds(out / "results.csv") if rc == 0 else 0.0
        timings["table_bytes"] = (out / "results.csv").stat().st_size if rc == 0 else 0
    timings["load_end"] = load()
    return rc, timings


def measure(study_file: str, workers: list[int], raw_every: int, cp, pp, say) -> int:
    """The raw throughput, the task body and the sweeps of one study; says the figures."""
    study = Study.load(study_file)
    points = study.points({"controller": file_sha256(cp), "plant": file_sha256(pp)})
    sample = points[:: max(raw_every, 1)]
    raws = [(raw_seconds(study, sample, cp, pp), load())]
    machine = machine_speedup(study_file, sample, cp, pp, workers[-1]) if len(workers) > 1 \
        else None
    load_machine = load()
    body = task_body_seconds(study, sample, cp, pp)
    load_body = load()
    runs = {}
    for w in workers:
        rc, runs[w] = sweep(study_file, w, cp.parent)
        if rc != cli.EXIT_OK:
            say(f"the sweep of {study_file} with {w} workers exited with {rc}")
            return rc
        # the raw runner again after each sweep: a sweep is compared with the raw
        # throughput measured just before and just after it (the machine's speed drifts)
        raws.append((raw_seconds(study, sample, cp, pp), load()))
    kinds = {c: sum(p["coupling"] == c for p in points) for c in study.couplings}
    say(f"study {study.name}: {len(points)} points ("
        + ", ".join(f"{k} {c}" for c, k in kinds.items())
        + f"), T = {study.T:g} s, h = {study.h:g} s")
    what = "nothing recorded" if study.solver is None else \
        "Co-Simulation: nothing recorded; continuous: Model Exchange with its rows"
    when = ["before the sweeps"] + [f"after the sweep with {w} worker(s)" for w in workers]
    say(f"raw runner ({what}; every {raw_every}th point), wall per point: "
        + "; ".join(f"{1e3 * r[0][0]:.2f} ms {at} ({ld})" for r, at, ld in
                    ((r, at, r[1]) for r, at in zip(raws, when)))
        + f"; CPU {1e3 * sum(r[0][1] for r in raws) / len(raws):.2f} ms/point on average")
    raw0 = raws[0][0][0]
    say(f"task body without Dask (etsmc_sweep.runner.run_point, same points, right after the "
        f"first raw run): {1e3 * body:.2f} ms/point = {raw0 / body:.2f} of the raw speed "
        f"({load_body})")
    for k, (w, t) in enumerate(runs.items()):
        raw = 0.5 * (raws[k][0][0] + raws[k + 1][0][0])
        raw_cpu = 0.5 * (raws[k][0][1] + raws[k + 1][0][1])
        per_worker = t["points"] / (t["points_s"] * t["workers"])
        ms = 1e3 / t["points"]
        say(f"{t['workers']} worker(s): points {t['points_s']:.2f} s (cluster start "
            f"{t['cluster_s']:.2f} s, whole {t['wall_s']:.2f} s); {per_worker:.1f} points/s "
            f"per worker = efficiency {per_worker * raw:.2f} against the raw runner's "
            f"{1 / raw:.1f} points/s just before and after ({t['load_start']} at the start, "
            f"{t['load_end']} at the end)")
        say(f"    CPU per point: workers {ms * t['worker_cpu_s']:.2f} ms (in the point "
            f"itself {ms * t['point_cpu_s']:.2f} ms), client and scheduler "
            f"{ms * t['client_cpu_s']:.2f} ms; CPU efficiency of the workers "
            f"{raw_cpu * t['points'] / t['worker_cpu_s']:.2f}")
    if len(runs) > 1:
        first, last = runs[workers[0]], runs[workers[-1]]
        say(f"speedup {workers[0]} -> {workers[-1]} workers: points "
            f"{first['points_s'] / last['points_s']:.2f}x, whole "
            f"{first['wall_s'] / last['wall_s']:.2f}x")
    if machine is not None:
        say(f"the machine alone: the raw runner in {workers[-1]} processes stepping at once (no "
            f"Dask, each the same points) {machine:.2f}x the throughput of one process "
            f"({load_machine})")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/sweep benchmark",
                                 description=__doc__.split("\n\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--study", default="studies/va_gamma_theta_mode.toml")
    ap.add_argument("--continuous", default=DEFAULT_CONTINUOUS,
                    help="a study with continuous points, measured the same way ('' : none)")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    ap.add_argument("--raw-every", type=int, default=5,
                    help="time every K-th point for the raw throughput")
    ap.add_argument("--large", default=DEFAULT_LARGE,
                    help="a large study to run once with the last worker count ('' : none)")
    ap.add_argument("--write", default=None, help="also write the report (Markdown) here")
    a = ap.parse_args(argv)
    if not native.available():
        print(f"the native runner is not available: {native.IMPORT_ERROR}")
        return 2
    lines: list[str] = []

    def say(text=""):
        print(text, flush=True)
        lines.append(text)

    cp, pp = master.fmu_path("etsmc").resolve(), master.fmu_path("lti_plant").resolve()
    workers = [int(w) for w in a.workers.split(",")]
    say(f"machine: {cpu_model()}, {os.cpu_count()} cores; {load()} at the start")
    if a.large:
        large = Study.load(a.large)
        rc, t = sweep(a.large, workers[-1], cp.parent)
        if rc != cli.EXIT_OK:
            say(f"the sweep of {a.large} exited with {rc}")
            return rc
        rss = ", ".join(f"{kb / 1024:.0f}" for kb in t["worker_peak_rss_kb"])
        say(f"{a.large}: {t['points']} points (T = {large.T:g} s, h = {large.h:g} s) with "
            f"{t['workers']} workers: whole {t['wall_s']:.1f} s (points {t['points_s']:.1f} s "
            f"= {t['points'] / t['points_s']:.0f} points/s, cluster start {t['cluster_s']:.1f} "
            f"s); peak resident memory: client with the scheduler {t['client_peak_rss_kb'] / 1024:.0f} MiB, "
            f"workers {rss} MiB; table {t['table_bytes'] / 1e6:.1f} MB ({t['load_start']} at "
            f"the start, {t['load_end']} at the end)")
    for study_file, every in ((a.study, a.raw_every), (a.continuous, 1)):
        if study_file:
            rc = measure(study_file, workers, every, cp, pp, say)
            if rc:
                return rc
    say(f"{load()} at the end")
    if a.write:
        command = "scripts/sweep benchmark " + " ".join(sys.argv[1:] if argv is None else argv)
        pathlib.Path(a.write).write_text(
            "# Sweep benchmark\n\nOutput of `" + command.strip() + "` (docs/sweeps.md).\n\n"
            "```text\n" + "\n".join(lines) + "\n```\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
