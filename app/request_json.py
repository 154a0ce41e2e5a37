"""Parsing a client's JSON body: standard JSON only, of bounded nesting.

`json.loads` accepts the non-standard `NaN`, `Infinity` and `-Infinity` and recurses once
per nesting level (a body nested 10⁵ deep raises RecursionError, later code that walks
the document would too): both are refused here with a one-line reason, before anything
else sees the document.
"""

from __future__ import annotations

import json
from typing import Any

__all__ = ["parse_json", "JSONBodyError", "MAX_DEPTH"]

MAX_DEPTH = 64


class JSONBodyError(ValueError):
    """The body is not acceptable JSON; `field` names where, when known."""

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.field = field


def _refuse_constant(name: str):
    raise JSONBodyError(f"the body is not valid JSON: {name} is not a JSON number (use null or a finite number)")


def _depth_exceeds(doc: Any, limit: int) -> bool:
    """Whether containers in `doc` nest deeper than `limit` (iterative: no recursion)."""
    stack = [(doc, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, dict):
            children = node.values()
        elif isinstance(node, list):
            children = node
        else:
            continue
        if depth > limit:
            return True
        stack.extend((c, depth + 1) for c in children if isinstance(c, (dict, list)))
    return False


def parse_json(raw: bytes | str, max_depth: int = MAX_DEPTH) -> Any:
    """The document in `raw` (UTF-8); an empty body is None.  JSONBodyError otherwise."""
    if isinstance(raw, bytes):
        try:
            raw = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise JSONBodyError(f"the body is not UTF-8 text (byte {e.start})") from None
    if not raw.strip():
        return None
    if "\x00" in raw or "\\u0000" in raw:
        raise JSONBodyError("the body contains a NUL character (\\u0000), which no field of this service takes")
    try:
        doc = json.loads(raw, parse_constant=_refuse_constant)
    except json.JSONDecodeError as e:
        raise JSONBodyError(f"the body is not valid JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
    except RecursionError:
        doc = None
        deep = True
    except JSONBodyError:
        raise
    except ValueError as e:  # e.g. an integer literal past Python's digit limit
        raise JSONBodyError(f"the body is not acceptable JSON: {str(e).splitlines()[0][:120]}") from None
    else:
        deep = _depth_exceeds(doc, max_depth)
    if deep:
        raise JSONBodyError(f"the body is nested more than {max_depth} levels deep")
    return doc
