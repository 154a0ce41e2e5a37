"""A worker that ends while its kernels' warm-up still runs (a first start, when they compile): done
with its runs it waits for the warm-up (a process exiting with that thread inside the compiler
aborts: "FATAL: exception not rethrown", seen with four workers on an empty cache); stopped by a
signal it exits at once, with status 0.  The warm-up is replaced by a slow stand-in (a sleep), so the
worker's own logic is what is timed."""

import os
import signal
import subprocess
import sys
import time

_SCRIPT = """
import logging, os, sys, time
import optimizer.warm as warm

logging.basicConfig(level=logging.INFO)  # as `smg worker` does

def slow():
    time.sleep(float(os.environ["FAKE_WARM_S"]))
    print("warm-up done", flush=True)
    return 0.0

warm.warm_up_runs = slow
from app.worker import worker_loop
worker_loop(sys.argv[1], exit_when_idle=sys.argv[2] == "idle", nice=0, poll_seconds=0.1)
print("returned", flush=True)
"""


def _worker(tmp_path, mode: str, warm_s: float) -> subprocess.Popen:
    env = dict(os.environ, FAKE_WARM_S=str(warm_s))
    return subprocess.Popen([sys.executable, "-c", _SCRIPT, f"sqlite:///{tmp_path / 'runs.sqlite'}", mode],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def test_an_idle_worker_waits_for_its_warm_up_before_exiting(tmp_path):
    t0 = time.monotonic()
    proc = _worker(tmp_path, "idle", 4.0)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert out.splitlines() == ["warm-up done", "returned"], (out, err)
    assert "waiting for the kernels' compilation to finish" in err
    assert time.monotonic() - t0 >= 4.0


def test_a_stopped_worker_does_not_wait_for_its_warm_up(tmp_path):
    proc = _worker(tmp_path, "serve", 120.0)
    deadline = time.monotonic() + 60
    db = tmp_path / "runs.sqlite"
    while not db.exists() and time.monotonic() < deadline:  # the worker has opened its store
        time.sleep(0.1)
    time.sleep(1.0)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 20
    assert proc.returncode == 0, err
    assert "warm-up done" not in out and "returned" not in out, (out, err)
    assert "stopping while the kernels compile" in err
