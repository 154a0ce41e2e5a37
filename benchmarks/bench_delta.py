"""Throughput of the Delta's 6×6 + indices (the family's compiled fast path,
`model.kernels.delta`) and of its natural frequencies (the structure layer), beside the NumPy
reference (``SMG_KERNELS=numpy``) at the same shapes and the generic path.

    python benchmarks/bench_delta.py [--quick]

One core (BLAS threads pinned to 1 before NumPy loads).  Shapes: one design at n poses
along its cycle; n designs (random lengths and bar diameters) at one pose each.
Baselines measured in the same run: the NumPy reference per row ("× NumPy"), a Python loop over
single design-poses on the NumPy reference, and the independent OpenSees model of
tests/reference (one static model per design-pose); last, the kernels' compile and cached-load
times.  The six lowest frequencies (``delta_frequencies(..., n=6)``: the compiled
`model.kernels.modal.delta_modal_batch`) have their rows beside the NumPy reference's (its full
spectrum, the first six); ``--six`` prints those rows alone.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import copy  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_stiffness import RateTable, numpy_reference, startup_times, timed, timed_both  # noqa: E402

from model.delta import DeltaDesign, delta_frequencies, delta_preset, delta_stiffness  # noqa: E402
from model.delta.analysis import as_delta_batch, delta_cycle_poses  # noqa: E402
from model.robot import compile_robot, inverse_kinematics, robot_stiffness  # noqa: E402
from model.robots import as_description  # noqa: E402


def random_designs(n: int, rng) -> list[DeltaDesign]:
    base = delta_preset().to_interchange()
    out = []
    for _ in range(n):
        d = copy.deepcopy(base)
        d["geometry"]["upper_arm"] = float(rng.uniform(0.3, 0.4))
        d["geometry"]["forearm"] = float(rng.uniform(0.75, 0.9))
        d["forearm"]["section"]["diameter"] = float(rng.uniform(0.014, 0.026))
        out.append(DeltaDesign.model_validate(d))
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="shorter timings (CI smoke run)")
    ap.add_argument("--six", action="store_true", help="only the six-lowest frequency rows")
    args = ap.parse_args()
    min_time = 0.1 if args.quick else 0.5
    rng = np.random.default_rng(0)
    design = delta_preset()
    one = as_delta_batch(design)
    ref = np.array(design.reference_pose.as_tuple())
    if args.six:
        print("(--six: no loop or FE baseline measured; the × loop column is the rate itself)")
        six_rows(RateTable(1.0, None, 36).row, one, ref, rng, min_time)
        return 0
    loop_poses = delta_cycle_poses(ref, 32)
    with numpy_reference():
        loop_rate = len(loop_poses) / timed(lambda: [delta_stiffness(one, p[None]) for p in loop_poses], min_time)
    fe_rate = None
    try:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from reference import delta_opensees as fe

        data = design.to_interchange()
        fe_rate = 8 / timed(lambda: [fe.cartesian_stiffness(data, p) for p in loop_poses[:8]], min_time, 20)
    except ImportError as e:  # openseespy is a test dependency
        print(f"(FE baseline skipped: {e})")
    print(f"baseline  python loop over single design-poses : {loop_rate:12,.0f} design-poses/s (NumPy reference)")
    if fe_rate:
        print(f"baseline  OpenSees model per design-pose       : {fe_rate:12,.0f} design-poses/s "
              f"({1e3 / fe_rate:.2f} ms each)")
    print()
    row = RateTable(loop_rate, fe_rate, 36).row
    many = 100_000
    for n in (1, 100, 10_000):
        poses = delta_cycle_poses(ref, n) if n > 1 else ref[None]
        row(n, "6×6: 1 design × n poses", *timed_both(lambda p=poses: delta_stiffness(one, p), min_time, many))
    row(1, "6×6: one design-pose, its reference", *timed_both(lambda: delta_stiffness(one), min_time, many))
    for n in (100, 10_000):
        batch = as_delta_batch(random_designs(n, rng))
        row(n, "6×6: n designs × 1 pose", *timed_both(lambda b=batch: delta_stiffness(b), min_time, many))
    for n in (100, 10_000):
        poses = delta_cycle_poses(ref, n)
        row(n, "frequencies: 1 design × n poses", *timed_both(lambda p=poses: delta_frequencies(one, p), min_time))
    six_rows(row, one, ref, rng, min_time)
    described = compile_robot(as_description(design))
    for n in (100, 10_000):
        poses = delta_cycle_poses(ref, n)
        row(n, "generic path: 6×6, 1 × n poses", timed(lambda p=poses: robot_stiffness(described, p), min_time))
        row(n, "generic Newton IK alone, 1 × n", timed(lambda p=poses: inverse_kinematics(described, p[None]),
                                                        min_time))
    first, cached = startup_times(
        "from model.delta import delta_preset, delta_stiffness; from model.delta.analysis import as_delta_batch\n"
        "import time; b = as_delta_batch(delta_preset()); t = time.perf_counter(); delta_stiffness(b)\n"
        "print(time.perf_counter() - t)")
    print(f"\nkernels' first call (Delta 6×6 + indices): compile {first:.2f} s, from numba's cache {cached:.3f} s")
    return 0


def six_rows(row, one, ref, rng, min_time: float) -> None:
    """The six lowest frequencies (compiled) beside the NumPy reference, batch 100 and 10 000."""
    for n in (100, 10_000):
        poses = delta_cycle_poses(ref, n)
        row(n, "six lowest: 1 design × n poses", *timed_both(lambda p=poses: delta_frequencies(one, p, n=6), min_time))
    for n in (100, 10_000):
        batch = as_delta_batch(random_designs(n, rng))
        row(n, "six lowest: n designs × 1 pose", *timed_both(lambda b=batch: delta_frequencies(b, n=6), min_time))


if __name__ == "__main__":
    sys.exit(main())
