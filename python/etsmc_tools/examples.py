"""Parameter sets of the paper's examples (docs/semantics.md section 8) and the trigger codes.

Parameters are keyed by the the paper's symbol names.  Matrices are nested lists; the FMU
master expands them to the structured scalar names ``A[1,1]``, ``B[1]``, ``C[1]``,
``x0[1]`` ... (semantics sections 5 and 6).
"""

from __future__ import annotations

import copy

# codes of the controller's Integer parameter ``trigger`` (docs/semantics.md sections 3, 5)
TRIGGER_MODES = {"periodic": 1, "outputSampling": 2, "estimateSampling": 3, "intermittent": 4}
EVENT_MODES = ["outputSampling", "estimateSampling", "intermittent"]
ALL_MODES = ["periodic", "outputSampling", "estimateSampling", "intermittent"]

# Controller defaults = the paper's Section V-A example (semantics section 5)
CONTROLLER_DEFAULTS = {
    "A": [[0.0, 0.5], [-15.0, -0.5]],
    "B": [0.0, 0.02],
    "C": [0.8, 1.5],
    "lambda": 20.0,
    "K": 50.0,
    "beta": 0.1,
    "rho": 50.0,
    "epsilon": 0.5,
    "gamma": 1.0,
    "theta": 0.5,
    "trigger": "estimateSampling",
    "samplePeriod": 0.0,
    "tauMin": 1e-3,   # since Model Exchange (continuous monitoring needs a dwell); was 0
    "uStart": 0.0,
    "startOnSurface": False,
    "estimatorTolerance": 1e-10,
}

# Plant defaults (semantics section 6)
PLANT_DEFAULTS = {
    "A": [[0.0, 0.5], [-15.0, -0.5]],
    "B": [0.0, 0.02],
    "C": [0.8, 1.5],
    "x0": [1.0, 0.0],
    "dAmplitude": 0.5,
    "dFrequency": 10.0,
    "dPhase": 0.0,
    "dOffset": 0.0,
}

# Parameters shared by controller and plant (the controller's model of the plant)
SHARED = ("A", "B", "C")

EXAMPLES = {
    # Section V-A: the defaults, x0 = [1, 0], d = 0.5 sin(10 t), T = 30 s, h = 1 ms
    "va": {
        "title": "Section V-A (linear system (24))",
        "controller": {},
        "plant": {},
        "T": 30.0,
        "h": 1e-3,
    },
    # Section V-B: spring-mass-damper (28)-(29); x0, T, h, theta are ours (semantics section 8)
    "vb": {
        "title": "Section V-B (spring-mass-damper (28)-(29))",
        "controller": {
            "A": [[0.0, 1.0], [-30.0, -0.65]],
            "B": [0.0, 0.001],
            "C": [1.0, 8.5],
            "gamma": 0.1,
            "lambda": 0.05,
            "beta": 2.0,
            "rho": 5.0,
            "epsilon": 1e-5,
            "K": 0.001,
            "theta": 0.5,
            "startOnSurface": True,
        },
        "plant": {
            "A": [[0.0, 1.0], [-30.0, -0.65]],
            "B": [0.0, 0.001],
            "C": [1.0, 8.5],
            "x0": [0.1, 0.0],
            "dAmplitude": 0.8,
            "dFrequency": 1.0,
        },
        "T": 50.0,
        "h": 1e-3,
    },
}

# The paper's Table I (Section V-B)
PAPER_TABLE_I = {"outputSampling": 1084, "estimateSampling": 647, "intermittent": 2390}


def example_params(example: str, mode: str | None = None, overrides: dict | None = None):
    """Return (controller_params, plant_params, T, h) of an example.

    ``overrides`` may contain controller keys, plant keys, ``T`` and ``h``; a key known
    to both (A, B, C) is applied to both so that the controller's model stays the plant.
    Keys ``ctrl.NAME`` / ``plant.NAME`` address one side only.
    """
    ex = EXAMPLES[example]
    ctrl = copy.deepcopy(CONTROLLER_DEFAULTS)
    ctrl.update(copy.deepcopy(ex["controller"]))
    plant = copy.deepcopy(PLANT_DEFAULTS)
    plant.update(copy.deepcopy(ex["plant"]))
    T, h = ex["T"], ex["h"]
    if mode is not None:
        ctrl["trigger"] = mode
    for key, val in (overrides or {}).items():
        if key == "T":
            T = float(val)
        elif key == "h":
            h = float(val)
        elif key.startswith("ctrl."):
            ctrl[key[5:]] = val
        elif key.startswith("plant."):
            plant[key[6:]] = val
        elif key in SHARED:
            ctrl[key] = val
            plant[key] = val
        elif key in CONTROLLER_DEFAULTS:
            ctrl[key] = val
        elif key in PLANT_DEFAULTS:
            plant[key] = val
        else:
            raise KeyError(f"unknown parameter {key!r}")
    return ctrl, plant, T, h
