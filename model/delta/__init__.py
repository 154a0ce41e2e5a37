"""The Delta robot family (DELTA.md): its interchange format, closed-form kinematics, its
structure for the generic engine (`model.structure`), and its analyses."""

from .analysis import DeltaStiffnessResult, delta_cycle_poses, delta_frequencies, delta_stiffness
from .design import DELTA_PRESETS, DeltaDesign, delta_preset

__all__ = ["DeltaDesign", "DELTA_PRESETS", "delta_preset", "delta_stiffness", "delta_frequencies",
           "delta_cycle_poses", "DeltaStiffnessResult"]
