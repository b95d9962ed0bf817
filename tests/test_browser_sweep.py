"""The delay sweep in a real headless Chromium: the background job's progress bar advances,
the plots appear, and cancel stops it."""

import time

import psutil
from dash.testing.browser import Browser

import sweep_ui as ui
from app import app
from pages.sweep import IDS

TIMEOUT = 60


def _progress(dash_duo):
    el = dash_duo.find_element(f"#{IDS['progress']}")
    return float(el.get_attribute("value") or 0), float(el.get_attribute("max") or 1)


def test_sweep_progress_and_plots(dash_duo):
    dash_duo.start_server(app)
    dash_duo.wait_for_page(url=f"{dash_duo.server_url}/sweep")
    dash_duo.wait_for_element(f"#{IDS['run']}", timeout=TIMEOUT)
    steps = dash_duo.find_element(f"#{IDS['steps']}")
    steps.clear()
    steps.send_keys("81")
    dash_duo.find_element(f"#{IDS['run']}").click()
    seen = set()
    end = time.monotonic() + TIMEOUT
    while time.monotonic() < end:
        value, top = _progress(dash_duo)
        if top == 81:
            seen.add(value)
        if "delays" in dash_duo.find_element(f"#{IDS['status']}").text:
            break
        time.sleep(0.05)
    assert "81 delays" in dash_duo.find_element(f"#{IDS['status']}").text, (
        dash_duo.get_logs(), _progress(dash_duo), dash_duo.find_element("body").text[:500])
    # the bar moved through intermediate values, not only 0 and the end
    assert len([v for v in seen if 0 < v < 81]) >= 2, seen
    dash_duo.wait_for_element(f"#{IDS['graph']} .scatterlayer .trace", timeout=TIMEOUT)
    assert "stay stable for tau in" in dash_duo.find_element(f"#{IDS['interval']}").text
    assert dash_duo.get_logs() == []


def _job_processes():
    """The background jobs DiskcacheManager forked from this (the server's) process."""
    me = psutil.Process()
    return [p for p in me.children() if p.status() != psutil.STATUS_ZOMBIE
            and p.cmdline() == me.cmdline()]


def test_two_people_sweep_at_once_each_get_their_own_result(dash_duo, request):
    """Two browsers, two different sweeps running at the same time on the default
    (Diskcache) path: each page shows its own result, none is lost or swapped."""
    dash_duo.start_server(app)
    with Browser(browser="Chrome", headless=True,
                 options=request.config.hook.pytest_setup_options()) as other:
        a, b = dash_duo, other
        ui.open_sweep(a, dash_duo.server_url)
        ui.open_sweep(b, dash_duo.server_url)
        ui.set_inputs(a, tau_min=0.05, tau_max=0.15, steps=61)
        ui.set_inputs(b, tau_min=0.1, tau_max=0.25, steps=41)
        ui.run(a)
        ui.run(b)
        both_running = False
        end = time.monotonic() + TIMEOUT
        while time.monotonic() < end and not both_running:
            both_running = ui.disabled(a, "run") and ui.disabled(b, "run")
            if "delays" in ui.status(a) or "delays" in ui.status(b):
                break
        assert both_running, "the two sweeps did not overlap"
        ui.assert_shows(a, 0.05, 0.15, 61)
        ui.assert_shows(b, 0.1, 0.25, 41)
        assert a.get_logs() == [] and b.get_logs() == []


def test_cancel_stops_a_long_sweep(dash_duo):
    """Cancel during a 201-step sweep: the job process is killed, the status never shows
    the full result, and Run is enabled again (Cancel disabled)."""
    dash_duo.start_server(app)
    ui.open_sweep(dash_duo, dash_duo.server_url)
    ui.set_inputs(dash_duo, tau_min=0.0, tau_max=0.3, steps=201)
    ui.run(dash_duo)
    end = time.monotonic() + TIMEOUT
    while time.monotonic() < end:
        value, top = ui.progress(dash_duo)
        if top == 201 and value >= 5:
            break
        time.sleep(0.05)
    assert top == 201 and 5 <= value < 201, (value, top)
    assert _job_processes(), "no background job process while the sweep runs"
    dash_duo.find_element(f"#{IDS['cancel']}").click()
    dash_duo.wait_for_element(f"#{IDS['run']}:not([disabled])", timeout=TIMEOUT)
    assert ui.disabled(dash_duo, "cancel")
    end = time.monotonic() + 10
    while _job_processes() and time.monotonic() < end:
        time.sleep(0.1)
    assert not _job_processes(), "the cancelled job is still running"
    time.sleep(1.0)
    assert "delays" not in ui.status(dash_duo)
    assert ui.progress(dash_duo)[0] < 201
    assert dash_duo.get_logs() == []
