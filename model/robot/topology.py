"""The limbs of a robot description: the chains of bodies from the ground to the platform.

Each body but the ground and the platform lies on exactly one chain and has exactly two
joints (one toward the ground, one toward the platform); each joint lies on one chain.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Limb", "limbs_of"]


@dataclass(frozen=True)
class Limb:
    """A chain: joint indices from the ground to the platform, each with `forward` True when
    the joint's parent is on the ground side; bodies in between."""

    joints: tuple[int, ...]
    forward: tuple[bool, ...]
    bodies: tuple[str, ...]


def limbs_of(desc) -> list[Limb]:
    """The description's limbs (ValueError naming the body or joint that breaks the rule)."""
    from .description import GROUND

    platform = desc.platform.body
    incident: dict[str, list[int]] = {b.name: [] for b in desc.bodies}
    incident[GROUND] = []
    for i, j in enumerate(desc.joints):
        incident[j.parent].append(i)
        incident[j.child].append(i)
    used: set[int] = set()
    seen: set[str] = set()
    limbs = []
    for start in incident[GROUND]:
        if start in used:
            continue
        joints, forward, bodies = [], [], []
        here, via = GROUND, start
        while True:
            j = desc.joints[via]
            nxt = j.child if j.parent == here else j.parent
            joints.append(via)
            forward.append(j.parent == here)
            used.add(via)
            if nxt == platform:
                break
            if nxt == GROUND:
                raise ValueError(f"joints.{via}: the chain through {here!r} returns to the ground without reaching "
                                 f"the platform {platform!r}")
            if nxt in seen:
                raise ValueError(f"bodies: {nxt!r} is on two limbs (closed loops between limbs are not supported)")
            if len(incident[nxt]) != 2:
                raise ValueError(f"bodies: {nxt!r} has {len(incident[nxt])} joints; a limb must be a chain from the "
                                 f"ground to the platform {platform!r} (each body in it with two joints)")
            seen.add(nxt)
            bodies.append(nxt)
            here, via = nxt, next(k for k in incident[nxt] if k != via)
        limbs.append(Limb(tuple(joints), tuple(forward), tuple(bodies)))
    if not limbs:
        raise ValueError("joints: no joint connects a body to the ground")
    for b in desc.bodies:
        if b.name != platform and b.name not in seen:
            raise ValueError(f"bodies: {b.name!r} is not on any limb from the ground to the platform {platform!r}")
    for i in range(len(desc.joints)):
        if i not in used:
            raise ValueError(f"joints.{i}: {desc.joints[i].name!r} is not part of a limb from the ground to the "
                             "platform")
    return limbs
