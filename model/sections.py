"""Cross-section properties of Π-joint members (MODEL.md §10).

Each section gives, per member: EA (N), GJ (N·m²), EI_n (N·m², bending about the hinge
axis n, i.e. in the parallelogram's plane), EI_p (N·m², bending about p = n × d) and the
mass per length (kg/m).  Formulas are the ones MODEL.md §10 fixes so that every
implementation agrees to rounding:

* ``round`` (solid, diameter D): A = πD²/4, I = πD⁴/64 about both axes, J = πD⁴/32.
* ``rect_tube`` (isotropic hollow rectangle, outer b = width_n along n, h = depth_p
  along p, wall t): A and both I exact (outer minus inner rectangle); J by Bredt on
  the mid-line, ``4 A_m² t / S_m`` with A_m = (b − t)(h − t), S_m = 2(b − t) + 2(h − t).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SectionProperties", "round_section", "rect_tube_section"]


@dataclass(frozen=True)
class SectionProperties:
    """Stiffness and mass properties of a member's section, arrays of one shape."""

    ea: np.ndarray
    gj: np.ndarray
    ei_n: np.ndarray
    ei_p: np.ndarray
    mass_per_length: np.ndarray


def round_section(diameter, e, g, rho) -> SectionProperties:
    """Solid round bar of diameter D (m) of an isotropic material (E, G in Pa, ρ in kg/m³)."""
    d = np.asarray(diameter, dtype=float)
    area = np.pi * d**2 / 4
    inertia = np.pi * d**4 / 64
    polar = np.pi * d**4 / 32
    return SectionProperties(e * area, g * polar, e * inertia, e * inertia, rho * area)


def rect_tube_section(width_n, depth_p, wall, e, g, rho) -> SectionProperties:
    """Hollow rectangle, outer width_n (along n) × depth_p (along p), wall t (all m).

    I_n (about n) = (b h³ − (b − 2t)(h − 2t)³)/12, I_p (about p) likewise with b, h swapped.
    """
    b = np.asarray(width_n, dtype=float)
    h = np.asarray(depth_p, dtype=float)
    t = np.asarray(wall, dtype=float)
    bi, hi = b - 2 * t, h - 2 * t
    area = b * h - bi * hi
    i_n = (b * h**3 - bi * hi**3) / 12
    i_p = (h * b**3 - hi * bi**3) / 12
    am = (b - t) * (h - t)
    sm = 2 * (b - t) + 2 * (h - t)
    j = 4 * am**2 * t / sm
    return SectionProperties(e * area, g * j, e * i_n, e * i_p, rho * area)
