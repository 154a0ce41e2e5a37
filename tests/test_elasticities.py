"""Elasticities (k/κ)(∂κ/∂k) of κ_t, κ_r against finite differences of the public stiffness path."""

import numpy as np
import pytest

from model import preset, stiffness_indices
from model.members.pi_joint import joint_frame
from model.screws import block_rotation
from model.smg.elasticities import stiffness_elasticities
from model.smg.evaluate import pi_joints_at, postures
from model.smg.kinematics import limb_points
from model.smg.stiffness import cartesian_stiffness_from_springs
from model.springs import free_free_from_clamped


def _fd_elasticities(design, pose, h=1e-4):
    """Central differences of ln κ against ln k_a, every Π-joint entry scaled by (1 ± h),
    computed in the limb frames and condensed limb by limb (the evaluator's path), not
    through the sensitivity module's whole-robot assembly."""
    post = postures(design, np.asarray(pose)[None, :])
    g = post.sub.geometry.map(lambda a: np.asarray(a)[:, None])
    theta, poses = post.sub_theta, post.sub_poses
    springs, _ = pi_joints_at(post)  # limb frames
    pts = limb_points(g, theta, frame="limb")
    base = stiffness_indices(cartesian_stiffness_from_springs(g, theta, poses, springs))
    kappa0 = np.array([base.kappa_t[0, 0], base.kappa_r[0, 0]])
    out = np.zeros((2, 2, 2, 6))  # index, limb, joint, axis
    kdiag = np.zeros((2, 2, 6))
    for limb in range(2):
        for joint in range(2):
            d = (pts.d2 if joint == 0 else pts.d3)[..., limb, :]
            rot6 = block_rotation(joint_frame(d, pts.n[..., limb, :]), 2)
            k_clamped = springs[joint][..., limb, :, :]
            if joint == 1:
                k_clamped = k_clamped[..., 6:, 6:]
            local = np.swapaxes(rot6, -1, -2) @ k_clamped @ rot6
            for a in range(6):
                ka = local[0, 0, a, a]
                kdiag[limb, joint, a] = ka
                unit = np.zeros((6, 6))
                unit[a, a] = h * ka
                dk = rot6 @ unit @ np.swapaxes(rot6, -1, -2)
                if joint == 1:
                    dk = free_free_from_clamped(dk, pts.o2[..., limb, :], pts.o3[..., limb, :])
                vals = []
                for sign in (1, -1):
                    s = [x.copy() for x in springs]
                    s[joint][..., limb, :, :] += sign * dk
                    idx = stiffness_indices(cartesian_stiffness_from_springs(g, theta, poses, s))
                    vals.append(np.array([idx.kappa_t[0, 0], idx.kappa_r[0, 0]]))
                out[:, limb, joint, a] = (vals[0] - vals[1]) / (2 * h * kappa0)
    return out, kdiag, kappa0


@pytest.mark.parametrize("t_index", [0, 2])
def test_elasticities_equal_finite_differences(t_index):
    """ε from the eigenvalue perturbation = central differences of ln κ / ln k_a to 1e-5,
    at the pick (t = 0) and a lifted, turned pose (t = 1/6 of the cycle)."""
    d = preset()
    res = stiffness_elasticities(d, cycle=7)
    pose = res.poses[0, t_index]
    fd, kdiag, kappa0 = _fd_elasticities(d, pose)
    np.testing.assert_allclose(res.kappa_t[0, t_index], kappa0[0], rtol=1e-10)
    np.testing.assert_allclose(res.kappa_r[0, t_index], kappa0[1], rtol=1e-10)
    # the entries k_a: the same from the F0 springs as from the limb-frame ones
    scale = np.abs(kdiag).max(axis=-1, keepdims=True)
    np.testing.assert_allclose(res.k[0, t_index], kdiag, rtol=1e-9, atol=1e-11 * scale.max())
    for i, e in enumerate((res.elasticity_t, res.elasticity_r)):
        np.testing.assert_allclose(e[0, t_index], fd[i], rtol=0, atol=1e-5)
    # something to compare: the largest elasticities are of order 0.1–1, not all tiny
    assert np.abs(res.elasticity_t[0, t_index]).max() > 0.05
    assert np.abs(res.elasticity_r[0, t_index]).max() > 0.05


def test_free_translation_has_zero_elasticity():
    """The distal joints' tr_q is exactly 0 (all hinges passive): its elasticity is 0, while
    the derivative itself is finite."""
    res = stiffness_elasticities(preset(), cycle=3)
    assert np.all(res.k[..., 1, 4] == 0.0)
    assert np.all(res.elasticity_t[..., 1, 4] == 0.0) and np.all(res.elasticity_r[..., 1, 4] == 0.0)
    assert np.all(np.isfinite(res.dkappa_t[..., 1, 4]))
