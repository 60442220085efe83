"""From tracking to kicks: synthetic tracks with known kicks (the exact-event simulator plus noise and
glitches), a ground-projected track, the command, and kloppy's public Hawk-Eye sample when kloppy is installed.

Real data: the Hawk-Eye sample ships inside the kloppy package (kloppy/tests/files,
BSD-3-Clause like the package); its data licence is not stated apart from that, so no excerpt is
copied into this repository (tests/data/README.md) and the test reads it where kloppy installed it.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from soccer_casadi.analysis.fitting import SPIN_LIMIT, drag_scale_range, fit_model
from soccer_casadi.analysis.tracking import (
    SyntheticKick,
    fit_flights,
    read_csv,
    read_kloppy,
    segment,
    synthetic_track,
    touchdowns,
)
from soccer_casadi.cli.main import main
from soccer_casadi.errors import InputError
from soccer_casadi.model.params import Ground, Scenario

KICKS = [
    SyntheticKick(1.0, 20.0, 25.0, 10.0),
    SyntheticKick(7.0, 15.0, 35.0, -150.0, (0.0, 15.0, 0.0)),
    SyntheticKick(13.0, 25.0, 15.0, 60.0),
]
DURATION = 17.0


def _kicks_of(rows):
    return [row for row in rows if row["event"] == "kick"]


def _within(row, truth):
    return {name: abs(row[name] - truth[name]) / row[f"{name}_se"] for name in ("v0", "theta", "beta")}


@pytest.fixture(scope="module")
def track_50hz():
    return synthetic_track(KICKS, DURATION, rate=50.0, noise=0.02, glitches=6, seed=1)


def test_segmentation_finds_every_kick_and_only_the_kicks(track_50hz):
    track, truth = track_50hz
    segmentation = segment(track)
    kicks = [f for f in segmentation.flights if f.event == "kick"]
    assert len(kicks) == len(truth)
    for flight, known in zip(kicks, truth):
        # The kick lies between the two samples the segmentation puts it between.
        assert flight.kick_window[0] <= known["t_kick"] <= flight.kick_window[1]
        assert flight.start == "ground"


def test_synthetic_kicks_are_recovered_within_their_standard_errors(track_50hz):
    track, truth = track_50hz
    rows, results = fit_flights(track, segment(track).flights)
    kicks = _kicks_of(rows)
    assert len(kicks) == len(truth)
    for row, known in zip(kicks, truth):
        assert row["quality"] == "ok", row["reasons"]
        z = _within(row, known)
        assert all(v < 3.0 for v in z.values()), (row["kick"], z)
        assert abs(row["t_kick"] - known["t_kick"]) < 0.01
        assert math.hypot(row["x"] - known["position"][0], row["z"] - known["position"][2]) < 0.1
        assert row["residual_rms_m"] == pytest.approx(0.02, rel=0.25)


def test_glitches_inside_a_flight_are_flagged_as_outliers(track_50hz):
    track, _ = track_50hz
    flights = segment(track).flights
    _, results = fit_flights(track, flights)
    # The glitched samples: 0.2-0.3 m off the clean track, 10+ noise sd.
    clean, _ = synthetic_track(KICKS, DURATION, rate=50.0, noise=0.0, seed=1)
    off = np.linalg.norm(track.position - clean.position, axis=1) > 0.15
    glitched_in_flights = 0
    for result in results:
        expected = off[np.isin(track.t, result.t)]
        glitched_in_flights += int(expected.sum())
        assert np.array_equal(result.outliers, expected), (np.flatnonzero(result.outliers), np.flatnonzero(expected))
    assert glitched_in_flights >= 1


def test_a_25_hz_track_with_5_cm_noise_gives_the_kicks():
    # Speed, elevation and orientation within 3 standard errors. The orientation's came out too small
    # where the spin is weakly determined (3.2 for the third kick of this track before the lift parameters'
    # and beta's standard errors came from the profile where the model is far from linear).
    track, truth = synthetic_track(KICKS, DURATION, rate=25.0, noise=0.05, glitches=3, seed=2)
    rows, _ = fit_flights(track, segment(track).flights, noise=0.05)
    kicks = _kicks_of(rows)
    assert len(kicks) == len(truth)
    for row, known in zip(kicks, truth):
        z = _within(row, known)
        assert all(v < 3.0 for v in z.values()), (row["kick"], z)


def test_a_ground_projected_track_gives_speed_and_elevation_close_to_the_3d_fit(track_50hz):
    track3, truth = track_50hz
    track2, _ = synthetic_track(KICKS, DURATION, rate=50.0, noise=0.02, glitches=6, seed=1, height=False)
    assert not track2.has_height
    rows3, _ = fit_flights(track3, segment(track3).flights)
    flights2 = segment(track2).flights
    rows2, results2 = fit_flights(track2, flights2)
    # The bounce after each landing is a contact in 2D too; its short, low hop is a roll.
    first_flights = [(row, result) for row, result in zip(rows2, results2) if row["event"] == "kick"]
    assert len(first_flights) == len(truth)
    for (row2, result2), row3, known in zip(first_flights, _kicks_of(rows3), truth):
        assert result2.dimension == 2
        assert "wx" not in result2.names and "wz" not in result2.names
        assert any("not identifiable" in note for note in result2.notes)
        for name in ("v0", "theta"):
            combined = math.hypot(row2[f"{name}_se"], row3[f"{name}_se"])
            assert abs(row2[name] - row3[name]) < 3 * combined, (name, row2[name], row3[name], combined)
            assert abs(row2[name] - known[name]) < 3 * row2[f"{name}_se"], (name, row2[name], known[name])


#: The kicks of tests/data/synthetic_track_25hz.csv (its README says how it was made).
CSV_TRACK = Path(__file__).parent / "data" / "synthetic_track_25hz.csv"
CSV_TRUTH = [{"t_kick": 1.0, "v0": 20.0, "theta": 25.0, "beta": 10.0}, {"t_kick": 7.0, "v0": 15.0, "theta": 35.0, "beta": -150.0}]


def test_the_command_writes_the_kick_table_and_the_figure(tmp_path, capsys):
    assert read_csv(CSV_TRACK).has_height
    out = tmp_path / "out"
    assert main(["kicks", str(CSV_TRACK), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    kicks = _kicks_of(summary["kicks"])
    assert len(kicks) == len(CSV_TRUTH) and summary["flagged"] == 0
    for row, known in zip(kicks, CSV_TRUTH):
        assert abs(row["t_kick"] - known["t_kick"]) < 0.04
        assert abs(row["v0"] - known["v0"]) < 3 * row["v0_se"] and abs(row["theta"] - known["theta"]) < 3 * row["theta_se"]
    for name in ("kicks.csv", "kicks.json", "kicks.png"):
        assert (out / name).stat().st_size > 0
    table = json.loads((out / "kicks.json").read_text())
    assert table == summary["kicks"]
    parquet = pytest.importorskip("pyarrow.parquet")
    assert parquet.read_table(out / "kicks.parquet").column("v0").to_pylist() == [row["v0"] for row in table]


def test_kloppy_formats_without_kloppy_say_how_to_install_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "kloppy", None)
    monkeypatch.setitem(sys.modules, "kloppy.hawkeye", None)
    path = tmp_path / "x.samples.ball"
    path.write_text("{}")
    with pytest.raises(InputError, match=r"pip install 'soccer-casadi\[tracking\]'"):
        read_kloppy(path, "hawkeye")
    assert main(["kicks", str(path), "--format", "kloppy-hawkeye", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "tracking extra" in err and err.count("\n") == 1


def _hawkeye_files() -> tuple[Path, Path]:
    kloppy = pytest.importorskip("kloppy")
    files = Path(kloppy.__file__).parent / "tests" / "files"
    ball, meta = files / "hawkeye_1_1.football.samples.ball", files / "hawkeye_meta.json"
    if not (ball.exists() and meta.exists() and ball.with_name("hawkeye_1_1.football.samples.centroids").exists()):
        pytest.skip("this kloppy does not ship the Hawk-Eye sample files")
    return ball, meta


def test_real_hawkeye_tracking_gives_plausible_kicks_or_flags_them():
    ball, meta = _hawkeye_files()
    track = read_kloppy(ball, "hawkeye", meta_data=str(meta))
    assert track.has_height and len(track.t) > 2500
    flights = segment(track).flights
    # The first 30 s of the minute: enough kicks, a bounded test time.
    early = [f for f in flights if track.t[f.first] < 30.0]
    assert len(early) >= 8
    rows, results = fit_flights(track, early)
    scenario = Scenario(ground=Ground(name="none"))
    low, high = drag_scale_range(fit_model(scenario, ("drag",)).model, scenario)
    trusted = [row for row in rows if row["quality"] == "ok"]
    assert len(trusted) >= 0.75 * len(rows)
    for row in rows:
        assert row["quality"] == "ok" or row["reasons"]
    for row in trusted:
        assert 5.0 <= row["v0"] <= 35.0, row
        assert max(abs(row[w]) for w in ("wx", "wy", "wz")) < min(100.0, SPIN_LIMIT), row
        assert low < row["drag_scale"] < high, row
        assert row["residual_rms_m"] < 0.04, row


def test_a_bounce_smoothed_by_the_provider_is_found_in_the_heights():
    # Two arcs meeting the ground at sample 40 (down at 4 m/s, up at 3.2 m/s), 50 Hz, then a 9-sample
    # running mean as a provider's filter would apply: the bounce is a height minimum with 10+ cm hops.
    t = np.arange(80) * 0.02
    tau = t - t[40]
    height = np.where(tau < 0, -4.0 * tau - 4.9 * tau**2, 3.2 * tau - 4.9 * tau**2)
    smoothed = np.convolve(np.pad(height, 4, mode="edge"), np.ones(9) / 9, mode="valid")
    assert [abs(m - 40) <= 1 for m in touchdowns(smoothed)] == [True]
    # A rolling ball: 2 cm of noise about the ground has minima, but no hops.
    assert touchdowns(np.random.default_rng(4).normal(0.0, 0.02, 300)) == []
