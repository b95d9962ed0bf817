"""Exceptions of the library: every one is a ValueError that names what is wrong."""

from __future__ import annotations

import math

__all__ = ["ParameterError", "RegionError", "check_finite", "check_positive", "check_nonnegative"]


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


def _as_float(name: str, value) -> float:
    if isinstance(value, bool):
        raise ParameterError(name, f"must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be a number, got {value!r}") from None
    return x


def check_finite(name: str, value) -> float:
    """Return ``value`` as a float; raise ParameterError unless it is a finite number."""
    x = _as_float(name, value)
    if not math.isfinite(x):
        raise ParameterError(name, f"must be finite, got {value!r}")
    return x


def check_positive(name: str, value) -> float:
    """Return ``value`` as a float; raise ParameterError unless it is finite and > 0."""
    x = _as_float(name, value)
    if not (math.isfinite(x) and x > 0):
        raise ParameterError(name, f"must be a finite number > 0, got {value!r}")
    return x


def check_nonnegative(name: str, value) -> float:
    """Return ``value`` as a float; raise ParameterError unless it is finite and >= 0."""
    x = _as_float(name, value)
    if not (math.isfinite(x) and x >= 0):
        raise ParameterError(name, f"must be a finite number >= 0, got {value!r}")
    return x
