"""Natural-frequency throughput and one full `smg analyze` (issue 4's benchmark).

    python benchmarks/bench_dynamics.py [--quick]

One core.  Frequencies of the 20-coordinate model (K and M assembled, generalized
eigenproblem) in design-poses/s at batch 1, 100 and 10 000, beside a Python loop over
single design-poses and the FE route (an OpenSees modal analysis per design-pose), all
measured in this run; the six lowest alone (``natural_frequencies(..., n=6)``: the compiled
`model.kernels.modal.smg_modal_batch`) beside the NumPy reference at the same shapes
("× NumPy", ``SMG_KERNELS=numpy``: the full spectrum, its first six); and the wall time of
`smg analyze` on the reference design.  ``--six`` prints the six-lowest rows alone.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_stiffness import RateTable, random_vectors, timed, timed_both  # noqa: E402

from model import DesignBatch, cycle_poses, evaluate_stiffness, preset  # noqa: E402
from model.smg.dynamics import natural_frequencies  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--six", action="store_true", help="only the six-lowest rows")
    args = ap.parse_args()
    min_time = 0.1 if args.quick else 0.5
    base = preset()
    one = DesignBatch.from_designs(base)
    if args.six:
        print("(--six: no loop or FE baseline measured; the × loop column is the rate itself)")
        six_rows(RateTable(1.0, None, 30).row, base, one, min_time)
        return 0
    poses = cycle_poses(one.reference_pose[0], 2.0, 32)
    loop_rate = len(poses) / timed(lambda: [natural_frequencies(one, p[None]) for p in poses], min_time)
    fe_rate = None
    try:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from fe_models import add_body_masses, smg_frame

        data = base.to_interchange()
        theta = evaluate_stiffness(one, poses[:4]).theta[0]

        def fe():
            for i in range(4):
                fr, _ = smg_frame(data, poses[i], theta[i], one.alpha[0], kt=1e12, kr=1e10)
                add_body_masses(fr, data, poses[i][3])
                fr.frequencies_hz(6)

        fe_rate = 4 / timed(fe, min_time, 20)
    except ImportError as e:
        print(f"(FE baseline skipped: {e})")
    print(f"baseline  python loop over single design-poses : {loop_rate:10,.0f} design-poses/s")
    if fe_rate:
        print(f"baseline  OpenSees modal analysis per pose      : {fe_rate:10,.0f} design-poses/s "
              f"({1e3 / fe_rate:.1f} ms each)")
    print()
    row = RateTable(loop_rate, fe_rate, 24).row
    rng = np.random.default_rng(1)

    for n in (1, 100, 10_000):
        p = cycle_poses(one.reference_pose[0], 2.0, n) if n > 1 else one.reference_pose
        row(n, "1 design × n poses", timed(lambda p=p: natural_frequencies(one, p), min_time))
    for n in (100, 10_000):
        b = DesignBatch.from_thesis_vectors(random_vectors(n, rng), base)
        row(n, "n designs × 1 pose", timed(lambda b=b: natural_frequencies(b), min_time))
    print()
    six_rows(row, base, one, min_time)
    from app.analysis import write_analysis

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_analysis(base, Path(tmp), 101)
        wall = time.perf_counter() - t0
    print(f"\nsmg analyze reference --samples 101 (all analyses, 8 plots, CSV, JSON): {wall:.2f} s wall")
    return 0


def six_rows(row, base, one, min_time: float) -> None:
    """The six lowest frequencies (compiled) beside the NumPy reference, batch 100 and 10 000."""
    rng = np.random.default_rng(2)
    for n in (100, 10_000):
        p = cycle_poses(one.reference_pose[0], 2.0, n)
        row(n, "six lowest: 1 design × n poses", *timed_both(lambda p=p: natural_frequencies(one, p, n=6), min_time))
    for n in (100, 10_000):
        b = DesignBatch.from_thesis_vectors(random_vectors(n, rng), base)
        row(n, "six lowest: n designs × 1 pose", *timed_both(lambda b=b: natural_frequencies(b, n=6), min_time))


if __name__ == "__main__":
    sys.exit(main())
