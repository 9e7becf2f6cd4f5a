"""Entry script of the browser explorer: ``streamlit run`` runs this file.

Start it with ``synchrosim serve``, which binds it to 127.0.0.1 with usage
statistics off. Importing this module (as the doctest collector does) runs
nothing.
"""

from synchrosim.app.ui import main

if __name__ == "__main__":
    main()
