"""Figure builders: each takes results (the core's, or display-ready arrays from
``_compute``) and returns a Plotly figure as a plain ``{"data", "layout"}`` dict. They
compute nothing.

The figures are plain specs: a ``go.Figure`` would validate every property (~80 ms per
update) and deep-copy itself again when Dash serialises it (~20 ms); the tests validate
every builder's output by building a ``go.Figure`` from it. Arrays stay numpy, so Dash
sends them as compact
base64 typed arrays (uint8 for the stability maps, float32 for curves).

Colours and line styles survive colour-blind viewing (Okabe-Ito palette); passive and
active differ in lightness, width and (in the PSD) dash as well as in hue."""

from __future__ import annotations

import base64

import numpy as np

__all__ = ["PASSIVE", "ACTIVE", "plane_figure", "thinned", "DRAWN_SPACING_CELLS", "selected_trace", "selected_patch",
           "optimum_trace", "empty_plane", "time_figure", "psd_figure", "empty_figure", "TIME_ROWS",
           "CENTRE_STYLE", "OPTIMUM_STYLE"]

PASSIVE = dict(color="#9a9a9a", width=3.0)           # light grey, wide, drawn below
PASSIVE_PSD = dict(color="#6e6e6e", width=2.2, dash="dash")
ACTIVE = dict(color="#0a4f8f", width=1.4)            # dark blue, narrow, drawn on top
ROAD = dict(color="#000000", width=1.2)
STABLE_FILL = "#cde3f4"
BOUNDARY = dict(color="#000000", width=2.5)
BRANCHES = dict(color="#d55e00", width=1.5, dash="dot")
CLOSING = dict(color="#000000", width=2.5, dash="dash")
REAL_ROOT = dict(color="#7f7f7f", width=1, dash="dot")
BAD = "#a00000"
#: marker per centre rule: (symbol, colour, short label)
CENTRE_STYLE = {
    "eq12": ("star", "#e69f00", "WGC eq. 12"),
    "printed": ("diamond", "#cc79a7", "as printed"),
    "centroid": ("square", "#009e73", "area centroid"),
    "stable-centroid": ("triangle-up", "#56b4e9", "stable-set centroid"),
}
#: marker of the optimum (wgc.optimize): (symbol, colour, legend label)
OPTIMUM_STYLE = ("hexagram", "#d55e00", "optimum")
SOURCE_LABEL = {"wgc": "centre", "clicked": "clicked", "typed": "typed", "optimum": "optimum"}
FONT = dict(size=15, family="system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif")
_AXIS = dict(gridcolor="#e5e5e5", linecolor="#444444", showline=True, ticks="outside",
             zeroline=False, automargin=True)
#: (series key, axis title) of the time-response rows; the keys are _compute.display_series's
TIME_ROWS = (
    ("road", "road h [mm]"),
    ("body_displacement", "body z1 [mm]"),
    ("body_acceleration", "body z1'' [m/s²]"),
    ("suspension_deflection", "z1 - z2 [mm]"),
)


def _figure(data: list, layout: dict) -> dict:
    base = dict(font=FONT, paper_bgcolor="#ffffff", plot_bgcolor="#ffffff",
                margin=dict(l=70, r=20, t=50, b=55), legend=dict(font=dict(size=13)),
                hoverlabel=dict(font=dict(size=14)))
    return {"data": [_typed(trace) for trace in data], "layout": {**base, **layout}}


def _typed(value):
    """numpy arrays -> Plotly typed arrays ``{"dtype", "bdata"}`` (compact, and nothing left
    for the JSON encoder to walk); only traces hold arrays."""
    if isinstance(value, np.ndarray):
        return typed_array(value)
    if isinstance(value, dict):
        return {key: _typed(item) for key, item in value.items()}
    return value


#: numpy dtype -> plotly.js typed-array code
_TYPED = {"int8": "i1", "uint8": "u1", "int16": "i2", "uint16": "u2", "int32": "i4",
          "uint32": "u4", "float32": "f4", "float64": "f8"}


def typed_array(v: np.ndarray):
    """A numpy array as Plotly's typed array ``{"dtype", "bdata"[, "shape"]}``: what
    ``_plotly_utils.utils.to_typed_array_spec`` gives (tested), without its dataframe
    checks, which cost more than the encoding. 64-bit integers shrink to the smallest type
    that holds them; other dtypes (and empty arrays) become lists."""
    if v.dtype.kind in "iu" and v.itemsize == 8 and v.size:
        lo, hi = int(v.min()), int(v.max())
        for bits in (8, 16, 32):
            kind = np.dtype(f"{v.dtype.kind}{bits // 8}")
            if np.iinfo(kind).min <= lo and hi <= np.iinfo(kind).max:
                v = v.astype(kind)
                break
    code = _TYPED.get(v.dtype.name)
    if code is None or not v.size:
        return v.tolist()
    out = {"dtype": code, "bdata": base64.b64encode(np.ascontiguousarray(v)).decode("ascii")}
    if v.ndim > 1:
        out["shape"] = str(v.shape)[1:-1]
    return out


def _f32(values) -> np.ndarray:
    """Drawn coordinates as float32: half the payload, far below a pixel's resolution."""
    return np.asarray(values, dtype=np.float32)


#: drawn locus branches keep about one sample per this many cells of arc (the map samples
#: them four times denser, to mark every cell they cross)
DRAWN_SPACING_CELLS = 1.0


def _cell_size(smap) -> tuple[float, float]:
    return (float(smap.g1[1] - smap.g1[0]), float(smap.g2[1] - smap.g2[0]))


def thinned(x, y, extra, cell, spacing: float = DRAWN_SPACING_CELLS):
    """The samples of a NaN-separated polyline ``(x, y)`` (``extra`` rides along) that lie
    at least ``spacing`` cells of arc after the previous kept one, plus the ends of every
    piece and the NaN breaks. With ``cell`` a map's cell, a chord then leaves the true
    curve by at most ``1 / (8 r)`` cells where its radius of curvature is ``r`` cells:
    nothing a screen shows, at a quarter of the points to send and draw."""
    x, y, extra = (np.asarray(a, dtype=float) for a in (x, y, extra))
    if x.size < 3:
        return x, y, extra
    finite = np.isfinite(x) & np.isfinite(y)
    step = np.hypot(np.diff(x) / cell[0], np.diff(y) / cell[1])
    arc = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(step), step, 0.0))])
    bucket = np.floor(arc / spacing)
    keep = np.ones(x.size, dtype=bool)
    keep[1:] = bucket[1:] != bucket[:-1]
    ends = np.zeros(x.size, dtype=bool)
    ends[0] = ends[-1] = True
    ends[1:] |= ~finite[:-1]
    ends[:-1] |= ~finite[1:]
    keep |= ends | ~finite
    return x[keep], y[keep], extra[keep]


def _cell_range(values) -> list[float]:
    values = np.asarray(values, dtype=float)
    half = (values[1] - values[0]) / 2 if values.size > 1 else 0.5
    return [float(values[0] - half), float(values[-1] + half)]


def _label(rule: str) -> str:
    return CENTRE_STYLE.get(rule, ("circle", "#000000", rule))[2]


def selected_trace(view) -> dict:
    """The trace of the selected point (the last trace of a plane figure)."""
    x_name, y_name = view.stage.names
    ok = bool(view.verdict.stable)
    return dict(
        type="scatter", x=[float(view.selected[0])], y=[float(view.selected[1])],
        mode="markers", name="selected" + ("" if ok else ": unstable"),
        marker=dict(symbol="x-thin", size=22, color="#000000",
                    line=dict(color="#000000" if ok else BAD, width=3.5)),
        hovertemplate=(f"selected ({SOURCE_LABEL.get(view.source, view.source)}"
                       f"{'' if ok else ', not stabilising'})<br>{x_name} = %{{x:.6g}}<br>"
                       f"{y_name} = %{{y:.6g}}<extra></extra>"))


def _shown_centres(view) -> list[str]:
    return [rule for rule, gains in view.stage.centers.items()
            if gains is not None and rule in view.centre_verdicts]


def optimum_trace(view, point: tuple[float, float]) -> dict:
    """The optimum's marker (drawn just below the selected point)."""
    x_name, y_name = view.stage.names
    symbol, colour, label = OPTIMUM_STYLE
    return dict(
        type="scatter", x=[float(point[0])], y=[float(point[1])], mode="markers", name=label,
        marker=dict(symbol=symbol, size=20, color=colour, line=dict(color="#000000", width=1.5)),
        hovertemplate=(f"optimum (least RMS body acceleration)<br>{x_name} = %{{x:.6g}}<br>"
                       f"{y_name} = %{{y:.6g}}<extra>“Use the optimum” selects it</extra>"))


def selected_patch(view, *, optimum: tuple[float, float] | None = None):
    """A ``dash.Patch`` that moves the selected point of a plane figure already drawn for
    the same stage and ``optimum`` (same traces): a few hundred bytes instead of the whole
    figure."""
    from dash import Patch

    patch = Patch()
    index = _FIXED_TRACES + len(_shown_centres(view)) + (optimum is not None)
    patch["data"][index] = selected_trace(view)
    return patch


#: traces of a plane figure before the centres: map, legend entry, branches, line, boundary
_FIXED_TRACES = 5


def plane_figure(view, *, title: str, optimum: tuple[float, float] | None = None) -> dict:
    """A gain plane: the exact stable set (heatmap of right-half-plane root counts, which
    also makes every point of the plane clickable), the boundary locus up to omega_max,
    the closing segment on the real-root line, the higher-frequency branches, the centres
    (open symbols when not stabilising), the optimum when given (this plane's pair of its
    gains) and the selected point (last trace).

    ``view`` is a ``_compute.StageView``."""
    stage, smap = view.stage, view.map
    x_name, y_name = stage.names
    hover_xy = f"{x_name} = %{{x:.5g}}<br>{y_name} = %{{y:.5g}}"
    branch_g1, branch_g2, branch_omega = thinned(*smap.branches, _cell_size(smap))
    closing = np.asarray(stage.closing, dtype=float)
    vertical = x_name == "kf"  # PD: kf = kf*; PI: ki = 0
    data = [
        dict(type="heatmap", x=np.asarray(smap.g1), y=np.asarray(smap.g2),
             z=np.minimum(np.asarray(smap.rhp), 255).astype(np.uint8), zmin=0, zmax=4,
             showscale=False, name="stability map",
             colorscale=[[0.0, STABLE_FILL], [0.2, STABLE_FILL], [0.2, "#f4f4f4"],
                         [1.0, "#d0d0d0"]],
             hovertemplate=hover_xy + "<br>roots in the right half-plane: %{z}"
                                      "<extra>click to select</extra>"),
        # the heatmap has no legend entry of its own
        dict(type="scatter", x=[None], y=[None], mode="markers", name="stable set (exact)",
             marker=dict(symbol="square", size=14, color=STABLE_FILL,
                         line=dict(color="#7f7f7f", width=1))),
        dict(type="scatter", x=_f32(branch_g1), y=_f32(branch_g2), customdata=_f32(branch_omega),
             mode="lines", line=BRANCHES, name="other locus branches", connectgaps=False,
             hovertemplate="omega = %{customdata:.4g} rad/s<br>" + hover_xy
                           + "<extra>locus branch</extra>"),
        dict(type="scatter", x=closing[:, 0], y=closing[:, 1], mode="lines", line=CLOSING,
             name=f"real-root line {x_name if vertical else y_name} = {stage.real_root_value:.5g}",
             hovertemplate=hover_xy + "<extra>real-root line</extra>"),
        dict(type="scatter", x=_f32(stage.g1), y=_f32(stage.g2), customdata=_f32(stage.omega),
             mode="lines", line=BOUNDARY, name=f"boundary, ω ≤ {stage.omega_max:.4g}",
             hovertemplate="omega = %{customdata:.4g} rad/s<br>" + hover_xy
                           + "<extra>boundary</extra>"),
    ]
    assert len(data) == _FIXED_TRACES
    warnings = []
    for rule in _shown_centres(view):
        gains = stage.centers[rule]
        symbol, colour, label = CENTRE_STYLE.get(rule, ("circle", "#000000", rule))
        stable = bool(view.centre_verdicts[rule].stable)
        chosen = rule == stage.center
        name = label + ("" if stable else ": unstable")  # the chosen one is drawn larger
        if chosen and not stable:
            warnings.append(f"The {label} centre is not stabilising")
        data.append(dict(
            type="scatter", x=[float(gains[0])], y=[float(gains[1])], mode="markers", name=name,
            marker=dict(symbol=symbol if stable else symbol + "-open", color=colour,
                        size=20 if chosen else 14, line=dict(color="#000000", width=1.5)),
            hovertemplate=f"{name}<br>{x_name} = %{{x:.6g}}<br>{y_name} = %{{y:.6g}}<extra></extra>"))
    if optimum is not None:
        data.append(optimum_trace(view, optimum))
    data.append(selected_trace(view))
    line = (dict(type="line", x0=stage.real_root_value, x1=stage.real_root_value, xref="x",
                 y0=0, y1=1, yref="paper", line=REAL_ROOT, layer="above") if vertical else
            dict(type="line", y0=stage.real_root_value, y1=stage.real_root_value, yref="y",
                 x0=0, x1=1, xref="paper", line=REAL_ROOT, layer="above"))
    annotations = [dict(text="; ".join(warnings) + ".", xref="paper", yref="paper", x=0.5, y=1.0,
                        yanchor="bottom", showarrow=False, font=dict(size=14, color=BAD),
                        bgcolor="#fff3f3")] if warnings else []
    x_range, y_range = _cell_range(smap.g1), _cell_range(smap.g2)
    return _figure(data, dict(
        title=dict(text=title, x=0.01, y=0.985, font=dict(size=16)),
        # a click picks the nearest point within hoverdistance: keep it small, so a click
        # near a curve selects the gains under the pointer, not the curve's nearest sample
        clickmode="event", hovermode="closest", hoverdistance=6, uirevision=f"{stage.names}{x_range}{y_range}",
        legend=dict(orientation="h", y=-0.14, x=0, yanchor="top", font=dict(size=11.5),
                    entrywidth=0.5, entrywidthmode="fraction"),
        margin=dict(l=75, r=15, t=40, b=10), shapes=[line], annotations=annotations,
        xaxis=dict(_AXIS, title=dict(text=x_name), range=x_range, showgrid=False),
        yaxis=dict(_AXIS, title=dict(text=y_name), range=y_range, showgrid=False)))


def empty_plane(message: str | None) -> dict:
    """The PI plane when no PI region exists for the selected PD gains."""
    return empty_figure("No PI region for these PD gains" + (f":<br>{message}" if message else "")
                        + "<br>Click inside the shaded set of the PD plane.")


def empty_figure(message: str) -> dict:
    return _figure([], dict(
        annotations=[dict(text=message, xref="paper", yref="paper", x=0.5, y=0.5,
                          showarrow=False, font=dict(size=16, color=BAD))],
        xaxis=dict(visible=False), yaxis=dict(visible=False)))


def time_figure(display: dict, *, show_active: bool) -> dict:
    """Road input and the time responses, passive (light grey, wide) vs. active (dark
    blue, narrow), in stacked rows sharing the time axis.

    ``display`` is ``_compute.display_series(...)``: evenly spaced samples (``t0``, ``dt``)
    in the units of :data:`TIME_ROWS`."""
    rows = len(TIME_ROWS)
    gap = 0.04
    height = (1 - gap * (rows - 1)) / rows
    spacing = dict(x0=display["t0"], dx=display["dt"])
    series = display["series"]
    data, layout = [], {}
    for row, (key, axis_title) in enumerate(TIME_ROWS, start=1):
        suffix = "" if row == 1 else str(row)
        axes = dict(xaxis=f"x{suffix}", yaxis=f"y{suffix}")
        if key == "road":
            data.append(dict(type="scatter", y=series["road"], mode="lines", line=ROAD,
                             name="road", **spacing, **axes))
        else:
            data.append(dict(type="scatter", y=series[f"passive.{key}"], mode="lines",
                             line=PASSIVE, name="passive", legendgroup="passive",
                             showlegend=row == 2, **spacing, **axes))
            if show_active and f"active.{key}" in series:
                data.append(dict(type="scatter", y=series[f"active.{key}"], mode="lines",
                                 line=ACTIVE, name="active (PI-PD)", legendgroup="active",
                                 showlegend=row == 2, **spacing, **axes))
        top = 1 - (row - 1) * (height + gap)
        layout[f"yaxis{suffix}"] = dict(_AXIS, domain=[max(0.0, round(top - height, 6)), min(1.0, round(top, 6))], anchor=f"x{suffix}",
                                        title=dict(text=axis_title, font=dict(size=13)))
        layout[f"xaxis{suffix}"] = dict(_AXIS, anchor=f"y{suffix}", showticklabels=row == rows,
                                        **({"matches": f"x{rows}"} if row < rows else {}),
                                        **({"title": dict(text="time t [s]")} if row == rows else {}))
    annotations = [] if show_active else [dict(
        text="active response not drawn: the selected gains are not stabilising", xref="paper",
        yref="paper", x=0.5, y=1.0, yanchor="bottom", showarrow=False,
        font=dict(size=14, color=BAD))]
    return _figure(data, dict(layout, height=620, hovermode="x unified", annotations=annotations,
                              legend=dict(orientation="h", y=1.06, x=0),
                              margin=dict(l=80, r=20, t=40, b=50)))


def psd_figure(curves: dict) -> dict:
    """PSD of body acceleration on log axes; ``curves`` maps "passive"/"active" to
    ``(f_hz, pxx)`` (``_compute.psd_curves``)."""
    styles = {"passive": (PASSIVE_PSD, "passive"), "active": (ACTIVE, "active (PI-PD)")}
    data = [dict(type="scatter", x=f_hz, y=pxx, mode="lines", line=styles[side][0],
                 name=styles[side][1], hovertemplate="f = %{x:.3g} Hz<br>PSD = %{y:.3g}<extra></extra>")
            for side, (f_hz, pxx) in curves.items()]
    return _figure(data, dict(
        title=dict(text="Body acceleration PSD", x=0.01), height=420,
        legend=dict(orientation="h", y=-0.25, x=0),
        xaxis=dict(_AXIS, type="log", title=dict(text="frequency f [Hz]")),
        yaxis=dict(_AXIS, type="log", title=dict(text="PSD of z1'' [(m/s²)²/Hz]"),
                   exponentformat="power")))
