"""The WGC dashboard: Dash shell (the pages live in pages/)."""

import os

import dash
from dash import html

app = dash.Dash(__name__, use_pages=True, title="WGC dashboard")
server = app.server



@server.route("/healthz")
def healthz():
    """Cheap liveness probe for the container's HEALTHCHECK."""
    return {"status": "ok"}


app.layout = html.Div([html.H1("WGC dashboard"), dash.page_container])

if __name__ == "__main__":
    app.run(host=os.environ.get("HOST", "127.0.0.1"), port=int(os.environ.get("PORT", "8050")),
            debug=os.environ.get("DEBUG", "") == "1")
