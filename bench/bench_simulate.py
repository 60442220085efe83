"""Speed of the exact-event simulator ``simulate()`` against SciPy ``solve_ivp``, in one process.

The kick of issue 11: v0 = 20 m/s, theta = 30 deg, beta = 30 deg, quadratic drag,
no lift, no spin decay. Timed in this process, each the median of repeated runs:

* SciPy: ``solve_ivp`` (DOP853, and RK45, rtol = atol = 1e-10) with a terminal
  touchdown event, on the same flight written in NumPy (the baseline);
* ``simulate()``, flight to touchdown (no ground; the default output grid,
  dt = 0.01 s);
* ``simulate()``, the same kick bouncing, skidding and rolling to rest on
  grass (t_end = 30 s);
* the same two with a new kick each call (v0 varied): a scenario of the same
  structure, which runs on the same simulator (``simulator_for``; an earlier
  ``--against`` simulator may rebuild the model and reuse only the integrators).

Ratios are against the SciPy flights of the same run (DOP853, the faster, and
RK45, solve_ivp's default). The CasADi
Function evaluations of one ``simulate()`` are counted too (Python-level calls
and in-place buffer evaluations; each integrator evaluation is one restart of
CVODES/IDAS). On the shared machine absolute times vary with its load; the
ratios are the numbers to compare. Run::

    python3 bench/bench_simulate.py [--repeats 21]

``--against FILE`` also times an earlier ``simulator.py`` (say
``git show 77f23e7:soccer_casadi/simulation/simulator.py > /tmp/before.py``)
on the four ``simulate()`` workloads, alternating call by call with the current
one and RK45, so a loaded machine slows all alike. ``--against-explicit STICK`` builds the earlier
simulator's models with that ``EXPLICIT_PHASES`` of ``model/hybrid.py`` (the
phases its integrators got as ODEs at that commit), comma-separated.

``BENCH_CLOCK=wall`` times wall-clock instead of the CPU time of this thread.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import os
import statistics
import time

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from soccer_casadi.model import hybrid
from soccer_casadi.model.components import Phase
from soccer_casadi.model.config import load_ground
from soccer_casadi.model.params import Air, Ball, Ground, Kick, Scenario, Settings
from soccer_casadi.model.physics.kick import launch_velocity_of
from soccer_casadi.simulation import simulator

AIR = Air(lift="none", spin_decay=0.0)
KICK = Kick(v0=20.0, theta_deg=30.0, beta_deg=30.0)
FLIGHT = Scenario(air=AIR, ground=Ground(name="none"), kick=KICK)
GRASS = Scenario(air=AIR, ground=load_ground("grass"), kick=KICK, settings=Settings(t_end=30.0))
BALL = Ball()
K_OVER_M = AIR.density * AIR.cd * math.pi * BALL.diameter**2 / 8 / BALL.mass  # Eq. 2.6 over m (1/m)

#: Clock of the measurements: the CPU time of this thread by default (the simulator and
#: SciPy both run in it), which a loaded shared machine disturbs less than wall time.
CLOCK = time.perf_counter if os.environ.get("BENCH_CLOCK") == "wall" else time.thread_time


def median_time(run, repeats: int) -> tuple[float, object]:
    """Median time (s) of ``repeats`` calls of ``run`` after one warm-up call, and its last result."""
    result = run()
    times = []
    for _ in range(repeats):
        began = CLOCK()
        result = run()
        times.append(CLOCK() - began)
    return statistics.median(times), result


def scipy_flight(method: str) -> float:
    """Touchdown time (s) of the flight by ``solve_ivp`` with a terminal event (NumPy right-hand side)."""
    gravity = np.array([0.0, AIR.gravity, 0.0])

    def rhs(t, s):
        v = s[3:6]
        return np.concatenate([v, -K_OVER_M * math.sqrt(v @ v) * v - gravity])

    def touchdown(t, s):
        return s[1] if t > 0 else 1.0

    touchdown.terminal, touchdown.direction = True, -1
    start = np.concatenate([np.zeros(3), launch_velocity_of(KICK)])
    solution = solve_ivp(rhs, (0.0, 20.0), start, method=method, rtol=1e-10, atol=1e-10, events=touchdown)
    return float(solution.t_events[0][0])


def count_calls(run) -> int:
    """CasADi Function evaluations during ``run()``: Python-level calls plus in-place buffer evaluations."""
    counted = [0]
    patched = [(ca.Function, "__call__")]
    if hasattr(simulator, "_Buffered"):
        patched.append((simulator._Buffered, "__call__"))
    originals = [getattr(owner, name) for owner, name in patched]

    def counting(original):
        def call(self, *args, **kwargs):
            counted[0] += 1
            return original(self, *args, **kwargs)

        return call

    for (owner, name), original in zip(patched, originals):
        setattr(owner, name, counting(original))
    try:
        run()
    finally:
        for (owner, name), original in zip(patched, originals):
            setattr(owner, name, original)
    return counted[0]


def new_kicks(scenario: Scenario, module=simulator):
    """A run that simulates ``scenario`` with a different launch speed each call (``module.simulate``)."""
    speeds = iter(np.linspace(19.0, 21.0, 10_000))

    def run():
        return module.simulate(dataclasses.replace(scenario, kick=dataclasses.replace(KICK, v0=float(next(speeds)))))

    return run


def load_simulator(path: str):
    """The simulator module in file ``path`` (an earlier ``simulator.py``), loaded under a name of its own."""
    spec = importlib.util.spec_from_file_location("simulator_against", path)
    if spec is None or not os.path.isfile(path):
        raise ImportError("not a Python file")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def built_with(explicit: frozenset, run):
    """``run`` whose first call (the one that builds its models) sees ``hybrid.EXPLICIT_PHASES = explicit``."""
    built = [False]

    def call():
        if built[0]:
            return run()
        saved, hybrid.EXPLICIT_PHASES = hybrid.EXPLICIT_PHASES, explicit
        try:
            return run()
        finally:
            hybrid.EXPLICIT_PHASES, built[0] = saved, True

    return call


def alternating(runs: dict, repeats: int) -> dict:
    """Median time (s) of each run in ``runs`` (name -> callable), called in turn ``repeats`` times after a warm-up."""
    for run in runs.values():
        run()
    times = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            began = CLOCK()
            run()
            times[name].append(CLOCK() - began)
    return {name: statistics.median(values) for name, values in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21)
    parser.add_argument("--against", metavar="FILE", help="an earlier simulator.py to time on the grass kick, alternately")
    parser.add_argument(
        "--against-explicit", metavar="PHASES", help="EXPLICIT_PHASES for the --against simulator's models, e.g. STICK"
    )
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    try:
        against = load_simulator(args.against) if args.against else None
    except (OSError, ImportError, SyntaxError) as failure:
        parser.error(f"cannot load --against {args.against}: {failure}")
    try:
        explicit = None if args.against_explicit is None else frozenset(Phase[name] for name in args.against_explicit.split(",") if name)
    except KeyError as unknown:
        parser.error(f"--against-explicit: no phase {unknown}")
    clock = "wall" if CLOCK is time.perf_counter else "thread CPU"
    print(f"clock: {clock}; median of {args.repeats}; load average {os.getloadavg()[0]:.2f} (2 cores)")
    t_dop, landing_dop = median_time(lambda: scipy_flight("DOP853"), args.repeats)
    t_rk45, landing_rk45 = median_time(lambda: scipy_flight("RK45"), args.repeats)
    t_flight, flight = median_time(lambda: simulator.simulate(FLIGHT), args.repeats)
    t_grass, grass = median_time(lambda: simulator.simulate(GRASS), args.repeats)
    t_flight_new, _ = median_time(new_kicks(FLIGHT), args.repeats)
    t_grass_new, _ = median_time(new_kicks(GRASS), max(3, args.repeats // 3))
    calls_flight = count_calls(lambda: simulator.simulate(FLIGHT))
    calls_grass = count_calls(lambda: simulator.simulate(GRASS))
    landing = flight.events[-1].t
    rows = [
        ("SciPy solve_ivp DOP853 + event, flight (baseline)", t_dop, "", ""),
        ("SciPy solve_ivp RK45 + event, flight", t_rk45, "", ""),
        ("simulate(), flight to touchdown", t_flight, len(flight.events), calls_flight),
        ("simulate(), to rest on grass", t_grass, len(grass.events), calls_grass),
        ("simulate(), flight, a new kick each call", t_flight_new, "", ""),
        ("simulate(), to rest on grass, a new kick each call", t_grass_new, "", ""),
    ]
    print(f"{'':52s} {'time (ms)':>10s} {'x DOP853':>9s} {'x RK45':>7s} {'events':>7s} {'CasADi calls':>13s}")
    for name, seconds, events, calls in rows:
        print(f"{name:52s} {seconds * 1e3:10.2f} {seconds / t_dop:9.2f} {seconds / t_rk45:7.2f} {events!s:>7s} {calls!s:>13s}")
    print(f"touchdown: simulate() {landing:.12f} s, DOP853 {landing_dop:.12f} s, RK45 {landing_rk45:.12f} s")
    if against is None:
        return
    workloads = {
        "flight": (lambda: simulator.simulate(FLIGHT), lambda: against.simulate(FLIGHT)),
        "grass": (lambda: simulator.simulate(GRASS), lambda: against.simulate(GRASS)),
        "flight, a new kick each call": (new_kicks(FLIGHT), new_kicks(FLIGHT, against)),
        "grass, a new kick each call": (new_kicks(GRASS), new_kicks(GRASS, against)),
    }
    for name, (now_run, then_run) in workloads.items():
        repeats = args.repeats if "new kick" not in name or "flight" in name else max(3, args.repeats // 3)
        medians = alternating(
            {
                "now": now_run,
                "against": then_run if explicit is None else built_with(explicit, then_run),
                "rk45": lambda: scipy_flight("RK45"),
            },
            repeats,
        )
        now, then, rk45 = medians["now"], medians["against"], medians["rk45"]
        print(f"{name}, alternating with {args.against}: now {now * 1e3:.2f} ms ({now / rk45:.2f}x RK45), "
              f"then {then * 1e3:.2f} ms ({then / rk45:.2f}x RK45), RK45 {rk45 * 1e3:.2f} ms; {then / now:.2f}x faster")


if __name__ == "__main__":
    main()
