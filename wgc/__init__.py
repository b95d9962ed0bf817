"""wgc: PI-PD design by the weighted geometric centre method for a time-delayed quarter car.

A pure numerical library (numpy, scipy, python-control). The dashboard and the CLI
(``python -m wgc``) are thin shells over it.
"""

from .car import OUTPUTS, QuarterCar
from .errors import ParameterError, RegionError
from .loop import (DEFAULT_FILTER, GainPlane, QuasiPolynomial, closed_loop, inner_loop,
                   pd_num_den, pd_plane, pi_num_den, pi_plane)

__all__ = [
    "OUTPUTS", "QuarterCar", "ParameterError", "RegionError", "DEFAULT_FILTER", "GainPlane",
    "QuasiPolynomial", "closed_loop", "inner_loop", "pd_num_den", "pd_plane", "pi_num_den",
    "pi_plane",
]
