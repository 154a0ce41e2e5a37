"""The REST API with a SQLite store and an in-process worker."""

import json

import numpy as np
import pytest
from fastapi.testclient import TestClient
from service_helpers import TINY

from app.api import Settings, create_app
from app.storage import open_store
from app.worker import work_once, worker_id
from optimizer import OptimizationRun, resolve_spec


@pytest.fixture
def service(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    app = create_app(Settings(db_url=url, max_evaluations=50_000, max_queued=3, max_request_bytes=20_000), store)
    return TestClient(base_url="http://127.0.0.1", app=app), store


def test_submit_execute_and_download(service):
    client, store = service
    r = client.post("/runs", json=TINY)
    assert r.status_code == 201
    run_id = r.json()["id"]
    assert r.json()["url"] == f"/runs/{run_id}" and client.get(f"/runs/{run_id}").json()["status"] == "queued"
    assert work_once(store, worker_id(), 10.0) == "succeeded"
    info = client.get(f"/runs/{run_id}").json()
    assert info["status"] == "succeeded" and info["generation"] == 3 and info["evaluations"] > 0
    assert info["started_at"] and info["finished_at"] and info["progress"] == 1.0
    front = client.get(f"/runs/{run_id}/front").json()["front"]
    local = OptimizationRun(resolve_spec(TINY)).run().rows()
    assert [row["l0"] for row in front] == [row["l0"] for row in local]  # the worker's front is the run's
    csv_text = client.get(f"/runs/{run_id}/front?format=csv")
    assert csv_text.headers["content-type"].startswith("text/csv") and csv_text.text.startswith("l0,")
    hist = client.get(f"/runs/{run_id}/history").json()["history"]
    assert [h["generation"] for h in hist] == [1, 2, 3]
    png = client.get(f"/runs/{run_id}/pareto.png")
    assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"
    with client.stream("GET", f"/runs/{run_id}/events") as s:
        text = "".join(s.iter_text())
    assert "event: progress" in text and "event: end" in text and '"status": "succeeded"' in text


def test_listing_cancel_delete(service):
    client, store = service
    ids = [client.post("/runs", json=TINY).json()["id"] for _ in range(3)]
    assert client.get("/runs").json()["total"] == 3
    page = client.get("/runs?limit=2&offset=0").json()
    assert len(page["runs"]) == 2 and page["total"] == 3
    assert client.post(f"/runs/{ids[0]}/cancel", json={}).json()["status"] == "cancelled"
    assert client.get("/runs?status=cancelled").json()["total"] == 1
    assert client.get("/runs?status=queued").json()["total"] == 2
    assert client.delete(f"/runs/{ids[1]}").status_code == 204
    assert client.get(f"/runs/{ids[1]}").status_code == 404
    assert client.delete(f"/runs/{ids[1]}").status_code == 404


def test_cancel_is_honoured_between_generations(service):
    client, store = service
    spec = dict(TINY, algorithm={"population": 8, "generations": 50, "seed": 1})
    run_id = client.post("/runs", json=spec).json()["id"]
    claim = store.claim("w", 10.0)
    store.request_cancel(run_id)
    from app.worker import execute_claim

    assert execute_claim(store, claim, "w", 0.3) == "cancelled"
    assert client.get(f"/runs/{run_id}").json()["status"] == "cancelled"


def test_errors_and_limits(service):
    client, _ = service
    bad = client.post("/runs", json={"preset": "thesis", "algorithm": {"population": 2}})
    assert bad.status_code == 422 and bad.json()["error"]["field"] == "algorithm.population"
    assert client.post("/runs", json={"preset": "nope"}).json()["error"]["field"] == "preset"
    big = client.post("/runs", json={"preset": "thesis"})  # 100 × 1000 > the 50 000 limit set here
    assert big.status_code == 422 and "exceeds" in big.json()["error"]["message"]
    assert client.post("/runs", content=b"{not json", headers={"content-type": "application/json"}).status_code == 422
    huge = client.post("/runs", content=b" " * 30_000, headers={"content-type": "application/json"})
    assert huge.status_code == 413
    for _ in range(3):
        assert client.post("/runs", json=TINY).status_code == 201
    full = client.post("/runs", json=TINY)
    assert full.status_code == 429 and "queue is full" in full.json()["error"]["message"]
    assert client.get("/runs/nope").status_code == 404 and client.get("/runs/nope/front").status_code == 404
    assert client.get("/runs?status=bogus").status_code == 422
    assert client.get("/runs?limit=100000").status_code == 422


def test_token_required_on_mutating_endpoints(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url, token="s3cret")))
    r = client.post("/runs", json=TINY)
    assert r.status_code == 401 and r.json()["error"]["field"] == "authorization"
    ok = client.post("/runs", json=TINY, headers={"Authorization": "Bearer s3cret"})
    assert ok.status_code == 201
    run_id = ok.json()["id"]
    assert client.post(f"/runs/{run_id}/cancel", json={}).status_code == 401
    assert client.delete(f"/runs/{run_id}", headers={"Authorization": "Bearer wrong"}).status_code == 401
    assert client.get(f"/runs/{run_id}").status_code == 200  # reading needs no token


def test_evaluate_presets_health_page(service):
    client, _ = service
    r = client.post("/evaluate", json={"preset": "reference", "poses": [[0.3, 0, 0.991, 0], [0.3, 0, 2.5, 0]]})
    assert r.status_code == 200
    res = r.json()["results"]
    from model import evaluate_stiffness, preset

    ref = evaluate_stiffness(preset())
    assert np.allclose(res[0]["K"], ref.K[0, 0]) and len(res[0]["frequencies_hz"]) == 20
    assert res[1]["reachable"] is False and res[1]["reason"]
    bad = client.post("/evaluate", json={"design": {"geometry": {}}})
    assert bad.status_code == 422 and bad.json()["error"]["field"].startswith("design.")
    assert client.post("/evaluate", json={"poses": [[1, 2]]}).status_code == 422
    assert "thesis" in client.get("/presets").json()["runs"]
    assert client.get("/health").json()["status"] == "ok"
    page = client.get("/")
    assert page.status_code == 200 and "<svg" in page.text and '<script src="/static/app.js"' in page.text
    script = client.get("/static/app.js").text
    assert "fetch(" in script and "://" not in script.replace("http://www.w3.org/2000/svg", "")  # nothing external
    schema = client.get("/openapi.json").json()
    assert "/runs/{run_id}/front" in schema["paths"]


def test_schema_upgrade_keeps_an_existing_database(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    run = store.create_run(resolve_spec(TINY).model_dump(mode="json"), "keep", 3)
    again = open_store(url)  # upgrading an up-to-date database is a no-op and keeps the data
    assert again.get_run(run.id).name == "keep"
    with again.engine.connect() as c:
        assert c.exec_driver_sql("select version_num from alembic_version").scalar() == "0002"
        assert c.exec_driver_sql("pragma journal_mode").scalar() == "wal"
    assert json.loads(json.dumps(again.spec(run.id)))["algorithm"]["population"] == 8


def test_a_stopping_worker_hands_its_run_back(service):
    client, store = service
    spec = dict(TINY, algorithm={"population": 8, "generations": 6, "seed": 1}, checkpoint_every=1)
    run_id = client.post("/runs", json=spec).json()["id"]
    calls = {"n": 0}

    def stop_after_two():
        calls["n"] += 1
        return calls["n"] > 2

    assert work_once(store, "w1", 10.0, stop_after_two) == "released"
    info = client.get(f"/runs/{run_id}").json()
    assert info["status"] == "queued" and info["generation"] == 2
    assert work_once(store, "w2", 10.0) == "succeeded"  # resumed from the checkpoint
    hist = client.get(f"/runs/{run_id}/history").json()["history"]
    local = OptimizationRun(resolve_spec(spec)).run()
    assert [h["hypervolume"] for h in hist] == [h["hypervolume"] for h in local.history]


def test_a_run_that_cannot_execute_fails_with_its_reason(service):
    """A base design with FE matrix sections has fixed member lengths: the thesis design space
    cannot vary them.  The spec is valid, the run fails, and says why."""
    from model import preset
    from model.springs import beam_stiffness_local

    client, store = service
    design = preset().to_interchange()
    k6 = beam_stiffness_local(0.3, 1e7, 1e3, 1e3, 1e3)[6:, 6:].tolist()
    for m in design["distal"]["members"]:
        m["section"] = {"kind": "matrix", "stiffness": k6, "length": 0.3, "mass_per_length": 0.3}
    run_id = client.post("/runs", json=dict(TINY, base_design=design)).json()["id"]
    assert work_once(store, worker_id(), 10.0) == "failed"
    info = client.get(f"/runs/{run_id}").json()
    assert info["status"] == "failed" and "matrix sections" in info["error"]


def test_a_run_that_cannot_start_is_refused_not_queued(service):
    """An SMG base design (and a Delta's) whose reference pose is out of reach (its objectives could
    not be normalised), and a discrete space too small for the population: 422 naming the field, and
    nothing queued (these had been accepted, then failed in the worker after storing a front)."""
    client, _ = service
    ref = json.loads(open(__file__.replace("tests/test_service_api.py", "model/data/reference-design.json")).read())
    ref["reference_pose"]["x"] = 10.0
    r = client.post("/runs", json=dict(TINY, base_design=ref))
    assert r.status_code == 422, r.text
    assert r.json()["error"]["message"].startswith("base_design: the base design's reference pose cannot be evaluated")
    from model.delta import delta_preset

    far = delta_preset().model_dump(mode="json")
    far["reference_pose"]["x"] = 10.0
    r = client.post("/runs", json={"preset": "delta", "robot": far, "algorithm": {"population": 4, "generations": 2}})
    assert r.status_code == 422, r.text
    assert "reference_pose" in r.json()["error"]["message"]  # the Delta's own validation says so first
    small = {"preset": "delta", "algorithm": {"population": 4, "generations": 2, "seed": 1},
             "design_space": {"variables": [{"path": "geometry.upper_arm", "choices": [0.3, 0.35]}]}}
    r = client.post("/runs", json=small)
    assert r.status_code == 422 and "they make 2 designs, fewer than the population of 4" in r.text
    assert client.get("/runs").json()["total"] == 0
    assert client.post("/runs", json=TINY).status_code == 201
