"""The nonlinear pendulum plant of docs/nonlinear-plant.md: build its FMU with pythonfmu, its
linearization (the only model the controller gets), and one closed-loop run.

A pythonfmu FMU embeds a Python interpreter; loaded into a Python host (fmpy) it can abort
the host when the host exits. So a run is made in a child process
(``python -m etsmc_tools.pendulum SPEC_JSON``) that prints its results as one JSON line and
leaves with ``os._exit``; :func:`run_in_child` starts it and reads that line, which is all it
judges the run by.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
PLANT_SOURCE = ROOT / "plants" / "damped_pendulum.py"
FMU_NAME = "DampedPendulum.fmu"

# the plant's parameters (plants/damped_pendulum.py's defaults, written out so that the
# linearization below is computed from the values the FMU is given)
PLANT = {"m": 1.0, "l": 0.5, "g": 9.81, "b": 0.05, "Fc": 0.1, "vFriction": 0.01,
         "uMax": 30.0, "yRateWeight": 0.2}

# The band the chapter states for the output: |y| <= Y_BAND within SETTLE_BY seconds of the
# start and from then on (docs/nonlinear-plant.md says where it comes from).
Y_BAND = 0.05
SETTLE_BY = 2.0

# the controller's own parameters (semantics section 5); A, B, C come from linearization()
CONTROLLER = {"lambda": 5.0, "K": 20.0, "beta": 1.0, "rho": 5.0, "epsilon": 0.05,
              "gamma": 0.5, "theta": 0.5, "samplePeriod": 0.0, "tauMin": 1e-3,
              "uStart": 0.0, "startOnSurface": True, "estimatorTolerance": 1e-10}


def build_fmu(out_dir) -> pathlib.Path:
    """Build the pendulum FMU into out_dir with pythonfmu; returns its path."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(PLANT_SOURCE),
                           "-d", str(out_dir)], capture_output=True, text=True)
    fmu = out_dir / FMU_NAME
    if proc.returncode != 0 or not fmu.is_file():
        raise RuntimeError(f"pythonfmu build failed ({proc.returncode}): {proc.stderr.strip()}")
    return fmu


def linearization(plant: dict) -> dict:
    """(A, B, C) of the pendulum at the upright rest, without the Coulomb friction
    (plants/damped_pendulum.py's docstring)."""
    J = plant["m"] * plant["l"] ** 2
    return {"A": [[0.0, 1.0], [plant["g"] / plant["l"], -plant["b"] / J]],
            "B": [0.0, 1.0 / J], "C": [1.0, plant["yRateWeight"]]}


def params(mode: str, x0, plant_overrides: dict | None = None):
    """(controller parameters, plant parameters) of a run: the controller gets the
    linearization of the nominal plant; plant_overrides change the plant only."""
    plant = dict(PLANT)
    ctrl = dict(CONTROLLER, trigger=mode, **linearization(plant))
    plant.update(plant_overrides or {})
    plant["x0"] = [float(v) for v in x0]
    return ctrl, plant


def friction_limit() -> float:
    """K / ku (ku = C A B + lambda C B, semantics section 1): the unmodelled torque whose effect
    ku d on s' the switching gain K no longer outweighs (docs/nonlinear-plant.md)."""
    ctrl, _ = params("periodic", [0.0, 0.0])
    A, B, C = (np.asarray(ctrl[k], float) for k in ("A", "B", "C"))
    return ctrl["K"] / float(C @ A @ B + ctrl["lambda"] * C @ B)


def summarize(run: dict, band: float, every: int) -> dict:
    """What a run reports: event count, the band and when y entered it for good, the
    saturation, and the trajectory every ``every`` steps (for the figure)."""
    t, y = run["t"], run["y"]
    outside = np.flatnonzero(np.abs(y) > band)
    settle = None if outside.size and outside[-1] == y.size - 1 else \
        float(t[outside[-1] + 1]) if outside.size else float(t[0])
    u = run["u"]
    keep = slice(None, None, every)
    return {"events": int(run["eventCount"][-1]), "band": band, "settle_time": settle,
            "max_abs_y_last_second": float(np.max(np.abs(y[t >= t[-1] - 1.0]))),
            "max_abs_u": float(np.max(np.abs(u))),
            "saturated_fraction": float(np.mean(np.abs(u) > run["meta"]["plant_params"]["uMax"])),
            "finite": bool(np.all(np.isfinite(y))),
            "t": t[keep].tolist(), "y": y[keep].tolist(), "u": u[keep].tolist(),
            "angle": run["x"][keep, 0].tolist()}


def run_here(spec: dict) -> dict:
    """One closed-loop run in this process (fmpy, Co-Simulation, the master that holds u over
    each step: the plant cannot interpolate inputs)."""
    from . import master
    ctrl, plant = params(spec["mode"], spec["x0"], spec.get("plant"))
    run = master.run_coupled_params(ctrl, plant, spec["T"], spec["h"], coupling="hold",
                                    plant_path=spec["plant_fmu"], ctrl_path=spec["ctrl_fmu"])
    return summarize(run, Y_BAND, spec.get("every", 10))


def run_open_loop_here(spec: dict) -> dict:
    """The plant alone with a constant torque request spec['u'], stepped at spec['h'] up to
    spec['T']: t and the outputs x[1], x[2], y, d at every communication point."""
    from . import master
    plant = dict(PLANT, **spec.get("plant", {}), x0=spec["x0"])
    n = int(round(spec["T"] / spec["h"]))
    names = ["x[1]", "x[2]", "y", "d"]
    rows = []
    with master.Slave(spec["plant_fmu"], "pendulum") as fmu:
        fmu.setup(0.0, spec["T"])
        fmu.set_params(plant)
        fmu.enter_init()
        fmu.set({"u": spec["u"]})
        fmu.exit_init()
        for i in range(n + 1):
            rows.append(fmu.get(names))
            if i < n:
                fmu.do_step(i * spec["h"], spec["h"])
    out = {"t": [i * spec["h"] for i in range(n + 1)]}
    out.update({name: [r[k] for r in rows] for k, name in enumerate(names)})
    return out


def run_in_child(spec: dict, timeout: float = 600.0) -> dict:
    """:func:`run_here` (or, when spec has a 'u', :func:`run_open_loop_here`) in a child
    process; its result is the JSON line it printed (the exit
    status is not looked at: see the module docstring)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"))
    proc = subprocess.run([sys.executable, "-m", "etsmc_tools.pendulum", json.dumps(spec)],
                          capture_output=True, text=True, timeout=timeout, env=env)
    for line in proc.stdout.splitlines():
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError(f"pendulum run {spec} printed no result (exit {proc.returncode}): "
                       f"{proc.stderr.strip()[-2000:]}")


def _child(argv) -> None:
    try:
        spec = json.loads(argv[0])
        out = {"ok": True, **(run_open_loop_here(spec) if "u" in spec else run_here(spec))}
    except Exception as exc:   # reported to the parent, which raises it
        out = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
    sys.stdout.write(json.dumps(out, allow_nan=True) + "\n")
    sys.stdout.flush()
    from . import master
    master.remove_extracted()   # os._exit runs no atexit handler
    os._exit(0)


if __name__ == "__main__":
    _child(sys.argv[1:])
