"""A sweep folder knows what it holds: tampered, mixed, truncated or contended folders are caught.

Each case of issue 10 ("sweeps that lose or duplicate kicks silently") is
reproduced: another chunk size into a half-done folder, a CSV rerun into a
Parquet folder, another seed into a finished folder, a valid chunk copied over
another, a truncated chunk, two sweeps into one folder. Every one is either
repaired (the damaged chunks are recomputed and the result equals an
untouched sweep, each kick exactly once) or refused with one line that names
what differs and how to start afresh.
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from soccer_casadi.errors import InputFileError
from soccer_casadi.model.params import ParameterError
from soccer_casadi.sweep.lock import folder_lock
from soccer_casadi.sweep.manifest import MANIFEST, SweepFolderError
from soccer_casadi.sweep.run import chunk_path, load_sweep, run_sweep
from soccer_casadi.sweep.spec import load_spec

SPEC = """
[sweep]
samples = 30
seed = {seed}
chunk_size = 25
format = "{format}"

[scenario]
ground = "none"
air = {{ drag = "quadratic", lift = "none" }}

[parameters]
v0 = {{ distribution = "normal", mean = 22.0, sigma = 1.0 }}
theta_deg = {{ distribution = "uniform", low = 20.0, high = 30.0 }}
beta_deg = {{ values = [-5.0, 5.0] }}
"""


class Interrupted(Exception):
    """Stands for a sweep killed after some chunks."""


def write_spec(folder: Path, seed: int = 3, format: str = "parquet", name: str = "spec.toml") -> Path:
    path = folder / name
    path.write_text(SPEC.format(seed=seed, format=format))
    return path


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "soccer_casadi", "sweep", "--quiet", *args],
                          capture_output=True, text=True, timeout=600)


def half_done(spec, out: Path, chunks: int = 2) -> None:
    """Run ``spec`` into ``out`` and stop it after ``chunks`` chunk files."""
    def stop_after(chunk):
        if len(list(out.glob("chunk-*"))) >= chunks:
            raise Interrupted

    with pytest.raises(Interrupted):
        run_sweep(spec, out, progress=False, on_chunk=stop_after)


def assert_each_kick_once(table, spec) -> None:
    kicks = table["kick"].to_numpy()
    assert len(kicks) == spec.n_kicks
    np.testing.assert_array_equal(np.sort(kicks), np.arange(spec.n_kicks))


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished sweep and its table, to copy and tamper with."""
    folder = tmp_path_factory.mktemp("finished")
    spec = load_spec(write_spec(folder))
    out = run_sweep(spec, folder / "out", progress=False)
    return spec, out, load_sweep(out)


def copy_of(finished, tmp_path: Path) -> Path:
    return Path(shutil.copytree(finished[1], tmp_path / "out"))


def test_another_chunk_size_into_a_half_done_folder_is_refused_in_one_line(tmp_path):
    spec_file = write_spec(tmp_path)
    spec = load_spec(spec_file)
    half_done(spec, tmp_path / "out")
    with pytest.raises(SweepFolderError, match=r"chunk size differs \(25 there, 40 now\).*--fresh"):
        run_sweep(load_spec(spec_file, chunk_size=40), tmp_path / "out", progress=False)
    done = run_cli(str(spec_file), "--output", str(tmp_path / "out"), "--chunk-size", "40")
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "chunk size differs" in done.stderr and "--fresh" in done.stderr


def test_fresh_starts_afresh_with_the_new_chunk_size(tmp_path):
    spec_file = write_spec(tmp_path)
    half_done(load_spec(spec_file), tmp_path / "out")
    done = run_cli(str(spec_file), "--output", str(tmp_path / "out"), "--chunk-size", "40", "--fresh")
    assert done.returncode == 0, done.stderr
    spec = load_spec(spec_file, chunk_size=40)
    assert '"kicks": 60' in done.stdout
    assert sorted(p.name for p in (tmp_path / "out").glob("chunk-*")) == ["chunk-000000.parquet", "chunk-000001.parquet"]
    assert_each_kick_once(load_sweep(tmp_path / "out"), spec)


def test_csv_rerun_into_a_parquet_folder_is_refused(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    csv = load_spec(write_spec(tmp_path, format="csv"))
    with pytest.raises(SweepFolderError, match=r"format differs \('parquet' there, 'csv' now\)"):
        run_sweep(csv, out, progress=False)
    assert not list(out.glob("*.csv"))
    assert_each_kick_once(load_sweep(out), finished[0])


def test_another_seed_into_a_finished_folder_is_refused_not_answered_with_old_results(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    done = run_cli(str(write_spec(tmp_path, seed=4)), "--output", str(out))
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "seed differs (3 there, 4 now)" in done.stderr and "--fresh" in done.stderr


def test_another_spec_with_the_same_seed_and_chunking_is_refused(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    spec = dataclasses.replace(finished[0], t_end=5.0)
    with pytest.raises(SweepFolderError, match=r"its spec \(scenario, parameters, samples, or the model defaults"):
        run_sweep(spec, out, progress=False)


def test_a_valid_chunk_copied_over_another_is_recomputed(finished, tmp_path):
    spec, _, table = finished
    out = copy_of(finished, tmp_path)
    shutil.copyfile(chunk_path(out, spec, 1), chunk_path(out, spec, 2))
    recomputed = []
    run_sweep(spec, out, progress=False, on_chunk=recomputed.append)
    assert recomputed == [2]
    again = load_sweep(out)
    assert_each_kick_once(again, spec)
    assert again.equals(table)


def test_a_truncated_chunk_is_recomputed_instead_of_breaking_every_rerun(finished, tmp_path):
    spec, _, table = finished
    out = copy_of(finished, tmp_path)
    path = chunk_path(out, spec, 0)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    recomputed = []
    run_sweep(spec, out, progress=False, on_chunk=recomputed.append)
    assert recomputed == [0]
    assert load_sweep(out).equals(table)


def test_a_flipped_byte_of_the_same_size_is_recomputed(finished, tmp_path):
    spec, _, table = finished
    out = copy_of(finished, tmp_path)
    path = chunk_path(out, spec, 1)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    recomputed = []
    run_sweep(spec, out, progress=False, on_chunk=recomputed.append)
    assert recomputed == [1] and load_sweep(out).equals(table)


def test_reading_a_truncated_chunk_says_to_rerun(finished, tmp_path):
    spec = finished[0]
    out = copy_of(finished, tmp_path)
    path = chunk_path(out, spec, 0)
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(InputFileError, match="run the sweep again"):
        load_sweep(out)


def test_a_finished_folder_is_not_recomputed(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    recomputed = []
    run_sweep(finished[0], out, progress=False, on_chunk=recomputed.append)
    assert recomputed == []


def test_a_torn_last_manifest_line_only_recomputes_that_chunk(finished, tmp_path):
    spec, _, table = finished
    out = copy_of(finished, tmp_path)
    manifest = out / MANIFEST
    manifest.write_text(manifest.read_text()[:-20])
    recomputed = []
    run_sweep(spec, out, progress=False, on_chunk=recomputed.append)
    assert recomputed == [spec.n_chunks - 1]
    assert load_sweep(out).equals(table)
    recomputed.clear()
    run_sweep(spec, out, progress=False, on_chunk=recomputed.append)
    assert recomputed == []


def test_chunk_files_without_a_manifest_are_refused(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    (out / MANIFEST).unlink()
    with pytest.raises(SweepFolderError, match=r"no manifest\.jsonl.*--fresh"):
        run_sweep(finished[0], out, progress=False)


def test_a_second_writer_is_kept_out_with_one_line(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    spec_file = write_spec(tmp_path)
    with folder_lock(out):
        done = run_cli(str(spec_file), "--output", str(out))
        with pytest.raises(SweepFolderError, match="another sweep"):
            run_sweep(finished[0], out, progress=False)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "another sweep (pid " in done.stderr and str(out) in done.stderr
    assert not list(out.glob("*.partial"))
    assert run_cli(str(spec_file), "--output", str(out)).returncode == 0  # the lock ends with its holder


def test_dask_sweep_writes_the_manifest_in_the_driver(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec = load_spec(write_spec(tmp_path))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            out = run_sweep(spec, tmp_path / "dask", client=client, progress=False)
    recomputed = []
    run_sweep(spec, out, progress=False, on_chunk=recomputed.append)
    assert recomputed == []
    assert_each_kick_once(load_sweep(out), spec)


def test_1e15_kicks_are_refused_before_anything_runs(tmp_path):
    path = tmp_path / "huge.toml"
    path.write_text(SPEC.format(seed=1, format="parquet").replace("samples = 30", "samples = 1000000000000000"))
    done = run_cli(str(path), "--output", str(tmp_path / "out"))
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "1e+10" in done.stderr and "split it into several sweeps" in done.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("change, message", [
    ('beta_deg = { start = 0.0, stop = 1.0, num = 100000000000 }', "num must be an integer from 1 to 1,000,000"),
    ('chunk_size = 1', "raise chunk_size to at least"),
    ('chunk_size = 100000000', "more than the 10,000,000 kicks a chunk may hold"),
])
def test_sweeps_too_big_to_finish_are_refused_with_the_limit(tmp_path, change, message):
    text = SPEC.format(seed=1, format="parquet").replace("samples = 30", "samples = 10000000")
    key = change.split(" ")[0]
    text = "\n".join(change if line.startswith(key + " ") else line for line in text.splitlines())
    path = tmp_path / "spec.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=message):
        load_spec(path)
