"""An independent finite-element reference: 3-D frame models in OpenSees (openseespy).

Nothing here uses the project's stiffness code: members are OpenSees elasticBeamColumn
elements (Euler–Bernoulli) with end releases for hinges, rigid bodies are rigidLink
constraints to a master node, revolutes between rigid bodies are zeroLength penalty
elements (VALIDATION-NOTES.md), and a stiffness at a node is the inverse of the
compliance measured with six unit load cases.  Only the geometry (points and axes)
comes from the caller.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os

import numpy as np

_spec = importlib.util.find_spec("openseespylinux")
if _spec is not None:  # the Linux wheel's LAPACK needs its bundled BLAS loaded first
    _lib = os.path.join(os.path.dirname(_spec.origin), "lib", "libblas.so.3")
    if os.path.exists(_lib):
        ctypes.CDLL(_lib, mode=ctypes.RTLD_GLOBAL)
import openseespy.opensees as ops  # noqa: E402

# OpenSees dof order per node: ux uy uz rx ry rz; ours: rx ry rz ux uy uz.
_PERM = np.array([3, 4, 5, 0, 1, 2])


class Frame:
    """A frame model description, built into OpenSees on demand (once per load case)."""

    def __init__(self) -> None:
        self.nodes: list[np.ndarray] = []
        self.fixed: list[int] = []
        self.beams: list[tuple] = []
        self.rigid: list[tuple[int, int]] = []
        self.zero_length: list[tuple[int, int, dict[int, float]]] = []
        self.masses: dict[int, list[float]] = {}

    def node(self, xyz) -> int:
        self.nodes.append(np.asarray(xyz, dtype=float))
        return len(self.nodes)

    def mass(self, tag: int, m: float, inertia_diag) -> None:
        """Lumped mass and rotational inertias (about global X, Y, Z) at a node."""
        self.masses[tag] = [m, m, m, *map(float, inertia_diag)]

    def fix(self, tag: int) -> None:
        self.fixed.append(tag)

    def beam(self, i, j, ea, gj, ei_y, ei_z, vecxz, release_z: int = 0) -> None:
        """A member from node i to j; local z in the plane of x and vecxz; EI_z about local z.

        release_z: 0 none, 1 moment about local z released at i, 2 at j, 3 both (hinges).
        """
        self.beams.append((i, j, ea, gj, ei_y, ei_z, np.asarray(vecxz, dtype=float), release_z))

    def rigid_link(self, master: int, slave: int) -> None:
        self.rigid.append((master, slave))

    def springs(self, i: int, j: int, stiffness: dict[int, float]) -> None:
        """zeroLength element between nodes i, j: {OpenSees dof 1..6: stiffness} in global axes."""
        self.zero_length.append((i, j, stiffness))

    def revolute_z(self, i: int, j: int, kt: float = 1e13, kr: float = 1e11) -> None:
        """A revolute about global Z between two nodes: stiff in five directions, free about Z."""
        self.springs(i, j, {1: kt, 2: kt, 3: kt, 4: kr, 5: kr})

    def _build(self) -> None:
        ops.wipe()
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        for tag, xyz in enumerate(self.nodes, start=1):
            ops.node(tag, *map(float, xyz))
        for tag in self.fixed:
            ops.fix(tag, 1, 1, 1, 1, 1, 1)
        mat = 0
        ele = 0
        for i, j, ea, gj, ei_y, ei_z, vecxz, rel in self.beams:
            ele += 1
            ops.geomTransf("Linear", ele, *map(float, vecxz))
            args = [float(ea), 1.0, 1.0, float(gj), float(ei_y), float(ei_z), ele]
            if rel:
                args += ["-releasez", int(rel)]
            ops.element("elasticBeamColumn", ele, i, j, *args)
        for m, s in self.rigid:
            ops.rigidLink("beam", m, s)
        for i, j, kd in self.zero_length:
            ele += 1
            mats, dirs = [], []
            for dof, k in kd.items():
                mat += 1
                ops.uniaxialMaterial("Elastic", mat, float(k))
                mats.append(mat)
                dirs.append(dof)
            ops.element("zeroLength", ele, i, j, "-mat", *mats, "-dir", *dirs)
        for tag, m in self.masses.items():
            ops.mass(tag, *m)

    def compliance_at(self, tag: int) -> np.ndarray:
        """6×6 compliance at a node, in our [θ; δ] ← [n; f] ordering, global axes."""
        c = np.zeros((6, 6))
        for col in range(6):
            self._build()
            load = [0.0] * 6
            load[col] = 1.0
            ops.timeSeries("Linear", 1)
            ops.pattern("Plain", 1, 1)
            ops.load(tag, *load)
            ops.constraints("Transformation")
            ops.numberer("Plain")
            ops.system("FullGeneral")
            ops.test("NormDispIncr", 1e-12, 10)
            ops.algorithm("Linear")
            ops.integrator("LoadControl", 1.0)
            ops.analysis("Static")
            if ops.analyze(1) != 0:
                raise RuntimeError("OpenSees analysis failed (singular model?)")
            c[:, col] = ops.nodeDisp(tag)
        ops.wipe()
        return c[np.ix_(_PERM, _PERM)]

    def stiffness_at(self, tag: int) -> np.ndarray:
        """6×6 stiffness at a node ([θ; δ] → [n; f]), the inverse of its compliance."""
        c = self.compliance_at(tag)
        return np.linalg.inv(0.5 * (c + c.T))


    def frequencies_hz(self, count: int) -> np.ndarray:
        """The `count` lowest natural frequencies (Hz) of the model with its masses."""
        self._build()
        ops.constraints("Transformation")
        ops.numberer("Plain")
        ops.system("FullGeneral")
        lam = np.array(ops.eigen("-fullGenLapack", count))
        ops.wipe()
        return np.sqrt(lam) / (2 * np.pi)


def scaled_error(k, k_ref) -> float:
    """max |K − K_ref| / sqrt(K_ref_ii K_ref_jj), entrywise (the issue's tolerance measure)."""
    d = np.sqrt(np.abs(np.diag(k_ref)))
    return float(np.max(np.abs(k - k_ref) / np.outer(d, d)))
