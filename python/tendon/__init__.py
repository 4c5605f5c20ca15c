"""tendon: the tendon map, the tension distribution and the experiments of
tendon-driven fingers (Abdallah, Platt and Wampler, IJRR 2013), from numpy.

SI units throughout: moment arms [m], tensions [N], torques [N*m], angles
[rad], time [s].
"""
import json as _json

import numpy as _np

from ._tendon import ControlOutput, ControlStatus, FingerError, TdaStatus, _Map
from ._tendon import _TensionDistribution, _controller_from_finger, _controller_from_map, _design_gains
from ._tendon import _field_paths, _load_finger, _step, _torque_ramp

__all__ = ["Map", "TensionDistribution", "TdaResult", "TdaStatus", "Finger", "FingerError", "Controller",
           "ControlOutput", "ControlStatus", "design_gains", "step", "torque_ramp", "sim"]


def _vector(name, value, size):
    """value as a float array of shape (size,); ValueError (TypeError for a
    value of the wrong type) naming the argument otherwise."""
    try:
        a = _np.asarray(value, dtype=float)
    except ValueError:
        raise ValueError("%s: expected %d numbers, got %r" % (name, size, value)) from None
    except TypeError:
        raise TypeError("%s: expected %d numbers, got %s" % (name, size, type(value).__name__)) from None
    if a.shape != (size,):
        raise ValueError("%s: expected shape (%d,), got %s" % (name, size, a.shape))
    return a


def _number(name, value):
    """value as a float; ValueError (TypeError) naming the argument otherwise."""
    try:
        return float(value)
    except ValueError:
        raise ValueError("%s: expected a number, got %r" % (name, value)) from None
    except TypeError:
        raise TypeError("%s: expected a number, got %s" % (name, type(value).__name__)) from None


class Map(_Map):
    """The tendon map of a finger of n joints (1 to 6): R, W, P, P_inv,
    R_pinv [m, 1, 1/m] and min_f_max_ratio(); ValueError with the library's
    reason if R is refused.

    R: shape (n, n + 1) [m]; or moment arms that change with the pose, a
    Finger whose file gives them or their coefficients, shape (K + 1, n,
    n + 1), coefficients[c][j][i] multiplying q_j^c in R_ji [m/rad^c]. The
    map is then the one at q = 0, and at(q) gives the one at pose q."""

    def __init__(self, R):
        terms = []
        if isinstance(R, Finger):
            base, terms = R.R, list(R.R_terms)
        else:
            base = R
            try:
                a = _np.asarray(R, dtype=float)
            except (ValueError, TypeError):
                a = None
            if a is not None and a.ndim == 3:
                base, terms = a[0], [t for t in a[1:]]
        _Map.__init__(self, base)
        self._terms = [_np.asarray(t, dtype=float) for t in terms]
        for t in self._terms:
            if t.shape != (self.n, self.n + 1) or not _np.isfinite(t).all():
                raise ValueError("R: every coefficient must be a finite array of shape (%d, %d)" % (self.n, self.n + 1))

    @property
    def pose_dependent(self):
        """Whether the moment arms change with the pose."""
        return bool(self._terms)

    def R_at(self, q):
        """R at pose q [rad], shape (n,): (n, n + 1) [m]."""
        q = _vector("q", q, self.n)
        r = _np.zeros((self.n, self.n + 1))
        for t in reversed(self._terms):
            r = q[:, None] * (r + t)
        return r + self.R

    def at(self, q):
        """The Map at pose q [rad], shape (n,) (this map itself when the arms
        are constant); ValueError where the arms there are refused."""
        return Map(self.R_at(q)) if self._terms else self


class TdaResult:
    """What solve() returns: f, tensions [N], shape (n + 1,) or (M, n + 1);
    alpha, the torque scale in [0, 1], a float or shape (M,); status, a
    TdaStatus or an int array of its values, shape (M,)."""

    def __init__(self, f, alpha, status):
        self.f, self.alpha, self.status = f, alpha, status

    def __repr__(self):
        return "TdaResult(f=%r, alpha=%r, status=%r)" % (self.f, self.alpha, self.status)


class TensionDistribution:
    """Problem 1 of the paper on a Map: the largest torque scale alpha in
    [0, 1] and the least internal tension with every tension in
    [f_min, f_max] [N]. algorithm: "exact" (default), "paper" (Algorithm 2,
    capped at max_iterations) or "simplex". ValueError if the limits are
    refused (condition (15))."""

    def __init__(self, map, f_min, f_max, algorithm="exact", max_iterations=3):
        if not isinstance(map, _Map):
            raise TypeError("map: expected a tendon.Map, got %s" % type(map).__name__)
        if not isinstance(algorithm, str):
            raise TypeError("algorithm: expected 'exact', 'paper' or 'simplex', got %r" % (algorithm,))
        self.map = map
        self._tda = _TensionDistribution(map, _number("f_min", f_min), _number("f_max", f_max), algorithm,
                                         int(_number("max_iterations", max_iterations)))

    def solve(self, tau, threads=1):
        """tau [N*m]: one torque, shape (n,), or a batch, shape (M, n). A
        batch runs in C++ without the GIL, on `threads` threads; a row that
        is not finite gets TdaStatus.invalid_input and leaves the others
        alone."""
        n = self.map.n
        try:
            a = _np.asarray(tau, dtype=float)
        except ValueError:
            raise ValueError("tau: expected numbers of shape (%d,) or (M, %d), got %r" % (n, n, tau)) from None
        except TypeError:
            raise TypeError("tau: expected numbers of shape (%d,) or (M, %d), got %s" % (n, n, type(tau).__name__)) \
                from None
        if a.shape == (n,):
            return TdaResult(*self._tda._solve_one(a))
        if a.ndim == 2 and a.shape[1] == n:
            f, alpha, status = self._tda._solve(a, int(threads))
            return TdaResult(f, alpha, status)
        raise ValueError("tau: expected shape (%d,) or (M, %d), got %s" % (n, n, a.shape))


class Finger:
    """A finger file as the program reads it (or "r2-index"); FingerError,
    a ValueError, with the program's one-line reason if it is refused."""

    def __init__(self, spec, path):
        self._path = path  # what load() was given: the file, or "r2-index"
        self.name = spec["name"]
        self.source = spec["source"]
        self.joints = list(spec["joints"])
        self.R = _np.asarray(spec["R"])
        self.R_terms = [_np.asarray(t) for t in spec["R_terms"]]  # q_j^1, q_j^2, ... terms of R_ji [m/rad^c]
        self.f_min = spec["f_min"]
        self.f_max = spec["f_max"]
        self.stiffness = _np.asarray(spec["stiffness"])
        self.step_deg = _np.asarray(spec["step_deg"])

    @staticmethod
    def load(path):
        return Finger(_load_finger(str(path)), str(path))

    @property
    def n(self):
        """joints"""
        return len(self.joints)

    def map(self):
        """The finger's Map (at(q) for the map at a pose when its arms change with it)."""
        return Map(self)


def step(finger="r2-index", controller="joint", duration=8.0, ideal_sensors=False):
    """The step of `tendon-sim step` (to the finger's step_deg and back at
    half the run) on the simulated finger: a dict of numpy arrays named as
    the CSV's columns, t (T,), q and qref (T, n) [rad], f and u (T, n + 1)
    [N], [V], alpha (T,), and the report as a dict. The same settings give
    the numbers of `tendon-sim step --csv`."""
    return _step(_finger_path(finger), controller, float(duration), bool(ideal_sensors))


def torque_ramp(finger="r2-index", duration=10.0, ideal_sensors=False, floor=True, kd=None):
    """The torque ramp of section 8.3 (`tendon-sim torque-ramp`): the
    joint-space law in torque mode presses the finger against a surface with
    a reference torque ramped on one joint (the file's torque_ramp block,
    else what the finger gives; on R2 the paper's proximal joint, 3 in-lb,
    [4.4, 36] N), up for half the run and down for half. A dict of numpy
    arrays named as the CSV's columns: t (T,), tauref and tau (T, n)
    [N*m], f (measured) and f_d (requested) (T, n + 1) [N], alpha (T,),
    and the report as a dict. kd is the law's damping [V*s/m] (`--kd`;
    None: the finger file's gains, else 0)."""
    if kd is not None and not float(kd) >= 0.0:
        raise ValueError("torque_ramp: kd must be 0 or more [V*s/m], not %r" % (kd,))
    return _torque_ramp(_finger_path(finger), float(duration), bool(ideal_sensors), bool(floor),
                        -1.0 if kd is None else float(kd))


def _finger_path(finger):
    return finger._path if isinstance(finger, Finger) else str(finger)


def _json_default(o):
    if isinstance(o, _np.ndarray):
        return o.tolist()
    if isinstance(o, _np.generic):
        return o.item()
    raise TypeError("settings: %s is not a number or a list of numbers" % type(o).__name__)


class Controller:
    """A torque controller of either law, one tick at a time.

    Controller(finger, law="joint") runs a finger file (a path, a Finger or
    "r2-index") as `tendon-sim step` does: the TDA on the finger's limits
    (or f_min, f_max [N]), the file's gains (explicit, or designed from its
    targets), else one k_p for every joint with the fastest joint pole at
    4 rad/s, and the tension floor on (floor=False: the law as written).
    Controller(map, law, f_min=..., f_max=..., ...) builds one from a Map
    and limits, every setting from the arguments.

    law: "joint" (the joint-space law (30)) or "tendon" (the tendon-space
    law (20)(21)). settings: a dict as `tendon-sim tune --json` prints
    them ({"gains": {"kp": ...}, "safety": {"u_max": 24}, "dt": 0.001});
    keyword arguments set one field each by its name (kp=..., u_max=...)
    over the dict. The values are checked as the library's create() checks
    them: ValueError naming the field it refuses.
    """

    def __init__(self, source, law="joint", f_min=None, f_max=None, settings=None, floor=True, **fields):
        tree = _settings_tree(law, settings, fields)
        text = _json.dumps(tree, default=_json_default) if tree else ""
        if isinstance(source, _Map):
            if getattr(source, "pose_dependent", False):
                raise ValueError("source: a Map whose moment arms change with the pose; build the controller from "
                                 "its Finger, which follows them tick by tick")
            if f_min is None or f_max is None:
                raise ValueError("f_min, f_max: a controller from a Map needs both tension limits [N]")
            self._c = _controller_from_map(source, law, float(f_min), float(f_max), text)
        else:
            lo = -1.0 if f_min is None else float(f_min)
            hi = -1.0 if f_max is None else float(f_max)
            self._c = _controller_from_finger(_finger_path(source), law, lo, hi, bool(floor), text)

    @property
    def n(self):
        """joints"""
        return self._c.n

    @property
    def law(self):
        """"joint" or "tendon\""""
        return self._c.law

    @property
    def f_min(self):
        """the tension limits [N] as given (the tension floor plans above f_min)"""
        return self._c.f_min

    @property
    def f_max(self):
        return self._c.f_max

    @property
    def settings(self):
        """Every field of the configuration, as `tune --json` prints it, with a "units" dict."""
        return _json.loads(self._c._settings())

    def update(self, tension, actuator_velocity, joint_angle, q_d=None, tau_d=None, interval=0.0):
        """One tick. tension [N] and actuator_velocity [m/s]: shape (n + 1,);
        joint_angle [rad]: shape (n,). Stiffness mode (22) with q_d [rad],
        shape (n,); torque mode with tau_d [N*m], shape (n,) instead.
        interval: the measured time since the previous tick [s] (0: the
        configured period). A reading that is not finite or out of range is
        a sensor fault: the controller holds (status sensor_fault), as on
        the target. Returns a ControlOutput: u [V], f_d [N], tau_d [N*m],
        alpha, margin [N], saturated, status."""
        n = self._c.n
        if (q_d is None) == (tau_d is None):
            raise ValueError("q_d, tau_d: give one, q_d for the stiffness law (22) or tau_d for torque mode")
        f = _vector("tension", tension, n + 1)
        v = _vector("actuator_velocity", actuator_velocity, n + 1)
        q = _vector("joint_angle", joint_angle, n)
        zero = _np.zeros(n)
        if tau_d is None:
            return self._c._update(f, v, q, _vector("q_d", q_d, n), zero, False, float(interval))
        return self._c._update(f, v, q, zero, _vector("tau_d", tau_d, n), True, float(interval))

    def preload_tensions(self):
        """The tensions [N], (n + 1,), the controller asks for at rest."""
        return self._c.preload_tensions()

    def reset(self):
        """Clears the integrator and the fault hold."""
        self._c.reset()


def _settings_tree(law, settings, fields):
    """The settings dict with each keyword argument put at its field's path."""
    tree = {}
    if settings is not None:
        if not isinstance(settings, dict):
            raise TypeError("settings: expected a dict, got %s" % type(settings).__name__)
        tree = _json.loads(_json.dumps(settings, default=_json_default))
    if not fields:
        return tree
    paths = _field_paths(law)
    by_name = {p.split(".")[-1]: p for p in paths}
    for name, value in fields.items():
        if name not in by_name:
            raise TypeError("%s: no such setting of the %s law; the settings are %s"
                            % (name, law, ", ".join(sorted(by_name))))
        block, _, key = by_name[name].rpartition(".")
        (tree.setdefault(block, {}) if block else tree)[key] = value
    return tree


def design_gains(finger="r2-index", joint_poles=None, internal_pole=None, rate_hz=1000.0):
    """The gains `tendon-sim tune` designs for a finger file (tendon::design_gains):
    joint_poles [rad/s], one per joint or one for every joint (default: the
    file's targets, else 4 rad/s each), internal_pole [rad/s] (default: the file's, else the
    tendon-space k_p's), at rate_hz. A dict: "targets", "gains" ("joint":
    kp (n,) [V/(N*m^2)], kp_internal, kd; "tendon": kp, kd), "predicted"
    (the closed-loop poles [rad/s]), "checks" and "warnings" (tune's)."""
    poles = _np.zeros(0) if joint_poles is None else _np.atleast_1d(_np.asarray(joint_poles, dtype=float))
    return _design_gains(_finger_path(finger), poles, 0.0 if internal_pole is None else float(internal_pole),
                         float(rate_hz))


from . import sim  # noqa: E402  (after the names it uses)
