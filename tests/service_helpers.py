"""Helpers of the service tests: tiny run specs, a served API in a subprocess, waiting."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request

TINY = {"preset": "thesis", "algorithm": {"population": 8, "generations": 3, "seed": 1}, "checkpoint_every": 1}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(predicate, timeout: float, interval: float = 0.1, what: str = "condition"):
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise TimeoutError(f"timed out after {timeout} s waiting for {what}")


def smg(*args, env=None, **kw) -> subprocess.Popen:
    """`smg ARGS` as a subprocess of this interpreter's environment."""
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.Popen([sys.executable, "-m", "app.cli", *args], env=e, **kw)


def children(pid: int) -> list[int]:
    """The processes whose parent is `pid` (Linux /proc)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry))
    return out


def worker_children(pid: int) -> list[int]:
    """The `smg worker` processes among `pid`'s children (not multiprocessing's resource tracker);
    a child that exits while they are listed (a killed worker, reaped) is not one."""
    out = []
    for c in children(pid):
        try:
            with open(f"/proc/{c}/cmdline", "rb") as f:
                if f.read().startswith(b"smg worker"):
                    out.append(c)
        except OSError:
            continue
    return out


def alive(pid: int) -> bool:
    """Whether `pid` is a running (not zombie) process."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def rss_mb(pid: int) -> float:
    """Resident memory of a process, MB."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise ValueError(f"no VmRSS for {pid}")


def http_ok(url: str) -> bool:
    try:
        with urllib.request.urlopen(url, timeout=2) as r:
            return r.status == 200
    except OSError:
        return False


@contextlib.contextmanager
def served(url: str, workers: int, cwd, lease_seconds: float = 10.0, env: dict | None = None):
    """`smg serve` on a free port for the duration of the block: yields (base URL, process);
    `env`: extra environment variables (the operator's settings, SMG_…)."""
    port = free_port()
    proc = smg("serve", "--db", url, "--workers", str(workers), "--port", str(port), "--lease-seconds",
               str(lease_seconds), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=cwd, env=env)
    base = f"http://127.0.0.1:{port}"
    try:
        wait_until(lambda: http_ok(base + "/health"), 60, what="the server")
        yield base, proc
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
