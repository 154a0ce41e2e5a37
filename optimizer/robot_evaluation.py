"""Objectives and constraints of a population over a design space by variables (any robot).

Each objective's natural value (`optimizer.quantities`) is normalised by the base design's
(``F = −v/|v0|`` maximised, ``F = v/|v0|`` minimised; pymoo minimises).  Constraints, each ≤ 0
when met: the design is valid and its reference pose evaluable; every cycle pose evaluable
(option); the required workspace reached everywhere (option: the fraction missed); each limit
(``(v − max)/|max|``, ``(min − v)/|min|``); `workspace_min_m3` and `frequency_min_hz` as for the
SMG's spaces when given (the SMG spaces' `workspace_min_ratio` does not apply).  An unusable
design gets F = 0 and a positive violation, with its reason.  Populations are split into the
same fixed chunks as the SMG's evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .evaluation import Evaluation, check_base_values
from .named_space import NamedDesignSpace
from .quantities import population_quantities, quantity_label
from .spec import OBJECTIVES, ObjectiveSpec, RunSpec

__all__ = ["RobotContext", "evaluate_robot_chunk", "robot_front_columns", "constraint_names"]


def _workspace_floor(spec: RunSpec) -> bool:
    """A floor on the workspace volume (m³): `workspace_min_m3` (the SMG spaces' default ratio to
    the base design does not apply here: a volume is a limit, `{"name": "workspace", "min": …}`)."""
    return spec.constraints.workspace_min_m3 is not None


def _wanted(spec: RunSpec) -> list:
    wanted = list(spec.objectives) + list(spec.constraints.limits)
    if _workspace_floor(spec):
        wanted.append(ObjectiveSpec(name="workspace"))
    if spec.constraints.frequency_min_hz is not None:
        wanted.append(ObjectiveSpec(name="frequency", mode="pose"))
    return wanted


def constraint_names(spec: RunSpec) -> list[str]:
    """The constraint columns G, in order."""
    c = spec.constraints
    names = ["usable"] + (["cycle"] if c.cycle_reachable else []) + (
        ["required_workspace"] if c.required_workspace is not None else [])
    for lim in c.limits:
        label = quantity_label(lim)
        names += ([f"{label}>={lim.min:g}"] if lim.min is not None else []) + (
            [f"{label}<={lim.max:g}"] if lim.max is not None else [])
    names += (["workspace"] if _workspace_floor(spec) else []) + (
        ["frequency"] if c.frequency_min_hz is not None else [])
    return names


def robot_front_columns(spec: RunSpec) -> list[str]:
    """The front rows' columns: variables, objectives, then the constraint quantities."""
    labels = [quantity_label(o) for o in spec.objectives]
    extra = [quantity_label(o) for o in spec.constraints.limits if quantity_label(o) not in labels]
    c = spec.constraints
    extra += (["cycle_ok_fraction"] if c.cycle_reachable else []) + (
        ["required_missed"] if c.required_workspace is not None else [])
    return [v.label for v in spec.design_space.variables] + labels + extra


@dataclass
class RobotContext:
    """What every chunk needs: the spec, the design space, the base design's values."""

    spec: RunSpec
    space: NamedDesignSpace
    reference: dict

    @classmethod
    def build(cls, spec: RunSpec, space: NamedDesignSpace) -> RobotContext:
        raw = population_quantities([space.base], _wanted(spec), spec.evaluation.samples,
                                    spec.constraints.cycle_reachable, spec.constraints.required_workspace)
        ref = {k: float(v[0]) for k, v in raw.items()}
        check_base_values("robot", ref, [quantity_label(o) for o in spec.objectives])
        return cls(spec, space, ref)

    def v_min(self) -> float:
        c = self.spec.constraints
        if c.workspace_min_m3 is not None:
            return c.workspace_min_m3
        return 0.0


def evaluate_robot_chunk(ctx: RobotContext, x) -> Evaluation:
    """Objectives and constraints of designs x (n, n_var) (see the module doc)."""
    spec, c = ctx.spec, ctx.spec.constraints
    x = np.atleast_2d(np.asarray(x, dtype=float))
    n = len(x)
    designs, index, reason = ctx.space.decode(x)
    labels = [quantity_label(o) for o in spec.objectives]
    cols = robot_front_columns(spec)[len(spec.design_space.variables):]
    F = np.zeros((n, len(labels)))
    G = np.zeros((n, len(constraint_names(spec))))
    G[:, 0] = 1.0
    values = {lab: np.full(n, np.nan) for lab in labels}
    extra = {k: np.full(n, np.nan) for k in cols if k not in labels}
    if len(index):
        raw = population_quantities(designs, _wanted(spec), spec.evaluation.samples, c.cycle_reachable,
                                    c.required_workspace)
        ok = raw["pose_ok"]
        rows = index[ok]
        reason[index[~ok]] = "reference pose not evaluable (out of reach or a mechanism)"
        lost = np.zeros(len(rows), dtype=bool)  # an objective that could not be evaluated: unusable
        for j, (o, lab) in enumerate(zip(spec.objectives, labels)):
            v = raw[lab][ok]
            values[lab][rows] = v
            bad = ~np.isfinite(v)
            reason[rows[bad & ~lost]] = f"{lab} could not be evaluated (out of reach or a mechanism in the cycle)"
            lost |= bad
            worst = 0.0 if OBJECTIVES[o.name][1] > 0 else 2.0  # (the hypervolume's reference point)
            F[rows, j] = np.where(bad, worst, -OBJECTIVES[o.name][1] * np.where(bad, 0.0, v) / abs(ctx.reference[lab]))
        for k in extra:
            extra[k][rows] = raw[k][ok]
        G[rows, 0] = lost.astype(float)
        col = 1
        if c.cycle_reachable:
            G[rows, col] = 1.0 - raw["cycle_ok_fraction"][ok]
            col += 1
        if c.required_workspace is not None:
            G[rows, col] = raw["required_missed"][ok]
            col += 1
        for lim in c.limits:
            v = raw[quantity_label(lim)][ok]
            for bound, sign in ((lim.min, -1.0), (lim.max, 1.0)):
                if bound is not None:
                    G[rows, col] = sign * (v - bound) / max(abs(bound), 1e-12)
                    col += 1
        if _workspace_floor(spec):
            vmin = ctx.v_min()
            G[rows, col] = (vmin - raw["workspace"][ok]) / max(vmin, 1e-12)
            col += 1
        if c.frequency_min_hz is not None:
            G[rows, col] = (c.frequency_min_hz - raw["frequency_pose"][ok]) / c.frequency_min_hz
    G = np.nan_to_num(G, nan=1.0)
    return Evaluation(F, G, values, extra, reason)
