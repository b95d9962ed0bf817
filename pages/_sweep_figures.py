"""Figures of the delay sweep: take a SweepResult, compute nothing."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from wgc.car import OUTPUTS

_GAINS = ("kf", "kd", "kp", "ki")
_DASHES = ("solid", "dash", "dot", "dashdot")
_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7")


def _gain_arrays(result):
    out = {g: np.full(len(result.points), np.nan) for g in _GAINS}
    for i, p in enumerate(result.points):
        if p.pd is not None:
            out["kf"][i], out["kd"][i] = p.pd
        if p.pi is not None:
            out["kp"][i], out["ki"][i] = p.pi
    return out


def _marks(fig, result, rows):
    for row in rows:
        fig.add_vline(x=result.design_tau, line_dash="dash", line_color="#444", row=row, col=1)
        if result.interval is not None:
            for end in result.interval:
                if np.isfinite(end):
                    fig.add_vline(x=end, line_dash="dot", line_color="#0072B2", row=row, col=1)


def sweep_figure(result) -> go.Figure:
    """Three panels: WGC gains, spectral abscissa, RMS improvement, all against tau."""
    taus = np.asarray(result.taus, dtype=float)
    gains = _gain_arrays(result)
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.07,
                        subplot_titles=("WGC gains (gaps: no closed region or not stabilising)",
                                        "spectral abscissa of the designed loop (1/s)",
                                        "RMS improvement vs. passive (%)"))
    for k, g in enumerate(_GAINS):
        fig.add_trace(go.Scatter(x=taus, y=gains[g], name=g, mode="lines+markers",
                                 line={"dash": _DASHES[k], "color": _COLOURS[k]}), row=1, col=1)
    hover = [p.reason or "" for p in result.points]
    fig.add_trace(go.Scatter(x=taus, y=result.spectral_abscissa, name="spectral abscissa",
                             mode="lines+markers", text=hover, line={"color": "#000"},
                             hovertemplate="tau %{x:.3f} s<br>%{y:.3f} 1/s<br>%{text}"),
                  row=2, col=1)
    gap = np.array([p.reason is not None for p in result.points])
    if gap.any():
        fig.add_trace(go.Scatter(x=taus[gap], y=np.zeros(gap.sum()), mode="markers",
                                 name="gap (hover: reason)", text=np.array(hover)[gap],
                                 marker={"symbol": "x", "size": 10, "color": "#D55E00"},
                                 hovertemplate="tau %{x:.3f} s<br>%{text}"), row=2, col=1)
    for k, name in enumerate(o for o in OUTPUTS):
        fig.add_trace(go.Scatter(x=taus, y=result.improvement(name), name=name.replace("_", " "),
                                 mode="lines+markers",
                                 line={"dash": _DASHES[k], "color": _COLOURS[k]}), row=3, col=1)
    _marks(fig, result, (1, 2, 3))
    fig.update_xaxes(title_text="tau (s)", row=3, col=1)
    fig.update_layout(height=900, margin={"l": 70, "r": 20, "t": 40, "b": 50},
                      legend={"orientation": "h", "y": -0.08})
    return fig
