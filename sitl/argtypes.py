"""argparse value types shared by the commands: each refuses a bad value with a message
argparse prints as ``skyloop CMD: error: argument --X: ...`` (exit 2, no traceback)."""
from __future__ import annotations

import argparse
import math


def speedup(text: str) -> float:
    """A positive speed-up, or 'max' (lockstep as fast as possible) as 0."""
    if text == "max":
        return 0.0
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or 'max', got {text!r}") from None
    if math.isinf(value) and value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a speed-up: for as fast as possible use 'max' "
                                         f"(lockstep)")
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"speed-up must be positive (or 'max'), got {text!r}")
    return value


def _checked(text: str, convert, ok, expected: str):
    """``convert(text)`` if it converts and passes ``ok``, else argparse's error."""
    try:
        value = convert(text)
    except ValueError:
        value = None
    if value is None or not ok(value):
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
    return value


def seed(text: str) -> int:
    """A non-negative integer seed (numpy's SeedSequence refuses negative ones)."""
    return _checked(text, int, lambda v: v >= 0, "a whole number >= 0")


def port(text: str) -> int:
    """A TCP/UDP port 0-65535 (0: the link is disabled)."""
    return _checked(text, int, lambda v: 0 <= v <= 65535, "a port number 0-65535")


def positive_seconds(text: str) -> float:
    """A positive, finite duration in seconds."""
    return _checked(text, float, lambda v: v > 0 and math.isfinite(v),
                    "a positive number of seconds")


def name_value(text: str) -> tuple[str, float]:
    """'NAME=VALUE' (a parameter setting) -> (NAME, float VALUE)."""
    name, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = None
    if not sep or not name.strip() or number is None:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), number
