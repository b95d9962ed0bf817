"""Helpers of the serving tests: the Dockerfile's CMD and ENV (parsed, not retyped), the
server they start on loopback, and callback requests built the way dash-renderer builds
them (from ``/_dash-dependencies``, the same map the browser reads)."""

from __future__ import annotations

import contextlib
import html
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent
CALLBACK_PATH = "/_dash-update-component"


# -- the Dockerfile ----------------------------------------------------------------------------
def dockerfile_cmd() -> list[str]:
    """The final stage's CMD (exec form), parsed from the Dockerfile, not retyped."""
    cmd = None
    for line in (ROOT / "Dockerfile").read_text().splitlines():
        if line.startswith("CMD "):
            cmd = json.loads(line[4:])
    assert cmd, "no exec-form CMD in the Dockerfile"
    return cmd


def dockerfile_env() -> dict:
    env, lines, collecting = {}, (ROOT / "Dockerfile").read_text().splitlines(), False
    text = ""
    for line in lines:
        if line.startswith("ENV ") or collecting:
            text += " " + line.removeprefix("ENV ").rstrip("\\")
            collecting = line.endswith("\\")
            if not collecting:
                for pair in text.split():
                    if "=" in pair:
                        k, v = pair.split("=", 1)
                        env[k] = v
                text = ""
    return env


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(url: str, seconds: float = 60, proc: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the server exited with status {proc.returncode}")
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.3)
    raise AssertionError(f"{url} did not answer within {seconds} s")


# -- the server ---------------------------------------------------------------------------------
@dataclass
class Server:
    url: str
    port: int
    proc: subprocess.Popen  # the gunicorn master
    log: Path

    def log_text(self) -> str:
        return self.log.read_text(errors="replace")


@contextlib.contextmanager
def dockerfile_server(tmp_path: Path, *, cwd: Path = ROOT, **overrides):
    """The image's CMD with the image's ENV, run in the project's environment on loopback
    (``overrides``: more environment, e.g. ``WORKERS="3"``). Output goes to a log file,
    so a chatty server never blocks on a full pipe; the process group is ended on exit."""
    port = free_port()
    env = {**os.environ, **dockerfile_env(), "HOST": "127.0.0.1", "PORT": str(port),
           "WGC_CACHE_DIR": str(tmp_path / "cache"), "HOME": str(tmp_path),
           "PATH": f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}", **overrides}
    log = tmp_path / "server.log"
    with open(log, "wb") as out:
        proc = subprocess.Popen(dockerfile_cmd(), cwd=cwd, env=env, stdout=out,
                                stderr=subprocess.STDOUT, start_new_session=True)
    try:
        wait_for(f"http://127.0.0.1:{port}/healthz", proc=proc)
        yield Server(f"http://127.0.0.1:{port}", port, proc, log)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


# -- callback requests, as dash-renderer sends them -------------------------------------------
def page_end_id(page_html: str) -> str:
    """The signed per-page-load token in ``_dash-config``; the renderer echoes it as
    ``?endId=`` on every callback request (background jobs are bound to it)."""
    found = re.search(r'<script id="_dash-config" type="application/json">(.*?)</script>',
                      page_html, re.S)
    assert found, "no _dash-config in the page"
    return json.loads(html.unescape(found.group(1)))["end_id"]


def outputs_of(output: str) -> list[dict]:
    parts = output[2:-2].split("...") if output.startswith("..") else [output]
    return [dict(zip(("id", "property"), part.rsplit(".", 1))) for part in parts]


def callback_body(dependency: dict, values: dict, changed: list) -> dict:
    """The JSON body of one callback request: ``values`` maps ``(id, property)`` to the
    value on the page (missing: null), ``changed`` lists the ``(id, property)`` that fired."""
    output = dependency["output"]
    outputs = outputs_of(output)

    def filled(items):
        return [{"id": i["id"], "property": i["property"],
                 "value": values.get((i["id"], i["property"]))} for i in items]

    changed_ids = [f"{i}.{p}" for i, p in changed]
    body = {"output": output, "outputs": outputs if output.startswith("..") else outputs[0],
            "inputs": filled(dependency["inputs"]), "changedPropIds": changed_ids,
            "parsedChangedPropsIds": changed_ids}
    if dependency["state"]:
        body["state"] = filled(dependency["state"])
    return body


def dependency_for(dependencies: list, output_id: str, prop: str) -> dict:
    """The callback whose outputs include ``output_id.prop``."""
    for dependency in dependencies:
        if {"id": output_id, "property": prop} in outputs_of(dependency["output"]):
            return dependency
    raise AssertionError(f"no callback writes {output_id}.{prop}")
