"""What a run will cost before it runs: evaluations and the peak memory of the process
that executes it, from the spec alone.

The memory model has two terms, each calibrated by measuring the peak of traced
allocations (tracemalloc) of real generations and real chunk evaluations on this code,
with a margin (the test `tests/test_run_resources.py` measures them again and checks that
the estimate bounds the measurement without exceeding it fourfold):

* NSGA-II itself (pymoo): its duplicate elimination builds offspring × offspring and
  offspring × population distance matrices and its survival sorts 2 × population
  individuals: about 18 bytes × population², taken as 24 bytes × population² + 16 MB;
* one evaluation chunk (`evaluation.chunk` designs, or the population if smaller): per
  design about 40–80 kB (decoding, the reference pose, the workspace), taken as 100 kB,
  plus per design and cycle sample about 12 kB for cycle stiffness objectives (taken
  16 kB), 25 kB for cycle frequency objectives (taken 32 kB) and 0.3 kB when only the
  cycle's reachability is needed (taken 1 kB).
"""

from __future__ import annotations

from dataclasses import dataclass

from .spec import RunSpec

__all__ = ["ResourceEstimate", "estimate_resources"]

MB = 1024 * 1024
_PYMOO_FIXED, _PYMOO_PER_POP2 = 16 * MB, 24
_PER_DESIGN = 100_000
_PER_SAMPLE = {"kappa_cycle": 16_000, "frequency_cycle": 32_000, "reachability": 1_000}


@dataclass(frozen=True)
class ResourceEstimate:
    """evaluations: population × generations (the designs the run evaluates); memory_bytes: the peak working memory
    above the interpreter's own; parts: bytes per cause; field: the spec field that
    dominates the memory (what to lower)."""

    evaluations: int
    memory_bytes: int
    parts: dict
    field: str

    def describe(self) -> str:
        parts = ", ".join(f"{k} {v / MB:,.0f} MB" for k, v in self.parts.items())
        return f"about {self.memory_bytes / MB:,.0f} MB of worker memory ({parts})"


def estimate_resources(spec: RunSpec) -> ResourceEstimate:
    """Evaluations and peak memory of running `spec` (see the module doc for the model)."""
    a, ev = spec.algorithm, spec.evaluation
    pop = a.population
    per_sample = 0
    if any(o.mode != "pose" and o.name.startswith("kappa") for o in spec.objectives):
        per_sample += _PER_SAMPLE["kappa_cycle"]
    elif spec.constraints.cycle_reachable:
        per_sample += _PER_SAMPLE["reachability"]
    if any(o.mode != "pose" and o.name == "frequency" for o in spec.objectives):
        per_sample += _PER_SAMPLE["frequency_cycle"]
    chunk = min(ev.chunk, pop)
    nsga = _PYMOO_FIXED + _PYMOO_PER_POP2 * pop * pop
    evaluation = chunk * (_PER_DESIGN + ev.samples * per_sample)
    parts = {"NSGA-II (population)": nsga, "evaluation chunk": evaluation}
    if nsga >= evaluation:
        field = "algorithm.population"
    else:
        field = "evaluation.samples" if ev.samples * per_sample > _PER_DESIGN else "evaluation.chunk"
    return ResourceEstimate(evaluations=pop * a.generations, memory_bytes=int(nsga + evaluation),
                            parts=parts, field=field)
