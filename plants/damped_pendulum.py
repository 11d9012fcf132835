"""A damped pendulum balanced upright, with Coulomb friction and a saturating actuator, as a
Co-Simulation FMU built by pythonfmu (docs/nonlinear-plant.md).

    J th'' = m g l sin(th) - b th' - Fc tanh(th' / vFriction) + sat(u),   J = m l^2
    sat(u) = max(-uMax, min(uMax, u))
    y = th + yRateWeight th'

th is the angle from the upright position (rad), u the torque asked for (N m). The Coulomb
friction Fc sgn(th') is smoothed over |th'| < vFriction so that the fixed-step integrator
stays accurate. The linearization at the upright rest (th = th' = 0, without the Coulomb term,
whose sgn has no derivative at rest) is

    x' = A x + B (u + d),  A = [[0, 1], [g/l, -b/J]],  B = [0, 1/J],  C = [1, yRateWeight]

and the output ``d`` is the torque that the linearization misses, so that this equation holds
exactly: d = sat(u) - u + m g l (sin(th) - th) - Fc tanh(th' / vFriction).

Between communication points u is held (pythonfmu FMUs cannot interpolate inputs) and the
state is integrated with the classical Runge-Kutta method in substeps of at most maxSubstep.
"""

import math
from xml.etree.ElementTree import SubElement

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Initial

PARAMETERS = (
    # name, start, description
    ("m", 1.0, "mass at the tip (kg)"),
    ("l", 0.5, "length (m)"),
    ("g", 9.81, "gravity (m/s2)"),
    ("b", 0.05, "viscous friction (N m s/rad)"),
    ("Fc", 0.1, "Coulomb friction torque (N m)"),
    ("vFriction", 0.01, "rate below which the Coulomb friction is smoothed (rad/s)"),
    ("uMax", 30.0, "actuator saturation |sat(u)| <= uMax (N m)"),
    ("yRateWeight", 0.2, "weight of the rate in the measured output y (s)"),
    ("maxSubstep", 2.5e-4, "largest Runge-Kutta substep (s)"),
)


class DampedPendulum(Fmi2Slave):
    author = "etsmc"
    description = "Damped pendulum balanced upright, Coulomb friction, saturating torque"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, start, _ in PARAMETERS:
            setattr(self, name, start)
        self.x0 = [1.0, 0.0]
        self.th, self.om = self.x0
        self.u = 0.0
        for name, _, text in PARAMETERS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=text))
        for i, text in enumerate(("initial angle (rad)", "initial rate (rad/s)")):
            self.register_variable(Real(f"x0[{i + 1}]", causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=text,
                                        getter=lambda i=i: self.x0[i],
                                        setter=lambda v, i=i: self._set_x0(i, v)))
        self.register_variable(Real("u", causality=Fmi2Causality.input,
                                    description="torque asked for (N m)"))
        outputs = (
            ("x[1]", lambda: self.th, "angle from upright (rad)"),
            ("x[2]", lambda: self.om, "angular rate (rad/s)"),
            ("y", lambda: self.th + self.yRateWeight * self.om, "measured output"),
            ("d", self.missed_torque, "torque the linearization misses (N m)"),
            ("uApplied", lambda: self.saturate(self.u), "torque applied, sat(u) (N m)"),
        )
        for name, getter, text in outputs:
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous,
                                        initial=Fmi2Initial.calculated,
                                        description=text, getter=getter))

    def to_xml(self, model_options=None):
        """pythonfmu's model description, with the ModelStructure that FMI 2.0 asks for: the
        output dependencies (x and y on none, d and uApplied directly on u) and the initial
        unknowns (every output; calculated from the parameters and u)."""
        root = super().to_xml(model_options or {})
        index = {v.name: i + 1 for i, v in enumerate(self.vars.values())}
        feedthrough = {"d", "uApplied"}
        structure = root.find("ModelStructure")
        for unknown in structure.find("Outputs"):
            name = next(n for n, i in index.items() if i == int(unknown.get("index")))
            unknown.set("dependencies", str(index["u"]) if name in feedthrough else "")
        initial = SubElement(structure, "InitialUnknowns")
        for unknown in structure.find("Outputs"):
            SubElement(initial, "Unknown", index=unknown.get("index"))
        return root

    def _set_x0(self, i, value):
        self.x0[i] = value
        self.th, self.om = self.x0

    def saturate(self, u):
        return max(-self.uMax, min(self.uMax, u))

    def friction(self, om):
        return self.Fc * math.tanh(om / self.vFriction)

    def missed_torque(self):
        mgl = self.m * self.g * self.l
        return (self.saturate(self.u) - self.u + mgl * (math.sin(self.th) - self.th)
                - self.friction(self.om))

    def acceleration(self, th, om, torque):
        J = self.m * self.l * self.l
        mgl = self.m * self.g * self.l
        return (mgl * math.sin(th) - self.b * om - self.friction(om) + torque) / J

    def exit_initialization_mode(self):
        self.th, self.om = self.x0

    def do_step(self, current_time, step_size):
        n = max(1, math.ceil(step_size / self.maxSubstep - 1e-9))
        dt = step_size / n
        torque = self.saturate(self.u)
        th, om = self.th, self.om
        f = self.acceleration
        for _ in range(n):
            k1t, k1o = om, f(th, om, torque)
            k2t, k2o = om + 0.5 * dt * k1o, f(th + 0.5 * dt * k1t, om + 0.5 * dt * k1o, torque)
            k3t, k3o = om + 0.5 * dt * k2o, f(th + 0.5 * dt * k2t, om + 0.5 * dt * k2o, torque)
            k4t, k4o = om + dt * k3o, f(th + dt * k3t, om + dt * k3o, torque)
            th += dt * (k1t + 2 * k2t + 2 * k3t + k4t) / 6
            om += dt * (k1o + 2 * k2o + 2 * k3o + k4o) / 6
        self.th, self.om = th, om
        return math.isfinite(th) and math.isfinite(om)
