import numpy as np
import pytest

from wgc import ParameterError, QuarterCar, RegionError, pd_plane, pi_plane
from wgc.centers import weighted_geometric_centre
from wgc.locus import boundary, first_return, locus, omega_grid, poles, real_root_residual

CAR = QuarterCar()


def test_real_root_line_is_derived_not_constant():
    # Delta(0) = 0 gives kf* = -Dp(0)/Np(0) = k1 for this plant (NOTES, stage 1)
    for k1 in (15000.0, 22000.0):
        c1, c2, c0 = pd_plane(QuarterCar(k1=k1), 0.1).real_root_line()
        assert c2 == 0
        assert -c0 / c1 == pytest.approx(k1, rel=1e-12)
    c1, c2, c0 = pi_plane(CAR, 0.1, -1703, -1421).real_root_line()
    assert c1 == 0 and c0 == 0  # ki = 0


def test_paper_stage1_numbers():
    # NOTES: omega_max = 15.8, d = 0.05 -> m = 316, kd = -1420.7 (paper -1421),
    # eq. 12 kf = 5796.6, as printed kf = -1703.4 (paper -1703)
    plane = pd_plane(CAR, 0.1)
    loc = locus(plane, 0.05, 15.8)
    assert len(loc.omega) == 316
    line = plane.real_root_line()
    kf, kd = weighted_geometric_centre(loc.g1, loc.g2, line)
    assert kd == pytest.approx(-1420.7, abs=0.05)
    assert kf == pytest.approx(5796.6, abs=0.05)
    kf_printed, kd_printed = weighted_geometric_centre(loc.g1, loc.g2, line, as_printed=True)
    assert kf_printed == pytest.approx(-1703.4, abs=0.05)
    assert kd_printed == kd


def test_auto_omega_max_stage1():
    # NOTES: the boundary returns to kf = 15000 at "about 15.77"; root-finding gives 15.7898
    # (the residual changes sign there), which the paper rounded up to 15.8
    plane = pd_plane(CAR, 0.1)
    w = first_return(plane, 0.05)
    assert w == pytest.approx(15.77, abs=0.03)
    g1, g2 = boundary(plane, np.array([w - 1e-3, w, w + 1e-3]))
    r = real_root_residual(plane, g1, g2)
    assert r[0] * r[2] < 0 and abs(r[1]) < 1e-6
    # the return does not depend on the grid step (it is root-found, not the last grid point)
    assert first_return(plane, 0.01) == pytest.approx(w, abs=1e-9)


def test_paper_stage2_numbers():
    # NOTES: PD gains (-1703, -1421), d = 0.01, omega up to the first return (about 9.38):
    # (kp, ki) = (5205, -20888) to 4 digits
    plane = pi_plane(CAR, 0.1, -1703, -1421)
    loc = locus(plane, 0.01)
    assert loc.omega_max == pytest.approx(9.38, abs=0.01)
    kp, ki = weighted_geometric_centre(loc.g1, loc.g2, plane.real_root_line())
    assert kp == pytest.approx(5205, rel=1e-3)
    assert ki == pytest.approx(-20888, rel=1e-3)
    assert kp == pytest.approx(np.mean(loc.g1))
    assert ki == pytest.approx(np.sum(loc.g2) / (2 * len(loc.g2)))


@pytest.mark.parametrize("which", ["pd", "pi"])
def test_every_boundary_point_puts_a_root_on_the_axis(which):
    plane = pd_plane(CAR, 0.1) if which == "pd" else pi_plane(CAR, 0.1, 5797, -1421)
    omega = np.linspace(0.05, 60, 3000)
    g1, g2 = boundary(plane, omega)
    ok = np.isfinite(g1) & np.isfinite(g2)
    a, b0, b1, b2 = plane.terms(omega)
    delta = a + b0 + g1 * b1 + g2 * b2
    scale = np.abs(a) + np.abs(b0) + np.abs(g1 * b1) + np.abs(g2 * b2)
    assert ok.mean() > 0.99
    assert np.max(np.abs(delta[ok]) / scale[ok]) < 1e-12
    # independently: the quasi-polynomial itself at j omega
    for k in range(0, len(omega), 250):
        qp = plane.quasi_polynomial(g1[k], g2[k])
        assert abs(qp(1j * omega[k])) < 1e-11 * qp.terms_magnitude(1j * omega[k])


def test_poles_of_the_locus_are_the_plant_zeros_on_the_axis():
    # Np = -((m1 + m2) s^2 + k2)/(m1 m2) vanishes at omega = sqrt(k2/(m1 + m2))
    expected = np.sqrt(CAR.k2 / (CAR.m1 + CAR.m2))
    assert poles(pd_plane(CAR, 0.1))[0] == pytest.approx(expected, rel=1e-6)
    with pytest.raises(RegionError, match="infinity"):
        locus(pd_plane(CAR, 0.1), 0.05, 30.0)


def test_no_return_is_reported():
    # without delay the PD locus runs off to infinity before it closes
    with pytest.raises(RegionError, match="PD stage"):
        locus(pd_plane(CAR, 0.0), 0.05, stage="PD stage")


@pytest.mark.parametrize("kwargs, name", [
    (dict(step=0.0, omega_max=10), "step"),
    (dict(step=-1, omega_max=10), "step"),
    (dict(step=float("nan"), omega_max=10), "step"),
    (dict(step=0.05, omega_max=0.01), "omega_max"),
    (dict(step=1e-5, omega_max=10), "step"),
])
def test_bad_grids(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        omega_grid(**kwargs)


def test_subnormal_step_is_a_grid_cap_error_not_an_overflow():
    # found by tests/test_fuzz.py: 10 / 1e-320 is inf, and int(inf) raised OverflowError
    with pytest.raises(ParameterError, match="grid points"):
        omega_grid(1e-320, 10.0)


def test_scalar_residual_is_the_vectorised_one():
    # the root finder's plain-Python residual gives what boundary + real_root_residual give
    from wgc.locus import _residual_at
    for plane in (pd_plane(QuarterCar(), 0.1), pi_plane(QuarterCar(), 0.1, 5767.1, -1394.8)):
        omega = np.linspace(0.05, 40.0, 97)
        expected = real_root_residual(plane, *boundary(plane, omega))
        got = np.array([_residual_at(plane)(w) for w in omega])
        assert np.allclose(got, expected, rtol=1e-10, atol=1e-9 * np.abs(expected).max())


def test_real_arithmetic_on_the_axis_is_the_polynomial_at_j_omega():
    from wgc.loop import on_axis
    omega = np.linspace(0.0, 250.0, 41)
    for p in ([3.0], [2.0, -1.0], [1.0, 11.9, 3519.0, 5716.6, 142914.5], np.arange(1.0, 10.0)):
        re, im = on_axis(np.array(p), omega)
        exact = np.polyval(p, 1j * omega)
        assert np.allclose(re + 1j * im, exact, rtol=1e-13, atol=1e-13 * np.abs(exact).max())
    # the plane's terms: each polynomial at j omega, the delayed ones times e^{-j omega tau}
    plane = pi_plane(QuarterCar(), 0.1, 5767.1, -1394.8)
    terms = plane.terms(omega)
    delay = np.exp(-1j * omega * plane.tau)
    for got, p, factor in zip(terms, (plane.a, plane.b0, plane.b1, plane.b2), (1.0, delay, delay, delay)):
        exact = np.polyval(p, 1j * omega) * factor
        assert np.allclose(got, exact, rtol=1e-12, atol=1e-12 * np.abs(exact).max())
