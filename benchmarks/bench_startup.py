"""Start-up times of synchrosim's one-shot commands, against their targets and the baseline commit.

Run from the repository root::

    .venv/bin/python benchmarks/bench_startup.py [--runs 5] [--baseline a64b208] [--json out.json]

What is measured
----------------
Each case runs in fresh processes with warm caches: the bytecode caches (in
a private ``PYTHONPYCACHEPREFIX`` folder, so that the bytecode is cached even
where ``PYTHONDONTWRITEBYTECODE`` is set) and numba's kernel caches are filled
by one untimed run first; then ``--runs`` timed runs give the median
(and the spread, min-max).

1. ``synchrosim --help``, the whole process (wall clock). Target: 0.1 s.
2. ``synchrosim shift --force 1500``, the whole process. Target: 0.3 s.
3. ``python -c "import synchrosim; synchrosim.simulate_shift(1, 2, engine_rpm=9000,
   delta_rpm=500, fork_force_n=1500)"``, the whole process. Target: 0.3 s
   (that of ``shift``: the issue asks that the first ``simulate_shift`` in a
   process answer at once too).
4. The first ``solve_batch`` of 1,000 constant-force rows in a fresh process
   after ``import synchrosim`` (timed inside the process, so that it counts
   the imports and kernel loading the call itself triggers). Target: 0.3 s.

The same commands run against the baseline commit (default ``a64b208``),
extracted with ``git archive <commit> src`` into a folder under the system's
temporary directory (kept between runs, so that its numba cache stays warm)
and put first on ``PYTHONPATH``; the current tree runs the same way from
``src``. The last column is baseline / current. The machine's load changes
the absolute numbers (2 shared cores); the ratio is measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable

CLI = "import sys; from synchrosim.cli.main import main; sys.argv[0] = 'synchrosim'; sys.exit(main())"
SHIFT = ("import synchrosim; synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, "
         "fork_force_n=1500)")
FIRST_BATCH = """
import time
import numpy as np
import synchrosim
rng = np.random.default_rng(0)
n = 1000
cases = {"shift_from": np.full(n, 1), "shift_to": np.full(n, 2), "engine_rpm": rng.uniform(3000, 9000, n),
         "delta_rpm": rng.uniform(50, 800, n), "fork_force_n": rng.uniform(500, 3000, n)}
t0 = time.perf_counter()
synchrosim.solve_batch(cases)
print(time.perf_counter() - t0)
"""

#: The same first call with pandas imported before the clock starts: what the call itself costs.
FIRST_BATCH_PANDAS = FIRST_BATCH.replace("import synchrosim\n", "import synchrosim\nimport pandas\n", 1)
#: pandas's own import, in a fresh process.
PANDAS = "import time; t0 = time.perf_counter(); import pandas; print(time.perf_counter() - t0)"

#: (label, python arguments, target [s] or None, timed inside the process)
CASES = [
    ("synchrosim --help", ["-c", CLI, "--help"], 0.1, False),
    ("synchrosim shift --force 1500", ["-c", CLI, "shift", "--force", "1500"], 0.3, False),
    ("import synchrosim; simulate_shift(...)", ["-c", SHIFT], 0.3, False),
    ("first solve_batch, 1000 rows", ["-c", FIRST_BATCH], 0.3, True),
    ("  the same, pandas already imported", ["-c", FIRST_BATCH_PANDAS], None, True),
    ("  import pandas alone", ["-c", PANDAS], None, True),
]


def baseline_tree(commit: str) -> Path:
    """The ``src`` folder of ``commit``, extracted once into the temporary directory."""
    where = Path(tempfile.gettempdir()) / f"synchrosim_baseline_{commit}"
    src = where / "src"
    if not (src / "synchrosim" / "__init__.py").exists():
        where.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "src"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
    return src


def run_once(src: Path, args: list, inside: bool, env: dict) -> float:
    """Seconds of one fresh process (or of the call it times itself)."""
    t0 = time.perf_counter()
    out = subprocess.run([PYTHON, *args], env={**env, "PYTHONPATH": str(src)}, cwd=str(src.parent),
                         capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise RuntimeError(f"{args!r} failed under {src}:\n{out.stderr[-2000:]}")
    return float(out.stdout.strip().splitlines()[-1]) if inside else wall


def measure(src: Path, runs: int, env: dict) -> dict:
    res = {}
    for label, args, _, inside in CASES:
        run_once(src, args, inside, env)                     # warm-up: bytecode and numba caches
        times = [run_once(src, args, inside, env) for _ in range(runs)]
        res[label] = {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times)}
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--runs", type=int, default=5, help="timed runs per case (default 5)")
    ap.add_argument("--baseline", default="a64b208", help="baseline commit (default a64b208)")
    ap.add_argument("--json", help="also write the numbers to this file")
    a = ap.parse_args(argv)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", "PYTHONPATH")}
    env["PYTHONPYCACHEPREFIX"] = str(Path(tempfile.gettempdir()) / "synchrosim_bench_startup_pyc")
    base_src = baseline_tree(a.baseline)
    now = measure(ROOT / "src", a.runs, env)
    base = measure(base_src, a.runs, env)
    print(f"start-up, fresh processes, warm caches, median of {a.runs} runs (min-max) [s]")
    print(f"{'case':<40} {'now':>7} {'range':>13} {'target':>7} {'met':>4} {a.baseline:>8} {'ratio':>6}")
    for label, _, target, _ in CASES:
        n, b = now[label], base[label]
        rng = f"{n['min_s']:.3f}-{n['max_s']:.3f}"
        met = "" if target is None else ("yes" if n["median_s"] <= target else "NO")
        shown = "" if target is None else f"{target:.2f}"
        print(f"{label:<40} {n['median_s']:7.3f} {rng:>13} {shown:>7} {met:>4} {b['median_s']:8.3f} "
              f"{b['median_s'] / n['median_s']:5.1f}x")
    if a.json:
        Path(a.json).write_text(json.dumps({"runs": a.runs, "baseline": a.baseline, "now": now, "base": base,
                                            "targets_s": {c[0]: c[2] for c in CASES}}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
