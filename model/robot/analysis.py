"""Analyses of any described robot, batched over designs × poses, on the one engine: the 6×6
at the TCP and its indices (MODEL.md §5), the natural frequencies in the coordinates that
carry inertia, the test cycle (MODEL.md §7; without rotation for a platform that cannot turn).

Every pose that cannot be evaluated (out of reach, a mechanism) keeps NaN with a reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cycle import sampled_profile, shared_poses
from ..inertia import squared_frequencies
from ..kernels import kernels_enabled
from ..stiffness_indices import CartesianStiffnessResult, stiffness_indices
from ..structure import UNHELD_REASON, describe_mechanism, frequencies_from_eigenvalues, unheld
from .compiled import CompiledRobot, compile_robot
from .description import RobotDescription
from .kinematics import IKResult, inverse_kinematics
from .posture import robot_structure

__all__ = ["RobotStiffnessResult", "RobotFrequencyResult", "RobotPosture", "robot_stiffness", "robot_frequencies",
           "robot_posture", "robot_poses", "robot_cycle_poses", "robot_cycle_trajectory", "as_compiled", "POSE_SIZE"]

POSE_SIZE = {"3T": 3, "3T1R": 4, "6": 6}


def as_compiled(robot) -> CompiledRobot:
    if isinstance(robot, CompiledRobot):
        return robot
    return compile_robot(robot if isinstance(robot, RobotDescription) else list(robot))


def robot_cycle_poses(robot: CompiledRobot, n: int) -> np.ndarray:
    """The cycle relative to each design's reference pose: (nd, n, k); x = x_ref,
    y = y_ref + y(t), z = z_ref − 0.025 w(t), and for 3T1R φ = φ_ref + ψ(t)/ρ (ρ the platform's
    `cycle_rotation_ratio`)."""
    prof = sampled_profile(n)
    ref = robot.reference_pose[:, None, :]
    out = np.broadcast_to(ref, (ref.shape[0], n, ref.shape[-1])).copy()
    out[..., 1] += prof.y
    out[..., 2] -= 0.025 * prof.w
    if robot.spec.platform.motion == "3T1R":
        out[..., 3] += prof.psi / robot.cycle_rotation_ratio[:, None]
    return out


def robot_cycle_trajectory(robot: CompiledRobot, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cycle's poses of :func:`robot_cycle_poses` and their exact first and second time
    derivatives: three (nd, n, k) arrays (m, rad; /s; /s²)."""
    prof = sampled_profile(n)
    x = robot_cycle_poses(robot, n)
    xd, xdd = np.zeros_like(x), np.zeros_like(x)
    xd[..., 1], xdd[..., 1] = prof.dy, prof.d2y
    xd[..., 2], xdd[..., 2] = -0.025 * prof.dw, -0.025 * prof.d2w
    if robot.spec.platform.motion == "3T1R":
        rho = robot.cycle_rotation_ratio[:, None]
        xd[..., 3], xdd[..., 3] = prof.dpsi / rho, prof.d2psi / rho
    return x, xd, xdd


def robot_poses(robot: CompiledRobot, poses=None, cycle: int | None = None) -> np.ndarray:
    """Poses (nd, n_poses, k) of the platform's motion type: given (shared or per design), the
    cycle's, or the reference pose.  A 3T robot's fourth value, if given, must be 0."""
    k = POSE_SIZE[robot.spec.platform.motion]
    if cycle is not None:
        return robot_cycle_poses(robot, cycle)
    if poses is None:
        return robot.reference_pose[:, None, :k]
    p = np.asarray(poses, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.shape[-1] == 4 and k == 3:
        if np.any(p[..., 3] != 0):
            raise ValueError("poses: this platform does not rotate; a fourth value (φ) must be 0")
        p = p[..., :3]
    if p.shape[-1] != k:
        raise ValueError(f"poses: a {robot.spec.platform.motion} pose has {k} values, got {p.shape[-1]}")
    return shared_poses(p, len(robot)) if p.ndim == 2 else p


class RobotPosture:
    """Designs at poses, for the analyses that share them: the poses (nd, n, k), each limb's
    variables there (:func:`inverse_kinematics`) and the structure of the posture
    (:func:`robot_structure`, bodies with their inertia), built once on first use.  Given to
    :func:`robot_stiffness`, :func:`robot_frequencies`, `robot_inverse_dynamics` and
    `robot_member_stresses` at the same poses, each computes what it did alone from the same
    kinematics and structure (a population's evaluation solves the inverse kinematics of each
    pose set once).  The poses are the posture's own copy, read-only; treat the rest as
    read-only too."""

    def __init__(self, robot: CompiledRobot, poses: np.ndarray):
        self.robot = robot
        self.poses = np.array(poses, dtype=float)  # its own, read-only: the caller's may change
        self.poses.flags.writeable = False
        self.ik: IKResult = inverse_kinematics(robot, poses)
        #: the limb variables with 0 where the pose is out of reach (as the structure is built)
        self.q = [np.where(self.ik.ok[..., None], qi, 0.0) for qi in self.ik.q]
        self._structure = None
        self._forms = None

    @property
    def structure(self):
        if self._structure is None:
            self._structure = robot_structure(self.robot, self.q, self.poses)
        return self._structure

    def forms(self):
        """The structure's Hessian by the compiled kernels, `Structure.compiled_forms()`, computed
        once: what the member stresses solve with, and the 6×6's condensation starts from once
        it is there (:meth:`cartesian_stiffness`)."""
        if self._forms is None:
            self._forms = self.structure.compiled_forms()
        return self._forms

    def cartesian_stiffness(self, body: str):
        """`Structure.cartesian_stiffness` of the posture's structure, from its Hessian when
        :meth:`forms` has computed it (an analysis that needs the whole Hessian comes first), by
        the chunked condensation otherwise."""
        return self.structure.cartesian_stiffness(body, forms=self._forms)

    def check(self, robot: CompiledRobot, poses=None) -> None:
        """ValueError unless this posture is of `robot` (the same compiled designs) at `poses`."""
        if robot is not self.robot:
            raise ValueError("posture: computed for another robot (give the analysis the compiled robot the "
                             "posture was made for, posture.robot)")
        if poses is not None and not (np.shape(poses) == self.poses.shape
                                      and np.array_equal(poses, self.poses, equal_nan=True)):
            raise ValueError("posture: computed at other poses")


def robot_posture(robot, poses=None, *, cycle: int | None = None) -> RobotPosture:
    """The designs' posture at poses (as :func:`robot_poses`: given, the cycle's, or the
    reference pose) for the analyses to share (see :class:`RobotPosture`)."""
    r = as_compiled(robot)
    return RobotPosture(r, robot_poses(r, poses, cycle))


def _posture_of(robot, poses, cycle, posture) -> tuple[CompiledRobot, RobotPosture | None]:
    """(the compiled robot, the given posture checked against it) for the analyses."""
    if posture is None:
        return as_compiled(robot), None
    if poses is not None or cycle is not None:
        raise ValueError("posture: give the poses (or the cycle) or a posture, not both")
    posture.check(robot)
    return posture.robot, posture


@dataclass(frozen=True)
class RobotStiffnessResult(CartesianStiffnessResult):
    """Leading axes (n_designs, n_poses): poses, K (…, 6, 6) at the TCP, indices, q per limb,
    idle freedoms left out, ok, reason (as the families' results)."""

    q: list
    idle: np.ndarray
    ok: np.ndarray
    reason: np.ndarray


def robot_stiffness(robot, poses=None, *, cycle: int | None = None,
                    posture: RobotPosture | None = None) -> RobotStiffnessResult:
    """The 6×6 at the TCP and its indices for described robots at poses (or at a shared
    `posture`, :func:`robot_posture`)."""
    r, posture = _posture_of(robot, poses, cycle, posture)
    if posture is None:
        p = robot_poses(r, poses, cycle)
        ik = inverse_kinematics(r, p)
        st = robot_structure(r, [np.where(ik.ok[..., None], qi, 0.0) for qi in ik.q], p, inertia=False)
    else:
        p, ik, st = posture.poses, posture.ik, posture.structure
    k, idle = st.cartesian_stiffness(r.spec.platform.body) if posture is None else \
        posture.cartesian_stiffness(r.spec.platform.body)
    k = np.broadcast_to(k, p.shape[:-1] + (6, 6))
    finite = np.all(np.isfinite(k), axis=(-1, -2))
    ok = ik.ok & finite
    reason = np.array(ik.reason, dtype=object)
    if np.any(ik.ok & ~finite):
        asm, _ = st.assembly()
        h = np.broadcast_to(asm.hessian(), ok.shape + (asm.size, asm.size))
        keep = asm.indices(r.spec.platform.body)
        for idx in np.argwhere(ik.ok & ~finite):
            reason[tuple(idx)] = describe_mechanism(h[tuple(idx)], keep, asm.names, asm.sizes)
    loose = ok & unheld(k)
    reason = np.where(loose, UNHELD_REASON, reason).astype(object)
    ok &= ~loose
    k = np.where(ok[..., None, None], k, np.nan)
    ind = stiffness_indices(k)
    idle = np.broadcast_to(idle, ok.shape + idle.shape[-1:]).sum(-1) if idle.shape[-1] else np.zeros(ok.shape, int)
    return RobotStiffnessResult(r.names, p, k, ind.kappa_t, ind.kappa_r, ind.lambda_min_k22, ind.lambda_min_k11,
                                [np.where(ok[..., None], qi, np.nan) for qi in ik.q], idle, ok, reason)


@dataclass(frozen=True)
class RobotFrequencyResult:
    """frequencies_hz (n_designs, n_poses, n) lowest first, n the coordinates that carry
    inertia (named in `coordinates`); ok, reason."""

    names: list[str]
    poses: np.ndarray
    frequencies_hz: np.ndarray
    coordinates: list[str]
    ok: np.ndarray
    reason: np.ndarray


def robot_frequencies(robot, poses=None, *, cycle: int | None = None, lumped: bool = False,
                      n: int | None = None, posture: RobotPosture | None = None) -> RobotFrequencyResult:
    """Natural frequencies ``K v = ω² M v`` (4.12) (Hz) at poses; massless members (or half of each
    member's mass lumped at each end with `lumped`).

    n: only the n lowest (n_designs, n_poses, n), between 1 and the number of coordinates that carry
    inertia; by the compiled pencil solver (:func:`model.kernels.modal.pencil_lowest_batch`: the
    reciprocal pencil ``M v = μ K v`` as :func:`model.inertia.squared_frequencies`, K's Cholesky
    factor, Householder, the extreme μ alone by dqds) unless ``SMG_KERNELS=numpy``; equal to the
    first n of the full spectrum (the NumPy reference).  posture: a shared one
    (:func:`robot_posture`) instead of poses or the cycle."""
    if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1):
        raise ValueError(f"n: a whole number of frequencies, at least 1, got {n!r}")
    r, posture = _posture_of(robot, poses, cycle, posture)
    if posture is None:
        p = robot_poses(r, poses, cycle)
        ik = inverse_kinematics(r, p)
        st = robot_structure(r, [np.where(ik.ok[..., None], qi, 0.0) for qi in ik.q], p)
    else:
        p, ik, st = posture.poses, posture.ik, posture.structure
    k, m, names = st.stiffness_and_mass(lumped)
    size = k.shape[-1]
    if n is not None and int(n) > size:
        raise ValueError(f"n: between 1 and {size} (the coordinates that carry inertia), got {n}")
    width = size if n is None else int(n)
    k = np.broadcast_to(k, p.shape[:-1] + k.shape[-2:])
    m = np.broadcast_to(m, p.shape[:-1] + m.shape[-2:])
    ok = ik.ok & np.all(np.isfinite(k), axis=(-1, -2))
    eye = np.eye(size)
    kk, mm = np.where(ok[..., None, None], k, eye), np.where(ok[..., None, None], m, eye)
    if n is not None and kernels_enabled():
        lam, solved = _lowest_compiled(kk, mm, width)
        ok &= solved
    else:
        lam = squared_frequencies(kk, mm)[..., :width]
    freq = frequencies_from_eigenvalues(lam)
    reason = np.where(ik.ok, np.where(ok, "", "singular stiffness (a mechanism)"), ik.reason).astype(object)
    return RobotFrequencyResult(r.names, p, np.where(ok[..., None], freq, np.nan), names, ok, reason)


def _lowest_compiled(k, m, width: int) -> tuple[np.ndarray, np.ndarray]:
    """The `width` lowest ω² of the pencils k, m (…, s, s), compiled: (lam (…, width) ascending,
    +inf in massless directions; solved (…,): K positive definite)."""
    from ..kernels.modal import pencil_lowest_batch

    shape, size = k.shape[:-2], k.shape[-1]
    kf = np.ascontiguousarray(k, dtype=float).reshape(-1, size, size)
    mf = np.ascontiguousarray(m, dtype=float).reshape(-1, size, size)
    lam = np.empty((kf.shape[0], width))
    code = np.empty(kf.shape[0], dtype=np.int64)
    pencil_lowest_batch(kf, mf, True, lam, code)
    return lam.reshape(shape + (width,)), (code == 0).reshape(shape)
