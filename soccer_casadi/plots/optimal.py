"""Figures of optimal kicks and trajectory fits."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from soccer_casadi.model.pitch import GOAL_WIDTH, PENALTY_AREA_WIDTH
from soccer_casadi.plots.pitch import LAWS_OF_THE_GAME, draw_goal, draw_pitch
from soccer_casadi.plots.style import BALL, KEEPER, MARKINGS, WALL, plt, save_figure

if TYPE_CHECKING:
    from soccer_casadi.optimal.problem import KickSolution
    from soccer_casadi.optimal.freekick import FreeKickProblem

#: Margin around what a free-kick top view shows (the flight, the wall and the penalty area), m.
MARGIN = 1.0


def freekick_figure(problem: "FreeKickProblem", solution: "KickSolution", path: str | Path) -> Path:
    """Top view and the view from behind the ball of a free kick: wall, goal, keeper and the flight.

    Parameters
    ----------
    problem : FreeKickProblem
    solution : KickSolution
        Its exact re-simulation (``solution.trajectory``) is drawn, cut at the goal line.
    path : str or Path
        PNG file to write.

    Returns
    -------
    Path
    """
    r = problem.radius
    traj = solution.trajectory
    position = traj.position if traj is not None else np.concatenate(solution.nodes, axis=1)[0:3].T
    keep = position[:, 0] <= problem.goal_line_x + 0.5
    position = position[keep]
    fig, (top, front) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [1.4, 1]})
    # Top view: x along the pitch (up the page), z across; the goal on the far goal line.
    left_end, right_end = problem.wall_ends()
    xg, zg = problem.goal_line_x, problem.goal_centre_z
    draw_pitch(top, LAWS_OF_THE_GAME, xg - LAWS_OF_THE_GAME.length, zg, x_up=True)
    top.plot(position[:, 2], position[:, 0], color=BALL, label="ball centre (exact re-simulation)")
    top.plot([left_end[2], right_end[2]], [left_end[0], right_end[0]], color=WALL, lw=6, label="wall")
    if problem.keeper is not None:
        top.plot([zg + problem.keeper[0]], [xg], "s", color=KEEPER, ms=10, label="keeper")
    top.plot([0], [0], "o", color=MARKINGS, mec="k", label="ball at the kick")
    across = np.concatenate([position[:, 2], [left_end[2], right_end[2], zg - PENALTY_AREA_WIDTH / 2, zg + PENALTY_AREA_WIDTH / 2]])
    top.set(xlim=(across.min() - MARGIN, across.max() + MARGIN), ylim=(min(0.0, position[:, 0].min()) - MARGIN, xg + MARGIN))
    top.set_xlabel("z across the pitch (m)")
    top.set_ylabel("x along the pitch (m)")
    top.set_aspect("equal", adjustable="box")
    top.set_title("top view")
    top.legend(loc="lower left", fontsize=8)
    # View from behind the ball: lateral (to the kicker's right) and height above the ground.
    right = problem.to_the_right
    lateral = position @ right
    height = position[:, 1] + r
    distance = position @ problem.towards_goal
    front.plot(lateral, height, color=BALL, alpha=0.5, label="flight")
    wall_d, wall_h, width, offset = problem.wall
    front.add_patch(plt.Rectangle((offset - width / 2, 0), width, wall_h, color=WALL, alpha=0.4, label="wall"))
    draw_goal(front, np.array([xg, 0.0, zg - GOAL_WIDTH / 2]) @ right, np.array([xg, 0.0, zg + GOAL_WIDTH / 2]) @ right)
    at_goal = np.argmin(np.abs(position[:, 0] - xg))
    at_wall = np.argmin(np.abs(distance - wall_d))
    for index, label, colour in ((at_wall, "at the wall", WALL), (at_goal, "at the goal line", BALL)):
        front.add_patch(plt.Circle((lateral[index], height[index]), r, fill=False, color=colour, lw=2, label=f"ball {label}", zorder=4))
    if problem.keeper is not None:
        kz = np.array([xg, 0.0, zg + problem.keeper[0]]) @ right
        front.plot([kz], [problem.keeper[1]], "s", color=KEEPER, ms=10, label="keeper")
    front.set_xlabel("to the kicker's right (m)")
    front.set_ylabel("height above the ground (m)")
    front.set_aspect("equal", adjustable="datalim")
    front.set_title("seen from behind the ball")
    front.legend(loc="best", fontsize=8)
    kick = solution.kick_dict()
    fig.suptitle(
        f"free kick: v0 = {kick['v0']:.2f} m/s, theta = {kick['theta']:.2f} deg, beta = {kick['beta']:.2f} deg, "
        f"flight {solution.flight_time:.3f} s ({problem.route} the wall)"
    )
    fig.tight_layout()
    return save_figure(fig, path)


def fit_figure(observations, result, predicted: np.ndarray, path: str | Path) -> Path:
    """Observed and fitted positions (side and top views) and the residuals of a trajectory fit.

    Parameters
    ----------
    observations : Observations
    result : FitResult
    predicted : numpy.ndarray
        (n, 3) fitted positions at the observation times (m).
    path : str or Path
        PNG file to write.

    Returns
    -------
    Path
    """
    observed = observations.position
    fig, (side, top, residual) = plt.subplots(3, 1, figsize=(9, 10))
    for axis, column, label in ((side, 1, "height y (m)"), (top, 2, "z across (m)")):
        axis.plot(observed[:, 0], observed[:, column], ".", color="k", ms=4, label="observed")
        axis.plot(predicted[:, 0], predicted[:, column], color=BALL, label="fitted flight")
        axis.set_xlabel("x along the pitch (m)")
        axis.set_ylabel(label)
        axis.legend(fontsize=8)
    side.set_title("side view")
    top.set_title("top view")
    for k, name in enumerate("xyz"):
        residual.plot(observations.t, 100 * (observed[:, k] - predicted[:, k]), ".-", lw=0.6, label=f"{name}")
    residual.axhline(0, color="0.5", lw=0.8)
    residual.set_xlabel("t (s)")
    residual.set_ylabel("observed - fitted (cm)")
    residual.set_title(f"residuals: rms {100 * result.residual_rms:.2f} cm, estimated noise {100 * result.sigma:.2f} cm")
    residual.legend(fontsize=8)
    v0, v0_se = result.estimate("v0")
    theta, theta_se = result.estimate("theta")
    beta, beta_se = result.estimate("beta")
    fig.suptitle(
        f"fit: v0 = {v0:.2f} +/- {v0_se:.2f} m/s, theta = {theta:.2f} +/- {theta_se:.2f} deg, beta = {beta:.2f} +/- {beta_se:.2f} deg"
    )
    fig.tight_layout()
    return save_figure(fig, path)


def flight_figure(trajectory, target, obstacles, title: str, path: str | Path, radius: float) -> Path:
    """Side and top views of an optimal kick's exact re-simulation with its target and obstacles.

    Parameters
    ----------
    trajectory : Trajectory
        The exact-event re-simulation.
    target : sequence of float
        Target point (m).
    obstacles : array of (X, H)
        Planes x = X the centre passes at least H high (m).
    title : str
    path : str or Path
        PNG file to write.
    radius : float
        Ball radius (m): heights are drawn above the ground (y + r).

    Returns
    -------
    Path
    """
    position = trajectory.position
    fig, (side, top) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    side.plot(position[:, 0], position[:, 1] + radius, color=BALL, label="ball centre (exact re-simulation)")
    side.axhline(0.0, color="0.4", lw=1)
    for k, (x, h) in enumerate(obstacles):
        side.plot([x, x], [0.0, h], color=WALL, lw=4, label="obstacle: lowest point clears its top" if k == 0 else None)
    side.plot([target[0]], [target[1] + radius], "*", color="k", ms=12, label="target")
    side.set_ylabel("height of the centre above the ground (m)")
    side.legend(fontsize=8)
    top.plot(position[:, 0], position[:, 2], color=BALL)
    top.plot([target[0]], [target[2]], "*", color="k", ms=12)
    for x, _ in obstacles:
        top.axvline(x, color=WALL, lw=1)
    top.set_xlabel("x along the pitch (m)")
    top.set_ylabel("z across (m)")
    top.invert_yaxis()
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def route_figure(solution, goal, path: str | Path, radius: float, title: str) -> Path:
    """Side view along the pass and top view of a routed kick's exact re-simulation, by phase.

    Parameters
    ----------
    solution : RouteSolution
        Its exact re-simulation (``solution.trajectory``) is drawn, each phase in its own
        colour, touchdowns marked, up to the arrival (or the rest).
    goal : sequence of float
        Target or rest spot (m).
    path : str or Path
        PNG file to write.
    radius : float
        Ball radius (m): heights are drawn above the ground (y + r).
    title : str

    Returns
    -------
    Path
    """
    from soccer_casadi.model.components import Phase

    traj = solution.trajectory
    keep = traj.t <= solution.arrival_time + 1e-9
    position, phase = traj.position[keep], traj.phase[keep]
    start = position[0]
    along = np.asarray(goal, float) - start
    along[1] = 0.0
    along /= max(np.linalg.norm(along), 1e-12)
    distance = (position - start) @ along
    fig, (side, top) = plt.subplots(2, 1, figsize=(10, 7))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, code in enumerate(sorted(set(int(c) for c in phase))):
        name = Phase(code).name.lower()
        mask = np.where(phase == code, 1.0, np.nan)
        side.plot(distance * mask, (position[:, 1] + radius) * mask, color=colours[k % len(colours)], lw=2, label=name)
        top.plot(position[:, 0] * mask, position[:, 2] * mask, color=colours[k % len(colours)], lw=2, label=name)
    touchdowns = [e for e in traj.events_of("touchdown") if e.t <= solution.arrival_time + 1e-9]
    if touchdowns:
        at = np.array([e.position for e in touchdowns])
        side.plot((at - start) @ along, at[:, 1] + radius, "v", color="k", label="touchdown")
        top.plot(at[:, 0], at[:, 2], "v", color="k")
    goal_distance = (np.asarray(goal, float) - start) @ along
    side.plot([goal_distance], [goal[1] + radius], "*", color="k", ms=14, label="target")
    side.axhline(0.0, color="0.4", lw=1)
    side.set_xlabel("distance along the pass (m)")
    side.set_ylabel("height of the centre above the ground (m)")
    side.legend(fontsize=8)
    draw_pitch(top, LAWS_OF_THE_GAME, start[0] - 10.0, start[2])
    top.plot([goal[0]], [goal[2]], "*", color="k", ms=14)
    span = np.concatenate([position[:, 0], [goal[0]]])
    across = np.concatenate([position[:, 2], [goal[2]]])
    top.set(xlim=(span.min() - 3, span.max() + 3), ylim=(across.min() - 3, across.max() + 3))
    top.set_xlabel("x along the pitch (m)")
    top.set_ylabel("z across (m)")
    top.invert_yaxis()
    top.legend(fontsize=8, loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)
