"""semantics checks that apply to any recorded run (reference.py or the FMUs).

A run is the dict of arrays returned by ``reference.run_coupled`` / ``master.run_coupled``:
index i is the communication point t_i; x, y, u, yhat, e, dhat, shat are the values at t_i
(controller outputs read after the inputs at t_i were set); omega, triggered, eventCount,
zenoBound, nextEventTime are read after the step from t_i (the trigger check at t_i).
"""

from __future__ import annotations

import math

import numpy as np

from etsmc_tools.reference import ControllerConstants


def _sgn(v):
    return np.sign(v)


def event_indices(run):
    return np.asarray(run["event_index"])


def check_initialization(run):
    """semantics section 4: yhat(t0) = y(t0) (e = 0), u(t0) = uStart or on the surface, event 1."""
    cp = run["meta"]["ctrl_params"]
    c = ControllerConstants(cp)
    assert run["e"][0] == 0.0, f"e(t0) = {run['e'][0]!r}, expected 0 (yhat(t0) = y(t0))"
    assert run["yhat"][0] == run["y"][0]
    if c.startOnSurface:
        u0 = -float(c.sx @ run["x"][0]) / c.CB
        assert math.isclose(run["u"][0], u0, rel_tol=1e-14, abs_tol=1e-300)
        assert abs(run["shat"][0]) <= 1e-12 * max(1.0, abs(float(c.sx @ run["x"][0])))
    else:
        assert run["u"][0] == c.uStart
    assert run["eventCount"][0] == 1, f"eventCount after the first step = {run['eventCount'][0]}"


def check_event_bookkeeping(run):
    ec = np.asarray(run["eventCount"])
    N = run["meta"]["N"]
    steps = np.diff(ec[:N])
    assert np.all((steps == 0) | (steps == 1)), "eventCount must grow by 0 or 1 per step"
    trig = np.asarray(run["triggered"])[1:N]
    assert np.array_equal(trig, steps == 1), "triggered must be True exactly when eventCount grew"
    assert ec[N - 1] == len(run["event_times"])


def check_held_law(run, rtol=1e-12):
    """(13) [I-3]: omega sampled at events from the samples at t_k, held in between; u ramps."""
    cp = run["meta"]["ctrl_params"]
    c = ControllerConstants(cp)
    N = run["meta"]["N"]
    h = run["meta"]["h"]
    x, u, shat, om = run["x"], run["u"], run["shat"], run["omega"]
    ev = set(event_indices(run).tolist())
    for i in range(N):
        if i in ev:
            want = -(c.kx @ x[i]) - c.ku * u[i] - c.K * _sgn(shat[i])
            scale = abs(c.kx) @ np.abs(x[i]) + abs(c.ku * u[i]) + abs(c.K)
            assert abs(om[i] - want) <= rtol * scale, f"omega at event t={run['t'][i]}: {om[i]!r} vs {want!r}"
        else:
            assert om[i] == om[i - 1], f"omega changed without an event at t={run['t'][i]}"
    du = u[1:] - u[:-1]
    want = om[:-1] / c.CB * h
    scale = np.maximum(np.abs(u[1:]), np.abs(want)) + 1e-300
    err = np.abs(du - want) / scale
    assert err.max() <= 1e-9, f"u is not the ramp of omega/CB (max rel err {err.max():.3g})"


def check_trigger_rule(run, margin=1e-9):
    """The rule of semantics section 3 decides every check t_1..t_N-1 (samples within `margin`
    (relative) of the threshold are skipped: their outcome is a rounding decision)."""
    cp = run["meta"]["ctrl_params"]
    c = ControllerConstants(cp)
    N = run["meta"]["N"]
    h = run["meta"]["h"]
    tol = 1e-6 * h
    t, y, yhat = run["t"], run["y"], run["yhat"]
    fired = np.zeros(N, bool)
    fired[event_indices(run)] = True
    k = 0
    skipped = 0
    for i in range(1, N):
        el = t[i] - t[k]
        if c.mode == "intermittent":
            nxt = t[k] + max(c.theta * abs(yhat[k]) / c.c_k(y[k]), c.tauMin)
            q, thr, want = t[i], nxt - tol, t[i] >= nxt - tol
        else:
            if el < c.tauMin - tol:
                assert not fired[i], f"event at t={t[i]} violates tauMin={c.tauMin}"
                continue
            if c.mode == "periodic":
                q, thr, want = el, c.samplePeriod - tol, el >= c.samplePeriod - tol
            elif c.mode == "outputSampling":
                q = c.g * abs(y[i] - y[k])
                thr, want = c.gamma, q > c.gamma
            else:
                q = c.g * abs(y[i] - yhat[k])
                thr, want = c.gamma, q > c.gamma
        if abs(q - thr) <= margin * max(abs(thr), 1e-300):
            skipped += 1
        else:
            assert fired[i] == want, (f"{c.mode}: check at t={t[i]:.6f} fired={fired[i]} but the rule "
                                      f"says {want} (quantity {q!r} vs threshold {thr!r}, t_k={t[k]})")
        if fired[i]:
            k = i
    return skipped


def check_zeno_and_next(run, rtol=1e-12):
    cp = run["meta"]["ctrl_params"]
    c = ControllerConstants(cp)
    idx = event_indices(run)
    t, x, y, yhat = run["t"], run["x"], run["y"], run["yhat"]
    for j, i in enumerate(idx):
        want = c.zeno_bound(float(np.linalg.norm(x[i])))
        assert math.isclose(run["event_zeno"][j], want, rel_tol=rtol), (t[i], run["event_zeno"][j], want)
        if c.mode == "intermittent":
            nxt = t[i] + max(c.theta * abs(yhat[i]) / c.c_k(y[i]), c.tauMin)
        elif c.mode == "periodic":
            nxt = t[i] + max(c.samplePeriod, c.tauMin)
        else:
            nxt = t[i] + c.tauMin
        if i < run["meta"]["N"]:
            assert math.isclose(run["nextEventTime"][i], nxt, rel_tol=1e-12, abs_tol=1e-12), \
                (t[i], run["nextEventTime"][i], nxt)
        if j > 0:
            assert math.isclose(run["interEventTime"][i], t[i] - t[idx[j - 1]], rel_tol=1e-9, abs_tol=1e-12)


def check_all(run):
    check_initialization(run)
    check_event_bookkeeping(run)
    check_held_law(run)
    skipped = check_trigger_rule(run)
    check_zeno_and_next(run)
    return skipped


# ---------------------------------------------------------------------------------------------
# FMU-vs-reference tolerances, derived from the error sources (not fitted):
#  * x, y: both sides step the plant exactly (augmented expm); only rounding accumulates:
#    measured <= 2e-14 over the 30 000 steps of V-A, bound 1e-11 * scale.
#  * u, omega: u integrates a held rate that changes only at (identical) events; rounding
#    only: measured <= 2e-14 * max|u| in V-A, bound 1e-11 * scale.
#  * yhat, e: the FMU integrates the estimator to estimatorTolerance (1e-10 local, in units
#    of y); local errors add up over the estimator's time constant 1/(beta + CB rho/eps)
#    (about 320 steps in V-A): measured 6.9e-9 (an earlier build: 1.6e-9), bound
#    1000 * estimatorTolerance.  The run converges to the reference as estimatorTolerance
#    shrinks (test_fmu_estimator.py).
#  * dhat = beta e/CB + nu(e): amplifies e errors by at most beta/|CB| + rho/eps.
#  * shat = sx x + CB (u + dhat): |CB| * tol(dhat) + the u part.
def tolerances(run) -> dict:
    cp = run["meta"]["ctrl_params"]
    c = ControllerConstants(cp)
    tol_e = 1000.0 * float(cp["estimatorTolerance"])
    tol_dhat = (abs(c.beta / c.CB) + c.rho / c.eps) * tol_e
    su = float(np.abs(run["u"]).max())
    return {
        "x": 1e-11 * max(1.0, float(np.abs(run["x"]).max())),
        "y": 1e-11 * max(1.0, float(np.abs(run["y"]).max())),
        "u": 1e-11 * max(1.0, su),
        "omega": 1e-11 * max(1.0, float(np.abs(run["omega"]).max())),
        "yhat": tol_e, "e": tol_e,
        "dhat": tol_dhat,
        "shat": abs(c.CB) * tol_dhat + 1e-11 * abs(c.CB) * max(1.0, su),
    }


def sensitivity_tolerances(ref, perturbed, factor=10.0) -> dict:
    """tolerances(ref) widened to `factor` x the difference between the reference and the
    reference with a persistent one-ulp perturbation of every plant step (a lightly damped
    loop such as V-B amplifies rounding; the FMU cannot be asked to beat that)."""
    tol = tolerances(ref)
    for k in tol:
        d = np.abs(np.asarray(ref[k]) - np.asarray(perturbed[k])).max()
        tol[k] = max(tol[k], factor * float(d))
    return tol


def compare(ref, fmu, tol=None, names=("x", "y", "u", "omega", "yhat", "e", "dhat", "shat")):
    """list of human-readable violations (empty when the runs agree)."""
    tol = tol or tolerances(ref)
    bad = []
    for k in names:
        d = np.abs(np.asarray(fmu[k]) - np.asarray(ref[k]))
        if d.ndim > 1:
            d = d.max(axis=1)
        over = np.flatnonzero(d > tol[k])
        if over.size:
            i = over[0]
            bad.append(f"{k}: first |fmu-ref| > {tol[k]:.3g} at t={ref['t'][i]:.4f} "
                       f"(fmu {np.asarray(fmu[k])[i]!r}, ref {np.asarray(ref[k])[i]!r}); max {d.max():.3g} "
                       f"at t={ref['t'][int(np.argmax(d))]:.4f}")
    return bad


def event_mismatch(ref, fmu):
    """None when both runs have the same event times (to 1e-6 h), else a description."""
    er, ef = np.asarray(ref["event_times"]), np.asarray(fmu["event_times"])
    h = ref["meta"]["h"]
    m = min(er.size, ef.size)
    diff = np.flatnonzero(np.abs(er[:m] - ef[:m]) > 1e-6 * h)
    if er.size == ef.size and diff.size == 0:
        return None
    j = int(diff[0]) if diff.size else m
    return (f"event counts ref {er.size} fmu {ef.size}; first differing event #{j + 1}: "
            f"ref t={er[j] if j < er.size else None} fmu t={ef[j] if j < ef.size else None}")


def rule_margin(run, i):
    """distance of the trigger quantity from its threshold at check i (in the rule's units)."""
    c = ControllerConstants(run["meta"]["ctrl_params"])
    idx = np.asarray(run["event_index"])
    k = int(idx[idx < i].max())
    t, y, yhat = run["t"], run["y"], run["yhat"]
    if c.mode == "outputSampling":
        return abs(c.g * abs(y[i] - y[k]) - c.gamma)
    if c.mode == "estimateSampling":
        return abs(c.g * abs(y[i] - yhat[k]) - c.gamma)
    if c.mode == "intermittent":
        return abs(t[i] - (t[k] + max(c.theta * abs(yhat[k]) / c.c_k(y[k]), c.tauMin)))
    return abs((t[i] - t[k]) - c.samplePeriod)
