"""The Section V-A loop through libcosim (Open Simulation Platform, via libcosimpy) with the
shipped ``osp/OspSystemStructure.xml`` as it is and libcosim's own fixed-step algorithm.

libcosim passes no input derivatives, so the plant holds u over each step: every mode's event
count over the full 30 s must equal that of our hold-u master (python/etsmc_tools/master.py).
libcosim drops FMI Enumeration variables; ``trigger`` is an Integer so that it sees and sets it.
"""

from __future__ import annotations

import re

import pytest

from etsmc_tools import interop
from etsmc_tools.examples import ALL_MODES, TRIGGER_MODES


@pytest.fixture(scope="module")
def libcosim_variables(etsmc_fmu, plant_fmu):
    """(name -> (type, causality)) of the controller as libcosim reads it from the config."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution

    ex = CosimExecution.from_osp_config_file(osp_path=str(interop.OSP_DIR))
    assert ex.num_slaves() == 2
    ctrl = ex.slave_index_from_instance_name("controller")
    return {v.name.decode(): (CosimVariableType(v.type), CosimVariableCausality(v.causality))
            for v in ex.slave_variables(ctrl)}


def test_libcosim_sees_trigger_as_integer_parameter(libcosim_variables):
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType

    assert libcosim_variables["trigger"] == (CosimVariableType.INTEGER,
                                             CosimVariableCausality.PARAMETER)


def test_config_names_every_trigger_code():
    text = interop.OSP_DIR.joinpath("OspSystemStructure.xml").read_text()
    named = dict(re.findall(r"(\d) = (\w+)", text))
    assert {mode: int(code) for code, mode in named.items()} == TRIGGER_MODES
    assert re.search(r'variable="trigger">\s*<Integer value="3"/>', text)


@pytest.mark.parametrize("mode", ALL_MODES)
def test_libcosim_run_equals_hold_master(mode, fmu_run):
    # estimateSampling: the configuration as it is (its InitialValue trigger = 3); the other
    # modes through libcosim's integer_initial_value
    run = interop.run_libcosim(None if mode == "estimateSampling" else mode, T=30.0)
    assert run["ok"] and run["time"] == pytest.approx(30.0, abs=1e-12)
    assert run["trigger"] == TRIGGER_MODES[mode]
    hold = fmu_run("va", mode, "hold")
    assert run["eventCount"] == hold["eventCount"][-1]
    assert run["y"] == pytest.approx(hold["y"][-1], rel=1e-12, abs=1e-12)


def test_trigger_names_in_the_log_and_in_the_error(etsmc_fmu):
    """Without an Enumeration the names reach the user through the logger: the rule chosen
    at the end of initialization, and every code when a code is refused."""
    from fmpy.fmi1 import FMICallException

    from etsmc_tools import master

    s = master.Slave(etsmc_fmu, "names", logging_on=True)
    try:
        s.setup(0.0)
        with pytest.raises(FMICallException):
            s.set({"trigger": 5})
        refused = s.messages()[-1]
        assert "trigger = 5" in refused
        for mode, code in TRIGGER_MODES.items():
            assert f"{code} = {mode}" in refused
        s.fmu.reset()
        s.setup(0.0)
        s.set({"trigger": TRIGGER_MODES["intermittent"]})
        s.enter_init()
        s.exit_init()
        assert "triggering rule 4 = intermittent" in s.messages()
    finally:
        s.free()
