"""The engines of the cross-engine conformance suite (``tests/test_conformance.py``), one vocabulary.

Each engine runs a :class:`~soccer_casadi.model.params.Scenario` and returns a
:class:`Run`: the events it reports (kind, time, position), its event counts per
kind, the ball's position on the communication grid, where it ended, and where
it first crossed each vertical plane asked for. :func:`deviations` measures one
run against the ``simulate()`` run of the same scenario.

How each engine reports events:

* ``simulate`` -- :attr:`Trajectory.events` (exact, Newton to 1e-12 s).
* ``batch`` -- ``simulate_batch``: counts per kind, and the first touchdown,
  apex and rest with their positions; planes natively. It runs without an output
  grid (its default use) for the events, and again on the grid for the positions.
* FMUs (fmpy) -- the FMU's ``logEvents`` log, one line per event:
  ``t = %.12g s: <kind>, <phase> -> <phase> at (%g, %g, %g) m``. The time has
  12 significant digits; the position only 6 (``%g``), so event positions from
  the log are compared within the printing's resolution on top of the
  tolerance, and positions are also compared at full precision on the
  communication grid (the ``x, y, z`` outputs). Plane crossings are what a
  co-simulation master computes from the outputs: the first sign change of
  ``n . x - d`` on the grid, closed on the cubic Hermite interpolant of the
  position and velocity outputs.

FMUs are built once per (FMI version, model structure) by :class:`FmuCache`;
parameters are set as start values, so scenarios that differ only in numbers
share one FMU.
"""

from __future__ import annotations

import inspect
import json
import os
import re
import subprocess
import sys
import threading
from collections import Counter
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import fmpy
import numpy as np

from soccer_casadi import Scenario, simulate, simulate_batch
from soccer_casadi.batch import kernel as batch_kernel
from soccer_casadi.fmu.export import scenario_json
from soccer_casadi.fmu.variables import WIND_PARAMETERS, fmu_interface
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.structure import structure_of
from soccer_casadi.optimal.problem import plane_crossing

#: The five engines, in the order of the report's columns.
ENGINES = ("simulate", "batch", "fmi2_cs", "fmi3_cs", "fmi2_me")
FMU_ENGINES = {"fmi2_cs": (2, "CoSimulation"), "fmi3_cs": (3, "CoSimulation"), "fmi2_me": (2, "ModelExchange")}
#: Communication step / output interval of the FMU runs and sampling of the references (s).
GRID = 0.01
#: Tolerance asked of the FMU's own co-simulation solver (DOPRI5), as ``soccer fmu check`` does.
CS_TOLERANCE = 1e-10
#: fmpy CVode relative tolerance for model exchange, as ``soccer fmu check`` does (the FMU's
#: default experiment tolerance; 1e-9 runs out of fmpy's 500 CVode steps per interval on spin).
ME_TOLERANCE = 1e-8
OUTPUTS = ["x", "y", "z", "vx", "vy", "vz", "phase", "event_count", "last_event_time"]
_EVENT_LINE = re.compile(r"^t = (\S+) s: (\w+)[, ].* at \((\S+), (\S+), (\S+)\) m")


@dataclass
class Run:
    """One engine's run of one scenario.

    Attributes
    ----------
    events : list of (kind, t, position) or None
        Every event in order; ``None`` if the engine reports only counts (batch).
    counts : Counter
        Events per kind.
    first : dict
        kind -> (t, position) of the first event of that kind the engine reports.
    grid_t, grid_position : numpy.ndarray or None
        Positions (G, 3) at communication points (G,), full precision.
    final_t, final_position : float, numpy.ndarray
        Where the run ended (rest, the end of the flight without ground, or t_end).
    planes : list of (t, position) or None
        First crossing of each plane asked for; None per plane if never crossed.
    event_position_resolution : list of numpy.ndarray
        Per event, the printing resolution (m) of each position component (empty when exact).
    status : str
        "ok" or what went wrong.
    note : str
        How the engine was run, where that is not its usual front door.
    """

    events: list | None
    counts: Counter
    first: dict
    grid_t: np.ndarray | None
    grid_position: np.ndarray | None
    final_t: float
    final_position: np.ndarray
    planes: list = field(default_factory=list)
    event_position_resolution: list = field(default_factory=list)
    status: str = "ok"
    note: str = ""


def _first_of(events) -> dict:
    first: dict = {}
    for kind, t, position in events:
        first.setdefault(kind, (t, position))
    return first


def run_simulate(scenario: Scenario, planes: Sequence = ()) -> Run:
    """``simulate()`` sampled on :data:`GRID`: the reference."""
    trajectory = simulate(scenario, dt=GRID)
    events = [(e.kind, float(e.t), np.asarray(e.position, float)) for e in trajectory.events]
    crossings = []
    for nx, nz, d in planes:
        norm = float(np.hypot(nx, nz))
        hit = plane_crossing(trajectory, (nx / norm, 0.0, nz / norm), d / norm)
        crossings.append(None if hit is None else (float(hit[0]), np.asarray(hit[1], float)))
    return Run(
        events=events, counts=Counter(kind for kind, _, _ in events), first=_first_of(events),
        grid_t=np.asarray(trajectory.t), grid_position=np.asarray(trajectory.position),
        final_t=float(trajectory.t[-1]), final_position=np.asarray(trajectory.position[-1]), planes=crossings,
    )


#: Whether ``simulate_batch`` takes a goal (it did not when the goal frame came in).
BATCH_TAKES_GOAL = "goal" in inspect.signature(simulate_batch).parameters


def run_batch(scenario: Scenario, planes: Sequence = ()) -> Run:
    """``simulate_batch`` of the one kick of ``scenario`` (its kick, ball, air, ground and t_end).

    A scenario with a goal runs through ``BatchKernel(scenario)`` and the model's launch map
    while ``simulate_batch`` has no ``goal`` argument (as tests/test_goal_frame.py does).
    """
    kick = scenario.kick
    goal = getattr(scenario, "goal", None)
    plane_rows = list(planes) if planes else None
    if goal is not None and not BATCH_TAKES_GOAL:
        kernel = batch_kernel.BatchKernel(scenario)
        launch = np.array([[kick.v0, kick.theta_deg, kick.beta_deg, *kick.spin]])
        x0, p, phase0 = kernel.model.launch.many(launch, np.array([kick.position], float), kernel.parameter_matrix(1))

        def call(dt):
            return kernel.run(x0, p, phase0, t_end=scenario.settings.t_end, dt=dt, planes=plane_rows)

        note = "BatchKernel(scenario): simulate_batch takes no goal"
    else:
        def call(dt):
            return simulate_batch(
                [kick.v0], kick.theta_deg, kick.beta_deg, np.asarray(kick.spin, float),
                ball=scenario.ball, air=scenario.air, ground=scenario.ground, kick=kick,
                t_end=scenario.settings.t_end, dt=dt, planes=plane_rows,
                **({"goal": goal} if goal is not None else {}),
            )

        note = ""
    result = call(None)
    # the same kick sampled on the grid: positions at full precision (the grid also ends the
    # kernel's fixed steps on its points, so its events are checked to be the same ones)
    sampled = call(GRID)
    valid = sampled.sample_phase[0] >= 0
    grid_t, grid_position = sampled.sample_t[valid], sampled.samples[0, valid, :3]
    kinds = getattr(result, "event_kinds", None) or batch_kernel.EVENT_KINDS
    if len(kinds) != result.event_counts.shape[1]:
        raise AssertionError(f"batch: {result.event_counts.shape[1]} count columns but kinds {kinds}")
    counts = Counter({kind: int(result.event_counts[0, i]) for i, kind in enumerate(kinds)
                      if result.event_counts[0, i]})
    first = {}
    for kind, t, position in (("touchdown", result.landing_t, result.landing_position),
                              ("apex", result.apex_t, result.apex_position),
                              ("rest", result.rest_t, result.rest_position)):
        if t is not None and np.isfinite(t[0]):
            first[kind] = (float(t[0]), np.asarray(position[0], float))
    crossings = []
    for k in range(len(planes)):
        t = float(result.plane_t[0, k])
        crossings.append(None if not np.isfinite(t) else (t, np.asarray(result.plane_position[0, k], float)))
    status = f"status {int(result.status[0])}" if result.status[0] else "ok"
    if status == "ok" and (sampled.status[0] or not np.array_equal(sampled.event_counts, result.event_counts)):
        status = (f"sampled on a {GRID} s grid: status {int(sampled.status[0])}, counts "
                  f"{sampled.event_counts[0].tolist()} instead of {result.event_counts[0].tolist()}")
    return Run(
        events=None, counts=counts, first=first, grid_t=grid_t, grid_position=grid_position,
        final_t=float(result.final_t[0]), final_position=np.asarray(result.final_state[0, :3], float),
        planes=crossings, status=status, note=note,
    )


def fmu_start_values(scenario: Scenario) -> dict[str, float]:
    """Every FMU parameter, the position states and the wind inputs, as ``scenario`` gives them."""
    model = HybridModel(scenario)
    interface = fmu_interface(model)
    values = {v.name: float(v.start) for v in interface.of_kind("parameter")}
    values.update(zip("xyz", (float(c) for c in scenario.kick.position)))
    nominal = model.layout.values()
    values.update({name: float(nominal[model.layout.index(name)]) for name in WIND_PARAMETERS})
    return values


class FmuCache:
    """FMUs built once per (FMI version, :func:`structure_of`), extracted once, in ``folder``.

    :meth:`prebuild` starts the builds in the background (gcc, which takes nearly all of a
    build's ~2 s, runs outside the GIL), so the tests that need no FMU run meanwhile;
    :meth:`get` waits for the build it needs.
    """

    def __init__(self, folder: Path, workers: int | None = None) -> None:
        self.folder = Path(folder)
        self._futures: dict[tuple, Future] = {}
        self._lock = threading.Lock()
        self._pool = ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1)

    @property
    def builds(self) -> int:
        """How many FMUs were built (or are being built)."""
        return len(self._futures)

    def prebuild(self, wanted: Sequence[tuple[Scenario, int]]) -> None:
        """Start building the distinct FMUs of ``(scenario, version)`` pairs, in this order."""
        for scenario, version in wanted:
            self._future(scenario, version)

    def close(self) -> None:
        """Wait for the builds under way and stop the workers."""
        self._pool.shutdown(wait=True, cancel_futures=True)

    def _future(self, scenario: Scenario, version: int) -> Future:
        key = (version, structure_of(scenario))
        with self._lock:
            if key not in self._futures:
                path = self.folder / f"conformance{len(self._futures)}_fmi{version}.fmu"
                self._futures[key] = self._pool.submit(self._build, key[1], version, path)
            return self._futures[key]

    @staticmethod
    def _build(scenario: Scenario, version: int, path: Path) -> tuple[Path, tuple[str, ...]]:
        """Build in a child process: CasADi's symbolic core is not thread-safe, and the tests
        that run meanwhile on the main thread build expressions of their own."""
        spec = path.with_suffix(".json")
        spec.write_text(scenario_json(scenario))
        child = subprocess.run([sys.executable, "-c", _BUILD_SCRIPT, str(spec), str(version), str(path)],
                               check=True, capture_output=True, text=True)
        names = tuple(json.loads(child.stdout))
        return Path(fmpy.extract(str(path), unzipdir=str(path.with_suffix("")))), names

    def get(self, scenario: Scenario, version: int) -> Path:
        """The extracted FMU folder for ``scenario``'s structure; checks its variables are the scenario's."""
        folder, built_names = self._future(scenario, version).result()
        names = tuple(v.name for v in fmu_interface(HybridModel(scenario)).variables)
        if built_names != names:
            raise AssertionError(f"the FMU cache key misses a structural choice: variables differ for "
                                 f"{structure_of(scenario)}")
        return folder


#: What :meth:`FmuCache._build`'s child process runs: scenario JSON, FMI version, FMU path in;
#: the FMU's interface variable names out, as JSON on stdout.
_BUILD_SCRIPT = """
import sys
from pathlib import Path
import json
from soccer_casadi.fmu.export import build_fmu, scenario_from_json
from soccer_casadi.fmu.variables import fmu_interface
from soccer_casadi.model.hybrid import HybridModel
scenario = scenario_from_json(Path(sys.argv[1]).read_text(), sys.argv[1])
build_fmu(scenario, int(sys.argv[2]), sys.argv[3])
print(json.dumps([v.name for v in fmu_interface(HybridModel(scenario)).variables]))
"""


def printed_resolution(position: np.ndarray) -> np.ndarray:
    """Half a unit in the last place of each component printed with ``%g`` (6 significant digits)."""
    magnitude = np.abs(position)
    exponent = np.floor(np.log10(np.where(magnitude > 0, magnitude, 1.0)))
    return np.where(magnitude > 0, 0.5 * 10.0 ** (exponent - 5), 0.0)


def _hermite_crossing(t, x, v, normal, d):
    """First time n.x rises through d on the Hermite interpolant of samples (t, x, v); None if never."""
    s = x @ normal - d
    for i in range(len(t) - 1):
        h = t[i + 1] - t[i]
        if h <= 0 or not (s[i] < 0.0 <= s[i + 1]):
            continue

        def at(u):
            h00, h10, h01, h11 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2
            return h00 * x[i] + h10 * h * v[i] + h01 * x[i + 1] + h11 * h * v[i + 1]

        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if at(mid) @ normal - d < 0.0:
                lo = mid
            else:
                hi = mid
        u = 0.5 * (lo + hi)
        return float(t[i] + u * h), at(u)
    return None


def run_fmu(cache: FmuCache, engine: str, scenario: Scenario, planes: Sequence = ()) -> Run:
    """One FMU interface through fmpy, parameters as start values, events from its log."""
    version, fmi_type = FMU_ENGINES[engine]
    folder = cache.get(scenario, version)
    lines: list[str] = []
    if version == 2:
        def logger(env, name, status, category, message):
            lines.append(message.decode())
    else:
        def logger(env, status, category, message):
            lines.append(message.decode())
    result = fmpy.simulate_fmu(
        str(folder), fmi_type=fmi_type, stop_time=scenario.settings.t_end, output_interval=GRID, step_size=GRID,
        relative_tolerance=CS_TOLERANCE if fmi_type == "CoSimulation" else ME_TOLERANCE,
        start_values=fmu_start_values(scenario), output=OUTPUTS, debug_logging=True, logger=logger,
    )
    events, resolution = [], []
    for line in lines:
        match = _EVENT_LINE.match(line)
        if match:
            position = np.array([float(match.group(i)) for i in (3, 4, 5)])
            events.append((match.group(2), float(match.group(1)), position))
            resolution.append(printed_resolution(position))
    t = np.asarray(result["time"])
    x = np.column_stack([result[a] for a in "xyz"])
    v = np.column_stack([result[a] for a in ("vx", "vy", "vz")])
    # model exchange records a row before and after each event: keep one row per time
    keep = np.concatenate([[True], np.diff(t) > 0])
    crossings = []
    for nx, nz, d in planes:
        norm = float(np.hypot(nx, nz))
        crossings.append(_hermite_crossing(t[keep], x[keep], v[keep], np.array([nx, 0.0, nz]) / norm, d / norm))
    counts = np.asarray(result["event_count"], int)
    # fmpy's model-exchange loop stops at an event that ends the simulation (touchdown without a
    # ground) before it records the outputs after it: the last row still counts one event less
    ended = any(line.endswith("the simulation ends") for line in lines)
    recorded = len(events) - (1 if ended and fmi_type == "ModelExchange" else 0)
    status = "ok" if counts[-1] == recorded else f"event_count output {counts[-1]} but {len(events)} events logged"
    last = float(result["last_event_time"][-1])
    if status == "ok" and recorded and abs(last - events[recorded - 1][1]) > 1e-9 * max(1.0, last):
        status = f"last_event_time output {last!r} but the log's event {recorded} is at {events[recorded - 1][1]!r}"
    return Run(
        events=events, counts=Counter(kind for kind, _, _ in events), first=_first_of(events),
        grid_t=t, grid_position=x, final_t=float(t[-1]), final_position=x[-1], planes=crossings,
        event_position_resolution=resolution, status=status,
    )


def run_engine(engine: str, scenario: Scenario, planes: Sequence = (), cache: FmuCache | None = None) -> Run:
    """Run ``scenario`` through one of :data:`ENGINES`."""
    if engine == "simulate":
        return run_simulate(scenario, planes)
    if engine == "batch":
        return run_batch(scenario, planes)
    return run_fmu(cache, engine, scenario, planes)


@dataclass(frozen=True)
class Deviations:
    """Largest differences of one run from the reference (s and m); NaN where nothing was compared.

    ``event_position`` is what exceeds the printing resolution of an FMU's log (the
    raw difference for the other engines). The FMU logs the position after the
    event's reset, ``simulate()`` the one before: the rolling reset puts the ball
    on y = 0 (it was ~0.3 mm into the ground), so y of ``rolling`` events from a
    log is not compared (it is compared on the grid).
    """

    event_time: float
    rest_time: float
    event_position: float
    grid_position: float
    final_position: float
    plane_time: float
    plane_position: float

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def _max(values) -> float:
    values = list(values)
    return float(max(values)) if values else float("nan")


def kinds_mismatch(reference: Run, run: Run) -> str | None:
    """Why the events differ in kind or number (None if they agree)."""
    if run.counts != reference.counts:
        return f"counts {dict(run.counts)} vs simulate {dict(reference.counts)}"
    if run.events is not None:
        kinds, expected = [e[0] for e in run.events], [e[0] for e in reference.events]
        if kinds != expected:
            return f"sequence {kinds} vs simulate {expected}"
    else:
        missing = {"touchdown", "apex", "rest"} & set(reference.first) - set(run.first)
        if missing:
            return f"no first {', '.join(sorted(missing))} reported"
    return None


def deviations(reference: Run, run: Run) -> Deviations:
    """Event times and positions (all events, or the first of each kind the engine gives), grid, end, planes."""
    if run.events is not None:
        pairs = list(zip(reference.events, run.events))
    else:
        pairs = [((k, *reference.first[k]), (k, *run.first[k])) for k in run.first if k in reference.first]
    printed = run.event_position_resolution
    position_errors = []
    for k, ((kind, _, expected), (_, _, got)) in enumerate(pairs):
        excess = np.abs(got - expected)
        if printed:
            excess = np.maximum(excess - printed[k], 0.0)
            if kind == "rolling":
                excess[1] = 0.0
        position_errors.append(float(np.max(excess)))
    grid = float("nan")
    if run.grid_t is not None:
        errors = []
        for i, t in enumerate(run.grid_t):
            j = int(np.searchsorted(reference.grid_t, t - 1e-9))
            if j < len(reference.grid_t) and abs(reference.grid_t[j] - t) <= 1e-9:
                errors.append(float(np.max(np.abs(run.grid_position[i] - reference.grid_position[j]))))
        grid = _max(errors)
    plane_pairs = [(a, b) for a, b in zip(reference.planes, run.planes) if a is not None and b is not None]
    return Deviations(
        event_time=_max(abs(a[1] - b[1]) for a, b in pairs if a[0] != "rest"),
        rest_time=_max(abs(a[1] - b[1]) for a, b in pairs if a[0] == "rest"),
        event_position=_max(position_errors),
        grid_position=grid,
        final_position=float(np.max(np.abs(run.final_position - reference.final_position))),
        plane_time=_max(abs(a[0] - b[0]) for a, b in plane_pairs),
        plane_position=_max(float(np.max(np.abs(a[1] - b[1]))) for a, b in plane_pairs),
    )

