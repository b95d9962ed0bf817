"""Gains that minimise the RMS body acceleration inside the exact stable set (issue 8).

Problem, over ``x = (kf, kd, kp, ki)`` on an ISO 8608 road::

    minimise    rms(z1'') / rms_passive(z1'')                       (comfort)
    subject to  every root of the delayed loop has Re s <= -sigma_min  (exact, no Pade)
                rms(z1 - z2) <= rms_passive(z1 - z2)                 (rattle space)
                rms(fu) <= force_limit_n                             (optional)

The RMS values are the stationary ones of the frequency domain,
``rms^2 = integral |H(j 2 pi f)|^2 G(f) df`` over the ISO band, with the exact delay
``e^{-j omega tau}`` in ``H`` (:func:`_rms`); the plant's responses on the band are computed
once per car and road, so one evaluation costs about a millisecond. The stability
constraint is decided by the argument principle on ``Delta(s - sigma_min)``
(:func:`wgc.stability.rhp_count` of the shifted quasi-polynomial): it counts the roots
right of ``-sigma_min``, which also grades an infeasible point.

The loop sees ``kf`` and ``kp`` only through their sum: ``C_PD + C_PI = (kf + kp) +
kd N s/(s + N) + ki/s``. A search over all four gains would wander along a line of equal
loops, so the search is over ``(kd, kp, ki)`` with ``kf`` held at the WGC's value (the
PD gain of stage 1); any other split of ``kf + kp`` is the same loop.

Search: :func:`scipy.optimize.differential_evolution` (seeded, ``workers=1``, no polish)
inside the bounding box of the exact stable sets of both design planes, from a Latin
hypercube that contains the WGC point and the other centres; then Nelder-Mead from the
best point. Constraints enter as a graded penalty: an unstable point is worse than a
stable one that breaks a limit, which is worse than any feasible point. The final point is
re-analysed with :func:`wgc.stability.analyze` (certified spectral abscissa) and checked
against the exact-delay time simulation (:func:`wgc.simulate.simulate`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import optimize as _scipy_optimize
from scipy.stats import qmc

from .car import OUTPUTS, QuarterCar
from .centers import CENTER_RULES
from .design import design, plane_map, plane_window
from .errors import ParameterError, RegionError, check_finite, check_nonnegative, check_positive
from .limits import MAX_OPTIMIZE_ITERATIONS, MAX_OPTIMIZE_POPSIZE, MAX_POLISH_EVALUATIONS
from .loop import DEFAULT_FILTER, check_tau, closed_loop, inner_loop, pd_num_den, pi_num_den
from .road import (DEFAULT_ROAD_CLASS, DEFAULT_SPEED_MPS, band_quadrature, check_road_class,
                   check_seed, check_speed)
from .simulate import ALL_OUTPUTS, IMPROVED_OUTPUTS, Gains, improvement_pct, simulate
from .stability import analyze, rhp_count, shifted

__all__ = ["Optimum", "optimize", "compare", "search_bounds", "fastest_decay", "CANDIDATES",
           "GAIN_NAMES"]

GAIN_NAMES = ("kf", "kd", "kp", "ki")

#: candidate name -> label, in the order of :func:`compare`'s rows
CANDIDATES = {
    **CENTER_RULES,
    "fastest-decay": "fastest decay (most negative spectral abscissa)",
    "optimum": "optimum (least RMS body acceleration, constrained)",
    "user": "your gains",
}

#: frequencies of the RMS integral: log-spaced over the ISO band (the grid of
#: :func:`wgc.frequency.frequency_rms`, method "integral"); at 30 m/s the step near the top
#: of the band is 0.15 rad/s, well below the half-width of any root with Re s <= -0.5
_POINTS = 20_000
#: penalty levels: any feasible value (an acceleration ratio) is far below both
_UNSTABLE = 1e6
_VIOLATED = 1e3
#: time simulation that verifies the optimum: long enough for the start-up transient to
#: weigh little in the RMS
_VERIFY_DURATION_S = 40.0
_VERIFY_DT_S = 1e-3


# -- frequency-domain RMS -----------------------------------------------------------------
@lru_cache(maxsize=16)
def _band(car: QuarterCar, road_class: str, speed_mps: float):
    """Plant responses on the band's grid and the trapezoid weights times the road PSD.

    Returns ``(s, g_h, g_fu, weights)``: ``g_h[:, i]``, ``g_fu[:, i]`` are the responses of
    output ``OUTPUTS[i]`` to ``h`` and ``fu`` at ``s = j 2 pi f``, from
    ``C (sI - A)^-1 B + D``.
    """
    f, weights = band_quadrature(road_class, speed_mps, _POINTS)
    s = 2j * np.pi * f
    a, b, c, d = car.state_matrices()
    x = np.linalg.solve(s[:, None, None] * np.eye(4) - a,
                        np.broadcast_to(b.astype(complex), (s.size, 4, 2)))
    g = c @ x + d
    arrays = (s, np.ascontiguousarray(g[:, :, 0]), np.ascontiguousarray(g[:, :, 1]), weights)
    for array in arrays:
        array.setflags(write=False)
    return arrays


def _weighted_rms(weights: np.ndarray, responses: np.ndarray) -> np.ndarray:
    return np.sqrt(np.abs(responses) ** 2 @ weights)


@lru_cache(maxsize=16)
def _passive_rms(car: QuarterCar, road_class: str, speed_mps: float) -> dict:
    _, g_h, _, weights = _band(car, road_class, speed_mps)
    values = _weighted_rms(weights, g_h.T)
    out = {name: float(v) for name, v in zip(OUTPUTS, values)}
    out["actuator_force"] = 0.0
    return out


def _active_rms(car: QuarterCar, gains, tau: float, road_class: str, speed_mps: float,
                n_filter: float = DEFAULT_FILTER) -> dict:
    """Stationary RMS of every output of :data:`ALL_OUTPUTS` for a *stable* loop.

    ``y = z1 - z2``, ``fu = -e^{-s tau} K y`` with ``K = n_K/d_K = C_PD + C_PI``, so
    ``fu/h = -e^{-s tau} n_K G_y,h / (d_K + e^{-s tau} n_K G_y,fu)`` and every output is
    ``G_h + G_fu fu/h``.
    """
    s, g_h, g_fu, weights = _band(car, road_class, speed_mps)
    kf, kd, kp, ki = gains
    n_pd, d_pd = pd_num_den(kf, kd, n_filter)
    n_pi, d_pi = pi_num_den(kp, ki)
    n_k = np.polyval(np.polyadd(np.polymul(n_pd, d_pi), np.polymul(n_pi, d_pd)), s)
    d_k = np.polyval(np.polymul(d_pd, d_pi), s)
    delayed = np.exp(-tau * s) * n_k
    sd = OUTPUTS.index("suspension_deflection")
    force = -delayed * g_h[:, sd] / (d_k + delayed * g_fu[:, sd])
    responses = np.column_stack([g_h + g_fu * force[:, None], force])
    values = _weighted_rms(weights, responses.T)
    return {name: float(v) for name, v in zip(ALL_OUTPUTS, values)}


def _rms(car: QuarterCar, gains, tau: float, road_class: str, speed_mps: float) -> dict:
    """``{"passive": {...}, "active": {...}}``: the frequency-domain RMS of every output on
    the ISO band of ``road_class`` at ``speed_mps`` (m/s); ``gains = (kf, kd, kp, ki)``.
    Meaningful for a stable loop only (the caller decides stability)."""
    return {"passive": dict(_passive_rms(car, road_class, speed_mps)),
            "active": _active_rms(car, tuple(gains), tau, road_class, speed_mps)}


def _improvements(rms: dict) -> dict:
    return {name: improvement_pct(rms["passive"][name], rms["active"][name])
            for name in IMPROVED_OUTPUTS}


# -- inputs -------------------------------------------------------------------------------
def _check_car(car) -> QuarterCar:
    car = QuarterCar() if car is None else car
    if not isinstance(car, QuarterCar):
        raise ParameterError("car", f"must be a QuarterCar, got {type(car).__name__}")
    return car


def _check_int(name: str, value, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise ParameterError(name, f"must be an integer between {low} and {high}, got {value!r}")
    return int(value)


def _check_gains(name: str, gains) -> tuple[float, float, float, float]:
    if isinstance(gains, Gains):
        gains = gains.as_dict()
    if isinstance(gains, dict):
        missing = [k for k in GAIN_NAMES if k not in gains]
        if missing:
            raise ParameterError(name, f"needs kf, kd, kp and ki, missing {', '.join(missing)}")
        gains = [gains[k] for k in GAIN_NAMES]
    try:
        values = list(gains)
    except TypeError:
        raise ParameterError(name, f"must be four gains (kf, kd, kp, ki), got {gains!r}") from None
    if len(values) != 4:
        raise ParameterError(name, f"must be four gains (kf, kd, kp, ki), got {len(values)}")
    return tuple(check_finite(k, v) for k, v in zip(GAIN_NAMES, values))


# -- search box ---------------------------------------------------------------------------
def _centres(car: QuarterCar, tau: float) -> dict:
    """Gains of every design centre (each rule on both stages), None where it cannot be
    formed."""
    out = {}
    for rule in CENTER_RULES:
        try:
            d = design(car, tau=tau, center=rule)
        except RegionError:
            out[rule] = None
            continue
        out[rule] = (*d.pd.gains, *d.pi.gains)
    return out


def search_bounds(car: QuarterCar | None = None, *, tau: float = 0.1,
                  margin: float = 0.1) -> tuple[tuple[float, float], ...]:
    """``((kf_lo, kf_hi), (kd_lo, kd_hi), (kp_lo, kp_hi), (ki_lo, ki_hi))``.

    The bounding box of the exact stable cells of each stage's map (the PD plane, and the
    PI plane for the WGC's PD gains), ``margin`` of its size wider on every side, and
    widened to hold every design centre. A plane without stable cells falls back to its
    :func:`~wgc.design.plane_window`.
    """
    car = _check_car(car)
    tau = check_tau(tau)
    margin = check_nonnegative("margin", margin)
    d = design(car, tau=tau, all_centers=True)
    box = []
    for stage in (d.pd, d.pi):
        m = plane_map(stage)
        cols = np.flatnonzero(m.stable.any(axis=0))
        rows = np.flatnonzero(m.stable.any(axis=1))
        if cols.size:
            cell1, cell2 = np.ptp(m.g1) / (len(m.g1) - 1), np.ptp(m.g2) / (len(m.g2) - 1)
            limits = [(m.g1[cols[0]] - cell1, m.g1[cols[-1]] + cell1),
                      (m.g2[rows[0]] - cell2, m.g2[rows[-1]] + cell2)]
        else:
            limits = list(plane_window(stage, margin=0.0))
        for lo, hi in limits:
            width = hi - lo
            box.append([lo - margin * width, hi + margin * width])
    for gains in _centres(car, tau).values():
        if gains is not None:
            for side, g in zip(box, gains):
                side[0], side[1] = min(side[0], g), max(side[1], g)
    return tuple((float(lo), float(hi)) for lo, hi in box)


def _loop_bounds(car: QuarterCar, tau: float, centres: dict) -> tuple[tuple[float, float], ...]:
    """Bounds of ``(kd, kp, ki)`` with ``kf`` at the WGC's value: :func:`search_bounds`, the
    ``kp`` side widened to hold every centre's ``kf + kp - kf_WGC`` (the same loop)."""
    box = search_bounds(car, tau=tau)
    kf = centres["eq12"][0]
    same_loop_kp = [g[0] + g[2] - kf for g in centres.values() if g is not None]
    kp_side = (min(box[2][0], *same_loop_kp), max(box[2][1], *same_loop_kp))
    return (box[1], kp_side, box[3])


# -- the penalised objective --------------------------------------------------------------
class _Problem:
    """The objective over ``u`` in the unit cube: ``(kd, kp, ki) = lo + u (hi - lo)`` with
    ``kf`` fixed (only ``kf + kp`` reaches the loop), and its evaluation counter."""

    def __init__(self, car, tau, road_class, speed_mps, sigma_min, force_limit_n, kf, bounds):
        self.car, self.tau, self.road_class, self.speed_mps = car, tau, road_class, speed_mps
        self.sigma_min, self.force_limit_n, self.kf = sigma_min, force_limit_n, kf
        # a hair inside the limit, so that the certified abscissa of the optimum (on the
        # constraint, as a rule) is not above -sigma_min by rounding
        self.shift = sigma_min * (1 + 1e-6) + 1e-9
        self.lo = np.array([b[0] for b in bounds])
        self.width = np.array([b[1] - b[0] for b in bounds])
        self.passive = _passive_rms(car, road_class, speed_mps)
        self.evaluations = 0

    def gains(self, u) -> tuple[float, float, float, float]:
        kd, kp, ki = self.lo + np.clip(u, 0.0, 1.0) * self.width
        return (self.kf, float(kd), float(kp), float(ki))

    def unit(self, gains) -> np.ndarray:
        """``u`` of the loop equal to ``gains`` (its ``kf + kp`` moved onto ``kp``)."""
        kf, kd, kp, ki = gains
        x = np.array([kd, kf + kp - self.kf, ki])
        return np.clip((x - self.lo) / self.width, 0.0, 1.0)

    def violation(self, active: dict) -> float:
        """Sum of the relative excesses over the RMS limits (0 when feasible)."""
        name = "suspension_deflection"
        excess = max(0.0, active[name] / self.passive[name] - 1.0)
        if self.force_limit_n is not None:
            excess += max(0.0, active["actuator_force"] / self.force_limit_n - 1.0)
        return excess

    def __call__(self, u) -> float:
        self.evaluations += 1
        x = self.gains(u)
        qp = closed_loop(self.car, self.tau, *x)
        beyond = rhp_count(shifted(qp, -self.shift))  # roots with Re s > -sigma_min
        if beyond != 0:
            return _UNSTABLE * (1.0 + (beyond if beyond > 0 else 1))
        active = _active_rms(self.car, x, self.tau, self.road_class, self.speed_mps)
        excess = self.violation(active)
        if excess > 0:
            return _VIOLATED * (1.0 + excess)
        return active["body_acceleration"] / self.passive["body_acceleration"]


# -- result -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Optimum:
    """Result of :func:`optimize`.

    ``rms`` is ``{"passive": {...}, "active": {...}}`` (frequency domain, every output of
    :data:`wgc.simulate.ALL_OUTPUTS`; SI units), ``improvement_pct`` the four plant
    outputs' ``100 (1 - active/passive)``. ``constraints`` maps each constraint to
    ``{"value", "limit", "satisfied"}``. ``feasible`` is False when no point met every
    constraint (the least infeasible one is reported). ``start`` holds the WGC gains
    (eq. 12, both stages) and ``start_improvement_pct`` theirs on the same road (None if
    the WGC loop is unstable). ``simulation`` is the time simulation of the optimum
    (``{"rms", "improvement_pct", "duration_s", "dt_s", "seed"}``) or None if not run.
    ``iterations`` counts differential-evolution generations plus Nelder-Mead iterations,
    ``evaluations`` objective evaluations, ``seconds`` the wall time. ``kf`` is the WGC's
    (only ``kf + kp`` reaches the loop, see the module notes); ``inner_loop`` is the
    stability of the PD loop ``(kf, kd)`` alone, eq. 7 (``{"stable",
    "spectral_abscissa"}``), for reference: it is no constraint.
    """

    kf: float
    kd: float
    kp: float
    ki: float
    stable: bool
    spectral_abscissa: float
    feasible: bool
    rms: dict
    improvement_pct: dict | None
    constraints: dict
    iterations: int
    evaluations: int
    seconds: float
    start: dict
    start_improvement_pct: dict | None
    bounds: dict
    tau: float
    road_class: str
    speed_mps: float
    sigma_min: float
    force_limit_n: float | None
    seed: int
    inner_loop: dict
    simulation: dict | None = None

    @property
    def gains(self) -> tuple[float, float, float, float]:
        return (self.kf, self.kd, self.kp, self.ki)

    def as_dict(self) -> dict:
        """The JSON contract of ``python -m wgc optimize --json``."""
        return {
            "kf": self.kf, "kd": self.kd, "kp": self.kp, "ki": self.ki,
            "stable": self.stable, "spectral_abscissa": self.spectral_abscissa,
            "rms": self.rms, "improvement_pct": self.improvement_pct,
            "feasible": self.feasible, "constraints": self.constraints,
            "iterations": self.iterations, "evaluations": self.evaluations,
            "seconds": self.seconds,
            "start": {**self.start, "improvement_pct": self.start_improvement_pct},
            "bounds": self.bounds, "inner_loop": self.inner_loop,
            "simulation": self.simulation,
            "tau": self.tau, "road_class": self.road_class, "speed_mps": self.speed_mps,
            "sigma_min": self.sigma_min, "force_limit_n": self.force_limit_n, "seed": self.seed,
        }


def _verify(car, gains, tau, road_class, speed_mps, seed) -> dict:
    """Time simulation of the optimum (exact delay: ``dt`` divides ``tau``)."""
    dt = tau / np.ceil(tau / _VERIFY_DT_S) if tau > 0 else _VERIFY_DT_S
    sim = simulate(car, Gains(*gains), tau=tau, road_class=road_class, speed_mps=speed_mps,
                   duration_s=_VERIFY_DURATION_S, dt_s=float(dt), seed=seed)
    return {"stable": sim.stable, "rms": sim.rms, "improvement_pct": sim.improvement_pct,
            "duration_s": _VERIFY_DURATION_S, "dt_s": float(dt), "seed": seed}


def optimize(car: QuarterCar | None = None, *, tau: float = 0.1,
             road_class: str = DEFAULT_ROAD_CLASS, speed_mps: float = DEFAULT_SPEED_MPS,
             sigma_min: float = 0.5, force_limit_n: float | None = None, seed: int = 0,
             maxiter: int = 100, popsize: int = 10, polish_evaluations: int = 600,
             verify: bool = True, progress=None) -> Optimum:
    """PI-PD gains of least RMS body acceleration inside the exact stable set.

    Parameters
    ----------
    car : the quarter car (default :class:`~wgc.car.QuarterCar`).
    tau : input delay (s).
    road_class, speed_mps : ISO 8608 road class ("A" to "H") and speed (m/s).
    sigma_min : required decay rate (1/s): every root must have ``Re s <= -sigma_min``.
    force_limit_n : optional limit on the RMS actuator force (N).
    seed : seeds the Latin hypercube and the differential evolution (same seed, same
        optimum) and the road of the verifying simulation.
    maxiter, popsize : differential-evolution generations and population multiplier
        (``3 popsize`` members: the search is over ``kd, kp, ki``, see the module notes).
    polish_evaluations : budget of the Nelder-Mead polish.
    verify : run the time simulation of the optimum (``Optimum.simulation``).
    progress : optional ``progress(generation, best_value)`` called after every generation;
        the value is the acceleration ratio active/passive for a feasible point (penalties
        are 1e3 and more). Returning True stops the search (the polish still runs).

    Returns
    -------
    Optimum
    """
    started = time.perf_counter()
    car = _check_car(car)
    tau = check_tau(tau)
    road_class = check_road_class(road_class)
    speed_mps = check_speed(speed_mps)
    sigma_min = check_nonnegative("sigma_min", sigma_min)
    if force_limit_n is not None:
        force_limit_n = check_positive("force_limit_n", force_limit_n)
    seed = check_seed(seed)
    maxiter = _check_int("maxiter", maxiter, 1, MAX_OPTIMIZE_ITERATIONS)
    popsize = _check_int("popsize", popsize, 2, MAX_OPTIMIZE_POPSIZE)
    polish_evaluations = _check_int("polish_evaluations", polish_evaluations, 0,
                                    MAX_POLISH_EVALUATIONS)
    if progress is not None and not callable(progress):
        raise ParameterError("progress", f"must be callable or None, got {progress!r}")

    centres = _centres(car, tau)
    start = centres["eq12"]
    if start is None:
        design(car, tau=tau)  # raises the RegionError that says why
    bounds = _loop_bounds(car, tau, centres)
    problem = _Problem(car, tau, road_class, speed_mps, sigma_min, force_limit_n, start[0], bounds)

    # the population: the centres first (the WGC point among them), then a Latin hypercube
    members = 3 * popsize
    seeded = [problem.unit(g) for g in centres.values() if g is not None][:members]
    sampler = qmc.LatinHypercube(d=3, rng=np.random.default_rng(seed))
    init = np.vstack([np.array(seeded).reshape(-1, 3), sampler.random(members - len(seeded))])

    generation = 0

    def callback(intermediate_result):
        nonlocal generation
        generation += 1
        if progress is not None:
            return bool(progress(generation, float(intermediate_result.fun)))
        return False

    unit_bounds = [(0.0, 1.0)] * 3
    result = _scipy_optimize.differential_evolution(
        problem, unit_bounds, maxiter=maxiter, init=init, rng=seed, polish=False, workers=1,
        updating="immediate", tol=1e-6, callback=callback)
    best_u, best_value, iterations = np.array(result.x), float(result.fun), int(result.nit)

    if polish_evaluations > 0:
        simplex = best_u + np.vstack([np.zeros(3), 0.02 * np.eye(3)])
        simplex = np.where(simplex > 1.0, best_u - 0.02, simplex)
        polished = _scipy_optimize.minimize(
            problem, best_u, method="Nelder-Mead", bounds=unit_bounds,
            options={"maxfev": polish_evaluations, "xatol": 1e-5, "fatol": 1e-7,
                     "initial_simplex": simplex})
        iterations += int(polished.nit)
        if polished.fun <= best_value:
            best_u, best_value = np.array(polished.x), float(polished.fun)

    gains = problem.gains(best_u)
    report = analyze(closed_loop(car, tau, *gains))
    stable = bool(report.stable)
    rms = _rms(car, gains, tau, road_class, speed_mps)
    if not stable:
        rms["active"] = None
    active = rms["active"] or dict.fromkeys(ALL_OUTPUTS)
    sd, fu = "suspension_deflection", "actuator_force"
    constraints = {
        "spectral_abscissa": {"value": report.spectral_abscissa, "limit": -sigma_min,
                              "satisfied": stable and report.spectral_abscissa <= -sigma_min},
        "suspension_deflection_rms": {"value": active[sd], "limit": rms["passive"][sd],
                                      "satisfied": stable and active[sd] <= rms["passive"][sd]},
        "actuator_force_rms": {"value": active[fu], "limit": force_limit_n,
                               "satisfied": stable and (force_limit_n is None
                                                        or active[fu] <= force_limit_n)},
    }
    feasible = all(c["satisfied"] for c in constraints.values())
    inner = analyze(inner_loop(car, tau, gains[0], gains[1]))
    start_report = analyze(closed_loop(car, tau, *start))
    start_improvement = (_improvements(_rms(car, start, tau, road_class, speed_mps))
                         if start_report.stable else None)
    simulation = _verify(car, gains, tau, road_class, speed_mps, seed) if verify and stable else None
    return Optimum(
        *gains, stable=stable, spectral_abscissa=float(report.spectral_abscissa),
        feasible=feasible, rms=rms, improvement_pct=_improvements(rms) if stable else None,
        constraints=constraints, iterations=iterations, evaluations=problem.evaluations,
        seconds=time.perf_counter() - started,
        start=dict(zip(GAIN_NAMES, start)), start_improvement_pct=start_improvement,
        bounds={"kf": [start[0], start[0]],
                **{k: list(b) for k, b in zip(GAIN_NAMES[1:], bounds)}},
        tau=tau, road_class=road_class,
        speed_mps=speed_mps, sigma_min=sigma_min, force_limit_n=force_limit_n, seed=seed,
        inner_loop={"stable": bool(inner.stable),
                    "spectral_abscissa": float(inner.spectral_abscissa)},
        simulation=simulation)


# -- fastest decay ------------------------------------------------------------------------
def fastest_decay(car: QuarterCar | None = None, *, tau: float = 0.1, start=None,
                  evaluations: int = 100) -> tuple[tuple[float, float, float, float], float]:
    """``(gains, spectral_abscissa)``: Nelder-Mead on the certified spectral abscissa
    (:func:`~wgc.stability.analyze`) over ``(kd, kp, ki)`` (``kf`` held at the start's, as
    in :func:`optimize`) from ``start`` (default: the WGC point). A local search: the
    fastest decay near the start, not a global one."""
    car = _check_car(car)
    tau = check_tau(tau)
    evaluations = _check_int("evaluations", evaluations, 1, MAX_POLISH_EVALUATIONS)
    centres = _centres(car, tau)
    start = centres["eq12"] if start is None else _check_gains("start", start)
    bounds = _loop_bounds(car, tau, {**centres, "eq12": start})
    problem = _Problem(car, tau, DEFAULT_ROAD_CLASS, DEFAULT_SPEED_MPS, 0.0, None, start[0],
                       bounds)

    def abscissa(u):
        value = analyze(closed_loop(car, tau, *problem.gains(u))).spectral_abscissa
        return float(value) if np.isfinite(value) else 1e6

    u0 = problem.unit(start)
    simplex = u0 + np.vstack([np.zeros(3), 0.02 * np.eye(3)])
    simplex = np.where(simplex > 1.0, u0 - 0.02, simplex)
    result = _scipy_optimize.minimize(abscissa, u0, method="Nelder-Mead", bounds=[(0, 1)] * 3,
                                      options={"maxfev": evaluations, "initial_simplex": simplex,
                                               "xatol": 1e-6, "fatol": 1e-6})
    gains = problem.gains(result.x if result.fun <= abscissa(u0) else u0)
    return gains, float(analyze(closed_loop(car, tau, *gains)).spectral_abscissa)


# -- comparison table ---------------------------------------------------------------------
def _row(name: str, gains, car, tau, road_class, speed_mps) -> dict:
    row = {"name": name, "label": CANDIDATES[name]}
    if gains is None:
        return {**row, **dict.fromkeys(GAIN_NAMES), "stable": None, "spectral_abscissa": None,
                "improvement_pct": None, "rms": None}
    report = analyze(closed_loop(car, tau, *gains))
    rms = _rms(car, gains, tau, road_class, speed_mps) if report.stable else None
    return {**row, **dict(zip(GAIN_NAMES, (float(g) for g in gains))),
            "stable": bool(report.stable), "spectral_abscissa": float(report.spectral_abscissa),
            "improvement_pct": _improvements(rms) if rms else None,
            "rms": rms["active"] if rms else None}


def compare(car: QuarterCar | None = None, *, tau: float = 0.1,
            road_class: str = DEFAULT_ROAD_CLASS, speed_mps: float = DEFAULT_SPEED_MPS,
            user=None, optimum: Optimum | None = None, fastest: bool = True,
            fastest_evaluations: int = 100) -> list[dict]:
    """One row per candidate, in the order of :data:`CANDIDATES`.

    Each row: ``name``, ``label``, ``kf``, ``kd``, ``kp``, ``ki``, ``stable``,
    ``spectral_abscissa`` (certified), ``improvement_pct`` (frequency domain, the four
    plant outputs; None for an unstable loop) and ``rms`` (active, every output). The
    design centres are the two-stage design with that rule on both stages; a centre that
    cannot be formed has None everywhere. ``fastest-decay`` is included when ``fastest``
    (:func:`fastest_decay`, a few seconds), ``optimum`` when given (an :class:`Optimum`
    for the same car, delay and road), ``user`` when given (four gains, a dict with kf, kd,
    kp, ki, or a :class:`~wgc.simulate.Gains`).
    """
    car = _check_car(car)
    tau = check_tau(tau)
    road_class = check_road_class(road_class)
    speed_mps = check_speed(speed_mps)
    if optimum is not None and not isinstance(optimum, Optimum):
        raise ParameterError("optimum", f"must be an Optimum or None, got {type(optimum).__name__}")
    user = None if user is None else _check_gains("user", user)
    rows = [_row(rule, gains, car, tau, road_class, speed_mps)
            for rule, gains in _centres(car, tau).items()]
    if fastest:
        gains, _ = fastest_decay(car, tau=tau, evaluations=fastest_evaluations)
        rows.append(_row("fastest-decay", gains, car, tau, road_class, speed_mps))
    if optimum is not None:
        rows.append(_row("optimum", optimum.gains, car, tau, road_class, speed_mps))
    if user is not None:
        rows.append(_row("user", user, car, tau, road_class, speed_mps))
    return rows
