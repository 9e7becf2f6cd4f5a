"""Strict reading of CSV tables (batch cases, force tables, rig records).

pandas reads a malformed CSV without complaint and gives a wrong table: a row
with one field more than the header moves every value one column (the extra
leading field becomes the index), a row with one field less is padded with
NaN, a second column of the same name is renamed ``x.1``, and a semicolon- or
tab-separated file becomes one column with a strange name.
:func:`read_csv_strict` checks the file's shape first and raises an
:class:`~synchrosim.errors.InputError` that names the file, the line and what
is wrong; only a well-formed table reaches pandas.
"""

from __future__ import annotations

import csv
import io
import os
import re
from pathlib import Path

from .errors import InputError

__all__ = ["read_csv_strict", "number_columns"]

_NUMBER = re.compile(r"^\s*[-+]?\d+\s*$")


def _label(what: str, name) -> str:
    return f"{what} '{name}'" if name else what


def _read_text(source, label: str) -> str:
    """The whole text of ``source`` (a path or an open text/binary buffer), decoded as UTF-8."""
    if hasattr(source, "read"):
        data = source.read()
    else:
        path = Path(os.fspath(source))
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise InputError(f"{label} does not exist") from None
        except IsADirectoryError:
            raise InputError(f"{label} is a folder, not a CSV file") from None
        except PermissionError:
            raise InputError(f"{label} cannot be read (permission denied)") from None
        except OSError as e:
            raise InputError(f"{label} cannot be read ({e.strerror or 'input/output error'})") from None
    if isinstance(data, (bytes, bytearray)):
        try:
            data = bytes(data).decode("utf-8-sig")
        except UnicodeDecodeError as e:
            line = bytes(data)[:e.start].count(b"\n") + 1
            raise InputError(f"{label} is not UTF-8 text (unreadable byte 0x{data[e.start]:02x} on line {line}); "
                             f"save it as UTF-8 CSV") from None
    elif not isinstance(data, str):
        raise InputError(f"{label}: expected CSV text, got {type(data).__name__}")
    elif data.startswith("\ufeff"):
        data = data[1:]
    if "\x00" in data:
        line = data[:data.index("\x00")].count("\n") + 1
        raise InputError(f"{label} is not a text CSV file (it holds a NUL byte on line {line})")
    return data


def _separator_found(header_line: str):
    """Name of the separator a one-column header reveals (';' or tab), or None."""
    if ";" in header_line:
        return "semicolon", "';'"
    if "\t" in header_line:
        return "tab", "a tab"
    return None


def read_csv_strict(source, *, what: str, dtype=None, comments: bool = False, keep_default_na: bool = True,
                    skipinitialspace: bool = False, expected=None):
    """Read a comma-separated table, refusing every malformed shape with an InputError.

    Parameters
    ----------
    source : str, os.PathLike or file-like
        A path, or an open text (or binary) buffer with ``read()``; a buffer's
        ``name`` attribute, if any, names it in messages.
    what : str
        What the file is, for messages: ``"cases file"``, ``"force table"``,
        ``"record"``. Messages read ``"<what> '<path>' ..."``.
    dtype : type, dict or None
        Passed to :func:`pandas.read_csv`; ``dtype=str`` keeps every cell as
        its text (with ``keep_default_na=False``, ``NA`` and ``007`` stay as written).
    comments : bool
        If true, lines whose first non-blank character is ``#`` are skipped,
        and in a line without quotes everything from ``#`` on is dropped.
    keep_default_na, skipinitialspace : bool
        Passed to :func:`pandas.read_csv` (and ``skipinitialspace`` to the shape check).
    expected : sequence of str, optional
        Column names to mention when the file is empty.

    Returns
    -------
    pandas.DataFrame
        Column names stripped of surrounding blanks. ``df.attrs["lines"]`` holds
        the 1-based line number of each data row in the file (an int64 array). A file with a
        header and no rows gives an empty frame (callers decide if that is an error).

    Raises
    ------
    InputError
        The file does not exist or cannot be read; it is empty; it is not
        UTF-8 text; it is semicolon- or tab-separated (the message says which);
        a header name is empty or repeated; a row has more or fewer fields than
        the header (the message names the line and both counts; a trailing
        comma counts as a field); the quoting is broken.

    Blank lines are skipped. The decimal mark is ``.``.
    """
    import numpy as np
    import pandas as pd

    try:
        name = getattr(source, "name", None) if hasattr(source, "read") else os.fspath(source)
    except TypeError:
        raise InputError(f"{what}: expected a file path or an open file, got {type(source).__name__}") from None
    label = _label(what, name)
    text = _read_text(source, label)
    exp = f": expected columns {', '.join(expected)}" if expected else ""

    kept = []          # the lines handed to pandas
    current = [0]      # physical line number of the last line the csv reader took

    def lines():
        for n, line in enumerate(io.StringIO(text, newline=""), 1):
            current[0] = n
            body = line.rstrip("\r\n")
            if comments:
                if body.lstrip().startswith("#"):
                    continue
                if "#" in body and '"' not in body:
                    body = body[:body.index("#")]
                    line = body + "\n"
            if not body.strip():
                continue
            kept.append(line)
            yield line

    reader = csv.reader(lines(), skipinitialspace=skipinitialspace, strict=True)
    header = None
    header_line = 0
    header_text = ""
    row_lines = []
    try:
        for record in reader:
            if header is None:
                header, header_line, header_text = record, current[0], kept[-1].rstrip("\r\n")
                found = _separator_found(header_text) if len(header) == 1 else None
                if found:
                    kind, sep = found
                    decimal = ""
                    if kind == "semicolon" and re.search(r"\d,\d", text):
                        decimal = " with decimal commas"
                    raise InputError(
                        f"{label} is {kind}-separated{decimal} (found {sep} in the header on line "
                        f"{header_line}); synchrosim reads comma-separated files with '.' as the decimal mark")
                names = [c.strip() for c in header]
                for i, c in enumerate(names):
                    if not c:
                        trailing = " (a trailing comma?)" if i == len(names) - 1 else ""
                        raise InputError(f"{label}, line {header_line}: header column {i + 1} has no "
                                         f"name{trailing}")
                seen = {}
                for i, c in enumerate(names):
                    if c in seen:
                        raise InputError(f"{label}, line {header_line}: column '{c}' appears twice in the "
                                         f"header (columns {seen[c] + 1} and {i + 1})")
                    seen[c] = i
                continue
            if len(record) != len(header):
                n = current[0]
                hint = ""
                if len(record) > len(header) and record[-1].strip() == "":
                    hint = "; a trailing comma counts as a field"
                elif len(record) == 2 * len(header) and all(_NUMBER.match(f) for f in record):
                    # every value split in two at a comma: decimal commas
                    hint = "; if a ',' is meant as a decimal mark, write '.' (',' separates fields)"
                elif len(record) < len(header):
                    raw = kept[-1]
                    if ";" in raw:
                        hint = "; the row seems to use ';' as the separator"
                    elif "\t" in raw:
                        hint = "; the row seems to use tabs as the separator"
                raise InputError(f"{label}, line {n}: {len(record)} field(s), but the header (line "
                                 f"{header_line}) has {len(header)}{hint}")
            row_lines.append(current[0])
    except csv.Error:
        raise InputError(f"{label}, line {current[0]}: broken quoting (a '\"' without its closing '\"')") from None
    if header is None:
        raise InputError(f"{label} is empty{exp}")
    try:
        df = pd.read_csv(io.StringIO("".join(kept)), dtype=dtype, keep_default_na=keep_default_na,
                         skipinitialspace=skipinitialspace, skip_blank_lines=True, index_col=False)
    except (pd.errors.ParserError, ValueError):
        raise InputError(f"{label} cannot be read as a comma-separated table") from None
    df.columns = [str(c).strip() for c in df.columns]
    if len(df) == len(row_lines):
        # an integer array, not a list: pandas deep-copies attrs on every derived frame or column, and a
        # list of a million ints costs a million copies each time (seconds for a large batch file)
        df.attrs["lines"] = np.asarray(row_lines, dtype=np.int64)
    return df


def number_columns(df, columns, *, label: str, units: dict, finite: bool = False) -> dict:
    """The text ``columns`` of a :func:`read_csv_strict` table (read with ``dtype=str``) as float arrays.

    A cell that is not a number raises InputError naming ``label`` (e.g. ``force table 'ramp.csv'``),
    its line in the file, the column, the cell and the column's unit (``units[column]``). With
    ``finite`` the text ``nan`` and infinities are refused here too; without, ``nan`` is left for the
    caller's own range checks.
    """
    import math

    import pandas as pd

    lines = df.attrs.get("lines")
    if lines is None:
        lines = list(range(2, len(df) + 2))
    out = {}
    for c in columns:
        text = df[c].astype(str).str.strip()
        values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float, na_value=float("nan"))
        if finite:
            bad = [i for i, v in enumerate(values) if not math.isfinite(v)]
        else:
            bad = [i for i, v in enumerate(values) if v != v and text.iloc[i].lower() != "nan"]
        if bad:
            i = bad[0]
            raise InputError(f"{label}, line {lines[i]}: {c} = '{df[c].iloc[i]}' is not a "
                             f"{'finite ' if finite else ''}number [{units[c]}]")
        out[c] = values
    return out
