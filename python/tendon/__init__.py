"""tendon: the tendon map, the tension distribution and the experiments of
tendon-driven fingers (Abdallah, Platt and Wampler, IJRR 2013), from numpy.

SI units throughout: moment arms [m], tensions [N], torques [N*m], angles
[rad], time [s].
"""
import numpy as _np

from ._tendon import FingerError, Map, TdaStatus
from ._tendon import _TensionDistribution, _load_finger, _step

__all__ = ["Map", "TensionDistribution", "TdaResult", "TdaStatus", "Finger", "FingerError", "step"]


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
        self.map = map
        self._tda = _TensionDistribution(map, float(f_min), float(f_max), algorithm, int(max_iterations))

    def solve(self, tau, threads=1):
        """tau [N*m]: one torque, shape (n,), or a batch, shape (M, n). A
        batch runs in C++ without the GIL, on `threads` threads; a row that
        is not finite gets TdaStatus.invalid_input and leaves the others
        alone."""
        n = self.map.n
        a = _np.asarray(tau, dtype=float)
        if a.ndim == 1 and a.shape == (n,):
            f, alpha, status = self._tda._solve(a.reshape(1, n), 1)
            return TdaResult(f[0], float(alpha[0]), TdaStatus(int(status[0])))
        if a.ndim == 2 and a.shape[1] == n:
            f, alpha, status = self._tda._solve(a, int(threads))
            return TdaResult(f, alpha, status)
        raise ValueError("tau: expected shape (%d,) or (M, %d), got %s" % (n, n, a.shape))


class Finger:
    """A finger file as the program reads it (or "r2-index"); FingerError,
    a ValueError, with the program's one-line reason if it is refused."""

    def __init__(self, spec):
        self.name = spec["name"]
        self.source = spec["source"]
        self.joints = list(spec["joints"])
        self.R = _np.asarray(spec["R"])
        self.f_min = spec["f_min"]
        self.f_max = spec["f_max"]
        self.stiffness = _np.asarray(spec["stiffness"])
        self.step_deg = _np.asarray(spec["step_deg"])

    @staticmethod
    def load(path):
        return Finger(_load_finger(str(path)))

    def map(self):
        """The finger's Map."""
        return Map(self.R)


def step(finger="r2-index", controller="joint", duration=8.0, ideal_sensors=False):
    """The step of `tendon-sim step` (to the finger's step_deg and back at
    half the run) on the simulated finger: a dict of numpy arrays named as
    the CSV's columns, t (T,), q and qref (T, n) [rad], f and u (T, n + 1)
    [N], [V], alpha (T,), and the report as a dict. The same settings give
    the numbers of `tendon-sim step --csv`."""
    return _step(str(finger), controller, float(duration), bool(ideal_sensors))
