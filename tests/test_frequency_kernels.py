"""The compiled natural frequencies (model.kernels.modal) against the NumPy reference
(``SMG_KERNELS=numpy``): the n lowest of ``K v = ω² M v`` (4.12) for the Delta and the SMG equal the
first n of the reference's full spectrum (1e-9 relative), with the same ok masks and reasons, on
random designs and poses (compliant actuators, tool offsets, bodies' COM offsets, composite Π-joint
constructions), with lumped and with massless members, at unreachable poses; and the eigensolver
alone against NumPy's (a semidefinite M: massless directions at +inf)."""

import copy

import numpy as np
import pytest
from kernel_compare import both_paths

from model import DesignBatch, cycle_poses, evaluate_stiffness, preset
from model.delta import DeltaDesign, delta_frequencies, delta_preset
from model.delta.analysis import as_delta_batch, delta_cycle_poses
from model.inertia import rigid_body_inertia, squared_frequencies
from model.kernels import modal
from model.smg.constructions import with_construction
from model.smg.design import SMGDesign
from model.smg.dynamics import natural_frequencies

TOL = 1e-9


def _relative(a, b):
    """max |a − b| / |b| over b's finite entries; NaN and +inf must coincide."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    assert np.array_equal(np.isinf(a), np.isinf(b))
    fin = np.isfinite(b)
    return float(np.max(np.abs(a[fin] - b[fin]) / np.abs(b[fin]), initial=0.0))


def _same(fast, full, n):
    """fast (the n lowest) against the first n of the reference's full spectrum."""
    assert fast.frequencies_hz.shape == full.frequencies_hz.shape[:-1] + (n,)
    assert np.array_equal(fast.ok, full.ok)
    assert fast.reason.tolist() == full.reason.tolist()
    assert np.array_equal(fast.poses, full.poses)
    assert _relative(fast.frequencies_hz, full.frequencies_hz[..., :n]) < TOL


def _delta_designs(n, rng):
    base = delta_preset().to_interchange()
    out = []
    for i in range(n):
        d = copy.deepcopy(base)
        d["name"] = f"delta#{i}"
        d["geometry"]["upper_arm"] = float(rng.uniform(0.3, 0.4))
        d["geometry"]["forearm"] = float(rng.uniform(0.75, 0.9))
        d["forearm"]["section"]["diameter"] = float(rng.uniform(0.014, 0.026))
        d["geometry"]["tool_offset"] = float(rng.uniform(0.0, 0.08))
        d["bodies"]["platform"]["com"] = [float(x) for x in rng.uniform(-0.03, 0.03, 3)]
        d["bodies"]["elbow"]["com"] = [float(x) for x in rng.uniform(-0.02, 0.02, 3)]
        d["bodies"]["elbow"]["mass"] = float(rng.uniform(0.05, 0.4))
        d["bodies"]["platform"]["inertia_diag"] = [float(x) for x in rng.uniform(1e-3, 5e-3, 3)]
        if i % 3 == 0:
            d["actuator"]["stiffness"] = float(rng.uniform(5e3, 5e5))  # compliant drives
        out.append(DeltaDesign.model_validate(d))
    return out


@pytest.mark.parametrize("lumped", [False, True])
def test_delta_random_designs_poses_and_compliant_actuators(monkeypatch, lumped):
    """Random Delta designs (a third with compliant actuators, tool and COM offsets) at random poses
    (some out of reach), per design and shared; the preset along its cycle and at its reference pose."""
    rng = np.random.default_rng(11)
    batch = as_delta_batch(_delta_designs(24, rng))
    poses = batch.reference_pose[:, None, :] + rng.normal(0, 0.12, (24, 6, 3))
    poses[:, 0] = [0.0, 0.0, -3.0]  # out of reach
    for n in (1, 6, 24):
        fast, ref = both_paths(monkeypatch, lambda n=n: (delta_frequencies(batch, poses, lumped=lumped, n=n),
                                                    delta_frequencies(batch, poses, lumped=lumped)))
        _same(fast[0], ref[1], n)
        _same(fast[0], fast[1], n)  # the kernels' n lowest = the first n of the default (full) path
    assert 0.3 < ref[1].ok.mean() < 1.0 and not ref[1].ok[:, 0].any()
    assert {"pose out of reach (an upper arm and its bars cannot close the loop)"} <= set(ref[1].reason.ravel())
    shared = delta_cycle_poses(batch.reference_pose[0], 9)
    fast, ref = both_paths(monkeypatch, lambda: delta_frequencies(batch, shared, lumped=lumped, n=6))
    _same(fast, delta_frequencies(batch, shared, lumped=lumped), 6)
    _same(ref, delta_frequencies(batch, shared, lumped=lumped), 6)
    one = as_delta_batch(delta_preset())
    for p in (None, delta_cycle_poses(one.reference_pose[0], 20)):
        fast, ref = both_paths(monkeypatch, lambda p=p: delta_frequencies(one, p, lumped=lumped))
        _same(delta_frequencies(one, p, lumped=lumped, n=6), ref, 6)
        assert ref.ok.all()


def test_delta_point_mass_elbows_give_infinite_frequencies(monkeypatch):
    """Elbows without rotational inertia (point masses): their rotations are massless, +inf in both
    (here beyond the six lowest only when asked for all 24)."""
    d = delta_preset().to_interchange()
    d["bodies"]["elbow"]["inertia_diag"] = [0.0, 0.0, 0.0]
    b = as_delta_batch(DeltaDesign.model_validate(d))
    poses = delta_cycle_poses(b.reference_pose[0], 5)
    fast, ref = both_paths(monkeypatch, lambda: delta_frequencies(b, poses, n=24))
    _same(fast, ref, 24)
    assert np.isinf(fast.frequencies_hz[..., -9:]).all() and np.isfinite(fast.frequencies_hz[..., :15]).all()


def test_delta_nearly_massless_elbow_rotations_take_the_reciprocal_pencil(monkeypatch):
    """Elbow inertias 10⁻¹³ kg·m²: M is positive definite but its rotations' ω² are ~10¹⁶ times the
    lowest, so the direct pencil would know the lowest only to ~1e-1; the spread guard hands them to
    the reciprocal pencil: the reference's six lowest to 1e-9 (and the reference design, whose
    spread is ~2·10⁴, stays on the direct pencil, equal as well)."""
    d = delta_preset().to_interchange()
    d["bodies"]["elbow"]["inertia_diag"] = [1e-13, 1e-13, 1e-13]
    for design in (DeltaDesign.model_validate(d), delta_preset()):
        b = as_delta_batch(design)
        poses = delta_cycle_poses(b.reference_pose[0], 7)
        fast, ref = both_paths(monkeypatch, lambda b=b, poses=poses: delta_frequencies(b, poses, n=6))
        _same(fast, ref, 6)
        assert np.isfinite(fast.frequencies_hz).all()


def _smg_batch(rng):
    x = np.column_stack([rng.uniform(0.5, 0.7, 30), np.radians(rng.uniform(90, 120, 30)),
                         np.radians(rng.uniform(20, 70, 30)), rng.uniform(0.01, 0.1, 30),
                         rng.uniform(0.01, 0.05, 30)])
    x[:2, 1] = np.radians(10.0)  # l2 <= 0: invalid designs, their own reason
    return DesignBatch.from_thesis_vectors(x, preset())


def _smg_designs():
    """The reference, a composite construction, and one with offset, heavier bodies."""
    ref = preset()
    composite = with_construction(with_construction(ref, "proximal", "two-boxes"), "distal", "three-tubes")
    d = ref.to_interchange()
    d["name"] = "offset-bodies"
    d["bodies"]["elbow_bracket"]["com"] = [0.02, -0.01, 0.015]
    d["bodies"]["wrist_bracket"]["com"] = [-0.01, 0.02, 0.01]
    d["bodies"]["wrist_bracket"]["mass"] = 0.8
    d["bodies"]["platform"]["com"] = [0.015, 0.01, -0.02]
    d["bodies"]["platform"]["inertia_diag"] = [0.003, 0.002, 0.004]
    return [ref, composite, SMGDesign.model_validate(d)]


@pytest.mark.parametrize("lumped", [False, True])
def test_smg_random_designs_and_poses(monkeypatch, lumped):
    """Random thesis vectors (two invalid) at random poses about each reference (some out of reach),
    and the reference, a composite construction and offset bodies along a shared cycle."""
    rng = np.random.default_rng(5)
    batch = _smg_batch(rng)
    poses = batch.reference_pose[:, None, :] + rng.normal(0, 0.05, (30, 5, 4)) * [1, 1, 1, 3]
    poses[:, 0] += [0.0, 0.0, 1.5, 0.0]  # out of reach
    for n in (1, 6, 20):
        fast, ref = both_paths(monkeypatch, lambda n=n: (natural_frequencies(batch, poses, lumped=lumped, n=n),
                                                    natural_frequencies(batch, poses, lumped=lumped)))
        _same(fast[0], ref[1], n)
        _same(fast[0], fast[1], n)
    assert 0.3 < ref[1].ok.mean() < 0.95
    reasons = set(ref[1].reason.ravel())
    assert {"pose unreachable by limb I"} <= reasons and any("must be > 0" in r for r in reasons)
    designs = DesignBatch.from_designs(_smg_designs())
    shared = cycle_poses(designs.reference_pose[0], 2.0, 7)
    fast, ref = both_paths(monkeypatch, lambda: (natural_frequencies(designs, shared, lumped=lumped, n=6),
                                            natural_frequencies(designs, shared, lumped=lumped)))
    _same(fast[0], ref[1], 6)
    assert ref[1].ok.all()
    one = DesignBatch.from_designs(preset())
    fast, ref = both_paths(monkeypatch, lambda: (natural_frequencies(one, n=6, lumped=lumped),
                                            natural_frequencies(one, lumped=lumped)))
    _same(fast[0], ref[1], 6)


def test_smg_flattened_pi_joint_masks(monkeypatch):
    """A Π-joint flattened at a pose: the same mask and reason (NaN) as the reference."""
    base = preset()
    one = DesignBatch.from_designs(base)
    poses = cycle_poses(one.reference_pose[0], 2.0, 7)
    theta = evaluate_stiffness(one, poses).theta[0]
    d = base.to_interchange()
    d["name"] = "flat"
    d["distal"]["short_side_angle_deg"] = float(np.degrees(theta[3, 0, 2] - np.pi))
    batch = DesignBatch.from_designs([base, SMGDesign.model_validate(d)])
    fast, ref = both_paths(monkeypatch,
                           lambda: (natural_frequencies(batch, poses, n=6), natural_frequencies(batch, poses)))
    _same(fast[0], ref[1], 6)
    assert "distal Π-joint of limb I flattened" in set(ref[1].reason.ravel())


def test_modes_and_bad_n():
    """With modes the reference path returns the first n mode shapes; n outside 1..size is refused."""
    one = DesignBatch.from_designs(preset())
    full = natural_frequencies(one, modes=True)
    some = natural_frequencies(one, modes=True, n=4)
    assert np.array_equal(some.modes, full.modes[..., :4])
    assert np.array_equal(some.frequencies_hz, full.frequencies_hz[..., :4])
    with pytest.raises(ValueError):
        natural_frequencies(one, n=21)
    with pytest.raises(ValueError):
        delta_frequencies(delta_preset(), n=0)


def test_pencil_solver_against_numpy():
    """The eigensolver alone: random pencils, M definite (the direct reduction) and K definite with
    a semidefinite M (the reciprocal pencil, massless directions at +inf), sizes 1..24."""
    rng = np.random.default_rng(2)
    for size in (1, 2, 3, 7, 20, 24):
        a = rng.standard_normal((40, size, size))
        k = a @ np.swapaxes(a, -1, -2) + 0.1 * np.eye(size)
        b = rng.standard_normal((40, size, size))
        m = b @ np.swapaxes(b, -1, -2) + 0.1 * np.eye(size)
        lam = np.empty((40, size))
        code = np.empty(40, dtype=np.int64)
        modal.pencil_lowest_batch(k, m, False, lam, code)
        assert (code == 0).all()
        want = np.linalg.eigvalsh(np.linalg.inv(np.linalg.cholesky(m)) @ k
                                  @ np.linalg.inv(np.linalg.cholesky(m)).swapaxes(-1, -2))
        assert _relative(lam, want) < TOL
        lowrank = b[..., : max(size // 2, 1)]
        ms = lowrank @ np.swapaxes(lowrank, -1, -2)  # rank size/2: the rest massless
        modal.pencil_lowest_batch(k, ms, True, lam, code)
        assert (code == 0).all()
        assert _relative(lam, squared_frequencies(k, ms)) < TOL
    for nlow in (1, 3, 6, 10):  # fewer than half: the extreme ones alone (dqds), checked by a Sturm count
        few = np.empty((40, nlow))
        modal.pencil_lowest_batch(k, m, False, few, code)
        assert (code == 0).all() and _relative(few, want[:, :nlow]) < TOL
        modal.pencil_lowest_batch(k, ms, True, few, code)
        assert (code == 0).all() and _relative(few, squared_frequencies(k, ms)[:, :nlow]) < TOL
    thin = b[..., :3] @ np.swapaxes(b[..., :3], -1, -2)  # three massive directions: the other three +inf
    few = np.empty((40, 6))
    modal.pencil_lowest_batch(k, thin, True, few, code)
    assert (code == 0).all() and np.isinf(few[:, 3:]).all()
    assert _relative(few, squared_frequencies(k, thin)[:, :6]) < TOL
    k[0, 0, 0] = -1.0  # not positive definite: code 2, NaN
    modal.pencil_lowest_batch(k, m, True, lam, code)
    assert code[0] == 2 and np.isnan(lam[0]).all() and (code[1:] == 0).all()
    k[0, 0, 0] = np.inf  # an infinite stiffness or mass is refused, not taken to its limit
    modal.pencil_lowest_batch(k, m, True, lam, code)
    assert code[0] == 2 and np.isnan(lam[0]).all()
    m[1, 2, 2] = np.inf
    modal.pencil_lowest_batch(k, m, False, lam, code)
    assert code[1] == 2 and np.isnan(lam[1]).all() and (code[2:] == 0).all()


def test_pencil_solver_sparse_mass_matrices():
    """The factor and the reduction follow M's sparsity (the robots' M are nearly diagonal): diagonal,
    block-diagonal, banded, arrow-shaped (a dense first column: the factor fills in below it), a dense
    last row, random sparsity with fill-in; K dense or sparse; against NumPy; a NaN or an infinite
    entry off the diagonal (where a dense factor would have read it) refused."""
    rng = np.random.default_rng(8)
    n, count = 24, 30

    def spd(mask):
        a = rng.standard_normal((count, n, n)) * mask
        s = a + np.swapaxes(a, -1, -2)
        return s + (np.abs(s).sum(axis=-1, keepdims=True) + 0.5) * np.eye(n)  # diagonally dominant

    ij = np.add.outer(np.arange(n), -np.arange(n))
    blocks = np.kron(np.eye(4), np.ones((6, 6)))
    arrow = (np.eye(n) + np.eye(n)[:, :1] + np.eye(n)[:1]) > 0
    last = (np.eye(n) + np.eye(n)[:, -1:] + np.eye(n)[-1:]) > 0
    patterns = {"diagonal": np.eye(n), "blocks": blocks, "band": np.abs(ij) <= 2, "arrow": arrow,
                "last row": last, "random": rng.random((n, n)) < 0.08}
    for name, mask in patterns.items():
        mask = np.asarray(mask, float)
        m = spd(np.maximum(mask, mask.T))
        for k in (spd(np.ones((n, n))), spd(np.maximum(blocks, arrow))):
            want = np.linalg.eigvalsh(np.linalg.inv(np.linalg.cholesky(m)) @ k
                                      @ np.linalg.inv(np.linalg.cholesky(m)).swapaxes(-1, -2))
            for width in (6, n):
                lam = np.empty((count, width))
                code = np.empty(count, dtype=np.int64)
                modal.pencil_lowest_batch(k, m, False, lam, code)
                assert (code == 0).all(), name
                assert _relative(lam, want[:, :width]) < TOL, name
            lam = np.empty((count, n))
            modal.pencil_lowest_batch(m, k, True, lam, code)  # the reciprocal pencil factors the sparse one
            assert (code == 0).all() and _relative(lam, 1.0 / want[:, ::-1]) < TOL, name
        for bad in (np.nan, np.inf):
            mb = m.copy()
            mb[0, n - 1, 0] = mb[0, 0, n - 1] = bad
            modal.pencil_lowest_batch(k, mb, False, lam, code)
            assert code[0] == 2 and np.isnan(lam[0]).all() and (code[1:] == 0).all(), (name, bad)


def test_rigid_body_inertia_matches():
    """The kernels' body inertia ``Wᵀ diag(I_c, m 1) W`` equals model.inertia.rigid_body_inertia."""
    rng = np.random.default_rng(4)
    rot, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    diag, com, ref = rng.uniform(0.1, 1.0, 3), rng.standard_normal(3), rng.standard_normal(3)
    out = np.zeros((8, 8))
    modal._add_inertia(out, 1, 2.5, *(com - ref), rot, *diag)
    want = rigid_body_inertia(2.5, com, (rot * diag) @ rot.T, ref)
    assert np.allclose(out[1:7, 1:7], want, rtol=0, atol=1e-14)


def test_kernel_constants_match_the_model():
    from model.inertia import MASSLESS_TOL

    assert modal.MASSLESS_TOL == MASSLESS_TOL


def test_pencil_solver_split_and_repeated_spectra():
    """Block-diagonal pencils (a tridiagonal that splits: eigenvalues other than the least deflate
    first), repeated eigenvalues and widely spread ones (4e5): the n lowest as NumPy's."""
    rng = np.random.default_rng(8)
    n = 24
    k = np.zeros((30, n, n))
    for lo, hi in ((0, 6), (6, 14), (14, 24)):
        a = rng.standard_normal((30, hi - lo, hi - lo))
        k[:, lo:hi, lo:hi] = a @ np.swapaxes(a, -1, -2) + np.eye(hi - lo) * rng.uniform(0.1, 50.0, (30, 1, 1))
    q, _ = np.linalg.qr(rng.standard_normal((10, n, n)))
    k[:10] = (q * np.repeat(rng.uniform(1.0, 9.0, (10, 6)), 4, axis=1)[:, None, :]) @ np.swapaxes(q, -1, -2)
    k[10:14] = (q[:4] * np.exp(rng.uniform(0.0, 13.0, (4, n)))[:, None, :]) @ np.swapaxes(q[:4], -1, -2)
    k = 0.5 * (k + np.swapaxes(k, -1, -2))
    m = np.broadcast_to(np.eye(n), k.shape).copy()
    want = np.linalg.eigvalsh(k)
    reciprocal = squared_frequencies(np.linalg.inv(k), m)  # K⁻¹ v = ω² v: ω² = 1/λ
    code = np.empty(30, dtype=np.int64)
    for nlow in (2, 6, 12):
        lam = np.empty((30, nlow))
        modal.pencil_lowest_batch(k, m, False, lam, code)
        assert (code == 0).all() and _relative(lam, want[:, :nlow]) < TOL
        modal.pencil_lowest_batch(np.linalg.inv(k), m, True, lam, code)
        assert (code == 0).all() and _relative(lam, reciprocal[:, :nlow]) < TOL


def test_pencil_solver_near_degenerate_clusters():
    """The six lowest in a cluster of relative width 1e-10…1e-6 (where dqds's deflation alone left
    errors of the cluster's width, up to 9e-9, and could report one eigenvalue twice for two), and
    the lowest one or three where the cluster begins at the last of them: as NumPy's to 1e-9, on both
    pencils; and a cluster of width 1e-9 in an 8×8 tridiagonal."""
    rng = np.random.default_rng(3)
    n, count = 20, 60
    code = np.empty(count, dtype=np.int64)
    for gap in (1e-6, 1e-8, 1e-9, 1e-10):
        low = 1.0 + gap * np.sort(rng.uniform(0.0, 8.0, (count, 6)), axis=1)
        high = np.exp(rng.uniform(np.log(2.0), np.log(1e4), (count, n - 6)))
        q, _ = np.linalg.qr(rng.standard_normal((count, n, n)))
        k = (q * np.concatenate([low, high], axis=1)[:, None, :]) @ np.swapaxes(q, -1, -2)
        k = 0.5 * (k + np.swapaxes(k, -1, -2))
        m = np.broadcast_to(np.eye(n), k.shape).copy()
        want = np.linalg.eigvalsh(k)[:, :6]
        for reciprocal in (False, True):  # M = L Lᵀ reduced, or K (then the largest 1/ω² of M)
            lam = np.empty((count, 6))
            modal.pencil_lowest_batch(k, m, reciprocal, lam, code)
            assert (code == 0).all() and _relative(lam, want) < TOL, (gap, reciprocal)
    for nlow in (1, 3):  # the cluster begins at the last one asked for: its neighbours are not reported
        iso = 0.5 + 0.1 * np.arange(1, nlow)
        low = 1.0 + 1e-8 * np.sort(rng.uniform(0.0, 8.0, (count, 6)), axis=1)
        high = np.exp(rng.uniform(np.log(2.0), np.log(1e4), (count, n - 5 - nlow)))
        lam_all = np.concatenate([np.broadcast_to(iso, (count, nlow - 1)), low, high], axis=1)
        q, _ = np.linalg.qr(rng.standard_normal((count, n, n)))
        k = (q * lam_all[:, None, :]) @ np.swapaxes(q, -1, -2)
        k = 0.5 * (k + np.swapaxes(k, -1, -2))
        want = np.linalg.eigvalsh(k)[:, :nlow]
        for reciprocal in (False, True):
            lam = np.empty((count, nlow))
            modal.pencil_lowest_batch(k, m, reciprocal, lam, code)
            assert (code == 0).all() and _relative(lam, want) < TOL, (nlow, reciprocal)
    rng = np.random.default_rng(1)
    for _ in range(3):
        d = 1.0 + 1e-9 * rng.uniform(0.1, 10.0, 8)
        off = 1e-9 * rng.standard_normal(7)
        t = np.diag(d) + np.diag(off, 1) + np.diag(off, -1)
        lam = np.empty((1, 4))
        modal.pencil_lowest_batch(t[None], np.eye(8)[None], False, lam, code[:1])
        assert code[0] == 0 and np.max(np.abs(lam[0] - np.linalg.eigvalsh(t)[:4])) < 1e-15


def test_a_cluster_reported_twice_is_refused():
    """The Sturm checks behind dqds: a pair 1e-8 apart reported as one value twice (the count up to
    the top still right) is refused, as is a lone value 1e-8 off within a cluster; the true ones pass."""
    lam = np.array([1.0, 1.0 + 1e-8, 3.0, 4.0, 5.0, 6.0, 50.0, 80.0])  # T = diag(lam): a split tridiagonal
    e = np.zeros(8)
    out = np.empty(6)
    assert modal._lowest_verified(lam, e, 8, 6, lam[:6].copy(), 6, out)
    assert np.array_equal(out, lam[:6])
    twice = np.array([lam[1], lam[1], 3.0, 4.0, 5.0, 6.0])
    assert not modal._lowest_verified(lam, e, 8, 6, twice, 6, out)
    off = np.array([1.0, 1.0 + 2e-8, 3.0, 4.0, 5.0, 6.0])
    assert not modal._lowest_verified(lam, e, 8, 6, off, 6, out)
