"""Designs of every robot family behind one door: read a design from its interchange data
(the family named by its ``"robot"`` field; none is the SMG of MODEL.md §10) or by preset name.
"""

from __future__ import annotations

from .delta.design import DELTA_PRESETS, DeltaDesign, delta_preset
from .parts import packaged_json
from .robot.description import RobotDescription
from .smg.design import PRESETS as SMG_PRESETS
from .smg.design import SMGDesign, preset

__all__ = ["design_from_data", "any_preset", "ROBOT_PRESETS", "FAMILIES", "AnyDesign", "DESCRIPTION_PRESETS",
           "stiffness", "frequencies", "as_description", "family_of"]

AnyDesign = SMGDesign | DeltaDesign | RobotDescription
#: "robot" field → the family's design model (None: the SMG); "general": any robot as data
FAMILIES = {None: SMGDesign, "smg": SMGDesign, "delta": DeltaDesign, "general": RobotDescription}
#: robots shipped only as general descriptions: name → data file under model/data
DESCRIPTION_PRESETS = {"orthoglide-reference": "orthoglide-reference.json"}
ROBOT_PRESETS = sorted(set(SMG_PRESETS) | set(DELTA_PRESETS) | set(DESCRIPTION_PRESETS))





def design_from_data(data: dict) -> AnyDesign:
    """Validate interchange data as the design of its family (pydantic.ValidationError with
    field paths otherwise; ValueError for an unknown family)."""
    robot = data.get("robot") if isinstance(data, dict) else None
    if robot is not None and not isinstance(robot, str) or robot not in FAMILIES:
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
        return RobotDescription.model_validate(packaged_json(DESCRIPTION_PRESETS[name]))
    if name in SMG_PRESETS:
        return preset(name)
    raise KeyError(f"unknown design preset {name!r}; known: {ROBOT_PRESETS}")


def family_of(designs):
    """The design model of a design or a list of designs of one family (SMGDesign, DeltaDesign,
    RobotDescription; an SMG `DesignBatch` counts as SMGDesign); TypeError otherwise."""
    first = designs if not isinstance(designs, (list, tuple)) else designs[0]
    for kind in (SMGDesign, DeltaDesign, RobotDescription):
        if isinstance(first, kind):
            return kind
    from .smg.batch import DesignBatch

    if isinstance(first, DesignBatch):
        return SMGDesign
    raise TypeError(f"not a robot design: {type(first).__name__}")


def stiffness(designs, poses=None, *, cycle: int | None = None):
    """The 6×6 at the TCP and its indices for designs of any one family, batched over designs ×
    poses: the SMG's fast path (`model.evaluate_stiffness`), the Delta's closed-form plug-in
    (`model.delta.delta_stiffness`) or the generic path of a description (`model.robot.robot_stiffness`);
    every result has names, poses, K, kappa_t, kappa_r, lambda_min_k22, lambda_min_k11, ok, reason."""
    family = family_of(designs)
    if family is SMGDesign:
        from .smg.evaluate import evaluate_stiffness

        return evaluate_stiffness(designs, poses, cycle=cycle)
    if family is DeltaDesign:
        from .delta import delta_stiffness

        return delta_stiffness(designs, poses, cycle=cycle)
    from .robot import robot_stiffness

    return robot_stiffness(designs, poses, cycle=cycle)


def frequencies(designs, poses=None, *, cycle: int | None = None, lumped: bool = False):
    """Natural frequencies (Hz, lowest first) for designs of any one family (as `stiffness`)."""
    family = family_of(designs)
    if family is SMGDesign:
        from .smg.dynamics import natural_frequencies

        return natural_frequencies(designs, poses, cycle=cycle, lumped=lumped)
    if family is DeltaDesign:
        from .delta import delta_frequencies

        return delta_frequencies(designs, poses, cycle=cycle, lumped=lumped)
    from .robot import robot_frequencies

    return robot_frequencies(designs, poses, cycle=cycle, lumped=lumped)


def as_description(design) -> RobotDescription:
    """Any family's design as a general description (the families' compilers)."""
    if isinstance(design, RobotDescription):
        return design
    if isinstance(design, DeltaDesign):
        from .delta.description import delta_description

        return delta_description(design)
    from .smg.description import smg_description

    return smg_description(design)
