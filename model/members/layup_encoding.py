"""A Π-joint construction as a vector of mixed variables, for the optimiser (thesis Ch. 6).

Variables (in this order; choices are integer indices into their option lists):

==========  ======  ============================================================
kind        choice  member section kind (`KINDS` by default)
members     int     member count n: ⌈n/2⌉ on line +1, ⌊n/2⌋ on line −1
size        real    diameter (round, laminate_tube) or width_n (rect_tube, laminate_box), m
depth       real    depth_p (rect_tube, laminate_box), m
wall        real    wall of a rect_tube, m
offset      real    b_max: the k members of a line sit at linspace(−b_max, b_max, k) along n
spacing     real    s, the distance between the two member lines, m
plies       int     ply count P of a laminate wall
angle_i     choice  ply angles (degrees, from `angles`): the first ⌈P/2⌉ plies when
                    `symmetric` (the rest mirror them: ply i = ply P−1−i), all P otherwise
==========  ======  ============================================================

Variables a kind does not use are ignored (and set to their lower bound by `encode`).
Every vector decodes to a valid construction (a documented repair): values are clipped
to their bounds and integers rounded; a rect_tube wall is cut to 0.45 of the smaller side;
a laminate's ply count is reduced until its wall is less than half the section; with
`balanced`, the ±θ plies of each magnitude alternate in sign (bottom up over the
independent plies), the last one becomes 0° when their number is odd, and so does an
angled middle ply of an odd symmetric layup.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..parts import PiJointSpec

__all__ = ["LayupEncoding", "KINDS", "ANGLES"]

KINDS = ("round", "rect_tube", "laminate_tube", "laminate_box")
ANGLES = (0.0, 45.0, -45.0, 90.0)
_LAMINATE = ("laminate_tube", "laminate_box")


@dataclass(frozen=True)
class LayupEncoding:
    """Vector ↔ Π-joint construction for one joint kind; bounds overridable."""

    joint: str = "proximal"
    kinds: tuple[str, ...] = KINDS
    members: tuple[int, int] = (2, 4)
    size: tuple[float, float] = (0.008, 0.08)
    depth: tuple[float, float] = (0.008, 0.08)
    wall: tuple[float, float] = (0.001, 0.006)
    offset: tuple[float, float] = (0.0, 0.06)
    spacing: tuple[float, float] = (0.03, 0.15)
    plies: tuple[int, int] = (1, 8)
    angles: tuple[float, ...] = ANGLES
    symmetric: bool = True
    balanced: bool = False
    isotropic_material: str = "al6061"
    ply_material: str = "ltm25"
    ply_thickness: float = 0.00017
    locked_hinges: str | None = None  # default: "body1" proximal (actuated), "none" distal

    def __post_init__(self):
        if self.joint not in ("proximal", "distal"):
            raise ValueError(f"joint must be 'proximal' or 'distal', got {self.joint!r}")
        unknown = set(self.kinds) - set(KINDS)
        if unknown or not self.kinds:
            raise ValueError(f"kinds: unknown section kinds {sorted(unknown)}; known: {KINDS}")
        for name in ("members", "size", "depth", "wall", "offset", "spacing", "plies"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ValueError(f"{name}: lower bound {lo} above upper bound {hi}")
        if self.members[0] < 1 or self.plies[0] < 1 or self.size[0] <= 0 or self.depth[0] <= 0:
            raise ValueError("members, plies, size and depth bounds must be positive")

    # -- the variables ----------------------------------------------------------------
    @property
    def n_angles(self) -> int:
        return math.ceil(self.plies[1] / 2) if self.symmetric else self.plies[1]

    def names(self) -> list[str]:
        return ["kind", "members", "size", "depth", "wall", "offset", "spacing", "plies"] + [
            f"angle_{i}" for i in range(self.n_angles)
        ]

    def variables(self) -> list[dict]:
        """[{name, type: 'choice'|'int'|'real', bounds or options}] in vector order."""
        out = [{"name": "kind", "type": "choice", "options": list(self.kinds)},
               {"name": "members", "type": "int", "bounds": list(self.members)}]
        for name in ("size", "depth", "wall", "offset", "spacing"):
            out.append({"name": name, "type": "real", "bounds": list(getattr(self, name))})
        out.append({"name": "plies", "type": "int", "bounds": list(self.plies)})
        out += [{"name": f"angle_{i}", "type": "choice", "options": list(self.angles)} for i in range(self.n_angles)]
        return out

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the vector (choices: 0 … len(options) − 1)."""
        lo, hi = [], []
        for v in self.variables():
            if v["type"] == "choice":
                lo.append(0.0)
                hi.append(float(len(v["options"]) - 1))
            else:
                lo.append(float(v["bounds"][0]))
                hi.append(float(v["bounds"][1]))
        return np.array(lo), np.array(hi)

    # -- decoding ---------------------------------------------------------------------
    def layup(self, plies: int, choices) -> list[float]:
        """The stacking sequence for P plies from the angle choices (with the repairs)."""
        free = math.ceil(plies / 2) if self.symmetric else plies
        half = [float(self.angles[int(c)]) for c in list(choices)[:free]]
        if self.balanced:
            # mirrored plies count twice, so the independent ones must balance by themselves;
            # an odd layup's middle ply (counted once) cannot be angled
            middle = self.symmetric and plies % 2 == 1
            if middle and half[-1] not in (0.0, 90.0):
                half[-1] = 0.0
            body = range(len(half) - 1 if middle else len(half))
            for mag in sorted({abs(half[i]) for i in body} - {0.0, 90.0}):
                idx = [i for i in body if abs(half[i]) == mag]
                for k, i in enumerate(idx):
                    half[i] = mag if k % 2 == 0 else -mag
                if len(idx) % 2:
                    half[idx[-1]] = 0.0
        return self._expand(half, plies)

    def _expand(self, half: list[float], plies: int) -> list[float]:
        if not self.symmetric:
            return list(half)
        return half + half[: plies // 2][::-1]

    def decode(self, x) -> PiJointSpec:
        """A valid Π-joint construction from a vector (see the module doc for the repair)."""
        x = np.asarray(x, dtype=float)
        if x.shape != (len(self.names()),):
            raise ValueError(f"layup vector: expected {len(self.names())} values, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("layup vector: non-finite values")
        lo, hi = self.bounds()
        x = np.clip(x, lo, hi)
        val = dict(zip(self.names(), x))
        kind = self.kinds[int(round(val["kind"]))]
        n = int(round(val["members"]))
        size, depth, wall = float(val["size"]), float(val["depth"]), float(val["wall"])
        plies = int(round(val["plies"]))
        choices = [int(round(val[f"angle_{i}"])) for i in range(self.n_angles)]
        if kind == "round":
            section = {"kind": "round", "diameter": size, "material": self.isotropic_material}
        elif kind == "rect_tube":
            wall = min(wall, 0.45 * min(size, depth))
            section = {"kind": "rect_tube", "width_n": size, "depth_p": depth, "wall": wall,
                       "material": self.isotropic_material}
        else:
            limit = size if kind == "laminate_tube" else min(size, depth)
            while plies > 1 and 2 * plies * self.ply_thickness >= limit:
                plies -= 1
            section = {"kind": kind, "layup": self.layup(plies, choices), "material": self.ply_material}
            section.update({"diameter": size} if kind == "laminate_tube" else {"width_n": size, "depth_p": depth})
        b = float(val["offset"])
        members = []
        for line, k in ((1, math.ceil(n / 2)), (-1, n // 2)):
            for off in (np.linspace(-b, b, k) if k > 1 else [0.0] * k)[::-1]:
                members.append({"line": line, "offset": float(off), "section": dict(section)})
        locked = self.locked_hinges or ("body1" if self.joint == "proximal" else "none")
        return PiJointSpec.model_validate(
            {"spacing": float(val["spacing"]), "locked_hinges": locked, "short_side_angle_deg": None,
             "members": members}
        )

    # -- encoding (the inverse, for the presets) ----------------------------------------------
    def encode(self, spec: PiJointSpec) -> np.ndarray:
        """The vector of a construction this encoding can represent (e.g. the presets).

        Raises ValueError when it cannot: members of different sections, offsets not in
        the arrangement above, values outside the bounds, angles not in the set.
        """
        secs = [m.section for m in spec.members]
        first = secs[0]
        if any(s != first for s in secs):
            raise ValueError("encode: every member must have the same section")
        if first.kind not in self.kinds:
            raise ValueError(f"encode: section kind {first.kind!r} is not among {self.kinds}")
        n = len(spec.members)
        b = max((abs(m.offset) for m in spec.members), default=0.0)
        want = self.decode_arrangement(n, b)
        have = sorted((m.line, round(m.offset, 12)) for m in spec.members)
        if have != sorted((line, round(off, 12)) for line, off in want):
            raise ValueError("encode: the members are not arranged as ⌈n/2⌉ on line +1, ⌊n/2⌋ on line −1, "
                             "evenly spread over ±b_max along n")
        lo, _ = self.bounds()
        val = dict(zip(self.names(), lo))
        val.update(kind=self.kinds.index(first.kind), members=n, spacing=spec.spacing, offset=b)
        if first.kind == "round":
            val["size"] = first.diameter
        elif first.kind == "rect_tube":
            val.update(size=first.width_n, depth=first.depth_p, wall=first.wall)
        else:
            val["size"] = first.diameter if first.kind == "laminate_tube" else first.width_n
            if first.kind == "laminate_box":
                val["depth"] = first.depth_p
            layup = [float(a) for a in first.layup]
            val["plies"] = len(layup)
            if self.symmetric and layup != layup[::-1]:
                raise ValueError("encode: the layup is not symmetric (the encoding mirrors its plies)")
            free = layup[: math.ceil(len(layup) / 2)] if self.symmetric else layup
            for i, a in enumerate(free):
                if a not in self.angles:
                    raise ValueError(f"encode: ply angle {a} is not in {self.angles}")
                val[f"angle_{i}"] = self.angles.index(a)
        x = np.array([float(val[k]) for k in self.names()])
        lo, hi = self.bounds()
        out = (x < lo - 1e-12) | (x > hi + 1e-12)
        if out.any():
            bad = [self.names()[i] for i in np.nonzero(out)[0]]
            raise ValueError(f"encode: outside the bounds: {', '.join(bad)}")
        if self.decode(x).model_dump() != spec.model_copy(update={"description": None}).model_dump():
            raise ValueError("encode: the construction does not decode back to itself")
        return x

    @staticmethod
    def decode_arrangement(n: int, b: float) -> list[tuple[int, float]]:
        out = []
        for line, k in ((1, math.ceil(n / 2)), (-1, n // 2)):
            out += [(line, float(o)) for o in (np.linspace(-b, b, k) if k > 1 else [0.0] * k)]
        return out


