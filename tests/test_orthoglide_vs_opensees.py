"""The Orthoglide-type robot, written only as a general description, against the independent
OpenSees model of tests/reference/orthoglide_opensees.py (written from docs/robots/orthoglide.md
alone): the 6×6 at the TCP and the six lowest frequencies (massless and lumped members), for the
reference design and with compliant actuators, at four poses."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from reference import orthoglide_opensees as fe
from test_delta_vs_opensees import scaled_error

from model.robot import RobotDescription, robot_frequencies, robot_stiffness

ROOT = Path(__file__).resolve().parents[1]
POSES = [(0.0, 0.0, 0.0), (0.02, -0.03, 0.04), (0.06, 0.0, -0.04), (-0.05, 0.07, 0.02)]


def _pair(k_rho=None):
    desc = json.loads((ROOT / "model" / "data" / "orthoglide-reference.json").read_text())
    spec = json.loads((ROOT / "tests" / "reference" / "orthoglide-reference.json").read_text())
    if k_rho is not None:
        desc = copy.deepcopy(desc)
        for j in desc["joints"]:
            if j["kind"] == "P":
                j["actuation"] = {"stiffness": k_rho}
        spec = fe.variant_design(spec, k_rho)
    return RobotDescription.model_validate(desc), spec


@pytest.fixture(scope="module", params=[None, 2.0e6], ids=["rigid actuators", "compliant actuators"])
def pair(request):
    return _pair(request.param)


def test_the_6x6_equals_the_finite_element_model(pair):
    desc, spec = pair
    res = robot_stiffness(desc, POSES)
    assert res.ok.all()
    for i, p in enumerate(POSES):
        rho, ok = fe.inverse_kinematics(spec, p)
        assert ok and np.allclose([q[0, i, 0] for q in res.q], rho, atol=1e-10, rtol=0)
        err = scaled_error(res.K[0, i], fe.cartesian_stiffness(spec, p))
        assert err < 1e-6, (p, err)


def test_the_six_lowest_frequencies_equal_the_finite_element_model(pair):
    desc, spec = pair
    for lumped in (False, True):
        res = robot_frequencies(desc, POSES, lumped=lumped)
        assert res.ok.all()
        for i, p in enumerate(POSES):
            f_fe = fe.natural_frequencies(spec, p, n=6, lumped=lumped)
            rel = np.max(np.abs(res.frequencies_hz[0, i, :6] - f_fe) / f_fe)
            assert rel < 1e-4, (p, lumped, rel)
