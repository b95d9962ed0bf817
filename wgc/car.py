"""The quarter car of the paper (Section 2.1) and its plant transfer function (eq. 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError, check_finite
from .limits import MODEL_BOUNDS

__all__ = ["QuarterCar", "OUTPUTS"]

#: outputs of :meth:`QuarterCar.state_space`, in order
OUTPUTS = ("body_displacement", "body_acceleration", "suspension_deflection", "tire_deflection")


@dataclass(frozen=True)
class QuarterCar:
    """Two-mass quarter car with the actuator force ``fu`` between the masses.

    Equations of motion (NOTES on eq. 2: the damper acts on both masses)::

        m1 z1'' + c1 (z1' - z2') + k1 (z1 - z2) + fu = 0
        m2 z2'' - c1 (z1' - z2') - k1 (z1 - z2) + k2 (z2 - h) - fu = 0

    Parameters (SI units): ``m1`` sprung mass [kg], ``m2`` unsprung mass [kg], ``k1``
    suspension spring [N/m], ``k2`` tire spring [N/m], ``c1`` suspension damper [N s/m].
    The defaults reproduce eq. 3 of the paper (its text's m1 = 338.8 and k2 = 15000 do not;
    see ``shared/paper/NOTES.md``).
    """

    m1: float = 338.0
    m2: float = 59.0
    k1: float = 15000.0
    k2: float = 190000.0
    c1: float = 600.0

    def __post_init__(self):
        for name, (low, high) in MODEL_BOUNDS.items():
            value = check_finite(name, getattr(self, name))
            if not low <= value <= high:
                raise ParameterError(name, f"must be between {low:g} and {high:g}, got {value:g}")
            object.__setattr__(self, name, value)

    # -- transfer function fu -> z1 - z2 (eq. 3) ------------------------------------------
    def plant_num_den(self) -> tuple[np.ndarray, np.ndarray]:
        """``(Np, Dp)`` of ``Gp = (z1 - z2)/fu``, highest power first, ``Dp`` monic.

        ``Gp = -((m1 + m2) s^2 + k2) / det`` with
        ``det = (m1 s^2 + c1 s + k1)(m2 s^2 + c1 s + k1 + k2) - (c1 s + k1)^2``,
        both divided by ``m1 m2``.
        """
        m1, m2, k1, k2, c1 = self.m1, self.m2, self.k1, self.k2, self.c1
        det = np.polysub(np.polymul([m1, c1, k1], [m2, c1, k1 + k2]),
                         np.polymul([c1, k1], [c1, k1]))
        num = -np.array([m1 + m2, 0.0, k2])
        scale = m1 * m2
        return num / scale, det / scale

    def plant(self):
        """The plant ``Gp(s)`` as a python-control ``TransferFunction``."""
        import control

        num, den = self.plant_num_den()
        return control.tf(num, den)

    # -- state space with road input -------------------------------------------------------
    def state_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` with state ``(z1, z2, z1', z2')``, inputs ``(h, fu)`` and the
        outputs of :data:`OUTPUTS`: ``z1``, ``z1''``, ``z1 - z2``, ``z2 - h``."""
        m1, m2, k1, k2, c1 = self.m1, self.m2, self.k1, self.k2, self.c1
        a = np.array([
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-k1 / m1, k1 / m1, -c1 / m1, c1 / m1],
            [k1 / m2, -(k1 + k2) / m2, c1 / m2, -c1 / m2],
        ])
        b = np.array([
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, -1.0 / m1],
            [k2 / m2, 1.0 / m2],
        ])
        c = np.array([
            [1.0, 0.0, 0.0, 0.0],
            a[2],
            [1.0, -1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
        ])
        d = np.array([
            [0.0, 0.0],
            [0.0, -1.0 / m1],
            [0.0, 0.0],
            [-1.0, 0.0],
        ])
        return a, b, c, d

    def state_space(self):
        """python-control ``StateSpace`` with inputs ``(h, fu)`` and outputs :data:`OUTPUTS`."""
        import control

        return control.ss(*self.state_matrices(), inputs=["h", "fu"], outputs=list(OUTPUTS),
                          states=["z1", "z2", "z1_dot", "z2_dot"])

    def as_dict(self) -> dict:
        return {"m1": self.m1, "m2": self.m2, "k1": self.k1, "k2": self.k2, "c1": self.c1}
