"""Exact interpolation of matrices that are trigonometric polynomials of one angle.

A matrix function ``A(ψ) = c_0 + Σ_{k=1..m} (a_k cos kψ + b_k sin kψ)`` of degree m is
fixed by its values at the 2m + 1 angles ``ψ_s = 2π s/(2m + 1)`` (a discrete Fourier
transform).  The evaluator uses this for Π-joint stiffnesses, which are such polynomials
of the link angle (see :func:`model.pi_joint.pi_joint_fourier`): a few engine
evaluations per design then serve any number of poses, exactly up to rounding.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sample_angles", "basis", "fit", "evaluate", "evaluate_many"]


def sample_angles(degree: int) -> np.ndarray:
    """The 2m + 1 equispaced sample angles (rad)."""
    return 2 * np.pi * np.arange(2 * degree + 1) / (2 * degree + 1)


def basis(angle, degree: int) -> np.ndarray:
    """[1, cos ψ, sin ψ, …, cos mψ, sin mψ]: (...,) -> (..., 2m + 1)."""
    a = np.asarray(angle, dtype=float)
    cols = [np.ones_like(a)]
    for k in range(1, degree + 1):
        cols += [np.cos(k * a), np.sin(k * a)]
    return np.stack(cols, axis=-1)


def fit(samples, degree: int, axis: int = -3) -> np.ndarray:
    """Coefficients from samples at :func:`sample_angles`; the sample axis becomes the
    coefficient axis (default: the one before a trailing matrix)."""
    n = 2 * degree + 1
    weights = basis(sample_angles(degree), degree).T * np.r_[1.0, np.full(2 * degree, 2.0)][:, None] / n
    samples = np.moveaxis(np.asarray(samples, dtype=float), axis, -1)
    return np.moveaxis(samples @ weights.T, -1, axis)


def evaluate(coef, angle, degree: int) -> np.ndarray:
    """A(ψ) from coefficients (..., 2m + 1, r, c) at angles (...,) -> (..., r, c)."""
    coef = np.asarray(coef)
    b = basis(angle, degree)[..., None, :]
    flat = coef.reshape(coef.shape[:-2] + (coef.shape[-2] * coef.shape[-1],))
    out = b @ flat
    return out.reshape(out.shape[:-2] + coef.shape[-2:])


def evaluate_many(coef, angles, degree: int) -> np.ndarray:
    """A(ψ) at many angles per coefficient set, as one matrix product per set.

    coef: (..., 2m + 1, r, c); angles: (..., n) with the same leading axes.
    Returns (..., n, r, c).  Equivalent to :func:`evaluate` with broadcasting, but the
    n evaluations of one set are a single (n × (2m+1)) @ ((2m+1) × rc) product.
    """
    coef = np.asarray(coef)
    flat = coef.reshape(coef.shape[:-2] + (coef.shape[-2] * coef.shape[-1],))
    out = basis(angles, degree) @ flat
    return out.reshape(out.shape[:-1] + coef.shape[-2:])
