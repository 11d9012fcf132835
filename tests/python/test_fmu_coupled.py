"""The coupled loop over the FMUs (master.py) against reference.py, and the the semantics
checked directly on the FMUs' recorded outputs.

Event counts: required EQUAL (same event times to 1e-6 h).  Both sides apply the same rules
to values that agree to ~7e-9 (yhat) and ~1e-14 (x, y); a decision can only flip when the
rule's quantity is within that perturbation of its threshold.  In the 30 s V-A runs the
closest decisions are 1.2e-7 (estimateSampling, hold; in units of g |y - yhat_k|) and 2.9e-8 s
(intermittent schedule) away from their thresholds, and all eight runs agree exactly.  If a
future build flips a near-tie, the test re-runs the FMU with estimatorTolerance = 1e-13: a
converged estimator must then reproduce the reference's events exactly; the failure message
gives the first differing event and the rule's margin there.

State tolerances: see semantics.tolerances (derived from the error sources).
"""

from __future__ import annotations

import numpy as np
import pytest

from etsmc_tools import master as M
from etsmc_tools import reference as R
from etsmc_tools.examples import ALL_MODES, example_params

import semantics


def _agree(ref, fmu, example, mode, coupling, T=None, etsmc_fmu=None, plant_fmu=None, tol=None):
    mis = semantics.event_mismatch(ref, fmu)
    if mis is not None:
        j = next(j for j in range(min(ref["event_times"].size, fmu["event_times"].size))
                 if abs(ref["event_times"][j] - fmu["event_times"][j]) > 1e-6 * ref["meta"]["h"])
        i = int(min(ref["event_index"][j], fmu["event_index"][j]))
        margin = semantics.rule_margin(ref, i)
        tight = M.run_coupled(example, mode, coupling, T=T, overrides={"estimatorTolerance": 1e-13},
                              ctrl_path=etsmc_fmu, plant_path=plant_fmu)
        mis2 = semantics.event_mismatch(ref, tight)
        assert mis2 is None, (f"{mis} (rule margin there {margin:.3g}); with estimatorTolerance 1e-13: {mis2}")
        fmu = tight
    bad = semantics.compare(ref, fmu, tol)
    assert not bad, "\n".join(bad)
    return fmu


@pytest.mark.parametrize("coupling", ["derivative", "hold"])
@pytest.mark.parametrize("mode", ALL_MODES)
def test_coupled_va_fmu_vs_reference(ref_run, fmu_run, etsmc_fmu, plant_fmu, mode, coupling):
    ref = ref_run("va", mode, coupling)
    fmu = fmu_run("va", mode, coupling)
    assert not [r for r in fmu["meta"]["ctrl_log"] + fmu["meta"]["plant_log"] if r.status >= 1]
    _agree(ref, fmu, "va", mode, coupling, etsmc_fmu=etsmc_fmu, plant_fmu=plant_fmu)
    assert fmu["eventCount"][-1] == ref["eventCount"][-1]


@pytest.mark.parametrize("mode", ALL_MODES)
def test_coupled_vb_short_fmu_vs_reference(etsmc_fmu, plant_fmu, mode):
    """V-B (5 s).  This loop is lightly damped (lambda = 0.05, K = 0.001): a persistent
    one-ulp change of every plant step moves u by ~3e-7 after 5 s (u ~ 3e3) and omega by
    ~1.6e-9, more than the rounding bounds of semantics.tolerances.  The tolerances are
    widened to 10 x that measured sensitivity (FMU vs reference: about half of it)."""
    ref = R.run_coupled("vb", mode, "derivative", T=5.0)
    pert = R.run_coupled("vb", mode, "derivative", T=5.0, transition_scale=1 + 2**-52)
    tol = semantics.sensitivity_tolerances(ref, pert)
    fmu = M.run_coupled("vb", mode, "derivative", T=5.0, ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    _agree(ref, fmu, "vb", mode, "derivative", T=5.0, etsmc_fmu=etsmc_fmu, plant_fmu=plant_fmu, tol=tol)
    semantics.check_all(fmu)        # includes startOnSurface: shat(t0) = 0


@pytest.mark.parametrize("mode", ALL_MODES)
def test_fmu_semantics_va(fmu_run, mode):
    """semantics section 2-4 read off the FMU's own outputs: initialization, one check per communication
    point, the held law (13), the trigger rules, Tzeno_k, nextEventTime, interEventTime."""
    semantics.check_all(fmu_run("va", mode, "derivative"))


def test_fmu_semantics_tau_min_and_period(etsmc_fmu, plant_fmu):
    for mode, ov in [("periodic", {"samplePeriod": 0.01}), ("outputSampling", {"tauMin": 0.0125}),
                     ("estimateSampling", {"tauMin": 0.0125}), ("intermittent", {"tauMin": 0.0125})]:
        fmu = M.run_coupled("va", mode, T=3.0, overrides=ov, ctrl_path=etsmc_fmu, plant_path=plant_fmu)
        semantics.check_all(fmu)
        ref = R.run_coupled("va", mode, T=3.0, overrides=ov)
        assert semantics.event_mismatch(ref, fmu) is None
        if mode == "periodic":
            assert fmu["eventCount"][-1] == 300
        else:
            assert np.diff(fmu["event_times"]).min() >= 0.013 - 1e-9


def test_fmu_output_convention(fmu_run, ref_run):
    """e, dhat, shat as the FMU reports them after the master set the inputs at t_i.

    The modelDescription declares no dependencies for them, and the FMU reports the values
    with the inputs of the step that ended at t_i (y(t_i-1), x(t_i-1) held): the reference's
    *_out.  The trigger check itself uses the fresh inputs (events and omega agree with the
    reference, test above).  This test pins whichever of the two conventions is in force, and
    requires all three outputs to follow the same one."""
    ref = ref_run("va", "estimateSampling", "derivative")
    fmu = fmu_run("va", "estimateSampling", "derivative")
    tol = semantics.tolerances(ref)
    conv = {}
    for name in ("e", "dhat", "shat"):
        fresh = np.abs(fmu[f"{name}_out"] - ref[name]).max() <= tol[name]
        held = np.abs(fmu[f"{name}_out"] - ref[f"{name}_out"]).max() <= tol[name]
        conv[name] = "fresh" if fresh else ("held" if held else "neither")
    assert len(set(conv.values())) == 1 and "neither" not in conv.values(), conv


def test_hold_coupling_raises_counts(fmu_run):
    """semantics section 4: holding u raises the event counts of the event-triggered modes in V-A;
    intermittent roughly doubles."""
    for mode in ("outputSampling", "estimateSampling", "intermittent"):
        d = fmu_run("va", mode, "derivative")["eventCount"][-1]
        h = fmu_run("va", mode, "hold")["eventCount"][-1]
        assert h > d, (mode, d, h)
    d = fmu_run("va", "intermittent", "derivative")["eventCount"][-1]
    h = fmu_run("va", "intermittent", "hold")["eventCount"][-1]
    assert 1.6 < h / d < 2.8


def test_variable_step_master_hits_schedule(etsmc_fmu, plant_fmu):
    """A variable-step master that puts a communication point at nextEventTime gets every
    intermittent event exactly at its schedule; FMU and reference agree on the same steps.

    The schedule t_k+1 is computed inside fmi2DoStep(t_k, h) (the event at t_k needs the
    inputs at t_k), so a master only learns it after that step: when it lies inside
    (t_k, t_k + h) the master rolls both FMUs back with fmi2SetFMUstate and repeats the step
    with h = t_k+1 - t_k (the repeated check at t_k is deterministic).

    estimatorTolerance 1e-14 and tauMin 1e-4 here: the schedule moves with yhat_k (at the
    default tolerance the FMU's and the reference's schedules differ by ~2e-9 s, at 1e-14 by
    ~1e-12 s), and the check at t_k compares with a window of 1e-6 h of the step that starts
    there; without tauMin, intervals of 1e-6 s occur (yhat_k near 0), the window shrinks to
    1e-12 s and landing exactly on the FMU's schedule becomes a near-tie for the reference."""
    import copy
    ctrl_p, plant_p, _, _ = example_params("va", "intermittent", {"estimatorTolerance": 1e-14,
                                                                  "tauMin": 1e-4})
    hmax, T = 2e-3, 2.0
    ref_c, ref_p = R.ReferenceController(ctrl_p), R.ReferencePlant(plant_p)
    c = M.Slave(etsmc_fmu)
    p = M.Slave(plant_fmu)
    try:
        for s, prm in ((c, ctrl_p), (p, plant_p)):
            s.setup(0.0)
            s.set_params(prm)
        p.enter_init(); p.exit_init()
        x = p.get(["x[1]", "x[2]"]); y = p.get("y")
        c.enter_init(); c.set({"x[1]": x[0], "x[2]": x[1], "y": y}); c.exit_init()
        ref_c.initialize(0.0, np.array(x), y)
        t, events, sched, rollbacks = 0.0, [], [], 0
        last_ec, nxt = 1, c.get("nextEventTime")

        def step(h):
            c.set({"x[1]": x[0], "x[2]": x[1], "y": y})
            u0 = c.get("u")
            c.do_step(t, h)
            u1 = c.get("u")
            p.set({"u": u0})
            p.fmu.setRealInputDerivatives([p.vr["u"]], [1], [(u1 - u0) / h])
            p.do_step(t, h)
            return u0, u1

        while t < T - 1e-12:
            h = hmax
            if 1e-9 < nxt - t < hmax:
                h = nxt - t
            sc, sp = c.fmu.getFMUstate(), p.fmu.getFMUstate()
            rc, rp = copy.deepcopy(ref_c), copy.deepcopy(ref_p)
            u0, u1 = step(h)
            new_nxt = c.get("nextEventTime")
            if t + 1e-9 < new_nxt < t + h - 1e-9:      # the new schedule falls inside this step
                c.fmu.setFMUstate(sc); p.fmu.setFMUstate(sp)
                h = new_nxt - t
                u0, u1 = step(h)
                rollbacks += 1
                assert c.get("nextEventTime") == new_nxt
            c.fmu.freeFMUstate(sc); p.fmu.freeFMUstate(sp)
            ref_c, ref_p = rc, rp
            ref_c.do_step(t, h, np.array(x), y)
            ref_p.do_step(t, h, u0, (u1 - u0) / h)
            ec = c.get("eventCount")
            if ec > last_ec:
                events.append(t)
                sched.append(nxt)
                last_ec = ec
            assert ec == ref_c.eventCount, (t, h, nxt, ec, ref_c.eventCount)
            assert abs(u1 - ref_c.u) <= 1e-11 * max(1.0, abs(u1))
            nxt = c.get("nextEventTime")
            x = p.get(["x[1]", "x[2]"]); y = p.get("y")
            assert np.allclose(x, ref_p.x, rtol=0, atol=1e-11)
            t += h
        assert len(events) > 50 and rollbacks > 10
        # every event fired exactly at its schedule (within the 1e-6 h comparison tolerance)
        ev, sc_ = np.array(events), np.array(sched)
        assert np.all(np.abs(ev - sc_) <= 1e-6 * hmax + 1e-12), np.abs(ev - sc_).max()
    finally:
        c.free()
        p.free()


@pytest.mark.parametrize("coupling", ["derivative", "hold"])
def test_coupled_with_controller_input_derivatives(etsmc_fmu, plant_fmu, coupling):
    """Beyond semantics section 4: the master also passes x'(t), y'(t) to the controller
    (canInterpolateInputs); FMU and reference still agree."""
    ref = R.run_coupled("va", "estimateSampling", coupling, T=5.0, ctrl_derivatives=True)
    fmu = M.run_coupled("va", "estimateSampling", coupling, T=5.0, ctrl_derivatives=True,
                        ctrl_path=etsmc_fmu, plant_path=plant_fmu)
    assert semantics.event_mismatch(ref, fmu) is None
    bad = semantics.compare(ref, fmu)
    assert not bad, "\n".join(bad)
    semantics.check_all(fmu)


def test_event_log_once_per_event(etsmc_fmu, plant_fmu):
    """With loggingOn every event is logged once (category logEvents), at its time, with the
    shat that decided sgn(shat(t_k)) (the fresh one, inputs at t_k)."""
    import re
    fmu = M.run_coupled("va", "intermittent", T=2.0, logging_on=True, ctrl_path=etsmc_fmu,
                        plant_path=plant_fmu)
    pat = re.compile(r"event (\d+) at t = ([-+0-9.eE]+): shat = ([-+0-9.eE]+)")
    evs = [pat.search(r.message) for r in fmu["meta"]["ctrl_log"] if r.category == "logEvents"]
    evs = [m for m in evs if m]
    assert [int(m.group(1)) for m in evs] == list(range(1, len(fmu["event_times"]) + 1))
    for m, t, i in zip(evs, fmu["event_times"], fmu["event_index"]):
        assert abs(float(m.group(2)) - t) <= 1e-12
        assert abs(float(m.group(3)) - fmu["shat"][i]) <= 1e-6 * max(1e-3, abs(fmu["shat"][i])), \
            (m.group(0), fmu["shat"][i])
