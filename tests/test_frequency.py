import dataclasses

import control
import numpy as np
import pytest

from wgc import ParameterError, QuarterCar
from wgc.baseline import pade_closed_loop
from wgc.frequency import (closed_loop_frequency_response, frequency_rms,
                           passive_frequency_response, plant_frequency_response)
from wgc.loop import closed_loop, pd_num_den, pi_num_den
from wgc.road import road_profile
from wgc.simulate import ALL_OUTPUTS, Gains, simulate

CAR = QuarterCar()
WGC = Gains(kf=-1703.0, kd=-1421.0, kp=5205.0, ki=-20888.0)   # NOTES: the paper's design
OMEGA = np.geomspace(0.5, 600.0, 400)


def test_plant_matches_eq3_and_python_control():
    g = plant_frequency_response(CAR, OMEGA)
    # z1 - z2 from fu is eq. 3
    num, den = CAR.plant_num_den()
    s = 1j * OMEGA
    np.testing.assert_allclose(g[:, 2, 1], np.polyval(num, s) / np.polyval(den, s), rtol=1e-10)
    reference = np.asarray(control.frequency_response(CAR.state_space(), OMEGA).complex)
    np.testing.assert_allclose(g, reference.transpose(2, 0, 1), rtol=1e-9, atol=1e-14)
    passive = passive_frequency_response(CAR, OMEGA)
    assert np.all(passive["actuator_force"] == 0)
    # the body follows a slow road and the tire deflection vanishes there
    slow = passive_frequency_response(CAR, [1e-3])
    assert abs(slow["body_displacement"][0] - 1) < 1e-5 and abs(slow["tire_deflection"][0]) < 1e-5


def test_tau_zero_matches_python_controls_closed_loop():
    h = closed_loop_frequency_response(CAR, WGC, OMEGA, tau=0.0)
    closed = pade_closed_loop(CAR, WGC, tau=0.0)
    reference = np.asarray(control.frequency_response(closed, OMEGA).complex)[:, 0, :]
    for i, name in enumerate(ALL_OUTPUTS):
        np.testing.assert_allclose(h[name], reference[i], rtol=1e-8, err_msg=name)


def test_loop_denominator_is_the_cores_characteristic_equation():
    # 1 + (C_PD + C_PI) Gp e^{-j omega tau} = Delta(j omega) / (s Dp D_PD), Delta from
    # wgc.loop.closed_loop: the same loop convention as the stability test
    tau = 0.1
    s = 1j * OMEGA
    h = closed_loop_frequency_response(CAR, WGC, OMEGA, tau=tau)
    num, den = CAR.plant_num_den()
    n_pd, d_pd = pd_num_den(WGC.kf, WGC.kd)
    n_pi, d_pi = pi_num_den(WGC.kp, WGC.ki)
    k = np.polyval(n_pd, s) / np.polyval(d_pd, s) + np.polyval(n_pi, s) / np.polyval(d_pi, s)
    gp = np.polyval(num, s) / np.polyval(den, s)
    delta = closed_loop(CAR, tau, WGC.kf, WGC.kd, WGC.kp, WGC.ki)(s)
    one_plus_loop = delta / (s * np.polyval(den, s) * np.polyval(d_pd, s))
    np.testing.assert_allclose(1 + k * gp * np.exp(-s * tau), one_plus_loop, rtol=1e-9)
    # and suspension deflection from h is the open-loop one divided by it
    open_loop = plant_frequency_response(CAR, OMEGA)[:, 2, 0]
    np.testing.assert_allclose(h["suspension_deflection"], open_loop / one_plus_loop, rtol=1e-8)


@pytest.mark.parametrize("f0", [1.3, 9.0])
def test_delayed_response_to_one_tone_matches_simulation(f0):
    # a single cosine road, 30 s at 1 kHz; after the transient, the simulated output is
    # |H| cos(2 pi f0 t + arg H) with the exact delayed H (error: the hold, O((omega dt)^2))
    t = np.arange(30_000) * 1e-3
    tone = np.cos(2 * np.pi * f0 * t) * 0.01
    base = road_profile(duration_s=30.0)
    road = dataclasses.replace(base, h_m=tone, frequencies_hz=[f0], amplitudes_m=[0.01],
                               phases_rad=[0.0])
    sim = simulate(CAR, WGC, tau=0.1, road=road)
    h = closed_loop_frequency_response(CAR, WGC, [2 * np.pi * f0], tau=0.1)
    late = t >= 20.0
    for name in ALL_OUTPUTS:
        expected = 0.01 * np.abs(h[name][0]) * np.cos(2 * np.pi * f0 * t[late] + np.angle(h[name][0]))
        scale = np.abs(expected).max()
        assert np.abs(sim.active[name][late] - expected).max() < 5e-4 * scale, name   # a 1 ms error in tau gives 6e-3


def test_harmonic_sum_equals_band_integral_on_a_long_road():
    road = road_profile(duration_s=100.0, seed=0)
    by_harmonics = frequency_rms(CAR, WGC, tau=0.1, road=road)
    by_integral = frequency_rms(CAR, WGC, tau=0.1, method="integral")
    for case in ("passive", "active"):
        for name in ALL_OUTPUTS:
            a, b = by_harmonics[case][name], by_integral[case][name]
            # observed agreement 1e-5 (df = 0.01 Hz is fine against the ~0.8 Hz resonances)
            assert a == pytest.approx(b, rel=1e-3, abs=1e-300), (case, name)
    assert by_integral["passive"]["actuator_force"] == 0.0


def test_bad_parameters_are_named():
    with pytest.raises(ParameterError, match="method"):
        frequency_rms(CAR, WGC, method="fft")
    with pytest.raises(ParameterError, match="road"):
        frequency_rms(CAR, WGC, method="harmonics")
    with pytest.raises(ParameterError, match="omega_rad_s"):
        plant_frequency_response(CAR, [-1.0])
    with pytest.raises(ParameterError, match="tau"):
        closed_loop_frequency_response(CAR, WGC, OMEGA, tau=-0.1)
    with pytest.raises(ParameterError, match="points"):
        frequency_rms(CAR, WGC, method="integral", points=5)
