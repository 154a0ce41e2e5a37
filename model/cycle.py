"""The smoothed industry pick-and-place test cycle (MODEL.md §7).

25 mm up, 300 mm across while the tool turns 180°, 25 mm down, and back along the same
path, in 0.5 s.  First half t ∈ [0, 0.25] s with τ = 0.05 s and the quintic
``S(x) = 10x³ − 15x⁴ + 6x⁵``:

* ``w(t) = S(t/τ)`` for t < τ, 1 on [τ, 0.25 − τ], ``S((0.25 − t)/τ)`` after;
  ``z = z_ref − 0.025 w`` (up is −Z);
* y: velocity ``V σ(t)`` with σ rising as S(t/τ), 1 in the middle, falling as
  S((0.25 − t)/τ); ``V = 0.3/(0.25 − τ) = 1.5 m/s``, ``y(0) = −0.15``;
* ``ψ(t) = −π/2 + π S(t/0.25)``, the tool angle; the platform turns ``φ = φ_ref + ψ/ρ``
  (ρ = rotation_ratio, an amplifying gear stage on the platform);

the second half is the first played backwards (y(0.5 − t) = y(t), etc.).  Samples
``t_i = 0.5 i/(n − 1)``, i = 0 … n − 1, both ends included.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np

__all__ = ["PERIOD", "TAU", "CycleProfile", "cycle_times", "cycle_profile", "sampled_profile", "cycle_poses",
           "shared_poses"]

PERIOD = 0.5
HALF = 0.25
TAU = 0.05
STROKE_Y = 0.3
LIFT_Z = 0.025
SPEED = STROKE_Y / (HALF - TAU)


def _s(x):
    return x**3 * (10 - 15 * x + 6 * x**2)


def _ds(x):
    return 30 * x**2 * (1 - x) ** 2


def _d2s(x):
    return 60 * x - 180 * x**2 + 120 * x**3


def _int_s(x):
    return x**4 * (2.5 - 3 * x + x**2)


@dataclass(frozen=True)
class CycleProfile:
    """y (m), w (lift fraction), ψ (rad) and their first and second time derivatives."""

    t: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    d2y: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    d2w: np.ndarray
    psi: np.ndarray
    dpsi: np.ndarray
    d2psi: np.ndarray


def cycle_times(n: int) -> np.ndarray:
    """The n sample instants t_i = 0.5 i/(n − 1) (s); n ≥ 2."""
    if int(n) != n or n < 2:
        raise ValueError(f"cycle samples: need an integer n >= 2, got {n!r}")
    return PERIOD * np.arange(int(n)) / (int(n) - 1)


def _first_half(t):
    """Profile on [0, 0.25] s (arrays)."""
    a = np.clip(t / TAU, 0, 1)
    b = np.clip((HALF - t) / TAU, 0, 1)
    rise, fall = t < TAU, t > HALF - TAU
    w = np.where(rise, _s(a), np.where(fall, _s(b), 1.0))
    dw = np.where(rise, _ds(a) / TAU, np.where(fall, -_ds(b) / TAU, 0.0))
    d2w = np.where(rise, _d2s(a) / TAU**2, np.where(fall, _d2s(b) / TAU**2, 0.0))
    y = np.where(
        rise,
        -STROKE_Y / 2 + SPEED * TAU * _int_s(a),
        np.where(fall, STROKE_Y / 2 - SPEED * TAU * _int_s(b), -STROKE_Y / 2 + SPEED * (TAU / 2 + (t - TAU))),
    )
    dy = SPEED * w
    d2y = SPEED * dw
    x = np.clip(t / HALF, 0, 1)
    psi = -np.pi / 2 + np.pi * _s(x)
    dpsi = np.pi * _ds(x) / HALF
    d2psi = np.pi * _d2s(x) / HALF**2
    return y, dy, d2y, w, dw, d2w, psi, dpsi, d2psi


def cycle_profile(t) -> CycleProfile:
    """The cycle's y, w, ψ and derivatives at times t (s), any shape, t ∈ [0, 0.5]."""
    t = np.asarray(t, dtype=float)
    if np.any((t < -1e-12) | (t > PERIOD + 1e-12)):
        raise ValueError("cycle_profile: t must lie in [0, 0.5] s")
    back = t > HALF
    tf = np.where(back, PERIOD - t, t)
    y, dy, d2y, w, dw, d2w, psi, dpsi, d2psi = _first_half(tf)
    sign = np.where(back, -1.0, 1.0)  # first derivatives change sign when played backwards
    return CycleProfile(t, y, sign * dy, d2y, w, sign * dw, d2w, psi, sign * dpsi, d2psi)


def sampled_profile(n: int) -> CycleProfile:
    """:func:`cycle_profile` at the n samples of :func:`cycle_times`, computed once per n (an
    optimiser asks for the same samples every generation); its arrays are read-only."""
    return _sampled_profile(cycle_times(n).size)


@lru_cache(maxsize=32)
def _sampled_profile(n: int) -> CycleProfile:
    prof = cycle_profile(cycle_times(n))
    for f in fields(prof):
        getattr(prof, f.name).flags.writeable = False
    return prof


def cycle_poses(reference_pose, rotation_ratio, n: int) -> np.ndarray:
    """Poses (x, y, z, φ) of P along the cycle: (..., n, 4).

    reference_pose: (..., 4); rotation_ratio ρ: (...,).
    """
    ref = np.asarray(reference_pose, dtype=float)
    rho = np.asarray(rotation_ratio, dtype=float)
    prof = sampled_profile(n)
    out = np.empty(np.broadcast_shapes(ref.shape[:-1], rho.shape) + (prof.t.size, 4))
    out[...] = ref[..., None, :]
    out[..., 1] += prof.y
    out[..., 2] -= LIFT_Z * prof.w
    out[..., 3] += prof.psi / rho[..., None]
    return out


def shared_poses(p: np.ndarray, nd: int) -> np.ndarray:
    """Poses p (n, k) shared by nd designs as a read-only (nd, n, k) view: broadcast, or for one
    design p[None] (what broadcasting gives, at a fraction of its cost: a single design-pose's call
    ~10 µs faster on a slow day)."""
    if nd != 1:
        return np.broadcast_to(p, (nd,) + p.shape)
    v = p[None]
    v.flags.writeable = False
    return v
