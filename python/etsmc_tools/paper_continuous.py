"""The main job's continuous-monitoring part (called by :mod:`etsmc_tools.paper`).

* Table I's Model Exchange columns: both FMUs in Model Exchange through the native runner
  :mod:`etsmc_tools.native_me` (or the fmpy master :mod:`etsmc_tools.me_master` where it is
  not built; CVODE, rtol 1e-10), tauMin = 1e-3, V-A and V-B, the three
  event-triggered rows (periodic sampling gives T / samplePeriod by construction).
* fig15: event instants of Model Exchange and Co-Simulation (h = 1 ms) for V-B output sampling.
* The theorem report's section on Theorem 3 under continuous monitoring: estimate sampling and
  the intermittent schedule in Model Exchange against tauMin = 1e-3, 1e-4, 1e-5, and the
  Co-Simulation counts (tauMin = 0, the old default) against h = 1e-3, 1e-4, 1e-5.

Runs go through :func:`etsmc_tools.continuous_study.run_all` (cached under OUTDIR/continuous_cache).
"""

from __future__ import annotations

import pathlib

import numpy as np

from . import continuous_study as cs
from .examples import EVENT_MODES, EXAMPLES

TABLE_RTOL = 1e-10
ZENO_RTOL = cs.ZENO_RTOL


def parts() -> dict:
    table = [{"kind": "me", "example": ex, "mode": m, "T": EXAMPLES[ex]["T"], "over": {"tauMin": 1e-3},
              "rtol": TABLE_RTOL} for ex in ("vb", "va") for m in EVENT_MODES]
    zeno = []
    for ex in ("va", "vb"):
        T = EXAMPLES[ex]["T"]
        for mode in ("estimateSampling", "intermittent"):
            zeno += [{"kind": "me", "example": ex, "mode": mode, "T": T, "over": {"tauMin": tau},
                      "rtol": ZENO_RTOL} for tau in cs.ZENO_TAUS]
            zeno += [{"kind": "cs", "example": ex, "mode": mode, "T": T, "over": {"tauMin": 0.0}, "h": h}
                     for h in cs.CS_H]
    return {"table": table, "zeno": zeno}


def available() -> bool:
    """Both FMUs in dist have a <ModelExchange> element."""
    from fmpy import read_model_description
    from .master import fmu_path
    try:
        return all(read_model_description(str(fmu_path(n))).modelExchange is not None
                   for n in ("etsmc", "lti_plant"))
    except Exception:
        return False


def run(out: pathlib.Path, jobs: int, log=print) -> dict:
    return cs.run_all(parts(), out / "continuous_cache", jobs, log)


def table_columns(results: dict) -> list[tuple[str, dict]]:
    """[(column name, {mode: count})] for Table I."""
    cols = []
    for ex in ("vb", "va"):
        counts = {}
        for s in parts()["table"]:
            if s["example"] == ex:
                counts[s["mode"]] = cs._events(results, **s)
        cols.append((f"{ex.upper()} Model Exchange (tauMin 1 ms)", counts))
    return cols


TABLE_NOTE = ["", "'Model Exchange' = both FMUs in Model Exchange, integrated together by CVODE with root",
              "finding (rtol 1e-10; the native runner etsmc_tools.native_me, or the fmpy master",
              "etsmc_tools.me_master where it is not built): the paper's continuous monitoring, events at",
              "the instant the rule holds; tauMin = 1 ms.  Periodic sampling in Model Exchange fires every",
              "samplePeriod (> 0 required), T / samplePeriod events by construction, so it is not run here",
              "(docs/results/continuous_monitoring.md checks it at 10 ms)."]


def figure(results: dict, cs_run: dict, out: pathlib.Path) -> str:
    """fig15: V-B output sampling, event instants in Model Exchange and in Co-Simulation
    (``cs_run``: the main job's semantics section 4 master run, h = 1 ms)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    me = cs._get(results, kind="me", example="vb", mode="outputSampling", T=EXAMPLES["vb"]["T"],
                 over={"tauMin": 1e-3}, rtol=TABLE_RTOL)
    a = np.asarray(me["event_times"])
    b = np.asarray(cs_run["event_times"])
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), dpi=120)
    ax[0].semilogy(a[1:], np.diff(a), ".", ms=2.5, label=f"Model Exchange ({a.size} events)")
    ax[0].semilogy(b[1:], np.diff(b), ".", ms=2.5, alpha=0.6, label=f"Co-Simulation h = 1 ms ({b.size} events)")
    ax[0].set_xlabel("event instant t_k [s]")
    ax[0].set_ylabel("T_k = t_k - t_k-1 [s]")
    ax[0].set_title("V-B output sampling, tauMin = 1 ms: inter-event times")
    ax[0].legend(fontsize=8)
    w0, w1 = 20.0, 20.25
    t, y = cs_run["t"], cs_run["y"]
    m = (t >= w0) & (t <= w1)
    ax[1].plot(t[m], y[m], "k-", lw=0.8, label="y (Co-Simulation, h = 1 ms)")
    lo, hi = float(y[m].min()), float(y[m].max())
    for arr, col, lbl, frac in ((a, "tab:blue", "Model Exchange event", (0.5, 1.0)),
                                (b, "tab:orange", "Co-Simulation event", (0.0, 0.5))):
        sel = arr[(arr >= w0) & (arr <= w1)]
        ax[1].vlines(sel, lo + (hi - lo) * frac[0], lo + (hi - lo) * frac[1], colors=col, lw=0.8, label=lbl)
    ax[1].set_xlim(w0, w1)
    ax[1].set_xlabel("time t [s]")
    ax[1].set_ylabel("y")
    ax[1].set_title(f"event instants in [{w0:g}, {w1:g}] s (Co-Simulation: on the 1 ms grid)")
    ax[1].legend(fontsize=8, loc="best")
    fig.tight_layout()
    name = "fig15_vb_me_vs_cs_event_instants.png"
    fig.savefig(out / name)
    plt.close(fig)
    return name


def theorem_section(results: dict) -> list[str]:
    lines = ["", "## Theorem 3 under continuous monitoring (Model Exchange)", "",
             "Theorem 3 claims T_k >= Tzeno_k > 0 for trigger (14) monitored continuously. In Model Exchange",
             "the rule is monitored at every instant (events located by CVODE's root finding) with the dwell",
             f"tauMin (rtol {ZENO_RTOL:g}); Co-Simulation monitors at the communication points, here with",
             "tauMin = 0 (the old default), so only h separates events. 'at dwell end' = events that fired",
             "the moment the dwell ended (T_k = tauMin); 'g|e_k| > gamma' = events after which",
             "f = g |y - yhat_k| - gamma is already positive (the rule holds again at once).", "",
             "| example | mode | ME tauMin 1e-3 | ME tauMin 1e-4 | ME tauMin 1e-5 | CS h 1e-3 | CS h 1e-4 | CS h 1e-5 |",
             "|---|---|---|---|---|---|---|---|"]
    for ex in ("va", "vb"):
        for mode in ("estimateSampling", "intermittent"):
            cells = []
            for s in parts()["zeno"]:
                if s["example"] != ex or s["mode"] != mode:
                    continue
                r = cs._get(results, **s)
                if r is None:
                    cells.append("-")
                    continue
                r = r["summary"]
                if s["kind"] == "cs":
                    cells.append(str(r["events"]))
                elif mode == "estimateSampling":
                    cells.append(f"{r['events']} (at dwell end {r.get('at_dwell_end', 0)}, "
                                 f"g\\|e_k\\| > gamma {r.get('hot_after_event', 0)})")
                else:
                    cells.append(f"{r['events']} (min T_k {r.get('min_T', 0):.2g} s, "
                                 f"min \\|yhat_k\\| {r.get('min_abs_yhat_k', 0):.2g})")
            lines.append(f"| {cs.EX[ex]} | {mode} | " + " | ".join(cells) + " |")
    lines += ["", "Where and why the counts do not converge:", "",
              "* estimate sampling: right after an event f(t_k+) = g |e(t_k)| - gamma, and nothing keeps",
              "  |e(t_k)| below gamma / g (Theorem 1 bounds |e| by n1, larger than gamma / g in V-A). Then the",
              "  rule holds again at once, so the next event comes when the dwell ends: the count grows as",
              "  tauMin shrinks, and in Co-Simulation with tauMin = 0 as h shrinks (bursts one step apart).",
              "  The proof of Theorem 3 assumes e(t_k) = 0 after an event, which the estimator does not give.",
              "* intermittent: the interval theta |yhat_k| / c_k goes to 0 as yhat_k crosses 0, so the",
              "  schedule accumulates there and only tauMin (or h) stops it (V-B). In V-A yhat_k stays away",
              "  from 0 at the events (T_k >= 4.7 ms, the same count at every tauMin); its Co-Simulation",
              "  counts converge slowly only because every event waits for the next grid point.",
              "* output sampling: f(t_k+) = -gamma, so no dwell is needed (its counts converge, section 1",
              "  of docs/results/continuous_monitoring.md)."]
    return lines
