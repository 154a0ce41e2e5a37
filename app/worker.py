"""Workers: claim a run, execute it generation by generation, survive crashes and storage faults.

A worker claims the oldest queued run (or one whose lease expired), resumes it from its
last checkpoint if it has one, and after every generation writes the progress, the
history record and the current front (and every `checkpoint_every` generations the
checkpoint) in one transaction, renewing its lease; the same transaction tells it whether
a cancel was asked, which it honours at once (between two generations).  A heartbeat
thread renews the lease in between.

What stops a run, and how:

* an error of the run itself (an invalid spec, a refused checkpoint, out of memory under
  the worker's memory limit): the run fails with a one-line reason (no internals);
* a storage fault (database read-only, full, locked, gone): never the run's fault; the
  worker keeps the run in memory and retries with exponential backoff until the store
  answers again (or the worker is asked to stop: then the lease expires and the run is
  resumed from its checkpoint by whichever worker claims it);
* losing the lease (another worker reclaimed the run): this worker drops it silently;
* the worker's parent (`smg serve`) dying: a worker started by `serve` notices within a
  second and stops too (it would otherwise go on claiming runs beside the new server's).

Each worker process is titled ``smg worker <id>`` (`set_process_title`), the id it records
on the runs it holds (``GET /runs/{id}`` shows it as ``worker``), so that ``ps`` and ``top``
tell the workers apart and tie a run to its process.
"""

from __future__ import annotations

import functools
import logging
import os
import re
import signal
import socket
import sys
import threading
import time
import uuid

from optimizer import OptimizationRun, RunSpec
from optimizer.checkpoint import CheckpointError

from .files import json_safe
from .storage.store import CANCEL, LOST, MAX_ATTEMPTS, RunStatus, RunStore, StorageUnavailable, open_store

__all__ = ["worker_id", "execute_claim", "work_once", "worker_loop", "failure_reason", "limit_memory",
           "Backoff", "set_process_title"]

log = logging.getLogger("smg.worker")


def worker_id() -> str:
    return f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"


def _front_rows(run: OptimizationRun) -> list[dict]:
    return json_safe(run.result().rows())


def failure_reason(e: BaseException) -> str:
    """What failed, in one line, without memory addresses, file paths of the code or SQL."""
    if isinstance(e, MemoryError):
        limit = os.environ.get("SMG_WORKER_MEMORY_MB")
        return ("out of memory: the run needs more memory than this worker may use"
                + (f" ({limit} MB, SMG_WORKER_MEMORY_MB)" if limit else "")
                + "; use a smaller population, evaluation.samples or evaluation.chunk")
    if isinstance(e, CheckpointError):
        return f"the run's checkpoint was refused: {e}"
    text = (str(e).strip().splitlines() or [""])[0]
    text = re.sub(r"0x[0-9a-fA-F]{4,}", "0x…", text)
    text = re.sub(r"(/[\w.-]+){2,}/", "…/", text)
    return f"{type(e).__name__}: {text}"[:300]


class Backoff:
    """Exponential waiting between retries: 0.2 s doubling up to `cap` seconds."""

    def __init__(self, first: float = 0.2, cap: float = 5.0):
        self.first, self.cap, self.delay = first, cap, first

    def wait(self, stop: threading.Event | None = None) -> None:
        (stop.wait if stop is not None else time.sleep)(self.delay)
        self.delay = min(self.delay * 2, self.cap)

    def reset(self) -> None:
        self.delay = self.first


def _until_stored(call, should_stop, what: str):
    """`call()` retried with backoff while the store is unavailable; None if asked to stop."""
    backoff = Backoff()
    while True:
        try:
            return call()
        except StorageUnavailable as e:
            if should_stop():
                return None
            log.warning("%s: %s; retrying in %.1f s", what, e, backoff.delay)
            backoff.wait()


def execute_claim(store: RunStore, claim, worker: str, lease_seconds: float, should_stop=None, client=None,
                  orphaned=None) -> str:
    """Run a claimed run to its end (or cancel, failure, lost lease, or `should_stop()`, when
    the run goes back to the queue); returns the outcome.  `client`: a dask.distributed
    Client from the operator's configuration, or None to evaluate in this process.
    `orphaned()`: whether this worker's server is gone; then the process exits at once, even
    mid-generation (the run's lease runs out and it resumes from its checkpoint elsewhere)."""
    should_stop = should_stop or (lambda: False)
    run_id = claim.run.id
    stop = threading.Event()
    keep = {"ok": True}

    def beat():
        while not stop.wait(min(max(lease_seconds / 3, 0.05), 1.0)):
            if orphaned is not None and orphaned():
                log.warning("worker %s: the server is gone; exiting now (run %s resumes elsewhere)", worker, run_id)
                os._exit(3)
            try:
                if not store.heartbeat(run_id, worker, lease_seconds):
                    keep["ok"] = False
            except StorageUnavailable:
                pass  # the next beat, or the next generation's write, tries again

    hb = threading.Thread(target=beat, daemon=True, name=f"heartbeat-{run_id[:8]}")
    hb.start()

    def finish(status: RunStatus, error: str | None = None) -> str:
        done = _until_stored(lambda: store.finish(run_id, worker, status, error), should_stop, f"run {run_id}")
        return status if done else "lost"

    try:
        try:
            if claim.checkpoint is not None:
                run = OptimizationRun.from_state(claim.checkpoint, client=client)
            else:
                run = OptimizationRun(RunSpec.model_validate(claim.spec), client=client)
        except Exception as e:  # noqa: BLE001 - whatever the stored spec or checkpoint holds
            log.warning("run %s cannot start: %s", run_id, failure_reason(e))
            return finish(RunStatus.FAILED, failure_reason(e))
        every = run.spec.checkpoint_every
        while not run.done:
            if should_stop():
                _until_stored(lambda: store.release(run_id, worker), lambda: True, f"run {run_id}")
                return "released"
            if not keep["ok"]:
                info = _until_stored(lambda: store.get_run(run_id), should_stop, f"run {run_id}")
                if info is not None and info.cancel_requested and info.worker == worker:
                    return finish(RunStatus.CANCELLED)
                return "lost"
            rec = json_safe(run.step())
            ckpt = run.state() if (run.generation % every == 0 or run.done) else None
            front = _front_rows(run)
            outcome = _until_stored(functools.partial(store.record_generation, run_id, worker, lease_seconds, rec,
                                                      front, ckpt), should_stop, f"run {run_id}")
            if outcome in (None, LOST):
                return "lost"
            if outcome == CANCEL:
                return finish(RunStatus.CANCELLED)
        return finish(RunStatus.SUCCEEDED)
    except Exception as e:  # noqa: BLE001 - the run fails, the worker goes on
        log.warning("run %s failed: %s", run_id, failure_reason(e), exc_info=not isinstance(e, MemoryError))
        return finish(RunStatus.FAILED, failure_reason(e))
    finally:
        stop.set()
        hb.join(timeout=5)


def work_once(store: RunStore, worker: str, lease_seconds: float, should_stop=None, max_attempts: int = MAX_ATTEMPTS,
              client=None, orphaned=None) -> str | None:
    """Claim and execute one run; None when the queue is empty."""
    claim = store.claim(worker, lease_seconds, max_attempts)
    if claim is None:
        return None
    return execute_claim(store, claim, worker, lease_seconds, should_stop, client, orphaned)


def limit_memory(megabytes: int | None) -> None:
    """Cap this process's address space, so that a run too large for the machine fails as a
    run (MemoryError) instead of taking the host down."""
    if not megabytes:
        return
    import resource

    limit = int(megabytes) * 1024 * 1024
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))


def _die_with_parent() -> None:
    """Linux: SIGTERM this process when the thread that started it exits (prctl PDEATHSIG)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def set_process_title(title: str, short: str | None = None) -> None:
    """Name this process `title` in ``ps``/``top`` (its command line, /proc/<pid>/cmdline) and
    `short` (default: `title`; at most 15 bytes are kept) as its command name (/proc/<pid>/comm).

    The command line is rewritten by the `setproctitle` package; without it only the command
    name is set (Linux ``prctl(PR_SET_NAME)``).  Call it from the main thread: the command
    name is the calling thread's.  Anything unsupported is skipped silently: a title is a
    convenience, never a reason for a worker to fail."""
    try:
        import setproctitle
    except ImportError:
        pass
    else:
        setproctitle.setproctitle(title)
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(15, (short or title).encode()[:15], 0, 0, 0)  # PR_SET_NAME
    except (OSError, AttributeError):
        pass


def _dask_client(address: str | None):
    if not address:
        return None
    from distributed import Client  # optional dependency: pip install smg-design[dask]

    return Client(address)


def _warm_kernels() -> None:
    """The compiled kernels loaded (or compiled, once per installation) while the worker waits for
    its first run (a run claimed meanwhile waits for the compilation it needs, not for all of it)."""
    from model.kernels import kernels_enabled

    if not kernels_enabled():
        return
    try:
        from optimizer.warm import warm_up_runs

        log.debug("kernels ready in %.1f s", warm_up_runs())
    except Exception as e:  # a kernel that cannot compile: the runs will say so; the worker still works
        log.warning("kernels not warmed up: %s", e)


class _Pause:
    """The worker's waits: on the stop event, in slices of at most 0.25 s, each ending early when
    `should_stop()` (which also sees a signal's flag: the handler cannot set the event itself)."""

    def __init__(self, event: threading.Event, should_stop):
        self.event, self.should_stop = event, should_stop

    def wait(self, seconds: float) -> bool:
        end = time.monotonic() + seconds
        while not self.should_stop():
            left = end - time.monotonic()
            if left <= 0:
                return False
            self.event.wait(min(left, 0.25))
        return True


def _exit_when_orphaned(orphaned, grace: float = 2.0, every: float = 0.25) -> None:
    """The safety net of an orphaned worker: once its server is gone, the process exits within
    `grace` seconds whatever its other threads are waiting on (a store's lock, a long computation
    between two checks); a run it held resumes elsewhere when its lease runs out."""
    since = None
    while True:
        time.sleep(every)
        if not orphaned():
            continue
        since = time.monotonic() if since is None else since
        if time.monotonic() - since > grace:
            log.warning("the server is gone and this worker has not stopped within %.0f s: exiting now", grace)
            os._exit(3)


def worker_loop(db_url: str | None = None, lease_seconds: float = 30.0, poll_seconds: float = 0.5,
                max_runs: int | None = None, exit_when_idle: bool = False, nice: int = 10,
                max_attempts: int = MAX_ATTEMPTS, parent_pid: int | None = None, memory_mb: int | None = None,
                dask_scheduler: str | None = None) -> int:
    """Work until SIGTERM/SIGINT (or `max_runs` runs, or an empty queue with exit_when_idle,
    or the death of `parent_pid`).

    nice: the worker lowers its own scheduling priority by this much, so that an API
    process on the same machine keeps answering while the workers compute.
    memory_mb: this worker's address-space limit (see `limit_memory`).
    dask_scheduler: the operator's cluster address; runs are evaluated there.
    """
    if nice:
        try:
            os.nice(nice)
        except (AttributeError, OSError):
            pass
    limit_memory(memory_mb)
    if parent_pid is not None:
        _die_with_parent()
    stopping = threading.Event()
    signalled = {"stop": False}

    def on_signal(*_):
        # a flag only: Event.set() takes the event's lock, which the interrupted main thread may hold
        # (inside stopping.wait()), and would deadlock; should_stop() sets the event
        signalled["stop"] = True

    for sig in (signal.SIGTERM, signal.SIGINT):
        try:
            signal.signal(sig, on_signal)
        except ValueError:  # not the main thread
            pass

    def orphaned() -> bool:
        return parent_pid is not None and os.getppid() != parent_pid

    if parent_pid is not None:
        threading.Thread(target=_exit_when_orphaned, args=(orphaned,), daemon=True, name="orphan-watch").start()

    def should_stop() -> bool:
        if orphaned():
            if not stopping.is_set():
                log.warning("the server (pid %s) is gone: this worker stops", parent_pid)
            stopping.set()
        if signalled["stop"]:
            stopping.set()
        return stopping.is_set()

    pause = _Pause(stopping, should_stop)

    me = worker_id()
    if threading.current_thread() is threading.main_thread():  # not a test's thread
        set_process_title(f"smg worker {me}", "smg worker")
    backoff = Backoff()
    store = None
    while store is None and not should_stop():
        try:
            store = open_store(db_url)
        except StorageUnavailable as e:
            log.warning("worker %s: %s; retrying in %.1f s", me, e, backoff.delay)
            backoff.wait(pause)
    warm = None
    if store is not None and not should_stop():  # beside the loop: a stop or an orphaning is seen at once
        warm = threading.Thread(target=_warm_kernels, name="kernels-warm-up", daemon=True)
        warm.start()
    client = _dask_client(dask_scheduler)
    done = 0
    backoff.reset()
    while not should_stop():
        try:
            outcome = work_once(store, me, lease_seconds, should_stop, max_attempts, client, orphaned)
        except StorageUnavailable as e:  # claiming failed: wait for the store, do not exit
            log.warning("worker %s: %s; retrying in %.1f s", me, e, backoff.delay)
            backoff.wait(pause)
            continue
        backoff.reset()
        if outcome is None:
            if exit_when_idle:
                break
            pause.wait(poll_seconds)
            continue
        if outcome == "released":
            break
        done += 1
        log.info("worker %s: run finished: %s", me, outcome)
        if max_runs is not None and done >= max_runs:
            break
    if client is not None:
        client.close()
    _end_warm_up(warm, stopping.is_set())
    return done


def _end_warm_up(warm: threading.Thread | None, stopped: bool) -> None:
    """A worker ending while its kernels still compile (a first start): a process must not exit
    with that thread inside the compiler (the interpreter's shutdown kills it there: "FATAL:
    exception not rethrown", an abort).  Done with its runs, it waits for the compilation (which is
    cached for the next start); stopped (a signal, the server gone), it exits at once, its runs'
    state already stored (what had compiled is cached).  In a thread other than the main one the
    process does not end here: nothing to do."""
    if warm is None or not warm.is_alive() or threading.current_thread() is not threading.main_thread():
        return
    if not stopped:
        log.info("waiting for the kernels' compilation to finish (cached for the next start)")
        warm.join()
        return
    log.info("stopping while the kernels compile (what has compiled is cached)")
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(0)
