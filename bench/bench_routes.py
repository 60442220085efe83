"""Benchmark of passes through the ground phases (issue 13): CasADi single shooting through the mode sequence
against SciPy shooting (solve_ivp with events + SLSQP), in one process.

The problems, on grass (the ``soccer optimize pass --route`` defaults, no spin):

* ground pass to (20, 0, -5) m at 2.5 s (skid, then roll);
* bouncing pass to (30, 0, 8) m at 3.0 s (one bounce, arriving at the second touchdown).

Measured per problem (medians of the repeats):

* grid: the batch kernel's coarse grid of kicks that gives the guesses;
* build: building the NLP of the guess's mode sequence (CasADi's symbolic work, once per sequence);
* cold: the solver built, one solve from the grid's first guess that verifies (its exact simulation, the
  plan with its RK4 steps cut where the error allows, the solve); ``soccer optimize pass`` goes on to the
  guesses of other touchdown counts, solved the same way, for the cheapest kick over them;
* warm: the target moved by 1 to REPEATS cm (one problem each), warm-started from the previous optimum;
* SciPy: SLSQP over (v0, theta, beta) from the same guess, each function value one hybrid simulation
  of the model's own phase Functions (``model.phases[phase].rhs``, guards as solve_ivp events, the
  guards' reset maps between them; RK45, rtol 1e-8, atol 1e-10, max_step the phase's), finite-difference
  gradients; the constraint is the target at the arrival time.

Ratios are SciPy / CasADi from the same run. Run: ``python3 bench/bench_routes.py`` (wall time) or
``BENCH_CLOCK=cpu python3 bench/bench_routes.py`` (CPU time of this thread); ``BENCH_REPEATS`` repeats.
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from soccer_casadi.model import config
from soccer_casadi.model.components import STOP, Phase
from soccer_casadi.model.params import Scenario
from soccer_casadi.optimal.routes import RouteProblem

SCENARIO = Scenario(ground=config.load_ground("grass"))
PROBLEMS = (
    ("ground pass", "ground", np.array([20.0, 0.0, -5.0]), 2.5),
    ("bouncing pass", "bounce", np.array([30.0, 0.0, 8.0]), 3.0),
)
REPEATS = int(os.environ.get("BENCH_REPEATS", "7"))
CLOCK = time.thread_time if os.environ.get("BENCH_CLOCK") == "cpu" else time.perf_counter


def timed(run):
    began = CLOCK()
    result = run()
    return CLOCK() - began, result


def scipy_position(problem: RouteProblem, kick: np.ndarray, T: float) -> np.ndarray:
    """The ball's centre (m) at T by solve_ivp through the model's phases, guards and resets."""
    model = problem.model
    x, p, phase = (np.asarray(v, float).reshape(-1) for v in model.launch.function(kick, problem.start, problem.p))
    phase, t = Phase(int(phase[0])), 0.0
    while t < T:
        pm = model.phases[phase]
        switching = [g for g in pm.guards if g.switching]
        events = []
        for guard in switching:
            def event(tau, state, guard=guard):
                return float(guard.value(tau, state, p))
            event.terminal, event.direction = True, -1
            events.append(event)
        sol = solve_ivp(lambda tau, state: np.asarray(pm.rhs(tau, state, p)).reshape(-1), (t, T), x, method="RK45",
                        rtol=1e-8, atol=1e-10, max_step=pm.max_step, events=events)
        if sol.status != 1:
            return sol.y[0:3, -1]
        fired = next(k for k, times in enumerate(sol.t_events) if len(times))
        t, x = float(sol.t_events[fired][0]), sol.y_events[fired][0]
        x_plus, code = switching[fired].reset(t, x, p)
        x = np.asarray(x_plus).reshape(-1)
        if int(code) == STOP or int(code) == Phase.REST:  # the ball stays
            return x[0:3]
        phase = Phase(int(code))
    return x[0:3]


def scipy_solve(problem: RouteProblem, guess: np.ndarray, target: np.ndarray, T: float, rows: list[int]):
    """SLSQP, least v0, target at T (the rows the route does not pin), from the grid's guess.

    A ground pass keeps theta <= 0 (a rising kick leaves the ground), as the launch constraint of CasADi's
    mode sequence (a skid from the launch) does.
    """
    b = problem.bounds
    theta = (b.theta_deg[0], min(b.theta_deg[1], 0.0)) if problem.route == "ground" else b.theta_deg

    def miss(z):
        return (scipy_position(problem, np.r_[z, 0.0, 0.0, 0.0], T) - target)[rows]

    return minimize(lambda z: z[0] ** 2, guess[0:3], method="SLSQP", constraints=[{"type": "eq", "fun": miss}],
                    bounds=[(0.0, b.max_speed), theta, b.beta_deg], options={"ftol": 1e-10, "maxiter": 100})


def main() -> None:
    clock = "thread CPU time" if CLOCK is time.thread_time else "wall time"
    print(f"{REPEATS} repeats, medians of {clock}; load {open('/proc/loadavg').read().split()[:3]}")
    for label, route, target, T in PROBLEMS:
        print(f"measuring {label} ...", file=sys.stderr, flush=True)
        problem = RouteProblem(SCENARIO, route, target=target, arrival_time=T)
        grid_time, grid = timed(problem.grid)
        guesses = problem.guesses(grid)
        solution, guess = None, None
        for guess in guesses:  # the first guess that verifies (RouteProblem.solve goes on to other touchdown counts)
            first_time, solution = timed(lambda: problem.solve_from(guess))
            problem.verify(solution)
            if solution.feasible:
                break
        build = solution.solver.build_time_s
        cold_times = [timed(lambda: problem.solve_from(guess))[0] for _ in range(REPEATS)]
        cold = problem.solve_from(guess)
        warm_times, previous = [], cold
        for i in range(REPEATS):
            moved = RouteProblem(SCENARIO, route, target=target + np.array([0.0, 0.0, 0.01 * (i + 1)]), arrival_time=T)
            moved.model.automaton  # the model's phases are assembled when first asked for: not part of a solve
            seconds, warm = timed(lambda: moved.solve_from(None, warm=previous))
            warm_times.append(seconds)
        rows = [0, 2] if solution.legs[-1].phase == Phase.ROLL else [0, 1, 2]
        scipy_times, scipy = [], None
        for _ in range(max(1, REPEATS // 3)):
            seconds, scipy = timed(lambda: scipy_solve(problem, guess, target, T, rows))
            scipy_times.append(seconds)
        scipy_time, cold_time, warm_time = (statistics.median(v) for v in (scipy_times, cold_times, warm_times))
        scipy_miss = float(np.linalg.norm(scipy_position(problem, np.r_[scipy.x, 0, 0, 0], T) - target))
        print(f"{label}: {' '.join(m for m in [leg.label() for leg in solution.legs])}")
        print(f"  grid {grid_time * 1e3:.0f} ms ({len(grid.kicks)} kicks), build {build * 1e3:.0f} ms, "
              f"first solve {first_time * 1e3:.0f} ms (build included)")
        print(f"  CasADi cold {cold_time * 1e3:8.2f} ms ({cold.solver.iterations} iterations{', ' + '; '.join(cold.notes) if cold.notes else ''})")
        print(f"  CasADi warm {warm_time * 1e3:8.2f} ms ({warm.solver.iterations} iterations)")
        print(f"  SciPy       {scipy_time * 1e3:8.2f} ms ({scipy.message}, nfev {scipy.nfev}, miss {scipy_miss:.2e} m)")
        print(f"  ratios SciPy / CasADi: cold {scipy_time / cold_time:.1f}x, warm {scipy_time / warm_time:.1f}x")
        print(f"  v0 CasADi {solution.kick[0]:.6f} m/s, SciPy {scipy.x[0]:.6f} m/s; CasADi's re-simulated target error "
              f"{solution.verified['target']['error_m']:.2e} m, modes verified {solution.verified['modes']['holds']}")
    print("targets (issue 13): warm <= 20 ms, cold <= 200 ms")


if __name__ == "__main__":
    main()
