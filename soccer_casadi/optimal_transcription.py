"""Transcription of flight phases for optimisation: written-out RK4 multiple shooting.

The physics is the hybrid model's own phase right-hand side
(``HybridModel.phases[phase].rhs``); nothing is re-derived here. A flight is
split into *legs* with free durations (the phases are fixed, the durations are
decision variables): a leg ends where a boundary condition holds (an obstacle
plane, the goal line, the target). Each leg has ``N`` shooting intervals of
``substeps`` classical RK4 steps. State components whose derivative is
structurally zero in the phase (the spin in flight while no component exerts a
torque) are carried as constants instead of shooting variables; the moment a
component adds a torque they become shooting states automatically.

Built solvers are cached by the structure of the problem (the serialised
right-hand side plus the problem's shape), so a second problem of the same
shape with other numbers reuses the solver.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from .components import Phase
from .hybrid import NX, HybridModel
from .params import ParameterError

#: IPOPT options that silence its banner and output.
QUIET_IPOPT = {"print_level": 0, "sb": "yes"}
#: IPOPT options for a warm start from a previous primal-dual solution.
WARM_IPOPT = {
    "warm_start_init_point": "yes",
    "mu_init": 1e-6,
    "warm_start_bound_push": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
}


@dataclass(frozen=True)
class MultipleShooting:
    """Written-out RK4 multiple shooting with free leg durations.

    Attributes
    ----------
    N : int
        Shooting intervals per leg.
    substeps : int
        RK4 steps per shooting interval. The default 5 x 2 takes the same ten
        RK4 steps per leg as 10 x 1 (same answer) with half the shooting
        variables, so IPOPT's iterations are cheaper.
    expand : bool
        Expand the NLP into scalar expressions (SX) before IPOPT. Building
        takes ~3x longer, each solve ~1.5x less; for one-off solves leave it
        off, for many solves of one structure turn it on
        (bench/results/optimal.md).
    """

    N: int = 5
    substeps: int = 2
    expand: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.expand, bool):
            raise ParameterError(f"MultipleShooting.expand must be True or False, got {self.expand!r}")
        for name in ("N", "substeps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"MultipleShooting.{name} must be an integer >= 1, got {value!r}")


class PhaseDynamics:
    """One phase's right-hand side as RK4 steps over its moving states.

    Parameters
    ----------
    model : HybridModel
    phase : Phase
        The phase whose ``rhs`` is used (FLIGHT or KICK).
    zero_spin : bool
        Hold the spin at zero (for problems without spin). Done only when
        w = 0 is invariant (dw/dt vanishes at w = 0, so an unspun ball never
        starts spinning); the Magnus terms then drop out of the expressions
        exactly instead of being integrated as zeros.
    scaled_forces : sequence of str
        Names of component forces (``"drag"``, ``"magnus"``) multiplied by a
        scale factor appended to the parameter vector (1 is the model as it is).
    """

    def __init__(
        self, model: HybridModel, phase: Phase = Phase.FLIGHT, zero_spin: bool = False, scaled_forces: Sequence[str] = ()
    ) -> None:
        self.model = model
        self.phase = phase
        self.scaled_forces = tuple(scaled_forces)
        phase_model = model.phases[phase]
        unknown = [name for name in self.scaled_forces if name not in model.force_names]
        if unknown:
            raise ParameterError(
                f"no force {', '.join(unknown)} in this model to scale; it has: {', '.join(model.force_names)}"
            )
        t, x, p_model = ca.SX.sym("t"), ca.SX.sym("x", NX), ca.SX.sym("p", model.p.numel())
        scales = ca.SX.sym("scale", len(self.scaled_forces))
        p = ca.vertcat(p_model, scales)
        #: Length of the parameter vector: the model's, then one scale factor per scaled force.
        self.n_p = p.numel()
        xdot = phase_model.rhs(t, x, p_model)
        if self.scaled_forces:
            forces = dict(zip(model.force_names, phase_model.forces(t, x, p_model)))
            mass = p_model[model.layout.index("mass")]
            extra = sum(((scales[k] - 1) * forces[name] for k, name in enumerate(self.scaled_forces)), ca.SX.zeros(3))
            xdot = xdot + ca.vertcat(ca.SX.zeros(3), extra / mass, ca.SX.zeros(3))
        #: Whether the spin (x[6:9]) acts on the motion in this phase.
        self.spin_matters: bool = bool(ca.depends_on(xdot[0:6], x[6:9]))
        #: Whether the spin is held at zero: asked for, and w = 0 is invariant (dw/dt = 0 there).
        self.zero_spin = False
        if zero_spin:
            without_spin = ca.substitute(xdot, x[6:9], ca.SX.zeros(3))
            if all(without_spin[i].is_zero() for i in range(6, 9)):
                xdot = ca.substitute(xdot, x[6:9], ca.SX.zeros(3))
                self.zero_spin = True
        xdot = ca.cse(xdot)
        rhs = ca.Function(f"rhs_{phase.name.lower()}", [t, x, p], [xdot])
        #: ``(t, x, p) -> dx/dt`` as transcribed (spin held, forces scaled).
        self.rhs = rhs
        #: Whether dx/dt does not depend on the time (no wind table).
        self.autonomous: bool = not bool(ca.depends_on(xdot, t))
        #: Indices of the states that change in this phase.
        self.moving: tuple[int, ...] = tuple(i for i in range(NX) if not xdot[i].is_zero())
        #: Indices of the states that stay constant in this phase.
        self.constant: tuple[int, ...] = tuple(i for i in range(NX) if i not in self.moving)
        self.signature: str = rhs.serialize()
        nm, nc = len(self.moving), len(self.constant)
        xm, xc, h, t0 = ca.SX.sym("xm", nm), ca.SX.sym("xc", nc), ca.SX.sym("h"), ca.SX.sym("t0")

        def full(moving: ca.SX) -> ca.SX:
            parts = [None] * NX
            for k, i in enumerate(self.moving):
                parts[i] = moving[k]
            for k, i in enumerate(self.constant):
                parts[i] = xc[k]
            return ca.vertcat(*parts)

        def f(tau: ca.SX, moving: ca.SX) -> ca.SX:
            return rhs(tau, full(moving), p)[list(self.moving)]

        k1 = f(t0, xm)
        k2 = f(t0 + h / 2, xm + h / 2 * k1)
        k3 = f(t0 + h / 2, xm + h / 2 * k2)
        k4 = f(t0 + h, xm + h * k3)
        #: ``(t0, xm, xc, p, h) -> xm after one RK4 step of length h``.
        self.rk4 = ca.Function("rk4", [t0, xm, xc, p, h], [xm + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
        self._interval_cache: dict[int, ca.Function] = {}

    def interval(self, substeps: int) -> ca.Function:
        """``(t0, xm, xc, p, H) -> xm`` after ``substeps`` RK4 steps over H."""
        if substeps not in self._interval_cache:
            t0, H = ca.SX.sym("t0"), ca.SX.sym("H")
            xm = ca.SX.sym("xm", len(self.moving))
            xc = ca.SX.sym("xc", len(self.constant))
            p = ca.SX.sym("p", self.n_p)
            h = H / substeps
            state = xm
            for k in range(substeps):
                state = self.rk4(t0 + k * h, state, xc, p, h)
            self._interval_cache[substeps] = ca.Function(f"interval{substeps}", [t0, xm, xc, p, H], [state])
        return self._interval_cache[substeps]

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A full state (9,) as (moving, constant) parts."""
        x = np.asarray(x, dtype=float).reshape(-1)
        return x[list(self.moving)], x[list(self.constant)]

    def rollout(self, x0: np.ndarray, p: np.ndarray, t0: float, duration: float, method: MultipleShooting) -> np.ndarray:
        """Node states (9, N+1) of one leg from ``x0`` (numeric, for initial guesses and sampling)."""
        step = self.interval(method.substeps)
        xm, xc = self.split(x0)
        nodes = np.zeros((NX, method.N + 1))
        nodes[:, 0] = x0
        H = duration / method.N
        for k in range(method.N):
            xm = np.asarray(step(t0 + k * H, xm, xc, p, H)).reshape(-1)
            nodes[list(self.moving), k + 1] = xm
            nodes[list(self.constant), k + 1] = xc
        return nodes


class ShootingLegs:
    """Consecutive flight legs with free durations, added to an Opti problem.

    Parameters
    ----------
    opti : casadi.Opti
    dynamics : PhaseDynamics
    p : casadi.MX
        Model parameter vector (an Opti parameter or expression).
    x_start : casadi.MX
        Full state (9,) at the start of the first leg.
    t_start : float or casadi.MX
        Time at the start of the first leg (s).
    n_legs : int
    method : MultipleShooting
    """

    def __init__(self, opti: ca.Opti, dynamics: PhaseDynamics, p, x_start, t_start, n_legs: int, method: MultipleShooting) -> None:
        self.dynamics = dynamics
        self.method = method
        N = method.N
        moving, constant = list(dynamics.moving), list(dynamics.constant)
        self.constant_values = x_start[constant] if constant else ca.MX(0, 1)
        self.durations = opti.variable(n_legs)
        self.nodes = [opti.variable(len(moving), N + 1) for _ in range(n_legs)]
        step = dynamics.interval(method.substeps).map(N)
        t0 = t_start
        previous_end = x_start[moving]
        for k, X in enumerate(self.nodes):
            H = self.durations[k] / N
            times = t0 + H * ca.DM(np.arange(N)).T
            opti.subject_to(X[:, 0] == previous_end)
            opti.subject_to(X[:, 1:] == step(times, X[:, :-1], ca.repmat(self.constant_values, 1, N), p, H))
            previous_end = X[:, -1]
            t0 = t0 + self.durations[k]

    def end_state(self, leg: int) -> ca.MX:
        """Full state (9,) at the end of leg ``leg``."""
        return self.full_state(self.nodes[leg][:, -1])

    def full_state(self, moving) -> ca.MX:
        """Full state (9,) from the moving states, the constant ones filled in."""
        parts = [None] * NX
        for k, i in enumerate(self.dynamics.moving):
            parts[i] = moving[k]
        for k, i in enumerate(self.dynamics.constant):
            parts[i] = self.constant_values[k]
        return ca.vertcat(*parts)

    def heights(self) -> ca.MX:
        """Height y of every node of every leg (m)."""
        row = self.dynamics.moving.index(1)
        return ca.vertcat(*[ca.vec(X[row, :]) for X in self.nodes])



def rollout_legs(dynamics: PhaseDynamics, method: MultipleShooting, x0, p, durations) -> list[np.ndarray]:
    """Moving-state nodes (n_moving, N+1) of consecutive legs rolled out from ``x0`` with RK4."""
    nodes, x, t = [], np.asarray(x0, float), 0.0
    for duration in durations:
        full = dynamics.rollout(x, p, t, float(duration), method)
        nodes.append(full[list(dynamics.moving), :])
        x, t = full[:, -1], t + float(duration)
    return nodes


@dataclass(frozen=True)
class SolverReport:
    """What IPOPT said.

    Attributes
    ----------
    status : str
        IPOPT's return status (``Solve_Succeeded``, ``Infeasible_Problem_Detected``, ...).
    success : bool
    iterations : int
    time_s : float
        Wall-clock time of the solve (s), building excluded.
    build_time_s : float
        Time spent building the solver (s); 0 when it came from the cache.
    """

    status: str
    success: bool
    iterations: int
    time_s: float
    build_time_s: float = 0.0

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "time_s": self.time_s,
            "build_time_s": self.build_time_s,
        }


#: Built solver functions, keyed by problem structure.
_SOLVERS: dict[tuple, "CompiledSolver"] = {}


@dataclass
class CompiledSolver:
    """An Opti problem turned into a casadi Function ``(params, x_init, lam_init) -> results``.

    Attributes
    ----------
    function : casadi.Function
        Outputs: the full primal vector, the constraint multipliers, the
        objective, then the problem's named outputs.
    nx, ng : int
        Number of primal variables and of constraints.
    build_time_s : float
    """

    function: ca.Function
    nx: int
    ng: int
    build_time_s: float

    def call(self, arguments: list, fresh: bool) -> tuple[list, SolverReport]:
        """Solve once: the outputs and IPOPT's report (``fresh``: the build time counts)."""
        began = time.perf_counter()
        out = self.function(*arguments)
        elapsed = time.perf_counter() - began
        stats = self.function.stats()
        report = SolverReport(
            str(stats.get("return_status", "unknown")),
            bool(stats.get("success", False)),
            int(stats.get("iter_count", -1)),
            elapsed,
            self.build_time_s if fresh else 0.0,
        )
        return out, report


def compiled(key: tuple, build: Callable[[], CompiledSolver]) -> tuple[CompiledSolver, bool]:
    """The cached solver for ``key`` (built with ``build()`` the first time) and whether it was built now."""
    fresh = key not in _SOLVERS
    if fresh:
        _SOLVERS[key] = build()
    return _SOLVERS[key], fresh


def clear_cache() -> None:
    """Forget every built solver (the next solve builds again)."""
    _SOLVERS.clear()
