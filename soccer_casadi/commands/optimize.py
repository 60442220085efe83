"""``soccer optimize``: optimal kicks (target, free kick, the paper's kick-force pass) by CasADi Opti + IPOPT."""

from __future__ import annotations

import argparse
import json

from ..cli import UsageError
from ..cli_options import add_physics_options, parse_numbers, scenario_from_args

NAME = "optimize"
HELP = "optimal kicks: reach a target, beat a wall and keeper, or find the kick force of a pass"

#: Options that the optimiser decides and therefore must not be given.
_DECIDED = {"v0": "--v0", "theta": "--theta", "beta": "--beta"}


def _common(parser: argparse.ArgumentParser) -> None:
    add_physics_options(parser)
    solve = parser.add_argument_group("optimisation")
    solve.add_argument("--intervals", type=int, default=10, help="RK4 shooting intervals per flight leg (default 10)")
    solve.add_argument("--substeps", type=int, default=1, help="RK4 steps per shooting interval (default 1)")
    solve.add_argument("--starts", default="15,35,55", help="starting elevations of the multi-start (degrees)")
    solve.add_argument("--verbose", action="store_true", help="show IPOPT's iterations")
    solve.add_argument("--json", action="store_true", help="print one JSON object")


def _kick_bounds_options(parser: argparse.ArgumentParser, max_spin: float, theta: str) -> None:
    group = parser.add_argument_group("kick bounds")
    group.add_argument("--max-speed", type=float, default=None, help="largest launch speed (m/s)")
    group.add_argument("--max-spin", type=float, default=max_spin, help=f"largest spin per axis (rad/s, default {max_spin:g})")
    group.add_argument("--theta-range", default=theta, help=f"elevation range LOW,HIGH (degrees, default {theta})")
    group.add_argument("--beta-range", default="-90,90", help="orientation range LOW,HIGH (degrees, default -90,90)")


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="problem", required=True, metavar="PROBLEM")
    target = sub.add_parser("target", help="reach a point with the least speed, impulse or time, over obstacles")
    target.add_argument("--to", required=True, metavar="X,Y,Z", help="point the ball's centre must reach (m)")
    target.add_argument(
        "--over", action="append", default=[], metavar="X,H", help="pass the plane x = X with the centre >= H (m); repeatable"
    )
    target.add_argument("--objective", default="speed", choices=("speed", "impulse", "time"), help="what to minimise")
    _kick_bounds_options(target, 0.0, "-10,80")
    _common(target)
    target.set_defaults(solve_problem=_target)


def _refuse_decided(args: argparse.Namespace) -> None:
    for attr, option in _DECIDED.items():
        if getattr(args, attr, None) is not None:
            raise UsageError(f"{option} is decided by the optimiser; leave it out")


def _bounds(args: argparse.Namespace):
    from ..optimal import DEFAULT_MAX_SPEED, KickBounds

    return KickBounds(
        max_speed=DEFAULT_MAX_SPEED if args.max_speed is None else args.max_speed,
        theta_deg=tuple(parse_numbers(args.theta_range, 2, "--theta-range")),
        beta_deg=tuple(parse_numbers(args.beta_range, 2, "--beta-range")),
        max_spin=args.max_spin,
    )


def _method(args: argparse.Namespace):
    from ..optimal_transcription import MultipleShooting

    return MultipleShooting(N=args.intervals, substeps=args.substeps)


def _target(args: argparse.Namespace, scenario):
    from ..optimal import TargetProblem

    obstacles = [parse_numbers(text, 2, "--over") for text in args.over]
    problem = TargetProblem(scenario, parse_numbers(args.to, 3, "--to"), obstacles, args.objective, _bounds(args))
    starts = parse_numbers(args.starts, tuple(range(1, 33)), "--starts")
    return problem, problem.solve(method=_method(args), starts=starts, verbose=args.verbose)


def _human(result: dict) -> str:
    kick = result["kick"]
    lines = [
        f"kick      v0 = {kick['v0']:.4f} m/s  theta = {kick['theta']:.4f} deg  beta = {kick['beta']:.4f} deg"
        f"  spin = ({', '.join(f'{w:.3f}' for w in kick['spin'])}) rad/s",
        f"flight    {result['flight_time']:.4f} s  ({result['objective']['name']} = {result['objective']['value']:.6g})",
        f"solver    {result['solver']['status']}, {result['solver']['iterations']} iterations, {result['solver']['time_s'] * 1e3:.1f} ms",
    ]
    for name, check in result["verified"].items():
        details = ", ".join(f"{k} {v:.6g}" for k, v in check.items() if k != "holds")
        lines.append(f"verified  {name}: {'holds' if check['holds'] else 'VIOLATED'} ({details})")
    lines += [f"note      {note}" for note in result["notes"]]
    if not result["feasible"]:
        lines.append("result    INFEASIBLE: no kick within the bounds satisfies every constraint")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    _refuse_decided(args)
    scenario = scenario_from_args(args)
    problem, solution = args.solve_problem(args, scenario)
    if getattr(args, "plot", None):
        problem.figure(solution, args.plot)
    result = solution.as_dict()
    print(json.dumps(result, indent=1) if args.json else _human(result))
    return 0 if solution.feasible else 1
