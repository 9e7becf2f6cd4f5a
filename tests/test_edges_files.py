"""Output files and sweep checkpoints at the edges (issue 8: "lose nothing, damage nothing").

Output paths: links are written through, devices, pipes, sockets and folders
refused, permissions kept, no temporary file left by SIGTERM, long names.
Sweeps: the checkpoint survives an interrupted final write, is saved in
chunks for parameter-only grids, survives damage, is locked against a second
sweep; a sweep too large for memory and bad options are refused before any
work. Reference values: Fig. 5-4's t_sync = 0.0336495 s (thesis 5.2,
SEED_NOTES "Numbers that follow").
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from synchrosim import InputError
from synchrosim.analyses import sweep as sweep_module
from synchrosim.analyses.sweep import checkpoint_for, sweep
from synchrosim.cli.main import main
from synchrosim.io import atomic_path, atomic_write_text, check_output_path
from cli_helpers import call, assert_user_error

T_FIG_5_4 = 0.0336495  # s
DOWN = {"shift_from": 2, "shift_to": 1, "engine_rpm": 2000.0}
UP = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0}
# 4 x 5 = 20 points; 3000 and 4000 rpm exceed the downshift's 2816 rpm target (8 invalid points)
VARY = {"fork_force_n": [1500.0, 2000.0, 2500.0, 3000.0], "delta_rpm": [100.0, 1000.0, 2000.0, 3000.0, 4000.0]}
CASES = "shift_from,shift_to,engine_rpm,delta_rpm,fork_force_n\n1,2,9000,500,1500\n2,1,2000,100,2000\n"
REAL_SOLVE_ARRAYS = sweep_module.solve_arrays
ENV = {**os.environ, "MPLBACKEND": "Agg"}


def umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class Counting:
    """Stand-in for solve_arrays: counts calls, raises KeyboardInterrupt after ``after`` of them."""

    def __init__(self, after=None):
        self.after, self.calls, self.points = after, 0, 0

    def __call__(self, cols, **kwargs):
        if self.after is not None and self.calls >= self.after:
            raise KeyboardInterrupt
        self.calls += 1
        # the rows of the call: the length of its array columns (an input the grid does not vary is a number)
        self.points += next(len(v) for v in cols.values() if isinstance(v, np.ndarray))
        return REAL_SOLVE_ARRAYS(cols, **kwargs)


@pytest.fixture(scope="module")
def reference():
    return sweep(DOWN, VARY, progress=False)


def hidden(folder: Path):
    return [p.name for p in folder.iterdir() if p.name.startswith(".")]


# =========================================================================== output paths

def test_batch_output_through_a_symlink_writes_the_target_and_keeps_the_link(tmp_path, capsys):
    (tmp_path / "cases.csv").write_text(CASES, encoding="utf-8")
    store = tmp_path / "store"
    store.mkdir()
    target = store / "results.csv"
    target.write_text("old\n", encoding="utf-8")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    rc, _, err = call(capsys, "batch", tmp_path / "cases.csv", "-o", link)
    assert rc == 0, err
    assert link.is_symlink() and os.readlink(link) == str(target)     # the link is kept
    text = target.read_text(encoding="utf-8")
    assert text.startswith("shift_from") and len(text.splitlines()) == 3
    assert hidden(store) == [] and hidden(tmp_path) == []


def test_the_temporary_file_sits_beside_the_target_of_a_link(tmp_path):
    store = tmp_path / "store"
    store.mkdir()
    link = tmp_path / "out.txt"
    link.symlink_to(store / "real.txt")          # dangling: the target is created, as open() would
    with atomic_path(link) as tmp:
        assert tmp.parent == store
        tmp.write_text("x", encoding="utf-8")
    assert link.is_symlink() and (store / "real.txt").read_text(encoding="utf-8") == "x"


def null_device(folder: Path) -> Path:
    """A character device to write to: a private copy of /dev/null (1, 3) when root, else /dev/null itself.

    As root, a writer that replaced what stands at its path would turn the
    system's /dev/null into a regular file; the private node keeps a failing
    test from doing that damage. A non-root writer cannot replace /dev/null.
    """
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        node = folder / "null"
        os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        return node
    return Path("/dev/null")


def _special(tmp, kind):
    if kind == "fifo":
        p = tmp / "pipe"
        os.mkfifo(p)
        return p, "named pipe"
    if kind == "socket":
        p = tmp / "sock"
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(p))
        s.close()
        return p, "socket"
    if kind == "folder":
        p = tmp / "folder.csv"
        p.mkdir()
        return p, "folder"
    return null_device(tmp), "character device"


@pytest.mark.parametrize("kind", ["devnull", "fifo", "socket", "folder"])
def test_a_path_that_is_not_a_regular_file_is_refused_and_left_alone(kind):
    tmp = Path(tempfile.mkdtemp(prefix="sy", dir="/tmp"))   # short: a socket path has a length limit
    try:
        path, word = _special(tmp, kind)
        before = os.lstat(path)
        with pytest.raises(InputError) as e:
            atomic_write_text(path, "data")
        assert str(path) in str(e.value) and word in str(e.value)
        after = os.lstat(path)
        assert stat.S_IFMT(after.st_mode) == stat.S_IFMT(before.st_mode) and after.st_ino == before.st_ino
        assert hidden(tmp) == []
    finally:
        shutil.rmtree(tmp)


def test_batch_to_a_device_is_a_user_error(tmp_path, capsys):
    (tmp_path / "cases.csv").write_text(CASES, encoding="utf-8")
    device = null_device(tmp_path)
    rc, _, err = call(capsys, "batch", tmp_path / "cases.csv", "-o", device)
    assert_user_error(rc, err, str(device), "character device")
    assert stat.S_ISCHR(os.stat(device).st_mode)
    with pytest.raises(InputError, match="'/dev/null': it is a character device"):   # checked, never written
        check_output_path("/dev/null")


def test_a_link_to_a_device_is_refused_naming_both(tmp_path):
    device = null_device(tmp_path)
    link = tmp_path / "out.csv"
    link.symlink_to(device)
    with pytest.raises(InputError) as e:
        atomic_write_text(link, "x")
    assert str(link) in str(e.value) and str(device) in str(e.value) and "character device" in str(e.value)
    assert link.is_symlink() and stat.S_ISCHR(os.stat(device).st_mode)


def test_overwriting_keeps_the_permission_bits(tmp_path, capsys):
    (tmp_path / "cases.csv").write_text(CASES, encoding="utf-8")
    out = tmp_path / "results.csv"
    out.write_text("old\n", encoding="utf-8")
    out.chmod(0o600)
    rc, _, err = call(capsys, "batch", tmp_path / "cases.csv", "-o", out)
    assert rc == 0, err
    assert out.read_text(encoding="utf-8").startswith("shift_from")
    assert stat.S_IMODE(out.stat().st_mode) == 0o600
    out.chmod(0o640)
    atomic_write_text(out, "again")
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    new = tmp_path / "new.txt"                  # a new file: 0666 less the umask, as open() gives
    atomic_write_text(new, "x")
    assert stat.S_IMODE(new.stat().st_mode) == 0o666 & ~umask()


def test_a_long_file_name_is_written(tmp_path):
    name = "r" * 251 + ".csv"                    # 255 bytes: NAME_MAX of ext4, tmpfs, btrfs, xfs
    atomic_write_text(tmp_path / name, "x")
    assert (tmp_path / name).read_text(encoding="utf-8") == "x"
    assert os.listdir(tmp_path) == [name]
    wide = "é" * 125 + ".csv"                    # 254 bytes in UTF-8: the limit counts bytes
    atomic_write_text(tmp_path / wide, "y")
    assert (tmp_path / wide).read_text(encoding="utf-8") == "y"


def test_sweep_with_a_long_output_name(tmp_path, capsys):
    out = tmp_path / ("s" * 252 + ".nc")
    assert len(checkpoint_for(out).name.encode()) <= 255
    rc, _, err = call(capsys, "sweep", "--from", "1", "--to", "2", "--engine-rpm", "9000", "--force", "1500",
                      "--vary", "delta_rpm=100,500", "-o", out, "--no-progress")
    assert rc == 0, err
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert round(ds["t_sync_s"].sel(delta_rpm=500.0).item(), 7) == T_FIG_5_4
    assert os.listdir(tmp_path) == [out.name]


@pytest.mark.parametrize("command", ["batch", "sweep"])
def test_output_naming_a_folder_is_refused_clearly(tmp_path, capsys, command):
    (tmp_path / "cases.csv").write_text(CASES, encoding="utf-8")
    (tmp_path / "existing").mkdir()
    head = (["batch", tmp_path / "cases.csv"] if command == "batch"
            else ["sweep", "--vary", "fork_force_n=1000,2000", "--no-progress"])
    rc, _, err = call(capsys, *head, "-o", f"{tmp_path}/newdir/")
    assert_user_error(rc, err, "newdir/", "folder")
    assert not (tmp_path / "newdir").exists()
    rc, _, err = call(capsys, *head, "-o", tmp_path / "existing")
    assert_user_error(rc, err, "existing", "folder", "file name inside it")
    assert sorted(os.listdir(tmp_path)) == ["cases.csv", "existing"]
    assert os.listdir(tmp_path / "existing") == []
    with pytest.raises(InputError, match="folder"):
        check_output_path("somewhere/", example="x.csv")


SLOW_BATCH = textwrap.dedent("""
    import sys, time
    import pandas as pd
    from synchrosim.cli.main import main
    real = pd.DataFrame.to_csv
    def slow(self, path, *a, **k):
        real(self.head(1), path, *a, **k)
        print("WRITING", flush=True)
        time.sleep(60)
    pd.DataFrame.to_csv = slow
    sys.exit(main(sys.argv[1:]))
""")


def _terminate_when_writing(argv, cwd, script):
    proc = subprocess.Popen([sys.executable, "-c", script, *map(str, argv)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        for line in proc.stdout:
            if "WRITING" in line:
                break
        else:
            raise AssertionError(proc.stderr.read())
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, err


def test_sigterm_during_a_batch_write_leaves_no_temporary_file(tmp_path):
    (tmp_path / "cases.csv").write_text(CASES, encoding="utf-8")
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    (out_dir / "results.csv").write_text("precious\n", encoding="utf-8")
    rc, err = _terminate_when_writing(["batch", "cases.csv", "-o", "out/results.csv"], tmp_path, SLOW_BATCH)
    assert rc in (128 + signal.SIGTERM, -signal.SIGTERM), err
    assert "Traceback" not in err
    assert os.listdir(out_dir) == ["results.csv"]                # no hidden temporary file
    assert (out_dir / "results.csv").read_text(encoding="utf-8") == "precious\n"


# =========================================================================== sweep: final write, SIGTERM

def test_an_interrupted_final_write_keeps_the_checkpoint(tmp_path, monkeypatch, reference):
    out = tmp_path / "s.nc"
    ckpt = checkpoint_for(out)

    def interrupted(self, path, *a, **k):
        Path(path).write_bytes(b"half a file")
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_netcdf", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep(DOWN, VARY, progress=False, checkpoint=ckpt, chunk_size=3, output=out)
    monkeypatch.undo()
    assert not out.exists() and hidden(tmp_path) == []
    assert ckpt.is_dir() and list(ckpt.glob("chunk_*.npz"))
    counter = Counting()
    monkeypatch.setattr(sweep_module, "solve_arrays", counter)
    ds = sweep(DOWN, VARY, progress=False, checkpoint=ckpt, chunk_size=3, output=out)
    assert counter.calls == 0                                    # every point read from the checkpoint
    xr.testing.assert_identical(ds, reference)
    assert not ckpt.exists()
    with xr.open_dataset(out, engine="h5netcdf") as back:
        np.testing.assert_array_equal(back["t_sync_s"].values, reference["t_sync_s"].values)


SLOW_SWEEP = textwrap.dedent("""
    import sys, time
    import xarray as xr
    from synchrosim.cli.main import main
    real = xr.Dataset.to_netcdf
    def slow(self, path, *a, **k):
        real(self, path, *a, **k)
        print("WRITING", flush=True)
        time.sleep(60)
    xr.Dataset.to_netcdf = slow
    sys.exit(main(sys.argv[1:]))
""")


def test_sigterm_during_a_sweep_write_leaves_no_temporary_file_and_keeps_the_checkpoint(tmp_path, capsys,
                                                                                        monkeypatch, reference):
    argv = ["sweep", "--from", "2", "--to", "1", "--engine-rpm", "2000", "--vary", "fork_force_n=1500,2000,2500,3000",
            "--vary", "delta_rpm=100,1000,2000,3000,4000", "-o", "s.nc", "--no-progress"]
    rc, err = _terminate_when_writing(argv, tmp_path, SLOW_SWEEP)
    assert rc in (128 + signal.SIGTERM, -signal.SIGTERM), err
    assert "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == ["s.nc.partial"]      # no output, no hidden temporary
    assert list((tmp_path / "s.nc.partial").glob("chunk_*.npz"))
    monkeypatch.chdir(tmp_path)
    rc, _, err = call(capsys, *argv)
    assert rc == 0, err
    assert "resuming: 20 of 20" in err
    with xr.open_dataset(tmp_path / "s.nc", engine="h5netcdf") as back:
        np.testing.assert_array_equal(back["t_sync_s"].values, reference["t_sync_s"].values)
    assert sorted(os.listdir(tmp_path)) == ["s.nc"]


# =========================================================================== sweep: chunked checkpoints

PARAM_VARY = {"cone_angle": [6.0, 6.3, 6.55, 7.0, 7.5], "mu_fork": [0.08, 0.1, 0.12, 0.14, 0.16, 0.18]}   # 30 points
PARAM_BASE = dict(UP, delta_rpm=500.0, fork_force_n=1500.0)


def test_a_parameter_only_sweep_checkpoints_in_chunks_and_resumes_from_reading(tmp_path, monkeypatch):
    reference = sweep(PARAM_BASE, PARAM_VARY, progress=False)
    # thesis set (6.55 deg, mu_fork 0.12) gives Fig. 5-4
    assert round(reference["t_sync_s"].sel(cone_angle=6.55, mu_fork=0.12).item(), 7) == T_FIG_5_4
    ckpt = tmp_path / "ckpt"
    first = Counting(after=17)                   # one solve per point: 17 of 30 solved, then Ctrl-C
    monkeypatch.setattr(sweep_module, "solve_arrays", first)
    with pytest.raises(KeyboardInterrupt):
        sweep(PARAM_BASE, PARAM_VARY, progress=False, checkpoint=ckpt, chunk_size=8)
    chunks = sorted(ckpt.glob("chunk_*.npz"))
    assert len(chunks) == 3                      # 8 + 8 + the 1 solved since (not one file per point: 17)

    variants = []
    real_variant = sweep_module._param_variant
    monkeypatch.setattr(sweep_module, "_param_variant", lambda *a: variants.append(a) or real_variant(*a))
    bars = []

    class Bar:
        def __init__(self, total=None, initial=0, **kw):
            bars.append({"total": total, "initial": initial})

        def update(self, n):
            bars[-1].setdefault("updates", []).append(n)

        def close(self):
            pass

    import tqdm

    monkeypatch.setattr(tqdm, "tqdm", Bar)
    second = Counting()
    monkeypatch.setattr(sweep_module, "solve_arrays", second)
    resumed = sweep(PARAM_BASE, PARAM_VARY, progress=True, checkpoint=ckpt, chunk_size=8)
    assert second.calls == 30 - 17              # only the unsolved points
    assert bars == [{"total": 30, "initial": 17, "updates": [1] * 13}]   # the bar starts where it stopped
    # the values are checked once each (11) and only the unsolved points get a parameter set (2 changes each)
    assert len(variants) == 11 + 2 * 13
    xr.testing.assert_identical(resumed, reference)
    assert not ckpt.exists()


def test_a_long_parameter_sweep_saves_by_time_too(tmp_path, monkeypatch):
    ckpt = tmp_path / "ckpt"
    monkeypatch.setattr(sweep_module, "_FLUSH_S", 0.0)           # save after every solve
    monkeypatch.setattr(sweep_module, "solve_arrays", Counting(after=5))
    with pytest.raises(KeyboardInterrupt):
        sweep(PARAM_BASE, PARAM_VARY, progress=False, checkpoint=ckpt)   # default chunk: 262144 points
    assert len(list(ckpt.glob("chunk_*.npz"))) == 5


# =========================================================================== sweep: damaged checkpoints

def _interrupted(ckpt, monkeypatch, after=4):
    monkeypatch.setattr(sweep_module, "solve_arrays", Counting(after=after))
    with pytest.raises(KeyboardInterrupt):
        sweep(DOWN, VARY, progress=False, checkpoint=ckpt, chunk_size=3)
    monkeypatch.undo()
    return sorted(ckpt.glob("chunk_*.npz"), key=lambda p: int(p.name.split("_")[1]))


def _foreign_chunk(tmp_path, monkeypatch):
    other = tmp_path / "other"
    monkeypatch.setattr(sweep_module, "solve_arrays", Counting(after=1))
    with pytest.raises(KeyboardInterrupt):
        sweep(dict(DOWN, engine_rpm=2500.0), VARY, progress=False, checkpoint=other, chunk_size=3)
    monkeypatch.undo()
    return next(other.glob("chunk_*.npz")).read_bytes()


def _damage(kind, chunk: Path, tmp_path, monkeypatch):
    if kind == "empty":
        chunk.write_bytes(b"")
    elif kind == "truncated":
        chunk.write_bytes(chunk.read_bytes()[: chunk.stat().st_size // 2])
    elif kind == "garbage":
        chunk.write_bytes(b"\x00\xffnot a zip file" * 10)
    elif kind == "foreign":
        chunk.write_bytes(_foreign_chunk(tmp_path, monkeypatch))
    elif kind == "wrong_size":
        with np.load(chunk) as z:
            data = {k: z[k] for k in z.files}
        data["t_sync_s"] = data["t_sync_s"][:1]
        np.savez(chunk, **data)
    elif kind == "folder":
        chunk.unlink()
        chunk.mkdir()
        (chunk / "x").write_text("x")
    elif kind == "manifest":
        (chunk.parent / "manifest.json").write_text("{not json", encoding="utf-8")
    elif kind == "manifest_list":
        (chunk.parent / "manifest.json").write_text("[1, 2]", encoding="utf-8")


@pytest.mark.parametrize("kind", ["empty", "truncated", "garbage", "foreign", "wrong_size", "folder", "manifest",
                                  "manifest_list"])
def test_a_damaged_checkpoint_is_repaired_and_gives_the_undamaged_result(tmp_path, monkeypatch, reference, kind):
    ckpt = tmp_path / "ckpt"
    chunks = _interrupted(ckpt, monkeypatch)
    assert len(chunks) == 4
    _damage(kind, chunks[1], tmp_path, monkeypatch)
    told = []
    counter = Counting()
    monkeypatch.setattr(sweep_module, "solve_arrays", counter)
    ds = sweep(DOWN, VARY, progress=False, checkpoint=ckpt, chunk_size=3, notes=told.append)
    # a damaged chunk is solved again (the 3 unsolved chunks + it); a damaged manifest loses nothing
    assert counter.calls == (3 if kind.startswith("manifest") else 4)
    assert any("damaged" in m for m in told), told
    xr.testing.assert_identical(ds, reference)
    assert not ckpt.exists()


def test_a_damaged_chunk_warns_in_python(tmp_path, monkeypatch, reference):
    ckpt = tmp_path / "ckpt"
    chunks = _interrupted(ckpt, monkeypatch)
    chunks[0].write_bytes(b"")
    with pytest.warns(UserWarning, match="damaged"):
        ds = sweep(DOWN, VARY, progress=False, checkpoint=ckpt, chunk_size=3)
    xr.testing.assert_identical(ds, reference)


CLI_SWEEP = ["sweep", "--from", "2", "--to", "1", "--engine-rpm", "2000", "--vary", "fork_force_n=1500:3000:4",
             "--vary", "delta_rpm=100,1000,2000,3000,4000", "--no-progress"]


CLI_PARAM_SWEEP = ["sweep", "--from", "1", "--to", "2", "--engine-rpm", "9000", "--force", "1500",
                   "--vary", "cone_angle=6,6.55,7,7.5", "--vary", "delta_rpm=100,500", "--no-progress"]


def test_cli_sweep_with_a_damaged_chunk_finishes_after_a_rerun(tmp_path, capsys, monkeypatch):
    out = tmp_path / "s.csv"
    ckpt = checkpoint_for(out)
    monkeypatch.setattr(sweep_module, "_FLUSH_S", 0.0)           # a chunk file per cone angle
    monkeypatch.setattr(sweep_module, "solve_arrays", Counting(after=2))
    rc, _, err = call(capsys, *CLI_PARAM_SWEEP, "-o", out)
    assert rc == 130 and "run the same command to resume" in err
    chunks = sorted(ckpt.glob("chunk_*.npz"))
    assert len(chunks) == 2
    chunks[0].write_bytes(chunks[0].read_bytes()[:40])          # truncated
    monkeypatch.setattr(sweep_module, "solve_arrays", REAL_SOLVE_ARRAYS)
    rc, stdout, err = call(capsys, *CLI_PARAM_SWEEP, "-o", out)
    assert rc == 0, err
    assert "Traceback" not in err and "damaged" in err and chunks[0].name in err
    assert "resuming: 2 of 8" in err
    undamaged = tmp_path / "u.csv"
    rc, _, err = call(capsys, *CLI_PARAM_SWEEP, "-o", undamaged)
    assert rc == 0, err
    assert out.read_bytes() == undamaged.read_bytes()
    assert not ckpt.exists()
    import pandas as pd

    df = pd.read_csv(out)
    t = df[(df["cone_angle"] == 6.55) & (df["delta_rpm"] == 500.0)]["t_sync_s"].item()
    assert round(t, 7) == T_FIG_5_4


def test_a_file_where_the_checkpoint_folder_goes(tmp_path, capsys, monkeypatch):
    out = tmp_path / "s.nc"
    ckpt = checkpoint_for(out)
    ckpt.write_text("not a folder", encoding="utf-8")
    rc, _, err = call(capsys, *CLI_SWEEP, "-o", out)
    assert_user_error(rc, err, str(ckpt), "not a folder", "--restart")
    assert ckpt.read_text(encoding="utf-8") == "not a folder" and not out.exists()
    rc, _, err = call(capsys, *CLI_SWEEP, "-o", out, "--restart")
    assert rc == 0, err
    assert out.exists() and not ckpt.exists()


def test_restart_solves_every_point_again(tmp_path, monkeypatch, reference):
    ckpt = tmp_path / "ckpt"
    _interrupted(ckpt, monkeypatch)
    counter = Counting()
    monkeypatch.setattr(sweep_module, "solve_arrays", counter)
    ds = sweep(DOWN, VARY, progress=False, checkpoint=ckpt, chunk_size=3, restart=True)
    assert counter.calls == 7                                    # 20 points in chunks of 3
    xr.testing.assert_identical(ds, reference)


def test_resume_with_another_chunk_size_reuses_the_saved_points(tmp_path, monkeypatch, reference):
    ckpt = tmp_path / "ckpt"
    _interrupted(ckpt, monkeypatch)                              # points 0-11 saved in chunks of 3
    counter = Counting()
    monkeypatch.setattr(sweep_module, "solve_arrays", counter)
    ds = sweep(DOWN, VARY, progress=False, checkpoint=ckpt, chunk_size=5)
    assert counter.points == 20 - 12 and counter.calls == 2      # 12-16, 17-19
    xr.testing.assert_identical(ds, reference)


def test_checkpoint_cleanup_leaves_other_files_alone(tmp_path, reference):
    ckpt = tmp_path / "ckpt"
    ckpt.mkdir()
    (ckpt / "notes.txt").write_text("mine", encoding="utf-8")
    ds = sweep(DOWN, VARY, progress=False, checkpoint=ckpt, chunk_size=3)
    xr.testing.assert_identical(ds, reference)
    assert os.listdir(ckpt) == ["notes.txt"]


# =========================================================================== sweep: lock

HOLD_LOCK = textwrap.dedent("""
    import sys, time
    from synchrosim.analyses.sweep import _Checkpoint
    ck = _Checkpoint(sys.argv[1], "spec", {}, lambda *a, **k: None)
    ck.open(restart=False)
    print("LOCKED", flush=True)
    time.sleep(60)
""")


def test_a_second_sweep_on_the_same_output_is_refused_while_the_first_runs(tmp_path, capsys):
    out = tmp_path / "s.nc"
    ckpt = checkpoint_for(out)
    holder = subprocess.Popen([sys.executable, "-c", HOLD_LOCK, str(ckpt)], stdout=subprocess.PIPE, text=True)
    try:
        assert "LOCKED" in holder.stdout.readline()
        rc, _, err = call(capsys, *CLI_SWEEP, "-o", out)
        assert_user_error(rc, err, f"process {holder.pid}", str(ckpt), "another sweep")
        assert not out.exists() and ckpt.is_dir()
    finally:
        holder.kill()
        holder.wait()
    # the holder died without releasing: its lock file stays, but does not block
    assert json.loads((ckpt / "lock").read_text())["pid"] == holder.pid
    rc, _, err = call(capsys, *CLI_SWEEP, "-o", out)
    assert rc == 0, err
    assert out.exists() and not ckpt.exists()


def test_two_sweeps_in_one_process_on_one_checkpoint(tmp_path):
    ckpt = tmp_path / "ckpt"
    first = sweep_module._Checkpoint(ckpt, "spec", {}, lambda *a, **k: None)
    first.open(restart=False)
    try:
        with pytest.raises(InputError, match=f"process {os.getpid()}"):
            sweep(DOWN, VARY, progress=False, checkpoint=ckpt)
        with pytest.raises(InputError, match="another sweep"):           # --restart cannot wipe it either
            sweep(DOWN, VARY, progress=False, checkpoint=ckpt, restart=True)
        assert (ckpt / "manifest.json").exists()
    finally:
        first.close(remove=False)
    ds = sweep(DOWN, VARY, progress=False, checkpoint=ckpt)
    assert ds.attrs["n_invalid"] == 8


def test_without_flock_a_stale_pid_does_not_block_and_a_live_one_does(tmp_path, monkeypatch, reference):
    monkeypatch.setitem(sys.modules, "fcntl", None)              # a system without flock: the pid decides
    ckpt = tmp_path / "ckpt"
    ckpt.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (ckpt / "lock").write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname()}))
    told = []
    ds = sweep(DOWN, VARY, progress=False, checkpoint=ckpt, notes=told.append)
    xr.testing.assert_identical(ds, reference)
    assert any("stale lock" in m and str(dead.pid) in m for m in told)
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        ckpt.mkdir()
        (ckpt / "lock").write_text(json.dumps({"pid": live.pid, "host": socket.gethostname()}))
        with pytest.raises(InputError, match=f"process {live.pid}"):
            sweep(DOWN, VARY, progress=False, checkpoint=ckpt)
    finally:
        live.kill()
        live.wait()


# =========================================================================== sweep: refused before the work

def test_a_sweep_too_large_for_memory_is_refused_before_it_starts(tmp_path, capsys, monkeypatch):
    counter = Counting()
    monkeypatch.setattr(sweep_module, "solve_arrays", counter)
    # 100000 x 100000 = 1e10 points, each its float64 results, status and done map (8 B per result
    # variable + 2) and 8 B for the NetCDF write (122 B with 14 results)
    per_point = 8 * len(sweep_module.RESULT_VARIABLES) + 2 + 8
    rc, _, err = call(capsys, "sweep", "--vary", "fork_force_n=0:1:100000", "--vary", "delta_rpm=0:1:100000",
                      "-o", tmp_path / "s.nc")
    # plus the solver's work space of one chunk: 262,144 points of 1 KiB
    need = 1e10 * per_point + 262_144 * 1024
    assert_user_error(rc, err, "10,000,000,000 points", f"{need / 2**30:,.1f} GiB",
                      f"({per_point} bytes per point)", "available")
    assert counter.calls == 0 and os.listdir(tmp_path) == []
    # two parameter dimensions: refused before any parameter set is made
    with pytest.raises(InputError, match="GiB"):
        sweep(UP, {"cone_angle": np.linspace(5, 8, 100000), "mu_fork": np.linspace(0, 0.2, 100000)})
    monkeypatch.setattr(sweep_module, "_available_memory", lambda: 2**20)   # 1 MiB left
    with pytest.raises(InputError) as e:
        sweep(UP, {"fork_force_n": np.linspace(0, 3000, 100), "delta_rpm": np.linspace(0, 500, 100)})
    assert "10,000 points" in str(e.value) and "1 MiB is available" in str(e.value)
    assert counter.calls == 0


@pytest.mark.parametrize("value", ["a", 0, -3, 2.5, 4.0, True, None])
def test_chunk_size_must_be_a_whole_number(value):
    with pytest.raises(InputError) as e:
        sweep(UP, {"delta_rpm": [100.0]}, chunk_size=value)
    assert "chunk_size" in str(e.value) and repr(value) in str(e.value) and ">= 1" in str(e.value)


def test_reproduce_out_naming_a_file_is_a_user_error(tmp_path, capsys):
    f = tmp_path / "report.txt"
    f.write_text("precious", encoding="utf-8")
    rc, _, err = call(capsys, "reproduce", "--out", f)
    assert_user_error(rc, err, str(f), "folder")
    rc, _, err = call(capsys, "reproduce", "--out", f / "sub")
    assert_user_error(rc, err, str(f), "is a file")
    assert f.read_text(encoding="utf-8") == "precious" and os.listdir(tmp_path) == ["report.txt"]


@pytest.mark.parametrize("extra, parts", [
    (["--vary", "engine_rpm=7000,9000", "--plot", "p.png"], ["--plot", "3 dimensions"]),
    (["--plot", "p.png", "--plot-variable", "t_sinc_s"], ["--plot-variable", "t_sinc_s", "t_sync_s"]),
    (["--plot", "p.xyz"], ["p.xyz", "xyz"]),
    (["--plot", "pdir/"], ["pdir/", "folder"]),
])
def test_plot_options_are_checked_before_the_work(tmp_path, capsys, monkeypatch, extra, parts):
    counter = Counting()
    monkeypatch.setattr(sweep_module, "solve_arrays", counter)
    monkeypatch.chdir(tmp_path)
    rc, _, err = call(capsys, "sweep", "--vary", "fork_force_n=1000,2000", "--vary", "delta_rpm=100,500",
                      "-o", "s.nc", "--no-progress", *extra)
    assert_user_error(rc, err, *parts)
    assert counter.calls == 0 and os.listdir(tmp_path) == []


def test_sweep_offers_a_working_force_table(capsys, tmp_path):
    # issue 9: sweep --force-table works now (it had been removed because it did not); a missing
    # table file is still a one-line error
    rc, out, _ = call(capsys, "sweep", "--help")
    assert rc == 0 and "--vary" in out and "--force-table" in out and "--scale-by-force" in out
    rc, _, err = call(capsys, "sweep", "--force-table", tmp_path / "f.csv", "--vary", "delta_rpm=1",
                      "-o", tmp_path / "s.nc")
    assert rc == 2 and "f.csv" in err and "Traceback" not in err
    rc, out, _ = call(capsys, "shift", "--help")
    assert "--force-table" in out                                # shift still takes it


@pytest.mark.parametrize("vary, bad", [
    ("n_cones=1:4:7", "1.5, 2.5, 3.5"),
    ("shift_to=2.5,3", "2.5"),
    ("shift_from=1,1.5", "1.5"),
])
def test_integer_axes_take_whole_values_only(tmp_path, capsys, vary, bad):
    rc, _, err = call(capsys, "sweep", "--vary", vary, "-o", tmp_path / "s.nc", "--no-progress")
    name = vary.split("=")[0]
    assert_user_error(rc, err, name, "whole", f"not whole: {bad}")
    assert os.listdir(tmp_path) == []


def test_integer_axes_accept_whole_values(tmp_path):
    # Fig. 5-9 (thesis 5.2.4): more cones synchronize faster; 3 cones is Fig. 5-4
    ds = sweep(dict(UP, delta_rpm=500.0, fork_force_n=1500.0), {"n_cones": np.linspace(1, 3, 3)}, progress=False)
    t = ds["t_sync_s"].values
    assert t[0] > t[1] > t[2] and round(t[2], 7) == T_FIG_5_4
    with pytest.raises(InputError, match="not whole: 2.5"):
        sweep(UP, {"synchronizer.n_cones": [1, 2.5]}, progress=False)
