"""One shift, or a batch, under a friction law that is not constant: the two-inertia model
(:class:`synchrosim.models.TwoInertiaConePhase`) on the batched event solver, since mu(v, p, T) leaves the
cone phase no closed form.

:func:`resolve_friction` decides which path a shift takes: a constant law (the thesis's, the default, or
a built-in law whose terms are all zero) keeps the exact closed form and every result as before; any
other law runs here. The built-in laws share one compiled model whose kernel is kept on disk; a user's
law compiles its own in the process that first uses it.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError

__all__ = ["resolve_friction", "solve_law_rows", "law_shift", "friction_dict", "reported_friction"]


def resolve_friction(friction_law=None, friction_parameters=None, params=None):
    """The law a shift runs with: None for a constant one (the closed form's path), else a
    :class:`~synchrosim.params.friction_laws.FrictionSpec`, a :class:`~synchrosim.models.FrictionLaw` or a
    function of (v, p, T). ``friction_law`` None takes the parameter set's ``[friction]`` section;
    ``friction_parameters`` the law's coefficients by name (numbers SI, or "number unit" texts)."""
    from .params.friction_laws import FrictionSpec, friction_spec

    extra = dict(friction_parameters or {})
    if friction_law is None:
        friction_law = getattr(params, "friction", None)
        if friction_law is None:
            if extra:
                raise InputError(f"friction_parameters = {extra!r} need a friction_law (e.g. 'stribeck'); "
                                 f"the parameter set names none")
            return None
    if isinstance(friction_law, (str, FrictionSpec)):
        spec = friction_spec(friction_law, **extra)
        return None if spec.is_constant else spec
    if extra:
        raise InputError("friction_parameters go with a named law (a built-in's name or \"module:name\"); a "
                         "FrictionLaw object or a function carries its own")
    from .models import FrictionLaw

    if isinstance(friction_law, FrictionLaw) or callable(friction_law):
        return friction_law
    raise InputError(f"friction_law = {friction_law!r}: give a built-in law's name, \"module:name\", a "
                     f"synchrosim.models.FrictionLaw or a function of (v [m/s], p [Pa], T [degC])")


def reported_friction(friction_law, friction_parameters, params, law):
    """What a result says of its law: None when none was named (the thesis's constant mu_cone), else
    :func:`friction_dict` of the law as named (a constant one too)."""
    if law is not None:
        return friction_dict(law)
    named = friction_law if friction_law is not None else getattr(params, "friction", None)
    if named is None:
        return None
    from .params.friction_laws import friction_spec

    return friction_dict(friction_spec(named, **dict(friction_parameters or {})))


def friction_dict(law) -> dict:
    """The law as the results report it: {"law": name, its coefficients in the file's units}."""
    from .params.friction_laws import FrictionSpec

    if law is None:
        return {"law": "constant"}
    if isinstance(law, FrictionSpec):
        return law.to_dict()
    name = getattr(law, "name", None) or getattr(getattr(law, "py_func", law), "__name__", "user")
    return {"law": str(name)}


def _model_and_rows(law, params, si, thermal):
    from .models.friction import law_for
    from .models.two_inertia import two_inertia_cone_phase

    fl, values = law_for(law, si["mu_cone"])
    if params.synchronizer.cone_width is None and (values.get("pressure_slope") or 0.0) != 0.0:
        raise InputError("the friction law's pressure_slope needs the cone's pressure, and the parameter set has "
                         "no synchronizer.cone_width (give it, e.g. cone_width = \"9.15 mm\")")
    model = two_inertia_cone_phase(fl)
    P = model.scenario_parameters(params, si["shift_from"], si["shift_to"], si["engine_speed"],
                                  si["speed_deficit"], si["mu_cone"], si["cone_diameter"], si["n_cones"],
                                  thermal=thermal, **values)
    return model, P


def solve_law_rows(law, params, si, table, horizon_s, thermal=None, trace_times=None, scale=1.0):
    """Run validated SI scenario columns (the schema's SI names) under ``law`` and a force table
    ``(times [s], forces [N])`` (shared, or per row); returns the :class:`~synchrosim.solvers.generic.
    ModelRun`."""
    from .solvers import generic

    model, P = _model_and_rows(law, params, si, thermal)
    return generic.solve(model, P, table, horizon_s, trace_times=trace_times, scale=scale)


def law_shift(law, params, si, thermal, times, forces, horizon_s, traces, n_points) -> dict:
    """One shift under ``law``: the solver's results as :func:`synchrosim.api.simulate_shift` uses them
    (``status``, ``reason``, ``t_sync``, ``t_end``, the end speeds, the energy integrals), the traces on
    request (``time``, ``omega_gear``, ``omega_hub``, ``fork_force``, ``mu_cone``, ``ring_temperature_c``)
    and the stick phase's torques at the end (``hold_torque_nm``, ``static_torque_nm``)."""
    table = (np.asarray(times, dtype=float), np.asarray(forces, dtype=float))
    run = solve_law_rows(law, params, si, table, horizon_s, thermal)
    f = {k: float(v[0]) for k, v in run.final.items()}
    out = {"status": run.status[0], "reason_code": int(run.reason_code[0]), "t_end": float(run.t_end[0]),
           "t_sync": float(run.t_sync[0]), "omega_gear_end": f["omega_gear"], "omega_hub_end": f["omega_hub"],
           "hold_torque_nm": f["hold_torque"], "static_torque_nm": f["static_torque"],
           "heat_balance_j": f["heat_balance"], "mu_cone_end": f["mu_cone"]}
    for k in ("engine_kinetic_change", "engine_drag_energy", "car_kinetic_change", "car_drag_energy",
              "cone_friction_energy", "fork_loss_energy"):
        out[k] = f[k]
    t_end = out["t_end"]
    if traces and t_end > 0.0:
        grid = np.linspace(0.0, t_end, n_points)
        again = solve_law_rows(law, params, si, table, horizon_s, thermal, trace_times=grid)
        tr = again.traces
        out.update(time=grid, omega_gear=tr["omega_gear"][0], omega_hub=tr["omega_hub"][0],
                   fork_force=tr["fork_force"][0], mu_cone=tr["mu_cone"][0],
                   ring_temperature_c=tr["ring_temperature"][0])
        out["omega_gear_min"] = float(min(np.min(out["omega_gear"]), out["omega_gear_end"]))
    elif traces:
        out.update(time=np.zeros(1), omega_gear=np.array([out["omega_gear_end"]]),
                   omega_hub=np.array([out["omega_hub_end"]]), fork_force=np.array([float(forces[0])]),
                   mu_cone=np.array([out["mu_cone_end"]]), ring_temperature_c=np.array([f["ring_temperature"]]))
    return out
