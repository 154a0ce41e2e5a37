"""Workers: claim a run, execute it generation by generation, survive crashes.

A worker claims the oldest queued run (or one whose lease expired), resumes it from its
last checkpoint if it has one, and after every generation writes the progress, the
history record and the current front (and every `checkpoint_every` generations the
checkpoint) in one transaction, renewing its lease.  A heartbeat thread renews the lease
in between and notices a cancel request, honoured between generations.  An exception
fails the run with its message; losing the lease (another worker reclaimed the run)
stops this worker's work on it silently.
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import threading
import uuid

from optimizer import OptimizationRun, RunSpec

from .files import json_safe
from .storage.store import RunStore, open_store

__all__ = ["worker_id", "execute_claim", "work_once", "worker_loop"]

log = logging.getLogger("smg.worker")


def worker_id() -> str:
    return f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"


def _front_rows(run: OptimizationRun) -> list[dict]:
    return json_safe(run.result().rows())


def execute_claim(store: RunStore, claim, worker: str, lease_seconds: float, should_stop=None) -> str:
    """Run a claimed run to its end (or cancel, failure, lost lease, or `should_stop()`, when
    the run goes back to the queue); returns the outcome."""
    run_id = claim.run.id
    stop = threading.Event()
    keep = {"ok": True}

    def beat():
        while not stop.wait(max(lease_seconds / 3, 0.05)):
            if not store.heartbeat(run_id, worker, lease_seconds):
                keep["ok"] = False

    hb = threading.Thread(target=beat, daemon=True)
    hb.start()
    try:
        if claim.checkpoint is not None:
            run = OptimizationRun.from_state(claim.checkpoint)
        else:
            run = OptimizationRun(RunSpec.model_validate(claim.spec))
        every = run.spec.checkpoint_every
        while not run.done:
            if should_stop is not None and should_stop():
                store.release(run_id, worker)
                return "released"
            if not keep["ok"]:
                info = store.get_run(run_id)
                if info is not None and info.cancel_requested and info.worker == worker:
                    store.finish(run_id, worker, "cancelled")
                    return "cancelled"
                return "lost"
            rec = run.step()
            ckpt = run.state() if (run.generation % every == 0 or run.done) else None
            if not store.record_generation(run_id, worker, lease_seconds, rec, _front_rows(run), ckpt):
                return "lost"
        store.finish(run_id, worker, "succeeded")
        return "succeeded"
    except Exception as e:  # the run fails, the worker goes on
        log.exception("run %s failed", run_id)
        store.finish(run_id, worker, "failed", f"{type(e).__name__}: {e}")
        return "failed"
    finally:
        stop.set()
        hb.join(timeout=5)


def work_once(store: RunStore, worker: str, lease_seconds: float, should_stop=None) -> str | None:
    """Claim and execute one run; None when the queue is empty."""
    claim = store.claim(worker, lease_seconds)
    if claim is None:
        return None
    return execute_claim(store, claim, worker, lease_seconds, should_stop)


def worker_loop(db_url: str | None = None, lease_seconds: float = 30.0, poll_seconds: float = 0.5,
                max_runs: int | None = None, exit_when_idle: bool = False, nice: int = 10) -> int:
    """Work until SIGTERM/SIGINT (or `max_runs` runs, or an empty queue with exit_when_idle).

    nice: the worker lowers its own scheduling priority by this much, so that an API
    process on the same machine keeps answering while the workers compute.
    """
    if nice:
        try:
            os.nice(nice)
        except (AttributeError, OSError):
            pass
    store = open_store(db_url)
    me = worker_id()
    stopping = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        try:
            signal.signal(sig, lambda *_: stopping.set())
        except ValueError:  # not the main thread
            pass
    done = 0
    while not stopping.is_set():
        outcome = work_once(store, me, lease_seconds, stopping.is_set)
        if outcome is None:
            if exit_when_idle:
                break
            stopping.wait(poll_seconds)
            continue
        if outcome == "released":
            break
        done += 1
        log.info("worker %s: run finished: %s", me, outcome)
        if max_runs is not None and done >= max_runs:
            break
    return done

