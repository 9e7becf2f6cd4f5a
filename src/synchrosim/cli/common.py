"""What every ``synchrosim`` command line shares: the argument parser and the printing of a result.

The lowest layer of the command line: :mod:`synchrosim.cli.main` and
:mod:`synchrosim.rig.cli` both import it, and it imports neither. Only
argparse and json load here.
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["EXIT_USAGE", "Parser", "emit_result", "add_friction_options", "friction_args", "add_cluster_options"]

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


def add_friction_options(p):
    p.add_argument("--friction-law", metavar="LAW",
                   help="the cone's friction law: constant (the thesis's, default), stribeck, log_speed, fitted "
                        "(docs/friction.md), or package.module:name of your own; default the parameter file's "
                        "[friction] section")
    p.add_argument("--law-param", action="append", default=[], metavar="NAME=VALUE",
                   help="a coefficient of the friction law with its unit, e.g. mu_static=0.13, "
                        "stribeck_speed='0.5 m/s', pressure_slope='-0.002 1/MPa', temperature_slope='-0.002 1/K' "
                        "(repeat for more)")


def friction_args(args) -> dict:
    """``friction_law`` and ``friction_parameters`` from --friction-law and --law-param (units required)."""
    from ..errors import InputError

    values = {}
    for item in args.law_param:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise InputError(f"--law-param {item!r}: give NAME=VALUE, e.g. stribeck_speed='0.5 m/s'")
        values[name.strip()] = value.strip()
    if values and args.friction_law is None:
        raise InputError("--law-param needs --friction-law (e.g. --friction-law stribeck)")
    if args.friction_law is None:
        return {}
    from ..params.friction_laws import friction_spec

    return {"friction_law": friction_spec(args.friction_law, require_units=True, **values)}


def add_cluster_options(p, what, verb="solve"):
    """``--dask local:N`` and ``--scheduler ADDRESS``: ``what`` is done on a Dask cluster
    (:func:`synchrosim.cluster.cluster_client`)."""
    p.add_argument("--dask", metavar="local:N", help=f"{verb} the {what} on a local Dask cluster of N worker "
                                                     f"processes (127.0.0.1); the results are the same to the bit")
    p.add_argument("--scheduler", metavar="ADDRESS", help=f"{verb} the {what} on an existing Dask cluster, e.g. "
                                                         f"tcp://host:8786 (docs/cluster.md)")
