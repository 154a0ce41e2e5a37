"""Throughput of the 6×6 Cartesian stiffness plus indices (issue 2's benchmark).

    python benchmarks/bench_stiffness.py [--quick]

One core (BLAS threads pinned to 1 before NumPy loads).  Two batch shapes:
  * poses: one design at n poses along its test cycle (the Π-joints interpolated exactly);
  * designs: n designs (random thesis vectors) at their reference pose, one pose each,
    timed with and without building the batch from the vectors.
Baselines measured in the same run: a Python loop over single design-poses, and the FE
route (an OpenSees frame model of the robot per design-pose, as the tests build it).
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from model import DesignBatch, cycle_poses, evaluate_stiffness, preset  # noqa: E402


def timed(fn, min_time=0.5, max_reps=1000, rounds=3):
    """Seconds per call: the best of `rounds` rounds, each repeating for ≥ min_time/rounds
    (the best round, because these VMs share their host: noise only ever adds time)."""
    fn()
    best = float("inf")
    for _ in range(rounds):
        reps, t0 = 0, time.perf_counter()
        while True:
            fn()
            reps += 1
            dt = time.perf_counter() - t0
            if dt >= min_time / rounds or reps >= max_reps:
                break
        best = min(best, dt / reps)
    return best


class RateTable:
    """Prints rows of design-poses/s with ratios to a Python-loop and an FE baseline."""

    def __init__(self, loop_rate: float, fe_rate: float | None, shape_width: int = 28):
        self.loop_rate, self.fe_rate, self.w = loop_rate, fe_rate, shape_width
        head = f"{'batch':>7} {'shape':<{self.w}} {'design-poses/s':>15} {'µs each':>9} {'× loop':>8} {'× FE':>8}"
        print(head)
        print("-" * len(head))

    def row(self, n: int, label: str, dt: float) -> None:
        rate = n / dt
        fe_ratio = f"{rate / self.fe_rate:8.0f}" if self.fe_rate else f"{'-':>8}"
        print(f"{n:7d} {label:<{self.w}} {rate:15,.0f} {1e6 * dt / n:9.2f} {rate / self.loop_rate:8.1f} {fe_ratio}")


def random_vectors(n, rng):
    return np.column_stack(
        [rng.uniform(0.5, 0.7, n), np.radians(rng.uniform(90, 120, n)), np.radians(rng.uniform(20, 70, n)),
         rng.uniform(0.01, 0.1, n), rng.uniform(0.01, 0.05, n)]
    )


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="shorter timings (CI smoke run)")
    args = ap.parse_args()
    min_time = 0.1 if args.quick else 0.5
    rng = np.random.default_rng(0)
    base = preset()
    one = DesignBatch.from_designs(base)

    # baseline 1: a Python loop over single design-poses
    poses_loop = cycle_poses(one.reference_pose[0], 2.0, 64)
    loop_t = timed(lambda: [evaluate_stiffness(one, p[None]) for p in poses_loop], min_time) / len(poses_loop)

    # baseline 2: the FE route (OpenSees frame model per design-pose)
    fe_rate = None
    try:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from fe_models import smg_frame

        res = evaluate_stiffness(one, poses_loop[:8])
        data = base.to_interchange()

        def fe():
            for i in range(8):
                fr, mp = smg_frame(data, poses_loop[i], res.theta[0, i], one.alpha[0])
                fr.stiffness_at(mp)

        fe_rate = 8 / timed(fe, min_time, 50)
    except ImportError as e:  # openseespy is a test dependency
        print(f"(FE baseline skipped: {e})")

    loop_rate = 1 / loop_t
    print(f"baseline  python loop over single design-poses : {loop_rate:12,.0f} design-poses/s")
    if fe_rate:
        print(f"baseline  OpenSees frame model per design-pose : {fe_rate:12,.0f} design-poses/s "
              f"({1e3 / fe_rate:.2f} ms each)")
    print()
    row = RateTable(loop_rate, fe_rate).row

    for n in (1, 100, 10_000):
        poses = cycle_poses(one.reference_pose[0], 2.0, n) if n > 1 else one.reference_pose
        row(n, "1 design × n poses", timed(lambda p=poses: evaluate_stiffness(one, p), min_time))
    for n in (1, 100, 10_000):
        x = random_vectors(n, rng)
        batch = DesignBatch.from_thesis_vectors(x, base)
        row(n, "n designs × 1 pose", timed(lambda b=batch: evaluate_stiffness(b), min_time))
        build_and_run = lambda v=x: evaluate_stiffness(DesignBatch.from_thesis_vectors(v, base))  # noqa: E731
        row(n, "n designs × 1 pose, +build", timed(build_and_run, min_time))
    for n_designs, n_poses in ((100, 32), (313, 32)):
        batch = DesignBatch.from_thesis_vectors(random_vectors(n_designs, rng), base)
        row(n_designs * n_poses, f"{n_designs} designs × {n_poses} cycle", timed(
            lambda b=batch, k=n_poses: evaluate_stiffness(b, cycle=k), min_time))
    return 0


if __name__ == "__main__":
    sys.exit(main())
