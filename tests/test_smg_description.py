"""The SMG written as a general description: its generic path (Newton IK, the structure
layer) against the SMG's own fast path (closed-form IK, interpolated Π-joints), for the
reference design and a laminate construction, along the cycle (with the platform's rotation)."""

import numpy as np
import pytest

from model import cycle_poses, evaluate_stiffness, preset
from model.robot import compile_robot, inverse_kinematics, robot_frequencies, robot_stiffness
from model.smg.constructions import with_construction
from model.smg.description import smg_description
from model.smg.dynamics import natural_frequencies
from model.smg.kinematics import inverse_kinematics as smg_ik


def _designs():
    ref = preset()
    composite = with_construction(with_construction(ref, "proximal", "two-boxes"), "distal", "three-tubes")
    return [ref, composite]


def _poses(design):
    cyc = cycle_poses(np.array(design.reference_pose.as_tuple()), design.geometry.rotation_ratio, 13)
    extra = np.array([[0.28, 0.05, 0.96, 0.3], [0.33, -0.08, 1.02, -0.4], [0.3, 0.0, 2.5, 0.0]])  # last: out of reach
    return np.concatenate([cyc, extra])


@pytest.mark.parametrize("design", _designs(), ids=["reference", "composite"])
def test_the_generic_path_equals_the_smg_fast_path(design):
    poses = _poses(design)
    a, b = robot_stiffness(smg_description(design), poses), evaluate_stiffness(design, poses)
    assert np.array_equal(a.ok, b.ok) and not a.ok[0, -1] and a.ok[0, :-1].all()
    ok = b.ok
    scale = np.sqrt(np.abs(np.einsum("...ii->...i", b.K[ok])))
    err = np.abs(a.K[ok] - b.K[ok]) / (scale[..., :, None] * scale[..., None, :])
    # entry by entry against its own diagonals the two paths meet at the rounding of a Schur
    # complement with cancellation (0.5–1.0e-12 on the δz diagonal, whichever IK and engine);
    # against the matrix's largest entry they agree to ~2e-13
    assert err.max() < 2e-12, err.max()
    assert np.max(np.abs(a.K[ok] - b.K[ok])) <= 1e-12 * np.max(np.abs(b.K[ok]))
    fa, fb = robot_frequencies(smg_description(design), poses[:6]), natural_frequencies(design, poses[:6])
    assert fa.frequencies_hz.shape[-1] == 20
    assert np.max(np.abs(fa.frequencies_hz - fb.frequencies_hz) / fb.frequencies_hz) < 1e-10


def test_generic_ik_equals_the_smg_closed_form():
    design = preset()
    poses = _poses(design)[:-1]
    from model.smg.batch import DesignBatch

    g = DesignBatch.from_designs(design).geometry
    theta, ok = smg_ik(g, poses)
    home = smg_ik(g, np.array(design.reference_pose.as_tuple()))[0].reshape(2, 4)
    ik = inverse_kinematics(compile_robot(smg_description(design)), poses[None])
    assert ok.all() and ik.ok.all()
    for j in range(2):
        q = ik.q[j][0]  # base angle, proximal Π, distal Π, wrist
        dth = np.angle(np.exp(1j * (theta[:, j, :] - home[j])))  # angle differences, wrapped
        assert np.max(np.abs(q[:, 0] - dth[:, 0])) < 1e-10
        # a Π-joint's variable turns its long side about n = e_z × u, the opposite sense to θ_Jk
        assert np.max(np.abs(q[:, 1] + dth[:, 1])) < 1e-10
        assert np.max(np.abs(q[:, 2] + dth[:, 2])) < 1e-10


def test_a_reference_pose_that_is_turned_and_another_rotation_ratio_are_kept():
    """The description's home is the design's reference pose, φ_ref ≠ 0 included: pose angles
    stay absolute (φ = π too), and the cycle turns by ψ/ρ with the design's ρ."""
    data = preset().to_interchange()
    data["reference_pose"]["phi"] = 0.4
    data["geometry"]["rotation_ratio"] = 3.0
    from model.smg.design import SMGDesign

    design = SMGDesign.model_validate(data)
    poses = np.concatenate([cycle_poses(np.array(design.reference_pose.as_tuple()), 3.0, 7),
                            [[0.3, 0.0, 0.991, np.pi], [0.3, 0.0, 0.991, -np.pi + 1e-9]]])
    a, b = robot_stiffness(smg_description(design), poses), evaluate_stiffness(design, poses)
    assert np.array_equal(a.ok, b.ok) and a.ok.all()
    scale = np.sqrt(np.abs(np.einsum("...ii->...i", b.K[0])))
    assert np.max(np.abs(a.K[0] - b.K[0]) / (scale[..., :, None] * scale[..., None, :])) < 1e-11
    assert np.allclose(robot_stiffness(smg_description(design), cycle=7).poses, poses[None, :7], atol=1e-12)
