"""Time simulation of the passive and the PI-PD (delayed) quarter car on a road profile.

Continuous model (loop convention of :mod:`wgc.loop`): plant state ``(z1, z2, z1', z2')``,
PD filter state ``xd`` (``xd' = -N xd + y``) and PI integrator ``xi`` (``xi' = y``),
``y = z1 - z2``::

    X' = F X + G_h h + G_w w,      u = H X,      fu(t) = w(t) = u(t - tau)
    u  = -[(kf + N kd + kp) y - kd N^2 xd + ki xi]  =  -(C_PD + C_PI) y

Discretisation is exact for inputs that are linear between samples (first-order hold, the
assumption of python-control's ``forced_response``): ``x[k+1] = Phi x[k] + Gamma0 v[k] +
Gamma1 v[k+1]`` from one matrix exponential.  The delay is exact at the samples: ``tau``
must be ``q dt``, and ``w[k] = u[k - q]`` (the system is at rest before t = 0).  For
``tau = 0`` the loop is closed in continuous time (``F + G_w H``) and then discretised.

Speed without a per-sample Python loop: the response is computed block by block with
precomputed block matrices (powers of ``Phi`` and the block-Toeplitz impulse responses).
With ``q >= 1`` a block holds ``L <= q`` samples, so that the delayed input of a whole
block is already known when the block starts; only the controller output ``u`` and the
state at the block's end are computed inside the loop, the outputs afterwards in one
matrix product.  Short delays (``q < 24``) use instead the delay line as ``q`` extra
states of one discrete closed loop.  The open loop's block matrices do not depend on the
gains (only ``u = H X`` does), nor does the road's share of the response: both are
memoised per car and road, and so is the passive car (the open loop with ``w = 0``), so a
new pair of gains costs the loop over the blocks and three products.

Before simulating, the closed loop's stability is decided exactly on its characteristic
quasi-polynomial (:func:`wgc.loop.closed_loop`), not from the simulation.  An unstable
loop is reported (``stable = False``); simulated on request, its response is cut at the
first sample that leaves a sane range (1e3 times the passive peak of that output), so
that no NaN, inf or overflow ever reaches the result.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .car import OUTPUTS, QuarterCar
from .errors import ParameterError, check_finite, check_positive
from .loop import DEFAULT_FILTER, check_tau, closed_loop
from .road import (DEFAULT_DT_S, DEFAULT_DURATION_S, DEFAULT_ROAD_CLASS, DEFAULT_SPEED_MPS,
                   RoadProfile, road_profile)

__all__ = ["ALL_OUTPUTS", "Gains", "Simulation", "simulate", "rms", "improvement_pct", "psd",
           "default_nperseg", "delay_steps", "closed_loop_stability", "closed_loop_is_stable"]

#: every simulated output: the plant's four and the actuator force fu (N)
ALL_OUTPUTS = OUTPUTS + ("actuator_force",)
#: outputs that get an improvement figure (a passive suspension has no force to improve)
IMPROVED_OUTPUTS = OUTPUTS

#: block length of the batched recursions (cost: about N p L multiply-adds for the outputs,
#: N / L Python steps for the carry)
_BLOCK = 50
#: multiply-adds per BLAS call below which OpenBLAS stays on one thread; on a small, shared
#: machine waking threads for medium products costs more than it saves
_SINGLE_THREAD_WORK = 200_000
#: below this many delay steps, the delay line becomes part of one discrete state
_AUGMENT_BELOW = 24
#: an unstable response is cut where it exceeds this multiple of the passive peak
_SANE_FACTOR = 1e3
#: growth of Phi^j allowed inside one block (keeps an unstable loop far from overflow)
_MAX_BLOCK_GROWTH = 1e12
#: a running state beyond this stops an unstable simulation early (outputs are then cut)
_STATE_LIMIT = 1e100


@dataclass(frozen=True)
class Gains:
    """PI-PD gains: PD ``(kf, kd)`` of eq. 5 and PI ``(kp, ki)`` of eq. 6."""

    kf: float
    kd: float
    kp: float
    ki: float

    def __post_init__(self):
        for name in ("kf", "kd", "kp", "ki"):
            object.__setattr__(self, name, check_finite(name, getattr(self, name)))

    def as_dict(self) -> dict:
        return {"kf": self.kf, "kd": self.kd, "kp": self.kp, "ki": self.ki}


# ---------------------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------------------

def rms(x) -> float:
    """Root mean square of a sampled signal."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def improvement_pct(passive: float, active: float) -> float | None:
    """``100 (1 - active/passive)``; None when the passive value is 0."""
    return None if passive == 0.0 else 100.0 * (1.0 - active / passive)


def default_nperseg(n_samples: int) -> int:
    """Welch segment length used by :func:`psd`: the largest power of two not above a
    quarter of the record (7 half-overlapping Hann segments), at least 8."""
    return max(8, 1 << int(np.floor(np.log2(max(n_samples // 4, 8)))))


def psd(x, dt_s: float, *, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PSD of ``x`` by Welch's method with the settings of ``scipy.signal.welch``
    (periodic Hann window, 50 % overlap, segment means removed, density scaling):
    ``(f_hz, pxx)`` in (unit)^2/Hz.  ``nperseg`` defaults to :func:`default_nperseg`.

    The segments go through one batched FFT: the same numbers as scipy's ``welch`` to
    rounding (tested) at a quarter of its cost, which a click pays for the active car."""
    x = np.asarray(x, dtype=float)
    dt = check_positive("dt_s", dt_s)
    if nperseg is None:
        nperseg = default_nperseg(x.size)
    _check_nperseg(nperseg, x.size)
    nperseg = int(nperseg)
    window, power = _hann(nperseg)
    segments = np.lib.stride_tricks.sliding_window_view(x, nperseg)[::nperseg - nperseg // 2]
    spectra = np.fft.rfft((segments - segments.mean(axis=1, keepdims=True)) * window, axis=1)
    pxx = (spectra.real ** 2 + spectra.imag ** 2).mean(axis=0) * (dt / power)
    # one-sided: every bin but 0 (and the Nyquist bin of an even segment) counts twice
    pxx[1:None if nperseg % 2 else -1] *= 2.0
    return np.fft.rfftfreq(nperseg, dt), pxx


def _check_nperseg(nperseg, size: int) -> None:
    if isinstance(nperseg, bool) or not isinstance(nperseg, (int, np.integer)) or not 8 <= nperseg <= size:
        raise ParameterError("nperseg", f"must be an integer between 8 and len(x) = {size}, got {nperseg!r}")


@lru_cache(maxsize=8)
def _hann(n: int) -> tuple[np.ndarray, float]:
    """The periodic Hann window of ``n`` samples and its power ``sum w^2``."""
    window = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)
    window.setflags(write=False)
    return window, float(window @ window)


def delay_steps(tau: float, dt_s: float) -> int:
    """``q = tau / dt_s`` as an integer; ParameterError naming ``tau`` unless ``tau`` is a
    multiple of ``dt_s`` within 1e-9 relative."""
    ratio = tau / dt_s
    q = int(round(ratio))
    if abs(ratio - q) > 1e-9 * max(q, 1):
        raise ParameterError("tau", f"must be a multiple of dt_s = {dt_s:g} s for an exact delay, "
                                    f"got {tau:g} s")
    return q


# ---------------------------------------------------------------------------------------
# continuous model and its exact discretisation
# ---------------------------------------------------------------------------------------

def _open_loop(car: QuarterCar, gains: Gains, n_filter: float):
    """Plant + controller: ``X' = F X + G [h, w]``, ``u = H X``, plant outputs
    ``C X + D [h, w]`` (state ``z1, z2, z1', z2', xd, xi``). Only ``H`` depends on the
    gains."""
    f, g, c6, d = _plant_and_filter(car, n_filter)
    deflection = c6[OUTPUTS.index("suspension_deflection"), :4]   # y = z1 - z2, no feedthrough
    h = -np.concatenate([(gains.kf + n_filter * gains.kd + gains.kp) * deflection,
                         [-gains.kd * n_filter ** 2, gains.ki]])
    return f, g, h, c6, d


@lru_cache(maxsize=16)
def _plant_and_filter(car: QuarterCar, n_filter: float):
    """``F, G, C, D`` of :func:`_open_loop` (read-only): the plant, the derivative filter's
    state and the integrator's."""
    a, b, c, d = car.state_matrices()
    deflection = c[OUTPUTS.index("suspension_deflection")]
    f = np.zeros((6, 6))
    f[:4, :4] = a
    f[4, :4] = deflection
    f[4, 4] = -n_filter
    f[5, :4] = deflection
    g = np.zeros((6, 2))
    g[:4] = b
    c6 = np.hstack([c, np.zeros((4, 2))])
    d = np.array(d, dtype=float)
    for array in (f, g, c6, d):
        array.setflags(write=False)
    return f, g, c6, d


def expm_small(a: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small matrix: scaling and squaring around a Taylor series.

    After scaling ``||a / 2^s||_1 <= 1/2``, 18 terms leave a remainder below 1e-21 of the
    scaled exponential. ``scipy.linalg.expm`` gives the same to rounding (tested) but costs
    milliseconds on a 10 x 10 matrix, a third of a whole simulation here.
    """
    norm = np.abs(a).sum(axis=0).max()
    squarings = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    b = a / 2.0 ** squarings
    term = np.eye(a.shape[0])
    out = term.copy()
    for k in range(1, 19):
        term = term @ b / k
        out += term
    for _ in range(squarings):
        out = out @ out
    return out


def _foh(f: np.ndarray, g: np.ndarray, dt: float):
    """``(Phi, Gamma0, Gamma1)`` of ``x[k+1] = Phi x[k] + Gamma0 v[k] + Gamma1 v[k+1]``,
    exact for ``v`` linear between samples (the block exponential python-control uses)."""
    n, m = g.shape
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n] = f * dt
    big[:n, n:n + m] = g * dt
    big[n:n + m, n + m:] = np.eye(m)
    e = expm_small(big)
    phi, integral, ramp = e[:n, :n], e[:n, n:n + m], e[:n, n + m:]
    return phi, integral - ramp, ramp


def _powers(phi: np.ndarray, count: int) -> np.ndarray:
    """``Phi^0 .. Phi^count`` as one array, by doubling."""
    n = phi.shape[0]
    out = np.empty((count + 1, n, n))
    out[0] = np.eye(n)
    have = 1                                  # out[:have] holds Phi^0 .. Phi^(have-1)
    while have <= count:
        take = min(have, count + 1 - have)
        out[have:have + take] = out[:take] @ (out[have - 1] @ phi)
        have += take
    return out


def _product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for a tall ``a``, as a stack of products small enough for one thread."""
    rows, inner = a.shape
    chunk = max(1, _SINGLE_THREAD_WORK // max(1, inner * b.shape[1]))
    if rows <= chunk:
        return a @ b
    stacked = -(-rows // chunk)
    padded = np.zeros((stacked * chunk, inner))
    padded[:rows] = a
    return np.matmul(padded.reshape(stacked, chunk, inner), b).reshape(-1, b.shape[1])[:rows]


def _carry(step: np.ndarray, drive: np.ndarray) -> np.ndarray:
    """``x[0] = 0``, ``x[b + 1] = step @ x[b] + drive[b]``: all ``x[b]`` by doubling
    (log2(blocks) products instead of a Python loop).  For a bounded ``step`` only (the
    passive car, a stable loop): an unstable one goes through the checked loop."""
    x = np.zeros_like(drive)
    x[1:] = drive[:-1]
    power = step
    shift = 1
    while shift < x.shape[0]:
        x[shift:] += x[:-shift] @ power.T       # the product is formed before the update
        power = power @ power
        shift *= 2
    return x


class _Blocks:
    """Block form of a discrete FOH system with outputs ``y[k] = C x[k] + D v[k]``.

    For a block starting at sample ``k0`` with state ``x0`` and inputs
    ``v[k0 .. k0 + L]`` (``L + 1`` samples, flattened sample-major)::

        y[k0 .. k0 + L - 1] = py @ x0 + ty @ window      (flattened sample-major)
        x[k0 + L]           = phi_l @ x0 + e_end @ window
    """

    def __init__(self, phi, gamma0, gamma1, c, d, length: int):
        pows = _powers(phi, length)
        with np.errstate(over="ignore", invalid="ignore"):
            growth = np.abs(pows).reshape(length + 1, -1).max(axis=1)
        too_big = np.flatnonzero(~(growth <= _MAX_BLOCK_GROWTH))
        if too_big.size:
            length = max(1, int(too_big[0]) - 1)
            pows = pows[:length + 1]
        n, m, p = phi.shape[0], gamma0.shape[1], c.shape[0]
        self.length, self.n, self.m, self.p = length, n, m, p
        s0 = pows @ gamma0                      # Phi^l Gamma0, (L+1, n, m)
        s1 = pows @ gamma1
        cs0 = c @ s0
        cs1 = c @ s1
        # coefficient of v[k0 + i] in y[k0 + j], by lag l = j - i
        coef = cs1.copy()
        coef[1:] += cs0[:-1]
        coef[0] += d
        lag = np.arange(length)[:, None] - np.arange(length + 1)[None, :]
        t4 = coef[np.clip(lag, 0, None)] * (lag >= 0)[:, :, None, None]
        # the Gamma1 v[k0] term belongs to the step before the block, already in x0
        t4[:, 0] -= cs1[:length]
        self.ty = np.ascontiguousarray(t4.transpose(0, 2, 1, 3).reshape(length * p, (length + 1) * m))
        self.py = np.ascontiguousarray((c @ pows[:length]).reshape(length * p, n))
        end = np.zeros((length + 1, n, m))
        end[:length] += s0[length - 1::-1]
        end[1:] += s1[length - 1::-1]
        self.e_end = np.ascontiguousarray(end.transpose(1, 0, 2).reshape(n, (length + 1) * m))
        self.phi_l = pows[length]

    def windows(self, v: np.ndarray) -> np.ndarray:
        """``(blocks, (L + 1) m)`` overlapping input windows of ``v`` (``(N,)`` or
        ``(N, m)``), zero padded after the end (causality: padding changes no earlier
        output)."""
        v = v.reshape(v.shape[0], -1)
        length = self.length
        blocks = -(-v.shape[0] // length)
        padded = np.zeros((blocks * length + 1, v.shape[1]))
        padded[:v.shape[0]] = v
        view = np.lib.stride_tricks.sliding_window_view(padded, length + 1, axis=0)[::length]
        return np.ascontiguousarray(view.transpose(0, 2, 1)).reshape(blocks, -1)

    def starts(self, windows: np.ndarray, check: bool) -> np.ndarray:
        """States at the block starts from rest; fewer rows if ``check`` and the state
        leaves ``_STATE_LIMIT`` (an unstable loop)."""
        drive = _product(windows, self.e_end.T)
        if not check:
            return _carry(self.phi_l, drive)
        out = np.empty((windows.shape[0], self.n))
        x = np.zeros(self.n)
        phi_l = self.phi_l
        for b in range(windows.shape[0]):
            out[b] = x
            x = phi_l @ x + drive[b]
            if check and not np.abs(x).max() < _STATE_LIMIT:
                return out[:b + 1]
        return out

    def outputs(self, starts: np.ndarray, windows: np.ndarray, n_samples: int) -> np.ndarray:
        blocks = starts.shape[0]
        y = _product(starts, self.py.T) + _product(windows[:blocks], self.ty.T)
        return y.reshape(blocks * self.length, self.p)[:n_samples]


# ---------------------------------------------------------------------------------------
# the three simulation paths (tau = 0, short delay, long delay) and the passive car
# ---------------------------------------------------------------------------------------

def _active_undelayed(f, g, h_row, c6, d, h, dt, check):
    """tau = 0: the loop closed in continuous time; outputs (plant outputs, fu)."""
    f_closed = f + np.outer(g[:, 1], h_row)
    c_closed = np.vstack([c6 + np.outer(d[:, 1], h_row), h_row])
    d_closed = np.vstack([d[:, :1], [[0.0]]])
    phi, gamma0, gamma1 = _foh(f_closed, g[:, :1], dt)
    blocks = _Blocks(phi, gamma0, gamma1, c_closed, d_closed, _BLOCK)
    windows = blocks.windows(h[:, None])
    return blocks.outputs(blocks.starts(windows, check), windows, h.size)


def _augmented(f, g, h_row, c6, d, q, dt):
    """Discrete closed loop with the delay line as states
    ``Z[k] = (X[k], u[k-1], ..., u[k-q])``; input h; outputs (plant outputs, fu)."""
    phi, gamma0, gamma1 = _foh(f, g, dt)
    n = phi.shape[0]
    size = n + q
    last = size - 1                                   # u[k-q] = w[k]
    phi_a = np.zeros((size, size))
    phi_a[:n, :n] = phi
    phi_a[:n, last] += gamma0[:, 1]
    if q >= 2:
        phi_a[:n, last - 1] += gamma1[:, 1]           # w[k+1] = u[k+1-q]
    else:
        phi_a[:n, :n] += np.outer(gamma1[:, 1], h_row)  # w[k+1] = u[k]
    phi_a[n, :n] = h_row                              # new u[k]
    phi_a[n + 1:, n:last] = np.eye(q - 1)             # shift the line
    gamma0_a = np.zeros((size, 1))
    gamma1_a = np.zeros((size, 1))
    gamma0_a[:n, 0] = gamma0[:, 0]
    gamma1_a[:n, 0] = gamma1[:, 0]
    c_a = np.zeros((5, size))
    c_a[:4, :n] = c6
    c_a[:4, last] = d[:, 1]
    c_a[4, last] = 1.0
    d_a = np.vstack([d[:, :1], [[0.0]]])
    return phi_a, gamma0_a, gamma1_a, c_a, d_a


def _active_short_delay(f, g, h_row, c6, d, q, h, dt, check):
    blocks = _Blocks(*_augmented(f, g, h_row, c6, d, q, dt), _BLOCK)
    windows = blocks.windows(h[:, None])
    return blocks.outputs(blocks.starts(windows, check), windows, h.size)


class _OpenLoopBlocks:
    """The open loop's block matrices for blocks of ``L`` samples, with the plant outputs
    and the whole state as outputs. They do not depend on the gains (only ``u = H X``
    does), so one set serves every simulation of a car, filter, step and block length."""

    def __init__(self, car: QuarterCar, n_filter: float, dt: float, length: int):
        f, g, c6, d = _plant_and_filter(car, n_filter)
        n = f.shape[0]
        self.blocks = blocks = _Blocks(*_foh(f, g, dt), np.vstack([c6, np.eye(n)]),
                                       np.vstack([d, np.zeros((n, 2))]), length)
        length, p = blocks.length, blocks.p
        plant = p - n
        self.length, self.n, self.plant = length, n, plant
        ty = blocks.ty.reshape(length, p, length + 1, 2)
        py = blocks.py.reshape(length, p, n)
        e_end = blocks.e_end.reshape(n, length + 1, 2)
        self.ty_plant_h = np.ascontiguousarray(ty[:, :plant, :, 0].reshape(length * plant, length + 1))
        self.ty_plant_w = np.ascontiguousarray(ty[:, :plant, :, 1].reshape(length * plant, length + 1))
        self.py_plant = np.ascontiguousarray(py[:, :plant].reshape(length * plant, n))
        # the state at each sample of a block from the road (h) and the delayed input (w)
        self.road_to_state = np.ascontiguousarray(
            np.hstack([ty[:, plant:, :, 0].reshape(length * n, length + 1).T, e_end[:, :, 0].T]))
        self.ty_state_w = ty[:, plant:, :, 1]           # (L, n, L + 1)
        self.py_state = py[:, plant:]                   # (L, n, n): Phi^j
        self.e_end_w = e_end[:, :, 1]
        self.phi_l = blocks.phi_l

    def road_terms(self, h: np.ndarray):
        """What the road contributes, for any gains: its input windows, the plant outputs
        at every sample, and the state at every sample and at each block's end."""
        windows = self.blocks.windows(h)
        return windows, _product(windows, self.ty_plant_h.T), _product(windows, self.road_to_state)


@lru_cache(maxsize=16)
def _open_loop_blocks(car: QuarterCar, n_filter: float, dt: float, length: int) -> _OpenLoopBlocks:
    return _OpenLoopBlocks(car, n_filter, dt, length)


@lru_cache(maxsize=8)
def _road_terms(car: QuarterCar, n_filter: float, road: RoadProfile, length: int):
    """:meth:`_OpenLoopBlocks.road_terms` of a road profile (its arrays are read-only)."""
    return _open_loop_blocks(car, n_filter, road.dt_s, length).road_terms(road.h_m)


def _long_delay(car, n_filter, h_row, q, h, dt, check, road=None):
    """q >= _AUGMENT_BELOW: blocks of L <= q samples, the delayed input known per block.
    ``road``: the profile ``h`` comes from, whose contribution is then memoised."""
    ol = _open_loop_blocks(car, n_filter, dt, min(q, _BLOCK))
    length, n = ol.length, ol.n
    if road is not None:
        windows, road_plant, road_state = _road_terms(car, n_filter, road, min(q, _BLOCK))
    else:
        windows, road_plant, road_state = ol.road_terms(h)
    n_samples = h.size
    n_blocks = windows.shape[0]
    # one step per block: u[k0 + 1 .. k0 + L] (the last one, u at the next block's start,
    # is H x[k0 + L]) and x[k0 + L], from x[k0], the road and the delayed u
    road_u = road_state[:, :length * n].reshape(n_blocks, length, n) @ h_row
    road_end = road_state[:, length * n:]
    road_drive = np.hstack([road_u[:, 1:], road_end @ h_row[:, None], road_end])
    phi_l = ol.phi_l
    # one product per block: step @ (x[k0], w[k0 .. k0 + L]) into a preallocated result
    step = np.hstack([
        np.vstack([np.einsum("i,lij->lj", h_row, ol.py_state[1:]), h_row @ phi_l, phi_l]),
        np.vstack([np.einsum("i,lij->lj", h_row, ol.ty_state_w[1:]), h_row @ ol.e_end_w,
                   ol.e_end_w])])
    u_line = np.zeros(q + n_blocks * length + 1)      # u_line[q + k] = u[k]; at rest before 0
    starts = np.empty((n_blocks, n))
    z = np.zeros(n + length + 1)                      # (x[k0], w[k0 .. k0 + L])
    r = np.empty(length + n)
    done = n_blocks
    for b in range(n_blocks):
        k0 = b * length
        starts[b] = z[:n]
        # w[k0 + i] = u[k0 + i - q], i = 0 .. L: all known since L <= q
        z[n:] = u_line[k0:k0 + length + 1]
        np.dot(step, z, out=r)
        r += road_drive[b]
        u_line[q + k0 + 1:q + k0 + length + 1] = r[:length]
        z[:n] = r[length:]
        if check and not np.abs(r).max() < _STATE_LIMIT:
            done = b + 1
            break
    n_done = min(done * length, n_samples)
    w = u_line[:n_done]
    active = (_product(starts[:done], ol.py_plant.T) + road_plant[:done]
              + _product(ol.blocks.windows(w), ol.ty_plant_w.T)).reshape(-1, ol.plant)[:n_done]
    return np.column_stack([active, w])


def _active(car, gains, tau, n_filter, h, dt, check, road=None) -> np.ndarray:
    """The active car's output columns (:data:`ALL_OUTPUTS` order); fewer rows when
    ``check`` stops an unstable loop early. ``road``: the profile of ``h``, if any (its
    share of the work is then memoised)."""
    f, g, h_row, c6, d = _open_loop(car, gains, n_filter)
    q = delay_steps(tau, dt)
    with np.errstate(over="ignore", invalid="ignore"):
        if q >= _AUGMENT_BELOW:
            return _long_delay(car, n_filter, h_row, q, h, dt, check, road)
        if q == 0:
            return _active_undelayed(f, g, h_row, c6, d, h, dt, check)
        return _active_short_delay(f, g, h_row, c6, d, q, h, dt, check)


@lru_cache(maxsize=8)
def _passive_response(car: QuarterCar, road: RoadProfile) -> tuple[dict, dict]:
    """The passive car on ``road`` (its arrays are read-only, so the profile object is the
    key): ``(outputs, rms)``, shared by every simulation of the same car and road, e.g.
    each click on a plane.

    It is the open loop with ``w = 0``: the road's share of the open-loop blocks (which an
    active simulation with blocks of :data:`_BLOCK` samples uses too), carried from block
    to block. The filter and the integrator never reach the plant outputs, so any filter
    gives the same numbers; the default one shares the work."""
    ol = _open_loop_blocks(car, DEFAULT_FILTER, road.dt_s, _BLOCK)
    _, road_plant, road_state = _road_terms(car, DEFAULT_FILTER, road, _BLOCK)
    starts = _carry(ol.phi_l, road_state[:, ol.length * ol.n:])
    columns = (_product(starts, ol.py_plant.T) + road_plant).reshape(-1, ol.plant)[:road.h_m.size]
    outputs = _as_dict(np.column_stack([columns, np.zeros(road.h_m.size)]))
    return outputs, _rms_all(outputs)


@lru_cache(maxsize=32)
def _passive_psd(car: QuarterCar, road: RoadProfile, output: str, nperseg: int) -> np.ndarray:
    pxx = psd(_passive_response(car, road)[0][output], road.dt_s, nperseg=nperseg)[1]
    pxx.setflags(write=False)
    return pxx


def _reference_recursion(car, gains, tau, n_filter, h, dt) -> np.ndarray:
    """The plain per-sample recursion the fast paths must reproduce (tests only)."""
    f, g, h_row, c6, d = _open_loop(car, gains, n_filter)
    q = delay_steps(tau, dt)
    n = h.size
    out = np.zeros((n, 5))
    if q == 0:
        f_closed = f + np.outer(g[:, 1], h_row)
        phi, gamma0, gamma1 = _foh(f_closed, g[:, :1], dt)
        x = np.zeros(6)
        for k in range(n):
            u = h_row @ x
            out[k, :4] = c6 @ x + d[:, 0] * h[k] + d[:, 1] * u
            out[k, 4] = u
            if k + 1 < n:
                x = phi @ x + gamma0[:, 0] * h[k] + gamma1[:, 0] * h[k + 1]
        return out
    phi, gamma0, gamma1 = _foh(f, g, dt)
    u = np.zeros(n + 1)
    w = lambda k: u[k - q] if k >= q else 0.0  # noqa: E731
    x = np.zeros(6)
    for k in range(n):
        u[k] = h_row @ x
        out[k, :4] = c6 @ x + d[:, 0] * h[k] + d[:, 1] * w(k)
        out[k, 4] = w(k)
        if k + 1 < n:
            x = (phi @ x + gamma0 @ [h[k], w(k)] + gamma1 @ [h[k + 1], w(k + 1)])
    return out


# ---------------------------------------------------------------------------------------
# stability (decided by the core, exactly, before any simulation)
# ---------------------------------------------------------------------------------------

def closed_loop_stability(car: QuarterCar, gains: Gains, tau: float,
                          n_filter: float = DEFAULT_FILTER):
    """Exact stability of ``1 + (C_PD + C_PI) Gp e^{-tau s} = 0``: the core's
    :func:`wgc.stability.analyze` of :func:`wgc.loop.closed_loop` (a StabilityReport)."""
    from .stability import analyze

    return analyze(closed_loop(car, tau, gains.kf, gains.kd, gains.kp, gains.ki, n_filter))


def closed_loop_is_stable(car: QuarterCar, gains: Gains, tau: float,
                          n_filter: float = DEFAULT_FILTER) -> bool:
    return bool(closed_loop_stability(car, gains, tau, n_filter).stable)


# ---------------------------------------------------------------------------------------
# public entry point
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Simulation:
    """Result of :func:`simulate`.

    ``passive`` and ``active`` map every name of :data:`ALL_OUTPUTS` to an array on
    ``t_s`` (SI units: m, m/s^2, m, m, N).  ``active`` is None for an unstable loop unless
    it was simulated on request; then its arrays end at ``cut_at_s`` (shorter than
    ``t_s``) when the response left the sane range.  ``rms`` and ``improvement_pct``
    (``100 (1 - active/passive)``, the four plant outputs) have None for the active side
    of an unstable loop.
    """

    t_s: np.ndarray
    road: RoadProfile
    passive: dict
    active: dict | None
    stable: bool
    cut_at_s: float | None
    rms: dict
    improvement_pct: dict | None
    tau: float
    gains: Gains
    car: QuarterCar = field(default_factory=QuarterCar)
    n_filter: float = DEFAULT_FILTER
    #: the exact stability verdict (wgc.stability.StabilityReport) that decided ``stable``
    stability: object = None

    @property
    def h_m(self) -> np.ndarray:
        return self.road.h_m

    @property
    def dt_s(self) -> float:
        return self.road.dt_s

    def psd(self, output: str = "body_acceleration", *, nperseg: int | None = None):
        """``(f_hz, {"passive": pxx, "active": pxx or None})`` by :func:`psd`."""
        if output not in ALL_OUTPUTS:
            raise ParameterError("output", f"must be one of {', '.join(ALL_OUTPUTS)}, got {output!r}")
        nperseg = default_nperseg(self.t_s.size) if nperseg is None else nperseg
        _check_nperseg(nperseg, self.t_s.size)
        f_hz = np.fft.rfftfreq(int(nperseg), self.dt_s)
        # the passive car's PSD is the same for every simulation on this car and road
        passive = _passive_psd(self.car, self.road, output, int(nperseg))
        active = None
        if self.active is not None and self.cut_at_s is None:
            active = psd(self.active[output], self.dt_s, nperseg=nperseg)[1]
        return f_hz, {"passive": passive, "active": active}

    def summary(self) -> dict:
        """The JSON contract of ``python -m wgc simulate --json``."""
        return {"stable": self.stable, "rms": self.rms, "improvement_pct": self.improvement_pct}


def _rms_all(outputs: dict) -> dict:
    return {name: rms(outputs[name]) for name in ALL_OUTPUTS}


def _as_dict(columns: np.ndarray) -> dict:
    out = {}
    for i, name in enumerate(ALL_OUTPUTS):
        array = np.ascontiguousarray(columns[:, i])
        array.setflags(write=False)
        out[name] = array
    return out


def _first_insane(active: np.ndarray, passive: dict, car: QuarterCar) -> int | None:
    peaks = np.array([np.abs(passive[name]).max() for name in OUTPUTS])
    sd, td = OUTPUTS.index("suspension_deflection"), OUTPUTS.index("tire_deflection")
    force_scale = car.k1 * peaks[sd] + car.k2 * peaks[td]
    limits = _SANE_FACTOR * np.append(peaks, force_scale)
    with np.errstate(invalid="ignore"):
        bad = ~(np.abs(active) <= limits).all(axis=1)
    index = np.flatnonzero(bad)
    return int(index[0]) if index.size else None


def simulate(car: QuarterCar, gains: Gains, *, tau: float = 0.1, road: RoadProfile | None = None,
             n_filter: float = DEFAULT_FILTER, dt_s: float | None = None,
             duration_s: float | None = None, seed: int | None = None,
             road_class: str | None = None, speed_mps: float | None = None,
             simulate_unstable: bool = False) -> Simulation:
    """Passive and active quarter car on the same road.

    Parameters
    ----------
    car, gains : the model and the PI-PD gains.
    tau : input delay (s), a multiple of ``dt_s`` (exact delay), ``0 <= tau <= 2``.
    road : a :class:`~wgc.road.RoadProfile`; or None to make one with
        :func:`~wgc.road.road_profile` from ``road_class`` ("C"), ``speed_mps`` (30),
        ``duration_s`` (20), ``dt_s`` (1e-3) and ``seed`` (0), which must then not be
        given together with ``road``.
    n_filter : derivative filter N (rad/s) of eq. 5.
    simulate_unstable : simulate an unstable loop too (cut where it diverges).

    Returns
    -------
    Simulation
    """
    if not isinstance(car, QuarterCar):
        raise ParameterError("car", f"must be a QuarterCar, got {type(car).__name__}")
    if not isinstance(gains, Gains):
        raise ParameterError("gains", f"must be a Gains, got {type(gains).__name__}")
    tau = check_tau(tau)
    n_filter = check_positive("n_filter", n_filter)
    road_args = {"road_class": road_class, "speed_mps": speed_mps, "duration_s": duration_s,
                 "dt_s": dt_s, "seed": seed}
    if road is None:
        defaults = {"road_class": DEFAULT_ROAD_CLASS, "speed_mps": DEFAULT_SPEED_MPS,
                    "duration_s": DEFAULT_DURATION_S, "dt_s": DEFAULT_DT_S, "seed": 0}
        road = road_profile(**{k: defaults[k] if v is None else v for k, v in road_args.items()})
    elif not isinstance(road, RoadProfile):
        raise ParameterError("road", f"must be a RoadProfile, got {type(road).__name__}")
    else:
        given = [k for k, v in road_args.items() if v is not None]
        if given:
            raise ParameterError(given[0], "give either a road or the parameters of one, not both")
    dt = road.dt_s
    delay_steps(tau, dt)

    report = closed_loop_stability(car, gains, tau, n_filter)
    stable = bool(report.stable)
    h = road.h_m
    passive, passive_rms = _passive_response(car, road)
    rms_values = {"passive": dict(passive_rms), "active": None}
    active = None
    cut_at_s = None
    improvement = None
    if stable or simulate_unstable:
        active_columns = _active(car, gains, tau, n_filter, h, dt, check=not stable, road=road)
        if not stable:
            cut = _first_insane(active_columns, passive, car)
            if cut is None and active_columns.shape[0] < h.size:
                cut = active_columns.shape[0]
            if cut is not None:
                active_columns = active_columns[:cut]
                cut_at_s = float(road.t_s[cut]) if cut < h.size else float(road.duration_s)
        active = _as_dict(active_columns)
    if stable:
        rms_values["active"] = _rms_all(active)
        improvement = {name: improvement_pct(rms_values["passive"][name], rms_values["active"][name])
                       for name in IMPROVED_OUTPUTS}
    return Simulation(t_s=road.t_s, road=road, passive=dict(passive), active=active, stable=stable,
                      cut_at_s=cut_at_s, rms=rms_values, improvement_pct=improvement, tau=tau,
                      gains=gains, car=car, n_filter=n_filter, stability=report)
