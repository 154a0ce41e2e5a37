"""Numbers are numbers and materials are materials: a boolean or a numeric string where a number
belongs is refused (not read as 1.0 or 0.6), an elastic modulus, a density or a length outside what
any material or robot has is refused naming the field (it had reached the eigensolver: a traceback
on the CLI, HTTP 500 on the API; or NumPy's overflow warnings), and the CLI's JSON is strict JSON
(null, never NaN)."""

import copy
import json
from importlib import resources

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError

from app.api import Settings, create_app
from app.cli import main
from model import SMGDesign, describe_validation_error
from model.delta import DeltaDesign, delta_preset
from model.robot import RobotDescription
from model.robots import any_preset, as_description

REF = json.loads(resources.files("model").joinpath("data/reference-design.json").read_text(encoding="utf-8"))


def _with(path: str, value, base=REF) -> dict:
    d = copy.deepcopy(base)
    *head, last = path.split(".")
    here = d
    for k in head:
        here = here[int(k)] if isinstance(here, list) else here[k]
    here[last] = value
    return d


def _first_error(model, data) -> str:
    """The first line of the error a user reads (the field, then what is wrong)."""
    with pytest.raises(ValidationError) as e:
        model.model_validate(data)
    return describe_validation_error(e.value).splitlines()[0]


@pytest.mark.parametrize("value", [True, False, "0.6", None, [0.6]])
def test_a_length_that_is_not_a_number(value):
    msg = _first_error(SMGDesign, _with("geometry.l0", value))
    assert msg.startswith("geometry.l0: Input should be a valid number"), msg


def test_an_integer_is_a_number():
    assert SMGDesign.model_validate(_with("geometry.l0", 1)).geometry.l0 == 1.0


@pytest.mark.parametrize("field,value,words", [
    ("materials.al6061.E", 1e20, "less than or equal to 10000000000000"),
    ("materials.al6061.E", 1e-300, "greater than or equal to 1000"),
    ("materials.al6061.G", 5e13, "less than or equal to 10000000000000"),
    ("materials.al6061.rho", 1e-3, "greater than or equal to 1"),
    ("materials.al6061.rho", 3e5, "less than or equal to 100000"),
    ("materials.al6061.E", True, "a valid number"),
])
def test_a_material_no_material_has(field, value, words):
    msg = _first_error(SMGDesign, _with(field, value))
    assert msg.startswith(field + ": ") and words in msg, msg


def test_the_bounds_keep_every_real_material():
    """Gel-like to diamond-like moduli and aerogel- to osmium-like densities validate."""
    for e, rho in ((2e3, 1.2), (7e4, 1070.0), (1.2e12, 22_590.0), (69e9, 2700.0)):
        d = _with("materials.al6061.E", e, _with("materials.al6061.rho", rho))
        assert SMGDesign.model_validate(d).materials["al6061"].E == e


def test_the_other_formats_are_as_strict():
    delta = delta_preset().model_dump(mode="json")
    msg = _first_error(DeltaDesign, _with("geometry.upper_arm", "0.35", delta))
    assert msg.startswith("geometry.upper_arm: Input should be a valid number"), msg
    desc = as_description(any_preset("orthoglide-reference")).model_dump(mode="json")
    name = next(iter(desc["parameters"]))
    msg = _first_error(RobotDescription, _with(f"parameters.{name}", True, desc))
    assert msg.startswith(f"parameters.{name}: Input should be a valid number"), msg
    mats = [k for k, m in desc["materials"].items() if m["kind"] == "isotropic"]
    msg = _first_error(RobotDescription, _with(f"materials.{mats[0]}.E", 1e30, desc))
    assert msg.startswith(f"materials.{mats[0]}.E: ") and "less than or equal to" in msg, msg


@pytest.fixture
def client(tmp_path):
    return TestClient(create_app(Settings(db_url=f"sqlite:///{tmp_path / 'runs.sqlite'}")), base_url="http://127.0.0.1")


def test_the_api_refuses_them_naming_the_field(client):
    cases = [
        ("/evaluate", {"preset": "reference", "poses": [[True, 0, 0.991, 0]]}, "poses.0.0"),
        ("/evaluate", {"preset": "reference", "cycle": "5"}, "cycle"),
        ("/evaluate", {"preset": "reference", "frequencies": "yes"}, "frequencies"),
        ("/cycle", {"design": REF, "samples": "5"}, "samples"),
        ("/evaluate", {"design": _with("materials.al6061.E", 1e20)}, "design.materials.al6061.E"),
        ("/cycle", {"design": _with("materials.al6061.E", 1e20), "samples": 3}, "design.materials.al6061.E"),
        ("/draw", {"design": REF, "pose": [0.3, 0, "0.991", 0]}, "pose.2"),
    ]
    for route, body, field in cases:
        r = client.post(route, json=body)
        assert r.status_code == 422, (route, body, r.text)
        assert r.json()["error"]["field"] == field, (route, r.json())


def _strict_json(text: str):
    def refuse(name):
        raise AssertionError(f"{name} in the CLI's JSON")
    return json.loads(text, parse_constant=refuse)


def test_the_cli_json_is_strict_json(tmp_path, capsys):
    """An unreachable pose: its values come out null, never NaN."""
    assert main(["stiffness", "reference", "--pose", "5,0,0.9,0", "--json"]) == 0
    out = _strict_json(capsys.readouterr().out)
    res = out["results"][0]
    assert res["reachable"] is False and res["K"] is None and res["kappa_t"] is None
    assert res["theta"]["I"] == [None] * 4
    path = tmp_path / "stiff.json"
    path.write_text(json.dumps(_with("materials.al6061.E", 1e20)))
    assert main(["frequencies", str(path)]) == 2
    assert "materials.al6061.E" in capsys.readouterr().err


@pytest.mark.parametrize("fmt,field,value,words", [
    ("smg", "geometry.l2", 1e300, "less than or equal to 100"),
    ("smg", "geometry.l3", 1e-300, "greater than or equal to 0.000001"),
    ("smg", "geometry.l2", 1e-10, "greater than or equal to 0.000001"),
    ("smg", "geometry.l0", 101.0, "less than or equal to 100"),
    ("smg", "geometry.a1", -1e300, "greater than or equal to -100"),
    ("smg", "geometry.w_II", 1e5, "less than or equal to 100"),
    ("smg", "distal.spacing", 1e300, "less than or equal to 100"),
    ("smg", "distal.members.0.offset", 1e300, "less than or equal to 100"),
    ("delta", "geometry.forearm", 1e300, "less than or equal to 100"),
    ("delta", "geometry.upper_arm", 1e-300, "greater than or equal to 0.000001"),
    ("delta", "geometry.tool_offset", -500.0, "greater than or equal to -100"),
    ("delta", "geometry.platform_radius", 1e200, "less than or equal to 100"),
])
def test_a_length_no_robot_has(fmt, field, value, words, tmp_path, capsys):
    """Link lengths 1 µm to 100 m, offsets within 100 m (a 10³⁰⁰ m link had reached NumPy's overflow
    warnings on stderr; a 10⁻³⁰⁰ m one its division by zero): refused naming the field, nothing else
    printed."""
    model, base = (SMGDesign, REF) if fmt == "smg" else (DeltaDesign, delta_preset().model_dump(mode="json"))
    msg = _first_error(model, _with(field, value, base))
    assert msg.startswith(field + ": ") and words in msg, msg
    path = tmp_path / "far.json"
    path.write_text(json.dumps(_with(field, value, base)))
    assert main(["stiffness", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {field}: ") and "Warning" not in err and len(err.splitlines()) == 1, err


def test_the_length_bounds_keep_small_and_large_robots():
    """A 1 mm Delta (a micro-robot's scale) and a 50 m SMG validate; their limits are inclusive."""
    delta = delta_preset().model_dump(mode="json")
    small = copy.deepcopy(delta)
    for k in ("base_radius", "upper_arm", "forearm", "bar_spacing", "platform_radius"):
        small["geometry"][k] = delta["geometry"][k] * 1e-3
    assert DeltaDesign.model_validate(small).geometry.upper_arm == delta["geometry"]["upper_arm"] * 1e-3
    big = copy.deepcopy(REF)
    for k in ("l0", "l2", "l3"):
        big["geometry"][k] = 50.0
    big["geometry"]["a1"] = -100.0
    assert SMGDesign.model_validate(big).geometry.l2 == 50.0
    assert SMGDesign.model_validate(_with("geometry.l3", 1e-6)).geometry.l3 == 1e-6


@pytest.mark.parametrize("field,value", [("distal.members.0.section.diameter", 1e10),
                                         ("distal.members.0.section.diameter", 10.5)])
def test_a_section_larger_than_ten_metres(field, value):
    """(a 10¹⁰ m bar had left the stiffness unresolved: "a mechanism", and frequencies of 0 Hz)"""
    msg = _first_error(SMGDesign, _with(field, value))
    assert msg.startswith(field + ": Input should be less than or equal to 10"), msg


def test_an_analysis_whose_cycle_cannot_be_evaluated_says_where_and_why(tmp_path, capsys):
    """(`smg analyze` had answered "All-NaN slice encountered"); nothing is written."""
    path = tmp_path / "far.json"
    path.write_text(json.dumps(_with("reference_pose.x", 10.0)))
    assert main(["analyze", str(path), "--out", str(tmp_path / "out"), "--samples", "8"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: design 'mcgill-smg-prototype': the cycle cannot be analysed at t = 0.0000 s (sample 1 "
                   "of 8): reference pose unreachable by limb I"]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
