"""Ground friction: skid, then roll; friction changes the spin at a bounce; energy never rises."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.params import Air, Ball, Ground, Kick, ParameterError, Scenario, Settings
from soccer_casadi.simulation.simulator import Simulator

BALL = Ball(mass=0.43, diameter=0.22, inertia_factor=2.0 / 3.0)
TURF = Ground(name="turf", stiffness=29000.0, damping=32.2, rolling_resistance=0.13, friction=0.6)
NO_AIR = Air(density=0.0)


def _simulate(kick: Kick, ground: Ground = TURF, air: Air = NO_AIR, t_end: float = 10.0):
    scenario = Scenario(ball=BALL, air=air, ground=ground, kick=kick, settings=Settings(t_end=t_end, dt=0.01))
    model = HybridModel(scenario)
    return model, Simulator(model).run()


def _on_the_ground(vx: float, wz: float) -> Kick:
    return Kick(v0=vx, theta_deg=0.0, beta_deg=0.0, spin=(0.0, 0.0, wz))


def test_backspin_becomes_a_forward_skid_then_a_roll():
    """Coulomb friction conserves angular momentum about the contact point during the skid.

    Closed forms (no air): slip u = vx + r wz falls at mu g (1 + 1/f), so the skid lasts
    u0 / (mu g (1 + 1/f)); the ball then rolls at (vx0 - f r wz0) / (1 + f).
    """
    vx0, wz0 = 5.0, 30.0  # backspin: a rolling ball along +x has wz = -vx / r
    model, trajectory = _simulate(_on_the_ground(vx0, wz0))
    assert model.initial_phase(model.initial_state()) == Phase.CONTACT  # it starts skidding
    rolling = trajectory.events_of("rolling")[0]
    f, r, mu, g = BALL.inertia_factor, BALL.radius, TURF.friction, 9.80665
    u0 = vx0 + r * wz0
    assert rolling.t == pytest.approx(u0 / (mu * g * (1 + 1 / f)), rel=0.01)
    roll_speed = (vx0 - f * r * wz0) / (1 + f)
    assert rolling.velocity[0] == pytest.approx(roll_speed, abs=TURF.grip_speed)
    # After the switch (which projects the last few cm/s of slip the same way) the ball rolls at
    # exactly that speed: friction and the normal force act at the contact point, so the skid
    # conserves angular momentum about it.
    after = np.flatnonzero((trajectory.t == rolling.t) & (trajectory.phase == int(Phase.ROLL)))[0]
    assert trajectory.velocity[after, 0] == pytest.approx(roll_speed, rel=1e-7)
    assert trajectory.spin[after, 2] == pytest.approx(-roll_speed / r, rel=1e-7)
    assert rolling.spin[2] < 0  # the backspin has turned into forward rotation
    assert rolling.phase_before == Phase.CONTACT and rolling.phase_after == Phase.ROLL
    assert trajectory.rest is not None and trajectory.rest.position[0] > 0


def test_strong_backspin_makes_the_ball_come_back():
    _, trajectory = _simulate(_on_the_ground(2.0, 60.0))
    rolling = trajectory.events_of("rolling")[0]
    assert rolling.velocity[0] < 0  # (2 - f r 60) / (1 + f) < 0: it rolls back towards the kicker
    assert trajectory.rest.position[0] < trajectory.events_of("rolling")[0].position[0]


def test_without_friction_the_ball_slides_and_never_grips():
    _, trajectory = _simulate(_on_the_ground(3.0, 0.0), ground=Ground(name="ice", friction=0.0), t_end=1.0)
    assert trajectory.events_of("rolling") == []
    np.testing.assert_allclose(trajectory.velocity[-1, 0], 3.0, rtol=1e-9)


def test_friction_at_a_bounce_slows_the_ball_and_gives_it_topspin():
    kick = Kick(v0=10.0, theta_deg=-30.0, beta_deg=0.0, position=(0.0, 0.0, 0.0))
    _, trajectory = _simulate(kick, t_end=0.2)
    liftoff = trajectory.events_of("liftoff")[0]
    assert liftoff.spin[2] < -10.0  # forward rotation
    assert liftoff.velocity[0] < 10.0 * np.cos(np.radians(30.0)) - 0.5


def _energy(trajectory) -> np.ndarray:
    inertia = BALL.inertia_factor * BALL.mass * BALL.radius**2
    v, w, y = trajectory.velocity, trajectory.spin, trajectory.position[:, 1]
    kinetic = 0.5 * BALL.mass * np.sum(v**2, axis=1) + 0.5 * inertia * np.sum(w**2, axis=1)
    on_spring = np.isin(trajectory.phase, [int(Phase.CONTACT), int(Phase.STICK)])
    elastic = np.where(on_spring, 0.5 * TURF.stiffness * np.minimum(y, 0.0) ** 2, 0.0)
    return kinetic + BALL.mass * 9.80665 * y + elastic


def test_mechanical_energy_never_rises_through_bounces_skid_and_roll():
    kick = Kick(v0=12.0, theta_deg=35.0, beta_deg=10.0, spin=(5.0, 20.0, 40.0))
    _, trajectory = _simulate(kick, air=Air(), t_end=8.0)
    energy = _energy(trajectory)
    assert np.all(np.diff(energy) <= 1e-6 * energy[0])
    assert {"touchdown", "liftoff", "rolling", "rest"} <= {e.kind for e in trajectory.events}


def test_negative_friction_is_rejected():
    with pytest.raises(ParameterError, match="friction"):
        Ground(name="x", friction=-0.1)
    with pytest.raises(ParameterError, match="grip_speed"):
        Ground(name="x", grip_speed=0.0)


def _rolling_with_sidespin(pivot_friction: float, spin_y: float = 20.0):
    ground = Ground(name="turf", stiffness=29000.0, damping=32.2, rolling_resistance=0.13, friction=0.6,
                    pivot_friction=pivot_friction)
    kick = Kick(v0=3.0, theta_deg=0.0, beta_deg=0.0, spin=(0.0, spin_y, -3.0 / BALL.radius))
    return _simulate(kick, ground=ground, t_end=1.0)


def test_the_contact_patch_brakes_spin_about_the_vertical_as_hertz_says():
    """Rolling without air: N = m g, patch a = sqrt(2 r N / k), moment (3 pi / 16) mu N a, so w_y falls linearly."""
    model, trajectory = _rolling_with_sidespin(1.0)
    assert trajectory.phase[0] == Phase.ROLL
    weight = BALL.mass * 9.80665
    patch = np.sqrt(BALL.diameter * weight / TURF.stiffness + 1e-4**2)
    moment = 3 * np.pi / 16 * TURF.friction * weight * patch
    inertia = BALL.inertia_factor * BALL.mass * BALL.radius**2
    # w_y' = -(M / I) w_y / sqrt(w_y^2 + eps^2) (regularised with eps = 1 rad/s), by SciPy
    rate = moment / inertia
    expected = solve_ivp(lambda _, w: -rate * w / np.sqrt(w**2 + 1.0), (0.0, trajectory.t[-1]), [20.0],
                         t_eval=trajectory.t, rtol=1e-12, atol=1e-12).y[0]
    np.testing.assert_allclose(trajectory.spin[:, 1], expected, rtol=1e-6)
    assert expected[-1] == pytest.approx(20.0 - rate * trajectory.t[-1], rel=2e-3)  # nearly linear
    assert trajectory.spin[-1, 1] < 19.0


def test_pivot_friction_zero_keeps_the_vertical_spin():
    _, trajectory = _rolling_with_sidespin(0.0)
    np.testing.assert_allclose(trajectory.spin[:, 1], 20.0, rtol=1e-9)


def test_a_bounce_brakes_sidespin():
    kick = Kick(v0=12.0, theta_deg=-40.0, beta_deg=0.0, spin=(0.0, 80.0, 0.0))
    _, trajectory = _simulate(kick, t_end=0.1)
    assert trajectory.phase[0] == Phase.CONTACT  # starts at the ground, moving down
    liftoff = trajectory.events_of("liftoff")[0]
    assert liftoff.spin[1] < 80.0 - 5.0
