"""Exact frequency responses from the road h to every output, with the delay ``e^{-j omega tau}``.

No Pade approximation: the plant is evaluated from its state-space matrices at
``s = j omega`` and the loop is closed algebraically (loop convention of :mod:`wgc.loop`)::

    fu/h = -e^{-s tau} K Gsd_h / (1 + e^{-s tau} K Gsd_fu),   K = C_PD + C_PI
    y/h  = G_y,h + G_y,fu fu/h

where ``Gsd_h``, ``Gsd_fu`` are the plant's responses of ``z1 - z2`` to ``h`` and ``fu``.
``K = n_K / d_K`` with ``d_K = s (s + N)`` is kept as a fraction so that ``omega = 0`` is
finite when ``K(0)`` is not zero over zero.

:func:`frequency_rms` turns these into RMS values on a road (Parseval for a stationary
response): with the road's own harmonics, ``rms^2 = sum_k |H(j 2 pi f_k)|^2 a_k^2 / 2``,
which is what the time simulation must reproduce once the start-up transient is gone;
with ``method="integral"``, ``rms^2 = integral |H(j 2 pi f)|^2 G(f) df`` over the ISO
band.  Both are meaningful for a stable loop only.
"""

from __future__ import annotations

import numpy as np

from .car import OUTPUTS, QuarterCar
from .loop import DEFAULT_FILTER, check_tau, pd_num_den, pi_num_den
from .errors import ParameterError, check_positive
from .road import DEFAULT_ROAD_CLASS, DEFAULT_SPEED_MPS, RoadProfile, band_quadrature
from .simulate import ALL_OUTPUTS, Gains

__all__ = ["plant_frequency_response", "passive_frequency_response",
           "closed_loop_frequency_response", "frequency_rms"]


def _omega(omega_rad_s) -> np.ndarray:
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    if omega.ndim != 1 or not np.all(np.isfinite(omega)) or np.any(omega < 0):
        raise ParameterError("omega_rad_s", "must be a 1-D array of finite values >= 0")
    return omega


def plant_frequency_response(car: QuarterCar, omega_rad_s) -> np.ndarray:
    """``G(j omega)`` of shape ``(len(omega), 4, 2)``: outputs :data:`wgc.car.OUTPUTS`,
    inputs ``(h, fu)``, from ``C (j omega I - A)^-1 B + D``."""
    omega = _omega(omega_rad_s)
    a, b, c, d = car.state_matrices()
    resolvent = 1j * omega[:, None, None] * np.eye(4) - a
    x = np.linalg.solve(resolvent, np.broadcast_to(b.astype(complex), (omega.size, 4, 2)))
    return c @ x + d


def passive_frequency_response(car: QuarterCar, omega_rad_s) -> dict[str, np.ndarray]:
    """Responses from ``h`` to every output with ``fu = 0`` (``actuator_force`` is 0)."""
    g = plant_frequency_response(car, omega_rad_s)
    out = {name: g[:, i, 0] for i, name in enumerate(OUTPUTS)}
    out["actuator_force"] = np.zeros_like(g[:, 0, 0])
    return out


def closed_loop_frequency_response(car: QuarterCar, gains: Gains, omega_rad_s, *,
                                   tau: float = 0.1,
                                   n_filter: float = DEFAULT_FILTER) -> dict[str, np.ndarray]:
    """Responses from ``h`` to every output of the PI-PD loop with ``fu(t) = u(t - tau)``."""
    tau = check_tau(tau)
    n_filter = check_positive("n_filter", n_filter)
    omega = _omega(omega_rad_s)
    s = 1j * omega
    g = plant_frequency_response(car, omega)
    n_pd, d_pd = pd_num_den(gains.kf, gains.kd, n_filter)
    n_pi, d_pi = pi_num_den(gains.kp, gains.ki)
    n_k = np.polyval(np.polyadd(np.polymul(n_pd, d_pi), np.polymul(n_pi, d_pd)), s)
    d_k = np.polyval(np.polymul(d_pd, d_pi), s)
    delayed = np.exp(-tau * s) * n_k
    sd = OUTPUTS.index("suspension_deflection")
    force = -delayed * g[:, sd, 0] / (d_k + delayed * g[:, sd, 1])
    out = {name: g[:, i, 0] + g[:, i, 1] * force for i, name in enumerate(OUTPUTS)}
    out["actuator_force"] = force
    return out


def frequency_rms(car: QuarterCar, gains: Gains, *, tau: float = 0.1,
                  road: RoadProfile | None = None, road_class: str = DEFAULT_ROAD_CLASS,
                  speed_mps: float = DEFAULT_SPEED_MPS, n_filter: float = DEFAULT_FILTER,
                  method: str = "harmonics", points: int = 20_000) -> dict[str, dict[str, float]]:
    """Stationary RMS of every output, ``{"passive": {...}, "active": {...}}``.

    ``method="harmonics"`` (needs ``road``) sums ``|H|^2 a_k^2 / 2`` over the road's own
    harmonics, the exact counterpart of a time simulation on that road;
    ``method="integral"`` integrates ``|H|^2 G`` over the ISO band of ``road_class`` at
    ``speed_mps`` (or of ``road``'s class and speed) on ``points`` log-spaced frequencies
    (trapezoid rule).
    """
    if method == "harmonics":
        if road is None:
            raise ParameterError("road", 'method="harmonics" needs a road profile')
        f = road.frequencies_hz
        weights = 0.5 * road.amplitudes_m ** 2
    elif method == "integral":
        if road is not None:
            road_class, speed_mps = road.road_class, road.speed_mps
        if not isinstance(points, int) or not 100 <= points <= 1_000_000:
            raise ParameterError("points", f"must be an integer between 100 and 1000000, got {points!r}")
        f, weights = band_quadrature(road_class, speed_mps, points)
    else:
        raise ParameterError("method", f'must be "harmonics" or "integral", got {method!r}')
    omega = 2.0 * np.pi * f
    responses = {
        "passive": passive_frequency_response(car, omega),
        "active": closed_loop_frequency_response(car, gains, omega, tau=tau, n_filter=n_filter),
    }
    return {case: {name: float(np.sqrt(np.sum(np.abs(h[name]) ** 2 * weights)))
                   for name in ALL_OUTPUTS}
            for case, h in responses.items()}
