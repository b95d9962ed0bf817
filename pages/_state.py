"""The design page's state: raw input values <-> URL query string <-> validated inputs.

A *state* is a plain dict, JSON-safe, that holds exactly what the user entered:

- one raw string per numeric field (``NUMERIC_FIELDS``), the centre rule and the road class;
- ``"pd"`` and ``"pi"``: the selected gains of each stage, ``None`` while they follow the
  centre of the region (the WGC), else ``{"kf": .., "kd": .., "source": ..}`` (``kp``,
  ``ki`` for the PI stage) with a source of :data:`SOURCES`.

:func:`to_query` and :func:`from_query` are the one pair that maps a state to the URL and
back; :func:`parse` turns a state into the frozen :class:`Inputs` the computation is cached
on, plus a message for every field that breaks its rule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from urllib.parse import parse_qsl, urlencode

from wgc import ParameterError, QuarterCar
from wgc.errors import shown
from wgc.centers import CENTER_RULES  # rule -> label, defined once in the core
from wgc.limits import MAX_SPEED_MPS, MAX_TAU_S, MODEL_BOUNDS
from wgc.loop import check_tau

__all__ = [
    "Field", "NUMERIC_FIELDS", "CENTER_RULES", "ROAD_CLASSES", "STAGE_GAINS", "SOURCES",
    "DEFAULT_STATE", "MAX_GAIN", "Inputs", "check_gain", "to_query", "from_query", "parse",
    "clean_selection", "format_gain",
]


@dataclass(frozen=True)
class Field:
    name: str
    label: str
    unit: str
    default: str
    rule: str  # shown as the placeholder and in the tooltip


def _bounds(name):
    low, high = MODEL_BOUNDS[name]
    return f"{low:g} to {high:g}"


NUMERIC_FIELDS = (
    Field("m1", "m1, sprung (body) mass", "kg", "338", _bounds("m1")),
    Field("m2", "m2, unsprung (wheel) mass", "kg", "59", _bounds("m2")),
    Field("k1", "k1, suspension spring", "N/m", "15000", _bounds("k1")),
    Field("k2", "k2, tire spring", "N/m", "190000", _bounds("k2")),
    Field("c1", "c1, suspension damper", "N s/m", "600", _bounds("c1")),
    Field("tau", "tau, input delay", "s", "0.1", f"0 to {MAX_TAU_S:g}"),
    Field("pd_step", "PD omega step", "rad/s", "0.05", "> 0"),
    Field("pd_omega_max", "PD omega max", "rad/s", "auto", "auto or > 0"),
    Field("pi_step", "PI omega step", "rad/s", "0.01", "> 0"),
    Field("pi_omega_max", "PI omega max", "rad/s", "auto", "auto or > 0"),
    Field("speed", "vehicle speed", "m/s", "30", f"> 0, at most {MAX_SPEED_MPS:g}"),
)
_NUMERIC = {f.name: f for f in NUMERIC_FIELDS}
_AUTO = ("pd_omega_max", "pi_omega_max")

#: ISO 8608 road classes
ROAD_CLASSES = ("A", "B", "C", "D", "E", "F", "G", "H")
#: gain names of each stage (horizontal, vertical axis of its plane)
STAGE_GAINS = {"pd": ("kf", "kd"), "pi": ("kp", "ki")}
#: where selected gains can come from besides the centre ("optimum": "use the optimum",
#: which sets both pairs)
SOURCES = ("clicked", "typed", "optimum")
#: largest |gain| the page accepts (the designs here are O(1e4); beyond this the
#: characteristic equation's coefficients leave the floating-point range)
MAX_GAIN = 1e12

DEFAULT_STATE = {
    **{f.name: f.default for f in NUMERIC_FIELDS},
    "center": "eq12",
    "road": "C",
    "pd": None,
    "pi": None,
}


@dataclass(frozen=True)
class Inputs:
    """Validated inputs of one design: hashable, so every computation can be cached on it."""

    car: QuarterCar
    tau: float
    pd_step: float
    pd_omega_max: float | None  # None: automatic
    pi_step: float
    pi_omega_max: float | None
    center: str
    road: str
    speed_mps: float


# -- the URL pair ------------------------------------------------------------------------------
def to_query(state: dict) -> str:
    """The query string (with its leading ``?``) that :func:`from_query` turns back into
    ``state``. Every input is written, so a link keeps its view when defaults change."""
    items = [(f.name, str(state[f.name])) for f in NUMERIC_FIELDS]
    items += [("center", state["center"]), ("road", state["road"])]
    for stage, (g1, g2) in STAGE_GAINS.items():
        chosen = state.get(stage)
        if chosen is None:
            items.append((f"{stage}_source", "wgc"))
        else:
            items += [(g1, _number_text(chosen[g1])), (g2, _number_text(chosen[g2])),
                      (f"{stage}_source", chosen["source"])]
    return "?" + urlencode(items)


def from_query(query) -> dict:
    """The state in a query string (``"?m1=338&..."``) or in the mapping Dash Pages passes
    to ``layout(**query)``. Missing keys take their defaults; unknown keys are ignored; a
    gain pair that is incomplete, not a number or has an unknown source falls back to the
    centre. Bad *input* values are kept as they are, so the page can name them."""
    if isinstance(query, str):
        pairs = dict(parse_qsl(query.lstrip("?"), keep_blank_values=True))
    elif isinstance(query, dict):
        pairs = {k: v for k, v in query.items() if isinstance(v, str)}
    else:  # a browser value that is no query at all: the defaults
        pairs = {}
    state = dict(DEFAULT_STATE)
    for name in _NUMERIC:
        if name in pairs:
            state[name] = pairs[name]
    for name in ("center", "road"):
        if name in pairs:
            state[name] = pairs[name]
    for stage, (g1, g2) in STAGE_GAINS.items():
        source = pairs.get(f"{stage}_source", "wgc")
        if source in SOURCES:
            try:
                values = [check_gain(g1, pairs[g1]), check_gain(g2, pairs[g2])]
            except (KeyError, ValueError):
                continue
            state[stage] = {g1: values[0], g2: values[1], "source": source}
    return state


# -- validation --------------------------------------------------------------------------------
def _quoted(value) -> str:
    """``value``'s text as quoted in a message, cut short (``wgc.errors.shown``)."""
    return shown(str(value).strip())


def _finite(text) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"must be finite, got {text!r}")
    return value


def check_gain(name: str, text) -> float:
    """A typed or linked gain as a float; ValueError naming the rule otherwise."""
    try:
        value = _finite(str(text).strip())
    except ValueError:
        raise ParameterError(name, f"must be a finite number, got {_quoted(text)}") from None
    if not abs(value) <= MAX_GAIN:
        raise ParameterError(name, f"must be between {-MAX_GAIN:g} and {MAX_GAIN:g}, got {value:g}")
    return value


def _number(name: str, raw) -> float | None:
    text = "" if raw is None else str(raw).strip()
    if name in _AUTO and text.lower() in ("", "auto"):
        return None
    if text == "":
        raise ParameterError(name, "required: enter a number")
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(name, f"must be a number, got {_quoted(text)}") from None
    if not math.isfinite(value):
        raise ParameterError(name, f"must be a finite number, got {_quoted(text)}")
    return value


def parse(state: dict) -> tuple[Inputs | None, dict[str, str]]:
    """``(Inputs, {})`` for a good state, else ``(None, {field: message})`` with one message
    per bad field. Checks what can be checked field by field (numbers, the car's bounds,
    tau, positive steps and speed); the core checks the rest (the grid cap) at design time."""
    errors: dict[str, str] = {}
    values: dict[str, float | None] = {}
    for f in NUMERIC_FIELDS:
        try:
            values[f.name] = _number(f.name, state.get(f.name))
        except ParameterError as exc:
            errors[f.name] = _rule(exc)
    for name in MODEL_BOUNDS:
        if name in values:
            try:  # one field at a time, so every bad field gets its own message
                QuarterCar(**{name: values[name]})
            except ParameterError as exc:
                errors[name] = _rule(exc)
    if "tau" in values:
        try:
            check_tau(values["tau"])
        except ParameterError as exc:
            errors["tau"] = _rule(exc)
    for name in ("pd_step", "pi_step", "pd_omega_max", "pi_omega_max"):
        if values.get(name) is not None and not values[name] > 0:
            errors[name] = f"must be > 0, got {values[name]:g}"
    if values.get("speed") is not None and not 0 < values["speed"] <= MAX_SPEED_MPS:
        errors["speed"] = f"must be > 0 and at most {MAX_SPEED_MPS:g} m/s, got {values['speed']:g}"
    center, road = state.get("center"), state.get("road")
    if not (isinstance(center, str) and center in CENTER_RULES):
        errors["center"] = f"must be one of {', '.join(CENTER_RULES)}, got {_quoted(center)}"
    if not (isinstance(road, str) and road in ROAD_CLASSES):
        errors["road"] = f"must be an ISO 8608 class A to H, got {_quoted(road)}"
    if errors:
        return None, errors
    car = QuarterCar(**{name: values[name] for name in MODEL_BOUNDS})
    return Inputs(car=car, tau=values["tau"], pd_step=values["pd_step"],
                  pd_omega_max=values["pd_omega_max"], pi_step=values["pi_step"],
                  pi_omega_max=values["pi_omega_max"], center=state["center"],
                  road=state["road"], speed_mps=values["speed"]), {}


def _rule(exc: ValueError) -> str:
    """The message of a core error without the ``"name: "`` prefix (it sits next to the field)."""
    text = str(exc)
    prefix = f"{getattr(exc, 'parameter', '')}: "
    return text[len(prefix):] if text.startswith(prefix) else text


# -- gain selection ----------------------------------------------------------------------------
def clean_selection(selection) -> dict:
    """The selection store as the callbacks use it: per stage ``None`` or a checked gain
    pair. The store is the page's own write; anything else the browser sends back (a
    forged or garbled request) counts as "follow the centre"."""
    clean = {"pd": None, "pi": None}
    if not isinstance(selection, dict):
        return clean
    for stage, (g1, g2) in STAGE_GAINS.items():
        chosen = selection.get(stage)
        if not (isinstance(chosen, dict) and isinstance(chosen.get("source"), str)
                and chosen["source"] in SOURCES):
            continue
        try:
            clean[stage] = {g1: check_gain(g1, chosen.get(g1)), g2: check_gain(g2, chosen.get(g2)),
                            "source": chosen["source"]}
        except ValueError:
            pass
    return clean


def format_gain(value: float) -> str:
    """Gains as shown and typed: 6 significant digits (the map's cells are far coarser)."""
    return f"{value:.6g}"


def _number_text(value: float) -> str:
    return repr(float(value))
