"""Command-line interface (``synchrosim``)."""
