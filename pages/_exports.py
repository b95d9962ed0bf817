"""The downloads of the design page, built from a ``_compute.Result``."""

from __future__ import annotations

import csv
import io
import json

import numpy as np

from ._compute import RMS_OUTPUTS
from ._state import STAGE_GAINS

__all__ = ["design_json", "boundary_csv", "simulation_csv"]


def _report(report) -> dict | None:
    if report is None:
        return None
    return {"stable": bool(report.stable), "rhp_roots": int(report.rhp_roots),
            "spectral_abscissa": float(report.spectral_abscissa)}


def _stage(view, stage_name: str) -> dict | None:
    if view is None:
        return None
    g1, g2 = STAGE_GAINS[stage_name]
    stage = view.stage
    return {
        "omega_max_rad_s": float(stage.omega_max),
        "omega_max_auto": bool(stage.omega_max_auto),
        "boundary_points": int(len(stage.omega)),
        "real_root_value": float(stage.real_root_value),
        "center_rule": stage.center,
        "centers": {rule: ({g1: float(g[0]), g2: float(g[1]),
                            "verdict": _report(view.centre_verdicts.get(rule))}
                           if g is not None else None)
                    for rule, g in stage.centers.items()},
        "selected": {g1: float(view.selected[0]), g2: float(view.selected[1]),
                     "source": view.source, "verdict": _report(view.verdict)},
    }


def design_json(result) -> str:
    """Inputs, gains (with where they came from), centres and verdicts of one design."""
    inputs = result.inputs
    sim = result.simulation
    data = {
        "inputs": {**inputs.car.as_dict(), "tau_s": inputs.tau, "pd_step_rad_s": inputs.pd_step,
                   "pd_omega_max_rad_s": inputs.pd_omega_max, "pi_step_rad_s": inputs.pi_step,
                   "pi_omega_max_rad_s": inputs.pi_omega_max, "center": inputs.center,
                   "road_class": inputs.road, "speed_mps": inputs.speed_mps},
        "gains": (dict(zip(("kf", "kd", "kp", "ki"), map(float, result.gains)))
                  if result.gains is not None else None),
        "pd": _stage(result.pd, "pd"),
        "pi": _stage(result.pi, "pi"),
        "pi_error": result.pi_error,
        "inner_loop": _report(result.pd.verdict),
        "full_loop": _report(result.loop),
        "rms": ({side: ({k: float(v) for k, v in values.items()} if values else None)
                 for side, values in sim.rms.items()} if sim is not None else None),
        "improvement_pct": ({k: (None if v is None else float(v))
                             for k, v in sim.improvement_pct.items()}
                            if sim is not None and sim.improvement_pct else None),
    }
    return json.dumps(data, indent=2)


def boundary_csv(result) -> str:
    """The boundary points of both planes, one row per omega."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["stage", "omega_rad_s", "kf", "kd", "kp", "ki"])
    for name, view in (("pd", result.pd), ("pi", result.pi)):
        if view is None:
            continue
        stage = view.stage
        for omega, g1, g2 in zip(np.asarray(stage.omega), np.asarray(stage.g1), np.asarray(stage.g2)):
            cells = [repr(float(g1)), repr(float(g2))]
            writer.writerow([name, repr(float(omega))] + (cells + ["", ""] if name == "pd" else ["", ""] + cells))
    return out.getvalue()


def simulation_csv(result) -> str:
    """The simulation at full resolution: time, road, every output passive and active."""
    sim = result.simulation
    if sim is None:
        return "no simulation\n"
    from ._compute import road_height

    columns = {"t_s": np.asarray(sim.t_s), "road_m": np.asarray(road_height(sim))}
    n = columns["t_s"].size
    for side in ("passive", "active"):
        outputs = getattr(sim, side) or {}  # no active side for an unstable loop
        for name in RMS_OUTPUTS:
            if name in outputs:
                values = np.full(n, np.nan)
                data = np.asarray(outputs[name])
                values[:data.size] = data
                columns[f"{side}_{name}"] = values
    out = io.StringIO()
    out.write(",".join(columns) + "\n")
    np.savetxt(out, np.column_stack(list(columns.values())), delimiter=",", fmt="%.9g")
    return out.getvalue()
