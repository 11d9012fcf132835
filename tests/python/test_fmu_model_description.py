"""Both FMUs validate with fmpy and expose the interface of semantics sections 5 and 6."""

from __future__ import annotations

import re

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from etsmc_tools.examples import CONTROLLER_DEFAULTS, PLANT_DEFAULTS, TRIGGER_MODES


# Settable at step complete, effective from the next step (docs/semantics.md section 5).
CONTROLLER_TUNABLE = {"K", "gamma", "theta", "trigger", "samplePeriod", "tauMin", "estimatorTolerance"}
PLANT_TUNABLE = {"dAmplitude", "dFrequency", "dPhase", "dOffset"}


def test_validate_etsmc(etsmc_fmu):
    assert validate_fmu(str(etsmc_fmu)) == []


def test_validate_plant(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def _vars(path):
    md = read_model_description(str(path))
    return md, {v.name: v for v in md.modelVariables}


def _expanded_defaults(defaults):
    out = {}
    for k, v in defaults.items():
        if isinstance(v, list) and isinstance(v[0], list):
            for i, row in enumerate(v):
                for j, a in enumerate(row):
                    out[f"{k}[{i + 1},{j + 1}]"] = a
        elif isinstance(v, list):
            for i, a in enumerate(v):
                out[f"{k}[{i + 1}]"] = a
        else:
            out[k] = v
    return out


def test_controller_interface(etsmc_fmu):
    md, v = _vars(etsmc_fmu)
    assert md.fmiVersion == "2.0"
    assert md.variableNamingConvention == "structured"
    cs = md.coSimulation
    assert cs is not None and md.modelExchange is not None   # both interfaces, one binary
    assert md.modelExchange.modelIdentifier == cs.modelIdentifier
    assert md.numberOfEventIndicators == 3   # the level rule (14), the upper and the lower limit
    assert [(d.variable.name, d.variable.derivative.name) for d in md.derivatives] == [
        ("der(yhat)", "yhat"), ("der(u)", "u")]
    assert cs.canInterpolateInputs and cs.maxOutputDerivativeOrder >= 1
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    for name, default in _expanded_defaults(CONTROLLER_DEFAULTS).items():
        assert name in v, name
        want = "tunable" if name in CONTROLLER_TUNABLE else "fixed"
        assert v[name].causality == "parameter" and v[name].variability == want, name
        if name == "trigger":
            # an Integer (libcosim drops Enumerations) whose description names every code
            assert v[name].type == "Integer" and v[name].declaredType is None
            assert (int(v[name].min), int(v[name].max)) == (1, 4)
            named = dict(re.findall(r"(\d) = (\w+) \(", v[name].description))
            assert {mode: int(code) for code, mode in named.items()} == TRIGGER_MODES
            assert int(v[name].start) == TRIGGER_MODES[default]
        elif name == "startOnSurface":
            assert v[name].type == "Boolean" and v[name].start in (False, "false")
        else:
            assert float(v[name].start) == pytest.approx(default, rel=1e-15), name
    for name in ["x[1]", "x[2]", "y"]:
        assert v[name].causality == "input" and v[name].type == "Real"
    for name in ["u", "omega", "shat", "dhat", "yhat", "e", "interEventTime", "nextEventTime", "zenoBound"]:
        assert v[name].causality == "output" and v[name].type == "Real", name
    assert v["triggered"].type == "Boolean" and v["triggered"].causality == "output"
    assert v["eventCount"].type == "Integer" and v["eventCount"].causality == "output"
    for name in ["CB", "g", "sBand"]:
        assert v[name].causality == "calculatedParameter", name
    # u: no direct feedthrough from the inputs (semantics section 4); in Model Exchange it
    # is a continuous state, and the continuous outputs depend on the states
    u_unknown = [o for o in md.outputs if o.variable.name == "u"][0]
    assert not [d for d in u_unknown.dependencies if d.causality == "input"]
    assert {d.name for d in u_unknown.dependencies} == {"yhat", "u"}
    assert "x[3]" not in v and "A[3,3]" not in v   # default n = 2


def test_plant_interface(plant_fmu):
    md, v = _vars(plant_fmu)
    assert md.variableNamingConvention == "structured"
    cs = md.coSimulation
    assert cs.canInterpolateInputs and cs.maxOutputDerivativeOrder >= 1
    for name, default in _expanded_defaults(PLANT_DEFAULTS).items():
        want = "tunable" if name in PLANT_TUNABLE else "fixed"
        assert v[name].causality == "parameter" and v[name].variability == want, name
        assert float(v[name].start) == pytest.approx(default, rel=1e-15), name
    for name in ["u", "dIn"]:
        assert v[name].causality == "input"
    for name in ["x[1]", "x[2]", "y", "d"]:
        assert v[name].causality == "output"
    assert md.modelExchange.modelIdentifier == cs.modelIdentifier
    assert md.numberOfEventIndicators == 0
    assert [(d.variable.name, d.variable.derivative.name) for d in md.derivatives] == [
        ("der(x[1])", "x[1]"), ("der(x[2])", "x[2]")]
