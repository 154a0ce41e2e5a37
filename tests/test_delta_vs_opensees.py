"""The Delta on the generic structure engine against the independent OpenSees model of
tests/reference/delta_opensees.py (written from DELTA.md alone, no project code): the 6×6 at
the TCP and the six lowest natural frequencies, two designs (one with a finite actuator
stiffness, a tool offset and deeper arms) at six poses, and along the cycle."""

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from reference import delta_opensees as fe

from model.delta.analysis import delta_cycle_poses, delta_frequencies, delta_stiffness
from model.delta.design import DeltaDesign

REFERENCE = Path(__file__).resolve().parents[1] / "model" / "data" / "delta-reference.json"  # = DELTA.md's file
POSES = [(0.0, 0.0, 0.75), (0.1, 0.0, 0.8), (-0.05, 0.1, 0.8), (0.0, -0.15, 0.7), (0.12, 0.12, 0.85),
         (0.0, 0.0, 0.9)]


def _reference() -> dict:
    return json.loads(REFERENCE.read_text(encoding="utf-8"))


def _variant() -> dict:
    d = copy.deepcopy(_reference())
    d["name"] = "delta-variant"
    d["actuator"]["stiffness"] = 2.0e4
    d["geometry"]["tool_offset"] = 0.05
    d["upper_arm"]["section"]["depth_p"] = 0.06
    d["bodies"]["elbow"]["com"] = [0.01, -0.005, 0.02]
    d["bodies"]["elbow"]["inertia_diag"] = [0.00025, 0.00006, 0.0002]
    d["bodies"]["platform"]["com"] = [0.004, 0.0, 0.02]
    return d


def scaled_error(k, k_ref) -> float:
    """max |K − K_ref|_ij / sqrt(K_ref,ii K_ref,jj)."""
    dg = np.sqrt(np.abs(np.diag(k_ref)))
    return float(np.max(np.abs(k - k_ref) / np.outer(dg, dg)))


@pytest.fixture(scope="module", params=["reference", "variant"])
def design(request):
    return _reference() if request.param == "reference" else _variant()


def test_the_6x6_at_the_tcp_equals_the_finite_element_model(design):
    res = delta_stiffness(DeltaDesign.model_validate(design), POSES)
    assert res.ok.all() and np.all(res.idle == 6)  # one idle spin per bar, left out
    for i, p in enumerate(POSES):
        theta, ok = fe.inverse_kinematics(design, p)
        assert ok and np.allclose(res.theta[0, i], theta, atol=1e-12)
        k_fe = fe.cartesian_stiffness(design, p)
        assert scaled_error(res.K[0, i], k_fe) < 1e-6, (p, scaled_error(res.K[0, i], k_fe))


def test_the_six_lowest_frequencies_equal_the_finite_element_model(design):
    d = DeltaDesign.model_validate(design)
    for lumped in (False, True):
        res = delta_frequencies(d, POSES, lumped=lumped)
        assert res.ok.all() and res.frequencies_hz.shape == (1, len(POSES), 24)
        for i, p in enumerate(POSES):
            f_fe = fe.natural_frequencies(design, p, n=6, lumped=lumped)
            rel = np.max(np.abs(res.frequencies_hz[0, i, :6] - f_fe) / f_fe)
            assert rel < 1e-4, (p, lumped, rel, res.frequencies_hz[0, i, :6], f_fe)


def test_the_cycle_equals_the_reference_cycle_and_stays_reachable():
    d = _reference()
    ours = delta_cycle_poses(np.array([0.0, 0.0, 0.75]), 9)
    _, theirs = fe.cycle_poses(d, 9)
    assert np.allclose(ours, theirs, atol=1e-12)
    res = delta_stiffness(DeltaDesign.model_validate(d), cycle=9)
    assert res.ok.all()
    for i in (0, 4):
        assert scaled_error(res.K[0, i], fe.cartesian_stiffness(d, ours[i])) < 1e-6


def test_unreachable_poses_and_a_phi_are_reported_not_computed():
    d = DeltaDesign.model_validate(_reference())
    res = delta_stiffness(d, [(0.0, 0.0, 0.75), (0.0, 0.0, 1.5), (2.0, 0.0, 0.5)])
    assert res.ok.tolist() == [[True, False, False]]
    assert "out of reach" in res.reason[0, 1] and math.isnan(res.kappa_t[0, 2])
    with pytest.raises(ValueError, match="fourth value"):
        delta_stiffness(d, [(0.0, 0.0, 0.75, 0.1)])
    assert delta_stiffness(d, [(0.0, 0.0, 0.75, 0.0)]).ok.all()


def test_a_batch_of_designs_equals_the_designs_one_by_one():
    designs = [DeltaDesign.model_validate(x) for x in (_reference(), _variant())]
    both = delta_stiffness(designs, POSES[:3])
    for j, d in enumerate(designs):
        one = delta_stiffness(d, POSES[:3])
        assert np.allclose(both.K[j], one.K[0], rtol=1e-12, atol=0)


def test_the_packaged_delta_is_the_specifications_file():
    shared = Path(__file__).resolve().parents[2] / "shared" / "design" / "delta-reference.json"
    snapshot = Path(__file__).resolve().parent / "reference" / "spec" / "delta-reference.json"
    packaged = json.loads(REFERENCE.read_text(encoding="utf-8"))
    assert json.loads(snapshot.read_text(encoding="utf-8")) == packaged  # the specification's file as vendored
    if shared.exists():  # and the specification itself, beside the checkout: the snapshot is current
        assert json.loads(shared.read_text(encoding="utf-8")) == packaged
    assert DeltaDesign.model_validate(packaged).name == "delta-reference"
