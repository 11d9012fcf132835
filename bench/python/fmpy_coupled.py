"""fmpy-coupled Section V-A run: how much of the wall time is spent in our FMUs.

Usage: python fmpy_coupled.py DIR [--T 30] [--h 1e-3] [--native-ns NS]

Couples DIR/etsmc.fmu and DIR/lti_plant.fmu with fmpy's FMU2Slave through the semantics
section 4 master of etsmc_tools.coupling (Gauss-Seidel, controller first, u ramp through
fmi2SetRealInputDerivatives), defaults = Section V-A, 30 s at 1 ms. Runs it twice:

1. plain: wall time of the stepping loop (what a user sees);
2. instrumented: every ctypes FMI function of both slaves wrapped with time.perf_counter
   accumulators, so "inside" = ctypes argument conversion + the C call + our Rust code.
   The wrapper's own cost (two perf_counter calls and a Python call) is calibrated on a
   no-op and subtracted.

With --native-ns (ns per closed-loop step measured natively by `closed-loop`), also prints the
fraction of the plain wall time that our FMUs' native code accounts for (native ns x steps /
wall): the lower bound, without ctypes marshalling.
"""

from __future__ import annotations

import argparse
import ctypes
import pathlib
import shutil
import sys
import tempfile
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Integer, fmi2ValueReference

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))
from etsmc_tools.coupling import Coupling  # noqa: E402


class Acc:
    def __init__(self):
        self.t = 0.0
        self.calls = 0


def timed(f, acc: Acc):
    """``f`` with its time and calls added to ``acc``."""
    pc = time.perf_counter

    def w(*args):
        t0 = pc()
        r = f(*args)
        acc.t += pc() - t0
        acc.calls += 1
        return r
    return w


def wrap_functions(slave: FMU2Slave, acc: Acc):
    """Replace the slave's ctypes functions with timed wrappers (fmpy's _call uses them)."""
    for name, f in list(slave._functions.items()):
        w = timed(f, acc)
        w.restype = f.restype
        w.argtypes = f.argtypes
        w.argnames = getattr(f, "argnames", None)
        slave._functions[name] = w


def wrapper_overhead(n=200_000) -> float:
    """Seconds a timed wrapper adds per call, measured around a trivial C function."""
    acc = Acc()
    pc = time.perf_counter
    libc = ctypes.CDLL(None)
    f = libc.abs
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_int]

    w = timed(f, acc)
    t0 = pc()
    for _ in range(n):
        f(1)
    bare = pc() - t0
    t0 = pc()
    for _ in range(n):
        w(1)
    wrapped = pc() - t0
    # inside-time the wrapper books for a call whose real C+ctypes cost is ~ bare/n
    return max(acc.t / n - bare / n, 0.0), (wrapped - bare) / n


def open_slave(path, name):
    md = read_model_description(path)
    unzip = extract(path, unzipdir=tempfile.mkdtemp(prefix=f"bench_{name}_"))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return s, vr, unzip


LOOP_FUNCTIONS = ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep", "fmi2SetRealInputDerivatives")


def nullify(slave: FMU2Slave, null_lib: str):
    """Point the loop's FMI functions at no-op C functions with the same ctypes signature."""
    lib = ctypes.CDLL(null_lib)
    for name in LOOP_FUNCTIONS:
        f = slave._functions[name]
        g = getattr(lib, name)
        g.argtypes, g.restype = f.argtypes, f.restype
        g.argnames = getattr(f, "argnames", None)
        slave._functions[name] = g


def run(d, T, h, mode: str, null_lib: str | None = None):
    ctrl, cvr, cu = open_slave(f"{d}/etsmc.fmu", "controller")
    plant, pvr, pu = open_slave(f"{d}/lti_plant.fmu", "plant")
    acc = Acc()
    instrument = mode == "instrumented"
    if instrument:
        wrap_functions(ctrl, acc)
        wrap_functions(plant, acc)
    n = sum(1 for k in cvr if k.startswith("x["))
    VR = fmi2ValueReference
    loop = Coupling(ctrl, cvr, plant, pvr, n, coupling="derivative")
    N = int(round(T / h))
    stop = N * h
    plant.setupExperiment(startTime=0.0, stopTime=stop)
    plant.enterInitializationMode()
    plant.exitInitializationMode()
    ctrl.setupExperiment(startTime=0.0, stopTime=stop)
    ctrl.enterInitializationMode()
    loop.read_plant()
    loop.feed()
    ctrl.exitInitializationMode()
    acc.t, acc.calls = 0.0, 0
    if mode == "null":
        nullify(ctrl, null_lib)
        nullify(plant, null_lib)
    w0 = time.perf_counter()
    for i in range(N):
        loop.step(i * h, h)  # the communication grid t_i = i h (a running sum drifts past the stop time)
    wall = time.perf_counter() - w0
    ec = (fmi2Integer * 1)()
    ctrl.fmi2GetInteger(ctrl.component, (VR * 1)(cvr["eventCount"]), 1, ec)
    for s in (ctrl, plant):
        s.terminate()
        s.freeInstance()
    shutil.rmtree(cu, ignore_errors=True)
    shutil.rmtree(pu, ignore_errors=True)
    return wall, acc, N, ec[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--T", type=float, default=30.0)
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--native-ns", type=float, default=None)
    ap.add_argument("--null-lib", default=None,
                    help="libfmi2_null.so (bench/shim/fmi2_null.c): the same master over no-op FMI functions")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    runs = [run(a.dir, a.T, a.h, "plain") for _ in range(a.repeats)]
    wall = min(r[0] for r in runs)
    _, _, N, ev = runs[0]
    wall_i, acc, _, _ = run(a.dir, a.T, a.h, "instrumented")
    booked, added = wrapper_overhead()
    inside = max(acc.t - acc.calls * booked, 0.0)
    print(f"fmpy-coupled Section V-A, semantics section 4 master, T = {a.T} s, h = {a.h} ({N} steps, {ev} events)")
    print(f"  wall time (plain loop, best of {a.repeats})  {wall:.3f} s  = {wall / N * 1e6:.2f} us/step")
    print(f"  wall time (instrumented loop)   {wall_i:.3f} s; {acc.calls} FMI calls "
          f"({acc.calls / N:.0f}/step); timer cost booked inside {booked * 1e9:.0f} ns/call subtracted")
    print(f"  inside the FMU calls (ctypes + our code)  {inside:.3f} s = "
          f"{100 * inside / wall_i:.1f}% of the instrumented wall time, "
          f"{100 * inside / wall:.1f}% of the plain wall time")
    if a.null_lib:
        wall_0 = min(run(a.dir, a.T, a.h, "null", a.null_lib)[0] for _ in range(a.repeats))
        ours = max(wall - wall_0, 0.0)
        print(f"  same master over no-op FMI functions (ctypes + fmpy + Python only)  {wall_0:.3f} s")
        print(f"  => time in our two FMUs = plain - no-op = {ours:.3f} s = {100 * ours / wall:.1f}% of the wall time "
              f"({ours / N * 1e9:.0f} ns/step)")
    if a.native_ns is not None:
        native = a.native_ns * 1e-9 * N
        print(f"  our native code alone (closed-loop {a.native_ns:.0f} ns/step x {N})  {native:.3f} s = "
              f"{100 * native / wall:.1f}% of the plain wall time")


if __name__ == "__main__":
    main()
