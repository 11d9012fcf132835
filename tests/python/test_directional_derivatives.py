"""Directional derivatives in Model Exchange (fmi2GetDirectionalDerivative and
fmi3GetDirectionalDerivative, docs/semantics.md section 10): for both FMUs in both versions,
the Jacobian of the state derivatives and the Real outputs with respect to the continuous
states and the continuous inputs, column by column along unit seeds, against central
differences of the FMU's own derivatives and outputs (relative 1e-6); the XML declares it
for Model Exchange only, and what is not a known or an unknown is refused with a message."""
from __future__ import annotations

import math
import pathlib
import xml.etree.ElementTree as ET
import zipfile
from ctypes import POINTER

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from etsmc_tools import me_master
from etsmc_tools.examples import example_params

DIST = pathlib.Path(__file__).resolve().parents[2] / "dist"
N = 2
FMUS = {("2", "etsmc"): DIST / "etsmc.fmu", ("2", "lti_plant"): DIST / "lti_plant.fmu",
        ("3", "etsmc"): DIST / "fmi3" / "etsmc.fmu", ("3", "lti_plant"): DIST / "fmi3" / "lti_plant.fmu"}


class Probe:
    """One FMU in Model Exchange in continuous-time mode, with its knowns (continuous
    states, continuous Real inputs) and unknowns (state derivatives, Real outputs) as lists
    of (variable, number of elements)."""

    def __init__(self, version, name):
        path = FMUS[(version, name)]
        assert path.exists(), f"{path} is missing: run scripts/build-fmus"
        self.m = me_master.MEModel(path, f"probe-{version}-{name}", n=N)
        md, real = self.m.md, "Float64" if self.m.fmi3 else "Real"
        ctrl, plant, _, _ = example_params("va", "estimateSampling")
        ctrl["tauMin"] = 1e-3
        self.m.set_params(ctrl if name == "etsmc" else plant)
        self.m.enter_initialization(1e-8, 0.0, 1.0)
        if name == "etsmc":  # the measurements the controller starts from
            self.set_scalars("x", [1.0, -0.5])
            self.m.set({"y": 0.8})
        self.m.fmu.exitInitializationMode()
        while self.m.new_discrete_states():
            pass
        self.m.fmu.enterContinuousTimeMode()
        self.states = [d.variable.derivative for d in md.derivatives]
        self.derivatives = [d.variable for d in md.derivatives]
        self.inputs = [v for v in md.modelVariables
                       if v.causality == "input" and v.type == real and v.variability == "continuous"]
        self.outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == real]
        self.nx = self.m.nx

    def size(self, v) -> int:
        return N ** len(v.dimensions) if self.m.fmi3 else 1

    def get(self, v) -> list:
        if self.m.fmi3:
            return self.m.fmu.getFloat64([v.valueReference], nValues=self.size(v))
        return self.m.fmu.getReal([v.valueReference])

    def set_scalars(self, name, values):
        """The FMI 2.0 scalars name[1], ... or the FMI 3.0 array name."""
        if self.m.fmi3:
            self.m.fmu.setFloat64([self.m.vr[name]], list(values))
        else:
            self.m.set({f"{name}[{i + 1}]": v for i, v in enumerate(values)})

    def states_now(self) -> np.ndarray:
        z = np.empty(self.nx)
        self.m.raw("GetContinuousStates")(self.m.c, z.ctypes.data_as(POINTER(me_master.fmi2Real)), self.nx)
        return z

    def set_states(self, z: np.ndarray):
        z = np.ascontiguousarray(z, float)
        self.m.raw("SetContinuousStates")(self.m.c, z.ctypes.data_as(POINTER(me_master.fmi2Real)), self.nx)

    def unknowns_now(self) -> np.ndarray:
        """The state derivatives, then the Real outputs, element by element."""
        der = np.empty(self.nx)
        self.m.raw("GetDerivatives")(self.m.c, der.ctypes.data_as(POINTER(me_master.fmi2Real)), self.nx)
        return np.concatenate([der, *[self.get(v) for v in self.outputs]])

    def known_elements(self) -> list:
        """(variable, element index) of every known element: states, then inputs."""
        return [(v, i) for v in self.states + self.inputs for i in range(self.size(v))]

    def directional(self, seed: np.ndarray) -> np.ndarray:
        knowns = [v.valueReference for v in self.states + self.inputs]
        unknowns = [v.valueReference for v in self.derivatives + self.outputs]
        if self.m.fmi3:
            n_out = sum(self.size(v) for v in self.derivatives + self.outputs)
            return np.array(self.m.fmu.getDirectionalDerivative(unknowns, knowns, list(seed), n_out))
        return np.array(self.m.fmu.getDirectionalDerivative(unknowns, knowns, list(seed)))

    def moved(self, k: int, step: float) -> np.ndarray:
        """The unknowns with known element k moved by step (and put back after)."""
        v, i = self.known_elements()[k]
        if v in self.states:
            z = self.states_now()
            at = sum(self.size(s) for s in self.states[: self.states.index(v)]) + i
            z0 = z.copy()
            z[at] += step
            self.set_states(z)
            out = self.unknowns_now()
            self.set_states(z0)
            return out
        values = self.get(v)
        moved = list(values)
        moved[i] += step
        self._set_input(v, moved)
        out = self.unknowns_now()
        self._set_input(v, values)
        return out

    def _set_input(self, v, values):
        if self.m.fmi3:
            self.m.fmu.setFloat64([v.valueReference], values)
        else:
            self.m.fmu.setReal([v.valueReference], values)

    def free(self):
        self.m.free()


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", ["etsmc", "lti_plant"])
def test_directional_derivatives_are_central_differences(version, name):
    p = Probe(version, name)
    try:
        if name == "etsmc":   # away from e = 0, where nu bends most: e = y - yhat = 0.3
            p.set_states(np.array([0.5, 0.7]))
        else:
            p.set_states(np.array([0.4, -1.2]))
            p.m.set({"u": 0.9})
        known = p.known_elements()
        assert len(known) == (2 + N + 1 if name == "etsmc" else N + 2)
        for k in range(len(known)):
            seed = np.zeros(len(known))
            seed[k] = 1.0
            column = p.directional(seed)
            h = 1e-6
            central = (p.moved(k, h) - p.moved(k, -h)) / (2 * h)
            assert column.shape == central.shape
            scale = max(1.0, np.abs(central).max())
            assert np.abs(column - central).max() <= 1e-6 * scale, (known[k][0].name, column, central)
            assert np.abs(column).max() > 0, known[k][0].name   # every known acts on something
        # a combined seed is the sum of the columns (the Jacobian is linear in the seed)
        seed = np.linspace(-1.0, 2.0, len(known))
        columns = sum(s * p.directional(np.eye(len(known))[k]) for k, s in enumerate(seed))
        assert np.allclose(p.directional(seed), columns, rtol=1e-12, atol=1e-12)
    finally:
        p.free()


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", ["etsmc", "lti_plant"])
def test_declared_for_model_exchange_only(version, name):
    with zipfile.ZipFile(FMUS[(version, name)]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert root.find("ModelExchange").get("providesDirectionalDerivative") == "true"
    assert root.find("CoSimulation").get("providesDirectionalDerivative") == "false"


@pytest.mark.parametrize("version", ["2", "3"])
def test_a_parameter_is_no_known(version):
    p = Probe(version, "etsmc")
    try:
        gamma = p.m.vr["gamma"]
        unknown = p.derivatives[0].valueReference
        with pytest.raises(FMICallException):
            if p.m.fmi3:
                p.m.fmu.getDirectionalDerivative([unknown], [gamma], [1.0], 1)
            else:
                p.m.fmu.getDirectionalDerivative([unknown], [gamma], [1.0])
        assert any('("gamma") is not a known: a continuous state or a continuous Real input' in r.message
                   for r in p.m.log), p.m.log
    finally:
        p.free()


def test_the_plant_jacobian_is_a_b_c():
    """x' = A x + B u: the columns along x are A's, along u B; y's row is C."""
    p = Probe("2", "lti_plant")
    try:
        _, plant, _, _ = example_params("va", "estimateSampling")
        A, B, C = (np.asarray(plant[k], float) for k in ("A", "B", "C"))
        names = [v.name for v in p.outputs]
        for k, (v, _) in enumerate(p.known_elements()):
            column = p.directional(np.eye(len(p.known_elements()))[k])
            if v.name.startswith("x["):
                j = int(v.name[2:-1]) - 1
                assert np.array_equal(column[:N], A[:, j])
                assert column[N + names.index("y")] == C[j]
            elif v.name == "u":
                assert np.array_equal(column[:N], B)
        assert not math.isnan(column.sum())
    finally:
        p.free()
