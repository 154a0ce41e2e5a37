"""Throughput of the SMG's 6×6 Cartesian stiffness plus indices.

    python benchmarks/bench_stiffness.py [--quick]

One core (BLAS threads pinned to 1 before NumPy loads).  Two batch shapes:
  * poses: one design at n poses along its test cycle;
  * designs: n designs (random thesis vectors) at their reference pose, one pose each,
    timed with and without building the batch from the vectors.
Each row is the compiled path (`model.kernels.smg`, the default) beside the NumPy reference
(``SMG_KERNELS=numpy``) at the same shape, measured in the same run (column "× NumPy").  Other
baselines of the same run: a Python loop over single design-poses on the NumPy reference, and
the FE route (an OpenSees frame model of the robot per design-pose, as the tests build it).
Last, the kernels' first-call compile time and their load time from numba's cache (fresh
processes with an empty, then the filled, NUMBA_CACHE_DIR).
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from contextlib import contextmanager  # noqa: E402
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


@contextmanager
def numpy_reference():
    """The NumPy reference path (``SMG_KERNELS=numpy``) inside the block."""
    old = os.environ.get("SMG_KERNELS")
    os.environ["SMG_KERNELS"] = "numpy"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("SMG_KERNELS", None)
        else:
            os.environ["SMG_KERNELS"] = old


def timed_both(fn, min_time, max_reps=1000):
    """(seconds per call compiled, seconds per call on the NumPy reference)."""
    fast = timed(fn, min_time, max_reps)
    with numpy_reference():
        ref = timed(fn, min_time, max_reps)
    return fast, ref


def startup_times(code: str) -> tuple[float, float]:
    """Wall seconds of `code`'s first kernel call (it prints them) in a fresh process with an
    empty NUMBA_CACHE_DIR (compilation) and again with the filled one (load from the cache)."""
    root = Path(__file__).resolve().parents[1]
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, SMG_KERNELS="numba", PYTHONPATH=str(root))
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600,
                               cwd=root)
            if r.returncode:
                raise RuntimeError(r.stderr[-2000:])
            out.append(float(r.stdout.split()[-1]))
    return out[0], out[1]


STARTUP_SMG = ("from model import DesignBatch, evaluate_stiffness, preset; import time\n"
               "b = DesignBatch.from_designs(preset()); t = time.perf_counter(); evaluate_stiffness(b)\n"
               "print(time.perf_counter() - t)")


class RateTable:
    """Prints rows of design-poses/s with ratios to a Python-loop and an FE baseline, and to the
    NumPy reference at the same shape when it was timed (`row`'s ref_dt)."""

    def __init__(self, loop_rate: float, fe_rate: float | None, shape_width: int = 28):
        self.loop_rate, self.fe_rate, self.w = loop_rate, fe_rate, shape_width
        head = (f"{'batch':>7} {'shape':<{self.w}} {'design-poses/s':>15} {'µs each':>9} {'NumPy ref /s':>13} "
                f"{'× NumPy':>8} {'× loop':>8} {'× FE':>8}")
        print(head)
        print("-" * len(head))

    def row(self, n: int, label: str, dt: float, ref_dt: float | None = None) -> None:
        rate = n / dt
        fe_ratio = f"{rate / self.fe_rate:8.0f}" if self.fe_rate else f"{'-':>8}"
        ref = f"{n / ref_dt:13,.0f} {ref_dt / dt:8.1f}" if ref_dt else f"{'-':>13} {'-':>8}"
        print(f"{n:7d} {label:<{self.w}} {rate:15,.0f} {1e6 * dt / n:9.2f} {ref} {rate / self.loop_rate:8.1f} "
              f"{fe_ratio}")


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

    # baseline 1: a Python loop over single design-poses, on the NumPy reference
    poses_loop = cycle_poses(one.reference_pose[0], 2.0, 64)
    with numpy_reference():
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
    print(f"baseline  python loop over single design-poses : {loop_rate:12,.0f} design-poses/s (NumPy reference)")
    if fe_rate:
        print(f"baseline  OpenSees frame model per design-pose : {fe_rate:12,.0f} design-poses/s "
              f"({1e3 / fe_rate:.2f} ms each)")
    print()
    row = RateTable(loop_rate, fe_rate).row

    many = 100_000
    for n in (1, 100, 10_000):
        poses = cycle_poses(one.reference_pose[0], 2.0, n) if n > 1 else one.reference_pose
        row(n, "1 design × n poses", *timed_both(lambda p=poses: evaluate_stiffness(one, p), min_time, many))
    row(1, "one design-pose, its reference", *timed_both(lambda: evaluate_stiffness(one), min_time, many))
    for n in (1, 100, 10_000):
        x = random_vectors(n, rng)
        batch = DesignBatch.from_thesis_vectors(x, base)
        row(n, "n designs × 1 pose", *timed_both(lambda b=batch: evaluate_stiffness(b), min_time, many))
        build_and_run = lambda v=x: evaluate_stiffness(DesignBatch.from_thesis_vectors(v, base))  # noqa: E731
        row(n, "n designs × 1 pose, +build", *timed_both(build_and_run, min_time, many))
    for n_designs, n_poses in ((100, 32), (313, 32)):
        batch = DesignBatch.from_thesis_vectors(random_vectors(n_designs, rng), base)
        row(n_designs * n_poses, f"{n_designs} designs × {n_poses} cycle", *timed_both(
            lambda b=batch, k=n_poses: evaluate_stiffness(b, cycle=k), min_time))
    first, cached = startup_times(STARTUP_SMG)
    print(f"\nkernels' first call (SMG 6×6 + indices): compile {first:.2f} s, from numba's cache {cached:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
