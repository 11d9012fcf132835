"""A study's start values checked against both FMUs' modelDescription.xml, before any point runs.

Every start value a point sets on an FMU (the study's fixed and swept values and the
example's defaults, as FMU variable names: ``gamma``, ``A[1,2]``, ``trigger`` ...) must

* name a variable of that FMU,
* that a master may set before initialization: causality ``parameter`` (variability
  ``fixed`` or ``tunable``) or ``input``, never ``constant`` (FMI 2.0 section 2.2.7),
* take a value of its type (Real: a number; Integer: a whole number; Boolean: true or
  false), and
* lie within its declared ``min`` / ``max`` where the model description gives them.

:func:`check_points` returns one message per problem (a name and what is wrong with it,
with the offending values and how many points have them), naming the study's key the value
came from.
"""

from __future__ import annotations

import difflib
import math
import pathlib

from fmpy import read_model_description

from etsmc_tools.examples import SHARED

ROLE_PREFIX = {"controller": "controller.", "plant": "plant."}
SETTABLE = {"parameter", "input"}


class FmuVariables:
    """One FMU's variables by name (from its modelDescription.xml)."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        md = read_model_description(str(self.path), validate=False)
        self.model = md.modelName
        self.vars = {v.name: v for v in md.modelVariables}

    def settable(self) -> list[str]:
        return [n for n, v in self.vars.items()
                if v.causality in SETTABLE and v.variability != "constant"]


def _number(v):
    return None if v is None else float(v)


def _problem(var, value):
    """(kind, text) of what is wrong with setting var to value, or None."""
    if var.causality not in SETTABLE:
        return ("causality", f"is a {var.causality} variable: a master sets only parameters "
                             f"and inputs")
    if var.variability == "constant":
        return ("causality", "is a constant: a master may not set it")
    is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if var.type == "Real":
        if not is_number:
            return ("type", f"is Real: {value!r} is not a number")
    elif var.type in ("Integer", "Enumeration"):
        if not is_number or not math.isfinite(value) or value != int(value):
            return ("type", f"is {var.type}: {value!r} is not a whole number")
    elif var.type == "Boolean":
        if not isinstance(value, bool):
            return ("type", f"is Boolean: {value!r} is neither true nor false")
    else:
        return ("type", f"is {var.type}: a sweep sets only Real, Integer and Boolean values")
    lo, hi = _number(var.min), _number(var.max)
    if lo is not None and value < lo:
        return ("min", f"is below its declared min {lo:g}")
    if hi is not None and value > hi:
        return ("max", f"is above its declared max {hi:g}")
    return None


def study_key(role: str, fmu_name: str, keys) -> str:
    """The study key a start value came from ('controller.gamma', 'A', 'plant.x0[1]'), or
    ROLE.NAME (the example's default) when the study does not set it."""
    base = fmu_name.split("[")[0]
    for key in keys:
        if key.startswith(ROLE_PREFIX[role]):
            bare = key[len(ROLE_PREFIX[role]):]
        elif key.split("[")[0] in SHARED:
            bare = key
        else:
            continue
        if bare == fmu_name:
            return key
        if bare == base:   # a whole matrix: name the element too
            return f"{key} (element {fmu_name})"
    return f"{ROLE_PREFIX[role]}{fmu_name} (the example's default)"


def _check(fmu: FmuVariables, name: str, value):
    """(kind, message) of what is wrong with setting NAME = value on fmu, or None."""
    var = fmu.vars.get(name)
    if var is None:
        close = difflib.get_close_matches(name, fmu.settable(), n=3)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        return ("missing", f"{fmu.path.name} ({fmu.model}) has no variable {name!r}{hint}")
    problem = _problem(var, value)
    if problem is None:
        return None
    return (problem[0], f"{name!r} of {fmu.path.name} ({fmu.model}) {problem[1]}")


def check_points(points: list[dict], fmus: dict[str, FmuVariables]) -> list[str]:
    """One message per problem of the start values of ``points`` (their 'starts' and
    'params', see :meth:`etsmc_sweep.study.Study.points`) against ``fmus`` ('controller',
    'plant'); an empty list when every point can be set up."""
    keys = sorted({k for p in points for k in p["params"]})
    memo: dict[tuple, tuple | None] = {}
    found: dict[tuple, dict] = {}    # (role, name, kind) -> {"text", "values", "points"}
    for p in points:
        for role, starts in p["starts"].items():
            for name, value in starts.items():
                probe = (role, name, type(value).__name__, value)
                if probe not in memo:
                    memo[probe] = _check(fmus[role], name, value)
                problem = memo[probe]
                if problem is None:
                    continue
                entry = found.setdefault((role, name, problem[0]),
                                         {"text": problem[1], "values": [], "points": 0})
                if value not in entry["values"]:
                    entry["values"].append(value)
                entry["points"] += 1
    messages = []
    for (role, name, _kind), entry in found.items():
        vals = entry["values"]
        shown = ", ".join(repr(v) for v in vals[:5]) + (", ..." if len(vals) > 5 else "")
        messages.append(f"{study_key(role, name, keys)} = {shown}: {entry['text']} "
                        f"[{entry['points']} of {len(points)} points]")
    return messages
