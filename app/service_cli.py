"""`smg serve`, `smg worker` and the client commands `smg submit`, `smg status`, `smg download`.

`serve` runs the API (uvicorn) and N worker processes against one database, restarting a
worker process that dies, and a reaper that returns runs with expired leases to the
queue.  More workers, on this machine or another, join with `smg worker --db URL`.
"""

from __future__ import annotations

import json
import logging
import multiprocessing as mp
import os
import signal
import threading
import urllib.error
import urllib.request

__all__ = ["serve", "client_request"]

log = logging.getLogger("smg.serve")


def _worker_main(db_url, lease_seconds):  # a worker process
    from .worker import worker_loop

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    worker_loop(db_url, lease_seconds)


def serve(db_url: str | None, workers: int, host: str, port: int, lease_seconds: float) -> int:
    import uvicorn

    from .api import Settings, create_app
    from .storage import open_store

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    settings = Settings.from_env(db_url)
    store = open_store(settings.db_url)  # creates / upgrades the schema once, before the workers start
    ctx = mp.get_context("spawn")
    procs: list = [None] * workers
    stop = threading.Event()

    def supervise():
        while not stop.is_set():
            for i, p in enumerate(procs):
                if p is None or not p.is_alive():
                    if p is not None:
                        log.warning("worker process %s exited (%s): restarting", p.pid, p.exitcode)
                    procs[i] = ctx.Process(target=_worker_main, args=(settings.db_url, lease_seconds), daemon=True)
                    procs[i].start()
            try:
                n = store.reap()
                if n:
                    log.warning("reaper: %d run(s) with an expired lease back in the queue", n)
            except Exception:  # the database may be busy: try again next round
                log.exception("reaper")
            stop.wait(min(1.0, lease_seconds / 2))

    sup = threading.Thread(target=supervise, daemon=True)
    sup.start()

    def _exit(signum, _frame):  # uvicorn restores this handler and re-raises the signal on shutdown
        raise SystemExit(128 + signum)

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, _exit)
    try:
        uvicorn.run(create_app(settings, store), host=host, port=port, log_level="info")
    finally:
        stop.set()
        sup.join(timeout=5)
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
        except json.JSONDecodeError:
            return e.code, {"error": {"message": payload.decode(errors="replace")}}
    except urllib.error.URLError as e:
        raise ConnectionError(f"cannot reach {server}: {e.reason}") from None

