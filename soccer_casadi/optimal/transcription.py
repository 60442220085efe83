"""Transcription of flight phases for optimisation: written-out RK4 single or multiple shooting.

The physics is the hybrid model's own phase right-hand side
(``HybridModel.phases[phase].rhs``); nothing is re-derived here. A flight is
split into *legs* with free durations (the phases are fixed, the durations are
decision variables): a leg ends where a boundary condition holds (an obstacle
plane, the goal line, the target). Each leg has ``N`` intervals of
``substeps`` classical RK4 steps (:mod:`soccer_casadi.model.runge_kutta`).
State components whose derivative is structurally zero in the phase (the spin
in flight while no component exerts a torque) are carried as constants
instead of shooting variables; the moment a component adds a torque they
become shooting states automatically.

Two transcriptions of the same RK4 steps, hence the same discrete optimum:

* :class:`SingleShooting` (the default): the kick and the leg durations are the
  only decision variables, the node states are rolled out from them. The NLP
  is built by :class:`~soccer_casadi.optimal.nlp.ScalarNLP`, with derivatives by
  the chain rule through one SX function per leg (cheap to build). A handful
  of variables, solved by CasADi's ``sqpmethod`` with the QP solver ``qrqp``
  and a limited-memory Hessian, has far less overhead per solve than IPOPT
  (bench/results/optimal.md).
* :class:`MultipleShooting`: the node states are decision variables too,
  tied by continuity constraints; solved by IPOPT by default.

Either takes ``solver="sqp"`` or ``solver="ipopt"``.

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

from soccer_casadi.model.casadi_lock import BUILD_LOCK
from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import NX, HybridModel
from soccer_casadi.model.runge_kutta import RK4, rk_step
from soccer_casadi.optimal.nlp import ScalarNLP
from soccer_casadi.model.params import ParameterError

#: IPOPT options that silence its banner and output.
QUIET_IPOPT = {"print_level": 0, "sb": "yes"}
#: NLP solvers a transcription can use: CasADi's SQP method (``sqpmethod`` + ``qrqp``) or IPOPT.
NLP_SOLVERS = ("sqp", "ipopt")
#: Hessians of the Lagrangian: exact (by AD) or limited-memory BFGS.
HESSIANS = ("limited-memory", "exact")
#: Convergence tolerances of the SQP method: primal (constraint residual, m or m/s)
#: and dual (stationarity of the objective, scaled to 1 at the initial guess).
#: 1e-8 is the dual residual the limited-memory Hessian reaches reliably (at 1e-9
#: it stalled at 1.2e-9 on a warm start, measured); IPOPT's default tol is 1e-8
#: too. Both solvers give one optimum to 1e-6 (tests/test_optimal_methods.py).
SQP_TOLERANCES = {"tol_pr": 1e-10, "tol_du": 1e-8}
#: Most RK4 steps per flight leg (N x substeps). Measured with ``soccer optimize target``: N = 200
#: (400 steps) builds and solves in 1.6 s, N = 1000 (2000 steps) in 45 s, N = 100000 does not finish.
MAX_STEPS_PER_LEG = 1000
#: Iteration limit of the SQP method (it converges in 5-15 iterations on the kick problems).
SQP_MAX_ITER = 100
#: Options that silence the SQP method and its QP solver.
QUIET_SQP = {
    "print_header": False,
    "print_iteration": False,
    "print_status": False,
    "qpsol_options": {"print_iter": False, "print_header": False, "print_info": False, "error_on_fail": False},
}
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
class Transcription:
    """What every transcription shares: RK4 steps per leg and the NLP solver.

    Attributes
    ----------
    N : int
        Intervals per leg (shooting intervals, or node spacing of the sampled states).
    substeps : int
        RK4 steps per interval. The default 5 x 2 takes ten RK4 steps per leg.
    solver : {"sqp", "ipopt"}
        CasADi's ``sqpmethod`` with the QP solver ``qrqp``, or IPOPT.
    hessian : {"limited-memory", "exact"}
        Hessian of the Lagrangian: BFGS updates (cheaper to build) or exact by AD.
    """

    N: int = 5
    substeps: int = 2
    solver: str = "sqp"
    hessian: str = "limited-memory"

    def __post_init__(self) -> None:
        name = type(self).__name__
        for field_name in ("N", "substeps"):
            value = getattr(self, field_name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"{name}.{field_name} must be an integer >= 1, got {value!r}")
        if self.N * self.substeps > MAX_STEPS_PER_LEG:
            raise ParameterError(
                f"{name}: N x substeps = {self.N} x {self.substeps} = {self.N * self.substeps} RK4 steps per leg is more "
                f"than {MAX_STEPS_PER_LEG} (the NLP grows super-linearly: 400 steps build and solve in 2 s, 2000 in 45 s, and "
                f"the default 5 x 2 is already accurate to millimetres); use N x substeps <= {MAX_STEPS_PER_LEG}"
            )
        if self.solver not in NLP_SOLVERS:
            raise ParameterError(f"{name}.solver must be one of {', '.join(NLP_SOLVERS)}, got {self.solver!r}")
        if self.hessian not in HESSIANS:
            raise ParameterError(f"{name}.hessian must be one of {', '.join(HESSIANS)}, got {self.hessian!r}")

    #: Expand the NLP into scalar expressions (SX) before solving.
    expand = True

    def problem(self):
        """An empty problem to formulate in (``casadi.Opti``, or :class:`~soccer_casadi.optimal.nlp.ScalarNLP`)."""
        raise NotImplementedError

    def legs(self, opti, dynamics: "PhaseDynamics", p, x_start, t_start, n_legs: int):
        """The legs of this transcription added to ``opti`` (made by :meth:`problem`)."""
        raise NotImplementedError

    def compile(self, opti, inputs: list, variables: list, outputs: list, verbose: bool, warm: bool) -> tuple:
        """``(function, multiplier count)``: ``function(*inputs, *variable guesses, multipliers)`` solves
        and returns ``(*outputs, multipliers, objective)``."""
        raise NotImplementedError

    def solver_setup(self, verbose: bool, warm: bool) -> tuple[str, dict, dict]:
        """``(plugin, nlpsol options, plugin options)`` for ``casadi.Opti.solver``.

        ``warm``: the solve starts from a previous primal-dual solution (IPOPT
        then gets its warm-start options; the SQP method needs none).
        """
        common = {"expand": self.expand, "print_time": verbose, "detect_simple_bounds": True, "calc_lam_p": False}
        if self.solver == "ipopt":
            ipopt = {} if verbose else dict(QUIET_IPOPT)
            if warm:
                ipopt.update(WARM_IPOPT)
            if self.hessian == "limited-memory":
                ipopt["hessian_approximation"] = "limited-memory"
            return "ipopt", common, ipopt
        sqp = {**common, **SQP_TOLERANCES, "max_iter": SQP_MAX_ITER, "qpsol": "qrqp", "error_on_fail": False}
        sqp["hessian_approximation"] = self.hessian
        if not verbose:
            sqp.update(QUIET_SQP)
        return "sqpmethod", sqp, {}

    def warm_matters(self) -> bool:
        """Whether a warm-started solve needs other solver options (a separately built solver)."""
        return self.solver == "ipopt"


@dataclass(frozen=True)
class SingleShooting(Transcription):
    """Written-out RK4 single shooting with free leg durations (the default).

    The node states are expressions of the kick and the durations, expanded
    into one scalar (SX) expression graph. See :class:`Transcription` for the
    attributes; the default solver is ``"sqp"``.
    """

    def problem(self) -> ScalarNLP:
        return ScalarNLP()

    def legs(self, opti: ScalarNLP, dynamics: "PhaseDynamics", p, x_start, t_start, n_legs: int) -> "SingleShootingLegs":
        return SingleShootingLegs(opti, dynamics, p, x_start, t_start, n_legs, self)

    def compile(self, opti: ScalarNLP, inputs: list, variables: list, outputs: list, verbose: bool, warm: bool) -> tuple:
        function = opti.compile(inputs, variables, outputs, *self.solver_setup(verbose, warm))
        return function, function.ng + function.nx


@dataclass(frozen=True)
class MultipleShooting(Transcription):
    """Written-out RK4 multiple shooting with free leg durations.

    Attributes
    ----------
    N, substeps : int
        Shooting intervals per leg, RK4 steps per interval. The default 5 x 2
        takes the same ten RK4 steps per leg as 10 x 1 (same answer) with half
        the shooting variables, so IPOPT's iterations are cheaper.
    expand : bool
        Expand the NLP into scalar expressions (SX) before solving. Building
        takes ~3x longer, each solve ~1.5x less; for one-off solves leave it
        off, for many solves of one structure turn it on
        (bench/results/optimal.md).
    solver : {"ipopt", "sqp"}
        Default IPOPT.
    hessian : {"exact", "limited-memory"}
        Default exact.
    """

    expand: bool = True
    solver: str = "ipopt"
    hessian: str = "exact"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.expand, bool):
            raise ParameterError(f"MultipleShooting.expand must be True or False, got {self.expand!r}")

    def problem(self) -> ca.Opti:
        return ca.Opti()

    def legs(self, opti: ca.Opti, dynamics: "PhaseDynamics", p, x_start, t_start, n_legs: int) -> "ShootingLegs":
        return ShootingLegs(opti, dynamics, p, x_start, t_start, n_legs, self)

    def compile(self, opti: ca.Opti, inputs: list, variables: list, outputs: list, verbose: bool, warm: bool) -> tuple:
        opti.solver(*self.solver_setup(verbose, warm))
        name = "solve_multiple_shooting"
        return opti.to_function(name, [*inputs, *variables, opti.lam_g], [*outputs, opti.lam_g, opti.f]), opti.ng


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
        #: Whether the motion depends on the constant states (the spin of a torque-free flight, through Magnus).
        self.constants_matter: bool = bool(ca.depends_on(xdot[list(self.moving)], x[list(self.constant)])) if self.constant else False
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

        #: ``(t0, xm, xc, p, h) -> xm after one RK4 step of length h``.
        self.rk4 = ca.Function("rk4", [t0, xm, xc, p, h], [rk_step(f, t0, xm, h, RK4)])
        self._interval_cache: dict[int, ca.Function] = {}
        self._leg_cache: dict[tuple, object] = {}

    def _leg_nodes(self, N: int, substeps: int, t, xm, xc, p, h) -> ca.SX:
        """Moving states (n_moving, N) after each of N intervals of ``substeps`` RK4 steps of length h."""
        columns = []
        for i in range(N * substeps):
            xm = self.rk4(t + i * h, xm, xc, p, h)
            if (i + 1) % substeps == 0:
                columns.append(xm)
        return ca.horzcat(*columns)

    def leg(self, N: int, substeps: int) -> ca.Function:
        """One leg as one SX function: ``(t0, xm, xc, p, h) -> nodes (n_moving, N)`` (h: the RK4 step)."""
        key = ("leg", N, substeps)
        if key not in self._leg_cache:
            inputs, nodes = self._leg_expression(N, substeps)
            self._leg_cache[key] = ca.Function(f"leg{N}x{substeps}", inputs, [nodes])
        return self._leg_cache[key]

    def leg_jacobian(self, N: int, substeps: int) -> ca.Function:
        """One leg and its Jacobian with respect to the launch state and the RK4 step, one SX function:
        ``(t0, xm, xc, p, h) -> (nodes (n_moving, N), d vec(nodes) / d (t0, xm, xc, h))``.
        """
        key = ("jacobian", N, substeps)
        if key not in self._leg_cache:
            inputs, nodes = self._leg_expression(N, substeps)
            t, xm, xc, _, h = inputs
            jacobian = ca.jacobian(ca.vec(nodes), ca.vertcat(t, xm, xc, h))
            self._leg_cache[key] = ca.Function(f"leg{N}x{substeps}_jacobian", inputs, [nodes, jacobian])
        return self._leg_cache[key]

    def _leg_expression(self, N: int, substeps: int) -> tuple[list, ca.SX]:
        """Symbols ``[t0, xm, xc, p, h]`` and the leg's nodes as one SX expression."""
        key = ("expression", N, substeps)
        if key not in self._leg_cache:
            t, h = ca.SX.sym("t"), ca.SX.sym("h")
            xm, xc, p = ca.SX.sym("xm", len(self.moving)), ca.SX.sym("xc", len(self.constant)), ca.SX.sym("p", self.n_p)
            self._leg_cache[key] = ([t, xm, xc, p, h], self._leg_nodes(N, substeps, t, xm, xc, p, h))
        return self._leg_cache[key]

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

    def rollout(self, x0: np.ndarray, p: np.ndarray, t0: float, duration: float, method: "Transcription") -> np.ndarray:
        """Node states (9, N+1) of one leg from ``x0`` (numeric, for initial guesses and sampling)."""
        xm, xc = self.split(x0)
        nodes = np.repeat(np.asarray(x0, float).reshape(NX, 1), method.N + 1, axis=1)
        h = duration / (method.N * method.substeps)
        nodes[list(self.moving), 1:] = np.asarray(self.leg(method.N, method.substeps)(t0, xm, xc, p, h))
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
    method : Transcription
    """

    def __init__(self, opti: ca.Opti, dynamics: PhaseDynamics, p, x_start, t_start, n_legs: int, method: Transcription) -> None:
        self.dynamics = dynamics
        self.method = method
        constant = list(dynamics.constant)
        self.constant_values = x_start[constant] if constant else type(x_start)(0, 1)
        self.durations = opti.variable(n_legs)
        #: Moving-state nodes (n_moving, N+1) of each leg.
        self.nodes: list = []
        #: The legs' decision variables, in the order the solver takes their initial guesses.
        self.variables: list = [self.durations]
        self._transcribe(opti, p, x_start[list(dynamics.moving)], t_start)

    def _transcribe(self, opti: ca.Opti, p, start, t_start) -> None:
        """Multiple shooting: the nodes are decision variables tied by RK4 continuity constraints."""
        N = self.method.N
        self.nodes = [opti.variable(len(self.dynamics.moving), N + 1) for _ in range(self.durations.numel())]
        self.variables += self.nodes
        step = self.dynamics.interval(self.method.substeps).map(N)
        t0, previous_end = t_start, start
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


class SingleShootingLegs(ShootingLegs):
    """Consecutive flight legs with free durations whose node states are RK4 expressions.

    Same parameters and interface as :class:`ShootingLegs`; the only decision
    variables are the durations. ``heights()`` leaves out the first node (the
    launch point, fixed by the problem) and the last (the end of the flight,
    which each problem constrains itself): as constraints they would not
    depend on the variables, or duplicate a problem's own constraint there,
    which leaves the SQP method's QPs degenerate.
    """

    def _transcribe(self, opti: ScalarNLP, p, start, t_start) -> None:
        """Single shooting: the nodes are states rolled out by RK4 from the launch state and the durations."""
        # Constant states the motion does not depend on (the spin held at zero) are passed on without
        # derivatives, so the sensitivities carry no directions for them.
        inert = self.constant_values if not self.dynamics.constants_matter else type(start)(0, 1)
        active = self.constant_values if self.dynamics.constants_matter else type(start)(0, 1)
        inputs = ca.vertcat(start, active, self.durations, t_start)
        shape = (len(self.dynamics.moving), self.method.N + 1)
        self.nodes = opti.dependent(shape, self.durations.numel(), inputs, ca.vertcat(p, inert), self._rollout)

    def _rollout(self, q: ca.MX, dq: ca.MX | None, fixed: ca.MX) -> tuple[ca.MX, ca.MX | None]:
        """Node states of every leg stacked column by column, and (if ``dq`` is given) their derivatives.

        ``q`` = (launch state, constant states that matter, durations, start time), ``fixed`` =
        (model parameters, constant states that do not matter).
        """
        nm, legs = len(self.dynamics.moving), self.durations.numel()
        nc = len(self.dynamics.constant) if self.dynamics.constants_matter else 0
        N, substeps = self.method.N, self.method.substeps
        p = fixed[0 : self.dynamics.n_p]
        state, t = q[0:nm], q[-1]
        xc = q[nm : nm + nc] if nc else fixed[self.dynamics.n_p :]
        values, derivatives = [], []
        if dq is None:
            run = self.dynamics.leg(N, substeps)
            for k in range(legs):
                h = q[nm + nc + k] / (N * substeps)
                nodes = run(t, state, xc, p, h)
                values += [state, ca.vec(nodes)]
                state, t = nodes[:, -1], t + q[nm + nc + k]
            return ca.vertcat(*values), None
        run = self.dynamics.leg_jacobian(N, substeps)
        d_state, d_t = dq[0:nm, :], dq[-1, :]
        d_xc = dq[nm : nm + nc, :] if nc else ca.MX(len(self.dynamics.constant), dq.size2())
        for k in range(legs):
            h, d_h = q[nm + nc + k] / (N * substeps), dq[nm + nc + k, :] / (N * substeps)
            nodes, jacobian = run(t, state, xc, p, h)
            d_nodes = ca.mtimes(jacobian, ca.vertcat(d_t, d_state, d_xc, d_h))
            values += [state, ca.vec(nodes)]
            derivatives += [d_state, d_nodes]
            state, d_state = nodes[:, -1], d_nodes[-nm:, :]
            t, d_t = t + q[nm + nc + k], d_t + dq[nm + nc + k, :]
        return ca.vertcat(*values), ca.vertcat(*derivatives)

    def heights(self) -> ca.MX:
        """Height y of the nodes after the launch and before the end of the last leg (m)."""
        row = self.dynamics.moving.index(1)
        inner = [ca.vec(X[row, 1:]) for X in self.nodes]
        return ca.vertcat(*inner)[:-1]


def rollout_legs(dynamics: PhaseDynamics, method: Transcription, x0, p, durations) -> list[np.ndarray]:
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
    n_variables : int
        How many of the leading outputs are decision variables (their values
        are the initial guess of a warm start).
    """

    function: ca.Function
    nx: int
    ng: int
    build_time_s: float
    n_variables: int = 0

    def solve(self, arguments: list, fresh: bool) -> tuple[list | None, SolverReport]:
        """Solve once: the outputs (None if the model functions gave NaN or Inf at an iterate) and the report.

        ``fresh``: the build time counts in the report. An iterate where the
        model functions are not finite (a step far outside the flight envelope)
        ends the solve as failed, status ``Evaluation_Failed``.
        """
        began = time.perf_counter()
        build_time = self.build_time_s if fresh else 0.0
        try:
            out = self.function(*arguments)
        except RuntimeError as error:
            if "Evaluation failed" not in str(error):
                raise
            return None, SolverReport("Evaluation_Failed", False, -1, time.perf_counter() - began, build_time)
        elapsed = time.perf_counter() - began
        stats = self.function.stats()
        report = SolverReport(
            str(stats.get("return_status", "unknown")),
            bool(stats.get("success", False)),
            int(stats.get("iter_count", -1)),
            elapsed,
            build_time,
        )
        return out, report

    def call(self, arguments: list, fresh: bool) -> tuple[list, SolverReport]:
        """Solve once: the outputs and the solver's report (``fresh``: the build time counts).

        A failed evaluation (:meth:`solve`) gives the initial guess as outputs.
        """
        out, report = self.solve(arguments, fresh)
        if out is None:
            guess = [*arguments[len(arguments) - self.n_variables - 1 : -1]]
            out = [ca.DM(v) for v in guess] + [ca.DM.nan(self.function.size_out(k)) for k in range(len(guess), self.function.n_out())]
        return out, report


def compiled(key: tuple, build: Callable[[], CompiledSolver]) -> tuple[CompiledSolver, bool]:
    """The cached solver for ``key`` (built with ``build()`` the first time) and whether it was built now."""
    with BUILD_LOCK:
        fresh = key not in _SOLVERS
        if fresh:
            _SOLVERS[key] = build()
        return _SOLVERS[key], fresh


def clear_cache() -> None:
    """Forget every built solver (the next solve builds again)."""
    _SOLVERS.clear()
