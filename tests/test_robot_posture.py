"""A described robot's posture shared by its analyses (`model.robot.analysis.RobotPosture`):
each analysis given the posture computes what it computes alone from the poses (the same
arrays, bit for bit, with poses out of reach among them), a posture of other poses or of
another robot is refused, and a population's evaluation solves the inverse kinematics of each
pose set once."""

from __future__ import annotations

import numpy as np
import pytest

from model.robot import compile_robot
from model.robot.analysis import robot_cycle_trajectory, robot_frequencies, robot_posture, robot_stiffness
from model.robot.dynamics import robot_inverse_dynamics
from model.robot.stresses import robot_member_stresses
from model.robots import any_preset, as_description, design_from_data
from optimizer.quantities import population_quantities
from optimizer.spec import ObjectiveSpec


def _orthoglide_designs(n=3):
    """n Orthoglide-type designs with other leg sections (one structure), their aluminium with
    an allowable stress."""
    base = any_preset("orthoglide-reference").to_interchange()
    out = []
    for i in range(n):
        data = dict(base, sections={k: dict(v) for k, v in base["sections"].items()},
                    materials={k: dict(v) for k, v in base["materials"].items()})
        data["sections"]["leg"]["wall"] = data["sections"]["leg"]["wall"] * (1 + 0.2 * i)
        data["materials"]["al6061"]["allowable_stress"] = 92e6
        out.append(design_from_data(data))
    return out


def _orthoglides(n=3):
    return compile_robot(_orthoglide_designs(n))


def _equal(a, b):
    """Two results field by field: arrays equal bit for bit (NaN where NaN), lists and dicts alike."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _equal(x, y)
    elif isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _equal(a[k], b[k])
    else:
        assert a == b


def _fields(res):
    return {k: getattr(res, k) for k in res.__dataclass_fields__}


def _poses_with_unreachable(r):
    """The cycle's poses with every third replaced by one 2 m away (out of reach)."""
    x, xd, xdd = robot_cycle_trajectory(r, 9)
    x = x.copy()
    x[:, ::3, 0] += 2.0
    return x, xd, xdd


@pytest.mark.parametrize("robot", ["orthoglide", "smg"])
def test_the_analyses_at_a_shared_posture_are_the_analyses_alone(robot):
    r = _orthoglides() if robot == "orthoglide" else compile_robot([as_description(any_preset("reference"))] * 2)
    x, xd, xdd = _poses_with_unreachable(r)
    posture = robot_posture(r, x)
    assert (~posture.ik.ok).sum() == x.shape[0] * 3  # the poses out of reach are among them
    alone = robot_stiffness(r, x)
    assert not alone.ok.all() and alone.ok.any()
    _equal(_fields(robot_stiffness(r, posture=posture)), _fields(alone))
    for n in (1, None):
        _equal(_fields(robot_frequencies(r, posture=posture, n=n)), _fields(robot_frequencies(r, x, n=n)))
    _equal(_fields(robot_inverse_dynamics(r, x, xd, xdd, posture=posture)),
           _fields(robot_inverse_dynamics(r, x, xd, xdd)))
    if robot == "orthoglide":  # its sections have allowable stresses
        _equal(_fields(robot_member_stresses(r, x, xd, xdd, posture=posture)),
               _fields(robot_member_stresses(r, x, xd, xdd)))
    # the 6×6 condensed from the posture's whole Hessian (once the stresses' or anyone's has
    # computed it) is the chunked condensation's
    posture.forms()
    _equal(_fields(robot_stiffness(r, posture=posture)), _fields(alone))
    # the reference pose and the cycle by name
    _equal(_fields(robot_stiffness(r, posture=robot_posture(r))), _fields(robot_stiffness(r)))
    _equal(_fields(robot_frequencies(r, posture=robot_posture(r, cycle=5), n=2)),
           _fields(robot_frequencies(r, cycle=5, n=2)))


def test_a_posture_of_other_poses_or_another_robot_is_refused():
    r = _orthoglides()
    x, xd, xdd = robot_cycle_trajectory(r, 5)
    posture = robot_posture(r, x)
    with pytest.raises(ValueError, match="other poses"):
        robot_inverse_dynamics(r, x + 1e-9, xd, xdd, posture=posture)
    with pytest.raises(ValueError, match="another robot"):
        robot_stiffness(_orthoglides(), posture=posture)
    with pytest.raises(ValueError, match="not both"):
        robot_stiffness(r, x, posture=posture)
    with pytest.raises(ValueError, match="not both"):
        robot_frequencies(r, cycle=5, posture=posture)
    # the posture keeps its own poses: the caller's array changed afterwards is other poses
    x[..., 0] += 0.05
    with pytest.raises(ValueError, match="other poses"):
        robot_inverse_dynamics(r, x, xd, xdd, posture=posture)
    assert not posture.poses.flags.writeable
    # poses with a NaN among them are the poses they are (NaN where NaN), as without a posture
    x[0, 2, 0] = np.nan
    posture = robot_posture(r, x)
    alone = robot_inverse_dynamics(r, x, xd, xdd)
    assert not alone.ok[0, 2] and alone.ok.sum() == alone.ok.size - 1
    _equal(_fields(robot_inverse_dynamics(r, x, xd, xdd, posture=posture)), _fields(alone))


def test_a_population_solves_each_pose_sets_kinematics_once(monkeypatch):
    """Stiffness at the reference pose and along the cycle, the lowest frequency at both, the
    masses, the stresses, the peak torque and the conditioning: the inverse kinematics of the
    reference pose and of the cycle once each (the required workspace's points a third)."""
    import model.robot.analysis as analysis
    import model.robot.dynamics as dynamics
    import model.robot.workspace as workspace
    from model.robot.kinematics import inverse_kinematics

    calls = []

    def counted(robot, pose, *args, **kwargs):
        calls.append(np.shape(pose))
        return inverse_kinematics(robot, pose, *args, **kwargs)

    for module in (analysis, dynamics, workspace):
        monkeypatch.setattr(module, "inverse_kinematics", counted)
    designs = _orthoglide_designs(2)
    wanted = [ObjectiveSpec(name=n, mode=m) for n, m in (
        ("kappa_t", "pose"), ("kappa_t", "cycle_min"), ("frequency", "pose"), ("frequency", "cycle_min"),
        ("moving_mass", "pose"), ("footprint", "pose"), ("stress", "cycle_max"), ("peak_torque", "cycle_max"),
        ("condition_number", "pose"), ("condition_number", "cycle_max"))]
    got = population_quantities(designs, wanted, 8, True, None)
    assert np.all(np.isfinite(got["stress"])) and np.all(got["cycle_ok_fraction"] == 1)
    assert sorted(calls) == [(2, 1, 3), (2, 8, 3)]
    # each quantity is its analysis's at its own poses (called alone)
    r = compile_robot(designs)
    tr = robot_cycle_trajectory(r, 8)
    assert np.array_equal(got["kappa_t_pose"], robot_stiffness(r).kappa_t[:, 0])
    assert np.array_equal(got["kappa_t_cycle_min"], robot_stiffness(r, cycle=8).kappa_t.min(axis=1))
    assert np.array_equal(got["frequency_pose"], robot_frequencies(r, n=1).frequencies_hz[:, 0, 0])
    cycle_f = robot_frequencies(r, cycle=8, n=1).frequencies_hz[..., 0]
    assert np.array_equal(got["frequency_cycle_min"], cycle_f.min(axis=1))
    assert np.all(got["frequency_cycle_min"] < 0.9 * got["frequency_pose"])  # the cycle's are not the pose's
    assert np.array_equal(got["stress"], robot_member_stresses(r, *tr).ratio.max(axis=(1, 2)))
    assert np.array_equal(got["peak_torque"], np.abs(robot_inverse_dynamics(r, *tr).tau).max(axis=(1, 2)))
