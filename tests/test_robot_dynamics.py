"""Rigid-body inverse dynamics of described robots (`model.robot.dynamics`), checked against
quantities computed from body *positions* only: every body's pose comes from an independent
product of exponentials (`exp_twist` of the compiled home twists, composed here) at the limb
variables of inverse kinematics; velocities by finite differences of those positions in time;
the potential V = −Σ m g z_com (Z down, gravity +Z, MODEL.md §1).
"""

from __future__ import annotations

import numpy as np
import pytest

from model.cycle import LIFT_Z, PERIOD, cycle_profile, cycle_times
from model.robot.analysis import as_compiled, robot_cycle_poses
from model.robot.description import PairJoint, RobotDescription
from model.robot.dynamics import robot_inverse_dynamics
from model.robot.kinematics import exp_twist, inverse_kinematics
from model.robots import any_preset, as_description
from model.smg.design import preset

G = 9.81


def _col(a, ndim):
    """A per-design array (nd, …trailing) shaped to broadcast over batch axes: (nd, 1, …, trailing)."""
    a = np.asarray(a)
    return a.reshape(a.shape[:1] + (1,) * (ndim - a.ndim) + a.shape[1:])


def _robot(name):
    return as_compiled(as_description(any_preset(name)))


def _cycle_poses_at(r, t, rho=2.0):
    """The MODEL.md §7 cycle at any times t (m,): poses and their first and second derivatives
    (nd, m, k), as robot_cycle_poses builds them (checked against it in the tests)."""
    pr = cycle_profile(t)
    ref = r.reference_pose[:, None, :]
    nd, k = ref.shape[0], ref.shape[-1]
    x = np.broadcast_to(ref, (nd, len(t), k)).copy()
    xd, xdd = np.zeros_like(x), np.zeros_like(x)
    x[..., 1] += pr.y
    x[..., 2] -= LIFT_Z * pr.w
    xd[..., 1], xdd[..., 1] = pr.dy, pr.d2y
    xd[..., 2], xdd[..., 2] = -LIFT_Z * pr.dw, -LIFT_Z * pr.d2w
    if k == 4:
        x[..., 3] += pr.psi / rho
        xd[..., 3], xdd[..., 3] = pr.dpsi / rho, pr.d2psi / rho
    return x, xd, xdd


def _frames(r, q):
    """{body: (R (nd, m, 3, 3), p (nd, m, 3))} by composing exp(ξ_f c_f q) over each limb's factors
    (the body after its joint toward the ground: the first `first + count` factors)."""
    out = {}
    for li, limb in enumerate(r.limbs):
        rot = np.broadcast_to(np.eye(3), q[li].shape[:-1] + (3, 3))
        pos = np.zeros(q[li].shape[:-1] + (3,))
        after = [(rot, pos)]
        for f in r.factors[li]:
            tw = np.broadcast_to(_col(f.twist, pos.ndim), pos.shape[:-1] + (6,))
            er, ep = exp_twist(tw, f.coef * q[li][..., f.var])
            rot, pos = rot @ er, np.einsum("...ij,...j->...i", rot, ep) + pos
            after.append((rot, pos))
        for ji, name in zip(limb.joints, limb.bodies + (r.spec.platform.body,)):
            ja = r.joints[ji]
            out[name] = after[-1] if name == r.spec.platform.body else after[ja.first + ja.count]
    return out


def _com_and_rot(r, poses):
    """Each massive body's centre of mass (nd, m, 3) and rotation from home (nd, m, 3, 3) at poses."""
    ik = inverse_kinematics(r, poses)
    assert ik.ok.all()
    fr = _frames(r, ik.q)
    out = {}
    for name, b in r.bodies.items():
        if b["com"] is None:
            assert np.all(b["mass"] == 0) and np.all(b["inertia"] == 0)
            continue
        rot, pos = fr[name]
        out[name] = (np.einsum("...ij,...j->...i", rot, _col(b["com"], pos.ndim)) + pos, rot)
    return out


def _potential(r, poses):
    return sum(-_col(r.bodies[n]["mass"], c.ndim - 1) * G * c[..., 2] for n, (c, _) in _com_and_rot(r, poses).items())


def _energy(r, t, h=1e-5):
    """T + V (nd, m) at times t of the cycle, T from positions alone: second-order differences
    (centred inside, one-sided at the ends of [0, 0.5]) of the centres of mass and rotations."""
    t = np.asarray(t, dtype=float)
    lo, hi = t - h < 0, t + h > PERIOD
    offs = np.where(lo[:, None], [0, 1, 2], np.where(hi[:, None], [-2, -1, 0], [-1, 0, 1])) * h
    wts = np.where(lo[:, None], [-3, 4, -1], np.where(hi[:, None], [1, -4, 3], [-1, 0, 1])) / (2 * h)
    at = np.where(lo, 0, np.where(hi, 2, 1))
    tt = (t[:, None] + offs).ravel()
    x, _, _ = _cycle_poses_at(r, tt)
    nd, m = x.shape[0], len(t)
    energy = np.zeros((nd, m))
    for name, (c, rot) in _com_and_rot(r, x).items():
        b = r.bodies[name]
        c, rot = c.reshape(nd, m, 3, 3), rot.reshape(nd, m, 3, 3, 3)
        v = np.einsum("...s,...si->...i", wts, c)
        r0 = np.take_along_axis(rot, at[None, :, None, None, None], 2)[:, :, 0]
        c0 = np.take_along_axis(c, at[None, :, None, None], 2)[:, :, 0]
        wmat = np.einsum("...s,...sij->...ij", wts, rot) @ np.swapaxes(r0, -1, -2)  # Ṙ Rᵀ = [ω]×
        w = 0.5 * np.stack([wmat[..., 2, 1] - wmat[..., 1, 2], wmat[..., 0, 2] - wmat[..., 2, 0],
                            wmat[..., 1, 0] - wmat[..., 0, 1]], -1)
        ax = r0 @ b["axes"][:, None]
        iw = np.einsum("...ij,...j->...i", ax, b["inertia"][:, None, :] * np.einsum("...ji,...j->...i", ax, w))
        mass = b["mass"][:, None]
        energy += 0.5 * mass * np.sum(v * v, -1) + 0.5 * np.sum(w * iw, -1) - mass * G * c0[..., 2]
    return energy


def _simpson(f, h):
    return h / 3 * (f[..., 0] + f[..., -1] + 4 * f[..., 1:-1:2].sum(-1) + 2 * f[..., 2:-1:2].sum(-1))


@pytest.mark.parametrize("name", ["orthoglide-reference", "delta-reference"])
def test_power_balance_against_energy_from_positions(name):
    """∫ Σ τ q̇ dt over the cycle's pieces = Δ(T + V), T + V from body positions alone.

    The cycle sampled at n = 1001 instants (h = 0.5 ms): the profile's pieces end at
    0.05, 0.2, 0.25, 0.3, 0.45 s, all samples, so the power, smooth on each piece, is
    integrated by Simpson's rule piece by piece (error ~h⁴).  Tolerance: 1e-7 of
    ∫|Σ τ q̇| dt over the cycle, for the cumulated work at every piece's end.
    Mutation (dropping J̇q̇ from q̈ = J⁺(a − J̇q̇)): the error is 3e-4 (Delta) to 6e-2 (Orthoglide) of it."""
    r = _robot(name)
    n = 1001
    t = cycle_times(n)
    x, xd, xdd = _cycle_poses_at(r, t)
    np.testing.assert_allclose(x, robot_cycle_poses(r, n), atol=1e-15)
    res = robot_inverse_dynamics(r, x, xd, xdd)
    assert res.ok.all() and res.isoconstrained and res.warning is None
    p = res.power[0]
    np.testing.assert_allclose(p, np.sum(res.tau * res.qd_actuated, -1)[0], rtol=1e-14, atol=1e-12)
    h = t[1] - t[0]
    ends = [0, 100, 400, 500, 600, 900, 1000]
    work = np.cumsum([0.0] + [_simpson(p[a:b + 1], h) for a, b in zip(ends[:-1], ends[1:])])
    e = _energy(r, t[ends])[0]
    scale = _simpson(np.abs(p), h)
    err = np.abs(work - (e - e[0]))
    assert scale > 1.0  # W·s: the cycle does real work
    assert np.max(err) < 1e-7 * scale, (err / scale, scale)
    assert abs(e[-1] - e[0]) < 1e-9 * scale  # a closed cycle: back to rest at the same pose


def _actuated(r):
    """(limb, variable) of each actuated freedom, from the description: pair joints with an actuation."""
    return [(r.joints[ji].limb, v) for ji, j in enumerate(r.spec.joints)
            if isinstance(j, PairJoint) and j.actuation is not None for v in r.joints[ji].variables]


def _tau_from_potential(r, pose, step=1e-5):
    """τ = ∂V/∂ρ by virtual work: with ρ(x) the actuators' variables of inverse kinematics at
    platform coordinates x, V(ρ) = V(x(ρ)) and ∂V/∂ρ = (∂ρ/∂x)⁻ᵀ ∂V/∂x, both by central
    differences of positions (x ± step along each coordinate)."""
    k = pose.shape[-1]
    xs = pose[:, None, :] + step * np.concatenate([np.eye(k), -np.eye(k)])[None]
    v = _potential(r, xs)
    ik = inverse_kinematics(r, xs)
    assert ik.ok.all()
    rho = np.stack([ik.q[li][..., var] for li, var in _actuated(r)], -1)
    dv = (v[:, :k] - v[:, k:]) / (2 * step)  # (nd, k)
    drho = np.swapaxes((rho[:, :k] - rho[:, k:]) / (2 * step), -1, -2)  # (nd, n_act, k)
    return np.linalg.solve(np.swapaxes(drho, -1, -2), dv[..., None])[..., 0]


def _static(r, poses, gravity=True):
    z = np.zeros_like(poses)
    return robot_inverse_dynamics(r, poses, z, z, gravity=gravity)


def test_orthoglide_statics_by_hand_and_by_virtual_work():
    """At home (P = 0, every Π-joint a rectangle along its slider's axis e_i) a small δz of the
    platform with sliders 1 and 2 held: limb 1's Π-joint (hinges about y) swings in x–z, its
    distal block translates δz, slider and proximal block stay; limb 2's proximal block turns
    about x (R21) with the whole Π-joint, its distal block's centre (at the Π-joint's far end)
    moves δz, the proximal block turns about its own centre; limb 3's slider, both blocks and
    the platform move δz with it (δρ3 = δz).  δx, δy move nothing along z.  So by virtual work
    τ1 = τ2 = 0 and τ3 = ∂V/∂ρ3 = −g (m_platform + m_distal1 + m_distal2 + m_slider3 +
    m_proximal3 + m_distal3) (a pull toward −Z, up, holding the weight).  At other poses τ =
    ∂V/∂ρ by finite differences of the potential of positions; without gravity τ = 0.
    Mutation (the platform's own wrench left out of Q): τ3 off by 0.8 g = 7.8 N: fails."""
    r = _robot("orthoglide-reference")
    m = {n: float(b["mass"][0]) for n, b in r.bodies.items()}
    home = r.tcp[:, None, :]
    res = _static(r, home)
    carried = m["platform"] + m["distal_block1"] + m["distal_block2"] + m["slider3"] + m["proximal_block3"] \
        + m["distal_block3"]
    assert res.actuators == ["P1", "P2", "P3"]
    np.testing.assert_allclose(res.tau[0, 0], [0.0, 0.0, -G * carried], atol=1e-10)
    poses = np.array([[[0.02, -0.03, 0.04], [0.08, 0.05, -0.06], [-0.1, 0.02, 0.07]]])
    res = _static(r, poses)
    assert res.ok.all()
    for i in range(poses.shape[1]):
        np.testing.assert_allclose(res.tau[0, i], _tau_from_potential(r, poses[:, i])[0],
                                   atol=1e-6 * G * sum(m.values()))
    np.testing.assert_allclose(_static(r, poses, gravity=False).tau, 0.0, atol=1e-12)


def test_delta_statics_by_virtual_work():
    """Delta at rest at its reference pose and off-centre poses: τ = ∂V/∂ρ (the actuators'
    torques that hold the posture) by finite differences of the potential of positions; by
    symmetry the three torques are equal at the centre.  Tolerance 1e-6 of the torque scale.
    Mutation (each body's wrench referred to O without the moment c × f of its weight): fails."""
    r = _robot("delta-reference")
    ref = r.reference_pose[0]
    poses = np.array([[ref, ref + [0.1, -0.05, 0.05], ref + [-0.08, 0.12, -0.1]]])
    res = _static(r, poses)
    assert res.ok.all() and res.actuators == ["act1", "act2", "act3"]
    scale = np.max(np.abs(res.tau))
    assert scale > 1.0
    np.testing.assert_allclose(res.tau[0, 0], res.tau[0, 0, 0], rtol=1e-10)
    for i in range(poses.shape[1]):
        np.testing.assert_allclose(res.tau[0, i], _tau_from_potential(r, poses[:, i])[0], atol=1e-6 * scale)


def _with(desc: RobotDescription, **joint_actuation) -> RobotDescription:
    data = desc.model_dump(mode="json", exclude_none=True)
    for j in data["joints"]:
        if j["name"] in joint_actuation:
            if joint_actuation[j["name"]] is None:
                j.pop("actuation", None)
            else:
                j["actuation"] = joint_actuation[j["name"]]
    return RobotDescription.model_validate(data)


def test_shapes_unreachable_and_not_isoconstrained():
    """Shapes over designs × instants; an unreachable pose is NaN with its reason; a robot that
    is not isoconstrained is reported (over-actuated: minimum-norm τ with the same power;
    under-actuated: least squares with a residual), the SMG as described (its proximal
    Π-joints are not pair joints) among them; a limb that cannot follow the motion type is
    NaN with its reason.  Mutations (τ not masked where not ok; ok taken from inverse
    kinematics alone): each fails."""
    desc = any_preset("orthoglide-reference")
    other = desc.model_copy(update={"parameters": {**desc.parameters, "L": 0.35}})
    r = as_compiled([desc, other])
    n = 7
    x, xd, xdd = _cycle_poses_at(r, cycle_times(n))
    x[1, 3] = [5.0, 0.0, 0.0]  # out of reach
    res = robot_inverse_dynamics(r, x, xd, xdd)
    assert len(res.q) == len(res.qd) == len(res.qdd) == 3
    assert all(a.shape == (2, n, 4) for a in res.q + res.qd + res.qdd)
    assert res.tau.shape == res.qd_actuated.shape == (2, n, 3) and res.power.shape == (2, n)
    assert set(res.twists) == set(res.accelerations) == set(res.points) == set(r.bodies)
    assert all(res.twists[b].shape == res.accelerations[b].shape == (2, n, 6) for b in r.bodies)
    bad = np.zeros((2, n), bool)
    bad[1, 3] = True
    assert np.array_equal(res.ok, ~bad)
    assert "out of reach" in res.reason[1, 3] and np.all(res.reason[~bad] == "")
    assert np.all(np.isnan(res.tau[1, 3])) and np.all(np.isnan(res.q[0][1, 3])) and np.isnan(res.power[1, 3])
    assert np.all(np.isfinite(res.tau[~bad]))
    with pytest.raises(ValueError, match="ddposes"):
        robot_inverse_dynamics(r, x, xd, xdd[..., :2])

    base = robot_inverse_dynamics(desc, x[:1], xd[:1], xdd[:1])
    over = robot_inverse_dynamics(_with(desc, R11={"held": True}), x[:1], xd[:1], xdd[:1])
    assert not over.isoconstrained and "not isoconstrained" in over.warning and "over-actuated" in over.warning
    assert over.actuators == ["P1", "R11", "P2", "P3"] and over.tau.shape == (1, n, 4)
    np.testing.assert_allclose(over.power, base.power, atol=1e-9 * np.max(np.abs(base.power)))
    assert np.max(over.balance_residual) < 1e-9 * np.max(np.abs(base.tau))
    under = robot_inverse_dynamics(_with(desc, P3=None), x[:1], xd[:1], xdd[:1])
    assert not under.isoconstrained and "under-actuated" in under.warning and under.tau.shape == (1, n, 2)
    assert np.max(under.balance_residual) > 1.0  # N: two sliders cannot hold the weight along z
    data = desc.model_dump(mode="json", exclude_none=True)
    data["platform"]["motion"], data["reference_pose"] = "3T1R", [0.0, 0.0, 0.0, 0.0]
    turning = RobotDescription.model_validate(data)  # limbs 2 and 3 cannot let the platform turn about Z
    x4 = np.array([[[0.01, 0.02, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]])
    res = robot_inverse_dynamics(turning, x4, np.zeros_like(x4), np.zeros_like(x4))
    assert not res.ok.any() and np.all(res.reason == "limb 2 cannot follow the platform's 3T1R motion at this posture")
    assert np.all(np.isnan(res.tau)) and "under-actuated" in res.warning
    smg = _robot("reference")
    xs, xsd, xsdd = _cycle_poses_at(smg, cycle_times(5))
    res = robot_inverse_dynamics(smg, xs, xsd, xsdd)  # its proximal Π-joints are driven through their hinges
    assert res.ok.all() and res.isoconstrained and res.actuators == ["base_I", "prox_I", "base_II", "prox_II"]


def test_the_smg_described_has_the_actuator_torques_of_its_own_constraint_wrench_system():
    """Two independent methods: the generic virtual-power inverse dynamics of the SMG written as
    a description, and the SMG family's isoconstrained constraint-wrench system (2.58) along
    the cycle (its own power balance checked in tests/test_constraint_wrenches.py); the Π
    variable turns the opposite way to θ_J2."""
    from model.smg.constraint_wrenches import constraint_wrench_analysis

    n = 9
    smg = _robot("reference")
    xs, xsd, xsdd = _cycle_poses_at(smg, cycle_times(n))
    ours = robot_inverse_dynamics(smg, xs, xsd, xsdd).tau[0]
    theirs = constraint_wrench_analysis(preset(), samples=n).tau[0]  # τ_I1, τ_I2, τ_II1, τ_II2
    expected = theirs * np.array([1.0, -1.0, 1.0, -1.0])
    assert np.max(np.abs(ours - expected)) < 1e-8 * np.max(np.abs(theirs))


def test_rates_and_accelerations_by_finite_differences_3t1r():
    """The SMG (3T1R: the platform turns φ = ψ/2 along the cycle): every limb's q̇, q̈ and each
    body's centre-of-mass velocity and acceleration equal centred differences (step 1e-4 s)
    of inverse kinematics and of positions.  Mutation (ω × v_T dropped from the platform's
    spatial acceleration): fails."""
    r = _robot("reference")
    t = np.array([0.03, 0.07, 0.12, 0.21, 0.33])
    h = 1e-4
    x, xd, xdd = _cycle_poses_at(r, t)
    res = robot_inverse_dynamics(r, x, xd, xdd)
    assert res.ok.all()
    xs = [_cycle_poses_at(r, t + s * h)[0] for s in (-1, 0, 1)]
    qs = [inverse_kinematics(r, p).q for p in xs]
    for li in range(len(r.limbs)):
        qd = (qs[2][li] - qs[0][li]) / (2 * h)
        qdd = (qs[2][li] - 2 * qs[1][li] + qs[0][li]) / h**2
        np.testing.assert_allclose(res.q[li], qs[1][li], atol=1e-12)
        np.testing.assert_allclose(res.qd[li], qd, atol=1e-5 * np.max(np.abs(qd)))
        np.testing.assert_allclose(res.qdd[li], qdd, atol=1e-4 * np.max(np.abs(qdd)))
    coms = [_com_and_rot(r, p) for p in xs]
    for name in coms[0]:
        c = [cs[name][0] for cs in coms]
        v, a = (c[2] - c[0]) / (2 * h), (c[2] - 2 * c[1] + c[0]) / h**2
        np.testing.assert_allclose(res.points[name], c[1], atol=1e-12)
        np.testing.assert_allclose(res.twists[name][..., 3:], v, atol=1e-5 * np.max(np.abs(v)) + 1e-9)
        np.testing.assert_allclose(res.accelerations[name][..., 3:], a, atol=1e-4 * np.max(np.abs(a)) + 1e-6)


def _vee(w):
    return 0.5 * np.stack([w[..., 2, 1] - w[..., 1, 2], w[..., 0, 2] - w[..., 2, 0], w[..., 1, 0] - w[..., 0, 1]], -1)


def _mass_matrix_and_maps(r, x, e=1e-5):
    """At platform coordinates x (nd, m, k), from positions by central differences (step e):
    the mass matrix M(x) (nd, m, k, k) of T = ½ ẋᵀ M ẋ, ∂V/∂x (nd, m, k) and A = ∂ρ/∂x
    (nd, m, n_act, k) of the actuators' variables ρ."""
    k = x.shape[-1]
    steps = np.concatenate([np.zeros((1, k)), e * np.eye(k), -e * np.eye(k)])
    pts = x[..., None, :] + steps  # (nd, m, 2k + 1, k)
    mass = np.zeros(x.shape[:-1] + (k, k))
    dv = np.zeros(x.shape)
    for name, (c, rot) in _com_and_rot(r, pts).items():
        b = r.bodies[name]
        jc = np.swapaxes((c[..., 1:k + 1, :] - c[..., k + 1:, :]) / (2 * e), -1, -2)  # (nd, m, 3, k)
        r0 = rot[..., 0, :, :]
        jw = np.swapaxes(_vee((rot[..., 1:k + 1, :, :] - rot[..., k + 1:, :, :]) / (2 * e) @ np.swapaxes(r0, -1, -2)[
            ..., None, :, :]), -1, -2)
        ax = r0 @ _col(b["axes"], r0.ndim)
        inertia = (ax * _col(b["inertia"], r0.ndim - 1)[..., None, :]) @ np.swapaxes(ax, -1, -2)
        m_b = _col(b["mass"], x.ndim)[..., None]
        mass += m_b * np.swapaxes(jc, -1, -2) @ jc + np.swapaxes(jw, -1, -2) @ inertia @ jw
        dv += -_col(b["mass"], x.ndim - 1)[..., None] * G * jc[..., 2, :]
    ik = inverse_kinematics(r, pts)
    rho = np.stack([ik.q[li][..., var] for li, var in _actuated(r)], -1)  # (nd, m, 2k + 1, n_act)
    amat = np.swapaxes((rho[..., 1:k + 1, :] - rho[..., k + 1:, :]) / (2 * e), -1, -2)
    return mass, dv, amat


def _tau_by_lagrange(r, x, xd, xdd, d=1e-4):
    """τ from Lagrange's equations in the platform coordinates, d/dt ∂T/∂ẋ − ∂T/∂x + ∂V/∂x = Aᵀ τ,
    i.e. Aᵀ τ = M ẍ + Σ_i ∂M/∂x_i ẋ_i ẋ − ½ [ẋᵀ ∂M/∂x_i ẋ]_i + ∂V/∂x, with ∂M/∂x_i by central
    differences (step d) of M(x) from positions."""
    k = x.shape[-1]
    mass, dv, amat = _mass_matrix_and_maps(r, x)
    mp = np.stack([_mass_matrix_and_maps(r, x + d * np.eye(k)[i])[0] for i in range(k)], -3)
    mm = np.stack([_mass_matrix_and_maps(r, x - d * np.eye(k)[i])[0] for i in range(k)], -3)
    dm = (mp - mm) / (2 * d)  # (nd, m, k: i, k, k)
    q = (np.einsum("...ij,...j->...i", mass, xdd) + np.einsum("...a,...ajb,...b->...j", xd, dm, xd)
         - 0.5 * np.einsum("...a,...iab,...b->...i", xd, dm, xd) + dv)
    return np.linalg.solve(np.swapaxes(amat, -1, -2), q[..., None])[..., 0]


@pytest.mark.parametrize("name", ["orthoglide-reference", "delta-reference"])
def test_efforts_along_the_cycle_by_lagranges_equations(name):
    """Every component of τ (the power balance checks only Σ τ q̇) at instants of the cycle,
    and at a motion across it (ẋ, ẍ along x, y and z at once), against Lagrange's equations
    with T and V from positions alone.  Tolerance 1e-6 of the largest |τ| (observed ≤ 2e-8, the
    nested differences of M(x)).  Mutation (the centripetal term ω × v_c of a_c with its sign
    flipped, which does no power on a body turning about a fixed axis): fails (the Orthoglide)."""
    r = _robot(name)
    t = np.array([0.02, 0.06, 0.13, 0.22, 0.31, 0.47])
    x, xd, xdd = _cycle_poses_at(r, t)
    x = np.concatenate([x, x[:, :1] + [0.03, 0.02, -0.01]], 1)
    xd = np.concatenate([xd, [[[1.2, -0.7, 0.9]]]], 1)
    xdd = np.concatenate([xdd, [[[-20.0, 35.0, 15.0]]]], 1)
    res = robot_inverse_dynamics(r, x, xd, xdd)
    assert res.ok.all()
    ref = _tau_by_lagrange(r, x, xd, xdd)
    scale = np.max(np.abs(res.tau))
    np.testing.assert_allclose(res.tau, ref, atol=1e-6 * scale)
