"""Atomic file output: write to a temporary file beside the target, then rename.

The rules for an output path, the same for every command:

- an absent path or a regular file is written atomically: a hidden temporary
  file in the same folder is renamed onto it, so a reader sees either the old
  file or the new one, never half of one. An existing file keeps its
  permission bits (a 0600 file stays 0600); a new one gets 0666 less the umask.
- a symbolic link is followed: the file it points to is written the same way
  (the temporary file sits beside the target) and the link stays a link.
- a folder (or a name that ends in ``/``), a device such as ``/dev/null``, a
  named pipe or a socket is refused, naming the path.
- an interrupt (Ctrl-C) or SIGTERM during the write leaves no temporary file
  and the old file untouched (after SIGTERM the program exits with status 143).
- the temporary name never exceeds the file system's limit on name length.
"""

from __future__ import annotations

import contextlib
import os
import signal
import stat
import tempfile
import threading
from pathlib import Path

from .errors import InputError

__all__ = ["atomic_path", "atomic_write_text", "atomic_savefig", "atomic_to_csv", "PLOT_FORMATS",
           "check_plot_path", "check_output_path", "name_max", "file_kind"]

#: File types the plots can be written as.
PLOT_FORMATS = ("png", "svg", "pdf", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp")

#: Random characters ``tempfile.mkstemp`` puts into a name.
_RANDOM_CHARS = 8
#: Longest file-name suffix kept on a temporary file (longer ones are dropped).
_MAX_TEMP_SUFFIX = 16


def check_plot_path(path) -> None:
    """Raise InputError unless ``path`` ends in a plot format matplotlib writes and can be written."""
    check_output_path(path, example="plot.png")
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in PLOT_FORMATS:
        raise InputError(f"plot file '{path}': unknown format '{suffix}'; use one of: {', '.join(PLOT_FORMATS)}")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def name_max(folder) -> int:
    """Longest file name (bytes) the file system of ``folder`` takes (255 when it cannot say)."""
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


_KINDS = ((stat.S_ISCHR, "character device"), (stat.S_ISBLK, "block device"),
          (stat.S_ISFIFO, "named pipe (FIFO)"), (stat.S_ISSOCK, "socket"))


def file_kind(mode: int) -> str:
    """What a file that is not a regular file or folder is, from its ``st_mode`` ('named pipe (FIFO)', ...)."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return "special file"


def _resolve(path, example=None):
    """Return ``(target, stat or None)``: the regular file writing ``path`` replaces.

    A symbolic link resolves to the file it points to. Anything that is not
    a regular file or absent is an :class:`InputError` naming the path.
    """
    text = os.fsdecode(os.fspath(path))
    hint = f"; give a file name inside it, e.g. '{text.rstrip('/')}/{example}'" if example else \
        "; give a file name inside it"
    if text.endswith("/") or (os.sep != "/" and text.endswith(os.sep)):
        raise InputError(f"cannot write '{text}': the name ends in '/', so it names a folder, not a file{hint}")
    given = Path(text)
    linked = given.is_symlink()
    target = Path(os.path.realpath(given)) if linked else given
    via = f" (the link '{text}' points to '{target}')" if linked else ""
    try:
        st = os.stat(target)
    except FileNotFoundError:
        return target, None
    except OSError as e:
        raise InputError(f"cannot write '{text}'{via}: {e.strerror or e}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"cannot write '{text}'{via}: it is a folder{hint}")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"cannot write '{text}'{via}: it is a {file_kind(st.st_mode)}, not a regular file; "
                         f"give the name of a regular file")
    return target, st


def check_output_path(path, example=None) -> Path:
    """Refuse, before any work, an output path that cannot be written as a file; return the file written.

    ``example`` (a file name) is suggested when ``path`` names a folder.
    """
    return _resolve(path, example)[0]


def _temp_affixes(name: str, suffix: str, folder) -> tuple:
    """``(prefix, suffix)`` of a hidden temporary name that fits the file system's name limit."""
    if len(os.fsencode(suffix)) > _MAX_TEMP_SUFFIX:
        suffix = ""
    room = name_max(folder) - _RANDOM_CHARS - len(os.fsencode(suffix)) - 2   # the two dots
    stem = name
    while stem and len(os.fsencode(stem)) > room:
        stem = stem[:-1]
    return f".{stem}.", suffix


class _Terminated(SystemExit):
    """SIGTERM arrived while a file was being written: unwind (removing temporaries), exit with 128 + 15."""


def _on_sigterm(signum, frame):
    signal.signal(signal.SIGTERM, signal.SIG_DFL)   # a second SIGTERM ends the process at once
    raise _Terminated(128 + signum)


@contextlib.contextmanager
def _sigterm_cleans_up():
    """While active, SIGTERM unwinds the stack, so temporary files are removed, then the process exits.

    Only where SIGTERM has its default action (it would end the process
    anyway) and only in the main thread; a program with its own SIGTERM
    handler keeps it.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    try:
        previous = signal.getsignal(signal.SIGTERM)
    except (ValueError, OSError, AttributeError):  # pragma: no cover - platforms without SIGTERM
        yield
        return
    if previous is not signal.SIG_DFL:
        yield
        return
    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def atomic_path(path, suffix=None):
    """Yield a temporary path beside the file ``path`` names; rename it onto that file on success.

    See the module docstring for the rules (links followed, folders and
    devices refused, permissions kept). A folder that cannot be made or a
    target that cannot be replaced is an :class:`InputError` naming the path.
    """
    shown = os.fsdecode(os.fspath(path))
    target, st = _resolve(path)
    folder = target.parent if str(target.parent) else Path(".")
    with _sigterm_cleans_up():
        try:
            folder.mkdir(parents=True, exist_ok=True)
            prefix, tsuffix = _temp_affixes(target.name, target.suffix if suffix is None else suffix, folder)
            fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=tsuffix, dir=folder)
        except OSError as e:
            raise InputError(f"cannot write '{shown}': {e.strerror or e}") from None
        try:
            os.close(fd)
            yield Path(tmp)
            if st is not None:
                os.chmod(tmp, stat.S_IMODE(st.st_mode))
                if hasattr(os, "geteuid") and os.geteuid() == 0:   # keep the owner too
                    with contextlib.suppress(OSError):
                        os.chown(tmp, st.st_uid, st.st_gid)
            else:
                os.chmod(tmp, 0o666 & ~_umask())
            os.replace(tmp, target)
        except BaseException as e:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            if isinstance(e, OSError):
                raise InputError(f"cannot write '{shown}': {e.strerror or e}") from None
            raise


def atomic_write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def atomic_savefig(fig, path, **kwargs) -> None:
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=kwargs.pop("dpi", 150), **kwargs)


def atomic_to_csv(frame, path, **kwargs) -> None:
    """Write ``frame`` as CSV atomically; a float -0.0 is written as 0 (no negative zeros in any output)."""
    cols = [i for i, dt in enumerate(frame.dtypes) if dt.kind == "f"]
    if cols:
        frame = frame.copy()
        for i in cols:
            frame.isetitem(i, frame.iloc[:, i] + 0.0)
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, **kwargs)
