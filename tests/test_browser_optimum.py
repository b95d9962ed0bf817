"""The optimiser on the design page in a real headless Chromium: "Optimise" (a background
job, a few generations here) marks the optimum on the PD plane, "Use the optimum" selects
it and the readout and the RMS table follow."""

from urllib.parse import urlparse

from app import app
from pages import _ids
from pages._state import from_query
from pages.design import MAXITER_ENV
from tests.test_browser import TIMEOUT, _text, _wait_for_design, _wait_until

#: generations of the optimiser in this test (the page's default is 100)
MAXITER = "5"


def _optimum_on_screen(dash_duo, graph_id):
    """(x, y) of the plane's "optimum" trace as Plotly drew it, or None."""
    return dash_duo.driver.execute_script(
        f"const gd = document.querySelector('#{graph_id} .js-plotly-plot');"
        "const t = gd && gd.data ? gd.data.find(t => t.name === 'optimum') : null;"
        "return t ? [t.x[0], t.y[0]] : null;")


def test_optimise_mark_and_use_the_optimum(dash_duo, monkeypatch):
    monkeypatch.setenv(MAXITER_ENV, MAXITER)  # the job's process inherits it
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    assert dash_duo.find_element(f"#{_ids.USE_OPTIMUM}").get_attribute("disabled")
    assert _optimum_on_screen(dash_duo, _ids.PD_GRAPH) is None
    rms_before = _text(dash_duo, f"#{_ids.RMS_TABLE}")

    dash_duo.find_element(f"#{_ids.OPTIMISE}").click()
    kf, kd = _wait_until(lambda: _optimum_on_screen(dash_duo, _ids.PD_GRAPH), timeout=60,
                         message="the optimum on the PD plane")
    assert "Optimised in" in _text(dash_duo, f"#{_ids.OPTIMISE_STATUS}")
    progress = dash_duo.find_element(f"#{_ids.OPTIMISE_PROGRESS}")
    assert progress.get_attribute("value") == progress.get_attribute("max") == MAXITER
    assert "Optimum:" in _text(dash_duo, f"#{_ids.OPTIMUM_NOTE}")

    use = dash_duo.find_element(f"#{_ids.USE_OPTIMUM}")
    _wait_until(lambda: not use.get_attribute("disabled"), message="an enabled button")
    use.click()
    _wait_until(lambda: _text(dash_duo, "#readout-kd") == f"{kd:.6g}",
                message="the optimum's kd in the readout")
    assert _text(dash_duo, "#readout-kf") == f"{kf:.6g}"
    assert "the optimum" in _text(dash_duo, f"#{_ids.READOUT}")
    _wait_until(lambda: _text(dash_duo, f"#{_ids.RMS_TABLE}") != rms_before,
                message="a new RMS table")
    # the PI plane is redrawn for the optimum's PD gains and marks its PI pair
    kp, _ = _wait_until(lambda: _optimum_on_screen(dash_duo, _ids.PI_GRAPH),
                        message="the optimum on the PI plane")
    assert _text(dash_duo, "#readout-kp") == f"{kp:.6g}"
    state = from_query(urlparse(dash_duo.driver.current_url).query)
    assert state["pd"]["source"] == state["pi"]["source"] == "optimum"
    assert _text(dash_duo, f"#{_ids.BANNER}") == ""

    dash_duo.find_element(f"#{_ids.COMPARE}").click()
    dash_duo.wait_for_element("#compare-optimum", timeout=TIMEOUT)
    assert "not stabilising" in _text(dash_duo, "#compare-centroid")
    assert f"{kd:.6g}" in _text(dash_duo, "#compare-user")
    assert dash_duo.get_logs() == []
