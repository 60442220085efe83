"""The co-simulation examples run: the wind coupling converges to ``simulate``, the goalkeeper decides."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
EXAMPLE = EXAMPLES / "cosim_wind.py"


def test_cosim_wind_example_converges_at_first_order(tmp_path):
    figure = tmp_path / "cosim.png"
    process = subprocess.run(
        [sys.executable, str(EXAMPLE), "--steps", "0.1,0.01", "--plot", str(figure)],
        capture_output=True, text=True, timeout=300, env={**os.environ, "MPLBACKEND": "Agg"}, cwd=tmp_path,
    )
    assert process.returncode == 0, process.stderr[-2000:]
    errors = {float(m[0]): float(m[1]) for m in re.findall(r"^\s+([0-9.]+)(?:\s+-?[0-9.]+){3}\s+([0-9.e+-]+)$",
                                                              process.stdout, re.MULTILINE)}
    assert set(errors) == {0.1, 0.01}, process.stdout
    # a zero-order hold of the wind: ten times smaller steps, about ten times smaller error
    assert 5 < errors[0.1] / errors[0.01] < 20, errors
    assert errors[0.01] < 0.05
    assert figure.stat().st_size > 10_000


def test_cosim_goalkeeper_example_saves_with_a_quick_keeper_only(tmp_path):
    figure = tmp_path / "keeper.png"
    process = subprocess.run(
        [sys.executable, str(EXAMPLES / "cosim_goalkeeper.py"), "--plot", str(figure)],
        capture_output=True, text=True, timeout=300, env={**os.environ, "MPLBACKEND": "Agg"}, cwd=tmp_path,
    )
    assert process.returncode == 0, process.stderr[-2000:]
    assert re.search(r"^quick keeper .*: saved", process.stdout, re.MULTILINE), process.stdout
    assert re.search(r"^slow keeper .*: goal", process.stdout, re.MULTILINE), process.stdout
    # the ball does not feel the keeper: its goal-line crossing is simulate's (10 ms steps, linear in between)
    error = float(re.search(r"co-simulation differs by ([0-9.e+-]+) m", process.stdout).group(1))
    assert error < 1e-3
    assert figure.stat().st_size > 10_000
