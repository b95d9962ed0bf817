"""The app as the Dockerfile's CMD serves it (gunicorn, three workers, no keep-alive):
security headers, a CSP the pages run under in a real Chromium, the request-body cap,
no debug or dev tools, no traceback in any answer, background jobs across workers, and
no file written outside WGC_CACHE_DIR."""

from __future__ import annotations

import collections
import gzip
import json
import os
import re
import shutil
import time

import pytest
import requests

import app  # noqa: F401  (registers the pages, so their modules import)
from _serve import (CALLBACK_PATH, ROOT, callback_body, dependency_for, dockerfile_server,
                    page_end_id)
from pages import _ids
from pages._serving import SECURITY_HEADERS
from pages.sweep import IDS as SWEEP
from wgc.limits import MAX_REQUEST_BYTES

TIMEOUT = 60
#: the access log names the worker (pid) that answered each request
ACCESS_LOG_ARGS = "--access-logfile - --access-logformat '%(p)s \"%(r)s\" %(s)s'"


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """Several workers and no keep-alive: every request may land on another worker, as a
    classroom's browsers would, so anything kept per worker shows up."""
    tmp = tmp_path_factory.mktemp("serving")
    with dockerfile_server(tmp, WORKERS="3", KEEP_ALIVE="0",
                           GUNICORN_CMD_ARGS=ACCESS_LOG_ARGS) as running:
        yield running


def _assert_no_traceback(response):
    assert "Traceback" not in response.text and 'File "' not in response.text, response.text[:500]


# -- headers, debug mode ----------------------------------------------------------------------
@pytest.mark.parametrize("path", ["/", "/method", "/_dash-layout", "/_dash-dependencies",
                                  "/assets/style.css", "/healthz", "/no-such-page/x.js"])
def test_security_headers_on_every_answer(server, path):
    r = requests.get(server.url + path, timeout=10)
    for name, value in SECURITY_HEADERS.items():
        assert r.headers.get(name) == value, (path, name, r.headers)
    csp = r.headers["Content-Security-Policy"]
    assert "frame-ancestors 'none'" in csp and "object-src 'none'" in csp
    script_src = re.search(r"script-src ([^;]*)", csp).group(1)
    assert "'unsafe-inline'" not in script_src and "'unsafe-eval'" not in script_src


def test_debug_and_dev_tools_are_off(server):
    page = requests.get(server.url + "/", timeout=10).text
    config = json.loads(re.search(r'id="_dash-config" type="application/json">(.*?)</script>',
                                  page, re.S).group(1))
    assert config["ui"] is False and config["props_check"] is False  # no dev-tools UI
    assert "dash-debug-menu" not in page
    # no hot reload: Dash answers the route but with no hash to watch
    assert requests.get(server.url + "/_reload-hash", timeout=10).json()["reloadHash"] is None


# -- bad requests: 413, 415, 400, never a 500 or a traceback ---------------------------------
def _end_id(server):
    return page_end_id(requests.get(server.url + "/", timeout=10).text)


def test_oversized_body_is_413_and_the_server_keeps_serving(server):
    body = b'{"output": "x", "inputs": [], "pad": "' + b"x" * MAX_REQUEST_BYTES + b'"}'
    r = requests.post(server.url + CALLBACK_PATH, data=body, timeout=10,
                      headers={"Content-Type": "application/json"})
    assert r.status_code == 413
    _assert_no_traceback(r)
    assert requests.get(server.url + "/healthz", timeout=10).status_code == 200


def test_compressed_body_is_refused(server):
    body = gzip.compress(json.dumps({"output": "x", "inputs": []}).encode())
    r = requests.post(server.url + CALLBACK_PATH, data=body, timeout=10,
                      headers={"Content-Type": "application/json", "Content-Encoding": "gzip"})
    assert r.status_code == 415


@pytest.mark.parametrize("body", [
    b"not json", b"[]", b"{}", b'{"output": "no-such.prop", "inputs": []}',
    b'{"output": "download.data"}', b'{"output": "download.data", "inputs": 5}',
    b'{"output": "download.data", "inputs": [{"id": 1}], "state": "x"}',
])
def test_malformed_callback_request_is_4xx(server, body):
    r = requests.post(server.url + CALLBACK_PATH, data=body, timeout=10,
                      headers={"Content-Type": "application/json"})
    assert 400 <= r.status_code < 500, (r.status_code, r.text[:300])
    _assert_no_traceback(r)


# -- a real browser: the pages render with no CSP violation ----------------------------------
_RECORD_VIOLATIONS = """
window.__csp = [];
document.addEventListener('securitypolicyviolation', function (e) {
  window.__csp.push(e.violatedDirective + ' ' + e.blockedURI + ' ' + (e.sample || ''));
});
"""


def _open(dash_br, url):
    dash_br.driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument",
                                   {"source": _RECORD_VIOLATIONS})
    dash_br.wait_for_page(url=url, timeout=TIMEOUT)


def _violations(dash_br):
    """CSP violations of the page on screen: the page's own record and the console."""
    recorded = dash_br.driver.execute_script("return window.__csp || [];")
    logged = [entry["message"] for entry in dash_br.get_logs()]  # SEVERE entries
    return recorded + logged


def test_pages_render_under_the_csp(server, dash_br):
    _open(dash_br, server.url + "/")
    dash_br.wait_for_element(f"#{_ids.PD_GRAPH} .heatmaplayer image", timeout=TIMEOUT)
    dash_br.wait_for_element(f"#{_ids.PI_GRAPH} .heatmaplayer image", timeout=TIMEOUT)
    dash_br.wait_for_element(f"#{_ids.TIME_GRAPH} .scatterlayer .trace", timeout=TIMEOUT)
    dash_br.wait_for_element(f"#{_ids.READOUT} table", timeout=TIMEOUT)
    problems = {"/": _violations(dash_br)}
    for path, selector in (("/method", f"#{_ids.METHOD_TABLE}"), ("/sweep", f"#{SWEEP['run']}")):
        _open(dash_br, server.url + path)
        dash_br.wait_for_element(selector, timeout=TIMEOUT)
        problems[path] = _violations(dash_br)
    assert problems == {"/": [], "/method": [], "/sweep": []}


def test_sweep_in_a_browser_across_workers(server, dash_br):
    """The background job, its progress polls and its result, from a real page against
    three workers without keep-alive (a fixed cache folder and one signing key)."""
    _open(dash_br, server.url + "/sweep")
    steps = dash_br.wait_for_element(f"#{SWEEP['steps']}", timeout=TIMEOUT)
    steps.clear()
    steps.send_keys("7")
    dash_br.find_element(f"#{SWEEP['run']}").click()
    dash_br.wait_for_contains_text(f"#{SWEEP['status']}", "7 delays", timeout=TIMEOUT)
    dash_br.wait_for_element(f"#{SWEEP['graph']} .scatterlayer .trace", timeout=TIMEOUT)
    assert _violations(dash_br) == []


# -- the background-callback protocol, one fresh connection per request ----------------------
def _sweep_values(steps):
    return {(SWEEP["run"], "n_clicks"): 1, (SWEEP["model"], "data"): {},
            (SWEEP["tau-min"], "value"): 0.05, (SWEEP["tau-max"], "value"): 0.15,
            (SWEEP["steps"], "value"): steps, (SWEEP["design-tau"], "value"): 0.1,
            (SWEEP["center"], "value"): "eq12", (SWEEP["road"], "value"): "C",
            (SWEEP["speed"], "value"): 30.0}


def _worker_pids(server, marker):
    return collections.Counter(
        line.split()[0] for line in server.log_text().splitlines() if marker in line)


def test_background_job_polled_across_workers(server):
    dependencies = requests.get(server.url + "/_dash-dependencies", timeout=10).json()
    sweep = dependency_for(dependencies, SWEEP["status"], "children")
    assert sweep["background"], "the sweep is a background callback"
    end_id = _end_id(server)
    body = callback_body(sweep, _sweep_values(11), [(SWEEP["run"], "n_clicks")])
    # requests.post without a session: a new TCP connection for every request
    r = requests.post(server.url + CALLBACK_PATH, params={"endId": end_id}, json=body, timeout=10)
    assert r.status_code == 200, r.text[:300]
    handles = r.json()
    assert {"cacheKey", "job"} <= set(handles), handles
    poll = {**body, "inputs": [{**i, "value": None} for i in body["inputs"]],
            "state": [{**s, "value": None} for s in body["state"]]}  # as the renderer polls
    params = {"endId": end_id, "cacheKey": handles["cacheKey"], "job": handles["job"]}
    deadline, polls, progress, result = time.monotonic() + TIMEOUT, 0, [], None
    while time.monotonic() < deadline:
        answer = requests.post(server.url + CALLBACK_PATH, params=params, json=poll, timeout=10)
        polls += 1
        assert answer.status_code in (200, 204), (answer.status_code, answer.text[:300])
        data = answer.json() if answer.status_code == 200 else {}
        if "progress" in data:
            progress.append(data["progress"])
        if "response" in data:
            result = data["response"]
            break
        time.sleep(0.1)
    assert result is not None, f"no result after {polls} polls; log:\n{server.log_text()[-3000:]}"
    assert result[SWEEP["status"]]["children"].startswith("11 delays")
    assert result[SWEEP["graph"]]["figure"]["data"], "the sweep figure has traces"
    pids = _worker_pids(server, "cacheKey=")
    print(f"\nsweep: {polls} polls answered by workers {dict(pids)}; progress seen {len(progress)}x")
    assert sum(pids.values()) >= polls


# -- nothing is written outside WGC_CACHE_DIR ------------------------------------------------
def _snapshot(folder):
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in folder.rglob("*") if p.is_file()}


def test_no_files_written_outside_the_cache(tmp_path):
    """The image's files in a folder that also is HOME, TMPDIR and the working directory;
    after pages, callbacks and a background job, only WGC_CACHE_DIR has new files."""
    box = tmp_path / "box"
    app_dir, home, tmp = box / "app", box / "home", box / "tmp"
    for folder in (app_dir, home, tmp):
        folder.mkdir(parents=True)
    for name in ("app.py", "gunicorn.conf.py"):  # what the Dockerfile COPYs
        shutil.copy2(ROOT / name, app_dir / name)
    for name in ("wgc", "pages", "assets"):
        shutil.copytree(ROOT / name, app_dir / name,
                        ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    before = _snapshot(box)
    with dockerfile_server(tmp_path, cwd=app_dir, HOME=str(home), TMPDIR=str(tmp),
                           WGC_CACHE_DIR=str(cache)) as running:
        for path in ("/", "/method", "/sweep", "/_dash-layout", "/_dash-dependencies",
                     "/assets/style.css"):
            assert requests.get(running.url + path, timeout=10).status_code == 200
        dependencies = requests.get(running.url + "/_dash-dependencies", timeout=10).json()
        end_id = _end_id(running)
        body = callback_body(dependency_for(dependencies, SWEEP["status"], "children"),
                             _sweep_values(3), [(SWEEP["run"], "n_clicks")])
        handles = requests.post(running.url + CALLBACK_PATH, params={"endId": end_id},
                                json=body, timeout=10).json()
        params = {"endId": end_id, **handles}
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline:
            data = requests.post(running.url + CALLBACK_PATH, params=params, json=body,
                                 timeout=10)
            if data.status_code == 200 and "response" in data.json():
                break
            time.sleep(0.1)
        else:
            raise AssertionError("the sweep did not finish")
        design = dependency_for(dependencies, _ids.PD_GRAPH, "figure")
        r = requests.post(running.url + CALLBACK_PATH, params={"endId": end_id}, timeout=30,
                          json=callback_body(design, {}, []))
        assert r.status_code == 200
    after = _snapshot(box)
    changed = sorted(name for name in after if before.get(name) != after[name])
    assert changed == [], changed
    assert any(cache.rglob("*")), "the background job used the cache folder"
    assert not list(box.rglob("__pycache__"))
    assert os.listdir(tmp) == [] and os.listdir(home) == []
