"""A ground-projected (x, z) track cannot in general tell a low flight from a roll: the segmenter says what it
decided for every stretch and on what evidence (:func:`soccer_casadi.analysis.tracking.roll_test`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_casadi.analysis.tracking import BallTrack, SyntheticKick, segment, synthetic_track
from soccer_casadi.model.params import Scenario

#: Rolling resistance of the project's grass (models/grounds/grass.toml), g, and the drag of the
#: project's ball in the project's air (C_d = 0.25): K / m = rho C_d pi d^2 / (8 m).
MU_R, G = 0.11, 9.80665
SCENARIO = Scenario()
K_OVER_M = SCENARIO.air.density * SCENARIO.air.cd * math.pi * SCENARIO.ball.diameter**2 / (8 * SCENARIO.ball.mass)


def _rolled(v0: float, duration: float, rate: float = 25.0, noise: float = 0.02, seed: int = 0) -> BallTrack:
    """The ball at rest for 1 s, kicked along the ground at v0 (m/s) at t = 1 s to roll for ``duration`` (s),
    dv/dt = -mu_r g - (K/m) v^2 in a straight line, then stopped dead; 2D, with Gaussian noise."""
    t = (np.arange(int((2.0 + duration) * rate)) + 0.5) / rate
    fine = np.arange(0.0, duration + 1e-9, 1e-4)
    speed = np.empty_like(fine)
    speed[0] = v0
    for i in range(1, len(fine)):
        speed[i] = speed[i - 1] - 1e-4 * (MU_R * G + K_OVER_M * speed[i - 1] ** 2)
    distance = np.r_[0.0, np.cumsum(0.5 * (speed[1:] + speed[:-1]) * 1e-4)]
    along = np.interp(np.clip(t - 1.0, 0.0, duration), fine, distance)
    direction = np.array([math.cos(0.3), math.sin(0.3)])
    position = np.full((len(t), 3), np.nan)
    position[:, [0, 2]] = np.outer(along, direction) + np.random.default_rng(seed).normal(0.0, noise, (len(t), 2))
    return BallTrack(t, position, np.ones(len(t), dtype=int), "synthetic roll")


def _moving(segmentation, track, start: float):
    """The stretch that starts at the kick at ``start`` (s)."""
    return next(s for s in segmentation.stretches if abs(track.t[s.first] - start) < 0.1)


def test_a_slow_roll_decelerates_more_than_drag_can_slow_a_flight_and_is_not_fitted():
    track = _rolled(5.5, 1.2)
    segmentation = segment(track)
    stretch = _moving(segmentation, track, 1.0)
    assert stretch.kind == "roll", stretch
    assert "rolling resistance" in stretch.reason and "decelerates at" in stretch.reason
    assert segmentation.flights == []


def test_a_fast_roll_is_taken_for_a_flight_and_says_it_could_be_a_roll():
    # At 12 m/s drag dominates the deceleration: a flight this long and fast could decelerate as much.
    track = _rolled(12.0, 1.5)
    segmentation = segment(track)
    stretch = _moving(segmentation, track, 1.0)
    assert stretch.kind == "flight" and "cannot rule out a roll" in stretch.reason, stretch
    assert [f.reason for f in segmentation.flights] == [stretch.reason]


@pytest.mark.parametrize("height", [True, False], ids=["3D", "2D"])
def test_flights_say_why_they_are_flights(height):
    kicks = [SyntheticKick(1.0, 20.0, 25.0, 10.0), SyntheticKick(7.0, 15.0, 35.0, -150.0, (0.0, 15.0, 0.0))]
    track, truth = synthetic_track(kicks, 12.0, rate=25.0, noise=0.02, seed=3, height=height)
    segmentation = segment(track)
    for known in truth:
        stretch = _moving(segmentation, track, known["t_kick"])
        assert stretch.kind == "flight", stretch
        if height:
            assert stretch.reason.startswith("rises to")
        else:
            # Its deceleration is within a flight's: a flight, on the evidence of a bounce at its end or by default.
            assert stretch.reason.startswith("2D") and "decelerates at" in stretch.reason, stretch
            assert "ends in a bounce" in stretch.reason or "cannot rule out a roll" in stretch.reason, stretch
    # Every sample between the first and the last stretch belongs to exactly one stretch.
    covered = np.concatenate([np.arange(s.first, s.last + 1) for s in segmentation.stretches])
    assert np.array_equal(covered, np.arange(len(track.t)))
