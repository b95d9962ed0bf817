"""ISO 8608 road profiles as seeded time signals h(t) for a vehicle at constant speed.

ISO 8608 gives the displacement PSD of a road class as a function of the spatial
frequency ``n`` (cycles/m)::

    Gd(n) = Gd(n0) (n / n0)^-w,   n0 = 0.1 cycles/m,  w = 2,

with the geometric-mean roughness ``Gd(n0)`` of the class (A 16e-6 m^3, each class four
times the previous one: C is 256e-6 m^3) over the band ``0.011 <= n <= 2.83`` cycles/m.
At speed ``v`` the time-frequency ``f = v n`` (Hz) has the one-sided PSD
``G(f) = Gd(f / v) / v`` (m^2/Hz).

The time profile is a random-phase harmonic superposition on the grid's own frequencies
``f_k = k / (N dt)``::

    h(t_i) = sum_k a_k cos(2 pi f_k t_i + phi_k),   phi_k ~ U[0, 2 pi)  (numpy default_rng)

evaluated exactly by one inverse real FFT.  ``a_k^2 / 2`` is the road power in the bin
``[f_k - df/2, f_k + df/2]`` (the analytic integral of ``G`` over the bin clipped to the
band), which is ``G(f_k) df`` to first order and makes the variance of the profile equal
the band integral of ``G`` exactly, whatever the duration.  The profile is periodic with
period ``N dt``.  Harmonics at or above the grid's Nyquist frequency are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError, check_positive, shown
from .limits import MAX_DT_S, MAX_DURATION_S, MAX_SAMPLES, MAX_SPEED_MPS, MIN_DT_S

__all__ = [
    "ROAD_CLASSES", "REFERENCE_SPATIAL_FREQUENCY", "WAVINESS", "SPATIAL_BAND",
    "DEFAULT_ROAD_CLASS", "DEFAULT_SPEED_MPS", "DEFAULT_DURATION_S", "DEFAULT_DT_S",
    "RoadProfile", "road_profile", "road_psd_temporal", "road_variance", "check_time_grid",
    "band_quadrature",
]

#: ISO 8608 geometric-mean roughness Gd(n0) of classes A..H (m^3): 16e-6 * 4**k
ROAD_CLASSES = {letter: 16e-6 * 4.0 ** k for k, letter in enumerate("ABCDEFGH")}
#: n0 (cycles/m)
REFERENCE_SPATIAL_FREQUENCY = 0.1
#: exponent w of Gd(n) = Gd(n0) (n/n0)^-w
WAVINESS = 2.0
#: the ISO 8608 spatial band (cycles/m)
SPATIAL_BAND = (0.011, 2.83)

DEFAULT_ROAD_CLASS = "C"      # Section 3 of the paper
DEFAULT_SPEED_MPS = 30.0      # Section 3 of the paper
DEFAULT_DURATION_S = 20.0
DEFAULT_DT_S = 1e-3


def check_road_class(road_class) -> str:
    if not isinstance(road_class, str) or road_class.strip().upper() not in ROAD_CLASSES:
        raise ParameterError("road_class", f"must be one of A to H, got {shown(road_class)}")
    return road_class.strip().upper()


def check_speed(speed_mps) -> float:
    speed = check_positive("speed_mps", speed_mps)
    if speed > MAX_SPEED_MPS:
        raise ParameterError("speed_mps", f"must be at most {MAX_SPEED_MPS:g} m/s, got {speed:g}")
    return speed


def check_time_grid(duration_s, dt_s) -> tuple[float, float, int]:
    """Validate a uniform time grid against the caps of :mod:`wgc.limits`.

    Returns ``(duration_s, dt_s, n_samples)`` with ``n_samples = round(duration_s/dt_s)``;
    the grid is ``t_i = i dt_s`` for ``i = 0 .. n_samples - 1``.
    """
    dt = check_positive("dt_s", dt_s)
    if not MIN_DT_S <= dt <= MAX_DT_S:
        raise ParameterError("dt_s", f"must be between {MIN_DT_S:g} and {MAX_DT_S:g} s, got {dt:g}")
    duration = check_positive("duration_s", duration_s)
    if duration > MAX_DURATION_S:
        raise ParameterError("duration_s", f"must be at most {MAX_DURATION_S:g} s, got {duration:g}")
    n_samples = int(round(duration / dt))
    if n_samples > MAX_SAMPLES:
        raise ParameterError("duration_s", f"duration_s / dt_s gives {n_samples} samples, "
                                           f"more than {MAX_SAMPLES}")
    if n_samples < 16:
        raise ParameterError("duration_s", f"must span at least 16 steps of dt_s, got {n_samples}")
    return duration, dt, n_samples


def check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
        raise ParameterError("seed", f"must be an integer between 0 and 2**63 - 1, got {seed!r}")
    return int(seed)


def _temporal_band(speed_mps: float) -> tuple[float, float]:
    return SPATIAL_BAND[0] * speed_mps, SPATIAL_BAND[1] * speed_mps


def road_psd_temporal(f_hz, road_class: str = DEFAULT_ROAD_CLASS,
                      speed_mps: float = DEFAULT_SPEED_MPS) -> np.ndarray:
    """One-sided PSD ``G(f) = Gd(f/v)/v`` of the road seen at speed ``v`` (m^2/Hz).

    Zero outside the ISO 8608 band ``0.011 v <= f <= 2.83 v``.
    """
    road_class = check_road_class(road_class)
    speed = check_speed(speed_mps)
    f = np.asarray(f_hz, dtype=float)
    low, high = _temporal_band(speed)
    inside = (f >= low) & (f <= high)
    spatial = np.where(inside, f, 1.0) / speed
    g = ROAD_CLASSES[road_class] / speed * (spatial / REFERENCE_SPATIAL_FREQUENCY) ** -WAVINESS
    return np.where(inside, g, 0.0)


def _band_power(f_low, f_high, road_class: str, speed_mps: float) -> np.ndarray:
    """``integral G(f) df`` over ``[f_low, f_high]`` clipped to the band (w = 2 analytic)."""
    low, high = _temporal_band(speed_mps)
    a = np.clip(f_low, low, high)
    b = np.clip(f_high, low, high)
    # G(f) = Gd(n0) n0^2 v f^-2, so the integral is Gd(n0) n0^2 v (1/a - 1/b)
    scale = ROAD_CLASSES[road_class] * REFERENCE_SPATIAL_FREQUENCY ** 2 * speed_mps
    return scale * (1.0 / a - 1.0 / b)


def band_quadrature(road_class: str, speed_mps: float, points: int) -> tuple[np.ndarray, np.ndarray]:
    """``(f_hz, weights)`` with ``sum(weights * X(f))`` ~ ``integral X(f) G(f) df`` over the
    band: a geometric grid of ``points`` frequencies, trapezoid weights times the road PSD."""
    road_class = check_road_class(road_class)
    speed = check_speed(speed_mps)
    f = np.geomspace(*_temporal_band(speed), points)
    steps = np.diff(f)
    weights = np.zeros_like(f)
    weights[:-1] += 0.5 * steps
    weights[1:] += 0.5 * steps
    return f, weights * road_psd_temporal(f, road_class, speed)


def road_variance(road_class: str = DEFAULT_ROAD_CLASS,
                  speed_mps: float = DEFAULT_SPEED_MPS) -> float:
    """The band integral of :func:`road_psd_temporal`: the variance of h (m^2)."""
    road_class = check_road_class(road_class)
    speed = check_speed(speed_mps)
    low, high = _temporal_band(speed)
    return float(_band_power(low, high, road_class, speed))


@dataclass(frozen=True, eq=False)
class RoadProfile:
    """A road height signal ``h_m`` (m) on the uniform grid ``t_s`` (s).

    ``frequencies_hz``, ``amplitudes_m`` and ``phases_rad`` are the harmonics it is the
    sum of (``h(t) = sum a_k cos(2 pi f_k t + phi_k)``); ``road_class``, ``speed_mps``
    and ``seed`` say where it came from.
    """

    t_s: np.ndarray
    h_m: np.ndarray
    road_class: str
    speed_mps: float
    seed: int
    frequencies_hz: np.ndarray
    amplitudes_m: np.ndarray
    phases_rad: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.t_s, dtype=float)
        h = np.asarray(self.h_m, dtype=float)
        if t.ndim != 1 or t.shape != h.shape or t.size < 16:
            raise ParameterError("road", "t_s and h_m must be 1-D arrays of the same length >= 16")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(h))):
            raise ParameterError("road", "t_s and h_m must be finite")
        dt = (t[-1] - t[0]) / (t.size - 1)
        if t[0] != 0.0 or not np.allclose(np.diff(t), dt, rtol=1e-9, atol=0.0):
            raise ParameterError("road", "t_s must be a uniform grid starting at 0")
        check_time_grid(t.size * dt, dt)
        for name in ("t_s", "h_m", "frequencies_hz", "amplitudes_m", "phases_rad"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        object.__setattr__(self, "road_class", check_road_class(self.road_class))
        object.__setattr__(self, "speed_mps", check_speed(self.speed_mps))
        object.__setattr__(self, "seed", check_seed(self.seed))

    @property
    def dt_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0])

    @property
    def duration_s(self) -> float:
        return self.t_s.size * self.dt_s


def road_profile(road_class: str = DEFAULT_ROAD_CLASS, speed_mps: float = DEFAULT_SPEED_MPS,
                 duration_s: float = DEFAULT_DURATION_S, dt_s: float = DEFAULT_DT_S,
                 seed: int = 0) -> RoadProfile:
    """A seeded ISO 8608 profile ``h(t)`` on ``t_i = i dt_s``, ``i < round(duration_s/dt_s)``.

    Same arguments, same profile (bit for bit); the phases are drawn with
    ``numpy.random.default_rng(seed)``, one per grid frequency ``k = 0 .. N//2``.
    See the module docstring for the method.
    """
    road_class = check_road_class(road_class)
    speed = check_speed(speed_mps)
    _, dt, n = check_time_grid(duration_s, dt_s)
    seed = check_seed(seed)

    df = 1.0 / (n * dt)
    k = np.arange(n // 2 + 1)
    f = k * df
    power = _band_power(f - 0.5 * df, f + 0.5 * df, road_class, speed)
    power[0] = 0.0
    # the Nyquist bin (even n) can only carry a cosine of fixed phase: leave it out
    if n % 2 == 0:
        power[-1] = 0.0
    amplitudes = np.sqrt(2.0 * power)
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, k.size)
    # irfft(X)[i] = (1/n) sum_k c_k Re(X_k e^{2 pi j k i / n}) with c_k = 2 inside (0, n/2)
    spectrum = 0.5 * n * amplitudes * np.exp(1j * phases)
    h = np.fft.irfft(spectrum, n)
    keep = amplitudes > 0.0
    return RoadProfile(t_s=np.arange(n) * dt, h_m=h, road_class=road_class, speed_mps=speed,
                       seed=seed, frequencies_hz=f[keep], amplitudes_m=amplitudes[keep],
                       phases_rad=phases[keep])
