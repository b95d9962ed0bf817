"""HTML builders of the design page (readout, RMS table, banner): like the figure
builders they take results and compute nothing."""

from __future__ import annotations

from dash import html

from ._figures import CENTRE_STYLE
from ._state import format_gain

__all__ = ["rms_table", "readout", "banner", "omega_hints", "shown_gains", "verdict_text",
           "RMS_ROWS", "optimum_note", "comparison_table", "COMPARED_OUTPUTS"]

#: (output, label, unit, factor to that unit) of the RMS table
RMS_ROWS = (
    ("body_displacement", "body z1", "mm", 1e3),
    ("body_acceleration", "body z1''", "m/s²", 1.0),
    ("suspension_deflection", "suspension z1 - z2", "mm", 1e3),
    ("tire_deflection", "tire z2 - h", "mm", 1e3),
    ("actuator_force", "actuator fu", "N", 1.0),
)
SOURCE_TEXT = {"clicked": "clicked on the plane", "typed": "typed",
               "optimum": "the optimum (least RMS body acceleration)"}


def verdict_text(report) -> str:
    if report is None:
        return "not available"
    if report.stable:
        return f"stable (spectral abscissa {report.spectral_abscissa:.4g} 1/s)"
    roots = report.rhp_roots
    return (f"NOT stable: {roots} root{'s' if roots != 1 else ''} in the right half-plane "
            f"(spectral abscissa {report.spectral_abscissa:+.4g} 1/s)")


def _source(view, center_rule: str) -> str:
    if view is None:
        return "-"
    if view.source == "wgc":
        return f"centre: {CENTRE_STYLE.get(center_rule, (None, None, center_rule))[2]}"
    return SOURCE_TEXT.get(view.source, view.source)


def _verdict_span(report):
    ok = report is not None and report.stable
    return html.Span(("✔ " if ok else "✘ ") + verdict_text(report),
                     className="verdict-ok" if ok else "verdict-bad")


def readout(result) -> html.Div:
    """The four gains, where they came from, the verdict of each stage, the decay rate of
    the full loop, and every centre with its verdict."""
    center = result.inputs.center
    pd, pi = result.pd, result.pi
    rows = [html.Tr([html.Th("gains"), html.Th("value"), html.Th("from")])]
    names = ("kf", "kd", "kp", "ki")
    values = result.gains if result.gains is not None else (*pd.selected, None, None)
    for i, name in enumerate(names):
        view = pd if i < 2 else pi
        source = _source(view, center) if (i < 2 or pi is not None) else (
            SOURCE_TEXT.get((result.state.get("pi") or {}).get("source"), "-"))
        rows.append(html.Tr([html.Td(name), html.Td(format_gain(values[i]) if values[i] is not None
                                                    else "-", id=f"readout-{name}"),
                             html.Td(source)]))
    loop = result.loop
    decay = (f"decay rate {-loop.spectral_abscissa:.4g} 1/s "
             f"(time constant {-1 / loop.spectral_abscissa:.3g} s)"
             if loop is not None and loop.stable and loop.spectral_abscissa < 0 else "")
    items = [
        html.Table(rows, className="gain-table"),
        html.P(["Inner loop (PD): ", _verdict_span(pd.verdict)]),
        html.P(["Full loop (PI-PD): ",
                _verdict_span(loop) if loop is not None else
                html.Span("✘ no PI gains: " + (result.pi_error or ""), className="verdict-bad")]),
    ]
    if decay:
        items.append(html.P(decay, className="decay"))
    for title, view, first, second in (("PD centres", pd, "kf", "kd"), ("PI centres", pi, "kp", "ki")):
        if view is None:
            continue
        lines = []
        for rule, gains in view.stage.centers.items():
            if gains is None or rule not in view.centre_verdicts:
                continue
            ok = bool(view.centre_verdicts[rule].stable)
            label = CENTRE_STYLE.get(rule, (None, None, rule))[2]
            lines.append(html.Li([
                html.B(label + (" (chosen)" if rule == view.stage.center else "")), ": ",
                f"{first} = {format_gain(gains[0])}, {second} = {format_gain(gains[1])} ",
                html.Span("✔ stabilising" if ok else "✘ NOT stabilising",
                          className="verdict-ok" if ok else "verdict-bad")]))
        items.append(html.Details([html.Summary(title), html.Ul(lines)], open=True))
    return html.Div(items)


def banner(result):
    """A clear warning when the selected gains do not stabilise the loop (else nothing)."""
    if result.stable:
        return None
    if result.loop is None:
        why = "there are no PI gains for these PD gains (" + (result.pi_error or "") + ")"
    elif not result.pd.verdict.stable:
        why = (f"the inner PD loop is unstable ({result.pd.verdict.rhp_roots} roots in the "
               f"right half-plane)")
    else:
        why = f"the full loop has {result.loop.rhp_roots} roots in the right half-plane"
    return [html.Strong("⚠ Unstable choice: "), f"{why}. The active response is not drawn. ",
            "Click inside the shaded stable set, or use “Back to WGC”."]


def rms_table(sim, *, show_active: bool):
    """RMS of each output, passive vs. active, and the improvement in percent."""
    if sim is None:
        return html.P("No simulation.")
    header = html.Tr([html.Th("output"), html.Th("unit"), html.Th("passive"),
                      html.Th("active"), html.Th("better by")])
    rows = [header]
    for name, label, unit, factor in RMS_ROWS:
        passive = (sim.rms["passive"] or {}).get(name)
        active = (sim.rms["active"] or {}).get(name) if show_active else None
        improvement = (sim.improvement_pct or {}).get(name) if show_active else None
        rows.append(html.Tr([
            html.Td(label), html.Td(unit),
            html.Td("-" if passive is None else f"{passive * factor:.4g}"),
            html.Td("-" if active is None else f"{active * factor:.4g}"),
            html.Td("-" if improvement is None else f"{improvement:+.1f} %"),
        ], id=f"rms-{name}"))
    return html.Table(rows, className="rms-table")


def omega_hints(result) -> dict:
    """What each omega_max field means right now (the automatic value when left on auto)."""
    hints = {}
    for field, view in (("pd_omega_max", result.pd), ("pi_omega_max", result.pi)):
        if view is None:
            hints[field] = ""
        else:
            stage = view.stage
            kind = "auto" if stage.omega_max_auto else "used"
            hints[field] = f"{kind}: {stage.omega_max:.4g} rad/s, m = {len(stage.omega)} points"
    return hints


def shown_gains(result) -> dict:
    """The gains as written into the gain inputs."""
    values = result.gains if result.gains is not None else (*result.pd.selected, None, None)
    return {name: ("" if v is None else format_gain(v))
            for name, v in zip(("kf", "kd", "kp", "ki"), values)}


# -- the optimum and the candidates (issue 8) -------------------------------------------------
def _percent(improvement: dict | None, name: str) -> str:
    value = (improvement or {}).get(name)
    return "-" if value is None else f"{value:+.1f} %"


def optimum_note(shown: dict | None, stored: dict | None):
    """What the page says about the optimum: its gains and key numbers when ``shown`` (it
    belongs to the inputs on screen), that it is stale when only ``stored``, else how to
    get one."""
    if shown is None:
        if stored:
            return html.P("The last optimum was computed for other inputs (model, tau or "
                          "road): press “Optimise” again.", className="verdict-bad")
        return html.P("“Optimise” searches the gains of least RMS body acceleration in the "
                      "exact stable set (kf held at the WGC's: the loop sees kf + kp only).",
                      className="note")
    gains = ", ".join(f"{name} = {format_gain(shown[name])}" for name in ("kf", "kd", "kp", "ki"))
    if not shown["stable"]:
        return html.P(f"The optimiser found no stabilising gains ({gains}).",
                      className="verdict-bad")
    start = _percent(shown.get("start_improvement_pct"), "body_acceleration")
    limits = ("every constraint met" if shown["feasible"] else
              "NOT every constraint met (the least infeasible point)")
    return html.P([
        html.B("Optimum: "), f"{gains}; spectral abscissa {shown['spectral_abscissa']:.4g} 1/s "
        f"(limit {-shown['sigma_min']:g}); body acceleration better by "
        f"{_percent(shown['improvement_pct'], 'body_acceleration')} (WGC: {start}); {limits}. "
        f"{shown['iterations']} iterations, {shown['evaluations']} evaluations, "
        f"{shown['seconds']:.1f} s."], id="optimum-summary")


#: the outputs whose improvement the comparison lists (``wgc.simulate.IMPROVED_OUTPUTS``)
COMPARED_OUTPUTS = RMS_ROWS[:4]
#: short names of the candidates (the core's labels go into the tooltips)
_CANDIDATE_TEXT = {**{rule: style[2] for rule, style in CENTRE_STYLE.items()},
                   "fastest-decay": "fastest decay", "optimum": "optimum",
                   "user": "your gains"}


def comparison_table(rows: list[dict], *, caption: str = ""):
    """One row per candidate of ``_compute.comparison``: the four gains, stability, the
    spectral abscissa and the improvement of each plant output; a candidate that does not
    stabilise says so instead of numbers."""
    header = html.Tr([html.Th("candidate"), *[html.Th(n) for n in ("kf", "kd", "kp", "ki")],
                      html.Th("stable"), html.Th("spectral abscissa [1/s]"),
                      *[html.Th(f"{label} better by") for _, label, _, _ in COMPARED_OUTPUTS]])
    body = [header]
    spread = 1 + len(COMPARED_OUTPUTS)
    for row in rows:
        name = row["name"]
        cells = [html.Td(_CANDIDATE_TEXT.get(name, name), title=row["label"])]
        if row["kf"] is None:
            why = "no PI gains for these PD gains" if name == "user" else "cannot be formed"
            cells += [html.Td("-") for _ in range(4)]
            cells.append(html.Td(why, colSpan=1 + spread, className="verdict-bad"))
        else:
            cells += [html.Td(format_gain(row[n])) for n in ("kf", "kd", "kp", "ki")]
            if row["stable"]:
                cells += [html.Td("✔ yes", className="verdict-ok"),
                          html.Td(f"{row['spectral_abscissa']:.4g}")]
                cells += [html.Td(_percent(row["improvement_pct"], output))
                          for output, _, _, _ in COMPARED_OUTPUTS]
            else:
                cells += [html.Td("✘ no", className="verdict-bad"),
                          html.Td("not stabilising", colSpan=spread, className="verdict-bad")]
        body.append(html.Tr(cells, id=f"compare-{name}"))
    return html.Div([html.Table(body, className="compare-table candidates-table"),
                     html.P(caption, className="note") if caption else None])
