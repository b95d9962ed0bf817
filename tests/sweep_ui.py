"""Driving the /sweep page in a real browser (a dash[testing] Browser or DashComposite),
and the result the page must show, computed directly."""

from __future__ import annotations

import math
import time

import numpy as np

import app  # noqa: F401  (registers the pages; pages.sweep needs it)
from pages.sweep import IDS

TIMEOUT = 90


def open_sweep(br, base_url: str) -> None:
    br.server_url = base_url
    br.wait_for_page(url=f"{base_url}/sweep", timeout=TIMEOUT)
    br.wait_for_element(f"#{IDS['run']}", timeout=TIMEOUT)


def set_inputs(br, **values) -> None:
    """``set_inputs(br, steps=21, tau_min=0.05)``: type into the page's number fields."""
    for name, value in values.items():
        el = br.find_element(f"#{IDS[name.replace('_', '-')]}")
        el.clear()
        el.send_keys(str(value))


def run(br) -> None:
    br.find_element(f"#{IDS['run']}").click()


def status(br) -> str:
    return br.find_element(f"#{IDS['status']}").text


def progress(br) -> tuple[float, float]:
    el = br.find_element(f"#{IDS['progress']}")
    return float(el.get_attribute("value") or 0), float(el.get_attribute("max") or 1)


def disabled(br, name: str) -> bool:
    return br.find_element(f"#{IDS[name]}").get_attribute("disabled") is not None


def wait_status(br, text: str, timeout: float = TIMEOUT, alive=None) -> str:
    """Wait until the status contains ``text``; ``alive()`` (if given) is checked on the way
    so that a dead server or worker fails at once, with its output."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        shown = status(br)
        if text in shown:
            return shown
        if alive is not None:
            alive()
        time.sleep(0.1)
    raise AssertionError(f"status {status(br)!r} never showed {text!r}; progress {progress(br)}; "
                         f"logs {br.get_logs()}")


def kd_values(br) -> list[float]:
    """The kd trace of the sweep figure as Plotly holds it in the page (NaN at gaps)."""
    br.wait_for_element(f"#{IDS['graph']} .scatterlayer .trace", timeout=TIMEOUT)
    ys = br.driver.execute_script(
        "const gd = document.querySelector(arguments[0]);"
        "const t = gd._fullData.find(d => d.name === 'kd');"
        "return Array.from(t.y, v => (v === null || Number.isNaN(v)) ? null : v);",
        f"#{IDS['graph']} .js-plotly-plot")
    return [math.nan if v is None else float(v) for v in ys]


def expected(tau_min: float, tau_max: float, steps: int):
    """``(status text, kd per tau)`` of the page's defaults and these inputs, from a direct
    :func:`wgc.sweep.sweep` call."""
    from wgc import QuarterCar
    from wgc.sweep import sweep

    result = sweep(QuarterCar(), tau_min=tau_min, tau_max=tau_max, steps=steps, center="eq12",
                   road_class="C", speed_mps=30.0, design_tau=0.1)
    gaps = sum(p.reason is not None for p in result.points)
    text = f"{len(result.points)} delays, {gaps} without a stabilising design."
    kd = [math.nan if p.pd is None else p.pd[1] for p in result.points]
    return text, kd


def assert_shows(br, tau_min, tau_max, steps, alive=None) -> None:
    """The page shows exactly the direct sweep of these inputs: status text and kd values."""
    text, kd = expected(tau_min, tau_max, steps)
    shown = wait_status(br, f"{steps} delays", alive=alive)
    assert shown == text
    np.testing.assert_allclose(kd_values(br), kd, rtol=1e-12, equal_nan=True)
