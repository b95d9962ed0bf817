"""``python -m wgc simulate``: passive vs. PI-PD on an ISO 8608 road, exact delay."""

from __future__ import annotations

from ._cli_common import add_model_args, dump_json, model_from_args, number
from .errors import ParameterError

__all__ = ["add_parser", "run"]

#: library parameter -> command-line flag, so that an error names what the user typed
_FLAGS = {"tau": "--tau", "kf": "--kf", "kd": "--kd", "kp": "--kp", "ki": "--ki",
          "road_class": "--road-class", "speed_mps": "--speed", "duration_s": "--duration",
          "dt_s": "--dt", "seed": "--seed"}

_UNITS = {"body_displacement": "m", "body_acceleration": "m/s^2", "suspension_deflection": "m",
          "tire_deflection": "m", "actuator_force": "N"}


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("simulate", help="passive vs. PI-PD on an ISO 8608 road (exact delay)",
                              description=__doc__.splitlines()[0].split(": ", 1)[1])
    add_model_args(p)
    p.add_argument("--tau", type=number, default=0.1, metavar="S",
                   help="input delay (s), a multiple of --dt (default 0.1)")
    for name in ("kf", "kd", "kp", "ki"):
        p.add_argument(f"--{name}", type=number, required=True, metavar="K")
    p.add_argument("--road-class", default="C", metavar="A..H", help="ISO 8608 class (default C)")
    p.add_argument("--speed", type=number, default=30.0, metavar="M_PER_S",
                   help="vehicle speed (default 30 m/s)")
    p.add_argument("--duration", type=number, default=20.0, metavar="S", help="default 20 s")
    p.add_argument("--dt", type=number, default=1e-3, metavar="S", help="time step (default 1 ms)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="road seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def _simulate(args):
    from .simulate import Gains, simulate

    try:
        car = model_from_args(args)
        gains = Gains(kf=args.kf, kd=args.kd, kp=args.kp, ki=args.ki)
        return simulate(car, gains, tau=args.tau, road_class=args.road_class,
                        speed_mps=args.speed, duration_s=args.duration, dt_s=args.dt,
                        seed=args.seed)
    except ParameterError as e:
        flag = _FLAGS.get(e.parameter, f"--{e.parameter}")
        message = str(e).split(": ", 1)[-1]
        raise ParameterError(flag, message) from None


def _format(value, digits=6) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def run(args) -> int:
    sim = _simulate(args)
    summary = sim.summary()
    if args.json:
        dump_json(summary)
        return 0
    report = sim.stability
    verdict = "stable" if sim.stable else "NOT stable"
    print(f"closed loop {verdict}: {report.rhp_roots} RHP roots, spectral abscissa "
          f"{report.spectral_abscissa:.4f} 1/s (tau = {sim.tau:g} s)")
    road = sim.road
    print(f"road: ISO 8608 class {road.road_class} at {road.speed_mps:g} m/s, "
          f"{road.duration_s:g} s at dt = {road.dt_s:g} s, seed {road.seed}")
    if not sim.stable:
        print("the active loop is unstable: not simulated, only the passive car")
    active = summary["rms"]["active"] or {}
    improvement = summary["improvement_pct"] or {}
    print(f"{'RMS':30s} {'passive':>12s} {'active':>12s} {'improvement':>12s}")
    for name, unit in _UNITS.items():
        label = f"{name} [{unit}]"
        change = improvement.get(name)
        print(f"{label:30s} {_format(summary['rms']['passive'][name]):>12s} "
              f"{_format(active.get(name)):>12s} "
              f"{('-' if change is None else f'{change:.2f} %'):>12s}")
    return 0
