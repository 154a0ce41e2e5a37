"""Designs of every robot family behind one door: read a design from its interchange data
(the family named by its ``"robot"`` field; none is the SMG of MODEL.md §10) or by preset name.
"""

from __future__ import annotations

from .delta.design import DELTA_PRESETS, DeltaDesign, delta_preset
from .design import PRESETS as SMG_PRESETS
from .design import SMGDesign, preset

__all__ = ["design_from_data", "any_preset", "ROBOT_PRESETS", "FAMILIES", "AnyDesign"]

AnyDesign = SMGDesign | DeltaDesign
#: "robot" field → the family's design model (None: the SMG)
FAMILIES = {None: SMGDesign, "smg": SMGDesign, "delta": DeltaDesign}
ROBOT_PRESETS = sorted(set(SMG_PRESETS) | set(DELTA_PRESETS))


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
    if name in SMG_PRESETS:
        return preset(name)
    raise KeyError(f"unknown design preset {name!r}; known: {ROBOT_PRESETS}")
