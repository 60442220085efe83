"""Free kick: the optimum re-simulates over the wall and inside the frame; bad set-ups are refused."""

from __future__ import annotations

import math

import pytest


from soccer_casadi.optimal.problem import KickBounds, position_at
from soccer_casadi.optimal.freekick import GOAL_HEIGHT, GOAL_WIDTH, FreeKickProblem, solve_free_kick
from soccer_casadi.model.params import Ground, ParameterError, Scenario

SCENARIO = Scenario(ground=Ground(name="none"))
NO_SPIN = KickBounds(max_speed=35.0, theta_deg=(0.0, 45.0), max_spin=0.0)


def clearances(problem: FreeKickProblem, solution) -> dict[str, float]:
    """Distance (m) of the crossbar's and each post's axis from the re-simulated line of motion at the goal line."""
    t = solution.verified["in_goal"]["t"]
    at, h = position_at(solution.trajectory, t), 1e-5
    v = (position_at(solution.trajectory, t + h) - position_at(solution.trajectory, t - h)) / (2 * h)
    bar_y, left_z, right_z, _ = problem.frame_axes()
    return {
        "crossbar": (bar_y - at[1]) * v[0] / math.hypot(v[0], v[1]),
        "left": (at[2] - left_z) * v[0] / math.hypot(v[0], v[2]),
        "right": (right_z - at[2]) * v[0] / math.hypot(v[0], v[2]),
    }


def test_fastest_free_kick_over_the_wall_lands_inside_the_frame():
    problem = FreeKickProblem(SCENARIO, distance=22.0, angle_deg=10.0, wall_height=2.0, bounds=NO_SPIN)
    solution = problem.solve()
    assert solution.feasible, solution.verified
    r = SCENARIO.ball.radius
    goal = solution.verified["in_goal"]
    assert abs(goal["off_centre_m"]) <= GOAL_WIDTH / 2 - r + 1e-3
    assert 0.0 <= goal["height_m"] <= GOAL_HEIGHT - 2 * r + 1e-3
    # The shortest flight is the dipping shot: it skims the wall and passes just under the bar (both active:
    # the bar's axis a ball radius plus the bar's half width from its line of motion, so it passes lower than
    # 2.44 m - 2 r, the height that clears a ball crossing level), slower than the speed bound because a
    # faster ball could not drop from 2 m to under the bar in time. The frame is not touched.
    assert solution.verified["wall"]["height_m"] == pytest.approx(2.0, abs=1e-4)
    assert clearances(problem, solution)["crossbar"] == pytest.approx(problem.frame_axes()[3], abs=1e-4)
    assert goal["height_m"] < GOAL_HEIGHT - 2 * r
    assert solution.verified["no_frame_hit"] == {"holds": True, "posts": 0.0, "crossbar": 0.0, "goal": 1.0}
    assert solution.v0 < 35.0 - 1.0
    assert all(start["status"] == "Solve_Succeeded" for start in solution.starts)


def test_keeper_objective_picks_the_far_corner_the_lob_can_reach():
    problem = FreeKickProblem(SCENARIO, keeper=(-2.0, 1.0), bounds=NO_SPIN)
    solution = problem.solve()
    r = SCENARIO.ball.radius
    goal = solution.verified["in_goal"]
    assert solution.feasible
    # Farthest from a keeper standing left of centre: just inside the right post, and low: the lob over the
    # wall comes down so steeply that its line of motion, aimed near the top corner, would meet the 12 cm
    # bar, so the bottom corner (on the ground at the line) is the farthest point it can reach.
    clear = clearances(problem, solution)
    assert clear["right"] == pytest.approx(problem.frame_axes()[3], abs=1e-3)
    assert clear["crossbar"] > problem.frame_axes()[3] and goal["height_m"] == pytest.approx(0.0, abs=1e-3)
    assert solution.verified["no_frame_hit"]["holds"]
    expected = math.hypot(goal["off_centre_m"] + 2.0, goal["height_m"] - (1.0 - r))
    assert solution.objective_value == pytest.approx(expected, abs=1e-3)


def test_routes_are_compared_and_a_wall_covering_the_goal_blocks_the_sides():
    # A 12 m wide, 1 m high wall at 9.15 m: in a straight flight (no spin) only "over" reaches the goal.
    problem, solution = solve_free_kick(SCENARIO, wall_width=12.0, wall_height=1.0, bounds=NO_SPIN)
    assert problem.route == "over"
    assert solution.feasible
    assert any(note.startswith("route left: infeasible") for note in solution.notes)
    assert any(note.startswith("route right: infeasible") for note in solution.notes)


def test_too_high_wall_close_to_the_goal_is_infeasible():
    problem = FreeKickProblem(SCENARIO, distance=12.0, wall_distance=11.0, wall_height=6.0, bounds=NO_SPIN)
    solution = problem.solve()
    assert not solution.feasible


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"distance": 8.0}, "behind the goal"),
        ({"keeper": (5.0, 1.0)}, "outside the goal"),
        ({"objective": "keeper"}, "needs a keeper"),
        ({"route": "under"}, "route must be one of"),
        ({"angle_deg": 85.0}, "angle must lie"),
        ({"wall_height": -1.0}, "wall height"),
    ],
)
def test_bad_free_kicks_raise_one_line_errors(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        FreeKickProblem(SCENARIO, **kwargs)


def test_sidespin_bends_the_ball_round_a_wall_that_blocks_every_straight_path():
    # A 5 m wide, 2.6 m high wall at 9.15 m: no straight flight passes beside it and dips under the bar at 20 m,
    # so without spin the route is infeasible; with the spin free the model's Magnus lift curls the ball round it.
    setup = dict(wall_width=5.0, wall_height=2.6, objective="time", route="right")
    straight = FreeKickProblem(SCENARIO, bounds=NO_SPIN, **setup).solve(starts=(22.0,))
    curled = FreeKickProblem(SCENARIO, **setup).solve(starts=(22.0,))
    assert not straight.feasible
    assert curled.feasible, curled.verified
    assert abs(curled.spin[1]) > 5.0  # sidespin about the vertical axis does the bending
