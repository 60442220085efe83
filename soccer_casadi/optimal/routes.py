"""Optimal kicks through the ground phases: ground passes, bouncing passes, kicks that stop at a spot.

A *route* says how the ball gets to its goal:

* ``ground``: it arrives rolling, however it left the foot: launched level or
  downward it skids, then rolls; launched rising it may land (and bounce) and
  roll into the target. Its touchdown count is free, and the cheapest over the
  counts tried is the answer (a chip that lands and rolls is a ground pass as well
  as a bouncing one);
* ``bounce``: it touches down at least once (exactly ``bounces`` times if
  given) before the arrival;
* ``air``: no touchdown before the arrival, which it reaches in flight.

The goal is the target point at a given arrival time, or the spot where the
ball comes to rest (``stop_at``). :class:`RouteProblem` finds the kick with the
least launch speed along one mode sequence: initial guesses from the batch
kernel over a coarse grid of kicks (:mod:`soccer_casadi.optimal.guesses`,
fewest touchdowns first), the mode sequence of each guess from its exact-event
simulation (:mod:`soccer_casadi.optimal.modes`), single shooting through that
fixed sequence with free leg durations
(:mod:`soccer_casadi.optimal.hybrid_shooting`) solved by CasADi's SQP method
(IPOPT where it fails); the answer is the cheapest verified optimum over the
touchdown counts of the guesses (one verified guess per count; ``bounces``
asks for one count). The guesses are the :data:`GUESSES_PER_ROUTE` of fewest
touchdowns: kicks that skip along the turf in many low hops, cheaper still
(on grass 13.4 m/s with 8 hops to (20, 0, -5) m at 2.5 s by a fine batch grid,
against the skid's 14.75 m/s), are not searched. Each optimum is re-simulated with the exact-event
simulator: ``verified`` checks the same mode sequence (legs shorter than
:data:`~soccer_casadi.optimal.modes.SHORTEST_LEG` aside), the target within
:data:`VERIFY_TOLERANCE` at the arrival time (or the rest spot), and the
arrival speed. :func:`solve_route` with ``route="auto"`` tries the three and
returns the cheapest feasible one.

Decision variables: the launch speed v0 (m/s), the angles theta and beta
(degrees, the launch map's units), the spin (rad/s, free within
``KickBounds.max_spin``, else held at zero) and the leg durations (s). The
kick is the launch state (no kick phase): ``soccer simulate --v0 --theta
--beta --spin`` reproduces it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from soccer_casadi.model.casadi_lock import BUILD_LOCK
from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.params import ParameterError, Scenario
from soccer_casadi.optimal.guesses import SPEED_STEP, GridResult, best_guesses, kick_grid, run_grid
from soccer_casadi.optimal.hybrid_shooting import SURFACE_TOLERANCE, HybridShooting, LegPlan, plan_legs, refined
from soccer_casadi.optimal.modes import Leg, labels, mode_sequence, signature, significant
from soccer_casadi.optimal.problem import KickBounds, _check_point, position_at
from soccer_casadi.optimal.transcription import QUIET_IPOPT, QUIET_SQP, SQP_MAX_ITER, SolverReport
from soccer_casadi.simulation.simulator import Simulator
from soccer_casadi.simulation.trajectory import Trajectory

ROUTES = ("ground", "bounce", "air")
#: The re-simulated target (or rest spot) must lie this close (m): the issue's 1 cm.
VERIFY_TOLERANCE = 0.01
#: Guesses tried per route, fewest touchdowns first (:func:`~soccer_casadi.optimal.guesses.best_guesses`);
#: the cheapest verified one over their touchdown counts is the answer.
GUESSES_PER_ROUTE = 4
#: Longest leg considered (s).
MAX_LEG = 60.0
#: Convergence tolerances of the SQP method: primal (the guards and the goal, m) as the flight problems';
#: the dual one looser, 1e-6, because the limited-memory Hessian stalls at 4e-7 on the ground pass
#: (measured; the primal residual was 1e-14 there).
ROUTE_SQP_TOLERANCES = {"tol_pr": 1e-10, "tol_du": 1e-6}
#: Iteration limit of the IPOPT fallback (it took 47-117 on the bouncing pass of the tests, measured).
IPOPT_MAX_ITER = 300
#: Largest move of the goal (m) per step of the continuation from a cold start, and the most steps.
CONTINUATION_STEP = 0.5
MAX_CONTINUATION_STEPS = 8
#: Constraint rows with a gradient below this (in their units per unit of the variables) are not scaled.
ROW_GRADIENT_FLOOR = 1e-8
#: Scales of the variables: the angles (degrees) and the spin (rad/s); the launch speed is scaled by its
#: start value, each duration by its own, at least DURATION_SCALE_FLOOR (s).
ANGLE_SPIN_SCALE = 10.0
DURATION_SCALE_FLOOR = 1e-4
#: Re-solves with more RK4 steps where the optimum's legs are longer than the guess's.
REFINEMENTS = 2
#: Speeds above the bound by this much (m/s) still hold it in the re-simulation (the RK4 transcription's error).
SPEED_TOLERANCE = 1e-3


def touchdown_count(legs: Sequence[Leg]) -> int:
    """Touchdowns before the arrival: :func:`~soccer_casadi.optimal.modes.significant` flight legs that end at a guard."""
    return sum(1 for leg in significant(legs) if leg.phase == Phase.FLIGHT and leg.guard is not None)


def follows_route(legs: Sequence[Leg], route: str, bounces: int | None, to_rest: bool) -> bool:
    """Whether a mode sequence is the route (with ``bounces`` touchdowns, if given), legs under 1 ms aside."""
    touchdowns = touchdown_count(legs)
    legs = significant(legs)
    last = legs[-1].phase
    if route == "ground":
        return to_rest or last == Phase.ROLL
    if route == "bounce":
        return touchdowns >= 1 if bounces is None else touchdowns == bounces
    return touchdowns == 0 and last == Phase.FLIGHT and not to_rest


@dataclass
class RouteSolution:
    """A routed kick, its transcription's answer and its exact re-simulation.

    Attributes
    ----------
    route : str
    kick : numpy.ndarray
        (v0 m/s, theta deg, beta deg, spin rad/s x 3).
    durations : numpy.ndarray
        Leg durations (s).
    legs : list of Leg
        The planned mode sequence.
    solver : SolverReport
    arrival_time : float
        Time of the arrival (s): the asked one, or when the ball comes to rest.
    arrival_state : numpy.ndarray
        The transcription's state (9,) at the arrival.
    jacobian : callable
        Computes :attr:`sensitivity` (when first asked for: a warm re-solve in a loop need not pay for it).
    nodes : numpy.ndarray
        (9, M) every node state of the transcription; ``node_times`` their times (s).
    verified : dict
    trajectory : Trajectory or None
    notes : list of str
    """

    route: str
    kick: np.ndarray
    durations: np.ndarray
    legs: list[Leg]
    solver: SolverReport
    arrival_time: float
    arrival_state: np.ndarray
    jacobian: Callable[[], np.ndarray] = field(repr=False)
    nodes: np.ndarray
    node_times: np.ndarray
    verified: dict = field(default_factory=dict)
    trajectory: Trajectory | None = None
    notes: list[str] = field(default_factory=list)
    tried: list[dict] = field(default_factory=list)
    raw: dict = field(default_factory=dict, repr=False)

    @cached_property
    def sensitivity(self) -> np.ndarray:
        """(3, 6) d(arrival point) / d(kick) of the transcription at the optimum, the leg durations
        following the guards (m per m/s, m per degree, m per rad/s)."""
        return self.jacobian()

    @property
    def feasible(self) -> bool:
        """The solver converged and every check holds in the re-simulation."""
        return self.solver.success and bool(self.verified) and all(v["holds"] for v in self.verified.values())

    @property
    def cost(self) -> float:
        """Launch speed (m/s), the objective."""
        return float(self.kick[0])

    def kick_dict(self) -> dict:
        """The kick as the CLI prints it: v0 (m/s), theta and beta (degrees), spin (rad/s)."""
        return {"v0": float(self.kick[0]), "theta": float(self.kick[1]), "beta": float(self.kick[2]),
                "spin": [float(w) for w in self.kick[3:6]]}

    def as_dict(self) -> dict:
        """JSON-ready form."""
        events = [] if self.trajectory is None else [e.as_dict() for e in self.trajectory.events]
        return {
            "kick": self.kick_dict(),
            "route": self.route,
            "modes": labels(self.legs),
            "legs": [float(d) for d in self.durations],
            "flight_time": self.arrival_time,
            "arrival_time": self.arrival_time,
            "arrival": {"position": [float(v) for v in self.arrival_state[0:3]],
                        "speed": float(np.linalg.norm(self.arrival_state[3:6]))},
            "objective": {"name": "speed", "value": self.cost},
            "feasible": self.feasible,
            "verified": self.verified,
            "events": events,
            "sensitivity": {
                "of": "arrival position x, y, z (m)",
                "to": ["v0 (m/s)", "theta (deg)", "beta (deg)", "spin_x (rad/s)", "spin_y (rad/s)", "spin_z (rad/s)"],
                "jacobian": [[float(v) for v in row] for row in self.sensitivity],
            },
            "solver": self.solver.as_dict(),
            "tried": self.tried,
            "notes": self.notes,
        }


def _check(holds: bool, **values) -> dict:
    return {"holds": bool(holds), **{k: (float(v) if isinstance(v, (int, float, np.floating)) else v) for k, v in values.items()}}


@dataclass
class _Solver:
    """A built NLP of one plan: its SQP solver, and IPOPT and the sensitivity built when first needed."""

    shooting: HybridShooting
    nlp: dict
    sqp: ca.Function
    jacobian: ca.Function
    lbg: np.ndarray
    ubg: np.ndarray
    build_time_s: float
    _ipopt: ca.Function | None = None

    @property
    def ipopt(self) -> ca.Function:
        """IPOPT on the same NLP (limited-memory Hessian), for where the SQP method fails."""
        if self._ipopt is None:
            options = {"print_time": False, "show_eval_warnings": False, "ipopt": {**QUIET_IPOPT, "hessian_approximation": "limited-memory", "max_iter": IPOPT_MAX_ITER}}
            self._ipopt = ca.nlpsol("route_ipopt", "ipopt", self.nlp, options)
        return self._ipopt


def _sensitivity(model: HybridModel, plan: tuple[LegPlan, ...], to_rest: bool) -> ca.Function:
    """``(kick, durations, position, p) -> d(arrival point) / d(kick)`` (3, 6) along ``plan``: the implicit
    function theorem on the legs' equations, the durations following the guards (and the fixed arrival
    time unless ``to_rest``). Built once per scenario, plan and goal kind.
    """
    key = (model.scenario, plan, to_rest)
    with BUILD_LOCK:
        if key not in _SENSITIVITIES:
            shooting = HybridShooting(model, plan)
            kick, d = ca.SX.sym("kick", 6), ca.SX.sym("d", shooting.n_legs)
            position, p = ca.SX.sym("position", 3), ca.SX.sym("p", model.p.numel())
            x_end, guards_end = shooting.rollout(kick, d, position, p)[0:2]
            equations = guards_end if to_rest else ca.vertcat(guards_end, ca.sum1(d))
            d_kick = -ca.solve(ca.jacobian(equations, d), ca.jacobian(equations, kick))
            jacobian = ca.jacobian(x_end[0:3], kick) + ca.mtimes(ca.jacobian(x_end[0:3], d), d_kick)
            _SENSITIVITIES[key] = ca.Function("route_sensitivity", [kick, d, position, p], [jacobian])
        return _SENSITIVITIES[key]


_SOLVERS: dict[tuple, _Solver] = {}
_SENSITIVITIES: dict[tuple, ca.Function] = {}


class RouteProblem:
    """The kick with the least launch speed that reaches a goal along a route.

    Parameters
    ----------
    scenario : Scenario
        Ball, air and a ground (not ``none``); its kick's position is the start, its speed and
        angles are decided here. No kick phase (the kick is the launch state).
    route : {"ground", "bounce", "air"}
    target : sequence of float, optional
        (X, Y, Z) the ball's centre reaches at ``arrival_time`` (m).
    arrival_time : float, optional
        T (s) from the kick.
    stop_at : sequence of float, optional
        (X, Z): where the ball must come to rest (m), instead of a target and a time.
    bounces : int, optional
        Exact number of touchdowns before the arrival (route ``bounce``).
    arrive_speed : float, optional
        Upper bound on the speed at the arrival (m/s).
    bounds : KickBounds, optional
    """

    def __init__(
        self,
        scenario: Scenario,
        route: str,
        target: Sequence[float] | None = None,
        arrival_time: float | None = None,
        stop_at: Sequence[float] | None = None,
        bounces: int | None = None,
        arrive_speed: float | None = None,
        bounds: KickBounds | None = None,
    ) -> None:
        if route not in ROUTES:
            raise ParameterError(f"route must be one of {', '.join(ROUTES)} (or auto), got {route!r}")
        if not scenario.ground.enabled and route != "air":
            raise ParameterError(f"route {route} needs a ground (--ground grass, turf or rigid), not none")
        if scenario.kick.duration > 0:
            raise ParameterError("routes launch the ball with the kick's speed: set the kick duration to 0")
        if bounces is not None:
            if route != "bounce":
                raise ParameterError(f"bounces apply to the bounce route, not to {route}")
            if isinstance(bounces, bool) or int(bounces) != bounces or bounces < 1:
                raise ParameterError(f"bounces must be an integer >= 1, got {bounces!r}")
            bounces = int(bounces)
        if (stop_at is None) == (target is None):
            raise ParameterError("give a target and an arrival time, or a spot to stop at, not both")
        if stop_at is not None:
            if route == "air":
                raise ParameterError("a ball that comes to rest has landed: route air cannot stop at a spot")
            spot = _check_point("stop-at spot", stop_at, 2)
            self.goal = np.array([spot[0], 0.0, spot[1]])
            self.arrival_time = None
        else:
            self.goal = _check_point("target", target)
            if self.goal[1] < 0:
                raise ParameterError(f"target y = {self.goal[1]:g} m is below the ground (y >= 0 at the ball's resting height)")
            if arrival_time is None or not (math.isfinite(arrival_time) and arrival_time > 0):
                raise ParameterError(f"arrival time must be > 0 s, got {arrival_time!r}")
            self.arrival_time = float(arrival_time)
        if arrive_speed is not None and not (math.isfinite(arrive_speed) and arrive_speed >= 0):
            raise ParameterError(f"arrive speed must be >= 0 m/s, got {arrive_speed!r}")
        self.scenario = scenario
        self.route = route
        self.bounces = bounces
        self.arrive_speed = arrive_speed
        self.bounds = bounds or KickBounds()
        self.model = HybridModel(scenario)
        self.p = self.model.layout.values()
        self.start = np.asarray(scenario.kick.position, float)
        if np.hypot(*(self.goal - self.start)[[0, 2]]) < 0.1:
            raise ParameterError("the goal lies at the ball: give a target or spot at least 0.1 m away")
        self._simulator: Simulator | None = None

    # -- guesses -----------------------------------------------------------
    @property
    def to_rest(self) -> bool:
        """Whether the goal is the rest spot."""
        return self.arrival_time is None

    def _aim(self) -> float:
        d = self.goal - self.start
        return math.degrees(math.atan2(-d[2], d[0]))

    def _admissible(self, grid: GridResult) -> np.ndarray:
        ok = np.ones(len(grid.kicks), bool)
        if self.route == "ground":
            if not self.to_rest:
                ok &= grid.arrival_phase == int(Phase.ROLL)
        elif self.route == "bounce":
            ok &= grid.touchdowns >= 1 if self.bounces is None else grid.touchdowns == self.bounces
        else:
            ok &= (grid.touchdowns == 0) & (grid.arrival_phase == int(Phase.FLIGHT))
        if self.arrive_speed is not None:
            ok &= grid.arrival_speed <= self.arrive_speed
        return ok

    def guesses(self, grid: GridResult | None = None) -> list[np.ndarray]:
        """Kicks (6,) of the batch grid closest to the goal along the route, best first."""
        return [guess for guess, _ in self.counted_guesses(grid)]

    def counted_guesses(self, grid: GridResult | None = None) -> list[tuple[np.ndarray, int]]:
        """:meth:`guesses` with the touchdown count the batch kernel gives each."""
        if grid is None:
            grid = self.grid()
        return best_guesses(grid, self._admissible, GUESSES_PER_ROUTE)

    def grid(self) -> GridResult:
        """The batch kernel's coarse grid of kicks (shared by the routes of one goal)."""
        kicks = kick_grid(self._aim(), self.bounds.max_speed, self.bounds.theta_deg)
        return run_grid(self.scenario, kicks, self.goal, self.arrival_time)

    # -- simulation ------------------------------------------------------------
    def simulate(self, kick: np.ndarray, t_end: float) -> Trajectory:
        """The exact-event simulation of ``kick`` to ``t_end`` (s), sampled at 0.01 s."""
        if self._simulator is None:
            settings = self.scenario.settings
            self._simulator = Simulator(self.model, rtol=settings.rtol, atol=settings.atol)
        x0, p, _ = self.model.launch.function(kick, self.start, self.p)
        return self._simulator.run(p=np.asarray(p).reshape(-1), x0=np.asarray(x0).reshape(-1), t_end=t_end, dt=0.01)

    def _horizon(self) -> float:
        return self.arrival_time + 0.05 if not self.to_rest else 60.0

    def legs_of(self, trajectory: Trajectory, merge: bool = False) -> list[Leg] | None:
        """The mode sequence of a trajectory up to the arrival, or None if it has none (never rests)."""
        try:
            return mode_sequence(self.model, trajectory, self.p, self.arrival_time, merge)
        except ValueError:
            return None

    # -- the NLP ---------------------------------------------------------------
    def _build(self, plan: tuple[LegPlan, ...], free_spin: bool) -> _Solver:
        began = time.perf_counter()
        shooting = HybridShooting(self.model, plan)
        n = len(plan)
        nk = 6 if free_spin else 3
        # The solver's variables u are the kick and the durations over their scales at the start
        # (z = u * z_ref): a 3 ms contact leg and a 3 s flight then move alike in the QP's steps.
        u, z_ref = ca.SX.sym("u", nk + n), ca.SX.sym("z_ref", nk + n)
        z = u * z_ref
        P = ca.SX.sym("P", self.model.p.numel() + 3 + 3 + 3 + 1 + 1 + 1)
        p, position, spin, goal = P[0:-12], P[-12:-9], P[-9:-6], P[-6:-3]
        T, speed2, scale = P[-3], P[-2], P[-1]
        kick = ca.vertcat(z[0:3], z[3:6] if free_spin else spin)
        durations = z[nk:]
        x_end, guards_end, checks, _ = shooting.rollout(kick, durations, position, p)
        # Goal coordinates the last leg can change: ROLL pins y = 0; a rest spot is x and z.
        kept = [0, 2] if self.to_rest else [i for i in range(3) if ca.depends_on(x_end[i], u)]
        g = [guards_end, checks, x_end[kept] - goal[kept]]
        kinds = [np.zeros(guards_end.numel()), np.ones(checks.numel()), np.zeros(len(kept))]
        if not self.to_rest:
            g.append(ca.sum1(durations) - T)
            kinds.append(np.zeros(1))
        if self.arrive_speed is not None:
            g.append(speed2 - ca.sumsqr(x_end[3:6]))
            kinds.append(np.ones(1))
        # A guard the goal lies on (the ground under a target at y = 0 in flight) is crossed at the
        # arrival: falling through it, not rising from it just after a lift-off.
        last = self.model.phases[plan[-1].phase]
        for j in self._arrival_guards(plan):
            g.append(-last.guards[j].rate(T, x_end, p))
            kinds.append(np.ones(1))
        kinds = np.concatenate(kinds)
        g = ca.vertcat(*g)
        # Rows in their own units (N, N^2, m, m^2/s^2) scaled at each solve by 1 / |their gradient| at the start:
        # each becomes a distance in the decision variables, and the SQP method's merit function weighs them alike.
        rows = ca.SX.sym("row_scale", g.numel())
        nlp = {"x": u, "p": ca.vertcat(P, z_ref, rows), "f": z[0] ** 2 / scale, "g": g * rows}
        sqp = ca.nlpsol("route_sqp", "sqpmethod", nlp, {
            "print_time": False, "show_eval_warnings": False, **ROUTE_SQP_TOLERANCES, **QUIET_SQP, "max_iter": SQP_MAX_ITER, "qpsol": "qrqp",
            "hessian_approximation": "limited-memory", "error_on_fail": False})
        lbg = np.zeros(len(kinds))
        ubg = np.where(kinds > 0, np.inf, 0.0)
        return _Solver(shooting, nlp, sqp, sqp.get_function("nlp_jac_fg"), lbg, ubg, time.perf_counter() - began)

    def _arrival_guards(self, plan: tuple[LegPlan, ...]) -> tuple[int, ...]:
        """Switching guards of the last leg's phase that vanish at the goal (at rest there), when it ends at a time."""
        if self.to_rest:
            return ()
        guards = self.model.phases[plan[-1].phase].guards
        x = np.concatenate([self.goal, np.zeros(6)])
        return tuple(j for j, guard in enumerate(guards) if guard.switching
                     and abs(float(guard.value(self.arrival_time, x, self.p))) <= SURFACE_TOLERANCE)

    def _solver(self, plan: tuple[LegPlan, ...], free_spin: bool) -> tuple[_Solver, bool]:
        key = (self.scenario, plan, free_spin, self.to_rest, self.arrive_speed is not None, self._arrival_guards(plan))
        with BUILD_LOCK:
            fresh = key not in _SOLVERS
            if fresh:
                _SOLVERS[key] = self._build(plan, free_spin)
            return _SOLVERS[key], fresh

    def solve_from(self, guess: np.ndarray | None, warm: RouteSolution | None = None) -> RouteSolution | None:
        """Solve from one grid kick, or warm from a solution of this problem's plan.

        Returns None if the guess's path is not the route. Where the optimum's legs need more
        RK4 steps than the guess's (:func:`~soccer_casadi.optimal.hybrid_shooting.refined`), the
        problem is solved again from the optimum with them.
        """
        free_spin = self.bounds.max_spin > 0
        nk = 6 if free_spin else 3
        if warm is not None:
            legs, plan, z, lam = warm.legs, warm.raw["plan"], warm.raw["z"], (warm.raw["lam_g"], warm.raw["lam_x"])
            scales = warm.raw["scales"]
        else:
            trajectory = self.simulate(guess, self._horizon())
            legs = self.legs_of(trajectory, merge=True)
            if legs is None or not follows_route(legs, self.route, self.bounces, self.to_rest):
                return None
            plan = tuple(plan_legs(self.model, legs, guess, self.start, self.p))
            z, lam, scales = np.concatenate([guess[0:nk], [leg.duration for leg in legs]]), None, None
        elapsed, build, notes = 0.0, 0.0, []
        for attempt in range(REFINEMENTS + 1):
            solver, fresh = self._solver(plan, free_spin)
            build += solver.build_time_s if fresh else 0.0
            result, stats, seconds, note, scales = self._solve_plan(solver, z, lam, scales, warm is None)
            elapsed += seconds
            notes += [note] if note else []
            z = np.asarray(result["x"]).reshape(-1)
            lam = (np.asarray(result["lam_g"]).reshape(-1), np.asarray(result["lam_x"]).reshape(-1))
            finer = refined(self.model, plan, z[nk:])
            if finer == plan or not stats["success"] or attempt == REFINEMENTS:
                break
            # from the coarser optimum, with new scales and no multipliers (the checks sit at other nodes)
            plan, lam, scales = finer, None, None
            notes.append("solved again with the RK4 steps the optimum's legs need")
        report = SolverReport(str(stats["return_status"]), bool(stats["success"]), int(stats.get("iter_count", -1)),
                              elapsed, build)
        z = np.clip(z, *self._box(nk, len(plan)))  # the solvers keep bounds to their tolerances (3e-7 rad/s, measured)
        kick = np.concatenate([z[0:3], z[3:6] if free_spin else np.zeros(3)])
        durations = z[nk:]
        x_end, _, _, nodes = (np.asarray(v) for v in solver.shooting.rollout(kick, durations, self.start, self.p))
        def jacobian() -> np.ndarray:
            # on steps stable for a perturbed spin too: the NLP's steps, checked on the unspun kick alone, may not
            # be (the contact patch's twisting friction), and its spin columns would be off by orders of magnitude
            stable = tuple(plan_legs(self.model, legs, kick, self.start, self.p, durations, stable=True))
            return np.asarray(_sensitivity(self.model, stable, self.to_rest)(kick, durations, self.start, self.p))

        return RouteSolution(
            route=self.route, kick=kick, durations=durations, legs=list(legs), solver=report,
            arrival_time=float(np.sum(durations)), arrival_state=x_end.reshape(-1), jacobian=jacobian,
            nodes=nodes, node_times=solver.shooting.node_times(durations), notes=notes,
            raw={"plan": plan, "z": z, "lam_g": lam[0], "lam_x": lam[1], "scales": scales},
        )

    def _solve_plan(self, solver: _Solver, z: np.ndarray, lam, scales, cold: bool) -> tuple:
        """Solve one plan from ``z``: as :meth:`_run`; from a cold start by continuation.

        Cold, the goal moves from where the start's own rollout arrives (where the start is
        feasible) to the asked one in steps of at most :data:`CONTINUATION_STEP`, each solve
        warm-started from the one before: the SQP method's full Newton steps on the legs'
        equations overshoot from a guess a metre off (measured on the bouncing pass). Where a step
        fails, IPOPT solves the problem from the start.
        """
        if not cold:
            return self._run(solver, z, lam, scales, self.goal, fallback=True)
        nk = len(z) - solver.shooting.n_legs
        kick = np.concatenate([z[0:3], z[3:6] if nk == 6 else np.zeros(3)])
        reached = np.asarray(solver.shooting.rollout(kick, z[nk:], self.start, self.p)[0]).reshape(-1)[0:3]
        gap = self.goal - reached
        if self.to_rest:
            gap[1] = 0.0
        count = int(min(max(math.ceil(np.linalg.norm(gap) / CONTINUATION_STEP), 1), MAX_CONTINUATION_STEPS))
        elapsed, current = 0.0, (z, lam, scales)
        for k in range(1, count + 1):
            result, stats, seconds, _, scales = self._run(solver, *current, reached + gap * k / count, fallback=False)
            elapsed += seconds
            if not stats["success"]:
                result, stats, seconds, note, scales = self._run(solver, z, None, None, self.goal, fallback=True)
                return result, stats, elapsed + seconds, note, scales
            current = (np.asarray(result["x"]).reshape(-1),
                       (np.asarray(result["lam_g"]).reshape(-1), np.asarray(result["lam_x"]).reshape(-1)), scales)
        return result, stats, elapsed, None, scales

    def _run(self, solver: _Solver, z: np.ndarray, lam, scales, goal: np.ndarray, fallback: bool) -> tuple:
        """One solve by the SQP method (and IPOPT where it fails, if ``fallback``) from ``z`` towards ``goal``.

        Returns the result (its ``x`` is z), the stats, the seconds, a note, and the scales (of the
        variables, of the constraint rows, of the objective); ``scales``: those of a warm start
        (None: the variables' from ``z``, the rows' from their gradients there).
        """
        nk = len(z) - solver.shooting.n_legs
        if scales is None:
            z_ref = np.concatenate([[max(abs(z[0]), 1.0)], np.full(nk - 1, ANGLE_SPIN_SCALE),
                                    np.maximum(z[nk:], DURATION_SCALE_FLOOR)])
            scales = (z_ref, np.ones(solver.lbg.size), max(z[0] ** 2, 1.0))
            P = self._parameters(goal, scales)
            jacobian = np.asarray(solver.jacobian(z / z_ref, P)[3])
            norms = np.linalg.norm(jacobian, axis=1)
            scales = (z_ref, 1.0 / np.where(np.isfinite(norms) & (norms > ROW_GRADIENT_FLOOR), norms, 1.0), scales[2])
        z_ref = scales[0]
        lbx, ubx = self._box(nk, solver.shooting.n_legs)
        arguments = dict(x0=z / z_ref, p=self._parameters(goal, scales), lbx=lbx / z_ref, ubx=ubx / z_ref,
                         lbg=solver.lbg, ubg=solver.ubg)
        if lam is not None:
            arguments.update(lam_g0=lam[0], lam_x0=lam[1])
        began = time.perf_counter()
        result, stats = self._call(solver.sqp, arguments)
        note = None
        if not stats["success"] and fallback:
            note = f"SQP ended with {stats['return_status']}; IPOPT solved it again"
            arguments.pop("lam_g0", None), arguments.pop("lam_x0", None)
            result, stats = self._call(solver.ipopt, arguments)
        result = dict(result, x=np.asarray(result["x"]).reshape(-1) * z_ref)
        return result, stats, time.perf_counter() - began, note, scales

    def _box(self, nk: int, n_legs: int) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the decision variables (the kick's ``nk`` entries, then ``n_legs`` durations)."""
        b = self.bounds
        lbx = np.concatenate([[0.0, b.theta_deg[0], b.beta_deg[0]], [-b.max_spin] * (nk - 3), np.zeros(n_legs)])
        ubx = np.concatenate([[b.max_speed, b.theta_deg[1], b.beta_deg[1]], [b.max_spin] * (nk - 3),
                              np.full(n_legs, MAX_LEG)])
        return lbx, ubx

    def _parameters(self, goal: np.ndarray, scales: tuple) -> np.ndarray:
        """The NLP's parameter vector for ``goal`` and ``scales``."""
        return np.concatenate([self.p, self.start, np.zeros(3), goal,
                               [self.arrival_time or 0.0, (self.arrive_speed or 0.0) ** 2, scales[2]],
                               scales[0], scales[1]])

    @staticmethod
    def _call(solver: ca.Function, arguments: dict) -> tuple[dict, dict]:
        try:
            result = solver(**arguments)
        except RuntimeError as error:
            if "Evaluation failed" not in str(error):
                raise
            n = arguments["x0"].size
            return {"x": arguments["x0"], "lam_g": np.zeros(len(arguments["lbg"])), "lam_x": np.zeros(n)}, {
                "success": False, "return_status": "Evaluation_Failed", "iter_count": -1}
        return result, solver.stats()

    # -- verification ------------------------------------------------------------
    def verify(self, solution: RouteSolution) -> None:
        """Re-simulate ``solution``'s kick exactly and fill its ``verified`` and ``trajectory``."""
        horizon = solution.arrival_time + 0.05 if not self.to_rest else self._horizon()
        trajectory = self.simulate(solution.kick, horizon)
        solution.trajectory = trajectory
        legs = self.legs_of(trajectory)
        planned = labels(solution.legs)
        found = labels(legs) if legs is not None else ["(no rest)"]
        same = legs is not None and signature(legs) == signature(solution.legs)
        verified = {"modes": _check(same, planned=" ".join(planned), simulated=" ".join(found))}
        verified["route"] = _check(legs is not None and follows_route(legs, self.route, self.bounces, self.to_rest),
                                   touchdowns=touchdown_count(legs) if legs else -1)
        if self.to_rest:
            rests = trajectory.events_of("rest") if legs is not None else []
            at = rests[0].position if rests else trajectory.position[-1]
            error = float(np.linalg.norm(at - self.goal))
            verified["rest"] = _check(bool(rests) and error <= VERIFY_TOLERANCE, error_m=error,
                                      tolerance_m=VERIFY_TOLERANCE, t=rests[0].t if rests else math.nan)
        else:
            error = float(np.linalg.norm(position_at(trajectory, self.arrival_time) - self.goal))
            verified["target"] = _check(error <= VERIFY_TOLERANCE, error_m=error, tolerance_m=VERIFY_TOLERANCE)
        if self.arrive_speed is not None:
            speed = float(np.linalg.norm(_velocity_at(trajectory, solution.arrival_time)))
            verified["arrive_speed"] = _check(speed <= self.arrive_speed + SPEED_TOLERANCE, speed_m_per_s=speed,
                                              max_m_per_s=self.arrive_speed)
        solution.verified = verified

    def solve(self, grid: GridResult | None = None) -> RouteSolution | None:
        """The cheapest verified kick over the route's touchdown counts (else the cheapest unverified
        one; None: no guess follows the route).

        The guesses come fewest touchdowns first (:func:`~soccer_casadi.optimal.guesses.best_guesses`);
        once a guess of a touchdown count verifies, the count's other guesses are skipped; once
        any verifies, so are a second guess of a count already tried and a guess faster than the
        cheapest verified kick by more than the grid's speed step
        (:data:`~soccer_casadi.optimal.guesses.SPEED_STEP`): a many-leg sequence of a hopping
        kick takes seconds to build and solve (measured: 1.4-12 s on the stop-at-a-spot pass of
        the tests); the answer is the cheapest of the
        verified kicks (a bouncing pass to (30, 0, 8) m at 3 s: 18.195 m/s with two bounces,
        18.578 m/s with one, when both solves converge).
        """
        best, tried, settled, attempted = None, [], set(), set()
        for guess, count in self.counted_guesses(grid):
            if count in settled:
                continue
            if best is not None and best.feasible and (count in attempted or guess[0] > best.cost + SPEED_STEP):
                continue
            attempted.add(count)
            solution = self.solve_from(guess)
            if solution is None:
                tried.append({"guess": [float(v) for v in guess[0:3]], "result": "its path is not the route"})
                continue
            self.verify(solution)
            tried.append({"guess": [float(v) for v in guess[0:3]], "modes": labels(solution.legs),
                          "status": solution.solver.status, "feasible": solution.feasible, "v0": solution.cost})
            if best is None or (solution.feasible, -solution.cost) > (best.feasible, -best.cost):
                best = solution
            if solution.feasible:
                settled.add(touchdown_count(solution.legs))
        if best is not None:
            best.tried = tried
        return best


def _velocity_at(trajectory: Trajectory, t: float) -> np.ndarray:
    """Velocity (m/s) at time t, linear between samples."""
    return np.array([np.interp(t, trajectory.t, trajectory.velocity[:, k]) for k in range(3)])


def solve_route(scenario: Scenario, route: str, **problem) -> RouteSolution | None:
    """Solve one route, or with ``route="auto"`` each of :data:`ROUTES` and return the cheapest feasible one.

    ``problem`` holds the :class:`RouteProblem` arguments besides the route. Routes
    that do not apply (air to a rest spot, bounces to a route other than bounce)
    are left out of ``auto``; the answer's ``tried`` lists every route's outcome.
    Like is compared with like: every route is a :class:`RouteProblem`, the ball
    launched with the kick's speed and angles, the cost its launch speed; ``auto``'s
    air is that least-launch-speed flight, not ``soccer optimize pass --route air``'s
    kick-force pass (least |P| over a kick phase).
    """
    if route != "auto":
        return RouteProblem(scenario, route, **problem).solve()
    candidates, summary, grid = [], [], None
    for name in ROUTES:
        if (name == "air" and problem.get("stop_at") is not None) or (name != "bounce" and problem.get("bounces")):
            continue
        if name != "air" and not scenario.ground.enabled:
            continue
        routed = RouteProblem(scenario, name, **problem)
        grid = grid if grid is not None else routed.grid()
        solution = routed.solve(grid)
        summary.append({"route": name, "feasible": bool(solution and solution.feasible),
                        "v0": solution.cost if solution else None})
        if solution is not None:
            candidates.append(solution)
    if not candidates:
        return None
    best = min(candidates, key=lambda s: (not s.feasible, s.cost))
    best.notes.append("auto, by launch speed (air without a kick phase, not --route air's kick-force pass): " + ", ".join(
        f"{s['route']} {'v0 = %.3f m/s' % s['v0'] if s['v0'] is not None else 'no guess'}"
        f"{'' if s['feasible'] else ' (not feasible)'}" for s in summary))
    best.tried = summary + best.tried
    return best
