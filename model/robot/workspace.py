"""The workspace of any described robot: the platform positions (at its reference orientation)
that every limb reaches, by Newton's inverse kinematics from home, with every joint variable
inside its named `range` (from home; joints without one are free), and its volume.

The volume counts the points of a regular grid over a box (cell centres × cell volume), so
its error is the grid's; the box defaults to the reference TCP ± the sum of the robot's member
lengths (a bound on any limb's reach).
"""

from __future__ import annotations

import numpy as np

from .analysis import as_compiled
from .expressions import evaluate
from .kinematics import inverse_kinematics

__all__ = ["robot_reachable", "robot_workspace_volume", "default_box"]


def _limits(robot):
    """(limb, variable, lo, hi (nd,)) of every ranged joint variable."""
    out = []
    for ji, j in enumerate(robot.spec.joints):
        rng = getattr(j, "range", None)
        if rng is None:
            continue
        ja = robot.joints[ji]
        sign = 1.0 if ja.forward else -1.0  # a reversed joint's variable runs the other way
        for k, (lo, hi) in enumerate(rng):
            v = ja.variables[k if ja.forward else len(ja.variables) - 1 - k]
            lo_v, hi_v = float(evaluate(lo, robot.spec.parameters)), float(evaluate(hi, robot.spec.parameters))
            out.append((ja.limb, v, *sorted((sign * lo_v, sign * hi_v))))
    return out


def robot_reachable(robot, positions) -> np.ndarray:
    """Whether TCP positions (nd, m, 3) are reached at the reference orientation within the
    ranges: (nd, m) bool."""
    r = as_compiled(robot)
    p = np.asarray(positions, dtype=float)
    k = r.reference_pose.shape[-1]
    pose = np.concatenate([p, np.broadcast_to(r.reference_pose[:, None, 3:k], p.shape[:-1] + (k - 3,))], -1)
    ik = inverse_kinematics(r, pose)
    ok = ik.ok.copy()
    for limb, v, lo, hi in _limits(r):
        q = ik.q[limb][..., v]
        ok &= (q >= lo) & (q <= hi)
    return ok


def default_box(robot) -> tuple[np.ndarray, np.ndarray]:
    """The reference TCP ± the sum of the member lengths: (lo (nd, 3), hi (nd, 3))."""
    r = as_compiled(robot)
    total = np.zeros(len(r))
    for ja in r.joints:
        data = ja.data
        if "point2" in data:
            total += np.linalg.norm(data["point2"] - data["point"], axis=-1)
        elif "c1" in data:
            total += np.linalg.norm(data["c2"] - data["c1"], axis=-1)
    centre = r.reference_pose[:, :3]
    return centre - total[:, None], centre + total[:, None]


def robot_workspace_volume(robot, box=None, cells: int = 24) -> np.ndarray:
    """The workspace volume (m³) of each design: (nd,); box (lo, hi) (nd, 3) each, or the default."""
    r = as_compiled(robot)
    if box is None:
        lo, hi = default_box(r)
    else:
        lo, hi = (np.broadcast_to(np.asarray(b, dtype=float), (len(r), 3)) for b in box)
    unit = (np.arange(cells) + 0.5) / cells
    grid = np.stack(np.meshgrid(unit, unit, unit, indexing="ij"), -1).reshape(-1, 3)
    pts = lo[:, None, :] + grid[None] * (hi - lo)[:, None, :]
    ok = robot_reachable(r, pts)
    return ok.sum(axis=-1) * np.prod((hi - lo) / cells, axis=-1)
