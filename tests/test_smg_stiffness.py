"""The SMG's 6×6 at P against an OpenSees frame model of the whole robot, and invariances."""

import numpy as np
import pytest
from fe_frame import scaled_error
from fe_models import smg_frame

from model import DesignBatch, design_from_thesis_vector, evaluate_stiffness, preset, stiffness_indices
from model.cycle import cycle_poses
from model.screws import transfer
from model.smg.kinematics import LimbPoints, inverse_kinematics, limb_points
from model.smg.stiffness import cartesian_stiffness, limb_pi_joint_stiffness, pi_joints_in_f0, robot_assembly

REF = (0.3, 0.0, 0.991, 0.0)
MID = tuple(cycle_poses(np.array(REF), 2.0, 5)[1])  # t = 0.125: limbs coplanar, 25 mm up
PICK = tuple(cycle_poses(np.array(REF), 2.0, 5)[0])  # t = 0: y = −0.15, φ = −45°
ASYM = (0.36, 0.1, 0.93, 0.5)  # off-centre, both parallelograms sheared differently


@pytest.mark.parametrize("pose", [REF, MID, PICK, ASYM], ids=["reference", "mid-cycle", "pick", "asymmetric"])
def test_cartesian_stiffness_against_opensees(pose):
    """≤ 1e-5 relative, entrywise scaled by sqrt(K_ii K_jj) (the FE revolutes are penalty springs)."""
    d = preset()
    b = DesignBatch.from_designs(d)
    r = evaluate_stiffness(b, np.array([pose]))
    assert r.ok[0, 0]
    if pose is ASYM:
        assert np.all(np.abs(r.shear_deg[0, 0]) > 2.0)
    fr, mp = smg_frame(d.to_interchange(), pose, r.theta[0, 0], b.alpha[0])
    err = scaled_error(r.K[0, 0], fr.stiffness_at(mp))
    assert err <= 1e-5, err


def test_symmetric_positive_definite_along_the_cycle():
    r = evaluate_stiffness(preset(), cycle=21)
    k = r.K[0]
    assert r.ok.all()
    assert np.allclose(k, np.swapaxes(k, -1, -2), rtol=0, atol=1e-9 * np.abs(k).max())
    assert np.all(np.linalg.eigvalsh(k)[:, 0] > 0)


def _parts(design, pose):
    b = DesignBatch.from_designs(design)
    g = b.geometry.map(lambda a: np.asarray(a)[:, None])
    p = np.asarray(pose, dtype=float)[None, None]
    theta, ok = inverse_kinematics(g, p)
    assert ok.all()
    return b, g, p, theta


def test_transfer_to_another_reference_point():
    """The engine referred to Q gives Wᵀ K_P W: the robot's stiffness is one tensor."""
    b, g, p, theta = _parts(preset(), ASYM)
    q = np.array([0.1, -0.2, 0.8])
    kp, _ = cartesian_stiffness(g, theta, p, b.alpha[:, None], b.k_art, b.members)
    kq, _ = cartesian_stiffness(g, theta, p, b.alpha[:, None], b.k_art, b.members, ref_point=q)
    w = transfer(q, p[0, 0, :3])
    assert np.allclose(kq[0, 0], w.T @ kp[0, 0] @ w, rtol=1e-9, atol=1e-9 * np.abs(kq).max())


def test_rotating_the_whole_robot_about_z_rotates_k():
    b, g, p, theta = _parts(preset(), ASYM)
    beta = 0.7
    rz = np.array([[np.cos(beta), -np.sin(beta), 0], [np.sin(beta), np.cos(beta), 0], [0, 0, 1.0]])
    pts = limb_points(g, theta)
    alpha = b.alpha[:, None]
    springs = pi_joints_in_f0(theta, limb_pi_joint_stiffness(theta, alpha, b.k_art, b.members)[0])
    k_ref = robot_assembly(pts, p, *springs).condensed("MP")
    # the same robot, every point, direction and spring turned about Z by β
    rot_pts = LimbPoints(*(getattr(pts, f) @ rz.T for f in pts.__dataclass_fields__))
    rot_pose = np.concatenate([p[..., :3] @ rz.T, p[..., 3:] + beta], axis=-1)
    rot_theta = theta.copy()
    rot_theta[..., 0] += beta
    rot_springs = pi_joints_in_f0(rot_theta, limb_pi_joint_stiffness(rot_theta, alpha, b.k_art, b.members)[0])
    k_rot = robot_assembly(rot_pts, rot_pose, *rot_springs).condensed("MP")
    big = np.kron(np.eye(2), rz)
    assert np.allclose(k_rot[0, 0], big @ k_ref[0, 0] @ big.T, rtol=1e-9, atol=1e-9 * np.abs(k_ref).max())


def _variants():
    base = preset()
    two_bars = base.to_interchange()
    two_bars["distal"]["members"] = two_bars["distal"]["members"][::2]  # one bar per line
    two_bars["name"] = "two-distal-bars"
    from model import SMGDesign

    thesis = design_from_thesis_vector([0.65, np.radians(100), np.radians(50), 0.04, 0.03])
    return [base, SMGDesign.model_validate(two_bars), thesis]


def test_batched_equals_one_by_one():
    """Designs with different geometry and member counts, poses differing per design.
    17 poses per design: the batch interpolates its Π-joints (pi_joint_fourier), the
    single evaluations assemble them directly."""
    designs = _variants()
    rng = np.random.default_rng(4)
    poses = np.stack(
        [
            np.column_stack([np.full(17, d.reference_pose.x), rng.uniform(-0.1, 0.1, 17),
                             rng.uniform(0.95, 0.99, 17), rng.uniform(-0.6, 0.6, 17)])
            for d in designs
        ]
    )
    batch = evaluate_stiffness(designs, poses)
    assert batch.ok.all()
    for i, d in enumerate(designs):
        for j in range(0, 17, 4):
            one = evaluate_stiffness(d, poses[i, j][None])
            assert np.allclose(batch.K[i, j], one.K[0, 0], rtol=1e-12, atol=1e-9 * np.abs(one.K).max())
            assert np.isclose(batch.kappa_t[i, j], one.kappa_t[0, 0], rtol=1e-12)
            assert np.allclose(batch.theta[i, j], one.theta[0, 0])


def test_unreachable_and_invalid_are_reported_not_silent():
    d = preset()
    bad = d.to_interchange()
    bad["reference_pose"]["z"] = 3.0
    from model import SMGDesign

    r = evaluate_stiffness([d, SMGDesign.model_validate(bad)], np.array([REF, (0.3, 0.0, 2.5, 0.0)]))
    assert r.ok.tolist() == [[True, False], [False, False]]
    assert r.reason[0, 1] == "pose unreachable by limb I"
    assert r.reason[1, 0].startswith("reference pose unreachable")
    assert np.all(np.isnan(r.K[~r.ok])) and np.all(r.reason[~r.ok] != "")
    assert np.all(np.isfinite(r.K[r.ok])) and np.all(r.reason[r.ok] == "")


def test_index_reduction_equals_the_long_construction():
    """(3.44)–(3.49) with explicit orthogonal eigenvector matrices, computed the long way."""
    r = evaluate_stiffness(preset(), np.array([REF, MID, PICK, ASYM]))
    for k in r.K[0]:
        k11, k12, k22 = k[:3, :3], k[:3, 3:], k[3:, 3:]
        # force equation f = K12ᵀ θ + K22 σ: S_θ, S_σ eigenvectors of K_βᵀ K_β
        _, s_theta = np.linalg.eigh(k12 @ k12.T)
        _, s_sigma = np.linalg.eigh(k22.T @ k22)
        g_f = np.hstack([k12.T @ s_theta, k22 @ s_sigma])
        lam = np.sort(np.linalg.eigvalsh(g_f.T @ g_f))[-3:]  # the three non-zero eigenvalues
        # moment equation n = K11 θ + K12 σ
        _, h_theta = np.linalg.eigh(k11.T @ k11)
        _, h_sigma = np.linalg.eigh(k12.T @ k12)
        g_n = np.hstack([k11 @ h_theta, k12 @ h_sigma])
        mu = np.sort(np.linalg.eigvalsh(g_n.T @ g_n))[-3:]
        idx = stiffness_indices(k)
        assert np.isclose(idx.kappa_t, np.sqrt(lam.min()), rtol=1e-9)
        assert np.isclose(idx.kappa_r, np.sqrt(mu.min()), rtol=1e-9)
        assert np.isclose(idx.lambda_min_k22, np.linalg.eigvalsh(k22)[0], rtol=1e-12)
        assert np.isclose(idx.lambda_min_k11, np.linalg.eigvalsh(k11)[0], rtol=1e-12)


def test_limb_by_limb_condensation_equals_whole_robot():
    """Condensing each limb to the MP and adding == condensing the 20-coordinate robot (3.40)."""
    b, g, p, theta = _parts(preset(), ASYM)
    kp, _ = cartesian_stiffness(g, theta, p, b.alpha[:, None], b.k_art, b.members)
    pts = limb_points(g, theta)
    springs = pi_joints_in_f0(theta, limb_pi_joint_stiffness(theta, b.alpha[:, None], b.k_art, b.members)[0])
    whole = robot_assembly(pts, p, *springs)
    assert whole.size == 20
    assert np.allclose(whole.condensed("MP"), kp, rtol=1e-10, atol=1e-9 * np.abs(kp).max())


def test_closed_form_least_eigenvalue():
    from model.stiffness_indices import eigvalsh3_min

    rng = np.random.default_rng(0)
    a = rng.standard_normal((1000, 3, 3))
    a = a @ np.swapaxes(a, -1, -2) * rng.uniform(1, 1e6, (1000, 1, 1))
    a[0] = np.diag([3.0, 3.0, 3.0])  # repeated eigenvalue
    a[1] = np.diag([1e5, 2e5, 7.0])
    ref = np.linalg.eigvalsh(a)[:, 0]
    top = np.linalg.eigvalsh(a)[:, -1]
    assert np.all(np.abs(eigvalsh3_min(a) - ref) <= 1e-12 * top)


def test_the_least_eigenvalue_stays_accurate_when_the_two_smallest_meet():
    """A symmetric robot at a symmetric pose (the Delta at (0, 0, z)) has a double smallest
    eigenvalue, where Smith's formula alone keeps only half the digits: the result must still
    match LAPACK to 1e-12 of itself."""
    from model.stiffness_indices import eigvalsh3_min

    rng = np.random.default_rng(4)
    q, _ = np.linalg.qr(rng.normal(size=(500, 3, 3)))
    lam = np.sort(rng.uniform(1e5, 2e6, size=(500, 3)), axis=-1)
    lam[:, 1] = lam[:, 0] * (1 + rng.choice([0.0, 1e-12, 1e-9, 1e-7], size=500))  # (nearly) double
    a = q @ (lam[..., None] * np.swapaxes(q, -1, -2))
    a = 0.5 * (a + np.swapaxes(a, -1, -2))
    ref = np.linalg.eigvalsh(a)[:, 0]
    assert np.max(np.abs(eigvalsh3_min(a) - ref) / ref) < 1e-12


def test_poses_shared_by_the_designs_are_a_read_only_view():
    """(n, 4) poses for one design or many: (nd, n, 4), read-only (the caller's array is not
    written through the result), the same values; the Delta's likewise."""
    from model.delta import delta_preset
    from model.delta.analysis import as_delta_batch, delta_stiffness

    base = preset()
    poses = np.array([[0.3, 0.0, 0.991, 0.0], [0.31, 0.02, 0.98, 0.1]])
    for nd in (1, 3):
        r = evaluate_stiffness(DesignBatch.from_designs([base] * nd), poses)
        assert r.poses.shape == (nd, 2, 4) and not r.poses.flags.writeable
        assert all(np.array_equal(r.poses[i], poses) for i in range(nd)) and r.ok.all()
        d = delta_stiffness(as_delta_batch([delta_preset()] * nd), poses[:, :3] - [0.3, 0.0, 0.1])
        assert d.poses.shape == (nd, 2, 3) and not d.poses.flags.writeable
