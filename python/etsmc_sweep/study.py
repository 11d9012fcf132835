"""Study files (TOML) and the points they define.

```toml
[study]
name = "va_gamma_theta_mode"     # optional, default: the file's stem
example = "va"                   # 'va' or 'vb': the defaults every point starts from
T = 30.0                         # horizon [s]   (default: the example's)
h = 1e-3                         # communication step [s] (default: the example's)
coupling = "derivative"          # 'derivative' (semantics section 4 reference master), 'hold',
                                 # or 'continuous' (both FMUs in Model Exchange: etsmc_sweep.me_points)
rtol = 1e-10                     # continuous points only: the solver's rtol, atol, max_step
metrics = ["events", "iy2"]      # optional: columns to report (default: all, see METRICS)

[fixed]                          # optional: start values set on every point
"controller.epsilon" = 0.5

[grid]                           # cartesian product of the value lists
"controller.gamma" = [0.5, 1.0, 2.0]
"controller.theta" = { start = 0.1, stop = 1.0, num = 10 }            # linspace
"controller.beta"  = { start = 0.01, stop = 1.0, num = 5, log = true } # geomspace
"controller.trigger" = ["periodic", "outputSampling", "estimateSampling", "intermittent"]
coupling = ["derivative", "continuous"]                                # the coupling swept too

[random]                         # n seeded samples (crossed with [grid] when both are given)
n = 100
seed = 1
"controller.rho" = { low = 10.0, high = 100.0 }               # uniform
"controller.K"   = { low = 1.0, high = 100.0, log = true }    # log-uniform
"plant.dAmplitude" = { choice = [0.1, 0.5, 1.0] }
```

Parameter names: ``controller.NAME`` (or ``ctrl.NAME``) and ``plant.NAME`` address one FMU's
start value by its name in docs/semantics.md / modelDescription.xml (a matrix either whole, ``plant.x0 = [1, 0]``,
or one element, ``"plant.x0[1]" = 0.5``); a bare ``A``, ``B`` or ``C`` sets both FMUs so that
the controller's model stays the plant.  ``controller.trigger`` takes the mode's
name or its code (1 periodic, 2 outputSampling, 3 estimateSampling, 4 intermittent).
A continuous point starts from the example's values with tauMin = 1 ms and samplePeriod =
1 ms (what Model Exchange needs: :data:`etsmc_sweep.me_points.ME_START_DEFAULTS`) unless the
study sets them.

A point's id is the first 16 hex digits of the SHA-256 of the canonical JSON of everything
that determines its result: what the runner computes for its coupling
(:func:`etsmc_sweep.runner.semantics`), the example, T, h, the coupling (and for a continuous
point the solver settings), the SHA-256 of both FMU files, every set parameter (sorted; numbers as floats,
trigger modes by name) and the start values they resolve to on each FMU (the example's
defaults included).  So the same point always has the same id, whatever order or file it
comes from, and anything that would change its result gives it another id.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import pathlib
import tomllib

import numpy as np

from etsmc_tools.examples import (CONTROLLER_DEFAULTS, EXAMPLES, PLANT_DEFAULTS, SHARED,
                                  TRIGGER_MODES, example_params)
from etsmc_tools.master import scalar_params

from . import me_points
from .identity import canonical_json
from .runner import COUPLINGS, METRICS, semantics

MODE_NAMES = {v: k for k, v in TRIGGER_MODES.items()}
INTEGER_PARAMS = {"controller.trigger"}
BOOL_PARAMS = {"controller.startOnSurface"}


class StudyError(ValueError):
    pass


def canonical_name(key: str) -> str:
    """'ctrl.gamma' / 'controller.gamma' -> 'controller.gamma'; 'plant.x' stays; 'A' -> 'A'."""
    if key.startswith("ctrl."):
        return "controller." + key[5:]
    if key.startswith("controller.") or key.startswith("plant."):
        return key
    base = key.split("[")[0]
    if base in SHARED:
        return key
    if base in CONTROLLER_DEFAULTS:
        return "controller." + key
    if base in PLANT_DEFAULTS:
        return "plant." + key
    raise StudyError(f"unknown parameter {key!r}: write controller.NAME or plant.NAME")


def to_override(name: str) -> str:
    """canonical name -> the key etsmc_tools.examples.example_params understands."""
    if name.startswith("controller."):
        return "ctrl." + name[len("controller."):]
    return name   # 'plant.NAME' or a shared 'A'/'B'/'C'


def _num(v: float) -> float:
    """Round a generated value to 12 significant digits (stable, readable ids)."""
    return float(f"{float(v):.12g}")


def normalize_value(name: str, v):
    if name == "controller.trigger":
        if isinstance(v, str):
            if v not in TRIGGER_MODES:
                raise StudyError(f"controller.trigger: unknown mode {v!r} (one of {list(TRIGGER_MODES)})")
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)) or int(v) != v:
            raise StudyError(f"controller.trigger: {v!r} is neither a mode name nor a number")
        return MODE_NAMES.get(int(v), int(v))   # unknown numbers pass: the FMU rejects them
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, list):
        return [normalize_value(name, x) for x in v]
    raise StudyError(f"{name}: unsupported value {v!r}")


def _grid_values(name, spec):
    if isinstance(spec, list):
        if not spec:
            raise StudyError(f"[grid] {name}: empty list")
        return [normalize_value(name, v) for v in spec]
    if isinstance(spec, dict) and {"start", "stop", "num"} <= set(spec):
        num = int(spec["num"])
        fn = np.geomspace if spec.get("log") else np.linspace
        return [_num(v) for v in fn(float(spec["start"]), float(spec["stop"]), num)]
    if isinstance(spec, dict) and "values" in spec:
        return _grid_values(name, spec["values"])
    return [normalize_value(name, spec)]


def _sample(name, spec, rng):
    if isinstance(spec, list):
        spec = {"choice": spec}
    if not isinstance(spec, dict):
        raise StudyError(f"[random] {name}: give {{low, high[, log]}} or {{choice = [...]}}")
    if "choice" in spec:
        vals = [normalize_value(name, v) for v in spec["choice"]]
        return vals[int(rng.integers(len(vals)))]
    lo, hi = float(spec["low"]), float(spec["high"])
    if spec.get("log"):
        if lo <= 0 or hi <= 0:
            raise StudyError(f"[random] {name}: log sampling needs low, high > 0")
        return _num(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return _num(rng.uniform(lo, hi))


def point_id(context: dict, params: dict, starts: dict) -> str:
    """context: :meth:`Study.context`; params: the point's set parameters (canonical
    names); starts: {'controller': {...}, 'plant': {...}} the FMUs' start values."""
    blob = canonical_json({"context": context, "params": params, "starts": starts})
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def resolved_starts(example: str, overrides: dict) -> dict:
    """The start values a point sets on each FMU (FMU variable names: A[1,1], trigger code ...)."""
    ctrl, plant, _T, _h = example_params(example, None, overrides)
    return {"controller": scalar_params(ctrl), "plant": scalar_params(plant)}


class Study:
    def __init__(self, data: dict, name: str = "study"):
        s = dict(data.get("study", {}))
        unknown = set(s) - {"name", "example", "T", "h", "coupling", "metrics", "description",
                            *me_points.DEFAULT_SOLVER}
        if unknown:
            raise StudyError(f"[study]: unknown keys {sorted(unknown)}")
        self.name = s.get("name", name)
        self.example = s.get("example", "va")
        if self.example not in EXAMPLES:
            raise StudyError(f"[study] example must be one of {list(EXAMPLES)}, not {self.example!r}")
        self.T = float(s.get("T", EXAMPLES[self.example]["T"]))
        self.h = float(s.get("h", EXAMPLES[self.example]["h"]))
        if not (self.T > 0 and self.h > 0 and self.h <= self.T):
            raise StudyError(f"[study] need 0 < h <= T (T={self.T}, h={self.h})")
        grid = dict(data.get("grid", {}))
        if "coupling" in grid and "coupling" in s:
            raise StudyError("coupling given twice: in [study] and in [grid]")
        swept_coupling = grid.pop("coupling", None)
        self.couplings = _couplings(s.get("coupling", "derivative") if swept_coupling is None
                                    else swept_coupling)
        self.coupling = self.couplings[0] if swept_coupling is None else list(self.couplings)
        if me_points.CONTINUOUS in self.couplings:
            try:
                self.solver = me_points.solver_settings(s)
            except ValueError as exc:
                raise StudyError(str(exc)) from None
        else:
            self.solver = None
            given = [k for k in me_points.DEFAULT_SOLVER if k in s]
            if given:
                raise StudyError(f"[study] {', '.join(given)}: solver settings of continuous "
                                 f"points, and this study has none (coupling "
                                 f"{', '.join(self.couplings)})")
        self.metrics = list(s.get("metrics", METRICS))
        bad = [m for m in self.metrics if m not in METRICS]
        if bad:
            raise StudyError(f"[study] unknown metrics {bad} (known: {list(METRICS)})")
        self.fixed = {canonical_name(k): normalize_value(canonical_name(k), v)
                      for k, v in data.get("fixed", {}).items()}
        self.grid = {canonical_name(k): _grid_values(canonical_name(k), v)
                     for k, v in grid.items()}
        if swept_coupling is not None:
            self.grid["coupling"] = list(self.couplings)
        r = dict(data.get("random", {}))
        self.n_random = int(r.pop("n", 0))
        self.seed = int(r.pop("seed", 0))
        self.random = {canonical_name(k): v for k, v in r.items()}
        if self.random and self.n_random <= 0:
            raise StudyError("[random] needs n >= 1")
        clash = (set(self.grid) & set(self.random)) | ((set(self.grid) | set(self.random)) & set(self.fixed))
        if clash:
            raise StudyError(f"parameters given twice: {sorted(clash)}")
        self.swept = list(self.grid) + list(self.random)
        for extra in set(data) - {"study", "fixed", "grid", "random"}:
            raise StudyError(f"unknown table [{extra}]")

    @classmethod
    def load(cls, path) -> "Study":
        path = pathlib.Path(path)
        with open(path, "rb") as f:
            try:
                data = tomllib.load(f)
            except tomllib.TOMLDecodeError as exc:
                raise StudyError(f"{path}: {exc}") from None
        return cls(data, name=path.stem)

    @property
    def settings(self) -> dict:
        """What the workers need besides the points (a point names its own coupling)."""
        out = {"example": self.example, "T": self.T, "h": self.h, "coupling": self.coupling}
        if self.solver is not None:
            out["solver"] = dict(self.solver)
        return out

    def context(self, fmus: dict, coupling: str) -> dict:
        """What every point of this study of one coupling shares: fmus = {'controller':
        sha256, 'plant': sha256}."""
        ctx = {"example": self.example, "T": self.T, "h": self.h, "coupling": coupling,
               "semantics": semantics(coupling),
               "fmus": {"controller": fmus["controller"], "plant": fmus["plant"]}}
        if coupling == me_points.CONTINUOUS:
            ctx["solver"] = dict(self.solver)
        return ctx

    def definition(self, fmus: dict) -> dict:
        """The study as written (for the study record: what a refusal says differs)."""
        out = dict(self.context(fmus, self.couplings[0]), metrics=self.metrics,
                   fixed=self.fixed, grid=self.grid,
                   random=dict(self.random, n=self.n_random, seed=self.seed)
                   if self.random else {})
        if len(self.couplings) > 1:
            out.update(coupling=list(self.couplings),
                       semantics=[semantics(c) for c in self.couplings])
        if self.solver is not None:
            out["solver"] = dict(self.solver)
        return out

    def points(self, fmus: dict) -> list[dict]:
        """Every point: {'id', 'coupling', 'params' (canonical names; 'coupling' where the
        study sweeps it), 'overrides' (example_params keys), 'starts' (per FMU)}; fmus as in
        :meth:`context`.  A point's id does not depend on whether its coupling is swept."""
        contexts = {c: self.context(fmus, c) for c in self.couplings}
        names = list(self.grid)
        combos = list(itertools.product(*[self.grid[k] for k in names])) if names else [()]
        samples = [{}]
        if self.random:
            rng = np.random.default_rng(self.seed)
            samples = [{k: _sample(k, spec, rng) for k, spec in self.random.items()}
                       for _ in range(self.n_random)]
        out, seen = [], set()
        for sample in samples:
            for combo in combos:
                params = dict(self.fixed)
                params.update(zip(names, combo))
                params.update(sample)
                fmu_params = {k: v for k, v in params.items() if k != "coupling"}
                coupling = params.get("coupling", self.couplings[0])
                ov = {to_override(k): v for k, v in fmu_params.items()}
                if coupling == me_points.CONTINUOUS:   # the study's values come after
                    ov = dict(me_points.ME_START_DEFAULTS, **ov)
                starts = resolved_starts(self.example, ov)
                pid = point_id(contexts[coupling], fmu_params, starts)
                if pid in seen:       # duplicate values in a list: one point
                    continue
                seen.add(pid)
                ov.update(T=self.T, h=self.h)
                out.append({"id": pid, "coupling": coupling, "params": params, "overrides": ov,
                            "starts": starts})
        return out


def _couplings(value) -> list[str]:
    values = value if isinstance(value, list) else [value]
    if not values:
        raise StudyError("[grid] coupling: empty list")
    bad = [v for v in values if v not in COUPLINGS]
    if bad:
        raise StudyError(f"coupling must be one of {list(COUPLINGS)}, not {bad[0]!r}")
    return list(dict.fromkeys(values))
