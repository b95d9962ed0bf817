"""Delay sweep (the WGC design at every tau) and the delay interval of fixed gains.

* :func:`delay_interval`: for fixed PI-PD gains, the open interval of ``tau`` around a
  given delay in which the loop stays stable. Its ends are exact: a characteristic root
  of ``1 + L0(s) e^{-tau s} = 0`` can cross the imaginary axis at ``s = j omega_c`` only
  where ``|L0(j omega_c)| = 1`` (all such frequencies are the positive real roots of the
  polynomial ``F(omega) = |A(j omega)|^2 - |B(j omega)|^2``), and then only at the delays
  ``tau_k = (arg L0(j omega_c) + pi + 2 pi k)/omega_c``. The sign of ``F'(omega_c)`` is
  the direction of the crossing as ``tau`` grows (Cooke and van den Driessche, J. Math.
  Anal. Appl. 124, 1986): ``F' > 0`` a root enters the right half plane.
  A root at ``s = 0`` does not depend on ``tau`` (``Delta(0) = A(0) + B(0)``), so it never
  ends an interval; if it is there, no ``tau`` is stable.
* :func:`sweep`: both WGC stages, the spectral abscissa and the RMS improvements on an ISO
  8608 road (:func:`wgc.frequency.frequency_rms`) for every ``tau`` of a grid, with
  progress and cancel hooks for a background job; a ``tau`` without a closed region is a
  gap with its reason, not an error.

``L0`` holds ``C_PD + C_PI = kf + kp + kd N s/(s + N) + ki/s``: only ``kf + kp`` matters,
so designs that differ in how they split the proportional gain have the same interval.
"""

from __future__ import annotations

import inspect
import math
import operator
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from .car import OUTPUTS, QuarterCar
from .centers import check_rule
from .design import design, design_pd
from .errors import ParameterError, RegionError, check_finite, check_nonnegative, check_positive, shown
from .frequency import frequency_rms
from .limits import MAX_SWEEP_STEPS, MAX_TAU_S
from .loop import DEFAULT_FILTER, QuasiPolynomial, check_tau, closed_loop
from .road import check_road_class, check_speed
from .simulate import Gains, improvement_pct
from .stability import analyze, root_bound

__all__ = ["delay_interval", "crossings", "Crossing", "SweepPoint", "SweepResult", "sweep",
           "NOT_STABILISING"]

#: reason of a sweep point whose designed gains leave roots in the right half plane
NOT_STABILISING = "not stabilising"


# -- the delay interval -----------------------------------------------------------------
@dataclass(frozen=True)
class Crossing:
    """A root on the imaginary axis at ``s = j omega_rad_s`` when ``tau = tau_s``;
    ``direction`` +1 if it enters the right half plane as ``tau`` grows, -1 if it leaves."""

    tau_s: float
    omega_rad_s: float
    direction: int


def _loop_terms(car: QuarterCar, kf: float, kd: float, kp: float, ki: float, n_filter: float):
    """``(A, B)`` with ``L0 = B/A = (C_PD + C_PI) Gp``: the closed loop is ``A + B e^{-tau s}``."""
    qp = closed_loop(car, 0.0, kf, kd, kp, ki, n_filter)
    return qp.a, qp.b


def _abs2_in_omega(p: np.ndarray) -> np.ndarray:
    """Coefficients (in ``x = omega^2``, highest first) of ``|P(j omega)|^2``, which is even
    in ``omega``."""
    n = len(p) - 1
    pj = p * (1j ** np.arange(n, -1, -1))           # P(j omega) as a polynomial in omega
    sq = np.polymul(pj, np.conj(pj)).real            # degree 2n, odd powers vanish
    return sq[::-1][::2][::-1]                       # keep omega^0, omega^2, ... -> x^0, x^1, ...


def _log_ratio(a, b, omega):
    """``log|B(j omega)| - log|A(j omega)| = log|L0(j omega)|`` and its omega-derivative."""
    s = 1j * np.asarray(omega, dtype=float)
    av, bv = np.polyval(a, s), np.polyval(b, s)
    g = np.log(np.abs(bv)) - np.log(np.abs(av))
    dg = (1j * np.polyval(np.polyder(b), s) / bv).real - (1j * np.polyval(np.polyder(a), s) / av).real
    return g, dg


def _crossover_frequencies(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Every ``omega > 0`` with ``|L0(j omega)| = 1``, root-found to machine precision.

    Two independent sources, merged: the roots of ``F`` in ``x = omega^2`` (numpy), and the
    sign changes of ``log|L0|`` on a dense logarithmic grid up to the root bound (beyond
    which ``|B| < |A|``), each refined by bracketing or Newton steps.
    """
    if not np.any(b):
        return np.zeros(0)
    poly = np.polysub(_abs2_in_omega(a), _abs2_in_omega(b))
    scale = np.abs(poly).max()
    x = np.roots(poly / scale) if scale > 0 else np.zeros(0)
    x = x[(np.abs(x.imag) <= 1e-6 * (1 + np.abs(x))) & (x.real > 0)].real
    seeds = list(np.sqrt(x))

    top = root_bound(a, b)
    grid = np.geomspace(1e-4, max(top, 1.0), 20000)
    with np.errstate(all="ignore"):
        g, _ = _log_ratio(a, b, grid)
    f = lambda w: _log_ratio(a, b, w)[0]  # noqa: E731
    brackets = []
    for k in np.flatnonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.sign(g[:-1]) != np.sign(g[1:]))):
        brackets.append(brentq(f, grid[k], grid[k + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps))

    refined = []
    for w in seeds:  # Newton on log|L0|: catches touching (double) roots a grid can miss
        for _ in range(50):
            with np.errstate(all="ignore"):
                gv, dg = _log_ratio(a, b, w)
            if not (np.isfinite(gv) and np.isfinite(dg)) or dg == 0:
                break
            step = gv / dg
            w -= step
            if w <= 0 or abs(step) <= 1e-15 * w:
                break
        with np.errstate(all="ignore"):
            gv, _ = _log_ratio(a, b, w)
        if w > 0 and np.isfinite(gv) and abs(gv) < 1e-9:
            refined.append(float(w))
    found = np.sort(np.array(brackets + refined, dtype=float))
    if found.size == 0:
        return found
    keep = np.concatenate([[True], np.diff(found) > 1e-9 * found[1:]])
    return found[keep]


def crossings(car: QuarterCar, kf: float, kd: float, kp: float, ki: float, *,
              tau_max: float, n_filter: float = DEFAULT_FILTER) -> list[Crossing]:
    """All delays ``0 <= tau_s <= tau_max`` at which a characteristic root of the PI-PD loop
    sits on the imaginary axis (``omega > 0``), sorted by ``tau_s``."""
    tau_max = check_nonnegative("tau_max", tau_max)
    a, b = _loop_terms(car, kf, kd, kp, ki, n_filter)
    return _crossings(a, b, tau_max)


def _crossings(a: np.ndarray, b: np.ndarray, tau_max: float) -> list[Crossing]:
    out = []
    da, db = np.polyder(a), np.polyder(b)
    for w in _crossover_frequencies(a, b):
        s = 1j * w
        phase = float(np.angle(np.polyval(b, s) / np.polyval(a, s)))
        first = (phase + np.pi) % (2 * np.pi) / w
        # F'(omega) = 2 Re(conj(A) A' j) - 2 Re(conj(B) B' j): the crossing direction
        av, bv = np.polyval(a, s), np.polyval(b, s)
        slope = (np.conj(av) * 1j * np.polyval(da, s)).real - (np.conj(bv) * 1j * np.polyval(db, s)).real
        direction = 1 if slope > 0 else -1
        period = 2 * np.pi / w
        for k in range(int(max(tau_max - first, 0.0) / period) + 1):
            t = first + k * period
            if t <= tau_max:
                out.append(Crossing(tau_s=float(t), omega_rad_s=float(w), direction=direction))
    out.sort(key=lambda c: c.tau_s)
    return out


def _stable(a: np.ndarray, b: np.ndarray, tau: float):
    # built directly: the probe beyond a far end may exceed the input limit MAX_TAU_S
    return analyze(QuasiPolynomial(a, b, tau))


def delay_interval(car: QuarterCar, kf: float, kd: float, kp: float, ki: float,
                   tau: float = 0.1, n_filter: float = DEFAULT_FILTER) -> tuple[float, float]:
    """The open interval ``(low, high)`` of delays containing ``tau`` in which the fixed
    gains keep the PI-PD loop stable.

    The ends are crossing delays (see the module docstring), root-found, not read off a
    grid. Between neighbouring crossings the number of right-half-plane roots is constant,
    so one exact test (:func:`~wgc.stability.analyze`) per piece decides; a crossing across
    which stability does not change (a root touching the axis and turning back, or one
    entering while another leaves) does not end the interval. ``low = 0.0`` if stable down
    to ``tau = 0``; ``high = inf`` if no crossing above ``tau`` destabilises.

    Raises ParameterError (a ValueError) naming ``tau`` if the gains are not stabilising
    at ``tau`` itself.
    """
    if not isinstance(car, QuarterCar):
        raise ParameterError("car", f"must be a QuarterCar, got {type(car).__name__}")
    tau = check_tau(tau)
    n_filter = check_positive("n_filter", n_filter)
    kf, kd, kp, ki = (check_finite(n, v) for n, v in (("kf", kf), ("kd", kd), ("kp", kp), ("ki", ki)))
    a, b = _loop_terms(car, kf, kd, kp, ki, n_filter)
    here = _stable(a, b, tau)
    if not here.stable:
        extra = (" (a root at s = 0 for every tau)" if np.polyval(a, 0.0) + np.polyval(b, 0.0) == 0
                 else f" ({here.rhp_roots} roots in the right half plane)" if here.rhp_roots > 0 else "")
        raise ParameterError("tau", f"the gains are not stabilising at tau = {tau:g} s{extra}")

    freqs = _crossover_frequencies(a, b)
    if freqs.size == 0:
        return 0.0, math.inf
    longest = 2 * np.pi / freqs.min()
    horizon = tau + 4 * longest + 1.0
    taus = np.array([c.tau_s for c in _crossings(a, b, horizon)])

    def probe(t0, t1):
        return _stable(a, b, 0.5 * (t0 + t1)).stable

    below = taus[taus < tau][::-1]
    low = 0.0
    for i, t in enumerate(below):
        nxt = below[i + 1] if i + 1 < below.size else 0.0
        if nxt == t or not probe(nxt, t):
            low = float(t)
            break
    above = taus[taus > tau]
    high = math.inf
    for i, t in enumerate(above):
        nxt = above[i + 1] if i + 1 < above.size else t + 0.5 * longest
        if nxt == t or not probe(t, nxt):
            high = float(t)
            break
    return low, high


# -- RMS improvement on an ISO 8608 road ------------------------------------------------
def _improvement(car: QuarterCar, gains, tau: float, road_class: str, speed_mps: float,
                 n_filter: float = DEFAULT_FILTER) -> dict:
    """RMS improvement [%] of the active over the passive car for each of
    :data:`~wgc.car.OUTPUTS`, for stabilising ``gains = (kf, kd, kp, ki)``.

    The one place the sweep computes RMS: the exact frequency-domain RMS of
    :func:`wgc.frequency.frequency_rms` (ISO 8608 band integral), cheap next to a time
    simulation and equal to its stationary value.
    """
    rms = frequency_rms(car, Gains(*gains), tau=tau, road_class=road_class, speed_mps=speed_mps,
                        n_filter=n_filter, method="integral")
    return {name: improvement_pct(rms["passive"][name], rms["active"][name]) for name in OUTPUTS}


# -- the sweep --------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepPoint:
    """The WGC design at one ``tau`` [s]. A gap (no closed region at a stage, or gains
    that do not stabilise) has ``stable = False`` and a ``reason``; the stage that failed
    and everything after it is ``None``."""

    tau: float
    pd: tuple[float, float] | None
    pi: tuple[float, float] | None
    stable: bool
    rhp_roots: int | None
    spectral_abscissa: float | None
    improvement_pct: dict | None
    reason: str | None

    def as_dict(self) -> dict:
        return {
            "tau": self.tau,
            "pd": None if self.pd is None else {"kf": self.pd[0], "kd": self.pd[1]},
            "pi": None if self.pi is None else {"kp": self.pi[0], "ki": self.pi[1]},
            "stable": self.stable,
            "rhp_roots": self.rhp_roots,
            "spectral_abscissa": self.spectral_abscissa,
            "improvement_pct": self.improvement_pct,
            "reason": self.reason,
        }


@dataclass(frozen=True, eq=False)
class SweepResult:
    """A delay sweep. ``interval`` is :func:`delay_interval` of the gains designed at
    ``design_tau`` (``None`` with ``interval_reason`` when there are none that stabilise).
    ``cancelled``: ``should_stop()`` ended the sweep early; ``points`` holds the taus done."""

    taus: np.ndarray
    points: tuple[SweepPoint, ...]
    design_tau: float
    design_gains: tuple[float, float, float, float] | None
    interval: tuple[float, float] | None
    interval_reason: str | None
    cancelled: bool
    center: str
    road_class: str
    speed_mps: float

    @property
    def spectral_abscissa(self) -> np.ndarray:
        """Per point, NaN at a gap with no designed loop."""
        return np.array([np.nan if p.spectral_abscissa is None else p.spectral_abscissa
                         for p in self.points])

    def improvement(self, output: str) -> np.ndarray:
        """RMS improvement [%] of one of :data:`~wgc.car.OUTPUTS` per point, NaN at gaps."""
        if output not in OUTPUTS:
            raise ParameterError("output", f"must be one of {', '.join(OUTPUTS)}, got {output!r}")
        return np.array([np.nan if p.improvement_pct is None else p.improvement_pct[output]
                         for p in self.points])


def _check_tau(name: str, value) -> float:
    value = check_finite(name, value)
    if not 0 <= value <= MAX_TAU_S:
        raise ParameterError(name, f"must be between 0 and {MAX_TAU_S:g} s, got {value:g}")
    return value


def _check_steps(steps) -> int:
    try:
        n = operator.index(steps)
    except TypeError:
        raise ParameterError("steps", f"must be an integer, got {shown(steps)}") from None
    if isinstance(steps, bool) or not 1 <= n <= MAX_SWEEP_STEPS:
        raise ParameterError("steps", f"must be an integer from 1 to {MAX_SWEEP_STEPS}, got {shown(steps)}")
    return n


def _point(car, tau, center, road_class, speed_mps, n_filter) -> SweepPoint:
    try:
        d = design(car, tau=tau, center=center, n_filter=n_filter)
    except RegionError as e:
        return SweepPoint(tau, _stage_one_gains(car, tau, center, n_filter), None, False, None,
                          None, None, str(e))
    pd = tuple(float(g) for g in d.pd.gains)
    pi = tuple(float(g) for g in d.pi.gains)
    stable = bool(d.pi.stable)
    improvement = _improvement(car, pd + pi, tau, road_class, speed_mps, n_filter) if stable else None
    return SweepPoint(tau, pd, pi, stable, int(d.pi.rhp_roots), float(d.pi.spectral_abscissa),
                      improvement, None if stable else NOT_STABILISING)


def _stage_one_gains(car, tau, center, n_filter):
    """The stage-1 gains when only stage 2 failed (``design_pd`` is cached: no new work)."""
    defaults = inspect.signature(design).parameters
    try:
        stage = design_pd(car, tau, defaults["pd_step"].default, defaults["pd_omega_max"].default,
                          center, n_filter)
    except RegionError:
        return None
    return tuple(float(g) for g in stage.gains)


def sweep(car: QuarterCar | None = None, *, tau_min: float = 0.0, tau_max: float = 0.3,
          steps: int = 31, center: str = "eq12", road_class: str = "C", speed_mps: float = 30.0,
          design_tau: float = 0.1, n_filter: float = DEFAULT_FILTER,
          progress: Callable[[int, int], None] | None = None,
          should_stop: Callable[[], bool] | None = None) -> SweepResult:
    """The two-stage WGC design (:func:`~wgc.design.design`, default steps) at ``steps``
    equally spaced delays from ``tau_min`` to ``tau_max`` [s], each with its spectral
    abscissa and RMS improvements on an ISO 8608 road of ``road_class`` at ``speed_mps``;
    and the delay interval of the gains designed at ``design_tau``.

    The delays are rounded to 12 decimals (``0.15``, not ``0.15000000000000002``).
    ``progress(done, total)`` is called after every tau; ``should_stop()`` is checked
    before every tau and, when true, ends the sweep with ``cancelled = True``.
    """
    car = QuarterCar() if car is None else car
    if not isinstance(car, QuarterCar):
        raise ParameterError("car", f"must be a QuarterCar, got {type(car).__name__}")
    steps = _check_steps(steps)
    tau_min, tau_max = _check_tau("tau_min", tau_min), _check_tau("tau_max", tau_max)
    if not tau_min <= tau_max:
        raise ParameterError("tau_max", f"must be at least tau_min = {tau_min:g} s, got {tau_max:g}")
    design_tau = _check_tau("design_tau", design_tau)
    center = check_rule(center)
    road_class, speed_mps = check_road_class(road_class), check_speed(speed_mps)
    n_filter = check_positive("n_filter", n_filter)
    for name, hook in (("progress", progress), ("should_stop", should_stop)):
        if hook is not None and not callable(hook):
            raise ParameterError(name, f"must be callable or None, got {type(hook).__name__}")

    gains, interval, interval_reason = None, None, None
    try:
        d = design(car, tau=design_tau, center=center, n_filter=n_filter)
        gains = tuple(float(g) for g in (*d.pd.gains, *d.pi.gains))
        interval = delay_interval(car, *gains, tau=design_tau, n_filter=n_filter)
    except RegionError as e:
        interval_reason = str(e)
    except ParameterError as e:
        if e.parameter != "tau":
            raise
        interval_reason = NOT_STABILISING

    # rounded so that tau = 0.15 is 0.15, the value a user types for a direct design
    taus = np.round(np.linspace(tau_min, tau_max, steps), 12)
    taus[0] = tau_min
    if steps > 1:
        taus[-1] = tau_max
    points = []
    cancelled = False
    for i, tau in enumerate(taus):
        if should_stop is not None and should_stop():
            cancelled = True
            break
        points.append(_point(car, float(tau), center, road_class, speed_mps, n_filter))
        if progress is not None:
            progress(i + 1, steps)
    taus.setflags(write=False)
    return SweepResult(taus=taus, points=tuple(points), design_tau=design_tau, design_gains=gains,
                       interval=interval, interval_reason=interval_reason, cancelled=cancelled,
                       center=center, road_class=road_class, speed_mps=speed_mps)
