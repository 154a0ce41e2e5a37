"""The objective and constraint library: every quantity of a population of designs of one robot
family, in its natural unit, each usable as an objective or as a limit (`optimizer.spec.OBJECTIVES`
gives units and senses, `QUANTITY_MODES` the modes).

* κ_t (N), κ_r (N·m), λ_min(K22) (N/m), λ_min(K11) (N·m/rad): the indices of the 6×6 at the TCP
  (MODEL.md §5, thesis (3.42)–(3.49)) at the reference pose, or their minimum / mean over the test
  cycle (MODEL.md §7, `evaluation.samples` instants, the evaluable ones);
* deflection (µm): |δ| of the TCP under a wrench w at it, δ the translation of ``u = K⁻¹ w``
  (default w: 100 N along +Z, gravity's direction), at the pose or worst / mean over the cycle;
* frequency (Hz): the lowest natural frequency (massless members), pose or cycle minimum / mean;
* moving_mass (kg): every body and member that moves (all but the ground and members between
  two grounded points); member_mass (kg): every flexible member (mass per length × length);
* workspace (m³): the family's workspace volume (the SMG's of MODEL.md §8, the Delta's within its
  joint limits, a description's within its joints' ranges, on a grid);
* peak_torque (N·m for revolute, N for prismatic actuators) and peak_power (W): the largest
  |τ_a| and |τ_a q̇_a| over the actuators and the cycle, by rigid-body inverse dynamics with
  gravity (`model.robot.dynamics`, virtual power);
* stress (1): the largest ratio of a member's von Mises stress to its material's allowable over
  the members and the cycle: section forces from the rigid motion's d'Alembert loads (inertia and
  weight of the bodies) carried by the elastic structure with the actuators held
  (`model.robot.stresses`; members massless, as in the rigid model);
* condition_number (1): of the translational actuation Jacobian A (q̇_a = A ẋ, the columns of
  the TCP's x, y, z rates): σ_max/σ_min, at the pose or worst over the cycle (dimensionally
  homogeneous when the actuators are all revolute or all prismatic);
* footprint (m): the installation radius, the largest horizontal distance from the Z axis of a
  point where the robot is fixed to the ground.

Constraint quantities: `pose_ok` (the reference pose evaluable), `cycle_ok_fraction`, and
`required_missed` (the fraction of a required workspace's points not reached).
Families use their own fast paths where they have one (`model.robots`).
"""

from __future__ import annotations

import warnings

import numpy as np

from model.delta.design import DeltaDesign
from model.kernels import kernels_enabled
from model.robot.description import RobotDescription
from model.robots import as_description, family_of, frequencies, stiffness
from model.smg.design import SMGDesign

from .spec import RequiredWorkspaceSpec

__all__ = ["quantity_label", "population_quantities", "required_points", "DEFAULT_WRENCH"]

#: the deflection's default load: 100 N along +Z (gravity's direction; MODEL.md §1), no moment
DEFAULT_WRENCH = (0.0, 0.0, 0.0, 0.0, 0.0, 100.0)


def quantity_label(o) -> str:
    """The column of a quantity: its name for one-mode quantities, name_mode otherwise, and the
    wrench (N·m, N) for a deflection under a non-default one."""
    from .spec import QUANTITY_MODES

    label = o.name if len(QUANTITY_MODES[o.name]) == 1 else f"{o.name}_{o.mode}"
    if o.name == "deflection" and o.wrench is not None and tuple(o.wrench) != DEFAULT_WRENCH:
        label += "[" + ",".join(f"{w:g}" for w in o.wrench) + "]"
    return label


def _reduce(values, ok, how):
    """The minimum / maximum / mean over the cycle's instants; NaN (the design then infeasible)
    unless every instant was evaluated: a quantity over part of the cycle would flatter a design
    that misses the rest."""
    vals = np.where(ok, values, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out = {"cycle_min": np.nanmin, "cycle_max": np.nanmax, "cycle_mean": np.nanmean}[how](vals, axis=-1)
    return np.where(np.all(ok & np.isfinite(vals), axis=-1), out, np.nan)


def required_points(req: RequiredWorkspaceSpec) -> np.ndarray:
    """The points (m, 3) at which a required workspace is checked: a grid of `points` per
    dimension over the box, or over the cylinder in (r, angle, z) with its axis, rim and inside."""
    n = req.points
    if req.box is not None:
        axes = [np.linspace(lo, hi, n) for lo, hi in zip(req.box.lo, req.box.hi)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    c = req.cylinder
    zs = np.linspace(c.z[0], c.z[1], n)
    pts = [[c.centre[0], c.centre[1], z] for z in zs]
    for r in np.linspace(0.0, c.radius, n)[1:]:
        for a in np.linspace(0.0, 2 * np.pi, 4 * n, endpoint=False):
            for z in zs:
                pts.append([c.centre[0] + r * np.cos(a), c.centre[1] + r * np.sin(a), z])
    return np.array(pts)


def _delta_stiffness(batch, cycle=None):
    from model.delta import delta_stiffness

    return delta_stiffness(batch, cycle=cycle)


def _delta_frequencies(batch, cycle=None):
    """The lowest natural frequency only (the compiled n-lowest path)."""
    from model.delta import delta_frequencies

    return delta_frequencies(batch, cycle=cycle, n=1)


def _posture(batch, cache, cycle=None):
    """A generic robot's posture at its reference pose (cycle None) or the cycle's samples,
    solved once per population and shared by its analyses."""
    key = ("posture", cycle)
    if key not in cache:
        from model.robot.analysis import robot_posture

        cache[key] = robot_posture(batch, cycle=cycle)
    return cache[key]


def _robot_analyses(cache):
    """The generic path's stiffness and lowest frequency (the compiled n-lowest path) at the
    population's shared postures."""
    from model.robot import robot_frequencies, robot_stiffness

    def stiffness_of(batch, cycle=None):
        return robot_stiffness(batch, posture=_posture(batch, cache, cycle))

    def frequencies_of(batch, cycle=None):
        return robot_frequencies(batch, n=1, posture=_posture(batch, cache, cycle))

    return stiffness_of, frequencies_of


def _compiled(designs, cache: dict):
    if "compiled" not in cache:
        from model.robot import compile_robot

        cache["compiled"] = compile_robot([as_description(d) for d in designs])
    return cache["compiled"]


def _reference_structure(designs, cache):
    """The designs' structure at their reference poses (computed once per population) and the poses."""
    if "reference_structure" not in cache:
        posture = _posture(_compiled(designs, cache), cache)
        cache["reference_structure"] = (posture.structure, posture.poses)
    return cache["reference_structure"]


def _masses(designs, family, cache) -> tuple[np.ndarray, np.ndarray]:
    """(moving mass, member mass) (kg) of each design."""
    if family is DeltaDesign:  # as model.delta.analysis.delta_moving_mass, over the batch
        b = cache["delta_batch"]
        members = 3 * b.arm.mass_per_length * b.geometry.upper_arm + 6 * b.bar.mass_per_length * b.geometry.forearm
        return 3 * b.elbow_mass + b.platform_mass + members, members
    if family is SMGDesign:
        from model.smg.constructions import moving_mass

        m = [moving_mass(d) for d in designs]
        return np.array([x["total"] for x in m]), np.array([x["proximal_members"] + x["distal_members"] for x in m])
    from model.structure import GROUND

    st, p = _reference_structure(designs, cache)
    moving = sum(np.broadcast_to(np.asarray(b.mass, float), p.shape[:-1]) for b in st.bodies)
    members = [np.broadcast_to(np.asarray(m.mass, float), p.shape[:-1]) for m in st.members]
    movers = [mm for m, mm in zip(st.members, members) if not (m.end_i.body == GROUND and m.end_j.body == GROUND)]
    total = sum(members) if members else np.zeros(p.shape[:-1])
    return (np.asarray(moving + (sum(movers) if movers else 0.0))[:, 0], np.asarray(total)[:, 0])


def _footprint(designs, family, cache) -> np.ndarray:
    if family is DeltaDesign:
        return np.array([d.geometry.base_radius for d in designs], dtype=float)
    from model.structure import GROUND

    st, p = _reference_structure(designs, cache)
    pts = [e.point for m in st.members for e in (m.end_i, m.end_j) if e.body == GROUND]
    pts += [b.ref for b in st.bodies if b.joint is not None and b.joint[0] == GROUND]
    if not pts:
        return np.zeros(len(designs))
    radii = [np.broadcast_to(np.hypot(np.asarray(q)[..., 0], np.asarray(q)[..., 1]), p.shape[:-1]) for q in pts]
    return np.max(np.stack(radii, -1), axis=-1)[:, 0]


def _workspace(designs, family, cache) -> np.ndarray:
    if family is SMGDesign:
        from model.smg.batch import DesignBatch
        from model.smg.workspace import workspace_volume

        return workspace_volume(DesignBatch.from_designs(designs).geometry)
    if family is DeltaDesign:
        from model.delta.workspace import delta_workspace_volume

        return delta_workspace_volume(cache["delta_batch"], cells=30)
    from model.robot.workspace import robot_workspace_volume

    return robot_workspace_volume(_compiled(designs, cache), cells=20)


def _reachable(designs, family, cache, pts) -> np.ndarray:
    p = np.broadcast_to(pts, (len(designs),) + pts.shape)
    if family is DeltaDesign:
        from model.delta.workspace import delta_reachable

        return delta_reachable(cache["delta_batch"], p)
    from model.robot.workspace import robot_reachable

    return robot_reachable(_compiled(designs, cache), p)


def _dynamics(designs, cache, samples):
    from model.robot.analysis import robot_cycle_trajectory
    from model.robot.dynamics import robot_inverse_dynamics

    key = ("dynamics", samples)
    if key not in cache:
        r = _compiled(designs, cache)
        x, xd, xdd = robot_cycle_trajectory(r, samples)
        cache[key] = robot_inverse_dynamics(r, x, xd, xdd, posture=_posture(r, cache, samples))
    return cache[key]


def _conditioning(designs, cache, samples, mode) -> np.ndarray:
    """cond(A_t) with A_t the actuator rates per unit TCP rate along x, y, z (pose or cycle)."""
    from model.robot.dynamics import robot_inverse_dynamics

    r = _compiled(designs, cache)
    posture = _posture(r, cache, None if mode == "pose" else samples)
    x = posture.poses
    cols = []
    for j in range(3):
        xd = np.zeros_like(x)
        xd[..., j] = 1.0
        res = robot_inverse_dynamics(r, x, xd, np.zeros_like(x), gravity=False, posture=posture)
        cols.append(np.where(res.ok[..., None], res.qd_actuated, np.nan))
    a = np.stack(cols, -1)  # (nd, n, n_a, 3)
    ok = np.all(np.isfinite(a), axis=(-1, -2))
    s = np.linalg.svd(np.where(ok[..., None, None], a, 0.0), compute_uv=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(ok & (s[..., -1] > 0), s[..., 0] / s[..., -1], np.inf)
    c = np.where(ok, c, np.nan)
    return c[:, 0] if mode == "pose" else _reduce(c, ok, "cycle_max")


def population_quantities(designs, wanted, samples: int, cycle_reachable: bool,
                          required: RequiredWorkspaceSpec | None) -> dict:
    """Every wanted quantity (ObjectiveSpec-likes) of designs of one family: {label: (n,)}, and
    `pose_ok`, `cycle_ok_fraction`, `required_missed` (n,)."""
    family = family_of(designs)
    cache: dict = {}
    out = {}
    modes = {(o.name, o.mode) for o in wanted}
    if family is DeltaDesign:  # the family's arrays once (its members' laminates are the costly part)
        from model.delta.analysis import as_delta_batch

        batch = as_delta_batch(designs)
        cache["delta_batch"] = batch
        stiffness_of, frequencies_of = _delta_stiffness, _delta_frequencies
    elif family is RobotDescription:  # compiled once, each pose set's posture once, for every analysis
        batch = _compiled(designs, cache)
        stiffness_of, frequencies_of = _robot_analyses(cache)
    else:
        batch, stiffness_of, frequencies_of = designs, stiffness, frequencies
    pose = stiffness_of(batch)
    out["pose_ok"] = pose.ok[:, 0]
    index_names = ("kappa_t", "kappa_r", "lambda_min_k22", "lambda_min_k11")
    cycle = None
    if cycle_reachable or any(m != "pose" and n in index_names + ("deflection",) for n, m in modes):
        if family is RobotDescription and kernels_enabled() and any(n == "stress" for n, _ in modes):
            _posture(batch, cache, samples).forms()  # the stresses' Hessian: the cycle's 6×6 condensed from it
        cycle = stiffness_of(batch, cycle=samples)
        out["cycle_ok_fraction"] = cycle.ok.mean(axis=-1)
    for o in wanted:
        label = quantity_label(o)
        if label in out:
            continue
        if o.name in index_names:
            res = pose if o.mode == "pose" else cycle
            v = getattr(res, o.name)
            out[label] = v[:, 0] if o.mode == "pose" else _reduce(v, res.ok, o.mode)
        elif o.name == "deflection":
            res = pose if o.mode == "pose" else cycle
            w = np.asarray(o.wrench or DEFAULT_WRENCH, dtype=float)
            k = np.where(res.ok[..., None, None], res.K, np.eye(6))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                u = np.linalg.solve(k, np.broadcast_to(w, k.shape[:-1])[..., None])[..., 0]
            d = np.where(res.ok, 1e6 * np.linalg.norm(u[..., 3:], axis=-1), np.nan)
            out[label] = d[:, 0] if o.mode == "pose" else _reduce(d, res.ok, o.mode)
        elif o.name == "frequency":
            f = frequencies_of(batch) if o.mode == "pose" else frequencies_of(batch, cycle=samples)
            v = f.frequencies_hz[..., 0]
            out[label] = v[:, 0] if o.mode == "pose" else _reduce(v, f.ok, o.mode)
        elif o.name in ("moving_mass", "member_mass", "mass"):
            if "moving_mass" not in out:
                out["moving_mass"], out["member_mass"] = _masses(designs, family, cache)
                out["mass"] = out["moving_mass"]
        elif o.name == "workspace":
            out[label] = _workspace(designs, family, cache)
        elif o.name == "footprint":
            out[label] = _footprint(designs, family, cache)
        elif o.name in ("peak_torque", "peak_power"):
            dyn = _dynamics(designs, cache, samples)
            ok = dyn.ok[..., None]
            v = np.abs(dyn.tau) if o.name == "peak_torque" else np.abs(dyn.tau * dyn.qd_actuated)
            v = np.where(ok, v, np.nan).max(axis=-1) if v.shape[-1] else np.zeros(dyn.ok.shape)
            out[label] = _reduce(v, dyn.ok, "cycle_max")
        elif o.name == "stress" and family is DeltaDesign:  # the family's closed form (= the generic path)
            from model.delta.stresses import delta_cycle_stresses

            v, ok_s = delta_cycle_stresses(designs, samples, batch=cache["delta_batch"])
            out[label] = _reduce(v, ok_s, "cycle_max")
        elif o.name == "stress":
            from model.robot.analysis import robot_cycle_trajectory
            from model.robot.stresses import robot_member_stresses

            r = _compiled(designs, cache)
            x, xd, xdd = robot_cycle_trajectory(r, samples)
            st = robot_member_stresses(r, x, xd, xdd, posture=_posture(r, cache, samples))
            v = np.where(st.ok[..., None], st.ratio, np.nan).max(axis=-1) if st.ratio.shape[-1] else \
                np.zeros(st.ok.shape)
            out[label] = _reduce(v, st.ok, "cycle_max")
        elif o.name == "condition_number":
            out[label] = _conditioning(designs, cache, samples, o.mode)
        else:  # pragma: no cover - the spec's Literal lists every name
            raise ValueError(f"unknown quantity {o.name!r}")
    if required is not None:
        out["required_missed"] = 1.0 - _reachable(designs, family, cache, required_points(required)).mean(axis=-1)
    return out


def objective_column(spec, o) -> str:
    """An objective's column in fronts and histories: the library's label on a design space by
    variables, the SMG thesis space's own (`optimizer.evaluation.objective_label`) otherwise."""
    if spec.by_variables:
        return quantity_label(o)
    from .evaluation import objective_label

    return objective_label(o)


def check_stress_allowables(spec, base) -> None:
    """Every member section of the base design has an allowable stress when `stress` is asked for
    (ValueError naming the material)."""
    if not any(o.name == "stress" for o in list(spec.objectives) + list(spec.constraints.limits)):
        return
    from model.members.stress import stress_factors

    if isinstance(base, DeltaDesign):
        sections = [("upper_arm.section", base.upper_arm.section), ("forearm.section", base.forearm.section)]
        materials = base.materials
    else:
        desc = as_description(base)
        sections = [(f"sections.{k}", v) for k, v in desc.sections.items()]
        materials = desc.materials
    for where, sec in sections:
        stress_factors(sec, materials, where)
