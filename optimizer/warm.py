"""The compiled kernels at the shapes runs use: after :func:`model.kernels.warm.warm_up`'s tiny
cases, a population of four designs of every run preset's space evaluated once, so that a worker's
first run pays no compilation (a preset's space reaches kernels, and array layouts of them, that one
design does not: the Orthoglide study's population compiled for ~50 s after the tiny cases alone).

    python -m optimizer.warm   # compile (or load from numba's cache) once, e.g. after an install
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["warm_up_runs"]


def warm_up_runs() -> float:
    """Warm every kernel (the model's tiny cases, then each run preset's population of four);
    returns the seconds it took (about a second from the cache, minutes when compiling)."""
    from model.kernels.warm import warm_up

    from .run import DesignProblem
    from .spec import PRESETS, resolve_spec

    t0 = time.perf_counter()
    warm_up()
    for name in sorted(PRESETS):
        problem = DesignProblem(resolve_spec({"preset": name, "algorithm": {"population": 4, "generations": 1}}))
        x = np.random.default_rng(0).uniform(problem.xl, problem.xu, (4, problem.n_var))
        problem.evaluate_population(problem.space.repair(x))
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"kernels ready in {warm_up_runs():.1f} s")
