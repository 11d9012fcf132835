"""Several points per task and rows committed in groups (python/etsmc_sweep/dispatch.py),
without giving up crash safety: a worker killed mid-sweep loses no point, Co-Simulation and
continuous-monitoring (Model Exchange) points alike, and a point that kills every worker it
runs on costs only its own row, not its batch's.
"""

from __future__ import annotations

import csv
import os
import pathlib
import signal
import subprocess
import sys
import time

import cloudpickle
import dask

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from etsmc_sweep import cli, dispatch  # noqa: E402
from etsmc_sweep.identity import file_sha256  # noqa: E402
from etsmc_sweep.study import Study  # noqa: E402

import distributed  # noqa: E402
from distributed.diagnostics.plugin import WorkerPlugin  # noqa: E402

cloudpickle.register_pickle_by_value(sys.modules[__name__])   # CrashOn travels by value


def _rows(out):
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def _study(path, T, gammas, modes=("outputSampling", "estimateSampling", "intermittent"),
           couplings=("derivative",)):
    path.write_text(f'[study]\nexample = "va"\nT = {T}\n[grid]\n"controller.gamma" = '
                    f'{list(gammas)}\n"controller.trigger" = {list(modes)}\n'
                    f'coupling = {list(couplings)}\n'.replace("'", '"'))
    return path


def test_batches_shrink_so_that_every_worker_is_busy_to_the_end():
    va = 30_000                                       # steps of a V-A point (T = 30 s, h = 1 ms)
    for n, w in ((1000, 1), (1000, 2), (1000, 8), (10_000, 2), (37, 2)):
        sizes = dispatch.batch_sizes(n, w, va)
        assert sum(sizes) == n
        assert sizes == sorted(sizes, reverse=True)   # large tasks first, small ones last
        left = n
        for k in sizes[:-1]:                          # no task holds more than its share
            assert k <= max(4, left // (w * dispatch.SHARE)) and k <= dispatch.MAX_BATCH
            left -= k
        # the last tasks are small (a few points each: about 40 ms of work), and there are
        # far fewer tasks than points
        assert max(sizes[-w:]) <= 4
        assert len(sizes) <= n // 8 + 10
    assert dispatch.batch_sizes(1000, 2, va)[0] == 1000 // (2 * dispatch.SHARE)
    # a small study of long points: a task per point; of short points: two tasks per worker
    assert dispatch.batch_sizes(10, 2, 200_000) == [1] * 10
    assert dispatch.batch_sizes(24, 2, 5_000) == [6] * 4


def test_continuous_points_are_tasks_of_their_own_between_the_batches():
    pts = [{"id": f"c{i}", "coupling": "derivative"} for i in range(48)] + \
          [{"id": f"m{i}", "coupling": "continuous"} for i in range(5)]
    tasks = dispatch.chunks(pts, 2, 10_000)
    assert sorted(p["id"] for t in tasks for p in t) == sorted(p["id"] for p in pts)
    kinds = [{p["coupling"] for p in t} for t in tasks]
    assert all(len(k) == 1 for k in kinds)                       # one kind per task
    assert [len(t) for t, k in zip(tasks, kinds) if k == {"continuous"}] == [1] * 5
    assert [len(t) for t, k in zip(tasks, kinds) if k == {"derivative"}] == \
        dispatch.batch_sizes(48, 2, 10_000)
    assert [k.pop() for k in kinds[:4]] == ["continuous", "derivative"] * 2   # interleaved


class CrashOn(WorkerPlugin):
    """Makes every worker (also one its nanny restarts) die when it runs point ``pid``."""

    name = "test-crash-on"

    def __init__(self, pid):
        self.pid = pid

    def setup(self, worker=None):
        from etsmc_sweep import shipped

        original, pid = shipped.run_point, self.pid

        def run_point(point, settings):
            if point["id"] == pid:
                os._exit(13)
            return original(point, settings)

        shipped.run_point = run_point


def test_a_point_that_kills_its_workers_fails_alone(tmp_path, etsmc_fmu, plant_fmu):
    study = _study(tmp_path / "crash.toml", 1.0, [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0],
                   ("outputSampling", "intermittent"))
    fmus = {"controller": file_sha256(etsmc_fmu), "plant": file_sha256(plant_fmu)}
    points = Study.load(study).points(fmus)
    assert len(points) == 16
    assert dispatch.batch_sizes(len(points), 1, 1000)[0] > 1   # the crash hits a batch
    crashing = points[5]["id"]
    out = tmp_path / "out"
    # a task fails at its worker's first death (KilledWorker); one worker that holds only the
    # task it runs and steals none, so that a death is charged to that task alone
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0,
                          "distributed.scheduler.work-stealing": False}):
        lc = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                      dashboard_address=None, host="127.0.0.1",
                                      silence_logs=50)
        try:
            with distributed.Client(lc) as client:   # closed before the sweep's own client
                client.register_plugin(CrashOn(crashing))
            rc = cli.main([str(study), "--out", str(out), "--scheduler", lc.scheduler_address,
                           "--dist", str(etsmc_fmu.parent), "--no-progress"])
        finally:
            lc.close()
    assert rc == cli.EXIT_POINTS_FAILED
    rows = _rows(out)
    assert sorted(r["id"] for r in rows) == sorted(p["id"] for p in points)   # each once
    bad = [r for r in rows if r["status"] != "ok"]
    assert [r["id"] for r in bad] == [crashing], bad
    assert "KilledWorker" in bad[0]["error"]


def test_a_worker_killed_mid_sweep_loses_no_point(tmp_path, etsmc_fmu, plant_fmu):
    study = _study(tmp_path / "long.toml", 10.0, [0.25 * 1.5 ** k for k in range(16)],
                   couplings=("derivative", "continuous"))
    n = 96                     # 48 Co-Simulation points in batches of 12, 48 continuous ones
    assert dispatch.batch_sizes(n // 2, 2, 10_000) == [12] * 4
    lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1", silence_logs=50)
    out = tmp_path / "out"
    proc = None
    try:
        with distributed.Client(lc) as client:
            env = dict(os.environ, PYTHONPATH=str(ROOT / "python"))
            proc = subprocess.Popen([sys.executable, "-m", "etsmc_sweep", str(study), "--out",
                                     str(out), "--scheduler", lc.scheduler_address,
                                     "--dist", str(etsmc_fmu.parent), "--no-progress"],
                                    cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.PIPE, text=True)
            res = out / "results.csv"
            # once rows of both kinds are in the table (a hang detector, not a time limit)
            deadline = time.monotonic() + 600
            while time.monotonic() < deadline and proc.poll() is None:
                if res.exists() and len({r["coupling"] for r in _rows(out)}) == 2:
                    break
                time.sleep(0.02)
            victim = sorted(client.run(os.getpid).values())[0]
            os.kill(victim, signal.SIGKILL)        # its nanny starts a new one
            killed_at = {c: sum(r["coupling"] == c for r in _rows(out))
                         for c in ("derivative", "continuous")}
            _, err = proc.communicate(timeout=900)
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
        lc.close()
    assert sum(killed_at.values()) < n, "the worker was not killed mid-sweep"
    assert min(killed_at.values()) >= 1, killed_at
    assert proc.returncode == cli.EXIT_OK, err
    rows = _rows(out)
    assert len(rows) == n and len({r["id"] for r in rows}) == n
    assert sum(r["coupling"] == "continuous" for r in rows) == n // 2
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
