"""Benchmark of ``soccer kicks``: segmenting a ball track and fitting every flight, against SciPy.

The track: 60 s at 50 Hz made by :func:`~soccer_casadi.analysis.tracking.synthetic_track`
from twelve known kicks on grass (flights, bounces, rolls), 3 cm noise and 10 glitches.
Measured in one process:

* segmentation of the whole track;
* cold: the track segmented and every flight fitted with an empty solver cache
  (the NLP built once per length bucket of 32 nodes, the prediction and CVODES
  verifier once per model), in a fresh process;
* warm: the same again, every solver cached (what each kick costs once a match
  is under way): per-kick median, and where a kick's time goes (cProfile over
  the warm fits: the IPOPT solve, the covariance, beta's and the lift parameters'
  nonlinearity check and profile, the CVODES verification and landing);
* SciPy baseline on the same flights: ``least_squares`` (soft-L1 loss, the same
  loss scale, trust-region reflective, finite-difference Jacobian) over
  ``solve_ivp`` (RK45, rtol 1e-8) of the same CasADi right-hand side, the same
  parameters and bounds (kick time, place, v0, angles, spin, drag scale) from
  the same closed-form guess.

Ratios are against the SciPy time measured in the same run; the machine is
shared, so the ratios are the numbers to compare. Run:
``python3 bench/bench_tracking.py`` (wall time) or ``BENCH_CLOCK=cpu python3
bench/bench_tracking.py`` (CPU time of this thread). ``--hawkeye`` adds kloppy's
public Hawk-Eye minute (needs the tracking extra).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

from soccer_casadi.analysis.fitting import Observations, TrajectoryFit, fit_model
from soccer_casadi.analysis.tracking import SyntheticKick, fit_flights, read_kloppy, segment, synthetic_track
from soccer_casadi.model.params import Ground, Scenario
from soccer_casadi.optimal.transcription import clear_cache

SCENARIO = Scenario(ground=Ground(name="none"))
KICKS = [
    SyntheticKick(0.5, 20.0, 25.0, 10.0),
    SyntheticKick(5.5, 15.0, 35.0, -150.0, (0.0, 15.0, 0.0)),
    SyntheticKick(10.5, 25.0, 15.0, 60.0),
    SyntheticKick(15.5, 12.0, 45.0, -30.0),
    SyntheticKick(20.5, 28.0, 20.0, 170.0, (0.0, -20.0, 5.0)),
    SyntheticKick(25.5, 18.0, 30.0, -90.0),
    SyntheticKick(30.5, 10.0, 50.0, 20.0),
    SyntheticKick(35.5, 22.0, 12.0, 120.0),
    SyntheticKick(40.5, 16.0, 40.0, -120.0, (0.0, 10.0, 0.0)),
    SyntheticKick(45.5, 24.0, 28.0, 45.0),
    SyntheticKick(50.5, 14.0, 20.0, -10.0),
    SyntheticKick(55.0, 19.0, 33.0, 100.0),
]
CLOCK = time.thread_time if os.environ.get("BENCH_CLOCK") == "cpu" else time.perf_counter


def _fit_all(track, flights) -> tuple[float, list]:
    began = CLOCK()
    _, results = fit_flights(track, flights, SCENARIO)
    return CLOCK() - began, results


#: Where a warm fit's time goes: the functions cProfile reports (cumulative time, s).
PARTS = {
    "IPOPT solve": "solve",
    "covariance (Huber, SVD)": "_covariance",
    "beta and lift nonlinearity check": "_nonlinearity",
    "beta and lift profile": "_profile_widening",
    "CVODES verification and landing": "_verify",
    "landing continuation": "_landing",
}


def _where_time_goes(track, flights) -> dict[str, float]:
    """Cumulative seconds in each of PARTS over warm fits of ``flights`` (cProfile, wall clock)."""
    profile = cProfile.Profile()
    profile.enable()
    fit_flights(track, flights, SCENARIO)
    profile.disable()
    stats = pstats.Stats(profile).stats
    spent = {}
    for label, function in PARTS.items():
        if function == "solve":
            # CompiledSolver.solve: the IPOPT call.
            matches = [v for k, v in stats.items() if k[2] == "solve" and k[0].endswith("transcription.py")]
        else:
            matches = [v for k, v in stats.items() if k[2] == function and k[0].endswith("fitting.py")]
        spent[label] = sum(m[3] for m in matches)
    spent["total"] = sum(v[3] for k, v in stats.items() if k[2] == "fit_flights")
    return spent


def _per_kick(track, flights) -> tuple[list[float], list[float], list[float]]:
    """Warm time of each fit (CLOCK), and its wall time and the wall time of its IPOPT solve (s)."""
    shared = fit_model(SCENARIO, ("drag",))
    totals, walls, solves = [], [], []
    for flight in flights:
        span = slice(flight.first, flight.last + 1)
        problem = TrajectoryFit(
            SCENARIO,
            Observations(track.t[span], track.position[span]),
            start=flight.start,
            kick_window=flight.kick_window,
            landing_window=flight.landing_window,
            model=shared,
        )
        began, wall = CLOCK(), time.perf_counter()
        result = problem.solve()
        totals.append(CLOCK() - began)
        walls.append(time.perf_counter() - wall)
        solves.append(result.solver.time_s)
    return totals, walls, solves


def _scipy_fit(problem: TrajectoryFit) -> tuple[float, np.ndarray]:
    """least_squares over solve_ivp for one flight: (time, estimates as in the NLP)."""
    fm = problem.fm
    rhs = fm.dynamics.rhs
    q0, tk0, _ = problem._guess()
    free = [i for i in range(fm.n_q) if problem.lower[i] < problem.upper[i]]
    t, observed = problem.observations.t, problem.observations.position
    lo, hi = problem.kick_window

    def unpack(z):
        q = q0.copy()
        q[free] = z[:-1]
        return q, z[-1]

    def residuals(z):
        q, tk = unpack(z)
        x0, p = fm.initial_state(q)
        solution = solve_ivp(lambda s, x: np.asarray(rhs(s, x, p)).ravel(), (tk, t[-1]), x0, t_eval=t, rtol=1e-8, atol=1e-9)
        return (solution.y[0:3].T - observed).ravel()

    z0 = np.r_[q0[free], min(max(tk0, lo), hi)]
    lower = np.r_[problem.lower[free], lo - 1e-9]
    upper = np.r_[problem.upper[free], hi + 1e-9]
    began = CLOCK()
    answer = least_squares(residuals, np.clip(z0, lower, upper), bounds=(lower, upper), loss="soft_l1", f_scale=problem.noise)
    return CLOCK() - began, unpack(answer.x)[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scipy-flights", type=int, default=4, help="flights the SciPy baseline fits (it is slow)")
    parser.add_argument("--hawkeye", action="store_true", help="also time kloppy's Hawk-Eye minute")
    args = parser.parse_args()
    track, truth = synthetic_track(KICKS, 60.0, rate=50.0, noise=0.03, glitches=10, seed=7)
    clear_cache()
    began = CLOCK()
    segmentation = segment(track)
    segment_time = CLOCK() - began
    flights = segmentation.flights
    cold, results = _fit_all(track, flights)
    began = CLOCK()
    segment(track)
    warm, _ = _fit_all(track, flights)
    warm_total = CLOCK() - began
    totals, walls, solves = _per_kick(track, flights)
    kicks = sum(f.event == "kick" for f in flights)
    trusted = sum(r.quality["ok"] for r in results)
    print(f"clock: {'CPU time of this thread' if CLOCK is time.thread_time else 'wall'}")
    print(f"track: 60 s at 50 Hz, {len(track.t)} samples, {len(truth)} kicks made; found {len(flights)} flights ({kicks} kicks), {trusted} trusted")
    print(f"segmentation: {segment_time * 1000:.0f} ms")
    print(f"cold, every flight: {cold:.2f} s; warm, every flight: {warm:.2f} s; so building the solvers: ~{cold - warm:.2f} s")
    print(
        f"the whole 60 s track segmented and every flight fitted: cold {segment_time + cold:.2f} s, "
        f"warm {warm_total:.2f} s (one core; target <= 10 s)"
    )
    share = statistics.median(s / w for s, w in zip(solves, walls))
    print(
        f"warm per kick: median {1000 * statistics.median(totals):.0f} ms, max {1000 * max(totals):.0f} ms; IPOPT takes "
        f"{100 * share:.0f} % of the wall time, the rest is the guess, standard errors, CVODES verification, landing"
    )
    spent = _where_time_goes(track, flights)
    print(
        f"where {len(flights)} warm fits' {spent['total']:.2f} s (wall, cProfile) go: "
        + ", ".join(f"{label} {seconds:.2f} s" for label, seconds in spent.items() if label != "total")
    )
    shared = fit_model(SCENARIO, ("drag",))
    scipy_times, gaps = [], []
    for flight, result in list(zip(flights, results))[: args.scipy_flights]:
        span = slice(flight.first, flight.last + 1)
        problem = TrajectoryFit(
            SCENARIO, Observations(track.t[span], track.position[span]), start=flight.start,
            kick_window=flight.kick_window, landing_window=flight.landing_window, model=shared,
        )  # fmt: skip
        elapsed, q = _scipy_fit(problem)
        scipy_times.append(elapsed)
        gaps.append(abs(q[3] - result.kick["v0"]))
    baseline = statistics.median(scipy_times)
    ours = statistics.median(totals[: args.scipy_flights])
    print(
        f"SciPy least_squares + solve_ivp on the first {len(scipy_times)} flights: median {baseline:.2f} s per kick; "
        f"ours warm {1000 * ours:.0f} ms: {baseline / ours:.1f}x faster; |v0 difference| <= {max(gaps):.2g} m/s"
    )
    print(f"a match of 1000 kicks, warm: ~{1000 * statistics.median(totals):.0f} s of fitting on one core")
    if args.hawkeye:
        import kloppy

        files = Path(kloppy.__file__).parent / "tests" / "files"
        began = CLOCK()
        real = read_kloppy(files / "hawkeye_1_1.football.samples.ball", "hawkeye", meta_data=str(files / "hawkeye_meta.json"))
        read_time = CLOCK() - began
        real_flights = segment(real).flights
        elapsed, real_results = _fit_all(real, real_flights)
        ok = sum(r.quality["ok"] for r in real_results)
        print(
            f"Hawk-Eye minute (kloppy sample): read {read_time:.1f} s, {len(real_flights)} flights fitted in {elapsed:.1f} s "
            f"(solvers cached from the synthetic run where the lengths match), {ok} trusted"
        )


if __name__ == "__main__":
    main()
