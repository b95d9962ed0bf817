"""Real-browser tests of the app in headless Chromium (dash[testing], Selenium).

Run with ``pytest --headless`` (``make test``); conftest.py points Selenium at the system
Chromium. Component ids come from ``pages/_ids.py``; where to click comes from the core's
own stability map, so the tests know which points are stable.
"""

import time
from urllib.parse import parse_qsl, urlparse

import numpy as np
import pytest
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.keys import Keys

from app import app
from pages import _compute, _ids
from pages._figures import _cell_range
from pages._state import DEFAULT_STATE, from_query, to_query

TIMEOUT = 30


def _wait_for_design(dash_duo):
    dash_duo.wait_for_element(f"#{_ids.READOUT} table", timeout=TIMEOUT)
    dash_duo.wait_for_element(f"#{_ids.PD_GRAPH} .heatmaplayer image", timeout=TIMEOUT)
    dash_duo.wait_for_element(f"#{_ids.RMS_TABLE} table", timeout=TIMEOUT)


def _text(dash_duo, selector):
    return dash_duo.find_element(selector).text


def _wait_until(predicate, timeout=TIMEOUT, message="condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {message}")


def _type(dash_duo, element_id, text):
    element = dash_duo.find_element(f"#{element_id}")
    element.send_keys(Keys.CONTROL, "a")
    element.send_keys(Keys.BACKSPACE)
    element.send_keys(text, Keys.ENTER)


def _hover_plane(dash_duo, graph_id, view, x, y):
    """Move the pointer to data point (x, y) of a plane and pause, so Plotly registers the
    hover before a click (TESTING.md: move, pause, click)."""
    area = dash_duo.find_element(f"#{graph_id} .nsewdrag")
    x_range, y_range = _cell_range(view.map.g1), _cell_range(view.map.g2)
    fx = (x - x_range[0]) / (x_range[1] - x_range[0])
    fy = (y - y_range[0]) / (y_range[1] - y_range[0])
    width, height = area.size["width"], area.size["height"]
    dx, dy = int(round((fx - 0.5) * width)), int(round((0.5 - fy) * height))
    ActionChains(dash_duo.driver).move_to_element_with_offset(area, dx, dy).pause(0.2).perform()


def _click_plane(dash_duo, graph_id, view, x, y):
    """A real pointer click at data point (x, y) of a plane."""
    _hover_plane(dash_duo, graph_id, view, x, y)
    ActionChains(dash_duo.driver).click().perform()


def _selected_on_screen(dash_duo, graph_id):
    """(x, y) of the selected point as Plotly drew it (the plane's last trace)."""
    return dash_duo.driver.execute_script(
        f"const gd = document.querySelector('#{graph_id} .js-plotly-plot');"
        "const t = gd.data[gd.data.length - 1]; return [t.name, t.x[0], t.y[0]];")


def _cell(view, *, stable, avoid=()):
    """The centre of the map cell deepest inside the (un)stable set, at least 12 cells
    (~20 px) from every point of ``avoid`` (a marker would take the click) and off the
    plot's edges."""
    from scipy import ndimage

    smap = view.map
    kind = (np.asarray(smap.stable) == stable) & ~np.asarray(smap.boundary_cells)
    depth = ndimage.distance_transform_edt(np.pad(kind, 1))[1:-1, 1:-1]
    rows, cols = np.indices(kind.shape)
    cell1, cell2 = smap.g1[1] - smap.g1[0], smap.g2[1] - smap.g2[0]
    for p1, p2 in avoid:
        near = np.hypot((smap.g1[cols] - p1) / cell1, (smap.g2[rows] - p2) / cell2) < 12
        depth[near] = 0
    edge = 6
    depth[:edge], depth[-edge:], depth[:, :edge], depth[:, -edge:] = 0, 0, 0, 0
    i, j = np.unravel_index(np.argmax(depth), depth.shape)
    assert depth[i, j] >= 2, "no such cell"
    return float(smap.g1[j]), float(smap.g2[i])


#: a click lands within a few pixels; a cell is ~2 px wide at 1280 px
CLICK_CELLS = 4


def _click_stable_cell(dash_duo, graph_id, view):
    """Click a deep stable cell of a plane, away from its centres, and wait for the RMS
    table to change; returns the cell's gains."""
    target = _cell(view, stable=True, avoid=list(view.stage.centers.values()))
    rms_before = _text(dash_duo, f"#{_ids.RMS_TABLE}")
    _click_plane(dash_duo, graph_id, view, *target)
    _wait_until(lambda: _text(dash_duo, f"#{_ids.RMS_TABLE}") != rms_before,
                message="a new RMS table")
    return target


@pytest.fixture(scope="module")
def default_result():
    result, errors = _compute.compute(dict(DEFAULT_STATE))
    assert not errors
    return result


def test_design_page_loads_without_console_errors(dash_duo):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    assert "centre: WGC eq. 12" in _text(dash_duo, f"#{_ids.READOUT}")
    assert "%" in _text(dash_duo, f"#{_ids.RMS_TABLE}")
    assert dash_duo.driver.execute_script(
        "return document.documentElement.scrollWidth <= window.innerWidth")
    assert dash_duo.get_logs() == []


def test_changing_tau_changes_the_wgc(dash_duo):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    before = _text(dash_duo, "#readout-kf")
    _type(dash_duo, _ids.FIELD["tau"], "0.12")
    after = _wait_until(lambda: (_text(dash_duo, "#readout-kf") != before
                                 and _text(dash_duo, "#readout-kf")), message="a new kf")
    expected = _compute.compute({**DEFAULT_STATE, "tau": "0.12"})[0].pd.stage.gains[0]
    assert after == f"{expected:.6g}"
    assert dict(parse_qsl(urlparse(dash_duo.driver.current_url).query))["tau"] == "0.12"
    assert dash_duo.get_logs() == []


def test_click_on_pd_plane_selects_redraws_pi_and_changes_rms(dash_duo, default_result):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    pd = default_result.pd
    kf_before = _text(dash_duo, "#readout-kf")
    pi_path = dash_duo.find_element(f"#{_ids.PI_GRAPH} .scatterlayer").get_attribute("innerHTML")
    target = _click_stable_cell(dash_duo, _ids.PD_GRAPH, pd)  # its latency: the test below
    kf_after = _text(dash_duo, "#readout-kf")
    assert kf_after != kf_before
    # the selected point is the clicked cell (to the cell size)
    cell = np.diff(pd.map.g1[:2])[0]
    assert abs(float(kf_after) - target[0]) <= CLICK_CELLS * cell
    assert "clicked on the plane" in _text(dash_duo, f"#{_ids.READOUT}")
    name, x, y = _selected_on_screen(dash_duo, _ids.PD_GRAPH)  # moved by a dash.Patch
    assert name == "selected" and abs(x - float(kf_after)) <= 1e-5 * abs(x)
    _wait_until(lambda: dash_duo.find_element(f"#{_ids.PI_GRAPH} .scatterlayer")
                .get_attribute("innerHTML") != pi_path, message="a redrawn PI plane")
    assert _text(dash_duo, f"#{_ids.BANNER}") == ""
    state = from_query(urlparse(dash_duo.driver.current_url).query)
    assert state["pd"]["source"] == "clicked"
    assert dash_duo.get_logs() == []


def test_click_on_pi_plane_selects_kp_ki(dash_duo, default_result):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    pi = default_result.pi
    kf_before = _text(dash_duo, "#readout-kf")
    target = _click_stable_cell(dash_duo, _ids.PI_GRAPH, pi)
    cell = np.diff(pi.map.g1[:2])[0]
    assert abs(float(_text(dash_duo, "#readout-kp")) - target[0]) <= CLICK_CELLS * cell
    assert _text(dash_duo, "#readout-kf") == kf_before  # the PD gains stay
    name, x, _ = _selected_on_screen(dash_duo, _ids.PI_GRAPH)
    assert name == "selected" and abs(x - float(_text(dash_duo, "#readout-kp"))) <= 1e-3 * abs(x)
    assert dash_duo.get_logs() == []


def test_typed_gains_are_used_exactly(dash_duo):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    _type(dash_duo, _ids.GAIN["kd"], "-1000")
    _wait_until(lambda: _text(dash_duo, "#readout-kd") == "-1000", message="the typed kd")
    assert "typed" in _text(dash_duo, f"#{_ids.READOUT}")
    state = from_query(urlparse(dash_duo.driver.current_url).query)
    assert state["pd"]["kd"] == -1000.0 and state["pd"]["source"] == "typed"
    assert dash_duo.get_logs() == []


def test_click_in_unstable_area_shows_banner_and_back_to_wgc(dash_duo, default_result):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    pd = default_result.pd
    target = _cell(pd, stable=False)
    _click_plane(dash_duo, _ids.PD_GRAPH, pd, *target)
    banner = _wait_until(lambda: _text(dash_duo, f"#{_ids.BANNER}"), message="the banner")
    assert "Unstable" in banner
    # the planes stay usable: back to the WGC clears the banner
    dash_duo.find_element(f"#{_ids.BACK_TO_WGC}").click()
    _wait_until(lambda: _text(dash_duo, f"#{_ids.BANNER}") == "", message="no banner")
    assert "centre: WGC eq. 12" in _text(dash_duo, f"#{_ids.READOUT}")
    assert dash_duo.get_logs() == []


def test_shared_url_restores_the_view_and_back_button_works(dash_duo):
    state = {**DEFAULT_STATE, "tau": "0.12", "center": "printed",
             "pd": {"kf": 3000.0, "kd": -1000.0, "source": "typed"}}
    dash_duo.start_server(app)
    dash_duo.wait_for_page(url=dash_duo.server_url + "/" + to_query(state), timeout=TIMEOUT)
    _wait_for_design(dash_duo)
    assert dash_duo.find_element(f"#{_ids.FIELD['tau']}").get_attribute("value") == "0.12"
    assert _text(dash_duo, "#readout-kf") == "3000" and _text(dash_duo, "#readout-kd") == "-1000"
    assert "typed" in _text(dash_duo, f"#{_ids.READOUT}")
    assert dash_duo.find_element(f"#{_ids.CENTER} input[value='printed']").is_selected()
    # a change pushes a new URL; the browser's back button returns to the shared view
    _type(dash_duo, _ids.FIELD["m1"], "300")
    _wait_until(lambda: "m1=300" in dash_duo.driver.current_url, message="the new URL")
    dash_duo.driver.back()
    _wait_until(lambda: dash_duo.find_element(f"#{_ids.FIELD['m1']}").get_attribute("value")
                == "338", message="m1 restored")
    _wait_until(lambda: _text(dash_duo, "#readout-kf") == "3000", message="kf restored")
    assert dash_duo.get_logs() == []


def test_bad_input_shows_message_and_keeps_results(dash_duo):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    readout = _text(dash_duo, f"#{_ids.READOUT}")
    _type(dash_duo, _ids.FIELD["m1"], "-5")
    message = _wait_until(lambda: _text(dash_duo, f"#{_ids.FIELD_ERROR['m1']}"),
                          message="the m1 message")
    assert "between" in message
    _type(dash_duo, _ids.FIELD["m2"], "abc")
    _wait_until(lambda: "number" in _text(dash_duo, f"#{_ids.FIELD_ERROR['m2']}"),
                message="the m2 message")
    assert _text(dash_duo, f"#{_ids.READOUT}") == readout
    assert dash_duo.get_logs() == []


def test_method_page_renders_its_equations(dash_duo):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    _type(dash_duo, _ids.FIELD["tau"], "0.12")
    _wait_until(lambda: "tau=0.12" in dash_duo.find_element(f"#{_ids.NAV_DESIGN}")
                .get_attribute("href"), message="the design link to carry the view")
    dash_duo.find_element(f"#{_ids.NAV_METHOD}").click()
    dash_duo.wait_for_element(f"#{_ids.METHOD_TABLE}", timeout=TIMEOUT)
    dash_duo.wait_for_element(f"#{_ids.METHOD_EQUATIONS} mjx-container", timeout=TIMEOUT)
    count = len(dash_duo.find_elements("mjx-container"))
    assert count > 10
    assert "-1703" in _text(dash_duo, f"#{_ids.METHOD_TABLE}")
    # back to the design page through the menu: the same view
    dash_duo.find_element(f"#{_ids.NAV_DESIGN}").click()
    _wait_for_design(dash_duo)
    assert dash_duo.find_element(f"#{_ids.FIELD['tau']}").get_attribute("value") == "0.12"
    assert dash_duo.get_logs() == []


#: in the page: when the pointer went down, when the callback's request went out and its
#: response came back (resource timing), when the RMS table changed and when each graph
#: had drawn again (Plotly's afterplot), all on the page's own clock
_TIMING_PROBE = """
const probe = window.__wgcProbe = {graphs: {}};
document.addEventListener('pointerdown', () => { probe.down = performance.now(); },
                          {capture: true, once: true});
new MutationObserver((records, observer) => {
    probe.table = performance.now(); observer.disconnect();
}).observe(document.getElementById(arguments[0]), {childList: true, subtree: true,
                                                   characterData: true});
for (const id of arguments[1]) {
    const plot = document.getElementById(id).querySelector('.js-plotly-plot');
    plot.once('plotly_afterplot', () => { probe.graphs[id] = performance.now(); });
}
"""
_TIMING_READ = """
const probe = window.__wgcProbe;
const calls = performance.getEntriesByType('resource').filter(
    e => e.name.includes('_dash-update-component') && e.startTime >= probe.down);
return {down: probe.down, table: probe.table, graphs: probe.graphs, requests: calls.length,
        sent: calls.length ? calls[0].startTime : null,
        received: calls.length ? calls[0].responseEnd : null};
"""


def test_click_to_rms_table_latency_median_of_five(dash_duo, default_result):
    """Five clicks on different stable cells of the PD plane; each must redraw the RMS
    table. Prints the median time from the click's dispatch (after the pointer's hover
    pause) to the new table as WebDriver sees it (its polls wait while the page draws), and
    the page's own clock: when the request left and was answered, when the table changed
    and when every graph had drawn again. Reported, not asserted (shared machine)."""
    import statistics

    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    pd = default_result.pd
    avoid = list(pd.stage.centers.values())
    graphs = [_ids.PD_GRAPH, _ids.PI_GRAPH, _ids.TIME_GRAPH, _ids.PSD_GRAPH]  # all redraw
    times, splits, requests = [], [], []
    for _ in range(5):
        target = _cell(pd, stable=True, avoid=avoid)
        avoid.append(target)
        before = _text(dash_duo, f"#{_ids.RMS_TABLE}")
        _hover_plane(dash_duo, _ids.PD_GRAPH, pd, *target)
        dash_duo.driver.execute_script(_TIMING_PROBE, _ids.RMS_TABLE, graphs)
        started = time.monotonic()
        ActionChains(dash_duo.driver).click().perform()
        _wait_until(lambda: _text(dash_duo, f"#{_ids.RMS_TABLE}") != before,
                    message="a new RMS table")
        times.append(time.monotonic() - started)
        _wait_until(lambda: len(dash_duo.driver.execute_script(_TIMING_READ)["graphs"]) == len(graphs),
                    message="every graph drawn again")
        probe = dash_duo.driver.execute_script(_TIMING_READ)
        assert probe["sent"] is not None and probe["down"] <= probe["sent"] <= probe["received"]
        requests.append(probe["requests"])
        splits.append([probe[key] - probe["down"] for key in ("sent", "received", "table")]
                      + [max(probe["graphs"].values()) - probe["down"]])
    sent, received, table, drawn = (statistics.median(column) for column in zip(*splits))
    print(f"click to RMS table, median of 5: {1000 * statistics.median(times):.0f} ms by "
          f"WebDriver (all: {', '.join(f'{1000 * t:.0f}' for t in times)} ms); in the page, "
          f"after the pointer went down: request sent {sent:.0f} ms, answered {received:.0f} ms, "
          f"RMS table {table:.0f} ms, every graph redrawn {drawn:.0f} ms; requests per click: "
          f"{requests}")
    # the selection is set in the browser and the URL's echo stays there: one request
    assert requests == [1] * 5, requests
    assert dash_duo.get_logs() == []
