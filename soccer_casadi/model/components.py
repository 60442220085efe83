"""The connector every physical component of the ball model speaks.

The ball's momentum balance ``m a = sum F`` and ``I dw/dt = sum tau`` gathers
what each component contributes, like flow variables meeting at a Modelica
connector. A component states its own forces (and, if it needs them, its own
algebraic unknowns and constraint equations) over the shared symbols in a
:class:`Context`; it never assigns another component's variables. A new
component (a net, a glove, another turf model) is a class with ``name``,
``phases``, ``contribute`` and optionally ``constraints``; a component that
also switches the automaton (an impact, a passive marker) states its guards
with ``guards``, and :class:`~soccer_casadi.model.hybrid.HybridModel` appends
them to the phase's own, so every engine sees them without being edited.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Callable, Protocol

import casadi as ca


class Phase(enum.IntEnum):
    """Phases of the hybrid automaton (the integer codes are used in C and FMI too).

    CONTACT is the ball on the spring-dashpot ground with its contact point
    slipping; STICK the same with the contact point held (no slip) by a grip
    force inside the friction cone.
    """

    KICK = 0
    FLIGHT = 1
    CONTACT = 2
    ROLL = 3
    REST = 4
    STICK = 5


#: Code of "no further phase": the simulation ends (touchdown without ground).
STOP = -1


@dataclass
class Context:
    """Shared symbols of one phase, handed to every component.

    Attributes
    ----------
    phase : Phase
    t : casadi.SX
        Time (s).
    position, velocity, spin : casadi.SX
        Ball centre position (m), velocity (m/s), angular velocity (rad/s); 3x1 each.
    param : callable
        ``param(name)`` returns the symbol of a model parameter.
    """

    phase: Phase
    t: ca.SX
    position: ca.SX
    velocity: ca.SX
    spin: ca.SX
    param: Callable[[str], ca.SX]


@dataclass
class Contribution:
    """What one component adds to the ball's balances in one phase.

    Attributes
    ----------
    force : casadi.SX
        Force on the ball (N), 3x1, applied at the centre unless ``torque`` says otherwise.
    torque : casadi.SX
        Torque about the ball's centre (N m), 3x1.
    algebraic : casadi.SX
        Algebraic unknowns this component introduces (e.g. a normal force), nz x 1.
    """

    force: ca.SX
    torque: ca.SX = field(default_factory=lambda: ca.SX.zeros(3))
    algebraic: ca.SX = field(default_factory=lambda: ca.SX(0, 1))


class Component(Protocol):
    """A physical component: gravity, air, ground, foot, ..."""

    name: str
    phases: frozenset[Phase]

    def parameters(self) -> list["ParameterSpec"]:
        """The parameters this component owns, with values and units."""

    def contribute(self, ctx: Context) -> Contribution:
        """Forces, torques and algebraic unknowns in ``ctx.phase``."""

    def constraints(self, ctx: Context, acceleration: ca.SX, spin_rate: ca.SX) -> ca.SX:
        """Residuals of this component's algebraic equations (same count as its unknowns)."""

    # Optional: a component without guards leaves this method out.
    def guards(self, ctx: Context) -> list["GuardSpec"]:
        """The guards this component adds to ``ctx.phase`` (one of its ``phases``)."""


@dataclass(frozen=True)
class GuardSpec:
    """A guard a component adds to a phase of the automaton.

    Attributes
    ----------
    name : str
        The event kind it fires (``post``, ``goal``, ...).
    value : casadi.SX
        The guard g(t, x, p) over the shared symbols of a :class:`Context`; the
        event fires where it crosses from + to -.
    reset : casadi.SX or None
        The state after the event, 9x1 (position, velocity, spin); ``None``
        keeps the state.
    next_phase : Phase or None
        The phase after the event; ``None`` stays in the phase.
    switching : bool
        False for a passive event that only marks a moment (then ``reset`` and
        ``next_phase`` are ``None``).
    """

    name: str
    value: ca.SX
    reset: ca.SX | None = None
    next_phase: Phase | None = None
    switching: bool = True


@dataclass(frozen=True)
class Bound:
    """The admissible range of a parameter: low < or <= value < or <= high, and finite.

    Attributes
    ----------
    low, high : float
        Ends of the range (in the parameter's unit); -inf and inf for none.
    low_open, high_open : bool
        Whether the end itself is excluded (``mass > 0``: ``low_open``).
    """

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    def contains(self, value):
        """Whether ``value`` (a number or a NumPy array, elementwise) is finite and in the range."""
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above & below & (abs(value) < math.inf)

    def describe(self) -> str:
        """The range in words after "must": ``be > 0``, ``be >= 0``, ``lie in [-90, 90]``, ``be finite``."""
        low, high = math.isfinite(self.low), math.isfinite(self.high)
        if low and high:
            return f"lie in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}{')' if self.high_open else ']'}"
        if low:
            return f"be {'>' if self.low_open else '>='} {self.low:g}"
        if high:
            return f"be {'<' if self.high_open else '<='} {self.high:g}"
        return "be finite"


#: Any finite number.
FINITE = Bound()
#: A finite number > 0.
POSITIVE = Bound(0.0, low_open=True)
#: A finite number >= 0.
NONNEGATIVE = Bound(0.0)


@dataclass(frozen=True)
class ParameterSpec:
    """One model parameter.

    Attributes
    ----------
    name : str
        Identifier (CLI-style, e.g. ``mass``).
    value : float
        Nominal value in SI units.
    unit : str
        Unit of ``value``.
    description : str
        What it is.
    bound : Bound
        Its admissible range: the one declaration from which the dataclasses
        of :mod:`soccer_casadi.model.params`, the FMU's ``setReal`` and the
        batch kernel's per-kick values are checked.
    """

    name: str
    value: float
    unit: str
    description: str
    bound: Bound = FINITE


def zero3() -> ca.SX:
    """A 3x1 symbolic zero vector."""
    return ca.SX.zeros(3)
