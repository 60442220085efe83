"""simulate_batch: closed forms, determinism across threads, the fixed grid, the disk cache, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_casadi.batch import BatchKernel, kernel_source, simulate_batch
from soccer_casadi.batch_build import cache_key
from soccer_casadi.params import STANDARD_GRAVITY, Air, Kick, ParameterError, Scenario

VACUUM = Air(cd=0.0, lift="none", spin_decay=0.0)
#: The kernel resolves event times to 1e-10 s (batch_driver.SC_EVENT_TOL); RK6 is exact on a parabola.
EVENT_TOL = 1e-10


def test_vacuum_parabola_closed_form():
    v0 = np.array([10.0, 20.0, 30.0])
    theta = np.array([15.0, 45.0, 70.0])
    result = simulate_batch(v0, theta, 0.0, air=VACUUM)
    vy = v0 * np.sin(np.radians(theta))
    t_land = 2 * vy / STANDARD_GRAVITY
    np.testing.assert_allclose(result.landing_t, t_land, atol=EVENT_TOL, rtol=0)
    np.testing.assert_allclose(result.landing_position[:, 0], v0 * np.cos(np.radians(theta)) * t_land,
                               atol=30.0 * EVENT_TOL, rtol=0)
    np.testing.assert_allclose(result.apex_position[:, 1], vy**2 / (2 * STANDARD_GRAVITY), atol=1e-12, rtol=0)


def test_per_kick_parameters_override_the_scenario():
    # cd = 0 for the first kick, the paper's 0.25 for the second: only the first is a parabola
    result = simulate_batch([20.0, 20.0], [40.0, 40.0], 0.0, air=Air(lift="none"), parameters={"cd": [0.0, 0.25]})
    t_vacuum = 2 * 20.0 * math.sin(math.radians(40.0)) / STANDARD_GRAVITY
    assert abs(result.landing_t[0] - t_vacuum) < EVENT_TOL
    assert result.landing_position[1, 0] < result.landing_position[0, 0] - 1.0


def test_threads_do_not_change_results():
    rng = np.random.default_rng(0)
    v0, theta, beta = rng.uniform(10, 30, 500), rng.uniform(5, 60, 500), rng.uniform(-20, 20, 500)
    one = simulate_batch(v0, theta, beta, threads=1)
    two = simulate_batch(v0, theta, beta, threads=2)
    np.testing.assert_array_equal(one.landing_position, two.landing_position)
    np.testing.assert_array_equal(one.event_counts, two.event_counts)


def test_samples_on_the_grid_end_at_the_stop():
    result = simulate_batch([20.0], [30.0], [0.0], air=VACUUM, dt=0.1, t_end=5.0)
    assert result.samples.shape == (1, 51, 9)
    t = result.sample_t
    flying = t < result.landing_t[0]
    vy0 = 20.0 * math.sin(math.radians(30.0))
    np.testing.assert_allclose(result.samples[0, flying, 1], vy0 * t[flying] - 0.5 * STANDARD_GRAVITY * t[flying] ** 2,
                               atol=1e-12)
    assert np.all(np.isnan(result.samples[0, ~flying])) and np.all(result.sample_phase[0, ~flying] == -1)


def test_cache_key_follows_the_model_structure():
    quadratic = kernel_source(Scenario(air=Air(lift="none")), "rk6")
    assert cache_key(quadratic) == cache_key(kernel_source(Scenario(air=Air(lift="none", cd=0.3)), "rk6"))
    assert cache_key(quadratic) != cache_key(kernel_source(Scenario(air=Air(lift="none", drag="paper")), "rk6"))
    assert cache_key(quadratic) != cache_key(kernel_source(Scenario(air=Air(lift="none")), "rk4"))


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: simulate_batch([20.0, -1.0], 30.0, 0.0), "v0 must be >= 0"),
        (lambda: simulate_batch([20.0], 95.0, 0.0), r"theta_deg must lie in \[-90, 90\]"),
        (lambda: simulate_batch([20.0, 21.0], [30.0, 31.0, 32.0], 0.0), "one number or 2 numbers"),
        (lambda: simulate_batch([20.0], 30.0, 0.0, spin=[1.0, 2.0]), "spin must be 3 numbers"),
        (lambda: simulate_batch([20.0], 30.0, 0.0, parameters={"colour": [1.0]}), "unknown parameter 'colour'"),
        (lambda: simulate_batch([20.0], 30.0, 0.0, kick=Kick(duration=0.01)), "duration = 0"),
        (lambda: simulate_batch([20.0], 30.0, 0.0, dt=0.0), "dt must be > 0"),
    ],
)
def test_bad_input_says_what_to_change(call, message):
    with pytest.raises(ParameterError, match=message):
        call()


def test_kernel_rejects_wrong_shapes():
    kernel = BatchKernel(Scenario(air=Air(lift="none")))
    with pytest.raises(ParameterError, match="initial states"):
        kernel.run(np.zeros((3, 8)), kernel.parameter_matrix(3))
