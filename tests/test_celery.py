"""The sweep on Celery: a real redis-server (Debian's package) and a Celery worker on
loopback, the app run as the Dockerfile's CMD with the same REDIS_URL, a real browser.
Every process is started in its own session and its group is killed at the end."""

import os
import shutil
import signal
import subprocess
import time

import pytest

import sweep_ui as ui
from dash import CeleryManager as MANAGER_CLASS
from pages.sweep import IDS
from _serve import ROOT, VENV_BIN, dockerfile_cmd, dockerfile_env, free_port, wait_for

redis = pytest.importorskip("redis")
REDIS_SERVER = shutil.which("redis-server") or "/usr/bin/redis-server"
pytestmark = pytest.mark.skipif(not os.access(REDIS_SERVER, os.X_OK),
                                reason="redis-server not installed (.ci/run installs it)")


def _start(cmd, env, cwd, log):
    return subprocess.Popen(cmd, cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)


def _stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
            return
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # stragglers of the group (pool children)
    except ProcessLookupError:
        pass
    proc.wait(timeout=15)


class Stack:
    """redis, a Celery worker and the web app, all on 127.0.0.1, with their logs."""

    def __init__(self, tmp_path):
        self.tmp = tmp_path
        self.procs = {}
        self.logs = {}

    def start(self, name, cmd, env):
        self.logs[name] = self.tmp / f"{name}.log"
        self.procs[name] = _start(cmd, env, ROOT, self.logs[name].open("wb"))

    def alive(self):
        for name, proc in self.procs.items():
            if proc.poll() is not None:
                raise AssertionError(f"{name} exited with {proc.returncode}:\n{self.log(name)}")

    def log(self, name):
        return self.logs[name].read_text(errors="replace")[-4000:]

    def stop(self):
        for name in reversed(list(self.procs)):
            _stop(self.procs[name])


@pytest.fixture
def stack(tmp_path):
    """Yields ``(stack, redis_url, app_url)``; redis, worker and app are stopped at the end."""
    s = Stack(tmp_path)
    try:
        port = free_port()
        (tmp_path / "redis").mkdir()
        s.start("redis", [REDIS_SERVER, "--port", str(port), "--bind", "127.0.0.1",
                          "--save", "", "--appendonly", "no", "--dir", str(tmp_path / "redis"),
                          "--daemonize", "no", "--loglevel", "warning"], dict(os.environ))
        url = f"redis://127.0.0.1:{port}/0"
        client = redis.Redis.from_url(url, socket_timeout=2)
        end = time.monotonic() + 20
        while True:
            try:
                client.ping()
                break
            except redis.ConnectionError:
                s.alive()
                assert time.monotonic() < end, s.log("redis")
                time.sleep(0.1)

        env = {**os.environ, **dockerfile_env(), "REDIS_URL": url, "HOME": str(tmp_path),
               "WGC_CACHE_DIR": str(tmp_path / "cache"),
               "PATH": f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
        env.pop("DASH_SECRET_KEY", None)
        # prefork with one child: cancel (revoke with terminate) can stop a running sweep
        s.start("worker", [str(VENV_BIN / "celery"), "-A", "app:celery_app", "worker",
                           "--pool=prefork", "--concurrency=1", "--loglevel=warning",
                           "--without-gossip", "--without-mingle", "--without-heartbeat"], env)
        web_port = free_port()
        s.start("web", dockerfile_cmd(), {**env, "HOST": "127.0.0.1", "PORT": str(web_port)})
        try:
            wait_for(f"http://127.0.0.1:{web_port}/healthz", seconds=60)
        except AssertionError:
            raise AssertionError(s.log("web")) from None
        s.alive()
        yield s, url, f"http://127.0.0.1:{web_port}"
    finally:
        s.stop()


def test_a_sweep_runs_on_a_celery_worker(stack, dash_br):
    s, url, app_url = stack
    ui.open_sweep(dash_br, app_url)
    ui.set_inputs(dash_br, tau_min=0.08, tau_max=0.12, steps=9)
    ui.run(dash_br)
    ui.assert_shows(dash_br, 0.08, 0.12, 9, alive=s.alive)
    assert "stay stable for tau in" in dash_br.find_element(f"#{IDS['interval']}").text
    assert ui.progress(dash_br) == (9.0, 9.0)
    # it was the worker that ran it: Celery's own record of the task is in Redis
    client = redis.Redis.from_url(url)
    metas = [client.get(k) for k in client.scan_iter("celery-task-meta-*")]
    assert any(b'"SUCCESS"' in m for m in metas), metas
    # the secret that signs the job handles, shared by the gunicorn workers through Redis,
    # does not expire with the results (a worker started later would sign with another one)
    key = MANAGER_CLASS.SIGNING_SECRET_KEY
    assert client.get(key) and client.ttl(key) == -1, client.ttl(key)
    assert dash_br.get_logs() == []


def test_cancel_terminates_the_celery_task(stack, dash_br):
    s, url, app_url = stack
    ui.open_sweep(dash_br, app_url)
    ui.set_inputs(dash_br, tau_min=0.0, tau_max=0.3, steps=201)
    ui.run(dash_br)
    end = time.monotonic() + ui.TIMEOUT
    while time.monotonic() < end:
        value, top = ui.progress(dash_br)
        if top == 201 and value >= 5:
            break
        s.alive()
        time.sleep(0.05)
    assert top == 201 and 5 <= value < 201, (value, top, s.log("worker"))
    dash_br.find_element(f"#{IDS['cancel']}").click()
    dash_br.wait_for_element(f"#{IDS['run']}:not([disabled])", timeout=ui.TIMEOUT)
    assert ui.disabled(dash_br, "cancel")
    # the worker killed the task: Celery records it as REVOKED
    client = redis.Redis.from_url(url)
    end = time.monotonic() + 20
    while time.monotonic() < end:
        metas = [client.get(k) for k in client.scan_iter("celery-task-meta-*")]
        if any(b'"REVOKED"' in m for m in metas):
            break
        time.sleep(0.2)
    assert any(b'"REVOKED"' in m for m in metas), (metas, s.log("worker"))
    assert "delays" not in ui.status(dash_br)
    # and the one worker process is free again: a short sweep finishes
    ui.set_inputs(dash_br, tau_min=0.09, tau_max=0.11, steps=3)
    ui.run(dash_br)
    ui.assert_shows(dash_br, 0.09, 0.11, 3, alive=s.alive)
