"""The FMI 3.0 FMUs (dist/fmi3/, docs/fmi3.md): valid, simulated by fmpy in both interfaces as
the FMI 2.0 FMUs are, and in the held-input
closed loop through fmpy.fmi3.FMU3Slave bit for bit the FMI 2.0 pair's held-input loop
(events, x, y, u) for every trigger mode of V-A and V-B; the state dimension n = 1, 3, 6
set through the structural parameter of the one binary, each bit for bit the FMI 2.0 build
for that n; n above the binary's maximum refused with a message; the Model Exchange closed
loop of both FMI 3.0 FMUs through fmpy.fmi3.FMU3Model with the events and trajectories of
the FMI 2.0 pair's."""
from __future__ import annotations

import pathlib
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model
from fmpy.validation import validate_fmu

from etsmc_tools import fmi3_master, master, me_master
from etsmc_tools.examples import ALL_MODES, example_params
from test_dimensions import FMI3_FUNCTIONS

DIST = pathlib.Path(__file__).resolve().parents[2] / "dist"
FMI3 = DIST / "fmi3"
MAX_DIMENSION = 16  # fmi_export::fmi3::MAX_DIMENSION, declared as n's max in modelDescription.xml


def fmi3_file(name):
    path = FMI3 / f"{name}.fmu"
    assert path.exists(), f"{path} is missing: run scripts/build-fmus"
    return path


def fmi2_file(name, n):
    path = DIST / (f"{name}.fmu" if n == 2 else f"n{n}/{name}.fmu")
    assert path.exists(), f"{path} is missing: run scripts/build-fmus 1 3 4 6 2"
    return path


@pytest.mark.parametrize("name", ["etsmc", "lti_plant"])
def test_validate_fmu_reports_no_problems(name):
    assert validate_fmu(str(fmi3_file(name))) == []


@pytest.mark.parametrize("name", ["etsmc", "lti_plant"])
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_simulate_fmu_runs_as_the_fmi2_fmu(name, interface):
    """fmpy's simulate_fmu drives the FMI 3.0 FMU alone in either interface (FMU3Slave,
    FMU3Model with fmpy's CVODE) to the values of the FMI 2.0 FMU under the same driver."""
    run = {v: simulate_fmu(str(path), fmi_type=interface, stop_time=1.0, output_interval=0.01)
           for v, path in (("3", fmi3_file(name)), ("2", fmi2_file(name, 2)))}
    assert run["3"]["time"][-1] == pytest.approx(1.0)
    assert np.array_equal(run["3"]["time"], run["2"]["time"])
    names = [k for k in run["3"].dtype.names if k != "time"]
    assert len(names) >= 3
    for key in names:
        value = run["3"][key]
        if value.ndim == 2:  # an array: the FMI 2.0 FMU's x[1], x[2], ...
            fmi2 = np.stack([run["2"][f"{key}[{i + 1}]"] for i in range(value.shape[1])], axis=1)
        else:
            fmi2 = run["2"][key]
        assert np.array_equal(value, fmi2), key


@pytest.mark.parametrize("name", ["etsmc", "lti_plant"])
def test_one_library_exports_both_versions(name, tmp_path):
    """The FMI 3.0 archive holds the FMI 2.0 archive's library: fmi2* and fmi3* symbols."""
    with zipfile.ZipFile(fmi3_file(name)) as z:
        so = z.extract(f"binaries/x86_64-linux/{name}.so", tmp_path)
    with zipfile.ZipFile(fmi2_file(name, 2)) as z:
        so2 = z.extract(f"binaries/linux64/{name}.so", tmp_path)
    assert pathlib.Path(so).read_bytes() == pathlib.Path(so2).read_bytes()
    out = subprocess.run(["nm", "-D", "--defined-only", so], check=True, capture_output=True,
                         text=True).stdout
    symbols = {line.split()[-1] for line in out.splitlines() if "fmi3" in line}
    assert symbols == FMI3_FUNCTIONS


class Slave3(fmi3_master.Slave3):
    """An FMI 3.0 Co-Simulation instance of dist/fmi3/NAME.fmu."""

    def __init__(self, name, instance_name, n=None):
        super().__init__(fmi3_file(name), instance_name, n)


def run_held_fmi3(ctrl_params, plant_params, T, h, n=None):
    return fmi3_master.run_held(ctrl_params, plant_params, T, h, n, ctrl_path=fmi3_file("etsmc"),
                                plant_path=fmi3_file("lti_plant"))


def assert_same_run(fmi3, fmi2):
    for key in ("x", "y", "u", "eventCount"):
        a, b = np.asarray(fmi3[key]), np.asarray(fmi2[key])
        assert a.shape == b.shape, key
        assert np.array_equal(a.view(np.int64) if a.dtype == float else a,
                              b.view(np.int64) if b.dtype == float else b), \
            f"{key} differs first at sample {np.flatnonzero((a != b).reshape(len(a), -1).any(axis=1))[0]}"


CASES = [("va", mode, 3.0) for mode in ALL_MODES] + [("vb", mode, None) for mode in ALL_MODES]


@pytest.mark.parametrize("example,mode,T", CASES)
def test_held_input_loop_is_the_fmi2_loop_bit_for_bit(example, mode, T):
    ctrl, plant, T0, h = example_params(example, mode)
    T = T0 if T is None else T
    fmi2 = master.run_coupled_params(ctrl, plant, T, h, coupling="hold")
    fmi3 = run_held_fmi3(ctrl, plant, T, h)
    assert fmi2["eventCount"][-1] > 1
    assert_same_run(fmi3, fmi2)


def dimension_params(n):
    """A stable n-dimensional chain: the V-A controller and plant generalised to n states."""
    A = np.diag([-1.0 - 0.5 * i for i in range(n)]) + np.diag([0.5] * (n - 1), 1)
    B = [0.0] * (n - 1) + [0.02]
    C = [0.8] + [1.5 / n] * (n - 1) if n > 1 else [0.8]
    ctrl, plant, _, h = example_params("va", "estimateSampling")
    for p in (ctrl, plant):
        p["A"], p["B"], p["C"] = A.tolist(), B, C
    plant["x0"] = [1.0] + [0.0] * (n - 1)
    return ctrl, plant, h


@pytest.mark.parametrize("n", [1, 3, 6])
def test_structural_parameter_n_is_the_fmi2_build_for_n(n):
    ctrl, plant, h = dimension_params(n)
    fmi2 = master.run_coupled_params(ctrl, plant, 1.0, h, coupling="hold",
                                     ctrl_path=fmi2_file("etsmc", n),
                                     plant_path=fmi2_file("lti_plant", n))
    fmi3 = run_held_fmi3(ctrl, plant, 1.0, h, n=n)
    assert fmi3["x"].shape == (int(round(1.0 / h)) + 1, n)
    assert_same_run(fmi3, fmi2)


def test_n_above_the_maximum_is_refused_with_a_message():
    s = Slave3("lti_plant", "plant")
    try:
        s.fmu.enterConfigurationMode()
        with pytest.raises(FMICallException):
            s.fmu.setUInt64([s.vr["n"]], [MAX_DIMENSION + 1])
        assert any(f"n = {MAX_DIMENSION + 1} is outside 1..={MAX_DIMENSION}" in m
                   for _, _, m in s.log), s.log
    finally:
        s.fmu.freeInstance()
        s.fmu.freeLibrary()


def test_fmu_state_restores_and_serializes_and_belongs_to_its_n():
    """A saved state taken mid-run, restored (in memory and from its serialized form),
    repeats the run bit for bit; a state of n = 2 is refused by an instance with n = 3."""
    s = Slave3("lti_plant", "plant")
    try:
        s.fmu.enterInitializationMode(startTime=0.0)
        s.fmu.exitInitializationMode()
        vr_x = [s.vr["x"]]
        s.fmu.doStep(0.0, 0.1)
        state = s.fmu.getFMUState()
        serialized = s.fmu.serializeFMUState(state)
        s.fmu.doStep(0.1, 0.1)
        after = s.fmu.getFloat64(vr_x, nValues=2)
        s.fmu.setFMUState(state)
        s.fmu.doStep(0.1, 0.1)
        assert s.fmu.getFloat64(vr_x, nValues=2) == after
        restored = s.fmu.deserializeFMUState(serialized)
        s.fmu.setFMUState(restored)
        s.fmu.doStep(0.1, 0.1)
        assert s.fmu.getFloat64(vr_x, nValues=2) == after
        s.fmu.freeFMUState(state)
        s.fmu.freeFMUState(restored)
    finally:
        s.free()
    other = Slave3("lti_plant", "plant3", n=3)
    try:
        other.fmu.enterInitializationMode(startTime=0.0)
        other.fmu.exitInitializationMode()
        with pytest.raises(FMICallException):
            other.fmu.deserializeFMUState(serialized)
        assert any("serialized by another FMU" in m for _, _, m in other.log), other.log
    finally:
        other.free()


def _me_overrides(mode):
    # tauMin 1 ms (Model Exchange refuses 0 for the sampling modes); periodic every 10 ms
    return {"tauMin": 1e-3, **({"samplePeriod": 1e-2} if mode == "periodic" else {})}


def assert_same_me_run(fmi3, fmi2):
    """Equal event counts, event times and trajectories (grid and event rows), bit for bit."""
    assert fmi3["event_times"].size == fmi2["event_times"].size
    assert np.array_equal(fmi3["event_times"], fmi2["event_times"])
    for key in ("t", "x", "y", "u", "yhat", "eventCount"):
        assert np.array_equal(fmi3[key], fmi2[key]), key
    for key in ("steps", "rhs", "time_events", "state_events", "step_events"):
        assert fmi3["meta"][key] == fmi2["meta"][key], key


@pytest.mark.parametrize("example,T", [("va", 2.0), ("vb", 10.0)])
@pytest.mark.parametrize("mode", ALL_MODES)
def test_model_exchange_loop_is_the_fmi2_loop(example, T, mode):
    """Both FMI 3.0 FMUs as fmpy.fmi3.FMU3Model, integrated together by the closed-loop
    Model Exchange master (CVODE with root finding on the event indicators, fmi3SetTime,
    fmi3SetContinuousStates, fmi3GetContinuousStateDerivatives, fmi3GetEventIndicators,
    fmi3UpdateDiscreteStates, fmi3CompletedIntegratorStep): the events and the trajectories
    of the same master over the FMI 2.0 pair (FMU2Model)."""
    kw = dict(T=T, overrides=_me_overrides(mode), rtol=1e-10, max_step=1e-3)
    fmi2 = me_master.run_me(example, mode, ctrl_path=fmi2_file("etsmc", 2),
                            plant_path=fmi2_file("lti_plant", 2), **kw)
    fmi3 = me_master.run_me(example, mode, ctrl_path=fmi3_file("etsmc"),
                            plant_path=fmi3_file("lti_plant"), **kw)
    assert fmi2["meta"]["state_events"] + fmi2["meta"]["time_events"] > 50
    assert fmi3["eventCount"][-1] == fmi3["event_times"].size
    assert_same_me_run(fmi3, fmi2)


def test_model_exchange_loop_with_n_set_in_configuration_mode():
    """n = 3 through the structural parameter in Model Exchange: the FMI 2.0 build for n = 3."""
    ctrl, plant, _ = dimension_params(3)
    ctrl["tauMin"] = 1e-3
    kw = dict(T=1.0, rtol=1e-10, max_step=1e-3)
    fmi2 = me_master.run_me_params(ctrl, plant, ctrl_path=fmi2_file("etsmc", 3),
                                   plant_path=fmi2_file("lti_plant", 3), **kw)
    fmi3 = me_master.run_me_params(ctrl, plant, ctrl_path=fmi3_file("etsmc"),
                                   plant_path=fmi3_file("lti_plant"), **kw)
    assert fmi3["x"].shape[1] == 3 and fmi3["event_times"].size > 10
    assert_same_me_run(fmi3, fmi2)


def test_refused_calls_name_the_fmi3_function():
    """What the instance refuses is logged with the FMI 3.0 function's name, never an
    FMI 2.0 one (the version-neutral instance's messages are spelled per version):
    fmi3DoStep before initialization, fmi3EnterInitializationMode with a start time that is
    not finite, and in Model Exchange fmi3SetTime with a time that is not finite."""
    early = Slave3("lti_plant", "early")
    try:
        with pytest.raises(FMICallException):
            early.fmu.doStep(0.0, 0.1)
    finally:
        early.free()
    start = Slave3("lti_plant", "start")
    try:
        with pytest.raises(FMICallException):
            start.fmu.enterInitializationMode(startTime=float("inf"))
    finally:
        start.free()
    md, unzipdir = master.load(fmi3_file("lti_plant"))
    me_log = []
    me = FMU3Model(guid=md.guid, unzipDirectory=unzipdir,
                   modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    me.instantiate(logMessage=lambda env, status, category, message:
                   me_log.append(message.decode()))
    try:
        me.enterInitializationMode(startTime=0.0)
        me.exitInitializationMode()
        me.enterContinuousTimeMode()
        with pytest.raises(FMICallException):
            me.setTime(float("inf"))
    finally:
        me.freeInstance()
        me.freeLibrary()
    messages = [m for _, _, m in early.log + start.log] + me_log
    for expected in ("fmi3DoStep is not allowed in state",
                     "fmi3EnterInitializationMode: startTime = inf is not finite",
                     "fmi3SetTime: time = inf is not finite"):
        assert any(m.startswith(expected) for m in messages), messages
    assert not any("fmi2" in m for m in messages), messages
