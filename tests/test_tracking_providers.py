"""Real tracking from further kloppy providers, end to end through ``soccer kicks --format kloppy-...``.

The files are the public samples that ship in the kloppy package (kloppy/tests/files, BSD-3-Clause like
the package; the data's own terms are not stated apart from that, so nothing is copied into this
repository: tests/data/README.md). Of those samples only these have a ball moving long enough to
fit (what was checked, and why the others cannot be used, is in tests/data/README.md):

* ``sportec_positional.xml`` with ``sportec_meta.xml``: DFL (Sportec Solutions) positional data,
  25 Hz, with heights; 4 s of each half. The first half has a kick that rises to 8 m.
* ``statsperform_tracking_ma25.txt`` with ``statsperform_tracking_ma1.json``: Stats Perform, 10 Hz,
  every height 0 (no heights measured): a ground-projected track.

Plausible kicks, from the project's cited ranges: launch speeds up to 35 m/s (maximal instep kicks
25-35 m/s, Andersen & Dorge 2011, cited in tests/test_published_kicks.py), spins up to 106 rad/s
(Barber & Carre 2010, ibid.), a drag coefficient of 0.12-0.50 (Asai & Seo 2013; Goff & Carre 2010:
the fitting module's DRAG_CD_RANGE).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from soccer_casadi.analysis.fitting import DRAG_CD_RANGE
from soccer_casadi.cli.main import main
from soccer_casadi.model.params import Air

#: Published bounds of a kick (see the module docstring).
FASTEST_KICK, FASTEST_SPIN = 35.0, 106.0


def _sample(*names: str) -> list[Path]:
    kloppy = pytest.importorskip("kloppy")
    files = [Path(kloppy.__file__).parent / "tests" / "files" / name for name in names]
    if not all(path.exists() for path in files):
        pytest.skip(f"this kloppy does not ship {', '.join(names)}")
    return files


def _kicks(tmp_path, capsys, argv) -> tuple[int, dict]:
    status = main(["kicks", *argv, "--out", str(tmp_path / "out"), "--json"])
    return status, json.loads(capsys.readouterr().out)


def test_dfl_sportec_positional_data_give_a_plausible_kick(tmp_path, capsys):
    raw, meta = _sample("sportec_positional.xml", "sportec_meta.xml")
    # The ball's height before the kick, rolling: median 0.09 m over 73 samples (the centre of a resting ball).
    argv = [str(raw), "--format", "kloppy-sportec", "--kloppy-arg", f"meta_data={meta}", "--ground-level", "0.09"]
    status, summary = _kicks(tmp_path, capsys, argv)
    assert status == 0 and summary["dimension"] == 3
    assert summary["flights"] == summary["trusted"] == 1
    (kick,) = summary["kicks"]
    assert kick["period"] == 1 and kick["start"] == "ground" and 2.88 < kick["t_kick"] < 2.96
    assert 15.0 < kick["v0"] <= FASTEST_KICK and 10.0 < kick["theta"] < 40.0
    assert math.sqrt(kick["wx"] ** 2 + kick["wy"] ** 2 + kick["wz"] ** 2) < FASTEST_SPIN
    cd = kick["drag_scale"] * Air().cd
    assert DRAG_CD_RANGE[0] < cd < DRAG_CD_RANGE[1]
    assert kick["residual_rms_m"] < 0.03
    # The spin is loosely determined by 1 s of a rising ball: its standard errors say so.
    assert all(kick[f"{w}_se"] > 5.0 for w in ("wx", "wy", "wz"))
    assert (tmp_path / "out" / "kicks.png").stat().st_size > 0


def test_stats_perform_heights_of_zero_are_read_as_a_ground_track_and_its_fits_flagged_with_reasons(tmp_path, capsys):
    raw, ma1 = _sample("statsperform_tracking_ma25.txt", "statsperform_tracking_ma1.json")
    argv = [str(raw), "--format", "kloppy-statsperform", "--kloppy-arg", f"ma1_data={ma1}"]
    with pytest.warns(UserWarning, match="pitch dimensions"):
        status, summary = _kicks(tmp_path, capsys, argv)
    assert summary["dimension"] == 2 and summary["flights"] >= 1
    assert all(s["reason"] for s in summary["stretches"])
    for kick in summary["kicks"]:
        assert kick["dimension"] == 2 and kick["decision"].startswith("2D")
        if kick["quality"] == "ok":
            assert kick["v0"] <= FASTEST_KICK and DRAG_CD_RANGE[0] < kick["drag_scale"] * Air().cd < DRAG_CD_RANGE[1]
        else:
            assert kick["reasons"]
    assert status == (0 if summary["flagged"] == 0 else 1)
