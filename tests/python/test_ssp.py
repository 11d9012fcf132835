"""The SSP archive ``dist/closed_loop.ssp`` that ``packaging`` writes: SystemStructure.ssd
checked against the SSP 1.0 schema that fmpy ships, both FMUs with their connections and
parameter values, and a run of ``fmpy.ssp.simulation.simulate_ssp``.

libcosim runs the same archive, bindings applied, exactly as the hold-u master. fmpy's SSP
master initializes both FMUs with no inputs set (every connection starts at 0) and ignores
the archive's ParameterBindings: its event counts are those of our hold-u master started
that way (``interop.run_zero_start_hold``), not those of a properly started loop.
The full 30 s comparison is ``python -m etsmc_tools.interop`` (docs/results/interop.md).
"""

from __future__ import annotations

import math

import pathlib
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.ssp.ssd import read_ssd, validate_tree
from lxml import etree

from etsmc_tools import interop
from etsmc_tools.examples import ALL_MODES, TRIGGER_MODES

T_TEST = 3.0   # the SSP master is pure Python (about 7 ms per simulated second and FMU)


@pytest.fixture(scope="module")
def ssp(etsmc_fmu, plant_fmu) -> pathlib.Path:
    path = interop.ssp_path()
    if not path.is_file():
        pytest.fail(f"{path} is missing: packaging writes it beside the FMUs", pytrace=False)
    return path


def _ssd_root(path):
    with zipfile.ZipFile(path) as zf:
        return etree.fromstring(zf.read("SystemStructure.ssd"))


def test_ssd_validates_against_the_ssp_schemas(ssp):
    root = _ssd_root(ssp)
    # SSP 1.0, which read_ssd validates against too (fmpy's SSP 1.1 schema does not compile
    # in libxml2: "content model is not determinist")
    validate_tree(root, "SystemStructureDescription.xsd")
    read_ssd(str(ssp), validate=True)


def test_archive_holds_both_fmus_as_built(ssp, etsmc_fmu, plant_fmu):
    with zipfile.ZipFile(ssp) as zf:
        for name, fmu in [("etsmc", etsmc_fmu), ("lti_plant", plant_fmu)]:
            assert zf.read(f"resources/{name}.fmu") == fmu.read_bytes()


def test_connections_and_parameter_values(ssp, etsmc_fmu, plant_fmu):
    system = read_ssd(str(ssp)).system
    comps = {c.name: c for c in system.elements}
    assert {c: comps[c].source for c in comps} == {"controller": "resources/etsmc.fmu",
                                                  "plant": "resources/lti_plant.fmu"}
    links = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in system.connections}
    assert links == {("plant", "x[1]", "controller", "x[1]"), ("plant", "x[2]", "controller", "x[2]"),
                     ("plant", "y", "controller", "y"), ("controller", "u", "plant", "u")}
    # every parameter of each FMU is bound to its start value (the Section V-A example), but
    # the infinite actuator limits (no limit: libcosim refuses INF in an SSP; the FMU's default)
    for name, fmu in [("controller", etsmc_fmu), ("plant", plant_fmu)]:
        md = read_model_description(str(fmu))
        params = {v.name: v for v in md.modelVariables if v.causality == "parameter"
                  and not (v.type == "Real" and math.isinf(float(v.start)))}
        (binding,) = comps[name].parameterBindings
        (pset,) = binding.parameterValues
        bound = {p.name: p for p in pset.parameters}
        assert bound.keys() == params.keys()
        for key, p in bound.items():
            v = params[key]
            assert p.type == v.type, key
            if v.type == "Real":
                assert float(p.value) == float(v.start), key
            else:
                assert str(p.value).lower() == str(v.start).lower(), key
    assert bound["x0[1]"].value == "1"


@pytest.mark.parametrize("mode", ALL_MODES)
def test_simulate_ssp_is_the_zero_start_hold_loop(ssp, mode, fmu_run):
    r = interop.run_ssp(mode, T=T_TEST)
    zero_start = interop.run_zero_start_hold(mode, T=T_TEST)
    assert len(r) == zero_start["steps"] and r["time"][-1] == zero_start["t_last"]
    events = int(r["controller.eventCount"][-1])
    assert events == zero_start["eventCount"]
    # the plant's y reached the controller, u the plant (Jacobi exchange, one step behind)
    assert r["controller.y"][-1] == r["plant.y"][-1] and r["plant.u"][-1] == r["controller.u"][-1]
    if mode != "periodic":
        # the zero start is visible: the properly started hold-u loop counts differently
        assert events != fmu_run("va", mode, "hold", T=T_TEST)["eventCount"][-1]


def test_simulate_ssp_ignores_the_parameter_bindings(ssp, tmp_path):
    """An archive whose binding says intermittent runs fmpy's default mode all the same."""
    edited = interop.with_trigger_binding(tmp_path / "intermittent.ssp", "intermittent", ssp)
    as_built = interop.run_ssp(None, T=1.0)["controller.eventCount"][-1]
    assert interop.run_ssp(None, T=1.0, path=edited)["controller.eventCount"][-1] == as_built
    assert interop.run_ssp("intermittent", T=1.0)["controller.eventCount"][-1] != as_built


@pytest.mark.parametrize("mode", ["estimateSampling", "intermittent"])
def test_libcosim_runs_the_archive_with_its_bindings(ssp, tmp_path, mode, fmu_run):
    """libcosim loads the same archive, applies its ParameterBindings and sets the inputs
    before initialization: the hold-u master's counts over 30 s (3 is the archive's own
    binding; 4 an edited one)."""
    path = ssp if mode == "estimateSampling" else \
        interop.with_trigger_binding(tmp_path / "edited.ssp", mode, ssp)
    run = interop.run_libcosim_ssp(path, T=30.0)
    assert run["ok"] and run["time"] == pytest.approx(30.0, abs=1e-12)
    assert run["trigger"] == TRIGGER_MODES[mode]
    assert run["eventCount"] == fmu_run("va", mode, "hold")["eventCount"][-1]
