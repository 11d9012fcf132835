"""The controller's output Clock `event` of the FMI 3.0 FMU (docs/fmi3.md, "The clock";
semantics section 12): declared as FMI 3.0 requires (absent from the FMI 2.0 description);
in the Model Exchange closed loop it ticks exactly at the loop's events (t0 included, no
tick elsewhere) for every trigger mode; in Co-Simulation with event mode it ticks exactly at
the communication points at which eventCount increases, and the loop's results are those of
the loop without event mode, bit for bit; the wrong calls are refused with a message."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from etsmc_tools import fmi3_master, me_master
from etsmc_tools.examples import ALL_MODES, example_params
from test_fmi3 import assert_same_run, fmi2_file, fmi3_file


def test_the_clock_is_an_fmi3_output_clock_only():
    """<Clock causality="output" intervalVariability="triggered"> after every other
    variable, listed as an Output; no FMI 2.0 variable of that name; hasEventMode."""
    md3 = read_model_description(str(fmi3_file("etsmc")))
    clock = next(v for v in md3.modelVariables if v.name == "event")
    assert (clock.type, clock.causality, clock.intervalVariability) == \
        ("Clock", "output", "triggered")
    assert clock.valueReference == max(v.valueReference for v in md3.modelVariables)
    assert clock in [u.variable for u in md3.outputs]
    assert md3.coSimulation.hasEventMode
    md2 = read_model_description(str(fmi2_file("etsmc", 2)))
    assert all(v.name != "event" for v in md2.modelVariables)
    plant = read_model_description(str(fmi3_file("lti_plant")))
    assert all(v.type != "Clock" for v in plant.modelVariables)


def _me_overrides(mode):
    # tauMin 1 ms (Model Exchange refuses 0 for the sampling modes); periodic every 10 ms
    return {"tauMin": 1e-3, **({"samplePeriod": 1e-2} if mode == "periodic" else {})}


@pytest.mark.parametrize("mode", ALL_MODES)
def test_model_exchange_clock_ticks_exactly_at_the_events(mode):
    """The loop's events are the instants at which eventCount increases (t0 included): the
    clock, read in each event mode after the event iteration, ticks at each of them once
    and nowhere else (the master enters event mode at spurious roots too)."""
    run = me_master.run_me("va", mode, T=2.0, overrides=_me_overrides(mode), rtol=1e-10,
                           max_step=1e-3, ctrl_path=fmi3_file("etsmc"),
                           plant_path=fmi3_file("lti_plant"))
    events = run["event_times"]
    assert events.size > 20 and events[0] == 0.0
    assert run["eventCount"][-1] == events.size
    assert np.array_equal(run["clock_ticks"], events)


def test_fmi2_model_exchange_loop_reads_no_clock():
    run = me_master.run_me("va", "estimateSampling", T=0.2, overrides=_me_overrides("x"),
                           ctrl_path=fmi2_file("etsmc", 2), plant_path=fmi2_file("lti_plant", 2))
    assert run["clock_ticks"].size == 0 and run["event_times"].size > 1


@pytest.mark.parametrize("mode", ALL_MODES)
def test_co_simulation_event_mode_ticks_where_event_count_increases(mode):
    """Co-Simulation with event mode (eventModeUsed): the clock ticks in the event mode after
    initialization (t0) and in the event mode at the end of each step whose fmi3DoStep
    sampled, i.e. at the communication points where eventCount has increased; the loop's x,
    y, u and eventCount are the loop's without event mode, bit for bit."""
    ctrl, plant, _, h = example_params("va", mode)
    kw = dict(ctrl_path=fmi3_file("etsmc"), plant_path=fmi3_file("lti_plant"))
    plain = fmi3_master.run_held(ctrl, plant, 1.0, h, **kw)
    evented = fmi3_master.run_held(ctrl, plant, 1.0, h, event_mode=True, **kw)
    assert_same_run(evented, plain)
    count = plain["eventCount"][:-1]  # count[i]: after the step that ends at point i + 1
    before = np.concatenate([[1], count[:-1]])
    increased = 1 + np.flatnonzero(count > before)
    expected = np.concatenate([[0], increased])
    ticks = np.round(evented["clock_ticks"] / h).astype(np.int64)
    assert np.allclose(evented["clock_ticks"], ticks * h, rtol=0, atol=1e-12)
    assert expected.size > 10
    assert np.array_equal(ticks, expected)


class _Controller(fmi3_master.Slave3):
    """The FMI 3.0 controller in Co-Simulation, initialized at t = 0."""

    def __init__(self, event_mode):
        super().__init__(fmi3_file("etsmc"), "controller", event_mode=event_mode)
        self.fmu.setFloat64([self.vr["x"]], [1.0, 0.0])
        self.fmu.setFloat64([self.vr["y"]], [0.8])
        self.fmu.enterInitializationMode(startTime=0.0, stopTime=1.0)
        self.fmu.exitInitializationMode()

    def refused(self, call, *args, message):
        """`call` fails with fmi3Error and logs `message`."""
        with pytest.raises(FMICallException):
            call(*args)
        assert any(m.startswith(message) for _, _, m in self.log), (message, self.log)
        self.fmu.reset()
        self.log.clear()


def test_event_mode_calls_follow_the_state_table():
    """The clock is read once per event (reading deactivates it), only in event mode;
    fmi3DoStep is refused in event mode, fmi3EnterStepMode outside it."""
    c = _Controller(event_mode=True)
    clock = c.clocks
    try:
        assert c.fmu.getClock(clock) == [True]       # t0, in the event mode after initialization
        assert c.fmu.getClock(clock) == [False]      # read once
        c.refused(c.fmu.doStep, 0.0, 1e-3, message="fmi3DoStep is not allowed in state event mode")
        c.fmu.setFloat64([c.vr["x"]], [1.0, 0.0])
        c.fmu.enterInitializationMode(startTime=0.0)
        c.fmu.exitInitializationMode()
        c.fmu.enterStepMode()
        c.refused(c.fmu.enterStepMode, message="fmi3EnterStepMode is not allowed in state step complete")
        c.fmu.enterInitializationMode(startTime=0.0)
        c.fmu.exitInitializationMode()
        c.fmu.enterStepMode()
        c.refused(c.fmu.getClock, clock, message="fmi3GetClock is not allowed in state step complete")
    finally:
        c.free()


def test_wrong_clock_calls_are_refused_with_messages():
    """Without eventModeUsed the FMU steps as before and refuses fmi3EnterEventMode;
    fmi3GetClock of a variable that is no clock, fmi3SetClock of the output clock and a
    Float64 get of the clock are refused, each with a message naming the variable."""
    plain = _Controller(event_mode=False)
    try:
        assert plain.fmu.doStep(0.0, 1e-3)[0] is False  # no eventHandlingNeeded without event mode
        plain.refused(plain.fmu.enterEventMode, message="fmi3EnterEventMode is not allowed in "
                      "state step complete: a Co-Simulation instance has an event mode only when "
                      "instantiated with eventModeUsed")
    finally:
        plain.free()
    c = _Controller(event_mode=True)
    vr_u, vr_event = c.vr["u"], c.vr["event"]
    try:
        c.refused(c.fmu.getClock, [vr_u],
                  message=f'fmi3GetClock: value reference {vr_u} is "u", a Float64 variable, not Clock')
        for setup in range(2):
            c.fmu.enterInitializationMode(startTime=0.0)
            c.fmu.exitInitializationMode()
            if setup == 0:
                c.refused(c.fmu.setClock, [vr_event], [True],
                          message='fmi3SetClock: "event" is an output clock')
            else:
                c.refused(c.fmu.getFloat64, [vr_event],
                          message=f'fmi3GetFloat64: value reference {vr_event} is "event", a Clock, not Float64')
    finally:
        c.free()


def test_fmu_state_keeps_the_clock_of_its_event_mode():
    """A state saved in event mode with the t0 tick unread restores it; its serialized form
    restores no active clock; an instance without event mode refuses a state of event mode."""
    c = _Controller(event_mode=True)
    try:
        state = c.fmu.getFMUState()
        serialized = c.fmu.serializeFMUState(state)
        assert c.fmu.getClock(c.clocks) == [True]
        c.fmu.setFMUState(state)
        assert c.fmu.getClock(c.clocks) == [True]
        restored = c.fmu.deserializeFMUState(serialized)
        c.fmu.setFMUState(restored)
        assert c.fmu.getClock(c.clocks) == [False]
        c.fmu.enterStepMode()
        assert c.fmu.doStep(0.0, 1e-3)[0] is False  # the t0 sample is not taken again
        for s in (state, restored):
            c.fmu.freeFMUState(s)
    finally:
        c.free()
    # one live fmpy instance of the library at a time: fmpy's freeLibrary unloads it
    plain = _Controller(event_mode=False)
    try:
        foreign = plain.fmu.deserializeFMUState(serialized)
        plain.refused(plain.fmu.setFMUState, foreign,
                      message="fmi3SetFMUState: the state was taken in event mode, and this "
                      "Co-Simulation instance has no event mode")
        plain.fmu.freeFMUState(foreign)
    finally:
        plain.free()
