"""The families' compiled fast paths (model.kernels.smg, .delta, .indices) against their NumPy
reference (``SMG_KERNELS=numpy``): the SMG's and the Delta's 6×6 at the TCP (1e-12 scaled), the
indices (3.42)–(3.49), joint angles, masks and reasons, on random designs and poses, unreachable
poses, flattened Π-joints, a compliant actuator, a mechanism and an unheld platform."""

import copy
import dataclasses

import numpy as np
from kernel_compare import both_paths, scaled_error

from model import DesignBatch, cycle_poses, evaluate_stiffness, preset
from model.delta import DeltaDesign, delta_preset, delta_stiffness
from model.delta.analysis import as_delta_batch, delta_cycle_poses
from model.stiffness_indices import stiffness_indices

TOL = 1e-12


def _index_errors(fast, ref):
    """The indices' differences, each scaled by the matrix it is an eigenvalue of (its entries'
    size): κ² against |[K12; K22]|² (κ_t) and |[K11, K12]|² (κ_r), λ_min(K22), λ_min(K11) against
    |K22|, |K11|.  A least eigenvalue is determined to rounding of that size, not of its own."""
    k = np.where(np.isnan(ref.K), 0.0, ref.K)
    n_t = np.sum(k[..., :, 3:] ** 2, axis=(-1, -2))
    n_r = np.sum(k[..., :3, :] ** 2, axis=(-1, -2))
    n22 = np.max(np.abs(k[..., 3:, 3:]), axis=(-1, -2))
    n11 = np.max(np.abs(k[..., :3, :3]), axis=(-1, -2))
    out = {}
    for name, f, r, n in (("kappa_t", fast.kappa_t**2, ref.kappa_t**2, n_t), ("kappa_r", fast.kappa_r**2,
                                                                             ref.kappa_r**2, n_r),
                          ("lambda_min_k22", fast.lambda_min_k22, ref.lambda_min_k22, n22),
                          ("lambda_min_k11", fast.lambda_min_k11, ref.lambda_min_k11, n11)):
        assert np.array_equal(np.isnan(f), np.isnan(r)), name
        ok = ~np.isnan(r)
        out[name] = float(np.max(np.abs(f - r)[ok] / n[ok], initial=0.0))
    return out


def _same(fast, ref, angles=("theta",)):
    assert np.array_equal(fast.ok, ref.ok)
    assert fast.reason.tolist() == ref.reason.tolist()
    assert scaled_error(fast.K, ref.K) < TOL
    errs = _index_errors(fast, ref)
    assert max(errs.values()) < TOL, errs
    for name in angles:
        assert scaled_error(getattr(fast, name), getattr(ref, name)) < TOL, name
    assert np.array_equal(fast.poses, ref.poses)


def _vectors(n, rng):
    return np.column_stack([rng.uniform(0.5, 0.7, n), np.radians(rng.uniform(90, 120, n)),
                            np.radians(rng.uniform(20, 70, n)), rng.uniform(0.01, 0.1, n),
                            rng.uniform(0.01, 0.05, n)])


SMG_ANGLES = ("theta", "shear_deg", "singularity_margin_deg")


def test_smg_random_designs_and_poses(monkeypatch):
    """Random thesis vectors (some giving l2 ≤ 0: invalid designs) at random poses about each
    reference, some out of reach; per-design poses (direct Π-joints) and a shared cycle."""
    rng = np.random.default_rng(3)
    x = _vectors(60, rng)
    x[:3, 1] = np.radians(10.0)  # l2 <= 0: invalid designs, their own reason
    batch = DesignBatch.from_thesis_vectors(x, preset())
    poses = batch.reference_pose[:, None, :] + rng.normal(0, 0.05, (60, 6, 4)) * [1, 1, 1, 3]
    poses[:, 0] += [0.0, 0.0, 1.5, 0.0]  # out of reach
    fast, ref = both_paths(monkeypatch, lambda: evaluate_stiffness(batch, poses))
    _same(fast, ref, SMG_ANGLES)
    assert 0.3 < ref.ok.mean() < 0.95
    assert {"pose unreachable by limb I"} <= set(ref.reason.ravel())
    assert any("must be > 0" in r for r in ref.reason.ravel())
    fast, ref = both_paths(monkeypatch, lambda: evaluate_stiffness(batch, cycle=24))  # interpolated reference
    _same(fast, ref, SMG_ANGLES)


def test_smg_one_design_its_cycle_and_one_pose(monkeypatch):
    """The reference design (every member at its length, no shared unit construction) along its
    cycle and at one pose (the single design-pose path)."""
    one = DesignBatch.from_designs(preset())
    fast, ref = both_paths(monkeypatch, lambda: evaluate_stiffness(one, cycle=40))
    _same(fast, ref, SMG_ANGLES)
    for poses in (None, one.reference_pose, cycle_poses(one.reference_pose[0], 2.0, 5)):
        fast, ref = both_paths(monkeypatch, lambda p=poses: evaluate_stiffness(one, p))
        _same(fast, ref, SMG_ANGLES)
        assert ref.ok.all()


def test_smg_flattened_pi_joints(monkeypatch):
    """Short-side angles chosen so that a Π-joint flattens at a pose (|cos shear| < 1e-3) and, for
    another design, at its reference pose (the design then invalid): the same masks and reasons."""
    base = preset()
    one = DesignBatch.from_designs(base)
    poses = cycle_poses(one.reference_pose[0], 2.0, 7)
    theta = evaluate_stiffness(one, poses).theta[0]  # (7, 2, 4)
    designs = []
    for joint, angle in (("distal", theta[3, 0, 2]), ("proximal", theta[5, 1, 1]),
                         ("distal", one.theta_ref[0, 0, 2])):
        d = base.to_interchange()
        d["name"] = f"flat-{joint}"
        d[joint]["short_side_angle_deg"] = float(np.degrees(angle - np.pi))
        designs.append(type(base).model_validate(d))
    batch = DesignBatch.from_designs([base, *designs])
    fast, ref = both_paths(monkeypatch, lambda: evaluate_stiffness(batch, poses))
    _same(fast, ref, SMG_ANGLES)
    reasons = set(ref.reason.ravel())
    assert {"distal Π-joint of limb I flattened", "proximal Π-joint of limb II flattened",
            "distal Π-joint of limb I flattened at the reference pose"} <= reasons


def test_stiffness_indices_kernel(monkeypatch):
    """The compiled indices against the NumPy reference on random SPD 6×6s of robot-like scales,
    symmetric ones (double least eigenvalues: the deflated closed form against LAPACK) and NaN."""
    rng = np.random.default_rng(5)
    a = rng.normal(size=(400, 6, 6))
    k = a @ np.swapaxes(a, -1, -2) * np.array([1e3] * 3 + [1e7] * 3) ** 0.5
    k = k * np.array([1e3] * 3 + [1e7] * 3) ** 0.5 / 10
    sym = np.zeros((100, 6, 6))
    sym[:, [0, 1, 2, 3, 4, 5], [0, 1, 2, 3, 4, 5]] = np.array([2e3, 2e3, 5e3, 3e6, 3e6, 9e6])
    q = np.linalg.qr(rng.normal(size=(100, 3, 3)))[0]
    sym[:, :3, :3] = q @ sym[:, :3, :3] @ np.swapaxes(q, -1, -2)
    sym[::2, 1, 1] *= 1 + 1e-5  # nearly double: the plane's 2×2 not diagonal
    sym[:, 3:, 3:] = q @ sym[:, 3:, 3:] @ np.swapaxes(q, -1, -2)
    sym[:, :3, 3:] = 1e-9 * rng.normal(size=(100, 3, 3))
    sym[:, 3:, :3] = np.swapaxes(sym[:, :3, 3:], -1, -2)
    k = np.concatenate([k, sym, np.full((2, 6, 6), np.nan)]).reshape(2, 251, 6, 6)
    fast, ref = both_paths(monkeypatch, lambda: stiffness_indices(k))

    class R:  # the result-like pair for _index_errors
        def __init__(self, i):
            self.K, self.kappa_t, self.kappa_r = k, i.kappa_t, i.kappa_r
            self.lambda_min_k22, self.lambda_min_k11 = i.lambda_min_k22, i.lambda_min_k11

    errs = _index_errors(R(fast), R(ref))
    assert max(errs.values()) < TOL, errs
    assert fast.kappa_t.shape == (2, 251) and np.isnan(fast.kappa_t[1, -2:]).all()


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
        if i % 3 == 0:
            d["actuator"]["stiffness"] = float(rng.uniform(5e3, 5e5))  # compliant drives
        out.append(DeltaDesign.model_validate(d))
    return out


def test_delta_random_designs_poses_and_compliant_actuators(monkeypatch):
    """Random Delta designs, a third with compliant actuators, at random poses (some out of
    reach), shared and per design; one design along its cycle and at one pose."""
    rng = np.random.default_rng(7)
    batch = as_delta_batch(_delta_designs(30, rng))
    ref_pose = batch.reference_pose
    poses = ref_pose[:, None, :] + rng.normal(0, 0.12, (30, 8, 3))
    poses[:, 0] = [0.0, 0.0, -3.0]  # out of reach
    fast, ref = both_paths(monkeypatch, lambda: delta_stiffness(batch, poses))
    _same(fast, ref)
    assert np.array_equal(fast.idle, ref.idle)
    assert 0.3 < ref.ok.mean() < 1.0 and not ref.ok[:, 0].any()
    shared = delta_cycle_poses(ref_pose[0], 12)
    fast, ref = both_paths(monkeypatch, lambda: delta_stiffness(batch, shared))
    _same(fast, ref)
    one = as_delta_batch(delta_preset())
    for p in (None, ref_pose[:1], delta_cycle_poses(ref_pose[0], 30)):
        fast, ref = both_paths(monkeypatch, lambda p=p: delta_stiffness(one, p))
        _same(fast, ref)
        assert ref.ok.all()


def test_delta_compliant_actuator_lowers_the_stiffness(monkeypatch):
    """A compliant drive (actuator.stiffness) equals the reference and is softer than the rigid one."""
    d = delta_preset().to_interchange()
    d["actuator"]["stiffness"] = 3e3
    soft = as_delta_batch(DeltaDesign.model_validate(d))
    fast, ref = both_paths(monkeypatch, lambda: delta_stiffness(soft))
    _same(fast, ref)
    rigid = delta_stiffness(as_delta_batch(delta_preset()))
    assert fast.lambda_min_k22[0, 0] < 0.9 * rigid.lambda_min_k22[0, 0]


def test_delta_mechanism_and_unheld_platform(monkeypatch):
    """An upper arm with no bending or torsional stiffness (the elbow a mechanism: the reference's
    description of the free coordinate) and bars at zero spacing (the platform free to turn:
    unheld), beside a sound design."""
    b = as_delta_batch([delta_preset()] * 3)
    arm = dataclasses.replace(b.arm, gj=np.array([b.arm.gj[0], 0.0, b.arm.gj[2]]),
                              ei_n=np.array([b.arm.ei_n[0], 0.0, b.arm.ei_n[2]]),
                              ei_p=np.array([b.arm.ei_p[0], 0.0, b.arm.ei_p[2]]))
    g = dataclasses.replace(b.geometry, bar_spacing=np.array([b.geometry.bar_spacing[0], b.geometry.bar_spacing[1],
                                                              0.0]))
    bad = dataclasses.replace(b, arm=arm, geometry=g)
    poses = delta_cycle_poses(b.reference_pose[0], 4)
    fast, ref = both_paths(monkeypatch, lambda: delta_stiffness(bad, poses))
    _same(fast, ref)
    assert ref.ok[0].all() and not ref.ok[1:].any()
    assert all("not held by any spring" in r for r in ref.reason[1])
    assert "not held" in ref.reason[2, 0]


def test_kernel_constants_match_the_model():
    from model.delta.kinematics import REACH_TOL
    from model.kernels import delta as kd
    from model.kernels import indices as ki
    from model.kernels import smg as ks
    from model.members.pi_joint import FLATTENED_TOL
    from model.stiffness_indices import NEAR_DOUBLE
    from model.structure import UNHELD_TOL

    assert ks.FLATTENED_TOL == FLATTENED_TOL and kd.UNHELD_TOL == UNHELD_TOL and kd.REACH_TOL == REACH_TOL
    assert ki.NEAR_DOUBLE == NEAR_DOUBLE


def _construction_variants():
    """The preset with its distal members unlike (one thicker: the member-by-member sum), with
    asymmetric offsets (the members' centroid off the joint's axis) and with three members only."""
    base = preset().to_interchange()
    out = []
    for kind in ("unlike", "asymmetric", "three"):
        d = copy.deepcopy(base)
        d["name"] = kind
        mem = d["distal"]["members"]
        if kind == "unlike":
            mem[0]["section"]["diameter"] = 0.016
        elif kind == "asymmetric":
            mem[0]["offset"], mem[1]["offset"] = 0.06, -0.02
            d["proximal"]["members"][0]["offset"] = 0.03
        else:
            del mem[3]
        out.append(type(preset()).model_validate(d))
    return out


def test_smg_pi_joints_of_unlike_and_off_centre_members(monkeypatch):
    """The Π-joint's member sum in closed form (like members: one transfer at their centroid and
    their centred second moments) and member by member (unlike ones), against the NumPy engine's
    member-by-member assembly: designs with a thicker member, off-centre offsets, three members."""
    from model.kernels.smg import members_identical

    designs = _construction_variants()
    batch = DesignBatch.from_designs(designs)
    arrays = batch.kernel_arrays
    like = [bool(members_identical(arrays[3][i], arrays[4][i], True)) for i in range(len(designs))]
    assert like == [False, True, True]  # the cases the test is for: both forms of the sum
    fast, ref = both_paths(monkeypatch, lambda: evaluate_stiffness(batch, cycle=9))
    _same(fast, ref, SMG_ANGLES)
    assert ref.ok.all()
    empty = DesignBatch.from_thesis_vectors(np.zeros((0, 5)), preset())  # no design: nothing read
    assert evaluate_stiffness(empty).K.shape == (0, 1, 6, 6)


def test_the_closed_form_member_sum_is_the_member_by_member_sum():
    """`_pi_joint_limb` with `same` (closed form) against without (member by member) at random
    angles, member offsets, inactive members and length scalings, grounded and not (1e-14 scaled):
    the preset's members, a random symmetric 12×12 for all members (every coupling present) and a
    random unsymmetric one (nothing in the closed form assumes symmetry)."""
    from model.kernels.smg import _pi_joint_limb

    arrays = DesignBatch.from_designs(preset()).kernel_arrays
    rng = np.random.default_rng(4)
    work = np.empty((12, 12))
    g = rng.standard_normal((12, 12))
    dense = np.repeat((g @ g.T)[None], 4, axis=0)
    general = np.repeat(rng.standard_normal((12, 12))[None], 4, axis=0)  # not symmetric either
    cases = [(arrays[1][0], arrays[2][0], True), (arrays[3][0], arrays[4][0], False),
             (dense[:2], arrays[2][0], True), (dense, arrays[4][0], False), (general, arrays[4][0], False)]
    for kart, mem0, grounded in cases:
        n = 6 if grounded else 12
        a, b = np.empty((n, n)), np.empty((n, n))
        for trial in range(60):
            mem = mem0.copy()
            mem[:, :2] += rng.normal(0.0, 0.02, mem[:, :2].shape) * (trial % 2)
            if trial % 3 == 2:
                mem[rng.integers(len(mem)), 2] = 0.0
            psi, link = rng.uniform(-np.pi, np.pi, 2)
            length = np.nan if trial % 4 < 2 else rng.uniform(0.2, 1.0)
            _pi_joint_limb(kart, mem, psi, link, grounded, length, work, a, False)
            _pi_joint_limb(kart, mem, psi, link, grounded, length, work, b, True)
            assert np.max(np.abs(a - b)) < 1e-14 * np.max(np.abs(a)), trial
