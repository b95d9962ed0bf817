import dataclasses
import warnings

import control
import numpy as np
import pytest
import scipy.signal

from wgc import ParameterError, QuarterCar
from wgc.baseline import pade_closed_loop, pade_simulate, passive_simulate
from wgc.frequency import frequency_rms
from wgc.road import road_profile
from wgc.simulate import (ALL_OUTPUTS, Gains, _active, _reference_recursion, improvement_pct,
                          psd, rms, simulate)

CAR = QuarterCar()
# the paper's WGC design at tau = 0.1 (NOTES: printed kf = -1703; kd, kp, ki to 4 digits)
WGC = Gains(kf=-1703.0, kd=-1421.0, kp=5205.0, ki=-20888.0)
# eq. 12's kf (NOTES, stage 1) with the same kd, kp, ki: also stable at tau = 0.1
EQ12 = Gains(kf=5797.0, kd=-1421.0, kp=5205.0, ki=-20888.0)
# NOTES (Stability): kd = -3000 or +1000 with kf = 5797 diverges (full loop: 2 and 4 RHP roots)
UNSTABLE = [Gains(kf=5797.0, kd=-3000.0, kp=5205.0, ki=-20888.0),
            Gains(kf=5797.0, kd=1000.0, kp=5205.0, ki=-20888.0)]


def _relative(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_tau_zero_matches_python_control_forced_response():
    road = road_profile(duration_s=5.0)
    sim = simulate(CAR, WGC, tau=0.0, road=road)
    # python-control closes the same loop (control.feedback) and simulates it with
    # forced_response (first-order hold, as here)
    closed = pade_closed_loop(CAR, WGC, tau=0.0)
    y = control.forced_response(closed, road.t_s, np.vstack([road.h_m, 0 * road.h_m])).outputs
    for i, name in enumerate(ALL_OUTPUTS):
        assert _relative(sim.active[name], y[i]) < 1e-6, name
    # and the passive car is python-control's forced_response of the plant
    passive = passive_simulate(CAR, road)
    for name in ALL_OUTPUTS[:4]:
        assert _relative(sim.passive[name], passive[name]) < 1e-9, name
    # the passive car is the same whatever the delay (one cached response per car and road)
    delayed = simulate(CAR, WGC, tau=0.1, road=road)
    for name in ALL_OUTPUTS[:4]:
        assert _relative(delayed.passive[name], passive[name]) < 1e-9, name


@pytest.mark.parametrize("tau", [0.0, 0.001, 0.005, 0.023, 0.024, 0.037, 0.1, 0.25])
def test_fast_paths_match_the_per_sample_recursion(tau):
    # 0: loop closed in continuous time; 0.001 .. 0.023: delay line in the state (q < 24);
    # 0.024 .. 0.25: blocks of L = min(q, 50) samples (0.037: L does not divide q or N)
    road = road_profile(duration_s=2.0, seed=5)
    reference = _reference_recursion(CAR, EQ12, tau, 100.0, road.h_m, road.dt_s)
    active = _active(CAR, EQ12, tau, 100.0, road.h_m, road.dt_s, check=False)
    for i, name in enumerate(ALL_OUTPUTS):
        assert _relative(active[:, i], reference[:, i]) < 1e-10, name


def test_time_rms_matches_exact_frequency_domain_rms():
    # The road is periodic (its harmonics sit on the grid), so two periods of it and the
    # RMS over the second period is the periodic steady state, which by Parseval is
    # sum |H(j 2 pi f_k)|^2 a_k^2 / 2 with the exact H (e^{-j omega tau}, no Pade).  What
    # is left is the first-order hold of h and of the delayed u between samples, O((omega
    # dt)^2): observed at most 0.04 % (tire deflection, actuator force); tolerance 0.2 %.
    road = road_profile(duration_s=60.0, seed=0)
    n = road.t_s.size
    twice = dataclasses.replace(road, t_s=np.arange(2 * n) * road.dt_s, h_m=np.tile(road.h_m, 2))
    sim = simulate(CAR, WGC, tau=0.1, road=twice)
    expected = frequency_rms(CAR, WGC, tau=0.1, road=road)
    for case in ("passive", "active"):
        for name in ALL_OUTPUTS:
            if case == "passive" and name == "actuator_force":
                continue
            assert rms(getattr(sim, case)[name][n:]) == pytest.approx(expected[case][name], rel=2e-3)
    # the 20 s default run starts from rest: its RMS still agrees within 3 % (observed
    # at most 1.7 % for seeds 0..2; the start-up transient and the finite record)
    sim = simulate(CAR, WGC, tau=0.1)
    expected = frequency_rms(CAR, WGC, tau=0.1, road=sim.road)
    for name in ALL_OUTPUTS:
        assert sim.rms["active"][name] == pytest.approx(expected["active"][name], rel=0.03)


def test_halving_dt_changes_rms_by_less_than_one_percent():
    # same duration and seed: the finer grid samples the same continuous road
    coarse = simulate(CAR, WGC, tau=0.1, duration_s=10.0, dt_s=1e-3)
    fine = simulate(CAR, WGC, tau=0.1, duration_s=10.0, dt_s=5e-4)
    for case in ("passive", "active"):
        for name in ALL_OUTPUTS:
            a, b = coarse.rms[case][name], fine.rms[case][name]
            if b:
                assert abs(a / b - 1) < 0.01, (case, name)
                # observed: below 0.03 % -- the first-order hold is second order in dt
                assert abs(a / b - 1) < 1e-3, (case, name)


def test_same_seed_same_numbers_other_seed_other_numbers():
    a = simulate(CAR, WGC, duration_s=5.0, seed=4)
    b = simulate(CAR, WGC, duration_s=5.0, seed=4)
    c = simulate(CAR, WGC, duration_s=5.0, seed=5)
    for name in ALL_OUTPUTS:
        assert np.array_equal(a.active[name], b.active[name])
    assert a.rms == b.rms
    assert not np.allclose(a.road.h_m, c.road.h_m)
    assert a.rms["active"]["body_acceleration"] != c.rms["active"]["body_acceleration"]


def test_pade_route_against_the_exact_delay():
    """What python-control's Pade route gives on the default case (class C, 30 m/s, 20 s at
    1 kHz, seed 0, WGC gains, tau = 0.1), relative RMS differences to the exact delay:

    order 3:  body acc. -7.5 %, force -5.0 %, tire +1.9 %, deflection +0.01 %, body disp. 0.00 %
              (largest pointwise error 55 % of the peak acceleration)
    order 6:  body acc. -0.08 %, force -0.11 %, tire -0.06 %, deflection -0.02 %
              (pointwise 6.6 % of the peak acceleration, 8.3 % of the peak force)
    order 10: overflow to inf/NaN, although the Pade model's closed-loop poles are all in
              the left half plane (rightmost -2.23, the exact loop's spectral abscissa):
              the companion realisation of pade(0.1, 10) has coefficients up to 6.7e21 and
              the matrix exponential in forced_response comes out with spectral radius
              ~1e157 instead of 0.998 (already 1.28 at order 8).
    """
    road = road_profile()
    exact = simulate(CAR, WGC, tau=0.1, road=road)
    results = {}
    for order in (3, 6, 10):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            results[order] = pade_simulate(CAR, WGC, road, tau=0.1, order=order)

    def rms_error(order, name):
        return rms(results[order][name]) / exact.rms["active"][name] - 1

    assert rms_error(3, "body_acceleration") < -0.05
    assert abs(rms_error(3, "actuator_force")) > 0.03
    assert _relative(results[3]["body_acceleration"], exact.active["body_acceleration"]) > 0.3
    for name in ALL_OUTPUTS:
        assert abs(rms_error(6, name)) < 3e-3, name
    assert _relative(results[6]["body_acceleration"], exact.active["body_acceleration"]) > 0.03
    assert not all(np.all(np.isfinite(v)) for v in results[10].values())
    poles = np.linalg.eigvals(np.asarray(pade_closed_loop(CAR, WGC, tau=0.1, order=10).A))
    assert poles.real.max() < 0


def test_paper_gains_result():
    # Measured here (exact delay, cross-checked in the frequency domain above); NOT the
    # paper's 16.6 % / 21 %, and nothing is tuned to match it.  The body displacement
    # improves by 16.2 %; the body acceleration gets 53 % worse.
    sim = simulate(CAR, WGC)
    assert sim.stable and sim.cut_at_s is None
    got = sim.improvement_pct
    assert got["body_displacement"] == pytest.approx(16.2377, abs=1e-3)
    assert got["body_acceleration"] == pytest.approx(-52.6803, abs=1e-3)
    assert got["suspension_deflection"] == pytest.approx(24.0445, abs=1e-3)
    assert got["tire_deflection"] == pytest.approx(-0.5157, abs=1e-3)
    assert set(got) == set(ALL_OUTPUTS) - {"actuator_force"}
    for name in got:
        p, a = sim.rms["passive"][name], sim.rms["active"][name]
        assert got[name] == pytest.approx(100 * (1 - a / p))
    assert sim.rms["passive"]["actuator_force"] == 0.0


@pytest.mark.parametrize("gains", UNSTABLE)
def test_unstable_loop_is_reported_and_not_simulated(gains):
    sim = simulate(CAR, gains, tau=0.1, duration_s=5.0)
    assert sim.stable is False
    assert sim.stability.rhp_roots > 0
    assert sim.active is None and sim.rms["active"] is None and sim.improvement_pct is None
    assert sim.rms["passive"]["body_displacement"] > 0


@pytest.mark.parametrize("gains, tau", [
    (UNSTABLE[0], 0.1), (UNSTABLE[1], 0.1),                    # blocks; 2 and 4 RHP roots
    (Gains(5797.0, -20000.0, 5205.0, -20888.0), 0.01),         # delay line; abscissa 44 1/s
    (Gains(5797.0, -1421.0, 5205.0, 2e6), 0.0),                # tau = 0; abscissa 18 1/s
    (Gains(5797.0, -1421.0, 5205.0, 2e9), 0.0),                # violently unstable
    (Gains(5797.0, -3000.0, 5e5, 1e7), 0.3),
])
def test_unstable_loop_simulated_on_request_is_cut_without_nan_or_warnings(gains, tau):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim = simulate(CAR, gains, tau=tau, duration_s=20.0, simulate_unstable=True)
    assert not sim.stable
    # the exact verdict agrees with the simulation: the response leaves the sane range
    assert sim.cut_at_s is not None and 0 < sim.cut_at_s < 20.0
    n = sim.active["body_displacement"].size
    assert n < sim.t_s.size and sim.t_s[n] == pytest.approx(sim.cut_at_s)
    for name in ALL_OUTPUTS:
        assert np.all(np.isfinite(sim.active[name]))
        assert np.abs(sim.active[name]).max() <= 1e3 * max(np.abs(sim.passive[name]).max(), 1e6)
    assert sim.rms["active"] is None and sim.improvement_pct is None


@pytest.mark.parametrize("gains", [WGC, EQ12])
def test_stable_loop_stays_bounded(gains):
    sim = simulate(CAR, gains, tau=0.1, duration_s=60.0)
    assert sim.stable and sim.stability.spectral_abscissa < 0
    z = sim.active["body_displacement"]
    # no growth: the last 20 s are no larger than the first 40 s
    assert np.abs(z[-20000:]).max() < 2 * np.abs(z[:40000]).max()


def test_psd_in_hz_and_parseval():
    sim = simulate(CAR, WGC, duration_s=40.0)
    f, both = sim.psd("body_acceleration")
    assert f[0] == 0.0 and f[-1] == pytest.approx(500.0)        # Hz, up to Nyquist at 1 kHz
    for case in ("passive", "active"):
        x = getattr(sim, case)["body_acceleration"]
        variance = np.sum(both[case]) * (f[1] - f[0])
        # Welch weighs the record unevenly (7 half-overlapping Hann segments: the first
        # and last few seconds count less), so Parseval holds to a few percent (2.3 % seen)
        assert variance == pytest.approx(np.var(x), rel=0.05)
    f, both = sim.psd("suspension_deflection", nperseg=1024)
    assert f.size == 513
    # a pure tone lands in its bin
    t = np.arange(20000) * 1e-3
    f, p = psd(np.sin(2 * np.pi * 12.5 * t), 1e-3)
    assert f[np.argmax(p)] == pytest.approx(12.5, abs=f[1])
    with pytest.raises(ParameterError, match="output"):
        sim.psd("speed")
    with pytest.raises(ParameterError, match="nperseg"):
        psd(t, 1e-3, nperseg=4)


@pytest.mark.parametrize("n, nperseg", [(20000, 4096), (20000, 1024), (5001, 1001), (999, 8)])
def test_psd_is_scipy_welch(n, nperseg):
    # the batched FFT gives scipy.signal.welch's numbers (periodic Hann, 50 % overlap,
    # constant detrend, density, one-sided; odd segments have no Nyquist bin)
    x = np.random.default_rng(n).standard_normal(n) + 3.0
    f, p = psd(x, 1e-3, nperseg=nperseg)
    f_ref, p_ref = scipy.signal.welch(x, fs=1e3, nperseg=nperseg)
    assert np.array_equal(f, f_ref)
    assert np.max(np.abs(p - p_ref)) < 1e-12 * p_ref.max()


def test_passive_response_and_psd_are_shared_per_car_and_road():
    road = road_profile(duration_s=5.0)
    first = simulate(CAR, WGC, road=road)
    second = simulate(CAR, EQ12, road=road, tau=0.05)
    assert first.passive["body_acceleration"] is second.passive["body_acceleration"]
    with pytest.raises(ValueError):
        first.passive["body_acceleration"][0] = 1.0     # read-only: nobody can spoil the cache
    f, both = second.psd("body_acceleration")
    assert np.array_equal(both["passive"],
                          psd(second.passive["body_acceleration"], road.dt_s)[1])
    # the road's share of the active response is memoised too: the same numbers as afresh
    fresh = _active(CAR, WGC, 0.1, 100.0, road.h_m, road.dt_s, check=False)
    for i, name in enumerate(ALL_OUTPUTS):
        assert np.array_equal(first.active[name], fresh[:, i]), name
    # another road is another passive response
    other = simulate(CAR, WGC, road=road_profile(duration_s=5.0, seed=1))
    assert not np.array_equal(other.passive["body_acceleration"], first.passive["body_acceleration"])


def test_rms_and_improvement_helpers():
    assert rms([3.0, -4.0]) == pytest.approx(np.sqrt(12.5))
    assert improvement_pct(2.0, 1.5) == pytest.approx(25.0)
    assert improvement_pct(2.0, 3.0) == pytest.approx(-50.0)
    assert improvement_pct(0.0, 1.0) is None


@pytest.mark.parametrize("kwargs, name", [
    ({"tau": 0.1005}, "tau"), ({"tau": -0.1}, "tau"), ({"tau": 3.0}, "tau"),
    ({"duration_s": 301.0}, "duration_s"), ({"duration_s": 250.0, "dt_s": 1e-4}, "duration_s"),
    ({"dt_s": 5e-5}, "dt_s"), ({"n_filter": 0.0}, "n_filter"), ({"road_class": "X"}, "road_class"),
    ({"speed_mps": -3.0}, "speed_mps"), ({"seed": "a"}, "seed"),
])
def test_bad_parameters_are_named(kwargs, name):
    with pytest.raises(ParameterError, match=name) as info:
        simulate(CAR, WGC, **kwargs)
    assert info.value.parameter == name


def test_bad_inputs_are_named():
    with pytest.raises(ParameterError, match="kd"):
        Gains(kf=1.0, kd=float("nan"), kp=0.0, ki=0.0)
    with pytest.raises(ParameterError, match="seed"):
        simulate(CAR, WGC, road=road_profile(duration_s=1.0), seed=3)
    with pytest.raises(ParameterError, match="gains"):
        simulate(CAR, (1, 2, 3, 4))
    # tau must be a multiple of the road's step
    with pytest.raises(ParameterError, match="tau"):
        simulate(CAR, WGC, tau=0.1, road=road_profile(duration_s=1.0, dt_s=3e-3))


def test_small_matrix_exponential_matches_scipy():
    # the FOH block of the default loop, and random matrices over a wide range of norms
    import scipy.linalg

    from wgc.simulate import _open_loop, expm_small

    f, g, *_ = _open_loop(QuarterCar(), Gains(-1703, -1421, 5205, -20888), 100.0)
    n, m = g.shape
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n], big[:n, n:n + m], big[n:n + m, n + m:] = f * 1e-3, g * 1e-3, np.eye(m)
    np.testing.assert_allclose(expm_small(big), scipy.linalg.expm(big), rtol=1e-11, atol=1e-14)
    rng = np.random.default_rng(5)
    for scale in (1e-4, 0.3, 3.0, 40.0):
        a = rng.normal(size=(10, 10)) * scale
        expected = scipy.linalg.expm(a)
        assert np.abs(expm_small(a) - expected).max() <= 1e-10 * np.abs(expected).max()
