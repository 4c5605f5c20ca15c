"""The controllers, the simulated finger and the gain design from Python:
a loop written in Python against the program's step, the statics of the
plant and of the stiffness law against numpy, the torque mode against the
tension distribution, the gain design against the poles it was asked for
and against `tendon-sim tune --json`, and every refusal."""
import json
import os
import subprocess

import numpy as np
import pytest

import tendon
from tendon.sim import Plant

SRC = os.environ.get("TENDON_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TWO_JOINT = os.path.join(SRC, "fingers", "examples", "two-joint.json")
POSE = os.path.join(SRC, "fingers", "examples", "pose-dependent.json")


def python_loop(finger, law, duration):
    """tendon-sim step's run, written as a 1 kHz loop in Python."""
    spec = tendon.Finger.load(finger)
    controller = tendon.Controller(spec, law=law)
    plant = Plant(spec)
    plant.preload(controller)
    target = np.radians(spec.step_deg)
    ticks = int(round(duration * 1000))
    q = np.zeros((ticks, spec.n))
    u = np.zeros((ticks, spec.n + 1))
    for k in range(ticks):
        ref = target if k * 1e-3 < duration / 2 else np.zeros(spec.n)
        s = plant.sensors()
        out = controller.update(s.tension, s.actuator_velocity, s.joint_angle, q_d=ref)
        plant.step(out.u, 1e-3)
        q[k], u[k] = plant.state().q, out.u
    return q, u


@pytest.mark.parametrize("finger,law", [("r2-index", "joint"), ("r2-index", "tendon"), (TWO_JOINT, "joint"),
                                        (POSE, "joint"), (POSE, "tendon")])
def test_a_loop_written_in_python_repeats_the_programs_step(finger, law):
    q, u = python_loop(finger, law, 2.0)
    run = tendon.step(finger=finger, controller=law, duration=2.0)
    np.testing.assert_array_equal(q, run["q"])
    np.testing.assert_array_equal(u, run["u"])


def test_the_plant_at_rest_holds_its_preload_and_the_stiffness_law_yields_to_a_load():
    spec = tendon.Finger.load("r2-index")
    controller = tendon.Controller(spec, floor=False)
    plant = Plant(spec, ideal_sensors=True)
    plant.preload(controller)
    s = plant.state()
    np.testing.assert_allclose(s.tension, controller.preload_tensions(), rtol=1e-12)
    np.testing.assert_allclose(s.tension, plant.tendon_stiffness * s.stretch, rtol=1e-12)
    np.testing.assert_allclose(s.tendon_torque, spec.R @ s.tension, atol=1e-12)
    np.testing.assert_allclose(spec.R @ s.tension, 0.0, atol=1e-12)  # the preload is internal tension only
    # A torque on the distal joint: (22) settles where K (q_d - q) balances it, q = tau_e / K.
    tau_e = np.array([0.0, 0.0, 0.05])
    plant.set_external_torque(tau_e)
    for _ in range(6000):
        r = plant.sensors()
        out = controller.update(r.tension, r.actuator_velocity, r.joint_angle, q_d=np.zeros(3))
        plant.step(out.u, 1e-3)
    q = plant.state().q
    assert abs(q[2] - tau_e[2] / spec.stiffness[2]) < 0.05 * tau_e[2] / spec.stiffness[2]
    assert abs(q[0]) < 1e-6 and abs(q[1]) < 0.02 * q[2]


def test_torque_mode_asks_for_the_tension_distributions_tensions():
    spec = tendon.Finger.load("r2-index")
    tda = tendon.TensionDistribution(spec.map(), spec.f_min, spec.f_max)
    for law in ("joint", "tendon"):
        c = tendon.Controller(spec, law=law, floor=False)
        for tau in ([0.2, -0.3, 0.1], [3.0, 3.0, 3.0]):
            out = c.update(np.full(4, 20.0), np.zeros(4), np.zeros(3), tau_d=tau)
            ref = tda.solve(tau)
            np.testing.assert_allclose(out.f_d, ref.f, rtol=0, atol=1e-12)
            assert out.alpha == pytest.approx(ref.alpha, abs=1e-15)
            assert out.status == (tendon.ControlStatus.ok if ref.alpha == 1.0 else tendon.ControlStatus.scaled)
            assert out.u.shape == (4,) and np.isfinite(out.u).all()


def test_a_controller_from_a_map_with_a_fingers_settings_is_that_fingers_controller():
    spec = tendon.Finger.load(TWO_JOINT)
    a = tendon.Controller(spec, law="tendon")
    b = tendon.Controller(spec.map(), law="tendon", f_min=spec.f_min, f_max=spec.f_max, settings=a.settings)
    assert b.settings == a.settings
    rng = np.random.default_rng(5)
    for _ in range(50):
        f, v, q, qd = rng.uniform(5, 60, 3), rng.normal(0, 1e-3, 3), rng.normal(0, 0.3, 2), rng.normal(0, 0.3, 2)
        x, y = a.update(f, v, q, q_d=qd), b.update(f, v, q, q_d=qd)
        np.testing.assert_array_equal(x.u, y.u)
        np.testing.assert_array_equal(x.f_d, y.f_d)
    # A keyword argument sets its field over the dict.
    c = tendon.Controller(spec, law="tendon", kd=123.0, u_max=6.0)
    assert c.settings["gains"]["kd"] == 123.0 and c.settings["safety"]["u_max"] == 6.0


def test_a_sensor_that_reads_nan_is_a_fault_the_controller_holds_not_an_exception():
    c = tendon.Controller("r2-index")
    out = c.update([np.nan, 20, 20, 20], np.zeros(4), np.zeros(3), q_d=np.zeros(3))
    assert out.status == tendon.ControlStatus.sensor_fault
    c.reset()
    out = c.update(np.full(4, 20.0), np.zeros(4), np.zeros(3), q_d=np.zeros(3))
    assert out.status == tendon.ControlStatus.ok


def test_every_refusal_names_its_argument():
    spec = tendon.Finger.load("r2-index")
    with pytest.raises(ValueError, match="law: expected 'joint' or 'tendon', got 'pid'"):
        tendon.Controller(spec, law="pid")
    with pytest.raises(ValueError, match=r"settings refused: bad_voltage_limit \(safety.u_max = -1\)"):
        tendon.Controller(spec, u_max=-1)
    with pytest.raises(ValueError, match=r"kp_not_positive \(gains.kp\[0\] = 0\)"):
        tendon.Controller(spec.map(), f_min=8.9, f_max=178.0)  # a map's controller has no gains until given
    with pytest.raises(ValueError, match="gains.kp: not 3 numbers"):
        tendon.Controller(spec, kp=[1.0, 2.0])
    with pytest.raises(TypeError, match="gain: no such setting of the joint law"):
        tendon.Controller(spec, gain=1.0)
    with pytest.raises(ValueError, match="f_min, f_max: a controller from a Map needs both"):
        tendon.Controller(spec.map(), settings={})
    with pytest.raises(ValueError, match="limits refused"):
        tendon.Controller(spec.map(), f_min=50.0, f_max=20.0, settings={})
    with pytest.raises(ValueError, match=r"tension limits \[nan, 178\] N refused: not_finite"):
        tendon.Controller(spec, f_min=float("nan"))
    c = tendon.Controller(spec)
    with pytest.raises(ValueError, match=r"tension: expected shape \(4,\), got \(3,\)"):
        c.update(np.zeros(3), np.zeros(4), np.zeros(3), q_d=np.zeros(3))
    with pytest.raises(ValueError, match="joint_angle: expected 3 numbers"):
        c.update(np.zeros(4), np.zeros(4), ["a", "b", "c"], q_d=np.zeros(3))
    with pytest.raises(ValueError, match="give one"):
        c.update(np.zeros(4), np.zeros(4), np.zeros(3))
    with pytest.raises(TypeError, match="settings: expected a dict"):
        tendon.Controller(spec, settings=[1, 2])
    plant = Plant(TWO_JOINT)
    with pytest.raises(ValueError, match="a controller of 3 joints for a plant of 2"):
        plant.preload(c)
    with pytest.raises(ValueError, match=r"u: expected shape \(3,\)"):
        plant.step(np.zeros(4), 1e-3)
    with pytest.raises(ValueError, match="joint_poles: expected 3 poles, got 2"):
        tendon.design_gains(spec, joint_poles=[4.0, 4.0])
    with pytest.raises(ValueError, match="no-such-finger"):
        Plant("no-such-finger.json")


def test_the_gain_design_places_the_poles_it_is_asked_for_as_tune_does():
    d = tendon.design_gains("r2-index", joint_poles=[3.0, 5.0, 7.0])
    np.testing.assert_allclose(np.sort(d["predicted"]["joint_space_poles"]), [3.0, 5.0, 7.0], rtol=1e-9)
    d = tendon.design_gains(TWO_JOINT, joint_poles=5.0)
    sim = os.environ.get("TENDON_SIM", os.path.join(SRC, "build", "release", "src", "tendon-sim"))
    if not os.path.exists(sim):
        pytest.skip("no tendon-sim to compare with")
    tune = json.loads(subprocess.run([sim, "tune", "--finger", TWO_JOINT, "--pole", "5", "--json"], check=True,
                                     capture_output=True, text=True).stdout)
    np.testing.assert_allclose(d["gains"]["joint"]["kp"], tune["gains"]["joint"]["kp"], rtol=1e-12)
    assert d["gains"]["tendon"]["kp"] == pytest.approx(tune["gains"]["tendon"]["kp"], rel=1e-12)
    assert d["gains"]["joint"]["kd"] == pytest.approx(tune["gains"]["joint"]["kd"], rel=1e-12)
    assert d["warnings"] == tune["warnings"]


def test_the_map_of_arms_that_change_with_the_pose_is_the_map_of_r_at_that_pose():
    finger = tendon.Finger.load(POSE)
    m = finger.map()
    assert m.pose_dependent and len(finger.R_terms) == 2
    q = np.array([0.9, 1.3])
    # R_ji(q_j) summed term by term from the file's coefficients.
    coeffs = [finger.R] + finger.R_terms
    r = sum(c * (q[:, None] ** k) for k, c in enumerate(coeffs))
    at = m.at(q)
    np.testing.assert_allclose(at.R, r, rtol=0, atol=1e-15)
    np.testing.assert_allclose(at.R @ at.W, 0.0, atol=1e-14)
    assert (at.W > 0).all() and not at.pose_dependent
    np.testing.assert_array_equal(m.at(np.zeros(2)).R, finger.R)
    # The coefficients as one array give the same map.
    stacked = tendon.Map(np.stack(coeffs))
    np.testing.assert_array_equal(stacked.at(q).R, at.R)
    # A constant map is its own map at every pose.
    two = tendon.Finger.load(TWO_JOINT).map()
    assert not two.pose_dependent and two.at(q) is two
    with pytest.raises(ValueError, match="q: expected shape"):
        m.at([0.1])
    with pytest.raises(ValueError, match="build the controller from its Finger"):
        tendon.Controller(m, f_min=5.0, f_max=120.0, settings={})


def test_the_workspace_commands_largest_torques_are_an_lps_at_each_pose():
    sim = os.environ.get("TENDON_SIM", os.path.join(SRC, "build", "release", "src", "tendon-sim"))
    if not os.path.exists(sim):
        pytest.skip("no tendon-sim to run")
    from scipy.optimize import linprog
    import tempfile
    finger = tendon.Finger.load(POSE)
    m = finger.map()
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([sim, "workspace", "--finger", POSE, "--grid-deg", "20", "--no-plots", "--out", d], check=True,
                       capture_output=True)
        data = np.genfromtxt(os.path.join(d, "workspace.csv"), delimiter=",", names=True)
    assert len(data) == 7 * 7  # 105 deg of range per joint: 7 points 17.5 deg apart (at most 20), the ends included
    for row in data[::5]:
        q = np.radians([row["q0_deg"], row["q1_deg"]])
        r = m.R_at(q)
        for j in range(2):
            others = [k for k in range(2) if k != j]
            for sign, key in ((1.0, "max_pos%d" % j), (-1.0, "max_neg%d" % j)):
                lp = linprog(-sign * r[j], A_eq=r[others], b_eq=np.zeros(len(others)),
                             bounds=[(finger.f_min, finger.f_max)] * 3, method="highs")
                assert lp.status == 0
                assert abs(row[key] - sign * -lp.fun) < 1e-6 * abs(lp.fun) + 1e-9, (q, j, sign)
