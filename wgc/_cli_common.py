"""Pieces the CLI commands share: the MODEL flags, number parsing, one-line errors, JSON."""

from __future__ import annotations

import argparse
import json
import math
import sys

from .car import QuarterCar

__all__ = ["Parser", "add_model_args", "model_from_args", "number", "omega_max_arg", "dump_json",
           "clean"]


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit status 2."""

    def error(self, message):
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def number(text: str) -> float:
    """A float flag value; NaN and inf are left for the library to reject by name."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None


def omega_max_arg(text: str):
    return None if text == "auto" else number(text)


def add_model_args(parser: argparse.ArgumentParser) -> None:
    defaults = QuarterCar()
    group = parser.add_argument_group("MODEL (quarter car, SI units)")
    group.add_argument("--m1", type=number, default=defaults.m1, metavar="KG", help="sprung mass")
    group.add_argument("--m2", type=number, default=defaults.m2, metavar="KG", help="unsprung mass")
    group.add_argument("--k1", type=number, default=defaults.k1, metavar="N_PER_M", help="suspension spring")
    group.add_argument("--k2", type=number, default=defaults.k2, metavar="N_PER_M", help="tire spring")
    group.add_argument("--c1", type=number, default=defaults.c1, metavar="NS_PER_M", help="suspension damper")


def model_from_args(args) -> QuarterCar:
    return QuarterCar(m1=args.m1, m2=args.m2, k1=args.k1, k2=args.k2, c1=args.c1)


def clean(x):
    """JSON-safe copy: numpy scalars to Python, NaN and inf to None."""
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if hasattr(x, "tolist"):
        return clean(x.tolist())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def dump_json(obj) -> None:
    print(json.dumps(clean(obj), indent=2, allow_nan=False))
