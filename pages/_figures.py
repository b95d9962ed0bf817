"""Figure builders: each takes results (the core's, or display-ready arrays from
``_compute``) and returns a ``go.Figure``. They compute nothing.

Colours and line styles survive colour-blind viewing (Okabe-Ito palette, and passive vs.
active differ by dash and width as well as by hue)."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ._state import CENTER_RULES

__all__ = ["PASSIVE", "ACTIVE", "plane_figure", "empty_plane", "time_figure", "psd_figure",
           "empty_figure", "TIME_ROWS"]

PASSIVE = dict(color="#5f5f5f", dash="dash", width=1.6)
ACTIVE = dict(color="#0072b2", dash="solid", width=2.0)
ROAD = dict(color="#000000", width=1.2)
STABLE_FILL = "#cde3f4"
BOUNDARY = dict(color="#000000", width=2.5)
BRANCHES = dict(color="#d55e00", width=1.5, dash="dot")
CLOSING = dict(color="#000000", width=2.5, dash="dash")
REAL_ROOT = dict(color="#7f7f7f", width=1, dash="dot")
#: marker per centre rule: (symbol, colour, short label)
CENTRE_STYLE = {
    "eq12": ("star", "#e69f00", "WGC eq. 12"),
    "printed": ("diamond", "#cc79a7", "as printed"),
    "centroid": ("square", "#009e73", "area centroid"),
    "stable-centroid": ("triangle-up", "#56b4e9", "stable-set centroid"),
}
SOURCE_LABEL = {"wgc": "centre", "clicked": "clicked", "typed": "typed"}
FONT = dict(size=15, family="system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif")
#: (series key, axis title) of the time-response rows; the keys are _compute.display_series's
TIME_ROWS = (
    ("road", "road h [mm]"),
    ("body_displacement", "body z1 [mm]"),
    ("body_acceleration", "body z1'' [m/s²]"),
    ("suspension_deflection", "z1 - z2 [mm]"),
)


#: a small template of our own: plotly_white alone would add 7 kB to every figure
_AXIS = dict(gridcolor="#e5e5e5", linecolor="#444444", showline=True, ticks="outside",
             zerolinecolor="#bdbdbd", automargin=True)
TEMPLATE = go.layout.Template(layout=dict(
    paper_bgcolor="#ffffff", plot_bgcolor="#ffffff", xaxis=_AXIS, yaxis=_AXIS,
    hoverlabel=dict(font=dict(size=14))))


def _f32(values) -> np.ndarray:
    """Drawn coordinates as float32: half the payload, far below a pixel's resolution."""
    return np.asarray(values, dtype=np.float32)


def _base_layout(fig: go.Figure, **kwargs) -> go.Figure:
    defaults = dict(font=FONT, template=TEMPLATE, margin=dict(l=70, r=20, t=50, b=55),
                    legend=dict(font=dict(size=13)))
    fig.update_layout(**{**defaults, **kwargs})
    return fig


def _cell_range(values) -> list[float]:
    values = np.asarray(values, dtype=float)
    half = (values[1] - values[0]) / 2 if values.size > 1 else 0.5
    return [float(values[0] - half), float(values[-1] + half)]


def plane_figure(view, *, title: str) -> go.Figure:
    """A gain plane: the exact stable set (heatmap of right-half-plane root counts, which
    also makes every point of the plane clickable), the boundary locus up to omega_max,
    the closing segment on the real-root line, the higher-frequency branches, the centres
    (open symbols when not stabilising) and the selected point.

    ``view`` is a ``_compute.StageView``."""
    stage, smap = view.stage, view.map
    x_name, y_name = stage.names
    fig = go.Figure()
    fig.add_trace(go.Heatmap(
        x=np.asarray(smap.g1), y=np.asarray(smap.g2),
        z=np.minimum(np.asarray(smap.rhp), 255).astype(np.uint8),
        zmin=0, zmax=4, showscale=False, name="stability map",
        colorscale=[[0.0, STABLE_FILL], [0.2, STABLE_FILL], [0.2, "#ffffff"], [1.0, "#d9d9d9"]],
        hovertemplate=(f"{x_name} = %{{x:.5g}}<br>{y_name} = %{{y:.5g}}<br>"
                       "roots in the right half-plane: %{z}<extra>click to select</extra>")))
    # the heatmap has no legend entry of its own
    fig.add_trace(go.Scatter(x=[None], y=[None], mode="markers", name="stable set",
                             marker=dict(symbol="square", size=14, color=STABLE_FILL,
                                         line=dict(color="#7f7f7f", width=1))))
    branch_g1, branch_g2, branch_omega = smap.branches
    fig.add_trace(go.Scatter(
        x=_f32(branch_g1), y=_f32(branch_g2), customdata=_f32(branch_omega),
        mode="lines", line=BRANCHES, name="other locus branches", connectgaps=False,
        hovertemplate=(f"omega = %{{customdata:.4g}} rad/s<br>{x_name} = %{{x:.5g}}<br>"
                       f"{y_name} = %{{y:.5g}}<extra>locus branch</extra>")))
    closing = np.asarray(stage.closing, dtype=float)
    line_is_vertical = stage.names[0] == "kf"
    if line_is_vertical:
        fig.add_vline(x=stage.real_root_value, line=REAL_ROOT)
    else:
        fig.add_hline(y=stage.real_root_value, line=REAL_ROOT)
    fig.add_trace(go.Scatter(
        x=closing[:, 0], y=closing[:, 1], mode="lines", line=CLOSING,
        name=f"real-root line {x_name if line_is_vertical else y_name} = {stage.real_root_value:.5g}",
        hovertemplate=f"{x_name} = %{{x:.5g}}<br>{y_name} = %{{y:.5g}}<extra>real-root line</extra>"))
    fig.add_trace(go.Scatter(
        x=_f32(stage.g1), y=_f32(stage.g2), customdata=_f32(stage.omega),
        mode="lines", line=BOUNDARY, name=f"boundary, ω ≤ {stage.omega_max:.4g}",
        hovertemplate=(f"omega = %{{customdata:.4g}} rad/s<br>{x_name} = %{{x:.5g}}<br>"
                       f"{y_name} = %{{y:.5g}}<extra>boundary</extra>")))
    warnings = []
    for rule, gains in stage.centers.items():
        if gains is None or rule not in view.centre_verdicts:
            continue
        symbol, colour, label = CENTRE_STYLE.get(rule, ("circle", "#000000", rule))
        stable = bool(view.centre_verdicts[rule].stable)
        chosen = rule == stage.center
        name = label + (" (chosen)" if chosen else "") + ("" if stable else ": NOT stable")
        if chosen and not stable:
            warnings.append(f"The {label} centre is not stabilising")
        fig.add_trace(go.Scatter(
            x=[gains[0]], y=[gains[1]], mode="markers", name=name,
            marker=dict(symbol=symbol if stable else symbol + "-open", color=colour,
                        size=20 if chosen else 14, line=dict(color="#000000", width=1.5)),
            hovertemplate=(f"{name}<br>{x_name} = %{{x:.6g}}<br>{y_name} = %{{y:.6g}}"
                           "<extra></extra>")))
    sx, sy = view.selected
    selected_ok = bool(view.verdict.stable)
    fig.add_trace(go.Scatter(
        x=[sx], y=[sy], mode="markers",
        name=f"selected ({SOURCE_LABEL.get(view.source, view.source)})"
             + ("" if selected_ok else ": NOT stable"),
        marker=dict(symbol="x-thin", size=22, color="#000000",
                    line=dict(color="#000000" if selected_ok else "#a00000", width=3.5)),
        hovertemplate=f"selected<br>{x_name} = %{{x:.6g}}<br>{y_name} = %{{y:.6g}}<extra></extra>"))
    if warnings:
        fig.add_annotation(text="; ".join(warnings) + ".", xref="paper", yref="paper", x=0.5,
                           y=1.0, yanchor="bottom", showarrow=False,
                           font=dict(size=14, color="#a00000"), bgcolor="#fff3f3")
    x_range, y_range = _cell_range(smap.g1), _cell_range(smap.g2)
    _base_layout(fig, title=dict(text=title, x=0.01, y=0.985, font=dict(size=16)),
                 clickmode="event", hovermode="closest",
                 uirevision=f"{stage.names}{x_range}{y_range}",
                 legend=dict(orientation="h", y=-0.14, x=0, yanchor="top", font=dict(size=12),
                             entrywidth=0.5, entrywidthmode="fraction"),
                 margin=dict(l=75, r=15, t=40, b=10))
    fig.update_xaxes(title_text=x_name, range=x_range, showgrid=False, zeroline=False)
    fig.update_yaxes(title_text=y_name, range=y_range, showgrid=False, zeroline=False)
    return fig


def empty_plane(message: str | None) -> go.Figure:
    """The PI plane when no PI region exists for the selected PD gains."""
    return empty_figure("No PI region for these PD gains" + (f":<br>{message}" if message else "")
                        + "<br>Click inside the shaded set of the PD plane.")


def empty_figure(message: str) -> go.Figure:
    fig = go.Figure()
    fig.add_annotation(text=message, xref="paper", yref="paper", x=0.5, y=0.5, showarrow=False,
                       font=dict(size=16, color="#a00000"))
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    return _base_layout(fig)


def time_figure(display: dict, *, show_active: bool) -> go.Figure:
    """Road input and the time responses, passive (grey, dashed) vs. active (blue, solid).

    ``display`` is ``_compute.display_series(...)``: evenly spaced samples (``t0``, ``dt``)
    in the units of :data:`TIME_ROWS`."""
    fig = make_subplots(rows=len(TIME_ROWS), cols=1, shared_xaxes=True, vertical_spacing=0.04)
    spacing = dict(x0=display["t0"], dx=display["dt"])
    series = display["series"]
    for row, (key, axis_title) in enumerate(TIME_ROWS, start=1):
        if key == "road":
            fig.add_trace(go.Scatter(y=series["road"], mode="lines", line=ROAD, name="road",
                                     **spacing), row=row, col=1)
        else:
            fig.add_trace(go.Scatter(y=series[f"passive.{key}"], mode="lines", line=PASSIVE,
                                     name="passive", legendgroup="passive",
                                     showlegend=row == 2, **spacing), row=row, col=1)
            if show_active:
                fig.add_trace(go.Scatter(y=series[f"active.{key}"], mode="lines", line=ACTIVE,
                                         name="active (PI-PD)", legendgroup="active",
                                         showlegend=row == 2, **spacing), row=row, col=1)
        fig.update_yaxes(title_text=axis_title, row=row, col=1, title_font=dict(size=13))
    fig.update_xaxes(title_text="time t [s]", row=len(TIME_ROWS), col=1)
    if not show_active:
        fig.add_annotation(text="active response not drawn: the selected gains are not stabilising",
                           xref="paper", yref="paper", x=0.5, y=1.0, yanchor="bottom",
                           showarrow=False, font=dict(size=14, color="#a00000"))
    return _base_layout(fig, height=620, hovermode="x unified",
                        legend=dict(orientation="h", y=1.06, x=0),
                        margin=dict(l=80, r=20, t=40, b=50))


def psd_figure(curves: dict) -> go.Figure:
    """PSD of body acceleration on log axes; ``curves`` maps "passive"/"active" to
    ``(f_hz, pxx)`` (``_compute.psd_curves``)."""
    fig = go.Figure()
    styles = {"passive": (PASSIVE, "passive"), "active": (ACTIVE, "active (PI-PD)")}
    for side, (f_hz, pxx) in curves.items():
        line, name = styles[side]
        fig.add_trace(go.Scatter(x=f_hz, y=pxx, mode="lines", line=line, name=name,
                                 hovertemplate="f = %{x:.3g} Hz<br>PSD = %{y:.3g}<extra></extra>"))
    fig.update_xaxes(type="log", title_text="frequency f [Hz]")
    fig.update_yaxes(type="log", title_text="PSD of z1'' [(m/s²)²/Hz]", exponentformat="power")
    return _base_layout(fig, title=dict(text="Body acceleration PSD", x=0.01), height=420,
                        legend=dict(orientation="h", y=-0.25, x=0))
