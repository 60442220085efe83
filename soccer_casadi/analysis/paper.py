"""Reproduce the seed paper: validation (Section 3), Table 1, impulse forces (Section 4).

The numbers come from the symbolic hybrid model and its exact-event simulator;
the paper's printed values are read from ``models/tables/paper_table1.csv``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass

import numpy as np

from soccer_casadi.model.components import Phase
from soccer_casadi.model.config import load_scenario, models_dir, read_toml
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.physics.kick import impulse_force, launch_velocity_of
from soccer_casadi.model.params import Air, Kick, Scenario
from soccer_casadi.simulation.simulator import Simulator
from soccer_casadi.simulation.trajectory import Trajectory


def hroncova_gries(v0: float, theta: float, k1: float, g: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Linear-drag particle of Hroncova & Gries, the paper's Eqs. 3.1-3.2 (m).

    x = v0 cos(theta) (1 - e^{-k1 t}) / k1 and
    y = (g + v0 k1 sin(theta)) (1 - e^{-k1 t}) / k1^2 - g t / k1; the paper
    prints the first term of y over k1, but only k1^2 is dimensionally right
    (and tends to the vacuum parabola as k1 -> 0).

    Parameters
    ----------
    v0 : float
        Launch speed (m/s).
    theta : float
        Projectile angle (rad).
    k1 : float
        Linear drag rate F / (m v) (1/s).
    g : float
        Gravity (m/s^2).
    t : numpy.ndarray
        Times (s).
    """
    decay = -np.expm1(-k1 * np.asarray(t, dtype=float))
    x = v0 * math.cos(theta) * decay / k1
    y = (g + v0 * k1 * math.sin(theta)) * decay / k1**2 - g * np.asarray(t) / k1
    return x, y


@dataclass(frozen=True)
class Validation:
    """Section 3: this model against Hroncova & Gries over the same 7 s.

    Attributes
    ----------
    t : numpy.ndarray
        Times (s) up to the landing.
    model_x, model_y, reference_x, reference_y : numpy.ndarray
        Displacements (m).
    k1 : float
        The reference's linear drag rate K v0 / m (1/s).
    max_dx, max_dy : float
        Largest deviations (m).
    height, range, landing_t : float
        Max height (m), range (m), landing time (s) of the model.
    """

    t: np.ndarray
    model_x: np.ndarray
    model_y: np.ndarray
    reference_x: np.ndarray
    reference_y: np.ndarray
    k1: float
    max_dx: float
    max_dy: float
    height: float
    range: float
    landing_t: float


def validation(scenario: Scenario | None = None) -> Validation:
    """Simulate the validation case and compare it with Eqs. 3.1-3.2."""
    scenario = scenario or load_scenario("validation")
    trajectory = Simulator(HybridModel(scenario)).run()
    kick = scenario.kick
    theta = math.radians(kick.theta_deg)
    K = scenario.air.coefficients(scenario.ball)[0]
    k1 = K * kick.v0 / scenario.ball.mass
    ref_x, ref_y = hroncova_gries(kick.v0, theta, k1, scenario.air.gravity, trajectory.t)
    return Validation(
        t=trajectory.t,
        model_x=trajectory.position[:, 0],
        model_y=trajectory.position[:, 1],
        reference_x=ref_x,
        reference_y=ref_y,
        k1=k1,
        max_dx=float(np.max(np.abs(trajectory.position[:, 0] - ref_x))),
        max_dy=float(np.max(np.abs(trajectory.position[:, 1] - ref_y))),
        height=float(trajectory.apex.position[1]),
        range=trajectory.horizontal_distance(trajectory.landing),
        landing_t=trajectory.landing.t,
    )


@dataclass(frozen=True)
class TableRow:
    """One speed of Table 1, located exactly and as the paper read it.

    Attributes
    ----------
    v0 : float
        Launch speed (m/s).
    apex_t, apex_point : float, numpy.ndarray
        Exact apex time (s) and point (m).
    landing_t, landing_point, landing_range : float, numpy.ndarray, float
        Exact first touchdown time (s), point (m) and range R (m, Eq. 4.7).
    read_apex_point, read_landing_point : numpy.ndarray
        The flight's position at the paper's printed (rounded) times (m); the
        landing one continues the flight below y = 0 where the paper's time is late.
    read_range : float
        Distance on the ground plane at the paper's landing time (m).
    printed : dict
        The paper's printed row.
    """

    v0: float
    apex_t: float
    apex_point: np.ndarray
    landing_t: float
    landing_point: np.ndarray
    landing_range: float
    read_apex_point: np.ndarray
    read_landing_point: np.ndarray
    read_range: float
    printed: dict[str, float]


def _printed(name: str) -> list[dict[str, float]]:
    with (models_dir() / "tables" / name).open() as handle:
        rows = [line for line in handle if not line.startswith("#")]
    return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(rows)]


def printed_table1() -> list[dict[str, float]]:
    """The paper's Table 1 as printed (``models/tables/paper_table1.csv``)."""
    return _printed("paper_table1.csv")


def printed_impulse_forces() -> dict[float, float]:
    """The paper's printed impulsive forces, v0 (m/s) -> P (N) (``models/tables/paper_impulse.csv``)."""
    return {row["v0"]: row["P"] for row in _printed("paper_impulse.csv")}


def case_study_speeds(path: str = "case_study") -> tuple[list[float], float]:
    """The case study's speeds (m/s) and foot-ball contact time (s) from its ``[study]`` table."""
    document = read_toml(models_dir() / "scenarios" / f"{path}.toml")
    study = document.get("study", {})
    return [float(v) for v in study["speeds"]], float(study["contact_time"])


def kick_at(scenario: Scenario, v0: float) -> Scenario:
    """The scenario with another launch speed."""
    kick = scenario.kick
    return scenario.replace(kick=Kick(v0=v0, theta_deg=kick.theta_deg, beta_deg=kick.beta_deg))


def table1(scenario: Scenario | None = None) -> tuple[list[TableRow], list[Trajectory]]:
    """Table 1 rows and the four trajectories of the case study."""
    scenario = scenario or load_scenario("case_study")
    printed = {row["v0"]: row for row in printed_table1()}
    speeds, _ = case_study_speeds()
    rows, trajectories = [], []
    for v0 in speeds:
        case = kick_at(scenario, v0)
        simulator = Simulator(HybridModel(case))
        trajectory = simulator.run()
        x0 = simulator.model.initial_state()
        paper = printed[v0]
        read_apex = simulator.integrate_phase(Phase.FLIGHT, x0, paper["t_H"])[0:3]
        read_landing = simulator.integrate_phase(Phase.FLIGHT, x0, paper["t_R"])[0:3]
        rows.append(
            TableRow(
                v0=v0,
                apex_t=trajectory.apex.t,
                apex_point=trajectory.apex.position,
                landing_t=trajectory.landing.t,
                landing_point=trajectory.landing.position,
                landing_range=trajectory.horizontal_distance(trajectory.landing),
                read_apex_point=read_apex,
                read_landing_point=read_landing,
                read_range=math.hypot(read_landing[0], read_landing[2]),
                printed=paper,
            )
        )
        trajectories.append(trajectory)
    return rows, trajectories


def impulse_forces(scenario: Scenario, speeds: list[float], contact_time: float) -> list[tuple[float, float]]:
    """(v0, |P|) for a ball at rest kicked to v0 in ``contact_time`` (Eq. 4.9), in (m/s, N)."""
    out = []
    for v0 in speeds:
        v2 = launch_velocity_of(kick_at(scenario, v0).kick)
        out.append((v0, float(np.linalg.norm(impulse_force(scenario.ball.mass, (0.0, 0.0, 0.0), v2, contact_time)))))
    return out


def equation_2_6_K(scenario: Scenario) -> float:
    """K = rho C_d pi d^2 / 8 (kg/m) from the scenario's air and ball, ignoring a given K."""
    air = scenario.air
    return Air(density=air.density, cd=air.cd).coefficients(scenario.ball)[0]


def format_table1(rows: list[TableRow]) -> str:
    """Table 1 as text: exact events, the paper's reading, and its printed values."""
    lines = [
        "Table 1, exactly located (event times from root finding):",
        f"{'v0':>4} {'H':>7} {'t_H':>7} {'(x_H, y_H, z_H)':>27} {'R':>7} {'t_R':>7} {'(x_R, y_R, z_R)':>27}",
    ]
    for r in rows:
        lines.append(
            f"{r.v0:4.0f} {r.apex_point[1]:7.3f} {r.apex_t:7.3f} {_point(r.apex_point):>27} "
            f"{r.landing_range:7.3f} {r.landing_t:7.3f} {_point(r.landing_point):>27}"
        )
    lines += [
        "",
        "Table 1 as the paper read it (positions at its rounded times) vs. as printed:",
        f"{'v0':>4} {'t_H':>5} {'apex point here':>25} {'printed':>25} {'t_R':>5} {'point here':>25} "
        f"{'printed':>25} {'R here':>7} {'printed':>7} {'dR':>6}",
    ]
    for r in rows:
        p = r.printed
        lines.append(
            f"{r.v0:4.0f} {p['t_H']:5.2f} {_point(r.read_apex_point):>25} {_point([p['x_H'], p['y_H'], p['z_H']]):>25} "
            f"{p['t_R']:5.2f} {_point(r.read_landing_point):>25} {_point([p['x_R'], p['y_R'], p['z_R']]):>25} "
            f"{r.read_range:7.2f} {p['R']:7.2f} {r.read_range - p['R']:+6.2f}"
        )
    lines += [
        "",
        "Note: the paper's 'landing' points are the positions at the rounded times 0.5/1.0/1.5/2.0 s,",
        "not at touchdown: e.g. v0 = 20 m/s touches down at "
        f"{rows[-1].landing_t:.3f} s with R = {rows[-1].landing_range:.2f} m, "
        f"while at 2.0 s the ball would be {-rows[-1].read_landing_point[1]:.2f} m below the ground.",
    ]
    return "\n".join(lines)


def _point(p) -> str:
    return "(" + ", ".join(f"{v:.2f}" for v in p) + ")"
