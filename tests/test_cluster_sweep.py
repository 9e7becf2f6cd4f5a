"""Sweeps and batches on a Dask cluster (issue 14, "Scale-out"), and sweeps written as Zarr stores.

A sweep or batch solved on the workers of a local cluster (2 single-threaded worker processes on
127.0.0.1) must give the same result, bit for bit, as the same run in one process: every grid point and
every row is solved on its own (synchrosim.api.solve_arrays), so how the work is cut into pieces and
where each piece runs cannot change a bit. The grids are those of tests/test_sweep.py (the thesis's
Section 5.2 shifts: the upshift from 9,000 rpm, the downshift from 2,000 rpm, where deficits above the
2816 rpm target are invalid points), with a ramp axis (the batched event solver) and a synchronizer
parameter axis (one batch per value) added.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from synchrosim import InputError
from synchrosim.analyses import sweep as sweep_module
from synchrosim.analyses.sweep import RESULT_VARIABLES, sweep, write_sweep, zarr_chunks
from synchrosim.api import solve_batch
from synchrosim.cluster import cluster_client, stream_chunks
from cli_helpers import assert_user_error, call

UP = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0}
DOWN = {"shift_from": 2, "shift_to": 1, "engine_rpm": 2000.0}
# column axes, a ramp axis (force_rise_ms > 0 runs the batched event solver) and a parameter axis
GRID = {"fork_force_n": [1000.0, 1500.0, 2000.0, 3000.0], "delta_rpm": [100.0, 500.0, 3000.0],
        "force_rise_ms": [0.0, 5.0], "cone_angle": [6.55, 7.0]}
N_GRID = 4 * 3 * 2 * 2

_SCRIPT = Path(sys.executable).with_name("synchrosim")
CLI = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "synchrosim.cli.main"]


@pytest.fixture(scope="module")
def client():
    with cluster_client("local:2") as c:
        c.wait_for_workers(2, timeout=60)
        yield c


@pytest.fixture(scope="module")
def reference():
    return sweep(DOWN, GRID, progress=False)


def assert_same(a, b):
    """Identical datasets (values, coordinates, attributes) and every array equal to the bit."""
    assert a.identical(b)
    for k in list(RESULT_VARIABLES) + ["status"]:
        assert a[k].dtype == b[k].dtype, k
        assert np.array_equal(a[k].values, b[k].values, equal_nan=True), k
        # bit for bit: the same IEEE patterns, signed zeros and NaN payloads included
        assert a[k].values.tobytes() == b[k].values.tobytes(), k
    for k in a.coords:
        assert np.array_equal(a[k].values, b[k].values)


def _open(path):
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


# --------------------------------------------------------------------------- the sweep on a cluster

def test_the_grid_has_invalid_points_and_both_solvers(reference):
    """The comparison below means something: the grid has invalid points (3000 rpm above the downshift's
    2816 rpm target, thesis 5.2) with their messages, ramps and steps, and two parameter variants."""
    assert reference.attrs["n_invalid"] == 4 * 2 * 2
    assert "point " in reference.attrs["invalid_examples"]
    t = reference["t_sync_s"].sel(delta_rpm=500.0, fork_force_n=1500.0, cone_angle=6.55)
    assert t.sel(force_rise_ms=5.0).item() > t.sel(force_rise_ms=0.0).item()     # a ramp is slower


@pytest.mark.parametrize("chunk_size", [1, 5, 1_000_000])
def test_a_cluster_sweep_is_identical_to_the_same_sweep_in_one_process(client, reference, chunk_size, tmp_path):
    local = sweep(DOWN, GRID, progress=False, chunk_size=chunk_size, output=tmp_path / "local.nc")
    on = sweep(DOWN, GRID, progress=False, chunk_size=chunk_size, client=client, output=tmp_path / "cluster.nc",
               checkpoint=tmp_path / "ckpt")
    assert_same(local, reference)
    assert_same(on, reference)
    assert_same(_open(tmp_path / "cluster.nc"), _open(tmp_path / "local.nc"))
    assert not (tmp_path / "ckpt").exists()          # removed after the output is written, as in one process


def test_a_cluster_sweep_streams_its_chunks_into_the_checkpoint_as_they_arrive(client, reference, tmp_path,
                                                                                monkeypatch):
    """Each finished piece is saved when it arrives (not at the end): interrupted after two pieces, the
    checkpoint holds those two, and the sweep run again on the cluster resumes from them."""
    saved = []
    real_save = sweep_module._Checkpoint.save

    def save_then_interrupt(self, start, stop, *args):
        real_save(self, start, stop, *args)
        saved.append((start, stop))
        if len(saved) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(sweep_module._Checkpoint, "save", save_then_interrupt)
    ckpt = tmp_path / "ckpt"
    with pytest.raises(KeyboardInterrupt):
        sweep(DOWN, GRID, progress=False, checkpoint=ckpt, chunk_size=4, client=client)
    assert len(saved) == 2
    assert len(list(ckpt.glob("chunk_*.npz"))) == 2
    assert all(stop - start <= 4 for start, stop in saved)          # at most chunk_size points a file
    assert not (ckpt / "lock").exists()                              # released on the interrupt
    monkeypatch.setattr(sweep_module._Checkpoint, "save", real_save)
    notes = []
    resumed = sweep(DOWN, GRID, progress=False, checkpoint=ckpt, chunk_size=4, client=client, notes=notes.append)
    n_read = sum(stop - start for start, stop in saved)
    assert any(f"resuming: {n_read:,} of {N_GRID:,} point(s)" in m for m in notes), notes
    assert_same(resumed, reference)
    assert not ckpt.exists()


def test_a_sweep_interrupted_in_one_process_resumes_on_a_cluster_and_back(client, reference, tmp_path,
                                                                          monkeypatch):
    ckpt = tmp_path / "ckpt"
    calls = []
    real = sweep_module.solve_arrays

    def interrupt_after_three(*args, **kwargs):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_module, "solve_arrays", interrupt_after_three)
    with pytest.raises(KeyboardInterrupt):
        sweep(DOWN, GRID, progress=False, checkpoint=ckpt, chunk_size=3)
    monkeypatch.setattr(sweep_module, "solve_arrays", real)
    notes = []
    resumed = sweep(DOWN, GRID, progress=False, checkpoint=ckpt, chunk_size=3, client=client, notes=notes.append)
    assert any("resuming: 9 of" in m for m in notes), notes        # three chunks of 3 read, not solved again
    assert_same(resumed, reference)


def test_the_progress_bar_counts_every_point_of_a_cluster_sweep(client, tmp_path, monkeypatch):
    import tqdm

    bars = []

    class Bar:
        def __init__(self, total, initial=0, **kw):
            self.total, self.n = total, initial
            bars.append(self)

        def update(self, k):
            self.n += k

        def close(self):
            self.closed = True

    monkeypatch.setattr(tqdm, "tqdm", Bar)
    sweep(DOWN, GRID, progress=True, chunk_size=3, client=client)
    assert len(bars) == 1 and bars[0].n == bars[0].total == N_GRID and bars[0].closed


class KillABusyWorker:
    """A thread that kills (SIGKILL) the process of the first worker seen solving something."""

    def __init__(self, client):
        self.client = client
        self.pids = client.run(os.getpid)              # worker address -> process id
        self.killed = {}
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            busy = [w for w, keys in self.client.processing().items() if keys and w in self.pids]
            if busy:
                os.kill(self.pids[busy[0]], signal.SIGKILL)
                self.killed[busy[0]] = self.pids[busy[0]]
                return
            time.sleep(0.005)

    def check(self):
        self.thread.join(timeout=130)
        assert self.killed, "no worker was seen busy"
        (pid,) = self.killed.values()
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)                            # it is gone
        self.client.wait_for_workers(2, timeout=120)   # the nanny has started a new one


def test_a_lost_workers_pieces_are_solved_again_with_the_same_result(client, tmp_path):
    """One worker process is killed (SIGKILL) while it is solving a piece: the scheduler hands its pieces
    to the other worker (the nanny starts a new one), and the sweep's result is still the one of one
    process, to the bit."""
    vary = {"fork_force_n": np.linspace(500.0, 3000.0, 40), "delta_rpm": np.linspace(50.0, 800.0, 40),
            "force_rise_ms": [2.0, 8.0]}
    ref = sweep(UP, vary, progress=False)
    killer = KillABusyWorker(client)
    on = sweep(UP, vary, progress=False, chunk_size=20, client=client, checkpoint=tmp_path / "ckpt")
    killer.check()
    assert_same(on, ref)


def test_a_lost_workers_rows_of_a_batch_are_sent_again_and_solved(client):
    """A batch's pieces of rows are scattered to the workers once; the pieces a killed worker held are
    sent again and solved on another (the frame is the same, in order, to the bit)."""
    n = 400_000
    rng = np.random.default_rng(1)
    cases = {"shift_from": np.ones(n, dtype=int), "shift_to": np.full(n, 2), "engine_rpm": np.full(n, 9000.0),
             "delta_rpm": rng.uniform(50.0, 800.0, n), "fork_force_n": rng.uniform(500.0, 3000.0, n),
             "force_rise_ms": np.full(n, 5.0)}
    ref = solve_batch(cases)
    killer = KillABusyWorker(client)
    on = solve_batch(cases, client=client)
    killer.check()
    pd.testing.assert_frame_equal(on, ref, check_exact=True)


def test_stream_chunks_raises_a_user_error_from_a_worker_at_once(client):
    """A user mistake raised on a worker is raised where the work was asked for, not retried."""
    with pytest.raises(InputError, match="cases lack the required column"):
        list(stream_chunks(solve_batch, [{"engine_rpm": np.array([9000.0])}], client))


# --------------------------------------------------------------------------- batches on a cluster

def _cases(n=203, seed=3):
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"case": [f"c{i:04d}" for i in range(n)],
                         "shift_from": rng.integers(1, 3, n), "shift_to": 0,
                         "engine_rpm": rng.uniform(1500.0, 9000.0, n), "delta_rpm": rng.uniform(5.0, 3500.0, n),
                         "fork_force_n": rng.uniform(100.0, 5000.0, n),
                         "force_rise_ms": np.where(rng.random(n) < 0.3, 4.0, 0.0)}).assign(
        shift_to=lambda f: 3 - f["shift_from"])


@pytest.mark.parametrize("loads", [False, True])
def test_a_batch_on_a_cluster_is_the_same_frame_in_the_same_order(client, loads):
    cases = _cases()
    local = solve_batch(cases, loads=loads)
    on = solve_batch(cases, loads=loads, client=client)
    assert (local["status"] == "invalid").any() and (local["status"] == "synced").any()
    pd.testing.assert_frame_equal(on, local, check_exact=True)
    for c in local.columns:
        if local[c].dtype.kind == "f":
            assert local[c].to_numpy().tobytes() == on[c].to_numpy().tobytes(), c
    # a mapping of arrays (one value for every row in a 0-d array) too
    cols = {k: cases[k].to_numpy() for k in ("shift_from", "shift_to", "engine_rpm", "delta_rpm")}
    cols["fork_force_n"] = np.array(2000.0)
    pd.testing.assert_frame_equal(solve_batch(cols, client=client), solve_batch(cols), check_exact=True)


def test_an_engagement_batch_with_a_design_file_on_a_cluster(client):
    """The whole engagement (phases 1-6) with a design file: the file is read where the batch is asked for
    (a worker of a real cluster may not see it), the frame is the same."""
    import synchrosim

    design = Path(synchrosim.__file__).parent / "params" / "data" / "phases" / "engagement.toml"
    n = 24
    rng = np.random.default_rng(2)
    cases = {"shift_from": np.ones(n, dtype=int), "shift_to": np.full(n, 2), "engine_rpm": rng.uniform(3000, 9000, n),
             "delta_rpm": rng.uniform(50.0, 800.0, n), "fork_force_n": rng.uniform(500.0, 3000.0, n)}
    local = solve_batch(cases, model="engagement", design=str(design), horizon_s=1.0)
    assert (local["status"] == "engaged").all()
    on = solve_batch(cases, model="engagement", design=str(design), horizon_s=1.0, client=client)
    pd.testing.assert_frame_equal(on, local, check_exact=True)


def test_a_batch_user_error_on_a_cluster_is_the_same_error(client):
    with pytest.raises(InputError, match="cases lack the required column"):
        solve_batch({"engine_rpm": [9000.0, 8000.0]}, client=client)


# --------------------------------------------------------------------------- the command line

def _run(*args):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True, timeout=600)


def test_cli_sweep_and_batch_with_dask_local_2_write_the_same_files(tmp_path):
    common = ["sweep", "--from", "2", "--to", "1", "--engine-rpm", "2000", "--vary", "fork_force_n=1000:3000:5",
              "--vary", "delta_rpm=100,500,3000", "--vary", "force_rise_ms=0,5", "--no-progress"]
    one = _run(*common, "-o", tmp_path / "one.nc")
    assert one.returncode == 0, one.stderr
    two = _run(*common, "-o", tmp_path / "two.nc", "--dask", "local:2")
    assert two.returncode == 0, two.stderr
    assert "Warning" not in two.stderr and "Traceback" not in two.stderr       # no noise from the cluster
    assert_same(_open(tmp_path / "two.nc"), _open(tmp_path / "one.nc"))
    assert one.stdout.replace("one.nc", "X") == two.stdout.replace("two.nc", "X")

    csv = tmp_path / "cases.csv"
    _cases(57).to_csv(csv, index=False)
    one = _run("batch", csv, "-o", tmp_path / "one.csv")
    assert one.returncode == 0, one.stderr
    two = _run("batch", csv, "-o", tmp_path / "two.csv", "--dask", "local:2")
    assert two.returncode == 0, two.stderr
    assert (tmp_path / "one.csv").read_bytes() == (tmp_path / "two.csv").read_bytes()


@pytest.mark.parametrize("args, parts", [
    (["--dask", "local:zero"], ("--dask", "local:N")),
    (["--dask", "local:2", "--scheduler", "tcp://127.0.0.1:8786"], ("--dask local:N", "--scheduler")),
])
def test_cli_cluster_options_refuse_mistakes(capsys, tmp_path, args, parts):
    rc, _, err = call(capsys, "sweep", "--vary", "fork_force_n=1000,2000", "-o", tmp_path / "s.nc", *args)
    assert_user_error(rc, err, *parts)
    csv = tmp_path / "cases.csv"
    _cases(5).to_csv(csv, index=False)
    rc, _, err = call(capsys, "batch", csv, "-o", tmp_path / "r.csv", *args)
    assert_user_error(rc, err, *parts)
    assert not (tmp_path / "s.nc").exists() and not (tmp_path / "r.csv").exists()


# --------------------------------------------------------------------------- Zarr

def test_zarr_chunks_cut_the_leading_dimensions():
    assert zarr_chunks((10, 3000, 1000)) == (1, 1048, 1000)      # 2**20 elements: 1048 * 1000 <= 1048576
    assert zarr_chunks((4, 3), elements=5) == (1, 3)
    assert zarr_chunks((7,), elements=100) == (7,)
    assert zarr_chunks((2, 50), elements=8) == (1, 8)


def test_a_zarr_store_round_trips_identical_to_the_netcdf(reference, tmp_path, monkeypatch):
    pytest.importorskip("zarr")
    monkeypatch.setattr(sweep_module, "ZARR_CHUNK_ELEMENTS", 8)     # several chunks in a small grid
    write_sweep(reference, tmp_path / "s.nc")
    ds = sweep(DOWN, GRID, progress=False, output=tmp_path / "s.zarr", checkpoint=tmp_path / "ckpt")
    assert_same(ds, reference)
    with xr.open_zarr(tmp_path / "s.zarr") as z:
        back = z.load()
        assert z["t_sync_s"].encoding["chunks"] == zarr_chunks(reference["t_sync_s"].shape, 8) == (1, 2, 2, 2)
    assert_same(back, _open(tmp_path / "s.nc"))
    assert back["status"].dtype == np.int8
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.nc", "s.zarr"]    # no temporary left, no checkpoint
    # written again: the store is replaced as a whole
    small = reference.isel(cone_angle=[0])
    write_sweep(small, tmp_path / "s.zarr")
    with xr.open_zarr(tmp_path / "s.zarr") as z:
        assert z.sizes["cone_angle"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.nc", "s.zarr"]


def test_a_zarr_output_never_replaces_a_folder_or_file_that_is_not_a_store(reference, tmp_path):
    pytest.importorskip("zarr")
    folder = tmp_path / "mine.zarr"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    with pytest.raises(InputError, match="not a Zarr store"):
        write_sweep(reference, folder)
    with pytest.raises(InputError, match="not a Zarr store"):
        sweep(DOWN, GRID, progress=False, output=folder)
    assert (folder / "notes.txt").read_text() == "keep me"
    (tmp_path / "file.zarr").write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        write_sweep(reference, tmp_path / "file.zarr")


def test_cli_sweep_writes_a_zarr_store_on_a_cluster(tmp_path):
    pytest.importorskip("zarr")
    args = ["sweep", "--vary", "fork_force_n=1000:3000:5", "--vary", "delta_rpm=100,500", "--no-progress"]
    one = _run(*args, "-o", tmp_path / "one.nc")
    assert one.returncode == 0, one.stderr
    two = _run(*args, "-o", tmp_path / "two.zarr", "--dask", "local:2")
    assert two.returncode == 0, two.stderr
    with xr.open_zarr(tmp_path / "two.zarr") as z:
        assert_same(z.load(), _open(tmp_path / "one.nc"))


def test_a_client_that_is_not_a_dask_client_is_refused_before_any_work(tmp_path):
    with pytest.raises(InputError, match=r"client = 'local:2': give a dask.distributed.Client"):
        sweep(DOWN, GRID, progress=False, client="local:2", checkpoint=tmp_path / "ckpt")
    assert not (tmp_path / "ckpt").exists()
    with pytest.raises(InputError, match=r"client = 'local:2'"):
        solve_batch(_cases(5), client="local:2")


def test_stream_chunks_with_nothing_to_do_yields_nothing(client):
    assert list(stream_chunks(solve_batch, [], client)) == []
