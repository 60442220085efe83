"""``soccer kicks``: a ball track (CSV or, through kloppy, a provider's file) cut into flights, every kick fitted."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from soccer_casadi.analysis.fitting import DEFAULT_NOISE
from soccer_casadi.analysis.tracking import KLOPPY_PROVIDERS, fit_flights, read_csv, read_kloppy, segment, write_table
from soccer_casadi.cli.main import UsageError
from soccer_casadi.cli.options import add_flight_options, scenario_from_args

NAME = "kicks"
HELP = "cut a ball track into flights and fit every kick: a kick table (CSV, JSON, Parquet) and a pitch figure"

FORMATS = ("csv",) + tuple(f"kloppy-{name}" for name in KLOPPY_PROVIDERS)


def register(parser: argparse.ArgumentParser) -> None:
    """Declare the subcommand's options."""
    parser.add_argument("tracking", metavar="TRACKING", help="the ball track: a CSV t,x,y,z or t,x,z, or a provider's file")
    parser.add_argument("--format", choices=FORMATS, default="csv", help="how to read TRACKING (kloppy-*: needs the tracking extra)")
    parser.add_argument(
        "--kloppy-arg",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a further argument of kloppy's loader, e.g. meta_data=meta.json (repeatable)",
    )
    parser.add_argument(
        "--ground-level", type=float, default=0.0, metavar="M", help="height the provider reports for a resting ball (m, default 0)"
    )
    parser.add_argument("--noise", type=float, default=DEFAULT_NOISE, metavar="M", help=f"expected tracking noise (m, default {DEFAULT_NOISE:g})")
    parser.add_argument("--out", default="kicks-out", metavar="DIR", help="folder for kicks.csv, kicks.json, kicks.parquet, kicks.png")
    parser.add_argument("--no-plot", action="store_true", help="skip the figure")
    parser.add_argument("--json", action="store_true", help="print one JSON object (the summary and the kick table)")
    add_flight_options(parser)
    parser.epilog = (
        "CSV tracks are in the project's axes (x along, z across from the centre spot, y up, y = 0 a resting ball). "
        "The ball and air options set the model every flight is fitted with (the drag scale is estimated on top "
        "of the drag law). Exit status 0 when every fitted kick is trusted, 1 when some are flagged (the table says why)."
    )


def _arguments(pairs: list[str]) -> dict:
    arguments = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise UsageError(f"--kloppy-arg takes NAME=VALUE, got {pair!r}")
        arguments[name.strip()] = value
    return arguments


def run(args: argparse.Namespace) -> int:
    """Read, segment, fit, write; print a summary or the JSON object."""
    began = time.perf_counter()
    if args.wind_profile is not None and args.wind_profile.startswith("table"):
        raise UsageError("--wind-profile table has no use here: a wind time series cannot follow a track's kick times; give --wind")
    scenario = scenario_from_args(args)
    if args.format == "csv":
        if args.kloppy_arg:
            raise UsageError("--kloppy-arg needs a --format kloppy-...")
        track = read_csv(args.tracking)
    else:
        track = read_kloppy(args.tracking, args.format.removeprefix("kloppy-"), args.ground_level, **_arguments(args.kloppy_arg))
    read_time = time.perf_counter() - began
    segmentation = segment(track, scenario)
    rows, results = fit_flights(track, segmentation.flights, scenario, noise=args.noise)
    out = Path(args.out)
    written = write_table(rows, out / "kicks")
    if not args.no_plot:
        from soccer_casadi.plots.tracking import kicks_figure

        written.append(kicks_figure(track, segmentation.flights, results, out / "kicks.png"))
    fit_times = [row["fit_time_s"] for row in rows]
    builds = sum(result.solver.build_time_s for result in results)
    summary = {
        "source": track.source,
        "samples": int(len(track.t)),
        "dimension": 3 if track.has_height else 2,
        "contacts": int(len(segmentation.contacts)),
        "flights": len(segmentation.flights),
        "other_stretches": segmentation.rolls,
        "trusted": sum(row["quality"] == "ok" for row in rows),
        "flagged": sum(row["quality"] != "ok" for row in rows),
        "timing_s": {
            "read": read_time,
            "total": time.perf_counter() - began,
            "fits": sum(fit_times),
            "solver_builds": builds,
            "per_kick_median": sorted(fit_times)[len(fit_times) // 2] if fit_times else None,
        },
        "files": [str(path) for path in written],
        "stretches": [
            {"t_first": float(track.t[s.first]), "t_last": float(track.t[s.last]), "kind": s.kind, "reason": s.reason}
            for s in segmentation.stretches
        ],
        "kicks": [{k: (None if isinstance(v, float) and v != v else v) for k, v in row.items()} for row in rows],
    }
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(
            f"{track.source}: {summary['samples']} samples ({summary['dimension']}D), {summary['contacts']} contacts, "
            f"{summary['flights']} flights fitted ({summary['trusted']} trusted, {summary['flagged']} flagged) "
            f"in {summary['timing_s']['total']:.1f} s"
        )
        for row in rows:
            verdict = "ok" if row["quality"] == "ok" else f"FLAGGED: {row['reasons']}"
            print(
                f"  {row['kick']:>3} t={row['t_kick']:7.2f} s  at ({row['x']:6.1f}, {row['z']:6.1f}) from the {row['start']:<6} "
                f"v0 {row['v0']:5.1f} m/s  theta {row['theta']:5.1f}  beta {row['beta']:7.1f}  drag {row['drag_scale']:.2f}  "
                f"rms {100 * row['residual_rms_m']:.1f} cm  {verdict}"
            )
        print("wrote " + ", ".join(summary["files"]))
    return 0 if summary["flagged"] == 0 else 1
