import numpy as np
import pytest

from wgc import ParameterError, QuarterCar, RegionError
from wgc.design import design, plane_map
from wgc.stability import analyze, rhp_counts
from wgc.loop import closed_loop


def test_default_design_is_stabilising():
    d = design()
    assert d.pd.omega_max_auto and d.pd.omega_max == pytest.approx(15.7898, abs=1e-3)
    assert d.pd.points == 315
    assert d.pd.stable and d.pi.stable
    assert d.pi.for_pd == d.pd.gains
    # the readout's full-loop verdict is the full loop's exact verdict
    kf, kd = d.pd.gains
    kp, ki = d.pi.gains
    rep = analyze(closed_loop(d.car, d.tau, kf, kd, kp, ki))
    assert rep.stable and rep.spectral_abscissa == pytest.approx(d.pi.spectral_abscissa)


def test_wgc_points_lie_in_the_exact_stable_set():
    # NOTES: at tau = 0.1 both WGC points are stabilising; the map says so too
    d = design(pd_omega_max=15.8, all_centers=True)
    for stage in (d.pd, d.pi):
        m = plane_map(stage)
        j = np.argmin(np.abs(m.g1 - stage.gains[0]))
        i = np.argmin(np.abs(m.g2 - stage.gains[1]))
        assert m.stable[i, j]
        assert stage.centers["stable-centroid"] is not None


def test_tau_02_eq12_point_is_not_stabilising():
    # NOTES: at tau = 0.2 the eq. 12 point has two roots in the right half plane
    d = design(tau=0.2)
    assert not d.pd.stable and d.pd.rhp_roots == 2
    s = design(tau=0.2, center="stable-centroid")
    assert s.pd.stable


def test_stage2_accepts_any_pd_gains():
    d = design(kf=-1703, kd=-1421)
    assert d.pi.for_pd == (-1703, -1421)
    assert d.pi.gains == pytest.approx((5205, -20888), rel=1e-3)


def test_centres_differ_and_are_labelled():
    d = design(all_centers=True)
    c = d.pd.centers
    assert set(c) == {"eq12", "printed", "centroid", "stable-centroid"}
    assert c["printed"][1] == c["eq12"][1]
    assert c["printed"][0] == pytest.approx(c["eq12"][0] - 15000 / 2)


@pytest.mark.parametrize("kwargs, name", [
    (dict(tau=-0.1), "tau"), (dict(tau=float("nan")), "tau"), (dict(pd_step=0), "pd_step"),
    (dict(pi_step=-1), "pi_step"), (dict(center="middle"), "center"),
    (dict(pd_omega_max=0.01), "pd_omega_max"), (dict(pd_step=1e-6), "pd_step"),
    (dict(kf=1.0), "kd"), (dict(kf=float("inf"), kd=0), "kf"),
])
def test_bad_input_names_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        design(**kwargs)


def test_unclosed_region_is_a_region_error():
    with pytest.raises(RegionError, match="PD stage"):
        design(tau=0.0)


def test_stable_centroid_is_the_mean_of_the_piece_nearest_the_point():
    from wgc.centers import stable_centroid
    g1, g2 = np.linspace(0.0, 9.0, 10), np.linspace(-40.0, 50.0, 7)   # cells (g1[j], g2[i])
    stable = np.zeros((7, 10), dtype=bool)
    stable[1:3, 1:4] = True          # piece A: 6 cells
    stable[4:7, 6:9] = True          # piece B: 9 cells
    stable[6, 9] = True              # joined to B
    cells_b = [(i, j) for i in range(7) for j in range(10) if stable[i, j] and j >= 6]
    expected_b = (np.mean([g1[j] for _, j in cells_b]), np.mean([g2[i] for i, _ in cells_b]))
    assert stable_centroid(stable, g1, g2, (7.0, 20.0)) == pytest.approx(expected_b)
    # an unstable point takes the piece nearest to it (distances relative to each axis' span)
    assert stable_centroid(stable, g1, g2, (2.0, 5.0)) == pytest.approx((2.0, -17.5))
    with pytest.raises(RegionError):
        stable_centroid(np.zeros((7, 10), dtype=bool), g1, g2, (0.0, 0.0))
