"""Controllers (eq. 5, 6), the loop convention and the characteristic quasi-polynomials.

The loop convention, used everywhere in this project::

    y = z1 - z2                      (measured suspension deflection)
    u = C_PI (r - y) - C_PD y,  r = 0
    fu(t) = u(t - tau)               (input delay)

so the closed loop has the characteristic equation ``1 + (C_PD + C_PI) Gp e^{-tau s} = 0``
and the inner loop alone is eq. 7, ``Dp D_PD + Np N_PD e^{-tau s} = 0``.

Every characteristic equation here is a *retarded* quasi-polynomial
``Delta(s) = A(s) + B(s) e^{-tau s}`` with ``deg B < deg A``; polynomials are numpy
coefficient arrays, highest power first.  In a gain plane ``(g1, g2)`` the delayed part is
affine in the gains: ``B = B0 + g1 B1 + g2 B2`` (:class:`GainPlane`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .car import QuarterCar
from .errors import ParameterError, check_finite, check_nonnegative, check_positive
from .limits import MAX_TAU_S

__all__ = [
    "DEFAULT_FILTER", "pd_num_den", "pi_num_den", "QuasiPolynomial", "GainPlane",
    "pd_plane", "pi_plane", "closed_loop", "inner_loop", "check_tau",
]

#: the derivative filter N of eq. 5 (rad/s)
DEFAULT_FILTER = 100.0


def check_tau(tau) -> float:
    tau = check_nonnegative("tau", tau)
    if tau > MAX_TAU_S:
        raise ParameterError("tau", f"must be at most {MAX_TAU_S:g} s, got {tau:g}")
    return tau


def pd_num_den(kf: float, kd: float, n_filter: float = DEFAULT_FILTER):
    """``C_PD = ((kf + N kd) s + N kf)/(s + N)`` (eq. 5): ``kf + kd N s/(s + N)``."""
    return np.array([kf + n_filter * kd, n_filter * kf]), np.array([1.0, n_filter])


def pi_num_den(kp: float, ki: float):
    """``C_PI = (kp s + ki)/s`` (eq. 6)."""
    return np.array([kp, ki]), np.array([1.0, 0.0])


def horner(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``p(s)`` for coefficients highest power first (np.polyval without its overhead)."""
    y = np.full(np.shape(s), p[0], dtype=complex)
    for c in p[1:]:
        y = y * s + c
    return y


def on_axis(p: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(Re p(j omega), Im p(j omega))`` for real coefficients ``p`` (highest power
    first) and real ``omega``: ``p(j w) = E(-w^2) + j w O(-w^2)`` with the even and odd
    parts of ``p``, each by Horner's rule in real arithmetic (a quarter of the complex
    work)."""
    omega = np.asarray(omega, dtype=float)
    x = -omega * omega
    ascending = np.asarray(p, dtype=float)[::-1]
    parts = []
    for coefficients in (ascending[0::2], ascending[1::2]):
        y = np.full(omega.shape, coefficients[-1] if coefficients.size else 0.0)
        for c in coefficients[-2::-1]:
            y = y * x + c
        parts.append(y)
    return parts[0], omega * parts[1]


def _trim(p: np.ndarray) -> np.ndarray:
    p = np.atleast_1d(np.asarray(p, dtype=float))
    nz = np.flatnonzero(p)
    return p[nz[0]:] if nz.size else np.zeros(1)


@dataclass(frozen=True, eq=False)
class QuasiPolynomial:
    """``Delta(s) = A(s) + B(s) e^{-tau s}``, retarded (``deg B < deg A``)."""

    a: np.ndarray
    b: np.ndarray
    tau: float

    def __post_init__(self):
        a, b = _trim(self.a), _trim(self.b)
        if not len(b) < len(a):
            raise ParameterError("gains", "the characteristic equation must be retarded (deg B < deg A)")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        # Delta'(s) = A'(s) + (B'(s) - tau B(s)) e^{-tau s}
        object.__setattr__(self, "_da", np.polyder(a) if len(a) > 1 else np.zeros(1))
        object.__setattr__(self, "_db", np.polysub(np.polyder(b) if len(b) > 1 else np.zeros(1),
                                                   self.tau * b))

    @property
    def degree(self) -> int:
        return len(self.a) - 1

    def __call__(self, s):
        s = np.asarray(s, dtype=complex)
        return horner(self.a, s) + horner(self.b, s) * np.exp(-self.tau * s)

    def with_derivative(self, s) -> tuple[np.ndarray, np.ndarray]:
        """``(Delta(s), Delta'(s))`` for a small 1-D array ``s`` from one table of powers:
        a few array operations in all, where Horner's rule takes one per coefficient (what
        Newton's method on a dozen seeds pays for)."""
        s = np.asarray(s, dtype=complex)
        n = len(self.a)
        powers = np.ones((s.size, n), dtype=complex)     # powers[:, j] = s^(n - 1 - j)
        if n > 1:
            powers[:, :-1] = np.cumprod(np.broadcast_to(s[:, None], (s.size, n - 1)), axis=1)[:, ::-1]
        e = np.exp(-self.tau * s)
        value = powers @ self.a + (powers[:, n - len(self.b):] @ self.b) * e
        slope = powers[:, n - len(self._da):] @ self._da + (powers[:, n - len(self._db):] @ self._db) * e
        return value, slope

    def terms_magnitude(self, s):
        """``|A(s)| + |B(s) e^{-tau s}|``: the scale against which a residual is small."""
        s = np.asarray(s, dtype=complex)
        return np.abs(horner(self.a, s)) + np.abs(horner(self.b, s) * np.exp(-self.tau * s))


@dataclass(frozen=True, eq=False)
class GainPlane:
    """A gain plane: ``Delta(s; g1, g2) = A(s) + (B0 + g1 B1 + g2 B2)(s) e^{-tau s}``.

    ``names`` are the two gains (horizontal, vertical), e.g. ``("kf", "kd")``.
    """

    a: np.ndarray
    b0: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    tau: float
    names: tuple[str, str]

    def b(self, g1: float, g2: float) -> np.ndarray:
        return np.polyadd(np.polyadd(self.b0, g1 * np.asarray(self.b1)), g2 * np.asarray(self.b2))

    def quasi_polynomial(self, g1: float, g2: float) -> QuasiPolynomial:
        return QuasiPolynomial(self.a, self.b(g1, g2), self.tau)

    def terms(self, omega):
        """``A, B0, B1, B2`` at ``s = j omega`` (the B's times ``e^{-j omega tau}``)."""
        return tuple(re + 1j * im for re, im in self.axis_terms(omega))

    def axis_terms(self, omega) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """:meth:`terms` as ``(real, imaginary)`` pairs, computed in real arithmetic."""
        omega = np.asarray(omega, dtype=float)
        cos, sin = np.cos(self.tau * omega), np.sin(self.tau * omega)
        out = [on_axis(self.a, omega)]
        for p in (self.b0, self.b1, self.b2):
            re, im = on_axis(p, omega)                     # times cos - j sin
            out.append((re * cos + im * sin, im * cos - re * sin))
        return tuple(out)

    def real_root_line(self) -> tuple[float, float, float]:
        """``(c1, c2, c0)`` of the real-root boundary ``Delta(0) = 0``:
        ``c1 g1 + c2 g2 + c0 = 0``."""
        return (float(self.b1[-1]), float(self.b2[-1]), float(self.a[-1] + self.b0[-1]))


def _validated_gains(**gains) -> list[float]:
    return [check_finite(name, value) for name, value in gains.items()]


def _read_only(*arrays):
    for a in arrays:
        a.setflags(write=False)


def pd_plane(car: QuarterCar, tau: float, n_filter: float = DEFAULT_FILTER) -> GainPlane:
    """Stage 1, eq. 7: ``Dp (s + N) + Np [kf (s + N) + kd N s] e^{-tau s}``."""
    return _pd_plane(car, check_tau(tau), check_positive("n_filter", n_filter))


@lru_cache(maxsize=256)
def _pd_plane(car: QuarterCar, tau: float, n_filter: float) -> GainPlane:
    num, den = car.plant_num_den()
    d_pd = np.array([1.0, n_filter])
    plane = GainPlane(
        a=np.polymul(den, d_pd),
        b0=np.zeros(1),
        b1=np.polymul(num, d_pd),
        b2=np.polymul(num, [n_filter, 0.0]),
        tau=tau,
        names=("kf", "kd"),
    )
    _read_only(plane.a, plane.b0, plane.b1, plane.b2)
    return plane


def pi_plane(car: QuarterCar, tau: float, kf: float, kd: float,
             n_filter: float = DEFAULT_FILTER) -> GainPlane:
    """Stage 2 (eq. 13-14 with the loop convention), for fixed PD gains:
    ``s [Dp D_PD + Np N_PD e^{-tau s}] + (kp s + ki) Np D_PD e^{-tau s}``."""
    kf, kd = _validated_gains(kf=kf, kd=kd)
    return _pi_plane(car, check_tau(tau), kf, kd, check_positive("n_filter", n_filter))


@lru_cache(maxsize=512)
def _pi_plane(car: QuarterCar, tau: float, kf: float, kd: float, n_filter: float) -> GainPlane:
    # cached: every verdict of a stage-2 point builds its loop from this plane
    num, den = car.plant_num_den()
    n_pd, d_pd = pd_num_den(kf, kd, n_filter)
    np_dpd = np.polymul(num, d_pd)
    plane = GainPlane(
        a=np.polymul([1.0, 0.0], np.polymul(den, d_pd)),
        b0=np.polymul([1.0, 0.0], np.polymul(num, n_pd)),
        b1=np.polymul([1.0, 0.0], np_dpd),
        b2=np_dpd,
        tau=tau,
        names=("kp", "ki"),
    )
    _read_only(plane.a, plane.b0, plane.b1, plane.b2)
    return plane


def inner_loop(car: QuarterCar, tau: float, kf: float, kd: float,
               n_filter: float = DEFAULT_FILTER) -> QuasiPolynomial:
    """Characteristic quasi-polynomial of the inner (PD) loop alone, eq. 7."""
    kf, kd = _validated_gains(kf=kf, kd=kd)
    return pd_plane(car, tau, n_filter).quasi_polynomial(kf, kd)


def closed_loop(car: QuarterCar, tau: float, kf: float, kd: float, kp: float, ki: float,
                n_filter: float = DEFAULT_FILTER) -> QuasiPolynomial:
    """Characteristic quasi-polynomial of the whole PI-PD loop,
    ``s Dp D_PD + Np (s N_PD + D_PD N_PI) e^{-tau s}``."""
    kp, ki = _validated_gains(kp=kp, ki=ki)
    qp = pi_plane(car, tau, kf, kd, n_filter).quasi_polynomial(kp, ki)
    if ki == 0:
        # C_PI = kp: the integrator's factor s divides out of both terms (it is no root)
        return QuasiPolynomial(qp.a[:-1], qp.b[:-1], qp.tau)
    return qp
