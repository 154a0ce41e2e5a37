"""Objectives and constraints of a whole population, batched.

Each objective's natural value (κ_t in N, κ_r in N·m, moving mass in kg, the lowest
natural frequency in Hz, the workspace volume in m³) is normalised by the base design's
(``F = −v/v0`` maximised, ``F = v/v0`` minimised, pymoo minimises).  Constraints, each
≤ 0 when met: the design is usable and its reference pose reachable (l2, l3 > 0 among
them), every cycle pose reachable (option), workspace ≥ V_min, lowest frequency ≥ f_min
(option), and limits on any of the five quantities (`constraints.limits`: a mass budget).  An
unusable design gets F = 0 (never a NaN) and a positive violation, with its
reason kept.  Populations are split into fixed chunks (`evaluation.chunk` designs),
evaluated one after the other or on a Dask cluster: the same chunks either way, so the
results are identical.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from model.smg.constructions import joint_masses
from model.smg.population import evaluate_population

from .design_space import DesignSpace
from .spec import OBJECTIVES, RunSpec

__all__ = ["Evaluation", "evaluate_chunk", "objective_label", "reference_key", "Context", "front_columns"]

#: the columns of a front row after the design parameters and the objectives
EXTRA_COLUMNS = ("workspace_m3", "cycle_ok_fraction", "kappa_t_pose", "kappa_r_pose", "mass_kg", "sii")


def objective_label(o) -> str:
    """Column name of an objective: `kappa_t`, `kappa_t_cycle_min`, …"""
    return o.name if o.mode == "pose" or o.name in ("mass", "workspace") else f"{o.name}_{o.mode}"


@dataclass
class Evaluation:
    """Per design of a chunk: F (n, n_obj), G (n, n_con), natural objective values
    {label: (n,)}, extra columns {name: (n,)} (workspace, SII, …) and reasons (n,)."""

    F: np.ndarray
    G: np.ndarray
    values: dict
    extra: dict
    reason: np.ndarray

    @staticmethod
    def concat(parts: list[Evaluation]) -> Evaluation:
        return Evaluation(
            np.concatenate([p.F for p in parts]), np.concatenate([p.G for p in parts]),
            {k: np.concatenate([p.values[k] for p in parts]) for k in parts[0].values},
            {k: np.concatenate([p.extra[k] for p in parts]) for k in parts[0].extra},
            np.concatenate([p.reason for p in parts]),
        )


def raw_values(spec: RunSpec, batch) -> dict:
    """Natural objective values and constraint quantities of a DesignBatch (all usable), from one
    population evaluation (:func:`model.smg.population.evaluate_population`)."""
    wanted = list(spec.objectives) + list(spec.constraints.limits)
    cycle_kappa = any(o.mode != "pose" and o.name.startswith("kappa") for o in wanted)
    modes = {o.mode for o in wanted if o.name == "frequency"}
    if spec.constraints.frequency_min_hz is not None:
        modes.add("pose")
    need_cycle = cycle_kappa or spec.constraints.cycle_reachable or bool(modes - {"pose"})
    pv = evaluate_population(batch, cycle=spec.evaluation.samples if need_cycle else None,
                             cycle_stiffness=cycle_kappa, frequency=sorted(modes))
    out = {"pose_ok": pv.pose_ok, "kappa_t_pose": pv.pose["kappa_t"], "kappa_r_pose": pv.pose["kappa_r"]}
    if cycle_kappa or spec.constraints.cycle_reachable:
        out["cycle_ok_fraction"] = pv.cycle_ok_fraction
    for m, vals in (("cycle_min", pv.cycle_min), ("cycle_mean", pv.cycle_mean)):
        for k in ("kappa_t", "kappa_r"):
            if k in vals:
                out[f"{k}_{m}"] = vals[k]
    for m, v in pv.frequency.items():
        out[f"frequency_{m}"] = v
    b = batch.bodies.mass
    out["mass"] = 2 * np.sum(joint_masses(batch), axis=-1) + 2 * b[:, :3].sum(-1) + b[:, 3]
    out["workspace"] = pv.workspace
    out["n"] = len(batch)
    return out


def check_base_values(field: str, ref: dict, labels: list[str]) -> None:
    """The base design's values (`ref`, with its `pose_ok`) can normalise the objectives `labels`:
    else ValueError naming `field` (its reference pose cannot be evaluated) or the objective."""
    if not ref["pose_ok"]:
        raise ValueError(f"{field}: the base design's reference pose cannot be evaluated "
                         "(out of reach or a mechanism); the objectives are normalised by it")
    for label in labels:
        v = ref[label]
        if not np.isfinite(v) or v == 0:
            raise ValueError(f"objectives: the base design's {label} is {v:g}; an objective is "
                             "normalised by the base design's value, which must be finite and non-zero")


@dataclass
class Context:
    """What every chunk needs: the spec, the design space, the base design's values."""

    spec: RunSpec
    space: DesignSpace
    reference: dict

    @classmethod
    def build(cls, spec: RunSpec, space: DesignSpace) -> Context:
        from model import DesignBatch

        raw = raw_values(spec, DesignBatch.from_designs(space.base))
        ref = {k: (float(v[0]) if isinstance(v, np.ndarray) else v) for k, v in raw.items()}
        check_base_values("base_design", ref, [reference_key(o) for o in spec.objectives])
        return cls(spec, space, ref)

    def v_min(self) -> float:
        c = self.spec.constraints
        if c.workspace_min_m3 is not None:
            return c.workspace_min_m3
        return (c.workspace_min_ratio or 0.0) * self.reference["workspace"]


def front_columns(spec: RunSpec) -> list[str]:
    """The column names of the spec's front rows (`RunResult.rows`), known before any row is."""
    from .design_space import parameter_columns

    labels = [objective_label(o) for o in spec.objectives]
    return parameter_columns(spec.design_space) + ["l2", "l3"] + labels + list(EXTRA_COLUMNS)


def constraint_labels(spec: RunSpec) -> list[str]:
    """The constraint columns G of the SMG's named spaces, in order."""
    c = spec.constraints
    out = ["usable"] + (["cycle"] if c.cycle_reachable else []) + ["workspace"] + (
        ["frequency"] if c.frequency_min_hz is not None else [])
    for lim in c.limits:
        key = reference_key(lim)
        out += ([f"{key}>={lim.min:g}"] if lim.min is not None else []) + (
            [f"{key}<={lim.max:g}"] if lim.max is not None else [])
    return out


def reference_key(o) -> str:
    """The key of an objective's value in `raw_values` and in the base design's reference."""
    return o.name if o.name in ("mass", "workspace") else f"{o.name}_{o.mode}"


def evaluate_chunk(ctx: Context, x) -> Evaluation:
    """Objectives and constraints of designs x (n, n_var) (see the module doc)."""
    spec = ctx.spec
    x = np.atleast_2d(np.asarray(x, dtype=float))
    n = len(x)
    batch, index, reason = ctx.space.decode(x)
    objs = spec.objectives
    cons = constraint_labels(spec)
    F = np.zeros((n, len(objs)))
    G = np.zeros((n, len(cons)))
    G[:, 0] = 1.0
    values = {objective_label(o): np.full(n, np.nan) for o in objs}
    extra = {k: np.full(n, np.nan) for k in EXTRA_COLUMNS}
    if batch is not None and len(index):
        raw = raw_values(spec, batch)
        ok = batch.valid & raw["pose_ok"]
        rows = index[ok]
        reason[index[~ok & (reason[index] == "")]] = "reference pose not evaluable"
        for j, o in enumerate(objs):
            v = raw[reference_key(o)][ok]
            values[objective_label(o)][rows] = v
            sense = OBJECTIVES[o.name][1]
            F[rows, j] = -sense * np.nan_to_num(v, nan=0.0) / ctx.reference[reference_key(o)]
        G[rows, 0] = 0.0
        col = 1
        if spec.constraints.cycle_reachable:
            G[rows, col] = 1.0 - raw["cycle_ok_fraction"][ok]
            extra["cycle_ok_fraction"][rows] = raw["cycle_ok_fraction"][ok]
            col += 1
        vmin = ctx.v_min()
        G[rows, col] = (vmin - raw["workspace"][ok]) / max(vmin, 1e-12) if vmin > 0 else -raw["workspace"][ok]
        col += 1
        if spec.constraints.frequency_min_hz is not None:
            fmin = spec.constraints.frequency_min_hz
            G[rows, col] = (fmin - raw["frequency_pose"][ok]) / fmin
            col += 1
        for lim in spec.constraints.limits:  # a library quantity bounded: (v − max)/|max|, (min − v)/|min|
            v = raw[reference_key(lim)][ok]
            for bound, sign in ((lim.min, -1.0), (lim.max, 1.0)):
                if bound is not None:
                    G[rows, col] = sign * (v - bound) / max(abs(bound), 1e-12)
                    col += 1
        extra["workspace_m3"][rows] = raw["workspace"][ok]
        extra["kappa_t_pose"][rows] = raw["kappa_t_pose"][ok]
        extra["kappa_r_pose"][rows] = raw["kappa_r_pose"][ok]
        extra["mass_kg"][rows] = raw["mass"][ok]
        extra["sii"][rows] = 0.5 * (raw["kappa_t_pose"][ok] / ctx.reference["kappa_t_pose"]
                                    + raw["kappa_r_pose"][ok] / ctx.reference["kappa_r_pose"])
    G = np.nan_to_num(G, nan=1.0)
    return Evaluation(F, G, values, extra, reason)
