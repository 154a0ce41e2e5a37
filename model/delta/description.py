"""The Delta family compiled to the general robot description (`model.robot`): the same
robot, as data, with its home configuration at the design's reference pose.

Per limb k: a revolute `act_k` from the ground to a massless shaft at B_k about t_k (held, or
with the actuator's stiffness); the upper arm, a `member` clamped to the shaft at B_k and to
the elbow at E_k (section n axis t_k); the forearm bars, a spatial parallelogram `bars_k`
from E_k ± (w/2) t_k on the elbow to C_k ± (w/2) t_k on the platform.
"""

from __future__ import annotations

import numpy as np

from ..robot.description import RobotDescription
from .design import DeltaDesign
from .kinematics import E_Z, DeltaGeometryArrays, inverse_kinematics, limb_axes

__all__ = ["delta_description"]


def delta_description(design: DeltaDesign) -> RobotDescription:
    """The general description of a Delta design (home = its reference pose)."""
    g = design.geometry
    ga = DeltaGeometryArrays(*(np.asarray(getattr(g, f), dtype=float) for f in
                               ("base_radius", "upper_arm", "forearm", "bar_spacing", "platform_radius",
                                "tool_offset")))
    p = np.array(design.reference_pose.as_tuple())
    theta, ok = inverse_kinematics(ga, p)
    if not ok:
        raise ValueError("reference_pose: out of reach of the design")
    u, t = limb_axes()
    pc = p - g.tool_offset * E_Z
    eb, pb = design.bodies.elbow, design.bodies.platform
    bodies, joints = [], []
    vec = lambda x: [float(v) for v in x]  # noqa: E731
    for k in range(3):
        b = g.base_radius * u[k]
        e = b + g.upper_arm * (np.cos(theta[k]) * u[k] + np.sin(theta[k]) * E_Z)
        c = pc + g.platform_radius * u[k]
        axes = np.stack([u[k], t[k], E_Z], axis=-1)
        bodies.append({"name": f"shaft{k + 1}", "ref": vec(b)})
        bodies.append({"name": f"elbow{k + 1}", "mass": eb.mass, "com": vec(e + axes @ np.array(eb.com)),
                       "inertia_diag": list(eb.inertia_diag), "axes": [vec(u[k]), vec(t[k]), vec(E_Z)],
                       "ref": vec(e)})
        stiff = design.actuator.stiffness
        joints.append({"name": f"act{k + 1}", "kind": "R", "parent": "ground", "child": f"shaft{k + 1}",
                       "point": vec(b), "axis": vec(t[k]),
                       "actuation": {"held": True} if stiff is None else {"stiffness": stiff}})
        joints.append({"name": f"arm{k + 1}", "kind": "member", "parent": f"shaft{k + 1}", "child": f"elbow{k + 1}",
                       "point": vec(b), "point2": vec(e), "n": vec(t[k]), "section": "upper_arm"})
        w = g.bar_spacing / 2
        joints.append({"name": f"bars{k + 1}", "kind": "SPi", "parent": f"elbow{k + 1}", "child": "platform",
                       "c1": vec(e), "c2": vec(c), "t": vec(t[k]),
                       "members": [{"name": f"bar{k + 1}a", "offset": w, "section": "forearm"},
                                   {"name": f"bar{k + 1}b", "offset": -w, "section": "forearm"}]})
    bodies.append({"name": "platform", "mass": pb.mass, "com": vec(pc + np.array(pb.com)),
                   "inertia_diag": list(pb.inertia_diag)})
    data = {"robot": "general", "name": design.name, "description": f"the Delta design {design.name!r} as data",
            "materials": design.materials, "sections": {"upper_arm": design.upper_arm.section,
                                                         "forearm": design.forearm.section},
            "bodies": bodies, "joints": joints,
            "platform": {"body": "platform", "motion": "3T", "tcp": vec(p)}, "reference_pose": vec(p)}
    return RobotDescription.model_validate({**data, "materials": {k: v.model_dump() for k, v in
                                                                  design.materials.items()},
                                            "sections": {k: v.model_dump() for k, v in data["sections"].items()}})
