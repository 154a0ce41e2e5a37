"""The general robot description: generic kinematics against the families' closed forms, the
generic path against the Delta's own (and so against the OpenSees model), the Orthoglide-type
robot written only as data against closed forms, and bad descriptions refused in one line."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from model import describe_validation_error
from model.delta import delta_frequencies, delta_preset, delta_stiffness
from model.delta.analysis import delta_cycle_poses
from model.delta.description import delta_description
from model.delta.kinematics import DeltaGeometryArrays
from model.delta.kinematics import inverse_kinematics as delta_ik
from model.robot import RobotDescription, compile_robot, inverse_kinematics, robot_frequencies, robot_stiffness
from model.robot.expressions import ExpressionError, evaluate
from model.robots import any_preset

ORTHO = Path(__file__).resolve().parents[1] / "model" / "data" / "orthoglide-reference.json"
DELTA_POSES = np.concatenate([delta_cycle_poses(np.array([0.0, 0.0, 0.75]), 17),
                              [[0.1, 0, 0.8], [-0.05, 0.1, 0.8], [0, -0.15, 0.7], [0.12, 0.12, 0.85], [0, 0, 0.9]]])


def _delta_variant():
    d = delta_preset().to_interchange()
    d["actuator"]["stiffness"] = 2.0e4
    d["geometry"]["tool_offset"] = 0.05
    d["upper_arm"]["section"]["depth_p"] = 0.06
    d["bodies"]["platform"]["com"] = [0.004, 0.0, 0.02]
    # (the elbow's centre of mass stays on E_k: DELTA.md gives it in the fixed axes (u_k, t_k, e_z),
    # which the family path reads literally, while a described body turns with its arm; the two
    # readings agree only for a centre of mass on E_k and an inertia symmetric about t_k)
    from model.delta import DeltaDesign

    return DeltaDesign.model_validate(d)


@pytest.mark.parametrize("design", [delta_preset(), _delta_variant()], ids=["reference", "variant"])
def test_generic_newton_ik_equals_the_deltas_closed_form(design):
    g = design.geometry
    ga = DeltaGeometryArrays(*(np.asarray(getattr(g, f)) for f in ("base_radius", "upper_arm", "forearm",
                                                                   "bar_spacing", "platform_radius", "tool_offset")))
    home, _ = delta_ik(ga, np.array(design.reference_pose.as_tuple()))
    robot = compile_robot(delta_description(design))
    ik = inverse_kinematics(robot, DELTA_POSES[None])
    theta, ok = delta_ik(ga, DELTA_POSES)
    assert ik.ok.all() and ok.all()
    for k in range(3):  # the actuator's variable turns about t_k: θ_k − θ_k,home = −q
        assert np.max(np.abs(-ik.q[k][0, :, 0] - (theta[:, k] - home[k]))) < 1e-10


@pytest.mark.parametrize("design", [delta_preset(), _delta_variant()], ids=["reference", "variant"])
def test_the_generic_path_equals_the_delta_family_path(design):
    desc = delta_description(design)
    a, b = robot_stiffness(desc, DELTA_POSES), delta_stiffness(design, DELTA_POSES)
    assert a.ok.all() and np.all(a.idle == 6)
    assert np.max(np.abs(a.K - b.K)) <= 1e-12 * np.max(np.abs(b.K))
    fa, fb = robot_frequencies(desc, DELTA_POSES), delta_frequencies(design, DELTA_POSES)
    assert fa.frequencies_hz.shape[-1] == 24
    assert np.max(np.abs(fa.frequencies_hz - fb.frequencies_hz) / fb.frequencies_hz) < 1e-9


def _ortho_rho(p, L=0.31):
    """spec §3: ρ_i = p_i + L − sqrt(L² − |P_⊥,i|²)."""
    p = np.asarray(p, float)
    out = []
    for i in range(3):
        perp = p.copy()
        perp[i] = 0.0
        out.append(p[i] + L - np.sqrt(L**2 - perp @ perp))
    return np.array(out)


def test_the_orthoglide_written_as_data_has_the_closed_form_ik_and_its_axial_stiffness():
    desc = any_preset("orthoglide-reference")
    poses = np.array([[0, 0, 0], [0.02, -0.03, 0.04], [0.06, 0.0, -0.04], [-0.05, 0.07, 0.02], [0.1, 0.1, 0.1]])
    robot = compile_robot(desc)
    ik = inverse_kinematics(robot, poses[None])
    assert ik.ok.all()
    for j, p in enumerate(poses):
        rho = [ik.q[i][0, j, 0] for i in range(3)]  # each limb's first variable: its prismatic joint
        assert np.allclose(rho, _ortho_rho(p), atol=1e-10, rtol=0)
    res = robot_stiffness(desc, poses)
    assert res.ok.all() and np.all(res.idle == 0)
    # at home each limb's two members lie along e_i: the translational stiffness along e_i is
    # their axial 2EA/L (the other limbs let the platform slide that way), by hand:
    area = 0.02 * 0.03 - 0.016 * 0.026
    k_axial = 2 * 69e9 * area / 0.31
    assert np.allclose(np.diag(res.K[0, 0])[3:], k_axial, rtol=1e-12, atol=0)
    assert np.allclose(res.K[0, 0], res.K[0, 0].T, rtol=0, atol=1e-6 * k_axial)
    assert np.linalg.eigvalsh(res.K[0, 0])[0] > 0  # three limbs hold all six freedoms
    out = robot_stiffness(desc, [[0.5, 0.0, 0.0]])
    assert not out.ok[0, 0] and "limb 2" in out.reason[0, 0]
    f = robot_frequencies(desc, poses[:2])
    assert f.ok.all() and len(f.coordinates) == 7 and np.all(np.diff(f.frequencies_hz, axis=-1) >= 0)


def test_a_batch_of_descriptions_of_one_structure_equals_each_alone():
    base = json.loads(ORTHO.read_text())
    longer = copy.deepcopy(base)
    longer["parameters"]["L"] = 0.34
    descs = [RobotDescription.model_validate(x) for x in (base, longer)]
    both = robot_stiffness(descs, [[0.02, -0.03, 0.04], [0.0, 0.05, 0.0]])
    for i, d in enumerate(descs):
        one = robot_stiffness(d, [[0.02, -0.03, 0.04], [0.0, 0.05, 0.0]])
        assert np.max(np.abs(both.K[i] - one.K[0])) <= 1e-12 * np.max(np.abs(one.K))
    assert not np.allclose(both.K[0], both.K[1])


def _refused(data) -> str:
    with pytest.raises(ValidationError) as e:
        RobotDescription.model_validate(data)
    text = describe_validation_error(e.value)
    return text.splitlines()[0]


@pytest.mark.parametrize("mutate, words", [
    (lambda d: d["joints"][1].update(child="nowhere"), "joints.1.child: no body 'nowhere'"),
    (lambda d: d["joints"][0].update(kind="Z"), "joints.0"),
    (lambda d: d["joints"][2].update(c2=["c - L", 0, 0]), "joints.2.c2: a member of zero length"),
    (lambda d: d["joints"].pop(3), "a limb must be a chain from the ground to the platform"),
    (lambda d: d["joints"][0].update(point=["c - Lx", 0, 0]), "unknown parameter 'Lx'"),
    (lambda d: d["joints"][0].update(point=["__import__('os').getcwd()", 0, 0]), "joints.0.point.0"),
    (lambda d: d["sections"].pop("leg"), "no section 'leg'"),
    (lambda d: d.update(platform={"body": "table", "motion": "3T", "tcp": [0, 0, 0]}), "platform.body"),
    (lambda d: d["joints"][0].update(point=["atan2(L)", 0, 0]), "takes 2 argument"),
    (lambda d: d["bodies"][0].update(mass="sqrt(-1)"), "bodies.0.mass: evaluates to nan"),
    (lambda d: d["bodies"][0].update(mass=-1.0), "must not be negative"),
    (lambda d: d["bodies"][0].pop("com"), "bodies.0.com: a body with mass needs"),
    (lambda d: d["bodies"][0].update(axes=[[10, 0, 0], [0, 1, 0], [0, 0, 1]]), "orthonormal"),
    (lambda d: d["joints"][1].update(axis=[0, 0, 0]), "joints.1.axis: a zero vector"),
    (lambda d: d["joints"][2].update(n=[0, 0, 0]), "joints.2.n: a zero vector"),
    (lambda d: d.update(reference_pose=[0.0, 0.0]), "reference_pose"),
    (lambda d: d.update(reference_pose=[0.0, 0.0, "1e400"]), "reference_pose.2"),
])
def test_bad_descriptions_are_refused_naming_the_field(mutate, words):
    d = json.loads(ORTHO.read_text())
    mutate(d)
    line = _refused(d)
    assert words in line, line


def test_expressions_are_arithmetic_only():
    assert float(evaluate("c - L", {"c": 0.05, "L": 0.31})) == pytest.approx(-0.26)
    assert np.allclose(evaluate("2 * cos(radians(a))", {"a": np.array([0.0, 60.0])}), [2.0, 1.0])
    for bad in ("__import__('os')", "L.real", "[1, 2]", "L if L else 0", "lambda: 0", "a[0]"):
        with pytest.raises(ExpressionError):
            evaluate(bad, {"L": 1.0, "a": 1.0})


def test_the_published_json_schema_is_the_models():
    schema = json.loads((Path(__file__).resolve().parents[1] / "docs" / "robot-description.schema.json").read_text())
    assert schema == RobotDescription.model_json_schema()


def _ortho_with(change):
    d = json.loads(ORTHO.read_text())
    change(d)
    return RobotDescription.model_validate(d)


def test_a_reversed_two_freedom_joint_keeps_each_stiffness_on_its_own_freedom():
    """Limb 1's revolute R11 becomes a cylindrical joint with unequal stiffnesses on its rotation
    and its translation; writing the joint from the other side changes nothing."""
    def cylindrical(d, reverse):
        j = next(x for x in d["joints"] if x["name"] == "R11")
        j.update(kind="C", actuation={"stiffness": [5e3, 1e7]})
        if reverse:
            j["parent"], j["child"] = j["child"], j["parent"]

    poses = [[0.02, -0.03, 0.04], [0.0, 0.0, 0.0]]
    a = robot_stiffness(_ortho_with(lambda d: cylindrical(d, False)), poses)
    b = robot_stiffness(_ortho_with(lambda d: cylindrical(d, True)), poses)
    assert a.ok.all() and b.ok.all()
    assert np.max(np.abs(a.K - b.K)) <= 1e-9 * np.max(np.abs(a.K))


def test_mixed_batches_are_refused_and_rotations_of_pi_are_solved():
    rigid = any_preset("orthoglide-reference")
    soft = _ortho_with(lambda d: [j.update(actuation={"stiffness": 2e6}) for j in d["joints"] if j["kind"] == "P"])
    with pytest.raises(ValueError, match="share one structure"):
        compile_robot([rigid, soft])
    from model.robot.kinematics import rodrigues, rotation_vector

    for v in ([0, 0, np.pi], [np.pi / np.sqrt(2), np.pi / np.sqrt(2), 0.0], [0, 0, np.pi - 1e-7], [1e-9, 0, 0]):
        v = np.array(v, float)
        back = rotation_vector(rodrigues(v))
        assert np.allclose(rodrigues(back), rodrigues(v), atol=1e-12), v
