"""`smg serve`, `smg worker` and the client commands `smg submit`, `smg status`, `smg download`.

`serve` runs the API (uvicorn) and N worker processes against one database, restarting a
worker process that dies (after a pause that doubles, up to a minute, while they keep
dying young), and a reaper that returns runs with expired leases to the queue (or fails
them after `max_attempts`).  The workers stop when `serve` dies, even by SIGKILL.  More
workers, on this machine or another, join with `smg worker --db URL`.

Process titles (``ps``, ``top``): the server is ``smg serve HOST:PORT``, each worker
``smg worker <id>`` (the id the runs it holds record); see `app.worker.set_process_title`.
"""

from __future__ import annotations

import json
import logging
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
import urllib.error
import urllib.request

__all__ = ["serve", "client_request"]

log = logging.getLogger("smg.serve")


def _worker_main(settings, lease_seconds, parent_pid):  # a worker process
    from .worker import worker_loop

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    logging.getLogger("alembic").setLevel(logging.WARNING)
    worker_loop(settings.db_url, lease_seconds, max_attempts=settings.max_attempts, parent_pid=parent_pid,
                memory_mb=settings.worker_memory_mb, dask_scheduler=settings.dask_scheduler)


class _Slot:
    """One worker process of `serve` and its restart pause."""

    YOUNG, FIRST, CAP = 10.0, 1.0, 60.0

    def __init__(self):
        self.proc, self.started, self.pause, self.next_start = None, 0.0, 0.0, 0.0

    def died(self, now: float) -> None:
        young = now - self.started < self.YOUNG
        self.pause = min(max(self.pause * 2, self.FIRST), self.CAP) if young else 0.0
        self.next_start = now + self.pause


def serve(db_url: str | None, workers: int, host: str, port: int, lease_seconds: float) -> int:
    """`smg serve`: the API on `host`:`port` and `workers` worker processes on one store, until
    SIGTERM or SIGINT; 2 (and one line on stderr) for a bad setting or an unusable database."""
    import uvicorn
    from pydantic import ValidationError

    from .api import create_app
    from .settings import Settings
    from .storage import StorageUnavailable, open_store
    from .worker import set_process_title

    set_process_title(f"smg serve {host}:{port}", "smg serve")
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    logging.getLogger("alembic").setLevel(logging.WARNING)  # the schema check is not news
    try:
        settings = Settings.from_env(db_url)
        store = open_store(settings.db_url)  # creates / upgrades the schema once, before the workers start
    except ValidationError as e:
        err = e.errors()[0]
        print(f"error: SMG_{'_'.join(map(str, err['loc'])).upper()}: {err['msg']}", file=sys.stderr, flush=True)
        return 2
    except (StorageUnavailable, ValueError) as e:
        print(f"error: {e}", file=sys.stderr, flush=True)
        return 2
    ctx = mp.get_context("spawn")
    slots = [_Slot() for _ in range(workers)]
    stop = threading.Event()

    def supervise():
        while not stop.is_set():
            now = time.monotonic()
            for slot in slots:
                p = slot.proc
                if p is not None and not p.is_alive():
                    slot.died(now)
                    log.warning("worker process %s exited (%s): restarting in %.0f s", p.pid, p.exitcode, slot.pause)
                    slot.proc = p = None
                if p is None and now >= slot.next_start:
                    slot.proc = ctx.Process(target=_worker_main, args=(settings, lease_seconds, os.getpid()),
                                            daemon=True, name="smg worker")
                    slot.proc.start()
                    slot.started = now
            try:
                n = store.reap(settings.max_attempts)
                if n:
                    log.warning("reaper: %d run(s) with an expired lease back in the queue", n)
            except StorageUnavailable as e:  # try again next round
                log.warning("reaper: %s", e)
            stop.wait(min(1.0, lease_seconds / 2))

    sup = threading.Thread(target=supervise, daemon=True)
    sup.start()

    def _exit(signum, _frame):  # uvicorn restores this handler and re-raises the signal on shutdown
        raise SystemExit(128 + signum)

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, _exit)
    try:
        uvicorn.run(create_app(settings, store), host=host, port=port, log_level="info",
                    limit_concurrency=settings.max_connections, timeout_keep_alive=5)
    finally:
        stop.set()
        sup.join(timeout=5)
        procs = [slot.proc for slot in slots]
        for p in procs:  # workers stop between two generations and hand their runs back
            if p is not None and p.is_alive():
                p.terminate()
        for p in procs:
            if p is not None:
                p.join(timeout=15)
                if p.is_alive():
                    p.kill()
                    p.join(timeout=5)
    return 0


def client_request(server: str, method: str, path: str, body=None, token: str | None = None, raw: bool = False):
    """One request to a running server: (status, parsed JSON or bytes)."""
    url = server.rstrip("/") + path
    if body is None and method == "POST":
        body = {}
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(url, data=data, method=method)
    if data is not None:
        req.add_header("Content-Type", "application/json")
    token = token or os.environ.get("SMG_API_TOKEN")
    if token:
        req.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(req, timeout=60) as resp:
            payload = resp.read()
            return resp.status, (payload if raw else json.loads(payload or b"null"))
    except urllib.error.HTTPError as e:
        payload = e.read()
        try:
            return e.code, json.loads(payload)
        except (json.JSONDecodeError, UnicodeDecodeError):
            return e.code, {"error": {"message": f"a non-JSON answer ({len(payload)} bytes): is {server} an "
                                                 "smg-design service?"}}
    except urllib.error.URLError as e:
        raise ConnectionError(f"cannot reach {server}: {e.reason}") from None

