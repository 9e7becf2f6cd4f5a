"""The explorer's pages (Streamlit). Thin: every number comes from :mod:`synchrosim.app.logic`.

Pages: Shift, Sweep, Design check, Rig, Engagement, Robust design, Optimize and Compare designs, in one
navigation bar at the top; each page keeps its inputs in the sidebar and its results in the main area.
The Shift page's inputs are the scenario of the other pages too, and the
parameter set in use (built-in or uploaded on the Design check page) is
shared by all of them.

State: every page keeps its inputs when the user visits another page
(``persist_state="session"``, and the Shift page's values in
``session_state["values"]``). Inputs are moved by setting their widget keys
(Reset, a new parameter set, a loaded scenario), so the fields show what is
used. A number field takes any number and checks it here: a value outside
its range is not applied, the field goes back to the value in use and the
page says so next to the field (a browser-side bound would refuse it with
only a tooltip).
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import streamlit as st

from ..errors import InputError, SynchrosimError
from ..params import ParameterSet, load_params
from . import logic
from .server import MAX_UPLOAD_MB

__all__ = ["main", "shift_page", "sweep_page", "check_page", "rig_page", "engagement_page", "robust_page",
           "optimize_page", "compare_page", "PAGES"]

_HASH = {ParameterSet: repr}
_KEEP = "session"        # persist_state: inputs survive a visit to another page
_STATUS_COLOR = {"PASS": "green", "WARN": "orange", "FAIL": "red"}
_STATUS_BG = {"PASS": "#d4edda", "WARN": "#ffe8c2", "FAIL": "#f8d0d0"}
_SHIFT_STATUS = {"synced": ("green", "Synchronized"), "not_synced_within_horizon": ("orange", "Not synchronized "
                                                                                               "within the horizon"),
                 "never_synchronizes": ("red", "Never synchronizes"), "invalid": ("red", "Not solved")}


# --------------------------------------------------------------------------- cached library calls

@st.cache_data(max_entries=512, show_spinner=False, hash_funcs=_HASH)
def _shift(ps, items, table=None):
    return logic.run_shift(ps, dict(items), force_table=table)


@st.cache_data(max_entries=256, show_spinner=False, hash_funcs=_HASH)
def _shift_png(ps, items, table=None):
    out = _shift(ps, items, table)
    return logic.shift_figure_png(out.result) if out.result is not None else None


@st.cache_data(max_entries=64, show_spinner=False, hash_funcs=_HASH)
def _sweep(ps, base_items, dims, horizon_s):
    return logic.run_sweep(ps, dict(base_items), [tuple(d) for d in dims], horizon_s)


@st.cache_data(max_entries=128, show_spinner=False, hash_funcs=_HASH)
def _sweep_png(ps, base_items, dims, horizon_s, variable, title):
    ds = _sweep(ps, base_items, dims, horizon_s)
    return logic.sweep_figure_png(ds, variable, x=dims[0][0], title=title)


@st.cache_data(max_entries=64, show_spinner=False, hash_funcs=_HASH)
def _checks(ps, force, mu, delta):
    return logic.run_checks(ps, fork_force_n=force, mu_cone=mu, delta_rpm=delta)


@st.cache_data(max_entries=64, show_spinner=False, hash_funcs=_HASH)
def _sweepable(ps):
    return logic.sweepable(ps)


@st.cache_data(max_entries=128, show_spinner="Simulating the engagement…", hash_funcs=_HASH)
def _engagement(ps, items, dog_angle_deg, table=None):
    return logic.engagement_summary(ps, dict(items), dog_angle_deg, force_table=table)


@st.cache_data(max_entries=64, show_spinner=False, hash_funcs=_HASH)
def _engagement_pngs(ps, items, dog_angle_deg, table=None):
    out = _engagement(ps, items, dog_angle_deg, table)
    return logic.engagement_pngs(out["result"]) if out.get("result") is not None else None


@st.cache_data(max_entries=32, show_spinner="Simulating the engagements…", hash_funcs=_HASH)
def _engagement_mc(ps, items, samples, seed, table=None):
    return logic.engagement_monte_carlo_summary(ps, dict(items), samples, seed, force_table=table)


@st.cache_data(max_entries=32, show_spinner=False, hash_funcs=_HASH)
def _engagement_mc_png(ps, items, samples, seed, table=None):
    out = _engagement_mc(ps, items, samples, seed, table)
    return logic.monte_carlo_png(out["mc"]) if out.get("mc") is not None else None


# --------------------------------------------------------------------------- shared state

def _initial_params() -> ParameterSet:
    """The set named by ``SYNCHROSIM_APP_PARAMS`` (``synchrosim serve --params``), else the thesis's."""
    source = os.environ.get("SYNCHROSIM_APP_PARAMS") or None
    try:
        return load_params(source)
    except SynchrosimError:
        return load_params()


def _init_state() -> None:
    ss = st.session_state
    ss.setdefault("_last", {})        # widget key -> value in use (a rejected number goes back to it)
    ss.setdefault("_rejected", {})    # widget key -> why the typed number was not applied
    if "ps" not in ss:
        _use_params(_initial_params(), "start-up")


def _check_defaults(ps: ParameterSet) -> dict:
    sc = ps.scenario
    return {"ck_force": float(sc.fork_force), "ck_mu": float(ps.synchronizer.mu_cone),
            "ck_delta": round(sc.speed_deficit / logic.RPM, 6)}


def _optimize_defaults(ps: ParameterSet) -> dict:
    """The Optimize page's conditions (the set's scenario and mu_cone) and each variable's value when fixed."""
    sc = ps.scenario
    out = {"op_force": float(sc.fork_force), "op_mu": float(ps.synchronizer.mu_cone),
           "op_delta": round(sc.speed_deficit / logic.RPM, 6)}
    out.update({f"op_fixv_{k}": v for k, v in logic.optimize_set_values(ps).items()})
    return out


def _set_input(key: str, value) -> None:
    """Move a widget (its key) to ``value``: the field shows it at the next run."""
    ss = st.session_state
    ss[key] = value
    ss["_last"][key] = value
    ss["_rejected"].pop(key, None)


def _use_params(ps: ParameterSet, origin: str, text=None) -> None:
    """Make ``ps`` the parameter set in use and move the Shift and Design check inputs to its values.

    ``text`` is ``(file name, TOML text)`` of an uploaded set (kept for the scenario download).
    """
    ss = st.session_state
    ss["ps"] = ps
    ss["ps_origin"] = origin
    ss["ps_text"] = text
    ss["ps_warnings"] = logic.upload_warnings(ps)
    _apply_values(logic.input_defaults(ps))
    for key, value in {**_check_defaults(ps), **_optimize_defaults(ps)}.items():
        _set_input(key, value)


def _apply_values(values: dict) -> None:
    """The Shift page's inputs: the values behind the pages and the widgets that show them."""
    ss = st.session_state
    ss["values"] = dict(values)
    for spec in logic.ALL_INPUTS:
        v = values.get(spec.name)
        if spec.widget == "slider" and v is not None:
            v = int(v) if spec.integer else float(v)
        _set_input(f"in_{spec.name}", v)
    for key, v in _law_widget_values(values).items():
        _set_input(key, v)
    for key, v in _assist_widget_values(values).items():
        _set_input(key, v)


def _assist_widget_values(values: dict) -> dict:
    """What the speed control's fields show: the source, its torque limit (the source's own until set;
    the motor's while there is none), the handover residual, the controller and the checkbox."""
    d = logic.assist_defaults()
    source = logic.assist_of(values)
    torque = values.get("assist_torque_nm")
    if torque is None:
        torque = logic.assist_torque_default("motor" if source == "none" else source)
    return {"in_assist": source, "in_assist_torque_nm": float(torque),
            "in_assist_handover_rpm": float(values.get("assist_handover_rpm", d["assist_handover_rpm"])),
            "in_assist_controller": values.get("assist_controller") or d["assist_controller"],
            "in_assist_in_sync": bool(values.get("assist_in_sync", d["assist_in_sync"]))}


def _assist_source_changed() -> None:
    """on_change of the speed-control choice: a new source starts at its own torque limit."""
    ss = st.session_state
    source = ss["in_assist"]
    ss["values"]["assist"] = source
    ss["values"]["assist_torque_nm"] = None
    _set_input("in_assist_torque_nm", logic.assist_torque_default("motor" if source == "none" else source))
    ss.pop("scenario_msg", None)


def _law_widget_values(values: dict) -> dict:
    """What the friction law's fields show: the law and its coefficients (display units); a static
    coefficient that is not set shows μ_cone (the library's value for it)."""
    out = {"in_friction_law": values.get("friction_law", "constant")}
    for spec in logic.LAW_INPUTS.values():
        v = values.get(spec.name)
        out[f"in_{spec.name}"] = values.get("mu_cone") if v is None and spec.name == "law_mu_static" else v
    return out


def _law_of(values: dict) -> str:
    return values.get("friction_law") or "constant"


_MD_SPECIAL = re.compile(r"([\\`*_{}\[\]()#+\-.!|<>~:$])")


def _md(text: str) -> str:
    """Text from files and messages shown literally: Markdown's special characters escaped."""
    return _MD_SPECIAL.sub(r"\\\1", str(text))


def _msg(text) -> str:
    """A library message for the page: units written the explorer's way, Markdown escaped."""
    return _md(logic.pretty_units(text))


def _ps() -> ParameterSet:
    return st.session_state["ps"]


def _values() -> dict:
    return st.session_state["values"]


def _items(values: dict) -> tuple:
    return tuple(sorted(values.items()))


def _store(name: str, key: str) -> None:
    st.session_state["values"][name] = st.session_state[key]
    st.session_state.pop("scenario_msg", None)      # "restored" / "reset" no longer describes the inputs


def _reset_inputs() -> None:
    ss = st.session_state
    _use_params(_ps(), ss.get("ps_origin", ""), ss.get("ps_text"))
    table = ss.get("force_table")
    _use_constant_force()
    ss["scenario_msg"] = ("success", f"Every input is back at the values of '{_ps().name}'"
                          + (f" (the force table '{table.name}' is no longer used)" if table else "") + ".")


# --------------------------------------------------------------------------- fork force table

def _force_table():
    """The uploaded fork-force table in use (:class:`logic.ForceTableUpload`), or None: a constant force."""
    return st.session_state.get("force_table")


def _use_constant_force() -> None:
    """Back to the force and rise-time sliders; the table uploader is emptied (a new widget key)."""
    ss = st.session_state
    ss["force_table"] = None
    ss.pop("force_table_msg", None)
    ss["force_table_gen"] = ss.get("force_table_gen", 0) + 1


def _force_table_key() -> str:
    return f"force_table_file_{st.session_state.get('force_table_gen', 0)}"


def _load_force_table(key: str) -> None:
    """on_change of the force-table upload: use a valid table, refuse a bad one with the library's message."""
    ss = st.session_state
    up = ss.get(key)
    ss.pop("scenario_msg", None)
    if up is None:     # emptied (also on the way to a replacing file): the table in use stays, with its button
        return
    held = _force_table()
    try:
        table = logic.load_uploaded_force_table(up.name, up.getvalue())
    except SynchrosimError as e:
        still = (f"The force table '{held.name}' is still in use." if held is not None else
                 "The force stays constant (the sliders above).")
        ss["force_table_msg"] = ("error", f"{e}. {still}")
        return
    ss["force_table"] = table
    ss["force_table_msg"] = ("success", f"'{up.name}' is in use: {table.text()}.")


def _force_table_inputs() -> None:
    """The table upload, what is in use, and the way back to a constant force (in the sidebar)."""
    ss = st.session_state
    table = _force_table()
    key = _force_table_key()
    st.file_uploader("Fork force table (CSV: time_s, force_n)", key=key, on_change=_load_force_table, args=(key,),
                     max_upload_size=MAX_UPLOAD_MB,
                     help=f"A CSV with the columns time_s [s] and force_n [N] (at most "
                          f"{logic.MAX_FORCE_TABLE_UPLOAD_BYTES // 1024 ** 2} MB): the force is linear between "
                          f"its points and held after the last one, as `synchrosim shift --force-table`. It "
                          f"replaces the fork force and rise-time sliders.")
    msg = ss.get("force_table_msg")
    if msg and msg[0] == "error":
        st.error(_msg(msg[1]), icon=":material/block:")
    if table is not None:
        st.info(f"Force table **{_md(table.name)}** in use ({_msg(table.text())}): the fork force and rise-time "
                f"sliders do not apply.", icon=":material/table_chart:")
        st.button("Use a constant force", key="force_table_off", on_click=_use_constant_force,
                  icon=":material/undo:", help="Forget the table: the fork force and rise-time sliders apply again.")


# --------------------------------------------------------------------------- checked number fields

def _g(x) -> str:
    if x is None:
        return "empty"
    return f"{x:g}" if isinstance(x, (int, float)) else str(x)


def _schema_rule(name: str) -> dict:
    """The allowed range of scenario input ``name`` as a :func:`logic.number_problem` rule."""
    from .. import scenario

    w = scenario.widget_spec(name)
    rule = dict(lo=w["allowed_lo"], lo_open=w["lo_open"], unit=w["unit"])
    if w["allowed_hi"] is not None:
        rule.update(hi=w["allowed_hi"], hi_open=w["hi_open"])
    if w["integer"]:
        rule["integer"] = True
    return rule


def _number_changed(key: str, label: str, rule: dict, name) -> None:
    """on_change of a number field: apply the typed value, or put the field back and say why."""
    ss = st.session_state
    new = ss.get(key)
    problem = logic.number_problem(new, **rule)
    if problem:
        old = ss["_last"].get(key)
        ss[key] = old
        ss["_rejected"][key] = (f"{label} = {_g(new)} was not applied: {problem}. The field is back at {_g(old)}, "
                                f"the value in use.")
        return
    ss["_rejected"].pop(key, None)
    ss["_last"][key] = new
    if name is not None:
        _store(name, key)


def _number(label: str, key: str, default, *, rule: dict, step, fmt=None, help=None, name=None, persist=True,
            placeholder=None):
    """A number field that takes any number and applies only allowed ones (see the module's docstring)."""
    ss = st.session_state
    kw = dict(key=key, step=step, help=help, on_change=_number_changed, args=(key, label, rule, name),
              placeholder=placeholder)
    if fmt:
        kw["format"] = fmt
    if persist:
        kw["persist_state"] = _KEEP
    value = st.number_input(label, value=default, **kw)
    ss["_last"][key] = value
    why = ss["_rejected"].get(key)
    if why:
        st.error(_msg(why), icon=":material/block:")
    return value


def _rejections(prefixes) -> None:
    """In the main area: which typed numbers of this page were not applied."""
    why = [m for k, m in st.session_state["_rejected"].items() if k.startswith(prefixes)]
    if why:
        st.warning("Input not applied, the results use the previous value: " + "; ".join(_msg(m) for m in why),
                   icon=":material/block:")


# --------------------------------------------------------------------------- widgets

def _input(spec: logic.InputSpec, value, n_gears: int, ratios=(), disabled: bool = False):
    key = f"in_{spec.name}"
    if spec.widget == "number":
        rule = dict(lo=spec.lo, hi=spec.hi, lo_open=spec.lo_open, hi_open=spec.hi_open, integer=spec.integer,
                    optional=spec.optional, unit=spec.unit)
        default = None if value is None else (int(value) if spec.integer else float(value))
        return _number(spec.full_label, key, default, rule=rule, step=int(spec.step) if spec.integer else
                       float(spec.step), fmt=None if spec.integer else spec.fmt, help=spec.help or None,
                       name=spec.name, persist=False, placeholder="not set" if spec.optional else None)
    common = dict(key=key, help=spec.help or None, on_change=_store, args=(spec.name, key), disabled=disabled)
    label = spec.full_label
    if spec.widget == "gear":
        options = list(range(1, n_gears + 1))
        index = options.index(int(value)) if int(value) in options else 0
        common["help"] = (spec.help + " Ratios: " +
                          ", ".join(f"{g}: {r:.3f}" for g, r in zip(options, ratios)) + ".")
        return st.selectbox(label, options, index=index, **common)
    if spec.widget == "slider":
        if spec.integer:
            return st.slider(label, int(spec.lo), int(spec.hi), int(value), int(spec.step), **common)
        return st.slider(label, float(spec.lo), float(spec.hi), float(value), float(spec.step), format=spec.fmt,
                         **common)
    raise ValueError(f"unknown widget kind {spec.widget!r}")


def _shift_inputs(assist: bool = False) -> dict:
    """The scenario and synchronizer inputs in the sidebar (the Shift, Engagement pages); ``assist``: with
    the speed control before the synchronizer (the Shift page's)."""
    ps = _ps()
    values = _values()
    ss = st.session_state
    for spec in logic.ALL_INPUTS:     # a key left from a visit to another page must not override the values
        key = f"in_{spec.name}"
        if key in ss and ss[key] != values.get(spec.name):
            _set_input(key, values.get(spec.name))
    for key, want in {**_law_widget_values(values), **_assist_widget_values(values)}.items():   # the same for
        if key in ss and ss[key] != want:                                       # the law's and assist's fields
            _set_input(key, want)
    specs = logic.input_specs(ps, values)
    n, ratios = ps.gearbox.n_gears, ps.gearbox.ratios
    sb = st.sidebar
    with sb:
        st.markdown("**Scenario**")
        c1, c2 = st.columns(2)
        with c1:
            _input(specs["shift_from"], values["shift_from"], n, ratios)
        with c2:
            _input(specs["shift_to"], values["shift_to"], n, ratios)
        assisted = assist and logic.assist_of(values) != "none"
        _input(specs["engine_rpm"], values["engine_rpm"], n)
        _input(specs["delta_rpm"], values["delta_rpm"], n, disabled=assisted)
        if assisted:
            full = logic.full_speed_change(ps, values)
            st.caption("With speed control the deficit is the shift's whole engine speed change"
                       + (f", {full:.0f} rpm" if full is not None else "") + ": the speed control starts as the old "
                       "gear opens (this slider does not apply).")
        table = _force_table()
        for name in ("fork_force_n", "force_rise_ms"):
            _input(specs[name], values[name], n, disabled=table is not None)
        _force_table_inputs()
        st.markdown("**Synchronizer**")
        for name in ("mu_cone", "cone_diameter", "n_cones"):
            _input(specs[name], values[name], n)
        _law_inputs(values, n)
        with st.expander("More synchronizer parameters"):
            for spec in logic.SYNCHRONIZER_INPUTS[3:]:
                _input(specs[spec.name], values[spec.name], n)
            _input(specs["horizon_s"], values["horizon_s"], n)
        if assist:
            _assist_inputs(values, n)
        st.button("Reset to the parameter set", on_click=_reset_inputs, key="reset_inputs",
                  help=f"Every input back to the values of '{ps.name}'")
        st.markdown("**Load a scenario**")
        st.file_uploader("Scenario file (.json of the Scenario JSON download)", key="scenario_file",
                         on_change=_load_scenario, max_upload_size=MAX_UPLOAD_MB,
                         help="A file saved with the Scenario JSON download: it restores every input, and the "
                              "parameter set it was computed with.")
        msg = st.session_state.get("scenario_msg")
        if msg:
            (st.error if msg[0] == "error" else st.success)(_msg(msg[1]))
    return dict(st.session_state["values"])


def _law_inputs(values: dict, n_gears: int) -> None:
    """The cone's friction law and, for the chosen one, its coefficients (display units in the labels)."""
    options = logic.friction_law_options(_ps())
    law = _law_of(values)
    if law not in options:          # named by a scenario file: the run says why it cannot be used
        options.append(law)
    st.selectbox("Friction law", options, index=options.index(law), key="in_friction_law", on_change=_store,
                 args=("friction_law", "in_friction_law"),
                 help="The cone's friction law μ(v, p, T) of the sliding speed v, the cone pressure p and the ring "
                      "temperature T (`synchrosim.simulate_shift(friction_law=...)`). constant is the thesis's; "
                      "a law that is not constant is solved by the batched event solver (the first such shift "
                      "loads its compiled model).")
    text = logic.FRICTION_LAW_TEXT.get(law, "The parameter set's own law, with the coefficients of its file.")
    st.caption(_md(text))
    for spec in logic.law_inputs(law):
        v = values.get(spec.name)
        _input(spec, values.get("mu_cone") if v is None and spec.name == "law_mu_static" else v, n_gears)


def _assist_inputs(values: dict, n_gears: int) -> None:
    """The speed control before the synchronizer (a clutchless shift, `simulate_shift(assist=...)`): the
    source and, for one, its torque limit, the handover residual, the controller and whether it keeps on."""
    st.markdown("**Speed control**")
    source = logic.assist_of(values)
    options = list(logic.ASSIST_SOURCES)
    if source not in options:        # named by a scenario file: the run says why it cannot be used
        options.append(source)
    st.selectbox("Speed control before the synchronizer", options, index=options.index(source), key="in_assist",
                 on_change=_assist_source_changed, format_func=lambda k: logic.ASSIST_SOURCE_TEXT.get(k, k),
                 help="A clutchless shift: the motor or the engine matches most of the speed, then the "
                      "synchronizer closes the residual (`synchrosim.simulate_shift(assist=...)`). The machines, "
                      "controller and timeline are assumptions (params/data/phases/assist.toml). The first such "
                      "shift loads its compiled model.")
    if source == "none":
        return
    w = _assist_widget_values(values)
    for name in ("assist_torque_nm", "assist_handover_rpm"):
        _input(logic.ASSIST_INPUTS[name], w[f"in_{name}"], n_gears)
    controllers = list(logic.ASSIST_CONTROLLERS)
    if w["in_assist_controller"] not in controllers:
        controllers.append(w["in_assist_controller"])
    st.selectbox("Controller", controllers, index=controllers.index(w["in_assist_controller"]),
                 key="in_assist_controller", on_change=_store,
                 args=("assist_controller", "in_assist_controller"),
                 format_func=lambda k: f"{k}: {logic.ASSIST_CONTROLLER_TEXT[k]}" if k in logic.ASSIST_CONTROLLER_TEXT
                 else k,
                 help="pi: a PI speed controller with anti-windup; time_optimal: full torque, then braked at the "
                      "source's rate limit (the built-in sources have none: the library says so).")
    st.checkbox("Source keeps acting during synchronization", value=w["in_assist_in_sync"], key="in_assist_in_sync",
                on_change=_store,
                args=("assist_in_sync", "in_assist_in_sync"),
                help="Checked: the source keeps its speed controller while the synchronizer closes the residual; "
                     "unchecked: it lets go at the handover.")


def _load_scenario() -> None:
    """on_change of the scenario upload: restore the parameter set and every input of the file."""
    ss = st.session_state
    up = ss.get("scenario_file")
    if up is None:
        return
    try:
        sc = logic.scenario_from_json(up.name, up.getvalue())
        if sc.parameter_file is not None:
            name, text = sc.parameter_file
            ps, origin, text = logic.load_uploaded_params(name, text.encode("utf-8")), f"upload:{name}", (name, text)
        elif sc.parameter_set == _ps().name:
            ps, origin, text = _ps(), ss.get("ps_origin", ""), ss.get("ps_text")
        elif sc.parameter_set in logic.shift_param_sets():
            ps, origin, text = load_params(sc.parameter_set), "built-in", None
        else:
            raise InputError(f"'{up.name}' was computed with the parameter set '{sc.parameter_set}', which is not "
                             f"built in and not in the file: upload that parameter file on the Design check page, "
                             f"then load the scenario again")
        values = {**logic.input_defaults(ps), **sc.values}
        n = ps.gearbox.n_gears
        for g in ("shift_from", "shift_to"):
            if not 1 <= values[g] <= n:
                raise InputError(f"'{up.name}': {g} = {values[g]} is not a gear of '{ps.name}' (1 to {n})")
    except SynchrosimError as e:
        ss["scenario_msg"] = ("error", str(e) if f"'{up.name}'" in str(e) else f"'{up.name}' was not loaded: {e}")
        return
    _use_params(ps, origin, text)
    _apply_values(values)
    _use_constant_force()
    ss["force_table"] = sc.force_table           # a scenario without a table: a constant force
    note = f"; not in the file, left at the set's values: {', '.join(sc.missing)}" if sc.missing else ""
    note += f"; fork force from its table '{sc.force_table.name}'" if sc.force_table is not None else ""
    note += f"; friction law {_law_of(values)}" if _law_of(values) != "constant" else ""
    note += f"; speed control {logic.assist_of(values)}" if logic.assist_of(values) != "none" else ""
    ss["scenario_msg"] = ("success", f"Scenario '{up.name}' restored with the parameter set '{ps.name}'{note}.")


def _page_caption(extra: str = "") -> None:
    ps = _ps()
    origin = st.session_state.get("ps_origin", "")
    src = f" (uploaded file {origin[len('upload:'):]})" if origin.startswith("upload:") else ""
    st.caption(f"Parameter set **{_md(ps.name)}**{_md(src)}" + (f" · {extra}" if extra else ""))
    warnings = st.session_state.get("ps_warnings") or []
    if warnings:
        st.warning(f"Implausible values in the parameter set '{_md(ps.name)}': " + "; ".join(_msg(w) for w in warnings)
                   + ".", icon=":material/warning:")


def _shift_title(v: dict, table=None) -> str:
    kind = "upshift" if v["shift_to"] > v["shift_from"] else "downshift"
    rise = v.get("force_rise_ms") or 0.0
    force = (f"force table {_md(table.name)}" if table is not None else
             f"{v['fork_force_n']:g} N" + (f" reached in {rise:g} ms" if rise else ""))
    return f"{kind} {v['shift_from']}→{v['shift_to']}, {v['engine_rpm']:g} rpm, deficit {v['delta_rpm']:g} rpm, {force}"


# --------------------------------------------------------------------------- pages

def shift_page() -> None:
    """Page 1: one shift, live: status, t_sync, energies, specific power, checks, speed traces."""
    values = _shift_inputs(assist=True)
    ps = _ps()
    items = _items(values)
    table = _force_table()
    source = logic.assist_of(values)
    if _law_of(values) == "constant" and source == "none":
        out = _shift(ps, items, table)
    else:       # the first law or speed control of a process loads its compiled model (seconds on a cold cache)
        with st.spinner("Solving the shift under the friction law…" if source == "none" else
                        f"Solving the shift with the {source}'s speed control…"):
            out = _shift(ps, items, table)
    st.subheader("Shift")
    law = _law_of(values)
    title = _shift_title(values, table)
    if source != "none":
        full = logic.full_speed_change(ps, values)
        title = re.sub(r"deficit [^,]* rpm", (f"speed change {full:.0f} rpm" if full is not None else "speed change")
                       + f" matched by the {source}", title, count=1)
    _page_caption(title + (f", friction law {_md(law)}" if law != "constant" else ""))
    _rejections("in_")
    if out.error:
        st.error(f"Cannot simulate this shift: {_msg(out.error)}", icon=":material/error:")
        return
    r = out.result
    color, text = _SHIFT_STATUS.get(r.status, ("red", r.status))
    st.markdown(f":{color}-badge[{text}] &nbsp; {_msg(r.reason)}")
    profile = logic.force_profile_text(r)
    if profile:
        source = f" — from the uploaded table {table.name}" if table is not None else ""
        st.caption(_md(profile + source) + " (green line in the plot, right axis [N])", help="The fork force's "
                   "profile as the library solved it (`ShiftResult.force_profile`); it is in the Scenario JSON too.")
    if table is not None:
        st.caption(f"Design checks at the force the table holds, {table.held_n:g} N.")
    _assist_results(r)
    e = r.energies
    metrics = [
        ("Sync time t_sync [ms]", logic.fmt(None if r.t_sync is None else r.t_sync * 1e3, "{:.3f}"), "t_sync"),
        ("Energy dissipated [J]", logic.fmt(e.energy_dissipated, "{:.1f}"), "e_dis"),
        ("Cone friction [J]", logic.fmt(e.cone_friction_energy, "{:.1f}"), "e_cone"),
        ("Fork loss [J]", logic.fmt(e.fork_loss_energy, "{:.1f}"), "e_fork"),
        ("Specific power [W/mm²]", logic.fmt(e.specific_power, "{:.3f}"), "sp"),
        ("Engine speed at end [rpm]", logic.fmt(r.engine_rpm_end, "{:.0f}"), "rpm_end"),
    ]
    helps = {"t_sync": "Time until the gear and hub speeds meet (exact first crossing).",
             "e_dis": "Eq. (20): cone friction heat plus fork loss, to the end of the run.",
             "e_cone": "Heat of the friction cones: ∫ τ_s |ω_g − ω_h| dt.",
             "e_fork": "Fork/sleeve friction loss: ∫ τ_f ω_h dt.",
             "sp": "E_dis / (A t_sync) with the synchronizer's friction area (Table 4).",
             "rpm_end": "Engine speed when the run ends."}
    if r.assist:          # the synchronizer's time is among the speed control's metrics
        metrics = metrics[1:]
    for c, (label, value, k) in zip(st.columns(6), metrics):
        c.metric(label, value, help=helps[k])
    loads = r.cone_loads()
    heat = [("Cone pressure [MPa]", loads["max_cone_pressure_mpa"], "{:.2f}",
             "Mean normal pressure on a cone face at the largest force, F / (sin α π D_m b) (Eq. 3's normal force)."),
            ("Friction energy [J/mm²]", loads["friction_energy_per_area_j_mm2"], "{:.4f}",
             "Cone friction energy of the shift over the friction area."),
            ("Peak friction power [W/mm²]", loads["peak_friction_power_w_mm2"], "{:.3f}",
             "τ_s |ω_g − ω_h| / A at its peak (the thesis's specific power is a mean)."),
            ("Ring at end [°C]", loads["ring_temperature_end_c"], "{:.2f}",
             "The ring's bulk temperature at the end, from the oil's (docs/heat.md; assumed masses and cooling)."),
            ("Peak surface [°C]", loads["peak_surface_temperature_c"], "{:.2f}",
             "Bulk plus the flash temperature of the ring's surface under its share of the friction flux.")]
    for c, (label, value, fmt, why) in zip(st.columns(6), heat):
        c.metric(label, logic.fmt(value, fmt), help=why)
    _friction_results(r, values)
    _check_strip(out)
    png = _shift_png(ps, items, table)
    if png is not None:
        st.image(png, width="stretch")
    d1, d2, d3, _ = st.columns([1, 1, 1, 2])
    stem = f"shift_{values['shift_from']}-{values['shift_to']}"
    d1.download_button("Scenario JSON", logic.scenario_json(out, st.session_state.get("ps_text")), f"{stem}.json",
                       "application/json", key="dl_json", icon=":material/download:", on_click="ignore",
                       help="Every input and the result; load it again in the sidebar (Load a scenario).")
    d2.download_button("Scenario CSV", logic.scenario_csv(out), f"{stem}.csv", "text/csv", key="dl_csv",
                       icon=":material/download:", on_click="ignore", disabled=table is not None or bool(r.assist),
                       help=("A batch row has no speed control: use the Scenario JSON, or `synchrosim shift "
                             "--assist`." if r.assist else
                             ("One row in the format of `synchrosim batch`, with the result." +
                              ("" if law == "constant" else f" A batch row has no friction law: solve it with "
                                                            f"`synchrosim batch --friction-law {law}` and its "
                                                            f"`--law-param`s.")) if table is None else
                             "A batch row has no force table: with a table, use the Scenario JSON, or "
                             "`synchrosim batch --force-table`."))
    d3.download_button("Speed traces CSV", logic.traces_csv(r), f"{stem}_traces.csv", "text/csv", key="dl_traces",
                       icon=":material/download:", on_click="ignore")
    _temperature_chart(r)
    _mu_chart(r)
    _assist_chart(r)
    with st.expander("Result as text"):
        st.code(logic.pretty_units(r.summary()), language=None)


def _friction_results(r, values: dict) -> None:
    """Under a friction law that is not constant: μ at the start and the end, and the stick check at sync."""
    law = (r.friction or {}).get("law", "constant")
    if r.mu_trace is None:
        if _law_of(values) != "constant":
            st.caption(f"Friction law {_md(law)}: with these coefficients μ is the constant μ_cone = "
                       f"{values['mu_cone']:g} whatever the speed, so the shift is the thesis's (closed form).")
        return
    st.caption(_msg(logic.friction_text(r.friction)) + ". The design checks use the constant μ_cone = "
               f"{values['mu_cone']:g}.")
    stick = r.stick
    no_sync = "The speeds did not meet: there is no stick phase to check."
    cells = [
        ("μ at start [-]", logic.fmt(float(r.mu_trace[0]), "{:.4f}"),
         "The cone's friction coefficient at t = 0, at the speed difference the shift starts with."),
        ("μ at end [-]", logic.fmt(float(r.mu_trace[-1]), "{:.4f}"),
         "The coefficient at the end of the run (at sync: the sliding speed is 0)."),
        ("Torque to hold at sync [N·m]", logic.fmt(None if not stick else stick["hold_torque_nm"], "{:.1f}"),
         "The cone torque that keeps gear and hub turning together once the speeds meet." if stick else no_sync),
        ("Static torque at sync [N·m]", logic.fmt(None if not stick else stick["static_torque_nm"], "{:.1f}"),
         "The most the cone carries at rest: μ(0, p, T) times the lever and the fork force." if stick else no_sync),
        ("Stick at sync [-]", "—" if not stick else ("holds" if stick["holds"] else "slips"),
         logic.stick_text(stick) if stick else no_sync),
    ]
    for c, (label, value, why) in zip(st.columns(6), cells):
        c.metric(label, value, help=why)


def _assist_results(r) -> None:
    """With speed control: the shift's timeline (speed matching, synchronizer, whole shift), the residual
    at the handover, the torque hole and the source's work (:func:`logic.assist_metrics`)."""
    if not r.assist:
        return
    a = r.assist
    keeps = "keeps acting during synchronization" if a["assist_in_sync"] else "lets go at the handover"
    st.caption(f"Speed control: the {a['assist']}, torque limit {a['assist_torque_nm']:g} N·m, {a['controller']} "
               f"controller, handover below {a['handover_rpm']:g} rpm; it {keeps}. The synchronizer presses with "
               f"the fork force from the handover. The machines, controller and timeline are assumptions "
               f"(params/data/phases/assist.toml). Design checks at the residual the synchronizer takes over.")
    for c, (label, value, why) in zip(st.columns(6), logic.assist_metrics(r)):
        c.metric(label, value, help=why)


def _assist_chart(r) -> None:
    """The source's torque and the engine speed over the shift (``ShiftResult.assist_traces``)."""
    frame = logic.assist_frame(r)
    if frame is None:
        return
    with st.expander("Speed control over the shift"):
        st.caption(f"The {r.assist['assist']}'s torque on the engine shaft (negative: it brakes the engine) and the "
                   "engine speed, from the old gear's opening to sync (`ShiftResult.assist_traces`).")
        left, right = st.columns(2)
        with left:
            st.line_chart(frame, x="time [ms]", y="source torque [N·m]", height=260)
        with right:
            st.line_chart(frame, x="time [ms]", y="engine speed [rpm]", height=260)


def _mu_chart(r) -> None:
    """The cone's friction coefficient over the shift (``ShiftResult.mu_trace``), under a law that varies."""
    frame = logic.mu_frame(r)
    if frame is None:
        return
    with st.expander("Friction coefficient over the shift"):
        st.caption("μ of the friction law at each moment's sliding speed, cone pressure and ring temperature "
                   "(`ShiftResult.mu_trace`).")
        st.line_chart(frame, x="time [ms]", y="μ [-]", height=260)


def _temperature_chart(r) -> None:
    """The ring's bulk and surface temperatures over the shift (the cone loads' traces)."""
    frame = logic.temperature_frame(r)
    if frame is None:
        return
    with st.expander("Ring temperature over the shift"):
        st.caption("Bulk: the ring node from the oil's temperature; surface: plus the flash temperature of its "
                   "share of the friction flux (docs/heat.md). Masses and cooling are assumptions.")
        st.line_chart(frame, x="time [ms]", y=["ring bulk [°C]", "ring surface [°C]"], height=260)


def _check_strip(out) -> None:
    """One line of PASS/WARN/FAIL badges, the values in an expander below."""
    if out.check_error:
        st.warning(f"Design checks unavailable: {_msg(out.check_error)}")
        return
    if not out.checks:
        return
    badges = " ".join(f":{_STATUS_COLOR[c.status]}-badge[{c.status} · {logic.CHECK_SHORT.get(c.name, c.name)}]"
                      for c in out.checks)
    st.markdown(f"Checks: {badges}")
    with st.expander("Check values, limits and margins"):
        table = logic.checks_frame(out.checks).drop(columns=["shift"])
        st.dataframe(table.style.map(_status_style, subset=["status"]).format(
            {"value": _num, "limit": _num, "margin": _num}), hide_index=True, width="stretch")


def sweep_page() -> None:
    """Page 2: one or two inputs over ranges; curves or a heatmap of any output; CSV."""
    ps = _ps()
    values = _values()
    try:
        pv = logic.params_for(ps, values)
    except SynchrosimError as e:
        st.subheader("Sweep")
        st.error(f"The Shift page's inputs are invalid: {_msg(e)}")
        return
    specs = _sweepable(pv)
    names = list(specs)
    labels = {k: logic.sweep_label(v) for k, v in specs.items()}
    dims = []
    with st.sidebar:
        st.markdown("**Inputs to vary**")
        first = st.selectbox("First input (x axis)", names, index=0, format_func=labels.get, key="sw_dim1",
                             persist_state=_KEEP)
        dims.append(_range_inputs(specs[first], "sw1"))
        two = st.checkbox("Vary a second input", value=True, key="sw_two", persist_state=_KEEP)
        if two:
            rest = [n for n in names if n != first]
            default = rest.index("delta_rpm") if "delta_rpm" in rest else 0
            second = st.selectbox("Second input (curves or heatmap)", rest, index=default, format_func=labels.get,
                                  key="sw_dim2", persist_state=_KEEP)
            dims.append(_range_inputs(specs[second], "sw2"))
        st.markdown("**Output**")
        variable = st.selectbox("Output to plot", list(logic.SWEEP_OUTPUTS), format_func=logic.output_label,
                                key="sw_output", persist_state=_KEEP)
        n = logic.sweep_points(dims)
        over = n > logic.MAX_SWEEP_POINTS
        problems = logic.sweep_problems(dims, specs)
        st.caption(f"{n:,} points (at most {logic.MAX_SWEEP_POINTS:,} per request)")
        run = st.button("Run sweep", type="primary", disabled=over or bool(problems), key="sw_run",
                        icon=":material/play_arrow:")
    st.subheader("Sweep")
    base = logic.sweep_base(values)
    _page_caption("fixed inputs from the Shift page: " + _shift_title(values) +
                  f", μ = {values['mu_cone']:g}, D = {values['cone_diameter']:g} mm, {values['n_cones']} cones")
    _rejections("sw")
    if _force_table() is not None:
        st.info(f"The Shift page's force table ({_md(_force_table().name)}) is not used here: the sweep takes the "
                f"fork force {values['fork_force_n']:g} N and rise time of its sliders.", icon=":material/info:")
    if _law_of(values) != "constant":
        st.info(f"The Shift page's friction law ({_md(_law_of(values))}) is not used here: the sweep solves the "
                f"constant μ_cone.", icon=":material/info:")
    if logic.assist_of(values) != "none":
        st.info(f"The Shift page's speed control ({_md(logic.assist_of(values))}) is not used here: the sweep solves "
                f"the synchronizer alone, at the deficit of its slider.", icon=":material/info:")
    for problem in problems:
        st.error(f"Nothing to sweep: {_msg(problem)}", icon=":material/block:")
    if over:
        st.error(f"{n:,} points requested: the explorer solves at most {logic.MAX_SWEEP_POINTS:,} points per "
                 f"request. Use fewer points, or `synchrosim sweep` on the command line for larger grids.",
                 icon=":material/block:")
    request = (_items(base), tuple(tuple(d) for d in dims), float(values["horizon_s"]))
    if run and not over and not problems:
        st.session_state["sweep_request"] = (ps, pv, request)
    held = st.session_state.get("sweep_request")
    if (held is None or held[0] is not ps) and not over and not problems:   # first visit: the default sweep at once
        held = st.session_state["sweep_request"] = (ps, pv, request)
    if held is None or held[0] is not ps:
        st.info("Choose the inputs and their ranges in the sidebar, then press **Run sweep**.")
        return
    _, pv_req, req = held
    base_items, dims_req, horizon = req
    if req != request or repr(pv_req) != repr(pv):
        st.caption("The inputs changed since this sweep ran: press **Run sweep** to update.")
    try:
        ds = _sweep(pv_req, base_items, dims_req, horizon)
    except SynchrosimError as e:
        st.error(f"Cannot run this sweep: {_msg(e)}")
        return
    title = " × ".join(specs[d[0]].label if d[0] in specs else d[0] for d in dims_req)
    s = logic.sweep_summary(ds)
    if logic.drawable_points(ds, variable) == 0:
        st.warning(f"Nothing to draw: none of the {s['points']:,} points has a value of "
                   f"{_md(logic.output_label(variable))} ({s['synced']:,} synced, {s['not_synced_within_horizon']:,} "
                   f"not synced within the horizon, {s['never_synchronizes']:,} "
                   f"never synchronize, {s['invalid']:,} invalid). Choose another output or other ranges.",
                   icon=":material/visibility_off:")
    else:
        png = _sweep_png(pv_req, base_items, dims_req, horizon, variable,
                         f"{logic.output_label(variable)} over {title}")
        st.image(png, width="stretch")
    st.caption(f"{s['points']:,} points: {s['synced']:,} synced, {s['not_synced_within_horizon']:,} not synced "
               f"within the horizon, {s['never_synchronizes']:,} never synchronize, {s['invalid']:,} invalid"
               + (f" — e.g. {_msg(s['invalid_examples'])}" if s["invalid_examples"] else "")
               + ". Points that do not synchronize have no t_sync and are left out of the plot.")
    st.download_button("Sweep CSV", logic.sweep_csv(ds), "sweep.csv", "text/csv", key="sw_csv",
                       icon=":material/download:", on_click="ignore")
    with st.expander("Sweep data"):
        from ..analyses.sweep import sweep_to_frame

        st.dataframe(sweep_to_frame(ds), height=300, hide_index=True)


def _range_inputs(dim: logic.SweepDim, prefix: str):
    key = f"{prefix}_{dim.name}"
    c1, c2, c3 = st.columns([1, 1, 0.8])
    unit = dim.unit
    fmt = "%d" if dim.integer else "%g"
    if dim.integer:
        start = c1.number_input(f"Start [{unit}]", value=int(dim.start), step=1, key=f"{key}_start",
                                persist_state=_KEEP)
        stop = c2.number_input(f"Stop [{unit}]", value=int(dim.stop), step=1, key=f"{key}_stop",
                               persist_state=_KEEP)
    else:
        step = _nice_step(dim.start, dim.stop)
        start = c1.number_input(f"Start [{unit}]", value=float(dim.start), step=step, format=fmt, key=f"{key}_start",
                                persist_state=_KEEP)
        stop = c2.number_input(f"Stop [{unit}]", value=float(dim.stop), step=step, format=fmt, key=f"{key}_stop",
                               persist_state=_KEEP)
    with c3:
        count = _number("Points [-]", f"{key}_count", int(dim.count), step=1,
                        rule=dict(lo=1, hi=logic.MAX_SWEEP_COUNT, integer=True, unit="-"))
    return (dim.name, float(start), float(stop), int(count))


def _nice_step(a, b) -> float:
    span = abs(b - a) or abs(a) or 1.0
    return float(10 ** math.floor(math.log10(span / 10)))


def check_page() -> None:
    """Page 3: every shift's design checks (as ``synchrosim check``) and parameter-file upload."""
    st.subheader("Design check")
    caption = st.empty()
    _params_upload()                      # first: an uploaded set applies to this very run
    ps = _ps()
    sc = ps.scenario
    defaults = _check_defaults(ps)
    with st.sidebar:
        st.markdown("**Conditions**")
        # the conditions' allowed ranges come from the scenario schema (synchrosim.scenario), as `check`'s
        force = _number("Fork force [N]", "ck_force", defaults["ck_force"], step=50.0, fmt="%g",
                        rule=_schema_rule("fork_force_n"))
        mu = _number("Cone friction coefficient [-]", "ck_mu", defaults["ck_mu"], step=0.005, fmt="%g",
                     rule=_schema_rule("mu_cone"))
        delta = _number("Speed deficit for the specific power [rpm]", "ck_delta", defaults["ck_delta"], step=10.0,
                        fmt="%g", rule=_schema_rule("delta_rpm"))
        st.caption("Upshifts start at the design upshift speed, downshifts at the downshift one "
                   f"({ps.design.upshift_engine_speed / logic.RPM:g} / {ps.design.downshift_engine_speed / logic.RPM:g}"
                   " rpm), as `synchrosim check` does.")
    with caption.container():
        _page_caption(f"fork force {force:g} N, μ = {mu:g}, deficit {delta:g} rpm")
        _rejections("ck_")
    try:
        checks = _checks(ps, force, mu, delta)
    except SynchrosimError as e:
        st.error(f"Cannot run the design checks: {_msg(e)}")
        return
    counts = {s: sum(c.status == s for c in checks) for s in ("PASS", "WARN", "FAIL")}
    st.markdown(f":green-badge[{counts['PASS']} PASS] :orange-badge[{counts['WARN']} WARN] "
                f":red-badge[{counts['FAIL']} FAIL] &nbsp; over {len({c.shift for c in checks})} shifts")
    matrix = logic.checks_matrix(checks)
    st.dataframe(matrix.style.map(_status_style), width="stretch", height=35 * (len(matrix) + 1) + 3)
    table = logic.checks_frame(checks)
    styled = table.style.map(_status_style, subset=["status"]).format(
        {"value": _num, "limit": _num, "margin": _num})
    with st.expander("Every check with its value, limit and margin", expanded=False):
        st.dataframe(styled, width="stretch", hide_index=True, height=420)
    from ..analyses.design_checks import checks_to_json
    import json

    st.download_button("Checks JSON", json.dumps(checks_to_json(checks, parameter_set=ps.name, fork_force_n=force,
                                                                mu_cone=mu), indent=2),
                       "checks.json", "application/json", key="ck_json", icon=":material/download:",
                       on_click="ignore")


def _num(x) -> str:
    return logic.fmt(x)


def _status_style(v) -> str:
    bg = _STATUS_BG.get(v)
    return f"background-color: {bg}; color: #222" if bg else ""


def _params_upload() -> None:
    ss = st.session_state
    c1, c2 = st.columns([2, 1])
    with c1:
        # No type or size bound in the browser: it would refuse a file with only a tooltip. The page says why.
        up = st.file_uploader(f"Parameter file (TOML, at most {logic.MAX_PARAM_UPLOAD_BYTES // 1024 ** 2} MB)",
                              key="param_file", max_upload_size=MAX_UPLOAD_MB,
                              help="A TOML file in the format of the shipped parameter sets; it may start from a "
                                   "built-in set with base = \"antonini2016\". Quantities with a unit are written "
                                   "with it: cone_diameter = \"95 mm\".")
    with c2:
        builtin = logic.shift_param_sets()
        st.selectbox("Or a built-in set", builtin, key="param_builtin", index=None, placeholder="choose…")
        if ss.get("param_builtin") and st.button("Use this set", key="param_use_builtin"):
            _use_params(load_params(ss["param_builtin"]), "built-in")
            ss["param_msg"] = ("success", f"Using the built-in set '{ss['param_builtin']}'.")
    if up is not None and ss.get("param_file_id") != up.file_id:
        ss["param_file_id"] = up.file_id
        try:
            data = up.getvalue()
            ps = logic.load_uploaded_params(up.name, data)
        except SynchrosimError as e:
            text = str(e) if f"'{up.name}'" in str(e) else f"'{up.name}' was not loaded: {e}"
            ss["param_msg"] = ("error", f"{text}. The set in use is still '{_ps().name}'.")
        else:
            _use_params(ps, f"upload:{up.name}", (up.name, data.decode("utf-8")))
            ss["param_msg"] = ("success", f"'{up.name}' is valid: parameter set '{ps.name}' is in use on every page.")
    msg = ss.get("param_msg")
    if msg:
        (st.error if msg[0] == "error" else st.success)(_msg(msg[1]))


@dataclass(frozen=True)
class _RigOutcome:
    record: object = None
    ident: object = None
    error: str = ""
    stage: str = ""


def _rig_run(make) -> _RigOutcome:
    try:
        record = make()
    except SynchrosimError as e:
        return _RigOutcome(error=str(e), stage="load")
    try:
        ident = logic.identify_record(record)
    except SynchrosimError as e:
        return _RigOutcome(record=record, error=str(e), stage="identify")
    return _RigOutcome(record=record, ident=ident)


@st.cache_data(max_entries=32, show_spinner="Identifying the spindle…")
def _rig_synthetic(config, seed):
    return _rig_run(lambda: logic.synthetic_record(config, seed))


@st.cache_data(max_entries=32, show_spinner="Identifying the spindle…")
def _rig_upload(name, data, ratio, dia_mm):
    return _rig_run(lambda: logic.load_uploaded_record(name, data, ratio, dia_mm))


@st.cache_data(max_entries=32, show_spinner=False)
def _rig_png(kind, *key):
    out = _rig_synthetic(*key) if kind == "synthetic" else _rig_upload(*key)
    return logic.identification_png(out.ident)


def _rig_file_changed() -> None:
    """on_change of the record upload: keep the file (a visit to another page empties the uploader)."""
    up = st.session_state.get("rig_file")
    st.session_state["rig_upload"] = None if up is None else (up.name, up.getvalue())


def rig_page() -> None:
    """Page 4: identify the lathe rig's spindle (Eq. 9) from an uploaded or a synthetic record."""
    ratio0, dia0 = logic.rig_geometry_defaults()
    with st.sidebar:
        st.markdown("**Record**")
        source = st.radio("Record", ["Synthetic record", "Upload a record"], key="rig_source",
                          label_visibility="collapsed", persist_state=_KEEP)
        held = st.session_state.get("rig_upload")
        if source == "Synthetic record":
            config = st.selectbox("Rig configuration, Table 1 [-]", ["low", "high"], key="rig_config",
                                  format_func=lambda c: {"low": "low: gearbox disengaged",
                                                         "high": "high: gearbox engaged"}[c], persist_state=_KEEP)
            seed = _number("Random seed [-]", "rig_seed", 1, step=1, rule=dict(lo=0, hi=2 ** 31 - 1, integer=True,
                                                                               unit="-"))
            key = ("synthetic", config, int(seed))
        else:
            st.file_uploader(f"Rig record (MAT or CSV, at most {logic.MAX_RECORD_UPLOAD_BYTES // 1024 ** 2} MB)",
                             key="rig_file", max_upload_size=MAX_UPLOAD_MB, on_change=_rig_file_changed,
                             help="MAT: matrix data = [time force angle omega] with the sensor's angle and "
                                  "speed (thesis Appendix A). CSV: columns time_s, force_n, omega_rad_s "
                                  "(spindle) or sensor_omega_rad_s, optionally angle_rad.")
            if held is not None and st.session_state.get("rig_file") is None:
                st.caption(f"In use: **{_md(held[0])}**, uploaded before (upload another file to replace it).")
            st.markdown("**Rig geometry**")
            ratio = _number("Sensor-to-spindle diameter ratio [-]", "rig_ratio", ratio0, step=0.0001, fmt="%.4f",
                            rule=dict(lo=0.0, lo_open=True, unit="-"),
                            help="Applies to the sensor's readings (MAT files, sensor_* CSV columns).")
            dia = _number("Spindle diameter [mm]", "rig_dia", dia0, step=0.01, fmt="%.2f",
                          rule=dict(lo=0.0, lo_open=True, unit="mm"),
                          help="The string is wound on it: torque = force × diameter / 2.")
            key = None if held is None else ("upload", held[0], held[1], float(ratio), float(dia))
    st.subheader("Rig")
    st.caption("Spindle identification of the lathe rig (thesis Section 3, Eq. 9): inertia, viscous drag and "
               "Coulomb torque with 95 % intervals.")
    _rejections("rig_")
    if key is None:
        st.info("Upload a rig record (MAT or CSV) in the sidebar, or choose **Synthetic record**.")
        return
    out = _rig_synthetic(*key[1:]) if key[0] == "synthetic" else _rig_upload(*key[1:])
    if out.error:
        what = "loaded" if out.stage == "load" else "identified"
        st.error(f"The record could not be {what}: {_msg(out.error)}", icon=":material/error:")
        return
    rec, ident = out.record, out.ident
    info = logic.record_summary(rec)
    if rec.synthetic:
        st.warning("SYNTHETIC record: generated by synchrosim with known parameters, not measured data.",
                   icon=":material/science:")
    st.markdown(f"**{_md(info['name'])}** · {info['samples']} samples over {info['duration_s']:.2f} s at "
                f"{info['sample_rate_hz']:.0f} Hz · peak force {info['peak_force_n']:.1f} N · peak speed "
                f"{info['peak_speed_rad_s']:.1f} rad/s")
    m1, m2, m3, m4 = st.columns(4)
    m1.metric("Residual RMS [rad/s]", logic.fmt(ident.residual_rms, "{:.3g}"),
              help="RMS of measured minus simulated spindle speed.")
    m2.metric("Samples fitted [-]", f"{ident.n_samples}")
    m3.metric("Speed noise [rad/s]", logic.fmt(ident.speed_noise, "{:.3g}"),
              help="Standard deviation of the speed-sensor noise behind the intervals.")
    m4.metric("Converged [-]", "yes" if ident.success else "no", help=ident.message or None)
    if not ident.success:
        st.warning(f"The fit did not converge: {_msg(ident.message)}")
    table = logic.identification_frame(ident)
    table["parameter"] = [f"{p} [{u}]" for p, u in zip(table["parameter"], table["unit"])]
    table = table.drop(columns=["unit"])
    fmt = {c: "{:.4g}" for c in ("estimate", "± 95 %", "95 % low", "95 % high", "std. error", "true (synthetic)")
           if c in table}
    st.dataframe(table.style.format(fmt, na_rep="—"), hide_index=True, width="stretch")
    left, right = st.columns([1.6, 1])
    with left:
        st.image(_rig_png(key[0], *key[1:]), width="stretch")
    with right:
        import json

        st.caption("Intervals: estimate ± t(0.975, n − p) × standard error (speed noise plus propagated force "
                   "noise), as computed by "
                   "`synchrosim.rig.identify`.")
        st.download_button("Identification JSON", json.dumps(ident.to_dict(), indent=2),
                           f"{Path(rec.name).stem}_identification.json", "application/json", key="rig_json",
                           icon=":material/download:", on_click="ignore")
        if rec.synthetic:
            st.download_button("Record CSV", logic.record_file(rec, "csv"), Path(rec.name).stem + ".csv",
                               "text/csv", key="rig_csv", icon=":material/download:", on_click="ignore")
            st.download_button("Record MAT", logic.record_file(rec, "mat"), Path(rec.name).stem + ".mat",
                               "application/octet-stream", key="rig_mat", icon=":material/download:",
                               on_click="ignore")


def engagement_page() -> None:
    """Page 5: the whole engagement (phases 1-6) of the Shift page's scenario at a dog angle, and its spread
    over random dog angles (Monte Carlo)."""
    lo, hi = logic.DOG_ANGLE_RANGE_DEG
    with st.sidebar:
        st.markdown("**Dog teeth**")
        dog = _number("Dog angle at start [deg]", "eg_dog_angle", logic.engagement_dog_angle_default(), step=1.0,
                      fmt="%g", rule=dict(lo=lo, hi=hi, unit="deg"),
                      help="Angle of the gear's dog gap to the sleeve's tooth when the shift starts "
                           f"(allowed range [{lo:g}, {hi:g}] deg).")
    values = _shift_inputs()
    ps = _ps()
    items = _items(values)
    table = _force_table()
    st.subheader("Engagement")
    law = _law_of(values)
    _page_caption(_shift_title(values, table) + f", dog angle {dog:g} deg"
                  + (f", friction law {_md(law)}" if law != "constant" else ""))
    st.caption("The whole engagement as one hybrid model (`synchrosim.simulate_engagement`): travel, blocking, "
               "unblocking, free fly, dog engagement and mesh, with the Shift page's scenario and the parameter "
               "set's synchronizer.")
    _rejections(("in_", "eg_"))
    if logic.assist_of(values) != "none":
        st.info(f"The Shift page's speed control ({_md(logic.assist_of(values))}) is not used here: the engagement "
                f"starts at the deficit of its slider.", icon=":material/info:")
    out = _engagement(ps, items, float(dog), table)
    if out["error"]:
        st.error(f"Cannot simulate this engagement: {_msg(out['error'])}", icon=":material/error:")
        return
    r = out["result"]
    st.markdown(f":{out['colour']}-badge[{out['status_text']}] &nbsp; `{r.status}` &nbsp; {_msg(out['reason'])}")
    cols = st.columns(len(out["metrics"]))
    for c, (label, value, help_) in zip(cols, out["metrics"]):
        c.metric(label, value, help=help_)
    left, right = st.columns([1, 1.6])
    with left:
        st.markdown("**Phase timeline**")
        import pandas as pd

        st.table(pd.DataFrame(out["phases"]).style.hide(axis="index").format({"start [ms]": "{:.3f}",
                                                                               "end [ms]": "{:.3f}"}))
        stem = f"engagement_{values['shift_from']}-{values['shift_to']}"
        st.download_button("Engagement JSON", out["json"], f"{stem}.json", "application/json", key="eg_json",
                           icon=":material/download:", on_click="ignore",
                           help="`EngagementResult.to_dict()`: inputs, phases, events, bumps, energies.")
    pngs = _engagement_pngs(ps, items, float(dog), table)
    if pngs is not None:
        with right:
            st.image(pngs[0], width="stretch")
        st.image(pngs[1], width="stretch")
    with st.expander("Result as text"):
        st.code(logic.pretty_units(r.summary()), language=None)
    _engagement_mc_section(ps, items, table)


def _engagement_mc_section(ps, items, table) -> None:
    """Monte Carlo over random dog angles (uniform over one dog pitch), on request."""
    ss = st.session_state
    st.markdown("#### Monte Carlo over dog angles")
    c1, c2, c3 = st.columns([1, 1, 1.2])
    with c1:
        samples = _number("Samples [-]", "eg_samples", 50, step=10, rule=dict(lo=1, hi=logic.MAX_ENGAGEMENT_SAMPLES,
                                                                               integer=True, unit="-"))
    with c2:
        seed = _number("Random seed [-]", "eg_seed", 0, step=1, rule=dict(lo=0, hi=2 ** 31 - 1, integer=True,
                                                                         unit="-"))
    with c3:
        st.write("")
        run = st.button("Run Monte Carlo", key="eg_mc_run", type="primary", icon=":material/casino:",
                        help="Engagements of this scenario at random dog angles, uniform over one dog pitch.")
    request = (items, int(samples), int(seed), table)
    if run:
        ss["eg_mc_request"] = (ps, request)
    held = ss.get("eg_mc_request")
    if held is None or held[0] is not ps:
        st.caption("Press **Run Monte Carlo** for the spread of t_engaged and of the dog impulse over random dog "
                   "angles.")
        return
    req = held[1]
    if req != request:
        st.caption("The inputs changed since this Monte Carlo ran: press **Run Monte Carlo** to update.")
    mc = _engagement_mc(ps, *req)
    if mc["error"]:
        st.error(f"Cannot run the Monte Carlo: {_msg(mc['error'])}", icon=":material/error:")
        return
    st.markdown(f"{mc['mc']['samples']} engagements (seed {mc['mc']['seed']}): {_md(mc['statuses'])}")
    import pandas as pd

    st.table(pd.DataFrame(mc["table"]).style.hide(axis="index").format(
        {"t_engaged [ms]": "{:.3f}", "dog impulse [N·s]": "{:.3g}"}, na_rep="—"))
    png = _engagement_mc_png(ps, *req)
    if png is not None:
        st.image(png, width="stretch")


@st.cache_data(max_entries=8, show_spinner="Solving the samples…", hash_funcs=_HASH)
def _robust(ps, items, tolerances, n, seed, method):
    return logic.run_monte_carlo(ps, dict(items), [(a, b, tuple(c)) for a, b, c in tolerances], n, seed, method)


@st.cache_data(max_entries=8, show_spinner=False, hash_funcs=_HASH)
def _robust_png(ps, items, tolerances, n, seed, method):
    out = _robust(ps, items, tolerances, n, seed, method)
    return logic.robust_png(out.result) if out.result is not None else None


def _add_tolerance(prefix: str) -> None:
    """A new tolerance row on the page whose widget keys start with ``prefix`` (``rb``, ``op``)."""
    ss = st.session_state
    ss[f"{prefix}_rows"] = ss.get(f"{prefix}_rows", [0]) + [ss.get(f"{prefix}_next", 1)]
    ss[f"{prefix}_next"] = ss.get(f"{prefix}_next", 1) + 1


def _remove_tolerance(prefix: str, row: int) -> None:
    ss = st.session_state
    ss[f"{prefix}_rows"] = [r for r in ss.get(f"{prefix}_rows", [0]) if r != row]


def _tolerance_row(row: int, values: dict, variables: dict, taken: list):
    """One tolerance: the input, its distribution and that distribution's numbers (the input's unit)."""
    names = list(variables)
    default = next((k for k in names if k not in taken), names[0])
    c1, c2, c3 = st.columns([1.4, 1, 3.2])
    with c1:
        name = st.selectbox("Input", names, index=names.index(default), key=f"rb_{row}_input",
                            format_func=lambda k: f"{k} [{variables[k][1]}]", persist_state=_KEEP,
                            help="; ".join(f"{k}: {label} [{unit}]" for k, (label, unit) in variables.items()))
    with c2:
        kind = st.selectbox("Distribution", list(logic.ROBUST_KINDS), key=f"rb_{row}_kind", persist_state=_KEEP)
    unit = variables[name][1]
    start = logic.robust_defaults(kind, logic.robust_value(values, name))
    args = []
    with c3:
        cols = st.columns(len(logic.ROBUST_KINDS[kind]) + 1)
        for i, (col, what) in enumerate(zip(cols, logic.ROBUST_KINDS[kind])):
            rule = dict(lo=0.0, lo_open=True, unit=unit) if what == "SD" else dict(unit=unit)
            with col:
                args.append(float(_number(f"{what} [{unit}]", f"rb_{row}_{name}_{kind}_{i}", start[i], step=None,
                                          fmt="%g", rule=rule)))
        with cols[-1]:
            st.write("")
            st.button("Remove", key=f"rb_{row}_remove", on_click=_remove_tolerance, args=("rb", row),
                      icon=":material/delete:", help="Drop this tolerance.")
    return (name, kind, tuple(args))


def robust_page() -> None:
    """Page 6: the Shift page's scenario with tolerances on its inputs (Monte Carlo): the results' spread and
    the probability that each design check fails (`synchrosim.analyses.robust.monte_carlo`)."""
    ss = st.session_state
    values = _shift_inputs()
    ps = _ps()
    items = _items(values)
    st.subheader("Robust design")
    _page_caption(_shift_title(values) + f", μ = {values['mu_cone']:g}, D = {values['cone_diameter']:g} mm")
    st.caption("Tolerances on the shift's inputs: every sample is solved in one batch "
               "(`synchrosim.analyses.robust.monte_carlo`, as `synchrosim montecarlo`) and judged by the design "
               "checks a scenario changes (docs/robust.md). Each input's numbers are in its own unit.")
    _rejections(("in_", "rb_"))
    if _force_table() is not None:
        st.info(f"The Shift page's force table ({_md(_force_table().name)}) is not used here: the samples take the "
                f"fork force {values['fork_force_n']:g} N and rise time of its sliders.", icon=":material/info:")
    if _law_of(values) != "constant":
        st.info(f"The Shift page's friction law ({_md(_law_of(values))}) is not used here: the samples solve the "
                f"constant μ_cone.", icon=":material/info:")
    if logic.assist_of(values) != "none":
        st.info(f"The Shift page's speed control ({_md(logic.assist_of(values))}) is not used here: the samples "
                f"solve the synchronizer alone, at the deficit of its slider.", icon=":material/info:")
    variables = logic.robust_variables()
    st.markdown("#### Tolerances")
    tolerances = []
    for row in ss.setdefault("rb_rows", [0]):
        tolerances.append(_tolerance_row(row, values, variables, [t[0] for t in tolerances]))
    st.button("Add a tolerance", key="rb_add", on_click=_add_tolerance, args=("rb",), icon=":material/add:",
              help="Another input with its distribution (each input at most once).")
    c1, c2, c3, c4 = st.columns([1, 1, 1, 1.2])
    with c1:
        n = _number("Samples n [-]", "rb_n", 10000, step=1000, rule=dict(lo=1, hi=logic.MAX_ROBUST_SAMPLES,
                                                                        integer=True, unit="-"),
                    help=f"At most {logic.MAX_ROBUST_SAMPLES:,} (`synchrosim montecarlo --n` takes more).")
    with c2:
        seed = _number("Random seed [-]", "rb_seed", 0, step=1, rule=dict(lo=0, hi=2 ** 31 - 1, integer=True,
                                                                         unit="-"))
    with c3:
        method = st.selectbox("Sampling", list(logic.ROBUST_METHODS), key="rb_method", persist_state=_KEEP,
                              help="random: numpy's PCG64 from the seed; sobol, lhs: scrambled Sobol' or Latin "
                                   "hypercube points (scipy.stats.qmc), seeded.")
    with c4:
        st.write("")
        run = st.button("Run", key="rb_run", type="primary", icon=":material/casino:",
                        help="Draw the samples and solve them.")
    request = (items, tuple(tolerances), int(n), int(seed), method)
    if run:
        ss["rb_request"] = (ps, request)
    held = ss.get("rb_request")
    if held is None or held[0] is not ps:
        st.caption("Press **Run** for the results' quantiles and the probability that each check fails.")
        return
    req = held[1]
    if req != request:
        st.caption("The inputs changed since this Monte Carlo ran: press **Run** to update.")
    out = _robust(ps, *req)
    if out.error:
        st.error(f"Cannot run the Monte Carlo: {_msg(out.error)}", icon=":material/error:")
        return
    r = out.result
    varied = "; ".join(f"{d.name} {d.describe()}" for d in r.distributions)
    st.markdown(f"{r.n:,} samples ({_md(r.method)}, seed {r.seed}): {_msg(varied)}")
    left, right = st.columns([1, 1])
    with left:
        st.markdown("**Results**")
        q = logic.quantiles_frame(r).drop(columns=["unit"])
        st.table(q.style.hide(axis="index").format({c: "{:.4g}" for c in ("p05", "p50", "p95", "mean", "std")},
                                                   na_rep="—"))
    with right:
        st.markdown("**Probability of failing**")
        f = logic.failures_frame(r).drop(columns=["samples [-]"])       # n is in the line above
        st.table(f.style.hide(axis="index").format({c: "{:.2f}" for c in ("probability [%]", "95 % low [%]",
                                                                          "95 % high [%]")}))
        st.caption("95 % intervals: Wilson score intervals of the proportion.")
    png = _robust_png(ps, *req)
    if png is not None:
        st.image(png, width="stretch")
    stem = f"montecarlo_{values['shift_from']}-{values['shift_to']}"
    st.download_button("Monte Carlo JSON", logic.robust_json(ps, r), f"{stem}.json", "application/json",
                       key="rb_json", icon=":material/download:", on_click="ignore",
                       help="`MonteCarloResult.to_json()`: inputs, varied inputs, quantiles, failure probabilities.")


# --------------------------------------------------------------------------- optimize page

def _op_tolerance_row(row: int, quantities: dict, taken: list) -> tuple:
    """One tolerance: the quantity, its half-width and whether that is in the quantity's unit or in %."""
    names = list(quantities)
    default = next((k for k in names if k not in taken), names[0])
    c1, c2, c3, c4 = st.columns([1.6, 0.9, 1.1, 0.8])
    with c1:
        name = st.selectbox("Quantity", names, index=names.index(default), key=f"op_{row}_tol",
                            format_func=lambda k: f"{k} [{quantities[k]}]", persist_state=_KEEP,
                            help="Every check is judged at both ends of each toleranced quantity (worst case: every "
                                 "corner of the box), as `synchrosim optimize --tolerance NAME=HALF_WIDTH`.")
    unit = quantities[name]
    with c3:
        kind = st.selectbox("Half-width in", [unit, "%"], key=f"op_{row}_{name}_in", persist_state=_KEEP,
                            format_func=lambda k: "% of the nominal value" if k == "%" else f"its unit [{k}]",
                            help="In the quantity's unit, or in % of its nominal value (NAME=P%).")
    rel = kind == "%"
    with c2:
        start = 5.0 if rel else logic.OPTIMIZE_TOLERANCE_DEFAULTS.get(name, 1.0)
        width = st.number_input(f"Half-width ± [{'%' if rel else unit}]", value=start, step=None, format="%g",
                                key=f"op_{row}_{name}_{'pct' if rel else 'abs'}", persist_state=_KEEP)
    with c4:
        st.write("")
        st.button("Remove", key=f"op_{row}_remove", on_click=_remove_tolerance, args=("op", row),
                  icon=":material/delete:", help="Drop this tolerance.")
    return (name, width, rel)


def _op_variable_rows(force_free: bool) -> tuple:
    """The design variables: bounds (display units) and a fix checkbox with the held value, one row each.
    Returns (bounds {variable: (low, high)}, fix {variable: value})."""
    bounds, fix = {}, {}
    for k, (label, unit, lo, hi, integer) in logic.optimize_variables().items():
        if k == "fork_force_n" and not force_free:
            continue
        c0, c1, c2, c3, c4 = st.columns([2.0, 1, 1, 0.55, 1])
        with c0:
            st.markdown(f"**{_md(k)}**  \n{_md(label)} [{_md(unit)}]")
        num = dict(step=1, format="%d") if integer else dict(step=_nice_step(lo, hi), format="%g")
        cast = int if integer else float
        can_fix = k != "fork_force_n"           # a held fork force is the condition (sidebar)
        fixed = False
        with c3:
            if can_fix:
                fixed = st.checkbox("Fix", key=f"op_fix_{k}", persist_state=_KEEP,
                                    help=f"Hold {k} at the value to the right (`--fix {k}=VALUE`).")
        with c1:
            low = st.number_input(f"Low [{unit}]", value=cast(lo), key=f"op_lo_{k}", persist_state=_KEEP,
                                  disabled=fixed, **num)
        with c2:
            high = st.number_input(f"High [{unit}]", value=cast(hi), key=f"op_hi_{k}", persist_state=_KEEP,
                                   disabled=fixed, **num)
        with c4:
            if can_fix:
                value = st.number_input(f"Fixed at [{unit}]", key=f"op_fixv_{k}", persist_state=_KEEP,
                                        disabled=not fixed, **num)
        if fixed:
            fix[k] = value
        else:
            bounds[k] = (low, high)
    return bounds, fix


def _op_progress(bar, unit: str):
    def progress(gen, total, best):
        text = f"Generation {gen} of {total}: " + (f"best {best:.6g} {unit}" if best == best else
                                                   "no feasible design yet")
        bar.progress(min(max(gen / max(total, 1), 0.0), 1.0), text=text)
    return progress


def _op_params_file():
    """(parameter_file, base) for the written design: the uploaded set's text, or the file the explorer started
    with (``synchrosim serve --params FILE``), or neither (a built-in set)."""
    ss = st.session_state
    if ss.get("ps_text"):
        return ss["ps_text"], None
    source = os.environ.get("SYNCHROSIM_APP_PARAMS")
    if ss.get("ps_origin") == "start-up" and source and source not in logic.shift_param_sets() \
            and Path(source).exists():
        return None, source
    return None, None


def _op_to_compare(toml: str) -> None:
    """Design A: the set in use; design B: the optimum's parameter file, pasted (the Compare designs page)."""
    ss = st.session_state
    ss["cmp_a_source"], ss["cmp_b_source"], ss["cmp_b_text"] = _IN_USE, _PASTE, toml
    for x in ("a", "b"):
        _clear_overrides(x)
    ss.pop("cmp_request", None)


def optimize_page() -> None:
    """Page 7: the optimizer (`synchrosim.analyses.optimize.optimize`, as `synchrosim optimize`): the design
    that passes every design check of every shift at the worst case of the tolerances (or with a probability)
    and minimizes the objective; its table, the binding checks, the search's figure, the checks of the optimum
    and its parameter file."""
    ss = st.session_state
    ps = _ps()
    objectives = logic.optimize_objectives()
    with st.sidebar:
        st.markdown("**Conditions**")
        free = st.checkbox("Fork force free: a design variable", value=True, key="op_force_free",
                           persist_state=_KEEP,
                           help="Checked: the fork force is searched within its bounds (below). Unchecked: the force "
                                "of the field is a condition, as `synchrosim check --force` takes it.")
        force = None
        if not free:
            force = _number("Fork force [N]", "op_force", float(ps.scenario.fork_force), step=50.0, fmt="%g",
                            rule=_schema_rule("fork_force_n"))
        delta = _number("Speed deficit [rpm]", "op_delta", round(ps.scenario.speed_deficit / logic.RPM, 6),
                        step=10.0, fmt="%g", rule=_schema_rule("delta_rpm"),
                        help="The deficit of the specific-power check, as `synchrosim check --delta-rpm`.")
        mu = _number("Nominal cone friction coefficient [-]", "op_mu", float(ps.synchronizer.mu_cone), step=0.005,
                     fmt="%g", rule=_schema_rule("mu_cone"))
        st.caption("Upshifts start at the design upshift speed, downshifts at the downshift one "
                   f"({ps.design.upshift_engine_speed / logic.RPM:g} / {ps.design.downshift_engine_speed / logic.RPM:g}"
                   " rpm), as `synchrosim check` does.")
        st.markdown("**Objective**")
        chosen = st.multiselect("Objective (two: the Pareto front)", list(objectives), default=["area"],
                                max_selections=2, key="op_objectives", persist_state=_KEEP,
                                format_func=lambda k: f"{k} [{objectives[k][1]}]",
                                help="; ".join(f"{k}: {what} [{unit}]" for k, (what, unit) in objectives.items())
                                     + ". With two, NSGA-II's Pareto front; the written design is its best for the "
                                       "first.")
        max_t = st.number_input("Max shift time [ms]", value=None, step=5.0, format="%g",
                                key="op_max_t", persist_state=_KEEP, placeholder="no bound",
                                help="Also require every shift to synchronize within this time (`--max-shift-time-ms`).")
        max_p = st.number_input("Max specific power [W/mm²]", value=None, step=0.05, format="%g", key="op_max_p",
                                persist_state=_KEEP, placeholder="no bound",
                                help="Also require every shift's specific power below this (`--max-specific-power`).")
        st.markdown("**Search**")
        d = logic.OPTIMIZE_SEARCH_DEFAULTS
        pop = st.number_input("Population [-]", value=d["pop_size"], step=10, key="op_pop", persist_state=_KEEP,
                              help="Designs per generation of the genetic algorithm (pymoo).")
        gens = st.number_input("Generations [-]", value=d["generations"], step=10, key="op_gens", persist_state=_KEEP,
                               help=f"At most {logic.MAX_OPTIMIZE_DESIGNS:,} designs (population × generations) per "
                                    f"request; `synchrosim optimize` takes more.")
        seed = st.number_input("Random seed [-]", value=d["seed"], step=1, key="op_seed", persist_state=_KEEP)
    st.subheader("Optimize")
    _page_caption(("fork force free" if free else f"fork force {force:g} N") + f", deficit {delta:g} rpm, "
                  f"μ = {mu:g}")
    st.caption("The synchronizer that passes every design check of every shift, up and down, at the conditions of "
               "`synchrosim check`, at the nominal values and at every corner of the tolerances (or with a given "
               "probability), and minimizes the objective (`synchrosim.analyses.optimize.optimize`, as "
               "`synchrosim optimize`; docs/optimize.md). Press **Run** to search.")
    _rejections("op_")
    st.markdown("#### Tolerances")
    quantities = logic.optimize_tolerances()
    tolerances = []
    for row in ss.setdefault("op_rows", [0]):
        tolerances.append(_op_tolerance_row(row, quantities, [t[0] for t in tolerances]))
    st.button("Add a tolerance", key="op_add", on_click=_add_tolerance, args=("op",), icon=":material/add:",
              help="Another quantity with its half-width (each quantity at most once).")
    mode = st.radio("Judge the checks", ["worst", "reliability"], horizontal=True, key="op_mode",
                    persist_state=_KEEP,
                    format_func={"worst": "at the worst case (every corner of the tolerances)",
                                 "reliability": "with a probability (normal tolerances, sampled)"}.get)
    rd = logic.OPTIMIZE_RELIABILITY_DEFAULTS
    reliability, samples, sigmas = None, rd["samples"], rd["sigmas"]
    if mode == "reliability":
        c1, c2, c3 = st.columns(3)
        with c1:
            reliability = st.number_input("Probability of passing P [-]", value=rd["reliability"], step=0.005,
                                          format="%g", key="op_p", persist_state=_KEEP,
                                          help="Every check of every shift passes together with at least this "
                                               "probability, and every check at the nominal values.")
        with c2:
            sigmas = st.number_input("Half-width in standard deviations [-]", value=rd["sigmas"], step=0.5,
                                     format="%g", key="op_sigmas", persist_state=_KEEP,
                                     help="Each toleranced quantity is a normal with SD = half-width / this.")
        with c3:
            samples = st.number_input("Samples [-]", value=rd["samples"], step=128, key="op_samples",
                                      persist_state=_KEEP, help="Common samples (scrambled Sobol') of the search.")
    st.markdown("#### Design variables")
    st.caption("Bounds in each variable's unit; a fixed variable is held at its value (it starts at the set's). "
               + ("The fork force is a design variable (sidebar)." if free else
                  "The fork force is the condition in the sidebar."))
    bounds, fix = _op_variable_rows(free)
    arguments = logic.optimize_arguments(
        fork_force_n=force, delta_rpm=delta, mu_cone=mu, objectives=tuple(chosen), tolerances=tolerances,
        bounds=bounds, fix=fix, max_shift_time_ms=max_t, max_specific_power_w_mm2=max_p, reliability=reliability,
        samples=samples, sigmas=sigmas, pop_size=pop, generations=gens, seed=seed)
    run = st.button("Run", key="op_run", type="primary", icon=":material/play_arrow:",
                    help="Search the design variables; the progress bar follows the generations.")
    if run:
        unit = objectives[chosen[0]][1] if chosen else ""
        bar = st.progress(0.0, text="Starting the search…")
        parameter_file, base = _op_params_file()
        out = logic.run_optimize(ps, arguments, progress=_op_progress(bar, unit), parameter_file=parameter_file,
                                 base=base)
        bar.empty()
        ss["op_held"] = (ps, arguments, out)
    held = ss.get("op_held")
    if held is None or held[0] is not ps:
        st.caption("Press **Run** for the optimum, the checks that bind it and its parameter file.")
        return
    if held[1] != arguments:
        st.caption("The inputs changed since this search ran: press **Run** to update.")
    _op_results(ps, held[2])


def _op_results(ps, out) -> None:
    """The optimum: status, design, objectives, binding checks, figure, the checks at the nominal values,
    downloads."""
    if out.error:
        st.error(f"Cannot optimize: {_msg(out.error)}", icon=":material/error:")
        return
    r = out.result
    p = r.problem
    st.markdown("#### Optimum")
    if r.feasible:
        rel = r.reliability
        judged = (f"with probability {rel['achieved_on_samples']:.4g} over {rel['samples']} samples (required "
                  f"{rel['required']:g}; an independent estimate {rel['independent_estimate']:.4g}, 95 % "
                  f"{rel['independent_ci95'][0]:.4g} to {rel['independent_ci95'][1]:.4g}) and at the nominal values"
                  if rel else "at the nominal values and at every tolerance corner")
        st.markdown(f":green-badge[Feasible] &nbsp; every design check of every shift passes {_md(judged)}")
    else:
        st.error(f"No feasible design: {_msg(r.message)}", icon=":material/block:")
    st.caption(f"{r.evaluations:,} designs evaluated in {r.seconds:.1f} s; objective {', '.join(p.objectives)}; "
               f"{len(p.shifts)} shifts.")
    png = logic.optimize_png(r)
    if not r.feasible:
        st.image(png, width="stretch")
        st.download_button("Optimization JSON", out.json, "optimize.json", "application/json", key="op_json",
                           icon=":material/download:", on_click="ignore")
        return
    left, right = st.columns([1.35, 1], gap="large")
    with left:
        st.markdown("**Design**")
        with st.container(key="op_design"):
            st.table(logic.optimize_design_frame(r).style.hide(axis="index"))
    with right:
        st.markdown("**Objectives**")
        st.table(logic.optimize_objectives_frame(r).drop(columns=["what"]).style.hide(axis="index"))
        st.markdown("**Binding checks** (within 1 % of their limits)")
        binding = logic.optimize_binding_frame(r)
        if len(binding):
            st.table(binding.style.hide(axis="index").format({"margin [%]": "{:.2g}"}))
        else:
            st.caption("None within 1 %.")
    with st.container(key="op_figure"):
        st.image(png, width=720, caption="The Pareto front and the written design" if r.front else
                 "The best feasible objective of each generation")
    st.markdown("#### Design checks of the optimum at the nominal values")
    checks = logic.optimize_nominal_checks(r)
    if isinstance(checks, Exception):
        st.warning(f"Design checks unavailable: {_msg(checks)}")
    else:
        counts = {s: sum(c.status == s for c in checks) for s in ("PASS", "WARN", "FAIL")}
        st.markdown(f":green-badge[{counts['PASS']} PASS] :orange-badge[{counts['WARN']} WARN] "
                    f":red-badge[{counts['FAIL']} FAIL] &nbsp; over {len({c.shift for c in checks})} shifts, as "
                    f"`synchrosim check --params optimum.toml` judges the file")
        matrix = logic.checks_matrix(checks)
        with st.container(key="op_checks"):
            st.dataframe(matrix.style.map(_status_style), width="stretch", height=35 * (len(matrix) + 1) + 3)
        with st.expander("Every check with its value, limit and margin", expanded=False):
            st.dataframe(logic.checks_frame(checks).style.map(_status_style, subset=["status"]).format(
                {"value": _num, "limit": _num, "margin": _num}), width="stretch", hide_index=True, height=420)
    d1, d2, d3, _ = st.columns([1, 1, 1.3, 1])
    d1.download_button("Parameter file (TOML)", out.toml, "optimum.toml", "application/toml", key="op_toml",
                       icon=":material/download:", on_click="ignore",
                       help="The design as `synchrosim optimize --out` writes it: `synchrosim check --params "
                            "optimum.toml --strict` passes it at these conditions.")
    d2.download_button("Optimization JSON", out.json, "optimize.json", "application/json", key="op_json",
                       icon=":material/download:", on_click="ignore",
                       help="`OptimizationResult.to_json()`: design, objectives, conditions, tolerances, bounds, "
                            "binding checks, the Pareto front.")
    if d3.button("Compare with the set in use", key="op_compare", icon=":material/compare_arrows:",
                 help="Open the Compare designs page with the set in use as design A and this optimum as design B."):
        _op_to_compare(out.toml)
        nav = st.session_state.get("_nav", {})
        if "compare" in nav:
            st.switch_page(nav["compare"])


# --------------------------------------------------------------------------- compare designs page

@st.cache_data(max_entries=16, show_spinner="Solving both designs…", hash_funcs=_HASH)
def _compare(ps_a, over_a, ps_b, over_b, conditions):
    return logic.compare_designs(ps_a, dict(over_a), ps_b, dict(over_b), dict(conditions))


@st.cache_data(max_entries=16, show_spinner=False, hash_funcs=_HASH)
def _compare_png(ps_a, over_a, ps_b, over_b, conditions):
    return logic.compare_png(_compare(ps_a, over_a, ps_b, over_b, conditions))


_IN_USE, _UPLOAD, _PASTE = "in use", "upload", "paste"


def _compare_upload_changed(x: str) -> None:
    """on_change of a design's parameter-file upload: keep the file (a visit to another page empties the
    uploader)."""
    up = st.session_state.get(f"cmp_{x}_file")
    if up is not None:
        st.session_state[f"cmp_{x}_upload"] = (up.name, up.getvalue())


@st.cache_data(max_entries=32, show_spinner=False)
def _compare_params_file(name, data):
    try:
        return logic.load_uploaded_params(name, data), None
    except SynchrosimError as e:
        return None, str(e) if f"'{name}'" in str(e) else f"'{name}' was not loaded: {e}"


def _design_set(x: str, label: str):
    """A design's parameter set: the set in use, a built-in one, an uploaded or a pasted TOML file.
    Returns (ParameterSet or None, why there is none)."""
    ss = st.session_state
    options = [_IN_USE, *logic.shift_param_sets(), _UPLOAD, _PASTE]
    names = {_IN_USE: f"The set in use ({_ps().name})", _UPLOAD: "Upload a TOML file", _PASTE: "Paste TOML text"}
    source = st.selectbox(f"Parameter set of design {label}", options, key=f"cmp_{x}_source",
                          format_func=lambda k: names.get(k, f"Built-in: {k}"), persist_state=_KEEP,
                          help="The set in use on every page (Design check page), a built-in set, or a TOML "
                               "parameter file of your own, uploaded or pasted (checked as the Design check "
                               "page's upload is).")
    if source == _IN_USE:
        return _ps(), None
    if source == _UPLOAD:
        st.file_uploader(f"Parameter file of design {label} (TOML, at most "
                         f"{logic.MAX_PARAM_UPLOAD_BYTES // 1024 ** 2} MB)", key=f"cmp_{x}_file",
                         on_change=_compare_upload_changed, args=(x,), max_upload_size=MAX_UPLOAD_MB,
                         help="A TOML file in the format of the shipped parameter sets; it may start from a "
                              "built-in set with base = \"antonini2016\". Quantities with a unit are written with "
                              "it: cone_diameter = \"95 mm\".")
        held = ss.get(f"cmp_{x}_upload")
        if held is None:
            return None, f"design {label}: upload a TOML parameter file, or choose another set"
        if ss.get(f"cmp_{x}_file") is None:
            st.caption(f"In use: **{_md(held[0])}**, uploaded before (upload another file to replace it).")
        return _compare_params_file(*held)
    text = st.text_area(f"TOML parameter set of design {label}", key=f"cmp_{x}_text", height=160,
                        persist_state=_KEEP, placeholder='base = "antonini2016"\n\n[synchronizer]\n'
                                                         'cone_diameter = "95 mm"',
                        help="The text of a parameter file; it may start from a built-in set with "
                             "base = \"antonini2016\" and change only what differs.")
    if not (text or "").strip():
        return None, f"design {label}: paste the TOML text of a parameter set, or choose another set"
    return _compare_params_file(f"design_{x}.toml", text.encode("utf-8"))


def _clear_overrides(x: str) -> None:
    for spec in logic.COMPARE_OVERRIDES:
        st.session_state[f"cmp_{x}_{spec.name}"] = None


def _design_inputs(x: str, label: str):
    """Design A or B: its parameter set and the synchronizer overrides (empty: the set's value).
    Returns (ParameterSet or None, why there is none, overrides in display units)."""
    st.markdown(f"**Design {label}**")
    ps, why = _design_set(x, label)
    if why:
        st.error(_msg(why), icon=":material/block:")
    shown = logic.input_defaults(ps) if ps is not None else {}
    overrides = {}
    c = st.columns(3)
    for i, spec in enumerate(logic.COMPARE_OVERRIDES):
        own = shown.get(spec.name)
        with c[i % 3]:
            value = st.number_input(
                spec.full_label, value=None, key=f"cmp_{x}_{spec.name}", persist_state=_KEEP,
                step=int(spec.step) if spec.integer else float(spec.step), format=None if spec.integer else "%g",
                placeholder="set: " + ("not set" if own is None else f"{own:g}"),
                help=logic.override_help(spec, ps) if ps is not None else spec.help)
        if value is not None:
            overrides[spec.name] = value
    st.button("Clear the overrides", key=f"cmp_{x}_clear", on_click=_clear_overrides, args=(x,),
              icon=":material/undo:", help=f"Every field of design {label} back to its set's value.")
    return ps, why, overrides


def _compare_conditions_reset(defaults: dict) -> None:
    ss = st.session_state
    for k, v in defaults.items():
        ss[f"cmp_{k}"] = v


def _compare_conditions(ps) -> dict:
    """The shift both designs are solved at (sidebar), starting at design A's scenario."""
    ss = st.session_state
    defaults = logic.compare_condition_defaults(ps)
    for k, v in defaults.items():
        ss.setdefault(f"cmp_{k}", v)
    n = ps.gearbox.n_gears
    gears = list(range(1, n + 1))
    for k in ("shift_from", "shift_to"):          # design A's set has fewer gears than the one before
        if ss[f"cmp_{k}"] not in gears:
            ss[f"cmp_{k}"] = defaults[k]
    specs = logic.input_specs(ps)
    out = {}
    with st.sidebar:
        st.markdown("**Shift of both designs**")
        c1, c2 = st.columns(2)
        with c1:
            out["shift_from"] = st.selectbox(specs["shift_from"].full_label, gears, key="cmp_shift_from",
                                             persist_state=_KEEP, help=specs["shift_from"].help or None)
        with c2:
            out["shift_to"] = st.selectbox(specs["shift_to"].full_label, gears, key="cmp_shift_to",
                                           persist_state=_KEEP, help=specs["shift_to"].help or None)
        for k, step in (("engine_rpm", 100.0), ("delta_rpm", 10.0), ("fork_force_n", 50.0)):
            out[k] = st.number_input(specs[k].full_label, key=f"cmp_{k}", step=step, format="%g",
                                     persist_state=_KEEP, help=specs[k].help or None)
        st.button("Back to design A's scenario", key="cmp_cond_reset", on_click=_compare_conditions_reset,
                  args=(defaults,), icon=":material/undo:",
                  help=f"The gears, speeds and force of the scenario of '{ps.name}'.")
        st.caption("The design checks of both designs run on every shift of the gearbox at this fork force and "
                   "deficit, at the sets' design engine speeds, as `synchrosim check --force --delta-rpm`.")
    return out


def _compare_table(d) -> None:
    """One design's column: its title, the status counts and the check matrix (status of every check of every
    shift), the values in an expander."""
    st.markdown(f"**{_md(d.title)}**")
    if d.error:
        st.error(f"Cannot solve: {_msg(d.error)}", icon=":material/error:")
        return
    r = d.result
    color, text = _SHIFT_STATUS.get(r.status, ("red", r.status))
    t = "" if r.t_sync is None else f" t_sync = {r.t_sync * 1e3:.3f} ms"
    st.markdown(f":{color}-badge[{text}]{t}")
    if d.check_error:
        st.warning(f"Design checks unavailable: {_msg(d.check_error)}")
        return
    n = d.counts()
    st.markdown(f":green-badge[{n['PASS']} PASS] :orange-badge[{n['WARN']} WARN] :red-badge[{n['FAIL']} FAIL] "
                f"&nbsp; design checks of design {d.label}")
    matrix = logic.checks_matrix(d.checks)
    matrix.columns = [_CHECK_SHORT_OF.get(c, c) for c in matrix.columns]
    with st.container(key=f"cmp_checks_{d.label}"):       # compact cells (the page's style): both fit side by side
        st.table(matrix.style.map(_status_style))
    with st.expander(f"Every check of design {d.label} with its value, limit and margin"):
        table = logic.checks_frame(d.checks)
        st.dataframe(table.style.map(_status_style, subset=["status"]).format(
            {"value": _num, "limit": _num, "margin": _num}), hide_index=True, width="stretch", height=320)


_CHECK_SHORT_OF = {logic.CHECK_LABELS.get(k, k): v for k, v in logic.CHECK_SHORT.items()}


def compare_page() -> None:
    """Page 8: two designs side by side (a parameter set each, with optional synchronizer overrides) at the
    same shift: both shifts' traces overlaid, the two design-check tables next to each other, the differences
    in a few rows, the JSON of both."""
    ss = st.session_state
    st.subheader("Compare designs")
    st.caption("Design A and design B: each a parameter set with the synchronizer values a designer changes "
               "(empty fields keep the set's value), solved at the same shift (`synchrosim.simulate_shift`) and "
               "judged by the design checks (`synchrosim check`). Press **Compare** to solve both.")
    left, right = st.columns(2, gap="large")
    with left:
        ps_a, _, over_a = _design_inputs("a", "A")
    with right:
        ps_b, _, over_b = _design_inputs("b", "B")
    conditions = _compare_conditions(ps_a if ps_a is not None else _ps())
    ready = ps_a is not None and ps_b is not None
    run = st.button("Compare", key="cmp_run", type="primary", icon=":material/compare_arrows:", disabled=not ready,
                    help="Solve both designs at the shift in the sidebar and run their design checks.")
    request = None
    if ready:
        request = (ps_a, _items(over_a), ps_b, _items(over_b), _items(conditions))
    if run and ready:
        ss["cmp_request"] = request
    held = ss.get("cmp_request")
    if held is None:
        st.caption("Press **Compare** for both designs' traces and design checks.")
        return
    if held != request:
        st.caption("The inputs changed since this comparison ran: press **Compare** to update.")
    try:
        cmp = _compare(*held)
    except SynchrosimError as e:
        st.error(f"Cannot compare: {_msg(e)}", icon=":material/error:")
        return
    st.markdown("#### Differences")
    st.table(logic.compare_summary_frame(cmp, text=True).style.hide(axis="index"))
    changed = logic.status_differences(cmp)
    if changed:
        import pandas as pd

        st.markdown(f"**{len(changed)} check(s) change status from A to B**")
        st.table(pd.DataFrame(changed).style.hide(axis="index").map(_status_style, subset=["A", "B"]))
    elif cmp.a.checks and cmp.b.checks:
        st.caption("Every design check has the same status in A and B.")
    if any(d.result is not None for d in cmp.designs):
        st.image(_compare_png(*held), width="stretch",
                 caption="Speeds [rpm] and cone friction power [kW] against time [ms]: design A solid, B dashed.")
    st.markdown("#### Design checks")
    ca, cb = st.columns(2, gap="large")
    with ca:
        _compare_table(cmp.a)
    with cb:
        _compare_table(cmp.b)
    c = cmp.conditions
    st.download_button("Comparison JSON", logic.compare_json(cmp), f"compare_{c['shift_from']}-{c['shift_to']}.json",
                       "application/json", key="cmp_json", icon=":material/download:", on_click="ignore",
                       help="Both designs: set, overrides, result (`ShiftResult.to_dict()`) and checks, the shared "
                            "conditions and the differences.")


PAGES = {"shift": shift_page, "sweep": sweep_page, "check": check_page, "rig": rig_page,
         "engagement": engagement_page, "robust": robust_page, "optimize": optimize_page, "compare": compare_page}

# Static page style (no user input): less empty space above the content, compact check cards (and the
# Compare designs page's check tables), and no uploader size hint (it shows the server's bound; each label
# states the page's own, which it enforces).
_CSS = """<style>
[data-testid="stMainBlockContainer"] { padding-top: 4.2rem; padding-bottom: 2rem; }
[data-testid="stSidebarUserContent"] { padding-top: 1.2rem; }
[data-testid="stMetricValue"] { font-size: 1.5rem; }
[data-testid="stMetricLabel"], [data-testid="stMetricLabel"] * { white-space: normal !important;
  overflow: visible !important; text-overflow: clip !important; }
[data-testid="stFileUploaderDropzoneInstructions"] { display: none; }
[class*="st-key-cmp_checks_"] [data-testid="stTable"] th, [class*="st-key-cmp_checks_"] [data-testid="stTable"] td {
  font-size: 0.74rem; padding: 0.2rem 0.3rem; }
</style>"""

# No page icons: Streamlit turns a page's icon into the favicon, fetched from a font CDN.
_TITLES = {"shift": "Shift", "sweep": "Sweep", "check": "Design check", "rig": "Rig", "engagement": "Engagement",
           "robust": "Robust design", "optimize": "Optimize", "compare": "Compare designs"}


def main(start_page: str = "shift") -> None:
    """Run the explorer; ``start_page`` is the page at the root URL (tests open each page this way)."""
    st.set_page_config(page_title="synchrosim explorer", layout="wide",
                       initial_sidebar_state="expanded")
    _init_state()
    st.html(_CSS)
    pages = [st.Page(PAGES[k], title=t, url_path=k, default=(k == start_page)) for k, t in _TITLES.items()]
    st.session_state["_nav"] = dict(zip(_TITLES, pages))       # for st.switch_page
    page = st.navigation(pages, position="top")
    page.run()
