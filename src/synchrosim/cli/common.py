"""What every ``synchrosim`` command line shares: the argument parser and the printing of a result.

The lowest layer of the command line: :mod:`synchrosim.cli.main` and
:mod:`synchrosim.rig.cli` both import it, and it imports neither. Only
argparse and json load here.
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["EXIT_USAGE", "Parser", "emit_result"]

#: Exit code of a user's mistake (a one-line message, no traceback).
EXIT_USAGE = 2


class Parser(argparse.ArgumentParser):
    """argparse's parser whose own usage errors exit with :data:`EXIT_USAGE` and no traceback."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def emit_result(result, args, notes=(), json_extra=None) -> None:
    """Plot (``--plot``), then print JSON (``--json``, with the keys of ``json_extra`` added) or the
    summary table with ``notes``.

    ``result`` is any result with ``plot(path=...)``, ``to_dict()`` and
    ``summary()`` (a shift, a rig engagement check); ``args`` carries ``plot``
    and ``json``.
    """
    if args.plot:
        result.plot(path=args.plot)
    if args.json:
        print(json.dumps({**result.to_dict(), **(json_extra or {})}, indent=2))
        return
    print(result.summary())
    for note in notes:
        print(note)
    if args.plot:
        print(f"plot written to {args.plot}")
