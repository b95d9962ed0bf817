"""``python -m wgc optimize``: gains of least RMS body acceleration inside the exact stable
set (:func:`wgc.optimize.optimize`). Exit status 0, or 1 when no gains met every
constraint (the least infeasible are printed); bad input is one line and status 2."""

from __future__ import annotations

import sys

from ._cli_common import add_model_args, dump_json, model_from_args, number

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("optimize", help="least RMS body acceleration, exactly stable")
    add_model_args(p)
    p.add_argument("--tau", type=number, default=0.1, metavar="S", help="input delay (s)")
    p.add_argument("--road-class", default="C", metavar="C", help="ISO 8608 road class A to H")
    p.add_argument("--speed", type=number, default=30.0, metavar="V", help="speed (m/s)")
    p.add_argument("--sigma-min", type=number, default=0.5, metavar="S",
                   help="every root must have Re s <= -S (1/s)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of the search (same seed, same optimum) and of the checking road")
    p.add_argument("--maxiter", type=int, default=100, metavar="N",
                   help="generations of the differential evolution")
    p.add_argument("--force-limit", type=number, default=None, metavar="N",
                   help="limit on the RMS actuator force (N); default none")
    p.add_argument("--json", action="store_true")


def run(args) -> int:
    from .optimize import optimize

    o = optimize(model_from_args(args), tau=args.tau, road_class=args.road_class,
                 speed_mps=args.speed, sigma_min=args.sigma_min, force_limit_n=args.force_limit,
                 seed=args.seed, maxiter=args.maxiter)
    status = 0 if o.feasible else 1
    if args.json:
        dump_json(o.as_dict())
        return status
    print(f"tau = {o.tau:g} s, road class {o.road_class} at {o.speed_mps:g} m/s, "
          f"sigma_min = {o.sigma_min:g} 1/s, seed {o.seed}")
    print(f"optimum  kf = {o.kf:.2f}  kd = {o.kd:.2f}  kp = {o.kp:.2f}  ki = {o.ki:.2f}  "
          f"({'feasible' if o.feasible else 'NOT feasible'})")
    print(f"         {'stable' if o.stable else 'NOT stable'}, spectral abscissa "
          f"{o.spectral_abscissa:.4f} 1/s")
    for name, c in o.constraints.items():
        value = "-" if c["value"] is None else f"{c['value']:.6g}"
        limit = "none" if c["limit"] is None else f"{c['limit']:.6g}"
        print(f"         {name:26s} {value:>12s}  limit {limit:>10s}  "
              f"{'ok' if c['satisfied'] else 'VIOLATED'}")
    start = o.start_improvement_pct or {}
    print("RMS improvement (%)          optimum        WGC")
    for name, value in (o.improvement_pct or {}).items():
        wgc = start.get(name)
        print(f"  {name:26s} {value:9.2f}  {'-' if wgc is None else f'{wgc:9.2f}':>9s}")
    print(f"{o.iterations} iterations, {o.evaluations} evaluations, {o.seconds:.1f} s")
    if not o.feasible:
        sys.stderr.write("error: no gains met every constraint; the least infeasible are shown\n")
    return status
