"""Screw algebra and the beam 12×12 against closed forms, identities and OpenSees."""

import numpy as np
import pytest
from fe_frame import Frame

from model.screws import (
    JOINT_KINDS,
    cpm,
    joint_screws,
    rotate_screw,
    rotate_stiffness,
    transfer,
    transfer_stiffness,
)
from model.springs import beam_stiffness, beam_stiffness_local, check_spring, member_frame

rng = np.random.default_rng(7)


def random_rotation(n=None):
    a = rng.standard_normal(((n,) if n else ()) + (3, 3))
    q, r = np.linalg.qr(a)
    q = q * np.sign(np.diagonal(r, axis1=-2, axis2=-1))[..., None, :]
    return q * np.sign(np.linalg.det(q))[..., None, None]


def test_cpm_is_cross_product():
    r, v = rng.standard_normal((2, 5, 3))
    assert np.allclose(cpm(r) @ v[..., None], np.cross(r, v)[..., None])


def test_transfer_moves_point_displacement_and_composes():
    a, b, c = rng.standard_normal((3, 3))
    u = rng.standard_normal(6)
    ub = transfer(a, b) @ u
    assert np.allclose(ub[:3], u[:3])
    assert np.allclose(ub[3:], u[3:] + np.cross(u[:3], b - a))  # δ_B = δ_A + θ × (r_B − r_A)
    assert np.allclose(transfer(b, c) @ transfer(a, b), transfer(a, c))


def test_power_is_invariant_under_transfer():
    a, b = rng.standard_normal((2, 3))
    kb = rng.standard_normal((6, 6))
    kb = kb @ kb.T
    ua = rng.standard_normal(6)
    ub = transfer(a, b) @ ua
    # energy is the same whichever point the SAD is referred to
    assert np.isclose(ua @ transfer_stiffness(kb, a, b) @ ua, ub @ kb @ ub)


def test_rotation_of_screws_and_stiffness():
    rot = random_rotation()
    k = rng.standard_normal((12, 12))
    k = k + k.T
    u = rng.standard_normal(12)
    k0 = rotate_stiffness(rot, k)
    u0 = np.concatenate([rotate_screw(rot, u[:6]), rotate_screw(rot, u[6:])])
    assert np.isclose(u0 @ k0 @ u0, u @ k @ u)
    assert np.allclose(np.linalg.eigvalsh(k0), np.linalg.eigvalsh(k))


@pytest.mark.parametrize("kind", sorted(JOINT_KINDS))
def test_joint_screws_table_3_1(kind):
    e = np.array([0.0, 0.0, 1.0])
    e2 = np.array([1.0, 0.0, 0.0])
    s = joint_screws(kind, e, e2, pitch=0.01)
    assert s.shape == (6, JOINT_KINDS[kind])
    expected = {
        "rigid": np.zeros((6, 0)),
        "R": np.array([[0, 0, 1, 0, 0, 0]]).T,
        "P": np.array([[0, 0, 0, 0, 0, 1]]).T,
        "H": np.array([[0, 0, 1, 0, 0, 0.01]]).T,
        "C": np.array([[0, 0, 1, 0, 0, 0], [0, 0, 0, 0, 0, 1]]).T,
        "U": np.array([[0, 0, 1, 0, 0, 0], [1, 0, 0, 0, 0, 0]]).T,
        "S": np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0]]).T,
        "F": np.array([[0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 1, 0, 0, 0]]).T,
    }[kind]
    assert np.allclose(s, expected)


def test_unknown_joint_kind_is_rejected():
    with pytest.raises(ValueError, match="unknown joint kind"):
        joint_screws("Q", [0, 0, 1])


# ---- the beam ---------------------------------------------------------------------

L, EA, GJ, EIY, EIZ = 0.7, 3.1e7, 2.3e3, 5.0e3, 1.7e4


def test_beam_matches_cantilever_closed_form():
    """Clamped at i, the tip compliance is the textbook one (L/EA, L/GJ, L³/3EI, L²/2EI, L/EI)."""
    k = beam_stiffness_local(L, EA, GJ, EIY, EIZ)
    c = np.linalg.inv(k[6:, 6:])  # end j, [θ; δ]
    assert np.isclose(c[3, 3], L / EA, rtol=1e-10, atol=0)
    assert np.isclose(c[0, 0], L / GJ, rtol=1e-10, atol=0)
    assert np.isclose(c[4, 4], L**3 / (3 * EIZ), rtol=1e-10, atol=0)  # δy under Fy bends about z
    assert np.isclose(c[5, 5], L**3 / (3 * EIY), rtol=1e-10, atol=0)
    assert np.isclose(c[2, 2], L / EIZ, rtol=1e-10, atol=0)
    assert np.isclose(c[1, 1], L / EIY, rtol=1e-10, atol=0)
    assert np.isclose(c[2, 4], L**2 / (2 * EIZ), rtol=1e-10, atol=0)  # θz under Fy
    assert np.isclose(c[1, 5], -(L**2) / (2 * EIY), rtol=1e-10, atol=0)  # θy under Fz


def test_beam_has_exactly_six_rigid_modes():
    k = beam_stiffness_local(L, EA, GJ, EIY, EIZ)
    ends = np.array([[0, 0, 0], [L, 0, 0]])
    w = transfer(ends[0], ends[1])
    rigid = np.concatenate([np.eye(6), w], axis=0)  # u_j = W u_i for a rigid motion
    assert np.allclose(k @ rigid, 0, atol=1e-9 * np.abs(k).max())
    ev = np.linalg.eigvalsh(k)
    assert np.sum(np.abs(ev) < 1e-9 * ev.max()) == 6


def test_beam_in_f0_matches_opensees():
    """A skew member in F0 against an OpenSees elasticBeamColumn: K_jj and K_ii ≤ 1e-9."""
    xi = np.array([0.1, -0.2, 0.3])
    xj = np.array([0.5, 0.2, 0.9])
    d = (xj - xi) / np.linalg.norm(xj - xi)
    z = np.cross(d, [0.3, 1.0, 0.2])
    z /= np.linalg.norm(z)
    length = np.linalg.norm(xj - xi)
    k = beam_stiffness(length, EA, GJ, EIY, EIZ, d, z)
    for clamp, free, block in ((0, 1, slice(6, 12)), (1, 0, slice(0, 6))):
        fr = Frame()
        i = fr.node(xi)
        j = fr.node(xj)
        fr.beam(i, j, EA, GJ, EIY, EIZ, z)
        fr.fix((i, j)[clamp])
        k_fe = fr.stiffness_at((i, j)[free])
        rel = np.abs(k[block, block] - k_fe).max() / np.abs(k_fe).max()
        assert rel <= 1e-9, rel


def test_member_frame_is_right_handed():
    r = member_frame([1.0, 0, 0], [0, 0, 1.0])
    assert np.allclose(r, np.eye(3))


def test_check_spring_accepts_symmetric_and_rejects_bad():
    k = beam_stiffness_local(L, EA, GJ, EIY, EIZ)
    assert np.allclose(check_spring(k), k)
    bad = k.copy()
    bad[0, 1] += 1.0
    with pytest.raises(ValueError, match="not symmetric"):
        check_spring(bad)
    with pytest.raises(ValueError, match="12×12"):
        check_spring(np.eye(6))
    with pytest.raises(ValueError, match="non-finite"):
        check_spring(np.full((12, 12), np.nan))
