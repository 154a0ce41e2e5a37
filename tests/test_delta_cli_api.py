"""The Delta through every door a user has: `smg stiffness`, `smg frequencies` and
`POST /evaluate`, checked against the independent OpenSees model; bad designs and poses
answered in one line naming the field."""

import copy
import json

import numpy as np
import pytest
from fastapi.testclient import TestClient
from reference import delta_opensees as fe
from test_delta_vs_opensees import REFERENCE, scaled_error

from app.api import Settings, create_app
from app.cli import main
from app.storage import open_store


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_smg_stiffness_reads_a_delta_file_and_negative_coordinates(capsys):
    rc, out, err = _run(capsys, "stiffness", str(REFERENCE), "--pose", "0,0,0.75", "--pose", "-0.05,0.1,0.8",
                        "--json")
    assert rc == 0, err
    doc = json.loads(out)
    design = json.loads(REFERENCE.read_text())
    assert doc["design"] == "delta-reference" and len(doc["results"]) == 2
    for row, p in zip(doc["results"], [(0, 0, 0.75), (-0.05, 0.1, 0.8)]):
        assert row["reachable"] and row["reason"] is None and row["kappa_t"] > 0 and row["kappa_r"] > 0
        assert scaled_error(np.array(row["K"]), fe.cartesian_stiffness(design, p)) < 1e-6
        assert np.allclose(row["theta"], fe.inverse_kinematics(design, p)[0], atol=1e-12)
    assert abs(doc["results"][0]["theta_deg"][0] - 18.55) < 0.005  # DELTA.md §2


def test_smg_frequencies_gives_the_24_frequencies(capsys):
    rc, out, err = _run(capsys, "frequencies", "delta-reference", "--pose", "-0.05,0.1,0.8", "--json")
    assert rc == 0, err
    row = json.loads(out)
    assert len(row["frequencies_hz"]) == 24 and row["frequencies_hz"] == sorted(row["frequencies_hz"])
    f_fe = fe.natural_frequencies(json.loads(REFERENCE.read_text()), (-0.05, 0.1, 0.8), n=6)
    assert np.max(np.abs(np.array(row["frequencies_hz"][:6]) - f_fe) / f_fe) < 1e-4


@pytest.mark.parametrize("mutate, words", [
    (lambda d: d["geometry"].pop("forearm"), "geometry.forearm"),
    (lambda d: d["upper_arm"]["section"].update(material="steel"), "upper_arm.section.material"),
    (lambda d: d.update(robot="scara"), "robot"),
    (lambda d: d["geometry"].update(upper_arm=-0.1), "geometry.upper_arm"),
    (lambda d: d["bodies"].pop("elbow"), "bodies.elbow"),
])
def test_bad_delta_designs_are_one_line_errors_naming_the_field(capsys, tmp_path, mutate, words):
    d = json.loads(REFERENCE.read_text())
    mutate(d)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    rc, _, err = _run(capsys, "stiffness", str(path), "--pose", "0,0,0.75")
    assert rc == 2 and err.count("\n") == 1 and err.startswith("error: ") and words in err, err


def test_a_delta_pose_with_a_rotation_is_refused(capsys):
    rc, _, err = _run(capsys, "stiffness", "delta-reference", "--pose", "0,0,0.75,0.2")
    assert rc == 2 and "fourth value must be 0" in err
    assert _run(capsys, "stiffness", "delta-reference", "--pose", "0,0,0.75,0")[0] == 0
    rc, _, err = _run(capsys, "stiffness", "reference", "--pose", "0.3,0,0.991")
    assert rc == 2 and "x,y,z,phi" in err  # an SMG pose keeps its angle


def test_post_evaluate_accepts_a_delta(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url), open_store(url)))
    design = json.loads(REFERENCE.read_text())
    r = client.post("/evaluate", json={"design": design, "poses": [[0.1, 0, 0.8], [0, 0, 1.6]]})
    assert r.status_code == 200, r.text
    res = r.json()["results"]
    assert scaled_error(np.array(res[0]["K"]), fe.cartesian_stiffness(design, (0.1, 0, 0.8))) < 1e-6
    assert len(res[0]["frequencies_hz"]) == 24 and res[1]["reachable"] is False and res[1]["reason"]
    assert client.post("/evaluate", json={"preset": "delta-reference"}).json()["results"][0]["reachable"]
    bad = client.post("/evaluate", json={"preset": "delta-reference", "poses": [[0, 0, 0.75, 0.3]]})
    assert bad.status_code == 422 and bad.json()["error"]["field"] == "poses"
    broken = copy.deepcopy(design)
    broken["geometry"]["forearm"] = "long"
    e = client.post("/evaluate", json={"design": broken}).json()["error"]
    assert e["field"] == "design.geometry.forearm"
    assert "delta-reference" in client.get("/presets").json()["designs"]


def test_smg_analyze_writes_the_cycle_analyses_of_a_delta_and_a_description(capsys, tmp_path):
    import csv

    for name in ("delta-reference", "orthoglide-reference"):
        out = tmp_path / name
        rc, text, err = _run(capsys, "analyze", name, "--out", str(out), "--samples", "21", "--json")
        assert rc == 0, err
        summary = json.loads(text)
        assert {p.name for p in out.iterdir()} == {"analysis.json", "cycle.csv", "cycle.png", "frequencies.png",
                                                   "stiffness.png", "torques.png"}
        efforts = summary["peak_actuator_effort"]
        assert len(efforts) == 3 and all(v > 0 for v in efforts.values())
        rows = list(csv.DictReader((out / "cycle.csv").open()))
        assert len(rows) == 21 and summary["all_poses_ok"]
        kt = [float(r["kappa_t"]) for r in rows]
        assert summary["kappa_t_min_N"] == pytest.approx(min(kt), rel=1e-9)
        if name == "delta-reference":  # mirror-symmetric about x–z: both ends of the traverse equally weak
            assert kt[0] == pytest.approx(kt[10], rel=1e-9) and min(kt) == pytest.approx(kt[0], rel=1e-9)
