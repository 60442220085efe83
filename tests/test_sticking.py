"""The sticking sub-phase of ground contact (STICK): no slip, inside the friction cone, released at its edge.

STICK replaces the regularised Coulomb friction of CONTACT once the contact point's slip has
died: the grip force is algebraic (no slip), the normal force the spring-dashpot's, and the
``slip`` guard returns the ball to CONTACT where the grip force reaches mu N
(:mod:`soccer_casadi.model.hybrid`).
"""

from __future__ import annotations

import numpy as np
import pytest

import soccer_casadi.model.physics.ground as ground_module
from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import GRIP_FORCE_EPSILON, HybridModel
from soccer_casadi.model.params import Air, Ball, Ground, Kick, Scenario, Settings
from soccer_casadi.model.physics.ground import slip_velocity
from soccer_casadi.simulation.simulator import Simulator

BALL = Ball(mass=0.43, diameter=0.22, inertia_factor=2.0 / 3.0)
TURF = Ground(name="turf", stiffness=29000.0, damping=32.2, rolling_resistance=0.13, friction=0.6)
#: A bouncing, curling kick with side- and topspin through the air, to rest (seconds).
KICK = Kick(v0=18.0, theta_deg=25.0, beta_deg=5.0, spin=(3.0, 15.0, -25.0))


def _run(kick: Kick = KICK, ground: Ground = TURF, t_end: float = 15.0):
    scenario = Scenario(ball=BALL, air=Air(), ground=ground, kick=kick, settings=Settings(t_end=t_end, dt=0.002))
    model = HybridModel(scenario)
    return model, Simulator(model).run()


def _grip_and_normal(model: HybridModel, t: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|F_t| and N (N) that STICK has at times ``t`` (s) in ``states`` (rows of the state vector)."""
    p = model.launch.start()[1]
    stick = model.phases[Phase.STICK]
    k, c = p[model.layout.index("stiffness")], p[model.layout.index("damping")]
    z = np.array([np.asarray(stick.algebraic(ti, xi, p)).reshape(-1) for ti, xi in zip(t, states)])
    return np.hypot(z[:, 0], z[:, 1]), -k * states[:, 1] - c * states[:, 4]


def _event_state(event) -> np.ndarray:
    """The state at an event, before its reset."""
    return np.concatenate([event.position, event.velocity, event.spin])


@pytest.fixture(scope="module")
def run():
    return _run()


def test_every_bounce_grips_and_the_contact_point_does_not_slide_while_it_sticks(run):
    model, trajectory = run
    kinds = [e.kind for e in trajectory.events]
    assert kinds.count("stick") >= 3 and "slip" in kinds
    sticking = np.flatnonzero(trajectory.phase == int(Phase.STICK))
    assert sticking.size > 20
    u = np.array(slip_velocity(trajectory.velocity[sticking].T, trajectory.spin[sticking].T, BALL.diameter))
    # the slip the entry projected to zero stays zero (to the integrator's tolerance)
    assert np.max(np.hypot(u[0], u[2])) < 1e-6


def test_the_grip_force_stays_inside_the_friction_cone_and_is_released_at_its_edge(run):
    model, trajectory = run
    sticking = trajectory.phase == int(Phase.STICK)
    grip, normal = _grip_and_normal(model, trajectory.t[sticking], trajectory.state[sticking])
    assert np.all(grip <= TURF.friction * normal * (1 + 1e-9) + 1e-9)
    releases = trajectory.events_of("slip")
    assert releases
    grip_at, normal_at = _grip_and_normal(model, np.array([e.t for e in releases]),
                                          np.array([_event_state(e) for e in releases]))
    # the guard's |F_t| is regularised by GRIP_FORCE_EPSILON (1e-6 N), and the cone widened by it:
    # sqrt(F^2 + eps^2) - eps = mu N + eps
    regularised = np.sqrt(grip_at**2 + GRIP_FORCE_EPSILON**2) - 2 * GRIP_FORCE_EPSILON
    np.testing.assert_allclose(regularised, TURF.friction * normal_at, rtol=1e-6)
    assert all(e.phase_before == Phase.STICK and e.phase_after == Phase.CONTACT for e in releases)


def test_gripping_never_adds_energy(run):
    model, trajectory = run
    inertia = BALL.inertia_factor * BALL.mass * BALL.radius**2

    def kinetic(velocity: np.ndarray, spin: np.ndarray) -> float:
        return 0.5 * BALL.mass * np.sum(velocity**2) + 0.5 * inertia * np.sum(spin**2)

    for event in trajectory.events_of("stick"):
        after = np.flatnonzero(trajectory.t == event.t)[-1]
        assert event.phase_before == Phase.CONTACT and trajectory.phase[after] == Phase.STICK
        assert kinetic(trajectory.velocity[after], trajectory.spin[after]) <= kinetic(event.velocity, event.spin) + 1e-12
        np.testing.assert_array_equal(trajectory.position[after], event.position)
        assert trajectory.velocity[after, 1] == event.velocity[1]


def test_the_rest_point_no_longer_depends_on_the_friction_regularisation(monkeypatch):
    """Halving the friction's regularisation speed moves the rest point by under 2 micrometres.

    Once the slip has died the grip is exact (STICK), so the regularisation only shapes the
    last centimetres per second of slip before the grip (``grip_speed``). Measured: 0.79 um and
    7e-8 s; before STICK, with the regularised friction through every grip, 8.9 um and 4.3e-6 s.
    """
    _, nominal = _run()
    monkeypatch.setattr(ground_module, "FRICTION_SLIP_EPSILON", 0.5 * ground_module.FRICTION_SLIP_EPSILON)
    _, halved = _run()
    assert nominal.rest is not None and halved.rest is not None
    assert np.linalg.norm(nominal.rest.position - halved.rest.position) < 2e-6
    assert abs(nominal.rest.t - halved.rest.t) < 1e-6


def test_a_vertical_bounce_sticks_and_lifts_off_in_every_engine_without_stalling():
    """A ball dropped straight down needs no grip: the cone guard's root is simple where N falls to zero.

    (With |F_t|^2 - (mu N)^2 the root was double, and the batch kernel's guard-reach steps
    approached it geometrically without end.)
    """
    from soccer_casadi import simulate_batch

    scenario = Scenario(ball=BALL, ground=TURF, kick=Kick(v0=0.0, position=(0.0, 2.0, 0.0)), settings=Settings(t_end=8.0))
    trajectory = Simulator(HybridModel(scenario)).run()
    batch = simulate_batch([0.0], [0.0], [0.0], ball=BALL, ground=TURF, position=[0.0, 2.0, 0.0], t_end=8.0, threads=1)
    counts = dict(zip(batch.event_kinds, batch.event_counts[0]))
    assert trajectory.rest is not None and counts["rest"] == 1
    assert counts["stick"] == len(trajectory.events_of("stick")) >= 5
    assert counts["touchdown"] == len(trajectory.events_of("touchdown"))
    # no grip needed, so no slip: each contact ends in a lift-off (or the settle into ROLL)
    assert counts["slip"] == 0 and trajectory.events_of("slip") == []
    assert batch.rest_t[0] == pytest.approx(trajectory.rest.t, abs=1e-3)


def test_without_friction_the_ball_never_sticks():
    _, trajectory = _run(ground=Ground(name="ice", stiffness=29000.0, damping=32.2, friction=0.0), t_end=3.0)
    assert trajectory.events_of("stick") == []
    assert not np.any(trajectory.phase == int(Phase.STICK))
