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
   Intervals are estimate +- t(0.975, n - p) x standard error.

Several runs (:func:`identify_runs`) give each run's estimate and, as
Table 1, the mean over runs +- the 95 % half-width t(0.975, N - 1) s / sqrt(N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..errors import InputError, check_scalar
from .models import _between_samples_transpose, between_samples, evenly_sampled, simulate_spindle
from .records import RigRecord, load_record

__all__ = ["identify", "identify_runs", "Identification", "RunsSummary", "initial_estimate", "PARAMETERS"]

#: Parameter names, SI units and JSON key of each.
PARAMETERS = (("inertia", "kg m^2", "inertia_kg_m2"),
              ("viscous_drag", "N m s", "viscous_drag_n_m_s"),
              ("coulomb_torque", "N m", "coulomb_torque_n_m"))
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
    lag = max(3, int(round(window_s / dt)))
    for a, b in zip(bounds[:-1], bounds[1:]):
        if sgn[a] == 0 or b - a <= lag:
            continue
        i = np.arange(a, b - lag)
        j = i + lag
        rows.append(np.column_stack([w[j] - w[i], W[j] - W[i], sgn[a] * (t[j] - t[i])]))
        rhs.append(T[j] - T[i])
    if not rows:
        raise InputError(f"record '{record.label}': the spindle never turns clearly (largest |omega| = "
                         f"{float(np.max(np.abs(w))):.3g} rad/s, noise about {noise:.3g} rad/s); there is "
                         f"nothing to identify")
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
        record starts at rest, else fitted). [rad/s]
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
    message : str
        The optimizer's message.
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
        """A readable table of the estimates."""
        rec = self.record
        lines = [f"identification of {rec.label if rec else 'record'}: {self.n_samples} samples, "
                 f"residual RMS {self.residual_rms:.4g} rad/s" + ("" if self.success else "  [NOT CONVERGED]")]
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
    def estimates(self) -> np.ndarray:
        return np.array([self.inertia, self.viscous_drag, self.coulomb_torque])

    @property
    def half_widths(self) -> np.ndarray:
        return np.array([self.inertia_ci95, self.viscous_drag_ci95, self.coulomb_torque_ci95])

    def to_dict(self) -> dict:
        """``{"runs": [...], "summary": {...}}``, the JSON of ``synchrosim rig identify --json``."""
        s = {"n_runs": self.n_runs}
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
        lines = [f"{self.n_runs} run(s); mean +- 95 % half-width ({self.method}):"]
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
    :func:`~synchrosim.rig.models._noise_gains`, zero while the spindle
    sticks), so Cov = (J^T J)^-1 (s_v^2 J^T J + s_n^2 (G^T J)^T (G^T J)) (J^T J)^-1.
    s_n comes from the torque record's quiet parts; s_v^2 from the residuals
    less the part G n explains. With the fourth-order input
    (:func:`~synchrosim.rig.models.between_samples`, a linear map M of the
    samples) the noise enters through G M.
    """
    n, p = jac.shape
    bread = np.linalg.pinv(jac.T @ jac)
    rss = float(res @ res)
    if kind == "white":
        s2 = rss / (n - p)
        return s2 * bread, math.sqrt(s2), 0.0
    from .models import _gain_frobenius2, _gain_transpose, _motion_tails, _noise_gains

    J, D, C = theta[:3]
    sig_n = torque_noise(record.torque_nm)          # white-noise level of the torque input [N m]
    _, tail = _motion_tails(record.time_s, torque, J, D, C, omega0=omega0)
    a, c0, c1 = _noise_gains(record.time_s, tail, J, D)
    gtj = _gain_transpose(a, c0, c1, np.ascontiguousarray(jac))
    if corrected:                                   # the input is M tau: the noise enters through G M
        gtj = _between_samples_transpose(gtj)
    explained = sig_n ** 2 * _gain_frobenius2(a, c0, c1)
    s2v = max(rss - explained, 0.1 * rss) / (n - p)
    meat = s2v * (jac.T @ jac) + sig_n ** 2 * (gtj.T @ gtj)
    return bread @ meat @ bread, math.sqrt(s2v), sig_n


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
    t, w_meas, tau_measured = record.time_s, record.omega_rad_s, record.torque_nm
    tau = between_samples(tau_measured, t) if interpolation == "fourth-order" else tau_measured
    corrected = interpolation == "fourth-order" and t.size >= 3 and evenly_sampled(t)
    noise = speed_noise(w_meas)
    peak_tau = float(np.max(np.abs(tau)))
    if peak_tau <= 0:
        raise InputError(f"record '{record.label}': the force is zero throughout; nothing drives the spindle")
    if float(np.max(tau)) >= -float(np.min(tau)) and -float(np.min(w_meas)) > 2.0 * max(float(np.max(w_meas)), 0.0) \
            and -float(np.min(w_meas)) > 10.0 * noise:
        raise InputError(f"record '{record.label}': the spindle turns backwards against the pull (omega down to "
                         f"{float(np.min(w_meas)):.3g} rad/s); is the speed sensor's sign reversed?")
    if record.kind == "engagement":
        raise InputError(f"record '{record.label}' is an engagement (braking) record: the fork force does not "
                         f"drive the spindle as a string pull does; use 'synchrosim rig engage' for it")
    if initial is None:
        start = initial_estimate(record, torque=tau)
        source = "data"
    else:
        try:
            start = np.array([float(v) for v in initial], dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"initial = {initial!r}: expected (inertia, viscous_drag, coulomb_torque)") from None
        if start.shape != (3,):
            raise InputError(f"initial = {initial!r}: expected 3 values (inertia, viscous_drag, coulomb_torque)")
        for (name, unit, _), v in zip(PARAMETERS, start):
            check_scalar(f"initial {name}", v, lo=0.0, lo_open=True, unit=unit)
        start[2] = min(start[2], 0.5 * peak_tau)
        source = "user"
    w0_fixed, w0_start = _initial_speed_mode(record, initial_speed, noise)
    fit_w0 = w0_fixed is None
    log0 = np.log(start)
    w_scale = max(float(np.max(np.abs(w_meas))), 1e-9)

    def model(x):
        J, D, C = np.exp(x[:3])
        w0 = x[3] * w_scale if fit_w0 else w0_fixed
        return simulate_spindle(t, tau, J, D, C, omega0=w0)

    def residual(x):
        return model(x) - w_meas

    x0 = np.concatenate([log0, [w0_start / w_scale]]) if fit_w0 else log0
    sol = least_squares(residual, x0, method="trf", x_scale=1.0, diff_step=1e-7, xtol=1e-12, ftol=1e-12,
                        gtol=1e-12, max_nfev=max_nfev)
    if source == "user":
        # a user's start may lead into a poor local minimum: also start from the data and keep the better fit
        alt0 = np.log(initial_estimate(record, torque=tau))
        alt0 = np.concatenate([alt0, [w0_start / w_scale]]) if fit_w0 else alt0
        alt = least_squares(residual, alt0, method="trf", x_scale=1.0, diff_step=1e-7, xtol=1e-12, ftol=1e-12,
                            gtol=1e-12, max_nfev=max_nfev)
        if alt.cost < sol.cost * (1.0 - 1e-9):
            sol = alt
            source = "data (the given start led to a worse fit)"
    x = sol.x
    res = sol.fun
    n, p = res.size, x.size
    dof = n - p
    if dof < 1:
        raise InputError(f"record '{record.label}': {n} samples cannot fit {p} parameters")
    jac = _central_jacobian(residual, x)
    theta = np.exp(x[:3])
    # to natural parameters: d r / d theta = d r / d log theta / theta
    jac_nat = jac.copy()
    jac_nat[:, :3] = jac[:, :3] / theta
    if fit_w0:
        jac_nat[:, 3] = jac[:, 3] / w_scale
    w0_used = float(x[3] * w_scale if fit_w0 else w0_fixed)
    cov, sig_v, sig_n = _covariance(jac_nat, res, record, theta, covariance, w0_used, tau, corrected)
    se = np.sqrt(np.maximum(np.diag(cov)[:3], 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov[:3, :3] / np.outer(se, se)
    tq = float(stdtrit(dof, 0.975))
    w_sim = model(x)
    return Identification(
        inertia=float(theta[0]), viscous_drag=float(theta[1]), coulomb_torque=float(theta[2]),
        inertia_se=float(se[0]), viscous_drag_se=float(se[1]), coulomb_torque_se=float(se[2]),
        inertia_ci95=float(tq * se[0]), viscous_drag_ci95=float(tq * se[1]), coulomb_torque_ci95=float(tq * se[2]),
        correlation=corr, residual_rms=float(np.sqrt(np.mean(res ** 2))), n_samples=int(n), dof=int(dof),
        initial_speed=w0_used, initial_speed_fitted=fit_w0, speed_noise=sig_v, torque_noise=sig_n,
        covariance=covariance,
        start=tuple(float(v) for v in start), start_source=source, success=bool(sol.success),
        message=str(sol.message), nfev=int(sol.nfev), elapsed_s=_time.perf_counter() - t_start, record=record,
        time=t, omega_measured=w_meas, omega_simulated=w_sim, torque=tau_measured, interpolation=interpolation)


def _central_jacobian(fun, x, rel=1e-6):
    cols = []
    for i in range(x.size):
        h = rel * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        cols.append((fun(xp) - fun(xm)) / (2.0 * h))
    return np.column_stack(cols)


def identify_runs(records, initial=None, **kwargs) -> RunsSummary:
    """Identify every run and summarize them as Table 1: mean +- t(0.975, N-1) s / sqrt(N).

    ``records`` are RigRecords or paths; ``initial`` and ``kwargs`` go to
    :func:`identify`. With a single run the summary's half-widths are that
    run's own 95 % interval.
    """
    from scipy.special import stdtrit  # Student t quantile (lighter than scipy.stats)

    records = list(records)
    if not records:
        raise InputError("identify_runs needs at least one record")
    fits = tuple(identify(r, initial, **kwargs) for r in records)
    est = np.array([f.estimates for f in fits])
    mean = est.mean(axis=0)
    if len(fits) >= 2:
        sd = est.std(axis=0, ddof=1)
        hw = float(stdtrit(len(fits) - 1, 0.975)) * sd / math.sqrt(len(fits))
        method = f"t-distribution over the {len(fits)} run means, t(0.975, {len(fits) - 1}) s / sqrt(N)"
    else:
        sd = np.full(3, math.nan)
        hw = fits[0].half_widths
        method = "single run: the fit's own 95 % interval"
    return RunsSummary(runs=fits, inertia=float(mean[0]), viscous_drag=float(mean[1]), coulomb_torque=float(mean[2]),
                       inertia_ci95=float(hw[0]), viscous_drag_ci95=float(hw[1]), coulomb_torque_ci95=float(hw[2]),
                       inertia_sd=float(sd[0]), viscous_drag_sd=float(sd[1]), coulomb_torque_sd=float(sd[2]),
                       method=method)
