"""Errors and bad input through fmpy (semantics section 7, 9): every error returns a status (fmpy raises
FMICallException for fmi2Error), never crashes, and is logged through the logger callback
with the instance name and a sentence that names the cause."""

from __future__ import annotations

import contextlib
import ctypes
import math
import pathlib

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CoSimulation, fmi2ModelExchange

from etsmc_tools import master as M

ERROR = 3


def _errors(s, since=0):
    return [r for r in s.log[since:] if r.status >= ERROR]


def _assert_logged(s, since, *words, instance=None):
    errs = _errors(s, since)
    assert errs, f"no error was logged (log: {s.log[since:]})"
    text = " | ".join(r.message for r in errs)
    for w in words:
        assert w.lower() in text.lower(), f"{w!r} not in the logged error(s): {text}"
    assert all(r.instance == (instance or s.name) for r in errs), [r.instance for r in errs]


def _refuses(s, call, *words, status=None, instance=None):
    """``call()`` raises FMICallException (with ``status`` when given) and logs an error that
    names each of ``words``."""
    n = len(s.log)
    with pytest.raises(FMICallException) as ei:
        call()
    if status is not None:
        assert ei.value.status == status
    _assert_logged(s, n, *words, instance=instance)


@contextlib.contextmanager
def _freed(s):
    """``s``, freed at the end of the block."""
    try:
        yield s
    finally:
        s.free()


def _ctrl(path, init=True, **params):
    s = M.Slave(path)
    s.setup(0.0)
    if params:
        s.set(params)
    if init:
        s.enter_init()
        s.set({"x[1]": 1.0, "x[2]": 0.0, "y": 0.8})
        s.exit_init()
    return s


def _plant(path, init=True):
    s = M.Slave(path)
    s.setup(0.0)
    if init:
        s.enter_init()
        s.exit_init()
    return s


@pytest.fixture(params=["etsmc", "lti_plant"])
def fmu(request, etsmc_fmu, plant_fmu):
    return etsmc_fmu if request.param == "etsmc" else plant_fmu


def _new(path, init=True):
    return _ctrl(path, init) if path.stem == "etsmc" else _plant(path, init)


# ------------------------------------------------------------------------------------------
def test_wrong_guid(fmu):
    with pytest.raises(M.InstantiateError) as ei:
        M.Slave(fmu, instance_name="wrongGuid", guid="{00000000-0000-0000-0000-000000000000}")
    log = ei.value.log
    assert log and log[0].status >= ERROR and "GUID" in log[0].message, log
    assert all(r.instance == "wrongGuid" for r in log)


def test_wrong_fmu_type(fmu):
    """An fmuType that is neither ModelExchange nor CoSimulation: instantiate returns NULL
    (and logs why); both interfaces instantiate (semantics section 10)."""
    md, unzipdir = M.load(fmu)
    log = []
    key = 987654
    M._LOGS[key] = log
    try:
        cb = M.make_callbacks(key)
        f = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="asME")
        resource = pathlib.Path(unzipdir, "resources").as_uri().encode()
        comp = f.fmi2Instantiate(b"asType7", 7, md.guid.encode(), resource, ctypes.byref(cb), 0, 0)
        assert not comp
        assert log and log[0].status >= ERROR and "fmuType 7" in log[0].message, log
        for name, kind in [(b"asCS", fmi2CoSimulation), (b"asME", fmi2ModelExchange)]:
            comp = f.fmi2Instantiate(name, kind, md.guid.encode(), resource, ctypes.byref(cb), 0, 0)
            assert comp
            f.fmi2FreeInstance(comp)
    finally:
        M._LOGS.pop(key, None)


@pytest.mark.parametrize("getter", ["getReal", "getInteger", "getBoolean"])
def test_unknown_value_reference_get(fmu, getter):
    with _freed(_new(fmu)) as s:
        _refuses(s, lambda: getattr(s.fmu, getter)([999]), "unknown value reference", "999", status=ERROR)


def test_unknown_value_reference_set(fmu):
    with _freed(_new(fmu, init=False)) as s:
        _refuses(s, lambda: s.fmu.setReal([999], [1.0]), "unknown value reference", "999")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
def test_non_finite_input(etsmc_fmu, plant_fmu, bad):
    for path, name in ((etsmc_fmu, "y"), (etsmc_fmu, "x[2]"), (plant_fmu, "u"), (plant_fmu, "dIn")):
        with _freed(_new(path)) as s:
            _refuses(s, lambda: s.set({name: bad}), name, "finite")


def test_non_finite_input_derivative(etsmc_fmu, plant_fmu):
    for path, name in ((etsmc_fmu, "y"), (plant_fmu, "u")):
        with _freed(_new(path)) as s:
            _refuses(s, lambda: s.fmu.setRealInputDerivatives([s.vr[name]], [1], [math.nan]), "finite")


def test_input_derivative_of_a_non_input(etsmc_fmu):
    with _freed(_new(etsmc_fmu)) as s:
        _refuses(s, lambda: s.fmu.setRealInputDerivatives([s.vr["K"]], [1], [1.0]), "K")


@pytest.mark.parametrize("h", [0.0, -1e-3, math.nan, math.inf], ids=["zero", "negative", "nan", "inf"])
def test_bad_step_size(fmu, h):
    with _freed(_new(fmu)) as s:
        reals = [v.valueReference for v in s.md.modelVariables if v.type == "Real"]
        before = s.fmu.getReal(reals)
        _refuses(s, lambda: s.do_step(0.0, h), "communicationStepSize")
        after = s.fmu.getReal(reals)
        np.testing.assert_array_equal(before, after)     # state unchanged (getters still answer)


def test_step_not_starting_where_last_ended(fmu):
    with _freed(_new(fmu)) as s:
        s.do_step(0.0, 1e-3)
        _refuses(s, lambda: s.do_step(2e-3, 1e-3), "not where the last step ended")


def test_step_start_within_a_few_ulps_is_accepted(fmu):
    with _freed(_new(fmu)) as s:
        t = 0.0
        for _ in range(10):                     # accumulated time: 10 * 0.1 != 1.0 exactly
            s.do_step(t, 0.1)
            t += 0.1
        s.do_step(1.0, 0.1)                     # a fresh product is a few ulps away: fine
        s.do_step(np.nextafter(1.1, 2.0), 0.1)  # 1 ulp off: fine
        _refuses(s, lambda: s.do_step(1.2 + 1e-12, 0.1), "not where the last step ended")  # far more than a few ulps: refused


def test_step_past_stop_time(fmu):
    with _freed(M.Slave(fmu)) as s:
        s.setup(0.0, stop=1e-3)
        s.enter_init()
        if fmu.stem == "etsmc":
            s.set({"x[1]": 1.0, "x[2]": 0.0, "y": 0.8})
        s.exit_init()
        s.do_step(0.0, 1e-3)
        _refuses(s, lambda: s.do_step(1e-3, 1e-3), "stop time")


@pytest.mark.parametrize("name, value", [("lambda", 3.0), ("A[2,1]", -1.0), ("epsilon", 0.1), ("startOnSurface", True)])
def test_fixed_parameter_after_initialization(etsmc_fmu, name, value):
    with _freed(_ctrl(etsmc_fmu)) as s:
        _refuses(s, lambda: s.set({name: value}), name, "fixed")


def test_fixed_parameter_after_initialization_plant(plant_fmu):
    with _freed(_plant(plant_fmu)) as s:
        _refuses(s, lambda: s.set({"x0[1]": 3.0}), "x0[1]", "fixed")


def test_setting_an_output(etsmc_fmu):
    with _freed(_ctrl(etsmc_fmu, init=False)) as s:
        _refuses(s, lambda: s.set({"u": 1.0}), "u")


@pytest.mark.parametrize("params, words", [
    ({"B[2]": 0.0}, ["CB"]),
    ({"epsilon": 0.0}, ["epsilon"]),
    ({"epsilon": -1.0}, ["epsilon"]),
    ({"rho": math.inf}, ["rho", "finite"]),
    ({"A[1,1]": math.nan}, ["A[1,1]", "finite"]),
], ids=["CB0", "eps0", "epsneg", "rhoinf", "Anan"])
def test_bad_parameters_at_exit_of_initialization(etsmc_fmu, params, words):
    with _freed(M.Slave(etsmc_fmu)) as s:
        s.setup(0.0)
        try:
            s.set(params)           # a non-finite parameter may be refused here already
        except FMICallException:
            _assert_logged(s, 0, *words)
            return
        s.enter_init()
        _refuses(s, lambda: s.exit_init(), *words)


def test_call_outside_its_states(fmu):
    with _freed(M.Slave(fmu)) as s:
        _refuses(s, lambda: s.do_step(0.0, 1e-3), "fmi2DoStep", "instantiated")  # instantiated, not initialized
        with _freed(_new(fmu)) as s2:
            # already in step mode
            _refuses(s2, lambda: s2.fmu.exitInitializationMode(), "fmi2ExitInitializationMode")


def test_output_derivative_order_too_high(fmu):
    with _freed(_new(fmu)) as s:
        name = "u" if fmu.stem == "etsmc" else "y"
        _refuses(s, lambda: s.fmu.getRealOutputDerivatives([s.vr[name]], [2]), "order")


def _blob(s):
    st = s.fmu.getFMUstate()
    b = s.fmu.serializeFMUstate(st)
    s.fmu.freeFMUstate(st)
    return b


@pytest.mark.parametrize("kind", ["truncated", "bitflip", "empty", "garbage", "padded"])
def test_bad_state_blob(fmu, kind):
    with _freed(_new(fmu)) as s:
        s.do_step(0.0, 1e-3)
        blob = _blob(s)
        if kind == "truncated":
            bad = blob[: len(blob) // 2]
        elif kind == "bitflip":
            b = bytearray(blob); b[len(b) // 2] ^= 0x10; bad = bytes(b)
        elif kind == "empty":
            bad = b""
        elif kind == "garbage":
            bad = bytes(range(256)) * 2
        else:
            bad = blob + b"\0"
        _refuses(s, lambda: s.fmu.deSerializeFMUstate(bad), "fmi2DeSerializeFMUstate")


def test_state_blob_of_the_other_fmu(etsmc_fmu, plant_fmu):
    c, p = _ctrl(etsmc_fmu), _plant(plant_fmu)
    try:
        blob = _blob(p)
        n = len(c.log)
        with pytest.raises(FMICallException):
            c.fmu.deSerializeFMUstate(blob)
        _assert_logged(c, n, "fmi2DeSerializeFMUstate")
    finally:
        c.free()
        p.free()


def test_error_state_then_free_is_clean(fmu):
    """After an error every setter and fmi2DoStep is refused until restore/reset; getters
    still answer; fmi2FreeInstance works."""
    s = _new(fmu)
    try:
        with pytest.raises(FMICallException):
            s.fmu.getReal([999])
        vals = s.fmu.getReal([0, 1])
        assert all(math.isfinite(v) for v in vals)
        with pytest.raises(FMICallException):
            s.do_step(0.0, 1e-3)
        n = len(s.log)
        with pytest.raises(FMICallException):
            s.set({list(s.vr)[0]: 0.0})
        assert _errors(s, n)
    finally:
        s.free()
