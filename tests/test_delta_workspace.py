"""The Delta's workspace with named joint limits: membership against the independent
reference's kinematics, the required cylinder of the Delta study covered, grid convergence."""

import json
import math

import numpy as np
from reference import delta_opensees as fe
from test_delta_vs_opensees import REFERENCE

from model.delta import delta_preset
from model.delta.workspace import DeltaLimits, delta_reachable, delta_workspace_volume


def test_membership_follows_the_limits_by_the_reference_kinematics():
    design = json.loads(REFERENCE.read_text())
    limits = DeltaLimits(arm_min_deg=-20.0, arm_max_deg=70.0, bar_skew_max_deg=25.0)
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(-0.45, 0.45, 400), rng.uniform(-0.45, 0.45, 400), rng.uniform(0.4, 1.05, 400)])
    ours = delta_reachable(delta_preset(), pts[None], limits)[0]
    for p, mine in zip(pts, ours):
        theta, ok = fe.inverse_kinematics(design, p)
        if ok:
            geo = fe.delta_geometry(design, p)
            deg = np.degrees(theta)
            skew = [math.degrees(math.asin(abs(float(geo["bar_dir"][k] @ geo["t"][k])))) for k in range(3)]
            ok = bool(np.all((deg >= -20.0) & (deg <= 70.0)) and max(skew) <= 25.0)
        assert mine == ok, (p, mine, ok)
    assert 0.1 < ours.mean() < 0.9  # the sample tests both sides


def test_the_study_cylinder_is_inside_the_reference_workspace():
    """A vertical cylinder of radius 0.4 m from z = 0.6 to 0.9 m about Z, which the reference
    Delta covers with its upper arms within −40°…90° (the Delta study's required workspace)."""
    r, a, z = np.meshgrid(0.4 * np.sqrt(np.linspace(0, 1, 13)), np.linspace(0, 2 * np.pi, 37),
                          np.linspace(0.6, 0.9, 13), indexing="ij")
    pts = np.stack([r * np.cos(a), r * np.sin(a), z], -1).reshape(1, -1, 3)
    assert delta_reachable(delta_preset(), pts, DeltaLimits(-40.0, 90.0, 90.0)).all()
    assert not delta_reachable(delta_preset(), pts, DeltaLimits(-10.0, 90.0, 90.0)).all()  # the limits bind


def test_the_volume_converges_with_the_grid_and_shrinks_with_the_limits():
    d = delta_preset()
    coarse, fine = delta_workspace_volume(d, cells=48)[0], delta_workspace_volume(d, cells=72)[0]
    assert abs(coarse - fine) < 0.025 * fine and 0.2 < fine < 1.0
    tight = delta_workspace_volume(d, DeltaLimits(bar_skew_max_deg=20.0), cells=48)[0]
    assert tight < coarse


def test_a_described_delta_has_the_familys_workspace():
    """The general description's workspace (Newton IK, the actuators' `range`) against the
    family's closed form with the same arm limits: point by point, and the volume."""
    from model.delta.kinematics import DeltaGeometryArrays
    from model.delta.kinematics import inverse_kinematics as closed_form
    from model.robot import RobotDescription
    from model.robot.workspace import robot_reachable, robot_workspace_volume
    from model.robots import as_description

    d = delta_preset()
    data = as_description(d).model_dump(mode="json", exclude_none=True)
    g = DeltaGeometryArrays(*map(np.asarray, (0.2, 0.35, 0.8, 0.1, 0.05, 0.0)))
    home = closed_form(g, np.array([0.0, 0.0, 0.75]))[0]
    for k, j in enumerate(j for j in data["joints"] if j["name"].startswith("act")):
        # the actuator turns about t_k: q = −(θ − θ_home), so θ in [−40°, 90°] is q in [θ_home − 90°, θ_home + 40°]
        j["range"] = [[float(home[k] - np.radians(90)), float(home[k] + np.radians(40))]]
    desc = RobotDescription.model_validate(data)
    limits = DeltaLimits(-40.0, 90.0, 90.0)
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(-0.5, 0.5, 300), rng.uniform(-0.5, 0.5, 300), rng.uniform(0.3, 1.1, 300)])
    ours, family = robot_reachable(desc, pts[None])[0], delta_reachable(d, pts[None], limits)[0]
    assert np.array_equal(ours, family) and 0.2 < ours.mean() < 0.9
    box = (np.array([-0.8, -0.8, 0.0]), np.array([0.8, 0.8, 1.3]))
    v = robot_workspace_volume(desc, box, cells=20)[0]
    assert abs(v - delta_workspace_volume(d, limits, cells=48)[0]) < 0.05 * v
