"""What a run will cost before it runs: evaluations and the peak memory of the process
that executes it, from the spec alone.

The memory model has two terms, each calibrated by measuring the peak of traced
allocations (tracemalloc) of real generations and real chunk evaluations on this code,
with a margin (the test `tests/test_run_resources.py` measures them again and checks that
the estimate bounds the measurement without exceeding it fourfold):

* NSGA-II itself (pymoo): its duplicate elimination builds offspring × offspring and
  offspring × population distance matrices and its survival sorts 2 × population
  individuals: about 18 bytes × population², taken as 24 bytes × population² + 8 MB;
* one evaluation chunk (`evaluation.chunk` designs, or the population if smaller), evaluated in
  one compiled pass (`model.smg.population`) that keeps no per-pose matrices: per design a few kB
  (decoding, the reference pose, the workspace), taken as 20 kB — with constructions 60–210 kB
  (their members and laminates built at decoding), taken as 100 kB + 150 kB × the construction's
  size (members / 16 + plies / 64) —, plus per design and cycle sample the cycle's poses and
  results, taken as 200 B for cycle stiffness objectives, 1 kB for cycle frequency objectives and
  100 B when only the cycle's reachability is needed.  On the NumPy reference path
  (``SMG_KERNELS=numpy``, read where the estimate is made) the per-pose matrices are kept: per
  design 100 kB, per sample 11 kB for cycle stiffness (taken 16 kB), 23 kB for cycle frequencies
  (taken 32 kB) and 0.4 kB for the reachability (taken 1 kB);
* the history and the checkpoints: about 2 kB per generation in memory, and a checkpoint of
  about 400 B per generation (its history) and 1 kB per individual, encoded with copies
  (taken 4 ×).

Time, measured on these 2-core machines under load (so on the safe side): per design and
generation about 0.3 ms (the thesis space: decoding, the reference pose, the workspace),
1.5–3.5 ms with constructions (more for more members and plies), plus per cycle sample
50 µs for cycle stiffness objectives, 120 µs for cycle frequencies and 2 µs for the
reachability alone; NSGA-II's own work about 3·10⁻⁸ s × population² per generation.  The
bytes the checkpoints write over a run grow with the square of the generations (each holds
the history so far).

A design space by variables (any robot) is costed from its base robot: per design a decoding
(5 ms per 20 kB of design data), and per instant evaluated 6 µs on a family's fast path or
30 µs + 6 µs × (members + bodies) on the generic path (measured 3 µs and 31 µs for the Delta),
weighted per quantity (frequencies 3, stresses 6 (0.3 for the Delta's closed form), torques and
powers 3, the condition number 9: three inverse dynamics), with 2 kB + 0.5 kB × (members +
bodies) per instant; a required workspace 1.2 µs × limbs per point (1 µs for the Delta) and 600 B per point.
"""

from __future__ import annotations

from dataclasses import dataclass

from model.kernels import kernels_enabled

from .spec import RunSpec

__all__ = ["ResourceEstimate", "estimate_resources"]

MB = 1024 * 1024
_PYMOO_FIXED, _PYMOO_PER_POP2 = 8 * MB, 24
_PER_DESIGN = 20_000
_PER_SAMPLE = {"kappa_cycle": 200, "frequency_cycle": 1_000, "reachability": 100}  # (compiled kernels)
_PER_DESIGN_NUMPY = 100_000
_PER_SAMPLE_NUMPY = {"kappa_cycle": 16_000, "frequency_cycle": 32_000, "reachability": 1_000}
_HISTORY_PER_GENERATION, _CHECKPOINT_PER_GENERATION, _CHECKPOINT_PER_INDIVIDUAL = 2_000, 400, 1_000
_SECONDS_PER_DESIGN = 3e-4
_SECONDS_PER_SAMPLE = {"kappa_cycle": 5e-5, "frequency_cycle": 1.2e-4, "reachability": 2e-6}
_NSGA_SECONDS_PER_POP2, _GENERATION_FIXED_SECONDS = 3e-8, 5e-3


@dataclass(frozen=True)
class ResourceEstimate:
    """evaluations: population × generations (the designs the run evaluates); memory_bytes:
    the peak working memory above the interpreter's own; parts: bytes per cause; field: the
    spec field that dominates the memory (what to lower); generation_seconds, seconds: one
    generation's and the whole run's time on one core, time_field what dominates it;
    checkpoint_bytes_written: what the run's checkpoints write in all."""

    evaluations: int
    memory_bytes: int
    parts: dict
    field: str
    generation_seconds: float = 0.0
    seconds: float = 0.0
    time_field: str = "algorithm.population"
    checkpoint_bytes_written: float = 0.0

    def describe(self) -> str:
        parts = ", ".join(f"{k} {v / MB:,.0f} MB" for k, v in self.parts.items())
        return f"about {self.memory_bytes / MB:,.0f} MB of worker memory ({parts})"


def _variables_costs(spec: RunSpec) -> tuple[float, float, str]:
    """Per design of a space by variables: (seconds, bytes, the field that dominates), from the
    base robot's size (members m, bodies b), the family (its fast path or the generic one), each
    wanted quantity's instants and a required workspace's points (see the module doc)."""
    import json

    from model.delta.design import DeltaDesign
    from model.robots import as_description
    from model.smg.design import SMGDesign

    from .named_space import base_design_of
    from .quantities import required_points

    base = base_design_of(spec)
    size = len(json.dumps(base.to_interchange()))
    desc = as_description(base)
    m = sum(1 if not hasattr(j, "members") else len(j.members)
            for j in desc.joints if j.kind in ("member", "Pi", "SPi"))
    b = len(desc.bodies)
    family = isinstance(base, (DeltaDesign, SMGDesign))
    unit = 6e-6 if family else 3e-5 + 6e-6 * (m + b)  # s per design-instant of the 6×6 (measured ~3 and 31 µs)
    unit_bytes = 2_000 + 500 * (m + b)
    n = spec.evaluation.samples
    wanted = list(spec.objectives) + list(spec.constraints.limits)
    instants = 1.0 + (n if spec.constraints.cycle_reachable or any(o.mode != "pose" for o in wanted) else 0)
    weights = {"frequency": 3.0, "stress": 0.3 if isinstance(base, DeltaDesign) else 6.0, "peak_torque": 3.0,
               "peak_power": 3.0, "condition_number": 9.0}
    work = instants
    for o in wanted:
        w = weights.get(o.name, 1.0)
        work += w * (n if o.mode != "pose" or o.name in ("stress", "peak_torque", "peak_power") else 1)
        if o.name == "workspace":
            work += 8_000 * 0.3  # a grid of inverse kinematics (20³ points, each ~0.3 of a 6×6)
    points = len(required_points(spec.constraints.required_workspace)) if spec.constraints.required_workspace else 0
    seconds = 5e-3 * max(1.0, size / 20_000) + unit * work + points * (1e-6 if family else 1.2e-5 * max(1, m // 3))
    nbytes = unit_bytes * work + 600 * points + 4 * size
    return seconds, nbytes, ("constraints.required_workspace.points" if points * 600 > unit_bytes * work
                             else "evaluation.samples")


def _construction_size(spec: RunSpec) -> float:
    """How large the constructions of a mixed space can be: members / 16 + plies / 64, the larger
    of the two Π-joints."""
    c = spec.design_space
    return max(c.proximal.members[1] / 16 + c.proximal.plies[1] / 64, c.distal.members[1] / 16
               + c.distal.plies[1] / 64)


def estimate_resources(spec: RunSpec) -> ResourceEstimate:
    """Evaluations and peak memory of running `spec` (see the module doc for the model)."""
    if spec.by_variables:
        return _estimate_by_variables(spec)
    a, ev = spec.algorithm, spec.evaluation
    pop = a.population
    per_sample = seconds_per_sample = 0.0
    kinds = []
    if any(o.mode != "pose" and o.name.startswith("kappa") for o in spec.objectives):
        kinds.append("kappa_cycle")
    elif spec.constraints.cycle_reachable:
        kinds.append("reachability")
    if any(o.mode != "pose" and o.name == "frequency" for o in spec.objectives):
        kinds.append("frequency_cycle")
    compiled = kernels_enabled()
    for k in kinds:
        per_sample += (_PER_SAMPLE if compiled else _PER_SAMPLE_NUMPY)[k]
        seconds_per_sample += _SECONDS_PER_SAMPLE[k]
    chunk = min(ev.chunk, pop)
    gens = a.generations
    nsga = _PYMOO_FIXED + _PYMOO_PER_POP2 * pop * pop
    design_bytes = _PER_DESIGN if compiled else _PER_DESIGN_NUMPY
    if spec.design_space.kind == "thesis+constructions":
        design_bytes = max(design_bytes, 100_000 + 150_000 * _construction_size(spec))
    evaluation = chunk * (design_bytes + ev.samples * per_sample)
    checkpoint = gens * _CHECKPOINT_PER_GENERATION + pop * _CHECKPOINT_PER_INDIVIDUAL
    history = gens * _HISTORY_PER_GENERATION + 4 * checkpoint
    parts = {"NSGA-II (population)": nsga, "evaluation chunk": evaluation, "history and checkpoint": history}
    biggest = max(parts, key=parts.get)
    if biggest == "NSGA-II (population)":
        field = "algorithm.population"
    elif biggest == "history and checkpoint":
        field = "algorithm.generations"
    else:
        field = "evaluation.samples" if ev.samples * per_sample > design_bytes else "evaluation.chunk"
    per_design = _SECONDS_PER_DESIGN
    if spec.design_space.kind == "thesis+constructions":
        per_design = 1.5e-3 + 2e-3 * _construction_size(spec)
    design_part = pop * per_design
    sample_part = pop * ev.samples * seconds_per_sample
    generation = design_part + sample_part + _NSGA_SECONDS_PER_POP2 * pop * pop + _GENERATION_FIXED_SECONDS
    time_field = "evaluation.samples" if sample_part > design_part else "algorithm.population"
    every = max(spec.checkpoint_every, 1)
    written = sum(_CHECKPOINT_PER_GENERATION * g + pop * _CHECKPOINT_PER_INDIVIDUAL
                  for g in range(every, gens + every, every)) if gens // every < 200_000 else \
        _CHECKPOINT_PER_GENERATION * gens * gens / (2 * every)
    return ResourceEstimate(evaluations=pop * gens, memory_bytes=int(nsga + evaluation + history),
                            parts=parts, field=field, generation_seconds=generation,
                            seconds=generation * (gens + 1), time_field=time_field,
                            checkpoint_bytes_written=float(written))


def _estimate_by_variables(spec: RunSpec) -> ResourceEstimate:
    a, ev = spec.algorithm, spec.evaluation
    pop, gens = a.population, a.generations
    per_design, per_bytes, field = _variables_costs(spec)
    chunk = min(ev.chunk, pop)
    nsga = _PYMOO_FIXED + _PYMOO_PER_POP2 * pop * pop
    evaluation = chunk * (_PER_DESIGN + per_bytes)
    checkpoint = gens * _CHECKPOINT_PER_GENERATION + pop * _CHECKPOINT_PER_INDIVIDUAL
    history = gens * _HISTORY_PER_GENERATION + 4 * checkpoint
    parts = {"NSGA-II (population)": nsga, "evaluation chunk": evaluation, "history and checkpoint": history}
    biggest = max(parts, key=parts.get)
    mem_field = {"NSGA-II (population)": "algorithm.population", "history and checkpoint": "algorithm.generations",
                 "evaluation chunk": field}[biggest]
    generation = pop * per_design + _NSGA_SECONDS_PER_POP2 * pop * pop + _GENERATION_FIXED_SECONDS
    every = max(spec.checkpoint_every, 1)
    written = sum(_CHECKPOINT_PER_GENERATION * g + pop * _CHECKPOINT_PER_INDIVIDUAL
                  for g in range(every, gens + every, every)) if gens // every < 200_000 else \
        _CHECKPOINT_PER_GENERATION * gens * gens / (2 * every)
    return ResourceEstimate(evaluations=pop * gens, memory_bytes=int(nsga + evaluation + history), parts=parts,
                            field=mem_field, generation_seconds=generation, seconds=generation * (gens + 1),
                            time_field=field if field != "evaluation.samples" else "algorithm.population",
                            checkpoint_bytes_written=float(written))
