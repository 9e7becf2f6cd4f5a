"""Parameter sweeps over any scenario, synchronizer or vehicle parameter.

A sweep varies some inputs over a grid of any dimension and solves every grid
point as :func:`synchrosim.solve_batch` does: the exact closed form at a step
to a constant force, the batched event solver for a ramp (``force_rise_ms``,
which may be an axis) or a force table shared by every point. Scenario inputs (the batch columns) are
vectorized; a synchronizer or vehicle parameter makes one batch per value.
Results are an :class:`xarray.Dataset` with the varied inputs as coordinates.

Long sweeps run in chunks with a progress bar. With a checkpoint folder the
solved points are saved in chunk files (at most ``chunk_size`` points each,
and at least every few seconds, so a parameter-only grid does not write one
file per point); an interrupted sweep resumes where it stopped, reading what
was saved. Each chunk carries the hash of its sweep's specification and is
checked when read: a damaged or foreign chunk is solved again. The folder is
locked while a sweep uses it, and a sweep too large for the free memory is
refused before it starts.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import shutil
import socket
import time
import warnings
from pathlib import Path

import numpy as np

from .. import scenario
from ..api import INPUT_COLUMNS, solve_arrays
from ..errors import InputError, ParameterError, check_scalar, nearest_key
from ..params import ParameterSet, load_params
from ..params import schema
from ..params.sets import check_field_range
from ..params.units import factor

__all__ = ["sweep", "parse_range", "sweep_to_frame", "write_sweep", "checkpoint_for", "memory_needed",
           "RESULT_VARIABLES", "UNITS", "zarr_chunks"]

#: Units of the batch columns when swept (the display units of :data:`synchrosim.scenario.INPUTS`).
UNITS = {i.name: i.unit for i in scenario.INPUTS}

#: Result variables of a sweep and their units.
RESULT_VARIABLES = {
    "t_sync_s": "s", "omega_gear_end_rad_s": "rad/s", "omega_hub_end_rad_s": "rad/s",
    "energy_dissipated_j": "J", "cone_friction_energy_j": "J", "fork_loss_energy_j": "J",
    "specific_power_w_mm2": "W/mm^2", "cone_specific_power_w_mm2": "W/mm^2",
    "engine_drag_energy_j": "J", "car_drag_energy_j": "J", "t_end_s": "s", "engine_rpm_end": "rpm",
    "engine_rpm_min": "rpm", "friction_area_mm2": "mm^2",
}

_PARAM_SECTIONS = ("synchronizer", "vehicle")
_CHUNK = 262_144


def parse_range(text: str, name: str = "value"):
    """Parse ``start:stop:count`` (inclusive, linear) or ``a,b,c`` into an array.

    >>> parse_range("0:3000:7").tolist()
    [0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0]
    >>> parse_range("1,2,4").tolist()
    [1.0, 2.0, 4.0]
    """
    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        else:
            values = np.array([float(v) for v in text.split(",") if v.strip() != ""])
    except ValueError:
        raise InputError(f"{name} = '{text}': expected start:stop:count (e.g. 0:3000:7) or a,b,c") from None
    if ":" in text:
        if count < 1:
            raise InputError(f"{name} = '{text}': the count must be >= 1")
        return np.linspace(start, stop, count)
    if values.size == 0:
        raise InputError(f"{name} = '{text}': no values")
    return values


def _resolve(name: str):
    """Return ('column', column name) or ('param', section, key, field) for a varied input.

    A scenario input, or a synchronizer key its default is read from (``cone_diameter``,
    ``synchronizer.mu_cone``), is a column (:func:`synchrosim.scenario.sweep_axis`).
    """
    axis = scenario.sweep_axis(name)
    if axis is not None:
        return ("column", axis.column)
    if "." in name:
        section, key = name.split(".", 1)
        if section in _PARAM_SECTIONS and key in schema.SECTIONS[section]:
            return ("param", section, key, schema.SECTIONS[section][key])
    else:
        for section in _PARAM_SECTIONS:
            if name in schema.SECTIONS[section]:
                return ("param", section, name, schema.SECTIONS[section][name])
    valid = sorted(set(INPUT_COLUMNS) | {k for s in _PARAM_SECTIONS for k in schema.SECTIONS[s]})
    raise InputError(f"cannot vary '{name}': {nearest_key(name.split('.')[-1], valid)}")


_PHYSICAL_CAR = ("mass", "wheel_radius", "final_drive_ratio", "rolling_resistance_constant",
                 "rolling_resistance_slope", "drag_area", "air_density", "gravity")
_PUBLISHED_CAR = ("car_reflected_inertia", "car_drag_quadratic", "car_drag_linear", "car_drag_constant")


def _unused_vehicle_keys(vehicle) -> tuple:
    """Vehicle keys that no shift result depends on, given ``car_terms``."""
    unused = ("tire_slip_wheel_torque",)
    return unused + (_PHYSICAL_CAR if vehicle.car_terms == "published" else _PUBLISHED_CAR)


def _param_variant(params: ParameterSet, section: str, key: str, field, value) -> ParameterSet:
    if field.kind not in ("float", "int"):
        raise InputError(f"cannot sweep '{section}.{key}': it is not a number")
    si = float(value) * (factor(field.display_unit, field.si_unit) if field.display_unit else 1.0)
    try:
        check_field_range(f"{section}.{key}", si, field, f"{value:g} {field.display_unit}".strip())
    except ParameterError as e:
        raise InputError(str(e)) from None
    if field.kind == "int":
        si = int(round(si))
    return params.replace(**{section: {key: si}})


def _sweep_table(force_table, scale, base, varied):
    """The sweep's shared force table (or None), checked against what is fixed and varied."""
    if force_table is None:
        if scale is not None:
            raise InputError(f"force_table_scale = {scale!r} scales a force table, and no force_table is given")
        return None
    from ..api import force_table_from

    table = force_table_from(force_table, scale)
    if not table.scaled and ("fork_force_n" in base or "fork_force_n" in varied):
        raise InputError("fork_force_n is fixed or varied, and the force table is in newtons (the table is every "
                         "point's force): leave fork_force_n out, or scale the table by it "
                         "(force_table_scale='fork_force_n'; on the command line --scale-by-force)")
    if "force_rise_ms" in varied or base.get("force_rise_ms", 0.0) != 0.0:
        raise InputError("force_rise_ms is fixed or varied, and a force table shapes the force of every point: "
                         "give the rise in the table, or sweep force_rise_ms without a table")
    return table


def _spec_hash(base, vary, params, horizon_s, force_table=None) -> str:
    spec = {"format": 2, "base": base, "vary": {k: np.asarray(v).tolist() for k, v in vary.items()},
            "params": repr(params), "horizon_s": horizon_s}
    if force_table is not None:          # a sweep under another force table is another sweep
        spec["force_table"] = force_table.spec()
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:16]


# --------------------------------------------------------------------------- sizes and memory

#: Bytes held per grid point while a sweep runs: the result variables (float64), the status (int8)
#: and the map of finished points (bool).
BYTES_PER_POINT = 8 * len(RESULT_VARIABLES) + 1 + 1
#: Solver work space per point of a chunk (its input columns and intermediate arrays). [B]
_BYTES_PER_CHUNK_POINT = 1024
#: A checkpointed sweep saves what it has solved at least this often. [s]
_FLUSH_S = 10.0
#: Batch columns that count things (gears, cones): swept values must be whole.
_INTEGER_COLUMNS = {i.name: i.counts for i in scenario.INPUTS if i.integer}


def _available_memory():
    """Bytes of memory the sweep can still get (MemAvailable, within a cgroup limit), or None if unknown."""
    avail = None
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError, AttributeError):
            return None
    for limit_file in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):  # v2, v1
        try:
            limit = Path(limit_file).read_text(encoding="ascii").strip()
            if limit != "max":
                avail = min(avail, int(limit))
        except (OSError, ValueError):
            pass
    return avail


def _gib(n: float) -> str:
    return f"{n / 2**30:,.1f} GiB" if n >= 2**30 else f"{n / 2**20:,.0f} MiB"


def memory_needed(n_points: int, n_dims: int, chunk_points: int, output_suffix=None) -> int:
    """Bytes a sweep of ``n_points`` needs: results, solver work space and writing. [B]"""
    per = BYTES_PER_POINT
    if output_suffix == ".csv":      # the tidy table: coordinates, results, status as float64 (built twice)
        per += 2 * 8 * (len(RESULT_VARIABLES) + 1 + n_dims)
    elif output_suffix in (".nc", ".zarr"):     # one variable made contiguous at a time
        per += 8
    return n_points * per + chunk_points * _BYTES_PER_CHUNK_POINT


def _check_memory(n_total, n_dims, chunk_points, output_suffix) -> None:
    need = memory_needed(n_total, n_dims, chunk_points, output_suffix)
    avail = _available_memory()
    if avail is not None and need > avail:
        raise InputError(f"the sweep has {n_total:,} points and would need about {_gib(need)} of memory "
                         f"({need // max(n_total, 1)} bytes per point); about {_gib(avail)} is available: "
                         f"sweep fewer points or split the grid into several sweeps")


def _check_chunk_size(chunk_size) -> int:
    shown = chunk_size.item() if isinstance(chunk_size, np.generic) else chunk_size
    if isinstance(chunk_size, (bool, np.bool_)) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise InputError(f"chunk_size = {shown!r}: expected a whole number of grid points >= 1 "
                         f"(default {_CHUNK})")
    return int(chunk_size)


def check_output(output) -> Path:
    """The sweep output ``output`` as a Path, refused unless it is a writable .nc or .csv file name or a
    .zarr store name (a new folder, or a Zarr store it replaces)."""
    from ..io import check_output_path

    path = Path(output)
    if path.suffix == ".zarr":
        return _check_zarr_output(path)
    check_output_path(output, example="sweep.nc")
    if path.suffix not in (".nc", ".csv"):
        raise InputError(f"output '{output}': use a .nc or .csv file name (or a .zarr store)")
    return path


def _is_zarr_store(path: Path) -> bool:
    return any((path / n).is_file() for n in ("zarr.json", ".zgroup", ".zarray"))


def _check_zarr_output(path: Path) -> Path:
    """A .zarr output: the zarr package present, and the name free or a Zarr store (never another folder)."""
    import importlib.util

    if importlib.util.find_spec("zarr") is None:
        raise InputError(f"output '{path}': writing a Zarr store needs the zarr package (pip install zarr); "
                         f"or use a .nc or .csv name")
    if os.path.lexists(path):
        if not path.is_dir():
            raise InputError(f"output '{path}': it exists and is not a folder, so not a Zarr store: remove it "
                             f"or choose another name")
        if any(path.iterdir()) and not _is_zarr_store(path):
            raise InputError(f"output '{path}': it is a folder that is not a Zarr store (it would be replaced): "
                             f"remove it or choose another name")
    parent = path.parent if str(path.parent) else Path(".")
    if parent.exists() and not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"output '{path}': the folder '{parent}' is not writable")
    return path


def checkpoint_for(output) -> Path:
    """The checkpoint folder of a sweep written to ``output``: ``OUTPUT.partial`` beside it.

    A name too long for the file system is shortened (with a hash that keeps it unique).
    """
    from ..io import name_max

    output = Path(output)
    name = output.name + ".partial"
    folder = output.parent if str(output.parent) else Path(".")
    limit = name_max(folder if folder.is_dir() else Path("."))
    if len(os.fsencode(name)) > limit:
        tag = hashlib.sha256(os.fsencode(output.name)).hexdigest()[:8]
        stem = output.name
        while stem and len(os.fsencode(f"{stem}-{tag}.partial")) > limit:
            stem = stem[:-1]
        name = f"{stem}-{tag}.partial"
    return output.with_name(name)


# --------------------------------------------------------------------------- checkpoint folder

def _remove(p: Path) -> None:
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            p.unlink()


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:          # it exists, under another user
        return True
    except (OSError, OverflowError, ValueError):
        return False
    return True


class _Checkpoint:
    """The folder of one sweep's finished chunks, locked while a sweep uses it.

    Each chunk file ``chunk_START_STOP.npz`` holds the results of the grid
    points START..STOP-1 (flat order) and the specification hash of its sweep,
    so a chunk is checked on its own when read: a damaged or foreign chunk is
    removed and its points solved again. ``lock`` holds the process id of the
    sweep using the folder (an advisory ``flock`` where the system has it, so
    a lock left by a process that died never blocks).
    """

    _OURS = ("chunk_", ".chunk_", ".manifest.json.", "manifest.json")

    def __init__(self, folder, spec, meta, tell):
        self.folder = Path(folder)
        self.spec = spec
        self.meta = meta
        self.tell = tell
        self.lock_fd = None
        self.lock_path = self.folder / "lock"

    # ---------------------------------------------------------------- open / close
    def open(self, restart: bool) -> None:
        f = self.folder
        if os.path.lexists(f) and not f.is_dir():
            if restart and (f.is_symlink() or f.is_file()):
                f.unlink()
                self.tell(f"removed the file '{f}' that stood where the checkpoint folder goes")
            else:
                from ..io import file_kind

                what = "file" if f.is_file() or f.is_symlink() else file_kind(os.stat(f).st_mode)
                raise InputError(f"the checkpoint '{f}' is a {what}, not a folder: remove it, or run again "
                                 f"with --restart (in Python: sweep(..., restart=True)) to replace it")
        try:
            f.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise InputError(f"cannot create the checkpoint folder '{f}': {e.strerror or e}") from None
        self._lock()
        try:
            if restart:
                self._discard()
            self._manifest()
        except BaseException:
            self.close(remove=False)
            raise

    def close(self, remove: bool) -> None:
        """Release the lock; with ``remove`` delete the chunks, the manifest and the folder if then empty."""
        if remove:
            self._discard()
        if self.lock_fd is not None:
            with contextlib.suppress(OSError):
                self.lock_path.unlink()
            with contextlib.suppress(OSError):
                os.close(self.lock_fd)
            self.lock_fd = None
        if remove:
            with contextlib.suppress(OSError):
                self.folder.rmdir()          # only when nothing else is left in it

    def _discard(self) -> None:
        for p in self.folder.iterdir():
            if p.name.startswith(self._OURS):
                _remove(p)

    # ---------------------------------------------------------------- lock
    def _holder(self) -> dict:
        try:
            text = self.lock_path.read_text(encoding="utf-8")
            holder = json.loads(text)
            return holder if isinstance(holder, dict) else {}
        except (OSError, ValueError):
            return {}

    def _busy(self, holder: dict):
        pid = holder.get("pid", "unknown")
        host = holder.get("host")
        where = f" on {host}" if host and host != socket.gethostname() else ""
        return InputError(f"another sweep (process {pid}{where}) is using the checkpoint '{self.folder}' for the "
                          f"same output: wait for it to finish or stop it, then run again"
                          + (f" (if no sweep runs on {host}, delete '{self.lock_path}')" if where else ""))

    def _lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - systems without flock
            fcntl = None
        me = json.dumps({"pid": os.getpid(), "host": socket.gethostname()}).encode()
        for _ in range(10):
            if fcntl is not None:
                try:
                    fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
                except OSError as e:
                    raise InputError(f"cannot create the lock file '{self.lock_path}': {e.strerror or e}") from None
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    os.close(fd)
                    raise self._busy(self._holder()) from None
                except OSError:      # no flock on this file system: fall back on the process id
                    os.close(fd)
                    fcntl = None
                    continue
                try:                 # the holder may have removed the file between open and flock
                    same = os.stat(self.lock_path).st_ino == os.fstat(fd).st_ino
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
                os.ftruncate(fd, 0)
                os.write(fd, me)
                self.lock_fd = fd
                return
            try:
                fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                holder = self._holder()
                pid = holder.get("pid")
                here = holder.get("host") in (None, socket.gethostname())
                if isinstance(pid, int) and (not here or _pid_alive(pid)):
                    raise self._busy(holder) from None
                self.tell(f"removed a stale lock of process {pid} (no longer running) from '{self.folder}'")
                with contextlib.suppress(FileNotFoundError):
                    self.lock_path.unlink()
                continue
            except OSError as e:
                raise InputError(f"cannot create the lock file '{self.lock_path}': {e.strerror or e}") from None
            os.write(fd, me)
            self.lock_fd = fd
            return
        raise InputError(f"could not take the lock '{self.lock_path}' of the checkpoint: run again")

    # ---------------------------------------------------------------- manifest
    def _manifest(self) -> None:
        from ..io import atomic_write_text

        m = self.folder / "manifest.json"
        old = None
        if os.path.lexists(m):
            try:
                old = json.loads(m.read_text(encoding="utf-8"))
                if not isinstance(old, dict):
                    raise ValueError
            except (OSError, ValueError):
                self.tell(f"the checkpoint's manifest '{m}' is damaged: it is written again and every chunk "
                          f"is checked on its own", warn=True)
                _remove(m)
                old = None
        if old is not None and old.get("spec") != self.spec:
            self.tell(f"the checkpoint '{self.folder}' belongs to another sweep (other inputs): it is discarded")
            self._discard()
        atomic_write_text(m, json.dumps({"spec": self.spec, **self.meta}))

    # ---------------------------------------------------------------- chunks
    def load(self, n_total, out, status, done, examples) -> None:
        for p in self.folder.glob(".chunk_*"):      # temporary files of a run that was killed
            _remove(p)
        for p in sorted(self.folder.glob("chunk_*")):
            why = self._read(p, n_total, out, status, done, examples)
            if why:
                self.tell(f"checkpoint chunk '{p.name}' is damaged ({why}): its points are solved again", warn=True)
                _remove(p)

    def _read(self, p, n_total, out, status, done, examples):
        from ..status import CONE_STATUS_NAMES as STATUS_NAMES

        try:
            with np.load(p, allow_pickle=False) as z:
                need = {"spec", "start", "stop", "status", "err_index", "err_text", *RESULT_VARIABLES}
                if not need <= set(z.files):
                    return "it is not a chunk of a synchrosim sweep"
                if str(z["spec"]) != self.spec:
                    return "it belongs to another sweep"
                start, stop = int(z["start"]), int(z["stop"])
                if not 0 <= start < stop <= n_total:
                    return "its points lie outside the grid"
                if done[start:stop].any():
                    return "it overlaps another chunk"
                n = stop - start
                data = {k: z[k] for k in RESULT_VARIABLES}
                st = z["status"]
                err_index, err_text = z["err_index"], z["err_text"]
        except Exception:  # noqa: BLE001 - a damaged archive raises many kinds (zip, zlib, EOF, value errors)
            return "it cannot be read: empty, truncated or not a chunk file"
        if any(a.shape != (n,) or a.dtype != np.float64 for a in data.values()) or st.shape != (n,):
            return "its arrays do not have the chunk's size"
        if st.dtype != np.int8 or ((st < 0) | (st >= len(STATUS_NAMES))).any():
            return "its status codes are not valid"
        if err_index.ndim != 1 or err_index.shape != err_text.shape or err_index.dtype.kind != "i" \
                or err_text.dtype.kind != "U":
            return "its messages are not valid"
        for k in RESULT_VARIABLES:
            out[k][start:stop] = data[k]
        status[start:stop] = st
        done[start:stop] = True
        examples.extend(zip(err_index.tolist(), err_text.tolist()))
        return None

    def save(self, start, stop, out, status, examples) -> None:
        from ..io import atomic_path

        ex = sorted(examples)[:5]
        part = self.folder / f"chunk_{start}_{stop}.npz"
        with atomic_path(part, suffix=".npz") as tmp:
            np.savez(tmp, spec=np.array(self.spec), start=np.int64(start), stop=np.int64(stop),
                     status=status[start:stop], err_index=np.array([i for i, _ in ex], dtype=np.int64),
                     err_text=np.array([m for _, m in ex], dtype=str),
                     **{k: out[k][start:stop] for k in RESULT_VARIABLES})


def _jobs(done, n_col, chunk_size):
    """(variant, lo, hi) of the unfinished points, at most ``chunk_size`` points each, in flat order."""
    missing = np.diff(np.concatenate(([0], (~done).view(np.int8), [0])))
    starts, stops = np.flatnonzero(missing == 1), np.flatnonzero(missing == -1)
    for s, e in zip(starts.tolist(), stops.tolist()):
        pos = s
        while pos < e:
            v, lo = divmod(pos, n_col)
            hi = min(lo + chunk_size, n_col, e - v * n_col)
            yield v, lo, hi
            pos = v * n_col + hi


class _Grid:
    """What solving a piece of the grid needs: the parameter set, the axes and the fixed inputs.

    Flat order is (parameter dims..., column dims...): point ``v * n_col + i`` is column point ``i`` of
    parameter variant ``v``. Small enough to send with every piece a cluster solves.
    """

    def __init__(self, params, kinds, values, par_dims, col_dims, fixed, horizon_s, table):
        self.params, self.fixed, self.horizon_s, self.table = params, fixed, horizon_s, table
        self.par = [(kinds[k][1], kinds[k][2], kinds[k][3], values[k]) for k in par_dims]
        self.col = [(kinds[k][1], values[k]) for k in col_dims]
        self.par_shape = tuple(values[k].size for k in par_dims)
        self.col_shape = tuple(values[k].size for k in col_dims)
        self.n_col = math.prod(self.col_shape)
        self._cache = {}

    def __getstate__(self):
        return {**self.__dict__, "_cache": {}}

    def variant(self, v) -> ParameterSet:
        """The parameter set of variant ``v`` (the last one is kept: the flat order runs through each)."""
        if v not in self._cache:
            self._cache.clear()
            ps = self.params
            for (section, key, field, vals), idx in zip(self.par, np.unravel_index(v, self.par_shape)
                                                        if self.par else ()):
                ps = _param_variant(ps, section, key, field, vals[int(idx)])
            self._cache[v] = ps
        return self._cache[v]

    def solve(self, v, lo, hi) -> dict:
        """:func:`solve_arrays` of column points ``lo..hi-1`` of variant ``v``."""
        idx = np.unravel_index(np.arange(lo, hi), self.col_shape) if self.col else ()
        # an input the grid does not vary is one number for the whole chunk (the solver fills it)
        cols = {k: (float(self.fixed[k]) if self.col else np.full(hi - lo, self.fixed[k])) for k in INPUT_COLUMNS}
        for d, (column, vals) in enumerate(self.col):
            cols[column] = vals[idx[d]]
        return solve_arrays(cols, horizon_s=self.horizon_s, params=self.variant(v), force_table=self.table)


def _tasks(jobs, n_col, points):
    """The jobs grouped into pieces of consecutive points, at most ``points`` each (a list of jobs each)."""
    task, size, stop = [], 0, None
    for v, lo, hi in jobs:
        start = v * n_col + lo
        if task and (start != stop or size + hi - lo > points):
            yield task
            task, size = [], 0
        task.append((v, lo, hi))
        size += hi - lo
        stop = v * n_col + hi
    if task:
        yield task


def _solve_task(grid, jobs):
    """On a worker: solve the jobs of one piece; ``(start, stop, results, status, examples)`` of it."""
    start = jobs[0][0] * grid.n_col + jobs[0][1]
    res, st, examples = {k: [] for k in RESULT_VARIABLES}, [], []
    for v, lo, hi in jobs:
        r = grid.solve(v, lo, hi)
        first = v * grid.n_col + lo
        for k in RESULT_VARIABLES:
            res[k].append(r[k])
        st.append(r["status"])
        bad = np.flatnonzero(r["status"] == 3)
        examples.extend((first + int(i), f"point {first + int(i)}: {r['error'][i]}") for i in bad[:5])
        examples = sorted(examples)[:5]
    stop = jobs[-1][0] * grid.n_col + jobs[-1][2]
    return start, stop, {k: np.concatenate(a) for k, a in res.items()}, np.concatenate(st), examples


def _on_cluster(client, grid, done, n_todo, chunk_size, out, status, examples, ck, bar) -> None:
    """Solve the unfinished points on ``client``'s workers, each piece stored (and checkpointed) as it
    arrives. Pieces of at most ``chunk_size`` points, at least four per worker."""
    from ..cluster import stream_chunks, workers_of

    points = min(chunk_size, max(1, -(-n_todo // (4 * workers_of(client)))))
    tasks = _tasks(_jobs(done, grid.n_col, points), grid.n_col, points)
    for _, (start, stop, res, st, msgs) in stream_chunks(_solve_task, tasks, client, shared=grid):
        for k in RESULT_VARIABLES:
            out[k][start:stop] = res[k]
        status[start:stop] = st
        done[start:stop] = True
        examples.extend(msgs)
        if len(examples) > 64:
            examples[:] = sorted(examples)[:5]
        if ck is not None:
            ck.save(start, stop, out, status, msgs)
        if bar is not None:
            bar.update(stop - start)


def sweep(base=None, vary=None, *, params=None, horizon_s=10.0, progress=None, checkpoint=None,
          chunk_size=_CHUNK, restart=False, output=None, notes=None, force_table=None, force_table_scale=None,
          client=None):
    """Solve a grid of shifts; return an xarray Dataset labelled by the varied inputs.

    Parameters
    ----------
    base : dict, optional
        Fixed scenario inputs, by batch column name (``shift_from``,
        ``engine_rpm`` [rpm], ``fork_force_n`` [N], ...); the parameter set's
        scenario fills the rest.
    vary : dict
        ``{name: values}``. A name is a batch column (values in its unit:
        rpm, N, ms, mm) or a synchronizer or vehicle parameter, as ``key`` or
        ``section.key`` (values in the unit of the parameter files, e.g.
        ``cone_angle`` in deg). The grid is the Cartesian product, in order.
        Gears (``shift_from``, ``shift_to``) and ``n_cones`` take whole values only.
    params : str, path or ParameterSet, optional
    horizon_s : float
        Longest time simulated. [s]
    progress : bool, optional
        Show a progress bar (default: when the sweep has more than 4 chunks).
        A resumed sweep's bar starts at the points read from the checkpoint.
    checkpoint : path, optional
        Folder for finished chunks; an interrupted sweep with the same
        specification resumes from it. A damaged chunk is solved again (with a
        warning); a checkpoint of another sweep is discarded. While a sweep
        runs the folder is locked: a second sweep on it is refused. The folder
        is removed when the sweep completes (after ``output`` is written).
    chunk_size : int
        Grid points per chunk (solved together, and the most points per
        checkpoint file). A whole number >= 1.
    restart : bool
        Discard what ``checkpoint`` holds and solve every point.
    output : path, optional
        Also write the result (``.nc``, ``.csv`` or ``.zarr``, see :func:`write_sweep`),
        before the checkpoint is removed: an interrupted write keeps it.
    notes : callable, optional
        Called with each message about the checkpoint (resumed points, damaged
        chunks); by default damage is reported as a warning.
    force_table, force_table_scale : optional
        One fork-force table for every grid point, as
        :func:`synchrosim.solve_batch` takes it: in newtons (then
        ``fork_force_n`` is neither fixed nor varied), or with
        ``force_table_scale="fork_force_n"`` fractions [-] of each point's
        ``fork_force_n``. ``force_rise_ms`` (a ramp, which may be varied
        without a table) must then stay 0. The table is part of the
        checkpoint's specification.
    client : dask.distributed.Client, optional
        Solve the chunks on the cluster's workers (:mod:`synchrosim.cluster`;
        on the command line ``--dask local:N`` or ``--scheduler ADDRESS``).
        The grid is cut into pieces of at most ``chunk_size`` points, at
        least four per worker; each finished piece goes into the checkpoint
        as it arrives (so an interrupted cluster sweep resumes like a local
        one, on a cluster or not), and a piece whose worker is lost is solved
        again on another. The result is the same, bit for bit, as without a
        cluster: every point is solved on its own.

    Returns
    -------
    xarray.Dataset
        Data variables :data:`RESULT_VARIABLES` and ``status`` (int8 codes,
        names in its ``flag_meanings`` attribute), dimensions in the order of
        ``vary``. ``attrs["n_invalid"]`` counts invalid points and
        ``attrs["invalid_examples"]`` quotes a few messages.

    A sweep that would not fit in the available memory is refused before it
    starts, naming the size it needs (:func:`memory_needed`).

    Examples
    --------
    >>> ds = sweep({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000},
    ...            {"fork_force_n": [1000, 2000], "delta_rpm": [100, 500]})
    >>> ds["t_sync_s"].sel(fork_force_n=2000, delta_rpm=100).item() < 0.01
    True
    """
    import xarray as xr

    def tell(message, warn=False):
        if notes is not None:
            notes(message)
        elif warn:
            warnings.warn(message, stacklevel=3)

    params = load_params(params)
    horizon_s = check_scalar("horizon_s", horizon_s, lo=0.0, lo_open=True, unit="s")
    chunk_size = _check_chunk_size(chunk_size)
    if client is not None:
        from ..cluster import check_client

        check_client(client)
    if output is not None:
        output = check_output(output)
    if not vary:
        raise InputError("vary must name at least one input to sweep, e.g. {'fork_force_n': [0, 1500, 3000]}")
    base = dict(base or {})
    for k in base:
        if k not in INPUT_COLUMNS:
            raise InputError(f"unknown scenario input '{k}': {nearest_key(k, INPUT_COLUMNS)}")
        try:
            base[k] = float(base[k])
        except (TypeError, ValueError):
            raise InputError(f"{k} = {base[k]!r} is not a number") from None
    names = list(vary)
    values = {}
    for k in names:
        try:
            v = np.asarray(vary[k], dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError(f"vary['{k}'] must hold numbers, got {vary[k]!r}") from None
        if v.size == 0:
            raise InputError(f"vary['{k}'] has no values")
        values[k] = v
    kinds = {k: _resolve(k) for k in names}
    for k in names:
        if kinds[k][0] == "param" and kinds[k][1] == "vehicle":
            unused = _unused_vehicle_keys(params.vehicle)
            if kinds[k][2] in unused:
                raise InputError(f"vehicle.{kinds[k][2]} has no effect on a shift with "
                                 f"car_terms = '{params.vehicle.car_terms}'"
                                 + (" (set car_terms = 'derived' to use the physical car quantities)"
                                    if params.vehicle.car_terms == "published" else ""))
    for k in names:
        kind = kinds[k]
        whole = (_INTEGER_COLUMNS.get(kind[1]) if kind[0] == "column"
                 else ("a whole number" if kind[3].kind == "int" else None))
        if whole:
            v = values[k]
            bad = v[~(np.isfinite(v) & (v == np.round(v)))]
            if bad.size:
                listed = ", ".join(f"{x:g}" for x in bad[:5].tolist()) + (f" and {bad.size - 5} more"
                                                                          if bad.size > 5 else "")
                raise InputError(f"'{k}' takes whole values only (it is {whole}); not whole: {listed}")
    cols_seen = {}
    for k in names:
        if kinds[k][0] == "column":
            col = kinds[k][1]
            if col in base:
                raise InputError(f"'{k}' is both fixed in base and varied")
            if col in cols_seen:
                raise InputError(f"'{k}' and '{cols_seen[col]}' vary the same input")
            cols_seen[col] = k
    col_dims = [k for k in names if kinds[k][0] == "column"]
    par_dims = [k for k in names if kinds[k][0] == "param"]
    shape = tuple(values[k].size for k in names)
    n_total = math.prod(shape)
    col_shape = tuple(values[k].size for k in col_dims)
    n_col = math.prod(col_shape)
    _check_memory(n_total, len(names), min(chunk_size, n_col), output.suffix if output is not None else None)
    defaults = scenario.defaults(params)
    fixed = {k: float(base.get(k, defaults[k])) for k in INPUT_COLUMNS}
    table = _sweep_table(force_table, force_table_scale, base, cols_seen)

    # every parameter value is checked before the work; the variants are made when needed
    for k in par_dims:
        _, section, key, field = kinds[k]
        for x in values[k]:
            _param_variant(params, section, key, field, x)
    grid = _Grid(params, kinds, values, par_dims, col_dims, fixed, horizon_s, table)

    spec = _spec_hash(fixed, values, params, horizon_s, table)
    out = {k: np.empty(n_total) for k in RESULT_VARIABLES}
    status = np.empty(n_total, dtype=np.int8)
    done = np.zeros(n_total, dtype=bool)
    examples = []                       # (flat index, message) of invalid points, the first few kept
    ck = None
    if checkpoint is not None:
        ck = _Checkpoint(checkpoint, spec, {"shape": list(shape), "names": names}, tell)
        ck.open(restart)
    try:
        if ck is not None:
            ck.load(n_total, out, status, done, examples)
        n_done = int(np.count_nonzero(done))
        if n_done:
            tell(f"resuming: {n_done:,} of {n_total:,} point(s) read from the checkpoint '{ck.folder}'")
        jobs = _jobs(done, n_col, chunk_size)          # made as needed: a parameter grid has one per point
        head = list(itertools.islice(jobs, 5))
        jobs = itertools.chain(head, jobs)
        show = progress if progress is not None else len(head) > 4
        bar = None
        if show:
            from tqdm import tqdm

            bar = tqdm(total=n_total, initial=n_done, unit="pt", desc="sweep", unit_scale=True, leave=False)
        buf = {"start": None, "stop": None, "examples": [], "saved": time.monotonic()}

        def flush():
            if ck is not None and buf["start"] is not None:
                ck.save(buf["start"], buf["stop"], out, status, buf["examples"])
            buf.update(start=None, stop=None, examples=[], saved=time.monotonic())

        try:
            if client is not None:      # the chunks on the cluster's workers, stored as they arrive
                jobs = ()
                _on_cluster(client, grid, done, n_total - n_done, chunk_size, out, status, examples, ck, bar)
            for v, lo, hi in jobs:
                start, stop = v * n_col + lo, v * n_col + hi
                if buf["start"] is not None and start != buf["stop"]:
                    flush()
                res = grid.solve(v, lo, hi)
                for k in RESULT_VARIABLES:
                    out[k][start:stop] = res[k]
                status[start:stop] = res["status"]
                bad = np.flatnonzero(res["status"] == 3)
                msgs = [(start + int(i), f"point {start + int(i)}: {res['error'][i]}") for i in bad[:5]]
                examples.extend(msgs)
                if len(examples) > 64:
                    examples[:] = sorted(examples)[:5]
                buf["examples"] = sorted(buf["examples"] + msgs)[:5]
                if buf["start"] is None:
                    buf["start"] = start
                buf["stop"] = stop
                if buf["stop"] - buf["start"] >= chunk_size or time.monotonic() - buf["saved"] >= _FLUSH_S:
                    flush()
                if bar is not None:
                    bar.update(hi - lo)
            if output is not None:
                flush()                 # all of it in the checkpoint before the output is written
        except KeyboardInterrupt:
            flush()                     # keep what was solved since the last chunk file
            raise
        finally:
            if bar is not None:
                bar.close()

        ds = _dataset(xr, names, par_dims, col_dims, values, kinds, out, status)
        ds.attrs.update({
            "title": "synchrosim sweep",
            "parameter_set": params.name,
            "horizon_s": float(horizon_s),
            "fixed_inputs": json.dumps({k: fixed[k] for k in INPUT_COLUMNS if k not in cols_seen}),
            "force_table": json.dumps(table.spec()) if table is not None else "none",
            "n_invalid": int(np.count_nonzero(status == 3)),
            "invalid_examples": "; ".join(m for _, m in sorted(examples)[:5]),
        })
        if output is not None:
            write_sweep(ds, output)
    except BaseException:
        if ck is not None:
            ck.close(remove=False)
        raise
    if ck is not None:
        ck.close(remove=True)
    return ds


def _dataset(xr, names, par_dims, col_dims, values, kinds, out, status):
    # flat order is (parameter dims..., column dims...); reorder to the order of `vary`
    flat_dims = par_dims + col_dims
    flat_shape = tuple(values[k].size for k in flat_dims)
    perm = [flat_dims.index(k) for k in names]

    def shaped(a):
        return np.transpose(a.reshape(flat_shape), perm)

    from ..status import CONE_STATUS_NAMES as STATUS_NAMES

    data = {k: (names, shaped(out[k]), {"units": u}) for k, u in RESULT_VARIABLES.items()}
    data["status"] = (names, shaped(status), {
        "flag_values": np.arange(len(STATUS_NAMES), dtype=np.int8),
        "flag_meanings": " ".join(STATUS_NAMES)})
    coords = {}
    for k in names:
        kind = kinds[k]
        unit = UNITS[kind[1]] if kind[0] == "column" else kind[3].display_unit
        coords[k] = (k, values[k], {"units": unit or "1"})
    return xr.Dataset(data, coords=coords)


def sweep_to_frame(ds):
    """Tidy DataFrame of a sweep: one row per grid point, status as names."""
    import pandas as pd

    from ..status import CONE_STATUS_NAMES as STATUS_NAMES

    frame = ds.to_dataframe().reset_index()
    frame["status"] = pd.Categorical.from_codes(frame["status"].to_numpy(), categories=list(STATUS_NAMES))
    return frame


#: Elements per chunk of each variable of a Zarr store (8 MiB of float64).
ZARR_CHUNK_ELEMENTS = 2**20


def zarr_chunks(shape, elements=ZARR_CHUNK_ELEMENTS) -> tuple:
    """Chunk shape of a Zarr variable of ``shape``: whole trailing dimensions, the leading ones cut, about
    ``elements`` elements a chunk.

    >>> zarr_chunks((10, 3000, 1000))
    (1, 1048, 1000)
    """
    chunks = []
    room = max(1, int(elements))
    for n in reversed(shape):
        c = max(1, min(int(n), room))
        chunks.append(c)
        room = max(1, room // c)
    return tuple(reversed(chunks))


def _write_zarr(ds, path: Path) -> None:
    """Write ``ds`` as a Zarr store at ``path``, atomically: into a hidden folder beside it, then renamed
    onto it (a store already there is moved aside first and removed after)."""
    import tempfile

    folder = path.parent if str(path.parent) else Path(".")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder))
    except OSError as e:
        raise InputError(f"cannot write '{path}': {e.strerror or e}") from None
    old = None
    try:
        encoding = {k: {"chunks": zarr_chunks(ds[k].shape, ZARR_CHUNK_ELEMENTS)} for k in ds.data_vars}
        with warnings.catch_warnings():     # every chunk written, NaN-only ones too: read back to the bit
            warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
            ds.to_zarr(tmp / "store", mode="w", encoding=encoding, consolidated=True, write_empty_chunks=True)
        if os.path.lexists(path):
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=folder))
            os.replace(path, old / "store")
        os.replace(tmp / "store", path)
    except OSError as e:
        if old is not None and not os.path.lexists(path) and os.path.lexists(old / "store"):
            os.replace(old / "store", path)          # put the earlier store back
        raise InputError(f"cannot write '{path}': {e.strerror or e}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def write_sweep(ds, path) -> None:
    """Write a sweep atomically: ``.nc`` (NetCDF4 via h5netcdf), ``.csv`` (tidy) or ``.zarr`` (a Zarr
    store, for results too large for one file: each variable in chunks of :func:`zarr_chunks`, consolidated
    metadata; read it with ``xarray.open_zarr``).

    ``path`` names a file (a link is written through; a folder or device is
    refused), see :mod:`synchrosim.io`; a ``.zarr`` store is a folder, written
    beside and renamed into place.
    """
    from ..io import atomic_path, atomic_to_csv

    path = check_output(path)
    if path.suffix == ".zarr":
        _write_zarr(ds, path)
    elif path.suffix == ".nc":
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
    else:
        atomic_to_csv(sweep_to_frame(ds), path)


