"""The Python package against independent references: the map's algebra
(numpy), the tension distribution against scipy's LP solver, batches
against single solves, and the step against tendon-sim's CSV."""
import os
import subprocess
import tempfile

import numpy as np
import pytest
from scipy.optimize import linprog

import tendon

SRC = os.environ.get("TENDON_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
R2 = tendon.Finger.load("r2-index").R  # the built-in finger, (3, 4) [m]


def test_map_algebra_holds_for_every_shape():
    rng = np.random.default_rng(7)
    for n in range(1, 7):
        while True:  # a random controllable R: rows orthogonal to a positive w
            w = rng.uniform(0.5, 1.5, n + 1)
            r = rng.normal(size=(n, n + 1)) * 0.01
            r -= np.outer(r @ w, w) / (w @ w)
            try:
                m = tendon.Map(r)
                break
            except ValueError:
                continue
        assert m.n == n
        np.testing.assert_allclose(m.R @ m.W, 0.0, atol=1e-12)
        assert abs(np.linalg.norm(m.W) - 1.0) < 1e-12 and (m.W > 0).all()
        np.testing.assert_allclose(m.P @ m.P_inv, np.eye(n + 1), atol=1e-9)
        np.testing.assert_allclose(m.R_pinv, np.linalg.pinv(m.R), atol=1e-9)
        assert abs(m.min_f_max_ratio() - m.W.max() / m.W.min()) < 1e-12


def test_a_refused_map_and_a_wrong_shape_raise_value_error():
    with pytest.raises(ValueError, match="R refused: not_tendon_controllable"):
        tendon.Map(np.array([[0.01, 0.01, 0.01], [0.0, 0.01, -0.01]]))
    with pytest.raises(ValueError, match="expected shape"):
        tendon.Map(np.zeros((2, 2)))


def lp_reference(m, f_min, f_max, tau, tensions=False):
    """Problem 1 by two LPs (scipy, HiGHS): the largest alpha, then at that
    alpha the least internal tension W . f; alpha, or (alpha, f)."""
    n = m.n
    # variables f (n + 1), alpha: R f = alpha tau, f_min <= f <= f_max, 0 <= alpha <= 1
    a_eq = np.hstack([m.R, -tau.reshape(n, 1)])
    bounds = [(f_min, f_max)] * (n + 1) + [(0.0, 1.0)]
    c = np.zeros(n + 2)
    c[-1] = -1.0
    first = linprog(c, A_eq=a_eq, b_eq=np.zeros(n), bounds=bounds, method="highs")
    alpha = -first.fun
    if not tensions:
        return alpha
    second = linprog(m.W, A_eq=m.R, b_eq=alpha * tau, bounds=[(f_min, f_max)] * (n + 1), method="highs")
    return alpha, second.x


def random_map(rng, n):
    """A random controllable map: rows orthogonal to a positive w."""
    while True:
        w = rng.uniform(0.5, 1.5, n + 1)
        r = rng.normal(size=(n, n + 1)) * 0.01
        r -= np.outer(r @ w, w) / (w @ w)
        try:
            return tendon.Map(r)
        except ValueError:
            continue


def test_the_exact_and_simplex_solvers_match_an_lp_on_random_maps_never_seen_before():
    seed = int(np.random.SeedSequence().entropy % 2**32)  # new maps every run; the seed is in the message
    rng = np.random.default_rng(seed)
    for n in range(1, 7):
        m = random_map(rng, n)
        f_min = 5.0
        f_max = f_min * m.min_f_max_ratio() * rng.uniform(1.5, 6.0)
        torques = rng.normal(size=(40, n)) * 0.01 * f_max
        for algorithm in ("exact", "simplex"):
            tda = tendon.TensionDistribution(m, f_min, f_max, algorithm=algorithm)
            got = tda.solve(torques)
            for k, tau in enumerate(torques):
                alpha, f = lp_reference(m, f_min, f_max, tau, tensions=True)
                where = "seed %d, n %d, %s, torque %d" % (seed, n, algorithm, k)
                assert abs(got.alpha[k] - alpha) < 1e-6, where
                np.testing.assert_allclose(got.f[k], f, rtol=0, atol=1e-6 * f_max, err_msg=where)
        paper = tendon.TensionDistribution(m, f_min, f_max, algorithm="paper").solve(torques)
        for k, tau in enumerate(torques):
            if paper.status[k] != int(tendon.TdaStatus.capped):
                assert paper.alpha[k] <= lp_reference(m, f_min, f_max, tau) + 1e-6
                assert (paper.f[k] >= f_min - 1e-6).all() and (paper.f[k] <= f_max + 1e-6).all()
                np.testing.assert_allclose(m.R @ paper.f[k], paper.alpha[k] * tau, atol=1e-9)


def test_bad_input_to_the_map_and_the_tension_distribution_is_refused_in_one_line():
    m = tendon.Map(R2)
    for bad, kind, text in [
        ([["a", "b", "c", "d"]] * 3, ValueError, "R: expected an array of numbers"),
        ([[0.01, 0.01], [0.01]], ValueError, "R: expected an array of numbers"),
        (np.full((3, 4), np.nan), ValueError, "R refused: not_finite"),
        (np.zeros((3, 3)), ValueError, r"R: expected shape \(n, n \+ 1\), got \(3, 3\)"),
        (np.zeros((7, 8)), ValueError, "1 to 6 joints, got 7"),
    ]:
        with pytest.raises(kind, match=text):
            tendon.Map(bad)
    for args, kind, text in [
        ((m, float("nan"), 178.0), ValueError, "limits refused: not_finite"),
        ((m, 50.0, 50.0), ValueError, "limits refused"),
        ((m, "low", 178.0), ValueError, "f_min: expected a number"),
        ((m, 8.9, None), TypeError, "f_max: expected a number"),
        ((R2, 8.9, 178.0), TypeError, "map: expected a tendon.Map"),
    ]:
        with pytest.raises(kind, match=text):
            tendon.TensionDistribution(*args)
    with pytest.raises(ValueError, match="algorithm: expected 'exact', 'paper' or 'simplex', got 'lp'"):
        tendon.TensionDistribution(m, 8.9, 178.0, algorithm="lp")
    tda = tendon.TensionDistribution(m, 8.9, 178.0)
    with pytest.raises(ValueError, match=r"tau: expected numbers of shape \(3,\)"):
        tda.solve(["x", 1, 2])
    with pytest.raises(ValueError, match=r"tau: expected numbers of shape \(3,\)"):
        tda.solve([[1, 2, 3], [1, 2]])
    with pytest.raises(ValueError, match=r"tau: expected shape \(3,\) or \(M, 3\), got \(2, 4\)"):
        tda.solve(np.zeros((2, 4)))


def test_tension_distribution_matches_an_lp_and_batches_match_single_solves():
    m = tendon.Map(R2)
    tda = tendon.TensionDistribution(m, 8.9, 178.0)
    rng = np.random.default_rng(3)
    tau = rng.uniform(-5.0, 5.0, size=(400, 3))
    tau[17] = [np.nan, 0.0, 0.0]
    batch = tda.solve(tau, threads=2)
    assert batch.f.shape == (400, 4) and batch.alpha.shape == (400,) and batch.status.shape == (400,)
    assert batch.status[17] == int(tendon.TdaStatus.invalid_input)
    for k in range(0, 400, 7):
        if k == 17:
            continue
        one = tda.solve(tau[k])
        np.testing.assert_array_equal(one.f, batch.f[k])
        assert one.alpha == batch.alpha[k]
        assert one.status in (tendon.TdaStatus.ok, tendon.TdaStatus.scaled)
        assert (one.f >= 8.9 - 1e-9).all() and (one.f <= 178.0 + 1e-9).all()
        np.testing.assert_allclose(m.R @ one.f, one.alpha * tau[k], atol=1e-9)
        assert abs(one.alpha - lp_reference(m, 8.9, 178.0, tau[k])) < 1e-7
    with pytest.raises(ValueError, match=r"tau: expected shape \(3,\) or \(M, 3\)"):
        tda.solve(np.zeros(4))
    with pytest.raises(ValueError, match="limits refused"):
        tendon.TensionDistribution(m, 10.0, 11.0)


def test_finger_files_load_and_refuse_with_the_programs_line():
    f = tendon.Finger.load(os.path.join(SRC, "fingers", "examples", "two-joint.json"))
    assert f.name == "two-joint" and f.R.shape == (2, 3) and f.joints == ["proximal", "distal"]
    assert f.map().n == 2
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as bad:
        bad.write('{"R": [[8, -8, 0.0], [0.0, 6, -6]], "f_min": 5, "f_max": 100, "stiffness": [0.2, 0.12]}')
    with pytest.raises(ValueError, match="are these millimetres"):
        tendon.Finger.load(bad.name)
    os.unlink(bad.name)


def test_step_gives_the_numbers_of_tendon_sim_step_csv():
    run = tendon.step(finger="r2-index", duration=1.0)
    assert run["q"].shape == (1000, 3) and run["f"].shape == (1000, 4) and run["t"].shape == (1000,)
    sim = os.environ.get("TENDON_SIM", os.path.join(SRC, "build", "release", "src", "tendon-sim"))
    if not os.path.exists(sim):
        pytest.skip("no tendon-sim in build/release")
    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "step.csv")
        subprocess.run([sim, "step", "--duration", "1", "--csv", csv], check=True, capture_output=True)
        data = np.genfromtxt(csv, delimiter=",", names=True)
    np.testing.assert_allclose(run["q"][:, 1], data["q1"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(run["f"][:, 3], data["f3"], rtol=0, atol=1e-6)


def test_torque_ramp_gives_the_numbers_of_tendon_sim_torque_ramp_csv():
    run = tendon.torque_ramp(finger="r2-index", duration=2.0)
    assert run["tau"].shape == (2000, 3) and run["f"].shape == (2000, 4) and run["alpha"].shape == (2000,)
    assert run["report"]["joints"][run["report"]["joint"]] == "proximal"
    # The ramp goes up to its peak at half the run and back.
    ramped = run["tauref"][:, run["report"]["joint"]]
    assert abs(ramped.max() - run["report"]["peak"]) < 1e-3 * run["report"]["peak"]
    sim = os.environ.get("TENDON_SIM", os.path.join(SRC, "build", "release", "src", "tendon-sim"))
    if not os.path.exists(sim):
        pytest.skip("no tendon-sim to compare with")
    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "ramp.csv")
        subprocess.run([sim, "torque-ramp", "--duration", "2", "--csv", csv, "--out", d, "--no-plots"], check=True,
                       capture_output=True)
        data = np.genfromtxt(csv, delimiter=",", names=True)
    np.testing.assert_allclose(run["t"], data["t"], rtol=0, atol=1e-9)
    for i in range(4):
        np.testing.assert_allclose(run["f"][:, i], data["f%d" % i], rtol=0, atol=1e-6)
    np.testing.assert_allclose(run["tau"][:, 1], data["tau1"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(run["alpha"], data["alpha"], rtol=0, atol=1e-9)


def test_torque_ramp_takes_the_damping_as_tendon_sim_kd_does():
    assert tendon.torque_ramp(duration=0.2)["report"]["kd"] == 0.0
    run = tendon.torque_ramp(duration=0.5, kd=319.85)
    assert run["report"]["kd"] == 319.85
    with pytest.raises(ValueError, match="kd"):
        tendon.torque_ramp(duration=0.2, kd=-1.0)
    sim = os.environ.get("TENDON_SIM", os.path.join(SRC, "build", "release", "src", "tendon-sim"))
    if not os.path.exists(sim):
        pytest.skip("no tendon-sim to compare with")
    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "ramp.csv")
        subprocess.run([sim, "torque-ramp", "--duration", "0.5", "--kd", "319.85", "--csv", csv, "--out", d,
                        "--no-plots"], check=True, capture_output=True)
        data = np.genfromtxt(csv, delimiter=",", names=True)
    for i in range(4):
        np.testing.assert_allclose(run["f"][:, i], data["f%d" % i], rtol=0, atol=1e-6)
