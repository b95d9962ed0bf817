"""Exceptions of the library: every one is a ValueError that names what is wrong."""

from __future__ import annotations

import math

__all__ = ["ParameterError", "RegionError", "check_finite", "check_positive", "check_nonnegative",
           "shown"]


class ParameterError(ValueError):
    """An input parameter breaks its rule; ``parameter`` names it."""

    def __init__(self, parameter: str, message: str):
        super().__init__(f"{parameter}: {message}")
        self.parameter = parameter


class RegionError(ValueError):
    """A stability region cannot be formed (no return to the real-root line, degenerate)."""

    def __init__(self, parameter: str, message: str):
        super().__init__(f"{parameter}: {message}")
        self.parameter = parameter


def shown(value, limit: int = 40) -> str:
    """``repr(value)`` for a message, cut to about ``limit`` characters (a web request
    can send a 60 kB string; the message stays one line)."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _as_float(name: str, value) -> float:
    if isinstance(value, bool):
        raise ParameterError(name, f"must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int beyond 1e308
        raise ParameterError(name, f"must be a number, got {shown(value)}") from None
    return x


def check_finite(name: str, value) -> float:
    """Return ``value`` as a float; raise ParameterError unless it is a finite number."""
    x = _as_float(name, value)
    if not math.isfinite(x):
        raise ParameterError(name, f"must be finite, got {shown(value)}")
    return x


def check_positive(name: str, value) -> float:
    """Return ``value`` as a float; raise ParameterError unless it is finite and > 0."""
    x = _as_float(name, value)
    if not (math.isfinite(x) and x > 0):
        raise ParameterError(name, f"must be a finite number > 0, got {shown(value)}")
    return x


def check_nonnegative(name: str, value) -> float:
    """Return ``value`` as a float; raise ParameterError unless it is finite and >= 0."""
    x = _as_float(name, value)
    if not (math.isfinite(x) and x >= 0):
        raise ParameterError(name, f"must be a finite number >= 0, got {shown(value)}")
    return x
