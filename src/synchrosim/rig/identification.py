"""Identify the spindle's inertia, drag and Coulomb torque from pull records (Section 3, Appendix A).

The thesis fits Eq. (9) to each run with ``fminsearch`` from a fixed guess
``x0 = [0.1, 0.15, 0.5]``, integrating with ``ode45`` and a Coulomb torque
that never changes sign. Here:

1. **The start comes from the data.** Eq. (9) integrated over short windows
   of the record where the spindle turns,
   ``J (w_j - w_i) + D int w dt + tau_C int sgn(w) dt = int tau_in dt``,
   is linear in (J, D, tau_C): a non-negative least-squares solution of all
   windows is the start. No guess is needed, and a poor one given by the
   user is only a start.
2. **The fit is output error.** The simulated speed (exact for an input
   linear between samples, :func:`~synchrosim.rig.models.simulate_spindle`)
   is fitted to the measured speed by ``scipy.optimize.least_squares`` over
   log-parameters (positivity; steps independent of scale). Coulomb friction
   is set-valued: the spindle sticks at rest while the pull is below tau_C,
   and after the coast-down. A record that starts with the spindle turning
   gets its initial speed fitted too. The torque between samples is the
   linear interpolant of samples corrected to fourth order
   (:func:`~synchrosim.rig.models.between_samples`): Appendix A's plain
   ``interp1`` biases J by -0.07 % at 50 Hz and -0.5 % at 20 Hz when the
   hand's force varies within a sample interval (``interpolation='linear'``
   keeps it).
3. **Uncertainty.** The textbook ``s^2 (J^T J)^-1`` assumes white
   residuals, but the measured force drives the model: its noise is
   integrated into the simulated speed, and on the synthetic records those
   intervals cover the truth only about half the time. The covariance here
   is the sandwich with both noises, white speed noise plus the force noise
   propagated through Eq. (9) (:func:`_covariance`): about 95 % coverage.
   Intervals are estimate +- t(0.975, n - p) x standard error. The
   sensitivities behind it are taken in the natural parameters, with steps
   on each one's own scale, and the covariance is computed on
   column-normalized sensitivities: records of any scale give the same
   relative intervals, and a drag or Coulomb torque near zero keeps a finite one.
4. **What cannot be identified is not given numbers.** A record with no
   speed change (a stuck sensor), no pull, or force and speed of opposite
   sign; a fit whose parameters trade off (a rank-deficient Jacobian, or a
   condition number above :data:`MAX_CONDITION`), whose simulated speed does
   not follow the measured one, that did not converge, whose inertia interval
   reaches zero, or whose standard errors are zero or not finite: the result
   has ``success`` False, NaN estimates and intervals, and a ``message``
   saying why.

Several runs (:func:`identify_runs`) give each run's estimate and, as
Table 1, the mean over runs +- the 95 % half-width t(0.975, N - 1) s / sqrt(N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..errors import InputError
from ..physics.spindle import SPINDLE_PARAMETERS
from ._checks import check_scalar
from .models import between_samples_transpose, between_samples, evenly_sampled, simulate_spindle
from .records import RigRecord, load_record

__all__ = ["identify", "identify_runs", "Identification", "RunsSummary", "initial_estimate", "PARAMETERS"]

#: Parameter names, SI units and JSON key of each (those of Eq. 9, :mod:`synchrosim.physics.spindle`).
PARAMETERS = SPINDLE_PARAMETERS
_KEYS = [p[2] for p in PARAMETERS]


# --------------------------------------------------------------------------- noise and motion

def white_noise_sd(signal, where=None, order=3) -> float:
    """Robust standard deviation of the white noise on a sampled signal.

    The MAD of the ``order``-th differences, which remove a smooth signal,
    scaled by sqrt(C(2 order, order)) (their variance for white noise).
    ``where`` (boolean, optional) restricts it to differences whose samples
    all lie there (e.g. the quiet parts of a record).
    """
    x = np.asarray(signal, dtype=float)
    if x.size < order + 3:
        return 0.0
    d = np.diff(x, order)
    if where is not None:
        ok = np.convolve(np.asarray(where, dtype=float), np.ones(order + 1), mode="valid") == order + 1
        if ok.sum() >= 20:
            d = d[ok]
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(math.comb(2 * order, order)))


def speed_noise(omega) -> float:
    """White-noise level of a speed record (:func:`white_noise_sd`). [rad/s]"""
    return white_noise_sd(omega)


def quiet_noise_sd(signal) -> float:
    """White-noise level of a signal that is mostly near zero (a force), from its quiet parts.

    The hand's tremor would inflate an estimate over a pull, so the samples
    used are those below 5 first-guess noise levels and 2 % of the peak.
    """
    x = np.asarray(signal, dtype=float)
    first = white_noise_sd(x)
    quiet = np.abs(x) <= max(5.0 * first, 0.02 * float(np.max(np.abs(x))))
    return white_noise_sd(x, where=quiet)


def torque_noise(torque) -> float:
    """White-noise level of the input torque (force sensor), :func:`quiet_noise_sd`. [N m]"""
    return quiet_noise_sd(torque)


def _moving_mask(omega, noise):
    """Samples where the spindle clearly turns (|w| above 5 noise sd and 1 % of the peak)."""
    thr = max(5.0 * noise, 0.01 * float(np.max(np.abs(omega))), 1e-12)
    return np.abs(omega) > thr


def _cumtrapz(y, t):
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def initial_estimate(record: RigRecord, window_s: float = 0.2, torque=None) -> np.ndarray:
    """(J, D, tau_C) from Eq. (9) integrated over windows of the moving record, by NNLS. SI.

    Windows of ``window_s`` (at least 3 samples) lie wholly inside stretches where
    the spindle turns one way; each gives one linear equation
    ``J dw + D int w + tau_C int sgn(w) = int tau_in``. ``torque`` replaces
    the record's input torque (e.g. :func:`~synchrosim.rig.models.between_samples` of it). [N m]
    """
    from scipy.optimize import nnls

    t, w = record.time_s, record.omega_rad_s
    tau = record.torque_nm if torque is None else np.asarray(torque, dtype=float)
    noise = speed_noise(w)
    moving = _moving_mask(w, noise)
    sgn = np.sign(w) * moving
    # stretches of consecutive moving samples of one sign
    change = np.flatnonzero(np.diff(sgn) != 0) + 1
    bounds = np.concatenate([[0], change, [w.size]])
    W = _cumtrapz(w, t)
    T = _cumtrapz(tau, t)
    rows, rhs = [], []
    dt = float(np.median(np.diff(t)))
    longest = int(np.max(np.diff(bounds)))
    # windows of window_s, but short enough for three of them to fit in the longest stretch of motion
    lag = max(3, min(int(round(window_s / dt)), longest // 3))
    for a, b in zip(bounds[:-1], bounds[1:]):
        if sgn[a] == 0 or b - a <= lag:
            continue
        i = np.arange(a, b - lag)
        j = i + lag
        rows.append(np.column_stack([w[j] - w[i], W[j] - W[i], sgn[a] * (t[j] - t[i])]))
        rhs.append(T[j] - T[i])
    if not rows:
        raise InputError(f"record '{record.label}': the spindle never turns clearly above the speed sensor's "
                         f"noise (largest |omega| = {float(np.max(np.abs(w))):.3g} rad/s, noise about {noise:.3g} "
                         f"rad/s): too few samples in a row beyond 5 noise levels to identify anything")
    A = np.vstack(rows)
    y = np.concatenate(rhs)
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    x, _ = nnls(A / scale, y)
    x = x / scale
    peak = float(np.max(np.abs(tau)))
    J = x[0] if x[0] > 0 else max(float(np.trapezoid(np.abs(tau), t)), 1e-12) / max(float(np.max(np.abs(w))), 1e-12)
    # keep every parameter positive and the Coulomb torque below the pull, so the start moves
    D = max(x[1], 1e-4 * J / max(record.duration_s, 1e-9))
    C = min(max(x[2], 1e-3 * peak), 0.5 * peak)
    return np.array([J, D, C])


# --------------------------------------------------------------------------- results

def _num(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


@dataclass(frozen=True)
class Identification:
    """Spindle parameters identified from one pull record (Eq. 9, Table 1). SI.

    Attributes
    ----------
    inertia, viscous_drag, coulomb_torque : float
        J_spdl [kg m^2], D_spdl [N m s] (= kg m^2/s, Table 1), tau_C,spdl [N m].
    inertia_se, viscous_drag_se, coulomb_torque_se : float
        Standard errors (speed noise plus the force noise propagated through Eq. 9; see the module docstring).
    inertia_ci95, viscous_drag_ci95, coulomb_torque_ci95 : float
        95 % half-widths, t(0.975, n - p) x standard error.
    correlation : numpy.ndarray
        3 x 3 correlation matrix of the estimates.
    residual_rms : float
        RMS of measured minus simulated speed. [rad/s]
    n_samples, dof : int
        Samples fitted and degrees of freedom n - p.
    initial_speed : float
        Spindle speed at the first sample used by the simulation (0 when the
        record starts at rest, else fitted; NaN when the record was not identified). [rad/s]
    initial_speed_fitted : bool
    speed_noise : float
        Standard deviation of the speed-sensor noise behind the covariance. [rad/s]
    torque_noise : float
        Standard deviation of the input-torque noise (force sensor) propagated
        into the covariance; 0 with ``covariance='white'``. [N m]
    covariance : str
        ``propagated`` or ``white``.
    interpolation : str
        Input torque between samples: ``fourth-order`` or ``linear``.
    start : tuple
        (J, D, tau_C) the fit started from.
    start_source : str
        ``data`` (derived from the record) or ``user``.
    success : bool
        False when the record cannot identify the spindle (see :func:`identify`): then every
        estimate, standard error and interval is NaN.
    message : str
        The optimizer's message; when ``success`` is False, why the record does not identify.
    nfev : int
        Model evaluations.
    elapsed_s : float
        Wall time of the fit. [s]
    record : RigRecord
    time, omega_measured, omega_simulated, torque : numpy.ndarray
        The traces behind the fit plot (Fig. 3-2). [s], [rad/s], [rad/s], [N m]
    """

    inertia: float
    viscous_drag: float
    coulomb_torque: float
    inertia_se: float
    viscous_drag_se: float
    coulomb_torque_se: float
    inertia_ci95: float
    viscous_drag_ci95: float
    coulomb_torque_ci95: float
    correlation: np.ndarray = field(repr=False)
    residual_rms: float = math.nan
    n_samples: int = 0
    dof: int = 0
    initial_speed: float = 0.0
    initial_speed_fitted: bool = False
    speed_noise: float = math.nan
    torque_noise: float = 0.0
    covariance: str = "propagated"
    interpolation: str = "fourth-order"
    start: tuple = ()
    start_source: str = "data"
    success: bool = True
    message: str = ""
    nfev: int = 0
    elapsed_s: float = 0.0
    record: Optional[RigRecord] = field(default=None, repr=False)
    time: Optional[np.ndarray] = field(default=None, repr=False)
    omega_measured: Optional[np.ndarray] = field(default=None, repr=False)
    omega_simulated: Optional[np.ndarray] = field(default=None, repr=False)
    torque: Optional[np.ndarray] = field(default=None, repr=False)

    @property
    def estimates(self) -> np.ndarray:
        """(J, D, tau_C). SI."""
        return np.array([self.inertia, self.viscous_drag, self.coulomb_torque])

    @property
    def standard_errors(self) -> np.ndarray:
        return np.array([self.inertia_se, self.viscous_drag_se, self.coulomb_torque_se])

    @property
    def half_widths(self) -> np.ndarray:
        return np.array([self.inertia_ci95, self.viscous_drag_ci95, self.coulomb_torque_ci95])

    def interval(self, name: str) -> tuple:
        """95 % interval (lo, hi) of ``inertia``, ``viscous_drag`` or ``coulomb_torque``."""
        est, hw = getattr(self, name), getattr(self, name + "_ci95")
        return est - hw, est + hw

    def covers(self, truth) -> np.ndarray:
        """Which of (J, D, tau_C) ``truth`` lies inside its 95 % interval."""
        return np.abs(np.asarray(truth, dtype=float) - self.estimates) <= self.half_widths

    def to_dict(self) -> dict:
        """JSON-ready summary; units in the key names (the ``rig identify --json`` run entries)."""
        rec = self.record
        d = {"file": rec.source if rec is not None else None,
             "synthetic": bool(rec.synthetic) if rec is not None else False}
        for (name, _, key), est, se, hw in zip(PARAMETERS, self.estimates, self.standard_errors, self.half_widths):
            d[key] = _num(est)
        for (name, _, key), se in zip(PARAMETERS, self.standard_errors):
            d[key.replace(name, name + "_se", 1)] = _num(se)
        for (name, _, key), hw in zip(PARAMETERS, self.half_widths):
            d[key.replace(name, name + "_ci95", 1)] = _num(hw)
        d.update({
            "residual_rms_rad_s": _num(self.residual_rms), "n_samples": int(self.n_samples), "dof": int(self.dof),
            "initial_speed_rad_s": _num(self.initial_speed), "initial_speed_fitted": bool(self.initial_speed_fitted),
            "speed_noise_rad_s": _num(self.speed_noise), "torque_noise_n_m": _num(self.torque_noise),
            "covariance": self.covariance, "interpolation": self.interpolation,
            "start": dict(zip(_KEYS, map(float, self.start))), "start_source": self.start_source,
            "success": bool(self.success), "message": self.message, "nfev": int(self.nfev),
            "elapsed_s": float(self.elapsed_s),
            "correlation": [[_num(round(float(c), 6)) for c in row] for row in self.correlation],
        })
        if rec is not None and rec.synthetic and "truth" in rec.metadata:
            d["truth"] = {k: rec.metadata["truth"][k] for k in _KEYS if k in rec.metadata["truth"]}
        return d

    def summary(self) -> str:
        """A readable table of the estimates; for a fit that did not identify, the reason (no intervals)."""
        rec = self.record
        if not self.success:
            return (f"identification of {rec.label if rec else 'record'}: {self.n_samples} samples, NOT IDENTIFIED\n"
                    f"  reason: {self.message}")
        lines = [f"identification of {rec.label if rec else 'record'}: {self.n_samples} samples, "
                 f"residual RMS {self.residual_rms:.4g} rad/s"]
        for (name, unit, _), est, se, hw in zip(PARAMETERS, self.estimates, self.standard_errors, self.half_widths):
            lines.append(f"  {name:<16}{est:>12.5g} +- {hw:<10.3g} {unit:<7} (s.e. {se:.3g})")
        return "\n".join(lines)

    def plot(self, path=None):
        """Measured and simulated speed with the input torque, as thesis Fig. 3-2.

        Returns the figure; with ``path`` it is written atomically.
        """
        from ._plotting import plot_identification

        return plot_identification(self, path=path)


@dataclass(frozen=True)
class RunsSummary:
    """Several runs of one configuration: each run's fit and the mean +- 95 % CI across runs (Table 1).

    Attributes
    ----------
    runs : tuple of Identification
    inertia, viscous_drag, coulomb_torque : float
        Means over the runs. SI.
    inertia_ci95, viscous_drag_ci95, coulomb_torque_ci95 : float
        95 % half-widths across runs, t(0.975, N - 1) s / sqrt(N); with a
        single run, that run's own interval.
    method : str
        How the half-widths were computed.

    Runs that could not be identified (``success`` False) are left out of
    the means and half-widths; when none could, they are NaN.
    """

    runs: tuple
    inertia: float
    viscous_drag: float
    coulomb_torque: float
    inertia_ci95: float
    viscous_drag_ci95: float
    coulomb_torque_ci95: float
    inertia_sd: float
    viscous_drag_sd: float
    coulomb_torque_sd: float
    method: str

    @property
    def n_runs(self) -> int:
        return len(self.runs)

    @property
    def identified(self) -> tuple:
        """The runs that were identified (``success`` True)."""
        return tuple(r for r in self.runs if r.success)

    @property
    def success(self) -> bool:
        """Every run was identified."""
        return len(self.identified) == self.n_runs

    @property
    def estimates(self) -> np.ndarray:
        return np.array([self.inertia, self.viscous_drag, self.coulomb_torque])

    @property
    def half_widths(self) -> np.ndarray:
        return np.array([self.inertia_ci95, self.viscous_drag_ci95, self.coulomb_torque_ci95])

    def to_dict(self) -> dict:
        """``{"runs": [...], "summary": {...}}``, the JSON of ``synchrosim rig identify --json``."""
        s = {"n_runs": self.n_runs, "n_identified": len(self.identified), "success": self.success}
        for (name, _, key), est in zip(PARAMETERS, self.estimates):
            s[key] = _num(est)
        for (name, _, key), hw in zip(PARAMETERS, self.half_widths):
            s[key.replace(name, name + "_ci95", 1)] = _num(hw)
        for (name, _, key) in PARAMETERS:
            s[key.replace(name, name + "_sd", 1)] = _num(getattr(self, name + "_sd"))
        s["ci_method"] = self.method
        s["synthetic"] = any(r.record is not None and r.record.synthetic for r in self.runs)
        return {"runs": [r.to_dict() for r in self.runs], "summary": s}

    def summary(self) -> str:
        ok = self.identified
        if not ok:
            return f"{self.n_runs} run(s): none could be identified, so there is no mean"
        lines = [f"{self.n_runs} run(s)" + (f", {len(ok)} identified" if len(ok) < self.n_runs else "")
                 + f"; mean +- 95 % half-width ({self.method}):"]
        for (name, unit, _), est, hw in zip(PARAMETERS, self.estimates, self.half_widths):
            lines.append(f"  {name:<16}{est:>12.5g} +- {hw:<10.3g} {unit}")
        return "\n".join(lines)

    def plot(self, path=None):
        """Each run's estimate with its interval and the mean +- CI across runs (Table 1)."""
        from ._plotting import plot_runs

        return plot_runs(self, path=path)


# --------------------------------------------------------------------------- the fit

def _initial_speed_mode(record: RigRecord, initial_speed, noise: float):
    """(fixed value or None to fit, start value)."""
    w = record.omega_rad_s
    if initial_speed == "auto":
        head = w[: min(5, w.size)]
        w0 = float(np.median(head))
        if abs(w0) <= 3.0 * noise + 1e-12:          # at rest within the noise: sticks at 0
            return 0.0, 0.0
        return None, float(head[0])
    if initial_speed == "fit":
        return None, float(w[0])
    v = check_scalar("initial_speed", initial_speed, unit="rad/s")
    return v, v


def _covariance(jac, res, record, theta, kind, omega0, torque, corrected):
    """Covariance of the estimates and the two noise levels used (speed [rad/s], torque [N m]).

    ``kind='white'``: s^2 (J^T J)^-1. ``kind='propagated'``: the residual is
    e = v + G n, white speed noise v plus the torque noise n of the measured
    input propagated through Eq. (9) (G: the linear map of
    :func:`~synchrosim.rig.models.noise_gains`, zero while the spindle
    sticks), so Cov = (J^T J)^-1 (s_v^2 J^T J + s_n^2 (G^T J)^T (G^T J)) (J^T J)^-1.
    s_n comes from the torque record's quiet parts; s_v^2 from the residuals
    less the part G n explains. With the fourth-order input
    (:func:`~synchrosim.rig.models.between_samples`, a linear map M of the
    samples) the noise enters through G M.
    """
    n, p = jac.shape
    # in units of the largest sensitivity (the covariance does not change): no overflow or underflow
    # for records of any scale
    k = float(np.max(np.abs(jac)))
    k = k if math.isfinite(k) and k > 0 else 1.0
    jac, res = jac / k, res / k
    bread = np.linalg.pinv(jac.T @ jac)
    rss = float(res @ res)
    if kind == "white":
        s2 = rss / (n - p)
        return s2 * bread, math.sqrt(s2) * k, 0.0
    from .models import gain_frobenius2, gain_transpose, motion_tails, noise_gains

    J, D, C = theta[:3]
    sig_n = torque_noise(record.torque_nm)          # white-noise level of the torque input [N m]
    _, tail = motion_tails(record.time_s, torque, J, D, C, omega0=omega0)
    a, c0, c1 = noise_gains(record.time_s, tail, J, D)
    gtj = gain_transpose(a, c0, c1, np.ascontiguousarray(jac))
    if corrected:                                   # the input is M tau: the noise enters through G M
        gtj = between_samples_transpose(gtj)
    sig_k = sig_n / k                               # the torque noise's effect, in the same units
    explained = sig_k * sig_k * gain_frobenius2(a, c0, c1)
    s2v = max(rss - explained, 0.1 * rss) / (n - p)
    gs = sig_k * gtj
    meat = s2v * (jac.T @ jac) + gs.T @ gs
    return bread @ meat @ bread, math.sqrt(s2v) * k, sig_n


#: Largest condition number of the column-scaled Jacobian a fit may have (a pull and a coast-down give
#: 2 to 25). Beyond it the record cannot tell the parameters apart: their estimates trade off along a
#: direction the data hardly see (a coast-down alone fixes only D/J and tau_C/J: about 3e4).
MAX_CONDITION = 1e4
#: A fit whose residual RMS exceeds this fraction of the measured speed's standard deviation explains
#: almost none of the record (R^2 below 0.19): the simulated speed does not follow the measured one.
MAX_UNEXPLAINED = 0.9
_FIT_NAMES = ("inertia", "viscous drag", "Coulomb torque", "initial speed")


def _record_problem(record: RigRecord, tau, noise: float):
    """Why the record cannot identify (J, D, tau_C), in the user's terms; None if nothing is seen before the fit."""
    w = record.omega_rad_s
    peak_tau = float(np.max(np.abs(tau)))
    if not peak_tau > 0:
        return "the force is zero throughout; nothing drives the spindle, so there is nothing to fit"
    force_noise = quiet_noise_sd(record.force_n)
    if float(np.max(np.abs(record.force_n))) <= 10.0 * force_noise:
        return (f"no pull: the force never rises above its noise (it reaches "
                f"{float(np.max(np.abs(record.force_n))):.3g} N, noise about {force_noise:.3g} N); a spindle "
                f"that only coasts shows the ratios D/J and tau_C/J, not the inertia itself")
    span = float(np.ptp(w))
    level = float(np.median(w))
    # no change beyond the sensor's noise: the speed's spread is that of its white noise
    # (a standard deviation within 1.5 noise levels; a pull of a few noise levels already shows)
    if span == 0 or float(np.std(w)) <= 1.5 * noise:
        if span == 0:
            return (f"no speed change: the measured speed reads {level:.4g} rad/s at every sample; a stuck or "
                    f"disconnected speed sensor? The inertia, drag and Coulomb torque show only in how the pull "
                    f"changes the speed")
        if abs(level) <= 10.0 * noise:
            return (f"no speed change: the spindle never turns clearly (the speed stays within "
                    f"{float(np.max(np.abs(w))):.3g} rad/s of zero, noise about {noise:.3g} rad/s); was the pull "
                    f"too weak to overcome the Coulomb torque, or is the speed sensor disconnected?")
        return (f"no speed change: the measured speed stays at {level:.4g} rad/s throughout (it varies by "
                f"{span:.3g} rad/s, noise about {noise:.3g} rad/s); a stuck speed sensor? The inertia, drag and "
                f"Coulomb torque show only in how the pull changes the speed")
    f_dir = 1.0 if float(np.max(tau)) >= -float(np.min(tau)) else -1.0
    w_pos, w_neg = max(float(np.max(w)), 0.0), max(-float(np.min(w)), 0.0)
    w_dir = 0.0
    if w_pos > 2.0 * w_neg and w_pos > 10.0 * noise:
        w_dir = 1.0
    elif w_neg > 2.0 * w_pos and w_neg > 10.0 * noise:
        w_dir = -1.0
    if f_dir * w_dir < 0:
        force = record.force_n
        f_peak = float(np.max(force)) if f_dir > 0 else float(np.min(force))
        w_peak = w_pos if w_dir > 0 else -w_neg
        return (f"force and speed of opposite sign: the spindle turns backwards against the pull (force "
                f"{'up' if f_dir > 0 else 'down'} to {f_peak:.3g} N, speed {'up' if w_dir > 0 else 'down'} to "
                f"{w_peak:.3g} rad/s); a pulled string turns the spindle its own way: is the speed or the force "
                f"sensor's sign reversed?")
    return None


def _failed(record: RigRecord, reason: str, *, covariance: str, interpolation: str, start=(), source="data",
            nfev=0, elapsed=0.0, noise=math.nan) -> "Identification":
    """An Identification that did not identify: every estimate and interval NaN, ``message`` says why."""
    nan = math.nan
    n = int(record.n_samples)
    return Identification(
        inertia=nan, viscous_drag=nan, coulomb_torque=nan, inertia_se=nan, viscous_drag_se=nan,
        coulomb_torque_se=nan, inertia_ci95=nan, viscous_drag_ci95=nan, coulomb_torque_ci95=nan,
        correlation=np.full((3, 3), nan), residual_rms=nan, n_samples=n, dof=max(n - 3, 0), speed_noise=noise,
        initial_speed=nan, torque_noise=nan, covariance=covariance, interpolation=interpolation,
        start=tuple(float(v) for v in start), start_source=source, success=False, message=reason, nfev=int(nfev),
        elapsed_s=elapsed, record=record, time=record.time_s, omega_measured=record.omega_rad_s,
        omega_simulated=None, torque=record.torque_nm)


def _conditioning_problem(jac_log, fit_w0: bool):
    """Why the Jacobian (columns: log J, log D, log tau_C [, initial speed]) does not determine the fit, or None."""
    names = _FIT_NAMES[: jac_log.shape[1]]
    norms = np.linalg.norm(jac_log, axis=0)
    dead = [nm for nm, c in zip(names, norms) if not c > 0]
    if dead:
        return (f"the record does not determine the {' or the '.join(dead)}: changing "
                f"{'it' if len(dead) == 1 else 'them'} does not change the simulated speed at all")
    sv, vt = np.linalg.svd(jac_log / norms, full_matrices=False)[1:]
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    if cond > MAX_CONDITION:
        v = np.abs(vt[-1])
        tied = [nm for nm, c in zip(names, v) if c >= 0.25 * float(v.max())]
        what = (f"the {tied[0]}" if len(tied) == 1 else
                "the " + ", the ".join(tied[:-1]) + f" and the {tied[-1]} apart")
        return (f"the record cannot tell {what}: the estimates trade off without changing the simulated speed "
                f"(condition number {cond:.3g}, above {MAX_CONDITION:.0f}); a record with a clear pull and a "
                f"coast-down to rest determines all three")
    return None


def identify(record, initial=None, *, initial_speed="auto", sensor_ratio=None, spindle_diameter=None,
             covariance="propagated", interpolation="fourth-order", max_nfev=400) -> Identification:
    """Identify J, D and tau_C of Eq. (9) from one string-pull record (thesis Section 3, Appendix A).

    Parameters
    ----------
    record : RigRecord or path
        The run (a path is loaded with :func:`~synchrosim.rig.records.load_record`).
    initial : (J, D, tau_C), optional
        Start of the fit [kg m^2, N m s, N m]; default: derived from the data
        (:func:`initial_estimate`). A start whose Coulomb torque exceeds the
        pull (the spindle would never move) is lowered to half the peak torque.
        The fit also starts from the data and keeps the better of the two.
    initial_speed : 'auto', 'fit' or float
        Speed at the first sample: 'auto' takes 0 when the record starts at
        rest (within the noise) and fits it otherwise. [rad/s]
    sensor_ratio, spindle_diameter : float, optional
        Only when ``record`` is a path: passed to ``load_record``.
    covariance : 'propagated' or 'white'
        'propagated' (default) accounts for the force-sensor noise driving the
        model; 'white' is the textbook ``s^2 (J^T J)^-1``.
    interpolation : 'fourth-order' or 'linear'
        The input torque between samples: linear through samples corrected by
        :func:`~synchrosim.rig.models.between_samples` (default; removes the
        bias a force varying within a sample interval leaves), or linear
        through the samples as measured (Appendix A's ``interp1``).
    max_nfev : int
        Most model evaluations of the optimizer.

    Returns
    -------
    Identification
        With ``success`` False when the record cannot identify the spindle:
        no speed change (a stuck sensor), force and speed of opposite sign, a
        Jacobian that is rank-deficient or ill-conditioned (:data:`MAX_CONDITION`),
        a simulated speed that does not follow the measured one, a fit that did
        not converge, or standard errors that are zero or not finite. Then
        every estimate and interval is NaN (``null`` in JSON) and ``message``
        says why; ``synchrosim rig identify`` exits with status 2.

    Raises
    ------
    InputError
        Bad options, or an engagement record (use :func:`~synchrosim.rig.engage.validate_engagement`).
    """
    import time as _time

    from scipy.optimize import least_squares
    from scipy.special import stdtrit  # Student t quantile (lighter than scipy.stats)

    t_start = _time.perf_counter()
    if not isinstance(record, RigRecord):
        record = load_record(record, sensor_ratio=sensor_ratio, spindle_diameter=spindle_diameter)
    if covariance not in ("propagated", "white"):
        raise InputError(f"covariance = {covariance!r}; choose 'propagated' or 'white'")
    if interpolation not in ("fourth-order", "linear"):
        raise InputError(f"interpolation = {interpolation!r}; choose 'fourth-order' or 'linear'")
    max_nfev = int(check_scalar("max_nfev", max_nfev, lo=1, integer=True))
    if record.kind == "engagement":
        raise InputError(f"record '{record.label}' is an engagement (braking) record: the fork force does not "
                         f"drive the spindle as a string pull does; use 'synchrosim rig engage' for it")
    t, w_meas, tau_measured = record.time_s, record.omega_rad_s, record.torque_nm
    tau = between_samples(tau_measured, t) if interpolation == "fourth-order" else tau_measured
    corrected = interpolation == "fourth-order" and t.size >= 3 and evenly_sampled(t)
    noise = speed_noise(w_meas)
    peak_tau = float(np.max(np.abs(tau)))
    user_start = None
    if initial is not None:
        try:
            user_start = np.array([float(v) for v in initial], dtype=float)
        except (TypeError, ValueError):
            raise InputError("initial: expected three numbers (inertia [kg m^2], viscous_drag [N m s], "
                             "coulomb_torque [N m])") from None
        if user_start.shape != (3,):
            raise InputError(f"initial: expected 3 values (inertia, viscous_drag, coulomb_torque), got "
                             f"{user_start.size}")
        for (name, unit, _), v in zip(PARAMETERS, user_start):
            check_scalar(f"initial {name}", float(v), lo=0.0, lo_open=True, unit=unit)

    def failed(reason, **kw):
        kw.setdefault("noise", noise)
        return _failed(record, reason, covariance=covariance, interpolation=interpolation,
                       elapsed=_time.perf_counter() - t_start, **kw)

    problem = _record_problem(record, tau, noise)
    if problem:
        return failed(problem)
    try:
        data_start = initial_estimate(record, torque=tau)
    except InputError as e:
        return failed(str(e))
    if user_start is not None:
        start = user_start.copy()
        start[2] = min(start[2], 0.5 * peak_tau)
        source = "user"
    else:
        start, source = data_start, "data"
    w0_fixed, w0_start = _initial_speed_mode(record, initial_speed, noise)
    fit_w0 = w0_fixed is None
    w_scale = max(float(np.max(np.abs(w_meas))), 1e-9)
    penalty = 1e3 * (w_scale + float(np.ptp(w_meas)))      # stands in for a simulation out of range

    def model(x):
        with np.errstate(all="ignore"):
            J, D, C = np.exp(np.clip(x[:3], -700.0, 700.0))
            w0 = x[3] * w_scale if fit_w0 else w0_fixed
            return simulate_spindle(t, tau, J, D, C, omega0=w0)

    def residual(x):
        with np.errstate(all="ignore"):
            r = model(x) - w_meas
        bad = ~np.isfinite(r)
        if bad.any():
            r = np.where(bad, penalty, r)
        return r

    def solve(theta0):
        x0 = np.log(theta0)
        x0 = np.concatenate([x0, [w0_start / w_scale]]) if fit_w0 else x0
        if not np.all(np.isfinite(x0)):
            return None
        try:
            with np.errstate(all="ignore"):
                return least_squares(residual, x0, method="trf", x_scale=1.0, diff_step=1e-7, xtol=1e-12,
                                     ftol=1e-12, gtol=1e-12, max_nfev=max_nfev)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            return None

    sol = solve(start)
    nfev = 0 if sol is None else int(sol.nfev)
    if source == "user":
        # a user's start may lead into a poor local minimum (or out of range): also start from the data
        alt = solve(data_start)
        nfev += 0 if alt is None else int(alt.nfev)
        if alt is not None and (sol is None or alt.cost < sol.cost * (1.0 - 1e-9)):
            sol = alt
            source = "data (the given start led to a worse fit)"
    if sol is None:
        return failed("the fit broke down numerically: the simulated speed left the floating-point range from "
                      "every start", start=start, source=source, nfev=nfev)
    x = sol.x
    with np.errstate(all="ignore"):
        w_sim = model(x)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(w_sim))):
        return failed("the fit broke down numerically: the simulated speed left the floating-point range",
                      start=start, source=source, nfev=nfev)
    if sol.status == 0:
        return failed(f"the fit did not converge within {max_nfev} model evaluations (the estimates were still "
                      f"moving: the record may not determine them)", start=start,
                      source=source, nfev=nfev)
    res = w_sim - w_meas
    n, p = res.size, x.size
    dof = n - p
    if dof < 1:
        raise InputError(f"record '{record.label}': {n} samples cannot fit {p} parameters")
    rms = float(np.sqrt(np.mean(res ** 2)))
    spread = float(np.std(w_meas))
    if not rms <= MAX_UNEXPLAINED * spread:
        return failed(f"the simulated speed does not follow the measured one: the best fit leaves a residual "
                      f"RMS of {rms:.3g} rad/s against a speed variation (standard deviation) of {spread:.3g} "
                      f"rad/s; the pull in this record does not explain its speed", start=start, source=source,
                      nfev=nfev)
    theta = np.exp(x[:3])
    w0_used = float(x[3] * w_scale if fit_w0 else w0_fixed)
    # sensitivities to the natural parameters (J, D, tau_C [, w0]), with steps on each one's own scale:
    # a drag or Coulomb torque near zero keeps its sensitivity (in log-parameters it would vanish)
    p_nat = np.concatenate([theta, [w0_used]]) if fit_w0 else theta.copy()
    steps = 1e-6 * np.array([theta[0], max(theta[1], theta[0] / max(record.duration_s, 1e-9)),
                             max(theta[2], peak_tau), max(abs(w0_used), w_scale)][: p_nat.size])
    lower = np.array([0.0, 0.0, 0.0, -np.inf][: p_nat.size])

    def residual_nat(q):
        with np.errstate(all="ignore"):
            return simulate_spindle(t, tau, q[0], q[1], q[2], omega0=q[3] if fit_w0 else w0_fixed) - w_meas

    with np.errstate(all="ignore"):
        jac = _jacobian(residual_nat, p_nat, steps, lower)
    if not np.all(np.isfinite(jac)):
        return failed("the fit broke down numerically: the sensitivities of the simulated speed are not finite",
                      start=start, source=source, nfev=nfev)
    problem = _conditioning_problem(jac, fit_w0)
    if problem:
        return failed(problem, start=start, source=source, nfev=nfev)
    # the covariance of column-normalized sensitivities (well scaled whatever the record's units), then
    # back: with jac = jac_n N, Cov = N^-1 Cov_n N^-1
    norms = np.linalg.norm(jac, axis=0)
    with np.errstate(all="ignore"):
        cov_n, sig_v, sig_n = _covariance(jac / norms, res, record, theta, covariance, w0_used, tau, corrected)
        cov = cov_n / np.outer(norms, norms)
        var = np.diag(cov)[:3]
        se = np.sqrt(var)
    for (name, unit, _), v in zip(PARAMETERS, var):
        if not (math.isfinite(v) and v > 0):
            why = "not finite" if not math.isfinite(v) else ("zero" if v == 0 else "negative")
            return failed(f"the uncertainty of the {name.replace('_', ' ')} cannot be computed (its standard error "
                          f"is {why}); the record does not determine it", start=start, source=source, nfev=nfev)
    tq = float(stdtrit(dof, 0.975))
    if tq * se[0] >= theta[0]:
        # D and tau_C may be near zero (a free-running spindle); an inertia may not
        return failed(f"the record does not determine the inertia: its 95 % interval, from "
                      f"{theta[0] - tq * se[0]:.3g} to {theta[0] + tq * se[0]:.3g} kg m^2, reaches zero or below, "
                      f"where no inertia lies; a record with a clear pull and a coast-down to rest determines it",
                      start=start, source=source, nfev=nfev)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov[:3, :3] / np.outer(se, se)
    return Identification(
        inertia=float(theta[0]), viscous_drag=float(theta[1]), coulomb_torque=float(theta[2]),
        inertia_se=float(se[0]), viscous_drag_se=float(se[1]), coulomb_torque_se=float(se[2]),
        inertia_ci95=float(tq * se[0]), viscous_drag_ci95=float(tq * se[1]), coulomb_torque_ci95=float(tq * se[2]),
        correlation=corr, residual_rms=rms, n_samples=int(n), dof=int(dof),
        initial_speed=w0_used, initial_speed_fitted=fit_w0, speed_noise=sig_v, torque_noise=sig_n,
        covariance=covariance,
        start=tuple(float(v) for v in start), start_source=source, success=True,
        message=str(sol.message), nfev=nfev, elapsed_s=_time.perf_counter() - t_start, record=record,
        time=t, omega_measured=w_meas, omega_simulated=w_sim, torque=tau_measured, interpolation=interpolation)


def _jacobian(fun, p, steps, lower):
    """d fun / d p by central differences with ``steps``; second-order forward ones where p - step < lower."""
    cols = []
    f0 = None
    for i in range(p.size):
        h = float(steps[i])
        if p[i] - h >= lower[i]:
            xp, xm = p.copy(), p.copy()
            xp[i] += h
            xm[i] -= h
            cols.append((fun(xp) - fun(xm)) / (2.0 * h))
        else:
            f0 = fun(p) if f0 is None else f0
            x1, x2 = p.copy(), p.copy()
            x1[i] += h
            x2[i] += 2.0 * h
            cols.append((-3.0 * f0 + 4.0 * fun(x1) - fun(x2)) / (2.0 * h))
    return np.column_stack(cols)


def identify_runs(records, initial=None, **kwargs) -> RunsSummary:
    """Identify every run and summarize them as Table 1: mean +- t(0.975, N-1) s / sqrt(N).

    ``records`` are RigRecords or paths; ``initial`` and ``kwargs`` go to
    :func:`identify`. With a single run the summary's half-widths are that
    run's own 95 % interval.
    """
    from scipy.special import stdtrit  # Student t quantile (lighter than scipy.stats)

    import os

    if isinstance(records, (str, bytes, os.PathLike, RigRecord)):
        raise InputError("identify_runs takes a list of records or paths; for one record use identify()")
    records = list(records)
    if not records:
        raise InputError("identify_runs needs at least one record")
    fits = tuple(identify(r, initial, **kwargs) for r in records)
    ok = [f for f in fits if f.success]
    left_out = f"; {len(fits) - len(ok)} run(s) not identified, left out" if len(ok) < len(fits) else ""
    if not ok:
        mean = sd = hw = np.full(3, math.nan)
        method = "no run could be identified"
    else:
        est = np.array([f.estimates for f in ok])
        mean = est.mean(axis=0)
        if len(ok) >= 2:
            sd = est.std(axis=0, ddof=1)
            hw = float(stdtrit(len(ok) - 1, 0.975)) * sd / math.sqrt(len(ok))
            method = f"t-distribution over the {len(ok)} run means, t(0.975, {len(ok) - 1}) s / sqrt(N){left_out}"
            if not np.all(hw > 0):
                # runs that agree exactly (the same record twice) have no spread: never an interval of +- 0
                own = np.max([f.half_widths for f in ok], axis=0)
                hw = np.where(hw > 0, hw, own)
                method += ("; where the runs agree exactly (the same record twice?), the largest of the runs' "
                           "own 95 % intervals")
        else:
            sd = np.full(3, math.nan)
            hw = ok[0].half_widths
            method = f"single run: the fit's own 95 % interval{left_out}"
    return RunsSummary(runs=fits, inertia=float(mean[0]), viscous_drag=float(mean[1]), coulomb_torque=float(mean[2]),
                       inertia_ci95=float(hw[0]), viscous_drag_ci95=float(hw[1]), coulomb_torque_ci95=float(hw[2]),
                       inertia_sd=float(sd[0]), viscous_drag_sd=float(sd[1]), coulomb_torque_sd=float(sd[2]),
                       method=method)
