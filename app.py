"""The WGC dashboard: the Dash shell. The pages live in pages/, the numbers in wgc/.

Serve with ``python app.py`` (HOST, PORT from the environment, DEBUG=1 for debug mode) or,
in production, ``gunicorn app:server`` (gunicorn.conf.py; the Dockerfile's CMD). Production
settings (body cap, security headers, no tracebacks in responses) are in pages/_serving.py.
With REDIS_URL set, the background jobs run on Celery workers started as
``celery -A app:celery_app worker`` (same code, same REDIS_URL).
"""

import os

import dash
from dash import Input, Output, dcc, html

from pages import _ids, _serving

app = dash.Dash(__name__, use_pages=True, title="WGC dashboard",
                meta_tags=[{"name": "viewport", "content": "width=device-width, initial-scale=1"}])
server = app.server


def __getattr__(name):
    """``app.celery_app``, the Celery app of the sweep jobs (``celery -A app:celery_app
    worker``): it exists only with REDIS_URL set; without it the jobs run in Diskcache."""
    if name == "celery_app":
        from pages._background import celery_app

        if celery_app is None:
            raise RuntimeError("app.celery_app needs REDIS_URL (e.g. redis://127.0.0.1:6379/0) "
                               "in the environment, the same for the workers and the web app")
        return celery_app
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@server.route("/healthz")
def healthz():
    """Cheap liveness probe for the container's HEALTHCHECK."""
    return {"status": "ok"}


def _nav():
    links = []
    for page in dash.page_registry.values():
        link_id = _ids.NAV_LINK.get(page["path"], f"nav-{page['module'].split('.')[-1]}")
        links.append(dcc.Link(page["name"], href=page["relative_path"], id=link_id,
                              className="nav-link"))
    return html.Nav([html.Span("WGC dashboard", className="brand"),
                     html.Span("PI-PD design for a time-delayed active quarter car",
                               className="tagline"), *links], id=_ids.NAV, className="nav")


app.layout = html.Div([
    # app-wide: the design page's last query, so "Design" in the menu returns to that view
    dcc.Store(id=_ids.LAST_QUERY, storage_type="session"),
    _nav(),
    html.Div(dash.page_container, className="page"),
])

app.clientside_callback(
    "function (query) { return '/' + (query || ''); }",
    Output(_ids.NAV_DESIGN, "href"),
    Input(_ids.LAST_QUERY, "data"),
)

# the sweep studies the design page's current car and delay (its layout reads the query)
app.clientside_callback(
    "function (query) { return '/sweep' + (query || ''); }",
    Output(_ids.NAV_SWEEP, "href"),
    Input(_ids.LAST_QUERY, "data"),
)

# after every inline script: the CSP allows exactly these by hash
_serving.install(app)

if __name__ == "__main__":
    app.run(host=os.environ.get("HOST", "127.0.0.1"), port=int(os.environ.get("PORT", "8050")),
            debug=os.environ.get("DEBUG", "") == "1")
