"""Jacobians of kick results with respect to parameters, by AD through the events.

How it works
------------
1. The kick is simulated once with the exact-event :class:`~soccer_casadi.simulation.simulator.Simulator`;
   this fixes the phase sequence and the event times T_k*.
2. One forward-sensitivity pass follows that path, one integrator call per
   phase segment: CVODES (Adams) on the phase's ODE, its algebraic unknowns
   eliminated (ROLL's normal force too: the DAE is index 1, so the two have one
   flow), integrates the state and its derivatives in every parameter direction
   together (CasADi's forward-sensitivity integrator with n directions, built
   once per phase structure, tolerance and n, and kept for later analyses). A
   segment starts from the pass's own state after the previous event and runs
   for the simulator's duration of it, T_k* - T_(k-1)*. No event is located again.
3. At each event the saltation, from the guard's value g, rate gdot (dg/dt along
   the flow) and gradient and the phase's right-hand side f with its Jacobian.
   The two integrations differ by about their tolerances, so the root on this
   one lies delta = -g/gdot past the segment's integrated end (on grass at the
   simulator's 1e-10: median 2e-10 s, at most 9e-9 s over a 9 s roll). The
   state and its derivatives at fixed time, dx, are carried over delta to first
   order, x_r = x + f delta and dx_r = dx + (f_x dx + f_p dp) delta (dp the
   parameters' derivatives), and the event is taken there:

       dT = -(g_x dx_r + g_p dp) / gdot,      dx_event = dx_r + f dT,

   with g_x, g_p, gdot and f at the root: the implicit-function-theorem
   event-time sensitivity and the state at a moving event. Re-integrating to
   the root by Newton's method instead agrees with this to 9e-9 scaled on
   grass; taken at the integrated end instead of the root, the paper model's
   landing derivatives were 8e-10 relative off its closed form (3e-12 now).
   The reset's Jacobian gives the derivatives after the event:
   dx+ = R_t dT + R_x dx_event + R_p dp. The guards and resets are the model's
   own Functions, so any phase and event of the automaton is handled alike.

   Why segment durations and not the simulator's event times: the pass's values
   stay at its own tolerance (1e-12) and the simulator's (1e-10) drift from them
   along the path, by 3e-8 s at the rest on grass. With durations delta is each
   segment's own difference, and the first-order carry of step 3 stays well
   inside its range: the Jacobian to rest on grass is the same to 7e-10 scaled
   from a simulation at 1e-10 or at 1e-12. Restarting each segment from the
   simulator's states would keep delta small too, but leave the outputs' values
   at the simulator's accuracy (1.2e-10 relative off the paper model's closed
   form).
4. Outputs are read at the events; a plane crossing is an event of the guard
   x_axis - level.

The derivatives hold for the nominal phase sequence: a parameter change large
enough to add or remove a bounce is outside a Jacobian's reach.

Names
-----
Parameters are named as the CLI options: ``v0`` (m/s), ``theta`` and ``beta``
(degrees), ``spin_x``, ``spin_y``, ``spin_z`` (initial angular velocity, rad/s),
``K`` (kg/m, the common K_x = K_y = K_z when K is given), and every name of
``model.layout`` (``mass``, ``diameter``, ``cd``, ``density``, ``wind_x``,
``spin_decay``, ``stiffness``, ``damping``, ``rolling_resistance``,
``friction``, ``lever_arm_x``, ...) in its SI unit. The kick force of a kick
phase is derived from v0, theta, beta, the mass and the kick duration, so it
is not an independent parameter here; ``spin_*`` is the spin given with
``--spin``, to which an off-centre kick (lever arm) adds r x (m v2 - m v1) / I.

Outputs are ``<event>.<field>``: the event is ``apex``, ``landing`` (the first
touchdown), ``rest``, any ``<kind>[n]`` (n-th event of that kind, from 1, e.g.
``touchdown[2]``, ``liftoff[1]``; a bare ``<kind>`` is its first), or the first crossing of a vertical plane,
``plane_x=11`` (x = 11 m, e.g. a goal line) or ``plane_z=-3``; the field is
``t`` (s), a state component ``x y z`` (m), ``vx vy vz`` (m/s), ``wx wy wz``
(rad/s), or ``range`` (horizontal distance from the kick spot, m;
``distance`` is the same). Event states are taken just before the reset.
"""

from __future__ import annotations

import math
import re
from collections import OrderedDict
from dataclasses import dataclass
from typing import Sequence

import casadi as ca
import numpy as np

from soccer_casadi.errors import SimulationError
from soccer_casadi.model.automaton import EVENT_TIME_TOLERANCE
from soccer_casadi.model.casadi_lock import builds_expressions
from soccer_casadi.model.components import STOP, Phase
from soccer_casadi.model.hybrid import NX, STATE_NAMES, HybridModel, PhaseModel
from soccer_casadi.model.launch import KICK_FORCE_PARAMETERS
from soccer_casadi.model.params import ParameterError, Scenario
from soccer_casadi.simulation.simulator import Simulator
from soccer_casadi.simulation.trajectory import Trajectory

#: Parameters of the launch (initial state), with their units.
LAUNCH_INPUTS = {"v0": "m/s", "theta": "deg", "beta": "deg"}
#: Initial angular velocity components (rad/s).
SPIN_INPUTS = ("spin_x", "spin_y", "spin_z")
#: Layout entries that are not independent inputs: the launch map derives them from v0, theta, beta.
DERIVED_PARAMETERS = KICK_FORCE_PARAMETERS
#: Numerical thresholds of the automaton: available on request, not by default.
THRESHOLD_PARAMETERS = ("settle_speed", "stop_speed", "grip_speed")
#: Where the foot strikes: available on request, not by default.
LEVER_ARM_PARAMETERS = ("lever_arm_x", "lever_arm_y", "lever_arm_z")

FIELD_UNITS = {"t": "s", "range": "m", "distance": "m"}
FIELD_UNITS.update({name: ("m" if i < 3 else "m/s" if i < 6 else "rad/s") for i, name in enumerate(STATE_NAMES)})
EVENT_ALIASES = {"apex": ("apex", 1), "landing": ("touchdown", 1), "rest": ("rest", 1)}

#: Phase sensitivity integrators kept in this process (the most recently used ones).
_SENSITIVITY_CACHE_SIZE = 32

_INDEXED = re.compile(r"^([a-z_]+)(?:\[(\d+)\])?$")
_PLANE = re.compile(r"^plane_([xz])=(.+)$")


# -- inputs ------------------------------------------------------------------
class InputMap:
    """The parameters to differentiate with respect to, and their map to (x0, p).

    Parameters
    ----------
    model : HybridModel
    names : sequence of str, optional
        Parameter names (see the module docstring); default
        :meth:`default_names`.

    Attributes
    ----------
    names : tuple of str
    units : tuple of str
        Unit of each parameter as the CLI takes it (derivatives are per this unit).
    nominal : numpy.ndarray
        Nominal values in those units.
    function : casadi.Function
        ``u -> (x0, p)``: initial state (SI) and model parameter vector (SI).
    jacobian : casadi.Function
        ``u -> (x0, p, dx0/du, dp/du)``: the same and its Jacobians (SI per unit of u).
    """

    def __init__(self, model: HybridModel, names: Sequence[str] | None = None) -> None:
        self.model = model
        available = self.available_names()
        chosen = tuple(names) if names is not None else self.default_names()
        if not chosen:
            raise ParameterError("give at least one parameter to differentiate with respect to")
        for name in chosen:
            if name not in available:
                raise ParameterError(f"unknown parameter {name!r}; choose from: {', '.join(available)}")
        repeated = sorted({n for n in chosen if chosen.count(n) > 1})
        if repeated:
            raise ParameterError(f"parameter given twice: {', '.join(repeated)}")
        if "K" in chosen and any(k in chosen for k in ("K_x", "K_y", "K_z")):
            raise ParameterError("K already moves K_x, K_y and K_z together; give either K or the components")
        self.names = chosen
        self.units = tuple(available[n][1] for n in chosen)
        self.nominal = np.array([available[n][0] for n in chosen], dtype=float)
        u = ca.MX.sym("u", len(chosen))
        x0, p = self._map(u)
        self.function = ca.Function("inputs_to_model", [u], [x0, p], ["u"], ["x0", "p"])
        self.jacobian = ca.Function(
            "inputs_jacobian", [u], [x0, p, ca.jacobian(x0, u), ca.jacobian(p, u)], ["u"], ["x0", "p", "dx0_du", "dp_du"]
        )

    # -- catalogue -----------------------------------------------------------
    def available_names(self) -> dict[str, tuple[float, str]]:
        """Every parameter this model can be differentiated by: name -> (nominal, unit)."""
        model = self.model
        kick = model.scenario.kick
        spin0 = kick.spin
        launch = {"v0": kick.v0, "theta": kick.theta_deg, "beta": kick.beta_deg}
        out: dict[str, tuple[float, str]] = {name: (launch[name], unit) for name, unit in LAUNCH_INPUTS.items()}
        out.update({name: (float(w), "rad/s") for name, w in zip(SPIN_INPUTS, spin0)})
        layout = model.layout
        if all(k in layout.names for k in ("K_x", "K_y", "K_z")):
            values = {layout.specs[layout.index(k)].value for k in ("K_x", "K_y", "K_z")}
            if len(values) == 1:
                out["K"] = (values.pop(), "kg/m")
        for spec in layout.specs:
            if spec.name in DERIVED_PARAMETERS:
                continue
            if spec.name == "kick_duration" and kick.duration == 0.0:
                continue
            out[spec.name] = (spec.value, spec.unit)
        return out

    def default_names(self) -> tuple[str, ...]:
        """Launch inputs, spin (if the dynamics or resets use it) and the physical layout parameters."""
        names = [n for n in self.available_names() if n not in THRESHOLD_PARAMETERS + LEVER_ARM_PARAMETERS]
        if not self._spin_matters():
            names = [n for n in names if n not in SPIN_INPUTS]
        if "K" in names:
            names = [n for n in names if n not in ("K_x", "K_y", "K_z")]
        return tuple(names)

    def _spin_matters(self) -> bool:
        model = self.model
        spin = model.x[6:9]
        for pm in model.phases.values():
            exprs = [pm.rhs(model.t, model.x, model.p)[0:6]]
            exprs += [g.reset(model.t, model.x, model.p)[0] for g in pm.guards]
            if any(ca.depends_on(e, spin) for e in exprs):
                return True
        return False

    # -- the map ---------------------------------------------------------------
    def _map(self, u: ca.MX) -> tuple[ca.MX, ca.MX]:
        model = self.model
        layout = model.layout
        given = {name: u[i] for i, name in enumerate(self.names)}
        p = [ca.MX(v) for v in layout.values()]
        for name, symbol in given.items():
            if name == "K":
                for k in ("K_x", "K_y", "K_z"):
                    p[layout.index(k)] = symbol
            elif name in layout.names:
                p[layout.index(name)] = symbol
        nominal = self.available_names()

        def value(name: str) -> ca.MX:
            return given[name] if name in given else ca.MX(nominal[name][0])

        kick = ca.vertcat(value("v0"), value("theta"), value("beta"), *[value(n) for n in SPIN_INPUTS])
        x0, p_effective, _ = model.launch.function(kick, ca.DM(model.scenario.kick.position), ca.vertcat(*p))
        return x0, p_effective

    def model_inputs(self, u: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Numeric (x0, p) in SI for parameter values ``u`` (units of :attr:`units`)."""
        x0, p = self.function(np.asarray(u, dtype=float))
        return np.asarray(x0, float).reshape(-1), np.asarray(p, float).reshape(-1)


# -- outputs -----------------------------------------------------------------
@dataclass(frozen=True)
class OutputRequest:
    """One requested result: an event occurrence or a plane crossing, and a field.

    Attributes
    ----------
    name : str
        As requested (``landing.x``).
    kind : str
        Event kind (``touchdown``) or ``plane``.
    occurrence : int
        1-based occurrence of the event kind (1 for planes).
    axis : str
        ``x`` or ``z`` for planes, else empty.
    level : float
        Plane position (m) for planes.
    field : str
        ``t``, a state name, or ``range``.
    """

    name: str
    kind: str
    occurrence: int
    axis: str
    level: float
    field: str

    @property
    def unit(self) -> str:
        """Unit of the output."""
        return FIELD_UNITS[self.field]


def parse_output(name: str) -> OutputRequest:
    """Parse an output name such as ``landing.x``, ``touchdown[2].t`` or ``plane_x=11.z``."""
    base, dot, field = name.strip().rpartition(".")
    if not dot or field not in FIELD_UNITS:
        raise ParameterError(
            f"unknown output {name!r}; write <event>.<field> with field one of {', '.join(FIELD_UNITS)}"
            " (e.g. landing.x, apex.t, touchdown[2].x, plane_x=11.y)"
        )
    field = "range" if field == "distance" else field
    if base in EVENT_ALIASES:
        kind, occurrence = EVENT_ALIASES[base]
        return OutputRequest(name, kind, occurrence, "", 0.0, field)
    match = _INDEXED.match(base)
    if match and int(match.group(2) or 1) >= 1:
        return OutputRequest(name, match.group(1), int(match.group(2) or 1), "", 0.0, field)
    match = _PLANE.match(base)
    if match:
        try:
            level = float(match.group(2))
        except ValueError:
            level = math.nan
        if math.isfinite(level):
            return OutputRequest(name, "plane", 1, match.group(1), level, field)
    raise ParameterError(
        f"unknown output {name!r}; the event must be apex, landing, rest, <kind> or <kind>[n] (n >= 1) "
        "or plane_x=<m> / plane_z=<m>"
    )


def launched_downwards(trajectory: Trajectory) -> bool:
    """Whether the ball leaves falling (vy < 0 at t = 0): its first flight then has no apex.

    The engines fire a passive guard at a phase start only if it starts exactly
    on its surface, so such a flight records no apex event.
    """
    return bool(trajectory.state.shape[0]) and float(trajectory.state[0, 4]) < 0.0


def default_outputs(trajectory: Trajectory) -> tuple[str, ...]:
    """Apex, landing and (if the ball came to rest) the rest point."""
    names: list[str] = []
    if trajectory.apex is not None:
        names += [f"apex.{f}" for f in ("t", "x", "y", "z")]
    if trajectory.landing is not None:
        names += [f"landing.{f}" for f in ("t", "x", "y", "z", "range")]
    if trajectory.rest is not None:
        names += [f"rest.{f}" for f in ("t", "x", "z", "range")]
    return tuple(names)


# -- the nominal path ----------------------------------------------------------
@dataclass(frozen=True)
class Segment:
    """One stretch of the nominal trajectory in one phase, ended by an event.

    Attributes
    ----------
    phase : Phase
    start : float
        Start time (s).
    end : float
        Time of the closing event, or the final time (s).
    guard : int or None
        Index of the guard of ``phase`` that closes the segment; None if it
        ends at the final time.
    kind : str
        Event kind as the trajectory names it (``rolling`` for a switch to ROLL).
    after : Phase or None
        Phase after the closing event; None if the simulation stops there.
    """

    phase: Phase
    start: float
    end: float
    guard: int | None
    kind: str
    after: Phase | None


def nominal_segments(model: HybridModel, trajectory: Trajectory, p: np.ndarray) -> list[Segment]:
    """The phase segments of a simulated trajectory and the guard that closed each."""
    segments: list[Segment] = []
    start = float(trajectory.t[0])
    for event in trajectory.events:
        pm = model.phases[event.phase_before]
        x = np.concatenate([event.position, event.velocity, event.spin])
        after = STOP if event.phase_after is None else int(event.phase_after)
        candidates = [
            j for j, g in enumerate(pm.guards)
            if int(round(float(g.reset(event.t, x, p)[1]))) == after
            and model.automaton.event_kind(pm.phase, j, after) == event.kind
        ]
        if not candidates:
            raise ParameterError(f"event {event.kind!r} has no guard in phase {event.phase_before.name}")

        def time_to_zero(j: int) -> float:
            """|g / g'| (s): the same unit for every guard."""
            rate = float(pm.guards[j].rate(event.t, x, p))
            return abs(float(pm.guards[j].value(event.t, x, p)) / rate) if rate != 0 else math.inf

        j = min(candidates, key=time_to_zero)
        segments.append(Segment(event.phase_before, start, event.t, j, event.kind, event.phase_after))
        start = event.t
    last_phase = Phase(int(trajectory.phase[-1]))
    end = float(trajectory.t[-1])
    ended = trajectory.events and (trajectory.events[-1].phase_after in (None, Phase.REST))
    if not ended and end > start:
        segments.append(Segment(last_phase, start, end, None, "final", last_phase))
    return segments


# -- results -----------------------------------------------------------------
@dataclass(frozen=True)
class SensitivityResult:
    """Outputs, parameters and the Jacobian d output / d parameter.

    Attributes
    ----------
    outputs : tuple of str
    output_units : tuple of str
    values : numpy.ndarray
        Nominal output values (units of ``output_units``).
    parameters : tuple of str
    parameter_units : tuple of str
        Derivatives are per one of these units (per m/s, per degree, ...).
    parameter_values : numpy.ndarray
        Nominal parameter values.
    jacobian : numpy.ndarray
        (n_outputs, n_parameters); row i is output i.
    trajectory : Trajectory
        The nominal simulation.
    """

    outputs: tuple[str, ...]
    output_units: tuple[str, ...]
    values: np.ndarray
    parameters: tuple[str, ...]
    parameter_units: tuple[str, ...]
    parameter_values: np.ndarray
    jacobian: np.ndarray
    trajectory: Trajectory

    def entry(self, output: str, parameter: str) -> float:
        """One derivative, d output / d parameter."""
        return float(self.jacobian[self.outputs.index(output), self.parameters.index(parameter)])

    def elasticities(self) -> np.ndarray:
        """Normalised sensitivities (p / y) dy/dp (-); NaN where y = 0 or p = 0 (undefined)."""
        y = self.values[:, None]
        p = self.parameter_values[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            e = self.jacobian * p / y
        defined = (np.abs(y) > 1e-9) & (p != 0.0)
        return np.where(defined, e, np.nan)

    def as_dict(self) -> dict:
        """JSON-ready form: outputs, parameters, jacobian, plus units and nominal values."""
        return {
            "outputs": list(self.outputs),
            "parameters": list(self.parameters),
            "jacobian": [[float(v) for v in row] for row in self.jacobian],
            "output_units": list(self.output_units),
            "parameter_units": list(self.parameter_units),
            "values": [float(v) for v in self.values],
            "parameter_values": [float(v) for v in self.parameter_values],
        }


# -- the analysis --------------------------------------------------------------
class SensitivityAnalysis:
    """Jacobians of kick results with respect to parameters, through the events.

    Parameters
    ----------
    scenario : Scenario
        The nominal kick.
    parameters : sequence of str, optional
        What to differentiate by (module docstring); default
        :meth:`InputMap.default_names`.
    outputs : sequence of str, optional
        What to differentiate (module docstring); default :func:`default_outputs`.
    tolerance : float
        Relative and absolute tolerance of the forward-sensitivity integrators.
        Tighter than the simulation's on purpose: through a skid the
        regularised Coulomb friction is stiff, and at 1e-10 the forward
        sensitivities there were off by ~1e-4 (relative) while at 1e-12 they
        agree with central differences to ~3e-6 (``tests/test_sensitivity.py``).

    Examples
    --------
    >>> from soccer_casadi.model.params import Air, Scenario
    >>> analysis = SensitivityAnalysis(Scenario(air=Air(drag="paper")), ["v0", "theta"], ["landing.x"])
    >>> result = analysis.run()
    >>> result.jacobian.shape
    (1, 2)
    """

    def __init__(
        self,
        scenario: Scenario,
        parameters: Sequence[str] | None = None,
        outputs: Sequence[str] | None = None,
        tolerance: float = EVENT_TIME_TOLERANCE,
    ) -> None:
        if not (math.isfinite(tolerance) and 0 < tolerance < 1e-3):
            raise ParameterError(f"sensitivity tolerance must lie in (0, 1e-3), got {tolerance!r}")
        settings = scenario.settings
        self.model = HybridModel(scenario)
        self.inputs = InputMap(self.model, parameters)
        self.simulator = Simulator(self.model, rtol=settings.rtol, atol=settings.atol)
        self.tolerance = tolerance
        self._flows: dict[Phase, PhaseSensitivity] = {}
        x0, p = self.inputs.model_inputs(self.inputs.nominal)
        self.trajectory = self.simulate(self.inputs.nominal)
        names = tuple(outputs) if outputs is not None else default_outputs(self.trajectory)
        if not names:
            raise ParameterError("give at least one output (e.g. landing.x)")
        self.requests = tuple(parse_output(n) for n in names)
        self._p_nominal = p
        self._start = x0[0:3]
        self.segments = nominal_segments(self.model, self.trajectory, p)
        self._check_available(self.requests)
        self._plane_segments = {}
        for request in self.requests:
            if request.kind == "plane":
                t_cross = self._plane_crossing(self.trajectory, request)[0]
                self._plane_segments[request.name] = (self._segment_at(t_cross), t_cross)

    # -- numeric side ----------------------------------------------------------
    def _flow(self, phase: Phase) -> PhaseSensitivity:
        """The shared :class:`PhaseSensitivity` of a phase the kick passes through, built on first use."""
        found = self._flows.get(phase)
        if found is None:
            found = self._flows[phase] = PhaseSensitivity.of(
                self.model, self.model.phases[phase], self.tolerance, len(self.inputs.names)
            )
        return found

    def simulate(self, u: Sequence[float]) -> Trajectory:
        """Re-simulate the kick with parameter values ``u`` (units of ``inputs.units``)."""
        x0, p = self.inputs.model_inputs(u)
        return self.simulator.run(p=p, x0=x0)

    def _event_occurrence(self, kind: str, occurrence: int) -> int | None:
        """Index into ``segments`` of the n-th event of a kind, or None."""
        seen = 0
        for k, seg in enumerate(self.segments):
            if seg.guard is not None and seg.kind == kind:
                seen += 1
                if seen == occurrence:
                    return k
        return None

    def check_available(self, outputs: Sequence[str]) -> None:
        """Raise :class:`ParameterError` saying why, if the nominal kick lacks one of ``outputs``."""
        self._check_available([parse_output(o) for o in outputs])

    def _check_available(self, requests: Sequence[OutputRequest]) -> None:
        kinds = sorted({s.kind for s in self.segments if s.guard is not None})
        for request in requests:
            if request.kind == "apex" and self.trajectory.apex is None and launched_downwards(self.trajectory):
                raise ParameterError(
                    f"output {request.name!r}: the kick leaves downwards (vy = {self.trajectory.state[0, 4]:.3g} m/s "
                    "at t = 0), so its flight has no apex; ask for landing.* or raise theta0 above 0"
                )
            if request.kind == "plane":
                if self._plane_crossing(self.trajectory, request) is None:
                    column = self.trajectory.state[:, "xyz".index(request.axis)]
                    raise ParameterError(
                        f"output {request.name!r}: the nominal kick never crosses {request.axis} = {request.level:g} m "
                        f"(its {request.axis} runs from {column.min():.3g} to {column.max():.3g} m)"
                    )
            elif self._event_occurrence(request.kind, request.occurrence) is None:
                raise ParameterError(
                    f"output {request.name!r}: the nominal kick has no {request.kind} number {request.occurrence}; "
                    f"its events are: {', '.join(kinds) or 'none'}"
                )

    def _plane_crossing(self, trajectory: Trajectory, request: OutputRequest) -> tuple[float, np.ndarray] | None:
        """Time (s) and state of the first crossing of the plane, or None.

        Bracketed between the trajectory's samples, then located on an
        integration from the sample before it.
        """
        axis = "xyz".index(request.axis)
        offset = trajectory.state[:, axis] - request.level
        sign_change = np.nonzero((offset[:-1] < 0) != (offset[1:] < 0))[0]
        if sign_change.size == 0:
            return None
        i = int(sign_change[0])
        t0, x0 = float(trajectory.t[i]), trajectory.state[i]
        p = np.asarray([trajectory.parameters[n] for n in self.model.layout.names])
        flow = self._flow(Phase(int(trajectory.phase[i])))

        def offset_at(tau: float) -> tuple[float, float]:
            x = flow.advance(x0, p, t0, tau)
            return x[axis] - request.level, x[3 + axis]

        tau = _bracketed_root(offset_at, 0.0, float(trajectory.t[i + 1]) - t0)
        return t0 + tau, flow.advance(x0, p, t0, tau)

    def _segment_at(self, t: float) -> int:
        """Index of the nominal segment that contains time ``t``."""
        for k, seg in enumerate(self.segments):
            if seg.start <= t <= seg.end:
                return k
        raise ParameterError(f"t = {t:.6g} s lies outside the simulated kick")

    def outputs_of(self, trajectory: Trajectory) -> np.ndarray:
        """Output values read from a (re-)simulated trajectory, for finite differences.

        Raises
        ------
        ParameterError
            If the trajectory's events differ in kind or order from the nominal
            ones (the perturbation changed the phase sequence), or it misses a plane.
        """
        kinds = [s.kind for s in self.segments if s.guard is not None]
        if [e.kind for e in trajectory.events] != kinds:
            raise ParameterError(
                "the perturbed kick has a different event sequence than the nominal one; "
                "finite differences across it are meaningless (use a smaller step)"
            )
        values = []
        for request in self.requests:
            if request.kind == "plane":
                found = self._plane_crossing(trajectory, request)
                if found is None:
                    raise ParameterError(f"{request.name}: the perturbed kick does not cross the plane")
                t, x = found
            else:
                e = trajectory.events_of(request.kind)[request.occurrence - 1]
                t, x = e.t, np.concatenate([e.position, e.velocity, e.spin])
            values.append(_field(request.field, t, x, self._start))
        return np.array(values)

    # -- the forward-sensitivity pass -------------------------------------------
    def _last_segment(self) -> int:
        """Index of the last segment an output needs."""
        last = 0
        for request in self.requests:
            if request.kind == "plane":
                last = max(last, self._plane_segments[request.name][0])
            else:
                last = max(last, self._event_occurrence(request.kind, request.occurrence))
        return last

    def _pass(self) -> tuple[list[_Point], dict[str, _Point]]:
        """Events and plane crossings of the nominal path with their derivatives in every direction.

        Returns the point of each segment's closing event (before its reset) and
        of each requested plane crossing.
        """
        names = self.inputs.names
        x0, p, dx0, dp = (np.asarray(v, float) for v in self.inputs.jacobian(self.inputs.nominal))
        x0, p = x0.reshape(-1), p.reshape(-1)
        dx0, dp = dx0.reshape(NX, len(names)), dp.reshape(p.size, len(names))
        start = _Point(self.segments[0].start if self.segments else 0.0, x0, np.zeros(len(names)), dx0)
        events: list[_Point] = []
        planes: dict[str, _Point] = {}
        for k, seg in enumerate(self.segments[: self._last_segment() + 1]):
            flow = self._flow(seg.phase)
            for request in self.requests:
                if request.kind == "plane" and self._plane_segments[request.name][0] == k:
                    axis = "xyz".index(request.axis)
                    gradient = np.zeros(1 + NX + p.size)
                    gradient[1 + axis] = 1.0

                    def crossing(t: float, x: np.ndarray, axis=axis, level=request.level, gradient=gradient):
                        return x[axis] - level, x[3 + axis], gradient

                    t_cross = start.t + (self._plane_segments[request.name][1] - seg.start)
                    planes[request.name] = flow.root(start, t_cross, crossing, p, dp)
            if seg.guard is None:
                break
            if seg.end == seg.start:
                event = start  # fired at once when the phase began
            else:
                event = flow.root(start, start.t + (seg.end - seg.start), flow.condition(seg.guard, p), p, dp)
            events.append(event)
            if seg.after is None:
                break
            start = flow.reset(seg.guard, event, p, dp)
        return events, planes

    def run(self) -> SensitivityResult:
        """Evaluate the outputs and their Jacobian at the nominal parameters.

        Raises
        ------
        SimulationError
            If a forward-sensitivity integration fails.
        """
        events, planes = self._pass()
        values, rows = [], []
        for request in self.requests:
            if request.kind == "plane":
                point = planes[request.name]
            else:
                point = events[self._event_occurrence(request.kind, request.occurrence)]
            values.append(_field(request.field, point.t, point.x, self._start))
            rows.append(_field_derivative(request.field, point, self._start))
        return SensitivityResult(
            outputs=tuple(r.name for r in self.requests),
            output_units=tuple(r.unit for r in self.requests),
            values=np.array(values, dtype=float),
            parameters=self.inputs.names,
            parameter_units=self.inputs.units,
            parameter_values=self.inputs.nominal.copy(),
            jacobian=np.array(rows, dtype=float).reshape(len(self.requests), len(self.inputs.names)),
            trajectory=self.trajectory,
        )

    def central_differences(self, relative_step: float = 1e-4, floor: float = 1.0) -> np.ndarray:
        """The Jacobian by central differences of re-simulations (an independent check).

        Parameters
        ----------
        relative_step : float
            Step h_j = relative_step * max(|u_j|, floor) in the parameter's unit.
        floor : float
            Smallest magnitude used to scale the step of a parameter whose
            nominal value is (near) zero, e.g. wind.

        Returns
        -------
        numpy.ndarray
            (n_outputs, n_parameters).
        """
        u0 = self.inputs.nominal
        columns = []
        for j in range(len(u0)):
            h = relative_step * max(abs(u0[j]), floor)
            up, down = u0.copy(), u0.copy()
            up[j] += h
            down[j] -= h
            columns.append((self.outputs_of(self.simulate(up)) - self.outputs_of(self.simulate(down))) / (2 * h))
        return np.column_stack(columns)


@dataclass(frozen=True)
class _Point:
    """A point of the forward-sensitivity pass and its derivatives in the n parameter directions.

    Attributes
    ----------
    t : float
        Time (s).
    x : numpy.ndarray
        State (NX,).
    dt : numpy.ndarray
        dt/du (n,).
    dx : numpy.ndarray
        dx/du (NX, n).
    """

    t: float
    x: np.ndarray
    dt: np.ndarray
    dx: np.ndarray


class PhaseSensitivity:
    """One phase's flow with its forward sensitivities in n directions, and its saltation at events.

    Built once per phase structure (its ODE, guards and resets), tolerance and
    n, by :meth:`of`, and shared by every analysis of that structure.

    Parameters
    ----------
    model : HybridModel
    pm : PhaseModel
    tolerance : float
        Relative and absolute tolerance of CVODES.
    directions : int
        Number of directions (parameters) differentiated at once.

    Notes
    -----
    The phase's ODE is CVODES's with the algebraic unknowns eliminated
    (``pm.rhs``), time-scaled to [0, 1] as the simulator's integrators are.
    One call of CasADi's forward-sensitivity integrator (the single
    dependency of ``integrator.forward(n)``) integrates the state and its n
    directional derivatives together, error-controlled together. Its Newton
    iterations use the phase's own Jacobian for every direction
    (``second_order_correction`` off): measured 1.7x faster than the exact
    augmented Jacobian on grass to rest, the Jacobian the same to 1e-8 scaled.
    ROLL's ODE with its normal force eliminated has the flow of the
    simulator's index-1 DAE; with 20 directions CVODES took 0.013 s over the
    grass roll, IDAS on the DAE 0.22 s (and failed to converge with the
    correction off).
    """

    _cache: OrderedDict = OrderedDict()

    def __init__(self, model: HybridModel, pm: PhaseModel, tolerance: float, directions: int) -> None:
        t, x, p = model.t, model.x, model.p
        tau, t0, h = ca.SX.sym("tau"), ca.SX.sym("t0"), ca.SX.sym("h")
        xdot = pm.rhs(t, x, p)
        ode = ca.substitute(xdot, t, t0 + tau * h) * h
        name = pm.phase.name.lower()
        options = {
            "abstol": tolerance, "reltol": tolerance, "max_num_steps": 200_000, "linear_multistep_method": "adams",
            "second_order_correction": False, "disable_internal_warnings": True, "show_eval_warnings": False,
        }
        dae = {"t": tau, "x": x, "p": ca.vertcat(p, t0, h), "ode": ode}
        self.phase = pm.phase
        self._integrator = ca.integrator(f"flow_{name}", "cvodes", dae, 0.0, 1.0, options)
        forward = self._integrator.forward(directions)
        (inner,) = forward.get_function()
        self._sweep = forward.get_function(inner)
        if self._sweep.size_in("x0") != (NX, directions + 1):
            raise SimulationError(f"casadi's forward-sensitivity integrator of {name} has an unexpected signature")
        txp = ca.vertcat(t, x, p)
        self._rhs = ca.Function(f"rhs_jacobian_{name}", [t, x, p], [xdot, ca.jacobian(xdot, txp)])
        self._conditions = []
        self._resets = []
        for j, guard in enumerate(pm.guards):
            g = guard.value(t, x, p)
            self._conditions.append(
                ca.Function(f"guard_{name}_{j}", [t, x, p], [g, guard.rate(t, x, p), ca.jacobian(g, txp)])
            )
            x_plus = guard.reset(t, x, p)[0]
            self._resets.append(ca.Function(f"reset_{name}_{j}", [t, x, p], [x_plus, ca.jacobian(x_plus, txp)]))

    @classmethod
    @builds_expressions
    def of(cls, model: HybridModel, pm: PhaseModel, tolerance: float, directions: int) -> PhaseSensitivity:
        """The shared instance for this phase structure, tolerance and number of directions."""
        t, x, p = model.t, model.x, model.p
        structure = ca.Function(
            "structure", [t, x, p],
            [pm.rhs(t, x, p), *(e for g in pm.guards for e in (g.value(t, x, p), g.rate(t, x, p), g.reset(t, x, p)[0]))],
        )
        key = (pm.phase, structure.serialize(), tolerance, directions)
        found = cls._cache.get(key)
        if found is None:
            found = cls._cache[key] = cls(model, pm, tolerance, directions)
            while len(cls._cache) > _SENSITIVITY_CACHE_SIZE:
                cls._cache.popitem(last=False)
        cls._cache.move_to_end(key)
        return found

    def advance(self, x: np.ndarray, p: np.ndarray, t0: float, h: float) -> np.ndarray:
        """State (NX,) h seconds after (t0, x), without derivatives."""
        if h == 0.0:
            return np.asarray(x, float)
        try:
            xf = self._integrator(x0=x, p=np.concatenate([p, [t0, h]]))["xf"]
        except RuntimeError as failure:
            raise SimulationError(f"the {self.phase.name.lower()} integrator failed at t = {t0:.6g} s") from failure
        return np.asarray(xf, float).reshape(-1)

    def sweep(self, start: _Point, p: np.ndarray, dp: np.ndarray, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        """State at ``t_end`` (s) from ``start`` and its derivatives (NX, n), ``t_end`` held fixed."""
        h = t_end - start.t
        x0 = np.column_stack([start.x, start.dx])
        seeds = np.vstack([dp, start.dt, -start.dt])  # d t0 = dt, d h = -dt: the end does not move
        parameters = np.column_stack([np.concatenate([p, [start.t, h]]), seeds])
        try:
            xf = np.asarray(self._sweep(x0=x0, p=parameters)["xf"], float)
        except RuntimeError as failure:
            raise SimulationError(
                f"the {self.phase.name.lower()} sensitivity integrator failed at t = {start.t:.6g} s"
            ) from failure
        return xf[:, 0], xf[:, 1:]

    def condition(self, j: int, p: np.ndarray):
        """Guard j as ``(t, x) -> (g, dg/dt, d g / d(t, x, p))``, for :meth:`root`."""
        function = self._conditions[j]

        def evaluate(t: float, x: np.ndarray) -> tuple[float, float, np.ndarray]:
            g, rate, gradient = function(t, x, p)
            return float(g), float(rate), np.asarray(gradient.full(), float).reshape(-1)

        return evaluate

    def root(self, start: _Point, t_star: float, condition, p: np.ndarray, dp: np.ndarray) -> _Point:
        """The root near ``t_star`` (s) of ``condition`` on the integration from ``start``, with its derivatives.

        One integration to ``t_star``; one Newton step delta = -g/gdot to the
        root of this integration (within its tolerance of ``t_star``), which the
        state and its derivatives at fixed time are carried over to first order;
        then the saltation of the module docstring, at the root.
        """
        x, dx = self.sweep(start, p, dp, t_star) if t_star != start.t else (start.x, start.dx)
        value, rate, _ = condition(t_star, x)
        if rate == 0.0:
            raise SimulationError(f"a guard of {self.phase.name.lower()} is tangent at t = {t_star:.6g} s: no derivative")
        f, jacobian = (np.asarray(v.full(), float) for v in self._rhs(t_star, x, p))
        f = f.reshape(-1)
        f_t, f_x, f_p = jacobian[:, 0], jacobian[:, 1 : 1 + NX], jacobian[:, 1 + NX :]
        delta = -value / rate
        t_root, x_root = t_star + delta, x + f * delta
        dx_root = dx + (f_x @ dx + f_p @ dp) * delta
        _, rate, gradient = condition(t_root, x_root)
        dt = -(gradient[1 : 1 + NX] @ dx_root + gradient[1 + NX :] @ dp) / rate
        f_root = f + (f_t + f_x @ f) * delta
        return _Point(t_root, x_root, dt, dx_root + np.outer(f_root, dt))

    def reset(self, j: int, event: _Point, p: np.ndarray, dp: np.ndarray) -> _Point:
        """The point after guard j's reset at ``event``, with its derivatives."""
        x_plus, jacobian = (np.asarray(v.full(), float) for v in self._resets[j](event.t, event.x, p))
        dx = np.outer(jacobian[:, 0], event.dt) + jacobian[:, 1 : 1 + NX] @ event.dx + jacobian[:, 1 + NX :] @ dp
        return _Point(event.t, x_plus.reshape(-1), event.dt, dx)


def _field(field: str, t: float, x: np.ndarray, start: np.ndarray) -> float:
    """One output field from an event time (s) and state."""
    if field == "t":
        return t
    if field == "range":
        return math.hypot(x[0] - start[0], x[2] - start[2])
    return x[STATE_NAMES.index(field)]


def _field_derivative(field: str, point: _Point, start: np.ndarray) -> np.ndarray:
    """d field / du (n,) at a point of the forward-sensitivity pass; the kick spot ``start`` is fixed."""
    if field == "t":
        return point.dt
    if field == "range":
        dx, dz = point.x[0] - start[0], point.x[2] - start[2]
        distance = math.hypot(dx, dz)
        if distance == 0.0:
            return np.full(point.dt.shape, math.nan)  # the range has no derivative on the kick spot
        return (dx * point.dx[0] + dz * point.dx[2]) / distance
    return point.dx[STATE_NAMES.index(field)]


def _bracketed_root(function, a: float, b: float, tolerance: float = 1e-13) -> float:
    """Root of f in [a, b] where f changes sign: Newton on f' with bisection as safeguard.

    ``function(tau)`` returns ``(f, df/dtau)``.
    """
    fa, _ = function(a)
    tau = 0.5 * (a + b)
    for _ in range(200):
        f, df = function(tau)
        if f == 0.0:
            return tau
        if (f < 0) == (fa < 0):
            a, fa = tau, f
        else:
            b = tau
        if b - a <= tolerance * max(1.0, abs(b)):
            break
        newton = tau - f / df if df != 0 else math.nan
        tau = newton if a < newton < b else 0.5 * (a + b)
    return tau
