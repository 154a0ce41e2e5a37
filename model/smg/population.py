"""A population of SMG designs evaluated in one call: what the optimiser asks of each design,
computed from the batch packed once (thesis Ch. 5–6).

* κ_t, κ_r (and λ_min(K22), λ_min(K11)) at the reference pose (3.42)–(3.49);
* along `cycle` samples of the test cycle (MODEL.md §8): the fraction of poses whose posture is
  evaluable (reachable, no Π-joint flattened) or, with `cycle_stiffness`, whose stiffness is, and
  then the indices' least and mean values over those poses;
* the workspace volume (MODEL.md §9);
* the lowest natural frequency at the reference pose and along the cycle (its least and mean),
  when `frequency` asks for them (``{"pose", "cycle_min", "cycle_mean"}``);

by one compiled pass over the designs (:func:`model.kernels.population.smg_population_batch`), the
frequencies by :func:`model.kernels.modal.smg_modal_batch` on the same packed batch.  With
``SMG_KERNELS=numpy`` the same values come from the separate NumPy evaluators
(:func:`~model.smg.evaluate.evaluate_stiffness`, :func:`~model.smg.evaluate.postures`,
:func:`~model.smg.workspace.workspace_volume`, :func:`~model.smg.dynamics.natural_frequencies`):
the reference the tests compare with.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..kernels import kernels_enabled
from .batch import DesignBatch
from .dynamics import natural_frequencies
from .evaluate import _poses, as_batch, evaluate_stiffness, postures
from .workspace import NODES, _gauss_legendre, default_limits, workspace_volume

__all__ = ["PopulationValues", "evaluate_population", "INDICES", "FREQUENCY_MODES"]

#: the indices in `PopulationValues.pose` and `.cycle_min` / `.cycle_mean` (N, N·m, N/m, N·m/rad)
INDICES = ("kappa_t", "kappa_r", "lambda_min_k22", "lambda_min_k11")
FREQUENCY_MODES = ("pose", "cycle_min", "cycle_mean")


@dataclass(frozen=True)
class PopulationValues:
    """Per design (nd,): `pose_ok` and `pose` {index: value at the reference pose (NaN unless ok)};
    `cycle_ok_fraction` (NaN without a cycle); `cycle_min`, `cycle_mean` {index: over the evaluable
    cycle poses} (empty unless `cycle_stiffness`; NaN where no pose is evaluable); `workspace` (m³);
    `frequency` {mode: lowest frequency (Hz)}."""

    pose_ok: np.ndarray
    pose: dict
    cycle_ok_fraction: np.ndarray
    cycle_min: dict = field(default_factory=dict)
    cycle_mean: dict = field(default_factory=dict)
    workspace: np.ndarray | None = None
    frequency: dict = field(default_factory=dict)


def evaluate_population(designs, *, cycle: int | None = None, cycle_stiffness: bool = False,
                        frequency=()) -> PopulationValues:
    """Everything of :class:`PopulationValues` for a DesignBatch (or designs) in one call; cycle: the
    number of cycle samples (None: no cycle quantity)."""
    batch = as_batch(designs)
    frequency = tuple(frequency)
    bad = [m for m in frequency if m not in FREQUENCY_MODES]
    if bad:
        raise ValueError(f"frequency: unknown mode {bad[0]!r} (one of {', '.join(FREQUENCY_MODES)})")
    if any(m != "pose" for m in frequency) and cycle is None:
        raise ValueError("frequency along the cycle: give the number of cycle samples")
    if cycle_stiffness and cycle is None:
        raise ValueError("cycle_stiffness: give the number of cycle samples")
    run = _compiled if kernels_enabled() else _reference
    out = run(batch, cycle, cycle_stiffness)
    out.frequency.update(_frequencies(batch, cycle, frequency))
    return out


def _reduce(values, ok, how):
    """Least or mean over the evaluable poses (NaN where none is)."""
    vals = np.where(ok, values, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmin(vals, axis=-1) if how == "min" else np.nanmean(vals, axis=-1)


def _reference(batch: DesignBatch, cycle, cycle_stiffness) -> PopulationValues:
    pose = evaluate_stiffness(batch)
    values = {k: getattr(pose, k)[:, 0] for k in INDICES}
    nd = len(batch)
    frac = np.full(nd, np.nan)
    lo, mean = {}, {}
    if cycle is not None and cycle_stiffness:
        cyc = evaluate_stiffness(batch, cycle=cycle)
        frac = cyc.ok.mean(axis=-1)
        for k in INDICES:
            lo[k] = _reduce(getattr(cyc, k), cyc.ok, "min")
            mean[k] = _reduce(getattr(cyc, k), cyc.ok, "mean")
    elif cycle is not None:
        frac = postures(batch, cycle=cycle).ok.mean(axis=-1)
    return PopulationValues(pose.ok[:, 0], values, frac, lo, mean, workspace_volume(batch.geometry))


def _compiled(batch: DesignBatch, cycle, cycle_stiffness) -> PopulationValues:
    from ..kernels.population import smg_population_batch

    arrays = batch.kernel_arrays
    nd = len(batch)
    ref = np.ascontiguousarray(batch.reference_pose, dtype=float)
    cyc = np.ascontiguousarray(_poses(batch, None, cycle), dtype=float) if cycle is not None else np.empty((nd, 0, 4))
    lim = default_limits()
    lim4 = np.array([lim.elbow_min_deg, lim.elbow_max_deg, lim.elevation_min_deg, lim.elevation_max_deg])
    gx, gw = _gauss_legendre(NODES)
    scal = np.empty((nd, 4))
    code = np.empty(nd, dtype=np.int64)
    frac = np.empty(nd)
    cscal = np.empty((nd, 2, 4))
    vol = np.empty(nd)
    smg_population_batch(*arrays, ref, cyc, bool(cycle_stiffness), lim4, gx, gw, scal, code, frac, cscal, vol)
    values = {k: scal[:, i] for i, k in enumerate(INDICES)}
    lo = {k: cscal[:, 0, i] for i, k in enumerate(INDICES)} if cycle_stiffness else {}
    mean = {k: cscal[:, 1, i] for i, k in enumerate(INDICES)} if cycle_stiffness else {}
    return PopulationValues(code == 0, values, frac, lo, mean, vol)


def _frequencies(batch: DesignBatch, cycle, modes) -> dict:
    out = {}
    if "pose" in modes:
        out["pose"] = natural_frequencies(batch, n=1).frequencies_hz[:, 0, 0]
    along = [m for m in modes if m != "pose"]
    if along:
        fc = natural_frequencies(batch, cycle=cycle, n=1)
        for m in along:
            out[m] = _reduce(fc.frequencies_hz[..., 0], fc.ok, m.removeprefix("cycle_"))
    return out
