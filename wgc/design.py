"""The two-stage WGC pipeline: PD plane (stage 1), reduced inner loop (eq. 13), PI plane
(stage 2). Results are frozen and cached on their (frozen) inputs, so a click on the PD
plane recomputes stage 2 only."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from .car import QuarterCar
from .centers import (CENTER_RULES, area_centroid, check_rule, project_on_line, stable_centroid,
                      weighted_geometric_centre)
from .errors import ParameterError, RegionError, check_finite, check_positive
from .locus import locus
from .loop import DEFAULT_FILTER, GainPlane, check_tau, closed_loop, inner_loop, pd_plane, pi_plane
from .stability import StabilityMap, StabilityReport, analyze, stability_map

__all__ = ["Stage", "Design", "design", "design_pd", "design_pi", "plane_window", "plane_map",
           "MAP_SHAPE", "CENTER_RULES"]

#: cells per axis of the stability maps the app draws
MAP_SHAPE = (150, 150)


def _frozen(x) -> np.ndarray:
    x = np.array(x, dtype=float)
    x.setflags(write=False)
    return x


@dataclass(frozen=True, eq=False)
class Stage:
    """One stage of the design: its plane, boundary points, centres and verdict."""

    names: tuple[str, str]
    plane: GainPlane
    omega: np.ndarray
    g1: np.ndarray
    g2: np.ndarray
    step: float
    omega_max: float
    omega_max_auto: bool
    real_root_line: tuple[float, float, float]
    real_root_value: float
    closing: np.ndarray
    centers: dict
    center: str
    gains: tuple[float, float]
    report: StabilityReport
    for_pd: tuple[float, float] | None = None

    @property
    def stable(self) -> bool:
        return self.report.stable

    @property
    def rhp_roots(self) -> int:
        return self.report.rhp_roots

    @property
    def spectral_abscissa(self) -> float:
        return self.report.spectral_abscissa

    @property
    def points(self) -> int:
        return len(self.omega)


@dataclass(frozen=True, eq=False)
class Design:
    car: QuarterCar
    tau: float
    n_filter: float
    pd: Stage
    pi: Stage


def _line_value(line) -> float:
    c1, c2, c0 = line
    return float(-c0 / c1) if c2 == 0 else float(-c0 / c2) if c1 == 0 else float("nan")


def plane_window(stage: Stage, margin: float = 0.35) -> tuple[tuple[float, float], tuple[float, float]]:
    """A window around the closed region, ``margin`` of its size on every side: the
    region, what bounds it, and the branches beyond. It depends on the region only, so a
    stage and its stability map do not change with the chosen centre."""
    xs = np.concatenate([stage.g1, stage.closing[:, 0]])
    ys = np.concatenate([stage.g2, stage.closing[:, 1]])
    lo1, hi1, lo2, hi2 = xs.min(), xs.max(), ys.min(), ys.max()
    w1 = max(hi1 - lo1, 1e-6 * (1 + abs(hi1)), 1.0)
    w2 = max(hi2 - lo2, 1e-6 * (1 + abs(hi2)), 1.0)
    return ((float(lo1 - margin * w1), float(hi1 + margin * w1)),
            (float(lo2 - margin * w2), float(hi2 + margin * w2)))


@lru_cache(maxsize=64)
def _map_cached(plane: GainPlane, g1_lim, g2_lim, shape: tuple[int, int]) -> StabilityMap:
    return stability_map(plane, g1_lim, g2_lim, shape)


def plane_map(stage: Stage, shape=MAP_SHAPE) -> StabilityMap:
    """The exact stability map of a stage's plane over :func:`plane_window` (cached on the
    plane and window, so every Stage of one plane shares it)."""
    return _map_cached(stage.plane, *plane_window(stage), tuple(int(v) for v in shape))


def _stage(plane: GainPlane, step: float, omega_max, center: str, names, stage_name: str,
           step_name: str, max_name: str, report_of, for_pd=None, all_centers=False) -> Stage:
    if omega_max is not None:
        omega_max = check_positive(max_name, omega_max)
    loc = locus(plane, step, omega_max, stage=stage_name, step_name=step_name, max_name=max_name)
    line = plane.real_root_line()
    feet = np.column_stack(project_on_line(loc.g1[[-1, 0]], loc.g2[[-1, 0]], line))
    centers = {
        "eq12": weighted_geometric_centre(loc.g1, loc.g2, line),
        "printed": weighted_geometric_centre(loc.g1, loc.g2, line, as_printed=True),
        "centroid": area_centroid(loc.g1, loc.g2, line),
    }
    provisional = Stage(names, plane, _frozen(loc.omega), _frozen(loc.g1), _frozen(loc.g2),
                        loc.step, loc.omega_max, loc.omega_max_auto, line, _line_value(line),
                        _frozen(feet), centers, center, centers["eq12"], None, for_pd)
    if center == "stable-centroid" or all_centers:
        m = plane_map(provisional)
        try:
            centers["stable-centroid"] = stable_centroid(m.stable, m.g1, m.g2, centers["eq12"])
        except RegionError:
            if center == "stable-centroid":
                raise
            centers["stable-centroid"] = None  # nothing stable in the window
    gains = centers[center]
    return replace(provisional, gains=gains, report=report_of(*gains))


@lru_cache(maxsize=64)
def design_pd(car: QuarterCar, tau: float, step: float, omega_max, center: str,
              n_filter: float = DEFAULT_FILTER, all_centers: bool = False) -> Stage:
    """Stage 1: the (kf, kd) plane of eq. 7 and its centre."""
    plane = pd_plane(car, tau, n_filter)
    return _stage(plane, step, omega_max, center, ("kf", "kd"), "PD stage", "pd_step",
                  "pd_omega_max", lambda kf, kd: analyze(inner_loop(car, tau, kf, kd, n_filter)),
                  all_centers=all_centers)


@lru_cache(maxsize=256)
def design_pi(car: QuarterCar, tau: float, kf: float, kd: float, step: float, omega_max,
              center: str, n_filter: float = DEFAULT_FILTER, all_centers: bool = False) -> Stage:
    """Stage 2: the (kp, ki) plane of the reduced inner loop (eq. 13) for PD gains (kf, kd)."""
    plane = pi_plane(car, tau, kf, kd, n_filter)
    return _stage(plane, step, omega_max, center, ("kp", "ki"), "PI stage", "pi_step",
                  "pi_omega_max",
                  lambda kp, ki: analyze(closed_loop(car, tau, kf, kd, kp, ki, n_filter)),
                  for_pd=(kf, kd), all_centers=all_centers)


def design(car: QuarterCar | None = None, *, tau: float = 0.1, pd_step: float = 0.05,
           pd_omega_max: float | None = None, pi_step: float = 0.01,
           pi_omega_max: float | None = None, center: str = "eq12", kf: float | None = None,
           kd: float | None = None, n_filter: float = DEFAULT_FILTER,
           all_centers: bool = False) -> Design:
    """Run both stages of the WGC design.

    ``omega_max=None`` takes the first return of the locus to the real-root line (found by
    root-finding). Stage 2 is designed for ``(kf, kd)`` when given (any PD gains, e.g. a
    clicked point), otherwise for the stage-1 centre. ``center`` is one of
    :data:`~wgc.centers.CENTER_RULES`. ``all_centers`` also computes the stable-set
    centroid (two stability maps) whatever ``center`` is.
    """
    car = QuarterCar() if car is None else car
    if not isinstance(car, QuarterCar):
        raise ParameterError("car", f"must be a QuarterCar, got {type(car).__name__}")
    tau = check_tau(tau)
    center = check_rule(center)
    pd_step = check_positive("pd_step", pd_step)
    pi_step = check_positive("pi_step", pi_step)
    n_filter = check_positive("n_filter", n_filter)
    pd_omega_max = None if pd_omega_max is None else check_positive("pd_omega_max", pd_omega_max)
    pi_omega_max = None if pi_omega_max is None else check_positive("pi_omega_max", pi_omega_max)
    if (kf is None) != (kd is None):
        raise ParameterError("kf" if kf is None else "kd", "kf and kd must be given together")
    pd = design_pd(car, tau, pd_step, pd_omega_max, center, n_filter, all_centers)
    if kf is None:
        kf, kd = pd.gains
    kf, kd = check_finite("kf", kf), check_finite("kd", kd)
    pi = design_pi(car, tau, kf, kd, pi_step, pi_omega_max, center, n_filter, all_centers)
    return Design(car=car, tau=tau, n_filter=n_filter, pd=pd, pi=pi)

