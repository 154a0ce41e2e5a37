"""The user guide's code blocks, executed: every page of docs/guide/ is one test.

What a page's fenced blocks do (docs/guide/README.md says the same for writers):

* ```python: run in order in one namespace per page (cwd: the page's own temporary folder);
  a failing statement or `assert` fails the page.
* ```console: each line starting with ``$ `` is a command (a trailing ``\\`` continues it on the
  next line); only ``smg ...`` (run as ``python -m app.cli ...``) and ``python -m ...`` are
  accepted, optionally after ``VAR=value`` assignments, run with this interpreter (the repo's
  venv) in the page's folder.  The lines after a command, up to the next command, are its
  expected output: each must match a line of what it printed (stdout and stderr), in order, other
  lines may come between; ``...`` in an expected line matches any text, and a line that is only
  ``...`` matches nothing in particular.  The command must exit 0, unless its expected output
  ends with ``(exit status N)``.
* ```json after ``<!-- check: spec [FILE] -->``: validated as a run spec
  (`optimizer.spec.resolve_spec`); after ``<!-- check: design [FILE] -->``: as a design of any
  robot (`model.robots.design_from_data`); with FILE, also written to that file in the page's
  folder, for the blocks after it.
* ``<!-- check: skip -->`` before a python or console block: shown, not run (a command that
  installs, serves forever or needs another machine; the comment may say why).
* ``<!-- docs-test: server -->`` anywhere on a page: before its blocks run, ``smg serve`` is
  started on a free port with a temporary SQLite file and one worker, and ``SMG_SERVER`` is its
  URL (the variable the guide's client code and ``smg submit``/``status`` read).
* Every other block (```text, ```sh, ```json without a marker, ...) is not executed.
"""

from __future__ import annotations

import contextlib
import io
import json
import linecache
import os
import re
import shlex
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GUIDE = ROOT / "docs" / "guide"
PAGES = sorted(p for p in GUIDE.glob("*.md") if p.name != "README.md")
COMMAND_TIMEOUT = 180.0

_FENCE = re.compile(r"^(`{3,})\s*([\w+-]*)\s*(.*)$")
_MARKER = re.compile(r"^<!--\s*(check|docs-test):\s*(.*?)\s*-->\s*$")
_EXIT = re.compile(r"^\(exit status (\d+)\)$")


@dataclass
class Block:
    number: int  # 1-based, counting every fenced block of the page
    line: int  # the opening fence's line (1-based)
    lang: str
    text: str
    marker: list[str] = field(default_factory=list)  # the `check:` marker's words just before it

    def where(self, page: Path) -> str:
        return f"{page.relative_to(ROOT)} block {self.number} ({self.lang}, line {self.line})"


def parse_blocks(text: str) -> tuple[list[Block], set[str]]:
    """The page's fenced blocks, each with the `check:` marker right before it (blank lines may
    come between), and the page's `docs-test:` flags."""
    lines = text.splitlines()
    blocks, flags = [], set()
    pending: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        m = _MARKER.match(line.strip())
        if m:
            if m.group(1) == "docs-test":
                flags.update(m.group(2).split())
            else:
                pending = m.group(2).split()
            i += 1
            continue
        f = _FENCE.match(line)
        if f:
            fence, lang = f.group(1), f.group(2).lower()
            body, j = [], i + 1
            while j < len(lines) and not lines[j].startswith(fence):
                body.append(lines[j])
                j += 1
            if j == len(lines):
                raise ValueError(f"line {i + 1}: a code block that is never closed")
            blocks.append(Block(len(blocks) + 1, i + 1, lang, "\n".join(body) + "\n", pending))
            pending = []
            i = j + 1
            continue
        if line.strip():
            pending = []  # a marker applies to the block right after it only
        i += 1
    return blocks, flags


@dataclass
class Command:
    argv: list[str]  # as written
    env: dict[str, str]
    expected: list[str]
    status: int = 0


def parse_console(text: str) -> list[Command]:
    """The commands of a console block with their expected output lines."""
    cmds: list[Command] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("$ "):
            cmd = line[2:]
            while cmd.rstrip().endswith("\\") and i + 1 < len(lines):
                i += 1
                cmd = cmd.rstrip()[:-1] + " " + lines[i].strip()
            words = shlex.split(cmd, comments=True)
            env = {}
            while words and re.match(r"^[A-Za-z_][A-Za-z0-9_]*=", words[0]):
                k, v = words.pop(0).split("=", 1)
                env[k] = v
            cmds.append(Command(words, env, []))
        elif cmds and line.strip():
            m = _EXIT.match(line.strip())
            if m:
                cmds[-1].status = int(m.group(1))
            else:
                cmds[-1].expected.append(line.rstrip())
        elif line.strip():
            raise ValueError(f"output line before any command: {line!r}")
        i += 1
    return cmds


def executable(argv: list[str]) -> list[str]:
    """`smg ...` → this interpreter's `python -m app.cli ...`; `python -m ...` → this interpreter's."""
    if argv and argv[0] == "smg":
        return [sys.executable, "-m", "app.cli", *argv[1:]]
    if len(argv) >= 3 and argv[0] in ("python", "python3") and argv[1] == "-m":
        return [sys.executable, *argv[1:]]
    raise ValueError(f"a console command must be `smg ...` or `python -m ...`, not {shlex.join(argv)!r}")


def _line_pattern(expected: str) -> re.Pattern:
    """An expected line as a pattern: `...` any text, a run of spaces any run of whitespace."""
    parts = [r"\s+".join(re.escape(w) for w in p.split()) for p in expected.strip().split("...")]
    return re.compile(r"\s*" + r".*?".join(parts) + r"\s*")


def match_output(expected: list[str], output: str) -> str | None:
    """None if every expected line matches an output line, in order; else the first that does not."""
    out = output.splitlines()
    k = 0
    for e in expected:
        if e.strip() == "...":
            continue
        pat = _line_pattern(e)
        while k < len(out) and not pat.fullmatch(out[k]):
            k += 1
        if k == len(out):
            return e
        k += 1
    return None


def check_json(block: Block, folder: Path) -> None:
    data = json.loads(block.text)
    kind = block.marker[0]
    if kind == "spec":
        from optimizer.spec import resolve_spec

        resolve_spec(data)
    elif kind == "design":
        from model.robots import design_from_data

        design_from_data(data)
    else:
        raise ValueError(f"unknown check {kind!r} (spec, design or skip)")
    if len(block.marker) > 1:
        (folder / block.marker[1]).write_text(block.text, encoding="utf-8")


def run_console(block: Block, folder: Path, env: dict[str, str]) -> str:
    """Runs a console block's commands; an AssertionError with the output if one fails."""
    log = []
    for cmd in parse_console(block.text):
        argv = executable(cmd.argv)
        t0 = time.monotonic()
        proc = subprocess.run(argv, cwd=folder, env={**env, **cmd.env}, capture_output=True, text=True,
                              timeout=COMMAND_TIMEOUT)
        output = proc.stdout + proc.stderr
        shown = f"$ {shlex.join(cmd.argv)}   [exit {proc.returncode}, {time.monotonic() - t0:.1f} s]\n{output}"
        log.append(shown)
        if proc.returncode != cmd.status:
            raise AssertionError(f"exit status {proc.returncode}, expected {cmd.status}\n{shown}")
        missing = match_output(cmd.expected, output)
        if missing is not None:
            raise AssertionError(f"expected output line not found (in order): {missing!r}\n{shown}")
    return "\n".join(log)


def run_python(block: Block, page: Path, namespace: dict) -> str:
    buf = io.StringIO()
    name = f"{page.name}#block{block.number}"
    linecache.cache[name] = (len(block.text), None, block.text.splitlines(True), name)  # source in tracebacks
    code = compile(block.text, name, "exec")
    with contextlib.redirect_stdout(buf):
        try:
            exec(code, namespace)
        except BaseException as e:  # noqa: BLE001 - reported with the block's output
            tb = "".join(traceback.format_exception(e)[1:])
            raise AssertionError(f"{type(e).__name__}: {e}\n{tb}\n--- printed ---\n{buf.getvalue()}") from None
    return buf.getvalue()


@contextlib.contextmanager
def guide_server(folder: Path):
    """`smg serve` with one worker on a temporary SQLite file: its URL."""
    from service_helpers import served

    with served(f"sqlite:///{folder / 'guide-runs.sqlite'}", 1, folder, lease_seconds=10.0) as (base, _proc):
        yield base


def run_page(page: Path, folder: Path, monkeypatch) -> None:
    blocks, flags = parse_blocks(page.read_text(encoding="utf-8"))
    assert blocks, f"{page.name}: no code blocks"
    monkeypatch.chdir(folder)
    env = dict(os.environ)
    env.pop("SMG_API_TOKEN", None)
    with contextlib.ExitStack() as stack:
        if "server" in flags:
            base = stack.enter_context(guide_server(folder))
            monkeypatch.setenv("SMG_SERVER", base)
            env["SMG_SERVER"] = base
        namespace: dict = {"__name__": f"guide_{page.stem.replace('-', '_')}"}
        for block in blocks:
            if block.marker[:1] == ["skip"]:
                continue
            t0 = time.monotonic()
            failure = None
            try:
                if block.lang == "python":
                    run_python(block, page, namespace)
                elif block.lang == "console":
                    run_console(block, folder, env)
                elif block.lang == "json" and block.marker:
                    check_json(block, folder)
                elif block.marker:
                    raise ValueError(f"a `check: {' '.join(block.marker)}` marker before a {block.lang!r} block")
            except Exception as e:  # noqa: BLE001 - one message naming page and block
                failure = f"{block.where(page)} failed:\n{e}"
            if failure is not None:  # (outside the handler: no chained traceback in the report)
                pytest.fail(failure, pytrace=False)
            print(f"{block.where(page)}: {time.monotonic() - t0:.1f} s")  # (shown with pytest -s)


@pytest.mark.parametrize("page", PAGES, ids=[p.stem for p in PAGES])
def test_guide_page(page, tmp_path, monkeypatch):
    run_page(page, tmp_path, monkeypatch)


def test_the_guide_has_its_pages():
    names = {p.name for p in PAGES}
    assert {"quickstart.md", "robot-description.md", "smg.md", "delta.md", "any-robot.md", "operator.md"} <= names


# -- the harness itself ----------------------------------------------------------------------


def test_console_parsing_and_matching():
    cmds = parse_console("$ SMG_X=1 smg stiffness reference \\\n    --json  # a comment\nkey: ... N\n"
                         "...\nlast\n(exit status 2)\n$ python -m app.cli --help\n")
    assert [c.argv for c in cmds] == [["smg", "stiffness", "reference", "--json"], ["python", "-m", "app.cli",
                                                                                    "--help"]]
    assert cmds[0].env == {"SMG_X": "1"} and cmds[0].status == 2 and cmds[0].expected == ["key: ... N", "...",
                                                                                          "last"]
    assert match_output(["key: ... N", "last"], "head\n  key: 12.5 N\nother\nlast\n") is None
    assert match_output(["last", "key: ... N"], "key: 1 N\nlast\n") == "key: ... N"  # order matters
    assert match_output(["key: 1"], "key: 12") == "key: 1"  # a whole line, not a prefix
    assert match_output(["a b ... c"], "  a   b 1 2 c ") is None  # runs of spaces are alike
    with pytest.raises(ValueError):
        executable(["rm", "-rf", "x"])


def test_markers_apply_to_the_next_block_only():
    blocks, flags = parse_blocks("<!-- docs-test: server -->\n<!-- check: spec a.json -->\n\n```json\n{}\n```\n"
                                 "text\n```json\n{}\n```\n<!-- check: skip -->\n```console\n$ smg serve\n```\n")
    assert flags == {"server"}
    assert [b.marker for b in blocks] == [["spec", "a.json"], [], ["skip"]]
