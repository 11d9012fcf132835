"""The closed-loop Model Exchange master (etsmc_tools.me_master: both FMUs in Model Exchange,
CVODE with root finding) against the independent continuous-monitoring reference
(etsmc_tools.continuous, scipy Radau with event location), on short horizons: Section V-B's
first 3 s and Section V-A's first 0.5 s (the V-A loop is chaotic in output and estimate
sampling: further on, event times drift apart smoothly with any change of tolerance; the full
horizons are in the study, docs/results/continuous_monitoring.md)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from etsmc_tools import me_master
from etsmc_tools.continuous import run_continuous
from etsmc_tools.examples import ALL_MODES, EVENT_MODES
from etsmc_tools.me_master import run_me


def _over(mode, tau=1e-3):
    o = {"tauMin": tau}
    if mode == "periodic":
        o["samplePeriod"] = 1e-2
    return o


CASES = [("vb", m, 3.0) for m in EVENT_MODES] + [("va", m, 0.5) for m in ALL_MODES]


@pytest.fixture(scope="module")
def me_runs(etsmc_fmu, plant_fmu):
    cache = {}

    def get(example, mode, T, tau=1e-3, rtol=1e-12, solver="cvode"):
        key = (example, mode, T, tau, rtol, solver)
        if key not in cache:
            cache[key] = run_me(example, mode, T=T, overrides=_over(mode, tau), rtol=rtol,
                                atol=rtol * 1e-2, ctrl_path=etsmc_fmu, plant_path=plant_fmu,
                                solver=solver)
        return cache[key]

    return get


@pytest.mark.parametrize("example,mode,T,solver",
                         [c + ("cvode",) for c in CASES] + [("vb", m, 3.0, "radau") for m in EVENT_MODES])
def test_event_times_match_the_continuous_reference(me_runs, example, mode, T, solver):
    me = me_runs(example, mode, T, solver=solver)
    ref = run_continuous(example, mode, T=T, overrides=_over(mode), rtol=1e-10, atol=1e-12)
    a, b = me["event_times"], ref["event_times"]
    assert a.size == b.size, (a.size, b.size)
    assert a.size > 20 or (example, mode) == ("vb", "outputSampling") and a.size > 10
    assert np.abs(a - b).max() < 1e-6
    # the FMU's own count and the held samples it reports
    assert me["eventCount"][-1] == a.size
    assert me["meta"]["max_iterations"] == 1            # every event settles in one call


def test_radau_locates_the_state_events_closer_than_cvode(me_runs):
    """Radau (root location by bisection on its dense output, me_solvers) against the
    reference to 1e-8 s, where CVODE at the same tolerances stays within about 1e-7 s: at
    atol 1e-14 CVODE's global error in yhat, which the trigger sees through e = y - yhat
    (1e-5 of yhat here), is the larger."""
    ref = run_continuous("vb", "estimateSampling", T=3.0, overrides=_over("estimateSampling"),
                         rtol=1e-13, atol=1e-15)["event_times"]
    me = me_runs("vb", "estimateSampling", 3.0, solver="radau")
    assert me["meta"]["solver"] == "radau" and me["meta"]["state_events"] > 20
    assert me["event_times"].size == ref.size
    assert np.abs(me["event_times"] - ref).max() < 1e-8
    assert me["meta"]["max_iterations"] == 1


def test_result_arrays_are_those_of_the_co_simulation_masters(me_runs):
    from etsmc_tools import master
    me = me_runs("vb", "outputSampling", 3.0)
    cs = master.run_coupled("vb", "outputSampling", T=0.01)
    assert set(cs) <= set(me)
    n = me["t"].size
    for k in set(cs) - {"event_times", "event_zeno", "event_index", "meta"}:
        assert len(me[k]) == n, k
    assert np.all(np.diff(me["t"]) >= 0)
    assert np.all(me["triggered"][me["event_index"]])
    # grid rows every output interval, event rows on top
    grid = me["t"][~me["triggered"]]
    assert np.allclose(grid, 1e-3 * np.arange(1, grid.size + 1), atol=1e-12)


def test_estimate_sampling_fires_again_after_exactly_tau_min(me_runs):
    """Section V-A: right after an event g |e(t_k)| > gamma (Theorem 1's n1 > gamma / g), so
    the rule holds at once when the dwell ends: the next event is exactly tauMin later."""
    me = me_runs("va", "estimateSampling", 0.5)
    et = me["event_times"]
    T = np.diff(et)
    ev = me["event_index"]
    g, gamma = me["meta"]["constants"]["g"], float(me["meta"]["ctrl_params"]["gamma"])
    hot = g * np.abs(me["e"][ev[:-1]]) > gamma
    assert hot.sum() > 30
    assert np.allclose(T[hot], 1e-3, rtol=0, atol=1e-12)
    assert np.all(T >= 1e-3 - 1e-12)
    assert me["meta"]["max_iterations"] == 1


def test_counts_converge_as_the_tolerance_shrinks(me_runs):
    runs = [me_runs("vb", "estimateSampling", 3.0, rtol=r) for r in (1e-8, 1e-10, 1e-12)]
    sizes = [r["event_times"].size for r in runs]
    assert sizes[0] == sizes[1] == sizes[2], sizes
    d = [np.abs(r["event_times"] - runs[2]["event_times"]).max() for r in runs[:2]]
    assert d[1] < d[0] / 10 and d[1] < 1e-4, d


def test_output_sampling_needs_no_dwell(me_runs):
    """f(t_k+) = -gamma: tauMin = 0 is allowed and gives the same events as long as no
    interval is shorter than 1 ms (to the solver's accuracy: the dwell's time event restarts
    CVODE, which changes its step sequence)."""
    a = me_runs("vb", "outputSampling", 3.0, tau=0.0)
    b = me_runs("vb", "outputSampling", 3.0)
    assert np.diff(a["event_times"]).min() > 1e-3
    assert a["event_times"].size == b["event_times"].size
    assert np.abs(a["event_times"] - b["event_times"]).max() < 1e-6


def test_command_line(etsmc_fmu, plant_fmu, capsys, tmp_path):
    out = tmp_path / "r.npz"
    assert me_master.main(["--example", "vb", "--mode", "intermittent", "--T", "1", "--rtol", "1e-10",
                           "--solver", "radau", "--ctrl", str(etsmc_fmu), "--plant", str(plant_fmu),
                           "--out", str(out)]) == 0
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert s["events"] > 5 and s["tauMin"] == 1e-3 and s["solver"] == "radau" and s["rhs"] > s["steps"]
    data = np.load(out)
    assert data["event_times"].size == s["events"]
