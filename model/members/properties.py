"""A member section's properties as arrays (MODEL.md §10): EA, GJ, EI_n, EI_p and mass per
length of a validated section, the CLT of a laminate's wall, a given matrix section's 12×12,
and the Euler–Bernoulli length scaling."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..springs import free_free_from_clamped
from .laminate import Laminate, PlyArrays, laminate
from .sections import (
    SectionProperties,
    laminate_box_section,
    laminate_tube_section,
    rect_tube_section,
    round_section,
)

__all__ = ["section_properties", "section_laminate", "section_matrix", "length_scaling"]


def section_laminate(section, materials) -> Laminate:
    """CLT of a laminate section's wall (`laminate_tube`, `laminate_box`); computed once per
    (layup, ply material) and shared (a population's members vary in size far more than in layup)."""
    m = materials[section.material]
    return _laminate_of(tuple(float(a) for a in section.layup), m.model_dump_json())


@lru_cache(maxsize=4096)
def _laminate_of(layup: tuple, material_json: str) -> Laminate:
    from ..parts import PlyMaterial

    ply = PlyArrays.from_material(PlyMaterial.model_validate_json(material_json))
    lam = laminate(np.array(layup, dtype=float), ply)
    for v in vars(lam).values():  # shared between callers: read-only
        if isinstance(v, np.ndarray):
            v.flags.writeable = False
    return lam


def section_properties(section, materials) -> SectionProperties:
    """EA, GJ, EI_n, EI_p, mass/length of one validated section (MODEL.md §10).

    A `matrix` section has no beam properties: zeros, and its mass per length.
    """
    kind = section.kind
    if kind == "matrix":
        z = np.zeros(())
        return SectionProperties(z, z, z, z, np.asarray(section.mass_per_length))
    if kind in ("laminate_tube", "laminate_box"):
        lam = section_laminate(section, materials)
        if kind == "laminate_tube":
            return laminate_tube_section(section.diameter, lam.thickness, lam.Ex, lam.Gxy, lam.mass_per_area)
        return laminate_box_section(section.width_n, section.depth_p, lam.thickness, lam.Ex, lam.Gxy,
                                    lam.mass_per_area)
    mat = materials[section.material]
    if kind == "round":
        return round_section(section.diameter, mat.E, mat.G, mat.rho)
    if kind == "rect_tube":
        return rect_tube_section(section.width_n, section.depth_p, section.wall, mat.E, mat.G, mat.rho)
    raise ValueError(f"unknown section kind {kind!r}")  # unreachable after validation


def section_matrix(section) -> np.ndarray:
    """A `matrix` section's member 12×12 in the joint frame (a 6×6 is expanded)."""
    k = np.array(section.stiffness, dtype=float)
    if k.shape == (6, 6):
        k = free_free_from_clamped(k, np.zeros(3), np.array([section.length, 0.0, 0.0]))
    return k


def length_scaling(length) -> np.ndarray:
    """The factors s_ij = d_i d_j with which an Euler–Bernoulli member's 12×12 at unit length
    becomes the one at length L: ``K(L) = D K(1) D``, D = diag(d) per end with d = L^-1/2 for
    the three rotations and the axial displacement and L^-3/2 for the two transverse
    displacements (EA/L, GJ/L, 4EI/L, 6EI/L², 12EI/L³ all follow).  A Schur complement
    commutes with such a diagonal congruence, so hinge condensation scales the same way.
    length (...,) → (..., 12, 12).
    """
    length = np.asarray(length, dtype=float)[..., None]
    r, t = length**-0.5, length**-1.5
    d = np.concatenate([r, r, r, r, t, t, r, r, r, r, t, t], axis=-1)
    return d[..., :, None] * d[..., None, :]
