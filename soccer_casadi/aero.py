"""Gravity and air resistance (sub-model 2 of the seed paper).

Two drag laws, selectable everywhere:

``quadratic`` (default)
    F = -K |v_rel| v_rel with v_rel = v - w (w the wind), the physical law.
``paper``
    F_i = -K_i v_i |v_i| per axis (Eqs. 2.7-2.9), with K_x, K_y, K_z allowed to
    differ; Table 1 of the paper was made with it.

K = rho C_d pi d^2 / 8 (Eq. 2.6) unless given directly.
"""

from __future__ import annotations

import math

import casadi as ca

from .components import Context, Contribution, ParameterSpec, Phase, zero3
from .params import Air, Ball

#: Regularisation of |v| (m/s) so that d|v|/dv stays finite at v = 0.
SPEED_EPSILON = 1e-9

AIRBORNE_AND_GROUNDED = frozenset({Phase.FLIGHT, Phase.CONTACT, Phase.ROLL})


def smooth_norm(v: ca.SX) -> ca.SX:
    """|v| regularised as sqrt(v.v + eps^2) (same unit as v)."""
    return ca.sqrt(ca.dot(v, v) + SPEED_EPSILON**2)


class Gravity:
    """Weight -m g along y."""

    name = "gravity"
    phases = AIRBORNE_AND_GROUNDED

    def __init__(self, air: Air, ball: Ball) -> None:
        self._air = air
        self._ball = ball

    def parameters(self) -> list[ParameterSpec]:
        return [ParameterSpec("gravity", self._air.gravity, "m/s2", "gravitational acceleration g")]

    def contribute(self, ctx: Context) -> Contribution:
        weight = ctx.param("mass") * ctx.param("gravity")
        return Contribution(force=ca.vertcat(0, -weight, 0))

    def constraints(self, ctx: Context, acceleration: ca.SX, spin_rate: ca.SX) -> ca.SX:
        return ca.SX(0, 1)


class AirDrag:
    """Aerodynamic drag, ``paper`` (per axis) or ``quadratic`` law, relative to the wind."""

    name = "drag"
    phases = AIRBORNE_AND_GROUNDED

    def __init__(self, air: Air, ball: Ball) -> None:
        self._air = air
        self._ball = ball

    def parameters(self) -> list[ParameterSpec]:
        specs = [
            ParameterSpec("wind_x", 0.0, "m/s", "wind velocity, x component"),
            ParameterSpec("wind_y", 0.0, "m/s", "wind velocity, y component"),
            ParameterSpec("wind_z", 0.0, "m/s", "wind velocity, z component"),
        ]
        if self._air.K is None:
            specs += [
                ParameterSpec("density", self._air.density, "kg/m3", "air density rho"),
                ParameterSpec("cd", self._air.cd, "1", "drag coefficient C_d"),
            ]
        else:
            kx, ky, kz = self._air.K
            specs += [
                ParameterSpec("K_x", kx, "kg/m", "air resistance coefficient along x"),
                ParameterSpec("K_y", ky, "kg/m", "air resistance coefficient along y"),
                ParameterSpec("K_z", kz, "kg/m", "air resistance coefficient along z"),
            ]
        return specs

    def coefficients(self, ctx: Context) -> ca.SX:
        """(K_x, K_y, K_z) in kg/m as symbols: given, or Eq. 2.6."""
        if self._air.K is None:
            k = ctx.param("density") * ctx.param("cd") * math.pi * ctx.param("diameter") ** 2 / 8
            return ca.vertcat(k, k, k)
        return ca.vertcat(ctx.param("K_x"), ctx.param("K_y"), ctx.param("K_z"))

    def contribute(self, ctx: Context) -> Contribution:
        wind = ca.vertcat(ctx.param("wind_x"), ctx.param("wind_y"), ctx.param("wind_z"))
        v_rel = ctx.velocity - wind
        K = self.coefficients(ctx)
        if self._air.drag == "paper":
            force = -K * v_rel * ca.fabs(v_rel)
        else:
            force = -K * smooth_norm(v_rel) * v_rel
        return Contribution(force=force, torque=zero3())

    def constraints(self, ctx: Context, acceleration: ca.SX, spin_rate: ca.SX) -> ca.SX:
        return ca.SX(0, 1)
