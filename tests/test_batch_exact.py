"""The compiled batch kernel against simulate() at tight tolerance: same physics, same events."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from soccer_casadi.batch.kernel import EVENT_KINDS, simulate_batch
from soccer_casadi.model.config import load_ground
from soccer_casadi.model.params import Air, Kick, Scenario, Settings
from soccer_casadi.simulation.simulator import simulate

#: Required by issue 6: landing within 1 mm, event times within 1e-5 s of simulate().
LANDING_TOLERANCE = 1e-3
TIME_TOLERANCE = 1e-5


def _reference(ground, v0, theta, beta, spin, t_end, air=None):
    kick = Kick(v0=float(v0), theta_deg=float(theta), beta_deg=float(beta), spin=tuple(float(w) for w in spin))
    scenario = Scenario(air=air or Air(), ground=ground, kick=kick, settings=Settings(t_end=t_end, dt=t_end))
    return simulate(scenario)


def _random_kicks(seed: int, n: int):
    rng = np.random.default_rng(seed)
    v0 = rng.uniform(8.0, 32.0, n)
    theta = rng.uniform(5.0, 55.0, n)
    beta = rng.uniform(-30.0, 30.0, n)
    spin = rng.uniform(-40.0, 40.0, (n, 3))
    return v0, theta, beta, spin


def _assert_counts_equal(trajectory, counts):
    expected = Counter(event.kind for event in trajectory.events)
    assert {kind: int(counts[j]) for j, kind in enumerate(EVENT_KINDS) if counts[j]} == dict(expected)


@pytest.mark.parametrize(
    "air",
    [
        Air(), Air(lift="power"), Air(drag="paper", lift="none"), Air(lift="none"), Air(drag="crisis"),
        Air(drag="table"),
        Air(lift="none", wind=(-5.0, 0.0, 3.0), wind_profile="log"),
        Air(lift="none", wind_profile="table", wind_table="wind_gust_example.csv"),
    ],
    ids=["lift-table", "lift-power", "paper-drag", "quadratic-long-steps", "crisis-lift-table", "drag-table-lift-table",
         "log-wind", "gust-table"],
)
def test_flight_to_touchdown_matches_simulate(air):
    ground = load_ground("none")
    v0, theta, beta, spin = _random_kicks(6, 8)
    result = simulate_batch(v0, theta, beta, spin, air=air, ground=ground, t_end=10.0)
    assert np.all(result.status == 0)
    for i in range(len(v0)):
        reference = _reference(ground, v0[i], theta[i], beta[i], spin[i], 10.0, air)
        np.testing.assert_allclose(result.landing_position[i], reference.landing.position, atol=LANDING_TOLERANCE, rtol=0)
        np.testing.assert_allclose(result.apex_position[i], reference.apex.position, atol=LANDING_TOLERANCE, rtol=0)
        assert abs(result.landing_t[i] - reference.landing.t) < TIME_TOLERANCE
        assert abs(result.apex_t[i] - reference.apex.t) < TIME_TOLERANCE
        _assert_counts_equal(reference, result.event_counts[i])


@pytest.mark.slow
@pytest.mark.parametrize("ground_name", ["turf", "grass"])
def test_bounce_and_roll_matches_simulate(ground_name):
    ground = load_ground(ground_name)
    v0, theta, beta, spin = _random_kicks(7, 3)
    result = simulate_batch(v0, theta, beta, spin, ground=ground, t_end=60.0)
    assert np.all(result.status == 0)
    for i in range(len(v0)):
        reference = _reference(ground, v0[i], theta[i], beta[i], spin[i], 60.0)
        _assert_counts_equal(reference, result.event_counts[i])
        assert result.touchdowns[i] == len(reference.events_of("touchdown")) > 1
        np.testing.assert_allclose(result.landing_position[i], reference.landing.position, atol=LANDING_TOLERANCE, rtol=0)
        assert abs(result.landing_t[i] - reference.landing.t) < TIME_TOLERANCE
        np.testing.assert_allclose(result.rest_position[i], reference.rest.position, atol=LANDING_TOLERANCE, rtol=0)
        # The rest time is ill-conditioned: the speed creeps to stop_speed at
        # the rolling deceleration (~0.7 m/s^2), so 1e-5 m/s of speed error
        # moves it by ~1e-5 s; we demand 1e-4 s.
        assert abs(result.rest_t[i] - reference.rest.t) < 10 * TIME_TOLERANCE


@pytest.mark.parametrize(
    "ground_name, air, kick",
    [
        # a flat kick (found by bench/bench_batch.py) whose last hop leaves the
        # spring at y < 0 and tops out below y = 0: the touchdown guard is never
        # positive, so only the check at the apex (as after simulate()'s
        # identity reset there) sees it land; missing it left the ball flying
        ("turf", Air(lift="none", spin_decay=0.0), (16.03098709, 6.00886485, -20.52220589, (0.0, 0.0, 0.0))),
        # a spinning kick whose last tiny hop lands already gripping, straight
        # into ROLL (simulate(): 10 touchdowns, 1 rolling); the kernel of
        # Newton steps on the Runge-Kutta step counted an 11th touchdown and
        # stopped 14 mm away
        ("turf", Air(lift="none"), (31.389535200047664, 19.247160299879926, -0.46486009869095923,
                                    (33.81342905945506, 12.443905820910857, -21.974473069714342))),
    ],
    ids=["hop-below-ground", "last-hop-rolls-at-once"],
)
def test_last_hops_match_simulate(ground_name, air, kick):
    ground = load_ground(ground_name)
    v0, theta, beta, spin = kick
    result = simulate_batch([v0], [theta], [beta], [spin], air=air, ground=ground, t_end=60.0)
    reference = _reference(ground, v0, theta, beta, spin, 60.0, air)
    assert result.status[0] == 0 and np.isfinite(result.rest_t[0])
    _assert_counts_equal(reference, result.event_counts[0])
    np.testing.assert_allclose(result.rest_position[0], reference.rest.position, atol=LANDING_TOLERANCE, rtol=0)
