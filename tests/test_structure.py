"""simulate() shares one simulator per model structure: the same results as the scenario's own model, bit for bit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from soccer_casadi import Air, Ball, Kick, Scenario, Settings, simulate
from soccer_casadi.errors import SimulationError
from soccer_casadi.model.config import load_goal, load_ground
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.structure import structure_of
from soccer_casadi.simulation.simulator import Simulator, parameter_values, simulator_for

GRASS = load_ground("grass")
KICK = Kick(v0=22.0, theta_deg=20.0, beta_deg=10.0)
ON_GRASS = Scenario(ground=GRASS, kick=KICK, settings=Settings(t_end=20.0))

#: Pairs of scenarios of one structure and one set of step bounds, their numbers all different.
PAIRS = {
    "grass, another kick": (ON_GRASS, ON_GRASS.replace(kick=Kick(v0=17.0, theta_deg=35.0, beta_deg=-25.0,
                                                                 spin=(3.0, -40.0, 10.0), position=(1.0, 0.0, 2.0)))),
    "air, wind and friction": (
        ON_GRASS,
        ON_GRASS.replace(air=Air(wind=(2.0, 0.0, -3.0), temperature_c=30.0, spin_decay=0.04, cd=0.27),
                         ground=replace(GRASS, friction=0.45, rolling_resistance=0.05, damping=22.0)),
    ),
    "kick phase, half sine, moving ball": (
        ON_GRASS.replace(kick=Kick(v0=22.0, theta_deg=20.0, beta_deg=10.0, duration=0.01, profile="half_sine",
                                   v1=(-3.0, 1.0, 2.0), lever_arm=(0.0, -0.03, 0.05))),
        ON_GRASS.replace(kick=Kick(v0=26.0, theta_deg=12.0, beta_deg=-5.0, duration=0.01, profile="half_sine",
                                   v1=(-3.0, 1.0, 2.0), lever_arm=(0.01, 0.0, -0.04), spin=(0.0, 20.0, 0.0))),
    ),
    "drag crisis, log wind, no ground": (
        Scenario(air=Air(drag="crisis", wind_profile="log", wind=(4.0, 0.0, 0.0)), kick=KICK),
        Scenario(air=Air(drag="crisis", wind_profile="log", wind=(-2.0, 0.0, 5.0), wind_roughness=0.1, pressure=95_000.0),
                 kick=Kick(v0=30.0, theta_deg=25.0, beta_deg=3.0, spin=(0.0, 0.0, 50.0))),
    ),
    "K given": (
        Scenario(air=Air(drag="paper", K=(0.006, 0.006, 0.006)), kick=KICK),
        Scenario(air=Air(drag="paper", K=(0.004, 0.007, 0.005)), kick=Kick(v0=18.0, theta_deg=40.0, beta_deg=0.0)),
    ),
    "goal frame": (
        Scenario(ground=GRASS, kick=Kick(v0=25.0, theta_deg=17.938, beta_deg=0.0), goal=load_goal(x=11.0, z=0.0),
                 settings=Settings(t_end=8.0)),
        Scenario(ground=GRASS, kick=Kick(v0=20.0, theta_deg=0.5, beta_deg=0.0), goal=load_goal(x=11.0, z=0.3),
                 settings=Settings(t_end=8.0)),
    ),
}


def _own_model(scenario: Scenario):
    """The scenario simulated on a model and a simulator of its own (not the shared one)."""
    return Simulator(HybridModel(scenario), rtol=scenario.settings.rtol, atol=scenario.settings.atol).run()


def _assert_identical(shared, own) -> None:
    assert [e.kind for e in shared.events] == [e.kind for e in own.events]
    assert [e.t for e in shared.events] == [e.t for e in own.events]
    np.testing.assert_array_equal(shared.t, own.t)
    np.testing.assert_array_equal(shared.state, own.state)
    for name in own.forces:
        np.testing.assert_array_equal(shared.forces[name], own.forces[name])
    assert shared.parameters == own.parameters


@pytest.mark.parametrize("name", PAIRS)
def test_a_scenario_of_a_known_structure_runs_on_the_shared_simulator_bit_for_bit(name):
    first, second = PAIRS[name]
    assert structure_of(first) == structure_of(second)
    simulate(first)
    assert simulator_for(second) is simulator_for(first)
    shared = simulate(second)
    _assert_identical(shared, _own_model(second))
    assert len(shared.events) >= 2
    # the numbers count: the first scenario's own result is another one
    assert shared.events[-1].t != simulate(first).events[-1].t


def test_another_spring_period_or_kick_duration_is_another_simulator():
    stiffer = ON_GRASS.replace(ground=replace(GRASS, stiffness=2 * GRASS.stiffness))
    heavier = ON_GRASS.replace(ball=Ball(mass=0.45))
    longer = ON_GRASS.replace(kick=Kick(v0=22.0, theta_deg=20.0, beta_deg=10.0, duration=0.012))
    shorter = ON_GRASS.replace(kick=Kick(v0=22.0, theta_deg=20.0, beta_deg=10.0, duration=0.01))
    assert simulator_for(stiffer) is not simulator_for(ON_GRASS)
    assert simulator_for(heavier) is not simulator_for(ON_GRASS)
    assert simulator_for(longer) is not simulator_for(shorter)
    for scenario in (stiffer, heavier):
        _assert_identical(simulate(scenario), _own_model(scenario))


@pytest.mark.parametrize(
    "other",
    [
        Scenario(ground=GRASS, kick=KICK, air=Air(drag="crisis")),
        Scenario(ground=GRASS, kick=KICK, air=Air(drag="paper", K=(0.006, 0.006, 0.006))),
        Scenario(ground=GRASS, kick=KICK, air=Air(lift="power")),
        Scenario(ground=GRASS, kick=KICK, air=Air(wind_profile="log")),
        Scenario(kick=KICK),
        Scenario(ground=GRASS, kick=Kick(v0=22.0, theta_deg=20.0, beta_deg=10.0, duration=0.01)),
        Scenario(ground=GRASS, kick=Kick(v0=22.0, theta_deg=20.0, beta_deg=10.0, v1=(1.0, 0.0, 0.0))),
        Scenario(ground=GRASS, kick=KICK, goal=load_goal()),
    ],
    ids=["drag law", "K given", "lift law", "wind profile", "no ground", "kick phase", "v1", "goal"],
)
def test_a_compiled_choice_is_another_structure(other):
    assert structure_of(other) != structure_of(ON_GRASS)
    assert simulator_for(other) is not simulator_for(ON_GRASS)


def test_parameters_of_another_structure_are_refused():
    model = simulator_for(Scenario(kick=KICK)).model
    with pytest.raises(SimulationError, match="not the scenario's"):
        parameter_values(model, ON_GRASS)
