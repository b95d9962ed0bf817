"""CLI commands ``sweep`` (the WGC design at every tau) and ``delay-margin`` (the stable
interval of tau of fixed gains); thin shells over :mod:`wgc.sweep`."""

from __future__ import annotations

import math

from ._cli_common import add_model_args, dump_json, model_from_args, number

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    from .centers import CENTER_RULES
    from .road import ROAD_CLASSES

    p = subparsers.add_parser("sweep", help="WGC design, stability and RMS improvement over a range of tau")
    add_model_args(p)
    p.add_argument("--tau-min", type=number, default=0.0, metavar="S", help="first delay (s)")
    p.add_argument("--tau-max", type=number, default=0.3, metavar="S", help="last delay (s)")
    p.add_argument("--steps", type=int, default=31, metavar="N", help="number of delays")
    p.add_argument("--center", default="eq12", choices=list(CENTER_RULES))
    p.add_argument("--road-class", default="C", choices=list(ROAD_CLASSES), help="ISO 8608 class")
    p.add_argument("--speed", type=number, default=30.0, metavar="M_PER_S", help="vehicle speed (m/s)")
    p.add_argument("--design-tau", type=number, default=0.1, metavar="S",
                   help="delay whose designed gains get a stable interval (s)")
    p.add_argument("--json", action="store_true")

    p = subparsers.add_parser("delay-margin", help="interval of tau in which fixed gains stay stable")
    add_model_args(p)
    for name in ("kf", "kd", "kp", "ki"):
        p.add_argument(f"--{name}", type=number, required=True)
    p.add_argument("--tau", type=number, default=0.1, metavar="S",
                   help="a delay at which the gains are stabilising (s)")
    p.add_argument("--json", action="store_true")


def run(args) -> int:
    return {"sweep": _sweep, "delay-margin": _delay_margin}[args.command](args)


def _interval_text(interval) -> str:
    low, high = interval
    return f"({low:.6g}, {'inf' if math.isinf(high) else f'{high:.6g}'}) s"


def _sweep(args) -> int:
    from .sweep import sweep

    result = sweep(model_from_args(args), tau_min=args.tau_min, tau_max=args.tau_max,
                   steps=args.steps, center=args.center, road_class=args.road_class,
                   speed_mps=args.speed, design_tau=args.design_tau)
    if args.json:
        dump_json([p.as_dict() for p in result.points])
        return 0
    print(f"centre rule {result.center}, ISO 8608 class {result.road_class} at {result.speed_mps:g} m/s; "
          "RMS improvement in % (body disp., body acc., susp. defl., tire defl.)")
    print(f"{'tau (s)':>8} {'kf':>10} {'kd':>10} {'kp':>10} {'ki':>11} {'abscissa':>9}  "
          f"{'z1':>7} {'z1dd':>7} {'z1-z2':>7} {'z2-h':>7}")
    for p in result.points:
        head = f"{p.tau:8.4f}"
        if p.pd is None:
            print(f"{head}  gap: {p.reason}")
            continue
        gains = f"{p.pd[0]:10.1f} {p.pd[1]:10.1f} "
        if p.pi is None:
            print(f"{head} {gains}  gap: {p.reason}")
            continue
        gains += f"{p.pi[0]:10.1f} {p.pi[1]:11.1f} {p.spectral_abscissa:9.3f}"
        if p.improvement_pct is None:
            print(f"{head} {gains}  gap: {p.reason} ({p.rhp_roots} RHP roots)")
        else:
            print(f"{head} {gains}  " + " ".join(f"{v:7.1f}" for v in p.improvement_pct.values()))
    if result.interval is not None:
        kf, kd, kp, ki = result.design_gains
        print(f"gains designed at tau = {result.design_tau:g} s (kf {kf:.1f}, kd {kd:.1f}, kp {kp:.1f}, "
              f"ki {ki:.1f}) are stable for tau in {_interval_text(result.interval)}")
    else:
        print(f"gains designed at tau = {result.design_tau:g} s: no stable interval ({result.interval_reason})")
    return 0


def _delay_margin(args) -> int:
    from .sweep import delay_interval

    interval = delay_interval(model_from_args(args), args.kf, args.kd, args.kp, args.ki, tau=args.tau)
    if args.json:
        dump_json({"stable_tau_interval_s": list(interval)})
    else:
        print(f"stable for tau in {_interval_text(interval)} (the interval that contains tau = {args.tau:g} s)")
    return 0
