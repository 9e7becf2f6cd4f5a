"""The result of one shift simulation: what happened, when, and the energies."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .status import CONE_STATUS_NAMES, INVALID

__all__ = ["ShiftEnergies", "ShiftResult", "STATUSES"]

#: What a shift can end as (the batch solver adds "invalid" for rows it could not run): from synchrosim.status.
STATUSES = tuple(name for code, name in enumerate(CONE_STATUS_NAMES) if code != INVALID)


@dataclass(frozen=True)
class ShiftEnergies:
    """Energies of a shift from t = 0 to the end of the run (Eqs. 17-20). [J], [W/mm^2]

    Attributes
    ----------
    energy_dissipated : float
        Eq. (20), E_dis = (-dE_k,E - E_D,E) - (dE_k,C + E_D,C): cone heat plus
        fork loss (SEED_NOTES 5). [J]
    cone_friction_energy : float
        Integral of tau_s |w_g - w_h| dt: the heat of the friction cones. [J]
    fork_loss_energy : float
        Integral of tau_f w_h dt: fork/sleeve friction. [J]
    engine_drag_energy : float
        Eq. (18), E_D,E = integral of tau_D,g w_g dt. [J]
    car_drag_energy : float
        Eq. (19), E_D,C = integral of tau_D,h w_h dt. [J]
    engine_kinetic_change, car_kinetic_change : float
        dE_k,E and dE_k,C. [J]
    specific_power : float
        E_dis / (A t_sync), NaN unless synced in t > 0 with a known area. [W/mm^2]
    cone_specific_power : float
        Cone friction energy / (A t_sync). [W/mm^2]
    """

    energy_dissipated: float
    cone_friction_energy: float
    fork_loss_energy: float
    engine_drag_energy: float
    car_drag_energy: float
    engine_kinetic_change: float
    car_kinetic_change: float
    specific_power: float = math.nan
    cone_specific_power: float = math.nan


@dataclass(frozen=True)
class ShiftResult:
    """What a shift simulation found.

    Attributes
    ----------
    status : str
        ``synced``, ``not_synced_within_horizon`` or ``never_synchronizes``.
    reason : str
        A sentence on why the run ended.
    t_sync : float or None
        Synchronization time, only when synced (never the horizon). [s]
    t_end : float
        End of the run: t_sync, the horizon, or the instant a speed reached zero. [s]
    omega_gear_end, omega_hub_end : float
        Gear and hub speeds at t_end. [rad/s]
    engine_rpm_end : float
        Engine speed at t_end, w_g r_to. [rpm]
    engine_rpm_min : float
        Lowest engine speed from t = 0 to t_end, w_g r_to. At constant force
        the gear side obeys a 1-D autonomous ODE, so its speed is monotone and
        this is min(start, end); for a time-varying force it is the minimum of
        the ODE trajectory. A downshift below the threshold force lets the
        engine fall before the speeds meet (thesis 7.2, SEED_NOTES 10):
        compare with ``params.vehicle.engine_idle_speed``. [rpm]
    engine_below_idle : bool
        Property: ``engine_rpm_min`` below the parameter set's idle speed.
    energies : ShiftEnergies
    time, omega_gear, omega_hub : numpy.ndarray or None
        Speed traces on request. [s], [rad/s], [rad/s]
    fork_force : numpy.ndarray or None
        Fork force at ``time``. [N]
    inputs : dict
        The scenario as given, in boundary units (rpm, N, mm).
    params : ParameterSet
        The parameter set used.
    solver : str
        ``closed_form``, ``batched`` (a ramp or a table) or ``ode``.
    force_profile : dict or None
        The fork force's profile: ``kind`` (``step``, ``ramp``, ``table`` or
        ``function``), its values with the units in the keys
        (``fork_force_n`` [N], ``force_rise_ms`` [ms], ``time_s`` [s],
        ``force_n`` [N]) and a ``description`` in words.
    """

    status: str
    reason: str
    t_sync: Optional[float]
    t_end: float
    omega_gear_end: float
    omega_hub_end: float
    engine_rpm_end: float
    energies: ShiftEnergies
    inputs: dict
    params: object = field(repr=False)
    solver: str = "closed_form"
    engine_rpm_min: float = math.nan
    time: Optional[np.ndarray] = field(default=None, repr=False)
    omega_gear: Optional[np.ndarray] = field(default=None, repr=False)
    omega_hub: Optional[np.ndarray] = field(default=None, repr=False)
    fork_force: Optional[np.ndarray] = field(default=None, repr=False)
    #: Friction area the specific powers use [mm^2] (None: the set has none), and where it comes
    #: from: "geometry" (n_cones pi D_m b_w) or "explicit" (the set's friction_area).
    friction_area_mm2: Optional[float] = None
    friction_area_source: Optional[str] = None
    #: The fork force's profile: ``kind`` (step | ramp | table | function), its values with units in
    #: the keys (``fork_force_n``, ``force_rise_ms``, ``time_s``, ``force_n``) and a ``description``.
    force_profile: Optional[dict] = field(default=None, repr=False)
    #: The ring's friction material (a Material), when one was given.
    material: object = field(default=None, repr=False, compare=False)
    #: The cone's friction law, {"law": name, coefficients in the file's units}, when one was named
    #: (None: the thesis's constant mu_cone).
    friction: Optional[dict] = None
    #: mu at the trace points, under a friction law that is not constant (else mu_cone throughout). [-]
    mu_trace: Optional[np.ndarray] = field(default=None, repr=False)
    #: The stick phase at sync, under a friction law that is not constant: the torque the cone must carry
    #: to keep the speeds together (``hold_torque_nm``), what it carries at rest (``static_torque_nm``,
    #: the law's mu at zero sliding speed) and whether it ``holds``.
    stick: Optional[dict] = None
    #: A clutchless shift with speed control (:func:`synchrosim.assist.simulate_assisted_shift`): the source,
    #: the timeline and the residual at the handover (:data:`synchrosim.assist.ASSIST_KEYS`); ``t_sync`` is
    #: then the synchronizer's time, from the handover.
    assist: Optional[dict] = None
    #: The source's torque [N m, engine shaft] and the engine speed [rpm] at the trace points.
    assist_traces: Optional[dict] = field(default=None, repr=False)

    @property
    def synced(self) -> bool:
        return self.status == "synced"

    @property
    def reason_name(self) -> str:
        """The reason's short name in :mod:`synchrosim.status` (e.g. ``speeds_met``, ``engine_stalls``)."""
        from .status import REASON_NAMES, REASON_TEXT

        return REASON_NAMES[REASON_TEXT.index(self.reason)] if self.reason in REASON_TEXT else ""

    @property
    def traces(self) -> dict:
        """The traces by name, units in the names, as the model declares its states:
        ``time_s``, ``omega_gear_rad_s``, ``omega_hub_rad_s``, ``gap_rad_s`` (w_g - w_h) and
        ``fork_force_n``; empty without traces."""
        if self.time is None:
            return {}
        out = {"time_s": self.time, "omega_gear_rad_s": self.omega_gear, "omega_hub_rad_s": self.omega_hub,
               "gap_rad_s": self.omega_gear - self.omega_hub, "fork_force_n": self.fork_force}
        if self.mu_trace is not None:
            out["mu_cone"] = self.mu_trace
        return out

    @property
    def events(self) -> list:
        """The event log of the run, as :class:`synchrosim.models.TwoInertiaConePhase` names its events:
        ``sync`` (the gap reaches 0), ``gear_stop`` (the engine stalls) or ``hub_stop`` (the car
        stops), each ``{"event", "t_s", "state_before", "state_after", "terminal"}`` with the
        state's speeds [rad/s] (the cone phase has no resets: before and after are the same). A run
        that ends at the horizon, or is decided there, logs no event."""
        name = {"speeds_met": "sync", "engine_stalls": "gear_stop", "vehicle_stops": "hub_stop"}.get(
            self.reason_name)
        if name is None:
            return []
        state = {"omega_gear_rad_s": self.omega_gear_end, "omega_hub_rad_s": self.omega_hub_end}
        return [{"event": name, "t_s": self.t_end, "state_before": dict(state), "state_after": dict(state),
                 "terminal": True}]

    @property
    def engine_idle_rpm(self) -> float:
        """The parameter set's engine idle speed (NaN if it has none). [rpm]"""
        idle = getattr(getattr(self.params, "vehicle", None), "engine_idle_speed", None)
        return math.nan if idle is None else float(idle) * 30.0 / math.pi

    @property
    def engine_below_idle(self) -> bool:
        """Whether the engine fell below the idle speed before the end of the run."""
        return bool(self.engine_rpm_min < self.engine_idle_rpm)

    def to_dict(self) -> dict:
        """JSON-ready summary (no traces), units in the key names."""
        e = self.energies

        def num(x):
            return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else float(x)

        return {
            "status": self.status,
            "reason": self.reason,
            "solver": self.solver,
            "inputs": self.inputs,
            "parameter_set": getattr(self.params, "name", None),
            "t_sync_s": num(self.t_sync),
            "t_end_s": num(self.t_end),
            "omega_gear_end_rad_s": num(self.omega_gear_end),
            "omega_hub_end_rad_s": num(self.omega_hub_end),
            "engine_rpm_end": num(self.engine_rpm_end),
            "engine_rpm_min": num(self.engine_rpm_min),
            "engine_idle_rpm": num(self.engine_idle_rpm),
            "engine_below_idle": self.engine_below_idle,
            "energy_dissipated_j": num(e.energy_dissipated),
            "cone_friction_energy_j": num(e.cone_friction_energy),
            "fork_loss_energy_j": num(e.fork_loss_energy),
            "engine_drag_energy_j": num(e.engine_drag_energy),
            "car_drag_energy_j": num(e.car_drag_energy),
            "engine_kinetic_change_j": num(e.engine_kinetic_change),
            "car_kinetic_change_j": num(e.car_kinetic_change),
            "specific_power_w_mm2": num(e.specific_power),
            "cone_specific_power_w_mm2": num(e.cone_specific_power),
            "friction_area_mm2": num(self.friction_area_mm2),
            "friction_area_source": self.friction_area_source,
            "force_profile": self.force_profile,
            "friction_law": self.friction or {"law": "constant"},
            **({"mu_cone_start": num(self.mu_trace[0]), "mu_cone_end": num(self.mu_trace[-1])}
               if self.mu_trace is not None else {}),
            **({"stick_" + k: (v if isinstance(v, bool) else num(v)) for k, v in self.stick.items()}
               if self.stick else {}),
            **{k: num(v) for k, v in self.cone_loads().items()},
            **({k: (v if isinstance(v, (str, bool)) or v is None else num(v)) for k, v in self.assist.items()}
               if self.assist else {}),
        }

    def cone_loads(self, thermal=None) -> dict:
        """Cone pressure, friction energy and peak power per area, the ring's bulk temperature at the end
        and the peak surface temperature (:func:`synchrosim.cone_loads.shift_loads`; the thermal file's
        values unless ``thermal`` is given); all None without traces, and only the ring's bulk temperature
        without a friction area."""
        from .cone_loads import LOAD_KEYS, shift_loads, thermal_for

        if self.time is None:
            return dict.fromkeys(LOAD_KEYS)
        return shift_loads(self, thermal if self.material is None else thermal_for(self.material, thermal))

    def to_pandas(self):
        """Speed traces as a DataFrame: time_s, omega_gear_rad_s, omega_hub_rad_s, fork_force_n (and mu_cone
        [-] under a friction law that is not constant; assist_torque_nm [N m, engine shaft] and engine_rpm with
        speed control)."""
        import pandas as pd

        if self.time is None:
            raise ValueError("this result has no traces: simulate with traces=True")
        cols = {
            "time_s": self.time,
            "omega_gear_rad_s": self.omega_gear,
            "omega_hub_rad_s": self.omega_hub,
            "fork_force_n": self.fork_force,
        }
        if self.mu_trace is not None:           # under a friction law that is not constant
            cols["mu_cone"] = self.mu_trace
        if self.assist_traces is not None:      # a clutchless shift with speed control
            cols["assist_torque_nm"] = self.assist_traces["assist_torque_nm"]
            cols["engine_rpm"] = self.assist_traces["engine_rpm"]
        return pd.DataFrame(cols)

    def summary(self) -> str:
        """A readable table of the result."""
        inp = self.inputs
        kind = "upshift" if inp["shift_to"] > inp["shift_from"] else "downshift"
        lines = [f"{kind} {inp['shift_from']} -> {inp['shift_to']}, engine {inp['engine_rpm']:g} rpm, "
                 f"deficit {inp['delta_rpm']:g} rpm, fork force {_force_text(inp, self.force_profile)}",
                 f"parameter set: {getattr(self.params, 'name', '?')}   solver: {self.solver}", ""]
        e = self.energies

        def row(label, value, unit, fmt="{:.6g}"):
            text = "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) \
                else fmt.format(value)
            lines.append(f"  {label:<34}{text:>14} {unit}")

        lines.append(f"  {'status':<34}{self.status:>14}")
        lines.append(f"  {'':<34}{self.reason}")
        row("synchronization time", None if self.t_sync is None else self.t_sync * 1e3, "ms")
        row("end of run", self.t_end * 1e3, "ms")
        row("gear speed at end", self.omega_gear_end, "rad/s")
        row("hub speed at end", self.omega_hub_end, "rad/s")
        row("engine speed at end", self.engine_rpm_end, "rpm", "{:.1f}")
        row("lowest engine speed", self.engine_rpm_min, "rpm", "{:.1f}")
        if self.engine_below_idle:
            when = "before sync" if self.synced else "before the end of the run"
            lines.append(f"  {'':<34}engine below idle ({self.engine_idle_rpm:.0f} rpm) {when}")
        if self.friction is not None and self.friction.get("law") != "constant":
            lines.append(f"  {'friction law':<34}{self.friction['law']:>14}")
        if self.mu_trace is not None:
            row("mu at start / at end", None, "")
            lines[-1] = f"  {'mu at start / at end':<34}{self.mu_trace[0]:>14.4f} / {self.mu_trace[-1]:.4f}"
        if self.stick:
            row("cone torque to hold at sync", self.stick["hold_torque_nm"], "N*m", "{:.4g}")
            row("cone torque at rest (static mu)", self.stick["static_torque_nm"], "N*m", "{:.4g}")
            lines.append(f"  {'':<34}{'the cone holds the speeds together' if self.stick['holds'] else 'the cone slips again: the static torque is too small'}")
        if self.assist:
            a = self.assist
            at = (f"{a['handover_time_ms']:g} ms" if a.get("handover_time_ms") else f"{a['handover_rpm']:g} rpm")
            lines.append(f"  {'speed control':<34}{a['assist']:>14} {a['assist_torque_nm']:g} N m, {a['controller']}, "
                         f"handover at {at}")
            row("torque ramp-down", a["t_ramp_down_s"] * 1e3, "ms")
            row("speed matching", None if a["t_speed_match_s"] is None else a["t_speed_match_s"] * 1e3, "ms")
            row("residual at handover", a["residual_rpm_at_handover"], "rpm", "{:.1f}")
            row("torque ramp-up", a["t_ramp_up_s"] * 1e3, "ms")
            row("whole shift", None if a["t_total_s"] is None else a["t_total_s"] * 1e3, "ms")
            row("torque hole", a["torque_hole_nms"], "N*m*s", "{:.4g}")
            row("source's work", a["assist_energy_j"], "J")
        row("energy dissipated (Eq. 20)", e.energy_dissipated, "J")
        row("  cone friction", e.cone_friction_energy, "J")
        row("  fork loss", e.fork_loss_energy, "J")
        row("engine drag energy (Eq. 18)", e.engine_drag_energy, "J")
        row("car drag energy (Eq. 19)", e.car_drag_energy, "J")
        row("specific power E_dis/(A t)", e.specific_power, "W/mm^2", "{:.4g}")
        row("cone specific power", e.cone_specific_power, "W/mm^2", "{:.4g}")
        row("friction area A" + (f" ({self.friction_area_source})" if self.friction_area_source else ""),
            self.friction_area_mm2, "mm^2", "{:.5g}")
        if self.time is not None:
            loads = self.cone_loads()
            row("max cone pressure", loads["max_cone_pressure_mpa"], "MPa", "{:.4g}")
            row("friction energy per area", loads["friction_energy_per_area_j_mm2"], "J/mm^2", "{:.4g}")
            row("peak friction power per area", loads["peak_friction_power_w_mm2"], "W/mm^2", "{:.4g}")
            row("ring temperature at end", loads["ring_temperature_end_c"], "degC", "{:.2f}")
            row("peak surface temperature", loads["peak_surface_temperature_c"], "degC", "{:.2f}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()

    def plot(self, ax=None, path=None):
        """Plot both speed traces against time, as the thesis's Fig. 5-4.

        Returns the matplotlib Axes; with ``path`` the figure is also written
        there (atomically).
        """
        if self.time is None:
            raise ValueError("this result has no traces: simulate with traces=True")
        import matplotlib

        if ax is None and path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        own = ax is None
        if own:
            fig, ax = plt.subplots(figsize=(7.0, 4.2), constrained_layout=True)
        else:
            fig = ax.figure
        t_ms = self.time * 1e3
        ax.plot(t_ms, self.omega_gear, "--", color="tab:blue", label="Engine side of synchro. (gear)")
        ax.plot(t_ms, self.omega_hub, "-.", color="tab:red", label="Wheels side of synchro. (hub)")
        if self.synced:
            # with speed control t_sync is the synchronizer's own time, from the handover: the speeds meet at t_end
            t_meet = self.t_end if self.assist else self.t_sync
            ax.axvline(t_meet * 1e3, color="0.5", lw=0.8)
            ax.annotate(f"t_sync = {self.t_sync * 1e3:.2f} ms", (t_meet * 1e3, self.omega_hub_end),
                        textcoords="offset points", xytext=(-10, 12), ha="right", fontsize=9)
            if self.assist and self.assist.get("t_speed_match_s") is not None:
                th = self.assist["t_speed_match_s"] * 1e3
                ax.axvline(th, color="0.7", lw=0.8, ls="--")
                ax.annotate("handover", (th, 1.0), xycoords=("data", "axes fraction"), textcoords="offset points",
                            xytext=(-4, -12), ha="right", fontsize=8, color="0.4")
        inp = self.inputs
        kind = "Upshift" if inp["shift_to"] > inp["shift_from"] else "Downshift"
        ax.set_title(f"{kind} {inp['shift_from']}\u2192{inp['shift_to']}: {inp['engine_rpm']:g} rpm, "
                     f"deficit {inp['delta_rpm']:g} rpm, {_force_text(inp, self.force_profile, short=True)}  "
                     f"[{self.status}]", fontsize=10)
        ax.set_xlabel("Time [ms]")
        ax.set_ylabel("Angular velocity [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=9)
        if path is not None:
            from .io import atomic_savefig

            atomic_savefig(fig, path)
            if own:
                plt.close(fig)
        return ax


def _force_text(inp, profile=None, short=False) -> str:
    f = inp.get("fork_force_n")
    kind = (profile or {}).get("kind")
    if kind == "ramp":
        return (f"{f:g} N after a {profile['force_rise_ms']:g} ms ramp" if short
                else profile["description"])
    if kind == "table" and not short:
        return profile["description"]
    return f"{f:g} N" if isinstance(f, (int, float)) else "time-varying force"


def energy_dissipated(engine_kinetic_change, engine_drag_energy, car_kinetic_change, car_drag_energy):
    """Eq. (20): E_dis = (-dE_k,E - E_D,E) - (dE_k,C + E_D,C). [J] (scalars or arrays)"""
    return (-engine_kinetic_change - engine_drag_energy) - (car_kinetic_change + car_drag_energy)


def energies_from(raw: dict, area_m2, t_sync) -> ShiftEnergies:
    """Build :class:`ShiftEnergies` (scalars) from solver outputs."""
    e_dis = energy_dissipated(raw["engine_kinetic_change"], raw["engine_drag_energy"],
                              raw["car_kinetic_change"], raw["car_drag_energy"])
    sp = cone_sp = math.nan
    if t_sync is not None and t_sync > 0 and area_m2:
        area_mm2 = area_m2 * 1e6
        sp = e_dis / (area_mm2 * t_sync)
        cone_sp = raw["cone_friction_energy"] / (area_mm2 * t_sync)
    return ShiftEnergies(
        energy_dissipated=float(e_dis), cone_friction_energy=float(raw["cone_friction_energy"]),
        fork_loss_energy=float(raw["fork_loss_energy"]), engine_drag_energy=float(raw["engine_drag_energy"]),
        car_drag_energy=float(raw["car_drag_energy"]), engine_kinetic_change=float(raw["engine_kinetic_change"]),
        car_kinetic_change=float(raw["car_kinetic_change"]), specific_power=float(sp),
        cone_specific_power=float(cone_sp))


