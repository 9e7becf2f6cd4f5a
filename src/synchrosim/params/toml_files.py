"""Reading a user's TOML file: one set of messages for every kind of file synchrosim reads (parameter
sets, engagement designs, thermal values, materials), each naming the file and what went wrong."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Optional

from ..errors import ParameterError

__all__ = ["read_toml", "toml_string"]


def read_toml(path, what: str, text: Optional[str] = None) -> dict:
    """The parsed TOML of the file ``path`` (or of ``text``, read from it already), or a ParameterError
    "``what`` 'path' ..." (does not exist, is a folder, cannot be read, is not UTF-8, is not valid TOML)."""
    path = Path(path)
    try:
        if text is None:
            text = path.read_text(encoding="utf-8")
        return tomllib.loads(text)
    except FileNotFoundError:
        raise ParameterError(f"{what} '{path}' does not exist") from None
    except IsADirectoryError:
        raise ParameterError(f"{what} '{path}' is a folder, not a TOML file") from None
    except OSError as e:
        raise ParameterError(f"cannot read {what} '{path}': {e.strerror}") from None
    except UnicodeDecodeError:
        raise ParameterError(f"{what} '{path}' is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{what} '{path}' is not valid TOML: {e}") from None


def toml_string(text) -> str:
    """``text`` as a TOML basic string: JSON's escapes (quotes, backslashes, control characters as \\n or
    \\uXXXX) are TOML's, with every other character written as it is (a surrogate pair, which JSON writes
    for characters beyond the Basic Multilingual Plane, is not valid TOML) and DEL escaped."""
    import json

    return json.dumps(str(text), ensure_ascii=False).replace("\x7f", "\\u007f")
