"""A scenario's structure: the choices compiled into its model's expressions, apart from its numbers.

A :class:`~soccer_casadi.model.hybrid.HybridModel` takes every number of its
scenario — the ball's, the air's, the ground's, the kick's, the goal's — as an
entry of its parameter vector ``p`` or of the launch map's kick and position
arguments. What it compiles into its expressions is a short list of choices:
the drag, lift and wind laws with their tables, whether K is given, whether
there is a ground, a kick phase (its profile and the velocity v1 before it,
which the launch map holds as a constant) and a goal. Two scenarios with the
same choices have one model up to ``p``: :func:`simulate` keeps one simulator
per structure, and an FMU built from :func:`structure_of` runs every scenario
of that structure from its start values.
"""

from __future__ import annotations

import functools

from soccer_casadi.model.config import load_goal
from soccer_casadi.model.params import Air, Ground, Kick, Scenario
from soccer_casadi.model.physics.goal import Goal

#: The K given to a structure whose scenario gives K (kg/m, per axis; a number, so any value).
_STRUCTURE_K = (0.005, 0.005, 0.005)
#: The name of the ground of a structure with a ground (the ground's numbers are the defaults).
STRUCTURE_GROUND = "structure"


@functools.cache
def _structure_goal() -> Goal:
    """The goal of a structure with a goal: ``models/goals``' default (its numbers are parameters)."""
    return load_goal()


def structure_of(scenario: Scenario) -> Scenario:
    """The scenario with ``scenario``'s compiled choices and the default numbers.

    Kept: the drag, lift and wind laws and their tables, whether K is given,
    whether there is a ground, whether there is a kick phase (and its profile
    and v1), whether there is a goal. The ball, the air's and the ground's
    numbers, the kick, its position, the goal's place and material and the
    settings are the defaults. Equal results mean one model structure (a
    frozen, hashable dataclass: a cache key).

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    Scenario
    """
    air, kick = scenario.air, scenario.kick
    return Scenario(
        air=Air(drag=air.drag, drag_table=air.drag_table, lift=air.lift, lift_table=air.lift_table,
                wind_profile=air.wind_profile, wind_table=air.wind_table,
                K=None if air.K is None else _STRUCTURE_K),
        ground=Ground(name=STRUCTURE_GROUND) if scenario.ground.enabled else Ground(),
        kick=Kick(v0=15.0, theta_deg=10.0, beta_deg=0.0, duration=0.008 if kick.duration > 0 else 0.0,
                  profile=kick.profile, v1=kick.v1),
        goal=None if scenario.goal is None else _structure_goal(),
    )
