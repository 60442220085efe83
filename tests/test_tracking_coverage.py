"""Coverage of the fit's standard errors over many noisy copies of one flight, in 3D and in 2D.

A 95 % interval (2 standard errors) must hold the truth about 95 % of the time for every parameter
the fit calls identifiable. The kicks are those where the linearised covariance failed: a kick
without spin in 3D (the lift C_L(S) of the Asai et al. table is steep only away from S = 0, so a
spin fitted to noise looked well determined: 80 % of the rifle-spin intervals held the truth) and a
sidespin kick in 2D (the kick place: 85 %, its kick time often at an end of its window).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_casadi.analysis.fitting import Observations, TrajectoryFit
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.params import Air, Ground, Scenario
from soccer_casadi.model.physics.kick import velocity_components
from soccer_casadi.optimal.problem import position_at
from soccer_casadi.simulation.simulator import Simulator

NO_GROUND = Scenario(ground=Ground(name="none"))
#: Broadcast-like tracking: 25 Hz, 5 cm of noise.
RATE, NOISE = 25.0, 0.05
COPIES = 24


def _copies(v0, theta, beta, spin, height: bool):
    """The truth and COPIES fits of noisy samples of one flight from the kick at t = 0 to its touchdown."""
    x0 = np.r_[0.0, 0.0, 0.0, velocity_components(v0, math.radians(theta), math.radians(beta)), spin]
    flight = Simulator(HybridModel(NO_GROUND)).run(x0=x0, t_end=4.0, dt=0.001)
    step = 1.0 / RATE
    t = np.arange(0.5 * step, flight.landing.t, step)
    clean = np.array([position_at(flight, ti) for ti in t])
    truth = {"x0": 0.0, "z0": 0.0, "v0": v0, "theta": theta, "beta": beta, "wx": spin[0], "wy": spin[1], "wz": spin[2]}
    truth.update(drag_scale=1.0, t_kick=0.0)
    rng = np.random.default_rng(0)
    results = []
    for _ in range(COPIES):
        position = clean + rng.normal(0.0, NOISE, clean.shape)
        if not height:
            position[:, 1] = np.nan
        windows = {"kick_window": (t[0] - step, t[0]), "landing_window": (t[-1], t[-1] + step)}
        results.append(TrajectoryFit(NO_GROUND, Observations(t, position), noise=NOISE, start="ground", **windows).solve())
    return truth, results


def _coverage(truth, results) -> dict:
    """Per parameter: (intervals of 2 standard errors that hold the truth, identifiable fits)."""
    counts = {}
    for result in results:
        for name in result.names:
            if name not in truth or not result.identifiable[name]:
                continue
            value, error = result.estimate(name)
            miss = value - truth[name]
            if name == "beta":
                miss = (miss + 180.0) % 360.0 - 180.0
            inside, total = counts.get(name, (0, 0))
            counts[name] = (inside + int(abs(miss) < 2.0 * error), total + 1)
    return counts


def _check(counts: dict, expected: set) -> None:
    assert set(counts) == expected, counts
    inside = sum(c[0] for c in counts.values())
    total = sum(c[1] for c in counts.values())
    # Binomial(total, 0.95): mean 0.95 total, sd sqrt(0.0475 total); 3 sd below is the floor.
    assert inside >= 0.95 * total - 3.0 * math.sqrt(0.0475 * total), (inside, total, counts)
    for name, (hits, fits) in counts.items():
        # Per parameter, Binomial(24, 0.95) has P(X <= 19) = 3 %: a whole parameter's intervals too narrow fails.
        assert fits >= 0.8 * COPIES and hits >= fits - 4, (name, hits, fits)


@pytest.mark.parametrize("height", [True, False], ids=["3D", "2D"])
def test_standard_errors_cover_the_truth_as_often_as_they_claim(height):
    if height:
        truth, results = _copies(20.0, 25.0, 10.0, (0.0, 0.0, 0.0), height=True)
        expected = {"x0", "z0", "v0", "theta", "beta", "wx", "wy", "wz", "drag_scale", "t_kick"}
    else:
        truth, results = _copies(15.0, 35.0, -150.0, (0.0, 15.0, 0.0), height=False)
        expected = {"x0", "z0", "v0", "theta", "beta", "wy", "drag_scale"}
    _check(_coverage(truth, results), expected)
    if height:
        # The spin the data barely see: its standard errors come from the profile, and say so.
        assert sum(any("profile of the sum of squares" in note for note in r.notes) for r in results) >= COPIES // 2


def test_a_parameter_at_its_bound_has_no_standard_error_and_is_not_identifiable():
    # C_d = 0.8 is beyond every published ball (0.12-0.50): the drag scale ends on its upper bound,
    # held there by the bound, not by the data (a linearised standard error would be meaningless).
    draggy = NO_GROUND.replace(air=Air(cd=0.8))
    x0 = np.r_[0.0, 0.0, 0.0, velocity_components(25.0, math.radians(20.0), 0.0), 0.0, 0.0, 0.0]
    flight = Simulator(HybridModel(draggy)).run(x0=x0, t_end=1.0, dt=0.02)
    data = flight.position[1:] + np.random.default_rng(3).normal(0.0, 0.02, flight.position[1:].shape)
    result = TrajectoryFit(NO_GROUND, Observations(flight.t[1:], data), fit_spin=False).solve()
    value, error = result.estimate("drag_scale")
    assert value == pytest.approx(2.0, rel=1e-3)
    assert math.isnan(error) and not result.identifiable["drag_scale"]
    assert any("drag_scale at the bound" in note for note in result.notes)
    assert result.as_dict()["estimates"]["drag_scale"]["standard_error"] is None
    assert all(math.isfinite(result.estimate(name)[1]) for name in ("v0", "theta", "beta"))
