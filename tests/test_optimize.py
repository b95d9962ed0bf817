"""The optimiser (issue 8): stable, feasible, no worse than the WGC, frequency domain equal to
the time simulation, deterministic."""

import numpy as np
import pytest

from wgc.car import QuarterCar
from wgc.design import design
from wgc.errors import ParameterError
from wgc.frequency import frequency_rms
from wgc.loop import closed_loop
from wgc.optimize import CANDIDATES, Optimum, _rms, compare, optimize, search_bounds
from wgc.simulate import Gains, simulate
from wgc.stability import analyze

CAR = QuarterCar()
#: small budgets keep every test within seconds; the defaults reach the same optimum
BUDGET = dict(maxiter=15, popsize=5, polish_evaluations=200)


@pytest.fixture(scope="module")
def wgc_gains():
    d = design(CAR, tau=0.1)
    return (*d.pd.gains, *d.pi.gains)


@pytest.fixture(scope="module")
def optimum():
    return optimize(CAR, tau=0.1, seed=0, **BUDGET)


def test_rms_equals_the_frequency_module(wgc_gains):
    # same band, grid and rule as wgc.frequency (method "integral"): an independent code path
    for gains in (wgc_gains, (2311.3, -839.9, -1621.9, -21570.1)):
        mine = _rms(CAR, gains, 0.1, "C", 30.0)
        theirs = frequency_rms(CAR, Gains(*gains), tau=0.1, road_class="C", speed_mps=30.0,
                               method="integral")
        for case in ("passive", "active"):
            for name, value in theirs[case].items():
                assert mine[case][name] == pytest.approx(value, rel=1e-9, abs=1e-12), (case, name)


def test_kf_and_kp_reach_the_loop_only_as_a_sum(wgc_gains):
    # why the search is over (kd, kp, ki) with kf fixed
    kf, kd, kp, ki = wgc_gains
    a = closed_loop(CAR, 0.1, kf, kd, kp, ki)
    b = closed_loop(CAR, 0.1, kf + 3000.0, kd, kp - 3000.0, ki)
    np.testing.assert_allclose(a.a, b.a, rtol=1e-12)
    np.testing.assert_allclose(a.b, b.b, rtol=1e-9, atol=1e-6 * np.abs(a.b).max())


def test_optimum_is_exactly_stable_and_feasible(optimum):
    assert isinstance(optimum, Optimum) and optimum.feasible and optimum.stable
    report = analyze(closed_loop(CAR, 0.1, *optimum.gains))   # independent check
    assert report.stable and report.rhp_roots == 0
    assert report.spectral_abscissa <= -0.5
    rms = frequency_rms(CAR, Gains(*optimum.gains), tau=0.1, method="integral")
    assert rms["active"]["suspension_deflection"] <= rms["passive"]["suspension_deflection"]
    c = optimum.constraints
    assert set(c) == {"spectral_abscissa", "suspension_deflection_rms", "actuator_force_rms"}
    assert all(v["satisfied"] for v in c.values())
    assert c["spectral_abscissa"]["limit"] == -0.5
    assert c["suspension_deflection_rms"]["limit"] == pytest.approx(
        rms["passive"]["suspension_deflection"], rel=1e-9)
    assert optimum.iterations > 0 and optimum.evaluations > 0 and optimum.seconds > 0


def test_optimum_beats_the_wgc_on_the_same_road(optimum, wgc_gains):
    assert optimum.start == dict(zip(("kf", "kd", "kp", "ki"), wgc_gains))
    f_opt = frequency_rms(CAR, Gains(*optimum.gains), tau=0.1, method="integral")
    f_wgc = frequency_rms(CAR, Gains(*wgc_gains), tau=0.1, method="integral")
    assert f_opt["active"]["body_acceleration"] <= f_wgc["active"]["body_acceleration"]
    assert (optimum.improvement_pct["body_acceleration"]
            >= optimum.start_improvement_pct["body_acceleration"])
    # and in the time domain, on one seeded road
    s_opt = simulate(CAR, Gains(*optimum.gains), tau=0.1, seed=3)
    s_wgc = simulate(CAR, Gains(*wgc_gains), tau=0.1, seed=3)
    assert s_opt.rms["active"]["body_acceleration"] <= s_wgc.rms["active"]["body_acceleration"]


def test_wgc_point_is_in_the_first_population(wgc_gains):
    # one generation, no polish: the best member can be no worse than the WGC (feasible here)
    o = optimize(CAR, tau=0.1, maxiter=1, popsize=3, polish_evaluations=0, verify=False)
    wgc = _rms(CAR, wgc_gains, 0.1, "C", 30.0)["active"]["body_acceleration"]
    assert o.rms["active"]["body_acceleration"] <= wgc


def test_frequency_domain_agrees_with_time_simulation(optimum):
    sim = optimum.simulation
    assert sim is not None and sim["stable"] and sim["duration_s"] == 40.0
    for case in ("passive", "active"):
        for name in ("body_acceleration", "suspension_deflection", "body_displacement",
                     "tire_deflection"):
            assert sim["rms"][case][name] == pytest.approx(optimum.rms[case][name], rel=0.03), (case, name)
    assert sim["rms"]["active"]["actuator_force"] == pytest.approx(
        optimum.rms["active"]["actuator_force"], rel=0.03)


def test_same_seed_same_optimum(optimum):
    again = optimize(CAR, tau=0.1, seed=0, verify=False, **BUDGET)
    assert again.gains == optimum.gains
    assert again.evaluations == optimum.evaluations


def test_force_limit_is_met():
    o = optimize(CAR, tau=0.1, force_limit_n=300.0, verify=False, **BUDGET)
    c = o.constraints["actuator_force_rms"]
    assert o.feasible and c["limit"] == 300.0 and c["value"] <= 300.0
    assert o.rms["active"]["actuator_force"] <= 300.0


def test_progress_is_called_and_can_stop():
    seen = []
    o = optimize(CAR, tau=0.1, maxiter=50, popsize=3, polish_evaluations=0, verify=False,
                 progress=lambda generation, value: seen.append((generation, value)) or generation >= 2)
    assert [g for g, _ in seen] == [1, 2]
    assert seen[1][1] <= seen[0][1]
    assert o.iterations <= 2


def test_search_bounds_hold_the_centres(wgc_gains):
    box = search_bounds(CAR, tau=0.1)
    assert len(box) == 4 and all(lo < hi for lo, hi in box)
    assert all(lo <= g <= hi for (lo, hi), g in zip(box, wgc_gains))


def test_compare_rows(optimum, wgc_gains):
    user = (5000.0, -1000.0, 0.0, -10000.0)
    rows = compare(CAR, tau=0.1, road_class="C", speed_mps=30.0, user=user, optimum=optimum,
                   fastest_evaluations=40)
    assert [r["name"] for r in rows] == list(CANDIDATES)
    keys = {"name", "label", "kf", "kd", "kp", "ki", "stable", "spectral_abscissa",
            "improvement_pct", "rms"}
    assert all(set(r) == keys for r in rows)
    by = {r["name"]: r for r in rows}
    assert (by["eq12"]["kf"], by["eq12"]["kd"], by["eq12"]["kp"], by["eq12"]["ki"]) == wgc_gains
    assert by["optimum"]["improvement_pct"]["body_acceleration"] >= \
        by["eq12"]["improvement_pct"]["body_acceleration"]
    assert by["fastest-decay"]["stable"]
    assert by["fastest-decay"]["spectral_abscissa"] <= by["eq12"]["spectral_abscissa"]
    assert (by["user"]["kf"], by["user"]["kd"], by["user"]["kp"], by["user"]["ki"]) == user
    for r in rows:
        assert r["stable"] == analyze(closed_loop(CAR, 0.1, r["kf"], r["kd"], r["kp"], r["ki"])).stable
        # no RMS for a loop that is not stable
        assert (r["improvement_pct"] is None) == (not r["stable"])
        if r["stable"]:
            assert set(r["improvement_pct"]) == {"body_displacement", "body_acceleration",
                                                 "suspension_deflection", "tire_deflection"}


def test_compare_without_optional_rows():
    rows = compare(CAR, tau=0.1, fastest=False)
    assert [r["name"] for r in rows] == ["eq12", "printed", "centroid", "stable-centroid"]


@pytest.mark.parametrize("kwargs, name", [
    ({"sigma_min": -0.1}, "sigma_min"), ({"sigma_min": float("nan")}, "sigma_min"),
    ({"sigma_min": float("inf")}, "sigma_min"),
    ({"speed_mps": 0.0}, "speed_mps"), ({"speed_mps": 1e4}, "speed_mps"),
    ({"road_class": "Z"}, "road_class"), ({"road_class": 3}, "road_class"),
    ({"seed": -1}, "seed"), ({"seed": 1.5}, "seed"), ({"seed": True}, "seed"),
    ({"force_limit_n": 0.0}, "force_limit_n"), ({"force_limit_n": -5.0}, "force_limit_n"),
    ({"force_limit_n": float("nan")}, "force_limit_n"),
    ({"maxiter": 0}, "maxiter"), ({"maxiter": 10**6}, "maxiter"), ({"popsize": 1}, "popsize"),
    ({"tau": -0.1}, "tau"), ({"progress": 3}, "progress"), ({"car": "x"}, "car"),
])
def test_bad_input_names_the_parameter(kwargs, name):
    with pytest.raises(ParameterError) as e:
        optimize(**kwargs)
    assert e.value.parameter == name and str(e.value).startswith(name)


@pytest.mark.parametrize("user, name", [((1, 2, 3), "user"), ({"kf": 1, "kd": 2}, "user"),
                                        ((1, 2, 3, float("nan")), "ki")])
def test_compare_bad_user_gains(user, name):
    with pytest.raises(ParameterError) as e:
        compare(CAR, user=user, fastest=False)
    assert e.value.parameter == name
