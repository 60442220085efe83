"""Estimate a kick from a tracked flight: robust least squares in IPOPT, bounded by published kick data.

Given observed ball-centre positions of one flight — (t, x, y, z), or (t, x, z)
from a ground-projected track — :class:`TrajectoryFit` estimates the kick: the
kick time t_k and place, speed v0, elevation theta, orientation beta, the spin
and scale factors on the drag and Magnus forces (by default the drag scale:
real balls are not the model's nominal C_d). The flight is the hybrid model's
FLIGHT phase, transcribed by RK4 multiple shooting on a grid through the
observation times (extra nodes keep every RK4 step <= :data:`MAX_STEP`, so a
gap in the samples costs nodes, not accuracy).

The kick time is free between the last sample before the flight and the first
one of it (``kick_window``). A kick from the ground starts at the resting
height y = 0 (decided from the first samples, ``start="auto"``); then t_k is
determined by where the flight meets the ground. A kick from the air (a volley,
a header) starts at the first sample, y0 free down to the noise below the ground.

Loss: soft-L1, rho(r) = 2 c^2 (sqrt(1 + (r/c)^2) - 1) per position component with
c the expected tracking noise, quadratic for small residuals and linear for
large ones, so a 10 cm glitch pulls the fit as a 2c residual would. After the
fit, components beyond :data:`OUTLIER_FACTOR` robust standard deviations
(1.4826 MAD) are flagged as outliers and left out of the noise estimate and the
standard errors.

2D observations (no height): the fit assumes the flight starts on the ground at
t_k and ends on the ground at the touchdown t_l just after the last sample
(``landing_window``); the height is then reconstructed from the flight time and
the horizontal deceleration. Backspin/topspin (the horizontal spin components)
are not identifiable from a ground track and are held at the given spin; the
sidespin (w_y) is estimated from the bend.

Uncertainty: J is the Jacobian of the predicted (inlier) observations with
respect to the free parameters (CasADi AD through the same RK4 steps) and the
covariance is Huber's for an M-estimate, C = K^2 [sum psi^2 / (m - p)] /
[mean psi']^2 (J^T J)^-1 (the soft-L1 loss's influence psi; s^2 (J^T J)^-1 for
small residuals; :meth:`TrajectoryFit._covariance`). In 2D the touchdown
"y = 0" is one more observation, and t_k, t_l, known only to lie in their
windows, add their mean square distance to a time uniform in the window through
d theta / d t. A parameter at the bound of its box is held by the bound: no
standard error. A direction in which J is singular is not determined by the
data: its parameters get no standard error. The lift law is strongly nonlinear
near S = 0 (C_L(S) ~ 0.17 S there, a slope of 2.8 at S ~ 0.08), so a spin the
data barely see is fitted on the steep part with a linearised standard error
several times too small (rms z-scores of 1.5 for a kick without spin over 40
noisy copies at 25 Hz, 5 cm): where the relative curvature along the profile
direction of a lift parameter or of beta exceeds :data:`NONLINEARITY_LIMIT`, its standard
error comes from the profile of the sum of squares
(:meth:`TrajectoryFit._profile_widening`). tests/test_tracking_coverage.py
checks that 2-standard-error intervals hold the truth about 95 % of the time, in
3D and in 2D. A parameter is reported ``identifiable`` when it has a standard
error below a quarter of its plausible range (:data:`PLAUSIBLE_RANGE`) and,
for the spin, the spin-parameter bound is not active; otherwise the bounds, not
the data, determine it.

Bounds from published kick data:

* Spin: each component within +-:data:`SPIN_LIMIT` = 110 rad/s. Professional
  curling free kicks leave at about 24 m/s and 106 rad/s (Barber & Carre 2010,
  cited in tests/test_published_kicks.py), the fastest spin the project cites;
  the lift law's wind-tunnel data (Asai et al. 2007, as plotted by Goff & Carre
  2010, Eur. J. Phys. 31, 775, Fig. 3) stop at a spin parameter S = 0.27, which is
  59 rad/s at 25 m/s. And S = r |w| / v0 <= :data:`SPIN_PARAMETER_LIMIT` = 0.55
  (Barber & Carre's kick: 0.50): above the data the modelled lift stops growing
  with the spin, which the data then cannot determine.
* Drag: the drag coefficient the scale implies within :data:`DRAG_CD_RANGE` =
  0.12-0.50. The Goff & Carre (2010) fit of Asai et al.'s (2007) wind-tunnel data
  runs from C_d = 0.501 below the drag crisis to 0.155 above it
  (``models/tables/cd_goff_carre_2010.csv``); at their critical Reynolds numbers
  the Roteiro, Teamgeist II, Jabulani and Tango 12 have C_d ~= 0.12, 0.13, 0.13,
  0.15 (Asai & Seo 2013, "Aerodynamic drag of modern soccer balls",
  SpringerPlus 2:171). With the default quadratic law (C_d = 0.25) that is a
  drag scale of 0.48-2.0.

A fit is reported as a failure with its reasons (``quality``) when the solver
fails, a spin or the drag scale ends at its bound, more than
:data:`OUTLIER_FRACTION` of the samples are outliers, the residual RMS exceeds
:data:`RMS_FACTOR` times the expected noise, or the verification fails: the
fitted kick integrated by CVODES (tolerances 1e-10, independent of the RK4
steps) must agree with the fit and stay above the ground, within the noise,
over the observations.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import casadi as ca
import numpy as np

from soccer_casadi.errors import InputFileError
from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.params import ParameterError, Scenario
from soccer_casadi.model.physics.kick import velocity_components
from soccer_casadi.optimal.problem import VERIFY_TOLERANCE, check
from soccer_casadi.optimal.transcription import QUIET_IPOPT, CompiledSolver, PhaseDynamics, SolverReport, compiled

#: Largest RK4 step between grid nodes (s). At 0.02 s the RK4 error over a
#: 2 s flight is ~1e-6 m, far below tracking noise (~1 cm).
MAX_STEP = 0.02
#: Fewest observations accepted.
MIN_OBSERVATIONS = 6
#: Longest span of observations (s) one fit takes: a kick's flight lasts a few seconds, and the
#: NLP has one node per MAX_STEP (six rows over 20 s, 1000 nodes, took 46 s to fit; over 500 s,
#: 25000 nodes, it did not finish).
MAX_SPAN = 10.0
#: Which model force each scale factor multiplies.
SCALE_FORCES = {"drag": "drag", "lift": "magnus"}
#: Largest spin per component (rad/s); see the module docstring for the sources.
SPIN_LIMIT = 110.0
#: Largest spin parameter S = r |w| / v0 at the kick (-): Barber & Carre's (2010) 106 rad/s at
#: 24 m/s is S = 0.50; beyond the lift data (S <= 0.27) the model's lift no longer grows with the
#: spin, so without this bound a slow kick could take any spin up to SPIN_LIMIT.
SPIN_PARAMETER_LIMIT = 0.55
#: Drag coefficients a real ball can have (-): Asai & Seo (2013), Goff & Carre (2010).
DRAG_CD_RANGE = (0.12, 0.50)
#: Drag-scale box for laws that already model the crisis (``crisis``, ``table``): no
#: published bound on a correction factor, a loose box.
RELATIVE_DRAG_SCALE_RANGE = (0.5, 2.0)
#: Lift-scale box (-): no published bound; keeps the factor positive and finite.
LIFT_SCALE_RANGE = (0.0, 3.0)
#: Expected tracking noise (m) of optical systems (2-5 cm); the soft-L1 loss scale.
DEFAULT_NOISE = 0.03
#: A first sample (extrapolated) below this height (m) starts a kick from the ground.
GROUND_START_HEIGHT = 0.3
#: Residual components beyond this many robust standard deviations are outliers.
OUTLIER_FACTOR = 4.0
#: Smallest robust standard deviation (m) used for flagging outliers.
NOISE_FLOOR = 0.005
#: A fit with more than this fraction of its samples outliers is flagged: the samples are
#: likely not one flight (samples from before the kick or after a contact).
OUTLIER_FRACTION = 0.1
#: A fit whose residual RMS exceeds this multiple of the expected noise is flagged.
RMS_FACTOR = 3.0
#: Launch speed and elevation boxes (m/s, rad).
SPEED_RANGE = (0.0, 60.0)
ELEVATION_LIMIT = math.radians(89.0)
#: Plausible range of each parameter (user units): identifiable when SE < range / 4.
PLAUSIBLE_RANGE = {"x0": 10.0, "y0": 2.0, "z0": 10.0, "v0": 40.0, "theta": 90.0, "beta": 180.0, "t_kick": 0.1}
#: A parameter whose relative curvature (:meth:`TrajectoryFit._nonlinearity`) exceeds this has its standard
#: error from the profile of the sum of squares (:meth:`TrajectoryFit._profile_widening`).
NONLINEARITY_LIMIT = 0.5
#: The parameters of the Magnus lift, whose law C_L(S) is strongly nonlinear near S = 0, and the
#: orientation beta, which a sidespin's bend trades against: their linearisation is checked
#: (:meth:`TrajectoryFit._nonlinearity`). With beta: its largest z-score over 12 kicks of four
#: noisy 25 Hz tracks 2.7 instead of 3.2 (measured).
PROFILED_PARAMETERS = ("beta", "wx", "wy", "wz", "lift_scale")
#: Standard errors from the estimate where the profile is evaluated.
PROFILE_STEP = 2.0
#: Gauss-Newton steps refitting the other parameters at each profile point.
PROFILE_ITERATIONS = 3
#: Largest widening of a standard error by the profile.
PROFILE_FACTOR_LIMIT = 10.0
#: Singular values of the column-scaled Jacobian below this fraction of the largest are null directions.
NULL_RCOND = 1e-8
#: Grid nodes are padded up to a multiple of this, so flights of similar length share one solver.
NODE_BUCKET = 32
#: Samples where the verification compares CVODES with the fit.
VERIFY_POINTS = 9
#: CVODES tolerances of the verification.
VERIFY_RTOL = 1e-10
#: Step (s) of the continuation to the landing; linear interpolation between steps puts the
#: touchdown within g h^2 / 8 = 3 mm of height, < 1 ms at 3 m/s of descent.
LANDING_STEP = 0.05
#: Longest continuation (s) of the fitted flight to its landing.
LANDING_HORIZON = 6.0
#: IPOPT options of the fit. Starting the barrier at mu = 1e-3 (the guess is close: a
#: quadratic fit to the data) took 19 instead of 29 iterations on a 1.2 s flight (measured).
#: tol 1e-6 instead of IPOPT's 1e-8 (the NLP error of a loss scaled by the noise, so far below
#: the data's precision): 110 instead of 135 iterations over the 12 flights of
#: bench/bench_tracking.py, every v0 the same to 1e-6 m/s (measured).
FIT_IPOPT = {"max_iter": 500, "mu_init": 1e-3, "tol": 1e-6}
#: Hessians of the fit NLP, tried in this order: the Gauss-Newton one (:func:`_gauss_newton_hessian`,
#: cheap) and, where it has not converged within :data:`GAUSS_NEWTON_ITERATIONS`, the exact one
#: (by AD) from the same guess (from where Gauss-Newton stopped it found another, implausible,
#: spin on one of those flights; measured).
HESSIANS = ("gauss-newton", "exact")
#: Iterations the Gauss-Newton solve gets. It took 7-35 on 17 of the 20 flights of kloppy's first
#: Hawk-Eye minute and on the 12 of bench/bench_tracking.py, and crawled to IPOPT's 500 on 3 short
#: flights whose spin the data barely determine (the exact Hessian: 12-22 there; measured).
GAUSS_NEWTON_ITERATIONS = 60
#: Full parameter vector of the NLP (user units in the results).
FULL_NAMES = ("x0", "y0", "z0", "v0", "theta", "beta", "wx", "wy", "wz")


@dataclass(frozen=True)
class Observations:
    """Observed ball-centre positions.

    Attributes
    ----------
    t : numpy.ndarray
        Times (s), strictly increasing, shape (n,).
    position : numpy.ndarray
        Ball centre (m), shape (n, 3), in the project's axes (y up, y = 0 the
        centre of a ball resting on the ground). A ground-projected track has
        the whole y column NaN.
    """

    t: np.ndarray
    position: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float).reshape(-1)
        position = np.asarray(self.position, dtype=float)
        if position.shape != (len(t), 3):
            raise ParameterError(f"observations need one x,y,z per time: {len(t)} times, positions of shape {position.shape}")
        if len(t) < MIN_OBSERVATIONS:
            raise ParameterError(f"need at least {MIN_OBSERVATIONS} observations to fit a kick, got {len(t)}")
        height_missing = bool(np.all(np.isnan(position[:, 1])))
        known = position[:, [0, 2]] if height_missing else position
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(known))):
            raise ParameterError("observations must be finite numbers (remove empty or NaN rows)")
        if np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0))
            raise ParameterError(f"observation times must increase strictly; row {i + 2} has t = {t[i + 1]:g} after {t[i]:g}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "position", position)

    @property
    def has_height(self) -> bool:
        """Whether the heights y were observed (False for a ground-projected track)."""
        return not bool(np.all(np.isnan(self.position[:, 1])))

    @classmethod
    def from_csv(cls, path: str | Path) -> "Observations":
        """Read a CSV file with a header naming the columns ``t, x, y, z`` or ``t, x, z`` (others are ignored)."""
        path = Path(path)
        if not path.exists():
            raise InputFileError(f"observations file {str(path)!r} does not exist")
        with path.open(newline="") as handle:
            reader = csv.DictReader(handle)
            columns = {name.strip().lower(): name for name in (reader.fieldnames or [])}
            wanted = ("t", "x", "y", "z") if "y" in columns else ("t", "x", "z")
            missing = [c for c in wanted if c not in columns]
            if missing:
                raise ParameterError(f"{path.name}: the header must name columns t,x,y,z or t,x,z; missing {','.join(missing)}")
            rows = []
            for number, row in enumerate(reader, start=2):
                try:
                    rows.append([float(row[columns[c]]) for c in wanted])
                except (TypeError, ValueError):
                    raise ParameterError(f"{path.name}, line {number}: {','.join(wanted)} must be numbers") from None
        data = np.array(rows, dtype=float).reshape(-1, len(wanted))
        if len(wanted) == 3:
            data = np.c_[data[:, 0:2], np.full(len(data), np.nan), data[:, 2]]
        return cls(data[:, 0], data[:, 1:4])


@dataclass
class FitResult:
    """Estimated kick with standard errors, per-sample residuals and a quality verdict.

    Attributes
    ----------
    names : tuple of str
        Free parameters: ``x0, y0, z0`` (m, the kick place), ``v0`` (m/s),
        ``theta, beta`` (degrees; beta in (-180, 180]), ``wx, wy, wz`` (rad/s),
        ``drag_scale, lift_scale`` (-), ``t_kick`` (s).
    values, standard_errors : numpy.ndarray
        Estimates and standard errors in the units above; the standard error is
        NaN (``None`` in :meth:`as_dict`) for a parameter held at the bound of its
        box or not determined by the data (a singular direction of the Jacobian).
    covariance : numpy.ndarray
        Covariance in the units above (NaN rows and columns for those parameters).
    t0 : float
        Kick time t_k (s) the estimated state refers to.
    residual_rms : float
        RMS of the inlier position residuals (m).
    sigma : float
        Estimated position noise s = sqrt(SSR / dof) over the inliers (m).
    dof : int
        Inlier residual components minus free parameters.
    jacobian_condition : float
        Condition number of the column-scaled Jacobian.
    solver : SolverReport
    kick : dict
        The whole kick, estimated or held: place (m), v0 (m/s), theta, beta (deg),
        spin (rad/s), drag and lift scales (-), t_kick (s).
    dimension : int
        3 (heights observed) or 2 (ground-projected track).
    start : str
        ``"ground"`` or ``"air"``.
    observed, fitted, residuals : numpy.ndarray
        (n, 3) observed positions, fitted positions and fitted minus observed (m);
        the unobserved height of a 2D track is NaN in ``observed`` and ``residuals``.
    t : numpy.ndarray
        Observation times (s).
    outliers : numpy.ndarray
        (n,) True where a residual component is an outlier.
    identifiable : dict
        Per free parameter: whether the data determine it (SE < range / 4).
    landing : dict or None
        The fitted flight continued to the ground (y = 0): ``t`` (s), ``position`` (m).
    verified : dict
        Checks of the fit by an independent integration (see the module docstring).
    quality : dict
        ``ok`` and the ``reasons`` a fit is not to be trusted.
    notes : list of str
    """

    names: tuple[str, ...]
    values: np.ndarray
    standard_errors: np.ndarray
    covariance: np.ndarray
    t0: float
    residual_rms: float
    sigma: float
    dof: int
    jacobian_condition: float
    solver: SolverReport
    kick: dict
    dimension: int
    start: str
    t: np.ndarray
    observed: np.ndarray
    fitted: np.ndarray
    residuals: np.ndarray
    outliers: np.ndarray
    identifiable: dict
    landing: dict | None
    verified: dict = field(default_factory=dict)
    quality: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def estimate(self, name: str) -> tuple[float, float]:
        """(value, standard error) of one free parameter."""
        if name not in self.names:
            raise ParameterError(f"no fitted parameter {name!r}; fitted: {', '.join(self.names)}")
        i = self.names.index(name)
        return float(self.values[i]), float(self.standard_errors[i])

    def correlation(self) -> np.ndarray:
        """Correlation matrix of the estimates."""
        s = np.where(self.standard_errors > 0, self.standard_errors, np.inf)
        return self.covariance / np.outer(s, s)

    def as_dict(self) -> dict:
        """JSON-ready form (the ``soccer fit --json`` object, documented in the README)."""

        def listed(row):
            return [None if not math.isfinite(v) else float(v) for v in row]

        samples = [
            {"t": float(t), "observed": listed(o), "fitted": listed(f), "residual": listed(r), "outlier": bool(out)}
            for t, o, f, r, out in zip(self.t, self.observed, self.fitted, self.residuals, self.outliers)
        ]
        return {
            "estimates": {
                n: {"value": float(v), "standard_error": listed([s])[0], "identifiable": bool(self.identifiable.get(n, True))}
                for n, v, s in zip(self.names, self.values, self.standard_errors)
            },
            "kick": self.kick,
            "t0": self.t0,
            "dimension": self.dimension,
            "start": self.start,
            "landing": self.landing,
            "residual_rms_m": self.residual_rms,
            "sigma_m": self.sigma,
            "dof": self.dof,
            "outliers": int(np.count_nonzero(self.outliers)),
            "jacobian_condition": self.jacobian_condition,
            "correlation": [listed(row) for row in self.correlation()],
            "solver": self.solver.as_dict(),
            "verified": self.verified,
            "quality": self.quality,
            "notes": self.notes,
            "samples": samples,
        }


def drag_scale_range(model: HybridModel, scenario: Scenario) -> tuple[float, float]:
    """Bounds of the drag scale (-): :data:`DRAG_CD_RANGE` over the nominal C_d of a constant-C_d law."""
    if scenario.air.drag not in ("quadratic", "paper"):
        return RELATIVE_DRAG_SCALE_RANGE
    values = model.layout.values()
    if scenario.air.K is not None:
        k = max(scenario.air.coefficients(scenario.ball))
        density, diameter = values[model.layout.index("density")], values[model.layout.index("diameter")]
        cd = 8.0 * k / (density * math.pi * diameter**2)
    else:
        cd = float(values[model.layout.index("cd")])
    return DRAG_CD_RANGE[0] / cd, DRAG_CD_RANGE[1] / cd


def at_bound(value: float, low: float, high: float) -> bool:
    """Whether ``value`` is within 0.1 % of the width of its box [low, high] from either end."""
    margin = 1e-3 * (high - low)
    return bool(value <= low + margin or value >= high - margin)


def wrap_degrees(angle: float) -> float:
    """An angle (degrees) wrapped into (-180, 180]."""
    return 180.0 - (180.0 - angle) % 360.0


class FitModel:
    """What a fit needs of a scenario, built once and shared by every flight fitted with it.

    Parameters
    ----------
    scenario : Scenario
    scales : sequence of {"drag", "lift"}
    """

    def __init__(self, scenario: Scenario, scales: Sequence[str]) -> None:
        unknown = [s for s in scales if s not in SCALE_FORCES]
        if unknown:
            raise ParameterError(f"scale factors can be {', '.join(SCALE_FORCES)}; got {', '.join(unknown)}")
        self.scenario = scenario
        self.scales = tuple(dict.fromkeys(scales))
        self.model = HybridModel(scenario)
        self.dynamics = PhaseDynamics(self.model, Phase.FLIGHT, scaled_forces=[SCALE_FORCES[s] for s in self.scales])
        self.nominal = self.model.layout.values()
        bounds = {"drag": drag_scale_range(self.model, scenario), "lift": LIFT_SCALE_RANGE}
        self.scale_bounds = [bounds[s] for s in self.scales]
        self.gravity = float(self.nominal[self.model.layout.index("gravity")])
        self._verifier: ca.Function | None = None

    @property
    def n_q(self) -> int:
        """Length of the full parameter vector: launch state (9) and scale factors."""
        return len(FULL_NAMES) + len(self.scales)

    def initial_state(self, q):
        """Full state (9,) at the kick and the dynamics' parameter vector for the parameters ``q``."""
        velocity = velocity_components(q[3], q[4], q[5])
        if isinstance(q, np.ndarray):
            return np.r_[q[0:3], velocity, q[6:9]], np.r_[self.nominal, q[9:]]
        return ca.vertcat(q[0:3], velocity, q[6:9]), q[9:]

    def verifier(self) -> ca.Function:
        """CVODES over one interval: ``(x0 (9,), p, t0, H) -> x(t0 + H)``, the flight phase at 1e-10."""
        if self._verifier is None:
            x, p = ca.SX.sym("x", 9), ca.SX.sym("p", self.dynamics.n_p)
            t0, H, s = ca.SX.sym("t0"), ca.SX.sym("H"), ca.SX.sym("s")
            ode = H * self.dynamics.rhs(t0 + s * H, x, p)
            options = {"abstol": VERIFY_RTOL, "reltol": VERIFY_RTOL}
            integrator = ca.integrator("verify", "cvodes", {"x": x, "p": ca.vertcat(p, t0, H), "t": s, "ode": ode}, 0.0, 1.0, options)
            x0, pp = ca.MX.sym("x0", 9), ca.MX.sym("pp", self.dynamics.n_p)
            T0, HH = ca.MX.sym("T0"), ca.MX.sym("HH")
            self._verifier = ca.Function("verify", [x0, pp, T0, HH], [integrator(x0=x0, p=ca.vertcat(pp, T0, HH))["xf"]])
        return self._verifier


_FIT_MODELS: dict = {}


def fit_model(scenario: Scenario, scales: Sequence[str]) -> FitModel:
    """The shared :class:`FitModel` of a scenario and scale factors (built the first time)."""
    key = (scenario, tuple(dict.fromkeys(scales)))
    if key not in _FIT_MODELS:
        _FIT_MODELS[key] = FitModel(scenario, scales)
    return _FIT_MODELS[key]


def _bucket(n: int) -> int:
    return NODE_BUCKET * max(1, math.ceil(n / NODE_BUCKET))


class _Grid:
    """Node times through the observations, no step above MAX_STEP, padded to a bucket."""

    def __init__(self, t: np.ndarray) -> None:
        times = [t[0]]
        index = [0]
        for a, b in zip(t[:-1], t[1:]):
            pieces = max(1, math.ceil((b - a) / MAX_STEP - 1e-9))
            times += list(a + (b - a) * np.arange(1, pieces + 1) / pieces)
            index.append(len(times) - 1)
        self.n = len(times)
        self.size = _bucket(self.n)
        self.times = np.r_[times, np.full(self.size - self.n, times[-1])]
        #: Grid index of each observation.
        self.index = np.array(index)


def _solver_key(fm: FitModel, dimension: int, size: int, verbose: bool, hessian: str) -> tuple:
    return ("fit-robust", fm.dynamics.signature, fm.scales, dimension, size, verbose, hessian)


def _build(fm: FitModel, dimension: int, size: int, verbose: bool, hessian: str) -> CompiledSolver:
    """The fit NLP for ``size`` grid nodes; samples, times, bounds and loss scale are parameters.

    ``hessian``: one of :data:`HESSIANS`.
    """
    began = time.perf_counter()
    opti = ca.Opti()
    dyn = fm.dynamics
    moving, constant = list(dyn.moving), list(dyn.constant)
    q = opti.variable(fm.n_q)
    tk = opti.variable()
    X = opti.variable(len(moving), size + 1)
    observed, weights = opti.parameter(3, size), opti.parameter(3, size)
    grid = opti.parameter(1, size)
    lower, upper = opti.parameter(fm.n_q), opti.parameter(fm.n_q)
    kick_window, loss_scale, spin_parameter = opti.parameter(2), opti.parameter(), opti.parameter()
    nominal = opti.parameter(len(fm.nominal))
    x0, scales = fm.initial_state(q)
    p = ca.vertcat(nominal, scales)
    xc = x0[constant] if constant else ca.MX(0, 1)
    starts = ca.horzcat(tk, grid[:, :-1])
    steps = grid - starts
    step = dyn.interval(1).map(size)
    # (first row, g) of the constraints g = 0 or g <= 0 whose curvature the Hessian keeps (_gauss_newton_hessian).
    curved = [(opti.ng, X[:, 0] - x0[moving])]
    opti.subject_to(curved[-1][1] == 0)
    opti.subject_to(X[:, 1:] == step(starts, X[:, :-1], ca.repmat(xc, 1, size), ca.repmat(p, 1, size), steps))
    opti.subject_to(opti.bounded(lower, q, upper))
    opti.subject_to(opti.bounded(kick_window[0], tk, kick_window[1]))
    radius = nominal[fm.model.layout.index("diameter")] / 2
    curved.append((opti.ng, radius**2 * ca.sumsqr(q[6:9]) - (spin_parameter * q[3]) ** 2))
    opti.subject_to(curved[-1][1] <= 0)
    r = weights * (X[0:3, 1:] - observed) / loss_scale
    opti.minimize(ca.sum1(ca.sum2(2 * (ca.sqrt(1 + r**2) - 1))))
    inputs = [observed, weights, grid, nominal, lower, upper, kick_window, loss_scale, spin_parameter]
    variables = [q, tk, X]
    if dimension == 2:
        tl = opti.variable()
        landing_window = opti.parameter(2)
        last = dyn.interval(1)(grid[-1], X[:, -1], xc, p, tl - grid[-1])
        curved.append((opti.ng, last[moving.index(1)]))
        opti.subject_to(curved[-1][1] == 0)
        opti.subject_to(opti.bounded(landing_window[0], tl, landing_window[1]))
        inputs.append(landing_window)
        variables.append(tl)
    options, ipopt = {"expand": True, "print_time": verbose}, {**FIT_IPOPT, **({} if verbose else QUIET_IPOPT)}
    if hessian == "gauss-newton":
        options["hess_lag"] = _gauss_newton_hessian(opti, curved)
        ipopt["max_iter"] = GAUSS_NEWTON_ITERATIONS
    opti.solver("ipopt", options, ipopt)
    function = opti.to_function("fit", [*inputs, *variables], [*variables, opti.f])
    return CompiledSolver(function, opti.nx, opti.ng, time.perf_counter() - began, n_variables=len(variables))


def _gauss_newton_hessian(opti: ca.Opti, curved: list) -> ca.Function:
    """IPOPT's Hessian of the Lagrangian without the shooting constraints' curvature: a generalised Gauss-Newton method.

    The loss depends on the node positions alone, so its Hessian is diagonal and
    costs nothing; the curvature of the shooting constraints (the RK4 steps'
    second derivatives, weighted by their multipliers) is left out. The few
    ``curved`` constraints, ``(first row, g)`` — the launch map, the spin
    parameter bound, the 2D touchdown — keep theirs: an active spin-parameter
    bound has a large multiplier, and without its curvature 3 of kloppy's 20
    Hawk-Eye flights ran to IPOPT's iteration limit (measured). The
    multipliers are of the size of the residuals, so near a fit with small
    residuals the method converges almost as fast as Newton's (Bock 1983,
    "Recent advances in parameter identification techniques for ODE", in
    Numerical Treatment of Inverse Problems, Birkhaeuser, 95-121). The optimum
    is the same. Measured on the 12 flights of bench/bench_tracking.py: the
    same estimates to 6 digits, 7-22 instead of 7-28 iterations, the warm
    median 64 instead of 123 ms of CPU, building the solvers 3.7 instead of 7.3 s.
    """
    sigma, multipliers = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", opti.ng)
    lagrangian = sigma * opti.f
    for row, g in curved:
        lagrangian += ca.dot(multipliers[row : row + g.numel()], g)
    hessian = ca.triu(ca.hessian(lagrangian, opti.x)[0])
    arguments = {"x": opti.x, "p": opti.p, "lam_f": sigma, "lam_g": multipliers, "hess_gamma_x_x": hessian}
    return ca.Function("nlp_hess_l", arguments, ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"]).expand()


def _prediction(fm: FitModel, size: int, jacobian: bool = True) -> ca.Function:
    """``(q, tk, tl, grid, nominal) -> (positions (3, size), landing height, their Jacobian in (q, tk, tl))``.

    ``jacobian=False``: ``(q, tk, tl, grid, nominal) -> (positions and landing height)``, the second output alone.
    """
    key = ("fit-prediction", fm.dynamics.signature, fm.scales, size, jacobian)

    def build() -> CompiledSolver:
        began = time.perf_counter()
        q, tk, tl = ca.MX.sym("q", fm.n_q), ca.MX.sym("tk"), ca.MX.sym("tl")
        grid, nominal = ca.MX.sym("grid", 1, size), ca.MX.sym("nominal", len(fm.nominal))
        dyn = fm.dynamics
        moving, constant = list(dyn.moving), list(dyn.constant)
        x0, scales = fm.initial_state(q)
        p = ca.vertcat(nominal, scales)
        xc = x0[constant] if constant else ca.MX(0, 1)
        starts = ca.horzcat(tk, grid[:, :-1])
        roll = dyn.interval(1).mapaccum("roll", size, [1], [0])
        nodes = roll(starts, x0[moving], ca.repmat(xc, 1, size), ca.repmat(p, 1, size), grid - starts)
        last = dyn.interval(1)(grid[-1], nodes[:, -1], xc, p, tl - grid[-1])
        out = ca.vertcat(ca.vec(nodes[0:3, :]), last[moving.index(1)])
        outputs = [nodes, out, ca.jacobian(out, ca.vertcat(q, tk, tl))] if jacobian else [out]
        f = ca.Function("predict", [q, tk, tl, grid, nominal], outputs).expand()
        return CompiledSolver(f, 0, 0, time.perf_counter() - began)

    return compiled(key, build)[0].function


def _call(solver: CompiledSolver, arguments: list, guesses: list, fresh: bool) -> tuple[list, SolverReport]:
    """Solve once; an iterate where the model gives NaN ends the solve as failed, with the guesses as outputs."""
    out, report = solver.solve(arguments, fresh)
    return ([ca.DM(g) for g in guesses] if out is None else out), report


class TrajectoryFit:
    """Robust least-squares estimate of a kick from the observed positions of one flight.

    Parameters
    ----------
    scenario : Scenario
        Ball, air (drag and lift laws) and nominal values of everything not estimated.
    observations : Observations
        Positions of one flight, from just after the kick to before (or at) its first touchdown.
    scales : sequence of {"drag", "lift"}
        Force scale factors to estimate. Default: the drag scale.
    fit_spin : bool
        Estimate the spin (only when the model's flight depends on it); otherwise
        hold the scenario's ``kick.spin`` (a measured spin).
    noise : float
        Expected tracking noise (m): the loss scale and the yardstick of the residuals.
    start : {"auto", "ground", "air"}
        Where the kick happens: on the ground (y0 = 0, kick time estimated) or in
        the air at the first sample; ``auto`` decides from the first samples. A
        2D track always starts on the ground.
    kick_window : (float, float) or None
        Interval (s) holding the kick time; default one median sample step
        before the first sample up to it.
    landing_window : (float, float) or None
        2D only: interval (s) holding the touchdown; default from the last
        sample to one median step after it.
    model : FitModel or None
        A shared model (:func:`fit_model`); default the one for ``scenario`` and ``scales``.
    """

    def __init__(
        self,
        scenario: Scenario,
        observations: Observations,
        scales: Sequence[str] = ("drag",),
        fit_spin: bool = True,
        noise: float = DEFAULT_NOISE,
        start: str = "auto",
        kick_window: tuple[float, float] | None = None,
        landing_window: tuple[float, float] | None = None,
        model: FitModel | None = None,
    ) -> None:
        if start not in ("auto", "ground", "air"):
            raise ParameterError(f"start must be auto, ground or air, got {start!r}")
        if not (math.isfinite(noise) and noise > 0):
            raise ParameterError(f"the expected noise must be a positive length in m, got {noise!r}")
        span = observations.t[-1] - observations.t[0]
        if span > MAX_SPAN:
            raise ParameterError(
                f"the observations span {span:.4g} s, more than the {MAX_SPAN:g} s one fit takes "
                f"(one NLP node per {MAX_STEP} s); fit the flight alone: keep rows within {MAX_SPAN:g} s of the kick"
            )
        self.fm = model if model is not None else fit_model(scenario, scales)
        self.scenario, self.observations, self.noise = scenario, observations, float(noise)
        self.scales = self.fm.scales
        self.dimension = 3 if observations.has_height else 2
        self.notes: list[str] = []
        spin_matters = self.fm.dynamics.spin_matters
        self.known_spin = np.asarray(scenario.kick.spin, dtype=float)
        self.fit_spin = fit_spin and spin_matters
        if fit_spin and not spin_matters:
            self.notes.append("spin has no effect on this model's flight: not estimated")
        if not self.fit_spin and spin_matters:
            self.notes.append(f"spin held at the given {tuple(float(w) for w in self.known_spin)} rad/s")
        spun = self.fit_spin or bool(np.any(self.known_spin))
        if "lift" in self.scales and not (spin_matters and spun):
            raise ParameterError("a lift scale needs Magnus lift and a spinning ball: estimate the spin or give it (--spin)")
        if "lift" in self.scales and self.fit_spin:
            self.notes.append(
                "lift scale and spin are nearly interchangeable (lift ~ scale x spin); give the measured spin "
                "(--spin) to determine the lift scale"
            )
        t = observations.t
        step = float(np.median(np.diff(t)))
        self.kick_window = tuple(kick_window) if kick_window is not None else (t[0] - step, t[0])
        self.landing_window = tuple(landing_window) if landing_window is not None else (t[-1], t[-1] + step)
        for name, window in (("kick_window", self.kick_window), ("landing_window", self.landing_window)):
            if not window[0] <= window[1]:
                raise ParameterError(f"{name} must be two times low <= high (s), got {window}")
        if self.kick_window[1] > t[0] + 1e-12:
            raise ParameterError(f"the kick window must end by the first observation (t = {t[0]:g} s)")
        self.grid = _Grid(t)
        self.guess_position, self.guess_velocity = self._first_motion()
        if self.dimension == 2:
            self.start = "ground"
            self.notes.append(
                "2D track: the kick is taken on the ground and the track to end at a touchdown; the height is "
                "reconstructed from the flight time; backspin/topspin (wx, wz) are not identifiable from a ground "
                "track and are held at the given spin"
            )
        elif start == "auto":
            self.start = "ground" if self.guess_position[1] < GROUND_START_HEIGHT else "air"
        else:
            self.start = start
        self.lower, self.upper = self._bounds()
        self.names = self._free_names()
        free_count = len(self.names)
        observed_count = (3 if self.dimension == 3 else 2) * len(t)
        if observed_count <= free_count:
            raise ParameterError(f"{len(t)} observations cannot determine {free_count} parameters; give more")

    # -- set-up -------------------------------------------------------------------
    def _first_motion(self) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at the first sample from a quadratic fit to the first ten."""
        t, pos = self.observations.t, self.observations.position
        k = min(len(t), 10)
        coefficients = np.polyfit(t[:k] - t[0], np.nan_to_num(pos[:k]), 2)
        return coefficients[2], coefficients[1]

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        inf = 1e6
        tol = max(3.0 * self.noise, 0.01)
        lower = [-inf, -tol, -inf, SPEED_RANGE[0], -ELEVATION_LIMIT, -inf]
        upper = [inf, 50.0, inf, SPEED_RANGE[1], ELEVATION_LIMIT, inf]
        if self.start == "ground":
            lower[1] = upper[1] = 0.0
        free_spin = [self.fit_spin and (self.dimension == 3 or k == 1) for k in range(3)]
        for k in range(3):
            lower.append(-SPIN_LIMIT if free_spin[k] else float(self.known_spin[k]))
            upper.append(SPIN_LIMIT if free_spin[k] else float(self.known_spin[k]))
        for low, high in self.fm.scale_bounds:
            lower.append(low)
            upper.append(high)
        return np.array(lower, float), np.array(upper, float)

    def _free_names(self) -> tuple[str, ...]:
        names = [n for n, lo, hi in zip(FULL_NAMES + tuple(f"{s}_scale" for s in self.scales), self.lower, self.upper) if lo < hi]
        if self.dimension == 3 and self.start == "ground" and self.kick_window[0] < self.kick_window[1]:
            names.append("t_kick")
        return tuple(names)

    def _guess(self) -> tuple[np.ndarray, float, float]:
        """Closed-form start: (q, t_k, t_l) from the first samples (and the flight time in 2D)."""
        t = self.observations.t
        position, velocity = self.guess_position.copy(), self.guess_velocity.copy()
        g = self.fm.gravity
        lo, hi = self.kick_window
        tl = 0.5 * (self.landing_window[0] + self.landing_window[1])
        if self.start == "air":
            tk = hi
        elif self.dimension == 3:
            # The earliest time in the window where the quadratic height reaches the ground.
            tau = np.linspace(lo - t[0], hi - t[0], 21)
            heights = position[1] + velocity[1] * tau - 0.5 * g * tau**2
            tk = t[0] + float(tau[int(np.argmin(np.abs(heights)))])
        else:
            tk = 0.5 * (lo + hi)
        back = tk - t[0]
        position = position + velocity * back
        if self.dimension == 2:
            velocity[1] = 0.5 * g * (tl - tk)
        else:
            velocity[1] -= g * back
        if self.start == "ground":
            position[1] = 0.0
        speed = float(np.linalg.norm(velocity))
        theta = math.asin(max(-1.0, min(1.0, velocity[1] / speed))) if speed > 0 else 0.0
        beta = math.atan2(-velocity[2], velocity[0])
        q = np.r_[position, speed, theta, beta, np.clip(self.known_spin, self.lower[6:9], self.upper[6:9]), [1.0] * len(self.scales)]
        q = np.clip(q, self.lower, self.upper)
        return q, tk, tl

    def _node_guess(self, x0: np.ndarray, tk: float, tl: float) -> np.ndarray:
        """Moving states (n_moving, size) at the grid nodes from the data themselves: positions
        interpolated, velocities from a smoothed gradient, the spin of the guess. Starting the
        shooting nodes on the measurements (not on a roll-out of the guess, which drifts from
        them over a long flight) halves IPOPT's iterations on a 1.6 s flight (measured)."""
        t, observed, g = self.observations.t, self.observations.position, self.fm.gravity
        times = self.grid.times
        states = np.repeat(x0.reshape(-1, 1), len(times), axis=1)
        kernel = np.ones(5) / 5.0
        for k in ([0, 1, 2] if self.dimension == 3 else [0, 2]):
            smooth = np.convolve(np.pad(observed[:, k], 2, mode="edge"), kernel, mode="valid")
            states[k] = np.interp(times, t, observed[:, k])
            states[3 + k] = np.interp(times, t, np.gradient(smooth, t))
        if self.dimension == 2:
            tau = times - tk
            vy0 = 0.5 * g * (tl - tk)
            states[1], states[4] = vy0 * tau - 0.5 * g * tau**2, vy0 - g * tau
        return states[list(self.fm.dynamics.moving)]

    def _data(self) -> tuple[np.ndarray, np.ndarray]:
        """Observed positions and weights (3, size) on the grid (zero weight off the samples and for a missing height)."""
        size = self.grid.size
        observed, weights = np.zeros((3, size)), np.zeros((3, size))
        observed[:, self.grid.index] = np.nan_to_num(self.observations.position.T)
        weights[:, self.grid.index] = 1.0
        if self.dimension == 2:
            weights[1, :] = 0.0
        return observed, weights

    # -- solve --------------------------------------------------------------------
    def solve(self, verbose: bool = False) -> FitResult:
        """Fit, flag outliers, compute standard errors, verify and judge the fit."""
        fm, size = self.fm, self.grid.size
        predict = _prediction(fm, size)
        q0, tk0, tl0 = self._guess()
        grid = self.grid.times.reshape(1, -1)
        x0 = fm.initial_state(q0)[0]
        X0 = np.c_[fm.dynamics.split(x0)[0], self._node_guess(x0, tk0, tl0)]
        observed, weights = self._data()
        # A held (measured) spin is not bounded by the spin parameter.
        spin_parameter = SPIN_PARAMETER_LIMIT if self.fit_spin else 1e6
        arguments = [observed, weights, grid, fm.nominal, self.lower, self.upper, self.kick_window, self.noise, spin_parameter]
        guesses = [q0, tk0, X0]
        if self.dimension == 2:
            arguments.append(self.landing_window)
            guesses.append(tl0)
        reports = []
        for hessian in HESSIANS:
            key = _solver_key(fm, self.dimension, size, verbose, hessian)
            solver, fresh = compiled(key, lambda: _build(fm, self.dimension, size, verbose, hessian))
            out, report = _call(solver, [*arguments, *guesses], guesses, fresh)
            reports.append(report)
            if report.success:
                break
        if len(reports) > 1:
            report = SolverReport(
                report.status,
                report.success,
                sum(r.iterations for r in reports),
                sum(r.time_s for r in reports),
                sum(r.build_time_s for r in reports),
            )
            self.notes.append(
                f"the Gauss-Newton solve stopped ({reports[0].status}, {reports[0].iterations} iterations); "
                "solved again with the exact Hessian from the same guess"
            )
        q = np.asarray(out[0]).reshape(-1)
        tk = float(out[1])
        tl = float(out[3]) if self.dimension == 2 else self.landing_window[0]
        return self._result(q, tk, tl, report, predict)

    def _result(self, q: np.ndarray, tk: float, tl: float, report: SolverReport, predict: ca.Function) -> FitResult:
        fm, grid = self.fm, self.grid
        nodes, out0, jacobian = (np.asarray(v) for v in predict(q, tk, tl, grid.times.reshape(1, -1), fm.nominal))
        n = len(self.observations.t)
        fitted = nodes[0:3, grid.index].T
        observed = self.observations.position
        residuals = fitted - observed
        seen = np.isfinite(residuals)
        robust = max(1.4826 * float(np.median(np.abs(residuals[seen] - np.median(residuals[seen])))), NOISE_FLOOR)
        outlying = seen & (np.abs(np.nan_to_num(residuals)) > OUTLIER_FACTOR * robust)
        inlier = seen & ~outlying
        # Jacobian rows of the inlier components: position (3, size) stacked column-major, then the landing height.
        rows = np.array([3 * grid.index[i] + k for i in range(n) for k in range(3) if inlier[i, k]], dtype=int)
        if self.dimension == 2:
            rows = np.r_[rows, jacobian.shape[0] - 1]
        free = [i for i in range(fm.n_q) if self.lower[i] < self.upper[i]]
        columns = free + ([fm.n_q] if "t_kick" in self.names else [])
        r = residuals[inlier]
        dof = max(len(r) - len(columns), 1)
        ssr = float(np.sum(r**2))
        sigma = math.sqrt(ssr / dof)
        notes = list(self.notes)
        # Parameters at a bound of their box are held there by the bound, not by the data.
        held = [c for c in columns if c < fm.n_q and at_bound(q[c], self.lower[c], self.upper[c])]
        active = [c for c in columns if c not in held]
        J = jacobian[rows][:, active]
        covariance, condition, undetermined = self._covariance(J, r, jacobian[rows], active, (tk, tl))
        out0, rollout = out0.reshape(-1), _prediction(fm, grid.size, jacobian=False)
        every = FULL_NAMES + tuple(f"{scale}_scale" for scale in self.scales)
        profiled = [k for k, c in enumerate(active) if c < fm.n_q and every[c] in PROFILED_PARAMETERS]
        curvature = self._nonlinearity(rollout, q, tk, tl, out0, rows, J, covariance, active, profiled)
        measured = np.r_[r, out0[-1:] if self.dimension == 2 else []]
        widened = self._profile_widening(
            rollout, q, tk, tl, out0[rows] - measured, rows, J, covariance, active, curvature > NONLINEARITY_LIMIT, sigma,
            float(np.sum(measured**2)),
        )
        covariance = covariance * np.outer(widened, widened)
        if condition > 1e8:
            notes.append(f"the Jacobian is nearly singular (condition {condition:.3g}): some parameters are not determined by these data")
        to_user = np.array([1.0 if (c >= fm.n_q or c not in (4, 5)) else 180.0 / math.pi for c in columns])
        values = np.r_[q, tk][columns] * to_user
        if "beta" in self.names:
            values[self.names.index("beta")] = wrap_degrees(values[self.names.index("beta")])
        full = np.full((len(columns), len(columns)), np.nan)
        where = [columns.index(c) for c in active]
        full[np.ix_(where, where)] = covariance
        covariance = full * np.outer(to_user, to_user)
        for k in where:
            if undetermined[where.index(k)]:
                covariance[k, :] = covariance[:, k] = np.nan
        errors = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
        spin_bound = self.fit_spin and self._spin_parameter_active(q)
        identifiable = {}
        for name, error, column in zip(self.names, errors, columns):
            span = PLAUSIBLE_RANGE.get(name)
            if span is None:
                span = float(self.upper[column] - self.lower[column])
            identifiable[name] = bool(error < span / 4.0) and not (spin_bound and name in ("wx", "wy", "wz"))
        held_names = [self.names[columns.index(c)] for c in held]
        if held_names:
            notes.append(f"{', '.join(held_names)} at the bound of the box: held by the bound, not the data (no standard error)")
        singular = [self.names[columns.index(c)] for k, c in enumerate(active) if undetermined[k]]
        if singular:
            notes.append(f"not determined by these data, the Jacobian is singular there (no standard error): {', '.join(singular)}")
        profiled = [f"{self.names[columns.index(c)]} x{widened[k]:.2f}" for k, c in enumerate(active) if curvature[k] > NONLINEARITY_LIMIT]
        if profiled:
            notes.append(
                "the model is far from linear over the standard errors of some parameters (relative curvature > "
                f"{NONLINEARITY_LIMIT:g}); their standard errors are from the profile of the sum of squares instead: {', '.join(profiled)}"
            )
        if spin_bound:
            notes.append(f"the spin is at its bound S = r|w|/v0 = {SPIN_PARAMETER_LIMIT:g}: wx, wy, wz are not identifiable")
        kick = {
            "t_kick": tk,
            "position": [float(v) for v in q[0:3]],
            "v0": float(q[3]),
            "theta": math.degrees(q[4]),
            "beta": wrap_degrees(math.degrees(q[5])),
            "spin": [float(v) for v in q[6:9]],
            **{f"{s}_scale": float(q[9 + k]) for k, s in enumerate(self.scales)},
        }
        verified, landing = self._verify(q, tk, fitted, sigma)
        result = FitResult(
            names=self.names,
            values=values,
            standard_errors=errors,
            covariance=covariance,
            t0=tk,
            residual_rms=math.sqrt(ssr / max(len(r), 1)),
            sigma=sigma,
            dof=dof,
            jacobian_condition=condition,
            solver=report,
            kick=kick,
            dimension=self.dimension,
            start=self.start,
            t=self.observations.t,
            observed=observed,
            fitted=fitted,
            residuals=np.where(seen, residuals, np.nan),
            outliers=np.any(outlying, axis=1),
            identifiable=identifiable,
            landing=landing,
            verified=verified,
            notes=notes,
        )
        if result.outliers.any():
            notes.append(f"{int(result.outliers.sum())} sample(s) flagged as outliers (beyond {OUTLIER_FACTOR:g} robust sd) and left out of sigma")
        result.quality = self._judge(q, result)
        return result

    def _covariance(
        self, J: np.ndarray, r: np.ndarray, rows_jacobian: np.ndarray, active: list, times: tuple[float, float]
    ) -> tuple[np.ndarray, float, np.ndarray]:
        """Covariance of the ``active`` columns, the condition number of the column-scaled J, and which are undetermined.

        Huber's covariance of an M-estimate (Huber & Ronchetti 2009, Robust
        Statistics, 2nd ed., Wiley, Sec. 7.6, the first of their three forms):
        C = K^2 [sum psi(u)^2 / (m - p)] / [mean psi'(u)]^2 c^2 (J^T J)^-1 over the
        m inlier components, u = r / c with c the loss scale, psi(u) = u / sqrt(1 + u^2)
        the soft-L1 loss's influence, K = 1 + (p / m) var(psi') / mean(psi')^2.
        For residuals small against c it is s^2 (J^T J)^-1; at r ~ c it is 8 %
        larger (the soft-L1 estimate is less efficient than least squares on
        Gaussian noise, the price of its robustness). A direction in which the
        column-scaled J has a singular value below :data:`NULL_RCOND` of the
        largest is not determined by the data: parameters with a component over
        0.1 in it are ``undetermined`` (a pseudo-inverse would give them a tiny
        variance). In 2D the kick and touchdown ``times`` t, known only to lie in
        their windows, add the mean square distance from the estimate to a time
        uniform in the window, width^2 / 12 + (t - centre)^2, through d theta / d t
        (width^2 / 12 alone was too small when the estimate sits at an end of
        its window, as it often does: rms z-scores of 1.7 for the kick place over
        40 noisy copies of a 2D kick, measured).
        """
        fm = self.fm
        m, p = len(r), len(active)
        u = r / self.noise
        influence, slope = u / np.sqrt(1.0 + u**2), (1.0 + u**2) ** -1.5
        mean_slope = float(np.mean(slope)) if m else 1.0
        correction = 1.0 + (p / max(m, 1)) * float(np.var(slope)) / mean_slope**2 if m else 1.0
        scale = correction**2 * self.noise**2 * float(np.sum(influence**2)) / max(m - p, 1) / mean_slope**2
        column_scale = np.linalg.norm(J, axis=0)
        column_scale[column_scale == 0] = 1.0
        scaled = J / column_scale
        _, singular, vectors = np.linalg.svd(scaled, full_matrices=False) if p else (None, np.ones(0), np.zeros((0, 0)))
        condition = float(singular[0] / singular[-1]) if p and singular[-1] > 0 else (math.inf if p else 1.0)
        null = singular < NULL_RCOND * (singular[0] if p else 1.0)
        undetermined = np.any(np.abs(vectors[null]) > 0.1, axis=0) if null.any() else np.zeros(p, dtype=bool)
        information = np.linalg.pinv(scaled.T @ scaled) / np.outer(column_scale, column_scale)
        covariance = scale * information
        if self.dimension == 2:
            for index, window, instant in ((fm.n_q, self.kick_window, times[0]), (fm.n_q + 1, self.landing_window, times[1])):
                d_theta = -information @ (J.T @ rows_jacobian[:, index])
                spread = (window[1] - window[0]) ** 2 / 12.0 + (instant - 0.5 * (window[0] + window[1])) ** 2
                covariance = covariance + np.outer(d_theta, d_theta) * spread
        return covariance, condition, undetermined

    def _nonlinearity(
        self, rollout: ca.Function, q: np.ndarray, tk: float, tl: float, out0: np.ndarray, rows: np.ndarray,
        J: np.ndarray, covariance: np.ndarray, active: list, checked: list,
    ) -> np.ndarray:
        """Per active column: how far the model departs from its linearisation one standard error away (-).

        Measured for the ``checked`` columns (:data:`PROFILED_PARAMETERS`: those of
        the one strongly nonlinear law of a flight, and beta), 0 for the others.

        Along each parameter's linearised profile direction (the parameter moved by
        one standard error, the others by their regression on it,
        d = C[:, j] / se_j) the predictions move by J d to first order; the
        measure is |f(q +- d) - f(q) - J d| / |J d|, the worse side (a relative
        curvature over the confidence region, after Bates & Watts 1980, "Relative
        curvature measures of nonlinearity", J. R. Stat. Soc. B 42, 1-25). It is
        ~0.01 for the launch speed and angles of a tracked kick; where it is of
        order one the standard error describes the model at the estimate, not the
        data's uncertainty: the lift C_L(S) of the Asai et al. table (a monotone
        cubic) rises from 0.17 S near S = 0 to a slope of 2.8 at S ~ 0.08, so a
        spin the data barely see is estimated on the steep part with a standard
        error several times too small.
        """
        measure = np.zeros(len(active))
        grid, base = self.grid.times.reshape(1, -1), np.r_[q, tk]
        for j in checked:
            se = math.sqrt(covariance[j, j]) if covariance[j, j] > 0 else 0.0
            if not math.isfinite(se) or se == 0.0:
                continue
            step = covariance[:, j] / se
            linear = J @ step
            size = float(np.linalg.norm(linear))
            if not size > 0.0:
                continue
            for sign in (1.0, -1.0):
                moved = base.copy()
                moved[active] += sign * step
                change = np.asarray(rollout(moved[:-1], moved[-1], tl, grid, self.fm.nominal)).reshape(-1)[rows] - out0[rows]
                departure = float(np.linalg.norm(change - sign * linear)) / size
                measure[j] = max(measure[j], departure if math.isfinite(departure) else math.inf)
        return measure

    def _profile_widening(
        self, rollout: ca.Function, q: np.ndarray, tk: float, tl: float, observed_rows: np.ndarray, rows: np.ndarray,
        J: np.ndarray, covariance: np.ndarray, active: list, nonlinear: np.ndarray, sigma: float, floor: float,
    ) -> np.ndarray:
        """Per active column: the factor (>= 1) its standard error takes from the profile of the sum of squares.

        Only for the ``nonlinear`` columns (the others: 1). The parameter is held at
        its estimate +- :data:`PROFILE_STEP` standard errors and the others are
        fitted again by :data:`PROFILE_ITERATIONS` Gauss-Newton steps with the
        Jacobian of the estimate (a chord method: one roll-out per step), least
        squares over the inlier components, from the linearised profile. The rise
        of the sum of squares above ``floor`` (its value at the estimate) gives the
        profile t, tau = sqrt(delta SSR) / s (Bates & Watts 1988, Nonlinear
        Regression Analysis and Its Applications, Wiley, Sec. 6.1); a linear model
        has tau = PROFILE_STEP. Where the data rise less, the interval reaches
        further: the standard error is widened by PROFILE_STEP / tau on the worse
        side, at most :data:`PROFILE_FACTOR_LIMIT`; it is never narrowed.
        """
        factors = np.ones(len(active))
        grid, base = self.grid.times.reshape(1, -1), np.r_[q, tk]
        for j in np.flatnonzero(nonlinear):
            se = math.sqrt(covariance[j, j])
            others = [active[k] for k in range(len(active)) if k != j]
            solve = np.linalg.pinv(np.delete(J, j, axis=1))
            worst = PROFILE_STEP
            for sign in (1.0, -1.0):
                z = base.copy()
                z[active] += sign * PROFILE_STEP * covariance[:, j] / se
                best = math.inf
                for _ in range(PROFILE_ITERATIONS + 1):
                    residual = np.asarray(rollout(z[:-1], z[-1], tl, grid, self.fm.nominal)).reshape(-1)[rows] - observed_rows
                    best = min(best, float(np.sum(residual**2)))
                    z[others] -= solve @ residual
                tau = math.sqrt(max(best - floor, 0.0)) / sigma if sigma > 0 and math.isfinite(best) else 0.0
                worst = min(worst, tau)
            factors[j] = min(PROFILE_STEP / worst, PROFILE_FACTOR_LIMIT) if worst > 0 else PROFILE_FACTOR_LIMIT
        return factors

    def _spin_parameter_active(self, q: np.ndarray) -> bool:
        """Whether the spin parameter r|w|/v0 is at its bound :data:`SPIN_PARAMETER_LIMIT`."""
        radius = 0.5 * float(self.fm.nominal[self.fm.model.layout.index("diameter")])
        return radius * float(np.linalg.norm(q[6:9])) >= SPIN_PARAMETER_LIMIT * q[3] * (1 - 1e-3)

    def predict(self, result: FitResult) -> np.ndarray:
        """Fitted positions (n, 3) at the observation times (m)."""
        return result.fitted

    # -- verification and verdict -------------------------------------------------
    def _verify(self, q: np.ndarray, tk: float, fitted: np.ndarray, sigma: float) -> tuple[dict, dict | None]:
        """Integrate the fitted kick by CVODES: agreement with the fit, airborne over the samples, landing.

        CVODES stops at :data:`VERIFY_POINTS` samples spread over the flight (the
        RK4 error grows smoothly, so its largest value is seen there); the lowest
        height is taken over every fitted sample, which agree with CVODES to the gap.
        """
        fm = self.fm
        x, p = fm.initial_state(q)
        if not fm.dynamics.autonomous and tk != 0.0:
            reason = "time-dependent model and t_kick != 0: shift the times so that the kick is at 0"
            return {"exact_vs_fit": {"holds": False, "reason": reason}}, None
        verify = fm.verifier()
        t = self.observations.t
        points = np.unique(np.linspace(0, len(t) - 1, VERIFY_POINTS).round().astype(int))
        gaps, current, now = [], x, tk
        for i in points:
            current = np.asarray(verify(current, p, now, t[i] - now)).reshape(-1)
            gaps.append(float(np.linalg.norm(current[0:3] - fitted[i])))
            now = t[i]
        gap = max(gaps)
        tolerance = max(3.0 * sigma, 3.0 * self.noise if self.dimension == 2 else 0.0, 0.01)
        lowest = float(np.min(fitted[:, 1]))
        verified = {
            "exact_vs_fit": check(gap <= VERIFY_TOLERANCE, max_gap_m=gap, tolerance_m=VERIFY_TOLERANCE),
            "airborne": check(lowest >= -tolerance, lowest_height_m=lowest, tolerance_m=tolerance),
        }
        return verified, self._landing(current, p, now)

    def _landing(self, state: np.ndarray, p: np.ndarray, now: float) -> dict | None:
        """Where the fitted flight, continued from the last sample, comes down to y = 0 (linear between CVODES steps)."""
        verify, step = self.fm.verifier(), LANDING_STEP
        if state[1] <= 0.0:
            return {"t": float(now), "position": [float(v) for v in state[0:3]]}
        for _ in range(int(LANDING_HORIZON / step)):
            following = np.asarray(verify(state, p, now, step)).reshape(-1)
            if following[1] <= 0.0:
                s = state[1] / (state[1] - following[1])
                point = state[0:3] + s * (following[0:3] - state[0:3])
                return {"t": float(now + s * step), "position": [float(v) for v in point]}
            state, now = following, now + step
        return None

    def _judge(self, q: np.ndarray, result: FitResult) -> dict:
        """Whether the fit can be trusted, and if not, why."""
        reasons = []
        if not result.solver.success:
            reasons.append(f"solver: {result.solver.status}")
        for k, name in enumerate(("wx", "wy", "wz")):
            if name in result.names and at_bound(q[6 + k], -SPIN_LIMIT, SPIN_LIMIT):
                reasons.append(f"{name} = {q[6 + k]:.1f} rad/s at its bound +-{SPIN_LIMIT:g} rad/s (implausible spin)")
        if self.fit_spin and self._spin_parameter_active(q):
            reasons.append(f"spin {np.linalg.norm(q[6:9]):.1f} rad/s at its bound S = r|w|/v0 = {SPIN_PARAMETER_LIMIT:g} (implausible spin)")
        for k, (scale, (low, high)) in enumerate(zip(self.scales, self.fm.scale_bounds)):
            value = q[9 + k]
            if at_bound(value, low, high):
                reasons.append(f"{scale} scale {value:.3f} at its bound [{low:.3g}, {high:.3g}]")
        fraction = float(np.mean(result.outliers))
        if fraction > OUTLIER_FRACTION:
            reasons.append(
                f"{100 * fraction:.0f} % of the samples are outliers (> {100 * OUTLIER_FRACTION:g} %): "
                "not one flight? (samples before the kick or after a contact)"
            )
        if result.residual_rms > RMS_FACTOR * self.noise:
            reasons.append(
                f"residual rms {100 * result.residual_rms:.1f} cm > {RMS_FACTOR:g} x the expected noise {100 * self.noise:.1f} cm"
            )
        for name, verdict in result.verified.items():
            if not verdict.get("holds", False):
                details = verdict.get("reason") or ", ".join(f"{k} {v:.3g}" for k, v in verdict.items() if k != "holds")
                reasons.append(f"verification {name} fails ({details})")
        return {"ok": not reasons, "reasons": reasons}
