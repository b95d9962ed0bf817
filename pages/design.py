"""Design page ("/"): inputs, the PD and PI gain planes, the readout and the live panels.

Two callbacks carry the page: :func:`sync_inputs` turns an event (a navigation, preset,
typed gains, "back to WGC", "use the optimum") into new input values and a new gain
selection, and :func:`refresh` turns inputs, selection and the stored optimum into every
output through ``_compute.full_update``. A click on a plane sets the selection in the
browser (:data:`CLICK_TO_SELECTION`), and the URL that :func:`refresh` writes comes back to
nobody (:data:`URL_TO_NAVIGATION`), so a click or an edit costs one request, not three;
:func:`refresh` checks what it receives like any request. Two more run on demand: the
optimiser (a background job with progress and cancel, :func:`optimise_job`) and the
comparison of the candidates (:func:`comparison_for`). All are thin; the logic they call is
importable and tested.
"""

from __future__ import annotations

import os

import dash
from dash import Input, Output, State, ctx, dcc, html, no_update

from . import _exports, _ids, _panels
from ._background import MANAGER
from ._compute import comparison, compute, full_update, matching_optimum, optimise
from ._state import (CENTER_RULES, DEFAULT_STATE, NUMERIC_FIELDS, ROAD_CLASSES, STAGE_GAINS,
                     check_gain, clean_selection, from_query, parse)

dash.register_page(__name__, path="/", name="Design", title="WGC dashboard: design", order=0)

STATE_FIELDS = tuple(f.name for f in NUMERIC_FIELDS) + ("center", "road")
GAIN_NAMES = ("kf", "kd", "kp", "ki")
GRAPH_CONFIG = {"displaylogo": False, "scrollZoom": False,
                "toImageButtonOptions": {"format": "png", "scale": 2}}
_FIELD_ID = {**_ids.FIELD, "center": _ids.CENTER, "road": _ids.ROAD}
#: generations of the page's optimiser (the core's default); the environment variable
#: lowers it, e.g. for the browser test
MAXITER_ENV = "WGC_OPTIMIZE_MAXITER"
DEFAULT_MAXITER = 100


# -- layout ------------------------------------------------------------------------------------
def _numeric_input(field, value):
    extra = []
    if field.name in _ids.FIELD_HINT:
        extra.append(html.Div(id=_ids.FIELD_HINT[field.name], className="hint"))
    return html.Div([
        html.Label([field.label, html.Span(f" [{field.unit}]", className="unit")],
                   title=f"{field.label}: {field.rule} {field.unit}",
                   htmlFor=_ids.FIELD[field.name]),
        dcc.Input(id=_ids.FIELD[field.name], type="text", value=value, debounce=True,
                  placeholder=field.rule,
                  inputMode="decimal", autoComplete="off", className="field-input"),
        *extra,
        html.Div(id=_ids.FIELD_ERROR[field.name], className="field-error", role="alert"),
    ], className="field")


def _section(title, children):
    return html.Fieldset([html.Legend(title), *children], className="input-section")


def _inputs_panel(state):
    fields = {f.name: _numeric_input(f, state[f.name]) for f in NUMERIC_FIELDS}
    return html.Aside([
        html.Button("Paper (eq. 3)", id=_ids.PRESET, className="button preset",
                    title="Restore the paper's parameters and default options"),
        _section("Quarter car", [fields[n] for n in ("m1", "m2", "k1", "k2", "c1")]),
        _section("Loop and frequency grid", [fields[n] for n in (
            "tau", "pd_step", "pd_omega_max", "pi_step", "pi_omega_max")]),
        _section("Centre rule", [
            dcc.RadioItems(id=_ids.CENTER, value=state["center"], className="radio",
                           options=[{"label": label, "value": rule}
                                    for rule, label in CENTER_RULES.items()]),
            html.Div(id=_ids.FIELD_ERROR["center"], className="field-error", role="alert"),
        ]),
        _section("Road (ISO 8608)", [
            html.Div([html.Label("road class", htmlFor=_ids.ROAD),
                      dcc.Dropdown(id=_ids.ROAD, value=state["road"], clearable=False,
                                   options=[{"label": f"class {c}", "value": c}
                                            for c in ROAD_CLASSES]),
                      html.Div(id=_ids.FIELD_ERROR["road"], className="field-error",
                               role="alert")], className="field"),
            fields["speed"],
        ]),
        _section("Downloads", [
            html.Button("Design (JSON)", id=_ids.DOWNLOAD_DESIGN, className="button"),
            html.Button("Boundary points (CSV)", id=_ids.DOWNLOAD_BOUNDARY, className="button"),
            html.Button("Simulation (CSV)", id=_ids.DOWNLOAD_SIMULATION, className="button"),
        ]),
    ], className="inputs-panel")


def _gains_panel():
    return html.Div([
        html.H2("Gains"),
        html.Div([html.Div([html.Label(name, htmlFor=_ids.GAIN[name]),
                            dcc.Input(id=_ids.GAIN[name], type="text", debounce=True,
                                      inputMode="decimal", autoComplete="off",
                                      className="gain-input")], className="gain-field")
                  for name in GAIN_NAMES], className="gain-fields"),
        html.Div([html.Button("Use typed gains", id=_ids.GAIN_APPLY, className="button"),
                  html.Button("Back to WGC", id=_ids.BACK_TO_WGC, className="button")],
                 className="gain-buttons"),
        html.Div(id=_ids.GAIN_ERROR, className="field-error", role="alert"),
        html.Div(id=_ids.READOUT, className="readout"),
    ], className="gains-panel")


def _optimum_panel():
    return html.Div([
        html.H2("Optimum"),
        html.Div([html.Button("Optimise", id=_ids.OPTIMISE, className="button",
                              title="Least RMS body acceleration inside the exact stable set "
                                    "(every root Re s <= -0.5, rattle space no worse than "
                                    "passive), for the car, tau and road on the left"),
                  html.Button("Cancel", id=_ids.OPTIMISE_CANCEL, className="button",
                              disabled=True),
                  html.Button("Use the optimum", id=_ids.USE_OPTIMUM, className="button",
                              disabled=True)], className="gain-buttons"),
        html.Progress(id=_ids.OPTIMISE_PROGRESS, value="0", max="1",
                      className="optimum-progress"),
        html.Div(id=_ids.OPTIMISE_STATUS, role="status"),
        html.Div(id=_ids.OPTIMUM_NOTE),
    ], className="optimum-panel")


def _candidates_panel():
    return html.Div([
        html.H2("Candidates compared"),
        html.Div([html.Button("Compare candidates", id=_ids.COMPARE, className="button"),
                  dcc.Checklist(id=_ids.COMPARE_FASTEST, value=["fastest"], inline=True,
                                options=[{"label": " include the fastest decay (a local "
                                                   "search, about a second)",
                                          "value": "fastest"}])]),
        dcc.Loading(html.Div(id=_ids.COMPARE_TABLE, className="candidates"), type="dot"),
    ])


def _graph(graph_id, height):
    return dcc.Graph(id=graph_id, config=GRAPH_CONFIG, style={"height": f"{height}px"},
                     figure={"layout": {"height": height}})


def layout(**query):
    """The page for the state in the URL's query (Dash Pages passes it as keywords)."""
    state = from_query(query)
    return html.Div([
        dcc.Location(id=_ids.URL, refresh=False),
        dcc.Store(id=_ids.NAVIGATION, data=None),
        dcc.Store(id=_ids.SELECTION, data={"pd": state["pd"], "pi": state["pi"]}),
        dcc.Store(id=_ids.SHOWN_GAINS, data={}),
        dcc.Store(id=_ids.DRAWN, data=None),
        dcc.Store(id=_ids.OPTIMUM, data=None),
        dcc.Download(id=_ids.DOWNLOAD),
        html.Div(id=_ids.BANNER, className="banner", role="alert"),
        html.Div(id=_ids.DESIGN_ERROR, className="design-error", role="alert"),
        html.Div([
            _inputs_panel(state),
            html.Div([
                html.Div([_graph(_ids.PD_GRAPH, 600), _graph(_ids.PI_GRAPH, 600)],
                         className="planes"),
                html.P("Click anywhere on a plane to select gains there. The shaded set is "
                       "where the loop is stable (right-half-plane roots counted exactly, with "
                       "the delay); a cell the boundary crosses takes its neighbour's shade, "
                       "and the readout's verdict is exact at the selected point.",
                       className="note"),
                _gains_panel(),
                _optimum_panel(),
                html.H2("Road response: passive vs. active"),
                _graph(_ids.TIME_GRAPH, 620),
                html.Div([_graph(_ids.PSD_GRAPH, 420),
                          html.Div([html.H3("RMS values"), html.Div(id=_ids.RMS_TABLE)],
                                   className="rms-panel")], className="psd-rms"),
                _candidates_panel(),
            ], className="results-panel"),
        ], className="design-grid"),
    ], className="design-page")


# -- event -> new state (pure, tested directly) -----------------------------------------------
def next_state(trigger, current: dict, *, search=None, last_query=None, typed=None, shown=None,
               optimum=None) -> tuple[dict, str]:
    """The state after ``trigger`` (a component id) and a message for the gain inputs.

    A URL that equals ``last_query`` (what :func:`refresh` last wrote) is the echo of our
    own write, not a navigation: it changes nothing, so an edit made while that write was
    in flight is not undone (the browser drops the exact echo already,
    :data:`URL_TO_NAVIGATION`). Back/forward give a different URL, which is restored."""
    if trigger == _ids.NAVIGATION:
        if search is None:  # the store as the page was drawn: no navigation yet
            return current, ""
        if last_query is not None and from_query(search or "") == from_query(last_query):
            return current, ""
        return from_query(search or ""), ""
    if trigger == _ids.PRESET:
        return dict(DEFAULT_STATE), ""
    if trigger == _ids.BACK_TO_WGC:
        return {**current, "pd": None, "pi": None}, ""
    if trigger == _ids.USE_OPTIMUM:
        return _optimum_state(current, optimum)
    if trigger == _ids.GAIN_APPLY or trigger in _ids.GAIN.values():
        return _typed_state(current, _mapping(typed), _mapping(shown))
    return current, ""


def _typed_state(current: dict, typed: dict, shown: dict) -> tuple[dict, str]:
    """Set the pairs whose typed text differs from what the inputs showed. New PD gains
    with the PI pair untouched let the PI gains follow the new PI centre."""
    def text(mapping, name):
        return str(mapping.get(name) or "").strip()

    changed = {stage: any(text(typed, n) != text(shown, n) for n in names)
               for stage, names in STAGE_GAINS.items()}
    values, bad = {}, []
    for stage, names in STAGE_GAINS.items():
        if not changed[stage]:
            continue
        for name in names:
            try:
                values[name] = check_gain(name, text(typed, name))
            except ValueError as exc:
                bad.append(str(exc))
    if bad:
        return current, "; ".join(bad)
    new = dict(current)
    for stage, (g1, g2) in STAGE_GAINS.items():
        if changed[stage]:
            new[stage] = {g1: values[g1], g2: values[g2], "source": "typed"}
    if changed["pd"] and not changed["pi"]:
        new["pi"] = None
    return new, ""


def _optimum_state(current: dict, optimum: dict | None) -> tuple[dict, str]:
    """Both gain pairs set to the stored optimum (source "optimum"), if it was computed
    for the inputs of ``current``."""
    inputs, _ = parse(current)
    shown = matching_optimum(inputs, optimum) if inputs is not None else None
    if shown is None:
        return current, "No optimum for these inputs: press “Optimise” first."
    new = dict(current)
    for stage, names in STAGE_GAINS.items():
        new[stage] = {**{name: float(shown[name]) for name in names}, "source": "optimum"}
    return new, ""


def _state_of(fields: dict, selection) -> dict:
    return {**fields, **clean_selection(selection)}


def _mapping(value) -> dict:
    """A store's value where a dict is expected; ``{}`` for anything else a request sends."""
    return value if isinstance(value, dict) else {}


# -- callbacks ---------------------------------------------------------------------------------
@dash.callback(
    output=dict(fields={name: Output(_FIELD_ID[name], "value") for name in STATE_FIELDS},
                selection=Output(_ids.SELECTION, "data"),
                gain_error=Output(_ids.GAIN_ERROR, "children")),
    inputs=dict(search=Input(_ids.NAVIGATION, "data"), preset=Input(_ids.PRESET, "n_clicks"),
                apply=Input(_ids.GAIN_APPLY, "n_clicks"),
                submits={name: Input(_ids.GAIN[name], "n_submit") for name in GAIN_NAMES},
                back=Input(_ids.BACK_TO_WGC, "n_clicks"),
                use_optimum=Input(_ids.USE_OPTIMUM, "n_clicks")),
    state=dict(fields={name: State(_FIELD_ID[name], "value") for name in STATE_FIELDS},
               selection=State(_ids.SELECTION, "data"),
               typed={name: State(_ids.GAIN[name], "value") for name in GAIN_NAMES},
               shown=State(_ids.SHOWN_GAINS, "data"),
               last_query=State(_ids.LAST_QUERY, "data"),
               optimum=State(_ids.OPTIMUM, "data")),
    prevent_initial_call=True,
)
def sync_inputs(search, preset, apply, submits, back, fields, selection, typed, shown,
                last_query=None, use_optimum=None, optimum=None):
    """Event -> input values and gain selection; nothing when the state does not change
    (which ends the loop URL -> inputs -> URL)."""
    current = _state_of(fields, selection)
    new, gain_error = next_state(ctx.triggered_id, current, search=search,
                                 last_query=last_query, typed=typed, shown=shown,
                                 optimum=optimum)
    if new == current:
        return dict(fields={name: no_update for name in STATE_FIELDS}, selection=no_update,
                    gain_error=gain_error)
    return dict(fields={name: new[name] for name in STATE_FIELDS},
                selection={"pd": new["pd"], "pi": new["pi"]}, gain_error=gain_error)


#: the URL -> a navigation, in the browser: the query :func:`refresh` has just written (it
#: is the last query too) is no navigation and costs no request
URL_TO_NAVIGATION = """
function (search, lastQuery) {
    return search === lastQuery ? window.dash_clientside.no_update : (search || "");
}
"""

dash.clientside_callback(
    URL_TO_NAVIGATION,
    Output(_ids.NAVIGATION, "data"),
    Input(_ids.URL, "search"), State(_ids.LAST_QUERY, "data"),
    prevent_initial_call=True,
)


#: a click on a plane -> the selection: the clicked cell's gains (a new PD pair lets the PI
#: gains follow the new PI centre) and no gain-input message; a click without a finite
#: point changes nothing
CLICK_TO_SELECTION = """
function (pdClick, piClick, selection) {
    const none = window.dash_clientside.no_update;
    const fired = (window.dash_clientside.callback_context.triggered[0] || {}).prop_id || "";
    const onPd = fired.startsWith("%(pd)s.");
    const click = onPd ? pdClick : piClick;
    const point = click && Array.isArray(click.points) ? click.points[0] : null;
    if (!point || !Number.isFinite(point.x) || !Number.isFinite(point.y)) {
        return [none, none];
    }
    const current = selection && typeof selection === "object" ? selection : {};
    return [onPd ? {pd: {kf: point.x, kd: point.y, source: "clicked"}, pi: null}
                 : {pd: current.pd || null, pi: {kp: point.x, ki: point.y, source: "clicked"}},
            ""];
}
""" % {"pd": _ids.PD_GRAPH}

dash.clientside_callback(
    CLICK_TO_SELECTION,
    Output(_ids.SELECTION, "data", allow_duplicate=True),
    Output(_ids.GAIN_ERROR, "children", allow_duplicate=True),
    Input(_ids.PD_GRAPH, "clickData"), Input(_ids.PI_GRAPH, "clickData"),
    State(_ids.SELECTION, "data"),
    prevent_initial_call=True,
)


_MESSAGE_FIELDS = STATE_FIELDS


@dash.callback(
    output=dict(
        pd_figure=Output(_ids.PD_GRAPH, "figure"), pi_figure=Output(_ids.PI_GRAPH, "figure"),
        time_figure=Output(_ids.TIME_GRAPH, "figure"), psd_figure=Output(_ids.PSD_GRAPH, "figure"),
        rms_table=Output(_ids.RMS_TABLE, "children"), readout=Output(_ids.READOUT, "children"),
        banner=Output(_ids.BANNER, "children"),
        errors={name: Output(_ids.FIELD_ERROR[name], "children") for name in _MESSAGE_FIELDS},
        design_error=Output(_ids.DESIGN_ERROR, "children"),
        hints={name: Output(hint_id, "children") for name, hint_id in _ids.FIELD_HINT.items()},
        gains={name: Output(_ids.GAIN[name], "value") for name in GAIN_NAMES},
        shown_gains=Output(_ids.SHOWN_GAINS, "data"),
        search=Output(_ids.URL, "search"),
        last_query=Output(_ids.LAST_QUERY, "data"),
        drawn=Output(_ids.DRAWN, "data"),
        optimum_note=Output(_ids.OPTIMUM_NOTE, "children"),
        no_optimum=Output(_ids.USE_OPTIMUM, "disabled"),
    ),
    inputs=dict(fields={name: Input(_FIELD_ID[name], "value") for name in STATE_FIELDS},
                selection=Input(_ids.SELECTION, "data"),
                optimum=Input(_ids.OPTIMUM, "data")),
    state=dict(search=State(_ids.URL, "search"), drawn=State(_ids.DRAWN, "data")),
)
def refresh(fields, selection, search, drawn=None, optimum=None):
    """Inputs, selection and the stored optimum -> every output. Bad inputs: a message next
    to each bad field, and the last good results stay on screen."""
    return outputs_for(_state_of(fields, selection), search, _mapping(drawn) or None,
                       _mapping(optimum) or None)


def outputs_for(state: dict, search, drawn=None, optimum=None) -> dict:
    """The outputs of :func:`refresh` for ``state`` (``search``: the URL's current query;
    ``drawn``: what the planes on screen were drawn from; ``optimum``: the stored one,
    shown only when it belongs to these inputs)."""
    update = full_update(state, drawn, optimum)
    errors = update["errors"]
    messages = {name: errors.get(name, "") for name in _MESSAGE_FIELDS}
    if errors:
        keep = {key: no_update for key in ("pd_figure", "pi_figure", "time_figure", "psd_figure",
                                           "rms_table", "readout", "banner", "search",
                                           "last_query", "shown_gains", "drawn",
                                           "optimum_note", "no_optimum")}
        return dict(**keep, errors=messages, design_error=errors.get("design", ""),
                    hints={name: no_update for name in _ids.FIELD_HINT},
                    gains={name: no_update for name in GAIN_NAMES})
    same_url = from_query(search or "") == state
    messages.update({name: text for name, text in update["notes"].items() if name in messages})
    return dict(
        pd_figure=update["pd_figure"], pi_figure=update["pi_figure"],
        time_figure=update["time_figure"], psd_figure=update["psd_figure"],
        rms_table=update["rms_table"], readout=update["readout"], banner=update["banner"],
        errors=messages, design_error=update["notes"].get("design", ""), hints=update["hints"],
        gains=update["shown_gains"], shown_gains=update["shown_gains"],
        search=no_update if same_url else update["query"], last_query=update["query"],
        drawn=update["drawn"],
        optimum_note=_panels.optimum_note(update["optimum"], optimum),
        no_optimum=update["optimum"] is None,
    )


@dash.callback(
    Output(_ids.DOWNLOAD, "data"),
    Input(_ids.DOWNLOAD_DESIGN, "n_clicks"), Input(_ids.DOWNLOAD_BOUNDARY, "n_clicks"),
    Input(_ids.DOWNLOAD_SIMULATION, "n_clicks"),
    State(_ids.SELECTION, "data"),
    *[State(_FIELD_ID[name], "value") for name in STATE_FIELDS],
    prevent_initial_call=True,
)
def download(_design, _boundary, _simulation, selection, *values):
    """The design (JSON), the boundary points (CSV) or the simulation (CSV) of the state
    on screen; nothing while an input is bad."""
    return download_for(ctx.triggered_id, _state_of(dict(zip(STATE_FIELDS, values)), selection))


def download_for(trigger, state: dict):
    result, errors = compute(state)
    if errors:
        return no_update
    if trigger == _ids.DOWNLOAD_DESIGN:
        return dict(content=_exports.design_json(result), filename="wgc-design.json",
                    type="application/json")
    if trigger == _ids.DOWNLOAD_BOUNDARY:
        return dict(content=_exports.boundary_csv(result), filename="wgc-boundary.csv",
                    type="text/csv")
    if trigger == _ids.DOWNLOAD_SIMULATION:
        return dict(content=_exports.simulation_csv(result), filename="wgc-simulation.csv",
                    type="text/csv")
    return no_update


# -- the optimum (a background job) and the comparison of candidates --------------------------
def _error_text(errors: dict) -> str:
    return "; ".join(message if name == "design" else f"{name}: {message}"
                     for name, message in errors.items())


def optimise_maxiter() -> int:
    """Generations of the optimiser: :data:`DEFAULT_MAXITER`, or the environment's
    :data:`MAXITER_ENV` (a bad value is the core's message, not a crash)."""
    text = os.environ.get(MAXITER_ENV, "").strip()
    try:
        return int(text) if text else DEFAULT_MAXITER
    except ValueError:
        return -1  # wgc.optimize names the rule


def optimise_job(set_progress, _clicks, *values):
    """The optimum for the inputs on screen: ``(store data, status)``; bad input keeps the
    last optimum and says why. ``set_progress((generation, total))`` per generation."""
    state = _state_of(dict(zip(STATE_FIELDS, values)), None)
    maxiter = optimise_maxiter()
    total = str(max(maxiter, 1))

    def progress(generation, _best):
        set_progress((str(generation), total))
        return False

    set_progress(("0", total))
    data, errors = optimise(state, maxiter=maxiter, progress=progress)
    if errors:
        return no_update, "Cannot optimise: " + _error_text(errors)
    set_progress((total, total))
    return data, (f"Optimised in {data['seconds']:.1f} s "
                  f"({data['iterations']} iterations, {data['evaluations']} evaluations).")


dash.callback(
    Output(_ids.OPTIMUM, "data"),
    Output(_ids.OPTIMISE_STATUS, "children"),
    Input(_ids.OPTIMISE, "n_clicks"),
    *[State(_FIELD_ID[name], "value") for name in STATE_FIELDS],
    background=True,
    manager=MANAGER,
    interval=250,
    running=[(Output(_ids.OPTIMISE, "disabled"), True, False),
             (Output(_ids.OPTIMISE_CANCEL, "disabled"), False, True)],
    cancel=[Input(_ids.OPTIMISE_CANCEL, "n_clicks")],
    progress=[Output(_ids.OPTIMISE_PROGRESS, "value"), Output(_ids.OPTIMISE_PROGRESS, "max")],
    prevent_initial_call=True,
)(optimise_job)


@dash.callback(
    Output(_ids.COMPARE_TABLE, "children"),
    Input(_ids.COMPARE, "n_clicks"),
    State(_ids.COMPARE_FASTEST, "value"),
    State(_ids.SELECTION, "data"),
    State(_ids.OPTIMUM, "data"),
    *[State(_FIELD_ID[name], "value") for name in STATE_FIELDS],
    prevent_initial_call=True,
)
def compare_candidates(_clicks, fastest, selection, optimum, *values):
    """The comparison table for the inputs and the gains on screen."""
    return comparison_for(_state_of(dict(zip(STATE_FIELDS, values)), selection), optimum,
                          fastest=bool(fastest))


def comparison_for(state: dict, optimum: dict | None, *, fastest: bool):
    """Every candidate of ``wgc.optimize.compare`` (the centres, the fastest decay when
    ``fastest``, the optimum when it belongs to these inputs, the selected gains) as a
    table; bad input is a message."""
    rows, errors = comparison(state, optimum, fastest=fastest)
    if errors:
        return html.P("Cannot compare: " + _error_text(errors), className="verdict-bad")
    model = ", ".join(f"{name} = {state[name]}" for name in ("m1", "m2", "k1", "k2", "c1"))
    caption = (f"For tau = {state['tau']} s, road class {state['road']} at {state['speed']} "
               f"m/s ({model}). Each centre is the two-stage design with that rule on both "
               "stages. Improvements are the stationary frequency-domain RMS over the ISO "
               "band, so they differ a little from the RMS table's time simulation.")
    return _panels.comparison_table(rows, caption=caption)
