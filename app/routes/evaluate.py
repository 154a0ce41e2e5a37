"""``POST /evaluate``: one design at given poses, or along its test cycle: 6×6 stiffness,
indices, natural frequencies.  Needs no token (it stores nothing) but is bounded (1 000
poses or a 1 001-sample cycle per request) and refused across origins like every POST."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Depends
from pydantic import ValidationError

from model import SMGDesign, describe_validation_error, evaluate_stiffness
from model.robots import ROBOT_PRESETS, any_preset, design_from_data

from ..files import json_safe
from .deps import SafeJSONRoute, same_origin_json
from .errors import ApiError, error_responses
from .schemas import EvaluateRequest, EvaluateResult

__all__ = ["router"]

router = APIRouter(tags=["evaluate"], route_class=SafeJSONRoute)


@router.post("/evaluate", response_model=EvaluateResult, response_model_exclude_unset=True,
             dependencies=[Depends(same_origin_json)], responses=error_responses(403, 413, 415, 422, 500))
def evaluate(req: Annotated[EvaluateRequest, Body(examples=[{"preset": "reference",
                                                             "poses": [[0.3, 0, 0.991, 0]]}])]):
    """One design at given poses (or along its cycle): 6×6 stiffness, indices, frequencies."""
    return _evaluate(req)


def _evaluate(req: EvaluateRequest) -> dict:
    """One design at given poses (or along its cycle): 6×6 stiffness, indices, frequencies."""
    import numpy as np

    if req.design is not None and req.preset is not None:
        raise ApiError(422, "give a design or a preset, not both", "design")
    if req.poses is not None and req.cycle is not None:
        raise ApiError(422, "give poses or cycle, not both", "cycle")
    if req.design is not None:
        try:
            design = design_from_data(req.design)
        except ValidationError as e:
            msg = describe_validation_error(e).splitlines()[0]
            raise ApiError(422, f"design.{msg}", "design." + msg.split(":")[0]) from None
        except ValueError as e:
            raise ApiError(422, f"design.{e}", "design.robot") from None
    else:
        name = req.preset or "reference"
        if name not in ROBOT_PRESETS:
            raise ApiError(422, f"unknown design preset {name!r}; known: {ROBOT_PRESETS}", "preset")
        design = any_preset(name)
    if not isinstance(design, SMGDesign):
        return _evaluate_robot(design, req)
    if req.poses is not None and any(len(p) != 4 for p in req.poses):
        raise ApiError(422, "poses: an SMG pose is [x, y, z, phi]", "poses")
    poses = np.array(req.poses, dtype=float) if req.poses else None
    res = evaluate_stiffness(design, poses, cycle=req.cycle)
    freq = None
    if req.frequencies:
        from model.smg.dynamics import natural_frequencies

        freq = natural_frequencies(design, poses, cycle=req.cycle, lumped=req.lumped)
    out = []
    for i in range(res.poses.shape[1]):
        ok = bool(res.ok[0, i])
        out.append({
            "pose": dict(zip(("x", "y", "z", "phi"), map(float, res.poses[0, i]))),
            "reachable": ok, "reason": str(res.reason[0, i]) or None,
            "K": res.K[0, i].tolist() if ok else None,
            "kappa_t": float(res.kappa_t[0, i]) if ok else None,
            "kappa_r": float(res.kappa_r[0, i]) if ok else None,
            "frequencies_hz": freq.frequencies_hz[0, i].tolist() if (freq is not None and ok) else None,
        })
    return {"design": design.name, "results": json_safe(out)}


def _evaluate_robot(design, req: EvaluateRequest) -> dict:
    """`_evaluate` for a Delta or a general description: the same rows, poses of the
    platform's motion type ([x, y, z] for a translational platform; a fourth value must be 0)."""
    from ..robot_cli import frequency_rows, stiffness_rows

    try:
        rows = stiffness_rows(design, req.poses, req.cycle)
        freqs = frequency_rows(design, req.poses, req.lumped) if req.frequencies and req.cycle is None else None
    except ValueError as e:
        raise ApiError(422, str(e), "poses") from None
    if req.frequencies and req.cycle is not None:
        from model.delta import DeltaDesign, delta_frequencies
        from model.robot import robot_frequencies

        fn = delta_frequencies if isinstance(design, DeltaDesign) else robot_frequencies
        res = fn(design, cycle=req.cycle, lumped=req.lumped)
        freqs = [{"frequencies_hz": res.frequencies_hz[0, i].tolist() if res.ok[0, i] else None}
                 for i in range(res.poses.shape[1])]
    for i, row in enumerate(rows):
        row["frequencies_hz"] = freqs[i]["frequencies_hz"] if freqs is not None else None
    return {"design": design.name, "robot": design.robot, "results": json_safe(rows)}
