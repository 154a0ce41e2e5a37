"""Compile (or load from numba's cache) every kernel before the first real evaluation: a worker
calls this once at start, so that no run's first generation pays the compilation."""

from __future__ import annotations

import time

__all__ = ["warm_up"]


def warm_up() -> float:
    """Evaluate one tiny case on every compiled path (the SMG's and the Delta's fast paths and
    lowest frequencies, the SMG's one pass over a population, the generic path's stiffness,
    frequencies, lowest frequency and member stresses); returns the seconds it took (a few tenths
    from the cache, tens of seconds when compiling)."""
    from ..delta import delta_frequencies, delta_preset, delta_stiffness
    from ..robot import robot_frequencies, robot_stiffness
    from ..robots import any_preset, as_description, stiffness
    from ..smg.batch import DesignBatch
    from ..smg.dynamics import natural_frequencies
    from ..smg.population import evaluate_population

    t0 = time.perf_counter()
    stiffness(any_preset("reference"))
    stiffness(any_preset("reference"), cycle=3)
    smg = DesignBatch.from_designs(any_preset("reference"))
    evaluate_population(smg, cycle=3, frequency=("pose",))
    evaluate_population(smg, cycle=3, cycle_stiffness=True)
    natural_frequencies(smg, n=6)
    delta_stiffness(delta_preset())
    delta_frequencies(delta_preset(), n=6)
    for name in ("delta-reference", "orthoglide-reference"):
        desc = as_description(any_preset(name))
        robot_stiffness(desc)
        robot_frequencies(desc)
        robot_frequencies(desc, n=1)
    _stresses(as_description(any_preset("orthoglide-reference")))
    return time.perf_counter() - t0


def _stresses(desc) -> None:
    """The generic member stresses along three instants (their articulation kernels), the
    description's materials given an allowable stress for the occasion."""
    from ..robot import RobotDescription, compile_robot
    from ..robot.analysis import robot_cycle_trajectory
    from ..robot.stresses import robot_member_stresses

    data = desc.model_dump(mode="json")
    for mat in data["materials"].values():
        mat["allowable_stress"] = 1e8
    robot = compile_robot(RobotDescription.model_validate(data))
    robot_member_stresses(robot, *robot_cycle_trajectory(robot, 3))


if __name__ == "__main__":  # python -m model.kernels.warm: compile (or load) every kernel once
    print(f"kernels ready in {warm_up():.1f} s")
