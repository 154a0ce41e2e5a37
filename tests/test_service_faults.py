"""The service under faults, as real processes: oversized streamed bodies, a server killed
with SIGKILL, a run that kills its worker, racing clients, a worker out of memory."""

from __future__ import annotations

import http.client
import json
import os
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor

from service_helpers import TINY, alive, rss_mb, served, wait_until, worker_children

from app.storage import open_store
from optimizer import resolve_spec


def _request(base: str, method: str, path: str, body=None) -> tuple[int, dict | None]:
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(base + path, data=data, method=method,
                                 headers={"Content-Type": "application/json"} if data is not None else {})
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            payload = r.read()
            return r.status, json.loads(payload) if payload else None
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def test_a_chunked_50_mb_body_is_refused_without_the_memory(tmp_path):
    """No Content-Length: the bytes are counted as they arrive, the 413 comes in the
    documented JSON, and the server does not buffer what it refused."""
    with served(f"sqlite:///{tmp_path / 'runs.sqlite'}", 0, tmp_path) as (base, proc):
        _request(base, "POST", "/evaluate", {"preset": "reference"})  # warm: the model is imported
        before = rss_mb(proc.pid)
        port = int(base.rsplit(":", 1)[1])
        for path in ("/evaluate", "/runs"):
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
            chunks = (b" " * 65536 for _ in range(800))  # 52 MB
            conn.request("POST", path, body=chunks, headers={"Content-Type": "application/json"},
                         encode_chunked=True)
            r = conn.getresponse()
            assert r.status == 413, path
            assert json.loads(r.read())["error"]["message"] == "request body too large"
            conn.close()
        assert rss_mb(proc.pid) - before < 50, (before, rss_mb(proc.pid))
        assert _request(base, "GET", "/health")[0] == 200


def test_workers_stop_within_seconds_of_a_sigkill_of_their_server(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    spec = resolve_spec(dict(TINY, algorithm={"population": 8, "generations": 100_000, "seed": 1}))
    run = store.create_run(spec.model_dump(mode="json"), "long", spec.algorithm.generations)
    with served(url, 2, tmp_path, lease_seconds=2.0) as (_base, proc):
        def two_workers():
            found = worker_children(proc.pid)
            return found if len(found) == 2 else None

        workers = wait_until(two_workers, 60, what="two workers")
        wait_until(lambda: store.get_run(run.id).generation >= 2, 60, what="the run to start")
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        t0 = time.monotonic()
        wait_until(lambda: not any(alive(w) for w in workers), 10, what="the orphaned workers to stop")
        print(f"workers gone {time.monotonic() - t0:.2f} s after the server's SIGKILL")
    time.sleep(3)  # the run's lease expires: a new server's workers can resume it
    assert store.get_run(run.id).status in ("queued", "running")


def test_an_orphaned_worker_exits_whatever_its_threads_wait_on():
    """The safety net: a worker whose main thread is stuck (here asleep for a minute) exits with
    status 3 about two seconds after its server is gone."""
    code = ("import threading, time\n"
            "from app.worker import _exit_when_orphaned\n"
            "t0 = time.monotonic()\n"
            "threading.Thread(target=_exit_when_orphaned, args=(lambda: time.monotonic() - t0 > 0.5,),"
            " daemon=True).start()\n"
            "time.sleep(60)\n")
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    took = time.monotonic() - t0
    assert proc.returncode == 3, proc.stderr[-2000:]
    assert 2.5 <= took < 10, took


def test_a_poison_run_is_failed_after_max_attempts_and_the_next_run_completes(tmp_path):
    """Each time a worker runs the poison run it is killed (as the OOM killer would); the run is
    failed after SMG_MAX_ATTEMPTS=2 with that reason, and the run queued behind it completes."""
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    long = resolve_spec(dict(TINY, algorithm={"population": 8, "generations": 100_000, "seed": 1}))
    poison = store.create_run(long.model_dump(mode="json"), "poison", long.algorithm.generations)
    good = store.create_run(resolve_spec(TINY).model_dump(mode="json"), "good", 3)
    killed = set()
    with served(url, 1, tmp_path, lease_seconds=1.5, env={"SMG_MAX_ATTEMPTS": "2"}):
        def kill_the_poison_runner():
            info = store.get_run(poison.id)
            if info.status == "running" and info.worker:
                pid = int(info.worker.rsplit("-", 2)[1])
                if pid not in killed and alive(pid):
                    os.kill(pid, signal.SIGKILL)
                    killed.add(pid)
            return info.status == "failed"

        wait_until(kill_the_poison_runner, 120, interval=0.2, what="the poison run to be failed")
        wait_until(lambda: store.get_run(good.id).status == "succeeded", 120, what="the good run")
    info = store.get_run(poison.id)
    assert len(killed) == 2 and info.attempts == 2, (killed, info)
    assert "not retried" in info.error and "2 times" in info.error


def test_200_cancel_and_delete_races_over_http_give_no_5xx(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    spec = resolve_spec(TINY).model_dump(mode="json")
    ids = [store.create_run(spec, f"race-{i}", 3).id for i in range(100)]
    with served(url, 0, tmp_path) as (base, _proc):
        jobs = [("POST", f"/runs/{i}/cancel", {}) for i in ids] + [("DELETE", f"/runs/{i}", None) for i in ids]
        jobs = [j for pair in zip(jobs[:100], jobs[100:]) for j in pair]  # cancel and delete side by side
        with ThreadPoolExecutor(8) as pool:
            statuses = list(pool.map(lambda j: _request(base, *j)[0], jobs))
    assert len(statuses) == 200 and all(s in (200, 204, 404) for s in statuses), sorted(set(statuses))
    assert statuses.count(204) == 100


def test_the_queue_limit_holds_for_concurrent_http_clients(tmp_path):
    with served(f"sqlite:///{tmp_path / 'runs.sqlite'}", 0, tmp_path, env={"SMG_MAX_QUEUED": "10"}) as (base, _):
        with ThreadPoolExecutor(8) as pool:
            statuses = list(pool.map(lambda _: _request(base, "POST", "/runs", TINY)[0], range(40)))
        assert statuses.count(201) == 10 and statuses.count(429) == 30, statuses
        assert _request(base, "GET", "/runs?status=queued")[1]["total"] == 10


def test_a_run_too_large_for_the_workers_memory_fails_as_a_run(tmp_path):
    """Under a 1 GB address-space limit a population of 9 000 (pymoo's 9 000 × 9 000 distance
    matrix alone is 648 MB) fails with an out-of-memory reason; the same worker then runs
    the next run to its end."""
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    big = resolve_spec(dict(TINY, algorithm={"population": 9_000, "generations": 2, "seed": 1}))
    big_run = store.create_run(big.model_dump(mode="json"), "big", 2)
    good = store.create_run(resolve_spec(TINY).model_dump(mode="json"), "good", 3)
    code = ("from app.worker import worker_loop; "
            f"worker_loop({url!r}, 10.0, exit_when_idle=True, nice=0, memory_mb=1024)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    info = store.get_run(big_run.id)
    assert info.status == "failed" and info.error.startswith("out of memory"), info
    assert store.get_run(good.id).status == "succeeded"


def test_workers_exit_mid_generation_when_their_server_is_killed(tmp_path):
    """Generations of several seconds: the orphaned workers do not wait for the end of one."""
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    spec = resolve_spec({"preset": "thesis", "algorithm": {"population": 1000, "generations": 50, "seed": 1},
                         "evaluation": {"samples": 300},
                         "objectives": [{"name": "frequency", "mode": "cycle_min"}, {"name": "mass"}]})
    run = store.create_run(spec.model_dump(mode="json"), "slow", spec.algorithm.generations)
    with served(url, 1, tmp_path, lease_seconds=3.0) as (_base, proc):
        wait_until(lambda: store.get_run(run.id).status == "running", 60, what="the run to start")
        wait_until(lambda: store.get_run(run.id).generation >= 1, 120, what="a first generation")
        t_gen = time.monotonic()
        wait_until(lambda: store.get_run(run.id).generation >= 2, 120, what="a second generation")
        generation_s = time.monotonic() - t_gen
        worker = worker_children(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        t0 = time.monotonic()
        wait_until(lambda: not any(alive(w) for w in worker), 10, what="the orphaned worker to exit")
        gone_s = time.monotonic() - t0
    print(f"a generation takes {generation_s:.1f} s; the worker was gone {gone_s:.2f} s after the kill")
    assert gone_s < min(2.5, generation_s)
