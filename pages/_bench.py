"""The app's part of ``python -m wgc bench``: the design page's update path, timed through
the very function its callback calls (``_compute.full_update``) plus the JSON serialisation
Dash applies to the response, and the python-control route for the same work."""

from __future__ import annotations

import statistics
import time

import numpy as np
from dash._utils import to_json
from scipy import ndimage

import wgc.bench
import wgc.design
from wgc.baseline import pade_simulate, pade_stability_map
from wgc.simulate import ALL_OUTPUTS, Gains, rms

from . import _compute
from ._state import DEFAULT_STATE

__all__ = ["run"]


def _clear_all() -> None:
    _compute.clear_caches()
    wgc.bench.clear_caches()


def _median_ms(times) -> float:
    return round(1e3 * statistics.median(times), 3)


def _full(state, drawn=None) -> bytes:
    return to_json(_compute.full_update(state, drawn))


def _click_points(result, count: int) -> list[tuple[float, float]]:
    """Distinct stable cells of the PD plane, away from its boundary (what a user clicks)."""
    m = result.pd.map
    depth = ndimage.distance_transform_cdt(~m.boundary_cells, metric="taxicab")
    i, j = np.nonzero(m.stable & (depth >= 3))
    pick = np.linspace(0, i.size - 1, count).astype(int)
    return [(float(m.g1[j[k]]), float(m.g2[i[k]])) for k in pick]


def run(repeat: int = 20) -> dict:
    state = dict(DEFAULT_STATE)
    _clear_all()
    _full(state)  # warm-up: imports, first allocations
    full, full_cpu, payload = [], [], 0
    for _ in range(repeat):
        _clear_all()
        t0, c0 = time.perf_counter(), time.thread_time()
        payload = len(_full(state))
        full.append(time.perf_counter() - t0)
        full_cpu.append(time.thread_time() - c0)

    # a click on the PD plane: stage 1 and its map are cached, everything after them is new
    _clear_all()
    first = _compute.full_update(state)
    result, _ = _compute.compute(state)
    clicks, clicks_cpu = [], []
    for kf, kd in _click_points(result, repeat + 1)[1:]:
        clicked = {**state, "pd": {"kf": kf, "kd": kd, "source": "clicked"}, "pi": None}
        t0, c0 = time.perf_counter(), time.thread_time()
        _full(clicked, first["drawn"])
        clicks.append(time.perf_counter() - t0)
        clicks_cpu.append(time.thread_time() - c0)

    # the stages of one full recompute from cold caches, in the order the callback runs them
    key = _compute._design_key(_compute.parse(state)[0])
    stages = {"stages_1_and_2_ms": [], "app_simulation_ms": [], "verdicts_figures_json_ms": []}
    for _ in range(repeat):
        _clear_all()
        t0 = time.perf_counter()
        pd = _compute._stage1(key)        # both loci, all centres, both exact maps
        pi = _compute._stage2(key, pd.gains)
        t1 = time.perf_counter()
        _compute._simulation(key[0], 0.1, (*pd.gains, *pi.gains), "C", 30.0)  # road too
        t2 = time.perf_counter()
        _full(state)                      # every verdict, figures, panels, JSON
        t3 = time.perf_counter()
        for name, dt in zip(stages, (t1 - t0, t2 - t1, t3 - t2)):
            stages[name].append(dt)

    # the python-control route: Pade(6) + numpy.roots per cell for both maps, Pade(6) +
    # feedback + forced_response for the active simulation (the loci are closed-form and
    # the same either way)
    _clear_all()
    result, _ = _compute.compute(state)
    t0 = time.perf_counter()
    pade_maps = [pade_stability_map(view.stage.plane, view.map.g1, view.map.g2)
                 for view in (result.pd, result.pi)]
    t1 = time.perf_counter()
    pade = pade_simulate(result.inputs.car, Gains(*result.gains), result.simulation.road, tau=0.1)
    t2 = time.perf_counter()
    baseline_ms = 1e3 * (t2 - t0) + _median_ms(full)

    out = {
        "full_recompute_ms": _median_ms(full),
        "click_recompute_ms": _median_ms(clicks),
        # CPU time of the serving thread: what the work costs when the cores are shared
        "full_recompute_cpu_ms": _median_ms(full_cpu),
        "click_recompute_cpu_ms": _median_ms(clicks_cpu),
        "payload_bytes": payload,
        "click_payload_bytes": len(_full({**state, "pd": {"kf": 2000.0, "kd": -800.0,
                                                           "source": "clicked"}},
                                         first["drawn"])),
        **{k: _median_ms(v) for k, v in stages.items()},
        "baseline_ms": round(baseline_ms, 1),
        "baseline_maps_ms": round(1e3 * (t1 - t0), 1),
        "baseline_simulation_ms": round(1e3 * (t2 - t1), 1),
    }
    out["speedup"] = round(out["baseline_ms"] / out["full_recompute_ms"], 1)
    # where the python-control route is wrong
    for name, view, stable in (("pd", result.pd, pade_maps[0]), ("pi", result.pi, pade_maps[1])):
        depth = ndimage.distance_transform_cdt(~view.map.boundary_cells, metric="taxicab")
        far = depth >= 2
        out[f"baseline_{name}_map_wrong_cells"] = int(np.sum((stable != view.map.stable) & far))
        out[f"baseline_{name}_map_wrong_pct"] = round(
            100 * float(np.mean((stable != view.map.stable)[far])), 3)
    # a longer delay, where Pade(6) is no longer good enough
    long = wgc.design.design(None, tau=0.3, all_centers=True).pd
    long_map = wgc.design.plane_map(long)
    long_pade = pade_stability_map(long.plane, long_map.g1, long_map.g2)
    far = ndimage.distance_transform_cdt(~long_map.boundary_cells, metric="taxicab") >= 2
    out["baseline_tau_0.3_pd_map_false_stable_cells"] = int(np.sum(long_pade & ~long_map.stable & far))
    out["baseline_tau_0.3_pd_map_wrong_pct"] = round(
        100 * float(np.mean((long_pade != long_map.stable)[far])), 3)
    exact = result.simulation.active
    out["baseline_rms_error_pct"] = {
        k: round(100 * (rms(pade[k]) / rms(exact[k]) - 1), 3) for k in ALL_OUTPUTS}
    return out
