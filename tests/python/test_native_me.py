"""The native Model Exchange loop (cosim::me_runner, etsmc_cosim.MeRunner, wrapper
etsmc_tools.native_me) against the fmpy reference etsmc_tools.me_master at the same
tolerances: the tolerances of the event-time comparisons of the continuous-monitoring study
(CVODE rtol 1e-14, atol 1e-18, largest step 1 ms), all of Section V-B and the first 2 s of
Section V-A, all four trigger modes: equal event counts, event times within 1e-6 s.  Also the
rows (grid and events) against each other at a loose tolerance, refusals with a message, and
an FMU error during the run reported as an error."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from etsmc_tools import me_master, native, native_me
from etsmc_tools.examples import ALL_MODES

RTOL, ATOL, MAX_STEP = 1e-14, 1e-18, 1e-3


def _over(mode):
    # the study's settings: tauMin 1 ms; periodic every 10 ms (1 ms costs 50,000 restarts)
    return {"tauMin": 1e-3, **({"samplePeriod": 1e-2} if mode == "periodic" else {})}


def test_module_has_the_model_exchange_runner():
    assert native_me.available(), native.IMPORT_ERROR


@pytest.mark.parametrize("example,T", [("vb", 50.0), ("va", 2.0)])
@pytest.mark.parametrize("mode", ALL_MODES)
def test_events_match_me_master(etsmc_fmu, plant_fmu, example, T, mode):
    kw = dict(T=T, overrides=_over(mode), rtol=RTOL, atol=ATOL, max_step=MAX_STEP,
              ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    a = native_me.run_me(example, mode, **kw)
    b = me_master.run_me(example, mode, **kw)
    assert a["meta"]["engine"] == "native" and b["meta"]["solver"] == "cvode"
    ea, eb = a["event_times"], b["event_times"]
    assert ea.size == eb.size, (ea.size, eb.size)
    assert ea.size > (100 if example == "vb" else 50)
    assert np.abs(ea - eb).max() < 1e-6
    assert a["eventCount"][-1] == ea.size
    for k in ("time_events", "state_events", "step_events"):
        assert a["meta"][k] == b["meta"][k], k
    assert a["meta"]["max_iterations"] == 1


def test_rows_are_those_of_me_master(etsmc_fmu, plant_fmu):
    """The grid rows (dense output) and event rows, signal by signal."""
    kw = dict(T=3.0, overrides=_over("estimateSampling"), rtol=1e-8, output_interval=1e-2,
              ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    a = native_me.run_me("vb", "estimateSampling", **kw)
    b = me_master.run_me("vb", "estimateSampling", **kw)
    for k in ("t", "x", "y", "u", "d", "s", "yhat", "e", "dhat", "shat", "omega", "eventCount",
              "triggered", "interEventTime", "nextEventTime", "zenoBound", "event_index"):
        x, y = np.asarray(a[k]), np.asarray(b[k])
        assert x.shape == y.shape, k
        assert np.allclose(x, y, rtol=1e-9, atol=1e-12), k
    assert a["meta"]["constants"] == pytest.approx(b["meta"]["constants"])
    # grid rows every 10 ms from t0 + 10 ms to T, plus the t0 row and the event rows
    grid = a["t"][~a["triggered"]]
    assert np.allclose(grid, 1e-2 * np.arange(1, 301))


def _config(mode="estimateSampling", **extra):
    from etsmc_tools.examples import example_params
    ctrl, plant, _, _ = example_params("vb", mode, _over(mode))
    cfg = {"stop_time": 1.0, "rtol": 1e-8, "connections": native.loop_connections(2),
           "start": native._starts("plant", plant) + native._starts("controller", ctrl),
           "record": ["controller.eventCount"]}
    cfg.update(extra)
    return cfg


@pytest.mark.parametrize("change,message", [
    ({"stop_time": 0.0}, "stop time"),
    ({"rtol": -1.0}, "rtol"),
    ({"max_step": 0.0}, "max_step"),
    ({"record": ["controller.nope"]}, "no variable"),
    ({"connections": [["controller.u", "controller.x[1]"]]}, "same FMU"),
    ({"connections": [["plant.u", "controller.y"]]}, "not an output"),
    ({"cosimulation_step": 1e-3}, "unknown field"),
])
def test_refused_configurations_name_the_problem(etsmc_fmu, plant_fmu, change, message):
    with pytest.raises(ValueError, match=message):
        native_me.run(_config(**change), etsmc_fmu, plant_fmu)


def test_an_fmu_error_is_reported_with_the_fmu_message(etsmc_fmu, plant_fmu):
    cfg = _config()
    cfg["start"].append(["controller.tauMin", 0.0])      # refused in Model Exchange
    with pytest.raises(native.NativeRunError, match="tauMin"):
        native_me.run(cfg, etsmc_fmu, plant_fmu)
    # the runner recovers: the next run (reset instances) succeeds
    ok = native_me.run(_config(), etsmc_fmu, plant_fmu)
    assert ok["signals"]["controller.eventCount"][-1] > 1


def test_periodic_time_events_at_the_period(etsmc_fmu, plant_fmu):
    """Periodic sampling is time events only: every samplePeriod, T / samplePeriod events."""
    r = native_me.run_me("va", "periodic", T=1.0, overrides={"samplePeriod": 0.05}, rtol=1e-10,
                         ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    assert np.allclose(r["event_times"], 0.05 * np.arange(20), atol=1e-12)
    assert r["meta"]["state_events"] == 0 and r["meta"]["time_events"] == 19


def test_max_step_limits_the_solver(etsmc_fmu, plant_fmu):
    a = native_me.run_me("va", "intermittent", T=1.0, rtol=1e-6, ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    b = native_me.run_me("va", "intermittent", T=1.0, rtol=1e-6, max_step=1e-4,
                         ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    assert b["meta"]["steps"] >= 1e4 > a["meta"]["steps"]
    assert not math.isinf(b["meta"]["rhs"])


def test_command_line(etsmc_fmu, plant_fmu, tmp_path):
    import pathlib
    import subprocess
    exe = pathlib.Path(__file__).resolve().parents[2] / "target" / "release" / "cosim"
    cfg = tmp_path / "run.json"
    cfg.write_text(json.dumps(_config(output_interval=0.1)))
    out = tmp_path / "rows.csv"
    p = subprocess.run([str(exe), "--model-exchange", str(etsmc_fmu), str(plant_fmu), str(cfg), "--csv", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "state events" in p.stdout
    rows = out.read_text().splitlines()
    assert rows[0] == "time,kind,controller.eventCount"
    t = np.array([float(r.split(",")[0]) for r in rows[1:]])
    kind = np.array([int(r.split(",")[1]) for r in rows[1:]])
    assert kind[0] == native_me.ROW_INITIAL
    assert np.allclose(t[kind == 0], 0.1 * np.arange(1, 11))
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_config(stop_time=-1.0)))
    p = subprocess.run([str(exe), "--model-exchange", str(etsmc_fmu), str(plant_fmu), str(bad)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "stop time" in p.stderr


def test_command_line_with_its_reader_gone(etsmc_fmu, plant_fmu, tmp_path):
    # standard output a pipe whose reading end is closed before the run: the lines cannot be
    # written (EPIPE), the CSV and the exit status are as with a reader
    import os
    import pathlib
    import subprocess
    exe = pathlib.Path(__file__).resolve().parents[2] / "target" / "release" / "cosim"
    cfg = tmp_path / "run.json"
    cfg.write_text(json.dumps(_config(output_interval=0.1)))
    out = tmp_path / "rows.csv"
    r, w = os.pipe()
    os.close(r)
    try:
        p = subprocess.run([str(exe), "--model-exchange", str(etsmc_fmu), str(plant_fmu),
                            str(cfg), "--csv", str(out)], stdout=w, stderr=subprocess.PIPE,
                           text=True)
    finally:
        os.close(w)
    assert p.returncode == 0, p.stderr
    assert "panicked" not in p.stderr
    assert out.read_text().splitlines()[0] == "time,kind,controller.eventCount"
