"""Kicks to first touchdown per CPU second at the batch kernel's default flight step and at shorter ones, in one process.

The default FLIGHT step of quadratic drag is 0.4 s (``kernel.DRAG_FLIGHT_STEP``): a vertical
bounce's apex, where -K|v|v is not smooth, is a turn of the air-relative speed at which the
step is cut (``codegen.norm_turns``); without that cut it took 0.1 s steps. This prices the
default against 0.1 s and 0.2 s on the same random kicks, plain drag (no lift) and the default
physics (C_L(S) table, random spin). Run: ``python3 bench/bench_flight_step.py [--kicks N]``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from soccer_casadi import simulate_batch
from soccer_casadi.batch.kernel import StepSizes
from soccer_casadi.model.params import Air


def rate(n: int, air: Air, steps: StepSizes | None, kicks: tuple[np.ndarray, ...]) -> float:
    """Kicks per CPU second of one thread."""
    v0, theta, beta, spin = kicks
    simulate_batch(v0[:100], theta[:100], beta[:100], spin=spin[:100], air=air, steps=steps, threads=1)
    start = time.process_time()
    simulate_batch(v0, theta, beta, spin=spin, air=air, steps=steps, threads=1, outputs=("landing",))
    return n / (time.process_time() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kicks", type=int, default=300_000)
    n = parser.parse_args().kicks
    rng = np.random.default_rng(0)
    kicks = (rng.uniform(10, 30, n), rng.uniform(5, 45, n), rng.uniform(-20, 20, n), rng.uniform(-30, 30, (n, 3)))
    print(f"load {os.getloadavg()[0]:.2f}; {n} kicks to first touchdown, one thread, kicks per CPU-s")
    for label, air in (("plain drag", Air(lift="none")), ("default physics", Air())):
        for step in (None, 0.1, 0.2):
            steps = None if step is None else StepSizes(flight=step)
            print(f"{label:16s} flight step {'default' if step is None else f'{step} s':8s} {rate(n, air, steps, kicks) / 1e3:7.0f} k")


if __name__ == "__main__":
    main()
