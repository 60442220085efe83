"""Sub-model 3: the ground, as a mass-spring-dashpot contact (Eq. 2.15) and rolling.

CONTACT phase (bounce, and skid)
    The ball's centre is below its resting height (y < 0, deflection -y). The
    normal force is N = -k y - c dy/dt along +y. It only pushes: the phase ends
    (lift-off) when N would turn negative, or when y returns to 0. Coulomb
    friction acts at the contact point r_c = (0, -r, 0) against its slip
    velocity u = v_t + w x r_c: F_t = -mu N u / sqrt(u.u + eps^2) (regularised
    with eps = 1 cm/s so the force stays smooth; for |u| >> eps it is mu N), with
    the torque r_c x F_t, so friction slows the skid and changes the spin.
    The contact patch (radius a = sqrt(2 r delta) for the deflection delta = -y)
    also resists spin about the vertical: the twisting moment of full Coulomb
    slip over a Hertzian pressure distribution, M = (3 pi / 16) mu N a
    (Johnson 1985, Contact Mechanics, Sec. 7.4; Lubkin 1951), regularised in
    w_y with 1 rad/s and scaled by ``pivot_friction`` (1 = that moment, 0 = off).
    A ball whose bouncing has died out but that still slips stays in CONTACT,
    resting on the spring and skidding, until its slip falls below
    ``grip_speed``; then it rolls.
STICK phase (bounce, contact point held)
    The ball on the spring as in CONTACT, but its contact point does not slide:
    the tangential grip force (F_x, F_z) is an algebraic unknown fixed by "the
    contact point does not accelerate along the ground" (a + dw/dt x r_c = 0 in
    x and z), as in ROLL; the normal force is the spring-dashpot's. It replaces
    the regularised friction once the slip has died (where that friction is a
    stiff linear damper, mu N / eps), and holds while the grip force stays
    inside the friction cone, |F_t| <= mu N (the ``slip`` guard of
    :mod:`soccer_casadi.model.hybrid`).
ROLL phase
    A genuine DAE. The ball keeps y = 0 and rolls without slipping. The normal
    force N and the tangential grip force (F_x, F_z) are algebraic unknowns fixed
    by the constraints d2y/dt2 = 0 and "the contact point does not slide"
    (a + dw/dt x r_c = 0). Rolling resistance -mu_r N v/|v| opposes the motion.
    The pivot moment acts as in CONTACT, with the static deflection N/k.
"""

from __future__ import annotations

import math

import casadi as ca

from soccer_casadi.model.components import Context, Contribution, ParameterSpec, Phase
from soccer_casadi.model.params import Ball, Ground, spec_of

#: Regularisation of the ground speed (m/s) in the rolling-resistance direction.
ROLL_SPEED_EPSILON = 1e-9
#: Regularisation of the slip speed (m/s) in the Coulomb friction direction.
FRICTION_SLIP_EPSILON = 1e-2
#: Regularisation of the spin about the vertical (rad/s) in the pivot-friction moment.
PIVOT_SPIN_EPSILON = 1.0
#: Regularisation of the contact patch radius (m), keeping its derivative finite at zero deflection.
PATCH_RADIUS_EPSILON = 1e-4
#: Twisting moment of full slip over a Hertzian contact: M = HERTZ_PIVOT_FACTOR mu N a.
HERTZ_PIVOT_FACTOR = 3.0 * math.pi / 16.0


def contact_normal_force(ctx: Context) -> ca.SX:
    """Spring-dashpot normal force N = -k y - c dy/dt (N), positive pushing up."""
    return -ctx.param("stiffness") * ctx.position[1] - ctx.param("damping") * ctx.velocity[1]


def contact_point(ctx: Context) -> ca.SX:
    """Vector from the ball's centre to the contact point (m)."""
    return ca.vertcat(0, -0.5 * ctx.param("diameter"), 0)


def slip_velocity(velocity, spin, diameter):
    """Velocity of the ball's contact point over the ground, u = v_t + w x r_c (m/s).

    Works on casadi symbols and on numpy arrays alike; y of the result is 0.

    Parameters
    ----------
    velocity, spin : 3-vectors
        Ball velocity (m/s) and angular velocity (rad/s).
    diameter : float or casadi.SX
        Ball diameter (m).
    """
    r = 0.5 * diameter
    return (velocity[0] + r * spin[2], 0 * velocity[1], velocity[2] - r * spin[0])


def pivot_torque(ctx: Context, normal: ca.SX, deflection: ca.SX) -> ca.SX:
    """Moment (N m) of the contact patch against spin about the vertical, 3x1 along y.

    Parameters
    ----------
    ctx : Context
    normal : casadi.SX
        Normal force N (N).
    deflection : casadi.SX
        Ball deflection at the contact delta (m); the patch radius is sqrt(2 r delta).
    """
    patch_radius = ca.sqrt(ctx.param("diameter") * ca.fmax(deflection, 0) + PATCH_RADIUS_EPSILON**2)
    spin_y = ctx.spin[1]
    direction = spin_y / ca.sqrt(spin_y**2 + PIVOT_SPIN_EPSILON**2)
    moment = ctx.param("pivot_friction") * HERTZ_PIVOT_FACTOR * ctx.param("friction") * normal * patch_radius
    return ca.vertcat(0, -moment * direction, 0)


class GroundContact:
    """Spring-dashpot bounce and rolling with rolling resistance on a flat pitch."""

    name = "contact"
    phases = frozenset({Phase.CONTACT, Phase.STICK, Phase.ROLL})

    def __init__(self, ground: Ground, ball: Ball) -> None:
        self._ground = ground
        self._ball = ball

    def parameters(self) -> list[ParameterSpec]:
        names = ("stiffness", "damping", "rolling_resistance", "settle_speed", "stop_speed", "friction",
                 "grip_speed", "pivot_friction")
        return [spec_of(self._ground, name) for name in names]

    def contribute(self, ctx: Context) -> Contribution:
        if ctx.phase == Phase.CONTACT:
            normal = contact_normal_force(ctx)
            slip = ca.vertcat(*slip_velocity(ctx.velocity, ctx.spin, ctx.param("diameter")))
            friction = -ctx.param("friction") * normal * slip / ca.sqrt(ca.dot(slip, slip) + FRICTION_SLIP_EPSILON**2)
            force = friction + ca.vertcat(0, normal, 0)
            torque = ca.cross(contact_point(ctx), friction) + pivot_torque(ctx, normal, -ctx.position[1])
            return Contribution(force=force, torque=torque)
        if ctx.phase == Phase.STICK:
            normal = contact_normal_force(ctx)
            grip = ca.SX.sym("grip_force", 2)
            grip_force = ca.vertcat(grip[0], 0, grip[1])
            force = grip_force + ca.vertcat(0, normal, 0)
            torque = ca.cross(contact_point(ctx), grip_force) + pivot_torque(ctx, normal, -ctx.position[1])
            return Contribution(force=force, torque=torque, algebraic=grip)
        normal = ca.SX.sym("normal_force")
        grip = ca.SX.sym("grip_force", 2)
        ground_velocity = ca.vertcat(ctx.velocity[0], 0, ctx.velocity[2])
        direction = ground_velocity / ca.sqrt(ca.dot(ground_velocity, ground_velocity) + ROLL_SPEED_EPSILON**2)
        rolling = -ctx.param("rolling_resistance") * normal * direction
        grip_force = ca.vertcat(grip[0], 0, grip[1])
        force = grip_force + rolling + ca.vertcat(0, normal, 0)
        torque = ca.cross(contact_point(ctx), grip_force) + pivot_torque(ctx, normal, normal / ctx.param("stiffness"))
        return Contribution(force=force, torque=torque, algebraic=ca.vertcat(normal, grip))

    def constraints(self, ctx: Context, acceleration: ca.SX, spin_rate: ca.SX) -> ca.SX:
        if ctx.phase not in (Phase.ROLL, Phase.STICK):
            return ca.SX(0, 1)
        slip_acceleration = acceleration + ca.cross(spin_rate, contact_point(ctx))
        no_slip = ca.vertcat(slip_acceleration[0], slip_acceleration[2])
        return ca.vertcat(acceleration[1], no_slip) if ctx.phase == Phase.ROLL else no_slip

