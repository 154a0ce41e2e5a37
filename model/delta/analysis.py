"""The Delta's analyses (DELTA.md §4), batched over designs × poses, on the one engine:
the 6×6 at the TCP and its indices (MODEL.md §5), the 24 natural frequencies, the test
cycle without rotation (MODEL.md §7), the moving mass.

Every pose that cannot be evaluated (out of reach, a mechanism) keeps NaN with a reason.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..cycle import cycle_profile, cycle_times, shared_poses
from ..inertia import FrequencyResult, generalized_eigh, squared_frequencies
from ..kernels import kernels_enabled
from ..kernels.delta import delta_stiffness_batch
from ..kernels.indices import indices_batch
from ..stiffness_indices import CartesianStiffnessResult, stiffness_indices
from ..structure import UNHELD_REASON, describe_mechanism, frequencies_from_eigenvalues, unheld
from .design import DeltaDesign
from .fast import delta_cartesian_stiffness
from .kinematics import inverse_kinematics, limb_axes
from .structure import ELBOWS, PLATFORM, DeltaBatch, delta_structure

__all__ = ["DeltaStiffnessResult", "delta_stiffness", "delta_frequencies",
           "delta_cycle_poses", "delta_moving_mass", "as_delta_batch", "delta_poses"]


def as_delta_batch(designs) -> DeltaBatch:
    if isinstance(designs, DeltaBatch):
        return designs
    return DeltaBatch.from_designs([designs] if isinstance(designs, DeltaDesign) else list(designs))


def delta_cycle_poses(reference_pose, n: int) -> np.ndarray:
    """TCP positions along the MODEL.md §7 cycle without rotation: x = x_ref,
    y = y_ref + y(t), z = z_ref − 0.025 w(t); reference_pose (..., 3) → (..., n, 3)."""
    prof = cycle_profile(cycle_times(n))
    ref = np.asarray(reference_pose, dtype=float)[..., None, :]
    out = np.broadcast_to(ref, ref.shape[:-2] + (n, 3)).copy()
    out[..., 1] += prof.y
    out[..., 2] -= 0.025 * prof.w
    return out


def delta_poses(b: DeltaBatch, poses=None, cycle: int | None = None) -> np.ndarray:
    """Poses (n_designs, n_poses, 3): given (shared (n, 3) or per design (nd, n, 3), a fourth
    value must be 0), the cycle's, or the reference pose."""
    nd = len(b)
    if cycle is not None:
        return delta_cycle_poses(b.reference_pose, cycle)
    if poses is None:
        return b.reference_pose[:, None, :]
    p = np.asarray(poses, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.shape[-1] == 4:
        if np.any(p[..., 3] != 0):
            raise ValueError("poses: a Delta's platform does not rotate; a fourth value (φ) must be 0")
        p = p[..., :3]
    if p.shape[-1] != 3:
        raise ValueError(f"poses: expected (x, y, z) per pose, got shape {p.shape}")
    return shared_poses(p, nd) if p.ndim == 2 else p


@dataclass(frozen=True)
class DeltaStiffnessResult(CartesianStiffnessResult):
    """Leading axes (n_designs, n_poses): poses (…, 3) m; K (…, 6, 6) SAD [θ; δ_P] → wrench
    [n_P; f] in F0 at the TCP; kappa_t (N), kappa_r (N·m), lambda_min_k22 (N/m),
    lambda_min_k11 (N·m/rad); theta (…, 3) upper-arm angles (rad, from the horizontal,
    positive down); idle (…) idle freedoms left out (two per bar pair: six); ok, reason."""

    theta: np.ndarray
    idle: np.ndarray
    ok: np.ndarray
    reason: np.ndarray


def _mechanism_reasons(structure, bad, reason) -> None:
    """Name the unrestrained coordinate of each `bad` item (a singular condensation)."""
    asm, _ = structure.assembly()
    h = np.broadcast_to(asm.hessian(), bad.shape + (asm.size, asm.size))
    keep = asm.indices(PLATFORM)
    for idx in np.argwhere(bad):
        item = tuple(idx)
        reason[item] = describe_mechanism(h[item], keep, asm.names, asm.sizes)


_OUT_OF_REACH = "pose out of reach (an upper arm and its bars cannot close the loop)"
_PACKS: dict[int, tuple[weakref.ref, np.ndarray]] = {}
_AXES = tuple(np.ascontiguousarray(a) for a in limb_axes())


def _packed(b: DeltaBatch) -> np.ndarray:
    """The batch's rows for the compiled kernel (`model.kernels.delta.DGEO_FIELDS`), (nd, 12),
    built once per batch object (kept while the batch lives)."""
    hit = _PACKS.get(id(b))
    if hit is not None and hit[0]() is b:
        return hit[1]
    g, nd = b.geometry, len(b)
    cols = [g.base_radius, g.upper_arm, g.forearm, g.bar_spacing, g.platform_radius, g.tool_offset,
            b.arm.ea, b.arm.gj, b.arm.ei_n, b.arm.ei_p, b.bar.ea, b.actuator]
    rows = np.ascontiguousarray(np.column_stack([np.broadcast_to(np.asarray(c, dtype=float), (nd,)) for c in cols]))
    key = id(b)
    _PACKS[key] = (weakref.ref(b, lambda _, k=key: _PACKS.pop(k, None)), rows)
    return rows


def _delta_stiffness_compiled(b: DeltaBatch, p: np.ndarray) -> DeltaStiffnessResult:
    """`delta_stiffness` by the compiled kernel :func:`model.kernels.delta.delta_stiffness_batch`."""
    nd, npose = p.shape[:2]
    pk = p[:1] if nd > 1 and p.strides[0] == 0 else p  # poses shared by every design
    pk = np.ascontiguousarray(pk, dtype=float)
    k = np.empty((nd, npose, 6, 6))
    theta = np.empty((nd, npose, 3))
    scal = np.empty((nd, npose, 4))
    code = np.empty((nd, npose), dtype=np.int64)
    delta_stiffness_batch(_packed(b), _AXES[0], _AXES[1], pk, k, theta, code)
    indices_batch(k.reshape((-1, 6, 6)), scal.reshape((-1, 4)))
    ok = code == 0
    if ok.all():
        reason = np.full((nd, npose), "", dtype=object)
    else:
        reason = np.array(["", _OUT_OF_REACH, "", UNHELD_REASON], dtype=object)[code]
        mech = code == 2
        if mech.any():  # name the unrestrained coordinate (the reference's description)
            bb = b.with_pose_axes(1)
            th, reach = inverse_kinematics(bb.geometry, p)
            _mechanism_reasons(delta_structure(bb, p, np.where(reach[..., None], th, 0.0)), mech, reason)
    return DeltaStiffnessResult(b.names, p, k, scal[..., 0], scal[..., 1], scal[..., 2], scal[..., 3], theta,
                                np.full(ok.shape, 6), ok, reason)


def delta_stiffness(designs, poses=None, *, cycle: int | None = None) -> DeltaStiffnessResult:
    """The 6×6 at the TCP and its indices for Delta designs at poses (see `delta_poses`):
    compiled (:mod:`model.kernels.delta`) unless ``SMG_KERNELS=numpy`` selects the NumPy
    reference below."""
    b = as_delta_batch(designs)
    p = delta_poses(b, poses, cycle)
    if kernels_enabled():
        return _delta_stiffness_compiled(b, p)
    bb = b.with_pose_axes(1)
    theta, reach = inverse_kinematics(bb.geometry, p)
    safe = np.where(reach[..., None], theta, 0.0)
    k, _ = delta_cartesian_stiffness(bb, p, safe)  # the fast path (= the generic structure's, tested)
    k = np.broadcast_to(k, p.shape[:-1] + (6, 6))
    finite = np.all(np.isfinite(k), axis=(-1, -2))
    ok = reach & finite
    reason = np.full(ok.shape, "", dtype=object)
    reason[~reach] = _OUT_OF_REACH
    if np.any(reach & ~finite):
        _mechanism_reasons(delta_structure(bb, p, safe), reach & ~finite, reason)
    idle = np.full(ok.shape, 6)  # each bar's spin about its own axis
    loose = ok & unheld(k)
    reason = np.where(loose, UNHELD_REASON, reason).astype(object)
    ok &= ~loose
    k = np.where(ok[..., None, None], k, np.nan)
    ind = stiffness_indices(k)
    return DeltaStiffnessResult(b.names, p, k, ind.kappa_t, ind.kappa_r, ind.lambda_min_k22, ind.lambda_min_k11,
                                np.where(ok[..., None], theta, np.nan), idle, ok, reason)


_SINGULAR_FREQ = "singular stiffness (a mechanism)"


def _dmass(b: DeltaBatch) -> np.ndarray:
    """The batch's inertia rows for :func:`model.kernels.modal.delta_modal_batch` (`DMASS_FIELDS`), (nd, 16)."""
    nd = len(b)
    col = lambda x: np.broadcast_to(np.asarray(x, dtype=float), (nd,))  # noqa: E731
    vec = lambda x: np.broadcast_to(np.asarray(x, dtype=float), (nd, 3))  # noqa: E731
    return np.ascontiguousarray(np.column_stack([
        col(b.elbow_mass), vec(b.elbow_com), vec(b.elbow_inertia), col(b.platform_mass), vec(b.platform_com),
        vec(b.platform_inertia), col(b.arm.mass_per_length * np.asarray(b.geometry.upper_arm)),
        col(b.bar.mass_per_length * np.asarray(b.geometry.forearm))]))


def _delta_frequencies_compiled(b: DeltaBatch, p: np.ndarray, lumped: bool, n: int) -> FrequencyResult | None:
    """The `n` lowest frequencies by :func:`model.kernels.modal.delta_modal_batch`; None when the
    reference keeps other coordinates than the 24 (massless elbows or platform: condensed there)."""
    from ..kernels.modal import MASSLESS_TOL, delta_modal_batch

    nd, npose = p.shape[:2]
    pk = p[:1] if nd > 1 and p.strides[0] == 0 else p  # poses shared by every design
    pk = np.ascontiguousarray(pk, dtype=float)
    lam = np.empty((nd, npose, n))
    code = np.empty((nd, npose), dtype=np.int64)
    mdiag = np.empty((nd, npose, 2))
    delta_modal_batch(_packed(b), _dmass(b), _AXES[0], _AXES[1], pk, bool(lumped), lam, code, mdiag)
    top = mdiag.max(axis=(0, 1))
    if not (top.size and np.all(top > MASSLESS_TOL * max(float(top.max()), 1e-300))):
        return None  # a group without inertia: the reference condenses it
    ok = code == 0
    if ok.all():
        reason = np.full((nd, npose), "", dtype=object)
    else:
        reason = np.array(["", _OUT_OF_REACH, _SINGULAR_FREQ], dtype=object)[code]
    return FrequencyResult(b.names, p, frequencies_from_eigenvalues(lam), None, ok, reason)


def delta_frequencies(designs, poses=None, *, cycle: int | None = None, lumped: bool = False,
                      modes: bool = False, n: int | None = None) -> FrequencyResult:
    """Natural frequencies ``K v = ω² M v`` (4.12) (massless members, or half of each member's mass
    lumped at each end with `lumped`), in Hz, at poses (see `delta_poses`): 24 per pose, in
    the coordinates of the three elbow bodies (SAD at E_k) and the platform (at P).

    n: only the n lowest (n_designs, n_poses, n), by the compiled kernel
    :func:`model.kernels.delta_modal_batch <model.kernels.modal.delta_modal_batch>` (K and M assembled
    per design-pose, the reciprocal pencil reduced by a Cholesky factor of K) unless ``SMG_KERNELS=numpy``
    or `modes`; equal to the first n of the full spectrum (the NumPy reference below)."""
    b = as_delta_batch(designs)
    p = delta_poses(b, poses, cycle)
    if n is not None:
        if not 1 <= int(n) <= 24:
            raise ValueError(f"n: between 1 and 24, got {n}")
        n = int(n)
        if kernels_enabled() and not modes:
            out = _delta_frequencies_compiled(b, p, lumped, n)
            if out is not None and out.frequencies_hz.shape[-1] == n:
                return out
        full = delta_frequencies(b, p, lumped=lumped, modes=modes)
        return FrequencyResult(full.names, full.poses, full.frequencies_hz[..., :n],
                               None if full.modes is None else full.modes[..., :n], full.ok, full.reason)
    bb = b.with_pose_axes(1)
    theta, reach = inverse_kinematics(bb.geometry, p)
    st = delta_structure(bb, p, np.where(reach[..., None], theta, 0.0))
    k, m, names = st.stiffness_and_mass(lumped)
    assert names == [*ELBOWS, PLATFORM]
    k = np.broadcast_to(k, p.shape[:-1] + k.shape[-2:])
    m = np.broadcast_to(m, p.shape[:-1] + m.shape[-2:])
    ok = reach & np.all(np.isfinite(k), axis=(-1, -2))
    eye = np.eye(k.shape[-1])
    kk, mm = np.where(ok[..., None, None], k, eye), np.where(ok[..., None, None], m, eye)
    lam, vec = generalized_eigh(kk, mm, True) if modes else (squared_frequencies(kk, mm), None)
    freq = frequencies_from_eigenvalues(lam)
    reason = np.where(reach, np.where(ok, "", _SINGULAR_FREQ), _OUT_OF_REACH).astype(object)
    return FrequencyResult(b.names, p, np.where(ok[..., None], freq, np.nan),
                           None if vec is None else np.where(ok[..., None, None], vec, np.nan), ok, reason)


def delta_moving_mass(design: DeltaDesign) -> dict[str, float]:
    """Moving masses (kg): elbows, platform, members (arms and bars), total."""
    b = as_delta_batch(design)
    arms = 3 * float(b.arm.mass_per_length[0] * b.geometry.upper_arm[0])
    bars = 6 * float(b.bar.mass_per_length[0] * b.geometry.forearm[0])
    elbows, platform = 3 * float(b.elbow_mass[0]), float(b.platform_mass[0])
    return {"elbows": elbows, "platform": platform, "upper_arms": arms, "bars": bars,
            "total": elbows + platform + arms + bars}
