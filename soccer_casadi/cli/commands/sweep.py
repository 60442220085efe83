"""``soccer sweep SPEC.toml``: grids and Monte Carlo over kicks, locally or on Dask."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from soccer_casadi.cli.main import UsageError

NAME = "sweep"
HELP = "run a sweep or Monte Carlo study from a spec file into chunked Parquet/CSV"


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", metavar="SPEC.toml", help="sweep spec (see models/sweeps/)")
    parser.add_argument("--output", metavar="DIR", help="folder of chunk files (default: SPEC name + '.out'); "
                        "sound chunks of the same sweep already there are kept (resume)")
    parser.add_argument("--chunk-size", type=int, help="kicks per chunk (overrides the spec)")
    parser.add_argument("--fresh", action="store_true", help="delete the output folder's manifest and chunk files "
                        "first (needed when it holds another sweep: another spec, seed, chunk size or format)")
    backend = parser.add_mutually_exclusive_group()
    backend.add_argument("--dask", choices=["local"], help="start a dask.distributed LocalCluster")
    backend.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="use a running Dask scheduler")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers, at most 4 x the cores "
                        "(with --dask local)")
    parser.add_argument("--plot", metavar="FILE.png", help="write the dispersion figure")
    parser.add_argument("--heatmap", metavar="FILE.png", help="free-kick sweeps ([freekick] in the spec): write the "
                        "heat map of the share of kicks from each spot that go over the wall into the goal")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _sweep_modules():
    """The sweep machinery, which needs the ``sweep`` extra (pyarrow; dask for clusters)."""
    try:
        from soccer_casadi.sweep import run as sweep, spec as sweep_spec, summary as sweep_summary
    except ModuleNotFoundError as missing:
        raise UsageError(
            f"soccer sweep needs {missing.name}: install the sweep extra, pip install 'soccer-casadi[sweep]'"
        ) from None
    return sweep, sweep_spec, sweep_summary


def run(args: argparse.Namespace) -> int:
    sweep, sweep_spec, sweep_summary = _sweep_modules()
    run_sweep, load_spec = sweep.run_sweep, sweep_spec.load_spec
    ground_points = sweep_summary.ground_points
    spot_share_figure, spot_shares = sweep_summary.spot_share_figure, sweep_summary.spot_shares
    if args.chunk_size is not None and args.chunk_size < 1:
        raise UsageError(f"--chunk-size must be >= 1, got {args.chunk_size}")
    most = 4 * (os.cpu_count() or 1)  # each worker is a process with its own kernel; more only add memory
    if not 1 <= args.workers <= most:
        raise UsageError(f"--workers must be from 1 to {most} (4 x the cores), got {args.workers}")
    spec = load_spec(args.spec, args.chunk_size)
    if args.heatmap and spec.freekick is None:
        raise UsageError("--heatmap needs a free-kick sweep: add a [freekick] table to the spec")
    output = Path(args.output) if args.output else Path(args.spec).with_suffix(".out")
    client = cluster = None
    if args.dask or args.scheduler:
        try:
            from dask.distributed import Client, LocalCluster
        except ModuleNotFoundError:
            raise UsageError("--dask/--scheduler need dask.distributed: pip install 'soccer-casadi[sweep]'") from None

        if args.dask:
            cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, dashboard_address=":0")
            client = Client(cluster)
        else:
            try:
                client = Client(args.scheduler, timeout=10)
            except (OSError, ValueError) as exc:  # ValueError: not an address, such as 'garbage'
                raise UsageError(f"cannot reach the Dask scheduler {args.scheduler}: {exc}; give tcp://HOST:PORT") from None
    try:
        run_sweep(spec, output, client=client, progress=not args.quiet, fresh=args.fresh)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    where = "rest" if spec.scenario.ground.enabled else "landing"
    points = ground_points(output, where)
    summary = {"kicks": spec.n_kicks, "chunks": spec.n_chunks, "output": str(output), where: points.as_dict()}
    if args.plot:
        from soccer_casadi.plots.dispersion import dispersion_figure

        summary["figure"] = str(dispersion_figure(points.dispersion, args.plot, what=where, samples=points.sample,
                                                  density=points.density))
    if spec.freekick is not None:
        summary["freekick"] = spot_shares(output).as_dict()
    if args.heatmap:
        summary["heatmap"] = str(spot_share_figure(output, args.heatmap, spec.freekick.goal_line_x,
                                                   spec.freekick.goal_centre_z))
    print(json.dumps(summary, indent=1))
    return 0
