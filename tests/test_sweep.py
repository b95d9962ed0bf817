import math

import numpy as np
import pytest

from wgc.car import OUTPUTS, QuarterCar
from wgc.design import design, design_pd, design_pi
from wgc.errors import ParameterError
from wgc.frequency import frequency_rms
from wgc.loop import closed_loop
from wgc.simulate import Gains
from wgc.stability import analyze
from wgc.sweep import NOT_STABILISING, crossings, delay_interval, sweep

CAR = QuarterCar()
#: the paper's gains (Section 3; NOTES.md "Stage 2")
PAPER = (-1703.0, -1421.0, 5205.0, -20888.0)


@pytest.fixture(scope="module")
def small():
    return sweep(CAR, tau_min=0.0, tau_max=0.2, steps=5)   # 0, 0.05, 0.1, 0.15, 0.2


def test_every_point_equals_a_direct_design(small):
    design_pd.cache_clear()   # recompute: the sweep must not lean on a shared cache
    design_pi.cache_clear()
    checked = 0
    for p in small.points:
        if p.pi is None:
            continue
        d = design(CAR, tau=p.tau)
        assert p.pd == tuple(d.pd.gains) and p.pi == tuple(d.pi.gains)
        assert p.stable == d.pi.stable and p.rhp_roots == d.pi.rhp_roots
        assert p.spectral_abscissa == d.pi.spectral_abscissa
        assert (p.reason is None) == p.stable and (p.reason in (None, NOT_STABILISING))
        checked += 1
    assert checked == 3  # 0.1, 0.15, 0.2
    stable = [p for p in small.points if p.stable]
    assert [p.tau for p in stable] == [0.1, 0.15]
    for p in stable:
        rms = frequency_rms(CAR, Gains(*p.pd, *p.pi), tau=p.tau, method="integral")
        for name in OUTPUTS:
            assert p.improvement_pct[name] == pytest.approx(
                100 * (1 - rms["active"][name] / rms["passive"][name]), rel=1e-12)
    assert small.points[4].improvement_pct is None  # tau = 0.2 is not stabilising (NOTES)


def _rms_independent(gains, tau, gd_n0=256e-6, speed=30.0, points=8001):
    """Simpson in ln f of |H(j 2 pi f)|^2 Gd(n0) (n/n0)^-2 / v over n in 0.011..2.83 /m,
    with H from the state matrices and the loop closed by hand (loop convention)."""
    f = np.geomspace(0.011 * speed, 2.83 * speed, points)
    s = 2j * np.pi * f
    a, b, c, d = CAR.state_matrices()
    g = np.array([c @ np.linalg.solve(si * np.eye(4) - a, b) + d for si in s])
    out = {}
    for case in ("passive", "active"):
        h = g[:, :, 0]
        if case == "active":
            kf, kd, kp, ki = gains
            k = kf + kd * 100 * s / (s + 100) + kp + ki / s
            fu = -np.exp(-tau * s) * k * g[:, 2, 0] / (1 + np.exp(-tau * s) * k * g[:, 2, 1])
            h = h + g[:, :, 1] * fu[:, None]
        y = np.abs(h) ** 2 * (gd_n0 * (f / speed / 0.1) ** -2 / speed)[:, None] * f[:, None]
        du = np.log(f[1] / f[0])
        out[case] = np.sqrt(du / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum(0) + 2 * y[2:-1:2].sum(0)))
    return 100 * (1 - out["active"] / out["passive"])


def test_improvement_agrees_with_an_independent_integral(small):
    p = small.points[2]
    expected = _rms_independent(p.pd + p.pi, p.tau)
    assert list(p.improvement_pct.values()) == pytest.approx(expected, abs=1e-4)


def test_no_region_is_a_gap_with_its_reason(small):
    p = small.points[0]
    assert p.tau == 0.0 and not p.stable
    assert p.pd is None and p.pi is None and p.improvement_pct is None and p.spectral_abscissa is None
    assert p.reason.startswith("PD stage") and "not closed" in p.reason
    assert math.isnan(small.spectral_abscissa[0]) and math.isnan(small.improvement("body_displacement")[0])


def _check_ends(gains, tau, low, high):
    assert low < tau < high
    for end, inside, outside in ((low, 1 + 1e-6, 1 - 1e-6), (high, 1 - 1e-6, 1 + 1e-6)):
        assert analyze(closed_loop(CAR, end * inside, *gains)).stable
        assert not analyze(closed_loop(CAR, end * outside, *gains)).stable
        # the end is exact: a root sits on the imaginary axis there
        c = next(c for c in crossings(CAR, *gains, tau_max=high * 1.01) if c.tau_s == end)
        qp = closed_loop(CAR, end, *gains)
        s = 1j * c.omega_rad_s
        assert abs(qp(s)) < 1e-10 * qp.terms_magnitude(s)
        assert c.direction == (1 if end == high else -1)


def test_interval_of_the_paper_gains():
    low, high = delay_interval(CAR, *PAPER, tau=0.1)
    _check_ends(PAPER, 0.1, low, high)
    assert (low, high) == pytest.approx((0.074423, 0.114713), abs=1e-6)


def test_interval_of_the_default_design(small):
    assert small.design_tau == 0.1 and small.interval_reason is None
    d = design(CAR, tau=0.1)
    assert small.design_gains == (*d.pd.gains, *d.pi.gains)
    _check_ends(small.design_gains, 0.1, *small.interval)


def test_interval_down_to_zero_and_not_stabilising():
    low, high = delay_interval(CAR, *PAPER, tau=0.005)
    assert low == 0.0 and analyze(closed_loop(CAR, 0.0, *PAPER)).stable
    assert not analyze(closed_loop(CAR, high * (1 + 1e-6), *PAPER)).stable
    with pytest.raises(ParameterError, match=r"tau: the gains are not stabilising at tau = 0.05"):
        delay_interval(CAR, *PAPER, tau=0.05)
    # ki = 0 is a PD + P loop (the integrator's s divides out): the same interval as the
    # PD loop with kf + kp
    low, high = delay_interval(CAR, -1703, -1421, 5205, 0.0, tau=0.1)
    assert low < 0.1 < high
    assert (low, high) == pytest.approx(delay_interval(CAR, 3502, -1421, 0.0, 0.0, tau=0.1))


def test_progress_and_cancel():
    calls = []
    r = sweep(CAR, tau_min=0.1, tau_max=0.12, steps=3, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 3), (2, 3), (3, 3)] and not r.cancelled and len(r.points) == 3
    r = sweep(CAR, tau_min=0.1, tau_max=0.12, steps=3, should_stop=lambda: len(calls) >= 4,
              progress=lambda done, total: calls.append((done, total)))
    assert r.cancelled and [p.tau for p in r.points] == [0.1] and list(r.taus) == [0.1, 0.11, 0.12]


@pytest.mark.parametrize("kwargs, parameter", [
    ({"steps": 0}, "steps"), ({"steps": 202}, "steps"), ({"steps": 2.5}, "steps"),
    ({"steps": True}, "steps"), ({"tau_min": -0.1}, "tau_min"), ({"tau_max": 2.5}, "tau_max"),
    ({"tau_min": 0.2, "tau_max": 0.1}, "tau_max"), ({"tau_min": float("nan")}, "tau_min"),
    ({"design_tau": float("inf")}, "design_tau"), ({"center": "middle"}, "center"),
    ({"road_class": "Z"}, "road_class"), ({"speed_mps": 0}, "speed_mps"),
    ({"progress": 3}, "progress"),
])
def test_bad_input_names_the_parameter(kwargs, parameter):
    with pytest.raises(ParameterError) as e:
        sweep(CAR, **kwargs)
    assert e.value.parameter == parameter and str(e.value).startswith(parameter + ":")
