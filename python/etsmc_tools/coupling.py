"""The one fmpy coupling loop: the semantics section 4 master's step over two Co-Simulation
instances, the controller ``etsmc`` and a plant with outputs ``x[i]``, ``y`` and input ``u``.

One step from t to t + h (Gauss-Seidel, controller first):

    controller.set(x(t), y(t));  u0 = controller.get(u);  controller.doStep(t, h);  u1 = controller.get(u)
    plant.set(u = u0);  [plant.setRealInputDerivatives(u, (u1 - u0) / h)];  plant.doStep(t, h)

with the input derivative for ``coupling='derivative'`` and u held for ``'hold'``.
FMI 3.0 instances (``fmpy.fmi3.FMU3Slave``) step the same loop through fmi3GetFloat64,
fmi3SetFloat64 and fmi3DoStep, u held (FMI 3.0 Co-Simulation has no input derivatives:
docs/fmi3.md); their value references are those of the arrays (``x``), so that one call
moves x and y as the FMI 2.0 loop's call moves ``x[1]`` ... ``x[n]``, ``y``.
``ctrl_derivatives`` also hands the controller the plant's output derivatives x'(t), y'(t)
(read after u0 was set on the plant) through fmi2SetRealInputDerivatives.

Every master of this package (etsmc_tools.master, etsmc_tools.variable_step,
etsmc_tools.interop, etsmc_sweep.runner, bench/python/fmpy_coupled.py) steps through
:class:`Coupling`; they differ only in what they record and how they choose t and h. The
calls go through the raw fmi2 functions of ``fmpy.fmi2.FMU2Slave`` on preallocated ctypes
arrays, looked up on the instance at each call, so that a benchmark may wrap them.
"""

from __future__ import annotations

import ctypes

from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2ValueReference

COUPLINGS = ("derivative", "hold")


def _vrs(vr: dict, names, fmi3: bool = False) -> ctypes.Array:
    """The value references of scalar ``names``; for FMI 3.0 those of their variables,
    ``x[1]`` ... ``x[n]`` being the elements of the array ``x`` (whole arrays, in order)."""
    names = list(names)
    if fmi3:
        names = [s for i, s in enumerate(names)
                 if "[" not in s or i == 0 or names[i - 1].split("[")[0] != s.split("[")[0]]
        names = [s.split("[")[0] for s in names]
    return (fmi2ValueReference * len(names))(*[vr[s] for s in names])


# The value accessors the loop calls, by FMI version (FMI 3.0's also take nValues, the
# length of the value array).
_ACCESSORS = {
    2: {"get_real": "fmi2GetReal", "set_real": "fmi2SetReal",
        "get_integer": "fmi2GetInteger", "get_boolean": "fmi2GetBoolean"},
    3: {"get_real": "fmi3GetFloat64", "set_real": "fmi3SetFloat64",
        "get_integer": "fmi3GetInt32", "get_boolean": "fmi3GetBoolean"},
}


class _Calls:
    """The raw fmi2 or fmi3 functions the loop calls, on ctypes arrays."""

    def __init__(self, fmi3: bool):
        self.fmi3 = fmi3
        self.names = _ACCESSORS[3 if fmi3 else 2]
        self.flags = [ctypes.c_bool() for _ in range(3)]
        self.last_time = ctypes.c_double()

    def values(self, accessor: str, fmu, vrs, values) -> None:
        """``fmu``'s ``accessor`` (``get_real``, ``set_real``, ``get_integer`` or
        ``get_boolean``) of ``vrs`` on the array ``values``."""
        sized = (len(values),) if self.fmi3 else ()
        getattr(fmu, self.names[accessor])(fmu.component, vrs, len(vrs), values, *sized)

    def do_step(self, fmu, t, h):
        """fmi2DoStep or fmi3DoStep; returns fmi3DoStep's eventHandlingNeeded (False for FMI 2.0)."""
        if self.fmi3:
            event, terminate, early = (ctypes.byref(f) for f in self.flags)
            fmu.fmi3DoStep(fmu.component, t, h, True, event, terminate, early,
                           ctypes.byref(self.last_time))
            return self.flags[0].value
        fmu.fmi2DoStep(fmu.component, t, h, 1)
        return False


class Coupling:
    """The controller and the plant wired for the step of the module docstring.

    ``ctrl``, ``plant``: fmpy.fmi2.FMU2Slave instances (instantiated); ``ctrl_vr``,
    ``plant_vr``: their value references by variable name; ``n``: the state dimension.
    ``after_real``, ``after_int``, ``after_bool``: controller outputs read after each
    controller step into :attr:`reals`, :attr:`ints`, :attr:`bools` (``after_real`` starts with
    ``u``, which is u1).

    :attr:`xy` holds the plant's x, y as last read (:meth:`read_plant`, and after every step).

    ``on_event``: for an FMI 3.0 controller instantiated with eventModeUsed, called with the
    communication point t + h when the controller's fmi3DoStep returned eventHandlingNeeded
    (it then handles the event mode there, before the plant steps).
    """

    def __init__(self, ctrl, ctrl_vr: dict, plant, plant_vr: dict, n: int,
                 coupling: str = "derivative", ctrl_derivatives: bool = False,
                 after_real=("u",), after_int=(), after_bool=(), on_event=None):
        if coupling not in COUPLINGS:
            raise ValueError(f"coupling must be one of {COUPLINGS}, not {coupling!r}")
        after_real = list(after_real)
        if not after_real or after_real[0] != "u":
            raise ValueError("after_real must start with 'u'")
        self.ctrl, self.plant = ctrl, plant
        self.on_event = on_event
        self.n = n
        self.derivative = coupling == "derivative"
        self.ctrl_derivatives = ctrl_derivatives
        fmi3 = hasattr(ctrl, "fmi3DoStep")
        if fmi3 and (self.derivative or ctrl_derivatives):
            raise ValueError("FMI 3.0 Co-Simulation has no input derivatives: use coupling='hold'")
        self.calls = _Calls(fmi3)
        xy_names = [f"x[{i + 1}]" for i in range(n)] + ["y"]
        self.vr_plant_xy = _vrs(plant_vr, xy_names, fmi3)
        self.vr_ctrl_xy = _vrs(ctrl_vr, xy_names, fmi3)
        self.xy = (fmi2Real * (n + 1))()
        self.vr_ctrl_u = _vrs(ctrl_vr, ["u"])
        self.vr_plant_u = _vrs(plant_vr, ["u"])
        self.u0 = (fmi2Real * 1)()
        self.du = (fmi2Real * 1)()
        self.order1 = (fmi2Integer * 1)(1)
        self.order1_xy = (fmi2Integer * (n + 1))(*([1] * (n + 1)))
        self.xy_der = (fmi2Real * (n + 1))()
        self.vr_real, self.reals = _vrs(ctrl_vr, after_real), (fmi2Real * len(after_real))()
        self.vr_int, self.ints = _vrs(ctrl_vr, after_int), (fmi2Integer * len(after_int))()
        boolean = ctypes.c_bool if fmi3 else fmi2Boolean
        self.vr_bool, self.bools = _vrs(ctrl_vr, after_bool), (boolean * len(after_bool))()

    def read_plant(self) -> None:
        """:attr:`xy` = the plant's x, y now."""
        self.calls.values("get_real", self.plant, self.vr_plant_xy, self.xy)

    def read_ctrl(self) -> None:
        """:attr:`reals`, :attr:`ints`, :attr:`bools` = the controller's ``after_*`` outputs now."""
        self.calls.values("get_real", self.ctrl, self.vr_real, self.reals)
        if len(self.ints):
            self.calls.values("get_integer", self.ctrl, self.vr_int, self.ints)
        if len(self.bools):
            self.calls.values("get_boolean", self.ctrl, self.vr_bool, self.bools)

    def feed(self) -> None:
        """The controller's inputs x, y = :attr:`xy`."""
        self.calls.values("set_real", self.ctrl, self.vr_ctrl_xy, self.xy)

    def advance(self, t: float, h: float) -> None:
        """The step of the module docstring from t to t + h, the controller's inputs fed."""
        C, P, calls = self.ctrl, self.plant, self.calls
        cc, pc = C.component, P.component
        calls.values("get_real", C, self.vr_ctrl_u, self.u0)
        if self.ctrl_derivatives:
            P.fmi2SetReal(pc, self.vr_plant_u, 1, self.u0)
            P.fmi2GetRealOutputDerivatives(pc, self.vr_plant_xy, self.n + 1, self.order1_xy,
                                           self.xy_der)
            C.fmi2SetRealInputDerivatives(cc, self.vr_ctrl_xy, self.n + 1, self.order1_xy,
                                          self.xy_der)
        if calls.do_step(C, t, h) and self.on_event is not None:
            self.on_event(t + h)
        self.read_ctrl()
        calls.values("set_real", P, self.vr_plant_u, self.u0)
        if self.derivative:
            self.du[0] = (self.reals[0] - self.u0[0]) / h
            P.fmi2SetRealInputDerivatives(pc, self.vr_plant_u, 1, self.order1, self.du)
        calls.do_step(P, t, h)
        self.read_plant()

    def step(self, t: float, h: float) -> None:
        """:meth:`feed`, then :meth:`advance`."""
        self.feed()
        self.advance(t, h)


def start(ctrl, plant, ctrl_params: dict, plant_params: dict, t0: float, stop, **kw) -> Coupling:
    """Initialize two ``etsmc_tools.master.Slave`` instances as every master here does (the
    plant first, so that the controller leaves initialization with x(t0), y(t0) set) and wire
    them: :class:`Coupling` (keyword arguments ``kw``) with :attr:`Coupling.xy` = x(t0), y(t0)."""
    plant.setup(t0, stop)
    plant.set_params(plant_params)
    plant.enter_init()
    plant.exit_init()
    ctrl.setup(t0, stop)
    ctrl.set_params(ctrl_params)
    ctrl.enter_init()
    n = len(plant_params["x0"])
    loop = Coupling(ctrl.fmu, ctrl.vr, plant.fmu, plant.vr, n, **kw)
    loop.read_plant()
    loop.feed()
    ctrl.exit_init()
    return loop
