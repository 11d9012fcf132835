"""Pareto fronts, the PNG of events against integral of y^2, and the printed summary."""

from __future__ import annotations

import math

import numpy as np

MODE_ORDER = ["periodic", "outputSampling", "estimateSampling", "intermittent"]


def _f(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def pareto_mask(x, y) -> np.ndarray:
    """True for the points no other point beats in both x and y (both minimised)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    order = np.lexsort((y, x))
    mask = np.zeros(x.size, bool)
    best = math.inf
    for i in order:
        if y[i] < best:
            mask[i] = True
            best = y[i]
    return mask


def mode_of(row, default_mode: str) -> str:
    """The row's trigger mode, with its coupling where the study sweeps the coupling."""
    mode = row.get("controller.trigger") or default_mode
    return f"{mode} ({row['coupling']})" if row.get("coupling") else mode


def groups(rows, default_mode):
    out = {}
    for r in rows:
        if r["status"] != "ok":
            continue
        ev, iy = _f(r.get("events")), _f(r.get("iy2"))
        if not (math.isfinite(ev) and math.isfinite(iy)):
            continue
        out.setdefault(mode_of(r, default_mode), []).append(r)
    def order(label):
        mode = label.split(" ")[0]
        return (MODE_ORDER.index(mode) if mode in MODE_ORDER else 99, label)

    return dict(sorted(out.items(), key=lambda kv: order(kv[0])))


def knee(rows):
    """The Pareto point closest to the utopia corner, in log10 coordinates scaled to [0, 1]."""
    ev = np.log10([_f(r["events"]) for r in rows])
    iy = np.log10([max(_f(r["iy2"]), 1e-300) for r in rows])
    def scale(v):
        span = v.max() - v.min()
        return (v - v.min()) / span if span > 0 else np.zeros_like(v)
    d = np.hypot(scale(ev), scale(iy))
    return rows[int(np.argmin(d))]


def pareto_png(rows, path, title: str, default_mode: str = "estimateSampling") -> bool:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = groups(rows, default_mode)
    if not g:
        return False
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=120)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (mode, rs) in enumerate(g.items()):
        c = colors[k % len(colors)]
        ev = np.array([_f(r["events"]) for r in rs])
        iy = np.array([_f(r["iy2"]) for r in rs])
        m = pareto_mask(ev, iy)
        ax.scatter(ev[~m], iy[~m], s=10, color=c, alpha=0.35, lw=0)
        o = np.argsort(ev[m])
        ax.step(ev[m][o], iy[m][o], where="post", color=c, lw=1.2)
        ax.scatter(ev[m], iy[m], s=34, color=c, edgecolor="k", lw=0.6, zorder=3,
                   label=f"{mode} ({len(rs)} pts, {int(m.sum())} on front)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("events (controller updates) over the horizon")
    ax.set_ylabel(r"$\int y^2\,dt$")
    ax.set_title(title + "\nPareto front per trigger mode (outlined, stepped line); lower left is better",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True


def summary_lines(rows, study_ids, swept, default_mode, wall_s=None, submitted=None) -> list[str]:
    rows = [r for r in rows if r["id"] in study_ids]
    ok = [r for r in rows if r["status"] == "ok"]
    bad = [r for r in rows if r["status"] != "ok"]
    lines = [f"points: {len(study_ids)} in study, {len(ok)} ok, {len(bad)} failed, "
             f"{len(study_ids) - len(rows)} not run"]
    if wall_s is not None:
        now = [r for r in rows if r["id"] in (submitted or ())]
        pw = sum(_f(r["wall"]) for r in now)
        pc = sum(_f(r.get("cpu", "nan")) for r in now)
        lines.append(f"wall time: {wall_s:.1f} s for {len(now)} points run now "
                     f"(sum of per-point wall {pw:.1f} s, of per-point CPU {pc:.1f} s)")
    show = [k for k in swept if k not in ("controller.trigger", "coupling")]
    for mode, rs in groups(ok, default_mode).items():
        ev = np.array([_f(r["events"]) for r in rs])
        iy = np.array([_f(r["iy2"]) for r in rs])
        m = pareto_mask(ev, iy)
        front = [r for r, keep in zip(rs, m) if keep]
        b = knee(front)
        par = ", ".join(f"{k.split('.', 1)[-1]}={b[k]}" for k in show)
        lines.append(f"best {mode:16s}: events={int(_f(b['events'])):6d} iy2={_f(b['iy2']):.4g}"
                     f"  ({par})  [knee of a {len(front)}-point front; fewest events "
                     f"{int(ev.min())}, lowest iy2 {iy.min():.4g}]")
    errs = {}
    for r in bad:
        errs.setdefault(r["error"][:160], 0)
        errs[r["error"][:160]] += 1
    for msg, n in sorted(errs.items(), key=lambda kv: -kv[1])[:3]:
        lines.append(f"failed x{n}: {msg}")
    return lines
