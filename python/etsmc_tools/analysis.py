"""Checks of the paper's Theorems 1-3 on a run (reference or FMU, same arrays).

Theorem 1: |e| < n1 = epsilon d0 / (rho - d0) for t > T1; d0 is the bound of Assumption 2,
           sup |d(t)| (the applied disturbance's amplitude + |offset|: 0.5 in V-A, 0.8 in V-B).
           The proof's second part: |e'| = |CB (d - dhat)| < n2 = d1 (n1 + eps)^2 / (rho eps),
           d1 = sup |d'| = amplitude * frequency.
Theorem 2: |s| < gamma / ||A|| ultimately (we check shat, the controller's estimate, and the
           true s = sx x + CB (u + d) that only a simulation can see).
Theorem 3: T_k = t_k+1 - t_k >= Tzeno_k (the zenoBound output at t_k), stated for trigger (14).

Every check is done on the communication grid (the only place a co-simulation defines e, s).
"""

from __future__ import annotations

import math

import numpy as np


def _last_violation(t, ok):
    """time of the last sample where ok is False (None if never violated)."""
    bad = np.flatnonzero(~ok)
    return None if bad.size == 0 else float(t[bad[-1]])


def _tail(t, frac):
    return t >= t[0] + (t[-1] - t[0]) * (1.0 - frac)


def disturbance_bounds(run) -> tuple[float, float]:
    p = run["meta"]["plant_params"]
    d0 = abs(float(p.get("dAmplitude", 0.0))) + abs(float(p.get("dOffset", 0.0)))
    d1 = abs(float(p.get("dAmplitude", 0.0)) * float(p.get("dFrequency", 0.0)))
    return d0, d1


def theorem1(run) -> dict:
    cp = run["meta"]["ctrl_params"]
    eps, rho = float(cp["epsilon"]), float(cp["rho"])
    d0, d1 = disturbance_bounds(run)
    t, e = run["t"], np.abs(run["e"])
    n1 = eps * d0 / (rho - d0) if rho > d0 else math.inf
    n2 = d1 * (n1 + eps) ** 2 / (rho * eps)
    ok = e < n1
    T1 = _last_violation(t, ok)
    tail = _tail(t, 0.5)
    CB = run["meta"]["constants"]["CB"]
    dd = np.abs(run["d"] - run["dhat"])
    ok2 = np.abs(CB) * dd < n2
    return {
        "d0": d0, "d1": d1, "n1": n1, "n2": n2, "n2_over_CB": n2 / abs(CB),
        "max_abs_e": float(e.max()), "max_abs_e_last_half": float(e[tail].max()),
        "ratio_last_half": float(e[tail].max() / n1),
        "fraction_below_n1": float(ok.mean()),
        "fraction_below_n1_last_half": float(ok[tail].mean()),
        "T1": T1, "holds_at_end": T1 is None or T1 < t[-1],
        "holds_from_start": T1 is None,
        "max_abs_d_minus_dhat_last_half": float(dd[tail].max()),
        "T2": _last_violation(t, ok2),
        "fraction_de_below_n2_last_half": float(ok2[tail].mean()),
    }


def hypotheses(run) -> dict:
    """The theorems' hypotheses for this run: rho > d0 (Theorem 1) and
    K > sup|Delta p| + gamma (Theorem 2, Delta p = (CAB + lambda CB) d + CB d'), plus the
    small-signal bandwidth of the estimator: for |e| << eps, d -> dhat is a / (s + a),
    a = beta + CB rho / eps."""
    cp, pp = run["meta"]["ctrl_params"], run["meta"]["plant_params"]
    A = np.asarray(cp["A"], float)
    B = np.asarray(cp["B"], float).reshape(-1)
    C = np.asarray(cp["C"], float).reshape(-1)
    lam, K, gamma = float(cp["lambda"]), float(cp["K"]), float(cp["gamma"])
    rho, eps, beta = float(cp["rho"]), float(cp["epsilon"]), float(cp["beta"])
    CB = float(C @ B)
    CAB = float(C @ A @ B)
    t = run["t"]
    a_, w, ph = (float(pp.get(k, 0.0)) for k in ("dAmplitude", "dFrequency", "dPhase"))
    dd = a_ * w * np.cos(w * t + ph)
    dp = (CAB + lam * CB) * run["d"] + CB * dd
    d0, _ = disturbance_bounds(run)
    a = beta + CB * rho / eps
    H = a / complex(a, w) if w > 0 else 1.0
    return {"rho": rho, "d0": d0, "rho_gt_d0": rho > d0,
            "K": K, "sup_dp": float(np.abs(dp).max()), "K_needed": float(np.abs(dp).max()) + gamma,
            "K_ok": K > float(np.abs(dp).max()) + gamma,
            "estimator_bandwidth": a, "d_frequency": w, "gain_at_w": abs(H),
            "phase_at_w_deg": float(np.degrees(np.angle(H)))}


def theorem2(run, windows=None) -> dict:
    band = float(run["meta"]["constants"]["sBand"])
    t = run["t"]
    out = {"band": band}
    for name in ("shat", "s"):
        a = np.abs(run[name])
        ok = a < band
        first = np.flatnonzero(ok)
        T_first = float(t[first[0]]) if first.size else None
        after = t >= (T_first if T_first is not None else t[-1] + 1)
        out[name] = {
            "T_first": T_first,                  # first sample inside the band
            "fraction_inside_after_first": float(ok[after].mean()) if after.any() else 0.0,
            "T_enter": _last_violation(t, ok),   # inside for every later sample
            "max_abs": float(a.max()),
            "max_abs_last_10pct": float(a[_tail(t, 0.1)].max()),
            "fraction_inside": float(ok.mean()),
            "fraction_inside_last_10pct": float(ok[_tail(t, 0.1)].mean()),
        }
        if windows:
            out[name]["windows"] = {}
            for (a0, a1) in windows:
                m = (t >= a0) & (t <= a1)
                out[name]["windows"][f"[{a0:g}, {a1:g}] s"] = {
                    "max_abs": float(a[m].max()), "fraction_inside": float(ok[m].mean())}
    return out


def theorem3(run) -> dict:
    et = np.asarray(run["event_times"])
    ez = np.asarray(run["event_zeno"])
    h = float(run["meta"]["h"])
    if et.size < 2:
        return {"events": int(et.size), "violations": 0}
    Tk = np.diff(et)
    Zk = ez[:-1]
    bad = Tk < Zk * (1 - 1e-12) - 1e-6 * h
    ratio = Tk / Zk
    i = int(np.argmin(ratio))
    out = {
        "events": int(et.size), "intervals": int(Tk.size), "violations": int(bad.sum()),
        "fraction_violated": float(bad.mean()),
        "min_T": float(Tk.min()), "max_T": float(Tk.max()), "median_T": float(np.median(Tk)),
        "min_zeno": float(Zk.min()), "max_zeno": float(Zk.max()),
        "worst_ratio": float(ratio[i]), "worst_at_t": float(et[i]),
        "worst_T": float(Tk[i]), "worst_zeno": float(Zk[i]),
        "first_violation_t": float(et[np.flatnonzero(bad)[0]]) if bad.any() else None,
        "zeno_above_h": int((Zk > h).sum()),
    }
    return out


def fmt_t(v):
    return "never" if v is None else f"{v:.3f} s"
