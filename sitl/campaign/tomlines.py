"""Where each key of a TOML document is written, so a campaign spec's errors name the line.

:mod:`tomllib` parses but forgets positions; :func:`key_lines` reads the text again and
records, for every ``key = value`` line and every ``[table]`` / ``[[array]]`` header, the
dotted path it defines and its line number.  Array-of-tables entries get their index
(``failures.0.at_s``).  It is deliberately small: it understands bare, quoted and dotted
keys and headers, skips multi-line strings and arrays, and is only ever asked about a
document tomllib has already accepted.
"""
from __future__ import annotations

import re

_HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r'^\s*((?:[A-Za-z0-9_-]+|"[^"]*"|\'[^\']*\')(?:\s*\.\s*(?:[A-Za-z0-9_-]+|"[^"]*"|\'[^\']*\'))*)\s*=')
_INLINE_KEY = re.compile(r'(?:^|[{,])\s*([A-Za-z0-9_-]+|"[^"]*")\s*=')


def _split(dotted: str) -> list[str]:
    parts = re.findall(r'"[^"]*"|\'[^\']*\'|[^.\s]+', dotted)
    return [p[1:-1] if p[:1] in "\"'" else p for p in parts]


def key_lines(text: str) -> dict[tuple[str, ...], int]:
    """``{("conditions", "wind_speed_m_s"): 12, ...}`` (1-based lines)."""
    out: dict[tuple[str, ...], int] = {}
    table: tuple[str, ...] = ()
    counts: dict[tuple[str, ...], int] = {}
    depth = 0                                   # open brackets of a multi-line array
    in_string = False
    for lineno, line in enumerate(text.splitlines(), start=1):
        if line.count('"""') % 2 or line.count("'''") % 2:
            in_string = not in_string
            if not in_string:
                continue
        if in_string:
            continue
        if depth == 0:
            head = _HEADER.match(line)
            if head and "=" not in head.group(2):
                path = tuple(_split(head.group(2)))
                if head.group(1) == "[[":
                    index = counts.get(path, 0)
                    counts[path] = index + 1
                    path = path + (str(index),)
                table = path
                out.setdefault(path, lineno)
                continue
            key = _KEY.match(line)
            if key:
                path = table + tuple(_split(key.group(1)))
                out.setdefault(path, lineno)
                rest = line[key.end():]
                for inner in _INLINE_KEY.finditer(rest):   # {min = 0, max = 360}
                    out.setdefault(path + (inner.group(1).strip("\"'"),), lineno)
        code = line.split("#", 1)[0]
        depth = max(0, depth + code.count("[") - code.count("]")) if depth or _KEY.match(line) else 0
    return out


def line_of(lines: dict[tuple[str, ...], int], path: tuple[str, ...]) -> int | None:
    """The line of ``path``, or of its nearest enclosing table/key that has one."""
    path = tuple(str(p) for p in path)
    while path:
        if path in lines:
            return lines[path]
        path = path[:-1]
    return None
