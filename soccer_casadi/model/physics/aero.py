"""Gravity, air resistance, Magnus lift and spin decay (sub-model 2 of the seed paper, extended).

Drag laws, selectable everywhere (``Air.drag``), all relative to the wind
(v_rel = v - w, see :mod:`soccer_casadi.model.physics.wind`):

``quadratic`` (default)
    F = -K |v_rel| v_rel, the physical law.
``paper``
    F_i = -K_i v_i |v_i| per axis (Eqs. 2.7-2.9), with K_x, K_y, K_z allowed to
    differ; Table 1 of the paper was made with it.
``crisis``
    F = -1/2 rho A C_d |v_rel| v_rel with the drag crisis of Goff & Carre (2010,
    Eur. J. Phys. 31, 775), fitted to the wind-tunnel data of Asai et al. (2007):
    C_d,ns = 0.155 + 0.346 / (1 + exp((v_e - 12.19) / 1.309)) without spin and
    C_d,s = 0.4127 S^0.3056 with spin (their fit for S > 0.05, v > 12.19 m/s).
    The two are joined smoothly: C_d = C_d,ns + sigma_v softplus(C_d,s - C_d,ns),
    where sigma_v = 1 / (1 + exp(-(v_e - 12.19) / 1.309)) limits the spinning
    form to the supercritical regime it was fitted in and the softplus (width
    0.002) makes C_d the larger of the two there. v_e is the speed at the
    same Reynolds number in the fit's air and ball: v_e = |v_rel| (rho d / mu) /
    (rho_ref d_ref / mu_ref) with rho_ref = 1.225 kg/m3, mu_ref = 1.789e-5 Pa s
    (sea-level ISA, assumed: the paper does not state its air) and d_ref = 0.22 m
    (a size-5 ball); so the crisis moves to higher speed in thin air.
``table``
    F = -1/2 rho A C_d(Re) |v_rel| v_rel, C_d(Re) from a CSV table
    (``models/tables``) as a monotone cubic; Re = rho |v_rel| d / mu.

K = rho C_d pi d^2 / 8 (Eq. 2.6) unless given directly.

Magnus lift (``Air.lift``): F_L = 1/2 rho A C_L(S) |v_rel|^2 along (w x v_rel) /
|w x v_rel|, S = r |w_perp| / |v_rel|, where w_perp is the part of the spin
perpendicular to v_rel (the part along v_rel, a rifle spin, bends nothing). Since
|w x v_rel| = |w_perp| |v_rel| this is exactly

    F_L = 1/2 rho A r (C_L(S) / S) (w x v_rel),

which is smooth at w = 0 for the table law (its first cubic passes through
0,0, so C_L/S is a polynomial there) and needs no division by |w|. For spin
perpendicular to the flight, as in every kick, S = r |w| / |v_rel|.

Spin decay: the air's torque on the spinning ball is modelled as
tau = -C_M 1/2 rho A r^2 |v_rel| w (dimensionally the skin-friction torque of a
sphere in a stream; the spin then decays with the time constant
2 I / (C_M rho A r^2 |v_rel|)). Published soccer data is thin, so C_M = 0.02 is
an assumption: it gives a 1/e time of about 25 s at 25 m/s, a few per cent of
spin lost over a 1 s free kick, consistent with spin being treated as constant
in the trajectory analyses of Goff & Carre (2009, 2010). ``spin_decay = 0``
switches it off.
"""

from __future__ import annotations

import math

import casadi as ca

from soccer_casadi.model.components import Context, Contribution, ParameterSpec, Phase, zero3
from soccer_casadi.model.params import Air, Ball, spec_of
from soccer_casadi.model.physics.tables import load_table, pchip_expression, pchip_ratio_expression, require_origin
from soccer_casadi.model.physics.wind import Wind

#: Regularisation of |v| (m/s) so that d|v|/dv stays finite at v = 0.
SPEED_EPSILON = 1e-9

#: Regularisation of |w x v| ((rad/s)(m/s)) in the spin parameter.
SPIN_EPSILON = 1e-9

AIRBORNE_AND_GROUNDED = frozenset({Phase.FLIGHT, Phase.CONTACT, Phase.STICK, Phase.ROLL})

#: The Goff & Carre (2010) drag-crisis fit: (parameter name, value, unit, description).
CRISIS_FIT = (
    ("crisis_cd_low", 0.155, "1", "supercritical drag coefficient of the crisis fit"),
    ("crisis_cd_step", 0.346, "1", "drop of C_d across the crisis"),
    ("crisis_speed", 12.19, "m/s", "speed of the drag crisis (at the fit's Reynolds number)"),
    ("crisis_width", 1.309, "m/s", "width of the drag crisis"),
    ("spin_cd_coefficient", 0.4127, "1", "spinning-ball drag C_d = a S^b: a"),
    ("spin_cd_exponent", 0.3056, "1", "spinning-ball drag C_d = a S^b: b"),
)
#: The air and ball the crisis fit refers to (see the module docstring).
CRISIS_REFERENCE_DENSITY = 1.225
CRISIS_REFERENCE_VISCOSITY = 1.789e-5
CRISIS_REFERENCE_DIAMETER = 0.22
#: Width of the smooth maximum joining the spinning and non-spinning C_d (-).
CRISIS_BLEND_WIDTH = 0.002
DRAG_TABLE_COLUMNS = ("reynolds", "cd")
LIFT_TABLE_COLUMNS = ("s", "cl")


def smooth_norm(v: ca.SX) -> ca.SX:
    """|v| regularised as sqrt(v.v + eps^2) (same unit as v)."""
    return ca.sqrt(ca.dot(v, v) + SPEED_EPSILON**2)


def softplus(x: ca.SX, width: float) -> ca.SX:
    """Smooth max(x, 0) = width ln(1 + exp(x / width)), written without overflow."""
    return ca.fmax(x, 0) + width * ca.log(1 + ca.exp(-ca.fabs(x) / width))


def logistic(x: ca.SX) -> ca.SX:
    """1 / (1 + exp(-x))."""
    return 1 / (1 + ca.exp(-x))


def spin_parameter(ctx: Context, v_rel: ca.SX) -> ca.SX:
    """S = r |w_perp| / |v_rel| = r |w x v_rel| / |v_rel|^2 (-), regularised."""
    r = 0.5 * ctx.param("diameter")
    w_cross_v = ca.cross(ctx.spin, v_rel)
    return r * ca.sqrt(ca.dot(w_cross_v, w_cross_v) + SPIN_EPSILON**2) / (ca.dot(v_rel, v_rel) + SPEED_EPSILON**2)


def cross_section(ctx: Context) -> ca.SX:
    """A = pi d^2 / 4 (m^2)."""
    return math.pi * ctx.param("diameter") ** 2 / 4


def crisis_drag_coefficient(ctx: Context, speed: ca.SX, spin_parameter_value: ca.SX) -> ca.SX:
    """C_d of the Goff & Carre (2010) crisis fit and its spinning form (see the module docstring).

    Parameters
    ----------
    ctx : Context
        Gives the parameters (fit constants, density, viscosity, diameter).
    speed : casadi.SX
        |v_rel| (m/s).
    spin_parameter_value : casadi.SX
        S (-).
    """
    reference = CRISIS_REFERENCE_DENSITY * CRISIS_REFERENCE_DIAMETER / CRISIS_REFERENCE_VISCOSITY
    equivalent_speed = speed * ctx.param("density") * ctx.param("diameter") / ctx.param("viscosity") / reference
    crossing = (equivalent_speed - ctx.param("crisis_speed")) / ctx.param("crisis_width")
    no_spin = ctx.param("crisis_cd_low") + ctx.param("crisis_cd_step") * logistic(-crossing)
    spinning = ctx.param("spin_cd_coefficient") * spin_parameter_value ** ctx.param("spin_cd_exponent")
    return no_spin + logistic(crossing) * softplus(spinning - no_spin, CRISIS_BLEND_WIDTH)


class Gravity:
    """Weight -m g along y."""

    name = "gravity"
    phases = AIRBORNE_AND_GROUNDED

    def __init__(self, air: Air, ball: Ball) -> None:
        self._air = air
        self._ball = ball

    def parameters(self) -> list[ParameterSpec]:
        return [spec_of(self._air, "gravity")]

    def contribute(self, ctx: Context) -> Contribution:
        weight = ctx.param("mass") * ctx.param("gravity")
        return Contribution(force=ca.vertcat(0, -weight, 0))

    def constraints(self, ctx: Context, acceleration: ca.SX, spin_rate: ca.SX) -> ca.SX:
        return ca.SX(0, 1)


class AirDrag:
    """Aerodynamic drag (``paper``, ``quadratic``, ``crisis`` or ``table`` law), relative to the wind."""

    name = "drag"
    phases = AIRBORNE_AND_GROUNDED

    def __init__(self, air: Air, ball: Ball) -> None:
        self._air = air
        self._ball = ball
        self.wind = Wind(air)
        self._table = load_table(air.drag_table, DRAG_TABLE_COLUMNS) if air.drag == "table" else None

    def parameters(self) -> list[ParameterSpec]:
        specs = self.wind.parameters()
        if self._air.K is None:
            specs.append(spec_of(self._air, "density"))
            specs.append(spec_of(self._air, "cd" if self._air.drag in ("paper", "quadratic") else "viscosity"))
            if self._air.drag == "crisis":
                specs += [ParameterSpec(*row) for row in CRISIS_FIT]
        else:
            specs += [spec_of(self._air, "K", axis=axis) for axis in range(3)]
        return specs

    def coefficients(self, ctx: Context) -> ca.SX:
        """(K_x, K_y, K_z) in kg/m as symbols: given, or Eq. 2.6 (``paper`` and ``quadratic`` laws)."""
        if self._air.K is None:
            k = ctx.param("density") * ctx.param("cd") * math.pi * ctx.param("diameter") ** 2 / 8
            return ca.vertcat(k, k, k)
        return ca.vertcat(ctx.param("K_x"), ctx.param("K_y"), ctx.param("K_z"))

    def drag_coefficient(self, ctx: Context, v_rel: ca.SX) -> ca.SX:
        """C_d (-) of the ``crisis`` or ``table`` law at the relative velocity ``v_rel``."""
        speed = smooth_norm(v_rel)
        if self._table is not None:
            reynolds = ctx.param("density") * speed * ctx.param("diameter") / ctx.param("viscosity")
            return pchip_expression(reynolds, self._table.column("reynolds"), self._table.column("cd"))
        return crisis_drag_coefficient(ctx, speed, spin_parameter(ctx, v_rel))

    def contribute(self, ctx: Context) -> Contribution:
        v_rel = self.wind.relative_velocity(ctx)
        if self._air.drag in ("crisis", "table"):
            cd = self.drag_coefficient(ctx, v_rel)
            force = -0.5 * ctx.param("density") * cross_section(ctx) * cd * smooth_norm(v_rel) * v_rel
        elif self._air.drag == "paper":
            force = -self.coefficients(ctx) * v_rel * ca.fabs(v_rel)
        else:
            force = -self.coefficients(ctx) * smooth_norm(v_rel) * v_rel
        return Contribution(force=force, torque=zero3())

    def constraints(self, ctx: Context, acceleration: ca.SX, spin_rate: ca.SX) -> ca.SX:
        return ca.SX(0, 1)


class MagnusLift:
    """Magnus lift F_L = 1/2 rho A r (C_L(S)/S) (w x v_rel) and the spin-decay torque."""

    name = "magnus"
    phases = AIRBORNE_AND_GROUNDED

    def __init__(self, air: Air, ball: Ball) -> None:
        self._air = air
        self._ball = ball
        self.wind = Wind(air)
        self._table = load_table(air.lift_table, LIFT_TABLE_COLUMNS) if air.lift == "table" else None
        if self._table is not None:
            require_origin(self._table.column("s"), self._table.column("cl"))

    def parameters(self) -> list[ParameterSpec]:
        # AirDrag owns the density unless K is given directly.
        specs = [] if self._air.K is None else [spec_of(self._air, "density")]
        specs.append(spec_of(self._air, "spin_decay"))
        if self._air.lift == "power":
            specs += [spec_of(self._air, "lift_coefficient"), spec_of(self._air, "lift_exponent")]
        return specs

    def lift_over_spin(self, ctx: Context, s: ca.SX) -> ca.SX:
        """C_L(S) / S (-) of the chosen lift law."""
        if self._table is not None:
            return pchip_ratio_expression(s, self._table.column("s"), self._table.column("cl"))
        return ctx.param("lift_coefficient") * s ** (ctx.param("lift_exponent") - 1)

    def contribute(self, ctx: Context) -> Contribution:
        v_rel = self.wind.relative_velocity(ctx)
        r = 0.5 * ctx.param("diameter")
        pressure_area = 0.5 * ctx.param("density") * cross_section(ctx)
        if self._air.lift == "none":
            force = zero3()
        else:
            s = spin_parameter(ctx, v_rel)
            force = pressure_area * r * self.lift_over_spin(ctx, s) * ca.cross(ctx.spin, v_rel)
        torque = -ctx.param("spin_decay") * pressure_area * r**2 * smooth_norm(v_rel) * ctx.spin
        return Contribution(force=force, torque=torque)

    def constraints(self, ctx: Context, acceleration: ca.SX, spin_rate: ca.SX) -> ca.SX:
        return ca.SX(0, 1)
