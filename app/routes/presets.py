"""``GET /presets``: the names a client may use instead of writing a design or a spec."""

from __future__ import annotations

from fastapi import APIRouter

from model.robots import ROBOT_PRESETS
from model.smg.constructions import construction_presets
from optimizer import PRESETS as RUN_PRESETS

from .errors import error_responses
from .schemas import PresetList

__all__ = ["router"]

router = APIRouter(tags=["presets"])


@router.get("/presets", response_model=PresetList, responses=error_responses(500))
def presets():
    """Design presets, run presets and Π-joint construction presets."""
    cons = {j: sorted(v) for j, v in construction_presets().items()}
    return {"designs": ROBOT_PRESETS, "runs": {k: v for k, v in RUN_PRESETS.items()}, "constructions": cons}
