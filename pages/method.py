"""Method page ("/method"): the quarter car, the PI-PD loop with its delay, the two WGC
stages with their equations, and the paper's printed numbers next to this app's, with the
discrepancies of ``shared/paper/NOTES.md`` explained. Every number here is computed by
the core when the page is built (``_compute.method_numbers``)."""

from __future__ import annotations

import dash
from dash import dcc, html

from . import _ids
from ._compute import PAPER, method_numbers

dash.register_page(__name__, path="/method", name="Method", title="WGC dashboard: method",
                   order=1)


def _g(x, digits=5) -> str:
    return f"{x:.{digits}g}"


def _poly(coefficients, digits=6) -> str:
    """A polynomial in s for MathJax, highest power first."""
    degree = len(coefficients) - 1
    terms = []
    for i, c in enumerate(coefficients):
        power = degree - i
        if abs(c) < 1e-12 * max(abs(v) for v in coefficients):
            continue
        sign = "-" if c < 0 else "+"
        mag = f"{abs(c):.{digits}g}"
        mag = "" if mag == "1" and power > 0 else mag
        var = "" if power == 0 else "s" if power == 1 else f"s^{power}"
        terms.append(f"{sign} {mag}{var}")
    text = " ".join(terms)
    return text[2:] if text.startswith("+ ") else text


def _pair(gains, names) -> str:
    return f"({names[0]}, {names[1]}) = ({_g(gains[0])}, {_g(gains[1])})"


def _verdict(stable: bool) -> str:
    return "stabilising" if stable else "NOT stabilising"


EQUATIONS = r"""
## 1. The quarter car

Two masses: the body $m_1$ (sprung) and the wheel $m_2$ (unsprung), the suspension spring
$k_1$ and damper $c_1$ between them, the tire spring $k_2$ between the wheel and the road
height $h$, and the actuator force $f_u$ between the masses:

$$m_1\ddot z_1 + c_1(\dot z_1-\dot z_2) + k_1(z_1-z_2) + f_u = 0$$

$$m_2\ddot z_2 - c_1(\dot z_1-\dot z_2) - k_1(z_1-z_2) + k_2(z_2-h) - f_u = 0$$

The paper's eq. 2 drops the damping term $-c_1(\dot z_1-\dot z_2)$, but its eq. 3 was computed
with it. The measured output is the suspension deflection $y = z_1 - z_2$, and eq. 3 is the
transfer function from $f_u$ to $y$:

$$G_p(s) = \frac{N_p(s)}{D_p(s)} = -\frac{(m_1+m_2)s^2 + k_2}{(m_1s^2+c_1s+k_1)(m_2s^2+c_1s+k_1+k_2)-(c_1s+k_1)^2},$$

numerator and denominator both divided by $m_1 m_2$.

## 2. The PI-PD loop with the delay

The actuator acts $\tau$ seconds late: $f_u(t) = u(t-\tau)$. The inner loop feeds the
deflection back through the PD controller (eq. 5, with the derivative filter $N = 100$ rad/s),
the outer loop through the PI controller (eq. 6):

$$C_{PD}(s) = \frac{N_{PD}}{D_{PD}} = \frac{(k_f + 100k_d)s + 100k_f}{s+100}, \qquad
C_{PI}(s) = \frac{N_{PI}}{D_{PI}} = \frac{k_ps + k_i}{s}, \qquad u = C_{PI}(r-y) - C_{PD}\,y,\; r = 0.$$
"""

STAGE1 = r"""
## 3. Stage 1: the PD plane $(k_f, k_d)$

The inner loop alone has the characteristic equation (eq. 7)

$$\Delta_{PD}(s) = D_p(s)D_{PD}(s) + N_p(s)N_{PD}(s)\,e^{-\tau s} = 0.$$

A root crosses the imaginary axis where $\Delta_{PD}(j\omega) = 0$. With
$e^{-j\tau\omega} = \cos\tau\omega - j\sin\tau\omega$ the real and imaginary parts
(eq. 9-10) are two equations, **linear** in $k_f$ and $k_d$, for every frequency $\omega$.
Solving them on the grid $\omega = d, 2d, \dots, \omega_{max}$ ($\omega = 0$ is singular for $k_d$)
gives the **stability boundary locus**: one point $(k_{f,j}, k_{d,j})$ per frequency.

A real root crosses at $s = 0$: $\Delta_{PD}(0) = 0$ gives the **real-root boundary**, the
vertical line $k_f = k_f^* = -D_p(0)/N_p(0)$.

The locus starts on that line and returns to it at $\omega_{max}$; the locus and the closing
segment on the line bound the region the paper uses. Its **weighted geometric centre**
takes the $m$ boundary points and their $m$ reflections $(k_f^*, k_{d,j})$ on the line
(eq. 11-12):

$$k_{d,wgc} = \frac{1}{m}\sum_{j=1}^{m} k_{d,j}, \qquad
k_{f,wgc} = \frac{1}{2m}\Big[\sum_{j=1}^{m} k_{f,j} + m\,k_f^*\Big].$$
"""

STAGE2 = r"""
## 4. Stage 2: the PI plane $(k_p, k_i)$

With the PD gains fixed, the inner loop is reduced to one block (eq. 13),

$$G(s) = \frac{N(s)}{D(s)} = \frac{N_p D_{PD}\,e^{-\tau s}}{D_pD_{PD} + N_{PD}N_p\,e^{-\tau s}},$$

and the whole loop has the characteristic equation (eq. 14 with the loop convention above)

$$\Delta(s) = s\,\big[D_pD_{PD} + N_pN_{PD}e^{-\tau s}\big] + (k_ps + k_i)\,N_pD_{PD}\,e^{-\tau s} = 0.$$

The same steps give a locus in $(k_p, k_i)$; the real-root boundary is now the horizontal
line $k_i = 0$, the reflections are $(k_{p,j}, 0)$, and the centre is
$k_{p,wgc} = \frac{1}{m}\sum k_{p,j}$, $k_{i,wgc} = \frac{1}{2m}\sum k_{i,j}$.
"""


def _display_math(markdown: str) -> str:
    """Every ``$$ ... $$`` on lines of its own, with blank lines around it: remark-math
    only renders such blocks as display equations."""
    import re

    return re.sub(r"\$\$(.+?)\$\$", lambda m: "\n\n$$\n" + m.group(1).strip() + "\n$$\n\n",
                  markdown, flags=re.S)


def _stability_text(n) -> str:
    slow_pd = n["slow"].pd
    kd_text = (f"between about {_g(n['stable_kd'][0], 4)} and {_g(n['stable_kd'][1], 4)}"
               if n["stable_kd"] else "nowhere")
    return rf"""
## 5. Which side is stable? Counted exactly, with the delay

The paper picks the stable side with random test points and a Hurwitz test. A Hurwitz test
does not apply here: with $e^{{-\tau s}}$ the characteristic equation is not a polynomial and has
infinitely many roots. This app counts the roots of the quasi-polynomial in the right
half-plane directly (it is of retarded type: the delayed part has the lower degree), without a
Padé approximation, and shades every cell of each plane that has none.

That reveals something the paper's figures do not show. Because of the delay, the same
equations give **further branches of the locus at higher frequencies** (tens to hundreds of
rad/s). They cross the plane as long, nearly horizontal curves and bound the stable set too.
At $\tau = 0.1$ s and $k_f \approx {_g(n['column_kf'], 4)}$ the loop is stable only for $k_d$
{kd_text} (to the map's cell of {_g(n['column_cell'], 3)}), although the region closed by the
first branch and the line $k_f = k_f^*$ spans $k_d$ from {_g(n['region_kd'][0], 4)} to
{_g(n['region_kd'][1], 4)}. The design page draws these branches (dotted) and the true
stable set (shaded).

The WGC points at $\tau = 0.1$ s happen to lie inside the true stable set. At $\tau = 0.2$ s
the eq. 12 point is $(k_f, k_d) = ({_g(slow_pd.gains[0])}, {_g(slow_pd.gains[1])})$ and it is
**{_verdict(n['slow_verdict'].stable)}**: {n['slow_verdict'].rhp_roots} roots in the right
half-plane. A centre of the region is not automatically a stabilising choice; the design page
says so when it is not.
"""


def _table(n) -> html.Table:
    auto, grid, printed, paper_pd = n["auto"], n["paper_grid"], n["printed"], n["paper_pd"]
    num, den = n["plant"]
    text_num, text_den = n["text_plant"]
    improvement = n["improvement_pct"]
    rows = [
        ("Gp, eq. 3: numerator", _poly(PAPER["plant_num"]), _poly(num),
         "The s term is exactly 0; the printed 1.79e-8 is rounding noise."),
        ("Gp, eq. 3: denominator", _poly(PAPER["plant_den"]), _poly(den),
         "Reproduced by m1 = 338 kg, m2 = 59 kg, k1 = 15000 N/m, k2 = 190000 N/m, c1 = 600 N s/m."),
        ("Gp from the text's m1 = 338.8 kg, k2 = 15000 N/m", "(not printed)",
         f"{_poly(text_num)} over {_poly(text_den)}",
         "The parameters in the text do not give eq. 3, so the app's defaults are the ones that do."),
        ("real-root line kf*", _g(PAPER["kf_star"]), _g(auto.pd.real_root_value),
         "kf* = -Dp(0)/Np(0), a general formula; for this car it equals k1."),
        ("PD omega_max [rad/s]", _g(PAPER["pd_omega_max"]),
         f"{_g(auto.pd.omega_max)} (first return, found automatically)",
         "The locus returns to kf = kf* at this frequency; 15.8 is that value rounded up."),
        ("PD boundary points m (d = 0.05)", "316 (implied)",
         f"{grid.pd.points} up to 15.8, {auto.pd.points} up to {_g(auto.pd.omega_max, 4)}",
         "omega = d, 2d, ..., omega_max."),
        ("kd, eq. 11", _g(PAPER["pd_gains"][1]),
         f"{_g(grid.pd.gains[1])} (omega_max 15.8), {_g(auto.pd.gains[1])} (auto)",
         "Agrees. The last grid point next to the return weighs in, hence the two values."),
        ("kf, eq. 12", _g(PAPER["pd_gains"][0]),
         f"{_g(grid.pd.gains[0])} by eq. 12; {_g(printed.pd.gains[0])} as printed",
         "The printed -1703 is sum(kf_j)/(2m): the reflections were taken on kf = 0, not on the "
         "real-root line kf = 15000 that eq. 12 names. The app uses eq. 12 by default and offers "
         "'as printed in the paper'."),
        ("(kp, ki) for the paper's PD gains (-1703, -1421), d = 0.01",
         PAPER["pi_gains_printed"] + " (garbled in the source)",
         f"({_g(paper_pd.pi.gains[0])}, {_g(paper_pd.pi.gains[1])}), "
         f"omega_max {_g(paper_pd.pi.omega_max, 4)}",
         "The magnitudes agree within 0.5 %; the printed signs and digits are mangled."),
        ("(kp, ki) for the eq. 12 PD gains", "-",
         f"({_g(auto.pi.gains[0])}, {_g(auto.pi.gains[1])}), {_verdict(auto.pi.stable)}",
         "The PI region depends on the PD gains, so a different stage 1 gives a different stage 2."),
        ("stability of the design", "Hurwitz test at random points",
         f"PD centre {_verdict(auto.pd.stable)}, full loop {_verdict(auto.pi.stable)} "
         f"(spectral abscissa {_g(auto.pi.spectral_abscissa, 3)} 1/s)",
         "Counted exactly for the delay equation (section 5)."),
        ("RMS improvement, body displacement / acceleration (class C, 30 m/s)", "16.6 % / 21 %",
         (f"{improvement['body_displacement']:.1f} % / {improvement['body_acceleration']:.1f} %"
          if improvement else "simulation not available in this build"),
         "From this app's exact-delay simulation with the eq. 12 gains; nothing is tuned to match. "
         "The paper's Table 1 is missing from the source."),
    ]
    header = html.Tr([html.Th("quantity"), html.Th("paper (printed)"), html.Th("this app"),
                      html.Th("why")])
    return html.Table([header] + [html.Tr([html.Td(c) for c in row]) for row in rows],
                      id=_ids.METHOD_TABLE, className="compare-table")


def layout(**_query):
    n = method_numbers()
    auto = n["auto"]
    numbers1 = (rf"For the paper's car at $\tau = 0.1$ s: $k_f^* = {_g(auto.pd.real_root_value)}$, "
                rf"the locus returns at $\omega_{{max}} = {_g(auto.pd.omega_max, 4)}$ rad/s "
                rf"($m = {auto.pd.points}$ points with $d = 0.05$), and eq. 11-12 give "
                rf"$(k_f, k_d) = ({_g(auto.pd.gains[0])}, {_g(auto.pd.gains[1])})$.")
    numbers2 = (rf"For those PD gains ($d = 0.01$) the locus returns to $k_i = 0$ at "
                rf"$\omega_{{max}} = {_g(auto.pi.omega_max, 4)}$ rad/s and the centre is "
                rf"$(k_p, k_i) = ({_g(auto.pi.gains[0])}, {_g(auto.pi.gains[1])})$.")
    return html.Div([
        html.H1("The method: PI-PD design by the weighted geometric centre"),
        html.P("The paper (the specification) designs the two controllers of a time-delayed "
               "active suspension in two stages, each from the region of stabilising gains in a "
               "plane. This page follows it step by step and says where its printed numbers and "
               "this app's differ, and why."),
        dcc.Markdown(_display_math(EQUATIONS), mathjax=True, id=_ids.METHOD_EQUATIONS),
        html.Img(src=dash.get_asset_url("pi-pd-loop.svg"), className="block-diagram",
                 alt="Block diagram: r minus y into C_PI, minus C_PD times y gives u, delayed by "
                     "tau into the plant Gp, whose output is the suspension deflection y."),
        dcc.Markdown(_display_math(STAGE1) + "\n\n" + numbers1, mathjax=True),
        dcc.Markdown(_display_math(STAGE2) + "\n\n" + numbers2, mathjax=True),
        dcc.Markdown(_stability_text(n), mathjax=True),
        html.H2("6. The paper's numbers and this app's"),
        _table(n),
    ], className="method")
