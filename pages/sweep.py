"""/sweep: how the WGC design behaves as the delay changes (a background job)."""

from __future__ import annotations

import dash
from dash import Input, Output, State, dcc, html

from wgc import ParameterError, QuarterCar
from wgc.centers import CENTER_RULES
from wgc.errors import shown
from wgc.limits import MAX_SWEEP_STEPS
from wgc.road import ROAD_CLASSES
from wgc.sweep import sweep

from ._background import MANAGER
from ._sweep_figures import sweep_figure

dash.register_page(__name__, path="/sweep", name="Delay sweep", order=2)

PREFIX = "sweep-"
IDS = {k: PREFIX + k for k in ("tau-min", "tau-max", "steps", "center", "road", "speed", "design-tau",
                               "run", "cancel", "progress", "status", "graph", "interval", "model")}


MODEL_KEYS = ("m1", "m2", "k1", "k2", "c1")


def _field(label, ident, value, **kw):
    return html.Label([html.Span(label), dcc.Input(id=ident, value=value, debounce=True, **kw)],
                      className="field")


def _design_tau(text) -> float:
    """The design page's tau from the link; its default when absent or not a number (the
    sweep then says what is wrong when run)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        return 0.1
    return value if value == value else 0.1


def layout(**query):
    """The model comes from the design page's link (``?m1=..&tau=..``); defaults otherwise."""
    model = {k: query.get(k) for k in MODEL_KEYS if query.get(k) not in (None, "")}
    return html.Div([
        html.H2("How much delay can it take?"),
        dcc.Markdown("For every tau the two WGC stages are designed anew; the gains designed at "
                     "the design tau are also checked at every other tau: the dotted lines mark "
                     "the interval in which those same gains stay stable (found exactly from "
                     "the crossing condition |L(jw)| = 1 and its phase)."),
        dcc.Store(id=IDS["model"], data=model),
        html.Div([
            _field("tau min (s)", IDS["tau-min"], 0.0, type="number", min=0, step=0.01),
            _field("tau max (s)", IDS["tau-max"], 0.3, type="number", min=0, step=0.01),
            _field("steps", IDS["steps"], 31, type="number", min=1, max=MAX_SWEEP_STEPS, step=1),
            _field("design tau (s)", IDS["design-tau"], _design_tau(query.get("tau")),
                   type="number", min=0, step=0.01),
            html.Label([html.Span("centre"), dcc.Dropdown(
                id=IDS["center"], options=[{"label": v, "value": k} for k, v in CENTER_RULES.items()],
                value="eq12", clearable=False)], className="field"),
            html.Label([html.Span("road class"), dcc.Dropdown(
                id=IDS["road"], options=list(ROAD_CLASSES), value="C", clearable=False)],
                className="field"),
            _field("speed (m/s)", IDS["speed"], 30.0, type="number", min=1, step=1),
        ], className="inputs"),
        html.Div([html.Button("Run sweep", id=IDS["run"], n_clicks=0),
                  html.Button("Cancel", id=IDS["cancel"], n_clicks=0, disabled=True)]),
        html.Progress(id=IDS["progress"], value="0", max="1", style={"width": "100%"}),
        html.Div(id=IDS["status"], role="status"),
        html.Div(id=IDS["interval"]),
        dcc.Graph(id=IDS["graph"], figure={"data": [], "layout": {"height": 200}}),
    ])


def run_sweep(set_progress, model, tau_min, tau_max, steps, design_tau, center, road, speed):
    """Inputs to outputs; bad input is a message, never an exception."""
    try:
        car = QuarterCar(**_model(model))  # the car names the field of a bad value
        for name, value in (("tau_min", tau_min), ("tau_max", tau_max), ("steps", steps),
                            ("design_tau", design_tau), ("speed_mps", speed)):
            if value is None:
                raise ValueError(f"{name}: must be a number")
        result = sweep(car, tau_min=tau_min, tau_max=tau_max, steps=steps, center=center,
                       road_class=road, speed_mps=speed, design_tau=design_tau,
                       progress=lambda done, total: set_progress((str(done), str(total))))
    except ValueError as e:
        return f"Cannot sweep: {e}", "", dash.no_update
    gaps = sum(p.reason is not None for p in result.points)
    status = f"{len(result.points)} delays, {gaps} without a stabilising design."
    if result.interval is not None:
        low, high = result.interval
        interval = (f"The gains designed at tau = {result.design_tau:g} s stay stable for "
                    f"tau in ({low:.4f}, {high if high != float('inf') else 'inf'}) s.")
    else:
        interval = f"The gains designed at tau = {result.design_tau:g} s: {result.interval_reason}"
    return status, interval, sweep_figure(result)


def _model(model) -> dict:
    """The model store (the design page's link) as QuarterCar keywords; the car checks
    the values. Unknown keys or a store that is no mapping are a message, not a crash."""
    if model is None:
        return {}
    if not isinstance(model, dict) or not set(model) <= set(MODEL_KEYS):
        raise ParameterError("model", f"must hold only {', '.join(MODEL_KEYS)}, got {shown(model)}")
    return dict(model)


def _job(set_progress, _clicks, *state):
    return run_sweep(set_progress, *state)


dash.callback(
    Output(IDS["status"], "children"),
    Output(IDS["interval"], "children"),
    Output(IDS["graph"], "figure"),
    Input(IDS["run"], "n_clicks"),
    State(IDS["model"], "data"),
    State(IDS["tau-min"], "value"),
    State(IDS["tau-max"], "value"),
    State(IDS["steps"], "value"),
    State(IDS["design-tau"], "value"),
    State(IDS["center"], "value"),
    State(IDS["road"], "value"),
    State(IDS["speed"], "value"),
    background=True,
    manager=MANAGER,
    interval=250,
    running=[(Output(IDS["run"], "disabled"), True, False),
             (Output(IDS["cancel"], "disabled"), False, True)],
    cancel=[Input(IDS["cancel"], "n_clicks")],
    progress=[Output(IDS["progress"], "value"), Output(IDS["progress"], "max")],
    prevent_initial_call=True,
)(_job)
