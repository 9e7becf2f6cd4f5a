"""The browser design explorer: a thin Streamlit layer over the library.

``synchrosim serve`` starts it (see :mod:`synchrosim.app.server`). The pages
live in :mod:`synchrosim.app.ui`; every number they show comes from
:mod:`synchrosim.app.logic`, pure functions over the library's API
(``simulate_shift``, ``sweep``, ``design_checks``, ``load_params``, the rig
identification), which the tests call directly. This package imports no
Streamlit at import time.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["APP_SCRIPT"]

#: The entry script that ``streamlit run`` executes.
APP_SCRIPT = Path(__file__).with_name("main.py")
