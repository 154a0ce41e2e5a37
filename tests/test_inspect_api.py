"""The design studio's endpoints (app/routes/inspect.py): the objective library, a run's base
design, a design's drawing (POST /draw) and its stiffness and lowest frequency along the test
cycle (POST /cycle).

The POSTs are guarded like every mutating endpoint: JSON only (415), same origin only (403),
the API token when one is configured (401); a bad design is a 422 naming the field."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from fastapi.testclient import TestClient

from app.api import Settings, create_app
from app.storage import open_store
from model.robot.description import RobotDescription
from model.robots import any_preset, as_description, design_from_data, frequencies, stiffness
from optimizer import resolve_spec
from optimizer.spec import OBJECTIVES, QUANTITY_MODES

SVG = "{http://www.w3.org/2000/svg}"
PAYLOAD = '<script>window.__pwned=1</script><img src=x onerror="window.__pwned=1">'


@pytest.fixture
def service(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    return TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url), store)), store


def _error(r, status: int) -> dict:
    assert r.status_code == status, (r.status_code, r.text[:500])
    body = r.json()
    assert set(body) == {"error"} and set(body["error"]) == {"message", "field"}, body
    assert "\n" not in body["error"]["message"]
    return body["error"]


def members_of(design) -> int:
    """Flexible members counted from the structure: a `member` joint is one, a Π-joint or a
    spatial parallelogram one per entry of its `members`."""
    desc = as_description(design)
    return sum(1 if j.kind == "member" else len(j.members) for j in desc.joints if j.kind in ("member", "Pi", "SPi"))


def data(name: str) -> dict:
    return any_preset(name).to_interchange()


def test_objectives_list_the_library(service):
    client, _ = service
    r = client.get("/objectives")
    assert r.status_code == 200
    got = r.json()["objectives"]
    assert set(got) == set(OBJECTIVES)
    for name, (unit, sense) in OBJECTIVES.items():
        assert got[name]["unit"] == unit
        assert got[name]["sense"] == ("max" if sense > 0 else "min")
        assert got[name]["modes"] == list(QUANTITY_MODES[name])
    assert got["kappa_t"]["thesis"] and not got["peak_power"]["thesis"]
    assert "/objectives" in client.get("/openapi.json").json()["paths"]


@pytest.mark.parametrize("name, count", [("reference", 12), ("delta-reference", 9), ("orthoglide-reference", 6)])
def test_draw_answers_the_svg_with_one_member_element_per_member(service, name, count):
    client, _ = service
    r = client.post("/draw", json={"design": data(name)})
    assert r.status_code == 200, r.text[:300]
    assert r.headers["content-type"].split(";")[0] == "image/svg+xml"
    assert "sandbox" in r.headers["content-security-policy"]
    root = ET.fromstring(r.text)
    assert root.tag == f"{SVG}svg"
    members = [e for e in root.iter() if "member" in (e.get("class") or "").split()]
    assert len(members) == members_of(any_preset(name)) == count
    assert not [e for e in root.iter() if e.tag in (f"{SVG}script", f"{SVG}foreignObject", f"{SVG}style")]
    assert not [k for e in root.iter() for k in e.attrib if k.lower().startswith("on") or k == "style"]


def test_draw_at_a_pose_and_out_of_reach(service):
    client, _ = service
    r = client.post("/draw", json={"design": data("delta-reference"), "pose": [0.05, 0.0, 0.8]})
    assert r.status_code == 200 and "x = 50.0 mm" in r.text
    e = _error(client.post("/draw", json={"design": data("delta-reference"), "pose": [5.0, 5.0, 5.0]}), 422)
    assert e["field"] == "pose"
    e = _error(client.post("/draw", json={"design": data("delta-reference"), "pose": [0, 0]}), 422)
    assert e["field"] == "pose"


def test_draw_escapes_names(service):
    client, _ = service
    d = data("delta-reference")
    d["name"] = PAYLOAD
    r = client.post("/draw", json={"design": d})
    assert r.status_code == 200
    root = ET.fromstring(r.text)
    assert any(e.text.startswith(PAYLOAD + ": ") for e in root.iter(f"{SVG}title"))
    assert not [e for e in root.iter() if e.tag.split("}")[-1] in ("script", "img")]


def test_bad_designs_are_422_naming_the_field(service):
    client, _ = service
    smg = data("reference")
    smg["geometry"]["l0"] = "long"
    for path in ("/draw", "/cycle"):
        e = _error(client.post(path, json={"design": smg}), 422)
        assert e["field"] == "design.geometry.l0" and e["message"].startswith("design.geometry.l0: "), e
        e = _error(client.post(path, json={"design": {"robot": "hexapod"}}), 422)
        assert e["field"] == "design.robot"
        e = _error(client.post(path, json={"design": [1, 2]}), 422)
        assert e["field"] == "design"
        e = _error(client.post(path, json={"pose": [0, 0, 0.8]}), 422)
        assert e["field"] == "design"
        e = _error(client.post(path, json={"design": data("reference"), "extra": 1}), 422)
        assert e["field"] == "extra"
        e = _error(client.post(path, content=b'{"design": {"name": NaN}}', headers={"content-type":
                                                                                    "application/json"}), 422)


def test_posts_need_json_the_same_origin_and_the_token(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url, token="s3cret")))
    auth = {"Authorization": "Bearer s3cret"}
    body = {"design": data("delta-reference"), "samples": 3}
    for path in ("/draw", "/cycle"):
        b = body if path == "/cycle" else {"design": body["design"]}
        e = _error(client.post(path, content=b"design=1", headers={"content-type": "text/plain", **auth}), 415)
        assert e["field"] == "content-type"
        e = _error(client.post(path, json=b, headers={"origin": "http://evil.example", **auth}), 403)
        assert e["field"] == "origin"
        e = _error(client.post(path, json=b, headers={"sec-fetch-site": "cross-site", **auth}), 403)
        e = _error(client.post(path, json=b), 401)
        assert e["field"] == "authorization"
        assert client.post(path, json=b, headers={"origin": "http://127.0.0.1", **auth}).status_code == 200
        # the checks come before the body is looked at
        _error(client.post(path, content=b"{not json", headers={"content-type": "text/plain", **auth}), 415)
        _error(client.post(path, content=b"{not json", headers={"content-type": "application/json"}), 401)


@pytest.mark.parametrize("name", ["reference", "delta-reference"])
def test_cycle_is_the_models_stiffness_and_lowest_frequency(service, name):
    client, _ = service
    r = client.post("/cycle", json={"design": data(name), "samples": 21})
    assert r.status_code == 200, r.text[:300]
    got = r.json()
    assert set(got) >= {"t", "kappa_t", "kappa_r", "frequency", "design"}
    design = any_preset(name)
    res, freq = stiffness(design, cycle=21), frequencies(design, cycle=21)
    assert len(got["t"]) == 21 and got["t"][0] == 0.0 and got["t"][-1] == pytest.approx(0.5)
    assert np.allclose(got["kappa_t"], res.kappa_t[0], rtol=1e-9)
    assert np.allclose(got["kappa_r"], res.kappa_r[0], rtol=1e-9)
    assert np.allclose(got["frequency"], freq.frequencies_hz[0, :, 0], rtol=1e-9)
    assert got["design"] == design.name and got["reason"] == [None] * 21
    far = data(name)
    far["reference_pose"]["x"] = 10.0  # the whole cycle out of reach: null values, each with its reason
    got = client.post("/cycle", json={"design": far, "samples": 3}).json()
    assert got["kappa_t"] == got["frequency"] == [None] * 3
    want = stiffness(design_from_data(far), cycle=3).reason[0]
    assert got["reason"] == [str(w) for w in want] and all("reach" in w for w in got["reason"])
    e = _error(client.post("/cycle", json={"design": data(name), "samples": 202}), 422)
    assert e["field"] == "samples"
    e = _error(client.post("/cycle", json={"design": data(name), "samples": 1}), 422)
    assert e["field"] == "samples"


def test_base_design_of_runs(service):
    client, store = service
    thesis = resolve_spec({"preset": "thesis", "algorithm": {"population": 8, "generations": 2}})
    delta = resolve_spec({"preset": "delta", "algorithm": {"population": 8, "generations": 2}})
    general = resolve_spec({"preset": "orthoglide", "algorithm": {"population": 8, "generations": 2}})
    for spec, base in ((thesis, "reference"), (delta, "delta-reference"), (general, "orthoglide-reference")):
        run = store.create_run(spec.model_dump(mode="json"), spec.name, 2)
        r = client.get(f"/runs/{run.id}/base-design")
        assert r.status_code == 200, r.text[:300]
        got = r.json()
        assert got["run"] == run.id and got["design"] == any_preset(base).to_interchange()
        assert got["name"] == any_preset(base).name
        kinds = {c["column"]: c for c in got["columns"]}
        objectives = [c["column"] for c in got["columns"] if c["kind"] == "objective"]
        assert len(objectives) == len(spec.objectives)
        for c in objectives:
            assert kinds[c]["unit"] == OBJECTIVES[kinds[c]["name"]][0]
        if spec.by_variables:
            assert [c["column"] for c in got["columns"] if c["kind"] == "variable"] == \
                [v.label for v in spec.design_space.variables]
        else:
            assert objectives == ["kappa_t", "kappa_r"] and kinds["l0"]["unit"] == "m"
            assert kinds["theta2_deg"]["unit"] == "deg" and kinds["mass_kg"]["unit"] == "kg"
        # what the studio does with it: the base design evaluates along the cycle
        assert client.post("/cycle", json={"design": got["design"], "samples": 3}).status_code == 200
    assert isinstance(any_preset("orthoglide-reference"), RobotDescription)
    e = _error(client.get("/runs/nope/base-design"), 404)
    assert e["field"] == "run_id"
    broken = store.create_run({"name": PAYLOAD, "objectives": [{"name": PAYLOAD}]}, "broken", 2)
    e = _error(client.get(f"/runs/{broken.id}/base-design"), 422)
    assert e["field"] == "spec"
