"""Integrate the hybrid model with CasADi's integrators and exact event location.

Each phase is integrated with CasADi's ``cvodes`` (Adams, BDF in
:data:`BDF_PHASES`; functional iteration in the non-stiff
:data:`FUNCTIONAL_PHASES`, Newton in the others) or, for a phase left a DAE
(:data:`~soccer_casadi.model.hybrid.EXPLICIT_PHASES`), ``idas``, in steps of its ``max_step``
(:data:`~soccer_casadi.model.hybrid.FLIGHT_MAX_STEP`,
:data:`~soccer_casadi.model.hybrid.ROLL_MAX_STEP`, a
:data:`~soccer_casadi.model.hybrid.CONTACT_STEPS_PER_PERIOD`-th of the contact
period), and the guards are checked on a grid of :data:`CHECKS_PER_STEP` check
points a step, from the phase's start. One integrator call covers a chunk of
check points and returns the state at each (CVODES's dense output: no extra
steps), and one mapped guard Function in the same call gives the values and
rates of all the phase's guards there. A chunk ends at the first check point
past :data:`CHUNK_MARGIN` times the time the guards' quadratic extrapolation
puts their next crossing at (integration past an event is wasted, and costly
where a phase turns stiff past it: CONTACT once the slip has died, IDAS through
the ball's stop), at most :data:`LONGEST_CHUNK` steps; with no crossing in
sight it is as long as the last segment of the same phase took (one step at
first), then twice as long each call. A crossing predicted within a share
(:data:`PROBE_SHARE`) of the next check interval (a lift-off microseconds
after a slip) is looked for on that span alone first. Every guard is checked
on every interval between check points:

* a guard that was positive and is not any more has crossed: the crossing is
  bracketed;
* a guard that stayed positive but whose rate turned from - to + has a minimum
  inside the interval: the minimum is located and, if the guard dipped to <= 0
  there, the first crossing is bracketed before it (two crossings in one
  interval are caught);
* a guard that is not armed (just fired, or started negative) is watched for an
  interior maximum above zero in the same way.

A rate whose change of its guard over the interval is rounding (a constant
guard's) turns no extremum. The sign changes of one interval are closed
together (the first zero of their minimum); extrema are looked for only before
that, so no search integrates past an event.

Why no event is skipped: the check points include the grid, relative to the
phase's start, of the internal steps of the step-by-step scheme this replaced
(which restarted the integrator at each one and checked the guards there), and
the guards are checked at all of them with the same tests. A guard is
therefore missed only if it has two extrema inside one check interval (a
:data:`CHECKS_PER_STEP`-th of the ``max_step`` the step sizes of
:mod:`soccer_casadi.model.hybrid` are chosen for); a single extremum shows as
a sign change of the guard's rate between two check points.

Brackets are closed by safeguarded Newton iteration to 1e-12 s
(:meth:`_Run._guard_root`), started from the root of the cubic Hermite
interpolant of the guards on the bracketing check interval, nudged to the
fired side; the search stops at an iterate on the fired side whose Newton step
back is below half the tolerance, so a root typically costs two integrations
(one from the check point, one of ~1e-11 s from the first iterate, in a
single first step: :data:`SHORT_SPAN`). Iterates
are integrated from the check point before the crossing (from the segment's
start in its first step, as the step-by-step scheme did), then from the
latest iterate on either side of the root. Output samples are integrated
separately, from the last step point before them (and on from one another on
the output grid when ``dt`` < ``max_step``), and never feed back: the check
grid and the chunks depend only on the phase's start, the run's earlier
segments and ``t_end``, so the events (and every state the events are
computed from) are bitwise the same for any output sampling ``dt``.

After an event that keeps the phase (an apex, a passive mark), the guards that
were disarmed before it and its own stay disarmed until they are positive
again, as in the C event engine (``se_disarm_after``). One that keeps the
state as well (the apex) is recorded on the way: the integration goes on
through it in the same chunk, on the same check grid, and the passive guards
do not size the chunks.

Integrators are built once per phase structure (the phase's DAE, guards, step
bound and tolerances) and shared by every :class:`Simulator` of that structure;
:func:`simulate` keeps the last few simulators by scenario. They are evaluated
in place on NumPy arrays (CasADi's Function buffers), without DM conversions:
a Python-level Function call costs about 30 us, a buffer evaluation 0.2 us.
"""

from __future__ import annotations

import bisect
import math
import re
import threading
from collections import OrderedDict
from typing import Callable

import casadi as ca
import numpy as np

from soccer_casadi.model import hybrid
from soccer_casadi.model.casadi_lock import BUILD_LOCK, builds_expressions
from soccer_casadi.model.components import STOP, Phase
from soccer_casadi.errors import SimulationError
from soccer_casadi.model.automaton import EVENT_TIME_TOLERANCE
from soccer_casadi.model.hybrid import NX, HybridModel, PhaseModel, default_components, parameter_specs
from soccer_casadi.model.params import Kick, Scenario
from soccer_casadi.model.structure import structure_of
from soccer_casadi.simulation.trajectory import Event, Trajectory

_MAX_ROOT_ITERATIONS = 100
#: Most events one simulation may have before it is declared runaway.
MAX_EVENTS = 10_000
#: Steps in a phase's first integrator call with no crossing predicted, and the most in
#: one call: each further call of the same phase segment takes twice as many.
FIRST_CHUNK = 1
LONGEST_CHUNK = 64
#: Check points per ``max_step``: the guards are tested at each (in the same integrator
#: call, from its dense output), so a bracket is this much shorter than a step.
CHECKS_PER_STEP = 8
#: A chunk ends at the first check point past this many times the predicted time of
#: the next crossing (:func:`_predicted_crossing`).
CHUNK_MARGIN = 1.5
#: A crossing predicted (times :data:`CHUNK_MARGIN`) within this share of the next check
#: interval is looked for by :meth:`_Run._probe` first, on that span alone.
PROBE_SHARE = 0.5
#: Output samples in one integrator call at most.
LONGEST_SAMPLE_RUN = 512
#: A run of output samples may go this share past the last sample it is for (up to the
#: next of :data:`_RUN_SIZES`) rather than take a second call, in the non-stiff
#: :data:`FUNCTIONAL_PHASES` only: past a rolling ball's rest, in its regularised stop,
#: CVODES took 1.4 s of CPU for 0.7 s of a run (a grass kick at 17 m/s, 25 deg).
SAMPLE_OVERRUN = 0.25
#: Samples per call of the mapped output Functions (accelerations and forces).
_OUTPUT_BLOCK = 256
#: Simulators :func:`simulate` keeps (the most recently used ones).
_SIMULATOR_CACHE_SIZE = 8
#: Phases whose CVODES solves its corrector by functional iteration (no Jacobian, no
#: linear solve: 25 % cheaper a call in FLIGHT and STICK). The others keep Newton:
#: CONTACT's friction regularisation and ROLL's regularised stop are stiff, and in KICK
#: the constant and the half-sine foot launched 1.2e-9 apart (relative) with it, 8.8e-10
#: with Newton.
FUNCTIONAL_PHASES = frozenset({Phase.FLIGHT, Phase.STICK})
#: Phases CVODES integrates by BDF rather than Adams: ROLL, whose chunk through the rest
#: event runs into the regularised stop, stiff past Adams' stability (12 grass kicks:
#: ROLL 4-6 ms each by BDF; by Adams the same but 25 and 32 ms for two of them).
BDF_PHASES = frozenset({Phase.ROLL})
#: Phases a root search may integrate backwards in, from the fired end of its bracket
#: towards the root (when that is much nearer than the positive end). Not CONTACT, STICK
#: or ROLL: their regularised friction draws the slip to its floor within microseconds,
#: so the state past a stick has forgotten when the slip got there, and integrating back
#: from it located a stick 1.8e-6 s late (v0 27.75 m/s, 68 deg, 1 deg on turf; the
#: forward iterates put it at 4.3014422 s, as a run that ends just after it does).
BACKWARD_PHASES = frozenset({Phase.FLIGHT})
#: Spans (s) up to this long (the Newton iterates of a root search, ~1e-11 s) are
#: integrated in one first step of the whole span (CVODES ``step0``, no initial
#: step estimate) with functional iteration: a third of a restart's cost. The error
#: test still holds; a failed step is retried shorter.
SHORT_SPAN = 1e-8


class _Buffered:
    """A CasADi Function evaluated in place on NumPy arrays through its buffer.

    One set of arrays per thread. A call copies the arguments into the input
    arrays and returns the output arrays themselves (column-major views of the
    outputs), overwritten by the next call in the same thread.

    Parameters
    ----------
    function : casadi.Function
        Dense inputs and outputs.
    """

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self._local = threading.local()

    def _slot(self) -> tuple:
        f = self.function
        buffer, evaluate = f.buffer()
        inputs = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        outputs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, array in enumerate(inputs):
            buffer.set_arg(i, memoryview(array))
        for i, array in enumerate(outputs):
            buffer.set_res(i, memoryview(array))
        views = [
            array.reshape((f.size1_out(i), f.size2_out(i)), order="F") if f.size2_out(i) > 1 else array
            for i, array in enumerate(outputs)
        ]
        slot = (buffer, evaluate, inputs, views)
        self._local.slot = slot
        return slot

    def __call__(self, *args) -> list[np.ndarray]:
        slot = getattr(self._local, "slot", None) or self._slot()
        _, evaluate, inputs, outputs = slot
        for array, value in zip(inputs, args):
            array[:] = value
        evaluate()
        return outputs


def _integrator_failure(phase: Phase, t0: float, failure: RuntimeError) -> SimulationError:
    """The :class:`SimulationError` of a CVODES/IDAS failure in ``phase`` started at ``t0``."""
    found = re.search(r"(CVode|IDA\w*) returned \"(\w+)\"", str(failure))
    reason = f"{found.group(1)} returned {found.group(2)}" if found else "the integrator stopped"
    return SimulationError(f"the {phase.name.lower()} integrator failed at t = {t0:.6g} s: {reason}")


class _Integrators:
    """The CasADi Functions of one phase structure, shared by every simulator of it.

    Parameters
    ----------
    model : HybridModel
    pm : PhaseModel
    rtol, atol : float
        Integrator tolerances.
    options : dict
        Extra CasADi integrator options.

    Attributes
    ----------
    advance : casadi.Function
        ``(x, p, t0, h) -> (x(t0 + h), guard values, guard rates)``, differentiable
        (CVODES/IDAS forward sensitivities).
    guards : casadi.Function
        ``(t, x, p) -> (guard values, guard rates)``.
    """

    @builds_expressions
    def __init__(self, model: HybridModel, pm: PhaseModel, rtol: float, atol: float, options: dict) -> None:
        dae = pm.dae
        tau = ca.SX.sym("tau")
        t0 = ca.SX.sym("t0")
        h = ca.SX.sym("h")
        time = t0 + tau * h
        ode = ca.substitute(dae["ode"], dae["t"], time) * h
        alg = ca.substitute(dae["alg"], dae["t"], time)
        self._scaled = {"t": tau, "x": dae["x"], "p": ca.vertcat(dae["p"], t0, h), "ode": ode}
        # a failed evaluation becomes one SimulationError naming the phase and time: CasADi's and
        # SUNDIALS' own warnings would only print more lines before it
        opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 200_000, "disable_internal_warnings": True,
                "show_eval_warnings": False}
        if dae["z"].numel():
            self._scaled.update({"z": dae["z"], "alg": alg})
            self._plugin = "idas"
        else:
            self._plugin = "cvodes"
            # Adams is the accurate choice for these non-stiff phases (measured: 4x
            # smaller global error than BDF at the same tolerance on a vacuum flight).
            # BDF would take CONTACT's ~10 us friction mode in 26 % fewer steps (0.87 ms
            # against 1.22 ms a grass bounce) but broke the beta -> -beta mirror of the
            # event times to 1.7e-7 s, where Adams keeps 3e-8 s.
            opts["linear_multistep_method"] = "bdf" if pm.phase in BDF_PHASES else "adams"
            if pm.phase in FUNCTIONAL_PHASES:
                opts["nonlinear_solver_iteration"] = "functional"
        opts.update(options)
        self._options = opts
        self._name = pm.phase.name.lower()
        self._algebraic = pm.algebraic if dae["z"].numel() else None
        t, x, p = model.t, model.x, model.p
        self.guards = ca.Function(
            f"guards_{self._name}",
            [t, x, p],
            [ca.vertcat(*[g.value(t, x, p) for g in pm.guards]), ca.vertcat(*[g.rate(t, x, p) for g in pm.guards])],
        )
        self.advance = self._grid_function(1, with_guards=True, name=f"advance_{self._name}")
        short = {"step0": 1.0}  # the scaled time's whole span
        if self._plugin == "cvodes":
            short["nonlinear_solver_iteration"] = "functional"
        self.short = _Buffered(self._grid_function(1, True, f"short_{self._name}", {**opts, **short}))
        self._grids: dict[tuple[int, bool], _Buffered] = {}

    def _grid_function(self, n: int, with_guards: bool, name: str, options: dict | None = None) -> ca.Function:
        """``(x, p, t0, h) -> states at t0 + k h, k = 1..n`` (NX x n), with the guards there if asked.

        ``options`` replace the integrator options of the phase.
        """
        options = self._options if options is None else options
        integrator = ca.integrator(f"{name}_integrator", self._plugin, self._scaled, 0.0, [float(k) for k in range(1, n + 1)], options)
        X = ca.MX.sym("x", NX)
        P = ca.MX.sym("p", self._scaled["p"].numel() - 2)
        T0 = ca.MX.sym("t0")
        H = ca.MX.sym("h")
        call = {"x0": X, "p": ca.vertcat(P, T0, H)}
        if self._algebraic is not None:
            call["z0"] = self._algebraic(T0, X, P)
        states = integrator(**call)["xf"]
        outputs = [states]
        if with_guards:
            times = T0 + H * ca.DM([[float(k) for k in range(1, n + 1)]])
            values, rates = self.guards.map(n)(times, states, ca.repmat(P, 1, n))
            outputs += [values, rates]
        return ca.Function(name, [X, P, T0, H], outputs)

    def grid(self, n: int, with_guards: bool) -> _Buffered:
        """The buffered :meth:`_grid_function` of ``n`` points, built on first use."""
        key = (n, with_guards)
        found = self._grids.get(key)
        if found is None:
            with BUILD_LOCK:
                found = self._grids.get(key)
                if found is None:
                    function = self.advance if key == (1, True) else self._grid_function(n, with_guards, f"grid{n}_{self._name}")
                    found = self._grids[key] = _Buffered(function)
        return found


#: Integrator sets (per phase structure), output Functions (per phase structure) and
#: simulators (per scenario) kept in this process, each the most recently used ones.
_INTEGRATORS: OrderedDict[tuple, _Integrators] = OrderedDict()
_OUTPUTS: OrderedDict[tuple, _Buffered] = OrderedDict()
_CACHE_SIZE = 64
_CACHE_LOCK = threading.Lock()


def _cached(cache: OrderedDict, key: tuple, build: Callable[[], object], size: int = _CACHE_SIZE):
    """``cache[key]``, built by ``build()`` if missing; the least recently used entries beyond ``size`` are dropped."""
    with _CACHE_LOCK:
        found = cache.get(key)
        if found is not None:
            cache.move_to_end(key)
            return found
    built = build()
    with _CACHE_LOCK:
        found = cache.setdefault(key, built)
        cache.move_to_end(key)
        while len(cache) > size:
            cache.popitem(last=False)
    return found


@builds_expressions
def _structure_key(model: HybridModel, pm: PhaseModel, rtol: float, atol: float, options: dict) -> tuple:
    """What the integrators of a phase are a function of: its DAE, guards, step bound, tolerances, options."""
    t, x, p, dae = model.t, model.x, model.p, pm.dae
    values = [g.value(t, x, p) for g in pm.guards]
    rates = [g.rate(t, x, p) for g in pm.guards]
    algebraic = pm.algebraic(t, x, p)
    structure = ca.Function("structure", [dae["t"], dae["x"], dae["z"], dae["p"]], [dae["ode"], dae["alg"], algebraic, *values, *rates])
    return (pm.phase, structure.serialize(), pm.max_step, rtol, atol, repr(sorted(options.items())))


def _integrators(model: HybridModel, pm: PhaseModel, rtol: float, atol: float, options: dict | None = None) -> _Integrators:
    """The shared :class:`_Integrators` of the structure of phase ``pm``."""
    options = options or {}
    key = _structure_key(model, pm, rtol, atol, options)
    return _cached(_INTEGRATORS, key, lambda: _Integrators(model, pm, rtol, atol, options))


@builds_expressions
def _outputs(model: HybridModel, pm: PhaseModel) -> _Buffered:
    """``(t, x, p) -> (acceleration, forces...)`` of phase ``pm`` over :data:`_OUTPUT_BLOCK` samples, shared per structure."""
    t, x, p = model.t, model.x, model.p
    forces = pm.forces(t, x, p)
    forces = list(forces) if isinstance(forces, (list, tuple)) else [forces]
    pointwise = ca.Function(f"outputs_{pm.phase.name.lower()}", [t, x, p], [pm.rhs(t, x, p)[3:6], *forces])

    def build() -> _Buffered:
        T = ca.SX.sym("t", 1, _OUTPUT_BLOCK)
        X = ca.SX.sym("x", NX, _OUTPUT_BLOCK)
        P = ca.SX.sym("p", p.numel())
        block = pointwise.map(_OUTPUT_BLOCK)(T, X, ca.repmat(P, 1, _OUTPUT_BLOCK))
        block = list(block) if isinstance(block, (list, tuple)) else [block]
        return _Buffered(ca.Function(f"{pointwise.name()}_block", [T, X, P], block))

    return _cached(_OUTPUTS, (pm.phase, pointwise.serialize()), build)


class PhaseStepper:
    """One phase: integrate over a span, or over a grid, and evaluate all its guards and their rates.

    Parameters
    ----------
    phase_model : PhaseModel
    integrators : _Integrators
        The phase structure's shared integrators.

    Attributes
    ----------
    phase_model : PhaseModel
    advance_function : casadi.Function
        ``(x, p, t0, h) -> (x(t0 + h), guard values, guard rates)``, differentiable
        (CVODES/IDAS forward sensitivities).
    guards : casadi.Function
        ``(t, x, p) -> (guard values, guard rates)``.
    """

    def __init__(self, phase_model: PhaseModel, integrators: _Integrators) -> None:
        self.phase_model = phase_model
        self._integrators = integrators
        self.advance_function = integrators.advance
        self.guards = integrators.guards
        self._advance = integrators.grid(1, with_guards=True)
        self._short = integrators.short
        self._guards = _Buffered(integrators.guards)
        self._resets: list[_Buffered | None] = [None] * len(phase_model.guards)

    def _failure(self, t0: float, failure: RuntimeError) -> SimulationError:
        return _integrator_failure(self.phase_model.phase, t0, failure)

    def advance(self, x: np.ndarray, p: np.ndarray, t0: float, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """State (9,) after ``h`` seconds from (t0, x), with the guard values and rates there (new arrays)."""
        if h == 0.0:
            return (np.array(x, dtype=float), *self.guard_state(t0, x, p))
        try:
            xf, values, rates = (self._short if h <= SHORT_SPAN else self._advance)(x, p, t0, h)
        except RuntimeError as failure:
            raise self._failure(t0, failure) from None
        return xf.copy(), values.copy(), rates.copy()

    def guard_state(self, t: float, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values and rates of every guard of the phase at (t, x) (new arrays)."""
        values, rates = self._guards(t, x, p)
        return values.copy(), rates.copy()

    def reset(self, j: int, t: float, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, int]:
        """Guard j's reset at (t, x): the state after it (new array) and the next phase's code (or STOP)."""
        if self._resets[j] is None:
            self._resets[j] = _Buffered(self.phase_model.guards[j].reset)
        x_plus, code = self._resets[j](t, x, p)
        return x_plus.copy(), int(round(float(code[0])))

    def chunk(self, x: np.ndarray, p: np.ndarray, t0: float, h: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """States (9, n) at t0 + k h, k = 1..n, in one integration from (t0, x), with guard values and rates there (ng, n)."""
        try:
            states, values, rates = self._integrators.grid(n, with_guards=True)(x, p, t0, h)
        except RuntimeError as failure:
            raise self._failure(t0, failure) from None
        return states.reshape((NX, n), order="F").copy(), values.reshape((-1, n), order="F").copy(), rates.reshape((-1, n), order="F").copy()

    def samples(self, x: np.ndarray, p: np.ndarray, t0: float, h: float, n: int) -> np.ndarray:
        """States (9, n) at t0 + k h, k = 1..n, in one integration from (t0, x)."""
        try:
            (states,) = self._integrators.grid(n, with_guards=False)(x, p, t0, h)
        except RuntimeError as failure:
            raise self._failure(t0, failure) from None
        return states.reshape((NX, n), order="F").copy()


def phase_stepper(
    model: HybridModel, pm: PhaseModel, rtol: float, atol: float, options: dict | None = None
) -> PhaseStepper:
    """The integrators of one phase with its guards, as a :class:`PhaseStepper`.

    Parameters
    ----------
    model : HybridModel
    pm : PhaseModel
        The phase to integrate.
    rtol, atol : float
        Integrator tolerances.
    options : dict, optional
        Extra CasADi integrator options (e.g. ``{"quad_err_con": True}``).
    """
    return PhaseStepper(pm, _integrators(model, pm, rtol, atol, options))


class Simulator:
    """A hybrid model with its phase steppers, ready to simulate many times.

    Parameters
    ----------
    model : HybridModel
    rtol, atol : float
        Integrator tolerances (relative, absolute).
    """

    @builds_expressions
    def __init__(self, model: HybridModel, rtol: float = 1e-10, atol: float = 1e-10) -> None:
        self.model = model
        self._grip = ca.Function("grip", [model.x, model.p], [model.rolling_reset()]) if model.has_ground else None
        self._steppers = {
            phase: phase_stepper(model, pm, rtol, atol)
            for phase, pm in model.phases.items()
            if phase != Phase.REST
        }
        self._outputs: dict[Phase, _Buffered] = {}

    def outputs(self, phase: Phase) -> _Buffered:
        """``(t, x, p) -> (acceleration, forces...)`` of ``phase`` mapped over a block of samples, buffered."""
        found = self._outputs.get(phase)
        if found is None:
            found = self._outputs[phase] = _outputs(self.model, self.model.phases[phase])
        return found

    def integrate_phase(self, phase: Phase, x0, duration: float, t0: float = 0.0, p=None) -> np.ndarray:
        """State after ``duration`` seconds in one phase, its guards ignored.

        For reading a model where an event would have switched it, e.g. the
        flight continued below y = 0 as the seed paper read its Table 1.

        Parameters
        ----------
        phase : Phase
        x0 : array_like
            State at ``t0`` (9,).
        duration : float
            Integration span (s), >= 0.
        t0 : float
            Start time (s).
        p : array_like, optional
            Parameter vector; defaults to the nominal values.
        """
        p = self.model.layout.values() if p is None else np.asarray(p, dtype=float).reshape(-1)
        return self._steppers[phase].advance(np.asarray(x0, dtype=float).reshape(-1), p, t0, duration)[0]

    def run(
        self,
        p: np.ndarray | None = None,
        x0: np.ndarray | None = None,
        t_end: float | None = None,
        dt: float | None = None,
        progress: Callable[[float], None] | None = None,
        kick: Kick | None = None,
    ) -> Trajectory:
        """Simulate from ``x0`` at t = 0 until ``t_end``, a stop, or rest.

        Parameters
        ----------
        p : numpy.ndarray, optional
            Parameter vector (SI); defaults to the model's nominal values.
        x0 : numpy.ndarray, optional
            Initial state (9,). By default the kick starts the run through the
            model's launch map (:mod:`soccer_casadi.model.launch`), which also
            puts the foot's force of a kick phase into ``p``.
        t_end : float, optional
            Final time (s); defaults to the scenario's settings.
        dt : float, optional
            Output sampling interval (s); defaults to the scenario's settings.
        progress : callable, optional
            Called with the fraction of ``t_end`` done after each step.
        kick : Kick, optional
            The kick launched when ``x0`` is not given (its v0, angles, spin and
            position); defaults to the scenario's.

        Returns
        -------
        Trajectory
        """
        model = self.model
        settings = model.scenario.settings
        p = model.layout.values() if p is None else np.asarray(p, dtype=float).reshape(-1)
        x = None if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
        t_end = settings.t_end if t_end is None else float(t_end)
        dt = settings.dt if dt is None else float(dt)
        if p.shape != (len(model.layout.specs),) or (x is not None and x.shape != (NX,)):
            raise SimulationError(f"expected {len(model.layout.specs)} parameters and {NX} states")
        if not np.all(np.isfinite(p)) or (x is not None and not np.all(np.isfinite(x))):
            raise SimulationError("parameters and initial state must be finite numbers")
        if not (math.isfinite(t_end) and t_end > 0 and math.isfinite(dt) and dt > 0):
            raise SimulationError(f"t_end and dt must be > 0 s, got t_end={t_end!r}, dt={dt!r}")
        if x is None:
            x, p, phase = model.launch.start(p, kick)
        else:
            phase = model.launch.phase_of(x, p)
        run = _Run(self, p)
        if phase == STOP:  # at or below y = 0 and not rising, without a ground: touched down at t = 0
            flight = model.phases[Phase.FLIGHT]
            run.fire(flight, [g.name for g in flight.guards].index("touchdown"), 0.0, x)
            return run.trajectory()
        if phase == Phase.ROLL:
            x = np.asarray(self._grip(x, p), dtype=float).reshape(-1)
        run.sample(0.0, x, phase)
        t = 0.0
        grid = _OutputGrid(dt, t_end)
        disarmed: set[int] = set()
        while t < t_end and phase != Phase.REST:
            stepper = self._steppers[phase]
            pm = stepper.phase_model
            g, r = stepper.guard_state(t, x, p)
            immediate = run.immediate_event(g, r, disarmed, self.model.automaton.passive_guards(phase))
            if immediate is not None:
                phase, x, disarmed, stop = run.fire(pm, immediate, t, x, disarmed)
                if stop:
                    break
                continue
            t_start = t
            t, x, hit, disarmed, checks, marks = run.segment(stepper, t, x, (g, r), disarmed, t_end, progress)
            bounds = [t_start, *(mark[0] for mark in marks), t]
            times = [
                time
                for k in range(len(bounds) - 1)
                for time in grid.inside(bounds[k], bounds[k + 1], closed=hit is None and k == len(bounds) - 2)
            ]
            run.sample_segment(stepper, checks, times, dt, marks)
            if hit is None:
                continue
            phase, x, disarmed, stop = run.fire(pm, hit, t, x, disarmed)
            if stop:
                break
        if t >= t_end and run.times[-1] < t:
            run.sample(t, x, phase)  # t_end off the output grid
        return run.trajectory()


class _OutputGrid:
    """The output times k * dt (k = 1, 2, ...) up to t_end."""

    def __init__(self, dt: float, t_end: float) -> None:
        self.dt = dt
        self.t_end = t_end

    def inside(self, t0: float, t1: float, closed: bool) -> list[float]:
        """Grid times in (t0, t1), or in (t0, t1] if ``closed``; a time within
        rounding of t1 is t1 itself, and one within rounding of t0 was t0's."""
        tol = 1e-12 * max(1.0, abs(t1))
        first = max(1, math.floor(t0 / self.dt) - 1)
        last = math.floor(min(t1, self.t_end) / self.dt) + 2
        time = np.arange(first, last + 1) * self.dt
        keep = (time <= t1 + tol) & (time <= self.t_end + tol) & (time > t0 + tol)
        keep &= (time < t1 - tol) | (closed & (np.abs(time - t1) <= tol))
        return np.minimum(time[keep], t1).tolist()


class _Run:
    """The bookkeeping of one simulation: guard search, events and samples."""

    def __init__(self, simulator: Simulator, p: np.ndarray) -> None:
        self.simulator = simulator
        self.model = simulator.model
        self.p = p
        self.times: list[float] = []
        self.states: list[np.ndarray] = []
        self.phases: list[int] = []
        self.events: list[Event] = []
        #: Check intervals the last segment of each phase took to its event.
        self._intervals: dict[Phase, int] = {}

    # -- guards -------------------------------------------------------------
    @staticmethod
    def immediate_event(g: np.ndarray, r: np.ndarray, disarmed: set[int], passive: frozenset[int]) -> int | None:
        """The first guard (not disarmed) that fires at once when a phase begins, or None.

        A guard on the fired side (``g <= 0``) that is not leaving it (``r <= 0``) has crossed:
        falling (``r < 0``), or below zero and flat (``g < 0``, ``r == 0``: a ball that enters
        ROLL already slower than ``stop_speed`` with no speed at all comes to rest, whatever the
        sign of a rounding error). Only a guard exactly at zero and flat does not fire: it starts
        on its surface (the touchdown guard y = 0 of a ball lifting off the ground, vy = 0).
        A passive guard (in ``passive``: it only marks an instant, the apex, the goal line) fires
        only if it starts exactly on its surface and falling (``g == 0``, ``r < 0``: a level
        launch's apex); one already below zero was passed before the phase began (a downward
        launch has no apex). ``se_immediate`` of ``fmu/soccer_events.c`` is the same rule for
        the C engines.
        """
        for j in range(len(g)):
            if j in disarmed:
                continue
            if j in passive:
                if g[j] == 0.0 and r[j] < 0.0:
                    return j
            elif g[j] <= 0.0 and r[j] <= 0.0 and (g[j] < 0.0 or r[j] < 0.0):
                return j
        return None

    def segment(
        self,
        stepper: PhaseStepper,
        t: float,
        x: np.ndarray,
        start: tuple[np.ndarray, np.ndarray],
        disarmed: set[int],
        t_end: float,
        progress: Callable[[float], None] | None,
    ) -> tuple[float, np.ndarray, int | None, set[int], tuple[list[float], list[np.ndarray]], list[tuple[float, np.ndarray]]]:
        """Integrate one phase from (t, x) to its first event or to ``t_end``, chunk by chunk.

        An event that keeps the phase and the state (an apex: :meth:`_pass_through`)
        is recorded on the way and the chunk goes on through it, with the same
        check grid.

        The check points are :data:`CHECKS_PER_STEP` a ``max_step``, from the
        phase's start. A chunk ends at the first check point past
        :data:`CHUNK_MARGIN` times the time the guards' values, rates and
        curvature (from the last check interval) put their earliest crossing at
        (:func:`_predicted_crossing`): integrating past an event is wasted work,
        and costly where the phase turns stiff past it (CONTACT once the slip has
        died). With no crossing predicted it has room for as many steps as the
        last segment of the same phase in this run took (:data:`FIRST_CHUNK` if
        none), each further one twice as many; never more than
        :data:`LONGEST_CHUNK` steps. Chunk sizes are from :data:`_RUN_SIZES` (one
        integrator each), and a step shorter than the check spacing up to
        ``t_end`` is its own. All of this depends on the phase's start and
        ``t_end`` only.

        Parameters
        ----------
        stepper : PhaseStepper
        t : float
            Start time (s).
        x : numpy.ndarray
            State at ``t`` (9,).
        start : tuple of numpy.ndarray
            Guard values and rates at (t, x).
        disarmed : set of int
            Guards not armed at ``t``.
        t_end : float
            Final time (s).
        progress : callable or None
            Called with the fraction of ``t_end`` done after each chunk.

        Returns
        -------
        t, x, hit, disarmed, checks, marks
            The event time (s) and state, or ``t_end`` and the state there; the
            index of the guard that fired, or None; the guards not armed at the
            event or the end; the step points passed (the start and every
            :data:`CHECKS_PER_STEP`-th check point), as a list of times (s) and a
            list of states; the (time (s), state) of each event passed through.
        """
        g, r = start
        phase = stepper.phase_model.phase
        spacing = stepper.phase_model.max_step / CHECKS_PER_STEP
        n = CHECKS_PER_STEP << max(self._intervals.get(phase, FIRST_CHUNK) - 1, 0).bit_length()
        checks: tuple[list[float], list[np.ndarray]] = ([t], [x])
        marks: list[tuple[float, np.ndarray]] = []
        passive = self.model.automaton.passive_guards(phase)
        done = 0  # check points passed in this segment
        previous = None  # guard rates one check interval before t
        longest = LONGEST_CHUNK * CHECKS_PER_STEP  # halved after a failed chunk
        while t < t_end:
            room = min(longest, int((t_end - t) // spacing))
            if room > 0:
                # a passive guard's crossing (an apex) is passed through: it does not end a chunk
                due = CHUNK_MARGIN * _predicted_crossing(g, r, previous, disarmed | passive, spacing)
                if due <= PROBE_SHARE:
                    hit = self._probe(stepper, (t, x, g, r), due * spacing, disarmed, done, checks, passive)
                    if hit is not None:
                        t_event, x_event, j, _ = hit
                        self._intervals[phase] = len(checks[0])
                        return t_event, x_event, j, disarmed, checks, marks
                # to the first check point past the predicted time if there is one, else as grown
                count = _RUN_SIZES[bisect.bisect_left(_RUN_SIZES, due)] if due < room else math.inf
                if count > room:
                    count = _RUN_SIZES[bisect.bisect_right(_RUN_SIZES, min(n, room)) - 1]
                try:
                    states, values, rates = stepper.chunk(x, self.p, t, spacing, count)
                except SimulationError:
                    if count <= CHECKS_PER_STEP:
                        raise
                    # The failure may lie past an event, where the phase no longer holds:
                    # half the chunk again, down to one step (as the step-by-step
                    # scheme integrated), where a failure is the simulation's.
                    n = longest = count // 2
                    continue
                times = (t + spacing * np.arange(1, count + 1)).tolist()
                first = (-(done + 1)) % CHECKS_PER_STEP
            else:
                times = [t_end]
                x_end, g_end, r_end = stepper.advance(x, self.p, t, t_end - t)
                states, values, rates = x_end[:, None], g_end[:, None], r_end[:, None]
                first = 0
            hit, disarmed = self._scan_through(stepper, (t, x, g, r), (times, states, values, rates), disarmed, done, checks, marks)
            passed = len(times) if hit is None else hit[3]
            # the step points are where samples and root searches start from
            checks[0].extend(times[first:passed:CHECKS_PER_STEP])
            checks[1].extend(states[:, first:passed:CHECKS_PER_STEP].T)
            if hit is not None:
                t_event, x_event, j, _ = hit
                self._intervals[phase] = len(checks[0])
                return t_event, x_event, j, disarmed, checks, marks
            previous = rates[:, -2] if len(times) > 1 else r
            longest = LONGEST_CHUNK * CHECKS_PER_STEP
            t, x, g, r = times[-1], states[:, -1], values[:, -1], rates[:, -1]
            done += len(times)
            if progress is not None:
                progress(min(t / t_end, 1.0))
            n = 2 * n
        return t, x, None, disarmed, checks, marks

    def _probe(
        self, stepper: PhaseStepper, start: tuple, span: float, disarmed: set[int], done: int, steps: tuple, passive: frozenset[int]
    ) -> tuple[float, np.ndarray, int, int] | None:
        """The first event in (t, t + span] of ``start`` (t, x, guard values, guard rates), or None.

        ``span`` (s) is a share of the check interval (:data:`PROBE_SHARE`) where
        a guard's crossing is predicted close ahead (a lift-off right after a
        slip): integrated on its own and scanned as a check interval, it spares
        the integration to the next check point. A passive guard's event found
        there counts as none (it is passed through in the chunk).
        """
        t, x, g, r = start
        x1, g1, r1 = stepper.advance(x, self.p, t, span)
        hit = self._scan(stepper, t, x, [t + span], x1[:, None], (g, r), (g1[:, None], r1[:, None]), disarmed, done, steps)
        return None if hit is None or hit[2] in passive else hit

    def _scan_through(
        self, stepper: PhaseStepper, start: tuple, chunk: tuple, disarmed: set[int], done: int, steps: tuple, marks: list
    ) -> tuple[tuple[float, np.ndarray, int, int] | None, set[int]]:
        """:meth:`_scan` of a chunk, on through the events that keep the phase and the state.

        ``start`` is (t, x, guard values, guard rates) at the chunk's start,
        ``chunk`` its (times, states, guard values, guard rates); ``disarmed``,
        ``done`` and ``steps`` as for :meth:`_scan`. An event that keeps the phase
        and the state (:meth:`_pass_through`) is recorded, its (time (s), state)
        appended to ``marks``, and the scan goes on from it over the rest of the
        chunk. Returns the first other event (as :meth:`_scan`, the interval index
        counted from the chunk's start), or None, and the guards not armed there
        or at the chunk's end.
        """
        t, x, g, r = start
        times, states, values, rates = chunk
        start = (g, r)
        offset = 0  # the scan starts in the chunk's interval offset, at (t, x)
        while True:
            hit = self._scan(
                stepper, t, x, times[offset:], states[:, offset:], start,
                (values[:, offset:], rates[:, offset:]), disarmed, done + offset, steps,
            )
            if hit is None:
                return None, {j for j in disarmed if not np.any(values[j, offset:] > 0.0)}
            t_event, x_event, j, k = hit
            k += offset
            disarmed = {i for i in disarmed if not np.any(values[i, offset:k] > 0.0)}
            passed = self._pass_through(stepper, j, t_event, x_event, disarmed)
            if passed is None:
                return (t_event, x_event, j, k), disarmed
            disarmed, start, immediate = passed
            marks.append((t_event, x_event))
            if immediate is not None:
                return (t_event, x_event, immediate, k), disarmed
            t, x, offset = t_event, x_event, k

    def _pass_through(
        self, stepper: PhaseStepper, j: int, t: float, x: np.ndarray, disarmed: set[int]
    ) -> tuple[set[int], tuple[np.ndarray, np.ndarray], int | None] | None:
        """Record guard j's event at (t, x) if it keeps the phase and the state (a passive mark: the apex).

        Returns None (nothing recorded) for any other event, else the guards not
        armed after it (as :meth:`fire`), the guard values and rates there, and
        the guard that fires at once there (:meth:`immediate_event`) or None.
        """
        phase = stepper.phase_model.phase
        passive = self.model.automaton.passive_guards(phase)
        if j not in passive:
            return None
        x_plus, code = stepper.reset(j, t, x, self.p)
        if code != phase or not np.array_equal(x_plus, x):
            return None
        self._record(stepper.phase_model, j, code, t, x)
        disarmed = set(disarmed) | {j}
        g, r = stepper.guard_state(t, x, self.p)
        return disarmed, (g, r), self.immediate_event(g, r, disarmed, passive)

    def _scan(
        self,
        stepper: PhaseStepper,
        t: float,
        x: np.ndarray,
        times: list[float],
        states: np.ndarray,
        start: tuple[np.ndarray, np.ndarray],
        end: tuple[np.ndarray, np.ndarray],
        disarmed: set[int],
        done: int,
        steps: tuple[list[float], list[np.ndarray]],
    ) -> tuple[float, np.ndarray, int, int] | None:
        """The first event in a chunk: (time (s), state, guard index, interval index) or None.

        Finds, vectorised over the chunk, the intervals between check points where
        some guard crossed or may have (an interior extremum), and examines them in
        order with :meth:`first_crossing`, integrating from the check point
        before each, or in the segment's first step from its start, the first of
        ``steps`` (the segment had passed ``done`` check points at the chunk's
        start).
        """
        (g, r), (values, rates) = start, end
        ng, n = values.shape
        g0, r0 = np.empty((ng, n)), np.empty((ng, n))
        g0[:, 0], g0[:, 1:], r0[:, 0], r0[:, 1:] = g, values[:, :-1], r, rates[:, :-1]
        g1, r1 = values, rates
        armed = np.ones((ng, n), dtype=bool)
        for j in disarmed:
            # A disarmed guard is armed again from the first check point where it is positive.
            armed[j, 1:] = np.logical_or.accumulate(values[j, :-1] > 0.0)
            armed[j, 0] = False
        live = armed & (g0 > 0.0)
        down = g1 <= 0.0
        minimum, maximum = _turns(g0, r0, g1, r1, np.diff(np.concatenate([[t], times])))
        candidate = np.where(live, down | minimum, down & maximum)
        for k in np.flatnonzero(candidate.any(axis=0)):
            t0 = t if k == 0 else times[k - 1]
            x0 = x if k == 0 else states[:, k - 1]
            h = times[k] - t0
            # in the first step, from the segment's start (exact); then from the check point
            origin = (t0, x0) if done + k >= CHECKS_PER_STEP else (steps[0][0], steps[1][0])
            not_armed = {j for j in range(len(g)) if not armed[j, k]}
            hit = self.first_crossing(
                stepper, t0, x0, h, (g0[:, k], r0[:, k]), (g1[:, k], r1[:, k], states[:, k]), not_armed, origin
            )
            if hit is not None:
                j, tau, x_event = hit
                return t0 + tau, x_event, j, k
        return None

    def first_crossing(
        self,
        stepper: PhaseStepper,
        t0: float,
        x0: np.ndarray,
        h: float,
        start: tuple[np.ndarray, np.ndarray],
        end: tuple[np.ndarray, np.ndarray, np.ndarray],
        disarmed: set[int],
        origin: tuple[float, np.ndarray] | None = None,
    ) -> tuple[int, float, np.ndarray] | None:
        """The earliest guard crossing in (0, h]: (guard index, tau (s after t0), state) or None.

        ``start`` holds the guard values and rates at (t0, x0), ``end`` those at
        t0 + h and the state there; ``origin`` is the (time (s), state) the searches
        integrate from, at or before t0 ((t0, x0) if None). The guards that changed
        sign are closed together, as the first zero of their minimum; the other
        guards are tested at that root: a guard's interior extremum is looked for
        only before it, so no root search integrates past an event into a region
        the phase does not hold in.
        """
        (g0, r0), (g1, r1, x1) = start, end
        origin = (t0, x0) if origin is None else origin
        live = [g0[j] > 0.0 and j not in disarmed for j in range(len(g0))]
        crossed = [j for j in range(len(g0)) if live[j] and g1[j] <= 0.0]
        best = None
        span, g_end, rate_end, x_end = h, g1, r1, x1
        if crossed:
            best = self._guard_root(stepper, crossed, t0, 0.0, h, (g0, r0), (g1, r1, x1), origin)
            span, x_end = best[1], best[2]
            g_end, rate_end = stepper.guard_state(t0 + span, x_end, self.p)
        minimum, maximum = _turns(g0, r0, g_end, rate_end, span)
        for j in range(len(g0)):
            if best is not None and j == best[0]:
                continue
            bracket = None
            if live[j] and g_end[j] <= 0.0 and j not in crossed:
                bracket = (0.0, span, (g0, r0), (g_end, rate_end, x_end), origin)
            elif (live[j] and minimum[j]) or (not live[j] and g_end[j] <= 0.0 and maximum[j]):
                # One extremum before the end: located; a minimum at or below zero, or a
                # maximum above it with the guard at or below zero at the end, is a crossing.
                tau_x, x_x, g_x, r_x = self._rate_root(stepper, j, t0, span, r0[j], rate_end[j], origin)
                if live[j] and g_x[j] <= 0.0:
                    bracket = (0.0, tau_x, (g0, r0), (g_x, r_x, x_x), origin)
                elif not live[j] and g_x[j] > 0.0:
                    bracket = (tau_x, span, (g_x, r_x), (g_end, rate_end, x_end), (t0 + tau_x, x_x))
            if bracket is None:
                continue
            hit = self._guard_root(stepper, [j], t0, *bracket)
            if best is None or hit[1] < best[1]:
                best = hit
        return best

    def _rate_root(
        self, stepper: PhaseStepper, j: int, t0: float, h: float, r0: float, r1: float, origin: tuple[float, np.ndarray]
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Where guard j's rate changes sign in (0, h) after t0: Illinois regula falsi, to 1e-9 s.

        Each iterate is integrated from ``origin`` (time (s), state, at or before
        t0), then from the latest iterate on the side of the start (forward, over
        ever shorter spans). Returns (tau, state, guard values, guard rates) there.
        """
        a, b, ra, rb = 0.0, h, r0, r1
        ts, xs = origin
        side = 0
        for _ in range(_MAX_ROOT_ITERATIONS):
            c = b - rb * (b - a) / (rb - ra) if rb != ra else 0.5 * (a + b)
            if not a < c < b:
                c = 0.5 * (a + b)
            xc, _, r = stepper.advance(xs, self.p, ts, t0 + c - ts)
            rc = r[j]
            if (rc > 0) == (rb > 0):
                b, rb = c, rc
                if side == -1:
                    ra *= 0.5
                side = -1
            else:
                a, ra, ts, xs = c, rc, t0 + c, xc
                if side == 1:
                    rb *= 0.5
                side = 1
            if b - a < 1e-9:
                break
        tau = 0.5 * (a + b)
        return (tau, *stepper.advance(xs, self.p, ts, t0 + tau - ts))

    def _guard_root(
        self,
        stepper: PhaseStepper,
        guards: list[int],
        t0: float,
        a: float,
        b: float,
        at_a: tuple[np.ndarray, np.ndarray],
        at_b: tuple[np.ndarray, np.ndarray, np.ndarray],
        origin: tuple[float, np.ndarray],
    ) -> tuple[int, float, np.ndarray]:
        """The first zero in (t0 + a, t0 + b] of the ``guards``, all > 0 at a and some <= 0 at b.

        ``at_a`` holds every guard's value and rate at a, ``at_b`` those at b and
        the state there; ``origin`` is the (time (s), state) the first iterate is
        integrated from, at or before t0 + a. The search is safeguarded Newton on
        the bracket of the guards' minimum: the first iterate is the earliest root
        of the guards' cubic Hermite interpolants on [a, b], nudged as below; each further one is
        integrated from the latest iterate on the positive side (all guards > 0),
        or from ``origin`` before there is one, or (in :data:`BACKWARD_PHASES`) back
        from the fired end once that is an iterate and four times nearer. From an iterate on the fired side
        the next is the latest Newton root of the fired guards; from one on the
        positive side, the earliest zero of the guards' quadratic extrapolations
        (their curvature from the two latest positive iterates; Newton without
        them); both nudged 0.4 tolerance past the root, to the fired side. The
        search ends at an iterate on the fired side whose Newton steps back are all
        at most half the tolerance (the first zero lies within the tolerance before
        it), or once the bracket is shorter than the tolerance. A step that leaves
        the bracket (a guard flat on the fired side) is replaced by the one from
        the positive end, then by the root of the minimum's Hermite cubic on the
        bracket, or by the bracket's midpoint if these did not halve it in two
        iterations.

        Returns
        -------
        j, tau, x
            The guard that fired (the one whose zero is the earliest), the time
            (s after t0) and the state there, on the fired side.
        """
        tolerance = EVENT_TIME_TOLERANCE
        nudge = 0.4 * tolerance
        ga, ra = at_a[0][guards], at_a[1][guards]
        gb, rb, xb = at_b[0][guards], at_b[1][guards], at_b[2]
        ts, xs = origin
        tau = min(_hermite_root(a, b, ga[i], ra[i], gb[i], rb[i]) for i in range(len(guards)) if gb[i] <= 0.0) + nudge
        previous = None  # (time, rates) of the positive iterate before a
        searched = False  # b is an iterate's
        lengths = [math.inf, b - a]
        backward = stepper.phase_model.phase in BACKWARD_PHASES
        for _ in range(_MAX_ROOT_ITERATIONS):
            if backward and searched and b - tau < 0.25 * (t0 + tau - ts):
                # much nearer the fired end than the positive one: back from there
                x, g, r = stepper.advance(xb, self.p, t0 + b, tau - b)
            else:
                x, g, r = stepper.advance(xs, self.p, ts, t0 + tau - ts)
            g, r = g[guards], r[guards]
            if g.min() > 0.0:
                previous = (a, ra)
                a, ga, ra, ts, xs = tau, g, r, t0 + tau, x
                tau = math.inf
            else:
                b, gb, rb, xb, searched = tau, g, r, x, True
                back = _newton_back(g, r)
                if back <= 0.5 * tolerance:
                    break
                tau = b - back + nudge
            if b - a <= tolerance:
                break
            if not a < tau < b:
                curvature = 0.0 if previous is None else (ra - previous[1]) / (a - previous[0])
                tau = a + min(_first_zero(ga[i], ra[i], curvature[i] if previous else 0.0) for i in range(len(guards))) + nudge
            if not a < tau < b:
                k, m = int(np.argmin(ga)), int(np.argmin(gb))
                tau = _hermite_root(a, b, ga[k], ra[k], gb[m], rb[m]) if b - a <= 0.5 * lengths[-2] else 0.5 * (a + b)
                lengths.append(b - a)
        fired = [i for i in range(len(guards)) if gb[i] <= 0.0]
        first = max(fired, key=lambda i: (gb[i] / rb[i] if rb[i] < 0.0 else math.inf, -i))
        return guards[first], b, xb

    # -- events and samples --------------------------------------------------
    def fire(self, pm: PhaseModel, j: int, t: float, x: np.ndarray, disarmed: frozenset[int] | set[int] = frozenset()):
        """Apply guard j's reset at time t: (next phase, state, disarmed guards, stop?).

        ``disarmed`` holds the guards not armed just before the event.
        """
        stepper = self.simulator._steppers[pm.phase]
        x_plus, code = stepper.reset(j, t, x, self.p)
        after = self._record(pm, j, code, t, x)
        if after is None:
            self.sample(t, x, pm.phase)
            return pm.phase, x, set(), True
        self.sample(t, x_plus, after)
        if after == pm.phase:
            # an event that keeps the phase (a passive mark, an impact) re-arms no guard that was not armed
            # before it, and disarms its own until it is positive again (else a passive goal after the apex
            # fires the apex again, and that the goal, forever); an armed guard at or below zero and falling
            # still fires at once (a hop that tops out below y = 0 lands at its apex)
            return after, x_plus, set(disarmed) | {j}, False
        return after, x_plus, {j} if not pm.guards[j].switching else set(), after == Phase.REST

    def _record(self, pm: PhaseModel, j: int, code: int, t: float, x: np.ndarray) -> Phase | None:
        """Append guard j's event at (t, x), whose reset leads to phase ``code``; the phase after it (None: a stop)."""
        after = None if code == STOP else Phase(code)
        kind = self.model.automaton.event_kind(pm.phase, j, code)
        self.events.append(Event(kind, t, x[0:3].copy(), x[3:6].copy(), x[6:9].copy(), pm.phase, after))
        if len(self.events) > MAX_EVENTS:
            raise SimulationError(f"more than {MAX_EVENTS} events: the model chatters; check the ground parameters")
        return after

    def sample_segment(
        self,
        stepper: PhaseStepper,
        checks: tuple[list[float], list[np.ndarray]],
        times: list[float],
        dt: float,
        marks: list[tuple[float, np.ndarray]],
    ) -> None:
        """Sample one phase segment at the output ``times`` (s), with the events passed through in it.

        A sample is integrated from the last check point before it; with samples
        closer than the check points (``dt`` < ``max_step``), the ones after it
        follow on the uniform output grid, in runs of :data:`_RUN_SIZES` up to
        :data:`LONGEST_SAMPLE_RUN` samples per integrator call, on through the
        ``marks`` (events that kept the state), whose samples go in between.

        Parameters
        ----------
        stepper : PhaseStepper
        checks : tuple of list
            The segment's check points: times (s) and states, from its start.
        times : list of float
            Output times inside the segment (s), none at a mark's time.
        dt : float
            Output interval (s).
        marks : list of tuple
            (time (s), state) of the events passed through, in time order.
        """
        phase = stepper.phase_model.phase
        check_times, check_states = checks
        done = 0
        pending = list(reversed(marks))

        def marked_before(time: float) -> None:
            while pending and pending[-1][0] < time:
                self.sample(*pending.pop(), phase)

        while done < len(times):
            k = bisect.bisect_right(check_times, times[done]) - 1
            x = stepper.advance(check_states[k], self.p, check_times[k], times[done] - check_times[k])[0]
            marked_before(times[done])
            self.sample(times[done], x, phase)
            done += 1
            # With dt >= max_step the next sample has a check point of its own after this one.
            while done < len(times) and dt < stepper.phase_model.max_step:
                states = self._sample_run(stepper, x, times[done - 1], dt, min(len(times) - done, LONGEST_SAMPLE_RUN))
                n = min(len(times) - done, states.shape[1])
                cut = done  # the marks (their states unchanged) go in between, the run on through them
                while pending and pending[-1][0] < times[done + n - 1]:
                    k = bisect.bisect_left(times, pending[-1][0], cut, done + n)
                    self._extend(times[cut:k], states[:, cut - done : k - done], phase)
                    self.sample(*pending.pop(), phase)
                    cut = k
                self._extend(times[cut : done + n], states[:, cut - done : n], phase)
                x = states[:, n - 1]
                done += n
        marked_before(math.inf)

    def _sample_run(self, stepper: PhaseStepper, x: np.ndarray, t0: float, dt: float, n: int) -> np.ndarray:
        """States (9, m) at t0 + k dt, k = 1..m, from (t0, x) in one integrator call, for n samples wanted.

        m is the shortest of :data:`_RUN_SIZES` with n samples or more if that is
        at most :data:`SAMPLE_OVERRUN` past n and the phase is one of the
        non-stiff :data:`FUNCTIONAL_PHASES` (the samples past the n-th, past the segment's end
        maybe, cost a few steps, a second call a restart), else the longest with
        at most n; also that if the longer run fails (past the segment's end the
        phase may not hold).
        """
        shorter = _RUN_SIZES[bisect.bisect_right(_RUN_SIZES, n) - 1]
        longer = _RUN_SIZES[bisect.bisect_left(_RUN_SIZES, n)]
        smooth = stepper.phase_model.phase in FUNCTIONAL_PHASES
        if longer > shorter and longer - n <= SAMPLE_OVERRUN * n and smooth:
            try:
                return stepper.samples(x, self.p, t0, dt, longer)
            except SimulationError:
                pass
        return stepper.samples(x, self.p, t0, dt, shorter)

    def _extend(self, times: list[float], states: np.ndarray, phase: Phase) -> None:
        """Append the samples at ``times`` (s), states (9, len(times))."""
        self.times.extend(times)
        self.states.extend(states.T)
        self.phases.extend([int(phase)] * len(times))

    def sample(self, t: float, x: np.ndarray, phase: Phase) -> None:
        self.times.append(t)
        self.states.append(np.array(x, dtype=float))
        self.phases.append(int(phase))

    def trajectory(self) -> Trajectory:
        """Assemble the samples, evaluating accelerations and forces phase by phase."""
        model = self.model
        t = np.array(self.times)
        state = np.array(self.states).reshape(-1, NX)
        phase = np.array(self.phases, dtype=int)
        acceleration = np.zeros((len(t), 3))
        forces = {name: np.zeros((len(t), 3)) for name in model.force_names}
        for code in np.unique(phase):
            rows = np.flatnonzero(phase == code)
            outputs = self.simulator.outputs(Phase(int(code)))
            for first in range(0, len(rows), _OUTPUT_BLOCK):
                block = rows[first : first + _OUTPUT_BLOCK]
                padded = np.pad(block, (0, _OUTPUT_BLOCK - len(block)), mode="edge")
                values = outputs(t[padded], state[padded].T.ravel(order="F"), self.p)
                acceleration[block] = values[0].T[: len(block)]
                for name, value in zip(model.force_names, values[1:]):
                    forces[name][block] = value.T[: len(block)]
        parameters = dict(zip(model.layout.names, (float(v) for v in self.p)))
        return Trajectory(t, state, phase, acceleration, forces, tuple(self.events), parameters)


#: Relative change of a guard that is rounding (8 ulps).
_ROUNDING = 8.0 * float(np.finfo(float).eps)
#: Points per integrator call of a chunk or a run of samples: 2^k and 3 2^k (one integrator each).
_RUN_SIZES = sorted(m << k for m in (1, 3) for k in range(10) if m << k <= max(LONGEST_SAMPLE_RUN, LONGEST_CHUNK * CHECKS_PER_STEP))


def _predicted_crossing(g: np.ndarray, r: np.ndarray, previous: np.ndarray | None, disarmed: set[int], h: float) -> float:
    """Check intervals of ``h`` s from now to the earliest zero of the armed guards' quadratic extrapolations.

    ``g`` and ``r`` are the guard values and rates now, ``previous`` the rates one
    interval earlier (their difference gives the curvature; none: linear), or None.
    A falling guard whose parabola does not reach zero (the ball's speed squared,
    slowed less as drag falls) counts its tangent's zero instead. Infinite if no
    armed positive guard's extrapolation reaches zero. Only the
    chunk sizes depend on it, never which events are found.
    """
    earliest = math.inf
    for j in range(len(g)):
        if j in disarmed or not g[j] > 0.0:
            continue
        curvature = 0.0 if previous is None else (r[j] - previous[j]) * h
        zero = _first_zero(g[j], r[j] * h, curvature)
        # a falling guard whose parabola turns up before zero: the tangent's zero (earlier)
        earliest = min(earliest, zero if zero < math.inf or curvature == 0.0 else _first_zero(g[j], r[j] * h, 0.0))
    return earliest


def _first_zero(g: float, rate: float, curvature: float) -> float:
    """The smallest s > 0 with g + rate s + curvature s^2 / 2 = 0, or inf if there is none."""
    if curvature == 0.0:
        return -g / rate if rate < 0.0 else math.inf
    discriminant = rate * rate - 2.0 * curvature * g
    if discriminant < 0.0:
        return math.inf
    root = math.sqrt(discriminant)
    return min((s for s in ((-rate - root) / curvature, (-rate + root) / curvature) if s > 0.0), default=math.inf)


def _newton_back(g: np.ndarray, r: np.ndarray) -> float:
    """The longest Newton step back (s) to the zero of a guard on its fired side (g <= 0, falling); inf if none falls."""
    steps = [gi / ri for gi, ri in zip(g.tolist(), r.tolist()) if gi <= 0.0 and ri < 0.0]
    return max(steps) if steps else math.inf


def _turns(g0: np.ndarray, r0: np.ndarray, g1: np.ndarray, r1: np.ndarray, h) -> tuple[np.ndarray, np.ndarray]:
    """Where guards have a minimum (rate from - to +) or a maximum (+ to -) inside intervals of ``h`` s.

    ``g0``, ``r0`` and ``g1``, ``r1`` are the guard values and rates at the intervals'
    ends. A rate that would change its guard over the interval by no more than
    rounding (a constant guard's rate, ~1e-30 for the normal force of a ball
    rolling on level ground) counts as zero: it turns no extremum.
    """
    noise = _ROUNDING * np.maximum(np.abs(g0), np.abs(g1)) / h
    return (r0 < -noise) & (r1 > noise), (r0 > noise) & (r1 < -noise)


def _hermite_root(a: float, b: float, ga: float, ra: float, gb: float, rb: float) -> float:
    """The root in (a, b) of the cubic Hermite interpolant of g (g(a) > 0 >= g(b), rates ra, rb).

    Illinois regula falsi on the cubic, to 1e-15 of the interval; the point where g
    is first <= 0.
    """
    length = b - a

    def cubic(s: float) -> float:
        s2, s3 = s * s, s * s * s
        return (2 * s3 - 3 * s2 + 1) * ga + (s3 - 2 * s2 + s) * length * ra + (3 * s2 - 2 * s3) * gb + (s3 - s2) * length * rb

    lo, hi, f_lo, f_hi, side = 0.0, 1.0, ga, gb, 0
    for _ in range(_MAX_ROOT_ITERATIONS):
        s = hi - f_hi * (hi - lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
        if not lo < s < hi:
            s = 0.5 * (lo + hi)
        f_s = cubic(s)
        if f_s > 0.0:
            lo, f_lo = s, f_s
            if side == 1:
                f_hi *= 0.5
            side = 1
        else:
            hi, f_hi = s, f_s
            if side == -1:
                f_lo *= 0.5
            side = -1
        if hi - lo <= 1e-15:
            break
    return a + hi * length


def _step_bounds() -> tuple[float, float, int]:
    """The internal-step bounds of :mod:`soccer_casadi.model.hybrid` that models are built with now."""
    return hybrid.FLIGHT_MAX_STEP, hybrid.ROLL_MAX_STEP, hybrid.CONTACT_STEPS_PER_PERIOD


#: Simulators by structure (:func:`simulator_for`), and the last scenarios simulated with
#: their simulator and parameter vector (:func:`simulate` again with one of them only integrates).
_SIMULATORS: OrderedDict[tuple, Simulator] = OrderedDict()
_PREPARED: OrderedDict[tuple, tuple[Simulator, np.ndarray]] = OrderedDict()


def simulate(scenario: Scenario | None = None, **run_options) -> Trajectory:
    """Simulate ``scenario`` once, with its model built once per process and structure.

    The model and its :class:`Simulator` are kept per structure (:func:`simulator_for`):
    a scenario that differs from an earlier one in its numbers only (another kick, ball,
    ground material, wind) only integrates, with its numbers as the parameters.

    Parameters
    ----------
    scenario : Scenario, optional
        Defaults to :class:`Scenario` (the paper's ball, v0 = 20 m/s, 30 deg, 30 deg).
    **run_options
        Passed to :meth:`Simulator.run` (``p``, ``x0``, ``t_end``, ``dt``, ``progress``,
        ``kick``); ``p`` defaults to the scenario's numbers, ``t_end`` and ``dt`` to its
        settings, ``kick`` to its kick.

    Returns
    -------
    Trajectory
    """
    scenario = scenario or Scenario()

    def prepare() -> tuple[Simulator, np.ndarray]:
        simulator = simulator_for(scenario)
        return simulator, parameter_values(simulator.model, scenario)

    simulator, p = _cached(_PREPARED, (scenario, _step_bounds()), prepare, _SIMULATOR_CACHE_SIZE)
    settings = scenario.settings
    defaults = {"t_end": settings.t_end, "dt": settings.dt, "kick": scenario.kick, "p": p.copy()}
    for name, value in defaults.items():
        if run_options.get(name) is None:
            run_options[name] = value
    return simulator.run(**run_options)


def simulator_for(scenario: Scenario) -> Simulator:
    """The process's :class:`Simulator` of ``scenario``'s structure, step bounds and tolerances, built on first use.

    Scenarios that differ only in numbers that are parameters of the model
    (:func:`~soccer_casadi.model.structure.structure_of`) and that leave every phase's
    longest step (:func:`~soccer_casadi.model.hybrid.phase_max_step`: the spring period
    sqrt(m / k), the kick's duration) as it is share it: another kick, wind, air or
    friction. Run it with :func:`parameter_values` of the scenario and its kick; the
    result is the one a simulator of the scenario's own model gives, to the last bit.
    The last few are kept.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    Simulator
        Its model is that of the first scenario of this structure simulated.
    """
    settings = scenario.settings
    steps = tuple(hybrid.phase_max_step(scenario, phase) for phase in Phase if phase != Phase.REST)

    def build() -> Simulator:
        return Simulator(HybridModel(scenario), rtol=settings.rtol, atol=settings.atol)

    key = (structure_of(scenario), steps, settings.rtol, settings.atol, _step_bounds())
    return _cached(_SIMULATORS, key, build, _SIMULATOR_CACHE_SIZE)


def parameter_values(model: HybridModel, scenario: Scenario) -> np.ndarray:
    """``scenario``'s numbers as the parameter vector of ``model``, a model of its structure (SI).

    Parameters
    ----------
    model : HybridModel
        A model of ``scenario``'s structure (:func:`simulator_for`).
    scenario : Scenario

    Returns
    -------
    numpy.ndarray
        ``p`` in the order of ``model.layout``.

    Raises
    ------
    SimulationError
        ``model`` is not of ``scenario``'s structure (its parameters differ).
    """
    specs = parameter_specs(scenario, default_components(scenario))
    names = tuple(spec.name for spec in specs)
    if names != model.layout.names:
        raise SimulationError(f"the model's parameters {model.layout.names} are not the scenario's {names}")
    return np.array([spec.value for spec in specs], dtype=float)
