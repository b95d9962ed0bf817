"""Property-based fuzzing of the design page's callbacks through ``/_dash-update-component``
on the server the Dockerfile's CMD starts: random and garbled values (wrong types, NaN and
inf as strings and as JSON, huge numbers, absurd lists) and garbled request structure.

Well-formed requests with bad values must be answered by the app (200, or 204 for "no
update"), with the message next to the field; garbled structure may be refused by Dash
(4xx). Never a 5xx, never a traceback, each answer within TIME_BOUND_S, and a normal
request still works afterwards.
"""

from __future__ import annotations

import json
import time

import pytest
import requests
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import app  # noqa: F401  (registers the pages)
from _serve import CALLBACK_PATH, callback_body, dependency_for, dockerfile_server, page_end_id
from pages import _ids
from pages._state import DEFAULT_STATE, NUMERIC_FIELDS

TIME_BOUND_S = 20.0
TRIED = {"well-formed": 0, "garbled": 0}
FUZZ = settings(max_examples=120, deadline=None, database=None, derandomize=True,
                suppress_health_check=list(HealthCheck))

# -- strategies ----------------------------------------------------------------------------------
SPECIAL_TEXT = ["nan", "NaN", "inf", "-inf", "Infinity", "1e400", "-1e400", "1e308", "1e-320",
                "0", "-0", "-1", "", " ", "auto", "AUTO", "0x10", "1_000", "338 kg", "\u0663",
                "null", "[]", "{}", "\x00", "1" * 400]
scalar = (st.none() | st.booleans() | st.integers(-(2 ** 70), 2 ** 70)
          | st.integers(10 ** 308, 10 ** 330) | st.floats() | st.text(max_size=30)
          | st.sampled_from(SPECIAL_TEXT))
junk = st.recursive(scalar, lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=8)
absurd_list = st.lists(st.integers(), min_size=500, max_size=2000)


def _field_text(field):
    """Mostly values near the default (cheap to compute), else anything."""
    good = [field.default, str(float(field.default)) if field.default != "auto" else "auto"]
    return st.sampled_from(good) | junk


gain = st.floats() | st.integers(10 ** 308, 10 ** 330) | st.sampled_from([-1703.0, -1421.0, 1e13]) | junk
selection = st.none() | junk | st.fixed_dictionaries({
    "pd": st.none() | junk | st.fixed_dictionaries({"kf": gain, "kd": gain, "source": st.sampled_from(["clicked", "typed", "x"]) | junk}),
    "pi": st.none() | junk | st.fixed_dictionaries({"kp": gain, "ki": gain, "source": st.sampled_from(["clicked", "typed"]) | junk}),
})
click = st.none() | junk | absurd_list | st.fixed_dictionaries(
    {"points": st.lists(st.fixed_dictionaries({"x": gain, "y": gain}), max_size=2) | junk})
search = st.none() | junk | st.sampled_from(["?m1=nan&tau=inf", "?pd_source=clicked&kf=1e400&kd=x",
                                             "?center=%00&road=ZZ", "?" + "a=1&" * 500])

VALUE = {(_ids.FIELD[f.name], "value"): _field_text(f) for f in NUMERIC_FIELDS}
VALUE.update({
    (_ids.CENTER, "value"): st.sampled_from(["eq12", "centroid"]) | junk,
    (_ids.ROAD, "value"): st.sampled_from(["C", "A"]) | junk,
    (_ids.SELECTION, "data"): selection,
    (_ids.PD_GRAPH, "clickData"): click, (_ids.PI_GRAPH, "clickData"): click,
    (_ids.URL, "search"): search, (_ids.NAVIGATION, "data"): search,
    (_ids.LAST_QUERY, "data"): search,
})


# -- the server and the callbacks as the browser sees them -----------------------------------
@pytest.fixture(scope="module")
def served(tmp_path_factory):
    with dockerfile_server(tmp_path_factory.mktemp("fuzz")) as server:
        session = requests.Session()
        dependencies = session.get(server.url + "/_dash-dependencies", timeout=10).json()
        end_id = page_end_id(session.get(server.url + "/", timeout=10).text)
        callbacks = [dependency_for(dependencies, *target) for target in (
            (_ids.SELECTION, "data"),        # sync_inputs
            (_ids.PD_GRAPH, "figure"),       # refresh
            (_ids.DOWNLOAD, "data"))]        # download
        yield server, session, end_id, callbacks
        print(f"\nfuzz: {TRIED['well-formed']} well-formed and {TRIED['garbled']} garbled "
              f"requests tried")


def _post(served, body):
    server, session, end_id, _ = served
    start = time.monotonic()
    # json.dumps writes NaN and Infinity as the bare literals a hand-made request can send
    r = session.post(server.url + CALLBACK_PATH, params={"endId": end_id},
                     data=json.dumps(body), headers={"Content-Type": "application/json"},
                     timeout=TIME_BOUND_S + 10)
    elapsed = time.monotonic() - start
    assert r.status_code < 500, (r.status_code, r.text[:300], body)
    assert "Traceback" not in r.text and 'File "' not in r.text, r.text[:500]
    assert elapsed < TIME_BOUND_S, (elapsed, body)
    return r


def _well_formed(data, callbacks):
    dependency = data.draw(st.sampled_from(callbacks))
    values = {(item["id"], item["property"]): data.draw(VALUE.get((item["id"], item["property"]), junk))
              for item in dependency["inputs"] + dependency["state"]}
    inputs = [(i["id"], i["property"]) for i in dependency["inputs"]]
    changed = data.draw(st.lists(st.sampled_from(inputs), max_size=2))
    return callback_body(dependency, values, changed)


@given(data=st.data())
@FUZZ
def test_bad_values_get_an_answer(served, data):
    body = _well_formed(data, served[3])
    TRIED["well-formed"] += 1
    r = _post(served, body)
    assert r.status_code in (200, 204), (r.status_code, r.text[:300])


GARBLE = ["drop", "junk", "absurd", "short", "long", "output"]


@given(data=st.data())
@FUZZ
def test_garbled_requests_are_refused_cleanly(served, data):
    body = _well_formed(data, served[3])
    how = data.draw(st.sampled_from(GARBLE))
    key = data.draw(st.sampled_from(sorted(body)))
    if how == "drop":
        del body[key]
    elif how == "junk":
        body[key] = data.draw(junk)
    elif how == "absurd":
        body[key] = data.draw(absurd_list)
    elif how == "short":
        body["inputs"] = body["inputs"][: data.draw(st.integers(0, len(body["inputs"])))]
    elif how == "long":
        body["inputs"] = body["inputs"] + [{"id": "x", "property": "y", "value": 1}] * 500
    else:
        body["output"] = data.draw(st.text(max_size=40) | st.sampled_from(["..", "...", "a.b"]))
    TRIED["garbled"] += 1
    _post(served, body)


def test_a_normal_request_still_works(served):
    """Runs after the fuzzing (file order): the page's first refresh is answered in full."""
    server, session, end_id, callbacks = served
    refresh = callbacks[1]
    values = {(_ids.FIELD[f.name], "value"): DEFAULT_STATE[f.name] for f in NUMERIC_FIELDS}
    values.update({(_ids.CENTER, "value"): "eq12", (_ids.ROAD, "value"): "C",
                   (_ids.SELECTION, "data"): {"pd": None, "pi": None}})
    r = session.post(server.url + CALLBACK_PATH, params={"endId": end_id}, timeout=30,
                     json=callback_body(refresh, values, []))
    assert r.status_code == 200
    answer = r.json()["response"]
    assert answer[_ids.PD_GRAPH]["figure"]["data"] and answer[_ids.READOUT]["children"]
    assert session.get(server.url + "/healthz", timeout=10).status_code == 200
    assert server.proc.poll() is None
    assert "Traceback" not in server.log_text()
