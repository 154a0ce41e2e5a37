"""smg-design's mechanics: screws → springs → joints → Π-joint → robot → indices.

Pure functions over NumPy arrays, batched over a leading designs × poses axis.
The public entry point is :func:`evaluate_stiffness`.
"""

from .cycle import cycle_poses, cycle_times
from .parts import describe_validation_error
from .smg.batch import DesignBatch
from .smg.design import SMGDesign, design_from_thesis_vector, preset
from .smg.evaluate import StiffnessResult, evaluate_stiffness
from .stiffness_indices import stiffness_improvement_index, stiffness_indices

__all__ = [
    "DesignBatch",
    "SMGDesign",
    "StiffnessResult",
    "cycle_poses",
    "cycle_times",
    "describe_validation_error",
    "design_from_thesis_vector",
    "evaluate_stiffness",
    "preset",
    "stiffness_improvement_index",
    "stiffness_indices",
]
