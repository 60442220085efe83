"""Jacobians through the events: vs the paper model's closed form, vs central differences, and the errors.

Tolerances
----------
* Closed form (paper drag, no ground): the forward-sensitivity pass integrates at
  1e-12, so its derivatives carry errors of that order relative to the
  trajectory's scales; measured 3e-12 relative to each output's largest
  derivative. Checked at 1e-10.
* Central differences: step h = 1e-4 max(|p|, 1). Truncation error ~h^2
  (measured: the differences move by < 1e-6 relative between h = 1e-4 and
  1e-5); noise = simulation error / h, ~1e-10 |y| / h at the simulator's 1e-10
  tolerance, so the re-simulations here run at 1e-12. Through contacts with
  Coulomb friction (a skid that grips inside the contact, a stiff stretch),
  AD and differences agree to ~2e-6 relative (measured). Checked as
  |AD - FD| <= tol max(|y|, 1) / max(|p|, 1), i.e. a scaled, elasticity-like
  difference, with tol = 1e-6 in flight and 3e-5 through the bounces.
"""

from __future__ import annotations

import doctest
import json

import numpy as np
import pytest

from soccer_casadi.model import config
from soccer_casadi.analysis import sensitivity
from soccer_casadi.model import symbolic
from soccer_casadi.cli.main import main
from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.params import Air, Ground, Kick, ParameterError, Scenario, Settings
from soccer_casadi.analysis.sensitivity import InputMap, PhaseSensitivity, SensitivityAnalysis, parse_output
from soccer_casadi.model.symbolic import symbolic_model

PAPER_KICK = Kick(v0=20.0, theta_deg=30.0, beta_deg=30.0)
CLOSED_FORM_PARAMETERS = ("v0", "theta", "beta", "mass", "diameter", "cd", "density", "gravity")
CLOSED_FORM_OUTPUTS = (
    "apex.t", "apex.x", "apex.y", "apex.z", "landing.t", "landing.x", "landing.z", "landing.range",
)


def paper_closed_form(v0, theta_deg, beta_deg, mass, diameter, cd, density, gravity):
    """Apex and landing of the paper's component-wise drag model, in closed form.

    Each axis is independent: m dv_i/dt = -K v_i |v_i| (- m g on y), K = rho C_d pi d^2 / 8
    (Eq. 2.6), k = K/m. Horizontally s = ln(1 + k u0 t)/k. Vertically, up the tan law
    gives the apex at t_a = atan(v_y0 / V) / w with V = sqrt(g/k), w = sqrt(g k), height
    y_a = ln(1 + v_y0^2/V^2) / (2k); down the tanh law falls ln(cosh(w tau))/k, so the
    landing is at t_a + acosh(exp(k y_a)) / w. Written with numpy so it takes complex
    arguments (complex-step derivatives).
    """
    theta, beta = theta_deg * np.pi / 180, beta_deg * np.pi / 180
    k = density * cd * np.pi * diameter**2 / 8 / mass
    u0, w0, vy0 = v0 * np.cos(theta) * np.cos(beta), v0 * np.cos(theta) * np.sin(beta), v0 * np.sin(theta)
    V, w = np.sqrt(gravity / k), np.sqrt(gravity * k)
    t_apex = np.arctan(vy0 / V) / w
    y_apex = np.log1p(vy0**2 / V**2) / (2 * k)
    t_land = t_apex + np.arccosh(np.exp(k * y_apex)) / w

    def run(speed, t):
        return np.log1p(k * speed * t) / k

    x_land, z_land = run(u0, t_land), -run(w0, t_land)
    return np.array([
        t_apex, run(u0, t_apex), y_apex, -run(w0, t_apex),
        t_land, x_land, z_land, np.sqrt(x_land**2 + z_land**2),
    ])


def complex_step_jacobian(function, point, step=1e-30):
    """d function / d point by complex steps (exact to round-off)."""
    point = np.asarray(point, dtype=float)
    columns = []
    for j in range(len(point)):
        z = point.astype(complex)
        z[j] += 1j * step
        columns.append(function(*z).imag / step)
    return np.column_stack(columns)


def assert_scaled_close(result, reference, tol):
    """|AD - reference| <= tol * max(|y|, 1) / max(|p|, 1), entry by entry."""
    bound = tol * np.maximum(np.abs(result.values), 1.0)[:, None] / np.maximum(np.abs(result.parameter_values), 1.0)
    excess = np.abs(result.jacobian - reference) - bound
    worst = np.unravel_index(np.argmax(excess), excess.shape)
    assert np.all(excess <= 0), (
        f"d {result.outputs[worst[0]]} / d {result.parameters[worst[1]]}: AD {result.jacobian[worst]:.10g} "
        f"vs {reference[worst]:.10g}"
    )


def grass(**changes) -> Ground:
    values = config.load_ground_values("grass")
    values.update(changes)
    return Ground(**values)


# -- the closed form -------------------------------------------------------------------
def test_paper_model_jacobian_matches_derivative_of_closed_form():
    scenario = Scenario(air=Air(drag="paper"), kick=PAPER_KICK)
    result = SensitivityAnalysis(scenario, CLOSED_FORM_PARAMETERS, CLOSED_FORM_OUTPUTS).run()
    nominal = [20.0, 30.0, 30.0, 0.43, 0.2286, 0.25, 1.221, 9.80665]
    assert result.parameter_values == pytest.approx(nominal, rel=1e-15)
    assert result.values == pytest.approx(paper_closed_form(*nominal), rel=1e-10, abs=1e-9)
    reference = complex_step_jacobian(paper_closed_form, nominal)
    row_scale = np.max(np.abs(reference), axis=1, keepdims=True)
    assert np.all(np.abs(result.jacobian - reference) <= 1e-10 * row_scale)
    # the event-time sensitivity is in there: landing time per m/s and per degree
    assert result.entry("landing.t", "v0") == pytest.approx(reference[4, 0], rel=1e-9)
    assert result.entry("landing.t", "theta") == pytest.approx(reference[4, 1], rel=1e-9)


def test_given_K_is_one_parameter_moving_all_three_components():
    K = 1.221 * 0.25 * np.pi * 0.2286**2 / 8
    scenario = Scenario(air=Air(drag="paper", K=(K, K, K)), kick=PAPER_KICK)
    result = SensitivityAnalysis(scenario, ["K"], ["landing.x", "landing.t"]).run()

    def by_K(value):
        cd = value * 8 / (1.221 * np.pi * 0.2286**2)
        return paper_closed_form(20.0, 30.0, 30.0, 0.43, 0.2286, cd, 1.221, 9.80665)[[5, 4]]

    reference = complex_step_jacobian(by_K, [K])
    assert result.jacobian[:, 0] == pytest.approx(reference[:, 0], rel=1e-9)


# -- central differences ---------------------------------------------------------------
def test_flight_with_spin_and_wind_matches_central_differences():
    scenario = Scenario(
        air=Air(drag="quadratic"),
        kick=Kick(v0=25.0, theta_deg=20.0, beta_deg=-5.0, spin=(0.0, 30.0, -10.0)),
        settings=Settings(rtol=1e-12, atol=1e-12, dt=0.5),
    )
    analysis = SensitivityAnalysis(
        scenario,
        ["v0", "theta", "beta", "spin_y", "spin_z", "mass", "cd", "wind_x", "wind_z"],
        ["apex.t", "apex.y", "landing.t", "landing.x", "landing.z", "landing.range", "plane_x=15.y", "plane_x=15.t",
         "plane_z=-1.x"],
    )
    result = analysis.run()
    assert abs(result.entry("landing.z", "spin_y")) > 1e-2  # the Magnus force is in play
    assert_scaled_close(result, analysis.central_differences(), tol=1e-6)


def test_bounces_with_friction_match_central_differences():
    scenario = Scenario(
        ground=grass(),
        kick=Kick(v0=20.0, theta_deg=30.0, beta_deg=30.0, spin=(0.0, 20.0, 0.0)),
        settings=Settings(t_end=3.6, dt=0.5, rtol=1e-12, atol=1e-12),
    )
    analysis = SensitivityAnalysis(
        scenario,
        ["v0", "theta", "spin_y", "stiffness", "damping", "friction", "mass"],
        ["liftoff[1].t", "liftoff[1].vy", "liftoff[1].wz", "touchdown[2].t", "touchdown[2].x", "plane_x=25.y"],
    )
    bounces = [s.kind for s in analysis.segments if s.kind in ("apex", "touchdown", "liftoff")]
    assert bounces[:5] == ["apex", "touchdown", "liftoff", "apex", "touchdown"]
    result = analysis.run()
    assert_scaled_close(result, analysis.central_differences(), tol=3e-5)


def test_kick_phase_derivatives_match_central_differences():
    scenario = Scenario(
        air=Air(drag="paper"),
        kick=Kick(v0=20.0, theta_deg=30.0, beta_deg=10.0, duration=0.01, lever_arm=(0.0, 0.0, 0.03)),
        settings=Settings(rtol=1e-12, atol=1e-12, dt=0.5),
    )
    analysis = SensitivityAnalysis(
        scenario,
        ["v0", "theta", "kick_duration", "lever_arm_z", "mass"],
        ["kick_end.t", "kick_end.x", "landing.t", "landing.x", "landing.z"],
    )
    result = analysis.run()
    assert result.entry("kick_end.t", "kick_duration") == pytest.approx(1.0, rel=1e-12)
    # constant force from rest: x(dt) = (v2x / 2) dt at fixed v2, so d x / d dt = v2x / 2
    v2x = 20.0 * np.cos(np.radians(30.0)) * np.cos(np.radians(10.0))
    assert result.entry("kick_end.x", "kick_duration") == pytest.approx(v2x / 2, rel=1e-9)
    assert_scaled_close(result, analysis.central_differences(), tol=1e-6)


@pytest.mark.slow
def test_rest_point_through_rolling_matches_central_differences():
    scenario = Scenario(
        air=Air(drag="paper"), ground=grass(), kick=PAPER_KICK, settings=Settings(t_end=30.0, dt=1.0, rtol=1e-12, atol=1e-12)
    )
    analysis = SensitivityAnalysis(
        scenario, ["v0", "beta", "rolling_resistance", "friction", "spin_decay"], ["rolling[1].t", "rest.t", "rest.x", "rest.z"]
    )
    assert [s.kind for s in analysis.segments][-2:] == ["rolling", "rest"]
    result = analysis.run()
    assert_scaled_close(result, analysis.central_differences(), tol=3e-5)


@pytest.mark.slow
def test_jacobian_to_rest_does_not_depend_on_the_nominal_simulations_tolerance():
    """The pass integrates at its own tolerance; the nominal simulation only fixes the path and its durations.

    Simulated at 1e-10 and at 1e-12, the event times of the kick drift apart along the path (3e-8 s by the
    rest); the two Jacobians agree to 7e-10 scaled and the values to 4e-12 relative (measured). Carrying the
    state's derivatives over each Newton step without the motion of the event (f' delta dT) moved them by 3e-6.
    """
    results = []
    for tolerance in (1e-10, 1e-12):
        settings = Settings(t_end=30.0, dt=1.0, rtol=tolerance, atol=tolerance)
        results.append(SensitivityAnalysis(Scenario(air=Air(drag="paper"), ground=grass(), kick=PAPER_KICK, settings=settings)).run())
    coarse, fine = results
    assert coarse.outputs == fine.outputs and coarse.outputs[-1] == "rest.range"
    assert coarse.values == pytest.approx(fine.values, rel=1e-10, abs=1e-10)
    assert_scaled_close(coarse, fine.jacobian, tol=1e-8)


def test_phase_sensitivity_integrators_are_built_once_per_structure():
    model = HybridModel(Scenario(ground=grass()))
    flight = PhaseSensitivity.of(model, model.phases[Phase.FLIGHT], 1e-12, 3)
    again = HybridModel(Scenario(ground=grass()))
    assert PhaseSensitivity.of(again, again.phases[Phase.FLIGHT], 1e-12, 3) is flight
    assert PhaseSensitivity.of(model, model.phases[Phase.FLIGHT], 1e-12, 4) is not flight
    assert PhaseSensitivity.of(model, model.phases[Phase.CONTACT], 1e-12, 3) is not flight
    faster = HybridModel(Scenario(ground=grass(), kick=Kick(v0=30.0)))  # other values, same equations
    assert PhaseSensitivity.of(faster, faster.phases[Phase.FLIGHT], 1e-12, 3) is flight
    paper = HybridModel(Scenario(ground=grass(), air=Air(drag="paper")))  # other equations
    assert PhaseSensitivity.of(paper, paper.phases[Phase.FLIGHT], 1e-12, 3) is not flight


# -- the symbolic model and the input map -------------------------------------------------
def test_symbolic_phase_jacobians_match_differences_of_the_rhs():
    model = HybridModel(Scenario(ground=grass(), kick=Kick(spin=(1.0, 20.0, -3.0))))
    functions = symbolic_model(model)
    assert set(functions) == set(Phase)
    p = model.layout.values()
    x = np.array([1.0, -0.004, 0.5, 12.0, -3.0, -2.0, 1.0, 20.0, -3.0])
    contact = functions[Phase.CONTACT]
    A = np.asarray(contact.jac_x(0.0, x, p))
    B = np.asarray(contact.jac_p(0.0, x, p))
    h = 1e-6
    for j in range(9):
        e = np.zeros(9)
        e[j] = h
        column = (np.asarray(contact.rhs(0.0, x + e, p)) - np.asarray(contact.rhs(0.0, x - e, p))).ravel() / (2 * h)
        np.testing.assert_allclose(A[:, j], column, rtol=1e-6, atol=1e-6 * np.max(np.abs(A)))
    k = model.layout.index("stiffness")
    assert B[4, k] == pytest.approx(-x[1] / p[model.layout.index("mass")], rel=1e-12)  # d(vy')/dk = -y/m
    touchdown = next(g for g in functions[Phase.FLIGHT].guards if g.name == "touchdown")
    assert np.asarray(touchdown.reset_jac_x(0.0, x, p)).shape == (9, 9)


def test_input_map_reproduces_the_models_own_initial_state_and_parameters():
    for kick in (
        Kick(spin=(1.0, 2.0, 3.0), lever_arm=(0.01, 0.02, -0.03)),
        Kick(duration=0.01, spin=(1.0, 2.0, 3.0), lever_arm=(0.01, 0.02, -0.03)),
    ):
        model = HybridModel(Scenario(ground=grass(), kick=kick))
        inputs = InputMap(model, ["v0", "theta", "spin_x", "lever_arm_x", "mass"])
        x0, p = inputs.model_inputs(inputs.nominal)
        np.testing.assert_allclose(x0, model.initial_state(), rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(p, model.layout.values(), rtol=1e-14, atol=1e-14)


def test_default_parameters_are_named_as_the_cli_takes_them():
    model = HybridModel(Scenario(ground=grass()))
    names = InputMap(model).names
    assert names[:3] == ("v0", "theta", "beta")
    for name in ("mass", "diameter", "cd", "density", "wind_x", "stiffness", "damping", "rolling_resistance", "friction"):
        assert name in names
    assert "kick_force_x" not in names and "settle_speed" not in names


# -- bad requests -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "parameters, outputs, message",
    [
        (["v0", "speed"], ["landing.x"], "unknown parameter 'speed'"),
        (["v0", "v0"], ["landing.x"], "parameter given twice"),
        (["kick_force_x"], ["landing.x"], "unknown parameter 'kick_force_x'"),
        (["v0"], ["landing.height"], "unknown output 'landing.height'"),
        (["v0"], ["bounce.x"], "has no bounce number 1; its events are: apex, touchdown"),
        (["v0"], ["touchdown[0].x"], "unknown output"),
        (["v0"], ["rest.x"], "has no rest number 1"),
        (["v0"], ["plane_x=80.t"], "never crosses x = 80 m"),
        (["v0"], ["plane_x=abc.t"], "unknown output"),
    ],
)
def test_bad_requests_say_what_to_change(parameters, outputs, message):
    with pytest.raises(ParameterError, match=message.replace("[", r"\[").replace("]", r"\]")):
        SensitivityAnalysis(Scenario(air=Air(drag="paper"), kick=PAPER_KICK), parameters, outputs)


def test_K_and_its_components_together_are_refused():
    scenario = Scenario(air=Air(drag="paper", K=(0.006, 0.006, 0.006)), kick=PAPER_KICK)
    with pytest.raises(ParameterError, match="either K or the components"):
        SensitivityAnalysis(scenario, ["K", "K_x"], ["landing.x"])


def test_output_names_parse_to_events_planes_and_fields():
    assert parse_output("landing.range").kind == "touchdown"
    assert parse_output("rest.distance").field == "range"
    plane = parse_output("plane_x=11.5.t")
    assert (plane.kind, plane.axis, plane.level, plane.field) == ("plane", "x", 11.5, "t")
    assert parse_output("liftoff[3].vy").occurrence == 3
    assert (parse_output("kick_end.t").kind, parse_output("kick_end.t").occurrence) == ("kick_end", 1)


# -- the command ----------------------------------------------------------------------------
def test_cli_json_has_outputs_parameters_and_jacobian_rows(capsys, tmp_path):
    argv = ["sensitivity", "--v0", "20", "--theta", "30", "--beta", "30", "--drag", "paper", "--ground", "none", "--json"]
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["outputs"] == [
        "apex.t", "apex.x", "apex.y", "apex.z", "landing.t", "landing.x", "landing.y", "landing.z", "landing.range",
    ]
    assert report["parameters"][:3] == ["v0", "theta", "beta"] and "mass" in report["parameters"]
    jacobian = np.array(report["jacobian"])
    assert jacobian.shape == (len(report["outputs"]), len(report["parameters"]))
    nominal = [20.0, 30.0, 30.0, 0.43, 0.2286, 0.25, 1.221, 9.80665]
    reference = complex_step_jacobian(paper_closed_form, nominal)
    rows = [report["outputs"].index(o) for o in CLOSED_FORM_OUTPUTS]
    cols = [report["parameters"].index(p) for p in CLOSED_FORM_PARAMETERS]
    np.testing.assert_allclose(jacobian[np.ix_(rows, cols)], reference, rtol=1e-8, atol=1e-12)
    assert report["parameter_units"][:3] == ["m/s", "deg", "deg"]
    assert "plot" not in report and not list(tmp_path.iterdir())


def test_cli_table_and_elasticity_figure(capsys, tmp_path):
    figure = tmp_path / "elasticities.png"
    argv = ["sensitivity", "--drag", "paper", "--ground", "none", "--parameters", "v0,theta,cd", "--plot", str(figure)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "per deg theta" in out and "landing.range" in out
    assert figure.stat().st_size > 10_000


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--parameters", "v0,speed"], "unknown parameter 'speed'"),
        (["--outputs", "landing.height"], "unknown output 'landing.height'"),
        (["--sigma", "v0=-0.5"], "standard deviation must be a finite number >= 0"),
        (["--parameters", "v0,,theta"], "without empty entries"),
        (["--dispersion-plot", "d.png"], "needs --sigma"),
    ],
)
def test_cli_bad_requests_exit_2_with_one_line(capsys, extra, message):
    assert main(["sensitivity", "--drag", "paper", "--ground", "none", "--json", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and err[0].startswith("soccer sensitivity: error:")


def test_docstring_examples_run():
    for module in (symbolic, sensitivity):
        failed, attempted = doctest.testmod(module)
        assert attempted > 0 and failed == 0, module.__name__
