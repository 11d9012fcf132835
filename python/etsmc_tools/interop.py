"""The Section V-A loop through other co-simulation masters: libcosim (Open Simulation
Platform, through libcosimpy) with the shipped ``osp/OspSystemStructure.xml``, and fmpy's SSP
master (``fmpy.ssp.simulation.simulate_ssp``) with the ``dist/closed_loop.ssp`` that
``packaging`` writes.

* :func:`run_libcosim` -- libcosim's fixed-step algorithm on the OSP configuration, with the
  trigger rule chosen through the Integer parameter ``trigger``.
* :func:`run_libcosim_ssp` -- libcosim's fixed-step algorithm on the SSP archive as it is
  (libcosim applies the archive's ParameterBindings).
* :func:`run_ssp` -- ``simulate_ssp`` on the SSP archive.  fmpy's SSP master ignores the
  archive's ParameterBindings; a trigger rule is passed as its ``parameter_set`` argument.
* :func:`run_zero_start_hold` -- our hold-u master started the way fmpy's SSP master starts
  (no inputs set before initialization, every connection 0 in the first step), to show that
  this start alone explains the SSP master's event counts.

``python -m etsmc_tools.interop [--out FILE]`` compares all of them with the hold-u and the
derivative masters of :mod:`etsmc_tools.master` over the full 30 s, all four modes (the
committed copy is ``docs/results/interop.md``).
"""

from __future__ import annotations

import argparse
import pathlib
import re
import tempfile
import time

import numpy as np

from . import coupling, master
from .examples import ALL_MODES, TRIGGER_MODES, example_params

ROOT = pathlib.Path(__file__).resolve().parents[2]
OSP_DIR = ROOT / "osp"


def ssp_path() -> pathlib.Path:
    return master.dist_dir() / "closed_loop.ssp"


def _libcosim():
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)
    return CosimExecution


def _simulate(ex, T: float, mode: str | None, wall0: float) -> dict:
    """Runs a libcosim execution of the loop to time T, with the trigger rule ``mode`` set
    by ``integer_initial_value`` (None: as the configuration has it)."""
    from libcosimpy.CosimObserver import CosimObserver

    ctrl = ex.slave_index_from_instance_name("controller")
    plant = ex.slave_index_from_instance_name("plant")
    cvr = {v.name.decode(): v.reference for v in ex.slave_variables(ctrl)}
    pvr = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}
    if mode is not None and not ex.integer_initial_value(ctrl, cvr["trigger"], TRIGGER_MODES[mode]):
        raise RuntimeError(f"libcosim refused trigger = {TRIGGER_MODES[mode]}")
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    ok = ex.simulate_until(target_time=int(round(T * 1e9)))
    events, trigger = observer.last_integer_values(ctrl, [cvr["eventCount"], cvr["trigger"]])
    (y,) = observer.last_real_values(plant, [pvr["y"]])
    return {"ok": bool(ok), "eventCount": int(events), "trigger": int(trigger), "y": float(y),
            "time": ex.status().current_time * 1e-9, "wall": time.perf_counter() - wall0}


def run_libcosim(mode: str | None = "estimateSampling", T: float = 30.0, osp_dir=OSP_DIR) -> dict:
    """libcosim's fixed-step run of the OSP configuration in ``osp_dir`` to time T with the
    trigger rule ``mode`` (set with ``integer_initial_value``, overriding the configuration's
    InitialValue; None keeps it).  Returns the controller's eventCount and trigger, the
    plant's y, the end time reached (s), whether simulate_until succeeded, and the wall time."""
    wall0 = time.perf_counter()
    ex = _libcosim().from_osp_config_file(osp_path=str(osp_dir))
    return _simulate(ex, T, mode, wall0)


def run_libcosim_ssp(path=None, T: float = 30.0) -> dict:
    """libcosim's run of the SSP archive as it is: its fixed-step algorithm and step size from
    the archive's OSP annotation, and, unlike fmpy's SSP master, its ParameterBindings
    applied.  Returns what :func:`run_libcosim` does."""
    wall0 = time.perf_counter()
    ex = _libcosim().from_ssp_file(ssp_path=str(path or ssp_path()))
    return _simulate(ex, T, None, wall0)


def run_ssp(mode: str | None = None, T: float = 30.0, h: float = 1e-3, path=None) -> np.ndarray:
    """``simulate_ssp`` of the SSP archive to time T with step h.  ``mode``: the trigger rule,
    handed to fmpy as ``parameter_set`` (None: the FMU's default, estimateSampling)."""
    from fmpy.ssp.ssd import Parameter, ParameterSet
    from fmpy.ssp.simulation import simulate_ssp

    parameter_set = None
    if mode is not None:
        parameter_set = ParameterSet(name="trigger")
        parameter_set.parameters.append(
            Parameter(name="controller.trigger", type="Integer", value=TRIGGER_MODES[mode]))
    return simulate_ssp(str(path or ssp_path()), stop_time=T, step_size=h,
                        parameter_set=parameter_set)


def with_trigger_binding(out, mode: str, path=None) -> pathlib.Path:
    """Writes to ``out`` a copy of the SSP archive whose controller ParameterBinding sets
    ``trigger`` to ``mode`` instead of the default 3, and returns ``out``."""
    import zipfile

    src_path = path or ssp_path()
    with zipfile.ZipFile(src_path) as src:
        ssd = src.read("SystemStructure.ssd").decode()
    binding = re.compile(r'(<ssv:Parameter name="trigger">\s*<ssv:Integer value=")3(")')
    ssd, count = binding.subn(rf"\g<1>{TRIGGER_MODES[mode]}\g<2>", ssd)
    if count != 1:
        raise ValueError(f"{src_path}: no binding of trigger to 3")
    with zipfile.ZipFile(src_path) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = ssd.encode() if item.filename == "SystemStructure.ssd" else src.read(item)
            dst.writestr(item, data)
    return pathlib.Path(out)


def run_zero_start_hold(mode: str = "estimateSampling", T: float = 30.0, h: float = 1e-3) -> dict:
    """The hold-u loop started as fmpy's SSP master starts it: both FMUs initialized with no
    inputs set (the controller sees x = 0, y = 0 at t0) and the first step taken with every
    connection 0; afterwards the step of :class:`etsmc_tools.coupling.Coupling` with coupling
    'hold' (Jacobi and Gauss-Seidel agree here: u has no feedthrough).  Time advances as in
    simulate_ssp (t += h while t < T).  Returns the final eventCount, the number of steps and
    the last step's start time."""
    ctrl_params, plant_params, _, _ = example_params("va", mode)
    ctrl = master.Slave(master.fmu_path("etsmc"), "controller")
    plant = master.Slave(master.fmu_path("lti_plant"), "plant")
    try:
        n = len(plant_params["x0"])
        xs = ctrl.vec("x", n) + ["y"]
        for s, p in ((ctrl, ctrl_params), (plant, plant_params)):
            s.setup(0.0)
            s.set_params(p)
            s.enter_init()
            s.exit_init()
        if not 0.0 < T:
            return {"eventCount": int(ctrl.get("eventCount")), "steps": 0, "t_last": 0.0}
        # the first step with every connection 0, then the hold loop from the plant's outputs
        ctrl.set(dict.fromkeys(xs, 0.0))
        plant.set({"u": 0.0})
        ctrl.do_step(0.0, h)
        plant.do_step(0.0, h)
        loop = coupling.Coupling(ctrl.fmu, ctrl.vr, plant.fmu, plant.vr, n, coupling="hold")
        loop.read_plant()
        t, steps, t_last = h, 1, 0.0
        while t < T:
            loop.step(t, h)
            t_last, steps = t, steps + 1
            t += h
        return {"eventCount": int(ctrl.get("eventCount")), "steps": steps, "t_last": t_last}
    finally:
        ctrl.free()
        plant.free()


def compare(T: float = 30.0) -> list[dict]:
    """Every mode of Section V-A through every master: event counts and wall times."""
    rows = []
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="interop_"))
    for mode in ALL_MODES:
        osp = run_libcosim(mode, T)
        ssp = run_ssp(mode, T)
        archive = ssp_path() if mode == "estimateSampling" else \
            with_trigger_binding(tmp / f"{mode}.ssp", mode)
        rows.append({
            "libcosim_ssp": run_libcosim_ssp(archive, T)["eventCount"],
            "mode": mode,
            "derivative": int(master.run_coupled("va", mode, "derivative", T=T)["eventCount"][-1]),
            "hold": int(master.run_coupled("va", mode, "hold", T=T)["eventCount"][-1]),
            "libcosim": osp["eventCount"], "libcosim_wall": osp["wall"],
            "ssp": int(ssp["controller.eventCount"][-1]),
            "zero_start_hold": run_zero_start_hold(mode, T)["eventCount"],
        })
    return rows


def report(rows: list[dict], T: float) -> str:
    lines = [
        f"# Section V-A through libcosim and fmpy's SSP master (T = {T:g} s, h = 1 ms)",
        "",
        "Events including the one at t0. derivative / hold: the masters of "
        "`python/etsmc_tools/master.py`; libcosim: its fixed-step algorithm on "
        "`osp/OspSystemStructure.xml`; SSP: `fmpy.ssp.simulation.simulate_ssp` on "
        "`dist/closed_loop.ssp` (the mode passed as its parameter_set); libcosim SSP: "
        "libcosim on the same archive, the mode in its ParameterBinding; zero-start hold: the hold master started as the SSP master "
        "starts (no inputs before initialization, every connection 0 in the first step).",
        "",
        "| mode | derivative | hold | libcosim | libcosim SSP | SSP (fmpy) | zero-start hold "
        "| libcosim wall (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['mode']} | {r['derivative']} | {r['hold']} | {r['libcosim']} | "
                     f"{r['libcosim_ssp']} | "
                     f"{r['ssp']} | {r['zero_start_hold']} | {r['libcosim_wall']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--T", type=float, default=30.0)
    ap.add_argument("--out", type=pathlib.Path, default=None)
    args = ap.parse_args(argv)
    text = report(compare(args.T), args.T)
    print(text, end="")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)


if __name__ == "__main__":
    main()
