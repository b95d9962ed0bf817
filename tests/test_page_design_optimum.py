"""The design page's optimum and comparison of candidates (issue 8) without a browser: the
callback functions called directly, the optimum's marker in the figure specs, stale optima
and bad input."""

from contextvars import copy_context

import plotly.graph_objects as go
import pytest
from dash import Patch, no_update
from dash._callback_context import context_value
from dash._utils import AttributeDict

import wgc
import wgc.optimize
from app import app  # noqa: F401  (creates the app before the pages register)
from pages import _compute, _figures, _ids, design
from pages._state import DEFAULT_STATE, from_query
from _dash_tree import text as _text

FIELDS = design.STATE_FIELDS
#: few generations: these tests check the page's plumbing, tests/test_optimize.py the search
MAXITER = "3"


def _values(**changes):
    return [changes.get(name, DEFAULT_STATE[name]) for name in FIELDS]



def _trace(figure, name):
    figure = go.Figure(figure)  # the builders return plain specs; this validates them too
    matches = [trace for trace in figure.data if trace.name == name]
    return matches[0] if matches else None


@pytest.fixture(scope="module")
def optimum():
    """The store of one optimiser run at the defaults, and the progress it reported."""
    seen = []
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(design.MAXITER_ENV, MAXITER)
        data, status = design.optimise_job(seen.append, 1, *_values())
    assert status.startswith("Optimised in"), status
    return data, seen


def test_optimise_job_stores_the_core_optimum_and_reports_progress(optimum):
    data, seen = optimum
    assert data["inputs"] == {"m1": 338.0, "m2": 59.0, "k1": 15000.0, "k2": 190000.0,
                              "c1": 600.0, "tau": 0.1, "road": "C", "speed_mps": 30.0}
    assert data["stable"] and data["feasible"]
    # the search holds kf at the WGC's (only kf + kp reaches the loop, wgc/optimize.py)
    assert data["kf"] == pytest.approx(wgc.design.design(wgc.QuarterCar()).pd.gains[0])
    direct = wgc.optimize.optimize(wgc.QuarterCar(), maxiter=int(MAXITER), verify=False)
    assert [data[n] for n in ("kf", "kd", "kp", "ki")] == pytest.approx(direct.gains)
    assert data["spectral_abscissa"] <= -data["sigma_min"] + 1e-9
    assert seen[0] == ("0", MAXITER) and seen[-1] == (MAXITER, MAXITER)
    assert all(total == MAXITER for _, total in seen)


def test_optimum_is_marked_on_the_pd_plane(optimum):
    data, _ = optimum
    out = design.outputs_for(dict(DEFAULT_STATE), "", None, data)
    pd, pi = out["pd_figure"], out["pi_figure"]
    marker = _trace(pd, "optimum")
    assert marker is not None
    assert (marker.x[0], marker.y[0]) == (data["kf"], data["kd"])
    assert marker.marker.symbol == _figures.OPTIMUM_STYLE[0]
    assert go.Figure(pd).data[-1].name == "selected"  # the selected point stays the last trace
    # the PI plane is drawn for the WGC's PD gains, not the optimum's: no marker there
    assert _trace(pi, "optimum") is None
    assert out["no_optimum"] is False
    assert "Optimum:" in _text(out["optimum_note"])
    for key in ("pd_figure", "pi_figure"):
        go.Figure(out[key])  # valid Plotly (the builders skip validation)


def test_use_the_optimum_selects_it_on_both_planes(optimum):
    data, _ = optimum
    new, message = design.next_state(_ids.USE_OPTIMUM, dict(DEFAULT_STATE), optimum=data)
    assert message == ""
    assert new["pd"] == {"kf": data["kf"], "kd": data["kd"], "source": "optimum"}
    assert new["pi"] == {"kp": data["kp"], "ki": data["ki"], "source": "optimum"}
    first = design.outputs_for(dict(DEFAULT_STATE), "", None, data)
    out = design.outputs_for(new, first["last_query"], first["drawn"], data)
    assert out["gains"] == {n: f"{data[n]:.6g}" for n in ("kf", "kd", "kp", "ki")}
    assert "the optimum" in _text(out["readout"])
    assert out["banner"] is None
    assert _text(out["rms_table"]) != _text(first["rms_table"])
    state = from_query(out["search"])
    assert state["pd"] == new["pd"] and state["pi"] == new["pi"]  # the URL keeps it
    # the PD plane moves only its selected point; the PI plane (new PD gains) is redrawn,
    # with the optimum on it
    assert isinstance(out["pd_figure"], Patch)
    operation = out["pd_figure"].to_plotly_json()["operations"][0]
    full = design.outputs_for(new, "", None, data)["pd_figure"]
    assert operation["location"][1] == len(go.Figure(full).data) - 1
    assert operation["params"]["value"]["x"] == [data["kf"]]
    marker = _trace(out["pi_figure"], "optimum")
    assert (marker.x[0], marker.y[0]) == (data["kp"], data["ki"])


def test_sync_inputs_use_the_optimum(optimum):
    data, _ = optimum
    fields = dict(zip(FIELDS, _values()))

    def run():
        context_value.set(AttributeDict(triggered_inputs=[
            {"prop_id": f"{_ids.USE_OPTIMUM}.n_clicks", "value": 1}]))
        return design.sync_inputs("", None, None, {}, None, fields,
                                  {"pd": None, "pi": None}, {}, {}, None, 1, data)
    out = copy_context().run(run)
    assert out["selection"]["pd"]["source"] == "optimum" and out["gain_error"] == ""


@pytest.mark.parametrize("change", [{"m1": "300"}, {"tau": "0.12"}, {"road": "D"},
                                    {"speed": "20"}])
def test_a_changed_model_hides_a_stale_optimum(optimum, change):
    data, _ = optimum
    state = {**DEFAULT_STATE, **change}
    out = design.outputs_for(state, "", None, data)
    assert _trace(out["pd_figure"], "optimum") is None
    assert out["no_optimum"] is True
    assert "other inputs" in _text(out["optimum_note"])
    new, message = design.next_state(_ids.USE_OPTIMUM, state, optimum=data)
    assert new == state and "Optimise" in message
    rows, _ = _compute.comparison(state, data)
    assert "optimum" not in [row["name"] for row in rows]


def test_grid_and_centre_rule_do_not_make_the_optimum_stale(optimum):
    data, _ = optimum
    state = {**DEFAULT_STATE, "center": "stable-centroid", "pd_step": "0.1"}
    assert _trace(design.outputs_for(state, "", None, data)["pd_figure"], "optimum") is not None


def test_no_optimum_yet():
    out = design.outputs_for(dict(DEFAULT_STATE), "", None, None)
    assert _trace(out["pd_figure"], "optimum") is None and out["no_optimum"] is True
    assert "Optimise" in _text(out["optimum_note"])
    new, message = design.next_state(_ids.USE_OPTIMUM, dict(DEFAULT_STATE), optimum=None)
    assert new == DEFAULT_STATE and message


def test_comparison_has_every_candidate_for_the_defaults(optimum):
    data, _ = optimum
    user = {"pd": {"kf": 2316.11, "kd": -840.746, "source": "typed"}, "pi": None}
    rows, errors = _compute.comparison({**DEFAULT_STATE, **user}, data, fastest=True)
    assert errors == {}
    assert [row["name"] for row in rows] == list(wgc.optimize.CANDIDATES)
    by_name = {row["name"]: row for row in rows}
    assert [by_name["optimum"][n] for n in ("kf", "kd", "kp", "ki")] == \
        [data[n] for n in ("kf", "kd", "kp", "ki")]
    # frequency-domain improvement of the optimum, as the optimiser reported it
    assert by_name["optimum"]["improvement_pct"] == pytest.approx(data["improvement_pct"])
    # the fastest decay decays at least as fast as the WGC it starts from
    assert by_name["fastest-decay"]["spectral_abscissa"] <= by_name["eq12"]["spectral_abscissa"]
    result, _ = _compute.compute({**DEFAULT_STATE, **user})
    assert (by_name["user"]["kf"], by_name["user"]["kp"]) == (result.gains[0], result.gains[2])

    table = design.comparison_for({**DEFAULT_STATE, **user}, data, fastest=True)
    row_ids = [row.id for row in table.children[0].children[1:]]
    assert row_ids == [f"compare-{name}" for name in wgc.optimize.CANDIDATES]
    rows_text = {row.id: _text(row) for row in table.children[0].children[1:]}
    # at tau = 0.1 the area centroid does not stabilise (NOTES): no numbers, the verdict
    assert by_name["centroid"]["stable"] is False
    assert "not stabilising" in rows_text["compare-centroid"]
    assert "%" not in rows_text["compare-centroid"]
    assert "%" in rows_text["compare-optimum"] and "not stabilising" not in rows_text["compare-eq12"]


def test_comparison_without_fastest_or_optimum():
    rows, errors = _compute.comparison(dict(DEFAULT_STATE))
    assert errors == {}
    assert [row["name"] for row in rows] == ["eq12", "printed", "centroid", "stable-centroid",
                                             "user"]


def test_comparison_user_without_pi_gains():
    # PD gains outside the PD stable set: there is no PI region, hence no user loop
    state = {**DEFAULT_STATE, "pd": {"kf": -24000.0, "kd": 3100.0, "source": "clicked"}}
    result, _ = _compute.compute(state)
    assert result.gains is None
    table = design.comparison_for(state, None, fastest=False)
    assert "no PI gains" in _text(table.children[0].children[-1])


@pytest.mark.parametrize("change, field", [({"m1": ""}, "m1"), ({"tau": "x"}, "tau"),
                                           ({"road": "Z"}, "road"), ({"speed": "-1"}, "speed")])
def test_bad_input_is_a_message(change, field):
    # the optimiser keeps the last optimum and says why
    data, status = design.optimise_job(lambda _: None, 1, *_values(**change))
    assert data is no_update and status.startswith(f"Cannot optimise: {field}:")
    table = design.comparison_for({**DEFAULT_STATE, **change}, None, fastest=False)
    assert _text(table).startswith(f"Cannot compare: {field}:")
    new, message = design.next_state(_ids.USE_OPTIMUM, {**DEFAULT_STATE, **change},
                                     optimum={"inputs": {}})
    assert message and new == {**DEFAULT_STATE, **change}


def test_no_wgc_design_to_start_from_is_a_message():
    # tau = 0: the PD region is not closed, so there is no WGC point to start from
    data, status = design.optimise_job(lambda _: None, 1, *_values(tau="0"))
    assert data is no_update and status.startswith("Cannot optimise:")


@pytest.mark.parametrize("raw", ["lots", "0"])
def test_bad_budget_in_the_environment_is_a_message(monkeypatch, raw):
    monkeypatch.setenv(design.MAXITER_ENV, raw)
    data, status = design.optimise_job(lambda _: None, 1, *_values())
    assert data is no_update and "maxiter" in status
