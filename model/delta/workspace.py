"""The Delta's workspace (DELTA.md §4): the TCP positions that all three limbs reach within
named joint limits, and its volume.

Limits (the project's choice, overridable; stated beside every volume): each upper arm's
angle θ_k within [`arm_min_deg`, `arm_max_deg`] (from the horizontal, positive down), and
each forearm bar within `bar_skew_max_deg` of the limb's vertical plane (the plane through
the motor point normal to t_k: the ball sockets, on pins along t_k, cannot tilt further).
The volume counts the points of a regular grid over the reach's bounding box (cell volume ×
count, cell centres), so its error is that of the grid (`cells` per axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analysis import as_delta_batch
from .kinematics import delta_points, inverse_kinematics

__all__ = ["DeltaLimits", "delta_reachable", "delta_workspace_volume"]


@dataclass(frozen=True)
class DeltaLimits:
    """Joint limits of the workspace (degrees)."""

    arm_min_deg: float = -40.0
    arm_max_deg: float = 90.0
    bar_skew_max_deg: float = 40.0

    def describe(self) -> str:
        return (f"upper arms within {self.arm_min_deg:g}°…{self.arm_max_deg:g}°, bars within "
                f"{self.bar_skew_max_deg:g}° of their limb's vertical plane")


def delta_reachable(designs, p, limits: DeltaLimits = DeltaLimits()) -> np.ndarray:
    """Whether TCP positions p (nd, …, 3) are reached within the limits: (nd, …) bool."""
    b = as_delta_batch(designs)
    p = np.asarray(p, dtype=float)
    bb = b.with_pose_axes(p.ndim - 2)
    theta, ok = inverse_kinematics(bb.geometry, p)
    th = np.where(ok[..., None], theta, 0.0)
    deg = np.degrees(th)
    ok &= np.all((deg >= limits.arm_min_deg) & (deg <= limits.arm_max_deg), axis=-1)
    pts = delta_points(bb.geometry, p, th)
    bar = pts.c - pts.e
    skew = np.degrees(np.arcsin(np.clip(np.abs(np.sum(bar * pts.t, -1)) / np.linalg.norm(bar, axis=-1), 0, 1)))
    return ok & np.all(skew <= limits.bar_skew_max_deg, axis=-1)


def delta_workspace_volume(designs, limits: DeltaLimits = DeltaLimits(), cells: int = 60) -> np.ndarray:
    """The workspace volume (m³) of each design: (nd,).  Each design's grid spans its reach:
    |x|, |y| ≤ R − r + L_a + L_b and z within ±(L_a + L_b) of the motor plane, shifted by h."""
    b = as_delta_batch(designs)
    g = b.geometry
    out = np.empty(len(b))
    for i in range(len(b)):  # one grid per design (its own box); each grid is evaluated in one batch
        reach = g.base_radius[i] - g.platform_radius[i] + g.upper_arm[i] + g.forearm[i]
        depth = g.upper_arm[i] + g.forearm[i]
        lo = np.array([-reach, -reach, -depth + g.tool_offset[i]])
        hi = np.array([reach, reach, depth + g.tool_offset[i]])
        axes = [lo[k] + (np.arange(cells) + 0.5) * (hi[k] - lo[k]) / cells for k in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(1, -1, 3)
        out[i] = delta_reachable(b.take(i), grid, limits).sum() * np.prod((hi - lo) / cells)
    return out
