"""``soccer simulate``: one kick from the foot to rest (or to touchdown without ground)."""

from __future__ import annotations

import argparse
import json

from soccer_casadi.cli.options import add_physics_options, scenario_from_args
from soccer_casadi.simulation.simulator import simulate

NAME = "simulate"
HELP = "simulate one kick and report apex, landing, events and rest"


def register(parser: argparse.ArgumentParser) -> None:
    add_physics_options(parser)
    out = parser.add_argument_group("output")
    out.add_argument("--json", action="store_true", help="print one JSON object")
    out.add_argument("--csv", metavar="FILE", help="write the samples (state, acceleration, forces)")
    out.add_argument("--plot", metavar="FILE.png", help="write a figure of the trajectory")


def _conditions(scenario) -> dict:
    """The air and ground the kick was simulated with (SI units)."""
    air = scenario.air
    out = {
        "air": {"density": air.density, "viscosity": air.viscosity, "drag": air.drag, "lift": air.lift,
                "wind": list(air.wind), "wind_profile": air.wind_profile},
        "ground": scenario.ground.name,
    }
    if air.located:
        out["air"].update(altitude=air.altitude, temperature_c=air.temperature_c, pressure=air.pressure)
    return out


def _human(summary: dict) -> str:
    lines = []
    air = summary["conditions"]["air"]
    lines.append(
        f"air       rho = {air['density']:.4f} kg/m3, drag {air['drag']}, lift {air['lift']}, "
        f"wind {air['wind_profile']} ({air['wind'][0]:g}, {air['wind'][1]:g}, {air['wind'][2]:g}) m/s"
    )
    if "apex" in summary:
        a = summary["apex"]
        lines.append(f"apex      t = {a['t']:.4f} s  at ({a['position'][0]:.3f}, {a['position'][1]:.3f}, {a['position'][2]:.3f}) m")
    if "landing" in summary:
        l = summary["landing"]
        lines.append(
            f"landing   t = {l['t']:.4f} s  at ({l['position'][0]:.3f}, {l['position'][1]:.3f}, {l['position'][2]:.3f}) m"
            f"  range R = {l['range']:.3f} m"
        )
    if "rest" in summary:
        r = summary["rest"]
        lines.append(
            f"rest      t = {r['t']:.4f} s  at ({r['position'][0]:.3f}, {r['position'][1]:.3f}, {r['position'][2]:.3f}) m"
            f"  distance {r['distance']:.3f} m"
        )
    kinds: dict[str, int] = {}
    for event in summary["events"]:
        kinds[event["kind"]] = kinds.get(event["kind"], 0) + 1
    lines.append("events    " + ", ".join(f"{k} x{n}" for k, n in kinds.items()))
    final = summary["final"]
    lines.append(f"end       t = {final['t']:.4f} s  phase {final['phase']}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    trajectory = simulate(scenario)
    if args.csv:
        trajectory.to_csv(args.csv)
    if args.plot:
        from soccer_casadi.plots.figures import trajectory_figure

        trajectory_figure(trajectory, args.plot)
    summary = trajectory.summary()
    summary["conditions"] = _conditions(scenario)
    print(json.dumps(summary, indent=1) if args.json else _human(summary))
    return 0
