"""The native Model Exchange loop (etsmc_tools.native_me) against the fmpy reference
(etsmc_tools.me_master): wall time per run and the ratio, over the main job's Model Exchange
runs (Table I: V-A and V-B, the three event-triggered modes, rtol 1e-10, tauMin 1 ms) and the
event-time comparison settings of the study (rtol 1e-14, atol 1e-18, largest step 1 ms; all of
V-B, the first 2 s of V-A, all four modes).  Each native run is the best of --repeat; each
fmpy run is made once (its wall time is long enough to be stable); event counts must agree.

Usage: bench/python/native_me_vs_fmpy.py DIST [--repeat 3] [--quick]
(needs the native module, python/etsmc_cosim.abi3.so: scripts/build-cosim)."""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from etsmc_tools import me_master, native_me  # noqa: E402
from etsmc_tools.examples import EVENT_MODES, ALL_MODES  # noqa: E402


def machine() -> str:
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), "?")
    load = open("/proc/loadavg").read().split()[:3]
    return f"{cpu}, {os.cpu_count()} cores, load average {' '.join(load)} (1/5/15 min)"


def timed(f, repeat):
    best, r = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = f()
        best = min(best, time.perf_counter() - t0)
    return best, r


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dist", type=pathlib.Path)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="only the Table I runs of V-A")
    a = ap.parse_args()
    ctrl, plant = a.dist / "etsmc.fmu", a.dist / "lti_plant.fmu"
    print(f"machine: {machine()}")
    table = [("table", ex, m, None, {"rtol": 1e-10}, {"tauMin": 1e-3})
             for ex in (("va",) if a.quick else ("vb", "va")) for m in EVENT_MODES]
    cmp_kw = {"rtol": 1e-14, "atol": 1e-18, "max_step": 1e-3}
    compare = [] if a.quick else [
        ("event times", ex, m, T, cmp_kw, {"tauMin": 1e-3, **({"samplePeriod": 1e-2} if m == "periodic" else {})})
        for ex, T in (("vb", None), ("va", 2.0)) for m in ALL_MODES]
    print(f"{'settings':12s} {'run':22s} {'events':>7s} {'native s':>9s} {'fmpy s':>8s} {'ratio':>6s}")
    tn = tf = 0.0
    ratios = []
    for label, ex, mode, T, kw, over in table + compare:
        def args():
            return dict(T=T, overrides=over, ctrl_path=ctrl, plant_path=plant, **kw)
        n_s, rn = timed(lambda: native_me.run_me(ex, mode, **args()), a.repeat)
        t0 = time.perf_counter()
        rf = me_master.run_me(ex, mode, **args())
        f_s = time.perf_counter() - t0
        ev_n, ev_f = rn["event_times"].size, rf["event_times"].size
        if ev_n != ev_f:
            print(f"event counts differ: native {ev_n}, fmpy {ev_f}", file=sys.stderr)
            return 1
        tn, tf = tn + n_s, tf + f_s
        ratios.append(f_s / n_s)
        print(f"{label:12s} {ex + ' ' + mode:22s} {ev_n:7d} {n_s:9.3f} {f_s:8.2f} {f_s / n_s:5.1f}x", flush=True)
    print(f"total: native {tn:.2f} s, fmpy {tf:.1f} s: {tf / tn:.1f}x over all runs "
          f"(per run {min(ratios):.1f}x to {max(ratios):.1f}x; goal >= 20x)")
    print(f"machine at the end: {machine()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
