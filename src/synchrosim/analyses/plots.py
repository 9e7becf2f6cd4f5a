"""Plots of sweeps: curves for 1-D and few-curve 2-D sweeps, a heatmap otherwise."""

from __future__ import annotations

import numpy as np

from .. import scenario

__all__ = ["plot_sweep", "LABELS"]

#: Axis labels with units for sweep inputs (from :mod:`synchrosim.scenario`) and outputs.
LABELS = {
    **{i.name: scenario.plot_label(i.name) for i in scenario.INPUTS},
    "t_sync_s": "Synchronization time [ms]",
    "energy_dissipated_j": "Energy dissipated [J]", "cone_friction_energy_j": "Cone friction energy [J]",
    "fork_loss_energy_j": "Fork loss [J]", "specific_power_w_mm2": "Specific power [W/mm²]",
    "cone_specific_power_w_mm2": "Cone specific power [W/mm²]", "engine_rpm_end": "Engine speed at end [rpm]",
    "t_end_s": "End of run [ms]",
}
_SCALE = {"t_sync_s": 1e3, "t_end_s": 1e3}
_SHORT = {i.name: scenario.legend_symbol(i.name) for i in scenario.INPUTS}


def _label(ds, name):
    if name in LABELS:
        return LABELS[name]
    unit = ds[name].attrs.get("units", "")
    return f"{name} [{unit}]" if unit and unit != "1" else name


def _legend_text(ds, name, value):
    short, unit = _SHORT.get(name, (name, ds[name].attrs.get("units", "")))
    unit = "" if unit in ("", "1") else f" {unit}"
    return f"{short} = {value:g}{unit}"


def plot_sweep(ds, variable="t_sync_s", path=None, x=None, ax=None, title=None):
    """Plot one output of a 1-D or 2-D sweep.

    A 2-D sweep is drawn as curves against ``x`` (default: the dimension with
    more points), one per value of the other, when there are at most 12; as a
    heatmap otherwise. Points that did not synchronize are left out (t_sync
    is NaN there). Returns the Axes; with ``path`` the figure is written
    atomically.
    """
    import matplotlib

    if ax is None and path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dims = list(ds[variable].dims)
    if len(dims) not in (1, 2):
        raise ValueError(f"can plot 1-D or 2-D sweeps, this one has {len(dims)} dimensions: {dims}")
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(7.0, 4.4), constrained_layout=True)
    else:
        fig = ax.figure
    scale = _SCALE.get(variable, 1.0)
    da = ds[variable] * scale
    if len(dims) == 1:
        ax.plot(ds[dims[0]].values, da.values, "o-", ms=3)
        ax.set_xlabel(_label(ds, dims[0]))
    else:
        if x is None:
            x = max(dims, key=lambda d: ds.sizes[d])
        other = dims[1] if dims[0] == x else dims[0]
        if ds.sizes[other] <= 12:
            colors = plt.cm.viridis(np.linspace(0.0, 0.9, ds.sizes[other]))
            for c, val in zip(colors, ds[other].values):
                ax.plot(ds[x].values, da.sel({other: val}).values, "-", color=c,
                        label=_legend_text(ds, other, val))
            ax.legend(fontsize=8, ncol=2 if ds.sizes[other] > 6 else 1)
            ax.set_xlabel(_label(ds, x))
        else:
            arr = da.transpose(other, x).values
            mesh = ax.pcolormesh(ds[x].values, ds[other].values, arr, shading="auto", cmap="viridis")
            fig.colorbar(mesh, ax=ax, label=_label(ds, variable))
            ax.set_xlabel(_label(ds, x))
            ax.set_ylabel(_label(ds, other))
    if len(dims) == 1 or ax.get_ylabel() == "":
        ax.set_ylabel(_label(ds, variable))
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    if path is not None:
        from ..io import atomic_savefig

        atomic_savefig(fig, path)
        if own:
            plt.close(fig)
    return ax
