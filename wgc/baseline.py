"""The python-control route a careful user would take without this project, and a benchmark.

The delay is replaced by ``control.pade(tau, order)``; the loop is closed with
``control.feedback`` and simulated with ``control.forced_response`` on the same road
(first-order hold between samples, as in :mod:`wgc.simulate`).  Only the delay model
differs from :func:`wgc.simulate.simulate`, so the difference of the two is the price
of the Pade approximation (see ``tests/test_simulate.py`` for what orders 3, 6 and 10
give).
"""

from __future__ import annotations

import time

import numpy as np

from .car import OUTPUTS, QuarterCar
from .errors import ParameterError
from .loop import DEFAULT_FILTER, check_tau, pd_num_den, pi_num_den
from .road import RoadProfile, road_profile
from .simulate import ALL_OUTPUTS, Gains, simulate

__all__ = ["pade_closed_loop", "pade_simulate", "passive_simulate", "bench_simulation",
           "pade_stability_map"]


def pade_closed_loop(car: QuarterCar, gains: Gains, *, tau: float = 0.1, order: int = 6,
                     n_filter: float = DEFAULT_FILTER):
    """python-control ``StateSpace`` of the loop with ``e^{-tau s}`` ~ ``pade(tau, order)``.

    Inputs ``(h, fu_external)``; outputs :data:`wgc.simulate.ALL_OUTPUTS` (the last is
    the actuator force ``fu``).
    """
    import control

    tau = check_tau(tau)
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 20:
        raise ParameterError("order", f"must be an integer between 1 and 20, got {order!r}")
    a, b, c, d = car.state_matrices()
    # the plant with fu as a fifth output, so that the force can be read off the loop
    plant = control.ss(a, b, np.vstack([c, np.zeros(4)]), np.vstack([d, [0.0, 1.0]]))
    n_pd, d_pd = pd_num_den(gains.kf, gains.kd, n_filter)
    n_pi, d_pi = pi_num_den(gains.kp, gains.ki)
    controller = control.tf(n_pd, d_pd) + control.tf(n_pi, d_pi)
    delay = control.tf(*control.pade(tau, order)) if tau > 0 else control.tf([1.0], [1.0])
    path = control.ss(controller * delay)              # u -> fu, from y = z1 - z2
    sd = OUTPUTS.index("suspension_deflection")
    n = path.nstates
    # feedback: plant outputs (5) -> plant inputs (h, fu); only y -> fu is non-zero
    b2 = np.zeros((n, 5))
    b2[:, sd] = np.asarray(path.B)[:, 0]
    c2 = np.vstack([np.zeros((1, n)), np.asarray(path.C)])
    d2 = np.zeros((2, 5))
    d2[1, sd] = np.asarray(path.D)[0, 0]
    feedback_path = control.ss(np.asarray(path.A), b2, c2, d2)
    return control.feedback(plant, feedback_path, sign=-1)   # fu = fu_external - K D y


def pade_simulate(car: QuarterCar, gains: Gains, road: RoadProfile, *, tau: float = 0.1,
                  order: int = 6, n_filter: float = DEFAULT_FILTER) -> dict[str, np.ndarray]:
    """Active outputs by ``control.forced_response`` of :func:`pade_closed_loop`."""
    import control

    closed = pade_closed_loop(car, gains, tau=tau, order=order, n_filter=n_filter)
    u = np.vstack([road.h_m, np.zeros_like(road.h_m)])
    with np.errstate(all="ignore"):
        response = control.forced_response(closed, road.t_s, u)
    y = np.asarray(response.outputs)
    return {name: y[i] for i, name in enumerate(ALL_OUTPUTS)}


def passive_simulate(car: QuarterCar, road: RoadProfile) -> dict[str, np.ndarray]:
    """Passive outputs by ``control.forced_response`` of the plant (fu = 0)."""
    import control

    u = np.vstack([road.h_m, np.zeros_like(road.h_m)])
    y = np.asarray(control.forced_response(car.state_space(), road.t_s, u).outputs)
    out = {name: y[i] for i, name in enumerate(OUTPUTS)}
    out["actuator_force"] = np.zeros_like(road.h_m)
    return out


def _median_ms(function, runs: int, warmup: int = 2) -> float:
    for _ in range(warmup):
        function()
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def bench_simulation(runs: int = 20, pade_runs: int = 20, order: int = 6) -> dict[str, float]:
    """Median wall time (ms) of one road + passive + active simulation at the defaults
    (class C, 30 m/s, 20 s at 1 kHz, tau = 0.1, the paper's WGC gains), ours and the
    python-control Pade route (``order``) on the same road.

    ``ours_ms`` includes the exact stability test; ``ours_stability_ms`` is that test alone.
    """
    from .bench import clear_caches
    from .simulate import closed_loop_is_stable

    car = QuarterCar()
    gains = Gains(kf=-1703.0, kd=-1421.0, kp=5205.0, ki=-20888.0)   # NOTES: the paper's WGC

    def cold(function):
        # verdicts, block matrices and passive responses are memoised: time each run from
        # empty memos
        def run():
            clear_caches()
            function()
        return run

    ours = _median_ms(cold(lambda: simulate(car, gains)), runs)
    stability = _median_ms(cold(lambda: closed_loop_is_stable(car, gains, 0.1)), runs)

    def pade_route():
        road = road_profile()
        passive_simulate(car, road)
        pade_simulate(car, gains, road, order=order)

    pade = _median_ms(pade_route, pade_runs, warmup=1)
    return {"ours_ms": ours, "ours_stability_ms": stability, f"pade{order}_ms": pade,
            "runs": runs, "pade_runs": pade_runs}


def pade_stability_map(plane, g1_axis, g2_axis, *, order: int = 6) -> np.ndarray:
    """Stable cells of a gain plane the python-control way: the delay replaced by
    ``control.pade(tau, order)``, the closed-loop polynomial's roots by ``numpy.roots`` at
    every grid point (a Python loop, as a user would write it). For comparison only: the
    Pade polynomial is not the loop's characteristic equation."""
    import control

    num, den = control.pade(plane.tau, order) if plane.tau > 0 else ([1.0], [1.0])
    a_den = np.polymul(plane.a, den)
    b0, b1, b2 = (np.polymul(p, num) for p in (plane.b0, plane.b1, plane.b2))
    stable = np.zeros((len(g2_axis), len(g1_axis)), dtype=bool)
    for i, y in enumerate(g2_axis):
        for j, x in enumerate(g1_axis):
            poly = np.polyadd(a_den, np.polyadd(b0, np.polyadd(x * b1, y * b2)))
            stable[i, j] = np.roots(poly).real.max() < 0
    return stable
