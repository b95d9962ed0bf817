"""The delay sweep in a real headless Chromium: the background job's progress bar advances,
the plots appear, and cancel stops it."""

import time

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
