"""Optimiser overhead and speed.

    python benchmarks/bench_optimizer.py [--generations G]

One core.  The thesis's run (population 100, SBX 0.8, mutation 0.05) against pymoo's
NSGA-II on ZDT1 with the same population, operators and generations, in this process
(goal: ratio ≤ 1.5), and against pymoo alone on the thesis's own problem: the same run replayed
with each generation's objectives and constraints as recorded (no evaluation, the same
designs, the same survivors), which is what pymoo costs on this problem whatever the evaluator;
a cycle-mode run (κ_t, κ_r worst case over 32 cycle samples,
population 100, 200 generations; goal ≤ 5 s); one population's evaluation for the SMG's thesis
space and the design spaces by variables (the Delta, the Orthoglide-type robot) against ZDT1's
generation; and the Delta study's whole run (goal ≤ 60 s).
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from pymoo.algorithms.moo.nsga2 import NSGA2  # noqa: E402
from pymoo.core.problem import Problem  # noqa: E402
from pymoo.operators.crossover.sbx import SBX  # noqa: E402
from pymoo.operators.mutation.pm import PM  # noqa: E402
from pymoo.optimize import minimize  # noqa: E402
from pymoo.problems import get_problem  # noqa: E402

from optimizer import OptimizationRun, resolve_spec  # noqa: E402


class SameShape(Problem):
    """A closed-form problem shaped like the thesis's (5 variables, 2 objectives, 3 inequality
    constraints, some active): what pymoo's NSGA-II costs on such a problem when evaluating costs
    nothing."""

    def __init__(self):
        super().__init__(n_var=5, n_obj=2, n_ieq_constr=3, xl=np.zeros(5), xu=np.ones(5))

    def _evaluate(self, x, out, *args, **kwargs):
        g = 1 + 9 * x[:, 1:].mean(axis=1)
        out["F"] = np.column_stack([x[:, 0], g * (1 - np.sqrt(x[:, 0] / g))])
        out["G"] = np.column_stack([0.2 - x[:, 1], x[:, 2] - 0.9, 0.1 - x[:, 0] * x[:, 3]])


class Replayed(Problem):
    """The thesis run's problem with each population's F and G as recorded from a first run (the
    run is deterministic: the same seed asks for the same designs, which is checked)."""

    def __init__(self, like: Problem, record: list):
        super().__init__(n_var=like.n_var, n_obj=like.n_obj, n_ieq_constr=like.n_ieq_constr, xl=like.xl, xu=like.xu,
                         vtype=float)
        self.record = record
        self.i = 0

    def _evaluate(self, x, out, *args, **kwargs):
        X, F, G = self.record[self.i]
        self.i += 1
        if not np.array_equal(X, x):
            raise RuntimeError("the replayed run asked for other designs than the recorded one")
        out["F"], out["G"] = F, G


def replay_thesis(g: int) -> float:
    """Seconds pymoo alone takes for the thesis run of g generations (see `Replayed`)."""
    spec = resolve_spec({"preset": "thesis", "algorithm": {"generations": g}})
    run = OptimizationRun(spec)
    record, evaluate = [], run.problem._evaluate

    def recording(x, out, *args, **kwargs):
        evaluate(x, out)
        record.append((x.copy(), out["F"].copy(), out["G"].copy()))

    run.problem._evaluate = recording
    run.run()
    again = OptimizationRun(spec)
    problem, algorithm = Replayed(again.problem, record), again.algorithm
    t0 = time.perf_counter()
    while algorithm.has_next():
        pop = algorithm.ask()
        algorithm.evaluator.eval(problem, pop)
        algorithm.tell(infills=pop)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--generations", type=int, default=1000, help="thesis-run generations (default 1000)")
    ap.add_argument("--cycle-generations", type=int, default=200)
    args = ap.parse_args()
    g = args.generations
    t0 = time.perf_counter()
    algo = NSGA2(pop_size=100, crossover=SBX(prob=0.8, eta=15), mutation=PM(prob=1.0, prob_var=0.05, eta=20),
                 eliminate_duplicates=True)
    minimize(get_problem("zdt1"), algo, ("n_gen", g), seed=1, verbose=False)
    zdt = time.perf_counter() - t0
    t0 = time.perf_counter()
    spec = resolve_spec({"preset": "thesis", "algorithm": {"generations": g}})
    res = OptimizationRun(spec).run()
    ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    algo = NSGA2(pop_size=100, crossover=SBX(prob=0.8, eta=15), mutation=PM(prob=1.0, prob_var=0.05, eta=20),
                 eliminate_duplicates=True)
    minimize(SameShape(), algo, ("n_gen", g), seed=1, verbose=False)
    shape = time.perf_counter() - t0
    replayed = replay_thesis(g)
    print(f"pymoo NSGA-II on ZDT1, population 100, {g} generations : {zdt:7.2f} s")
    print(f"pymoo NSGA-II on a closed-form problem of the thesis's shape (5 variables, 2 objectives, "
          f"3 constraints): {shape:7.2f} s   ({shape / zdt:.2f} × ZDT1: pymoo's own cost of constraints)")
    print(f"pymoo alone on the thesis run (its recorded values replayed, no evaluation): {replayed:7.2f} s   "
          f"({replayed / zdt:.2f} × ZDT1)")
    print(f"thesis run (population 100, {g} generations)          : {ours:7.2f} s   ratio {ours / zdt:.2f} "
          f"(goal ≤ 1.5); {ours / shape:.2f} × the same-shape problem; ours {1e3 * (ours - replayed) / g:.2f} ms "
          f"per generation beyond pymoo's (our evaluation, record and set-up); front {len(res.rows())} designs")
    t0 = time.perf_counter()
    spec = resolve_spec({"preset": "thesis-cycle", "algorithm": {"generations": args.cycle_generations}})
    OptimizationRun(spec).run()
    cyc = time.perf_counter() - t0
    print(f"cycle-mode run (32 samples, population 100, {args.cycle_generations} generations): {cyc:7.2f} s "
          f"(goal ≤ 5 s)")
    print()
    print("one population's evaluation (100 designs; median of 5, after one warm-up), and per generation "
          "against ZDT1's whole generation")
    per_zdt = zdt / g
    for preset in ("thesis", "thesis-cycle", "delta", "orthoglide"):
        spec = resolve_spec({"preset": preset, "algorithm": {"population": 100, "generations": 1}})
        problem = OptimizationRun(spec).problem
        x = np.random.default_rng(1).uniform(problem.xl, problem.xu, (100, problem.n_var))
        x = problem.space.repair(x)
        problem.evaluate_population(x)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            problem.evaluate_population(x)
            times.append(time.perf_counter() - t0)
        ev = float(np.median(times))
        print(f"  {preset:13s} {1e3 * ev:8.1f} ms   {ev / per_zdt:6.1f} × ZDT1's generation ({1e3 * per_zdt:.1f} ms)")
    t0 = time.perf_counter()
    spec = resolve_spec({"preset": "delta"})
    OptimizationRun(spec).run()
    print(f"the Delta study (population 100, 200 generations): {time.perf_counter() - t0:7.2f} s (goal ≤ 60 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
