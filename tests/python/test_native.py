"""The native runner (cosim/, module etsmc_cosim, wrapper etsmc_tools.native) against the
fmpy masters: the same calls on the same FMUs, so the same event times and bit-identical
signals (x, y, u and every other recorded array), over the main job's 24 runs at their full
horizons (the main job takes them from the native runner alone) and a seeded set of random
sweep points; a point whose
FMU fails mid-run is a failed row while the sweep goes on.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from etsmc_tools import master, native
from etsmc_tools.examples import ALL_MODES, example_params
from etsmc_sweep import runner
from etsmc_sweep.identity import file_sha256
from etsmc_sweep.study import Study

ARRAYS = ("t", "x", "y", "u", "d", "s", "shat", "dhat", "yhat", "e", "e_out", "dhat_out",
          "shat_out", "omega", "triggered", "eventCount", "interEventTime", "nextEventTime",
          "zenoBound", "event_times", "event_zeno", "event_index")


def test_module_is_built():
    assert native.available(), native.IMPORT_ERROR
    assert runner.default_engine() == "native"


def _identical(a: dict, b: dict):
    for k in ARRAYS:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        assert x.shape == y.shape, k
        # bit-identical, NaN included
        assert np.array_equal(x.view(np.uint8), y.view(np.uint8)) if x.dtype == float \
            else np.array_equal(x, y), k
    assert a["meta"]["constants"] == b["meta"]["constants"]


@pytest.mark.parametrize("example", ["va", "vb"])
@pytest.mark.parametrize("mode", ALL_MODES)
@pytest.mark.parametrize("coupling,ctrl_der", [("derivative", False), ("hold", False),
                                               ("derivative", True)])
def test_paper_runs_identical(etsmc_fmu, plant_fmu, example, mode, coupling, ctrl_der):
    a = native.run_coupled(example, mode, coupling, ctrl_derivatives=ctrl_der)
    b = master.run_coupled(example, mode, coupling, ctrl_derivatives=ctrl_der)
    assert a["meta"]["engine"] == "native" and b["meta"]["engine"] == "fmpy"
    assert a["event_times"].size > 1
    _identical(a, b)


RANDOM = """
[study]
example = "va"
T = 2.0
[random]
n = 12
seed = 7
"controller.gamma" = { low = 0.1, high = 4.0, log = true }
"controller.theta" = { low = 0.1, high = 1.0 }
"controller.rho" = { low = 10.0, high = 100.0 }
"controller.epsilon" = { low = 0.05, high = 1.0, log = true }
"plant.dAmplitude" = { choice = [0.0, 0.5, 1.0] }
"controller.trigger" = { choice = ["periodic", "outputSampling", "estimateSampling", "intermittent"] }
"""


def test_random_sweep_points_identical(tmp_path, etsmc_fmu, plant_fmu):
    f = tmp_path / "random.toml"
    f.write_text(RANDOM)
    points = Study.load(f).points({"controller": file_sha256(etsmc_fmu),
                                   "plant": file_sha256(plant_fmu)})
    assert len(points) == 12
    settings = {"example": "va", "coupling": "derivative", "ctrl_path": str(etsmc_fmu),
                "plant_path": str(plant_fmu)}
    for p in points:
        rows = [runner.run_point(p, dict(settings, engine=e)) for e in runner.ENGINES]
        for r in rows:
            assert r["status"] == "ok", r["error"]
        for k in runner.METRICS:
            assert json.dumps(rows[0][k]) == json.dumps(rows[1][k]), (p["params"], k)
        ctrl, plant, T, h = example_params("va", None, p["overrides"])
        _identical(native.run_coupled_params(ctrl, plant, T, h),
                   master.run_coupled_params(ctrl, plant, T, h))


def test_failing_point_is_a_row_and_the_sweep_goes_on(etsmc_fmu, plant_fmu):
    """An unstable plant drives x to infinity: the controller refuses the non-finite input
    mid-run (fmi2Error). That point is an error row with the FMU's message; the points after
    it run on the same (reset) instances and equal a fresh run."""
    s = {"example": "va", "coupling": "derivative", "ctrl_path": str(etsmc_fmu),
         "plant_path": str(plant_fmu), "engine": "native"}
    good = {"id": "g", "overrides": {"ctrl.trigger": "intermittent", "T": 1.0}}
    bad = {"id": "b", "overrides": {"plant.A": [[400.0, 0], [0, 400.0]], "T": 2.0}}
    refused = {"id": "r", "overrides": {"plant.x0": [float("nan"), 0.0], "T": 1.0}}
    fresh = runner.run_point(good, dict(s, reuse="instantiate"))
    rows = [runner.run_point(p, s) for p in (good, bad, refused, good)]
    assert [r["status"] for r in rows] == ["ok", "error", "error", "ok"]
    msg = rows[1]["error"]
    assert "fmi2SetReal" in msg and "returned Error" in msg and "not finite" in msg, msg
    assert "\n" not in msg
    # a NaN start value reaches the FMU, which refuses it with its own sentence
    assert "plant: fmi2ExitInitializationMode returned Error" in rows[2]["error"], rows[2]["error"]
    for k in runner.METRICS:
        assert rows[0][k] == rows[3][k] == fresh[k], k


def test_refused_configuration_names_the_cause(etsmc_fmu, plant_fmu):
    ctrl, plant, _T, h = example_params("va", "periodic")
    with pytest.raises(ValueError, match=r'controller \(etsmc\) has no variable "nope"'):
        native.run(dict(ctrl, nope=1.0), plant, 0.01, h, ["plant.y"],
                   ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    with pytest.raises(ValueError, match="types differ"):
        native.runner(etsmc_fmu, plant_fmu).run(json.dumps({
            "h": h, "steps": 10, "connections": [["controller.eventCount", "plant.u"]]}))


def test_paper_digest_is_deterministic(etsmc_fmu, plant_fmu):
    """The fingerprint that speed-ups are checked against (etsmc_tools.digest) covers the 24
    runs and is the same on every run of one build: nothing in the FMUs or the runner depends
    on addresses, timing or uninitialized memory."""
    from etsmc_tools import digest
    a = list(digest.run_digests(etsmc_fmu.parent))
    b = list(digest.run_digests(etsmc_fmu.parent))
    assert len(a) == 24 and len({d for *_, d in a}) == 24
    assert all(events > 1 for *_, events, _ in a)
    assert a == b
