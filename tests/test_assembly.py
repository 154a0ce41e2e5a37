"""The condensation engine against closed forms and physical identities (MODEL.md §2)."""

import numpy as np
import pytest

from model.assembly import Assembly, condense
from model.screws import JOINT_KINDS, joint_screws, transfer
from model.springs import beam_stiffness, beam_stiffness_local

L, EA, GJ, EIY, EIZ = 0.5, 2.0e7, 1.5e3, 4.0e3, 9.0e3


TIP = np.array([0.5, 0.0, 0.0])
REF = np.array([0.6, 0.1, -0.05])


def cantilever_with_tip_body(kind, passive=True, tip=TIP, ref=REF):
    """Beam clamped at the origin, its tip plate joined to a rigid body by a joint at the tip."""
    asm = Assembly()
    ground = asm.ground()
    body = asm.free_body("B", ref)
    e = np.array([0.0, 0.6, 0.8])
    e2 = np.array([1.0, 0.0, 0.0])
    s = joint_screws(kind, e, e2, pitch=0.02)
    k = beam_stiffness_local(L, EA, GJ, EIY, EIZ)
    asm.add_spring(
        k,
        asm.attach(ground, np.zeros(3)),
        asm.attach(body, tip, screws=s, passive=np.full(s.shape[-1], passive)),
    )
    return asm.condensed(body), transfer(tip, ref) @ s, k


@pytest.mark.parametrize("kind", sorted(set(JOINT_KINDS) - {"rigid"}))
def test_passive_joint_freedoms_store_no_energy(kind):
    """Through a passive joint, the body's motions along the joint screws are free: K s = 0,
    and exactly 6 − k directions keep stiffness."""
    kb, s, _ = cantilever_with_tip_body(kind)
    assert np.allclose(kb @ s, 0, atol=1e-8 * np.abs(kb).max())
    ev = np.linalg.eigvalsh(kb)
    assert np.sum(ev > 1e-10 * ev.max()) == 6 - JOINT_KINDS[kind]
    assert np.allclose(kb, kb.T)


@pytest.mark.parametrize("kind", ["R", "S", "F"])
def test_locked_joint_is_a_rigid_attachment(kind):
    kb, _, k = cantilever_with_tip_body(kind, passive=False)
    tip, ref = np.array([0.5, 0, 0]), np.array([0.6, 0.1, -0.05])
    w = transfer(ref, tip)
    assert np.allclose(kb, w.T @ k[6:, 6:] @ w, rtol=1e-12, atol=1e-9)


def test_condensing_a_rigid_body_between_two_beams_gives_the_long_beam():
    """Two collinear half-beams joined by a rigid body (condensed) = one beam (EB is exact)."""
    d, z = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    half = beam_stiffness(L / 2, EA, GJ, EIY, EIZ, d, z)
    asm = Assembly()
    ground = asm.ground()
    mid = asm.free_body("mid", np.array([L / 2, 0, 0]))
    tip = asm.free_body("tip", np.array([L, 0, 0]))
    asm.add_spring(half, asm.attach(ground, np.zeros(3)), asm.attach(mid))
    asm.add_spring(half, asm.attach(mid), asm.attach(tip))
    whole = beam_stiffness(L, EA, GJ, EIY, EIZ, d, z)[6:, 6:]
    assert np.allclose(asm.condensed(tip), whole, rtol=1e-10, atol=1e-6)


def test_parallel_springs_add_and_rigid_motion_stores_no_energy():
    rng = np.random.default_rng(3)
    a, b = rng.standard_normal((2, 3))
    d = (b - a) / np.linalg.norm(b - a)
    z = np.cross(d, [0, 0, 1.0])
    z /= np.linalg.norm(z)
    k = beam_stiffness(np.linalg.norm(b - a), EA, GJ, EIY, EIZ, d, z)
    asm = Assembly()
    b1 = asm.free_body("b1", a)
    b2 = asm.free_body("b2", b + 0.1)
    asm.add_spring(k, asm.attach(b1, a), asm.attach(b2, b))
    asm.add_spring(2 * k, asm.attach(b1, a), asm.attach(b2, b))
    h = asm.hessian()
    u1 = rng.standard_normal(6)
    rigid = np.concatenate([u1, transfer(a, b + 0.1) @ u1])
    assert np.allclose(h @ rigid, 0, atol=1e-8 * np.abs(h).max())
    w2 = transfer(b + 0.1, b)
    expect = np.block([[3 * k[:6, :6], 3 * k[:6, 6:] @ w2], [w2.T @ (3 * k[6:, :6]), w2.T @ (3 * k[6:, 6:]) @ w2]])
    assert np.allclose(h, expect, rtol=1e-12, atol=1e-6)


def test_jointed_body_follows_its_parent_plus_the_joint():
    """A body hinged to the tip body: its motion about the hinge is free, the rest is the tip's."""
    asm = Assembly()
    ground = asm.ground()
    tip = asm.free_body("tip", np.array([L, 0, 0]))
    axis_pt = np.array([L, 0.1, 0])
    s = transfer(axis_pt, np.array([L, 0.2, 0.1])) @ joint_screws("R", [0, 0, 1.0])
    child = asm.jointed_body("child", tip, np.array([L, 0.2, 0.1]), s)
    k = beam_stiffness(L, EA, GJ, EIY, EIZ, [1.0, 0, 0], [0, 0, 1.0])
    asm.add_spring(k, asm.attach(ground, np.zeros(3)), asm.attach(tip))
    h = asm.hessian()
    assert h.shape == (7, 7)
    # the hinge coordinate carries no stiffness: no spring is attached to the child
    assert np.allclose(h[6], 0)
    asm.add_spring(k[6:, 6:], asm.attach(child), asm.attach(ground))  # a 6×6 grounded spring on the child
    h2 = asm.hessian()
    assert h2[6, 6] > 0


def test_batched_engine_equals_one_by_one_and_locks_per_item():
    rng = np.random.default_rng(5)
    lengths = rng.uniform(0.3, 0.8, 4)
    passive = np.array([True, False, True, False])
    k = beam_stiffness_local(lengths, EA, GJ, EIY, EIZ)
    hinge = joint_screws("R", [0, 0, 1.0])

    def build(kk, pas):
        asm = Assembly()
        g = asm.ground()
        b = asm.free_body("b", np.zeros(3))
        asm.add_spring(kk, asm.attach(g, np.zeros(3)), asm.attach(b, screws=hinge, passive=pas))
        return asm.condensed(b)

    batch = build(k, passive[:, None])
    for i in range(4):
        assert np.allclose(batch[i], build(k[i], passive[i : i + 1]), rtol=1e-12, atol=1e-9)


def test_singular_condensation_is_reported_as_nan():
    h = np.stack([np.diag([1.0, 2.0, 3.0]), np.diag([1.0, 0.0, 3.0])])
    out = condense(h, np.array([0]))
    assert np.allclose(out[0], 1.0) and np.all(np.isnan(out[1]))


def test_vectorized_spd_solve_matches_lapack_and_flags_singular():
    from model.assembly import _solve_spd

    rng = np.random.default_rng(1)
    a = rng.standard_normal((200, 9, 9))
    a = a @ np.swapaxes(a, -1, -2) + 0.1 * np.eye(9)
    a *= rng.uniform(1, 1e8, (200, 1, 1))
    b = rng.standard_normal((200, 9, 4))
    a[3] = 0.0
    x, bad = _solve_spd(a, b)
    assert bad[3] and bad.sum() == 1
    ok = ~bad
    assert np.allclose(x[ok], np.linalg.solve(a[ok], b[ok]), rtol=1e-8, atol=0)


def test_large_batch_condensation_equals_one_by_one():
    rng = np.random.default_rng(2)
    h = rng.standard_normal((100, 10, 10))
    h = h @ np.swapaxes(h, -1, -2) + np.eye(10)
    keep = np.array([0, 4, 7])
    big = condense(h, keep)
    for i in (0, 57, 99):
        assert np.allclose(big[i], condense(h[i], keep), rtol=1e-10)
