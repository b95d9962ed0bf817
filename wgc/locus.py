"""Stability boundary locus of a gain plane (eq. 8-10) and its real-root boundary.

At ``s = j omega`` the characteristic equation is linear in the two gains:
``g1 B1 + g2 B2 = -(A + B0)`` (all evaluated at ``j omega``, delayed terms times
``e^{-j omega tau}``). Its real and imaginary parts form a 2x2 real system, solved here for
every omega at once by Cramer's rule. ``omega = 0`` gives the real-root boundary
``Delta(0) = 0``, a straight line in the plane.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .errors import ParameterError, RegionError, check_positive
from .limits import MAX_GRID_POINTS, MAX_OMEGA_SEARCH_RAD_S
from .loop import GainPlane

__all__ = ["boundary", "poles", "real_root_residual", "omega_grid", "first_return", "Locus", "locus"]


def boundary(plane: GainPlane, omega) -> tuple[np.ndarray, np.ndarray]:
    """Gains ``(g1, g2)`` that put a root at ``j omega``, vectorised over ``omega > 0``.

    Where the 2x2 system is singular (a zero of B1, B2 on the imaginary axis) the result
    is ``inf``/``nan``; callers treat those points as breaks.
    """
    (a_re, a_im), (b0_re, b0_im), (b1_re, b1_im), (b2_re, b2_im) = plane.axis_terms(omega)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _cramer(a_re + b0_re, a_im + b0_im, b1_re, b1_im, b2_re, b2_im)


def _cramer(c_re, c_im, b1_re, b1_im, b2_re, b2_im):
    """``(g1, g2)`` solving ``g1 B1 + g2 B2 = -C`` in real and imaginary parts."""
    det = b1_re * b2_im - b2_re * b1_im
    return (-c_re * b2_im + c_im * b2_re) / det, (-b1_re * c_im + b1_im * c_re) / det


def _residual_at(plane: GainPlane):
    """The real-root residual of the boundary point at one omega, in plain Python
    arithmetic: the root finder calls it a dozen times per locus, and numpy's overhead on
    one-element arrays is ten times the arithmetic."""
    a, b0, b1, b2 = ([float(c) for c in p] for p in (plane.a, plane.b0, plane.b1, plane.b2))
    c1, c2, c0 = plane.real_root_line()
    norm = math.hypot(c1, c2)
    tau = plane.tau

    def value(p, s):
        y = 0j
        for c in p:
            y = y * s + c
        return y

    def residual(w: float) -> float:
        s = 1j * w
        e = cmath.exp(-tau * s)
        c = value(a, s) + value(b0, s) * e
        v1, v2 = value(b1, s) * e, value(b2, s) * e
        try:
            g1, g2 = _cramer(c.real, c.imag, v1.real, v1.imag, v2.real, v2.imag)
        except ZeroDivisionError:
            return math.nan
        return (c1 * g1 + c2 * g2 + c0) / norm

    return residual


def real_root_residual(plane: GainPlane, g1, g2):
    """Signed distance (in gain units) of ``(g1, g2)`` from the real-root line."""
    c1, c2, c0 = plane.real_root_line()
    return (c1 * np.asarray(g1) + c2 * np.asarray(g2) + c0) / np.hypot(c1, c2)


def check_line(plane: GainPlane, stage: str) -> None:
    c1, c2, _ = plane.real_root_line()
    if c1 == 0 and c2 == 0:
        raise RegionError(stage, "Delta(0) does not depend on the gains: there is no real-root boundary")


def omega_grid(step: float, omega_max: float, *, step_name="step", max_name="omega_max") -> np.ndarray:
    """The paper's grid ``omega = d, 2d, ..., omega_max`` (omega = 0 is singular)."""
    step = check_positive(step_name, step)
    omega_max = check_positive(max_name, omega_max)
    if omega_max < step:
        raise ParameterError(max_name, f"must be at least the step {step:g}, got {omega_max:g}")
    points = np.floor(omega_max / step * (1 + 1e-12))  # inf for a subnormal step
    if not points <= MAX_GRID_POINTS:
        raise ParameterError(step_name, f"gives {points:g} grid points up to omega_max = {omega_max:g}; "
                                        f"at most {MAX_GRID_POINTS} are allowed (use a larger step)")
    return step * np.arange(1, int(points) + 1)


def first_return(plane: GainPlane, step: float, *, stage: str = "stage",
                 search_max: float = MAX_OMEGA_SEARCH_RAD_S) -> float:
    """The first omega > 0 at which the locus returns to the real-root line (root-found).

    The locus leaves the line at omega -> 0+; the residual keeps one sign until the curve
    comes back. Sign changes through a pole of the locus (the curve running off to
    infinity) are not returns and are skipped.
    """
    check_line(plane, stage)
    step = check_positive("step", step)
    # the scan only brackets the return (brentq then finds it exactly): a grid finer than
    # search_max / MAX_GRID_POINTS adds nothing
    step = max(step, search_max / MAX_GRID_POINTS)
    total = int(min(search_max / step, MAX_GRID_POINTS))
    pole = poles(plane)
    pole = pole[0] if pole.size else np.inf

    f = _residual_at(plane)
    ref = 0.0
    scale = None
    begin, chunk = 1, 512
    while begin <= total:
        # scan the grid in growing chunks: the first return is usually near the start
        end = min(begin + chunk, total + 1)
        omega = step * np.arange(begin - 1 if begin > 1 else 1, end)
        g1, g2 = boundary(plane, omega)
        r = real_root_residual(plane, g1, g2)
        finite = np.isfinite(r)
        sign = np.sign(np.where(finite, r, 0.0))
        if ref == 0:
            nonzero = np.flatnonzero(sign != 0)
            if nonzero.size == 0:
                begin, chunk = end, chunk * 2
                continue
            ref = sign[nonzero[0]]
            scale = abs(r[nonzero[0]])
        for k in np.flatnonzero(finite[1:] & finite[:-1] & (sign[:-1] != 0) & (sign[1:] != sign[:-1])):
            if sign[k] != ref:
                ref = sign[k]
                continue
            lo, hi = omega[k], omega[k + 1]
            if lo >= pole or (lo < pole < hi):
                break
            root = brentq(f, lo, hi, xtol=1e-12, rtol=1e-12)
            x, y = boundary(plane, np.array([root]))
            span = abs(r[k]) + abs(r[k + 1])
            # a true return: finite point, the residual passes continuously through zero
            if np.isfinite(x[0]) and np.isfinite(y[0]) and span < 1e3 * max(scale, 1.0) * (1 + hi):
                return float(root)
            raise RegionError(stage, f"the boundary locus jumps near omega = {root:.4g} rad/s "
                                     f"before it returns to the real-root line: the region is not closed")
        if omega[-1] >= pole:
            raise RegionError(stage, f"the boundary locus runs off to infinity at omega = {pole:.4g} "
                                     f"rad/s before it returns to the real-root line: the region is "
                                     f"not closed")
        begin, chunk = end, chunk * 2
    if ref == 0:
        raise RegionError(stage, "the boundary locus is not defined on the frequency grid")
    raise RegionError(stage, f"the boundary locus does not return to the real-root line "
                             f"below omega = {step * total:g} rad/s")


def _in_omega(p: np.ndarray) -> np.ndarray:
    """Coefficients (in omega) of ``p(j omega)``, highest power first."""
    n = len(p) - 1
    return np.asarray(p, dtype=complex) * (1j ** np.arange(n, -1, -1))


def poles(plane: GainPlane) -> np.ndarray:
    """Frequencies ``omega > 0`` where the 2x2 system is singular and the locus runs off to
    infinity. The delay cancels in ``det = Im(conj(B1(j w)) B2(j w))``, a real polynomial in
    omega; its positive real roots (double ones included) are the poles."""
    prod = np.polymul(np.conj(_in_omega(plane.b1)), _in_omega(plane.b2))
    det = _trim_real(prod.imag)
    if len(det) < 2:
        return np.zeros(0)
    r = np.roots(det)
    scale = 1 + np.abs(r)
    r = r[(np.abs(r.imag) < 1e-5 * scale) & (r.real > 1e-9 * scale)].real
    return np.unique(np.round(r, 9))


def _trim_real(p: np.ndarray) -> np.ndarray:
    tol = 1e-12 * np.abs(p).max() if p.size and np.abs(p).max() > 0 else 0
    nz = np.flatnonzero(np.abs(p) > tol)
    return p[nz[0]:] if nz.size else np.zeros(1)


def _check_no_pole(plane, omega_max, stage, max_name):
    inside = poles(plane)
    inside = inside[inside <= omega_max]
    if inside.size:
        raise RegionError(stage, f"the boundary locus runs off to infinity at omega = "
                                 f"{inside[0]:.4g} rad/s; choose {max_name} below it")


@dataclass(frozen=True, eq=False)
class Locus:
    """The boundary points of one stage on ``omega = d, ..., omega_max``."""

    omega: np.ndarray
    g1: np.ndarray
    g2: np.ndarray
    omega_max: float
    omega_max_auto: bool
    step: float


def locus(plane: GainPlane, step: float, omega_max: float | None = None, *,
          stage: str = "stage", step_name: str = "step", max_name: str = "omega_max") -> Locus:
    """Boundary points of the closed region: ``omega_max=None`` finds the first return."""
    check_line(plane, stage)
    step = check_positive(step_name, step)
    auto = omega_max is None
    if auto:
        omega_max = first_return(plane, step, stage=stage)
        if omega_max < step:
            raise RegionError(stage, f"the locus returns to the real-root line at omega = "
                                     f"{omega_max:g}, below the step {step:g}: the region is degenerate")
    omega = omega_grid(step, omega_max, step_name=step_name, max_name=max_name)
    g1, g2 = boundary(plane, omega)
    if not auto:
        _check_no_pole(plane, omega_max, stage, max_name)
    if not (np.all(np.isfinite(g1)) and np.all(np.isfinite(g2))):
        raise RegionError(stage, "the boundary locus runs to infinity inside the frequency range "
                                 f"(choose a smaller {max_name})")
    return Locus(omega, g1, g2, float(omega_max), auto, step)
