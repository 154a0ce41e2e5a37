"""Rigid-body inverse dynamics of any described robot along a trajectory: the actuator
efforts that drive the rigid robot (members massless, bodies rigid, gravity +Z) along given
platform poses, rates and accelerations, by the principle of virtual power (thesis Ch. 2:
the actuator torques of (2.58), here without the constraint wrenches).

Conventions (MODEL.md §1): SI units; twists ``[ω; v]`` rotation first, wrenches ``[n; f]``
moment first; Z down, gravity ``g e_z`` with g = 9.81 m/s², so the potential energy is
``V = −Σ_b m_b g z_b`` (z of each centre of mass).  Inside, every twist, acceleration and
wrench is *spatial*: referred to the origin O of F0 (``v_O`` is the velocity of the body's
point passing through O, and the spatial acceleration is ``A = d/dt [ω; v_O]``).

**Platform.**  Poses x (…, k) of the motion type: 3T ``(x, y, z)`` of the TCP, 3T1R also φ
about Z.  Its spatial twist is linear in ẋ, ``V_P = G(x) ẋ``,

    V_P = [ω; v_T − ω × p_T],   A_P = [ω̇; a_T − ω̇ × p_T − ω × v_T],

with p_T, v_T, a_T the TCP's position, velocity and acceleration (ẋ, ẍ's first three) and
ω = φ̇ e_z (3T1R) or 0 (3T).

**Limbs.**  A limb's motion is a product of exponentials ``g = Π_f exp(ξ_f c_f q_v(f))``
(`model.robot.compiled`); with ξ'_f the current twist of factor f (at O) and the factor
rates ``s_f = c_f ξ'_f q̇_v(f)``, the spatial twist of the link after factor f is
``V_f = Σ_{i≤f} s_i``, and since ``d/dt ξ'_f = ad(V_{f−1}) ξ'_f`` (ξ'_f = Ad(g_{<f}) ξ_f)

    A_f = Σ_{i≤f} (c_i ξ'_i q̈_v(i) + ad(V_{i−1}) s_i),   ad([ω; v]) [w; u] = [ω × w; ω × u + v × w],

exact (no finite difference).  At the platform, with the limb's Jacobian ``J = [Σ_{v(f)=v} c_f ξ'_f]``
(6 × n_v, full column rank away from serial singularities):

    q̇ = J⁺ V_P = J⁺ G ẋ,      q̈ = J⁺ (A_P − Σ_f ad(V_{f−1}) s_f)

(J⁺ = (JᵀJ)⁻¹Jᵀ; V_P lies in J's range when the limb can follow the motion type, checked).
So every body b, after n_b factors of its limb, has ``V_b = J_b q̇ = J_b J⁺ G ẋ`` with J_b the
Jacobian of its first n_b factors: a linear function of ẋ, the independent coordinates.

**Virtual power.**  Each body's Newton–Euler wrench at its centre of mass c, minus gravity,

    n_c = I ω̇ + ω × (I ω),   f = m (a_c − g e_z),   a_c = A_v + ω̇ × c + ω × v_c,

referred to O as ``η_b = [n_c + c × f; f]``; the actuators' power must equal the bodies'
power for every admissible motion, ``Σ_a τ_a q̇_a = Σ_b η_b · V_b`` for all ẋ, so with
``q̇_a = A_a ẋ`` (the actuated rows of the limbs' J⁺ G):

    Aᵀ τ = Q,   Q = Gᵀ η_P + Σ_limbs (J⁺ G)ᵀ Σ_{b ∈ limb} J_bᵀ η_b

(the inner sum is the joint-space effort of the limb's bodies as a serial chain).  Where the
actuated freedoms number k (an isoconstrained robot) and A is regular, τ is unique; else
a least-squares τ (minimum norm when over-actuated; the residual ``|Aᵀ τ − Q|`` when
under-actuated) with a `warning`.  τ_a is conjugate to the joint's own variable (power τ q̇):
a torque (N·m) for R, a force (N) for P, applied by the joint's parent on its child.
Then ``Σ_a τ_a q̇_a = d(T + V)/dt`` along the trajectory.

Batched over designs × instants (no loop over instants); an instant that cannot be evaluated
(out of reach, a serial or actuation singularity) is NaN with its reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..inertia import frame_inertia
from .analysis import POSE_SIZE, RobotPosture, as_compiled
from .description import PairJoint, PiJoint
from .kinematics import inverse_kinematics, limb_chain
from .posture import body_motions

__all__ = ["robot_inverse_dynamics", "RobotDynamicsResult", "GRAVITY", "actuated_joints"]

GRAVITY = 9.81  # m/s², along +Z (MODEL.md §1)
_RANK_TOL = 1e-9  # smallest/largest singular value below which a Jacobian is singular
_COMPAT_TOL = 1e-7  # |J J⁺ G − G| / |G| above which a limb cannot follow the platform's motion type


@dataclass(frozen=True)
class RobotDynamicsResult:
    """Inverse dynamics of a batch of designs along trajectories.  Leading axes (nd, n).

    * poses, dposes, ddposes (nd, n, k): the trajectory (m, rad; per s, per s²);
    * q, qd, qdd: per limb (nd, n, n_v): joint variables (rad or m), rates, accelerations;
    * points {body: (nd, n, 3)}: each body's centre of mass (or `ref`, or O when it has
      neither) at the instant (m); twists {body: (nd, n, 6)}: ``[ω; v]`` of that point
      (rad/s, m/s); accelerations {body: (nd, n, 6)}: ``[ω̇; a]`` of it (rad/s², m/s²);
    * actuators: names of the actuated freedoms (a joint's name, ``name.k`` for the k-th of
      several); tau (nd, n, n_a): their efforts (N·m for R, N for P), conjugate to the
      joints' variables; qd_actuated (nd, n, n_a) their rates; power (nd, n) = Σ τ q̇ (W);
    * isoconstrained: n_a equals the platform's k freedoms; warning: why τ is a least-squares
      answer, else None; balance_residual (nd, n): |Aᵀ τ − Q| (N or N·m; 0 but for
      under-actuation);
    * ok, reason (nd, n): every entry that is not ok is NaN and has a reason.
    """

    names: list[str]
    poses: np.ndarray
    dposes: np.ndarray
    ddposes: np.ndarray
    q: list
    qd: list
    qdd: list
    points: dict
    twists: dict
    accelerations: dict
    actuators: list[str]
    tau: np.ndarray
    qd_actuated: np.ndarray
    power: np.ndarray
    isoconstrained: bool
    warning: str | None
    balance_residual: np.ndarray
    ok: np.ndarray
    reason: np.ndarray


def actuated_joints(robot) -> list[tuple[str, int, int]]:
    """The actuated freedoms, in the description's joint order: (name, limb, limb variable).
    Pair joints with an `actuation` (held or with a stiffness), and Π-joints whose hinges on
    one body an actuator holds (`locked_hinges` parent or child: the SMG's proximal joints,
    driven through their hinges)."""
    r = as_compiled(robot)
    out = []
    for ji, j in enumerate(r.spec.joints):
        driven_pi = isinstance(j, PiJoint) and j.locked_hinges in ("parent", "child")
        if (isinstance(j, PairJoint) and j.actuation is not None) or driven_pi:
            ja = r.joints[ji]
            many = len(ja.variables) > 1
            out += [(f"{j.name}.{k + 1}" if many else j.name, ja.limb, v) for k, v in enumerate(ja.variables)]
    return out


def _ad(v, s):
    """ad(V) S for spatial twists (…, 6): [ω × w; ω × u + v × w]."""
    return np.concatenate([np.cross(v[..., :3], s[..., :3]),
                           np.cross(v[..., :3], s[..., 3:]) + np.cross(v[..., 3:], s[..., :3])], -1)


def _trajectory(arr, nd, k, what):
    a = np.asarray(arr, dtype=float)
    if a.ndim == 2:
        a = np.broadcast_to(a, (nd,) + a.shape)
    if a.ndim != 3 or a.shape[0] != nd or a.shape[-1] != k:
        raise ValueError(f"{what}: expected ({nd}, n, {k}) (designs × instants × pose values), got {np.shape(arr)}")
    return a


def _platform_map(motion, pose, dpose, ddpose):
    """G (nd, n, 6, k), V_P and A_P (nd, n, 6) (see the module doc)."""
    p, v, a = pose[..., :3], dpose[..., :3], ddpose[..., :3]
    k = pose.shape[-1]
    g = np.zeros(pose.shape[:-1] + (6, k))
    g[..., 3:, :3] = np.eye(3)
    ez = np.array([0.0, 0.0, 1.0])
    if motion == "3T1R":
        g[..., 2, 3] = 1.0
        g[..., 3:, 3] = -np.cross(ez, p)
        w, dw = dpose[..., 3:4] * ez, ddpose[..., 3:4] * ez
    else:
        w = dw = np.zeros(p.shape)
    vp = np.concatenate([w, v - np.cross(w, p)], -1)
    ap = np.concatenate([dw, a - np.cross(dw, p) - np.cross(w, v)], -1)
    return g, vp, ap


def _pinv(j):
    """Truncated pseudo-inverse (…, n, 6) of J (…, 6, n) and whether J has full column rank."""
    u, s, vt = np.linalg.svd(j, full_matrices=False)
    full = s[..., -1] > _RANK_TOL * s[..., 0]
    keep = s > _RANK_TOL * s[..., :1]
    inv_s = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return np.swapaxes(vt, -1, -2) @ (inv_s[..., :, None] * np.swapaxes(u, -1, -2)), full


def _wrench(mass, inertia, c, vel, acc, gvec):
    """Newton–Euler wrench minus gravity referred to O, η = [n_c + c × f; f], and the COM
    twist [ω; v_c] and acceleration [ω̇; a_c], from the spatial twist and acceleration."""
    w, dw = vel[..., :3], acc[..., :3]
    vc = vel[..., 3:] + np.cross(w, c)
    ac = acc[..., 3:] + np.cross(dw, c) + np.cross(w, vc)
    f = mass[..., None] * (ac - gvec)
    iw = np.einsum("...ij,...j->...i", inertia, w)
    n_c = np.einsum("...ij,...j->...i", inertia, dw) + np.cross(w, iw)
    eta = np.concatenate([n_c + np.cross(c, f), f], -1)
    return eta, np.concatenate([w, vc], -1), np.concatenate([dw, ac], -1)


def robot_inverse_dynamics(robot, poses, dposes, ddposes, gravity: bool = True,
                           posture: RobotPosture | None = None) -> RobotDynamicsResult:
    """The actuator efforts driving the rigid robot along a trajectory (see the module doc).

    robot: a RobotDescription (or a list of them, one structure) or a CompiledRobot with nd
    designs; poses, dposes, ddposes: (nd, n, k) or (n, k) shared, k = 3 (3T: x, y, z of the
    TCP, m) or 4 (3T1R: and φ, rad), with their first and second time derivatives; gravity:
    include g = 9.81 m/s² along +Z; posture: the robot's posture at these poses
    (`model.robot.analysis.robot_posture`), whose inverse kinematics is used instead of solving it
    again.  ValueError for a platform with rotation vectors (motion ``6``), a robot without
    actuated joints, shapes that do not match, or a posture of other poses.
    """
    r = as_compiled(robot)
    motion = r.spec.platform.motion
    if motion not in ("3T", "3T1R"):
        raise ValueError(f"platform.motion: inverse dynamics supports 3T and 3T1R platforms, not {motion!r}")
    k = POSE_SIZE[motion]
    nd = len(r)
    x = _trajectory(poses, nd, k, "poses")
    xd = _trajectory(dposes, nd, k, "dposes")
    xdd = _trajectory(ddposes, nd, k, "ddposes")
    if not (x.shape == xd.shape == xdd.shape):
        raise ValueError(f"poses, dposes, ddposes: shapes differ ({x.shape}, {xd.shape}, {xdd.shape})")
    act = actuated_joints(r)
    if not act:
        raise ValueError("joints: no actuated joint (give the actuated pair joints an `actuation`)")
    n_act = len(act)
    iso = n_act == k

    if posture is None:
        ik = inverse_kinematics(r, x)
        q = [np.where(ik.ok[..., None], qi, 0.0) for qi in ik.q]
    else:
        posture.check(r, x)
        ik, q = posture.ik, posture.q
    finite = np.all(np.isfinite(xd), -1) & np.all(np.isfinite(xdd), -1)
    xd_s, xdd_s = np.where(finite[..., None], xd, 0.0), np.where(finite[..., None], xdd, 0.0)
    gm, vp, ap = _platform_map(motion, x, xd_s, xdd_s)
    motions, _ = body_motions(r, q, x)
    gvec = np.array([0.0, 0.0, GRAVITY if gravity else 0.0])
    platform = r.spec.platform.body

    def body_data(name):
        data = r.bodies[name]
        rot, pos = motions[name]
        home = data["com"] if data["com"] is not None else data["ref"]
        c = np.einsum("...ij,...j->...i", rot, home[:, None, :]) + pos if home is not None else np.zeros(pos.shape)
        mass = np.broadcast_to(data["mass"][:, None], c.shape[:-1])
        if data["com"] is None and np.any(mass != 0):
            raise ValueError(f"bodies: {name!r} has a mass but no `com`")
        inertia = frame_inertia(rot @ data["axes"][:, None], data["inertia"][:, None, :])
        return mass, inertia, c

    points, twists, accels = {}, {}, {}
    m_p, i_p, c_p = body_data(platform)
    eta_p, twists[platform], accels[platform] = _wrench(m_p, i_p, c_p, vp, ap, gvec)
    points[platform] = c_p
    gen_force = np.einsum("...ik,...i->...k", gm, eta_p)  # Q (nd, n, k)

    reason = np.array(ik.reason, dtype=object)
    reason[~finite & (reason == "")] = "non-finite platform rates or accelerations"
    qd_l, qdd_l, jpg_l = [], [], []
    gm_norm = np.linalg.norm(gm, axis=(-2, -1))
    for li, limb in enumerate(r.limbs):
        factors, nv = r.factors[li], r.n_vars[li]
        ch = limb_chain(r, li, q[li], 1)
        sel = np.zeros((len(factors), nv))
        for i, f in enumerate(factors):
            sel[i, f.var] = 1.0
        coef = np.array([f.coef for f in factors])
        cols = ch.twists * coef[:, None]  # c_f ξ'_f (nd, n, nf, 6)
        jcum = np.cumsum(cols[..., :, :, None] * sel[:, None, :], axis=-3)  # (nd, n, nf, 6, nv)
        jac = jcum[..., -1, :, :]
        jp, full = _pinv(jac)
        jpg = jp @ gm  # (nd, n, nv, k)
        compat = np.linalg.norm(jac @ jpg - gm, axis=(-2, -1)) <= _COMPAT_TOL * gm_norm
        qd = np.einsum("...vk,...k->...v", jpg, xd_s)
        s_f = cols * (qd @ sel.T)[..., None]  # factor rates (nd, n, nf, 6)
        v_cum = np.cumsum(s_f, axis=-2)
        bias = _ad(v_cum - s_f, s_f)  # ad(V_{f−1}) s_f
        qdd = np.einsum("...vi,...i->...v", jp, ap - bias.sum(-2))
        a_cum = np.cumsum(cols * (qdd @ sel.T)[..., None] + bias, axis=-2)
        bad = ~full & (reason == "")
        reason[bad] = f"limb {li + 1} at a serial singularity (its joint rates are not determined by the platform's)"
        bad = ~compat & (reason == "")
        reason[bad] = f"limb {li + 1} cannot follow the platform's {motion} motion at this posture"
        effort = np.zeros(qd.shape)  # Σ_b J_bᵀ η_b of the limb's bodies (nd, n, nv)
        for ji, name in zip(limb.joints, limb.bodies):
            ja = r.joints[ji]
            n_b = ja.first + ja.count  # factors from the ground to the body
            mass, inertia, c = body_data(name)
            if n_b == 0:  # fixed to the ground
                vel = acc = np.zeros(c.shape[:-1] + (6,))
                jb = np.zeros(c.shape[:-1] + (6, nv))
            else:
                vel, acc, jb = v_cum[..., n_b - 1, :], a_cum[..., n_b - 1, :], jcum[..., n_b - 1, :, :]
            eta, twists[name], accels[name] = _wrench(mass, inertia, c, vel, acc, gvec)
            points[name] = c
            effort += np.einsum("...iv,...i->...v", jb, eta)
        gen_force += np.einsum("...vk,...v->...k", jpg, effort)
        qd_l.append(qd)
        qdd_l.append(qdd)
        jpg_l.append(jpg)

    amat = np.stack([jpg_l[li][..., v, :] for _, li, v in act], -2)  # q̇_a = A ẋ: (nd, n, n_act, k)
    qd_act = np.stack([qd_l[li][..., v] for _, li, v in act], -1)
    at = np.swapaxes(amat, -1, -2)  # (nd, n, k, n_act)
    sv = np.linalg.svd(amat, compute_uv=False)
    regular = sv[..., -1] > _RANK_TOL * sv[..., 0]
    if iso:
        tau = np.linalg.solve(np.where(regular[..., None, None], at, np.eye(k)), gen_force[..., None])[..., 0]
        warning = None
        bad = ~regular & (reason == "")
        reason[bad] = ("actuation singularity: the actuators' rates and the platform's are not one-to-one "
                       "(A = ∂ρ/∂x singular or unbounded)")
    else:
        tau = np.einsum("...ak,...k->...a", np.linalg.pinv(at), gen_force)
        kind = "over-actuated (redundant actuation): the minimum-norm τ of many" if n_act > k else \
            "under-actuated: no τ balances every motion; the least-squares τ, its residual in balance_residual"
        warning = (f"not isoconstrained: {n_act} actuated freedoms ({', '.join(a[0] for a in act)}) for a {motion} "
                   f"platform's {k}; {kind}")
    residual = np.linalg.norm(np.einsum("...ka,...a->...k", at, tau) - gen_force, axis=-1)
    ok = reason == ""
    reason = np.where(ok, "", reason).astype(object)

    def nan(a):
        return np.where(ok.reshape(ok.shape + (1,) * (a.ndim - ok.ndim)), a, np.nan)

    return RobotDynamicsResult(
        r.names, x, xd, xdd,
        [nan(np.where(ik.ok[..., None], qi, np.nan)) for qi in ik.q], [nan(a) for a in qd_l], [nan(a) for a in qdd_l],
        {n: nan(a) for n, a in points.items()}, {n: nan(a) for n, a in twists.items()},
        {n: nan(a) for n, a in accels.items()}, [a[0] for a in act], nan(tau), nan(qd_act),
        nan(np.sum(tau * qd_act, -1)), iso, warning, nan(residual), ok, reason)
