"""What the analysis commands share: their common arguments and how they print (tables,
matrices, JSON)."""
from __future__ import annotations

import argparse
import json
import math

import numpy as np


def add_json_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def add_vehicle_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", default="quad-x", help="vehicle name (see `skyloop vehicles`) or .toml path")
    add_json_arg(p)


def print_json(obj) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False, default=_json_default))


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def fmt(v, spec=".4g") -> str:
    """A number for a table: '-' when missing or not finite."""
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def matrix_lines(name: str, mat: np.ndarray, rows, cols) -> list[str]:
    lines = [f"{name} ({mat.shape[0]}x{mat.shape[1]}):", "        " + "".join(f"{c:>11}" for c in cols)]
    for r, row in zip(rows, mat):
        lines.append(f"{r:>8}" + "".join(f"{v:11.4g}" for v in row))
    return lines
