"""Throughput of the generic path (any robot as a description, `model.robot`) with its compiled
kernels (`model.kernels`): the 6×6 + indices (`robot_stiffness`), the natural frequencies
(`robot_frequencies`: the full spectrum, and the six lowest by the compiled pencil solver) of the
Delta, the SMG and the Orthoglide written as data.

    python benchmarks/bench_generic.py [--quick] [--n N]

One core (BLAS threads pinned to 1 before NumPy loads).  Shapes: one design at n poses along its
cycle; n designs at one pose each (the Delta: random lengths and bar diameters as in
bench_delta.py; the SMG and the Orthoglide: n copies of their preset).  Baselines measured in the
same run: the NumPy reference path (``SMG_KERNELS=numpy``) on the same batch, and a Python loop
over single design-poses.  Also: the generic Newton IK alone (µs per design-pose) and the kernels'
first-call compile time (a fresh process, an empty ``NUMBA_CACHE_DIR``) against the cached load.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import functools  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_delta import random_designs  # noqa: E402
from bench_stiffness import timed  # noqa: E402

from model.delta import delta_preset  # noqa: E402
from model.robot import compile_robot, inverse_kinematics, robot_frequencies, robot_stiffness  # noqa: E402
from model.robot.analysis import robot_cycle_poses  # noqa: E402
from model.robots import any_preset, as_description  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def tiled(obj, n: int, nd: int = 1):
    """A compiled robot of `nd` designs repeated to n designs: every per-design array (axis 0
    of length nd) repeated, recursively through its lists, dicts and dataclasses."""
    if isinstance(obj, np.ndarray):
        return np.repeat(obj, n // nd, axis=0) if obj.ndim and obj.shape[0] == nd else obj
    if isinstance(obj, dict):
        return {k: tiled(v, n, nd) for k, v in obj.items()}
    if isinstance(obj, list):
        return [tiled(v, n, nd) for v in obj]
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type) and type(obj).__module__.startswith("model.robot"):
        return dataclasses.replace(obj, **{f.name: tiled(getattr(obj, f.name), n, nd) for f in dataclasses.fields(obj)
                                           if f.name != "spec"})
    if type(obj).__name__ == "SectionProperties":
        return type(obj)(*(tiled(getattr(obj, f), n, nd) for f in ("ea", "gj", "ei_n", "ei_p", "mass_per_length")))
    return obj


def numpy_reference(fn):
    """fn() on the NumPy reference (SMG_KERNELS=numpy)."""
    old = os.environ.get("SMG_KERNELS")
    os.environ["SMG_KERNELS"] = "numpy"
    try:
        return fn()
    finally:
        if old is None:
            os.environ.pop("SMG_KERNELS")
        else:
            os.environ["SMG_KERNELS"] = old


COMPILE_PROBE = """
import time
t0 = time.perf_counter()
from model.robot import robot_frequencies, robot_stiffness
from model.robots import any_preset, as_description
for name in ("delta-reference", "reference", "orthoglide-reference"):
    d = as_description(any_preset(name))
    robot_stiffness(d)
    robot_frequencies(d)
print(time.perf_counter() - t0)
"""


def compile_times() -> tuple[float, float, float]:
    """Seconds for a fresh process to import and run the three robots once: kernels compiled
    (empty cache), loaded from that cache, and on the NumPy reference (the import's own cost)."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, SMG_KERNELS="numba", PYTHONPATH=str(ROOT))
        run = lambda e: float(subprocess.run([sys.executable, "-c", COMPILE_PROBE], env=e, cwd=ROOT,  # noqa: E731
                                             capture_output=True, text=True, check=True).stdout)
        first = run(env)
        cached = run(env)
        plain = run(dict(env, SMG_KERNELS="numpy"))
    return first, cached, plain


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="shorter timings (CI smoke run)")
    ap.add_argument("--n", type=int, default=10_000, help="batch size (default 10 000)")
    args = ap.parse_args()
    min_time = 0.1 if args.quick else 0.6
    n = args.n
    rng = np.random.default_rng(0)
    robots = {
        "Delta": as_description(delta_preset()),
        "SMG": as_description(any_preset("reference")),
        "Orthoglide": as_description(any_preset("orthoglide-reference")),
    }
    print(f"one core; batch {n}; rates in design-poses/s (best of 3 rounds); NumPy = SMG_KERNELS=numpy, same run")
    head = (f"{'robot':<11} {'analysis':<12} {'shape':<18} {'design-poses/s':>15} {'µs each':>8} {'× NumPy':>8} "
            f"{'× loop':>8}")
    print(head)
    print("-" * len(head))
    t0 = time.perf_counter()
    delta_many = compile_robot([as_description(d) for d in random_designs(n, rng)])
    print(f"(compiling {n} random Delta descriptions: {time.perf_counter() - t0:.1f} s, not timed)")
    for name, desc in robots.items():
        one = compile_robot(desc)
        many = delta_many if name == "Delta" else tiled(one, n)
        k = {"3T": 3, "3T1R": 4, "6": 6}[one.spec.platform.motion]
        cycle = robot_cycle_poses(one, n)  # (1, n, k)
        loop_poses = cycle[0, :: max(1, n // 32)][:32]
        loop = len(loop_poses) / timed(lambda o=one, lp=loop_poses: [robot_stiffness(o, p[None]) for p in lp],
                                       min_time)
        loop_f = len(loop_poses) / timed(lambda o=one, lp=loop_poses: [robot_frequencies(o, p[None]) for p in lp],
                                         min_time)
        shapes = {"1 × n poses": (one, cycle), "n designs × 1 pose": (many, many.reference_pose[:, None, :k])}
        six = functools.partial(robot_frequencies, n=6)  # the n lowest: the compiled pencil solver
        for analysis, fn, base in (("6×6+indices", robot_stiffness, loop), ("frequencies", robot_frequencies, loop_f),
                                   ("six lowest", six, loop_f)):
            for label, (robot, poses) in shapes.items():
                dt = timed(lambda f=fn, r=robot, p=poses: f(r, p), min_time)
                dt_np = numpy_reference(lambda f=fn, r=robot, p=poses: timed(lambda: f(r, p), min_time / 3, rounds=1))
                rate = n / dt
                print(f"{name:<11} {analysis:<12} {label:<18} {rate:15,.0f} {1e6 * dt / n:8.2f} "
                      f"{dt_np / dt:8.1f} {rate / base:8.1f}")
        for label, (robot, poses) in shapes.items():
            dt = timed(lambda r=robot, p=poses: inverse_kinematics(r, p), min_time)
            dt_np = numpy_reference(lambda r=robot, p=poses: timed(lambda: inverse_kinematics(r, p), min_time / 3,
                                                                   rounds=1))
            print(f"{name:<11} {'Newton IK':<12} {label:<18} {n / dt:15,.0f} {1e6 * dt / n:8.2f} {dt_np / dt:8.1f} "
                  f"{'-':>8}")
        print(f"{name:<11} baseline: Python loop over single design-poses {loop:,.0f}/s (6×6), {loop_f:,.0f}/s "
              f"(frequencies)")
    first, cached, plain = compile_times()
    print(f"\nkernels in a fresh process, the three robots once: {first:.1f} s compiling (empty NUMBA_CACHE_DIR), "
          f"{cached:.2f} s from the cache, {plain:.2f} s on the NumPy reference (imports included)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
