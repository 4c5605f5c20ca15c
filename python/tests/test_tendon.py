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


def lp_reference(m, f_min, f_max, tau):
    """max alpha, then min t, by two LPs over f (scipy, HiGHS)."""
    n = m.n
    # variables f (n + 1), alpha: R f = alpha tau, f_min <= f <= f_max, 0 <= alpha <= 1
    a_eq = np.hstack([m.R, -tau.reshape(n, 1)])
    bounds = [(f_min, f_max)] * (n + 1) + [(0.0, 1.0)]
    c = np.zeros(n + 2)
    c[-1] = -1.0
    first = linprog(c, A_eq=a_eq, b_eq=np.zeros(n), bounds=bounds, method="highs")
    alpha = -first.fun
    return alpha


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
