"""The hybrid automaton of a kicked ball, assembled from components as CasADi Functions.

Phases: KICK -> FLIGHT -> CONTACT (<-> STICK) -> FLIGHT -> ... -> ROLL -> REST. Each phase is
a small DAE assembled from the components active in it (gravity, drag, ground,
foot); guards (functions that fire when they cross from + to -) and reset maps
connect the phases. Every Function has the signature ``(t, x, p)`` with the
state ``x = (x, y, z, vx, vy, vz, wx, wy, wz)`` and the parameter vector ``p``
described by :class:`ParameterLayout`.

Guards
------
=========  ==========  ==================================  =======================
phase      event       guard g (fires on + -> -)           next phase
=========  ==========  ==================================  =======================
KICK       kick_end    dt_kick - t                         FLIGHT
FLIGHT     apex        vy                                  (stays in FLIGHT)
FLIGHT     touchdown   y                                   CONTACT, ROLL or stop
CONTACT    liftoff     N = -k y - c vy                     FLIGHT or ROLL
CONTACT    liftoff     -y                                  FLIGHT or ROLL
CONTACT    rolling     max(vertical energy - settle level, ROLL
                       slip^2 - grip_speed^2)
CONTACT    stick       max(slip^2 - grip_speed^2,          STICK (slip projected
                       |F_grip| - 0.9 mu N - eps)          to zero)
STICK      liftoff     N, and -y (as CONTACT)              FLIGHT or ROLL
STICK      rolling     vertical energy - settle level      ROLL
STICK      slip        mu N + eps - |F_grip|               CONTACT
ROLL       rest        vx^2 + vz^2 - v_stop^2              REST
ROLL       liftoff     N (algebraic)                       FLIGHT
=========  ==========  ==================================  =======================

A component may add guards of its own to the phases it acts in
(``Component.guards``); they follow the table's in each phase, e.g. the goal
frame's ``post``, ``crossbar``, ``goal`` and ``net``
(:mod:`soccer_casadi.model.physics.goal`).

Skid, then roll. While the ball touches the ground in CONTACT, Coulomb
friction at the contact point acts against the slip u = v_t + w x r_c
(:mod:`soccer_casadi.model.physics.ground`). The ball goes to ROLL only once it has both
stopped bouncing (vertical energy below the settle level, or a take-off or
touchdown slower than ``settle_speed``) and stopped slipping (|u| below
``grip_speed``); a slow ball that still slips stays in (or enters) CONTACT,
resting on the spring and skidding, so friction turns, e.g., backspin into a
forward skid and then a roll. At the switch to ROLL the ball's vertical
motion is projected onto y = 0 and its remaining small slip onto rolling
without slip, conserving angular momentum about the contact point, so energy
never rises at the switch.

Grip on the spring. Once the slip of a bouncing ball falls below
``grip_speed`` and the grip force that would hold its contact point,
F_grip (STICK's algebraic unknowns, evaluated in the current state), lies
inside the friction cone |F_grip| <= mu N, the ball switches to STICK: the
slip is projected to zero as at the switch to ROLL (y and vy kept), and the
contact point is held by F_grip instead of the regularised friction, which
below the regularisation speed is a stiff damper (mu N / eps). The ``slip``
guard returns it to CONTACT where F_grip reaches the cone's edge (as N falls
towards lift-off, say).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Callable, Iterable, Iterator, Mapping, Sequence

import casadi as ca
import numpy as np

from soccer_casadi.model.casadi_lock import BUILD_LOCK, builds_expressions
from soccer_casadi.model.automaton import Automaton, build_automaton
from soccer_casadi.model.physics.aero import AirDrag, Gravity, MagnusLift
from soccer_casadi.model.components import STOP, Component, Context, ParameterSpec, Phase
from soccer_casadi.model.physics.goal import GoalFrame
from soccer_casadi.model.physics.ground import GroundContact, contact_normal_force, slip_velocity
from soccer_casadi.model.physics.kick import Foot
from soccer_casadi.model.launch import LaunchMap
from soccer_casadi.model.params import ParameterError, Scenario, spec_of

STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz")
NX = len(STATE_NAMES)

#: Largest internal step per phase (s) in FLIGHT and ROLL; CONTACT uses a
#: sixteenth of the contact oscillation period. Guards are checked on every
#: internal step, so an event is missed only if a guard had two extrema
#: inside one step.
FLIGHT_MAX_STEP = 0.05
ROLL_MAX_STEP = 0.1
CONTACT_STEPS_PER_PERIOD = 16
#: Phases whose integrators get the ODE with the algebraic unknowns eliminated
#: (``PhaseModel.rhs``) rather than the semi-explicit DAE: STICK's and ROLL's
#: contact forces are explicit in the state, so CVODES takes them in fewer, cheaper
#: steps than IDAS (ROLL: a grass kick's roll to rest 10 -> 4 ms, the same events).
EXPLICIT_PHASES = frozenset({Phase.STICK, Phase.ROLL})
#: Regularisation (N) of the grip force's magnitude in the friction-cone guards, and their margin.
GRIP_FORCE_EPSILON = 1e-6
#: Share of the friction mu N a slipping ball's grip must leave unused to start sticking: a
#: hysteresis band between the release at the cone's edge and a new grip. Right after a release
#: the slip is zero and the grip at the edge, so without the band (and with 2 %) the FMU's
#: co-simulation at rtol 1e-5 fired a stick and a slip again at once; with 10 % it does not.
STICK_RESERVE = 0.1


@dataclass(frozen=True)
class ParameterLayout:
    """Names, nominal values and units of the parameter vector ``p``."""

    specs: tuple[ParameterSpec, ...]

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names in vector order."""
        return tuple(s.name for s in self.specs)

    def index(self, name: str) -> int:
        """Position of parameter ``name`` in ``p``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ParameterError(
                f"unknown parameter {name!r}; this model has: {', '.join(self.names)}"
            ) from None

    def values(self, **overrides: float) -> np.ndarray:
        """The nominal parameter vector, with some entries replaced (SI units)."""
        p = np.array([s.value for s in self.specs], dtype=float)
        for name, value in overrides.items():
            p[self.index(name)] = value
        return p


@dataclass(frozen=True)
class Guard:
    """One switching surface of a phase.

    Attributes
    ----------
    name : str
        Event kind when it fires (``"touchdown"``, ``"apex"``, ...).
    value : casadi.Function
        ``(t, x, p) -> g``; the event fires when g crosses from + to -.
    rate : casadi.Function
        ``(t, x, p) -> dg/dt`` along the phase's dynamics.
    reset : casadi.Function
        ``(t, x, p) -> (x_plus, next_phase)``; ``next_phase`` is a :class:`Phase`
        code, or :data:`STOP`.
    switching : bool
        False for events that only mark a moment (apex) and keep the phase.
    """

    name: str
    value: ca.Function
    rate: ca.Function
    reset: ca.Function
    switching: bool = True


@dataclass(frozen=True)
class PhaseModel:
    """Dynamics, outputs and guards of one phase.

    Attributes
    ----------
    phase : Phase
    rhs : casadi.Function
        ``(t, x, p) -> dx/dt`` with any algebraic unknowns eliminated.
    algebraic : casadi.Function
        ``(t, x, p) -> z``: the algebraic unknowns solved explicitly (empty if none).
    dae : dict
        The semi-explicit DAE ``{'t','x','z','p','ode','alg'}`` of this phase, for
        CasADi's integrators.
    forces : casadi.Function
        ``(t, x, p) -> one 3-vector per component`` (N), outputs named by component.
    guards : tuple of Guard
    max_step : float
        Largest internal integration step (s).
    """

    phase: Phase
    rhs: ca.Function
    algebraic: ca.Function
    dae: dict
    forces: ca.Function
    guards: tuple[Guard, ...]
    max_step: float


class HybridModel:
    """The assembled hybrid ball model of one scenario (built once, then read-only).

    Parameters
    ----------
    scenario : Scenario
        Ball, air, ground and kick; structural choices (drag law, whether K is
        given, whether there is a ground) are fixed here, numbers go into ``p``.
    components : iterable of Component, optional
        Replaces the default components (gravity, drag, ground, foot).
    """

    @builds_expressions
    def __init__(self, scenario: Scenario, components: Iterable[Component] | None = None) -> None:
        self.scenario = scenario
        self.components: tuple[Component, ...] = tuple(
            components if components is not None else default_components(scenario)
        )
        self.layout = ParameterLayout(parameter_specs(scenario, self.components))
        self.t = ca.SX.sym("t")
        self.x = ca.SX.sym("x", NX)
        self.p = ca.SX.sym("p", len(self.layout.specs))
        self.force_names: tuple[str, ...] = tuple(c.name for c in self.components)
        self._explicit_forms: dict[Phase, tuple] = {}
        present = list(Phase) if self.has_ground else [Phase.KICK, Phase.FLIGHT]
        self.phases: Mapping[Phase, PhaseModel] = _LazyPhases(present, self._build_phase)

    # -- symbols -----------------------------------------------------------
    def param(self, name: str) -> ca.SX:
        """The symbol of parameter ``name``."""
        return self.p[self.layout.index(name)]

    def context(self, phase: Phase) -> Context:
        """The shared symbols of ``phase``."""
        return Context(phase, self.t, self.x[0:3], self.x[3:6], self.x[6:9], self.param)

    @property
    def has_ground(self) -> bool:
        """Whether the ball can bounce and roll (a ground other than ``none``)."""
        return self.scenario.ground.enabled

    @cached_property
    @builds_expressions
    def automaton(self) -> Automaton:
        """The automaton table (phase codes, event kinds, guards per phase) every engine reads.

        Assembles every phase the first time it is asked for.
        """
        return build_automaton(self.phases, NX)

    @property
    def event_kinds(self) -> tuple[str, ...]:
        """The event kinds of this model in code order: the core kinds, then its other guard names."""
        return self.automaton.kinds

    # -- initial conditions --------------------------------------------------
    @cached_property
    @builds_expressions
    def launch(self) -> LaunchMap:
        """The launch map ``(kick, position, p) -> (x0, p_effective, phase0)`` every engine starts with."""
        return LaunchMap(self)

    def initial_state(self) -> np.ndarray:
        """State at t = 0 of the scenario's kick, by :attr:`launch`: v1 and spin0 (kick phase) or v2 and the launch spin."""
        return self.launch.start()[0]

    def initial_phase(self, x0: Sequence[float], p: np.ndarray | None = None) -> Phase:
        """The phase the ball starts in from ``x0`` (under ``p``, default nominal): KICK if there is a
        kick phase, else :func:`~soccer_casadi.model.launch.phase_of_state`."""
        return self.launch.phase_of(x0, p)

    # -- assembly ----------------------------------------------------------
    def _balances(self, phase: Phase):
        ctx = self.context(phase)
        active = [c for c in self.components if phase in c.phases]
        contributions = {c.name: c.contribute(ctx) for c in active}
        force = sum((c.force for c in contributions.values()), ca.SX.zeros(3))
        torque = sum((c.torque for c in contributions.values()), ca.SX.zeros(3))
        z = ca.vertcat(*[c.algebraic for c in contributions.values()]) if contributions else ca.SX(0, 1)
        mass = self.param("mass")
        inertia = self.param("inertia_factor") * mass * (0.5 * self.param("diameter")) ** 2
        acceleration = force / mass
        spin_rate = torque / inertia
        residual = ca.vertcat(*[c.constraints(ctx, acceleration, spin_rate) for c in active]) if active else ca.SX(0, 1)
        if residual.numel() != z.numel():
            raise ParameterError(f"phase {phase.name}: {z.numel()} algebraic unknowns but {residual.numel()} equations")
        ode = ca.vertcat(ctx.velocity, acceleration, spin_rate)
        if phase == Phase.REST:
            ode = ca.SX.zeros(NX)
        forces = {name: contributions[name].force if name in contributions else ca.SX.zeros(3) for name in self.force_names}
        return ode, z, residual, forces

    def _explicit(self, phase: Phase):
        """The phase's balances with the algebraic unknowns solved: (ode, z, residual, forces, explicit ode, z*).

        Formed once per phase: STICK's are read by its own assembly and by the cone guards of
        CONTACT and STICK.
        """
        if phase not in self._explicit_forms:
            self._explicit_forms[phase] = self._solve_balances(phase)
        return self._explicit_forms[phase]

    def _solve_balances(self, phase: Phase):
        ode, z, residual, forces = self._balances(phase)
        if z.numel():
            jac = ca.jacobian(residual, z)
            if ca.depends_on(jac, z):
                raise ParameterError(f"phase {phase.name}: the constraints must be affine in the algebraic unknowns")
            z_star = ca.solve(jac, -ca.substitute(residual, z, ca.SX.zeros(z.shape)))
            z_star = ca.simplify(z_star)
            explicit = ca.substitute(ode, z, z_star)
            forces = {k: ca.substitute(v, z, z_star) for k, v in forces.items()}
        else:
            z_star = ca.SX(0, 1)
            explicit = ode
        return ode, z, residual, forces, explicit, z_star

    def _build_phase(self, phase: Phase) -> PhaseModel:
        ode, z, residual, forces, explicit, z_star = self._explicit(phase)
        args = [self.t, self.x, self.p]
        arg_names = ["t", "x", "p"]
        rhs = ca.Function(f"rhs_{phase.name.lower()}", args, [explicit], arg_names, ["xdot"])
        algebraic = ca.Function(f"alg_{phase.name.lower()}", args, [z_star], arg_names, ["z"])
        force_fn = ca.Function(
            f"forces_{phase.name.lower()}", args, list(forces.values()), arg_names, list(forces.keys())
        )
        if phase in EXPLICIT_PHASES:
            dae = {"t": self.t, "x": self.x, "z": ca.SX(0, 1), "p": self.p, "ode": explicit, "alg": ca.SX(0, 1)}
        else:
            dae = {"t": self.t, "x": self.x, "z": z, "p": self.p, "ode": ode, "alg": residual}
        guards = tuple(
            self._guard(phase, index, name, g, explicit, reset, switching)
            for index, (name, g, reset, switching) in enumerate(
                self._guard_table(phase, z_star) + self._component_guards(phase)
            )
        )
        return PhaseModel(phase, rhs, algebraic, dae, force_fn, guards, self._max_step(phase))

    def _max_step(self, phase: Phase) -> float:
        return phase_max_step(self.scenario, phase)

    def _guard(self, phase: Phase, index: int, name: str, g: ca.SX, explicit: ca.SX, reset, switching: bool) -> Guard:
        args = [self.t, self.x, self.p]
        rate = ca.jacobian(g, self.t) + ca.jtimes(g, self.x, explicit)
        x_plus, next_phase = reset
        tag = f"{phase.name.lower()}_{index}_{name}"  # unique: CONTACT has two lift-off guards
        return Guard(
            name=name,
            value=ca.Function(f"guard_{tag}", args, [g], ["t", "x", "p"], ["g"]),
            rate=ca.Function(f"rate_{tag}", args, [rate], ["t", "x", "p"], ["dg"]),
            reset=ca.Function(f"reset_{tag}", args, [x_plus, next_phase], ["t", "x", "p"], ["x_plus", "phase"]),
            switching=switching,
        )

    # -- the automaton -------------------------------------------------------
    def _guard_table(self, phase: Phase, z_star: ca.SX):
        x = self.x
        ctx = self.context(phase)
        same = (x, ca.SX(float(phase)))
        if phase == Phase.KICK:
            return [("kick_end", self.param("kick_duration") - self.t, (x, ca.SX(float(Phase.FLIGHT))), True)]
        if phase == Phase.FLIGHT:
            if self.has_ground:
                rolls = ca.logic_and(ca.fabs(x[4]) < self.param("settle_speed"), self._gripping())
                landing = (
                    ca.if_else(rolls, self.rolling_reset(), x),
                    ca.if_else(rolls, float(Phase.ROLL), float(Phase.CONTACT)),
                )
            else:
                landing = (x, ca.SX(float(STOP)))
            return [("apex", x[4], same, False), ("touchdown", x[1], landing, True)]
        if phase in (Phase.CONTACT, Phase.STICK):
            vy = x[4]
            rolls = ca.logic_and(vy < self.param("settle_speed"), self._gripping())
            takeoff = (
                ca.if_else(rolls, self.rolling_reset(), x),
                ca.if_else(rolls, float(Phase.ROLL), float(Phase.FLIGHT)),
            )
            k, m, g = self.param("stiffness"), self.param("mass"), self.param("gravity")
            sag = m * g / k
            unsettled = 0.5 * vy**2 + 0.5 * (k / m) * (x[1] + sag) ** 2 - 0.5 * self.param("settle_speed") ** 2
            slipping = self._slip_squared() - self.param("grip_speed") ** 2
            to_roll = (self.rolling_reset(), ca.SX(float(Phase.ROLL)))
            liftoffs = [
                ("liftoff", contact_normal_force(ctx), takeoff, True),
                ("liftoff", -x[1], takeoff, True),
            ]
            if phase == Phase.STICK:
                release = (x, ca.SX(float(Phase.CONTACT)))
                return liftoffs + [
                    ("rolling", unsettled, to_roll, True),
                    ("slip", -self._grip_excess(), release, True),
                ]
            to_stick = (self.sticking_reset(), ca.SX(float(Phase.STICK)))
            return liftoffs + [
                ("rolling", ca.fmax(unsettled, slipping), to_roll, True),
                ("stick", ca.fmax(slipping, self._grip_excess(STICK_RESERVE)), to_stick, True),
            ]
        if phase == Phase.ROLL:
            speed2 = x[3] ** 2 + x[5] ** 2
            at_rest = ca.vertcat(x[0:3], ca.SX.zeros(6))
            normal = z_star[0]
            return [
                ("rest", speed2 - self.param("stop_speed") ** 2, (at_rest, ca.SX(float(Phase.REST))), True),
                ("liftoff", normal, (x, ca.SX(float(Phase.FLIGHT))), True),
            ]
        return []

    def _component_guards(self, phase: Phase) -> list:
        """The guards the components active in ``phase`` add (``Component.guards``), as rows of the table."""
        ctx = self.context(phase)
        rows = []
        for component in self.components:
            if phase not in component.phases or not hasattr(component, "guards"):
                continue
            for spec in component.guards(ctx):
                x_plus = self.x if spec.reset is None else spec.reset
                code = float(phase if spec.next_phase is None else spec.next_phase)
                rows.append((spec.name, spec.value, (x_plus, ca.SX(code)), spec.switching))
        return rows

    def _slip_squared(self) -> ca.SX:
        """|u|^2 of the contact point's slip velocity ((m/s)^2)."""
        u = slip_velocity(self.x[3:6], self.x[6:9], self.param("diameter"))
        return u[0] ** 2 + u[2] ** 2

    def _gripping(self) -> ca.SX:
        """Whether the contact point slips slower than ``grip_speed``."""
        return self._slip_squared() < self.param("grip_speed") ** 2

    def _grip_excess(self, reserve: float = 0.0) -> ca.SX:
        """|F_t| - mu N - eps of the grip force STICK needs in the current state (N); < 0 inside the cone.

        |F_t| is regularised by eps = :data:`GRIP_FORCE_EPSILON`, sqrt(|F_t|^2 + eps^2) - eps, so the
        guard stays smooth where the grip vanishes (a vertical bounce) and has simple roots, not the
        double root of |F_t|^2 - (mu N)^2 at N = 0 that an engine would approach in ever shorter
        steps. The cone is widened by eps so that a bounce that needs no grip lifts off (N = 0)
        without slipping: without it the cone's edge and the lift-off would be one root, fired in
        either order by rounding. With ``reserve`` r the cone is mu N (1 - r): the grip must leave
        that share of the friction unused.
        """
        z_star = self._explicit(Phase.STICK)[5]
        normal = contact_normal_force(self.context(Phase.STICK))
        grip = ca.sqrt(z_star[0] ** 2 + z_star[1] ** 2 + GRIP_FORCE_EPSILON**2) - GRIP_FORCE_EPSILON
        return grip - (1.0 - reserve) * self.param("friction") * normal - GRIP_FORCE_EPSILON

    def sticking_reset(self) -> ca.SX:
        """State after the contact point grips on the spring: the slip projected to zero, y and vy kept.

        As :meth:`rolling_reset`, the tangential velocity and spin are those of rolling without slip
        with the angular momentum about the contact point conserved, so energy never rises.
        """
        x = self.x
        rolled = self.rolling_reset()
        return ca.vertcat(rolled[0], x[1], rolled[2], rolled[3], x[4], rolled[5], rolled[6], rolled[7], rolled[8])

    def rolling_reset(self) -> ca.SX:
        """State after the switch to rolling: y = vy = 0, grip by angular momentum about the contact."""
        x = self.x
        f = self.param("inertia_factor")
        r = 0.5 * self.param("diameter")
        vx = (x[3] - f * r * x[8]) / (1 + f)
        vz = (x[5] + f * r * x[6]) / (1 + f)
        return ca.vertcat(x[0], 0, x[2], vx, 0, vz, vz / r, x[7], -vx / r)


class _LazyPhases(Mapping):
    """The phases of a model, each assembled the first time it is asked for.

    A flight-only user (an optimal-kick problem) then never pays for the kick,
    contact and roll phases.
    """

    def __init__(self, phases: Sequence[Phase], build: Callable[[Phase], PhaseModel]) -> None:
        self._order = tuple(phases)
        self._build = build
        self._built: dict[Phase, PhaseModel] = {}

    def __getitem__(self, phase: Phase) -> PhaseModel:
        if phase not in self._order:
            raise KeyError(phase)
        if phase not in self._built:
            with BUILD_LOCK:
                if phase not in self._built:
                    self._built[phase] = self._build(phase)
        return self._built[phase]

    def __contains__(self, phase: object) -> bool:
        return phase in self._order

    def __iter__(self) -> Iterator[Phase]:
        return iter(self._order)

    def __len__(self) -> int:
        return len(self._order)


def phase_max_step(scenario: Scenario, phase: Phase) -> float:
    """The longest internal step (s) of ``phase`` in a model of ``scenario``, from its numbers.

    CONTACT and STICK: the spring period 2 pi sqrt(m / k) over :data:`CONTACT_STEPS_PER_PERIOD`;
    ROLL :data:`ROLL_MAX_STEP`; KICK the kick's duration (at least 1 us); FLIGHT :data:`FLIGHT_MAX_STEP`.
    """
    if phase in (Phase.CONTACT, Phase.STICK):
        period = 2 * math.pi * math.sqrt(scenario.ball.mass / scenario.ground.stiffness)
        return period / CONTACT_STEPS_PER_PERIOD
    if phase == Phase.ROLL:
        return ROLL_MAX_STEP
    if phase == Phase.KICK:
        return max(scenario.kick.duration, 1e-6)
    return FLIGHT_MAX_STEP


def parameter_specs(scenario: Scenario, components: Iterable[Component]) -> tuple[ParameterSpec, ...]:
    """The parameters of a model of ``scenario`` made of ``components``, in the order of ``p``, valued from ``scenario``.

    The ball's mass, diameter and inertia factor, then each component's own.

    Raises
    ------
    ParameterError
        Two components declare a parameter of the same name.
    """
    specs = [spec_of(scenario.ball, name) for name in ("mass", "diameter", "inertia_factor")]
    for component in components:
        specs += component.parameters()
    names = [s.name for s in specs]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ParameterError(f"parameters declared twice: {', '.join(duplicates)}")
    return tuple(specs)


def default_components(scenario: Scenario) -> list[Component]:
    """Gravity, air drag, Magnus lift and spin decay, the ground (if any), the foot and the goal (if any)."""
    components: list[Component] = [
        Gravity(scenario.air, scenario.ball),
        AirDrag(scenario.air, scenario.ball),
        MagnusLift(scenario.air, scenario.ball),
    ]
    if scenario.ground.enabled:
        components.append(GroundContact(scenario.ground, scenario.ball))
    components.append(Foot(scenario.kick, scenario.ball))
    if scenario.goal is not None:
        components.append(GoalFrame(scenario.goal))
    return components
