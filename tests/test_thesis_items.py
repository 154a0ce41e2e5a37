"""The thesis-item studies (studies/thesis_items.py, docs/thesis-items.md): quick physical checks."""

import numpy as np
import pytest

from model import evaluate_stiffness, preset
from model.members.properties import section_properties
from model.smg.batch import DesignBatch
from model.smg.constraint_wrenches import constraint_wrench_analysis, cycle_motion
from model.smg.constructions import clamped_diagonal, joint_masses, with_construction
from model.smg.workspace import workspace_volume
from studies.thesis_items import (
    EIGHT_PLY,
    constraint_matrix,
    eight_ply_distal,
    lambda_mu,
    select_designs,
    workspace_points,
)


@pytest.fixture(scope="module")
def cycle5():
    """The reference design's cycle at t = 0, 0.125 (mid-cycle, limbs coplanar), 0.25, 0.375, 0.5 s."""
    b = DesignBatch.from_designs(preset())
    t, pose, dpose, ddpose = cycle_motion(b.reference_pose, b.rotation_ratio, 5)
    return t, pose[0], dpose[0], ddpose[0]


def test_uu_relaxation_is_singular_where_the_limbs_are_coplanar(cycle5):
    """The U–U version's (2.58) loses rank (52 → 51) exactly at mid-cycle, where the limb
    planes are parallel, and nowhere else among the samples; the S–R version never does."""
    t, pose, dpose, ddpose = cycle5
    for variant in ("U-U wrist n_J", "U-U wrist u_J"):
        a, _, ok = constraint_matrix(preset(), pose, dpose, ddpose, variant)
        assert ok.all()
        assert list(np.linalg.matrix_rank(a)) == [52, 51, 52, 51, 52], variant
    a, _, _ = constraint_matrix(preset(), pose, dpose, ddpose, "S-R")
    assert list(np.linalg.matrix_rank(a)) == [52] * 5
    # a static pose off the plane y = 0 (φ = 0): regular again
    a, _, _ = constraint_matrix(preset(), np.array([[0.3, 0.05, 0.991, 0.0]]), variant="U-U wrist n_J")
    assert np.linalg.matrix_rank(a[0]) == 52


def test_uu_singular_motion_is_a_platform_tilt_with_the_motors_locked(cycle5):
    """At the singular pose the left null vector of (2.58) is a motion the locked actuators
    allow: the platform turns about the (common) horizontal hinge direction n = ±Y while
    both drive units stand still."""
    t, pose, dpose, ddpose = cycle5
    a, _, _ = constraint_matrix(preset(), pose[1], dpose[1], ddpose[1], "U-U wrist n_J")
    u, _, _ = np.linalg.svd(a)
    twists = u[:42, -1].reshape(7, 6)
    mp = twists[3]
    omega = mp[:3] / np.linalg.norm(mp[:3])
    assert abs(abs(omega[1]) - 1.0) < 1e-9
    assert np.linalg.norm(twists[[0, 6]]) < 1e-9 * np.linalg.norm(mp)


def test_uu_torques_equal_the_projects_away_from_the_singularity():
    """Off the singular instants both relaxations give the same actuator torques (they
    follow from the motion by virtual power), the project's own S–R analysis included."""
    d = preset()
    b = DesignBatch.from_designs(d)
    t, pose, dpose, ddpose = cycle_motion(b.reference_pose, b.rotation_ratio, 7)
    pose, dpose, ddpose = pose[0], dpose[0], ddpose[0]
    taus = []
    for variant in ("S-R", "U-U wrist n_J"):
        a, rhs, _ = constraint_matrix(d, pose, dpose, ddpose, variant)
        taus.append(np.linalg.solve(a, rhs[..., None])[..., 48:, 0])
    ref = constraint_wrench_analysis(d, samples=7).tau[0]
    np.testing.assert_allclose(taus[0], ref, rtol=0, atol=1e-8 * np.abs(ref).max())
    np.testing.assert_allclose(taus[1], ref, rtol=0, atol=1e-8 * np.abs(ref).max())


def test_lambda_mu_are_the_eigenvalues_behind_the_indices():
    """√λ_1 = κ_t, √μ_1 = κ_r of the evaluator (3.49); Σλ_i = ‖[K12ᵀ K22]‖_F² (trace of G_f Gfᵀ)."""
    res = evaluate_stiffness(preset(), cycle=9)
    lam, mu = lambda_mu(res.K[0])
    np.testing.assert_allclose(np.sqrt(lam[:, 0]), res.kappa_t[0], rtol=1e-9)
    np.testing.assert_allclose(np.sqrt(mu[:, 0]), res.kappa_r[0], rtol=1e-8)
    k = res.K[0]
    np.testing.assert_allclose(lam.sum(-1), np.sum(k[:, :, 3:] ** 2, axis=(-1, -2)), rtol=1e-10)
    np.testing.assert_allclose(mu.sum(-1), np.sum(k[:, :3, :] ** 2, axis=(-1, -2)), rtol=1e-10)
    assert np.all(np.diff(lam, axis=-1) >= 0) and np.all(np.diff(mu, axis=-1) >= 0)


def test_eight_ply_tubes_double_the_wall():
    """Eight plies double the wall t of the Ø 30 mm tubes: the clamped axial stiffness tr_d
    (members in parallel, Σ EA/L) and the mass both scale by (t₈ r₈)/(t₄ r₄), r = (D − t)/2."""
    assert len(EIGHT_PLY) == 8
    base = preset()
    four = with_construction(base, "distal", "three-tubes")
    eight = with_construction(base, "distal", eight_ply_distal())
    t4, t8 = 4 * 0.17e-3, 8 * 0.17e-3
    ratio = (t8 * (0.03 - t8)) / (t4 * (0.03 - t4))
    k4, k8 = clamped_diagonal(four, "distal"), clamped_diagonal(eight, "distal")
    assert k8["tr_d"] / k4["tr_d"] == pytest.approx(ratio, rel=1e-9)
    m = joint_masses(DesignBatch.from_designs([four, eight]))[:, 1]
    assert m[1] / m[0] == pytest.approx(ratio, rel=1e-12)
    ea = section_properties(eight.distal.members[0].section, eight.materials).ea
    assert k8["tr_d"] == pytest.approx(3 * ea / base.geometry.l3, rel=1e-9)


def test_selection_of_designs_abc():
    """(c) the largest SII, (a) the largest κ_t, (b) the member nearest the middle κ_t."""
    rows = [{"kappa_t": kt, "kappa_r": kr, "sii": s} for kt, kr, s in
            [(100.0, 9.0, 3.0), (130.0, 7.0, 2.6), (160.0, 5.0, 2.2), (120.0, 8.0, 2.9), (150.0, 6.0, 2.4)]]
    sel = select_designs(rows)
    assert (sel["a"]["index"], sel["b"]["index"], sel["c"]["index"]) == (2, 1, 0)


def test_workspace_grid_matches_the_projects_volume():
    """The grid of points behind the extents reproduces the project's Gauss–Legendre volume
    of the reference design (0.681 m³) within 2 % at a 2 cm spacing."""
    d = preset()
    p = workspace_points(d, 0.02)
    vol = workspace_volume(DesignBatch.from_designs(d).geometry)[0]
    assert p.shape[0] * 0.02**3 == pytest.approx(vol, rel=0.02)
    assert np.all(p[:, 2] > d.geometry.a1 + d.geometry.h)


def test_whole_joint_scalings_sum_to_one():
    """κ is homogeneous of degree 1 in the Π-joint springs: scaling the proximal and the
    distal joints' whole matrices (a stiffer material) has elasticities that sum to 1,
    each between 0 and 1 — unlike the diagonal entries alone (docs/thesis-items.md (e))."""
    from studies.thesis_items import joint_scaling_elasticities

    s = joint_scaling_elasticities(preset(), 5)
    np.testing.assert_allclose(s.sum(1), 1.0, atol=1e-6)
    assert np.all((s > 0) & (s < 1))
