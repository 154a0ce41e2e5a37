"""Mass matrix and natural frequencies against an OpenSees modal analysis, and identities."""

import numpy as np
import pytest
from fe_models import add_body_masses, smg_frame
from test_smg_stiffness import ASYM, MID, PICK, REF

from model import DesignBatch, evaluate_stiffness, preset
from model.smg.dynamics import dynamics_assembly, natural_frequencies, robot_dynamics
from model.smg.evaluate import pi_joints_at, postures
from model.smg.kinematics import LimbPoints, limb_points
from model.smg.stiffness import pi_joints_in_f0


@pytest.mark.parametrize("pose", [REF, MID, PICK, ASYM], ids=["reference", "mid-cycle", "pick", "asymmetric"])
def test_frequencies_against_opensees(pose):
    """Six lowest frequencies ≤ 1e-4 relative against frame elements + rigid bodies with the
    same masses and inertias + massless members (penalty revolutes)."""
    d = preset()
    b = DesignBatch.from_designs(d)
    theta = evaluate_stiffness(b, np.array([pose])).theta[0, 0]
    f = natural_frequencies(b, np.array([pose])).frequencies_hz[0, 0, :6]
    data = d.to_interchange()
    fr, _ = smg_frame(data, pose, theta, b.alpha[0], kt=1e12, kr=1e10)
    add_body_masses(fr, data, pose[3])
    f_fe = fr.frequencies_hz(6)
    assert np.max(np.abs(f / f_fe - 1)) <= 1e-4


def _km(pose=ASYM, lumped=False):
    post = postures(preset(), np.array([pose]))
    k, m, asm = robot_dynamics(post, lumped)
    return k[0, 0], m[0, 0], asm, post


@pytest.mark.parametrize("lumped", [False, True])
def test_mass_matrix_is_symmetric_positive_definite(lumped):
    k, m, _, _ = _km(lumped=lumped)
    assert m.shape == (20, 20)
    assert np.allclose(m, m.T, atol=1e-14)
    assert np.linalg.eigvalsh(m)[0] > 0
    assert np.allclose(k, k.T, atol=1e-9 * np.abs(k).max()) and np.linalg.eigvalsh(k)[0] > 0


@pytest.mark.parametrize("lumped", [False, True])
def test_rigid_translation_kinetic_energy(lumped):
    """Every moving body translating with v: T = ½ m_total v² (the drive units are held)."""
    _, m, asm, post = _km(lumped=lumped)
    v = np.array([0.3, -1.2, 0.7])
    u = np.zeros(20)
    for name in ("MP", "EB_I", "EB_II"):
        u[asm.indices(name)[3:]] = v  # γ = 0: the wrist brackets translate with the platform
    b = preset().bodies
    total = 2 * (b.elbow_bracket.mass + b.wrist_bracket.mass) + b.platform.mass
    if lumped:
        sub = post.sub
        l2, l3 = sub.geometry.l2[0], sub.geometry.l3[0]
        total += 2 * (0.5 * sub.mass_per_length[0][0].sum() * l2 + sub.mass_per_length[1][0].sum() * l3)
    assert np.isclose(0.5 * u @ m @ u, 0.5 * total * v @ v, rtol=1e-12)


def test_rigid_rotation_about_z_kinetic_energy():
    """A rotation ω e_z of every moving body about the base's Z axis through O_I0 (γ = 0)."""
    _, m, asm, post = _km()
    omega = 1.7
    u = np.zeros(20)
    for name in ("MP", "EB_I", "EB_II"):
        ref = np.asarray(asm.bodies[name].ref)[0, 0]
        u[asm.indices(name)] = np.r_[0, 0, omega, np.cross([0, 0, omega], ref)]
    # by hand: Σ (m |ω × r_c|² + I_zz ω²) / 2 over the brackets and the platform
    sub = post.sub
    pts = limb_points(sub.geometry.map(lambda a: a[:, None]), post.sub_theta)
    b = preset().bodies
    p = post.sub_poses[0, 0, :3]
    t = 0.5 * (b.platform.mass * omega**2 * (p[0] ** 2 + p[1] ** 2) + b.platform.inertia_diag[2] * omega**2)
    for j in range(2):
        for body, c in ((b.elbow_bracket, pts.o2[0, 0, j]), (b.wrist_bracket, pts.o3[0, 0, j])):
            t += 0.5 * (body.mass * omega**2 * (c[0] ** 2 + c[1] ** 2) + body.inertia_diag[2] * omega**2)
    assert np.isclose(0.5 * u @ m @ u, t, rtol=1e-12)


def test_k_and_m_turn_with_the_robot():
    """Rotating every point, direction, spring and inertia about Z by β: K' = D K Dᵀ, M' = D M Dᵀ."""
    post = postures(preset(), np.array([ASYM]))
    sub = post.sub
    g = sub.geometry.map(lambda a: np.asarray(a)[:, None])
    theta, pose = post.sub_theta, post.sub_poses
    springs, _ = pi_joints_at(post)
    base = dynamics_assembly(limb_points(g, theta), pose, theta, *pi_joints_in_f0(theta, springs), sub, True)
    beta = 0.9
    rz = np.array([[np.cos(beta), -np.sin(beta), 0], [np.sin(beta), np.cos(beta), 0], [0, 0, 1.0]])
    pts = limb_points(g, theta)
    rot_pts = LimbPoints(*(getattr(pts, f) @ rz.T for f in pts.__dataclass_fields__))
    rot_pose = np.concatenate([pose[..., :3] @ rz.T, pose[..., 3:] + beta], axis=-1)
    rot_theta = theta.copy()
    rot_theta[..., 0] += beta
    turned = dynamics_assembly(rot_pts, rot_pose, rot_theta, *pi_joints_in_f0(rot_theta, springs), sub, True)
    d = np.zeros((20, 20))
    for name in ("MP", "EB_I", "EB_II"):
        i = base.indices(name)
        d[np.ix_(i, i)] = np.kron(np.eye(2), rz)
    for name in ("WB_I.joint", "WB_II.joint"):
        i = base.indices(name)
        d[i, i] = 1.0
    for a, b_ in ((base.hessian(), turned.hessian()), (base.mass_matrix(), turned.mass_matrix())):
        a, b_ = a[0, 0], b_[0, 0]
        assert np.allclose(b_, d @ a @ d.T, rtol=1e-9, atol=1e-9 * np.abs(a).max())


def test_frequencies_batched_lumping_and_masks():
    base = preset()
    bad = base.to_interchange()
    bad["reference_pose"]["z"] = 3.0
    from model import SMGDesign

    r = natural_frequencies([base, SMGDesign.model_validate(bad)], cycle=17)
    assert r.ok[0].all() and not r.ok[1].any() and np.all(np.isnan(r.frequencies_hz[1]))
    one = natural_frequencies(base, np.asarray(r.poses[0, 3:4]))
    assert np.allclose(r.frequencies_hz[0, 3], one.frequencies_hz[0, 0], rtol=1e-9)
    heavy = natural_frequencies(base, cycle=17, lumped=True)
    assert np.all(heavy.frequencies_hz[0, :, :6] < r.frequencies_hz[0, :, :6])  # more mass, lower frequencies
    assert np.all(np.diff(r.frequencies_hz[0], axis=-1) >= 0)
