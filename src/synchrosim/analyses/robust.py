"""Tolerances and Monte Carlo (issue 14): scenario inputs and synchronizer and vehicle parameters drawn
from distributions, the shifts solved in one batch, the distribution of every result and the probability
that each design check fails.

A varied input is one of :data:`synchrosim.scenario.INPUTS`' numeric columns (``mu_cone``,
``cone_diameter_mm``, ``fork_force_n``, ``engine_rpm``, ``delta_rpm``, ``force_rise_ms``, the table
:data:`VARIABLE`) or a parameter of the set (:data:`PARAMETERS`: ``cone_angle_deg``, ``flank_angle_deg``,
``mu_flank``, ``mu_fork``, ``cone_width_mm``, ``sleeve_diameter_mm``, ``generatrix_half_length_mm``, the
engine's inertia and drag, the car's published terms on the hub), with a distribution written as
``KIND:ARGS`` in the input's own unit:

- ``normal:MEAN:SD``; ``truncnorm:MEAN:SD:LOW:HIGH``; ``uniform:LOW:HIGH``;
  ``triangular:LOW:MODE:HIGH``; ``file:PATH.csv[:COLUMN]`` (samples, resampled with replacement).

Sampling is plain (numpy's PCG64 with the seed) or quasi-random (scipy.stats.qmc: scrambled Sobol' or
Latin hypercube, seeded), each input through its distribution's inverse CDF.

A varied parameter is not a column of :func:`synchrosim.solve_batch`: each sample's value goes into a copy
of the set whose field holds one value per row (:func:`row_params`), which the exact solvers take as they
take the scenario's columns (the same closed form per row as :func:`synchrosim.simulate_shift` on
``params.replace(...)``), and which the checks read.

The checks judged per sample are those of :func:`synchrosim.analyses.design_checks.design_checks` that a
sample changes: ``self_locking`` (Eq. 5), ``blocking_safety`` (Eq. 6), ``full_engagement``
(Eq. 7) and ``specific_power`` (Eq. 20 against ``design.specific_power_max``), and the shift's status
(``synchronizes``). ``model="engagement"`` runs the whole engagement instead and judges its outcomes
(:data:`ENGAGEMENT_FAILURES`); ``loads=True`` adds the cone loads and temperatures, and ``material`` the
per-shift checks of its limits (:data:`MATERIAL_CHECKS`). A failure probability comes with its 95 % Wilson
score interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

__all__ = ["Distribution", "parse_distribution", "sample_inputs", "monte_carlo", "MonteCarloResult",
           "wilson_interval", "sensitivity", "plot_tornado", "row_params", "RESULTS", "SENSITIVITY_RESULTS",
           "VARIABLE", "PARAMETERS", "UNITS", "ENGAGEMENT_RESULTS", "ENGAGEMENT_FAILURES", "MATERIAL_CHECKS"]

#: The inputs a tolerance may be put on, and their units.
VARIABLE = {"mu_cone": "-", "cone_diameter_mm": "mm", "fork_force_n": "N", "engine_rpm": "rpm", "delta_rpm": "rpm",
            "force_rise_ms": "ms"}
#: The parameters of the set that take a tolerance: name (with its display unit) -> (section, field, unit).
#: The car's terms are Table 3's published ones on the hub (``vehicle.car_terms = "published"``).
PARAMETERS = {
    "cone_angle_deg": ("synchronizer", "cone_angle", "deg"),
    "flank_angle_deg": ("synchronizer", "flank_angle", "deg"),
    "mu_flank": ("synchronizer", "mu_flank", "-"),
    "mu_fork": ("synchronizer", "mu_fork", "-"),
    "cone_width_mm": ("synchronizer", "cone_width", "mm"),
    "sleeve_diameter_mm": ("synchronizer", "sleeve_diameter", "mm"),
    "generatrix_half_length_mm": ("synchronizer", "generatrix_half_length", "mm"),
    "engine_inertia_kg_m2": ("vehicle", "engine_inertia", "kg*m^2"),
    "engine_coulomb_drag_nm": ("vehicle", "engine_coulomb_drag", "N*m"),
    "engine_viscous_drag_nms": ("vehicle", "engine_viscous_drag", "N*m*s"),
    "car_reflected_inertia_kg_m2": ("vehicle", "car_reflected_inertia", "kg*m^2"),
    "car_drag_quadratic_nms2": ("vehicle", "car_drag_quadratic", "N*m*s^2"),
    "car_drag_linear_nms": ("vehicle", "car_drag_linear", "N*m*s"),
    "car_drag_constant_nm": ("vehicle", "car_drag_constant", "N*m"),
}
#: Every name that takes a tolerance and its unit.
UNITS = {**VARIABLE, **{k: v[2] for k, v in PARAMETERS.items()}}
#: Display unit -> SI factor of the parameters (the others are SI already).
_SI = {"deg": math.pi / 180.0, "mm": 1e-3}
#: The results whose distributions are reported (solve_batch's columns).
RESULTS = ("t_sync_s", "cone_friction_energy_j", "energy_dissipated_j", "specific_power_w_mm2",
           "cone_specific_power_w_mm2", "engine_rpm_min")
#: The whole engagement's results (solve_batch(model="engagement")'s numeric columns).
ENGAGEMENT_RESULTS = ("t_sync_s", "t_engaged_s", "t_end_s", "dog_impacts", "dog_impulse_n_s", "residual_slip_rpm",
                      "fork_work_j", "cone_friction_energy_j", "chamfer_friction_energy_j", "impact_loss_energy_j",
                      "energy_residual_j")
#: The whole engagement's failure modes: ``engages`` fails unless the sleeve engages; each other one is
#: the probability of that outcome.
ENGAGEMENT_FAILURES = ("engages", "clash", "hang_up", "not_engaged_within_horizon", "never_synchronizes")
#: The material limits judged per sample: check -> (load column, the material's limit, its SI -> column
#: factor). The ring's bulk temperature limit is a duty cycle's (design_checks' ``ring_temperature``), not
#: one shift's, and is not judged here.
MATERIAL_CHECKS = {"cone_pressure": ("max_cone_pressure_mpa", "max_pressure", 1e-6),
                   "friction_energy_per_area": ("friction_energy_per_area_j_mm2", "max_specific_energy", 1e-6),
                   "surface_temperature": ("peak_surface_temperature_c", "max_surface_temperature", 1.0)}
KINDS = {"normal": 2, "truncnorm": 4, "uniform": 2, "triangular": 3}


@dataclass(frozen=True)
class Distribution:
    """One input's distribution: ``kind`` and its numbers (in the input's unit), or ``samples``."""

    name: str
    kind: str
    args: tuple = ()
    samples: np.ndarray = field(default=None, repr=False, compare=False)

    def ppf(self, u):
        """The inverse CDF at u in (0, 1) (array)."""
        from scipy import stats

        u = np.asarray(u, dtype=float)
        a = self.args
        if self.kind == "normal":
            return stats.norm.ppf(u, loc=a[0], scale=a[1])
        if self.kind == "truncnorm":
            lo, hi = (a[2] - a[0]) / a[1], (a[3] - a[0]) / a[1]
            return stats.truncnorm.ppf(u, lo, hi, loc=a[0], scale=a[1])
        if self.kind == "uniform":
            return a[0] + u * (a[1] - a[0])
        if self.kind == "triangular":
            c = (a[1] - a[0]) / (a[2] - a[0]) if a[2] > a[0] else 0.5
            return stats.triang.ppf(u, c, loc=a[0], scale=a[2] - a[0])
        # samples from a file: the empirical distribution (resampling with replacement)
        idx = np.minimum((u * self.samples.size).astype(np.int64), self.samples.size - 1)
        return self.samples[idx]

    def describe(self) -> str:
        if self.kind == "file":
            return f"{self.samples.size} samples from a file"
        unit = UNITS[self.name]
        return f"{self.kind}({', '.join(f'{x:g}' for x in self.args)})" + ("" if unit == "-" else f" {unit}")


def parse_distribution(text: str) -> Distribution:
    """``NAME=KIND:ARGS`` (see the module docstring) as a :class:`Distribution`, or an InputError.

    >>> parse_distribution("mu_cone=normal:0.10:0.01").args
    (0.1, 0.01)
    """
    name, sep, spec = str(text).partition("=")
    name = name.strip()
    if not sep or not spec.strip():
        raise InputError(f"--vary {text!r}: give NAME=KIND:ARGS, e.g. mu_cone=normal:0.10:0.01")
    if name not in UNITS:
        from ..errors import nearest_key

        raise InputError(f"--vary {name!r} is not an input that takes a tolerance; {nearest_key(name, UNITS)}")
    kind, _, rest = spec.strip().partition(":")
    if kind == "file":
        path, _, column = rest.rpartition(":") if rest.count(":") and not rest.endswith(".csv") else (rest, "", "")
        return _from_file(name, path or rest, column or name)
    if kind not in KINDS:
        raise InputError(f"--vary {name}={spec}: unknown distribution {kind!r}; choose one of: "
                         f"{', '.join(KINDS)}, file")
    try:
        args = tuple(float(x) for x in rest.split(":")) if rest else ()
    except ValueError:
        raise InputError(f"--vary {name}={spec}: the numbers after {kind}: must be numbers") from None
    if len(args) != KINDS[kind] or not all(math.isfinite(x) for x in args):
        raise InputError(f"--vary {name}={spec}: {kind} takes {KINDS[kind]} finite numbers "
                         f"({_signature(kind)})" + ("" if UNITS[name] == "-" else f" in {UNITS[name]}"))
    if kind in ("normal", "truncnorm") and not args[1] > 0:
        raise InputError(f"--vary {name}={spec}: the standard deviation {args[1]:g} must be > 0")
    if kind == "truncnorm" and not args[2] < args[3]:
        raise InputError(f"--vary {name}={spec}: the lower bound {args[2]:g} must be below the upper {args[3]:g}")
    if kind == "uniform" and not args[0] < args[1]:
        raise InputError(f"--vary {name}={spec}: the lower bound {args[0]:g} must be below the upper {args[1]:g}")
    if kind == "triangular" and not (args[0] <= args[1] <= args[2] and args[0] < args[2]):
        raise InputError(f"--vary {name}={spec}: triangular needs LOW <= MODE <= HIGH with LOW < HIGH")
    return Distribution(name, kind, args)


def _signature(kind):
    return {"normal": "MEAN:SD", "truncnorm": "MEAN:SD:LOW:HIGH", "uniform": "LOW:HIGH",
            "triangular": "LOW:MODE:HIGH"}[kind]


def _from_file(name, path, column):
    from ..tables import read_csv_strict

    df = read_csv_strict(path, what="samples file")
    if column not in df.columns:
        raise InputError(f"--vary {name}=file:{path}: no column {column!r}; it has {', '.join(map(str, df.columns))}")
    v = np.asarray(df[column], dtype=float)
    if v.size == 0 or not np.all(np.isfinite(v)):
        raise InputError(f"--vary {name}=file:{path}: column {column!r} must hold finite numbers (at least one)")
    return Distribution(name, "file", (), np.sort(v))


def sample_inputs(dists, n, seed=0, method="random") -> dict:
    """``n`` samples of each distribution: {name: array}. ``method``: ``random`` (numpy PCG64), ``sobol``
    (scrambled Sobol', scipy.stats.qmc; n a power of 2 is balanced) or ``lhs`` (Latin hypercube)."""
    from scipy.stats import qmc

    n = int(n)
    if not 1 <= n <= 10_000_000:
        raise InputError(f"n = {n} samples is outside the allowed range [1, 10000000]")
    d = len(dists)
    if method == "random":
        u = np.random.default_rng(seed).random((n, d))
    elif method == "sobol":
        import warnings

        with warnings.catch_warnings():      # n not a power of 2: fine, only less balanced (docs/robust.md)
            warnings.simplefilter("ignore", UserWarning)
            u = qmc.Sobol(d, scramble=True, seed=seed).random(n)
    elif method == "lhs":
        u = qmc.LatinHypercube(d, seed=seed).random(n)
    else:
        raise InputError(f"sampling = {method!r}; choose one of: random, sobol, lhs")
    u = np.clip(u, 1e-12, 1.0 - 1e-12)
    return {dist.name: dist.ppf(u[:, k]) for k, dist in enumerate(dists)}


def wilson_interval(k, n, z=1.959963984540054):
    """The Wilson score interval of a proportion k / n (95 % by default): (low, high)."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # at k = 0 or k = n the bound is exactly 0 or 1 (the rounding of centre - half is not)
    return (0.0 if k == 0 else max(0.0, centre - half), 1.0 if k == n else min(1.0, centre + half))


@dataclass
class MonteCarloResult:
    """The samples, the batch's results per sample, each result's quantiles, each check's failures."""

    inputs: dict
    distributions: list
    samples: dict
    frame: object = field(repr=False)
    failures: dict
    n: int
    seed: int
    method: str
    #: the results whose quantiles are reported (columns of ``frame``)
    results: tuple = RESULTS
    #: ``"cone"`` (the cone phase) or ``"engagement"`` (the whole engagement)
    model: str = "cone"

    def quantiles(self) -> dict:
        """{result: {p05, p50, p95, mean, std, n}} over the samples where it is defined (finite)."""
        out = {}
        for k in self.results:
            v = np.asarray(self.frame[k], dtype=float)
            v = v[np.isfinite(v)]
            if v.size == 0:
                out[k] = {"p05": None, "p50": None, "p95": None, "mean": None, "std": None, "n": 0}
                continue
            q = np.quantile(v, [0.05, 0.5, 0.95])
            out[k] = {"p05": float(q[0]), "p50": float(q[1]), "p95": float(q[2]), "mean": float(v.mean()),
                      "std": float(v.std(ddof=1)) if v.size > 1 else 0.0, "n": int(v.size)}
        return out

    def failure_probability(self) -> dict:
        """{check: {probability, ci95_low, ci95_high, failures, n}}."""
        out = {}
        for name, fails in self.failures.items():
            k = int(np.sum(fails))
            lo, hi = wilson_interval(k, self.n)
            out[name] = {"probability": k / self.n, "ci95_low": lo, "ci95_high": hi, "failures": k, "n": self.n}
        return out

    def to_json(self) -> dict:
        return {"inputs": self.inputs, "varied": {d.name: d.describe() for d in self.distributions},
                "n": self.n, "seed": self.seed, "sampling": self.method, "results": self.quantiles(),
                "failure_probability": self.failure_probability(), "model": self.model}

    def plot(self, path=None):
        """Histograms of t_sync [ms] and the specific power [W/mm^2], and the failure probabilities."""
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
        second = ((axes[1], "specific_power_w_mm2", 1.0, "specific power [W/mm^2]") if self.model == "cone"
                  else (axes[1], "t_engaged_s", 1e3, "t_engaged [ms]"))
        for ax, key, scale, label in ((axes[0], "t_sync_s", 1e3, "t_sync [ms]"), second):
            v = np.asarray(self.frame[key], dtype=float) * scale
            v = v[np.isfinite(v)]
            if v.size:
                ax.hist(v, bins=60, color="tab:blue", alpha=0.8)
                for q, ls in ((0.05, ":"), (0.5, "-"), (0.95, ":")):
                    ax.axvline(np.quantile(v, q), color="k", lw=0.8, ls=ls)
            ax.set_xlabel(label)
            ax.set_ylabel("samples")
        fp = self.failure_probability()
        names = list(fp)
        p = [fp[k]["probability"] for k in names]
        err = [[max(0.0, fp[k]["probability"] - fp[k]["ci95_low"]) for k in names],
               [max(0.0, fp[k]["ci95_high"] - fp[k]["probability"]) for k in names]]
        axes[2].barh(names, p, xerr=err, color="tab:red", alpha=0.8)
        axes[2].set_xlabel("probability of failing (95 % interval)")
        axes[2].set_xlim(0, 1)
        varied = "; ".join(d.describe() if d.kind == "file" else f"{d.name} {d.describe()}" for d in self.distributions)
        fig.suptitle(f"Monte Carlo, {self.n} samples ({self.method}, seed {self.seed}): {varied}", fontsize=9)
        if path is not None:
            from ..io import atomic_savefig

            atomic_savefig(fig, path)
            plt.close(fig)
        return fig


def row_params(params, rows: dict):
    """A copy of ``params`` whose synchronizer and vehicle fields in ``rows`` ({(section, field): array of
    SI values, one per row}) hold those arrays: the per-row parameter set of a Monte Carlo over parameters.
    Not validated (the caller has checked every value against its field's range); the exact solvers and the
    checks read it as they read a set of scalars, row by row."""
    import dataclasses

    if not rows:
        return params
    changes = {}
    for section in ("synchronizer", "vehicle"):
        own = {f: np.asarray(v, dtype=float) for (sec, f), v in rows.items() if sec == section}
        if own:
            changes[section] = dataclasses.replace(getattr(params, section), **own)
    return dataclasses.replace(params, **changes)


def _parameter_rows(params, samples: dict) -> dict:
    """The varied parameters' samples (display units) checked against their fields' ranges (an InputError
    naming the parameter, the count of bad samples, one of them and the range) and converted to SI:
    {(section, field): array}."""
    from ..errors import describe_range
    from ..params import schema

    rows = {}
    for name, x in samples.items():
        if name not in PARAMETERS:
            continue
        section, fld, unit = PARAMETERS[name]
        f = schema.SECTIONS[section][fld]
        x = np.asarray(x, dtype=float)
        ok = np.isfinite(x)
        if f.lo is not None:
            ok &= (x > f.lo) if f.lo_open else (x >= f.lo)
        if f.hi is not None:
            ok &= (x < f.hi) if f.hi_open else (x <= f.hi)
        if not ok.all():
            bad = int((~ok).sum())
            u = "" if unit == "-" else f" {unit}"
            raise InputError(f"{name}: {bad} of {x.size} samples are outside {section}.{fld}'s allowed range "
                             f"{describe_range(f.lo, f.hi, f.lo_open, f.hi_open, '' if unit == '-' else unit)} "
                             f"(e.g. {float(x[~ok][0]):g}{u}); narrow the distribution or truncate it (truncnorm)")
        if section == "vehicle" and fld.startswith("car_") and params.vehicle.car_terms != "published":
            raise InputError(f"{name}: the parameter set derives the car's terms on the hub from its mass and "
                             f"drag (vehicle.car_terms = {params.vehicle.car_terms!r}), so {fld} is not used; "
                             f"vary it with car_terms = 'published'")
        if fld == "cone_width" and params.synchronizer.friction_area:
            raise InputError(f"{name}: the parameter set gives synchronizer.friction_area, which is used instead of "
                             f"n_cones pi D_m b_w, so the cone width changes no result; drop friction_area to vary it")
        rows[(section, fld)] = x * _SI.get(unit, 1.0)
    return rows


def _solve_chunk(job):
    """One chunk of a Monte Carlo: (cases, params[, solve_batch's options]) -> solve_batch's frame (a worker's
    unit of work)."""
    from ..api import solve_batch

    cases, params, *options = job
    return solve_batch(cases, params=params, **(options[0] if options else {}))


def _distributions(vary, fixed, at_least=1):
    """The :class:`Distribution` objects of ``vary``, checked: at least ``at_least``, none twice, none also in
    ``fixed`` (the scenario inputs held, each an input of the shift)."""
    dists = [v if isinstance(v, Distribution) else parse_distribution(v) for v in vary]
    if not dists:
        raise InputError("vary: give at least one input and its distribution, e.g. mu_cone=normal:0.10:0.01")
    if len(dists) < at_least:
        raise InputError("sensitivity: vary at least two inputs (the indices share the variance among them)")
    names = [d.name for d in dists]
    if len(set(names)) != len(names):
        raise InputError(f"vary: {sorted({x for x in names if names.count(x) > 1})[0]} is given twice")
    for k in fixed:
        if k not in VARIABLE:
            hint = (f" ({k} is a parameter of the set: vary it, or change it in the parameter file)"
                    if k in PARAMETERS else "")
            raise InputError(f"{k} is not an input of the shift; inputs: {', '.join(VARIABLE)}{hint}")
        if k in names:
            raise InputError(f"{k} is both fixed and varied")
    return dists


def _cases(params, shift_from, shift_to, fixed, samples, n):
    """(solve_batch's cases, the per-row parameter set) of ``n`` samples."""
    from .. import scenario

    d0 = scenario.defaults(params)
    base = {"shift_from": d0["shift_from"] if shift_from is None else shift_from,
            "shift_to": d0["shift_to"] if shift_to is None else shift_to, **fixed}
    cases = {**{k: np.full(int(n), v) for k, v in base.items()},
             **{k: v for k, v in samples.items() if k in VARIABLE}}
    return base, cases, row_params(params, _parameter_rows(params, samples))


def monte_carlo(shift_from=None, shift_to=None, *, vary, n=10000, seed=0, method="random", params=None,
                client=None, chunks=None, model="cone", loads=False, material=None, **fixed) -> MonteCarloResult:
    """The shift (``fixed``: the other inputs of :func:`synchrosim.solve_batch`, display units; the parameter
    set's by default) with the inputs of ``vary`` (``NAME=KIND:ARGS`` texts or :class:`Distribution`
    objects; scenario inputs, :data:`VARIABLE`, or parameters of the set, :data:`PARAMETERS`) drawn ``n``
    times; every sample solved in one :func:`synchrosim.solve_batch` call and judged by the design checks a
    sample changes (module docstring). ``client``: a ``dask.distributed.Client``: the samples are solved in
    ``chunks`` pieces (default two per worker) on its workers, with the same results to the bit
    (:mod:`synchrosim.cluster`).

    ``model``: ``"cone"`` (the cone phase, :data:`RESULTS`) or ``"engagement"`` (the whole engagement,
    :data:`ENGAGEMENT_RESULTS`, its outcomes :data:`ENGAGEMENT_FAILURES` judged). ``loads``: add the cone
    loads and temperatures (:data:`synchrosim.cone_loads.LOAD_KEYS`) to the results; ``material`` (with
    ``loads``) sets the heat's lining and adds the checks of its limits (:data:`MATERIAL_CHECKS`)."""
    import pandas as pd

    from .. import physics
    from ..api import load_params, solve_batch
    from ..model import RPM
    from .design_checks import minimum_engagement_force_at

    params = load_params(params)
    if model not in ("cone", "engagement"):
        raise InputError(f"model = {model!r}; choose one of: cone, engagement")
    if model == "engagement" and (loads or material is not None):
        raise InputError("the cone loads and a material are the cone phase's: give model = 'cone' with them "
                         "(on the command line, --cone-loads and --material without --model engagement)")
    if material is not None and not loads:
        raise InputError("material sets the heat of the cone loads: give loads=True (on the command line "
                         "--cone-loads) with it")
    dists = _distributions(vary, fixed)
    samples = sample_inputs(dists, n, seed, method)
    base, cases, rp = _cases(params, shift_from, shift_to, fixed, samples, n)
    options = {"model": model} if model != "cone" else {}
    if loads:
        options.update(loads=True, material=material)
    if client is None:
        frame = solve_batch(cases, params=rp, **options)
    else:
        from ..cluster import map_chunks, piece_edges

        edges = piece_edges(n, client, 2, chunks)
        rows = _parameter_rows(params, samples)
        jobs = [({c: v[lo:hi] for c, v in cases.items()},
                 row_params(params, {key: v[lo:hi] for key, v in rows.items()}), *([options] if options else []))
                for lo, hi in zip(edges[:-1], edges[1:])]
        frame = pd.concat(map_chunks(_solve_chunk, jobs, client), ignore_index=True)
    syn = rp.synchronizer
    from .. import scenario

    d0 = scenario.defaults(params)
    col = {k: np.asarray(frame[k], dtype=float) if k in frame else np.full(int(n), float(d0[k]))
           for k in ("mu_cone", "cone_diameter_mm", "n_cones", "fork_force_n", "engine_rpm")}
    status = np.asarray(frame["status"].astype(str))
    ok = status != "invalid"
    bad = int((~ok).sum())
    if bad:
        first = frame["error"][~ok].iloc[0]
        raise InputError(f"{bad} of {int(n)} samples are outside the inputs' ranges (e.g. {first}); narrow the "
                         f"distributions or truncate them (truncnorm)" if bad < int(n) else f"every sample is "
                         f"invalid: {first}")
    if model == "cone":
        failures = {"synchronizes": ok & (status != "synced")}
    else:
        failures = {"engages": ok & (status != "engaged")}
        failures.update({s: ok & (status == s) for s in ENGAGEMENT_FAILURES[1:]})
    tan_a = math.tan(syn.cone_angle) if np.ndim(syn.cone_angle) == 0 else np.tan(syn.cone_angle)
    failures["self_locking"] = ok & (col["mu_cone"] >= tan_a)
    if syn.flank_angle is not None and syn.mu_flank is not None:
        tau_s = np.abs(np.asarray(physics.synchronization_torque_per_force(
            col["mu_cone"], col["cone_diameter_mm"] * 1e-3 / 2.0, syn.cone_angle, col["n_cones"],
            syn.generatrix_half_length))) * col["fork_force_n"]
        tau_i = np.asarray(physics.index_torque(col["fork_force_n"], syn.sleeve_radius, syn.flank_angle,
                                                syn.mu_flank))
        failures["blocking_safety"] = ok & (tau_i >= tau_s)
        a, b = int(base["shift_from"]), int(base["shift_to"])
        target = col["engine_rpm"] * params.gearbox.ratio(b) / params.gearbox.ratio(a) * RPM
        f_min = np.asarray(minimum_engagement_force_at(rp, b, target), dtype=float)
        failures["full_engagement"] = ok & (col["fork_force_n"] <= f_min)
    results = RESULTS if model == "cone" else ENGAGEMENT_RESULTS
    if model == "cone":
        sp = np.asarray(frame["specific_power_w_mm2"], dtype=float)
        if np.isfinite(sp).any():
            failures["specific_power"] = ok & ~(sp < params.design.specific_power_max)
    if loads:
        from ..cone_loads import LOAD_KEYS

        results = results + tuple(LOAD_KEYS)
        if material is not None:
            from ..params.materials import load_material

            mat = load_material(material)
            for check, (key, limit, factor) in MATERIAL_CHECKS.items():
                lim = getattr(mat, limit)
                if lim is None:
                    continue          # the material gives no such limit (as design_checks omits the check)
                v = np.asarray(frame[key], dtype=float)
                # as design_checks' _upper: a value at or above the limit, or none (not synchronized), fails
                failures[check] = ok & ~(v < lim * factor)
    inputs = {k: (float(v) if not isinstance(v, str) else v) for k, v in base.items()}
    return MonteCarloResult(inputs=inputs, distributions=dists, samples=samples,
                            frame=pd.DataFrame(frame, copy=False), failures=failures, n=int(n), seed=int(seed),
                            method=method, results=results, model=model)


#: The results :func:`sensitivity` analyses.
SENSITIVITY_RESULTS = ("t_sync_s", "specific_power_w_mm2", "cone_friction_energy_j")


def sensitivity(shift_from=None, shift_to=None, *, vary, n=1024, seed=0, params=None, **fixed) -> dict:
    """Sobol' indices (first order S1 and total ST, with SALib's 95 % confidence half-widths) of
    :data:`SENSITIVITY_RESULTS` with respect to each varied input (``NAME=KIND:ARGS``, scenario inputs or
    parameters of the set, as :func:`monte_carlo` takes them). Saltelli's sampling (SALib) of n (d + 2)
    points on the unit cube, each input through its distribution's inverse CDF; every point solved in one
    :func:`synchrosim.solve_batch` call. Returns {"n_model_runs", "inputs", result: {input: {S1, S1_conf, ST,
    ST_conf}}}."""
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    from ..api import load_params, solve_batch

    params = load_params(params)
    raw = [v if isinstance(v, Distribution) else parse_distribution(v) for v in vary]
    if len(raw) < 2:
        raise InputError("sensitivity: vary at least two inputs (the indices share the variance among them)")
    n = int(n)
    if not (8 <= n <= 1_000_000) or n & (n - 1):
        raise InputError(f"n = {n} is not allowed: Sobol' sampling needs a power of 2 in [8, 1048576]")
    names = [d.name for d in raw]
    both = [k for k in fixed if k in names]
    if both or len(set(names)) != len(names):
        raise InputError(f"sensitivity: {(both or names)[0]} is given twice (fixed and varied, or varied twice)")
    dists = _distributions(raw, fixed, at_least=2)
    problem = {"num_vars": len(dists), "names": names, "bounds": [[0.0, 1.0]] * len(dists)}
    u = sobol_sample.sample(problem, n, calc_second_order=False, seed=seed)
    u = np.clip(u, 1e-12, 1.0 - 1e-12)
    m = u.shape[0]
    samples = {d.name: d.ppf(u[:, k]) for k, d in enumerate(dists)}
    _, cases, rp = _cases(params, shift_from, shift_to, fixed, samples, m)
    df = solve_batch(cases, params=rp)
    bad = df["status"].astype(str) != "synced"
    if bad.any():
        raise InputError(f"sensitivity: {int(bad.sum())} of {m} points do not synchronize (e.g. "
                         f"{df['error'][bad].iloc[0] or df['reason'][bad].iloc[0]}); the indices need every "
                         f"result defined: narrow or truncate the distributions")
    out = {"n_model_runs": int(m), "inputs": {d.name: d.describe() for d in dists}}
    for key in SENSITIVITY_RESULTS:
        y = df[key].to_numpy(dtype=float)
        if not np.all(np.isfinite(y)):
            continue
        si = sobol_analyze.analyze(problem, y, calc_second_order=False, seed=seed)
        out[key] = {nm: {"S1": float(si["S1"][k]), "S1_conf": float(si["S1_conf"][k]), "ST": float(si["ST"][k]),
                         "ST_conf": float(si["ST_conf"][k])} for k, nm in enumerate(names)}
    return out


def plot_tornado(indices: dict, result="t_sync_s", path=None):
    """The tornado figure of one result's Sobol' indices: total (ST) and first-order (S1) bars per input,
    largest first, with the confidence half-widths."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(indices[result].items(), key=lambda kv: kv[1]["ST"])
    names = [k for k, _ in rows]
    y = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(7, 0.6 * len(rows) + 1.8), constrained_layout=True)
    ax.barh(y + 0.18, [v["ST"] for _, v in rows], 0.36, xerr=[v["ST_conf"] for _, v in rows], label="total ST",
            color="tab:red", alpha=0.85)
    ax.barh(y - 0.18, [v["S1"] for _, v in rows], 0.36, xerr=[v["S1_conf"] for _, v in rows],
            label="first order S1", color="tab:blue", alpha=0.85)
    ax.set_yticks(y, names)
    ax.set_xlabel(f"Sobol' index of {result}")
    ax.set_xlim(0, 1.05)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"Sensitivity of {result} ({indices['n_model_runs']} runs)", fontsize=10)
    if path is not None:
        from ..io import atomic_savefig

        atomic_savefig(fig, path)
        plt.close(fig)
    return fig
