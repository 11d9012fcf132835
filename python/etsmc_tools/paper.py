"""The paper's Section V over the FMUs: ``python -m etsmc_tools.paper --out OUTDIR``.

Runs Section V-A and V-B in the four trigger modes (periodic with samplePeriod 0 is the
baseline: an event at every 1 ms communication point) with

* the semantics section 4 reference master ('derivative': Gauss-Seidel, controller first, u ramp),
* the master that holds u over the step ('hold', what a master without input derivatives
  does), and
* the reference master that also hands the controller the plant's x', y' as input
  derivatives ('derivative+ctrl-der.', beyond semantics section 4; shows what the held inputs cost the
  estimator),

over the FMUs (``--engine native``, the compiled runner of cosim/, default when it is built;
``--engine fmu``, the fmpy masters of etsmc_tools.master).  Table I's columns of the
independent reference.py (the first two masters) come from its counts cached by content
(:mod:`etsmc_tools.reference_counts`; the test command checks them against the FMUs); where
the cache does not match the code, and with ``--run-reference``, the reference runs here
(``--jobs`` processes) and its event times are compared with the FMUs'; ``--no-reference``
leaves the columns out.  ``--check-fmpy`` also makes every native run with the fmpy master and
compares them bit for bit (native_vs_fmpy.md; the test command does this too).

Writes to OUTDIR: fig01-04 (V-A: states, shat, u, inter-event times) + fig05 (V-A d against
dhat), fig06-13 (V-B as the paper's captions) + fig14 (V-B d against dhat), table_I.md,
table_I.csv, theorems.md, summary.json.  Ends by printing Table I and OUTDIR.

Continuous monitoring (:mod:`etsmc_tools.paper_continuous`, skipped by --no-model-exchange):
Table I's Model Exchange columns, fig15 (event instants of Model Exchange and Co-Simulation,
V-B output sampling) and the theorem report's section on Theorem 3 under continuous
monitoring, through the native Model Exchange runner (:mod:`etsmc_tools.native_me`) when it
is built; its runs are cached in OUTDIR/continuous_cache.

FMI 3.0 (:mod:`etsmc_tools.paper_fmi3`, when dist/fmi3/ holds the FMI 3.0 FMUs): Table I's
columns of the FMI 3.0 pair in the held-input loop, each run compared with the FMI 2.0 pair's.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import csv
import json
import os
import pathlib
import sys
import time

import numpy as np

from . import analysis
from .examples import ALL_MODES, EXAMPLES, PAPER_TABLE_I

VARIANTS = [("derivative", False), ("hold", False), ("derivative", True)]
VARIANT_LABEL = {("derivative", False): "derivative", ("hold", False): "hold",
                 ("derivative", True): "derivative+ctrl-der."}
MODE_LABEL = {"periodic": "periodic (every 1 ms)", "outputSampling": "output sampling",
              "estimateSampling": "estimate sampling", "intermittent": "intermittent"}
TABLE_ROWS = [("periodic", "periodic baseline (samplePeriod 0: every 1 ms step)"),
              ("outputSampling", "output sampling with continuous monitoring"),
              ("estimateSampling", "output estimation sampling with continuous monitoring"),
              ("intermittent", "output estimation sampling with intermittent monitoring")]
COLORS = {"periodic": "0.55", "outputSampling": "tab:blue", "estimateSampling": "tab:orange",
          "intermittent": "tab:green"}


# ------------------------------------------------------------------------------------------
FMU_ENGINES = ("native", "fmu")


def _run(engine, example, mode, coupling, ctrl_der):
    if engine == "native":
        from . import native
        return native.run_coupled(example, mode, coupling, ctrl_derivatives=ctrl_der)
    if engine == "fmu":
        from . import master
        return master.run_coupled(example, mode, coupling, ctrl_derivatives=ctrl_der)
    from . import reference
    return reference.run_coupled(example, mode, coupling, ctrl_derivatives=ctrl_der)


def _slim(run):
    """what the report needs of a run (keeps inter-process traffic small)."""
    keep = ("t", "x", "y", "u", "d", "s", "shat", "dhat", "yhat", "e", "e_out", "dhat_out",
            "shat_out", "eventCount", "event_times", "event_zeno", "event_index")
    out = {k: run[k] for k in keep if k in run}
    meta = dict(run["meta"])
    meta.pop("ctrl_log", None)
    meta.pop("plant_log", None)
    out["meta"] = meta
    return out


def _ref_job(args):
    example, mode, coupling, ctrl_der = args
    t0 = time.perf_counter()
    r = _run("reference", example, mode, coupling, ctrl_der)
    return args, _slim(r), time.perf_counter() - t0


# ------------------------------------------------------------------------------------------
def _fig(plt, title, xlabel="time t [s]", ylabel="", nrows=1, ncols=1, sharex=True):
    fig, ax = plt.subplots(nrows, ncols, figsize=(8, 4.5), dpi=120, sharex=sharex, squeeze=False)
    fig.suptitle(title, fontsize=11)
    for a in ax[-1]:
        a.set_xlabel(xlabel)
    if ylabel:
        for a in ax[:, 0]:
            a.set_ylabel(ylabel)
    for a in ax.flat:
        a.grid(True, alpha=0.3)
    return fig, ax


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path.name


def _intervals(run):
    et = run["event_times"]
    return et[:-1], np.diff(et), run["event_zeno"][:-1]


def make_figures(runs, out: pathlib.Path, src: str) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []
    D = ("derivative", False)
    tag = f"({src}, semantics section 4 master)"

    # ---------------------------------------------------------------- V-A, Figs. 1-4 (+5)
    va = {m: runs[("va", m) + D] for m in ALL_MODES}
    band = va["estimateSampling"]["meta"]["constants"]["sBand"]
    fig, ax = _fig(plt, f"Fig. 1 (V-A): state trajectories {tag}", nrows=2)
    for m in ALL_MODES:
        lw = 0.8 if m == "periodic" else 1.1
        for j in range(2):
            ax[j, 0].plot(va[m]["t"], va[m]["x"][:, j], color=COLORS[m], lw=lw, label=MODE_LABEL[m])
    ax[0, 0].set_ylabel("x1 [-]")
    ax[1, 0].set_ylabel("x2 [-]")
    ax[0, 0].legend(fontsize=8, ncol=2)
    files.append(_save(fig, out / "fig01_va_states.png"))

    fig, ax = _fig(plt, f"Fig. 2 (V-A): estimated sliding variable shat {tag}", ncols=2, sharex=False,
                   ylabel="shat [1/s]")
    for m in ALL_MODES:
        r = va[m]
        head = r["t"] <= 1.0
        ax[0, 0].plot(r["t"][head], r["shat"][head], color=COLORS[m], lw=0.9, label=MODE_LABEL[m])
        tail = r["t"] >= 29.7
        ax[0, 1].plot(r["t"][tail], r["shat"][tail], color=COLORS[m], lw=0.9)
    for a in ax[0]:
        a.axhline(band, color="k", ls="--", lw=0.8)
        a.axhline(-band, color="k", ls="--", lw=0.8, label=f"Theorem 2 band +-gamma/||A|| = {band:.3g}")
    ax[0, 0].set_yscale("symlog", linthresh=0.1)
    ax[0, 0].set_title("reaching phase 0-1 s (symlog)", fontsize=9)
    ax[0, 1].set_title("29.7-30 s (linear)", fontsize=9)
    ax[0, 0].legend(fontsize=7, loc="lower right")
    files.append(_save(fig, out / "fig02_va_shat.png"))

    fig, ax = _fig(plt, f"Fig. 3 (V-A): control u {tag}", ylabel="u [-]")
    for m in ALL_MODES:
        ax[0, 0].plot(va[m]["t"], va[m]["u"], color=COLORS[m], lw=0.9, label=MODE_LABEL[m])
    ax[0, 0].legend(fontsize=8)
    files.append(_save(fig, out / "fig03_va_u.png"))

    fig, ax = _fig(plt, f"Fig. 4 (V-A): inter-event times T_k {tag}", xlabel="event time t_k [s]",
                   ylabel="T_k [s]")
    for m in ("outputSampling", "estimateSampling", "intermittent"):
        tk, Tk, Zk = _intervals(va[m])
        ax[0, 0].plot(tk, Tk, ".", ms=2, color=COLORS[m], label=f"{MODE_LABEL[m]} ({tk.size + 1} events)")
    tk, Tk, Zk = _intervals(va["estimateSampling"])
    ax[0, 0].plot(tk, Zk, "-", color="k", lw=0.8, label="Theorem 3 bound Tzeno_k (estimate sampling)")
    ax[0, 0].axhline(va["estimateSampling"]["meta"]["h"], color="r", ls=":", lw=0.8, label="h = 1 ms")
    ax[0, 0].set_yscale("log")
    ax[0, 0].legend(fontsize=7, loc="lower right")
    files.append(_save(fig, out / "fig04_va_intervals.png"))

    files.append(_d_dhat(plt, runs, "va", out / "fig05_va_d_dhat.png", [(0, 1.0), (29.0, 30.0)], src))

    # ---------------------------------------------------------------- V-B, Figs. 6-13 (+14)
    vb = {m: runs[("vb", m) + D] for m in ALL_MODES}
    band = vb["estimateSampling"]["meta"]["constants"]["sBand"]
    groups = [("continuous monitoring", ("outputSampling", "estimateSampling"), 6),
              ("intermittent monitoring", ("intermittent",), 10)]
    for label, modes, n0 in groups:
        shown = ("periodic",) + modes
        fig, ax = _fig(plt, f"Fig. {n0} (V-B): output y with {label} {tag}", ylabel="y = C x [m]")
        for m in shown:
            ax[0, 0].plot(vb[m]["t"], vb[m]["y"], color=COLORS[m], lw=0.9 if m != "periodic" else 0.7,
                          label=MODE_LABEL[m])
            rd = runs.get(("vb", m, "derivative", True))
            if rd is not None:
                ax[0, 0].plot(rd["t"], rd["y"], color=COLORS[m], lw=0.7, ls="--",
                              label=f"{MODE_LABEL[m]}, controller input derivatives")
        ax[0, 0].legend(fontsize=7)
        files.append(_save(fig, out / f"fig{n0:02d}_vb_output_{label.split()[0]}.png"))

        fig, ax = _fig(plt, f"Fig. {n0 + 1} (V-B): estimated sliding variable with {label} {tag}",
                       ylabel="shat [m/s]")
        for m in shown:
            ax[0, 0].plot(vb[m]["t"], vb[m]["shat"], color=COLORS[m], lw=0.7, label=MODE_LABEL[m])
        ax[0, 0].axhline(band, color="k", ls="--", lw=0.8)
        ax[0, 0].axhline(-band, color="k", ls="--", lw=0.8, label=f"+-gamma/||A|| = {band:.3g}")
        ax[0, 0].legend(fontsize=8)
        files.append(_save(fig, out / f"fig{n0 + 1:02d}_vb_shat_{label.split()[0]}.png"))

        fig, ax = _fig(plt, f"Fig. {n0 + 2} (V-B): control (force) u with {label} {tag}", ylabel="u = F [N]")
        for m in shown:
            ax[0, 0].plot(vb[m]["t"], vb[m]["u"], color=COLORS[m], lw=0.9, label=MODE_LABEL[m])
        ax[0, 0].legend(fontsize=8)
        files.append(_save(fig, out / f"fig{n0 + 2:02d}_vb_u_{label.split()[0]}.png"))

        fig, ax = _fig(plt, f"Fig. {n0 + 3} (V-B): inter-event times with {label} {tag}",
                       xlabel="event time t_k [s]", ylabel="T_k [s]")
        for m in modes:
            tk, Tk, Zk = _intervals(vb[m])
            ax[0, 0].plot(tk, Tk, ".", ms=2.5, color=COLORS[m], label=f"{MODE_LABEL[m]} ({tk.size + 1} events)")
            ax[0, 0].plot(tk, Zk, "-", lw=0.7, color=COLORS[m], alpha=0.7, label=f"Tzeno_k ({MODE_LABEL[m]})")
        ax[0, 0].axhline(vb[modes[0]]["meta"]["h"], color="r", ls=":", lw=0.8, label="h = 1 ms")
        ax[0, 0].set_yscale("log")
        ax[0, 0].legend(fontsize=7)
        files.append(_save(fig, out / f"fig{n0 + 3:02d}_vb_intervals_{label.split()[0]}.png"))

    files.append(_d_dhat(plt, runs, "vb", out / "fig14_vb_d_dhat.png", [(0, 50.0)], src))
    return files


def _d_dhat(plt, runs, ex, path, windows, src):
    """d against dhat: the paper's (8) at t_i (what the trigger sees), the FMU's dhat output (held
    inputs of the previous step) and, for comparison, with controller input derivatives."""
    m = "estimateSampling"
    r = runs[(ex, m, "derivative", False)]
    rd = runs.get((ex, m, "derivative", True))
    fig, ax = _fig(plt, f"Fig. {'5' if ex == 'va' else '14'} ({ex.upper()}): disturbance d and estimate dhat "
                        f"(estimate sampling, {src})", ncols=len(windows), sharex=False,
                   ylabel="d, dhat [same unit as u]")
    for j, (a0, a1) in enumerate(windows):
        a = ax[0, j]
        sel = (r["t"] >= a0) & (r["t"] <= a1)
        a.plot(r["t"][sel], r["d"][sel], "k", lw=1.4, label="d (applied by the plant)")
        a.plot(r["t"][sel], r["dhat"][sel], color="tab:orange", lw=0.8,
               label="dhat, eq. (8) at t_i (semantics section 4 master)")
        if "dhat_out" in r and r["meta"].get("source") == "fmu":
            a.plot(r["t"][sel], r["dhat_out"][sel], color="tab:red", lw=0.5, ls=":",
                   label="FMU output dhat (inputs of the previous step)")
        if rd is not None:
            a.plot(rd["t"][sel], rd["dhat"][sel], color="tab:green", lw=0.8,
                   label="dhat with controller input derivatives")
        a.set_xlim(a0, a1)
        if len(windows) > 1:
            a.set_title(f"{a0:g}-{a1:g} s", fontsize=9)
    lim = 3 * max(abs(r["d"]).max(), 1e-9)
    for a in ax[0]:
        a.set_ylim(-lim, lim)
    ax[0, 0].legend(fontsize=7, loc="lower left")
    return _save(fig, path)


# ------------------------------------------------------------------------------------------
def native_vs_fmpy(runs, out: pathlib.Path) -> dict:
    """Re-runs every native run with the fmpy master and compares: event times, and x, y, u
    bit for bit (largest difference in units in the last place).  Writes native_vs_fmpy.md."""
    from . import master

    def ulps(a, b):
        a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
        ia, ib = a.view(np.int64), b.view(np.int64)
        # ordered integer images of the doubles: their difference counts ulps
        ia = np.where(ia < 0, np.int64(-(2 ** 63)) - ia, ia)
        ib = np.where(ib < 0, np.int64(-(2 ** 63)) - ib, ib)
        return int(np.abs(ia - ib).max()) if a.size else 0

    res = {}
    lines = ["# Native runner against the fmpy master", "",
             "Every run of the main job, made by both masters over the same FMUs.", "",
             "| run | events native | events fmpy | same event times | max ulps x, y, u | native s | fmpy s |",
             "|---|---|---|---|---|---|---|"]
    for key, r in runs.items():
        ex, mode, cpl, cd = key
        t0 = time.perf_counter()
        f = master.run_coupled(ex, mode, cpl, ctrl_derivatives=cd)
        dt = time.perf_counter() - t0
        same_ev = bool(np.array_equal(r["event_times"], f["event_times"]))
        u = max(ulps(r[k], f[k]) for k in ("x", "y", "u"))
        name = f"{ex}/{mode}/{VARIANT_LABEL[(cpl, cd)]}"
        res[name] = {"events_native": int(r["eventCount"][-1]), "events_fmpy": int(f["eventCount"][-1]),
                     "same_event_times": same_ev, "max_ulps_xyu": u, "identical": same_ev and u == 0,
                     "wall_native": r["meta"]["wall"], "wall_fmpy": dt}
        lines.append(f"| {name} | {res[name]['events_native']} | {res[name]['events_fmpy']} | "
                     f"{'yes' if same_ev else 'NO'} | {u} | {r['meta']['wall']:.3f} | {dt:.3f} |")
    (out / "native_vs_fmpy.md").write_text("\n".join(lines) + "\n")
    return res


def table_I(runs, refs, out: pathlib.Path, extra_cols=(), extra_note=()):
    """``refs``: {run key: reference.py's event count}; ``extra_cols``: [(column name,
    {mode: count})] appended (the Model Exchange and the FMI 3.0 columns)."""
    cols = ["Table I row", "paper (V-B)"]
    keys = []
    for ex in ("vb", "va"):
        for v in VARIANTS:
            cols.append(f"{ex.upper()} FMU {VARIANT_LABEL[v]}")
            keys.append(("fmu", ex) + v)
        for v in VARIANTS[:2]:
            if refs:
                cols.append(f"{ex.upper()} reference {VARIANT_LABEL[v]}")
                keys.append(("ref", ex) + v)
    rows = []
    for mode, label in TABLE_ROWS:
        row = [label, str(PAPER_TABLE_I.get(mode, "-"))]
        for src, ex, cpl, cd in keys:
            if src == "fmu":
                r = runs.get((ex, mode, cpl, cd))
                n = None if r is None else int(r["eventCount"][-1])
            else:
                n = refs.get((ex, mode, cpl, cd))
            row.append("-" if n is None else str(n))
        for _, counts in extra_cols:
            row.append("-" if counts.get(mode) is None else str(counts[mode]))
        rows.append(row)
    cols += [name for name, _ in extra_cols]
    with open(out / "table_I.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        w.writerows(rows)
    md = ["# Table I: number of events (t0 included)", "",
          "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(r) + " |" for r in rows]
    md += ["", "Setup: V-A as in the paper (x0 = [1, 0], d = 0.5 sin(10 t), T = 30 s, h = 1 ms).",
           "V-B: the paper gives neither x0, T, h nor theta; ours: x0 = [0.1, 0], startOnSurface, T = 50 s,",
           "h = 1 ms, theta = 0.5, d = 0.8 sin(t).  The paper's counts (V-B) are printed for reference only:",
           "its setup is not fully given, so equal numbers are not expected.",
           "",
           "Couplings: 'derivative' = semantics section 4 reference master (u ramps from u(t) to u(t+h) in the plant);",
           "'hold' = u(t) held over the step (a master without input derivatives, e.g. fmpy's container);",
           "'derivative+ctrl-der.' = as 'derivative' and the controller also receives x'(t), y'(t)",
           "(fmi2SetRealInputDerivatives), so its estimator extrapolates the measurements instead of",
           "holding them.  'reference' = the independent numpy/scipy implementation (reference.py).",
           *extra_note]
    (out / "table_I.md").write_text("\n".join(md) + "\n")
    return cols, rows


def _f(v, fmt="{:.3g}"):
    if v is None:
        return "never"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return fmt.format(v)


#: Which of the theorems hold while the actuator limits hold u (semantics section 11; the
#: paper's runs above have no limits, so this part is the same for every run).
SATURATED_LINES = [
    "",
    "## While the actuator limits hold u (uMin, uMax; output saturated)",
    "",
    "The paper's runs above use no limits (uMin = -inf, uMax = +inf: the paper's law, bit for bit). "
    "With limits, while `saturated` is true the law's integration is stopped (u' = 0, conditional "
    "integration), and under output and estimate sampling reaching a limit is a triggering instant "
    "(a sample with u at the limit; docs/semantics.md section 11):",
    "",
    "* **Theorem 1** (estimator, |e| < n1): holds. Its proof involves the plant and the estimator "
    "with the input the plant receives; the estimator gets the limited u, which is that input when "
    "the actuator's limits are the controller's (looser controller limits add the difference to d).",
    "* **Theorem 2** (reaching |s| < gamma/||A||): does not hold while saturated: its Lyapunov "
    "argument needs CB u' = omega_k (13), and with u' = 0 nothing steers s. It applies again from "
    "the first event after u leaves the limit, with |s| as it is then (a sample where u reaches a "
    "limit is such an event when its rate points inward).",
    "* **Theorem 3** (T_k >= Tzeno_k, eq. (16)): holds for the events of the trigger rule; its bound "
    "on the sampled error's growth does not use u'. zenoBound is computed as without limits. A sample "
    "where u reaches a limit is not an event of the rule and can come sooner; the events do not "
    "accumulate (semantics section 11).",
    "* The intermittent schedule (17)-(19) depends on y_k and yhat_k only and is unchanged.",
]


def theorems(runs, out: pathlib.Path, src: str, extra_lines=()):
    lines = ["# The paper's Theorems 1-3 on the simulations", "",
             f"Source: the {src} runs (Section V-A: 30 s, V-B: 50 s, h = 1 ms).  All quantities are",
             "evaluated on the communication grid t_i (the only instants a co-simulation defines).",
             "e, dhat, shat are the paper's (6), (8), (9) at t_i with the inputs at t_i (what the trigger sees).",
             ""]
    res = {}
    for key, r in runs.items():
        res[key] = (analysis.theorem1(r), analysis.theorem2(r), analysis.theorem3(r))

    def name(k):
        ex, m, cpl, cd = k
        return f"{ex.upper()} {MODE_LABEL[m]}, {VARIANT_LABEL[(cpl, cd)]}"

    keys = sorted(res, key=lambda k: (k[0], VARIANTS.index(k[2:]), ALL_MODES.index(k[1])))
    hyp = {ex: analysis.hypotheses(runs[(ex, "estimateSampling", "derivative", False)])
           for ex in ("va", "vb") if (ex, "estimateSampling", "derivative", False) in runs}
    lines += ["## The theorems' hypotheses in the two examples", "",
              "| example | rho > d0 (Th. 1) | sup abs(Delta p) | K > sup abs(Delta p) + gamma (Th. 2) | "
              "estimator bandwidth a = beta + CB rho/eps | d frequency | abs(dhat/d) small-signal | phase |",
              "|---|---|---|---|---|---|---|---|"]
    for ex, hp in hyp.items():
        lines.append(f"| {ex.upper()} | {hp['rho']:.3g} > {hp['d0']:.3g}: {_f(hp['rho_gt_d0'])} | "
                     f"{hp['sup_dp']:.3g} | {hp['K']:.3g} > {hp['K_needed']:.3g}: {_f(hp['K_ok'])} | "
                     f"{hp['estimator_bandwidth']:.4g} rad/s | {hp['d_frequency']:.3g} rad/s | "
                     f"{hp['gain_at_w']:.3f} | {hp['phase_at_w_deg']:.1f} deg |")
    lines += ["", "Delta p = (CAB + lambda CB) d + CB d' is the disturbance term of s' that the law (13) "
              "does not cancel.  For |e| << eps the estimator is linear and d -> dhat is a/(s + a).", ""]
    # ---- summary
    t1_ok = [k for k in keys if res[k][0]["holds_at_end"] and res[k][0]["ratio_last_half"] < 1]
    t1_bad = [k for k in keys if k not in t1_ok]
    lines += ["## Summary", ""]
    lines.append(f"* **Theorem 1** (|e| < n1 = eps d0/(rho - d0) after a transient; d0 = sup|d| of "
                 f"Assumption 2): holds in {len(t1_ok)} of {len(keys)} runs "
                 f"({', '.join(sorted({k[0].upper() for k in t1_ok})) or '-'}); "
                 f"fails in {len(t1_bad)} ({', '.join(name(k) for k in t1_bad) or '-'}).")
    for ex in ("va", "vb"):
        k = (ex, "estimateSampling", "derivative", False)
        kd = (ex, "estimateSampling", "derivative", True)
        if k in res:
            a = res[k][0]
            s = (f"  * {ex.upper()}: n1 = {a['n1']:.3g}; max|e| over the last half = "
                 f"{a['max_abs_e_last_half']:.3g} ({a['ratio_last_half']:.2f} n1) with the semantics section 4 master")
            if kd in res:
                b = res[kd][0]
                s += (f", {b['max_abs_e_last_half']:.3g} ({b['ratio_last_half']:.2f} n1) when the controller "
                      f"also gets x', y' as input derivatives")
            s += (f"; max|d - dhat| over the last half {a['max_abs_d_minus_dhat_last_half']:.3g}"
                  + (f" ({res[kd][0]['max_abs_d_minus_dhat_last_half']:.3g} with input derivatives)" if kd in res else "")
                  + f", against sup|d| = {a['d0']:.3g}.")
            lines.append(s)
    lines.append("  * Why V-B fails: the estimator sees y held over each communication step, so e jumps by"
                 " y(t_i+1) - y(t_i) at every point.  In V-B epsilon = 1e-5 is of the order of that"
                 " jump: nu saturates and dhat is no estimate of d at all (fig14, mean dhat - d about -1)."
                 "  With the plant's x', y' as input derivatives the held-sample error disappears and the"
                 " continuous-time bound is met (numbers in the bullet above).")
    if "va" in hyp:
        hp = hyp["va"]
        lines.append(f"  * V-A meets the |e| bound, but the proof's claim that d - dhat becomes small does not"
                     f" hold there: the estimator's small-signal bandwidth a = {hp['estimator_bandwidth']:.3g} rad/s"
                     f" is below the disturbance's {hp['d_frequency']:.3g} rad/s, so dhat is d scaled by"
                     f" {hp['gain_at_w']:.2f} and delayed by {-hp['phase_at_w_deg']:.0f} deg (fig05); the proof's"
                     f" bound n2/|CB| exceeds sup|d| (vacuous).")
    t2_in = [k for k in keys if res[k][1]["shat"]["fraction_inside_last_10pct"] == 1.0]
    lines.append(f"* **Theorem 2** (ultimately |s| < gamma/||A||): |shat| stays inside the band over the "
                 f"last 10 % of the horizon in {len(t2_in)} of {len(keys)} runs "
                 f"({', '.join(name(k) for k in t2_in) or '-'}).  Where it fails, |shat| keeps "
                 "returning to the band but leaves it between events: the rate held at t_k "
                 "(omega_k, with K sgn(shat(t_k))) acts for the whole inter-event time, so s moves by "
                 "about |s'| T_k, while the proof's band only accounts for the jump |(CA + lambda C) e| "
                 "at the event (numbers below).")
    if "vb" in hyp:
        hp = hyp["vb"]
        ends = []
        for m in ("outputSampling", "estimateSampling", "intermittent"):
            for v in VARIANTS:
                r = runs.get(("vb", m) + v)
                if r is not None:
                    ends.append(f"{MODE_LABEL[m]}/{VARIANT_LABEL[v]}: {r['y'][-1]:+.3f}")
        lines.append(f"  * In V-B the hypothesis K > sup|Delta p| + gamma is violated ({hp['K']:.3g} against "
                     f"{hp['K_needed']:.3g}); y(0) = 0.1 and y(50 s) = " + ", ".join(ends) +
                     " (fig06, fig10): the continuous-monitoring modes do not regulate y in 50 s.")
    t3_bad = [k for k in keys if res[k][2].get("violations", 0) > 0 and k[1] != "periodic"]
    lines.append(f"* **Theorem 3** (T_k >= Tzeno_k, proved for rule (14)): violated in "
                 f"{len(t3_bad)} of {len([k for k in keys if k[1] != 'periodic'])} event-triggered runs "
                 f"({', '.join(name(k) for k in t3_bad) or '-'}).  On a 1 ms grid every T_k >= h, so the "
                 "bound can only fail where Tzeno_k > h, i.e. once ||x_k|| is small "
                 "(Tzeno -> ln(1 + gamma/((||A||+|lambda|) beta1))/||A|| as x_k -> 0).  "
                 "No Zeno behaviour occurs in any run (min T_k = h).")
    lines.append("")

    # ---- detail tables
    lines += ["## Theorem 1: |e| < n1 after a transient", "",
              "T1 = the last grid time with |e| >= n1 ('never': from t0 on).  n2/|CB| is the proof's bound"
              " on |d - dhat| (|e'| = |CB (d - dhat)| < n2).  e_out: the FMU's own e output (inputs of"
              " the previous step).", "",
              "| run | n1 | max abs e | max abs e, last half | / n1 | T1 | max abs(d - dhat), last half | n2/abs(CB) | max abs e_out, last half |",
              "|---|---|---|---|---|---|---|---|---|"]
    for k in keys:
        a = res[k][0]
        r = runs[k]
        half = r["t"] >= r["t"][-1] / 2
        eo = _f(float(np.abs(r["e_out"][half]).max())) if "e_out" in r else "-"
        lines.append(f"| {name(k)} | {a['n1']:.3g} | {a['max_abs_e']:.3g} | {a['max_abs_e_last_half']:.3g} | "
                     f"{a['ratio_last_half']:.2f} | {_f(a['T1'], '{:.3f} s')} | "
                     f"{a['max_abs_d_minus_dhat_last_half']:.3g} | {a['n2_over_CB']:.3g} | {eo} |")
    lines += ["", "## Theorem 2: |s| < gamma/||A|| ultimately", "",
              "First entry = first grid time inside the band; 'inside after' = fraction of the grid"
              " times after the first entry that are inside; 'stays after' = the last grid time outside"
              " the band (every later sample is inside; 'never' = still leaving it at the end).  s is the"
              " true sliding variable (only a simulation can see it).", "",
              "| run | band | shat: first entry | shat: inside after | shat: stays after | max abs shat, last 10 % | s: inside after | max abs s, last 10 % |",
              "|---|---|---|---|---|---|---|---|"]
    for k in keys:
        b = res[k][1]
        sh, s = b["shat"], b["s"]
        stays = sh["T_enter"]
        last = runs[k]["t"][-1]
        stays_txt = "t0" if stays is None else (f"{stays:.3f} s" if stays < last - 0.05 * last else "never")
        lines.append(f"| {name(k)} | {b['band']:.3g} | {_f(sh['T_first'], '{:.3f} s')} | "
                     f"{sh['fraction_inside_after_first']:.3f} | {stays_txt} | {sh['max_abs_last_10pct']:.3g} | "
                     f"{s['fraction_inside_after_first']:.3f} | {s['max_abs_last_10pct']:.3g} |")
    lines += ["", "## Theorem 3: T_k >= Tzeno_k", "",
              "T_k = t_k+1 - t_k; Tzeno_k = the zenoBound output at t_k (eq. (16) with [I-1]).", "",
              "| run | intervals | violations | first violation | worst T_k/Tzeno_k | at t_k | min T_k | max Tzeno_k | Tzeno_k > h |",
              "|---|---|---|---|---|---|---|---|---|"]
    for k in keys:
        c = res[k][2]
        if c.get("intervals", 0) == 0:
            continue
        lines.append(f"| {name(k)} | {c['intervals']} | {c['violations']} | {_f(c['first_violation_t'], '{:.3f} s')} | "
                     f"{c['worst_ratio']:.3g} | {c['worst_at_t']:.3f} s | {c['min_T']:.3g} | {c['max_zeno']:.3g} | "
                     f"{c['zeno_above_h']} |")
    lines += list(extra_lines)
    lines += SATURATED_LINES
    (out / "theorems.md").write_text("\n".join(lines) + "\n")
    return {f"{k[0]}/{k[1]}/{VARIANT_LABEL[k[2:]]}": {"theorem1": v[0], "theorem2": v[1], "theorem3": v[2]}
            for k, v in res.items()}


# ------------------------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, required=True)
    ap.add_argument("--engine", choices=["native", "fmu", "reference"], default=None,
                    help="what produces the figures (default: native if dist/*.fmu exist and the "
                         "native runner is built, else fmu, the fmpy master)")
    ap.add_argument("--no-reference", action="store_true", help="leave out the reference.py columns")
    ap.add_argument("--run-reference", action="store_true",
                    help="run reference.py here (and compare event times) instead of its cached counts")
    ap.add_argument("--check-fmpy", action="store_true",
                    help="native engine: also run every run with the fmpy master and compare (native_vs_fmpy.md)")
    ap.add_argument("--jobs", type=int, default=max(1, os.cpu_count() or 1))
    ap.add_argument("--no-model-exchange", action="store_true",
                    help="skip the continuous-monitoring runs (Model Exchange columns, fig15, Theorem 3 section)")
    a = ap.parse_args(argv)
    out = a.out
    out.mkdir(parents=True, exist_ok=True)
    engine = a.engine
    if engine is None:
        from . import master
        from . import native
        engine = "fmu" if master.fmu_path("etsmc").is_file() and master.fmu_path("lti_plant").is_file() else "reference"
        if engine == "fmu" and native.available():
            engine = "native"
        elif engine == "fmu":
            print(f"native runner not available ({native.IMPORT_ERROR}): fmpy master", flush=True)
        if engine == "reference":
            print("FMUs not found: figures from reference.py", flush=True)
    wall0 = time.perf_counter()
    jobs = [(ex, m) + v for ex in ("va", "vb") for v in VARIANTS for m in ALL_MODES]
    ref_jobs = [] if a.no_reference else [(ex, m) + v for ex in ("va", "vb") for v in VARIANTS[:2] for m in ALL_MODES]
    ref_counts = {}
    if ref_jobs and engine in FMU_ENGINES and not a.run_reference:
        from . import reference_counts
        cached = reference_counts.load()
        if cached is None:
            print("reference.py's cached counts do not match its code: running it "
                  "(python -m etsmc_tools.reference_counts --refresh updates the cache)", flush=True)
        else:
            ref_counts = {k: cached[reference_counts.run_name(*k[:3])] for k in ref_jobs}
            ref_jobs = []
    total = len(jobs) + (len(ref_jobs) if engine in FMU_ENGINES else 0)
    done = 0
    runs, refs = {}, {}

    def report(src, key, r, dt):
        nonlocal done
        done += 1
        ex, m, cpl, cd = key
        print(f"[{done:2d}/{total}] {ex.upper()} {m:16s} {VARIANT_LABEL[(cpl, cd)]:21s} {src:9s}: "
              f"{int(r['eventCount'][-1]):6d} events, {dt:6.1f} s", flush=True)

    pool = None
    futs = []
    if engine in FMU_ENGINES and ref_jobs:
        pool = cf.ProcessPoolExecutor(max_workers=a.jobs)
        # longest first
        ref_jobs.sort(key=lambda k: (k[0] != "vb",))
        futs = [pool.submit(_ref_job, k) for k in ref_jobs]
    for key in jobs:
        t0 = time.perf_counter()
        r = _slim(_run(engine, *key))
        runs[key] = r
        report(engine, key, r, time.perf_counter() - t0)
        if engine == "reference" and key[2:] in VARIANTS[:2]:
            refs[key] = r
    for fut in cf.as_completed(futs):
        key, r, dt = fut.result()
        refs[key] = r
        report("reference", key, r, dt)
    if pool:
        pool.shutdown()

    native_check = native_vs_fmpy(runs, out) if engine == "native" and a.check_fmpy else None
    src = "FMU" if engine in FMU_ENGINES else "reference.py"
    files = make_figures(runs, out, src)
    me_cols, me_lines, me_note = (), (), ()
    from . import paper_continuous as pc
    if engine in FMU_ENGINES and not a.no_model_exchange and not pc.available():
        print("the FMUs have no Model Exchange interface: no continuous-monitoring part", flush=True)
    elif engine in FMU_ENGINES and not a.no_model_exchange:
        me = pc.run(out, a.jobs)
        me_cols, me_lines, me_note = pc.table_columns(me), pc.theorem_section(me), pc.TABLE_NOTE
        files.append(pc.figure(me, runs[("vb", "outputSampling", "derivative", False)], out))
    fmi3_cols, fmi3_note, fmi3_same = (), (), None
    from . import paper_fmi3
    if engine in FMU_ENGINES and paper_fmi3.available():
        t0 = time.perf_counter()
        fmi3_cols, fmi3_note, fmi3_same = paper_fmi3.run(
            {(ex, m): runs[(ex, m, "hold", False)] for ex in ("va", "vb") for m in ALL_MODES}, a.jobs)
        print(f"FMI 3.0 held loop: {sum(fmi3_same.values())} of {len(fmi3_same)} runs equal the "
              f"FMI 2.0 'hold' runs, {time.perf_counter() - t0:.1f} s", flush=True)
    ref_table = {k: int(r["eventCount"][-1]) for k, r in refs.items()} | ref_counts
    cols, rows = table_I(runs, ref_table if not a.no_reference or engine == "reference" else {}, out,
                         [*me_cols, *fmi3_cols], [*me_note, *fmi3_note])
    summary = theorems(runs, out, src, me_lines)
    # FMU vs reference agreement (event counts and largest state deviation)
    agree = {}
    if engine in FMU_ENGINES:
        for key, r in refs.items():
            f = runs[key]
            agree["/".join(map(str, key))] = {
                "events_fmu": int(f["eventCount"][-1]), "events_ref": int(r["eventCount"][-1]),
                "same_event_times": bool(f["event_times"].size == r["event_times"].size and
                                         np.all(np.abs(f["event_times"] - r["event_times"]) <= 1e-9)),
                "max_abs_dy": float(np.abs(f["y"] - r["y"]).max()),
                "max_abs_du": float(np.abs(f["u"] - r["u"]).max()),
                "max_abs_dyhat": float(np.abs(f["yhat"] - r["yhat"]).max())}
    count_check = {"/".join(map(str, k)): {"events_fmu": int(runs[k]["eventCount"][-1]), "events_ref": n}
                   for k, n in ref_counts.items()}
    with open(out / "summary.json", "w") as fh:
        json.dump({"engine": engine, "figures": files, "table_I": {"columns": cols, "rows": rows},
                   "theorems": summary, "fmu_vs_reference": agree,
                   "fmu_vs_reference_counts": count_check,
                   "native_vs_fmpy": native_check,
                   "fmi3_hold_equals_fmi2_hold": fmi3_same,
                   "wall_s": time.perf_counter() - wall0}, fh, indent=1, default=float)
    print()
    print((out / "table_I.md").read_text())
    if agree:
        same = sum(v["same_event_times"] for v in agree.values())
        print(f"FMU vs reference.py: identical event times in {same} of {len(agree)} runs")
    if count_check:
        same = sum(v["events_fmu"] == v["events_ref"] for v in count_check.values())
        print(f"FMU vs reference.py's cached counts: equal in {same} of {len(count_check)} runs")
    if native_check:
        same = sum(v["identical"] for v in native_check.values())
        print(f"native runner vs fmpy master: the same event times and bit-identical x, y, u in "
              f"{same} of {len(native_check)} runs (native_vs_fmpy.md)")
    print(f"figures: {', '.join(files)}")
    print(f"output folder: {out.resolve()}  ({time.perf_counter() - wall0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
