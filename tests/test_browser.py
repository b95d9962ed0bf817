"""Real-browser tests of the app in headless Chromium (dash[testing], Selenium).

Run with ``pytest --headless`` (``make test``); conftest.py points Selenium at the system
Chromium. The component ids come from ``pages/_ids.py``.
"""

import time

import pytest
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from app import app
from pages import _ids

TIMEOUT = 20


def _wait_for_design(dash_duo):
    dash_duo.wait_for_element(f"#{_ids.READOUT} table", timeout=TIMEOUT)
    dash_duo.wait_for_element(f"#{_ids.PD_GRAPH} .heatmaplayer image, "
                              f"#{_ids.PD_GRAPH} .hm image", timeout=TIMEOUT)


def _text(dash_duo, element_id):
    return dash_duo.find_element(f"#{element_id}").text


def test_design_page_loads_without_console_errors(dash_duo):
    dash_duo.start_server(app)
    _wait_for_design(dash_duo)
    assert "kf" in _text(dash_duo, _ids.READOUT)
    assert dash_duo.get_logs() == []
