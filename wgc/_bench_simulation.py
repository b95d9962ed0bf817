"""Simulation stage of ``python -m wgc bench`` (picked up by :mod:`wgc.bench`)."""

from __future__ import annotations

from .baseline import bench_simulation

__all__ = ["run"]


def run(repeat: int = 20) -> dict:
    """Medians (ms): road + passive + active at the defaults, ours and the Pade(6) route."""
    out = bench_simulation(runs=max(repeat, 20), pade_runs=max(min(repeat, 20), 5))
    return {"simulation_ms": round(out["ours_ms"], 3),
            "simulation_stability_ms": round(out["ours_stability_ms"], 3),
            "simulation_pade6_python_control_ms": round(out["pade6_ms"], 3)}
