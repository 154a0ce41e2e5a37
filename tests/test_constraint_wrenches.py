"""Constraint wrenches and actuator torques (Ch. 2) against physical identities."""

import numpy as np
import pytest

from model import DesignBatch, preset
from model.smg.constraint_wrenches import JOINT_NAMES, constraint_wrench_analysis
from model.smg.kinematics import inverse_kinematics, inverse_kinematics_rates, limb_points


@pytest.fixture(scope="module")
def cycle():
    return constraint_wrench_analysis(preset(), samples=201)


def test_mobility_is_the_nullity_of_the_constraint_matrix(cycle):
    for k in (0, 37, 100):
        assert 42 - np.linalg.matrix_rank(cycle.system.K[0, k]) == 4


def test_power_balance_along_the_cycle(cycle):
    """Σ τ θ̇ = d(T + V_g)/dt of the rigid model, within 1e-8 relative."""
    scale = np.abs(cycle.energy_rate).max()
    assert scale > 10.0  # the cycle does accelerate the robot
    assert np.abs(cycle.actuator_power - cycle.energy_rate).max() <= 1e-8 * scale


def test_constraint_wrenches_are_reciprocal_to_the_joint_screws(cycle):
    """(2.8): no joint's constraint wrench, at its point, does work on its freedoms."""
    for i, s in enumerate(cycle.system.freedoms):
        w = cycle.joint_wrench[..., i, :]
        work = np.einsum("...k,...kf->...f", w, s)
        scale = np.abs(w).max() * max(1.0, np.abs(s).max())
        assert np.abs(work).max() <= 1e-10 * scale, JOINT_NAMES[i]


def test_static_torques_equal_virtual_work():
    """Holding a posture: τ = J⁻ᵀ ∂V/∂x, J = ∂θ_actuated/∂x by central differences of the
    inverse kinematics, V = −g Σ m z_c of the moving bodies."""
    d = preset()
    stat = constraint_wrench_analysis(d, samples=9, static=True)
    b = DesignBatch.from_designs(d)
    g = b.geometry.map(lambda a: a[0])
    m = b.bodies.mass[0]
    com = b.bodies.com[0]

    def potential(pose):
        th, ok = inverse_kinematics(g, pose)
        assert ok.all()
        pts = limb_points(g, th)
        v = 0.0
        for j in range(2):
            for k, origin in enumerate((pts.o0, pts.o2, pts.o3)):
                c = origin[j][2] + com[k][2]  # the offsets are in the limb frame; z is unchanged by θ1
                v -= 9.81 * m[k] * c
        v -= 9.81 * m[3] * (pose[2] + com[3][2])
        return v

    def actuated(pose):
        th, _ = inverse_kinematics(g, pose)
        return np.array([th[0, 0], th[0, 1], th[1, 0], th[1, 1]])

    h = 1e-6
    for k in range(9):
        pose = stat.poses[0, k]
        jac = np.zeros((4, 4))
        grad = np.zeros(4)
        for c in range(4):
            dp = np.zeros(4)
            dp[c] = h
            jac[:, c] = (actuated(pose + dp) - actuated(pose - dp)) / (2 * h)
            grad[c] = (potential(pose + dp) - potential(pose - dp)) / (2 * h)
        tau = np.linalg.solve(jac.T, grad)
        assert np.allclose(stat.tau[0, k], tau, rtol=1e-6, atol=1e-6 * np.abs(tau).max())


def test_joint_rates_against_finite_differences():
    """Analytic θ̇, θ̈ of the inverse kinematics against central differences (h = 1e-6 s)."""
    from model.cycle import LIFT_Z, cycle_profile

    d = preset()
    b = DesignBatch.from_designs(d)
    g = b.geometry.map(lambda a: a[0])
    ref = b.reference_pose[0]

    def motion_at(t):
        p = cycle_profile(t)
        z = np.zeros_like(t)
        pose = np.stack([ref[0] + z, ref[1] + p.y, ref[2] - LIFT_Z * p.w, ref[3] + p.psi / 2], -1)
        dpose = np.stack([z, p.dy, -LIFT_Z * p.dw, p.dpsi / 2], -1)
        ddpose = np.stack([z, p.d2y, -LIFT_Z * p.d2w, p.d2psi / 2], -1)
        return inverse_kinematics_rates(g, pose, dpose, ddpose)[0]

    t = np.array([0.013, 0.037, 0.08, 0.12, 0.18, 0.23, 0.27, 0.34, 0.41, 0.47])  # away from the knots
    h = 1e-6
    m, mp, mm = motion_at(t), motion_at(t + h), motion_at(t - h)
    fd = (np.unwrap(np.stack([mm.theta, mp.theta]), axis=0)[1] - mm.theta) / (2 * h)
    assert np.allclose(fd, m.dtheta, rtol=1e-6, atol=1e-7 * np.abs(m.dtheta).max())
    fd2 = (mp.dtheta - mm.dtheta) / (2 * h)
    assert np.allclose(fd2, m.ddtheta, rtol=1e-5, atol=1e-6 * np.abs(m.ddtheta).max())


def test_peaks_and_batching(cycle):
    assert cycle.peak_force.shape == (1, 8) and np.all(cycle.peak_force > 0)
    assert cycle.peak_moment[0, JOINT_NAMES.index("S_I")] < 1e-9  # a spherical joint carries no moment
    two = constraint_wrench_analysis(DesignBatch.from_designs([preset(), preset()]), samples=201)
    assert np.allclose(two.tau[1], cycle.tau[0]) and np.allclose(two.joint_wrench[0], cycle.joint_wrench[0])
