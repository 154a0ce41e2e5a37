"""The McGill SMG compiled to the general robot description (`model.robot`): the same robot,
as data, with its home configuration at the design's reference pose (MODEL.md §4).

Per limb J: the actuated base revolute `base_J` about e_z at O_J0 (held) from the ground to
the drive unit DU_J; the proximal Π-joint `prox_J` (pivot centres O_J1 on DU_J, O_J2 on the
elbow bracket EB_J; hinges about n_J; short side q_J1 at α_1; its hinges on the drive unit
held by the motor); the distal Π-joint `dist_J` (O_J2 → O_J3 on the wrist bracket WB_J, all
hinges passive); the wrist revolute `wrist_J` about e_z through A_J from WB_J to the platform.
The platform moves in 3T1R (x, y, z, φ); its TCP is P.
"""

from __future__ import annotations

import numpy as np

from ..robot.description import RobotDescription
from .batch import DesignBatch
from .design import SMGDesign
from .kinematics import E_Z, limb_points

__all__ = ["smg_description"]

_LOCKS = {"body1": "parent", "body2": "child", "none": "none", "all": "all"}


def smg_description(design: SMGDesign) -> RobotDescription:
    """The general description of an SMG design (home = its reference pose)."""
    batch = DesignBatch.from_designs(design)
    if not batch.valid[0]:
        raise ValueError(f"the design is not usable at its reference pose: {batch.reason[0]}")
    theta = batch.theta_ref[0]  # (2, 4) at the reference pose
    alpha = batch.alpha[0]  # (2 limbs, 2 joints)
    pts = limb_points(batch.geometry, theta[None])
    vec = lambda x: [float(v) for v in np.asarray(x)]  # noqa: E731
    pose = np.array(design.reference_pose.as_tuple())
    bodies, joints = [], []
    b = design.bodies
    for j, name in enumerate(("I", "II")):
        u, n = pts.u[0, j], pts.n[0, j]
        axes = [vec(u), vec(n), vec(E_Z)]
        rot = np.stack([u, n, E_Z], axis=-1)
        o0, o1, o2, o3, a = (x[0, j] for x in (pts.o0, pts.o1, pts.o2, pts.o3, pts.a))
        for body, origin, data in ((f"DU_{name}", o0, b.drive_unit), (f"EB_{name}", o2, b.elbow_bracket),
                                   (f"WB_{name}", o3, b.wrist_bracket)):
            bodies.append({"name": body, "mass": data.mass, "com": vec(origin + rot @ np.array(data.com)),
                           "inertia_diag": list(data.inertia_diag), "axes": axes, "ref": vec(origin)})
        joints.append({"name": f"base_{name}", "kind": "R", "parent": "ground", "child": f"DU_{name}",
                       "point": vec(o0), "axis": vec(E_Z), "actuation": {"held": True}})
        for k, (joint, spec, c1, c2, body1, body2) in enumerate(
                (("prox", design.proximal, o1, o2, f"DU_{name}", f"EB_{name}"),
                 ("dist", design.distal, o2, o3, f"EB_{name}", f"WB_{name}"))):
            q = np.cos(alpha[j, k]) * u + np.sin(alpha[j, k]) * E_Z
            members = [{"name": f"{joint}_{name}.{i + 1}", "offset": m.line * spec.spacing / 2,
                        "offset_n": m.offset, "section": m.section.model_dump()} for i, m in enumerate(spec.members)]
            joints.append({"name": f"{joint}_{name}", "kind": "Pi", "parent": body1, "child": body2,
                           "c1": vec(c1), "c2": vec(c2), "n": vec(n), "q": vec(q), "members": members,
                           "locked_hinges": _LOCKS[spec.locked_hinges]})
        joints.append({"name": f"wrist_{name}", "kind": "R", "parent": f"WB_{name}", "child": "MP",
                       "point": vec(a), "axis": vec(E_Z)})
    phi = pose[3]
    m = np.array([np.cos(phi), np.sin(phi), 0.0])
    r_mp = np.stack([m, np.cross(E_Z, m), E_Z], axis=-1)
    bodies.append({"name": "MP", "mass": b.platform.mass, "com": vec(pose[:3] + r_mp @ np.array(b.platform.com)),
                   "inertia_diag": list(b.platform.inertia_diag), "axes": [vec(m), vec(np.cross(E_Z, m)), vec(E_Z)]})
    data = {"robot": "general", "name": design.name, "description": f"the SMG design {design.name!r} as data",
            "materials": {k: v.model_dump() for k, v in design.materials.items()},
            "bodies": bodies, "joints": joints,
            "platform": {"body": "MP", "motion": "3T1R", "tcp": vec(pose[:3]), "home_orientation": [0.0, 0.0, phi],
                         "cycle_rotation_ratio": design.geometry.rotation_ratio},
            "reference_pose": vec(pose)}
    return RobotDescription.model_validate(data)
