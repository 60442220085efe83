"""Initial guesses of a routed kick from the batch kernel over a coarse grid of kicks.

:func:`grid_guesses` simulates a grid of unspun kicks (launch speed x
elevation x a few orientations around the aim) with
:func:`~soccer_casadi.batch.kernel.simulate_batch` and returns the kicks that
come closest to the goal of the problem (the target at the arrival time, or
the spot where the ball comes to rest) among those whose path looks like the
asked-for route at the kernel's resolution (its touchdown count and the phase
at the arrival time). The exact-event simulator then reads each guess's mode
sequence (:mod:`soccer_casadi.optimal.modes`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from soccer_casadi.batch.kernel import StepSizes, simulate_batch
from soccer_casadi.model.params import Scenario

#: Grid of the guesses: launch speed step (m/s), elevation step (degrees), orientations around the aim
#: (degrees; an unspun ball in still air keeps its heading, so the aim alone).
SPEED_STEP = 1.0
ELEVATION_STEP = 4.0
AIM_OFFSETS = (0.0,)
#: Guesses per touchdown count: the two closest (a lob and a drive reach one point at one time).
PER_COUNT = 2
#: A grid kick farther than this (m) from the goal is no guess: the grid's spacing (1 m/s, 4 degrees) moves
#: a 30 m pass by about 2 m, so a goal no grid kick of the route comes this close to is out of its reach.
FARTHEST = 5.0
#: Guesses are taken among the kicks that miss by at most this much more than the closest (m).
NEAR = 2.0
#: Contact steps per spring period in the guessing runs: a sixteenth, the exact simulator's own check spacing
#: (the kernel's default 400 is for millimetres at rest; a guess needs decimetres).
GUESS_STEPS = StepSizes(contact_per_period=16)
#: Samples up to the arrival time.
ARRIVAL_SAMPLES = 25
#: Simulated time of a kick asked to come to rest (s): a 40 m/s ball on grass rests within it.
REST_HORIZON = 40.0


@dataclass(frozen=True)
class GridResult:
    """What the grid says of each kick.

    Attributes
    ----------
    kicks : numpy.ndarray
        (N, 6) launch-map inputs (v0 m/s, theta deg, beta deg, spin rad/s).
    miss : numpy.ndarray
        (N,) distance (m) from the goal (the target at the arrival time, or the rest spot).
    touchdowns : numpy.ndarray
        (N,) touchdowns up to the arrival (or in all).
    arrival_phase : numpy.ndarray or None
        (N,) phase code at the arrival time (None when asked for the rest spot).
    arrival_speed : numpy.ndarray
        (N,) speed at the arrival (m/s; 0 at rest).
    """

    kicks: np.ndarray
    miss: np.ndarray
    touchdowns: np.ndarray
    arrival_phase: np.ndarray | None
    arrival_speed: np.ndarray


def kick_grid(aim_deg: float, max_speed: float, theta_range: tuple[float, float]) -> np.ndarray:
    """(N, 6) unspun kicks: speeds up to ``max_speed``, elevations in ``theta_range`` (level included), around ``aim_deg``."""
    speeds = np.arange(2.0, max_speed + 1e-9, SPEED_STEP)
    low, high = theta_range
    elevations = np.unique(np.r_[np.arange(math.ceil(low / ELEVATION_STEP) * ELEVATION_STEP, high + 1e-9, ELEVATION_STEP),
                                 [0.0] if low <= 0.0 <= high else []])
    betas = aim_deg + np.asarray(AIM_OFFSETS)
    V, TH, BE = np.meshgrid(speeds, elevations, betas, indexing="ij")
    kicks = np.zeros((V.size, 6))
    kicks[:, 0], kicks[:, 1], kicks[:, 2] = V.ravel(), TH.ravel(), BE.ravel()
    return kicks


def run_grid(scenario: Scenario, kicks: np.ndarray, goal: np.ndarray, arrival_time: float | None) -> GridResult:
    """Simulate ``kicks`` with the batch kernel and measure each one's miss of ``goal`` (m).

    ``arrival_time`` (s): the goal is the centre position at that time; None: the rest position.
    """
    common = dict(ball=scenario.ball, air=scenario.air, ground=scenario.ground, position=scenario.kick.position,
                  steps=GUESS_STEPS, spin=kicks[:, 3:6])
    if arrival_time is not None:
        result = simulate_batch(kicks[:, 0], kicks[:, 1], kicks[:, 2], t_end=arrival_time,
                                dt=arrival_time / ARRIVAL_SAMPLES, **common)
        at = result.samples[:, -1, :]
        miss = np.linalg.norm(at[:, 0:3] - goal, axis=1)
        return GridResult(kicks, miss, result.touchdowns, result.sample_phase[:, -1],
                          np.linalg.norm(at[:, 3:6], axis=1))
    result = simulate_batch(kicks[:, 0], kicks[:, 1], kicks[:, 2], t_end=REST_HORIZON, **common)
    miss = np.linalg.norm(result.rest_position - goal, axis=1)
    miss[np.isnan(miss)] = np.inf
    return GridResult(kicks, miss, result.touchdowns, None, np.zeros(len(kicks)))


def best_guesses(grid: GridResult, admissible: Callable[[GridResult], np.ndarray],
                 count: int) -> list[tuple[np.ndarray, int]]:
    """Up to ``count`` kicks of the grid that ``admissible`` accepts, at most :data:`PER_COUNT` per touchdown count,
    each with its touchdown count.

    Among the kicks that miss by at most :data:`NEAR` (m) more than the closest and by at most
    :data:`FARTHEST` (m), the fewest
    touchdowns first (the shortest mode sequence, the smallest NLP), then the closest.
    """
    ok = np.flatnonzero(admissible(grid) & (grid.miss <= FARTHEST))
    if ok.size == 0:
        return []
    near = ok[grid.miss[ok] <= grid.miss[ok].min() + NEAR]
    order = near[np.lexsort((grid.miss[near], grid.touchdowns[near]))]
    chosen, seen = [], {}
    for i in order:
        key = int(grid.touchdowns[i])
        if seen.get(key, 0) == PER_COUNT:
            continue
        seen[key] = seen.get(key, 0) + 1
        chosen.append((grid.kicks[i].copy(), key))
        if len(chosen) == count:
            break
    return chosen
