"""The launch map: from a kick to the start of the hybrid automaton, once, symbolically.

``launch(kick, position, p) -> (x0, p_effective, phase0)`` is one SX
:class:`casadi.Function` of a :class:`~soccer_casadi.model.hybrid.HybridModel`;
every engine starts its kicks with it: ``simulate()`` (numerically),
sensitivities (called on MX symbols, so derivatives flow through it), the FMU
(generated as C, ``sc_start``) and the batch kernel (mapped over N kicks).

=============  =====================================================================
argument       meaning
=============  =====================================================================
kick           (v0 m/s, theta0 deg, beta0 deg, spin0_x, spin0_y, spin0_z rad/s):
               :data:`LAUNCH_INPUTS`
position       ball centre at t = 0 (m), 3
p              the model's parameter vector (SI), in ``model.layout`` order
x0             initial state (x, y, z, vx, vy, vz, wx, wy, wz)
p_effective    ``p`` with the foot's average force P = m (v2 - v1) / dt (Eq. 2.1a)
               in ``kick_force_*`` if the model has a kick phase, else ``p``
phase0         initial phase code (:class:`~soccer_casadi.model.components.Phase`, or STOP)
=============  =====================================================================

With a kick phase (``kick.duration > 0`` in the scenario's structure) the ball
starts in KICK with the velocity v1 before the kick and spin0. Without one it
starts with the launch velocity v2 of Eqs. 2.2-2.4 and the spin
spin0 + r x (m v2 - m v1) / I (r the lever arm), in the phase its state is in:
:func:`phase_of_state`. The velocity v1 before the kick is part of the
scenario's structure (a constant of the map).
"""

from __future__ import annotations

import math
import threading
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from soccer_casadi.errors import ParameterError
from soccer_casadi.model.components import STOP, ParameterSpec, Phase
from soccer_casadi.model.params import Kick, spec_of
from soccer_casadi.model.physics.ground import slip_velocity
from soccer_casadi.model.physics.kick import kick_impulse, spin_after_kick, velocity_components

if TYPE_CHECKING:
    from soccer_casadi.model.hybrid import HybridModel



def launch_specs(kick: Kick) -> list[ParameterSpec]:
    """The entries of the ``kick`` argument as parameters with units and bounds, valued from ``kick``.

    v0 (m/s), theta0 and beta0 (deg) and spin0_x, spin0_y, spin0_z (rad/s), as
    the fields of :class:`~soccer_casadi.model.params.Kick` declare them.
    """
    return [spec_of(kick, "v0"), spec_of(kick, "theta_deg"), spec_of(kick, "beta_deg"),
            *(spec_of(kick, "spin", axis=axis) for axis in range(3))]


#: Names of the ``kick`` argument's entries, in order (the FMU's kick parameters).
LAUNCH_INPUTS = tuple(spec.name for spec in launch_specs(Kick()))
#: Model parameters the launch map computes when there is a kick phase.
KICK_FORCE_PARAMETERS = ("kick_force_x", "kick_force_y", "kick_force_z")


def phase_of_state(model: "HybridModel", x: ca.SX, p: ca.SX) -> ca.SX:
    """The phase a ball starts in from state ``x``, without a kick phase (symbolic code).

    Without a ground: FLIGHT, or :data:`~soccer_casadi.model.components.STOP` for
    a ball at or below y = 0 that is not rising: it has touched down at t = 0
    (v0 = 0 or a level kick from the ground), and the run ends there. On a
    ground, a ball at or below y = 0 that is not rising touches it: CONTACT if
    it is below the surface or falls faster than ``settle_speed``, else ROLL if
    its contact point does not slip (slower than ``grip_speed``) and CONTACT
    (skidding) if it does.

    Parameters
    ----------
    model : HybridModel
    x : casadi.SX
        State (9,).
    p : casadi.SX
        Parameter vector in ``model.layout`` order.
    """
    flight = float(Phase.FLIGHT)
    if not model.has_ground:
        return ca.if_else(ca.logic_and(x[1] <= 0, x[4] <= 0), float(STOP), flight)

    def param(name: str) -> ca.SX:
        return p[model.layout.index(name)]

    y, vy = x[1], x[4]
    slip = slip_velocity(x[3:6], x[6:9], param("diameter"))
    slipping = slip[0] ** 2 + slip[2] ** 2 >= param("grip_speed") ** 2
    resting = ca.if_else(slipping, float(Phase.CONTACT), float(Phase.ROLL))
    grounded = ca.if_else(
        ca.logic_or(y < 0, vy < -param("settle_speed")), float(Phase.CONTACT),
        ca.if_else(vy <= 0, resting, flight),
    )
    return ca.if_else(y <= 0, grounded, flight)


def impossible_start(model: "HybridModel", x: ca.SX, p: ca.SX) -> ca.SX:
    """1 where no engine may start from state ``x`` under ``p``, else 0 (symbolic).

    The one rule every engine gets from the launch map (its ``phase0`` is then NaN:
    :func:`check_start` refuses it in Python, the FMU's ``sm_start`` fails on it):

    * on a ground, the ball's centre below the ground surface, y < -r (y = 0 is the
      centre of a ball resting on it, so -y is the contact's compression; a ball
      cannot be compressed by more than its radius);
    * on a ground, a static sag m g / k larger than the radius r: the ground
      cannot hold the ball up (a resting ball would sink below its own centre);
    * without a kick phase, a lever arm outside the ball, |r_lever| > r: the
      foot touches the ball on its surface, at most r from the centre.
    """
    def param(name: str) -> ca.SX:
        return p[model.layout.index(name)]

    radius = 0.5 * param("diameter")
    bad = ca.SX(0)
    if "lever_arm_x" in model.layout.names:
        lever = ca.vertcat(*(param(f"lever_arm_{axis}") for axis in "xyz"))
        bad = ca.logic_or(bad, ca.sumsqr(lever) > radius**2 * (1 + 1e-12))
    if model.has_ground:
        sag = param("mass") * param("gravity") / param("stiffness")
        bad = ca.logic_or(bad, ca.logic_or(x[1] < -radius, sag > radius))
    return bad


def start_problem(model: "HybridModel", x: np.ndarray, p: np.ndarray) -> str:
    """One line saying why :func:`impossible_start` refuses a numeric start (x (9,), p (n_p,))."""
    layout = model.layout
    value = {name: float(p[layout.index(name)]) for name in layout.names}
    return _start_problem(value, model.has_ground, float(x[1])) or "the launch map has no valid start for these parameters"


def scenario_start_problem(scenario) -> str | None:
    """Why :func:`impossible_start` would refuse a scenario's own kick, or None (no model needed)."""
    ball, kick, ground = scenario.ball, scenario.kick, scenario.ground
    value = {"diameter": ball.diameter, "mass": ball.mass, "gravity": scenario.air.gravity,
             "stiffness": getattr(ground, "stiffness", math.inf),
             **{f"lever_arm_{a}": kick.lever_arm[i] for i, a in enumerate("xyz")}}
    return _start_problem(value, ground.enabled, float(kick.position[1]))


def _start_problem(value: dict, has_ground: bool, y: float) -> str | None:
    radius = 0.5 * value["diameter"]
    if "lever_arm_x" in value:
        lever = math.sqrt(sum(value[f"lever_arm_{a}"] ** 2 for a in "xyz"))
        if lever > radius * (1 + 1e-12):
            return (f"kick.lever_arm is {lever:g} m from the centre, outside the ball (radius {radius:g} m): "
                    f"the foot touches the ball at most one radius from its centre")
    if has_ground:
        sag = value["mass"] * value["gravity"] / value["stiffness"]
        if sag > radius:
            return (f"the ground cannot hold the ball: its static sag m g / k = {sag:.3g} m exceeds the ball's "
                    f"radius {radius:g} m; raise ground.stiffness above {value['mass'] * value['gravity'] / radius:.3g} "
                    f"N/m or lower ball.mass")
        if y < -radius:
            return (f"the ball starts below the ground surface: centre height y = {y:g} m, but y = 0 is a ball "
                    f"resting on the ground and y >= -{radius:g} m (its radius) is the most it can be compressed")
    return None


class LaunchMap:
    """The launch map of one model: :attr:`function` and its numeric evaluations.

    Parameters
    ----------
    model : HybridModel

    Attributes
    ----------
    function : casadi.Function
        ``(kick, position, p) -> (x0, p_effective, phase0)``, see the module docstring.
    phase_function : casadi.Function
        ``(x, p) -> phase0`` for a given initial state: KICK with a kick phase,
        else :func:`phase_of_state`.
    """

    def __init__(self, model: "HybridModel") -> None:
        self.model = model
        kick = ca.SX.sym("kick", len(LAUNCH_INPUTS))
        position = ca.SX.sym("position", 3)
        x = ca.SX.sym("x", 9)
        p = ca.SX.sym("p", model.p.numel())
        x0, p_effective, phase0 = self._expressions(kick, position, p)
        self.function = ca.Function(
            "launch", [kick, position, p], [x0, p_effective, phase0],
            ["kick", "position", "p"], ["x0", "p_effective", "phase0"],
        )
        self.phase_function = ca.Function("start_phase", [x, p], [self._phase(x, p)], ["x", "p"], ["phase0"])
        self._many = BlockMap(self.function)
        self._phases = BlockMap(self.phase_function)

    @property
    def has_kick_phase(self) -> bool:
        """Whether the ball starts in KICK (the scenario's kick has a duration > 0)."""
        return self.model.scenario.kick.duration > 0

    def _phase(self, x: ca.SX, p: ca.SX) -> ca.SX:
        phase = ca.SX(float(Phase.KICK)) if self.has_kick_phase else phase_of_state(self.model, x, p)
        return ca.if_else(impossible_start(self.model, x, p), ca.SX(math.nan), phase)

    def _expressions(self, kick: ca.SX, position: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        layout = self.model.layout

        def param(name: str) -> ca.SX:
            return p[layout.index(name)]

        v2 = velocity_components(kick[0], kick[1] * (math.pi / 180), kick[2] * (math.pi / 180))
        spin0 = kick[3:6]
        v1 = ca.DM(list(self.model.scenario.kick.v1))
        impulse = kick_impulse(param("mass"), v1, v2)
        if self.has_kick_phase:
            entries = [p[i] for i in range(p.numel())]
            for axis, name in enumerate(KICK_FORCE_PARAMETERS):
                entries[layout.index(name)] = impulse[axis] / param("kick_duration")
            p_effective = ca.vertcat(*entries)
            x0 = ca.vertcat(position, v1, spin0)
        else:
            inertia = param("inertia_factor") * param("mass") * (0.5 * param("diameter")) ** 2
            lever = ca.vertcat(*(param(f"lever_arm_{axis}") for axis in "xyz"))
            x0 = ca.vertcat(position, v2, spin_after_kick(spin0, lever, impulse, inertia))
            p_effective = p
        return x0, p_effective, self._phase(x0, p_effective)

    def kick_vector(self, kick: Kick | None = None) -> np.ndarray:
        """A kick (default the scenario's) as the ``kick`` argument (v0, theta0 deg, beta0 deg, spin0)."""
        kick = self.model.scenario.kick if kick is None else kick
        return np.array([kick.v0, kick.theta_deg, kick.beta_deg, *kick.spin], dtype=float)

    def start(self, p: np.ndarray | None = None, kick: Kick | None = None) -> tuple[np.ndarray, np.ndarray, Phase | int]:
        """(x0, p_effective, phase0) of a kick from its position (SI).

        Parameters
        ----------
        p : numpy.ndarray, optional
            Parameter vector; defaults to the nominal values.
        kick : Kick, optional
            Defaults to the scenario's own. Its v0, angles, spin and position are
            read; its duration, lever arm and v1 are the model's (``p``, the
            structure).
        """
        model = self.model
        kick = model.scenario.kick if kick is None else kick
        p = model.layout.values() if p is None else np.asarray(p, dtype=float).reshape(-1)
        x0, p_effective, phase0 = self.function(self.kick_vector(kick), np.asarray(kick.position, float), p)
        x0, p_effective = _column(x0), _column(p_effective)
        self._check(phase0, x0, p_effective)
        return x0, p_effective, _phase(phase0)

    def _check(self, phase0, x0: np.ndarray, p: np.ndarray) -> None:
        if not math.isfinite(float(phase0)):
            raise ParameterError(start_problem(self.model, x0, p))

    def phase_of(self, x0, p: np.ndarray | None = None) -> Phase | int:
        """The initial phase of a given state ``x0`` (9,) under ``p`` (default nominal), or STOP."""
        p = self.model.layout.values() if p is None else np.asarray(p, dtype=float).reshape(-1)
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        phase0 = self.phase_function(x0, p)
        self._check(phase0, x0, p)
        return _phase(phase0)

    def many(self, kicks: np.ndarray, positions: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The map for N kicks at once: its :meth:`casadi.Function.map`, :data:`BLOCK` kicks per call.

        Parameters
        ----------
        kicks : numpy.ndarray
            (N, 6) launch inputs (:data:`LAUNCH_INPUTS`; m/s, deg, rad/s).
        positions : numpy.ndarray
            (N, 3) initial ball centres (m).
        p : numpy.ndarray
            (N, n_p) or (1, n_p) parameter vectors (SI).

        Returns
        -------
        x0, p_effective, phase0 : numpy.ndarray
            (N, 9) states, (N, n_p) or (1, n_p) parameters (per kick only if the
            kick phase makes them so, or ``p`` was), (N,) int32 phase codes.
        """
        x0, p_effective, phase0 = self._many(kicks, positions, p)
        phase0 = self._checked(phase0, x0, p_effective)
        if p.shape[0] == 1 and not self.has_kick_phase:
            return x0, p, phase0
        return x0, p_effective, phase0

    def phases_of(self, x0: np.ndarray, p: np.ndarray) -> np.ndarray:
        """(N,) int32 initial phase codes of given states (N, 9) under (N, n_p) or (1, n_p) parameters."""
        return self._checked(self._phases(x0, p)[0], x0, p)

    def _checked(self, phase0: np.ndarray, x0: np.ndarray, p: np.ndarray) -> np.ndarray:
        phase0 = phase0.reshape(-1)
        bad = np.flatnonzero(~np.isfinite(phase0))
        if bad.size:
            i = int(bad[0])
            raise ParameterError(f"kick {i} (of {phase0.size}): "
                                 + start_problem(self.model, x0[i], p[i if p.shape[0] > 1 else 0]))
        return phase0.astype(np.int32)


#: Argument sets per evaluation of a :class:`BlockMap`. Measured on the launch map (71
#: operations): 240 ns per kick for blocks of 64 to 1024; one ``map(N)`` over all kicks
#: takes O(N) to build (16 s at N = 1e6) and 2.7 us per kick to evaluate.
BLOCK = 256


class BlockMap:
    """A Function evaluated for N argument sets: its expanded ``map(BLOCK)``, in place on NumPy arrays.

    One set of buffers per thread; each call runs ceil(N / BLOCK) evaluations.

    Parameters
    ----------
    function : casadi.Function
        Dense column-vector inputs and outputs.
    """

    def __init__(self, function: ca.Function) -> None:
        self._function = function
        self._local = threading.local()

    def _slot(self):
        mapped = self._function.map(BLOCK).expand()
        buffer, evaluate = mapped.buffer()
        f = self._function
        inputs = [np.zeros((BLOCK, f.nnz_in(i))) for i in range(f.n_in())]
        outputs = [np.zeros((BLOCK, f.nnz_out(i))) for i in range(f.n_out())]
        for i, array in enumerate(inputs):  # row j of a C-order (BLOCK, n) array: column j of the map's n x BLOCK
            buffer.set_arg(i, memoryview(array.reshape(-1)))
        for i, array in enumerate(outputs):
            buffer.set_res(i, memoryview(array.reshape(-1)))
        self._local.slot = (buffer, evaluate, inputs, outputs)
        return self._local.slot

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        """Outputs (N, nnz_out) for arguments (N, nnz_in), or (1, nnz_in) shared by every set."""
        _, evaluate, inputs, outputs = getattr(self._local, "slot", None) or self._slot()
        n = max(a.shape[0] for a in args)
        results = [np.empty((n, array.shape[1])) for array in outputs]
        for start in range(0, n, BLOCK):
            stop = min(start + BLOCK, n)
            for array, value in zip(inputs, args):
                array[: stop - start] = value if value.shape[0] == 1 else value[start:stop]
            evaluate()
            for result, array in zip(results, outputs):
                result[start:stop] = array[: stop - start]
        return results


def _phase(code) -> Phase | int:
    number = int(code)
    return STOP if number == STOP else Phase(number)


def _column(value) -> np.ndarray:
    return np.asarray(value, dtype=float).reshape(-1)
