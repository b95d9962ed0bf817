"""The benchmark behind ``python -m wgc bench``: medians of the functions the app calls.

Timings are medians over ``repeat`` runs after one warm-up, with every cache cleared
before each run, so each run does the full work.
"""

from __future__ import annotations

import statistics
import time

from . import _bench_simulation

__all__ = ["median_ms", "run", "clear_caches"]


def median_ms(fn, repeat: int = 20, setup=None) -> float:
    """Median wall time of ``fn()`` in ms (``setup()`` runs untimed before each call)."""
    if setup:
        setup()
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        if setup:
            setup()
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return round(1e3 * statistics.median(times), 3)


def clear_caches() -> None:
    """Empty every memo of the core (stages, maps, verdicts, passive responses), so that a
    timed run does all of its work."""
    from . import design as design_module, loop, simulate, stability

    for f in (design_module.design_pd, design_module.design_pi, design_module._map_cached,
              loop._pd_plane, loop._pi_plane, stability._analyze_cached, stability._roots_cached,
              simulate._passive_response, simulate._passive_psd, simulate._road_terms,
              simulate._open_loop_blocks, simulate._plant_and_filter, simulate._hann):
        f.cache_clear()


def run(repeat: int = 20) -> dict:
    from .car import QuarterCar
    from .design import design, plane_window
    from .loop import pd_plane
    from .stability import stability_map

    car = QuarterCar()
    out = {"repeat": repeat}
    out["design_ms"] = median_ms(lambda: design(car), repeat, clear_caches)
    d = design(car)
    plane = pd_plane(car, 0.1)
    window = plane_window(d.pd)
    out["stability_map_150_ms"] = median_ms(lambda: stability_map(plane, *window, (150, 150)), repeat)
    out.update(_bench_simulation.run(repeat))
    out.update(_app_stages(repeat))
    return out


def _app_stages(repeat: int) -> dict:
    """The design page's update path (``pages._bench``), when the app is importable: the one
    place where the benchmark reaches past the library, so that it times exactly what the
    callback runs. Without dash (a bare library install) these figures are absent."""
    try:
        from pages import _bench as app_bench
    except ImportError as e:
        return {"app_stages": f"not measured: {e}"}
    return app_bench.run(repeat)
