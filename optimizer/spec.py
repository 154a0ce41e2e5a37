"""The run specification of an optimisation: pydantic, with a JSON schema.

A spec may be as short as ``{"preset": "thesis", "algorithm": {"population": 40,
"generations": 30, "seed": 1}}``: the named preset fills in the rest (fields given in the
spec override the preset's, dictionaries merged key by key).  Validation errors carry the
field path (`model.describe_validation_error`).  Every number must be finite and every
pair of bounds ordered; a spec names nothing of the server's (no cluster address, no
path): where a run is evaluated is the operator's configuration.
"""

from __future__ import annotations

import copy
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, model_validator

from model.smg.design import SMGDesign

__all__ = ["RunSpec", "ObjectiveSpec", "LimitSpec", "VariableSpec", "NamedDesignSpaceSpec", "RequiredWorkspaceSpec",
           "PRESETS", "resolve_spec", "run_spec_schema", "OBJECTIVES", "QUANTITY_MODES", "THESIS_OBJECTIVES"]

#: objective name → (unit, sense) ; sense +1 maximised, −1 minimised.  The first five are the
#: SMG thesis space's; every one is available on a design space by variables (any robot), where
#: each can also be a constraint (`constraints.limits`).  See optimizer.quantities for how each
#: is computed.
OBJECTIVES = {
    "kappa_t": ("N", +1),
    "kappa_r": ("N·m", +1),
    "mass": ("kg", -1),
    "frequency": ("Hz", +1),
    "workspace": ("m³", +1),
    "lambda_min_k22": ("N/m", +1),
    "lambda_min_k11": ("N·m/rad", +1),
    "deflection": ("µm", -1),
    "moving_mass": ("kg", -1),
    "member_mass": ("kg", -1),
    "peak_torque": ("N·m or N", -1),
    "peak_power": ("W", -1),
    "stress": ("1 (σ_vm / allowable)", -1),
    "condition_number": ("1", -1),
    "footprint": ("m", -1),
}
#: the thesis space's objectives (the others need a design space by variables)
THESIS_OBJECTIVES = ("kappa_t", "kappa_r", "mass", "frequency", "workspace")
_THESIS_MODES = ("pose", "cycle_min", "cycle_mean")
_DEFAULT_WRENCH = (0.0, 0.0, 0.0, 0.0, 0.0, 100.0)  # (= optimizer.quantities.DEFAULT_WRENCH)
#: the modes each quantity has: at the reference pose, or reduced over the test cycle
QUANTITY_MODES = {
    **{k: ("pose", "cycle_min", "cycle_mean") for k in ("kappa_t", "kappa_r", "lambda_min_k22", "lambda_min_k11",
                                                        "frequency")},
    "deflection": ("pose", "cycle_max", "cycle_mean"),
    **{k: ("pose",) for k in ("mass", "moving_mass", "member_mass", "workspace", "footprint")},
    **{k: ("cycle_max",) for k in ("peak_torque", "peak_power", "stress")},
    "condition_number": ("pose", "cycle_max"),
}

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)
Bounds = Annotated[list[Annotated[float, Field(allow_inf_nan=False)]], Field(min_length=2, max_length=2)]
IntBounds = Annotated[list[int], Field(min_length=2, max_length=2)]


def _spans(lo: float, hi: float) -> bool:
    """Real bounds far enough apart for the variation operators (not a rounding's width)."""
    return hi - lo > 1e-9 * max(abs(lo), abs(hi), 1e-6)


class _M(BaseModel):
    model_config = _STRICT


Wrench = Annotated[list[Annotated[float, Field(allow_inf_nan=False)]], Field(min_length=6, max_length=6)]


class ObjectiveSpec(_M):
    """One objective (or, with `min`/`max` in `constraints.limits`, a constraint); `mode`: at the
    reference pose, or the minimum / maximum / mean over the test cycle (evaluation.samples
    instants), as the quantity has them (`QUANTITY_MODES`; the cycle-only ones default to
    cycle_max).  `wrench` [n; f] (N·m, N) at the TCP for the deflection (default 100 N along +Z,
    the direction of gravity)."""

    name: Literal[tuple(OBJECTIVES)]  # type: ignore[valid-type]
    mode: Literal["pose", "cycle_min", "cycle_max", "cycle_mean"] | None = None
    wrench: Wrench | None = None

    @model_validator(mode="after")
    def _mode_known(self):
        modes = QUANTITY_MODES[self.name]
        legacy = self.name in THESIS_OBJECTIVES and self.mode in _THESIS_MODES  # (checked by RunSpec)
        if self.mode is None:
            object.__setattr__(self, "mode", modes[0])
        elif self.mode not in modes and not legacy:
            raise ValueError(f"mode: {self.name} has the modes {', '.join(modes)}, not {self.mode!r}")
        if self.wrench is not None and self.name != "deflection":
            raise ValueError("wrench: only the deflection is computed under a given wrench")
        if self.wrench is not None and not any(self.wrench):
            raise ValueError("wrench: a zero wrench deflects nothing")
        return self


class LimitSpec(ObjectiveSpec):
    """A quantity of the objective library used as a constraint: its value (in its natural unit,
    `OBJECTIVES`) must stay ≥ `min` and/or ≤ `max`."""

    min: Annotated[float, Field(allow_inf_nan=False)] | None = None
    max: Annotated[float, Field(allow_inf_nan=False)] | None = None

    @model_validator(mode="after")
    def _a_bound(self):
        if self.min is None and self.max is None:
            raise ValueError("a limit needs `min` or `max`")
        if self.min is not None and self.max is not None and not self.min <= self.max:
            raise ValueError(f"min {self.min} is above max {self.max}")
        return self


JSONValue = float | int | str | bool | None | list | dict


#: the most choices a design space by variables may list in all (each is validated as a design)
MAX_CHOICES = 512


class VariableSpec(_M):
    """One design variable: the field it sets (`path`, dotted into the base design's data, list
    indices as numbers: ``geometry.upper_arm``, ``forearm.section.diameter``,
    ``parameters.L``), or several tied to one value (`paths`: symmetric limbs); and exactly one of
    `bounds` (a real interval), `integer` (an integer interval) or `choices` (a set of JSON values:
    a layup, a construction preset).  `name`: its column in the front (default: the path)."""

    path: Annotated[str, Field(min_length=1, max_length=300)] | None = None
    paths: Annotated[list[Annotated[str, Field(min_length=1, max_length=300)]],
                     Field(min_length=1, max_length=64)] | None = None
    name: Annotated[str, Field(min_length=1, max_length=100)] | None = None
    bounds: Bounds | None = None
    integer: IntBounds | None = None
    choices: Annotated[list[JSONValue], Field(min_length=1, max_length=256)] | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        if (self.path is None) == (self.paths is None):
            raise ValueError("a variable sets either `path` or `paths` (tied fields)")
        kinds = [k for k in ("bounds", "integer", "choices") if getattr(self, k) is not None]
        if len(kinds) != 1:
            raise ValueError("a variable has exactly one of `bounds`, `integer` or `choices`")
        if self.bounds is not None:
            lo, hi = self.bounds
            if not lo < hi:
                raise ValueError(f"bounds: lower bound {lo} must be below the upper bound {hi}")
            if not _spans(lo, hi):
                raise ValueError(f"bounds: [{lo}, {hi}] must span more than rounding")
        if self.integer is not None:
            if not self.integer[0] <= self.integer[1]:
                raise ValueError(f"integer: lower bound {self.integer[0]} above the upper bound {self.integer[1]}")
            if max(abs(self.integer[0]), abs(self.integer[1])) > 10**9:
                raise ValueError("integer: bounds within ±10⁹")
        return self

    @property
    def targets(self) -> list[str]:
        return [self.path] if self.path is not None else list(self.paths)

    @property
    def label(self) -> str:
        return self.name or self.targets[0]


class NamedDesignSpaceSpec(_M):
    """A design space by variables: fields of the base design's data (any robot); `fixed` sets
    fields of the base design first, for every design (e.g. a material's allowable stress)."""

    variables: Annotated[list[VariableSpec], Field(min_length=1, max_length=64)]
    fixed: Annotated[dict[Annotated[str, Field(min_length=1, max_length=300)], JSONValue],
                     Field(max_length=64)] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _distinct(self):
        labels = [v.label for v in self.variables]
        if len(set(labels)) != len(labels):
            raise ValueError("variables: two variables have the same name")
        targets = [t for v in self.variables for t in v.targets]
        if len(set(targets)) != len(targets):
            raise ValueError("variables: a field is set by two variables")
        for a in targets + list(self.fixed):
            for b in targets + list(self.fixed):
                if b.startswith(a + "."):
                    raise ValueError(f"variables: {b!r} lies inside {a!r}, which another variable or `fixed` sets "
                                     "whole (the two would overwrite each other)")
        fixed_targets = set(self.fixed) & set(targets)
        if fixed_targets:
            raise ValueError(f"fixed: {sorted(fixed_targets)[0]!r} is also a variable")
        total = sum(len(v.choices) for v in self.variables if v.choices is not None)
        if total > MAX_CHOICES:
            raise ValueError(f"variables: {total} choices in all, over {MAX_CHOICES} (each is validated as a design)")
        reserved = set(OBJECTIVES) | {"design", "cycle_ok_fraction", "required_missed"}
        for v in self.variables:
            if v.label in reserved or any(v.label.startswith(f"{q}_") for q in OBJECTIVES):
                raise ValueError(f"variables: the name {v.label!r} is a column of the front's quantities; "
                                 "give the variable another `name`")
        return self


Point3 = Annotated[list[Annotated[float, Field(allow_inf_nan=False)]], Field(min_length=3, max_length=3)]


class CylinderSpec(_M):
    """A vertical cylinder about (x, y) = centre, of `radius`, from z[0] to z[1] (m)."""

    radius: Annotated[float, Field(gt=0, allow_inf_nan=False)]
    z: Bounds
    centre: Annotated[list[Annotated[float, Field(allow_inf_nan=False)]],
                      Field(min_length=2, max_length=2)] = Field(default_factory=lambda: [0.0, 0.0])

    @model_validator(mode="after")
    def _ordered(self):
        if not self.z[0] < self.z[1]:
            raise ValueError(f"z: {self.z[0]} must be below {self.z[1]}")
        return self


class BoxSpec(_M):
    """An axis-aligned box from `lo` to `hi` (m)."""

    lo: Point3
    hi: Point3

    @model_validator(mode="after")
    def _ordered(self):
        if not all(a < b for a, b in zip(self.lo, self.hi)):
            raise ValueError("lo: every coordinate must be below hi's")
        return self


class RequiredWorkspaceSpec(_M):
    """A region every point of which the TCP must reach at the reference orientation, within the
    joints' ranges (for the Delta, its upper-arm limits −40°…90° and the bars' skew limit): one
    of `cylinder` or `box`, checked at `points` per dimension of a grid over it (its surface and
    inside); the constraint is the fraction of points missed."""

    cylinder: CylinderSpec | None = None
    box: BoxSpec | None = None
    points: Annotated[int, Field(ge=2, le=24)] = 5

    @model_validator(mode="after")
    def _one(self):
        if (self.cylinder is None) == (self.box is None):
            raise ValueError("a required workspace is one `cylinder` or one `box`")
        return self


class ConstructionSpace(_M):
    """Bounds of a Π-joint's construction variables (see model.layup_encoding)."""

    kinds: list[Literal["round", "rect_tube", "laminate_tube", "laminate_box"]] = Field(
        default_factory=lambda: ["round", "rect_tube", "laminate_tube", "laminate_box"], min_length=1)
    members: IntBounds = Field(default_factory=lambda: [2, 4])
    size: Bounds = Field(default_factory=lambda: [0.008, 0.08])
    depth: Bounds = Field(default_factory=lambda: [0.008, 0.08])
    wall: Bounds = Field(default_factory=lambda: [0.001, 0.006])
    offset: Bounds = Field(default_factory=lambda: [0.0, 0.06])
    spacing: Bounds = Field(default_factory=lambda: [0.03, 0.15])
    plies: IntBounds = Field(default_factory=lambda: [1, 8])
    angles: list[Annotated[float, Field(ge=-90, le=90)]] = Field(default_factory=lambda: [0.0, 45.0, -45.0, 90.0],
                                                                  min_length=1, max_length=16)
    symmetric: bool = True
    balanced: bool = False
    isotropic_material: str = "al6061"
    ply_material: str = "ltm25"

    @model_validator(mode="after")
    def _ordered(self):
        for name in ("members", "size", "depth", "wall", "offset", "spacing", "plies"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ValueError(f"{name}: lower bound {lo} above the upper bound {hi}")
            if name not in ("members", "plies") and not _spans(lo, hi):
                raise ValueError(f"{name}: the bounds [{lo}, {hi}] must span more than rounding")
            if name in ("members", "plies") and lo < 1:
                raise ValueError(f"{name}: bounds must be at least 1")
            if name in ("size", "depth", "wall", "spacing") and lo <= 0:
                raise ValueError(f"{name}: bounds must be positive (m)")
            if lo < 0:
                raise ValueError(f"{name}: bounds must not be negative (m)")
        if self.members[1] > 16 or self.plies[1] > 64:
            raise ValueError("members: at most 16 per Π-joint; plies: at most 64")
        if self.size[1] > 1.0 or self.depth[1] > 1.0 or self.spacing[1] > 2.0 or self.offset[1] > 1.0:
            raise ValueError("size, depth and offset bounds are in metres (at most 1 m; spacing at most 2 m)")
        return self


class DesignSpaceSpec(_M):
    """`thesis`: [l0, θ2, θ3, w_II, a_II] (5.10) with l2, l3 from the reference pose (5.8–5.9);
    `thesis+constructions`: those plus each Π-joint's construction (mixed variables)."""

    kind: Literal["thesis", "thesis+constructions"] = "thesis"
    l0: Bounds = Field(default_factory=lambda: [0.5, 0.7])
    theta2_deg: Bounds = Field(default_factory=lambda: [90.0, 120.0])
    theta3_deg: Bounds = Field(default_factory=lambda: [20.0, 70.0])
    w_II: Bounds = Field(default_factory=lambda: [0.01, 0.10])
    a_II: Bounds = Field(default_factory=lambda: [0.01, 0.05])
    proximal: ConstructionSpace = Field(default_factory=ConstructionSpace)
    distal: ConstructionSpace = Field(default_factory=ConstructionSpace)

    @model_validator(mode="after")
    def _ordered(self):
        for name in ("l0", "theta2_deg", "theta3_deg", "w_II", "a_II"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name}: lower bound {lo} must be below the upper bound {hi}")
            if not _spans(lo, hi):
                raise ValueError(f"{name}: the bounds [{lo}, {hi}] must span more than rounding")
        return self


class ConstraintSpec(_M):
    """Reference pose reachable and l2, l3 > 0 always; the cycle reachable (option);
    workspace ≥ V_min (default 0.9 × the base design's, on the SMG's named spaces; on a design
    space by variables only `workspace_min_m3`); lowest frequency ≥ f_min (option); on a design
    space by variables also limits on any library quantity and a required workspace."""

    cycle_reachable: bool = True
    workspace_min_ratio: Annotated[float, Field(ge=0)] | None = 0.9
    workspace_min_m3: Annotated[float, Field(ge=0)] | None = None
    frequency_min_hz: Annotated[float, Field(gt=0)] | None = None
    #: (a design space by variables only) library quantities bounded, and a required workspace
    limits: Annotated[list[LimitSpec], Field(max_length=16)] = Field(default_factory=list)
    required_workspace: RequiredWorkspaceSpec | None = None


class AlgorithmSpec(_M):
    """NSGA-II settings: SBX crossover (probability, η), polynomial mutation (per-variable
    probability, η), the termination (generations), the seed."""

    name: Literal["nsga2"] = "nsga2"
    population: Annotated[int, Field(ge=4, le=100_000)] = 100
    generations: Annotated[int, Field(ge=1, le=1_000_000)] = 100
    crossover_prob: Annotated[float, Field(ge=0, le=1)] = 0.8
    crossover_eta: Annotated[float, Field(gt=0)] = 15.0
    mutation_prob: Annotated[float, Field(ge=0, le=1)] = 0.05
    mutation_eta: Annotated[float, Field(gt=0)] = 20.0
    seed: Annotated[int, Field(ge=0)] = 1


class EvaluationSpec(_M):
    """samples: instants of the test cycle for cycle objectives and the cycle constraint;
    chunk: designs per evaluation task (local and distributed alike, so results never
    depend on where a chunk ran); dask_scheduler: an address to evaluate on a cluster."""

    samples: Annotated[int, Field(ge=2, le=10_000)] = 32
    chunk: Annotated[int, Field(ge=1, le=100_000)] = 256

    @model_validator(mode="before")
    @classmethod
    def _no_cluster_address(cls, data):
        if isinstance(data, dict) and "dask_scheduler" in data:
            raise ValueError("dask_scheduler: a cluster address is the server's configuration "
                             "(SMG_DASK_SCHEDULER, smg worker --dask-scheduler), not part of a run spec")
        return data


def _space_kind(v) -> str:
    """A design space by variables has `variables`; the SMG's named spaces do not."""
    has = ("variables" in v) if isinstance(v, dict) else isinstance(v, NamedDesignSpaceSpec)
    return "variables-space" if has else "named-space"


class RunSpec(_M):
    """A complete optimisation run."""

    name: Annotated[str, Field(max_length=200)] = "run"
    base_design: SMGDesign | Literal["reference"] = "reference"
    #: the base design of a design space by variables: a preset name (any robot) or its data
    #: (an SMG or Delta interchange file, or a general description); default the SMG base_design
    robot: Annotated[str, Field(max_length=100)] | dict | None = None
    design_space: Annotated[Annotated[DesignSpaceSpec, Tag("named-space")]
                            | Annotated[NamedDesignSpaceSpec, Tag("variables-space")],
                            Discriminator(_space_kind)] = Field(default_factory=DesignSpaceSpec)
    objectives: Annotated[list[ObjectiveSpec], Field(min_length=1, max_length=5)] = Field(
        default_factory=lambda: [ObjectiveSpec(name="kappa_t"), ObjectiveSpec(name="kappa_r")])
    constraints: ConstraintSpec = Field(default_factory=ConstraintSpec)
    algorithm: AlgorithmSpec = Field(default_factory=AlgorithmSpec)
    evaluation: EvaluationSpec = Field(default_factory=EvaluationSpec)
    checkpoint_every: Annotated[int, Field(ge=1)] = 10
    hypervolume_reference: list[float] | None = None

    @property
    def by_variables(self) -> bool:
        """Whether the design space is given by variables (any robot) rather than the SMG's named spaces."""
        return isinstance(self.design_space, NamedDesignSpaceSpec)

    @model_validator(mode="after")
    def _variables_exist(self):
        if self.by_variables and self.robot is not None and self.base_design != "reference":
            raise ValueError("robot: give the base design of a space by variables as `robot` or as an SMG "
                             "`base_design`, not both")
        if self.by_variables:
            from .named_space import NamedDesignSpace, base_design_of

            NamedDesignSpace(self.design_space, base_design_of(self))  # paths and choices (ValueError)
        return self

    @model_validator(mode="after")
    def _enough_designs(self):
        if self.by_variables and all(v.bounds is None for v in self.design_space.variables):
            count = 1
            for v in self.design_space.variables:
                count *= (v.integer[1] - v.integer[0] + 1) if v.integer is not None else len(v.choices)
            if count < self.algorithm.population:
                raise ValueError(f"design_space.variables: every variable is discrete and they make {count} "
                                 f"designs, fewer than the population of {self.algorithm.population} (NSGA-II "
                                 "keeps no two alike): add values or lower algorithm.population")
        return self

    @model_validator(mode="after")
    def _modes_known(self):
        if self.by_variables:
            for where, items in (("objectives", self.objectives), ("constraints.limits", self.constraints.limits)):
                for i, o in enumerate(items):
                    modes = QUANTITY_MODES[o.name]
                    if o.mode not in modes:
                        raise ValueError(f"{where}.{i}.mode: {o.name} has the modes {', '.join(modes)}, "
                                         f"not {o.mode!r}")
        return self

    @model_validator(mode="after")
    def _unique_objectives(self):
        keys = [(o.name if o.name != "mass" else "moving_mass", o.mode, tuple(o.wrench or _DEFAULT_WRENCH))
                for o in self.objectives]
        if len(set(keys)) != len(keys):
            raise ValueError("objectives: the same objective is listed twice")
        if self.hypervolume_reference is not None and len(self.hypervolume_reference) != len(self.objectives):
            raise ValueError("hypervolume_reference: one value per objective")
        if not self.by_variables:
            for i, o in enumerate(self.objectives):
                if o.name not in THESIS_OBJECTIVES or o.mode == "cycle_max":
                    raise ValueError(f"objectives.{i}: {o.name} ({o.mode}) needs a design space by variables "
                                     f"(design_space.variables); the SMG's named spaces have "
                                     f"{', '.join(THESIS_OBJECTIVES)} at the pose, cycle_min or cycle_mean")
            if self.constraints.required_workspace is not None:
                raise ValueError("constraints.required_workspace: needs a design space by variables")
            for i, lim in enumerate(self.constraints.limits):
                if lim.name not in THESIS_OBJECTIVES or lim.mode == "cycle_max":
                    raise ValueError(f"constraints.limits.{i}: {lim.name} ({lim.mode}) needs a design space by "
                                     f"variables; the SMG's named spaces limit {', '.join(THESIS_OBJECTIVES)}")
            if self.robot is not None:
                raise ValueError("robot: the SMG's named design spaces take `base_design`; `robot` is the base "
                                 "of a design space by variables")
            if self.design_space.kind == "thesis+constructions":
                self._materials_known()
        return self

    def _materials_known(self) -> None:
        from model.smg.constructions import construction_materials

        known = set(construction_materials())
        if not isinstance(self.base_design, str):
            known |= set(self.base_design.materials)
        for joint in ("proximal", "distal"):
            c = getattr(self.design_space, joint)
            for key in ("isotropic_material", "ply_material"):
                if getattr(c, key) not in known:
                    raise ValueError(f"design_space.{joint}.{key}: unknown material {getattr(c, key)!r}; "
                                     f"known: {sorted(known)}")


#: Named presets (partial specs).  "thesis": the thesis's run (Ch. 5): NSGA-II, population
#: 100, 1000 generations, SBX with probability 0.8, mutation 0.05, κ_t and κ_r at the
#: reference pose, the thesis's five variables, an acceptable workspace.
PRESETS: dict[str, dict] = {
    "thesis": {
        "name": "thesis",
        "design_space": {"kind": "thesis"},
        "objectives": [{"name": "kappa_t", "mode": "pose"}, {"name": "kappa_r", "mode": "pose"}],
        "constraints": {"cycle_reachable": True, "workspace_min_ratio": 0.9},
        "algorithm": {"population": 100, "generations": 1000, "crossover_prob": 0.8, "mutation_prob": 0.05,
                      "seed": 1},
    },
    "thesis-cycle": {
        "name": "thesis-cycle",
        "design_space": {"kind": "thesis"},
        "objectives": [{"name": "kappa_t", "mode": "cycle_min"}, {"name": "kappa_r", "mode": "cycle_min"}],
        "constraints": {"cycle_reachable": True, "workspace_min_ratio": 0.9},
        "algorithm": {"population": 100, "generations": 200, "seed": 1},
        "evaluation": {"samples": 32},
    },
    # The mixed space with the constructions a designer would consider: members up to 40 mm (tubes'
    # walls up to 4 mm) and a moving-mass budget of 20 kg (the reference design's is 11.8 kg).
    "constructions": {
        "name": "constructions",
        "design_space": {"kind": "thesis+constructions",
                         "proximal": {"size": [0.008, 0.04], "depth": [0.008, 0.04], "wall": [0.001, 0.004]},
                         "distal": {"size": [0.008, 0.04], "depth": [0.008, 0.04], "wall": [0.001, 0.004]}},
        "objectives": [{"name": "kappa_t"}, {"name": "kappa_r"}, {"name": "mass"}],
        "constraints": {"limits": [{"name": "mass", "max": 20.0}]},
        "algorithm": {"population": 100, "generations": 200, "seed": 1},
    },
    # The Delta study: the cycle-worst κ_t and the lowest frequency up, the moving mass down, over the
    # lengths, the bars' diameter and layup and the upper arms' section; every design must reach a
    # vertical cylinder (r 0.4 m, z 0.6–0.9 m: the reference Delta does, with its upper arms within
    # −40°…90°), its cycle, and stay within a member-mass budget.
    "delta": {
        "name": "delta",
        "robot": "delta-reference",
        "design_space": {"variables": [
            {"path": "geometry.upper_arm", "bounds": [0.25, 0.45]},
            {"path": "geometry.forearm", "bounds": [0.65, 1.0]},
            {"path": "geometry.base_radius", "bounds": [0.15, 0.3]},
            {"path": "forearm.section.diameter", "bounds": [0.012, 0.03]},
            {"path": "forearm.section.layup", "choices": [[0, 0, 0, 0], [0, 45, -45, 0], [0, 90, 90, 0]]},
            {"path": "upper_arm.section.depth_p", "bounds": [0.03, 0.08]},
            {"path": "upper_arm.section.width_n", "bounds": [0.02, 0.05]},
            {"path": "upper_arm.section.wall", "bounds": [0.0015, 0.005]},
        ], "fixed": {"materials.al6061.allowable_stress": 92e6, "materials.ltm25.allowable_stress": 150e6}},
        "objectives": [{"name": "kappa_t", "mode": "cycle_min"}, {"name": "frequency", "mode": "pose"},
                       {"name": "moving_mass"}],
        "constraints": {"cycle_reachable": True,
                        "required_workspace": {"cylinder": {"radius": 0.4, "z": [0.6, 0.9]}, "points": 4},
                        "limits": [{"name": "member_mass", "max": 3.0}, {"name": "stress", "max": 1.0}]},
        "algorithm": {"population": 100, "generations": 200, "seed": 1},
        "evaluation": {"samples": 16},
    },
    # The Orthoglide-type robot written as data: its leg length and section, the same three objectives,
    # a 0.1 m cube about its reference point to be reached and a member-mass budget.
    "orthoglide": {
        "name": "orthoglide",
        "robot": "orthoglide-reference",
        "design_space": {"variables": [
            {"path": "parameters.L", "bounds": [0.25, 0.4]},
            {"path": "parameters.s", "bounds": [0.05, 0.12]},
            {"path": "sections.leg.width_n", "bounds": [0.012, 0.04]},
            {"path": "sections.leg.depth_p", "bounds": [0.015, 0.05]},
            {"path": "sections.leg.wall", "bounds": [0.001, 0.004]},
        ], "fixed": {"materials.al6061.allowable_stress": 92e6}},
        "objectives": [{"name": "kappa_t", "mode": "cycle_min"}, {"name": "frequency", "mode": "pose"},
                       {"name": "moving_mass"}],
        "constraints": {"cycle_reachable": True,
                        "required_workspace": {"box": {"lo": [-0.05, -0.05, -0.05], "hi": [0.05, 0.05, 0.05]},
                                               "points": 3},
                        "limits": [{"name": "member_mass", "max": 2.0}, {"name": "stress", "max": 1.0}]},
        "algorithm": {"population": 60, "generations": 40, "seed": 1},
        "evaluation": {"samples": 8},
    },
}


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def resolve_spec(data: dict) -> RunSpec:
    """A RunSpec from a (possibly partial) dict; `"preset": name` fills in the rest.

    Raises KeyError for an unknown preset, pydantic.ValidationError for bad fields.
    """
    if not isinstance(data, dict):
        raise TypeError("a run spec must be a JSON object")
    data = dict(data)
    name = data.pop("preset", None)
    if name is not None:
        if not isinstance(name, str):
            raise KeyError(f"preset: must be the name of a run preset (a string); known: {sorted(PRESETS)}")
        if name not in PRESETS:
            raise KeyError(f"preset: unknown run preset {name!r}; known: {sorted(PRESETS)}")
        data = _merge(PRESETS[name], data)
    return RunSpec.model_validate(data)


def run_spec_schema() -> dict:
    """The JSON schema of a run spec (with the optional "preset" key)."""
    schema = RunSpec.model_json_schema()
    schema.setdefault("properties", {})["preset"] = {"type": "string", "enum": sorted(PRESETS)}
    return schema
