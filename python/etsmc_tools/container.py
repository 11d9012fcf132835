"""The controller-plant loop as one fmpy container FMU (``fmpy.container_fmu``).

The container (fmpy 0.3.32, a Rust binary) steps its components at ``fixedInternalStepSize``
and exchanges the connected values between steps; u reaches the plant as a value held over
the step (no input derivatives), so the container reproduces the 'hold' master of
:mod:`etsmc_tools.reference` (u0 = u(t) held over [t, t+h]).

Work-around for fmpy 0.3.32: ``write_configuration`` maps the FMI 2 type name 'Real' to
'Float64' for the container's own variables but not for connections, and the container
binary then rejects the configuration ("unknown variant `Real`").  Connections are
therefore declared with copies of the source variables typed 'Float64'.
"""

from __future__ import annotations

import copy
import pathlib
import tempfile

from fmpy import read_model_description
from fmpy.container_fmu.cli import create_container_fmu
from fmpy.container_fmu.config import Component, Configuration, Connection
from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable

from .examples import TRIGGER_MODES


def _f64(v):
    v = copy.copy(v)
    v.type = "Float64"
    return v


def build_loop_container(ctrl_fmu, plant_fmu, h: float, out: pathlib.Path | None = None,
                         stop_time: float = 30.0) -> pathlib.Path:
    """Container FMU with outputs y, x[1], x[2], u, shat, yhat, eventCount and the
    parameter 'trigger' (mapped to the controller's)."""
    ctrl_fmu, plant_fmu = pathlib.Path(ctrl_fmu), pathlib.Path(plant_fmu)
    mdc, mdp = read_model_description(str(ctrl_fmu)), read_model_description(str(plant_fmu))
    vc = {v.name: v for v in mdc.modelVariables}
    vp = {v.name: v for v in mdp.modelVariables}
    ctrl = Component(name="controller", filename=ctrl_fmu, modelDescription=mdc)
    plant = Component(name="plant", filename=plant_fmu, modelDescription=mdp)

    def out_real(name):
        return ModelVariable(type="Real", variability="continuous", causality="output",
                             initial="calculated", name=name)

    outs = {"y": (plant, "y"), "x[1]": (plant, "x[1]"), "x[2]": (plant, "x[2]"),
            "u": (ctrl, "u"), "shat": (ctrl, "shat"), "yhat": (ctrl, "yhat")}
    cvars = {k: out_real(k) for k in outs}
    ec = ModelVariable(type="Integer", variability="discrete", causality="output",
                       initial="calculated", name="eventCount")
    trig = ModelVariable(type="Integer", variability="fixed", causality="parameter", initial="exact",
                         name="trigger", start=str(TRIGGER_MODES["estimateSampling"]))
    md = ModelDescription(
        fmiVersion="2.0", modelName="ETSMCLoop", instantiationToken="",
        defaultExperiment=DefaultExperiment(stopTime=str(stop_time), stepSize=repr(h)),
        coSimulation=CoSimulation(fixedInternalStepSize=h),
        modelVariables=[ModelVariable(type="Real", variability="continuous", causality="independent",
                                      name="time")] + list(cvars.values()) + [ec, trig])
    n = sum(1 for k in vp if k.startswith("x["))
    xs = [f"x[{i + 1}]" for i in range(n)]
    conns = [Connection(ctrl, [_f64(vc["u"])], plant, [vp["u"]]),
             Connection(plant, [_f64(vp[k]) for k in xs + ["y"]], ctrl, [vc[k] for k in xs + ["y"]])]
    mapping = {cvars[k]: [(comp, (vc if comp is ctrl else vp)[name])] for k, (comp, name) in outs.items()}
    mapping[ec] = [(ctrl, vc["eventCount"])]
    mapping[trig] = [(ctrl, vc["trigger"])]
    cfg = Configuration(parallelDoStep=False, modelDescription=md, components=[ctrl, plant],
                        connections=conns, variableMappings=mapping)
    work = pathlib.Path(tempfile.mkdtemp(prefix="etsmc_container_"))
    target = pathlib.Path(out) if out else work.parent / f"{work.name}.fmu"
    create_container_fmu(cfg, work, target)
    return target
