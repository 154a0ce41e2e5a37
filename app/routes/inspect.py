"""What the design studio page needs to inspect a design: the objective library, a run's base
design and the units of its front's columns, a drawing of a design, and its stiffness and
lowest frequency along the test cycle.

* ``GET /objectives``: every quantity of the objective library: unit, sense, modes.
* ``GET /runs/{id}/base-design``: the run's base design (interchange data) and its front's
  columns (kind, unit, sense), resolved from the stored spec.
* ``POST /draw``: a design at a pose (default its reference pose) as an SVG document
  (`app.drawing.robot_drawing`).
* ``POST /cycle``: κ_t, κ_r and the lowest natural frequency of a design along the test cycle.

The two POSTs store nothing but cost computation: like every mutating endpoint they need a
JSON body, no foreign origin and the API token when one is configured, and they are bounded
(at most 201 samples of the cycle)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

import anyio
from fastapi import APIRouter, Body
from fastapi.responses import Response
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from model import describe_validation_error
from optimizer import resolve_spec
from optimizer.spec import OBJECTIVES, QUANTITY_MODES, THESIS_OBJECTIVES

from ..files import json_safe
from .deps import MUTATING, SafeJSONRoute, StoreDep
from .errors import ApiError, error_responses

__all__ = ["router", "DrawRequest", "CycleRequest", "CycleResult", "ObjectiveInfo", "ObjectiveList", "BaseDesign",
           "ColumnInfo", "MAX_CYCLE_SAMPLES"]

#: the most samples of the test cycle `POST /cycle` evaluates
MAX_CYCLE_SAMPLES = 201
_Finite = Annotated[float, Field(allow_inf_nan=False)]

router = APIRouter(tags=["inspect"], route_class=SafeJSONRoute)
_POST_ERRORS = error_responses(401, 403, 413, 415, 422, 500)


# -- bodies -----------------------------------------------------------------------------
class DrawRequest(BaseModel):
    """A design (interchange data: an SMG, a Delta with ``"robot": "delta"``, a general description
    with ``"robot": "general"``; e.g. a front row's ``design``) and optionally a pose."""

    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={
        "examples": [{"design": {"robot": "delta", "name": "delta"}, "pose": [0.0, 0.0, 0.75]}]})

    design: dict[str, Any] = Field(description="the design's interchange data")
    pose: Annotated[list[_Finite], Field(min_length=3, max_length=6)] | None = Field(
        None, description="the platform's pose in its motion type's coordinates (m, rad): [x, y, z] (3T), "
                          "[x, y, z, phi] (3T1R), [x, y, z, rx, ry, rz]; default: the design's reference pose")


class CycleRequest(BaseModel):
    """A design (interchange data) and the samples of the test cycle to evaluate it at."""

    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": [{"design": {},
                                                                                           "samples": 51}]})

    design: dict[str, Any] = Field(description="the design's interchange data")
    samples: Annotated[int, Field(ge=2, le=MAX_CYCLE_SAMPLES)] = Field(
        101, description=f"instants of the test cycle (2 … {MAX_CYCLE_SAMPLES})")


# -- responses --------------------------------------------------------------------------
class ObjectiveInfo(BaseModel):
    """One quantity of the objective library."""

    unit: str = Field(description="its natural unit (front rows and histories are in it)")
    sense: Literal["max", "min"] = Field(description="maximised or minimised as an objective")
    modes: list[str] = Field(description="at the reference pose (pose) or reduced over the test cycle")
    thesis: bool = Field(description="available on the SMG's named design spaces (the others need a design space "
                                     "by variables)")


class ObjectiveList(BaseModel):
    """The objective library (`optimizer.spec.OBJECTIVES`): name → unit, sense, modes."""

    objectives: dict[str, ObjectiveInfo]


class ColumnInfo(BaseModel):
    """A column of a run's front rows."""

    column: str
    kind: Literal["variable", "objective", "constraint", "derived"]
    unit: str | None = Field(None, description="its unit, when known")
    sense: Literal["max", "min"] | None = Field(None, description="an objective's sense")
    name: str | None = Field(None, description="an objective's or constraint's quantity")
    mode: str | None = None


class BaseDesign(BaseModel):
    """A run's base design, as interchange data, and what its front's columns are."""

    run: str
    name: str = Field(description="the base design's name")
    robot: str | None = Field(None, description="its family, for other robots than the SMG")
    design: dict[str, Any] = Field(description="its interchange data (what POST /draw and POST /cycle take)")
    columns: list[ColumnInfo] = Field(description="the front rows' columns: variables, objectives, the rest")


class CycleResult(BaseModel):
    """Along the test cycle, per instant: κ_t (N), κ_r (N·m) and the lowest natural frequency (Hz);
    null where the instant cannot be evaluated, and then its reason."""

    design: str
    robot: str | None = None
    t: list[float] = Field(description="the instants, s")
    kappa_t: list[float | None] = Field(description="N")
    kappa_r: list[float | None] = Field(description="N·m")
    frequency: list[float | None] = Field(description="the lowest natural frequency, Hz")
    reason: list[str | None] = Field(description="why an instant has null values (out of reach, a mechanism); null "
                                                 "where it has them all")


# -- helpers ----------------------------------------------------------------------------
def _design(data: dict):
    """A design from interchange data, or 422 naming the field (as POST /evaluate does)."""
    from model.robots import design_from_data

    try:
        return design_from_data(data)
    except ValidationError as e:
        msg = describe_validation_error(e).splitlines()[0]
        raise ApiError(422, f"design.{msg}", "design." + msg.split(":")[0]) from None
    except ValueError as e:
        raise ApiError(422, f"design.{e}", "design.robot") from None


def _sense(name: str) -> Literal["max", "min"]:
    return "max" if OBJECTIVES[name][1] > 0 else "min"


_SMG_UNITS = {"l0": "m", "w_II": "m", "a_II": "m", "a_I": "m", "l2": "m", "l3": "m", "theta2_deg": "deg",
              "theta3_deg": "deg", "workspace_m3": "m³", "cycle_ok_fraction": "1", "kappa_t_pose": "N",
              "kappa_r_pose": "N·m", "mass_kg": "kg", "sii": "1", "required_missed": "1"}


def _construction_unit(column: str) -> str | None:
    kind = column.split("_", 1)[1] if "_" in column else column
    return {"spacing": "m", "offset": "m", "size": "m", "depth": "m", "wall": "m", "members": "1"}.get(kind)


#: the last field of a variable's path → its unit, for the lengths and layups of the shipped robots' data
_FIELD_UNITS = {"upper_arm": "m", "forearm": "m", "base_radius": "m", "platform_radius": "m", "diameter": "m",
                "depth_p": "m", "width_n": "m", "wall": "m", "L": "m", "layup": "deg"}


def _columns(spec) -> list[dict]:
    """The front's columns of a resolved spec with their kinds and units."""
    from optimizer.quantities import objective_column, quantity_label

    cols: list[dict] = []
    seen: set[str] = set()

    def add(column, kind, unit=None, **kw):
        if column not in seen:
            seen.add(column)
            cols.append({"column": column, "kind": kind, "unit": unit, **kw})

    if spec.by_variables:
        for v in spec.design_space.variables:
            add(v.label, "variable", _FIELD_UNITS.get(v.targets[0].rsplit(".", 1)[-1]))
    else:
        from optimizer.design_space import parameter_columns

        for c in parameter_columns(spec.design_space):
            add(c, "variable", _SMG_UNITS.get(c) or _construction_unit(c))
    for o in spec.objectives:
        add(objective_column(spec, o), "objective", OBJECTIVES[o.name][0], sense=_sense(o.name), name=o.name,
            mode=o.mode)
    if spec.by_variables:
        for o in spec.constraints.limits:
            add(quantity_label(o), "constraint", OBJECTIVES[o.name][0], name=o.name, mode=o.mode)
        add("cycle_ok_fraction", "constraint", "1")
        if spec.constraints.required_workspace is not None:
            add("required_missed", "constraint", "1")
    else:
        for c in ("l2", "l3", "workspace_m3", "cycle_ok_fraction", "kappa_t_pose", "kappa_r_pose", "mass_kg", "sii"):
            add(c, "constraint" if c == "cycle_ok_fraction" else "derived", _SMG_UNITS[c])
    return cols


def _base_design(spec):
    if spec.by_variables:
        from optimizer.named_space import base_design_of

        return base_design_of(spec)
    from model import preset

    return preset("reference") if spec.base_design == "reference" else spec.base_design


# -- routes -----------------------------------------------------------------------------
@router.get("/objectives", response_model=ObjectiveList, responses=error_responses(500))
def objectives():
    """The objective library: each quantity's unit, sense (max / min) and modes."""
    return {"objectives": {name: {"unit": unit, "sense": _sense(name), "modes": list(QUANTITY_MODES[name]),
                                  "thesis": name in THESIS_OBJECTIVES}
                           for name, (unit, _s) in OBJECTIVES.items()}}


@router.get("/runs/{run_id}/base-design", response_model=BaseDesign, responses=error_responses(404, 422, 503, 500))
def base_design(run_id: str, store: StoreDep):
    """The run's base design (its spec's `robot`, or the SMG `base_design`) as interchange data,
    and its front's columns (variables, objectives, constraints) with their units.  422 when the
    stored spec no longer resolves."""
    info = store.get_run(run_id)
    if info is None:
        raise ApiError(404, f"no run {run_id[:100]!r}", "run_id")
    try:
        spec = resolve_spec(store.spec(run_id) or {})
        design = _base_design(spec)
    except ValidationError as e:
        raise ApiError(422, "the run's spec: " + describe_validation_error(e).splitlines()[0], "spec") from None
    except (KeyError, TypeError, ValueError) as e:
        raise ApiError(422, f"the run's spec: {str(e).strip(chr(39))}"[:1000], "spec") from None
    return {"run": info.id, "name": design.name, "robot": getattr(design, "robot", None),
            "design": json_safe(design.to_interchange()), "columns": _columns(spec)}


@router.post("/draw", response_class=Response, dependencies=MUTATING,
             responses={200: {"description": "the drawing, an SVG document",
                              "content": {"image/svg+xml": {"schema": {"type": "string"}}}}, **_POST_ERRORS})
async def draw(req: Annotated[DrawRequest, Body()]):
    """A to-scale drawing of the design at the pose (top and side views) as SVG: one
    ``<path class="member">`` per flexible member; no script, no style attribute, every name as
    escaped text.  422 for a bad design (naming the field) or a pose out of reach."""
    from ..drawing import robot_drawing

    design = _design(req.design)

    def render() -> str:
        try:
            return robot_drawing(design, req.pose)
        except ValueError as e:
            raise ApiError(422, f"pose: {e}"[:1000], "pose") from None

    svg = await anyio.to_thread.run_sync(render)
    return Response(svg, media_type="image/svg+xml",
                    headers={"Content-Security-Policy": "default-src 'none'; sandbox",
                             "Content-Disposition": 'inline; filename="design.svg"'})


@router.post("/cycle", response_model=CycleResult, dependencies=MUTATING, responses=_POST_ERRORS)
async def cycle(req: Annotated[CycleRequest, Body()]):
    """κ_t, κ_r and the lowest natural frequency along the test cycle (`samples` instants)."""
    design = _design(req.design)

    def compute() -> dict:
        import numpy as np

        from model.cycle import cycle_times
        from model.robots import frequencies, stiffness

        n = req.samples
        res = stiffness(design, cycle=n)
        freq = frequencies(design, cycle=n)
        ok = np.asarray(res.ok[0], dtype=bool)
        f_ok = np.asarray(freq.ok[0], dtype=bool) & ok
        lowest = np.asarray(freq.frequencies_hz[0], dtype=float)[:, 0]

        def col(values, good):
            return [float(v) if g and np.isfinite(v) else None for v, g in zip(np.asarray(values, dtype=float), good)]

        out = {"design": design.name, "robot": getattr(design, "robot", None),
               "t": [float(t) for t in cycle_times(n)], "kappa_t": col(res.kappa_t[0], ok),
               "kappa_r": col(res.kappa_r[0], ok), "frequency": col(lowest, f_ok)}
        reasons = []
        for i in range(n):
            full = all(out[k][i] is not None for k in ("kappa_t", "kappa_r", "frequency"))
            why = str(res.reason[0][i] or freq.reason[0][i] or "") if not ok[i] else str(freq.reason[0][i] or "")
            reasons.append(None if full else (why or "a value is not finite"))
        out["reason"] = reasons
        return out

    return await anyio.to_thread.run_sync(compute)
