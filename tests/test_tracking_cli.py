"""``soccer kicks`` takes the ball and air options of ``soccer fit`` and ``soccer simulate`` (the physics of the
flights between contacts), and refuses the options that set a kick, a ground or a simulation."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from soccer_casadi.cli.main import main

#: Made with the project's default ball and air (C_d = 0.25, quadratic drag): tests/data/README.md.
CSV_TRACK = Path(__file__).parent / "data" / "synthetic_track_25hz.csv"


def _kicks(tmp_path, capsys, *options) -> list[dict]:
    status = main(["kicks", str(CSV_TRACK), "--out", str(tmp_path / "out"), "--no-plot", "--json", *options])
    summary = json.loads(capsys.readouterr().out)
    assert status == (0 if summary["flagged"] == 0 else 1)
    return [row for row in summary["kicks"] if row["event"] == "kick"]


def test_the_drag_coefficient_option_reaches_every_fit(tmp_path, capsys):
    default = _kicks(tmp_path, capsys)
    draggy = _kicks(tmp_path, capsys, "--cd", "0.35")
    assert len(default) == len(draggy) == 2
    for plain, scaled in zip(default, draggy):
        # The track's own drag is C_d = 0.25: the fitted scale times the nominal C_d stays 0.25.
        assert plain["drag_scale"] * 0.25 == pytest.approx(scaled["drag_scale"] * 0.35, rel=1e-3)
        assert plain["v0"] == pytest.approx(scaled["v0"], abs=1e-3)


def test_a_heavier_ball_and_another_drag_law_are_taken(tmp_path, capsys):
    default = _kicks(tmp_path, capsys)
    other = _kicks(tmp_path, capsys, "--drag", "crisis", "--mass", "0.45")
    assert len(other) == 2
    # Another law, another fit: the drag crisis law's C_d(Re) is not 0.25 at these speeds.
    assert all(abs(a["drag_scale"] - b["drag_scale"]) > 0.05 for a, b in zip(default, other))


@pytest.mark.parametrize(
    "options, message",
    [
        (["--v0", "20"], "unrecognized arguments: --v0"),
        (["--friction", "0.5"], "unrecognized arguments: --friction"),
        (["--t-end", "3"], "unrecognized arguments: --t-end"),
        (["--wind-profile", "table:wind.csv"], "a wind time series cannot follow"),
        (["--drag", "sticky"], "--drag must be one of"),
        (["--mass", "-1"], "mass"),
    ],
)
def test_options_that_set_no_flight_are_refused_in_one_line(tmp_path, capsys, options, message):
    try:
        status = main(["kicks", str(CSV_TRACK), "--out", str(tmp_path), *options])
    except SystemExit as stop:  # argparse's own refusals
        status = stop.code
    assert status == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
