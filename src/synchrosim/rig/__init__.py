"""The test-rig workflow of the thesis's Sections 2-4: identify the spindle, validate the engagement model.

Quickstart::

    from synchrosim import rig

    run = rig.load_record("data0307_24.mat")        # thesis layout [time force angle omega]
    fit = rig.identify(run)                          # J, D, tau_C of Eq. (9), no guess needed
    print(fit.summary()); fit.plot("fit.png")        # as Fig. 3-2

    table1 = rig.identify_runs(["run1.mat", "run2.mat", "run3.mat"])   # mean +- 95 % CI, as Table 1
    check = rig.validate_engagement("data0307_20.mat", synchronizer=1, config=table1)
    print(check.summary()); check.plot("engage.png")  # as Figs. 4-1 to 4-4

    demo = rig.synth_pull("low", seed=1)             # SYNTHETIC record with known parameters

Layout: ``models`` (the exact integration of Eq. 9 over sampled inputs; the
pointwise equations are :mod:`synchrosim.physics.spindle`),
``records`` (MAT/CSV loading, validation, writing), ``identification``,
``engage``, ``synthetic`` (labelled synthetic records), ``cli``
(``synchrosim rig ...``), ``rig_report`` (the rig section of the thesis report).

Importing this package is cheap: the modules load on first use.
"""

from __future__ import annotations

_LAZY = {
    "RigRecord": "records", "load_record": "records", "write_record": "records",
    "record_from_arrays": "records", "load_record_bytes": "records", "load_record_text": "records",
    "identify": "identification", "identify_runs": "identification", "Identification": "identification",
    "RunsSummary": "identification", "initial_estimate": "identification",
    "validate_engagement": "engage", "EngagementValidation": "engage", "load_rig_configuration": "engage",
    "synth_pull": "synthetic", "synth_engagement": "synthetic",
    "simulate_spindle": "models", "simulate_engagement": "models", "spindle_acceleration": "models",
    "braking_torque_per_force": "models", "input_torque": "models", "spindle_speed": "models",
}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'synchrosim.rig' has no attribute {name!r}")


def __dir__():
    return __all__
