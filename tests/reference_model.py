"""Independent reference implementation of the thesis's Appendix C simulator.

Written from the thesis text only (A. Antonini, "Characterization of
Synchronizer Performance for a Clutchless Transmission", MIT 2016, Table 3,
section 5.1.2 and Appendix C, ``simul_veh.m`` / ``diff_e_veh.m`` /
``events_veh.m``). It deliberately imports nothing from ``synchrosim``: the
constants below are typed in again from the thesis, and the model is
integrated numerically (scipy ``solve_ivp``, DOP853, rtol 1e-13) instead of
in closed form, so that agreement with the library is evidence, not an echo.

Model (Appendix C, diff_e_veh.m)::

    wh0 = rpm_init*pi/30 / ratio(shiftFrom)
    dir = +1 (upshift) / -1 (downshift)
    wg0 = wh0 + dir*delta*pi/30 / ratio(shiftTo)
    Ts  = dir*N_c*mu_c*R_c*F / sin(alpha_c)        synchronization torque
    Tf  = mu_s*F*R_s                               sleeve / fork friction
    Jg  = 0.1052 r_et^2,  Jh = 7.2028              (r_et = ratio(shiftTo))
    Tdg = 0.1526 r_et wg + 35.0141 r_et            engine drag on the gear
    Tdh = 0.000137 wh^2 + 0.01045 wh + 9.5982      car drag on the hub
    Jg wg' = -Ts - Tdg,   Jh wh' = Ts - Tdh - Tf

Unlike Appendix C (which returns t(end) = 0.51 s when no event fires and, run
in Octave, misses events inside its first 1 ms output step), the run stops at
the first of three terminal events, each detected by solve_ivp and then
polished by Newton iteration on freshly integrated (error-controlled) steps,
see ``_polish_event``:

* ``synced``       the gap wg - wh reaches 0 (sync time),
* ``gear_stopped`` wg reaches 0 (engine stalls; the drag law holds for
  forward rotation only),
* ``hub_stopped``  wh reaches 0 (car stops),

or ``horizon`` if none fires before the horizon.

Numerics: by default the states are the speed changes dwg = wg - wg0 and
dwh = wh - wh0 (integrated from 0) rather than the speeds, so the gap
g = g0 + dwg - dwh, whose zero is the quantity of interest, and the kinetic
energy changes J dw (w0 + dw/2) of Eq. (20) are not differences of large,
nearly equal numbers. ``form="speeds"`` integrates (wg, wh) as Appendix C
does; the tests use it as a self-check of the reference.
Four extra states integrate the energies (thesis Eqs. 18-19 and their split):

    E_cone  = int Ts (wg - wh) dt      heat of the friction cones (>= 0)
    E_fork  = int Tf wh dt             sleeve / fork friction
    E_D,E   = int Tdg wg dt            engine drag, Eq. (18)
    E_D,C   = int Tdh wh dt            car drag, Eq. (19)

Eq. (20), E_dis = (-dEk,E - E_D,E) - (dEk,C + E_D,C), is computed from the
speed changes; by energy conservation it must equal E_cone + E_fork (``heat``).

Besides the model, this module holds the case sets (the thesis's figure grids,
seeded random shifts) and a comparison harness that is handed the library's
``solve_batch`` as an argument, so the module itself never imports synchrosim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["THESIS", "APPENDIX_C_HORIZON", "RefResult", "ReferenceShift", "reference_shift", "status_at",
           "figure_grids", "random_cases", "compare_with_library", "Comparison", "rel_err",
           "ENERGY_COLUMNS", "energy_floor"]

#: The thesis's constants, typed from Appendix C / Table 3 / section 5.1.2 (SI unless noted).
THESIS = {
    "ratios": (3.077, 2.185, 1.626, 1.286, 1.028, 0.839, 0.69),   # Appendix C, gears 1..7
    "alpha_c_deg": 6.55,          # cone angle
    "mu_s": 0.12,                 # sleeve / fork friction coefficient
    "sleeve_diameter_mm": 112.17,  # R_s = 112.17/2/1000 m
    "J_E": 0.1052,                # engine inertia [kg m^2], Jg = J_E r^2
    "c_eng_lin": 0.1526,          # Tdg = 0.1526 r wg + 35.0141 r (thesis reflection)
    "c_eng_const": 35.0141,
    "J_h": 7.2028,                # car inertia reflected on the hub [kg m^2]
    "k2": 0.000137, "k1": 0.01045, "k0": 9.5982,   # car drag on the hub
    "mu_c": 0.10, "cone_diameter_mm": 84.1, "n_cones": 3,   # default synchronizer
    "friction_area_mm2": 7250.0,  # SEED_NOTES 6: reproduces Table 4 with the Fig. 5-4 shift
    # the area follows the geometry, A = n_cones pi D_m b_w (issue 8): b_w gives 7250 mm^2 at 3 x 84.1 mm
    "cone_width_mm": 7250.0 / (3.0 * math.pi * 84.1),
}

RPM = math.pi / 30.0
EVENT_NAMES = ("synced", "gear_stopped", "hub_stopped")


@dataclass
class RefResult:
    """Outcome of one reference run up to ``horizon``."""

    status: str                 # 'synced', 'gear_stopped', 'hub_stopped' or 'horizon'
    t_event: float              # time of the first event; math.inf if none before the horizon
    t_end: float                # t_event, or the horizon
    horizon: float
    omega_gear_end: float
    omega_hub_end: float
    omega_gear0: float
    omega_hub0: float
    cone_friction_energy: float
    fork_loss_energy: float
    engine_drag_energy: float
    car_drag_energy: float
    engine_kinetic_change: float
    car_kinetic_change: float
    energy_dissipated: float    # Eq. (20) from kinetic changes and drag integrals
    gear_inertia: float
    hub_inertia: float
    nfev: int = 0
    extra: dict = field(default_factory=dict)
    friction_area_mm2: float = THESIS["friction_area_mm2"]   # n_cones pi D_m b_w of the run's synchronizer

    @property
    def synced(self) -> bool:
        return self.status == "synced"

    @property
    def t_sync(self):
        return self.t_event if self.status == "synced" else None

    @property
    def kinetic_scale(self) -> float:
        """Sum of the kinetic energies involved [J]: the scale of Eq. (20)'s cancellation."""
        return 0.5 * self.gear_inertia * max(self.omega_gear0 ** 2, self.omega_gear_end ** 2) + \
            0.5 * self.hub_inertia * max(self.omega_hub0 ** 2, self.omega_hub_end ** 2)

    @property
    def heat(self) -> float:
        """Cone friction + fork loss [J]: what Eq. (20) must equal by energy
        conservation, free of its cancellation of large kinetic energies."""
        return self.cone_friction_energy + self.fork_loss_energy

    def specific_power(self, area_mm2: float = None, *, from_heat=False) -> float:
        """Eq. (20) energy (or ``heat``) / (area * t_sync) [W/mm^2]; NaN unless synced at t > 0.
        The area is the run's own n_cones pi D_m b_w unless given."""
        if area_mm2 is None:
            area_mm2 = self.friction_area_mm2
        if not self.synced or self.t_event <= 0:
            return math.nan
        e = self.heat if from_heat else self.energy_dissipated
        return e / (area_mm2 * self.t_event)


def status_at(ref: RefResult, horizon: float) -> str:
    """Status the reference would report for a shorter horizon (first-event semantics)."""
    if horizon > ref.horizon:
        raise ValueError("status_at needs horizon <= the horizon the reference ran to")
    return ref.status if ref.t_event <= horizon else "horizon"


class ReferenceShift:
    """One shift's ODE, assembled from the thesis's Appendix C."""

    def __init__(self, shift_from, shift_to, *, engine_rpm, delta_rpm, fork_force_n,
                 mu_cone=THESIS["mu_c"], cone_diameter_mm=THESIS["cone_diameter_mm"],
                 n_cones=THESIS["n_cones"]):
        ratios = THESIS["ratios"]
        shift_from, shift_to = int(shift_from), int(shift_to)
        if not (1 <= shift_from <= 7 and 1 <= shift_to <= 7 and shift_from != shift_to):
            raise ValueError("gears must be two different integers in 1..7")
        self.direction = 1.0 if shift_to > shift_from else -1.0
        r_from, r_et = ratios[shift_from - 1], ratios[shift_to - 1]
        self.r_et = r_et
        self.wh0 = float(engine_rpm) * RPM / r_from
        self.gap0 = self.direction * float(delta_rpm) * RPM / r_et
        self.wg0 = self.wh0 + self.gap0
        # constant per-newton torques (Appendix C)
        alpha = THESIS["alpha_c_deg"] * math.pi / 180.0
        r_c = float(cone_diameter_mm) / 2.0 / 1000.0
        self.ts_per_n = self.direction * float(n_cones) * float(mu_cone) * r_c / math.sin(alpha)
        self.friction_area_mm2 = float(n_cones) * math.pi * float(cone_diameter_mm) * THESIS["cone_width_mm"]
        self.tf_per_n = THESIS["mu_s"] * THESIS["sleeve_diameter_mm"] / 2.0 / 1000.0
        self.jg = THESIS["J_E"] * r_et ** 2
        self.jh = THESIS["J_h"]
        self.cg1 = THESIS["c_eng_lin"] * r_et
        self.cg0 = THESIS["c_eng_const"] * r_et
        self.k2, self.k1, self.k0 = THESIS["k2"], THESIS["k1"], THESIS["k0"]
        if callable(fork_force_n):
            self.force = fork_force_n
            self.constant_force = None
        else:
            f = float(fork_force_n)
            self.force = lambda t, _f=f: _f
            self.constant_force = f

    # drag laws (forward rotation)
    def tdg(self, wg):
        return self.cg1 * wg + self.cg0

    def tdh(self, wh):
        return (self.k2 * wh + self.k1) * wh + self.k0

    def _rhs_increments(self, t, y):
        dwg_, dwh_ = y[0], y[1]
        wg = self.wg0 + dwg_
        wh = self.wh0 + dwh_
        f = self.force(t)
        ts = self.ts_per_n * f
        tf = self.tf_per_n * f
        tdg = self.tdg(wg)
        tdh = self.tdh(wh)
        gap = self.gap0 + (dwg_ - dwh_)
        return [(-ts - tdg) / self.jg, (ts - tdh - tf) / self.jh,
                ts * gap, tf * wh, tdg * wg, tdh * wh]

    def _rhs_speeds(self, t, y):
        wg, wh = y[0], y[1]
        f = self.force(t)
        ts = self.ts_per_n * f
        tf = self.tf_per_n * f
        tdg = self.tdg(wg)
        tdh = self.tdh(wh)
        return [(-ts - tdg) / self.jg, (ts - tdh - tf) / self.jh,
                ts * (wg - wh), tf * wh, tdg * wg, tdh * wh]

    def run(self, horizon, *, form="increments", rtol=1e-13, atol=1e-12, breakpoints=()) -> RefResult:
        """Integrate to the first event or ``horizon`` [s].

        ``form="increments"`` integrates the speed changes (dwg, dwh) from 0;
        ``form="speeds"`` integrates (wg, wh) as Appendix C. ``atol`` is
        scaled: by the initial gap for the increments (so a 0.01 rpm deficit
        is resolved as well as a 500 rpm one), by the initial speed for the
        speeds, and by the initial power times one second for the energies.
        ``breakpoints`` are times where a time-varying force has kinks; the
        integration restarts there.
        """
        horizon = float(horizon)
        wg0, wh0, g0 = self.wg0, self.wh0, self.gap0
        f0 = self.force(0.0)
        w_scale = max(abs(wg0), abs(wh0), 1.0)
        gap_scale = max(abs(g0), 1e-300)
        p_scale = max(abs(self.ts_per_n * f0 * g0) + abs(self.tf_per_n * f0 * wh0)
                      + abs(self.tdg(wg0) * wg0) + abs(self.tdh(wh0) * wh0), 1.0)
        if form == "increments":
            rhs = self._rhs_increments
            y0 = np.zeros(6)
            atol_v = np.array([atol * gap_scale, atol * gap_scale] + [atol * p_scale] * 4)

            def ev_gap(t, y):
                return g0 + (y[0] - y[1])

            def ev_gear(t, y):
                return wg0 + y[0]

            def ev_hub(t, y):
                return wh0 + y[1]

            def increments(y):
                return y[0], y[1]
        elif form == "speeds":
            rhs = self._rhs_speeds
            y0 = np.array([wg0, wh0, 0.0, 0.0, 0.0, 0.0])
            atol_v = np.array([atol * w_scale, atol * w_scale] + [atol * p_scale] * 4)

            def ev_gap(t, y):
                return y[0] - y[1]

            def ev_gear(t, y):
                return y[0]

            def ev_hub(t, y):
                return y[1]

            def increments(y):
                return y[0] - wg0, y[1] - wh0
        else:
            raise ValueError("form must be 'increments' or 'speeds'")
        events = [ev_gap, ev_gear, ev_hub]
        # every event is linear in the state: e(y) = const + coef . y
        ev_const = [float(ev(0.0, np.zeros(6))) for ev in events]
        ev_coef = [np.array([ev(0.0, np.eye(6)[i]) for i in range(6)]) - cst
                   for ev, cst in zip(events, ev_const)]
        for ev in events:
            ev.terminal = True
        ev_gear.direction = -1.0
        ev_hub.direction = -1.0

        status, t_event, t_end, y_end, nfev = "horizon", math.inf, horizon, y0, 0
        if g0 == 0.0:
            # Appendix C never fires its event here (SEED_NOTES 7); the answer is 0 s.
            status, t_event, t_end = "synced", 0.0, 0.0
        else:
            edges = sorted({0.0, horizon, *[float(b) for b in breakpoints if 0.0 < b < horizon]})
            y = y0
            for t_a, t_b in zip(edges[:-1], edges[1:]):
                sol = solve_ivp(rhs, (t_a, t_b), y, method="DOP853", rtol=rtol, atol=atol_v,
                                events=events, dense_output=True)
                nfev += sol.nfev
                if sol.status == -1:
                    raise RuntimeError(f"reference integration failed: {sol.message}")
                hits = [(te[0], k) for k, te in enumerate(sol.t_events) if te.size]
                if hits:
                    te, k = min(hits)
                    te = float(te)
                    before = np.flatnonzero(sol.t < te)
                    j = before[-1] if before.size else 0
                    te, y = _polish_event(rhs, float(sol.t[j]), sol.y[:, j], te, ev_const[k],
                                          ev_coef[k], t_b, rtol, atol_v)
                    status, t_event, t_end = EVENT_NAMES[k], te, te
                    break
                y = sol.y[:, -1]
            y_end = y
        dwg, dwh = increments(y_end)
        if status == "synced":
            # at the meeting point both sides turn at one speed: split the residual gap
            resid = g0 + (dwg - dwh)
            dwg -= 0.5 * resid
            dwh += 0.5 * resid
        wg1, wh1 = wg0 + dwg, wh0 + dwh
        e_cone, e_fork, e_dg, e_dh = (float(v) for v in y_end[2:6])
        # kinetic changes from the increments: no cancellation of w1^2 - w0^2
        dke_e = 0.5 * self.jg * dwg * (2.0 * wg0 + dwg)
        dke_c = 0.5 * self.jh * dwh * (2.0 * wh0 + dwh)
        e_dis = (-dke_e - e_dg) - (dke_c + e_dh)      # Eq. (20)
        return RefResult(status=status, t_event=t_event, t_end=t_end, horizon=horizon,
                         omega_gear_end=float(wg1), omega_hub_end=float(wh1),
                         omega_gear0=wg0, omega_hub0=wh0,
                         cone_friction_energy=e_cone, fork_loss_energy=e_fork,
                         engine_drag_energy=e_dg, car_drag_energy=e_dh,
                         engine_kinetic_change=float(dke_e), car_kinetic_change=float(dke_c),
                         energy_dissipated=float(e_dis), gear_inertia=self.jg, hub_inertia=self.jh,
                         nfev=nfev, friction_area_mm2=self.friction_area_mm2)


def _polish_event(rhs, t_node, y_node, te, const, c, t_max, rtol, atol_v):
    """Locate an event to the integrator's accuracy, not the interpolant's.

    scipy finds events with brentq on the dense output (xtol = 4 eps *absolute*,
    i.e. only 1e-9 relative for a sync at 1 us) and DOP853's dense output is
    not error-controlled: inside a long step (a speed resting at equilibrium
    lets the step grow to seconds) it can be off by far more than rtol. Every
    event function here is linear in the state, e(y) = const + c.y, so Newton's
    method with e' = c.f(t, y) converges at once; each iterate integrates
    afresh from the last accepted step point ``t_node`` to the trial time, so
    e is evaluated on an error-controlled step end. Returns (te, y(te)).
    """
    eps = np.finfo(float).eps

    def state_at(t):
        if t <= t_node:
            return np.array(y_node, dtype=float)
        s = solve_ivp(rhs, (t_node, t), y_node, method="DOP853", rtol=rtol, atol=atol_v)
        if s.status != 0:
            raise RuntimeError(f"reference integration failed while polishing an event: {s.message}")
        return s.y[:, -1]

    y = state_at(te)
    for _ in range(8):
        g = const + float(np.dot(c, y))
        gp = float(np.dot(c, rhs(te, y)))
        if g == 0.0 or gp == 0.0 or not math.isfinite(gp):
            break
        t_new = min(max(te - g / gp, t_node), t_max)
        done = abs(t_new - te) <= 4 * eps * max(abs(te), 1e-300)
        te = t_new
        y = state_at(te)
        if done:
            break
    return te, y


def reference_shift(shift_from, shift_to, *, engine_rpm, delta_rpm, fork_force_n,
                    mu_cone=THESIS["mu_c"], cone_diameter_mm=THESIS["cone_diameter_mm"],
                    n_cones=THESIS["n_cones"], horizon_s=10.0, form="increments", rtol=1e-13,
                    atol=1e-12, breakpoints=()) -> RefResult:
    """Simulate one shift with the reference model (inputs in rpm, N, mm, as the library)."""
    m = ReferenceShift(shift_from, shift_to, engine_rpm=engine_rpm, delta_rpm=delta_rpm,
                       fork_force_n=fork_force_n, mu_cone=mu_cone, cone_diameter_mm=cone_diameter_mm,
                       n_cones=n_cones)
    return m.run(horizon_s, form=form, rtol=rtol, atol=atol, breakpoints=breakpoints)


# --------------------------------------------------------------------------- case sets

#: Appendix C's time limit (simul_veh.m: tf = 0.51).
APPENDIX_C_HORIZON = 0.51


def figure_grids(deficit_step=10.0):
    """Scenarios of the thesis's Figs. 5-5 .. 5-10 (section 5.2) as lists of input dicts.

    Deficits run 0..500 rpm in ``deficit_step``. Upshifts are 1->2 from
    9000 rpm, downshifts 2->1 from 2000 rpm (section 5.2); Figs. 5-7..5-10
    use 1500 N; the synchronizer is 3 cones, 84.1 mm, mu 0.10 unless varied.
    """
    deficits = np.arange(0.0, 500.0 + 1e-9, deficit_step)
    up = dict(shift_from=1, shift_to=2, engine_rpm=9000.0)
    down = dict(shift_from=2, shift_to=1, engine_rpm=2000.0)
    forces = np.arange(0.0, 3000.0 + 1e-9, 500.0)
    grids = {
        "fig5_5": [dict(up, delta_rpm=d, fork_force_n=f) for f in forces for d in deficits],
        "fig5_6": [dict(down, delta_rpm=d, fork_force_n=f) for f in forces for d in deficits],
        "fig5_7": [dict(down, engine_rpm=rpm, delta_rpm=d, fork_force_n=1500.0)
                   for rpm in np.arange(1500.0, 9000.0 + 1e-9, 500.0) for d in deficits],
        "fig5_8": [dict(up, delta_rpm=d, fork_force_n=1500.0, cone_diameter_mm=dia)
                   for dia in (60.0, 70.0, 80.0, 90.0, 100.0) for d in deficits],
        "fig5_9": [dict(up, delta_rpm=d, fork_force_n=1500.0, n_cones=n)
                   for n in (1, 2, 3, 4) for d in deficits],
        "fig5_10": [dict(up, delta_rpm=d, fork_force_n=1500.0, mu_cone=mu)
                    for mu in (0.06, 0.08, 0.10, 0.12, 0.14) for d in deficits],
    }
    for cases in grids.values():
        for c in cases:
            c.setdefault("mu_cone", THESIS["mu_c"])
            c.setdefault("cone_diameter_mm", THESIS["cone_diameter_mm"])
            c.setdefault("n_cones", THESIS["n_cones"])
    return grids


def random_cases(n, seed=20160516):
    """``n`` random shifts over all gear pairs 1..7, up and down (seeded).

    Forces 200-5000 N, mu 0.05-0.2, cone diameters 40-120 mm, 1-4 cones,
    deficits 5-800 rpm, engine 1500-9000 rpm; a downshift's deficit is kept
    below its target engine speed (else the gear would start at or below 0).
    """
    rng = np.random.default_rng(seed)
    ratios = THESIS["ratios"]
    out = []
    while len(out) < n:
        a, b = (int(g) for g in rng.choice(np.arange(1, 8), size=2, replace=False))
        case = dict(shift_from=a, shift_to=b, engine_rpm=float(rng.uniform(1500.0, 9000.0)),
                    delta_rpm=float(rng.uniform(5.0, 800.0)),
                    fork_force_n=float(rng.uniform(200.0, 5000.0)),
                    mu_cone=float(rng.uniform(0.05, 0.2)),
                    cone_diameter_mm=float(rng.uniform(40.0, 120.0)),
                    n_cones=int(rng.integers(1, 5)))
        if b < a and case["delta_rpm"] >= case["engine_rpm"] * ratios[b - 1] / ratios[a - 1]:
            continue
        out.append(case)
    return out


# --------------------------------------------------------------------------- comparison harness

#: Energy columns of ``synchrosim.solve_batch`` and the matching reference attributes.
ENERGY_COLUMNS = {
    # Eq. (20) is held to the reference's cone + fork heat, the same quantity by energy
    # conservation (checked inside the reference to 1e-11) but without Eq. (20)'s
    # cancellation: the reference's own Eq. (20) carries ~1e-13 of the kinetic
    # energies (its rtol), which is not small next to a tiny E_dis (E_dis = 0 at F = 0).
    "energy_dissipated_j": "heat",
    "cone_friction_energy_j": "cone_friction_energy",
    "fork_loss_energy_j": "fork_loss_energy",
    "engine_drag_energy_j": "engine_drag_energy",
    "car_drag_energy_j": "car_drag_energy",
}


def rel_err(a, b, floor=0.0):
    """|a - b| / max(|b|, floor); 0 when equal (also 0 == 0), inf when b == 0 != a."""
    a, b = float(a), float(b)
    if a == b:
        return 0.0
    den = max(abs(b), floor)
    return abs(a - b) / den if den > 0 else math.inf


def energy_floor(ref: RefResult, column: str) -> float:
    """Denominator floor [J] for relative energy errors, err = |a - b| / max(|b|, floor).

    The integrals (cone, fork, drags) are of one sign and need only a token
    floor (1e-9 J, for runs where they are exactly 0, e.g. zero force). The
    library's Eq. (20) subtracts kinetic energies of ~1e5 J and cannot be
    resolved below a few ulps of them in double precision, so its floor is 1e-7
    of the kinetic energies involved: at the 1e-8 tolerance the absolute
    allowance is 1e-15 of them (~9 ulps, ~4e-10 J for the thesis's shifts).
    """
    if column in ("energy_dissipated_j", "energy_dissipated"):
        return max(1e-9, 1e-7 * ref.kinetic_scale)
    return 1e-9


@dataclass
class Comparison:
    """Library vs reference on one case set, per horizon."""

    n: int
    horizons: tuple
    cases: list
    refs: list                      # long-horizon reference runs (first event)
    tsync_err: dict                 # horizon -> array of rel t_sync errors (synced cases)
    class_mismatch: dict            # horizon -> list of case indices (synced / not synced)
    status_mismatch: dict           # horizon -> list of (index, library status, expected status)
    stop_time_err: dict             # horizon -> array of rel t_end errors (stop events in horizon)
    horizon_as_tsync: dict          # horizon -> indices of not-synced rows with a finite t_sync
    energy_err: dict                # horizon -> {column: array of rel errors} (synced cases)
    end_state_err: dict             # horizon -> {column: array of rel errors} (not-synced cases)
    ambiguous: dict                 # horizon -> indices whose event is within 1e-9 of the horizon
    undetermined: list              # indices the long reference run could not decide

    def max_tsync_err(self, horizon=None):
        hs = self.horizons if horizon is None else (horizon,)
        errs = np.concatenate([self.tsync_err[h] for h in hs]) if hs else np.array([])
        return float(errs.max()) if errs.size else 0.0

    def median_tsync_err(self, horizon=None):
        hs = self.horizons if horizon is None else (horizon,)
        errs = np.concatenate([self.tsync_err[h] for h in hs]) if hs else np.array([])
        return float(np.median(errs)) if errs.size else 0.0


def compare_with_library(cases, solve_batch, horizons=(APPENDIX_C_HORIZON, 10.0), *,
                         long_horizon=1.0e4, check_end_state=True, params=None):
    """Run ``solve_batch`` (passed in: this module imports nothing from synchrosim) on
    ``cases`` at each horizon and compare with the reference.

    One reference run per case to ``long_horizon`` gives its first event; that
    decides the status at every shorter horizon: ``synced`` if the speeds meet
    by then, else ``not_synced_within_horizon`` if they meet later, else
    ``never_synchronizes`` (a speed reaches zero first). In this model every
    non-meeting run ends by a stop in finite time (an upshift's gear has a
    negative equilibrium speed, a downshift's hub always decelerates), so
    1e4 s decides every case of the thesis's ranges; one it does not is
    listed in ``undetermined``.
    """
    import pandas as pd

    cases = [dict(c) for c in cases]
    df = pd.DataFrame(cases)
    refs = [reference_shift(**c, horizon_s=max(long_horizon, max(horizons))) for c in cases]
    undetermined = [i for i, r in enumerate(refs) if r.status == "horizon"]
    res = dict(tsync_err={}, class_mismatch={}, status_mismatch={}, stop_time_err={},
               horizon_as_tsync={}, energy_err={}, end_state_err={}, ambiguous={})
    for h in horizons:
        out = solve_batch(df, horizon_s=h) if params is None else solve_batch(df, horizon_s=h, params=params)
        status = out["status"].to_numpy()
        t_sync = out["t_sync_s"].to_numpy(dtype=float)
        t_end = out["t_end_s"].to_numpy(dtype=float)
        ts_err, cls_bad, st_bad, stop_err, h_as_t, amb = [], [], [], [], [], []
        en_err = {k: [] for k in ENERGY_COLUMNS}
        en_err["specific_power_w_mm2"] = []
        end_err = {k: [] for k in ENERGY_COLUMNS}
        end_err["omega_gear_end_rad_s"] = []
        end_err["omega_hub_end_rad_s"] = []
        for i, r in enumerate(refs):
            if i in undetermined:
                continue
            if abs(r.t_event - h) <= 1e-9 * h:
                amb.append(i)
                continue
            ref_h = status_at(r, h)
            expected = ("synced" if ref_h == "synced" else
                        "not_synced_within_horizon" if r.status == "synced" else "never_synchronizes")
            lib_synced = status[i] == "synced"
            if lib_synced != (ref_h == "synced"):
                cls_bad.append(i)
            if status[i] != expected:
                st_bad.append((i, str(status[i]), expected))
            if not lib_synced and np.isfinite(t_sync[i]):
                h_as_t.append(i)
            if lib_synced and ref_h == "synced":
                ts_err.append(rel_err(t_sync[i], r.t_event))
                for col, attr in ENERGY_COLUMNS.items():
                    en_err[col].append(rel_err(out[col].iloc[i], getattr(r, attr), floor=energy_floor(r, col)))
                sp = r.specific_power(from_heat=True)
                lib_sp = float(out["specific_power_w_mm2"].iloc[i])
                sp_floor = energy_floor(r, "energy_dissipated_j") / (r.friction_area_mm2 * r.t_event) \
                    if r.t_event > 0 else 0.0
                en_err["specific_power_w_mm2"].append(
                    0.0 if (math.isnan(sp) and math.isnan(lib_sp)) else rel_err(lib_sp, sp, floor=sp_floor))
            elif ref_h in ("gear_stopped", "hub_stopped"):
                stop_err.append(rel_err(t_end[i], r.t_event))
            elif ref_h == "horizon" and not lib_synced and check_end_state:
                rh = reference_shift(**cases[i], horizon_s=h)
                if rh.status != "horizon":     # cannot happen (first-event semantics); be loud
                    st_bad.append((i, str(status[i]), f"reference run to {h} s ended {rh.status}"))
                    continue
                end_err["omega_gear_end_rad_s"].append(
                    rel_err(out["omega_gear_end_rad_s"].iloc[i], rh.omega_gear_end))
                end_err["omega_hub_end_rad_s"].append(
                    rel_err(out["omega_hub_end_rad_s"].iloc[i], rh.omega_hub_end))
                for col, attr in ENERGY_COLUMNS.items():
                    end_err[col].append(rel_err(out[col].iloc[i], getattr(rh, attr), floor=energy_floor(rh, col)))
                stop_err.append(0.0 if t_end[i] == h else rel_err(t_end[i], h))
        res["tsync_err"][h] = np.array(ts_err)
        res["class_mismatch"][h] = cls_bad
        res["status_mismatch"][h] = st_bad
        res["stop_time_err"][h] = np.array(stop_err)
        res["horizon_as_tsync"][h] = h_as_t
        res["energy_err"][h] = {k: np.array(v) for k, v in en_err.items()}
        res["end_state_err"][h] = {k: np.array(v) for k, v in end_err.items()}
        res["ambiguous"][h] = amb
    return Comparison(n=len(cases), horizons=tuple(horizons), cases=cases, refs=refs,
                      undetermined=undetermined, **res)
