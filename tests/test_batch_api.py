"""simulate_batch: closed forms, determinism across threads, the fixed grid, the disk cache, bad input."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from soccer_casadi.batch import kernel as batch_kernel
from soccer_casadi.batch.kernel import BatchKernel, kernel_source, launch_velocities, simulate_batch
from soccer_casadi.batch.build import cache_key
from soccer_casadi.batch.codegen import lane_source
from soccer_casadi.model.config import load_ground
from soccer_casadi.model.params import STANDARD_GRAVITY, Air, ParameterError, Scenario, Settings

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


@pytest.mark.parametrize("ground_name", ["none", "turf"])
def test_lane_steps_agree_with_the_scalar_code(ground_name):
    # the lane steps are the same SX algorithm emitted as one omp simd loop;
    # only the compiler's operation order (FMA contraction) may differ
    scenario = Scenario(air=Air(lift="none"), ground=load_ground(ground_name), settings=Settings(t_end=20.0))
    rng = np.random.default_rng(2)
    n = 40 if ground_name == "turf" else 400
    x0 = np.zeros((n, 9))
    x0[:, 3:6] = launch_velocities(rng.uniform(8, 30, n), rng.uniform(5, 50, n), rng.uniform(-20, 20, n))
    x0[:, 6:9] = rng.uniform(-30, 30, (n, 3))
    results = []
    for lanes in (True, False):
        kernel = BatchKernel(scenario, lanes=lanes)
        results.append(kernel.run(x0, kernel.parameter_matrix(n)))
    laned, scalar = results
    np.testing.assert_allclose(laned.landing_position, scalar.landing_position, atol=1e-9, rtol=0)
    np.testing.assert_allclose(laned.apex_t, scalar.apex_t, atol=1e-12, rtol=0)
    if ground_name == "turf":
        np.testing.assert_array_equal(laned.event_counts, scalar.event_counts)
        # the rest point integrates a chattering friction; rounding moves it by ~0.1 mm
        np.testing.assert_allclose(laned.rest_position, scalar.rest_position, atol=1e-3, rtol=0)


def test_lane_source_refuses_operations_it_cannot_vectorise():
    x = ca.SX.sym("x")
    assert lane_source(ca.Function("f", [x], [ca.erf(x)]), "f") is None
    assert "omp simd" in lane_source(ca.Function("g", [x], [ca.fmax(x, 0) * ca.sqrt(x)]), "g")


def test_one_kernel_serves_every_t_end():
    five = BatchKernel(Scenario(settings=Settings(t_end=5.0)))
    seven = BatchKernel(Scenario(settings=Settings(t_end=7.0)))
    assert five.model is seven.model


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


def test_outputs_keep_only_the_groups_asked_for():
    rng = np.random.default_rng(3)
    v0, theta, beta = rng.uniform(10, 30, 50), rng.uniform(5, 60, 50), rng.uniform(-20, 20, 50)
    full = simulate_batch(v0, theta, beta)
    landing = simulate_batch(v0, theta, beta, outputs=("landing",))
    np.testing.assert_array_equal(landing.landing_position, full.landing_position)
    np.testing.assert_array_equal(landing.landing_t, full.landing_t)
    assert landing.apex_t is None and landing.event_counts is None and landing.final_state is None
    assert len(landing) == 50 and np.all(landing.status == 0)
    with pytest.raises(ParameterError, match="add \"events\" to outputs"):
        landing.count("touchdown")


def test_unknown_output_is_refused():
    with pytest.raises(ParameterError, match="unknown output 'speed'; choose from: landing, apex"):
        simulate_batch([20.0], 30.0, 0.0, outputs=("landing", "speed"))


def test_blocks_of_kicks_give_the_results_of_one_run(monkeypatch):
    # the kernel runs STREAM_BLOCK kicks per call; blocks of 7 must change nothing
    rng = np.random.default_rng(4)
    n = 30
    v0, theta, beta = rng.uniform(10, 30, n), rng.uniform(5, 60, n), rng.uniform(-20, 20, n)
    spin = rng.uniform(-30, 30, (n, 3))
    whole = simulate_batch(v0, theta, beta, spin, ground=load_ground("turf"), t_end=20.0)
    monkeypatch.setattr(batch_kernel, "STREAM_BLOCK", 7)
    blocks = simulate_batch(v0, theta, beta, spin, ground=load_ground("turf"), t_end=20.0)
    for name in ("landing_t", "apex_position", "rest_position", "event_counts", "touchdowns", "final_state", "status"):
        np.testing.assert_array_equal(getattr(blocks, name), getattr(whole, name))
    theta[17] = 95.0
    with pytest.raises(ParameterError, match=r"kick 17: theta_deg must lie in \[-90, 90\]"):
        simulate_batch(v0, theta, beta)
