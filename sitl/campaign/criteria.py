"""Pass criteria of a campaign: small expressions over one flight's row, evaluated safely.

A criterion such as ``landing_error_m < 1.5``, ``exit == "completed"`` or
``max_tilt_deg < 35 and (energy_wh < 12 or wind_speed_m_s > 8)`` is parsed once with
:mod:`ast` and checked against a whitelist: names of the row's columns, numbers, strings,
booleans, ``None``, comparisons (chained too, ``in`` a tuple), ``and``/``or``/``not``,
``+ - * /``, unary minus and ``abs``/``min``/``max``.  Nothing is ever handed to
``eval``: the tree is walked here, so a spec cannot run code.  A comparison with a
missing value (``landing_error_m`` of a flight that never landed is ``None``) is false:
the criterion fails, it does not raise.
"""
from __future__ import annotations

import ast
import difflib
import operator
from dataclasses import dataclass

from skyloop.errors import CampaignError

_COMPARE = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
            ast.Eq: operator.eq, ast.NotEq: operator.ne,
            ast.In: lambda a, b: a in b, ast.NotIn: lambda a, b: a not in b}
_ARITH = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
_FUNCS = {"abs": abs, "min": min, "max": max}
ALLOWED = "column names, numbers, strings, comparisons, and/or/not, + - * /, abs/min/max"


@dataclass(frozen=True)
class Criterion:
    """One named criterion; ``tree`` is its validated expression."""

    name: str
    text: str
    tree: ast.Expression

    def holds(self, row: dict) -> bool:
        try:
            return bool(_eval(self.tree.body, row))
        except (TypeError, ZeroDivisionError, ValueError):
            return False


def compile_criterion(name: str, text: str, columns: set[str]) -> Criterion:
    """Parse and check ``text``; CampaignError says what is wrong (without the line: the
    spec parser adds it)."""
    if not isinstance(text, str) or not text.strip():
        raise CampaignError(f"criterion {name!r}: expected an expression in a string, e.g. "
                            f"\"landing_error_m < 1.5\", got {text!r}")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise CampaignError(f"criterion {name!r}: {text!r} is not an expression ({exc.msg}, "
                            f"column {exc.offset})") from None
    for node in ast.walk(tree):
        _check(node, name, text, columns)
    return Criterion(name, text, tree)


def _check(node: ast.AST, name: str, text: str, columns: set[str]) -> None:
    ok = (ast.Expression, ast.BoolOp, ast.And, ast.Or, ast.UnaryOp, ast.Not, ast.USub, ast.Compare,
          ast.BinOp, ast.Load, ast.Tuple, ast.List) + tuple(_COMPARE) + tuple(_ARITH)
    if isinstance(node, ast.Name):
        if node.id not in columns and node.id not in _FUNCS and node.id not in ("True", "False", "None"):
            close = difflib.get_close_matches(node.id, sorted(columns), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise CampaignError(f"criterion {name!r}: unknown name {node.id!r} in {text!r}{hint}")
    elif isinstance(node, ast.Constant):
        if not isinstance(node.value, (int, float, str, bool, type(None))):
            raise CampaignError(f"criterion {name!r}: constant {node.value!r} is not allowed")
    elif isinstance(node, ast.Call):
        if not (isinstance(node.func, ast.Name) and node.func.id in _FUNCS) or node.keywords:
            raise CampaignError(f"criterion {name!r}: only abs(), min() and max() may be called in {text!r}")
    elif not isinstance(node, ok):
        raise CampaignError(f"criterion {name!r}: {type(node).__name__} is not allowed in {text!r}; "
                            f"allowed: {ALLOWED}")


def _eval(node: ast.AST, row: dict):
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Name):
        return row.get(node.id)
    if isinstance(node, (ast.Tuple, ast.List)):
        return tuple(_eval(e, row) for e in node.elts)
    if isinstance(node, ast.BoolOp):
        values = (_eval(v, row) for v in node.values)
        return all(values) if isinstance(node.op, ast.And) else any(values)
    if isinstance(node, ast.UnaryOp):
        value = _eval(node.operand, row)
        return (not value) if isinstance(node.op, ast.Not) else -value
    if isinstance(node, ast.BinOp):
        return _ARITH[type(node.op)](_eval(node.left, row), _eval(node.right, row))
    if isinstance(node, ast.Call):
        return _FUNCS[node.func.id](*(_eval(a, row) for a in node.args))
    if isinstance(node, ast.Compare):
        left = _eval(node.left, row)
        for op, right_node in zip(node.ops, node.comparators):
            right = _eval(right_node, row)
            if (left is None or right is None) and not isinstance(op, (ast.Eq, ast.NotEq)):
                return False
            if not _COMPARE[type(op)](left, right):
                return False
            left = right
        return True
    raise TypeError(f"unexpected {type(node).__name__}")          # _check keeps this unreachable
