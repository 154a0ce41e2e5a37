"""Numbers of a robot description that refer to its named parameters: ``"c - L"``,
``"R * cos(radians(120))"``.

A value is a number or a string of arithmetic over the description's parameters, parsed with
Python's `ast` and evaluated over a whitelist (numbers, parameter names, + − × / ** and unary
minus, and the functions below): nothing else is accepted, so a description can never run
code.  Evaluation is vectorised: a parameter may be an array (one value per design), and so
is the result.
"""

from __future__ import annotations

import ast
import math
from functools import cache, lru_cache

import numpy as np

__all__ = ["ExpressionError", "parse_expression", "evaluate", "FUNCTIONS"]

FUNCTIONS = {"sin": np.sin, "cos": np.cos, "tan": np.tan, "sqrt": np.sqrt, "radians": np.radians,
             "degrees": np.degrees, "abs": np.abs, "atan2": np.arctan2, "asin": np.arcsin, "acos": np.arccos}
ARITY = {name: 2 if name == "atan2" else 1 for name in FUNCTIONS}
CONSTANTS = {"pi": math.pi}
_BINARY = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide, ast.Pow: np.power}
MAX_LENGTH = 500


class ExpressionError(ValueError):
    """An expression that is not arithmetic over known parameters."""


def _check(node, names: set[str]) -> None:
    if isinstance(node, ast.Expression):
        return _check(node.body, names)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return None
    if isinstance(node, ast.Name):
        if node.id not in names and node.id not in CONSTANTS:
            raise ExpressionError(f"unknown parameter {node.id!r}")
        return None
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        _check(node.left, names)
        return _check(node.right, names)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        return _check(node.operand, names)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS \
            and not node.keywords:
        if len(node.args) != ARITY[node.func.id] or any(isinstance(a, ast.Starred) for a in node.args):
            raise ExpressionError(f"{node.func.id}() takes {ARITY[node.func.id]} argument(s)")
        for a in node.args:
            _check(a, names)
        return None
    raise ExpressionError(f"not allowed in an expression: {ast.dump(node)[:60]}")


@cache
def _parsed(text: str) -> ast.Expression:
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"longer than {MAX_LENGTH} characters")
    try:
        return ast.parse(text, mode="eval")
    except SyntaxError as e:
        raise ExpressionError(f"not an arithmetic expression ({e.msg})") from None


def parse_expression(text: str, names) -> ast.Expression:
    """The parsed expression, checked against the parameter `names` (ExpressionError otherwise)."""
    return _checked(text, frozenset(names))


@lru_cache(maxsize=65536)
def _checked(text: str, names: frozenset) -> ast.Expression:
    tree = _parsed(text)
    _check(tree, names)
    return tree


def _eval(node, params: dict):
    if isinstance(node, ast.Expression):
        return _eval(node.body, params)
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        return params[node.id] if node.id in params else CONSTANTS[node.id]
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](_eval(node.left, params), _eval(node.right, params))
    if isinstance(node, ast.UnaryOp):
        v = _eval(node.operand, params)
        return -v if isinstance(node.op, ast.USub) else v
    return FUNCTIONS[node.func.id](*(_eval(a, params) for a in node.args))


def evaluate(value, params: dict, names: frozenset | None = None):
    """A number, or an expression string evaluated with `params` (name → float or array);
    names: ``frozenset(params)`` when the caller evaluates many values over the same params."""
    if isinstance(value, str):
        tree = _checked(value, names if names is not None else frozenset(params))
        try:
            with np.errstate(all="ignore"):
                return np.asarray(_eval(tree, params), dtype=float)
        except (OverflowError, TypeError, ValueError) as e:
            raise ExpressionError(f"cannot be evaluated ({e})") from None
    return np.asarray(value, dtype=float)
