"""``soccer sensitivity``: Jacobians of apex, landing and rest w.r.t. the parameters, through the events."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from soccer_casadi.cli.main import UsageError
from soccer_casadi.cli.options import add_physics_options, scenario_from_args
from soccer_casadi.analysis.sensitivity import SensitivityAnalysis, SensitivityResult

NAME = "sensitivity"
HELP = "derivatives of apex, landing, rest, any event or a plane crossing w.r.t. the kick and model parameters"

#: Figure of elasticities written when neither --json nor --plot is given.
DEFAULT_PLOT = "sensitivity.png"
#: Figure of the landing dispersion written for --sigma when neither --json nor --dispersion-plot is given.
DEFAULT_DISPERSION_PLOT = "dispersion.png"


def register(parser: argparse.ArgumentParser) -> None:
    add_physics_options(parser)
    what = parser.add_argument_group("what to differentiate")
    what.add_argument(
        "--parameters",
        metavar="A,B,...",
        help="parameters, named as the CLI options (v0, theta, beta, spin_x, K, cd, mass, wind_x, stiffness, ...); "
        "default: the kick and every physical parameter of the model",
    )
    what.add_argument(
        "--outputs",
        metavar="A,B,...",
        help="outputs <event>.<field>: apex, landing, rest, <kind>[n] or plane_x=<m> / plane_z=<m>, "
        "field t, x, y, z, vx, ..., wz or range (e.g. landing.x,touchdown[2].t,plane_x=40.y); "
        "default: apex, landing and rest",
    )
    what.add_argument("--sigma", metavar="NAME=S,...", help="standard deviations (units as the CLI takes them), e.g. v0=0.5,theta=1,beta=1: adds the linearised covariance of the landing point")
    what.add_argument("--dispersion-of", metavar="EVENT", default="landing", help="whose point the --sigma covariance is of: landing (default), rest, touchdown[2], ...")
    what.add_argument("--check", action="store_true", help="also compute central differences of re-simulations and report the largest difference")
    what.add_argument("--tolerance", type=float, default=1e-12, help="tolerance of the forward-sensitivity integrators (default 1e-12)")
    out = parser.add_argument_group("output")
    out.add_argument("--json", action="store_true", help='print {"outputs", "parameters", "jacobian", ...} as JSON')
    out.add_argument("--plot", metavar="FILE.png", help=f"figure of the elasticities (default without --json: {DEFAULT_PLOT})")
    out.add_argument("--dispersion-plot", metavar="FILE.png", help=f"landing dispersion ellipse on the pitch, with --sigma (default without --json: {DEFAULT_DISPERSION_PLOT})")


def _names(text: str | None, option: str) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise UsageError(f"{option} takes comma-separated names without empty entries, got {text!r}")
    return names


def _table(result: SensitivityResult) -> str:
    width = max(10, *(len(o) + 1 for o in result.outputs))
    header = f"{'d(row)/d(column)':<22}" + "".join(f"{o:>{width}}" for o in result.outputs)
    units = f"{'':<22}" + "".join(f"{'[' + u + ']':>{width}}" for u in result.output_units)
    lines = [header, units, f"{'value':<22}" + "".join(f"{v:>{width}.5g}" for v in result.values)]
    # Round-off of structurally zero derivatives (1e-30 and the like) is shown as 0.
    negligible = 1e-12 * np.max(np.abs(result.jacobian), axis=1)
    for j, (name, unit) in enumerate(zip(result.parameters, result.parameter_units)):
        label = f"per {unit} {name}"
        cells = ("0" if abs(v) <= small else f"{v:.4g}" for v, small in zip(result.jacobian[:, j], negligible))
        lines.append(f"{label:<22}" + "".join(f"{c:>{width}}" for c in cells))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from soccer_casadi.analysis.uncertainty import dispersion_from_result, ground_point_outputs, parse_sigmas

    scenario = scenario_from_args(args)
    parameters = _names(args.parameters, "--parameters")
    outputs = _names(args.outputs, "--outputs")
    sigmas = parse_sigmas(args.sigma) if args.sigma is not None else None
    if sigmas is None and args.dispersion_plot:
        raise UsageError("--dispersion-plot needs --sigma (the standard deviations of the kick parameters)")
    point = ground_point_outputs(args.dispersion_of)
    if sigmas is not None:
        if parameters is not None:
            parameters += [n for n in sigmas if n not in parameters]
        if outputs is not None:
            outputs += [o for o in point if o not in outputs]
    analysis = SensitivityAnalysis(scenario, parameters, outputs, tolerance=args.tolerance)
    if sigmas is not None and any(o not in (r.name for r in analysis.requests) for o in point):
        analysis.check_available(point)  # says why, if the kick has no such event
        raise UsageError(f"--sigma needs {' and '.join(point)}: add them to --outputs")
    print(
        f"soccer sensitivity: {len(analysis.requests)} outputs x {len(analysis.inputs.names)} parameters "
        f"through {sum(s.guard is not None for s in analysis.segments)} events ...",
        file=sys.stderr,
    )
    result = analysis.run()
    report = result.as_dict()
    if args.check:
        difference = result.jacobian - analysis.central_differences()
        # Scaled like an elasticity, with 1 (m, s, unit) as the floor of both scales:
        # zero-valued outputs (landing.y) and parameters (wind) stay meaningful.
        scaled = difference * np.maximum(np.abs(result.parameter_values), 1.0) / np.maximum(np.abs(result.values), 1.0)[:, None]
        report["check"] = {
            "method": "central differences of re-simulations, step 1e-4 * max(|p|, 1)",
            "max_abs_difference": float(np.max(np.abs(difference))),
            "max_scaled_difference": float(np.max(np.abs(scaled))),
        }
    uncertainty = dispersion_from_result(result, sigmas, args.dispersion_of) if sigmas is not None else None
    if uncertainty is not None:
        report["uncertainty"] = uncertainty.as_dict()
    plot = args.plot or (None if args.json else DEFAULT_PLOT)
    if plot:
        from soccer_casadi.plots.sensitivity import elasticity_figure

        report["plot"] = str(elasticity_figure(result, plot))
    if uncertainty is not None:
        dispersion_plot = args.dispersion_plot or (None if args.json else DEFAULT_DISPERSION_PLOT)
        if dispersion_plot:
            from soccer_casadi.plots.dispersion import dispersion_figure

            figure = dispersion_figure(uncertainty.dispersion, dispersion_plot, what=uncertainty.event,
                                       note=f"sigma: {uncertainty.describe_sigmas()}", track=uncertainty.ground_track())
            report["dispersion_plot"] = str(figure)
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    print(_table(result))
    if "check" in report:
        c = report["check"]
        print(
            f"check     central differences: largest difference {c['max_abs_difference']:.3g},"
            f" scaled by max(|p|,1)/max(|y|,1): {c['max_scaled_difference']:.3g}"
        )
    if uncertainty is not None:
        u = report["uncertainty"]
        axes, angle = uncertainty.dispersion.ellipse(0.95)
        print(
            f"{u['event']:<9} ({u['point'][0]:.3f}, {u['point'][1]:.3f}) m  std x {u['std'][0]:.3f} m, z {u['std'][1]:.3f} m,"
            f" 95 % ellipse {axes[0]:.3f} m x {axes[1]:.3f} m at {angle:.1f} deg"
        )
        if "dispersion_plot" in report:
            print(f"figure    {report['dispersion_plot']}")
    if plot:
        print(f"figure    {report['plot']} (elasticities)")
    return 0
