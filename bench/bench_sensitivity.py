"""Cost of a Jacobian by AD through the events, against one simulation and central differences, in one run.

Two kicks of the issue's command (v0 = 20 m/s, theta = 30 deg, beta = 30 deg,
the paper's drag law): flight to touchdown without ground, and on grass
through every bounce and the roll to rest. For each, timed in the same process:

* the baseline, one ``simulate()`` of the same kick to its end (the
  exact-event simulator, the scenario's tolerances, its model and integrators
  already built, as a user's second call finds them);
* the AD Jacobian, :meth:`SensitivityAnalysis.run` (default parameters and
  outputs of ``soccer sensitivity``), and the whole request,
  ``SensitivityAnalysis(...)`` (model, nominal simulation, segments) then
  ``run()``, both with the integrators built by an earlier analysis;
* central differences of re-simulations (2 per parameter);

then how far AD and the differences are apart, scaled like an elasticity,
|dJ| max(|p|, 1) / max(|y|, 1). Times are "wall / CPU" seconds (the best of
``--repeat``), ratios likewise; on a shared machine the wall times wait for the
other processes, the CPU times much less (all of this is one thread). The load
average is printed with them.

    python3 bench/bench_sensitivity.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from soccer_casadi.analysis.sensitivity import SensitivityAnalysis
from soccer_casadi.model.config import load_ground_values
from soccer_casadi.model.params import Air, Ground, Kick, Scenario, Settings
from soccer_casadi.simulation.simulator import simulate

KICK = Kick(v0=20.0, theta_deg=30.0, beta_deg=30.0)
CASES = {
    "flight to touchdown (no ground)": Scenario(air=Air(drag="paper"), kick=KICK),
    "grass: bounces, skid, roll to rest": Scenario(
        air=Air(drag="paper"), ground=Ground(**load_ground_values("grass")), kick=KICK, settings=Settings(t_end=30.0)
    ),
}


def best_of(repeat: int, function):
    """Smallest wall time and smallest CPU time (s) of ``repeat`` calls, and the last result."""
    wall, cpu, result = float("inf"), float("inf"), None
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = function()
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return (wall, cpu), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timings are the best of this many runs")
    args = parser.parse_args()
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(
        "| case | outputs x parameters | events | simulate() (s) | AD Jacobian (s) | AD / simulate() "
        "| analysis + Jacobian (s) | (analysis + Jacobian) / simulate() | central differences (s) | FD / AD "
        "| max scaled difference |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, scenario in CASES.items():
        SensitivityAnalysis(scenario).run()  # builds the model's integrators, as an earlier request would have
        sim_time, _ = best_of(args.repeat, lambda: simulate(scenario))
        whole_time, _ = best_of(args.repeat, lambda: SensitivityAnalysis(scenario).run())
        analysis = SensitivityAnalysis(scenario)
        ad_time, result = best_of(args.repeat, analysis.run)
        fd_time, differences = best_of(1, analysis.central_differences)
        scaled = (result.jacobian - differences) * np.maximum(np.abs(result.parameter_values), 1.0)
        scaled /= np.maximum(np.abs(result.values), 1.0)[:, None]
        events = sum(s.guard is not None for s in analysis.segments)
        shape = f"{len(result.outputs)} x {len(result.parameters)}"

        def cells(seconds, baseline=None) -> str:
            """``wall / cpu`` seconds, or the two ratios to ``baseline``."""
            if baseline is None:
                return f"{seconds[0]:.3f} / {seconds[1]:.3f}"
            return f"{seconds[0] / baseline[0]:.1f} / {seconds[1] / baseline[1]:.1f}"

        print(
            f"| {name} | {shape} | {events} | {cells(sim_time)} | {cells(ad_time)} | {cells(ad_time, sim_time)} "
            f"| {cells(whole_time)} | {cells(whole_time, sim_time)} | {fd_time[0]:.2f} | {fd_time[0] / ad_time[0]:.0f} "
            f"| {np.max(np.abs(scaled)):.1e} |",
            flush=True,
        )
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
