"""Inverse/forward kinematics, the thesis's design vector and the test cycle."""

import numpy as np
import pytest

from model import cycle_poses, design_from_thesis_vector, evaluate_stiffness, preset
from model.cycle import TAU, cycle_profile, cycle_times
from model.smg.batch import DesignBatch
from model.smg.design import thesis_link_lengths
from model.smg.kinematics import forward_kinematics, inverse_kinematics


def geometry():
    return DesignBatch.from_designs(preset()).geometry.map(lambda a: a[0])


def test_reference_pose_angles():
    """MODEL.md §4: θJ2 = 95.41°, θJ3 = 45.00° for both limbs at the reference pose."""
    theta, ok = inverse_kinematics(geometry(), np.array([0.3, 0.0, 0.991, 0.0]))
    assert ok.all()
    deg = np.degrees(theta)
    assert np.allclose(deg[:, 1], 95.41, atol=0.005)
    assert np.allclose(deg[:, 2], 45.00, atol=0.005)
    assert np.allclose(deg[:, 0], [0.0, 180.0])
    assert np.allclose(deg[:, 3], 0.0)


def test_forward_of_inverse_is_identity():
    rng = np.random.default_rng(11)
    poses = np.column_stack(
        [rng.uniform(0.25, 0.35, 200), rng.uniform(-0.15, 0.15, 200), rng.uniform(0.95, 1.0, 200),
         rng.uniform(-0.8, 0.8, 200)]
    )
    g = geometry()
    theta, ok = inverse_kinematics(g, poses)
    assert ok.all()
    back, closure = forward_kinematics(g, theta)
    assert np.allclose(back, poses, atol=1e-12)
    assert np.all(closure < 1e-12)
    assert np.all(theta[..., 1] > theta[..., 2])  # elbow-outward branch


def test_unreachable_pose_is_flagged_per_limb():
    g = geometry()
    _, ok = inverse_kinematics(g, np.array([[0.3, 0.0, 2.0, 0.0], [-0.5, 0.0, 0.95, 0.0]]))
    assert not ok[0].any()
    assert ok[1, 1] == np.False_ or ok[1, 0] == np.False_


def test_thesis_vector_reproduces_reference_link_lengths():
    """(5.8–5.9) at the reference angles give the prototype's l2, l3."""
    d = preset()
    g = d.geometry
    theta, _ = inverse_kinematics(geometry(), np.array([0.3, 0.0, 0.991, 0.0]))
    l2, l3 = thesis_link_lengths(g.l0, theta[0, 1], theta[0, 2], g.w_II, g.a_II, g.l1, g.a1, g.h, 0.991)
    assert np.isclose(l2, g.l2, rtol=1e-12) and np.isclose(l3, g.l3, rtol=1e-12)
    new = design_from_thesis_vector([0.62, np.radians(100), np.radians(40), 0.05, 0.03])
    t, ok = inverse_kinematics(
        DesignBatch.from_designs(new).geometry.map(lambda a: a[0]), np.array([0.31, 0, 0.991, 0])
    )
    assert ok.all() and np.allclose(np.degrees(t[:, 1:3]), [[100, 40], [100, 40]])


def test_thesis_vector_with_nonpositive_length_is_rejected():
    with pytest.raises(ValueError, match="geometry.l2"):
        design_from_thesis_vector([0.6, np.radians(90), np.radians(89), 0.01, 0.01])


# ---- the cycle --------------------------------------------------------------------


def test_cycle_endpoints_and_shape():
    t = cycle_times(5)
    assert np.allclose(t, [0, 0.125, 0.25, 0.375, 0.5])
    p = cycle_profile(np.array([0.0, 0.125, 0.25, 0.5]))
    assert np.allclose(p.y, [-0.15, 0.0, 0.15, -0.15])
    assert np.allclose(p.w, [0.0, 1.0, 0.0, 0.0])
    assert np.allclose(p.psi, [-np.pi / 2, 0.0, np.pi / 2, -np.pi / 2])


def test_cycle_derivatives_are_consistent_and_c2():
    """Analytic derivatives match central differences; velocity and acceleration are continuous."""
    t = np.linspace(1e-4, 0.5 - 1e-4, 2001)
    h = 1e-7
    p, pp, pm = cycle_profile(t), cycle_profile(t + h), cycle_profile(t - h)
    for f, df, d2f in (("y", "dy", "d2y"), ("w", "dw", "d2w"), ("psi", "dpsi", "d2psi")):
        fd = (getattr(pp, f) - getattr(pm, f)) / (2 * h)
        assert np.allclose(fd, getattr(p, df), atol=1e-5 * max(1, np.abs(getattr(p, df)).max()))
        fd2 = (getattr(pp, df) - getattr(pm, df)) / (2 * h)
        assert np.allclose(fd2, getattr(p, d2f), atol=1e-4 * max(1, np.abs(getattr(p, d2f)).max()))
    # C²: position, velocity and acceleration continuous across every piece boundary
    eps = 1e-9
    knots = np.array([TAU, 0.25 - TAU, 0.25, 0.25 + TAU, 0.5 - TAU])
    lo, hi = cycle_profile(knots - eps), cycle_profile(knots + eps)
    for name in ("y", "dy", "d2y", "w", "dw", "d2w", "psi", "dpsi", "d2psi"):
        scale = max(1.0, np.abs(getattr(p, name)).max())
        assert np.allclose(getattr(lo, name), getattr(hi, name), atol=1e-5 * scale), name
    mid = (t > TAU + 1e-3) & (t < 0.25 - TAU - 1e-3)
    assert np.allclose(p.d2y[mid], 0) and np.allclose(p.d2w[mid], 0)
    assert np.isclose(p.dy[np.argmin(np.abs(t - 0.125))], 1.5)


def test_cycle_poses_use_rotation_ratio():
    ref = np.array([0.3, 0.0, 0.991, 0.1])
    poses = cycle_poses(ref, 2.0, 5)
    assert np.allclose(poses[:, 3], 0.1 + np.array([-1, 0, 1, 0, -1]) * np.pi / 4)
    assert np.allclose(poses[:, 2], [0.991, 0.966, 0.991, 0.966, 0.991])
    assert np.allclose(poses[:, 1], [-0.15, 0, 0.15, 0, -0.15])


def test_singularity_margin_at_pick_and_place():
    """MODEL.md §7: the cycle stays 39.8° from the parallel singularity at the pick and place points."""
    r = evaluate_stiffness(preset(), cycle=5)
    assert np.allclose(r.singularity_margin_deg[0, [0, 2, 4]], 39.8, atol=0.05)
    assert np.isclose(r.singularity_margin_deg[0, 1], r.singularity_margin_deg[0, 3])


def test_stiffness_collapses_at_the_parallel_singularity():
    """Independent check of the margin: where it vanishes the locked robot has a mechanism,
    so the 6×6 loses a direction (its least eigenvalue drops by orders of magnitude)."""
    from scipy.optimize import brentq

    d = preset()

    def margin(phi):
        return evaluate_stiffness(d, np.array([[0.3, 0.0, 0.991, phi]])).singularity_margin_deg[0, 0]

    lo = evaluate_stiffness(d, np.array([[0.3, 0.0, 0.991, 0.0]]))
    phis = np.radians(np.linspace(60, 89, 59))
    m = np.array([margin(p) for p in phis])
    i = int(np.argmin(m))
    assert m[i] < 1.5
    phi_star = brentq(lambda p: _signed(d, p), phis[max(i - 2, 0)], phis[min(i + 2, 58)], xtol=1e-14)
    near = evaluate_stiffness(d, np.array([[0.3, 0.0, 0.991, phi_star]]))
    e_ref = np.linalg.eigvalsh(lo.K[0, 0])[0]
    e_sing = np.linalg.eigvalsh(near.K[0, 0])[0]
    assert e_sing < 1e-3 * e_ref


def _signed(d, phi):
    """Signed version of the margin's cosine: a·b/(|a||b|)-style angle crossing zero."""
    from model.smg.kinematics import inverse_kinematics as ik

    g = DesignBatch.from_designs(d).geometry.map(lambda a: a[0])
    th, _ = ik(g, np.array([0.3, 0.0, 0.991, phi]))
    t1, t3 = th[:, 0], th[:, 2]
    u = np.stack([np.cos(t1), np.sin(t1)], -1)
    a = np.tan(t3[0]) * u[0] - np.tan(t3[1]) * u[1]
    # cross product a × b (2-D) vanishes when a ∥ b
    b = np.array([-np.sin(phi), np.cos(phi)])
    return (a[0] * b[1] - a[1] * b[0]) / np.linalg.norm(a)


def test_vectorized_thesis_batch_equals_one_design_at_a_time():
    base = preset()
    x = np.array(
        [[0.62, np.radians(100), np.radians(40), 0.05, 0.03],
         [0.6, np.radians(90), np.radians(89), 0.01, 0.01],  # l2 < 0
         [0.55, np.radians(110), np.radians(60), 0.02, 0.04]]
    )
    batch = DesignBatch.from_thesis_vectors(x, base)
    assert batch.valid.tolist() == [True, False, True]
    assert batch.reason[1].startswith("geometry.l2")
    r = evaluate_stiffness(batch)
    assert r.ok[:, 0].tolist() == [True, False, True] and r.reason[1, 0].startswith("geometry.l2")
    for i in (0, 2):
        one = evaluate_stiffness(design_from_thesis_vector(x[i], base))
        assert np.allclose(r.K[i, 0], one.K[0, 0], rtol=1e-12, atol=1e-9 * np.abs(one.K).max())


def test_length_scaling_of_articulated_members_equals_the_engine():
    """Euler–Bernoulli members scale exactly with length, hinge condensation included."""
    from model.members.pi_joint import articulated_members
    from model.members.properties import length_scaling
    from model.smg.batch import JointConstruction

    for joint in ("proximal", "distal"):
        c = JointConstruction.from_designs([preset()], joint)
        unit = articulated_members(c.members(np.ones(1)))
        for length in (0.17, 0.6329, 1.9):
            direct = articulated_members(c.members(np.array([length])))
            scaled = length_scaling(np.array([length]))[:, None] * unit
            assert np.allclose(scaled, direct, rtol=1e-12, atol=1e-9 * np.abs(direct).max())
