"""Exact stability of the delayed loop, decided on the quasi-polynomial itself.

``Delta(s) = A(s) + B(s) e^{-tau s}`` with ``deg B < deg A = n`` (retarded type).

* **Count** (decides stability): the argument principle on the imaginary axis,
  ``Z = n/2 - (1/pi) Delta_arg_{omega in [0, inf)} Delta(j omega)``. Every root with
  ``Re s >= 0`` satisfies ``|A(s)| <= |B(s)|``, so all of them lie in ``|s| <= R`` with
  ``R`` the positive root of ``|a_n| r^n - sum_{i<n} (|a_i| + |b_i|) r^i``; beyond ``R``
  the phase of ``1 + B e^{-tau s}/A`` stays within ``(-pi/2, pi/2)``, so the tail of the
  phase integral is known in closed form from the roots of ``A``. The phase on ``[0, R]``
  is tracked on a grid refined until every step turns by less than ``pi/4``.
* **Roots**: the rightmost characteristic roots from a Chebyshev collocation of the
  delay equation's infinitesimal generator (Breda, Maset and Vermiglio, SIAM J. Sci.
  Comput. 27, 2005), each Newton-refined on the exact quasi-polynomial.
* **Maps**: D-decomposition. In a gain plane the root count changes only across the
  boundary locus (all its branches) and the real-root line; the plane is cut along them
  and each connected piece is labelled by one exact count at its innermost cell.

No Pade approximation and no Hurwitz test decides anything here.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import ndimage

from .errors import ParameterError
from .limits import MAX_MAP_SIDE
from .locus import boundary
from .loop import GainPlane, QuasiPolynomial

__all__ = ["StabilityReport", "analyze", "is_stable", "rhp_count", "rhp_counts", "rightmost_roots",
           "root_bound", "StabilityMap", "stability_map"]

_MAX_TURN = np.pi / 4


def root_bound(a: np.ndarray, b: np.ndarray) -> float:
    """``R``: every root of ``A + B e^{-tau s}`` with ``Re s >= 0`` has ``|s| <= R``.

    ``a``, ``b`` may be coefficient magnitudes already (upper bounds of ``|b_i|``).
    """
    a = np.abs(np.asarray(a, dtype=float))
    b = np.abs(np.asarray(b, dtype=float))
    n = len(a) - 1
    low = a.copy()
    low[len(a) - len(b):] += b
    p = -low
    p[0] = a[0]
    r = np.roots(p)
    r = r[(np.abs(r.imag) < 1e-9 * (1 + np.abs(r))) & (r.real > 0)].real
    # Descartes: exactly one positive root; 1.01 keeps the tail strictly inside |B/A| < 1
    return float(1.01 * r.max()) if r.size and n > 0 else 1.0


def _base_grid(radius: float, tau: float) -> np.ndarray:
    """A grid on [0, radius] fine at low frequency, and fine enough for e^{-j tau omega}."""
    fine_end = min(radius, 60.0)
    step_delay = np.pi / (8 * tau) if tau > 0 else np.inf
    coarse = max(min(0.5, step_delay), radius / 20000)
    parts = [np.linspace(0.0, fine_end, max(int(fine_end / min(0.05, step_delay)), 8) + 1)]
    if radius > fine_end:
        parts.append(np.linspace(fine_end, radius, max(int((radius - fine_end) / coarse), 4) + 1)[1:])
    return np.concatenate(parts)


#: splits of a fast-turning step (each into 8); after the last, the turns are taken as they are
_SPLITS = 5


def _phase_sums(f, omega: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Continuous phase change along the grid of each row of ``values`` (row ``i``: a
    function ``f_i`` at ``omega``): a step that turns by more than pi/4 is split in 8, up to
    :data:`_SPLITS` times, until every piece turns by less (so the principal value of each
    piece is its true turn). All the steps of one round, of every row, are split together:
    ``f(w, rows)`` gives ``f_rows[k](w[k])`` for all of them in one evaluation."""
    turn = np.angle(values[:, 1:] / values[:, :-1])
    fast = np.abs(turn) > _MAX_TURN
    total = np.where(fast, 0.0, turn).sum(axis=1)
    rows, steps = np.nonzero(fast)
    w0, w1 = omega[steps], omega[steps + 1]
    v0, v1 = values[rows, steps], values[rows, steps + 1]
    fractions = np.arange(1, 8) / 8.0
    for split in range(_SPLITS):
        if not rows.size:
            break
        w = np.empty((rows.size, 9))
        w[:, 0], w[:, -1] = w0, w1
        w[:, 1:-1] = w0[:, None] + (w1 - w0)[:, None] * fractions
        v = np.empty((rows.size, 9), dtype=complex)
        v[:, 0], v[:, -1] = v0, v1
        v[:, 1:-1] = f(w[:, 1:-1].ravel(), np.repeat(rows, 7)).reshape(-1, 7)
        turn = np.angle(v[:, 1:] / v[:, :-1])
        fast = np.abs(turn) > _MAX_TURN
        if split == _SPLITS - 1:
            fast[:] = False
        np.add.at(total, rows, np.where(fast, 0.0, turn).sum(axis=1))
        rows = np.repeat(rows, 8).reshape(-1, 8)[fast]
        w0, w1, v0, v1 = w[:, :-1][fast], w[:, 1:][fast], v[:, :-1][fast], v[:, 1:][fast]
    return total


def _roots_of(a: np.ndarray) -> np.ndarray:
    """The roots of the delay-free part ``A``: one plane's every point shares them."""
    return _roots_cached(np.asarray(a, dtype=float).tobytes())


@lru_cache(maxsize=256)
def _roots_cached(a: bytes) -> np.ndarray:
    roots = np.roots(np.frombuffer(a))
    roots.setflags(write=False)
    return roots


def _tail_phase(a_roots: np.ndarray, radius: float, ratio) -> np.ndarray:
    """Phase change of Delta(j omega) on [radius, inf): that of A (from its roots, all
    inside the radius) plus that of ``Delta/A``, which stays within (-pi/2, pi/2) and ends
    at 0; ``ratio`` is ``Delta/A`` at ``j radius``."""
    return np.sum(np.pi / 2 - np.angle(1j * radius - a_roots)) - np.angle(ratio)


def _as_counts(n: int, phase: np.ndarray) -> np.ndarray:
    """``Z = n/2 - phase/pi`` as integers, ``-1`` where it is not one (a root on the axis)."""
    z = n / 2 - np.asarray(phase, dtype=float) / np.pi
    with np.errstate(invalid="ignore"):
        whole = np.isfinite(z) & (np.abs(z - np.round(z)) < 0.2)
    return np.where(whole, np.round(np.where(whole, z, 0.0)), -1).astype(int)


def _root_at_origin(value, a0, b0):
    """``Delta(0)`` zero to rounding: a root at the origin (the real-root boundary).
    Elementwise for arrays."""
    return abs(value) <= 1e-10 * (abs(a0) + abs(b0))


def is_stable(qp: QuasiPolynomial) -> bool:
    """Exactly stable (no root with ``Re s >= 0``): one argument-principle count, the cheap
    verdict for many points; :func:`analyze` adds the rightmost roots."""
    return rhp_count(qp) == 0


def rhp_count(qp: QuasiPolynomial) -> int:
    """Number of roots with ``Re s > 0`` (``-1`` if a root sits on the imaginary axis)."""
    radius = root_bound(qp.a, qp.b)
    omega = _base_grid(radius, qp.tau)
    values = qp(1j * omega)
    if np.any(values == 0) or _root_at_origin(values[0], qp.a[-1], qp.b[-1]):
        return -1
    phase = _phase_sums(lambda w, rows: qp(1j * w), omega, values[None, :])[0]
    phase += _tail_phase(_roots_of(qp.a), radius, values[-1] / np.polyval(qp.a, 1j * radius))
    return int(_as_counts(qp.degree, phase))


#: points per batch of :func:`rhp_counts` (bounds its memory: a batch holds one complex
#: value per point and grid frequency)
_COUNT_BATCH = 256


def rhp_counts(plane: GainPlane, g1, g2) -> np.ndarray:
    """Vectorised :func:`rhp_count` for many gain pairs of one plane (a second,
    independent method next to the map; also used to label the map's pieces)."""
    g1 = np.atleast_1d(np.asarray(g1, dtype=float))
    g2 = np.atleast_1d(np.asarray(g2, dtype=float))
    out = np.empty(g1.shape, dtype=int)
    if g1.size == 0:
        return out
    bmag = (np.abs(_pad(plane.b0, plane)) + np.abs(g1).max() * np.abs(_pad(plane.b1, plane))
            + np.abs(g2).max() * np.abs(_pad(plane.b2, plane)))
    radius = root_bound(plane.a, bmag)
    omega = _base_grid(radius, plane.tau)
    a, b0, b1, b2 = plane.terms(omega)
    a_roots = _roots_of(plane.a)
    origin_scale = abs(plane.a[-1]) + abs(plane.b0[-1])
    flat1, flat2, flat_out = g1.ravel(), g2.ravel(), out.reshape(-1)
    for start in range(0, flat1.size, _COUNT_BATCH):
        x, y = flat1[start:start + _COUNT_BATCH], flat2[start:start + _COUNT_BATCH]
        values = (a + b0)[None, :] + x[:, None] * b1[None, :] + y[:, None] * b2[None, :]

        def f(w, rows, x=x, y=y):
            # only fast-turning steps evaluate the quasi-polynomial again
            ta, tb0, tb1, tb2 = plane.terms(w)
            return ta + tb0 + x[rows] * tb1 + y[rows] * tb2

        on_axis = np.any(values == 0, axis=1) | _root_at_origin(
            values[:, 0], origin_scale, np.abs(x * plane.b1[-1]) + np.abs(y * plane.b2[-1]))
        with np.errstate(divide="ignore", invalid="ignore"):  # rows on the axis: -1 below
            phase = (_phase_sums(f, omega, values)
                     + _tail_phase(a_roots, radius, values[:, -1] / a[-1]))
        flat_out[start:start + x.size] = np.where(on_axis, -1, _as_counts(len(plane.a) - 1, phase))
    return out


def _pad(p, plane: GainPlane) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    width = max(len(plane.b0), len(plane.b1), len(plane.b2))
    return np.concatenate([np.zeros(width - len(p)), p])


# -- rightmost roots ---------------------------------------------------------------------
def _cheb(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev points and differentiation matrix on [-1, 1] (Trefethen, Spectral Methods
    in MATLAB, cheb.m)."""
    x = np.cos(np.pi * np.arange(m + 1) / m)
    c = np.ones(m + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(m + 1)
    dx = x[:, None] - x[None, :]
    d = np.outer(c, 1 / c) / (dx + np.eye(m + 1))
    d -= np.diag(d.sum(axis=1))
    return x, d


def _generator_eigenvalues(qp: QuasiPolynomial, m: int) -> np.ndarray:
    a = qp.a / qp.a[0]
    b = np.concatenate([np.zeros(len(qp.a) - len(qp.b)), qp.b]) / qp.a[0]
    n = len(a) - 1
    # frequency scaling keeps the companion matrices balanced: s = scale * p
    scale = max(abs(a[-1]) ** (1 / n), 1e-3) if a[-1] != 0 else max(np.abs(a[1:]).max() ** (1 / n), 1.0)
    powers = scale ** np.arange(n, -1, -1)
    a_s, b_s = a / powers * scale ** n, b / powers * scale ** n
    l0 = np.zeros((n, n))
    l0[:-1, 1:] = np.eye(n - 1)
    l0[-1] = -a_s[:0:-1]
    l1 = np.zeros((n, n))
    l1[-1] = -b_s[:0:-1]
    if qp.tau == 0:
        return np.linalg.eigvals(l0 + l1) * scale
    tau_s = qp.tau * scale
    _, d = _cheb(m)
    d *= 2 / tau_s
    big = np.kron(d, np.eye(n))
    big[:n] = 0.0
    big[:n, :n] = l0
    big[:n, -n:] += l1
    return np.linalg.eigvals(big) * scale


def _newton(qp: QuasiPolynomial, s: np.ndarray, iterations: int = 12) -> tuple[np.ndarray, np.ndarray]:
    s = s.astype(complex)
    active = np.ones(s.shape, dtype=bool)
    for _ in range(iterations):
        x = s[active]
        with np.errstate(all="ignore"):
            value, slope = qp.with_derivative(x)
            step = value / slope
        bad = ~np.isfinite(step)
        step[bad] = 0
        s[active] = x - step
        done = bad | (np.abs(step) <= 1e-13 * (1 + np.abs(x)))
        active[np.flatnonzero(active)[done]] = False
        if not active.any():
            break
    with np.errstate(all="ignore"):
        residual = np.abs(qp(s)) / qp.terms_magnitude(s)
    return s, residual


def rightmost_roots(qp: QuasiPolynomial, count: int = 6, *, collocation: int | None = None) -> np.ndarray:
    """The ``count`` rightmost roots (upper half plane and real ones), Newton-refined."""
    radius = root_bound(qp.a, qp.b)
    if collocation is None:
        collocation = _collocation(qp)
    seeds = _generator_eigenvalues(qp, collocation)
    # the collocation's spurious eigenvalues are large; right-half-plane roots have |s| <= R
    seeds = seeds[np.isfinite(seeds) & (np.abs(seeds) <= 1.5 * radius + 10)]
    seeds = seeds[seeds.imag >= -1e-9 * (1 + np.abs(seeds))]
    seeds = seeds[np.argsort(-seeds.real)][: max(6 * count, 24)]
    return _refine(qp, seeds, count)


#: largest Chebyshev collocation (nodes): one eigenvalue problem of at most ~600 rows
_MAX_COLLOCATION = 100


def _collocation(qp: QuasiPolynomial) -> int:
    return int(np.clip(np.ceil(0.5 * qp.tau * root_bound(qp.a, qp.b)) + 8, 10, _MAX_COLLOCATION))


def _pade_seeds(qp: QuasiPolynomial, order: int = 10) -> np.ndarray:
    """Root *estimates* from ``e^{-tau s} ~ P(-tau s)/P(tau s)`` (Pade); refined, never trusted."""
    if qp.tau == 0:
        return np.roots(np.polyadd(qp.a, qp.b))
    j = np.arange(order + 1)
    from math import factorial
    c = np.array([factorial(2 * order - k) * factorial(order)
                  / (factorial(2 * order) * factorial(k) * factorial(order - k)) for k in j])
    p_pos = (c * qp.tau ** j)[::-1]                 # P(tau s), highest power first
    p_neg = (c * (-qp.tau) ** j)[::-1]              # P(-tau s)
    return np.roots(np.polyadd(np.polymul(qp.a, p_pos), np.polymul(qp.b, p_neg)))


def _taylor_shift(p: np.ndarray, sigma: float) -> np.ndarray:
    """Coefficients of ``p(s + sigma)`` (repeated synthetic division), highest power first."""
    c = np.array(p, dtype=float)
    n = len(c)
    for k in range(n - 1):
        for j in range(1, n - k):
            c[j] += sigma * c[j - 1]
    return c


def shifted(qp: QuasiPolynomial, sigma: float) -> QuasiPolynomial:
    """``Delta(s + sigma)``: its right-half-plane roots are the roots of ``Delta`` with
    ``Re s > sigma``."""
    return QuasiPolynomial(_taylor_shift(qp.a, sigma),
                           _taylor_shift(qp.b, sigma) * np.exp(-qp.tau * sigma), qp.tau)


def _refine(qp: QuasiPolynomial, seeds: np.ndarray, count: int) -> np.ndarray:
    seeds = seeds[np.isfinite(seeds)]
    seeds = seeds[seeds.imag >= -1e-9 * (1 + np.abs(seeds))]
    roots, residual = _newton(qp, seeds)
    roots = roots[residual < 1e-8]
    roots = np.where(np.abs(roots.imag) < 1e-9 * (1 + np.abs(roots)), roots.real + 0j, roots)
    roots = roots[roots.imag >= 0]
    keep: list[complex] = []
    for r in roots[np.argsort(-roots.real)]:
        if all(abs(r - k) > 1e-7 * (1 + abs(r)) for k in keep):
            keep.append(r)
    return np.array(keep[:count], dtype=complex)


def _certified(qp: QuasiPolynomial, roots: np.ndarray) -> bool:
    """True when no root lies right of the rightmost found one (argument principle on the
    shifted quasi-polynomial): then the largest real part found is the spectral abscissa.
    (Only the ``count`` rightmost roots are kept, so an unstable loop may have more
    right-half-plane roots than are listed.)"""
    if roots.size == 0:
        return False
    return rhp_count(shifted(qp, _certified_shift(roots))) == 0


def _certified_shift(roots: np.ndarray) -> float:
    """Where :func:`_certified` counts: just right of the rightmost root found."""
    sigma = float(roots.real.max())
    return sigma + 1e-6 * (1 + abs(sigma)) + 1e-9 * (1 + np.abs(roots).max())


@dataclass(frozen=True, eq=False)
class StabilityReport:
    """Stability of one quasi-polynomial."""

    stable: bool
    rhp_roots: int
    spectral_abscissa: float
    rightmost_roots: np.ndarray
    #: no root lies right of ``spectral_abscissa`` (a second, shifted count says so); False
    #: only where the seeds missed the rightmost root: then it is a lower bound
    abscissa_certified: bool = True

    def as_dict(self) -> dict:
        return {
            "stable": bool(self.stable),
            "rhp_roots": int(self.rhp_roots),
            "spectral_abscissa": float(self.spectral_abscissa),
            "abscissa_certified": bool(self.abscissa_certified),
            "rightmost_roots": [[float(r.real), float(r.imag)] for r in self.rightmost_roots],
        }


def analyze(qp: QuasiPolynomial, count: int = 6) -> StabilityReport:
    """Exact stability of ``qp``: RHP root count (argument principle), spectral abscissa and
    the rightmost roots (Pade or collocation seeds, Newton-refined), cross-checked against
    each other; the count decides.

    Memoised on the coefficients: the design, the page's verdicts and the simulation ask
    about the same loops."""
    return _analyze_cached(qp.a.tobytes(), qp.b.tobytes(), float(qp.tau), int(count))


@lru_cache(maxsize=2048)
def _analyze_cached(a: bytes, b: bytes, tau: float, count: int) -> StabilityReport:
    qp = QuasiPolynomial(np.frombuffer(a), np.frombuffer(b), tau)
    roots = _refine(qp, _pade_seeds(qp), count)
    certified = _certified(qp, roots)
    m = None if certified else _collocation(qp)
    # at most two collocations, each at most 6 (M + 1) rows: bounded work per request
    for _ in range(2):
        if certified:
            break
        found = rightmost_roots(qp, count, collocation=m)
        if found.size and (not roots.size or found.real.max() > roots.real.max()):
            roots = found
        certified = _certified(qp, roots)
        m = min(2 * m, _MAX_COLLOCATION)
    abscissa = float(roots.real.max()) if roots.size else -np.inf
    # a root on the imaginary axis (to rounding) is not stable
    marginal = abscissa > -1e-9 * (1 + (np.abs(roots).max() if roots.size else 0))
    # a certified abscissa left of the axis is a count already: shifted to just right of it,
    # the quasi-polynomial has no root in its right half-plane, so none has Re s >= 0
    z = 0 if certified and _certified_shift(roots) < 0 else rhp_count(qp)
    roots.setflags(write=False)
    return StabilityReport(stable=(z == 0 and not marginal), rhp_roots=z, spectral_abscissa=abscissa,
                           rightmost_roots=roots, abscissa_certified=certified)


# -- stability maps ----------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class StabilityMap:
    """Right-half-plane root counts on a grid of cell centres of one gain plane.

    ``rhp[i, j]`` belongs to ``(g1[j], g2[i])`` (rows are the vertical gain, as a heatmap's
    ``z``). ``branches`` holds every piece of the boundary locus inside the window as
    ``(g1, g2, omega)`` polylines separated by NaN.
    """

    g1: np.ndarray
    g2: np.ndarray
    rhp: np.ndarray
    boundary_cells: np.ndarray
    branches: tuple[np.ndarray, np.ndarray, np.ndarray]
    tests: int

    @property
    def stable(self) -> np.ndarray:
        return self.rhp == 0


def _check_window(name: str, lim) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in lim)
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be a pair (low, high), got {lim!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ParameterError(name, f"must be finite with low < high, got {lim!r}")
    return lo, hi


#: the narrowest omega step (relative) of the maps' locus samples
_FINEST_STEP = 1e-9


def _branches(plane: GainPlane, box: tuple[float, float, float, float], cell: tuple[float, float],
              omega_end: float):
    """Dense samples of all locus branches that can reach the window, with NaN breaks.

    A segment that may touch the window and is longer than half a cell is split (into at
    most 64 pieces per round, 8 rounds); only the pieces of split segments are looked at
    again, and the samples come back in order of omega (the locus's one parameter). A
    segment narrower than ``_FINEST_STEP`` in relative omega is not split: what is still
    long then jumps across a pole of the locus (through infinity, not the window)."""
    x0, x1, y0, y1 = box
    dx, dy = cell
    nx, ny = (x1 - x0) / dx, (y1 - y0) / dy

    def cells(g1, g2):
        return (g1 - x0) / dx, (g2 - y0) / dy

    def long_segments(w, u, v, valid=None):
        """Indices of the segments ``(k, k + 1)`` that touch the window and are long."""
        # a segment may cross the window even when both ends lie outside it: test its box
        lo_u, hi_u = np.fmin(u[1:], u[:-1]), np.fmax(u[1:], u[:-1])
        lo_v, hi_v = np.fmin(v[1:], v[:-1]), np.fmax(v[1:], v[:-1])
        with np.errstate(invalid="ignore"):
            touch = (hi_u > -2) & (lo_u < nx + 2) & (hi_v > -2) & (lo_v < ny + 2)
            length = np.hypot(np.diff(u), np.diff(v))
            long = touch & ~(length < 0.5) & (np.diff(w) > _FINEST_STEP * w[1:])
        if valid is not None:
            long &= valid
        return np.flatnonzero(long), length

    omega = np.linspace(omega_end / 6000, omega_end, 6000)
    g1, g2 = boundary(plane, omega)
    found_w, found_1, found_2 = [omega], [g1], [g2]
    w, (u, v) = omega, cells(g1, g2)
    k, length = long_segments(w, u, v)
    for _ in range(8):
        if not k.size:
            break
        pieces = np.minimum(np.ceil(np.nan_to_num(length[k], nan=64, posinf=64) / 0.4), 64).astype(int)
        # pieces[i] - 1 new samples evenly inside segment k[i], all at once
        owner = np.repeat(np.arange(k.size), pieces - 1)
        first = np.cumsum(pieces - 1) - (pieces - 1)
        fraction = (np.arange(owner.size) - first[owner] + 1) / pieces[owner]
        extra = w[k][owner] + fraction * (w[k + 1] - w[k])[owner]
        e1, e2 = boundary(plane, extra)
        found_w.append(extra)
        found_1.append(e1)
        found_2.append(e2)
        # the chains [start, new samples, end] of the split segments, one after another
        starts = np.cumsum(pieces + 1) - (pieces + 1)
        size = int(np.sum(pieces + 1))
        eu, ev = cells(e1, e2)
        cw, cu, cv = (np.empty(size) for _ in range(3))
        inner = np.ones(size, dtype=bool)
        inner[starts] = inner[starts + pieces] = False
        for target, ends, new in ((cw, w, extra), (cu, u, eu), (cv, v, ev)):
            target[starts] = ends[k]
            target[starts + pieces] = ends[k + 1]
            target[inner] = new
        valid = np.ones(size - 1, dtype=bool)
        valid[(starts + pieces)[:-1]] = False     # no segment from one chain to the next
        w, u, v = cw, cu, cv
        k, length = long_segments(w, u, v, valid)
    order = np.argsort(np.concatenate(found_w), kind="stable")
    omega = np.concatenate(found_w)[order]
    g1 = np.concatenate(found_1)[order]
    g2 = np.concatenate(found_2)[order]
    u, v = cells(g1, g2)
    inside = (u > -2) & (u < nx + 2) & (v > -2) & (v < ny + 2) & np.isfinite(u) & np.isfinite(v)
    length = np.hypot(np.diff(u), np.diff(v))
    # a segment still long after refinement jumps across a pole of the locus: a break
    joined = inside[1:] & inside[:-1] & (length < 1.0)
    return omega, g1, g2, inside, joined


def stability_map(plane: GainPlane, g1_lim, g2_lim, shape=(150, 150)) -> StabilityMap:
    """Exact stability map of a gain plane by D-decomposition (see the module docstring).

    ``shape`` is ``(n1, n2)``: cells along ``g1`` (horizontal) and ``g2`` (vertical).
    """
    x0, x1 = _check_window("g1_lim", g1_lim)
    y0, y1 = _check_window("g2_lim", g2_lim)
    try:
        n1, n2 = (int(v) for v in shape)
    except (TypeError, ValueError):
        raise ParameterError("shape", f"must be two integers, got {shape!r}") from None
    if not (2 <= n1 <= MAX_MAP_SIDE and 2 <= n2 <= MAX_MAP_SIDE):
        raise ParameterError("shape", f"each side must be between 2 and {MAX_MAP_SIDE}, got {shape!r}")
    dx, dy = (x1 - x0) / n1, (y1 - y0) / n2
    g1 = x0 + dx * (np.arange(n1) + 0.5)
    g2 = y0 + dy * (np.arange(n2) + 0.5)

    gmax1, gmax2 = max(abs(x0), abs(x1)), max(abs(y0), abs(y1))
    bmag = (np.abs(_pad(plane.b0, plane)) + gmax1 * np.abs(_pad(plane.b1, plane))
            + gmax2 * np.abs(_pad(plane.b2, plane)))
    omega_end = root_bound(plane.a, bmag)
    omega, bx, by, inside, joined = _branches(plane, (x0, x1, y0, y1), (dx, dy), omega_end)

    marked = np.zeros((n2, n1), dtype=bool)
    # the locus: every sample, plus the midpoints of joined segments
    px = np.concatenate([bx[inside], 0.5 * (bx[:-1] + bx[1:])[joined]])
    py = np.concatenate([by[inside], 0.5 * (by[:-1] + by[1:])[joined]])
    # the real-root line c1 g1 + c2 g2 + c0 = 0
    c1, c2, c0 = plane.real_root_line()
    if abs(c2) >= abs(c1):
        t = np.linspace(x0, x1, 8 * n1)
        lx, ly = t, -(c0 + c1 * t) / c2
    else:
        t = np.linspace(y0, y1, 8 * n2)
        lx, ly = -(c0 + c2 * t) / c1, t
    px, py = np.concatenate([px, lx]), np.concatenate([py, ly])
    j = np.floor((px - x0) / dx).astype(np.int64, copy=False) if px.size else np.zeros(0, int)
    i = np.floor((py - y0) / dy).astype(np.int64, copy=False) if py.size else np.zeros(0, int)
    ok = (i >= 0) & (i < n2) & (j >= 0) & (j < n1)
    marked[i[ok], j[ok]] = True

    labels, count = ndimage.label(~marked)
    rhp = np.full((n2, n1), -1, dtype=int)
    tests = 0
    if count:
        # taxicab depth is enough to pick each piece's innermost cell
        depth = ndimage.distance_transform_cdt(~marked, metric="taxicab")
        centres = ndimage.maximum_position(depth, labels, index=np.arange(1, count + 1))
        ci = np.array([c[0] for c in centres])
        cj = np.array([c[1] for c in centres])
        counts = rhp_counts(plane, g1[cj], g2[ci])
        tests = count
        lookup = np.concatenate([[-1], counts])
        rhp = lookup[labels]
        if marked.any():
            _, (ni, nj) = ndimage.distance_transform_cdt(marked, metric="taxicab",
                                                          return_indices=True)
            rhp[marked] = rhp[ni[marked], nj[marked]]
    else:  # every cell touches the boundary: test them all
        gx, gy = np.meshgrid(g1, g2)
        rhp = rhp_counts(plane, gx.ravel(), gy.ravel()).reshape(n2, n1)
        tests = rhp.size

    # NaN breaks after every segment that is not joined: each sample moves right by the
    # number of breaks before it (one scatter for the three arrays)
    cut = np.flatnonzero(~joined)
    index = np.arange(bx.size)
    plot = np.full((3, bx.size + cut.size), np.nan)
    plot[:, index + np.searchsorted(cut, index)] = np.where(inside, np.stack([bx, by, omega]), np.nan)
    bx_plot, by_plot, om_plot = plot
    good = ~(np.isnan(bx_plot) & np.concatenate([[True], np.isnan(bx_plot[:-1])]))
    return StabilityMap(g1=g1, g2=g2, rhp=rhp, boundary_cells=marked,
                        branches=(bx_plot[good], by_plot[good], om_plot[good]), tests=tests)
