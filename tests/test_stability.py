import numpy as np
import pytest
from scipy import ndimage

from wgc import QuarterCar, closed_loop, inner_loop, pd_plane, pi_plane
from wgc.loop import QuasiPolynomial
from wgc.stability import (analyze, rhp_count, rhp_counts, rightmost_roots, root_bound, shifted,
                           stability_map)

CAR = QuarterCar()


def test_polynomial_case_matches_numpy_roots():
    # tau = 0: the quasi-polynomial is a polynomial; its roots are known independently
    rng = np.random.default_rng(3)
    for _ in range(20):
        roots = rng.normal(size=5) * 3 + 1j * rng.normal(size=5) * 4
        p = np.real(np.poly(np.concatenate([roots, roots.conj()])))
        qp = QuasiPolynomial(p, np.zeros(1), 0.0)
        expected = int(np.sum(np.concatenate([roots, roots.conj()]).real > 0))
        assert rhp_count(qp) == expected


def test_scalar_delay_equation_has_known_boundary():
    # s + a e^{-tau s} (a > 0) is stable iff a tau < pi/2 (classical result)
    for a_tau, stable in [(1.5, True), (1.6, False), (3.0, False), (0.3, True)]:
        qp = QuasiPolynomial(np.array([1.0, 0.0]), np.array([a_tau]), 1.0)
        assert analyze(qp).stable is stable
        assert (rhp_count(qp) == 0) is stable


def test_rightmost_roots_are_roots():
    qp = closed_loop(CAR, 0.1, -1703, -1421, 5205, -20888)
    roots = analyze(qp).rightmost_roots
    assert len(roots) >= 4
    assert np.all(np.abs(qp(roots)) < 1e-9 * qp.terms_magnitude(roots))
    # the collocation-seeded route finds the same rightmost roots, and only true roots
    other = rightmost_roots(qp, 6, collocation=40)
    np.testing.assert_allclose(other[:2], roots[:2], rtol=1e-9)
    assert np.all(np.abs(qp(other)) < 1e-9 * qp.terms_magnitude(other))


def test_spectral_abscissa_is_certified_by_a_shifted_count():
    qp = inner_loop(CAR, 0.1, 5797, -1421)
    rep = analyze(qp)
    sigma = rep.spectral_abscissa
    assert rhp_count(shifted(qp, sigma - 1e-3)) >= 1
    assert rhp_count(shifted(qp, sigma + 1e-3)) == 0


@pytest.mark.parametrize("kd, stable", [(-3000, False), (-2150, True), (-1421, True),
                                        (600, True), (700, False), (1000, False)])
def test_higher_branches_bound_the_stable_set(kd, stable):
    # NOTES: at tau = 0.1, kf = 5797 the loop is stable only for kd in about (-2200, 650),
    # although the paper's closed region reaches from about -9700 to +2100
    assert analyze(inner_loop(CAR, 0.1, 5797, kd)).stable is stable


def test_points_inside_the_paper_region_beyond_the_branches_are_unstable():
    from wgc.centers import closed_polygon
    from wgc.locus import locus
    from matplotlib.path import Path

    plane = pd_plane(CAR, 0.1)
    loc = locus(plane, 0.05, 15.8)
    poly = Path(np.column_stack(closed_polygon(loc.g1, loc.g2, plane.real_root_line())))
    inside = [(kf, kd) for kf in (5797, 12000) for kd in (-9000, -5000, 1500, 2000)
              if poly.contains_point((kf, kd))]
    assert len(inside) >= 4
    for kf, kd in inside:
        assert not analyze(inner_loop(CAR, 0.1, kf, kd)).stable


def _random_checks(plane, window, n, seed):
    rng = np.random.default_rng(seed)
    m = stability_map(plane, *window, shape=(150, 150))
    depth = ndimage.distance_transform_edt(~m.boundary_cells)
    i = rng.integers(0, 150, n)
    j = rng.integers(0, 150, n)
    far = depth[i, j] >= 2
    return m, i[far], j[far]


@pytest.mark.parametrize("which", ["pd", "pi"])
def test_map_agrees_with_point_test_and_with_roots(which):
    if which == "pd":
        plane, window = pd_plane(CAR, 0.1), ((-25000, 20000), (-12000, 4000))
    else:
        plane, window = pi_plane(CAR, 0.1, -1703, -1421), ((-25000, 25000), (-60000, 20000))
    m, i, j = _random_checks(plane, window, 120, seed=11)
    assert len(i) > 60
    assert 0.02 < m.stable.mean() < 0.98  # the window shows both
    counts = rhp_counts(plane, m.g1[j], m.g2[i])
    np.testing.assert_array_equal(counts, m.rhp[i, j])
    # a third, independent view: Newton-refined roots on the right of the axis
    for k in range(0, len(i), 6):
        qp = plane.quasi_polynomial(m.g1[j[k]], m.g2[i[k]])
        rep = analyze(qp)
        roots = rep.rightmost_roots
        seen = int(np.sum(np.where(roots.imag > 0, 2, 1)[roots.real > 0]))
        assert rep.rhp_roots == m.rhp[i[k], j[k]] == seen


def test_points_just_off_the_boundary():
    # a boundary point at omega puts a root on the axis; a step across it changes the count
    from wgc.locus import boundary

    plane = pd_plane(CAR, 0.1)
    for w in (3.0, 8.0, 12.0):
        kf, kd = boundary(plane, np.array([w]))
        below, above = (rhp_count(plane.quasi_polynomial(kf[0], kd[0] + dk)) for dk in (-5.0, 5.0))
        assert abs(below - above) == 2  # a complex pair crosses the axis


def test_root_bound_contains_rhp_roots():
    qp = inner_loop(CAR, 0.1, 5797, -3000)
    rep = analyze(qp)
    r = root_bound(qp.a, qp.b)
    rhp = rep.rightmost_roots[rep.rightmost_roots.real > 0]
    assert rhp.size and np.all(np.abs(rhp) <= r)


def test_ki_zero_is_a_pd_plus_p_loop_without_a_root_at_zero():
    # with ki = 0 the PI part is the constant kp: the loop equals a PD loop with kf + kp
    full = analyze(closed_loop(CAR, 0.1, 2000, -1421, 3797, 0.0))
    same = analyze(inner_loop(CAR, 0.1, 5797, -1421))
    assert full.rhp_roots == same.rhp_roots == 0 and full.stable
    assert full.spectral_abscissa == pytest.approx(same.spectral_abscissa, rel=1e-9)


def test_work_is_bounded_for_long_delays_and_stiff_cars():
    # found by the fuzz work (issue 5): these allowed inputs once took 10-16 s in analyze;
    # the counts stay exact, the collocation is capped, the abscissa says if it is certified
    from wgc.stability import _MAX_COLLOCATION, _collocation

    for car, tau in ((CAR, 2.0), (QuarterCar(m1=1, k1=1e7), 0.1)):
        qp = inner_loop(car, tau, 5797, -1421)
        assert _collocation(qp) <= _MAX_COLLOCATION
        rep = analyze(qp)
        assert rep.rhp_roots == rhp_count(qp) >= 0
        if rep.abscissa_certified:
            assert rhp_count(shifted(qp, rep.spectral_abscissa + 1e-3)) == 0
        roots = rep.rightmost_roots  # true roots, on the right side of the axis if unstable
        assert np.all(np.abs(qp(roots)) < 1e-8 * qp.terms_magnitude(roots))
        assert (roots.real.max() > 0) == (rep.rhp_roots > 0)


@pytest.mark.parametrize("tau", [0.0, 0.05, 0.1, 0.3])
def test_analyze_counts_agree_with_the_plain_count(tau):
    # a stable report counts on the shifted quasi-polynomial, an unstable one on the plain
    # one; both must give what rhp_count gives, and the verdict must agree with the roots
    rng = np.random.default_rng(int(tau * 100))
    car = QuarterCar()
    seen = set()
    for _ in range(40):
        qp = closed_loop(car, tau, rng.uniform(-3000, 8000), rng.uniform(-2500, 500),
                         rng.uniform(-6000, 2000), rng.uniform(-40000, 5000))
        rep = analyze(qp)
        assert rep.rhp_roots == rhp_count(qp)
        assert rep.stable == (rep.rhp_roots == 0)
        if rep.abscissa_certified:
            assert (rep.spectral_abscissa < 0) == rep.stable
        seen.add(rep.stable)
    assert seen == {True, False}


def test_value_and_slope_from_one_table_of_powers():
    # Newton's evaluation: the value is the quasi-polynomial's, the slope its derivative
    # (central differences along the real and the imaginary direction agree with it)
    qp = closed_loop(CAR, 0.1, 5767.1, -1394.8, -2211.8, -20572.5)
    s = np.array([0.3 + 2.0j, -1.5 + 11.0j, 4.0 - 0.5j, -20.0 + 60.0j])
    value, slope = qp.with_derivative(s)
    assert np.allclose(value, qp(s), rtol=1e-12, atol=0)
    for direction in (1.0, 1.0j):
        h = 1e-6 * direction
        numeric = (qp(s + h) - qp(s - h)) / (2 * h)
        assert np.allclose(slope, numeric, rtol=1e-6, atol=0)
