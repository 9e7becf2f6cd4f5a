"""Synthetic rig records: what the thesis's lathe would have recorded.

No measured data ships with the thesis, so these generators make records
with known parameters to test the workflow on. They are **synthetic**, and
say so everywhere: ``RigRecord.synthetic`` is True, the metadata carries the
label and the true parameters, file names start with ``synthetic_``, the
files carry a flag (MAT variable ``synthetic``, a CSV comment line) and every
plot title reads SYNTHETIC.

What makes them realistic:

* the truth is integrated exactly (:func:`~synchrosim.rig.models.simulate_spindle`)
  on a grid ``oversample`` times finer than the sampling, from a force that
  varies within a sample interval (so the fit's linear-between-samples input
  is an approximation, as it is with measured data);
* sampling at 50 Hz (a LabPro interface), a time axis that does not start at 0;
* force-sensor noise (0.15 N) and resolution (0.01 N); speed noise (0.05
  rad/s on the spindle) and the sensor's speed resolution; an angle from a
  1440-count encoder on the sensor wheel;
* a hand-pulled force: a rise, a plateau with tremor and a slowly tiring
  hand, a release after about 1 s; the string then goes slack and the spindle
  coasts down and sticks (Coulomb friction) - it also sticks at the start,
  until the pull exceeds tau_C;
* for an engagement: the spindle coasting at the trigger, the fork force
  rising over 0.1-0.2 s to a plateau with tremor, held past synchronization.
"""

from __future__ import annotations

import math
import numpy as np

from ..errors import InputError
from ._checks import check_scalar
from .models import braking_torque_per_force, input_torque, simulate_spindle
from .records import SYNTHETIC_LABEL, RigRecord

__all__ = ["synth_pull", "synth_engagement", "synthetic_file_name", "rig_configuration", "lathe_synchronizer",
           "NOISE_DEFAULTS", "TABLE1_CONFIGURATIONS"]

#: Default sensor characteristics (spindle-referred speed noise).
NOISE_DEFAULTS = {
    "sample_rate_hz": 50.0,
    "force_noise_n": 0.15,
    "speed_noise_rad_s": 0.05,
    "force_resolution_n": 0.01,
    "sensor_speed_resolution_rad_s": 0.01,
    "encoder_counts_per_rev": 1440,
}


#: Table 1's two configurations of the lathe spindle, by name.
TABLE1_CONFIGURATIONS = {"low": "gearbox disengaged, low inertia and drag",
                         "high": "gearbox engaged, high inertia and drag"}


def configuration_choices() -> str:
    """The Table 1 configuration names with their meaning, for messages."""
    return (f"one of: {', '.join(TABLE1_CONFIGURATIONS)} (Table 1: "
            + "; ".join(f"{k} = {v}" for k, v in TABLE1_CONFIGURATIONS.items()) + ")")


def nearest_configuration(name: str) -> str:
    """'; did you mean 'low'?' for a near miss, else ''."""
    import difflib

    close = difflib.get_close_matches(str(name).strip().lower(), list(TABLE1_CONFIGURATIONS), n=1, cutoff=0.5)
    return f"; did you mean '{close[0]}'?" if close else ""


def given_value(value) -> str:
    """A value as the user gave it, without Python's type names."""
    import os

    if isinstance(value, (str, bytes, os.PathLike)):
        text = value.decode("utf-8", "replace") if isinstance(value, bytes) else os.fspath(value)
        return f"'{text}'"
    if isinstance(value, np.generic):
        value = value.item()
    text = str(value)
    return text if len(text) <= 60 else text[:57] + "..."


def rig_configuration(config, lathe=None):
    """A :class:`~synchrosim.params.sets.RigConfiguration` from 'low', 'high' or an object (Table 1).

    Names are matched ignoring case and surrounding blanks; any other name is
    refused with the Table 1 configurations listed (and the nearest one named).
    """
    from ..params import load_lathe
    from ..params.sets import RigConfiguration

    if isinstance(config, RigConfiguration):
        return config
    key = config.strip().lower() if isinstance(config, str) else None
    if key not in TABLE1_CONFIGURATIONS:
        near = nearest_configuration(config) if isinstance(config, str) else ""
        raise InputError(f"config = {given_value(config)} is not a Table 1 configuration; choose "
                         f"{configuration_choices()}{near}")
    lathe = lathe or load_lathe()
    return lathe.configurations[key]


def lathe_synchronizer(synchronizer, lathe=None):
    """A :class:`~synchrosim.params.sets.Synchronizer` from 1, 2 or an object (Table 2)."""
    from ..params import load_lathe
    from ..params.sets import Synchronizer

    if isinstance(synchronizer, Synchronizer):
        return synchronizer
    lathe = lathe or load_lathe()
    try:
        key = int(synchronizer)
    except (TypeError, ValueError):
        key = None
    if key not in lathe.synchronizers or str(synchronizer).strip() not in ("1", "2"):
        raise InputError(f"synchronizer = {given_value(synchronizer)} is not a Table 2 synchronizer; choose one of: "
                         f"{', '.join(map(str, lathe.synchronizers))}")
    return lathe.synchronizers[key]


def synthetic_file_name(kind: str, config: str, index: int, seed, suffix: str, synchronizer=None) -> str:
    """``synthetic_<kind>_<config>[_sync<k>]_seed<seed>_<index>.<suffix>``: synthetic in the name."""
    sync = f"_sync{synchronizer}" if synchronizer is not None else ""
    return f"synthetic_{kind}_{config}{sync}_seed{seed}_{index:03d}.{suffix}"


def _check_noise(sample_rate_hz, force_noise_n, speed_noise_rad_s, oversample):
    check_scalar("sample_rate_hz", sample_rate_hz, lo=1.0, hi=1e5, unit="Hz")
    check_scalar("force_noise_n", force_noise_n, lo=0.0, unit="N")
    check_scalar("speed_noise_rad_s", speed_noise_rad_s, lo=0.0, unit="rad/s")
    check_scalar("oversample", oversample, lo=1, hi=1000, integer=True)


def _check_seed(seed) -> int:
    """A random seed: a whole number >= 0."""
    if isinstance(seed, bool):
        raise InputError(f"seed = {seed} is not a whole number >= 0")
    return int(check_scalar("seed", seed, lo=0, integer=True))


def _smooth_step(x):
    """0 -> 1 raised cosine for x in [0, 1]."""
    x = np.clip(x, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def _tremor(t, rng, amplitude, f_lo=1.5, f_hi=5.0, n=3):
    """Sum of a few random sinusoids: the hand's tremor, relative amplitude about ``amplitude``."""
    out = np.zeros_like(t)
    amps = rng.dirichlet(np.ones(n)) * amplitude
    for a in amps:
        out += a * np.sin(2.0 * np.pi * rng.uniform(f_lo, f_hi) * t + rng.uniform(0.0, 2.0 * np.pi))
    return out


def _sensors(rng, t_fine, force_fine, omega_fine, oversample, sensor_ratio, force_noise_n, speed_noise_rad_s,
             force_resolution_n, sensor_speed_resolution_rad_s, encoder_counts_per_rev):
    """Sample the fine truth at the sensor instants and add noise and quantization."""
    idx = np.arange(0, t_fine.size, oversample)
    t = t_fine[idx]
    angle_fine = np.concatenate([[0.0], np.cumsum(0.5 * (omega_fine[1:] + omega_fine[:-1]) * np.diff(t_fine))])
    force = force_fine[idx] + force_noise_n * rng.standard_normal(idx.size)
    if force_resolution_n > 0:
        force = np.round(force / force_resolution_n) * force_resolution_n
    sensor_speed = omega_fine[idx] / sensor_ratio + speed_noise_rad_s / sensor_ratio * rng.standard_normal(idx.size)
    if sensor_speed_resolution_rad_s > 0:
        sensor_speed = np.round(sensor_speed / sensor_speed_resolution_rad_s) * sensor_speed_resolution_rad_s
    step = 2.0 * np.pi / encoder_counts_per_rev
    sensor_angle = np.floor(angle_fine[idx] / sensor_ratio / step) * step
    return t, force, sensor_speed * sensor_ratio, sensor_angle * sensor_ratio


def _resolutions(force_resolution_n, sensor_speed_resolution_rad_s, encoder_counts_per_rev) -> dict:
    """Sensor resolutions, each taken from NOISE_DEFAULTS when not given."""
    given = {"force_resolution_n": force_resolution_n,
             "sensor_speed_resolution_rad_s": sensor_speed_resolution_rad_s,
             "encoder_counts_per_rev": encoder_counts_per_rev}
    return {k: (NOISE_DEFAULTS[k] if v is None else v) for k, v in given.items()}


def synth_pull(config="low", *, seed=0, lathe=None, sample_rate_hz=None, pull_duration_s=1.0,
               peak_force_n=None, peak_speed_rad_s=20.0, pre_trigger_s=0.2, tail_s=1.0,
               force_noise_n=None, speed_noise_rad_s=None, force_resolution_n=None,
               sensor_speed_resolution_rad_s=None, encoder_counts_per_rev=None, time_offset_s=None,
               oversample=20) -> RigRecord:
    """A synthetic string-pull record for identification (thesis Section 3, Fig. 3-1 b).

    Parameters
    ----------
    config : 'low', 'high' or RigConfiguration
        True spindle parameters (Table 1).
    seed : int
        Random seed: the same seed gives the same record.
    sample_rate_hz : float
        Sampling rate, default 50. [Hz]
    pull_duration_s : float
        Length of the hand pull (about 1 s in Fig. 3-2). [s]
    peak_force_n : float, optional
        Plateau force of the pull; by default the force that takes the spindle
        to about ``peak_speed_rad_s``. [N]
    pre_trigger_s, tail_s : float
        At rest before the pull; at rest after the spindle has stopped. [s]
    force_noise_n, speed_noise_rad_s : float
        Standard deviation of the force [N] and spindle-speed [rad/s] noise
        (defaults 0.15 N, 0.05 rad/s).
    force_resolution_n, sensor_speed_resolution_rad_s, encoder_counts_per_rev
        Quantization of the force [N], the sensor's speed [rad/s] and angle.
    time_offset_s : float, optional
        Clock time of the first sample (default: random, 1-60 s). [s]
    oversample : int
        Truth grid points per sample interval.

    Returns
    -------
    RigRecord
        ``synthetic=True``, ``kind='pull'``, ``metadata['truth']`` holding the true
        ``inertia_kg_m2``, ``viscous_drag_n_m_s``, ``coulomb_torque_n_m``.
    """
    from ..params import load_lathe

    lathe = lathe or load_lathe()
    cfg = rig_configuration(config, lathe)
    nd = NOISE_DEFAULTS
    fs = nd["sample_rate_hz"] if sample_rate_hz is None else sample_rate_hz
    sf = nd["force_noise_n"] if force_noise_n is None else force_noise_n
    sw = nd["speed_noise_rad_s"] if speed_noise_rad_s is None else speed_noise_rad_s
    _check_noise(fs, sf, sw, oversample)
    check_scalar("pull_duration_s", pull_duration_s, lo=0.05, hi=60.0, unit="s")
    check_scalar("peak_speed_rad_s", peak_speed_rad_s, lo=0.0, lo_open=True, unit="rad/s")
    rng = np.random.default_rng(_check_seed(seed))
    J, D, C = cfg.inertia, cfg.viscous_drag, cfg.coulomb_torque
    r = lathe.spindle_diameter / 2.0
    if peak_force_n is None:
        # plateau force reaching about peak_speed: momentum J w over ~3/4 of the pull, plus the drag
        peak_force_n = (J * peak_speed_rad_s / (0.75 * pull_duration_s) + C + 0.5 * D * peak_speed_rad_s) / (0.8 * r)
        peak_force_n *= rng.uniform(0.85, 1.15)
    check_scalar("peak_force_n", peak_force_n, lo=0.0, lo_open=True, unit="N")

    dt_fine = 1.0 / (fs * oversample)
    start = pre_trigger_s * rng.uniform(0.7, 1.3)
    # coast-down from twice the target speed bounds the record (Eq. 9 solved)
    coast_guess = J / max(D, 1e-12) * math.log1p(D * 2.0 * peak_speed_rad_s / max(C, 1e-12)) \
        if D > 0 else J * 2.0 * peak_speed_rad_s / max(C, 1e-12)
    horizon = start + pull_duration_s + min(coast_guess, 600.0) + tail_s + 1.0
    t_fine = np.arange(0.0, horizon, dt_fine)
    x = (t_fine - start) / pull_duration_s
    rise = rng.uniform(0.2, 0.35)
    fall = rng.uniform(0.08, 0.18)
    envelope = _smooth_step(x / rise) * (1.0 - _smooth_step((x - (1.0 - fall)) / fall))
    envelope[(x < 0) | (x > 1)] = 0.0
    tiring = 1.0 - rng.uniform(0.0, 0.2) * np.clip(x, 0.0, 1.0)
    force_fine = peak_force_n * envelope * tiring * (1.0 + _tremor(t_fine, rng, 0.12))
    omega_fine, t_stop = simulate_spindle(t_fine, input_torque(force_fine, lathe.spindle_diameter), J, D, C,
                                          return_stop=True)
    if not math.isfinite(t_stop):
        raise InputError(f"synthetic pull: the spindle did not stop within {horizon:.1f} s; "
                         f"lower peak_force_n ({peak_force_n:g} N)")
    keep = t_fine <= t_stop + tail_s
    noise = _resolutions(force_resolution_n, sensor_speed_resolution_rad_s, encoder_counts_per_rev)
    t, force, omega, angle = _sensors(rng, t_fine[keep], force_fine[keep], omega_fine[keep], int(oversample),
                                      lathe.sensor_ratio, sf, sw, **noise)
    offset = rng.uniform(1.0, 60.0) if time_offset_s is None else float(time_offset_s)
    truth = {"inertia_kg_m2": J, "viscous_drag_n_m_s": D, "coulomb_torque_n_m": C,
             "configuration": config if isinstance(config, str) else "custom",
             "t_stop_s": float(t_stop), "peak_force_n": float(peak_force_n),
             "peak_speed_rad_s": float(omega_fine.max())}
    meta = {"synthetic": True, "label": SYNTHETIC_LABEL, "kind": "pull", "seed": seed, "truth": truth,
            "generator": {"sample_rate_hz": fs, "force_noise_n": sf, "speed_noise_rad_s": sw,
                          "pull_duration_s": pull_duration_s, "oversample": int(oversample), **noise}}
    return RigRecord(time_s=t, force_n=force, omega_rad_s=omega, torque_nm=input_torque(force, lathe.spindle_diameter),
                     angle_rad=angle, source=f"synthetic pull ({truth['configuration']}, seed {seed})",
                     synthetic=True, kind="pull", time_offset_s=offset, sensor_ratio=lathe.sensor_ratio,
                     spindle_diameter=lathe.spindle_diameter, metadata=meta)


def synth_engagement(config="low", synchronizer=1, *, seed=0, lathe=None, omega0_rad_s=30.0, peak_force_n=120.0,
                     sample_rate_hz=None, pre_trigger_s=0.1, rise_s=None, hold_after_sync_s=0.3, tail_s=0.3,
                     force_noise_n=None, speed_noise_rad_s=None, force_resolution_n=None,
                     sensor_speed_resolution_rad_s=None, encoder_counts_per_rev=None, time_offset_s=None,
                     oversample=20) -> RigRecord:
    """A synthetic engagement record: a synchronizer brakes the coasting spindle (thesis Section 4).

    The truth is the lathe engagement model (SEED_NOTES 3),
    ``J w' = -tau_s(F) - tau_f(F) - D w - tau_C`` with Table 2's geometry and
    Table 1's spindle, integrated exactly until the spindle stops
    (synchronization with the clamped gear).

    Parameters
    ----------
    config : 'low', 'high' or RigConfiguration
        Table 1 spindle parameters.
    synchronizer : 1, 2 or Synchronizer
        Table 2 synchronizer.
    omega0_rad_s : float
        Spindle speed at the trigger, varied +-10 % by the seed. [rad/s]
    peak_force_n : float
        Plateau fork force, varied +-15 % by the seed. [N]
    rise_s : float, optional
        Rise time of the fork force (default 0.08-0.2 s, random). [s]
    hold_after_sync_s, tail_s : float
        Force held after synchronization; record kept after the release. [s]
    Other parameters as :func:`synth_pull`.

    Returns
    -------
    RigRecord
        ``kind='engagement'``; ``metadata['truth']`` holds the spindle parameters,
        the synchronizer, ``t_sync_s`` (from the first sample) and
        ``force_onset_s``.
    """
    from ..params import load_lathe

    lathe = lathe or load_lathe()
    cfg = rig_configuration(config, lathe)
    syn = lathe_synchronizer(synchronizer, lathe)
    nd = NOISE_DEFAULTS
    fs = nd["sample_rate_hz"] if sample_rate_hz is None else sample_rate_hz
    sf = nd["force_noise_n"] if force_noise_n is None else force_noise_n
    sw = nd["speed_noise_rad_s"] if speed_noise_rad_s is None else speed_noise_rad_s
    _check_noise(fs, sf, sw, oversample)
    check_scalar("omega0_rad_s", omega0_rad_s, lo=0.0, lo_open=True, unit="rad/s")
    check_scalar("peak_force_n", peak_force_n, lo=0.0, lo_open=True, unit="N")
    rng = np.random.default_rng(_check_seed(seed))
    J, D, C = cfg.inertia, cfg.viscous_drag, cfg.coulomb_torque
    k = float(braking_torque_per_force(syn.mu_cone, syn.cone_radius, syn.cone_angle, syn.n_cones, syn.mu_fork,
                                       syn.sleeve_radius))
    w0 = omega0_rad_s * rng.uniform(0.9, 1.1)
    f_peak = peak_force_n * rng.uniform(0.85, 1.15)
    rise = rng.uniform(0.08, 0.2) if rise_s is None else check_scalar("rise_s", rise_s, lo=0.0, lo_open=True,
                                                                       unit="s")
    onset = pre_trigger_s * rng.uniform(0.7, 1.3)
    dt_fine = 1.0 / (fs * oversample)
    # long enough for the spindle to stop under the plateau force alone
    t_brake = J * w0 / (k * f_peak * 0.7 + C)
    horizon = onset + rise + 2.0 * t_brake + hold_after_sync_s + tail_s + 1.0
    t_fine = np.arange(0.0, horizon, dt_fine)
    x = t_fine - onset
    shape = _smooth_step(x / rise) * (1.0 + _tremor(t_fine, rng, 0.08, 2.0, 6.0))
    force_fine = np.where(x > 0, f_peak * shape, 0.0)
    fr = k * force_fine
    omega_fine, t_sync = simulate_spindle(t_fine, 0.0, J, D, C, omega0=w0, friction_torque=fr, return_stop=True)
    if not math.isfinite(t_sync):
        raise InputError("synthetic engagement: the spindle did not stop; raise peak_force_n")
    release = t_sync + hold_after_sync_s
    fall = 0.1
    force_fine = force_fine * (1.0 - _smooth_step((t_fine - release) / fall))
    keep = t_fine <= release + fall + tail_s
    # the release comes after synchronization: the spindle is locked at rest, the truth is unchanged
    noise = _resolutions(force_resolution_n, sensor_speed_resolution_rad_s, encoder_counts_per_rev)
    t, force, omega, angle = _sensors(rng, t_fine[keep], force_fine[keep], omega_fine[keep], int(oversample),
                                      lathe.sensor_ratio, sf, sw, **noise)
    offset = rng.uniform(1.0, 60.0) if time_offset_s is None else float(time_offset_s)
    sync_key = synchronizer if isinstance(synchronizer, (int, str)) else "custom"
    truth = {"inertia_kg_m2": J, "viscous_drag_n_m_s": D, "coulomb_torque_n_m": C,
             "configuration": config if isinstance(config, str) else "custom", "synchronizer": sync_key,
             "braking_torque_per_force_nm_n": k, "t_sync_s": float(t_sync), "force_onset_s": float(onset),
             "omega0_rad_s": float(w0), "peak_force_n": float(f_peak)}
    meta = {"synthetic": True, "label": SYNTHETIC_LABEL, "kind": "engagement", "seed": seed, "truth": truth,
            "generator": {"sample_rate_hz": fs, "force_noise_n": sf, "speed_noise_rad_s": sw,
                          "rise_s": float(rise), "oversample": int(oversample), **noise}}
    return RigRecord(time_s=t, force_n=force, omega_rad_s=omega, torque_nm=input_torque(force, lathe.spindle_diameter),
                     angle_rad=angle, source=f"synthetic engagement ({truth['configuration']}, synchronizer "
                                              f"{sync_key}, seed {seed})",
                     synthetic=True, kind="engagement", time_offset_s=offset, sensor_ratio=lathe.sensor_ratio,
                     spindle_diameter=lathe.spindle_diameter, metadata=meta)

