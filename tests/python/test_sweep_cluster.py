"""``scripts/sweep --scheduler`` against a real cluster, started the way a new user would.

A ``dask scheduler`` and two ``dask worker`` processes of the project's venv, started from
another directory without PYTHONPATH (so nothing of this repository is importable there,
neither the code nor the native runner's module), on loopback only.  The scheduler takes a free port (``--port 0``, its address from the
scheduler file) so that parallel runs of the test command do not meet on 8786.  Every
process the test starts is stopped at the end, also on failure: each runs in its own
session, and the whole process group (nanny, worker, their helpers) gets SIGTERM, then
SIGKILL after a grace period.

On the same cluster a longer study of Co-Simulation and continuous-monitoring (Model
Exchange) points is interrupted (the client killed mid-sweep) and resumed: every point ends
up in the table once, all ok, the rows finished before the kill untouched.

The waits are hang detectors, not time limits: the machine may be shared with builds that
slow every process down many times, so each wait is generous (:data:`HANG_S`) and ends as
soon as what it waits for happens; one that runs out fails with the process's output and
the cluster's log.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import distributed
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))
from etsmc_tools import native  # noqa: E402
from etsmc_sweep.store import read_table  # noqa: E402

DASK = pathlib.Path(sys.executable).parent / "dask"
STUDY = ROOT / "studies" / "small_random.toml"
# Co-Simulation and continuous points (the latter about a second each), so that the client
# is killed while points are running
LONG = """
[study]
example = "va"
T = 30.0
[grid]
"controller.gamma" = [0.5, 1.0, 2.0, 4.0]
"controller.trigger" = ["outputSampling", "estimateSampling", "intermittent"]
coupling = ["derivative", "continuous"]
"""
LONG_POINTS = 24
RUN_COLUMNS_THAT_DIFFER = {"wall", "cpu", "worker"}   # timings and who ran the point
HANG_S = 900   # a wait that runs out means a hang, never a slow machine


def _start(args, cwd, env, log):
    return subprocess.Popen(args, cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    deadline = time.monotonic() + 5
    for p in procs:
        try:
            p.wait(timeout=max(deadline - time.monotonic(), 0.1))
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(p.pid, signal.SIGKILL)   # also what is left of the group
        except ProcessLookupError:
            pass
        p.wait()


def _sweep(args, env, study=STUDY):
    proc = subprocess.Popen([str(ROOT / "scripts" / "sweep"), str(study), "--no-progress", *args],
                            cwd=ROOT, env=dict(env, PYTHON=sys.executable),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=HANG_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(f"scripts/sweep {' '.join(args)} hung for {HANG_S} s:\n{out}\n{err}")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _wait(what, done, procs, log):
    """Wait until done() (a hang detector: fails after HANG_S with the cluster's log)."""
    deadline = time.monotonic() + HANG_S
    while not done():
        stopped = [p.args[1] for p in procs if p.poll() is not None]
        if stopped or time.monotonic() > deadline:
            pytest.fail(f"waiting for {what}: {'stopped: ' + str(stopped) if stopped else 'hung'}"
                        f"\n{log.read_text(errors='replace')[-4000:]}")
        time.sleep(0.1)


def _killed_mid_sweep(study, address, out, dist, env, rows_first=2):
    """Start the sweep, SIGKILL its client once rows_first rows are in the table."""
    proc = subprocess.Popen([str(ROOT / "scripts" / "sweep"), str(study), "--no-progress",
                             "--scheduler", address, "--out", str(out), "--dist", str(dist)],
                            cwd=ROOT, env=dict(env, PYTHON=sys.executable),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    res = out / "results.csv"
    deadline = time.monotonic() + HANG_S
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if res.exists() and res.read_bytes().count(b"\n") >= 1 + rows_first:
                break
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _results(out):
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return rows, {r["id"]: {k: v for k, v in r.items() if k not in RUN_COLUMNS_THAT_DIFFER}
                  for r in rows}


def test_sweep_on_a_scheduler_and_two_workers_without_the_package(tmp_path, etsmc_fmu, plant_fmu):
    assert native.available(), f"the native runner is not built: {native.IMPORT_ERROR}"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    sched_file = elsewhere / "scheduler.json"
    procs = []
    with open(elsewhere / "cluster.log", "wb") as log:
        try:
            procs.append(_start([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                 "--no-dashboard", "--scheduler-file", str(sched_file)],
                                elsewhere, env, log))
            _wait("the scheduler file", sched_file.is_file, procs, elsewhere / "cluster.log")
            address = json.loads(sched_file.read_text())["address"]
            assert address.startswith("tcp://127.0.0.1:")
            for i in range(2):
                procs.append(_start([str(DASK), "worker", address, "--nthreads", "1",
                                     "--no-dashboard", "--local-directory",
                                     str(elsewhere / f"w{i}")], elsewhere, env, log))
            with distributed.Client(address, timeout=HANG_S) as client:
                client.wait_for_workers(2, timeout=HANG_S)
                # the premise: nothing of this repository is importable on the workers
                for module in ("etsmc_sweep", "etsmc_cosim"):
                    assert set(client.run(importlib.util.find_spec, module).values()) == {None}

                remote = _sweep(["--scheduler", address, "--out", str(tmp_path / "remote"),
                                 "--dist", str(etsmc_fmu.parent)], env)
                assert remote.returncode == 0, remote.stderr
                assert "2 workers" in remote.stdout and "engine native" in remote.stdout
                # the shipped native runner ran every point: no worker fell back to fmpy
                assert "native runner unavailable" not in remote.stderr, remote.stderr
                fallbacks = client.run(eval, "__import__('etsmc_sweep.runner').runner.STATS")
                assert [s["fallbacks"] for s in fallbacks.values()] == [0, 0], fallbacks

                # the client killed mid-sweep, then the same study resumed on the same cluster
                long_study = elsewhere / "long.toml"
                long_study.write_text(LONG)
                long_out = tmp_path / "long"
                _killed_mid_sweep(long_study, address, long_out, etsmc_fmu.parent, env)
                _, before, _ = read_table(long_out / "results.csv")   # a torn last line dropped
                assert 2 <= len(before) < LONG_POINTS, "the sweep was not interrupted mid-way"
                resumed = _sweep(["--scheduler", address, "--out", str(long_out), "--resume",
                                  "--dist", str(etsmc_fmu.parent)], env, long_study)
                assert resumed.returncode == 0, resumed.stderr
                assert f"({len(before)} already in" in resumed.stdout, resumed.stdout
                rows_long, _ = _results(long_out)
                ids = [r["id"] for r in rows_long]
                assert len(ids) == len(set(ids)) == LONG_POINTS, "a point was lost or written twice"
                assert sum(r["coupling"] == "continuous" for r in rows_long) == LONG_POINTS // 2
                assert all(r["status"] == "ok" for r in rows_long), rows_long
                old = {r["id"]: r for r in before}
                assert all(r == old[r["id"]] for r in rows_long if r["id"] in old)
        finally:
            _stop(procs[1:] + procs[:1])
    local = _sweep(["--workers", "2", "--out", str(tmp_path / "local"),
                    "--dist", str(etsmc_fmu.parent)], env)
    assert local.returncode == 0, local.stderr

    rows, got = _results(tmp_path / "remote")
    _, want = _results(tmp_path / "local")
    assert len(rows) == 24 and all(r["status"] == "ok" for r in rows), rows
    assert len({r["worker"] for r in rows}) == 2          # both workers ran points
    assert got == want                                     # to the last printed digit
