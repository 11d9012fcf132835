"""The nonlinear-plant study of docs/nonlinear-plant.md:
``python -m etsmc_tools.pendulum_study --out docs/results``.

Builds the pendulum FMU with pythonfmu (into ``--build``), runs the ETSMC controller on it
through fmpy in Co-Simulation in the four trigger modes (each run in a child process, see
etsmc_tools.pendulum), and writes

* nonlinear_pendulum.png: y(t) of the nominal case in every mode with the stated band, and
  the largest |y| of the last second against an unmodelled Coulomb friction and against the
  initial angle, which show where the controller stops coping;
* nonlinear_pendulum.md: the same as tables, with the event counts, the command and the
  machine.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import os
import pathlib
import platform
import sys
import time

from . import pendulum
from .examples import ALL_MODES

ROOT = pathlib.Path(__file__).resolve().parents[2]
T, H = 10.0, 1e-3
NOMINAL_X0 = [1.0, 0.0]
FRICTIONS = [0.1, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0]
ANGLES = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.1]
COLORS = {"periodic": "0.45", "outputSampling": "tab:blue", "estimateSampling": "tab:orange",
          "intermittent": "tab:green"}


def machine() -> str:
    """CPU model (from /proc/cpuinfo) and the number of cores."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores"


def spec(mode, x0, plant_fmu, ctrl_fmu, plant=None, every=10) -> dict:
    return {"mode": mode, "x0": list(x0), "T": T, "h": H, "plant": plant or {},
            "plant_fmu": str(plant_fmu), "ctrl_fmu": str(ctrl_fmu), "every": every}


def run_all(specs: dict, jobs: int) -> dict:
    with cf.ThreadPoolExecutor(jobs) as pool:
        futures = {key: pool.submit(pendulum.run_in_child, s) for key, s in specs.items()}
        results = {key: f.result() for key, f in futures.items()}
    bad = {k: r["error"] for k, r in results.items() if not r["ok"]}
    if bad:
        raise RuntimeError(f"runs failed: {bad}")
    return results


def figure(res: dict, band: float, out: pathlib.Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    ax = axes[0]
    for mode in ALL_MODES:
        r = res[("nominal", mode)]
        ax.semilogy(r["t"], [max(abs(v), 1e-6) for v in r["y"]], color=COLORS[mode],
                    lw=0.9, label=f"{mode} ({r['events']} events)")
    ax.axhline(band, color="k", ls="--", lw=0.8, label=f"band |y| = {band:g}")
    ax.set(xlabel="t (s)", ylabel="|y| = |angle + 0.2 rate|",
           title=f"nominal plant, angle(0) = {NOMINAL_X0[0]:g} rad")
    ax.legend(fontsize=7)
    for ax, (kind, values, label) in zip(axes[1:], (
            ("friction", FRICTIONS, "Coulomb friction Fc of the plant (N m); the model has none"),
            ("angle", ANGLES, "initial angle from upright (rad)"))):
        for mode in ALL_MODES:
            ax.semilogy(values, [res[(kind, mode, v)]["max_abs_y_last_second"] for v in values],
                        "o-", color=COLORS[mode], ms=3, lw=0.9, label=mode)
        ax.axhline(band, color="k", ls="--", lw=0.8, label="band")
        ax.set(xlabel=label, ylabel=f"max |y| over the last second (t > {T - 1:g} s)")
        ax.legend(fontsize=7)
    limit = pendulum.friction_limit()
    axes[1].axvline(limit, color="tab:red", ls=":", lw=1.0)
    axes[1].text(limit, band * 3, f" K / ku = {limit:.2f} N m", color="tab:red", fontsize=8)
    axes[1].set_title("unmodelled friction")
    axes[2].set_title("initial angle (the actuator saturates at |u| = 30 N m)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def report(res: dict, band: float, wall: float, out: pathlib.Path) -> None:
    lines = ["# The ETSMC controller on a nonlinear pendulum (pythonfmu, Co-Simulation through fmpy)", "",
             f"Written by `python -m etsmc_tools.pendulum_study --out docs/results` "
             f"({wall:.0f} s on {machine()}); see docs/nonlinear-plant.md.", "",
             f"T = {T:g} s, h = {H:g} s, u held over each step; band |y| <= {band:g}.", "",
             f"## Nominal plant (Fc = {pendulum.PLANT['Fc']:g} N m), angle(0) = {NOMINAL_X0[0]:g} rad", "",
             "| trigger | events | entered the band for good at (s) | max abs y, last second | max abs u (N m) |",
             "|---|---|---|---|---|"]
    for mode in ALL_MODES:
        r = res[("nominal", mode)]
        settle = "never" if r["settle_time"] is None else f"{r['settle_time']:.3f}"
        lines.append(f"| {mode} | {r['events']} | {settle} | {r['max_abs_y_last_second']:.4f} "
                     f"| {r['max_abs_u']:.2f} |")
    for kind, values, head in (("friction", FRICTIONS, "Fc (N m)"),
                               ("angle", ANGLES, "angle(0) (rad)")):
        lines += ["", f"## max abs y over the last second (events) against {head}", "",
                  f"| {head} | " + " | ".join(ALL_MODES) + " |",
                  "|---" * (len(ALL_MODES) + 1) + "|"]
        for v in values:
            cells = [f"{res[(kind, m, v)]['max_abs_y_last_second']:.4f} ({res[(kind, m, v)]['events']})"
                     for m in ALL_MODES]
            lines.append(f"| {v:g} | " + " | ".join(cells) + " |")
    out.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "docs" / "results")
    ap.add_argument("--build", type=pathlib.Path, default=ROOT / "build" / "pendulum",
                    help="where pythonfmu builds the plant FMU")
    ap.add_argument("--ctrl", type=pathlib.Path, default=ROOT / "dist" / "etsmc.fmu")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args(argv)
    wall0 = time.perf_counter()
    fmu = pendulum.build_fmu(a.build)
    specs = {("nominal", m): spec(m, NOMINAL_X0, fmu, a.ctrl) for m in ALL_MODES}
    for m in ALL_MODES:
        for fc in FRICTIONS:
            specs[("friction", m, fc)] = spec(m, NOMINAL_X0, fmu, a.ctrl, {"Fc": fc}, every=1000)
        for ang in ANGLES:
            specs[("angle", m, ang)] = spec(m, [ang, 0.0], fmu, a.ctrl, every=1000)
    res = run_all(specs, a.jobs)
    band = pendulum.Y_BAND
    a.out.mkdir(parents=True, exist_ok=True)
    figure(res, band, a.out / "nonlinear_pendulum.png")
    report(res, band, time.perf_counter() - wall0, a.out / "nonlinear_pendulum.md")
    print((a.out / "nonlinear_pendulum.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
