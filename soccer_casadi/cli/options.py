"""Command-line options shared by every ``soccer`` subcommand that simulates a kick.

:func:`add_physics_options` declares them; :func:`scenario_from_args` turns the
parsed options into a :class:`~soccer_casadi.model.params.Scenario`: the ``--config``
file (if any) first, then each option given on the command line overrides it.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from typing import Any

from soccer_casadi.model import config
from soccer_casadi.model.launch import scenario_start_problem
from soccer_casadi.model.params import DRAG_MODES, KICK_PROFILES, LIFT_MODES, WIND_PROFILES, ParameterError, RangeWarning, Scenario

#: Ground used when neither --ground nor a --config file names one.
DEFAULT_GROUND = "grass"
#: Simulated time when neither --t-end nor a --config file gives one (s).
DEFAULT_T_END = 30.0


def parse_numbers(text: str, count: int | tuple[int, ...], option: str) -> list[float]:
    """Parse ``"a,b,c"`` into floats, demanding one of the allowed counts."""
    counts = (count,) if isinstance(count, int) else count
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        raise ParameterError(f"{option} takes comma-separated numbers, got {text!r}") from None
    if len(values) not in counts:
        wanted = " or ".join(str(c) for c in counts)
        raise ParameterError(f"{option} takes {wanted} comma-separated numbers, got {text!r}")
    if not all(math.isfinite(v) for v in values):
        raise ParameterError(f"{option} must be finite numbers, got {text!r}")
    return values


def parse_mode(text: str, modes: tuple[str, ...], option: str, file_modes: tuple[str, ...]) -> tuple[str, str | None]:
    """Parse ``mode`` or ``mode:FILE`` (for the modes that read a table) into (mode, file or None)."""
    mode, sep, path = text.partition(":")
    if mode not in modes:
        raise ParameterError(f"{option} must be one of {', '.join(modes)}, got {text!r}")
    if sep and mode not in file_modes:
        raise ParameterError(f"{option} {mode} takes no file; only {', '.join(file_modes)} read a table")
    if sep and not path:
        raise ParameterError(f"{option} {mode}: give the table file after the colon, {mode}:FILE.csv")
    return mode, (path or None)


def add_physics_options(parser: argparse.ArgumentParser) -> None:
    """Declare the kick, ball, air, ground and simulation options."""
    group = parser.add_argument_group("kick, ball, air and ground")
    _config_option(group)
    _kick_arguments(group)
    _air_arguments(group)
    _ball_arguments(group)
    _ground_goal_time_arguments(group)


def add_flight_options(parser: argparse.ArgumentParser, ground: str = "none") -> None:
    """Declare the ball and air options (and ``--config``) of :func:`add_physics_options`: the physics of the
    flights between contacts, for a command that takes the kicks from data.

    The kick, ground and simulation options are not declared; their attributes are
    set to None (``ground``: the given ground) so that :func:`scenario_from_args`
    reads the parsed options as it does for the other commands.
    """
    group = parser.add_argument_group("ball and air")
    _flight_arguments(group)
    declared = _defaults(_flight_arguments)
    unset = {name: None for name in _defaults(add_physics_options) if name not in declared}
    parser.set_defaults(**{**unset, "ground": ground})


def _flight_arguments(group) -> None:
    _config_option(group)
    _air_arguments(group)
    _ball_arguments(group)


def _defaults(declare) -> dict[str, Any]:
    """The attributes (and defaults) a set of options gives a parsed namespace."""
    probe = argparse.ArgumentParser(add_help=False)
    declare(probe)
    return vars(probe.parse_args([]))


def _config_option(group) -> None:
    group.add_argument("--config", metavar="FILE.toml", help="scenario, ball or air file in the models/ format")


def _kick_arguments(group) -> None:
    group.add_argument("--v0", type=float, help="launch speed (m/s)")
    group.add_argument("--theta", type=float, help="projectile (elevation) angle (degrees)")
    group.add_argument("--beta", type=float, help="orientation angle, positive towards -z (degrees)")
    group.add_argument("--kick-duration", type=float, help="foot-ball contact time; > 0 adds a kick phase (s)")
    group.add_argument("--position", help="initial centre position X,Y,Z (m); y above the resting height")
    group.add_argument("--spin", help="launch spin WX,WY,WZ (rad/s); +y is sidespin that bends towards -z for a kick along +x")
    group.add_argument("--spin-rps", help="launch spin WX,WY,WZ in revolutions per second")
    group.add_argument("--lever-arm", help="foot contact point X,Y,Z from the ball centre (m): an off-centre kick adds spin")
    group.add_argument("--kick-profile", help=f"force profile of the kick phase: {' or '.join(KICK_PROFILES)}")


def _air_arguments(group) -> None:
    group.add_argument(
        "--drag", help="drag law: paper (per axis), quadratic, crisis (Goff & Carre 2010) or table[:FILE.csv] (Cd(Re))"
    )
    group.add_argument("--lift", help="Magnus lift: none, table[:FILE.csv] (C_L(S), default) or power (C_L = a S^b)")
    group.add_argument("--spin-decay", type=float, help="spin-decay torque coefficient C_M (-); 0 keeps the spin")
    group.add_argument("--wind", help="wind velocity WX,WY,WZ (m/s); with --wind-profile log, at --wind-height")
    group.add_argument("--wind-profile", help="constant, log (boundary layer over the pitch) or table:FILE.csv (t,wind_x,wind_y,wind_z)")
    group.add_argument("--wind-height", type=float, help="reference height of the log-profile wind (m), default 10")
    group.add_argument("--roughness", type=float, help="roughness length z0 of the log profile (m), default 0.03")
    group.add_argument("--altitude", type=float, help="height above sea level (m): air density from the standard atmosphere")
    group.add_argument("--temperature", type=float, help="air temperature (degrees Celsius): with the standard pressure")
    group.add_argument("--pressure", type=float, help="static air pressure (Pa)")
    group.add_argument("--K", help="air resistance coefficient (kg/m): one value or Kx,Ky,Kz")
    group.add_argument("--cd", type=float, help="drag coefficient (-)")
    group.add_argument("--density", type=float, help="air density (kg/m3)")


def _ball_arguments(group) -> None:
    group.add_argument("--mass", type=float, help="ball mass (kg)")
    group.add_argument("--diameter", type=float, help="ball diameter (m)")


def _ground_goal_time_arguments(group) -> None:
    group.add_argument(
        "--ground", help="ground model from models/grounds (grass, turf, rigid) or none (stop at touchdown)"
    )
    group.add_argument("--friction", type=float, help="ball-ground Coulomb friction coefficient mu (-)")
    group.add_argument("--rolling-resistance", type=float, help="rolling resistance coefficient mu_r (-)")
    group.add_argument(
        "--goal", metavar="X,Z",
        help=f"a goal (models/goals/{config.DEFAULT_GOAL}.toml): goal line on the plane x = X, centred on z = Z, "
             "mouth towards -x (m); events post, crossbar, goal, net",
    )
    group.add_argument("--t-end", type=float, help="simulated time (s)")
    group.add_argument("--dt", type=float, help="output sampling interval (s); events do not depend on it")


def _kick_spin_options(args: argparse.Namespace, kick: dict[str, Any]) -> None:
    if args.spin is not None and args.spin_rps is not None:
        raise ParameterError("give the spin once: --spin (rad/s) or --spin-rps (rev/s), not both")
    if args.spin is not None:
        kick["spin"] = tuple(parse_numbers(args.spin, 3, "--spin"))
    if args.spin_rps is not None:
        kick["spin"] = tuple(2 * math.pi * v for v in parse_numbers(args.spin_rps, 3, "--spin-rps"))
    if args.lever_arm is not None:
        kick["lever_arm"] = tuple(parse_numbers(args.lever_arm, 3, "--lever-arm"))
    if args.kick_profile is not None:
        kick["profile"] = args.kick_profile


def _air_options(args: argparse.Namespace, air: dict[str, Any]) -> None:
    if args.drag is not None:
        air["drag"], table = parse_mode(args.drag, DRAG_MODES, "--drag", ("table",))
        if table:
            air["drag_table"] = table
    if args.lift is not None:
        air["lift"], table = parse_mode(args.lift, LIFT_MODES, "--lift", ("table",))
        if table:
            air["lift_table"] = table
    if args.wind_profile is not None:
        air["wind_profile"], table = parse_mode(args.wind_profile, WIND_PROFILES, "--wind-profile", ("table",))
        if air["wind_profile"] == "table" and not table:
            raise ParameterError("--wind-profile table needs its file: table:FILE.csv with columns t,wind_x,wind_y,wind_z")
        if table:
            air["wind_table"] = table
    if args.K is not None:
        if args.cd is not None:
            raise ParameterError(
                "give --K or --cd, not both: --K sets the air resistance K = rho C_d pi d^2 / 8 itself and "
                "would ignore --cd; drop --cd to keep K, or drop --K to derive it from --cd"
            )
        values = parse_numbers(args.K, (1, 3), "--K")
        air["K"] = tuple(values * 3 if len(values) == 1 else values)
    elif args.cd is not None and air.get("K") is not None:
        raise ParameterError(
            "--cd would be ignored: the --config file sets air.K, the air resistance itself; "
            "drop --cd, or K from the config file"
        )
    if args.wind is not None:
        air["wind"] = tuple(parse_numbers(args.wind, 3, "--wind"))
    located = {k: v for k, v in (("altitude", args.altitude), ("temperature_c", args.temperature),
                                 ("pressure", args.pressure)) if v is not None}
    if located:
        if args.density is not None:
            raise ParameterError("give --density, or --altitude/--temperature/--pressure to compute it, not both")
        air.pop("density", None)
        air.update(located)
    elif args.density is not None:
        # an explicit density replaces a standard atmosphere named in the --config file
        for key in ("altitude", "temperature_c", "pressure"):
            air.pop(key, None)
    for option, key in (("cd", "cd"), ("density", "density"), ("spin_decay", "spin_decay"),
                        ("wind_height", "wind_reference_height"), ("roughness", "wind_roughness")):
        if getattr(args, option) is not None:
            air[key] = getattr(args, option)


def _config_sections(path: str) -> dict[str, dict[str, Any]]:
    document = config.read_toml(path)
    return config.scenario_sections(document, path)


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """Build the scenario: defaults, then ``--config``, then the explicit options."""
    sections: dict[str, dict[str, Any]] = {"ball": config.section_values("ball", "paper", "defaults")}
    if args.config:
        for kind, values in _config_sections(args.config).items():
            sections.setdefault(kind, {}).update(values)
    if args.ground is not None:
        sections["ground"] = config.load_ground_values(args.ground)
    elif "ground" not in sections:
        sections["ground"] = config.load_ground_values(DEFAULT_GROUND)
    kick = sections.setdefault("kick", {})
    for option, key in (("v0", "v0"), ("theta", "theta_deg"), ("beta", "beta_deg"), ("kick_duration", "duration")):
        if getattr(args, option) is not None:
            kick[key] = getattr(args, option)
    if args.position is not None:
        kick["position"] = tuple(parse_numbers(args.position, 3, "--position"))
    _kick_spin_options(args, kick)
    air = sections.setdefault("air", {})
    _air_options(args, air)
    ground = sections["ground"]
    for option, key in (("friction", "friction"), ("rolling_resistance", "rolling_resistance")):
        if getattr(args, option) is not None:
            if ground.get("name") == "none":
                raise ParameterError(f"--{option.replace('_', '-')} needs a ground; --ground none has no contact")
            ground[key] = getattr(args, option)
    ball = sections["ball"]
    for option in ("mass", "diameter"):
        if getattr(args, option) is not None:
            ball[option] = getattr(args, option)
    if args.goal is not None:
        x, z = parse_numbers(args.goal, 2, "--goal")
        goal = sections.get("goal") or config.section_values("goal", config.DEFAULT_GOAL, "--goal")
        sections["goal"] = {**goal, "x": x, "z": z}
    simulation = sections.setdefault("simulation", {})
    simulation.setdefault("t_end", DEFAULT_T_END)
    if args.t_end is not None:
        simulation["t_end"] = args.t_end
    if args.dt is not None:
        simulation["dt"] = args.dt
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RangeWarning)
        scenario = config.scenario_from_sections(sections, args.config or "command line")
    problem = scenario_start_problem(scenario)  # impossible input is refused before unusual input is warned about
    if problem:
        raise ParameterError(problem)
    for message in dict.fromkeys(str(w.message) for w in caught if issubclass(w.category, RangeWarning)):
        print(f"soccer: warning: {message}", file=sys.stderr)
    for w in caught:  # anything else goes on as it came
        if not issubclass(w.category, RangeWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return scenario
