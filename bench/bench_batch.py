"""Throughput of the compiled batch kernel against SciPy and NumPy baselines, in one run.

Kick to first touchdown with quadratic drag and no lift (the issue-6 benchmark),
the same kicks with the default physics (C_L(S) Magnus table, spin decay) and
with the full physics (drag crisis, Magnus table, spin decay, random spin up to
40 rad/s per axis), then the full bounce and roll to rest (turf, and turf and grass
with the default physics and random spin), and the peak memory of
a child process that runs ``--memory`` kicks keeping only their landings. Prints
kicks per second of wall-clock time and kicks per CPU second (process time, all
threads), and ratios. On a machine shared with other work the wall-clock rates
are noisy and low; the CPU-second rates and the ratios are the result, and "per
CPU second x cores" is what the machine would do alone.

    python3 bench/bench_batch.py [--kicks 1000000] [--threads 2] [--memory 10000000] [--rest-kicks 20000]
    python3 bench/bench_batch.py --rest-only [--rest-kicks 20000]
"""

from __future__ import annotations

import argparse
import inspect
import math
import os
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from soccer_casadi.batch.kernel import BatchKernel, launch_velocities, simulate_batch
from soccer_casadi.model.config import load_ground
from soccer_casadi.model.params import Air, Ball, Scenario, STANDARD_GRAVITY

AIR = Air(lift="none", spin_decay=0.0)
#: The physics cases timed to first touchdown: (label, air, random spin).
PHYSICS = (
    ("quadratic drag, no lift", AIR, False),
    ("default physics (C_L(S) table, spin decay)", Air(), False),
    ("drag crisis + C_L(S) table + spin decay + random spin", Air(drag="crisis"), True),
)
#: Largest random spin per axis (rad/s) of the full-physics case.
SPIN = 40.0
#: The kicks to rest: (label, air, ground, random spin).
REST_CASES = (
    ("turf, quadratic drag, no lift", AIR, "turf", False),
    ("turf, default physics, random spin", Air(), "turf", True),
    ("grass, default physics, random spin", Air(), "grass", True),
)
BALL = Ball()
K = AIR.density * AIR.cd * math.pi * BALL.diameter**2 / 8  # Eq. 2.6 (kg/m)
K_OVER_M = K / BALL.mass


def kicks(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    return rng.uniform(5, 35, n), rng.uniform(5, 60, n), rng.uniform(-30, 30, n)


def scipy_baseline(v0, theta, beta) -> np.ndarray:
    """solve_ivp (RK45, rtol 1e-10) with a touchdown event, one kick at a time."""

    def rhs(t, s):
        v = s[3:6]
        return np.concatenate([v, -K_OVER_M * np.linalg.norm(v) * v - [0.0, STANDARD_GRAVITY, 0.0]])

    def touchdown(t, s):
        return s[1] if t > 0 else 1.0

    touchdown.terminal, touchdown.direction = True, -1
    velocity = launch_velocities(v0, theta, beta)
    out = np.empty(len(v0))
    for i, v in enumerate(velocity):
        sol = solve_ivp(rhs, (0, 20), np.concatenate([np.zeros(3), v]), events=touchdown, rtol=1e-10, atol=1e-10)
        out[i] = sol.t_events[0][0]
    return out


def numpy_baseline(v0, theta, beta, h: float = 1e-3) -> np.ndarray:
    """Vectorised RK4 over all kicks at 1 ms steps, touchdown by linear interpolation."""
    v = launch_velocities(v0, theta, beta)
    x = np.zeros_like(v)
    g = np.array([0.0, STANDARD_GRAVITY, 0.0])
    t_land = np.full(len(v0), np.nan)
    t = 0.0

    def acc(v):
        return -K_OVER_M * np.linalg.norm(v, axis=1)[:, None] * v - g

    while np.isnan(t_land).any():
        k1x, k1v = v, acc(v)
        k2x, k2v = v + h / 2 * k1v, acc(v + h / 2 * k1v)
        k3x, k3v = v + h / 2 * k2v, acc(v + h / 2 * k2v)
        k4x, k4v = v + h * k3v, acc(v + h * k3v)
        x_new = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        crossed = np.isnan(t_land) & (x_new[:, 1] <= 0) & (x[:, 1] > 0)
        t_land[crossed] = t + h * x[crossed, 1] / (x[crossed, 1] - x_new[crossed, 1])
        x, t = x_new, t + h
    return t_land


MEMORY_CHILD = """
import resource, sys, time
import numpy as np
from soccer_casadi.batch.kernel import simulate_batch
n = int(sys.argv[1])
rng = np.random.default_rng(1)
v0, theta, beta = rng.uniform(5, 35, n), rng.uniform(5, 60, n), rng.uniform(-30, 30, n)
simulate_batch(v0[:10], theta[:10], beta[:10])
start = time.perf_counter()
result = simulate_batch(v0, theta, beta, outputs=("landing",))
wall = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(peak, wall, int(np.sum(np.isfinite(result.landing_t))))
"""


def memory_peak(n: int) -> tuple[int, float, int]:
    """(peak RSS in bytes, wall s, kicks landed) of a child process running simulate_batch on n kicks."""
    done = subprocess.run([sys.executable, "-c", MEMORY_CHILD, str(n)], capture_output=True, text=True, check=True)
    peak, wall, landed = done.stdout.split()
    return int(peak), float(wall), int(landed)


def timed(function, *args, **kwargs):
    """(value, wall-clock seconds, CPU seconds of this process)."""
    start, cpu = time.perf_counter(), time.process_time()
    value = function(*args, **kwargs)
    return value, time.perf_counter() - start, time.process_time() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kicks", type=int, default=1_000_000, help="kicks for the compiled kernel")
    parser.add_argument("--threads", type=int, default=None, help="OpenMP threads (default: all cores)")
    parser.add_argument("--repeat", type=int, default=3, help="kernel runs; the best is reported")
    parser.add_argument("--memory", type=int, default=10_000_000,
                        help="kicks of the peak-memory child process (0: skip it)")
    parser.add_argument("--rest-kicks", type=int, default=20_000, help="kicks of the bounce-and-roll cases")
    parser.add_argument("--rest-only", action="store_true", help="time only the bounce-and-roll cases")
    args = parser.parse_args()

    v0, theta, beta = kicks(max(args.kicks, args.rest_kicks))
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    if args.rest_only:
        rest_kicks(v0[:args.rest_kicks], theta[:args.rest_kicks], beta[:args.rest_kicks], args.threads, None)
        print(f"load average after: {os.getloadavg()[0]:.2f}")
        return
    v0, theta, beta = v0[:args.kicks], theta[:args.kicks], beta[:args.kicks]
    simulate_batch(v0[:10], theta[:10], beta[:10], air=AIR)  # build/load the kernel outside the timing
    n_scipy, n_numpy = 200, 20_000
    t_scipy, *s_scipy = timed(scipy_baseline, v0[:n_scipy], theta[:n_scipy], beta[:n_scipy])
    t_numpy, *s_numpy = timed(numpy_baseline, v0[:n_numpy], theta[:n_numpy], beta[:n_numpy])
    kernel = BatchKernel(Scenario(air=AIR))
    x0 = np.zeros((args.kicks, 9))
    x0[:, 3:6] = launch_velocities(v0, theta, beta)
    p = kernel.parameter_matrix(args.kicks)
    phase0 = kernel.initial_phases(x0)
    best = (math.inf, math.inf)
    for _ in range(args.repeat):
        result, wall, cpu = timed(kernel.run, x0, p, phase0, None, None, args.threads)
        best = (min(best[0], wall), min(best[1], cpu))
    wall_rate = {"scipy": n_scipy / s_scipy[0], "numpy": n_numpy / s_numpy[0], "kernel": args.kicks / best[0]}
    cpu_rate = {"scipy": n_scipy / s_scipy[1], "numpy": n_numpy / s_numpy[1], "kernel": args.kicks / best[1]}
    error_scipy = np.max(np.abs(result.landing_t[:n_scipy] - t_scipy))
    error_numpy = np.max(np.abs(result.landing_t[:n_numpy] - t_numpy))
    cores = os.cpu_count() or 1
    print("kick to first touchdown, quadratic drag, no lift          kicks/s (wall)   kicks per CPU-s")
    print(f"  scipy solve_ivp + event   ({n_scipy:>9,} kicks)   {wall_rate['scipy']:14,.0f}   {cpu_rate['scipy']:14,.0f}")
    print(f"  numpy RK4 1 ms vectorised ({n_numpy:>9,} kicks)   {wall_rate['numpy']:14,.0f}   {cpu_rate['numpy']:14,.0f}")
    print(f"  compiled batch kernel     ({args.kicks:>9,} kicks)   {wall_rate['kernel']:14,.0f}   {cpu_rate['kernel']:14,.0f}"
          f"   (best of {args.repeat})")
    for name, rate in (("wall", wall_rate), ("CPU", cpu_rate)):
        print(f"  ratios ({name:4}) kernel/scipy {rate['kernel'] / rate['scipy']:10,.0f}   "
              f"kernel/numpy {rate['kernel'] / rate['numpy']:8,.0f}")
    print(f"  kernel per CPU-s x {cores} cores: {cpu_rate['kernel'] * cores:,.0f} kicks/s (the machine alone)")
    print(f"  landing-time difference: vs scipy {error_scipy:.2e} s, vs numpy {error_numpy:.2e} s")

    print("kick to first touchdown by physics      kernel.run: kicks/s (wall)   kicks per CPU-s   "
          "vs quadratic (CPU)   simulate_batch (wall, once)")
    rng = np.random.default_rng(2)
    spin = rng.uniform(-SPIN, SPIN, (args.kicks, 3))
    quadratic_rate = None
    for label, air, spinning in PHYSICS:
        physics = BatchKernel(Scenario(air=air))
        x_physics = x0.copy()
        if spinning:
            x_physics[:, 6:9] = spin
        p_physics = physics.parameter_matrix(args.kicks)
        phases = physics.initial_phases(x_physics, p_physics)
        physics.run(x_physics[:10], p_physics, phases[:10])
        best = (math.inf, math.inf)
        for _ in range(args.repeat):
            _, wall, cpu = timed(physics.run, x_physics, p_physics, phases, None, None, args.threads)
            best = (min(best[0], wall), min(best[1], cpu))
        quadratic_rate = quadratic_rate or args.kicks / best[1]
        simulate_batch(v0[:10], theta[:10], beta[:10], spin[:10] if spinning else None, air=air)  # its launch map
        _, whole, _ = timed(simulate_batch, v0, theta, beta, spin if spinning else None, air=air, threads=args.threads)
        print(f"  {label:52} {args.kicks / best[0]:12,.0f}   {args.kicks / best[1]:14,.0f}   "
              f"{args.kicks / best[1] / quadratic_rate:8.3f}   {args.kicks / whole:12,.0f}")
    if args.memory and "outputs" in inspect.signature(simulate_batch).parameters:
        peak, wall, landed = memory_peak(args.memory)
        print(f"memory: simulate_batch of {args.memory:,} kicks keeping the landings: peak RSS {peak / 2**30:.2f} GiB "
              f"({peak / args.memory:.0f} bytes per kick), {wall:.1f} s wall, {landed:,} landed")

    rest_kicks(v0[:args.rest_kicks], theta[:args.rest_kicks], beta[:args.rest_kicks], args.threads,
               cpu_rate.get("kernel"))
    print(f"load average after: {os.getloadavg()[0]:.2f}")


def rest_kicks(v0, theta, beta, threads: int | None, flight_rate: float | None) -> None:
    """Bounce and roll to rest (:data:`REST_CASES`), simulate_batch end to end, best of 2."""
    print("bounce and roll to rest, simulate_batch        kicks/s (wall)   kicks per CPU-s")
    n = len(v0)
    for label, air, ground_name, spinning in REST_CASES:
        ground = load_ground(ground_name)
        spin = np.random.default_rng(3).uniform(-SPIN, SPIN, (n, 3)) if spinning else None
        simulate_batch(v0[:10], theta[:10], beta[:10], None if spin is None else spin[:10], air=air, ground=ground)
        best = (math.inf, math.inf)
        for _ in range(2):
            roll, wall, cpu = timed(simulate_batch, v0, theta, beta, spin, air=air, ground=ground, threads=threads)
            best = (min(best[0], wall), min(best[1], cpu))
        print(f"  {label:44} {n / best[0]:10,.0f}   {n / best[1]:14,.0f}   ({np.mean(roll.touchdowns):.1f} touchdowns, "
              f"{np.mean(roll.event_counts.sum(axis=1)):.1f} events each, all at rest: "
              f"{bool(np.all(np.isfinite(roll.rest_t)))}, status 0: {bool(np.all(roll.status == 0))})")
        if flight_rate and ground_name == "turf" and not spinning:
            print(f"  ratio bounce-and-roll / flight-only kernel (CPU) {n / best[1] / flight_rate:.4f}")


if __name__ == "__main__":
    main()
