"""Integrate the hybrid model with CasADi's integrators and exact event location.

Each phase gets a time-scaled integrator (``cvodes`` for ODE phases, ``idas``
for the rolling DAE) that maps ``(x, p, t0, h)`` to the state after ``h`` and
the values and rates of the phase's guards there. The simulator steps with at
most the phase's ``max_step`` and checks every guard on every step:

* a guard that was positive and is not any more has crossed: the crossing is
  bracketed;
* a guard that stayed positive but whose rate turned from - to + has a minimum
  inside the step: the minimum is located and, if the guard dipped to <= 0
  there, the first crossing is bracketed before it (two crossings in one step
  are caught);
* a guard that is not armed (just fired, or started negative) is watched for an
  interior maximum above zero in the same way.

Brackets are closed by safeguarded Newton iteration on the integrated guard,
to 1e-12 s. Internal step ends fall on the output grid, but the events are
located independently of it, so the event list does not depend on ``dt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from .components import STOP, Phase
from .hybrid import NX, HybridModel, PhaseModel
from .params import Scenario
from .trajectory import Event, Trajectory

#: Event times are resolved to this (s).
EVENT_TIME_TOLERANCE = 1e-12
_MAX_ROOT_ITERATIONS = 100
#: Most events one simulation may have before it is declared runaway.
MAX_EVENTS = 10_000


class SimulationError(RuntimeError):
    """The integration could not proceed (the integrator failed or events ran away)."""


@dataclass
class _Stepper:
    """Integrate one phase over a time span and evaluate its guards at the end."""

    phase_model: PhaseModel
    function: ca.Function
    n_guards: int

    def __call__(self, x: np.ndarray, p: np.ndarray, t0: float, h: float):
        if h == 0.0:
            xf = x
        else:
            xf = self.function(x, p, t0, h)
            xf = np.asarray(xf, dtype=float).reshape(-1)
        return xf


def _build_stepper(model: HybridModel, pm: PhaseModel, rtol: float, atol: float) -> _Stepper:
    dae = pm.dae
    tau = ca.SX.sym("tau")
    t0 = ca.SX.sym("t0")
    h = ca.SX.sym("h")
    time = t0 + tau * h
    ode = ca.substitute(dae["ode"], dae["t"], time) * h
    alg = ca.substitute(dae["alg"], dae["t"], time)
    p_aug = ca.vertcat(dae["p"], t0, h)
    scaled = {"t": tau, "x": dae["x"], "p": p_aug, "ode": ode}
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 200_000}
    if dae["z"].numel():
        scaled.update({"z": dae["z"], "alg": alg})
        plugin = "idas"
    else:
        plugin = "cvodes"
    integrator = ca.integrator(f"step_{pm.phase.name.lower()}", plugin, scaled, 0.0, 1.0, opts)
    X = ca.MX.sym("x", NX)
    P = ca.MX.sym("p", model.p.numel())
    T0 = ca.MX.sym("t0")
    H = ca.MX.sym("h")
    call = {"x0": X, "p": ca.vertcat(P, T0, H)}
    if dae["z"].numel():
        call["z0"] = pm.algebraic(T0, X, P)
    xf = integrator(**call)["xf"]
    function = ca.Function(f"advance_{pm.phase.name.lower()}", [X, P, T0, H], [xf])
    return _Stepper(pm, function, len(pm.guards))


class Simulator:
    """A hybrid model with its compiled phase steppers, ready to simulate many times.

    Parameters
    ----------
    model : HybridModel
    rtol, atol : float
        Integrator tolerances (relative, absolute).
    """

    def __init__(self, model: HybridModel, rtol: float = 1e-10, atol: float = 1e-10) -> None:
        self.model = model
        self._steppers = {
            phase: _build_stepper(model, pm, rtol, atol)
            for phase, pm in model.phases.items()
            if phase != Phase.REST
        }

    def run(
        self,
        p: np.ndarray | None = None,
        x0: np.ndarray | None = None,
        t_end: float | None = None,
        dt: float | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> Trajectory:
        """Simulate from ``x0`` at t = 0 until ``t_end``, a stop, or rest.

        Parameters
        ----------
        p : numpy.ndarray, optional
            Parameter vector (SI); defaults to the model's nominal values.
        x0 : numpy.ndarray, optional
            Initial state (9,); defaults to the scenario's kick.
        t_end : float, optional
            Final time (s); defaults to the scenario's settings.
        dt : float, optional
            Output sampling interval (s); defaults to the scenario's settings.
        progress : callable, optional
            Called with the fraction of ``t_end`` done after each step.

        Returns
        -------
        Trajectory
        """
        model = self.model
        settings = model.scenario.settings
        p = model.layout.values() if p is None else np.asarray(p, dtype=float).reshape(-1)
        x = model.initial_state() if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
        t_end = settings.t_end if t_end is None else float(t_end)
        dt = settings.dt if dt is None else float(dt)
        if not np.all(np.isfinite(p)) or not np.all(np.isfinite(x)):
            raise SimulationError("parameters and initial state must be finite numbers")
        phase = model.initial_phase(x)
        run = _Run(self, p)
        run.sample(0.0, x, phase)
        t = 0.0
        grid_index = 1
        disarmed: set[int] = set()
        fresh = True
        while t < t_end and phase != Phase.REST:
            pm = model.phases[phase]
            if fresh:
                immediate = run.immediate_event(pm, t, x, disarmed)
                fresh = False
                if immediate is not None:
                    phase, x, disarmed, stop = run.fire(pm, immediate, t, x)
                    fresh = True
                    if stop:
                        break
                    continue
            next_grid = grid_index * dt
            while next_grid <= t + 1e-12 * max(1.0, t):
                grid_index += 1
                next_grid = grid_index * dt
            t_next = min(t + pm.max_step, next_grid, t_end)
            h = t_next - t
            x_next = self._steppers[phase](x, p, t, h)
            hit = run.first_crossing(pm, t, x, h, x_next, disarmed)
            if hit is None:
                values = run.guard_values(pm, t_next, x_next)
                disarmed = {j for j in disarmed if values[j] <= 0.0}
                t, x = t_next, x_next
                if abs(t - next_grid) <= 1e-12 * max(1.0, t) or t >= t_end:
                    run.sample(t, x, phase)
                if progress is not None:
                    progress(min(t / t_end, 1.0))
                continue
            j, tau, x_event = hit
            t = t + tau
            phase, x, disarmed, stop = run.fire(pm, j, t, x_event)
            fresh = True
            if stop:
                break
        return run.trajectory()


class _Run:
    """The mutable bookkeeping of one simulation."""

    def __init__(self, simulator: Simulator, p: np.ndarray) -> None:
        self.simulator = simulator
        self.model = simulator.model
        self.p = p
        self.times: list[float] = []
        self.states: list[np.ndarray] = []
        self.phases: list[int] = []
        self.events: list[Event] = []

    # -- guards -------------------------------------------------------------
    def guard_values(self, pm: PhaseModel, t: float, x: np.ndarray) -> np.ndarray:
        return np.array([float(g.value(t, x, self.p)) for g in pm.guards])

    def guard_rates(self, pm: PhaseModel, t: float, x: np.ndarray) -> np.ndarray:
        return np.array([float(g.rate(t, x, self.p)) for g in pm.guards])

    def _at(self, pm: PhaseModel, j: int, t0: float, x0: np.ndarray, tau: float):
        x = self.simulator._steppers[pm.phase](x0, self.p, t0, tau)
        guard = pm.guards[j]
        return x, float(guard.value(t0 + tau, x, self.p)), float(guard.rate(t0 + tau, x, self.p))

    def immediate_event(self, pm: PhaseModel, t: float, x: np.ndarray, disarmed: set[int]) -> int | None:
        """A guard already at or below zero and still falling when a phase begins."""
        g = self.guard_values(pm, t, x)
        r = self.guard_rates(pm, t, x)
        for j in range(len(pm.guards)):
            if j not in disarmed and g[j] <= 0.0 and r[j] < 0.0:
                return j
        return None

    def first_crossing(self, pm, t0, x0, h, x1, disarmed):
        """The earliest guard crossing in (0, h]: (guard index, tau, state) or None."""
        if not pm.guards:
            return None
        g0 = self.guard_values(pm, t0, x0)
        r0 = self.guard_rates(pm, t0, x0)
        g1 = self.guard_values(pm, t0 + h, x1)
        r1 = self.guard_rates(pm, t0 + h, x1)
        best = None
        for j in range(len(pm.guards)):
            bracket = None
            armed = g0[j] > 0.0 and j not in disarmed
            if armed:
                if g1[j] <= 0.0:
                    bracket = (0.0, h)
                elif r0[j] < 0.0 and r1[j] > 0.0:
                    tau_min = self._rate_root(pm, j, t0, x0, 0.0, h)
                    if self._at(pm, j, t0, x0, tau_min)[1] <= 0.0:
                        bracket = (0.0, tau_min)
            elif g1[j] <= 0.0 and r0[j] > 0.0 and r1[j] < 0.0:
                tau_max = self._rate_root(pm, j, t0, x0, 0.0, h)
                if self._at(pm, j, t0, x0, tau_max)[1] > 0.0:
                    bracket = (tau_max, h)
            if bracket is None:
                continue
            if best is not None and bracket[0] >= best[1]:
                continue
            tau, x_event = self._guard_root(pm, j, t0, x0, *bracket)
            if best is None or tau < best[1]:
                best = (j, tau, x_event)
        return best

    def _rate_root(self, pm, j, t0, x0, a, b) -> float:
        """Where the guard's rate changes sign in (a, b): Illinois regula falsi."""
        ra = self._at(pm, j, t0, x0, a)[2]
        rb = self._at(pm, j, t0, x0, b)[2]
        side = 0
        for _ in range(_MAX_ROOT_ITERATIONS):
            c = b - rb * (b - a) / (rb - ra) if rb != ra else 0.5 * (a + b)
            if not a < c < b:
                c = 0.5 * (a + b)
            rc = self._at(pm, j, t0, x0, c)[2]
            if (rc > 0) == (rb > 0):
                b, rb = c, rc
                if side == -1:
                    ra *= 0.5
                side = -1
            else:
                a, ra = c, rc
                if side == 1:
                    rb *= 0.5
                side = 1
            if b - a < 1e-9:
                break
        return 0.5 * (a + b)

    def _guard_root(self, pm, j, t0, x0, a, b):
        """Close a bracket g(a) > 0 >= g(b) by safeguarded Newton; returns (tau, state).

        Newton steps are nudged half a tolerance past the root so that the
        bracket closes from both sides; the returned state is on the fired side.
        """
        xb, gb, rb = self._at(pm, j, t0, x0, b)
        tau = b - gb / rb if rb < 0 else 0.5 * (a + b)
        for _ in range(_MAX_ROOT_ITERATIONS):
            if not a < tau < b:
                tau = 0.5 * (a + b)
            x, g, r = self._at(pm, j, t0, x0, tau)
            if g > 0.0:
                a = tau
            else:
                b, xb = tau, x
            if b - a <= EVENT_TIME_TOLERANCE:
                break
            if r < 0:
                step = -g / r
                tau = tau + step + math.copysign(0.5 * EVENT_TIME_TOLERANCE, step if step != 0 else 1.0)
            else:
                tau = 0.5 * (a + b)
        return b, xb

    # -- events and samples --------------------------------------------------
    def fire(self, pm: PhaseModel, j: int, t: float, x: np.ndarray):
        """Apply guard j's reset at time t: (next phase, state, disarmed guards, stop?)."""
        guard = pm.guards[j]
        x_plus, code = guard.reset(t, x, self.p)
        x_plus = np.asarray(x_plus, dtype=float).reshape(-1)
        code = int(round(float(code)))
        after = None if code == STOP else Phase(code)
        kind = "rolling" if after == Phase.ROLL and pm.phase != Phase.ROLL else guard.name
        self.events.append(Event(kind, t, x[0:3].copy(), x[3:6].copy(), x[6:9].copy(), pm.phase, after))
        if len(self.events) > MAX_EVENTS:
            raise SimulationError(f"more than {MAX_EVENTS} events: the model chatters; check the ground parameters")
        if after is None:
            self.sample(t, x, pm.phase)
            return pm.phase, x, set(), True
        self.sample(t, x_plus, after)
        disarmed = {j} if not guard.switching else set()
        return after, x_plus, disarmed, after == Phase.REST

    def sample(self, t: float, x: np.ndarray, phase: Phase) -> None:
        self.times.append(t)
        self.states.append(np.array(x, dtype=float))
        self.phases.append(int(phase))

    def trajectory(self) -> Trajectory:
        model = self.model
        t = np.array(self.times)
        state = np.array(self.states).reshape(-1, NX)
        phase = np.array(self.phases, dtype=int)
        acceleration = np.zeros((len(t), 3))
        forces = {name: np.zeros((len(t), 3)) for name in model.force_names}
        for i in range(len(t)):
            pm = model.phases[Phase(phase[i])]
            acceleration[i] = np.asarray(pm.rhs(t[i], state[i], self.p)).reshape(-1)[3:6]
            values = pm.forces(t[i], state[i], self.p)
            values = values if isinstance(values, (list, tuple)) else [values]
            for name, value in zip(model.force_names, values):
                forces[name][i] = np.asarray(value).reshape(-1)
        parameters = dict(zip(model.layout.names, (float(v) for v in self.p)))
        return Trajectory(t, state, phase, acceleration, forces, tuple(self.events), parameters)


def simulate(scenario: Scenario | None = None, **run_options) -> Trajectory:
    """Build the model of ``scenario`` and simulate it once.

    Parameters
    ----------
    scenario : Scenario, optional
        Defaults to :class:`Scenario` (the paper's ball, v0 = 20 m/s, 30 deg, 30 deg).
    **run_options
        Passed to :meth:`Simulator.run` (``p``, ``x0``, ``t_end``, ``dt``, ``progress``).

    Returns
    -------
    Trajectory
    """
    scenario = scenario or Scenario()
    model = HybridModel(scenario)
    settings = scenario.settings
    return Simulator(model, rtol=settings.rtol, atol=settings.atol).run(**run_options)
