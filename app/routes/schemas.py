"""The API's request and response bodies as pydantic models (the OpenAPI schema's components).

Requests: `RunRequest` (``POST /runs``: a run spec, any part of it, optionally a preset)
and `EvaluateRequest` (``POST /evaluate``).  Responses: one model per route (see
`app.routes`); errors are `app.routes.errors.ErrorResponse`.

Rows of the model layer (evaluation rows, history records) are declared with their
documented keys and let others through (``extra="allow"``), so that a new column is never
dropped; ``POST /evaluate`` answers with ``response_model_exclude_unset``, so that a row has
exactly the keys it has always had.  What comes from the store as it was written (a run's
status, its front, its history) is answered without validating it again (the model
documents it): a stored value is data, never a reason for a 500.
"""

from __future__ import annotations

import copy
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model

from optimizer import PRESETS as RUN_PRESETS
from optimizer import RunSpec

from ..storage.models import RunStatus

__all__ = ["RunRequest", "EvaluateRequest", "RunCreated", "RunView", "RunList", "FrontPage", "HistoryRecord",
           "HistoryPage", "EvaluationRow", "EvaluateResult", "PresetList", "Health", "RUN_EXAMPLE"]

RUN_EXAMPLE = {"preset": "thesis", "algorithm": {"population": 40, "generations": 30, "seed": 1}}
_Finite = Annotated[float, Field(allow_inf_nan=False)]
_Scalar = float | int | str | bool | None


def _time(what: str):
    return Field(json_schema_extra={"format": "date-time"}, description=f"{what} (ISO 8601, UTC)")


# -- requests ---------------------------------------------------------------------------
class _RunRequestBase(BaseModel):
    """RunSpec's own configuration: strict types (no coercion), no unknown field, finite numbers."""

    model_config = ConfigDict(**RunSpec.model_config, json_schema_extra={
        "examples": [RUN_EXAMPLE, {"preset": "thesis", "algorithm": {"generations": 5}}]})

    def given(self) -> dict:
        """The fields the client sent (nested objects too), as the partial spec to resolve."""
        return self.model_dump(exclude_unset=True)


#: RunSpec's fields taken over one for one (type, bounds, default, description), so that the
#: body follows the spec as it grows; RunSpec's whole-spec checks run after the preset is merged
RunRequest = create_model(
    "RunRequest",
    __base__=_RunRequestBase,
    __doc__="A run spec as submitted: any of the spec's fields, and optionally a preset that fills in the rest "
            "(fields given override the preset's, nested objects merged key by key). Each field is checked as "
            "sent (its own defaults filling in a nested object); the whole spec is checked again once the preset "
            "is merged in.",
    preset=(Literal[tuple(sorted(RUN_PRESETS))] | None,
            Field(None, description=f"a run preset (GET /presets): {', '.join(sorted(RUN_PRESETS))}")),
    **{name: (f.annotation, copy.copy(f)) for name, f in RunSpec.model_fields.items()},
)


class EvaluateRequest(BaseModel):
    """One design (a design object, or a preset name) at given poses or along its cycle."""

    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={
        "examples": [{"preset": "reference", "poses": [[0.3, 0, 0.991, 0]]}]})

    design: dict[str, Any] | None = Field(None, description="a design in the interchange format (an SMG, or a "
                                                           "Delta with \"robot\": \"delta\")")
    preset: str | None = Field(None, max_length=100, description="or a design preset name, e.g. 'reference', "
                                                                 "'delta-reference'")
    poses: Annotated[list[Annotated[list[_Finite], Field(min_length=3, max_length=6)]],
                     Field(min_length=1, max_length=1000)] | None \
        = Field(None, description="poses [x, y, z, phi] (m, rad; a Delta's [x, y, z]; a described robot's of its "
                                  "motion type); default: the reference pose")
    cycle: Annotated[int, Field(ge=2, le=1001)] | None = Field(None, description="or N samples of the test cycle")
    frequencies: bool = True
    lumped: bool = False


# -- runs -------------------------------------------------------------------------------
class RunCreated(BaseModel):
    """A run just queued."""

    id: str
    url: str = Field(description="where its status is: /runs/{id}")
    status: RunStatus


class RunView(BaseModel):
    """A run's status and progress (also the data of its event stream's events)."""

    id: str
    name: str
    status: RunStatus
    generation: int = Field(description="generations done")
    generations: int = Field(description="generations in all")
    evaluations: int
    hypervolume: float | None = Field(description="of the current front, in the spec's normalised objectives")
    created_at: str = _time("submitted")
    started_at: str | None = _time("first claimed")
    finished_at: str | None = _time("ended")
    updated_at: str = _time("last changed")
    error: str | None = Field(description="why a failed run failed, in one line")
    attempts: int = Field(description="times a worker has claimed it")
    worker: str | None = Field(description="the worker holding (or last holding) it: its process is titled "
                                           "'smg worker <worker>'")
    cancel_requested: bool
    progress: float = Field(description="generation / generations, from 0 to 1")
    url: str


class RunList(BaseModel):
    """A page of runs, newest first."""

    runs: list[RunView]
    total: int = Field(description="runs (of the status asked) in all")
    offset: int
    limit: int


class FrontPage(BaseModel):
    """The current Pareto front: one row per member (design parameters, objectives in natural
    units, constraint values, sii; the columns depend on the spec)."""

    run: str
    status: RunStatus
    generation: int
    front: list[dict[str, _Scalar]]


class HistoryRecord(BaseModel):
    """One generation's record."""

    model_config = ConfigDict(extra="allow")

    generation: int
    evaluations: int | None = None
    hypervolume: float | None = None
    non_dominated: int | None = Field(None, description="members of the front")
    feasible: int | None = Field(None, description="feasible members of the population")
    best: dict[str, float | None] | None = Field(None, description="the best value of each objective (natural "
                                                                   "units), by objective label")
    elapsed_s: float | None = Field(None, description="optimiser time so far")


class HistoryPage(BaseModel):
    """A page of a run's history, oldest first."""

    run: str
    history: list[HistoryRecord]
    total: int = Field(description="records in all")
    offset: int
    limit: int


# -- evaluation -------------------------------------------------------------------------
class EvaluationRow(BaseModel):
    """A design at one pose: its 6×6 stiffness and indices and its natural frequencies, or why
    the pose is out of reach.  An SMG's rows have the first seven keys; a Delta's and a
    described robot's add the least stiffnesses and their joint variables (`theta`, `q`)
    and, along a cycle, the instant `t`."""

    model_config = ConfigDict(extra="allow")

    pose: dict[str, float] = Field(description="x, y, z (m) and the platform's angles (rad) of its motion type")
    reachable: bool
    reason: str | None = Field(None, description="why not, when not reachable")
    K: list[list[float | None]] | None = Field(None, description="6×6, SAD [θ; δ_P] → wrench [n_P; f], SI, F0")
    kappa_t: float | None = Field(None, description="N")
    kappa_r: float | None = Field(None, description="N·m")
    frequencies_hz: list[float | None] | None = Field(None, description="natural frequencies, lowest first")
    t: float | None = Field(None, description="the instant of the test cycle, s")
    lambda_min_K22: float | None = Field(None, description="N/m")
    lambda_min_K11: float | None = Field(None, description="N·m/rad")
    theta: list[float | None] | None = Field(None, description="a Delta's actuated angles, rad")
    theta_deg: list[float | None] | None = None
    q: list[list[float | None]] | None = Field(None, description="a described robot's joint variables per limb")


class EvaluateResult(BaseModel):
    """`POST /evaluate`: the design's name (and family, for other robots than the SMG), a row per pose."""

    design: str
    robot: str | None = Field(None, description="the robot family, for other robots than the SMG")
    results: list[EvaluationRow]


# -- the rest ---------------------------------------------------------------------------
class PresetList(BaseModel):
    """Design presets, run presets (partial run specs) and Π-joint construction presets."""

    designs: list[str]
    runs: dict[str, dict[str, Any]] = Field(description="name → the partial run spec it stands for")
    constructions: dict[str, list[str]] = Field(description="joint (proximal, distal) → construction names")


class Health(BaseModel):
    """The service is up and its store takes writes; the queue."""

    status: Literal["ok"]
    queued: int
    running: int
