"""``soccer optimize pass --route``: passes through the ground phases (issue 13).

The done-when cases from the command line, checked with ``soccer simulate``;
``--stop-at`` and ``--arrive-speed``; each route's optimum against a
brute-force search of the batch kernel over a fine grid of kicks; one-line
errors for bad input.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from soccer_casadi.batch.kernel import simulate_batch
from soccer_casadi.cli.main import main
from soccer_casadi.model import config
from soccer_casadi.model.components import Phase
from soccer_casadi.model.params import Scenario
from soccer_casadi.optimal.modes import Leg
from soccer_casadi.optimal.problem import KickBounds, position_at
from soccer_casadi.optimal.routes import RouteProblem, follows_route

GROUND_PASS = ["--to", "20,0,-5", "--time", "2.5", "--route", "ground", "--ground", "grass"]
BOUNCING_PASS = ["--to", "30,0,8", "--time", "3.0", "--route", "bounce", "--ground", "grass"]
#: The issue's acceptance: the re-simulated ball within 5 cm of the target.
DONE_WHEN = 0.05


def _optimize(capsys, argv: list[str]) -> tuple[int, dict]:
    status = main(["optimize", "pass", *argv, "--json"])
    return status, json.loads(capsys.readouterr().out)


def _simulate(capsys, kick: dict, t_end: float) -> dict:
    spin = ",".join(repr(w) for w in kick["spin"])
    argv = ["simulate", "--v0", repr(kick["v0"]), "--theta", repr(kick["theta"]), "--beta", repr(kick["beta"]),
            "--spin", spin, "--ground", "grass", "--t-end", repr(t_end), "--json"]
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def figure(tmp_path_factory):
    return tmp_path_factory.mktemp("routes") / "ground.png"


@pytest.fixture(scope="module")
def ground_pass(figure):
    return _run_module([*GROUND_PASS, "--plot", str(figure)])


@pytest.fixture(scope="module")
def bouncing_pass():
    return _run_module(BOUNCING_PASS)


def _run_module(argv: list[str]) -> tuple[int, dict]:
    """``soccer optimize pass ARGV --json`` once per module (capsys is per test): status and JSON."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(["optimize", "pass", *argv, "--json"])
    return status, json.loads(out.getvalue())


def test_ground_pass_arrives_rolling_at_the_target(ground_pass, capsys):
    status, result = ground_pass
    assert status == 0 and result["feasible"]
    assert result["route"] == "ground" and result["modes"][-1] == "roll->arrival"
    assert set(result["kick"]) == {"v0", "theta", "beta", "spin"}
    assert result["verified"]["modes"]["holds"] and result["verified"]["target"]["error_m"] <= 0.01
    assert result["verified"]["route"]["holds"]
    # the cheapest of the verified kicks over the touchdown counts tried (a level skid here, hops from a downward one)
    assert result["kick"]["v0"] == min(t["v0"] for t in result["tried"] if t.get("feasible"))
    assert np.asarray(result["sensitivity"]["jacobian"]).shape == (3, 6)
    final = _simulate(capsys, result["kick"], 2.5)["final"]
    assert final["phase"] == "roll"
    assert math.dist(final["position"], (20.0, 0.0, -5.0)) <= DONE_WHEN


def test_bouncing_pass_arrives_after_a_bounce(bouncing_pass, capsys):
    status, result = bouncing_pass
    assert status == 0 and result["feasible"]
    assert result["route"] == "bounce" and result["verified"]["route"]["touchdowns"] >= 1
    simulated = _simulate(capsys, result["kick"], 3.0)
    assert simulated["landing"]["t"] < 3.0 - 1e-3  # touched down before the arrival
    assert math.dist(simulated["final"]["position"], (30.0, 0.0, 8.0)) <= DONE_WHEN


def test_ground_pass_figure_is_written(ground_pass, figure):
    assert ground_pass[0] == 0
    assert figure.stat().st_size > 10_000


def test_stop_at_rests_at_the_spot(capsys):
    status, result = _optimize(capsys, ["--stop-at", "20,-5", "--route", "ground", "--ground", "grass"])
    assert status == 0 and result["verified"]["rest"]["holds"]
    assert result["modes"][-1] == "roll->rest"
    final = _simulate(capsys, result["kick"], result["arrival_time"] + 1.0)["final"]
    assert final["phase"] == "rest"
    assert math.dist(final["position"], (20.0, 0.0, -5.0)) <= DONE_WHEN


def test_arrive_speed_bounds_the_arrival(ground_pass, capsys):
    speed = ground_pass[1]["arrival"]["speed"]  # the ground pass arrives at this speed (m/s)
    status, result = _optimize(capsys, [*GROUND_PASS, "--arrive-speed", f"{speed + 0.2:.3f}"])
    assert status == 0 and result["verified"]["arrive_speed"]["holds"]
    assert result["verified"]["arrive_speed"]["speed_m_per_s"] <= speed + 0.2
    # a rolling ball slower than 2 m/s at 2.5 s has stopped short of 20 m: no kick of the route
    status, result = _optimize(capsys, [*GROUND_PASS, "--arrive-speed", "2"])
    assert status == 1 and not result["feasible"]


def _grid_best(kicks: np.ndarray, T: float, target, admissible, tolerance: float) -> float:
    """Least launch speed (m/s) of the grid kicks that follow the route and end within ``tolerance`` (m) of the target."""
    grass = config.load_ground("grass")
    at = simulate_batch(kicks[:, 0], kicks[:, 1], kicks[:, 2], ground=grass, t_end=T, dt=T / 10)
    before = simulate_batch(kicks[:, 0], kicks[:, 1], kicks[:, 2], ground=grass, t_end=T - 2e-3)
    miss = np.linalg.norm(at.samples[:, -1, 0:3] - np.asarray(target), axis=1)
    ok = admissible(before.touchdowns, at.sample_phase[:, -1]) & (miss <= tolerance)
    assert ok.any(), "the fine grid has no kick of the route near the target"
    return float(kicks[ok, 0].min())


#: A grid kick is "at the target" within this (m); the cost margin allows for it and the grid's speed step.
GRID_TOLERANCE = 0.25


def _margin(result: dict, speed_step: float) -> float:
    """The grid's speed step plus the launch speed that moves the arrival by GRID_TOLERANCE (by the JSON's sensitivity)."""
    along = np.linalg.norm(np.asarray(result["sensitivity"]["jacobian"])[:, 0])
    return speed_step + GRID_TOLERANCE / along


def test_ground_pass_is_no_worse_than_a_fine_grid(ground_pass):
    result = ground_pass[1]
    touchdowns = result["verified"]["route"]["touchdowns"]
    aim = math.degrees(math.atan2(5.0, 20.0))
    # however it leaves the foot (level, downward, or rising to land and roll in), with the answer's touchdowns
    V, TH = np.meshgrid(np.arange(13.0, 17.0, 0.02), np.r_[-1.0, -0.5, 0.0:40.0:2.0], indexing="ij")
    kicks = np.column_stack([V.ravel(), TH.ravel(), np.full(V.size, aim)])
    best = _grid_best(kicks, 2.5, (20, 0, -5), lambda td, phase: (td == touchdowns) & (phase == int(Phase.ROLL)),
                      GRID_TOLERANCE)
    assert result["kick"]["v0"] <= best + _margin(result, 0.02)


def test_bouncing_pass_is_no_worse_than_a_fine_grid(bouncing_pass):
    result = bouncing_pass[1]
    touchdowns = result["verified"]["route"]["touchdowns"]
    aim = math.degrees(math.atan2(-8.0, 30.0))
    V, TH = np.meshgrid(np.arange(15.0, 23.0, 0.05), np.arange(20.0, 56.0, 0.5), indexing="ij")
    kicks = np.column_stack([V.ravel(), TH.ravel(), np.full(V.size, aim)])
    best = _grid_best(kicks, 3.0, (30, 0, 8), lambda td, phase: td == touchdowns, GRID_TOLERANCE)
    assert result["kick"]["v0"] <= best + _margin(result, 0.05)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--to", "20,0,0", "--time", "2", "--route", "roll"], "invalid choice: 'roll'"),
        (["--to", "20,0,0", "--time", "2", "--route", "ground", "--bounces", "0"], "--bounces applies to --route bounce"),
        (["--to", "20,0,0", "--time", "2", "--route", "bounce", "--bounces", "0"], "--bounces must be >= 1"),
        (["--to", "20,0,0", "--time", "2", "--route", "bounce", "--ground", "none"], "needs a ground"),
        (["--stop-at", "20,0", "--to", "20,0,0", "--route", "ground"], "--stop-at replaces --to and --time"),
        (["--to", "20,0,0", "--route", "ground"], "needs --to X,Y,Z and --time T, or --stop-at X,Z"),
        (["--to", "20,0,0", "--time", "2", "--arrive-speed", "3"], "apply to --route ground, bounce or auto"),
        (["--to", "20,0,0", "--time", "2", "--route", "ground", "--kick-duration", "0.01"], "--kick-duration applies to --route air"),
    ],
)
def test_bad_route_input_is_one_line_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) if "invalid choice" in message else contextlib.nullcontext():
        status = main(["optimize", "pass", *argv])
        assert status == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_route_is_refused_where_it_has_no_meaning(capsys):
    assert main(["optimize", "target", "--to", "20,0,0", "--route", "bounce"]) == 2
    err = capsys.readouterr().err.strip()
    assert "a target has no arrival time" in err and len(err.splitlines()) == 1


def test_unreachable_ground_pass_is_reported_infeasible(capsys):
    status = main(["optimize", "pass", "--to", "60,0,0", "--time", "2", "--route", "ground", "--max-speed", "12"])
    assert status == 1
    assert "INFEASIBLE" in capsys.readouterr().out


def test_bounce_route_is_the_cheapest_over_touchdown_counts(bouncing_pass):
    result = bouncing_pass[1]

    def touchdowns(modes: list[str]) -> int:
        return sum(1 for m in modes if m.startswith("flight->") and m != "flight->arrival")

    solved = [t for t in result["tried"] if "modes" in t]
    first = next(k for k, t in enumerate(solved) if t["feasible"])
    # a verified one-bounce kick does not end the search: the guesses with more bounces are solved too
    assert any(touchdowns(t["modes"]) > touchdowns(solved[first]["modes"]) for t in solved[first + 1:])
    assert result["kick"]["v0"] == min(t["v0"] for t in solved if t["feasible"])


def _leg(phase: Phase, kind: str, duration: float = 0.5) -> Leg:
    return Leg(phase, None if kind == "arrival" else 0, kind, duration)


@pytest.mark.parametrize(
    "legs, ground, bounce, air",
    [
        ([_leg(Phase.CONTACT, "rolling"), _leg(Phase.ROLL, "arrival")], True, False, False),  # a skid, then the roll
        ([_leg(Phase.FLIGHT, "touchdown"), _leg(Phase.CONTACT, "rolling"), _leg(Phase.ROLL, "arrival")],
         True, True, False),  # a chip that lands and rolls in: ground however it left the foot, and a bounce
        ([_leg(Phase.FLIGHT, "touchdown"), _leg(Phase.CONTACT, "liftoff"), _leg(Phase.FLIGHT, "arrival")],
         False, True, False),
        ([_leg(Phase.FLIGHT, "arrival")], False, False, True),
        ([_leg(Phase.FLIGHT, "touchdown", 1e-6), _leg(Phase.CONTACT, "liftoff"), _leg(Phase.FLIGHT, "arrival")],
         False, False, True),  # a touchdown 1 us after a level launch is no bounce: it lifts off and arrives in flight
    ],
)
def test_route_of_a_mode_sequence(legs, ground, bounce, air):
    assert follows_route(legs, "ground", None, False) is ground
    assert follows_route(legs, "bounce", None, False) is bounce
    assert follows_route(legs, "air", None, False) is air


def test_free_spin_is_no_dearer_and_verifies():
    scenario = Scenario(ground=config.load_ground("grass"))
    target = dict(target=(20.0, 0.0, -5.0), arrival_time=2.5)
    plain = RouteProblem(scenario, "ground", **target)
    guess = plain.guesses()[0]
    spun = RouteProblem(scenario, "ground", bounds=KickBounds(max_spin=30.0), **target)
    without, free = plain.solve_from(guess), spun.solve_from(guess)
    spun.verify(free)
    assert free.feasible, free.verified
    assert free.cost <= without.cost + 1e-6
    assert np.abs(free.kick[3:6]).max() > 1e-3  # the spin is used, within its bound
    assert np.abs(free.kick[3:6]).max() <= 30.0


def test_bouncing_pass_sensitivity_matches_finite_differences_of_the_exact_simulator(bouncing_pass):
    """Every column of the JSON's d(arrival)/d(kick), the spins' too, against central differences of
    ``simulate()`` (the contact legs' RK4 steps must be stable for the patch's twisting friction, which an
    unspun kick leaves at rest: at 1 ms steps its column read 849 and -3184 m per rad/s, 1e5 times too big)."""
    result = bouncing_pass[1]
    problem = RouteProblem(Scenario(ground=config.load_ground("grass")), "bounce", target=(30.0, 0.0, 8.0), arrival_time=3.0)
    kick = np.array([result["kick"]["v0"], result["kick"]["theta"], result["kick"]["beta"], *result["kick"]["spin"]])
    jacobian = np.asarray(result["sensitivity"]["jacobian"])
    for column, h in enumerate((1e-4, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2)):
        up, down = kick.copy(), kick.copy()
        up[column] += h
        down[column] -= h
        difference = (position_at(problem.simulate(up, 3.05), 3.0) - position_at(problem.simulate(down, 3.05), 3.0)) / (2 * h)
        assert np.allclose(jacobian[:, column], difference, rtol=0.02, atol=2e-3), (column, jacobian[:, column], difference)
