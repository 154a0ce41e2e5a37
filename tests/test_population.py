"""The SMG's population evaluation in one compiled pass (`model.smg.population`) against the
separate evaluators it replaces: the compiled ones (the same arithmetic: 1e-12) and the NumPy
reference (`SMG_KERNELS=numpy`: the same masks and cycle fractions exactly, the workspace to
1e-12, the indices to the rounding their kernels' own tests allow), on random designs of the
thesis's space widened so that some are invalid, some reach only part of the cycle, and one has a
Π-joint flattened along it."""

import warnings

import numpy as np
import pytest
from kernel_compare import both_paths

from model import DesignBatch, cycle_poses, evaluate_stiffness, preset
from model.smg.dynamics import natural_frequencies
from model.smg.evaluate import postures
from model.smg.population import INDICES, evaluate_population
from model.smg.workspace import workspace_volume


def _batch():
    rng = np.random.default_rng(21)
    n = 60
    x = np.column_stack([rng.uniform(0.3, 1.0, n), np.radians(rng.uniform(80, 130, n)),
                         np.radians(rng.uniform(10, 80, n)), rng.uniform(0.0, 0.15, n), rng.uniform(0.0, 0.08, n)])
    x[0] = [0.6, np.radians(100), np.radians(45), 0.05, 0.03]
    x[1, 0] = 2.5  # out of reach at the reference pose: invalid
    base = preset()
    batch = DesignBatch.from_thesis_vectors(x, base)
    # one design whose distal Π-joint flattens part-way along the cycle (the short side along the link)
    one = DesignBatch.from_designs(base)
    theta = evaluate_stiffness(one, cycle_poses(one.reference_pose[0], 2.0, 7)).theta[0]
    d = base.to_interchange()
    d["name"] = "flat"
    d["distal"]["short_side_angle_deg"] = float(np.degrees(theta[3, 0, 2] - np.pi))
    flat = DesignBatch.from_designs(type(base).model_validate(d))
    return batch, flat


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = ~np.isnan(b)
    return float(np.max(np.abs(a[ok] - b[ok]) / np.abs(b[ok]), initial=0.0))


def _reduce(v, ok, how):
    vals = np.where(ok, v, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a design with no evaluable pose: NaN
        return np.nanmin(vals, axis=-1) if how == "min" else np.nanmean(vals, axis=-1)


@pytest.mark.parametrize("cycle_stiffness", [False, True])
def test_one_pass_equals_the_separate_compiled_evaluators(monkeypatch, cycle_stiffness):
    monkeypatch.setenv("SMG_KERNELS", "numba")
    batch, flat = _batch()
    for b in (batch, flat):
        pv = evaluate_population(b, cycle=17, cycle_stiffness=cycle_stiffness)
        pose = evaluate_stiffness(b)
        assert np.array_equal(pv.pose_ok, pose.ok[:, 0])
        for k in INDICES:
            assert _rel(pv.pose[k], getattr(pose, k)[:, 0]) < 1e-12, k
        if cycle_stiffness:
            cyc = evaluate_stiffness(b, cycle=17)
            assert np.array_equal(pv.cycle_ok_fraction, cyc.ok.mean(axis=-1))
            for k in INDICES:
                assert _rel(pv.cycle_min[k], _reduce(getattr(cyc, k), cyc.ok, "min")) < 1e-12, k
                assert _rel(pv.cycle_mean[k], _reduce(getattr(cyc, k), cyc.ok, "mean")) < 1e-12, k
        else:
            assert np.array_equal(pv.cycle_ok_fraction, postures(b, cycle=17).ok.mean(axis=-1))
            assert pv.cycle_min == {} and pv.cycle_mean == {}
        assert _rel(pv.workspace, workspace_volume(b.geometry)) < 1e-12
    # the cases the test is for
    full = evaluate_population(batch, cycle=17)
    assert not full.pose_ok.all() and full.pose_ok.sum() > 20
    assert 0 < np.sum((full.cycle_ok_fraction > 0) & (full.cycle_ok_fraction < 1))
    f = evaluate_population(flat, cycle=17).cycle_ok_fraction[0]
    assert 0 < f < 1


def test_one_pass_equals_the_numpy_reference(monkeypatch):
    batch, flat = _batch()
    for b in (batch, flat):
        fast, ref = both_paths(monkeypatch, lambda b=b: evaluate_population(
            b, cycle=17, cycle_stiffness=True, frequency=("pose", "cycle_min", "cycle_mean")))
        assert np.array_equal(fast.pose_ok, ref.pose_ok)
        assert np.array_equal(fast.cycle_ok_fraction, ref.cycle_ok_fraction)
        assert _rel(fast.workspace, ref.workspace) < 1e-12
        for k in INDICES:  # κ_r is a Schur complement's least eigenvalue: its rounding, ~1e-8 of itself
            assert _rel(fast.pose[k], ref.pose[k]) < 1e-7, k
            assert _rel(fast.cycle_min[k], ref.cycle_min[k]) < 1e-7, k
            assert _rel(fast.cycle_mean[k], ref.cycle_mean[k]) < 1e-7, k
        for m in ("pose", "cycle_min", "cycle_mean"):  # the least ω² is set to rounding of the largest
            assert _rel(fast.frequency[m], ref.frequency[m]) < 1e-7, m
    fast, ref = both_paths(monkeypatch, lambda: evaluate_population(batch, cycle=17))
    assert np.array_equal(fast.cycle_ok_fraction, ref.cycle_ok_fraction)


def test_frequencies_are_the_lowest_natural_frequency(monkeypatch):
    monkeypatch.setenv("SMG_KERNELS", "numpy")
    batch, _ = _batch()
    pv = evaluate_population(batch, cycle=5, frequency=("pose", "cycle_min"))
    full = natural_frequencies(batch)
    assert _rel(pv.frequency["pose"], np.where(full.ok[:, 0], full.frequencies_hz[:, 0, 0], np.nan)) < 1e-12
    along = natural_frequencies(batch, cycle=5)
    assert _rel(pv.frequency["cycle_min"], _reduce(along.frequencies_hz[..., 0], along.ok, "min")) < 1e-12


def test_requests_that_cannot_be_met_are_refused():
    batch, _ = _batch()
    with pytest.raises(ValueError, match="cycle samples"):
        evaluate_population(batch, cycle_stiffness=True)
    with pytest.raises(ValueError, match="cycle samples"):
        evaluate_population(batch, frequency=("cycle_min",))
    with pytest.raises(ValueError, match="unknown mode 'peak'"):
        evaluate_population(batch, frequency=("peak",))


def test_the_cycles_reachability_test_is_the_postures_status_zero():
    """`posture_ok` (the angles' cosines and sines by sum formulas) against `posture_item`'s status
    (the angles by inverse trigonometric functions): the same verdict on every design-pose, among
    them unreachable ones, invalid designs and the flattened design's poses across its tolerance."""
    from model.kernels.smg import posture_item, posture_ok

    batch, flat = _batch()
    rng = np.random.default_rng(5)
    codes = []
    for b, n in ((batch, 41), (flat, 2001)):
        geo = b.kernel_arrays[0]
        poses = np.stack([cycle_poses(b.reference_pose[d], 2.0, n) for d in range(len(b))])
        poses[:, ::3, :3] += rng.normal(0.0, 0.1, poses[:, ::3, :3].shape)  # some out of reach
        th, sh = np.empty((2, 4)), np.empty((2, 2))
        for d in range(len(b)):
            ca, sa = np.cos(geo[d, 9:13]), np.sin(geo[d, 9:13])
            for pose in poses[d]:
                code = posture_item(geo[d], pose, th, sh)
                assert posture_ok(geo[d], pose, ca, sa) == (code == 0), (d, pose, code)
                codes.append(code)
    codes = np.array(codes)
    assert {0, 1, 2}.issubset(set(codes)) and np.sum(codes >= 4) > 10  # the cases the test is for
    # at the flattened test's edge: bisect between the flat design's last ok and first flattened pose,
    # then poses 1e-9 … 1e-2 of that interval on either side of the edge
    geo = flat.kernel_arrays[0][0]
    ca, sa = np.cos(geo[9:13]), np.sin(geo[9:13])
    poses = cycle_poses(flat.reference_pose[0], 2.0, 2001)
    status = np.array([posture_item(geo, p, th, sh) for p in poses])
    i = int(np.flatnonzero((status[:-1] == 0) & (status[1:] >= 4))[0])
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if posture_item(geo, poses[i] + mid * (poses[i + 1] - poses[i]), th, sh) == 0 else (lo, mid)
    for off in np.concatenate([-np.logspace(-9, -2, 40), np.logspace(-9, -2, 40)]):
        pose = poses[i] + (lo + off) * (poses[i + 1] - poses[i])
        code = posture_item(geo, pose, th, sh)
        assert code == (0 if off < 0 else status[i + 1]), off
        assert posture_ok(geo, pose, ca, sa) == (code == 0), off
