"""Validate the engagement model on a lathe run (thesis Section 4, Figs. 4-1 to 4-4).

A synchronizer brakes the spindle against a clamped gear while the fork force
is recorded. The model (SEED_NOTES 3; not Appendix B, which adds the force as
a drive torque) is

    J w' = -tau_s(F(t)) - tau_f(F(t)) - D w - tau_C      (w > 0),

with tau_s from Eq. (4) and tau_f from Eq. (8) for Table 2's geometry and
J, D, tau_C from Table 1 (or an identification). Driven by the measured
force, it is integrated exactly from the record's first sample until the
spindle stops: that instant is the simulated synchronization time.

Times are counted from the **force onset**, the instant the fork force first
exceeds 5 % of its peak (interpolated between samples): the measured and the
simulated synchronization times are durations from there. The measured one is
where a quadratic through the last samples before the spindle locks reaches
zero, refined with the angle record when there is one
(:func:`measured_sync_time`). The initial speed of the simulation is fitted
to the samples before the onset (the only quantity the simulation takes from
the speed record).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import InputError, ParameterError
from .identification import quiet_noise_sd, white_noise_sd
from .models import between_samples, braking_torque_per_force, simulate_engagement, simulate_spindle
from .records import RigRecord, load_record
from .synthetic import (TABLE1_CONFIGURATIONS, given_value, configuration_choices, lathe_synchronizer,
                        nearest_configuration, rig_configuration)

__all__ = ["validate_engagement", "EngagementValidation", "load_rig_configuration", "measured_sync_time",
           "force_onset"]


# --------------------------------------------------------------------------- spindle parameters

def load_rig_configuration(source, lathe=None):
    """Spindle parameters (J, D, tau_C) as a RigConfiguration.

    ``source`` is 'low' or 'high' (Table 1), a RigConfiguration, an
    Identification or RunsSummary, or a file: the JSON written by
    ``synchrosim rig identify --json`` (its ``summary``), or TOML with keys
    ``inertia``, ``viscous_drag``, ``coulomb_torque`` (values may carry units,
    e.g. "0.0429 kg*m^2"), at the top level or in a ``[spindle]`` table.
    """
    from ..params.sets import RigConfiguration

    if isinstance(source, RigConfiguration):
        return source
    if hasattr(source, "inertia") and hasattr(source, "coulomb_torque") and hasattr(source, "viscous_drag"):
        if not all(math.isfinite(float(getattr(source, k))) for k in ("inertia", "viscous_drag", "coulomb_torque")):
            why = getattr(source, "message", "") or "no run was identified"
            raise InputError(f"config: the identification given did not identify the spindle ({why}); give "
                             f"'low' or 'high' (Table 1) or another identification")
        return RigConfiguration(inertia=float(source.inertia), viscous_drag=float(source.viscous_drag),
                                coulomb_torque=float(source.coulomb_torque))
    if isinstance(source, str) and source in TABLE1_CONFIGURATIONS:
        return rig_configuration(source, lathe)
    if not isinstance(source, (str, Path)):
        raise InputError(f"config = {given_value(source)} is not a Table 1 configuration name or a file; choose "
                         f"{configuration_choices()}, or a .json/.toml file")
    if isinstance(source, str) and not source.strip():
        raise InputError(f"config is empty; choose {configuration_choices()}, or a .json/.toml file")
    if isinstance(source, str) and source.strip().lower() in TABLE1_CONFIGURATIONS and not Path(source).exists():
        return rig_configuration(source.strip().lower(), lathe)
    path = Path(source)
    if isinstance(source, Path) and not path.exists():
        raise InputError(f"config file '{path}' does not exist")
    if not path.exists():
        raise InputError(f"config = '{source}' is neither a Table 1 configuration (low, high) nor a file; "
                         f"choose {configuration_choices()}, or a .json (from 'synchrosim rig identify --json') "
                         f"or .toml file{nearest_configuration(str(source))}")
    if path.is_dir():
        raise InputError(f"config '{path}' is a folder; give 'low', 'high' or a .json/.toml file")
    if path.suffix.lower() == ".json":
        return _config_from_json(path)
    if path.suffix.lower() == ".toml":
        return _config_from_toml(path)
    raise InputError(f"config file '{path}': use the .json of 'synchrosim rig identify --json' or a .toml "
                     f"with inertia, viscous_drag, coulomb_torque")


def _config_from_json(path: Path):
    from ..params.sets import RigConfiguration
    from ._checks import check_scalar

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"config file '{path}' is not UTF-8 text; expected the JSON of "
                         f"'synchrosim rig identify --json'") from None
    except OSError as e:
        raise InputError(f"config file '{path}' cannot be read ({e.strerror or 'input/output error'})") from None
    except ValueError as e:
        where = f" (line {e.lineno}, column {e.colno})" if hasattr(e, "lineno") else ""
        raise InputError(f"config file '{path}' is not valid JSON{where}") from None
    block = data.get("summary", data) if isinstance(data, dict) else None
    keys = ("inertia_kg_m2", "viscous_drag_n_m_s", "coulomb_torque_n_m")
    if not isinstance(block, dict) or any(k not in block for k in keys):
        raise InputError(f"config file '{path}' lacks {', '.join(keys)} (in 'summary' or at the top level)")
    if block.get("n_identified") == 0 or (block.get("success") is False and "message" in block):
        why = block.get("message") or "no run was identified"
        raise InputError(f"config file '{path}' holds an identification that did not identify the spindle "
                         f"({why}); identify other runs, or give 'low' or 'high' (Table 1)")
    for k in keys:
        if block[k] is None:
            raise InputError(f"config file '{path}': {k} is null (not identified)")
        if isinstance(block[k], bool) or not isinstance(block[k], (int, float)):
            raise InputError(f"config file '{path}': {k} = {json.dumps(block[k])} is not a number")
    vals = [check_scalar(f"{path.name}: {k}", block[k], lo=0.0, lo_open=(k == keys[0])) for k in keys]
    return RigConfiguration(inertia=vals[0], viscous_drag=vals[1], coulomb_torque=vals[2])


def _config_from_toml(path: Path):
    from ..params.sets import load_rig_configuration_toml

    try:
        return load_rig_configuration_toml(path)
    except ParameterError as e:
        raise InputError(str(e)) from None


# --------------------------------------------------------------------------- what the record shows

def force_onset(time, force, fraction=0.05) -> float:
    """Instant the force first exceeds ``fraction`` of its peak, interpolated between samples. [s]"""
    t = np.asarray(time, dtype=float)
    f = np.asarray(force, dtype=float)
    peak = float(np.max(f))
    if peak <= 0:
        raise InputError("the fork force never rises above zero: no engagement in this record")
    level = max(fraction * peak, 5.0 * quiet_noise_sd(f))
    i = int(np.argmax(f > level))
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - f[i - 1]) / (f[i] - f[i - 1]) * (t[i] - t[i - 1]))


def _crossing(t, w, pts, deg):
    """First downward zero crossing of a polynomial fitted to samples ``pts``, after the first of them."""
    t0 = t[pts[-1]]
    c = np.polyfit(t[pts] - t0, w[pts], deg)
    roots = np.roots(c)
    roots = np.sort(roots[np.abs(roots.imag) < 1e-12].real)
    dc = np.polyder(c)
    for x in roots[roots > t[pts[0]] - t0]:
        if np.polyval(dc, x) < 0:
            return float(t0 + x)
    return None


def _speed_crossing(t, w, above, low_from, low_to, m=6):
    """Zero of a quadratic through the last ``m`` turning samples (and any near-zero sample before it)."""
    base = list(above[-m:])
    for deg, first in ((2, base), (1, base[-2:])):
        if len(first) <= deg:
            continue
        pts, ts = first, None
        for _ in range(4):
            new = _crossing(t, w, pts, deg)
            if new is None:
                break
            ts = new
            more = first + [k for k in range(low_from, low_to) if t[k] < ts]
            if more == pts:
                break
            pts = more
        if ts is not None:
            return ts
    return None


def _angle_vertex(t, angle, ts0, m=6):
    """Stop instant from the angle: theta_s - theta = a tau^2 / 2 + j tau^3 / 6 before it (tau = t_s - t)."""
    from scipy.optimize import least_squares

    h = float(np.median(np.diff(t)))
    post = (t > ts0 + 1.5 * h) & (t < ts0 + 8 * h)
    pre = np.flatnonzero(t < ts0)[-m:]
    if post.sum() < 2 or pre.size < 4:
        return None
    th_s = float(np.median(angle[post]))
    span = th_s - angle[pre]
    if span[0] <= 0:
        return None
    a0 = 2.0 * span[0] / (ts0 - t[pre[0]]) ** 2

    def resid(p):
        tau = np.maximum(p[0] - t[pre], 0.0)
        return span - (0.5 * p[1] * tau ** 2 + p[2] * tau ** 3 / 6.0)

    sol = least_squares(resid, [ts0, a0, 0.0], x_scale=[h, a0, a0 / h])
    ts = float(sol.x[0])
    return ts if sol.success and abs(ts - ts0) <= 2.0 * h else None


def measured_sync_time(time, omega, angle=None, after=0.0, hold_samples=3):
    """Instant the measured spindle stops (locks with the clamped gear), and how it was found.

    The spindle is at rest from the first sample after ``after`` from which
    ``hold_samples`` samples in a row read within 4 noise levels of zero.
    The instant it got there is the downward zero of a quadratic fitted to
    the last 6 samples still turning (and any low sample before that zero);
    with an angle record, it is refined to the vertex of the angle's approach
    to its final value (theta_s - theta = a tau^2/2 + j tau^3/6), which the
    encoder's counts resolve better than the noisy speed.

    Returns
    -------
    (t_stop, method) : (float or None, str)
        [s] (None if the spindle still turns at the end), ``angle`` or ``speed``.
    """
    t = np.asarray(time, dtype=float)
    w = np.asarray(omega, dtype=float)
    thr = max(4.0 * white_noise_sd(w), 1e-9)
    low = np.abs(w) <= thr
    run = np.convolve(low.astype(float), np.ones(hold_samples), mode="valid") == hold_samples
    start = int(np.searchsorted(t, after))
    cand = np.flatnonzero(run[start:]) + start if start < run.size else np.array([], dtype=int)
    if cand.size == 0:
        return None, "speed"
    j = int(cand[0])                     # first sample of the locked stretch
    above = np.flatnonzero(~low[:j])
    if above.size == 0:
        return float(t[j]), "speed"
    ts = _speed_crossing(t, w, above, int(above[-1]) + 1, j + hold_samples)
    if ts is None:
        ts = float(0.5 * (t[above[-1]] + t[j]))
    if angle is not None:
        ta = _angle_vertex(t, np.asarray(angle, dtype=float), ts)
        if ta is not None:
            return ta, "angle"
    return ts, "speed"


# --------------------------------------------------------------------------- result

def _num(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


@dataclass(frozen=True)
class EngagementValidation:
    """Measured against simulated braking of the spindle by a synchronizer (Section 4).

    Attributes
    ----------
    t_sync_measured, t_sync_simulated, t_sync_without_fork : float or None
        Synchronization times from the force onset: measured, simulated with
        the cone and fork torques, simulated without the fork torque (Eq. 8).
        None when the spindle is still turning at the end of the record. [s]
    sync_time_error_pct : float or None
        (simulated - measured) / measured x 100 (the thesis: up to about 7 %).
    fork_torque_effect_pct : float or None
        (without fork - with fork) / with fork x 100: how much longer the
        simulation takes without the fork torque (the thesis: about 5 %).
    rms_speed_error : float
        RMS of simulated minus measured speed from the onset to the later of
        the two synchronization times. [rad/s]
    rms_speed_error_without_fork : float
        The same without the fork torque. [rad/s]
    force_onset : float
        Time the fork force first exceeds 5 % of its peak. [s]
    initial_speed : float
        Spindle speed at the first sample, fitted to the samples before the onset. [rad/s]
    cone_torque_per_force, fork_torque_per_force : float
        tau_s / F (Eq. 4) and tau_f / F (Eq. 8). [N m / N]
    configuration : RigConfiguration
    synchronizer : Synchronizer
    synchronizer_name, configuration_name : str
    sync_detection : str
        How the measured stop was located: ``angle`` (encoder) or ``speed``.
    record : RigRecord
    time, omega_measured, omega_simulated, omega_without_fork, omega_coast, force : numpy.ndarray
        Traces for the plot: the last is the spindle coasting with no force. [s], [rad/s], [N]
    """

    t_sync_measured: Optional[float]
    t_sync_simulated: Optional[float]
    t_sync_without_fork: Optional[float]
    sync_time_error_pct: Optional[float]
    fork_torque_effect_pct: Optional[float]
    rms_speed_error: float
    rms_speed_error_without_fork: float
    force_onset: float
    initial_speed: float
    cone_torque_per_force: float
    fork_torque_per_force: float
    configuration: object = field(repr=False)
    synchronizer: object = field(repr=False)
    synchronizer_name: str = ""
    configuration_name: str = ""
    sync_detection: str = "speed"
    record: Optional[RigRecord] = field(default=None, repr=False)
    time: Optional[np.ndarray] = field(default=None, repr=False)
    omega_measured: Optional[np.ndarray] = field(default=None, repr=False)
    omega_simulated: Optional[np.ndarray] = field(default=None, repr=False)
    omega_without_fork: Optional[np.ndarray] = field(default=None, repr=False)
    omega_coast: Optional[np.ndarray] = field(default=None, repr=False)
    force: Optional[np.ndarray] = field(default=None, repr=False)

    @property
    def synced(self) -> bool:
        """Both the measured and the simulated spindle stopped within the record."""
        return self.t_sync_measured is not None and self.t_sync_simulated is not None

    def to_dict(self) -> dict:
        """JSON-ready summary, units in the key names (``synchrosim rig engage --json``)."""
        rec = self.record
        cfg = self.configuration
        d = {
            "file": rec.source if rec is not None else None,
            "synthetic": bool(rec.synthetic) if rec is not None else False,
            "synchronizer": self.synchronizer_name, "config": self.configuration_name,
            "inertia_kg_m2": float(cfg.inertia), "viscous_drag_n_m_s": float(cfg.viscous_drag),
            "coulomb_torque_n_m": float(cfg.coulomb_torque),
            "cone_torque_per_force_n_m_per_n": float(self.cone_torque_per_force),
            "fork_torque_per_force_n_m_per_n": float(self.fork_torque_per_force),
            "force_onset_s": float(self.force_onset), "initial_speed_rad_s": float(self.initial_speed),
            "t_sync_measured_s": _num(self.t_sync_measured), "t_sync_simulated_s": _num(self.t_sync_simulated),
            "t_sync_without_fork_s": _num(self.t_sync_without_fork),
            "sync_time_error_pct": _num(self.sync_time_error_pct),
            "fork_torque_effect_pct": _num(self.fork_torque_effect_pct),
            "rms_speed_error_rad_s": _num(self.rms_speed_error),
            "rms_speed_error_without_fork_rad_s": _num(self.rms_speed_error_without_fork),
            "synced": self.synced, "sync_detection": self.sync_detection,
        }
        if rec is not None and rec.synthetic and "truth" in rec.metadata and "t_sync_s" in rec.metadata["truth"]:
            d["truth_t_sync_from_onset_s"] = float(rec.metadata["truth"]["t_sync_s"]) - float(self.force_onset)
        return d

    def summary(self) -> str:
        rec = self.record

        def ms(x):
            return "-" if x is None else f"{x * 1e3:.1f} ms"

        def pct(x):
            return "-" if x is None else f"{x:+.2f} %"

        lines = [f"engagement of {rec.label if rec else 'record'}: synchronizer {self.synchronizer_name}, "
                 f"spindle {self.configuration_name}",
                 f"  force onset at {self.force_onset:.3f} s; initial speed {self.initial_speed:.3f} rad/s",
                 f"  synchronization time (from onset): measured {ms(self.t_sync_measured)}, simulated "
                 f"{ms(self.t_sync_simulated)} ({pct(self.sync_time_error_pct)})",
                 f"  without the fork torque (Eq. 8): {ms(self.t_sync_without_fork)} "
                 f"({pct(self.fork_torque_effect_pct)} against the full model)",
                 f"  RMS speed error {self.rms_speed_error:.4g} rad/s (without fork torque "
                 f"{self.rms_speed_error_without_fork:.4g} rad/s)"]
        return "\n".join(lines)

    def plot(self, path=None):
        """Speeds (measured, simulated, without fork torque, coasting) and the fork force, as Figs. 4-1 to 4-4."""
        from ._plotting import plot_engagement

        return plot_engagement(self, path=path)


# --------------------------------------------------------------------------- validation

def _fit_initial_speed(t, force, cfg, k, w_meas, onset):
    """Speed at t = 0 matching the samples before the onset (at least 3) in least squares. [rad/s]"""
    n_head = max(3, int(np.searchsorted(t, onset)))
    n_head = min(n_head, t.size)
    w_ref = float(np.median(w_meas[: min(3, t.size)]))
    if w_ref < 0 and abs(w_ref) > 5.0 * white_noise_sd(w_meas):
        raise InputError(f"the spindle turns backwards at the start of the record (omega = {w_ref:.3g} rad/s): "
                         f"is the speed sensor's sign reversed?")
    if w_ref <= max(5.0 * white_noise_sd(w_meas), 0.05 * float(np.max(w_meas))):
        raise InputError("the spindle is at rest at the start of the record: an engagement record starts with "
                         "the spindle turning (was a string-pull record given?)")
    if float(np.max(force)) < -float(np.min(force)):
        raise InputError(f"the fork force is mostly negative (down to {float(np.min(force)):.3g} N): the model "
                         f"takes the force pushing the sleeve as positive; is the force sensor's sign reversed?")
    lam = cfg.viscous_drag / cfg.inertia
    w_sim, _ = simulate_engagement(t[:n_head], force[:n_head], cfg.inertia, cfg.viscous_drag, cfg.coulomb_torque,
                                   k, w_ref)
    moving = w_sim > 0
    sens = np.exp(-lam * t[:n_head]) * moving     # d w / d w0 while the spindle turns (linear ODE)
    if sens @ sens <= 0:
        return w_ref
    return w_ref + float(sens @ (w_meas[:n_head] - w_sim)) / float(sens @ sens)


def validate_engagement(record, synchronizer=1, config="low", *, lathe=None, sensor_ratio=None,
                        onset_fraction=0.05, interpolation="linear") -> EngagementValidation:
    """Simulate the spindle braking from the measured fork force and compare with the measured speed.

    Parameters
    ----------
    record : RigRecord or path
        An engagement run: the spindle turning at the start, the fork force
        recorded (MAT [time force angle omega] or CSV).
    synchronizer : 1, 2 or Synchronizer
        Table 2 synchronizer (mean cone diameter, cone angle, mu_c, sleeve
        diameter, fork friction).
    config : 'low', 'high', RigConfiguration, Identification, RunsSummary or path
        Spindle parameters (Table 1, or an identification; see
        :func:`load_rig_configuration`).
    sensor_ratio : float, optional
        Only when ``record`` is a path. [-]
    onset_fraction : float
        The force onset is where the force first exceeds this fraction of its peak.
    interpolation : 'linear' or 'fourth-order'
        The fork force between samples: linear through the samples (default,
        as Appendix B's ``interp1``) or :func:`~synchrosim.rig.models.between_samples`.
        Unlike the identification, the synchronization time gains nothing
        from the correction (it overshoots at the force's sharp onset).

    Returns
    -------
    EngagementValidation
    """
    from ._checks import check_scalar
    from ..params import load_lathe

    check_scalar("onset_fraction", onset_fraction, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    if not isinstance(record, RigRecord):
        record = load_record(record, sensor_ratio=sensor_ratio)
    lathe = lathe or load_lathe()
    syn = lathe_synchronizer(synchronizer, lathe)
    cfg = load_rig_configuration(config, lathe)
    if interpolation not in ("fourth-order", "linear"):
        raise InputError(f"interpolation = {interpolation!r}; choose 'fourth-order' or 'linear'")
    t, f_measured, w_meas = record.time_s, record.force_n, record.omega_rad_s
    f = between_samples(f_measured, t) if interpolation == "fourth-order" else f_measured
    k_cone = float(braking_torque_per_force(syn.mu_cone, syn.cone_radius, syn.cone_angle, syn.n_cones,
                                            syn.mu_fork, syn.sleeve_radius, include_fork=False))
    k_all = float(braking_torque_per_force(syn.mu_cone, syn.cone_radius, syn.cone_angle, syn.n_cones,
                                           syn.mu_fork, syn.sleeve_radius))
    onset = force_onset(t, f_measured, onset_fraction)
    w0 = _fit_initial_speed(t, f, cfg, k_all, w_meas, onset)
    w_sim, ts = simulate_engagement(t, f, cfg.inertia, cfg.viscous_drag, cfg.coulomb_torque, k_all, w0)
    w_nf, ts_nf = simulate_engagement(t, f, cfg.inertia, cfg.viscous_drag, cfg.coulomb_torque, k_cone, w0)
    w_coast = simulate_spindle(t, 0.0, cfg.inertia, cfg.viscous_drag, cfg.coulomb_torque, omega0=w0)
    tm, how = measured_sync_time(t, w_meas, record.angle_rad, after=onset)

    def dur(x):
        return None if x is None or not math.isfinite(x) else float(x - onset)

    d_meas, d_sim, d_nf = dur(tm), dur(ts), dur(ts_nf)
    err = None if d_meas is None or d_sim is None or d_meas <= 0 else (d_sim - d_meas) / d_meas * 100.0
    effect = None if d_sim is None or d_nf is None or d_sim <= 0 else (d_nf - d_sim) / d_sim * 100.0
    ends = [x for x in (tm, ts) if x is not None and math.isfinite(x)]
    t_end = max(ends) if ends else t[-1]
    window = (t >= onset) & (t <= t_end)
    if not window.any():
        window = t >= onset
    rms = float(np.sqrt(np.mean((w_sim - w_meas)[window] ** 2)))
    rms_nf = float(np.sqrt(np.mean((w_nf - w_meas)[window] ** 2)))
    sync_name = str(synchronizer) if isinstance(synchronizer, (int, str)) else "custom"
    named = isinstance(config, str) and config.strip().lower() in TABLE1_CONFIGURATIONS and not Path(config).exists()
    cfg_name = config.strip().lower() if named else (
        Path(config).name if isinstance(config, (str, Path)) else "custom")
    return EngagementValidation(
        t_sync_measured=d_meas, t_sync_simulated=d_sim, t_sync_without_fork=d_nf, sync_time_error_pct=err,
        fork_torque_effect_pct=effect, rms_speed_error=rms, rms_speed_error_without_fork=rms_nf,
        force_onset=onset, initial_speed=float(w0), cone_torque_per_force=k_cone,
        fork_torque_per_force=k_all - k_cone, configuration=cfg, synchronizer=syn, synchronizer_name=sync_name,
        configuration_name=cfg_name, sync_detection=how, record=record, time=t, omega_measured=w_meas, omega_simulated=w_sim,
        omega_without_fork=w_nf, omega_coast=w_coast, force=f_measured)
