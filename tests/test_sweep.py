"""Sweeps: spec validation, chunked output and resume, Dask backend equality and worker failure."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from soccer_casadi.model.params import ParameterError
from soccer_casadi.sweep.run import chunk_path, load_sweep, run_sweep
from soccer_casadi.sweep.spec import load_spec

SPEC = """
[sweep]
samples = {samples}
seed = 3
chunk_size = {chunk_size}
{extra}

[scenario]
ground = "none"
air = {{ drag = "quadratic", lift = "none" }}

[parameters]
{parameters}
"""
DEFAULT_PARAMETERS = """
v0 = { distribution = "normal", mean = 22.0, sigma = 1.0 }
theta_deg = { distribution = "uniform", low = 20.0, high = 30.0 }
beta_deg = { values = [-5.0, 5.0] }
cd = { start = 0.2, stop = 0.3, num = 3 }
"""


def write_spec(tmp_path: Path, parameters: str = DEFAULT_PARAMETERS, samples: int = 20, chunk_size: int = 25,
               extra: str = "") -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(SPEC.format(samples=samples, chunk_size=chunk_size, parameters=parameters, extra=extra))
    return path


def test_grid_times_samples_and_chunks(tmp_path):
    spec = load_spec(write_spec(tmp_path))
    assert spec.n_kicks == 2 * 3 * 20 and spec.n_chunks == 5
    values = {k: np.concatenate([spec.chunk_values(c)[k] for c in range(spec.n_chunks)]) for k in ("kick", "beta_deg", "cd")}
    np.testing.assert_array_equal(values["kick"], np.arange(120))
    # grid point k // samples, C order: beta outer, cd inner
    assert values["beta_deg"][0] == -5.0 and values["beta_deg"][-1] == 5.0
    np.testing.assert_allclose(values["cd"][:20], 0.2)
    np.testing.assert_allclose(values["cd"][20:40], 0.25)
    assert set(np.round(values["cd"], 12)) == {0.2, 0.25, 0.3}


def test_normal_draws_have_the_asked_mean_and_sigma(tmp_path):
    spec = load_spec(write_spec(tmp_path, 'v0 = { distribution = "normal", mean = 22.0, sigma = 1.5 }', samples=20000,
                                chunk_size=5000))
    v0 = np.concatenate([spec.chunk_values(c)["v0"] for c in range(spec.n_chunks)])
    assert abs(v0.mean() - 22.0) < 4 * 1.5 / np.sqrt(len(v0))
    assert abs(v0.std(ddof=1) - 1.5) < 0.05


@pytest.mark.parametrize(
    "parameters, extra, message",
    [
        ('spin_rate = { values = [1.0] }', "", "unknown sweep parameter 'spin_rate'"),
        ('v0 = { distribution = "normal", mean = 20.0, sigma = -1.0 }', "", "sigma must be >= 0"),
        ('v0 = { distribution = "uniform", low = 20.0, high = 20.0 }', "", "empty range"),
        ('v0 = { start = 20.0, stop = 20.0, num = 4 }', "", "empty range"),
        ('v0 = { values = [] }', "", "non-empty list"),
        ('v0 = { distribution = "poisson", mean = 1.0 }', "", "distribution"),
    ],
)
def test_bad_specs_say_what_to_change(tmp_path, parameters, extra, message):
    with pytest.raises(ParameterError, match=message):
        load_spec(write_spec(tmp_path, parameters, extra=extra))


def test_chunk_size_zero_is_an_error(tmp_path):
    with pytest.raises(ParameterError, match="chunk_size must be an integer >= 1"):
        load_spec(write_spec(tmp_path, chunk_size=0))


def test_cli_bad_spec_is_one_line_and_exit_2(tmp_path):
    spec = write_spec(tmp_path, 'v0 = { distribution = "normal", mean = 20.0, sigma = -2.0 }')
    done = subprocess.run([sys.executable, "-m", "soccer_casadi", "sweep", str(spec)], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "sigma must be >= 0" in done.stderr


def test_local_sweep_resumes_from_written_chunks(tmp_path):
    spec = load_spec(write_spec(tmp_path))
    out = run_sweep(spec, tmp_path / "out", progress=False)
    first = load_sweep(out)
    assert first.num_rows == spec.n_kicks
    assert np.all(first["status"].to_numpy() == 0)
    chunk_path(out, spec, 2).unlink()
    recomputed = []
    run_sweep(spec, out, progress=False, on_chunk=recomputed.append)
    assert recomputed == [2]
    again = load_sweep(out)
    assert again.equals(first)


def test_csv_output(tmp_path):
    spec = load_spec(write_spec(tmp_path, extra='format = "csv"'))
    out = run_sweep(spec, tmp_path / "csv", progress=False)
    assert sorted(p.name for p in out.iterdir())[0] == "chunk-000000.csv"
    table = load_sweep(out)
    assert table.num_rows == spec.n_kicks
    reference = load_sweep(run_sweep(spec.__class__(**{**spec.__dict__, "format": "parquet"}), tmp_path / "pq", progress=False))
    np.testing.assert_allclose(table["landing_x"].to_numpy(), reference["landing_x"].to_numpy(), rtol=1e-15)


def test_dask_local_cluster_gives_identical_results(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec = load_spec(write_spec(tmp_path))
    local = load_sweep(run_sweep(spec, tmp_path / "local", progress=False))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            remote = load_sweep(run_sweep(spec, tmp_path / "dask", client=client, progress=False))
    assert remote.equals(local)


@pytest.mark.slow
def test_killed_worker_loses_and_duplicates_no_kick(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec = load_spec(write_spec(tmp_path, samples=200, chunk_size=100))
    local = load_sweep(run_sweep(spec, tmp_path / "local", progress=False))
    killed = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            pids = client.run(os.getpid)

            def kill_one(chunk):
                if not killed:
                    address, pid = next(iter(pids.items()))
                    os.kill(pid, signal.SIGKILL)
                    killed.append(address)

            remote = load_sweep(run_sweep(spec, tmp_path / "dask", client=client, progress=False, on_chunk=kill_one))
    assert killed
    kicks = remote["kick"].to_numpy()
    assert len(kicks) == spec.n_kicks and len(np.unique(kicks)) == spec.n_kicks
    order = np.argsort(kicks)
    assert remote.take(order).equals(local)
