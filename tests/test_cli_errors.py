"""`smg` never prints a traceback: every bad input exits with status 2 and one line,
``error: ...``, naming the argument, field or file."""

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from app.cli import MAX_ANALYSIS_SAMPLES, MAX_CYCLE_SAMPLES, main

SMALL = {"preset": "thesis", "algorithm": {"population": 8, "generations": 2, "seed": 1}}
DEEP = "[" * 100_000 + "]" * 100_000


def one_error(capsys, argv, *names) -> str:
    """Run `smg argv`: status 2, exactly one line on stderr, `error: ...` naming `names`."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and "Traceback" not in err
    for name in names:
        assert name in lines[0], (name, lines[0])
    return lines[0]


@pytest.fixture
def files(tmp_path):
    """Bad input files: not UTF-8, nested 10⁵ deep, NaN and Infinity literals; a spec and a plain file."""
    out = {}
    for name, content in {"latin1.json": b'{"name": "caf\xe9"}', "deep.json": DEEP.encode(),
                          "nan.json": b'{"geometry": {"l1": NaN}}',
                          "inf.json": b'{"preset": "thesis", "hypervolume_reference": [Infinity, 1.0]}',
                          "spec.json": json.dumps(SMALL).encode(), "plain": b"x"}.items():
        (tmp_path / name).write_bytes(content)
        out[name] = str(tmp_path / name)
    return out


@pytest.fixture
def no_server(monkeypatch):
    """The client never reaches a server: a call fails the test."""
    def refuse(*args, **kwargs):
        raise AssertionError("client_request called")

    monkeypatch.setattr("app.service_cli.client_request", refuse)


# ---- input files ------------------------------------------------------------------------


@pytest.mark.parametrize("command", [["stiffness"], ["frequencies"], ["constructions", "--design"]])
def test_a_design_that_is_not_utf8_nested_or_nan(command, files, capsys):
    one_error(capsys, [*command, files["latin1.json"]], files["latin1.json"], "not UTF-8")
    one_error(capsys, [*command, files["deep.json"]], files["deep.json"], "nested too deeply")
    one_error(capsys, [*command, files["nan.json"]], files["nan.json"], "NaN is not valid JSON")
    one_error(capsys, [*command, str(Path(files["plain"]).parent)], "cannot read")  # a folder


def test_a_spec_that_is_not_utf8_nested_or_infinite(files, tmp_path, capsys, no_server):
    out = str(tmp_path / "out")
    for name, what in (("latin1.json", "not UTF-8"), ("deep.json", "nested too deeply"),
                       ("inf.json", "Infinity is not valid JSON")):
        one_error(capsys, ["optimize", files[name], "--out", out, "--quiet"], files[name], what)
        one_error(capsys, ["submit", files[name]], files[name], what)
    assert not (tmp_path / "out").exists()  # nothing written for a bad spec


def test_a_spec_nested_just_below_the_json_limit(tmp_path, capsys):
    """Parsed by json, but deep enough to exhaust the recursion of the preset merge."""
    spec = tmp_path / "spec.json"
    spec.write_text('{"preset": "thesis", "name": %s}' % ("[" * 800 + "]" * 800))
    one_error(capsys, ["optimize", str(spec), "--out", str(tmp_path / "o"), "--quiet"], str(spec), "nested too deeply")


# ---- --resume ------------------------------------------------------------------------------


class _Plant:
    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (open, (self.path, "w"))


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A real checkpoint written by `smg optimize`."""
    out = tmp_path_factory.mktemp("run")
    spec = out / "spec.json"
    spec.write_text(json.dumps(SMALL))
    assert main(["optimize", str(spec), "--out", str(out), "--quiet"]) == 0
    return (out / "checkpoint.json").read_bytes()


def test_resume_of_a_bad_checkpoint(checkpoint, tmp_path, capsys):
    out = str(tmp_path / "out")
    pickled = tmp_path / "checkpoint.pkl"
    pickled.write_bytes(pickle.dumps(_Plant(str(tmp_path / "marker"))))
    one_error(capsys, ["optimize", "--resume", str(pickled), "--out", out], "--resume", "pickle")
    assert not (tmp_path / "marker").exists()
    truncated = tmp_path / "truncated.json"
    truncated.write_bytes(checkpoint[: len(checkpoint) // 3])
    one_error(capsys, ["optimize", "--resume", str(truncated), "--out", out], "--resume", "not valid JSON")
    doc = json.loads(checkpoint)
    doc["version"] = 99
    newer = tmp_path / "newer.json"
    newer.write_text(json.dumps(doc))
    one_error(capsys, ["optimize", "--resume", str(newer), "--out", out], "--resume", "version 99 is not supported")
    one_error(capsys, ["optimize", "--resume", str(tmp_path), "--out", out], "--resume", "is a folder")
    one_error(capsys, ["optimize", "--resume", str(tmp_path / "none.json"), "--out", out], "--resume",
              "no such checkpoint file")
    good = tmp_path / "checkpoint.json"
    good.write_bytes(checkpoint)
    one_error(capsys, ["optimize", "--resume", str(good), "--population", "20", "--out", out], "--population")
    one_error(capsys, ["optimize", "--resume", str(good), "--thesis", "--out", out], "--resume")
    assert main(["optimize", "--resume", str(good), "--out", out, "--quiet"]) == 0  # the good one resumes
    assert (tmp_path / "out" / "checkpoint.json").read_bytes() == checkpoint  # a finished run stays as it was


# ---- output folders and files ------------------------------------------------------------


def _unwritable(tmp_path):
    places = [tmp_path / "plain" / "sub"]  # under a regular file: never a folder, even for root
    (tmp_path / "plain").write_text("x")
    if os.path.isdir("/proc/self"):
        places.append(Path("/proc/smg-design-test"))  # a file system without new folders
    return places


def test_an_output_folder_that_cannot_be_written(files, tmp_path, capsys):
    for out in _unwritable(tmp_path):
        one_error(capsys, ["optimize", files["spec.json"], "--out", str(out), "--quiet"], "--out", str(out))
        one_error(capsys, ["analyze", "reference", "--out", str(out), "--samples", "3"], "--out", str(out))
    one_error(capsys, ["analyze", "reference", "--out", files["plain"]], "--out", "not a folder")


def test_any_oserror_while_writing_is_one_line(files, tmp_path, capsys, monkeypatch):
    def disk_full(run, out, progress=True):
        raise OSError(28, "No space left on device", str(out / "front.csv"))

    monkeypatch.setattr("app.optimize_cli.run_optimization", disk_full)
    line = one_error(capsys, ["optimize", files["spec.json"], "--out", str(tmp_path / "o"), "--quiet"],
                     "No space left on device")
    assert str(tmp_path / "o" / "front.csv") in line


def test_memory_error_is_one_line(capsys, monkeypatch):
    def too_big(*args):
        raise MemoryError

    monkeypatch.setattr("app.cli.stiffness_results", too_big)
    one_error(capsys, ["stiffness", "reference", "--cycle", "50"], "out of memory")


def test_sample_counts_above_the_limit(tmp_path, capsys, monkeypatch):
    def never(*args):
        raise AssertionError("evaluated")  # refused before anything is computed

    monkeypatch.setattr("app.cli.stiffness_results", never)
    monkeypatch.setattr("app.analysis.write_analysis", never)
    one_error(capsys, ["stiffness", "reference", "--cycle", "10000000"], "--cycle", str(MAX_CYCLE_SAMPLES))
    one_error(capsys, ["analyze", "reference", "--out", str(tmp_path / "o"), "--samples", "10000000"], "--samples",
              str(MAX_ANALYSIS_SAMPLES))
    assert not (tmp_path / "o").exists()


# ---- the service commands ------------------------------------------------------------------


@pytest.mark.parametrize("server", ["ftp://x", "localhost:8000", "not a url", "http://", "http://x:99999",
                                    "http://x/?q=1", "file:///etc/passwd"])
def test_a_server_that_is_not_an_http_url(server, files, capsys, no_server):
    one_error(capsys, ["status", "r1", "--server", server], "--server")
    one_error(capsys, ["submit", files["spec.json"], "--server", server], "--server")
    one_error(capsys, ["download", "r1", "--server", server], "--server")


@pytest.fixture
def requests(monkeypatch):
    """A fake server: records (method, path) and answers like the API."""
    seen = []

    def fake(server, method, path, body=None, token=None, raw=False):
        seen.append((method, path))
        if raw:
            return 200, b"l0,sii\n0.6,1.0\n"
        return 200, {"id": "r1", "name": "n", "status": "running", "generation": 1, "generations": 2,
                     "evaluations": 8, "hypervolume": 0.5, "error": None, "url": "/runs/r1"}

    monkeypatch.setattr("app.service_cli.client_request", fake)
    return seen


def test_run_ids_are_percent_encoded(requests, tmp_path, capsys):
    assert main(["status", "../health", "--server", "http://h"]) == 0
    assert capsys.readouterr().out.strip() == "run r1 (n): running, generation 1/2, 8 evaluations, hypervolume 0.5"
    assert main(["download", "a/b?c#d", "--server", "http://h", "-o", str(tmp_path / "f.csv")]) == 0
    assert main(["cancel", "x y", "--server", "http://h"]) == 0
    assert requests == [("GET", "/runs/..%2Fhealth"), ("GET", "/runs/a%2Fb%3Fc%23d/front?format=csv"),
                        ("POST", "/runs/x%20y/cancel")]
    assert (tmp_path / "f.csv").read_bytes() == b"l0,sii\n0.6,1.0\n"
    one_error(capsys, ["status", "", "--server", "http://h"], "run id")


def test_download_to_an_unwritable_file(requests, tmp_path, capsys):
    (tmp_path / "plain").write_text("x")
    one_error(capsys, ["download", "r1", "--server", "http://h", "-o", str(tmp_path / "plain" / "f.csv")], "--output")


def test_an_answer_that_is_not_json(monkeypatch, capsys):
    def garbage(server, method, path, body=None, token=None, raw=False):
        return json.loads(b"<html>")

    monkeypatch.setattr("app.service_cli.client_request", garbage)
    one_error(capsys, ["status", "r1", "--server", "http://h"], "--server", "not a valid answer")


@pytest.fixture
def started(monkeypatch):
    """`serve` and `worker` record their arguments instead of starting anything."""
    calls = []
    monkeypatch.setattr("app.service_cli.serve", lambda *a: calls.append(("serve", a)) or 0)
    monkeypatch.setattr("app.worker.worker_loop", lambda *a, **k: calls.append(("worker", a)) or 0)
    return calls


@pytest.mark.parametrize("argv,name", [
    (["serve", "--port", "99999"], "--port"),
    (["serve", "--port", "-1"], "--port"),
    (["serve", "--workers", "-1"], "--workers"),
    (["serve", "--workers", "100000"], "--workers"),
    (["serve", "--lease-seconds", "0"], "--lease-seconds"),
    (["serve", "--lease-seconds", "nan"], "--lease-seconds"),
    (["serve", "--lease-seconds", "inf"], "--lease-seconds"),
    (["worker", "--lease-seconds", "-3"], "--lease-seconds"),
    (["serve", "--port", "http"], "--port"),
])
def test_serve_and_worker_options_out_of_range(argv, name, capsys, started):
    one_error(capsys, argv, name)
    assert started == []


def test_serve_accepts_the_limits(started):
    assert main(["serve", "--port", "65535", "--workers", "0", "--lease-seconds", "0.5"]) == 0
    assert main(["serve", "--port", "0"]) == 0
    assert [c[1][3] for c in started] == [65535, 0]


# ---- as a process -------------------------------------------------------------------------


def test_no_traceback_from_the_process(files, tmp_path):
    """The same through `python -m app.cli`: a deep design, a pickle to resume, an unwritable --out."""
    pickled = tmp_path / "ckpt"
    pickled.write_bytes(pickle.dumps(_Plant(str(tmp_path / "marker"))))
    (tmp_path / "plain").write_text("x")
    for argv, name in ((["stiffness", files["deep.json"]], "nested too deeply"),
                       (["optimize", "--resume", str(pickled), "--out", str(tmp_path / "o")], "--resume"),
                       (["analyze", "reference", "--out", str(tmp_path / "plain" / "o")], "--out")):
        r = subprocess.run([sys.executable, "-m", "app.cli", *argv], capture_output=True, text=True, timeout=300)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and name in lines[0], r.stderr
    assert not (tmp_path / "marker").exists()


def test_an_error_page_that_is_not_json_is_named_as_such(capsys):
    """A --server that answers with an HTML error page (another web server): one line saying so."""
    import http.server
    import threading

    class Page(http.server.BaseHTTPRequestHandler):
        def do_GET(self):  # noqa: N802 - the handler's API
            body = b"<!DOCTYPE html>\n<html><body>Not Found</body></html>\n" * 5
            self.send_response(404)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Page)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}"
        one_error(capsys, ["status", "r1", "--server", url], "404", "non-JSON answer")
    finally:
        server.shutdown()
