import numpy as np
import pytest
import scipy.signal

from wgc import ParameterError
from wgc.road import (ROAD_CLASSES, RoadProfile, road_profile, road_psd_temporal, road_variance)


def test_class_c_is_256e6():
    # ISO 8608, Table (degree of roughness Gd(n0) at n0 = 0.1 cycles/m, geometric mean of
    # class C): 256e-6 m^3.  Code in the wild has 512e-6, 1.6e-4 and 16e-8.
    assert ROAD_CLASSES["C"] == 256e-6
    assert ROAD_CLASSES["A"] == 16e-6
    assert list(ROAD_CLASSES) == list("ABCDEFGH")
    values = np.array(list(ROAD_CLASSES.values()))
    np.testing.assert_allclose(values[1:] / values[:-1], 4.0)   # each class x4 (ISO 8608)


def test_temporal_psd_is_iso_8608_at_speed():
    v = 30.0
    # at n = n0 = 0.1 cycles/m, i.e. f = 3 Hz: G(f) = Gd(n0) / v
    assert road_psd_temporal(3.0, "C", v) == pytest.approx(256e-6 / v, rel=1e-12)
    # waviness w = 2: a factor 10 in frequency is a factor 100 in PSD
    assert road_psd_temporal(30.0, "C", v) == pytest.approx(256e-6 / v / 100, rel=1e-12)
    # band 0.011 .. 2.83 cycles/m -> 0.33 .. 84.9 Hz at 30 m/s, zero outside
    assert road_psd_temporal([0.32, 85.0], "C", v).tolist() == [0.0, 0.0]
    assert road_psd_temporal([0.34, 84.8], "C", v).min() > 0
    # class D is four times C
    assert road_psd_temporal(5.0, "D", v) == pytest.approx(4 * road_psd_temporal(5.0, "C", v))


def test_variance_is_the_band_integral():
    # integral of Gd(n0) n0^2 v f^-2 over [0.011 v, 2.83 v] = Gd(n0) n0^2 (1/0.011 - 1/2.83)
    expected = 256e-6 * 0.01 * (1 / 0.011 - 1 / 2.83)
    assert road_variance("C", 30.0) == pytest.approx(expected, rel=1e-12)
    assert road_variance("C", 12.0) == pytest.approx(expected, rel=1e-12)   # speed-free
    # the bin powers are the exact integrals of G, so the variance of the profile matches
    # the band integral to rounding, whatever the duration
    for duration in (20.0, 33.3):
        h = road_profile("C", 30.0, duration_s=duration, dt_s=1e-3, seed=3).h_m
        assert np.mean(h ** 2) == pytest.approx(expected, rel=1e-9)
        assert abs(np.mean(h)) < 1e-15


def test_welch_psd_matches_iso_spectrum_in_band():
    road = road_profile("C", 30.0, duration_s=300.0, dt_s=5e-3, seed=1)
    f, pxx = scipy.signal.welch(road.h_m, fs=1 / road.dt_s, nperseg=4096)
    model = road_psd_temporal(f, "C", 30.0)
    inside = (f >= 1.0) & (f <= 80.0)   # away from the band edges, smeared by the window
    ratio = pxx[inside] / model[inside]
    # median of the bin ratios within 3 % (observed 1.006 for seeds 0..3: 1.000 .. 1.006)
    assert np.median(ratio) == pytest.approx(1.0, abs=0.03)
    # every third-octave band average within 12 % (observed 0.957 .. 1.071 for seeds 0..3;
    # Welch with ~28 half-overlapping segments of 20 s)
    edges = 2.0 ** (np.arange(19) / 3)
    for low, high in zip(edges[:-1], edges[1:]):
        band = inside & (f >= low) & (f < high)
        assert pxx[band].mean() / model[band].mean() == pytest.approx(1.0, abs=0.12), (low, high)
    # outside the band there is no power (the leak of the Hann window aside)
    assert pxx[f > 95.0].max() < 1e-6 * road_psd_temporal(80.0, "C", 30.0)


def test_profile_is_the_sum_of_its_harmonics():
    road = road_profile("B", 20.0, duration_s=2.0, dt_s=1e-3, seed=7)
    t = road.t_s[:, None]
    direct = np.sum(road.amplitudes_m * np.cos(2 * np.pi * road.frequencies_hz * t + road.phases_rad),
                    axis=1)
    np.testing.assert_allclose(road.h_m, direct, rtol=0, atol=1e-12 * np.abs(direct).max())
    # a_k^2 / 2 = integral of G over the bin: for G ~ f^-2 away from the band edges that is
    # G(f_k) df / (1 - (df / 2 f_k)^2), i.e. G(f_k) df to second order
    df = 1 / road.duration_s
    f = road.frequencies_hz
    mid = (f > 1.0) & (f < 50.0)
    exact = 2 * road_psd_temporal(f[mid], "B", 20.0) * df / (1 - (df / (2 * f[mid])) ** 2)
    np.testing.assert_allclose(road.amplitudes_m[mid] ** 2, exact, rtol=1e-12)


def test_same_seed_same_profile_other_seed_other_profile():
    a = road_profile(seed=11)
    b = road_profile(seed=11)
    c = road_profile(seed=12)
    assert np.array_equal(a.h_m, b.h_m)
    assert not np.allclose(a.h_m, c.h_m)
    assert np.array_equal(a.amplitudes_m, c.amplitudes_m)   # same spectrum, other phases


def test_finer_grid_samples_the_same_road():
    # the phases of bin k do not depend on the grid, so halving dt at the same duration
    # samples the same continuous profile (used by the dt-halving test of the simulation)
    coarse = road_profile(duration_s=5.0, dt_s=1e-3, seed=2)
    fine = road_profile(duration_s=5.0, dt_s=5e-4, seed=2)
    np.testing.assert_allclose(fine.h_m[::2], coarse.h_m, rtol=0, atol=1e-15)


def test_defaults_are_the_papers():
    road = road_profile()
    # Section 3: ISO 8608 class C at 30 m/s; 20 s at 1 kHz
    assert (road.road_class, road.speed_mps, road.seed) == ("C", 30.0, 0)
    assert road.t_s.size == 20_000 and road.dt_s == pytest.approx(1e-3)
    assert road.frequencies_hz.min() >= 0.33 - 0.05 / 2 and road.frequencies_hz.max() <= 84.9
    assert not road.h_m.flags.writeable


@pytest.mark.parametrize("kwargs, name", [
    ({"road_class": "Z"}, "road_class"), ({"road_class": 3}, "road_class"),
    ({"speed_mps": 0.0}, "speed_mps"), ({"speed_mps": float("nan")}, "speed_mps"),
    ({"speed_mps": 500.0}, "speed_mps"),
    ({"duration_s": 0.0}, "duration_s"), ({"duration_s": 301.0}, "duration_s"),
    ({"duration_s": float("inf")}, "duration_s"),
    ({"duration_s": 250.0, "dt_s": 1e-4}, "duration_s"),     # 2.5 million samples > 2 000 000
    ({"dt_s": 5e-5}, "dt_s"), ({"dt_s": 0.05}, "dt_s"), ({"dt_s": "x"}, "dt_s"),
    ({"seed": -1}, "seed"), ({"seed": 1.5}, "seed"), ({"seed": True}, "seed"),
])
def test_bad_parameters_are_named(kwargs, name):
    with pytest.raises(ParameterError, match=name) as info:
        road_profile(**kwargs)
    assert info.value.parameter == name


def test_lower_case_class_and_profile_validation():
    assert road_profile("d", duration_s=1.0).road_class == "D"
    with pytest.raises(ParameterError, match="road"):
        RoadProfile(t_s=np.arange(20.0) ** 2, h_m=np.zeros(20), road_class="C", speed_mps=30.0,
                    seed=0, frequencies_hz=[], amplitudes_m=[], phases_rad=[])
