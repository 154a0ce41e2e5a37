"""The eight pairs' constraint matrices (2.14)–(2.48): allowed motions satisfy them, others
do not; the null screws span exactly the redundant rows."""

import numpy as np
import pytest

from model.kinematic_pairs import DOF, PAIRS, constraint_matrices, freedom_screws, null_screws

rng = np.random.default_rng(21)


def _pair(kind):
    e = rng.standard_normal(3)
    e /= np.linalg.norm(e)
    e2 = np.cross(e, rng.standard_normal(3))
    e2 /= np.linalg.norm(e2)
    u = 0.3 * np.cross(e, rng.standard_normal(3))  # a Π-joint's member, normal to its hinges
    return dict(rho=rng.standard_normal(3), gamma=rng.standard_normal(3), e=e, e2=e2, u=u, pitch=0.013)


@pytest.mark.parametrize("kind", PAIRS)
def test_allowed_relative_motions_satisfy_the_constraints(kind):
    g = _pair(kind)
    kp, kt = constraint_matrices(kind, g["rho"], g["gamma"], g["e"], g["e2"], g["u"], g["pitch"])
    s = freedom_screws(kind, g["e"], g["e2"], g["u"], g["pitch"])
    assert s.shape == (6, DOF[kind])
    for _ in range(5):
        w_prev, c_prev = rng.standard_normal((2, 3))
        rel = s @ rng.standard_normal(DOF[kind])
        reach = g["gamma"] + (g["u"] if kind == "PI" else 0.0)  # prev COM → the point on link i
        v_point = c_prev + np.cross(w_prev, reach) + rel[3:]
        w_i = w_prev + rel[:3]
        c_i = v_point - np.cross(w_i, g["rho"])
        t_prev, t_i = np.r_[w_prev, c_prev], np.r_[w_i, c_i]
        assert np.allclose(kp @ t_prev + kt @ t_i, 0, atol=1e-12)
    # and the rows have rank 6 − f: a motion outside the freedoms violates them
    rows = np.hstack([kp, kt])
    assert np.linalg.matrix_rank(rows) == 6 - DOF[kind]
    bad = rng.standard_normal(12)
    assert np.linalg.norm(rows @ bad) > 1e-3


@pytest.mark.parametrize("kind", PAIRS)
def test_null_screws_span_the_left_null_space(kind):
    g = _pair(kind)
    kp, kt = constraint_matrices(kind, g["rho"], g["gamma"], g["e"], g["e2"], g["u"], g["pitch"])
    sn = null_screws(kind, g["e"], g["e2"], g["u"])
    assert sn.shape == (6, DOF[kind])
    assert np.allclose(sn.T @ np.hstack([kp, kt]), 0, atol=1e-12)
    assert np.linalg.matrix_rank(sn) == DOF[kind]


def test_batched_matrices():
    g = [_pair("PI") for _ in range(4)]
    stack = {k: np.stack([x[k] for x in g]) for k in ("rho", "gamma", "e", "u")}
    kp, kt = constraint_matrices("PI", stack["rho"], stack["gamma"], stack["e"], None, stack["u"])
    for i, x in enumerate(g):
        a, b = constraint_matrices("PI", x["rho"], x["gamma"], x["e"], None, x["u"])
        assert np.allclose(kp[i], a) and np.allclose(kt[i], b)


def test_unknown_pair():
    with pytest.raises(ValueError, match="unknown kinematic pair"):
        constraint_matrices("Q", np.zeros(3), np.zeros(3))
