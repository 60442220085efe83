"""The goal: posts and crossbar the ball rebounds from, the goal line it crosses, the net that catches it.

One component, :class:`GoalFrame`, that exerts no force between events and
adds guards to FLIGHT, CONTACT and ROLL (``Component.guards``); every engine
(``simulate``, sensitivities, the batch kernel, both FMUs) sees them through
the phases' guards.

Geometry
--------
From :mod:`soccer_casadi.model.pitch` (Laws of the Game, Law 1), in the model's
coordinates (x along the pitch, y up, z across, the origin at the ball's centre
at the kick, the ground at y = -r for a ball of radius r). The goal line lies on
the plane x = X (``goal_x``), the goal is centred on z = Z (``goal_z``) and its
mouth faces -x. The posts and the crossbar are cylinders of radius
a = FRAME_WIDTH / 2 whose axes lie in the plane x = X: the posts at
z = Z +- (GOAL_WIDTH / 2 + a), from the ground to the top of the bar; the bar at
y = -r + GOAL_HEIGHT + a, between the post axes. The goal line is as wide as the
posts, x in [X - a, X + a].

Events
------
=========  ====================================================  ===========================
event      guard g (fires on + -> -)                              reset
=========  ====================================================  ===========================
post       |c - q| - (r + a), q the point of the posts' axis      impact (below)
           segments nearest to the ball's centre c
crossbar   the same for the bar's axis segment                    impact
goal       max(X + a + r - x, x - X - a - 2r, |z - Z| - W/2,      none (passive, Law 10)
           y - (-r + H), -vx tau)
net        max(X + D - r - x, x - X - D, |z - Z| - W/2,           vx -> -e_net vx, w -> 0
           y - (-r + H), -vx tau)
=========  ====================================================  ===========================

The goal guard is negative in a slab one ball radius deep just behind the goal
line (the whole ball over the line), between the posts' inner edges and under
the bar's lower edge, for a ball moving into the goal: it fires once, when the
ball's trailing edge crosses the line's far edge (Law 10: "the whole of the
ball passes over the goal line, between the goalposts and under the crossbar").
The net guard is negative in the slab of centres one radius in front of the
net's back plane at depth D (``net_depth``) behind the goal line, for a ball
moving into it: the net takes the ball's normal momentum and returns only
e_net of its speed, and the mesh wrapped round the ball stops its spin (a soft
catch, assumed); the ball then falls. Without the spin, ground friction cannot
drive the ball back into the net, so it is caught once, not in an endless
series of ever smaller impacts. ``tau`` = 1 s only makes the direction term a
length. The roof and side nets are not modelled: a ball dropping steeply (more
than about 60 degrees) from over the bar into either slab would count there,
and a ball leaving the goal box sideways flies on. The slabs are thin on
purpose: a guard that stayed negative over the whole goal would fire again at
every bounce inside it (an engine fires a guard that is below zero and falling
when a phase begins); an engine that steps over a slab without evaluating the
guard inside it would miss the event (the batch kernel locates these kinked
guards on its Runge-Kutta step, not on a step's quintic, and lets them limit
its reach, so its default steps see them: tests/test_goal_frame.py).

Impact with the frame
---------------------
Rigid-body impact of a sphere (mass m, moment of inertia f m r^2,
f = ``inertia_factor``) on a fixed cylinder, with a normal coefficient of
restitution e and Coulomb friction mu at the contact point, the elementary
bounce model of Brody and Garwin that Cross (2002) measures against. With n
the unit normal from the axis to the ball's centre, v_n = v . n < 0 (only an
approaching ball is reset), the normal impulse per unit mass is
J_n = -(1 + e) v_n. The contact point r_c = -r n slips with
u = v - v_n n + w x r_c; the tangential impulse per unit mass is
J_t = -u min(mu J_n / |u|, f / (1 + f)): sliding friction, or, if that would
reverse the slip, the impulse that makes the contact point grip. Then
v+ = v + J_n n + J_t and w+ = w + r_c x J_t / (f r^2). Kinetic energy never
rises for 0 <= e <= 1 (the normal part loses (1 - e^2) of its share, the
tangential impulse only reduces the slip). An impact in FLIGHT or CONTACT keeps
the phase; one in ROLL (a rolling ball hitting a post or the net) goes to
CONTACT, where the ball skids until it grips again.

Constants and sources
---------------------
``restitution``, ``friction``, ``net_depth`` and ``net_restitution`` come from
``models/goals/laws_of_the_game.toml``, which gives their sources:
e = 0.77 is the low end of the FIFA Quality Pro rebound band (1.20-1.65 m from a
2 m drop on a steel plate, e = sqrt(h / 2 m)), taken because shots hit
faster than that test; mu = 0.4 (assumed, within the 0.37-0.62 measured for
match balls on leather, Proceedings 49(1), 92, 2020); D = 2.0 m and
e_net = 0.02 (assumed).

References
----------
R. Cross, "Grip-slip behavior of a bouncing ball", Am. J. Phys. 70, 1093 (2002),
doi:10.1119/1.1507792.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from soccer_casadi.errors import ParameterError
from soccer_casadi.model.components import (
    FINITE, NONNEGATIVE, Bound, Context, Contribution, GuardSpec, ParameterSpec, Phase, zero3,
)
from soccer_casadi.model.pitch import FRAME_WIDTH, GOAL_HEIGHT, GOAL_WIDTH, PENALTY_MARK

#: The phases in which the frame, the goal line and the net act.
GOAL_PHASES = frozenset({Phase.FLIGHT, Phase.CONTACT, Phase.STICK, Phase.ROLL})
#: Time scale (s) that turns the direction condition vx > 0 into a length in the goal and net guards.
DIRECTION_TIME = 1.0
#: Regularisation of the slip speed (m/s) in the impact's friction direction (only avoids 0/0).
IMPACT_SLIP_EPSILON = 1e-9
#: The goal's model parameters, declared once: field of :class:`Goal` -> (parameter, unit, meaning, range).
#: The same declaration checks a Goal and gives the model its ParameterSpecs (so the FMU checks them too).
GOAL_PARAMETERS = {
    "x": ("goal_x", "m", "the goal line is the plane x = goal_x", FINITE),
    "z": ("goal_z", "m", "across-pitch position of the goal's centre", FINITE),
    "restitution": ("goal_restitution", "1", "normal coefficient of restitution, ball on the frame", Bound(0.0, 1.0)),
    "friction": ("goal_friction", "1", "Coulomb friction coefficient, ball on the frame", NONNEGATIVE),
    "net_depth": ("net_depth", "m", "distance of the net behind the goal line", Bound(FRAME_WIDTH, low_open=True)),
    "net_restitution": ("net_restitution", "1", "coefficient of restitution of the net", Bound(0.0, 1.0)),
}


@dataclass(frozen=True, kw_only=True)
class Goal:
    """Where the goal stands and what its frame and net are made of.

    Attributes
    ----------
    x : float
        The goal line is the plane x = ``x`` (m); default the penalty mark's
        distance, 11 m (Law 14).
    z : float
        Across-pitch position of the goal's centre (m).
    restitution : float
        Normal coefficient of restitution of the ball on a post or the bar (-), 0 to 1.
    friction : float
        Coulomb friction coefficient of the ball on the frame (-), >= 0.
    net_depth : float
        Distance of the net behind the goal line (m), > FRAME_WIDTH.
    net_restitution : float
        Coefficient of restitution of the net (-), 0 to 1.
    name : str
        The goal file's name.
    source : str
        Where the numbers come from.
    """

    x: float = PENALTY_MARK
    z: float = 0.0
    restitution: float
    friction: float
    net_depth: float
    net_restitution: float
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        for key, (_, _, _, bound) in GOAL_PARAMETERS.items():
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not bound.contains(float(value)):
                raise ParameterError(f"goal.{key} must {bound.describe()}, got {value!r}")


def nearest_on_segment(point: ca.SX, start: ca.SX, end: ca.SX) -> ca.SX:
    """The point of the segment start-end nearest to ``point`` (all 3x1, m)."""
    axis = end - start
    s = ca.fmin(ca.fmax(ca.dot(point - start, axis) / ca.dot(axis, axis), 0.0), 1.0)
    return start + s * axis


def impact_reset(ctx: Context, axis_point: ca.SX, restitution: ca.SX, friction: ca.SX) -> ca.SX:
    """State (9x1) after the ball hits a fixed cylinder whose axis point nearest its centre is ``axis_point``.

    Normal restitution and Coulomb friction at the contact point, with the
    grip limit set by the moment of inertia ``inertia_factor m r^2`` (module
    docstring); a ball that is not approaching keeps its state.
    """
    r = 0.5 * ctx.param("diameter")
    f = ctx.param("inertia_factor")
    v, w = ctx.velocity, ctx.spin
    offset = ctx.position - axis_point
    n = offset / ca.sqrt(ca.dot(offset, offset))
    v_n = ca.dot(v, n)
    j_n = -(1.0 + restitution) * ca.fmin(v_n, 0.0)
    contact = -r * n
    slip = v - v_n * n + ca.cross(w, contact)
    slip_speed = ca.sqrt(ca.dot(slip, slip) + IMPACT_SLIP_EPSILON**2)
    j_t = -slip * ca.fmin(friction * j_n / slip_speed, f / (1.0 + f))
    return ca.vertcat(ctx.position, v + j_n * n + j_t, w + ca.cross(contact, j_t) / (f * r**2))


class GoalFrame:
    """Posts, crossbar, goal line and net of one goal (a component with guards only).

    Parameters
    ----------
    goal : Goal
    """

    name = "goal"
    phases = GOAL_PHASES

    def __init__(self, goal: Goal) -> None:
        self.goal = goal

    def parameters(self) -> list[ParameterSpec]:
        """Position of the goal, restitution and friction of its frame, depth and restitution of its net."""
        return [
            ParameterSpec(name, float(getattr(self.goal, key)), unit, description, bound)
            for key, (name, unit, description, bound) in GOAL_PARAMETERS.items()
        ]

    def contribute(self, ctx: Context) -> Contribution:
        """No force between events: the frame and the net act by impulses (resets)."""
        return Contribution(force=zero3())

    def constraints(self, ctx: Context, acceleration: ca.SX, spin_rate: ca.SX) -> ca.SX:
        """No algebraic equations."""
        return ca.SX(0, 1)

    def guards(self, ctx: Context) -> list[GuardSpec]:
        """The ``post``, ``crossbar``, ``goal`` (passive) and ``net`` guards in ``ctx.phase``."""
        p = ctx.param
        r = 0.5 * p("diameter")
        a = 0.5 * FRAME_WIDTH
        x_line, z_centre = p("goal_x"), p("goal_z")
        ground = -r
        bar_top = ground + GOAL_HEIGHT + FRAME_WIDTH
        half = 0.5 * GOAL_WIDTH
        after = Phase.CONTACT if ctx.phase in (Phase.ROLL, Phase.STICK) else None  # an impact makes the contact point slip
        position, velocity = ctx.position, ctx.velocity
        restitution, friction = p("goal_restitution"), p("goal_friction")

        def distance(q: ca.SX) -> ca.SX:
            offset = position - q
            return ca.sqrt(ca.dot(offset, offset))

        def impact(name: str, q: ca.SX) -> GuardSpec:
            return GuardSpec(name, distance(q) - (r + a), impact_reset(ctx, q, restitution, friction), after)

        # one guard for both posts (7.32 m apart, the ball never touches both): the nearer one
        left, right = (
            nearest_on_segment(position, ca.vertcat(x_line, ground, z_centre + sign * (half + a)),
                               ca.vertcat(x_line, bar_top, z_centre + sign * (half + a)))
            for sign in (-1.0, 1.0)
        )
        bar_y = ground + GOAL_HEIGHT + a
        bar = nearest_on_segment(position, ca.vertcat(x_line, bar_y, z_centre - half - a),
                                 ca.vertcat(x_line, bar_y, z_centre + half + a))
        guards = [
            impact("post", ca.if_else(distance(left) < distance(right), left, right)),
            impact("crossbar", bar),
        ]
        x, y, z, vx = position[0], position[1], position[2], velocity[0]
        in_mouth = ca.fmax(ca.fabs(z - z_centre) - half, y - (ground + GOAL_HEIGHT))
        inwards = -vx * DIRECTION_TIME
        over_line = x_line + a + r
        goal = ca.fmax(ca.fmax(over_line - x, x - (over_line + r)), ca.fmax(in_mouth, inwards))
        guards.append(GuardSpec("goal", goal, switching=False))
        net = x_line + p("net_depth")
        caught = ca.fmax(ca.fmax(net - r - x, x - net), ca.fmax(in_mouth, inwards))
        stopped = ca.vertcat(position, -p("net_restitution") * vx, velocity[1], velocity[2], zero3())
        guards.append(GuardSpec("net", caught, stopped, after))
        return guards
