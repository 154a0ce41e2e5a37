"""Fourier analysis of the cycle (Parseval) and stiffness sensitivities (finite differences)."""

import numpy as np
import pytest

from model import preset, stiffness_indices
from model.fourier import FUNDAMENTAL_HZ, cycle_harmonics, resonance_check
from model.smg.evaluate import pi_joints_at, postures
from model.smg.kinematics import limb_points
from model.smg.sensitivity import parameter_perturbations, stiffness_sensitivity
from model.smg.stiffness import pi_joints_in_f0, robot_assembly


@pytest.fixture(scope="module")
def harmonics():
    return cycle_harmonics(4096)


def test_parseval(harmonics):
    """(4.68): the mean square equals A_0² + Σ A_k²/2."""
    ms = np.mean(harmonics.samples**2, axis=-1)
    a = harmonics.amplitude
    assert np.allclose(ms, a[:, 0] ** 2 + np.sum(a[:, 1:] ** 2, -1) / 2, rtol=1e-12)


def test_reconstruction_error_matches_parseval_and_decreases(harmonics):
    t = 0.5 * np.arange(4096) / 4096
    prev = np.full(3, np.inf)
    for hn in (1, 3, 7, 15, 31, 63):
        err = np.sqrt(np.mean((harmonics.reconstruct(hn, t) - harmonics.samples) ** 2, axis=-1))
        rel = err / harmonics.rms
        assert np.allclose(rel, harmonics.remainder[:, hn], rtol=1e-6, atol=1e-12)
        assert np.all(rel <= prev + 1e-15)
        prev = rel
    # the needed counts reach the tolerance and one fewer does not
    for i, n in enumerate(harmonics.needed):
        assert harmonics.remainder[i, n] < 1e-3 <= harmonics.remainder[i, n - 1]


def test_cycle_symmetry_shows_in_the_spectrum(harmonics):
    """z goes up and down twice a cycle: only even harmonics; y and ψ are odd-symmetric about
    the quarter period: only odd harmonics."""
    a = harmonics.amplitude
    scale = a.max(axis=-1)
    assert np.all(a[1, 1::2] < 1e-12 * scale[1])
    assert np.all(a[0, 2::2] < 1e-12 * scale[0]) and np.all(a[2, 2::2] < 1e-12 * scale[2])


def test_resonance_check(harmonics):
    r = resonance_check(np.array([2.0 * 3, 2.0 * 4 + 0.4, 10_000.0]), harmonics)
    assert r["harmonic"].tolist() == [3, 4, 5000]
    assert np.isclose(r["y"][0], harmonics.amplitude[0, 3] / harmonics.amplitude[0, 1:].max())
    assert np.isclose(r["z"][1], harmonics.amplitude[1, 4] / harmonics.amplitude[1, 1:].max())
    assert r["psi"][2] == 0.0 and FUNDAMENTAL_HZ == 2.0


def _kappas(asm_args):
    k = robot_assembly(*asm_args).condensed("MP")
    idx = stiffness_indices(k)
    return idx.kappa_t, idx.kappa_r


@pytest.mark.parametrize("pose_index", [0, 3])
def test_sensitivities_equal_central_differences(pose_index):
    """dκ/dk_a analytic (eigenvalue perturbation) = central finite differences, 1e-5 relative."""
    d = preset()
    res = stiffness_sensitivity(d, cycle=7)
    post = postures(d, np.asarray(res.poses[0, pose_index : pose_index + 1]))
    sub = post.sub
    g = sub.geometry.map(lambda a: np.asarray(a)[:, None])
    theta, pose = post.sub_theta, post.sub_poses
    pts = limb_points(g, theta)
    springs = pi_joints_in_f0(theta, pi_joints_at(post)[0])
    scale = np.array([1e4, 1e4, 1e4, 1e6, 1e6, 1e6])  # N·m/rad and N/m
    for limb in range(2):
        for joint in range(2):
            delta = parameter_perturbations(pts, theta, limb, joint)
            for a in range(6):
                h = 1e-4 * scale[a]
                vals = []
                for sign in (1, -1):
                    kp, kd = (s.copy() for s in springs)
                    target = kp if joint == 0 else kd
                    target[..., limb, :, :] += sign * h * delta[..., a, :, :]
                    vals.append(_kappas((pts, pose, kp, kd)))
                fd_t = (vals[0][0] - vals[1][0]) / (2 * h)
                fd_r = (vals[0][1] - vals[1][1]) / (2 * h)
                an_t = res.dkappa_t[0, pose_index, limb, joint, a]
                an_r = res.dkappa_r[0, pose_index, limb, joint, a]
                big_t = np.abs(res.dkappa_t[0, pose_index]).max()
                big_r = np.abs(res.dkappa_r[0, pose_index]).max()
                assert abs(fd_t[0, 0] - an_t) <= 1e-5 * max(abs(an_t), 1e-3 * big_t), (limb, joint, a)
                assert abs(fd_r[0, 0] - an_r) <= 1e-5 * max(abs(an_r), 1e-3 * big_r), (limb, joint, a)
