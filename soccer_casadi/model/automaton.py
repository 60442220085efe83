"""The automaton table of a hybrid model, once: phase codes, event kinds, guards per phase.

Every engine reads its codes from here. Python engines use :class:`Automaton`
(:attr:`HybridModel.automaton <soccer_casadi.model.hybrid.HybridModel.automaton>`);
C engines (the batch kernel, the FMU) include the header that
:func:`automaton_header` generates from it, ``soccer_automaton.h``, and keep no
copy of a code or kind of their own.

Event kinds have integer codes: the core kinds :data:`CORE_KINDS` first, then
every other guard name of the model's phases in order of first appearance
(phases in code order, guards in phase order), so a component that adds a guard
(a goal post, say) adds its kind without any engine being edited.

An event that switches the ball into a phase of :data:`ENTRY_KINDS` from another
phase is counted as that phase's entry kind (a touchdown or lift-off straight
into ROLL is a ``rolling`` event), whatever its guard is called.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping

import casadi as ca

from soccer_casadi.model.components import STOP, Phase

if TYPE_CHECKING:  # hybrid imports this module
    from soccer_casadi.model.hybrid import Guard, PhaseModel

#: Event kinds every model has codes for, in code order.
CORE_KINDS = ("kick_end", "apex", "touchdown", "liftoff", "rolling", "rest", "stick", "slip")
#: Phase -> the kind of an event that switches into it from another phase.
ENTRY_KINDS = {Phase.ROLL: "rolling"}
#: Event times are located to this (s), relative to max(1 s, |t|), in every C engine.
EVENT_TIME_TOLERANCE = 1e-12
#: Name of the generated C header.
HEADER_NAME = "soccer_automaton.h"


@dataclass(frozen=True)
class GuardEntry:
    """One guard of a phase in the automaton table.

    Attributes
    ----------
    kind : str
        The event kind it fires (its guard name).
    code : int
        The kind's integer code (index in :attr:`Automaton.kinds`).
    switching : bool
        False for an event that only marks a moment (apex) and keeps the phase.
    passive : bool
        Not switching, and its reset is the identity into the same phase: the
        engine may record it without ending an integration step.
    smooth : bool
        Its value is built of smooth operations only (no min, max, abs, sqrt,
        comparison or branch): an interpolant of the step's end values and
        derivatives follows it, so an engine may locate it on its dense output.
    """

    kind: str
    code: int
    switching: bool
    passive: bool
    smooth: bool


@dataclass(frozen=True)
class Automaton:
    """Phases, event kinds and guards of one model, with their integer codes.

    Attributes
    ----------
    kinds : tuple of str
        Event kinds in code order.
    guards : tuple of tuple of GuardEntry
        Per phase code: its guards in index order (empty for an absent phase and REST).
    n_states : int
        Size of the state vector.
    """

    kinds: tuple[str, ...]
    guards: tuple[tuple[GuardEntry, ...], ...]
    n_states: int

    @property
    def max_guards(self) -> int:
        """The most guards of any phase (at least 1, the width of the C tables)."""
        return max([1, *(len(row) for row in self.guards)])

    def passive_guards(self, phase: Phase) -> frozenset[int]:
        """Indices of the guards of ``phase`` that only mark an instant (the apex, the goal line)."""
        return frozenset(j for j, guard in enumerate(self.guards[phase]) if guard.passive)

    def kind_code(self, kind: str) -> int:
        """The integer code of event kind ``kind``."""
        try:
            return self.kinds.index(kind)
        except ValueError:
            raise KeyError(f"unknown event kind {kind!r}; this model has: {', '.join(self.kinds)}") from None

    def event_kind(self, phase: Phase, index: int, next_phase: int) -> str:
        """The kind of the event of guard ``index`` of ``phase`` whose reset leads to ``next_phase``."""
        entered = ENTRY_KINDS.get(Phase(next_phase)) if next_phase != STOP else None
        if entered is not None and next_phase != phase:
            return entered
        return self.guards[phase][index].kind


def is_passive(phase: Phase, guard: Guard) -> bool:
    """Whether ``guard`` only marks an instant: not switching, identity reset into the same ``phase``."""
    if guard.switching:
        return False
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", guard.reset.size1_in(1))
    p = ca.SX.sym("p", guard.reset.size1_in(2))
    x_plus, code = guard.reset(t, x, p)
    identity = all(ca.is_equal(x_plus[i], x[i]) for i in range(x.numel()))
    return identity and code.is_constant() and float(code) == float(phase)


#: Operations with a kink or a jump somewhere (sqrt: where its argument reaches 0, as a
#: distance does at the axis it is measured from).
_ROUGH_OPERATIONS = frozenset({
    ca.OP_FMIN, ca.OP_FMAX, ca.OP_FABS, ca.OP_SQRT, ca.OP_SIGN, ca.OP_COPYSIGN, ca.OP_FLOOR, ca.OP_CEIL,
    ca.OP_FMOD, ca.OP_IF_ELSE_ZERO, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR,
})


def is_smooth(guard: Guard) -> bool:
    """Whether ``guard``'s value has no operation of :data:`_ROUGH_OPERATIONS` (its SX algorithm read)."""
    value = guard.value
    return not any(value.instruction_id(k) in _ROUGH_OPERATIONS for k in range(value.n_instructions()))


def build_automaton(phases: Mapping[Phase, PhaseModel], n_states: int) -> Automaton:
    """The automaton table of a model's phases (``HybridModel.phases``) with ``n_states`` states."""
    kinds = list(CORE_KINDS)
    for phase in Phase:
        for guard in phases[phase].guards if phase in phases else ():
            if guard.name not in kinds:
                kinds.append(guard.name)
    rows = []
    for phase in Phase:
        guards = phases[phase].guards if phase in phases else ()
        rows.append(tuple(
            GuardEntry(g.name, kinds.index(g.name), bool(g.switching), is_passive(phase, g), is_smooth(g))
            for g in guards
        ))
    return Automaton(tuple(kinds), tuple(rows), n_states)


def c_identifier(name: str) -> str:
    """``name`` as the upper-case tail of a C macro (``kick_end`` -> ``KICK_END``)."""
    return re.sub(r"[^0-9A-Za-z]", "_", name).upper()


def _table(name: str, rows: list[list[int]]) -> str:
    body = ", ".join("{" + ", ".join(map(str, row)) + "}" for row in rows)
    return f"static const int {name}[SA_N_PHASES][SA_MAX_GUARDS] = {{{body}}};"


def _row(name: str, values: list, ctype: str = "int", size: str = "SA_N_PHASES") -> str:
    return f"static const {ctype} {name}[{size}] = {{{', '.join(map(str, values))}}};"


def automaton_header(automaton: Automaton) -> str:
    """The text of ``soccer_automaton.h``: the automaton's codes and tables for C.

    ``SA_PHASE_<NAME>`` and ``SA_STOP`` (phase codes), ``SA_KIND_<NAME>`` and
    ``SA_N_KINDS`` (event kinds), ``SA_MAX_GUARDS``, ``SA_NX``, ``SA_EVENT_TOL``
    (s); per phase ``sa_n_guards``, ``sa_entry_kind`` (-1: none)
    and ``sa_phase_names``; per phase and guard ``sa_guard_kind``,
    ``sa_guard_switching``, ``sa_guard_passive``, ``sa_guard_smooth`` (unused entries 0); per phase the bit
    mask of its passive guards, ``sa_passive_mask``; and ``sa_kind_names``.
    """
    width = automaton.max_guards

    def padded(attribute: str) -> list[list[int]]:
        return [[int(getattr(g, attribute)) for g in row] + [0] * (width - len(row)) for row in automaton.guards]

    entry = [automaton.kind_code(ENTRY_KINDS[phase]) if phase in ENTRY_KINDS else -1 for phase in Phase]
    quoted = [f'"{name}"' for name in automaton.kinds]
    lines = [
        "/* The automaton table of one model, generated by soccer_casadi.model.automaton: do not edit. */",
        "#ifndef SOCCER_AUTOMATON_H",
        "#define SOCCER_AUTOMATON_H",
        f"#define SA_N_PHASES {len(Phase)}",
        *(f"#define SA_PHASE_{phase.name} {int(phase)}" for phase in Phase),
        f"#define SA_STOP ({STOP})",
        f"#define SA_N_KINDS {len(automaton.kinds)}",
        *(f"#define SA_KIND_{c_identifier(kind)} {code}" for code, kind in enumerate(automaton.kinds)),
        f"#define SA_MAX_GUARDS {width}",
        f"#define SA_NX {automaton.n_states}",
        f"#define SA_EVENT_TOL {EVENT_TIME_TOLERANCE!r}",
        _row("sa_n_guards", [len(row) for row in automaton.guards]),
        _row("sa_entry_kind", entry),
        _row("sa_phase_names", [f'"{phase.name.lower()}"' for phase in Phase], "char *const"),
        _row("sa_kind_names", quoted, "char *const", "SA_N_KINDS"),
        _table("sa_guard_kind", padded("code")),
        _table("sa_guard_switching", padded("switching")),
        _table("sa_guard_passive", padded("passive")),
        _table("sa_guard_smooth", padded("smooth")),
        _row("sa_passive_mask", [f"{sum(1 << j for j, g in enumerate(row) if g.passive)}u" for row in automaton.guards],
             "unsigned"),
        "#endif",
        "",
    ]
    return "\n".join(lines)
