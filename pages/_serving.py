"""Production settings of the Flask server under the Dash app: the request-body cap,
security headers (with a Content-Security-Policy Dash and Plotly run under) and an error
handler that never puts a traceback in a response.

``install(app)`` is called once by ``app.py``. The CSP allows exactly the app's inline
scripts (Dash's bootstrap and the clientside callbacks, Dash Pages' own included) by hash;
they are all known once Dash has set itself up on the first request, so the policy is
computed then.
"""

from __future__ import annotations

import logging
import os
import traceback

from flask import jsonify, request
from werkzeug.exceptions import HTTPException

from wgc.limits import MAX_REQUEST_BYTES

__all__ = ["install", "content_security_policy", "callback_body_problem", "SECURITY_HEADERS",
           "CALLBACK_PATH"]

CALLBACK_PATH = "/_dash-update-component"
#: where our own code lives: an exception raised inside it is our bug (500), one raised
#: only in Dash's request parsing is a malformed request (400)
_OWN_DIRS = tuple(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), d)
                  + os.sep for d in ("pages", "wgc"))

SECURITY_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "same-origin",
    "Cross-Origin-Opener-Policy": "same-origin",
}

_log = logging.getLogger("wgc.serving")


def content_security_policy(script_hashes) -> str:
    """The CSP of every response. Scripts: our own origin plus Dash's inline bootstrap and
    clientside callbacks by hash (no 'unsafe-inline', no 'unsafe-eval': the browser test
    shows Dash, dcc and Plotly's heatmap and scatter traces need neither). Styles need
    'unsafe-inline': Plotly and React set style attributes and insert <style> elements."""
    directives = {
        "default-src": ["'self'"],
        "script-src": ["'self'", *script_hashes],
        "style-src": ["'self'", "'unsafe-inline'"],
        "img-src": ["'self'", "data:", "blob:"],
        "font-src": ["'self'", "data:"],
        "connect-src": ["'self'"],
        "object-src": ["'none'"],
        "base-uri": ["'self'"],
        "form-action": ["'self'"],
        "frame-ancestors": ["'none'"],
    }
    return "; ".join(f"{name} {' '.join(values)}" for name, values in directives.items())


def install(app) -> None:
    """Cap request bodies, add the security headers, answer errors without tracebacks."""
    server = app.server
    server.config["MAX_CONTENT_LENGTH"] = MAX_REQUEST_BYTES
    server.config["DEBUG"] = False
    policy = []  # computed once, after Dash's first-request setup added its inline scripts

    @server.before_request
    def _refuse_encoded_bodies():
        # No callback here opts into compressed payloads, so a gzip body is never the
        # browser's; refusing it keeps a small compressed body from expanding in memory.
        if request.path == CALLBACK_PATH and request.headers.get(
                "Content-Encoding", "identity").strip().lower() != "identity":
            return jsonify(error="compressed request bodies are not accepted"), 415
        if request.path == CALLBACK_PATH and request.method == "POST":
            problem = callback_body_problem(request.get_json(silent=True))
            if problem:
                return jsonify(error=f"malformed callback request: {problem}"), 400
        return None

    @server.after_request
    def _headers(response):
        for name, value in SECURITY_HEADERS.items():
            response.headers.setdefault(name, value)
        if not policy:
            policy.append(content_security_policy(app.csp_hashes()))
        response.headers.setdefault("Content-Security-Policy", policy[0])
        return response

    @server.errorhandler(HTTPException)
    def _http_error(error):
        if error.code is None or error.code < 400:  # routing redirects stay redirects
            return error
        # 404, 405, 413, ...: a short JSON message instead of Werkzeug's HTML page
        return jsonify(error=error.description or error.name), error.code

    @server.errorhandler(Exception)
    def _unexpected(error):
        where = request.path
        if where == CALLBACK_PATH and not _raised_in_own_code(error):
            # e.g. a body without "inputs" or "output": Dash's parsing fails, not ours
            _log.warning("refused malformed callback request: %s: %.200s",
                         type(error).__name__, error)
            return jsonify(error="malformed callback request"), 400
        _log.error("unexpected error on %s: %s", where,
                   "".join(traceback.format_exception(error)).rstrip())
        return jsonify(error="internal error"), 500


def callback_body_problem(body) -> str | None:
    """What is wrong with the shape of a callback request, or None. Dash trusts the shape
    (e.g. ``ctx.triggered_id`` splits every ``changedPropIds`` entry as a string), so a
    body the renderer would never send is refused here, before any callback runs."""
    if not isinstance(body, dict):
        return "the body must be a JSON object"
    if not isinstance(body.get("output"), str):
        return '"output" must be a string'
    if not isinstance(body.get("outputs"), (dict, list)):
        return '"outputs" must be an object or a list'
    for key in ("inputs", "state"):
        items = body.get(key, [])
        if not isinstance(items, list):
            return f'"{key}" must be a list'
        # pattern-matching inputs come as lists of such objects
        flat = [x for item in items for x in (item if isinstance(item, list) else [item])]
        if not all(isinstance(x, dict) and "id" in x and isinstance(x.get("property"), str)
                   for x in flat):
            return f'every entry of "{key}" needs an "id" and a "property"'
    changed = body.get("changedPropIds", [])
    if not (isinstance(changed, list) and all(isinstance(x, str) for x in changed)):
        return '"changedPropIds" must be a list of strings'
    return None


def _raised_in_own_code(error: BaseException) -> bool:
    frames = traceback.extract_tb(error.__traceback__)
    return any(frame.filename.startswith(_OWN_DIRS) for frame in frames)
