"""A classroom on loopback: 16 simulated students against the server the Dockerfile's CMD
starts, each repeatedly changing a model input and clicking a plane, with the requests
the browser sends (the design page's ``refresh``: the click's selection and the URL's echo
stay in the browser). Bounded (LOAD_SECONDS of load) and stops by itself. Prints
requests, errors and latencies; asserts zero errors. A second run kills one worker
mid-test."""

from __future__ import annotations

import random
import signal
import statistics
import threading
import time

import psutil
import pytest
import requests

import app  # noqa: F401  (registers the pages)
from _serve import CALLBACK_PATH, callback_body, dependency_for, dockerfile_server, page_end_id
from pages import _ids
from pages._state import DEFAULT_STATE, NUMERIC_FIELDS

USERS = 16
LOAD_SECONDS = 20.0
#: a student tries a handful of body masses and clicks near the design point
MASSES = ("330", "338", "345", "350")
KF_RANGE, KD_RANGE = (-1900.0, -1500.0), (-1600.0, -1250.0)


class Student(threading.Thread):
    """One browser tab: its own connection pool, end_id and page state."""

    def __init__(self, url, dependencies, stop, seed):
        super().__init__(daemon=True)
        self.url, self.stop, self.random = url, stop, random.Random(seed)
        self.refresh = dependency_for(dependencies, _ids.PD_GRAPH, "figure")
        self.fields = {f.name: DEFAULT_STATE[f.name] for f in NUMERIC_FIELDS}
        self.fields.update(center="eq12", road="C")
        self.selection, self.search, self.drawn = {"pd": None, "pi": None}, "", None
        self.latencies, self.failures = [], []  # failures: (time, what)
        self.last_ok = 0.0

    def _values(self, extra=None):
        values = {(_ids.FIELD.get(name, {"center": _ids.CENTER, "road": _ids.ROAD}.get(name)),
                   "value"): value for name, value in self.fields.items()}
        values.update({(_ids.SELECTION, "data"): self.selection, (_ids.URL, "search"): self.search,
                       (_ids.DRAWN, "data"): self.drawn, (_ids.LAST_QUERY, "data"): self.search})
        values.update(extra or {})
        return values

    def _post(self, dependency, values, changed):
        start = time.monotonic()
        try:
            r = self.session.post(self.url + CALLBACK_PATH, params={"endId": self.end_id},
                                  json=callback_body(dependency, values, changed), timeout=30)
        except requests.RequestException as exc:
            self.failures.append((start, type(exc).__name__))
            return None
        if r.status_code not in (200, 204):
            self.failures.append((start, f"HTTP {r.status_code}"))
            return None
        self.last_ok = time.monotonic()
        self.latencies.append(self.last_ok - start)
        return r.json()["response"] if r.status_code == 200 else {}

    def _refreshed(self, answer):
        if answer:
            self.drawn = answer.get(_ids.DRAWN, {}).get("data", self.drawn)
            self.search = answer.get(_ids.LAST_QUERY, {}).get("data", self.search)

    def run(self):
        try:
            self._browse()
        except Exception as exc:  # a broken student is a failure, not a silent thread death
            self.failures.append((time.monotonic(), repr(exc)))

    def _browse(self):
        self.session = requests.Session()
        try:
            self.end_id = page_end_id(self.session.get(self.url + "/", timeout=30).text)
        except requests.RequestException as exc:
            self.failures.append((time.monotonic(), type(exc).__name__))
            return
        self._refreshed(self._post(self.refresh, self._values(), []))
        while not self.stop.is_set():
            # a new body mass typed into its field: refresh fires
            self.fields["m1"] = self.random.choice(MASSES)
            changed = [(_ids.FIELD["m1"], "value")]
            self._refreshed(self._post(self.refresh, self._values(), changed))
            # a click on the PD plane: the browser sets the selection (design.
            # CLICK_TO_SELECTION), then refresh runs with it
            self.selection = {"pd": {"kf": self.random.uniform(*KF_RANGE),
                                     "kd": self.random.uniform(*KD_RANGE), "source": "clicked"},
                              "pi": None}
            self._refreshed(self._post(self.refresh, self._values(), [(_ids.SELECTION, "data")]))


def _classroom(server, seconds, during=None):
    """Run USERS students for ``seconds``; ``during(elapsed)`` is called every 0.1 s."""
    dependencies = requests.get(server.url + "/_dash-dependencies", timeout=10).json()
    stop = threading.Event()
    students = [Student(server.url, dependencies, stop, seed) for seed in range(USERS)]
    start = time.monotonic()
    for student in students:
        student.start()
    while time.monotonic() - start < seconds:
        if during:
            during(time.monotonic() - start)
        time.sleep(0.1)
    stop.set()
    for student in students:
        student.join(timeout=40)
    assert not any(s.is_alive() for s in students), "a student did not stop"
    return students, time.monotonic() - start


def _report(label, students, elapsed):
    latencies = sorted(x for s in students for x in s.latencies)
    failures = [f for s in students for f in s.failures]
    median = statistics.median(latencies)
    p95 = latencies[int(0.95 * (len(latencies) - 1))]
    print(f"\n{label}: {USERS} users, {elapsed:.1f} s: {len(latencies)} requests served "
          f"({len(latencies) / elapsed:.0f}/s), {len(failures)} errors, "
          f"median {1e3 * median:.0f} ms, p95 {1e3 * p95:.0f} ms")
    return latencies, failures, p95


def test_sixteen_students(tmp_path):
    with dockerfile_server(tmp_path) as server:
        students, elapsed = _classroom(server, LOAD_SECONDS)
        assert server.proc.poll() is None
    latencies, failures, p95 = _report("load", students, elapsed)
    assert failures == []
    assert all(s.latencies for s in students), "every student was served"
    assert p95 < 20.0  # a sanity bound only; the figure to watch is printed


def _workers(master):
    return {child.pid for child in psutil.Process(master).children()
            if "gunicorn" in " ".join(child.cmdline())}


def _busiest(workers, port):
    """The worker holding the most student connections (gthread workers take connections
    unevenly; killing an idle one would prove nothing)."""
    def held(pid):
        return sum(c.status == psutil.CONN_ESTABLISHED and c.laddr.port == port
                   for c in psutil.Process(pid).net_connections("tcp"))
    return max(sorted(workers), key=held), {pid: held(pid) for pid in workers}


def test_a_killed_worker_is_replaced(tmp_path):
    with dockerfile_server(tmp_path) as server:
        before = _workers(server.proc.pid)
        assert len(before) == 2, before
        killed = {}

        def kill_one(elapsed):
            if not killed and elapsed > LOAD_SECONDS / 3:
                victim, held = _busiest(before, server.port)
                psutil.Process(victim).send_signal(signal.SIGKILL)
                killed.update(pid=victim, at=time.monotonic(), held=held)

        students, elapsed = _classroom(server, LOAD_SECONDS, kill_one)
        after = _workers(server.proc.pid)
        assert killed and killed["pid"] not in after and len(after) == len(before), after
    _, failures, _ = _report("worker killed", students, elapsed)
    # only what was on the killed worker fails: requests in flight there (and connections
    # it held open), around the moment of the kill; at most one per student
    late = [(at - killed["at"], what) for at, what in failures if not -5 < at - killed["at"] < 5]
    print(f"worker {killed['pid']} killed (connections held: {killed['held']}): "
          f"{len(failures)} requests failed in flight "
          f"({sorted({what for _, what in failures})}); the master started a new worker")
    assert late == []
    assert all(len(s.failures) <= 1 for s in students), [s.failures for s in students]
    assert all(s.last_ok > killed["at"] + 5 for s in students), "every student is served again"
