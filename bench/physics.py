"""Cost of the issue-3 physics (spin, Magnus, crisis, friction) against the plain model, in one process.

Prints the median wall time of ``Simulator.run`` for one kick from the foot to rest
on grass, with every mechanism on, and the ratio against the same kick with Magnus
lift, spin decay and the drag crisis switched off (quadratic drag, Cd = 0.25).
Both baselines are measured here, now, on this machine.

    python3 bench/physics.py [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import time

from soccer_casadi.config import load_ground
from soccer_casadi.hybrid import HybridModel
from soccer_casadi.params import Air, Kick, Scenario, Settings
from soccer_casadi.simulate import Simulator

KICK = Kick(v0=25.0, theta_deg=20.0, beta_deg=5.0, spin=(0.0, 60.0, -20.0))


def _median_run_time(air: Air, repeats: int) -> tuple[float, int]:
    scenario = Scenario(air=air, ground=load_ground("grass"), kick=KICK, settings=Settings(t_end=30.0))
    simulator = Simulator(HybridModel(scenario))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        trajectory = simulator.run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), len(trajectory.events)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    plain_time, plain_events = _median_run_time(Air(lift="none", spin_decay=0.0), args.repeats)
    full_time, full_events = _median_run_time(Air(drag="crisis", lift="table"), args.repeats)
    print(f"plain   (quadratic drag, no lift, no spin decay): {plain_time * 1e3:8.1f} ms  {plain_events} events")
    print(f"full    (crisis drag, Magnus table, spin decay):  {full_time * 1e3:8.1f} ms  {full_events} events")
    print(f"ratio full / plain: {full_time / plain_time:.2f}")


if __name__ == "__main__":
    main()
