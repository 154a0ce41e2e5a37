"""Design spaces: decision vectors ↔ designs (thesis (5.10)).

* `thesis`: ``[l0, θ2, θ3, w_II, a_II]`` (m, rad; bounds in the spec in degrees) (5.10);
  l2, l3 follow from the reference pose (5.8–5.9); a vector giving l2 or l3 ≤ 0 is kept,
  invalid, with the reason.
* `thesis+constructions`: those five followed by the proximal and then the distal
  Π-joint's construction variables of `model.layup_encoding.LayupEncoding` (member kind,
  count, sizes, ply count and angles): a documented mixed encoding whose integer and
  choice variables are rounded by the optimiser's repair and decoded with the
  encoding's own repair, so every vector is a valid construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from model import DesignBatch, SMGDesign, design_from_thesis_vector
from model.members.layup_encoding import LayupEncoding
from model.smg.constructions import with_construction

from .spec import DesignSpaceSpec

__all__ = ["DesignSpace", "GEOMETRY_NAMES", "parameter_columns"]

GEOMETRY_NAMES = ("l0", "theta2", "theta3", "w_II", "a_II")
#: the named parameters of `DesignSpace.describe`: geometry, then per Π-joint its construction
DESCRIBED_GEOMETRY = ("l0", "theta2_deg", "theta3_deg", "w_II", "a_II", "a_I")
DESCRIBED_CONSTRUCTION = ("kind", "members", "spacing", "offset", "size", "depth", "wall", "layup")


def parameter_columns(spec: DesignSpaceSpec) -> list[str]:
    """The keys of `DesignSpace.describe`'s rows for a design space."""
    cols = list(DESCRIBED_GEOMETRY)
    if spec.kind == "thesis+constructions":
        cols += [f"{joint}_{n}" for joint in ("proximal", "distal") for n in DESCRIBED_CONSTRUCTION]
    return cols


def _encoding(joint: str, c) -> LayupEncoding:
    return LayupEncoding(
        joint=joint, kinds=tuple(c.kinds), members=tuple(c.members), size=tuple(c.size), depth=tuple(c.depth),
        wall=tuple(c.wall), offset=tuple(c.offset), spacing=tuple(c.spacing), plies=tuple(c.plies),
        angles=tuple(float(a) for a in c.angles), symmetric=c.symmetric, balanced=c.balanced,
        isotropic_material=c.isotropic_material, ply_material=c.ply_material,
    )


def _unit_or_none(batch):
    try:
        return batch.unit_construction()
    except ValueError:  # matrix sections: from_thesis_vectors reports it
        return None


@dataclass
class DesignSpace:
    """Bounds, variable kinds and decoding of one design space."""

    spec: DesignSpaceSpec
    base: SMGDesign

    def __post_init__(self):
        s = self.spec
        lo = [s.l0[0], np.radians(s.theta2_deg[0]), np.radians(s.theta3_deg[0]), s.w_II[0], s.a_II[0]]
        hi = [s.l0[1], np.radians(s.theta2_deg[1]), np.radians(s.theta3_deg[1]), s.w_II[1], s.a_II[1]]
        self.names = list(GEOMETRY_NAMES)
        self.integer = [False] * 5
        self.encodings: list[LayupEncoding] = []
        if s.kind == "thesis+constructions":
            for joint in ("proximal", "distal"):
                enc = _encoding(joint, getattr(s, joint))
                elo, ehi = enc.bounds()
                lo += list(elo)
                hi += list(ehi)
                self.names += [f"{joint}.{n}" for n in enc.names()]
                self.integer += [v["type"] != "real" for v in enc.variables()]
                self.encodings.append(enc)
        self.base_batch = DesignBatch.from_designs(self.base)
        self.unit = None if s.kind != "thesis" else _unit_or_none(self.base_batch)
        self.xl = np.array(lo, dtype=float)
        self.xu = np.array(hi, dtype=float)
        self.integer = np.array(self.integer, dtype=bool)

    @property
    def n_var(self) -> int:
        return self.xl.size

    def repair(self, x: np.ndarray) -> np.ndarray:
        """Clip to the bounds and round the integer and choice variables."""
        x = np.clip(np.asarray(x, dtype=float), self.xl, self.xu)
        x[..., self.integer] = np.rint(x[..., self.integer])
        return x

    def decode(self, x) -> tuple[DesignBatch, np.ndarray, np.ndarray]:
        """Designs of a population x (n, n_var): (batch of the usable ones, index of each
        in x, reason per row of x ('' for usable))."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if not self.encodings:
            batch = DesignBatch.from_thesis_vectors(x[:, :5], self.base, base_batch=self.base_batch, unit=self.unit)
            return batch, np.arange(len(x)), np.asarray(batch.reason, dtype=object)
        designs, index = [], []
        reason = np.full(len(x), "", dtype=object)
        sizes = [len(e.names()) for e in self.encodings]
        for i, row in enumerate(self.repair(x)):
            try:
                d = design_from_thesis_vector(row[:5], self.base)
            except ValueError as e:
                reason[i] = str(e)
                continue
            start = 5
            for enc, size in zip(self.encodings, sizes):
                d = with_construction(d, enc.joint, enc.decode(row[start:start + size]))
                start += size
            designs.append(d)
            index.append(i)
        if not designs:
            return None, np.array([], dtype=int), reason
        batch = DesignBatch.from_designs(designs)
        reason[index] = batch.reason
        return batch, np.array(index), reason

    def design_data(self, x) -> list[dict | None]:
        """Each row's complete design as interchange data (what `smg stiffness` reads), None for a
        row that makes no design."""
        out = []
        sizes = [len(e.names()) for e in self.encodings]
        for row in (self.repair(np.atleast_2d(np.asarray(x, dtype=float))) if self.encodings
                    else np.atleast_2d(np.asarray(x, dtype=float))):
            try:
                d = design_from_thesis_vector(row[:5], self.base)
            except ValueError:
                out.append(None)
                continue
            start = 5
            for enc, size in zip(self.encodings, sizes):
                d = with_construction(d, enc.joint, enc.decode(row[start:start + size]))
                start += size
            out.append(d.to_interchange())
        return out

    def describe(self, x) -> list[dict]:
        """Named design parameters of each row (angles in degrees, constructions decoded)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        out = []
        for row in self.repair(x) if self.encodings else x:
            d = {"l0": row[0], "theta2_deg": np.degrees(row[1]), "theta3_deg": np.degrees(row[2]),
                 "w_II": row[3], "a_II": row[4], "a_I": row[3] + row[4]}
            start = 5
            for enc in self.encodings:
                size = len(enc.names())
                spec = enc.decode(row[start:start + size])
                sec = spec.members[0].section
                d.update({
                    f"{enc.joint}_kind": sec.kind, f"{enc.joint}_members": len(spec.members),
                    f"{enc.joint}_spacing": spec.spacing,
                    f"{enc.joint}_offset": max(abs(m.offset) for m in spec.members),
                    f"{enc.joint}_size": getattr(sec, "diameter", getattr(sec, "width_n", None)),
                    f"{enc.joint}_depth": getattr(sec, "depth_p", None),
                    f"{enc.joint}_wall": getattr(sec, "wall", None),
                    f"{enc.joint}_layup": "/".join(f"{a:g}" for a in getattr(sec, "layup", [])) or None,
                })
                start += size
            out.append(d)
        return out
