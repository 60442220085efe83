"""Models, simulations, batch kernels and FMUs built from several threads at once.

CasADi's symbolic core is not thread-safe (soccer_casadi/model/casadi_lock.py):
without the build lock, two threads that assemble models at the same moment can
corrupt each other's expression nodes. Each test builds structurally different
scenarios (drag law, ground) in a thread pool, so the builds overlap, and checks
the results are those of the same work done one after another.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

from fmpy.validation import validate_fmu
import numpy as np

from soccer_casadi import Air, HybridModel, Kick, Scenario, Settings, simulate, simulate_batch
from soccer_casadi.fmu.export import build_fmu
from soccer_casadi.fmu.variables import fmu_interface
from soccer_casadi.model.casadi_lock import BUILD_LOCK
from soccer_casadi.model.config import load_ground

DRAGS = ("quadratic", "crisis", "table", "paper")
GROUNDS = ("grass", "turf")


def _scenario(i: int) -> Scenario:
    """A scenario per index; neighbours differ in drag law and ground, so their models differ in structure."""
    return Scenario(
        kick=Kick(v0=12.0 + i, theta_deg=20.0 + i, beta_deg=float(i)),
        air=Air(drag=DRAGS[i % len(DRAGS)]),
        ground=load_ground(GROUNDS[i % len(GROUNDS)]),
        settings=Settings(t_end=4.0),
    )


def _in_threads(work, items, threads: int = 4) -> list:
    with ThreadPoolExecutor(threads) as pool:
        return list(pool.map(work, items))


def _model_summary(i: int) -> tuple:
    model = HybridModel(_scenario(i))
    return model.event_kinds, tuple(v.name for v in fmu_interface(model).variables), tuple(model.initial_state())


def test_models_built_in_threads_are_the_models_built_in_turn() -> None:
    indices = range(16)
    assert _in_threads(_model_summary, indices) == [_model_summary(i) for i in indices]


def _events(i: int) -> list[tuple[str, float]]:
    return [(e.kind, e.t) for e in simulate(_scenario(i)).events]


def test_simulations_of_new_scenarios_in_threads_match_those_run_in_turn() -> None:
    indices = range(8)
    threaded = _in_threads(_events, indices)
    for i, events in zip(indices, threaded):
        expected = _events(i)
        assert [kind for kind, _ in events] == [kind for kind, _ in expected]
        np.testing.assert_array_equal([t for _, t in events], [t for _, t in expected])


def _landings(i: int) -> np.ndarray:
    scenario = _scenario(i)
    result = simulate_batch(np.linspace(10.0, 25.0, 9), 30.0, 0.0, air=scenario.air, ground=scenario.ground)
    return result.landing_position


def test_batch_kernels_built_in_threads_match_those_built_in_turn() -> None:
    indices = range(4)
    threaded = _in_threads(_landings, indices)
    for i, landing in zip(indices, threaded):
        np.testing.assert_array_equal(landing, _landings(i))


def test_fmus_built_in_threads_are_valid(tmp_path) -> None:
    jobs = [(i, version) for i in range(2) for version in (2, 3)]

    def build(job: tuple[int, int]) -> str:
        i, version = job
        return str(build_fmu(_scenario(i), version, tmp_path / f"ball{i}_fmi{version}.fmu"))

    for path in _in_threads(build, jobs):
        assert validate_fmu(path) == []


def test_the_build_lock_is_reentrant() -> None:
    with BUILD_LOCK:
        HybridModel(_scenario(0)).automaton  # builders call builders under the lock
    assert BUILD_LOCK.acquire(blocking=False)
    BUILD_LOCK.release()
