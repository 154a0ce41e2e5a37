"""A member's largest stress from its section forces, per section kind (MODEL.md §10): the
factors that turn the axial force N (N), the bending moment M (N·m, its magnitude) and the
torque T (N·m) at a cross-section into the normal stress σ = N/A + M c/I and the shear
stress τ of torsion, combined as von Mises' σ_vm = sqrt(σ² + 3τ²) (Pa).

* round (solid, diameter d): A = πd²/4, c/I = (d/2)/(πd⁴/64), τ = T (d/2)/(πd⁴/32);
* rect_tube (b × h, wall t): A and I_n, I_p of the hollow rectangle; the bending factor is the
  larger of (h/2)/I_n and (b/2)/I_p (conservative for a moment about a skew axis); Bredt's
  τ = T/(2 A_m t), A_m = (b − t)(h − t);
* laminate_tube (d, wall t = plies × ply thickness, mid-line radius r = (d − t)/2): the wall
  as a membrane, A = 2πrt, I = πr³t, c = d/2, τ = T/(2πr²t); σ is the laminate's mean membrane
  stress along the member;
* laminate_box (b × h, wall t, mid-line b' = b − t, h' = h − t): A = 2(b' + h')t, the thin-wall
  I_n, I_p of `laminate_box_section`, c = h/2 or b/2, τ = T/(2 b'h' t);
* a `matrix` section has no geometry: no stress.

The allowable is the material's `allowable_stress`, or else its `yield_strength` (isotropic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["StressFactors", "stress_factors"]


@dataclass(frozen=True)
class StressFactors:
    """σ = axial |N| + bending M (Pa per N, per N·m); τ = torsion |T| (Pa per N·m); the
    allowable (Pa)."""

    axial: float
    bending: float
    torsion: float
    allowable: float

    def von_mises(self, n, m, t):
        """σ_vm (Pa) of section forces N, M, T (arrays broadcast)."""
        import numpy as np

        sigma = self.axial * np.abs(n) + self.bending * np.abs(m)
        return np.sqrt(sigma**2 + 3.0 * (self.torsion * t) ** 2)


def stress_factors(section, materials: dict, where: str = "section") -> StressFactors:
    """The factors of one validated section (ValueError naming `where` when it has no geometry or
    its material no allowable)."""
    kind = section.kind
    if kind == "matrix":
        raise ValueError(f"{where}: a matrix section has no geometry to compute a stress from")
    mat = materials[section.material]
    allow = getattr(mat, "allowable_stress", None) or getattr(mat, "yield_strength", None)
    if allow is None:
        raise ValueError(f"materials.{section.material}: a stress needs its `allowable_stress` "
                         f"(or, isotropic, `yield_strength`) (Pa)")
    if kind == "round":
        d = section.diameter
        return StressFactors(4 / (math.pi * d * d), (d / 2) / (math.pi * d**4 / 64), (d / 2) / (math.pi * d**4 / 32),
                             allow)
    if kind == "rect_tube":
        b, h, t = section.width_n, section.depth_p, section.wall
        bi, hi = b - 2 * t, h - 2 * t
        area = b * h - bi * hi
        i_n = (b * h**3 - bi * hi**3) / 12
        i_p = (h * b**3 - hi * bi**3) / 12
        return StressFactors(1 / area, max((h / 2) / i_n, (b / 2) / i_p), 1 / (2 * (b - t) * (h - t) * t), allow)
    t = len(section.layup) * mat.t
    if kind == "laminate_tube":
        d = section.diameter
        r = (d - t) / 2
        return StressFactors(1 / (2 * math.pi * r * t), (d / 2) / (math.pi * r**3 * t), 1 / (2 * math.pi * r * r * t),
                             allow)
    if kind == "laminate_box":
        b, h = section.width_n - t, section.depth_p - t
        i_n = t * h**3 / 6 + b * t * h**2 / 2
        i_p = t * b**3 / 6 + h * t * b**2 / 2
        return StressFactors(1 / (2 * (b + h) * t), max((section.depth_p / 2) / i_n, (section.width_n / 2) / i_p),
                             1 / (2 * b * h * t), allow)
    raise ValueError(f"{where}: unknown section kind {kind!r}")
