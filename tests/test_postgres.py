"""The store and the workers on a real PostgreSQL server (claims with FOR UPDATE SKIP LOCKED)."""

import subprocess
import threading

from fastapi.testclient import TestClient
from service_helpers import TINY, smg
from sqlalchemy import text

from app.api import Settings, create_app
from app.storage import open_store
from app.storage.store import SQLStore
from app.worker import work_once, worker_id
from optimizer import resolve_spec


def _reset(url):
    store = SQLStore(url)
    with store.engine.begin() as c:
        c.execute(text("delete from checkpoints; delete from front_members; delete from generations; "
                       "delete from runs"))
    return store


def test_api_and_worker_on_postgres(postgres_url):
    store = _reset(postgres_url)
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=postgres_url), store))
    run_id = client.post("/runs", json=TINY).json()["id"]
    assert work_once(store, worker_id(), 10.0) == "succeeded"
    assert client.get(f"/runs/{run_id}").json()["status"] == "succeeded"
    assert len(client.get(f"/runs/{run_id}/front").json()["front"]) > 0
    with store.engine.connect() as c:
        assert c.execute(text("select version_num from alembic_version")).scalar() == "0002"


def test_skip_locked_claims_do_not_wait(postgres_url):
    """While one transaction holds the oldest queued run locked, another claim takes the next."""
    store = _reset(postgres_url)
    spec = resolve_spec(TINY).model_dump(mode="json")
    first = store.create_run(spec, "first", 3)
    second = store.create_run(spec, "second", 3)
    got = {}
    with store.engine.connect() as c:
        tx = c.begin()
        c.execute(text("select id from runs where id = :i for update"), {"i": first.id})
        t = threading.Thread(target=lambda: got.setdefault("claim", store.claim("other", 10.0)))
        t.start()
        t.join(10)
        assert not t.is_alive(), "the claim waited for the lock instead of skipping it"
        tx.rollback()
    assert got["claim"].run.id == second.id


def test_four_workers_on_postgres_execute_each_run_once(postgres_url):
    store = _reset(postgres_url)
    ids = [store.create_run(resolve_spec({"preset": "thesis", "algorithm": {"population": 8, "generations": 2,
                                                                            "seed": i}}).model_dump(mode="json"),
                            f"r{i}", 2).id for i in range(12)]
    procs = [smg("worker", "--db", postgres_url, "--exit-when-idle", stdout=subprocess.DEVNULL,
                 stderr=subprocess.PIPE, text=True) for _ in range(4)]
    logs = [p.communicate(timeout=300)[1] for p in procs]
    assert all(p.returncode == 0 for p in procs), logs
    infos = [store.get_run(i) for i in ids]
    assert all(i.status == "succeeded" and i.attempts == 1 for i in infos), [(i.status, i.attempts) for i in infos]
    assert open_store(postgres_url).count("succeeded") == 12


def test_the_queue_limit_holds_under_concurrency_on_postgres(postgres_url):
    """Concurrent inserts serialise on an advisory lock: never more than max_queued."""
    from app.storage import QueueFull

    store = _reset(postgres_url)
    spec = resolve_spec(TINY).model_dump(mode="json")
    results = []

    def submit():
        try:
            store.create_run(spec, "r", 3, max_queued=4)
            results.append("ok")
        except QueueFull:
            results.append("full")

    threads = [threading.Thread(target=submit) for _ in range(16)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results.count("ok") == 4 and store.count("queued") == 4
