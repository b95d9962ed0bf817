"""Command line: ``python -m wgc {design,stability,bench,...}``. Parse, call the library,
print; bad input is one line on stderr and exit status 2."""

from __future__ import annotations

import json
import sys

from . import _cli_optimize, _cli_simulate, _cli_sweep
from ._cli_common import Parser, add_model_args, dump_json, model_from_args, number, omega_max_arg

#: commands that live in their own modules, each with ``add_parser(subparsers)`` (adds the
#: sub-commands named here) and ``run(args) -> int``
EXTRA_COMMANDS = (
    (_cli_simulate, ("simulate",)),
    (_cli_sweep, ("sweep", "delay-margin")),
    (_cli_optimize, ("optimize",)),
)


def _design_args(p):
    add_model_args(p)
    p.add_argument("--tau", type=number, default=0.1, metavar="S", help="input delay (s)")
    p.add_argument("--pd-step", type=number, default=0.05, metavar="W", help="omega step of stage 1 (rad/s)")
    p.add_argument("--pd-omega-max", type=omega_max_arg, default=None, metavar="auto|W")
    p.add_argument("--pi-step", type=number, default=0.01, metavar="W", help="omega step of stage 2 (rad/s)")
    p.add_argument("--pi-omega-max", type=omega_max_arg, default=None, metavar="auto|W")
    p.add_argument("--center", default="eq12", choices=["eq12", "printed", "centroid", "stable-centroid"])
    p.add_argument("--kf", type=number, help="PD gains for stage 2 (default: the stage-1 centre)")
    p.add_argument("--kd", type=number)
    p.add_argument("--json", action="store_true")


def _design_json(d) -> dict:
    num, den = d.car.plant_num_den()
    pd, pi = d.pd, d.pi
    return {
        "plant": {"num": (num + 0.0).tolist(), "den": (den + 0.0).tolist()},
        "tau": d.tau,
        "pd": {"kf": pd.gains[0], "kd": pd.gains[1], "center": pd.center, "omega_max": pd.omega_max,
               "omega_max_auto": pd.omega_max_auto, "step": pd.step, "points": pd.points,
               "real_root_kf": pd.real_root_value, "stable": pd.stable, "rhp_roots": pd.rhp_roots,
               "spectral_abscissa": pd.spectral_abscissa,
               "centers": {k: (None if v is None else {"kf": v[0], "kd": v[1]})
                           for k, v in pd.centers.items()}},
        "pi": {"kp": pi.gains[0], "ki": pi.gains[1], "center": pi.center, "omega_max": pi.omega_max,
               "omega_max_auto": pi.omega_max_auto, "step": pi.step, "points": pi.points,
               "real_root_ki": pi.real_root_value, "stable": pi.stable, "rhp_roots": pi.rhp_roots,
               "spectral_abscissa": pi.spectral_abscissa,
               "for_pd": {"kf": pi.for_pd[0], "kd": pi.for_pd[1]},
               "centers": {k: (None if v is None else {"kp": v[0], "ki": v[1]})
                           for k, v in pi.centers.items()}},
    }


def cmd_design(args) -> int:
    from .design import design

    d = design(model_from_args(args), tau=args.tau, pd_step=args.pd_step,
               pd_omega_max=args.pd_omega_max, pi_step=args.pi_step,
               pi_omega_max=args.pi_omega_max, center=args.center, kf=args.kf, kd=args.kd)
    out = _design_json(d)
    if args.json:
        dump_json(out)
        return 0
    pd, pi = out["pd"], out["pi"]
    verdict = {True: "stable", False: "NOT stable"}
    print(f"tau = {d.tau:g} s, centre rule: {pd['center']}")
    print(f"stage 1 (PD)  kf = {pd['kf']:12.2f}   kd = {pd['kd']:12.2f}   "
          f"omega_max = {pd['omega_max']:.4f} rad/s, m = {pd['points']}, real-root line kf = {pd['real_root_kf']:g}")
    print(f"              inner loop {verdict[pd['stable']]}: {pd['rhp_roots']} RHP roots, "
          f"spectral abscissa {pd['spectral_abscissa']:.4f} 1/s")
    print(f"stage 2 (PI)  kp = {pi['kp']:12.2f}   ki = {pi['ki']:12.2f}   "
          f"omega_max = {pi['omega_max']:.4f} rad/s, m = {pi['points']}  (for kf = {pi['for_pd']['kf']:.2f}, kd = {pi['for_pd']['kd']:.2f})")
    print(f"              full loop {verdict[pi['stable']]}: {pi['rhp_roots']} RHP roots, "
          f"spectral abscissa {pi['spectral_abscissa']:.4f} 1/s")
    return 0


def _stability_args(p):
    add_model_args(p)
    p.add_argument("--tau", type=number, default=0.1, metavar="S")
    p.add_argument("--kf", type=number)
    p.add_argument("--kd", type=number)
    p.add_argument("--kp", type=number)
    p.add_argument("--ki", type=number)
    p.add_argument("--gains-file", metavar="FILE", help="JSON list of objects with kf, kd[, kp, ki]")
    p.add_argument("--json", action="store_true")


def _gain_sets(args) -> list[dict]:
    from .errors import ParameterError

    if args.gains_file is not None:
        if any(getattr(args, k) is not None for k in ("kf", "kd", "kp", "ki")):
            raise ParameterError("--gains-file", "give either --gains-file or --kf/--kd[/--kp/--ki]")
        try:
            with open(args.gains_file, encoding="utf-8") as fh:
                sets = json.load(fh)
        except OSError as e:
            raise ParameterError("--gains-file", f"cannot be read: {e.strerror}") from None
        except json.JSONDecodeError as e:
            raise ParameterError("--gains-file", f"is not valid JSON: {e.msg} (line {e.lineno})") from None
        if not isinstance(sets, list) or not all(isinstance(g, dict) for g in sets):
            raise ParameterError("--gains-file", "must hold a JSON list of objects")
        return sets
    if args.kf is None or args.kd is None:
        raise ParameterError("--kf/--kd", "both are required (or --gains-file)")
    if (args.kp is None) != (args.ki is None):
        raise ParameterError("--kp/--ki", "give both or neither")
    g = {"kf": args.kf, "kd": args.kd}
    if args.kp is not None:
        g.update(kp=args.kp, ki=args.ki)
    return [g]


def cmd_stability(args) -> int:
    from .errors import ParameterError
    from .loop import closed_loop, inner_loop
    from .stability import analyze

    car = model_from_args(args)
    results = []
    for i, g in enumerate(_gain_sets(args)):
        where = f"gains[{i}]" if args.gains_file else "gains"
        missing = [k for k in ("kf", "kd") if k not in g]
        if missing or (("kp" in g) != ("ki" in g)):
            raise ParameterError(where, "needs kf and kd, and kp with ki or neither")
        if "kp" in g:
            qp = closed_loop(car, args.tau, g["kf"], g["kd"], g["kp"], g["ki"])
        else:
            qp = inner_loop(car, args.tau, g["kf"], g["kd"])
        results.append(analyze(qp).as_dict())
    if args.json:
        dump_json(results if args.gains_file else results[0])
        return 0
    for r in results:
        roots = ", ".join(f"{re:.4f}{im:+.4f}j" for re, im in r["rightmost_roots"][:3])
        print(f"{'stable' if r['stable'] else 'NOT stable':10s}  RHP roots {r['rhp_roots']}  "
              f"spectral abscissa {r['spectral_abscissa']:.6f} 1/s  rightmost: {roots}")
    return 0


def cmd_bench(args) -> int:
    from .bench import run
    from .errors import ParameterError
    from .limits import MAX_BENCH_REPEAT

    if not 1 <= args.repeat <= MAX_BENCH_REPEAT:
        raise ParameterError("repeat", f"must be 1 to {MAX_BENCH_REPEAT}, got {args.repeat}")
    out = run(repeat=args.repeat)
    if args.json:
        dump_json(out)
    else:
        for k, v in out.items():
            print(f"{k:40s} {v}")
    return 0


def build_parser() -> tuple[Parser, dict]:
    parser = Parser(prog="python -m wgc", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    handlers = {}
    p = sub.add_parser("design", help="two-stage WGC design")
    _design_args(p)
    handlers["design"] = cmd_design
    p = sub.add_parser("stability", help="exact stability of given gains")
    _stability_args(p)
    handlers["stability"] = cmd_stability
    p = sub.add_parser("bench", help="benchmark (median times)")
    p.add_argument("--repeat", type=int, default=20)
    p.add_argument("--json", action="store_true")
    handlers["bench"] = cmd_bench
    for module, commands in EXTRA_COMMANDS:
        module.add_parser(sub)
        for command in commands:
            handlers[command] = module.run
    return parser, handlers


def main(argv=None) -> int:
    parser, handlers = build_parser()
    args = parser.parse_args(argv)
    try:
        return handlers[args.command](args)
    except ValueError as e:  # ParameterError, RegionError: one line naming the parameter
        sys.stderr.write(f"error: {e}\n")
        return 2


if __name__ == "__main__":
    sys.exit(main())
