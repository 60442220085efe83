"""``soccer fit``: estimate the kick (and drag/lift scale factors) from a tracked trajectory CSV."""

from __future__ import annotations

import argparse
import json
import sys

from soccer_casadi.cli.main import UsageError
from soccer_casadi.cli.options import add_physics_options, scenario_from_args
from soccer_casadi.analysis.fitting import DEFAULT_NOISE, SCALE_FORCES, Observations, TrajectoryFit

NAME = "fit"
HELP = (
    "estimate the kick time and place, v0, angles, spin and drag scale from observed positions t,x,y,z or t,x,z "
    "(robust least squares, standard errors, outliers and implausible fits flagged)"
)

_ESTIMATED = {"v0": "--v0", "theta": "--theta", "beta": "--beta", "position": "--position"}


def register(parser: argparse.ArgumentParser) -> None:
    """Declare the subcommand's options."""
    parser.add_argument(
        "observations", metavar="observations.csv", help="CSV with header t,x,y,z or t,x,z (s, m; y up), one flight"
    )
    fit = parser.add_argument_group("fit")
    fit.add_argument(
        "--scale",
        default="drag",
        metavar="drag[,lift]|none",
        help="scale factors to estimate on the drag and/or Magnus lift force (1 = the model as it is; default drag)",
    )
    fit.add_argument(
        "--noise", type=float, default=DEFAULT_NOISE, metavar="M", help=f"expected tracking noise (m, default {DEFAULT_NOISE:g})"
    )
    fit.add_argument(
        "--start",
        choices=("auto", "ground", "air"),
        default="auto",
        help="the kick is on the ground (kick time estimated) or in the air at the first sample; default: from the data",
    )
    fit.add_argument("--plot", metavar="FILE.png", help="write a figure of observed and fitted flight and the residuals")
    fit.add_argument("--verbose", action="store_true", help="show IPOPT's iterations")
    fit.add_argument("--json", action="store_true", help="print one JSON object")
    add_physics_options(parser)
    parser.epilog = (
        "The spin is estimated unless --spin or --spin-rps gives the measured spin. Without a y column the track is "
        "taken as ground-projected: kicked on the ground, ending at a touchdown. --json adds per-sample residuals "
        "and fitted positions (samples) and the verdict (quality)."
    )


def _human(result: dict) -> str:
    lines = [
        f"{result['dimension']}D fit, kick from the {result['start']} at t = {result['t0']:g} s: "
        f"{result['solver']['status']}, {result['solver']['iterations']} iterations"
    ]
    for name, estimate in result["estimates"].items():
        undetermined = "" if estimate["identifiable"] else "  (not identifiable from these data)"
        error = estimate["standard_error"]
        spread = f"+/- {error:.5f}" if error is not None else "(no standard error)"
        lines.append(f"  {name:<11} {estimate['value']:12.5f} {spread}{undetermined}")
    lines.append(
        f"residual rms {result['residual_rms_m'] * 100:.3f} cm, noise estimate {result['sigma_m'] * 100:.3f} cm, "
        f"dof {result['dof']}, outliers {result['outliers']}"
    )
    if result["landing"] is not None:
        landing = result["landing"]
        lines.append(f"landing at t = {landing['t']:.3f} s, x = {landing['position'][0]:.2f} m, z = {landing['position'][2]:.2f} m")
    for name, check in result["verified"].items():
        details = ", ".join(f"{k} {v:.3g}" for k, v in check.items() if k not in ("holds", "reason"))
        lines.append(f"verified  {name}: {'holds' if check['holds'] else 'FAILS'} ({check.get('reason', details)})")
    lines += [f"note  {note}" for note in result["notes"]]
    lines.append("quality: ok" if result["quality"]["ok"] else "quality: NOT TRUSTED: " + "; ".join(result["quality"]["reasons"]))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Fit and print; exit status 0 when the fit is trusted (``quality.ok``), else 1 with the reasons on stderr."""
    for attr, option in _ESTIMATED.items():
        if getattr(args, attr, None) is not None:
            raise UsageError(f"{option} is estimated from the observations; leave it out")
    for attr, option in (("t_end", "--t-end"), ("dt", "--dt")):
        if getattr(args, attr, None) is not None:
            raise UsageError(f"{option} has no use here: the observations set the times; leave it out")
    for attr, option in (("kick_duration", "--kick-duration"), ("kick_profile", "--kick-profile"), ("lever_arm", "--lever-arm")):
        if getattr(args, attr, None) is not None:
            raise UsageError(f"{option} has no use here: the fit covers the flight after the kick; leave it out")
    scales = [s.strip() for s in args.scale.split(",") if s.strip() and s.strip() != "none"]
    unknown = [s for s in scales if s not in SCALE_FORCES]
    if unknown:
        raise UsageError(f"--scale takes drag and/or lift, got {args.scale!r}")
    scenario = scenario_from_args(args)
    observations = Observations.from_csv(args.observations)
    spin_given = args.spin is not None or args.spin_rps is not None
    problem = TrajectoryFit(scenario, observations, scales=scales, fit_spin=not spin_given, noise=args.noise, start=args.start)
    result = problem.solve(verbose=args.verbose)
    if args.plot:
        from soccer_casadi.plots.optimal import fit_figure

        fit_figure(observations, result, problem.predict(result), args.plot)
    summary = result.as_dict()
    print(json.dumps(summary, indent=1) if args.json else _human(summary))
    if not result.quality["ok"]:
        print(f"soccer fit: not trusted: {'; '.join(result.quality['reasons'])}", file=sys.stderr)
        return 1
    return 0
