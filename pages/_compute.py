"""The seam between the pages and the numerical core: every number the app shows comes
from ``wgc`` through this module, cached on frozen inputs.

``compute(state)`` gives one :class:`Result` (or the messages of the bad fields);
``full_update(state)`` turns it into everything the design page's main callback returns
(figures, tables, readout, URL), so a benchmark can time exactly what a callback does.

Caching follows the data flow: stage 1 and its stability map depend on the car, tau and
the PD grid only, so a click on a plane reuses them (the core caches ``design_pd``,
``design_pi`` and ``plane_map``); the verdicts of the centres and of the selected points,
and the simulation, are cached here on their frozen arguments.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

import wgc
import wgc.design
import wgc.loop
import wgc.optimize
import wgc.road
import wgc.simulate
import wgc.stability

from ._state import DEFAULT_STATE, STAGE_GAINS, Inputs, parse, to_query

__all__ = [
    "StageView", "Result", "compute", "full_update", "DISPLAY_POINTS", "PSD_MAX_HZ",
    "display_series", "psd_curves", "road_height", "clear_caches",
    "optimum_key", "optimum_data", "optimise", "matching_optimum", "optimum_marks", "comparison",
]

#: samples per drawn time series (the simulation itself runs at 1 kHz)
DISPLAY_POINTS = 2000
#: the PSD is drawn up to this frequency (body and wheel modes lie below 15 Hz)
PSD_MAX_HZ = 50.0
#: the outputs drawn against time, in order (the road profile is drawn above them)
TIME_OUTPUTS = ("body_displacement", "body_acceleration", "suspension_deflection")
#: the outputs listed in the RMS table
RMS_OUTPUTS = ("body_displacement", "body_acceleration", "suspension_deflection",
               "tire_deflection", "actuator_force")

_DESIGN_OPTIONS = ("tau", "pd_step", "pd_omega_max", "pi_step", "pi_omega_max", "center")


def _design_key(inputs: Inputs) -> tuple:
    return (inputs.car,) + tuple(getattr(inputs, name) for name in _DESIGN_OPTIONS)


# -- cached calls into wgc ---------------------------------------------------------------------
def _stage1(key: tuple):
    car, *options = key
    return wgc.design.design(car, **dict(zip(_DESIGN_OPTIONS, options)), all_centers=True).pd


def _stage2(key: tuple, pd_gains: tuple[float, float]):
    car, *options = key
    kf, kd = pd_gains
    return wgc.design.design(car, **dict(zip(_DESIGN_OPTIONS, options)), kf=kf, kd=kd,
                             all_centers=True).pi


def _map(stage):
    return wgc.design.plane_map(stage)  # cached in the core on the stage


class _CentreVerdict:
    """A centre's verdict: ``stable`` from one exact root count (what the planes and the
    readout show); the full report (``rhp_roots``, ``spectral_abscissa``, ...) only when
    asked, e.g. by a download."""

    def __init__(self, quasi_polynomial):
        self._qp = quasi_polynomial
        self.stable = wgc.stability.is_stable(quasi_polynomial)

    def __getattr__(self, name):
        return getattr(wgc.stability.analyze(self._qp), name)


@functools.lru_cache(maxsize=512)
def _inner_centre(car, tau: float, kf: float, kd: float) -> _CentreVerdict:
    return _CentreVerdict(wgc.loop.inner_loop(car, tau, kf, kd))


@functools.lru_cache(maxsize=512)
def _loop_centre(car, tau: float, kf: float, kd: float, kp: float, ki: float) -> _CentreVerdict:
    return _CentreVerdict(wgc.loop.closed_loop(car, tau, kf, kd, kp, ki))


@functools.lru_cache(maxsize=512)
def _inner_verdict(car, tau: float, kf: float, kd: float):
    return wgc.stability.analyze(wgc.loop.inner_loop(car, tau, kf, kd))


@functools.lru_cache(maxsize=512)
def _loop_verdict(car, tau: float, kf: float, kd: float, kp: float, ki: float):
    return wgc.stability.analyze(wgc.loop.closed_loop(car, tau, kf, kd, kp, ki))


@functools.lru_cache(maxsize=8)
def _road(road_class: str, speed_mps: float):
    return wgc.road.road_profile(road_class=road_class, speed_mps=speed_mps)


@functools.lru_cache(maxsize=16)
def _simulation(car, tau: float, gains: tuple[float, float, float, float], road_class: str,
                speed_mps: float):
    return wgc.simulate.simulate(car, wgc.simulate.Gains(*gains), tau=tau,
                                 road=_road(road_class, speed_mps))


def clear_caches() -> None:
    for f in (_inner_centre, _loop_centre, _inner_verdict, _loop_verdict, _road, _simulation):
        f.cache_clear()


# -- results -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class StageView:
    """One gain plane as drawn: the core's stage and map, the verdict of every centre,
    the selected point and its verdict."""

    stage: object                 # wgc Stage
    map: object                   # wgc StabilityMap
    centre_verdicts: dict         # rule -> _CentreVerdict (.stable; the report on demand)
    selected: tuple[float, float]
    source: str                   # "wgc" (the chosen centre), "clicked", "typed", "optimum"
    verdict: object               # StabilityReport of the selected point for this stage


@dataclass(frozen=True)
class Result:
    inputs: Inputs
    state: dict
    pd: StageView
    pi: StageView | None          # None when no PI region can be formed for the PD gains
    pi_error: str | None
    gains: tuple | None           # (kf, kd, kp, ki), None without PI gains
    loop: object | None           # StabilityReport of the full loop
    simulation: object | None
    simulation_error: tuple[str, str] | None  # (field or "design", message)

    @property
    def stable(self) -> bool:
        return self.loop is not None and bool(self.loop.stable)


def _centre_verdicts(stage, verdict) -> dict:
    """Every centre's verdict: the chosen one's is the stage's own report, the others'
    ``verdict(gains)``."""
    return {rule: stage.report if rule == stage.center else verdict(tuple(map(float, g)))
            for rule, g in stage.centers.items() if g is not None}


def _selected(state: dict, stage_name: str, stage) -> tuple[tuple[float, float], str]:
    chosen = state.get(stage_name)
    if chosen is None:
        return tuple(float(g) for g in stage.gains), "wgc"
    g1, g2 = STAGE_GAINS[stage_name]
    return (float(chosen[g1]), float(chosen[g2])), chosen["source"]


def compute(state: dict) -> tuple[Result | None, dict[str, str]]:
    """``(Result, {})``, or ``(None, {field: message})`` when the inputs break a rule
    (field ``"design"`` for a rule that belongs to no single field). Catches exactly the
    core's ValueErrors."""
    try:
        return _compute(state)
    except ValueError as exc:  # e.g. gains so large that the root finder overflows
        return None, {_field_of(exc): _message(exc)}


def _compute(state: dict) -> tuple[Result | None, dict[str, str]]:
    inputs, errors = parse(state)
    if errors:
        return None, errors
    key = _design_key(inputs)
    car, tau = inputs.car, inputs.tau
    try:
        pd_stage = _stage1(key)
        pd_map = _map(pd_stage)
    except ValueError as exc:
        return None, {_field_of(exc): _message(exc)}
    pd_gains, pd_source = _selected(state, "pd", pd_stage)
    pd_view = StageView(
        stage=pd_stage, map=pd_map,
        centre_verdicts=_centre_verdicts(pd_stage, lambda g: _inner_centre(car, tau, *g)),
        selected=pd_gains, source=pd_source, verdict=_inner_verdict(car, tau, *pd_gains))

    pi_view, pi_error = None, None
    try:
        pi_stage = _stage2(key, pd_gains)
        pi_map = _map(pi_stage)
    except ValueError as exc:  # e.g. no PI region for an unstable inner loop
        pi_error = str(exc)
        pi_stage = None
    if pi_stage is not None:
        pi_gains, pi_source = _selected(state, "pi", pi_stage)
        pi_view = StageView(
            stage=pi_stage, map=pi_map,
            centre_verdicts=_centre_verdicts(
                pi_stage, lambda g: _loop_centre(car, tau, *pd_gains, *g)),
            selected=pi_gains, source=pi_source,
            verdict=_loop_verdict(car, tau, *pd_gains, *pi_gains))
    elif state.get("pi") is not None:
        pi_gains, _ = _selected(state, "pi", None)
    else:
        pi_gains = None

    gains = loop = simulation = simulation_error = None
    if pi_gains is not None:
        gains = (*pd_gains, *pi_gains)
        loop = pi_view.verdict if pi_view is not None else _loop_verdict(car, tau, *gains)
        try:
            simulation = _simulation(car, tau, gains, inputs.road, inputs.speed_mps)
        except ValueError as exc:
            if _field_of(exc) in ("speed", "road"):
                return None, {_field_of(exc): _message(exc)}
            # e.g. a tau that is no multiple of the 1 ms step: the design stands, the
            # simulation cannot run; the message goes next to the field it names
            simulation_error = (_field_of(exc), _message(exc))
    return Result(inputs=inputs, state=state, pd=pd_view, pi=pi_view, pi_error=pi_error,
                  gains=gains, loop=loop, simulation=simulation,
                  simulation_error=simulation_error), {}


#: the core's parameter names -> the page's fields
_FIELD_OF = {"speed_mps": "speed", "road_class": "road"}


def _field_of(exc: ValueError) -> str:
    name = getattr(exc, "parameter", None) or "design"
    name = _FIELD_OF.get(name, name)
    return name if name in DEFAULT_STATE else "design"


def _message(exc: ValueError) -> str:
    text = str(exc)
    prefix = f"{getattr(exc, 'parameter', '')}: "
    return text[len(prefix):] if _field_of(exc) != "design" and text.startswith(prefix) else text


# -- display-ready data (decimation and cropping, no numerics of the method) ------------------
#: display units of the drawn series: millimetres for lengths, m/s^2 for acceleration
_DISPLAY_SCALE = {"road": 1e3, "body_displacement": 1e3, "body_acceleration": 1.0,
                  "suspension_deflection": 1e3}


def display_series(simulation, max_points: int = DISPLAY_POINTS) -> dict:
    """At most ``max_points`` evenly spaced samples of each drawn output, as float32 in
    display units (mm, m/s^2), with ``t0``/``dt`` so the figure needs no time array. A plain
    stride keeps 100 samples/s at 20 s, which resolves the 1-15 Hz content of the outputs."""
    t = np.asarray(simulation.t_s)
    stride = max(1, int(np.ceil(t.size / max_points)))
    cut = _cut_index(simulation)
    series = {"road": (np.asarray(road_height(simulation))[::stride]
                       * _DISPLAY_SCALE["road"]).astype(np.float32)}
    for side in ("passive", "active"):
        outputs = getattr(simulation, side)
        if outputs is None:  # the core does not simulate an unstable loop
            continue
        for name in TIME_OUTPUTS:
            values = np.asarray(outputs[name])[:cut if side == "active" else None]
            series[f"{side}.{name}"] = (values[::stride] * _DISPLAY_SCALE[name]).astype(np.float32)
    return {"t0": float(t[0]), "dt": float(t[stride] - t[0]) if t.size > stride else 1.0,
            "series": series}


def psd_curves(simulation, *, show_active: bool = True, max_hz: float = PSD_MAX_HZ) -> dict:
    """PSD of body acceleration (Welch, by the core) of the passive and, when
    ``show_active``, the active car, up to ``max_hz``."""
    f_hz, pxx = simulation.psd("body_acceleration")
    keep = (f_hz > 0) & (f_hz <= max_hz)
    curves = {}
    for side in ("passive", "active"):
        if pxx.get(side) is None or (side == "active" and not show_active):
            continue
        curves[side] = (f_hz[keep].astype(np.float32), np.asarray(pxx[side])[keep].astype(np.float32))
    return curves


def road_height(simulation) -> np.ndarray:
    """The road height h (m) on ``simulation.t_s``."""
    return simulation.h_m


def _cut_index(simulation):
    cut = getattr(simulation, "cut_at_s", None)
    if cut is None:
        return None
    return int(np.searchsorted(np.asarray(simulation.t_s), cut))


# -- one full update ---------------------------------------------------------------------------
def drawn_keys(result, marks: dict | None = None) -> dict:
    """What each plane figure was drawn from: equal keys, equal figures but the selected
    point (so a click can send a ``dash.Patch`` instead of the figure). ``marks``: the
    optimum drawn on each plane (:func:`optimum_marks`)."""
    key = _design_key(result.inputs)
    marks = marks or {}
    return {"pd": repr((key, marks.get("pd"))),
            "pi": (repr((key, result.pd.selected, marks.get("pi")))
                   if result.pi is not None else None)}


def full_update(state: dict, drawn: dict | None = None, optimum: dict | None = None) -> dict:
    """Everything the design page's main callback returns for ``state``, by output name:
    ``errors`` ({field: message}; when not empty every other key is absent, so the page
    keeps its last good results), ``notes`` ({field: message} that do not stop the design,
    e.g. a tau the simulation cannot delay exactly), ``query``, ``drawn`` (:func:`drawn_keys`), ``pd_figure``, ``pi_figure``, ``time_figure``,
    ``psd_figure``, ``rms_table``, ``readout``, ``banner``, ``hints``, ``shown_gains``,
    ``optimum`` (``optimum`` if it was computed for these inputs, else None).

    ``drawn``: the keys the browser's plane figures were drawn from (``None``: nothing
    drawn yet); a plane whose key is unchanged gets a ``dash.Patch`` of its selected point.
    ``optimum``: the stored optimum (:func:`optimum_data`), marked on the planes when it
    belongs to these inputs."""
    from . import _figures, _panels

    result, errors = compute(state)
    if errors:
        return {"errors": errors}
    sim = result.simulation
    no_simulation = ("No simulation: " + (result.simulation_error[1] if result.simulation_error
                                          else "there are no PI gains for these PD gains"))
    show_active = (result.stable and sim is not None and bool(sim.stable)
                   and sim.active is not None)
    marks = optimum_marks(result, optimum)
    keys, drawn = drawn_keys(result, marks), drawn or {}

    def plane(name, view, title):
        if view is None:
            return _figures.empty_plane(result.pi_error)
        if keys[name] is not None and keys[name] == drawn.get(name):
            return _figures.selected_patch(view, optimum=marks[name])
        return _figures.plane_figure(view, title=title, optimum=marks[name])

    return {
        "errors": {},
        "query": to_query(state),
        "drawn": keys,
        "pd_figure": plane("pd", result.pd, "Stage 1: PD plane"),
        "pi_figure": plane("pi", result.pi, "Stage 2: PI plane"),
        "notes": {result.simulation_error[0]: "simulation: " + result.simulation_error[1]}
                 if result.simulation_error else {},
        "time_figure": (_figures.time_figure(display_series(sim), show_active=show_active)
                        if sim is not None else _figures.empty_figure(no_simulation)),
        "psd_figure": (_figures.psd_figure(psd_curves(sim, show_active=show_active))
                       if sim is not None else _figures.empty_figure(no_simulation)),
        "rms_table": _panels.rms_table(sim, show_active=show_active),
        "readout": _panels.readout(result),
        "banner": _panels.banner(result),
        "hints": _panels.omega_hints(result),
        "shown_gains": _panels.shown_gains(result),
        "optimum": matching_optimum(result.inputs, optimum),
    }


# -- the optimum and the candidates (issue 8) -------------------------------------------------
def optimum_key(inputs: Inputs) -> dict:
    """What an optimum depends on, JSON-safe: the car, tau, the road class and the speed.
    Not the grids nor the centre rule: the search starts from the two-stage eq. 12 design
    on the core's default grids and holds its kf."""
    return {**dataclasses.asdict(inputs.car), "tau": inputs.tau, "road": inputs.road,
            "speed_mps": inputs.speed_mps}


def optimum_data(optimum, inputs: Inputs) -> dict:
    """The JSON-safe store of a ``wgc.optimize.Optimum``: the gains, the key numbers and
    the inputs it was computed for (:func:`optimum_key`)."""
    return {"inputs": optimum_key(inputs),
            **{name: float(g) for name, g in zip(wgc.optimize.GAIN_NAMES, optimum.gains)},
            "stable": bool(optimum.stable), "spectral_abscissa": float(optimum.spectral_abscissa),
            "feasible": bool(optimum.feasible), "sigma_min": float(optimum.sigma_min),
            "improvement_pct": optimum.improvement_pct,
            "start_improvement_pct": optimum.start_improvement_pct,
            "iterations": int(optimum.iterations), "evaluations": int(optimum.evaluations),
            "seconds": float(optimum.seconds)}


def optimise(state: dict, *, maxiter: int = 100, progress=None) -> tuple[dict | None, dict]:
    """``(optimum_data, {})`` of ``wgc.optimize.optimize`` for the car, tau and road of
    ``state``, or ``(None, {field: message})``. ``progress(generation, best_value)`` as in
    the core. No verifying simulation: selecting the optimum simulates it like any point."""
    inputs, errors = parse(state)
    if errors:
        return None, errors
    try:
        optimum = wgc.optimize.optimize(inputs.car, tau=inputs.tau, road_class=inputs.road,
                                        speed_mps=inputs.speed_mps, maxiter=maxiter,
                                        verify=False, progress=progress)
    except ValueError as exc:  # e.g. no WGC design to start from
        return None, {_field_of(exc): _message(exc)}
    return optimum_data(optimum, inputs), {}


def matching_optimum(inputs: Inputs, optimum: dict | None) -> dict | None:
    """``optimum`` if it was computed for ``inputs`` (a changed model makes it stale)."""
    if not isinstance(optimum, dict) or optimum.get("inputs") != optimum_key(inputs):
        return None
    try:  # a store the page did not write (a crafted request) is no optimum
        finite = all(math.isfinite(float(optimum[name])) for name in ("kf", "kd", "kp", "ki"))
    except (KeyError, TypeError, ValueError):
        return None
    return optimum if finite else None


def optimum_marks(result: Result, optimum: dict | None) -> dict:
    """Where the optimum is drawn: ``{"pd": (kf, kd) | None, "pi": (kp, ki) | None}``. The
    PI plane depends on the PD gains, so it shows the optimum only while they are the
    optimum's."""
    shown = matching_optimum(result.inputs, optimum)
    if shown is None:
        return {"pd": None, "pi": None}
    pd = (shown["kf"], shown["kd"])
    on_pi = result.pi is not None and tuple(map(float, result.pd.selected)) == pd
    return {"pd": pd, "pi": (shown["kp"], shown["ki"]) if on_pi else None}


def comparison(state: dict, optimum: dict | None = None, *,
               fastest: bool = False) -> tuple[list[dict] | None, dict]:
    """``(rows, {})``: ``wgc.optimize.compare`` for the inputs of ``state`` (the centres,
    the fastest decay when ``fastest``, the optimum when it belongs to these inputs, and
    the selected gains as ``"user"``), or ``(None, {field: message})``. Without PI gains
    the user row holds no gains."""
    result, errors = compute(state)
    if errors:
        return None, errors
    inputs = result.inputs
    common = dict(tau=inputs.tau, road_class=inputs.road, speed_mps=inputs.speed_mps)
    try:
        rows = wgc.optimize.compare(inputs.car, **common, fastest=fastest)
        shown = matching_optimum(inputs, optimum)
        extra = [("optimum", shown and tuple(shown[n] for n in wgc.optimize.GAIN_NAMES)),
                 ("user", result.gains)]
        for name, gains in extra:
            if gains is None:
                if name == "user":
                    rows.append({"name": name, "label": wgc.optimize.CANDIDATES[name],
                                 **dict.fromkeys(wgc.optimize.GAIN_NAMES), "stable": None,
                                 "spectral_abscissa": None, "improvement_pct": None,
                                 "rms": None})
                continue
            # compare's "user" row is the one row it computes for given gains
            row = wgc.optimize.compare(inputs.car, **common, user=gains, fastest=False)[-1]
            rows.append({**row, "name": name, "label": wgc.optimize.CANDIDATES[name]})
    except ValueError as exc:
        return None, {_field_of(exc): _message(exc)}
    return rows, {}


# -- the method page's numbers -----------------------------------------------------------------
#: what the paper prints (Section 2-3), for the side-by-side table; the source of each is
#: named in the method page
PAPER = {
    "plant_num": (-0.019908, 1.7927e-8, -9.5276),
    "plant_den": (1.0, 11.9446, 3518.955, 5716.5781, 142914.4519),
    "kf_star": 15000.0, "pd_omega_max": 15.8, "pd_gains": (-1703.0, -1421.0),
    "pi_gains_printed": "(-5185, -120) 20870",
    "improvement_pct": {"body_displacement": 16.6, "body_acceleration": 21.0},
}


@functools.lru_cache(maxsize=1)
def method_numbers() -> dict:
    """Every number of the method page, computed by the core (nothing typed in)."""
    car = wgc.QuarterCar()
    text_car = wgc.QuarterCar(m1=338.8, k2=15000.0)  # the values in the paper's text
    auto = wgc.design.design(car)
    paper_grid = wgc.design.design(car, pd_omega_max=PAPER["pd_omega_max"])
    printed = wgc.design.design(car, pd_omega_max=PAPER["pd_omega_max"], center="printed")
    paper_pd = wgc.design.design(car, kf=PAPER["pd_gains"][0], kd=PAPER["pd_gains"][1])
    slow = wgc.design.design(car, tau=0.2)
    pd_map = wgc.design.plane_map(auto.pd)
    kf_wgc = auto.pd.gains[0]
    column = int(np.argmin(np.abs(np.asarray(pd_map.g1) - kf_wgc)))
    stable_kd = np.asarray(pd_map.g2)[np.asarray(pd_map.stable)[:, column]]
    numbers = {
        "plant": car.plant_num_den(), "text_plant": text_car.plant_num_den(),
        "auto": auto, "paper_grid": paper_grid, "printed": printed, "paper_pd": paper_pd,
        "slow": slow, "slow_verdict": _inner_verdict(car, 0.2, *map(float, slow.pd.gains)),
        "column_kf": float(np.asarray(pd_map.g1)[column]),
        "column_cell": float(pd_map.g2[1] - pd_map.g2[0]),
        "stable_kd": (float(stable_kd.min()), float(stable_kd.max())) if stable_kd.size else None,
        "region_kd": (float(np.min(auto.pd.g2)), float(np.max(auto.pd.g2))),
        "improvement_pct": None,
    }
    sim = _simulation(car, 0.1, (*map(float, auto.pd.gains), *map(float, auto.pi.gains)), "C", 30.0)
    numbers["improvement_pct"] = dict(sim.improvement_pct)
    return numbers
