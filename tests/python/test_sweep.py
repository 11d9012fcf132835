"""The sweep command (python/etsmc_sweep): study parsing, the per-worker FMU runner, a small
sweep on a 2-worker LocalCluster, failing points, and resume after a kill / a torn line.
The output folder's study record and the start-value checks are in test_sweep_refusals.py.

Kept small (short horizons, one shared cluster): the whole file runs in well under a minute.
"""

from __future__ import annotations

import csv
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from etsmc_tools import master, me_master  # noqa: E402
from etsmc_tools.examples import example_params  # noqa: E402

from etsmc_sweep import cli, runner  # noqa: E402
from etsmc_sweep.identity import FolderError, file_sha256, make_record  # noqa: E402
from etsmc_sweep.store import ResultStore, StoreError, read_table  # noqa: E402
from etsmc_sweep.study import Study, StudyError  # noqa: E402

import distributed  # noqa: E402  (pinned in requirements.txt)


def _settings(etsmc_fmu, plant_fmu, coupling="derivative"):
    return {"example": "va", "coupling": coupling, "ctrl_path": str(etsmc_fmu),
            "plant_path": str(plant_fmu)}


def _write(path, text):
    path.write_text(text)
    return path


# stand-ins for the FMUs' SHA-256 where no FMU runs
FMUS = {"controller": "c" * 64, "plant": "p" * 64}


def _fmus(etsmc_fmu, plant_fmu):
    return {"controller": file_sha256(etsmc_fmu), "plant": file_sha256(plant_fmu)}


def _rows(out):
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def cluster():
    lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1", silence_logs=40)
    yield lc
    lc.close()


# ---------------------------------------------------------------------------------- study
def test_study_grid_random_and_ids():
    data = {"study": {"example": "va", "T": 2, "h": 1e-3},
            "fixed": {"plant.dAmplitude": 0.3},
            "grid": {"gamma": [0.5, 1], "controller.trigger": ["intermittent", 2],
                     "controller.theta": {"start": 0.1, "stop": 0.3, "num": 3}}}
    pts = Study(data).points(FMUS)
    assert len(pts) == 2 * 2 * 3
    assert len({p["id"] for p in pts}) == len(pts)
    assert {p["params"]["controller.trigger"] for p in pts} == {"intermittent", "outputSampling"}
    assert {p["params"]["controller.theta"] for p in pts} == {0.1, 0.2, 0.3}
    assert all(p["overrides"]["plant.dAmplitude"] == 0.3 and p["overrides"]["T"] == 2.0 for p in pts)
    # the same point has the same id whatever the spelling (int/float, name/number, order)
    data2 = {"study": {"example": "va", "T": 2.0, "h": 0.001},
             "fixed": {"plant.dAmplitude": 0.3},
             "grid": {"controller.theta": [0.3, 0.2, 0.1], "controller.trigger": [2, "intermittent"],
                      "ctrl.gamma": [1.0, 0.5]}}
    assert {p["id"] for p in Study(data2).points(FMUS)} == {p["id"] for p in pts}
    # ... and whatever determines the result makes another point: the coupling, the step,
    # a fixed value, either FMU's content
    ids = {p["id"] for p in pts}
    for edit in ({"study": dict(data2["study"], coupling="hold")},
                 {"study": dict(data2["study"], h=2e-3)},
                 {"fixed": {"plant.dAmplitude": 0.31}}):
        assert not {p["id"] for p in Study(dict(data2, **edit)).points(FMUS)} & ids, edit
    for role in FMUS:
        other = dict(FMUS, **{role: "0" * 64})
        assert not {p["id"] for p in Study(data2).points(other)} & ids, role
    # seeded random samples are reproducible and within bounds
    rnd = {"study": {"T": 1.0}, "random": {"n": 20, "seed": 7,
                                           "controller.gamma": {"low": 0.1, "high": 10, "log": True},
                                           "controller.trigger": {"choice": ["periodic", 4]}}}
    a, b = Study(rnd).points(FMUS), Study(rnd).points(FMUS)
    assert [p["id"] for p in a] == [p["id"] for p in b] and len(a) == 20
    assert all(0.1 <= p["params"]["controller.gamma"] <= 10 for p in a)
    with pytest.raises(StudyError):
        Study({"grid": {"controller.trigger": ["fast"]}})
    with pytest.raises(StudyError):
        Study({"grid": {"nosuchparameter": [1]}})


def test_continuous_coupling_in_a_study_and_its_ids():
    """Continuous-monitoring points: asked for in [study] or swept in [grid]; a point's id is
    the same either way, and its solver settings and Model Exchange start values are part of
    it."""
    base = {"study": {"example": "va", "T": 2.0}, "grid": {"gamma": [0.5, 1.0]}}
    swept = Study({"study": base["study"],
                   "grid": dict(base["grid"], coupling=["derivative", "continuous"])})
    cs = Study(base).points(FMUS)
    me = Study({"study": dict(base["study"], coupling="continuous"),
                "grid": base["grid"]}).points(FMUS)
    both = swept.points(FMUS)
    assert [p["id"] for p in both if p["coupling"] == "derivative"] == [p["id"] for p in cs]
    assert [p["id"] for p in both if p["coupling"] == "continuous"] == [p["id"] for p in me]
    assert not {p["id"] for p in cs} & {p["id"] for p in me}
    assert all(p["params"]["coupling"] == p["coupling"] for p in both)   # a table column
    # Model Exchange needs samplePeriod > 0 and tauMin > 0: 1 ms unless the study sets them
    assert {p["starts"]["controller"]["samplePeriod"] for p in me} == {1e-3}
    assert {p["starts"]["controller"]["samplePeriod"] for p in cs} == {0.0}
    own = Study({"study": dict(base["study"], coupling="continuous"),
                 "fixed": {"controller.samplePeriod": 0.01}, "grid": base["grid"]}).points(FMUS)
    assert {p["starts"]["controller"]["samplePeriod"] for p in own} == {0.01}
    # the solver settings make other points; the defaults are Table I's Model Exchange ones
    assert swept.settings["solver"] == {"rtol": 1e-10, "atol": None, "max_step": None}
    for solver in ({"rtol": 1e-8}, {"atol": 1e-12}, {"max_step": 1e-3}):
        other = Study({"study": dict(base["study"], coupling="continuous", **solver),
                       "grid": base["grid"]}).points(FMUS)
        assert not {p["id"] for p in other} & {p["id"] for p in me}, solver
    for bad, match in (({"rtol": 1e-8}, "solver settings of continuous points"),
                       ({"coupling": "continuous", "max_step": 0.0}, "max_step must be"),
                       ({"coupling": "modelExchange"}, "coupling must be one of")):
        with pytest.raises(StudyError, match=match):
            Study({"study": dict(base["study"], **bad)})
    with pytest.raises(StudyError, match="given twice"):
        Study({"study": dict(base["study"], coupling="hold"), "grid": {"coupling": ["hold"]}})


# --------------------------------------------------------------------------------- runner
@pytest.mark.parametrize("mode,coupling", [("intermittent", "derivative"),
                                           ("estimateSampling", "hold")])
def test_runner_matches_master(etsmc_fmu, plant_fmu, mode, coupling):
    """The sweep's lean master loop gives the metrics of etsmc_tools.master.run_coupled_params."""
    ctrl, plant, _T, h = example_params("va", mode)
    T = 2.0
    ref = master.run_coupled_params(ctrl, plant, T, h, coupling, ctrl_path=etsmc_fmu,
                                    plant_path=plant_fmu)
    got = runner.simulate(ctrl, plant, T, h, coupling, etsmc_fmu, plant_fmu)
    t, y = ref["t"], ref["y"]
    iet = np.diff(ref["event_times"])
    assert got["events"] == int(ref["eventCount"][-1]) == ref["event_times"].size
    assert got["iet_mean"] == pytest.approx(iet.mean(), rel=1e-12)
    assert got["iet_min"] == pytest.approx(iet.min(), rel=1e-12)
    assert got["iy2"] == pytest.approx(np.trapezoid(y ** 2, t), rel=1e-12)
    assert got["ymax_tail"] == pytest.approx(np.abs(y[t >= 0.9 * T - 1e-9]).max(), rel=1e-12)
    assert got["shat_max"] == pytest.approx(np.abs(ref["shat"][t >= 1.0]).max(), rel=1e-9)


def test_continuous_point_on_both_engines(etsmc_fmu, plant_fmu):
    """A continuous point (both FMUs in Model Exchange) on the native loop and on the fmpy
    reference me_master: the same events and figures; the figures are those of the rows."""
    ctrl, plant, _T, h = example_params("va", "outputSampling", {"tauMin": 1e-3})
    T, solver = 1.5, {"rtol": 1e-10, "atol": None, "max_step": 1e-3}
    got = {engine: runner.simulate(ctrl, plant, T, h, "continuous", etsmc_fmu, plant_fmu,
                                   engine=engine, solver=solver)
           for engine in ("native", "fmpy")}
    ref = me_master.run_me_params(ctrl, plant, T, rtol=1e-10, max_step=1e-3,
                                  ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    t, y, et = ref["t"], ref["y"], ref["event_times"]
    assert got["native"]["events"] == got["fmpy"]["events"] == et.size > 10
    assert got["fmpy"]["iet_min"] == np.diff(et).min()
    assert got["fmpy"]["iy2"] == pytest.approx(np.trapezoid(y ** 2, t), rel=1e-12)
    assert got["fmpy"]["ymax_tail"] == np.abs(y[t >= 0.9 * T - 1e-9]).max()
    assert got["fmpy"]["shat_max"] == np.abs(ref["shat"][t >= 1.0]).max()
    for k in ("iet_mean", "iet_min"):                # event times within 1e-6 s
        assert got["native"][k] == pytest.approx(got["fmpy"][k], abs=1e-6), k
    for k in ("iy2", "ymax_tail", "shat_max"):
        assert got["native"][k] == pytest.approx(got["fmpy"][k], rel=1e-6), k
    # a value Model Exchange refuses is the point's error, with the FMU's message
    bad = runner.run_point({"id": "b", "coupling": "continuous",
                            "overrides": {"ctrl.epsilon": -1.0, "T": 1.0}},
                           dict(_settings(etsmc_fmu, plant_fmu), solver=solver))
    assert bad["status"] == "error" and "epsilon = -1 must be > 0" in bad["error"], bad


def test_reset_after_error_equals_fresh_instances(etsmc_fmu, plant_fmu):
    s = _settings(etsmc_fmu, plant_fmu)
    good = {"id": "g", "overrides": {"ctrl.trigger": "intermittent", "T": 1.0}}
    fresh = runner.run_point(good, dict(s, reuse="instantiate"))
    bad = runner.run_point({"id": "b", "overrides": {"ctrl.epsilon": -1.0, "T": 1.0}}, s)
    assert bad["status"] == "error" and "epsilon = -1 must be > 0" in bad["error"]
    midrun = runner.run_point({"id": "m", "overrides": {"plant.A": [[400.0, 0], [0, 400.0]],
                                                        "T": 2.0}}, s)
    assert midrun["status"] == "error" and "not finite" in midrun["error"]
    n_inst = runner.STATS["instantiations"]
    again = runner.run_point(good, s)          # fmi2Reset of the cached pair after two errors
    assert runner.STATS["instantiations"] == n_inst
    assert again["status"] == "ok"
    for k in runner.METRICS:
        assert again[k] == fresh[k], k


# ---------------------------------------------------------------------------------- store
def test_store_torn_line_and_refusals(tmp_path):
    cols = ["id", "p", "events", "status", "error", "wall", "worker"]
    rec = make_record({"example": "va"}, cols, ["a", "b", "c"])
    with ResultStore(tmp_path, cols, rec) as st:
        st.append({"id": "a", "p": 1.0, "events": 3, "status": "ok", "error": "", "wall": 0.1})
        st.append({"id": "b", "p": 2.0, "events": 4, "status": "error",
                   "error": "line one\nline two, with a comma", "wall": 0.1})
        assert not st.append({"id": "a", "p": 1.0, "status": "ok"})     # never twice
        with pytest.raises(StoreError):          # a second writer of the same table
            ResultStore(tmp_path, cols, rec, resume=True)
    with open(tmp_path / "results.csv", "ab") as f:
        f.write(b"c,3.0,5,o")                    # a torn last row
    header, rows, info = read_table(tmp_path / "results.csv")
    assert [r["id"] for r in rows] == ["a", "b"] and info["torn_bytes"] == 9
    assert rows[1]["error"] == "line one line two, with a comma"
    with pytest.raises(FolderError, match="pass --resume"):
        ResultStore(tmp_path, cols, rec)         # exists: needs --resume
    other = make_record({"example": "va"}, cols[:-1] + ["x"], ["a", "b", "c"])
    with pytest.raises(FolderError, match="columns"):
        ResultStore(tmp_path, other["columns"], other, resume=True)   # another study's table
    with ResultStore(tmp_path, cols, rec, resume=True) as st:
        assert set(st.done) == {"a", "b"}
        st.append({"id": "c", "p": 3.0, "events": 5, "status": "ok", "error": "", "wall": 0.1})
    header, rows, info = read_table(tmp_path / "results.csv")
    assert [r["id"] for r in rows] == ["a", "b", "c"] and info == {
        "torn_bytes": 0, "bad_lines": 0, "duplicates": 0, "valid_end": info["valid_end"]}


# ------------------------------------------------------------------------------ the sweep
SMALL = """
[study]
example = "va"
T = 2.0
h = 1e-3
coupling = "derivative"
[grid]
"controller.gamma" = [0.5, 2.0]
"controller.epsilon" = [0.5, -1.0]
"controller.trigger" = ["estimateSampling", "intermittent"]
"""


def test_small_sweep_on_two_workers(tmp_path, cluster, etsmc_fmu, plant_fmu, capsys):
    study = _write(tmp_path / "small.toml", SMALL)
    out = tmp_path / "out"
    png = tmp_path / "copy" / "p.png"
    rc = cli.main([str(study), "--out", str(out), "--scheduler", cluster.scheduler_address,
                   "--dist", str(etsmc_fmu.parent), "--no-progress", "--png", str(png)])
    assert rc == cli.EXIT_POINTS_FAILED == 3      # it ran; the epsilon = -1 points failed
    rows = _rows(out)
    assert len(rows) == 8 and len({r["id"] for r in rows}) == 8
    fmus = _fmus(etsmc_fmu, plant_fmu)
    assert {r["id"] for r in rows} == {p["id"] for p in Study.load(study).points(fmus)}
    bad = [r for r in rows if r["controller.epsilon"] == "-1.0"]
    ok = [r for r in rows if r["controller.epsilon"] == "0.5"]
    assert all(r["status"] == "error" and "epsilon = -1 must be > 0" in r["error"] for r in bad)
    assert all(r["status"] == "ok" and r["error"] == "" for r in ok) and len(ok) == 4
    for r in ok:
        assert int(r["events"]) > 1 and 0 < float(r["iet_min"]) <= float(r["iet_mean"])
        assert float(r["iy2"]) > 0 and math.isfinite(float(r["shat_max"]))
    assert (out / "pareto.png").stat().st_size > 10_000 and png.is_file()
    text = capsys.readouterr().out
    assert "4 ok, 4 failed" in text and "best intermittent" in text
    # each worker loaded the FMUs once: one instance pair, reset between its points
    client = distributed.Client(cluster.scheduler_address)
    try:
        stats = client.run(lambda: dict(runner.STATS))
    finally:
        client.close()
    assert sum(s["points"] for s in stats.values()) >= 8
    assert all(s["instantiations"] == 2 for s in stats.values()), stats
    # nothing left to do: a resume runs no point and changes nothing
    before = (out / "results.csv").read_bytes()
    assert cli.main([str(study), "--out", str(out), "--resume", "--no-progress",
                     "--dist", str(etsmc_fmu.parent)]) == cli.EXIT_POINTS_FAILED   # rows stay
    assert (out / "results.csv").read_bytes() == before


KILL = """
[study]
example = "va"
T = 60.0
h = 1e-3
[grid]
"controller.gamma" = [0.5, 1.0, 2.0, 4.0]
"controller.trigger" = ["outputSampling", "estimateSampling", "intermittent", "periodic"]
"""


def test_resume_after_kill_and_torn_line(tmp_path, cluster, etsmc_fmu, plant_fmu):
    study = _write(tmp_path / "kill.toml", KILL)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"))
    proc = subprocess.Popen([sys.executable, "-m", "etsmc_sweep", str(study), "--out", str(out),
                             "--workers", "1", "--no-progress", "--dist", str(etsmc_fmu.parent)],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    res = out / "results.csv"
    deadline = time.monotonic() + 40
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if res.exists() and res.read_bytes().count(b"\n") >= 1 + 3:   # header + 3 rows
                break
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)      # the sweep, its cluster and its workers
        proc.wait()
    all_ids = {p["id"] for p in Study.load(study).points(_fmus(etsmc_fmu, plant_fmu))}
    header, before, _ = read_table(res)
    assert 3 <= len(before) < len(all_ids), "the sweep was not interrupted mid-way"
    missing = sorted(all_ids - {r["id"] for r in before})
    with open(res, "ab") as f:                   # a crash in the middle of a write
        f.write(f"{missing[0]},1.0,intermittent,12".encode())
    rc = cli.main([str(study), "--out", str(out), "--resume", "--no-progress",
                   "--scheduler", cluster.scheduler_address, "--dist", str(etsmc_fmu.parent)])
    assert rc == cli.EXIT_OK == 0
    data = res.read_bytes()
    assert data.endswith(b"\n")
    rows = list(csv.DictReader(data.decode().splitlines()))
    ids = [r["id"] for r in rows]
    assert len(ids) == len(set(ids)), "a point was written twice"
    assert set(ids) == all_ids, "a point was lost"
    assert all(r["status"] == "ok" for r in rows)
    old = {r["id"]: r for r in before}
    assert all(r == old[r["id"]] for r in rows if r["id"] in old)   # finished rows untouched
