"""The batch kernel's defence against a kick that makes no progress: it ends with STATUS_STALLED."""

from __future__ import annotations

import numpy as np

from soccer_casadi.batch import kernel as batch_kernel
from soccer_casadi.batch.kernel import STATUS_OK, STATUS_STALLED, StepSizes, simulate_batch
from soccer_casadi.model.components import Phase
from soccer_casadi.model.config import load_ground


def test_steps_shorter_than_the_time_tolerance_end_the_kick():
    # ROLL steps of 1e-13 s, below the 1e-12 s event tolerance: the kick would roll for ~1e13 steps
    result = simulate_batch([15.0, 15.0], [20.0, 20.0], 0.0, ground=load_ground("grass"),
                            steps=StepSizes(contact_per_period=32, roll=1e-13), threads=1)
    assert np.all(result.status == STATUS_STALLED)
    assert np.all(result.final_phase == Phase.ROLL)
    assert np.all(np.isfinite(result.landing_t)) and np.all(np.isnan(result.rest_t))


def test_too_many_steps_per_simulated_second_end_the_kick(monkeypatch):
    ground = load_ground("grass")
    steps = StepSizes(contact_per_period=32)
    good = simulate_batch([15.0], [20.0], 0.0, ground=ground, steps=steps)
    assert good.status[0] == STATUS_OK and np.isfinite(good.rest_t[0])
    # a bound far below what the kick needs: it stops on its way, short of its rest
    monkeypatch.setattr(batch_kernel, "STEP_LIMIT_FACTOR", 0.01)
    result = simulate_batch([15.0], [20.0], 0.0, ground=ground, steps=steps)
    assert result.status[0] == STATUS_STALLED
    assert np.isnan(result.rest_t[0]) and result.final_t[0] < good.rest_t[0]
    assert result.final_phase[0] != Phase.REST
    assert "no progress" in batch_kernel.STATUS_MESSAGES[STATUS_STALLED]
