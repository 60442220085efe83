"""The kink functions of a phase: where the branches of its right-hand side switch (codegen.kink_functions)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from soccer_casadi.batch.codegen import kink_functions, kink_widths, norm_turns
from soccer_casadi.batch.kernel import model_of
from soccer_casadi.model.components import Phase
from soccer_casadi.model.params import Air, Scenario
from soccer_casadi.model.physics.aero import CRISIS_BLEND_WIDTH, SPEED_EPSILON
from soccer_casadi.model.physics.tables import load_table

STATE = np.array([1.0, 2.0, 0.5, 18.0, 4.0, -2.0, 5.0, 30.0, -12.0])


def _kinks(air: Air, phase: Phase = Phase.FLIGHT) -> np.ndarray:
    model = model_of(Scenario(air=air))
    kinks = kink_functions(model.phases[phase], model.t, model.x, model.p)
    return np.asarray(ca.Function("k", [model.t, model.x, model.p], [kinks])(0.0, STATE, model.layout.values())).ravel()


def _spin_parameter(air: Air) -> float:
    layout = model_of(Scenario(air=air)).layout
    radius = 0.5 * layout.values()[layout.index("diameter")]
    v, w = STATE[3:6], STATE[6:9]
    return radius * np.linalg.norm(np.cross(w, v)) / v.dot(v)


def test_the_lift_table_kinks_at_its_knots():
    air = Air()
    knots = load_table(air.lift_table, ("s", "cl")).column("s")
    kinks = _kinks(air)
    # one kink per segment boundary of the PCHIP C_L(S)/S: S - s_i, S = r |w x v| / |v|^2
    np.testing.assert_allclose(np.sort(_spin_parameter(air) - kinks), np.sort(knots), atol=1e-12)


def test_smooth_physics_has_no_kinks_and_other_phases_none():
    assert _kinks(Air(lift="none")).size == 0
    assert _kinks(Air(lift="power")).size == 0
    assert _kinks(Air(), Phase.KICK).size == 0


def test_the_crisis_blend_and_the_paper_law_kink_where_they_turn():
    # the softplus of the crisis fit turns where the spinning and non-spinning C_d meet
    # (max(a, 0) and abs(a) of its softplus are one kink)
    assert _kinks(Air(drag="crisis", lift="none")).size == 1
    # the per-axis law -K_i v_i |v_i| turns where a velocity component changes sign
    kinks = _kinks(Air(drag="paper", lift="none"))
    assert set(np.round(kinks, 12)) == set(STATE[3:6])


def _at_state(expressions, air: Air) -> np.ndarray:
    model = model_of(Scenario(air=air))
    values = expressions(model.phases[Phase.FLIGHT], model.t, model.x, model.p)
    return np.asarray(ca.Function("e", [model.t, model.x, model.p], [values])(0.0, STATE, model.layout.values())).ravel()


def test_quadratic_drag_turns_where_the_air_relative_speed_is_least():
    # -K |v| v is not smooth where v vanishes: the regularised |v| = sqrt(v.v + eps^2) is the one
    # moving square root without lift, given as (its argument's rate along the flow, its argument)
    air = Air(lift="none")
    rate, argument = _at_state(norm_turns, air)
    model = model_of(Scenario(air=air))
    acceleration = np.asarray(model.phases[Phase.FLIGHT].rhs(0.0, STATE, model.layout.values())).ravel()[3:6]
    v = STATE[3:6]
    assert argument == pytest.approx(v @ v + SPEED_EPSILON**2, rel=1e-15)
    assert rate == pytest.approx(2.0 * v @ acceleration, rel=1e-12)


def test_the_lift_table_adds_the_norm_of_w_cross_v_and_other_phases_have_no_turns():
    # the spin parameter r |w x v| / |v|^2 has a second regularised norm
    assert _at_state(norm_turns, Air()).size == 4
    model = model_of(Scenario(air=Air()))
    assert norm_turns(model.phases[Phase.KICK], model.t, model.x, model.p).numel() == 0


def test_the_crisis_blend_is_as_wide_as_its_softplus_and_table_knots_are_sharp():
    np.testing.assert_allclose(_at_state(kink_widths, Air(drag="crisis", lift="none")), [CRISIS_BLEND_WIDTH], rtol=1e-12)
    assert np.all(_at_state(kink_widths, Air()) == 0.0)
