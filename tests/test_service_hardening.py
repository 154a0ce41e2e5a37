"""The API as a hostile but fair client meets it, in process: every error a JSON one, no
client-chosen addresses, bounded runs, forgery refused, storage faults answered with 503."""

from __future__ import annotations

import hmac
import os
import pickle
import threading

import pytest
from fastapi.testclient import TestClient
from service_helpers import TINY

from app.api import Settings, create_app
from app.storage import StorageUnavailable, open_store
from app.storage.store import CANCEL, RECORDED
from app.worker import execute_claim, failure_reason, work_once, worker_id
from optimizer import OptimizationRun, resolve_spec


@pytest.fixture
def service(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    return TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url, max_queued=50), store)), store


def _error(r, status: int) -> dict:
    assert r.status_code == status, (r.status_code, r.text[:500])
    body = r.json()
    assert set(body) == {"error"} and set(body["error"]) == {"message", "field"}, body
    return body["error"]


# -- what a spec may not say --------------------------------------------------------------
def test_a_spec_naming_a_cluster_address_is_refused(service):
    client, store = service
    e = _error(client.post("/runs", json=dict(TINY, evaluation={"dask_scheduler": "tcp://127.0.0.1:9999"})), 422)
    assert e["field"].startswith("evaluation") and "server's configuration" in e["message"]
    assert store.count("queued") == 0


@pytest.mark.parametrize("patch, field", [
    ({"design_space": {"kind": "thesis+constructions", "proximal": {"size": [0.05, 0.01]}}}, "design_space.proximal"),
    ({"design_space": {"kind": "thesis+constructions", "distal": {"wall": [-0.002, 0.004]}}}, "design_space.distal"),
    ({"design_space": {"kind": "thesis+constructions", "distal": {"members": [0, 3]}}}, "design_space.distal"),
    ({"design_space": {"kind": "thesis+constructions", "distal": {"ply_material": "unobtainium"}}}, "distal"),
    ({"design_space": {"l0": [0.5, "1e999"]}}, "design_space.l0"),
    ({"hypervolume_reference": ["1e999", 0.0]}, "hypervolume_reference"),
    ({"preset": []}, "preset"),
    ({"preset": {"a": 1}}, "preset"),
])
def test_bounds_and_values_that_would_fail_late_are_refused_at_once(service, patch, field):
    """("1e999" stands for the JSON number 1e999, which Python reads as infinity.)"""
    import json

    client, store = service
    body = json.dumps({**TINY, **patch}).replace('"1e999"', "1e999")
    e = _error(client.post("/runs", content=body, headers={"content-type": "application/json"}), 422)
    assert field in (e["field"] or "") + e["message"], e
    assert store.count("queued") == 0


def test_non_standard_and_deep_json_are_refused_with_json(service):
    client, _ = service
    headers = {"content-type": "application/json"}
    for body in (b'{"preset": "thesis", "hypervolume_reference": [NaN, 0]}', b'{"a": Infinity}'):
        assert "not a JSON number" in _error(client.post("/runs", content=body, headers=headers), 422)["message"]
    deep = b"[" * 100_000 + b"]" * 100_000
    assert "nested" in _error(client.post("/runs", content=deep, headers=headers), 422)["message"]
    deep_obj = b'{"preset": "thesis", "name": ' + b'{"a": ' * 5000 + b"1" + b"}" * 5000 + b"}"
    assert "nested" in _error(client.post("/runs", content=deep_obj, headers=headers), 422)["message"]
    assert "nested" in _error(client.post("/evaluate", content=deep, headers=headers), 422)["message"]
    parsable = b'{"preset": "thesis", "name": ' + b"[" * 100 + b"]" * 100 + b"}"  # json.loads copes; we refuse
    assert "64 levels" in _error(client.post("/runs", content=parsable, headers=headers), 422)["message"]
    assert "UTF-8" in _error(client.post("/runs", content=b'{"name": "\xff"}', headers=headers), 422)["message"]
    _error(client.post("/runs", content=b"{not json", headers=headers), 422)


def test_evaluate_refuses_unknown_fields_and_empty_poses(service):
    client, _ = service
    e = _error(client.post("/evaluate", json={"preset": "reference", "pose": [[0.3, 0, 0.991, 0]]}), 422)
    assert e["field"] == "pose"
    assert _error(client.post("/evaluate", json={"poses": []}), 422)["field"] == "poses"
    inf = b'{"poses": [[0.3, 0, 1e999, 0]]}'
    e = _error(client.post("/evaluate", content=inf, headers={"content-type": "application/json"}), 422)
    assert e["field"].startswith("poses")


def test_routes_that_do_not_exist_answer_in_the_documented_shape(service):
    client, _ = service
    assert _error(client.get("/nope"), 404)["message"] == "no such route"
    assert "method" in _error(client.put("/runs"), 405)["message"]
    _error(client.get("/runs/x/front?format=xml"), 422)


# -- memory and evaluations bounded at submission -----------------------------------------
@pytest.mark.parametrize("patch, field", [
    ({"algorithm": {"population": 100_000, "generations": 1}}, "algorithm.population"),
    ({"preset": "thesis-cycle", "evaluation": {"samples": 10_000, "chunk": 2_000},
      "algorithm": {"population": 2_000}}, "evaluation.samples"),
    ({"preset": "thesis", "evaluation": {"chunk": 100_000, "samples": 1_000}, "algorithm": {"population": 20_000,
      "generations": 1}, "objectives": [{"name": "frequency", "mode": "cycle_min"}]}, "evaluation.samples"),
])
def test_a_run_too_large_for_a_worker_is_refused_at_submission(service, patch, field):
    client, store = service
    e = _error(client.post("/runs", json=patch), 422)
    assert e["field"] == field and "MB" in e["message"] and "limit" in e["message"], e
    assert store.count("queued") == 0


# -- forgery and tokens -------------------------------------------------------------------
def test_cross_site_requests_are_refused(service):
    client, store = service
    import json

    body = json.dumps(TINY)
    assert _error(client.post("/runs", content=body, headers={"content-type": "text/plain"}), 415)["field"] \
        == "content-type"
    form = client.post("/runs", data={"preset": "thesis"})
    _error(form, 415)
    _error(client.post("/runs", content=body), 415)  # no content type at all
    evil = {"content-type": "application/json", "origin": "http://evil.example"}
    assert _error(client.post("/runs", content=body, headers=evil), 403)["field"] == "origin"
    run_id = client.post("/runs", json=TINY).json()["id"]
    _error(client.post(f"/runs/{run_id}/cancel", headers={"origin": "http://evil.example"}, json={}), 403)
    _error(client.post(f"/runs/{run_id}/cancel"), 415)
    _error(client.delete(f"/runs/{run_id}", headers={"origin": "null"}), 403)
    _error(client.delete(f"/runs/{run_id}", headers={"sec-fetch-site": "cross-site"}), 403)
    assert store.count("queued") == 1
    same = {"content-type": "application/json", "origin": "http://127.0.0.1"}
    assert client.post("/runs", content=body, headers=same).status_code == 201


def test_the_token_is_compared_in_constant_time_and_only_as_a_bearer(tmp_path, monkeypatch):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url, token="s3cret")))
    calls = []
    real = hmac.compare_digest
    monkeypatch.setattr(hmac, "compare_digest", lambda a, b: calls.append((a, b)) or real(a, b))
    assert _error(client.post("/runs", json=TINY, headers={"X-API-Token": "s3cret"}), 401)["field"] == "authorization"
    _error(client.post("/runs", json=TINY, headers={"Authorization": "Bearer s3cre"}), 401)
    _error(client.post("/runs", json=TINY, headers={"Authorization": "Basic s3cret"}), 401)
    assert client.post("/runs", json=TINY, headers={"Authorization": "Bearer s3cret"}).status_code == 201
    assert (b"s3cret", b"s3cret") in calls


# -- queue limit, cancel, races, CSV ------------------------------------------------------
def test_the_queue_limit_holds_under_concurrency(tmp_path):
    store = open_store(f"sqlite:///{tmp_path / 'runs.sqlite'}")
    spec = resolve_spec(TINY).model_dump(mode="json")
    results = []

    def submit():
        try:
            results.append(store.create_run(spec, "r", 3, max_queued=5).id)
        except Exception as e:  # noqa: BLE001 - QueueFull expected
            results.append(type(e).__name__)

    threads = [threading.Thread(target=submit) for _ in range(24)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert store.count("queued") == 5 and results.count("QueueFull") == 19


def test_a_cancel_is_honoured_at_the_end_of_the_current_generation(service):
    """With a lease of a minute the heartbeat never runs: the generation's own write says cancel."""
    client, store = service
    spec = dict(TINY, algorithm={"population": 8, "generations": 40, "seed": 1})
    run_id = client.post("/runs", json=spec).json()["id"]
    claim = store.claim("w", 60.0)
    real = store.record_generation
    seen = []

    def record(run, worker, lease, rec, front, ckpt=None):
        out = real(run, worker, lease, rec, front, ckpt)
        seen.append(out)
        if rec["generation"] == 2:
            store.request_cancel(run)
        return out

    store.record_generation = record
    assert execute_claim(store, claim, "w", 60.0) == "cancelled"
    assert seen == [RECORDED, RECORDED, CANCEL]
    info = client.get(f"/runs/{run_id}").json()
    assert info["status"] == "cancelled" and info["generation"] == 3


def test_cancel_and_delete_racing_never_give_a_500(service):
    client, store = service
    spec = resolve_spec(TINY).model_dump(mode="json")
    statuses = []
    for _ in range(40):
        run_id = store.create_run(spec, "race", 3).id
        out = {}

        def cancel(run_id=run_id, out=out):
            out["c"] = client.post(f"/runs/{run_id}/cancel", json={}).status_code

        def delete(run_id=run_id, out=out):
            out["d"] = client.delete(f"/runs/{run_id}").status_code

        threads = [threading.Thread(target=cancel), threading.Thread(target=delete)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        statuses.append((out["c"], out["d"]))
    assert all(c in (200, 404) and d == 204 for c, d in statuses), statuses


def test_an_empty_front_downloads_as_csv_with_its_header(service):
    client, _ = service
    run_id = client.post("/runs", json=TINY).json()["id"]
    text = client.get(f"/runs/{run_id}/front?format=csv").text
    assert text.splitlines() == [text.splitlines()[0]] and text.startswith("l0,theta2_deg,")
    assert "kappa_t" in text.splitlines()[0].split(",") and "sii" in text


def test_the_empty_front_header_is_the_header_of_a_real_front(service):
    from optimizer.evaluation import front_columns

    for data in (TINY, dict(TINY, preset="constructions", algorithm={"population": 8, "generations": 2})):
        spec = resolve_spec(data)
        rows = OptimizationRun(spec).run().rows()
        assert rows and front_columns(spec) == [c for c in rows[0] if c != "design"], data.get("preset")


# -- storage faults -----------------------------------------------------------------------
def test_a_read_only_database_answers_503_in_json_and_health_says_so(tmp_path):
    path = tmp_path / "runs.sqlite"
    rw = open_store(f"sqlite:///{path}")
    rw.create_run(resolve_spec(TINY).model_dump(mode="json"), "kept", 3)
    url = f"sqlite:///file:{path}?mode=ro&uri=true"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url), open_store(url)))
    e = _error(client.post("/runs", json=TINY), 503)
    assert "readonly" in e["message"] and "INSERT" not in e["message"]
    _error(client.get("/health"), 503)
    assert client.get("/runs").json()["total"] == 1  # reading still works


def test_a_deleted_database_file_is_noticed(tmp_path):
    path = tmp_path / "runs.sqlite"
    url = f"sqlite:///{path}"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url), open_store(url)))
    assert client.get("/health").status_code == 200
    for f in tmp_path.glob("runs.sqlite*"):
        os.remove(f)
    assert "deleted" in _error(client.post("/runs", json=TINY), 503)["message"]
    assert "deleted" in _error(client.get("/health"), 503)["message"]


def test_a_transient_storage_fault_does_not_fail_the_run(service):
    """The disk is full for two generations' writes: the worker waits and retries; the run
    completes and equals an uninterrupted one."""
    client, store = service
    data = dict(TINY, algorithm={"population": 8, "generations": 5, "seed": 3})
    run_id = client.post("/runs", json=data).json()["id"]
    real = store.record_generation
    faults = {"left": 2}

    def flaky(*args, **kwargs):
        if faults["left"] and args[3]["generation"] == 2:
            faults["left"] -= 1
            raise StorageUnavailable("the run store is unavailable: database or disk is full")
        return real(*args, **kwargs)

    store.record_generation = flaky
    assert work_once(store, "w", 10.0) == "succeeded"
    assert faults["left"] == 0
    hist = client.get(f"/runs/{run_id}/history").json()["history"]
    local = OptimizationRun(resolve_spec(data)).run()
    assert [h["hypervolume"] for h in hist] == [h["hypervolume"] for h in local.history]


def test_run_errors_say_what_failed_without_internals():
    from sqlalchemy.exc import OperationalError

    class Thing:
        pass

    e = ValueError(f"cannot use {Thing()} here")
    assert "0x…" in failure_reason(e) and "0x7" not in failure_reason(e)
    sql = OperationalError("INSERT INTO runs (id) VALUES (?)", ("x",), Exception("disk I/O error"))
    from app.storage.store import _reason

    assert _reason(sql) == "disk I/O error"
    assert "out of memory" in failure_reason(MemoryError())
    assert "/site-packages/" not in failure_reason(FileNotFoundError("/usr/lib/python3/site-packages/x/y.py"))


def test_a_tampered_checkpoint_is_refused_without_running_it(service, tmp_path):
    client, store = service
    spec = dict(TINY, algorithm={"population": 8, "generations": 6, "seed": 1})
    run_id = client.post("/runs", json=spec).json()["id"]
    marker = tmp_path / "pwned"

    class Exploit:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    claim = store.claim("planter", 10.0)
    rec = {"generation": 1, "evaluations": 8, "hypervolume": 0.0}
    assert store.record_generation(claim.run.id, "planter", 10.0, rec, [], pickle.dumps(Exploit())) == RECORDED
    assert store.release(claim.run.id, "planter")
    assert work_once(store, worker_id(), 10.0) == "failed"
    assert not marker.exists()
    info = client.get(f"/runs/{run_id}").json()
    assert info["status"] == "failed" and "checkpoint" in info["error"], info


def test_a_run_that_keeps_killing_its_worker_is_failed_and_the_queue_moves_on(tmp_path):
    """A claim whose lease runs out without a finish is what a worker that died leaves: after
    max_attempts such claims the run is failed with the reason, and the next run is served."""
    import time

    store = open_store(f"sqlite:///{tmp_path / 'runs.sqlite'}")
    spec = resolve_spec(TINY).model_dump(mode="json")
    poison = store.create_run(spec, "poison", 3)
    good = store.create_run(spec, "good", 3)
    for attempt in (1, 2, 3):
        claim = store.claim(f"doomed-{attempt}", 0.05, max_attempts=3)
        assert claim.run.id == poison.id and claim.run.attempts == attempt
        time.sleep(0.1)  # the worker "dies": its lease expires
    assert work_once(store, "w", 10.0, max_attempts=3) == "succeeded"
    info = store.get_run(poison.id)
    assert info.status == "failed" and "3 times" in info.error, info
    assert store.get_run(good.id).status == "succeeded"


def test_the_reaper_fails_a_poison_run_too(tmp_path):
    import time

    store = open_store(f"sqlite:///{tmp_path / 'runs.sqlite'}")
    poison = store.create_run(resolve_spec(TINY).model_dump(mode="json"), "poison", 3)
    for _ in range(2):
        store.claim("doomed", 0.05, max_attempts=2)
        time.sleep(0.1)
        store.reap(max_attempts=2)
    info = store.get_run(poison.id)
    assert info.status == "failed" and info.attempts == 2


def test_a_released_run_keeps_its_attempts(service):
    client, store = service
    run_id = client.post("/runs", json=TINY).json()["id"]
    for _ in range(5):
        claim = store.claim("w", 10.0, max_attempts=2)
        assert claim.run.id == run_id and store.release(run_id, "w")
    assert store.get_run(run_id).attempts == 0 and store.get_run(run_id).status == "queued"


# -- what a hostile review found next ------------------------------------------------------
def test_dns_rebinding_and_foreign_schemes_or_referers_are_refused(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url), store))
    rebound = {"host": "attacker.example:8000", "origin": "http://attacker.example:8000"}
    e = _error(client.post("/runs", json=TINY, headers=rebound), 400)
    assert e["field"] == "host" and "SMG_ALLOWED_HOSTS" in e["message"]
    _error(client.get("/runs", headers={"host": "attacker.example"}), 400)
    assert client.get("/runs", headers={"host": "localhost:8000"}).status_code == 200
    _error(client.post("/runs", json=TINY, headers={"origin": "https://127.0.0.1"}), 403)  # scheme differs
    _error(client.post("/runs", json=TINY, headers={"referer": "http://evil.example/page"}), 403)
    assert client.post("/runs", json=TINY, headers={"referer": "http://127.0.0.1/"}).status_code == 201
    named = TestClient(base_url="http://robots.example.com", app=create_app(
        Settings(db_url=url, allowed_hosts="robots.example.com"), store))
    assert named.get("/health").status_code == 200
    assert store.count("queued") == 1


def test_a_storage_outage_longer_than_the_lease_costs_no_attempt(tmp_path):
    """The reaper returns the run of a worker that could not write; that worker, alive, takes it
    back at its next write: the attempt count stays, the run goes on."""
    import time

    store = open_store(f"sqlite:///{tmp_path / 'runs.sqlite'}")
    run = store.create_run(resolve_spec(TINY).model_dump(mode="json"), "r", 3)
    claim = store.claim("alive", 0.05, max_attempts=1)
    time.sleep(0.1)  # the outage: no heartbeat reached the store
    assert store.reap(max_attempts=2) == 1 and store.get_run(run.id).status == "queued"
    rec = {"generation": 1, "evaluations": 8, "hypervolume": 0.0}
    assert store.record_generation(claim.run.id, "alive", 10.0, rec, []) == RECORDED
    info = store.get_run(run.id)
    assert info.status == "running" and info.worker == "alive" and info.attempts == 1
    # a real death still counts: the lease runs out and nobody takes the run back
    time.sleep(0.0)
    store2 = open_store(f"sqlite:///{tmp_path / 'other.sqlite'}")
    dead = store2.create_run(resolve_spec(TINY).model_dump(mode="json"), "d", 3)
    for _ in range(2):
        store2.claim("gone", 0.05, max_attempts=2)
        time.sleep(0.1)
        store2.reap(max_attempts=2)
    assert store2.get_run(dead.id).status == "failed"


@pytest.mark.parametrize("patch, field", [
    ({"preset": "thesis", "algorithm": {"population": 4000, "generations": 500},
      "evaluation": {"chunk": 2, "samples": 10000},
      "objectives": [{"name": "frequency", "mode": "cycle_min"}, {"name": "kappa_t", "mode": "cycle_min"}]},
     "evaluation.samples"),
    ({"preset": "thesis", "algorithm": {"population": 4, "generations": 500_000}}, "checkpoint_every"),
    ({"preset": "thesis", "algorithm": {"population": 1000, "generations": 2000}, "evaluation": {"samples": 64},
      "objectives": [{"name": "frequency", "mode": "cycle_min"}, {"name": "kappa_t", "mode": "cycle_min"}]},
     "algorithm.generations"),
])
def test_runs_too_long_are_refused_at_submission(service, patch, field):
    client, store = service
    e = _error(client.post("/runs", json=patch), 422)
    assert e["field"] == field, e
    assert store.count("queued") == 0


def test_integer_literals_past_pythons_limit_and_declared_oversize_bodies_answer_in_json(service):
    client, _ = service
    huge = b'{"preset": "thesis", "algorithm": {"seed": ' + b"9" * 5000 + b"}}"
    headers = {"content-type": "application/json"}
    assert "acceptable JSON" in _error(client.post("/runs", content=huge, headers=headers), 422)["message"]
    assert "acceptable JSON" in _error(client.post("/evaluate", content=huge, headers=headers), 422)["message"]
    big = b" " * 1_100_000
    r = client.post("/runs", content=big, headers=headers)
    assert r.status_code == 413 and r.headers["content-type"].startswith("application/json")
    assert r.json()["error"]["message"] == "request body too large"


def test_history_is_paged_the_store_is_bounded_and_types_are_strict(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url, max_runs=2), store))
    five = dict(TINY, algorithm={"population": 8, "generations": 5, "seed": 1})
    run_id = client.post("/runs", json=five).json()["id"]
    assert work_once(store, "w", 10.0) == "succeeded"
    page = client.get(f"/runs/{run_id}/history?offset=1&limit=2").json()
    assert page["total"] == 5 and [h["generation"] for h in page["history"]] == [2, 3]
    assert client.post("/runs", json=TINY).status_code == 201
    e = _error(client.post("/runs", json=TINY), 429)
    assert "delete" in e["message"]
    assert _error(client.post("/runs", json={"preset": "thesis", "algorithm": {"population": "40"}}), 422)["field"] \
        == "algorithm.population"


def test_docs_are_off_unless_asked_and_every_answer_carries_the_safety_headers(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url), open_store(url)))
    _error(client.get("/docs"), 404)
    r = client.get("/openapi.json")
    assert r.status_code == 200 and r.headers["x-frame-options"] == "DENY"
    assert client.get("/runs").headers["x-content-type-options"] == "nosniff"
    with_docs = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url, docs=True),
                                                                        open_store(url)))
    assert with_docs.get("/docs").status_code == 200


def test_event_streams_are_capped(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    app = create_app(Settings(db_url=url, max_streams=1), store)
    client = TestClient(base_url="http://127.0.0.1", app=app)
    run_id = client.post("/runs", json=TINY).json()["id"]
    app.state.streams = 1  # one stream open
    e = _error(client.get(f"/runs/{run_id}/events?max_seconds=1"), 429)
    assert "event streams" in e["message"]
    app.state.streams = 0
    with client.stream("GET", f"/runs/{run_id}/events?max_seconds=0.6") as s:
        assert "event: progress" in "".join(s.iter_text())
    assert app.state.streams == 0  # a finished stream frees its place


def test_a_worker_given_a_url_that_is_no_database_stops_with_one_line(tmp_path):
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "app.cli", "worker", "--db", "nonsense://x", "--exit-when-idle"],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.strip().startswith("error: the database URL")
    assert "Traceback" not in p.stderr


def test_bounds_a_rounding_apart_are_refused(service):
    client, store = service
    spec = {"preset": "thesis", "design_space": {"l0": [0.6, 0.6000000000000001]}, "algorithm": TINY["algorithm"]}
    assert "span more than rounding" in _error(client.post("/runs", json=spec), 422)["message"]


def test_health_answers_quickly_while_a_writer_holds_the_database(tmp_path):
    import sqlite3
    import time

    path = tmp_path / "runs.sqlite"
    url = f"sqlite:///{path}"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url), open_store(url)))
    assert client.get("/health").status_code == 200
    other = sqlite3.connect(path, isolation_level=None)
    other.execute("BEGIN IMMEDIATE")  # a long writer elsewhere
    try:
        t0 = time.monotonic()
        _error(client.get("/health"), 503)
        assert time.monotonic() - t0 < 10
    finally:
        other.execute("ROLLBACK")
        other.close()
    assert client.get("/health").status_code == 200


def test_a_nul_character_is_refused_before_any_store_sees_it(service):
    client, store = service
    body = b'{"preset": "thesis", "name": "a\\u0000b"}'
    assert "NUL" in _error(client.post("/runs", content=body, headers={"content-type": "application/json"}),
                           422)["message"]
    assert store.count("queued") == 0
