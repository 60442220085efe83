"""Figures of one kick, of several kicks side by side, and the seed paper's figures.

Every function writes a PNG and returns its path. Coordinates are the paper's:
x along the pitch, y up, z across.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from soccer_casadi.model.components import Phase
from soccer_casadi.plots.pitch import PAPER, draw_pitch
from soccer_casadi.plots.style import FORCE, SPEED_STYLES, plt, save_figure
from soccer_casadi.simulation.trajectory import Trajectory

PHASE_COLOURS = {Phase.KICK: "tab:red", Phase.FLIGHT: "tab:blue", Phase.CONTACT: "tab:orange",
                 Phase.STICK: "tab:brown", Phase.ROLL: "tab:green", Phase.REST: "black"}


def trajectory_figure(trajectory: Trajectory, path: str | Path) -> Path:
    """Side view, top view, height and forces against time, coloured by phase."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), layout="constrained")
    side, top, height, forces = axes.ravel()
    for code in np.unique(trajectory.phase):
        rows = trajectory.phase == code
        colour = PHASE_COLOURS[Phase(int(code))]
        label = Phase(int(code)).name.lower()
        side.plot(trajectory.position[rows, 0], trajectory.position[rows, 1], ".", ms=2, color=colour, label=label)
        top.plot(trajectory.position[rows, 0], trajectory.position[rows, 2], ".", ms=2, color=colour, label=label)
    for event in trajectory.events:
        side.plot(event.position[0], event.position[1], "k+", ms=6)
        top.plot(event.position[0], event.position[2], "k+", ms=6)
    side.set(xlabel="x (m)", ylabel="y (m)", title="side view")
    top.set(xlabel="x (m)", ylabel="z (m)", title="top view")
    top.invert_yaxis()
    side.legend(loc="upper right", fontsize=8)
    height.plot(trajectory.t, trajectory.position[:, 1], color="tab:blue")
    for event in trajectory.events:
        height.axvline(event.t, color="0.85", lw=0.5, zorder=0)
    height.set(xlabel="t (s)", ylabel="y (m)", title="height; events as grey lines")
    for name, force in trajectory.forces.items():
        magnitude = np.linalg.norm(force, axis=1)
        if np.any(magnitude > 0):
            forces.plot(trajectory.t, magnitude, label=name)
    forces.set(xlabel="t (s)", ylabel="|F| (N)", title="force magnitudes", yscale="symlog")
    forces.legend(fontsize=8)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    fig.suptitle(_title(trajectory))
    return save_figure(fig, path)


def _title(trajectory: Trajectory) -> str:
    parts = []
    if trajectory.apex is not None:
        parts.append(f"apex {trajectory.apex.position[1]:.2f} m at {trajectory.apex.t:.3f} s")
    if trajectory.landing is not None:
        parts.append(f"landing R = {trajectory.horizontal_distance(trajectory.landing):.2f} m at {trajectory.landing.t:.3f} s")
    if trajectory.rest is not None:
        parts.append(f"rest {trajectory.horizontal_distance(trajectory.rest):.2f} m at {trajectory.rest.t:.2f} s")
    return ";  ".join(parts)


def comparison_figure(cases: Sequence[tuple[str, Trajectory]], path: str | Path) -> Path:
    """Top view (x-z), side view (x-y) and ground speed over time of labelled kicks (``soccer compare``)."""
    fig = plt.figure(figsize=(9, 9.5))
    top = fig.add_subplot(3, 1, 1)
    side = fig.add_subplot(3, 1, 2)
    speed = fig.add_subplot(3, 1, 3)
    for label, trajectory in cases:
        position = trajectory.position
        (line,) = top.plot(position[:, 0], position[:, 2], label=label)
        side.plot(position[:, 0], position[:, 1], color=line.get_color())
        ground_speed = (trajectory.velocity[:, 0] ** 2 + trajectory.velocity[:, 2] ** 2) ** 0.5
        speed.plot(trajectory.t, ground_speed, color=line.get_color())
        for event in trajectory.events_of("touchdown") + trajectory.events_of("rest"):
            marker = "o" if event.kind == "touchdown" else "s"
            top.plot(event.position[0], event.position[2], marker, color=line.get_color(), markersize=4)
            side.plot(event.position[0], event.position[1], marker, color=line.get_color(), markersize=4)
    top.set_ylabel("z across the pitch (m)")
    top.set_title("top view (o touchdown, s rest)")
    top.invert_yaxis()
    top.set_aspect("equal", adjustable="box")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize=8)
    side.set_xlabel("x along the pitch (m)")
    side.set_ylabel("y height (m)")
    side.set_title("side view")
    side.grid(True, alpha=0.3)
    speed.set_xlabel("time (s)")
    speed.set_ylabel("horizontal speed (m/s)")
    speed.grid(True, alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def validation_figure(validation, path: str | Path) -> Path:
    """Figs. 5 and 6: x and y against time, this model vs. Hroncova & Gries."""
    fig, (ax_x, ax_y) = plt.subplots(1, 2, figsize=(12, 4.5))
    for ax, model, reference, name, dev in (
        (ax_x, validation.model_x, validation.reference_x, "x", validation.max_dx),
        (ax_y, validation.model_y, validation.reference_y, "y", validation.max_dy),
    ):
        ax.plot(validation.t, model, "k-", lw=2, label="this model (Eqs. 2.11-2.13, exact events)")
        ax.plot(validation.t, reference, "r--", lw=1.5, label=f"Hroncova & Gries, Eqs. 3.1-3.2 (k1 = {validation.k1:.2e} 1/s)")
        ax.set(xlabel="t (s)", ylabel=f"{name} (m)", title=f"Fig. {5 if name == 'x' else 6}: {name}-displacement, max deviation {dev:.3f} m")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Validation: H = {validation.height:.2f} m, R = {validation.range:.2f} m, landing at {validation.landing_t:.3f} s")
    return save_figure(fig, path)


def displacements_figure(trajectories: Sequence[Trajectory], speeds: Sequence[float], path: str | Path) -> Path:
    """Fig. 9: x, y and z against time for each launch speed."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for trajectory, v0, style in zip(trajectories, speeds, SPEED_STYLES):
        for i, ax in enumerate(axes):
            ax.plot(trajectory.t, trajectory.position[:, i], style, color="k", label=f"v0 = {v0:g} m/s")
            apex, landing = trajectory.apex, trajectory.landing
            ax.plot([apex.t, landing.t], [apex.position[i], landing.position[i]], "o", color="tab:red", ms=4)
    for ax, name in zip(axes, "xyz"):
        ax.set(xlabel="t (s)", ylabel=f"{name} (m)", title=f"Fig. 9{'abc'['xyz'.index(name)]}: {name} against time")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Red dots: exact apex and touchdown")
    return save_figure(fig, path)


def height_range_figure(rows, path: str | Path) -> Path:
    """Figs. 10 and 11: max height H and range R against launch speed."""
    speeds = [r.v0 for r in rows]
    fig, (ax_h, ax_r) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax_h.plot(speeds, [r.apex_point[1] for r in rows], "ko-", label="exact apex")
    ax_h.plot(speeds, [r.printed["H"] for r in rows], "rs--", mfc="none", label="paper (printed)")
    ax_r.plot(speeds, [r.landing_range for r in rows], "ko-", label="exact touchdown")
    ax_r.plot(speeds, [r.printed["R"] for r in rows], "rs--", mfc="none", label="paper (at rounded times)")
    ax_h.set(xlabel="v0 (m/s)", ylabel="H (m)", title="Fig. 10: max height H against v0")
    ax_r.set(xlabel="v0 (m/s)", ylabel="R (m)", title="Fig. 11: range R against v0")
    for ax in (ax_h, ax_r):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return save_figure(fig, path)


def points_figure(rows, path: str | Path) -> Path:
    """Figs. 12-15: landing and apex points in 3D, x-z landing line, H against R_H."""
    fig = plt.figure(figsize=(14, 10))
    land3d = fig.add_subplot(2, 2, 1, projection="3d")
    line = fig.add_subplot(2, 2, 2)
    apex3d = fig.add_subplot(2, 2, 3, projection="3d")
    hr = fig.add_subplot(2, 2, 4)
    land = np.array([r.landing_point for r in rows])
    apex = np.array([r.apex_point for r in rows])
    labels = [f"{r.v0:g} m/s" for r in rows]
    top = max(float(np.max(apex[:, 1])), 1.0)
    for ax, points, title in ((land3d, land, "Fig. 12: landing points (on y = 0)"), (apex3d, apex, "Fig. 14: max-height points")):
        ax.scatter(points[:, 0], points[:, 2], points[:, 1], c="k", depthshade=False)
        for point, label in zip(points, labels):
            ax.plot([point[0]] * 2, [point[2]] * 2, [0.0, point[1]], color="0.5", lw=0.8)
            ax.text(point[0], point[2], point[1] + 0.05 * top, label, fontsize=7)
        ax.plot(points[:, 0], points[:, 2], 0.0 * points[:, 1], ":", color="0.5")
        ax.set(xlabel="x (m)", ylabel="z (m)", zlabel="y (m)", title=title, zlim=(0.0, 1.15 * top))
    line.plot(land[:, 0], land[:, 2], "ko-")
    line.set(xlabel="x_R (m)", ylabel="z_R (m)", title=f"Fig. 13: landing points on a line, z/x = {np.mean(land[:, 2] / land[:, 0]):.4f}")
    r_h = np.hypot(apex[:, 0], apex[:, 2])
    hr.plot(r_h, apex[:, 1], "ko-")
    hr.set(xlabel="R_H (m)", ylabel="H (m)", title="Fig. 15: max height H against its range R_H (Eq. 4.8)")
    for ax in (line, hr):
        ax.grid(alpha=0.3)
    return save_figure(fig, path)


def impulse_figure(forces: Sequence[tuple[float, float]], contact_time: float, printed: Sequence[float], path: str | Path) -> Path:
    """Fig. 17: average impulsive force P against launch speed."""
    speeds = [v for v, _ in forces]
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    ax.plot(speeds, [p for _, p in forces], "ko-", label=f"Eq. 4.9 with dt = {contact_time:g} s")
    ax.plot(speeds, printed, "rs--", mfc="none", label="paper (printed)")
    ax.set(xlabel="v0 (m/s)", ylabel="P (N)", title="Fig. 17: impulsive force against v0")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def drag_figure(trajectories: Sequence[Trajectory], speeds: Sequence[float], path: str | Path) -> Path:
    """Fig. 19: drag force components against time for each launch speed."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for trajectory, v0, style in zip(trajectories, speeds, SPEED_STYLES):
        for i, ax in enumerate(axes):
            ax.plot(trajectory.t, trajectory.forces["drag"][:, i], style, color="k", label=f"v0 = {v0:g} m/s")
    for ax, name in zip(axes, "xyz"):
        ax.set(xlabel="t (s)", ylabel=f"F_{name} (N)", title=f"Fig. 19{'abc'['xyz'.index(name)]}: air resistance along {name}")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return save_figure(fig, path)


def pitch_figure(trajectories: Sequence[Trajectory], labels: Sequence[str], path: str | Path, arrows: int = 7) -> Path:
    """Figs. 4, 8, 18: 3D trajectories on the paper's 120 m x 90 m pitch, and a close view with drag arrows.

    The kick spot (the origin) is the middle of one goal line.
    """
    fig = plt.figure(figsize=(16, 7))
    whole = fig.add_subplot(1, 2, 1, projection="3d")
    close = fig.add_subplot(1, 2, 2, projection="3d")
    half = PAPER.width / 2
    top = max(float(np.max(t.position[:, 1])) for t in trajectories)
    reach = max(float(np.max(np.abs(t.position[:, [0, 2]]))) for t in trajectories)
    draw_pitch(whole, PAPER)
    for ax in (whole, close):
        for trajectory, label in zip(trajectories, labels):
            p = trajectory.position
            ax.plot(p[:, 0], p[:, 2], p[:, 1], lw=1.8, label=label)
        ax.set(xlabel="x (m)", ylabel="z (m)", zlabel="y (m)")
        ax.view_init(elev=22, azim=-70)
    whole.set(xlim=(0, PAPER.length), ylim=(-half, half), zlim=(0, max(top, 1.0) * 1.2))
    whole.set_box_aspect((PAPER.length, PAPER.width, 25))
    whole.set_title(f"on the {PAPER.name} (kick spot: middle of the goal line)")
    arrow_length = 0.12 * reach
    for k, trajectory in enumerate(trajectories):
        p, drag = trajectory.position, trajectory.forces["drag"]
        largest = max(float(np.max(np.linalg.norm(drag, axis=1))), 1e-12)
        for i in np.linspace(0, len(p) - 1, arrows).astype(int)[1:-1]:
            d = drag[i] / largest * arrow_length
            close.quiver(p[i, 0], p[i, 2], p[i, 1], d[0], d[2], d[1], color=FORCE, lw=1)
            if k == len(trajectories) - 1:
                close.text(p[i, 0], p[i, 2], p[i, 1] + 0.04 * reach, f"{np.linalg.norm(drag[i]):.2f} N", fontsize=7)
    close.set(xlim=(0, reach * 1.05), ylim=(-reach * 0.6, 0.1 * reach), zlim=(0, top * 1.3))
    close.set_box_aspect((1.0, 0.65, 0.45))
    close.set_title(f"close view; red arrows: air resistance (labelled in N for {labels[-1]})")
    close.legend(fontsize=8, loc="upper left")
    return save_figure(fig, path)
