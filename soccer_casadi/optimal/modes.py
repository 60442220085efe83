"""The mode sequence of a kick: its legs (phase, ending guard) read off an exact-event simulation.

A hybrid trajectory is a sequence of *legs*: a phase of the model, entered at
one switching event and left at the next. :func:`mode_sequence` reads the
legs of a :class:`~soccer_casadi.simulation.trajectory.Trajectory` up to an
arrival time (or to its rest event) from its event list, and names each
leg's ending guard by its index in ``model.phases[phase].guards`` — the guard
of the leg's phase that is zero at the event and whose reset leads to the
phase after it (CONTACT has two lift-off guards; a touchdown straight into
ROLL is a ``rolling`` event). Nothing here knows the list of phases or event
kinds: a phase added to the model (a sticking sub-phase of contact, say)
appears as legs of its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.simulation.trajectory import Event, Trajectory

#: A switching event this close (s) before the arrival time is the arrival itself (a target on the
#: ground is reached at a touchdown), not a leg boundary before it.
ARRIVAL_EVENT_TIME = 1e-3


@dataclass(frozen=True)
class Leg:
    """One leg of a mode sequence.

    Attributes
    ----------
    phase : Phase
        The model's phase during the leg.
    guard : int or None
        Index of the guard (in ``model.phases[phase].guards``) that ends the
        leg; ``None`` for a last leg that ends at the arrival time.
    kind : str
        Event kind at the end (``"arrival"`` for a leg ending at the arrival time).
    duration : float
        The leg's duration in the trajectory it was read from (s).
    """

    phase: Phase
    guard: int | None
    kind: str
    duration: float

    def label(self) -> str:
        """``phase->kind``, e.g. ``flight->touchdown``."""
        return f"{self.phase.name.lower()}->{self.kind}"


def switching_events(model: HybridModel, trajectory: Trajectory, before: float | None = None) -> list[Event]:
    """The events of ``trajectory`` that switch (not a passive mark such as the apex), before ``before`` (s).

    An event switches if the phase changes, or if a switching guard of its phase has its kind
    (the automaton's ``switching`` flag).
    """
    table = model.automaton

    def switches(event: Event) -> bool:
        if event.phase_after is None or event.phase_after != event.phase_before:
            return True
        return any(g.switching for g in table.guards[event.phase_before] if g.kind == event.kind)

    events = [e for e in trajectory.events if switches(e)]
    if before is not None:
        events = [e for e in events if e.t < before - ARRIVAL_EVENT_TIME]
    return events


def ending_guard(model: HybridModel, event: Event, p: np.ndarray) -> int:
    """Index of the guard of ``event.phase_before`` that fired ``event``.

    The guard whose reset leads to ``event.phase_after`` and whose value at the
    event's state is closest to zero (its name the event's kind if any guard
    has that name, since a touchdown into ROLL is reported as ``rolling``).
    """
    pm = model.phases[event.phase_before]
    x = np.concatenate([event.position, event.velocity, event.spin])
    after = float(event.phase_after) if event.phase_after is not None else None
    best, best_value = None, np.inf
    for j, guard in enumerate(pm.guards):
        if not guard.switching:
            continue
        _, code = guard.reset(event.t, x, p)
        if after is not None and float(code) != after:
            continue
        value = abs(float(guard.value(event.t, x, p)))
        named = guard.name == event.kind
        score = value * (0.5 if named else 1.0)
        if score < best_value:
            best, best_value = j, score
    if best is None:
        raise ValueError(f"no guard of {event.phase_before.name} leads to {event.phase_after} at t = {event.t:g} s")
    return best


def mode_sequence(
    model: HybridModel, trajectory: Trajectory, p: np.ndarray, arrival: float | None = None, merge: bool = False
) -> list[Leg]:
    """The legs of ``trajectory`` up to the arrival time ``arrival`` (s), or up to its rest event (None).

    With ``arrival`` the last leg ends at that time (guard ``None``); without,
    the trajectory must come to rest and the last leg ends at the rest event.
    ``merge``: a leg shorter than :data:`SHORTEST_LEG` is merged into the leg
    before it where that leg's phase has a guard of the same kind leading to the
    same phase (a slip, then at once the lift-off, read as the lift-off from the
    sticking contact): a transcription then has no leg of a microsecond whose
    duration its bounds hold at zero.
    """
    legs: list[Leg] = []
    phase = Phase(int(trajectory.phase[0]))
    t = 0.0
    for event in switching_events(model, trajectory, arrival):
        leg = Leg(phase, ending_guard(model, event, p), event.kind, event.t - t)
        shortcut = _shortcut(model, legs[-1], leg, event, p) if merge and legs and leg.duration < SHORTEST_LEG else None
        if shortcut is not None:
            legs[-1] = shortcut
        else:
            legs.append(leg)
        t = event.t
        if event.phase_after is None:
            break
        phase = event.phase_after
        if arrival is None and phase == Phase.REST:
            return legs
    if arrival is None:
        raise ValueError("the trajectory does not come to rest")
    legs.append(Leg(phase, None, "arrival", arrival - t))
    return legs


def _shortcut(model: HybridModel, before: Leg, short: Leg, event: Event, p: np.ndarray) -> Leg | None:
    """``before`` ended by a guard of its phase of ``short``'s kind that leads where ``short``'s event led, or None."""
    x = np.concatenate([event.position, event.velocity, event.spin])
    for j, guard in enumerate(model.phases[before.phase].guards):
        if guard.switching and guard.name == model.phases[short.phase].guards[short.guard].name:
            if event.phase_after is not None and float(guard.reset(event.t, x, p)[1]) == float(event.phase_after):
                return Leg(before.phase, j, short.kind, before.duration + short.duration)
    return None


def labels(legs: Sequence[Leg]) -> list[str]:
    """The legs as ``phase->kind`` strings (the JSON's mode sequence)."""
    return [leg.label() for leg in legs]


#: Legs shorter than this (s) are left out when two mode sequences are compared: two guards that cross
#: within it (a slip and the lift-off that follows it at once, a grip and the roll at the end of a skid)
#: fire in either order, or as one, for kicks a rounding error apart.
SHORTEST_LEG = 1e-3


def significant(legs: Sequence[Leg]) -> list[Leg]:
    """The legs that last at least :data:`SHORTEST_LEG` (a kick level to 1e-16 degrees flies for 1e-18 s
    before it touches down), the last one always kept."""
    return [leg for k, leg in enumerate(legs) if leg.duration >= SHORTEST_LEG or k == len(legs) - 1]


def signature(legs: Sequence[Leg]) -> tuple[Phase, ...]:
    """The phases of the :func:`significant` legs, repeats merged."""
    phases: list[Phase] = []
    for leg in significant(legs):
        if not phases or phases[-1] != leg.phase:
            phases.append(leg.phase)
    return tuple(phases)
