#!/usr/bin/env python3
"""The project's two commands; needs only Python ≥ 3.11 with pip (no make).

    python3 dev.py run    # install into .venv and run the service (API + 1 worker, SQLite file smg-runs.sqlite)
    python3 dev.py test   # install with test extras into .venv-test, lint, run the whole test suite

Each command creates its own virtual environment on first use and reinstalls the
project (editable) every time, so a changed dependency is always picked up.
"""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent


def _venv(name: str, extras: str = "") -> Path:
    path = ROOT / name
    py = path / "bin" / "python"
    if not py.exists():
        print(f"creating {name} ...", flush=True)
        venv.EnvBuilder(with_pip=True).create(path)
    target = f"{ROOT}{extras}"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--upgrade", "pip"], check=True)
    subprocess.run([str(py), "-m", "pip", "install", "-q", "-e", target], check=True)
    return path / "bin"


def run(args: list[str]) -> int:
    bindir = _venv(".venv")
    cmd = [str(bindir / "smg"), *(args or ["serve", "--workers", "1", "--port", "8000"])]
    print("serving on http://127.0.0.1:8000/ (Ctrl-C stops)" if not args else "", flush=True)
    return subprocess.call(cmd)


def test(args: list[str]) -> int:
    bindir = _venv(".venv-test", "[test]")
    rc = subprocess.call([str(bindir / "ruff"), "check", "model", "optimizer", "app", "tests", "benchmarks", "studies",
                          "dev.py"])
    if rc != 0:
        print("ruff check failed", flush=True)
        return rc
    env = dict(os.environ)
    # the compiled kernels, compiled once (numba's cache) before the tests that time or wait on them
    subprocess.call([str(bindir / "python"), "-m", "optimizer.warm"], cwd=ROOT, env=env)
    # OpenSees (a test dependency) prints "Process 0 Terminating" when the process exits,
    # after pytest's summary; drop it so that the summary stays the run's closing line.
    proc = subprocess.Popen(
        [str(bindir / "python"), "-m", "pytest", *args], cwd=ROOT, env=env,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
    )
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.strip() != "Process 0 Terminating":
            sys.stdout.write(line)
            sys.stdout.flush()
    return proc.wait()


def main() -> int:
    if len(sys.argv) < 2 or sys.argv[1] not in ("run", "test"):
        print(__doc__)
        return 2
    return {"run": run, "test": test}[sys.argv[1]](sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
