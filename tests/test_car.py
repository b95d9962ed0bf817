import numpy as np
import pytest

from wgc import ParameterError, QuarterCar


def test_defaults_reproduce_eq3():
    # eq. 3 of the paper: Gp = (-0.019908 s^2 + 1.7927e-8 s - 9.5276) /
    #   (s^4 + 11.9446 s^3 + 3518.955 s^2 + 5716.5781 s + 142914.4519)
    num, den = QuarterCar().plant_num_den()
    np.testing.assert_allclose(num[[0, 2]], [-0.019908, -9.5276], rtol=1e-4)
    assert abs(num[1]) < 1e-6  # the printed 1.7927e-8 is rounding noise (NOTES)
    np.testing.assert_allclose(den, [1, 11.9446, 3518.955, 5716.5781, 142914.4519], rtol=1e-4)


@pytest.mark.parametrize("name, value", [("m1", 0), ("m1", -1), ("m2", float("nan")),
                                          ("k1", "abc"), ("k2", float("inf")), ("c1", -5)])
def test_bad_parameters_are_named(name, value):
    with pytest.raises(ParameterError, match=name):
        QuarterCar(**{name: value})
