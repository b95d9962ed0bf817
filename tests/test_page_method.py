"""The method page: equations through MathJax, and numbers computed by the core."""

import wgc
import wgc.design
from dash import dcc, html

from app import app  # noqa: F401  (registers the pages)
from pages import _ids, method
from _dash_tree import walk as _walk



def _all_text(page) -> str:
    parts = []
    for c in _walk(page):
        if isinstance(c, str):
            parts.append(c)
        elif isinstance(getattr(c, "children", None), str):
            parts.append(c.children)
    return "\n".join(parts)


def test_equations_use_mathjax():
    page = method.layout()
    markdowns = [c for c in _walk(page) if isinstance(c, dcc.Markdown)]
    assert markdowns and all(m.mathjax for m in markdowns)
    equations = page[_ids.METHOD_EQUATIONS].children
    assert r"\Delta" not in equations  # stage 1 is in its own block
    assert "m_1\\ddot z_1" in equations and "e^{-\\tau s}" in markdowns[1].children


def test_block_diagram_is_served():
    page = method.layout()
    images = [c for c in _walk(page) if isinstance(c, html.Img)]
    assert images and images[0].src.endswith("pi-pd-loop.svg")
    response = app.server.test_client().get("/assets/pi-pd-loop.svg")
    assert response.status_code == 200 and b"<svg" in response.data


def test_numbers_are_computed_by_the_core():
    text = _all_text(method.layout())
    car = wgc.QuarterCar()
    # NOTES: omega_max = 15.8, d = 0.05 gives kd = -1420.7 (eq. 11) and kf = 5796.6 (eq. 12);
    # "as printed" (reflections on kf = 0) gives the paper's -1703
    grid = wgc.design.design(car, pd_omega_max=15.8)
    printed = wgc.design.design(car, pd_omega_max=15.8, center="printed")
    assert f"{grid.pd.gains[0]:.5g}" in text and f"{grid.pd.gains[1]:.5g}" in text
    assert f"{printed.pd.gains[0]:.5g}" == "-1703.4" and "-1703.4" in text
    # NOTES: the paper's PD gains give (kp, ki) = (5205, -20888) to 4 digits
    paper_pd = wgc.design.design(car, kf=-1703.0, kd=-1421.0)
    assert f"({paper_pd.pi.gains[0]:.5g}, {paper_pd.pi.gains[1]:.5g})" in text
    assert "5205" in text
    # the auto omega_max and the tau = 0.2 verdict (NOTES: 2 roots in the right half-plane)
    assert f"{wgc.design.design(car).pd.omega_max:.5g}" in text
    assert "NOT stabilising" in text


def test_comparison_table_explains_the_discrepancies():
    table = method.layout()[_ids.METHOD_TABLE]
    rows = table.children[1:]
    assert len(rows) >= 10
    text = _all_text(table)
    for phrase in ("reflections were taken on kf = 0", "rounding noise", "rounded up",
                   "do not give eq. 3", "garbled"):
        assert phrase in text
