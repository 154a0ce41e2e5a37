"""Laminates against composipy and a hand calculation; sections against exact isotropic
formulas; a laminate-tube Π-joint against OpenSees; masses by hand."""

import numpy as np
import pytest
from composipy import LaminateProperty, OrthotropicMaterial
from fe_frame import Frame, scaled_error
from fe_models import add_pi_joint
from pydantic import ValidationError

from model import DesignBatch, SMGDesign, describe_validation_error, preset
from model.members.laminate import PlyArrays, abd, laminate, ply_q, rotated_q
from model.members.pi_joint import pi_joint_stiffness
from model.members.properties import section_properties
from model.members.sections import laminate_box_section, laminate_tube_section, rect_tube_section
from model.smg.constructions import joint_masses, moving_mass, with_construction
from model.springs import beam_stiffness_local, free_free_from_clamped

LTM25 = PlyArrays(*map(np.asarray, (130e9, 10e9, 2.14e9, 0.3, 1547.0, 0.00017)))
LAYUPS = [
    [0, 90, 90, 0],  # symmetric cross-ply
    [0, 90, 0],
    [30, -30, -30, 30],  # angle-ply, symmetric
    [45, -45],  # angle-ply, unsymmetric
    [0, 45, -45, 90],  # quasi-isotropic, unsymmetric
    [15, 0, 90, -60, 45],  # unsymmetric and unbalanced
    [0],
]


@pytest.mark.parametrize("layup", LAYUPS, ids=lambda x: "/".join(map(str, x)))
def test_abd_against_composipy(layup):
    ref = LaminateProperty(layup, OrthotropicMaterial(130e9, 10e9, 0.3, 2.14e9, 0.00017)).ABD
    a, b, d = abd(np.array(layup, dtype=float), LTM25)
    mine = np.block([[a, b], [b, d]])
    scale = np.abs(ref).max()
    for blk in ((slice(0, 3), slice(0, 3)), (slice(0, 3), slice(3, 6)), (slice(3, 6), slice(3, 6))):
        s = max(np.abs(ref[blk]).max(), 1e-30 * scale)
        assert np.abs(mine[blk] - ref[blk]).max() <= 1e-10 * s + 1e-14 * scale


def test_cross_ply_by_hand():
    """[0/90], plies t: A = (Q0 + Q90) t, B = (t²/2)(Q90 − Q0), D = (t³/3)(Q0 + Q90)."""
    t = 0.00017
    e1, e2, g, nu = 130e9, 10e9, 2.14e9, 0.3
    nu21 = nu * e2 / e1
    q0 = np.array([[e1, nu * e2, 0], [nu * e2, e2, 0], [0, 0, g * (1 - nu * nu21)]]) / (1 - nu * nu21)
    q90 = q0[[1, 0, 2]][:, [1, 0, 2]]
    a, b, d = abd(np.array([0.0, 90.0]), LTM25)
    for got, want in ((a, (q0 + q90) * t), (b, t**2 / 2 * (q90 - q0)), (d, t**3 / 3 * (q0 + q90))):
        assert np.allclose(got, want, rtol=1e-12, atol=1e-14 * np.abs(want).max())


def test_rotation_identities():
    q = ply_q(LTM25)
    assert np.allclose(rotated_q(q, 0.0), q)
    assert np.allclose(rotated_q(q, 180.0), q, atol=1e-3)
    q90 = rotated_q(q, 90.0)
    assert np.isclose(q90[0, 0], q[1, 1]) and np.isclose(q90[1, 1], q[0, 0])
    # invariants of a rotated stiffness: U1-type trace combinations are angle-independent
    for th in (17.0, 45.0, -63.0):
        qb = rotated_q(q, th)
        assert np.isclose(qb[0, 0] + qb[1, 1] + 2 * qb[0, 1], q[0, 0] + q[1, 1] + 2 * q[0, 1])
        assert np.isclose(qb[2, 2] - qb[0, 1], q[2, 2] - q[0, 1])


def test_flags_and_batched_masks():
    lam = laminate(np.array([[0, 90, 90, 0], [45, -45, 0, 0], [30, 0, 0, 0]], dtype=float), LTM25,
                   active=np.array([[1, 1, 1, 1], [1, 1, 0, 0], [1, 0, 0, 0]], dtype=bool))
    assert lam.symmetric.tolist() == [True, False, True]
    assert lam.balanced.tolist() == [True, True, False]
    one = laminate(np.array([45.0, -45.0]), LTM25)
    assert np.allclose(lam.A[1], one.A) and np.allclose(lam.B[1], one.B) and np.allclose(lam.D[1], one.D)
    assert np.isclose(lam.thickness[1], 2 * 0.00017) and np.isclose(lam.mass_per_area[1], 1547 * 2 * 0.00017)


# ---- sections ----------------------------------------------------------------------

E, G, NU = 69e9, 26e9, 69e9 / (2 * 26e9) - 1
ISO_PLY = PlyArrays(*map(np.asarray, (E, E, G, NU, 2700.0, 0.0005)))


def test_isotropic_laminate_has_the_isotropic_moduli():
    lam = laminate(np.zeros(4), ISO_PLY)
    assert np.isclose(lam.Ex, E, rtol=1e-12) and np.isclose(lam.Ey, E) and np.isclose(lam.Gxy, G, rtol=1e-12)
    assert np.isclose(lam.nuxy, NU)
    assert np.allclose(laminate(np.array([0.0, 37.0, -70.0, 90.0]), ISO_PLY).A, lam.A)  # no preferred direction


def test_laminate_tube_of_an_isotropic_material_is_the_thin_walled_tube():
    """EA exact; EI and GJ within the documented thin-wall error against the thick tube."""
    lam = laminate(np.zeros(4), ISO_PLY)
    d = 0.05
    t = float(lam.thickness)
    sp = laminate_tube_section(d, lam.thickness, lam.Ex, lam.Gxy, lam.mass_per_area)
    ro, ri = d / 2, d / 2 - t
    area = np.pi * (ro**2 - ri**2)
    inertia = np.pi / 4 * (ro**4 - ri**4)
    r = (d - t) / 2
    assert np.isclose(sp.ea, E * area, rtol=1e-12)  # exact: 2πrt = π(ro² − ri²)
    assert np.isclose(sp.mass_per_length, 2700 * area, rtol=1e-12)
    thin = 1 / (1 + t**2 / (4 * r**2))  # documented factor
    assert np.isclose(sp.ei_n, E * inertia * thin, rtol=1e-12)
    assert np.isclose(sp.gj, G * 2 * inertia * thin, rtol=1e-12)
    assert abs(sp.ei_n / (E * inertia) - 1) < (t / r) ** 2


def test_laminate_box_of_an_isotropic_material_is_the_thin_walled_rect_tube():
    lam = laminate(np.zeros(6), ISO_PLY)
    b, h = 0.06, 0.03
    t = float(lam.thickness)
    box = laminate_box_section(b, h, lam.thickness, lam.Ex, lam.Gxy, lam.mass_per_area)
    exact = rect_tube_section(b, h, t, E, G, 2700.0)
    assert np.isclose(box.ea, exact.ea, rtol=1e-12)  # 2(b'+h')t = bh − (b−2t)(h−2t)
    assert np.isclose(box.mass_per_length, exact.mass_per_length, rtol=1e-12)
    assert np.isclose(box.gj, exact.gj, rtol=1e-12)  # both Bredt on the mid-line
    for thin, thick, side in ((box.ei_n, exact.ei_n, h), (box.ei_p, exact.ei_p, b)):
        assert 0 < 1 - thin / thick < 2 * (t / (side - t)) ** 2


def test_matrix_section_from_a_clamped_6x6_is_the_member():
    """A member's 12×12 follows from its tip stiffness with the other end clamped."""
    k = beam_stiffness_local(0.3, 3e7, 2e3, 5e3, 9e3)
    assert np.allclose(free_free_from_clamped(k[6:, 6:], np.zeros(3), np.array([0.3, 0, 0])), k, rtol=1e-12,
                       atol=1e-6)


def _with_distal(section, offset=0.0):
    d = preset().to_interchange()
    for m in d["distal"]["members"]:
        m["section"] = section
    return d


def test_matrix_section_in_a_design_equals_the_beam_it_came_from():
    from model import evaluate_stiffness

    design = preset()
    k6 = beam_stiffness_local(0.3, *[float(v) for v in _round_props()])[6:, 6:]
    data = _with_distal({"kind": "matrix", "stiffness": k6.tolist(), "length": 0.3, "mass_per_length": 0.3054})
    with_matrix = SMGDesign.model_validate(data)
    a = evaluate_stiffness(design, cycle=3)
    b = evaluate_stiffness(with_matrix, cycle=3)
    assert np.allclose(a.K, b.K, rtol=1e-9, atol=1e-9 * np.abs(a.K).max())


def _round_props():
    sp = section_properties(preset().distal.members[0].section, preset().materials)
    return sp.ea, sp.gj, sp.ei_p, sp.ei_n


@pytest.mark.parametrize(
    "section,field,msg",
    [
        ({"kind": "laminate_tube", "diameter": 0.03, "layup": [], "material": "ltm25"}, "layup", "at least 1"),
        ({"kind": "laminate_tube", "diameter": 0.03, "layup": [0, 95], "material": "ltm25"}, "layup.1",
         "less than or equal to 90"),
        ({"kind": "laminate_tube", "diameter": 0.001, "layup": [0, 90, 90, 0], "material": "ltm25"}, "layup",
         "must be less than half"),
        ({"kind": "laminate_box", "width_n": 0.06, "depth_p": 0.03, "layup": [0], "material": "carbon"},
         "material", "unknown material 'carbon'"),
        ({"kind": "laminate_box", "width_n": 0.06, "depth_p": 0.03, "layup": [0], "material": "al6061"},
         "material", "needs an 'ply' material"),
        ({"kind": "matrix", "stiffness": [[1.0, 2.0], [2.0, 1.0]], "length": 0.3}, "", "6×6 or 12×12"),
        ({"kind": "matrix", "stiffness": np.eye(6).tolist(), "length": 0.31}, "length", "geometry.l3 is 0.3"),
    ],
)
def test_bad_sections_name_the_field(section, field, msg):
    with pytest.raises(ValidationError) as e:
        SMGDesign.model_validate(_with_distal(section))
    text = describe_validation_error(e.value)
    assert f"distal.members.0.section{'.' + field if field else ''}" in text and msg in text, text


def test_laminate_tube_pi_joint_against_opensees():
    """A Π-joint of laminate tubes against an FE frame with the same EA, EI, GJ: ≤ 1e-6."""
    design = with_construction(preset(), "distal", "three-tubes")
    batch = DesignBatch.from_designs(design)
    spec = design.to_interchange()["distal"]
    props = [
        (p.ea, p.gj, p.ei_n, p.ei_p)
        for p in (section_properties(m.section, design.materials) for m in design.distal.members)
    ]
    rng = np.random.default_rng(3)
    rot, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    d, p = rot[:, 0], rot[:, 1]
    n = np.cross(d, p)
    sig = np.radians(11.0)
    q = -np.sin(sig) * d + np.cos(sig) * p
    c1 = np.array([0.1, 0.2, 0.3])
    c2 = c1 + design.geometry.l3 * d
    k, _ = pi_joint_stiffness(batch.members[1].take(0), c1, c2, n, q)
    k0 = np.array([10.0, 10.0, 10.0, 1e4, 1e4, 1e4])
    fr = Frame()
    master, ground = fr.node(c2), fr.node(c2)
    fr.fix(ground)
    fr.springs(ground, master, {1: k0[3], 2: k0[4], 3: k0[5], 4: k0[0], 5: k0[1], 6: k0[2]})
    add_pi_joint(fr, spec, design.to_interchange()["materials"], c1, c2, n, q, None, master, props=props)
    err = scaled_error(k[6:, 6:] + np.diag(k0), fr.stiffness_at(master))
    assert err <= 1e-6, err


def test_masses_by_hand():
    """The reference's Π-joints and the robot's moving mass, computed by hand."""
    d = preset()
    m = joint_masses(DesignBatch.from_designs(d))[0]
    rho, l2, l3 = 2700.0, 0.6329, 0.3
    frame = 0.06 * 0.03 - 0.054 * 0.024  # m² of one rectangular tube
    bar = np.pi * 0.012**2 / 4
    assert np.isclose(m[0], 2 * rho * frame * l2, rtol=1e-12)
    assert np.isclose(m[1], 4 * rho * bar * l3, rtol=1e-12)
    mm = moving_mass(d)
    assert np.isclose(mm["rigid_bodies"], 2 * (2.0 + 1.0 + 0.3) + 1.0)
    assert np.isclose(mm["total"], 2 * (m[0] + m[1]) + 7.6)
    tubes = with_construction(d, "distal", "three-tubes")
    wall = 4 * 0.00017
    by_hand = 3 * 1547 * np.pi * (0.03 - wall) * wall * l3  # 2πr t with r = (D − t)/2
    assert np.isclose(joint_masses(DesignBatch.from_designs(tubes))[0, 1], by_hand, rtol=1e-12)
