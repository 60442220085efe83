"""Events are located exactly, never missed, and do not depend on the output sampling."""

from types import SimpleNamespace

import numpy as np
import pytest

from soccer_casadi import Air, Ground, Kick, Phase, Scenario, Settings, simulate
from soccer_casadi.model.config import load_ground
from soccer_casadi.model.physics.kick import launch_velocity_of


def _bouncing(ground: Ground, dt: float, v0=12.0, theta=40.0, t_end=120.0) -> Scenario:
    return Scenario(
        air=Air(drag="quadratic"),
        ground=ground,
        kick=Kick(v0=v0, theta_deg=theta, beta_deg=10.0),
        settings=Settings(t_end=t_end, dt=dt),
    )


def _signature(trajectory):
    return [e.kind for e in trajectory.events], np.array([e.t for e in trajectory.events])


def test_event_list_does_not_depend_on_output_sampling():
    coarse = simulate(_bouncing(load_ground("rigid"), dt=0.5))
    fine = simulate(_bouncing(load_ground("rigid"), dt=0.001))
    kinds_coarse, times_coarse = _signature(coarse)
    kinds_fine, times_fine = _signature(fine)
    assert kinds_coarse == kinds_fine
    # Bitwise equal: the integration never sees the output grid.
    np.testing.assert_array_equal(times_coarse, times_fine)
    assert len(coarse.t) < len(fine.t) / 50


def test_multi_bounce_kick_ends_at_rest_with_every_bounce():
    trajectory = simulate(_bouncing(load_ground("rigid"), dt=0.01))
    kinds = [e.kind for e in trajectory.events]
    assert kinds[-2:] == ["rolling", "rest"]
    touchdowns = trajectory.events_of("touchdown")
    assert len(touchdowns) >= 10
    # Every touchdown is followed by the end of that contact (after the contact point's
    # grip and release, stick and slip, in between), every flight has one apex.
    ends = [e for e in trajectory.events[:-2] if e.kind not in ("stick", "slip")]
    for i, event in enumerate(ends[:-1]):
        if event.kind == "touchdown":
            assert ends[i + 1].kind in ("liftoff", "rolling")
        if event.kind == "liftoff":
            assert ends[i + 1].kind in ("apex", "touchdown")
    assert "stick" in kinds
    # Between touchdown and lift-off the ball is below its resting height; in flight
    # the sampled height never goes below zero without a touchdown.
    flight = trajectory.phase == Phase.FLIGHT
    contact = np.isin(trajectory.phase, [Phase.CONTACT, Phase.STICK])
    assert np.all(trajectory.position[contact, 1] <= 1e-12)
    rising_from_contact = np.concatenate([[False], (trajectory.phase[1:] == Phase.FLIGHT) & contact[:-1]])
    assert np.all(trajectory.position[flight & ~rising_from_contact, 1] >= -2e-3)
    # Rest: zero velocity, on the ground, and the trajectory ends there.
    rest = trajectory.rest
    assert rest is not None and rest.t == trajectory.t[-1]
    np.testing.assert_array_equal(trajectory.state[-1, 3:], 0.0)


def test_bounce_times_converge_under_a_finer_internal_step(monkeypatch):
    """A much finer internal step finds the same events: none was skipped."""
    reference = simulate(_bouncing(load_ground("turf"), dt=0.05))
    hybrid = __import__("soccer_casadi.model.hybrid", fromlist=["x"])
    monkeypatch.setattr(hybrid, "FLIGHT_MAX_STEP", 0.005)
    monkeypatch.setattr(hybrid, "CONTACT_STEPS_PER_PERIOD", 128)
    monkeypatch.setattr(hybrid, "ROLL_MAX_STEP", 0.01)
    refined = simulate(_bouncing(load_ground("turf"), dt=0.05))
    kinds_ref, times_ref = _signature(reference)
    kinds_fine, times_fine = _signature(refined)
    assert kinds_ref == kinds_fine
    np.testing.assert_allclose(times_ref, times_fine, atol=1e-8)


def test_stiff_ground_still_works():
    stiff = Ground(name="steel", stiffness=1e6, damping=30.0, rolling_resistance=0.05)
    trajectory = simulate(_bouncing(stiff, dt=0.01))
    contact_times = [
        lift.t - down.t
        for down, lift in zip(trajectory.events_of("touchdown"), trajectory.events_of("liftoff"))
    ]
    # Half a period of sqrt(k/m): pi * sqrt(0.43 / 1e6) = 2.06 ms, a little less with damping.
    assert contact_times[0] == pytest.approx(np.pi * np.sqrt(0.43 / 1e6), rel=0.05)
    assert trajectory.rest is not None


def test_rolling_ball_stops_as_the_rolling_resistance_closed_form_says():
    """Rolling DAE against the closed form of a shell rolling under rolling resistance."""
    turf = load_ground("turf")
    v0, beta = 3.3, np.radians(20.0)
    radius = 0.2286 / 2
    velocity = np.array([v0 * np.cos(beta), 0.0, -v0 * np.sin(beta)])
    rolling_spin = (velocity[2] / radius, 0.0, -velocity[0] / radius)
    scenario = Scenario(
        air=Air(drag="paper", K=(0.0, 0.0, 0.0), lift="none", spin_decay=0.0),
        ground=turf,
        kick=Kick(v0=v0, theta_deg=0.0, beta_deg=20.0, spin=rolling_spin),
        settings=Settings(t_end=30.0),
    )
    trajectory = simulate(scenario)
    assert [e.kind for e in trajectory.events] == ["rest"]
    assert trajectory.phase[0] == Phase.ROLL
    f = scenario.ball.inertia_factor
    g = scenario.air.gravity
    # m (1 + f) a = -mu_r m g: a rolling shell decelerates at mu_r g / (1 + f).
    deceleration = turf.rolling_resistance * g / (1 + f)
    np.testing.assert_allclose(trajectory.velocity[0], velocity, rtol=1e-12)
    assert trajectory.rest.t == pytest.approx(v0 / deceleration, abs=turf.stop_speed / deceleration)
    assert trajectory.horizontal_distance(trajectory.rest) == pytest.approx(v0**2 / (2 * deceleration), abs=1e-5)
    # Still rolling without slip at every sample; normal force = weight; y = 0 (a genuine DAE).
    rolling = trajectory.phase == Phase.ROLL
    np.testing.assert_allclose(trajectory.spin[rolling, 2], -trajectory.velocity[rolling, 0] / radius, atol=1e-9)
    np.testing.assert_allclose(trajectory.forces["contact"][rolling, 1], scenario.ball.mass * g, rtol=1e-9)
    np.testing.assert_allclose(trajectory.position[:, 1], 0.0, atol=1e-12)


def test_ball_pushed_without_spin_skids_then_rolls_then_rests():
    turf = load_ground("turf")
    still_air = Air(drag="paper", K=(0.0, 0.0, 0.0), lift="none", spin_decay=0.0)
    trajectory = simulate(
        Scenario(air=still_air, ground=turf, kick=Kick(v0=3.3, theta_deg=0.0, beta_deg=0.0), settings=Settings(t_end=30.0))
    )
    assert [e.kind for e in trajectory.events] == ["rolling", "rest"]
    grip = trajectory.events_of("rolling")[0]
    radius, f = 0.2286 / 2, 0.6667
    slip = grip.velocity[0] + radius * grip.spin[2]
    assert 0.0 < slip <= turf.grip_speed * (1 + 1e-9)
    # Coulomb friction at the contact point has no moment about it: angular momentum about
    # the contact, m r v + I w, is kept through the skid, so v (1 + f) - f slip = v0
    # (rolling resistance, a moment of mu_r N r about it, takes 2e-5 of it over 0.22 s).
    assert grip.velocity[0] * (1 + f) - f * slip == pytest.approx(3.3, rel=1e-4)


def test_no_ground_stops_at_the_first_touchdown():
    trajectory = simulate(
        Scenario(kick=Kick(v0=20.0, theta_deg=30.0, beta_deg=30.0), settings=Settings(t_end=10.0))
    )
    assert [e.kind for e in trajectory.events] == ["apex", "touchdown"]
    assert trajectory.t[-1] == trajectory.landing.t
    assert trajectory.position[-1, 1] == pytest.approx(0.0, abs=1e-9)


def test_kick_phase_applies_the_average_impulsive_force():
    """Sub-model 1 as a phase: P = m (v2 - v1) / dt for dt, then flight with v2 (Eqs. 2.1a-b)."""
    kick = Kick(v0=20.0, theta_deg=30.0, beta_deg=30.0, duration=0.012)
    trajectory = simulate(Scenario(kick=kick, settings=Settings(t_end=5.0, dt=0.001)))
    assert [e.kind for e in trajectory.events] == ["kick_end", "apex", "touchdown"]
    end = trajectory.events[0]
    v2 = launch_velocity_of(kick)
    assert end.t == pytest.approx(0.012, abs=1e-12)
    np.testing.assert_allclose(end.velocity, v2, rtol=1e-9)
    np.testing.assert_allclose(end.position, 0.5 * v2 * 0.012, rtol=1e-9)
    during = trajectory.phase == Phase.KICK
    assert during.sum() >= 10
    np.testing.assert_allclose(trajectory.forces["kick"][during], np.tile(0.43 * v2 / 0.012, (during.sum(), 1)), rtol=1e-12)
    assert np.linalg.norm(trajectory.forces["kick"][during][0]) == pytest.approx(0.43 * 20.0 / 0.012, rel=1e-12)
    assert np.all(trajectory.forces["kick"][~during] == 0.0)


@pytest.mark.parametrize("dt", [0.01, 0.05, 0.003, 0.5])
def test_samples_are_the_whole_output_grid_plus_the_events(dt):
    trajectory = simulate(_bouncing(load_ground("turf"), dt=dt, t_end=3.0))
    grid = np.arange(1, int(np.floor(3.0 / dt + 1e-9)) + 1) * dt
    event_times = {e.t for e in trajectory.events}
    on_grid = np.array([t for t in trajectory.t[1:] if t not in event_times])
    np.testing.assert_allclose(on_grid, grid[grid <= trajectory.t[-1] + 1e-12], rtol=0, atol=1e-12)
    assert np.all(np.diff(trajectory.t) >= 0)


class _AnalyticGuards:
    """A stand-in for a phase stepper whose state is time and whose guards are given functions of it."""

    def __init__(self, guards):
        self.guards = guards  # (value, rate) functions of t
        self.calls = 0
        # exact both ways in time, as FLIGHT is near enough: the search may integrate back from the fired end
        self.phase_model = SimpleNamespace(phase=Phase.FLIGHT)

    def state(self, t):
        return (np.array([t]), np.array([g(t) for g, _ in self.guards]), np.array([r(t) for _, r in self.guards]))

    def advance(self, x, p, t0, h):
        self.calls += 1
        return self.state(float(x[0]) + h)


def _first_zero(guards, a=0.0, b=1.0):
    from soccer_casadi.simulation.simulator import _Run

    stepper = _AnalyticGuards(guards)
    run = _Run.__new__(_Run)
    run.p = np.zeros(0)
    x_a, g_a, r_a = stepper.state(a)
    x_b, g_b, r_b = stepper.state(b)
    crossed = [j for j in range(len(guards)) if g_b[j] <= 0.0]
    j, tau, x = run._guard_root(stepper, crossed, a, 0.0, b - a, (g_a, r_a), (g_b, r_b, x_b), (a, x_a))
    return j, a + tau, float(x[0]), stepper


def test_two_guards_crossing_in_one_interval_give_the_earlier_zero_on_its_fired_side():
    late = (lambda t: 0.8 - t, lambda t: -1.0)
    early = (lambda t: np.cos(3.0 * t) - 0.5, lambda t: -3.0 * np.sin(3.0 * t))  # zero at pi / 9
    j, t, x, _ = _first_zero([late, early])
    assert j == 1
    assert t == x
    assert 0.0 <= t - np.pi / 9 <= 1e-12
    assert early[0](t) <= 0.0 < late[0](t)


def test_a_guard_flat_on_its_fired_side_is_closed_without_bisecting_the_bracket():
    """The stick guard's shape: slip^2 - grip^2 with the slip gone (flat at -grip^2) past the zero."""
    grip, k, end = 0.015, 40.0, 0.3

    def value(t):
        return k * max(end - t, 0.0) ** 2 - grip**2

    def rate(t):
        return -2.0 * k * max(end - t, 0.0)

    j, t, x, stepper = _first_zero([(value, rate)])
    zero = end - grip / np.sqrt(k)
    assert j == 0 and 0.0 <= t - zero <= 1e-12 and value(t) <= 0.0
    assert stepper.calls <= 12


def test_a_failed_chunk_is_halved_down_to_one_step_and_finds_the_same_events(monkeypatch):
    """An integrator failure inside a chunk (past an event, where the phase no longer holds) is retried shorter."""
    from soccer_casadi.errors import SimulationError
    from soccer_casadi.simulation import simulator

    scenario = _bouncing(load_ground("grass"), dt=0.05, t_end=30.0)
    reference = simulate(scenario)
    chunk = simulator.PhaseStepper.chunk
    calls = []

    def failing_when_long(self, x, p, t0, h, n):
        calls.append(n)
        if len(calls) > 20_000:
            raise AssertionError("the chunks do not shrink")
        if n > 2 * simulator.CHECKS_PER_STEP:
            raise SimulationError("the integrator failed (test)")
        return chunk(self, x, p, t0, h, n)

    monkeypatch.setattr(simulator.PhaseStepper, "chunk", failing_when_long)
    retried = simulator.Simulator(simulator.HybridModel(scenario)).run()
    kinds_ref, times_ref = _signature(reference)
    kinds, times = _signature(retried)
    assert kinds == kinds_ref
    np.testing.assert_allclose(times, times_ref, atol=1e-6)
    assert max(calls) > 2 * simulator.CHECKS_PER_STEP  # long chunks were tried, and failed
