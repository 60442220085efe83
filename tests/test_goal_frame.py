"""The goal frame (issue 9, item 5): posts, crossbar, goal line and net as one component, in every engine.

Shots from the penalty mark (11 m) at the goal of ``models/goals/laws_of_the_game.toml``:
at a post's centre (it rebounds), low at the middle (a goal, caught by the net),
over the bar (neither), at the bar (``crossbar``). Each runs in ``simulate`` and in
the batch kernel (same event counts; landing, rest and final positions within the
tolerances below), one in both FMUs' co-simulation; a sensitivity through a post impact is checked
against central differences, and no impact adds energy.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from collections import Counter
from dataclasses import replace

import fmpy
import numpy as np
import pytest

from soccer_casadi.analysis.sensitivity import SensitivityAnalysis
from soccer_casadi.batch.kernel import BatchKernel, simulate_batch
from soccer_casadi.cli.main import main
from soccer_casadi.fmu.export import build_fmu
from soccer_casadi.model import config
from soccer_casadi.errors import ParameterError
from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.params import Ball, Ground, Kick, Scenario, Settings
from soccer_casadi.model.physics.goal import GOAL_PHASES, Goal
from soccer_casadi.model.pitch import FRAME_WIDTH, GOAL_HEIGHT, GOAL_WIDTH, PENALTY_MARK
from soccer_casadi.optimal.problem import plane_crossing
from soccer_casadi.simulation.simulator import Simulator, simulate

GOAL = config.load_goal(x=PENALTY_MARK, z=0.0)
GRASS = config.load_ground("grass")
RADIUS = Ball().diameter / 2
#: Height of the ball's centre when it meets the crossbar's axis head-on (m): the ground is at y = -r.
BAR_AXIS_Y = -RADIUS + GOAL_HEIGHT + FRAME_WIDTH / 2
#: Across-pitch position of a post's axis (m).
POST_AXIS_Z = GOAL_WIDTH / 2 + FRAME_WIDTH / 2
FRAME_EVENTS = ("post", "crossbar", "goal", "net")
#: The batch kernel (its default steps) against simulate() at 1e-10: positions of the landing,
#: the rest and the end of the run (m; measured <= 2e-6 m) and the landing time (s; measured 1.4e-8 s).
BATCH_POSITION_TOLERANCE = 1e-5
BATCH_TIME_TOLERANCE = 1e-6
T_END = 8.0


def scenario(v0: float, theta_deg: float, beta_deg: float, goal: Goal | None = GOAL, ground: Ground = GRASS,
             spin=(0.0, 0.0, 0.0), t_end: float = T_END) -> Scenario:
    return Scenario(ball=Ball(), ground=ground, kick=Kick(v0=v0, theta_deg=theta_deg, beta_deg=beta_deg, spin=spin),
                    goal=goal, settings=Settings(t_end=t_end))


def at_the_line(v0: float, theta_deg: float, beta_deg: float, spin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Where a kick without the goal crosses the goal line's plane (m)."""
    simulator = Simulator(HybridModel(scenario(v0, theta_deg, beta_deg, goal=None, ground=Ground(), spin=spin)))
    return plane_crossing(simulator.run(t_end=3.0), (1.0, 0.0, 0.0), GOAL.x)[1]


def elevation_to_reach(height: float, v0: float, beta_deg: float, spin=(0.0, 0.0, 0.0)) -> float:
    """The elevation (degrees) at which a kick without the goal crosses the goal line's plane at ``height`` (m)."""
    low, high = 0.0, 30.0
    for _ in range(30):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if at_the_line(v0, middle, beta_deg, spin)[1] < height else (low, middle)
    return 0.5 * (low + high)


POST_BETA = math.degrees(math.atan2(POST_AXIS_Z, GOAL.x))  # beta > 0 aims towards -z
SHOTS = {
    "post": (30.0, None, POST_BETA, 1.2),  # at the post's centre, 1.2 m above the ground, still rising
    "post_falling": (25.0, None, POST_BETA, 1.0),  # the same, 1 m up, after the apex
    "goal": (20.0, 0.5, 0.0, None),  # low, at the middle
    "over": (25.0, 20.0, 0.0, None),
    "crossbar": (25.0, None, 0.0, BAR_AXIS_Y),  # at the bar's centre
}


def shot(name: str) -> Scenario:
    v0, theta, beta, height = SHOTS[name]
    if theta is None:
        theta = elevation_to_reach(height, v0, beta)
    return scenario(v0, theta, beta)


@pytest.fixture(scope="module")
def shots() -> dict[str, Scenario]:
    return {name: shot(name) for name in SHOTS}


@pytest.fixture(scope="module")
def trajectories(shots):
    return {name: simulate(sc) for name, sc in shots.items()}


def counts(trajectory) -> Counter:
    return Counter(e.kind for e in trajectory.events)


def test_the_goal_file_and_the_scenario_section():
    assert (GOAL.restitution, GOAL.friction, GOAL.net_depth, GOAL.net_restitution) == (0.77, 0.4, 2.0, 0.02)
    assert "FIFA" in GOAL.source and "assumed" in GOAL.source
    sections = config.scenario_sections({"goal": {"x": 20.0, "z": -1.5}}, "test")
    built = config.scenario_from_sections(sections, "test")
    assert built.goal == config.load_goal(x=20.0, z=-1.5)
    with pytest.raises(ParameterError, match=r"goal.restitution must lie in \[0, 1\], got 1.2"):
        config.load_goal(restitution=1.2)


def test_the_goal_adds_parameters_and_guards_to_flight_contact_and_roll():
    model = HybridModel(scenario(20.0, 5.0, 0.0))
    plain = HybridModel(scenario(20.0, 5.0, 0.0, goal=None))
    assert {"goal_x", "goal_z", "goal_restitution", "goal_friction", "net_depth", "net_restitution"} <= set(
        model.layout.names)
    for phase in model.phases:
        names = [g.name for g in model.phases[phase].guards]
        before = [g.name for g in plain.phases[phase].guards]
        expected = list(FRAME_EVENTS) if phase in GOAL_PHASES else []
        assert names == before + expected
    passive = {g.name: g.switching for g in model.phases[Phase.FLIGHT].guards}
    assert passive["goal"] is False and passive["post"] and passive["crossbar"] and passive["net"]


@pytest.mark.parametrize("name, rising", [("post", True), ("post_falling", False)])
def test_a_shot_at_the_post_centre_rebounds(trajectories, name, rising):
    trajectory = trajectories[name]
    kinds = counts(trajectory)
    assert kinds["post"] == 1 and kinds["goal"] == kinds["crossbar"] == kinds["net"] == 0
    hit = trajectory.events_of("post")[0]
    assert hit.phase_before == hit.phase_after == Phase.FLIGHT and hit.velocity[0] > 0
    assert (hit.velocity[1] > 0) == rising
    # an impact that keeps the phase fires no second apex: one apex before each touchdown that follows a lift-off
    assert kinds["apex"] == 1 + kinds["liftoff"] - (trajectory.events[-1].kind == "liftoff")
    after = np.flatnonzero(trajectory.t > hit.t)[0]
    assert trajectory.state[after, 3] < 0  # the ball comes back
    assert trajectory.state[-1, 0] < GOAL.x - 3.0


def test_a_low_shot_at_the_middle_is_a_goal_caught_by_the_net(trajectories):
    trajectory = trajectories["goal"]
    kinds = counts(trajectory)
    assert kinds["goal"] == 1 and kinds["net"] == 1 and kinds["post"] == kinds["crossbar"] == 0
    goal = trajectory.events_of("goal")[0]
    assert goal.position[0] - RADIUS == pytest.approx(GOAL.x + FRAME_WIDTH / 2, abs=1e-6)  # the whole ball over the line
    net = trajectory.events_of("net")[0]
    assert net.position[0] + RADIUS == pytest.approx(GOAL.x + GOAL.net_depth, abs=1e-6)
    rest = trajectory.events_of("rest")[0]
    assert GOAL.x < rest.position[0] < GOAL.x + GOAL.net_depth  # stopped inside the goal


@pytest.mark.parametrize("theta_deg", [2.0, 10.0, 19.0])
def test_a_shot_into_the_net_stays_in_the_goal(theta_deg):
    """Low, middle and high (just under the bar) shots at 20 m/s on grass: caught by the net, at rest behind the line."""
    trajectory = simulate(scenario(20.0, theta_deg, 0.0, t_end=30.0))
    kinds = counts(trajectory)
    assert kinds["goal"] == 1 and kinds["net"] == 1
    assert GOAL.x + FRAME_WIDTH / 2 < trajectory.events_of("rest")[0].position[0] < GOAL.x + GOAL.net_depth


def test_a_shot_over_the_bar_is_neither(trajectories):
    kinds = counts(trajectories["over"])
    assert all(kinds[k] == 0 for k in FRAME_EVENTS)
    crossing = plane_crossing(trajectories["over"], (1.0, 0.0, 0.0), GOAL.x)
    assert crossing[1][1] > BAR_AXIS_Y + FRAME_WIDTH / 2 + RADIUS  # it did pass above the bar


def test_a_shot_at_the_bar_hits_the_crossbar(trajectories):
    trajectory = trajectories["crossbar"]
    kinds = counts(trajectory)
    assert kinds["crossbar"] == 1 and kinds["post"] == 0
    hit = trajectory.events_of("crossbar")[0]
    assert abs(hit.position[1] - BAR_AXIS_Y) < FRAME_WIDTH / 2 + RADIUS
    after = np.flatnonzero(trajectory.t > hit.t)[0]
    assert trajectory.state[after, 3] < 0


def test_a_ball_rolling_into_a_post_rebounds_and_skids():
    rolling = scenario(0.0, 0.0, 0.0)
    model = HybridModel(rolling)
    speed = 6.0
    start = np.array([GOAL.x - 3.0, 0.0, -POST_AXIS_Z, speed, 0.0, 0.0, 0.0, 0.0, -speed / RADIUS])
    trajectory = Simulator(model).run(x0=start, t_end=T_END)
    hit = trajectory.events_of("post")[0]
    assert trajectory.events[0].kind == "post" and hit.phase_before == Phase.ROLL and hit.phase_after == Phase.CONTACT
    assert trajectory.state[-1, 0] < hit.position[0] and counts(trajectory)["goal"] == 0


def test_no_impact_adds_energy():
    """Random approaches to the post, the bar and the net: kinetic energy (with spin) never rises."""
    model = HybridModel(scenario(20.0, 5.0, 0.0))
    guards = {g.name: g for g in model.phases[Phase.FLIGHT].guards}
    layout = model.layout
    rng = np.random.default_rng(9)
    ball = Ball()
    inertia = ball.inertia_factor * ball.mass * RADIUS**2
    contact = RADIUS + FRAME_WIDTH / 2
    targets = {
        "post": lambda u: np.array([GOAL.x - contact * u[0], 1.0, -POST_AXIS_Z - contact * u[1]]),
        "crossbar": lambda u: np.array([GOAL.x - contact * u[0], BAR_AXIS_Y - contact * u[1], 0.5]),
        "net": lambda u: np.array([GOAL.x + GOAL.net_depth - RADIUS, 1.0, 0.5]),
    }
    rises = []
    for name, where in targets.items():
        for _ in range(200):
            angle = rng.uniform(-0.5 * math.pi, 0.5 * math.pi)
            position = where((math.cos(angle), math.sin(angle)))
            velocity = rng.normal(0.0, 15.0, 3)
            velocity[0] = abs(velocity[0])  # towards the frame (+x)
            spin = rng.normal(0.0, 60.0, 3)
            p = layout.values(goal_restitution=rng.uniform(0.0, 1.0), goal_friction=rng.uniform(0.0, 1.5),
                              net_restitution=rng.uniform(0.0, 1.0))
            x = np.concatenate([position, velocity, spin])
            after = np.asarray(guards[name].reset(0.0, x, p)[0]).reshape(-1)
            energy = [0.5 * ball.mass * s[3:6] @ s[3:6] + 0.5 * inertia * s[6:9] @ s[6:9] for s in (x, after)]
            rises.append(energy[1] - energy[0])
    assert max(rises) <= 1e-9 * ball.mass * 15.0**2
    assert min(rises) < -1.0  # the impacts do take energy


# -- the command line ----------------------------------------------------------------
def test_cli_goal_option_and_config_section_put_the_goal_there(capsys, tmp_path, trajectories):
    v0, theta, beta, _ = SHOTS["goal"]
    argv = ["simulate", "--v0", str(v0), "--theta", str(theta), "--beta", str(beta), "--t-end", str(T_END)]
    assert main([*argv, "--goal", f"{GOAL.x:g},{GOAL.z:g}", "--json"]) == 0
    events = json.loads(capsys.readouterr().out)["events"]
    assert [e["kind"] for e in events] == [e.kind for e in trajectories["goal"].events]
    net = next(e for e in events if e["kind"] == "net")
    assert GOAL.x + GOAL.net_depth - FRAME_WIDTH < net["position"][0] < GOAL.x + GOAL.net_depth  # one radius short
    # the same goal from a scenario file, and --goal moving it 20 m across: the shot then passes it by
    path = tmp_path / "penalty.toml"
    path.write_text(f"[goal]\nx = {GOAL.x}\nz = {GOAL.z}\n")
    assert main([*argv, "--config", str(path), "--json"]) == 0
    assert [e["kind"] for e in json.loads(capsys.readouterr().out)["events"]] == [e["kind"] for e in events]
    assert main([*argv, "--config", str(path), "--goal", f"{GOAL.x:g},20", "--json"]) == 0
    assert not {"goal", "net"} & {e["kind"] for e in json.loads(capsys.readouterr().out)["events"]}
    assert main([*argv, "--goal", "11"]) == 2
    assert "--goal takes 2 comma-separated numbers" in capsys.readouterr().err


# -- the batch kernel ---------------------------------------------------------------
def assert_batch_matches(result, names: list[str], trajectories) -> None:
    """Every kick of ``result`` has simulate()'s event counts, landing, rest and final position."""
    assert np.all(result.status == 0)
    for i, name in enumerate(names):
        expected = counts(trajectories[name])
        for kind in result.event_kinds:
            assert result.count(kind)[i] == expected[kind], (name, kind)
        landing = trajectories[name].events_of("touchdown")[0]
        assert abs(result.landing_t[i] - landing.t) < BATCH_TIME_TOLERANCE, name
        assert np.max(np.abs(result.landing_position[i] - landing.position)) < BATCH_POSITION_TOLERANCE, name
        assert np.max(np.abs(result.final_state[i, :3] - trajectories[name].state[-1, :3])) < BATCH_POSITION_TOLERANCE
        rest = trajectories[name].events_of("rest")
        if rest:
            assert np.max(np.abs(result.rest_position[i] - rest[0].position)) < BATCH_POSITION_TOLERANCE, name
        else:
            assert math.isnan(result.rest_t[i])


def test_simulate_batch_takes_the_goal_and_fires_the_same_events_at_its_default_steps(shots, trajectories):
    """``simulate_batch(..., goal=)``: the five shots at the kernel's default steps, events as simulate().

    The frame's guards have kinks, so the kernel locates them on its Runge-Kutta step, not on the quintic
    of the step's jets (on the quintic the post shot landed 0.23 m off at the default 0.05 s FLIGHT step).
    """
    names = list(SHOTS)
    kicks = [shots[name].kick for name in names]
    result = simulate_batch([k.v0 for k in kicks], [k.theta_deg for k in kicks], [k.beta_deg for k in kicks],
                            ground=GRASS, goal=GOAL, t_end=T_END)
    assert_batch_matches(result, names, trajectories)
    assert sum(result.count("post")) == 2 and sum(result.count("crossbar")) == sum(result.count("goal")) == 1


def test_the_batch_kernel_scores_a_dipping_goal_at_its_default_steps():
    """A goal in FLIGHT after the apex (the ball dips under the bar), at the kernel's default FLIGHT step.

    The frame's guards are located on the Runge-Kutta step (they have kinks) and limit its reach like any
    falling guard, so the default step (0.05 s with the C_L(S) table) scores it.
    """
    dipping = scenario(22.0, 16.0, 0.0, goal=replace(GOAL, x=20.0), t_end=4.0)
    expected = counts(simulate(dipping))
    assert expected["goal"] == expected["net"] == 1 and expected["apex"] > 1
    kernel = BatchKernel(dipping)
    x0, p, phase0 = kernel.model.launch.many(np.array([[22.0, 16.0, 0.0, 0.0, 0.0, 0.0]]), np.zeros((1, 3)),
                                             kernel.parameter_matrix(1))
    result = kernel.run(x0, p, phase0, t_end=4.0)
    assert result.status[0] == 0
    assert {kind: int(result.count(kind)[0]) for kind in result.event_kinds} == {
        kind: expected[kind] for kind in result.event_kinds}


# -- the FMUs ------------------------------------------------------------------------
@pytest.mark.parametrize("version", [2, 3])
def test_fmu_co_simulation_fires_the_same_events(shots, trajectories, version, tmp_path):
    """The post shot through fmpy: the same number of events at the same times, and the ball comes back."""
    sc = shots["post"]
    path = build_fmu(sc, version, tmp_path / f"goal{version}.fmu")
    result = fmpy.simulate_fmu(
        str(path), fmi_type="CoSimulation", stop_time=T_END, output_interval=1e-3,
        output=["x", "vx", "event_count", "last_event_time"],
    )
    reference = trajectories["post"].events
    assert int(result["event_count"][-1]) == len(reference)
    changed = np.flatnonzero(np.diff(result["event_count"]) > 0) + 1
    fmu_times = np.unique(result["last_event_time"][changed])
    hit = trajectories["post"].events_of("post")[0].t
    assert np.min(np.abs(fmu_times - hit)) < 1e-6
    times = np.array([e.t for e in reference])
    assert all(np.min(np.abs(times - t)) < 1e-6 for t in fmu_times)
    assert result["vx"][result["time"] > hit + 0.01][0] < 0
    # the goal's parameters are the FMU's, with the ranges the Goal declares: e = 1 is taken, e = 1.5 refused
    # (in a process of its own, as tests/test_fmu_calls.py makes wrong calls: one full-suite run crashed in
    # fmpy's error path here, which no isolated run reproduced)
    fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=0.1, start_values={"goal_restitution": 1.0})
    refuse = ("import sys, fmpy; fmpy.simulate_fmu(sys.argv[1], fmi_type='CoSimulation', stop_time=0.1, "
              "start_values={'goal_restitution': 1.5})")
    done = subprocess.run([sys.executable, "-c", refuse, str(path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 1 and re.search("Set(Real|Float64) failed", done.stderr), done.stderr[-800:]


# -- sensitivities -------------------------------------------------------------------
def test_sensitivity_through_a_post_impact_matches_central_differences():
    """An oblique hit in flight, with spin, where the friction slides: AD through the reset vs central differences.

    The goal is moved across so that the left post's axis lies 0.1 m beside the ball's path (a hit 36 degrees
    off the normal), on a frame of friction 0.1, so that the contact point slides through the impact and the
    friction coefficient enters the derivatives. Central differences of re-simulations with 1e-5 relative
    steps agree with AD to 4e-6 (scaled as in tests/test_sensitivity.py) here: the landing, 2 s after the
    impact, amplifies the 1e-12 s event location of the re-simulations; the test allows 1e-5.
    """
    height, beta, spin = 1.2, 0.0, (0.0, 3.0, 10.0)
    theta = elevation_to_reach(height, 24.0, beta, spin)
    goal = replace(GOAL, friction=0.1, z=at_the_line(24.0, theta, beta, spin)[2] + POST_AXIS_Z - 0.1)
    nominal = Scenario(ball=Ball(), ground=Ground(), goal=goal,
                       kick=Kick(v0=24.0, theta_deg=theta, beta_deg=beta, spin=spin),
                       settings=Settings(rtol=1e-12, atol=1e-12, dt=0.5, t_end=4.0))
    parameters = ["v0", "theta", "beta", "spin_y", "goal_x", "goal_z", "goal_restitution", "goal_friction", "mass"]
    outputs = ["post.t", "post.x", "post.z", "landing.t", "landing.x", "landing.z"]
    analysis = SensitivityAnalysis(nominal, parameters, outputs)
    assert [e.kind for e in analysis.trajectory.events if e.kind != "apex"] == ["post", "touchdown"]
    result = analysis.run()
    assert abs(result.entry("landing.x", "goal_restitution")) > 1.0  # the impact is in the derivative
    assert abs(result.entry("landing.z", "goal_friction")) > 1.0  # and its sliding friction
    reference = analysis.central_differences(relative_step=1e-5)
    bound = 1e-5 * np.maximum(np.abs(result.values), 1.0)[:, None] / np.maximum(np.abs(result.parameter_values), 1.0)
    assert np.all(np.abs(result.jacobian - reference) <= bound)
