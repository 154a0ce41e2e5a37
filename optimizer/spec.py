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

from pydantic import BaseModel, ConfigDict, Field, model_validator

from model.smg.design import SMGDesign

__all__ = ["RunSpec", "ObjectiveSpec", "PRESETS", "resolve_spec", "run_spec_schema", "OBJECTIVES"]

#: objective name → (unit, sense) ; sense +1 maximised, −1 minimised
OBJECTIVES = {
    "kappa_t": ("N", +1),
    "kappa_r": ("N·m", +1),
    "mass": ("kg", -1),
    "frequency": ("Hz", +1),
    "workspace": ("m³", +1),
}

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)
Bounds = Annotated[list[Annotated[float, Field(allow_inf_nan=False)]], Field(min_length=2, max_length=2)]
IntBounds = Annotated[list[int], Field(min_length=2, max_length=2)]


def _spans(lo: float, hi: float) -> bool:
    """Real bounds far enough apart for the variation operators (not a rounding's width)."""
    return hi - lo > 1e-9 * max(abs(lo), abs(hi), 1e-6)


class _M(BaseModel):
    model_config = _STRICT


class ObjectiveSpec(_M):
    """One objective; `mode` for κ and the frequency: at the reference pose, or the
    minimum / mean over the test cycle (evaluation.samples instants)."""

    name: Literal["kappa_t", "kappa_r", "mass", "frequency", "workspace"]
    mode: Literal["pose", "cycle_min", "cycle_mean"] = "pose"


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
    workspace ≥ V_min (default 0.9 × the base design's); lowest frequency ≥ f_min (option)."""

    cycle_reachable: bool = True
    workspace_min_ratio: Annotated[float, Field(ge=0)] | None = 0.9
    workspace_min_m3: Annotated[float, Field(ge=0)] | None = None
    frequency_min_hz: Annotated[float, Field(gt=0)] | None = None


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


class RunSpec(_M):
    """A complete optimisation run."""

    name: Annotated[str, Field(max_length=200)] = "run"
    base_design: SMGDesign | Literal["reference"] = "reference"
    design_space: DesignSpaceSpec = Field(default_factory=DesignSpaceSpec)
    objectives: Annotated[list[ObjectiveSpec], Field(min_length=1, max_length=5)] = Field(
        default_factory=lambda: [ObjectiveSpec(name="kappa_t"), ObjectiveSpec(name="kappa_r")])
    constraints: ConstraintSpec = Field(default_factory=ConstraintSpec)
    algorithm: AlgorithmSpec = Field(default_factory=AlgorithmSpec)
    evaluation: EvaluationSpec = Field(default_factory=EvaluationSpec)
    checkpoint_every: Annotated[int, Field(ge=1)] = 10
    hypervolume_reference: list[float] | None = None

    @model_validator(mode="after")
    def _unique_objectives(self):
        keys = [(o.name, o.mode) for o in self.objectives]
        if len(set(keys)) != len(keys):
            raise ValueError("objectives: the same objective is listed twice")
        if self.hypervolume_reference is not None and len(self.hypervolume_reference) != len(self.objectives):
            raise ValueError("hypervolume_reference: one value per objective")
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
    "constructions": {
        "name": "constructions",
        "design_space": {"kind": "thesis+constructions"},
        "objectives": [{"name": "kappa_t"}, {"name": "kappa_r"}, {"name": "mass"}],
        "algorithm": {"population": 100, "generations": 200, "seed": 1},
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
