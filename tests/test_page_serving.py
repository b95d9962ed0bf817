import pytest

import app  # noqa: F401  (creates the app before the pages register)
from pages._serving import callback_body_problem

GOOD = {"output": "x.children", "outputs": {"id": "x", "property": "children"},
        "inputs": [{"id": "a", "property": "value", "value": 1}], "state": [],
        "changedPropIds": ["a.value"]}


def test_a_renderer_body_passes():
    assert callback_body_problem(GOOD) is None
    pattern = {**GOOD, "inputs": [[{"id": {"type": "g", "index": 1}, "property": "value"}]]}
    assert callback_body_problem(pattern) is None


@pytest.mark.parametrize("change, words", [
    # found by the fuzz test: Dash's ctx.triggered_id split an int as a string (a 500)
    ({"changedPropIds": [-13, 250290]}, "changedPropIds"),
    ({"changedPropIds": "a.value"}, "changedPropIds"),
    ({"output": 5}, "output"), ({"outputs": "x"}, "outputs"),
    ({"inputs": {"id": "a"}}, "inputs"), ({"inputs": [{"id": "a"}]}, "inputs"),
    ({"state": [1, 2]}, "state"),
])
def test_shapes_the_renderer_never_sends_are_named(change, words):
    assert words in callback_body_problem({**GOOD, **change})


@pytest.mark.parametrize("body", [None, [], "x", 3])
def test_a_body_that_is_no_object(body):
    assert callback_body_problem(body) == "the body must be a JSON object"
