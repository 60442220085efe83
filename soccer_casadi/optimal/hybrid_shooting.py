"""Single shooting through a fixed mode sequence of the hybrid model, with free leg durations.

A kick's path is a sequence of legs (:mod:`soccer_casadi.optimal.modes`):
flight, contact, flight, ..., roll. Each leg is integrated with classical RK4
steps of its phase's own right-hand side, ``model.phases[phase].rhs`` (ROLL's
algebraic unknowns are eliminated there, so it is the index-reduced ODE of
the rolling DAE), over its free duration; the guard that ends it,
``model.phases[phase].guards[j].value``, is zero at its end, and the guard's
reset map gives the next leg's start. The launch state comes from the model's
launch map (:attr:`HybridModel.launch <soccer_casadi.model.hybrid.HybridModel.launch>`),
so a kick phase is one more leg, ended by its own guard. No physics is
written here.

The number of RK4 steps of a leg starts from its expected duration over its
phase's ``max_step`` (for CONTACT a sixteenth of the contact period), at
least :data:`MIN_STEPS` (:func:`steps_for`); a long leg then takes fewer,
longer steps where its error allows: the guess's leg integrated with them
starts the next leg (after its ending guard's reset) within :data:`STEP_ERROR`
of where twice as many steps do (:func:`plan_legs`; a 0.78 s skid on grass,
stability-limited, 116 steps instead of 181). The switching guards of a leg's phase that stay positive
through the initial guess's leg are constrained to stay non-negative at up to
:data:`CHECKS_PER_LEG` of its inner nodes, so the optimiser cannot fire them
early (not at the node a step before the end, where the guards that vanish
with the leg are small and move with its duration); the ending guard falls through zero at the leg's end (its
rate is <= 0 there: touchdown falling, lift-off as the normal force vanishes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import casadi as ca
import numpy as np

from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import NX, HybridModel
from soccer_casadi.model.runge_kutta import RK4, rk_step
from soccer_casadi.optimal.modes import Leg

#: Steps of a leg up to which they are at most its phase's ``max_step`` long: a contact of half a spring
#: period takes steps of a sixteenth of the period, a leg of a microsecond one step.
MIN_STEPS = 8
#: A long leg takes RK4 steps of up to this many times its phase's ``max_step``: in CONTACT a quarter
#: of the spring period (omega h = pi / 2, inside RK4's stability interval, |omega h| < 2.8). Measured on
#: a 0.59 s skid on grass (10 m/s, theta 0): the end of the following roll within 3e-7 m of simulate()
#: at 91 steps, 8e-9 m at 366 (max_step itself), unstable at 45.
STEP_STRETCH = 4
#: A leg is planned with the steps of a leg this many times as long as the guess's, so that the optimum's
#: legs (up to 1.4x the guess's on the ground pass of the tests) rarely need more.
STEP_MARGIN = 1.5
#: Most RK4 steps in a leg.
MAX_STEPS = 400
#: A leg's steps are cut while its end state with them (position m, velocity m/s, spin rad/s) lies this
#: close to its end state with twice as many: RK4's error there is about 1/15 of it, and 1e-4 m/s over a
#: 3 s pass moves the arrival by 0.3 mm, far inside the 1 cm the re-simulation checks.
STEP_ERROR = 1e-4
#: Each cut takes this fraction of the steps.
STEP_CUT = 0.8
#: Spin (rad/s, on each axis) added to a leg's start for the stability check of :func:`_fewest_steps`.
SPIN_PROBE = 1e-3
#: Inner nodes per leg at which the leg's other guards are kept non-negative.
CHECKS_PER_LEG = 4
#: A guard this close to zero at the launch starts on its surface (units of the guard).
SURFACE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class LegPlan:
    """One leg as transcribed.

    Attributes
    ----------
    phase : Phase
    guard : int or None
        Index of its ending guard (None: the leg ends at the arrival time).
    steps : int
        RK4 steps over the leg.
    checks : tuple of int
        Guards of the phase kept >= 0 at the leg's inner check nodes.
    start_rates : tuple of int
        Guards of the phase that start on their surface (zero, a ball launched from the
        ground) and whose rate is kept >= 0 there, so the leg starts in its phase (a
        level or downward kick skids in CONTACT, a rising one flies).
    max_h : float
        Longest step (s) the leg's steps were checked for: a longer leg needs more of them
        (:func:`refined`).
    """

    phase: Phase
    guard: int | None
    steps: int
    checks: tuple[int, ...]
    start_rates: tuple[int, ...] = ()
    max_h: float = math.inf


def steps_for(model: HybridModel, leg: Leg) -> int:
    """RK4 steps of a leg of ``leg.duration``: steps of at most its phase's ``max_step`` up to
    MIN_STEPS of them, longer legs steps of up to STEP_STRETCH x ``max_step``; at most MAX_STEPS."""
    duration, max_step = max(leg.duration, 0.0), model.phases[leg.phase].max_step
    short = min(math.ceil(duration / max_step), MIN_STEPS)
    return int(min(max(short, math.ceil(duration / (STEP_STRETCH * max_step)), 1), MAX_STEPS))


def check_nodes(steps: int) -> list[int]:
    """Indices (1..steps-2) of the inner nodes of a leg of ``steps`` steps at which guards are checked.

    The last inner node, a step before the end, is left out: there the ending guard and the guards
    that vanish with it (the normal force as the ball lifts off after a slip) are small and move
    with the leg's duration, and as active constraints there they left the SQP method's steps
    degenerate (measured: IPOPT's fallback then took 117 iterations on the bouncing pass, 48 without).
    """
    inner = np.arange(1, steps - 1)
    if len(inner) <= CHECKS_PER_LEG:
        return [int(i) for i in inner]
    return sorted({int(round(v)) for v in np.linspace(1, steps - 2, CHECKS_PER_LEG)})


class HybridShooting:
    """The rollout of a kick through a fixed sequence of legs, as one SX function.

    Parameters
    ----------
    model : HybridModel
    plan : sequence of LegPlan

    Attributes
    ----------
    rollout : casadi.Function
        ``(kick (6), durations (n), position (3), p) -> (x_end (9), guards_end (n_guarded),
        checks (n_checks), nodes (9, total steps + legs))``: the state at the end of the last leg,
        the ending guards' values at the ends of their legs, the check guards at the check nodes,
        and every node state (each leg's start included; legs one after the other).
        ``kick`` is the launch map's (v0 m/s, theta deg, beta deg, spin rad/s).
    """

    def __init__(self, model: HybridModel, plan: Sequence[LegPlan]) -> None:
        self.model = model
        self.plan = tuple(plan)
        kick, durations = ca.SX.sym("kick", 6), ca.SX.sym("durations", len(self.plan))
        position, p = ca.SX.sym("position", 3), ca.SX.sym("p", model.p.numel())
        x, p_eff, _ = model.launch.function(kick, position, p)
        t = ca.SX(0)
        ends, checks, nodes = [], [], []
        for k, leg in enumerate(self.plan):
            pm = model.phases[leg.phase]
            h = durations[k] / leg.steps
            inner = set(check_nodes(leg.steps))

            def f(tau, state, rhs=pm.rhs):
                return rhs(tau, state, p_eff)

            nodes.append(x)
            checks += [pm.guards[j].rate(t, x, p_eff) for j in leg.start_rates]
            for i in range(leg.steps):
                x = rk_step(f, t + i * h, x, h, RK4)
                if i + 1 in inner:
                    checks += [pm.guards[j].value(t + (i + 1) * h, x, p_eff) for j in leg.checks]
                nodes.append(x)
            t = t + durations[k]
            if leg.guard is not None:
                guard = pm.guards[leg.guard]
                ends.append(guard.value(t, x, p_eff))
                checks.append(-guard.rate(t, x, p_eff))  # crossed from + to -
                x = guard.reset(t, x, p_eff)[0]
        self.rollout = ca.Function(
            "hybrid_rollout",
            [kick, durations, position, p],
            [x, _column(ends), _column(checks), ca.horzcat(*nodes)],
            ["kick", "durations", "position", "p"],
            ["x_end", "guards_end", "checks", "nodes"],
        )

    @property
    def n_legs(self) -> int:
        """Number of legs."""
        return len(self.plan)

    def node_times(self, durations: Sequence[float]) -> np.ndarray:
        """Times (s) of the columns of the ``nodes`` output for the given leg durations."""
        return self.node_times_of(self.plan, durations)

    @staticmethod
    def node_times_of(plan: Sequence[LegPlan], durations: Sequence[float]) -> np.ndarray:
        """Times (s) of the node columns of ``plan`` for the given leg durations."""
        times, t0 = [], 0.0
        for leg, duration in zip(plan, durations):
            times.append(t0 + duration * np.arange(leg.steps + 1) / leg.steps)
            t0 += duration
        return np.concatenate(times)


def _column(values: list) -> ca.SX:
    return ca.vertcat(*values) if values else ca.SX(0, 1)


def _step_function(model: HybridModel, phase: Phase) -> ca.Function:
    """``(t, x, p, h) -> x`` after one RK4 step of ``phase`` (cached on the model's phase object)."""
    key = (id(model), phase)
    if key not in _STEPS:
        t, x, p, h = ca.SX.sym("t"), ca.SX.sym("x", NX), ca.SX.sym("p", model.p.numel()), ca.SX.sym("h")
        rhs = model.phases[phase].rhs
        step = rk_step(lambda tau, state: rhs(tau, state, p), t, x, h, RK4)
        _STEPS[key] = (model, ca.Function(f"rk4_{phase.name.lower()}", [t, x, p, h], [step]))
    return _STEPS[key][1]


#: RK4 step Functions by (model id, phase), each kept with its model (so the id stays its own).
_STEPS: dict[tuple[int, Phase], tuple[HybridModel, ca.Function]] = {}


def plan_legs(
    model: HybridModel, legs: Sequence[Leg], kick: np.ndarray, position: np.ndarray, p: np.ndarray,
    durations: Sequence[float] | None = None, stable: bool = False,
) -> list[LegPlan]:
    """The transcription plan of ``legs`` for the kick ``kick`` (the guess the legs were read from).

    Each leg's steps from :func:`steps_for` at :data:`STEP_MARGIN` times ``durations`` (default
    the legs' own), cut by :data:`STEP_CUT` while the error allows (:func:`_fewest_steps`; not
    below :data:`MIN_STEPS`); its checks are the switching guards of its phase (its ending guard
    among them) that are positive at every check node of the kick's RK4 rollout through the
    legs, and, at the launch, the rates of the guards that start on their surface. ``stable``: steps
    stable for perturbations of the spin too (:func:`_fewest_steps`), the plan of a sensitivity.
    """
    durations = [leg.duration for leg in legs] if durations is None else list(durations)
    x, p_eff, _ = model.launch.function(kick, position, p)
    x, p_eff = np.asarray(x).reshape(-1), np.asarray(p_eff).reshape(-1)
    plans, t = [], 0.0
    for k, (leg, duration) in enumerate(zip(legs, durations)):
        steps = steps_for(model, Leg(leg.phase, leg.guard, leg.kind, STEP_MARGIN * duration))
        step = _step_function(model, leg.phase)
        guards = model.phases[leg.phase].guards
        reset = guards[leg.guard].reset if leg.guard is not None else None
        steps = _fewest_steps(step, reset, t, x, p_eff, duration, STEP_MARGIN * duration, steps, stable)
        switching = [j for j, guard in enumerate(guards) if guard.switching]
        start = []
        if k == 0:  # the launch: guards on their surface at t = 0 must not be crossing it
            start = [j for j in switching if abs(float(guards[j].value(0.0, x, p_eff))) <= SURFACE_TOLERANCE]
        inner, lowest = set(check_nodes(steps)), {j: np.inf for j in switching}
        h = duration / steps
        for i in range(steps):
            x = np.asarray(step(t + i * h, x, p_eff, h)).reshape(-1)
            if i + 1 in inner:
                for j in switching:
                    lowest[j] = min(lowest[j], float(guards[j].value(t + (i + 1) * h, x, p_eff)))
        t += duration
        if leg.guard is not None:
            x = np.asarray(guards[leg.guard].reset(t, x, p_eff)[0]).reshape(-1)
        kept = tuple(j for j in switching if inner and lowest[j] > 0)
        plans.append(LegPlan(leg.phase, leg.guard, steps, kept, tuple(start), STEP_MARGIN * duration / steps))
    return plans


def _end_state(step: ca.Function, reset: ca.Function | None, t: float, x: np.ndarray, p: np.ndarray,
               duration: float, steps: int) -> np.ndarray:
    """The state after ``steps`` RK4 steps over ``duration`` (s) from ``x`` at ``t``, and ``reset`` (if any)."""
    h = duration / steps
    for i in range(steps):
        x = np.asarray(step(t + i * h, x, p, h)).reshape(-1)
    return x if reset is None else np.asarray(reset(t + duration, x, p)[0]).reshape(-1)


def _fewest_steps(step: ca.Function, reset: ca.Function | None, t: float, x: np.ndarray, p: np.ndarray,
                  duration: float, planned: float, steps: int, stable: bool = False) -> int:
    """Fewest steps (at least :data:`MIN_STEPS`) for a leg planned ``planned`` s long.

    The leg from ``x`` at ``t`` over ``duration`` (s), with steps of ``planned / n``, is accurate
    with n steps where the next leg's start (the state after the ending guard's ``reset``; the
    end state of a last leg) lies within :data:`STEP_ERROR` of the one with twice as many steps
    (an unstable step size fails it: its end state is far off, or not finite). ``steps`` is cut
    by :data:`STEP_CUT` while the leg stays accurate. The reset matters: the one into rolling
    projects out the slip that a skid's steps get wrong at first order as it ends.

    ``stable``: the leg must also be accurate from ``x`` with its spin moved by
    :data:`SPIN_PROBE`, and ``steps`` is doubled (up to :data:`MAX_STEPS`) until it is. The probe
    excites the modes an unspun kick leaves at rest, such as the contact patch's twisting friction
    about the vertical (a time scale under a millisecond), which derivatives with respect to the
    spin see.
    """
    starts = [x]
    if stable:
        probed = x.copy()
        probed[6:9] += SPIN_PROBE
        starts.append(probed)

    def accurate(n: int) -> bool:
        m = max(int(math.ceil(n * duration / planned)), 1)  # the same step length over the guess's leg
        for start in starts:
            coarse, fine = (_end_state(step, reset, t, start, p, duration, k) for k in (m, 2 * m))
            if not (np.all(np.isfinite(coarse)) and np.max(np.abs(coarse - fine)) <= STEP_ERROR):
                return False
        return True

    best = steps
    while stable and best < MAX_STEPS and not accurate(best):
        best = min(2 * best, MAX_STEPS)
    while True:
        n = int(math.ceil(STEP_CUT * best))
        if n < MIN_STEPS or n >= best or not accurate(n):
            return best
        best = n


def refined(model: HybridModel, plan: Sequence[LegPlan], durations: Sequence[float]) -> tuple[LegPlan, ...]:
    """``plan`` with more steps in each leg whose ``durations`` (s) need more than it has: steps no longer than the
    leg's ``max_h`` (those its steps were checked for) and, where that is unbounded, :func:`steps_for`'s."""
    out = []
    for leg, duration in zip(plan, durations):
        if math.isfinite(leg.max_h):
            need = int(math.ceil(float(duration) / leg.max_h * (1 - 1e-12)))
        else:
            need = steps_for(model, Leg(leg.phase, leg.guard, "", float(duration)))
        out.append(LegPlan(leg.phase, leg.guard, max(need, leg.steps), leg.checks, leg.start_rates, leg.max_h))
    return tuple(out)
