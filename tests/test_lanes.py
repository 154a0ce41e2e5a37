"""Four items at a time (model.kernels.lanes): the vector Householder reduction of four symmetric
matrices equals the one-matrix reduction (model.kernels.modal._householder) bit for bit in each lane,
whatever the other lanes hold; the pencil solver grouping items by four gives each item what it
gives alone, for batches that do not fill the last group, with items that fail among them, and
refuses a pencil with a non-finite entry."""

import numpy as np
import pytest

from model.kernels import lanes, modal


def _lanes_last(mats):
    """(4, n, n) → the flat lanes-last layout of model.kernels.lanes."""
    return np.ascontiguousarray(np.transpose(mats, (1, 2, 0))).reshape(-1)


def _one_at_a_time(mats):
    out = []
    for a in mats:
        n = a.shape[0]
        d, e, v, w = (np.empty(n) for _ in range(4))
        modal._householder(np.array(a), n, d, e, v, w)
        out.append((d, e))
    return out


def _four_at_once(mats):
    n = mats.shape[1]
    d, e, v, w = (np.empty(4 * n) for _ in range(4))
    lanes.householder4(_lanes_last(mats), n, d, e, v, w, np.empty(4), np.empty(4))
    return [(d.reshape(n, 4)[:, i].copy(), e.reshape(n, 4)[:, i].copy()) for i in range(4)]


def _symmetric(rng, n):
    x = rng.standard_normal((n, n))
    return x + x.T


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 20, 24, 31])
def test_four_lanes_equal_one_matrix_at_a_time_bit_for_bit(n):
    rng = np.random.default_rng(n)
    mats = np.stack([_symmetric(rng, n) for _ in range(4)])
    if n >= 4:
        mats[1] = np.diag(rng.uniform(1, 2, n)) + np.diag(np.full(n - 1, 0.3), 1) + np.diag(np.full(n - 1, 0.3), -1)
        mats[2][2:, 0] = mats[2][0, 2:] = 0.0  # a column already reduced: the identity reflector
        mats[3] *= 1e-150  # tiny entries (the squares near underflow)
    for (d4, e4), (d1, e1) in zip(_four_at_once(mats), _one_at_a_time(mats), strict=True):
        assert np.array_equal(d4, d1) and np.array_equal(e4, e1)
    if n >= 2:  # the reduction is similar to A: its eigenvalues
        d, e = _four_at_once(mats)[0]
        t = np.diag(d) + np.diag(e[1:], 1) + np.diag(e[1:], -1)
        lam, ref = np.linalg.eigvalsh(t), np.linalg.eigvalsh(mats[0])
        assert np.max(np.abs(lam - ref)) < 1e-12 * np.max(np.abs(ref))


def test_a_lane_does_not_reach_its_neighbours():
    rng = np.random.default_rng(3)
    mats = np.stack([_symmetric(rng, 12) for _ in range(4)])
    alone = _four_at_once(mats)
    mats[1, 7, 2] = mats[1, 2, 7] = np.nan
    mats[2, 5, 5] = np.inf
    mixed = _four_at_once(mats)
    for i in (0, 3):
        assert np.array_equal(mixed[i][0], alone[i][0]) and np.array_equal(mixed[i][1], alone[i][1])
    for i in (1, 2):  # the non-finite entry spreads to its own tridiagonal (the solver refuses it)
        assert not (np.all(np.isfinite(mixed[i][0])) and np.all(np.isfinite(mixed[i][1])))


def _pencils(rng, count, n):
    k = np.empty((count, n, n))
    m = np.empty((count, n, n))
    for i in range(count):
        x = rng.standard_normal((n, n))
        k[i] = x @ x.T + n * np.eye(n)
        y = rng.standard_normal((n, n))
        m[i] = y @ y.T + 0.5 * np.eye(n)
    return k, m


def _solve(k, m, reciprocal, nlow):
    lam = np.empty((len(k), nlow))
    code = np.empty(len(k), dtype=np.int64)
    modal.pencil_lowest_batch(k, m, reciprocal, lam, code)
    return lam, code


@pytest.mark.parametrize("count", [1, 3, 4, 5, 7, 9])
@pytest.mark.parametrize("reciprocal", [False, True])
def test_grouped_items_equal_items_alone(count, reciprocal):
    rng = np.random.default_rng(count)
    k, m = _pencils(rng, count, 14)
    if count >= 3:
        m[1, 3, 3] = -1.0  # M not positive definite (K, with reciprocal, still is)
        k[2, 4, 9] = k[2, 9, 4] = np.nan  # a non-finite off-diagonal entry
    lam, code = _solve(k, m, reciprocal, 5)
    for i in range(count):
        one, one_code = _solve(k[i:i + 1], m[i:i + 1], reciprocal, 5)
        assert code[i] == one_code[0]
        assert np.array_equal(lam[i], one[0], equal_nan=True)
    for i in range(count):
        if count >= 3 and (i == 2 or (i == 1 and not reciprocal)):
            assert code[i] == 2 and np.isnan(lam[i]).all()
            continue
        if count >= 3 and i == 1:  # the reciprocal pencil of an indefinite M: not a physical system's ω²
            continue
        ref = np.sort(np.linalg.eigvals(np.linalg.solve(m[i], k[i])).real)[:5]
        assert code[i] == 0
        assert np.max(np.abs(lam[i] - ref) / np.abs(ref)) < 1e-9


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_a_non_finite_pencil_is_refused(bad):
    rng = np.random.default_rng(5)
    k, m = _pencils(rng, 6, 12)
    k[0, 11, 0] = k[0, 0, 11] = bad  # the last entry a column reads
    m[3, 6, 2] = m[3, 2, 6] = bad
    for reciprocal in (False, True):
        lam, code = _solve(k, m, reciprocal, 3)
        assert code.tolist() == [2, 0, 0, 2, 0, 0]
        assert np.isnan(lam[[0, 3]]).all() and np.isfinite(lam[[1, 2, 4, 5]]).all()
