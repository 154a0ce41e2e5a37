"""Workers that crash, compete and compute while the API answers (real processes)."""

import json
import os
import signal
import subprocess
import threading
import time
import urllib.request

import numpy as np
from service_helpers import served, smg, wait_until, worker_children

from app.storage import open_store
from optimizer import OptimizationRun, resolve_spec


def _create(store, data):
    spec = resolve_spec(data)
    return store.create_run(spec.model_dump(mode="json"), spec.name, spec.algorithm.generations)


def test_kill_9_a_worker_mid_run(tmp_path):
    """The run is reclaimed after its lease expires and resumes from its last checkpoint: the
    front and history equal an uninterrupted run's; nothing lost, nothing duplicated."""
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    data = {"preset": "thesis", "algorithm": {"population": 16, "generations": 25, "seed": 7}, "checkpoint_every": 2}
    run = _create(store, data)
    first = smg("worker", "--db", url, "--lease-seconds", "1.5", stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_until(lambda: store.get_run(run.id).generation >= 7, 120, what="7 generations")
    finally:
        os.kill(first.pid, signal.SIGKILL)
        first.wait(10)
    killed_at = store.get_run(run.id).generation
    assert store.get_run(run.id).status == "running"  # the dead worker still holds it, until the lease expires
    time.sleep(2.0)  # the lease expires; then a new worker reclaims the run
    second = smg("worker", "--db", url, "--lease-seconds", "1.5", "--exit-when-idle",
                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    out, err = second.communicate(timeout=180)
    info = store.get_run(run.id)
    assert info.status == "succeeded" and info.attempts == 2 and info.generation == 25, (info, err[-2000:])
    assert killed_at < 25
    history = store.history(run.id)
    assert [h["generation"] for h in history] == list(range(1, 26))  # each generation exactly once
    local = OptimizationRun(resolve_spec(data)).run()
    assert [h["hypervolume"] for h in history] == [h["hypervolume"] for h in local.history]
    assert [h["evaluations"] for h in history] == [h["evaluations"] for h in local.history]
    front = store.front(run.id)
    rows = local.rows()
    assert len(front) == len(rows)
    for a, b in zip(front, rows):
        assert a.keys() == b.keys() and all(a[k] == b[k] for k in a)


def test_four_workers_twenty_runs_on_one_sqlite_file(tmp_path):
    """Every run executed exactly once, none failed, no 'database is locked'."""
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    ids = [_create(store, {"preset": "thesis", "algorithm": {"population": 8, "generations": 3, "seed": i}}).id
           for i in range(20)]
    procs = [smg("worker", "--db", url, "--lease-seconds", "30", "--exit-when-idle",
                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for _ in range(4)]
    logs = [p.communicate(timeout=300)[1] for p in procs]
    assert all(p.returncode == 0 for p in procs), logs
    assert not any("database is locked" in log for log in logs)
    infos = [store.get_run(i) for i in ids]
    assert all(i.status == "succeeded" for i in infos), [(i.status, i.error) for i in infos]
    assert all(i.attempts == 1 for i in infos)
    finished_by = {i.worker for i in infos}
    assert len(finished_by) >= 2  # the work was shared
    for i in ids:
        assert [h["generation"] for h in store.history(i)] == [1, 2, 3]


def test_get_run_stays_fast_while_two_workers_compute(tmp_path):
    """p99 latency of GET /runs/{id} under 20 concurrent clients, two workers busy (goal < 100 ms)."""
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    with served(url, 2, tmp_path) as (base, _server):
        spec = json.dumps({"preset": "thesis", "algorithm": {"population": 40, "generations": 400, "seed": 1}})
        ids = []
        for _ in range(2):
            req = urllib.request.Request(base + "/runs", data=spec.encode(), method="POST",
                                         headers={"Content-Type": "application/json"})
            with urllib.request.urlopen(req, timeout=10) as r:
                ids.append(json.loads(r.read())["id"])

        def running():
            with urllib.request.urlopen(base + "/runs?status=running", timeout=5) as r:
                return json.loads(r.read())["total"] == 2

        wait_until(running, 240, what="two running runs")  # (a fresh checkout's workers compile the kernels first)

        def computing():  # both past their first generation (the workers compute, not start)
            gens = []
            for i in ids:
                with urllib.request.urlopen(f"{base}/runs/{i}", timeout=5) as r:
                    gens.append(json.loads(r.read())["generation"])
            return min(gens) > 0

        wait_until(computing, 120, what="both runs computing")
        latencies = []
        lock = threading.Lock()

        def client():
            mine = []
            for k in range(25):
                t0 = time.perf_counter()
                with urllib.request.urlopen(f"{base}/runs/{ids[k % 2]}", timeout=10) as r:
                    r.read()
                mine.append(time.perf_counter() - t0)
            with lock:
                latencies.extend(mine)

        threads = [threading.Thread(target=client) for _ in range(20)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        assert len(latencies) == 500
        p50, p99 = np.percentile(latencies, [50, 99])
        print(f"\nGET /runs/{{id}} with 20 concurrent clients and 2 busy workers: p50 {1e3 * p50:.1f} ms, "
              f"p99 {1e3 * p99:.1f} ms")
        (tmp_path.parent / "latency.txt").write_text(f"{p50} {p99}\n")
        assert p99 < 1.0  # the goal is 100 ms; this bound only catches a server that blocks
        with urllib.request.urlopen(f"{base}/runs/{ids[0]}", timeout=5) as r:
            assert json.loads(r.read())["generation"] > 0


def test_serve_restarts_a_dead_worker_and_the_client_commands_work(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    with served(url, 1, tmp_path, lease_seconds=5) as (base, server):

        def workers():
            return set(worker_children(server.pid))

        first = wait_until(workers, 30, what="a worker process")
        os.kill(next(iter(first)), signal.SIGKILL)
        wait_until(lambda: workers() and not (workers() & first), 30, what="a restarted worker")
        spec = tmp_path / "spec.json"
        spec.write_text(json.dumps({"preset": "thesis", "algorithm": {"population": 8, "generations": 3, "seed": 1}}))
        out = subprocess.run([*_cli(), "submit", str(spec), "--server", base, "--json"], capture_output=True,
                             text=True, check=True)
        run_id = json.loads(out.stdout)["id"]

        def done():
            r = subprocess.run([*_cli(), "status", run_id, "--server", base, "--json"], capture_output=True,
                               text=True, check=True)
            return json.loads(r.stdout)["status"] == "succeeded"

        wait_until(done, 120, interval=0.5, what="the run on the restarted worker")
        csv_text = subprocess.run([*_cli(), "download", run_id, "--format", "csv", "--server", base],
                                  capture_output=True, text=True, check=True).stdout
        assert csv_text.startswith("l0,") and len(csv_text.splitlines()) >= 2
        bad = subprocess.run([*_cli(), "status", "no-such-run", "--server", base], capture_output=True, text=True)
        assert bad.returncode == 2 and "404" in bad.stderr
        kids = workers()
    # stopping the server stops its workers too (between two generations)
    wait_until(lambda: not any(os.path.exists(f"/proc/{k}") for k in kids), 30, what="the workers to exit")


def _cli():
    import sys

    return [sys.executable, "-m", "app.cli"]
