"""``soccer optimize``: optimal kicks (target, free kick, the paper's kick-force pass) by CasADi's SQP method or IPOPT."""

from __future__ import annotations

import argparse
import json

from soccer_casadi.cli.main import UsageError
from soccer_casadi.errors import ParameterError
from soccer_casadi.cli.options import add_physics_options, parse_numbers, scenario_from_args
from soccer_casadi.optimal.problem import KickBounds, TargetProblem
from soccer_casadi.optimal.freekick import FREEKICK_BOUNDS, KEEPER_HEIGHT, ROUTES, WALL_DISTANCE, WALL_HEIGHT, WALL_WIDTH, solve_free_kick
from soccer_casadi.optimal.passing import DEFAULT_MAX_FORCE, KickForceProblem, with_contact_time
from soccer_casadi.optimal.routes import ROUTES as PATH_ROUTES, RouteProblem, solve_route
from soccer_casadi.optimal.transcription import NLP_SOLVERS, MultipleShooting, SingleShooting, Transcription

NAME = "optimize"
HELP = "optimal kicks: reach a target, beat a wall and keeper, or find the kick force of a pass"

#: Options that the optimiser decides and therefore must not be given.
_DECIDED = {"v0": "--v0", "theta": "--theta", "beta": "--beta"}
#: Options of the launch spin, decided by the optimiser in the target and free-kick problems.
_SPIN_DECIDED = {"spin": "--spin", "spin_rps": "--spin-rps", "lever_arm": "--lever-arm", "kick_profile": "--kick-profile"}


def _common(parser: argparse.ArgumentParser, starts: str | None) -> None:
    add_physics_options(parser)
    solve = parser.add_argument_group("optimisation")
    solve.add_argument("--intervals", type=int, default=5, help="RK4 shooting intervals per flight leg (default 5)")
    solve.add_argument("--substeps", type=int, default=2, help="RK4 steps per shooting interval (default 2)")
    if starts is not None:
        solve.add_argument(
            "--shooting",
            choices=("single", "multiple"),
            default="single",
            help="transcription: single shooting (default, SQP) or multiple shooting (IPOPT)",
        )
        solve.add_argument(
            "--solver", choices=NLP_SOLVERS, help="NLP solver (default: sqp for single shooting, ipopt for multiple)"
        )
    solve.add_argument(
        "--expand",
        action="store_true",
        help="multiple shooting: expand the NLP to scalar expressions, slower to build, faster per solve",
    )
    if starts is not None:
        solve.add_argument("--starts", default=starts, help=f"starting elevations of the multi-start (degrees, default {starts})")
    solve.add_argument("--verbose", action="store_true", help="show IPOPT's iterations")
    solve.add_argument("--json", action="store_true", help="print one JSON object")


def _kick_bounds_options(parser: argparse.ArgumentParser, defaults: KickBounds) -> None:
    theta = ",".join(f"{v:g}" for v in defaults.theta_deg)
    beta = ",".join(f"{v:g}" for v in defaults.beta_deg)
    group = parser.add_argument_group("kick bounds")
    group.add_argument("--max-speed", type=float, default=defaults.max_speed, help=f"largest launch speed (m/s, default {defaults.max_speed:g})")
    group.add_argument("--max-spin", type=float, default=defaults.max_spin, help=f"largest spin per axis (rad/s, default {defaults.max_spin:g})")
    group.add_argument("--theta-range", default=theta, help=f"elevation range LOW,HIGH (degrees, default {theta})")
    group.add_argument("--beta-range", default=beta, help=f"orientation range LOW,HIGH (degrees, default {beta})")


def register(parser: argparse.ArgumentParser) -> None:
    """Declare the subcommand's options."""
    sub = parser.add_subparsers(dest="problem", required=True, metavar="PROBLEM")
    target = sub.add_parser("target", help="reach a point with the least speed, impulse or time, over obstacles")
    target.add_argument("--to", required=True, metavar="X,Y,Z", help="point the ball's centre must reach (m)")
    target.add_argument(
        "--over", action="append", default=[], metavar="X,H", help="pass the plane x = X with the centre >= H (m); repeatable"
    )
    target.add_argument("--objective", default="speed", choices=("speed", "impulse", "time"), help="what to minimise")
    target.add_argument("--plot", metavar="FILE.png", help="write side and top views of the kick")
    _route_refusal(target, "a target has no arrival time; use soccer optimize pass --route ROUTE --to X,Y,Z --time T")
    _kick_bounds_options(target, KickBounds())
    _common(target, "15,35,55")
    target.set_defaults(solve_problem=_target)

    free = sub.add_parser("freekick", help="beat the wall and the keeper: the ball inside the goal frame")
    free.add_argument("--distance", type=float, default=20.0, help="distance from the ball to the goal's centre (m, default 20)")
    free.add_argument("--angle", type=float, default=0.0, help="direction of the goal's centre, in the beta sense (degrees)")
    free.add_argument("--wall-distance", type=float, default=WALL_DISTANCE, help=f"wall distance from the ball (m, default {WALL_DISTANCE})")
    free.add_argument("--wall-height", type=float, default=WALL_HEIGHT, help=f"wall height above the ground (m, default {WALL_HEIGHT})")
    free.add_argument("--wall-width", type=float, default=WALL_WIDTH, help=f"wall width (m, default {WALL_WIDTH})")
    free.add_argument("--wall-offset", type=float, default=0.0, help="wall centre to the kicker's right of the line to the goal (m)")
    free.add_argument("--keeper", metavar="Z[,H]", help="keeper's reach centre: offset from the goal's centre along z, height (m)")
    free.add_argument("--objective", choices=("keeper", "time"), help="farthest from the keeper (default with --keeper) or fastest")
    free.add_argument("--routes", default=",".join(ROUTES), help="ways past the wall to try: over,left,right")
    free.add_argument("--plot", metavar="FILE.png", help="write a figure of the wall, the goal and the kick")
    _route_refusal(free, "a free kick goes over or around the wall through the air; --routes picks the way past the wall")
    _kick_bounds_options(free, FREEKICK_BOUNDS)
    _common(free, "12,22")
    free.set_defaults(solve_problem=_freekick)

    kick = sub.add_parser("pass", help="a pass to a point at a time, through the air (the paper's kick force), along the ground or bouncing")
    kick.add_argument("--to", metavar="X,Y,Z", help="point the ball's centre must reach (m)")
    kick.add_argument("--time", type=float, help="arrival time from the start of the kick (s)")
    kick.add_argument("--plot", metavar="FILE.png", help="write side and top views of the pass")
    kick.add_argument("--max-force", type=float, default=DEFAULT_MAX_FORCE, help=f"route air: bound on |P| (N, default {DEFAULT_MAX_FORCE:g})")
    routes = kick.add_argument_group("routes (through the ground phases)")
    routes.add_argument(
        "--route", default="air", choices=(*PATH_ROUTES, "auto"),
        help="air (default: the paper's kick-force pass, no touchdown), ground (skids and rolls, arrives rolling), "
             "bounce (touches down first), auto (the cheapest feasible of ground, bounce and air by launch speed, all three "
             "launched with the kick's speed and angles: its air is the least-launch-speed pass, not the kick-force pass "
             "of --route air)",
    )
    routes.add_argument("--bounces", type=int, help="route bounce: exactly N touchdowns before the arrival")
    routes.add_argument("--arrive-speed", type=float, metavar="S", help="routes: at most S m/s at the arrival")
    routes.add_argument("--stop-at", metavar="X,Z", help="routes: the ball comes to rest at (X, 0, Z) instead of --to/--time")
    _kick_bounds_options(kick, KickBounds())
    _common(kick, None)
    kick.set_defaults(solve_problem=_pass)


def _route_refusal(parser: argparse.ArgumentParser, reason: str) -> None:
    """A ``--route`` option that takes ``air`` only, and says why in one line otherwise."""
    parser.add_argument("--route", default="air", help=f"air only: {reason}")
    parser.set_defaults(route_refusal=reason)


def _refuse_decided(args: argparse.Namespace) -> None:
    decided = dict(_DECIDED)
    if args.problem != "pass":
        decided.update(_SPIN_DECIDED)
    for attr, option in decided.items():
        if getattr(args, attr, None) is not None:
            raise UsageError(f"{option} is decided by the optimiser; leave it out")
    for attr, option in (("t_end", "--t-end"), ("dt", "--dt")):
        if getattr(args, attr, None) is not None:
            raise UsageError(f"{option} has no use here: the re-simulation spans the flight, sampled at 0.01 s; leave it out")


def _bounds(args: argparse.Namespace) -> KickBounds:
    return KickBounds(
        max_speed=args.max_speed,
        theta_deg=tuple(parse_numbers(args.theta_range, 2, "--theta-range")),
        beta_deg=tuple(parse_numbers(args.beta_range, 2, "--beta-range")),
        max_spin=args.max_spin,
    )


def _method(args: argparse.Namespace) -> Transcription:
    """The transcription the options ask for (the pass problem is multiple shooting only)."""
    shooting = getattr(args, "shooting", "multiple")
    if shooting == "single":
        if args.expand:
            raise UsageError("--expand applies to --shooting multiple; single shooting is always expanded")
        return SingleShooting(N=args.intervals, substeps=args.substeps, **({"solver": args.solver} if args.solver else {}))
    solver = getattr(args, "solver", None)
    return MultipleShooting(N=args.intervals, substeps=args.substeps, expand=args.expand, **({"solver": solver} if solver else {}))


def _starts(args: argparse.Namespace) -> list[float]:
    starts = parse_numbers(args.starts, tuple(range(1, 33)), "--starts")
    for start in starts:
        if not -90.0 < start < 90.0:
            raise ParameterError(
                f"--starts are starting elevations theta0 in degrees, between -90 and 90 (exclusive), got {start:g}"
            )
    return starts


def _target(args: argparse.Namespace, scenario):
    obstacles = [parse_numbers(text, 2, "--over") for text in args.over]
    problem = TargetProblem(scenario, parse_numbers(args.to, 3, "--to"), obstacles, args.objective, _bounds(args))
    return problem, problem.solve(method=_method(args), starts=_starts(args), verbose=args.verbose)


def _freekick(args: argparse.Namespace, scenario):
    keeper = None
    if args.keeper is not None:
        values = parse_numbers(args.keeper, (1, 2), "--keeper")
        keeper = (values[0], values[1] if len(values) == 2 else KEEPER_HEIGHT)
    routes = [route.strip() for route in args.routes.split(",") if route.strip()]
    unknown = [route for route in routes if route not in ROUTES]
    if unknown or not routes:
        raise UsageError(f"--routes takes some of {','.join(ROUTES)}, got {args.routes!r}")
    return solve_free_kick(
        scenario,
        routes=routes,
        method=_method(args),
        starts=_starts(args),
        verbose=args.verbose,
        distance=args.distance,
        angle_deg=args.angle,
        wall_distance=args.wall_distance,
        wall_height=args.wall_height,
        wall_width=args.wall_width,
        wall_offset=args.wall_offset,
        keeper=keeper,
        objective=args.objective,
        bounds=_bounds(args),
    )


def _pass(args: argparse.Namespace, scenario):
    if args.route == "air":
        _refuse_route_options(args)
        if args.to is None or args.time is None:
            raise UsageError("optimize pass needs --to X,Y,Z and --time T")
        problem = KickForceProblem(
            with_contact_time(scenario, args.kick_duration), parse_numbers(args.to, 3, "--to"), args.time, args.max_force
        )
        return problem, problem.solve(method=_method(args), verbose=args.verbose)
    if args.kick_duration:
        raise UsageError("--kick-duration applies to --route air (the kick-force pass); the other routes launch the ball "
                         "with the kick's speed and angles")
    if args.bounces is not None and args.route != "bounce":
        raise UsageError(f"--bounces applies to --route bounce (exactly N touchdowns), not to --route {args.route}")
    if args.bounces is not None and args.bounces < 1:
        raise UsageError(f"--bounces must be >= 1 (a bounce route touches down at least once), got {args.bounces}")
    goal: dict = {}
    if args.stop_at is not None:
        if args.to is not None or args.time is not None:
            raise UsageError("--stop-at replaces --to and --time: give one or the other")
        goal["stop_at"] = parse_numbers(args.stop_at, 2, "--stop-at")
    elif args.to is None or args.time is None:
        raise UsageError(f"--route {args.route} needs --to X,Y,Z and --time T, or --stop-at X,Z")
    else:
        goal.update(target=parse_numbers(args.to, 3, "--to"), arrival_time=args.time)
    if args.route == "auto" and args.bounces is not None:
        raise UsageError("--bounces applies to --route bounce, not to auto")
    if not scenario.ground.enabled:
        raise UsageError(f"--route {args.route} needs a ground: --ground grass, turf or rigid")
    options = dict(goal, arrive_speed=args.arrive_speed, bounds=_bounds(args))
    if args.route == "auto":
        solution = solve_route(scenario, "auto", **options)
    else:
        solution = RouteProblem(scenario, args.route, bounces=args.bounces, **options).solve()
    return _RouteFigure(scenario, goal), solution


class _RouteFigure:
    """What ``run`` needs of a routed pass's problem: its figure."""

    def __init__(self, scenario, goal: dict) -> None:
        self.radius = scenario.ball.radius
        stop = goal.get("stop_at")
        self.goal = goal["target"] if stop is None else (stop[0], 0.0, stop[1])

    def figure(self, solution, path: str) -> None:
        """Write the side and top views of the pass with its bounces and rolling stretch."""
        from soccer_casadi.plots.optimal import route_figure

        kick = solution.kick_dict()
        title = (f"{solution.route} pass: v0 = {kick['v0']:.2f} m/s, theta = {kick['theta']:.2f} deg, "
                 f"beta = {kick['beta']:.2f} deg, arrival {solution.arrival_time:.3f} s")
        route_figure(solution, self.goal, path, self.radius, title)


def _refuse_route_options(args: argparse.Namespace) -> None:
    """The route options have no use with --route air (the kick-force pass)."""
    given = [option for attr, option in (("bounces", "--bounces"), ("arrive_speed", "--arrive-speed"), ("stop_at", "--stop-at"))
             if getattr(args, attr) is not None]
    defaults = KickBounds()
    if (args.max_speed, args.max_spin, args.theta_range, args.beta_range) != (
        defaults.max_speed, defaults.max_spin, ",".join(f"{v:g}" for v in defaults.theta_deg),
        ",".join(f"{v:g}" for v in defaults.beta_deg)):
        given.append("the kick bounds")
    if given:
        raise UsageError(f"{', '.join(given)} apply to --route ground, bounce or auto; --route air is the kick-force pass")


def _human(result: dict) -> str:
    kick = result["kick"]
    lines = []
    if "force" in result:
        force = result["force"]
        lines.append(
            f"force     |P| = {force['magnitude']:.3f} N  theta = {force['theta']:.4f} deg  beta = {force['beta']:.4f} deg"
            f"  for dt = {force['contact_time']:g} s  (P = {', '.join(f'{v:.3f}' for v in force['P'])} N)"
        )
    if "route" in result and "modes" in result:
        lines.append(f"route     {result['route']}: {' '.join(result['modes'])}")
    lines += [
        f"kick      v0 = {kick['v0']:.4f} m/s  theta = {kick['theta']:.4f} deg  beta = {kick['beta']:.4f} deg"
        f"  spin = ({', '.join(f'{w:.3f}' for w in kick['spin'])}) rad/s",
        f"flight    {result['flight_time']:.4f} s"
        + (f"  ({result['objective']['name']} = {result['objective']['value']:.6g})" if "objective" in result else ""),
        f"solver    {result['solver']['status']}, {result['solver']['iterations']} iterations, {result['solver']['time_s'] * 1e3:.1f} ms",
    ]
    for name, check in result["verified"].items():
        details = ", ".join(f"{k} {v:.6g}" if isinstance(v, (int, float)) else f"{k} {v}"
                            for k, v in check.items() if k != "holds")
        lines.append(f"verified  {name}: {'holds' if check['holds'] else 'VIOLATED'} ({details})")
    lines += [f"note      {note}" for note in result["notes"]]
    if not result["feasible"]:
        lines.append("result    INFEASIBLE: no kick within the bounds satisfies every constraint")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Solve and print; exit status 0 when solved and verified, 1 when infeasible or unsolved."""
    _refuse_decided(args)
    refusal = getattr(args, "route_refusal", None)
    if refusal is not None and args.route != "air":
        raise UsageError(f"--route {args.route} is not offered here: {refusal}")
    scenario = scenario_from_args(args)
    problem, solution = args.solve_problem(args, scenario)
    if solution is None:
        message = f"no kick of the batch kernel's grid follows route {args.route} to this goal"
        print(json.dumps({"route": args.route, "feasible": False, "notes": [message]}) if args.json
              else f"result    INFEASIBLE: {message}")
        return 1
    if getattr(args, "plot", None):
        problem.figure(solution, args.plot)
    result = solution.as_dict()
    print(json.dumps(result, indent=1) if args.json else _human(result))
    return 0 if solution.feasible else 1
