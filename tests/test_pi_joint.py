"""The Π-joint against the closed form, its mechanism count, and an OpenSees frame model."""

import numpy as np
import pytest
from fe_frame import Frame, scaled_error
from fe_models import add_pi_joint

from model import preset
from model.members.pi_joint import (
    PiJointMembers,
    articulated_members,
    member_stiffness_local,
    pi_joint_direct,
    pi_joint_fourier,
    pi_joint_from_fourier,
    pi_joint_local,
    pi_joint_stiffness,
)
from model.screws import transfer
from model.smg.batch import joint_members

EA, GJ, EIN, EIP, L, S = 3.0e7, 2.0e3, 9.0e3, 4.0e3, 0.4, 0.1


def two_member_joint(locked="none"):
    passive = {"none": (True, True), "body1": (False, True), "body2": (True, False), "all": (False, False)}[locked]
    k = member_stiffness_local(L, EA, GJ, EIN, EIP)
    return PiJointMembers(
        k_local=np.stack([k, k]),
        line=np.array([1.0, -1.0]),
        offset=np.zeros(2),
        active=np.array([True, True]),
        spacing=np.array(S),
        length=np.array(L),
        passive=np.array(passive),
    )


def test_rectangular_joint_matches_closed_form():
    """VALIDATION-NOTES: two identical members, all hinges free, body 1 fixed, at body 2's centre.
    Joint frame x = d, y = p (= q here), z = n; order [θx θy θz δx δy δz]."""
    m = two_member_joint("none")
    k22 = pi_joint_local(articulated_members(m), m, np.array([0.0, 1.0, 0.0]))[6:, 6:]
    ei_y = EIP  # bending about local y (= p), out of the parallelogram's plane
    expect = np.zeros((6, 6))
    expect[3, 3] = 2 * EA / L
    expect[5, 5] = 24 * ei_y / L**3
    expect[1, 1] = 8 * ei_y / L
    expect[1, 5] = expect[5, 1] = 12 * ei_y / L**2
    expect[2, 2] = EA * S**2 / (2 * L)
    expect[0, 0] = 2 * GJ / L + 24 * ei_y * (S / 2) ** 2 / L**3
    rest = [0, 1, 2, 3, 5]  # all but the mechanism δy, checked below
    diag = np.diag(expect)[rest]
    assert np.max(np.abs(k22 - expect)[np.ix_(rest, rest)] / np.sqrt(np.outer(diag, diag))) < 1e-12
    assert abs(k22[4, 4]) < 1e-9 * EA / L  # k_yy = 0: the mechanism


def zero_modes(k):
    ev = np.linalg.eigvalsh(k)
    return int(np.sum(np.abs(ev) < 1e-9 * np.abs(ev).max()))


@pytest.mark.parametrize("shear_deg", [0.0, 12.0, -35.0])
def test_mechanism_count(shear_deg):
    """All hinges passive: six rigid modes plus the circular translation; body 1 locked: six."""
    sig = np.radians(shear_deg)
    q = np.array([-np.sin(sig), np.cos(sig), 0.0])
    for locked, expected in (("none", 7), ("body1", 6), ("body2", 6), ("all", 6)):
        m = two_member_joint(locked)
        assert zero_modes(pi_joint_local(articulated_members(m), m, q)) == expected, locked


def test_circular_translation_is_the_mechanism():
    """With all hinges passive, body 2 translating along p (members turning about n) is free."""
    sig = np.radians(20.0)
    q = np.array([-np.sin(sig), np.cos(sig), 0.0])
    m = two_member_joint("none")
    k = pi_joint_local(articulated_members(m), m, q)
    u = np.zeros(12)
    u[10] = 1.0  # δ_y of body 2 at c2: along p, normal to the members
    assert abs(u @ k @ u) < 1e-9 * EA / L


def test_two_level_build_equals_direct_condensation():
    """Members articulated first then assembled == everything condensed at once (3.32)."""
    d = preset()
    for joint in ("proximal", "distal"):
        m, _ = joint_members([d], joint)
        m = m.take(0)
        for sig in (0.0, 0.3, -0.6):
            q = np.array([-np.sin(sig), np.cos(sig), 0.0])
            a = pi_joint_local(articulated_members(m), m, q)
            b = pi_joint_direct(m, q)
            assert np.allclose(a, b, rtol=1e-10, atol=1e-7 * np.abs(a).max())


def test_fourier_interpolation_is_exact():
    """The Π-joint is a degree-2 trigonometric polynomial of the short-side angle."""
    d = preset()
    rng = np.random.default_rng(9)
    for joint in ("proximal", "distal"):
        m, _ = joint_members([d], joint)
        m = m.take(0)
        kart = articulated_members(m)
        coef = pi_joint_fourier(kart, m)
        for psi in rng.uniform(-np.pi, np.pi, 6):
            q = np.array([np.cos(psi), np.sin(psi), 0.0])
            direct = pi_joint_local(kart, m, q)
            assert np.allclose(pi_joint_from_fourier(coef, psi), direct, rtol=1e-10, atol=1e-9 * np.abs(direct).max())


def joint_in_f0(shear_deg, rng_seed=0):
    rng = np.random.default_rng(rng_seed)
    a = rng.standard_normal((3, 3))
    rot, _ = np.linalg.qr(a)
    d, p, n = rot[:, 0], rot[:, 1], np.cross(rot[:, 0], rot[:, 1])
    sig = np.radians(shear_deg)
    q = -np.sin(sig) * d + np.cos(sig) * p
    c1 = rng.standard_normal(3)
    return c1, d, n, q


@pytest.mark.parametrize("joint,locked", [("distal", "none"), ("proximal", "body1"), ("distal", "body1")])
@pytest.mark.parametrize("shear_deg", [0.0, 17.0])
def test_pi_joint_against_opensees(joint, locked, shear_deg):
    """K22 (body 1 clamped) and K11 (body 2 clamped) against an FE frame with end releases: ≤ 1e-6.
    The mechanism of an all-passive joint is held in both models by the same soft springs."""
    design = preset().to_interchange()
    spec = dict(design[joint], locked_hinges=locked)
    mats = design["materials"]
    length = design["geometry"]["l2" if joint == "proximal" else "l3"]
    c1, d, n, q = joint_in_f0(shear_deg)
    c2 = c1 + length * d
    from model.smg.design import SMGDesign

    dd = SMGDesign.model_validate(dict(design, **{joint: spec}))
    members, _ = joint_members([dd], joint)
    k, flat = pi_joint_stiffness(members.take(0), c1, c2, n, q)
    assert not flat
    k0 = np.array([10.0, 10.0, 10.0, 1e4, 1e4, 1e4])  # [θ; δ] soft grounding springs
    for clamp, block in ((1, slice(6, 12)), (2, slice(0, 6))):
        fr = Frame()
        centre = c2 if clamp == 1 else c1
        master = fr.node(centre)
        ground = fr.node(centre)
        fr.fix(ground)
        fr.springs(ground, master, {1: k0[3], 2: k0[4], 3: k0[5], 4: k0[0], 5: k0[1], 6: k0[2]})
        if clamp == 1:
            add_pi_joint(fr, spec, mats, c1, c2, n, q, None, master)
        else:
            add_pi_joint(fr, spec, mats, c1, c2, n, q, master, None)
        k_fe = fr.stiffness_at(master)
        err = scaled_error(k[block, block] + np.diag(k0), k_fe)
        assert err <= 1e-6, err


def test_reference_points_and_frame_invariance():
    """Referring to other points transfers with W; rotating the whole joint rotates K."""
    design = preset()
    members, _ = joint_members([design], "distal")
    m = members.take(0)
    c1, d, n, q = joint_in_f0(10.0, rng_seed=1)
    c2 = c1 + m.length * d
    k, _ = pi_joint_stiffness(m, c1, c2, n, q)
    rng = np.random.default_rng(2)
    rot, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    rot *= np.linalg.det(rot)
    kr, _ = pi_joint_stiffness(m, rot @ c1, rot @ c2, rot @ n, rot @ q)
    big = np.kron(np.eye(4), rot)
    assert np.allclose(kr, big @ k @ big.T, rtol=1e-9, atol=1e-7 * np.abs(k).max())
    # energy of an arbitrary SAD pair is the same whatever reference points are used
    a, b = rng.standard_normal((2, 3))
    u = rng.standard_normal(12)
    w = np.zeros((12, 12))
    w[:6, :6] = transfer(a, c1)
    w[6:, 6:] = transfer(b, c2)
    ua = np.linalg.solve(w, u)
    assert np.isclose(ua @ (w.T @ k @ w) @ ua, u @ k @ u)
    # referred to other points by the API: the same energy for the same motion
    kab, _ = pi_joint_stiffness(m, c1, c2, n, q, ref1=a, ref2=b)
    assert np.allclose(kab, w.T @ k @ w, rtol=1e-9, atol=1e-9 * np.abs(k).max())
    # a rigid motion of both bodies together stores no energy whatever the points
    u1 = rng.standard_normal(6)
    rigid = np.concatenate([u1, transfer(a, b) @ u1])
    assert abs(rigid @ kab @ rigid) < 1e-9 * np.abs(kab).max()


def test_flattened_joint_is_reported_not_computed():
    design = preset()
    members, _ = joint_members([design], "distal")
    m = members.take(0)
    c1, d, n, _ = joint_in_f0(0.0)
    k, flat = pi_joint_stiffness(m, c1, c1 + m.length * d, n, d)  # q ∥ d
    assert flat and np.all(np.isnan(k))


def test_bad_joint_geometry_is_rejected():
    design = preset()
    members, _ = joint_members([design], "distal")
    m = members.take(0)
    c1, d, n, q = joint_in_f0(0.0)
    with pytest.raises(ValueError, match="length"):
        pi_joint_stiffness(m, c1, c1 + 2 * m.length * d, n, q)
    with pytest.raises(ValueError, match="normal"):
        pi_joint_stiffness(m, c1, c1 + m.length * d, d, q)
