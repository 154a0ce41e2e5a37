"""Designs of every robot family behind one door: read a design from its interchange data
(the family named by its ``"robot"`` field; none is the SMG of MODEL.md §10) or by preset name.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources

from .delta.design import DELTA_PRESETS, DeltaDesign, delta_preset
from .design import PRESETS as SMG_PRESETS
from .design import SMGDesign, preset
from .robot.description import RobotDescription

__all__ = ["design_from_data", "any_preset", "ROBOT_PRESETS", "FAMILIES", "AnyDesign", "DESCRIPTION_PRESETS"]

AnyDesign = SMGDesign | DeltaDesign | RobotDescription
#: "robot" field → the family's design model (None: the SMG); "general": any robot as data
FAMILIES = {None: SMGDesign, "smg": SMGDesign, "delta": DeltaDesign, "general": RobotDescription}
#: robots shipped only as general descriptions: name → data file under model/data
DESCRIPTION_PRESETS = {"orthoglide-reference": "orthoglide-reference.json"}
ROBOT_PRESETS = sorted(set(SMG_PRESETS) | set(DELTA_PRESETS) | set(DESCRIPTION_PRESETS))


@cache
def _description_text(filename: str) -> str:
    return resources.files("model").joinpath("data", filename).read_text(encoding="utf-8")


def design_from_data(data: dict) -> AnyDesign:
    """Validate interchange data as the design of its family (pydantic.ValidationError with
    field paths otherwise; ValueError for an unknown family)."""
    robot = data.get("robot") if isinstance(data, dict) else None
    if robot not in FAMILIES:
        raise ValueError(f"robot: unknown robot family {robot!r}; known: "
                         f"{sorted(k for k in FAMILIES if k)} (or none, for an SMG)")
    if robot == "smg":
        data = {k: v for k, v in data.items() if k != "robot"}
    return FAMILIES[robot].model_validate(data)


def any_preset(name: str) -> AnyDesign:
    """A preset design of any family (KeyError naming the known ones)."""
    if name in DELTA_PRESETS:
        return delta_preset(name)
    if name in DESCRIPTION_PRESETS:
        return RobotDescription.model_validate(json.loads(_description_text(DESCRIPTION_PRESETS[name])))
    if name in SMG_PRESETS:
        return preset(name)
    raise KeyError(f"unknown design preset {name!r}; known: {ROBOT_PRESETS}")
