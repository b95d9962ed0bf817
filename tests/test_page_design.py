"""The design page without a browser: state <-> URL, validation, the callback functions
called directly, and the callbacks through Dash's HTTP dispatch (never a 500)."""

import json
from contextvars import copy_context

import numpy as np
import pytest
from dash import no_update
from dash._callback_context import context_value
from dash._utils import AttributeDict, to_json

import wgc
import wgc.design
from app import app
from pages import _compute, _ids, design
from pages._state import DEFAULT_STATE, from_query, parse, to_query
from _dash_tree import text as _text

FIELDS = design.STATE_FIELDS


def _fields(**changes):
    return {name: changes.get(name, DEFAULT_STATE[name]) for name in FIELDS}


def _refresh(selection=None, search="", **changes):
    return design.refresh(_fields(**changes), selection or {"pd": None, "pi": None}, search)


def _fig(spec):
    """A validated go.Figure of a builder's plain spec (raises on any invalid property)."""
    import plotly.graph_objects as go

    return go.Figure(spec)



# -- URL state ---------------------------------------------------------------------------------
@pytest.mark.parametrize("state", [
    dict(DEFAULT_STATE),
    {**DEFAULT_STATE, "tau": "0.12", "center": "printed", "road": "D", "pd_omega_max": "15.8"},
    {**DEFAULT_STATE, "pd": {"kf": 3000.5, "kd": -1000.25, "source": "clicked"}},
    {**DEFAULT_STATE, "pd": {"kf": 1.0 / 3.0, "kd": -2e-7, "source": "typed"},
     "pi": {"kp": -2211.79, "ki": -20572.5, "source": "typed"}},
    {**DEFAULT_STATE, "m1": "abc"},  # bad values survive the round trip (the page names them)
])
def test_url_round_trip(state):
    assert from_query(to_query(state)) == state
    # Dash Pages hands layout() the query as keywords
    from urllib.parse import parse_qsl
    assert from_query(dict(parse_qsl(to_query(state)[1:], keep_blank_values=True))) == state


def test_url_defaults_and_junk():
    assert from_query("") == DEFAULT_STATE
    assert from_query("?tau=0.2&unknown=1")["tau"] == "0.2"
    # an incomplete or non-numeric gain pair falls back to the centre
    assert from_query("?kf=100&pd_source=clicked")["pd"] is None
    assert from_query("?kf=1&kd=nan&pd_source=typed")["pd"] is None
    assert from_query("?kf=1&kd=2&pd_source=guessed")["pd"] is None
    assert from_query("?kp=1e300&ki=2&pi_source=typed")["pi"] is None


def test_layout_restores_state_from_query():
    page = design.layout(tau="0.15", center="centroid", kf="100", kd="-50", pd_source="typed")
    assert page[_ids.FIELD["tau"]].value == "0.15"
    assert page[_ids.CENTER].value == "centroid"
    assert page[_ids.SELECTION].data["pd"] == {"kf": 100.0, "kd": -50.0, "source": "typed"}


# -- validation --------------------------------------------------------------------------------
@pytest.mark.parametrize("name, raw, rule", [
    ("m1", "", "required"),
    ("m2", "abc", "must be a number"),
    ("m1", "-5", "between"),
    ("k2", "inf", "finite"),
    ("tau", "3", "at most 2"),
    ("tau", "-0.1", ">= 0"),
    ("pd_step", "0", "> 0"),
    ("pi_omega_max", "-1", "> 0"),
    ("speed", "0", "> 0"),
    ("center", "middle", "must be one of"),
    ("road", "Z", "A to H"),
])
def test_parse_names_the_rule(name, raw, rule):
    inputs, errors = parse({**DEFAULT_STATE, name: raw})
    assert inputs is None
    assert set(errors) == {name}
    assert rule in errors[name]


def test_parse_reports_every_bad_field_and_accepts_auto():
    inputs, errors = parse({**DEFAULT_STATE, "m1": "", "tau": "x", "speed": "-1"})
    assert set(errors) == {"m1", "tau", "speed"}
    inputs, errors = parse({**DEFAULT_STATE, "pd_omega_max": "", "pi_omega_max": "AUTO"})
    assert errors == {} and inputs.pd_omega_max is None and inputs.pi_omega_max is None


def test_grid_cap_is_reported_next_to_the_step():
    # 15.8 rad/s with a step of 1e-5 is 1.6 million grid points: above the core's cap
    result, errors = _compute.compute({**DEFAULT_STATE, "pd_step": "1e-5"})
    assert result is None and list(errors) == ["pd_step"]
    assert "grid points" in errors["pd_step"]


# -- the main callback, called directly ---------------------------------------------------------
def test_refresh_shows_the_core_design():
    out = _refresh()
    expected = wgc.design.design(wgc.QuarterCar())
    kf, kd = expected.pd.gains
    kp, ki = expected.pi.gains
    assert out["gains"] == {"kf": f"{kf:.6g}", "kd": f"{kd:.6g}", "kp": f"{kp:.6g}",
                            "ki": f"{ki:.6g}"}
    assert all(message == "" for message in out["errors"].values())
    assert out["banner"] is None
    assert out["search"] is no_update  # the URL already says this (defaults)
    assert out["last_query"] == to_query(DEFAULT_STATE)
    text = _text(out["readout"])
    assert "centre: WGC eq. 12" in text and "stable" in text
    rms = _text(out["rms_table"])
    assert "%" in rms
    pd_names = [trace.name for trace in _fig(out["pd_figure"]).data]
    assert any(name.startswith("boundary") for name in pd_names)
    assert _fig(out["pd_figure"]).data[0].type == "heatmap"
    assert out["hints"]["pd_omega_max"].startswith("auto: 15.79")


def test_changing_tau_changes_the_wgc_and_the_url():
    before = _refresh()["gains"]
    out = _refresh(tau="0.12")
    assert out["gains"]["kf"] != before["kf"] and out["gains"]["kd"] != before["kd"]
    assert from_query(out["search"])["tau"] == "0.12"


@pytest.mark.parametrize("name, raw", [("m1", ""), ("m2", "text"), ("m1", "-338"),
                                        ("tau", "5"), ("pd_step", "1e-6")])
def test_bad_input_keeps_last_results_and_names_the_field(name, raw):
    out = _refresh(**{name: raw})
    for key in ("pd_figure", "pi_figure", "time_figure", "psd_figure", "rms_table", "readout",
                "search"):
        assert out[key] is no_update
    assert out["errors"][name]
    assert all(message == "" for other, message in out["errors"].items() if other != name)


def test_clicked_pd_gains_redesign_stage_two():
    wgc_out = _refresh()
    # the stable-set centroid is stabilising and differs from the WGC (tau = 0.1)
    stage = wgc.design.design(wgc.QuarterCar(), all_centers=True).pd
    kf, kd = stage.centers["stable-centroid"]
    out = _refresh({"pd": {"kf": kf, "kd": kd, "source": "clicked"}, "pi": None})
    assert out["gains"]["kf"] == f"{kf:.6g}"
    assert out["gains"]["kp"] != wgc_out["gains"]["kp"]  # the PI centre of the new region
    assert "clicked on the plane" in _text(out["readout"])
    assert _text(out["rms_table"]) != _text(wgc_out["rms_table"])
    assert out["banner"] is None
    assert from_query(out["search"])["pd"]["source"] == "clicked"


def test_unstable_choice_shows_banner_and_no_active_response():
    out = _refresh({"pd": {"kf": 5767.0, "kd": -3000.0, "source": "clicked"}, "pi": None})
    assert "Unstable" in _text(out["banner"])
    names = [trace.name for trace in _fig(out["time_figure"]).data]
    assert "passive" in names and "active (PI-PD)" not in names
    # the planes stay drawn and clickable
    assert _fig(out["pd_figure"]).data[0].type == "heatmap"


def test_centre_that_does_not_stabilise_is_named():
    # at tau = 0.2 the eq. 12 point has two roots in the right half-plane (NOTES)
    out = _refresh(tau="0.2")
    assert "NOT stabilising" in _text(out["readout"])
    assert "Unstable" in _text(out["banner"])
    annotations = [a.text for a in _fig(out["pd_figure"]).layout.annotations]
    assert any("not stabilising" in text for text in annotations)


def test_tau_the_simulation_cannot_delay_exactly_keeps_the_design():
    out = _refresh(tau="0.1234")
    assert out["pd_figure"] is not no_update
    assert "multiple" in out["errors"]["tau"]
    assert out["readout"] is not no_update


def test_full_update_payload_is_compact():
    update = _compute.full_update(dict(DEFAULT_STATE))
    size = len(to_json(update))
    assert size < 400_000, size


# -- events -> state ---------------------------------------------------------------------------
def test_next_state_events():
    current = {**DEFAULT_STATE, "pi": {"kp": 1.0, "ki": 2.0, "source": "clicked"}}
    new, _ = design.next_state(_ids.BACK_TO_WGC, current)
    assert new["pd"] is None and new["pi"] is None
    new, _ = design.next_state(_ids.PRESET, {**DEFAULT_STATE, "tau": "0.3", "m1": "1"})
    assert new == DEFAULT_STATE
    new, _ = design.next_state(_ids.NAVIGATION, current, search="?tau=0.2")
    assert new["tau"] == "0.2" and new["pi"] is None
    # the echo of our own URL write changes nothing (an edit made meanwhile survives)
    edited = {**DEFAULT_STATE, "m1": "300"}
    new, _ = design.next_state(_ids.NAVIGATION, edited, search=to_query(DEFAULT_STATE),
                               last_query=to_query(DEFAULT_STATE))
    assert new == edited
    # back/forward: a URL other than our last write is restored
    new, _ = design.next_state(_ids.NAVIGATION, edited, search="?tau=0.3",
                               last_query=to_query(edited))
    assert new["tau"] == "0.3" and new["m1"] == DEFAULT_STATE["m1"]
    # the navigation store as the page drew it (no navigation yet) changes nothing
    assert design.next_state(_ids.NAVIGATION, edited, search=None,
                             last_query=to_query(DEFAULT_STATE)) == (edited, "")
    # clicks are the browser's business (design.CLICK_TO_SELECTION): nothing changes here
    assert design.next_state(_ids.PD_GRAPH, current) == (current, "")


def test_typed_gains():
    shown = {"kf": "5767.05", "kd": "-1394.78", "kp": "-2211.79", "ki": "-20572.5"}
    # only kp edited: the PD pair keeps following the centre
    new, error = design.next_state(_ids.GAIN_APPLY, DEFAULT_STATE,
                                   typed={**shown, "kp": "-3000"}, shown=shown)
    assert error == "" and new["pd"] is None
    assert new["pi"] == {"kp": -3000.0, "ki": -20572.5, "source": "typed"}
    # kf edited: the PD pair is typed, the PI pair follows the new PI centre
    new, error = design.next_state(_ids.GAIN["kf"], DEFAULT_STATE,
                                   typed={**shown, "kf": "5000"}, shown=shown)
    assert new["pd"] == {"kf": 5000.0, "kd": -1394.78, "source": "typed"} and new["pi"] is None
    # a bad gain: a message, the state unchanged
    new, error = design.next_state(_ids.GAIN_APPLY, DEFAULT_STATE,
                                   typed={**shown, "ki": "lots"}, shown=shown)
    assert new == DEFAULT_STATE and "ki: must be a finite number" in error
    new, error = design.next_state(_ids.GAIN_APPLY, DEFAULT_STATE,
                                   typed={**shown, "kf": "1e300"}, shown=shown)
    assert new == DEFAULT_STATE and "kf: must be between" in error


def _run_in_context(trigger_prop_id, func, *args):
    def run():
        context_value.set(AttributeDict(triggered_inputs=[{"prop_id": trigger_prop_id,
                                                           "value": None}]))
        return func(*args)
    return copy_context().run(run)


def test_sync_inputs_callback_with_trigger():
    fields = _fields()
    selection = {"pd": None, "pi": None}
    out = _run_in_context(f"{_ids.BACK_TO_WGC}.n_clicks", design.sync_inputs,
                          "", None, None, {}, 1, fields,
                          {"pd": {"kf": 1.0, "kd": 2.0, "source": "clicked"}, "pi": None}, {}, {})
    assert out["selection"] == selection
    assert out["fields"]["tau"] == "0.1"
    # the URL already holds this state: nothing changes, so the URL -> inputs loop stops
    out = _run_in_context(f"{_ids.NAVIGATION}.data", design.sync_inputs,
                          to_query(DEFAULT_STATE), None, None, {}, None, fields,
                          selection, {}, {})
    assert out["selection"] is no_update
    assert all(value is no_update for value in out["fields"].values())


# -- downloads ---------------------------------------------------------------------------------
def test_downloads():
    state = dict(DEFAULT_STATE)
    data = json.loads(design.download_for(_ids.DOWNLOAD_DESIGN, state)["content"])
    assert data["inputs"]["m1"] == 338.0 and data["full_loop"]["stable"] is True
    assert set(data["pd"]["centers"]) == {"eq12", "printed", "centroid", "stable-centroid"}
    assert data["gains"]["kf"] == pytest.approx(wgc.design.design(wgc.QuarterCar()).pd.gains[0])
    boundary = design.download_for(_ids.DOWNLOAD_BOUNDARY, state)["content"].splitlines()
    assert boundary[0] == "stage,omega_rad_s,kf,kd,kp,ki"
    assert any(line.startswith("pi,") for line in boundary)
    simulation = design.download_for(_ids.DOWNLOAD_SIMULATION, state)
    header = simulation["content"].split("\n", 1)[0].split(",")
    assert header[:2] == ["t_s", "road_m"] and "active_body_acceleration" in header
    assert design.download_for(_ids.DOWNLOAD_DESIGN, {**state, "m1": ""}) is no_update


# -- through Dash's HTTP dispatch: bad input never gives a 500 -----------------------------------
def _post(client, output_part, values, changed):
    key = next(k for k in app.callback_map if output_part in k)
    spec = app.callback_map[key]
    outputs = [dict(zip(("id", "property"), item.rsplit(".", 1)))
               for item in key.strip(".").split("...")]

    def filled(items):
        return [{**item, "value": values.get(f"{item['id']}.{item['property']}")} for item in items]

    body = {"output": key, "outputs": outputs, "inputs": filled(spec["inputs"]),
            "state": filled(spec["state"]), "changedPropIds": [changed]}
    return client.post("/_dash-update-component", json=body)


@pytest.mark.parametrize("name, raw", [("m1", ""), ("m1", "abc"), ("m2", "-1"), ("tau", "9"),
                                        ("pd_step", "1e-7"), ("speed", "")])
def test_http_dispatch_bad_input_is_a_message_not_a_500(name, raw, caplog):
    client = app.server.test_client()
    client.get("/")  # registers the pages' callbacks
    values = {f"{design._FIELD_ID[n]}.value": DEFAULT_STATE[n] for n in FIELDS}
    values[f"{design._FIELD_ID[name]}.value"] = raw
    values[f"{_ids.SELECTION}.data"] = {"pd": None, "pi": None}
    response = _post(client, "pd-plane.figure", values, f"{design._FIELD_ID[name]}.value")
    assert response.status_code == 200
    body = response.get_json()["response"]
    assert body[_ids.FIELD_ERROR[name]]["children"]
    assert _ids.PD_GRAPH not in body  # the last good figure stays
    assert "Traceback" not in caplog.text


# -- figures -----------------------------------------------------------------------------------
@pytest.mark.parametrize("selection, tau", [(None, "0.1"), (None, "0.2"),
                                            ({"pd": {"kf": 5767.0, "kd": -3000.0,
                                                     "source": "clicked"}, "pi": None}, "0.1"),
                                            ({"pd": {"kf": -24000.0, "kd": 3100.0,
                                                     "source": "clicked"}, "pi": None}, "0.1")])
def test_figures_are_valid_plotly(selection, tau):
    # the builders skip Plotly's validation for speed: validate here instead
    out = _refresh(selection, tau=tau)
    for key in ("pd_figure", "pi_figure", "time_figure", "psd_figure"):
        assert isinstance(out[key], dict)
        _fig(out[key])


@pytest.mark.parametrize("array", [np.arange(7, dtype=np.float32) / 3, np.linspace(-1, 1, 5),
                                   np.arange(12, dtype=np.uint8).reshape(3, 4),
                                   np.array([-3, 200, 5]), np.array([0, 70_000]),
                                   np.array([2 ** 40, 1]), np.array([1, 2], dtype=np.uint64),
                                   np.arange(6.0).reshape(2, 3)[:, ::2], np.zeros(0)])
def test_typed_arrays_are_plotlys(array):
    # the figures' own encoder gives what Plotly's to_typed_array_spec gives
    from _plotly_utils.utils import to_typed_array_spec
    from pages._figures import typed_array
    expected = to_typed_array_spec(array)
    got = typed_array(array)
    if isinstance(expected, np.ndarray):   # not encodable: a list of the same values
        assert got == expected.tolist()
    else:
        assert got == expected


def test_click_sends_a_patch_for_an_unchanged_plane():
    first = _refresh()
    # a click on the PI plane: the PD plane and the PI region stay, only the point moves
    selection = {"pd": None, "pi": {"kp": -3000.0, "ki": -15000.0, "source": "clicked"}}
    out = design.refresh(_fields(), selection, first["last_query"], first["drawn"])
    from dash import Patch
    assert isinstance(out["pd_figure"], Patch) and isinstance(out["pi_figure"], Patch)
    patch = out["pi_figure"].to_plotly_json()["operations"][0]
    assert patch["operation"] == "Assign" and patch["params"]["value"]["x"] == [-3000.0]
    # the patched trace is the selected point of the full figure
    full = _fig(_refresh(selection)["pi_figure"])
    index = patch["location"][1]
    assert full.data[index].name.startswith("selected") and index == len(full.data) - 1
    # a click on the PD plane redraws the PI plane in full
    selection = {"pd": {"kf": 2000.0, "kd": -800.0, "source": "clicked"}, "pi": None}
    out = design.refresh(_fields(), selection, first["last_query"], first["drawn"])
    assert isinstance(out["pd_figure"], Patch) and not isinstance(out["pi_figure"], Patch)
    pd_size = len(to_json(first["pd_figure"]))
    assert len(to_json(out)) < len(to_json(first)) - pd_size + 2_000


def test_drawn_branches_are_thinned_but_keep_their_shape():
    # a circle of radius 10 cells sampled at 0.05 cells, with a break: about 1 sample per
    # cell of arc is drawn, every piece keeps both ends, and no kept chord strays from the
    # circle by more than 1 / (8 r) cells
    from pages._figures import thinned
    t = np.linspace(0.0, 2 * np.pi, 1257)
    x, y = 10 * np.cos(t) * 3.0, 10 * np.sin(t) * 0.5             # cells of 3 x 0.5
    x[600] = y[600] = np.nan                                       # a break
    tx, ty, tt = thinned(x, y, t, (3.0, 0.5))
    assert 60 < tx.size < 80                                       # 63 cells of arc
    assert np.isnan(tx).sum() == 1 and np.isnan(tx[np.flatnonzero(np.isnan(ty))]).all()
    for index in (0, 599, 601, 1256):
        assert t[index] in tt
    u, v = tx / 3.0, ty / 0.5
    mid = np.hypot((u[1:] + u[:-1]) / 2, (v[1:] + v[:-1]) / 2)
    ok = np.isfinite(mid)
    assert np.all(10 - mid[ok] < 1 / 8 + 1e-9)
    assert np.all(np.diff(tt) > 0)                                 # in order, nothing doubled
