import os

import numpy as np
import pytest

pytest.importorskip("dash")

import dash  # noqa: E402

import app  # noqa: E402  (registers the pages)
from pages import sweep as page  # noqa: E402
from wgc import QuarterCar  # noqa: E402
from wgc.sweep import sweep  # noqa: E402
from _dash_tree import walk as _walk  # noqa: E402


def test_callback_runs_and_reports_progress():
    seen = []
    status, interval, fig = page.run_sweep(seen.append, {}, 0.09, 0.11, 3, 0.1, "eq12", "C", 30.0)
    assert "3 delays" in status
    assert "stay stable for tau in (0.07" in interval
    assert [s[0] for s in seen] == ["1", "2", "3"]
    direct = sweep(QuarterCar(), tau_min=0.09, tau_max=0.11, steps=3)
    kd_trace = fig.data[1]
    np.testing.assert_allclose(kd_trace.y, [p.pd[1] for p in direct.points])


def test_gaps_are_shown_with_their_reason():
    status, _, fig = page.run_sweep(lambda _: None, {}, 0.0, 0.1, 3, 0.1, "eq12", "C", 30.0)
    assert "without a stabilising design" in status
    gap = [t for t in fig.data if t.name and t.name.startswith("gap")]
    assert gap and any("infinity" in text for text in gap[0].text)


@pytest.mark.parametrize("args, name", [
    (({"m1": "-1"}, 0, 0.3, 3, 0.1, "eq12", "C", 30), "m1"),
    (({}, 0.3, 0.1, 3, 0.1, "eq12", "C", 30), "tau"),
    (({}, 0, 0.3, 100000, 0.1, "eq12", "C", 30), "steps"),
    (({}, 0, 0.3, None, 0.1, "eq12", "C", 30), "steps"),
])
def test_bad_input_is_a_message(args, name):
    status, interval, fig = page.run_sweep(lambda _: None, *args)
    assert status.startswith("Cannot sweep") and name in status


@pytest.mark.skipif("REDIS_URL" in os.environ, reason="the Diskcache path needs REDIS_URL unset")
def test_without_redis_url_the_jobs_run_in_diskcache_and_a_worker_is_told_why():
    from pages import _background

    assert page.MANAGER is _background.MANAGER  # one manager for every page's jobs
    assert isinstance(page.MANAGER, dash.DiskcacheManager) and _background.celery_app is None
    with pytest.raises(RuntimeError, match="REDIS_URL"):
        app.celery_app  # what `celery -A app:celery_app worker` looks up


def test_layout_takes_the_design_pages_car_and_tau_from_the_link():
    from dash import dcc

    page_layout = page.layout(m1="400", k2="180000", tau="0.12", center="printed")
    store = [c for c in _walk(page_layout) if isinstance(c, dcc.Store)][0]
    assert store.data == {"m1": "400", "k2": "180000"}
    tau_input = [c for c in _walk(page_layout) if getattr(c, "id", None) == page.IDS["design-tau"]][0]
    assert tau_input.value == 0.12
    bad = page.layout(tau="abc")
    assert [c for c in _walk(bad) if getattr(c, "id", None) == page.IDS["design-tau"]][0].value == 0.1


def test_a_bad_value_from_the_link_is_named():
    status, _, _ = page.run_sweep(lambda _: None, {"k1": "abc"}, 0, 0.3, 3, 0.1, "eq12", "C", 30)
    assert status.startswith("Cannot sweep") and "k1" in status

