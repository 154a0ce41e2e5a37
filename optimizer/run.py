"""The optimisation run: a pymoo batch Problem, NSGA-II in an ask/tell loop, history,
checkpoints and the Pareto front.

No I/O here: a checkpoint is bytes (`OptimizationRun.state`, a data-only JSON document,
see optimizer.checkpoint), which the caller stores; `OptimizationRun.from_state` rebuilds
the algorithm from the checkpoint's spec and restores the population, counters and random
generator, so the resumed run continues exactly like the uninterrupted one.
Distributed evaluation: give a `dask.distributed.Client` (the caller's: a cluster
address is the operator's configuration, never a field of the spec); each population is
split into the same fixed chunks as locally and the chunks evaluated on the cluster.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem
from pymoo.core.repair import Repair
from pymoo.indicators.hv import HV
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from model import preset

from . import checkpoint
from .design_space import DesignSpace
from .evaluation import Context, Evaluation, constraint_labels, evaluate_chunk, reference_key
from .named_space import NamedDesignSpace, base_design_of
from .quantities import objective_column, quantity_label
from .robot_evaluation import RobotContext, constraint_names, evaluate_robot_chunk
from .spec import OBJECTIVES, RunSpec

__all__ = ["DesignProblem", "SMGProblem", "OptimizationRun", "RunResult", "hypervolume_reference",
           "check_runnable"]


class DesignProblem(Problem):
    """A pymoo Problem over a design space (the SMG's named spaces, or variables of any robot):
    one `_evaluate` call per population, the evaluator batched inside (in fixed chunks, locally
    or on a Dask client)."""

    def __init__(self, spec: RunSpec, client=None):
        self.spec = spec
        self.client = client
        if spec.by_variables:
            self.space = NamedDesignSpace(spec.design_space, base_design_of(spec))
            self.ctx = RobotContext.build(spec, self.space)
            self.chunk_function = evaluate_robot_chunk
            n_con = len(constraint_names(spec))
        else:
            base = preset() if spec.base_design == "reference" else spec.base_design
            self.space = DesignSpace(spec.design_space, base)
            self.ctx = Context.build(spec, self.space)
            self.chunk_function = evaluate_chunk
            n_con = len(constraint_labels(spec))
        super().__init__(n_var=self.space.n_var, n_obj=len(spec.objectives), n_ieq_constr=n_con,
                         xl=self.space.xl, xu=self.space.xu, vtype=float)

    def reference_value(self, o) -> float:
        """The base design's value of an objective (its normalisation)."""
        key = quantity_label(o) if self.spec.by_variables else reference_key(o)
        return abs(self.ctx.reference[key]) if self.spec.by_variables else self.ctx.reference[key]

    def __getstate__(self):
        state = dict(self.__dict__)
        state["client"] = None  # a cluster connection is not part of the run's state
        return state

    def evaluate_population(self, x) -> Evaluation:
        x = np.atleast_2d(np.asarray(x, dtype=float))
        size = self.spec.evaluation.chunk
        chunks = [x[i:i + size] for i in range(0, len(x), size)]
        if self.client is not None and len(chunks):
            futures = self.client.map(self.chunk_function, [self.ctx] * len(chunks), chunks, pure=False)
            parts = self.client.gather(futures)
        else:
            parts = [self.chunk_function(self.ctx, c) for c in chunks]
        return Evaluation.concat(parts)

    def _evaluate(self, x, out, *args, **kwargs):
        ev = self.evaluate_population(x)
        out["F"] = ev.F
        out["G"] = ev.G


#: the SMG's problem by its first name
SMGProblem = DesignProblem


def check_runnable(spec: RunSpec) -> None:
    """What only evaluating the base design tells, checked before a run is queued (ValueError
    naming the field): a base design that cannot be evaluated, an objective whose base value
    cannot normalise, a stress without a material's allowable."""
    if spec.by_variables:
        from .quantities import check_stress_allowables

        space = NamedDesignSpace(spec.design_space, base_design_of(spec))
        check_stress_allowables(spec, space.base)
        RobotContext.build(spec, space)
    else:
        Context.build(spec, DesignSpace(spec.design_space, preset() if spec.base_design == "reference"
                                        else spec.base_design))


def _front_indices(F: np.ndarray, G: np.ndarray) -> np.ndarray:
    """Indices of the feasible (every G ≤ 0) non-dominated rows of F, ordered by the objectives
    (the first, then the next…)."""
    feasible = np.flatnonzero(np.all(G <= 0, axis=1))
    if not len(feasible):
        return feasible
    nd = feasible[NonDominatedSorting().do(F[feasible], only_non_dominated_front=True)]
    return nd[np.lexsort(F[nd].T[::-1])]


class _Rounding(Repair):
    """Round the integer and choice variables (the documented mixed encoding)."""

    def __init__(self, space: DesignSpace):
        super().__init__()
        self.space = space

    def _do(self, problem, x, **kwargs):
        return self.space.repair(x)


def hypervolume_reference(spec: RunSpec) -> np.ndarray:
    """The hypervolume's reference point in the normalised objectives: 0 for maximised ones
    (no stiffness, frequency or workspace at all) and 2 for minimised ones (twice the base
    design's mass), unless the spec gives one."""
    if spec.hypervolume_reference is not None:
        return np.asarray(spec.hypervolume_reference, dtype=float)
    return np.array([0.0 if OBJECTIVES[o.name][1] > 0 else 2.0 for o in spec.objectives])


@dataclass
class RunResult:
    """The front (rows = designs): X, named parameters, natural objective values,
    constraint quantities, SII; and the per-generation history."""

    spec: RunSpec
    X: np.ndarray
    F: np.ndarray
    parameters: list[dict]
    values: dict
    extra: dict
    history: list[dict]
    hypervolume_reference: np.ndarray
    #: each front member's complete design data, as `smg stiffness` reads it
    designs: list[dict] | None = None

    def rows(self) -> list[dict]:
        """One dict per front member: parameters, objectives, constraint values (and for the SMG's
        spaces l2, l3 and sii)."""
        out = []
        for i, p in enumerate(self.parameters):
            r = {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in p.items()}
            if "l2" in self.extra:
                r["l2"], r["l3"] = float(self.extra["l2"][i]), float(self.extra["l3"][i])
            r.update({k: float(v[i]) for k, v in self.values.items()})
            r.update({k: float(v[i]) for k, v in self.extra.items() if k not in ("l2", "l3")})
            if self.designs is not None:
                r["design"] = self.designs[i]
            out.append(r)
        return out

    def units(self) -> dict[str, str]:
        """The unit of each objective and constraint column (a design space by variables)."""
        from .quantities import quantity_label

        out = {}
        for o in list(self.spec.objectives) + list(self.spec.constraints.limits):
            out[quantity_label(o)] = OBJECTIVES[o.name][0]
        out.update({"cycle_ok_fraction": "1", "required_missed": "1"})
        return out


@dataclass
class OptimizationRun:
    """NSGA-II over the spec's design space in an ask/tell loop."""

    spec: RunSpec
    client: object = None
    history: list[dict] = field(default_factory=list)

    def __post_init__(self):
        self.problem = DesignProblem(self.spec, self.client)
        a = self.spec.algorithm
        self.algorithm = NSGA2(
            pop_size=a.population,
            sampling=FloatRandomSampling(),
            crossover=SBX(prob=a.crossover_prob, eta=a.crossover_eta),
            mutation=PM(prob=1.0, prob_var=a.mutation_prob, eta=a.mutation_eta),
            repair=_Rounding(self.problem.space),
            eliminate_duplicates=True,
        )
        self.algorithm.setup(self.problem, termination=("n_gen", a.generations), seed=a.seed, verbose=False)
        self._hv = HV(ref_point=hypervolume_reference(self.spec))
        self.elapsed = 0.0

    # -- the loop -------------------------------------------------------------------------
    @property
    def generation(self) -> int:
        return len(self.history)

    @property
    def done(self) -> bool:
        return not self.algorithm.has_next()

    def step(self) -> dict:
        """One generation: ask, evaluate (the whole population in one call), tell, record.  Where
        pymoo's mating finds no design that is not already in the population (a discrete space
        exhausted), it asks for none and ends the run (as its own `Algorithm.next`): the
        population is told as it is and this is the last generation."""
        t0 = time.perf_counter()
        pop = self.algorithm.ask()
        if pop is not None:
            self.algorithm.evaluator.eval(self.problem, pop)
        self.algorithm.tell(infills=pop)
        self.elapsed += time.perf_counter() - t0
        rec = self._record()
        self.history.append(rec)
        return rec

    def run(self, on_generation=None, on_checkpoint=None) -> RunResult:
        """Run to the end; `on_generation(record)` after each generation and
        `on_checkpoint(state_bytes)` every `checkpoint_every` generations."""
        while not self.done:
            rec = self.step()
            if on_generation is not None:
                on_generation(rec)
            if on_checkpoint is not None and self.generation % self.spec.checkpoint_every == 0:
                on_checkpoint(self.state())
        return self.result()

    def _front(self):
        """The feasible non-dominated designs of the population (X, F), by the first objective."""
        X, F, G = self.algorithm.pop.get("X", "F", "G")
        idx = _front_indices(F, G)
        return X[idx], F[idx]

    def _record(self) -> dict:
        pop = self.algorithm.pop  # the individuals' own F and G (pymoo's `Population.get` costs 3× more)
        F = np.array([ind.F for ind in pop], dtype=float).reshape(len(pop), self.problem.n_obj)
        G = np.array([ind.G for ind in pop], dtype=float).reshape(len(pop), self.problem.n_ieq_constr)
        F = F[_front_indices(F, G)]
        hv = float(self._hv(F)) if len(F) else 0.0
        best = {}
        for j, o in enumerate(self.spec.objectives):
            if len(F):
                ref = self.problem.reference_value(o)
                best[objective_column(self.spec, o)] = float(-OBJECTIVES[o.name][1] * F[:, j].min() * ref)
            else:
                best[objective_column(self.spec, o)] = None
        return {"generation": self.algorithm.n_gen - 1 if self.algorithm.n_gen else 0,
                "evaluations": int(self.algorithm.evaluator.n_eval), "hypervolume": hv,
                "non_dominated": int(len(F)), "feasible": int(np.sum(np.all(G <= 0, axis=1))),
                "best": best, "elapsed_s": self.elapsed}

    # -- checkpoints ---------------------------------------------------------------------
    def state(self) -> bytes:
        """The run's complete state as a data-only checkpoint (optimizer.checkpoint): spec,
        population, generation counters, random generator state, history, elapsed time."""
        return checkpoint.encode(self)

    @classmethod
    def from_state(cls, data: bytes, client=None) -> OptimizationRun:
        """Resume a run from :meth:`state` (the continuation equals the uninterrupted run):
        the algorithm is rebuilt from the checkpoint's spec as for a new run, then its state
        restored.  Raises `CheckpointError` (a ValueError) for anything but a valid checkpoint."""
        ckpt = checkpoint.decode(data)
        run = cls(ckpt.spec, client)
        ckpt.restore(run.algorithm)
        run.history = ckpt.history
        run.elapsed = ckpt.elapsed
        return run

    # -- results -------------------------------------------------------------------------
    def result(self) -> RunResult:
        """The current front, re-evaluated for its named values."""
        X, F = self._front()
        ev = self.problem.evaluate_population(X) if len(X) else None
        params = self.problem.space.describe(X) if len(X) else []
        extra = dict(ev.extra) if ev is not None else {}
        designs = None
        if self.spec.by_variables:
            space = self.problem.space
            designs = [space.data_of(row) for row in space.repair(X)] if len(X) else []
        elif len(X):
            from model import DesignBatch

            batch = DesignBatch.from_thesis_vectors(X[:, :5], self.problem.space.base)
            extra["l2"], extra["l3"] = batch.geometry.l2, batch.geometry.l3
            designs = self.problem.space.design_data(X)
        if designs:
            for i, d in enumerate(designs):
                if d is not None and "name" in d:
                    d["name"] = f"{self.spec.name}-front-{i + 1}"
        return RunResult(self.spec, X, F, params, ev.values if ev is not None else {}, extra, list(self.history),
                         hypervolume_reference(self.spec), designs)
