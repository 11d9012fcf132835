"""FMU state get/set/serialize round trips through fmpy continue bit-identically (semantics section 7)."""

from __future__ import annotations

import numpy as np
import pytest

from etsmc_tools import master as M
from etsmc_tools.examples import example_params

OUT_C = ["u", "omega", "shat", "dhat", "yhat", "e", "interEventTime", "nextEventTime", "zenoBound"]
OUT_P = ["x[1]", "x[2]", "y", "d"]


class Loop:
    """The semantics section 4 derivative master over two Slaves, recording every output bit."""

    def __init__(self, ctrl_fmu, plant_fmu, mode, h=1e-3, ctrl=None, plant=None):
        ctrl_p, plant_p, _, _ = example_params("va", mode)
        self.h = h
        self.c = ctrl or M.Slave(ctrl_fmu)
        self.p = plant or M.Slave(plant_fmu)
        if ctrl is None:
            for s, prm in ((self.c, ctrl_p), (self.p, plant_p)):
                s.setup(0.0)
                s.set_params(prm)
            self.p.enter_init(); self.p.exit_init()
            x = self.p.get(["x[1]", "x[2]", "y"])
            self.c.enter_init(); self.c.set(dict(zip(["x[1]", "x[2]", "y"], x))); self.c.exit_init()
        self.vr_c = [self.c.vr[k] for k in OUT_C]
        self.vr_p = [self.p.vr[k] for k in OUT_P]

    def run(self, i0, n):
        rows = []
        for i in range(i0, i0 + n):
            t = i * self.h
            xp = self.p.fmu.getReal(self.vr_p)
            self.c.set({"x[1]": xp[0], "x[2]": xp[1], "y": xp[2]})
            u0 = self.c.get("u")
            self.c.do_step(t, self.h)
            u1 = self.c.get("u")
            self.p.set({"u": u0})
            self.p.fmu.setRealInputDerivatives([self.p.vr["u"]], [1], [(u1 - u0) / self.h])
            self.p.do_step(t, self.h)
            rows.append(self.c.fmu.getReal(self.vr_c) + self.p.fmu.getReal(self.vr_p)
                        + [self.c.get("eventCount"), self.c.get("triggered")])
        return np.array(rows, dtype=float)

    def free(self):
        self.c.free()
        self.p.free()


@pytest.mark.parametrize("mode", ["estimateSampling", "intermittent", "periodic"])
def test_get_set_state_continues_bit_identically(etsmc_fmu, plant_fmu, mode):
    L = Loop(etsmc_fmu, plant_fmu, mode)
    try:
        L.run(0, 400)
        sc, sp = L.c.fmu.getFMUstate(), L.p.fmu.getFMUstate()
        a = L.run(400, 400)
        L.c.fmu.setFMUstate(sc); L.p.fmu.setFMUstate(sp)
        b = L.run(400, 400)
        assert np.array_equal(a, b)          # bit-identical, NaN-free
        assert a[:, -2].max() > a[0, -2]     # events happened in the compared window
        # a state can be set again after further steps and after a free of another state
        L.c.fmu.setFMUstate(sc); L.p.fmu.setFMUstate(sp)
        c = L.run(400, 400)
        assert np.array_equal(a, c)
        L.c.fmu.freeFMUstate(sc); L.p.fmu.freeFMUstate(sp)
    finally:
        L.free()


@pytest.mark.parametrize("mode", ["estimateSampling", "intermittent"])
def test_serialized_state_into_fresh_instances(etsmc_fmu, plant_fmu, mode):
    L = Loop(etsmc_fmu, plant_fmu, mode)
    try:
        L.run(0, 300)
        sc, sp = L.c.fmu.getFMUstate(), L.p.fmu.getFMUstate()
        bc, bp = L.c.fmu.serializeFMUstate(sc), L.p.fmu.serializeFMUstate(sp)
        a = L.run(300, 500)
    finally:
        L.free()
    # fresh instances, only instantiated: restore the serialized state and continue
    c2, p2 = M.Slave(etsmc_fmu), M.Slave(plant_fmu)
    try:
        st_c = c2.fmu.deSerializeFMUstate(bc)
        st_p = p2.fmu.deSerializeFMUstate(bp)
        # serialize(deserialize(blob)) == blob
        assert c2.fmu.serializeFMUstate(st_c) == bc
        assert p2.fmu.serializeFMUstate(st_p) == bp
        c2.fmu.setFMUstate(st_c)
        p2.fmu.setFMUstate(st_p)
        L2 = Loop(etsmc_fmu, plant_fmu, mode, ctrl=c2, plant=p2)
        b = L2.run(300, 500)
        assert np.array_equal(a, b)
        c2.fmu.freeFMUstate(st_c)
        p2.fmu.freeFMUstate(st_p)
    finally:
        c2.free()
        p2.free()


def test_state_restores_after_error(etsmc_fmu, plant_fmu):
    """semantics section 7/9: after fmi2Error (a step that does not start where the last ended) the
    instance refuses further steps, fmi2SetFMUstate recovers it and the run continues
    bit-identically; fmi2Reset also recovers (back to instantiated, re-initializable)."""
    L = Loop(etsmc_fmu, plant_fmu, "estimateSampling")
    try:
        L.run(0, 200)
        sc, sp = L.c.fmu.getFMUstate(), L.p.fmu.getFMUstate()
        a = L.run(200, 200)
        L.c.fmu.setFMUstate(sc); L.p.fmu.setFMUstate(sp)
        n = len(L.c.log)
        with pytest.raises(Exception):
            L.c.do_step(0.5, 1e-3)
        with pytest.raises(Exception):
            L.c.do_step(0.2, 1e-3)
        msgs = [r.message for r in L.c.log[n:]]
        assert "not where the last step ended" in msgs[0], msgs
        assert "fmi2DoStep" in msgs[1] and "error" in msgs[1].lower(), msgs
        L.c.fmu.setFMUstate(sc)
        b = L.run(200, 200)
        assert np.array_equal(a, b)
        # fmi2Reset: back to instantiated, parameters at their defaults
        L.c.fmu.reset()
        L.c.setup(0.0)
        L.c.enter_init()
        L.c.set({"x[1]": 1.0, "x[2]": 0.0, "y": 0.8})
        L.c.exit_init()
        assert L.c.get("eventCount") == 1 and L.c.get("u") == 0.0 and L.c.get("yhat") == 0.8
        L.c.do_step(0.0, 1e-3)
        fresh = M.Slave(etsmc_fmu)
        try:
            fresh.setup(0.0); fresh.enter_init()
            fresh.set({"x[1]": 1.0, "x[2]": 0.0, "y": 0.8}); fresh.exit_init()
            fresh.do_step(0.0, 1e-3)
            assert fresh.fmu.getReal(L.vr_c) == L.c.fmu.getReal(L.vr_c)
        finally:
            fresh.free()
    finally:
        L.free()
