"""Fourier analysis of the test cycle and the resonance check (thesis §4.6, (4.66)–(4.69)).

The cycle is periodic with T = 0.5 s (fundamental f0 = 2 Hz).  Each motion (y, z, the tool
angle ψ) is ``s(t) = A_0 + Σ_k A_k cos(2πk f0 t + φ_k)``; by Parseval (4.68) the mean square
of the remainder after H harmonics is ``Σ_{k>H} A_k²/2``.  "Harmonics needed" is the
smallest H whose remainder's rms is below a tolerance (default 10⁻³) times the motion's
own rms about its mean (relative, so that y in m and ψ in rad compare).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cycle import LIFT_Z, PERIOD, cycle_profile

__all__ = ["MOTIONS", "CycleHarmonics", "cycle_harmonics", "resonance_check", "FUNDAMENTAL_HZ"]

MOTIONS = ("y", "z", "psi")
FUNDAMENTAL_HZ = 1.0 / PERIOD


@dataclass(frozen=True)
class CycleHarmonics:
    """amplitude (3, K+1): A_k of y (m), z (m), ψ (rad) for k = 0 … K; phase (3, K+1) rad;
    rms (3,) of each motion about its mean; remainder (3, K+1): rms of what H = 0 … K
    harmonics leave, relative to `rms` (Parseval); needed (3,): harmonics for `tol`."""

    amplitude: np.ndarray
    phase: np.ndarray
    rms: np.ndarray
    remainder: np.ndarray
    needed: np.ndarray
    tol: float
    samples: np.ndarray  # (3, N) the sampled motions, t_i = T i/N
    mean: np.ndarray  # (3,) signed A_0

    def reconstruct(self, harmonics: int, t) -> np.ndarray:
        """The motions rebuilt from the first `harmonics` harmonics at times t: (3, len(t))."""
        t = np.asarray(t, dtype=float)
        k = np.arange(1, harmonics + 1)
        arg = 2 * np.pi * FUNDAMENTAL_HZ * k[:, None] * t[None, :]
        a, ph = self.amplitude[:, 1 : harmonics + 1, None], self.phase[:, 1 : harmonics + 1, None]
        return self.mean[:, None] + np.sum(a * np.cos(arg[None] + ph), axis=1)


def cycle_harmonics(samples: int = 4096, tol: float = 1e-3) -> CycleHarmonics:
    """Harmonic amplitudes of y, z − z_ref and ψ over one cycle from `samples` instants."""
    t = PERIOD * np.arange(samples) / samples
    p = cycle_profile(t)
    sig = np.stack([p.y, -LIFT_Z * p.w, p.psi])
    c = np.fft.rfft(sig, axis=-1) / samples
    amp = 2 * np.abs(c)
    amp[:, 0] = np.abs(c[:, 0])
    if samples % 2 == 0:
        amp[:, -1] = np.abs(c[:, -1])
    phase = np.angle(c)
    mean = c[:, 0].real
    rms = np.sqrt(np.mean((sig - mean[:, None]) ** 2, axis=-1))
    power = amp**2 / 2
    power[:, 0] = 0.0
    # Σ_{k>H} from the top down (no cancellation): entry H is what H harmonics leave
    above = np.concatenate([np.cumsum(power[:, ::-1], -1)[:, ::-1][:, 1:], np.zeros((3, 1))], -1)
    tail = np.sqrt(above)
    remainder = tail / rms[:, None]
    needed = np.argmax(remainder < tol, axis=-1)
    return CycleHarmonics(amp, phase, rms, remainder, needed, tol, sig, mean)


def resonance_check(frequencies_hz, harmonics: CycleHarmonics | None = None) -> dict[str, np.ndarray]:
    """For each natural frequency: the harmonic number it falls on (nearest multiple of
    f0 = 2 Hz) and that harmonic's amplitude in each motion, normalised by the motion's
    largest harmonic amplitude.  frequencies_hz (...,) → {"harmonic": (...), "y", "z",
    "psi": (...)} (0 beyond the analysed harmonics)."""
    h = harmonics or cycle_harmonics()
    f = np.asarray(frequencies_hz, dtype=float)
    k = np.rint(f / FUNDAMENTAL_HZ).astype(int)
    top = h.amplitude.shape[1] - 1
    out = {"harmonic": k}
    for i, name in enumerate(MOTIONS):
        norm = h.amplitude[i, 1:].max()
        vals = np.where((k >= 1) & (k <= top), h.amplitude[i, np.clip(k, 0, top)], 0.0) / norm
        out[name] = vals
    return out
