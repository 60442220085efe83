"""Properties that hold for every kick (hypothesis explores the kick space)."""

import numpy as np
from hypothesis import given, settings, strategies as st

from soccer_casadi import Air, Kick, Phase, Scenario, Settings, simulate
from soccer_casadi.model.config import load_ground

speeds = st.floats(min_value=2.0, max_value=35.0)
elevations = st.floats(min_value=5.0, max_value=70.0)
orientations = st.floats(min_value=-60.0, max_value=60.0)
grounds = st.sampled_from(["rigid", "turf", "grass"])
drags = st.sampled_from(["paper", "quadratic"])


def mechanical_energy(trajectory, scenario) -> np.ndarray:
    """Kinetic + rotational + potential + contact-spring energy (J) at every sample."""
    m = scenario.ball.mass
    inertia = scenario.ball.inertia_factor * m * scenario.ball.radius**2
    v2 = np.sum(trajectory.velocity**2, axis=1)
    w2 = np.sum(trajectory.spin**2, axis=1)
    y = trajectory.position[:, 1]
    on_spring = np.isin(trajectory.phase, [Phase.CONTACT, Phase.STICK])
    spring = np.where(on_spring, 0.5 * scenario.ground.stiffness * np.minimum(y, 0.0) ** 2, 0.0)
    return 0.5 * m * v2 + 0.5 * inertia * w2 + m * scenario.air.gravity * y + spring


@settings(max_examples=12, deadline=None)
@given(speeds, elevations, orientations, grounds, drags)
def test_energy_never_rises_without_wind_or_kick(v0, theta, beta, ground, drag):
    scenario = Scenario(
        air=Air(drag=drag),
        ground=load_ground(ground),
        kick=Kick(v0=v0, theta_deg=theta, beta_deg=beta),
        settings=Settings(t_end=20.0, dt=0.02),
    )
    trajectory = simulate(scenario)
    energy = mechanical_energy(trajectory, scenario)
    scale = energy[0] + scenario.ball.mass * scenario.air.gravity * 1.0
    assert np.all(np.diff(energy) <= 1e-8 * scale)
    assert energy[-1] < energy[0]


@settings(max_examples=8, deadline=None)
@given(speeds, elevations, st.floats(min_value=1.0, max_value=60.0), drags)
def test_mirrored_orientation_mirrors_z(v0, theta, beta, drag):
    def run(b):
        return simulate(
            Scenario(air=Air(drag=drag), ground=load_ground("turf"), kick=Kick(v0=v0, theta_deg=theta, beta_deg=b), settings=Settings(t_end=20.0))
        )

    left, right = run(beta), run(-beta)
    assert [e.kind for e in left.events] == [e.kind for e in right.events]
    # Mirrored runs differ only by rounding inside the integrator (tolerance 1e-10); an event
    # time inherits that error divided by its guard's rate, which is small for the grip
    # (slip speed) event, hence 1e-7 s.
    np.testing.assert_allclose([e.t for e in left.events], [e.t for e in right.events], rtol=0, atol=1e-7)
    # The two paths coincide to 1e-7 m across the path: each event's mirrored position lies within
    # 1e-7 m of the line through its twin along the twin's velocity. Along the path the two events
    # may sit apart by what the event-time tolerance above allows (a grip event, whose guard rate is
    # small, found 4e-8 s apart is 5e-7 m apart at the 13.5 m/s the ball still sinks into the turf;
    # v0 23 m/s, 70 deg, 2 deg); a well-conditioned event (a touchdown) sits where its twin does, even
    # when rounding at the bounces before has shifted one path in time (1.05e-8 s, 10 m/s: v0 27 m/s,
    # 55.5 deg, 2.5 deg, where carrying one event along the path by the time difference put it 1.08e-7 m off).
    mirror = np.array([1.0, 1.0, -1.0])
    for a, b in zip(left.events, right.events):
        gap = a.position * mirror - b.position
        speed = float(np.linalg.norm(b.velocity))
        along = float(gap @ b.velocity) / speed if speed > 0 else 0.0
        across = gap - (along / speed) * b.velocity if speed > 0 else gap
        assert np.linalg.norm(across) <= 1e-7, (a.kind, a.t, gap)
        assert abs(along) <= 1e-7 + speed * 1e-7, (a.kind, a.t, gap)


@settings(max_examples=8, deadline=None)
@given(st.floats(min_value=8.0, max_value=35.0), elevations, orientations, drags, st.floats(min_value=0.002, max_value=0.02))
def test_doubling_K_shortens_the_range(v0, theta, beta, drag, K):
    def landing_range(k):
        trajectory = simulate(Scenario(air=Air(drag=drag, K=(k, k, k)), kick=Kick(v0=v0, theta_deg=theta, beta_deg=beta)))
        return trajectory.horizontal_distance(trajectory.landing)

    assert landing_range(2 * K) < landing_range(K)


def test_a_stick_is_found_where_it_is_whatever_the_horizon_and_the_mirror():
    """The first stick of a kick to the left and to the right at the same time as in a run that ends just
    after it (the root search once integrated back from the far, sticking end of its bracket, where the
    friction had drawn the slip to its floor, and put this stick 1.8e-6 and 3.3e-6 s late)."""
    def stick(beta, t_end):
        kick = Kick(v0=27.75, theta_deg=68.0, beta_deg=beta)
        run = simulate(Scenario(air=Air(drag="quadratic"), ground=load_ground("turf"), kick=kick, settings=Settings(t_end=t_end)))
        return next(e.t for e in run.events if e.kind == "stick")

    just_after = stick(1.0, 4.30146)
    for beta in (1.0, -1.0):
        assert abs(stick(beta, 5.0) - just_after) <= 1e-9
