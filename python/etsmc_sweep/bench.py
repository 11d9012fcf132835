"""``python -m etsmc_sweep.bench [--reps N] [--T S]``: which way of reusing the FMUs is cheaper.

Times, in one process, (a) the per-point overhead of ``fmi2Reset`` on cached instances
against (b) freeing and re-instantiating from the already extracted directories (the
extraction itself is cached per process in both cases), and (c) a whole short point with
each, plus the one-off cost of extracting and loading an FMU pair.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from fmpy import extract

from etsmc_tools import master
from etsmc_tools.examples import example_params

from . import runner


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m etsmc_sweep.bench")
    ap.add_argument("--reps", type=int, default=200)
    ap.add_argument("--T", type=float, default=1.0)
    a = ap.parse_args(argv)
    cp, pp = master.fmu_path("etsmc"), master.fmu_path("lti_plant")

    t = time.perf_counter()
    for path in (cp, pp):
        extract(str(path), unzipdir=tempfile.mkdtemp(prefix="bench_"))
    extract_s = time.perf_counter() - t
    runner.get_slaves(cp, pp)   # warm both caches

    def per_call(reuse):
        t = time.perf_counter()
        for _ in range(a.reps):
            c, p = runner.get_slaves(cp, pp, reuse)
            if reuse == "instantiate":
                runner._free(c)
                runner._free(p)
        return (time.perf_counter() - t) / a.reps

    reset_s = per_call("reset")
    inst_s = per_call("instantiate")
    ctrl, plant, _T, h = example_params("va", "intermittent")
    point = {"reset": [], "instantiate": []}
    for k in range(10):   # interleaved: the machine is shared, its load drifts
        for reuse in (("reset", "instantiate") if k % 2 else ("instantiate", "reset")):
            t = time.perf_counter()
            runner.simulate(ctrl, plant, a.T, h, "derivative", cp, pp, reuse=reuse)
            point[reuse].append(time.perf_counter() - t)
    point = {k: sorted(v)[len(v) // 2] for k, v in point.items()}   # medians
    print(f"extract both FMUs (once per worker):        {1e3 * extract_s:8.2f} ms")
    print(f"fmi2Reset of both cached instances:          {1e3 * reset_s:8.3f} ms / point")
    print(f"free + instantiate both (extracted dirs):    {1e3 * inst_s:8.3f} ms / point")
    for reuse, s in point.items():
        print(f"whole {a.T:g} s V-A point, reuse={reuse:11s}: {1e3 * s:8.2f} ms (median of 10)")
    runner.free_all()


if __name__ == "__main__":
    main()
