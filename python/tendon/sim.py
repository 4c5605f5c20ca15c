"""The simulated finger (tendon::sim::Plant): motors, elastic tendons that
can go slack and the finger, for a 1 kHz loop written in Python.

SI units: voltages [V], tensions [N], actuator travel [m], angles [rad],
time [s].
"""
from . import _finger_path, _vector
from ._tendon import PlantState, Readings, _plant_from_finger

__all__ = ["Plant", "Readings", "PlantState"]


class Plant:
    """The simulated plant of a finger file (a path, a Finger or
    "r2-index"), with its sensors (noise, quantisation, the seed of the
    file) unless ideal_sensors; friction is the sheath friction mu theta on
    every tendon. It starts at q = 0 with slack-free, unloaded tendons:
    preload(controller) puts it at rest with the controller's rest tensions,
    as `tendon-sim step` starts."""

    def __init__(self, finger="r2-index", ideal_sensors=False, friction=0.0):
        self._p = _plant_from_finger(_finger_path(finger), bool(ideal_sensors), float(friction))

    @property
    def n(self):
        """joints"""
        return self._p.n

    @property
    def tendon_stiffness(self):
        """(n + 1,) [N/m]"""
        return self._p.tendon_stiffness

    def step(self, u, dt):
        """Advances dt [s] with the motor voltages u [V], shape (n + 1,),
        held (saturated at the rated voltage)."""
        self._p._step(_vector("u", u, self._p.n + 1), float(dt))

    def sensors(self):
        """The readings after the last step: a Readings with tension,
        actuator_position, actuator_velocity, joint_angle and time."""
        return self._p.sensors()

    def state(self):
        """The true state after the last step (a PlantState)."""
        return self._p.state()

    def preload(self, controller):
        """At rest with the tensions the controller asks for at rest."""
        self._p.preload(controller._c)

    def reset(self):
        """Back to q = 0 at rest; the noise generator reseeded."""
        self._p.reset()

    def set_external_torque(self, tau):
        """The external torque on the joints from now on, (n,) [N*m]."""
        self._p._set_external_torque(_vector("tau", tau, self._p.n))
