"""Cross-section properties of Π-joint members (MODEL.md §10).

Each section gives, per member: EA (N), GJ (N·m²), EI_n (N·m², bending about the hinge
axis n, i.e. in the parallelogram's plane), EI_p (N·m², bending about p = n × d) and the
mass per length (kg/m).  Formulas are the ones MODEL.md §10 fixes so that every
implementation agrees to rounding:

* ``round`` (solid, diameter D): A = πD²/4, I = πD⁴/64 about both axes, J = πD⁴/32.
* ``rect_tube`` (isotropic hollow rectangle, outer b = width_n along n, h = depth_p
  along p, wall t): A and both I exact (outer minus inner rectangle); J by Bredt on
  the mid-line, ``4 A_m² t / S_m`` with A_m = (b − t)(h − t), S_m = 2(b − t) + 2(h − t).
* ``laminate_tube``, ``laminate_box``: thin-walled mid-line formulas with the laminate's
  membrane moduli E_x = 1/(t a11), G_xy = 1/(t a66) (a = A⁻¹), see the functions.
* ``matrix``: a stiffness computed elsewhere (FEA); no properties here (`model.batch`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "SectionProperties",
    "round_section",
    "rect_tube_section",
    "laminate_tube_section",
    "laminate_box_section",
]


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


def laminate_tube_section(diameter, thickness, ex, gxy, mass_per_area) -> SectionProperties:
    """Thin-walled circular tube of a laminate (MODEL.md §10).

    diameter D: outer diameter (m); thickness t = plies × ply thickness (m); the
    laminate's membrane moduli E_x, G_xy (Pa, x along the member) and mass per area
    (kg/m²).  Mid-line radius r = (D − t)/2; ``EA = 2πrtE_x``, ``EI = πr³tE_x`` (both
    axes), ``GJ = 2πr³tG_xy``, mass 2πr × mass per area.

    Thin-wall assumptions: the wall is a membrane on its mid-line (bending stiffness of
    the wall itself and t²/r² terms neglected: for an isotropic wall EI is low by the
    factor 1/(1 + t²/(4r²)) against the exact thick tube, EA is exact); the laminate acts
    through its membrane moduli only (see `model.laminate`: B and A16/A26 couplings are
    not captured); the wall is not curved enough to change the laminate's properties.
    """
    d = np.asarray(diameter, dtype=float)
    t = np.asarray(thickness, dtype=float)
    r = (d - t) / 2
    return SectionProperties(
        2 * np.pi * r * t * ex, 2 * np.pi * r**3 * t * gxy, np.pi * r**3 * t * ex, np.pi * r**3 * t * ex,
        2 * np.pi * r * np.asarray(mass_per_area),
    )


def laminate_box_section(width_n, depth_p, thickness, ex, gxy, mass_per_area) -> SectionProperties:
    """Thin-walled rectangular box with laminate walls (MODEL.md §10).

    Outer width_n b (along n), depth_p h (along p), wall t (m); mid-line b' = b − t,
    h' = h − t.  ``EA = 2(b' + h')tE_x``; ``EI_n = E_x(t h'³/6 + b' t h'²/2)`` (about n,
    the two walls normal to p at ±h'/2 plus the two webs), ``EI_p = E_x(t b'³/6 + h' t b'²/2)``;
    ``GJ = G_xy · 4(b'h')² t/(2b' + 2h')`` (Bredt, closed single cell); mass
    2(b' + h') × mass per area.

    Thin-wall assumptions: walls are membranes on the mid-line (their own bending and
    the corners' overlap neglected: against the exact isotropic hollow rectangle EA is
    exact, EI is low by O(t²/h'²)); the laminate acts through its membrane moduli only;
    all four walls carry the same layup.
    """
    b = np.asarray(width_n, dtype=float) - np.asarray(thickness, dtype=float)
    h = np.asarray(depth_p, dtype=float) - np.asarray(thickness, dtype=float)
    t = np.asarray(thickness, dtype=float)
    return SectionProperties(
        2 * (b + h) * t * ex,
        gxy * 4 * (b * h) ** 2 * t / (2 * b + 2 * h),
        ex * (t * h**3 / 6 + b * t * h**2 / 2),
        ex * (t * b**3 / 6 + h * t * b**2 / 2),
        2 * (b + h) * np.asarray(mass_per_area),
    )
