"""fmpy.container_fmu: the controller-plant loop packed into one container FMU.

The container exchanges values between steps without input derivatives, so it must equal
the 'hold' master of reference.py (u(t) held over [t, t+h]).  fmpy 0.3.32 needs a
work-around for connection types (see etsmc_tools.container)."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

from etsmc_tools import master as M
from etsmc_tools import reference as R
from etsmc_tools.container import build_loop_container
from etsmc_tools.examples import ALL_MODES, TRIGGER_MODES

import semantics


@pytest.fixture(scope="module")
def container(etsmc_fmu, plant_fmu, tmp_path_factory):
    return build_loop_container(etsmc_fmu, plant_fmu, 1e-3, tmp_path_factory.mktemp("c") / "loop.fmu")


@pytest.mark.parametrize("mode", ALL_MODES)
def test_container_equals_hold_master(container, mode):
    T, h = 3.0, 1e-3
    log = []
    res = simulate_fmu(str(container), stop_time=T, output_interval=h,
                       start_values={"trigger": TRIGGER_MODES[mode]}, logger=M.python_logger_for(log))
    ref = R.run_coupled("va", mode, "hold", T=T)
    assert len(res) == len(ref["t"])
    assert np.allclose(res["time"], ref["t"], rtol=0, atol=1e-12)
    # the container samples after each step: eventCount at t_i counts the checks up to t_i-1
    assert res["eventCount"][-1] == ref["eventCount"][-1]
    assert np.array_equal(res["eventCount"][1:], ref["eventCount"][:-1])
    tol = semantics.tolerances(ref)
    for k in ("y", "u", "yhat"):
        d = np.abs(res[k] - ref[k]).max()
        assert d <= tol[k], (k, d, tol[k])
    x = np.column_stack([res["x[1]"], res["x[2]"]])
    assert np.abs(x - ref["x"]).max() <= tol["x"]
    assert not [r for r in log if r.status >= 2], [r for r in log if r.status >= 2]
