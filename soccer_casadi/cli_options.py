"""Command-line options shared by every ``soccer`` subcommand that simulates a kick.

:func:`add_physics_options` declares them; :func:`scenario_from_args` turns the
parsed options into a :class:`~soccer_casadi.params.Scenario`: the ``--config``
file (if any) first, then each option given on the command line overrides it.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from . import config
from .params import ParameterError, Scenario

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


def add_physics_options(parser: argparse.ArgumentParser) -> None:
    """Declare the kick, ball, air, ground and simulation options."""
    group = parser.add_argument_group("kick, ball, air and ground")
    group.add_argument("--config", metavar="FILE.toml", help="scenario, ball or air file in the models/ format")
    group.add_argument("--v0", type=float, help="launch speed (m/s)")
    group.add_argument("--theta", type=float, help="projectile (elevation) angle (degrees)")
    group.add_argument("--beta", type=float, help="orientation angle, positive towards -z (degrees)")
    group.add_argument("--kick-duration", type=float, help="foot-ball contact time; > 0 adds a kick phase (s)")
    group.add_argument("--position", help="initial centre position X,Y,Z (m); y above the resting height")
    group.add_argument("--drag", help="drag law: paper (per axis) or quadratic")
    group.add_argument("--K", help="air resistance coefficient (kg/m): one value or Kx,Ky,Kz")
    group.add_argument("--cd", type=float, help="drag coefficient (-)")
    group.add_argument("--density", type=float, help="air density (kg/m3)")
    group.add_argument("--mass", type=float, help="ball mass (kg)")
    group.add_argument("--diameter", type=float, help="ball diameter (m)")
    group.add_argument("--ground", help="ground model from models/grounds, or none (stop at touchdown)")
    group.add_argument("--t-end", type=float, help="simulated time (s)")
    group.add_argument("--dt", type=float, help="output sampling interval (s); events do not depend on it")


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
    air = sections.setdefault("air", {})
    if args.drag is not None:
        air["drag"] = args.drag
    if args.K is not None:
        values = parse_numbers(args.K, (1, 3), "--K")
        air["K"] = tuple(values * 3 if len(values) == 1 else values)
    for option in ("cd", "density"):
        if getattr(args, option) is not None:
            air[option] = getattr(args, option)
    ball = sections["ball"]
    for option in ("mass", "diameter"):
        if getattr(args, option) is not None:
            ball[option] = getattr(args, option)
    simulation = sections.setdefault("simulation", {})
    simulation.setdefault("t_end", DEFAULT_T_END)
    if args.t_end is not None:
        simulation["t_end"] = args.t_end
    if args.dt is not None:
        simulation["dt"] = args.dt
    return config.scenario_from_sections(sections, args.config or "command line")
