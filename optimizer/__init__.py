"""smg-design's optimiser: NSGA-II (pymoo) over link lengths and Π-joint constructions."""

from .checkpoint import CheckpointError
from .run import OptimizationRun, RunResult, SMGProblem
from .spec import PRESETS, RunSpec, resolve_spec, run_spec_schema

__all__ = ["CheckpointError", "OptimizationRun", "RunResult", "SMGProblem", "RunSpec", "PRESETS", "resolve_spec",
           "run_spec_schema"]
