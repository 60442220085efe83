"""Benchmark of the target problem: CasADi Opti + IPOPT (RK4 multiple shooting) against SciPy shooting.

The problem (issue 4): a 3D drag kick with the least launch speed from the
origin to the point 20 m away at 15 degrees off the x axis, passing the plane
x = 9.15 m with the ball's centre at least 2 m high; quadratic drag, Magnus
model present but no spin, no ground (touchdown ends the flight).

Measured in one process, medians of repeated runs:

* cold: problem object, solver building and one solve (solver cache cleared);
* built: the solver cached, solved from the default initial guess;
* warm: the solver cached, the target moved by 1 cm, warm-started from the
  previous primal-dual solution;
* SciPy: SLSQP over (v0, theta, beta) with solve_ivp (DOP853, rtol 1e-10)
  shooting, event location for the obstacle plane and the touchdown, and
  finite-difference gradients (the baseline of the issue).

Ratios are printed against the SciPy time measured in the same run; the
machine is shared, so absolute times vary with its load and the ratios are
the numbers to compare. Run: ``python3 bench/bench_optimal.py`` (wall time)
or ``BENCH_CLOCK=cpu python3 bench/bench_optimal.py`` (process CPU time).
"""

from __future__ import annotations

import math
import os
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from soccer_casadi.components import Phase
from soccer_casadi.kick import velocity_components
from soccer_casadi.optimal import TargetProblem
from soccer_casadi.optimal_transcription import MultipleShooting, clear_cache
from soccer_casadi.params import Ground, Scenario

SCENARIO = Scenario(ground=Ground(name="none"))
DISTANCE, BEARING_DEG = 20.0, 15.0
TARGET = np.array([DISTANCE * math.cos(math.radians(BEARING_DEG)), 0.0, -DISTANCE * math.sin(math.radians(BEARING_DEG))])
OBSTACLE = (9.15, 2.0)
REPEATS = int(os.environ.get("BENCH_REPEATS", "15"))


#: Clock of the measurements: wall time by default; BENCH_CLOCK=cpu takes the process CPU
#: time, which a loaded shared machine disturbs less (IPOPT runs in this one thread).
CLOCK = time.process_time if os.environ.get("BENCH_CLOCK") == "cpu" else time.perf_counter


def median_time(run, repeats: int = REPEATS) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        began = CLOCK()
        result = run()
        times.append(CLOCK() - began)
    return statistics.median(times), result


def casadi_cold(method: MultipleShooting):
    clear_cache()
    problem = TargetProblem(SCENARIO, TARGET, over=[OBSTACLE])
    return problem.solve(method=method, starts=(35.0,), verify=False)


def scipy_shooting():
    """SLSQP + solve_ivp shooting with finite differences on the same model's flight rhs."""
    problem = TargetProblem(SCENARIO, TARGET, over=[OBSTACLE])
    rhs = problem.model.phases[Phase.FLIGHT].rhs
    p = problem.model.layout.values()

    def f(t, x):
        return np.asarray(rhs(t, x, p)).reshape(-1)

    def ground(t, x):
        return x[1]

    def plane(t, x):
        return x[0] - OBSTACLE[0]

    ground.terminal, ground.direction = True, -1

    def fly(z):
        x0 = np.concatenate([np.zeros(3), velocity_components(z[0], z[1], z[2]), np.zeros(3)])
        return solve_ivp(f, (0.0, 10.0), x0, method="DOP853", rtol=1e-10, atol=1e-10, events=(ground, plane))

    def landing_miss(z):
        sol = fly(z)
        end = sol.y_events[0][0] if len(sol.y_events[0]) else sol.y[:, -1]
        return np.array([end[0] - TARGET[0], end[2] - TARGET[2]])

    def clearance(z):
        sol = fly(z)
        return np.array([sol.y_events[1][0][1] - OBSTACLE[1]]) if len(sol.y_events[1]) else np.array([-10.0])

    result = minimize(
        lambda z: z[0] ** 2,
        x0=np.array([18.0, math.radians(35.0), math.radians(BEARING_DEG)]),
        method="SLSQP",
        constraints=[{"type": "eq", "fun": landing_miss}, {"type": "ineq", "fun": clearance}],
        bounds=[(0.0, 40.0), (math.radians(-10), math.radians(80)), (-math.pi / 2, math.pi / 2)],
        options={"ftol": 1e-10, "maxiter": 200},
    )
    return result


def ipopt_floor():
    """A 2-variable problem: IPOPT's fixed cost per solve on this machine."""
    import casadi as ca

    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": (x[0] - 1) ** 2 + (x[1] - 2) ** 2, "g": x[0] + x[1]}
    solver = ca.nlpsol("floor", "ipopt", nlp, {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}})
    return lambda: solver(x0=[0.0, 0.0], lbg=-10.0, ubg=10.0)


def main() -> None:
    clock = "process CPU time" if CLOCK is time.process_time else "wall time"
    print(f"target {np.round(TARGET, 4).tolist()} m over x = {OBSTACLE[0]} m at >= {OBSTACLE[1]} m; {REPEATS} repeats, medians of {clock}")
    scipy_time, scipy_result = median_time(scipy_shooting, max(3, REPEATS // 5))
    print(f"SciPy SLSQP + solve_ivp: {scipy_time * 1e3:9.2f} ms  v0 = {scipy_result.x[0]:.8f} m/s  ({scipy_result.message}, nfev {scipy_result.nfev})")
    floor_time, _ = median_time(ipopt_floor(), 50)
    print(f"IPOPT floor (2 variables, 1 constraint, 6 iterations): {floor_time * 1e3:.2f} ms")
    rows = []
    methods = (
        ("N=10x1 MX (no expand)", MultipleShooting(N=10, substeps=1, expand=False)),
        ("N=10x1 SX (expand)", MultipleShooting(N=10, substeps=1, expand=True)),
        ("N=5x2 MX (no expand)", MultipleShooting(N=5, substeps=2, expand=False)),
        ("N=5x2 SX (expand)", MultipleShooting(N=5, substeps=2, expand=True)),
    )
    for label, method in methods:
        cold_time, cold = median_time(lambda: casadi_cold(method), max(3, REPEATS // 3))
        problem = TargetProblem(SCENARIO, TARGET, over=[OBSTACLE])
        built_time, built = median_time(lambda: problem.solve(method=method, starts=(35.0,), verify=False))
        previous = problem.solve(method=method, starts=(35.0,), verify=False)
        moved = [TargetProblem(SCENARIO, TARGET + np.array([0.0, 0.0, 0.01 * (i + 1)]), over=[OBSTACLE]) for i in range(REPEATS)]
        warm_times = []
        for candidate in moved:
            began = CLOCK()
            warm = candidate.solve(method=method, warm_start=previous, verify=False)
            warm_times.append(CLOCK() - began)
        warm_time = statistics.median(warm_times)
        verified = problem.solve(method=method, starts=(35.0,))
        rows.append((label, cold_time, built_time, warm_time, cold, warm, verified))
    print(f"{'CasADi Opti + IPOPT':<24}{'cold':>10}{'built':>10}{'warm':>10}   (ms; ratio = SciPy / this)")
    for label, cold_time, built_time, warm_time, cold, warm, verified in rows:
        print(
            f"  {label:<22}{cold_time * 1e3:10.2f}{built_time * 1e3:10.2f}{warm_time * 1e3:10.2f}"
            f"   ratios {scipy_time / cold_time:6.1f} {scipy_time / built_time:6.1f} {scipy_time / warm_time:6.1f}"
            f"   build {cold.solver.build_time_s * 1e3:.1f} ms, warm iterations {warm.solver.iterations}"
        )
        print(
            f"  {'':<22}v0 = {verified.v0:.8f} m/s (SciPy - CasADi = {scipy_result.x[0] - verified.v0:+.2e}),"
            f" re-simulated target error {verified.verified['target']['error_m']:.2e} m, obstacle {verified.verified['over_0']['height_m']:.4f} m"
        )
    print("targets (issue 4): warm <= 2 ms, cold <= 50 ms")


if __name__ == "__main__":
    main()
